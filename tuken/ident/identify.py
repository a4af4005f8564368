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

Assumptions: the input is held constant between samples (ZOH, as a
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
    (Ljung-Box) and independence from the input (prewhitened cross-correlation), and whether a
    searched delay sits at the end of its grid.  A model that fails (residuals correlated with
    the input, or delay at the grid's end) says so in its repr and ``.summary()`` and raises an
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
    _input_moments,
    _model_sse,
    _pmf_ls,
    _result,
    choose_lam,
)
from .models import resolve_structure
from .pmf import pmf_moments
from .srivc import srivc, srivc_step
from .validation import IdentificationWarning, validate

__all__ = ["Identification", "identify", "choose_lam", "CRITERIA", "DEFAULT_CRITERION", "IDENTIFY_METHODS", "MIN_F"]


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
                                                         estimator=estimator, rows=rows, ewin=ewin, step=step,
                                                         coarse=rules.coarse_delays)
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
             criterion: str = DEFAULT_CRITERION, *, max_order: int = 3, max_delay_s: float | None = None,
             max_iter: int = 30, progress: bool = False, warn: bool = True) -> Identification:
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
        if np.any(dl >= T - 10 * h):
            raise ValueError(f"delay_s = {delay_s!r} s leaves less than 10 samples of the {T:g} s record")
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
    at_end = mode == "search" and float(best.delay_s) >= delays[-1] - 0.5 * h and delays[-1] > 0
    val = validate(best.residuals(), U, delay_at_grid_end=at_end, method=method, scale=float(np.std(y)))
    object.__setattr__(best, "validation", val)
    if warn and not val.passed:
        warnings.warn(f"identify: the {best.structure} model {val.describe()}; "
                      + "; ".join(val.notes), IdentificationWarning, stacklevel=2)
    return best
