"""The safe stop of a test cell: actuator stop, rack close with read-back and back-off, dynamometer stop.

:class:`SafeState` is the part of :class:`~tuken.hardware.TestCell` that brings the cell to the
safe state (mixed into it); it uses the cell's actuator, DAQ, clock and journal.
"""
from __future__ import annotations

import time

from tuken.cell import SafetyStop, WatchdogTrip
from tuken.plant.blocks import speed_from_volts, torque_from_volts

__all__ = ["SafeState"]


class SafeState:
    """The safe state of :class:`~tuken.hardware.TestCell` (see :meth:`safe_stop`)."""

    def _on_hang(self, reason: str) -> None:
        # runs in the watchdog thread: act on the hardware now, raise in the loop later
        self._wd_class = WatchdogTrip
        self._wd_reason = reason
        with self.lock:
            steps: list = []
            self._safe_step(steps, "actuator stop (@)", 1, self.actuator.stop)
            self._safe_step(steps, "rack close (M-5)", 1, lambda: self.actuator.slew(-1))
            self._stop_dyno(steps, {"ok": False})
            self._event("watchdog", reason=reason)

    def _on_link_lost(self, reason: str) -> None:
        # runs in the actuator's heartbeat thread: the line is dead (or the drive silent), so the
        # rack cannot be closed through it; cut the fuel now, the loop trips (and verifies) later
        from tuken.cell import ActuatorTrip
        if self.tripped is not None or self._in_safe_stop:
            return                      # the safe stop is already running or done
        self._wd_class = ActuatorTrip
        self._wd_reason = f"actuator: {reason}"
        steps: list = []
        sh = getattr(self, "shutoff", None)
        if sh is not None:              # the shutoff takes the plant's lock itself
            self._safe_step(steps, "fuel shutoff (heartbeat lost)", 1, sh.cut)
        self._safe_step(steps, "actuator stop (@)", 1, self.actuator.stop)
        self._safe_step(steps, "rack close (M-5)", 1, lambda: self.actuator.slew(-1))
        try:
            self._event("heartbeat_lost", reason=reason, fuel_cut=sh is not None and bool(sh.read_back()))
        except Exception:
            pass

    #: safe stop: attempts of the stop/close pair, first back-off (cell s), back-off cap
    SAFE_STOP_ATTEMPTS = 5
    SAFE_STOP_BACKOFF_S = (0.1, 2.0)
    #: rack position (V) taken as closed (``STOP``: ``M-5`` until above 4.35 V)
    RACK_CLOSED_V = 4.35
    #: keep reading the rack position for at least this wall time (s) before giving up:
    #: an actuator-side watchdog (``ActuatorEmulator.watchdog_s``, 2 s) may still close it
    SAFE_STOP_MIN_WALL_S = 3.0
    #: cell time (s) the safe stop watches the rack for a close when ``timeout_s`` is not given
    #: (the loop goes on after a verified fuel cut: the drive's own watchdog may still close it)
    SAFE_STOP_TIMEOUT_S = 120.0

    def safe_stop(self, reason: str, exc_class=SafetyStop, raise_: bool = True, timeout_s: float | None = None):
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
        timeout_s : float, optional
            Cell time allowed for closing the rack (s); default :attr:`SAFE_STOP_TIMEOUT_S`.

        Raises
        ------
        SafetyStop
            ``exc_class(reason)``, unless ``raise_=False``.
        """
        if self._in_safe_stop:
            return
        self._in_safe_stop = True
        if timeout_s is None:
            timeout_s = self.SAFE_STOP_TIMEOUT_S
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
        fuel = {"used": False, "cut": None, "torque_ftlb": None, "motoring": False, "error": ""}
        closed, pos_v = False, None
        try:
            closed, pos_v = self._close_rack(timeout_s, steps, dyno, fuel)
        finally:
            if not dyno["ok"]:
                self._stop_dyno(steps, dyno)
            notes = [f"{st['step']} (attempt {st['attempt']}): {st['error']}" for st in steps if not st["ok"]]
            if not closed:
                notes.append("closing the rack failed: position "
                             + (f"{pos_v:.2f} V, not above {self.RACK_CLOSED_V} V" if pos_v is not None
                                else "could not be read") + f" within {timeout_s:.0f} s")
            fuel_ok = bool(fuel["used"] and fuel["cut"] and fuel["motoring"])
            if fuel["used"]:
                if not fuel["cut"]:
                    notes.append("fuel shutoff: the line does not read back cut"
                                 + (f" ({fuel['error']})" if fuel["error"] else ""))
                elif not fuel["motoring"]:
                    tq = fuel["torque_ftlb"]
                    notes.append("fuel shutoff: the line reads cut but the torque did not fall to motoring ("
                                 + (f"{tq:.1f} ft-lb" if tq is not None else "not read")
                                 + f", limit {self.limits.fuel_cut_torque_ftlb:g} ft-lb)")
            elif not closed:
                notes.append("no fuel shutoff on this cell" if getattr(self, "shutoff", None) is None
                             else "the fuel shutoff was not used")
            if not dyno["ok"]:
                notes.append("stopping the dynamometer failed")
            verified = bool((closed or fuel_ok) and dyno["ok"])
            self.safe_state = {"verified": verified, "rack_closed": bool(closed), "rack_position_v": pos_v,
                               "fuel_cut": fuel["used"] and bool(fuel["cut"]), "fuel_cut_verified": fuel_ok,
                               "fuel_cut_torque_ftlb": fuel["torque_ftlb"], "dyno_stopped": dyno["ok"],
                               "steps": steps, "notes": notes}
            try:
                self._event("safe_state", verified=verified, rack_closed=bool(closed), rack_position_v=pos_v,
                            fuel_cut=self.safe_state["fuel_cut"], fuel_cut_verified=fuel_ok,
                            fuel_cut_torque_ftlb=fuel["torque_ftlb"], dyno_stopped=dyno["ok"], notes=notes)
                if not verified:
                    self._event("unsafe", reason="stopped, cell not verified safe: " + "; ".join(notes))
                if self.journal is not None and not self.journal.closed:
                    self.journal.sync()
                    res = getattr(self.journal, "reserve", None)
                    if res is not None:     # the stop, also in the space reserved before the run
                        res.store(trip={"reason": reason, "kind": exc_class.__name__, "t": self.clock.now()},
                                  safe_state={k: v for k, v in self.safe_state.items() if k != "steps"})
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

    def _cut_fuel(self, steps: list, fuel: dict, why: str) -> None:
        """Cut the fuel on the shutoff line and read the line back (the torque is checked by the caller)."""
        sh = getattr(self, "shutoff", None)
        if sh is None or fuel["used"]:
            return
        fuel["used"] = True
        fuel["t_cut"] = self.clock.now()
        fuel["t_low"] = None
        ok = self._safe_step(steps, f"fuel shutoff ({why})", 1, sh.cut)
        try:
            fuel["cut"] = bool(sh.read_back())
        except Exception as exc:
            fuel["cut"] = False
            fuel["error"] = f"read-back failed: {type(exc).__name__}: {exc}"
        if not ok and not fuel["error"]:
            fuel["error"] = steps[-1]["error"]
        steps.append({"step": "fuel shutoff read-back", "attempt": 1, "ok": fuel["cut"],
                      "error": "" if fuel["cut"] else (fuel["error"] or "the line reads not cut")})
        try:
            self._event("fuel_shutoff", reason=why, line_cut=fuel["cut"])
        except Exception:
            pass

    #: the rack must close by at least 0.01 V in every window of this cell time, or the fuel is cut (s)
    RACK_NOT_CLOSING_S = 1.5
    #: cell time within which the torque must fall to motoring after a fuel cut (s), and how long it
    #: must stay there (s)
    FUEL_CUT_VERIFY_S = (10.0, 0.5)

    def _close_rack(self, timeout_s: float, steps: list, dyno: dict, fuel: dict):
        """The stop/close sequence with read-back and back-off; returns ``(closed, position_v)``.

        A new stop/close pair is sent when the back-off has expired and the rack has not
        moved towards closed since the last pair (a carriage that is closing is left to
        close: the slew takes seconds).  While the rack keeps closing the deadline moves on
        (up to twice ``timeout_s``); once the cell's time is up the position is still read
        for :attr:`SAFE_STOP_MIN_WALL_S` of wall time, for an actuator-side watchdog.

        With a fuel shutoff (``self.shutoff``) the dynamometer holds its speed until the
        rack is verified closed or the fuel cut is verified (the torque falling to motoring
        is the evidence, and it needs the speed held), and the fuel is cut when the serial
        line fails (dead port or drive) or the rack does not close by 0.01 V within
        :attr:`RACK_NOT_CLOSING_S`; without one the dynamometer is
        stopped with the first pair, as before.
        """
        act = self.actuator
        has_shutoff = getattr(self, "shutoff", None) is not None
        t0 = self.clock.now()
        t_end, t_cap = t0 + timeout_s, t0 + 2.0 * timeout_s
        backoff, cap = self.SAFE_STOP_BACKOFF_S
        attempt, next_try, pos_at_try = 0, t0, None
        closed, pos_v = False, None
        ref_t, ref_pos = t0, None
        pos_first = None
        verify_s, hold_s = self.FUEL_CUT_VERIFY_S
        lim = self.limits.fuel_cut_torque_ftlb
        wall_end = time.monotonic() + self.SAFE_STOP_MIN_WALL_S
        while True:
            now = self.clock.now()
            if attempt < self.SAFE_STOP_ATTEMPTS and now >= next_try:
                if attempt and pos_v is not None and pos_at_try is not None and pos_v > pos_at_try + 0.01:
                    pos_at_try = pos_v          # closing: give it time, no new command
                else:
                    attempt += 1
                    pos_at_try = pos_v
                    n0 = len(steps)
                    self._safe_step(steps, "actuator stop (@)", attempt, act.stop)
                    self._safe_step(steps, "rack close (M-5)", attempt, lambda: act.slew(-1))
                    if has_shutoff and any(not st["ok"] and st["error"].startswith("ActuatorLinkError")
                                           for st in steps[n0:]):
                        self._cut_fuel(steps, fuel, "the actuator's serial line failed")
                    backoff = min(2.0 * backoff, cap) if attempt > 1 else backoff
                    if not dyno["ok"] and not has_shutoff:
                        self._stop_dyno(steps, dyno)
                next_try = now + backoff
            tq = None
            try:
                vs, vt, va = self.daq.read_volts()
                pos_v = float(va)
                tq = torque_from_volts(vt)
                if self.journal is not None and not self.journal.closed:
                    self.journal.sample(self.clock.now(), speed_from_volts(vs), tq, va)
            except Exception as exc:
                if not steps or steps[-1]["step"] != "rack position read-back":
                    steps.append({"step": "rack position read-back", "attempt": attempt, "ok": False,
                                  "error": f"{type(exc).__name__}: {exc}"})
                if has_shutoff:
                    self._cut_fuel(steps, fuel, "the rack position cannot be read")
            if pos_v is not None and pos_v > self.RACK_CLOSED_V:
                closed = True
                break
            if has_shutoff and not fuel["used"]:
                if pos_first is None:               # (cell time, position) at the start of a window
                    pos_first = (now, pos_v)
                elif now - pos_first[0] >= self.RACK_NOT_CLOSING_S:
                    closing = pos_v is not None and pos_first[1] is not None and pos_v >= pos_first[1] + 0.01
                    pos_first = (now, pos_v) if closing else pos_first
                if pos_first is not None and now - pos_first[0] >= self.RACK_NOT_CLOSING_S:
                    at = "unread" if pos_v is None else f"{pos_v:.2f} V"
                    self._cut_fuel(steps, fuel, f"the rack is not closing ({at}, less than 0.01 V in "
                                                f"{self.RACK_NOT_CLOSING_S:g} s)")
            if fuel["used"] and fuel.get("t_cut") is not None and not fuel["motoring"]:
                if tq is not None and tq == tq:       # the torque that verified the cut is kept
                    fuel["torque_ftlb"] = tq
                    if tq <= lim:
                        fuel["t_low"] = now if fuel["t_low"] is None else fuel["t_low"]
                    else:
                        fuel["t_low"] = None
                if fuel["t_low"] is not None and now - fuel["t_low"] >= hold_s and fuel["cut"] \
                        and not fuel["motoring"]:
                    fuel["motoring"] = True     # the fuel cut is verified: the engine is motored;
                    if not dyno["ok"]:          # the dynamometer may stop; the rack is still watched
                        self._stop_dyno(steps, dyno)    # (the drive's own watchdog may close it)
                if now - fuel["t_cut"] >= verify_s and fuel["t_low"] is None:
                    if not dyno["ok"]:
                        self._stop_dyno(steps, dyno)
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
        if not dyno["ok"]:
            self._stop_dyno(steps, dyno)
        self._safe_step(steps, "actuator stop after closing (@)", attempt + 1, act.stop)
        return closed, pos_v
