"""The model structures of Section 4.4.1 / Fig 4.8 and their PMF regressions (Appendix A).

SISO models (``model`` 1-6), denominators monic, coefficients in descending powers of s::

    1: b1 / (s + a1)                                     (Eqs A.1-A.4,   tmodel1)
    2: b1 / (s^2 + a1 s + a2)                            (Eqs A.5-A.8,   tmodel2)
    3: (b1 s + b2) / (s^2 + a1 s + a2)                   (Eqs A.9-A.12,  tmodel3)
    4: b1 / (s^3 + a1 s^2 + a2 s + a3)                   (Eqs A.13-A.16, tmodel4)
    5: (b1 s + b2) / (s^3 + a1 s^2 + a2 s + a3)          (Eqs A.17-A.20, tmodel5)
    6: (b1 s^2 + b2 s + b3) / (s^3 + a1 s^2 + a2 s + a3) (Eqs A.21-A.24, tmodel6)

Any other structure is given as a tuple ``(n, m)`` (denominator order n >= 1, numerator
order 0 <= m < n): every estimator (PMF least squares, U-D RLS, SRIVC) and the search take
either form; :func:`resolve_structure` turns both into ``(n, m)``.  The six numbers are
presets (:data:`PRESETS` names them).

Parameter vector ``theta = [a1..an, b1..b(m+1)]`` (the listing's order).  For a model
of order n the moment index is k = n (filters up to 1/(s+lam)^(n+1)) and, with
Table 4.1, the regression is::

    M_n[y^(n)] = -sum_i a_i M_n[y^(n-i)] + sum_j b_j M_n[u^(m+1-j)]

Sign slip in Eqs A.15-A.24: the printed left-hand side ``T_L0 - 3T_L1 + 3T_L2 + T_L3``
must be ``T_L0 - 3T_L1 + 3T_L2 - T_L3`` (Table 4.1 with k = 3, lam = 1; also the
Fortran ``ynew = f0 - 3 f1 + 3 f2 - f3``).  This module implements the correct form
(tests check it against the Table 4.1 identities).

MISO second-order model (Eqs A.25-A.28, PROGRAM ENGINE)::

    T'' + a1 T' + a2 T = b1 u + c1 S_ref,  theta = [a1, a2, b1, c1]
"""
from __future__ import annotations

import numpy as np

from .pmf import derivative_moment

__all__ = ["MODEL_STRUCTURES", "PRESETS", "resolve_structure", "structure_name", "structure_of",
           "n_params", "siso_regression", "miso_regression"]

#: model number -> (denominator order n, numerator order m)
MODEL_STRUCTURES = {1: (1, 0), 2: (2, 0), 3: (2, 1), 4: (3, 0), 5: (3, 1), 6: (3, 2)}

#: the dissertation's six structures by name (Section 4.4.1, Fig 4.8)
PRESETS = {1: "1st order", 2: "2nd order", 3: "2nd order, 1 zero", 4: "3rd order",
           5: "3rd order, 1 zero", 6: "3rd order, 2 zeros"}

#: highest denominator order accepted (the PMF regression needs n+1 cascaded filters and the
#: moments of a degree-n derivative; beyond 10 the problem is numerically meaningless)
MAX_ORDER = 10


def resolve_structure(model) -> tuple[int, int]:
    """``(n, m)`` of a preset number 1-6 or of an ``(n, m)`` tuple (1 <= n <= 10, 0 <= m < n).

    Parameters
    ----------
    model : int or (int, int)
        Preset 1-6 (Section 4.4.1, Fig 4.8) or ``(n, m)``: denominator order n, numerator order m.

    Returns
    -------
    (int, int)
        ``(n, m)``.

    Raises
    ------
    ValueError
        Not a preset and not a valid ``(n, m)``.

    Examples
    --------
    >>> resolve_structure(3), resolve_structure((4, 1))
    ((2, 1), (4, 1))
    """
    if isinstance(model, (int, np.integer)) and not isinstance(model, bool):
        if int(model) not in MODEL_STRUCTURES:
            raise ValueError(f"model must be a preset 1..6 or an (n, m) tuple, got {model!r}")
        return MODEL_STRUCTURES[int(model)]
    try:
        n, m = model
        ok = (int(n) == n and int(m) == m)
    except (TypeError, ValueError):
        ok = False
    if not ok or not (1 <= int(n) <= MAX_ORDER and 0 <= int(m) < int(n)):
        raise ValueError(f"model must be a preset 1..6 or (n, m) with 1 <= n <= {MAX_ORDER}, "
                         f"0 <= m < n, got {model!r}")
    return int(n), int(m)


def structure_name(model) -> str:
    """Readable name: the preset's (``"2nd order, 1 zero"``) or ``"(n, m)"``.

    Parameters
    ----------
    model : int or (int, int)
        Preset 1-6 or ``(n, m)``.

    Returns
    -------
    str
        The name shown in tables.

    Examples
    --------
    >>> structure_name(2), structure_name((4, 1))
    ('2nd order', 'order 4, 1 zero(s)')
    """
    n, m = resolve_structure(model)
    k = structure_of(n, m)
    return PRESETS[k] if isinstance(k, int) else f"order {n}, {m} zero(s)"


def structure_of(n: int, m: int):
    """Preset number (1-6) of denominator order n and numerator order m, or the tuple
    ``(n, m)`` itself when no preset has it (ValueError if ``(n, m)`` is not a structure).

    Parameters
    ----------
    n, m : int
        Denominator and numerator orders (1 <= n <= 10, 0 <= m < n).

    Returns
    -------
    int or (int, int)
        The preset number, else ``(n, m)``.

    Raises
    ------
    ValueError
        ``(n, m)`` is not a structure.

    Examples
    --------
    >>> structure_of(2, 1), structure_of(4, 1)
    (3, (4, 1))
    """
    for k, v in MODEL_STRUCTURES.items():
        if v == (n, m):
            return k
    return resolve_structure((n, m))


def n_params(model) -> int:
    """Number of parameters n + m + 1 of a preset or ``(n, m)`` structure.

    Parameters
    ----------
    model
        A structure, as for :func:`resolve_structure`.

    Returns
    -------
    int
        n + m + 1 (the length of ``theta = [a1..an, b..]``).

    Examples
    --------
    >>> n_params(6), n_params((4, 1))
    (6, 6)
    """
    n, m = resolve_structure(model)
    return n + m + 1


def siso_regression(model, ymom, umom, lam: float = 1.0):
    """PMF regression of Appendix A for ``model`` (preset 1-6 or ``(n, m)``).

    ``ymom``, ``umom``: output and input moments, shape (K, N) with K >= n+1 rows
    (moment index first).  Returns ``(target, Phi)`` with ``target`` (N,) and ``Phi``
    (N, n+m+1) such that ``target = Phi @ theta``.

    Parameters
    ----------
    model : int or (int, int)
        Preset 1-6 or ``(n, m)``.
    ymom, umom : array_like, shape (K, N)
        Poisson moments of output and input (K >= n + 1 rows, moment index first), e.g. from
        :func:`~tuken.ident.pmf_moments`.
    lam : float
        Poisson filter pole [rad/s] the moments were computed with.

    Returns
    -------
    target : ndarray, shape (N,)
        M_n[y^(n)] (Table 4.1).
    Phi : ndarray, shape (N, n + m + 1)
        Regressors ``[-M_n[y^(n-1)] .. -M_n[y], M_n[u^(m)] .. M_n[u]]``, so that
        ``target = Phi @ [a1..an, b1..b_(m+1)]``.

    Examples
    --------
    >>> from tuken.ident import pmf_moments, simulate
    >>> h = 0.01
    >>> u = np.sign(np.sin(np.arange(2000) * h))
    >>> y = simulate([2.0], [1.0, 3.0, 2.0], h, u)
    >>> target, Phi = siso_regression(2, pmf_moments(y, h, 1.0, 2, "foh"), pmf_moments(u, h, 1.0, 2), 1.0)
    >>> Phi.shape, bool(np.allclose(np.linalg.lstsq(Phi, target, rcond=None)[0], [3, 2, 2], rtol=1e-3))
    ((2000, 3), True)
    """
    n, m = resolve_structure(model)
    ymom = np.asarray(ymom, dtype=float)
    umom = np.asarray(umom, dtype=float)
    k = n
    target = derivative_moment(ymom, n, k, lam)
    cols = [-derivative_moment(ymom, n - i, k, lam) for i in range(1, n + 1)]
    cols += [derivative_moment(umom, m - j, k, lam) for j in range(m + 1)]
    return target, np.column_stack(cols)


def miso_regression(ymom, umom, smom, lam: float = 1.0):
    """Eq A.28: ``target = M2[T'']``, ``Phi = [-M2[T'], -M2[T], M2[u], M2[S_ref]]``.

    Parameters
    ----------
    ymom, umom, smom : array_like, shape (>= 3, N)
        Poisson moments of the load torque T, the throttle u and the speed reference S_ref.
    lam : float
        Poisson filter pole [rad/s].

    Returns
    -------
    target : ndarray, shape (N,)
    Phi : ndarray, shape (N, 4)
        ``target = Phi @ [a1, a2, b_u, b_s]`` (Eq A.28).

    Examples
    --------
    >>> from tuken.ident import pmf_moments
    >>> m = pmf_moments(np.ones(100), 0.02, 1.0, 2)
    >>> target, Phi = miso_regression(m, m, m)
    >>> target.shape, Phi.shape
    ((100,), (100, 4))
    """
    ymom = np.asarray(ymom, dtype=float)
    target = derivative_moment(ymom, 2, 2, lam)
    Phi = np.column_stack([
        -derivative_moment(ymom, 1, 2, lam),
        -derivative_moment(ymom, 0, 2, lam),
        np.asarray(umom, dtype=float)[2],
        np.asarray(smom, dtype=float)[2],
    ])
    return target, Phi
