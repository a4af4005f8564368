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
from functools import lru_cache

import numpy as np

from .. import reference
from ..comparison import RULES, Comparison, ComparisonTable, campaign_mean, campaign_sd
from ..epa import pooled_t_test_samples

__all__ = ["TABLES", "SCORECARD", "CAMPAIGNS", "ADAPTIVE", "ADAPTIVE_NO_LOSS", "campaign_values", "campaign_valid", "adaptive_resets",
           "table_6_12", "table_6_13", "ttests", "ttest_rows", "section_6_6", "table_b_1_b_2",
           "table_b_3_b_6", "PerTestTable", "per_test_models", "per_test_items", "simulated_models",
           "cells_side_by_side", "SideBySide", "SideBySideRow", "adaptive_share", "adaptive_report", "CELLS"]

#: cached campaigns used here (names of ``tuken.run.load_campaign_results``)
#: the adaptive campaign of Table 6.12, Section 6.4.2 and Appendix B: the 1991 tests ran with the RS-232
#: line losing small commands and the regulator holding them (Section 5.6), so the cell and the
#: regulator do the same (``AdaptiveRegulator(serial_loss=True)``)
ADAPTIVE = "adaptive_serial-loss"
#: the same regulator on a cell whose serial line works (what the losses cost, Section 6.4.2)
ADAPTIVE_NO_LOSS = "adaptive"
CAMPAIGNS = ("one-shot", "gain-scheduling", ADAPTIVE, ADAPTIVE_NO_LOSS, "fixed", "fixed_prefilter6.5",
             "one-shot_prefilter6.5")
#: printed variable name -> cache quantity; printed statistic -> cache statistic
_Q = {"speed": "speed", "torque": "torque", "bhp": "power"}
_S = {"SE": "se", "m": "m", "r2": "r2", "b": "b"}
_UNIT = {("speed", "SE"): "rpm", ("torque", "SE"): "ft-lb", ("bhp", "SE"): "BHP",
         ("speed", "b"): "rpm", ("torque", "b"): "ft-lb", ("bhp", "b"): "BHP"}
ALPHA = 0.10


@lru_cache(maxsize=None)
def _cache(name: str, cell: str = "physical", config: str = "robust") -> dict:
    """A cached campaign by its short name (``"one-shot"``, ``"fixed_prefilter6.5"``): the
    scored tables read the physical cell under the ``"robust"`` configuration
    (:data:`tuken.reproduce.ch6_1_self_tuning.SCORED_CONFIG`)."""
    from ..run import load_campaign_results
    from .ch6_1_self_tuning import book_cache_name
    return load_campaign_results(book_cache_name(name, cell, config))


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
                               float(r.printed_significant), float(r.significant), 0.0,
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


# ----------------------------------------------------------------------------- both cells
#: the side-by-side view's rule for a regression mean: it 'holds' on a cell within this many printed
#: standard deviations (a reading aid for the two cells, not a scorecard status: the scored rows
#: use the campaign rule of tuken.scorecard)
MEAN_SDS = 2.0
#: the two simulated cells (``SimulatedTestCell(model=...)``)
CELLS = ("physical", "identified")


def _camp_or_none(name: str, cell: str, config: str):
    try:
        return _cache(name, cell, config)
    except FileNotFoundError:
        return None


def _valid_of(d):
    runs = d["runs"]
    return sum(bool(r["valid"]) for r in runs), sum(bool(r["completed"]) for r in runs), len(runs)


def _mean_of(d, key):
    v = np.array([np.nan if r["regression"].get(key) is None else r["regression"][key] for r in d["runs"]], float)
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else None


@dataclass(frozen=True)
class SideBySideRow:
    """One table entry or claim: printed value and the value on each cell (None: not cached or no
    completed run), whether it holds on each cell, and on which (``holds``)."""
    section: str
    item: str
    printed: float | None
    physical: float | None
    identified: float | None
    holds_physical: bool | None
    holds_identified: bool | None
    rule: str
    physical_robust: float | None = None
    identified_robust: float | None = None

    @property
    def holds(self) -> str:
        """``"both"``, ``"physical"``, ``"identified"``, ``"neither"`` or ``"not run"``."""
        a, b = self.holds_physical, self.holds_identified
        if a is None and b is None:
            return "not run"
        if a and b:
            return "both"
        if a:
            return "physical" + ("" if b is not None else " (identified not run)")
        if b:
            return "identified" + ("" if a is not None else " (physical not run)")
        return "neither"


@dataclass(frozen=True)
class SideBySide:
    """Printed | physical cell | identified cell for every Chapter 6 table entry and claim."""
    title: str
    rows: tuple
    note: str

    def __iter__(self):
        return iter(self.rows)

    def __len__(self):
        return len(self.rows)

    def select(self, *prefixes: str) -> "SideBySide":
        """The rows whose section starts with one of ``prefixes`` (e.g. ``"Table 6.5"``)."""
        rows = tuple(r for r in self.rows if r.section.startswith(prefixes))
        return SideBySide(self.title, rows, self.note)

    def counts(self) -> dict:
        out = {}
        for r in self.rows:
            key = r.holds.split(" ")[0]
            out[key] = out.get(key, 0) + 1
        return out

    def __repr__(self) -> str:
        """Rounded text: one line per row (the values at four significant digits)."""
        def f(v):
            return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else (
                f"{v:.4g}" if isinstance(v, float) else str(v))
        lines = [self.title]
        for r in self.rows:
            lines.append(f"  {r.section}: {r.item}: printed {f(r.printed)}, physical {f(r.physical)}, "
                         f"identified {f(r.identified)} -> holds on {r.holds}")
        return "\n".join(lines)

    def as_records(self) -> list[dict]:
        return [{"section": r.section, "item": r.item, "printed": r.printed, "physical cell": r.physical,
                 "identified cell": r.identified, "holds on": r.holds, "rule": r.rule,
                 "physical, robust": r.physical_robust, "identified, robust": r.identified_robust}
                for r in self.rows]

    def _repr_html_(self) -> str:
        import html

        def f(v):
            if v is None:
                return "&ndash;"
            if isinstance(v, float) and not math.isfinite(v):
                return "&ndash;"
            return f"{v:.4g}" if isinstance(v, float) else html.escape(str(v))
        head = ("<tr><th>section</th><th>item</th><th>printed</th><th>physical cell</th><th>identified cell</th>"
                "<th>holds on</th><th>physical, robust</th><th>identified, robust</th></tr>")
        body = "".join(f"<tr><td>{html.escape(r.section)}</td><td>{html.escape(r.item)}</td><td>{f(r.printed)}</td>"
                       f"<td>{f(r.physical)}</td><td>{f(r.identified)}</td><td>{html.escape(r.holds)}</td>"
                       f"<td>{f(r.physical_robust)}</td><td>{f(r.identified_robust)}</td></tr>" for r in self.rows)
        return (f"<p><b>{html.escape(self.title)}</b></p><table>{head}{body}</table>"
                f"<p><small>{html.escape(self.note)}</small></p>")


def _per_cell(fn, name: str, config: str, skip: bool = False):
    """``fn(campaign dict)`` on each cell (None where the campaign is not cached, or ``skip``)."""
    if skip:
        return [None, None]
    out = []
    for cell in CELLS:
        d = _camp_or_none(name, cell, config)
        out.append(None if d is None else fn(d))
    return out


#: (table, short campaign name) of the regression tables of Chapter 6
_REG_TABLES = (("6.5", "one-shot"), ("6.6", "one-shot-cancel"), ("6.7", "gain-scheduling"), ("6.12", ADAPTIVE),
               ("6.13", "fixed"))
#: items shown per table (printed variable, statistic)
_REG_ITEMS = (("torque", "m"), ("torque", "r2"), ("torque", "SE"), ("bhp", "m"), ("bhp", "r2"), ("bhp", "SE"),
              ("speed", "SE"))


def cells_side_by_side(config: str = "listing") -> SideBySide:
    """Every Chapter 6 table entry and claim: printed | physical cell | identified cell.

    The strategies run with ``config`` (default: the listing's configuration, the
    dissertation's own controller); the two robust columns show the ``"robust"``
    configuration where it is cached.  Rules: a regression **mean** holds within two printed
    standard deviations (at least half a printed unit); a **count** of valid (or unstable) tests
    out of ten within one test; a **comparison** claim (one strategy better than another) holds
    when the cached campaigns order the same way.  Nothing here runs a cycle.
    """
    rows = []

    def add(section, item, printed, vals, rule, holds_fn, robust=(None, None)):
        hp = None if vals[0] is None else bool(holds_fn(vals[0]))
        hi = None if vals[1] is None else bool(holds_fn(vals[1]))
        rows.append(SideBySideRow(section, item, printed, vals[0], vals[1], hp, hi, rule, robust[0], robust[1]))

    def valid_count(d):
        return float(_valid_of(d)[0])

    def unstable_count(d):
        nv, nc, n = _valid_of(d)
        return float(n - nc)

    count_rule = "within one test of ten"
    counts = (("Section 6.1", "one-shot", reference.claim("no_cancel_valid_tests")),
              ("Section 6.1", "one-shot-cancel", reference.claim("zero_cancel_valid_tests")),
              ("Section 6.2", "gain-scheduling", reference.claim("gain_schedule_valid_tests")),
              ("Section 6.3", ADAPTIVE, reference.claim("adaptive_valid_tests")),
              ("Section 6.5", "fixed", 10.0))
    for sec, name, printed in counts:
        p = float(printed)
        rob = _per_cell(valid_count, name, "robust", config == "robust") if name != ADAPTIVE else (None, None)
        add(sec, f"{name}: valid tests of 10", p, _per_cell(valid_count, name, config), count_rule,
            lambda v, p=p: abs(v - p) <= 1.0, rob)
    # Section 6.6: one test each, printed; ten seeds here
    add("Section 6.6", "one-shot, 6.5 rad/s prefilter: valid tests of 10 (printed: the one test valid)", 10.0,
        _per_cell(valid_count, "one-shot_prefilter6.5", config), count_rule, lambda v: v >= 9.0,
        _per_cell(valid_count, "one-shot_prefilter6.5", "robust", config == "robust"))
    add("Section 6.6", "fixed controller, 6.5 rad/s prefilter: unstable tests of 10 (printed: the one test unstable)",
        10.0, _per_cell(unstable_count, "fixed_prefilter6.5", config), count_rule, lambda v: v >= 9.0,
        _per_cell(unstable_count, "fixed_prefilter6.5", "robust", config == "robust"))
    # regression tables
    for tab, name in _REG_TABLES:
        pr = {(d["variable"], d["statistic"]): d for d in reference.load(tab).as_dicts()}
        for var, st in _REG_ITEMS:
            d = pr[(var, st)]
            try:
                hu = reference.half_unit(d["mean"])
            except TypeError:
                hu = 0.0
            tol = max(MEAN_SDS * float(d["sd"]), hu)
            key = f"{_Q[var]}_{_S[st]}"
            rob = (_per_cell(lambda c, key=key: _mean_of(c, key), name, "robust", config == "robust")
                   if name != ADAPTIVE else (None, None))
            vals = _per_cell(lambda c, key=key: _mean_of(c, key), name, config)
            vals = [None if v is None else v for v in vals]
            pm = float(d["mean"])
            rows.append(SideBySideRow(f"Table {tab}", f"{var} {st} mean", pm, vals[0], vals[1],
                                      None if vals[0] is None else abs(vals[0] - pm) <= tol,
                                      None if vals[1] is None else abs(vals[1] - pm) <= tol,
                                      f"within {MEAN_SDS:g} printed sd ({tol:.3g})", rob[0], rob[1]))
    # comparison claims
    def both(a_name, b_name, fn):
        out = []
        for cell in CELLS:
            a, b = _camp_or_none(a_name, cell, config), _camp_or_none(b_name, cell, config)
            out.append(None if a is None or b is None else fn(a, b))
        return out

    def diff_valid(a, b):
        return float(_valid_of(a)[0] - _valid_of(b)[0])

    def diff_mean(key):
        def f(a, b):
            x, y = _mean_of(a, key), _mean_of(b, key)
            return None if x is None or y is None else float(x - y)
        return f

    def add_cmp(sec, item, vals, holds_fn, rule):
        hp = None if vals[0] is None else bool(holds_fn(vals[0]))
        hi = None if vals[1] is None else bool(holds_fn(vals[1]))
        rows.append(SideBySideRow(sec, item, None, vals[0], vals[1], hp, hi, rule))

    add_cmp("Section 6.1", "zero cancellation gives fewer valid tests (valid: cancel - no cancel)",
            both("one-shot-cancel", "one-shot", diff_valid), lambda v: v < 0, "difference < 0")
    for key, what in (("torque_m", "torque m"), ("power_m", "BHP m")):
        add_cmp("Section 6.4.1", f"gain scheduling raises the {what} over one-shot (difference of means)",
                both("gain-scheduling", "one-shot", diff_mean(key)), lambda v: v is not None and v > 0,
                "difference > 0")
        add_cmp("Section 6.5", f"gain scheduling raises the {what} over the fixed controller",
                both("gain-scheduling", "fixed", diff_mean(key)), lambda v: v is not None and v > 0,
                "difference > 0")
    add_cmp("Sections 6.3, 7.1", "the adaptive regulator is valid less often than gain scheduling",
            both(ADAPTIVE, "gain-scheduling", diff_valid), lambda v: v < 0, "difference < 0")
    add_cmp("Section 6.6", "self-tuner valid, fixed controller not, with the 6.5 rad/s prefilter (valid: one-shot "
            "- fixed)", both("one-shot_prefilter6.5", "fixed_prefilter6.5", diff_valid), lambda v: v >= 5,
            "difference >= 5 of 10")
    return SideBySide(f"Chapter 6 on both simulated cells ({config} configuration)", tuple(rows),
                      note="physical: the Chapter 3 plant; identified: the dissertation's identified models "
                           "(Eq 4.35, Tables 6.8-6.9, Eqs 6.23-6.24) with the physical cell's static parts; "
                           "10 seeds each from the results cache; a dash: not cached or no completed run")


def adaptive_share(cell: str = "physical", name: str = ADAPTIVE) -> dict:
    """What the adaptive regulator does over a cached campaign on ``cell``: estimator updates,
    resets to Eq 4.35, control periods with a fallback (a reset or the safe controller) and the
    share of control periods on its own estimate (after the first 20 s, no fallback), over the
    periods run."""
    d = _camp_or_none(name, cell, "listing")
    if d is None:
        raise FileNotFoundError(f"no cached campaign {name!r} on the {cell} cell")
    upd = res = fb = safe = 0
    periods = before = 0.0
    for r in d["runs"]:
        si = r["strategy_info"]
        upd += si.get("n_updates", 0)
        res += si.get("n_resets", 0)
        safe += si.get("n_safe_periods", 0)
        fb += r["n_fallbacks"]
        t_run = d["cycle_length_s"] if r["completed"] else (r["stopped_at_s"] or 0.0)
        pps = si.get("periods_per_second", 5)
        periods += pps * float(t_run)
        # the first 20 s run the safe controller before the first redesign (ENGINE)
        before += pps * min(float(t_run), 20.0)
    return {"cell": cell, "campaign": name, "updates": upd, "resets": res,
            "reset_fraction": res / upd if upd else math.nan, "fallback_periods": fb, "safe_periods": safe,
            "periods": periods, "own_estimate_share": 1.0 - (fb + before) / periods if periods else math.nan}


def _fallback_kind(text: str) -> str:
    t = text.split(";")[0]
    if "outside [" in t and "estimate" in t:
        return "estimate outside the parameter range: reset to Eq 4.35"
    if t.startswith("damping"):
        return "damping outside its window: reset to Eq 4.35"
    if "process zero" in t:
        return "process zero outside the unit circle: safe controller"
    if "design failed" in t:
        return "design failed: safe controller"
    return t


@lru_cache(maxsize=4)
def adaptive_report(cell: str = "physical", seed: int = 0, serial_loss: bool = True):
    """Run the adaptive regulator on one seed of ``cell`` and report what it did.

    Returns ``(run, summary)``: the :class:`~tuken.run.CycleRun` (its ``control`` records hold
    the parameter traces of Fig 6.8, ``theta1``..``theta4``) and a dict with the share of
    control periods on its own estimate, the count of each fallback reason (periods whose
    first reason is of that kind), and the periods run.  A period is on the regulator's own
    estimate when the designed controller is used (not the safe one, and not in the first
    20 s before the first redesign) and the estimate was not reset during it.
    """
    from ..run import run_cycle
    opts = {} if cell == "physical" else {"model": cell}
    run = run_cycle("adaptive", seed=int(seed), progress=False, cell_options=opts,
                    strategy_options={"serial_loss": True} if serial_loss else None)
    periods = len(run.control.get("t", ()))
    kinds: dict = {}
    for _, why in run.fallbacks:
        k = _fallback_kind(why)
        kinds[k] = kinds.get(k, 0) + 1
    safe = np.asarray(run.control.get("safe", []), float)
    fb_t = {round(t, 6) for t, _ in run.fallbacks}
    own = sum(1 for t, sf in zip(run.control.get("t", ()), safe) if sf == 0.0 and round(t, 6) not in fb_t)
    return run, {"cell": cell, "seed": int(seed), "periods": periods, "fallback_periods": len(run.fallbacks),
                 "own_estimate_periods": own,
                 "own_estimate_share": own / periods if periods else math.nan,
                 "safe_controller_share": float(np.nanmean(safe)) if safe.size else math.nan,
                 "reasons": dict(sorted(kinds.items(), key=lambda kv: -kv[1])), "verdict": run.verdict}


# group-level classifications (simulated-cell rows, by construction, borderline) for direct calls too
from ._rules import scored_tables  # noqa: E402

TABLES = scored_tables(TABLES, globals())
