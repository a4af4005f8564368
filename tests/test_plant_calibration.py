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
    return (identify_step(rt.y, 100, method="pmf-1991"), identify_step(rs.y, 100, method="pmf-1991"))


def test_shipped_file_has_units_and_achieved_table():
    doc = json.loads(resources.files("tuken.data").joinpath("cell_calibrated.json").read_text())
    p = PlantParameters.from_dict(doc["parameters"])
    assert p == load_calibrated()
    assert doc["achieved"] and all(len(r) == 4 for r in doc["achieved"])
    assert "pmf-1991" in doc["fit"]["method"]
    assert p.inertia_slugft2 == pytest.approx(0.2748081 * 2 * 60 / (2 * np.pi), rel=1e-3)


def test_noise_is_mostly_white_at_the_converter():
    """The engine module's argument: broadband pickup after the prefilter dominates the noise."""
    p = load_calibrated()
    prefiltered = p.torque_noise_ftlb_rthz * np.sqrt(1.45 / 4.0)
    assert p.adc_noise_ftlb > 3 * prefiltered and p.adc_noise_ftlb > 3 * p.combustion_noise_ftlb


def test_dyno_zeros_sit_beside_the_slow_poles():
    """PI zero K_i/K_p beside the 1.45 rad/s prefilter; reference lag beside the droop zero K_g/J'."""
    p = load_calibrated()
    assert p.dyno_ki_ftlb_rpms / p.dyno_kp_ftlb_rpm == pytest.approx(1.45, rel=0.1)
    kg = static_gains(p, 1300.0)[1]
    jp = p.inertia_slugft2 * 2 * np.pi / 60
    assert 1.0 / p.dyno_tau_r_s == pytest.approx(kg / jp, rel=0.1)
    zeta_gov = p.gov_beta_ns_m / (2 * np.sqrt(p.gov_k_n_m * p.gov_me_kg))
    assert 0.5 < zeta_gov < 1.5


def _check_second_order(res, table, sse_range):
    c = res.candidate(2)
    t = TARGETS[table]
    assert 0.34 <= c.delay_s <= 0.46
    assert c.num[-1] / c.den[-1] == pytest.approx(t["num"][0] / t["den"][-1], rel=0.1)
    lo, hi = sse_range
    assert lo / 2 < c.sse < 2 * hi                    # Tables B.1/B.2, half to twice the printed range
    assert res.candidate(1).sse > 1.5 * c.sse          # first order unsuitable (Section 6.1)
    # the cell's records are more damped than the engine's (the fingerprint reports it)
    assert 0.8 < c.damping < 1.45 and 1.5 < c.natural_frequency < 2.5
    return c


def test_throttle_torque_second_order_as_table_6_1(idle_models):
    _check_second_order(idle_models[0], "table_6_1_case2", (316, 393))


def test_speed_torque_second_order_as_table_6_3(idle_models):
    _check_second_order(idle_models[1], "table_6_3_case2", (149, 288))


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
