"""Refined instrumental variables with a Box-Jenkins noise model (hybrid RIVC), output offsets
and initial conditions.

Not in the dissertation: the toolkit's estimator for records whose noise is not white.  The
model is the hybrid Box-Jenkins model of Young (2008) and Young & Garnier (CONTSID's
``rivcbj``): a continuous-time plant, sampled data and a discrete-time ARMA noise model,

    y(t_k) = B(s)/A(s) u(t_k - tau) + n(t_k) + xi(t_k),      D(q^-1) xi(t_k) = C(q^-1) e(t_k),

with e white of variance sigma^2, ``C = 1 + c1 q^-1 + ..`` and ``D = 1 + d1 q^-1 + ..``
(both with their roots inside the unit circle), and ``n(t)`` the optional nuisance part of the
record: a constant offset ``c0``, a trend ``c1 t``, and the free response of an initial state,
``sum_i g_i L^-1{s^i / A(s)}`` (i = 0 .. n-1), what a record that does not start at rest holds.

Iteration j, with the current estimates A_j, B_j, n_j:

1. the output error xi_j = y - B_j/A_j u - n_j; the ARMA model (D_j, C_j) of xi_j
   (:func:`fit_arma`: Hannan-Rissanen start, then the prediction-error least squares);
2. the hybrid prefilter: every signal of the SRIVC equation (:func:`tuken.ident.srivc`), the
   continuous ``s^i/A_j`` filtered signals of y, u and of the auxiliary model output, is filtered
   again by the discrete ``D_j(q^-1)/C_j(q^-1)``, which whitens the equation error;
3. the IV estimate from the filtered equation

       y_f^(n) = -sum a_k y_f^(n-k) + sum b_k u_f^(m+1-k) + c0 + c1 t + sum_i g_i (s^i/A_j) delta,

   where the nuisance regressors enter exactly as written: the prefilter 1/A_j turns the
   A(s)-weighted offset and trend back into 1 and t, and the initial state into impulse
   responses of s^i/A_j (all filtered by D_j/C_j as well).

The covariance is P = sigma^2 (Z_f^T Z_f)^-1, Z_f the filtered instruments, sigma^2 the
variance of the filtered equation error: with the noise model in the prefilter that error is
the innovation e, so the standard errors hold under coloured noise (SRIVC's assume white noise
and are too small then).  ``noise=None`` keeps SRIVC's white-noise prefilter and only adds the
nuisance regressors.  The result's ``objective`` is the sum of squared innovations (for
``noise=None`` the output-error SSE): the concentrated -2 log-likelihood is N ln(objective/N),
which the delay search and its profile-likelihood interval use.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal

from ._checks import finite_array, positive
from .models import resolve_structure
from .srivc import ThetaView, _stabilise, filtered_signals, iv_solve, simulate

__all__ = ["NoiseModel", "RIVCResult", "fit_arma", "select_arma", "rivc", "nuisance_basis", "resolve_orders", "OFFSETS"]

#: values of ``offset``: no offset, a constant, a constant and a trend
OFFSETS = (None, "constant", "trend")


def _unit_circle(p):
    """Monic polynomial in q^-1 with every root on or outside the unit circle moved inside: a
    root r becomes 0.99 / conj(r) (reflected, and kept off the circle itself)."""
    p = np.asarray(p, float)
    if p.size < 2:
        return p
    r = np.roots(p)
    if np.all(np.abs(r) < 1.0):
        return p
    r = np.where(np.abs(r) >= 1.0, 0.99 / np.conj(r), r)
    return np.real(np.poly(r))


@dataclass(frozen=True)
class NoiseModel:
    """Discrete ARMA noise model ``D(q^-1) xi = C(q^-1) e``, e white of variance ``sigma2``.

    Attributes
    ----------
    d : ndarray
        ``[1, d1 .. dp]``, the autoregressive polynomial in q^-1.
    c : ndarray
        ``[1, c1 .. cq]``, the moving-average polynomial in q^-1.
    sigma2 : float
        Innovation variance (units of the output squared).

    Examples
    --------
    >>> import numpy as np, scipy.signal
    >>> e = np.random.default_rng(0).normal(size=4000)
    >>> nm = fit_arma(scipy.signal.lfilter([1.0], [1.0, -0.9], e), 1, 0)
    >>> nm.order, round(float(nm.d[1]), 2)
    ((1, 0), -0.9)
    """

    d: np.ndarray
    c: np.ndarray
    sigma2: float

    @property
    def order(self) -> tuple:
        """(p, q): orders of D and C."""
        return (self.d.size - 1, self.c.size - 1)

    def whiten(self, x) -> np.ndarray:
        """The innovations of ``x``: ``D(q^-1)/C(q^-1) x`` (zero initial state)."""
        return scipy.signal.lfilter(self.d, self.c, np.asarray(x, float))

    def as_dict(self) -> dict:
        return {"d": self.d.tolist(), "c": self.c.tolist(), "sigma2": self.sigma2, "order": list(self.order)}

    def __repr__(self) -> str:
        f = lambda v: np.array2string(v, precision=4)  # noqa: E731
        return f"NoiseModel(ARMA{self.order}: D {f(self.d)}, C {f(self.c)}, sigma2 {self.sigma2:.4g})"


def _lags(x, p, start):
    return np.column_stack([x[start - i: x.size - i] for i in range(1, p + 1)]) if p else np.zeros((x.size - start, 0))


def _ls(X, t):
    """Least squares by the normal equations (small, well-posed regressions), lstsq if singular."""
    try:
        return np.linalg.solve(X.T @ X, X.T @ t)
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(X, t, rcond=None)[0]


def _long_ar_innovations(x):
    """Innovations of a long AR fit (the Hannan-Rissanen first stage) and its order L."""
    N = x.size
    L = int(min(20, N // 10))
    X = _lags(x, L, L)
    ehat = np.zeros(N)
    ehat[L:] = x[L:] - X @ _ls(X, x[L:])
    return ehat, L


def fit_arma(x, p: int, q: int, _stage1=None, refine: bool = True) -> NoiseModel:
    """ARMA(p, q) model of a sequence: least squares for q = 0, else Hannan-Rissanen (a long AR
    gives the innovations, a regression on the lags of both gives the start) refined by the
    prediction-error least squares of ``D/C x``.  Both polynomials are kept inside the unit circle.

    Parameters
    ----------
    x : array_like, shape (N,)
        The sequence (an output error); not de-meaned.
    p, q : int
        Orders of D and C (>= 0).

    Returns
    -------
    NoiseModel
    """
    x = np.asarray(x, float)
    N = x.size
    p, q = int(p), int(q)
    if p < 0 or q < 0 or p + q >= N // 4:
        raise ValueError(f"ARMA orders must be >= 0 and small against the record, got ({p}, {q}) for N = {N}")
    if p == 0 and q == 0:
        return NoiseModel(np.ones(1), np.ones(1), float(np.mean(x ** 2)))
    if q == 0:
        X = _lags(x, p, p)
        d = _unit_circle(np.r_[1.0, -_ls(X, x[p:])])
        e = scipy.signal.lfilter(d, [1.0], x)[p:]
        return NoiseModel(d, np.ones(1), float(np.mean(e ** 2)))
    ehat, L = _long_ar_innovations(x) if _stage1 is None else _stage1
    s = L + max(p, q)
    R = np.column_stack([_lags(x, p, s), _lags(ehat, q, s)])
    beta = _ls(R, x[s:])
    th0 = np.r_[-beta[:p], _unit_circle(np.r_[1.0, beta[p:]])[1:]]
    skip = max(p, q)
    th = th0
    if refine:
        def resid(th):
            return scipy.signal.lfilter(np.r_[1.0, th[:p]], np.r_[1.0, th[p:]], x)[skip:]
        with np.errstate(all="ignore"):
            sol = scipy.optimize.least_squares(resid, th0, method="lm", xtol=1e-8, ftol=1e-8,
                                               max_nfev=50 * (p + q + 1))
        if np.all(np.isfinite(sol.x)) and np.all(np.abs(np.roots(np.r_[1.0, sol.x[p:]])) < 1.0):
            th = sol.x
    d = _unit_circle(np.r_[1.0, th[:p]])
    c = _unit_circle(np.r_[1.0, th[p:]])
    e = scipy.signal.lfilter(d, c, x)[skip:]
    return NoiseModel(d, c, float(np.mean(e ** 2)))


def select_arma(x, max_p: int = 3, max_q: int = 2) -> NoiseModel:
    """The ARMA(p, q), p <= ``max_p``, q <= ``max_q``, of least BIC = N ln sigma^2 + (p + q) ln N
    (orders chosen on the Hannan-Rissanen estimates, the chosen model then refined)."""
    x = np.asarray(x, float)
    N = x.size
    best, best_bic = None, np.inf
    stage1 = _long_ar_innovations(x) if max_q > 0 else None
    for p in range(max_p + 1):
        for q in range(max_q + 1):
            if p + q >= N // 4:
                continue
            try:
                nm = fit_arma(x, p, q, stage1, refine=False)
            except (np.linalg.LinAlgError, ValueError):
                continue
            bic = N * np.log(max(nm.sigma2, 1e-300)) + (p + q) * np.log(N)
            if bic < best_bic - 1e-9:
                best, best_bic = nm, bic
    if best is not None and best.order[1] > 0:
        best = fit_arma(x, *best.order, stage1)
    return best


def nuisance_basis(den, h: float, N: int, offset=None, initial_state: bool = False):
    """The nuisance signals of a record at t = k h, k = 0..N-1, for a model with denominator
    ``den``: ``1`` (offset), ``t`` (trend), and the sampled impulse responses of s^i/A(s),
    i = 0..n-1 (initial state).  Returns (names, array (N, q))."""
    if offset not in OFFSETS:
        raise ValueError(f"offset must be one of {OFFSETS}, got {offset!r}")
    t = h * np.arange(N)
    names, cols = [], []
    if offset in ("constant", "trend"):
        names.append("offset")
        cols.append(np.ones(N))
    if offset == "trend":
        names.append("trend")
        cols.append(t)
    if initial_state:
        den = np.asarray(den, float)
        n = den.size - 1
        for i in range(n):
            names.append(f"g{i}")
            cols.append(_impulse_response(np.r_[1.0, np.zeros(i)], den, h, N))
    return names, (np.column_stack(cols) if cols else np.zeros((N, 0)))


def _impulse_response(num, den, h, N):
    """Samples at t = k h of the impulse response of the strictly proper num(s)/den(s)."""
    a, b, c, _ = scipy.signal.tf2ss(num, den)
    phi = scipy.linalg.expm(a * h)
    # c phi^k b = the pulse response, one sample early, of the discrete system (phi, b, c, 0)
    nd, dd = scipy.signal.ss2tf(phi, b, c, np.zeros((1, 1)))
    pulse = np.zeros(N + 1)
    pulse[0] = 1.0
    return scipy.signal.lfilter(np.ravel(nd), dd, pulse)[1:]


@dataclass(frozen=True)
class RIVCResult(ThetaView):
    """Result of :func:`rivc` (attributes as :class:`~tuken.ident.SRIVCResult`, and):

    Attributes
    ----------
    noise : NoiseModel or None
        The ARMA noise model (None: white, the SRIVC prefilter).
    nuisance : dict
        Estimated nuisance parameters: ``offset`` [output units], ``trend`` [output units/s],
        ``g0 .. g(n-1)`` (initial-state weights).
    nuisance_se : dict
        Their standard errors.
    nuisance_response : ndarray
        n(t_k), the nuisance part of the record.
    objective : float
        Sum of squared innovations over the error window (``noise=None``: the output-error SSE).
    """

    den: np.ndarray
    num: np.ndarray
    sse: float
    valid: bool
    iterations: int
    converged: bool
    P: np.ndarray
    change: float = float("nan")
    noise: NoiseModel | None = None
    nuisance: dict = field(default_factory=dict)
    nuisance_se: dict = field(default_factory=dict)
    nuisance_response: np.ndarray | None = field(default=None, repr=False)
    objective: float = float("inf")


def resolve_orders(model, r_in: int = 1) -> tuple:
    """``(n, (m_1 .. m_r))`` of a structure: a preset, ``(n, m)`` (every input numerator order m),
    or, for r inputs, ``(n, (m_1, .., m_r))`` with one numerator order per input (0 <= m_k < n)."""
    try:
        n, ms = model
        per_input = not isinstance(ms, (int, np.integer)) and np.ndim(ms) == 1
    except (TypeError, ValueError):
        per_input = False
    if not per_input:
        n, m = resolve_structure(model)
        return n, (m,) * r_in
    ms = tuple(ms)
    if len(ms) != r_in:
        raise ValueError(f"structure {model!r} gives {len(ms)} numerator orders for {r_in} inputs")
    for mk in ms:
        resolve_structure((n, mk))
    return int(n), tuple(int(mk) for mk in ms)


def _noise_of(xi, noise, ewin, fixed=None):
    if noise is None:
        return None
    x = xi[ewin] if ewin is not None else xi
    if fixed is not None:
        return fit_arma(x, *fixed)
    if noise == "auto":
        return select_arma(x)
    return fit_arma(x, *noise)


def rivc(u, y, model, h: float, den0, num0, delay_s=0.0, *, noise="auto", offset=None,
         initial_state: bool = False, window=None, err_window=None, max_iter: int = 30,
         tol: float = 1e-7, se_tol: float = 1e-3, nuisance0=None, warmup: bool = True) -> RIVCResult:
    """Hybrid RIVC estimate (module docstring) of a continuous model from a ZOH input record.

    Parameters
    ----------
    u : array, shape (N,) or (N, r)
        Input samples, held constant over each period (ZOH); several columns: MISO, common
        denominator.
    y : array, shape (N,)
        Output samples.
    model : int, (n, m) or (n, (m_1, .., m_r))
        Preset 1-6, ``(n, m)``, or one numerator order per input (:func:`resolve_orders`).
    h : float
        Sampling period [s].
    den0, num0 : array_like
        Initial model (e.g. the PMF least-squares estimate); ``num0`` one row per input, padded
        with leading zeros to the largest numerator order.
    delay_s : float or array
        Input delay(s) [s], >= 0.
    noise : "auto", (p, q) or None
        ARMA noise-model orders; ``"auto"``: chosen by BIC (:func:`select_arma`, p <= 3,
        q <= 2) in the first three iterations, then kept; None: white noise (SRIVC).
    offset : None, "constant" or "trend"
        Estimate a constant output offset, or an offset and a linear trend.
    initial_state : bool
        Estimate the free response of an initial state (n weights of s^i/A(s) delta).
    window, err_window : bool arrays, optional
        Samples of the IV equations and of the reported SSE/objective (default all).
    max_iter, tol, se_tol
        Iteration limit and convergence tests of :func:`tuken.ident.srivc`.
    nuisance0 : dict, optional
        Initial nuisance values (default zero).
    warmup : bool
        With a noise model, run SRIVC iterations first until they settle (at most 10, and at
        most half of ``max_iter``); False
        for a start that is already a converged fit (a nearby delay, say).

    Returns
    -------
    RIVCResult

    Examples
    --------
    >>> import numpy as np, scipy.signal
    >>> h, rng = 0.05, np.random.default_rng(1)
    >>> u = np.repeat(rng.choice([-1.0, 1.0], 300), 4)
    >>> y0 = simulate([1.5, 3.0], [1.0, 1.2, 4.0], h, u)
    >>> xi = scipy.signal.lfilter([1.0], [1.0, -0.9], rng.normal(0, 0.02, u.size))
    >>> r = rivc(u, y0 + xi + 0.3, (2, 1), h, [1.0, 1.0, 3.0], [1.0, 2.0], noise=(1, 0), offset="constant")
    >>> np.round(r.theta, 1), round(r.nuisance["offset"], 1), round(float(r.noise.d[1]), 1)
    (array([1.2, 4. , 1.5, 3. ]), 0.3, -0.9)
    """
    u = finite_array(u, "u", ndim=(1, 2))
    n, ms = resolve_orders(model, 1 if u.ndim == 1 else u.shape[1])
    m = max(ms)
    h = positive(h, "h")
    y = finite_array(y, "y", ndim=1, min_size=n + m + 2)
    if u.shape[0] != y.size:
        raise ValueError(f"u and y must have the same number of samples, got {u.shape[0]} and {y.size}")
    if noise is not None and noise != "auto":
        try:
            p_, q_ = (int(v) for v in noise)
        except (TypeError, ValueError):
            raise ValueError(f"noise must be 'auto', (p, q) or None, got {noise!r}") from None
        if p_ < 0 or q_ < 0 or p_ > 10 or q_ > 10:
            raise ValueError(f"noise orders must be in 0..10, got {noise!r}")
        noise = (p_, q_)
    if offset not in OFFSETS:
        raise ValueError(f"offset must be one of {OFFSETS}, got {offset!r}")
    U = u[:, None] if u.ndim == 1 else u
    r_in = U.shape[1]
    dl = np.broadcast_to(finite_array(delay_s, "delay_s"), (r_in,)).astype(float)
    if np.any(dl < 0):
        raise ValueError(f"delay_s must be >= 0, got {delay_s!r}")
    den0 = finite_array(den0, "den0", ndim=1)
    num0 = np.atleast_2d(finite_array(num0, "num0", ndim=(1, 2)))
    if den0.size != n + 1 or num0.shape != (r_in, m + 1) or den0[0] == 0:
        raise ValueError(f"den0 must have {n + 1} (leading non-zero) and num0 {r_in} x {m + 1} coefficients "
                         f"for structure {(n, m)}, got {den0.size} and {num0.shape}")
    N = y.size
    win = np.ones(N, bool) if window is None else np.asarray(window, bool)
    ewin = np.ones(N, bool) if err_window is None else np.asarray(err_window, bool)
    den = _stabilise(den0 / den0[0])
    num = num0 / den0[0]
    names, B0 = nuisance_basis(den, h, N, offset, initial_state)
    nq = len(names)
    nuis = np.array([float((nuisance0 or {}).get(k, 0.0)) for k in names])
    # the free numerator coefficients: input k has ms[k] + 1 (the leading ones of its padded row are 0)
    free = np.array([[j >= m - ms[k] for j in range(m + 1)] for k in range(r_in)])
    num = np.where(free, num, 0.0)
    p = n + int(free.sum())
    P = np.full((p + nq, p + nq), np.nan)
    it, converged, change = 0, False, float("nan")
    nmodel, fixed = None, None

    def nuisance_signal(den_, vals):
        if not nq:
            return np.zeros(N)
        return nuisance_basis(den_, h, N, offset, initial_state)[1] @ vals

    # with a noise model: SRIVC iterations first (white prefilter) until they settle, then the
    # Box-Jenkins ones; the iterate of least innovations' SSE is kept if the iteration does not converge
    bj = noise is None or not warmup
    n_bj, n_warm, best = 0, 0, None

    def ident(x):
        return x
    with np.errstate(all="ignore"):
        for it in range(1, max_iter + 1):
            xhat = simulate(num, den, h, U, dl)
            nresp = nuisance_signal(den, nuis)
            filt = ident
            if noise is not None and bj:
                xi = y - xhat - nresp
                nmodel = _noise_of(xi, noise, ewin, fixed)
                if nmodel is None:
                    break
                n_bj += 1
                if noise == "auto" and n_bj >= 3 and fixed is None:
                    fixed = nmodel.order
                e_cur = nmodel.whiten(xi)[ewin]
                obj_cur = float(e_cur @ e_cur)
                # an iterate is a candidate once its covariance came from a Box-Jenkins prefilter
                if (n_bj >= 2 and np.isfinite(obj_cur) and (best is None or obj_cur < best[0])
                        and np.all(np.roots(den).real < 0)):
                    best = (obj_cur, den, num, nuis, P, nmodel)
                filt = nmodel.whiten
            yf, uf, xf = filtered_signals(den, num, h, y, U, dl, m, filt)
            ucols = [uf[k][m - j] for k in range(r_in) for j in range(m + 1) if free[k, j]]
            ncols = []
            if nq:
                Bn = nuisance_basis(den, h, N, offset, False)[1]
                ncols = [filt(Bn[:, i]) for i in range(Bn.shape[1])]
                if initial_state:
                    # (s^i/A_j) delta, sampled exactly
                    ncols += [filt(_impulse_response(np.r_[1.0, np.zeros(i)], den, h, N)) for i in range(n)]
            Phi = np.column_stack([-yf[n - k] for k in range(1, n + 1)] + ucols + ncols)[win]
            Z = np.column_stack([-xf[n - k] for k in range(1, n + 1)] + ucols + ncols)[win]
            step = iv_solve(Phi, Z, yf[n][win])
            if step is None:
                break
            th, P = step
            new_den = _stabilise(np.r_[1.0, th[:n]])
            new_num = np.zeros((r_in, m + 1))
            new_num[free] = th[n:p]
            new_nuis = th[p:]
            old = np.r_[den[1:], num[free], nuis]
            new = np.r_[new_den[1:], new_num[free], new_nuis]
            rel = np.linalg.norm(new - old) / max(np.linalg.norm(np.r_[1.0, old]), 1e-300)
            se = np.sqrt(np.abs(np.diag(P)))
            in_se = float(np.max(np.abs(new - old) / se)) if np.all(se > 0) else float("inf")
            change = in_se
            den, num, nuis = new_den, new_num, new_nuis
            if not bj:
                n_warm += 1
                if rel < 1e-4 or in_se < 0.1 or n_warm >= min(10, max_iter // 2):
                    bj = True
                continue
            if (rel < tol or in_se < se_tol) and (noise != "auto" or fixed is not None):
                converged = True
                break
        if noise is not None and not converged and best is not None:
            r = y - simulate(num, den, h, U, dl) - nuisance_signal(den, nuis)
            nm_end = _noise_of(r, noise, ewin, fixed)
            e_end = nm_end.whiten(r)[ewin] if nm_end is not None else r[ewin]
            if not float(e_end @ e_end) <= best[0]:
                _, den, num, nuis, P, nmodel = best
        nresp = nuisance_signal(den, nuis)
        r = y - simulate(num, den, h, U, dl) - nresp
        sse = float(r[ewin] @ r[ewin])
        if noise is not None:
            nmodel = _noise_of(r, noise, ewin, fixed)
            e = nmodel.whiten(r) if nmodel is not None else r
            objective = float(e[ewin] @ e[ewin])
        else:
            objective = sse
    valid = bool(np.isfinite(sse) and np.isfinite(objective) and np.all(np.isfinite(den))
                 and np.all(np.isfinite(num)) and np.all(np.roots(den).real < 0))
    se_all = np.sqrt(np.abs(np.diag(P)))
    # the covariance in the layout of theta = [a, padded numerator rows]: zero for the fixed zeros
    idx = np.r_[np.arange(n), n + np.flatnonzero(free.ravel())]
    P_out = np.zeros((n + free.size, n + free.size))
    P_out[np.ix_(idx, idx)] = P[:p, :p]
    return RIVCResult(den, num[0] if u.ndim == 1 else num, sse if valid else np.inf, valid, it, converged,
                      P_out, change, nmodel, dict(zip(names, map(float, nuis))),
                      dict(zip(names, map(float, se_all[p:]))), nresp, objective if valid else np.inf)
