"""One-shot structure and delay search (Section 4.4.1; Fortran ``parest``, ``tmodel1``-``tmodel6``).

:func:`identify_step` is the step-test front end of :func:`tuken.ident.identify`: it builds
the step record (input, baseline-removed output, windows) and fits every model with the
same core as :func:`~tuken.ident.identify` (the PMF fit of any ``(n, m)`` structure, SRIVC,
the delay grid and refinement, the covariance, the fit measures and the ``.tf`` of the
result), then selects one model.  Record convention (as the listing takes it): ``y[0]`` is
sample 1 at t = 0, samples are ``h`` apart, and the step of size ``amplitude`` is sent
right after sample ``step_index`` (1-based), i.e. at t_step = (step_index - 1) h.
A candidate delay T_d means the model input steps at t_step + T_d.

Methods
-------
``"pmf-1991"`` - the listing to the letter:
  * baseline: subtract the first sample ``y(1)``;
  * delay grid k = 1..``max_delay_steps`` samples (0.02..0.60 s), *not* "30 delays
    between 0 and 0.6 s" of the text: T_d = k h;
  * input u(j) = amplitude for j >= step_index + k; output zeroed for
    j <= step_index + k (the listing discards the first response samples of a
    candidate delay), so each delay has its own record;
  * Poisson filters (lam = 1) with ZOH on both input and output (the listing's filter);
  * U-D recursive least squares (``rud``, the core's ``"pmf-1991"`` fit), lam = 1,
    theta(0) = 0, P(0) = 1e10 I (1e3 I in ``tmodel5``), over samples n+2 .. N-30 (3..470);
  * a candidate is rejected if any parameter is <= 0;
  * SSE between the zeroed output and the ZOH (``convert*``) simulation over samples
    step_index+k .. N-30 (250+k..470: 221-k samples, not the text's 250); the
    simulation array persists across the delay loop as in the listing;
  * per model the first delay with the smallest SSE; across models the first model
    with the smallest SSE.
``"pmf"`` (default) - the core's PMF least squares on the same record:
  baseline = mean of the pre-step samples; exact PMF of the delayed step input
  (incomplete gamma functions, any real delay); first-order-hold Poisson filters for
  the output; batch least squares over the samples from the step on; delay grid
  k = 0..max_delay_steps; SSE of the exact continuous model response over the
  post-step samples (the text's J, 250 samples); then the delay of each model is
  refined below the grid step (within +-h, to 1e-4 s) by a bounded scalar search of the
  SSE; candidates must be stable (not positive).
``"srivc"`` - the core's simplified refined instrumental variables (Young & Jakeman 1980;
  the CONTSID ``srivc``), started from the ``"pmf"`` result at its grid delay (12
  iterations, kept when it lowers the SSE), the delay refined within +-h to 5e-4 s
  (see :mod:`tuken.ident.srivc`).

Fit measures on every candidate (the core's, over the error window): covariance ``P``
(SRIVC's sigma^2 (Z^T Z)^-1, else the output-error sigma^2 (Psi^T Psi)^-1, Psi the
sensitivity of the model output to theta), AIC = N ln(SSE/N) + 2 (p + 1) (p parameters
plus the delay), the Young information criterion as CONTSID reports it,
YIC = ln(sigma_e^2 / sigma_y^2) + ln( (1/p) sum_i P_ii / theta_i^2 ) with
sigma_e^2 = SSE/N and sigma_y^2 the variance of the record in the window, ``fit``, ``r2``
and the F statistic against "no response" that refuses records without information.
"""
from __future__ import annotations

import numpy as np

from . import _kernels
from ._checks import NoInformationError, finite_array, finite_scalar, positive
from ._fit import MIN_F, FitRules, _result, choose_lam
from .candidates import STEP_CRITERIA, Candidate, StepIdentification
from .discretize import convert_listing, sampled_step_response
from .identify import _fit_structure
from .models import MODEL_STRUCTURES, resolve_structure

__all__ = ["identify_step", "step_record", "METHODS"]

METHODS = ("pmf", "pmf-1991", "srivc")


def step_record(num, den, delay_s: float, amplitude: float = 100.0, n_samples: int = 500,
                step_index: int = 250, h: float = 0.02, noise_std: float = 0.0, seed=None,
                offset: float = 0.0) -> np.ndarray:
    """Synthetic step record in the convention of :func:`identify_step`: the exact
    sampled response of ``num/den e^{-delay_s s}`` to ``amplitude`` stepped right after
    sample ``step_index`` (t = (step_index-1) h), plus ``offset`` and optional white
    Gaussian noise of standard deviation ``noise_std`` (``seed`` for the generator).

    Parameters
    ----------
    num, den : array_like
        Continuous model, descending powers of s.
    delay_s : float
        Delay [s] between the step command and the model input.
    amplitude : float
        Step size (the listing's 100 units).
    n_samples : int
        Record length (500 = 10 s at 50 Hz).
    step_index : int
        The step follows this (1-based) sample.
    h : float
        Sampling period [s].
    noise_std : float
        Standard deviation of additive white Gaussian noise.
    seed : int or None
        Seed of the noise generator.
    offset : float
        Operating point added to the record.

    Returns
    -------
    ndarray, shape (n_samples,)

    Examples
    --------
    >>> y = step_record([6.0], [1.0, 3.8, 4.5], 0.4)       # Table 6.1-like model, delay 0.4 s
    >>> y.shape, float(np.round(y[-1], 1))      # near 100 x 6/4.5 = 133.3, 4.6 s after the step
    ((500,), 133.4)
    """
    t = h * np.arange(n_samples)
    y = sampled_step_response(num, den, t, (step_index - 1) * h + delay_s, amplitude) + offset
    if noise_std:
        y = y + np.random.default_rng(seed).normal(0.0, noise_std, n_samples)
    return y


def _validate(y, amplitude, step_index, h, models, max_delay_steps, method):
    y = finite_array(y, "y", ndim=1)
    amplitude = finite_scalar(amplitude, "amplitude")
    if amplitude == 0:
        raise ValueError(f"amplitude must be a finite non-zero step size, got {amplitude!r}")
    h = positive(h, "h")
    if int(step_index) != step_index or step_index < 2:
        raise ValueError(f"step_index must be an integer >= 2, got {step_index!r}")
    if int(max_delay_steps) != max_delay_steps or max_delay_steps < 1:
        raise ValueError(f"max_delay_steps must be a positive integer, got {max_delay_steps!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    try:
        models = tuple(models)
        [resolve_structure(m) for m in models]
    except (TypeError, ValueError):
        raise ValueError(f"models must be a non-empty sequence of presets 1..6 or (n, m) tuples, "
                         f"got {models!r}") from None
    models = tuple(int(m) if isinstance(m, (int, np.integer)) else resolve_structure(m) for m in models)
    if not models:
        raise ValueError("models must be a non-empty sequence of presets 1..6 or (n, m) tuples")
    if method == "pmf-1991" and any(m not in MODEL_STRUCTURES for m in models):
        raise ValueError(f"method 'pmf-1991' (the listing's tmodel1-6) takes models 1..6 only, got {models!r}")
    min_len = step_index + max_delay_steps + 40
    if method == "pmf-1991":
        min_len += 30
    if y.size < min_len:
        raise ValueError(f"record too short: {y.size} samples; need at least {min_len} for "
                         f"step_index={step_index}, max_delay_steps={max_delay_steps}")
    big = float(np.max(np.abs(y)))
    if big > 1e150:          # the sums of squares overflow: every candidate fails, silently
        raise NoInformationError(f"y reaches {big:.3g}, beyond the estimator's floating-point range (its sums "
                                 f"of squares overflow); rescale the record; no model identified")
    if np.ptp(y[int(step_index) - 1:]) == 0:
        raise NoInformationError("y is constant after the step: the record shows no response; "
                                 "no model identified")
    return y, models


def _step_input(N, step_index, amplitude):
    """The step record's input: ``amplitude`` from sample ``step_index`` (1-based) on, as (N, 1)."""
    return np.where(np.arange(N) >= step_index - 1, float(amplitude), 0.0)[:, None]


def _candidate(model, r, method, h, n_window):
    """:class:`Candidate` from the core's result fields ``r``."""
    return Candidate(model, r["num"], r["den"], float(r["delay_s"]), r["sse"], True, method, float(h), n_window,
                     r["aic"], r["yic"], r["iterations"], P=r["P"], fit=r["fit"], r2=r["r2"], F=r["F"],
                     bic=r["bic"], aicc=r["aicc"])


# ------------------------------------------------------------------- pmf and srivc
def _identify_pmf(y, amplitude, step_index, h, models, max_delay_steps, lam, refine_delay, use_srivc,
                  progress):
    """``"pmf"``/``"srivc"``: the core fit of :func:`identify` on the step record, per model, with
    the step-test rules (regression from the step sample on, SSE after it, refinement +-h)."""
    N = y.size
    t = h * np.arange(N)
    t_step = (step_index - 1) * h
    baseline = float(np.mean(y[:step_index]))
    yb = y - baseline
    U = _step_input(N, step_index, amplitude)
    idx = np.arange(N)
    method = "srivc" if use_srivc else "pmf"
    rules = FitRules(rows=idx >= step_index - 1, ewin=idx >= step_index, refine=refine_delay, span_pmf=1.0,
                     span_srivc=1.0, xatol_pmf=1e-4, xatol_srivc=5e-4, srivc_iter=12, search_iter=12,
                     srivc_tol=1e-6, srivc_if_better=True, step=(t_step, float(amplitude)))
    grid = h * np.arange(0, max_delay_steps + 1)
    sse_grid = np.full((len(models), grid.size), np.inf)
    cands = []
    it = models
    if progress:
        from tqdm.auto import tqdm
        it = tqdm(models, desc=f"identify_step ({method})")
    n_win = int(rules.ewin.sum())
    for mi, model in enumerate(it):
        nm = resolve_structure(model)
        r = _fit_structure(U, yb, h, nm, method, "search", grid, lam, 12, rules)
        if r is None:
            n, m = nm
            cands.append(Candidate(model, np.full(m + 1, np.nan), np.r_[1.0, np.full(n, np.nan)], 0.0, np.inf,
                                   False, method, float(h), n_win))
            continue
        sse_grid[mi] = r["sse_grid"]
        cands.append(_candidate(model, r, method, h, n_win))
    return cands, baseline, yb, t, t_step, grid, sse_grid, (step_index, N - 1)


# ------------------------------------------------------------------------ pmf-1991
class _ListingFilters:
    """The listing's ZOH Poisson filters (lam = 1) with their matrices computed once.

    ``moments(x)`` is :meth:`PoissonFilterBank.filter` of the ZOH bank (the same arithmetic,
    so the same numbers) without recomputing the matrix exponential on every call;
    ``step_moments(i0, amplitude, N)`` are the moments of a step of ``amplitude`` at index
    ``i0``: one step's moments shifted (a zero input gives exact zeros, so a shift is exact)."""

    def __init__(self, h: float, order: int = 3):
        import scipy.signal

        from .pmf import _chain_ss, _hold_matrices
        self.order = order
        A, B = _chain_ss(1.0, order)
        self.Phi, self.G1, _ = _hold_matrices(A, B, h)
        self._lfilter = scipy.signal.lfilter
        self._steps: dict = {}

    def moments(self, x) -> np.ndarray:
        x = np.concatenate([[0.0], np.asarray(x, dtype=float).ravel()])
        Phi, G1 = self.Phi, self.G1
        fast = _kernels.chain_filter(x, Phi, G1, G1, self.order, "zoh")       # compiled mirror, or None
        if fast is not None:
            return fast[:, 1:]
        p = Phi[0, 0]
        out = np.empty((self.order + 1, x.size))
        for k in range(self.order + 1):
            w = G1[k, 0] * x
            for i in range(k):
                w = w + Phi[k, i] * out[i]
            out[k] = self._lfilter([0.0, 1.0], [1.0, -p], w)
        return out[:, 1:]

    def step_moments(self, i0: int, amplitude: float, N: int) -> np.ndarray:
        key = (float(amplitude), int(N))
        if key not in self._steps:
            self._steps[key] = self.moments(np.full(N, float(amplitude)))
        base = self._steps[key]
        out = np.zeros_like(base)
        out[:, i0:] = base[:, : N - i0]
        return out


def _rud_fit(ymom, umom, n, m, last, p0):
    """``_pmf_ls(..., "rud", rows < last, p0)`` with the U-D update called on plain lists (the
    same arithmetic as :class:`~tuken.ident.rls.UDRLS`, without its per-sample checks): the
    listing's ``Rud`` over the rows n+2 .. ``last`` (1-based), all-zero rows skipped."""
    from .models import siso_regression
    from .rls import ud_update
    target, Phi = siso_regression((n, m), ymom[: n + 1], umom, 1.0)
    npar = Phi.shape[1]
    theta = _kernels.ud_rls_rows(Phi, target, np.arange(n + 1, min(last, target.size)), p0, reject=False)
    if theta is not None:                                                  # compiled mirror
        return np.r_[1.0, theta[:n]], theta[n:].reshape(1, m + 1)
    D = [float(p0)] * npar
    U = [[1.0 if i == j else 0.0 for j in range(npar)] for i in range(npar)]
    th = [0.0] * npar
    rows = Phi[n + 1:last].tolist()
    ts = target[n + 1:last].tolist()
    for row, yj in zip(rows, ts):
        if yj == 0.0 and not any(row):
            continue
        err = yj - sum(t * q for t, q in zip(th, row))
        ud_update(U, D, th, row, err, 1.0)
    theta = np.array(th)
    return np.r_[1.0, theta[:n]], theta[n:].reshape(1, m + 1)


def _tmodel(model, yb, amplitude, step_index, h, max_delay_steps, last, filters, progress_cb=None,
            positivity: bool = True):
    """One Fortran ``tmodelN``: returns (den, num, k, err, errs, b).

    Per candidate delay k the listing builds its own record (input stepped k samples after
    the step, output zeroed up to that sample); the fit is the core's PMF fit (U-D RLS over
    the rows n+2 .. ``last``, P(0) = 1e10 I, 1e3 I in ``tmodel5``).  ``positivity=False``
    switches off the listing's rejection of a candidate with a parameter <= 0 (only for the
    Chapter 4 lesson on what that rule does: :mod:`tuken.plots.ch4_positivity_rule`)."""
    n, m = MODEL_STRUCTURES[model]
    p0 = 1e3 if model == 5 else 1e10
    N = yb.size
    idx = np.arange(N)
    yest = np.zeros(N)            # persists across the delay loop, as in the listing
    errs = np.full(max_delay_steps, 1e10)
    s0 = step_index - 1           # 0-based index of sample "250"

    def estimate(k):
        u = np.where(idx >= s0 + k, amplitude, 0.0)
        b = np.where(idx > s0 + k, yb, 0.0)
        den, num = _rud_fit(filters.moments(b)[: n + 1], filters.step_moments(s0 + k, amplitude, N)[: n + 1],
                            n, m, last, p0)
        return den, num[0], u, b

    for k in range(1, max_delay_steps + 1):
        den, num, u, b = estimate(k)
        if progress_cb:
            progress_cb()
        theta = np.r_[den[1:], num]
        if positivity and np.any(theta <= 0.0):
            continue
        if not np.all(np.isfinite(theta)):
            continue
        try:
            bz, az = convert_listing(theta, model, h)
        except ValueError:
            continue
        er = _kernels.listing_error(az, bz, yest, u, b, s0 + k, last)       # compiled mirror, or None
        if er is None:
            er = 0.0
            for j in range(s0 + k, last):           # listing J = 250+k .. 470
                acc = 0.0
                for i, a in enumerate(az, start=1):
                    acc -= a * yest[j - i]
                for i, bb in enumerate(bz, start=1):
                    acc += bb * u[j - i]
                yest[j] = acc
                er += (b[j] - acc) ** 2
        errs[k - 1] = er if np.isfinite(er) else 1e10
    ermin, kbest = 1e10, max_delay_steps + 1   # Fortran: K = 31 after the DO loop
    for j in range(max_delay_steps):
        if errs[j] < ermin:
            kbest, ermin = j + 1, errs[j]
    den, num, _, b = estimate(kbest)
    return den, num, kbest, ermin, errs, b


def _identify_1991(y, amplitude, step_index, h, models, max_delay_steps, progress):
    N = y.size
    last = N - 30                                  # listing: 470 for N = 500
    yb = y - y[0]
    filters = _ListingFilters(h, 3)
    t = h * np.arange(N)
    U = _step_input(N, step_index, amplitude)
    cands, grid_rows = [], []
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(models) * max_delay_steps, desc="identify_step (pmf-1991)")
    for model in models:
        n, _ = MODEL_STRUCTURES[model]
        den, num, k, err, errs, b = _tmodel(model, yb, amplitude, step_index, h, max_delay_steps, last, filters,
                                            bar.update if bar else None)
        valid = err < 1e10
        grid_rows.append(np.where(errs >= 1e10, np.inf, errs))
        n_win = int(last - (step_index - 1 + k))
        if valid:
            # covariance and fit measures of the core, over the listing's error window
            win = (np.arange(N) >= step_index - 1 + k) & (np.arange(N) < last)
            r = _result(U, yb, h, MODEL_STRUCTURES[model], "pmf-1991", den, num, k * h, float(err), 1.0, 0, True,
                        n_delay=1, ewin=win)
            cands.append(_candidate(model, r, "pmf-1991", h, n_win))
        else:
            cands.append(Candidate(model, num, den, k * h, np.inf, False, "pmf-1991", float(h), n_win))
    if bar:
        bar.close()
    grid = h * np.arange(1, max_delay_steps + 1)
    return cands, float(y[0]), yb, t, (step_index - 1) * h, grid, np.array(grid_rows), (step_index, last - 1)


def identify_step(y, amplitude, step_index: int = 250, h: float = 0.02, models=(1, 2, 3, 4, 5, 6),
                  max_delay_steps: int = 30, method: str = "pmf", *, lam: float | None = 1.0,
                  criterion: str = "sse", refine_delay: bool = True, progress: bool = False
                  ) -> StepIdentification:
    """Identify delay, structure and parameters from one step-response record.

    Parameters
    ----------
    y : the record (e.g. 500 samples of load torque at 50 Hz), ``y[0]`` at t = 0.
    amplitude : step size of the input (the listing's ``actin``, 100 units).
    step_index : the step is sent right after this (1-based) sample: t_step = (step_index-1) h.
    h : sampling period (s).  models : structures to try (1-6, see ``tuken.ident.models``).
    max_delay_steps : delay grid length (grid step = h).
    method : ``"pmf"`` (default), ``"pmf-1991"`` (the listing to the letter) or ``"srivc"``;
        see the module docstring for exactly what each does.
    lam : Poisson filter pole for ``"pmf"``/``"srivc"`` (the listing fixes 1, the default here
        so that the dissertation's results stay as they are); ``None``: chosen from the
        record by the rule of :mod:`tuken.ident.identify` (:func:`~tuken.ident.choose_lam`,
        second-order model over the delay grid) -- use it for plants much faster or slower
        than 1 rad/s.
    criterion : how ``best`` is chosen among valid candidates: ``"sse"`` (the listing's rule, the
        default, which the dissertation's reproductions use), ``"bic"``, ``"aicc"``, ``"aic"`` or
        ``"yic"`` (:func:`tuken.ident.identify`'s module docstring).
    refine_delay : refine each model's delay below the grid step (``"pmf"``/``"srivc"``).
    progress : show a tqdm bar.

    Returns
    -------
    :class:`StepIdentification` with ``.best``, ``.candidates`` (one
    :class:`Candidate` per model: ``.model``, ``.num``, ``.den``, ``.delay_s``, ``.sse``,
    ``.tf``, ``.discretize(h)``, ``.poles``, ``.zeros``, ``.damping``,
    ``.natural_frequency``, ``.aic``, ``.yic``, ``.valid``), ``.sse_grid``, ``.plot()``.

    Examples
    --------
    >>> y = step_record([6.0], [1.0, 3.8, 4.5], 0.4)
    >>> res = identify_step(y, 100.0, models=(1, 2, 3))
    >>> res.best.model, round(res.best.delay_s, 3), np.round(res.best.theta, 2)
    (2, 0.4, array([3.8, 4.5, 6. ]))
    """
    y, models = _validate(y, amplitude, step_index, h, models, max_delay_steps, method)
    if criterion not in STEP_CRITERIA:
        raise ValueError(f"criterion must be one of {STEP_CRITERIA}, got {criterion!r}")
    if lam is None:
        if method == "pmf-1991":
            lam = 1.0
        else:
            i0 = int(step_index) - 1
            yb = y - float(np.mean(y[: int(step_index)]))
            u = np.where(np.arange(y.size) >= i0, float(amplitude), 0.0)
            lam = choose_lam(u, yb, float(h), (2, 0), float(h) * np.arange(int(max_delay_steps) + 1))
    lam = positive(lam, "lam")
    if method == "pmf-1991":
        out = _identify_1991(y, float(amplitude), int(step_index), float(h), models, int(max_delay_steps), progress)
    else:
        out = _identify_pmf(y, float(amplitude), int(step_index), float(h), models, int(max_delay_steps),
                            float(lam), refine_delay, method == "srivc", progress)
    cands, baseline, yb, t, t_step, grid, sse_grid, window = out
    res = StepIdentification(tuple(cands), None, method, criterion, float(amplitude), float(h), int(step_index),
                             yb, t, t_step, grid, sse_grid, baseline, window)
    if method == "pmf-1991" and criterion == "sse":
        best = None
        ermin1 = 1e10
        for c in cands:                        # parest: strict '<', first model wins ties
            if c.valid and c.sse < ermin1:
                best, ermin1 = c, c.sse
    else:
        best = res.select(criterion)
    _require_information(res, best)
    object.__setattr__(res, "best", best)
    return res


def _require_information(res, best):
    """Refuse a record the best model does not explain (pure noise, flat record).

    The core's F statistic of the best candidate (:func:`tuken.ident.identify`'s rule:
    F = ((S0 - SSE)/p) / (SSE/(N - p)) over the error window, S0 the sum of squares of the
    baseline-removed record, p its parameters and delay) must reach
    :data:`~tuken.ident.identify.MIN_F` = 10: pure noise gives F of about 1-4 even after
    the search over structures and delays; a step response at SNR 0 dB over 200 samples
    gives F > 30.  Otherwise :class:`~tuken.ident.NoInformationError` is raised instead of
    returning a "best" model.
    """
    if best is None:
        if not any(c.valid for c in res.candidates):
            return
        raise NoInformationError("no candidate model could be selected from the record")
    if not best.F >= MIN_F:
        explained = max(0.0, best.r2) * 100 if np.isfinite(best.r2) else 0.0
        raise NoInformationError(
            f"y shows no response to the step: the best model (model {best.model}) explains "
            f"{explained:.1f} % of the record (F = {best.F:.3g} < {MIN_F:g}); no model identified")
