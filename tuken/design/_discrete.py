"""Discretisation helpers used by :mod:`tuken.design` (zero-order hold and Tustin).

``tuken.ident.discretize`` (written in parallel by the identification engineer) is
the project's canonical ZOH routine. Until it is importable this module uses
:func:`scipy.signal.cont2discrete` directly; both are the exact ZOH transform that the
Fortran ``convert0 ... convert5`` routines implement from z-transform tables, so the
numbers agree to round-off (checked in ``tests/test_design_feedforward.py`` against the
closed-form ``convert1`` formula of the listing).
"""
from __future__ import annotations

import numpy as np
from scipy import signal

from tuken.poly import as_poly, trim

__all__ = ["zoh", "tustin"]


def _check(num, den, h):
    num = as_poly(num, "num")
    den = as_poly(den, "den")
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"sampling period h must be a positive number of seconds, got {h}")
    if den[0] == 0 or (den.size == 1 and den[0] == 0):
        raise ValueError("den must not be the zero polynomial")
    if len(num) > len(den):
        raise ValueError(f"continuous model is improper: deg num = {len(num) - 1} > "
                         f"deg den = {len(den) - 1}")
    return num, den


def zoh(num, den, h: float):
    """Zero-order-hold discretisation of ``num(s)/den(s)`` with period ``h`` [s].

    Returns ``(b, a)`` in descending powers of z, ``a`` monic and ``len(b) == len(a)``
    trimmed of leading zeros (so a strictly proper result has ``deg b < deg a``).
    Implements the ZOH transform of Section 5.5.1 ("exact discretization ... zero-order
    hold included") done in the listing by ``convert0``-``convert5``.
    """
    num, den = _check(num, den, h)
    bz, az, _ = signal.cont2discrete((num, den), h, method="zoh")
    bz = np.atleast_1d(np.squeeze(bz)).astype(float)
    az = np.asarray(az, dtype=float)
    bz = bz / az[0]
    az = az / az[0]
    # cont2discrete returns tiny (1e-17) leading numerator terms for strictly proper models
    scale = max(np.max(np.abs(bz)), 1e-300)
    bz = trim(np.where(np.abs(bz) < 1e-13 * scale, 0.0, bz))
    return bz, az


def tustin(num, den, h: float):
    """Tustin (bilinear) discretisation, ``s = (2/h)(z-1)/(z+1)``, as ``tustin24 ... tustin55``.

    Section 5.5.1: used by the listing for models above third order. Returns ``(b, a)``
    with ``a`` monic; ``len(b) == len(a)`` (the bilinear map preserves the degree).
    """
    num, den = _check(num, den, h)
    bz, az = signal.bilinear(num, den, fs=1.0 / h)
    bz = np.asarray(bz, float) / az[0]
    az = np.asarray(az, float) / az[0]
    return bz, az
