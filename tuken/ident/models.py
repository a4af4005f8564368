"""The model structures of Section 4.4.1 / Fig 4.8 and their PMF regressions (Appendix A).

SISO models (``model`` 1-6), denominators monic, coefficients in descending powers of s::

    1: b1 / (s + a1)                                     (Eqs A.1-A.4,   tmodel1)
    2: b1 / (s^2 + a1 s + a2)                            (Eqs A.5-A.8,   tmodel2)
    3: (b1 s + b2) / (s^2 + a1 s + a2)                   (Eqs A.9-A.12,  tmodel3)
    4: b1 / (s^3 + a1 s^2 + a2 s + a3)                   (Eqs A.13-A.16, tmodel4)
    5: (b1 s + b2) / (s^3 + a1 s^2 + a2 s + a3)          (Eqs A.17-A.20, tmodel5)
    6: (b1 s^2 + b2 s + b3) / (s^3 + a1 s^2 + a2 s + a3) (Eqs A.21-A.24, tmodel6)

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

__all__ = ["MODEL_STRUCTURES", "structure_of", "n_params", "siso_regression", "miso_regression"]

#: model number -> (denominator order n, numerator order m)
MODEL_STRUCTURES = {1: (1, 0), 2: (2, 0), 3: (2, 1), 4: (3, 0), 5: (3, 1), 6: (3, 2)}


def structure_of(n: int, m: int) -> int:
    """Model number (1-6) of denominator order n and numerator order m."""
    for k, v in MODEL_STRUCTURES.items():
        if v == (n, m):
            return k
    raise ValueError(f"no model structure with den order {n} and num order {m}")


def n_params(model: int) -> int:
    if model not in MODEL_STRUCTURES:
        raise ValueError(f"model must be one of 1..6, got {model!r}")
    n, m = MODEL_STRUCTURES[model]
    return n + m + 1


def siso_regression(model: int, ymom, umom, lam: float = 1.0):
    """PMF regression of Appendix A for ``model`` (1-6).

    ``ymom``, ``umom``: output and input moments, shape (K, N) with K >= n+1 rows
    (moment index first).  Returns ``(target, Phi)`` with ``target`` (N,) and ``Phi``
    (N, n+m+1) such that ``target = Phi @ theta``.
    """
    if model not in MODEL_STRUCTURES:
        raise ValueError(f"model must be one of 1..6, got {model!r}")
    n, m = MODEL_STRUCTURES[model]
    ymom = np.asarray(ymom, dtype=float)
    umom = np.asarray(umom, dtype=float)
    k = n
    target = derivative_moment(ymom, n, k, lam)
    cols = [-derivative_moment(ymom, n - i, k, lam) for i in range(1, n + 1)]
    cols += [derivative_moment(umom, m - j, k, lam) for j in range(m + 1)]
    return target, np.column_stack(cols)


def miso_regression(ymom, umom, smom, lam: float = 1.0):
    """Eq A.28: ``target = M2[T'']``, ``Phi = [-M2[T'], -M2[T], M2[u], M2[S_ref]]``."""
    ymom = np.asarray(ymom, dtype=float)
    target = derivative_moment(ymom, 2, 2, lam)
    Phi = np.column_stack([
        -derivative_moment(ymom, 1, 2, lam),
        -derivative_moment(ymom, 0, 2, lam),
        np.asarray(umom, dtype=float)[2],
        np.asarray(smom, dtype=float)[2],
    ])
    return target, Phi
