"""Figures for the Chapter 3 notebook (system modelling and the simulated test cell).

Schematics drawn in code from the text of Chapter 3 (the original images are not
available): Fig 3.1 (the experimental apparatus), Fig 3.2 (block diagram of the
throttle-torque system), Fig 3.3 (the mechanical-hydraulic governor).  Block-by-block
responses of the simulated cell (:mod:`tuken.plant`): actuator latency, slew and travel
limits; governor static map and valve dynamics; Eq 3.5 against the identified delays;
inertia and the dynamometer speed loop; the four prefilters; converter quantisation;
one-shot step tests with their identified models (like Figs 6.1/6.2); where the
identified delay comes from.

Every function returns a matplotlib Figure and never calls ``plt.show()``; every
simulation is seeded (``seed`` argument) or noise-free, as its docstring says.
"""
from __future__ import annotations

import math

import numpy as np

from ._schematic import _arrow, _box, _canvas, _sum

__all__ = ["apparatus", "block_diagram", "governor_schematic", "actuator_response", "governor_response",
           "firing_delay", "speed_loop", "prefilter_family", "quantisation", "step_test", "delay_sources"]

_C = "#1f3b68"


# ----------------------------------------------------------------------------- schematics
def apparatus():
    """Fig 3.1: the experimental apparatus (Chapter 3 text and Table 3.1)."""
    fig, ax = _canvas(13, 7.6, (9.5, 5.5))
    _box(ax, 2.2, 5.6, "Z-386 computer\n+ RTI-820 DAQ\n(12-bit, 50 Hz)", w=3.2, h=1.4, fc="#fdf3e1")
    _box(ax, 7.2, 5.6, "PP-125 step-motor\nlinear actuator\n(own microprocessor)", w=3.2, h=1.4)
    _box(ax, 7.2, 3.0, "John Deere 4276T\nturbocharged diesel\n+ governor / pump", w=3.2, h=1.4)
    _box(ax, 11.2, 3.0, "GE TLC-2544\nDC dynamometer\n+ load cell", w=2.9, h=1.4)
    _box(ax, 11.2, 5.6, "GE Siltron\nspeed controller", w=2.9, h=1.1)
    _box(ax, 2.2, 1.1, "analog prefilter\n1.45 / 6.5 / 200 / 2000 rad/s", w=3.6, h=1.0, fc="#eef7ee")
    _arrow(ax, [(3.8, 5.8), (5.6, 5.8)], "RS-232", offset=(0, 0.1))
    _arrow(ax, [(7.2, 4.9), (7.2, 3.7)], "speed-lever position", offset=(1.1, -0.1))
    ax.plot([8.8, 9.75], [3.0, 3.0], color="k", lw=3)
    ax.text(9.27, 3.15, "shaft", ha="center", va="bottom", fontsize=9)
    _arrow(ax, [(2.2, 6.3), (2.2, 6.7), (11.2, 6.7), (11.2, 6.15)], "speed reference (analog out)", label_at=1)
    _arrow(ax, [(11.2, 5.05), (11.2, 3.7)], "armature current", offset=(0.95, -0.1))
    _arrow(ax, [(11.2, 2.3), (11.2, 1.1), (4.0, 1.1)], "load torque (load cell)", label_at=1, offset=(0, 0.12))
    _arrow(ax, [(0.4, 1.1), (0.25, 1.1), (0.25, 5.0), (0.6, 5.0)])
    ax.text(0.1, 3.0, "torque", rotation=90, ha="center", va="center", fontsize=9)
    _arrow(ax, [(10.0, 2.45), (10.0, 1.9), (5.0, 1.9), (5.0, 4.6), (3.8, 4.6)], "speed (tachometer)", label_at=1,
           offset=(0, 0.1))
    _arrow(ax, [(5.6, 5.3), (4.6, 5.3), (3.8, 5.3)])
    ax.text(4.7, 5.05, "position (V)", ha="center", va="top", fontsize=8)
    ax.set_title("Fig 3.1: experimental apparatus for the torque-speed control loops", fontsize=10)
    return fig


def block_diagram():
    """Fig 3.2: block diagram of the throttle-torque open-loop system (Sections 3.1-3.6)."""
    fig, ax = _canvas(15, 6.2, (10.5, 4.4))
    y = 4.2
    _box(ax, 1.7, y, "actuator\n$e^{-T_a s}$,\nlimits", w=1.9, h=1.3)
    _box(ax, 4.5, y, "governor\nEqs 3.1-3.4", w=1.9, h=1.3)
    _box(ax, 7.3, y, "combustion\n$K_e e^{-T_f s}$\nEqs 3.5-3.6", w=2.1, h=1.3)
    _sum(ax, 9.4, y, signs={"left": "+", "bottom": "−"})
    _box(ax, 11.3, y, r"$\dfrac{1}{Js+B}$" + "\nEqs 3.7-3.8", w=1.9, h=1.3)
    _box(ax, 11.3, 1.4, "GE speed controller\n+ dynamometer\n$T_L = f(\\omega_{set}, \\omega)$, Eq 3.9",
         w=3.4, h=1.3)
    _box(ax, 7.3, 1.4, "load cell,\nprefilter, ADC", w=2.1, h=1.1, fc="#eef7ee")
    _arrow(ax, [(0.05, y), (0.75, y)], "$u$")
    _arrow(ax, [(2.65, y), (3.55, y)], "$x_a$")
    _arrow(ax, [(5.45, y), (6.25, y)], "$q$")
    _arrow(ax, [(8.35, y), (9.22, y)], "$T_E$")
    _arrow(ax, [(9.58, y), (10.35, y)])
    _arrow(ax, [(12.25, y), (14.7, y)], "$\\omega$")
    _arrow(ax, [(13.9, y), (13.9, 1.4), (13.0, 1.4)])
    _arrow(ax, [(14.7, 0.3), (12.4, 0.3), (12.4, 0.75)], "$\\omega_{set}$", offset=(0.6, 0.05))
    _arrow(ax, [(9.6, 1.4), (9.4, 1.4), (9.4, y - 0.18)], "$T_L$", offset=(-0.35, 0.3), label_at=1)
    _arrow(ax, [(9.4, 1.4), (8.35, 1.4)])
    _arrow(ax, [(6.25, 1.4), (5.2, 1.4)], "$T_a$ (counts)")
    _arrow(ax, [(13.9, y), (13.9, 5.3), (4.5, 5.3), (4.5, y + 0.65)], "engine speed to the governor", label_at=1,
           offset=(0, 0.05))
    ax.set_title("Fig 3.2: block diagram of the throttle-speed-load torque system", fontsize=10)
    return fig


def governor_schematic():
    """Fig 3.3: mechanical-hydraulic governor (Section 3.2, Eqs 3.1-3.4)."""
    from matplotlib.patches import Circle, Polygon, Rectangle
    fig, ax = _canvas(13, 7, (9.5, 5.1))
    # shaft and flyweights
    ax.plot([0.5, 5.2], [3.5, 3.5], color="k", lw=4)
    ax.text(0.6, 3.0, "drive from engine, $\\omega$", fontsize=9)
    for s in (+1, -1):
        ax.plot([2.0, 2.9], [3.5, 3.5 + s * 1.3], color=_C, lw=2)
        ax.add_patch(Circle((2.9, 3.5 + s * 1.3), 0.35, fc="#c9d6ea", ec=_C))
    ax.text(3.4, 5.2, "flyweights $m$, radius $r$:\n$m\\omega^2 r$", fontsize=9)
    # sliding sleeve and spring
    ax.add_patch(Rectangle((3.6, 3.1), 0.6, 0.8, fc="#eef3fb", ec=_C))
    zz = np.linspace(4.2, 6.6, 13)
    ax.plot(zz, 3.5 + 0.3 * np.array([(-1) ** i for i in range(13)]), color="k", lw=1.2)
    ax.text(4.2, 2.3, "spring $K$, damping $\\beta$,\neffective mass $m_e$", fontsize=9)
    ax.add_patch(Rectangle((6.6, 2.6), 0.25, 1.8, fc="#999", ec="k"))
    # lever from the speed-lever (throttle) position
    ax.plot([6.72, 6.72], [4.4, 6.2], color="k", lw=1.5)
    _arrow(ax, [(9.2, 6.2), (6.8, 6.2)], "speed lever $x_a$ (actuator): $F_l = K_l x_a$", offset=(0.2, 0.12))
    # metering valve
    _arrow(ax, [(3.9, 3.1), (3.9, 1.4), (7.6, 1.4)], "valve position $x$", label_at=1, offset=(0, 0.1))
    ax.add_patch(Rectangle((7.6, 0.9), 2.0, 1.0, fc="#fdf3e1", ec=_C))
    ax.text(8.6, 1.4, "metering\nvalve", ha="center", va="center", fontsize=9)
    _box(ax, 11.3, 1.4, "pump plungers\n+ distributor", w=2.4, h=1.0)
    _arrow(ax, [(9.6, 1.4), (10.1, 1.4)], "$q$", offset=(0, 0.1))
    _arrow(ax, [(12.5, 1.4), (12.95, 1.4)])
    _box(ax, 11.3, 4.0, "transfer pump\n+ regulating valve\n$P = K_t\\omega$", w=2.6, h=1.3)
    _arrow(ax, [(11.3, 3.35), (11.3, 2.6), (8.6, 2.6), (8.6, 1.9)], "$PA$ on the plunger", label_at=1,
           offset=(0, 0.1))
    ax.add_patch(Polygon([(12.95, 1.1), (12.95, 1.7), (13.0, 1.4)], fc="k"))
    ax.text(6.5, 0.2, r"$m\omega^2 r = m_e\ddot x + \beta\dot x + Kx + F_l + PA$  (3.1),   $q = K_m x$  (3.4)",
            ha="center", fontsize=10)
    ax.set_title("Fig 3.3: mechanical-hydraulic governor", fontsize=10)
    return fig


# ----------------------------------------------------------------------------- block responses
def _plant(**kw):
    from tuken.plant import EngineDynoPlant
    return EngineDynoPlant(**kw)


def actuator_response():
    """Actuator: a +100-step command (latency, 15 in/s travel), slews and the limit switches.

    Noise-free plant at 1300 rpm, zero torque.  Left: commanded and actual position.
    Right: an ``M+5`` slew from the trim point that runs into the travel limit.
    """
    import matplotlib.pyplot as plt
    p = _plant(noise=False)
    s0 = p.trim(1300.0, 0.0)
    n = 60
    t, steps = [], []
    for k in range(n):
        if k == 5:
            p.command_steps(100)
        t.append(p.t)
        steps.append(p.actuator.steps - s0)
        p.step()
    lat = p.params.act_latency_s
    q = _plant(noise=False)
    q.trim(1300.0, 0.0)
    q.slew(+1)
    tv, vv = [], []
    for k in range(int(60 / 0.02)):
        q.step()
        tv.append(q.t)
        vv.append(q.actuator.volts)
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.4))
    ax[0].step(np.array(t), np.where(np.arange(n) >= 5, 100, 0), where="post", label="command (sent at t = 0.10 s)")
    ax[0].plot(np.array(t), steps, ".-", ms=3, label="actuator position")
    ax[0].axvline(0.1 + lat, color="k", lw=0.6, ls=":")
    ax[0].text(0.1 + lat + 0.02, 20, f"latency {lat:.2f} s", fontsize=8)
    ax[0].set_xlabel("time (s)")
    ax[0].set_ylabel("steps from trim")
    ax[0].legend(fontsize=8, loc="lower right")
    ax[0].set_title("relative command +0100", fontsize=9)
    ax[1].plot(tv, vv)
    ax[1].axhline(q.actuator.v_zero - q.actuator.max_steps / q.actuator.steps_per_volt, color="r", lw=0.8, ls="--",
                  label="limit switch 1.2 V")
    ax[1].axhline(1.40, color="tab:orange", lw=0.8, ls=":", label="command limit IMAX 1.40 V")
    ax[1].set_xlabel("time (s)")
    ax[1].set_ylabel("position sensor (V)")
    ax[1].set_title(f"slew M+5 at {q.params.act_slew_steps_s:.0f} steps/s until the limit", fontsize=9)
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    return fig


def governor_response():
    """Governor: static fuel vs speed for several lever positions (droop), and the valve step.

    Static map from :meth:`Governor.static_x` of the shipped parameters; right panel: the
    metering-valve travel after a +100-step lever move at held 1300 rpm (noise-free).
    """
    import matplotlib.pyplot as plt
    p = _plant(noise=False)
    g = p.governor
    rpm = np.linspace(600, 2600, 201)
    s_idle = p.trim(1300.0, 0.0)
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.4))
    for ds in (0, 200, 400, 600, 800, 1000):
        xa = (s_idle + ds) / p.params.act_steps_per_in
        q = [min(max(g.fuel(g.static_x(r, xa)), 0.0), p.full_load_fuel(r)) for r in rpm]
        ax[0].plot(rpm, np.array(q) * p.params.ke_ftlb_mm3 - p.dyno.friction(rpm), label=f"+{ds} steps")
    ax[0].set_xlabel("engine speed (rpm)")
    ax[0].set_ylabel("steady load torque (ft-lb)")
    ax[0].set_title("governor droop lines and full-load curve", fontsize=9)
    ax[0].legend(fontsize=7, title="lever from idle trim", title_fontsize=7)
    ax[0].set_ylim(-40, 260)
    # valve step at held speed
    g.x = g.static_x(1300.0, s_idle / p.params.act_steps_per_in)
    g.v = 0.0
    x0 = g.x
    xa = (s_idle + 100) / p.params.act_steps_per_in
    t = np.arange(100) * 0.02
    xs = []
    for _ in t:
        xs.append(g.update(1300.0, xa))
    ax[1].plot(t, (x0 - np.array(xs)) * 1e3)
    ax[1].set_xlabel("time after the lever move (s)")
    ax[1].set_ylabel("valve travel toward full fuel (mm)")
    wg = p.params.gov_gear * 1300 * 2 * math.pi / 60
    keff = g.k_eff(1300.0)
    wn = math.sqrt(keff / p.params.gov_me_kg)
    zeta = p.params.gov_beta_ns_m / (2 * math.sqrt(keff * p.params.gov_me_kg))
    ax[1].set_title(f"Eq 3.1 at 1300 rpm: w_n = {wn:.1f} rad/s, zeta = {zeta:.2f} (w_g = {wg:.0f} rad/s)",
                    fontsize=9)
    fig.tight_layout()
    return fig


def firing_delay():
    """Eq 3.5 against the delays identified in Tables 6.1, 6.8, 6.9, and the cell's dead times."""
    import matplotlib.pyplot as plt

    from tuken import reference
    from tuken.plant import firing_delay_s, load_calibrated
    par = load_calibrated()
    rpm = np.linspace(800, 2400, 161)
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    ax.plot(rpm, [firing_delay_s(r) for r in rpm], label="Eq 3.5 (h = 4, e = 4): 45/N s")
    for tab, key, mk, name in (("6.8", "T_f", "o", "Table 6.8 throttle-torque"),
                               ("6.9", "T_d", "s", "Table 6.9 speed-torque")):
        rows = reference.load(tab).as_dicts()
        ax.plot([0.5 * (r["speed_low"] + r["speed_high"]) for r in rows], [r[key] for r in rows], mk + "-",
                label=name + " (identified)")
    ax.axhline(par.act_latency_s, color="tab:green", ls="--", lw=0.8,
               label=f"cell: actuator latency {par.act_latency_s:.2f} s")
    ax.axhline(par.dyno_ref_delay_s, color="tab:purple", ls="--", lw=0.8,
               label=f"cell: speed-controller reference dead time {par.dyno_ref_delay_s:.2f} s")
    ax.set_xlabel("engine speed (rpm)")
    ax.set_ylabel("delay (s)")
    ax.set_ylim(0, 0.6)
    ax.legend(fontsize=7, loc="center right")
    ax.set_title("Eq 3.5 falls with speed; the identified delays rise", fontsize=10)
    fig.tight_layout()
    return fig


def speed_loop():
    """Inertia, friction and the dynamometer speed loop: a 100 rpm reference step at fixed lever.

    Noise-free plant trimmed at 1300 rpm, zero torque; the reference steps to 1200 rpm
    (``IDENT``'s speed test) at t = 0.5 s.  Speed, load and engine torque.
    """
    import matplotlib.pyplot as plt
    p = _plant(noise=False)
    p.trim(1300.0, 0.0)
    n = 250
    ref = np.full(n, 1300.0)
    ref[25:] = 1200.0
    run = p.simulate_open_loop(np.zeros(n), ref)
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.4))
    ax[0].plot(run.time_s, ref, "k:", label="reference")
    ax[0].plot(run.time_s, run.true_speed_rpm, label="speed")
    ax[0].set_xlabel("time (s)")
    ax[0].set_ylabel("rpm")
    ax[0].legend(fontsize=8)
    ax[0].set_title(f"J = {p.params.inertia_slugft2:.3f} slug-ft^2, dyno PI kp = {p.params.dyno_kp_ftlb_rpm:.2f}, "
                    f"ki = {p.params.dyno_ki_ftlb_rpms:.2f}", fontsize=8)
    ax[1].plot(run.time_s, run.load_torque_ftlb, label="load torque T_L (true)")
    ax[1].plot(run.time_s, run.engine_torque_ftlb, label="engine torque T_E")
    ax[1].plot(run.time_s, run.torque_ftlb, label="measured (1.45 rad/s, ADC)", lw=0.8)
    ax[1].set_xlabel("time (s)")
    ax[1].set_ylabel("ft-lb")
    ax[1].legend(fontsize=8)
    ax[1].set_title("the governor answers the speed drop with more fuel", fontsize=9)
    fig.tight_layout()
    return fig


def prefilter_family(seed: int = 0, bandwidths=(1.45, 6.5, 200.0, 2000.0)):
    """The +100-step throttle test seen through each prefilter (noisy, ``seed``), 1300 rpm, zero torque."""
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 2, figsize=(10, 5.4), sharex=True)
    for a, bw in zip(ax.ravel(), bandwidths):
        p = _plant(prefilter_rad_s=bw, seed=seed)
        p.trim(1300.0, 0.0)
        n = 500
        cmd = np.zeros(n)
        cmd[250] = 100
        run = p.simulate_open_loop(cmd, 1300.0)
        a.plot(run.time_s, run.torque_ftlb, lw=0.7, label="measured")
        a.plot(run.time_s, run.load_torque_ftlb, "k", lw=1, label="true load torque")
        sd = float(np.std(run.torque_ftlb[:240] - run.load_torque_ftlb[:240]))
        a.set_title(f"prefilter {bw:g} rad/s: noise std {sd:.2f} ft-lb", fontsize=9)
        a.set_ylabel("ft-lb")
    for a in ax[1]:
        a.set_xlabel("time (s)")
    ax[0, 0].legend(fontsize=8)
    fig.suptitle(f"throttle step +100 at t = 5.02 s through the four prefilters (simulation, seed {seed})",
                 fontsize=10)
    fig.tight_layout()
    return fig


def quantisation(seed: int = 0):
    """The 12-bit converter: counts of the torque and speed channels over 1 s (``seed``, 2000 rad/s)."""
    import matplotlib.pyplot as plt

    from tuken.plant.blocks import SPEED_GAIN_RPM_PER_V, TORQUE_GAIN_FTLB_PER_V
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.2))
    for noise, style in ((False, "-"), (True, ".")):
        p = _plant(prefilter_rad_s=1.45, seed=seed, noise=noise)
        p.trim(1300.0, 10.0)
        cmd = np.zeros(50)
        cmd[5] = 5
        run = p.simulate_open_loop(cmd, 1300.0)
        lab = "with noise" if noise else "noise-free"
        ax[0].plot(run.time_s, run.torque_ftlb, style, ms=3, label=lab)
        ax[1].plot(run.time_s, run.speed_rpm, style, ms=3, label=lab)
    lsb_t = 10 / 4095 * TORQUE_GAIN_FTLB_PER_V
    lsb_s = 10 / 4095 * SPEED_GAIN_RPM_PER_V
    ax[0].set_title(f"torque: 1 count = {lsb_t:.4f} ft-lb (+5-step command)", fontsize=9)
    ax[1].set_title(f"speed: 1 count = {lsb_s:.3f} rpm", fontsize=9)
    for a in ax:
        a.set_xlabel("time (s)")
        a.legend(fontsize=8)
    ax[0].set_ylabel("ft-lb")
    ax[1].set_ylabel("rpm")
    fig.tight_layout()
    return fig


def step_test(test, kind: str = "throttle"):
    """A one-shot step record of the cell with its identified models 2 and the selected one.

    ``test``: :class:`tuken.reproduce.ch3_system_modelling.OneShotTest`; ``kind``: "throttle" (like Fig 6.1)
    or "speed" (like Fig 6.2).
    """
    import matplotlib.pyplot as plt

    from tuken.ident import step_record
    rec = test.throttle if kind == "throttle" else test.speed
    res = test.ident_throttle if kind == "throttle" else test.ident_speed
    base = float(np.mean(rec.y[:rec.step_index]))
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    ax.plot(rec.t, rec.y, ".", ms=2, color="0.5", label="measured (simulated cell)")
    show = [res.candidate(2)]
    if res.best is not None and res.best.model != 2:
        show.append(res.best)
    for c in show:
        yh = step_record(c.num, c.den, c.delay_s, amplitude=rec.amplitude, n_samples=rec.y.size,
                         step_index=rec.step_index, h=rec.h) + base
        tag = "selected, " if res.best is c else ""
        ax.plot(rec.t, yh, label=f"model {c.model} ({tag}T = {c.delay_s:.2f} s, SSE {c.sse:.0f})")
    ax.axvline((rec.step_index - 1) * rec.h, color="k", lw=0.5)
    what = "throttle +100 steps" if kind == "throttle" else "speed reference 1300 -> 1200 rpm"
    ax.set_title(f"{what} (simulation, seed {test.seed}, prefilter {test.prefilter_rad_s:g} rad/s)", fontsize=9)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("load torque (ft-lb)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def delay_sources(contrib: dict):
    """Bar chart of :func:`tuken.reproduce.ch3_system_modelling.delay_contributions`."""
    import matplotlib.pyplot as plt
    names = list(contrib)
    th = [contrib[k][0] for k in names]
    sp = [contrib[k][1] for k in names]
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(8.5, 3.6))
    ax.bar(x - 0.2, th, 0.4, label="throttle-torque")
    ax.bar(x + 0.2, sp, 0.4, label="speed-torque")
    ax.set_xticks(x, names, fontsize=8, rotation=12)
    ax.set_ylabel("identified delay, model 2 (s)")
    ax.axhspan(0.36, 0.44, color="0.9", zorder=0, label="Sec 6.1: 0.36-0.44 s")
    ax.legend(fontsize=8)
    ax.set_title("where the identified delay comes from (noise-free cell, one block changed at a time)",
                 fontsize=9)
    fig.tight_layout()
    return fig


from . import readable_figures  # noqa: E402

readable_figures(globals())
