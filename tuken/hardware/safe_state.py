"""The safe stop of a test cell: actuator stop, rack close with read-back and back-off, dynamometer stop.

:class:`SafeState` is the part of :class:`~tuken.hardware.TestCell` that brings the cell to the
safe state (mixed into it); it uses the cell's actuator, DAQ, clock and journal.
"""
from __future__ import annotations

import time

from tuken.cell import SafetyStop
from tuken.plant.blocks import speed_from_volts, torque_from_volts

__all__ = ["SafeState"]


class SafeState:
    """The safe state of :class:`~tuken.hardware.TestCell` (see :meth:`safe_stop`)."""

    def _on_hang(self, reason: str) -> None:
        # runs in the watchdog thread: act on the hardware now, raise in the loop later
        self._wd_reason = reason
        with self.lock:
            steps: list = []
            self._safe_step(steps, "actuator stop (@)", 1, self.actuator.stop)
            self._safe_step(steps, "rack close (M-5)", 1, lambda: self.actuator.slew(-1))
            self._stop_dyno(steps, {"ok": False})
            self._event("watchdog", reason=reason)

    #: safe stop: attempts of the stop/close pair, first back-off (cell s), back-off cap
    SAFE_STOP_ATTEMPTS = 5
    SAFE_STOP_BACKOFF_S = (0.1, 2.0)
    #: rack position (V) taken as closed (``STOP``: ``M-5`` until above 4.35 V)
    RACK_CLOSED_V = 4.35
    #: keep reading the rack position for at least this wall time (s) before giving up:
    #: an actuator-side watchdog (``ActuatorEmulator.watchdog_s``, 2 s) may still close it
    SAFE_STOP_MIN_WALL_S = 3.0

    def safe_stop(self, reason: str, exc_class=SafetyStop, raise_: bool = True, timeout_s: float = 120.0):
        """Stop the actuator, close the rack, stop the dynamometer; record ``reason``.

        Every step is sent whatever the previous one did: ``@`` (stop) and ``M-5`` (slew
        closed) are each tried, then the dynamometer reference is set to 0, then the rack
        position is read back (the position sensor is on the DAQ, not on the serial line)
        until it is above :attr:`RACK_CLOSED_V`; while it is not, the stop/close pair is
        repeated with a doubling back-off (:attr:`SAFE_STOP_ATTEMPTS` pairs in all, from
        :attr:`SAFE_STOP_BACKOFF_S`), up to ``timeout_s`` of cell time.  A failed
        acknowledgement (timeout, garbled echo, a dead port) does not stop the sequence:
        a late or garbled echo usually means the command *was* executed, which the
        position read-back shows.  Each step's outcome is journaled (event
        ``safe_stop_step``); the event ``safe_state`` says whether the rack was verified
        closed (``rack_closed``, ``rack_position_v``) and the dynamometer stopped
        (also in :attr:`safe_state`).

        Parameters
        ----------
        reason : str
            Why (journaled; the first trip's reason is kept in ``tripped``).
        exc_class : type of SafetyStop
            The kind of trip.
        raise_ : bool
            Raise ``exc_class(reason)`` at the end (first trip only).
        timeout_s : float
            Cell time allowed for closing the rack (s).

        Raises
        ------
        SafetyStop
            ``exc_class(reason)``, unless ``raise_=False``.
        """
        if self._in_safe_stop:
            return
        self._in_safe_stop = True
        first = self.tripped is None
        if first:
            self.tripped = reason
            self.trip_class = exc_class
            self.trips.append(reason)
        self.safe_state = None
        try:
            self._event("trip", reason=reason, kind=exc_class.__name__)
        except Exception:      # a full disk must not keep the rack open
            pass
        steps: list = []
        dyno = {"ok": False}
        closed, pos_v = False, None
        try:
            closed, pos_v = self._close_rack(timeout_s, steps, dyno)
        finally:
            if not dyno["ok"]:
                self._stop_dyno(steps, dyno)
            notes = [f"{st['step']} (attempt {st['attempt']}): {st['error']}" for st in steps if not st["ok"]]
            if not closed:
                notes.append("closing the rack failed: position "
                             + (f"{pos_v:.2f} V, not above {self.RACK_CLOSED_V} V" if pos_v is not None
                                else "could not be read") + f" within {timeout_s:.0f} s")
            if not dyno["ok"]:
                notes.append("stopping the dynamometer failed")
            self.safe_state = {"rack_closed": bool(closed), "rack_position_v": pos_v, "dyno_stopped": dyno["ok"],
                               "steps": steps, "notes": notes}
            try:
                self._event("safe_state", rack_closed=bool(closed), rack_position_v=pos_v,
                            dyno_stopped=dyno["ok"], notes=notes)
            except Exception:
                pass
            self._in_safe_stop = False
        if raise_ and first:
            raise exc_class(reason)

    def _safe_step(self, steps: list, what: str, attempt: int, fn) -> bool:
        try:
            fn()
            ok, err = True, ""
        except Exception as exc:       # keep going: every step of the sequence is sent
            ok, err = False, f"{type(exc).__name__}: {exc}"
        steps.append({"step": what, "attempt": attempt, "ok": ok, "error": err})
        try:
            self._event("safe_stop_step", step=what, attempt=attempt, ok=ok, error=err)
        except Exception:
            pass
        return ok

    def _stop_dyno(self, steps: list, dyno: dict) -> None:
        def stop():
            self.daq.write_count(0)
            self.speed_reference_rpm = 0.0
        dyno["ok"] = self._safe_step(steps, "dynamometer reference 0", 1, stop) or dyno["ok"]

    def _close_rack(self, timeout_s: float, steps: list, dyno: dict):
        """The stop/close sequence with read-back and back-off; returns ``(closed, position_v)``.

        A new stop/close pair is sent when the back-off has expired and the rack has not
        moved towards closed since the last pair (a carriage that is closing is left to
        close: the slew takes seconds).  While the rack keeps closing the deadline moves on
        (up to twice ``timeout_s``); once the cell's time is up the position is still read
        for :attr:`SAFE_STOP_MIN_WALL_S` of wall time, for an actuator-side watchdog.
        """
        act = self.actuator
        t0 = self.clock.now()
        t_end, t_cap = t0 + timeout_s, t0 + 2.0 * timeout_s
        backoff, cap = self.SAFE_STOP_BACKOFF_S
        attempt, next_try, pos_at_try = 0, t0, None
        closed, pos_v = False, None
        ref_t, ref_pos = t0, None
        wall_end = time.monotonic() + self.SAFE_STOP_MIN_WALL_S
        while True:
            now = self.clock.now()
            if attempt < self.SAFE_STOP_ATTEMPTS and now >= next_try:
                if attempt and pos_v is not None and pos_at_try is not None and pos_v > pos_at_try + 0.01:
                    pos_at_try = pos_v          # closing: give it time, no new command
                else:
                    attempt += 1
                    pos_at_try = pos_v
                    self._safe_step(steps, "actuator stop (@)", attempt, act.stop)
                    self._safe_step(steps, "rack close (M-5)", attempt, lambda: act.slew(-1))
                    backoff = min(2.0 * backoff, cap) if attempt > 1 else backoff
                    if not dyno["ok"]:
                        self._stop_dyno(steps, dyno)
                next_try = now + backoff
            try:
                vs, vt, va = self.daq.read_volts()
                pos_v = float(va)
                if self.journal is not None and not self.journal.closed:
                    self.journal.sample(self.clock.now(), speed_from_volts(vs), torque_from_volts(vt), va)
            except Exception as exc:
                if not steps or steps[-1]["step"] != "rack position read-back":
                    steps.append({"step": "rack position read-back", "attempt": attempt, "ok": False,
                                  "error": f"{type(exc).__name__}: {exc}"})
            if pos_v is not None and pos_v > self.RACK_CLOSED_V:
                closed = True
                break
            if pos_v is not None and now - ref_t >= 0.5:
                if ref_pos is not None and pos_v > ref_pos + 0.005:      # still closing
                    t_end = min(max(t_end, now + 1.0), t_cap)
                ref_t, ref_pos = now, pos_v
            if now >= t_end:
                if time.monotonic() >= wall_end or now >= t_cap:
                    break
                time.sleep(0.05)          # the cell's time is up; wait out the wall-clock minimum
                self.clock.advance_to(now + 0.1)
                continue
            self.clock.advance_to(now + 0.02)
        self._safe_step(steps, "actuator stop after closing (@)", attempt + 1, act.stop)
        return closed, pos_v
