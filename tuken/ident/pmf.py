"""Poisson moment functionals (PMF): the Poisson filter chain of Chapter 4.

The k-th Poisson moment functional of a signal f about t0 (Eqs 4.7-4.8) is the
output at t0 of the (k+1)-th stage of a chain of identical filters 1/(s+lam)
driven by f (Fig 4.1)::

    f_k(t) = [1/(s+lam)^(k+1)] f        (zero initial conditions)

This module computes these moments from sampled data

* for whole arrays (vectorised, ``scipy.signal.lfilter`` on the discretised
  transfer functions 1/(s+lam)^(k+1), exactly as the Fortran ``tmodel*``
  routines do with their constants ``bf1, af1, bs1, bs2, as1, as2, bt*, at*,
  bfo*, afo*``), see :func:`pmf_moments`;
* sample by sample for the adaptive regulator (:class:`PoissonFilterChain`,
  the state-space form of the same chain; the PROGRAM ENGINE listing runs it
  at 50 Hz);
* exactly (in closed form) for a step input with an arbitrary, also
  fractional, delay (:func:`step_moments`), because M_k of a step is a
  regularised incomplete gamma function.

The hold assumption matters.  ``hold="zoh"`` (the listing) is exact for a
piecewise-constant signal such as the actuator command, but the listing also
applies it to the *measured torque*, which is not piecewise constant: the
zero-order-hold filter treats y as held at its left sample over each interval,
i.e. delays it by about h/2.  With noise-free data this biases the estimate
(see ``book/findings/findings_ident.md``).  ``hold="foh"`` (triangle hold, linear
interpolation between samples) is exact for piecewise-linear signals and has an
O(h^2) error for smooth ones; it is the default for the output in
``identify_step(method="pmf")``.

Table 4.1 (derivative identities) is :func:`derivative_moment`.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import comb, factorial

import numpy as np
import scipy.linalg
import scipy.signal
import scipy.special

from . import _kernels
from ._checks import finite_array

__all__ = [
    "PoissonFilterBank",
    "poisson_filter_coefficients",
    "pmf_moments",
    "pmf_moments_loop",
    "PoissonFilterChain",
    "derivative_moment",
    "step_moments",
]

_HOLDS = ("zoh", "foh")


def _check_common(h, lam, order, hold):
    if not np.isfinite(h) or h <= 0:
        raise ValueError(f"sampling period h must be a positive number, got {h!r}")
    if not np.isfinite(lam) or lam < 0:
        raise ValueError(f"Poisson filter pole lam must be >= 0, got {lam!r}")
    if int(order) != order or order < 0:
        raise ValueError(f"order must be a non-negative integer, got {order!r}")
    if hold not in _HOLDS:
        raise ValueError(f"hold must be one of {_HOLDS}, got {hold!r}")


_HOLD: dict = {}


def _chain_ss(lam: float, order: int):
    """State space of the chain: x0' = -lam x0 + u, xk' = -lam xk + x(k-1)."""
    n = order + 1
    A = -lam * np.eye(n) + np.eye(n, k=-1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    return A, B


def _hold_matrices(A, B, h):
    """Phi, Gamma1, Gamma2 such that, for an input linear over [0, h],
    x(h) = Phi x(0) + Gamma1 u(0) + Gamma2 (u(h) - u(0)).  (ZOH uses Gamma1 only.)"""
    n, m = B.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A * h
    M[:n, n:n + m] = B * h
    M[n:n + m, n + m:] = np.eye(m)
    E = scipy.linalg.expm(M)
    return E[:n, :n], E[:n, n:n + m], E[:n, n + m:]


def _step_and_ramp(t, lam, m):
    """Step and ramp responses of 1/(s+lam)^m at times t (closed form)."""
    t = np.asarray(t, dtype=float)
    if lam > 0:
        s = scipy.special.gammainc(m, lam * t) / lam ** m
        r = (t * scipy.special.gammainc(m, lam * t)
             - (m / lam) * scipy.special.gammainc(m + 1, lam * t)) / lam ** m
    else:
        s = t ** m / factorial(m)
        r = t ** (m + 1) / factorial(m + 1)
    return s, r


def _poisson_tf_discrete(h, lam, m, hold):
    """Discretisation of 1/(s+lam)^m in powers of z^-1, from the sampled step
    (ZOH) or ramp (FOH) response, which keeps full relative accuracy even for the
    tiny leading coefficients (a state-space/ss2tf route loses ~1e-6 relative on
    ``bfo1``)."""
    p = np.exp(-lam * h)
    den = np.array([comb(m, i) * (-p) ** i for i in range(m + 1)])
    tj = h * np.arange(m + 3)
    s, r = _step_and_ramp(tj, lam, m)
    if hold == "zoh":
        ds = np.diff(np.concatenate([[0.0], s]))  # ds[l] = s_l - s_(l-1), s_0 = 0
        num = np.array([sum(den[i] * ds[l - i] for i in range(0, min(l, m) + 1)) for l in range(m + 1)])
        num[0] = 0.0
    else:
        c = np.convolve(den, [1.0, -2.0, 1.0])
        num = np.array([sum(c[i] * r[l + 1 - i] for i in range(0, min(l + 1, c.size - 1) + 1))
                        for l in range(m + 1)]) / h
    return num, den


@dataclass(frozen=True)
class PoissonFilterBank:
    """Discretised Poisson filters 1/(s+lam)^(k+1), k = 0..order.

    ``num[k]``, ``den[k]`` are coefficient arrays in powers of z^-1 (the
    ``scipy.signal.lfilter`` convention); ``den[k][0] == 1``.  For ``hold="zoh"``
    ``num[k][0] == 0`` and ``num[k][1:]`` are the listing's ``bf1`` / ``bs1, bs2``
    / ``bt1..bt3`` / ``bfo1..bfo4``; ``den[k][1:]`` are ``af1`` / ``as1, as2`` /
    ``at1..at3`` / ``afo1..afo4``.

    Attributes
    ----------
    h : float
        Sampling period [s].
    lam : float
        Filter pole [rad/s].
    order : int
        Highest moment index k.
    hold : str
        ``"zoh"`` or ``"foh"``.
    num, den : tuple of arrays
        Filter coefficients, one pair per moment (above).

    Examples
    --------
    >>> bank = poisson_filter_coefficients(0.02, 1.0, 1)
    >>> round(float(bank.num[0][1]), 10), round(float(bank.den[0][1]), 12)   # listing's bf1, af1
    (0.0198013267, -0.980198673307)
    >>> bank.filter(np.ones(3)).shape
    (2, 3)
    """

    h: float
    lam: float
    order: int
    hold: str
    num: tuple
    den: tuple

    def filter(self, x) -> np.ndarray:
        """Moments of the sampled signal ``x`` (shape (order+1, len(x))).

        Computed with the exact state-space chain, one first-order recursion per stage
        (vectorised with ``lfilter``); mathematically identical to filtering with
        ``num[k], den[k]`` but free of the round-off of a direct-form filter with a
        (k+1)-fold pole near z = 1 (about 1e-6 relative for k = 3 at h = 0.02).
        """
        x = np.concatenate([[0.0], np.asarray(x, dtype=float).ravel()])  # zero before sample 0
        key = (self.lam, self.order, self.h)
        if key not in _HOLD:                       # the chain's matrices, once per (lam, order, h)
            if len(_HOLD) > 256:
                _HOLD.clear()
            _HOLD[key] = _hold_matrices(*_chain_ss(self.lam, self.order), self.h)
        Phi, G1, G2 = _HOLD[key]
        fast = _kernels.chain_filter(x, Phi, G1, G2, self.order, self.hold)      # compiled mirror, or None
        if fast is not None:
            return fast[:, 1:]
        p = Phi[0, 0]
        xn = np.concatenate([x[1:], [0.0]])
        out = np.empty((self.order + 1, x.size))
        for k in range(self.order + 1):
            if self.hold == "zoh":
                w = G1[k, 0] * x
            else:
                w = (G1[k, 0] - G2[k, 0]) * x + G2[k, 0] * xn
            for i in range(k):
                w = w + Phi[k, i] * out[i]
            out[k] = scipy.signal.lfilter([0.0, 1.0], [1.0, -p], w)
        return out[:, 1:]

    def _repr_html_(self) -> str:
        rows = "".join(
            f"<tr><td>1/(s+{self.lam:g})<sup>{k + 1}</sup></td><td>{np.array2string(b, precision=12)}</td>"
            f"<td>{np.array2string(a, precision=15)}</td></tr>"
            for k, (b, a) in enumerate(zip(self.num, self.den))
        )
        return (f"<table><caption>Poisson filters, {self.hold.upper()}, h={self.h:g} s</caption>"
                f"<tr><th>filter</th><th>num (z^-1)</th><th>den (z^-1)</th></tr>{rows}</table>")


def poisson_filter_coefficients(h: float = 0.02, lam: float = 1.0, order: int = 3,
                                hold: str = "zoh") -> PoissonFilterBank:
    """Discretise the Poisson filters 1/(s+lam)^(k+1), k = 0..order (Eqs 4.7-4.8, Fig 4.1).

    Parameters
    ----------
    h : sampling period in seconds (the dissertation uses 0.02 s, 50 Hz).
    lam : filter pole lam > 0 in rad/s (the dissertation uses 1.0, "state variable
        filters"; lam = 0 gives a chain of pure integrators).
    order : highest moment index k; ``order=3`` returns the four filters used
        by Fortran ``tmodel4``-``tmodel6``.
    hold : ``"zoh"`` (exact for piecewise-constant signals; the listing's choice for
        both input and output) or ``"foh"`` (triangle hold, exact for piecewise-linear
        signals; the numerator then has a z^0 term, i.e. the filter uses the current sample).

    The coefficients are computed from the exact matrix exponential of each filter's
    state-space form.  With h = 0.02 and lam = 1 the ZOH set equals the constants
    typed into the listing (``bf1 = 0.0198013267``, ``af1 = -0.980198673306755``, ...)
    to better than 1e-9 relative.

    Returns
    -------
    PoissonFilterBank
        The discretised filters (``.num``, ``.den``, ``.filter(x)``).

    Raises
    ------
    ValueError
        ``h`` or ``lam`` not positive (lam = 0 allowed), ``order`` < 0, unknown ``hold``.

    Examples
    --------
    >>> bank = poisson_filter_coefficients(0.02, 1.0, 3, "zoh")
    >>> len(bank.num), float(np.round(bank.num[0][1], 10))
    (4, 0.0198013267)
    """
    _check_common(h, lam, order, hold)
    order = int(order)
    nums, dens = [], []
    for k in range(order + 1):
        b, a = _poisson_tf_discrete(h, lam, k + 1, hold)
        nums.append(b)
        dens.append(a)
    return PoissonFilterBank(float(h), float(lam), order, hold, tuple(nums), tuple(dens))


def pmf_moments(x, h: float = 0.02, lam: float = 1.0, order: int = 3, hold: str = "zoh") -> np.ndarray:
    """Vectorised Poisson moment functionals of a sampled signal.

    Returns an array of shape ``(order+1, len(x))`` whose row k is the k-th moment
    f_k at every sample instant t_j = j*h (zero initial state, x assumed zero before
    the first sample).  Row k, ZOH, equals the listing recursion, e.g. for k = 0
    ``f0(j) = bf1*b(j-1) - af1*f0(j-1)``.

    Parameters
    ----------
    x : array_like, shape (N,)
        Samples x_0..x_{N-1} at t_j = j h (finite).
    h : float
        Sampling period [s].
    lam : float
        Poisson filter pole [rad/s] (Eq 4.7).
    order : int
        Highest moment index.
    hold : {"zoh", "foh"}
        Inter-sample assumption (see :func:`poisson_filter_coefficients`).

    Returns
    -------
    ndarray, shape (order + 1, N)
        Row k: the moment f_k(t_j).

    Raises
    ------
    ValueError
        Non-finite or non-1-D ``x``, bad ``h``, ``lam``, ``order`` or ``hold``.

    Examples
    --------
    >>> m = pmf_moments(np.ones(2001), h=0.01, lam=2.0, order=1)   # unit step
    >>> np.round(m[:, -1], 4)          # 1/lam and 1/lam^2 at t = 20 s
    array([0.5 , 0.25])
    """
    x = finite_array(x, "x", ndim=1)
    return poisson_filter_coefficients(h, lam, order, hold).filter(x)


def pmf_moments_loop(x, h: float = 0.02, lam: float = 1.0, order: int = 3, hold: str = "zoh") -> np.ndarray:
    """The same as :func:`pmf_moments`, computed sample by sample with
    :class:`PoissonFilterChain` (the streaming path; used by the benchmark).

    Parameters
    ----------
    x : array_like, shape (N,)
        Samples at t_j = j h.
    h, lam, order, hold
        As for :func:`pmf_moments`.

    Returns
    -------
    ndarray, shape (order + 1, N)
        The moments, equal to :func:`pmf_moments` to round-off.

    Examples
    --------
    >>> x = np.sin(0.1 * np.arange(50))
    >>> bool(np.allclose(pmf_moments_loop(x, lam=2.0), pmf_moments(x, lam=2.0), atol=1e-12))
    True
    """
    chain = PoissonFilterChain(h, lam, order, hold)
    x = np.asarray(x, dtype=float)
    out = np.empty((order + 1, x.size))
    for j, xj in enumerate(x):
        out[:, j] = chain.update(xj)
    return out


class PoissonFilterChain:
    """Streaming Poisson filter chain (Fig 4.1) for one signal.

    ``update(x_j)`` takes the newest sample and returns the moments
    ``[f_0, ..., f_order]`` at that instant.  With ``hold="zoh"`` the moments at
    t_j depend on samples up to x_(j-1) (the input is held over [t_(j-1), t_j)),
    exactly like the listing's recursions; with ``hold="foh"`` they also use x_j.
    The state is the vector of stage outputs (a Jordan chain), propagated with the
    exact matrix exponential, so the result equals :func:`pmf_moments`.

    Parameters
    ----------
    h, lam, order, hold
        Sampling period [s], filter pole [rad/s], highest moment index and inter-sample
        assumption, as for :func:`poisson_filter_coefficients`.

    Examples
    --------
    >>> chain = PoissonFilterChain(0.01, lam=2.0, order=1)
    >>> for _ in range(2001):
    ...     f = chain.update(1.0)                 # unit step
    >>> np.round(f, 4)                             # 1/lam and 1/lam^2 after 20 s
    array([0.5 , 0.25])
    """

    def __init__(self, h: float = 0.02, lam: float = 1.0, order: int = 3, hold: str = "zoh"):
        _check_common(h, lam, order, hold)
        self.h, self.lam, self.order, self.hold = float(h), float(lam), int(order), hold
        A, B = _chain_ss(lam, self.order)
        self._Phi, G1, G2 = _hold_matrices(A, B, h)
        self._G1 = G1[:, 0]
        self._G2 = G2[:, 0]
        self.reset()

    def reset(self) -> None:
        """Zero state, previous sample taken as 0."""
        self.state = np.zeros(self.order + 1)
        self._prev = 0.0

    def update(self, x: float) -> np.ndarray:
        x = float(x)
        if self.hold == "zoh":
            self.state = self._Phi @ self.state + self._G1 * self._prev
        else:
            self.state = self._Phi @ self.state + self._G1 * self._prev + self._G2 * (x - self._prev)
        self._prev = x
        return self.state.copy()


def derivative_moment(moments, i: int, k: int, lam: float = 1.0) -> np.ndarray:
    """M_k[d^i f / dt^i] from the moments f_0..f_k (Table 4.1, zero initial conditions).

    M_k[f^(i)] = sum_{j=0}^{i} C(i, j) (-lam)^j f_(k-i+j), for 0 <= i <= k.
    ``moments`` has the moment index on its first axis.

    Parameters
    ----------
    moments : array_like, shape (>= k + 1, ...)
        f_0..f_k of the signal f (moment index first).
    i : int
        Derivative order, 0 <= i <= k.
    k : int
        Moment index.
    lam : float
        Poisson filter pole [rad/s] the moments were computed with.

    Returns
    -------
    ndarray
        M_k[f^(i)], the shape of one moment row.

    Raises
    ------
    ValueError
        ``i`` outside 0..k, or fewer than k + 1 moments.

    Examples
    --------
    >>> t = 0.01 * np.arange(3001)
    >>> m = step_moments(1.0, 0.0, t, lam=1.0, order=1)       # moments of a unit step
    >>> float(np.round(derivative_moment(m, 1, 1)[-1], 6))  # M_1[impulse] = t e^-t -> 0 at 30 s
    0.0
    """
    if not (0 <= i <= k):
        raise ValueError(f"need 0 <= i <= k for M_k[f^(i)], got i={i}, k={k}")
    m = np.asarray(moments, dtype=float)
    if m.shape[0] <= k:
        raise ValueError(f"moments has {m.shape[0]} rows; need at least k+1 = {k + 1}")
    out = np.zeros_like(m[0])
    for j in range(i + 1):
        out = out + comb(i, j) * (-lam) ** j * m[k - i + j]
    return out


def step_moments(amplitude: float, t_on: float, t, lam: float = 1.0, order: int = 3) -> np.ndarray:
    """Exact Poisson moments of the step ``amplitude * 1(t - t_on)``.

    M_k = amplitude / lam^(k+1) * P(k+1, lam (t - t_on)) for t > t_on (P: regularised
    lower incomplete gamma function); for lam = 0, amplitude (t - t_on)^(k+1)/(k+1)!.
    Valid for any real ``t_on``, so a delay between samples needs no approximation.
    Shape ``(order+1, len(t))``.

    Parameters
    ----------
    amplitude : float
        Step size.
    t_on : float
        Step time [s] (any real value, a delay included).
    t : array_like
        Evaluation times [s].
    lam : float
        Poisson filter pole [rad/s] (>= 0).
    order : int
        Highest moment index.

    Returns
    -------
    ndarray, shape (order + 1, len(t))
        Row k: M_k of the step at the times ``t``.

    Examples
    --------
    >>> np.round(step_moments(1.0, 0.0, [0.0, 1.0, 50.0], lam=1.0, order=1), 4)
    array([[0.    , 0.6321, 1.    ],
           [0.    , 0.2642, 1.    ]])
    """
    t = np.asarray(t, dtype=float)
    tau = np.clip(t - t_on, 0.0, None)
    out = np.empty((order + 1, t.size))
    for k in range(order + 1):
        if lam > 0:
            out[k] = amplitude * scipy.special.gammainc(k + 1, lam * tau) / lam ** (k + 1)
        else:
            out[k] = amplitude * tau ** (k + 1) / factorial(k + 1)
    return out
