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
import scipy.linalg
import scipy.signal

from ._checks import finite_array, finite_scalar, positive
from .discretize import _expm, zoh
from .models import resolve_structure

__all__ = ["SRIVCResult", "srivc", "srivc_step", "simulate"]


class ThetaView:
    """``theta`` and ``se`` of a result with ``den`` (monic), ``num`` and covariance ``P``."""

    @property
    def theta(self) -> np.ndarray:
        """``[a1..an, b..]`` (the listing's order; several inputs: their b one after the other)."""
        return np.concatenate([self.den[1:], np.ravel(self.num)])

    @property
    def se(self) -> np.ndarray:
        """Standard errors sqrt(diag P) of :attr:`theta` (NaN where no covariance was computed)."""
        if self.P is None:
            return np.full(self.theta.size, np.nan)
        return np.sqrt(np.abs(np.diag(self.P)))


class ModelView(ThetaView):
    """``tf``, ``tf_pade`` and ``discretize`` of a continuous model ``num(s)/den(s) e^{-delay_s s}``
    with attributes ``num`` (MISO: one row per input), ``den``, ``delay_s`` and ``h`` (shared by
    :class:`~tuken.ident.Identification` and :class:`~tuken.ident.Candidate`)."""

    @property
    def tf(self):
        """Delay-free continuous model as ``control.TransferFunction`` (MISO: 1 x r); the
        delay is kept as its attribute ``delay_s`` (python-control has no delay type and drops
        the attribute in every operation; use :meth:`tf_sampled` for the sampled model with the
        delay exact, :meth:`tf_pade` for a rational approximation; ``pole_placement(model.tf,
        h=...)`` sees the delay)."""
        import control
        if np.ndim(self.num) == 1:
            g = control.tf(self.num, self.den)
        else:
            g = control.tf([[list(r) for r in self.num]], [[list(self.den)] * len(self.num)])
        g.delay_s = self.delay_s if np.ndim(self.delay_s) else float(self.delay_s)
        return g

    def tf_sampled(self, h: float | None = None):
        """SISO model sampled with a zero-order hold, its delay exact in the rational function:
        ``control.TransferFunction`` (dt = h) of z^-d tf(z), the fractional part of the delay
        folded in, so that every python-control operation (series, feedback, responses) keeps
        the delay, which the ``delay_s`` attribute of :attr:`tf` does not survive.  Default h:
        the identification sampling period."""
        if np.ndim(self.num) != 1:
            raise ValueError("tf_sampled is for single-input models")
        return self.discretize(h).tf_with_delay

    def tf_pade(self, order: int = 3):
        """SISO model with the delay replaced by its Pade approximation of ``order``."""
        import control
        if np.ndim(self.num) != 1:
            raise ValueError("tf_pade is for single-input models")
        g = control.tf(self.num, self.den)
        if self.delay_s == 0:
            return g
        return g * control.tf(*control.pade(float(self.delay_s), order))

    def discretize(self, h: float | None = None, method: str = "zoh"):
        """Sampled SISO model (:class:`~tuken.ident.DiscreteModel`: ``.tf`` with dt = h,
        ``.delay_s``, ``.delay_steps``); default h: the identification sampling period."""
        from .discretize import discretize
        return discretize(self.num, self.den, self.h if h is None else h, float(self.delay_s), method)


@dataclass(frozen=True)
class SRIVCResult(ThetaView):
    """Result of :func:`srivc`.

    ``den`` (monic), ``num`` (descending s; for several inputs a 2-D array, one row per
    input), ``sse`` of the simulated output over the error window, ``valid``,
    ``iterations``, ``converged``, ``P`` (= sigma^2 (Z^T Z)^-1, the estimated covariance of
    ``theta = [a1..an, b..]``), ``change`` (last parameter change in standard errors, see
    :func:`srivc`).

    Attributes
    ----------
    den : ndarray
        Monic denominator, descending powers of s.
    num : ndarray
        Numerator (several inputs: 2-D, one row per input).
    sse : float
        SSE of the simulated output over the error window (inf if not valid).
    valid : bool
        Finite and stable.
    iterations : int
        Iterations made.
    converged : bool
        The convergence test of :func:`srivc` was met.
    P : ndarray
        Covariance estimate of ``theta``.
    change : float
        Last parameter change in standard errors.

    Examples
    --------
    >>> h = 0.05
    >>> u = np.sign(np.sin(0.7 * np.arange(400) * h))
    >>> r = srivc(u, simulate([2.0], [1.0, 3.0, 2.0], h, u), (2, 0), h, [1.0, 1.0, 1.0], [1.0])
    >>> r.valid, np.round(r.den, 6), r.se.shape
    (True, array([1., 3., 2.]), (3,))
    """

    den: np.ndarray
    num: np.ndarray
    sse: float
    valid: bool
    iterations: int
    converged: bool
    P: np.ndarray
    change: float = float("nan")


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
    """``num/den`` sampled with a first-order hold applied to ``y``: the operations of
    ``scipy.signal.cont2discrete((num, den), h, method="foh")``, with its matrix exponential
    memoised (it depends on ``den`` only), so the result is the same to the last bit."""
    a, b, c, d = scipy.signal.tf2ss(num, den)
    n, m = a.shape[0], b.shape[1]
    em_upper = scipy.linalg.block_diag(np.block([a, b]) * h, np.eye(m))
    em = np.block([[em_upper], [np.zeros((m, n + 2 * m))]])
    ms = _expm(em)
    ms11, ms12, ms13 = ms[:n, 0:n], ms[:n, n:n + m], ms[:n, n + m:]
    numd, dend = scipy.signal.ss2tf(ms11, ms12 - ms13 + ms11 @ ms13, c, d + c @ ms13)
    return scipy.signal.lfilter(np.ravel(numd), dend, y)


def filtered_signals(den, num, h: float, y, U, dl, m: int, filt=None):
    """The signals of one (S)RIVC iteration: ``y`` through s^i/A (FOH, i = 0..n), each input
    through s^j/A (ZOH, with its delay, j = 0..m) and the instruments, the noise-free output
    of the current model through s^i/A (i = 0..n-1), each passed through ``filt`` (a noise
    prefilter, Eq 4.5's linear dynamic operation) when given.

    Parameters
    ----------
    den : ndarray
        Current A(s), monic, descending powers.
    num : ndarray, shape (r, m+1)
        Current B_k(s), one row per input.
    h : float
        Sampling period [s].
    y : ndarray, shape (N,)
        Output samples.
    U : ndarray, shape (N, r)
        Input samples.
    dl : ndarray, shape (r,)
        Input delays [s].
    m : int
        Numerator order.
    filt : callable, optional
        Applied to every signal.

    Returns
    -------
    yf, uf, xf : lists of ndarray
        ``yf[i]`` (n+1), ``uf[k][j]`` (r x (m+1)), ``xf[i]`` (n).
    """
    n = den.size - 1
    f = (lambda x: x) if filt is None else filt
    sp = [np.r_[1.0, np.zeros(i)] for i in range(n + 1)]          # s^i
    yf = [f(_foh_filter(sp[i], den, h, y)) for i in range(n + 1)]
    uf = [[f(_zoh_response(sp[j], den, h, dl[k], U[:, k])) for j in range(m + 1)] for k in range(U.shape[1])]
    den2 = np.polymul(den, den)
    xf = [f(sum(_zoh_response(np.polymul(sp[i], num[k]), den2, h, dl[k], U[:, k]) for k in range(U.shape[1])))
          for i in range(n)]
    return yf, uf, xf


def iv_solve(Phi, Z, target):
    """The instrumental-variable solution of ``Z^T Phi theta = Z^T target`` (columns scaled to
    unit instrument norm) and its covariance s^2 (Z^T Z)^-1, or None when the system is singular
    or its solution not finite.

    Parameters
    ----------
    Phi, Z : ndarray, shape (N, p)
        Regressors and instruments.
    target : ndarray, shape (N,)

    Returns
    -------
    (theta, P) or None
    """
    scale = np.sqrt(np.sum(Z * Z, axis=0))
    scale[scale == 0] = 1.0
    try:
        th = np.linalg.solve((Z / scale).T @ (Phi / scale), (Z / scale).T @ target) / scale
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(th)):
        return None
    resid = target - Phi @ th
    try:
        s2 = float(resid @ resid) / max(resid.size - th.size, 1)
        P = s2 * np.linalg.inv(Z.T @ Z)
    except np.linalg.LinAlgError:
        P = np.full((th.size, th.size), np.nan)
    return th, P


def simulate(num, den, h: float, u, delay_s=0.0) -> np.ndarray:
    """Exact response of ``num/den e^{-delay_s s}`` (zero initial state) to the ZOH input
    sequence ``u``; several inputs: ``u`` of shape (N, r), ``num`` (r, m+1), ``delay_s``
    scalar or r values (the responses add up).

    Parameters
    ----------
    num : array_like
        Numerator, descending powers of s (several inputs: (r, m+1)).
    den : array_like
        Denominator, descending powers of s.
    h : float
        Sampling period [s].
    u : array_like, shape (N,) or (N, r)
        Input samples, held constant over each period.
    delay_s : float or array_like
        Input delay(s) [s], >= 0, any real value.

    Returns
    -------
    ndarray, shape (N,)
        Output at the sample instants.

    Examples
    --------
    >>> np.round(simulate([1.0], [1.0, 1.0], 0.5, np.ones(4), 0.5), 4)
    array([0.    , 0.    , 0.3935, 0.6321])
    """
    u = np.asarray(u, dtype=float)
    if u.ndim == 1:
        return _zoh_response(np.ravel(num), den, h, float(np.ravel([delay_s])[0]), u)
    num = np.atleast_2d(num)
    dl = np.broadcast_to(np.asarray(delay_s, dtype=float), (u.shape[1],))
    return sum(_zoh_response(num[i], den, h, float(dl[i]), u[:, i]) for i in range(u.shape[1]))


def srivc(u, y, model, h: float, den0, num0, delay_s=0.0, window=None, err_window=None,
          max_iter: int = 30, tol: float = 1e-7, se_tol: float = 1e-3) -> SRIVCResult:
    """SRIVC estimate of a continuous model from a ZOH input record (zero initial state).

    Parameters
    ----------
    u : array, shape (N,) or (N, r)
        Input samples, held constant over each period (ZOH); r > 1 columns give the MISO
        model ``A(s) y = sum_i B_i(s) e^{-delay_i s} u_i`` with a common denominator.
    y : array, shape (N,)
        Output samples (filtered with a first-order hold).
    model : int or (n, m)
        Preset 1-6 or ``(n, m)`` (see :func:`tuken.ident.models.resolve_structure`).
    h : float
        Sampling period [s].
    den0, num0 : array_like
        Initial model (e.g. a PMF least-squares estimate); ``num0`` one row per input.
    delay_s : float or array
        Input delay(s) [s], any real value >= 0.
    window, err_window : bool arrays, optional
        Samples used in the IV equations and for the reported SSE (default all).
    max_iter : int
        Iteration limit.
    tol, se_tol : float
        Converged when the largest parameter change is below ``se_tol`` of that
        parameter's standard error (the iteration cannot usefully move further), or, for
        noise-free data where the standard errors vanish, when the relative change of
        the coefficient vector is below ``tol``.

    Returns
    -------
    SRIVCResult

    Examples
    --------
    >>> import numpy as np
    >>> h = 0.05
    >>> u = np.sign(np.sin(0.7 * np.arange(400) * h))          # square wave
    >>> y = simulate([2.0], [1.0, 3.0, 2.0], h, u)
    >>> r = srivc(u, y, (2, 0), h, [1.0, 1.0, 1.0], [1.0])
    >>> np.round(r.theta, 6), r.converged
    (array([3., 2., 2.]), True)
    """
    n, m = resolve_structure(model)
    h = positive(h, "h")
    y = finite_array(y, "y", ndim=1, min_size=n + m + 2)
    u = finite_array(u, "u", ndim=(1, 2))
    if u.shape[0] != y.size:
        raise ValueError(f"u and y must have the same number of samples, got {u.shape[0]} and {y.size}")
    U = u[:, None] if u.ndim == 1 else u
    r_in = U.shape[1]
    dl = np.broadcast_to(finite_array(delay_s, "delay_s"), (r_in,)).astype(float)
    if np.any(dl < 0):
        raise ValueError(f"delay_s must be >= 0, got {delay_s!r}")
    den0 = finite_array(den0, "den0", ndim=1)
    num0 = np.atleast_2d(finite_array(num0, "num0", ndim=(1, 2)))
    if den0.size != n + 1 or num0.shape != (r_in, m + 1):
        raise ValueError(f"den0 must have {n + 1} and num0 {r_in} x {m + 1} coefficients for "
                         f"structure {(n, m)}, got {den0.size} and {num0.shape}")
    if den0[0] == 0:
        raise ValueError("den0 has a zero leading coefficient")
    N = y.size
    win = np.ones(N, bool) if window is None else np.asarray(window, bool)
    ewin = np.ones(N, bool) if err_window is None else np.asarray(err_window, bool)
    den = _stabilise(den0 / den0[0])
    num = num0 / den0[0]
    converged = False
    p = n + r_in * (m + 1)
    P = np.full((p, p), np.nan)
    it = 0
    th = None
    change = float("nan")
    with np.errstate(all="ignore"):
        for it in range(1, max_iter + 1):
            yf, uf, xf = filtered_signals(den, num, h, y, U, dl, m)
            ucols = [uf[k][m - j] for k in range(r_in) for j in range(m + 1)]
            Phi = np.column_stack([-yf[n - k] for k in range(1, n + 1)] + ucols)[win]
            Z = np.column_stack([-xf[n - k] for k in range(1, n + 1)] + ucols)[win]
            step = iv_solve(Phi, Z, yf[n][win])
            if step is None:
                break
            th, P = step
            new_den = _stabilise(np.r_[1.0, th[:n]])
            new_num = th[n:].reshape(r_in, m + 1)
            old = np.r_[den[1:], num.ravel()]
            new = np.r_[new_den[1:], new_num.ravel()]
            rel = np.linalg.norm(new - old) / max(np.linalg.norm(np.r_[1.0, old]), 1e-300)
            se = np.sqrt(np.abs(np.diag(P)))
            with np.errstate(divide="ignore", invalid="ignore"):
                in_se = float(np.max(np.abs(new - old) / se)) if np.all(se > 0) else float("inf")
            change = in_se
            den, num = new_den, new_num
            if rel < tol or in_se < se_tol:
                converged = True
                break
        yhat = simulate(num, den, h, U, dl)
        r = y[ewin] - yhat[ewin]
        sse = float(r @ r)
    valid = bool(np.isfinite(sse) and np.all(np.isfinite(den)) and np.all(np.isfinite(num))
                 and np.all(np.roots(den).real < 0))
    num_out = num[0] if u.ndim == 1 else num
    return SRIVCResult(den, num_out, sse if valid else np.inf, valid, it, converged, P, change)


def srivc_step(yb, amplitude: float, t_on: float, model, h: float, den0, num0, lam_init: float = 1.0,
               window=None, err_window=None, max_iter: int = 30, tol: float = 1e-7,
               se_tol: float = 1e-3) -> SRIVCResult:
    """SRIVC for a step record: input ``amplitude * 1(t - t_on)`` sampled at t = j h.
    (``lam_init`` is accepted for symmetry with the PMF path and unused.)

    Parameters
    ----------
    yb : array_like, shape (N,)
        Baseline-removed output samples at t = j h.
    amplitude : float
        Step size.
    t_on : float
        Step time [s], the delay included (any real value >= 0).
    model : int or (int, int)
        Preset 1-6 or ``(n, m)``.
    h : float
        Sampling period [s].
    den0, num0 : array_like
        Initial model.
    lam_init : float
        Unused.
    window, err_window, max_iter, tol, se_tol
        As :func:`srivc`.

    Returns
    -------
    SRIVCResult

    Examples
    --------
    >>> import numpy as np
    >>> from tuken.ident import sampled_step_response
    >>> t = 0.01 * np.arange(300)
    >>> y = sampled_step_response([800.0], [1.0, 4.0, 400.0], t, 0.33, 1.0)
    >>> r = srivc_step(y, 1.0, 0.33, 2, 0.01, [1.0, 5.0, 300.0], [600.0])
    >>> np.round(r.theta, 4)
    array([  4., 400., 800.])
    """
    N = finite_array(yb, "yb", ndim=1).size
    amplitude = finite_scalar(amplitude, "amplitude")
    t_on = finite_scalar(t_on, "t_on")
    h = positive(h, "h")
    i0 = int(np.floor(t_on / h + 1e-9))
    delay = max(t_on - i0 * h, 0.0)   # round-off gives -6e-17 when t_on sits on a sample
    u = np.where(np.arange(N) >= i0, float(amplitude), 0.0)
    return srivc(u, yb, model, h, den0, num0, delay, window, err_window, max_iter, tol, se_tol)
