"""Compiled mirrors of the identification's inner loops (the Python code stays the reference).

* :func:`ud_rls_rows` -- the U-D recursive least squares of :class:`tuken.ident.rls.UDRLS`
  (Bierman-Thornton, :func:`tuken.ident.rls.ud_update`, forgetting 1) over the rows of a
  regression, with the row skipping of the PMF fit (``_pmf_ls``, estimator ``"rud"``, and the
  listing's ``_rud_fit``);
* :func:`chain_filter` -- the Poisson filter chain of
  :meth:`tuken.ident.pmf.PoissonFilterBank.filter` and of the listing's filters in
  :mod:`tuken.ident.search` (the first-order recursions that
  ``scipy.signal.lfilter`` runs there, in its operation order);
* :func:`listing_error` -- the simulation-error loop of the listing's ``tmodelN``
  (``_tmodel`` in :mod:`tuken.ident.search`);
* :func:`els_prediction` -- the recursive extended least squares of
  :func:`tuken.ident.rls.recursive_els` (Eqs 4.21-4.24) with the a-priori noise term.

Each does the reference's floating-point operations in the same order (no ``fastmath``), so
the results are the same bits; ``tests/test_fast_ident.py`` holds that.  Each function returns
None when the compiled path is off (numba missing, ``TUKEN_REFERENCE=1``, or inside
:func:`tuken.plant._jit.reference_path`), and the caller runs its Python code.
"""
from __future__ import annotations

import numpy as np

from tuken.plant._jit import call, enabled, njit

__all__ = ["ud_rls_rows", "chain_filter", "listing_error", "els_prediction"]


@njit
def _ud_measurement(U, D, th, phi, err, lam, f, v, K):
    """One Bierman-Thornton U-D measurement update in place, as
    :func:`tuken.ident.rls.ud_update` does it (``f``, ``v``, ``K``: work arrays)."""
    n = D.shape[0]
    # f = U^T phi, v = D f
    for jc in range(n):
        acc = 0.0
        for i in range(jc):
            acc += U[i, jc] * phi[i]
        f[jc] = phi[jc] + acc
    for jc in range(n):
        v[jc] = D[jc] * f[jc]
    alpha = 1.0 + v[0] * f[0]
    D[0] = D[0] / alpha / lam
    K[0] = v[0]
    for jc in range(1, n):
        a_last = alpha
        alpha = a_last + v[jc] * f[jc]
        D[jc] = D[jc] * a_last / alpha / lam
        pp = -f[jc] / a_last
        for i in range(jc):
            uij = U[i, jc]
            U[i, jc] = uij + K[i] * pp
            K[i] = K[i] + uij * v[jc]
        K[jc] = v[jc]
    g = err / alpha
    for i in range(n):
        th[i] += K[i] * g


@njit
def _ud_rows(Phi, target, js, p0, lam, reject):
    n = Phi.shape[1]
    U = np.eye(n)
    D = np.full(n, p0)
    th = np.zeros(n)
    f = np.empty(n)
    v = np.empty(n)
    K = np.empty(n)
    for jj in range(js.shape[0]):
        j = js[jj]
        y = target[j]
        ok = np.isfinite(y)
        nz = y != 0.0
        for i in range(n):
            p = Phi[j, i]
            if not np.isfinite(p):
                ok = False
            if p != 0.0:
                nz = True
        if not nz or (reject and not ok):     # all-zero row: skipped; non-finite: rejected (no-ops)
            continue
        # UDRLS.update: err = y - sum(t * p)
        s = 0.0
        for i in range(n):
            s += th[i] * Phi[j, i]
        err = y - s
        _ud_measurement(U, D, th, Phi[j], err, lam, f, v, K)
    return th


def ud_rls_rows(Phi, target, js, p0: float, lam: float = 1.0, reject: bool = True):
    """U-D RLS from theta = 0, P = p0 I over the rows ``js`` of ``Phi``, ``target``.

    Rows whose target and regressor are all zero are skipped (an exact no-op of the update),
    rows with a non-finite value are rejected (as :meth:`UDRLS.update` does) unless ``reject``
    is False (the plain-list loop of ``tuken.ident.search._rud_fit``, which has no such check).

    Parameters
    ----------
    Phi : numpy.ndarray, shape (N, n)
    target : numpy.ndarray, shape (N,)
    js : array_like of int
        The rows, in order.
    p0 : float
        Initial covariance scale.
    lam : float
        Forgetting factor (1: none).
    reject : bool
        Skip rows with a non-finite value.

    Returns
    -------
    numpy.ndarray or None
        theta, or None when the compiled path is off.
    """
    if not enabled():
        return None
    return call(_ud_rows, np.ascontiguousarray(Phi, dtype=float), np.ascontiguousarray(target, dtype=float),
                    np.ascontiguousarray(js, dtype=np.int64), float(p0), float(lam), bool(reject))


@njit
def _chain(x, Phi, g1, g2, p, order, zoh):
    N = x.shape[0]               # x has the leading zero sample
    out = np.empty((order + 1, N))
    w = np.empty(N)
    for k in range(order + 1):
        if zoh:
            for t in range(N):
                w[t] = g1[k] * x[t]
        else:
            a = g1[k] - g2[k]
            for t in range(N):
                xn = x[t + 1] if t + 1 < N else 0.0
                w[t] = a * x[t] + g2[k] * xn
        for i in range(k):
            c = Phi[k, i]
            for t in range(N):
                w[t] = w[t] + c * out[i, t]
        # lfilter([0, 1], [1, -p], w), direct form II transposed: y = z + 0*w; z = 1*w - (-p)*y
        z = 0.0
        a1 = -p
        for t in range(N):
            y = z + 0.0 * w[t]
            z = 1.0 * w[t] - a1 * y
            out[k, t] = y
    return out


def chain_filter(x, Phi, G1, G2, order: int, hold: str):
    """The filter chain of :meth:`PoissonFilterBank.filter` on ``x`` (with its leading zero).

    Parameters
    ----------
    x : numpy.ndarray
        The signal with the zero sample prepended.
    Phi, G1, G2 : numpy.ndarray
        The chain's hold matrices (``_hold_matrices``).
    order : int
    hold : str
        ``"zoh"`` or ``"foh"``.

    Returns
    -------
    numpy.ndarray or None
        ``(order + 1, len(x))`` moments, or None when the compiled path is off.
    """
    if not enabled():
        return None
    return call(_chain, np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(Phi, dtype=float),
                  np.ascontiguousarray(G1[:, 0], dtype=float), np.ascontiguousarray(G2[:, 0], dtype=float),
                  float(Phi[0, 0]), int(order), hold == "zoh")


@njit
def _lerr(az, bz, yest, u, b, start, last):
    er = 0.0
    for j in range(start, last):
        acc = 0.0
        for i in range(1, az.shape[0] + 1):
            acc -= az[i - 1] * yest[j - i]
        for i in range(1, bz.shape[0] + 1):
            acc += bz[i - 1] * u[j - i]
        yest[j] = acc
        er += (b[j] - acc) ** 2
    return er


def listing_error(az, bz, yest, u, b, start: int, last: int):
    """The ``tmodelN`` simulation error: ``yest`` (updated in place) and its squared error sum.

    Parameters
    ----------
    az, bz : sequence of float
        The discrete model (``convert_listing``).
    yest : numpy.ndarray
        The simulated output, kept across the delay loop (written from ``start`` on).
    u, b : numpy.ndarray
        Input and zeroed output record.
    start, last : int
        The error window ``start .. last - 1``.

    Returns
    -------
    float or None
        The error sum, or None when the compiled path is off.
    """
    if not enabled():
        return None
    return call(_lerr, np.asarray(az, dtype=float), np.asarray(bz, dtype=float), yest, np.asarray(u, dtype=float),
                 np.asarray(b, dtype=float), int(start), int(last))


@njit
def _els(u, y, na, nb, nc, p0, lam):
    N = y.size
    n = na + nb + nc
    U = np.eye(n)
    D = np.full(n, p0)
    th = np.zeros(n)
    f = np.empty(n)
    v = np.empty(n)
    K = np.empty(n)
    phi = np.empty(n)
    eps = np.zeros(N)
    hist = np.zeros((N, n))
    m = max(na, max(nb, nc))
    for k in range(N):
        for i in range(1, na + 1):
            phi[i - 1] = y[k - i] if k - i >= 0 else 0.0
        for i in range(1, nb + 1):
            phi[na + i - 1] = u[k - i] if k - i >= 0 else 0.0
        for i in range(1, nc + 1):
            phi[na + nb + i - 1] = eps[k - i] if k - i >= 0 else 0.0
        s = 0.0
        for i in range(n):
            s += th[i] * phi[i]
        if k < m:
            e = y[k] - s
        else:
            ok = np.isfinite(y[k])
            for i in range(n):
                if not np.isfinite(phi[i]):
                    ok = False
            if not ok:                      # UDRLS.update rejects the row
                e = np.nan
            else:
                e = y[k] - s
                _ud_measurement(U, D, th, phi, e, lam, f, v, K)
        eps[k] = e
        for i in range(n):
            hist[k, i] = th[i]
    return th.copy(), hist, eps


def els_prediction(u, y, na: int, nb: int, nc: int, p0: float, lam: float = 1.0):
    """Recursive ELS with eps(k) = y(k) - phi^T(k) theta(k-1), as
    :func:`tuken.ident.rls.recursive_els` with ``noise_term="prediction"`` computes it.

    Parameters
    ----------
    u, y : numpy.ndarray, shape (N,)
        Finite input and output samples.
    na, nb, nc : int
        Orders of A, B and C.
    p0 : float
        Initial covariance P(0) = p0 I.
    lam : float
        Forgetting factor.

    Returns
    -------
    tuple or None
        (theta, history (N, na+nb+nc), eps), or None when the compiled path is off.
    """
    if not enabled():
        return None
    return call(_els, np.ascontiguousarray(u, dtype=float), np.ascontiguousarray(y, dtype=float),
                int(na), int(nb), int(nc), float(p0), float(lam))
