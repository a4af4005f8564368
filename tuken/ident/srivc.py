"""Simplified refined instrumental variables for continuous-time models (SRIVC).

Young & Jakeman (1980); Garnier, Mensler & Richard (2003), the ``srivc`` routine of the
MATLAB CONTSID toolbox.  Not in the dissertation: it is the estimator thirty years of
continuous-time identification settled on, offered as an alternative to the PMF least
squares (``identify_step(method="srivc")`` and the third column of the Table 4.2/4.3
experiments).

Iteration j, with the current estimate A_j(s), B_j(s):

1. prefilter with 1/A_j(s): y_f^(i) = s^i/A_j y (i = 0..n), u_f^(i) = s^i/A_j u (i = 0..m);
2. auxiliary model output x = B_j/A_j u, filtered: x_f^(i) = s^i B_j / A_j^2 u;
3. IV estimate from y_f^(n) = -sum a_k y_f^(n-k) + sum b_k u_f^(m+1-k) with the
   instrument [-x_f^(n-1) .. -x_f^(0), u_f^(m) .. u_f^(0)].

The input is piecewise constant (ZOH), so every filtered input signal is computed
exactly (``tuken.ident.discretize``, fractional delays included); the measured output
is filtered with a first-order hold.  An unstable iterate is stabilised by reflecting
its poles into the left half plane (as CONTSID does).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from .discretize import zoh
from .models import MODEL_STRUCTURES

__all__ = ["SRIVCResult", "srivc", "srivc_step"]


@dataclass(frozen=True)
class SRIVCResult:
    """``den`` (monic), ``num`` (descending s), ``sse`` over the error window, ``valid``,
    ``iterations``, ``converged``, ``P`` (= sigma^2 (Z^T Z)^-1 estimate of the covariance)."""

    den: np.ndarray
    num: np.ndarray
    sse: float
    valid: bool
    iterations: int
    converged: bool
    P: np.ndarray


def _stabilise(den):
    r = np.roots(den)
    if np.all(r.real < 0):
        return den
    r = np.where(r.real >= 0, -np.abs(r.real) - 1e-6 + 1j * r.imag, r)
    return np.real(np.poly(r))


def _zoh_response(num, den, h, delay, u):
    nz, dz, d = zoh(num, den, h, delay)
    nd = dz.size - 1
    b = np.concatenate([np.zeros(d + nd - (nz.size - 1)), nz])
    a = np.concatenate([dz, np.zeros(d)])
    return scipy.signal.lfilter(b, a, u)


def _foh_filter(num, den, h, y):
    numd, dend, _ = scipy.signal.cont2discrete((num, den), h, method="foh")
    return scipy.signal.lfilter(np.ravel(numd), dend, y)


def srivc(u, y, model: int, h: float, den0, num0, delay_s: float = 0.0, window=None, err_window=None,
          max_iter: int = 30, tol: float = 1e-7) -> SRIVCResult:
    """SRIVC estimate of ``model`` (1-6) from a ZOH input sequence ``u`` and output ``y``
    (same length, zero initial state), input delay ``delay_s`` (any real value).

    ``den0``, ``num0``: initial model (e.g. the PMF least-squares estimate).
    ``window``: boolean mask of the samples used in the IV equations (default all);
    ``err_window``: samples for the reported SSE of the simulated output (default all).
    """
    if model not in MODEL_STRUCTURES:
        raise ValueError(f"model must be one of 1..6, got {model!r}")
    n, m = MODEL_STRUCTURES[model]
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    if u.shape != y.shape or u.ndim != 1:
        raise ValueError("u and y must be 1-D arrays of equal length")
    N = y.size
    win = np.ones(N, bool) if window is None else np.asarray(window, bool)
    ewin = np.ones(N, bool) if err_window is None else np.asarray(err_window, bool)
    den = _stabilise(np.asarray(den0, dtype=float) / den0[0])
    num = np.asarray(num0, dtype=float) / den0[0]
    converged = False
    P = np.full((n + m + 1, n + m + 1), np.nan)
    it = 0
    with np.errstate(all="ignore"):
        for it in range(1, max_iter + 1):
            sp = [np.r_[1.0, np.zeros(i)] for i in range(n + 1)]          # s^i
            yf = [_foh_filter(sp[i], den, h, y) for i in range(n + 1)]
            uf = [_zoh_response(sp[j], den, h, delay_s, u) for j in range(m + 1)]
            den2 = np.polymul(den, den)
            xf = [_zoh_response(np.polymul(sp[i], num), den2, h, delay_s, u) for i in range(n)]
            Phi = np.column_stack([-yf[n - k] for k in range(1, n + 1)] + [uf[m - j] for j in range(m + 1)])[win]
            Z = np.column_stack([-xf[n - k] for k in range(1, n + 1)] + [uf[m - j] for j in range(m + 1)])[win]
            target = yf[n][win]
            scale = np.sqrt(np.sum(Z * Z, axis=0))
            scale[scale == 0] = 1.0
            try:
                th = np.linalg.solve((Z / scale).T @ (Phi / scale), (Z / scale).T @ target) / scale
            except np.linalg.LinAlgError:
                break
            if not np.all(np.isfinite(th)):
                break
            new_den = _stabilise(np.r_[1.0, th[:n]])
            new_num = th[n:]
            change = np.linalg.norm(np.r_[new_den - den, new_num - num]) / max(np.linalg.norm(np.r_[den, num]), 1e-300)
            den, num = new_den, new_num
            if change < tol:
                converged = True
                break
        resid = target - Phi @ th if "th" in dir() else None
        yhat = _zoh_response(num, den, h, delay_s, u)
        r = y[ewin] - yhat[ewin]
        sse = float(r @ r)
        if resid is not None:
            try:
                s2 = float(resid @ resid) / max(resid.size - th.size, 1)
                P = s2 * np.linalg.inv(Z.T @ Z)
            except np.linalg.LinAlgError:
                pass
    valid = bool(np.isfinite(sse) and np.all(np.isfinite(den)) and np.all(np.isfinite(num))
                 and np.all(np.roots(den).real < 0))
    return SRIVCResult(den, num, sse if valid else np.inf, valid, it, converged, P)


def srivc_step(yb, amplitude: float, t_on: float, model: int, h: float, den0, num0, lam_init: float = 1.0,
               window=None, err_window=None, max_iter: int = 30, tol: float = 1e-7) -> SRIVCResult:
    """SRIVC for a step record: input ``amplitude * 1(t - t_on)`` sampled at t = j h.
    (``lam_init`` is accepted for symmetry with the PMF path and unused.)"""
    N = np.asarray(yb).size
    i0 = int(np.floor(t_on / h + 1e-9))
    delay = t_on - i0 * h
    u = np.where(np.arange(N) >= i0, float(amplitude), 0.0)
    return srivc(u, yb, model, h, den0, num0, delay, window, err_window, max_iter, tol)
