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

from .rst import RSTLaw  # noqa: F401  (re-exported)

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

    def configuration(self) -> dict:
        """The choices this strategy runs with, known before it is prepared (JSON-ready).

        Returns
        -------
        dict
            ``name`` (the named configuration, or None), ``estimator``, ``tau_s``,
            ``observer_rule``, ``models``, ``timing`` and ``modified`` (fields that differ
            from the named configuration); strategies add what is theirs.
        """
        return {}

    def describe(self) -> dict:
        """What the strategy found and how it runs (JSON-ready).

        Returns
        -------
        dict
            ``strategy``, ``configuration`` (:meth:`configuration`), the timing, the
            lost-command counts and :attr:`info`.
        """
        d = {"strategy": self.name, "configuration": self.configuration()}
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
