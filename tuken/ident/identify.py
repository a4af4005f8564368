"""General continuous-time identification from a sampled input-output record.

:func:`identify` is the toolkit entry point: any input (steps, PRBS, multisine, closed-loop
data), one or several inputs (MISO, common denominator), any structure ``(n, m)`` or a
search over orders, a fixed or searched input delay, and three estimators:

``"srivc"`` (default)
    simplified refined instrumental variables (:func:`tuken.ident.srivc`), started from the
    PMF least-squares estimate below.
``"pmf"``
    Poisson-moment-functional least squares: exact ZOH Poisson filters for the input,
    first-order-hold filters for the output, batch least squares (Appendix A regressions,
    any order).
``"pmf-1991"``
    the dissertation's estimator: ZOH Poisson filters on both signals and the U-D
    recursive least squares of the listing (``rud``, P(0) = 1e10 I), lam = 1 unless given.

Assumptions (stated, not checked): the input is held constant between samples (ZOH, as a
digital actuator command is); the system starts at rest, so subtract the operating point
from ``u`` and ``y`` first (``y[0]`` and ``u[0]`` of a step test are usually that point).

Poisson filter pole (``lam=None``)
    The PMF estimate depends on the filter 1/(s + lam): a pole far below the plant's
    bandwidth makes the moments of the high derivatives nearly collinear, one far above
    passes the noise.  With ``lam=None`` the pole is chosen from the data by this rule:
    fit the PMF least-squares model for each lam of the geometric grid
    ``geomspace(2/T, 1/h, 12)`` (T = N h the record length; the grid spans the
    frequencies the record can resolve), at every delay of the delay grid, and keep the
    lam whose model, simulated from the input, fits the record best (smallest SSE of the
    simulated output).  SRIVC then iterates from that model; its result does not depend
    on lam once it converges, the rule only gives it a start inside its region of
    convergence.  ``tests/test_ident_identify.py`` shows the rule on plants from 0.5 to
    50 rad/s.

Delay (``delay_s="search"``)
    The grid 0, h, ..., ``max_delay_s`` (default a quarter of the record) for the PMF
    start, then the delay is refined below the grid step by a bounded scalar search of
    the output error of the SRIVC (or PMF) fit within two grid steps of the best.

Order selection (``structure="search"``)
    Every ``(n, m)`` with 1 <= n <= ``max_order``, 0 <= m < n is fitted; the selected one
    minimises ``criterion``: ``"yic"`` (default; the Young information criterion of CONTSID,
    which penalises badly defined parameters and so refuses over-parameterised models),
    ``"aic"`` or ``"sse"`` (the listing's choice, which prefers the largest model).

Data without information: a constant input, or an output the best model does not explain
(F test of its fit against "no response", F < 10), raise
:class:`~tuken.ident.NoInformationError` (a ``ValueError``) instead of returning a model.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from ._checks import NoInformationError, finite_array, positive
from .discretize import sampled_step_response
from .models import resolve_structure, siso_regression, structure_of
from .pmf import pmf_moments, step_moments
from .rls import UDRLS, batch_least_squares
from .srivc import ModelView, _zoh_response, simulate, srivc, srivc_step

__all__ = ["Identification", "identify", "choose_lam", "CRITERIA", "IDENTIFY_METHODS", "MIN_F"]

CRITERIA = ("yic", "aic", "sse")
IDENTIFY_METHODS = ("srivc", "pmf", "pmf-1991")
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
    aic, yic : information criteria.  F : F statistic of the fit against "no response".
    iterations, converged : of SRIVC (0 and True for the PMF methods).
    candidates : every structure fitted (for ``structure="search"``), the selected one
        included.  criterion : the selection criterion.  u, y : the record.

    Examples
    --------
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
    criterion: str = "yic"
    candidates: tuple = field(default=(), repr=False)

    @property
    def model(self):
        """Preset number 1-6 when the structure is one of the dissertation's, else (n, m)."""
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

    def __repr__(self) -> str:
        return f"Identification({self.describe()})"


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
        est = UDRLS(Phi.shape[1], p0=p0)
        js = np.arange(n + 1, target.size) if rows is None else np.flatnonzero(rows)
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


_GENERAL = FitRules()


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


def _grid_search(U, y, h, nm, lam, delays, n_grid=12, estimator="ls", rows=None, ewin=None, step=None):
    """Best (lam, delay, den, num, sse, sses) of the PMF fit over the lam and integer-delay
    grids (``sses``: the SSE at every delay of the grid, at the best lam).

    Two stages (cost): every lam on a coarse delay grid (about 15 delays), then every delay
    at the best lam."""
    lams = list(_lam_grid(y.size, h, n_grid)) if lam is None else [lam]
    delays = list(delays)
    if len(lams) > 1 and len(delays) > 20:
        coarse = delays[:: int(np.ceil(len(delays) / 15))]
        lm = _grid(U, y, h, nm, lams, coarse, estimator, rows, ewin, step)[0]
        return _grid(U, y, h, nm, [lm], delays, estimator, rows, ewin, step)
    return _grid(U, y, h, nm, lams, delays, estimator, rows, ewin, step)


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


def _measures(y, sse, theta, P, n_delay, ewin=None):
    """(fit %, r2, AIC, YIC, F) of a model with SSE ``sse`` over the samples ``ewin`` of y."""
    if ewin is not None:
        y = y[ewin]
    N = y.size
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
    return dict(structure=nm, method=method, den=np.asarray(den, float),
                num=np.asarray(num[0] if U.shape[1] == 1 else num, float), delay_s=delay, h=h, lam=float(lam),
                P=P, sse=float(sse), fit=fit, r2=r2, aic=aic, yic=yic, F=F, iterations=int(its),
                converged=bool(conv))


def _fit_structure(U, y, h, nm, method, delay_mode, delays, lam, max_iter, rules=_GENERAL):
    """The one fit of a structure ``nm`` to a record, for :func:`identify` and
    :func:`~tuken.ident.identify_step`: PMF start over the lam/delay grids, SRIVC (or the
    PMF delay refinement), covariance and fit measures.  ``rules``: :class:`FitRules`.
    Returns the :class:`Identification` fields plus ``sse_grid`` (SSE of the PMF start at
    every grid delay), or None when no delay of the grid gives a stable model."""
    n, m = nm
    r_in = U.shape[1]
    rows, ewin, step = rules.rows, rules.ewin, rules.step
    if delay_mode == "fixed":
        grid = [float(np.ravel(delays)[0])] if r_in == 1 else [0.0]
    else:
        grid = list(delays)
    estimator = "rud" if method == "pmf-1991" else "ls"
    hold = "foh" if estimator == "ls" else "zoh"
    lam_used, d0, den, num, sse, sse_grid = _grid_search(U, y, h, nm, lam, grid if delay_mode == "search" else [0.0],
                                                         estimator=estimator, rows=rows, ewin=ewin, step=step)
    if delay_mode == "fixed":
        # exact (fractional / per-input) delays: PMF fit at the given delay(s)
        dl = np.broadcast_to(np.asarray(delays, float), (r_in,))
        ymom = pmf_moments(y, h, lam_used, order=n, hold=hold)
        umoms = [_input_moments(U[:, [k]], h, lam_used, n, float(dl[k]), step)[0] for k in range(r_in)]
        with np.errstate(all="ignore"):
            den, num = _pmf_ls(ymom, umoms, n, m, lam_used, estimator, rows)
        delay = dl.copy() if r_in > 1 else float(dl[0])
        sse = sse_grid = _model_sse(num, den, h, U, y, delay, ewin, step)
    else:
        delay = d0
    if den is None:
        return None
    search = delay_mode == "search" and rules.refine
    its, conv, P = 0, True, None
    if method == "srivc":
        n_fit = max_iter if rules.srivc_iter is None else rules.srivc_iter
        n_search = min(max_iter, 10) if rules.search_iter is None else rules.search_iter

        def run(dl, start, iters):
            if step is not None:
                return srivc_step(y, step[1], step[0] + dl, nm, h, start[0], start[1][0], window=rows,
                                  err_window=ewin, max_iter=iters, tol=rules.srivc_tol)
            return srivc(U if r_in > 1 else U[:, 0], y, nm, h, start[0], start[1] if r_in > 1 else start[1][0],
                         dl, rows, ewin, max_iter=iters, tol=rules.srivc_tol)

        def better(r, ref, strict):
            return r.valid and (not rules.srivc_if_better or (r.sse < ref if strict else r.sse <= ref))

        start = (den, num)
        if not np.all(np.isfinite(den)) or not np.all(np.isfinite(num)):
            return None
        res = run(delay, start, n_fit)
        if better(res, sse, True):
            den, num, sse, its, conv = res.den, np.atleast_2d(res.num), res.sse, res.iterations, res.converged
            P = res.P
            start = (den, num)
        elif not np.isfinite(sse):
            return None
        if search:
            span = rules.span_srivc * h
            lo, hi = max(0.0, delay - span), min(grid[-1], delay + span)

            def obj(dl):
                r = run(dl, start, n_search)
                return r.sse if r.valid else 1e300
            xatol = 1e-4 * h if rules.xatol_srivc is None else rules.xatol_srivc
            opt = scipy.optimize.minimize_scalar(obj, bounds=(lo, hi), method="bounded", options={"xatol": xatol})
            r = run(float(opt.x), start, n_fit)
            if r.valid and (r.sse < sse if rules.srivc_if_better else r.sse <= sse):
                den, num, sse, delay = r.den, np.atleast_2d(r.num), r.sse, float(opt.x)
                its, conv, P = r.iterations, r.converged, r.P
    else:
        if not np.isfinite(sse):
            return None
        if search and method == "pmf":
            ymom = pmf_moments(y, h, lam_used, order=n, hold="foh")

            def fit_at(dl):
                with np.errstate(all="ignore"):
                    dn, nm_ = _pmf_ls(ymom, _input_moments(U, h, lam_used, n, dl, step), n, m, lam_used, "ls", rows)
                return dn, nm_, _model_sse(nm_, dn, h, U, y, dl, ewin, step)
            span = rules.span_pmf * h
            lo, hi = max(0.0, delay - span), min(grid[-1], delay + span)
            xatol = 1e-4 * h if rules.xatol_pmf is None else rules.xatol_pmf
            opt = scipy.optimize.minimize_scalar(lambda dl: min(fit_at(dl)[2], 1e300), bounds=(lo, hi),
                                                 method="bounded", options={"xatol": xatol})
            d2 = float(opt.x)
            dn2, nm2, s2 = fit_at(d2)
            if s2 < sse:
                den, num, sse, delay = dn2, nm2, s2, d2
    out = _result(U, y, h, nm, method, den, num, delay, sse, lam_used, its, conv, P,
                  1 if delay_mode == "search" else 0, ewin)
    out["sse_grid"] = np.atleast_1d(np.asarray(sse_grid, float))
    return out


def identify(u, y, h: float, structure=(2, 0), method: str = "srivc", delay_s=None, lam=None,
             criterion: str = "yic", *, max_order: int = 3, max_delay_s: float | None = None,
             max_iter: int = 30, progress: bool = False) -> Identification:
    """Identify a continuous-time model ``num(s)/den(s) e^{-delay_s s}`` from samples.

    Parameters
    ----------
    u : array, shape (N,) or (N, r)
        Input samples (held by a ZOH), r inputs for a MISO model with common denominator.
    y : array, shape (N,)
        Output samples at the same instants, system at rest at the start.
    h : float
        Sampling period [s].
    structure : (n, m), preset 1-6, or "search"
        Denominator order n, numerator order m < n; ``"search"``: every (n, m) with
        n <= ``max_order``, selected by ``criterion``.
    method : "srivc" (default), "pmf" or "pmf-1991"
        Estimator (module docstring).
    delay_s : None, float, array or "search"
        None: no delay; a number (or one per input): that delay [s], any real value;
        ``"search"`` (single input): delay grid 0..``max_delay_s`` and refinement.
    lam : float or None
        Poisson filter pole [rad/s]; None: chosen from the data (module docstring).
    criterion : "yic" (default), "aic" or "sse"
        Selection among structures.
    max_order, max_delay_s : int, float
        Search ranges (``max_delay_s`` default: a quarter of the record).
    max_iter : int
        SRIVC iteration limit.
    progress : bool
        tqdm bar over the structures.

    Returns
    -------
    Identification
        ``.tf`` (control.TransferFunction, ``.tf.delay_s``), ``.tf_pade()``, ``.P``,
        ``.se``, ``.fit``, ``.yic``, ``.plot()``, ``.candidates``.

    Raises
    ------
    ValueError
        Bad argument (NaN/inf, shapes, ranges), naming it.
    NoInformationError
        Constant input, or an output no model explains (F < :data:`MIN_F`).

    Examples
    --------
    >>> import numpy as np
    >>> from tuken.ident import identify, simulate
    >>> h = 0.05
    >>> u = np.sign(np.sin(0.5 * np.arange(600) * h))            # square wave
    >>> y = simulate([2.0], [1.0, 3.0, 2.0], h, u, 0.3)          # 2/((s+1)(s+2)) e^{-0.3 s}
    >>> res = identify(u, y, h, structure=(2, 0), delay_s="search")
    >>> np.round(res.theta, 5), round(res.delay_s, 4)
    (array([3., 2., 2.]), 0.3)
    >>> res.tf.delay_s == res.delay_s
    True
    """
    if method not in IDENTIFY_METHODS:
        raise ValueError(f"method must be one of {IDENTIFY_METHODS}, got {method!r}")
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {CRITERIA}, got {criterion!r}")
    h = positive(h, "h")
    y = finite_array(y, "y", ndim=1, min_size=20)
    u = finite_array(u, "u", ndim=(1, 2))
    if u.shape[0] != y.size:
        raise ValueError(f"u and y must have the same number of samples, got {u.shape[0]} and {y.size}")
    U = u[:, None] if u.ndim == 1 else u
    for k in range(U.shape[1]):
        if np.ptp(U[:, k]) == 0:
            raise NoInformationError(f"u{'' if U.shape[1] == 1 else f'[:, {k}]'} is constant over the record: "
                                     "no excitation, nothing can be identified")
    if lam is not None:
        lam = positive(lam, "lam")
    elif method == "pmf-1991":
        lam = 1.0                                 # the listing fixes lam = 1
    if int(max_order) != max_order or not 1 <= max_order <= 10:
        raise ValueError(f"max_order must be an integer in 1..10, got {max_order!r}")
    if isinstance(structure, str):
        if structure != "search":
            raise ValueError(f"structure must be (n, m), a preset 1-6 or 'search', got {structure!r}")
        structures = [(n, m) for n in range(1, int(max_order) + 1) for m in range(n)]
    else:
        structures = [resolve_structure(structure)]
    T = y.size * h
    if isinstance(delay_s, str):
        if delay_s != "search":
            raise ValueError(f"delay_s must be None, a number or 'search', got {delay_s!r}")
        if U.shape[1] > 1:
            raise ValueError("delay_s='search' is for single-input records; give one delay per input")
        dmax = 0.25 * T if max_delay_s is None else positive(max_delay_s, "max_delay_s")
        if dmax >= T - 10 * h:
            raise ValueError(f"max_delay_s = {dmax} s leaves less than 10 samples of a {T} s record")
        mode, delays = "search", list(h * np.arange(0, int(np.floor(dmax / h + 1e-9)) + 1))
    else:
        dl = np.zeros(U.shape[1]) if delay_s is None else finite_array(delay_s, "delay_s")
        if dl.size not in (1, U.shape[1]) or np.any(dl < 0):
            raise ValueError(f"delay_s must be >= 0, one value or one per input, got {delay_s!r}")
        mode, delays = "fixed", np.broadcast_to(dl.ravel(), (U.shape[1],)).copy()
    it = structures
    if progress:
        from tqdm.auto import tqdm
        it = tqdm(structures, desc=f"identify ({method})")
    fits = []
    for nm in it:
        if nm[0] + U.shape[1] * (nm[1] + 1) >= y.size // 4:
            continue
        r = _fit_structure(U, y, h, nm, method, mode, delays, lam, max_iter)
        if r is not None:
            r.pop("sse_grid")
            fits.append(Identification(u=u, y=y, criterion=criterion, **r))
    if not fits:
        raise NoInformationError("no structure gave a stable model of the record")
    key = {"yic": lambda c: c.yic, "aic": lambda c: c.aic, "sse": lambda c: c.sse}[criterion]
    ok = [c for c in fits if np.isfinite(key(c))] or fits
    best = min(ok, key=key)
    if not best.F >= MIN_F:
        raise NoInformationError(f"y is not explained by the input: the best model {best.structure} "
                                 f"has F = {best.F:.3g} < {MIN_F:g} (fit {best.fit:.1f} %); no model identified "
                                 "(pure noise, or a set-up that cannot fit the record, e.g. a fixed lam far "
                                 "from the plant's bandwidth)")
    object.__setattr__(best, "candidates", tuple(fits))
    return best
