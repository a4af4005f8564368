"""General continuous-time identification from a sampled input-output record.

:func:`identify` is the toolkit entry point: any input (steps, PRBS, multisine, closed-loop
data), one or several inputs (MISO, common denominator), any structure ``(n, m)`` or a
search over orders, a fixed or searched input delay, and three estimators:

``"srivc"`` (default)
    simplified refined instrumental variables (:func:`tuken.ident.srivc`), started from the
    PMF least-squares estimate below.
``"rivcbj"``
    refined instrumental variables with a Box-Jenkins noise model (:func:`tuken.ident.rivc`):
    the continuous plant and a discrete ARMA model of the noise (orders ``noise=(p, q)``, or
    chosen by BIC), whose prefilter whitens the equation error, so that the standard errors
    hold under coloured noise (SRIVC's assume white noise).  A searched delay is chosen by the
    innovations' SSE, scanned over the delay grid (at most 40 delays, a few warm-started
    iterations each) and then refined.  Its criteria (AIC, AICc, BIC) are those of the
    innovations, with the noise parameters counted; so are those of the offset and
    initial-state options, with their parameters counted (``criterion="sse"`` keeps the output
    error's SSE).
``"pmf"``
    Poisson-moment-functional least squares: exact ZOH Poisson filters for the input,
    first-order-hold filters for the output, batch least squares (Appendix A regressions,
    any order).
``"pmf-1991"``
    the dissertation's estimator: ZOH Poisson filters on both signals and the U-D
    recursive least squares of the listing (``rud``, P(0) = 1e10 I), lam = 1 unless given.

Assumptions: the input is held constant between samples (ZOH, as a
digital actuator command is); the system starts at rest, so subtract the operating point
from ``u`` and ``y`` first (``y[0]`` and ``u[0]`` of a step test are usually that point), or
let ``identify`` estimate what is left: ``offset="constant"`` (or ``"trend"``) a constant output
offset (and a linear drift), ``initial_state=True`` the free response of an initial state
(``"srivc"`` and ``"rivcbj"``; :mod:`tuken.ident.rivc` shows how they enter the IV equation).
The initial state is that of the rational part: an input history still inside the delay at
t = 0 (a delayed plant that was not at rest) is not modelled.
Without them, the residual tests check that nothing of the kind is left (below).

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

Delay uncertainty
    A searched delay carries ``.delay_interval``, its 95 % profile-likelihood interval: the
    delays d at which N ln(SSE(d)/SSE(d_hat)) <= 3.84 (chi^2(1)), the model re-fitted at every d,
    SSE that of the innovations for ``"rivcbj"`` (:func:`delay_interval`); for SRIVC and PMF it
    is the Gaussian likelihood of white output errors, so it is as trustworthy as their
    residuals are white.  Its half-width over
    1.96 is ``.delay_se``.  With several inputs, one delay per input is searched by coordinate
    descent, each with its interval.

Order selection (``structure="search"``)
    Every ``(n, m)`` with 1 <= n <= ``max_order``, 0 <= m < n is fitted; the selected one
    minimises ``criterion`` (N samples, p parameters, the delay counted when it is searched):

    ``"bic"`` (default)
        BIC = N ln(SSE/N) + p ln N (Schwarz): consistent, i.e. it finds the true structure with
        probability tending to one as N grows, and it gives the higher orders their due.  On
        PRBS records of 1000 samples at 15 dB it picks (1,0), (2,1), (3,1) and (4,2) in all of
        the seeds of ``tests/test_ident_structure.py`` (``benchmarks/ident_toolkit_mc.py``
        prints the full tables).
    ``"aicc"``, ``"aic"``
        AIC = N ln(SSE/N) + 2 p and its small-sample correction AICc = AIC + 2 p (p+1)/(N-p-1):
        they overfit a structure in about one record in ten.
    ``"yic"``
        the Young information criterion of CONTSID, ln(SSE/N / var y) + ln(mean_i P_ii/theta_i^2),
        which penalises badly defined parameters; on its own it refuses the true model of a
        higher-order plant (CONTSID reads it together with the fit R2_T): it underfits (3,1) and
        (4,2) in every seed above.
    ``"sse"``
        the listing's least SSE (which prefers the largest model): what
        :func:`~tuken.ident.identify_step`, and so the dissertation's reproductions, use.

    The default was ``"yic"`` before (see ``CHANGELOG.md``).

Validation
    Every result carries ``.validation`` (:mod:`tuken.ident.validation`): residual whiteness
    (Ljung-Box; for ``"rivcbj"`` of the innovations), independence from the input (prewhitened
    cross-correlation), an offset or a start away from rest that the model does not explain,
    and whether a searched delay sits at the end of its grid.  A model that fails says so in
    its repr and ``.summary()`` and raises an
    :class:`~tuken.ident.IdentificationWarning` (``warn=False`` silences it).  ``converged``
    says only that the SRIVC iteration converged.

Data without information: a constant input, or an output the best model does not explain
(F test of its fit against "no response", F < 10), raise
:class:`~tuken.ident.NoInformationError` (a ``ValueError``) instead of returning a model.
"""
from __future__ import annotations

import warnings

import numpy as np
import scipy.optimize

from ._checks import NoInformationError, finite_array, positive
from ._fit import (  # noqa: F401  (CRITERIA, IDENTIFY_METHODS, MIN_F, Identification, choose_lam re-exported)
    _GENERAL,
    CRITERIA,
    DEFAULT_CRITERION,
    IDENTIFY_METHODS,
    MIN_F,
    FitRules,
    Identification,
    _grid_search,
    _info_criteria,
    _input_moments,
    _model_sse,
    _pmf_ls,
    _result,
    _shift,
    choose_lam,
)
from .pmf import pmf_moments
from .rivc import OFFSETS, nuisance_basis, resolve_orders, rivc
from .srivc import srivc, srivc_step
from .validation import IdentificationWarning, validate

__all__ = ["Identification", "identify", "choose_lam", "CRITERIA", "DEFAULT_CRITERION", "IDENTIFY_METHODS", "MIN_F"]


def _fit_structure(U, y, h, nm, method, delay_mode, delays, lam, max_iter, rules=_GENERAL, opts=None):
    """The one fit of a structure ``nm`` to a record, for :func:`identify` and
    :func:`~tuken.ident.identify_step`: PMF start over the lam/delay grids, SRIVC or RIVC (or
    the PMF delay refinement), covariance and fit measures.  ``rules``: :class:`FitRules`;
    ``opts``: ``noise``, ``offset``, ``initial_state`` and ``y_start`` (the output the PMF start
    is fitted to) of :func:`identify`.  Returns the :class:`Identification` fields plus
    ``sse_grid`` (SSE of the PMF start at every grid delay) and ``profile`` (the objective
    of a re-fit at a given delay, or None), or None when no delay of the grid gives a stable
    model."""
    r_in = U.shape[1]
    n, ms = resolve_orders(nm, r_in)
    m = max(ms)
    per_input = len(set(ms)) > 1          # MISO with a numerator order per input: RIVC fits it
    rows, ewin, step = rules.rows, rules.ewin, rules.step
    opts = opts or {}
    nuis = bool(opts.get("offset") or opts.get("initial_state")) or per_input
    y_pmf = opts.get("y_start", y)
    if delay_mode == "fixed":
        grid = [float(np.ravel(delays)[0])] if r_in == 1 else [0.0]
    else:
        grid = list(delays)
    estimator = "rud" if method == "pmf-1991" else "ls"
    hold = "foh" if estimator == "ls" else "zoh"
    lam_used, d0, den, num, sse, sse_grid = _grid_search(U, y_pmf, h, (n, m), lam, grid if delay_mode == "search" else [0.0],
                                                         estimator=estimator, rows=rows, ewin=ewin, step=step,
                                                         coarse=rules.coarse_delays)
    if delay_mode == "fixed":
        # exact (fractional / per-input) delays: PMF fit at the given delay(s)
        dl = np.broadcast_to(np.asarray(delays, float), (r_in,))
        ymom = pmf_moments(y_pmf, h, lam_used, order=n, hold=hold)
        umoms = [_input_moments(U[:, [k]], h, lam_used, n, float(dl[k]), step)[0] for k in range(r_in)]
        with np.errstate(all="ignore"):
            den, num = _pmf_ls(ymom, umoms, n, m, lam_used, estimator, rows)
        delay = dl.copy() if r_in > 1 else float(dl[0])
        sse = sse_grid = _model_sse(num, den, h, U, y_pmf, delay, ewin, step)
    else:
        delay = d0
    if den is None:
        return None
    search = delay_mode == "search" and rules.refine
    its, conv, P = 0, True, None
    extra, profile = {}, None
    if method in ("srivc", "rivcbj"):
        n_fit = max_iter if rules.srivc_iter is None else rules.srivc_iter
        n_search = min(max_iter, 10) if rules.search_iter is None else rules.search_iter
        fixed_noise = [opts.get("noise", "auto")]

        def run(dl, start, iters):
            if method == "rivcbj" or nuis:
                return rivc(U if r_in > 1 else U[:, 0], y, (n, ms) if per_input else nm, h, start[0],
                        start[1] if r_in > 1 else start[1][0],
                            dl, noise=fixed_noise[0] if method == "rivcbj" else None, offset=opts.get("offset"),
                            initial_state=bool(opts.get("initial_state")), window=rows, err_window=ewin,
                            max_iter=iters, tol=rules.srivc_tol, nuisance0=start[2] if len(start) > 2 else None,
                            warmup=len(start) < 3)          # a start from a converged fit needs no SRIVC warm-up
            if step is not None:
                return srivc_step(y, step[1], step[0] + dl, nm, h, start[0], start[1][0], window=rows,
                                  err_window=ewin, max_iter=iters, tol=rules.srivc_tol)
            return srivc(U if r_in > 1 else U[:, 0], y, nm, h, start[0], start[1] if r_in > 1 else start[1][0],
                         dl, rows, ewin, max_iter=iters, tol=rules.srivc_tol)

        def better(r, ref, strict):
            return r.valid and (not rules.srivc_if_better or (r.sse < ref if strict else r.sse <= ref))

        def score(r):
            """The delay search's objective: the innovations' SSE (RIVC), else the output error's."""
            return getattr(r, "objective", r.sse) if r.valid else 1e300

        def keep(r):
            if not (method == "rivcbj" or nuis):
                return
            extra.update(noise=getattr(r, "noise", None), nuisance=getattr(r, "nuisance", {}),
                         nuisance_se=getattr(r, "nuisance_se", {}), nuisance_response=getattr(r, "nuisance_response", None),
                         objective=score(r))
            if getattr(r, "noise", None) is not None:
                fixed_noise[0] = r.noise.order        # the delay refinement keeps the selected noise orders

        start = (den, num)
        if not np.all(np.isfinite(den)) or not np.all(np.isfinite(num)):
            return None
        res = run(delay, start, n_fit)
        if better(res, sse, True):
            den, num, sse, its, conv = res.den, np.atleast_2d(res.num), res.sse, res.iterations, res.converged
            P = res.P
            keep(res)
            start = (den, num, extra.get("nuisance"))
        elif not np.isfinite(sse) or method == "rivcbj" or nuis:
            # no RIVC fit to keep: the PMF start has no noise model, offset or initial state, and
            # its criteria would not compare with those of the structures that have them
            return None
        cur = extra.get("objective", sse)
        if search and method == "rivcbj" and len(grid) > 1:
            # the PMF grid ranks the delays by a white-noise criterion, which coloured noise can
            # mislead: the noise model's own objective is scanned over the grid (at most 40 delays,
            # warm-started, a few iterations each) and the refinement starts from its best delay
            stride = int(np.ceil(len(grid) / 40))
            scan = [(score(run(dl, start, 3)), dl) for dl in grid[::stride]]
            best_scan = min(scan)
            if best_scan[0] < cur and best_scan[1] != delay:
                r = run(best_scan[1], start, n_fit)
                if r.valid and score(r) < cur:
                    den, num, sse, delay = r.den, np.atleast_2d(r.num), r.sse, float(best_scan[1])
                    its, conv, P = r.iterations, r.converged, r.P
                    keep(r)
                    start = (den, num, extra.get("nuisance"))
                    cur = score(r)
        if search:
            span = rules.span_srivc * h
            lo, hi = max(0.0, delay - span), min(grid[-1], delay + span)
            # RIVC-BJ: each trial warm-started for a few iterations, to a thousandth of a sample
            # (its interval is a sizeable fraction of a sample wide)
            n_trial = min(n_search, 5) if method == "rivcbj" else n_search

            def obj(dl):
                return score(run(dl, start, n_trial))
            xatol = (1e-3 if method == "rivcbj" else 1e-4) * h if rules.xatol_srivc is None else rules.xatol_srivc
            opt = scipy.optimize.minimize_scalar(obj, bounds=(lo, hi), method="bounded", options={"xatol": xatol})
            r = run(float(opt.x), start, n_fit)
            if r.valid and (score(r) < cur if rules.srivc_if_better else score(r) <= cur):
                den, num, sse, delay = r.den, np.atleast_2d(r.num), r.sse, float(opt.x)
                its, conv, P = r.iterations, r.converged, r.P
                keep(r)
            if not rules.srivc_if_better and r_in == 1:
                final = (den, num, extra.get("nuisance"))

                def profile(dl):
                    # warm-started from the final model: a few iterations re-converge at a nearby delay
                    return score(run(float(dl), final, min(n_search, 5)))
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
            if not rules.srivc_if_better and step is None:
                def profile(dl):
                    return min(fit_at(float(dl))[2], 1e300)
    out = _result(U, y, h, nm, method, den, num, delay, sse, lam_used, its, conv, P,
                  1 if delay_mode == "search" else 0, ewin)
    if extra:
        # criteria of the whole model: the innovations (RIVC) and every estimated parameter
        n_win = y.size if ewin is None else int(np.sum(ewin))
        nz = extra["noise"]
        p_all = (n + sum(mk + 1 for mk in ms) + (1 if delay_mode == "search" else 0) + len(extra["nuisance"])
                 + (sum(nz.order) if nz is not None else 0))
        crit = extra.pop("objective")
        out["aicc"], out["bic"] = _info_criteria(n_win, crit, p_all)
        out["aic"] = float(n_win * np.log(max(crit, 1e-300) / n_win) + 2 * p_all)
        out["n_params"] = p_all
        out.update(extra)
        out["objective"] = crit
    else:
        out["objective"] = out["sse"]
        out["n_params"] = n + r_in * (m + 1) + (1 if delay_mode == "search" else 0)
    out["sse_grid"] = np.atleast_1d(np.asarray(sse_grid, float))
    out["profile"] = profile
    return out


def _fit_miso_search(U, y, h, nm, method, delays, lam, max_iter, opts):
    """:func:`_fit_structure` for several inputs with one searched delay each.

    The PMF least squares (the model of the largest numerator order) over the integer delay grid
    by coordinate descent, input after input, until a sweep moves no delay (at most three
    sweeps); then, for SRIVC and RIVC, each delay refined below the grid step by a bounded search
    of the fit's objective within two steps (one sweep), and its 95 % profile-likelihood interval
    with the other delays held.  The delays count as parameters of the criteria."""
    r_in = U.shape[1]
    n, ms = resolve_orders(nm, r_in)
    m = max(ms)
    y_pmf = opts.get("y_start", y)
    estimator = "rud" if method == "pmf-1991" else "ls"
    lam_used = _grid_search(U, y_pmf, h, (n, m), lam, [0.0], estimator=estimator)[0]
    ymom = pmf_moments(y_pmf, h, lam_used, order=n, hold="foh" if estimator == "ls" else "zoh")
    um0 = _input_moments(U, h, lam_used, n, 0.0)
    steps = np.unique(np.rint(np.asarray(delays) / h).astype(int))

    def pmf_sse(dv):
        with np.errstate(all="ignore"):
            try:
                den, num = _pmf_ls(ymom, [_shift(um0[k], int(dv[k])) for k in range(r_in)], n, m, lam_used, estimator)
            except (np.linalg.LinAlgError, ValueError):
                return np.inf
        return _model_sse(num, den, h, U, y_pmf, np.asarray(dv) * h)
    d = np.zeros(r_in, int)
    best = pmf_sse(d)
    for _ in range(3):
        moved = False
        for k in range(r_in):
            for g in steps:
                trial = d.copy()
                trial[k] = g
                v = pmf_sse(trial)
                if v < best:
                    best, d, moved = v, trial, True
        if not moved:
            break
    dl = d * h

    def fit(dv, iters=max_iter):
        return _fit_structure(U, y, h, nm, method, "fixed", np.asarray(dv, float), lam_used, iters, opts=opts)

    def obj(r):
        return r["objective"] if r is not None else np.inf
    cur = fit(dl)
    if cur is None:
        return None
    intervals = None

    def warm(dv, iters=5):
        """Objective of the fit at the delays ``dv``, warm-started from the current model."""
        nz = cur.get("noise")
        r = rivc(U, y, (n, ms), h, cur["den"], np.atleast_2d(cur["num"]), np.asarray(dv, float),
                 noise=(nz.order if nz is not None else (1, 0)) if method == "rivcbj" else None,
                 offset=opts.get("offset"), initial_state=bool(opts.get("initial_state")), max_iter=iters,
                 nuisance0=cur.get("nuisance"), warmup=False)
        return r.objective if r.valid else 1e300
    if method in ("srivc", "rivcbj"):
        top = float(steps[-1] * h)
        for k in range(r_in):
            def f(x, k=k):
                t = dl.copy()
                t[k] = x
                return warm(t)
            opt = scipy.optimize.minimize_scalar(f, bounds=(max(0.0, dl[k] - 2 * h), min(top, dl[k] + 2 * h)),
                                                 method="bounded", options={"xatol": 1e-3 * h})
            t = dl.copy()
            t[k] = float(opt.x)
            r = fit(t)
            if r is not None and obj(r) <= obj(cur):
                cur, dl = r, t
        n_err = y.size

        def intervals():
            """The delays' profile intervals, one per input (computed for the selected model only)."""
            out = []
            for k in range(r_in):
                def g(x, k=k):
                    t = dl.copy()
                    t[k] = x
                    return warm(t)
                out.append(delay_interval(g, float(dl[k]), 0.0, top, n_err, h))
            return tuple(out)
    p_all = cur["n_params"] + r_in
    cur["aicc"], cur["bic"] = _info_criteria(y.size, cur["objective"], p_all)
    cur["aic"] = float(y.size * np.log(max(cur["objective"], 1e-300) / y.size) + 2 * p_all)
    cur["n_params"] = p_all
    cur["profile"] = intervals                      # a function of no argument, or None
    return cur


#: chi^2(1) quantile of the 95 % profile-likelihood interval of the delay
_CHI2_95 = 3.841458820694124


def delay_interval(objective, d_hat: float, lo: float, hi: float, n: int, h: float,
                   level_chi2: float = _CHI2_95) -> tuple:
    """Profile-likelihood interval of a delay: the delays d around ``d_hat`` where
    N ln(objective(d) / objective(d_hat)) <= ``level_chi2`` (chi^2(1) at 95 %), the other
    parameters re-estimated at every d (``objective``: innovations' or output-error SSE).

    Steps h/64, h/32, ... out from ``d_hat`` on each side until the statistic exceeds the
    level (then bisection, five steps) or the search bound ``lo``/``hi`` is reached (the
    interval is then cut there).

    Parameters
    ----------
    objective : callable
        d [s] -> SSE of the re-fitted model at delay d.
    d_hat : float
        The estimated delay [s].
    lo, hi : float
        Bounds of the delay search [s].
    n : int
        Number of samples of the objective.
    h : float
        Sampling period [s].

    Returns
    -------
    (float, float)
        The interval [s].
    """
    f0 = objective(d_hat)
    if not np.isfinite(f0) or f0 <= 0:
        return (float(d_hat), float(d_hat))

    def stat(d):
        f = objective(d)
        return n * np.log(f / f0) if np.isfinite(f) and f > 0 else np.inf

    ends = []
    for side in (-1.0, 1.0):
        bound = lo if side < 0 else hi
        inner, step, end = 0.0, h / 64, None
        while end is None:
            d = d_hat + side * step
            if (d - bound) * side >= 0:
                end = bound if stat(bound) <= level_chi2 else None
                if end is None:
                    outer = abs(bound - d_hat)
                    break
                break
            if stat(d) > level_chi2:
                outer = step
                break
            inner, step = step, 2 * step
            if step > 64 * h:
                end = d_hat + side * inner
        if end is None:
            a, b = inner, outer
            for _ in range(5):
                mid = 0.5 * (a + b)
                if stat(d_hat + side * mid) > level_chi2:
                    b = mid
                else:
                    a = mid
            end = d_hat + side * 0.5 * (a + b)
        ends.append(float(end))
    return (ends[0], ends[1])


def identify(u, y, h: float, structure=(2, 0), method: str = "srivc", delay_s=None, lam=None,
             criterion: str = DEFAULT_CRITERION, *, max_order: int = 3, max_delay_s: float | None = None,
             max_iter: int = 30, progress: bool = False, warn: bool = True, noise="auto", offset=None,
             initial_state: bool = False) -> Identification:
    """Identify a continuous-time model ``num(s)/den(s) e^{-delay_s s}`` from samples.

    Parameters
    ----------
    u : array, shape (N,) or (N, r)
        Input samples (held by a ZOH), r inputs for a MISO model with common denominator.
    y : array, shape (N,)
        Output samples at the same instants, system at rest at the start.
    h : float
        Sampling period [s].
    structure : (n, m), (n, (m_1, .., m_r)), preset 1-6, or "search"
        Denominator order n, numerator order m < n (several inputs: the same m for each, or one
        order per input, ``"srivc"`` and ``"rivcbj"``); ``"search"``: every (n, m) with
        n <= ``max_order``, selected by ``criterion``.
    method : "srivc" (default), "rivcbj", "pmf" or "pmf-1991"
        Estimator (module docstring).
    noise : "auto", (p, q)
        ``method="rivcbj"``: orders of the ARMA noise model ``D(q^-1) xi = C(q^-1) e``
        (``"auto"``: by BIC, p <= 3, q <= 2).
    offset : None, "constant" or "trend"
        Estimate a constant output offset (and a linear trend) with the model (``"srivc"`` and
        ``"rivcbj"``).  With None, a significant offset is reported (validation, warning).
    initial_state : bool
        Estimate the free response of an initial state (a record that does not start at rest;
        ``"srivc"`` and ``"rivcbj"``).  With False, a start away from rest is reported.
    delay_s : None, float, array or "search"
        None: no delay; a number (or one per input): that delay [s], any real value;
        ``"search"``: delay grid 0..``max_delay_s`` and refinement (several inputs: one delay
        each, by coordinate descent, :func:`_fit_miso_search`).
    lam : float or None
        Poisson filter pole [rad/s]; None: chosen from the data (module docstring).
    criterion : "bic" (default), "aicc", "aic", "yic" or "sse"
        Selection among structures (module docstring).
    max_order, max_delay_s : int, float
        Search ranges (``max_delay_s`` default: a quarter of the record).
    max_iter : int
        SRIVC iteration limit.
    progress : bool
        tqdm bar over the structures.
    warn : bool
        Raise :class:`~tuken.ident.IdentificationWarning` when the selected model fails its
        residual tests (:mod:`tuken.ident.validation`); the tests are in ``.validation`` either way.

    Returns
    -------
    Identification
        ``.tf`` (control.TransferFunction, ``.tf.delay_s``), ``.tf_pade()``, ``.P``,
        ``.se``, ``.fit``, ``.bic``, ``.yic``, ``.plot()``, ``.candidates``, ``.validation``,
        ``.summary()``.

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
    if offset not in OFFSETS:
        raise ValueError(f"offset must be one of {OFFSETS}, got {offset!r}")
    if (offset or initial_state) and method not in ("srivc", "rivcbj"):
        raise ValueError(f"offset= and initial_state= need method 'srivc' or 'rivcbj', got {method!r}")
    if not isinstance(initial_state, (bool, np.bool_)):
        raise ValueError(f"initial_state must be True or False, got {initial_state!r}")
    if method != "rivcbj" and not (isinstance(noise, str) and noise == "auto"):
        raise ValueError(f"noise= is the noise model of method 'rivcbj', got method {method!r}")
    if not (isinstance(noise, str) and noise == "auto"):
        try:
            pq = tuple(int(v) for v in noise)
            ok = len(pq) == 2 and all(0 <= v <= 10 and v == w for v, w in zip(pq, noise))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"noise must be 'auto' or (p, q), integers in 0..10, got {noise!r}")
        if sum(pq) >= y.size // 4:
            raise ValueError(f"noise = {noise!r}: an ARMA model of {sum(pq)} parameters needs more than "
                             f"{4 * sum(pq)} samples, the record has {y.size}")
        noise = pq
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
    if np.ptp(y) == 0:
        raise NoInformationError("y is constant over the record: no response, nothing can be identified")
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
        n_s, ms_s = resolve_orders(structure, U.shape[1])
        if len(set(ms_s)) > 1 and method not in ("srivc", "rivcbj"):
            raise ValueError(f"a numerator order per input needs method 'srivc' or 'rivcbj', got {method!r}")
        structures = [(n_s, ms_s) if len(set(ms_s)) > 1 else (n_s, ms_s[0])]
    T = y.size * h
    if isinstance(delay_s, str):
        if delay_s != "search":
            raise ValueError(f"delay_s must be None, a number or 'search', got {delay_s!r}")
        dmax = 0.25 * T if max_delay_s is None else positive(max_delay_s, "max_delay_s")
        if dmax >= T - 10 * h:
            raise ValueError(f"max_delay_s = {dmax} s leaves less than 10 samples of a {T} s record")
        mode, delays = "search", list(h * np.arange(0, int(np.floor(dmax / h + 1e-9)) + 1))
    else:
        dl = np.zeros(U.shape[1]) if delay_s is None else finite_array(delay_s, "delay_s")
        if dl.size not in (1, U.shape[1]) or np.any(dl < 0):
            raise ValueError(f"delay_s must be >= 0, one value or one per input, got {delay_s!r}")
        if np.any(dl >= T - 10 * h):
            raise ValueError(f"delay_s = {delay_s!r} s leaves less than 10 samples of the {T:g} s record")
        mode, delays = "fixed", np.broadcast_to(dl.ravel(), (U.shape[1],)).copy()
    it = structures
    if progress:
        from tqdm.auto import tqdm
        it = tqdm(structures, desc=f"identify ({method})")
    opts = {"noise": noise, "offset": offset, "initial_state": bool(initial_state)}
    if offset:
        # the PMF start is fitted to the output less the mean before the input first moves
        moved = np.flatnonzero(np.any(U != U[0], axis=1))
        k0 = int(moved[0]) if moved.size else y.size
        opts["y_start"] = y - float(np.mean(y[:max(k0, 1)]))
    fits, profiles = [], {}
    for nm in it:
        if nm[0] + sum(mk + 1 for mk in resolve_orders(nm, U.shape[1])[1]) >= y.size // 4:
            continue
        if mode == "search" and U.shape[1] > 1:
            r = _fit_miso_search(U, y, h, nm, method, delays, lam, max_iter, opts)
        else:
            r = _fit_structure(U, y, h, nm, method, mode, delays, lam, max_iter, opts=opts)
        if r is not None:
            for k in ("sse_grid", "objective", "n_params"):
                r.pop(k)
            prof = r.pop("profile")
            fits.append(Identification(u=u, y=y, criterion=criterion, **r))
            profiles[id(fits[-1])] = prof
    if not fits:
        raise NoInformationError("no structure gave a stable model of the record")
    key = {"yic": lambda c: c.yic, "aic": lambda c: c.aic, "aicc": lambda c: c.aicc, "bic": lambda c: c.bic,
           "sse": lambda c: c.sse}[criterion]
    ok = [c for c in fits if np.isfinite(key(c))] or fits
    best = min(ok, key=key)
    if not best.F >= MIN_F:
        raise NoInformationError(f"y is not explained by the input: the best model {best.structure} "
                                 f"has F = {best.F:.3g} < {MIN_F:g} (fit {best.fit:.1f} %); no model identified "
                                 "(pure noise, or a set-up that cannot fit the record, e.g. a fixed lam far "
                                 "from the plant's bandwidth)")
    object.__setattr__(best, "candidates", tuple(fits))
    prof = profiles.get(id(best))
    if mode == "search" and prof is not None:
        iv = prof() if U.shape[1] > 1 else delay_interval(prof, float(best.delay_s), 0.0, float(delays[-1]), y.size, h)
        object.__setattr__(best, "delay_interval", iv)
    at_end = (mode == "search" and delays[-1] > 0
              and bool(np.any(np.asarray(best.delay_s, float) >= delays[-1] - 0.5 * h)))
    # what the model does not explain but an offset or an initial state would (through the noise
    # model's whitening filter, as it appears in the innovations)
    _, rest = nuisance_basis(best.den, h, y.size, None if offset else "constant", not initial_state)
    if best.noise is not None and rest.shape[1]:
        rest = np.column_stack([best.noise.whiten(c) for c in rest.T])
    val = validate(best.innovations(), U, delay_at_grid_end=at_end, method=method, scale=float(np.std(y)),
                   rest_basis=rest if rest.shape[1] else None)
    object.__setattr__(best, "validation", val)
    if warn and not val.passed:
        warnings.warn(f"identify: the {best.structure} model {val.describe()}; "
                      + "; ".join(val.notes), IdentificationWarning, stacklevel=2)
    return best
