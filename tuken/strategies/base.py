"""Common machinery of the four control strategies of Chapter 6.

A strategy is prepared once on a test cell (step tests, identification, design -- or
nothing, for the fixed controller) and then asked for one control action per control
period by :func:`tuken.run.run_cycle`.  Everything a strategy needs from the cell during
the cycle comes in a :class:`tuken.cell.Measurement`; everything it decides goes out as a
:class:`Action`.

Timing (``PROGRAM ONESHOT`` / ``PROGRAM ENGINE``): each second of the cycle is split
into ``periods_per_second`` control periods of ``h = 1/periods_per_second`` s; in each
period the cell is read ``reads_per_period`` times at equal spacing (1 for ONESHOT,
10 -- i.e. 50 Hz -- for ENGINE's estimator); the control action is computed right
after the first read of the period; the speed reference of second ``j`` is sent to
the dynamometer controller in period ``speed_output_period`` (ONESHOT: ``KDEL``,
ENGINE: 2), and the measurement recorded for second ``j`` is the read of that period.

Actuator convention: the controller output ``u`` is the throttle-actuator position in
actuator counts relative to the position at the start of the cycle (the listing's
``CON``); the cell is sent relative integer steps (``ISTEP``).  Position limits follow
the listing: a step may move the measured position voltage ``C`` only inside
``[c_low, c_high]`` (ONESHOT 1.40-4.40 V, ENGINE 1.40-4.00 V), ``counts_per_volt``
(490.2) counts per volt, a positive step lowering ``C``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tuken.cell import Measurement

__all__ = ["Action", "Timing", "Strategy", "control_timing", "ActuatorLimits", "LostCommandMonitor",
           "RSTLaw", "interp_poly_sets", "STRATEGY_NAMES"]

STRATEGY_NAMES = ("one-shot", "one-shot-cancel", "gain-scheduling", "adaptive", "fixed")


# --------------------------------------------------------------------------------------
# data passed between the run loop and a strategy (the read is a tuken.cell.Measurement)
# --------------------------------------------------------------------------------------
@dataclass
class Action:
    """What a strategy decides in one control period.

    ``u``: absolute actuator command (counts from the cycle start, after limits);
    ``u_unlimited``: before limits; ``abort``: stop the run (with ``reason``).
    ``params``: the controller/estimator parameters worth recording this period
    (name -> float); ``fallback``: a reason string if a fallback was used this period.
    """
    u: float
    u_unlimited: float
    abort: bool = False
    reason: str = ""
    params: dict = field(default_factory=dict)
    fallback: str = ""


@dataclass(frozen=True)
class Timing:
    """Control timing of a strategy (see module docstring)."""
    periods_per_second: int
    reads_per_period: int = 1
    speed_output_period: int = 0
    delay_periods: int = 0

    def __post_init__(self):
        if self.periods_per_second < 1 or self.reads_per_period < 1:
            raise ValueError("periods_per_second and reads_per_period must be >= 1")
        if not 0 <= self.speed_output_period < self.periods_per_second:
            raise ValueError("speed_output_period must lie in [0, periods_per_second)")

    @property
    def h(self) -> float:
        """Control period (s)."""
        return 1.0 / self.periods_per_second

    @property
    def read_dt(self) -> float:
        return self.h / self.reads_per_period


def control_timing(kp: int, table: str = "extended") -> tuple[int, int]:
    """Control frequency and Smith-predictor delay from the estimated delay (``KDEL``/``FSAMPLE``).

    The table is the one at the start of ``PROGRAM ONESHOT``: the period is chosen so that
    ``KDEL`` control periods are closest to the delay, with 4-7 Hz the allowed rates.

    Finding: the listing's periods are 1/7 .. 1/4 s = 0.143-0.25 s, not the 0.15-0.30 s
    stated in Section 5.6; and the table is undefined for ``kp < 1`` (we use 5 Hz,
    ``kdel = 0``) and stops at ``kp = 29`` (0.58 s); longer delays keep 5 Hz with
    ``kdel = 3`` in the listing, which no longer matches the delay -- here ``kdel`` is
    then ``round(kp*0.02*5)`` instead (documented difference).

    Parameters
    ----------
    kp : int
        Estimated throttle-torque delay in 50 Hz samples (0.02 s each).
    table : str
        ``"extended"`` (the difference above) or ``"listing"`` (``kdel = 3`` for every
        ``kp >= 26``: the strategies' default configuration, :mod:`tuken.strategies.config`).

    Returns
    -------
    (int, int)
        ``(fsample, kdel)``: control rate (Hz) and delay (control periods).

    Raises
    ------
    ValueError
        For an unknown table.
    """
    if table not in ("extended", "listing"):
        raise ValueError(f"table must be 'extended' or 'listing', got {table!r}")
    kp = int(kp)
    if kp < 6:
        return 5, 0
    rows = ((6, 7, 1), (8, 6, 1), (10, 5, 1), (12, 4, 1), (14, 7, 2), (16, 6, 2),
            (19, 5, 2), (23, 4, 2), (26, 6, 3), (29, 5, 3))
    fs, kdel = 5, 0
    for lo, f, k in rows:
        if kp >= lo:
            fs, kdel = f, k
    if kp > 32 and table == "extended":
        kdel = int(round(kp * 0.02 * fs))
    return fs, kdel


# --------------------------------------------------------------------------------------
# actuator limits
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ActuatorLimits:
    """Position limits of the listing: ``IMAX=(C-c_low)*k``, ``IMIN=(C-c_high)*k``.

    ``trip_low``/``trip_high``: the limit-switch window of ``C`` outside which the run
    is stopped (ONESHOT 1.20/4.60 V, ENGINE 0.80/4.80 V).
    """
    c_low: float = 1.40
    c_high: float = 4.40
    counts_per_volt: float = 490.2
    trip_low: float = 1.20
    trip_high: float = 4.60

    def step_bounds(self, position_v: float) -> tuple[float, float]:
        """Allowed relative step ``(IMIN, IMAX)`` at a measured position.

        Parameters
        ----------
        position_v : float
            Position voltage ``C`` (V).

        Returns
        -------
        (float, float)
            Counts.
        """
        k = self.counts_per_volt
        return (position_v - self.c_high) * k, (position_v - self.c_low) * k

    def bounds(self, position_v: float, u_prev: float, c_start: float | None) -> tuple[float, float]:
        """Absolute limits on the command ``u`` (counts from the cycle start).

        ``IMAX``/``IMIN`` of the listing are taken from the measured position ``C``; with
        the actuator's command latency (0.28 s on the simulated cell, more than one
        control period) ``C`` does not yet show the commands in flight, and a burst of
        closing commands ran the carriage into the limit switch.  Here the limits are
        taken from the more restrictive of the measured position and the commanded one
        (``c_start - u_prev/k``, when the start position ``c_start`` is known).

        Parameters
        ----------
        position_v : float
            Measured position voltage (V).
        u_prev : float
            Command sent so far (counts from the cycle start).
        c_start : float or None
            Position voltage at the cycle start.

        Returns
        -------
        (float, float)
            Lowest and highest allowed ``u``.
        """
        k = self.counts_per_volt
        c_hi = c_lo = float(position_v)
        if c_start is not None and math.isfinite(c_start):
            c_cmd = float(c_start) - u_prev / k
            c_hi, c_lo = max(c_hi, c_cmd), min(c_lo, c_cmd)
        lo = min(0.0, (c_hi - self.c_high) * k)
        hi = max(0.0, (c_lo - self.c_low) * k)
        return u_prev + lo, u_prev + hi

    def tripped(self, position_v: float) -> bool:
        """Whether a position is outside the limit-switch window (the run is stopped).

        Parameters
        ----------
        position_v : float

        Returns
        -------
        bool
        """
        return not (self.trip_low <= position_v <= self.trip_high)


ONESHOT_LIMITS = ActuatorLimits()
ENGINE_LIMITS = ActuatorLimits(c_low=1.40, c_high=4.00, trip_low=0.80, trip_high=4.80)


# --------------------------------------------------------------------------------------
# polynomial helpers
# --------------------------------------------------------------------------------------
def _pad_end(p, n):
    """Multiply by z^(n-len(p)): the same causal law written with higher degree."""
    p = np.asarray(p, float)
    return np.concatenate([p, np.zeros(n - len(p))])


def interp_poly_sets(sets, x_nodes, x):
    """Linear interpolation of coefficient sets between nodes (Section 6.2).

    Polynomials of different degree at different nodes are brought to the same degree by
    multiplying with a power of z (padding zeros at the end), which does not change the law
    they describe.  Outside the node range the nearest node's set is used (no extrapolation).

    Parameters
    ----------
    sets : list of tuples of array_like
        One tuple of polynomials per node.
    x_nodes : array_like
        The nodes (increasing; e.g. band centre speeds).
    x : float
        Where to interpolate.

    Returns
    -------
    tuple of numpy.ndarray
    """
    x_nodes = np.asarray(x_nodes, float)
    if x <= x_nodes[0]:
        i, w = 0, 0.0
    elif x >= x_nodes[-1]:
        i, w = len(x_nodes) - 2, 1.0
    else:
        i = int(np.searchsorted(x_nodes, x) - 1)
        w = (x - x_nodes[i]) / (x_nodes[i + 1] - x_nodes[i])
    if len(x_nodes) == 1:
        return sets[0]
    out = []
    for k in range(len(sets[0])):
        n = max(len(s[k]) for s in sets)
        p0 = _pad_end(sets[i][k], n)
        p1 = _pad_end(sets[i + 1][k], n)
        out.append((1 - w) * p0 + w * p1)
    return tuple(out)


# --------------------------------------------------------------------------------------
# the RST + Smith + feedforward law in plain floats
# --------------------------------------------------------------------------------------
class RSTLaw:
    """``R u_fb = T (r - e_m) - S y_hat`` with Smith predictor and feedforward (Fig 5.5).

    The loop of ``PROGRAM ONESHOT`` (``Y1``, ``Y``, ``ER1``..``ER4``, ``CON1``, ``DIS``)
    written with the design's polynomials, in plain Python floats (this runs once per
    control period; numpy per sample would dominate the cycle time):

    * Smith model ``A y1 = B u_fb`` driven by the feedback part ``u_fb`` (``CON1``),
      ``y_hat = y1 + offset`` (``Y = Y1 + AVE``), mismatch ``e_m = y - y_hat(t-k)``
      (``ER1``);
    * RST law on ``w = r - e_m`` (``ER2``) and ``y_hat``: ``R u_fb = T w - S y_hat``
      (``ER3``/``ER4``/``CON1`` -- the listing filters ``S/T y_hat`` recursively, which
      is the same law when T is stable; FIR sums here have no such restriction);
    * feedforward ``C u_ff = D de`` on the speed-reference change ``de`` (``DIS``);
    * ``u = u_fb + u_ff``, limited; anti-reset windup per Section 5.6: when the
      limited output differs from the computed one, the feedback part is back-calculated
      from the applied value (``u_fb = u_applied - u_ff``) before it enters the R
      recursion and the Smith model, which stops the integrator (``(z-1)`` in R) from
      winding up.  ``antiwindup=False`` is the listing (the unlimited ``CON1`` is kept).

    The tuken.design ``RSTController`` implements the same law with numpy; this class is
    a small plain-float adapter with a ``set_coefficients`` that keeps the signal
    histories (bumpless coefficient changes for gain scheduling and the adaptive
    regulator: the next output continues from the stored past inputs and outputs).

    Parameters
    ----------
    R, S, T : sequence of float
        The controller polynomials.
    b, a : sequence of float
        The Smith model (delay-free throttle-torque model at the control period).
    delay : int
        Smith-predictor delay (control periods).
    ff_num, ff_den : sequence of float
        The feedforward compensator.
    offset : float
        Idle torque ``AVE`` added to the model output (ft-lb).
    antiwindup : bool
        Back-calculate the feedback part from the applied output (Section 5.6).
    incremental : bool
        Smith model and feedforward in velocity form (see the attribute's comment).
    """

    def __init__(self, R, S, T, b, a, delay: int, ff_num=(0.0,), ff_den=(1.0,),
                 offset: float = 0.0, antiwindup: bool = True, incremental: bool = False):
        self.antiwindup = bool(antiwindup)
        #: run the Smith model and the feedforward in velocity form (increments of their
        #: inputs through the current coefficients, outputs accumulated).  With fixed
        #: coefficients this is the same law; when the coefficients change with the
        #: operating point (gain scheduling) each band's *local* gains act on the *local*
        #: changes, instead of the current band's gain being applied to the whole
        #: deviation from the cycle start (``DS(J) = SPREF(J) - SPREF(1)``), which made
        #: the feedforward and the model output jump by hundreds of counts / ft-lb
        #: between bands (finding S12).  It is *not* what gain scheduling uses any more:
        #: accumulated through changing coefficients, the increments leave a residue that
        #: depends on the path the speed took (finding C10); ``GainScheduling`` feeds this
        #: law the static map of its interpolated gains instead, with fixed-form filters.
        self.incremental = bool(incremental)
        self.offset = float(offset)
        self.delay = int(delay)
        nh = 40
        self.h_w = [0.0] * nh      # w(t-i)
        # y_hat(t-i): the past predicted torque is the idle torque (the listing's
        # ``Y(1..5) = AVE``).  Starting it at 0 made the S part see a step of the whole
        # idle torque in the first period (a kick of S0*AVE counts -- +500 steps, the
        # wrong way, on the simulated cell where AVE is about 45 ft-lb).
        self.h_y = [self.offset] * nh
        self.h_u = [0.0] * nh      # u_fb(t-1-i)
        self.h_y1 = [0.0] * nh     # y1(t-1-i) delay-free model output (no offset)
        self.h_yh = [self.offset] * nh  # y_hat(t-1-i) with offset (for the mismatch)
        self.h_d = [0.0] * nh      # de(t-i)
        self.h_ff = [0.0] * nh     # u_ff(t-1-i)
        # velocity-form histories (incremental=True)
        self.h_du = [0.0] * nh     # u_fb(t-1-i) - u_fb(t-2-i)
        self.h_dy1 = [0.0] * nh    # y1(t-1-i) - y1(t-2-i)
        self.h_dd = [0.0] * nh     # de(t-i) - de(t-1-i)
        self.h_dff = [0.0] * nh    # u_ff(t-1-i) - u_ff(t-2-i)
        self.set_coefficients(R, S, T, b, a, delay, ff_num, ff_den)

    def set_coefficients(self, R, S, T, b=None, a=None, delay=None, ff_num=None, ff_den=None):
        """New controller coefficients, keeping the signal histories (bumpless: the next output
        continues from the stored past inputs and outputs).

        Parameters
        ----------
        R, S, T : sequence of float
            The RST polynomials (``deg S, deg T <= deg R``; R with a non-zero finite lead).
        b, a : sequence of float, optional
            Smith model ``b/a`` (strictly proper).
        delay : int, optional
            Smith-predictor delay (control periods).
        ff_num, ff_den : sequence of float, optional
            Feedforward compensator (proper).

        Raises
        ------
        ValueError
            For a zero or non-finite lead of R, a non-causal controller, an improper model.
        """
        R = [float(v) for v in R]
        r0 = R[0]
        if r0 == 0 or not all(math.isfinite(v) for v in R):
            raise ValueError("R must have a non-zero finite leading coefficient")
        n = len(R)
        S = [float(v) / r0 for v in S]
        T = [float(v) / r0 for v in T]
        if len(S) > n or len(T) > n:
            raise ValueError("non-causal controller: deg S or deg T exceeds deg R")
        self.r = [v / r0 for v in R[1:]]
        self.s = [0.0] * (n - len(S)) + S
        self.t = [0.0] * (n - len(T)) + T
        if b is not None:
            b = [float(v) for v in b]
            a = [float(v) for v in a]
            a0 = a[0]
            na = len(a) - 1
            if len(b) > na:
                raise ValueError("Smith model must be strictly proper")
            self.ma = [v / a0 for v in a[1:]]
            bb = [0.0] * (na + 1 - len(b)) + [v / a0 for v in b]
            self.mb = bb[1:]
        if delay is not None:
            self.delay = int(delay)
        if ff_num is not None:
            num = [float(v) for v in ff_num]
            den = [float(v) for v in ff_den]
            d0 = den[0]
            m = len(den)
            if len(num) > m:
                raise ValueError("feedforward compensator must be proper")
            self.fn = [0.0] * (m - len(num)) + [v / d0 for v in num]
            self.fd = [v / d0 for v in den[1:]]

    @staticmethod
    def _push(hist, v):
        hist.pop()
        hist.insert(0, v)

    def predict(self) -> float:
        """Delay-free model output at this period, from past inputs.

        Returns
        -------
        float
        """
        if self.incremental:
            dy = 0.0
            for i, c in enumerate(self.ma):
                dy -= c * self.h_dy1[i]
            for i, c in enumerate(self.mb):
                dy += c * self.h_du[i]
            return self.h_y1[0] + dy
        y1 = 0.0
        for i, c in enumerate(self.ma):
            y1 -= c * self.h_y1[i]
        for i, c in enumerate(self.mb):
            y1 += c * self.h_u[i]
        return y1

    def step(self, r: float, y: float, de: float, bounds=(-math.inf, math.inf),
             u_prev: float = 0.0):
        """One control period.

        Parameters
        ----------
        r : float
            Load-torque reference.
        y : float
            Measured load torque.
        de : float
            Speed-reference change since the cycle start (the feedforward's input).
        bounds : (float, float)
            Absolute limits on ``u`` for this period.
        u_prev : float
            Command sent so far (unused by the law; kept for the strategies' signature).

        Returns
        -------
        (float, float, float, float)
            ``(u_applied, u_unlimited, y_hat, e_m)``.
        """
        y1 = self.predict()
        yhat = y1 + self.offset
        ydel = yhat if self.delay == 0 else self.h_yh[self.delay - 1]
        em = y - ydel
        w = r - em
        self._push(self.h_w, w)
        self._push(self.h_y, yhat)
        v = 0.0
        for i, c in enumerate(self.t):
            v += c * self.h_w[i]
        for i, c in enumerate(self.s):
            v -= c * self.h_y[i]
        for i, c in enumerate(self.r):
            v -= c * self.h_u[i]
        ufb = v
        # feedforward
        if self.incremental:
            self._push(self.h_dd, de - self.h_d[0])
            self._push(self.h_d, de)
            duff = 0.0
            for i, c in enumerate(self.fn):
                duff += c * self.h_dd[i]
            for i, c in enumerate(self.fd):
                duff -= c * self.h_dff[i]
            self._push(self.h_dff, duff)
            uff = self.h_ff[0] + duff
        else:
            self._push(self.h_d, de)
            uff = 0.0
            for i, c in enumerate(self.fn):
                uff += c * self.h_d[i]
            for i, c in enumerate(self.fd):
                uff -= c * self.h_ff[i]
        self._push(self.h_ff, uff)
        total = ufb + uff
        lo, hi = bounds
        applied = min(max(total, lo), hi)
        if self.antiwindup and applied != total:
            ufb = applied - uff
        self._push(self.h_du, ufb - self.h_u[0])
        self._push(self.h_dy1, y1 - self.h_y1[0])
        self._push(self.h_u, ufb)
        self._push(self.h_y1, y1)
        self._push(self.h_yh, yhat)
        return applied, total, yhat, em

    def hold(self):
        """Repeat the last feedback and feedforward outputs (ENGINE's small-command hold)."""
        self.h_u[0] = self.h_u[1]
        self.h_ff[0] = self.h_ff[1]
        self.h_du[0] = 0.0
        self.h_dff[0] = 0.0


class LostCommandMonitor:
    """Commanded against reported actuator position (see :meth:`Strategy.lost_commands`).

    Parameters
    ----------
    c_start : float or None
        Position voltage at the cycle start (None: no check).
    counts_per_volt : float
        Actuator counts per volt of the position sensor.
    """

    window = 5           # control periods of lag allowed between a command and its report
    tol = 15.0           # counts (about 30 mV of the position sensor)

    def __init__(self, c_start, counts_per_volt: float = 490.2):
        self.c_start = c_start
        self.k = float(counts_per_volt)
        self.hist: list = []
        self.offset = 0.0
        self.events = 0
        self.lost = 0.0

    def check(self, sample: Measurement, u_prev: float) -> str:
        """The lost-command check of one control period.

        Parameters
        ----------
        sample : tuken.cell.Measurement
            The read of this period.
        u_prev : float
            Counts sent since the cycle start.

        Returns
        -------
        str
            '' or the fallback text to report.
        """
        if self.c_start is None or not math.isfinite(sample.position_v):
            return ""
        self.hist.append(float(u_prev))
        if len(self.hist) > self.window + 1:
            self.hist.pop(0)
        reported = (self.c_start - sample.position_v) * self.k - self.offset
        lo, hi = min(self.hist), max(self.hist)
        diff = reported - lo if reported < lo else (reported - hi if reported > hi else 0.0)
        if abs(diff) <= self.tol:
            return ""
        self.offset += diff
        self.events += 1
        self.lost += abs(diff)
        return (f"lost actuator commands: the position sensor reports {diff:+.0f} counts from the commanded "
                f"position (event {self.events}, {self.lost:.0f} counts in all; Section 5.6)")


# --------------------------------------------------------------------------------------
# strategy base class
# --------------------------------------------------------------------------------------
class Strategy:
    """Base class: ``prepare(cell, rng)`` once, ``begin(ctx)`` before the cycle, then
    ``control(j, period, sample, r, de)`` once per control period and, for
    strategies that estimate during the cycle, ``observe(sample)`` at every read.

    Attributes set by ``prepare``: ``timing`` (:class:`Timing`), ``limits``
    (:class:`ActuatorLimits`), ``info`` (dict of what identification/design found,
    JSON-serialisable), ``prepared``.
    """

    name = "strategy"
    limits = ONESHOT_LIMITS
    #: the cell option "lose small serial commands" (Section 5.6) is not this strategy's
    serial_small_command_loss = False

    def __init__(self):
        #: actuator position voltage at the start of the cycle (set by tuken.run)
        self.c_start: float | None = None
        self.timing: Timing | None = None
        self.info: dict = {}
        self.prepared = False

    # overridden -------------------------------------------------------------------
    def prepare(self, cell, rng=None) -> None:
        """Step tests, identification, design (or nothing, for the fixed controller).

        Parameters
        ----------
        cell : tuken.cell.Cell
            The test cell.
        rng : numpy.random.Generator, optional
        """
        raise NotImplementedError

    def begin(self, torque0: float, speed0: float) -> None:
        """Reset the loop state before the cycle.

        Parameters
        ----------
        torque0 : float
            The averaged idle torque (``AVE``, ft-lb).
        speed0 : float
            Idle speed (rpm).
        """
        raise NotImplementedError

    def control(self, sample: Measurement, r: float, de: float, u_prev: float) -> Action:
        """The control action of one period.

        Parameters
        ----------
        sample : tuken.cell.Measurement
            The read of this period.
        r : float
            Load-torque reference (ft-lb).
        de : float
            Speed-reference change since the cycle start (rpm).
        u_prev : float
            Counts sent since the cycle start.

        Returns
        -------
        Action
        """
        raise NotImplementedError

    def observe(self, sample: Measurement, u: float, de: float) -> None:
        """Called at every read after ``control`` (default: nothing).

        Parameters
        ----------
        sample : tuken.cell.Measurement
            The read of this period.
        u : float
            Counts sent since the cycle start.
        de : float
            Speed-reference change since the cycle start (rpm).

        Returns
        -------
        None
        """
        return None

    # helpers ----------------------------------------------------------------------
    def lost_commands(self, sample: Measurement, u_prev: float) -> str:
        """Lost-command check of one control period.

        Compares the commanded position (``u_prev``: counts sent since the cycle start)
        with the one the position sensor reports, ``(c_start - position_v) * 490.2``
        (Section 5.6: commands of 5 counts or less were sometimes not transferred).  The
        report lags the commands by the actuator's latency and the 7 Hz rate hold, so
        the reported position is compared with the commanded ones of the last
        :attr:`LostCommandMonitor.window` periods.  A difference beyond ``tol`` counts is
        reported once and becomes the new baseline; ``lost_command_events`` and
        ``lost_counts`` in :meth:`describe` count them.

        Parameters
        ----------
        sample : tuken.cell.Measurement
            The read of this period.
        u_prev : float
            Counts sent since the cycle start.

        Returns
        -------
        str
            '' or the fallback text to report.
        """
        mon = getattr(self, "_lost_monitor", None)
        if mon is None or mon.c_start != self.c_start:
            mon = self._lost_monitor = LostCommandMonitor(self.c_start, self.limits.counts_per_volt)
        return mon.check(sample, u_prev)

    def describe(self) -> dict:
        """What the strategy found and how it runs (JSON-ready).

        Returns
        -------
        dict
            ``strategy``, the timing, the lost-command counts and :attr:`info`.
        """
        d = {"strategy": self.name}
        mon = getattr(self, "_lost_monitor", None)
        if mon is not None:
            d.update(lost_command_events=mon.events, lost_counts=mon.lost)
        if self.timing is not None:
            d.update(h_s=self.timing.h, periods_per_second=self.timing.periods_per_second,
                     reads_per_period=self.timing.reads_per_period,
                     speed_output_period=self.timing.speed_output_period,
                     delay_periods=self.timing.delay_periods)
        d.update(self.info)
        return d

    def __repr__(self):
        return f"<{type(self).__name__} {self.name!r}{' prepared' if self.prepared else ''}>"
