"""The test-cell interface a strategy drives: same code on simulator, emulator, hardware.

:class:`TestCell` composes a :class:`~tuken.hardware.daq.DAQ` (three analog inputs, one
output), an :class:`~tuken.hardware.actuator.Actuator` (serial step motor) and a
clock, and adds what every test cell must guarantee:

* ``read()`` -> :class:`Measurement` (timestamped speed, torque, actuator position),
  journaled as taken, checked for NaN/implausible values and the limit switches;
* ``command_steps(n)``: relative throttle command, clipped to the travel limits of the
  listings (``IMAX``/``IMIN``), rate limited to 7 Hz, with a check that the actuator
  really moved (lost commands, stuck actuator);
* ``set_speed_reference(rpm)`` through the listing's output calibration;
* a clock: ``wait_next(period_s)`` paces a control loop (deadline-based; missed
  deadlines trip the watchdog), ``advance(dt)``, ``time_s``;
* the procedures of Appendix C: :meth:`TestCell.startup` (``START``),
  :meth:`TestCell.shutdown` (``STOP``), :meth:`TestCell.step_test` /
  :meth:`TestCell.step_tests` (``IDENT``: 500 samples at 50 Hz, step after sample 250);
* the safe state (:meth:`TestCell.safe_stop`: stop, close the rack, stop the
  dynamometer) on any trip, on an exception inside ``with cell:`` (SIGINT and SIGTERM
  included: inside the block they raise :class:`~tuken.hardware.safety.RunInterrupted`)
  and on exit.
"""
from __future__ import annotations

import math
import threading

import numpy as np

from tuken.cell import STEPS_PER_VOLT, Measurement
from tuken.plant.blocks import speed_from_volts, speed_reference_count, torque_from_volts

from .actuator import Actuator, ActuatorError
from .clock import RealTimeClock, SimulatedClock  # noqa: F401  (re-exported)
from .daq import DAQ
from .journal import Journal
from .procedures import IDLE_RPM, CellProcedures, StepTestRecord  # noqa: F401  (re-exported)
from .safe_state import SafeState
from .safety import (
    ActuatorTrip,
    ControlLoopAbort,
    HangWatchdog,
    MeasurementTrip,
    RecordTrip,
    SafetyLimits,
    SafetyStop,
    WatchdogTrip,
    check_measurement,
    stop_on_signals,
)

__all__ = ["Measurement", "StepTestRecord", "TestCell", "SimulatedClock", "RealTimeClock", "IDLE_RPM"]


class TestCell(CellProcedures, SafeState):
    """Engine test cell over a DAQ, an actuator driver and a clock (see module docstring).

    Parameters
    ----------
    daq, actuator, clock : the three parts (``clock`` has ``now()`` and ``advance_to(t)``).
    journal : a :class:`Journal`, a path (a journal is opened there) or None.
    limits : :class:`SafetyLimits`.
    small_command_policy : ``"send"`` (as commanded), ``"zero"`` (Section 5.6's
        workaround: commands with ``|n| < 5`` become 0) or ``"accumulate"`` (hold small
        commands until the held sum exceeds 5; nothing is lost).
    hang_timeout_s : wall-clock watchdog for a hung loop (None: off).
    check_position : verify that commanded moves happened (lost/stuck detection).
    shutoff : a :class:`~tuken.hardware.shutoff.FuelShutoff` (the second shutdown channel, a DAQ
        digital output independent of the actuator line) or None.
    """

    __test__ = False   # not a pytest class

    def __init__(self, daq: DAQ, actuator: Actuator, clock, journal=None, limits: SafetyLimits | None = None,
                 small_command_policy: str = "send", hang_timeout_s: float | None = None,
                 check_position: bool = True, lock=None, v_zero: float = 4.40, shutoff=None):
        if small_command_policy not in ("send", "zero", "accumulate"):
            raise ValueError(f"small_command_policy must be 'send', 'zero' or 'accumulate', "
                             f"got {small_command_policy!r}")
        self.daq, self.actuator, self.clock = daq, actuator, clock
        self.shutoff = shutoff
        if journal is not None and not isinstance(journal, Journal):
            journal = Journal(journal)
        self.journal = journal
        self.limits = limits or SafetyLimits()
        self.small_command_policy = small_command_policy
        self.hang_timeout_s = hang_timeout_s
        self.check_position = bool(check_position)
        self.lock = lock or threading.RLock()
        self.v_zero = float(v_zero)
        self.tripped: str | None = None
        self.trip_class = None
        self.last: Measurement | None = None
        self.speed_reference_rpm = 0.0
        self._deadline = None
        self._missed = 0
        self._small_hold = 0
        self._track_base = None          # (measured steps at baseline)
        self._track_cmds: list = []      # (time, steps) since baseline
        self._in_safe_stop = False
        self._slewing = False
        self._shut = False
        self._watchdog = None
        self._wd_reason = None
        self._wd_class = WatchdogTrip
        if hasattr(actuator, "on_link_lost"):         # the heartbeat found the line dead
            actuator.on_link_lost = self._on_link_lost
        self.trips: list = []
        #: outcome of the last safe stop (rack_closed, rack_position_v, dyno_stopped, steps, notes)
        self.safe_state: dict | None = None

    # ------------------------------------------------------------------ context manager
    def __enter__(self):
        # SIGINT/SIGTERM inside ``with cell:`` raise RunInterrupted, which ends in the safe stop
        self._signals = stop_on_signals()
        self._signal_state = self._signals.__enter__()
        if self.hang_timeout_s:
            self._watchdog = HangWatchdog(self.hang_timeout_s, self._on_hang).start()
        return self

    def __exit__(self, exc_type, exc, tb):
        sig = getattr(self, "_signals", None)
        if sig is not None:
            self._signal_state["stopping"] = True       # a second signal cannot interrupt the stop
        try:
            self._exit(exc_type, exc)
        finally:
            if sig is not None:
                self._signals = None
                sig.__exit__(None, None, None)
        return False

    def _exit(self, exc_type, exc):
        try:
            if exc is not None and not isinstance(exc, SafetyStop):
                self.safe_stop(f"exception in control loop: {exc_type.__name__}: {exc}", ControlLoopAbort,
                               raise_=False)
            elif self.tripped is None and not self._shut:
                try:
                    self.shutdown()
                except Exception as e:     # shutdown failed: fall back to the safe stop
                    self.safe_stop(f"shutdown failed: {e}", raise_=False)
            elif self.tripped is None or exc is None:
                pass
        finally:
            self.close()

    def close(self) -> None:
        """Release the watchdog, the actuator port and the journal (no motion)."""
        if self._watchdog is not None:
            self._watchdog.stop()
            self._watchdog = None
        try:
            self.actuator.close()
        finally:
            if self.journal is not None:
                self.journal.close()

    # ------------------------------------------------------------------ time
    @property
    def time_s(self) -> float:
        return self.clock.now()

    def now(self) -> float:
        """Cell clock.

        Returns
        -------
        float
            Seconds.
        """
        return self.clock.now()

    def _service(self) -> None:
        if self._watchdog is not None:
            self._watchdog.kick()
        if self._wd_reason is not None and not self._in_safe_stop:
            reason, self._wd_reason = self._wd_reason, None
            self.safe_stop(reason, self._wd_class)
        if self.actuator.pending and self.tripped is None:
            try:
                sent = self.actuator.poll()
            except ActuatorError as exc:
                self.safe_stop(f"actuator: {exc}", ActuatorTrip)
            if sent:
                self._track_cmds.append((self.clock.now(), sent))
                self._event("command", steps=sent, deferred=True)

    def advance(self, dt: float) -> None:
        """Let time pass (the simulation steps; hardware sleeps), then service the actuator and watchdog.

        Parameters
        ----------
        dt : float
            Seconds, >= 0.

        Raises
        ------
        ValueError
            For a negative or NaN ``dt``.
        SafetyStop
            If the cell has tripped (or trips while servicing).
        """
        if not dt >= 0:
            raise ValueError(f"advance needs dt >= 0, got {dt!r}")
        self._check_tripped()
        self.clock.advance_to(self.clock.now() + dt)
        self._service()

    def wait_next(self, period_s: float) -> float:
        """Wait for the next control deadline ``period_s`` after the previous one.

        The first call starts the schedule.  If the loop arrives later than half a period
        (at least 30 ms) after a deadline, that deadline is *missed*;
        ``limits.max_missed_deadlines`` consecutive misses trip the watchdog.

        Parameters
        ----------
        period_s : float
            Control period (s), > 0.

        Returns
        -------
        float
            The cell time after waiting (s).

        Raises
        ------
        ValueError
            For a period that is not positive.
        WatchdogTrip
            After too many consecutive missed deadlines (the cell is then in the safe state).
        """
        if not period_s > 0:
            raise ValueError(f"period must be positive, got {period_s!r}")
        self._check_tripped()
        now = self.clock.now()
        if self._deadline is None:
            self._deadline = now
        late = now - self._deadline
        if late > max(0.5 * period_s, 0.03):
            self._missed += 1
            self._event("deadline_missed", late_s=late, missed=self._missed)
            if self._missed >= self.limits.max_missed_deadlines:
                self.safe_stop(f"watchdog: {self._missed} consecutive control deadlines missed "
                               f"(last by {late:.3f} s, period {period_s:.3f} s)", WatchdogTrip)
            self._deadline = now        # re-anchor the schedule
        else:
            self._missed = 0
        self._deadline += period_s
        self.clock.advance_to(self._deadline)
        self._service()
        return self.clock.now()

    def reset_schedule(self) -> None:
        """Forget the control schedule (the next ``wait_next`` starts a new one)."""
        self._deadline = None
        self._missed = 0

    # ------------------------------------------------------------------ I/O
    def _event(self, event: str, **data) -> None:
        if self.journal is not None and not self.journal.closed:
            self.journal.event(self.clock.now(), event, **data)

    def _check_tripped(self) -> None:
        if self._wd_reason is not None and not self._in_safe_stop:
            reason, self._wd_reason = self._wd_reason, None
            self.safe_stop(reason, self._wd_class)
        if self.tripped is not None and not self._in_safe_stop:
            raise (self.trip_class or SafetyStop)(f"cell is in the safe state: {self.tripped}")

    def read(self) -> Measurement:
        """Read speed, torque and actuator position; journal, check, return.

        Returns
        -------
        tuken.cell.Measurement

        Raises
        ------
        MeasurementTrip
            For a failed converter read, a NaN or implausible value.
        LimitSwitchTrip
            For a position outside the limit-switch band.
        ActuatorTrip
            When the position shows lost commands or a stuck actuator.
        RecordTrip
            When the journal (or the run's record) cannot be written: a full disk.
        """
        self._check_tripped()
        try:
            vs, vt, va = self.daq.read_volts()
        except Exception as exc:       # a failed converter read is a measurement fault
            self.safe_stop(f"DAQ read failed: {type(exc).__name__}: {exc}", MeasurementTrip)
        m = Measurement(self.clock.now(), speed_from_volts(vs), torque_from_volts(vt), va)
        self.last = m
        if self.journal is not None:
            self.journal.sample(m.time_s, m.speed_rpm, m.torque_ftlb, m.actuator_volts)
            if self.journal.error is not None and self.tripped is None and not self._in_safe_stop:
                self.safe_stop(f"record: cannot write {self.journal.error} (the stop is recorded in the "
                               f"reserved stop record)", RecordTrip)
        if not self._in_safe_stop:
            bad = check_measurement(m.speed_rpm, m.torque_ftlb, m.actuator_volts, self.limits)
            if bad is not None:
                self.safe_stop(bad[1], bad[0])
            if self.check_position and self._track_cmds and not self._slewing:
                self._check_position(m)
        return m

    def _measured_steps(self, volts: float) -> float:
        return (self.v_zero - volts) * STEPS_PER_VOLT

    def _check_position(self, m: Measurement) -> None:
        settle = self.limits.position_settle_s
        now = m.time_s
        pos = self._measured_steps(m.actuator_volts) - self._track_base
        done = sum(n for t, n in self._track_cmds if now - t >= settle)
        pend = [n for t, n in self._track_cmds if now - t < settle]
        tol = self.limits.position_tolerance_steps
        # The carriage moves at a finite speed (15 in/s = 240 steps per 20 ms tick), so a
        # pending command may be caught part-way: accept any position on the path from one
        # partial sum of the pending commands to the next (integration fix, see
        # book/findings/STATUS_plant.md; the former check accepted only the partial sums and
        # tripped on every move longer than one tick).
        best = abs(pos - done)
        acc = done
        for n in pend:
            lo, hi = (acc, acc + n) if n > 0 else (acc + n, acc)
            best = min(best, 0.0 if lo <= pos <= hi else min(abs(pos - lo), abs(pos - hi)))
            acc += n
        if best > tol:
            last_big = [n for t, n in self._track_cmds if abs(n) > 5 and now - t >= settle]
            if last_big and abs(pos) < tol:
                why = f"actuator stuck: commanded {done:+.0f} steps, moved {pos:+.0f}"
            elif all(abs(n) <= 5 for _, n in self._track_cmds):
                why = (f"actuator position differs from the commanded by {pos - done:+.0f} steps "
                       f"after {len(self._track_cmds)} small commands (lost commands, Section 5.6)")
            else:
                why = f"actuator position differs from the commanded by {pos - done:+.0f} steps"
            self.safe_stop(why, ActuatorTrip)
        # fold settled commands into the baseline to keep the list short
        if len(self._track_cmds) > 50 and not pend:
            self._track_base += done
            self._track_cmds.clear()

    def _rebaseline(self) -> None:
        self._track_cmds.clear()
        self._track_base = None

    def command_steps(self, n) -> int:
        """Relative actuator command.

        The command is clipped so that the target stays in ``command_low_v`` ..
        ``command_high_v`` (``IMAX``/``IMIN`` of the listings, from the more restrictive of the
        measured and the commanded position), subject to ``small_command_policy`` and held by the
        7 Hz rate limit (sent with the next command or clock tick).

        Parameters
        ----------
        n : int or float
            Steps; positive opens the throttle.

        Returns
        -------
        int
            The steps sent now (0 when clipped away or held).

        Raises
        ------
        TypeError
            For a command that is not a number.
        ValueError
            For a non-finite command.
        ActuatorTrip
            When the actuator fails (the cell is then in the safe state).
        """
        self._check_tripped()
        if isinstance(n, bool) or not isinstance(n, (int, np.integer, float)):
            raise TypeError(f"step command must be a number, got {type(n).__name__}")
        if not math.isfinite(n):
            raise ValueError(f"step command must be finite, got {n!r}")
        n = int(n)
        if self.small_command_policy == "zero" and abs(n) < 5:
            n = 0
        elif self.small_command_policy == "accumulate":
            n += self._small_hold
            self._small_hold = 0
            if abs(n) <= 5:
                self._small_hold, n = n, 0
        if self.last is None:
            self.read()
        c = self.last.actuator_volts
        # clip on the more restrictive of the measured and the commanded position: the
        # measured one lags the commands in flight by the actuator latency, and a burst of
        # commands clipped on it alone ran the carriage into its stop (integration fix,
        # book/findings/STATUS_plant.md)
        c_hi = c_lo = c
        if self._track_base is not None:
            c_cmd = self.v_zero - (self._track_base + sum(n for _, n in self._track_cmds)
                                   + self.actuator.pending) / STEPS_PER_VOLT
            c_hi, c_lo = max(c, c_cmd), min(c, c_cmd)
        imax = int((c_lo - self.limits.command_low_v) * STEPS_PER_VOLT)
        imin = int((c_hi - self.limits.command_high_v) * STEPS_PER_VOLT)
        n = max(min(n, imax), imin) if imax >= imin else 0
        if n == 0:
            return 0
        if self._track_base is None:
            self._track_base = self._measured_steps(c)
        try:
            sent = self.actuator.move(n)
        except ActuatorError as exc:
            self.safe_stop(f"actuator: {exc}", ActuatorTrip)
        if sent:
            self._track_cmds.append((self.clock.now(), sent))
            self._event("command", steps=sent, requested=n)
        return sent

    command = command_steps      # the name tuken.run's port uses

    def set_speed_reference(self, rpm: float) -> int:
        """Dynamometer speed reference through ``IOUT = 4095*(245*rpm/2175)/255``.

        A reference outside 0 .. ``limits.max_speed_reference_rpm`` is clipped with a
        RuntimeWarning and a ``speed_ref_clipped`` journal event.

        Parameters
        ----------
        rpm : float

        Returns
        -------
        int
            The converter count written.

        Raises
        ------
        ValueError
            For a non-finite reference.
        """
        self._check_tripped()
        rpm = float(rpm)
        if not math.isfinite(rpm):
            raise ValueError(f"speed reference must be finite, got {rpm!r}")
        asked = rpm
        rpm = min(max(rpm, 0.0), self.limits.max_speed_reference_rpm)
        if rpm != asked:              # a documented clamp, never a silent one
            self._event("speed_ref_clipped", asked=asked, rpm=rpm)
            import warnings
            warnings.warn(f"speed reference {asked:g} rpm clipped to {rpm:g} rpm (the cell's range is 0 to "
                          f"{self.limits.max_speed_reference_rpm:g} rpm)", RuntimeWarning, stacklevel=2)
        count = speed_reference_count(rpm)
        self.daq.write_count(count)
        self.speed_reference_rpm = rpm
        self._event("speed_ref", rpm=rpm, count=count)
        return count

    def describe(self) -> dict:
        """What the cell is made of.

        Returns
        -------
        dict
            ``cell``, ``actuator`` and ``daq`` class names, the ``small_command_policy``, the
            ``fuel_shutoff`` and, after a safe stop, its outcome (``safe_state``: ``verified``,
            ``rack_closed``, ``fuel_cut``, ``fuel_cut_verified``, ``dyno_stopped``, ``notes``).
        """
        d = {"cell": type(self).__name__, "actuator": type(self.actuator).__name__,
             "daq": type(self.daq).__name__, "small_command_policy": self.small_command_policy,
             "fuel_shutoff": None if self.shutoff is None else self.shutoff.describe()}
        if self.safe_state is not None:
            d["safe_state"] = {k: v for k, v in self.safe_state.items() if k != "steps"}
        return d
