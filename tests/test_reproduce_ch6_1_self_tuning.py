"""Scorecard of Sections 6.1-6.2 on the simulated cell: every Comparison keeps the status the book states.

The statuses below are those ``notebooks/ch6_1_self_tuning.ipynb`` discusses (rules in
``tuken/reproduce/ch6_1_self_tuning.py``).  A change in the cell, the identification, the design or the
cached campaigns that moves a simulated number across its tolerance fails here; then re-run the
notebook, re-read its discussion and update both together.
"""

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from status_helpers import assert_statuses  # noqa: E402

from tuken.reproduce import ch6_1_self_tuning as ch6  # noqa: E402
from tuken.run import load_campaign_results  # noqa: E402
from tuken.scorecard import ComparisonTable  # noqa: E402

R, P, N = "reproduced", "consistent", "not reproduced"
B, I = "by construction", "inconclusive"

EXPECTED = {
    'table6.1-cell-models': {
        'throttle-torque model 1: delay T_f': I,
        'throttle-torque model 1: a_1': N,
        'throttle-torque model 1: b_1': N,
        'throttle-torque model 1: SSE': N,
        'throttle-torque model 2: delay T_f': R,
        'throttle-torque model 2: a_1': N,
        'throttle-torque model 2: a_2': I,
        'throttle-torque model 2: b_1': I,
        'throttle-torque model 2: SSE': N,
        'throttle-torque model 3: delay T_f': R,
        'throttle-torque model 3: a_1': P,
        'throttle-torque model 3: a_2': I,
        'throttle-torque model 3: b_1': N,
        'throttle-torque model 3: b_2': I,
        'throttle-torque model 3: SSE': N,
        'throttle-torque model 4: delay T_f': I,
        'throttle-torque model 4: a_1': N,
        'throttle-torque model 4: a_2': N,
        'throttle-torque model 4: a_3': N,
        'throttle-torque model 4: b_1': N,
        'throttle-torque model 4: SSE': N,
        'throttle-torque model 5: delay T_f': I,
        'throttle-torque model 5: a_1': P,
        'throttle-torque model 5: a_2': I,
        'throttle-torque model 5: a_3': I,
        'throttle-torque model 5: b_1': N,
        'throttle-torque model 5: b_2': I,
        'throttle-torque model 5: SSE': I,
        'throttle-torque model 6: delay T_f': I,
        'throttle-torque model 6: a_1': N,
        'throttle-torque model 6: a_2': N,
        'throttle-torque model 6: a_3': N,
        'throttle-torque model 6: b_1': N,
        'throttle-torque model 6: b_2': N,
        'throttle-torque model 6: b_3': N,
        'throttle-torque model 6: SSE': N,
    },
    'table6.2-cell-roots': {
        'throttle-torque model 1: pole -1.29 (real part)': N,
        'throttle-torque model 2: pole -1.93±0.98j (real part)': N,
        'throttle-torque model 2: pole -1.93±0.98j (imaginary part)': N,
        'throttle-torque model 3: pole -1.84±1.03j (real part)': N,
        'throttle-torque model 3: pole -1.84±1.03j (imaginary part)': N,
        'throttle-torque model 3: zero -99 (real part)': N,
        'throttle-torque model 4: pole -16 (real part)': N,
        'throttle-torque model 4: pole -2.07±1.01j (real part)': N,
        'throttle-torque model 4: pole -2.07±1.01j (imaginary part)': N,
        'throttle-torque model 5: pole -1.03 (real part)': I,
        'throttle-torque model 5: pole -1.59±1.56j (real part)': I,
        'throttle-torque model 5: pole -1.59±1.56j (imaginary part)': I,
        'throttle-torque model 5: zero -1.47 (real part)': I,
        'throttle-torque model 6: pole -1.86 (real part)': N,
        'throttle-torque model 6: pole -1.95±2.42j (real part)': N,
        'throttle-torque model 6: pole -1.95±2.42j (imaginary part)': N,
        'throttle-torque model 6: zero -2.41±4.25j (real part)': N,
        'throttle-torque model 6: zero -2.41±4.25j (imaginary part)': I,
    },
    'table6.3-cell-models': {
        'speed-torque model 1: delay T_d': I,
        'speed-torque model 1: a_1': N,
        'speed-torque model 1: b_1': N,
        'speed-torque model 1: SSE': N,
        'speed-torque model 2: delay T_d': P,
        'speed-torque model 2: a_1': I,
        'speed-torque model 2: a_2': N,
        'speed-torque model 2: b_1': N,
        'speed-torque model 2: SSE': I,
        'speed-torque model 3: delay T_d': R,
        'speed-torque model 3: a_1': I,
        'speed-torque model 3: a_2': N,
        'speed-torque model 3: b_1': N,
        'speed-torque model 3: b_2': N,
        'speed-torque model 3: SSE': I,
        'speed-torque model 4: delay T_d': I,
        'speed-torque model 4: a_1': N,
        'speed-torque model 4: a_2': N,
        'speed-torque model 4: a_3': N,
        'speed-torque model 4: b_1': N,
        'speed-torque model 4: SSE': N,
        'speed-torque model 5: delay T_d': N,
        'speed-torque model 5: a_1': N,
        'speed-torque model 5: a_2': N,
        'speed-torque model 5: a_3': N,
        'speed-torque model 5: b_1': N,
        'speed-torque model 5: b_2': N,
        'speed-torque model 5: SSE': N,
        'speed-torque model 6: delay T_d': N,
        'speed-torque model 6: a_1': N,
        'speed-torque model 6: a_2': N,
        'speed-torque model 6: a_3': N,
        'speed-torque model 6: b_1': N,
        'speed-torque model 6: b_2': N,
        'speed-torque model 6: b_3': N,
        'speed-torque model 6: SSE': N,
    },
    'table6.4-cell-roots': {
        'speed-torque model 1: pole -2.51 (real part)': N,
        'speed-torque model 2: pole -1.77±2.03j (real part)': N,
        'speed-torque model 2: pole -1.77±2.03j (imaginary part)': N,
        'speed-torque model 3: pole -1.79±2.04j (real part)': I,
        'speed-torque model 3: pole -1.79±2.04j (imaginary part)': N,
        'speed-torque model 3: zero -63.1 (real part)': N,
        'speed-torque model 4: pole -9.98 (real part)': N,
        'speed-torque model 4: pole -1.71±2.16j (real part)': N,
        'speed-torque model 4: pole -1.71±2.16j (imaginary part)': N,
        'speed-torque model 5: pole -0.48 (real part)': N,
        'speed-torque model 5: pole -1.5±2.11j (real part)': N,
        'speed-torque model 5: pole -1.5±2.11j (imaginary part)': I,
        'speed-torque model 5: zero -0.54 (real part)': N,
        'speed-torque model 6: pole -1.13 (real part)': N,
        'speed-torque model 6: pole -1.44±2.16j (real part)': N,
        'speed-torque model 6: pole -1.44±2.16j (imaginary part)': N,
        'speed-torque model 6: zero -1.29 (real part)': N,
        'speed-torque model 6: zero -19.05 (real part)': N,
    },
    'table6.1-6.3-selection': {
        'throttle-torque: model selected by the smallest SSE (footnote c)': N,
        "throttle-torque: SSE of model 1 / SSE of model 2 (first order 'not suitable')": N,
        'speed-torque: model selected by the smallest SSE (footnote c)': N,
        "speed-torque: SSE of model 1 / SSE of model 2 (first order 'not suitable')": N,
    },
    'fig6.5-convergence': {
        'samples until the model-2 estimates converge (claim: fewer than 250)': I,
        'time after the step at which the estimates have converged': I,
    },
    'table6.5-one-shot': {
        'speed SE: mean': N,
        'speed SE: standard deviation': I,
        'torque SE: mean': N,
        'torque SE: standard deviation': I,
        'bhp SE: mean': N,
        'bhp SE: standard deviation': I,
        'speed m: mean': N,
        'speed m: standard deviation': I,
        'torque m: mean': N,
        'torque m: standard deviation': I,
        'bhp m: mean': N,
        'bhp m: standard deviation': I,
        'speed r2: mean': N,
        'speed r2: standard deviation': I,
        'torque r2: mean': N,
        'torque r2: standard deviation': I,
        'bhp r2: mean': N,
        'bhp r2: standard deviation': I,
        'speed b: mean': N,
        'speed b: standard deviation': I,
        'torque b: mean': N,
        'torque b: standard deviation': I,
        'bhp b: mean': N,
        'bhp b: standard deviation': I,
    },
    'table6.6-one-shot-cancel': {
        'speed SE: mean': N,
        'speed SE: standard deviation': N,
        'torque SE: mean': N,
        'torque SE: standard deviation': N,
        'bhp SE: mean': N,
        'bhp SE: standard deviation': N,
        'speed m: mean': N,
        'speed m: standard deviation': N,
        'torque m: mean': N,
        'torque m: standard deviation': I,
        'bhp m: mean': N,
        'bhp m: standard deviation': I,
        'speed r2: mean': N,
        'speed r2: standard deviation': I,
        'torque r2: mean': N,
        'torque r2: standard deviation': N,
        'bhp r2: mean': N,
        'bhp r2: standard deviation': N,
        'speed b: mean': N,
        'speed b: standard deviation': I,
        'torque b: mean': N,
        'torque b: standard deviation': I,
        'bhp b: mean': N,
        'bhp b: standard deviation': I,
    },
    'table6.7-gain-scheduling': {
        'speed SE: mean': N,
        'speed SE: standard deviation': N,
        'torque SE: mean': N,
        'torque SE: standard deviation': I,
        'bhp SE: mean': N,
        'bhp SE: standard deviation': I,
        'speed m: mean': N,
        'speed m: standard deviation': I,
        'torque m: mean': N,
        'torque m: standard deviation': I,
        'bhp m: mean': N,
        'bhp m: standard deviation': I,
        'speed r2: mean': N,
        'speed r2: standard deviation': N,
        'torque r2: mean': N,
        'torque r2: standard deviation': I,
        'bhp r2: mean': N,
        'bhp r2: standard deviation': I,
        'speed b: mean': N,
        'speed b: standard deviation': I,
        'torque b: mean': N,
        'torque b: standard deviation': I,
        'bhp b: mean': N,
        'bhp b: standard deviation': I,
    },
    'sec6.1-6.2-valid-tests': {
        'one-shot: valid tests of 10 (Table 5.1)': N,
        'one-shot-cancel: valid tests of 10 (Table 5.1)': R,
        'gain-scheduling: valid tests of 10 (Table 5.1)': N,
    },
    'sec6.1-one-shot-designs': {
        'tests with every zero of B(z) inside the unit circle (of 10)': R,
        'tests with the perfect-cancellation feedforward (of 10)': R,
        'smallest |zero of B(z)| (text: zeros between 0.3 and 0.8)': N,
        'largest |zero of B(z)|': N,
        'smallest observer zero a_o of the ten designs (text: 0.3-0.5)': N,
        'largest observer zero a_o of the ten designs': N,
    },
    'table6.8-bands-throttle': {
        'throttle-torque 1200-1400 rpm: delay T_f': I,
        'throttle-torque 1200-1400 rpm: a_1': N,
        'throttle-torque 1200-1400 rpm: a_2': N,
        'throttle-torque 1200-1400 rpm: b_1': N,
        'throttle-torque 1200-1400 rpm: b_2': P,
        'throttle-torque 1200-1400 rpm: SSE': N,
        'throttle-torque 1400-1600 rpm: delay T_f': I,
        'throttle-torque 1400-1600 rpm: a_1': N,
        'throttle-torque 1400-1600 rpm: a_2': P,
        'throttle-torque 1400-1600 rpm: b_1': N,
        'throttle-torque 1400-1600 rpm: b_2': R,
        'throttle-torque 1400-1600 rpm: SSE': N,
        'throttle-torque 1600-1800 rpm: delay T_f': N,
        'throttle-torque 1600-1800 rpm: a_1': N,
        'throttle-torque 1600-1800 rpm: a_2': R,
        'throttle-torque 1600-1800 rpm: b_1': N,
        'throttle-torque 1600-1800 rpm: b_2': R,
        'throttle-torque 1600-1800 rpm: SSE': N,
        'throttle-torque 1800-2000 rpm: delay T_f': P,
        'throttle-torque 1800-2000 rpm: a_1': N,
        'throttle-torque 1800-2000 rpm: a_2': R,
        'throttle-torque 1800-2000 rpm: b_1': N,
        'throttle-torque 1800-2000 rpm: b_2': R,
        'throttle-torque 1800-2000 rpm: SSE': N,
        'throttle-torque 2000-2200 rpm: delay T_f': P,
        'throttle-torque 2000-2200 rpm: a_1': N,
        'throttle-torque 2000-2200 rpm: a_2': N,
        'throttle-torque 2000-2200 rpm: b_1': N,
        'throttle-torque 2000-2200 rpm: b_2': N,
        'throttle-torque 2000-2200 rpm: SSE': N,
    },
    'table6.9-bands-speed': {
        'speed-torque 1200-1400 rpm: delay T_d': N,
        'speed-torque 1200-1400 rpm: a_1': I,
        'speed-torque 1200-1400 rpm: a_2': N,
        'speed-torque 1200-1400 rpm: b_1': I,
        'speed-torque 1200-1400 rpm: b_2': N,
        'speed-torque 1200-1400 rpm: SSE': N,
        'speed-torque 1400-1600 rpm: delay T_d': P,
        'speed-torque 1400-1600 rpm: a_1': I,
        'speed-torque 1400-1600 rpm: a_2': N,
        'speed-torque 1400-1600 rpm: b_1': N,
        'speed-torque 1400-1600 rpm: b_2': N,
        'speed-torque 1400-1600 rpm: SSE': I,
        'speed-torque 1600-1800 rpm: delay T_d': P,
        'speed-torque 1600-1800 rpm: a_1': I,
        'speed-torque 1600-1800 rpm: a_2': N,
        'speed-torque 1600-1800 rpm: b_1': N,
        'speed-torque 1600-1800 rpm: b_2': N,
        'speed-torque 1600-1800 rpm: SSE': I,
        'speed-torque 1800-2000 rpm: delay T_d': N,
        'speed-torque 1800-2000 rpm: a_1': I,
        'speed-torque 1800-2000 rpm: a_2': N,
        'speed-torque 1800-2000 rpm: b_1': N,
        'speed-torque 1800-2000 rpm: b_2': N,
        'speed-torque 1800-2000 rpm: SSE': I,
        'speed-torque 2000-2200 rpm: delay T_d': N,
        'speed-torque 2000-2200 rpm: a_1': N,
        'speed-torque 2000-2200 rpm: a_2': N,
        'speed-torque 2000-2200 rpm: b_1': N,
        'speed-torque 2000-2200 rpm: b_2': N,
        'speed-torque 2000-2200 rpm: SSE': N,
    },
    'table6.10-bands-throttle-derived': {
        'throttle-torque 1200-1400 rpm: K': N,
        'throttle-torque 1200-1400 rpm: xi': N,
        'throttle-torque 1200-1400 rpm: omega_n': N,
        'throttle-torque 1400-1600 rpm: K': N,
        'throttle-torque 1400-1600 rpm: xi': N,
        'throttle-torque 1400-1600 rpm: omega_n': P,
        'throttle-torque 1600-1800 rpm: K': N,
        'throttle-torque 1600-1800 rpm: xi': N,
        'throttle-torque 1600-1800 rpm: omega_n': R,
        'throttle-torque 1800-2000 rpm: K': N,
        'throttle-torque 1800-2000 rpm: xi': N,
        'throttle-torque 1800-2000 rpm: omega_n': R,
        'throttle-torque 2000-2200 rpm: K': P,
        'throttle-torque 2000-2200 rpm: xi': N,
        'throttle-torque 2000-2200 rpm: omega_n': N,
    },
    'table6.11-bands-speed-derived': {
        'speed-torque 1200-1400 rpm: K': R,
        'speed-torque 1200-1400 rpm: xi': N,
        'speed-torque 1200-1400 rpm: omega_n': N,
        'speed-torque 1400-1600 rpm: K': N,
        'speed-torque 1400-1600 rpm: xi': N,
        'speed-torque 1400-1600 rpm: omega_n': N,
        'speed-torque 1600-1800 rpm: K': N,
        'speed-torque 1600-1800 rpm: xi': N,
        'speed-torque 1600-1800 rpm: omega_n': N,
        'speed-torque 1800-2000 rpm: K': N,
        'speed-torque 1800-2000 rpm: xi': N,
        'speed-torque 1800-2000 rpm: omega_n': N,
        'speed-torque 2000-2200 rpm: K': N,
        'speed-torque 2000-2200 rpm: xi': N,
        'speed-torque 2000-2200 rpm: omega_n': I,
    },
}


@pytest.fixture(scope="module")
def tables():
    return {name: f() for name, f in ch6.TABLES.items()}


def test_every_table_is_listed(tables):
    assert set(tables) == set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_statuses(tables, name):
    t = tables[name]
    assert isinstance(t, ComparisonTable)
    assert_statuses(t, EXPECTED[name])
    for r in t:
        too_few = r.computed is None and "too few for the campaign rule" in r.reason
        assert r.printed is not None and (r.computed is not None or too_few)
        assert too_few or r.abs_tolerance > 0 or r.kind == "campaign" or r.categorical
        assert r.reason
        if too_few:
            assert r.status == N


def test_totals(tables):
    """Totals over the rows whose status is not borderline; the borderline row counts as one of two."""
    rows = [r for t in tables.values() for r in t]
    tot = {s: sum(1 for r in rows if r.status == s and not r.borderline) for s in (R, P, N, I)}
    assert tot == {R: 12, P: 10, N: 193, I: 66}
    assert sum(r.borderline for r in rows) == 4


def test_a_model_number_is_categorical(tables):
    """Footnote c's selected model is a name, not a magnitude: model 6 against a printed 5 is not
    reproduced (the cell rule's "consistent within twice half a model" would call it consistent)."""
    rows = [r for r in tables["table6.1-6.3-selection"] if "model selected" in r.item]
    assert len(rows) == 2
    for r in rows:
        assert r.categorical and r.consistent_bound is None and not r.borderline
        assert r.status == (R if r.computed == r.printed else N)
    throttle = rows[0]
    assert throttle.printed == 5 and throttle.status == (R if throttle.computed == 5 else N)


def test_idle_records_are_the_one_shot_runs_records():
    """Tables 6.1-6.4 use the records one-shot seed 0 designs from (cached campaign, listing)."""
    d = load_campaign_results("campaign_one-shot")["runs"][0]["strategy_info"]["design"]
    t = ch6.idle_test(0)
    assert t.ident_throttle.method == "pmf-1991"
    for c, stored in ((t.ident_throttle.best, d["throttle_model"]),
                      (t.ident_speed.best, d["speed_model"])):
        assert c.model == stored["model"]
        assert np.allclose(c.den, stored["den"], rtol=1e-9)
        assert np.allclose(c.num, stored["num"], rtol=1e-9)
        assert c.delay_s == pytest.approx(stored["delay_s"], abs=1e-9)


def test_band_records_are_the_gain_scheduling_runs_records():
    """Tables 6.8-6.11 repeat the cell calls of GainScheduling.prepare (seed 0)."""
    from tuken.hardware import SimulatedTestCell
    from tuken.strategies import GainScheduling
    gs = GainScheduling()
    with SimulatedTestCell(seed=0) as cell:
        cell.startup()
        gs.prepare(cell)
    designs = gs.describe()["designs"]
    bands = ch6.gain_scheduling_bands(0)
    assert [b.centre_rpm for b in bands] == [1300.0, 1500.0, 1700.0, 1900.0, 2100.0]
    n = 0
    for bt, d in zip(bands, designs):
        for res, stored in ((bt.ident_throttle, d["throttle_model"]), (bt.ident_speed, d["speed_model"])):
            if stored["model"] not in (2, 3):      # the bands' tables fit models 2 and 3 only
                continue
            n += 1
            c = res.candidate(stored["model"])
            assert np.allclose(c.den, stored["den"], rtol=1e-9)
            assert np.allclose(c.num, stored["num"], rtol=1e-9)


def test_convergence_ends_at_the_identified_model():
    cv = ch6.convergence(0, "throttle", 2)
    c = ch6.idle_test(0).ident_throttle.candidate(2)
    assert np.allclose(cv.final, cv.batch, rtol=1e-6)
    assert np.allclose(cv.final, np.r_[c.den[1:], c.num], rtol=1e-6)
    assert cv.theta.shape == (221, 3)          # from the step to the listing's last row (470)
    assert 0 < cv.converged_s < 5.0
    # after converged_s every estimate stays inside the band, just before it one does not
    k = int(np.searchsorted(cv.t_s, cv.converged_s))
    band = cv.tolerance * np.abs(cv.final)
    assert np.all(np.abs(cv.theta[k:] - cv.final) <= band)
    assert np.any(np.abs(cv.theta[k - 1] - cv.final) > band)


def test_convergence_bad_input():
    with pytest.raises(ValueError, match="kind"):
        ch6.convergence(0, "torque")
    with pytest.raises(ValueError, match="model"):
        ch6.convergence(0, "throttle", 7)
    with pytest.raises(ValueError, match="tolerance"):
        ch6.convergence(0, "throttle", 2, tolerance=1.5)


def test_campaign_stats_match_the_cache():
    """Means over all completed runs equal the stats stored with the campaign."""
    for strategy in ("one-shot", "gain-scheduling", "one-shot-cancel"):
        raw = load_campaign_results(f"campaign_{strategy}")
        st = ch6.campaign_stats(strategy)
        for key, v in raw["stats"].items():
            q, s = key.rsplit("_", 1)
            if v["n"] >= 2:
                assert st["mean"][(q, s)] == pytest.approx(v["mean"], rel=1e-12)
                assert st["sd"][(q, s)] == pytest.approx(v["sd"], rel=1e-9)
    assert ch6.campaign_stats("one-shot-cancel")["n_completed"] == sum(
        r["completed"] for r in load_campaign_results("campaign_one-shot-cancel")["runs"])


def test_figures_return_figures():
    import matplotlib.pyplot as plt

    from tuken.plots import ch6_1_self_tuning as figs
    from tuken.strategies import design_from_models
    t = ch6.idle_test(0)
    fs = [figs.fig_6_1_6_2(t, "throttle"), figs.fig_6_1_6_2(t, "speed"),
          figs.fig_6_5(ch6.convergence()), figs.fig_6_6_6_7(ch6.gain_scheduling_bands(0), "speed")]
    d = design_from_models(t.ident_throttle.candidate(2), t.ident_speed.candidate(2))
    fs.append(figs.fig_6_3_6_4({"kept": d}, "x"))
    for f in fs:
        assert isinstance(f, matplotlib.figure.Figure) and f.axes
        plt.close(f)
    with pytest.raises(ValueError, match="kind"):
        figs.fig_6_1_6_2(t, "torque")


def test_feedforward_maps_against_the_cells_need():
    """Gain scheduling's map follows what the cell needs; the one-shot idle gain falls short (C10)."""
    import matplotlib.pyplot as plt

    from tuken.plots import ch6_1_self_tuning as figs
    from tuken.run import run_cycle
    from tuken.strategies.scheduling import dc_gain, feedforward_map_table
    short = ch6_cycle_short()
    a = run_cycle("one-shot", seed=0, cycle=short, progress=False, strategy_options={"config": "robust"})
    b = run_cycle("gain-scheduling", seed=0, cycle=short, progress=False, strategy_options={"config": "robust"})
    speeds = np.array([1200.0, 1700.0, 2200.0])
    need = figs.needed_feedforward(speeds, 0.0)
    assert need[0] == 0.0 and np.all(np.diff(need) > 0)
    # the static model is linear in the throttle inside the governor's range: the load does not matter
    assert figs.needed_feedforward(speeds, 120.0) == pytest.approx(need, abs=1.0)
    centres = [0.5 * (lo + hi) for lo, hi in b.strategy_info["bands_rpm"]]
    gains = [dc_gain(d["feedforward"]["num"], d["feedforward"]["den"]) for d in b.strategy_info["designs"]]
    de, u = feedforward_map_table(centres, gains, 1200.0)
    mapped = np.interp(speeds - 1200.0, de, u)
    ff = a.strategy_info["design"]["feedforward"]
    one_shot = dc_gain(ff["num"], ff["den"]) * (speeds - 1200.0)
    assert abs(mapped[-1] - need[-1]) < 0.1 * need[-1]        # within 10 % at 2200 rpm
    assert need[-1] - one_shot[-1] > 150                      # the idle gain is short by > 150 counts
    f = figs.feedforward_maps(a, b)
    assert len(f.axes) == 1 and len(f.axes[0].lines) == 3
    plt.close(f)


def ch6_cycle_short():
    from tuken.cycle import denormalize
    return denormalize().segment(0, 60)
