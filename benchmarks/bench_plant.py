"""Simulator speed: a 1199-s open-loop run at 50 Hz (issue 5 target: < 2 s).

Side by side: the same plant model written as a continuous-time python-control
``NonlinearIOSystem`` and simulated by ``control.input_output_response`` (an ODE solver)
over the same input.  In the ODE version the Eq 3.5 delay and the controller's reference
dead time are first-order Pade approximations and the actuator latency a shift of the
input; measurement noise and the converter are left out (``noise=False`` in the
discrete model for the comparison).  Also: per-call cost of ``TestCell.read`` and a
5 Hz control loop reading the cell 10 times per period (ENGINE's pattern).

Issue 26: the compiled stepping (``tuken.plant._kernels.advance_until``) against the Python
blocks (``plant.step``) on both cells, 1199 s advanced in steps of 1 to 10 periods (the read
pattern of the control loops), with the load average.

Run: ``.venv/bin/python benchmarks/bench_plant.py [--quick]``.
"""
from __future__ import annotations

import sys
import time

import numpy as np

from tuken.hardware import SimulatedTestCell
from tuken.plant import EngineDynoPlant, load_calibrated
from tuken.plant.blocks import firing_delay_s

N = 1199 * 50


def inputs(n=N, seed=0):
    # a command every 0.2 s following a bounded throttle trajectory (no drift to the travel limits)
    cmd = np.zeros(n)
    k = np.arange(0, n, 10)
    tk = k * 0.02
    target = np.round(60 * np.sin(2 * np.pi * tk / 37) + 25 * np.sign(np.sin(2 * np.pi * tk / 7.3)))
    cmd[k] = np.diff(target, prepend=0.0)
    ref = 1200 + 300 * (1 - np.cos(2 * np.pi * np.arange(n) / (120 * 50))) / 2
    return cmd, ref


def discrete(cmd, ref, noise=True):
    p = EngineDynoPlant(seed=0, noise=noise)
    p.trim(1200, 0.0)
    t0 = time.perf_counter()
    r = p.simulate_open_loop(cmd, ref)
    return time.perf_counter() - t0, r


def control_ode(cmd, ref, t_end=None):
    import control as ct
    par = load_calibrated()
    pl = EngineDynoPlant(par, noise=False)
    s0 = pl.trim(1200, 0.0)
    g, d = pl.governor, pl.dyno
    n = len(cmd) if t_end is None else int(t_end * 50)
    t = np.arange(n) * 0.02
    steps = s0 + np.cumsum(cmd[:n])
    lat = int(round(par.act_latency_s / 0.02))
    steps = np.concatenate([np.full(lat, s0), steps])[:n]
    u = np.vstack([steps, ref[:n]])
    fw = pl.prefilter.w
    J = d.J

    def rhs(_t, x, u, _p):
        xv, vv, pd, w, I, tl, wr, z, yf, rd = x
        xa = u[0] / par.act_steps_per_in
        f = g.force(w, xa) - g.k_eff(w) * xv
        q = min(max(g.fuel(min(max(xv, 0.0), g.x_max)), 0.0), pl.full_load_fuel(w))
        tf = firing_delay_s(w) * par.firing_delay_scale + par.injection_lag_s
        qd = 2 * pd - q                          # Pade(1,1)
        te = par.ke_ftlb_mm3 * ((1 - par.turbo_fraction) * qd + par.turbo_fraction * z)
        td = max(par.dyno_ref_delay_s, 1e-3)
        wsd = 2 * rd - u[1]
        e = w - wr
        return [vv, f / g.me - g.beta / g.me * vv, 2 / tf * (q - pd),
                (te - tl - d.B * w - d.tf0) / J, d.ki * e, (d.kp * e + I - tl) / d.tau_c, (wsd - wr) / d.tau_r,
                (qd - z) / par.turbo_tau_s, fw * (tl - yf), 2 / td * (u[1] - rd)]

    sys_ = ct.nlsys(rhs, lambda _t, x, u, _p: [x[8], x[3]], inputs=2, outputs=2, states=10)
    q0 = pl.q
    x0 = [g.x, 0.0, q0, d.w, d.I, d.tl, d.wr, q0, d.tl, 1200.0]
    t0 = time.perf_counter()
    r = ct.input_output_response(sys_, t, u, x0, solve_ivp_method="LSODA", t_eval=t,
                                 solve_ivp_kwargs={"max_step": 0.02})
    return time.perf_counter() - t0, r


def read_overhead(n=20000):
    cell = SimulatedTestCell(seed=0)
    cell.startup()
    t0 = time.perf_counter()
    for _ in range(n):
        cell.read()
    per_read = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for _ in range(1199 * 5):                    # 5 Hz control, 10 reads per period
        for _ in range(10):
            cell.read()
            cell.advance(0.02)
        cell.command_steps(1)
    loop = time.perf_counter() - t0
    return per_read, loop


def compiled_vs_reference():
    import os

    from tuken.plant import _kernels
    from tuken.plant.identified import IdentifiedPlant
    print(f"compiled plant stepping vs the Python blocks (load average {os.getloadavg()[0]:.2f}):")
    for cls in (EngineDynoPlant, IdentifiedPlant):
        out = {}
        for fast in (False, True):
            if fast:                                     # load the compiled code on another plant
                w = cls(seed=0)
                _kernels.advance_until(w, w.t + 0.1)
            p = cls(seed=0)
            p.trim(1200, 0.0)
            cmd = np.random.default_rng(0).integers(-20, 20, 20000)
            t0 = time.perf_counter()
            k = 0
            while p.t < 1199.0:
                p.command_steps(int(cmd[k % cmd.size]))
                target = p.t + 0.02 * (1 + k % 10) - 1e-9
                if fast:
                    _kernels.advance_until(p, target)
                else:
                    while p.t < target:
                        p.step()
                k += 1
            out[fast] = (time.perf_counter() - t0, p.counts, p.dyno.w)
        (tr, cr, wr), (tf, cf, wf) = out[False], out[True]
        print(f"  {cls.__name__:<16} 1199 s, {k} advances: reference {tr:.3f} s, compiled {tf:.3f} s "
              f"({tr / tf:.0f}x); same end state: {cr == cf and wr == wf}")


def main(argv=None):
    quick = "--quick" in (argv or sys.argv[1:])
    compiled_vs_reference()
    cmd, ref = inputs()
    td, rd = discrete(cmd, ref)
    print(f"discrete 50 Hz plant, 1199 s open loop (noise, converter): {td:.3f} s  (target < 2 s)")
    tdn, rdn = discrete(cmd, ref, noise=False)
    print(f"discrete, noise-free:                                     {tdn:.3f} s")
    t_end = 120.0 if quick else None
    to, ro = control_ode(cmd, ref, t_end)
    span = t_end or 1199
    n = ro.outputs.shape[1]
    dev_t = np.max(np.abs(ro.outputs[0] - rdn.torque_ftlb[:n]))
    dev_w = np.max(np.abs(ro.outputs[1] - rdn.true_speed_rpm[:n]))
    print(f"python-control input_output_response (LSODA), {span:.0f} s:   {to:.3f} s"
          f"  ({to / tdn * 1199 / span:.0f}x slower per simulated second)")
    rms_t = np.sqrt(np.mean((ro.outputs[0] - rdn.torque_ftlb[:n]) ** 2))
    print(f"  torque difference max {dev_t:.2f} / rms {rms_t:.2f} ft-lb, max speed difference {dev_w:.2f} rpm "
          f"(Pade delays vs exact delay lines, converter quantisation)")
    per_read, loop = read_overhead()
    print(f"TestCell.read(): {per_read * 1e6:.1f} us per call; 1199-s closed-loop pattern "
          f"(5 Hz, 10 reads/period): {loop:.2f} s")


if __name__ == "__main__":
    main()
