"""The step-motor actuator served on a pseudo-terminal, with fault injection.

:class:`ActuatorEmulator` opens a pseudo-terminal pair; the driver
(:class:`~tuken.hardware.actuator.SerialActuator`) opens ``emulator.port`` (a real OS
serial device, ``/dev/pts/N``) with pyserial, exactly as it would open ``COM1``.  A
thread reads the command set of the listings, applies each command to the simulated
plant's actuator and echoes it.  Hardware-in-the-loop without hardware.

Faults (:class:`Faults`, changeable while running):

* ``lose_small`` -- commands with ``|n| <= 5`` are acknowledged but not executed
  (Section 5.6: "input commands ... less than or equal to 5 were sometimes not
  transferred"); a probability in [0, 1].
* ``latency_s`` -- extra delay before each acknowledgement (wall clock).
* ``silent`` -- no acknowledgement at all (the driver times out).
* ``garble`` -- the acknowledgement is corrupted.
* ``stuck`` -- commands are acknowledged, the carriage does not move.
* ``hang`` -- the actuator's processor hangs: nothing is read, executed or answered.
* ``garble_after`` -- garble every acknowledgement after this many commands (faults that
  start in the middle of a procedure, e.g. during start-up).

:meth:`ActuatorEmulator.disconnect` closes the actuator's side of the line (an unplugged
cable): the driver then gets OS/termios errors, which it reports as
:class:`~tuken.hardware.actuator.ActuatorLinkError`.

Actuator-side watchdog (``watchdog_s``, :data:`~tuken.hardware.actuator.HEARTBEAT_TIMEOUT_S`
= 2 s): step-motor drives have a watchdog timer independent of their command processor.
Here a second thread closes the rack (slew closed, ``M-5``) when no command or heartbeat
(``H``, :mod:`tuken.hardware.actuator`) has been received for ``watchdog_s`` seconds of
wall time -- the host hangs, stops or dies, the host's port fails, the line is gone
(:meth:`disconnect`) or the processor hangs (``hang``).  The watchdog is armed by the first
command and latched: once it has closed the rack the drive refuses every command that
opens (answering ``!``) until :meth:`ActuatorEmulator.reset_watchdog`.  It is what closes
the rack when the host can no longer do it; :mod:`tuken.hardware.drive` runs the same drive
in its own process, where it also outlives a killed host.  ``lose_small`` never loses a
heartbeat (it is no throttle command).
"""
from __future__ import annotations

import os
import select
import threading
import time
import tty
from dataclasses import dataclass

import numpy as np

from .actuator import HEARTBEAT_TIMEOUT_S, REFUSED, parse_command

__all__ = ["Faults", "ActuatorEmulator", "apply_command"]


def apply_command(plant, kind: str, value: int) -> None:
    """Execute one parsed command (``parse_command``) on the simulated plant's actuator.

    Parameters
    ----------
    plant : tuken.plant.EngineDynoPlant
    kind : str
        ``"move"``, ``"stop"``, ``"slew"`` or ``"heartbeat"`` (nothing to do).
    value : int
        Steps, 0, or the slew direction.
    """
    if kind == "move":
        plant.command_steps(value)
    elif kind == "stop":
        plant.stop_actuator()
    elif kind == "slew":
        plant.slew(value)
    # "heartbeat": nothing to execute


@dataclass
class Faults:
    lose_small: float = 0.0
    latency_s: float = 0.0
    silent: bool = False
    garble: bool = False
    stuck: bool = False
    hang: bool = False
    garble_after: int | None = None


class ActuatorEmulator:
    """Serve the actuator command set for ``plant`` (an EngineDynoPlant) on a pty.

    ``lock``: the lock the simulation clock holds while stepping the plant (commands
    are applied under it).  Use as a context manager or call :meth:`close`.

    Parameters
    ----------
    plant : tuken.plant.EngineDynoPlant
    faults : Faults, optional
        Serial faults to inject (lost small commands, latency, silence, garbling, a stuck or
        hung actuator).
    lock : threading.Lock, optional
    seed : int
        Seed of the fault draws.
    watchdog_s : float or None
        The drive's watchdog: the rack is closed when no command or heartbeat arrives for
        this long (s); None switches it off.

    Raises
    ------
    ValueError
        For a watchdog that is not positive.
    """

    def __init__(self, plant, faults: Faults | None = None, lock=None, seed: int = 0,
                 watchdog_s: float | None = HEARTBEAT_TIMEOUT_S):
        if watchdog_s is not None and not watchdog_s > 0:
            raise ValueError(f"watchdog_s must be positive or None, got {watchdog_s!r}")
        self.plant = plant
        self.watchdog_s = watchdog_s
        #: (wall time, reason) of every rack closure by the actuator's watchdog
        self.watchdog_trips: list = []
        self._kick = None                # armed by the first command
        #: the watchdog has closed the rack: commands that open are refused until reset
        self.latched = False
        self.n_heartbeats = 0
        self.faults = faults or Faults()
        self.lock = lock or threading.Lock()
        self.rng = np.random.default_rng(seed)
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.port = os.ttyname(self.slave)
        self.received: list = []
        self.executed: list = []
        self.errors: list = []
        self._stop = threading.Event()
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="tuken-actuator-emulator", daemon=True)
        self._thread.start()
        self._wd = None
        if watchdog_s is not None:
            self._wd = threading.Thread(target=self._watch, name="tuken-actuator-watchdog", daemon=True)
            self._wd.start()

    def _watch(self):
        while not self._closing.wait(0.05):
            if self._kick is None or self.latched:
                continue
            idle = time.monotonic() - self._kick
            if idle > self.watchdog_s:
                self.latched = True
                why = ("line lost" if self.master is None else "command processor not running" if self.faults.hang
                       else "no command or heartbeat from the host")
                with self.lock:
                    self.plant.slew(-1)          # the drive closes the rack on its own
                self.watchdog_trips.append((time.monotonic(), f"actuator watchdog: {why} for {idle:.1f} s; "
                                                              f"rack closed (M-5), latched"))

    def reset_watchdog(self) -> None:
        """Unlatch the watchdog (the operator's reset after the cause is found)."""
        self.latched = False
        self._kick = None

    def _serve(self):
        buf = b""
        while not self._stop.is_set():
            if self.faults.hang:         # the processor hangs: nothing is read, no kick for the watchdog
                time.sleep(0.02)
                continue
            try:
                r, _, _ = select.select([self.master], [], [], 0.05)
            except (OSError, ValueError):      # the line was disconnected
                return
            if not r:
                continue
            try:
                data = os.read(self.master, 256)
            except OSError:
                return
            if not data:
                continue
            buf += data
            while b"\r" in buf:
                line, buf = buf.split(b"\r", 1)
                self._handle(line.decode("ascii", "replace"))

    def _handle(self, text: str):
        self._kick = time.monotonic()
        self.received.append(text)
        f = self.faults
        try:
            kind, value = parse_command(text)
        except ValueError as exc:
            self.errors.append(str(exc))
            self._reply(b"?\r")
            return
        act = self.plant.actuator
        if kind == "heartbeat":
            self.n_heartbeats += 1       # never lost: it is no throttle command
        elif self.latched and ((kind == "move" and value > 0) or (kind == "slew" and value > 0)):
            self._reply(REFUSED.encode("ascii") + b"\r")    # the watchdog has closed the rack
            return
        with self.lock:
            act.stuck = bool(f.stuck)
            lost = kind == "move" and abs(value) <= 5 and f.lose_small > 0 and \
                (f.lose_small >= 1 or self.rng.random() < f.lose_small)
            if not lost and kind != "heartbeat":
                apply_command(self.plant, kind, value)
                self.executed.append((self.plant.t, kind, value))
        if f.silent:
            return
        if f.latency_s > 0:
            time.sleep(f.latency_s)
            self._kick = time.monotonic()
        echo = text.strip().encode("ascii")
        if f.garble or (f.garble_after is not None and len(self.received) > f.garble_after):
            echo = echo[::-1] + b"#"
        self._reply(echo + b"\r")

    def _reply(self, data: bytes):
        if self.master is None:
            return
        try:
            os.write(self.master, data)
        except OSError:
            pass

    def disconnect(self):
        """Unplug the line: close the actuator's end of the pty (the driver's next
        transaction fails with an OS/termios error)."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=1.0)
        for name in ("master", "slave"):
            fd = getattr(self, name)
            if fd is not None:
                try:
                    os.close(fd)
                except OSError:
                    pass
                setattr(self, name, None)

    def close(self):
        self._stop.set()
        self._closing.set()
        if self._thread.is_alive():
            self._thread.join(timeout=1.0)
        if self._wd is not None and self._wd.is_alive():
            self._wd.join(timeout=1.0)
        for fd in (self.master, self.slave):
            if fd is None:
                continue
            try:
                os.close(fd)
            except OSError:
                pass
        self.master = self.slave = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
