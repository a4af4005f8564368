"""The fitting core shared by :func:`tuken.ident.identify` and :func:`tuken.ident.identify_step`:
the result object, the PMF least-squares fit, the Poisson-filter choice, the delay grid, the
sensitivity covariance and the fit measures.  Split out of :mod:`tuken.ident.identify`, which
re-exports the public names.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _kernels
from ._checks import finite_array
from .discretize import sampled_step_response
from .models import resolve_structure, siso_regression, structure_of
from .pmf import pmf_moments, step_moments
from .rls import UDRLS, batch_least_squares
from .srivc import ModelView, _zoh_response, simulate

__all__ = ["Identification", "choose_lam", "CRITERIA", "DEFAULT_CRITERION", "IDENTIFY_METHODS", "MIN_F"]


CRITERIA = ("bic", "aicc", "aic", "yic", "sse")
#: default of :func:`tuken.ident.identify` (``criterion``); the step front end keeps the listing's "sse"
DEFAULT_CRITERION = "bic"
IDENTIFY_METHODS = ("srivc", "rivcbj", "pmf", "pmf-1991")
#: F statistic of the fit below which a record carries no information (module docstring)
MIN_F = 10.0


@dataclass(frozen=True, eq=False)
class Identification(ModelView):
    """Result of :func:`identify`: ``num(s)/den(s) e^{-delay_s s}``.

    Attributes
    ----------
    theta, se : ``[a1..an, b..]`` and its standard errors.
    structure : (n, m).  method : estimator.  den : monic denominator (descending s).
    num : numerator (descending s); MISO: 2-D, one row per input.
    delay_s : input delay [s] (MISO: one per input).  h : sampling period [s].
    lam : Poisson filter pole used for the PMF estimate [rad/s].
    P : covariance estimate of :attr:`theta` (SRIVC: sigma^2 (Z^T Z)^-1; PMF: the
        output-error information matrix sigma^2 (Psi^T Psi)^-1).
    sse : sum of squared simulation errors.  fit : 100 (1 - |y - yhat| / |y - mean y|) [%]
        (the "fit" of MATLAB's ``compare``).  r2 : 1 - SSE / sum(y - mean y)^2.
    aic, aicc, bic, yic : information criteria (``identify``'s module docstring).
    F : F statistic of the fit against "no response".
    iterations, converged : of SRIVC or RIVC (0 and True for the PMF methods); ``converged`` says
        only that the iteration converged, :attr:`validation` whether the model passes its tests.
    noise : :class:`~tuken.ident.NoiseModel` (``method="rivcbj"``: the ARMA noise model) or None.
    nuisance, nuisance_se : the estimated offset [output units], trend [output units/s] and
        initial-state weights ``g0 ..`` (``offset=``, ``initial_state=``), and their standard errors.
    nuisance_response : their part of the record, n(t_k) (None when none was estimated).
    delay_interval : (lo, hi), the 95 % profile-likelihood interval of a searched delay [s]
        (several inputs: one per input; None when the delay was given); :attr:`delay_se` is its
        half-width / 1.96.
    candidates : every structure fitted (for ``structure="search"``), the selected one
        included.  criterion : the selection criterion.  u, y : the record.
    validation : :class:`~tuken.ident.Validation`, the residual tests (whiteness, independence
        from the input, delay at the end of its grid).

    Examples
    --------
    >>> import numpy as np
    >>> from tuken.ident import identify, simulate
    >>> h = 0.05
    >>> u = np.sign(np.sin(0.5 * np.arange(400) * h))
    >>> res = identify(u, simulate([2.0], [1.0, 3.0, 2.0], h, u), h)
    >>> res.structure, np.round(res.theta, 5), res.fit > 99.9
    ((2, 0), array([3., 2., 2.]), True)
    >>> round(float(res.tf.dcgain()), 6)
    1.0
    """

    structure: tuple
    method: str
    den: np.ndarray
    num: np.ndarray
    delay_s: object
    h: float
    lam: float
    P: np.ndarray
    sse: float
    fit: float
    r2: float
    aic: float
    yic: float
    F: float
    iterations: int
    converged: bool
    u: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    criterion: str = DEFAULT_CRITERION
    candidates: tuple = field(default=(), repr=False)
    aicc: float = float("nan")
    bic: float = float("nan")
    validation: object = field(default=None, repr=False)
    noise: object = None
    nuisance: dict = field(default_factory=dict)
    nuisance_se: dict = field(default_factory=dict, repr=False)
    nuisance_response: object = field(default=None, repr=False)
    delay_interval: object = None

    @property
    def model(self):
        """Preset number 1-6 when the structure is one of the dissertation's, else (n, m) (or
        (n, (m_1, .., m_r)) with a numerator order per input)."""
        if np.ndim(self.structure[1]):
            return self.structure
        return structure_of(*self.structure)

    def simulate(self, u=None) -> np.ndarray:
        """Model output for the input ``u`` (default the identification input)."""
        u = self.u if u is None else finite_array(u, "u", ndim=(1, 2))
        return simulate(self.num, self.den, self.h, u, self.delay_s)

    def plot(self, ax=None):
        """Measured output against the simulated model output.  Returns the Figure."""
        import matplotlib.pyplot as plt
        if ax is None:
            fig, ax = plt.subplots(figsize=(7, 3.5))
        else:
            fig = ax.figure
        t = self.h * np.arange(self.y.size)
        ax.plot(t, self.y, ".", ms=3, color="0.5", label="measured")
        ax.plot(t, self.simulate(), lw=1.5, label=f"model {self.structure}, fit {self.fit:.1f} %")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("output")
        ax.set_title(f"identify ({self.method}), delay {np.round(self.delay_s, 4)} s")
        ax.legend(fontsize=8)
        return fig

    def describe(self) -> str:
        f = lambda v: np.array2string(np.asarray(v), precision=5, suppress_small=True)  # noqa: E731
        return (f"{self.structure} by {self.method}: num {f(self.num)}, den {f(self.den)}, "
                f"delay {np.round(self.delay_s, 4)} s, fit {self.fit:.2f} %, YIC {self.yic:.3g}")

    def residuals(self) -> np.ndarray:
        """``y - yhat`` over the record (the estimated offset, trend and free response included in yhat)."""
        r = self.y - self.simulate()
        return r if self.nuisance_response is None else r - self.nuisance_response

    def innovations(self) -> np.ndarray:
        """The residuals whitened by the noise model, ``D/C (y - yhat)`` (without one: the residuals)."""
        r = self.residuals()
        return r if self.noise is None else self.noise.whiten(r)

    @property
    def delay_se(self) -> float:
        """Standard error of a searched delay [s] from its profile-likelihood interval (NaN if none)."""
        if self.delay_interval is None:
            return float("nan") if np.ndim(self.delay_s) == 0 else np.full(np.size(self.delay_s), np.nan)
        iv = np.asarray(self.delay_interval, float)
        se = (iv[..., 1] - iv[..., 0]) / (2 * 1.959963984540054)
        return float(se) if se.ndim == 0 else se

    def summary(self) -> str:
        """The model, its standard errors, the criteria and the residual tests, as text."""
        lines = [self.describe()]
        se = self.se
        names = [f"a{i}" for i in range(1, self.den.size)] + [f"b{i}" for i in range(np.size(self.num))]
        lines.append("  " + ", ".join(f"{k} = {v:.5g} +- {s:.2g}" for k, v, s in zip(names, self.theta, se)))
        if self.delay_interval is not None:
            ivs = np.atleast_2d(np.asarray(self.delay_interval, float))
            ds = np.atleast_1d(np.asarray(self.delay_s, float))
            lines.append("  " + "; ".join(f"delay {d:.4g} s, 95 % profile-likelihood interval [{a:.4g}, {b:.4g}] s"
                                          for d, (a, b) in zip(ds, ivs)))
        if self.noise is not None:
            lines.append(f"  noise {self.noise!r}")
        if self.nuisance:
            lines.append("  " + ", ".join(f"{k} = {v:.5g} +- {self.nuisance_se.get(k, float('nan')):.2g}"
                                          for k, v in self.nuisance.items()))
        lines.append(f"  SSE {self.sse:.4g}, R2 {self.r2:.4f}, AIC {self.aic:.5g}, AICc {self.aicc:.5g}, "
                     f"BIC {self.bic:.5g}, YIC {self.yic:.3g}; selected by {self.criterion!r}; "
                     f"iteration {'converged' if self.converged else 'NOT converged'} ({self.iterations})")
        if self.validation is not None:
            lines.append("  " + self.validation.summary().replace("\n", "\n  "))
        return "\n".join(lines)

    def __repr__(self) -> str:
        v = self.validation
        tag = "" if v is None else (", validation passed" if v.passed else
                                    f", VALIDATION FAILED: {'; '.join(v.notes[:1])}")
        return f"Identification({self.describe()}{tag})"


# ------------------------------------------------------------------ building blocks
def _u_moments(U, h, lam, n, delay):
    """ZOH-exact Poisson moments of every input column delayed by ``delay`` (>= 0)."""
    out = []
    for k in range(U.shape[1]):
        if delay == 0:
            out.append(pmf_moments(U[:, k], h, lam, order=n, hold="zoh"))
        else:
            out.append(np.array([_zoh_response([1.0], np.poly(np.full(j + 1, -lam)), h, delay, U[:, k])
                                 for j in range(n + 1)]))
    return out


def _shift(mom, d):
    if d == 0:
        return mom
    out = np.zeros_like(mom)
    out[:, d:] = mom[:, :-d]
    return out


def _pmf_ls(ymom, umoms, n, m, lam, estimator="ls", rows=None, p0=1e10):
    """The PMF fit (Appendix A regression of every input stacked, any (n, m)).

    ``estimator``: ``"ls"`` batch least squares over the rows ``rows`` (bool mask, default
    all); ``"rud"`` the listing's U-D recursive least squares (forgetting 1, theta(0) = 0,
    P(0) = ``p0`` I) over the rows n+1 .. of ``rows`` (default: to the end), skipping the
    all-zero rows (an exact no-op of the update).  Returns (den, num (r, m+1))."""
    target, Phi0 = siso_regression((n, m), ymom[: n + 1], umoms[0], lam)
    cols = [Phi0]
    for um in umoms[1:]:
        cols.append(siso_regression((n, m), ymom[: n + 1], um, lam)[1][:, n:])
    Phi = np.column_stack(cols)
    if estimator == "ls":
        theta = batch_least_squares(Phi if rows is None else Phi[rows], target if rows is None else target[rows])
    else:
        js = np.arange(n + 1, target.size) if rows is None else np.flatnonzero(rows)
        theta = _kernels.ud_rls_rows(Phi, target, js[js >= n + 1], p0)     # compiled mirror, or None
        if theta is None:
            est = UDRLS(Phi.shape[1], p0=p0)
            for j in js[js >= n + 1]:
                row = Phi[j]
                if target[j] == 0.0 and not row.any():
                    continue
                est.update(row, target[j])
            theta = est.theta
    return np.r_[1.0, theta[:n]], theta[n:].reshape(len(umoms), m + 1)


def _stable(den, num):
    return bool(np.all(np.isfinite(den)) and np.all(np.isfinite(num)) and np.all(np.roots(den).real < 0))


def _sse(num, den, h, U, y, delay, ewin=None):
    """Sum of squared simulation errors over the samples ``ewin`` (default all); inf if unstable."""
    if not _stable(den, num):
        return np.inf
    with np.errstate(all="ignore"):
        r = y - simulate(num, den, h, U, delay)
        if ewin is not None:
            r = r[ewin]
        v = float(r @ r)
    return v if np.isfinite(v) else np.inf


def choose_lam(u, y, h: float, structure=(2, 0), delays=(0.0,), n_grid: int = 12) -> float:
    """Poisson filter pole by the rule of the module docstring (grid ``geomspace(2/T, 1/h,
    n_grid)``, the lam whose PMF least-squares model simulates the record best).

    Parameters
    ----------
    u : array_like, shape (N,) or (N, r)
        Input samples (ZOH).
    y : array_like, shape (N,)
        Output samples, system at rest at the start.
    h : float
        Sampling period [s].
    structure : (n, m) or preset
        Structure of the PMF fit used to judge each lam.
    delays : sequence of float
        Input delays [s] tried at each lam (multiples of h).
    n_grid : int
        Number of lam values of the grid.

    Returns
    -------
    float
        The chosen pole lam [rad/s].

    Examples
    --------
    >>> import numpy as np
    >>> h = 0.01
    >>> u = np.sign(np.sin(2.0 * np.arange(1000) * h))
    >>> y = simulate([400.0], [1.0, 28.0, 400.0], h, u)        # 20 rad/s plant
    >>> 5.0 < choose_lam(u, y, h) < 80.0
    True
    """
    U = np.asarray(u, float).reshape(len(y), -1)
    y = np.asarray(y, float)
    lam, _ = _grid_search(U, y, h, resolve_structure(structure), None, list(delays), n_grid)[:2]
    return float(lam)


def _lam_grid(N, h, n_grid):
    return np.geomspace(2.0 / (N * h), 1.0 / h, n_grid)


@dataclass(frozen=True)
class FitRules:
    """How the core fit (:func:`_fit_structure`) treats a record: the options by which the
    step-test front end (:func:`tuken.ident.identify_step`) differs from :func:`identify`.

    rows, ewin : bool masks of the samples in the PMF/SRIVC equations and in the SSE and
        fit measures (None: all).
    refine : refine a searched delay below the grid step.
    span_pmf, span_srivc : half-width of the refinement interval, in sampling periods.
    xatol_pmf, xatol_srivc : tolerance of the refinement [s] (None: 1e-4 h).
    srivc_iter, search_iter : SRIVC iteration limits of the fit and of each trial delay of
        the refinement (None: ``max_iter`` and ``min(max_iter, 10)``).
    srivc_tol : relative-change tolerance of SRIVC (:func:`tuken.ident.srivc`).
    srivc_if_better : keep an SRIVC iterate only if its SSE is below the PMF start's
        (the step front end) instead of whenever it is a stable model.
    coarse_delays : search a delay grid of more than 40 delays coarse to fine (a grid of
        step ``min(10, len/40)`` samples, then finer grids around the three best points, down
        to one sample) instead of at every delay.
    step : None, or ``(t_step, amplitude)`` when the input is the step
        ``amplitude * 1(t - t_step)``: its Poisson moments and the model responses are then
        computed in closed form at any real delay (:func:`~tuken.ident.step_moments`,
        :func:`~tuken.ident.sampled_step_response`, :func:`~tuken.ident.srivc_step`)
        instead of by ZOH filtering of the sampled input (the same to round-off).
    """

    rows: object = None
    ewin: object = None
    refine: bool = True
    span_pmf: float = 1.0
    span_srivc: float = 2.0
    xatol_pmf: float | None = None
    xatol_srivc: float | None = None
    srivc_iter: int | None = None
    search_iter: int | None = None
    srivc_tol: float = 1e-7
    srivc_if_better: bool = False
    step: tuple | None = None
    coarse_delays: bool = False


#: the rules of :func:`tuken.ident.identify`: a long delay grid is searched coarse to fine
_GENERAL = FitRules(coarse_delays=True)


def _input_moments(U, h, lam, n, delay, step=None):
    """Poisson moments of the (delayed) input: ZOH filtering, or the closed form of a step."""
    if step is None:
        return _u_moments(U, h, lam, n, delay)
    return [step_moments(step[1], step[0] + delay, h * np.arange(U.shape[0]), lam, order=n)]


def _model_sse(num, den, h, U, y, delay, ewin=None, step=None):
    """:func:`_sse`, with the closed-form step response for a step input."""
    if step is None:
        return _sse(num, den, h, U, y, delay, ewin)
    if not _stable(den, num):
        return np.inf
    r = y - sampled_step_response(np.ravel(num), den, h * np.arange(y.size), step[0] + delay, step[1])
    if ewin is not None:
        r = r[ewin]
    return float(r @ r)


def _grid_search(U, y, h, nm, lam, delays, n_grid=12, estimator="ls", rows=None, ewin=None, step=None,
                 coarse=False):
    """Best (lam, delay, den, num, sse, sses) of the PMF fit over the lam and integer-delay
    grids (``sses``: the SSE at every delay of the grid, at the best lam; inf where not tried).

    Two stages (cost): every lam on a coarse delay grid (about 15 delays), then every delay
    at the best lam (``coarse=True`` and more than 40 delays: coarse to fine, see
    :class:`FitRules`)."""
    lams = list(_lam_grid(y.size, h, n_grid)) if lam is None else [lam]
    delays = list(delays)
    if len(lams) > 1 and len(delays) > 20:
        coarse_d = delays[:: int(np.ceil(len(delays) / 15))]
        lm = _grid(U, y, h, nm, lams, coarse_d, estimator, rows, ewin, step)[0]
        lams = [lm]
    if not coarse or len(delays) <= 40:
        return _grid(U, y, h, nm, lams, delays, estimator, rows, ewin, step)
    n = len(delays)
    sses = np.full(n, np.inf)
    done = np.zeros(n, bool)
    best = None
    stride = int(max(1, min(10, n // 40)))
    idx = set(range(0, n, stride)) | {n - 1}
    while True:
        todo = sorted(i for i in idx if not done[i])
        if todo:
            r = _grid(U, y, h, nm, lams, [delays[i] for i in todo], estimator, rows, ewin, step)
            sses[todo] = r[5]
            done[todo] = True
            if best is None or r[4] < best[4]:
                best = r
        if stride == 1:
            break
        top = np.argsort(sses)[:3]
        new = max(1, stride // 4)
        idx = {j for i in top for j in range(max(0, i - stride), min(n, i + stride + 1), new)}
        stride = new
    return best[:5] + (sses,)


def _grid(U, y, h, nm, lams, delays, estimator, rows=None, ewin=None, step=None):
    n, m = nm
    best = (lams[0], delays[0], None, None, np.inf, np.full(len(delays), np.inf))
    for lm in lams:
        ymom = pmf_moments(y, h, lm, order=n, hold="foh" if estimator == "ls" else "zoh")
        um0 = _u_moments(U, h, lm, n, 0.0) if step is None else None
        sses = np.full(len(delays), np.inf)
        for i, dl in enumerate(delays):
            d = int(round(dl / h))
            umoms = [_shift(um, d) for um in um0] if step is None else _input_moments(U, h, lm, n, d * h, step)
            with np.errstate(all="ignore"):
                try:
                    den, num = _pmf_ls(ymom, umoms, n, m, lm, estimator, rows)
                except (np.linalg.LinAlgError, ValueError):
                    continue
            s = sses[i] = _model_sse(num, den, h, U, y, d * h, ewin, step)
            if s < best[4]:
                best = (lm, d * h, den, num, s, sses)
    return best


def _sensitivity_P(num, den, h, U, y, delay, sse, ewin=None):
    """sigma^2 (Psi^T Psi)^-1 over the samples ``ewin``, Psi = d yhat / d theta by finite
    differences (the output-error information matrix), sigma^2 = SSE / (N - p)."""
    theta = np.r_[den[1:], np.ravel(num)]
    n = den.size - 1
    shape = np.shape(num)
    sel = slice(None) if ewin is None else ewin
    base = simulate(num, den, h, U, delay)[sel]
    psi = np.empty((base.size, theta.size))
    for i in range(theta.size):
        d = 1e-6 * max(abs(theta[i]), 1e-3)
        th = theta.copy()
        th[i] += d
        psi[:, i] = (simulate(th[n:].reshape(shape), np.r_[1.0, th[:n]], h, U, delay)[sel] - base) / d
    try:
        return sse / max(base.size - theta.size, 1) * np.linalg.inv(psi.T @ psi)
    except np.linalg.LinAlgError:
        return np.full((theta.size, theta.size), np.nan)


def _info_criteria(N, sse, p):
    """(AICc, BIC) of a model with ``p`` parameters and SSE ``sse`` over N samples:
    AICc = AIC + 2 p (p + 1) / (N - p - 1), BIC = N ln(SSE/N) + p ln N."""
    ll = N * np.log(max(sse, 1e-300) / N)
    aicc = ll + 2 * p + 2 * p * (p + 1) / max(N - p - 1, 1)
    return float(aicc), float(ll + p * np.log(N))


def _measures(y, sse, theta, P, n_delay, ewin=None):
    """(fit %, r2, AIC, YIC, F) of a model with SSE ``sse`` over the samples ``ewin`` of y."""
    if ewin is not None:
        y = y[ewin]
    N = y.size
    # the fixed zeros of a per-input numerator order (zero, with zero variance) are no parameters
    fixed = (theta == 0) & (np.diag(P) == 0)
    if fixed.any():
        theta, P = theta[~fixed], P[np.ix_(~fixed, ~fixed)]
    p = theta.size + n_delay
    yc = y - np.mean(y)
    syy = float(yc @ yc)
    fit = 100.0 * (1.0 - np.sqrt(sse / syy)) if syy > 0 else float("nan")
    r2 = 1.0 - sse / syy if syy > 0 else float("nan")
    aic = N * np.log(max(sse, 1e-300) / N) + 2 * p
    s2 = sse / N
    with np.errstate(all="ignore"):
        yic = float(np.log(s2 / (syy / N)) + np.log(np.mean(np.abs(np.diag(P)) / theta ** 2)))
        s0 = float(y @ y)
        if s0 <= 0 or not np.isfinite(sse):
            F = 0.0
        elif sse <= 1e-20 * s0:
            F = np.inf
        else:
            F = float(((s0 - sse) / p) / (sse / max(N - p, 1)))
    return float(fit), float(r2), float(aic), yic, F


def _result(U, y, h, nm, method, den, num, delay, sse, lam, its, conv, P=None, n_delay=0, ewin=None):
    """The result fields of one fitted structure: model, covariance (``P``: SRIVC's, else the
    output-error one) and fit measures, all over the samples ``ewin``."""
    if P is None:
        P = _sensitivity_P(num, den, h, U, y, delay, sse, ewin)
    num = np.atleast_2d(num)
    theta = np.r_[den[1:], np.ravel(num)]
    fit, r2, aic, yic, F = _measures(y, sse, theta, P, n_delay, ewin)
    n_win = y.size if ewin is None else int(np.sum(ewin))
    aicc, bic = _info_criteria(n_win, sse, theta.size + n_delay)
    return dict(aicc=aicc, bic=bic, structure=nm, method=method, den=np.asarray(den, float),
                num=np.asarray(num[0] if U.shape[1] == 1 else num, float), delay_s=delay, h=h, lam=float(lam),
                P=P, sse=float(sse), fit=fit, r2=r2, aic=aic, yic=yic, F=F, iterations=int(its),
                converged=bool(conv))
