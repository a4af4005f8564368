"""Scorecard of Chapter 3 and the test-cell calibration: every Comparison has the status recorded here.

If a change in ``tuken.plant``/``tuken.hardware`` (blocks, shipped calibration, procedures) or in
``tuken.ident`` moves a reproduced number across its tolerance, the corresponding assertion fails.
Statuses follow ``book/findings/findings_plant.md`` and the rules in ``tuken/reproduce/ch3_system_modelling.py``.
"""
import math

import matplotlib
import numpy as np
import pytest
from status_helpers import assert_statuses  # noqa: E402

from tuken import reference
from tuken.reproduce import ch3_system_modelling as ch3
from tuken.scorecard import ComparisonTable

matplotlib.use("Agg")

R, P, N = "reproduced", "consistent", "not reproduced"
B, I = "by construction", "inconclusive"

EXPECTED = {
    'table3.1-derived': {
        'total displacement from bore 4.19 in, stroke 5.0 in, 4 cylinders': N,
        'total displacement from bore 106.5 mm, stroke 127.0 mm, 4 cylinders': P,
        'bore in mm': P,
        'stroke in mm': R,
        'maximum torque in N-m': N,
        'maximum power in kW': R,
        'dynamometer maximum absorbed power in kW': P,
        'dynamometer maximum delivered power in kW': R,
        'actuator maximum thrust in kg': N,
        'actuator maximum velocity in cm/s': R,
        'actuator stroke in cm': R,
        "maximum torque = maximum of the listing's torque map": N,
        "maximum power = max of T_map(N) N/5252 over the cycle's speeds": N,
    },
    'eq3.5-firing-delay': {
        'throttle-torque delay at idle (case 2) vs Eq 3.5 at 1200 rpm': N,
        'throttle-torque delay 1200-1400 rpm vs Eq 3.5 at 1300 rpm': N,
        'throttle-torque delay 1400-1600 rpm vs Eq 3.5 at 1500 rpm': N,
        'throttle-torque delay 1600-1800 rpm vs Eq 3.5 at 1700 rpm': N,
        'throttle-torque delay 1800-2000 rpm vs Eq 3.5 at 1900 rpm': N,
        'throttle-torque delay 2000-2200 rpm vs Eq 3.5 at 2100 rpm': N,
        'speed-torque delay 1200-1400 rpm vs Eq 3.5 at 1300 rpm': N,
        'speed-torque delay 1400-1600 rpm vs Eq 3.5 at 1500 rpm': N,
        'speed-torque delay 1600-1800 rpm vs Eq 3.5 at 1700 rpm': N,
        'speed-torque delay 1800-2000 rpm vs Eq 3.5 at 1900 rpm': N,
        'speed-torque delay 2000-2200 rpm vs Eq 3.5 at 2100 rpm': N,
        "throttle-torque delay change from 1300 to 2100 rpm vs Eq 3.5's": N,
        "speed-torque delay change from 1300 to 2100 rpm vs Eq 3.5's": N,
    },
    'ch3-listing-constants': {
        'inertia coefficient 0.2748081 (line 1876) vs J of the simulated cell recovered by Eq 3.7, times (2 pi/60)/2': B,
        "counts per rpm 1.808925 (line 2221) vs ONESHOT's 4095(245/2175)/255": R,
        'idle speed-reference count 2168 (line 2103) vs the formula at 1200 rpm': N,
        "torque calibration offset 0.4046 (line 2233) vs ONESHOT/START's 0.404608": R,
    },
    'calibration-fingerprint': {
        'physical cell, throttle: models 2 or 3 selected (share of 20 idle records) (target >= 60%)': N,
        'physical cell, throttle: model 6 selected (share of 20 idle records) (target <= 10%)': N,
        'physical cell, throttle: selected delay in 0.36-0.44 s (share) (target >= 80%)': N,
        'physical cell, throttle: median model-2 SSE (target 158..786)': B,
        'physical cell, throttle: selected models with a right-half-plane zero (target 0)': B,
        'physical cell, throttle: median model-2 damping (target 0.891 +- 0.077)': N,
        'physical cell, throttle: median model-2 natural frequency (rad/s) (target 2.17 +- 0.44)': B,
        'physical cell, throttle: model 3 selected in the speed bands (target 5 of 5)': B,
        'physical cell, speed: models 2 or 3 selected (share of 20 idle records) (target >= 60%)': B,
        'physical cell, speed: model 6 selected (share of 20 idle records) (target <= 10%)': N,
        'physical cell, speed: selected delay in 0.36-0.44 s (share) (target >= 80%)': N,
        'physical cell, speed: median model-2 SSE (target 74..576)': B,
        'physical cell, speed: selected models with a right-half-plane zero (target 0)': B,
        'physical cell, speed: median model-2 damping (target 0.659 +- 0.21)': N,
        'physical cell, speed: median model-2 natural frequency (rad/s) (target 2.69 +- 0.55)': N,
        'physical cell, speed: model 3 selected in the speed bands (target 5 of 5)': N,
        'identified cell, throttle: models 2 or 3 selected (share of 20 idle records) (target >= 60%)': N,
        'identified cell, throttle: model 6 selected (share of 20 idle records) (target <= 10%)': N,
        'identified cell, throttle: selected delay in 0.36-0.44 s (share) (target >= 80%)': N,
        'identified cell, throttle: median model-2 SSE (target 158..786)': B,
        'identified cell, throttle: selected models with a right-half-plane zero (target 0)': B,
        'identified cell, throttle: median model-2 damping (target 0.891 +- 0.077)': B,
        'identified cell, throttle: median model-2 natural frequency (rad/s) (target 2.17 +- 0.44)': B,
        'identified cell, throttle: model 3 selected in the speed bands (target 5 of 5)': N,
        'identified cell, speed: models 2 or 3 selected (share of 20 idle records) (target >= 60%)': B,
        'identified cell, speed: model 6 selected (share of 20 idle records) (target <= 10%)': N,
        'identified cell, speed: selected delay in 0.36-0.44 s (share) (target >= 80%)': N,
        'identified cell, speed: median model-2 SSE (target 74..576)': B,
        'identified cell, speed: selected models with a right-half-plane zero (target 0)': B,
        'identified cell, speed: median model-2 damping (target 0.659 +- 0.21)': B,
        'identified cell, speed: median model-2 natural frequency (rad/s) (target 2.69 +- 0.55)': B,
        'identified cell, speed: model 3 selected in the speed bands (target 5 of 5)': B,
    },
    'calibration-idle': {
        'throttle-torque delay T (model 2)': P,
        'throttle-torque a_1 (model 2)': I,
        'throttle-torque a_2 (model 2)': I,
        'throttle-torque static gain b/a_2 (printed: from a_1, a_2, b)': B,
        'throttle-torque damping a_1/(2 sqrt a_2) (printed: from a_1, a_2, b)': N,
        'throttle-torque natural frequency sqrt(a_2) (printed: from a_1, a_2, b)': I,
        'throttle-torque SSE of model 2': N,
        'speed-torque delay T (model 2)': P,
        'speed-torque a_1 (model 2)': B,
        'speed-torque a_2 (model 2)': N,
        'speed-torque static gain b/a_2 (printed: from a_1, a_2, b)': B,
        'speed-torque damping a_1/(2 sqrt a_2) (printed: from a_1, a_2, b)': N,
        'speed-torque natural frequency sqrt(a_2) (printed: from a_1, a_2, b)': N,
        'speed-torque SSE of model 2': B,
    },
    'calibration-one-shot-campaign': {
        'one-shot tests selecting a second-order throttle model (of 10)': N,
        'smallest identified delay of the ten tests (model 2)': R,
        'largest identified delay of the ten tests (model 2)': N,
    },
    'calibration-prefilter-6.5': {
        'throttle-torque damping (printed: from the coefficients)': N,
        'throttle-torque natural frequency rad/s (printed: from the coefficients)': N,
        'throttle-torque static gain (printed: from the coefficients)': I,
        'throttle-torque zero of B(s) (printed: from the coefficients)': N,
        'speed-torque damping (printed: from the coefficients)': N,
        'speed-torque natural frequency rad/s (printed: from the coefficients)': N,
        'speed-torque static gain (printed: from the coefficients)': B,
        'speed-torque zero of B(s) (printed: from the coefficients)': N,
    },
    'calibration-speed-bands': {
        'throttle-torque delay: slope over the bands per 1000 rpm': N,
        'throttle-torque static gain K: slope over the bands per 1000 rpm': N,
        'throttle-torque damping: slope over the bands per 1000 rpm': N,
        'throttle-torque natural frequency (sqrt a_2): slope over the bands per 1000 rpm': N,
        'speed-torque delay: slope over the bands per 1000 rpm': N,
        'speed-torque static gain K: slope over the bands per 1000 rpm': B,
        'speed-torque damping: slope over the bands per 1000 rpm': N,
        'speed-torque natural frequency (sqrt a_2): slope over the bands per 1000 rpm': N,
    },
}


@pytest.fixture(scope="module")
def tables():
    return {name: fn() for name, fn in ch3.TABLES.items()}


def test_every_table_is_expected(tables):
    assert set(tables) == set(EXPECTED)
    for name, tab in tables.items():
        assert isinstance(tab, ComparisonTable)
        assert [r.item for r in tab.rows] == list(EXPECTED[name]), name


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_statuses(tables, name):
    assert_statuses(tables[name], EXPECTED[name])


def test_every_row_has_a_reason_and_finite_numbers(tables):
    for tab in tables.values():
        for r in tab.rows:
            assert r.reason
            assert math.isfinite(r.printed) and math.isfinite(r.computed)


def test_printed_values_come_from_reference(tables):
    t31 = {(r["group"], r["item"]): r for r in reference.load("3.1").as_dicts()}
    rows = {r.item: r for r in tables["table3.1-derived"].rows}
    assert rows["maximum torque = maximum of the listing's torque map"].printed == t31[("engine", "maximum_torque")]["value"]
    assert rows["maximum torque = maximum of the listing's torque map"].computed == pytest.approx(215.0)
    t68 = reference.load("6.8").as_dicts()
    eq = {r.item: r for r in tables["eq3.5-firing-delay"].rows}
    assert eq["throttle-torque delay 2000-2200 rpm vs Eq 3.5 at 2100 rpm"].printed == t68[-1]["T_f"]


def test_table_3_1_numbers():
    rows = {r.item: r for r in ch3.table_3_1().rows}
    assert rows["total displacement from bore 4.19 in, stroke 5.0 in, 4 cylinders"].computed == pytest.approx(275.77, abs=0.01)
    assert rows["maximum torque in N-m"].computed == pytest.approx(311.84, abs=0.01)
    assert rows["maximum power = max of T_map(N) N/5252 over the cycle's speeds"].computed == pytest.approx(75.97, abs=0.01)


def test_eq_3_5_falls_with_speed_and_is_small():
    from tuken.plant import firing_delay_s
    d = [firing_delay_s(n) for n in ch3.BAND_CENTRES_RPM]
    assert all(b < a for a, b in zip(d, d[1:]))
    assert firing_delay_s(1200.0) == pytest.approx(0.0375)
    assert max(d) < 0.1 * 0.42


def test_inertia_recovered_from_the_simulated_cell():
    inert = ch3.inertia_from_simulation()
    assert inert["J_slugft2"] == pytest.approx(0.2748081 * 60 / math.pi, rel=0.005)
    assert inert["B_ftlb_rpm"] == pytest.approx(0.015, rel=0.05)
    assert inert["max_dw_rpm_s"] > 100     # the run really accelerates the inertia


def test_delay_contributions_locate_the_dead_times():
    c = ch3.delay_contributions()
    th0, sp0 = c["as shipped"]
    # the throttle delay lies in the printed 0.36-0.44 s of the ten tests; the frozen cell's speed-path
    # delay falls short of it (a calibration miss the Ch 3 page and the fingerprint report)
    assert 0.36 <= th0 <= 0.46 and 0.30 <= sp0 < 0.36
    # Eq 3.5 (+ injection lag) is a small part of the throttle delay
    assert 0.0 < th0 - c["no Eq 3.5, no injection lag"][0] < 0.08
    # the actuator latency is most of it; the speed path is the controller's reference dead time
    assert th0 - c["actuator latency 0"][0] > 0.2
    assert c["actuator latency 0"][1] == pytest.approx(sp0, abs=0.01)
    assert c["dyno reference dead time 0"][1] < 0.1


def test_one_shot_is_deterministic_and_cached():
    a = ch3.one_shot(0)
    assert a is ch3.one_shot(0)
    from tuken.hardware import SimulatedTestCell
    with SimulatedTestCell(seed=0) as cell:
        cell.startup()
        rt, _ = cell.step_tests(100, 100)
    np.testing.assert_array_equal(rt.y, a.throttle.y)
    assert a.throttle.y.size == 500 and a.speed.input_change == -100


def test_b_spread_uses_second_order_rows_only():
    s = ch3.b_spread("B.1")
    assert len(s) == 8
    assert min(x["delay"] for x in s) == pytest.approx(0.38)


@pytest.mark.parametrize("name", ["apparatus", "block_diagram", "governor_schematic", "actuator_response",
                                  "governor_response", "firing_delay", "speed_loop", "quantisation"])
def test_figures_build(name):
    import matplotlib.pyplot as plt

    from tuken.plots import ch3_system_modelling as figs
    fig = getattr(figs, name)()
    assert fig.axes
    plt.close(fig)


def test_step_test_and_delay_figures():
    import matplotlib.pyplot as plt

    from tuken.plots import ch3_system_modelling as figs
    t = ch3.one_shot(0)
    for kind in ("throttle", "speed"):
        fig = figs.step_test(t, kind)
        assert len(fig.axes[0].lines) >= 3     # record, model 2, selected model (or the axvline)
        plt.close(fig)
    fig = figs.delay_sources(ch3.delay_contributions())
    assert len(fig.axes[0].patches) >= 10
    plt.close(fig)
