"""Safety limits, trips and the watchdog of the test cell.

A *trip* is a :class:`SafetyStop` exception raised after the cell has been brought to
the safe state (rack closed, dynamometer stopped) with the reason written to the
journal.  Subclasses name the cause: :class:`LimitSwitchTrip` (the listings' limit-switch
test: actuator position outside about 1.2-4.6 V), :class:`MeasurementTrip` (NaN or
implausible reading), :class:`ActuatorTrip` (serial timeout, garbled reply, stuck
actuator, lost commands), :class:`WatchdogTrip` (missed control deadlines or a hung
loop), :class:`ControlLoopAbort` (an exception inside the control loop).  The exception
classes live in :mod:`tuken.cell`, the bottom of the package, and are re-exported here.
"""
from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from dataclasses import dataclass

from tuken.cell import (
    ActuatorTrip,
    ControlLoopAbort,
    EngineDoesNotFire,
    LimitSwitchTrip,
    MeasurementTrip,
    RunInterrupted,
    SafetyStop,
    WatchdogTrip,
)

__all__ = ["RecordTrip", "SafetyStop", "LimitSwitchTrip", "MeasurementTrip", "ActuatorTrip", "WatchdogTrip", "ControlLoopAbort",
           "EngineDoesNotFire", "SafetyLimits", "check_measurement", "HangWatchdog", "RunInterrupted",
           "stop_on_signals"]


class RecordTrip(SafetyStop):
    """The run's record cannot be written (a full disk, a file-size limit, a lost directory):
    the reason names the file."""


@contextlib.contextmanager
def stop_on_signals(signals=("SIGINT", "SIGTERM", "SIGHUP")):
    """Turn SIGINT/SIGTERM/SIGHUP (a closed terminal) into :class:`~tuken.cell.RunInterrupted` for the duration of a run.

    Installed only in the main thread of a process that is not a multiprocessing worker
    (Python cannot elsewhere; a worker is ended by its parent with SIGTERM); the previous
    handlers are restored on exit.  A second signal while the first is being handled (during
    the safe stop) is recorded, not raised, so it cannot interrupt the stop sequence.

    Parameters
    ----------
    signals : tuple of str
        Names of the signals.

    Yields
    ------
    dict
        ``state["pending"]`` lists the signals that arrived; the caller sets
        ``state["stopping"]`` once it has begun the safe stop.
    """
    state = {"pending": [], "stopping": False}
    import multiprocessing
    if threading.current_thread() is not threading.main_thread() or multiprocessing.parent_process() is not None:
        # not in a multiprocessing worker either: its parent ends it with SIGTERM (Pool.terminate)
        yield state
        return

    def handler(signum, frame):
        name = signal.Signals(signum).name
        state["pending"].append(name)
        if state["stopping"] or len(state["pending"]) > 1:
            return
        raise RunInterrupted(name)

    old = {}
    for name in signals:
        sig = getattr(signal, name)
        old[sig] = signal.signal(sig, handler)
    try:
        yield state
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


@dataclass(frozen=True)
class SafetyLimits:
    """Limits enforced by :class:`~tuken.hardware.TestCell` whatever the controller asks.

    ``limit_low_v``/``limit_high_v``: limit-switch band of the position sensor (ONESHOT:
    1.20/4.60 V; ENGINE uses 0.80/4.80).  ``command_low_v``/``command_high_v``: the
    relative command is clipped so the target stays within these (``IMAX=(C-1.40)*490.2``,
    ``IMIN=(C-4.40)*490.2``).  ``max_command_rate_hz``: actuator microprocessor limit
    (7 Hz, Section 5.6); ``rate_tolerance_s`` allows the 50 Hz/10 ms timing quantisation.
    ``speed_max_rpm``, ``torque_min_ftlb``/``torque_max_ftlb``: plausibility band of the
    readings (the converter spans about -2450..2470 rpm and +-242 ft-lb).
    ``max_speed_reference_rpm``: largest reference sent to the dynamometer.
    ``position_tolerance_steps``: allowed mismatch between commanded and measured actuator
    travel; ``position_settle_s``: time after which a command must have been executed.
    """

    limit_low_v: float = 1.20
    limit_high_v: float = 4.60
    command_low_v: float = 1.40
    command_high_v: float = 4.40
    max_command_rate_hz: float = 7.0
    rate_tolerance_s: float = 0.015
    speed_max_rpm: float = 2450.0
    speed_min_rpm: float = -50.0
    torque_min_ftlb: float = -235.0
    torque_max_ftlb: float = 235.0
    max_speed_reference_rpm: float = 2300.0
    position_tolerance_steps: float = 8.0
    position_settle_s: float = 0.4
    max_missed_deadlines: int = 3
    fuel_cut_torque_ftlb: float = -10.0

    def __post_init__(self):
        if not (self.limit_low_v < self.command_low_v < self.command_high_v < self.limit_high_v):
            raise ValueError("need limit_low_v < command_low_v < command_high_v < limit_high_v")
        if self.max_command_rate_hz <= 0 or self.position_tolerance_steps <= 0:
            raise ValueError("max_command_rate_hz and position_tolerance_steps must be positive")


def check_measurement(speed_rpm: float, torque_ftlb: float, actuator_volts: float, limits: SafetyLimits,
                      guard_limit_switch: bool = True):
    """Whether a reading must stop the cell.

    Parameters
    ----------
    speed_rpm, torque_ftlb, actuator_volts : float
        The reading.
    limits : SafetyLimits
    guard_limit_switch : bool
        Also check the limit-switch band of the position.

    Returns
    -------
    (type, str) or None
        The trip class (:class:`~tuken.cell.MeasurementTrip` or
        :class:`~tuken.cell.LimitSwitchTrip`) and the reason, or None for a good reading.
    """
    for name, v in (("speed", speed_rpm), ("torque", torque_ftlb), ("actuator position", actuator_volts)):
        if not math.isfinite(v):
            return MeasurementTrip, f"{name} measurement is {v!r} (not a number)"
    if not limits.speed_min_rpm <= speed_rpm <= limits.speed_max_rpm:
        return MeasurementTrip, (f"implausible speed {speed_rpm:.1f} rpm (allowed "
                                 f"{limits.speed_min_rpm:.0f}..{limits.speed_max_rpm:.0f})")
    if not limits.torque_min_ftlb <= torque_ftlb <= limits.torque_max_ftlb:
        return MeasurementTrip, (f"implausible torque {torque_ftlb:.1f} ft-lb (allowed "
                                 f"{limits.torque_min_ftlb:.0f}..{limits.torque_max_ftlb:.0f}; converter rail?)")
    if guard_limit_switch and not limits.limit_low_v <= actuator_volts <= limits.limit_high_v:
        return LimitSwitchTrip, (f"limit switch: actuator position {actuator_volts:.3f} V outside "
                                 f"{limits.limit_low_v:.2f}..{limits.limit_high_v:.2f} V")
    return None


class HangWatchdog:
    """Wall-clock watchdog thread: calls ``on_timeout(reason)`` if not kicked in time.

    Used for a control loop that hangs altogether (a blocked call); missed deadlines of a
    running loop are detected by ``TestCell.wait_next`` itself.

    Parameters
    ----------
    timeout_s : float
        Longest silence (wall s), > 0.
    on_timeout : callable
        Called once, in the watchdog thread, with the reason.
    poll_s : float, optional
        Polling interval (default ``min(0.05, timeout_s / 4)``).

    Raises
    ------
    ValueError
        For a timeout that is not positive.
    """

    def __init__(self, timeout_s: float, on_timeout, poll_s: float | None = None):
        if not timeout_s > 0:
            raise ValueError(f"watchdog timeout must be positive, got {timeout_s!r}")
        self.timeout_s = float(timeout_s)
        self.on_timeout = on_timeout
        self.poll_s = poll_s or min(0.05, timeout_s / 4)
        self._last = time.monotonic()
        self._stop = threading.Event()
        self.fired = False
        self._thread = threading.Thread(target=self._run, name="tuken-watchdog", daemon=True)

    def start(self):
        """Start the watchdog thread.

        Returns
        -------
        HangWatchdog
            Itself.
        """
        self._last = time.monotonic()
        self._thread.start()
        return self

    def kick(self):
        self._last = time.monotonic()

    def stop(self):
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=1.0)

    def _run(self):
        while not self._stop.wait(self.poll_s):
            idle = time.monotonic() - self._last
            if idle > self.timeout_s:
                self.fired = True
                try:
                    self.on_timeout(f"watchdog: control loop silent for {idle:.2f} s (limit {self.timeout_s:.2f} s)")
                finally:
                    return
