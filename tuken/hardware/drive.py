"""The actuator drive in its own process: a watchdog that outlives the host (SIGKILL).

A real step-motor drive is a separate box: when the host computer dies, the drive's own
watchdog closes the rack.  :class:`ActuatorEmulator` is a thread of the host process and
dies with it; this module runs the same command set in a **separate process** (``python
-m tuken.hardware.drive --state FILE``), started in its own session so that a signal to
the host's process group does not reach it:

* the drive opens a pseudo-terminal and serves the actuator command set on it (the host's
  :class:`~tuken.hardware.actuator.SerialActuator` opens it like ``COM1``);
* each command it receives is passed to the host over the drive's stdin/stdout (the
  host applies it to the simulated carriage and answers with the carriage position) and
  only then acknowledged on the line -- the position is the drive's own record;
* when that link ends (the host exited or was killed) with the rack not closed, the
  drive closes the rack itself (``M-5`` at the slew speed, 150 steps/s, from the last
  known position) and appends the outcome to the state file (JSON lines: ``start``,
  ``watchdog``, ``rack_closed`` or ``link_closed``);
* the heartbeat watchdog (:data:`~tuken.hardware.actuator.HEARTBEAT_TIMEOUT_S`, 2 s): when no
  command or heartbeat (``H``) arrives on the line for that long -- a hung or stopped
  (SIGSTOP) host, a dead host port -- or the host side does not answer a relayed command,
  the drive closes the rack the same way, relays ``M-5`` to the carriage and latches
  (commands that open are answered ``!``).

:func:`drive_test_cell` is :func:`~tuken.hardware.emulated_test_cell` with this drive.
"""
from __future__ import annotations

import argparse
import json
import os
import select
import subprocess
import sys
import threading
import time
import tty

from tuken.cell import STEPS_PER_VOLT

from .actuator import HEARTBEAT_TIMEOUT_S, REFUSED, parse_command
from .emulator import apply_command

__all__ = ["drive_test_cell", "DriveLink", "read_drive_state", "serve"]

#: closed-rack position (V) and slew speed (steps/s, steps per volt) of the drive's carriage
CLOSED_V = 4.40
SLEW_STEPS_S = 150.0


def _log(path, **doc) -> None:
    doc.setdefault("wall", time.time())
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(json.dumps(doc) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def read_drive_state(path) -> list[dict]:
    """The drive's state file as a list of events (complete lines only).

    Parameters
    ----------
    path : path
        The state file (JSON lines); a missing file is no events.

    Returns
    -------
    list of dict
    """
    out = []
    try:
        with open(path, encoding="utf-8") as fh:
            for line in fh:
                if line.endswith("\n"):
                    out.append(json.loads(line))
    except FileNotFoundError:
        pass
    return out


def serve(state_path: str, timeout_s: float = HEARTBEAT_TIMEOUT_S) -> int:
    """The drive process: serve the pty, relay to the host, close the rack when it is gone.

    Parameters
    ----------
    state_path : str
        The state file the drive appends its events to.
    timeout_s : float
        The heartbeat watchdog (s): with no command or heartbeat for this long (a hung,
        stopped or killed host, a dead host port), or no answer of the host's side for this
        long, the drive closes the rack and latches (refusing every command that opens).

    Returns
    -------
    int
        Exit code (0).
    """
    master, slave = os.openpty()
    tty.setraw(slave)
    port = os.ttyname(slave)
    _log(state_path, event="start", pid=os.getpid(), port=port, heartbeat_timeout_s=timeout_s)
    fd_in, fd_out = sys.stdin.fileno(), sys.stdout.fileno()
    os.write(fd_out, f"PORT {port}\n".encode())
    pos_v = None
    buf = b""
    inbuf = b""
    host_gone = False
    last_rx = None                       # armed by the first command
    latched = False
    seq = 0

    def relay(kind, value):
        nonlocal seq
        seq += 1
        os.write(fd_out, f"C {kind} {value} {seq}\n".encode())
        return seq

    def host_line(want):
        """The host side's answer to relay ``want``: a line, None (the link ended) or "" (no
        answer in time); answers to earlier relays (late) are dropped."""
        nonlocal inbuf
        t_end = time.monotonic() + timeout_s
        while True:
            while b"\n" in inbuf:
                line, inbuf = inbuf.split(b"\n", 1)
                parts = line.split()
                if len(parts) == 3 and parts[2] == str(want).encode():
                    return line
            left = t_end - time.monotonic()
            if left <= 0:
                return ""
            r, _, _ = select.select([fd_in], [], [], left)
            if not r:
                continue
            chunk = os.read(fd_in, 4096)
            if not chunk:
                return None
            inbuf += chunk

    def close_rack(why: str) -> None:
        nonlocal latched, pos_v
        latched = True
        start_v = CLOSED_V if pos_v is None else pos_v
        _log(state_path, event="watchdog", reason=f"{why}: closing the rack (M-5), latched", position_v=start_v)
        try:                              # the carriage (the host side's plant) slews closed
            relay("slew", -1)
        except OSError:
            pass
        time.sleep(max(0.0, (CLOSED_V - start_v) * STEPS_PER_VOLT / SLEW_STEPS_S))
        pos_v = CLOSED_V
        _log(state_path, event="rack_closed", rack="closed", position_v=CLOSED_V, by="actuator watchdog",
             from_v=start_v)

    while not host_gone:
        r, _, _ = select.select([master, fd_in], [], [], 0.1)
        if fd_in in r:                      # nothing is sent unasked but acks: this is the end of the link
            chunk = os.read(fd_in, 4096)
            if not chunk:
                break
            inbuf += chunk
        if not latched and last_rx is not None and time.monotonic() - last_rx > timeout_s:
            close_rack(f"no command or heartbeat from the host for {time.monotonic() - last_rx:.1f} s")
        if master not in r:
            continue
        buf += os.read(master, 256)
        while b"\r" in buf:
            line, buf = buf.split(b"\r", 1)
            text = line.decode("ascii", "replace")
            try:
                kind, value = parse_command(text)
            except ValueError:
                os.write(master, b"?\r")
                continue
            last_rx = time.monotonic()
            if kind == "heartbeat":
                os.write(master, b"H\r")
                continue
            if latched and value > 0 and kind in ("move", "slew"):
                os.write(master, REFUSED.encode("ascii") + b"\r")
                continue
            try:
                ack = host_line(relay(kind, value))
            except OSError:
                ack = None
            if ack is None:
                host_gone = True
                break
            if ack == "":                   # the host side does not answer: hung or stopped
                if not latched:
                    close_rack(f"the host side did not answer a command for {timeout_s:g} s")
                continue
            parts = ack.split()
            if parts[0] == b"A":
                pos_v = float(parts[1])
            os.write(master, text.strip().encode("ascii") + b"\r")
    # the link has ended: the drive's watchdog
    if pos_v is not None and pos_v > CLOSED_V - 0.06:     # the cell's "closed" is > 4.35 V, read quantised
        _log(state_path, event="link_closed", rack="closed", position_v=pos_v,
             reason="host closed the link with the rack closed")
        return 0
    start_v = CLOSED_V if pos_v is None else pos_v
    _log(state_path, event="watchdog", reason="host link lost (control channel closed): closing the rack (M-5)",
         position_v=start_v)
    time.sleep(max(0.0, (CLOSED_V - start_v) * STEPS_PER_VOLT / SLEW_STEPS_S))
    _log(state_path, event="rack_closed", rack="closed", position_v=CLOSED_V, by="actuator watchdog",
         from_v=start_v)
    return 0


class DriveLink:
    """Host side of the drive process: starts it and applies its commands to ``plant``.

    Parameters
    ----------
    plant : tuken.plant.EngineDynoPlant
    state_path : path
        The drive's state file.
    lock : threading.RLock
        Held while applying commands to the plant.
    """

    def __init__(self, plant, state_path, lock):
        self.plant = plant
        self.lock = lock
        self.state_path = os.fspath(state_path)
        self.received: list = []
        self.proc = subprocess.Popen([sys.executable, "-m", "tuken.hardware.drive", "--state", self.state_path],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, start_new_session=True)
        line = self.proc.stdout.readline().decode().split()
        if len(line) != 2 or line[0] != "PORT":
            self.proc.kill()
            raise RuntimeError(f"the actuator drive process did not start (said {line!r})")
        self.port = line[1]
        self._thread = threading.Thread(target=self._relay, name="tuken-drive-link", daemon=True)
        self._thread.start()

    def _relay(self):
        act = self.plant.actuator
        for line in self.proc.stdout:
            parts = line.decode().split()
            if len(parts) != 4 or parts[0] != "C":
                continue
            kind, value, seq = parts[1], int(parts[2]), parts[3]
            self.received.append((kind, value))
            with self.lock:
                apply_command(self.plant, kind, value)
                v = act.volts
            try:
                self.proc.stdin.write(f"A {v:.4f} {seq}\n".encode())
                self.proc.stdin.flush()
            except (BrokenPipeError, OSError, ValueError):
                return

    def close(self):
        try:
            if self.proc.stdin and not self.proc.stdin.closed:
                self.proc.stdin.close()          # end of the link
        except (BrokenPipeError, OSError):
            pass
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def drive_test_cell(state_path, seed: int | None = 0, prefilter_rad_s: float = 1.45, timeout: float = 0.5,
                    journal=None, speedup: float | None = None, **kw):
    """A :class:`~tuken.hardware.TestCell` whose actuator drive runs in its own process.

    As :func:`~tuken.hardware.emulated_test_cell` (real serial driver over a pty), but the
    drive survives the host: kill the host with SIGKILL and the drive closes the rack and
    records it in ``state_path`` (:func:`read_drive_state`).

    Parameters
    ----------
    state_path : path
        The drive's state file.
    seed, prefilter_rad_s, timeout, journal, speedup, **kw
        As for :func:`~tuken.hardware.emulated_test_cell`.

    Returns
    -------
    TestCell
    """
    from tuken.plant.engine import EngineDynoPlant

    from .simulated import serial_cell

    lock = threading.RLock()
    plant = EngineDynoPlant(None, prefilter_rad_s=prefilter_rad_s, seed=seed)
    return serial_cell(plant, DriveLink(plant, state_path, lock), lock, timeout=timeout, journal=journal,
                       speedup=speedup, **kw)


def main(argv=None) -> int:
    """Parameters
    ----------
    argv : list of str, optional
        ``--state FILE``.

    Returns
    -------
    int
        Exit code.
    """
    p = argparse.ArgumentParser(prog="python -m tuken.hardware.drive", description=__doc__.split("\n\n")[0])
    p.add_argument("--state", required=True, help="state file (JSON lines) the drive appends its events to")
    a = p.parse_args(argv)
    return serve(a.state)


if __name__ == "__main__":
    sys.exit(main())
