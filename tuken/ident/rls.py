"""Least-squares estimators used in the dissertation (Sections 4.3, 5.6; Fortran ``rud``, ``forget``).

* :class:`UDRLS` - recursive least squares in the U-D factorised form of Bierman and
  Thornton, as Fortran ``rud``: P = U D U^T with U unit upper triangular.
* :class:`CovarianceRLS` - the plain covariance update of Eq 5.32.
* :func:`batch_least_squares` - the batch solution (optionally with the prior that a
  recursion started from ``theta = 0, P = p0 I`` implies).
* :func:`ydstie_forgetting` - the variable forgetting factor of Ydstie (Eqs 5.33-5.35),
  clamped from below as in Fortran ``forget``; :func:`forget_listing` reproduces the
  listing's arithmetic including its indexing of the U factor (a finding: for n = 4 it
  reads two of the six off-diagonal elements from the wrong place).
* :func:`recursive_els` - recursive extended least squares (Eqs 4.21-4.24), the
  discrete-time baseline of Section 4.3.

``rud`` versus Eq 5.32 when lam != 1
-----------------------------------
``rud`` computes the gain with alpha = 1 + phi^T P phi and divides D by lam at the
end, i.e. ``P+ = (P - P phi phi^T P / (1 + phi^T P phi)) / lam`` and
``theta+ = theta + P phi e / (1 + phi^T P phi)``.  Eq 5.32 (Astrom-Wittenmark) is
``P+ = (P - P phi phi^T P / (lam + phi^T P phi)) / lam`` and ``theta+ = theta + P+ phi e``.
They coincide for lam = 1.  For lam != 1 the listing's P is Eq 5.32's P divided by
lam: the discount of step k is applied at the end of step k instead of at the start of
step k+1.  With a constant lam, ``rud`` started from P0/lam gives exactly the Eq 5.32
estimates started from P0, and ``P_rud = P_eq / lam`` ever after; with the same P0
the estimates differ by a transient that vanishes as P0 grows.  With a *variable*
lam(k) (Ydstie) ``rud`` equals Eq 5.32 driven by the forgetting sequence delayed by
one sample.  Both are offered: ``UDRLS(form="rud")`` (default) and ``form="eq5.32"``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _kernels
from ._checks import finite_array

__all__ = [
    "UDRLS",
    "CovarianceRLS",
    "batch_least_squares",
    "ydstie_forgetting",
    "forget_listing",
    "ud_pack",
    "recursive_els",
    "ELSResult",
]

_FORMS = ("rud", "eq5.32")


def _check_n(n):
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"number of parameters n must be a positive integer, got {n!r}")


def _check_lam(lam):
    if not (np.isfinite(lam) and 0.0 < lam <= 1.0):
        raise ValueError(f"forgetting factor lam must be in (0, 1], got {lam!r}")


def _check_init(n, p0, lam, form):
    _check_n(n)
    if not (np.isfinite(p0) and p0 > 0):
        raise ValueError(f"p0 must be a positive number, got {p0!r}")
    _check_lam(lam)
    if form not in _FORMS:
        raise ValueError(f"form must be one of {_FORMS}, got {form!r}")


def _update_args(phi, n, lam):
    """The regressor as a float vector of length ``n`` and a checked forgetting factor."""
    phi = np.asarray(phi, dtype=float).ravel()
    if phi.size != n:
        raise ValueError(f"phi must have {n} elements, got {phi.size}")
    lam = float(lam)
    _check_lam(lam)
    return phi, lam


def ud_update(U: list, D: list, theta: list, phi: list, err: float, lam: float = 1.0) -> None:
    """One Bierman-Thornton U-D measurement update, in place, on plain Python lists.

    ``U`` (unit upper triangular, list of rows), ``D`` (diagonal) factor P = U D U^T; ``theta`` is
    moved by the gain times the a-priori error ``err``; the updated factors are divided by ``lam``
    (the listing's ``rud``).  Plain floats because the adaptive regulator calls this 50 times per
    simulated second.
    """
    n = len(D)
    # f = U^T phi, v = D f
    f = [phi[j] + sum(U[i][j] * phi[i] for i in range(j)) for j in range(n)]
    v = [D[j] * f[j] for j in range(n)]
    K = [0.0] * n
    alpha = 1.0 + v[0] * f[0]
    D[0] = D[0] / alpha / lam
    K[0] = v[0]
    for j in range(1, n):
        a_last = alpha
        alpha = a_last + v[j] * f[j]
        D[j] = D[j] * a_last / alpha / lam
        p = -f[j] / a_last
        for i in range(j):
            uij = U[i][j]
            U[i][j] = uij + K[i] * p
            K[i] = K[i] + uij * v[j]
        K[j] = v[j]
    g = err / alpha
    for i in range(n):
        theta[i] += K[i] * g


def ud_quadratic_form(U: list, D: list, phi) -> float:
    """w = phi^T P phi from the U-D factors (plain lists): sum_j D_j (U^T phi)_j^2 (Eq 5.35's w)."""
    w = 0.0
    for j in range(len(D)):
        f = phi[j]
        for i in range(j):
            f += U[i][j] * phi[i]
        w += D[j] * f * f
    return w


class UDRLS:
    """Recursive least squares with U-D factorisation (Bierman-Thornton; Fortran ``rud``).

    Parameters
    ----------
    n : number of parameters.
    p0 : initial covariance P(0) = p0 * I (the listing uses 1e10; ``tmodel5`` uses 1e3,
        ENGINE 1e6).
    lam : default forgetting factor (1 = no forgetting).  ``update`` accepts a per-step
        value (the adaptive regulator passes Ydstie's lam).
    theta0 : initial parameter vector (default zeros, as the listing).
    form : ``"rud"`` (listing) or ``"eq5.32"``; they differ only for lam != 1 (module doc).

    Attributes: ``theta`` (copy), ``P`` (= U D U^T), ``U``, ``D``, ``n_rejected`` (samples
    skipped because ``phi`` or ``y`` had a NaN/infinite value: such a sample leaves ``theta``
    and ``P`` unchanged and ``update`` returns NaN, so one bad measurement cannot make the
    estimate NaN for ever).

    Examples
    --------
    >>> import numpy as np
    >>> est = UDRLS(2, p0=1e6)
    >>> for x in np.linspace(0.1, 2.0, 20):
    ...     _ = est.update([x, 1.0], 3.0 * x - 1.0)
    >>> np.round(est.theta, 4)
    array([ 3., -1.])
    >>> _ = est.update([np.nan, 1.0], 2.0)   # skipped and counted
    >>> est.n_rejected, bool(np.all(np.isfinite(est.theta)))
    (1, True)
    """

    def __init__(self, n: int, p0: float = 1e10, lam: float = 1.0, theta0=None, form: str = "rud"):
        _check_init(n, p0, lam, form)
        self.n, self.lam, self.form = int(n), float(lam), form
        self.n_rejected = 0
        self._D = [float(p0)] * self.n
        self._U = [[1.0 if i == j else 0.0 for j in range(self.n)] for i in range(self.n)]
        if theta0 is None:
            self._theta = [0.0] * self.n
        else:
            t = np.asarray(theta0, dtype=float).ravel()
            if t.size != self.n:
                raise ValueError(f"theta0 must have {self.n} elements, got {t.size}")
            self._theta = [float(v) for v in t]

    # -- views ------------------------------------------------------------
    @property
    def theta(self) -> np.ndarray:
        return np.array(self._theta)

    @property
    def U(self) -> np.ndarray:
        return np.array(self._U)

    @property
    def D(self) -> np.ndarray:
        return np.array(self._D)

    @property
    def P(self) -> np.ndarray:
        U = self.U
        return (U * self.D) @ U.T

    def quadratic_form(self, phi) -> float:
        """w = phi^T P phi computed from the factors (what Eq 5.35 needs)."""
        f = self.U.T @ np.asarray(phi, dtype=float)
        return float(np.sum(self.D * f * f))

    def prediction_error(self, phi, y) -> float:
        return float(y) - float(np.dot(self._theta, np.asarray(phi, dtype=float)))

    # -- update -----------------------------------------------------------
    def update(self, phi, y, lam: float | None = None) -> float:
        """One measurement ``y = phi^T theta + e``.  Returns the a-priori error e."""
        phi, lam = _update_args(phi, self.n, self.lam if lam is None else lam)
        if not (np.all(np.isfinite(phi)) and np.isfinite(y)):
            self.n_rejected += 1
            return float("nan")
        n, U, D, th = self.n, self._U, self._D, self._theta
        ph = phi.tolist()
        err = float(y) - sum(t * p for t, p in zip(th, ph))
        if self.form == "eq5.32" and lam != 1.0:
            for j in range(n):
                D[j] /= lam
            lam_post = 1.0
        else:
            lam_post = lam
        ud_update(U, D, th, ph, err, lam_post)
        return err

    def packed(self):
        """``(diag, ofdiag)`` exactly as the listing stores them (ofdiag column-packed:
        U[0,1], U[0,2], U[1,2], U[0,3], ...)."""
        return np.array(self._D), ud_pack(self.U)


def ud_pack(U) -> np.ndarray:
    """Column-wise packing of the strict upper triangle used by ``rud``.

    Parameters
    ----------
    U : array_like, shape (n, n)
        Unit upper-triangular factor of P = U D U^T.

    Returns
    -------
    ndarray, shape (n (n - 1) / 2,)
        U[0,1], U[0,2], U[1,2], U[0,3], ... (the listing's ``ofdiag``).

    Examples
    --------
    >>> ud_pack([[1.0, 2.0, 3.0], [0.0, 1.0, 4.0], [0.0, 0.0, 1.0]])
    array([2., 3., 4.])
    """
    U = np.asarray(U)
    n = U.shape[0]
    return np.array([U[i, j] for j in range(1, n) for i in range(j)])


class CovarianceRLS:
    """Plain covariance-form recursive least squares, Eq 5.32 (or the ``rud`` form).

    ``form="eq5.32"`` (default): P+ = [P - P phi phi^T P/(lam + phi^T P phi)]/lam,
    theta+ = theta + P+ phi e.  ``form="rud"``: the listing's variant (module doc).

    Parameters
    ----------
    n : int
        Number of parameters.
    p0 : float
        Initial covariance P(0) = p0 I.
    lam : float
        Forgetting factor in (0, 1] (per update overridable).
    theta0 : array_like, optional
        Initial estimate (default zeros).
    form : {"eq5.32", "rud"}
        Update form (above).

    Examples
    --------
    >>> est = CovarianceRLS(2)
    >>> for x in range(1, 6):
    ...     e = est.update([x, 1.0], 2.0 * x + 1.0)
    >>> np.round(est.theta, 6)
    array([2., 1.])
    """

    def __init__(self, n: int, p0: float = 1e10, lam: float = 1.0, theta0=None, form: str = "eq5.32"):
        _check_init(n, p0, lam, form)
        self.n, self.lam, self.form = int(n), float(lam), form
        self.n_rejected = 0
        self.P = float(p0) * np.eye(self.n)
        self.theta = np.zeros(self.n) if theta0 is None else np.asarray(theta0, dtype=float).copy()

    def update(self, phi, y, lam: float | None = None) -> float:
        phi, lam = _update_args(phi, self.n, self.lam if lam is None else lam)
        if not (np.all(np.isfinite(phi)) and np.isfinite(y)):
            self.n_rejected += 1          # skipped, as in UDRLS
            return float("nan")
        err = float(y) - float(self.theta @ phi)
        Pphi = self.P @ phi
        w = float(phi @ Pphi)
        if self.form == "eq5.32":
            self.P = (self.P - np.outer(Pphi, Pphi) / (lam + w)) / lam
            self.theta = self.theta + (self.P @ phi) * err
        else:
            self.theta = self.theta + Pphi * err / (1.0 + w)
            self.P = (self.P - np.outer(Pphi, Pphi) / (1.0 + w)) / lam
        self.P = 0.5 * (self.P + self.P.T)
        return err


def batch_least_squares(Phi, y, p0: float | None = None, weights=None) -> np.ndarray:
    """Least-squares solution of ``y ~ Phi theta``.

    ``p0=None``: the ordinary solution (``numpy.linalg.lstsq`` on column-scaled data).
    ``p0`` given: the solution a recursion started at theta = 0, P = p0 I reaches with
    lam = 1, i.e. ``(I/p0 + Phi^T W Phi)^-1 Phi^T W y``.

    Parameters
    ----------
    Phi : array_like, shape (N, p)
        Regressors, one row per sample.
    y : array_like, shape (N,)
        Targets.
    p0 : float, optional
        Initial covariance of the equivalent recursion (None: ordinary least squares).
    weights : array_like, shape (N,), optional
        Non-negative sample weights W.

    Returns
    -------
    ndarray, shape (p,)
        theta.

    Raises
    ------
    ValueError
        Non-finite data, shapes that do not match, p0 not positive.

    Examples
    --------
    >>> Phi = np.column_stack([np.arange(5.0), np.ones(5)])
    >>> np.round(batch_least_squares(Phi, 2.0 * np.arange(5.0) + 1.0), 10)
    array([2., 1.])
    """
    Phi = finite_array(Phi, "Phi")
    y = finite_array(y, "y").ravel()
    if Phi.ndim != 2 or Phi.shape[0] != y.size:
        raise ValueError(f"Phi must be (N, p) with N = len(y) = {y.size}, got {Phi.shape}")
    if weights is not None:
        w = np.sqrt(np.asarray(weights, dtype=float).ravel())
        Phi, y = Phi * w[:, None], y * w
    if p0 is None:
        scale = np.sqrt(np.sum(Phi ** 2, axis=0))
        scale[scale == 0] = 1.0
        sol, *_ = np.linalg.lstsq(Phi / scale, y, rcond=None)
        return sol / scale
    if not (np.isfinite(p0) and p0 > 0):
        raise ValueError(f"p0 must be a positive number, got {p0!r}")
    p = Phi.shape[1]
    # augmented least squares: rows sqrt(1/p0) I with target 0 (well conditioned)
    A = np.vstack([Phi, np.eye(p) / np.sqrt(p0)])
    b = np.concatenate([y, np.zeros(p)])
    scale = np.sqrt(np.sum(A ** 2, axis=0))
    sol, *_ = np.linalg.lstsq(A / scale, b, rcond=None)
    return sol / scale


def ydstie_forgetting(error: float, w: float, sigma: float = 0.5, lam_min: float | None = 0.95) -> float:
    """Variable forgetting factor of Ydstie et al. (Eqs 5.33-5.35).

    lam = (n + sqrt(n^2 + 4 w)) / 2 with n = 1 - w - error^2 / sigma, where ``error`` is
    the a-priori prediction error and ``w = phi^T P phi`` (Eq 5.35).  The result lies in
    (0, 1]; it is 1 when error = 0.  Fortran ``forget`` clamps it from below at
    ``lammin = 0.95`` (not in the text); pass ``lam_min=None`` for the bare equation.
    ``sigma`` is the tuning constant sigma_o (0.5 in the experiments).

    Parameters
    ----------
    error : float
        A-priori prediction error e(k).
    w : float
        phi^T P phi (>= 0).
    sigma : float
        Tuning constant sigma_o (> 0).
    lam_min : float or None
        Lower clamp of the listing (None: none).

    Returns
    -------
    float
        The forgetting factor lam(k).

    Raises
    ------
    ValueError
        ``sigma`` not positive or ``w`` negative.

    Examples
    --------
    >>> ydstie_forgetting(0.0, 0.1), round(ydstie_forgetting(0.5, 0.1, lam_min=None), 4)
    (1.0, 0.5742)
    """
    if not (np.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma must be positive, got {sigma!r}")
    if not (np.isfinite(w) and w >= 0):
        raise ValueError(f"w = phi^T P phi must be >= 0, got {w!r}")
    nk = 1.0 - w - float(error) ** 2 / sigma
    lam = 0.5 * (nk + np.sqrt(nk * nk + 4.0 * w))
    if lam_min is not None:
        lam = max(lam, float(lam_min))
    return float(lam)


def forget_listing(phi, theta, diag, ofdiag, sigma: float = 0.5, lam_min: float = 0.95, y: float = 0.0):
    """Fortran ``forget`` to the letter, returning ``(lam, w_listing)``.

    The listing forms ``tv(i) = fi(i) + sum_j ofdiag(k) fi(j)`` with ``k`` starting at
    i-1 and stepping by n-j-1: that is *row-wise* packing of U, whereas ``rud`` stores
    U *column-wise*.  For n <= 2 both coincide; for n = 3, 4 the listing's w is not
    phi^T P phi (finding F-forget).  Use :func:`ydstie_forgetting` with
    ``UDRLS.quadratic_form`` for the equation.

    Parameters
    ----------
    phi : array_like, shape (n,)
        Regressor.
    theta : array_like, shape (n,)
        Current estimate.
    diag, ofdiag : array_like
        The U-D factors as ``rud`` stores them (:meth:`UDRLS.packed`).
    sigma, lam_min : float
        As :func:`ydstie_forgetting`.
    y : float
        The measurement (the error is y - phi^T theta).

    Returns
    -------
    lam : float
        The clamped forgetting factor.
    w_listing : float
        The listing's quadratic form.

    Examples
    --------
    >>> est = UDRLS(2, p0=1.0)
    >>> lam, w = forget_listing([1.0, 0.5], est.theta, *est.packed(), y=0.2)
    >>> round(float(lam), 4), bool(w == est.quadratic_form([1.0, 0.5]))   # n = 2: w = phi^T P phi
    (0.9651, True)
    """
    phi = np.asarray(phi, dtype=float)
    n = phi.size
    err = float(y) - float(np.dot(phi, theta))
    w = 0.0
    for i in range(1, n + 1):
        tv = phi[i - 1]
        k = i - 1
        for j in range(1, i):
            tv += ofdiag[k - 1] * phi[j - 1]
            k = k + n - j - 1
        w += tv * diag[i - 1] * tv
    npar = 1.0 - w - err ** 2 / sigma
    lam = 0.5 * (npar + np.sqrt(npar ** 2 + 4.0 * w))
    return max(lam, lam_min), w


@dataclass(frozen=True)
class ELSResult:
    """Recursive extended least squares result: ``theta = [-a1.., b1.., c1..]`` (Eq 4.21),
    ``history`` (N, p), ``residuals``; ``a``, ``b``, ``c`` in the sign convention of
    A(z) = z^na + a1 z^(na-1) + ... (Eq 4.1).

    Attributes
    ----------
    theta : ndarray
        Final estimate ``[-a1.., b1.., c1..]``.
    history : ndarray, shape (N, p)
        Estimate after each sample.
    residuals : ndarray, shape (N,)
        eps(k) used in the regressor.
    na, nb, nc : int
        Orders of A, B and C.

    Examples
    --------
    >>> r = ELSResult(np.array([1.5, -0.7, 1.0, 0.5]), np.zeros((1, 4)), np.zeros(1), 2, 1, 1)
    >>> r.a, r.b, r.c
    (array([-1.5,  0.7]), array([1.]), array([0.5]))
    """

    theta: np.ndarray
    history: np.ndarray
    residuals: np.ndarray
    na: int
    nb: int
    nc: int

    @property
    def a(self):
        return -self.theta[: self.na]

    @property
    def b(self):
        return self.theta[self.na: self.na + self.nb]

    @property
    def c(self):
        return self.theta[self.na + self.nb:]


def recursive_els(u, y, na: int = 2, nb: int = 2, nc: int = 2, p0: float = 1e4,
                  lam: float = 1.0, noise_term: str = "prediction") -> ELSResult:
    """Recursive extended least squares (Eqs 4.21-4.24).

    phi(k) = [y(k-1)..y(k-na), u(k-1)..u(k-nb), eps(k-1)..eps(k-nc)], theta =
    [-a, b, c].  ``noise_term="prediction"`` uses eps(k) = y(k) - phi^T(k) theta(k-1)
    (Eq 4.23, as the text); ``"residual"`` uses the a-posteriori residual
    y(k) - phi^T(k) theta(k) (the usual, better-behaved choice, Ljung).
    The dissertation gives no P(0); ``p0`` is ours (documented in the experiments).

    Parameters
    ----------
    u, y : array_like, shape (N,)
        Input and output samples.
    na, nb, nc : int
        Orders of A(z), B(z) and C(z) (Eq 4.1).
    p0 : float
        Initial covariance P(0) = p0 I.
    lam : float
        Forgetting factor.
    noise_term : {"prediction", "residual"}
        How eps(k) is formed (above).

    Returns
    -------
    ELSResult

    Raises
    ------
    ValueError
        Unknown ``noise_term``, non-finite data or lengths that differ.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> u = rng.standard_normal(3000)
    >>> y = np.zeros(3000)
    >>> for k in range(2, 3000):
    ...     y[k] = 1.5 * y[k - 1] - 0.7 * y[k - 2] + u[k - 1] + 0.5 * u[k - 2]
    >>> np.round(recursive_els(u, y, nc=1).theta[:4], 3)
    array([ 1.5, -0.7,  1. ,  0.5])
    """
    if noise_term not in ("prediction", "residual"):
        raise ValueError(f"noise_term must be 'prediction' or 'residual', got {noise_term!r}")
    u = finite_array(u, "u").ravel()
    y = finite_array(y, "y").ravel()
    if u.size != y.size:
        raise ValueError(f"u and y must have the same length, got {u.size} and {y.size}")
    p = na + nb + nc
    est = UDRLS(p, p0=p0, lam=lam)           # checks p0 and lam
    if noise_term == "prediction":
        fast = _kernels.els_prediction(u, y, na, nb, nc, p0, lam)
        if fast is not None:                  # the compiled mirror of the loop below
            return ELSResult(fast[0], fast[1], fast[2], na, nb, nc)
    eps = np.zeros(y.size)
    hist = np.zeros((y.size, p))
    m = max(na, nb, nc)
    for k in range(y.size):
        phi = np.zeros(p)
        for i in range(1, na + 1):
            phi[i - 1] = y[k - i] if k - i >= 0 else 0.0
        for i in range(1, nb + 1):
            phi[na + i - 1] = u[k - i] if k - i >= 0 else 0.0
        for i in range(1, nc + 1):
            phi[na + nb + i - 1] = eps[k - i] if k - i >= 0 else 0.0
        if k >= m:
            e = est.update(phi, y[k])
        else:
            e = y[k] - float(est.theta @ phi)
        eps[k] = e if noise_term == "prediction" else y[k] - float(est.theta @ phi)
        hist[k] = est.theta
    return ELSResult(est.theta, hist, eps, na, nb, nc)
