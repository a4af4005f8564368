"""The Box-Jenkins noise model (``method="rivcbj"``), the delay's profile-likelihood interval, and
output offsets and initial states (``offset=``, ``initial_state=``) of tuken.ident.identify.

Records: those of ``tests/test_ident_structure.py`` (PRBS, 1000 samples at h = 0.05 s, truth
simulated by scipy on a grid 50 times finer), with AR(1) 0.9 noise at 10 dB where coloured noise
is meant.  Sizes (seeded): the SD/SE calibration uses 80 records, so that the empirical SD of
each parameter is known to about 8 % (a ratio of 1.5 or 0.7 fails with probability above 0.99);
``python benchmarks/ident_toolkit_mc.py noise`` runs 200 records per plant and method and the
delay-searched tables (``benchmarks/ident_toolkit_mc_noise.md``).
"""
import warnings

import numpy as np
import pytest
import scipy.signal
from test_ident_structure import PLANTS, benchmark_record

from tuken.ident import IdentificationWarning, NoiseModel, fit_arma, identify, rivc, select_arma, simulate

H = 0.05
TRUE_21 = np.r_[PLANTS[(2, 1)][1][1:], PLANTS[(2, 1)][0]]       # a1, a2, b0, b1


def _fit(u, y, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentificationWarning)
        return identify(u, y, H, structure=(2, 1), **kw)


# ------------------------------------------------------------------------------- ARMA noise model
def test_fit_arma_recovers_an_arma_1_1_and_select_arma_its_orders():
    e = np.random.default_rng(3).normal(size=6000)
    x = scipy.signal.lfilter([1.0, 0.5], [1.0, -0.8], e)
    nm = fit_arma(x, 1, 1)
    assert nm.order == (1, 1)
    assert nm.d[1] == pytest.approx(-0.8, abs=0.03) and nm.c[1] == pytest.approx(0.5, abs=0.04)
    assert nm.sigma2 == pytest.approx(1.0, rel=0.05)
    assert select_arma(x).order == (1, 1)
    ar1 = scipy.signal.lfilter([1.0], [1.0, -0.9], e)
    assert select_arma(ar1).order == (1, 0)
    w = NoiseModel(np.array([1.0, -0.9]), np.ones(1), 1.0).whiten(ar1)
    np.testing.assert_allclose(w, e, atol=1e-12)
    with pytest.raises(ValueError, match="ARMA orders"):
        fit_arma(x[:20], 3, 3)


def test_rivcbj_is_exact_on_noise_free_data_and_rivc_refuses_bad_options():
    u, y, td = benchmark_record((2, 1), 11, snr_db=300.0)
    r = identify(u, y, H, structure=(2, 1), method="rivcbj", delay_s=td, noise=(1, 0))
    np.testing.assert_allclose(r.theta, TRUE_21, rtol=1e-4)
    with pytest.raises(ValueError, match="noise must be"):
        rivc(u, y, (2, 1), H, [1.0, 1.0, 3.0], [1.0, 2.0], noise="ar")
    with pytest.raises(ValueError, match="offset must be one of"):
        rivc(u, y, (2, 1), H, [1.0, 1.0, 3.0], [1.0, 2.0], offset="linear")


def test_identify_refuses_noise_offset_and_initial_state_where_they_do_not_apply():
    u, y, td = benchmark_record((2, 1), 12)
    with pytest.raises(ValueError, match="noise= is the noise model of method 'rivcbj'"):
        identify(u, y, H, noise=(1, 0))
    with pytest.raises(ValueError, match="noise must be 'auto' or"):
        identify(u, y, H, method="rivcbj", noise=(1, 0.5))
    with pytest.raises(ValueError, match="offset must be one of"):
        identify(u, y, H, offset=0.3)
    with pytest.raises(ValueError, match="need method 'srivc' or 'rivcbj'"):
        identify(u, y, H, method="pmf", initial_state=True)
    with pytest.raises(ValueError, match="initial_state must be True or False"):
        identify(u, y, H, initial_state="yes")


@pytest.mark.slow
def test_rivcbj_standard_errors_are_calibrated_under_ar1_noise_80_records():
    """AR(1) 0.9 at 10 dB, delay known: the empirical SD over the RMS standard error is in
    0.8-1.25 for every parameter with the noise model, and SRIVC's errors are too small (ratio
    above 1.8) on the same records."""
    th, se, th_sr, se_sr = [], [], [], []
    for s in range(80):
        u, y, td = benchmark_record((2, 1), 500 + s, snr_db=10.0, noise=0.9, delay=0.35)
        r = _fit(u, y, method="rivcbj", delay_s=td)
        assert r.noise is not None and r.converged
        th.append(r.theta), se.append(r.se)
        if s < 20:
            q = _fit(u, y, delay_s=td)
            th_sr.append(q.theta), se_sr.append(q.se)
    th, se = np.array(th), np.array(se)
    ratio = th.std(0, ddof=1) / np.sqrt(np.mean(se ** 2, 0))
    assert np.all((0.8 <= ratio) & (ratio <= 1.25)), ratio
    bias = (th.mean(0) - TRUE_21) / (th.std(0, ddof=1) / np.sqrt(len(th)))
    assert np.all(np.abs(bias) < 4), bias
    th_sr, se_sr = np.array(th_sr), np.array(se_sr)
    assert np.all(th_sr.std(0, ddof=1) / np.sqrt(np.mean(se_sr ** 2, 0)) > 1.8)


def test_rivcbj_fit_passes_its_validation_where_srivc_warns():
    u, y, td = benchmark_record((2, 1), 5, snr_db=10.0, noise=0.9)
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)
        r = identify(u, y, H, structure=(2, 1), method="rivcbj", delay_s=td)
    assert r.validation.passed and r.validation.white
    assert r.noise.order[0] >= 1 and r.noise.d[1] == pytest.approx(-0.9, abs=0.08)
    np.testing.assert_allclose(r.innovations(), r.noise.whiten(r.residuals()))
    assert "noise NoiseModel(ARMA" in r.summary()
    with pytest.warns(IdentificationWarning, match="method='rivcbj'"):
        identify(u, y, H, structure=(2, 1), delay_s=td)


# ------------------------------------------------------------------------------- delay interval
@pytest.mark.slow
def test_delay_profile_interval_covers_the_true_delay_10_records():
    """Delay searched, AR(1) 0.9 at 10 dB, RIVC-BJ: the 95 % profile-likelihood interval holds
    the true 0.35 s in at least 8 of 10 records (at 95 % coverage, fewer fail with probability
    0.01), and is narrower than two sampling periods."""
    covered = 0
    for s in range(10):
        u, y, td = benchmark_record((2, 1), 700 + s, snr_db=10.0, noise=0.9, delay=0.35)
        r = _fit(u, y, method="rivcbj", delay_s="search", max_delay_s=1.0)
        lo, hi = r.delay_interval
        assert lo <= r.delay_s <= hi and hi - lo < 2 * H
        assert r.delay_se == pytest.approx((hi - lo) / 3.92, rel=1e-3)
        covered += lo <= td <= hi
    assert covered >= 8


def test_ar1_0db_delay_search_with_the_noise_model_finds_the_delay():
    """The benchmark's silent-failure record (AR(1) 0.9 at 0 dB, delay searched), one seed: the
    noise model's delay is within h/4 of the truth, its interval holds it, no warning."""
    u, y, td = benchmark_record((2, 1), 50, snr_db=0.0, noise=0.9, delay=0.35)
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)
        r = identify(u, y, H, structure=(2, 1), method="rivcbj", delay_s="search", max_delay_s=1.2)
    assert abs(r.delay_s - td) < H / 4
    assert r.delay_interval[0] <= td <= r.delay_interval[1]


def test_a_given_delay_has_no_interval():
    u, y, td = benchmark_record((2, 1), 13)
    r = _fit(u, y, delay_s=td)
    assert r.delay_interval is None and np.isnan(r.delay_se)


# ------------------------------------------------------------------------ offsets and initial state
def test_an_output_offset_is_reported_by_default_and_estimated_on_request():
    """The benchmark's offset case: 0.3 added to the output of the (2,1) plant, delay searched.
    By default the fit is wrong and says so (the at-rest test fails, the warning names the
    option); with offset='constant' the model and the offset are right."""
    u, y, td = benchmark_record((2, 1), 900, delay=0.35)
    with pytest.warns(IdentificationWarning, match="offset='constant'"):
        r0 = identify(u, y + 0.3, H, structure=(2, 1), delay_s="search", max_delay_s=1.0)
    assert not r0.validation.at_rest and not r0.validation.passed
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)
        r = identify(u, y + 0.3, H, structure=(2, 1), delay_s="search", max_delay_s=1.0, offset="constant")
    np.testing.assert_allclose(r.theta, TRUE_21, rtol=0.03)
    assert abs(r.delay_s - td) < H / 4
    assert r.nuisance["offset"] == pytest.approx(0.3, abs=3 * r.nuisance_se["offset"] + 1e-3)
    np.testing.assert_allclose(r.nuisance_response, r.nuisance["offset"])
    assert "offset = 0.3" in r.summary()
    rt = _fit(u, y + 0.3 + 0.02 * H * np.arange(y.size), delay_s=td, offset="trend")
    assert rt.nuisance["trend"] == pytest.approx(0.02, abs=4 * rt.nuisance_se["trend"])


def test_a_start_away_from_rest_is_reported_and_its_initial_state_estimated():
    """The plant held at u = -1 before t = 0 (no delay), so its output starts at -G(0) and
    relaxes: the free response of (num - G(0) den)/(s den) = (-0.75 s + 0.6)/den."""
    num, den = PLANTS[(2, 1)]
    g0 = num[-1] / den[-1]
    u, _, _ = benchmark_record((2, 1), 901, delay=0.0)
    y = simulate(num, den, H, u + 1.0) - g0
    y = y + np.random.default_rng(1).normal(0, 0.05 * np.std(y), y.size)
    with pytest.warns(IdentificationWarning, match="start away from rest"):
        identify(u, y, H, structure=(2, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)
        r = identify(u, y, H, structure=(2, 1), initial_state=True)
    np.testing.assert_allclose(r.theta, TRUE_21, rtol=0.03)
    assert r.nuisance["g0"] == pytest.approx(0.6, abs=0.05) and r.nuisance["g1"] == pytest.approx(-0.75, abs=0.05)
    assert r.validation.at_rest


def test_at_rest_white_noise_records_pass_the_at_rest_test():
    """No false alarms on ordinary records: 10 white-noise records at rest, none flagged."""
    for s in range(10):
        u, y, td = benchmark_record((2, 1), 950 + s)
        assert _fit(u, y, delay_s=td).validation.at_rest


# ------------------------------------------------------------------------------------------- MISO
def _miso_record(seed=0, n=1500):
    rng = np.random.default_rng(seed)
    u1 = np.repeat(rng.choice([-1.0, 1.0], n // 4 + 1), 4)[:n]
    u2 = np.repeat(rng.choice([-1.0, 1.0], n // 7 + 1), 7)[:n]
    den = [1.0, 1.2, 4.0]
    y0 = simulate([1.5, 3.0], den, H, u1, 0.35) + simulate([2.0], den, H, u2, 0.6)
    return np.column_stack([u1, u2]), y0 + rng.normal(0, 0.05 * np.std(y0), n)


def test_miso_searches_one_delay_per_input_with_a_numerator_order_per_input():
    """Two inputs, (1.5 s + 3) e^{-0.35 s} and 2 e^{-0.6 s} over s^2 + 1.2 s + 4, white noise at
    26 dB: both delays found within h/10 and held by their profile intervals, the structure
    (2, (1, 0)) fitted with its fixed zero."""
    U, y = _miso_record()
    r = identify(U, y, H, structure=(2, (1, 0)), delay_s="search", max_delay_s=1.0)
    np.testing.assert_allclose(r.delay_s, [0.35, 0.6], atol=H / 10)
    for (lo, hi), d in zip(r.delay_interval, (0.35, 0.6)):
        assert lo <= d <= hi
    np.testing.assert_allclose(r.theta, [1.2, 4.0, 1.5, 3.0, 0.0, 2.0], atol=0.03)
    assert r.num[1][0] == 0.0 and r.se[4] == 0.0 and r.structure == (2, (1, 0))
    assert r.validation.passed and np.shape(r.delay_se) == (2,)


def test_miso_orders_are_checked():
    U, y = _miso_record(1, 400)
    with pytest.raises(ValueError, match="2 numerator orders for 3 inputs"):
        identify(np.column_stack([U, U[:, 0]]), y, H, structure=(2, (1, 0)))
    with pytest.raises(ValueError, match="a numerator order per input needs method"):
        identify(U, y, H, structure=(2, (1, 0)), method="pmf")


def test_tf_sampled_keeps_the_delay_through_python_control_operations():
    import control
    u, y, td = benchmark_record((2, 1), 14, snr_db=300.0, delay=0.37)
    r = _fit(u, y, delay_s=td)
    g = r.tf_sampled()
    assert g.dt == H
    twice = control.series(g, control.tf([2.0], [1.0], H))          # the delay survives the operation
    resp = control.forced_response(twice, T=H * np.arange(200), U=u[:200]).outputs
    np.testing.assert_allclose(resp, 2 * r.simulate()[:200], atol=1e-9)
    assert not hasattr(control.series(r.tf, control.tf([2.0], [1.0])), "delay_s")   # what tf_sampled is for
