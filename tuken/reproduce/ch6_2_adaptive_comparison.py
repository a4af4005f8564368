"""Sections 6.3-6.6 and Appendix B: the adaptive regulator, the fixed controller, the t-tests
of Section 6.4/6.5, the 6.5 rad/s prefilter experiment and the per-test tables B.1-B.6.

Everything simulated comes from the cached 10-seed campaigns of the shipped results cache
(``tuken.run.load_campaign_results``: seeds 0-9 of the default :class:`~tuken.hardware.SimulatedTestCell`,
the physical cell), run with the listing's configuration
(:data:`tuken.reproduce.ch6_1_runs.SCORED_CONFIG`; the adaptive regulator has ENGINE's one
configuration; the fixed controller is ENGINE's safe controller with the listing's constants,
the stand-in for Tuken et al. [1]); the identified cell's value is given beside each row in its
reason.  Nothing here runs a cycle.  Printed values come from :mod:`tuken.reference`.

Scoring rules (one rule for every mean in this module):

* a **mean** of a regression item or model coefficient, and a **spread** (standard deviation
  over the tests), follow the scorecard's ``campaign`` rule (:data:`tuken.scorecard.RULES`):
  Welch test and effect size for a mean, F test for a spread, with the printed number of tests
  (10; 24 for Table 6.13, Tuken et al. [1]);
* a **count of valid tests** within one test (the ``cell`` rule: consistent within two);
* a **t-test outcome** (significant or not at 10 %, Eqs 6.21-6.22 on the simulated samples)
  is reproduced only when it is the printed outcome.

Per-test rows (B.1-B.6) of a simulator are not reproductions of particular 1991 measurements:
:func:`per_test_models` and :func:`per_test_items` show them beside the printed rows, not
scored.  Runs that stopped early have no regression items (NaN); statistics use the
completed runs (for the adaptive campaign 9 of 10), while Table 6.12 averaged all ten 1991
tests, valid or not.  The adaptive campaign runs under Table 6.12's conditions (Section 5.6): the
cell loses actuator commands below 5 counts and the regulator holds them
(:data:`ADAPTIVE`); :data:`ADAPTIVE_NO_LOSS` is the same regulator on a clean serial line.

Related evidence lives elsewhere and is referenced, not repeated: the printed t-test outcomes
against the printed tables (``tuken.reproduce.errata.evidence_t_tests``), Eqs 6.23-6.24 against
the cell identified with the 6.5 rad/s prefilter (``tuken.reproduce.ch3_system_modelling.calibration_prefilter_65``).

A campaign statistic says over how many completed runs it is taken; one over fewer than ten
completed runs is never *reproduced* (:func:`tuken.reproduce.ch6_1_runs.campaign_row_rule`).

What the rows show is computed, and stated in each row's reason: how often the adaptive
regulator's estimate is reset to Eq 4.35 (:func:`adaptive_resets`), the simulator's test-to-test
scatter against the 1991 scatter (the spread rows), and what the 6.5 rad/s prefilter does to the
fixed controller and the one-shot self-tuner (:func:`section_6_6`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import reference
from ..comparison import RULES, Comparison, ComparisonTable, campaign_mean, campaign_sd
from ..epa import pooled_t_test_samples
from .ch6_1_runs import SCORED_CONFIG, campaign_row_rule, too_few_runs
from .ch6_2_cells import (  # noqa: F401  (the campaigns' names, and Chapter 6 on both cells, re-exported)
    _Q,
    _S,
    ADAPTIVE,
    ADAPTIVE_NO_LOSS,
    CAMPAIGNS,
    CELLS,
    MEAN_SDS,
    SUMMARY_CAMPAIGNS,
    SideBySide,
    SideBySideRow,
    _cache,
    adaptive_report,
    adaptive_share,
    campaign_verdicts,
    cells_side_by_side,
    result_summary,
)

__all__ = ["TABLES", "SCORECARD", "CAMPAIGNS", "ADAPTIVE", "ADAPTIVE_NO_LOSS", "campaign_values", "campaign_valid", "adaptive_resets",
           "table_6_12", "table_6_13", "ttests", "ttest_rows", "section_6_6", "table_b_1_b_2",
           "table_b_3_b_6", "PerTestTable", "per_test_models", "per_test_items", "simulated_models",
           "cells_side_by_side", "SideBySide", "SideBySideRow", "adaptive_share", "adaptive_report", "CELLS",
           "SUMMARY_CAMPAIGNS", "campaign_verdicts", "result_summary"]

_UNIT = {("speed", "SE"): "rpm", ("torque", "SE"): "ft-lb", ("bhp", "SE"): "BHP",
         ("speed", "b"): "rpm", ("torque", "b"): "ft-lb", ("bhp", "b"): "BHP"}
ALPHA = 0.10


def campaign_values(name: str, quantity: str, statistic: str, cell: str = "physical") -> np.ndarray:
    """Per-seed values of one regression item of a cached campaign (NaN for a run that stopped).

    ``quantity`` in speed/torque/power (``bhp`` accepted), ``statistic`` in se/m/r2/b (``SE`` accepted);
    ``cell``: the physical (scored) or the identified cell."""
    q = _Q.get(quantity, quantity)
    s = _S.get(statistic, statistic)
    key = f"{q}_{s}"
    runs = _cache(name, cell)["runs"]
    if key not in runs[0]["regression"]:
        raise ValueError(f"unknown regression item {quantity!r}/{statistic!r}")
    return np.array([np.nan if r["regression"][key] is None else r["regression"][key] for r in runs], float)


def campaign_valid(name: str, cell: str = "physical") -> tuple[int, int, int]:
    """(valid, completed, n) of a cached campaign on ``cell``."""
    runs = _cache(name, cell)["runs"]
    return (sum(bool(r["valid"]) for r in runs), sum(bool(r["completed"]) for r in runs), len(runs))


def adaptive_resets(name: str = ADAPTIVE) -> dict:
    """Estimator updates and resets to Eq 4.35 over a cached adaptive campaign (finding A1)."""
    runs = _cache(name)["runs"]
    upd = sum(r["strategy_info"].get("n_updates", 0) for r in runs)
    res = sum(r["strategy_info"].get("n_resets", 0) for r in runs)
    fb = sum(r["n_fallbacks"] for r in runs)
    return {"updates": upd, "resets": res, "reset_fraction": res / upd if upd else math.nan,
            "fallback_periods": fb}


def _fin(v):
    v = np.asarray(v, float)
    return v[np.isfinite(v)]


def _beside(values_other, what: str = "mean") -> str:
    if values_other is None:
        return ""
    v = _fin(values_other)
    n = np.asarray(values_other).size
    if what == "mean":
        val = f"{v.mean():.4g}" if v.size else "-"
    else:
        val = f"{v.std(ddof=1):.4g}" if v.size > 1 else "-"
    return f"identified cell: {val} over {v.size} completed runs of {n}"


def _mean_row(source, label, printed_mean, printed_sd, values, unit, reason, n_printed: int = 10, other=None):
    """A printed mean (and its sd) against a campaign: the ``campaign`` rule of the scorecard, with
    the runs it is taken over and the other cell's value beside it (:func:`campaign_row_rule`)."""
    v = _fin(values)
    if v.size < 2:
        return too_few_runs(source, label, printed_mean, float(v.mean()) if v.size else None, int(v.size),
                            int(np.asarray(values).size), unit, reason, _beside(other))
    row = campaign_mean(source, label, float(printed_mean), float(printed_sd),
                        float(v.mean()) if v.size else None, float(v.std(ddof=1)) if v.size > 1 else math.nan,
                        int(v.size), n_printed=n_printed, unit=unit, reason=reason)
    return campaign_row_rule(row, int(v.size), int(np.asarray(values).size), _beside(other))


def _spread_row(source, label, printed_sd, values, unit, reason, n_printed: int = 10, other=None):
    v = _fin(values)
    if v.size < 2:
        return too_few_runs(source, label, printed_sd, None, int(v.size), int(np.asarray(values).size), unit,
                            reason, _beside(other, "sd"))
    row = campaign_sd(source, label, float(printed_sd), float(v.std(ddof=1)) if v.size > 1 else None, int(v.size),
                      n_printed=n_printed, unit=unit, reason=reason)
    return campaign_row_rule(row, int(v.size), int(np.asarray(values).size), _beside(other, "sd"))


def _other_values(name: str, quantity: str, statistic: str):
    """The identified cell's per-seed values of one item, or None when it is not cached."""
    try:
        return campaign_values(name, quantity, statistic, cell="identified")
    except FileNotFoundError:
        return None


def _count_row(source, label, printed, computed, reason):
    return Comparison(source, label, float(printed), float(computed), 1.0, unit="tests", reason=reason)


def _regression_table(table: str, campaign: str, title: str, reason: str, extra=(), n_printed: int = 10
                      ) -> ComparisonTable:
    rows = list(extra)
    for d in reference.load(table).as_dicts():
        v = campaign_values(campaign, d["variable"], d["statistic"])
        rows.append(_mean_row(f"Table {table}", f"{d['variable']} {d['statistic']} mean", d["mean"], d["sd"], v,
                              _UNIT.get((d["variable"], d["statistic"]), ""), reason, n_printed=n_printed,
                              other=_other_values(campaign, d["variable"], d["statistic"])))
    return ComparisonTable(title, tuple(rows),
                           note=f"simulated: cached campaign '{campaign}' on the physical cell, seeds 0-9, completed "
                                "runs (fewer than ten: at most consistent); " + RULES["campaign"])


def table_6_12() -> ComparisonTable:
    """Table 6.12 (adaptive regulator, mean of 10 tests) and the valid count (printed 6 of 10)."""
    nv, nc, n = campaign_valid(ADAPTIVE)
    nv0, _, n0 = campaign_valid(ADAPTIVE_NO_LOSS)
    r = adaptive_resets()
    try:
        iv, _, i_n = campaign_valid(ADAPTIVE, "identified")
        beside = f"; identified cell: {iv}/{i_n} valid"
    except FileNotFoundError:
        beside = ""
    count = _count_row("Section 6.3", "valid tests of 10 (adaptive regulator)", reference.claim("adaptive_valid_tests"),
                       nv, f"{nv}/{n} valid on the physical cell, {n - nc} stopped early; the estimate resets to "
                           f"Eq 4.35 in {100 * r['reset_fraction']:.0f} % of updates; with Section 5.6's "
                           f"serial-line losses, as in 1991 (without them: {nv0}/{n0} valid)" + beside)
    return _regression_table("6.12", ADAPTIVE, "Table 6.12: adaptive regulator, physical cell vs printed",
                             "ENGINE's configuration, mean of the completed runs", extra=(count,))


def table_6_13() -> ComparisonTable:
    """Table 6.13 (constant-parameter controller; printed: 24 tests of Tuken et al. [1]) vs the fixed controller."""
    nv, _, n = campaign_valid("fixed")
    try:
        iv, _, i_n = campaign_valid("fixed", "identified")
        beside = f"; identified cell: {iv}/{i_n} valid"
    except FileNotFoundError:
        beside = ""
    count = Comparison("Section 6.5", "fraction of valid tests (non-adaptive controller)", 1.0, nv / n, 0.1,
                       reason="Tuken et al. report 24 tests, all used; the stand-in, PROGRAM ENGINE's safe controller "
                              f"with the listing's constants, is valid in {nv}/{n} on the physical cell" + beside)
    return _regression_table("6.13", "fixed", "Table 6.13: non-adaptive controller, physical cell vs printed",
                             "printed: 24 tests of Tuken et al. [1] with their own (unprinted) controller; "
                             "simulated: ENGINE's safe controller as the stand-in, 10 seeds", extra=(count,),
                             n_printed=24)


#: the three comparisons of Section 6.4-6.5: (key, campaign a, campaign b, printed section or None)
COMPARISONS = (("gain-scheduling vs one-shot", "gain-scheduling", "one-shot", "6.4.1"),
               ("adaptive vs gain-scheduling", ADAPTIVE, "gain-scheduling", None),
               ("gain-scheduling vs fixed", "gain-scheduling", "fixed", "6.5"))


@dataclass(frozen=True)
class TTestRow:
    """Eqs 6.21-6.22 on two simulated campaigns for one item, with the printed outcome."""
    comparison: str
    variable: str
    statistic: str
    mean_a: float
    mean_b: float
    t: float
    t_crit: float
    p_value: float
    significant: bool
    closer: str                 # "a", "b" or "" (which campaign is closer to the ideal, if significant)
    printed_significant: bool | None
    #: False when a campaign has fewer than two completed runs (no test: the row is not reproduced)
    computable: bool = True


def ttest_rows() -> list[TTestRow]:
    """Every item of the three comparisons (12 items each) on the simulated campaigns."""
    printed = {}
    for d in reference.load("ttest6.4-6.5").as_dicts():
        printed[(d["section"], d["variable"], d["statistic"])] = bool(d["significant"])
    out = []
    for key, a, b, sec in COMPARISONS:
        for var in ("speed", "torque", "bhp"):
            for st in ("SE", "m", "r2", "b"):
                va, vb = _fin(campaign_values(a, var, st)), _fin(campaign_values(b, var, st))
                if va.size < 2 or vb.size < 2:        # too few completed runs for Eqs 6.21-6.22
                    out.append(TTestRow(key, var, st, float(va.mean()) if va.size else math.nan,
                                        float(vb.mean()) if vb.size else math.nan, math.nan, math.nan, math.nan,
                                        False, "", printed.get((sec, var, st)) if sec else None, False))
                    continue
                tt = pooled_t_test_samples(va, vb)
                sig = bool(tt.significant(ALPHA))
                ideal = 1.0 if st in ("m", "r2") else 0.0
                closer = "" if not sig else ("a" if abs(va.mean() - ideal) < abs(vb.mean() - ideal) else "b")
                out.append(TTestRow(key, var, st, float(va.mean()), float(vb.mean()), float(tt.t),
                                    tt.critical_t(ALPHA), float(tt.p_value), sig, closer,
                                    printed.get((sec, var, st)) if sec else None))
    return out


def ttests() -> ComparisonTable:
    """Sections 6.4.1, 6.4.2 and 6.5 recomputed with Eqs 6.21-6.22 on the simulated campaigns.

    6.4.1 and 6.5: one row per item, printed outcome (1 significant / 0 not) vs computed.
    6.4.2 prints no t-tests; its claim (and Section 7.1's) is that the adaptive regulator was
    not better than gain scheduling: scored as the number of items in which the adaptive
    campaign is significantly closer to the ideal (printed claim: 0).
    """
    rows = []
    allrows = ttest_rows()
    for r in allrows:
        if r.printed_significant is None:
            continue
        sec = "Section 6.4.1" if r.comparison.startswith("gain-scheduling vs one") else "Section 6.5"
        if not r.computable:
            rows.append(Comparison(sec, f"{r.comparison}: {r.variable} {r.statistic} significant at 10 %",
                                   float(r.printed_significant), None, 0.0, categorical=True,
                                   reason="a campaign has fewer than two completed runs: no t-test",
                                   fixed_status="not reproduced"))
            continue
        rows.append(Comparison(sec, f"{r.comparison}: {r.variable} {r.statistic} significant at 10 %",
                               float(r.printed_significant), float(r.significant), 0.0, categorical=True,
                               reason=f"t = {r.t:.3g} (t_crit {r.t_crit:.3f}) on the simulated campaigns"
                                      + ("" if r.comparison.endswith("one-shot") else
                                         "; printed b group is 24 tests of Tuken et al., simulated b is the "
                                         "fixed controller")))
    adv = [r for r in allrows if r.comparison == "adaptive vs gain-scheduling"]
    better = sum(1 for r in adv if r.closer == "a")
    rows.append(Comparison("Section 6.4.2", "items where the adaptive regulator is significantly closer to ideal "
                           "than gain scheduling", 0.0, float(better), 0.0, unit="items",
                           reason="Sec 6.4.2 / 7.1: 'not better than' gain scheduling; "
                                  f"{better} of 12 items favour the adaptive regulator on the cell"))
    return ComparisonTable("Sections 6.4-6.5: Student's t (Eqs 6.21-6.22) on the simulated campaigns", tuple(rows),
                           note="two-sided, 10 %; simulated samples: completed runs of seeds 0-9. "
                                "The printed outcomes against the printed tables: errata evidence_t_tests")


def section_6_6() -> ComparisonTable:
    """Section 6.6: 6.5 rad/s prefilter, fixed controller (designed for 1.45 rad/s) vs one-shot self-tuner."""
    def beside(name):
        try:
            v, c, n = campaign_valid(name, "identified")
        except FileNotFoundError:
            return ""
        return f"; identified cell: {v}/{n} valid, {n - c} stopped"

    def why(name):
        runs = _cache(name)["runs"]
        first = next((r["reasons"][0] for r in runs if r["reasons"]), "")
        return f"; first reason: {first}" if first else ""

    fv, fc, fn = campaign_valid("fixed_prefilter6.5")
    ov, oc, on = campaign_valid("one-shot_prefilter6.5")
    rows = [
        Comparison("Section 6.6", "fixed controller, 6.5 rad/s prefilter: fraction of runs unstable", 1.0,
                   (fn - fc) / fn, 0.1, reason=f"{fn - fc}/{fn} runs stopped on the physical cell (ENGINE's safe "
                   "controller, designed for 1.45 rad/s)" + beside("fixed_prefilter6.5")),
        Comparison("Section 6.6", "fixed controller, 6.5 rad/s prefilter: fraction of valid tests", 0.0, fv / fn, 0.0,
                   reason=f"{fv}/{fn} valid" + why("fixed_prefilter6.5")),
        Comparison("Section 6.6", "one-shot self-tuner, 6.5 rad/s prefilter: fraction of valid tests", 1.0, ov / on,
                   0.1, reason=f"{ov}/{on} valid on the physical cell ({SCORED_CONFIG} configuration)"
                   + why("one-shot_prefilter6.5") + beside("one-shot_prefilter6.5")),
    ]
    return ComparisonTable("Section 6.6: the 6.5 rad/s prefilter on the physical cell", tuple(rows),
                           note="printed: one test each; simulated: 10 seeds each (cached campaigns)")


# ----------------------------------------------------------------------------- Appendix B
def simulated_models(system: str = "throttle") -> list[dict]:
    """The one-shot preparations' identified models per seed (cached one-shot campaign).

    ``system``: ``"throttle"`` (B.1, throttle-load torque) or ``"speed"`` (B.2).  Each dict:
    seed, model, delay_s, num, den (descending powers of s), a1, a2, gain, damping, wn.
    """
    if system not in ("throttle", "speed"):
        raise ValueError("system must be 'throttle' or 'speed'")
    out = []
    for r in _cache("one-shot")["runs"]:
        des = r["strategy_info"].get("design")
        if des is None:                      # the preparation failed: no model
            continue
        m = des[f"{system}_model"]
        den, num = m["den"], m["num"]
        second = len(den) == 3
        a1, a2 = (den[1], den[2]) if second else (math.nan, math.nan)
        out.append({"seed": r["seed"], "model": m["model"], "delay_s": m["delay_s"], "num": list(num),
                    "den": list(den), "a1": a1, "a2": a2, "gain": num[-1] / den[-1],
                    "damping": a1 / (2 * math.sqrt(a2)) if second and a2 > 0 else math.nan,
                    "wn": math.sqrt(a2) if second and a2 > 0 else math.nan})
    return out


def _printed_models(table: str) -> list[dict]:
    rows = []
    for d in reference.load(table).as_dicts():
        if d["n"] != 2:
            continue
        a1, a2 = d["a_1"], d["a_2"]
        b = d["b_2"] if d["b_2"] is not None else d["b_1"]
        rows.append({"delay_s": d["T_f"], "a1": a1, "a2": a2, "gain": b / a2,
                     "damping": a1 / (2 * math.sqrt(a2)), "wn": math.sqrt(a2)})
    return rows


def table_b_1_b_2() -> ComparisonTable:
    """Tables B.1-B.2: mean of the ten identified models (second-order rows) vs the cell's ten one-shot models."""
    rows = []
    for table, system, name in (("B.1", "throttle", "throttle-torque"), ("B.2", "speed", "speed-torque")):
        pr = _printed_models(table)
        # the printed rows are the second-order selections: compare with the cell's second-order ones
        sim = [r for r in simulated_models(system) if len(r["den"]) == 3]
        for key, label, unit in (("delay_s", "delay", "s"), ("a1", "a1", "1/s"), ("a2", "a2", "1/s²"),
                                 ("gain", "static gain", "ft-lb/step" if system == "throttle" else "ft-lb/rpm"),
                                 ("damping", "damping ratio", ""), ("wn", "natural frequency", "rad/s")):
            p = np.array([r[key] for r in pr])
            rows.append(_mean_row(f"Table {table}", f"{name} {label}: mean over the tests", float(p.mean()),
                                  float(p.std(ddof=1)), [r[key] for r in sim], unit,
                                  f"printed: the {len(p)} second-order rows; simulated: the {len(sim)} second-order "
                                  "models (2 or 3) the one-shot preparations selected",
                                  n_printed=len(p)))
    return ComparisonTable("Tables B.1-B.2: identified models of the ten one-shot tests (means)", tuple(rows),
                           note="printed mean and sd computed from the printed rows; " + RULES["campaign"])


_B_STAT = {"B.3": "m", "B.4": "SE", "B.5": "r2", "B.6": "b"}
_B_STRATEGY = {"one_shot": "one-shot", "gain_scheduling": "gain-scheduling", "fully_adaptive": ADAPTIVE}


def table_b_3_b_6() -> ComparisonTable:
    """Tables B.3-B.6: mean and spread of each printed column vs the cached campaign of that strategy."""
    rows = []
    for table, st in _B_STAT.items():
        t = reference.load(table)
        for col in t.column_names:
            var, strat = col.split("_", 1)
            camp = _B_STRATEGY[strat]
            label = camp.split("_", 1)[0]          # the strategy, without the cache variant
            p = np.array(t.column(col), float)
            v = campaign_values(camp, var, st)
            o = _other_values(camp, var, st)
            unit = _UNIT.get((var, st), "")
            rows.append(_mean_row(f"Table {table}", f"{label} {var} {st}: mean", float(p.mean()),
                                  float(p.std(ddof=1)), v, unit,
                                  f"mean of the printed column vs the cached campaign '{camp}'", n_printed=len(p),
                                  other=o))
            rows.append(_spread_row(f"Table {table}", f"{label} {var} {st}: sd over the tests", float(p.std(ddof=1)),
                                    v, unit, "the simulator's test-to-test scatter", n_printed=len(p), other=o))
    return ComparisonTable("Tables B.3-B.6: regression items of the three adaptive strategies (means, spreads)",
                           tuple(rows), note=RULES["campaign"])


@dataclass(frozen=True)
class PerTestTable:
    """Printed per-test rows beside the simulated per-seed rows: shown, not scored."""
    title: str
    columns: tuple
    printed: tuple      # rows of floats/None
    simulated: tuple    # rows of floats
    note: str = "per-test values of a simulator are not reproductions of the 1991 measurements: shown, not scored"

    def to_text(self, digits: int = 4) -> str:
        def f(x):
            return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}g}"
        w = max(10, *(len(c) for c in self.columns)) + 1
        head = f"{'test':<5}" + "".join(f"{c:>{w}}" for c in self.columns)
        lines = [self.title, head]
        for k in range(max(len(self.printed), len(self.simulated))):
            if k < len(self.printed):
                lines.append(f"{k + 1:<5}" + "".join(f"{f(x):>{w}}" for x in self.printed[k]) + "  printed")
            if k < len(self.simulated):
                lines.append(f"{'':<5}" + "".join(f"{f(x):>{w}}" for x in self.simulated[k]) + f"  seed {k}")
        return "\n".join(lines + [f"({self.note})"])

    def __str__(self):
        return self.to_text()

    def _repr_html_(self) -> str:
        import html
        return f"<pre>{html.escape(self.to_text())}</pre>"


def per_test_models(table: str = "B.1") -> PerTestTable:
    """Table B.1 or B.2 per test beside the cell's model-2 identification per seed (not scored)."""
    if table not in ("B.1", "B.2"):
        raise ValueError("table must be 'B.1' or 'B.2'")
    t = reference.load(table)
    cols = ("case", "delay s", "a1", "a2", "a3", "b1", "b2", "gain")
    pr = []
    for d in t.as_dicts():
        b = [x for x in (d["b_1"], d["b_2"], d["b_3"]) if x is not None]
        a_last = d["a_3"] if d["a_3"] is not None else d["a_2"]
        pr.append((float(d["case"]), d["T_f"], d["a_1"], d["a_2"], d["a_3"], d["b_1"], d["b_2"], b[-1] / a_last))
    sim = []
    for m in simulated_models("throttle" if table == "B.1" else "speed"):
        num, den = m["num"], list(m["den"][1:]) + [None] * 3
        b1, b2 = (None, num[0]) if len(num) == 1 else (num[-2], num[-1])
        sim.append((float(m["model"]), m["delay_s"], den[0], den[1], den[2], b1 if b1 is not None else b2,
                    None if b1 is None else b2, m["gain"]))
    return PerTestTable(t.title, cols, tuple(pr), tuple(sim))


def per_test_items(table: str = "B.3") -> PerTestTable:
    """Table B.3-B.6 per test beside the cached campaigns per seed (not scored)."""
    if table not in _B_STAT:
        raise ValueError(f"table must be one of {list(_B_STAT)}")
    t = reference.load(table)
    cols = tuple(t.column_names)
    pr = tuple(zip(*[t.column(c) for c in cols]))
    sim_cols = []
    for col in cols:
        var, strat = col.split("_", 1)
        sim_cols.append(campaign_values(_B_STRATEGY[strat], var, _B_STAT[table]))
    sim = tuple(tuple(float(x) for x in row) for row in zip(*sim_cols))
    return PerTestTable(t.title, tuple(c.replace("_", " ") for c in cols), pr, sim)


TABLES = {
    "table6.12-adaptive": table_6_12,
    "table6.13-fixed": table_6_13,
    "sec6.4-6.5-ttests": ttests,
    "sec6.6-prefilter": section_6_6,
    "tableB.1-B.2-models": table_b_1_b_2,
    "tableB.3-B.6-items": table_b_3_b_6,
}
SCORECARD = tuple(TABLES)


from ._rules import scored_tables  # noqa: E402

TABLES = scored_tables(TABLES, globals())
