"""The second shutdown channel (fuel shutoff on the DAQ) and an unverified safe state reported loudly.

A stuck carriage cannot close the rack; the safe stop then cuts the fuel on the shutoff line and
verifies the cut two ways: the line read back, and the torque falling to motoring while the
dynamometer holds the speed.  A shutoff that does not act leaves the cell *not verified safe*:
the journal says so (``unsafe``), and ``python -m tuken run`` prints it first, writes it into
``status.json`` and ``run.json`` and exits 4.
"""
import json

import pytest

from tuken.hardware import ActuatorTrip, SimulatedTestCell, read_journal, read_run_record
from tuken.hardware.safety import SafetyLimits

#: cell time the safe stop watches a rack that stays open (the default is 120 s): enough for the
#: fuel cut (at most RACK_NOT_CLOSING_S after the trip) and its verification (FUEL_CUT_VERIFY_S)
CUT_VERIFY_WINDOW_S = 30.0


def _stuck_trip(tmp_path, fault=None, shutoff=True):
    kw = {} if shutoff else {"shutoff": None}
    cell = SimulatedTestCell(seed=1, journal=tmp_path / "j.jsonl", **kw)
    if fault is not None:
        cell.shutoff.fault = fault
    with pytest.raises(ActuatorTrip, match="stuck|differs"):
        with cell:
            cell.startup()
            cell.command_steps(80)
            cell.advance(2.0)
            cell.read()
            cell.plant.actuator.stuck = True          # the carriage jams with the rack open
            cell.command_steps(60)
            for _ in range(20):
                cell.advance(0.2)
                cell.read()
    rows = read_journal(tmp_path / "j.jsonl")
    return cell, rows


def test_stuck_carriage_is_stopped_by_the_fuel_shutoff(tmp_path, monkeypatch):
    from tuken.hardware.safe_state import SafeState
    monkeypatch.setattr(SafeState, "SAFE_STOP_MIN_WALL_S", 0.2)     # no actuator watchdog to wait for
    monkeypatch.setattr(SafeState, "SAFE_STOP_TIMEOUT_S", CUT_VERIFY_WINDOW_S)
    cell, rows = _stuck_trip(tmp_path)
    ss = cell.safe_state
    assert not ss["rack_closed"] and ss["rack_position_v"] < 4.0      # the rack is still open
    assert ss["fuel_cut"] and ss["fuel_cut_verified"] and ss["verified"] and ss["dyno_stopped"]
    assert ss["fuel_cut_torque_ftlb"] <= SafetyLimits().fuel_cut_torque_ftlb
    assert cell.plant.wset == 0.0
    ev = [r for r in rows if r.get("event") == "fuel_shutoff"]
    assert ev and ev[0]["line_cut"] and "not closing" in ev[0]["reason"]
    # the evidence is the torque, with the dynamometer holding the speed (not the speed itself)
    t_cut = ev[0]["t"]
    after = [r for r in rows if r["k"] == "s" and r["t"] >= t_cut]
    assert after[0]["speed"] > 1000 and min(r["torque"] for r in after) < -10.0
    assert not [r for r in rows if r.get("event") == "unsafe"]


@pytest.mark.parametrize("fault, note", [("dead", "does not read back cut"),
                                         ("no_effect", "did not fall to motoring"),
                                         (None, "no fuel shutoff")])
def test_a_shutoff_that_fails_is_reported_not_verified(tmp_path, monkeypatch, fault, note):
    from tuken.hardware.safe_state import SafeState
    monkeypatch.setattr(SafeState, "SAFE_STOP_MIN_WALL_S", 0.2)     # no actuator watchdog to wait for
    monkeypatch.setattr(SafeState, "SAFE_STOP_TIMEOUT_S", CUT_VERIFY_WINDOW_S)
    cell, rows = _stuck_trip(tmp_path, fault=fault, shutoff=fault is not None)
    ss = cell.safe_state
    assert not ss["verified"] and not ss["fuel_cut_verified"] and not ss["rack_closed"]
    assert any(note in n for n in ss["notes"]), ss["notes"]
    unsafe = [r for r in rows if r.get("event") == "unsafe"]
    assert unsafe and "not verified safe" in unsafe[0]["reason"]
    assert cell.describe()["safe_state"]["verified"] is False


def test_cli_exit_4_when_the_cell_is_not_verified_safe(tmp_path, monkeypatch, capsys):
    import tuken.run as run_mod
    from tuken.__main__ import main
    from tuken.hardware.safe_state import SafeState
    monkeypatch.setattr(SafeState, "SAFE_STOP_MIN_WALL_S", 0.2)     # no actuator watchdog to wait for
    monkeypatch.setattr(SafeState, "SAFE_STOP_TIMEOUT_S", CUT_VERIFY_WINDOW_S)

    def jammed_cell(seed=0, **opts):
        cell = SimulatedTestCell(seed=seed, **opts)
        cell.shutoff.fault = "dead"
        start = cell.startup

        def startup(*a, **k):
            m = start(*a, **k)
            cell.plant.actuator.stuck = True          # jams with the rack open after START
            return m
        cell.startup = startup
        return cell
    monkeypatch.setattr(run_mod, "default_cell", jammed_cell)
    d = tmp_path / "run"
    code = main(["run", "--duration", "40", "--no-progress", "--out", str(d)])
    out = capsys.readouterr().out
    assert code == 4
    assert out.splitlines()[0].startswith("STOPPED, CELL NOT VERIFIED SAFE (exit 4)")
    status = json.loads((d / "status.json").read_text())
    assert status["cell_verified_safe"] is False and status["exit_code"] == 4 and status["state"] == "stopped"
    doc = json.loads((d / "run.json").read_text())
    assert doc["cell_verified_safe"] is False and not doc["safe_state"]["verified"]
    assert read_run_record(d)["safe_state"]["verified"] is False
    assert any(r.get("event") == "unsafe" for r in read_journal(d / "journal.jsonl"))
