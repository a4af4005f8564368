"""The step-motor actuator's RS-232 command set and drivers.

Command set of the listings (``WRITE(9) STEP,CARR`` to ``COM1``), each a 9-character
field terminated by a carriage return (``CARR = 13``):

=================  =====================================================
``    +0100\\r``   move 100 steps open (``STEP(6:9)`` = ``I4.4``)
``    -0100\\r``   move 100 steps closed
``        @\\r``   stop (also sent for a zero command)
``      M+5\\r``   slew open until stopped (START, IDENT)
``      M-5\\r``   slew closed until stopped (START, STOP, IDENT)
=================  =====================================================

The listings write blind.  This driver requires an acknowledgement: the actuator (or
:class:`~tuken.hardware.emulator.ActuatorEmulator`) echoes the command, stripped of
padding, followed by ``\\r``.  A missing echo within ``timeout`` raises
:class:`ActuatorTimeout`; a different one raises :class:`ActuatorProtocolError` -- never
silent.  ``expect_echo=False`` drives a device that does not echo (as in 1991).

Rate limit: commands closer than ``1/max_rate_hz`` (7 Hz, Section 5.6) are held and
merged into the next one (``poll`` sends what is held once allowed).

**Heartbeat** (added to the 1991 protocol, which had none):

=================  =====================================================
``        H\\r``   heartbeat: the drive echoes it (``H\\r``) and does nothing else
=================  =====================================================

The host sends it every :data:`HEARTBEAT_PERIOD_S` (0.25 s) when no other command went
out in that time (every command counts as a heartbeat).  The drive closes the rack
(``M-5``, latched: it then refuses every command that opens, answering ``!``) when it has
received nothing for :data:`HEARTBEAT_TIMEOUT_S` (2 s): a hung, stopped or killed host, or
a dead host port.  The host trips when the acknowledgements stop: at once on a failure of
the port itself (:class:`ActuatorLinkError`), after :data:`HEARTBEAT_TIMEOUT_S` of failed
acknowledgements otherwise (one late echo on a loaded machine is not a trip), and then
cuts the fuel on the independent shutoff line if the rack cannot be verified closed.
The heartbeat is never lost by the serial-loss fault of Table 6.12 (it is no throttle
command).
"""
from __future__ import annotations

import re
import threading
import time
from abc import ABC, abstractmethod

__all__ = ["format_move", "STOP", "SLEW_OPEN", "SLEW_CLOSE", "HEARTBEAT", "HEARTBEAT_PERIOD_S",
           "HEARTBEAT_TIMEOUT_S", "parse_command", "ActuatorError", "ActuatorTimeout",
           "ActuatorProtocolError", "ActuatorLinkError", "Actuator", "SerialActuator", "SimulatedActuator",
           "MAX_STEPS_PER_COMMAND"]

MAX_STEPS_PER_COMMAND = 9999
STOP = "@".rjust(9)
SLEW_OPEN = "M+5".rjust(9)
SLEW_CLOSE = "M-5".rjust(9)
HEARTBEAT = "H".rjust(9)
#: the host's heartbeat period (s)
HEARTBEAT_PERIOD_S = 0.25
#: the drive closes the rack after this long without a command or heartbeat (s); the host trips
#: after this long without an acknowledgement (at once when its port fails)
HEARTBEAT_TIMEOUT_S = 2.0
#: the drive's answer to a command it refuses after its watchdog closed the rack
REFUSED = "!"
_CMD = re.compile(r"^\s*(?:(?P<move>[+-]\d{4})|(?P<stop>@)|M(?P<slew>[+-])5|(?P<beat>H))\s*$")


def format_move(n: int) -> str:
    """The 9-character field of a relative move (``STEP``/``STEPP`` of ONESHOT).

    Parameters
    ----------
    n : int
        Steps (four digits at most); 0 is the stop command.

    Returns
    -------
    str

    Raises
    ------
    TypeError
        For a command that is not an int.
    ValueError
        For more than four digits.
    """
    if isinstance(n, bool) or not isinstance(n, int):
        raise TypeError(f"step command must be an int, got {type(n).__name__}")
    if abs(n) > MAX_STEPS_PER_COMMAND:
        raise ValueError(f"step command {n} outside +-{MAX_STEPS_PER_COMMAND} (four digits)")
    if n == 0:
        return STOP
    return f"{'+' if n > 0 else '-'}{abs(n):04d}".rjust(9)


def parse_command(text: str):
    """Parse one command (without CR).

    Parameters
    ----------
    text : str

    Returns
    -------
    tuple
        ``("move", n)``, ``("stop", 0)``, ``("slew", +-1)`` or ``("heartbeat", 0)``.

    Raises
    ------
    ValueError
        For anything else.
    """
    m = _CMD.match(text)
    if not m:
        raise ValueError(f"not an actuator command: {text!r}")
    if m.group("move"):
        return "move", int(m.group("move"))
    if m.group("stop"):
        return "stop", 0
    if m.group("beat"):
        return "heartbeat", 0
    return "slew", 1 if m.group("slew") == "+" else -1


class ActuatorError(RuntimeError):
    """The actuator link failed."""


class ActuatorTimeout(ActuatorError):
    """No (complete) acknowledgement within the timeout."""


class ActuatorProtocolError(ActuatorError):
    """The acknowledgement does not match the command."""


class ActuatorLinkError(ActuatorError):
    """The serial line itself failed: port closed or unplugged, OS or termios error.

    pyserial raises ``SerialException``/``PortNotOpenError`` (OSError subclasses), a pty
    whose other side closed raises ``termios.error`` or ``OSError``; all of them become
    this one :class:`ActuatorError`, so that the cell's safe stop handles every failure of
    the link the same way (``__cause__`` keeps the original exception).
    """


class Actuator(ABC):
    """Relative step commands, slew and stop, with the 7 Hz rate limit.

    Parameters
    ----------
    clock : callable
        Returns the time (s).
    max_rate_hz : float
        The actuator microprocessor's command rate limit (7 Hz, Section 5.6).
    rate_tolerance_s : float
        Allowance for the 50 Hz / 10 ms timing quantisation (s).

    Raises
    ------
    ValueError
        For a rate that is not positive.
    """

    def __init__(self, clock=time.monotonic, max_rate_hz: float = 7.0, rate_tolerance_s: float = 0.015):
        if max_rate_hz <= 0:
            raise ValueError("max_rate_hz must be positive")
        self.clock = clock
        self.min_interval_s = 1.0 / max_rate_hz - rate_tolerance_s
        self._last_send = -1e9
        self.pending = 0
        self.sent = 0

    @abstractmethod
    def _send(self, kind: str, value: int) -> None:
        """Deliver one command ("move", n) / ("stop", 0) / ("slew", +-1)."""

    def move(self, n: int) -> int:
        """Relative move (held steps are added and sent when the rate limit allows).

        Parameters
        ----------
        n : int
            Steps; positive opens.

        Returns
        -------
        int
            The steps sent now (0 if held by the rate limit).

        Raises
        ------
        TypeError
            For a command that is not an int.
        ValueError
            For a total beyond four digits.
        """
        if isinstance(n, bool) or not isinstance(n, int):
            raise TypeError(f"step command must be an int, got {type(n).__name__}")
        total = self.pending + n
        if total == 0:
            self.pending = 0
            return 0
        now = self.clock()
        if now - self._last_send < self.min_interval_s:
            self.pending = total
            return 0
        if abs(total) > MAX_STEPS_PER_COMMAND:
            raise ValueError(f"step command {total} outside +-{MAX_STEPS_PER_COMMAND}")
        self.pending = 0
        self._send("move", total)
        self._last_send = now
        self.sent += 1
        return total

    def poll(self) -> int:
        """Send held steps if the rate limit allows.

        Returns
        -------
        int
            The steps sent.
        """
        if self.pending and self.clock() - self._last_send >= self.min_interval_s:
            return self.move(0)
        return 0

    def stop(self) -> None:
        """Stop immediately (not rate limited: safety); discards held steps."""
        self.pending = 0
        self._send("stop", 0)
        self._last_send = self.clock()

    def slew(self, direction: int) -> None:
        """Start a slew (``M+5`` for direction > 0, ``M-5`` otherwise); discards held steps.

        Parameters
        ----------
        direction : int
        """
        self.pending = 0
        self._send("slew", 1 if direction > 0 else -1)
        self._last_send = self.clock()

    def close(self) -> None:
        pass


class SerialActuator(Actuator):
    """The real actuator over RS-232 (pyserial).

    Parameters
    ----------
    port : str, optional
        A device (``"COM1"``, ``"/dev/ttyS0"``, a pseudo-terminal) or a pyserial URL.
    connection : serial-like, optional
        An open connection instead of ``port`` (tests).
    baudrate : int
        9600 baud, 8N1 by default.
    timeout : float
        Seconds to wait for the echo.
    expect_echo : bool
        Check the drive's echo of every command.
    clock : callable
    max_rate_hz : float
        The actuator microprocessor's command rate limit (7 Hz, Section 5.6).
    rate_tolerance_s : float
        Allowance for the 50 Hz / 10 ms timing quantisation (s).
    heartbeat_s : float or None
        Heartbeat period (s; module docstring); None: no heartbeat (a drive of 1991).
        Default: :data:`HEARTBEAT_PERIOD_S` on a ``port``, none on a ``connection``.

    Raises
    ------
    ValueError
        Without a port or a connection.
    """

    def __init__(self, port: str | None = None, *, connection=None, baudrate: int = 9600, timeout: float = 0.5,
                 expect_echo: bool = True, clock=time.monotonic, max_rate_hz: float = 7.0,
                 rate_tolerance_s: float = 0.015, heartbeat_s: float | None | str = "default"):
        super().__init__(clock, max_rate_hz, rate_tolerance_s)
        if heartbeat_s == "default":
            heartbeat_s = HEARTBEAT_PERIOD_S if connection is None else None
        if connection is None:
            if port is None:
                raise ValueError("give a serial port or an open connection")
            import serial
            connection = serial.serial_for_url(port, baudrate=baudrate, timeout=timeout, write_timeout=timeout)
        self.conn = connection
        self.timeout = float(timeout)
        self.expect_echo = bool(expect_echo)
        self.log: list = []
        self._line = threading.RLock()
        self._last_ok = time.monotonic()
        #: why the heartbeat found the line dead (None while it works)
        self.heartbeat_error: str | None = None
        #: called once, from the heartbeat thread, with the reason when the line is found dead
        self.on_link_lost = None
        self.n_heartbeats = 0
        self._hb_stop = threading.Event()
        self._hb = None
        if heartbeat_s is not None:
            if not heartbeat_s > 0:
                raise ValueError(f"heartbeat_s must be positive or None, got {heartbeat_s!r}")
            self.heartbeat_s = float(heartbeat_s)
            self._hb = threading.Thread(target=self._heartbeat, name="tuken-actuator-heartbeat", daemon=True)
            self._hb.start()

    def _heartbeat(self) -> None:
        while not self._hb_stop.wait(self.heartbeat_s):
            if time.monotonic() - self._last_ok < self.heartbeat_s:
                continue                         # a command went out: that was the heartbeat
            try:
                self.transact(HEARTBEAT)
                self.n_heartbeats += 1
                continue
            except ActuatorLinkError as exc:     # the port itself failed: at once
                why = f"heartbeat: {exc}"
            except ActuatorError as exc:
                silent = time.monotonic() - self._last_ok
                if silent < HEARTBEAT_TIMEOUT_S:
                    continue                     # one late echo under load is not a trip
                why = f"heartbeat: no good acknowledgement for {silent:.1f} s ({exc})"
            if self._hb_stop.is_set():
                return
            self.heartbeat_error = why
            cb = self.on_link_lost
            if cb is not None:
                try:
                    cb(why)
                except Exception:                # the loop still trips on heartbeat_error
                    pass
            return

    def _send(self, kind: str, value: int) -> None:
        text = format_move(value) if kind == "move" else (STOP if kind == "stop" else
                                                          (SLEW_OPEN if value > 0 else SLEW_CLOSE))
        self.transact(text)

    def transact(self, text: str) -> str:
        """Write ``text + CR`` and read the echo.

        Parameters
        ----------
        text : str
            One command.

        Returns
        -------
        str
            The echo (checked), or '' without echo.

        Raises
        ------
        ActuatorTimeout
            No echo in time.
        ActuatorProtocolError
            A garbled echo.
        ActuatorLinkError
            Any failure of the port itself (pyserial, termios, OS errors, a closed port); all
            three are :class:`ActuatorError`.
        """
        with self._line:
            try:
                got = self._transact(text)
            except ActuatorError:
                raise
            except Exception as exc:     # SerialException, PortNotOpenError, termios.error, OSError, ...
                raise ActuatorLinkError(f"serial line failed sending {text.strip()!r}: "
                                        f"{type(exc).__name__}: {exc}") from exc
            self._last_ok = time.monotonic()
            return got

    def _transact(self, text: str) -> str:
        if hasattr(self.conn, "reset_input_buffer"):
            self.conn.reset_input_buffer()
        self.conn.write(text.encode("ascii") + b"\r")
        if hasattr(self.conn, "flush"):
            self.conn.flush()
        self.log.append(text)
        if not self.expect_echo:
            return ""
        reply = self.conn.read_until(b"\r")
        if not reply.endswith(b"\r"):
            raise ActuatorTimeout(f"no acknowledgement of {text.strip()!r} within {self.timeout:.2f} s"
                                  + (f" (got {reply!r})" if reply else ""))
        got = reply[:-1].decode("ascii", "replace").strip()
        if got == REFUSED:
            raise ActuatorProtocolError(f"the drive refused {text.strip()!r} (its watchdog has closed the rack)")
        if got != text.strip():
            raise ActuatorProtocolError(f"garbled acknowledgement of {text.strip()!r}: {reply!r}")
        return got

    def close(self) -> None:
        self._hb_stop.set()
        if self._hb is not None and self._hb.is_alive() and threading.current_thread() is not self._hb:
            self._hb.join(timeout=2.0 + self.timeout)
        try:
            self.conn.close()
        except Exception:   # closing a broken port must not hide the original error
            pass


class SimulatedActuator(Actuator):
    """The simulated plant's actuator, driven directly (no serial line).

    Parameters
    ----------
    plant : tuken.plant.EngineDynoPlant
    clock : callable, optional
        Default: the plant's time.
    max_rate_hz : float
        The actuator microprocessor's command rate limit (7 Hz, Section 5.6).
    rate_tolerance_s : float
        Allowance for the 50 Hz / 10 ms timing quantisation (s).
    """

    def __init__(self, plant, clock=None, max_rate_hz: float = 7.0, rate_tolerance_s: float = 0.015):
        super().__init__(clock or (lambda: plant.t), max_rate_hz, rate_tolerance_s)
        self.plant = plant

    def _send(self, kind: str, value: int) -> None:
        p = self.plant
        if kind == "move":
            p.command_steps(value)
        elif kind == "stop":
            p.stop_actuator()
        else:
            p.slew(value)
