"""Validation statistics of a transient test: regression of feedback on reference (Section 5.1).

Two rule sets:

* ``"1991-hot"`` / ``"1991-cold"``: Table 5.1 of the dissertation (the 1991 EPA regression-line
  tolerances, 40 CFR 86.1341-90 of that time) plus the cycle-work window (+5 % / -15 %).
* ``"1065"``: the current rules of 40 CFR 1065.514 (Table 2 regression limits, the whole-record
  time shift of 1065.514(c), and the point-omission table of 1065.514 Table 1), with the
  regression statistics of 1065.602 (SEE with n-2).

All statistics regress the feedback ``y`` on the reference ``x`` (Eq 5.2).
"""
from __future__ import annotations

import html
import math
from dataclasses import dataclass, field

import numpy as np

from .cycle import FTLB_RPM_PER_BHP, JOHN_DEERE_4276T, EngineSpec, positive_work_bhp_hr
from .statistics import (  # noqa: F401  (re-exported)
    RegressionResult,
    TTestResult,
    pooled_t_test,
    pooled_t_test_samples,
    regression,
    slope_contributions,
)

__all__ = [
    "RegressionResult",
    "regression",
    "ValidationItem",
    "ValidationReport",
    "RULE_SETS",
    "validate",
    "TTestResult",
    "pooled_t_test",
    "pooled_t_test_samples",
    "slope_contributions",
]


# --------------------------------------------------------------------------------------
# rules
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Limit:
    quantity: str          # "speed" | "torque" | "power"
    statistic: str         # "se" | "m" | "r2" | "b"
    low: float | None
    high: float | None
    unit: str
    basis: str = ""        # how the limit was derived


def _rules_1991(engine: EngineSpec, cold: bool, se_basis: str) -> list[_Limit]:
    """Table 5.1 (hot or cold)."""
    if se_basis == "printed":
        se_t, se_p = 28.0, 6.4
        bt = "Table 5.1 as printed"
        bp = "Table 5.1 as printed"
    elif se_basis == "engine":
        se_t = 0.13 * engine.max_map_torque_ftlb
        se_p = 0.08 * engine.max_power_bhp
        bt = f"13 % of map maximum torque {engine.max_map_torque_ftlb:g} ft-lb"
        bp = f"8 % of maximum power {engine.max_power_bhp:g} bhp"
    else:
        raise ValueError("se_basis must be 'printed' or 'engine'")
    return [
        _Limit("speed", "se", None, 100.0, "rpm", "Table 5.1"),
        _Limit("speed", "m", 0.97, 1.03, "", "Table 5.1"),
        _Limit("speed", "r2", 0.97, None, "", "Table 5.1"),
        _Limit("speed", "b", -50.0, 50.0, "rpm", "Table 5.1"),
        _Limit("torque", "se", None, se_t, "ft-lb", bt),
        _Limit("torque", "m", 0.77 if cold else 0.83, 1.03, "", "Table 5.1 " + ("cold" if cold else "hot")),
        _Limit("torque", "r2", 0.85 if cold else 0.88, None, "", "Table 5.1 " + ("cold" if cold else "hot")),
        _Limit("torque", "b", -15.0, 15.0, "ft-lb", "Table 5.1"),
        _Limit("power", "se", None, se_p, "bhp", bp),
        _Limit("power", "m", 0.87 if cold else 0.89, 1.03, "", "Table 5.1 " + ("cold" if cold else "hot")),
        _Limit("power", "r2", 0.91, None, "", "Table 5.1"),
        _Limit("power", "b", -5.0, 5.0, "bhp", "Table 5.1"),
    ]


def _rules_1065(engine: EngineSpec) -> list[_Limit]:
    """40 CFR 1065.514 Table 2 (engine-dynamometer transient duty cycles)."""
    n_max = engine.rated_rpm  # maximum test speed (100 % speed of the schedule)
    t_max = engine.max_map_torque_ftlb
    p_max = engine.max_map_power_bhp
    return [
        _Limit("speed", "se", None, 0.05 * n_max, "rpm", f"5 % of maximum test speed {n_max:g} rpm"),
        _Limit("speed", "m", 0.95, 1.03, "", "1065.514 Table 2"),
        _Limit("speed", "r2", 0.97, None, "", "1065.514 Table 2"),
        _Limit("speed", "b", -0.10 * engine.idle_rpm, 0.10 * engine.idle_rpm, "rpm",
               f"10 % of warm idle {engine.idle_rpm:g} rpm"),
        _Limit("torque", "se", None, 0.10 * t_max, "ft-lb", f"10 % of maximum mapped torque {t_max:g} ft-lb"),
        _Limit("torque", "m", 0.83, 1.03, "", "1065.514 Table 2"),
        _Limit("torque", "r2", 0.85, None, "", "1065.514 Table 2"),
        _Limit("torque", "b", -0.02 * t_max, 0.02 * t_max, "ft-lb", f"2 % of maximum mapped torque {t_max:g} ft-lb"),
        _Limit("power", "se", None, 0.10 * p_max, "bhp", f"10 % of maximum mapped power {p_max:.2f} bhp"),
        _Limit("power", "m", 0.83, 1.03, "", "1065.514 Table 2"),
        _Limit("power", "r2", 0.91, None, "", "1065.514 Table 2"),
        _Limit("power", "b", -0.02 * p_max, 0.02 * p_max, "bhp", f"2 % of maximum mapped power {p_max:.2f} bhp"),
    ]


RULE_SETS = ("1991-hot", "1991-cold", "1065")

_STAT_NAMES = {"se": "SE", "m": "m", "r2": "r²", "b": "b"}


@dataclass(frozen=True)
class ValidationItem:
    """One line of the validation report: a statistic, its limits and the verdict."""

    quantity: str
    statistic: str
    value: float
    low: float | None
    high: float | None
    unit: str
    passed: bool
    basis: str = ""

    @property
    def name(self) -> str:
        return f"{self.quantity} {_STAT_NAMES.get(self.statistic, self.statistic)}"

    def limit_text(self) -> str:
        """The item's limits as text (``"±0.03"``, ``"0.97 to 1.03"``, ``"≤ 100 rpm"``).

        Returns
        -------
        str
        """
        u = f" {self.unit}" if self.unit else ""
        if self.low is not None and self.high is not None:
            if self.low == -self.high:
                return f"±{self.high:.4g}{u}"
            return f"{self.low:.4g} to {self.high:.4g}{u}"
        if self.high is not None:
            return f"≤ {self.high:.4g}{u}"
        if self.low is not None:
            return f"≥ {self.low:.4g}{u}"
        return "–"

    def as_dict(self) -> dict:
        """Returns
        -------
        dict
            ``quantity``, ``statistic``, ``value``, ``low``, ``high``, ``unit``, ``passed``, ``basis``.
        """
        return {"quantity": self.quantity, "statistic": self.statistic, "value": self.value,
                "low": self.low, "high": self.high, "unit": self.unit, "passed": self.passed,
                "basis": self.basis}


def _check(value: float, low, high) -> bool:
    if not math.isfinite(value):
        return False
    if low is not None and value < low:
        return False
    if high is not None and value > high:
        return False
    return True


@dataclass(frozen=True)
class ValidationReport:
    """The outcome of validating one test against a rule set.

    ``items`` hold the twelve regression checks (speed/torque/power x SE, m, r², b) and, for the
    1991 rules, the cycle-work check.  ``valid`` is True only if every item passes.
    """

    rules: str
    items: tuple[ValidationItem, ...]
    regressions: dict
    work_bhp_hr: float
    reference_work_bhp_hr: float
    time_shift_s: float = 0.0
    omitted: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    @property
    def valid(self) -> bool:
        return all(i.passed for i in self.items)

    @property
    def verdict(self) -> str:
        return "VALID" if self.valid else "INVALID"

    @property
    def failed(self) -> list[ValidationItem]:
        return [i for i in self.items if not i.passed]

    @property
    def work_deviation(self) -> float:
        """(actual - reference)/reference work (NaN for a reference without positive work)."""
        if not self.reference_work_bhp_hr > 0:
            return float("nan")
        return self.work_bhp_hr / self.reference_work_bhp_hr - 1.0

    def item(self, quantity: str, statistic: str) -> ValidationItem:
        """One item of the report.

        Parameters
        ----------
        quantity : str
            ``"speed"``, ``"torque"`` or ``"power"`` (or ``"work"``).
        statistic : str
            ``"se"``, ``"m"``, ``"r2"`` or ``"b"``.

        Returns
        -------
        ValidationItem

        Raises
        ------
        KeyError
            If the report has no such item.
        """
        for i in self.items:
            if i.quantity == quantity and i.statistic == statistic:
                return i
        raise KeyError((quantity, statistic))

    def as_dict(self) -> dict:
        """The report, JSON-ready.

        Returns
        -------
        dict
            Rules, verdict, items, regressions, work, time shift, omitted points and notes.
        """
        return {
            "rules": self.rules,
            "verdict": self.verdict,
            "valid": self.valid,
            "items": [i.as_dict() for i in self.items],
            "regressions": {k: v.as_dict() for k, v in self.regressions.items()},
            "work_bhp_hr": self.work_bhp_hr,
            "reference_work_bhp_hr": self.reference_work_bhp_hr,
            "work_deviation": self.work_deviation,
            "time_shift_s": self.time_shift_s,
            "omitted": dict(self.omitted),
            "notes": list(self.notes),
        }

    def to_text(self) -> str:
        """The report as a text table: value, limit and result per item, the work check, the verdict.

        Returns
        -------
        str
        """
        lines = [f"EPA transient-cycle validation ({self.rules})"]
        if self.time_shift_s:
            lines.append(f"feedback shifted by {self.time_shift_s:+.2f} s")
        lines.append(f"{'item':<16}{'value':>12}  {'limit':<22}result")
        for i in self.items:
            val = f"{i.value:.4f}" if abs(i.value) < 10 else f"{i.value:.2f}"
            lines.append(f"{i.name:<16}{val:>12}  {i.limit_text():<22}{'pass' if i.passed else 'FAIL'}")
        lines.append(f"work: {self.work_bhp_hr:.3f} bhp-hr against reference {self.reference_work_bhp_hr:.3f} "
                     f"({100 * self.work_deviation:+.1f} %)")
        for note in self.notes:
            lines.append(f"note: {note}")
        lines.append(f"verdict: {self.verdict}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_text()

    def _repr_html_(self) -> str:
        rows = []
        for i in self.items:
            color = "#1a7f37" if i.passed else "#cf222e"
            rows.append(
                f"<tr><td>{html.escape(i.name)}</td><td style='text-align:right'>{i.value:.4g}</td>"
                f"<td>{html.escape(i.limit_text())}</td>"
                f"<td style='color:{color};font-weight:bold'>{'pass' if i.passed else 'FAIL'}</td></tr>")
        verdict_color = "#1a7f37" if self.valid else "#cf222e"
        shift = f" (feedback shifted {self.time_shift_s:+.2f} s)" if self.time_shift_s else ""
        return (
            f"<div><b>EPA validation, rules {html.escape(self.rules)}{shift}</b>"
            "<table class='table'><thead><tr><th>item</th><th>value</th><th>limit</th><th>result</th></tr></thead>"
            f"<tbody>{''.join(rows)}</tbody></table>"
            f"<p>work {self.work_bhp_hr:.3f} bhp-hr vs reference {self.reference_work_bhp_hr:.3f} bhp-hr "
            f"({100 * self.work_deviation:+.1f} %). Verdict: "
            f"<b style='color:{verdict_color}'>{self.verdict}</b></p></div>")


def _arrays(obj, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    try:
        t = np.asarray(obj.time_s, dtype=float)
        n = np.asarray(obj.speed_rpm, dtype=float)
        q = np.asarray(obj.torque_ftlb, dtype=float)
    except AttributeError as exc:
        raise TypeError(f"{name} needs time_s, speed_rpm and torque_ftlb arrays ({exc})") from None
    if not (t.shape == n.shape == q.shape):
        raise ValueError(f"{name}: time_s, speed_rpm and torque_ftlb differ in length")
    return t, n, q


def _shift(t: np.ndarray, y: np.ndarray, shift_s: float) -> np.ndarray:
    """Feedback advanced by ``shift_s`` seconds (y(t + shift)), linear interpolation, held at the ends."""
    if shift_s == 0.0:
        return y
    return np.interp(t + shift_s, t, y)


def _omission_masks_1065(ref_n, ref_t, fb_n, fb_t, demand, idle_rpm, t_max):
    """40 CFR 1065.514 Table 1: points that may be omitted from the regressions.

    Returns boolean masks (omit_speed, omit_torque, omit_power).  Rules that need the operator
    demand (minimum / maximum) apply only when ``demand`` is given.
    """
    n = ref_n.size
    om_s = np.zeros(n, bool)
    om_t = np.zeros(n, bool)
    om_p = np.zeros(n, bool)
    # closed-rack motoring (negative torque reference) is at minimum operator demand by definition
    mot = ref_t < 0
    om_t |= mot
    om_p |= mot
    if demand is not None:
        demand = np.asarray(demand, dtype=float)
        dmin = demand <= np.nanmin(demand)
        dmax = demand >= np.nanmax(demand)
        tol = 0.02 * t_max
        # minimum demand at idle reference with torque within ±2 % of T_max: omit speed and power
        idle = dmin & (np.abs(ref_n - idle_rpm) < 1e-9) & (ref_t == 0) & (np.abs(fb_t - ref_t) < tol)
        om_s |= idle
        om_p |= idle
        # minimum demand, feedback above reference: omit power and torque or speed,
        # but not when both are well above
        above_both = (fb_n > 1.02 * ref_n) & (fb_t > ref_t + tol)
        sel = dmin & ~above_both & ~mot
        om_t |= sel & (fb_t > ref_t)
        om_s |= sel & (fb_n > ref_n)
        om_p |= sel & ((fb_t > ref_t) | (fb_n > ref_n))
        # maximum demand, feedback below reference
        below_both = (fb_n < 0.98 * ref_n) & (fb_t < ref_t - tol)
        sel = dmax & ~below_both
        om_t |= sel & (fb_t < ref_t)
        om_s |= sel & (fb_n < ref_n)
        om_p |= sel & ((fb_t < ref_t) | (fb_n < ref_n))
    return om_s, om_t, om_p


def validate(reference, measured, rules: str = "1991-hot", *, engine: EngineSpec | None = None,
             se_basis: str = "printed", operator_demand=None, time_shift_s: float | str | None = None,
             max_shift_s: float = 1.0) -> ValidationReport:
    """Validate a test: regressions of feedback on reference and the cycle-work criterion.

    Parameters
    ----------
    reference
        Any object with ``time_s``, ``speed_rpm`` and ``torque_ftlb`` arrays (a
        :class:`tuken.cycle.ReferenceCycle`); torque is *engine* torque.
    measured
        The same fields for the feedback (a run's measured trace); same length as ``reference``.
    rules
        ``"1991-hot"``, ``"1991-cold"`` (Table 5.1) or ``"1065"`` (40 CFR 1065.514).
    engine
        Engine whose maxima set the engine-dependent limits; default ``reference.engine`` or
        the John Deere engine.
    se_basis
        1991 rules only: ``"printed"`` uses Table 5.1's 28.0 ft-lb and 6.4 bhp; ``"engine"``
        derives them as 13 % of the map maximum torque (215 ft-lb for the John Deere map:
        27.95 ft-lb) and 8 % of the engine's maximum power (78 bhp in Table 3.1: 6.24 bhp).
        The printed 6.4 bhp would need an 80 bhp engine, a discrepancy recorded in the errata.
    operator_demand
        1065 rules: the operator-demand (throttle) signal; enables the min/max-demand rows of the
        point-omission table (1065.514 Table 1).  Motoring records are omitted from the torque and
        power regressions in any case.
    time_shift_s
        1065 rules: a single shift applied to the whole feedback record (1065.514(c) allows one
        shift of all feedback relative to the reference).  ``"auto"`` searches shifts in steps of
        0.1 s within ``±max_shift_s`` and keeps the one with the highest torque r²; ``None``
        means no shift.  The 1991 rules never shift.

    The 1991 rules use all n points and Eq 5.4's n-1 divisor; the 1065 rules use SEE with n-2
    (1065.602(j)) and the omissions above.  Brake power is T*N/5252 for both reference and
    feedback.  Work is the positive work of each trace (bhp-hr); the 1991 rules require the
    actual work within +5 % / -15 % of the reference work; under 1065 it is reported only.

    Returns
    -------
    ValidationReport

    Raises
    ------
    ValueError
        For an unknown rule set, unequal lengths, a measured time axis that does not match the
        reference, a reversed or non-finite reference.
    """
    if rules not in RULE_SETS:
        raise ValueError(f"unknown rule set {rules!r}; choose one of {RULE_SETS}")
    t_ref, n_ref, q_ref = _arrays(reference, "reference")
    t_fb, n_fb, q_fb = _arrays(measured, "measured")
    if t_ref.size != t_fb.size:
        raise ValueError(f"reference has {t_ref.size} records, measured has {t_fb.size}")
    if t_ref.ndim != 1:
        raise ValueError(f"reference: one-dimensional arrays needed, got shape {t_ref.shape}")
    for name, v in (("time_s", t_ref), ("speed_rpm", n_ref), ("torque_ftlb", q_ref), ("measured time_s", t_fb)):
        if not np.all(np.isfinite(v)):
            i = int(np.flatnonzero(~np.isfinite(v))[0])
            raise ValueError(f"reference {name} has a NaN or infinite value at record {i}"
                             if name != "measured time_s" else f"measured time_s is not finite at record {i}")
    if t_ref.size >= 2 and not np.all(np.diff(t_ref) > 0):
        i = int(np.flatnonzero(np.diff(t_ref) <= 0)[0]) + 1
        raise ValueError(f"reference time_s must increase (record {i}: {t_ref[i]:g} s after {t_ref[i - 1]:g} s)")
    off = np.abs(t_fb - t_ref)
    if np.any(off > 1e-6):
        i = int(np.argmax(off > 1e-6))
        raise ValueError(f"measured time_s differs from the reference (record {i}: {t_fb[i]:g} s against "
                         f"{t_ref[i]:g} s); feedback must be paired with the reference record by record")
    bad = ~(np.isfinite(n_fb) & np.isfinite(q_fb))
    if engine is None:
        engine = getattr(reference, "engine", None) or JOHN_DEERE_4276T
    notes: list[str] = []
    if bad.any():
        # an invalid measurement cannot be part of a valid test; report it, don't crash
        notes.append(f"{int(bad.sum())} measured records are NaN or infinite")
        items = tuple(ValidationItem(q, s, float("nan"), None, None, "", False, "measurement missing")
                      for q in ("speed", "torque", "power") for s in ("se", "m", "r2", "b"))
        return ValidationReport(rules, items, {}, float("nan"),
                                positive_work_bhp_hr(t_ref, n_ref, q_ref), 0.0, {}, tuple(notes))

    shift = 0.0
    omitted: dict[str, int] = {}
    if rules.startswith("1991"):
        limits = _rules_1991(engine, rules.endswith("cold"), se_basis)
        dof = "n-1"
        masks = {k: np.ones(t_ref.size, bool) for k in ("speed", "torque", "power")}
    else:
        limits = _rules_1065(engine)
        dof = "n-2"
        if time_shift_s == "auto":
            best = (-np.inf, 0.0)
            for s in np.round(np.arange(-max_shift_s, max_shift_s + 1e-9, 0.1), 10):
                r2 = regression(q_ref, _shift(t_fb, q_fb, s)).r2
                if r2 > best[0] + 1e-12:
                    best = (r2, float(s))
            shift = best[1]
        elif time_shift_s is not None:
            shift = float(time_shift_s)
            if abs(shift) > max_shift_s:
                raise ValueError(f"time shift {shift} s exceeds ±{max_shift_s} s")
        n_fb = _shift(t_fb, n_fb, shift)
        q_fb = _shift(t_fb, q_fb, shift)
        om_s, om_t, om_p = _omission_masks_1065(n_ref, q_ref, n_fb, q_fb, operator_demand,
                                               engine.idle_rpm, engine.max_map_torque_ftlb)
        masks = {"speed": ~om_s, "torque": ~om_t, "power": ~om_p}
        omitted = {k: int((~v).sum()) for k, v in masks.items()}

    p_ref = n_ref * q_ref / FTLB_RPM_PER_BHP
    p_fb = n_fb * q_fb / FTLB_RPM_PER_BHP
    pairs = {"speed": (n_ref, n_fb), "torque": (q_ref, q_fb), "power": (p_ref, p_fb)}
    regs = {k: regression(x[masks[k]], y[masks[k]], se_dof=dof) for k, (x, y) in pairs.items()}

    items = []
    for lim in limits:
        value = getattr(regs[lim.quantity], lim.statistic)
        items.append(ValidationItem(lim.quantity, lim.statistic, float(value), lim.low, lim.high,
                                    lim.unit, _check(float(value), lim.low, lim.high), lim.basis))
    work_ref = positive_work_bhp_hr(t_ref, n_ref, q_ref)
    work = positive_work_bhp_hr(t_ref, n_fb, q_fb)
    dev = work / work_ref - 1.0 if work_ref > 0 else float("nan")
    if not work_ref > 0:
        notes.append("the reference has no positive work (all motoring or idle): no work check")
    if rules.startswith("1991"):
        items.append(ValidationItem("work", "deviation", dev, -0.15, 0.05, "", _check(dev, -0.15, 0.05),
                                    "Section 5.1: +5 % / -15 % of reference work"))
    return ValidationReport(rules, tuple(items), regs, work, work_ref, shift, omitted, tuple(notes))
