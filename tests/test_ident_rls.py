"""U-D RLS (Fortran rud), Eq 5.32, batch LS, Ydstie forgetting (forget), ELS."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tuken.ident import (
    UDRLS,
    CovarianceRLS,
    batch_least_squares,
    forget_listing,
    recursive_els,
    ydstie_forgetting,
)


def _data(seed, N, p, log_scale):
    rng = np.random.default_rng(seed)
    scales = 10.0 ** rng.uniform(-log_scale, log_scale, p)
    Phi = rng.normal(size=(N, p)) * scales
    theta = rng.normal(size=p) / scales
    y = Phi @ theta + 0.05 * rng.normal(size=N)
    return Phi, y


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 100_000), N=st.integers(8, 80), p=st.integers(1, 6),
       log_scale=st.sampled_from([0.0, 2.0, 3.0]))
def test_ud_equals_batch_least_squares(seed, N, p, log_scale):
    """lam = 1: U-D recursion == batch LS with the prior theta=0, P=p0 I (well and badly scaled)."""
    Phi, y = _data(seed, N, p, log_scale)
    p0 = 1e10
    est = UDRLS(p, p0=p0)
    for row, yy in zip(Phi, y):
        est.update(row, yy)
    ref = batch_least_squares(Phi, y, p0=p0)
    np.testing.assert_allclose(est.theta, ref, rtol=1e-6, atol=1e-9 * np.abs(ref).max())
    # and P = U D U^T stays symmetric positive definite, U unit upper triangular
    P = est.P
    np.testing.assert_allclose(P, P.T, rtol=1e-12, atol=0)
    assert np.all(est.D > 0)
    np.testing.assert_array_equal(np.diag(est.U), 1.0)
    assert np.all(np.tril(est.U, -1) == 0)
    assert np.linalg.eigvalsh(0.5 * (P + P.T)).min() > 0
    if N >= 3 * p:
        # with a diffuse prior, the same as ordinary least squares, up to the prior's own pull:
        # (Phi'Phi + I/p0)^-1 differs from (Phi'Phi)^-1 by about 1/(p0 lambda_min(Phi'Phi)) relative
        # (1.3e-5 for N = 8 samples of scale 1e-3: not numerical noise, the prior itself)
        prior = 1.0 / (p0 * np.linalg.eigvalsh(Phi.T @ Phi).min())
        np.testing.assert_allclose(est.theta, batch_least_squares(Phi, y), rtol=1e-5 + 2 * prior,
                                   atol=1e-7 * np.abs(ref).max())


def test_ud_P_matches_covariance_form():
    Phi, y = _data(3, 50, 4, 1.0)
    a, b = UDRLS(4, p0=100.0), CovarianceRLS(4, p0=100.0)
    for row, yy in zip(Phi, y):
        a.update(row, yy)
        b.update(row, yy)
    np.testing.assert_allclose(a.P, b.P, rtol=1e-9)
    np.testing.assert_allclose(a.theta, b.theta, rtol=1e-9)
    np.testing.assert_allclose(a.P, np.linalg.inv(np.eye(4) / 100.0 + Phi.T @ Phi), rtol=1e-8)


def test_rud_versus_eq_5_32_with_forgetting():
    lam, p0 = 0.95, 10.0
    Phi, y = _data(4, 60, 3, 0.0)
    rud = UDRLS(3, p0=p0, lam=lam)                 # listing form, same P0
    rud_shift = UDRLS(3, p0=p0 / lam, lam=lam)     # listing form started from P0/lam
    eq = CovarianceRLS(3, p0=p0, lam=lam)           # Eq 5.32
    ud_eq = UDRLS(3, p0=p0, lam=lam, form="eq5.32")
    for row, yy in zip(Phi, y):
        for e in (rud, rud_shift, eq, ud_eq):
            e.update(row, yy)
    np.testing.assert_allclose(ud_eq.theta, eq.theta, rtol=1e-9)
    np.testing.assert_allclose(ud_eq.P, eq.P, rtol=1e-8)
    np.testing.assert_allclose(rud_shift.theta, eq.theta, rtol=1e-9)
    np.testing.assert_allclose(rud_shift.P, eq.P / lam, rtol=1e-8)
    # with the same P0 the two forms really differ
    assert np.abs(rud.P - eq.P).max() > 0.01 * np.abs(eq.P).max()


def test_ydstie_forgetting_equations():
    assert ydstie_forgetting(0.0, 0.3, lam_min=None) == pytest.approx(1.0)
    lam = ydstie_forgetting(0.4, 0.2, sigma=0.5, lam_min=None)
    n = 1 - 0.2 - 0.4 ** 2 / 0.5
    assert lam == pytest.approx(0.5 * (n + np.sqrt(n * n + 0.8)))
    assert 0 < lam < 1
    assert ydstie_forgetting(5.0, 0.01, sigma=0.5) == 0.95          # listing clamp
    assert ydstie_forgetting(5.0, 0.01, sigma=0.5, lam_min=None) < 0.95
    with pytest.raises(ValueError, match="sigma"):
        ydstie_forgetting(1.0, 0.1, sigma=0.0)


def test_forget_listing_indexing_wrong_for_four_parameters():
    """forget reads U row-packed while rud stores it column-packed (finding F-forget)."""
    rng = np.random.default_rng(0)
    for n, should_match in ((2, True), (4, False)):
        est = UDRLS(n, p0=10.0)
        for _ in range(12):
            est.update(rng.normal(size=n), rng.normal())
        phi = rng.normal(size=n)
        diag, ofdiag = est.packed()
        _, w_listing = forget_listing(phi, est.theta, diag, ofdiag)
        w = phi @ est.P @ phi
        assert est.quadratic_form(phi) == pytest.approx(w, rel=1e-10)
        if should_match:
            assert w_listing == pytest.approx(w, rel=1e-10)
        else:
            assert abs(w_listing - w) > 1e-3 * w


def test_recursive_els_recovers_noise_free_arx():
    rng = np.random.default_rng(1)
    u = rng.uniform(0, 1, 600)
    a1, a2, b1, b2 = -1.5, 0.7, 0.5, 0.3
    y = np.zeros(600)
    for k in range(2, 600):
        y[k] = -a1 * y[k - 1] - a2 * y[k - 2] + b1 * u[k - 1] + b2 * u[k - 2]
    res = recursive_els(u, y, p0=1e6)
    np.testing.assert_allclose(res.a, [a1, a2], rtol=1e-4)
    np.testing.assert_allclose(res.b, [b1, b2], rtol=1e-4)


def test_bad_arguments():
    with pytest.raises(ValueError, match="n"):
        UDRLS(0)
    with pytest.raises(ValueError, match="lam"):
        UDRLS(2, lam=1.5)
    with pytest.raises(ValueError, match="phi"):
        UDRLS(2).update([1.0, 2.0, 3.0], 1.0)
    with pytest.raises(ValueError, match="Phi"):
        batch_least_squares(np.ones((3, 2)), np.ones(4))
