"""TestCell on the simulated plant: procedures, safety trips, watchdog, journal."""
import math
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from tuken.hardware import (
    ControlLoopAbort,
    LimitSwitchTrip,
    MeasurementTrip,
    SafetyStop,
    SimulatedTestCell,
    WatchdogTrip,
    journal_samples,
    read_journal,
)


@pytest.fixture(scope="module")
def idle_cell():
    cell = SimulatedTestCell(seed=5)
    cell.startup()
    return cell


def test_startup_reaches_idle_at_about_zero_torque(idle_cell):
    m = idle_cell.read()
    assert abs(m.speed_rpm - 1200) < 15
    # the zero-torque adjustment (IDENT's M-5/M+5 slews, repeated after 3-s settles) aims at
    # 0..20 ft-lb; the measured torque lags the rack by about 2 s at idle, where 0.1 V of rack is
    # about 60 ft-lb, so its last slew can end one overshoot away: seeds 0-11 end at -27..3 ft-lb
    # (seed 5: -24).  About zero: within one such overshoot of the band, and not at the rail.
    assert -35 <= m.torque_ftlb <= 55
    assert 1.4 < m.actuator_volts < 4.35
    assert m.t == m.time_s and m.position_v == m.actuator_volts


def test_step_tests_follow_ident():
    with SimulatedTestCell(seed=3) as cell:
        cell.startup()
        rt, rs = cell.step_tests(100, 100)
    for r in (rt, rs):
        assert r.y.shape == (500,) and r.step_index == 250 and r.h == 0.02
        assert np.allclose(np.diff(r.t), 0.02)
        pre = r.y[:249]
        assert np.all(np.isfinite(r.y))
        # nothing happens before the step (beyond noise), a clear rise after it
        assert np.ptp(pre) < 12
        assert np.mean(r.y[-50:]) - np.mean(pre) > 50
    assert rt.operating_rpm == 1300 and rt.input_change == 100
    assert rs.input_change == -100 and rs.amplitude == 100
    assert np.mean(rs.speed_rpm[-50:]) == pytest.approx(1200, abs=10)
    assert np.mean(rs.speed_rpm[:200]) == pytest.approx(1300, abs=10)
    assert cell.tripped is None


def test_cell_is_deterministic_given_seed():
    out = []
    for _ in range(2):
        with SimulatedTestCell(seed=11) as cell:
            cell.startup()
            out.append([cell.read().torque_ftlb for _ in range(3)] + [cell.time_s])
    assert out[0] == out[1]


def test_travel_limits_and_rate_limit_enforced(idle_cell):
    cell = idle_cell
    m = cell.read()
    imax = int((m.actuator_volts - 1.40) * 490.2)
    cell.advance(0.2)
    assert cell.command_steps(5000) == imax            # clipped like IMAX of the listing
    assert cell.command_steps(-10) == 0                # 7 Hz: held, not sent
    assert cell.actuator.pending == -10
    cell.advance(0.2)                                  # sent by the clock tick
    assert cell.actuator.pending == 0
    cell.advance(1.0)
    assert cell.read().actuator_volts == pytest.approx(1.40 + 10 / 490.2, abs=0.01)
    with pytest.raises(ValueError):
        cell.command_steps(float("nan"))
    with pytest.raises(TypeError):
        cell.command_steps("5")


def test_small_command_policies():
    for policy, expect in (("zero", 0), ("accumulate", 0), ("send", 3)):
        cell = SimulatedTestCell(seed=0, small_command_policy=policy, noise=False)
        cell.startup()
        cell.advance(0.5)
        assert cell.command_steps(3) == expect
        if policy == "accumulate":
            cell.advance(0.2)
            assert cell.command_steps(4) == 7           # held steps are not lost
    with pytest.raises(ValueError):
        SimulatedTestCell(small_command_policy="drop")


def test_nan_torque_trips_to_safe_state(tmp_path):
    j = tmp_path / "nan.jsonl"
    with pytest.raises(MeasurementTrip, match="torque measurement is nan"):
        with SimulatedTestCell(seed=1, journal=j) as cell:
            cell.startup()
            cell.command_steps(40)
            for k in range(100):
                if k == 50:
                    cell.plant.torque_override = float("nan")
                cell.read()
                cell.wait_next(0.2)
    rows = read_journal(j)
    s = [r for r in rows if r["k"] == "s"]
    nan_i = next(i for i, r in enumerate(s) if isinstance(r["torque"], float) and math.isnan(r["torque"]))
    assert nan_i > 50                                   # every sample up to the fault is on disk
    trip = next(r for r in rows if r.get("event") == "trip")
    assert trip["kind"] == "MeasurementTrip"
    assert s[-1]["pos_v"] > 4.35 and cell.plant.wset == 0.0
    with pytest.raises(SafetyStop):
        cell.read()                                     # the cell stays stopped


def test_exception_in_control_loop_gives_safe_state(tmp_path):
    j = tmp_path / "exc.jsonl"
    with pytest.raises(ZeroDivisionError):
        with SimulatedTestCell(seed=1, journal=j) as cell:
            cell.startup()
            cell.command_steps(60)
            cell.advance(2.0)
            1 / 0
    assert cell.tripped.startswith("exception in control loop: ZeroDivisionError")
    assert cell.trip_class is ControlLoopAbort
    assert cell.plant.actuator.volts > 4.35 and cell.plant.wset == 0.0
    assert any(r.get("event") == "trip" for r in read_journal(j))


def test_missed_deadlines_trip_the_watchdog(tmp_path):
    j = tmp_path / "wd.jsonl"
    with pytest.raises(WatchdogTrip, match="deadlines missed"):
        with SimulatedTestCell(seed=1, journal=j) as cell:
            cell.startup()
            for k in range(20):
                cell.read()
                if k > 5:
                    cell.advance(0.5)                   # the "computation" overruns the 0.2 s period
                cell.wait_next(0.2)
    assert cell.plant.actuator.volts > 4.35 and cell.plant.wset == 0.0
    ev = [r["event"] for r in read_journal(j) if r["k"] == "e"]
    assert ev.count("deadline_missed") == 3


def test_hung_loop_trips_wall_clock_watchdog():
    cell = SimulatedTestCell(seed=1, hang_timeout_s=0.2)
    with pytest.raises(WatchdogTrip, match="silent"):
        with cell:
            cell.startup()
            time.sleep(0.5)                             # the loop hangs
            cell.read()
    assert cell.plant.wset == 0.0 and cell.plant.actuator.volts > 4.35


def test_limit_switch_guard():
    cell = SimulatedTestCell(seed=1, noise=False)
    cell.startup()
    act = cell.plant.actuator
    act.steps = act.target = (4.40 - 1.1) * 490.2       # carriage beyond the 1.2 V switch
    cell.plant.step()
    with pytest.raises(LimitSwitchTrip):
        cell.read()
    assert cell.plant.wset == 0.0


def test_normal_exit_closes_rack_and_stops_dyno(tmp_path):
    j = tmp_path / "ok.jsonl"
    with SimulatedTestCell(seed=2, journal=j) as cell:
        cell.startup()
        cell.command_steps(50)
        cell.advance(2)
    assert cell.tripped is None and cell.plant.wset == 0.0 and cell.plant.actuator.volts > 4.35
    assert journal_samples(j)["t"].size > 100


def test_journal_survives_kill(tmp_path):
    j = tmp_path / "killed.jsonl"
    code = textwrap.dedent(f"""
        import sys
        from tuken.hardware import SimulatedTestCell
        cell = SimulatedTestCell(seed=0, journal={str(j)!r}, speedup=20.0)
        cell.startup()
        print("ready", flush=True)
        while True:
            cell.read(); cell.wait_next(0.02)
    """)
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(0.5)
        os.kill(p.pid, signal.SIGKILL)
        p.wait(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
    s = journal_samples(j)
    assert s["t"].size > 1000                          # startup + paced loop, nothing lost
    assert np.all(np.diff(s["t"]) >= -1e-9)


def test_prefilter_and_turbo_variants():
    a = SimulatedTestCell(prefilter_rad_s=6.5, seed=0)
    b = SimulatedTestCell(prefilter=6.5, turbocharged=False, seed=0)
    assert a.plant.prefilter_rad_s == b.plant.prefilter_rad_s == 6.5
    assert b.describe()["turbocharged"] is False
    with pytest.raises(ValueError):
        SimulatedTestCell(prefilter_rad_s=-1)
    with pytest.raises(ValueError):
        SimulatedTestCell(serial_small_command_loss=2.0)
