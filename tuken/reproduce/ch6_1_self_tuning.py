"""Sections 6.1-6.2: one-shot and gain-scheduled self-tuning on the simulated test cell.

Every *computed* number comes from ``tuken`` code run on the shipped calibrated cell
(:class:`tuken.hardware.SimulatedTestCell`); every *printed* number from
:mod:`tuken.reference`.  What is computed from what:

Every row is scored on the listing's configuration (:data:`SCORED_CONFIG`: the estimator
``"pmf-1991"``, tau 0.30 s, the listing's observer rule, all six models) on the default,
physical cell; the identified cell's value is given beside it in the row's reason.

* Tables 6.1-6.4 ("a particular run"): the one-shot step tests of **seed 0**
  (:func:`idle_test`: exactly the records the one-shot strategy of ``run_cycle(seed=0)``
  designs from), identified with all six structures by :func:`tuken.ident.identify_step`
  with the listing's estimator.  The first- and third-order rows are what a fit of those
  structures to the cell's records gives.
* Tables 6.5-6.7: the cached ten-seed campaigns ``tuken/data/results/
  campaign_{one-shot,one-shot-cancel,gain-scheduling}.json`` (seeds 0-9;
  :func:`tuken.run.load_campaign_results`), mean and sample standard deviation of
  each regression item over the runs that completed (a run stopped by the cell has
  no regression items).  Each row says over how many runs it is taken; one over fewer than
  ten completed runs is never *reproduced* (:func:`campaign_row_rule`): the dissertation
  averaged all ten tests.  Valid-test counts against Section 6.1/6.2's text.
* Tables 6.8-6.11 ("one particular test"): the five band identifications of one
  gain-scheduling preparation, **seed 0** -- :func:`gain_scheduling_bands` repeats the
  cell calls of ``GainScheduling.prepare`` (same cell seed, same order) and identifies
  the same records with models 2 and 3; model 2 is the strategy's design model (the
  test checks that it is identical), model 3 has the structure the tables print
  (``b_1 s + b_2``).
* Fig 6.5 / Section 6.1's convergence claims: :func:`convergence`, the listing's U-D
  recursive least-squares estimate (forgetting 1, as the caption says) of model 2 at its
  identified delay, sample by sample over the seed-0 throttle record.

The Section 6.1 calibration comparisons at idle (median of ten seeds against Tables
6.1/6.3 case 2, the speed-band *trends*, the delay range) are scored in
:mod:`tuken.reproduce.ch3_system_modelling`; the printed designs (Eqs 6.1-6.20) in
:mod:`tuken.reproduce.ch5_controller_design`; consistency of the printed tables among themselves
(roots of Tables 6.2/6.4, Tables 6.10/6.11 from 6.8/6.9, Tables 6.5/6.7 from
Appendix B) in :mod:`tuken.reproduce.errata`.  None is repeated here.

Status rules (also in each table's note):

* Tables 6.1/6.3, 6.8/6.9, 6.10/6.11: tolerance = the dissertation's own test-to-test
  scatter of that coefficient, from Appendix B (Tables B.1/B.2): for Tables 6.1/6.3 the
  largest distance of a B row *of the same model structure* from the printed value
  (models 2, 3, 5 occur in Appendix B); for structures Appendix B does not contain
  (models 1, 4, 6) 10 % of the printed value; for Tables 6.8-6.11 the largest distance
  of a B model-3 row from the mean of the B model-3 rows (the engine's scatter at idle).
  At least half a unit of the printed digit; ``consistent`` within twice the tolerance (the scorecard's ``cell`` rule), never above the cap.
* Tables 6.2/6.4: each printed root is matched to the nearest computed root of the same
  model (real and imaginary parts compared separately); tolerance 15 % of the printed
  root's modulus (capped at half the printed part), ``consistent`` within twice.
* Tables 6.5-6.7: means within two printed standard deviations (a campaign mean no
  farther from the printed mean than most single 1991 tests), (superseded: means follow the scorecard's ``campaign`` rule, Welch test and effect size);
  standard deviations within 50 % of the printed one (the sampling error of a
  ten-sample sd is about 24 %) (superseded: F test, the ``campaign`` rule).
* Valid-test counts: tolerance half a test; ``consistent`` within one test.
* Fig 6.5 claims: converged within 250 samples / at three seconds after the step:
  tolerance one second (50 samples), consistent within two (the sample count is an upper bound:
  any count below 250 reproduces it).

Findings (``book/findings/findings_ch6_selftuning.md``): C1 Tables 6.1/6.3's "particular run" is
test 9 of Tables B.1/B.2; C2 the observer search keeps a_o = 0 for every second-order
design (text: 0.3-0.5); C3 the zeros of B(z) sit at -0.73..-0.82, not "between 0.3 and
0.8"; C4 the listing's all-model search picks a degenerate model 6 on seed 0 and the run
stops at 3.7 s (S11); C5 zero cancellation is worse (holds: 0/10 valid); C6 gain scheduling
raises the torque/power slopes and lowers the power SE (holds since the C10 fix); C7 the Fig 6.5 convergence
claims hold; C8 ``GainScheduling.prepare`` tests each band 100 rpm above its centre; C9 the
cell's speed loop is tighter than the 1991 one; C10 the velocity-form feedforward of gain
scheduling drifted with the speed path (fixed: a static map of the interpolated gains).
"""
from __future__ import annotations

import math
from itertools import permutations

import numpy as np

from .. import reference
from ..comparison import RULES, Comparison, ComparisonTable, campaign_mean, campaign_sd, capped
from .ch6_1_runs import (  # noqa: F401  (the runs behind the tables, re-exported)
    BAND_CENTRES_RPM,
    MIN_COMPLETED,
    SCORED_CELL,
    SCORED_CONFIG,
    SEED,
    BandTest,
    Convergence,
    book_cache_name,
    campaign_items,
    campaign_row_rule,
    campaign_stats,
    convergence,
    gain_scheduling_bands,
    idle_test,
    too_few_runs,
)

__all__ = ["TABLES", "SEED", "CAMPAIGNS", "BandTest", "Convergence", "idle_test", "gain_scheduling_bands",
           "convergence", "campaign_stats", "campaign_items", "table_6_1", "table_6_3", "table_6_2", "table_6_4",
           "selected_models", "one_shot_designs", "table_6_5", "table_6_6", "table_6_7", "valid_counts", "table_6_8", "table_6_9",
           "table_6_10", "table_6_11", "fig_6_5_claims", "band_recovery", "book_cache_name",
           "SCORED_CONFIG", "SCORED_CELL", "MIN_COMPLETED", "campaign_row_rule", "too_few_runs"]

#: printed table -> cached campaign
CAMPAIGNS = {"6.5": "one-shot", "6.6": "one-shot-cancel", "6.7": "gain-scheduling"}
_TOL_NO_B = 0.10          # relative tolerance for structures Appendix B does not contain
_KEYS_1 = ("a_1", "a_2", "a_3", "b_1", "b_2", "b_3")


# ----------------------------------------------------------------------------- helpers
def _hu(v) -> float:
    return reference.half_unit(v)


def _coef_dict(c) -> dict:
    """Candidate -> {T, a_1.., b_1.., SSE} in the printed tables' naming."""
    d = {"T": float(c.delay_s), "SSE": float(c.sse)}
    for i, v in enumerate(c.den[1:], 1):
        d[f"a_{i}"] = float(v)
    for j, v in enumerate(c.num, 1):
        d[f"b_{j}"] = float(v)
    return d


def _b_rows(table: str, case: int) -> list:
    return [r for r in reference.load(table).as_dicts() if r["case"] == case]


# ----------------------------------------------------------------------------- Tables 6.1 / 6.3
def _model_table(tab: str, btab: str, delay_key: str, attr: str, name: str) -> ComparisonTable:
    test = idle_test()
    res = getattr(test, attr)
    rows = []
    for pr in reference.load(tab).as_dicts():
        case = pr["case"]
        c = _coef_dict(res.candidate(case))
        brows = _b_rows(btab, case)
        for key in ("T",) + _KEYS_1 + ("SSE",):
            pkey = delay_key if key == "T" else key
            p = pr[pkey]
            if p is None:
                continue
            bkey = "T_f" if key == "T" else key          # Appendix B calls both delays T_f
            bvals = [b[bkey] for b in brows if b[bkey] is not None]
            if bvals:
                tol = max(max(abs(v - p) for v in bvals), _hu(p))
                why = f"tolerance: farthest of the {len(bvals)} model-{case} tests of Table {btab}"
            else:
                tol = max(_TOL_NO_B * abs(p), _hu(p))
                why = f"no model-{case} test in Table {btab}: tolerance 10 %"
            if case in (2, 3):
                why += "; the cell is calibrated to this second-order model"
            else:
                why += ("; the cell is calibrated to the second-order model only: a first-order fit's "
                        "coefficients follow from it" if case == 1 else
                        "; the cell is calibrated to the second-order model only, third-order "
                        "coefficients are not expected to match")
            unit = "s" if key == "T" else ""
            label = f"{name} model {case}: {'delay ' + delay_key if key == 'T' else key}"
            tol, note = capped(tol, p)
            rows.append(Comparison(f"Table {tab}", label, p, c[key], tol, unit=unit,
                                   reason=why + note))
    return ComparisonTable(f"Table {tab}: {name} models 1-6, printed vs the simulated cell (seed {SEED})",
                           tuple(rows),
                           note=f"simulated test cell, seed {SEED}, one-shot step tests (the records one-shot "
                                f"run seed {SEED} designs from), identify_step '{_estimator()}' (the "
                                f"{SCORED_CONFIG} configuration); tolerance: the "
                                f"dissertation's own test-to-test scatter (Table {btab}), 10 % where Table "
                                f"{btab} has no test of that structure; consistent within twice (cell rule)")


def table_6_1() -> ComparisonTable:
    """Table 6.1: throttle-torque models 1-6 (seed 0) per coefficient."""
    return _model_table("6.1", "B.1", "T_f", "ident_throttle", "throttle-torque")


def table_6_3() -> ComparisonTable:
    """Table 6.3: speed-torque models 1-6 (seed 0) per coefficient."""
    return _model_table("6.3", "B.2", "T_d", "ident_speed", "speed-torque")


def _match(printed, computed):
    """Assign each printed root a distinct computed root minimising the total distance."""
    printed, computed = list(printed), list(computed)
    if len(computed) < len(printed):
        return None
    best, best_d = None, math.inf
    for perm in permutations(range(len(computed)), len(printed)):
        d = sum(abs(printed[i] - computed[j]) for i, j in enumerate(perm))
        if d < best_d:
            best, best_d = perm, d
    return [computed[j] for j in best]


def _roots_table(tab: str, attr: str, name: str) -> ComparisonTable:
    res = getattr(idle_test(), attr)
    rows = []
    for pr in reference.load(tab).as_dicts():
        c = res.candidate(pr["case"])
        for what, printed, comp in (("pole", pr["poles"], c.poles), ("zero", pr["zeros"], c.zeros)):
            allp = [complex(z) for z in printed]
            if not allp:
                continue
            got = _match(allp, [complex(z) for z in comp])
            for i, p in enumerate(allp):
                if p.imag < 0:
                    continue
                g = got[i] if got is not None else complex(math.nan, math.nan)
                tol = 0.15 * abs(p)
                lab = f"{name} model {pr['case']}: {what} {p.real:g}{'' if p.imag == 0 else f'±{p.imag:g}j'}"
                why = f"nearest {what} of the cell's model {pr['case']} (seed {SEED})"
                if got is None:
                    why = f"the cell's model {pr['case']} has fewer {what}s than printed"
                elif p.imag == 0 and abs(g.imag) > 1e-9:
                    why += f": a complex pair {g.real:.3g}±{abs(g.imag):.3g}j where a real {what} is printed"
                t_re, n_re = capped(tol, p.real)
                rows.append(Comparison(f"Table {tab}", lab + " (real part)", p.real, g.real, t_re,
                                       reason=why + n_re))
                if p.imag != 0:
                    t_im, n_im = capped(tol, p.imag)
                    rows.append(Comparison(f"Table {tab}", lab + " (imaginary part)", p.imag, abs(g.imag), t_im,
                                           reason=why + n_im))
    return ComparisonTable(f"Table {tab}: {name} poles and zeros, printed vs the simulated cell (seed {SEED})",
                           tuple(rows), note="each printed root matched to the nearest computed root of the same "
                                             "model; tolerance 15 % of the printed root's modulus (capped), consistent within twice; "
                                             "whether the printed roots follow from the printed coefficients is "
                                             "checked on the errata page (errata-table6.2-6.4-roots)")


def table_6_2() -> ComparisonTable:
    """Table 6.2: poles and zeros of the throttle-torque models (seed 0)."""
    return _roots_table("6.2", "ident_throttle", "throttle-torque")


def table_6_4() -> ComparisonTable:
    """Table 6.4: poles and zeros of the speed-torque models (seed 0)."""
    return _roots_table("6.4", "ident_speed", "speed-torque")


def selected_models() -> ComparisonTable:
    """Footnote c of Tables 6.1/6.3 (selected model 5) and the SSE ranking claims of Section 6.1."""
    t = idle_test()
    rows = []
    for tab, attr, name in (("6.1", "ident_throttle", "throttle-torque"), ("6.3", "ident_speed", "speed-torque")):
        res = getattr(t, attr)
        sel = res.best.model if res.best is not None else math.nan
        # a model number names a structure: model 6 is no nearer to model 5 than model 1 is, so the
        # row is categorical (exact match or not reproduced), not a number scored with a reach
        rows.append(Comparison(f"Table {tab}", f"{name}: model selected by the smallest SSE (footnote c)", 5,
                               float(sel), 0.0, categorical=True,
                               reason=f"parest's smallest-SSE rule over models 1-6 on the cell's seed-0 record "
                                      f"({_estimator()}); the listing's one-shot strategy designs from this model"))
        c1, c2 = res.candidate(1), res.candidate(2)
        p = reference.load(tab).as_dicts()
        pr, cr = p[0]["SSE"] / p[1]["SSE"], c1.sse / c2.sse
        kind = "worse" if cr > 1 else "better"
        rows.append(Comparison(f"Table {tab}", f"{name}: SSE of model 1 / SSE of model 2 (first order 'not "
                               "suitable')", pr, cr, 0.5, relative=True,
                               reason=f"the ratio itself is scored: the printed SSEs give {pr:.3g}, the cell's seed-0 "
                                      f"record {cr:.3g}; model 1 fits {kind} than model 2 on the cell (the text's "
                                      "claim in kind is about the direction, this row about the size)"))
    return ComparisonTable("Tables 6.1/6.3: which model the SSE search selects (seed 0)", tuple(rows),
                           note="selected model: categorical, exact match required; SSE ratio: relative tolerance 50 %, "
                                "consistent within twice (cell rule)")


# ----------------------------------------------------------------------------- Tables 6.5-6.7
_QNAMES = {"speed": "speed", "torque": "torque", "bhp": "power"}
_SNAMES = {"SE": "se", "m": "m", "r2": "r2", "b": "b"}


def _estimator() -> str:
    from tuken.strategies import get_config
    return get_config(SCORED_CONFIG).estimator


def _other_cell(strategy: str):
    """The identified cell's campaign statistics, or None when it is not cached."""
    try:
        return campaign_stats(strategy, "identified", SCORED_CONFIG)
    except FileNotFoundError:
        return None


def _fmt(v) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v:.4g}"


def _campaign_table(tab: str) -> ComparisonTable:
    strategy = CAMPAIGNS[tab]
    st = campaign_stats(strategy)
    other = _other_cell(strategy)
    rows = []
    for pr in reference.load(tab).as_dicts():
        key = (_QNAMES[pr["variable"]], _SNAMES[pr["statistic"]])
        unit = pr["unit"] or ""
        n = len(st["items"][key])
        label = f"{pr['variable']} {pr['statistic']}"
        beside_m = beside_s = ""
        if other is not None:
            n_o = len(other["items"][key])
            beside_m = f"identified cell: {_fmt(other['mean'][key])} over {n_o} completed runs"
            beside_s = f"identified cell: {_fmt(other['sd'][key])} over {n_o} completed runs"
        if n < 2:
            rows.append(too_few_runs(f"Table {tab}", f"{label}: mean", pr["mean"], st["mean"][key], n, st["n"], unit,
                                     f"{strategy}, {SCORED_CONFIG} configuration, physical cell", beside_m))
            rows.append(too_few_runs(f"Table {tab}", f"{label}: standard deviation", pr["sd"], None, n, st["n"], unit,
                                     "sample sd", beside_s))
            continue
        rows.append(campaign_row_rule(
            campaign_mean(f"Table {tab}", f"{label}: mean", pr["mean"], pr["sd"], st["mean"][key], st["sd"][key], n,
                          unit=unit, reason=f"{strategy}, {SCORED_CONFIG} configuration, physical cell, seeds 0-9"),
            n, st["n"], beside_m))
        rows.append(campaign_row_rule(
            campaign_sd(f"Table {tab}", f"{label}: standard deviation", pr["sd"], st["sd"][key], n, unit=unit,
                        reason="sample sd"), n, st["n"], beside_s))
    return ComparisonTable(f"Table {tab}: {strategy} campaign ({SCORED_CONFIG} configuration), printed vs the "
                           "physical cell (seeds 0-9)", tuple(rows),
                           note=f"cached campaign tuken/data/results/{book_cache_name(strategy)}.json; a mean over "
                                f"fewer than {MIN_COMPLETED} completed runs is at most consistent; "
                                + RULES["campaign"])


def table_6_5() -> ComparisonTable:
    """Table 6.5: one-shot without zero cancellation, ten cached seeds."""
    return _campaign_table("6.5")


def table_6_6() -> ComparisonTable:
    """Table 6.6: one-shot with zero cancellation, ten cached seeds (completed runs only)."""
    return _campaign_table("6.6")


def table_6_7() -> ComparisonTable:
    """Table 6.7: gain scheduling, ten cached seeds."""
    return _campaign_table("6.7")


def valid_counts() -> ComparisonTable:
    """Valid tests out of ten (Sections 6.1, 6.2) against the cached campaigns.

    A count of valid tests is a number, not a category: 9 of 10 is nearer to 10 of 10 than 0 of 10
    is, and with ten pass/fail tests a difference of one test is inside their binomial scatter
    (Fisher's exact test of 9/10 against 10/10: p = 1).  So the cell rule applies (half a test,
    consistent within one test), unlike the categorical model number of :func:`selected_models`.
    """
    rows = []
    for strategy, claim, where in (("one-shot", "no_cancel_valid_tests", "Section 6.1"),
                                   ("one-shot-cancel", "zero_cancel_valid_tests", "Section 6.1"),
                                   ("gain-scheduling", "gain_schedule_valid_tests", "Section 6.2")):
        st = campaign_stats(strategy)
        bad = {s: r for s, r in st["reasons"].items() if r}
        why = "; ".join(f"seed {s}: {r[0]}" for s, r in list(bad.items())[:3])
        if len(bad) > 3:
            why += f"; ... ({len(bad)} invalid, {st['n'] - st['n_completed']} stopped early)"
        why = (f"{st['n_valid']}/{st['n']} valid on the physical cell ({SCORED_CONFIG} configuration); "
               + (why or "every seed valid"))
        other = _other_cell(strategy)
        if other is not None:
            why += f"; identified cell: {other['n_valid']}/{other['n']} valid"
        rows.append(Comparison(where, f"{strategy}: valid tests of 10 (Table 5.1)", reference.claim(claim),
                               float(st["n_valid"]), 0.5, unit="tests", reason=why))
    return ComparisonTable(f"Sections 6.1-6.2: valid tests out of ten ({SCORED_CONFIG} configuration, physical cell)",
                           tuple(rows),
                           note="cached campaigns, seeds 0-9; tolerance half a test, consistent within one test")


def one_shot_designs() -> ComparisonTable:
    """Section 6.1 on the ten one-shot designs: zeros of B(z), the feedforward kind, the observer zero.

    From the designs stored with each run of the cached one-shot campaign (seeds 0-9,
    ``strategy_info["design"]``): ``b_z`` (the throttle model sampled at the run's control
    period), the feedforward compensator's kind and the observer zero ``a_o`` the modified
    search chose.
    """
    from tuken.run import load_campaign_results
    d = load_campaign_results(book_cache_name("one-shot"))
    des = [r["strategy_info"]["design"] for r in d["runs"] if "design" in r["strategy_info"]]
    # every zero of each design's B(z); the largest modulus decides "inside the unit circle"
    zsets = [np.roots(x["b_z"]) if len(x["b_z"]) > 1 else np.array([]) for x in des]
    zeros = np.array([z[np.argmax(np.abs(z))].real if z.size else np.nan for z in zsets])
    a_o = np.array([x["a_o"] for x in des])
    n_cancel = sum(x["feedforward"]["kind"] == "cancellation" for x in des)
    n_inside = int(sum(bool(z.size) and bool(np.all(np.abs(z) < 1)) for z in zsets))
    zr = ", ".join(f"{z:.2f}" for z in zeros)
    nd = len(des)
    zrange = (reference.claim("feedforward_zero_min"), reference.claim("feedforward_zero_max"))
    orange = (reference.claim("observer_zero_min"), reference.claim("observer_zero_max"))
    rows = [
        Comparison("Section 6.1", "tests with every zero of B(z) inside the unit circle (of 10)", 10.0,
                   float(n_inside), 0.5, unit="tests",
                   reason=f"zeros of B(z): {zr}; not true by construction in this configuration: a sampled "
                          "second-order model's zero is always inside, but the listing's search also selects "
                          "models with continuous zeros (3 and 6), which can sample outside"),
        Comparison("Section 6.1", "tests with the perfect-cancellation feedforward (of 10)", 10.0, float(n_cancel),
                   0.5, unit="tests", reason="feedforward kind of each stored design"),
        # the text states ranges ("between 0.3 and 0.8", "0.3-0.5"): each end of the designs' spread is
        # scored against the printed range (distance outside it), not against one end as a point value
        Comparison("Section 6.1", "smallest |zero of B(z)| (text: zeros between 0.3 and 0.8)",
                   reference.claim("feedforward_zero_min"), float(np.nanmin(np.abs(zeros))), 0.05,
                   printed_range=zrange,
                   reason=f"largest-modulus zero of B(z) of each of the {nd} designs: {zr}; scored as the range "
                          "0.3-0.8"),
        Comparison("Section 6.1", "largest |zero of B(z)|", reference.claim("feedforward_zero_max"),
                   float(np.nanmax(np.abs(zeros))), 0.05, printed_range=zrange,
                   reason="as above; scored as the range 0.3-0.8"),
        Comparison("Section 6.1", "smallest observer zero a_o of the ten designs (text: 0.3-0.5)",
                   reference.claim("observer_zero_min"), float(a_o.min()), 0.05, printed_range=orange,
                   reason="the listing's observer rule: a_o = 0 for first order, the desired pole for second "
                          "order, the search from 0 for third order; scored as the range 0.3-0.5"),
        Comparison("Section 6.1", "largest observer zero a_o of the ten designs", reference.claim("observer_zero_max"),
                   float(a_o.max()), 0.05, printed_range=orange, reason="as above; scored as the range 0.3-0.5"),
    ]
    return ComparisonTable(f"Section 6.1: the one-shot designs ({SCORED_CONFIG} configuration, physical cell, "
                           f"{nd} of 10 seeds designed)", tuple(rows),
                           note="counts: tolerance half a test, consistent within one; zero and observer ranges: "
                                "tolerance 0.05, consistent within 0.10")


# ----------------------------------------------------------------------------- Tables 6.8-6.11
def _b3_scatter(btab: str, key: str) -> float:
    rows = _b_rows(btab, 3)
    if key in ("K", "xi", "omega_n"):
        vals = [_derived(r["a_1"], r["a_2"], r["b_2"])[key] for r in rows]
    else:
        vals = [r[key] for r in rows]
    mu = float(np.mean(vals))
    return max(abs(v - mu) for v in vals)


def _derived(a1, a2, b2) -> dict:
    return {"K": b2 / a2, "xi": a1 / (2 * math.sqrt(a2)), "omega_n": math.sqrt(a2)}


def _band_table(tab: str, btab: str, delay_key: str, attr: str, name: str, derived: bool,
                cell: str = "physical") -> ComparisonTable:
    bands = gain_scheduling_bands(SEED, cell)
    rows = []
    keys = ("K", "xi", "omega_n") if derived else ("T", "a_1", "a_2", "b_1", "b_2", "SSE")
    for pr, bt in zip(reference.load(tab).as_dicts(), bands):
        c = getattr(bt, attr).candidate(3)
        cd = _coef_dict(c)
        cd.update(_derived(cd["a_1"], cd["a_2"], cd["b_2"]))
        for key in keys:
            pkey = delay_key if key == "T" else key
            p = pr[pkey]
            tol = max(_b3_scatter(btab, "T_f" if key == "T" else key), _hu(p))
            extra = ""
            if tab == "6.11" and key == "omega_n" and pr["speed_high"] == 2200:
                extra = "; the printed 1.442 is a misprint (sqrt(5.99) = 2.447, errata)"
            tol, note = capped(tol, p)
            rows.append(Comparison(f"Table {tab}", f"{name} {pr['speed_low']}-{pr['speed_high']} rpm: "
                                   f"{'delay ' + delay_key if key == 'T' else key}", p, cd[key], tol,
                                   unit="s" if key == "T" else "",
                                   reason=f"model 3 of band {bt.centre_rpm:.0f} rpm, gain-scheduling "
                                          f"preparation seed {SEED}, {cell} cell" + extra + note))
    what = "K, damping, natural frequency" if derived else "model-3 parameters"
    on = "" if cell == "physical" else f" on the {cell} cell"
    return ComparisonTable(f"Table {tab}: {name} {what} per speed band, printed vs simulated{on} (seed {SEED})",
                           tuple(rows),
                           note=f"one gain-scheduling preparation on the simulated {cell} test cell, seed {SEED}; "
                                f"tolerance: the scatter of the dissertation's idle model-3 tests (Table {btab}) "
                                "about their mean (capped); consistent within twice")


def table_6_8() -> ComparisonTable:
    """Table 6.8: throttle-torque model 3 per band (gain-scheduling preparation, seed 0)."""
    return _band_table("6.8", "B.1", "T_f", "ident_throttle", "throttle-torque", False)


def table_6_9() -> ComparisonTable:
    """Table 6.9: speed-torque model 3 per band (seed 0)."""
    return _band_table("6.9", "B.2", "T_d", "ident_speed", "speed-torque", False)


def table_6_10() -> ComparisonTable:
    """Table 6.10: throttle-torque K, damping, w_n per band (seed 0)."""
    return _band_table("6.10", "B.1", "T_f", "ident_throttle", "throttle-torque", True)


def table_6_11() -> ComparisonTable:
    """Table 6.11: speed-torque K, damping, w_n per band (seed 0)."""
    return _band_table("6.11", "B.2", "T_d", "ident_speed", "speed-torque", True)


# ----------------------------------------------------------------------------- Fig 6.5
def fig_6_5_claims() -> ComparisonTable:
    """Section 6.1 on Fig 6.5: converged in < 250 samples, at three seconds (seed 0, model 2)."""
    cv = convergence()
    rows = [
        Comparison("Section 6.1", "samples until the model-2 estimates converge (claim: fewer than 250)",
                   reference.claim("convergence_samples_max"), float(cv.converged_samples), 50.0, unit="samples",
                   fixed_status="reproduced" if cv.converged_samples < 250 else None,
                   reason=f"U-D RLS, forgetting 1, throttle record seed {SEED}: every parameter within "
                          f"{cv.tolerance:.0%} of its final value from then on; the claim is an upper bound, "
                          "so any count below 250 reproduces it"),
        Comparison("Section 6.1", "time after the step at which the estimates have converged",
                   reference.claim("convergence_time_s"), cv.converged_s, 1.0, unit="s",
                   reason="same run"),
    ]
    return ComparisonTable("Fig 6.5: convergence of the one-shot estimates (seed 0)", tuple(rows),
                           note="tolerance one second (50 samples), consistent within two")


TABLES = {
    "table6.1-cell-models": table_6_1,
    "table6.2-cell-roots": table_6_2,
    "table6.3-cell-models": table_6_3,
    "table6.4-cell-roots": table_6_4,
    "table6.1-6.3-selection": selected_models,
    "fig6.5-convergence": fig_6_5_claims,
    "table6.5-one-shot": table_6_5,
    "table6.6-one-shot-cancel": table_6_6,
    "table6.7-gain-scheduling": table_6_7,
    "sec6.1-6.2-valid-tests": valid_counts,
    "sec6.1-one-shot-designs": one_shot_designs,
    "table6.8-bands-throttle": table_6_8,
    "table6.9-bands-speed": table_6_9,
    "table6.10-bands-throttle-derived": table_6_10,
    "table6.11-bands-speed-derived": table_6_11,
}


def band_recovery(cell: str = "identified") -> tuple:
    """Tables 6.8 and 6.9 recovered by the band step tests on a cell (default: the identified
    cell, whose band dynamics *are* those tables): ``(ComparisonTable 6.8, ComparisonTable 6.9)``.

    The same calls as ``GainScheduling.prepare`` (seed 0, with measurement noise), model 3
    fitted to each record; tolerance the dissertation's own test-to-test scatter (Tables
    B.1/B.2), as for the physical cell.  On the identified cell a miss is the noise of one
    step test (or a model the search trades a delay for), not a property of the dynamics.
    """
    return (_band_table("6.8", "B.1", "T_f", "ident_throttle", "throttle-torque", False, cell),
            _band_table("6.9", "B.2", "T_d", "ident_speed", "speed-torque", False, cell))


# group-level classifications (simulated-cell rows, by construction, borderline) for direct calls too
from ._rules import scored_tables  # noqa: E402

TABLES = scored_tables(TABLES, globals())
