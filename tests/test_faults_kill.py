"""kill -TERM and kill -KILL of ``python -m tuken run --cell emulated --out D``.

The run is a subprocess on the emulated cell: the real serial driver over a pty to the
actuator drive, which runs in its own process (``tuken.hardware.drive``).  SIGTERM: the
run's signal handler brings the cell to the safe state through the line and the run ends
INVALID with the signal as its reason.  SIGKILL: nothing in the host runs any more; the
drive's watchdog closes the rack.  Either way ``D`` holds a readable partial run.
Generous timeouts with polling (the machine may be loaded), no fixed sleeps.
"""
import os
import signal
import subprocess
import sys
import time

import pytest

from tuken.hardware import read_journal, read_run_record
from tuken.hardware.drive import read_drive_state


def _poll(cond, timeout_s, what):
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        v = cond()
        if v:
            return v
        time.sleep(0.2)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


def _n_seconds(d):
    try:
        with open(os.path.join(d, "seconds.csv")) as fh:
            return max(0, sum(1 for ln in fh if ln.endswith("\n")) - 1)
    except FileNotFoundError:
        return 0


def _start(d):
    env = dict(os.environ, TQDM_DISABLE="1")
    # the robust configuration: the listing's own controller goes unstable 11 s into the cycle on
    # this cell (0.55 s of wall time at speedup 20), and a signal that comes later finds a run that
    # has already stopped itself and closed the rack (no watchdog event to wait for)
    return subprocess.Popen([sys.executable, "-m", "tuken", "run", "--cell", "emulated", "--speedup", "20",
                             "--config", "robust", "--no-progress", "--out", str(d)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


@pytest.mark.slow
def test_killed_runs_leave_rack_closed_and_a_readable_partial_run(tmp_path):
    # the SIGTERM and the SIGKILL run go at once (each spends its time importing, paced by its
    # clock or waiting on its drive, not computing): each gets its signal after its own fifth
    # per-second record
    procs = {sig: (tmp_path / sig, _start(tmp_path / sig)) for sig in ("TERM", "KILL")}
    try:
        left = set(procs)
        t_end = time.monotonic() + 600
        while left and time.monotonic() < t_end:
            for sig in sorted(left):
                d, proc = procs[sig]
                assert proc.poll() is None, proc.communicate()[1].decode()[-2000:]
                if _n_seconds(d) >= 5:
                    os.kill(proc.pid, getattr(signal, "SIG" + sig))
                    left.discard(sig)
            time.sleep(0.2)
        assert not left, f"timed out after 600 s waiting for five per-second records of {sorted(left)}"
        for _, proc in procs.values():
            proc.wait(timeout=300)
    finally:
        for _, proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    for sig, (d, proc) in procs.items():
        _check(sig, d, proc)


def _check(sig, d, proc):
    rec = read_run_record(d)
    assert rec["n_seconds"] >= 5 and rec["n_samples"] > 1000
    secs = rec["seconds"]
    assert list(secs["second"][:5]) == [0, 1, 2, 3, 4]
    rows = read_journal(d / "journal.jsonl")
    if sig == "TERM":
        assert proc.returncode == 3                      # an INVALID run, not a crash
        assert rec["state"] == "stopped" and "SIGTERM" in rec["reason"]
        assert rec["status"]["stopped_at_s"] is not None
        safe = [r for r in rows if r.get("event") == "safe_state"]
        assert safe and safe[-1]["rack_closed"] and safe[-1]["dyno_stopped"]
        assert [r for r in rows if r["k"] == "s"][-1]["pos_v"] > 4.35
        drive = _poll(lambda: [e for e in read_drive_state(d / "actuator_drive.jsonl")
                               if e["event"] in ("link_closed", "rack_closed")], 120, "the drive's last event")
        assert drive[-1]["rack"] == "closed"
    else:
        assert proc.returncode == -signal.SIGKILL
        assert rec["state"] == "killed" and "killed" in rec["reason"]
        # the host could not close the rack: the drive's watchdog did
        ev = _poll(lambda: [e for e in read_drive_state(d / "actuator_drive.jsonl")
                            if e["event"] == "rack_closed"], 120, "the drive watchdog closing the rack")
        assert ev[-1]["by"] == "actuator watchdog" and ev[-1]["position_v"] > 4.35
        assert ev[-1]["from_v"] < 4.35                   # it was open when the host died
        assert any(e["event"] == "watchdog" for e in read_drive_state(d / "actuator_drive.jsonl"))
