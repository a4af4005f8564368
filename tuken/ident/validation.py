"""Residual tests of an identified model: is the noise white, is it independent of the input?

Every :class:`~tuken.ident.Identification` carries a :class:`Validation` (``res.validation``),
separate from ``res.converged`` (which only says that the iteration converged):

Whiteness (Ljung-Box)
    Q = N (N + 2) sum_{k=1..K} r_ee(k)^2 / (N - k), r_ee the sample autocorrelation of the
    residuals e = y - yhat, compared with chi^2(K).  Coloured residuals are *reported*: the
    estimates of an output-error estimator (SRIVC, PMF) stay consistent under coloured noise,
    but their standard errors assume white noise and are then too small; a Box-Jenkins noise
    model is the remedy (see :attr:`Validation.notes`).
Independence from the input (cross-correlation)
    r_eu(k) = corr(e(t), u(t - k)), k = 0..K (the input leading the residual: what an open-loop
    model that missed part of the dynamics leaves behind), each compared with its large-sample
    after prewhitening (Box-Jenkins): the input is whitened by its least-squares AR(10) filter
    A(q), the residuals are filtered by the same A(q), and under independence the
    cross-correlations of the two are N(0, 1/N) and independent over the lags whatever the
    colour of the residuals, so S = N sum_k r_eu(k)^2 is compared with chi^2(K + 1).  One test per input; the smallest p value
    counts.
Delay at the end of its grid
    a searched delay within half a sampling period of the largest delay tried: the search
    was probably cut off.
At rest, no offset (when :func:`tuken.ident.identify` gives ``rest_basis``)
    the residuals regressed on what the model leaves out, a constant offset and the free
    response of an initial state (the impulse responses of s^i/A(s)), by feasible generalised
    least squares: the residuals' own AR(10) colour, fitted after the regression, whitens both
    sides, and N ln(SSE_0/SSE_1) is compared with chi^2(q).  A significant result means that
    the record does not start at rest or carries an offset: subtract the operating point, or
    let ``identify`` estimate it (``offset=``, ``initial_state=``).

A model *passes* when no test is rejected at level ``alpha`` (default 0.01) and the
delay is not at the end of its grid.  :func:`tuken.ident.identify` raises
:class:`IdentificationWarning` when it does not; a fit whose residuals are only coloured
(independent of the input) keeps its estimates, and the warning says that its standard errors
are not to be trusted and names the remedy, a noise model.  The step-test front end
(:func:`tuken.ident.identify_step`, the dissertation's reproductions) reports the same tests
without warning: the noise of the cell's records is coloured by design.  Ljung (1999), *System
Identification*, Section 16.6; Box, Jenkins & Reinsel, Section 11.3 (prewhitening).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.stats

__all__ = ["Validation", "IdentificationWarning", "validate", "DEFAULT_LAGS", "DEFAULT_ALPHA"]

#: lags of the residual tests (Ljung-Box and cross-correlation), capped at N/5
DEFAULT_LAGS = 20
#: test level of the residual tests
DEFAULT_ALPHA = 0.01


class IdentificationWarning(UserWarning):
    """An identified model fails its residual tests (residuals correlated with the input or
    coloured, or a searched delay at the end of its grid): the model, its delay or its standard
    errors are not to be trusted as they stand."""


def _acf(x, K):
    x = x - x.mean()
    d = float(x @ x)
    if d <= 0:
        return np.zeros(K + 1)
    n = x.size
    f = np.fft.rfft(x, 2 * n)
    r = np.fft.irfft(f * np.conj(f), 2 * n)[: K + 1]
    return r / d


def _ccf(e, u, K):
    """corr(e(t), u(t - k)), k = 0..K."""
    e = e - e.mean()
    u = u - u.mean()
    den = np.sqrt(float(e @ e) * float(u @ u))
    if den <= 0:
        return np.zeros(K + 1)
    n = e.size
    r = np.fft.irfft(np.fft.rfft(e, 2 * n) * np.conj(np.fft.rfft(u, 2 * n)), 2 * n)[: K + 1]
    return r / den


def _prewhiten(u, e, order=10):
    """(A(q) u, A(q) e) with A(q) the least-squares AR(``order``) whitening filter of ``u``."""
    x = u - u.mean()
    p = int(min(order, x.size // 10))
    if p < 1 or float(x @ x) <= 0:
        return x, e
    X = np.column_stack([x[p - i - 1: x.size - i - 1] for i in range(p)])
    phi = np.linalg.lstsq(X, x[p:], rcond=None)[0]
    a = np.r_[1.0, -phi]
    w = np.convolve(x, a)[p: x.size]
    ef = np.convolve(e - e.mean(), a)[p: x.size]
    return w, ef


@dataclass(frozen=True)
class Validation:
    """Residual tests of one identified model (module docstring).

    Attributes
    ----------
    lags : int
        K, the number of lags tested.
    alpha : float
        Test level.
    acf : ndarray, shape (K + 1,)
        Residual autocorrelation r_ee(0..K).
    ccf : ndarray, shape (r, K + 1)
        Residual-input cross-correlations r_eu(0..K), one row per input.
    whiteness_q, whiteness_p : float
        Ljung-Box statistic and its p value.
    cross_s, cross_p : float
        Cross-correlation statistic and p value (of the worst input).
    delay_at_grid_end : bool
        A searched delay at the end of its grid.
    white, independent, passed : bool
        Whiteness not rejected; independence not rejected; the model passes
        (independent and delay inside its grid).
    notes : tuple of str
        What failed and what to do about it.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> u, e = rng.normal(size=500), rng.normal(size=500)
    >>> v = validate(e, u)
    >>> v.passed, v.white
    (True, True)
    >>> validate(e + 0.5 * np.r_[0.0, u[:-1]], u).independent     # a missed input lag
    False
    """

    lags: int
    alpha: float
    acf: np.ndarray = field(repr=False)
    ccf: np.ndarray = field(repr=False)
    whiteness_q: float
    whiteness_p: float
    cross_s: float
    cross_p: float
    delay_at_grid_end: bool = False
    notes: tuple = ()
    rest_s: float = 0.0
    rest_p: float = 1.0

    @property
    def at_rest(self) -> bool:
        """No significant offset or initial-state response left in the residuals."""
        return bool(self.rest_p >= self.alpha)

    @property
    def white(self) -> bool:
        return bool(self.whiteness_p >= self.alpha)

    @property
    def independent(self) -> bool:
        return bool(self.cross_p >= self.alpha)

    @property
    def passed(self) -> bool:
        """Independent of the input, white, at rest, and the delay inside its grid."""
        return bool(self.independent and self.white and self.at_rest and not self.delay_at_grid_end)

    def describe(self) -> str:
        """One line: passed or not, and the p values."""
        head = "passes its residual tests" if self.passed else "FAILS its residual tests"
        return (f"{head}: input cross-correlation p = {self.cross_p:.3g}, whiteness (Ljung-Box) "
                f"p = {self.whiteness_p:.3g}" + (f", offset/initial state p = {self.rest_p:.3g}" if not self.at_rest else "")
                + (", delay at the end of its grid" if self.delay_at_grid_end else ""))

    def summary(self) -> str:
        """The tests and notes as a few lines of text."""
        lines = [self.describe()]
        lines += [f"  - {n}" for n in self.notes]
        return "\n".join(lines)

    def as_dict(self) -> dict:
        return {"lags": self.lags, "alpha": self.alpha, "whiteness_q": self.whiteness_q,
                "whiteness_p": self.whiteness_p, "cross_s": self.cross_s, "cross_p": self.cross_p,
                "delay_at_grid_end": self.delay_at_grid_end, "white": self.white,
                "independent": self.independent, "rest_s": self.rest_s, "rest_p": self.rest_p,
                "at_rest": self.at_rest, "passed": self.passed, "notes": list(self.notes)}

    def __repr__(self) -> str:
        return f"Validation({self.describe()})"

    def plot(self, ax=None):
        """Residual autocorrelation and cross-correlation with the 1 - alpha bands.  Returns the Figure."""
        import matplotlib.pyplot as plt
        if ax is None:
            fig, ax = plt.subplots(1, 2, figsize=(8, 3))
        else:
            fig = np.ravel(ax)[0].figure
        k = np.arange(self.lags + 1)
        n_eff = getattr(self, "_n", None)
        ax[0].stem(k[1:], self.acf[1:])
        ax[0].set_title(f"residual autocorrelation, p = {self.whiteness_p:.2g}")
        for row in np.atleast_2d(self.ccf):
            ax[1].stem(k, row)
        ax[1].set_title(f"residual-input cross-correlation, p = {self.cross_p:.2g}")
        for a in ax:
            a.set_xlabel("lag (samples)")
            if n_eff:
                a.axhline(2.58 / np.sqrt(n_eff), color="0.5", ls=":")
                a.axhline(-2.58 / np.sqrt(n_eff), color="0.5", ls=":")
        return fig


def _rest_test(e, B, order=10):
    """(statistic, p value) of the at-rest test (module docstring): e on the columns of B."""
    N = e.size
    coef = np.linalg.lstsq(B, e, rcond=None)[0]
    e1 = e - B @ coef
    p = int(min(order, N // 10))
    a = np.ones(1)
    if p >= 1:
        X = np.column_stack([e1[p - i - 1: N - i - 1] for i in range(p)])
        a = np.r_[1.0, -np.linalg.lstsq(X, e1[p:], rcond=None)[0]]
    ew = np.convolve(e, a)[p:N]
    Bw = np.column_stack([np.convolve(B[:, j], a)[p:N] for j in range(B.shape[1])])
    cw = np.linalg.lstsq(Bw, ew, rcond=None)[0]
    s0, s1 = float(ew @ ew), float((ew - Bw @ cw) @ (ew - Bw @ cw))
    if s0 <= 0 or s1 <= 0:
        return 0.0, 1.0
    stat = float(ew.size * np.log(s0 / s1))
    return stat, float(scipy.stats.chi2.sf(stat, B.shape[1]))


def validate(residual, u, *, lags: int | None = None, alpha: float = DEFAULT_ALPHA,
             delay_at_grid_end: bool = False, method: str | None = None,
             scale: float | None = None, rest_basis=None) -> Validation:
    """Residual tests of a model (module docstring).

    Parameters
    ----------
    residual : array_like, shape (N,)
        e = y - yhat over the samples the model was fitted on.
    u : array_like, shape (N,) or (N, r)
        Input over the same samples.
    lags : int or None
        K (default :data:`DEFAULT_LAGS`, at most N/5).
    alpha : float
        Test level.
    delay_at_grid_end : bool
        The searched delay sits at the end of its grid (flagged, fails the model).
    method : str or None
        Estimator (named in the notes).
    scale : float or None
        Size of the output (its standard deviation): residuals below 1e-6 of it are an exact
        fit of a noise-free record, whose round-off is not tested.
    rest_basis : array (N, q) or None
        Signals the model leaves out (an offset, initial-state responses) for the at-rest
        test; None: not tested.

    Returns
    -------
    Validation
    """
    e = np.asarray(residual, float).ravel()
    U = np.asarray(u, float).reshape(e.size, -1)
    N = e.size
    K = int(max(1, min(DEFAULT_LAGS if lags is None else lags, N // 5)))
    if scale is not None and np.sqrt(np.mean(e ** 2)) <= 1e-6 * scale:
        notes = ("exact fit of a noise-free record: the residual tests do not apply",)
        if delay_at_grid_end:
            notes += ("the delay sits at the end of the searched grid: widen max_delay_s",)
        v = Validation(K, float(alpha), np.zeros(K + 1), np.zeros((U.shape[1], K + 1)), 0.0, 1.0, 0.0, 1.0,
                       bool(delay_at_grid_end), notes)
        object.__setattr__(v, "_n", N)
        return v
    ree = _acf(e, K)
    k = np.arange(1, K + 1)
    q = float(N * (N + 2) * np.sum(ree[1:] ** 2 / (N - k)))
    qp = float(scipy.stats.chi2.sf(q, K))
    # prewhitened input (AR fit, Box-Jenkins): under independence the cross-correlations of the
    # whitened input with the equally filtered residuals are N(0, 1/N) and independent over lags
    ccf, s_worst, p_worst = [], 0.0, 1.0
    for j in range(U.shape[1]):
        w, ef = _prewhiten(U[:, j], e)
        r = _ccf(ef, w, K)
        ccf.append(r)
        s = float(w.size * np.sum(r ** 2))
        p = float(scipy.stats.chi2.sf(s, K + 1))
        if p <= p_worst:
            s_worst, p_worst = s, p
    rest_s, rest_p = (0.0, 1.0) if rest_basis is None else _rest_test(e, np.asarray(rest_basis, float).reshape(N, -1))
    notes = []
    if rest_p < alpha:
        notes.append(f"the record holds an offset or a start away from rest that the model does not explain "
                     f"(p = {rest_p:.2g}): subtract the operating point, or estimate it with offset='constant' "
                     "(or 'trend') and initial_state=True")
    if p_worst < alpha:
        notes.append(f"residuals correlated with the input (p = {p_worst:.2g}): part of the response is not "
                     "modelled (structure, delay or an offset); try another structure or delay range")
    if delay_at_grid_end:
        notes.append("the delay sits at the end of the searched grid: widen max_delay_s")
    if qp < alpha and method == "rivcbj":
        notes.append(f"the innovations are still coloured (Ljung-Box p = {qp:.2g}): the noise model is too "
                     "small for this record; give larger orders, noise=(p, q)")
    elif qp < alpha:
        nm = f" of {method!r}" if method else ""
        notes.append(f"residuals are coloured (Ljung-Box p = {qp:.2g}): the standard errors{nm} assume white "
                     "noise and are then too small, and a searched delay is less certain than they say; "
                     "for calibrated errors use the estimator with a noise model, method='rivcbj' (refined "
                     "IV with a Box-Jenkins noise model)")
    v = Validation(K, float(alpha), ree, np.array(ccf), q, qp, s_worst, p_worst, bool(delay_at_grid_end),
                   tuple(notes), rest_s, rest_p)
    object.__setattr__(v, "_n", N)
    return v
