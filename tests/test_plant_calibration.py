"""The shipped calibration: identified models of the simulated cell vs the printed targets.

Only a fast subset: the full fit is ``tuken.plant.calibrate.calibrate()`` (benchmarks/notes).
"""
import json
from importlib import resources

import numpy as np
import pytest

from tuken.hardware import SimulatedTestCell
from tuken.ident import identify_step
from tuken.plant import PlantParameters, load_calibrated
from tuken.plant.calibrate import TARGETS, band_speeds, static_gains, step_records


@pytest.fixture(scope="module")
def idle_models():
    with SimulatedTestCell(seed=0) as cell:
        cell.startup()
        rt, rs = cell.step_tests(100, 100)
    return identify_step(rt.y, 100), identify_step(rs.y, 100)


def test_shipped_file_has_units_and_achieved_table():
    doc = json.loads(resources.files("tuken.data").joinpath("cell_calibrated.json").read_text())
    p = PlantParameters.from_dict(doc["parameters"])
    assert p == load_calibrated()
    assert doc["achieved"] and all(len(r) == 4 for r in doc["achieved"])
    assert p.inertia_slugft2 == pytest.approx(0.2748081 * 2 * 60 / (2 * np.pi), rel=1e-3)


def test_throttle_torque_like_table_6_1(idle_models):
    c = idle_models[0].candidate(2)
    t = TARGETS["table_6_1_case2"]
    assert c.damping == pytest.approx(t["damping"], abs=0.12)
    assert c.natural_frequency == pytest.approx(t["natural_frequency"], abs=0.4)
    assert 0.34 <= c.delay_s <= 0.50
    assert c.num[-1] / c.den[-1] == pytest.approx(t["num"][0] / t["den"][-1], rel=0.1)
    assert 100 < c.sse < 700                          # residual noise of the printed size (355)
    assert idle_models[0].candidate(1).sse > 5 * c.sse  # first order unsuitable (Section 6.1)


def test_speed_torque_like_table_6_3(idle_models):
    c = idle_models[1].candidate(2)
    t = TARGETS["table_6_3_case2"]
    assert c.damping == pytest.approx(t["damping"], abs=0.2)
    assert c.natural_frequency == pytest.approx(t["natural_frequency"], abs=0.45)
    assert 0.34 <= c.delay_s <= 0.50
    assert c.num[-1] / c.den[-1] == pytest.approx(t["num"][0] / t["den"][-1], rel=0.1)
    assert 80 < c.sse < 700
    assert idle_models[1].candidate(1).sse > 3 * c.sse


def test_speed_gain_rises_with_speed_as_table_6_11():
    ks = [static_gains(load_calibrated(), r)[1] for r in band_speeds()]
    assert np.all(np.diff(ks) > 0)
    assert ks[0] == pytest.approx(TARGETS["table_6_11_gain"][0], rel=0.1)


def test_wider_prefilter_gives_faster_identified_dynamics():
    # Section 6.6: switching to 6.5 rad/s changes the identified dynamics (faster, more noise)
    yt1, _ = step_records(load_calibrated(), 1.45)
    yt6, _ = step_records(load_calibrated(), 6.5)
    w1 = identify_step(yt1, 100, models=(2,), refine_delay=False).candidate(2).natural_frequency
    w6 = identify_step(yt6, 100, models=(2,), refine_delay=False).candidate(2).natural_frequency
    assert w6 > 1.3 * w1
