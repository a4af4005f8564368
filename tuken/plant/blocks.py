"""The blocks of Fig 3.2 as precomputed discrete-time updates at a fixed base rate.

Every block keeps its state in plain Python floats and advances by one base period
``dt`` (0.02 s, the 50 Hz rate of the identification tests) per call, with
coefficients computed once at construction (exact zero-order-hold discretisation of
the linear parts, ``scipy.linalg.expm``).  There is no ODE solver call per sample.

Blocks (Chapter 3, Fig 3.2):

* :class:`StepMotorActuator` -- Section 3.1 and the listings' COM1 protocol: position in
  steps, relative step commands, microprocessor latency, travel limits (limit switches),
  slew moves (``M+5``/``M-5``), position-sensor voltage (490.2 steps per volt).
* :class:`Governor` -- Eqs 3.1-3.4, mechanical-hydraulic governor with the speed-squared
  flyweight force, the transfer-pump pressure force and a flyweight radius that grows
  with the valve travel (so the effective stiffness falls with speed).
* :class:`FiringDelay` -- Eq 3.5 variable transport delay.
* :class:`Combustion` -- Eq 3.6 with the engine's full-load (maximum-torque) curve and a
  lightly turbocharged part of the torque that lags the fuel.
* :class:`InertiaDyno` -- Eqs 3.7-3.9: engine+dynamometer inertia and friction, and the GE
  Siltron speed controller as a black box (reference lag, PI, current-loop lag, torque
  and power limits).
* :class:`Prefilter` -- the selectable analog prefilter of the torque channel (Section
  5.6), with filtered white measurement noise sampled exactly.
* ADC and sensor calibrations of the listings (:func:`volts_to_counts` etc.).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from tuken.cell import STEPS_PER_VOLT  # steps of the actuator per volt (``IMAX=(C-1.40)*490.2``)

__all__ = [
    "ADC_COUNTS", "counts_to_volts", "volts_to_counts", "speed_from_volts", "volts_from_speed",
    "torque_from_volts", "volts_from_torque", "speed_reference_count", "speed_from_reference_count",
    "STEPS_PER_VOLT", "firing_delay_s", "zoh", "StepMotorActuator", "Governor", "FiringDelay",
    "Combustion", "InertiaDyno", "Prefilter", "RPM_TO_RAD_S", "FTLB_TO_NM",
]

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
FTLB_TO_NM = 1.3558179483314004

# --------------------------------------------------------------------------------------
# RTI-820 converter and the listings' calibrations (ONESHOT, ENGINE, IDENT, START)
# --------------------------------------------------------------------------------------
ADC_COUNTS = 4095
SPEED_GAIN_RPM_PER_V = 491.4704
SPEED_OFFSET_RPM = 8.6656
TORQUE_GAIN_FTLB_PER_V = 48.43213
TORQUE_OFFSET_FTLB = 0.404608


def counts_to_volts(count: float) -> float:
    """12-bit converter count to volts, ``10*count/4095 - 5`` (listing).

    Parameters
    ----------
    count : float
        0..4095.

    Returns
    -------
    float
        Volts (-5..5).
    """
    return 10.0 * count / ADC_COUNTS - 5.0


def volts_to_counts(volts: float) -> int:
    """Volts to the nearest 12-bit count, saturating at 0 and 4095.

    NaN volts give count 0 (an open channel reads the bottom of the range), so that a
    broken sensor shows up as an implausible reading rather than an exception.

    Parameters
    ----------
    volts : float
        -5..5 V.

    Returns
    -------
    int
    """
    if volts != volts:
        return 0
    c = int(round((volts + 5.0) * (ADC_COUNTS / 10.0)))
    return 0 if c < 0 else (ADC_COUNTS if c > ADC_COUNTS else c)


def speed_from_volts(v: float) -> float:
    """Speed channel calibration of ``PROGRAM ENGINE``: ``491.4704*V + 8.6656`` rpm.

    ONESHOT adds a further ``+5.0`` rpm (a finding of the engineering notes); the simulated
    tachometer follows ENGINE.

    Parameters
    ----------
    v : float
        Tachometer volts.

    Returns
    -------
    float
        rpm.
    """
    return SPEED_GAIN_RPM_PER_V * v + SPEED_OFFSET_RPM


def volts_from_speed(rpm: float) -> float:
    """Inverse of :func:`speed_from_volts` (the simulated tachometer output).

    Parameters
    ----------
    rpm : float

    Returns
    -------
    float
        Volts.
    """
    return (rpm - SPEED_OFFSET_RPM) / SPEED_GAIN_RPM_PER_V


def torque_from_volts(v: float) -> float:
    """Load-cell calibration of the listings: ``48.43213*V + 0.404608`` ft-lb.

    Parameters
    ----------
    v : float
        Load-cell volts.

    Returns
    -------
    float
        ft-lb.
    """
    return TORQUE_GAIN_FTLB_PER_V * v + TORQUE_OFFSET_FTLB


def volts_from_torque(ftlb: float) -> float:
    """Inverse of :func:`torque_from_volts`.

    Parameters
    ----------
    ftlb : float

    Returns
    -------
    float
        Volts.
    """
    return (ftlb - TORQUE_OFFSET_FTLB) / TORQUE_GAIN_FTLB_PER_V


def speed_reference_count(rpm: float) -> int:
    """Analog-output count for a speed reference: ``IOUT = 4095*(245*rpm/2175)/255``.

    Truncated toward zero like the Fortran ``IOUT=REFSP`` and saturated to 0..4095
    (1.808925 counts per rpm; IDENT writes ``1.808925*1300`` directly).

    Parameters
    ----------
    rpm : float

    Returns
    -------
    int

    Raises
    ------
    ValueError
        For a non-finite reference.
    """
    if not math.isfinite(rpm):
        raise ValueError(f"speed reference must be finite, got {rpm!r}")
    c = int(4095.0 * (245.0 * rpm / 2175.0) / 255.0)
    return 0 if c < 0 else (ADC_COUNTS if c > ADC_COUNTS else c)


def speed_from_reference_count(count: int) -> float:
    """The dynamometer controller's reading of the reference output.

    Parameters
    ----------
    count : int

    Returns
    -------
    float
        rpm.
    """
    return count * 255.0 * 2175.0 / (4095.0 * 245.0)


def firing_delay_s(rpm: float, strokes: int = 4, cylinders: int = 4) -> float:
    """Eq 3.5: effective firing delay ``T_f = 60h/(2e w) + 60/(4w)``.

    For the John Deere 4276T (h = 4, e = 4) this is ``45/w``: 0.0375 s at 1200 rpm,
    0.020 s at 2200 rpm -- it *falls* with speed and is ten times smaller than the
    identified delays of Tables 6.1-6.9 (see :class:`FiringDelay`).

    Parameters
    ----------
    rpm : float
        Engine speed ``w`` (at least 100 rpm is used).
    strokes, cylinders : int
        ``h`` and ``e`` of Eq 3.5.

    Returns
    -------
    float
        Seconds.
    """
    w = max(float(rpm), 100.0)
    return 60.0 * strokes / (2.0 * cylinders * w) + 60.0 / (4.0 * w)


def zoh(A, B, dt: float):
    """Exact zero-order-hold discretisation of ``x' = A x + B u`` (the package's one state-space ZOH).

    Parameters
    ----------
    A : array_like
        ``(n, n)``.
    B : array_like
        ``(n, m)`` (a vector is a column).
    dt : float
        Sampling period (s).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``(Ad, Bd)`` = ``(e^{A dt}, int_0^dt e^{As} ds B)``.
    """
    A = np.atleast_2d(np.asarray(A, float))
    B = np.asarray(B, float).reshape(A.shape[0], -1)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A * dt
    M[:n, n:] = B * dt
    E = expm(M)
    return E[:n, :n], E[:n, n:]


# --------------------------------------------------------------------------------------
# 3.1 step-motor actuator
# --------------------------------------------------------------------------------------
class StepMotorActuator:
    """PP-125 step-motor linear actuator with its own microprocessor (Section 3.1).

    Position ``steps`` counts from the closed-rack end (positive steps open the throttle,
    the sign convention of the listings: ``+dddd`` moves toward lower sensor voltage).
    Sensor voltage ``v = v_zero - steps/490.2``.  A command received at time ``t`` takes
    effect at ``t + latency_s`` (the microprocessor's parse-and-start time); the carriage
    then moves at ``max_speed_steps_s`` (15 in/s, Table 3.1) -- practically within one
    50 Hz period for the controller's commands.  ``slew(+1|-1)`` starts a constant-speed
    move (the listings' ``M+5``/``M-5``) that runs until ``stop()`` or a limit switch;
    the limit switches at ``limit_low_v``/``limit_high_v`` (about 1.2 and 4.6 V, the
    listing's limit-switch test) stop any motion.

    Faults (for the emulator and fault tests): ``stuck`` (commands accepted, no motion),
    ``lose_small`` (probability that a command with ``|n| <= 5`` is lost, Section 5.6).

    Section 3.1 describes a linearised third-order step-motor model; at 15 in/s and
    800 steps per inch its settling is a few milliseconds, far below the 20 ms base
    period, so the motor is modelled by its latency, speed and travel limits only.

    Parameters
    ----------
    dt : float
        Base period (s; the plant's 0.02).
    latency_s : float
        Command latency (s).
    steps_per_volt, v_zero : float
        Position-sensor calibration.
    max_speed_steps_s, slew_speed_steps_s : float
        Carriage speed for moves and for slews (steps/s).
    limit_low_v, limit_high_v : float
        Limit switches (V).
    steps : float
        Initial position (steps).
    lose_small : float
        Probability of losing a command of 5 steps or less.
    rng : numpy.random.Generator, optional
        For the losses.
    """

    def __init__(self, dt: float, latency_s: float = 0.05, steps_per_volt: float = STEPS_PER_VOLT,
                 v_zero: float = 4.40, max_speed_steps_s: float = 12000.0, slew_speed_steps_s: float = 150.0,
                 limit_low_v: float = 1.2, limit_high_v: float = 4.6, steps: float = 0.0,
                 lose_small: float = 0.0, rng=None):
        if dt <= 0 or latency_s < 0 or max_speed_steps_s <= 0 or slew_speed_steps_s <= 0:
            raise ValueError("actuator: dt, speeds must be positive and latency_s >= 0")
        if not limit_low_v < limit_high_v:
            raise ValueError("actuator: limit_low_v must be below limit_high_v")
        self.dt = float(dt)
        self.latency_s = float(latency_s)
        self.steps_per_volt = float(steps_per_volt)
        self.v_zero = float(v_zero)
        self.max_step = float(max_speed_steps_s) * dt
        self.slew_step = float(slew_speed_steps_s) * dt
        # travel limits in steps (limit switches)
        self.min_steps = (v_zero - limit_high_v) * steps_per_volt
        self.max_steps = (v_zero - limit_low_v) * steps_per_volt
        self.steps = float(steps)
        self.target = float(steps)
        self.slewing = 0          # +1 opening, -1 closing, 0 idle
        self.queue: list = []     # (activation time, kind, value)
        self.limit_hit = False
        self.stuck = False
        self.lose_small = float(lose_small)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.received = 0
        self.lost = 0

    @property
    def volts(self) -> float:
        """Position-sensor voltage (V)."""
        return self.v_zero - self.steps / self.steps_per_volt

    def command(self, n: int, t: float) -> bool:
        """Relative move of ``n`` steps received at time ``t``; returns False if lost.

        Parameters
        ----------
        n : int
            Steps; positive opens.
        t : float
            Plant time (s).

        Returns
        -------
        bool
        """
        self.received += 1
        if self.lose_small > 0.0 and abs(n) <= 5 and n != 0:
            if self.lose_small >= 1.0 or self.rng.random() < self.lose_small:
                self.lost += 1
                return False
        self.queue.append((t + self.latency_s, 0, int(n)))
        return True

    def slew(self, direction: int, t: float) -> None:
        """Start a slew move (``M+5`` opens, ``M-5`` closes) after the latency.

        Parameters
        ----------
        direction : int
            +1 opens, -1 closes.
        t : float
            Plant time (s).
        """
        self.received += 1
        self.queue.append((t + self.latency_s, 1, 1 if direction > 0 else -1))

    def stop(self, t: float) -> None:
        """``@``: stop any motion (after the latency).

        Parameters
        ----------
        t : float
            Plant time (s).
        """
        self.received += 1
        self.queue.append((t + self.latency_s, 2, 0))

    def update(self, t: float) -> None:
        """Advance one base period ending at time ``t + dt`` (commands due by ``t`` apply).

        Parameters
        ----------
        t : float
            Plant time (s).
        """
        q = self.queue
        if q:
            keep = []
            for item in q:
                if item[0] <= t + 1e-12:
                    kind = item[1]
                    if kind == 0:
                        self.slewing = 0
                        self.target = self.target + item[2]
                    elif kind == 1:
                        self.slewing = item[2]
                    else:
                        self.slewing = 0
                        self.target = self.steps
                else:
                    keep.append(item)
            self.queue = keep
        if self.stuck:
            self.target = self.steps
            return
        if self.slewing:
            self.target = self.steps + self.slewing * self.slew_step
        d = self.target - self.steps
        if d != 0.0:
            if d > self.max_step:
                d = self.max_step
            elif d < -self.max_step:
                d = -self.max_step
            s = self.steps + d
            if s >= self.max_steps:
                s = self.max_steps
                self.target = s
                self.slewing = 0
                self.limit_hit = True
            elif s <= self.min_steps:
                s = self.min_steps
                self.target = s
                self.slewing = 0
                self.limit_hit = True
            self.steps = s


# --------------------------------------------------------------------------------------
# 3.2 governor
# --------------------------------------------------------------------------------------
class Governor:
    """Mechanical-hydraulic governor, Eqs 3.1-3.4, advanced exactly per base period.

    Force balance on the metering valve, ``x`` measured from the full-fuel stop toward
    shut-off (m)::

        m_e x'' + beta x' + K x = m r(x) w_g^2 - K_l x_a - A K_t w_g + F_0      (3.1-3.3)
        r(x) = r_0 + lam x,      q = K_m (x_max - x)                             (3.4)

    ``w_g`` is the governor shaft speed (rad/s, ``gear`` times the engine speed), ``x_a``
    the throttle (speed-lever) position (in).  Eq 3.4 is printed as ``q = K_m x``; with
    the signs of Eq 3.1 that would make fuel *rise* with speed (no governing action), so
    ``x`` is read as travel toward shut-off (finding).  Because the flyweights swing out
    as the valve closes (``lam > 0``), the flyweight force contributes a negative
    stiffness ``m lam w_g^2``: the effective stiffness ``K - m lam w_g^2`` falls with
    speed, so the governor's gain rises and its response slows at high speed -- the
    physical reason this model gives the gain and delay trends of Tables 6.8-6.11.

    The speed-dependent linear part is discretised exactly on a speed grid (every
    ``grid_rpm``) at construction; ``update`` looks up the nearest grid point.
    The valve stops at ``0`` and ``x_max``.

    Parameters
    ----------
    dt : float
        Base period (s; the plant's 0.02).
    m_kg, r0_m, lam, gear, me_kg, beta_ns_m, k_n_m, kl_n_in, area_m2, kt_pa_s, f0_n, km_mm3_m, x_max_m : float
        The constants of Eqs 3.1-3.4 (units in the names; see :class:`~tuken.plant.PlantParameters`).
    grid_rpm, max_rpm : float
        The speed grid of the exact discretisation (rpm).
    """

    def __init__(self, dt: float, *, m_kg: float, r0_m: float, lam: float, gear: float, me_kg: float,
                 beta_ns_m: float, k_n_m: float, kl_n_in: float, area_m2: float, kt_pa_s: float,
                 f0_n: float, km_mm3_m: float, x_max_m: float, grid_rpm: float = 10.0, max_rpm: float = 3200.0):
        self.dt = float(dt)
        self.m, self.r0, self.lam, self.gear = m_kg, r0_m, lam, gear
        self.me, self.beta, self.k = me_kg, beta_ns_m, k_n_m
        self.kl, self.area, self.kt, self.f0 = kl_n_in, area_m2, kt_pa_s, f0_n
        self.km, self.x_max = km_mm3_m, x_max_m
        self.grid_rpm = float(grid_rpm)
        n = int(max_rpm / grid_rpm) + 2
        self.table = []
        for i in range(n):
            wg = gear * i * grid_rpm * RPM_TO_RAD_S
            keff = k_n_m - m_kg * lam * wg * wg
            A = [[0.0, 1.0], [-keff / me_kg, -beta_ns_m / me_kg]]
            Ad, Bd = zoh(A, [[0.0], [1.0 / me_kg]], dt)
            self.table.append((float(Ad[0, 0]), float(Ad[0, 1]), float(Ad[1, 0]), float(Ad[1, 1]),
                               float(Bd[0, 0]), float(Bd[1, 0])))
        self.x = x_max_m
        self.v = 0.0

    def force(self, rpm: float, x_a_in: float) -> float:
        """Right-hand side of Eq 3.1 without the ``lam x`` term (N).

        Parameters
        ----------
        rpm : float
            Engine speed.
        x_a_in : float
            Speed-lever position (in).

        Returns
        -------
        float
        """
        wg = self.gear * rpm * RPM_TO_RAD_S
        return self.m * self.r0 * wg * wg - self.kl * x_a_in - self.area * self.kt * wg + self.f0

    def k_eff(self, rpm: float) -> float:
        """Effective stiffness ``K - m lam w_g^2`` (N/m) at an engine speed (rpm).

        Parameters
        ----------
        rpm : float

        Returns
        -------
        float
        """
        wg = self.gear * rpm * RPM_TO_RAD_S
        return self.k - self.m * self.lam * wg * wg

    def static_x(self, rpm: float, x_a_in: float) -> float:
        """Steady valve position (m), clipped to the stops.

        Parameters
        ----------
        rpm : float
        x_a_in : float
            Speed-lever position (in).

        Returns
        -------
        float
        """
        x = self.force(rpm, x_a_in) / self.k_eff(rpm)
        return 0.0 if x < 0.0 else (self.x_max if x > self.x_max else x)

    def fuel(self, x: float) -> float:
        """Eq 3.4 (read as travel toward shut-off): fuel per injection (mm^3/stroke).

        Parameters
        ----------
        x : float
            Valve position (m).

        Returns
        -------
        float
        """
        return self.km * (self.x_max - x)

    def update(self, rpm: float, x_a_in: float) -> float:
        """One base period with speed and lever held; returns the valve position (m).

        Parameters
        ----------
        rpm : float
        x_a_in : float
            Speed-lever position (in).

        Returns
        -------
        float
        """
        i = int(rpm / self.grid_rpm + 0.5)
        if i < 0:
            i = 0
        elif i >= len(self.table):
            i = len(self.table) - 1
        a00, a01, a10, a11, b0, b1 = self.table[i]
        f = self.force(rpm, x_a_in)
        x, v = self.x, self.v
        x, v = a00 * x + a01 * v + b0 * f, a10 * x + a11 * v + b1 * f
        if x < 0.0:
            x, v = 0.0, 0.0 if v < 0.0 else v
        elif x > self.x_max:
            x, v = self.x_max, 0.0 if v > 0.0 else v
        self.x, self.v = x, v
        return x


# --------------------------------------------------------------------------------------
# 3.3 combustion
# --------------------------------------------------------------------------------------
class FiringDelay:
    """Variable transport delay of Eq 3.5 (ring buffer, linear interpolation).

    The delay is ``scale * T_f(w) + extra_s``; with ``scale = 1`` and ``extra_s = 0`` this
    is Eq 3.5 exactly.  ``extra_s`` is the injection-system lag (pump-to-nozzle fuel line
    and the angle between metering and injection).

    Parameters
    ----------
    dt : float
        Base period (s; the plant's 0.02).
    extra_s : float
        Injection-system lag added to Eq 3.5 (s).
    scale : float
        Multiple of Eq 3.5.
    max_delay_s : float
        Length of the delay line (s).
    initial : float
        Initial content.
    """

    def __init__(self, dt: float, extra_s: float = 0.0, scale: float = 1.0, max_delay_s: float = 1.0,
                 initial: float = 0.0):
        self.dt = float(dt)
        self.extra_s = float(extra_s)
        self.scale = float(scale)
        self.n = int(max_delay_s / dt) + 3
        self.buf = [float(initial)] * self.n
        self.i = 0

    def delay_s(self, rpm: float) -> float:
        """The delay at a speed: ``scale * firing_delay_s(rpm) + extra_s``.

        Parameters
        ----------
        rpm : float

        Returns
        -------
        float
            Seconds.
        """
        return self.scale * firing_delay_s(rpm) + self.extra_s

    def reset(self, value: float) -> None:
        """Fill the delay line with one value (a steady state).

        Parameters
        ----------
        value : float
        """
        self.buf = [float(value)] * self.n

    def update(self, q: float, rpm: float) -> float:
        """Push the newest value, return the value ``delay_s(rpm)`` ago.

        Parameters
        ----------
        q : float
            Fuel per stroke now (mm^3).
        rpm : float
            Engine speed (sets the delay).

        Returns
        -------
        float
        """
        n = self.n
        self.i = (self.i + 1) % n
        buf = self.buf
        buf[self.i] = q
        d = (self.scale * firing_delay_s(rpm) + self.extra_s) / self.dt
        if d > n - 2:
            d = n - 2.0
        k = int(d)
        fr = d - k
        a = buf[(self.i - k) % n]
        b = buf[(self.i - k - 1) % n]
        return a + fr * (b - a)


class Combustion:
    """Eq 3.6 ``T_E = K_e q e^{-T_f s}`` with the full-load curve and a turbocharger lag.

    Indicated torque (ft-lb) from the delayed fuel ``q`` (mm^3/stroke): a fraction
    ``turbo_fraction`` of the torque follows the fuel through a first-order boost lag of
    ``turbo_tau_s`` (the engine is "very lightly turbocharged", Section 6.6); without the
    turbocharger that fraction is absent and the full-load fuel is lower by
    ``na_full_load_factor``.

    Parameters
    ----------
    dt : float
        Base period (s; the plant's 0.02).
    ke : float
        ``K_e`` of Eq 3.6 (ft-lb per mm^3/stroke).
    turbo_fraction : float
        Share of the torque behind the boost lag.
    turbo_tau_s : float
        Boost lag (s).
    turbocharged : bool
    """

    def __init__(self, dt: float, ke: float, turbo_fraction: float, turbo_tau_s: float, turbocharged: bool = True):
        self.ke = float(ke)
        self.turbocharged = bool(turbocharged)
        self.eps = float(turbo_fraction) if turbocharged else 0.0
        self.a = math.exp(-dt / turbo_tau_s) if turbo_tau_s > 0 else 0.0
        self.z = 0.0

    def reset(self, q: float) -> None:
        """Steady state at a fuel per stroke.

        Parameters
        ----------
        q : float
            mm^3 per stroke.
        """
        self.z = float(q)

    def update(self, q: float) -> float:
        """Parameters
        ----------
        q : float
            Delayed fuel per stroke (mm^3).

        Returns
        -------
        float
            Indicated torque (ft-lb).
        """
        z = self.z
        te = self.ke * ((1.0 - self.eps) * q + self.eps * z)
        self.z = self.a * z + (1.0 - self.a) * q
        return te


# --------------------------------------------------------------------------------------
# 3.4-3.5 inertia, friction and the dynamometer speed controller
# --------------------------------------------------------------------------------------
class InertiaDyno:
    """Eqs 3.7-3.9: ``J dw/dt = T_E - T_L - T_F``, ``T_L = f(w_set, w)``, exact ZOH.

    States: speed ``w`` (rpm), controller integral ``I`` (ft-lb), load torque ``T_L``
    (ft-lb) and the controller's filtered reference ``w_r`` (rpm)::

        J' w'   = T_E - T_L - B w - T_F0            (3.8 plus a constant friction part)
        w_r'    = (w_set - w_r) / tau_r              (reference lag of the Siltron)
        I'      = K_i (w - w_r)
        T_L'    = (K_p (w - w_r) + I - T_L) / tau_c  (armature current loop)

    ``J' = J * 2pi/60`` converts slug-ft^2 to ft-lb per rpm/s.  The load torque is
    limited to the dynamometer's absorbing/motoring capability (torque and power, Table
    3.1); while limited, the integral is frozen (anti-windup).

    Parameters
    ----------
    dt : float
        Base period (s; the plant's 0.02).
    inertia_slugft2, b_ftlb_rpm, tf0_ftlb : float
        Inertia and friction (Eqs 3.7-3.8).
    kp_ftlb_rpm, ki_ftlb_rpms, tau_c_s, tau_r_s : float
        The dynamometer controller (Eq 3.9).
    absorb_hp, motor_hp, max_torque_ftlb : float
        The dynamometer's limits (Table 3.1).
    """

    def __init__(self, dt: float, *, inertia_slugft2: float, b_ftlb_rpm: float, tf0_ftlb: float, kp_ftlb_rpm: float,
                 ki_ftlb_rpms: float, tau_c_s: float, tau_r_s: float, absorb_hp: float = 150.0,
                 motor_hp: float = 120.0, max_torque_ftlb: float = 450.0):
        self.dt = float(dt)
        self.J = inertia_slugft2 * RPM_TO_RAD_S
        self.B, self.tf0 = b_ftlb_rpm, tf0_ftlb
        self.kp, self.ki, self.tau_c, self.tau_r = kp_ftlb_rpm, ki_ftlb_rpms, tau_c_s, tau_r_s
        self.absorb_hp, self.motor_hp, self.max_torque = absorb_hp, motor_hp, max_torque_ftlb
        J = self.J
        A = np.array([[-self.B / J, 0.0, -1.0 / J, 0.0],
                      [ki_ftlb_rpms, 0.0, 0.0, -ki_ftlb_rpms],
                      [kp_ftlb_rpm / tau_c_s, 1.0 / tau_c_s, -1.0 / tau_c_s, -kp_ftlb_rpm / tau_c_s],
                      [0.0, 0.0, 0.0, -1.0 / tau_r_s]])
        B = np.array([[1.0 / J, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 1.0 / tau_r_s]])
        self.A, self.Bc = A, B
        Ad, Bd = zoh(A, B, dt)
        self.Ad = [[float(v) for v in row] for row in Ad]
        self.Bd = [[float(v) for v in row] for row in Bd]
        self.w = 0.0
        self.I = 0.0
        self.tl = 0.0
        self.wr = 0.0

    def friction(self, rpm: float) -> float:
        """Friction torque ``T_F = T_F0 + B w`` (ft-lb) for w > 0 (Eq 3.7).

        Parameters
        ----------
        rpm : float

        Returns
        -------
        float
        """
        return self.tf0 + self.B * rpm

    def limits(self, rpm: float) -> tuple[float, float]:
        """(most negative, most positive) load torque the dynamometer can produce (ft-lb).

        Parameters
        ----------
        rpm : float

        Returns
        -------
        (float, float)
        """
        w = max(abs(rpm), 300.0)
        lo = -min(self.max_torque, 5252.0 * self.motor_hp / w)
        hi = min(self.max_torque, 5252.0 * self.absorb_hp / w)
        return lo, hi

    def set_state(self, w: float, wr: float, tl: float) -> None:
        """Set the state: speed, reference speed and load torque (the controller's integral follows).

        Parameters
        ----------
        w, wr : float
            Speed and delayed reference speed (rpm).
        tl : float
            Load torque (ft-lb).
        """
        self.w, self.wr, self.tl = float(w), float(wr), float(tl)
        self.I = float(tl) - self.kp * (w - wr)

    def update(self, te: float, wset: float) -> None:
        """One base period (Eqs 3.7-3.9, exact ZOH), the load torque held within :meth:`limits`.

        Parameters
        ----------
        te : float
            Engine torque (ft-lb).
        wset : float
            Speed reference (rpm).
        """
        a, b = self.Ad, self.Bd
        w, I, tl, wr = self.w, self.I, self.tl, self.wr
        # constant friction part acts only while turning (no static motoring at rest)
        u0 = te - (self.tf0 if w > 1.0 else 0.0)
        nw = a[0][0] * w + a[0][1] * I + a[0][2] * tl + a[0][3] * wr + b[0][0] * u0 + b[0][1] * wset
        nI = a[1][0] * w + a[1][1] * I + a[1][2] * tl + a[1][3] * wr + b[1][0] * u0 + b[1][1] * wset
        ntl = a[2][0] * w + a[2][1] * I + a[2][2] * tl + a[2][3] * wr + b[2][0] * u0 + b[2][1] * wset
        nwr = a[3][0] * w + a[3][1] * I + a[3][2] * tl + a[3][3] * wr + b[3][0] * u0 + b[3][1] * wset
        lo, hi = self.limits(nw)
        if ntl > hi:
            ntl, nI = hi, I
        elif ntl < lo:
            ntl, nI = lo, I
        if nw < 0.0:
            nw = 0.0
        self.w, self.I, self.tl, self.wr = nw, nI, ntl, nwr


# --------------------------------------------------------------------------------------
# 5.6 torque prefilter and measurement noise
# --------------------------------------------------------------------------------------
class Prefilter:
    """First-order analog prefilter of bandwidth ``w_b`` (rad/s) with white sensor noise.

    The load cell signal plus white noise of one-sided density ``noise_density``
    (ft-lb/sqrt(Hz)) passes the filter; the filtered noise is an Ornstein-Uhlenbeck
    process whose samples are generated exactly (stationary std
    ``noise_density * sqrt(w_b/4)``), so wider filters pass more noise and aliasing is
    represented correctly.  The signal part is advanced by exact ZOH.

    Parameters
    ----------
    dt : float
        Base period (s; the plant's 0.02).
    bandwidth_rad_s : float
        ``w_b`` (rad/s), > 0.
    noise_density : float
        One-sided density of the sensor noise (ft-lb/sqrt(Hz)).

    Raises
    ------
    ValueError
        For a bandwidth that is not positive.
    """

    BANDWIDTHS = (1.45, 6.5, 200.0, 2000.0)

    def __init__(self, dt: float, bandwidth_rad_s: float, noise_density: float = 0.0):
        if not (bandwidth_rad_s > 0 and math.isfinite(bandwidth_rad_s)):
            raise ValueError(f"prefilter bandwidth must be positive rad/s, got {bandwidth_rad_s!r}")
        self.w = float(bandwidth_rad_s)
        self.a = math.exp(-self.w * dt)
        self.sigma = float(noise_density) * math.sqrt(self.w / 4.0)
        self.gn = self.sigma * math.sqrt(1.0 - self.a * self.a)
        self.y = 0.0
        self.n = 0.0

    def reset(self, value: float) -> None:
        """Steady state at a torque.

        Parameters
        ----------
        value : float
            ft-lb.
        """
        self.y = float(value)

    def update(self, x: float, white: float) -> float:
        """Advance one period with input ``x`` and one standard normal ``white``.

        Parameters
        ----------
        x : float
            Load torque (ft-lb).
        white : float
            One standard normal sample (the measurement noise).

        Returns
        -------
        float
            The prefiltered measurement (ft-lb).
        """
        self.y = self.a * self.y + (1.0 - self.a) * x
        self.n = self.a * self.n + self.gn * white
        return self.y + self.n
