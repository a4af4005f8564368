"""The actuator drive process killed (SIGKILL) or stopped (SIGSTOP) while the host runs, and the
host stopped for longer than the heartbeat timeout.

Drive dead or stopped: the host trips within one command (or heartbeat), the rack cannot be
closed through the line, so the host cuts the fuel on the shutoff line and verifies the cut
(line read back, torque at motoring with the dynamometer holding the speed), then stops the
dynamometer.  Host stopped: the drive hears no heartbeat for
:data:`~tuken.hardware.actuator.HEARTBEAT_TIMEOUT_S`, closes the rack and latches; the host,
continued, trips and verifies the rack closed.
"""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from tuken.cycle import denormalize
from tuken.hardware import read_journal, read_run_record
from tuken.hardware.actuator import HEARTBEAT_TIMEOUT_S
from tuken.hardware.drive import drive_test_cell, read_drive_state
from tuken.run import run_cycle

SHORT = denormalize().segment(0, 40)


def _poll(cond, timeout_s, what):
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        v = cond()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


@pytest.mark.parametrize("sig", ["KILL", "STOP"])
@pytest.mark.parametrize("phase", ["step tests", "mid-cycle", "safe stop"])
def test_drive_killed_or_stopped_ends_with_the_fuel_cut_verified(tmp_path, sig, phase, request, monkeypatch):
    from tuken.hardware.safe_state import SafeState
    # the drive is dead or stopped: there is no actuator-side watchdog for the safe stop to wait for
    monkeypatch.setattr(SafeState, "SAFE_STOP_MIN_WALL_S", 0.2)
    # and the rack stays open: watch it for 30 s of cell time, not 120 s (the fuel cut comes at
    # once on the failed line, its verification within FUEL_CUT_VERIFY_S = 10 s)
    monkeypatch.setattr(SafeState, "SAFE_STOP_TIMEOUT_S", 30.0)
    # after the preparation: a prepared strategy, the cycle follows the start-up
    strategy = "one-shot" if phase == "step tests" else request.getfixturevalue("prepared_one_shot")
    cell = drive_test_cell(tmp_path / "drive.jsonl", seed=1, timeout=0.3, journal=tmp_path / "j.jsonl")
    proc = cell.emulator.proc
    ev, ti, ss, rd, su = cell._event, cell.to_idle, cell.safe_stop, cell.read, cell.startup
    state = {"k": None, "done": False}

    def fire():
        if not state["done"]:
            state["done"] = True
            os.kill(proc.pid, getattr(signal, "SIG" + sig))

    def event(name, **kw):
        ev(name, **kw)
        if phase == "step tests" and name == "step_test":
            fire()

    def to_idle():
        m = ti()
        state["k"] = 0
        return m

    def startup(*a, **k):
        m = su(*a, **k)
        if phase != "step tests":
            state["k"] = 0
        return m

    def read():
        if state["k"] is not None:
            state["k"] += 1
            if phase == "mid-cycle" and state["k"] == 150:
                fire()
            if phase == "safe stop" and state["k"] == 40:
                cell.plant.actuator.stuck = True        # a trip (stuck carriage), the drive dies in the stop
        return rd()

    def safe_stop(*a, **k):
        if phase == "safe stop":
            fire()
        return ss(*a, **k)

    cell._event, cell.to_idle, cell.safe_stop, cell.read, cell.startup = event, to_idle, safe_stop, read, startup
    try:
        run = run_cycle(strategy, cell=cell, cycle=SHORT, progress=False,
                        strategy_options={"config": "robust"} if phase == "step tests" else None)
    finally:
        if sig == "STOP":
            os.kill(proc.pid, signal.SIGKILL)
        cell.close()
    assert state["done"] and not run.completed
    s = cell.safe_state
    assert s["verified"] and s["dyno_stopped"] and cell.plant.wset == 0.0, s
    # the drive cannot close the rack: the fuel cut did, verified by the torque
    assert s["rack_closed"] or (s["fuel_cut"] and s["fuel_cut_verified"]), s
    if not s["rack_closed"]:
        assert s["fuel_cut_torque_ftlb"] <= -10.0
    assert any(r.get("event") == "fuel_shutoff" for r in read_journal(tmp_path / "j.jsonl")) or s["rack_closed"]


@pytest.mark.slow
def test_host_stopped_longer_than_the_heartbeat_timeout(tmp_path):
    d = tmp_path / "run"
    env = dict(os.environ, TQDM_DISABLE="1")
    proc = subprocess.Popen([sys.executable, "-m", "tuken", "run", "--cell", "emulated", "--speedup", "20",
                             "--config", "robust", "--no-progress", "--out", str(d)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        def in_step_tests():
            try:
                return any(r.get("event") == "step_test" for r in read_journal(d / "journal.jsonl"))
            except (FileNotFoundError, ValueError):
                return False
        _poll(lambda: in_step_tests() or proc.poll() is not None, 600, "the step tests")
        assert proc.poll() is None, proc.communicate()[1].decode()[-2000:]
        os.kill(proc.pid, signal.SIGSTOP)                  # the host hangs
        try:
            ev = _poll(lambda: [e for e in read_drive_state(d / "actuator_drive.jsonl")
                                if e["event"] == "rack_closed"], 10 * HEARTBEAT_TIMEOUT_S + 30,
                       "the drive's watchdog")
        finally:
            os.kill(proc.pid, signal.SIGCONT)
        proc.wait(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    wd = [e for e in read_drive_state(d / "actuator_drive.jsonl") if e["event"] == "watchdog"]
    assert wd and ("no command or heartbeat" in wd[0]["reason"] or "did not answer" in wd[0]["reason"])
    assert ev[0]["by"] == "actuator watchdog"
    assert proc.returncode == 3, proc.stderr.read().decode()[-2000:]     # stopped, verified safe
    rec = read_run_record(d)
    status = json.loads((d / "status.json").read_text())
    assert rec["state"] == "stopped" and status["cell_verified_safe"] is True
    assert rec["safe_state"]["verified"]
