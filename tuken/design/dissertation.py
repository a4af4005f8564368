"""Recompute the dissertation's printed designs from their stated plants.

:func:`reproduce_equations` returns *computed* coefficients keyed by equation number;
it contains no printed results (the book puts the printed values from
``tuken.reference`` beside these). :data:`SETUPS` documents, per equation, the stated
plant and the design parameters used -- including the ones that differ from what the
text says, found with the Fortran listing as tie-breaker:

* Eqs 6.3-6.9, 6.12-6.20: ``tau = 0.30`` s. The text says 0.25 s (Sections 5.3.1,
  6.1), but ONESHOT's ``design`` sets ``tau=exp(-h/0.30)`` and only 0.30 s reproduces
  the printed T polynomials (e.g. T of Eq 6.9 has the double root 0.513 = exp(-0.2/0.3)).
* Eqs 5.23-5.25: ``tau = 0.25`` s (ENGINE's ``design``: ``exp(-h/0.25)``) on ENGINE's
  hard-coded discrete plant.
* Observer: Eqs 5.23-5.25, 6.3-6.5 and 6.7-6.9 use ``a_o = a`` (the desired pole), which
  ``control2i``/``control2ic`` hard-code -- not the search of Section 5.3 (that search
  would stop at ``a_o = 0``). Eqs 6.12-6.14: ``a_o = 0``. Eqs 6.15-6.17: the search
  (``control3i``).
* Eqs 6.11/6.2 print ``(1-a)^3 z^3/(z-a)^3`` and ``(1-a)^2 z^2/(z-a)^2``; the printed
  controllers are the non-cancelling (Eq 5.19, ``T = 4.106 z^3`` = ``(1-a)^3/B(1) Ao``)
  and the cancelling ``(1-a)^2 z`` (Eq 5.16, listing ``control2ic``) models.
* Eqs 6.18-6.20 cannot come from the third-order plant of Eq 6.10 (a first-degree R
  and S cannot place four closed-loop poles); we return the no-integrator design for
  Eq 6.10 that the stated recipe gives, and report the mismatch.
"""
from __future__ import annotations

import numpy as np

from tuken import reference
from tuken.design.placement import PolePlacementDesign, pole_placement
from tuken.design.safe import safe_controller, safe_feedforward

__all__ = ["SETUPS", "reproduction_designs", "reproduce_equations", "rounding_sensitivity",
           "PLANT_6_1", "PLANT_6_10"]



def _stated_plant(group: str, eq: str) -> tuple:
    """``(num, den)`` of a printed plant, as floats, from ``tuken/data/printed/`` (the only copy)."""
    row = reference.load(group).row(eq=eq)
    return tuple(float(v) for v in row["num"]), tuple(float(v) for v in row["den"])


PLANT_6_1 = _stated_plant("eq6.1-6.2", "6.1")
"""Stated throttle-torque plant of Eq 6.1 (input), ``h = 0.2`` s: ``(0.081, 0.064), (1, -1.389, 0.502)``."""
PLANT_6_10 = _stated_plant("eq6.10-6.11", "6.10")
"""Stated throttle-torque plant of Eq 6.10 (input), ``h = 0.2`` s:
``(0.075, 0.00236, -0.049), (1, -2.245, 1.717, -0.450)``."""
TAU_ONESHOT = 0.30
"""ONESHOT ``design``: ``tau=exp(-h/0.30)`` (text: 0.25 s)."""
H = 0.2

SETUPS = {
    "5.23-5.25": dict(plant="PROGRAM ENGINE constants", tau=0.25, integrator=True,
                      cancel_zeros=False, observer="pole (a_o = a, control2i)"),
    "5.31": dict(plant="ZOH of 4.15/(s^2+3.76s+4.34) over ENGINE b1, b2", h=0.2),
    "6.3-6.5": dict(plant="Eq 6.1", tau=TAU_ONESHOT, integrator=True, cancel_zeros=True,
                    observer="pole (a_o = a, control2ic)"),
    "6.7-6.9": dict(plant="Eq 6.1", tau=TAU_ONESHOT, integrator=True, cancel_zeros=False,
                    observer="pole (a_o = a, control2i)"),
    "6.12-6.14": dict(plant="Eq 6.10", tau=TAU_ONESHOT, integrator=True,
                      cancel_zeros=False, observer=0.0),
    "6.15-6.17": dict(plant="Eq 6.10", tau=TAU_ONESHOT, integrator=True,
                      cancel_zeros=False, observer="search (control3i)"),
    "6.18-6.20": dict(plant="Eq 6.10", tau=TAU_ONESHOT, integrator=False,
                      cancel_zeros=False, observer="search",
                      note="printed first-degree R, S are impossible for this plant"),
}


def _design(key, b=None, a=None) -> PolePlacementDesign:
    if key == "6.3-6.5":
        b0, a0 = PLANT_6_1
        return pole_placement(b or b0, a or a0, H, TAU_ONESHOT, cancel_zeros=True,
                              observer="pole")
    if key == "6.7-6.9":
        b0, a0 = PLANT_6_1
        return pole_placement(b or b0, a or a0, H, TAU_ONESHOT, observer="pole")
    if key == "6.12-6.14":
        b0, a0 = PLANT_6_10
        return pole_placement(b or b0, a or a0, H, TAU_ONESHOT, observer=0.0)
    if key == "6.15-6.17":
        b0, a0 = PLANT_6_10
        return pole_placement(b or b0, a or a0, H, TAU_ONESHOT, observer="search")
    if key == "6.18-6.20":
        b0, a0 = PLANT_6_10
        return pole_placement(b or b0, a or a0, H, TAU_ONESHOT, integrator=False,
                              observer="search")
    raise KeyError(key)


def reproduction_designs() -> dict:
    """Design objects for every reproduced group (keys as in :data:`SETUPS`).

    Figures 5.3, 6.3 and 6.4 are ``designs['5.23-5.25'].plot()``,
    ``designs['6.3-6.5'].plot()`` and ``designs['6.7-6.9'].plot()``.

    Returns
    -------
    dict of str to PolePlacementDesign or FeedforwardDesign
        ``"5.23-5.25"`` (safe controller), ``"5.31"`` (safe feedforward) and the Chapter 6
        groups ``"6.3-6.5"`` ... ``"6.18-6.20"``.

    Examples
    --------
    >>> d = reproduction_designs()
    >>> sorted(d)[:3], d["6.3-6.5"].report.implementable
    (['5.23-5.25', '5.31', '6.12-6.14'], True)
    """
    out = {"5.23-5.25": safe_controller(), "5.31": safe_feedforward()}
    for key in ("6.3-6.5", "6.7-6.9", "6.12-6.14", "6.15-6.17", "6.18-6.20"):
        out[key] = _design(key)
    return out


def reproduce_equations() -> dict:
    """Computed coefficients keyed by equation number (descending powers).

    Keys: ``"5.23"`` R, ``"5.24"`` S, ``"5.25"`` T; ``"5.31"`` ``(num, den)`` scaled so
    that the denominator's leading coefficient is ENGINE's b1 (the printed form);
    ``"6.3"``-``"6.5"``, ``"6.7"``-``"6.9"``, ``"6.12"``-``"6.14"``, ``"6.15"``-``"6.17"``,
    ``"6.18"``-``"6.20"`` (R, S, T of each design); ``"6.12 root"``: the root of R
    outside the unit circle; ``"6.15 a_o"``: the observer zero the search ends at.

    Returns
    -------
    dict
        Coefficient arrays (and the two scalars) keyed by equation number.

    Examples
    --------
    >>> eq = reproduce_equations()
    >>> np.round(eq["5.23"], 4)                                        # R of the safe controller
    array([ 1.    , -0.8219, -0.1781])
    """
    d = reproduction_designs()
    out = {}
    sc = d["5.23-5.25"]
    out["5.23"], out["5.24"], out["5.25"] = sc.R, sc.S, sc.T
    ff = d["5.31"]
    b1 = ff.gp_z[0][0]
    out["5.31"] = (ff.num * b1, ff.den * b1)
    for key, eqs in (("6.3-6.5", ("6.3", "6.4", "6.5")), ("6.7-6.9", ("6.7", "6.8", "6.9")),
                     ("6.12-6.14", ("6.12", "6.13", "6.14")),
                     ("6.15-6.17", ("6.15", "6.16", "6.17")),
                     ("6.18-6.20", ("6.18", "6.19", "6.20"))):
        des = d[key]
        out[eqs[0]], out[eqs[1]], out[eqs[2]] = des.R, des.S, des.T
    rts = d["6.12-6.14"].report.controller_poles
    out["6.12 root"] = complex(rts[np.argmax(np.abs(rts))]).real
    out["6.15 a_o"] = d["6.15-6.17"].a_o
    return out


def rounding_sensitivity(key: str, n_samples: int = 200, seed: int = 0,
                         progress: bool = False) -> dict:
    """How much the design of group ``key`` moves when the stated plant is perturbed
    within its printed rounding (uniform, half a unit of the last printed digit).

    Returns ``{"R": (min, max), "S": ..., "T": ..., "a_o": (min, max),
    "max_root": (min, max)}`` (element-wise coefficient ranges) plus ``"nominal"``.

    Parameters
    ----------
    key : str
        Design group (a key of :data:`SETUPS`).
    n_samples : int
        Perturbed plants drawn.
    seed : int
        Seed of the draws.
    progress : bool
        tqdm bar.

    Returns
    -------
    dict
        ``{"R", "S", "T", "a_o", "max_root"}`` ranges and ``"nominal"``.

    Raises
    ------
    ValueError
        Unknown ``key``.

    Examples
    --------
    >>> s = rounding_sensitivity("6.3-6.5", n_samples=5)
    >>> lo, hi = s["a_o"]
    >>> bool(lo <= s["nominal"]["a_o"] <= hi)
    True
    """
    from tqdm.auto import tqdm
    if key in ("6.3-6.5", "6.7-6.9"):
        b0, a0 = PLANT_6_1
        hb = np.array([5e-4, 5e-4])
        ha = np.array([5e-4, 5e-4])
    elif key in ("6.12-6.14", "6.15-6.17", "6.18-6.20"):
        b0, a0 = PLANT_6_10
        hb = np.array([5e-4, 5e-6, 5e-4])
        ha = np.array([5e-4, 5e-4, 5e-4])
    else:
        raise KeyError(f"no stated rounded plant for {key!r}")
    rng = np.random.default_rng(seed)
    b0 = np.array(b0)
    a0 = np.array(a0)
    rec = {"R": [], "S": [], "T": [], "a_o": [], "max_root": []}
    for _ in tqdm(range(n_samples), disable=not progress, desc=f"rounding {key}"):
        b = b0 + rng.uniform(-1, 1, b0.size) * hb
        a = a0.copy()
        a[1:] += rng.uniform(-1, 1, a0.size - 1) * ha
        des = _design(key, list(b), list(a))
        rec["R"].append(des.R)
        rec["S"].append(des.S)
        rec["T"].append(des.T)
        rec["a_o"].append(des.a_o)
        rec["max_root"].append(float(np.max(np.abs(des.report.controller_poles))))
    out = {k: (np.min(np.array(v), axis=0), np.max(np.array(v), axis=0))
           for k, v in rec.items()}
    nom = _design(key)
    out["nominal"] = {"R": nom.R, "S": nom.S, "T": nom.T, "a_o": nom.a_o}
    return out
