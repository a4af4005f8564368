"""Chapter 5 and Section 6.1: the printed controller designs, printed beside recomputed.

Every *computed* number comes from :func:`tuken.design.reproduce_equations` (the designs
recomputed from the plants the dissertation states, with the parameters documented in
:data:`tuken.design.SETUPS`); every *printed* number comes from :mod:`tuken.reference`.

One :class:`~tuken.scorecard.Comparison` per printed coefficient. Not compared (they are
not results): the leading 1 of a monic R (fixed by normalisation) and the coefficients a
printed polynomial leaves out (the missing constant of ``T_c = 2.93z^2 - 1.51z`` and the
missing terms of ``T = 4.106z^3``, which are structurally zero in the design).

Status rule (``tolerance`` is always half a unit of the printed last digit):

* ``reproduced``: |computed - printed| <= tolerance;
* ``consistent``: (groups without a rounding band, Eqs 5.23-5.25: never), or
  outside the tolerance but the printed value lies inside the range the
  design spans when the stated plant is perturbed within *its* printed rounding
  (:func:`tuken.design.rounding_sensitivity`, 200 uniform samples, ``seed=0``), i.e.
  the printed number is consistent with the stated inputs although the rounded inputs
  cannot pin it down; for Eq 5.31 a 0.08 % difference explained by a listing constant;
* ``not reproduced``: neither -- a misprint (Eq 6.13's 46.16) or a design that cannot
  follow from its stated plant (Eqs 6.18-6.20, finding F9).

Findings referred to (``book/findings/findings_design.md``): F1 tau = 0.30 s (text 0.25 s) for
Eqs 6.3-6.17; F2 observer at the desired pole for Eqs 5.23-5.25, 6.3-6.9; F5 Eq 6.13
misprint; F6 the safe plant is ENGINE's hard-coded one; F9 Eqs 6.18-6.20 impossible.
"""
from __future__ import annotations

from dataclasses import replace
from functools import cache, lru_cache

import numpy as np

from .. import reference
from ..comparison import Comparison, ComparisonTable
from ..design import reproduce_equations, rounding_sensitivity

__all__ = ["TABLES", "computed", "bands", "SENSITIVITY_SAMPLES", "SENSITIVITY_SEED",
           "safe_controller_table", "safe_feedforward_table", "cancelling_table",
           "non_cancelling_table", "origin_observer_table", "modified_search_table",
           "no_integrator_table"]

SENSITIVITY_SAMPLES = 200
SENSITIVITY_SEED = 0

_NAMES = {"R": "R", "S": "S", "T": "T"}


@lru_cache(maxsize=1)
def computed() -> dict:
    """:func:`tuken.design.reproduce_equations` (cached)."""
    return reproduce_equations()


@cache
def bands(key: str) -> dict:
    """Seeded rounding-sensitivity ranges of design group ``key`` (cached)."""
    return rounding_sensitivity(key, n_samples=SENSITIVITY_SAMPLES, seed=SENSITIVITY_SEED)


#: the 15 printed coefficients of Eqs 6.3-6.5 and 6.7-6.9 that come from one plant (Eq 6.1)
_JOINT_EQS = (("6.3-6.5", ("6.3", "6.4", "6.5")), ("6.7-6.9", ("6.7", "6.8", "6.9")))


def _joint_items():
    items = []
    for key, eqs in _JOINT_EQS:
        for eq, poly in zip(eqs, "RST"):
            for i, p in enumerate(reference.equation(eq)["num"]):
                if (i == 0 and poly == "R") or (not isinstance(p, float) and p == 0):
                    continue
                items.append((key, eq, poly, i, p))
    return items


@lru_cache(maxsize=1)
def joint_fit_6_1() -> dict:
    """Eqs 6.3-6.9 tested jointly: one plant inside the rounding box of Eq 6.1 for all 15 coefficients.

    The two designs (cancelling, non-cancelling) come from one plant, so "consistent with the
    rounding of the inputs" must hold for all coefficients with the *same* plant.  Nelder-Mead from
    the printed plant minimises the squared excess of |computed - printed| over half a printed unit,
    over the box b, a +- 0.0005.  T of Eq 6.9 is t0 (z - a)^2 for every plant (its observer and
    desired poles are both at a = exp(-0.2/0.30)), so t2 = a^2 t0 whatever the plant: the fit
    leaves t2 out and the misprint test below decides it.

    Returns ``{"x": plant offsets in half units, "r": misfit / half unit per item (key, eq, poly,
    i), "t2_range": the t2 that t0's printed rounding allows, "a": a}``.
    """
    from scipy.optimize import minimize

    from ..design.dissertation import PLANT_6_1, _design
    items = _joint_items()
    b0, a0 = np.array(PLANT_6_1[0], float), np.array(PLANT_6_1[1], float)
    printed = np.array([float(it[4]) for it in items])
    hu = np.array([reference.half_unit(it[4]) for it in items])

    def coeffs(x):
        x = np.clip(x, -1.0, 1.0)
        b, a = b0 + 5e-4 * x[:2], a0.copy()
        a[1:] += 5e-4 * x[2:]
        des = {key: _design(key, list(b), list(a)) for key, _ in _JOINT_EQS}
        return np.array([getattr(des[k], poly)[i] for k, _, poly, i, _ in items])

    t2 = next(j for j, it in enumerate(items) if it[1] == "6.9" and it[3] == 2)
    mask = np.ones(len(items), bool)
    mask[t2] = False

    def excess(x):
        r = np.abs(coeffs(x) - printed) / hu
        return float(np.sum(np.maximum(r - 1.0, 0.0)[mask] ** 2) + 1e-6 * np.sum(r[mask] ** 2))

    res = minimize(excess, np.zeros(4), method="Nelder-Mead",
                   options={"xatol": 1e-4, "fatol": 1e-12, "maxiter": 3000})
    x = np.clip(res.x, -1.0, 1.0)
    r = np.abs(coeffs(x) - printed) / hu
    a = float(np.exp(-0.2 / 0.30))
    t0 = reference.equation("6.9")["num"][0]
    h0 = reference.half_unit(t0)
    return {"x": x, "r": {it[:4]: float(v) for it, v in zip(items, r)}, "a": a,
            "t2_range": (a * a * (t0 - h0), a * a * (t0 + h0)), "t2_ratio": float(
                computed()["6.9"][2] / computed()["6.9"][0])}


def _joint_status(key, eq, poly, i, nominal_ok: bool):
    """(status, reason) of one coefficient of Eqs 6.3-6.9 under the joint test."""
    fit = joint_fit_6_1()
    if eq == "6.9" and i == 2:
        lo, hi = fit["t2_range"]
        p = reference.equation("6.9")["num"][2]
        inside = lo - reference.half_unit(p) <= p <= hi + reference.half_unit(p)
        if not inside:
            return ("not reproduced", f"misprint: T = t0 (z - a)^2 for every plant (t2/t0 = {fit['t2_ratio']:.4f} "
                                      f"= a^2), so the printed t0 forces t2 in {lo:.4f} .. {hi:.4f}")
    r = fit["r"][(key, eq, poly, i)]
    if r <= 1.0 + 1e-3:
        why = (f"one plant inside Eq 6.1's rounding gives all coefficients of Eqs 6.3-6.9 but t2 to the printed "
               f"digits together (misfit {r:.2f} half units)")
        return ("reproduced" if nominal_ok else "consistent", why)
    return ("not reproduced", f"no single plant inside Eq 6.1's rounding gives it with the others "
                              f"(best joint misfit {r:.2f} half units)")


#: a plant inside the printed rounding of Eq 6.10 (found by least squares on Eqs 6.12 and 6.15-6.17;
#: the same plant as ``tests/test_design_placement.py``)
PLANT_6_10_INSIDE_ROUNDING = ((0.075076, 0.002365, -0.049391), (1.0, -2.245494, 1.716989, -0.4505))


#: the best plant found inside the printed rounding of Eq 6.10 for *all* coefficients of Eqs 6.12-6.17 together
#: (:func:`joint_search_6_10`: Nelder-Mead from six starts on the summed squared excess over one half unit, 461.6
#: read for Eq 6.13's 46.16, 2.4 CPU-minutes); b2, a2 and a3 sit on the edge of the box.  It decides the
#: *consistent* rows of Eqs 6.12-6.17 (the joint rule of the scorecard), as :func:`joint_fit_6_1` does for 6.3-6.9.
PLANT_6_10_JOINT = ((0.0750349018190417, 0.002365, -0.049341252463279216),
                    (1.0, -2.2448524869810367, 1.7165, -0.4505))

_EQS_6_10 = ("6.12", "6.13", "6.14", "6.15", "6.16", "6.17")


def _box_6_10():
    e = reference.equation("6.10")
    b0, a0 = np.array(e["num"], float), np.array(e["den"][1:], float)
    hb = np.array([reference.half_unit(v) for v in e["num"]])
    ha = np.array([reference.half_unit(v) for v in e["den"][1:]])
    return b0, hb, a0, ha


def joint_search_6_10(starts=None, maxfev: int = 6000, seed: int = 0):
    """Search the rounding box of Eq 6.10 for the plant that gives Eqs 6.12-6.17 best *together*.

    Objective: the sum over every printed coefficient of Eqs 6.12-6.17 (46.16 read as 461.6) of
    ``max(misfit - 1, 0)**2``, misfit in half printed units; observers a_o = 0 and 0.42 (tau = 0.30 s).
    ``starts``: points of the box in units of its half-widths (default: the nominal plant, the
    :data:`PLANT_6_10_INSIDE_ROUNDING` corner and four uniform draws of ``seed``).  Returns ``(b, a, objective)``.
    :data:`PLANT_6_10_JOINT` is its result with the defaults (several CPU-minutes).
    """
    from scipy.optimize import minimize

    from ..design import pole_placement
    b0, hb, a0, ha = _box_6_10()
    items = []
    for eq in _EQS_6_10:
        pr = [float(v) for v in reference.equation(eq)["num"]]
        hu = [reference.half_unit(v) for v in reference.equation(eq)["num"]]
        if eq == "6.13":
            pr[1], hu[1] = 461.6, 0.05
        items += [(eq, i, p, h) for i, (p, h) in enumerate(zip(pr, hu)) if p != 0 and not (i == 0 and p == 1)]
    target = np.array([p for *_, p, _h in items])
    half = np.array([h for *_, h in items])

    def plant(x):
        x = np.clip(x, -1, 1)
        return list(b0 + hb * x[:3]), [1.0] + list(a0 + ha * x[3:])

    def excess(x):
        b, a = plant(x)
        d0 = pole_placement(b, a, 0.2, 0.30, observer=0.0)
        d1 = pole_placement(b, a, 0.2, 0.30, observer=0.42)
        polys = dict(zip(_EQS_6_10, (d0.R, d0.S, d0.T, d1.R, d1.S, d1.T)))
        got = np.array([np.asarray(polys[eq], float)[-len(reference.equation(eq)["num"]):][i]
                        for eq, i, _p, _h in items])
        return float(np.sum(np.maximum(np.abs(got - target) / half - 1, 0) ** 2))

    if starts is None:
        ib, ia = PLANT_6_10_INSIDE_ROUNDING
        corner = np.r_[(np.array(ib) - b0) / hb, (np.array(ia[1:]) - a0) / ha]
        rng = np.random.default_rng(seed)
        starts = [corner, np.zeros(6)] + [rng.uniform(-1, 1, 6) for _ in range(4)]
    best = min((minimize(excess, np.asarray(x0, float), method="Nelder-Mead",
                         options=dict(xatol=1e-5, fatol=1e-10, maxiter=maxfev, maxfev=maxfev)) for x0 in starts),
               key=lambda r: r.fun)
    b, a = plant(best.x)
    return tuple(float(v) for v in b), tuple(float(v) for v in a), float(best.fun)


def in_box_6_10(plant) -> bool:
    """Whether ``plant = (b, a)`` lies inside the printed rounding of Eq 6.10."""
    b0, hb, a0, ha = _box_6_10()
    b, a = np.asarray(plant[0], float), np.asarray(plant[1][1:], float)
    return bool(np.all(np.abs(b - b0) <= hb * (1 + 1e-9)) and np.all(np.abs(a - a0) <= ha * (1 + 1e-9)))


@lru_cache(maxsize=4)
def inside_rounding_misfits(plant=PLANT_6_10_INSIDE_ROUNDING) -> dict:
    """Eqs 6.12-6.17 from ``plant`` (default :data:`PLANT_6_10_INSIDE_ROUNDING`; :data:`PLANT_6_10_JOINT`
    decides the joint statuses): |designed - printed| in half printed units.

    Eq 6.13's z^2 coefficient is read as 461.6 (erratum E6.3, one decimal).  Returns
    ``{eq: [misfit per printed coefficient]}`` plus ``"a_o"`` (where the search stops) and
    ``"root"`` (the unstable root of R of Eq 6.12).
    """
    from ..design import pole_placement
    b, a = plant
    d0 = pole_placement(list(b), list(a), 0.2, 0.30, observer=0.0)
    ds = pole_placement(list(b), list(a), 0.2, 0.30, observer="search")
    out = {}
    for eq, poly in (("6.12", d0.R), ("6.13", d0.S), ("6.14", d0.T), ("6.15", ds.R), ("6.16", ds.S), ("6.17", ds.T)):
        printed = [float(v) for v in reference.equation(eq)["num"]]
        hu = [reference.half_unit(v) for v in reference.equation(eq)["num"]]
        if eq == "6.13":
            printed[1], hu[1] = 461.6, 0.05
        poly = np.asarray(poly, float)[-len(printed):]
        out[eq] = [float(abs(c - p) / h) for c, p, h in zip(poly, printed, hu)]
    out["a_o"] = float(ds.a_o)
    roots = np.roots(np.asarray(d0.R, float))
    out["root"] = float(roots[np.argmax(np.abs(roots))].real)
    return out


def _joint_status_610(eq, i, nominal_ok: bool):
    """(status, reason) of coefficient ``i`` of Eq ``eq`` (6.12-6.17) under the joint test."""
    r = inside_rounding_misfits(PLANT_6_10_JOINT)[eq][i]
    if r <= 1.0 + 1e-3:
        return ("reproduced" if nominal_ok else "consistent",
                f"one plant inside Eq 6.10's rounding gives it together with the other coefficients of Eqs "
                f"6.12-6.17 that it reaches (misfit {r:.2f} half units)")
    return ("not reproduced", f"the best plant found inside Eq 6.10's rounding for Eqs 6.12-6.17 together misses "
                              f"it by {r:.2f} half units (the stated plant's rounding band alone would contain it)")


def _joint_scalar(printed, nominal, joint_value):
    """fixed_status of a scalar of Eqs 6.12-6.17 (the root of R, the search's end point) under the joint test."""
    tol = reference.half_unit(printed)
    if abs(nominal - printed) <= tol * (1 + 1e-12):
        return None
    return "consistent" if abs(joint_value - printed) <= tol * (1 + 1e-9) else "not reproduced"


def _power_label(k: int) -> str:
    return "z^0" if k == 0 else ("z" if k == 1 else f"z^{k}")


def _printed_coeffs(eq: str):
    row = reference.equation(eq)
    return row["name"], list(row["num"])


def _status(printed, value, band):
    """fixed_status for the rule in the module docstring (None = automatic)."""
    tol = reference.half_unit(printed)
    if abs(value - printed) <= tol * (1 + 1e-12) or band is None:
        return None  # automatic: the scorecard's recomputed rule
    if band is not None and band[0] - tol <= printed <= band[1] + tol:
        return "consistent"
    return "not reproduced"


def _poly_rows(eq, poly_name, comp, band_key=None, reasons=None, skip_leading_one=True,
               overrides=None):
    """Comparisons for the coefficients of printed polynomial ``eq``."""
    name, printed = _printed_coeffs(eq)
    comp = np.asarray(comp, float)
    if len(comp) != len(printed):
        raise ValueError(f"Eq {eq}: computed has {len(comp)} coefficients, printed {len(printed)}")
    band = bands(band_key)[poly_name] if band_key else None
    n = len(printed) - 1
    rows = []
    for i, p in enumerate(printed):
        if i == 0 and skip_leading_one and poly_name == "R":
            continue
        if not isinstance(p, float) and p == 0:   # typed 0 for a term the text does not print
            continue
        k = n - i
        b = (float(band[0][i]), float(band[1][i])) if band is not None else None
        status = _status(p, float(comp[i]), b)
        reason = (reasons or {}).get(status or "reproduced", "")
        if band_key in ("6.3-6.5", "6.7-6.9"):
            nominal_ok = abs(float(comp[i]) - p) <= reference.half_unit(p) * (1 + 1e-12)
            status, reason = _joint_status(band_key, eq, poly_name, i, nominal_ok)
        elif band_key in ("6.12-6.14", "6.15-6.17"):
            nominal_ok = abs(float(comp[i]) - p) <= reference.half_unit(p) * (1 + 1e-12)
            status, reason = _joint_status_610(eq, i, nominal_ok)
        if b is not None:
            reason = f"{reason} [rounding band {b[0]:.4g} .. {b[1]:.4g}]".strip()
        if overrides and k in overrides:
            status, reason = overrides[k]
        rows.append(Comparison(f"Eq {eq}", f"{name}: coefficient of {_power_label(k)}", p,
                               float(comp[i]), reference.half_unit(p), reason=reason,
                               fixed_status=status))
    return rows


# ----------------------------------------------------------------------------- tables
@cache
def safe_controller_band(n_samples: int = 400, seed: int = 0) -> dict:
    """Ranges of R, S, T of Eqs 5.23-5.25 when ENGINE's four plant constants (b = 0.0879, 0.0684;
    a = -1.3509, 0.4711, printed to four decimals) move inside their printed rounding (uniform,
    half a unit of the last digit, ``n_samples`` seeded draws, the nominal plant included).

    Returns
    -------
    dict
        ``{"R": (min, max), "S": ..., "T": ...}``, element-wise coefficient ranges (descending powers).
    """
    from ..design import pole_placement
    from ..design.safe import ENGINE_H, ENGINE_TAU, safe_plant
    b0, a0 = safe_plant("engine")
    rng = np.random.default_rng(seed)
    rec = {"R": [], "S": [], "T": []}
    for k in range(n_samples + 1):
        b, a = np.array(b0, float), np.array(a0, float)
        if k:
            b = b + rng.uniform(-5e-5, 5e-5, b.size)
            a[1:] = a[1:] + rng.uniform(-5e-5, 5e-5, a.size - 1)
        d = pole_placement(list(b), list(a), ENGINE_H, ENGINE_TAU, integrator=True, cancel_zeros=False,
                           observer="pole")
        for name in rec:
            rec[name].append(np.asarray(getattr(d, name), float))
    return {k: (np.min(v, axis=0), np.max(v, axis=0)) for k, v in rec.items()}


def safe_controller_table() -> ComparisonTable:
    """Eqs 5.23-5.25: ENGINE's safe controller (control2i, tau = 0.25 s, a_o = a)."""
    c = computed()
    why = {"reproduced": "ENGINE's hard-coded plant (b=0.0879, 0.0684; a=-1.3509, 0.4711), "
                         "tau=0.25 s, observer at the desired pole (F2, F6)",
           "consistent": "computed value sits on the rounding boundary (within 5 half-units): "
                     "-1.7435 = -2 a T(z^2), a = exp(-0.8); the listing hard-codes -1.744",
           "not reproduced": "more than 5 half-units from the printed digit"}
    band = safe_controller_band()
    rows = []
    for eq, p in (("5.23", "R"), ("5.24", "S"), ("5.25", "T")):
        _, printed = _printed_coeffs(eq)
        for r in _poly_rows(eq, p, c[eq], reasons=why):
            i = next(k for k in range(len(printed)) if r.item.endswith(f"of {_power_label(len(printed) - 1 - k)}"))
            lo, hi = float(band[p][0][i]), float(band[p][1][i])
            if r.status == "not reproduced" and lo - r.abs_tolerance <= float(r.printed) <= hi + r.abs_tolerance:
                r = replace(r, fixed_status="consistent",
                            reason=f"{float(r.computed):.5f} is just outside half a printed unit; ENGINE's plant "
                                   f"constants inside their printed rounding reach it")
            rows.append(replace(r, reason=f"{r.reason} [rounding band {lo:.5g} .. {hi:.5g}]"))
    return ComparisonTable("Eqs 5.23-5.25: the safe controller", tuple(rows),
                           note="Designed from PROGRAM ENGINE's discrete plant constants, which are "
                                "1.6 % above the ZOH of Eq 4.35 (finding F6).")


def safe_feedforward_table() -> ComparisonTable:
    """Eq 5.31: safe feedforward = ZOH of the speed model over ENGINE's b1 z + b2."""
    num, den = computed()["5.31"]
    row = reference.equation("5.31")
    pn, pd = list(row["num"]), list(row["den"])
    rows = []
    for i, p in enumerate(pn):
        st = None
        if abs(float(num[i]) - p) <= reference.half_unit(p) * (1 + 1e-12):
            reason = "ZOH of 4.15/(s^2+3.76s+4.34) at h = 0.2 s"
        else:
            st = "consistent"
            reason = (f"ZOH of 4.15/(s^2+3.76s+4.34) gives {num[i]:.5f} "
                      f"({(num[i] / p - 1) * 100:+.2f} %); ENGINE hard-codes cb1 = 0.06464/b1")
        rows.append(Comparison("Eq 5.31", f"numerator: coefficient of {_power_label(len(pn) - 1 - i)}",
                               p, float(num[i]), reference.half_unit(p), reason=reason,
                               fixed_status=st))
    for i, p in enumerate(pd):
        rows.append(Comparison("Eq 5.31", f"denominator: coefficient of {_power_label(len(pd) - 1 - i)}",
                               p, float(den[i]), reference.half_unit(p),
                               reason="the ZOH of Eq 4.35 gives "
                                      "0.0865, 0.0673 (F6)"))
    return ComparisonTable("Eq 5.31: the safe feedforward compensator", tuple(rows))


_WHY_61 = {"reproduced": "Eq 6.1, tau = 0.30 s (F1), a_o = a (F2)",
           "consistent": "Eq 6.1 with tau = 0.30 s, a_o = a; printed value inside the spread "
                     "from the plant's 3-digit rounding",
           "not reproduced": "outside the rounding spread of the stated plant"}


def cancelling_table() -> ComparisonTable:
    """Eqs 6.3-6.5: zero-cancelling design for Eq 6.1 (control2ic)."""
    c = computed()
    rows = []
    for eq, p in (("6.3", "R"), ("6.4", "S"), ("6.5", "T")):
        rows += _poly_rows(eq, p, c[eq], band_key="6.3-6.5", reasons=_WHY_61)
    return ComparisonTable("Eqs 6.3-6.5: zero-cancelling controller for Eq 6.1", tuple(rows))


def non_cancelling_table() -> ComparisonTable:
    """Eqs 6.7-6.9: non-cancelling design for Eq 6.1 (control2i)."""
    c = computed()
    rows = []
    for eq, p in (("6.7", "R"), ("6.8", "S"), ("6.9", "T")):
        rows += _poly_rows(eq, p, c[eq], band_key="6.7-6.9", reasons=_WHY_61)
    return ComparisonTable("Eqs 6.7-6.9: controller for Eq 6.1 without zero cancellation",
                           tuple(rows))


_WHY_610 = {"reproduced": "Eq 6.10, tau = 0.30 s (F1)",
            "consistent": "Eq 6.10, tau = 0.30 s; ill-conditioned (B(1) = 0.028): printed value "
                      "inside the spread from the plant's rounding",
            "not reproduced": "outside the rounding spread of the stated plant"}


def origin_observer_table() -> ComparisonTable:
    """Eqs 6.12-6.14 (observer at the origin) and the text's root of R at -14.4."""
    c = computed()
    rows = []
    for eq, p in (("6.12", "R"), ("6.13", "S"), ("6.14", "T")):
        ov = None
        if eq == "6.13":
            ov = {2: ("not reproduced",
                      "misprint (F5): S(1) = T(1) requires about 461.6 (a plant inside the "
                      "rounding gives 461.35)")}
        rows += _poly_rows(eq, p, c[eq], band_key="6.12-6.14", reasons=_WHY_610, overrides=ov)
    printed_root = reference.claim("eq6_12_unstable_root")
    joint = inside_rounding_misfits(PLANT_6_10_JOINT)
    b = bands("6.12-6.14")["max_root"]
    band = (-float(b[1]), -float(b[0]))   # the unstable root is real and negative
    rows.append(Comparison("Section 6.1", "unstable root of R (Eq 6.12)", printed_root,
                           c["6.12 root"], reference.half_unit(printed_root),
                           reason=f"stated plant gives {c['6.12 root']:.2f}; over the rounding "
                                  f"box {band[1]:.1f} .. {band[0]:.1f}; the joint plant gives {joint['root']:.2f}",
                           fixed_status=_joint_scalar(printed_root, c["6.12 root"], joint["root"])))
    return ComparisonTable("Eqs 6.12-6.14: observer at the origin (unstable R) for Eq 6.10",
                           tuple(rows))


def modified_search_table() -> ComparisonTable:
    """Eqs 6.15-6.17 (the modified search, control3i) and its end point a_o = 0.42."""
    c = computed()
    rows = []
    for eq, p in (("6.15", "R"), ("6.16", "S"), ("6.17", "T")):
        rows += _poly_rows(eq, p, c[eq], band_key="6.15-6.17", reasons=_WHY_610)
    printed = reference.claim("modified_observer_zero")
    joint = inside_rounding_misfits(PLANT_6_10_JOINT)
    b = bands("6.15-6.17")["a_o"]
    band = (float(b[0]), float(b[1]))
    rows.append(Comparison("Section 6.1", "observer zero a_o where the search stops", printed,
                           c["6.15 a_o"], reference.half_unit(printed),
                           reason=f"stated plant stops at {c['6.15 a_o']:.2f}; over the rounding "
                                  f"box {band[0]:.2f} .. {band[1]:.2f}; the joint plant stops at {joint['a_o']:.2f}",
                           fixed_status=_joint_scalar(printed, c["6.15 a_o"], joint["a_o"])))
    return ComparisonTable("Eqs 6.15-6.17: the modified pole-zero assignment for Eq 6.10",
                           tuple(rows))


def no_integrator_table() -> ComparisonTable:
    """Eqs 6.18-6.20: printed first-degree R, S, T cannot come from Eq 6.10 (F9)."""
    c = computed()
    rows = []
    for eq, p in (("6.18", "R"), ("6.19", "S"), ("6.20", "T")):
        name, printed = _printed_coeffs(eq)
        comp = np.asarray(c[eq])
        n = len(printed) - 1
        for i, v in enumerate(printed):
            if i == 0 and p == "R":
                continue
            rows.append(Comparison(
                f"Eq {eq}", f"{name}: coefficient of {_power_label(n - i)}", v, None,
                reference.half_unit(v), fixed_status="not reproduced",
                reason=(f"a first-degree {p} cannot place the 4 poles of a 3rd-order plant (F9); "
                        f"the stated recipe gives deg {p} = {len(comp) - 1}")))
    return ComparisonTable("Eqs 6.18-6.20: controller without integrator (said to be for Eq 6.10)",
                           tuple(rows),
                           note="T = 2.93z - 1.51 is T_c of Eq 6.5 divided by z (finding F9).")


TABLES = {
    "eq5.23-5.25-safe-controller": safe_controller_table,
    "eq5.31-safe-feedforward": safe_feedforward_table,
    "eq6.3-6.5-cancelling": cancelling_table,
    "eq6.7-6.9-non-cancelling": non_cancelling_table,
    "eq6.12-6.14-origin-observer": origin_observer_table,
    "eq6.15-6.17-modified-search": modified_search_table,
    "eq6.18-6.20-no-integrator": no_integrator_table,
}


# group-level classifications (simulated-cell rows, by construction, borderline) for direct calls too
from ._rules import scored_tables  # noqa: E402

TABLES = scored_tables(TABLES, globals())
