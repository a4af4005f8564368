"""Table 4.2/4.3 experiments, SRIVC and the streaming MISO estimator."""
import numpy as np
import pytest

from tuken.ident import discretize, step_record
from tuken.ident.experiments import monte_carlo, table_4_2_experiment, table_4_3_experiment
from tuken.ident.miso import EQ_4_35_THETA, MISOEstimator
from tuken.ident.srivc import srivc

# Printed Table 4.2, CMI rows (a1, a2, b1 1e-3, b2 1e-3): reference data only.
PRINTED_T42_CMI_80 = (1.9498, -0.9508, 0.5379, 0.5289)
TRUE_Z = (1.9404, -0.9418, 0.6861, 0.6725)   # Eq 4.20 as printed


def test_noise_free_run_recovers_eq_4_20():
    r = table_4_2_experiment(0, n_samples=600, seed=1, methods=("pmf", "srivc", "pmf-zoh"))
    for m in ("pmf", "srivc"):
        a1, a2, b1, b2, sse = r.estimates[m]
        np.testing.assert_allclose([a1, a2, 1e3 * b1, 1e3 * b2], TRUE_Z, atol=2e-4)
        assert sse < 1e-4
    # the listing's ZOH output filter is biased even without noise
    assert abs(1e3 * r.estimates["pmf-zoh"][2] - TRUE_Z[2]) > 0.01


def test_pmf_least_squares_is_biased_but_srivc_is_not_at_high_noise():
    """'Immune to noise' (Section 4.3.1) does not hold for PMF least squares: at 80 % NSR
    the b estimates are far too small, as printed (0.54 vs 0.69), while SRIVC stays
    near the truth."""
    b_pmf, b_iv = [], []
    for seed in range(3):
        r = table_4_2_experiment(80, n_samples=3000, seed=seed, methods=("pmf", "srivc"))
        b_pmf.append(1e3 * r.estimates["pmf"][2])
        b_iv.append(1e3 * r.estimates["srivc"][2])
    assert np.mean(b_pmf) < 0.8 * TRUE_Z[2]
    assert np.mean(b_pmf) < PRINTED_T42_CMI_80[2]
    assert abs(np.mean(b_pmf) - TRUE_Z[2]) > 1.5 * abs(np.mean(b_iv) - TRUE_Z[2])


def test_els_fails_at_5_percent_input_variance_nsr():
    """Printed DMI rows: a1 ~ 0.4, a2 ~ 0.5 already at 5 % NSR; reproduced in kind."""
    r = table_4_2_experiment(5, n_samples=2000, seed=0, methods=("els",))
    a1, a2, *_ = r.estimates["els"]
    assert a1 < 1.0 and a2 > 0.0


def test_coloured_noise_and_monte_carlo_shapes():
    r = table_4_3_experiment(30, 1.0, n_samples=600, seed=0)
    assert set(r.estimates) == {"pmf-zoh", "pmf", "srivc"}
    mc = monte_carlo([0, 5], n_samples=300, seeds=range(2), methods=("pmf",))
    assert mc.mean["pmf"].shape == (2, 5) and mc.std["pmf"].shape == (2, 5)
    assert "<table" in mc._repr_html_()
    with pytest.raises(ValueError, match="noise_definition"):
        table_4_2_experiment(5, noise_definition="snr")
    with pytest.raises(ValueError, match="tau"):
        table_4_3_experiment(5, -1.0)


def test_srivc_step_identification_with_noise():
    num, den = [6.0], [1.0, 3.8, 4.5]
    y = step_record(num, den, 0.40, 100.0, noise_std=1.5, seed=7)
    u = np.where(np.arange(500) >= 249, 100.0, 0.0)
    yb = y - y[:250].mean()
    res = srivc(u, yb, 2, 0.02, [1.0, 2.0, 2.0], [2.0], delay_s=0.40)
    assert res.valid and res.converged
    np.testing.assert_allclose(np.r_[res.den[1:], res.num], [3.8, 4.5, 6.0], rtol=0.05)


def test_miso_estimator_streaming():
    h, N = 0.02, 3000
    rng = np.random.default_rng(0)
    u = np.repeat(rng.normal(0, 20, N // 50), 50)
    s = np.repeat(rng.normal(0, 20, N // 50), 50)
    den = [1.0, 3.76, 4.34]
    T = discretize([5.55], den, h).simulate(u) + discretize([4.15], den, h).simulate(s)
    est = MISOEstimator(output_hold="foh")
    for a, b, c in zip(T, u, s):
        est.update(a, b, c)
    np.testing.assert_allclose(est.theta, EQ_4_35_THETA, rtol=1e-3)
    assert 0.95 <= est.lam <= 1.0
    assert MISOEstimator.in_listing_range(EQ_4_35_THETA)
    assert not MISOEstimator.in_listing_range([1.0, 4.0, 5.0, 4.0])
    listing = MISOEstimator()          # the listing's ZOH torque filters: biased by a few %
    for a, b, c in zip(T, u, s):
        listing.update(a, b, c)
    err = np.abs(listing.theta - EQ_4_35_THETA) / EQ_4_35_THETA
    assert 0.01 < err.max() < 0.1


def test_monte_carlo_srivc_without_pmf_column():
    from tuken.ident import monte_carlo
    only = monte_carlo([10.0], n_samples=300, seeds=range(2), methods=("srivc",))
    both = monte_carlo([10.0], n_samples=300, seeds=range(2), methods=("pmf", "srivc"))
    assert np.allclose(only.mean["srivc"], both.mean["srivc"])


def test_sampled_step_response_step_on_a_sample():
    from tuken.ident import sampled_step_response
    t = np.arange(0, 3, 0.02)
    y = sampled_step_response([1.0], [1.0, 1.0], t, step_time=1.4)   # 1.4/0.02 is 69.999...
    assert y[t < 1.4 - 1e-9].max() == 0.0
    assert y[-1] == pytest.approx(1 - np.exp(-(t[-1] - 1.4)), rel=1e-9)
