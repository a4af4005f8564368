"""Argument checks shared by the public functions of :mod:`tuken.ident` and :mod:`tuken.design`.

Every check raises ``ValueError`` with one line naming the argument, before any work is done
(NaN and infinite values are never propagated into an estimate or a design).
"""
from __future__ import annotations

import numpy as np

__all__ = ["finite_array", "finite_scalar", "positive", "NoInformationError"]


class NoInformationError(ValueError):
    """The record carries no information about the dynamics (constant input, or an output that
    the best model explains no better than its mean): no model is returned.

    Examples
    --------
    >>> import numpy as np
    >>> from tuken.ident import identify
    >>> try:
    ...     identify(np.ones(100), np.zeros(100), 0.1)
    ... except NoInformationError as exc:
    ...     print(str(exc)[:32])
    u is constant over the record: n
    """


def finite_array(x, name: str, ndim: int | tuple | None = None, min_size: int = 1) -> np.ndarray:
    """``x`` as a float array; ValueError naming ``name`` if it is not numeric, has the wrong
    number of dimensions, fewer than ``min_size`` elements, or any NaN/inf element."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of real numbers, got {type(x).__name__}") from None
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, int) else tuple(ndim)
        if a.ndim not in allowed:
            raise ValueError(f"{name} must have {' or '.join(map(str, allowed))} dimension(s), "
                             f"got shape {a.shape}")
    if a.size < min_size:
        raise ValueError(f"{name} must have at least {min_size} element(s), got {a.size}")
    bad = ~np.isfinite(a)
    if bad.any():
        idx = np.argwhere(bad)[0]
        where = idx[0] if a.ndim == 1 else tuple(int(i) for i in idx)
        raise ValueError(f"{name} contains {int(bad.sum())} NaN/infinite value(s) "
                         f"(first at index {where})")
    return a


def finite_scalar(x, name: str) -> float:
    """``x`` as a finite float; ValueError naming ``name`` otherwise."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {x!r}") from None
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {x!r}")
    return v


def positive(x, name: str) -> float:
    """``x`` as a finite float > 0; ValueError naming ``name`` otherwise."""
    v = finite_scalar(x, name)
    if v <= 0:
        raise ValueError(f"{name} must be positive, got {x!r}")
    return v
