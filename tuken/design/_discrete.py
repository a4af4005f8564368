"""Discretisation used by :mod:`tuken.design`: the package's one ZOH and Tustin implementation,
:mod:`tuken.ident.discretize`, in the design layer's convention.

The ZOH is the exact transform that the Fortran ``convert0 ... convert5`` routines implement
from z-transform tables (Section 5.5.1; checked in ``tests/test_design_feedforward.py``
against the closed-form ``convert1`` of the listing, and in
``tests/test_validation_ident_design.py`` against ``control.sample_system``).
"""
from __future__ import annotations

import control
import numpy as np

from tuken.ident.discretize import discretize
from tuken.ident.discretize import tustin as _tustin
from tuken.ident.discretize import zoh as _zoh
from tuken.poly import as_poly, trim

__all__ = ["zoh", "tustin", "plant_polynomials"]


def _check(num, den, h):
    num = as_poly(num, "num")
    den = as_poly(den, "den")
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"sampling period h must be a positive number of seconds, got {h}")
    if den[0] == 0:
        raise ValueError("den must not be the zero polynomial")
    if len(num) > len(den):
        raise ValueError(f"continuous model is improper: deg num = {len(num) - 1} > "
                         f"deg den = {len(den) - 1}")
    return num, den


def zoh(num, den, h: float):
    """Zero-order-hold discretisation of ``num(s)/den(s)`` with period ``h`` [s].

    Returns ``(b, a)`` in descending powers of z, ``a`` monic, ``b`` trimmed of leading
    zeros (so a strictly proper result has ``deg b < deg a``).  Section 5.5.1: "exact
    discretization ... zero-order hold included" (``convert0``-``convert5``).

    Parameters
    ----------
    num, den : array_like
        Continuous model, descending powers of s (proper).
    h : float
        Sampling period [s].

    Returns
    -------
    b, a : ndarray

    Raises
    ------
    ValueError
        ``h`` not positive, a zero denominator, an improper model.

    Examples
    --------
    >>> b, a = zoh([1.0], [1.0, 1.0, 0.0], 0.5)      # 1/(s(s+1)), Astrom & Wittenmark Ex 3.1
    >>> np.round(b, 4), np.round(a, 4)
    (array([0.1065, 0.0902]), array([ 1.    , -1.6065,  0.6065]))
    """
    num, den = _check(num, den, h)
    bz, az, _ = _zoh(num, den, h)
    scale = max(np.max(np.abs(bz)), 1e-300)
    bz = trim(np.where(np.abs(bz) < 1e-13 * scale, 0.0, bz))
    return bz, az


def tustin(num, den, h: float):
    """Tustin (bilinear) discretisation, ``s = (2/h)(z-1)/(z+1)``, as ``tustin24 ... tustin55``.

    Section 5.5.1: used by the listing for models above third order. Returns ``(b, a)``
    with ``a`` monic; ``len(b) == len(a)`` (the bilinear map preserves the degree).

    Parameters
    ----------
    num, den, h
        As :func:`zoh`.

    Returns
    -------
    b, a : ndarray
        Same length, ``a`` monic.

    Raises
    ------
    ValueError
        For the arguments :func:`zoh` refuses.

    Examples
    --------
    >>> b, a = tustin([1.0], [1.0, 1.0], 0.1)
    >>> np.round(b, 5), np.round(a, 5)
    (array([0.04762, 0.04762]), array([ 1.     , -0.90476]))
    """
    num, den = _check(num, den, h)
    return _tustin(num, den, h)


def plant_polynomials(plant, h=None):
    """``(b, a, h, delay_steps)`` of a python-control ``TransferFunction`` plant.

    A discrete SISO transfer function is used as it is (``h = plant.dt`` unless the
    ``dt`` is ``True``, then ``h`` is needed); a continuous one is sampled with the ZOH
    at ``h`` (the package's one implementation, :func:`tuken.ident.discretize`), its
    attribute ``delay_s`` (as :attr:`tuken.ident.Identification.tf` sets it), if any,
    becoming a fractional-delay ZOH model and ``delay_steps`` whole samples.  The delay
    steps are folded into A as ``A z^d`` by :func:`pole_placement`.

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace
        SISO plant, discrete or continuous (continuous: ``h`` required); a state-space plant is
        converted by ``control.ss2tf`` (its ``delay_s`` attribute, if any, kept).
    h : float, optional
        Sampling period [s] for a continuous plant or a discrete one with ``dt=True``.

    Returns
    -------
    b, a : ndarray
        Numerator and monic denominator in descending powers of z.
    h : float
        Sampling period [s].
    delay_steps : int
        Whole samples of delay.

    Raises
    ------
    ValueError
        Not SISO, or ``h`` missing / not positive.

    Examples
    --------
    >>> import control
    >>> g = control.tf([1.0], [1.0, 1.0])
    >>> g.delay_s = 1.2
    >>> b, a, h, d = plant_polynomials(g, h=0.5)
    >>> h, d, np.round(a, 4)
    (0.5, 2, array([ 1.    , -0.6065,  0.    ]))
    """
    if isinstance(plant, control.StateSpace):
        delay_attr = getattr(plant, "delay_s", None)
        plant = control.ss2tf(plant)
        if delay_attr is not None:
            plant.delay_s = delay_attr
    if not isinstance(plant, control.TransferFunction):
        raise TypeError(f"plant must be a control.TransferFunction or StateSpace, got {type(plant).__name__}")
    if plant.ninputs != 1 or plant.noutputs != 1:
        raise ValueError("plant must be single-input single-output")
    num = np.asarray(plant.num[0][0], float)
    den = np.asarray(plant.den[0][0], float)
    delay = float(getattr(plant, "delay_s", 0.0) or 0.0)
    if plant.isdtime(strict=True):
        dt = plant.dt
        if dt is True:
            if h is None:
                raise ValueError("the discrete plant has dt=True: give h (seconds)")
        else:
            if h is not None and not np.isclose(float(h), float(dt)):
                raise ValueError(f"h = {h} differs from the plant's sampling period dt = {dt}")
            h = float(dt)
        if delay:
            raise ValueError("a discrete plant carries its delay as poles at z = 0, not delay_s")
        return as_poly(num, "plant numerator"), as_poly(den, "plant denominator"), float(h), 0
    if h is None:
        raise ValueError("a continuous plant needs the sampling period h (seconds)")
    dm = discretize(num, den, float(h), delay)
    return dm.num, dm.den, float(h), int(dm.delay_steps)
