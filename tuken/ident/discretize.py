"""Conversion of the identified s-domain models to z (Fortran ``convert0``-``convert5``,
``roots``, ``tustin*``; Section 5.5.1).

python-control has no delay type, so a sampled model is returned as a
:class:`DiscreteModel`: a ``control.TransferFunction`` with ``dt = h`` for the
delay-free part plus the delay kept as explicit attributes (``delay_s``,
``delay_steps``).  ``DiscreteModel.tf_with_delay`` multiplies in z^-delay_steps.

Methods of :func:`discretize`:

* ``"zoh"`` (default): exact zero-order-hold sampling from the matrix exponential, any
  order, any delay.  A delay that is not a multiple of h (d h + f, 0 < f < h) is exact
  too (modified z-transform): the delay-free part then has one extra pole at z = 0 and
  one extra zero, and ``delay_steps = d``.
* ``"listing"``: the closed-form z-transform tables of ``convert0``-``convert5`` for the
  six model structures (orders <= 3, both damping branches), exactly as typed in the
  listing, and the Tustin substitution above third order (as the text says).  Requires
  the delay to be a multiple of h.
* ``"tustin"``: s = (2/h)(z-1)/(z+1) for any order (the listing's ``tustin24`` ...
  ``tustin55`` are special cases of it).

The listing routines are exact for orders <= 3 except at zeta = 1 exactly, where
``convert1``/``convert2`` divide by zero (b - a = 0); :func:`convert_listing` falls back
to the exact ZOH there.  See ``book/findings/findings_ident.md``.
"""
from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
import scipy.signal

from ..plant.blocks import zoh as _zoh_blocks  # (e^{At}, int_0^t e^{As} ds B): the one state-space ZOH
from ..poly import as_poly

__all__ = [
    "DiscreteModel",
    "discretize",
    "zoh",
    "tustin",
    "convert_listing",
    "listing_roots",
    "sampled_step_response",
]

_METHODS = ("zoh", "listing", "tustin")

# The matrix exponentials of the ZOH depend only on the denominator (tf2ss gives A and B from it), and
# the estimators filter several numerators through one denominator: they are kept, by the exact bytes
# of their arguments, so a repeated call returns the very same arrays (results bit for bit unchanged).
_CACHE: dict = {}
_CACHE_MAX = 512


def _memo(key, compute):
    hit = _CACHE.get(key)
    if hit is None:
        if len(_CACHE) >= _CACHE_MAX:
            _CACHE.pop(next(iter(_CACHE)))
        hit = _CACHE[key] = compute()
    return hit


def _expm_blocks(A, B, t):
    """:func:`tuken.plant.blocks.zoh`, memoised on the bytes of ``A``, ``B`` and ``t``."""
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    return _memo(("zoh", A.shape, B.shape, A.tobytes(), B.tobytes(), float(t)), lambda: _zoh_blocks(A, B, t))


def _expm(M):
    """``scipy.linalg.expm(M)``, memoised on the bytes of ``M``."""
    M = np.asarray(M, float)
    return _memo(("expm", M.shape, M.tobytes()), lambda: scipy.linalg.expm(M))


def _tf_arrays(num, den):
    try:
        num = as_poly(num, "num")
        den = as_poly(den, "den")
    except TypeError as exc:
        raise ValueError(str(exc)) from None
    if den.size == 1 and den[0] == 0:
        raise ValueError("den must not be identically zero")
    if num.size > den.size:
        raise ValueError(f"improper model: deg num {num.size - 1} > deg den {den.size - 1}")
    return num / den[0], den / den[0]


@dataclass(frozen=True)
class DiscreteModel:
    """Sampled model ``y = tf(z) z^-delay_steps u``.

    Attributes
    ----------
    tf : ``control.TransferFunction`` (dt = h), the part without the integer delay.
    delay_s : the continuous delay in seconds this model represents.
    delay_steps : the integer number of samples factored out (floor(delay_s/h)).
    h : sampling period (s).  method : how it was obtained.

    Examples
    --------
    >>> dm = discretize([1.0], [1.0, 1.0], 0.5, delay_s=1.0)
    >>> dm.delay_steps, dm.tf.dt, np.round(dm.den, 4)
    (2, 0.5, array([ 1.    , -0.6065]))
    >>> np.round(dm.simulate(np.ones(4)), 4)          # two samples of delay, then 1 - e^{-t}
    array([0.    , 0.    , 0.    , 0.3935])
    """

    tf: control.TransferFunction
    delay_s: float
    delay_steps: int
    h: float
    method: str

    @property
    def num(self) -> np.ndarray:
        """Numerator of ``tf`` in descending powers of z."""
        return np.asarray(self.tf.num[0][0], dtype=float)

    @property
    def den(self) -> np.ndarray:
        """Denominator of ``tf`` in descending powers of z (monic)."""
        return np.asarray(self.tf.den[0][0], dtype=float)

    @property
    def tf_with_delay(self) -> control.TransferFunction:
        """tf(z) * z^-delay_steps as one rational ``control.TransferFunction``."""
        den = np.concatenate([self.den, np.zeros(self.delay_steps)])
        return control.tf(self.num, den, self.h)

    def filter_coefficients(self):
        """``(b, a)`` in powers of z^-1 for ``scipy.signal.lfilter``, delay included."""
        nd = self.den.size - 1
        num = np.concatenate([np.zeros(nd - (self.num.size - 1)), self.num])
        b = np.concatenate([np.zeros(self.delay_steps), num])
        a = np.concatenate([self.den, np.zeros(self.delay_steps)])
        return b, a

    def simulate(self, u) -> np.ndarray:
        """Response to the sample sequence ``u`` (held by a ZOH), zero initial state."""
        b, a = self.filter_coefficients()
        return scipy.signal.lfilter(b, a, np.asarray(u, dtype=float))

    def _repr_html_(self) -> str:
        return (f"<p>Discrete model ({self.method}, h = {self.h:g} s), delay {self.delay_s:.4g} s "
                f"= {self.delay_steps} samples + {self.delay_s - self.delay_steps * self.h:.3g} s:<br>"
                f"num z: {np.array2string(self.num, precision=6)}<br>"
                f"den z: {np.array2string(self.den, precision=6)}</p>")


def _split_delay(delay_s, h):
    if not (np.isfinite(delay_s) and delay_s >= 0):
        raise ValueError(f"delay_s must be a finite number >= 0, got {delay_s!r}")
    d = int(np.floor(delay_s / h + 1e-9))
    frac = delay_s - d * h
    if abs(frac) < 1e-9 * h or frac < 0:
        frac = 0.0
    return d, frac


def zoh(num, den, h: float, delay_s: float = 0.0):
    """Exact ZOH sampling.  Returns ``(numz, denz, delay_steps)`` (descending powers of z,
    denz monic), the fractional part of the delay folded into numz/denz.

    Parameters
    ----------
    num, den : array_like
        Continuous numerator and denominator, descending powers of s (deg num <= deg den).
    h : float
        Sampling period [s].
    delay_s : float
        Input delay [s] (>= 0, any real value).

    Returns
    -------
    numz, denz : ndarray
        Pulse transfer function of the model without the integer delay.
    delay_steps : int
        floor(delay_s / h), the whole samples of delay (factor z^-delay_steps).

    Raises
    ------
    ValueError
        ``h`` not positive, a negative delay, improper or non-finite coefficients.

    Examples
    --------
    >>> numz, denz, d = zoh([1.0], [1.0, 1.0], 0.5)
    >>> np.round(numz, 4), np.round(denz, 4), d
    (array([0.3935]), array([ 1.    , -0.6065]), 0)
    """
    num, den = _tf_arrays(num, den)
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"sampling period h must be positive, got {h!r}")
    d, frac = _split_delay(delay_s, h)
    n = den.size - 1
    if n == 0:  # static gain
        g = num[-1] / den[-1]
        if frac > 0:
            return np.array([g]), np.array([1.0, 0.0]), d
        return np.array([g]), np.array([1.0]), d
    A, B, C, D = scipy.signal.tf2ss(num, den)
    if frac == 0.0:
        Phi, Gam = _expm_blocks(A, B, h)
        numz, denz = scipy.signal.ss2tf(Phi, Gam, C, D)
    else:
        Phi_a, Gam_a = _expm_blocks(A, B, h - frac)   # e^{A(h-f)}, int_0^{h-f}
        _, Gam_f = _expm_blocks(A, B, frac)
        Phi = _expm(A * h)
        Gb = Phi_a @ Gam_f
        # augmented state [x; w], w_k = u_(k-d-1); input v_k = u_(k-d)
        Aa = np.block([[Phi, Gb], [np.zeros((1, n)), np.zeros((1, 1))]])
        Ba = np.vstack([Gam_a, [[1.0]]])
        Ca = np.hstack([C, D])
        numz, denz = scipy.signal.ss2tf(Aa, Ba, Ca, np.zeros((1, 1)))
    numz = np.atleast_2d(numz)[0]
    numz = np.trim_zeros(np.where(np.abs(numz) < 1e-14 * max(1.0, np.abs(numz).max()), 0.0, numz), "f")
    if numz.size == 0:
        numz = np.array([0.0])
    return numz, denz / denz[0], d


def tustin(num, den, h: float):
    """Bilinear (Tustin) substitution s = (2/h)(z-1)/(z+1).  Returns ``(numz, denz)``
    of equal length (descending powers of z, denz monic).  The listing routines
    ``tustin24`` ... ``tustin55`` are this formula for (deg num, deg den) =
    (2,4), (3,4), (4,4), (3,5), (4,5), (5,5).

    Parameters
    ----------
    num, den, h
        As :func:`zoh` (any order, deg num <= deg den).

    Returns
    -------
    numz, denz : ndarray
        Same length, descending powers of z, ``denz`` monic.

    Examples
    --------
    >>> numz, denz = tustin([1.0], [1.0, 1.0], 0.5)        # 1/(s+1): (z+1)/(5z-3) scaled
    >>> np.round(numz, 4), np.round(denz, 4)
    (array([0.2, 0.2]), array([ 1. , -0.6]))
    """
    num, den = _tf_arrays(num, den)
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"sampling period h must be positive, got {h!r}")
    n = den.size - 1
    r = 2.0 / h

    def sub(p):
        out = np.zeros(n + 1)
        deg = p.size - 1
        for i, c in enumerate(p):
            k = deg - i  # power of s
            term = np.array([1.0])
            for _ in range(k):
                term = np.convolve(term, [r, -r])
            for _ in range(n - k):
                term = np.convolve(term, [1.0, 1.0])
            out += c * term
        return out

    nz, dz = sub(num), sub(den)
    return nz / dz[0], dz / dz[0]


def listing_roots(b: float, c: float, d: float):
    """Fortran ``roots``: factor s^3 + b s^2 + c s + d = (s + p1)(s^2 + p2 s + p3) with p1
    real (Cardano; for three real roots p1 is minus the largest, i.e. slowest, root).

    Parameters
    ----------
    b, c, d : float
        Coefficients of the monic cubic s^3 + b s^2 + c s + d.

    Returns
    -------
    (p1, p2, p3) : tuple of float
        The real root's factor (s + p1) and the quadratic s^2 + p2 s + p3.

    Examples
    --------
    >>> np.round(listing_roots(6.0, 11.0, 6.0), 6)      # (s+1)(s+2)(s+3) = (s+1)(s^2+5s+6)
    array([1., 5., 6.])
    """
    p = c - b * b / 3.0
    q1 = (2.0 * b ** 3 - 9.0 * b * c + 27.0 * d) / 27.0
    dl = 0.25 * q1 * q1 + p ** 3 / 27.0
    if dl >= 0.0:
        e1 = -0.5 * q1 + np.sqrt(dl)
        e2 = -0.5 * q1 - np.sqrt(dl)
        y1 = np.sign(e1) * abs(e1) ** (1.0 / 3.0) + np.sign(e2) * abs(e2) ** (1.0 / 3.0)
    else:
        r = np.sqrt(-p ** 3 / 27.0)
        y1 = 2.0 * np.sqrt(-p / 3.0) * np.cos(np.arccos(-0.5 * q1 / r) / 3.0)
    p1 = b / 3.0 - y1
    p2 = b - p1
    p3 = c - p1 * p2
    return float(p1), float(p2), float(p3)


def _convert1(t1, t2, t3, h):
    w0 = np.sqrt(t2)
    zeta = t1 * 0.5 / w0
    if zeta < 1.0:
        w = w0 * np.sqrt(1.0 - zeta ** 2)
        alfa, beta, gamma = np.exp(-zeta * w0 * h), np.cos(w * h), np.sin(w * h)
        b1 = t3 * (1.0 - alfa * (beta + w0 * gamma * zeta / w)) / w0 ** 2
        b2 = t3 * (alfa ** 2 + alfa * (zeta * w0 * gamma / w - beta)) / w0 ** 2
        a1, a2 = -2.0 * alfa * beta, alfa ** 2
    else:
        a = 0.5 * t1 - 0.5 * np.sqrt(t1 ** 2 - 4.0 * t2)
        b = 0.5 * t1 + 0.5 * np.sqrt(t1 ** 2 - 4.0 * t2)
        b1 = t3 * (b * (1.0 - np.exp(-a * h)) - a * (1.0 - np.exp(-b * h))) / ((b - a) * t2)
        b2 = t3 * (a * (1.0 - np.exp(-b * h)) * np.exp(-a * h)
                   - b * (1.0 - np.exp(-a * h)) * np.exp(-b * h)) / (t2 * (b - a))
        a1, a2 = -np.exp(-a * h) - np.exp(-b * h), np.exp(-a * h - b * h)
    return [b1, b2], [a1, a2]


def _convert2(t1, t2, t3, t4, h):
    w0 = np.sqrt(t2)
    zeta = t1 * 0.5 / w0
    if zeta < 1.0:
        w = w0 * np.sqrt(1.0 - zeta ** 2)
        alfa, beta, gamma = np.exp(-zeta * w0 * h), np.cos(w * h), np.sin(w * h)
        b1 = t3 * gamma * np.exp(-zeta * w0 * h) / w + t4 * (1.0 - alfa * (beta + zeta * w0 * gamma / w)) / w0 ** 2
        b2 = -t3 * gamma * np.exp(-zeta * w0 * h) / w + t4 * (alfa ** 2 + alfa * (zeta * w0 * gamma / w - beta)) / w0 ** 2
        a1, a2 = -2.0 * alfa * beta, alfa ** 2
    else:
        a = 0.5 * t1 + 0.5 * np.sqrt(t1 ** 2 - 4.0 * t2)
        b = 0.5 * t1 - 0.5 * np.sqrt(t1 ** 2 - 4.0 * t2)
        ab = a * b
        c = t4 / t3
        b1 = t3 * (np.exp(-b * h) - np.exp(-a * h) + c * (1.0 - np.exp(-b * h)) / b
                   - c * (1.0 - np.exp(-a * h)) / a) / (a - b)
        b2 = t3 * (c * np.exp(-a * h - b * h) / ab + (b - c) * np.exp(-a * h) / (b * (a - b))
                   + (c - a) * np.exp(-b * h) / (a * (a - b)))
        a1, a2 = -np.exp(-a * h) - np.exp(-b * h), np.exp(-a * h - b * h)
    return [b1, b2], [a1, a2]


def _convert3x(p1, p2, p3, rn1, rn2, rn3, h):
    (rb1, rb2), (ra1, ra2) = _convert2(p2, p3, rn2, rn3, h)
    c = rn1 * (1.0 - np.exp(-p1 * h)) / p1
    d = -np.exp(-p1 * h)
    return ([c + rb1, c * ra1 + rb1 * d + rb2, ra2 * c + rb2 * d],
            [d + ra1, d * ra1 + ra2, ra2 * d])


def convert_listing(theta, model: int, h: float = 0.02):
    """The listing's z-transform tables.  ``theta`` in the listing order
    ``[a1.., b1..]`` for model 1-6 (``convert0`` ... ``convert5``).

    Returns ``(bz, az)``: B(z) = bz[0] z^(n-1) + ..., A(z) = z^n + az[0] z^(n-1) + ...
    (the listing's ``bz1.., az1..``).  Raises ValueError for parameters the listing
    cannot handle (non-positive second/third-order constants); at zeta = 1 exactly
    (where the listing divides by zero) the exact ZOH is returned instead.

    Parameters
    ----------
    theta : array_like
        ``[a1..an, b1..]`` of the model (listing order).
    model : int
        Structure 1-6 (Section 4.4.1).
    h : float
        Sampling period [s].

    Returns
    -------
    bz, az : ndarray
        The listing's ``bz1..`` and ``az1..``.

    Raises
    ------
    ValueError
        Parameters the listing cannot handle (above) or a model outside 1-6.

    Examples
    --------
    >>> bz, az = convert_listing([1.0, 1.0], 1, 0.5)         # 1/(s+1) at h = 0.5 s
    >>> np.round(bz, 4), np.round(az, 4)
    (array([0.3935]), array([-0.6065]))
    """
    from .models import MODEL_STRUCTURES  # local: models imports this module

    if model not in MODEL_STRUCTURES:
        raise ValueError(f"model must be one of 1..6, got {model!r}")
    nd, nn = MODEL_STRUCTURES[model]
    t = [float(v) for v in np.asarray(theta, dtype=float).ravel()]
    if len(t) != nd + nn + 1:
        raise ValueError(f"model {model} needs {nd + nn + 1} parameters, got {len(t)}")
    with np.errstate(all="raise"):
        try:
            if model == 1:
                t1, t2 = t
                return [t2 / t1 * (1.0 - np.exp(-t1 * h))], [-np.exp(-t1 * h)]
            if model == 2:
                return _convert1(t[0], t[1], t[2], h)
            if model == 3:
                return _convert2(t[0], t[1], t[2], t[3], h)
            p1, p2, p3 = listing_roots(t[0], t[1], t[2])
            q = p1 ** 2 - p1 * p2 + p3
            if model == 4:
                rn1 = t[3] / q
                return _convert3x(p1, p2, p3, rn1, -rn1, rn1 * (p1 - p2), h)
            if model == 5:
                rn1 = (-t[3] * p1 + t[4]) / q
                return _convert3x(p1, p2, p3, rn1, -rn1, (t[4] - p3 * rn1) / p1, h)
            rn1 = (t[3] * p1 * p1 - t[4] * p1 + t[5]) / q
            return _convert3x(p1, p2, p3, rn1, t[3] - rn1, (t[5] - p3 * rn1) / p1, h)
        except FloatingPointError as exc:
            if "divide" in str(exc).lower() or "invalid" in str(exc).lower():
                den = np.concatenate([[1.0], t[:nd]])
                numc = np.array(t[nd:])
                nz, dz, _ = zoh(numc, den, h)
                nz = np.concatenate([np.zeros(nd - nz.size), nz])
                if np.all(np.isfinite(nz)) and dz.size == nd + 1 and np.isfinite(dz).all():
                    return list(nz), list(dz[1:])
            raise ValueError(f"listing conversion failed for model {model}, theta={t}: {exc}") from exc


def discretize(num, den, h: float = 0.02, delay_s: float = 0.0, method: str = "zoh") -> DiscreteModel:
    """Sample the continuous model ``num/den * exp(-delay_s s)`` with period ``h``.

    ``num``, ``den`` in descending powers of s.  See the module docstring for ``method``.
    Returns a :class:`DiscreteModel`.  Design code (``tuken.design``) may import this.

    Parameters
    ----------
    num, den, h
        Continuous model (descending powers of s) and sampling period [s], as :func:`zoh`.
    delay_s : float
        Input delay [s] (>= 0).
    method : {"zoh", "listing", "tustin"}
        Sampling method (module docstring).

    Returns
    -------
    DiscreteModel

    Raises
    ------
    ValueError
        Unknown ``method``, ``h`` not positive, negative delay, bad coefficients.

    Examples
    --------
    >>> dm = discretize([2.0], [1.0, 3.0, 2.0], 0.1, delay_s=0.25)
    >>> dm.delay_steps, np.round(dm.den, 4)          # 2 whole samples, 0.05 s in the model
    (2, array([ 1.    , -1.7236,  0.7408,  0.    ]))
    >>> float(np.round(dm.simulate(np.ones(200))[-1], 6))   # static gain 1
    1.0
    """
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    num, den = _tf_arrays(num, den)
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"sampling period h must be positive, got {h!r}")
    d, frac = _split_delay(delay_s, h)
    n = den.size - 1
    if method == "zoh":
        nz, dz, d = zoh(num, den, h, delay_s)
    elif method == "tustin":
        if frac:
            raise ValueError("method='tustin' needs delay_s to be a multiple of h")
        nz, dz = tustin(num, den, h)
    else:
        if frac:
            raise ValueError("method='listing' needs delay_s to be a multiple of h")
        if n > 3:
            nz, dz = tustin(num, den, h)
        else:
            from .models import structure_of
            model = structure_of(n, num.size - 1)
            theta = np.concatenate([den[1:], num])
            bz, az = convert_listing(theta, model, h)
            nz, dz = np.asarray(bz), np.concatenate([[1.0], az])
    return DiscreteModel(control.tf(nz, dz, h), float(delay_s), int(d), float(h), method)


def sampled_step_response(num, den, t, step_time: float = 0.0, amplitude: float = 1.0) -> np.ndarray:
    """Exact response of ``num/den`` to ``amplitude * 1(t - step_time)`` at the uniformly
    spaced times ``t`` (zero initial state).  Any real ``step_time`` (delays between
    samples are exact): uses the ZOH model with the fractional delay.

    Parameters
    ----------
    num, den : array_like
        Continuous model, descending powers of s.
    t : array_like
        Uniformly spaced, increasing sample times [s] (at least two).
    step_time : float
        Time of the step [s] (a delay may be added to it).
    amplitude : float
        Step size.

    Returns
    -------
    ndarray, shape (len(t),)
        The response at ``t``.

    Raises
    ------
    ValueError
        ``t`` not uniformly spaced and increasing.

    Examples
    --------
    >>> t = 0.5 * np.arange(5)
    >>> np.round(sampled_step_response([1.0], [1.0, 1.0], t, step_time=0.25), 4)
    array([0.    , 0.2212, 0.5276, 0.7135, 0.8262])
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError("t must be a 1-D array of at least two uniformly spaced times")
    h = t[1] - t[0]
    if h <= 0 or not np.allclose(np.diff(t), h, rtol=1e-9, atol=1e-12):
        raise ValueError("t must be uniformly spaced and increasing")
    shift = step_time - t[0]
    # choose the reference sample i0 at or before the step
    i0 = int(np.floor(shift / h + 1e-9))
    off = max(shift - i0 * h, 0.0)  # round-off can give -2e-16 when the step sits on a sample
    if i0 < 0:
        # step before the first sample: shift the grid back
        pre = -i0
        tt = t[0] + h * np.arange(-pre, t.size)
        return sampled_step_response(num, den, tt, step_time, amplitude)[pre:]
    nz, dz, d = zoh(num, den, h, off)
    nd = dz.size - 1
    b = np.concatenate([np.zeros(d + nd - (nz.size - 1)), nz])
    a = np.concatenate([dz, np.zeros(d)])
    u = np.zeros(t.size)
    u[min(i0, t.size):] = amplitude
    return scipy.signal.lfilter(b, a, u)
