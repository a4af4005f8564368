"""Polynomial helpers in descending powers and a Sylvester-matrix Diophantine solver.

Every polynomial is a 1-D float array of coefficients in *descending* powers of the
variable (``z`` in this package), exactly like :func:`numpy.polyval` and
python-control: ``[1.0, -1.389, 0.502]`` is ``z**2 - 1.389 z + 0.502``.

The central routine is :func:`diophantine`, which solves

    a(z) x(z) + b(z) y(z) = c(z)

for ``x`` and ``y`` with prescribed degrees by building the Sylvester (convolution)
matrix and solving the linear system. This is the equation of Section 5.2, step 6
(Eq. 5.8, ``A(z)(z-1)R1(z) + B^-(z)S(z) = Ao(z)Am(z)``) of Tuken (1991). The Fortran
routines ``control1i ... control3c`` solve the same equations by hand-eliminated
closed-form expressions ("Gauss elimination", Section 5.3.1 step 6); here one
general solver covers every order.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "dc_gain", "as_poly", "degree", "trim", "monic", "polyadd", "polysub", "polymul", "polydiv",
    "polypow", "from_roots", "roots", "polyval", "is_stable", "convolution_matrix",
    "sylvester", "DiophantineSolution", "CommonFactorError", "diophantine",
    "common_roots", "to_text",
]


def as_poly(p, name: str = "polynomial") -> np.ndarray:
    """A polynomial as a 1-D float array (descending powers) with leading zeros removed.

    A scalar becomes a degree-0 polynomial. The zero polynomial is ``array([0.])``.

    Parameters
    ----------
    p : float or array_like
        Coefficients in descending powers.
    name : str
        What the polynomial is, for the error message.

    Returns
    -------
    numpy.ndarray
        Coefficients in descending powers.

    Raises
    ------
    TypeError
        For non-numeric input.
    ValueError
        For empty, multi-dimensional or non-finite input.
    """
    try:
        arr = np.atleast_1d(np.asarray(p, dtype=float))
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a sequence of real numbers, got {p!r}") from exc
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} must have at least one coefficient")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} has non-finite coefficients: {arr}")
    return trim(arr)


def trim(p: np.ndarray, tol: float = 0.0) -> np.ndarray:
    """Strip leading coefficients with ``|c| <= tol`` (keep at least one coefficient).

    Parameters
    ----------
    p : array_like
        Coefficients in descending powers.
    tol : float
        Largest magnitude stripped.

    Returns
    -------
    numpy.ndarray
        Coefficients in descending powers.
    """
    p = np.asarray(p, dtype=float)
    nz = np.flatnonzero(np.abs(p) > tol)
    if nz.size == 0:
        return np.zeros(1)
    return p[nz[0]:].copy()


def degree(p) -> int:
    """Degree of a polynomial (``-1`` would be mathematically right for 0; we return 0).

    Parameters
    ----------
    p : array_like
        Coefficients in descending powers.

    Returns
    -------
    int
    """
    return len(trim(np.asarray(p, dtype=float))) - 1


def monic(p) -> np.ndarray:
    """Scale a polynomial so that its leading coefficient is 1.

    Parameters
    ----------
    p : array_like
        Coefficients in descending powers.

    Returns
    -------
    numpy.ndarray
        Coefficients in descending powers.

    Raises
    ------
    ValueError
        For the zero polynomial.
    """
    p = as_poly(p)
    if p[0] == 0.0:
        raise ValueError("the zero polynomial cannot be made monic")
    return p / p[0]


def _align(p, q):
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    n = max(len(p), len(q))
    return np.pad(p, (n - len(p), 0)), np.pad(q, (n - len(q), 0))


def polyadd(p, q) -> np.ndarray:
    """``p + q`` (descending powers, right-aligned).

    Parameters
    ----------
    p, q : array_like
        Coefficients in descending powers.

    Returns
    -------
    numpy.ndarray
        Coefficients in descending powers.
    """
    p, q = _align(p, q)
    return trim(p + q)


def polysub(p, q) -> np.ndarray:
    """``p - q`` (descending powers, right-aligned).

    Parameters
    ----------
    p, q : array_like
        Coefficients in descending powers.

    Returns
    -------
    numpy.ndarray
        Coefficients in descending powers.
    """
    p, q = _align(p, q)
    return trim(p - q)


def polymul(*ps) -> np.ndarray:
    """Product of any number of polynomials.

    Parameters
    ----------
    *ps : array_like
        Coefficients in descending powers.

    Returns
    -------
    numpy.ndarray
        Coefficients in descending powers.
    """
    out = np.ones(1)
    for p in ps:
        out = np.convolve(out, np.asarray(p, dtype=float))
    return out


def polydiv(p, q):
    """Quotient and remainder of ``p / q`` (numpy.polydiv with trimmed results).

    Parameters
    ----------
    p, q : array_like
        Coefficients in descending powers.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Quotient and remainder.
    """
    qt, rm = np.polydiv(np.asarray(p, float), as_poly(q))
    return trim(qt), trim(rm)


def polypow(p, n: int) -> np.ndarray:
    """``p ** n``.

    Parameters
    ----------
    p : array_like
        Coefficients in descending powers.
    n : int
        Power, ``>= 0``.

    Returns
    -------
    numpy.ndarray
        Coefficients in descending powers.

    Raises
    ------
    ValueError
        For a negative or non-integer ``n``.
    """
    if int(n) != n or n < 0:
        raise ValueError(f"power must be a non-negative integer, got {n}")
    out = np.ones(1)
    for _ in range(int(n)):
        out = np.convolve(out, p)
    return out


def from_roots(r) -> np.ndarray:
    """Monic real polynomial with given roots.

    Parameters
    ----------
    r : array_like
        Roots; complex roots must come in conjugate pairs.

    Returns
    -------
    numpy.ndarray
        Coefficients in descending powers.
    """
    r = np.atleast_1d(np.asarray(r))
    if r.size == 0:
        return np.ones(1)
    c = np.poly(r)
    return np.real_if_close(c, tol=1e6).real.astype(float)


def roots(p) -> np.ndarray:
    """Roots of a polynomial; degree 1 and 2 in closed form (fast), higher through numpy.roots.

    Parameters
    ----------
    p : array_like
        Coefficients in descending powers.

    Returns
    -------
    numpy.ndarray
        Complex roots (empty for a constant).
    """
    p = trim(np.asarray(p, dtype=float))
    n = len(p) - 1
    if n <= 0:
        return np.zeros(0, dtype=complex)
    if n == 1:
        return np.array([-p[1] / p[0]], dtype=complex)
    if n == 2:
        a, b, c = p
        disc = complex(b * b - 4 * a * c)
        sq = np.sqrt(disc)
        # numerically stable pair
        qq = -0.5 * (b + (sq if b >= 0 else -sq))
        if qq == 0:
            return np.array([0j, 0j])
        if abs(qq) < 1e-150 * max(abs(a), abs(b), abs(c)):
            return np.roots(p).astype(complex)
        with np.errstate(all="ignore"):
            out = np.array([qq / a, c / qq], dtype=complex)
        if not np.all(np.isfinite(out)):
            return np.roots(p).astype(complex)
        return out
    return np.roots(p).astype(complex)


def to_text(p, var: str = "z", digits: int = 4) -> str:
    """A polynomial as text, e.g. ``z^2 - 1.389z + 0.502``.

    Zero terms are left out and unit coefficients are not written (except the constant term).

    Parameters
    ----------
    p : array_like
        Coefficients in descending powers.
    var : str
        Name of the variable.
    digits : int
        Significant digits of the coefficients.

    Returns
    -------
    str
    """
    p = np.atleast_1d(np.asarray(p, dtype=float))
    n = len(p) - 1
    terms = []
    for i, c in enumerate(p):
        k = n - i
        if abs(c) < 1e-12:
            continue
        mono = "" if k == 0 else (var if k == 1 else f"{var}^{k}")
        coef = f"{abs(c):.{digits}g}" if (abs(abs(c) - 1) > 1e-12 or k == 0) else ""
        terms.append(("- " if c < 0 else "+ ") + coef + mono)
    if not terms:
        return "0"
    s = " ".join(terms)
    return s[2:] if s.startswith("+ ") else "-" + s[2:]


def polyval(p, x):
    """Evaluate a polynomial (numpy.polyval).

    Parameters
    ----------
    p : array_like
        Coefficients in descending powers.
    x : float, complex or array_like

    Returns
    -------
    float, complex or numpy.ndarray
    """
    return np.polyval(np.asarray(p, dtype=float), x)


def is_stable(p, radius: float = 1.0, strict: bool = True) -> bool:
    """Whether every root lies inside a circle.

    Parameters
    ----------
    p : array_like
        Coefficients in descending powers.
    radius : float
        Radius of the circle (1: the unit circle, discrete-time stability).
    strict : bool
        ``|root| < radius`` (True) or ``<=`` (False).

    Returns
    -------
    bool
    """
    r = np.abs(roots(p))
    if r.size == 0:
        return True
    return bool(np.all(r < radius) if strict else np.all(r <= radius))


def convolution_matrix(p, ncols: int) -> np.ndarray:
    """Matrix ``M`` with ``M @ x == np.convolve(p, x)`` for ``len(x) == ncols``.

    Parameters
    ----------
    p : array_like
        Coefficients in descending powers.
    ncols : int
        Length of ``x``.

    Returns
    -------
    numpy.ndarray
        ``(len(p) + ncols - 1, ncols)``.
    """
    p = np.asarray(p, dtype=float)
    m = np.zeros((len(p) + ncols - 1, ncols))
    for j in range(ncols):
        m[j:j + len(p), j] = p
    return m


def sylvester(a, b, deg_x: int, deg_y: int) -> np.ndarray:
    """Sylvester matrix ``M`` with ``M @ [x; y] = coeffs(a x + b y)`` (descending powers).

    Parameters
    ----------
    a, b : array_like
        Coefficients in descending powers.
    deg_x, deg_y : int
        Degrees of the unknown polynomials ``x`` and ``y`` (``deg + 1`` coefficients each).

    Returns
    -------
    numpy.ndarray
        ``max(deg a + deg_x, deg b + deg_y) + 1`` rows (right-aligned so that the constant terms
        line up in the last row), ``deg_x + deg_y + 2`` columns.

    Raises
    ------
    ValueError
        For a negative degree.
    """
    a = as_poly(a, "a")
    b = as_poly(b, "b")
    if deg_x < 0 or deg_y < 0:
        raise ValueError(f"degrees must be >= 0, got deg_x={deg_x}, deg_y={deg_y}")
    ma = convolution_matrix(a, deg_x + 1)
    mb = convolution_matrix(b, deg_y + 1)
    rows = max(ma.shape[0], mb.shape[0])
    ma = np.pad(ma, ((rows - ma.shape[0], 0), (0, 0)))
    mb = np.pad(mb, ((rows - mb.shape[0], 0), (0, 0)))
    return np.hstack([ma, mb])


class CommonFactorError(ValueError):
    """Raised by :func:`diophantine` when ``a`` and ``b`` share a root (non-coprime)."""


def common_roots(a, b, tol: float = 1e-6) -> np.ndarray:
    """Roots of ``a`` that are close to a root of ``b`` (a common factor).

    Parameters
    ----------
    a, b : array_like
        Coefficients in descending powers.
    tol : float
        Distance, relative to ``1 + |root|``.

    Returns
    -------
    numpy.ndarray
        The roots of ``a`` within ``tol`` of a root of ``b``.
    """
    ra, rb = roots(a), roots(b)
    if ra.size == 0 or rb.size == 0:
        return np.zeros(0, dtype=complex)
    d = np.abs(ra[:, None] - rb[None, :])
    close = np.any(d <= tol * (1.0 + np.abs(ra[:, None])), axis=1)
    return ra[close]


@dataclass(frozen=True)
class DiophantineSolution:
    """Solution of ``a x + b y = c``.

    Attributes
    ----------
    x, y : ndarray
        Coefficients in descending powers, of length ``deg_x + 1`` and ``deg_y + 1``
        (leading coefficients are *not* trimmed, so the requested degree structure is kept).
    residual : float
        ``max |a x + b y - c|`` over all coefficients (absolute).
    cond : float
        2-norm condition number of the Sylvester matrix that was solved.
    """
    x: np.ndarray
    y: np.ndarray
    residual: float
    cond: float


def diophantine(a, b, c, deg_x: int | None = None, deg_y: int | None = None,
                *, common_tol: float = 1e-6) -> DiophantineSolution:
    """Solve the polynomial Diophantine equation ``a(z) x(z) + b(z) y(z) = c(z)``.

    Default degrees follow Section 5.2, step 6 of Tuken (1991) / Astrom & Wittenmark:
    the solution with ``deg y = deg a - 1`` (minimal degree in ``y``) and
    ``deg x = deg c - deg a``. With ``a = A(z)(z-1)`` this gives ``deg S = deg A`` and
    ``deg R1 = deg Ao + deg Am - deg A`` exactly as the text requires.

    Parameters
    ----------
    a, b, c : array_like
        Polynomials in descending powers. ``a`` must not be the zero polynomial.
    deg_x, deg_y : int, optional
        Degrees of the unknowns. When the resulting linear system is not square it is
        solved in the least-squares sense and the residual tells whether an exact
        solution exists.
    common_tol : float
        Relative distance under which a root of ``a`` and a root of ``b`` are treated as
        a common factor.

    Returns
    -------
    DiophantineSolution
        ``x``, ``y``, the residual and the condition number of the Sylvester matrix.

    Raises
    ------
    CommonFactorError (a ValueError)
        When ``a`` and ``b`` have a common factor (the equation is then solvable only if
        the factor divides ``c``, and never uniquely). The message names the root.
    ValueError
        For degrees that cannot give a solution (``deg c < deg a`` with default degrees).
    """
    a = as_poly(a, "a")
    b = as_poly(b, "b")
    c = as_poly(c, "c")
    if a.size == 1 and a[0] == 0.0:
        raise ValueError("a must not be the zero polynomial")
    if b.size == 1 and b[0] == 0.0:
        raise ValueError("b must not be the zero polynomial (no control authority)")
    na = len(a) - 1
    if deg_y is None:
        deg_y = max(na - 1, 0)
    if deg_x is None:
        deg_x = len(c) - 1 - na
        if deg_x < 0:
            raise ValueError(
                f"deg c = {len(c) - 1} < deg a = {na}: no solution with deg y < deg a; "
                "raise the degree of c (observer) or pass deg_x/deg_y")
    cr = common_roots(a, b, common_tol)
    if cr.size:
        raise CommonFactorError(
            f"a and b have a common factor: root(s) {np.round(cr, 6)} are shared, so "
            "a x + b y = c has no unique solution (the process has a pole-zero "
            "cancellation; reduce the model order)")
    m = sylvester(a, b, deg_x, deg_y)
    rows = m.shape[0]
    if len(c) > rows:
        raise ValueError(
            f"deg c = {len(c) - 1} exceeds the degree {rows - 1} reachable with "
            f"deg_x={deg_x}, deg_y={deg_y}")
    rhs = np.pad(c, (rows - len(c), 0))
    if m.shape[0] == m.shape[1]:
        sol = np.linalg.solve(m, rhs)
    else:
        sol = np.linalg.lstsq(m, rhs, rcond=None)[0]
    x = sol[:deg_x + 1]
    y = sol[deg_x + 1:]
    res = float(np.max(np.abs(m @ sol - rhs)))
    cond = float(np.linalg.cond(m))
    return DiophantineSolution(x=x, y=y, residual=res, cond=cond)


def dc_gain(num, den) -> float:
    """DC gain ``num(1)/den(1)`` of a discrete transfer function.

    Parameters
    ----------
    num, den : array_like
        Coefficients in powers of ``z^-1`` or of ``z`` (the sums at ``z = 1`` are the same).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If the denominator vanishes at ``z = 1`` (a pole there: no finite DC gain).
    """
    d = float(np.sum(den))
    if abs(d) < 1e-12:
        raise ValueError("feedforward compensator has a pole at z = 1")
    return float(np.sum(num)) / d
