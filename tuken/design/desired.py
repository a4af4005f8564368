"""The desired closed-loop model of the RST design (Section 5.2.1, Eqs 5.13-5.19).

:func:`second_order_poles` is the listing's ``design`` pole pair; :func:`desired_model` builds
A_m, B_m and the split of B into cancelled and kept zeros that :func:`tuken.design.pole_placement`
solves for.  Split out of :mod:`tuken.design.placement` (re-exported there).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tuken.poly import as_poly, polymul, polypow, roots

__all__ = ["DesiredModel", "desired_model", "second_order_poles"]


def second_order_poles(h: float, zeta: float = 0.85, wn: float = 6.0) -> np.ndarray:
    """``z^2 + p1 z + p2`` for continuous poles with damping ``zeta`` and ``wn`` [rad/s].

    The listing's ``design`` routine (ONESHOT) computes
    ``p1 = -2 exp(-0.85*6 h) cos(6 h sqrt(1-0.85^2))``, ``p2 = exp(-2*0.85*6 h)`` and
    passes them to the no-integrator routines ``control2``, ``control2c``, ``control3``,
    ``control3c`` (the text's Section 5.3.1 instead states ``(z - a)^n`` for every case).

    Parameters
    ----------
    h : float
        Sampling period [s].
    zeta : float
        Damping ratio of the continuous poles.
    wn : float
        Natural frequency [rad/s].

    Returns
    -------
    ndarray, shape (3,)
        ``[1, p1, p2]``.

    Examples
    --------
    >>> np.round(second_order_poles(0.5, 0.7, 1.0), 4)      # Astrom & Wittenmark Example 3.1
    array([ 1.    , -1.3205,  0.4966])
    """
    if not 0 < zeta < 1:
        raise ValueError(f"zeta must be in (0, 1), got {zeta}")
    p1 = -2.0 * math.exp(-zeta * wn * h) * math.cos(wn * h * math.sqrt(1 - zeta ** 2))
    p2 = math.exp(-2.0 * zeta * wn * h)
    return np.array([1.0, p1, p2])


@dataclass(frozen=True)
class DesiredModel:
    """Desired closed loop ``Bm/Am`` and the factorisation ``B = B+ B-``, ``Bm = B- Bm*``.

    Attributes
    ----------
    Am, Bm : ndarray
        Desired closed loop Bm/Am (descending powers of z).
    Bm_star : ndarray
        Bm*, with Bm = B- Bm*.
    Bplus, Bminus : ndarray
        Cancelled (monic) and kept factors of B.
    pole : float or None
        The repeated pole a = exp(-h/tau) (None when ``am`` was given).

    Examples
    --------
    >>> m = desired_model([0.081, 0.064], [1, -1.389, 0.502], 0.2, tau=0.25, cancel_zeros=True)
    >>> np.round(m.Bplus, 4), np.round(m.Bm, 4)
    (array([1.    , 0.7901]), array([0.3032, 0.    ]))
    """
    Am: np.ndarray
    Bm: np.ndarray
    Bm_star: np.ndarray
    Bplus: np.ndarray
    Bminus: np.ndarray
    pole: float | None  # a = exp(-h/tau) when Am = (z - a)^n


def _split_zeros(b, cancel):
    lead = b[0]
    if cancel is True or cancel == "all":
        bplus = b / lead
        bminus = np.array([lead])
    elif cancel is False or cancel == "none":
        bplus = np.ones(1)
        bminus = b.copy()
    elif cancel == "stable":
        zs = roots(b)
        inside = zs[np.abs(zs) < 1.0]
        outside = zs[np.abs(zs) >= 1.0]
        bplus = np.real(np.poly(inside)) if inside.size else np.ones(1)
        bminus = lead * (np.real(np.poly(outside)) if outside.size else np.ones(1))
    else:
        raise ValueError(f"cancel_zeros must be True, False or 'stable', got {cancel!r}")
    return bplus, bminus


def desired_model(b, a, h: float, tau: float | None, cancel_zeros=False,
                  am=None) -> DesiredModel:
    """Desired model of Eqs 5.15-5.19 and the zero factorisation (steps 1-3).

    ``Am = (z - a)^n`` with ``a = exp(-h/tau)`` unless ``am`` (monic, degree n) is given.
    ``Bm = B- Bm*``, ``Bm* = Am(1)/B-(1) z^(deg B+)`` so that ``Bm(1)/Am(1) = 1``:
    cancelling: ``Bm = Am(1) z^m`` (Eqs 5.16, 5.18 with m = n - 1: ``(1-a)^2 z``,
    ``(1-a)^3 z^2``); non-cancelling: ``Bm = Am(1)/B(1) B(z)`` (Eqs 5.17, 5.19).

    Parameters
    ----------
    b, a : array_like
        Delay-free plant B(z)/A(z), descending powers of z.
    h : float
        Sampling period [s].
    tau : float or None
        Time constant of the desired model [s] (Eq 5.15); None only with ``am``.
    cancel_zeros : bool or str
        Cancel the process zeros (B+ = B/b0) or keep them (Eqs 5.16-5.19).
    am : array_like, optional
        Monic desired denominator of degree n, instead of (z - a)^n.

    Returns
    -------
    DesiredModel

    Raises
    ------
    ValueError
        Bad polynomials, ``tau`` not positive, ``am`` of the wrong degree.

    Examples
    --------
    >>> m = desired_model([0.081, 0.064], [1, -1.389, 0.502], 0.2, tau=0.25)
    >>> float(np.round(m.pole, 4)), np.round(m.Am, 4)
    (0.4493, array([ 1.    , -0.8987,  0.2019]))
    >>> float(np.round(np.polyval(m.Bm, 1.0) / np.polyval(m.Am, 1.0), 12))   # unit static gain
    1.0
    """
    b = as_poly(b, "b")
    a = as_poly(a, "a")
    n = len(a) - 1
    bplus, bminus = _split_zeros(b, cancel_zeros)
    if am is None:
        pole = math.exp(-h / tau)
        Am = polypow(np.array([1.0, -pole]), n)
    else:
        pole = None
        Am = as_poly(am, "am")
        if len(Am) - 1 != n or abs(Am[0] - 1.0) > 1e-12:
            raise ValueError(f"am must be monic of degree deg A = {n}, got {Am}")
    gain = np.polyval(Am, 1.0) / np.polyval(bminus, 1.0)
    bm_star = np.zeros(len(bplus))
    bm_star[0] = gain  # gain * z^(deg B+)
    Bm = polymul(bminus, bm_star)
    return DesiredModel(Am=Am, Bm=Bm, Bm_star=bm_star, Bplus=bplus, Bminus=bminus,
                        pole=pole)
