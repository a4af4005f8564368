"""Chapter 6 on both simulated cells, and the names of the cached campaigns Chapter 6 reads.

:func:`cells_side_by_side` sets every regression mean of Tables 6.5-6.7, 6.12 and 6.13 on the
physical and the identified cell beside the printed one; :func:`adaptive_share` and
:func:`adaptive_report` say how often the adaptive regulator ran on its own estimate.
:mod:`tuken.reproduce.ch6_2_adaptive_comparison` re-exports all of it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache, lru_cache

import numpy as np

from .. import reference

__all__ = ["CAMPAIGNS", "ADAPTIVE", "ADAPTIVE_NO_LOSS", "CELLS", "MEAN_SDS", "cells_side_by_side", "SideBySide",
           "SUMMARY_CAMPAIGNS", "campaign_verdicts", "result_summary",
           "SideBySideRow", "adaptive_share", "adaptive_report"]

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


@cache
def _cache(name: str, cell: str = "physical", config: str | None = None) -> dict:
    """A cached campaign by its short name (``"one-shot"``, ``"fixed_prefilter6.5"``): the
    scored tables read the physical cell under the listing's configuration
    (:data:`tuken.reproduce.ch6_1_runs.SCORED_CONFIG`; ``config`` None)."""
    from ..run import load_campaign_results
    from .ch6_1_runs import SCORED_CONFIG, book_cache_name
    return load_campaign_results(book_cache_name(name, cell, SCORED_CONFIG if config is None else config))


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

    def select(self, *prefixes: str) -> SideBySide:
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


# ----------------------------------------------------------------------------- the result, in words
#: the campaigns of the summary: (cache name, what it is, the dissertation's count or claim)
SUMMARY_CAMPAIGNS = (
    ("one-shot", "one-shot self-tuning (Section 6.1)", "no_cancel_valid_tests"),
    ("one-shot-cancel", "one-shot with zero cancellation (Section 6.1)", "zero_cancel_valid_tests"),
    ("gain-scheduling", "gain scheduling (Section 6.2)", "gain_schedule_valid_tests"),
    (ADAPTIVE, "the adaptive regulator, with the serial-line losses (Section 6.3)", "adaptive_valid_tests"),
    ("fixed", "the fixed controller at 1.45 rad/s (Section 6.5)", "every test of Tuken et al. [1] valid"),
    ("fixed_prefilter6.5", "the fixed controller at 6.5 rad/s (Section 6.6)", "its one test unstable"),
    ("one-shot_prefilter6.5", "one-shot at 6.5 rad/s (Section 6.6)", "its one test valid"),
)


def _printed_count(claim: str) -> str:
    """The dissertation's count (a claim of :mod:`tuken.reference`) or its words."""
    if " " in claim:
        return claim
    return f"{int(reference.claim(claim))} of 10 valid"


def _stop_kind(reason: str) -> str:
    """A run's first reason in a few words: why it stopped, or the Table 5.1 item it missed."""
    r = reason.split(": ", 1)[1] if reason.startswith("run stopped") else reason
    for key, what in (("unstable", "went unstable"), ("implausible torque", "hit the torque rail"),
                      ("actuator position differs", "lost actuator steps"), ("limit switch", "hit the limit switch"),
                      ("preparation failed", "found no usable model"), ("safety stop", "was stopped by the cell")):
        if key in r:
            return what
    return "missed " + r.split(" = ")[0] if " = " in r else r[:40]


def campaign_verdicts(name: str, cell: str = "physical", config: str | None = None) -> dict:
    """What a cached campaign gave: ``n``, ``valid``, ``completed`` and ``why`` (kind of failure ->
    count over the invalid runs, :func:`_stop_kind` of each run's first reason); None if not cached."""
    try:
        d = _cache(name, cell, config)
    except FileNotFoundError:
        return None
    why: dict = {}
    for r in d["runs"]:
        if not r["valid"] and r["reasons"]:
            k = _stop_kind(r["reasons"][0])
            why[k] = why.get(k, 0) + 1
    nv, nc, n = _valid_of(d)
    return {"n": n, "valid": nv, "completed": nc, "why": dict(sorted(why.items(), key=lambda kv: -kv[1]))}


def result_summary(names=None, config: str | None = None) -> str:
    """The Chapter 6 result in a few sentences of Markdown, from the results cache: per campaign the
    valid tests on the physical and on the identified cell, the dissertation's count, and why the
    invalid runs were invalid.  Every number is computed here (the book shows this text as it is).

    Parameters
    ----------
    names : sequence of str, optional
        Cache names (default: all of :data:`SUMMARY_CAMPAIGNS`).
    config : str, optional
        The strategies' configuration (default: the scored one, the listing's).

    Returns
    -------
    str
    """
    from .ch6_1_runs import SCORED_CONFIG
    cfg = SCORED_CONFIG if config is None else config
    rows = [r for r in SUMMARY_CAMPAIGNS if names is None or r[0] in names]
    lines = []
    for name, what, printed in rows:
        parts = []
        for cell in CELLS:
            v = campaign_verdicts(name, cell, cfg)
            if v is None:
                parts.append(f"not run on the {cell} cell")
                continue
            txt = f"{v['valid']} of {v['n']} valid on the {cell} cell"
            if v["why"]:
                txt += " (the others " + ", ".join(f"{k}: {c}" for k, c in v["why"].items()) + ")"
            parts.append(txt)
        lines.append(f"- **{what}**: " + "; ".join(parts) + f". The dissertation: {_printed_count(printed)}.")
    return "\n".join(lines)
