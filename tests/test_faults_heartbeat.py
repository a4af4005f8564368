"""The heartbeat both ways, and the host's own serial port failing in every phase of a run.

The host's port is closed under the driver (pyserial then raises ``PortNotOpenError``):
the host trips on its next transaction or heartbeat and cuts the fuel on the independent
shutoff line; the drive, which hears no heartbeat any more, closes the rack itself after
:data:`~tuken.hardware.actuator.HEARTBEAT_TIMEOUT_S`.  Every case ends with the fuel cut
verified: the rack read back closed, or the shutoff line read back cut with the torque at
motoring.  The serial-loss mode of Table 6.12 loses small throttle commands only, never a
heartbeat; and on this loaded machine an idle cell runs for several heartbeat timeouts
without a false trip.
"""
import time

import pytest

from tuken.cycle import denormalize
from tuken.hardware import SafetyStop, emulated_test_cell, read_journal
from tuken.hardware.actuator import HEARTBEAT_TIMEOUT_S
from tuken.hardware.emulator import Faults
from tuken.run import run_cycle

SHORT = denormalize().segment(0, 40)


def _close_host_port(cell):
    cell.actuator.conn.close()        # pyserial: every later write raises PortNotOpenError


def _verified(cell):
    ss = cell.safe_state
    assert ss is not None and ss["verified"] and ss["dyno_stopped"], ss
    assert ss["rack_closed"] or (ss["fuel_cut"] and ss["fuel_cut_verified"]), ss
    assert cell.plant.wset == 0.0
    return ss


#: phases after the preparation: the run gets a prepared strategy and goes from start-up
#: straight into the cycle (the preparation is not what these cases test)
CYCLE_PHASES = ("first second", "last second", "safe stop")


def _hooked_cell(tmp_path, phase):
    cell = emulated_test_cell(seed=1, timeout=0.3, journal=tmp_path / "j.jsonl")
    ev, st, ti, ss, rd, su = cell._event, cell.step_tests, cell.to_idle, cell.safe_stop, cell.read, cell.startup
    state = {"k": None, "done": False}

    def fire():
        if not state["done"]:
            state["done"] = True
            _close_host_port(cell)

    def event(name, **kw):
        ev(name, **kw)
        if (phase, name) in (("start-up", "startup"), ("step tests", "step_test")):
            fire()

    def step_tests(*a, **k):
        out = st(*a, **k)
        if phase == "design":
            fire()                    # the identification and design run with a dead port
        return out

    def to_idle():
        m = ti()
        state["k"] = 0
        state["t0"] = cell.time_s
        return m

    def startup(*a, **k):
        m = su(*a, **k)
        if phase in CYCLE_PHASES:     # a prepared strategy: the cycle follows the start-up
            state["k"] = 0
            state["t0"] = cell.time_s
        return m

    def read():
        if state["k"] is not None:
            state["k"] += 1
            if phase == "first second" and state["k"] == 12:
                fire()
            if phase == "last second" and cell.time_s - state["t0"] >= len(SHORT) - 1.0:
                fire()
            if phase == "safe stop" and state["k"] == 40:
                cell.emulator.faults.garble = True           # a trip, then the port dies in the stop
        return rd()

    def safe_stop(*a, **k):
        if phase == "safe stop":
            fire()
        return ss(*a, **k)

    cell._event, cell.step_tests, cell.to_idle, cell.safe_stop, cell.read, cell.startup = \
        event, step_tests, to_idle, safe_stop, read, startup
    return cell, state


@pytest.mark.parametrize("phase", ["start-up", "step tests", "design", "first second", "last second",
                                   "safe stop"])
def test_host_port_closed_in_every_phase_ends_with_the_fuel_cut_verified(tmp_path, phase, request):
    strategy = request.getfixturevalue("prepared_one_shot") if phase in CYCLE_PHASES else "one-shot"
    cell, state = _hooked_cell(tmp_path, phase)
    try:
        run = run_cycle(strategy, cell=cell, cycle=SHORT, progress=False,
                        strategy_options=None if phase in CYCLE_PHASES else {"config": "robust"})
    finally:
        cell.close()
    assert state["done"], f"the fault was never injected in phase {phase}"
    assert not run.completed and "actuator" in run.abort_reason
    ss = _verified(cell)
    rows = read_journal(tmp_path / "j.jsonl")
    assert any(r.get("event") == "safe_state" and r["verified"] for r in rows)
    # the port is dead: the host could not close the rack, so it cut the fuel; the drive, without
    # heartbeat, closed the rack on its own
    if not ss["rack_closed"]:
        assert ss["fuel_cut_verified"]
    assert any("no command or heartbeat" in w[1] or "line lost" in w[1] for w in cell.emulator.watchdog_trips) \
        or ss["rack_closed"]


def test_heartbeat_lost_trips_the_host_and_the_drive_closes_the_rack(tmp_path):
    # a dead host port while nothing else is sent: only the heartbeat notices
    cell = emulated_test_cell(seed=1, timeout=0.3, journal=tmp_path / "j.jsonl")
    with pytest.raises(SafetyStop, match="heartbeat"):
        with cell:
            cell.startup()
            cell.command_steps(80)
            cell.advance(2.0)
            assert cell.read().actuator_volts < 4.0
            _close_host_port(cell)
            t_end = time.monotonic() + 30
            while cell.actuator.heartbeat_error is None and time.monotonic() < t_end:
                time.sleep(0.05)
            cell.read()
    _verified(cell)
    ev = [r for r in read_journal(tmp_path / "j.jsonl") if r.get("event") == "heartbeat_lost"]
    assert ev and ev[0]["fuel_cut"]
    t_end = time.monotonic() + 30
    while not cell.emulator.watchdog_trips and time.monotonic() < t_end:
        time.sleep(0.05)
    assert "no command or heartbeat" in cell.emulator.watchdog_trips[0][1]
    assert cell.emulator.latched


def test_no_false_trip_under_load_and_serial_loss_spares_heartbeats(tmp_path):
    # an idle cell for 3 heartbeat timeouts of wall time on this loaded machine, with the serial
    # line losing every small throttle command (Table 6.12's mode): heartbeats all arrive
    cell = emulated_test_cell(seed=1, timeout=0.5, faults=Faults(lose_small=1.0))
    with cell:
        cell.startup()
        t_end = time.monotonic() + 3 * HEARTBEAT_TIMEOUT_S
        while time.monotonic() < t_end:
            cell.advance(0.02)
            time.sleep(0.01)
        cell.read()
        assert cell.tripped is None and cell.actuator.heartbeat_error is None
        assert not cell.emulator.watchdog_trips and cell.emulator.n_heartbeats >= 4
