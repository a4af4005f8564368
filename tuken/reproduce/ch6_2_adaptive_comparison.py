"""Sections 6.3-6.6 and Appendix B: the adaptive regulator, the fixed controller, the t-tests
of Section 6.4/6.5, the 6.5 rad/s prefilter experiment and the per-test tables B.1-B.6.

Everything simulated comes from the cached 10-seed campaigns of the shipped results cache
(``tuken.run.load_campaign_results``: seeds 0-9 of the default :class:`~tuken.hardware.SimulatedTestCell`);
nothing here runs a cycle.  Printed values come from :mod:`tuken.reference`.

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

Findings (also in ``book/findings/findings_ch6_adaptive.md``):

* A1. On the simulated cell the adaptive regulator's estimate leaves the [2, 7] range or the
  damping window on most updates (over 90 % of the estimator updates reset to Eq 4.35, 97 % with
  the serial-line losses, see :func:`adaptive_resets`), so the "adaptive" regulator mostly runs the Eq 4.35 design.  It is
  valid in 9 of 10 seeds (printed 6 of 10) because Eq 4.35 is the model the cell was calibrated to.
  The serial-line losses of Section 5.6 (Table 6.12's conditions) pause the estimator more often
  but leave the count at 9 of 10 (A6).
* A2. The simulator's test-to-test scatter is 5-20 times smaller than the 1991 scatter, so
  Eqs 6.21-6.22 on simulated campaigns call almost every difference significant.
* A3. Section 6.6: with the 6.5 rad/s prefilter neither the fixed controller nor the one-shot
  self-tuner goes unstable on the cell; both are invalid on torque r² and power SE (the wider
  filter passes the cell's torque noise).  The printed "fixed unstable, self-tuner valid" does
  not hold on the simulator, which does not reproduce Eqs 6.23-6.24 either.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import reference
from ..comparison import RULES, Comparison, ComparisonTable, campaign_mean, campaign_sd
from ..epa import pooled_t_test_samples
from .ch6_2_cells import (  # noqa: F401  (the campaigns' names, and Chapter 6 on both cells, re-exported)
    _Q,
    _S,
    ADAPTIVE,
    ADAPTIVE_NO_LOSS,
    CAMPAIGNS,
    CELLS,
    MEAN_SDS,
    SideBySide,
    SideBySideRow,
    _cache,
    adaptive_report,
    adaptive_share,
    cells_side_by_side,
)

__all__ = ["TABLES", "SCORECARD", "CAMPAIGNS", "ADAPTIVE", "ADAPTIVE_NO_LOSS", "campaign_values", "campaign_valid", "adaptive_resets",
           "table_6_12", "table_6_13", "ttests", "ttest_rows", "section_6_6", "table_b_1_b_2",
           "table_b_3_b_6", "PerTestTable", "per_test_models", "per_test_items", "simulated_models",
           "cells_side_by_side", "SideBySide", "SideBySideRow", "adaptive_share", "adaptive_report", "CELLS"]

_UNIT = {("speed", "SE"): "rpm", ("torque", "SE"): "ft-lb", ("bhp", "SE"): "BHP",
         ("speed", "b"): "rpm", ("torque", "b"): "ft-lb", ("bhp", "b"): "BHP"}
ALPHA = 0.10


def campaign_values(name: str, quantity: str, statistic: str) -> np.ndarray:
    """Per-seed values of one regression item of a cached campaign (NaN for a run that stopped).

    ``quantity`` in speed/torque/power (``bhp`` accepted), ``statistic`` in se/m/r2/b (``SE`` accepted)."""
    q = _Q.get(quantity, quantity)
    s = _S.get(statistic, statistic)
    key = f"{q}_{s}"
    runs = _cache(name)["runs"]
    if key not in runs[0]["regression"]:
        raise ValueError(f"unknown regression item {quantity!r}/{statistic!r}")
    return np.array([np.nan if r["regression"][key] is None else r["regression"][key] for r in runs], float)


def campaign_valid(name: str) -> tuple[int, int, int]:
    """(valid, completed, n) of a cached campaign."""
    runs = _cache(name)["runs"]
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


def _mean_row(source, label, printed_mean, printed_sd, values, unit, reason, n_printed: int = 10):
    """A printed mean (and its sd) against a campaign: the ``campaign`` rule of the scorecard."""
    v = _fin(values)
    return campaign_mean(source, label, float(printed_mean), float(printed_sd),
                         float(v.mean()) if v.size else None, float(v.std(ddof=1)) if v.size > 1 else math.nan,
                         int(v.size), n_printed=n_printed, unit=unit, reason=reason)


def _spread_row(source, label, printed_sd, values, unit, reason, n_printed: int = 10):
    v = _fin(values)
    return campaign_sd(source, label, float(printed_sd), float(v.std(ddof=1)) if v.size > 1 else None, int(v.size),
                       n_printed=n_printed, unit=unit, reason=reason)


def _count_row(source, label, printed, computed, reason):
    return Comparison(source, label, float(printed), float(computed), 1.0, unit="tests", reason=reason)


def _regression_table(table: str, campaign: str, title: str, reason: str, extra=(), n_printed: int = 10
                      ) -> ComparisonTable:
    rows = list(extra)
    for d in reference.load(table).as_dicts():
        v = campaign_values(campaign, d["variable"], d["statistic"])
        rows.append(_mean_row(f"Table {table}", f"{d['variable']} {d['statistic']} mean", d["mean"], d["sd"], v,
                              _UNIT.get((d["variable"], d["statistic"]), ""), reason, n_printed=n_printed))
    return ComparisonTable(title, tuple(rows),
                           note=f"simulated: cached campaign '{campaign}', seeds 0-9, completed runs; " + RULES["campaign"])


def table_6_12() -> ComparisonTable:
    """Table 6.12 (adaptive regulator, mean of 10 tests) and the valid count (printed 6 of 10)."""
    nv, nc, n = campaign_valid(ADAPTIVE)
    nv0, _, n0 = campaign_valid(ADAPTIVE_NO_LOSS)
    r = adaptive_resets()
    count = _count_row("Section 6.3", "valid tests of 10 (adaptive regulator)", reference.claim("adaptive_valid_tests"),
                       nv, f"{nv}/{n} valid, {n - nc} stopped at the torque rail; the estimate resets to Eq 4.35 in "
                           f"{100 * r['reset_fraction']:.0f} % of updates (finding A1); with Section 5.6's "
                           f"serial-line losses, as in 1991 (without them: {nv0}/{n0} valid)")
    return _regression_table("6.12", ADAPTIVE, "Table 6.12: adaptive regulator, simulated cell vs printed",
                             "simulated mean of the completed runs; torque m below 1 by the loop delay and "
                             "the listing's 1-s pairing (finding S16)", extra=(count,))


def table_6_13() -> ComparisonTable:
    """Table 6.13 (constant-parameter controller; printed: 24 tests of Tuken et al. [1]) vs the fixed controller."""
    nv, _, n = campaign_valid("fixed")
    count = Comparison("Section 6.5", "fraction of valid tests (non-adaptive controller)", 1.0, nv / n, 0.1,
                       reason="Tuken et al. report 24 tests, all used; the simulated fixed controller "
                              f"(designed off-line for the nominal cell) is valid in {nv}/{n}")
    return _regression_table("6.13", "fixed", "Table 6.13: non-adaptive controller, simulated cell vs printed",
                             "printed: 24 tests of Tuken et al. [1] with their own controller; simulated: "
                             "tuken's FixedController, 10 seeds", extra=(count,), n_printed=24)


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
    fv, fc, fn = campaign_valid("fixed_prefilter6.5")
    ov, oc, on = campaign_valid("one-shot_prefilter6.5")
    rows = [
        Comparison("Section 6.6", "fixed controller, 6.5 rad/s prefilter: fraction of runs unstable", 1.0,
                   (fn - fc) / fn, 0.1, reason=f"{fn - fc}/{fn} runs stopped; the fixed design copes with the "
                   "cell's changed dynamics (finding A3)"),
        Comparison("Section 6.6", "fixed controller, 6.5 rad/s prefilter: fraction of valid tests", 0.0, fv / fn, 0.0,
                   reason="invalid as printed, but for torque r2 and power SE (noise), not instability"),
        Comparison("Section 6.6", "one-shot self-tuner, 6.5 rad/s prefilter: fraction of valid tests", 1.0, ov / on,
                   0.1, reason=f"{ov}/{on} valid: torque r2 ~0.85 and power SE ~8.1 BHP fail; the filter passes "
                   "the cell's torque noise, which no controller removes"),
    ]
    return ComparisonTable("Section 6.6: the 6.5 rad/s prefilter on the simulated cell", tuple(rows),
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
        m = r["strategy_info"]["design"][f"{system}_model"]
        den, num = m["den"], m["num"]
        a1, a2 = den[1], den[2]
        out.append({"seed": r["seed"], "model": m["model"], "delay_s": m["delay_s"], "num": list(num),
                    "den": list(den), "a1": a1, "a2": a2, "gain": num[-1] / den[-1],
                    "damping": a1 / (2 * math.sqrt(a2)), "wn": math.sqrt(a2)})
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
        sim = simulated_models(system)
        for key, label, unit in (("delay_s", "delay", "s"), ("a1", "a1", "1/s"), ("a2", "a2", "1/s²"),
                                 ("gain", "static gain", "ft-lb/step" if system == "throttle" else "ft-lb/rpm"),
                                 ("damping", "damping ratio", ""), ("wn", "natural frequency", "rad/s")):
            p = np.array([r[key] for r in pr])
            rows.append(_mean_row(f"Table {table}", f"{name} {label}: mean over the tests", float(p.mean()),
                                  float(p.std(ddof=1)), [r[key] for r in sim], unit,
                                  f"printed: the {len(p)} second-order rows; simulated: model 2 of seeds 0-9",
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
            unit = _UNIT.get((var, st), "")
            rows.append(_mean_row(f"Table {table}", f"{label} {var} {st}: mean", float(p.mean()),
                                  float(p.std(ddof=1)), v, unit,
                                  f"mean of the printed column vs the cached campaign '{camp}'", n_printed=len(p)))
            rows.append(_spread_row(f"Table {table}", f"{label} {var} {st}: sd over the tests", float(p.std(ddof=1)),
                                    v, unit, "the simulator's test-to-test scatter (finding A2)", n_printed=len(p)))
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
        num = m["num"]
        b1, b2 = (None, num[0]) if len(num) == 1 else (num[0], num[1])
        sim.append((float(m["model"]), m["delay_s"], m["a1"], m["a2"], None, b1 if b1 is not None else b2,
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
