"""The compiled identification kernels (tuken.ident._kernels) give the reference's bits.

The Python code is the reference: the U-D RLS of ``UDRLS``/``ud_update`` over a regression,
the Poisson filter chain of ``PoissonFilterBank.filter`` and the listing's ``tmodelN`` error
loop.  Each kernel is compared with it on the same data, and the whole step-test
identification (``"pmf-1991"`` and ``"pmf"``: six structures by 30 delays) is run on both
paths and must give the same candidates, to the bit.
"""
from __future__ import annotations

import numpy as np
import pytest

from tuken.ident import _kernels
from tuken.ident.pmf import poisson_filter_coefficients
from tuken.ident.rls import UDRLS, recursive_els
from tuken.ident.search import identify_step
from tuken.ident.srivc import simulate
from tuken.plant._jit import AVAILABLE, reference_path

pytestmark = pytest.mark.skipif(not AVAILABLE, reason="numba is pinned in requirements.txt")


def test_ud_rls_rows_equals_udrls():
    rng = np.random.default_rng(1)
    Phi = rng.standard_normal((300, 5)) * np.array([1e-3, 1.0, 10.0, 1e2, 1.0])
    y = Phi @ np.array([1.0, -2.0, 0.5, 0.01, 3.0]) + 0.1 * rng.standard_normal(300)
    Phi[10] = 0.0
    y[10] = 0.0                      # an all-zero row: skipped
    Phi[20, 2] = np.nan              # a non-finite row: rejected
    js = np.arange(3, 300)
    ref = UDRLS(5, p0=1e10)
    for j in js:
        if y[j] == 0.0 and not Phi[j].any():
            continue
        ref.update(Phi[j], y[j])
    got = _kernels.ud_rls_rows(Phi, y, js, 1e10)
    np.testing.assert_array_equal(got, ref.theta)
    assert ref.n_rejected == 1


@pytest.mark.parametrize("orders, p0, lam", [((2, 2, 2), 1e10, 1.0), ((3, 1, 2), 1e4, 0.98), ((1, 3, 0), 1e3, 1.0)])
def test_recursive_els_is_the_same_on_both_paths(orders, p0, lam):
    """Eqs 4.21-4.24 compiled (the Chapter 4 noise explorer's ELS column) and in Python."""
    rng = np.random.default_rng(3)
    u = rng.standard_normal(600)
    y = np.convolve(u, [0.0, 0.3, 0.2, 0.1])[:600] + 0.2 * rng.standard_normal(600)
    got = recursive_els(u, y, *orders, p0=p0, lam=lam)
    with reference_path():
        ref = recursive_els(u, y, *orders, p0=p0, lam=lam)
    for a, b in ((got.theta, ref.theta), (got.history, ref.history), (got.residuals, ref.residuals)):
        np.testing.assert_array_equal(a, b)
    assert _kernels.els_prediction(u, y, *orders, p0, lam) is not None


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_chain_filter_equals_the_python_chain(hold):
    x = np.random.default_rng(2).standard_normal(500).cumsum()
    bank = poisson_filter_coefficients(0.02, 1.3, 3, hold)
    got = bank.filter(x)
    with reference_path():
        ref = bank.filter(x)
    assert got.shape == ref.shape == (4, 500)
    np.testing.assert_array_equal(got, ref)


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("method", ["pmf-1991", "pmf"])
def test_step_identification_is_the_same_on_both_paths(method, seed):
    h, N = 0.02, 500
    u = np.where(np.arange(N) >= 249, 100.0, 0.0)
    y = simulate([1.2], [1.0, 3.0, 3.0], h, u, 0.3) + 0.3 * np.random.default_rng(seed).standard_normal(N) + 20.0
    got = identify_step(y, 100.0, method=method)
    with reference_path():
        ref = identify_step(y, 100.0, method=method)
    assert got.best.model == ref.best.model
    for a, b in zip(got.candidates, ref.candidates, strict=True):
        assert a.model == b.model and a.delay_s == b.delay_s and a.valid == b.valid
        np.testing.assert_array_equal(a.den, b.den)
        np.testing.assert_array_equal(a.num, b.num)
        assert a.sse == b.sse or (np.isinf(a.sse) and np.isinf(b.sse))
