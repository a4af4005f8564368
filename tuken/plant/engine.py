"""The engine-dynamometer plant of Fig 3.2: parameters, one fixed-rate step, vector runs.

:class:`PlantParameters` holds every physical parameter with its unit; the defaults are
the calibrated values shipped in ``tuken/data/cell_calibrated.json`` when that file is
present (see :mod:`tuken.plant.calibrate`), else the plausible starting values below.

:class:`EngineDynoPlant` advances all blocks of :mod:`tuken.plant.blocks` by one 50 Hz
base period per :meth:`~EngineDynoPlant.step`.  Inputs: relative actuator commands,
slew/stop commands and the speed-reference count; outputs: the three converter counts
(speed, torque, actuator position) that a data-acquisition board would read, and the
true internal signals for analysis.

Signal flow within one period (Fig 3.2): actuator -> governor (Eqs 3.1-3.4, with the
speed of the start of the period) -> fuel -> firing delay (Eq 3.5) -> combustion (Eq
3.6, full-load curve, turbo lag) -> inertia, friction and dynamometer controller (Eqs
3.7-3.9) -> load cell, prefilter, noise, 12-bit converter.

Why the idle step records look second order (the identification fingerprint)
----------------------------------------------------------------------------
The cell is calibrated so that the listing's own identification of its ``IDENT`` records
(``identify_step(method="pmf-1991")``: ``parest``/``tmodel1-6``) behaves as it did on the
engine (:data:`tuken.plant.calibrate.FINGERPRINT`, checked by
:func:`tuken.ident.calibration.fingerprint`): second-order models win the least-SSE search,
model 6 does not, the delays are 0.36-0.44 s and the residual SSE is of the printed size
(Tables 6.1-6.4, B.1-B.2).  Four parts of the model decide it; each is set by a physical
argument, none from a closed-loop result:

* **Noise spectrum.** Most of the torque channel's noise is white at the converter input
  (``adc_noise_ftlb``): the prefilter sits at the load-cell amplifier, and the line from
  there to the RTI-820 board picks up broadband interference (the thyristor drive of the
  DC dynamometer, the PC itself) that nothing filters before the converter; sampled at 50 Hz
  it is white.  The load-cell noise ahead of the prefilter (``torque_noise_ftlb_rthz``) and
  the cycle-to-cycle combustion torque (``combustion_noise_ftlb``, smoothed by the inertia
  and the speed loop) are small.  Noise that has passed the 1.45 rad/s prefilter wanders
  with a 0.7-s correlation time; over the 4.4-s ``parest`` window the third-order models
  with zeros fit that wander, and model 6 wins nearly every test -- which it never did on
  the engine, whose selected-model SSEs (316-393 and 149-288 over some 200 samples) are
  those of a broadband noise of about 1 ft-lb.
* **Dynamometer speed controller.** The PI controller's zero (``K_i/K_p`` = 1.52 rad/s,
  integral time 0.66 s) sits next to the prefilter pole (1.45 rad/s), and the reference
  lag (``dyno_tau_r_s`` = 0.64 s) next to the zero ``K_g/J'`` that the governor droop puts
  into the speed path (1.6 rad/s).  So each path's three slow poles (prefilter and speed
  loop) and its zero nearly cancel to a second-order response.  The engine's own
  third-order fits show such near-cancelling pairs: a pole at -1.03 beside a zero at -1.47
  (Table 6.2, case 5), -0.48 beside -0.54 (Table 6.4, case 5), -1.13 beside -1.29
  (case 6).  With the integral time far from the prefilter's time constant (the earlier
  calibration: zero at 3.5 rad/s) the records are third order and models 5-6 win.
* **Turbocharger.** The boost lag acts on a share of the torque that grows with the boost
  built (:class:`~tuken.plant.blocks.Combustion`): near idle and no load the turbine does
  not spin up.  A constant 10 % share with a 1-s lag added a slow tail to the idle step
  records that no second-order model fits.
* **Governor.** The flyweight governor is damped (``gov_beta_ns_m`` = 85 N s/m with
  ``gov_me_kg`` = 2 kg and ``gov_k_n_m`` = 2000 N/m: damping ratio 0.68 at 5 Hz; the
  sleeve moves in the pump's fuel), so the rack does not ring; the earlier calibration had
  traded a lightly damped 3-Hz governor mode (damping 0.14) for lag.

What remains off (the fingerprint's failing items, reported by
:func:`~tuken.ident.calibration.fingerprint`): the model-2 damping of the cell's records
is about 1.2 (throttle) and 1.1 (speed) against the engine's 0.89 and 0.66, and model 6
still wins a third or more of the idle records.  A less damped speed loop brings the
damping to the printed values but makes the records third order again (model 6 in nine of
ten), so the cell keeps the second-order records.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .blocks import (
    Combustion,
    FiringDelay,
    Governor,
    InertiaDyno,
    Prefilter,
    StepMotorActuator,
    speed_from_reference_count,
    speed_reference_count,
    volts_from_speed,
    volts_from_torque,
    volts_to_counts,
)
from .parameters import PlantParameters, load_calibrated  # noqa: F401  (re-exported)

__all__ = ["PlantParameters", "EngineDynoPlant", "OpenLoopRun", "load_calibrated", "DT"]

#: base period of the simulator (s): the 50 Hz rate of the identification tests
DT = 0.02

#: full-load (maximum) torque curve of the turbocharged engine, (rpm, ft-lb): Table 3.1
#: gives 230 ft-lb at 1500 rpm and 78 BHP (186 ft-lb at 2200 rpm); other points plausible.
FULL_LOAD_RPM = (600.0, 900.0, 1200.0, 1500.0, 1800.0, 2200.0, 2400.0, 2600.0)
FULL_LOAD_FTLB = (120.0, 180.0, 215.0, 230.0, 222.0, 186.0, 120.0, 0.0)


@dataclass(frozen=True, eq=False)
class OpenLoopRun:
    """Result of :meth:`EngineDynoPlant.simulate_open_loop` (one row per 50 Hz period).

    ``time_s``; measured ``speed_rpm``, ``torque_ftlb``, ``actuator_volts`` (through the
    converter); true ``load_torque_ftlb``, ``engine_torque_ftlb``, ``true_speed_rpm``,
    ``fuel_mm3``, ``actuator_steps``.
    """

    time_s: np.ndarray
    speed_rpm: np.ndarray
    torque_ftlb: np.ndarray
    actuator_volts: np.ndarray
    load_torque_ftlb: np.ndarray
    engine_torque_ftlb: np.ndarray
    true_speed_rpm: np.ndarray
    fuel_mm3: np.ndarray
    actuator_steps: np.ndarray

    def plot(self):
        """Speed, load torque and actuator position of the run against time.

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(3, 1, sharex=True, figsize=(8, 6))
        ax[0].plot(self.time_s, self.speed_rpm)
        ax[0].set_ylabel("speed (rpm)")
        ax[1].plot(self.time_s, self.torque_ftlb, label="measured")
        ax[1].plot(self.time_s, self.load_torque_ftlb, label="true load")
        ax[1].set_ylabel("torque (ft-lb)")
        ax[1].legend()
        ax[2].plot(self.time_s, self.actuator_volts)
        ax[2].set_ylabel("actuator (V)")
        ax[2].set_xlabel("time (s)")
        fig.tight_layout()
        return fig


class EngineDynoPlant:
    """The simulated engine and dynamometer (Fig 3.2), advanced at the 50 Hz base rate.

    Parameters
    ----------
    params : :class:`PlantParameters` (default: the shipped calibration).
    prefilter_rad_s : torque prefilter bandwidth (1.45, 6.5, 200 or 2000 rad/s, Section
        5.6; any positive value is accepted).
    turbocharged : False removes the turbocharger (Section 6.6).
    seed : seed of the noise generator (``numpy.random.default_rng``).
    noise : False makes all measurements noise-free (converter quantisation remains).

    Time ``t`` is the end of the last completed period.  Commands are timestamped with
    the current ``t`` and act after the actuator latency.
    """

    _CHUNK = 4096

    def __init__(self, params: PlantParameters | None = None, prefilter_rad_s: float = 1.45,
                 turbocharged: bool = True, seed: int | None = 0, noise: bool = True, lose_small: float = 0.0):
        p = load_calibrated() if params is None else params
        if not isinstance(p, PlantParameters):
            raise TypeError(f"params must be PlantParameters, got {type(p).__name__}")
        self.params = p
        self.dt = DT
        self.prefilter_rad_s = float(prefilter_rad_s)
        self.turbocharged = bool(turbocharged)
        self.seed = seed
        self.noise = bool(noise)
        self.rng = np.random.default_rng(seed)
        self.actuator = StepMotorActuator(
            DT, latency_s=p.act_latency_s, v_zero=p.act_v_zero,
            max_speed_steps_s=p.act_max_speed_in_s * p.act_steps_per_in, slew_speed_steps_s=p.act_slew_steps_s,
            lose_small=lose_small, rng=np.random.default_rng(None if seed is None else seed + 7919))
        self.governor = Governor(DT, m_kg=p.gov_m_kg, r0_m=p.gov_r0_m, lam=p.gov_lam, gear=p.gov_gear,
                                 me_kg=p.gov_me_kg, beta_ns_m=p.gov_beta_ns_m, k_n_m=p.gov_k_n_m,
                                 kl_n_in=p.gov_kl_n_in, area_m2=p.gov_area_m2, kt_pa_s=p.gov_kt_pa_s,
                                 f0_n=p.gov_f0_n, km_mm3_m=p.gov_km_mm3_m, x_max_m=p.gov_x_max_m)
        self.delay = FiringDelay(DT, extra_s=p.injection_lag_s, scale=p.firing_delay_scale)
        rated = FULL_LOAD_RPM.index(2200.0)
        boost_q = (FULL_LOAD_FTLB[rated] + p.friction_t0_ftlb + p.friction_b_ftlb_rpm * 2200.0) / p.ke_ftlb_mm3
        self.combustion = Combustion(DT, p.ke_ftlb_mm3, p.turbo_fraction, p.turbo_tau_s, turbocharged,
                                     boost_fuel_mm3=boost_q)
        self.dyno = InertiaDyno(DT, inertia_slugft2=p.inertia_slugft2, b_ftlb_rpm=p.friction_b_ftlb_rpm,
                                tf0_ftlb=p.friction_t0_ftlb, kp_ftlb_rpm=p.dyno_kp_ftlb_rpm,
                                ki_ftlb_rpms=p.dyno_ki_ftlb_rpms, tau_c_s=p.dyno_tau_c_s, tau_r_s=p.dyno_tau_r_s)
        self.prefilter = Prefilter(DT, self.prefilter_rad_s, p.torque_noise_ftlb_rthz if noise else 0.0)
        fl = np.asarray(FULL_LOAD_FTLB) * (1.0 if turbocharged else p.na_full_load_factor)
        self._fl_rpm = FULL_LOAD_RPM
        self._fl_q = tuple(float(v) for v in (fl + p.friction_t0_ftlb + p.friction_b_ftlb_rpm * np.asarray(FULL_LOAD_RPM))
                           / p.ke_ftlb_mm3)
        self._cn_a = math.exp(-DT / p.combustion_noise_tau_s)
        self._cn_g = (p.combustion_noise_ftlb if noise else 0.0) * math.sqrt(1 - self._cn_a ** 2)
        self._cn = 0.0
        self._noise_buf: list = []
        self._noise_i = 0
        self.t = 0.0
        self.ref_count = 0
        self.wset = 0.0
        d_ref = p.dyno_ref_delay_s / DT
        self._ref_n = int(d_ref)
        self._ref_frac = d_ref - self._ref_n
        self._ref_on = p.dyno_ref_delay_s > 0
        self._ref_buf = [0.0] * (self._ref_n + 2)
        self._ref_i = 0
        self.te = 0.0
        self.q = 0.0
        self.torque_override = None     # fault injection: a value (e.g. nan) replaces the load-cell reading
        self.tq_meas = 0.0
        self._update_outputs()

    # ------------------------------------------------------------------ helpers
    def _normal(self) -> float:
        if self._noise_i >= len(self._noise_buf):
            self._noise_buf = self.rng.standard_normal(self._CHUNK).tolist()
            self._noise_i = 0
        v = self._noise_buf[self._noise_i]
        self._noise_i += 1
        return v

    def full_load_fuel(self, rpm: float) -> float:
        """Largest fuel per stroke the full-load stop allows at a speed.

        Parameters
        ----------
        rpm : float

        Returns
        -------
        float
            mm^3 per stroke.
        """
        xs, ys = self._fl_rpm, self._fl_q
        if rpm <= xs[0]:
            return ys[0]
        for i in range(1, len(xs)):
            if rpm <= xs[i]:
                f = (rpm - xs[i - 1]) / (xs[i] - xs[i - 1])
                return ys[i - 1] + f * (ys[i] - ys[i - 1])
        return ys[-1]

    def lever_in(self, steps: float | None = None) -> float:
        """Throttle (speed-lever) position for an actuator position.

        Parameters
        ----------
        steps : float, optional
            Actuator steps (default: the actuator's present position).

        Returns
        -------
        float
            Inches.
        """
        s = self.actuator.steps if steps is None else steps
        return s / self.params.act_steps_per_in

    def _update_outputs(self) -> None:
        d = self.dyno
        torque_v = volts_from_torque(self.tq_meas if self.torque_override is None else self.torque_override)
        sp = d.w + (self.params.speed_noise_rpm * self._normal() if self.noise and self.params.speed_noise_rpm else 0.0)
        self.counts = (volts_to_counts(volts_from_speed(sp)), volts_to_counts(torque_v),
                       volts_to_counts(self.actuator.volts))

    # ------------------------------------------------------------------ inputs
    def command_steps(self, n: int) -> bool:
        """Relative actuator command.

        Parameters
        ----------
        n : int
            Steps; positive opens.

        Returns
        -------
        bool
            False if the actuator lost it (the serial-loss fault of Section 5.6).
        """
        return self.actuator.command(int(n), self.t)

    def slew(self, direction: int) -> None:
        """Slew the actuator (``M+5`` / ``M-5``) until stopped.

        Parameters
        ----------
        direction : int
            +1 opens, -1 closes.
        """
        self.actuator.slew(direction, self.t)

    def stop_actuator(self) -> None:
        self.actuator.stop(self.t)

    def write_speed_count(self, count: int) -> None:
        """The analog output to the dynamometer controller.

        Parameters
        ----------
        count : int
            0..4095 counts.

        Raises
        ------
        ValueError
            For a count outside 0..4095.
        """
        c = int(count)
        if not 0 <= c <= 4095:
            raise ValueError(f"speed-reference count must lie in 0..4095, got {count!r}")
        self.ref_count = c
        self.wset = speed_from_reference_count(c)

    def set_speed_reference(self, rpm: float) -> None:
        """Speed reference through the listing's output calibration (:func:`~tuken.plant.blocks.speed_reference_count`).

        Parameters
        ----------
        rpm : float
        """
        self.write_speed_count(speed_reference_count(rpm))

    # ------------------------------------------------------------------ dynamics
    def step(self) -> None:
        """Advance one 50 Hz base period."""
        t = self.t
        act = self.actuator
        act.update(t)
        d = self.dyno
        w = d.w
        x = self.governor.update(w, act.steps / self.params.act_steps_per_in)
        q = self.governor.fuel(x)
        qmax = self.full_load_fuel(w)
        if q > qmax:
            q = qmax
        elif q < 0.0:
            q = 0.0
        if w < 50.0:
            q = 0.0                       # not running: no injection below cranking speed
        self.q = q
        qd = self.delay.update(q, w)
        te = self.combustion.update(qd)
        if self.noise and self._cn_g:
            self._cn = self._cn_a * self._cn + self._cn_g * self._normal()
            te += self._cn
        self.te = te
        d.update(te, self._reference_delayed())
        tq = self.prefilter.update(d.tl, self._normal() if self.noise else 0.0)
        if self.noise and self.params.adc_noise_ftlb:
            tq += self.params.adc_noise_ftlb * self._normal()   # white at the converter input
        self.tq_meas = tq
        self.t = t + self.dt
        self._update_outputs()

    def _reference_delayed(self) -> float:
        """Push this period's speed reference and return it as the dynamometer controller
        sees it, after the (fractional) dead time of its reference input."""
        if not self._ref_on:
            return self.wset
        buf = self._ref_buf
        nb = len(buf)
        self._ref_i = (self._ref_i + 1) % nb
        buf[self._ref_i] = self.wset
        a = buf[(self._ref_i - self._ref_n) % nb]
        return a + self._ref_frac * (buf[(self._ref_i - self._ref_n - 1) % nb] - a)

    def advance(self, seconds: float) -> None:
        """Advance by a whole number of 50 Hz base periods (rounded up; at least zero).

        Parameters
        ----------
        seconds : float
        """
        n = int(math.ceil(seconds / self.dt - 1e-9))
        for _ in range(max(n, 0)):
            self.step()

    # ------------------------------------------------------------------ operating points
    def steady_torque(self, rpm: float, steps: float) -> float:
        """Steady load torque at a held speed and actuator position (static model).

        Parameters
        ----------
        rpm : float
        steps : float
            Actuator position (steps).

        Returns
        -------
        float
            ft-lb.
        """
        g = self.governor
        x = g.static_x(rpm, steps / self.params.act_steps_per_in)
        q = min(max(g.fuel(x), 0.0), self.full_load_fuel(rpm))
        return self.params.ke_ftlb_mm3 * q - self.dyno.friction(rpm)

    def trim(self, rpm: float, torque_ftlb: float = 0.0) -> float:
        """Put the plant in steady state at a speed and load torque.

        The actuator position is found by bisection on the static model and all states
        (governor, delay line, turbo, dynamometer integral, prefilter) are set to the
        equilibrium; the speed reference is set to ``rpm`` (through the output count).

        Parameters
        ----------
        rpm : float
        torque_ftlb : float
            Load torque (ft-lb).

        Returns
        -------
        float
            The actuator position (steps).

        Raises
        ------
        ValueError
            If the torque is not reachable at that speed.
        """
        self.set_speed_reference(rpm)
        rpm = self.wset
        act = self.actuator
        lo, hi = act.min_steps, act.max_steps
        tlo, thi = self.steady_torque(rpm, lo), self.steady_torque(rpm, hi)
        if not tlo <= torque_ftlb <= thi:
            raise ValueError(f"load torque {torque_ftlb} ft-lb is not reachable at {rpm:.0f} rpm "
                             f"(range {tlo:.1f}..{thi:.1f})")
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if self.steady_torque(rpm, mid) < torque_ftlb:
                lo = mid
            else:
                hi = mid
        steps = 0.5 * (lo + hi)
        act.steps = act.target = steps
        act.queue.clear()
        act.slewing = 0
        g = self.governor
        g.x = g.static_x(rpm, steps / self.params.act_steps_per_in)
        g.v = 0.0
        q = min(max(g.fuel(g.x), 0.0), self.full_load_fuel(rpm))
        self.q = q
        self.delay.reset(q)
        self.combustion.reset(q)
        te = self.params.ke_ftlb_mm3 * q
        self.te = te
        tl = te - self.dyno.friction(rpm)
        self.dyno.set_state(rpm, rpm, tl)
        self._ref_buf = [rpm] * (self._ref_n + 2)
        self.prefilter.reset(tl)
        self.tq_meas = tl
        self._update_outputs()
        return steps

    # ------------------------------------------------------------------ vectorised path
    def simulate_open_loop(self, commands, speed_ref_rpm) -> OpenLoopRun:
        """Run open loop: ``commands[k]`` relative steps and ``speed_ref_rpm[k]`` at period k.

        The command of period k is issued at the start of the period; outputs are those at the
        end of it.  This is the fast path for long runs: one tight loop, no per-sample Python
        objects.

        Parameters
        ----------
        commands : array_like
            One relative command (steps) per 50 Hz period.
        speed_ref_rpm : float or array_like
            Speed reference per period (a scalar is broadcast).

        Returns
        -------
        OpenLoopRun

        Raises
        ------
        ValueError
            For non-finite commands or references.
        """
        cmd = np.asarray(commands, dtype=float).ravel()
        ref = np.broadcast_to(np.asarray(speed_ref_rpm, dtype=float), cmd.shape).ravel()
        if not np.all(np.isfinite(cmd)) or not np.all(np.isfinite(ref)):
            raise ValueError("commands and speed references must be finite")
        n = cmd.size
        out = np.empty((9, n))
        cmd_l = cmd.astype(int).tolist()
        ref_c = [speed_reference_count(r) for r in ref.tolist()]
        step = self.step
        act = self.actuator
        d = self.dyno
        last_c = None
        for k in range(n):
            c = cmd_l[k]
            if c:
                act.command(c, self.t)
            rc = ref_c[k]
            if rc != last_c:
                self.write_speed_count(rc)
                last_c = rc
            step()
            cs = self.counts
            out[0, k] = self.t
            out[1, k] = cs[0]
            out[2, k] = cs[1]
            out[3, k] = cs[2]
            out[4, k] = d.tl
            out[5, k] = self.te
            out[6, k] = d.w
            out[7, k] = self.q
            out[8, k] = act.steps
        from .blocks import speed_from_volts, torque_from_volts
        v = lambda c: 10.0 * c / 4095.0 - 5.0   # noqa: E731
        return OpenLoopRun(out[0], speed_from_volts(v(out[1])), torque_from_volts(v(out[2])), v(out[3]),
                           out[4], out[5], out[6], out[7], out[8])

    def describe(self) -> dict:
        """Returns
        -------
        dict
            The plant's options, seed and parameters.
        """
        return {"cell": "EngineDynoPlant", "prefilter_rad_s": self.prefilter_rad_s,
                "turbocharged": self.turbocharged, "seed": self.seed, "noise": self.noise,
                "parameters": self.params.as_dict()}
