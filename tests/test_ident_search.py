"""One-shot structure and delay search (Section 4.4.1, parest/tmodel1-6)."""
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
sys.path.insert(0, str(Path(__file__).parent))
from ident_helpers import random_model  # noqa: E402

from tuken.ident import MODEL_STRUCTURES, NoInformationError, identify_step, step_record  # noqa: E402

H = 0.02
# Printed Table 6.1 (throttle-torque), reference data only.
PRINTED_T61_CASE5 = dict(num=[4.73, 7.00], den=[1, 4.16, 8.24, 5.18], delay=0.38)
PRINTED_T61_CASE1 = dict(delay=0.60, a1=1.29, b1=1.81, sse=2502.0)


@pytest.mark.parametrize("model", sorted(MODEL_STRUCTURES))
def test_default_method_recovers_generating_structure(model):
    """Noise-free records from random stable models, random delay on the grid:
    delay within one grid step and every parameter within 1 %."""
    rng = np.random.default_rng(1000 + model)
    for _ in range(2):
        num, den = random_model(model, rng)
        k = int(rng.integers(1, 26))
        y = step_record(num, den, k * H, amplitude=100.0, offset=rng.uniform(-20, 20))
        c = identify_step(y, 100.0, models=(model,)).candidates[0]
        theta = np.concatenate([den[1:], num])
        assert c.valid
        assert abs(c.delay_s - k * H) <= H
        np.testing.assert_allclose(c.theta, theta, rtol=0.01)
        np.testing.assert_allclose(c.den, den, rtol=0.01)
        assert c.den[0] == 1.0


def test_pmf_1991_is_biased_on_noise_free_data():
    """The listing's ZOH output filters lag y by ~h/2 and its window zeroes the first
    response samples: on exact data the model-2 delay comes out one grid step late and
    the parameters are off by several per cent."""
    num, den = [9.0], [1.0, 3.0, 4.5]
    y = step_record(num, den, 0.30, 100.0)
    c = identify_step(y, 100.0, models=(2,), method="pmf-1991").candidates[0]
    assert c.delay_s == pytest.approx(0.32)
    err = np.max(np.abs(c.theta - np.r_[den[1:], num]) / np.r_[den[1:], num])
    assert err > 0.02
    d = identify_step(y, 100.0, models=(2,)).candidates[0]
    np.testing.assert_allclose(d.theta, np.r_[den[1:], num], rtol=1e-3)


def test_table_6_1_case_5_reidentified_by_model_1():
    """Re-identify the printed selected case-5 model (delay 0.38 s, 100-unit step, no
    noise) with model 1, the listing's way, and compare with the printed model-1 row."""
    y = step_record(PRINTED_T61_CASE5["num"], PRINTED_T61_CASE5["den"], PRINTED_T61_CASE5["delay"], 100.0)
    res = identify_step(y, 100.0, models=(1,), method="pmf-1991")
    c = res.best
    assert c.delay_s == pytest.approx(PRINTED_T61_CASE1["delay"])          # at the end of the grid
    assert c.den[1] == pytest.approx(PRINTED_T61_CASE1["a1"], rel=0.02)     # 1.2975 vs 1.29
    assert c.num[0] == pytest.approx(PRINTED_T61_CASE1["b1"], rel=0.02)     # 1.8028 vs 1.81
    assert c.sse == pytest.approx(PRINTED_T61_CASE1["sse"], rel=0.03)       # 2542 vs 2502


def test_full_search_selects_case_5_and_reports_everything():
    y = step_record(PRINTED_T61_CASE5["num"], PRINTED_T61_CASE5["den"], PRINTED_T61_CASE5["delay"], 100.0)
    res = identify_step(y, 100.0)
    assert [c.model for c in res.candidates] == [1, 2, 3, 4, 5, 6]
    assert res.best.model == 5
    assert abs(res.best.delay_s - 0.38) < 0.002
    np.testing.assert_allclose(res.best.num, PRINTED_T61_CASE5["num"], rtol=0.01)
    assert res.sse_grid.shape == (6, 31)
    c2 = res.candidate(2)
    assert c2.damping == pytest.approx(c2.den[1] / (2 * np.sqrt(c2.den[2])))
    assert res.candidate(1).damping is None
    assert len(res.best.poles) == 3 and len(res.best.zeros) == 1
    assert np.isfinite(res.best.aic) and np.isfinite(res.best.yic)
    assert res.select("aic").model in (5, 6)
    dm = res.best.discretize(0.2)
    assert dm.tf.dt == 0.2 and dm.delay_steps == 1
    html = res._repr_html_()
    assert "<table" in html and "rejected" not in html.split("</tr>")[5]
    fig = res.plot()
    assert len(fig.axes[0].lines) >= 7


def test_noise_does_not_break_default_search():
    y = step_record([6.0], [1.0, 3.8, 4.5], 0.4, 100.0, noise_std=2.0, seed=3)
    res = identify_step(y, 100.0, models=(1, 2, 3))
    c = res.candidate(2)
    assert abs(c.delay_s - 0.4) < 0.05
    np.testing.assert_allclose(c.theta, [3.8, 4.5, 6.0], rtol=0.15)


def test_identify_step_bad_inputs():
    y = np.zeros(500)
    with pytest.raises(ValueError, match="amplitude"):
        identify_step(y, 0.0)
    with pytest.raises(ValueError, match="method"):
        identify_step(y, 100.0, method="arx")
    with pytest.raises(ValueError, match="models"):
        identify_step(y, 100.0, models=(7,))
    with pytest.raises(ValueError, match="too short"):
        identify_step(np.zeros(260), 100.0)
    with pytest.raises(ValueError, match="NaN"):
        identify_step(np.full(500, np.nan), 100.0)
    with pytest.raises(NoInformationError, match="no response"):   # flat record: nothing to identify
        identify_step(y, 100.0, models=(1, 2))


@pytest.mark.parametrize("method", ["pmf", "srivc"])
def test_step_candidates_carry_the_core_covariance_and_fit_measures(method):
    """identify_step runs identify's core: each candidate has its covariance, standard errors
    and fit measures, and the standard errors describe the scatter of the estimates."""
    est = []
    for seed in range(6):
        y = step_record([6.0], [1.0, 3.8, 4.5], 0.4, 100.0, noise_std=2.0, seed=seed)
        c = identify_step(y, 100.0, models=(2,), method=method).candidate(2)
        assert c.P.shape == (3, 3) and np.all(np.isfinite(c.se)) and np.all(c.se > 0)
        assert 90.0 < c.fit < 100.0 and 0.99 < c.r2 < 1.0 and c.F > 1e3
        est.append(c.theta)
        se = c.se
    sd = np.std(est, axis=0, ddof=1)
    # 6 seeds: the sample SD of a normal estimate lies within 0.4..1.6 of the true SD (95 %)
    assert np.all(sd > 0.3 * se) and np.all(sd < 2.5 * se), (sd, se)
    g = c.tf
    assert g.delay_s == c.delay_s and np.isclose(float(g.dcgain()), c.gain)
