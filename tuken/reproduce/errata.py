"""Errata and discrepancies of Tuken (1991), each with its evidence computed by ``tuken`` code.

The book's errata page (``notebooks/errata.ipynb``) is generated from this module. Each
:class:`Erratum` says *where* (section, equation, table or listing line of the seed text
``000_e9f129a275f5b287.txt``), *what is printed*, *what holds instead*, and which kind of
error it is:

``misprint``
    a typo: a sign, a digit, a cross-reference or a formula printed wrongly while the
    surrounding work used the right one;
``does not follow``
    a printed number that cannot be obtained from the inputs the dissertation states for it;
``claim does not hold``
    a statement of the running text that the dissertation's own data (or a computation on
    them) contradicts;
``listing vs text``
    the Fortran listing of Appendix C does something other than the text says (the printed
    numbers usually follow the listing);
``listing error``
    a slip inside the listing itself (wrong index, swapped branch, lost operator).

An erratum whose ``evidence`` names a function of this module has computed evidence: the
function returns a small :class:`Evidence` object (named values, a conclusion, ``.holds``
telling whether the erratum is confirmed) or a :class:`~tuken.scorecard.ComparisonTable`.
Errata without a function (``evidence=None``) are textual: the erratum quotes the text or
the listing and nothing can be computed.

Printed values come only from :mod:`tuken.reference` and appear labelled as *printed*; every
other number is computed here or by the package layers (design, ident, epa, plant, strategies).
The findings were recorded by the engineers who built each layer: ``book/findings/findings_*.md``.

:data:`TABLES` registers the numeric comparisons (printed vs recomputed) for the scorecard.
"""
from __future__ import annotations

import html
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .. import reference as ref
from ..comparison import Comparison, ComparisonTable
from ..reference import format_value as _fmt

__all__ = ["KINDS", "CHAPTERS", "Erratum", "Evidence", "ERRATA", "TABLES", "errata", "by_id", "evidence",
           "summary", "ErrataSummary", "counts_by_kind"]

KINDS = ("misprint", "does not follow", "claim does not hold", "listing vs text", "listing error")
CHAPTERS = {"3": "Chapter 3: system modelling", "4": "Chapter 4: parameter estimation",
            "5": "Chapter 5: controller design", "6": "Chapter 6: results",
            "A": "Appendix A: regression equations", "B": "Appendix B: tabulated data",
            "C": "Appendix C: the Fortran listings"}


# ----------------------------------------------------------------------------- result objects
@dataclass(frozen=True, repr=False)
class Evidence:
    """Computed evidence for one erratum.

    ``values``: ordered (name, value) pairs (printed values are labelled "printed" in the name);
    ``holds``: True when the computation confirms the erratum; ``conclusion``: one sentence.
    """

    title: str
    values: tuple
    conclusion: str
    holds: bool = True

    def __getitem__(self, name):
        for k, v in self.values:
            if k == name:
                return v
        raise KeyError(f"{self.title}: no value {name!r}; have {[k for k, _ in self.values]}")

    def to_text(self) -> str:
        w = max(len(k) for k, _ in self.values) if self.values else 0
        lines = [self.title] + [f"  {k:<{w}} : {_fmt(v)}" for k, v in self.values]
        lines.append(("confirmed: " if self.holds else "NOT confirmed: ") + self.conclusion)
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_text()

    __repr__ = __str__

    def _repr_html_(self) -> str:
        rows = "".join(f"<tr><td>{html.escape(k)}</td><td style='text-align:right'>{html.escape(_fmt(v))}</td></tr>"
                       for k, v in self.values)
        mark = "confirmed" if self.holds else "NOT confirmed"
        return (f"<div><p><b>{html.escape(self.title)}</b></p><table class='table'><tbody>{rows}</tbody></table>"
                f"<p><em>{mark}:</em> {html.escape(self.conclusion)}</p></div>")


@dataclass(frozen=True)
class Erratum:
    """One erratum: ``id`` (e.g. "E6.3"), ``chapter`` (key of :data:`CHAPTERS`), ``where``,
    ``kind`` (one of :data:`KINDS`), ``summary`` (one line), ``printed``, ``holds`` (what is
    true instead), ``evidence`` (name of an evidence function of this module, or None for a
    textual erratum), ``finding`` (where it was recorded)."""

    id: str
    chapter: str
    where: str
    kind: str
    summary: str
    printed: str
    holds: str
    evidence: str | None = None
    finding: str = ""

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"{self.id}: kind must be one of {KINDS}, got {self.kind!r}")
        if self.chapter not in CHAPTERS:
            raise ValueError(f"{self.id}: chapter must be one of {tuple(CHAPTERS)}, got {self.chapter!r}")

    def compute(self):
        """Run the evidence function (None for a textual erratum)."""
        return None if self.evidence is None else globals()[self.evidence]()

    def to_markdown(self) -> str:
        ev = f"`tuken.reproduce.errata.{self.evidence}()`" if self.evidence else "textual (nothing to compute)"
        return (f"**{self.id}** ({self.kind}), {self.where}. {self.summary}\n\n"
                f"* printed: {self.printed}\n* holds instead: {self.holds}\n* evidence: {ev}"
                + (f"\n* recorded in: {self.finding}" if self.finding else ""))


# ----------------------------------------------------------------------------- helpers
def _a(tau: float, h: float = 0.2) -> float:
    return math.exp(-h / tau)


def _add(*polys):
    n = max(len(p) for p in polys)
    return sum(np.pad(np.asarray(p, float), (n - len(p), 0)) for p in polys)


def _hu(v) -> float:
    return ref.half_unit(v)


def _match_roots(computed, printed):
    best = min(itertools.permutations(range(len(computed))),
               key=lambda perm: sum(abs(computed[p] - printed[i]) for i, p in enumerate(perm)))
    return [(printed[i], computed[p]) for i, p in enumerate(best)]


_CASE = {1: (1, 1), 2: (2, 1), 3: (2, 2), 4: (3, 1), 5: (3, 2), 6: (3, 3)}


def _case_polys(d):
    n, m = _CASE[d["case"]]
    return [d[f"b_{i}"] for i in range(1, m + 1)], [1] + [d[f"a_{i}"] for i in range(1, n + 1)]


# ============================================================================= Chapter 3
def evidence_table_3_1() -> ComparisonTable:
    """Table 3.1: the SI column recomputed from the English units (exact conversion factors)."""
    factor = {("in", "mm"): 25.4, ("in^3", "cm^3"): 16.387064, ("ft-lb", "N-m"): 1.3558179483,
              ("BHP", "kW"): 0.745699872, ("lb", "kg"): 0.45359237, ("in/s", "cm/s"): 2.54, ("in", "cm"): 2.54}
    rows = []
    for d in ref.load("3.1").as_dicts():
        if d["value_si"] is None:
            continue
        conv = d["value"] * factor[d["unit"], d["unit_si"]]
        f = factor[d["unit"], d["unit_si"]]
        rows.append(Comparison("Table 3.1", f"{d['item']} ({d['group']}): {d['value']} {d['unit']} in {d['unit_si']}",
                               d["value_si"], conv, _hu(d["value_si"]), reach=_hu(d["value"]) * f + _hu(d["value_si"]),
                               unit=d["unit_si"], reason="exact conversion; consistent: within the rounding of both "
                                                         "printed values"))
    return ComparisonTable("Table 3.1: SI values vs the converted English values", tuple(rows))


def evidence_eq_3_5() -> Evidence:
    """Eq 3.5 (firing delay 45/N s for a four-stroke four-cylinder engine) vs the identified delays."""
    from ..plant import firing_delay_s
    t8, t9 = ref.load("6.8"), ref.load("6.9")
    speeds = [0.5 * (d["speed_low"] + d["speed_high"]) for d in t8.as_dicts()]
    eq35 = [firing_delay_s(n) for n in speeds]
    d8 = [d["T_f"] for d in t8.as_dicts()]
    d9 = [d["T_d"] for d in t9.as_dicts()]
    vals = (("band centre speeds [rpm]", tuple(speeds)), ("Eq 3.5 delay [s]", tuple(eq35)),
            ("printed Table 6.8 throttle delay [s]", tuple(d8)), ("printed Table 6.9 speed delay [s]", tuple(d9)),
            ("ratio identified / Eq 3.5 (min)", min(min(d8), min(d9)) / max(eq35)))
    holds = bool(np.all(np.diff(eq35) < 0) and min(min(d8), min(d9)) > 5 * max(eq35) and d8[-1] > d8[0])
    return Evidence("Eq 3.5 vs Tables 6.8-6.9", vals,
                    "Eq 3.5 falls with speed and is 10x smaller than the identified delays, which rise with "
                    "speed; the identified delay is not the firing delay.", holds)


def evidence_eq_3_1_3_4_signs() -> Evidence:
    """Eqs 3.1-3.4 as printed: static fuel q = K_m x with x from the printed force balance."""
    from ..plant import load_calibrated
    p = load_calibrated()
    w = np.array([1000.0, 1500.0, 2000.0]) * 2 * math.pi / 60 * p.gov_gear
    xa = 0.0
    # printed: K x = m r0 w^2 - K_l x_a - A K_t w + F_0 (lam -> 0), q = K_m x
    x = (p.gov_m_kg * p.gov_r0_m * w ** 2 - p.gov_kl_n_in * xa - p.gov_area_m2 * p.gov_kt_pa_s * w + p.gov_f0_n) / p.gov_k_n_m
    q_printed = p.gov_km_mm3_m * x
    q_model = p.gov_km_mm3_m * (p.gov_x_max_m - x)
    vals = (("engine speed [rpm]", (1000, 1500, 2000)), ("valve travel x [mm]", tuple(1e3 * x)),
            ("fuel, printed q = K_m x", tuple(q_printed)), ("fuel, q = K_m (x_max - x)", tuple(q_model)))
    holds = bool(np.all(np.diff(q_printed) > 0) and np.all(np.diff(q_model) < 0))
    return Evidence("Eqs 3.1-3.4 with the calibrated governor constants", vals,
                    "with the printed signs fuel rises with speed (positive feedback); reading x as travel "
                    "toward shut-off restores governing action.", holds)


def evidence_ff_gain_trend() -> Evidence:
    """Tables 6.10/6.11 against the governor of Eqs 3.1-3.4: the speed/throttle gain ratio over the bands.

    In the static balance of Eqs 3.1-3.3 (valve travel ``x`` toward shut-off, finding E3.2),
    ``K_eff x = m r w^2 - K_l x_a - A K_t w + F_0`` with ``K_eff = K - m lam w^2``, the speed and
    throttle sensitivities of ``x`` share the factor ``1/K_eff`` and the torque per unit of
    fuel, so their ratio is ``(2 m r0 w - A K_t + 2 m lam w x) / K_l``: with the printed constants
    all positive it grows at least in proportion to the speed ``w``.  That ratio is what the
    feedforward compensator has to supply per rpm (counts/rpm, Sec 5.5).
    """
    t10, t11 = ref.load("6.10").as_dicts(), ref.load("6.11").as_dicts()
    centres = [0.5 * (d["speed_low"] + d["speed_high"]) for d in t10]
    ratio = [s_["K"] / t_["K"] for t_, s_ in zip(t10, t11)]
    from ..run import load_campaign_results
    from ..strategies.scheduling import dc_gain
    # the physical cell under the robust configuration, as the scored Chapter 6 tables
    designs = load_campaign_results("gain-scheduling_robust")["runs"][0]["strategy_info"]["designs"]
    cell = [abs(dc_gain(d["feedforward"]["num"], d["feedforward"]["den"])) for d in designs]
    printed_growth = ratio[-1] / ratio[0]
    bound = centres[-1] / centres[0]
    vals = (("band centre speeds [rpm]", tuple(centres)),
            ("printed Table 6.11 K / Table 6.10 K", tuple(ratio)),
            ("printed growth, last band / first", printed_growth),
            ("Eqs 3.1-3.4 lower bound (speed ratio)", bound),
            ("simulated cell, seed 0: feedforward DC gain [counts/rpm]", tuple(cell)),
            ("simulated cell growth", cell[-1] / cell[0]))
    holds = bool(printed_growth < bound and ratio[1] < ratio[0] * centres[1] / centres[0]
                 and cell[-1] / cell[0] >= 0.95 * bound)
    return Evidence("Tables 6.10-6.11 vs the governor of Eqs 3.1-3.4", vals,
                    "the printed band gains need a speed/throttle gain ratio that grows 1.30x from 1300 to 2100 rpm "
                    "(and not at all over the first three bands); a governor of Eqs 3.1-3.4 with constant positive "
                    "parameters makes it grow at least 1.62x, as the simulated cell built on it does. Parameters "
                    "that vary with speed, or the dynamometer controller (Sec 6.2), are outside this bound.", holds)


# ============================================================================= Chapter 4
def evidence_pmf_noise() -> Evidence:
    """Sec 4.2 'PMF is immune to zero-mean noise' vs Table 4.2 and a seeded run (N = 2000, seed 0)."""
    from ..ident import table_4_2_experiment
    t = ref.load("4.2")
    b0, b80 = t.row(method="CMI", NSR=0)["b_1"], t.row(method="CMI", NSR=80)["b_1"]
    run = table_4_2_experiment(80, n_samples=2000, seed=0, methods=("pmf", "srivc"))
    truth = float(run.truth[2])
    vals = (("printed CMI b1 at 0 % NSR [1e-3]", b0), ("printed CMI b1 at 80 % NSR [1e-3]", b80),
            ("printed change [%]", 100 * (b80 / b0 - 1)),
            ("true b1 [1e-3]", 1e3 * truth), ("PMF least squares b1 at 80 % [1e-3]", 1e3 * run.estimates["pmf"][2]),
            ("SRIVC b1 at 80 % [1e-3]", 1e3 * run.estimates["srivc"][2]))
    holds = bool(b80 / b0 < 0.85 and run.estimates["pmf"][2] < 0.5 * truth)
    return Evidence("PMF least squares under white output noise (Table 4.2 set-up)", vals,
                    "the printed table itself loses 22 % of b1 at 80 % NSR, and PMF least squares is an "
                    "equation-error estimator with an asymptotic bias; only an instrumental-variable "
                    "version (SRIVC) stays unbiased.", holds)


def evidence_cmi_zero_row() -> Evidence:
    """Table 4.2 CMI 0 % row equals Eq 4.20 exactly; the listing's ZOH filters do not give that."""
    from ..ident import table_4_2_experiment
    run = table_4_2_experiment(0, n_samples=2000, seed=0, methods=("pmf-zoh", "pmf"))
    row = ref.load("4.2").row(method="CMI", NSR=0)
    zoh, foh = run.estimates["pmf-zoh"], run.estimates["pmf"]
    vals = (("printed CMI 0 % a1", row["a_1"]), ("printed CMI 0 % b1 [1e-3]", row["b_1"]),
            ("ZOH filters (listing) a1", zoh[0]), ("ZOH filters (listing) b1 [1e-3]", 1e3 * zoh[2]),
            ("FOH filters a1", foh[0]), ("FOH filters b1 [1e-3]", 1e3 * foh[2]))
    holds = bool(abs(zoh[2] * 1e3 - row["b_1"]) > 10 * _hu(row["b_1"]) and abs(foh[2] * 1e3 - row["b_1"]) <= 3 * _hu(row["b_1"]))
    return Evidence("Table 4.2, noise-free row", vals,
                    "the exact row is what FOH (or SRIVC) gives; the listing's ZOH output filters are 3 % low "
                    "on b1 even without noise, so the printed row was not produced with them.", holds)


def evidence_table_4_3_sse() -> Evidence:
    """Tables 4.2 vs 4.3: SSE for comparable parameter errors (printed data only)."""
    t2, t3 = ref.load("4.2"), ref.load("4.3")
    r2 = t2.row(method="CMI", NSR=50)
    rows3 = [d for d in t3.as_dicts() if d["NSR"] == 50]
    true = t2.row(method="CMI", NSR=0)
    err2 = abs(r2["b_1"] / true["b_1"] - 1)
    sse3 = [d["SSE"] for d in rows3]
    err3 = [abs(d["b_1"] / true["b_1"] - 1) for d in rows3]
    vals = (("printed Table 4.2 CMI 50 %: b1 error [%]", 100 * err2), ("printed Table 4.2 CMI 50 %: SSE", r2["SSE"]),
            ("printed Table 4.3 50 %: b1 errors [%]", tuple(100 * np.array(err3))), ("printed Table 4.3 50 %: SSE", tuple(sse3)),
            ("SSE ratio 4.3 / 4.2 (min)", min(sse3) / r2["SSE"]))
    holds = bool(min(sse3) / r2["SSE"] > 10)
    return Evidence("Table 4.3 vs Table 4.2 SSE", vals,
                    "for parameter errors of the same size the SSEs differ by 10-1000x: the two tables cannot "
                    "share one SSE definition and record length, and neither is stated.", holds)


def evidence_delay_grid() -> Evidence:
    """Sec 4.4.1 (30 delays 'between 0 and 0.6 s') vs the listing's grid T_d = k h, k = 1..30."""
    from ..ident import identify_step, step_record
    d = ref.load("6.1").row(case=2)
    num, den = _case_polys(d)
    y = step_record(num, den, d["T_f"], amplitude=100, noise_std=0.0)
    res = identify_step(y, 100, models=(2,), method="pmf-1991", refine_delay=False)
    g = np.asarray(res.delay_grid_s, float)
    vals = (("grid points", len(g)), ("first delay [s]", g[0]), ("last delay [s]", g[-1]),
            ("zero delay on the grid", bool(np.any(np.isclose(g, 0.0)))))
    holds = bool(len(g) == 30 and np.isclose(g[0], 0.02) and np.isclose(g[-1], 0.60))
    return Evidence("the one-shot delay grid of parest/tmodel* (tuken.ident, method 'pmf-1991')", vals,
                    "the listing searches 0.02-0.60 s in 0.02 s steps (no zero delay), and its error window "
                    "250+k..470 shrinks with the delay; the text's J = sum over 250 samples is not what it sums.", holds)


# ============================================================================= Chapter 5
def evidence_eq_5_3() -> Evidence:
    """Eq 5.3 as printed (sum of products in the denominator) vs r^2 of tuken.epa.regression."""
    from ..epa import regression
    rng = np.random.default_rng(0)
    x = np.linspace(0.0, 100.0, 200)
    y = 0.97 * x + 2.0 + rng.normal(0.0, 3.0, x.size)
    dx, dy = x - x.mean(), y - y.mean()
    r2_printed_formula = float(np.sum(dx * dy) ** 2 / np.sum(dx ** 2 * dy ** 2))
    r2 = regression(x, y).r2
    vals = (("r^2, tuken.epa.regression", r2), ("r^2, Eq 5.3 as printed", r2_printed_formula),
            ("r^2, Eq 5.3 corrected (product of sums)", float(np.sum(dx * dy) ** 2 / (np.sum(dx ** 2) * np.sum(dy ** 2)))))
    holds = bool(r2_printed_formula > 1 and 0.9 < r2 <= 1)
    return Evidence("Eq 5.3 on 200 seeded points (y = 0.97x + 2 + N(0, 3), seed 0)", vals,
                    "the printed denominator sum (x-x̄)^2 (y-ȳ)^2 makes r^2 exceed 1 (here by two orders of "
                    "magnitude); the coefficient of determination needs sum(x-x̄)^2 * sum(y-ȳ)^2.", holds)


def evidence_table_5_1() -> ComparisonTable:
    """Table 5.1 SE limits vs 13 % / 8 % of the maxima (tuken.reproduce.ch5_1_epa_cycle)."""
    from .ch5_1_epa_cycle import table_5_1_limits
    t = table_5_1_limits()
    t31 = ref.load("3.1")
    extra = (Comparison("Table 5.1", "torque SE limit = 13 % of Table 3.1's 230 ft-lb",
                        t.rows[0].printed, 0.13 * t31.row(item="maximum_torque")["value"], 0.05, unit="ft-lb",
                        reason="Table 3.1's maximum torque gives 29.9, not 28.0"),
             Comparison("Table 5.1", "power SE limit = 8 % of Table 3.1's 78 bhp",
                        t.rows[1].printed, 0.08 * t31.row(item="maximum_power")["value"], 0.05, unit="bhp",
                        reason="6.24, not 6.4"))
    return ComparisonTable("Table 5.1: SE limits from their stated bases", tuple(t.rows) + extra)


def evidence_control_period() -> Evidence:
    """Sec 5.6 (period 0.15-0.30 s) vs ONESHOT's KDEL/FSAMPLE table (tuken.strategies.control_timing)."""
    from ..strategies import control_timing
    periods = {kp: 1.0 / control_timing(kp)[0] for kp in range(6, 30)}
    vals = (("delay steps KP", "6..29"), ("shortest period [s]", min(periods.values())),
            ("longest period [s]", max(periods.values())), ("printed range [s]", "0.15 .. 0.30"))
    holds = bool(min(periods.values()) < 0.15 and max(periods.values()) < 0.30)
    return Evidence("one-shot control period over the listing's table", vals,
                    "the table gives 4-7 Hz, 0.143-0.25 s; no entry gives 0.30 s.", holds)


def evidence_safe_plant() -> Evidence:
    """Eqs 5.23-5.25/5.31: ENGINE's plant vs the ZOH of Eq 4.35 (tuken.design.safe_plant)."""
    from ..design import safe_controller, safe_plant
    be, ae = safe_plant("engine")
    bz, az = safe_plant("eq4.35")
    g = ref.load("eq4.35")
    gu, gd = g.row(name="G_L/u"), g.row(name="G_L/S_ref")
    eq531 = ref.equation("5.31")
    c = np.array(eq531["num"], float) / np.array(eq531["den"], float)
    s_engine, s_zoh = safe_controller("engine").S, safe_controller("eq4.35").S
    vals = (("ENGINE b1, b2 (listing)", tuple(be)), ("ZOH of Eq 4.35 b1, b2", tuple(bz)),
            ("ratio b (listing / ZOH)", tuple(be / bz)), ("implied throttle gain", gu["num"][0] * float(np.mean(be / bz))),
            ("printed Eq 4.35 throttle gain", gu["num"][0]), ("a1, a2 listing - ZOH", tuple(ae[1:] - az[1:])),
            ("Eq 5.31 as a constant (printed num/den)", tuple(c)), ("4.15/5.55", gd["num"][0] / gu["num"][0]),
            ("S (listing plant)", tuple(s_engine)), ("S (ZOH of Eq 4.35)", tuple(s_zoh)))
    holds = bool(np.allclose(be / bz, 1.016, atol=2e-3) and np.allclose(ae, az, atol=5e-4))
    return Evidence("the safe plant of Eqs 5.23-5.25 and 5.31", vals,
                    "the denominators agree, but the listing's b's are 1.6 % above the ZOH of 5.55/(s^2+...), "
                    "as if the gain were 5.64; Eq 5.31 reduces to the constant 0.7354 (pole and zero cancel).", holds)


def evidence_observer_search() -> Evidence:
    """Sec 5.3 search vs the listing's hard-coded observer, on ENGINE's plant (Eqs 5.23-5.25)."""
    from ..design import pole_placement, safe_plant
    b, a = safe_plant("engine")
    pole = pole_placement(b, a, 0.2, tau=0.25, observer="pole")
    search = pole_placement(b, a, 0.2, tau=0.25, observer="search")
    s_printed = ref.equation("5.24")["num"]
    vals = (("printed Eq 5.24 S", tuple(s_printed)), ("S, observer at the desired pole (control2i)", tuple(pole.S)),
            ("a_o, desired pole", pole.a_o), ("S, Section 5.3 search", tuple(search.S)), ("a_o, search", search.a_o))
    holds = bool(np.max(np.abs(pole.S - np.array(s_printed, float))) < 0.002
                 and np.max(np.abs(search.S - np.array(s_printed, float))) > 0.1)
    return Evidence("observer of the second-order safe controller", vals,
                    "the printed design needs a_o = a (hard-coded in control2i/control2ic/control3ic); the "
                    "search of Section 5.3 stops at a_o = 0 and gives a different S. Only control3i searches.", holds)


def evidence_step7() -> Evidence:
    """Sec 5.3 step 7 (move a_o while the peak control is too large): u/r does not depend on a_o."""
    from scipy.signal import lfilter

    from ..design import pole_placement
    from ..design.dissertation import PLANT_6_1
    b, a = PLANT_6_1
    peaks = []
    for ao in (0.0, 0.3, 0.6):
        d = pole_placement(b, a, 0.2, tau=0.30, observer=float(ao))
        num = np.convolve(a, d.T)
        den = _add(np.convolve(a, d.R), np.convolve(b, d.S))
        u = lfilter(num, den, np.ones(60))
        peaks.append(float(np.max(np.abs(u))))
    vals = (("observer root a_o", (0.0, 0.3, 0.6)), ("peak |u| for a unit reference step", tuple(peaks)))
    holds = bool(np.ptp(peaks) < 1e-6 * max(peaks))
    return Evidence("step 7 of the modified algorithm on the plant of Eq 6.1 (tau = 0.30 s)", vals,
                    "u/r = A T/(A R + B S) = A Bm*/(B+ Am): the observer cancels, so a reference step cannot "
                    "show a smaller control peak for another a_o; only the disturbance response changes.", holds)


def evidence_zero_test() -> Evidence:
    """Secs 5.5.1-5.5.2 state the zero test backwards; tuken.design.zero_test follows the listing."""
    from ..design import safe_plant, zero_test
    b, _ = safe_plant("engine")
    cancel_inside, _ = zero_test(list(b))
    cancel_outside, _ = zero_test([0.05, 0.08])
    vals = (("zero of ENGINE's B(z)", -b[1] / b[0]), ("listing cancels it", cancel_inside),
            ("zero -1.6 (outside)", -0.08 / 0.05), ("listing cancels that", cancel_outside),
            ("text: cancel when no zero inside the unit circle", "would cancel -1.6, keep -0.78"))
    holds = bool(cancel_inside and not cancel_outside)
    return Evidence("feedforward zero test", vals,
                    "the listings cancel a zero inside the unit circle and switch to the safe compensator for "
                    "one outside, which is the only stable choice; the text says the opposite.", holds)


def evidence_ratio_always_stable() -> Evidence:
    """Sec 5.5.1 item 2: Ξ[Gd(s)/Gp(s)] 'always' has stable poles -- not for a non-minimum-phase Gp."""
    from ..design import feedforward
    gp = ([-1.0, 5.0], [1, 3.76, 4.34])
    ff = feedforward(gp, ([4.15], [1, 3.76, 4.34]), 0.2)
    poles = np.roots(ff.den)
    vals = (("Gp(s)", "(-s + 5)/(s^2 + 3.76 s + 4.34)"), ("compensator kind", ff.kind),
            ("largest |pole| of the compensator", float(np.max(np.abs(poles)))), ("stable", ff.stable))
    holds = bool(not ff.stable)
    return Evidence("continuous-ratio feedforward with a right-half-plane zero", vals,
                    "a right-half-plane zero of Gp(s) becomes an unstable pole of Gd/Gp; the claim holds only "
                    "for minimum-phase Gp(s).", holds)


def evidence_rud_vs_eq_5_32() -> Evidence:
    """Sec 5.6 Eq 5.32 vs the listing's rud with forgetting (tuken.ident.UDRLS forms)."""
    from ..ident import UDRLS
    rng = np.random.default_rng(0)
    a = UDRLS(2, p0=10.0, lam=0.95, form="rud")
    b = UDRLS(2, p0=10.0, lam=0.95, form="eq5.32")
    for _ in range(20):
        phi, y = rng.normal(size=2), rng.normal()
        a.update(phi, y)
        b.update(phi, y)
    ratio = float(np.mean(np.diag(b.P) / np.diag(a.P)))
    vals = (("lambda", 0.95), ("mean diag ratio P(Eq 5.32) / P(rud)", ratio),
            ("max |theta difference|", float(np.max(np.abs(a.theta - b.theta)))))
    holds = bool(abs(ratio - 0.95) > 1e-3 or np.max(np.abs(a.theta - b.theta)) > 1e-6)
    return Evidence("rud vs Eq 5.32 with constant forgetting, 20 seeded updates (seed 0)", vals,
                    "the listing applies the discount one step later (its P is Eq 5.32's P divided by lambda); "
                    "they coincide only for lambda = 1.", holds)


# ============================================================================= Chapter 6
def evidence_tau() -> ComparisonTable:
    """Eqs 6.3-6.9 designed with the text's tau = 0.25 s and the listing's 0.30 s (tuken.design)."""
    from ..design import pole_placement
    from ..design.dissertation import PLANT_6_1
    b, a = PLANT_6_1
    band = {"R": 0.01, "S": 0.07, "T": 0.02}   # rounding sensitivity of Eqs 6.3-6.9 (tuken.design.rounding_sensitivity)
    rows = []
    for cancel, eqs in ((True, ("6.3", "6.4", "6.5")), (False, ("6.7", "6.8", "6.9"))):
        for tau in (0.25, 0.30):
            d = pole_placement(b, a, 0.2, tau=tau, cancel_zeros=cancel, observer="pole")
            for eq, name in zip(eqs, ("R", "S", "T")):
                printed = ref.equation(eq)["num"]
                comp = np.asarray(getattr(d, name), float)
                for i, p in enumerate(printed):
                    if (name == "R" and i == 0) or (not isinstance(p, float) and p == 0):
                        continue
                    rows.append(Comparison(f"Eq {eq}", f"{name} coefficient {i} (tau = {tau:.2f} s)", p, float(comp[i]),
                                           band[name], reason=("text's tau" if tau == 0.25 else "listing's tau")
                                           + "; tolerance = how far the 3-decimal plant's rounding moves the "
                                             "design (findings_design)"))
    return ComparisonTable("Eqs 6.3-6.9 with tau = 0.25 s (text) and 0.30 s (ONESHOT listing)", tuple(rows))


def evidence_eq_6_2_6_11() -> Evidence:
    """Eq 6.2 prints (1-a)^2 z^2/(z-a)^2 (improper Bm*); T_c of Eq 6.5 shows (1-a)^2 z was used."""
    tc = ref.equation("6.5")["num"]
    b = ref.equation("6.1")["num"]
    a = _a(0.30)
    t14 = ref.equation("6.14")["num"]
    b10 = ref.equation("6.10")["num"]
    vals = (("printed degree of T_c (Eq 6.5)", len(tc) - 1), ("printed T_c leading coefficient", tc[0]),
            ("(1-a)^2/b1 with a = exp(-0.2/0.3)", (1 - a) ** 2 / b[0]),
            ("printed Eq 6.14 T leading coefficient", t14[0]),
            ("(1-a)^3/B(1) of Eq 6.10 (non-cancelling model)", (1 - a) ** 3 / float(np.polyval(b10, 1))),
            ("(1-a)^3/b1 of Eq 6.10 (Eq 6.11 as printed)", (1 - a) ** 3 / b10[0]))
    holds = bool(len(tc) - 1 == 2 and abs(t14[0] - (1 - a) ** 3 / np.polyval(b10, 1)) < 0.1)
    return Evidence("desired models of Eqs 6.2 and 6.11", vals,
                    "the designs used Bm* = (1-a)^2 z (Eq 5.16) and, for Eqs 6.12-6.17, the non-cancelling "
                    "(1-a)^3 B(z)/(B(1)(z-a)^3) of Eq 5.19, not the printed models.", holds)


def evidence_eq_6_13() -> Evidence:
    """Eq 6.13's z^2 coefficient 46.16: an integrating non-cancelling design has S(1) = T(1)."""
    s = list(ref.equation("6.13")["num"])
    t1 = float(np.polyval(ref.equation("6.14")["num"], 1))
    s_fixed = s.copy()
    s_fixed[1] = 10 * s[1]
    vals = (("printed S(1)", float(np.polyval(s, 1))), ("S(1) with 461.6 for 46.16", float(np.polyval(s_fixed, 1))),
            ("printed T(1) (Eq 6.14)", t1))
    holds = bool(abs(np.polyval(s_fixed, 1) - t1) < 0.05 and abs(np.polyval(s, 1) - t1) > 100)
    return Evidence("Eq 6.13: S(1) = T(1)", vals, "46.16 is a dropped digit of 461.6.", holds)


def evidence_eq_6_12_6_13() -> Evidence:
    """A R + B S for Eqs 6.10, 6.12, 6.13 against (z - a)^3 z^3, read as printed and with E6.3's 461.6.

    The residual of each coefficient is compared with the worst case the printed rounding of
    A, B (Eq 6.10), R (Eq 6.12) and S (Eq 6.13, 461.6 read to one decimal) allows:
    sum |A| h_R + h_A |R| + |B| h_S + h_B |S| (h: half a unit of the printed last digit).
    """
    p = ref.equation("6.10")
    A, B = p["den"], p["num"]
    R, S = list(ref.equation("6.12")["num"]), list(ref.equation("6.13")["num"])
    s_fixed = [float(v) for v in S]
    s_fixed[1] = 10 * float(S[1])
    target = np.polymul(np.poly([_a(0.30)] * 3), [1, 0, 0, 0])
    cl = _add(np.convolve(A, R), np.convolve(B, S))
    cl_fixed = _add(np.convolve(A, R), np.convolve(B, s_fixed))
    h = ref.half_unit
    hA = [0.0] + [h(v) for v in A[1:]]
    hR = [0.0] + [h(v) for v in R[1:]]
    hB = [h(v) for v in B]
    hS = [h(v) for v in S]
    hS[1] = 0.05                         # 461.6: one decimal
    bound = _add(np.convolve(np.abs(A), hR), np.convolve(hA, np.abs(R)), np.convolve(np.abs(B), hS),
                 np.convolve(hB, np.abs(s_fixed)))
    resid = cl_fixed - target
    vals = (("z^4 coefficient, printed R and S (46.16)", float(cl[2])),
            ("z^4 coefficient with 461.6", float(cl_fixed[2])), ("needed for (z-a)^3 z^3", float(target[2])),
            ("residuals with 461.6, z^5 .. z^0", tuple(resid[1:])),
            ("rounding bound of each residual", tuple(bound[1:])),
            ("printed unstable root of R", ref.claim("eq6_12_unstable_root")),
            ("root of the printed R", float(np.real(np.roots(R)[np.argmax(np.abs(np.roots(R)))]))))
    holds = bool(abs(cl[2] - target[2]) > 10 and np.all(np.abs(resid) <= bound))
    return Evidence("Eqs 6.12-6.13 on the plant of Eq 6.10", vals,
                    "as printed, A R + B S misses (z-a)^3 z^3 only through the dropped digit of E6.3; with 461.6 "
                    "every coefficient agrees within the printed rounding, so Eqs 6.12-6.13 do solve the "
                    "pole-placement equation for Eq 6.10 (with the unstable root -14.4 of R).", holds)


def evidence_eq_6_18_6_20() -> Evidence:
    """Eqs 6.18-6.20: first-degree R, S; closed-loop poles with Eq 6.1 and Eq 6.10."""
    R, S, T = (ref.equation(n)["num"] for n in ("6.18", "6.19", "6.20"))
    out = []
    for eq in ("6.1", "6.10"):
        p = ref.equation(eq)
        cl = _add(np.convolve(p["den"], R), np.convolve(p["num"], S))
        out.append(np.sort_complex(np.roots(cl)))
    p1 = ref.equation("6.1")
    cl1 = _add(np.convolve(p1["den"], R), np.convolve(p1["num"], S))
    gain = float(np.polyval(p1["num"], 1) * np.polyval(T, 1) / np.polyval(cl1, 1))
    vals = (("closed-loop poles with Eq 6.10", tuple(out[1])), ("closed-loop poles with Eq 6.1", tuple(out[0])),
            ("static gain with Eq 6.1", gain), ("printed T (Eq 6.20)", tuple(T)),
            ("printed T_c (Eq 6.5)", tuple(ref.equation("6.5")["num"])))
    holds = bool(tuple(T) == tuple(ref.equation("6.5")["num"][:2]) and abs(gain - 1) > 0.05)
    return Evidence("Eqs 6.18-6.20", vals,
                    "neither plant gets (z-a)^n poles or unit gain; T is T_c(z)/z of Eq 6.5, so the equations "
                    "were most likely assembled from the second-order example.", holds)


def evidence_roots_tables() -> ComparisonTable:
    """Tables 6.2/6.4: poles and zeros recomputed from Tables 6.1/6.3 with numpy.roots."""
    half = {-16.0: 0.05, -63.1: 0.05, -99.0: 0.5}
    rows = []
    for roots_id, model_id in (("6.2", "6.1"), ("6.4", "6.3")):
        models = {d["case"]: d for d in ref.load(model_id).as_dicts()}
        for d in ref.load(roots_id).as_dicts():
            num, den = _case_polys(models[d["case"]])
            for kind, coeffs in (("pole", den), ("zero", num)):
                printed = list(d[kind + "s"])
                comp = list(np.roots(np.asarray(coeffs, float))) if len(coeffs) > 1 else []
                for p, c in _match_roots(comp, printed):
                    if p.imag < 0:
                        continue
                    h = half.get(p.real if not p.imag else None, 0.005)
                    dp = np.polyval(np.polyder(np.asarray(coeffs, float)), c)
                    n = len(coeffs) - 1
                    sens = sum(abs(c) ** (n - i) * _hu(v) for i, v in enumerate(coeffs) if not (i == 0 and v == 1))
                    tol = sens / abs(dp) + h * (math.sqrt(2) if p.imag else 1)
                    label = f"{p.real:.2f}{p.imag:+.2f}j" if p.imag else f"{p.real:.2f}"
                    parts = (("real part", p.real, c.real), ("imaginary part", p.imag, c.imag)) if p.imag else \
                        (("", p.real, c.real),)
                    for part, pv, cv in parts:
                        rows.append(Comparison(f"Table {roots_id}", f"case {d['case']} {kind} {label} {part}".rstrip(),
                                               float(pv), float(cv), float(tol),
                                               reason=f"numpy.roots of Table {model_id}; tolerance = printed rounding "
                                                      "of the roots and of the coefficients"))
    return ComparisonTable("Tables 6.2 and 6.4 vs the roots of Tables 6.1 and 6.3", tuple(rows),
                           note="complex pairs are listed once (upper half plane), by real and imaginary part")


def evidence_table_6_10_6_11() -> ComparisonTable:
    """Tables 6.10/6.11: K = b2/a2, xi = a1/(2 sqrt a2), wn = sqrt a2 from Tables 6.8/6.9 (text l. 1314)."""
    rows = []
    for derived_id, model_id in (("6.10", "6.8"), ("6.11", "6.9")):
        for m, d in zip(ref.load(model_id).as_dicts(), ref.load(derived_id).as_dicts()):
            a1, a2, b2 = m["a_1"], m["a_2"], m["b_2"]
            comp = {"K": b2 / a2, "xi": a1 / (2 * math.sqrt(a2)), "omega_n": math.sqrt(a2)}
            tol = {"K": _hu(b2) / a2 + b2 * _hu(a2) / a2 ** 2,
                   "xi": _hu(a1) / (2 * math.sqrt(a2)) + a1 * _hu(a2) / (4 * a2 ** 1.5),
                   "omega_n": _hu(a2) / (2 * math.sqrt(a2))}
            for name in ("K", "xi", "omega_n"):
                rows.append(Comparison(f"Table {derived_id}", f"{d['speed_low']}-{d['speed_high']} rpm: {name}",
                                       d[name], comp[name], tol[name] + _hu(d[name]),
                                       reason=f"from Table {model_id}; tolerance = rounding of inputs and output"))
    return ComparisonTable("Tables 6.10-6.11 recomputed from Tables 6.8-6.9", tuple(rows))


def evidence_means_vs_appendix_b() -> ComparisonTable:
    """Tables 6.5/6.7/6.12 means vs the column means of the per-test Tables B.3-B.6."""
    b_for = {"m": "B.3", "SE": "B.4", "r2": "B.5", "b": "B.6"}
    agg = {"one_shot": "6.5", "gain_scheduling": "6.7", "fully_adaptive": "6.12"}
    rows = []
    for strategy, tid in agg.items():
        for stat, bid in b_for.items():
            for var in ("torque", "bhp"):
                x = np.asarray(ref.load(bid).column(f"{var}_{strategy}"), float)
                row = ref.load(tid).row(variable=var, statistic=stat)
                rows.append(Comparison(f"Table {tid}", f"mean {var} {stat} vs Table {bid}", row["mean"], float(x.mean()),
                                       _hu(row["mean"]) + 1e-4,
                                       reason="column mean of the ten printed tests"))
    return ComparisonTable("Tables 6.5, 6.7, 6.12: printed means vs the means of Appendix B", tuple(rows))


@dataclass(frozen=True, repr=False)
class TTestEvidence(Evidence):
    """Evidence with the per-comparison rows (section, variable, statistic, t, critical t,
    printed significant, computed significant)."""

    rows: tuple = field(default=())

    def contradicted(self) -> list:
        return [r for r in self.rows if r[5] != r[6]]

    def to_text(self) -> str:
        head = f"{'section':8s} {'variable':8s} {'stat':4s} {'t':>8s} {'t_crit':>7s}  printed  computed"
        lines = [head] + [f"{s:8s} {v:8s} {st:4s} {t:8.3f} {c:7.3f}  {str(p):7s}  {str(q):7s}"
                          + ("  <- contradicted" if p != q else "") for s, v, st, t, c, p, q in self.rows]
        return super().to_text() + "\n" + "\n".join(lines)


def evidence_t_tests() -> TTestEvidence:
    """Secs 6.4.1 and 6.5: the printed significance outcomes recomputed with tuken.epa.pooled_t_test
    (Eqs 6.21-6.22, two-sided, 10 %) from the printed means and standard deviations."""
    from ..epa import pooled_t_test
    alpha = ref.claim("ttest_significance")
    rows = []
    for d in ref.load("ttest6.4-6.5").as_dicts():
        a = ref.load(d["table_1"]).row(variable=d["variable"], statistic=d["statistic"])
        b = ref.load(d["table_2"]).row(variable=d["variable"], statistic=d["statistic"])
        r = pooled_t_test(a["mean"], a["sd"], d["n_1"], b["mean"], b["sd"], d["n_2"])
        rows.append((d["section"], d["variable"], d["statistic"], r.t, r.critical_t(alpha), bool(d["significant"]),
                     bool(r.significant(alpha))))
    bad = [r for r in rows if r[5] != r[6]]
    vals = (("comparisons printed", len(rows)), ("outcomes contradicted", len(bad)),
            ("largest t of a printed 'no difference'", max(r[3] for r in rows if not r[5])))
    return TTestEvidence("Student's t outcomes of Sections 6.4.1 and 6.5 (Eqs 6.21-6.22 on Tables 6.5-6.7, 6.13)",
                         vals, "most 'no significant difference' statements do not survive the test the text "
                               "names, applied to the text's own tables.", bool(len(bad) >= 10), rows=tuple(rows))


def evidence_t_test_samples() -> Evidence:
    """BHP SE, gain scheduling vs one-shot, on the raw Appendix B.4 samples (tuken.epa.pooled_t_test_samples)."""
    from ..epa import pooled_t_test_samples
    t = ref.load("B.4")
    r = pooled_t_test_samples(t.column("bhp_gain_scheduling"), t.column("bhp_one_shot"))
    vals = (("t", r.t), ("p (two-sided)", r.p_value), ("dof", r.dof))
    return Evidence("BHP SE on the ten-test samples of Table B.4", vals,
                    "not significant at 10 % (the text: significant).", bool(r.p_value > 0.1))


def evidence_zero_cancellation_claim() -> Evidence:
    """Sec 6.1 l. 1160: '30-35 % improvements' when zeros were cancelled; Tables 6.5/6.6."""
    no, yes = ref.load("6.5"), ref.load("6.6")
    vals, imps = [], []
    for var in ("torque", "bhp"):
        for stat in ("m", "r2"):
            d_no = 1 - no.row(variable=var, statistic=stat)["mean"]
            d_yes = 1 - yes.row(variable=var, statistic=stat)["mean"]
            imp = 100 * (1 - d_no / d_yes)
            imps.append(imp)
            vals.append((f"{var} {stat}: improvement of not cancelling [%]", imp))
    return Evidence("distance from 1 of m and r^2, non-cancelling (6.5) vs cancelling (6.6)", tuple(vals),
                    "not cancelling is better in every statistic; the sentence attributes the improvement "
                    "to the wrong case.", bool(all(i > 0 for i in imps)))


def evidence_improvement_percentages() -> Evidence:
    """'up to 35 %' (l. 1416) and 'up to 30 %' (l. 1454): distance-from-1 improvements from the tables."""
    def imp(t_better, t_worse, var, stat):
        b = ref.load(t_better).row(variable=var, statistic=stat)["mean"]
        w = ref.load(t_worse).row(variable=var, statistic=stat)["mean"]
        if stat in ("m", "r2"):
            return 100 * (1 - abs(1 - b) / abs(1 - w))
        return 100 * (1 - abs(b) / abs(w))
    vals = (("gain scheduling vs one-shot: torque m [%]", imp("6.7", "6.5", "torque", "m")),
            ("gain scheduling vs one-shot: BHP m [%]", imp("6.7", "6.5", "bhp", "m")),
            ("gain scheduling vs one-shot: BHP SE [%]", imp("6.7", "6.5", "bhp", "SE")),
            ("vs non-adaptive: torque m [%]", imp("6.7", "6.13", "torque", "m")),
            ("vs non-adaptive: BHP m [%]", imp("6.7", "6.13", "bhp", "m")))
    ok = not any(abs(v - p) < 3 for _, v in vals for p in (30, 35))
    return Evidence("improvement percentages of Secs 6.4.1 and 6.5", vals,
                    "no plain reading of the tables gives 'up to 35 %' or 'up to 30 %'.", bool(ok))


def evidence_prefilter_swap() -> Evidence:
    """Sec 6.6 (l. 1474, 1480): which damping/frequency pair belongs to which prefilter."""
    vals = []
    for eq in ("6.23", "6.24"):
        den = ref.equation(eq)["den"]
        vals.append((f"Eq {eq} (6.5 rad/s): zeta, wn", (den[1] / (2 * math.sqrt(den[2])), math.sqrt(den[2]))))
    for tid in ("6.10", "6.11"):
        r = ref.load(tid).row(speed_low=1200)
        vals.append((f"printed Table {tid} row 1 (1.45 rad/s): xi, wn", (r["xi"], r["omega_n"])))
    vals += [("printed 'with 1.45 rad/s' (throttle)", (ref.claim("eq6_23_damping"), ref.claim("eq6_23_wn_rad_s"))),
             ("printed 'with 6.5 rad/s' (throttle)", (ref.claim("throttle_torque_damping_other_filter"),
                                                    ref.claim("throttle_torque_wn_other_filter_rad_s")))]
    wn23 = math.sqrt(ref.equation("6.23")["den"][2])
    vals.append(("sqrt(47.25) (printed 6.85)", wn23))
    holds = bool(abs(vals[2][1][1] - ref.claim("throttle_torque_wn_other_filter_rad_s")) < 0.01
                 and abs(wn23 - ref.claim("eq6_23_wn_rad_s")) > 0.02)
    return Evidence("Section 6.6 prefilter attribution", tuple(vals),
                    "the (0.66, 6.85) pair is Eq 6.23, identified with the 6.5 rad/s prefilter; (0.89, 2.07) is "
                    "Table 6.10 row 1 with 1.45 rad/s: the text swaps them. Also sqrt(47.25) = 6.874.", holds)


def evidence_one_shot_delays() -> Evidence:
    """Sec 6.1 l. 1277 ('delays from 0.36 to 0.44 s') vs Tables B.1-B.2; order counts."""
    b1, b2 = ref.load("B.1"), ref.load("B.2")
    delays = list(b1.column("T_f")) + list(b2.column("T_f"))
    orders = b1.column("n")
    vals = (("printed claim: min, max [s]", (ref.claim("one_shot_delay_min_s"), ref.claim("one_shot_delay_max_s"))),
            ("Tables B.1-B.2: min, max [s]", (min(delays), max(delays))),
            ("second-order / third-order tests (B.1)", (orders.count(2), orders.count(3))))
    return Evidence("one-shot delays of Appendix B", vals, "the smallest identified delay is 0.38 s, not 0.36 s.",
                    bool(min(delays) > ref.claim("one_shot_delay_min_s")))


def evidence_damping_claim() -> Evidence:
    """Sec 6.1: damping about 0.9 and wn about 2.1 'in all models except the first order'; zeros 'between 0.3 and 0.8'."""
    out = []
    for d in ref.load("6.2").as_dicts():
        cx = [p for p in d["poles"] if p.imag > 0]
        if not cx:
            continue
        p = cx[0]
        out.append((f"Table 6.2 case {d['case']}: zeta, wn", (-p.real / abs(p), abs(p))))
    z61 = np.roots(ref.equation("6.1")["num"])
    z610 = np.roots(ref.equation("6.10")["num"])
    zb = table_b1_zeros()
    mags = np.abs(zb)
    inside = int(np.sum((mags >= 0.3) & (mags <= 0.8)))
    out += [("zero of Eq 6.1 B(z)", tuple(z61.real)), ("zeros of Eq 6.10 B(z)", tuple(np.sort(z610.real))),
            ("zeros of the ten Table B.1 models, ZOH at 0.2 s", tuple(np.round(np.sort(zb.real), 3))),
            ("Table B.1 zeros with magnitude in 0.3 .. 0.8", f"{inside} of {len(zb)}")]
    zetas = [v[0] for k, v in out if k.startswith("Table 6.2")]
    return Evidence("damping, frequency and zeros of the one-shot models", tuple(out),
                    "cases 5 and 6 have zeta 0.71 and 0.63, so the damping half does not hold; the zero half "
                    f"does, read as magnitudes: {inside} of the {len(zb)} B(z) zeros of the ten tests' models "
                    "(Table B.1, sampled at 0.2 s) lie between 0.3 and 0.8 (all but two are negative).",
                    bool(min(zetas) < 0.7 and inside >= len(zb) // 2))


def table_b1_zeros() -> np.ndarray:
    """Zeros of B(z) of the ten Table B.1 models (the ten one-shot tests), ZOH at h = 0.2 s, delay left out."""
    from ..ident.discretize import zoh
    out = []
    for d in ref.load("B.1").as_dicts():
        den = [1.0] + [d[f"a_{i}"] for i in range(1, d["n"] + 1)]
        num = [d[f"b_{i}"] for i in range(1, 4) if d[f"b_{i}"] is not None]
        numz, _, _ = zoh(num, den, 0.2)
        out += list(np.roots(numz))
    return np.array(out)


def evidence_wn_trend() -> Evidence:
    """Sec 6.2: 'the natural frequency increased with increasing engine speed' vs Tables 6.10/6.11."""
    w10 = ref.load("6.10").column("omega_n")
    w9 = [math.sqrt(a2) for a2 in ref.load("6.9").column("a_2")]
    vals = (("printed Table 6.10 wn (1200 -> 2200 rpm)", tuple(w10)), ("sqrt(a2) of Table 6.9", tuple(w9)))
    return Evidence("natural frequency over the speed bands", vals,
                    "both systems' natural frequency falls with speed (2.07 -> 2.00, 2.66 -> 2.45).",
                    bool(w10[-1] < w10[0] and w9[-1] < w9[0]))


def evidence_text_bhp_se() -> Evidence:
    """l. 1383: 'mean BHP SE 6.51' vs Table 6.12 (6.5) and the B.4 mean."""
    b4 = float(np.mean(ref.load("B.4").column("bhp_fully_adaptive")))
    vals = (("printed in the text", ref.claim("adaptive_bhp_se")),
            ("printed Table 6.12", ref.load("6.12").row(variable="bhp", statistic="SE")["mean"]),
            ("mean of Table B.4", b4))
    return Evidence("fully adaptive BHP SE", vals, "6.51 is neither 6.5 nor 6.553.",
                    bool(abs(b4 - ref.claim("adaptive_bhp_se")) > 0.02))


def evidence_table_6_13_sds() -> Evidence:
    """Table 6.13's sd of torque and BHP m equal Table 6.6's (copy error?)."""
    a = [ref.load("6.13").row(variable=v, statistic="m")["sd"] for v in ("torque", "bhp")]
    b = [ref.load("6.6").row(variable=v, statistic="m")["sd"] for v in ("torque", "bhp")]
    return Evidence("standard deviations of m", (("printed Table 6.13", tuple(a)), ("printed Table 6.6", tuple(b))),
                    "identical to four digits in two independent test series; cannot be checked.", bool(a == b))


# ============================================================================= Appendix A
def evidence_eq_a15_sign() -> Evidence:
    """Eqs A.15-A.24: the third-derivative moment T0 - 3T1 + 3T2 + T3 vs Table 4.1 (- T3).

    Checked on a smooth signal y(t) = t^3 e^(-t/2), whose third derivative is known in
    closed form, with FOH Poisson moments (tuken.ident.pmf_moments, h = 1 ms, lam = 1).
    The correct form is exact up to the sampling of y''' (which jumps to 6 at t = 0): 0.2 %."""
    from ..ident import derivative_moment, pmf_moments
    h = 0.001
    t = np.arange(0.0, 8.0, h)
    y = t ** 3 * np.exp(-t / 2)
    # third derivative of t^3 e^(-t/2)
    y3 = np.exp(-t / 2) * (6 - 9 * t + 2.25 * t ** 2 - t ** 3 / 8)
    fm = pmf_moments(y, h, 1.0, 3, "foh")
    m3 = pmf_moments(y3, h, 1.0, 3, "foh")[3]
    tuken_form = derivative_moment(fm, 3, 3, 1.0)
    printed_form = fm[0] - 3 * fm[1] + 3 * fm[2] + fm[3]
    scale = float(np.max(np.abs(m3)))
    e_ok = float(np.max(np.abs(tuken_form - m3)) / scale)
    e_bad = float(np.max(np.abs(printed_form - m3)) / scale)
    vals = (("relative error, Table 4.1 form (- T3)", e_ok), ("relative error, printed A.15 form (+ T3)", e_bad))
    return Evidence("M_3[y'''] from the moments of y", vals,
                    "the printed sign is wrong; Table 4.1 and the listing (ynew = f0-3f1+3f2-f3) are right.",
                    bool(e_ok < 5e-3 and e_bad > 0.1))


# ============================================================================= listings
def evidence_forget_index() -> Evidence:
    """forget reads rud's column-packed U with row-packed indexing (tuken.ident.forget_listing)."""
    from ..ident import UDRLS, forget_listing
    rng = np.random.default_rng(0)
    out = []
    for n in (2, 4):
        est = UDRLS(n, p0=10.0)
        for _ in range(12):
            est.update(rng.normal(size=n), rng.normal())
        phi = rng.normal(size=n)
        diag, ofdiag = est.packed()
        _, w_listing = forget_listing(phi, est.theta, diag, ofdiag)
        w = float(phi @ est.P @ phi)
        out.append((n, w, float(w_listing)))
    vals = tuple((f"n = {n}: phi' P phi, listing's w", (w, wl)) for n, w, wl in out)
    ok = abs(out[0][1] - out[0][2]) < 1e-9 * out[0][1] and abs(out[1][1] - out[1][2]) > 1e-3 * out[1][1]
    return Evidence("forget's w = phi' P phi after 12 seeded rud updates (seed 0)", vals,
                    "correct for n <= 2, wrong for the four-parameter MISO estimator of ENGINE (U14 and U23 are "
                    "read in each other's place).", bool(ok))


def evidence_convert_zeta_one() -> Evidence:
    """convert1/convert2 divide by zero at zeta = 1; tuken.ident.convert_listing falls back to exact ZOH."""
    from ..ident import convert_listing, zoh
    theta = [2.0, 1.0, 1.0]     # s^2 + 2 s + 1: zeta = 1 exactly, model 2 [a1, a2, b1]
    bz, az = convert_listing(theta, 2, h=0.2)
    num, den, _ = zoh([1.0], [1.0, 2.0, 1.0], 0.2)
    near = convert_listing([2.0, 1.0 - 1e-6, 1.0], 2, h=0.2)
    vals = (("listing formula at zeta = 1", "b - a = 0 in a denominator"), ("tuken B(z)", tuple(bz)),
            ("exact ZOH B(z)", tuple(np.trim_zeros(np.atleast_1d(np.squeeze(num)), "f"))),
            ("listing formula at zeta = 1 - 5e-7: B(z)", tuple(near[0])))
    ok = np.allclose(bz, np.trim_zeros(np.atleast_1d(np.squeeze(num)), "f"), atol=1e-6)
    return Evidence("discretising a critically damped model", vals,
                    "the closed form is singular at zeta = 1; tuken returns the exact ZOH there.", bool(ok))


def evidence_start_count() -> Evidence:
    """START's hard-coded speed reference 2168 vs ONESHOT's formula 1.808925 * 1200."""
    from ..plant.blocks import speed_from_reference_count, speed_reference_count
    vals = (("count for 1200 rpm (formula)", speed_reference_count(1200)),
            ("rpm of START's count 2168", speed_from_reference_count(2168)))
    return Evidence("START's speed reference", vals, "a 1.5 rpm offset from the 1200 rpm idle of the text.",
                    bool(speed_reference_count(1200) != 2168))


def evidence_tustin55() -> Evidence:
    """tustin55's cb3 line lost its operator; tuken.ident.tustin agrees with python-control."""
    import control

    from ..ident import tustin
    num, den = [1.0, 3.0, 2.0, 1.0, 0.5], [1.0, 4.0, 6.0, 4.0, 1.0, 0.2]
    b, a = tustin(num, den, 0.2)
    ref_tf = control.c2d(control.tf(num, den), 0.2, method="tustin")
    rb, ra = np.squeeze(ref_tf.num[0][0]), np.squeeze(ref_tf.den[0][0])
    err = float(max(np.max(np.abs(np.asarray(b) / a[0] - rb / ra[0])), np.max(np.abs(np.asarray(a) / a[0] - ra / ra[0]))))
    return Evidence("fifth-order Tustin transform", (("max coefficient difference vs python-control", err),),
                    "the generic transform replaces the six hand-expanded tustin* routines.", bool(err < 1e-9))


def evidence_eq_4_25() -> Evidence:
    """Eq 4.25 as printed (``+ a_2`` without ``w``) against Eq 4.19's model, on Eq 4.19's numbers.

    With ``u = 0`` and ``w(0) = w'(0) = 0`` the printed equation is forced by the constant ``-a_2``
    (``w(t) = -a_2 t^2/2`` for small t, then the response to a step of ``-a_2``); the model of
    Eq 4.19, ``w'' + a_1 w' + a_2 w = b_1 u``, stays at rest.
    """
    from scipy.integrate import solve_ivp
    e = ref.equation("4.19")
    a1, a2, b1 = float(e["den"][1]), float(e["den"][2]), float(e["num"][0])
    printed = solve_ivp(lambda t, x: [x[1], -a1 * x[1] - a2], (0.0, 5.0), [0.0, 0.0], rtol=1e-9, atol=1e-12)
    model = solve_ivp(lambda t, x: [x[1], -a1 * x[1] - a2 * x[0]], (0.0, 5.0), [0.0, 0.0], rtol=1e-9, atol=1e-12)
    vals = (("Eq 4.19: a1, a2, b1", (a1, a2, b1)), ("printed Eq 4.25, u = 0: w(5 s)", float(printed.y[0, -1])),
            ("with a2 w, u = 0: w(5 s)", float(model.y[0, -1])),
            ("static gain of Eq 4.19 (b1/a2)", b1 / a2))
    holds = bool(abs(printed.y[0, -1]) > 1.0 and abs(model.y[0, -1]) < 1e-9)
    return Evidence("Eq 4.25 with the numbers of Eq 4.19", vals,
                    "as printed the equation moves without input (a constant -a2 drives it); with a2 w it is "
                    "the model of Eq 4.19, whose moments Eq 4.27 takes (a2 M_k[w]).", holds)


def evidence_eq_a21() -> Evidence:
    """Eq A.21 as printed (``+ b_3`` without ``u``): a constant torque with no input, on Table 6.1's case 6."""
    d = ref.load("6.1").row(case=6)
    a3, b3 = float(d["a_3"]), float(d["b_3"])
    vals = (("Table 6.1 case 6: a3, b3", (a3, b3)), ("printed Eq A.21, u = 0: steady T_L = b3/a3", b3 / a3),
            ("with b3 u, u = 0: steady T_L", 0.0), ("printed Eq A.24 term (moment of u)", "b3 M_k[u]"))
    return Evidence("Eq A.21 with the case-6 model of Table 6.1", vals,
                    "as printed a third-order model would hold a torque of b3/a3 with no input; the moment "
                    "equation A.22-A.24 that follows uses b3 M_k[u], i.e. b3 u.", bool(b3 / a3 > 1.0))


def evidence_tustin_is_not_zoh() -> Evidence:
    """Sec 5.5.1: the Tustin substitution is not zero-order-hold sampling (Eq 4.35's speed part, h = 0.2 s)."""
    from ..ident import tustin, zoh
    g = ref.load("eq4.35").row(name="G_L/S_ref")
    num, den = list(g["num"]), list(g["den"])
    bt, at = tustin(num, den, 0.2)
    bz, az, _ = zoh(num, den, 0.2)
    vals = (("G(s)", f"{num[0]}/(s^2 + {den[1]} s + {den[2]})"), ("Tustin numerator", tuple(np.asarray(bt) / at[0])),
            ("Tustin denominator", tuple(np.asarray(at) / at[0])), ("ZOH numerator", tuple(bz)),
            ("ZOH denominator", tuple(az)))
    holds = bool(len(bt) != len(bz) or np.max(np.abs(np.asarray(at) / at[0] - az)) > 1e-3)
    return Evidence("Tustin against zero-order-hold sampling, h = 0.2 s", vals,
                    "the bilinear substitution s = (2/T)(z-1)/(z+1) gives a different model (a numerator of full "
                    "degree, other poles) from the zero-order-hold sampling the sentence names.", holds)


def evidence_eq_6_9_t2() -> Evidence:
    """Eq 6.9: t2 = a^2 t0 for every plant, so the printed t0 fixes t2; and Eqs 6.3-6.9 tested jointly."""
    from .ch5_controller_design import joint_fit_6_1
    fit = joint_fit_6_1()
    t = ref.equation("6.9")["num"]
    lo, hi = fit["t2_range"]
    r = fit["r"]
    others = [v for k, v in r.items() if not (k[1] == "6.9" and k[3] == 2)]
    vals = (("printed T (Eq 6.9)", tuple(t)), ("a = exp(-0.2/0.30)", fit["a"]), ("a^2", fit["a"] ** 2),
            ("designed t2/t0 (any plant)", fit["t2_ratio"]), ("t2 allowed by t0 = 1.635 +- 0.0005", (lo, hi)),
            ("coefficients of Eqs 6.3-6.9 but t2 within half a unit at one plant", f"{sum(v <= 1.001 for v in others)} "
                                                                                    f"of {len(others)}"),
            ("largest misfit of those [half units]", max(others)))
    holds = bool(abs(fit["t2_ratio"] - fit["a"] ** 2) < 1e-9 and not lo - ref.half_unit(t[2]) <= t[2] <= hi
                 + ref.half_unit(t[2]) and max(others) <= 1.001)
    return Evidence("Eq 6.9's t2 against t0", vals,
                    "T = t0 (z - a)^2 whatever the plant, so t0 = 1.635 needs t2 = 0.431; one plant inside the "
                    "rounding of Eq 6.1 gives the other 14 coefficients of Eqs 6.3-6.9 together, so 0.430 is a "
                    "misprint (or t2 was rounded from another t0).", holds)


# ============================================================================= the errata
def _E(*a, **k):
    return Erratum(*a, **k)


ERRATA: tuple[Erratum, ...] = (
    # ---------------------------------------------------------------- Chapter 3
    _E("E3.1", "3", "Table 3.1", "misprint", "three SI conversions are off",
       "230 ft-lb = 310.5 N-m; 125 lb = 57.0 kg; 276.0 in³ = 4525 cm³",
       "311.8 N-m; 56.7 kg; 4523 cm³ (4525 cm³ needs 276.1 in³, outside the rounding of 276.0)",
       "evidence_table_3_1", "findings_printed A9"),
    _E("E3.2", "3", "Eqs 3.1 and 3.4", "misprint", "the governor equations as printed have no governing action",
       "m ω² r on the driving side of Eq 3.1 and q = K_m x", "fuel must fall with speed: x is travel toward "
       "shut-off, q = K_m (x_max − x)", "evidence_eq_3_1_3_4_signs", "findings_plant 1"),
    _E("E3.3", "3", "Eq 3.5; Sec 6.2", "claim does not hold", "the firing delay is not the identified delay",
       "Sec 6.2: the delay rise is 'as expected' from the variable delay of Eqs 3.5-3.6",
       "Eq 3.5 gives 0.02-0.04 s, falling with speed; the identified 0.38-0.52 s rise with speed "
       "(actuator latency, dyno dead time, prefilter lag)", "evidence_eq_3_5", "findings_plant 2"),
    _E("E3.4", "3", "Eqs 3.1-3.4; Tables 6.10-6.11", "does not follow",
       "the band gains do not follow from Eqs 3.1-3.4 with constant parameters",
       "speed/throttle gain ratio 0.69, 0.69, 0.68, 0.87, 0.90 over the five bands (1.30x from 1300 to 2100 rpm)",
       "with constant positive parameters the static balance of Eqs 3.1-3.3 makes the ratio grow at least in "
       "proportion to speed (1.62x), and the cell built on it gives 1.64x. Sec 6.2 says the Eq 3.1 "
       "parameters vary with speed and the dynamometer controller contributes; neither is modelled, so the "
       "printed gains are not shown to be wrong, only not explained by the constant-parameter model",
       "evidence_ff_gain_trend", "findings_plant 9"),
    # ---------------------------------------------------------------- Chapter 4
    _E("E4.1", "4", "Sec 4.2, l. 336 and 359", "claim does not hold", "PMF least squares is not immune to noise",
       "'The PMF algorithm is immune to zero mean additive noise'",
       "equation-error PMF has an asymptotic bias with noisy output (the printed Table 4.2 loses 22 % of b1 at "
       "80 % NSR); an instrumental-variable variant (SRIVC) is needed", "evidence_pmf_noise", "findings_ident 11"),
    _E("E4.2", "4", "Table 4.2, CMI 0 % row", "does not follow", "the noise-free row is exact, which the listing's filters cannot give",
       "a1 1.9404, b1 0.6861e-3 (= Eq 4.20)", "ZOH output filters (the listing) give a1 1.9415, b1 0.666e-3",
       "evidence_cmi_zero_row", "findings_ident 3, 10"),
    _E("E4.3", "4", "Sec 4.3.3, l. 421", "misprint", "the test input is described self-contradictorily",
       "'a random gaussian input sequence uniformly distributed between 0 and 1'",
       "a uniform sequence on [0, 1] (Gaussian and uniform exclude each other); NSR is the ratio of noise to "
       "*input* variance, and the record length is not stated", None, "findings_ident 10"),
    _E("E4.4", "4", "Tables 4.2 and 4.3", "does not follow", "the two tables' SSEs are not on one scale",
       "Table 4.3 SSEs 0.32-66.8 for parameter errors like those of Table 4.2 (SSE 0.0-0.05)",
       "the SSE definition or record length differs between the tables; neither is stated",
       "evidence_table_4_3_sse", "findings_ident 12"),
    _E("E4.5", "4", "Sec 4.4.1; listings parest/tmodel*", "listing vs text", "delay grid and error window",
       "30 delays 'evenly distributed between 0 and 0.6 s'; J = Σ_{i=1}^{250}",
       "T_d = k h, k = 1..30 (0.02-0.60 s, no zero); fit on samples 3..470; error summed over 250+k..470; "
       "candidates with a parameter <= 0 rejected", "evidence_delay_grid", "findings_ident 4"),
    _E("E4.7", "4", "Eq 4.25", "misprint", "a lost variable in the example's differential equation",
       "d²w/dt² + a₁ dw/dt + a₂ = b₁u", "d²w/dt² + a₁ dw/dt + a₂ w = b₁u (the model of Eq 4.19)",
       "evidence_eq_4_25"),
    _E("E4.6", "4", "l. 619", "misprint", "wrong cross-reference", "Eq 4.31 for the speed nonlinearity", "Eq 3.1",
       None, "findings_printed C"),
    # ---------------------------------------------------------------- Chapter 5
    _E("E5.1", "5", "Eq 5.3", "misprint", "the r² formula has the sums in the denominator merged",
       "r² = [Σ(x−x̄)(y−ȳ)]² / Σ(x−x̄)²(y−ȳ)²", "r² = [Σ(x−x̄)(y−ȳ)]² / (Σ(x−x̄)² · Σ(y−ȳ)²); the printed form exceeds 1",
       "evidence_eq_5_3"),
    _E("E5.2", "5", "Table 5.1 (footnotes)", "does not follow", "the SE limits do not follow from Table 3.1",
       "torque SE 28.0 ft-lb (13 % of max torque), BHP SE 6.4 (8 % of max power)",
       "13 % of 230 ft-lb = 29.9 (28.0 is 13 % of the listing's 215 ft-lb map); 8 % of 78 BHP = 6.24",
       "evidence_table_5_1", "findings_printed A8"),
    _E("E5.3", "5", "Sec 5.6 (one-shot timing)", "claim does not hold", "control period range",
       "the control period lies between 0.15 and 0.30 s", "ONESHOT's KDEL/FSAMPLE table gives 4-7 Hz, 0.143-0.25 s",
       "evidence_control_period", "findings_strategies S1"),
    _E("E5.4", "5", "Sec 5.3 and Eqs 5.23-5.25; listings control2i, control2ic, control3ic", "listing vs text",
       "the modified observer search is only run for third-order plants",
       "the observer zeros start at the origin and move out until R is stable",
       "control1i uses A_o = z; control2i/2ic/3ic hard-code A_o = (z − a)^l; only control3i searches; "
       "Eqs 5.23-5.25 and 6.3-6.9 need a_o = a", "evidence_observer_search", "findings_design F2"),
    _E("E5.5", "5", "Sec 5.3, step 7", "claim does not hold", "moving the observer cannot reduce the control peak of a reference step",
       "a_o is moved until the peak control of a simulated step is acceptable",
       "u/r = A B_m*/(B⁺ A_m) does not depend on A_o; only the disturbance response does",
       "evidence_step7", "findings_design F11"),
    _E("E5.6", "5", "Eqs 5.7 and 5.21", "listing vs text", "observer degree without an integrator",
       "deg A_o = 2 deg A − deg A_m − deg B⁺", "that bound holds with the integrator; control2/control2c use "
       "one degree less (A&W's minimum)", None, "findings_design F10"),
    _E("E5.7", "5", "Sec 5.5.1 items 1-2, Sec 5.5.2", "claim does not hold", "the zero test is stated backwards",
       "perfect cancellation when G_p(z) has no zero inside the unit circle; safe compensator when one is inside",
       "cancel a zero inside (feedcom: −0.9 <= zero <= 1), safe compensator for a zero outside (ENGINE: |b2/b1| > 1)",
       "evidence_zero_test", "findings_design F7, findings_strategies S6"),
    _E("E5.8", "5", "Sec 5.5.1 item 2", "claim does not hold", "the continuous ratio is not always stable",
       "Ξ[G_d(s)/G_p(s)] always has stable poles", "only for minimum-phase G_p(s)",
       "evidence_ratio_always_stable", "findings_design F8"),
    _E("E5.9", "5", "Eqs 5.23-5.25, 5.31; ENGINE design l. 4867-4870", "does not follow",
       "the safe designs use a plant gain of 5.64, not Eq 4.35's 5.55",
       "safe plant = Eq 4.35 (5.55/(s² + 3.76 s + 4.34)) sampled at 0.2 s",
       "b1, b2 = 0.0879, 0.0684 are 1.6 % above the ZOH (0.0865, 0.0673); Eq 5.31 is the constant 0.7354",
       "evidence_safe_plant", "findings_printed A2, findings_design F6"),
    _E("E5.10", "5", "Sec 5.6 (anti-reset windup); ONESHOT loop", "listing vs text", "no anti-windup in ONESHOT",
       "the integrator stops updating while the output is limited",
       "ONESHOT clips only the increment ISTEP; ISS = CON1 + DIS and the Smith model keep the unclipped values",
       None, "findings_design F12, findings_strategies S3"),
    _E("E5.12", "5", "Sec 5.5.1 (higher-order models)", "misprint", "Tustin called zero-order-hold sampling",
       "'the z-domain transfer function (with zero-order-hold sampling) is obtained by s = (2/T)(z−1)/(z+1)'",
       "the bilinear (Tustin) substitution is a different discretisation from zero-order-hold sampling; the "
       "tustin* routines implement the substitution", "evidence_tustin_is_not_zoh"),
    _E("E5.11", "5", "Eq 5.32; listing rud", "listing vs text", "rud applies the forgetting one step later",
       "P(k+1) = [P − P φ φᵀ P/(λ + φᵀPφ)]/λ", "rud's P is Eq 5.32's P divided by λ; equal only for λ = 1",
       "evidence_rud_vs_eq_5_32", "findings_ident 8"),
    # ---------------------------------------------------------------- Chapter 6
    _E("E6.1", "6", "Secs 5.3.1, 6.1; Eqs 6.3-6.17", "does not follow", "the one-shot designs use τ = 0.30 s, not 0.25 s",
       "τ = 0.25 s, a = e^(−0.2/0.25) = 0.449", "a = 0.513 = e^(−0.2/0.30), ONESHOT's tau=exp(-h/0.30) (l. 3262); "
       "ENGINE uses 0.25 s and Eqs 5.23-5.25 agree with it", "evidence_tau", "findings_printed A1, findings_design F1"),
    _E("E6.2", "6", "Eqs 6.2 and 6.11", "misprint", "the desired models are printed wrongly",
       "(1−a)²z²/(z−a)² and (1−a)³z³/(z−a)³", "(1−a)²z/(z−a)² (Eq 5.16); for Eqs 6.12-6.17 the non-cancelling "
       "(1−a)³B(z)/(B(1)(z−a)³) (Eq 5.19)", "evidence_eq_6_2_6_11", "findings_design F4"),
    _E("E6.3", "6", "Eq 6.13, z² coefficient", "misprint", "a dropped digit", "46.16", "≈ 461.6 (S(1) = T(1))",
       "evidence_eq_6_13", "findings_design F5"),
    _E("E6.4", "6", "Eqs 6.12-6.13", "misprint", "R and S solve the pole-placement equation once E6.3 is corrected",
       "with S's 46.16, A R + B S has the z⁴ coefficient −30.4 where (z − a)³z³ needs +0.79",
       "with 461.6 the z⁴ coefficient is 0.7897 against 0.7908 and every residual lies within the printed "
       "rounding of Eqs 6.10, 6.12, 6.13: the designs are a solution, the −30.4 is the misprint alone",
       "evidence_eq_6_12_6_13", "findings_printed A3"),
    _E("E6.21", "6", "Eq 6.9", "misprint", "t₂ does not go with t₀", "T = 1.635z² − 1.678z + 0.430",
       "T = t₀(z − a)² for every plant (observer and desired poles both at a = e^(−0.2/0.30)), so t₀ = 1.635 "
       "gives t₂ = 0.431; a single plant inside the rounding of Eq 6.1 gives the other 14 coefficients of "
       "Eqs 6.3-6.9 together", "evidence_eq_6_9_t2"),
    _E("E6.5", "6", "Eqs 6.18-6.20", "does not follow", "the no-integrator design cannot be for Eq 6.10",
       "R = z − 0.07, S = −0.988z + 1.56, T = 2.93z − 1.51 'based on Eq 6.10'",
       "first-degree R, S cannot place four poles of a third-order plant; T = T_c/z of Eq 6.5",
       "evidence_eq_6_18_6_20", "findings_printed A4, findings_design F9"),
    _E("E6.6", "6", "Tables 6.2 and 6.4", "does not follow", "several roots are not the roots of Tables 6.1/6.3",
       "e.g. 6.2 case 5 poles −1.59 ± 1.56j, case 6 zeros −2.41 ± 4.25j; 6.4 case 4 pole −9.98",
       "−1.563 ± 1.601j; −2.414 ± 4.122j; −9.89 (transposed digits)", "evidence_roots_tables",
       "findings_printed A5, findings_ident 6"),
    _E("E6.7", "6", "Table 6.11", "misprint", "ω_n and K do not follow from Table 6.9",
       "2000-2200 rpm ω_n 1.442; 1400-1600 rpm K 0.87; 1600-1800 rpm K 0.89",
       "√5.99 = 2.447; 5.35/6.89 = 0.777 (or b2 = 5.99); 0.898 (truncated)", "evidence_table_6_10_6_11",
       "findings_printed A6"),
    _E("E6.8", "6", "Tables 6.5, 6.7, 6.12 vs B.3-B.6", "does not follow", "the summary means are not the means of the tests",
       "e.g. one-shot torque SE 18.2", "the mean of the ten tests of Table B.4 is 17.89; 21 of 24 means differ",
       "evidence_means_vs_appendix_b", "findings_printed A7"),
    _E("E6.9", "6", "Secs 6.4.1, 6.5 (Eqs 6.21-6.22)", "claim does not hold", "most 'no significant difference' outcomes are contradicted",
       "e.g. gain scheduling vs non-adaptive: 'all other parameters do not differ'",
       "the pooled t of Eq 6.22 on the printed means/sds exceeds the 10 % critical value in 12 cases "
       "(speed SE: t = 257); BHP SE (printed significant) gives t = 1.67 < 1.73", "evidence_t_tests",
       "findings_printed B10"),
    _E("E6.10", "6", "Sec 6.4.1 (raw samples)", "claim does not hold", "BHP SE is not significantly different on the raw tests",
       "gain scheduling improves BHP SE significantly", "p = 0.585 on the ten-test samples of Table B.4",
       "evidence_t_test_samples", "findings_printed B10"),
    _E("E6.11", "6", "Sec 6.1, l. 1160", "claim does not hold", "the zero-cancellation improvement is attributed to the wrong case",
       "'30-35 % improvements ... when the process zeros were cancelled'",
       "Tables 6.5/6.6: not cancelling is better in all four (17-36 %)", "evidence_zero_cancellation_claim",
       "findings_printed B11"),
    _E("E6.12", "6", "Secs 6.4.1, 6.5", "claim does not hold", "'up to 35 %' and 'up to 30 %' are not reproducible",
       "improvements 'up to 35 %' (vs one-shot) and 'up to 30 %' (vs non-adaptive)",
       "distance-from-1 improvements are 25 %, 54 %, 5 % and 50 %, 54 %", "evidence_improvement_percentages",
       "findings_printed B15"),
    _E("E6.13", "6", "Sec 6.6, l. 1474, 1480; Eq 6.23", "claim does not hold", "the two prefilters are swapped; √47.25 misprinted",
       "(0.66, 6.85) and (0.93, 7.82) 'with 1.45 rad/s'; (0.89, 2.07), (0.61, 2.66) 'with 6.5 rad/s'",
       "the first pair is Eqs 6.23-6.24 (6.5 rad/s), the second Tables 6.10/6.11 row 1 (1.45 rad/s); √47.25 = 6.874",
       "evidence_prefilter_swap", "findings_printed B12, findings_plant 4"),
    _E("E6.14", "6", "Sec 6.1, l. 1277", "claim does not hold", "delay range", "delays 'from 0.36 to 0.44 seconds'",
       "Tables B.1-B.2: 0.38-0.44 s", "evidence_one_shot_delays", "findings_printed B13"),
    _E("E6.15", "6", "Sec 6.1 (dominant poles)", "claim does not hold", "damping and frequency of the models",
       "ζ ≈ 0.9, ω_n ≈ 2.1 rad/s 'in all models except the first order'",
       "holds for cases 2-4 only (case 5 ζ 0.71, case 6 ζ 0.63). The zero statement of the same paragraph "
       "('between 0.3 and 0.8') holds as magnitudes: 8 of the 12 B(z) zeros of the ten Table B.1 models "
       "lie there", "evidence_damping_claim", "findings_printed B14"),
    _E("E6.16", "6", "Sec 6.2", "claim does not hold", "natural frequency trend", "ω_n 'increased with increasing engine speed'",
       "Tables 6.10/6.11 show it decreasing in both systems", "evidence_wn_trend", "findings_plant 5"),
    _E("E6.17", "6", "Sec 6.1 (step tests); listing IDENT", "listing vs text", "operating point and sign of the step tests",
       "step tests 'under idle conditions of zero torque and 1200 rpm'",
       "IDENT runs the throttle test at 1300 rpm and steps the speed reference down 1300 -> 1200 rpm, "
       "passing ACTIN = 100 for both: Table 6.3's gains are per rpm of reference decrease", None,
       "findings_plant 3, findings_strategies S10"),
    _E("E6.18", "6", "Sec 6.4.2, l. 1383", "misprint", "mean BHP SE of the adaptive tests", "6.51 BHP",
       "Table 6.12 prints 6.5; the mean of Table B.4 is 6.553", "evidence_text_bhp_se", "findings_printed A7"),
    _E("E6.19", "6", "Table 6.13", "misprint", "standard deviations copied from Table 6.6?", "sd of torque m 0.0210, BHP m 0.0184",
       "identical to Table 6.6's; cannot be checked (the non-adaptive tests are not tabulated)", "evidence_table_6_13_sds",
       "findings_printed C"),
    _E("E6.20", "6", "l. 1166, 1314, 1379, 1381, 1434, 1468; Eq 6.24", "misprint", "wrong cross-references and names",
       "Sec 5.5 (l. 1166); Tables 6.2 and 6.4 (l. 1314); 'Section 4.5', Figure 6.3 (l. 1379); 'Ydstin' (l. 1381); "
       "Sec 5.5 (l. 1434, 1468); Eq 6.24's left side D(s)/Cs",
       "Sec 5.3.1; Tables 6.8 and 6.9; Sec 4.4.3, Figure 6.8; Ydstie; Sec 5.6; D(s)/C(s)", None, "findings_printed C"),
    # ---------------------------------------------------------------- Appendix A
    _E("EA.1", "A", "Eqs A.15, A.19, A.23 (A.15-A.24)", "misprint", "sign of the last term of the third-derivative moment",
       "T_L0 − 3T_L1 + 3T_L2 + T_L3", "− T_L3 (Table 4.1; listing ynew=f0-3f1+3f2-f3, l. 2723)",
       "evidence_eq_a15_sign", "findings_ident 1, findings_printed C"),
    _E("EA.3", "A", "Eq A.21", "misprint", "a lost variable in the third-order model",
       "… + b₂ [du/dt] + b₃", "… + b₂ [du/dt] + b₃ u (the moments of Eqs A.22-A.24 use b₃ M_k[u])",
       "evidence_eq_a21"),
    _E("EA.2", "A", "l. 1529", "misprint", "wrong cross-reference", "Sec 5.1", "Sec 4.4", None, "findings_printed C"),
    # ---------------------------------------------------------------- Appendix B
    _E("EB.1", "B", "Table B.2, delay column", "misprint", "column heading", "T_f",
       "T_d (the speed-torque delay, as Table 6.3)", None, "findings_printed C"),
    # ---------------------------------------------------------------- listings
    _E("EC.1", "C", "forget (l. 4890-4914)", "listing error", "U-D factor read with the wrong packing",
       "k=i-1; k=k+n-j-1 (row-wise packing)", "rud stores U column-wise; for n = 4 forget uses U14 for U23 and "
       "vice versa, so w != φᵀPφ and Ydstie's λ is wrong", "evidence_forget_index", "findings_ident 7"),
    _E("EC.2", "C", "forget", "listing vs text", "λ is clamped from below", "Eqs 5.33-5.35 (no bound)",
       "if(lam.lt.lammin) lam=lammin, lammin = 0.95 in ENGINE", None, "findings_ident 7"),
    _E("EC.3", "C", "feedcom, branch nden=2, ndden=1 (zero test failed)", "listing error", "swapped models in the safe branch",
       "both sub-cases build pn1/dn1 · (s² + dd1 s + dd2)/((s + pd1)(...))",
       "the reciprocal ratio with the models swapped (dd2 does not exist for a first-order speed model); "
       "tuken implements the rule, G_d/G_p", None, "findings_design F8"),
    _E("EC.4", "C", "feedcom, other branches", "listing error", "argument slips",
       "nnum=1 passes bc for bc2; nden=2,ndden=2,nnum=1,ndnum=1 writes convert5 into cb1..cb3 then uses bc1..bc3; "
       "nden=2,ndden=3 calls tustin34 with cbd for cb4", "not emulated; tuken's generic feedforward has no branches",
       None, "findings_design F8"),
    _E("EC.5", "C", "tustin55, cb3 continuation line", "listing error", "lost operator",
       "-2.0*r2*tb4 @2.0*r*tb5", "an operator is missing between the terms; tuken's generic Tustin agrees with python-control",
       "evidence_tustin55", "findings_ident 9"),
    _E("EC.6", "C", "convert1, convert2", "listing error", "division by zero at ζ = 1", "closed forms with 1/(b − a)",
       "singular for a critically damped model; tuken falls back to the exact ZOH", "evidence_convert_zeta_one",
       "findings_ident 9"),
    _E("EC.7", "C", "control3i root test", "listing error", "the integrator root takes part in the stability test",
       "if(p1.gt.1.0) on all roots of R from the single-precision cubic formula",
       "z = 1 is a root of R by construction; a round-off of 1 + ε keeps the search going. tuken tests R1 only",
       None, "findings_design F3"),
    _E("EC.8", "C", "ONESHOT main loop, if(j.lt.(6+kdel)) DE(JJ)=DS(J-1)", "listing error", "second counter used for the period test",
       "the second counter j", "the period counter (ENGINE: if(jj.lt.8)); with j the feedforward leads the speed "
       "reference by KDEL periods after 6 s", None, "findings_strategies S2"),
    _E("EC.9", "C", "ENGINE, IF(T(JJ).LT.(0.2*IJ))", "listing vs text", "the 50 Hz reads are a burst",
       "the estimator samples at 50 Hz (filter constants for 0.02 s)",
       "the wait is outside the kk loop: ten reads back to back, then a wait", None, "findings_strategies S4"),
    _E("EC.10", "C", "ENGINE estimation pause", "listing error", "signed torque in the excitation test",
       "skip the update when abs(ut+us) < 20 or bb < 20", "bb is signed: every negative torque deviation pauses "
       "estimation; tuken uses |bb|", None, "findings_strategies S5"),
    _E("EC.11", "C", "ONESHOT vs ENGINE calibrations", "listing error", "the two programs disagree on calibrations",
       "speed = 491.4704 V + 8.6656 + 5.0 (ONESHOT), without + 5.0 (ENGINE); limit band 1.20-4.60 V vs 0.80-4.80 V; "
       "IMIN at 4.40 V vs 4.00 V", "one test cell has one calibration; tuken uses ENGINE's speed calibration and "
       "ONESHOT's limits", None, "findings_plant 6"),
    _E("EC.12", "C", "START", "listing vs text", "idle speed reference", "hard-coded count 2168",
       "1198.5 rpm; the formula 1.808925 · 1200 gives 2170", "evidence_start_count", "findings_plant 8"),
    _E("EC.13", "C", "tmodel5", "listing error", "a different initial covariance", "P(0) = 1e3 I",
       "all other tmodel* use 1e10 I; the small P(0) acts as a prior toward zero", None, "findings_ident 4"),
    _E("EC.14", "C", "tmodel1-6 (output filters)", "listing vs text", "ZOH filters on the measured torque",
       "Eqs 4.6-4.8 ZOH discretisation for both signals", "ZOH is exact for the actuator command only; on the torque "
       "it lags by h/2 and biases delay and parameters; tuken's default uses FOH for the output", None, "findings_ident 3"),
    _E("EC.16", "C", "control3i, q3 and q6", "listing error", "lost operators",
       "q3=-b**3-9.0*a*b*b-9.0*b*a*a-a**3 / @a2-a3-…; q6=3.0*a*b**3+9.0*a*a*b*b+3.0*a**3*b / @a3-b1*…",
       "each continuation line starts with a term and no operator, so the statements are not valid Fortran as "
       "printed; tuken solves the Diophantine equation directly (Eqs 6.15-6.17 are reproduced that way)",
       None, "findings_design"),
    _E("EC.17", "C", "design (one-shot), first-order branch", "listing error", "a call to a routine that does not exist",
       "if(int.eq.1) call controlii(b1,a1,tau,r1,s0,s1,t0,t1)",
       "the listing defines control1i (with these arguments) and no controlii", None, "findings_design"),
    _E("EC.18", "C", "ENGINE parameter checks", "listing vs text", "a damping-ratio reset the text does not describe",
       "Sec 5.6 gives only the range 2-7 for every parameter",
       "ENGINE also resets the estimate to Eq 4.35 when θ₁/(2√θ₂) < 0.7 or > 1.2; tuken's adaptive regulator "
       "does the same (damping_range=(0.7, 1.2))", None, "findings_strategies"),
    _E("EC.15", "C", "ONESHOT output file (loop 39)", "listing vs text", "feedback paired one second late",
       "(not stated)", "SPREF(J), TR(J) are written next to SPEED(J+1), TORQUE(J+1): the 1 s lag is part of what "
       "Table 6.5's regressions measure", None, "findings_strategies S9"),
)

_IDS = {e.id: e for e in ERRATA}
if len(_IDS) != len(ERRATA):   # pragma: no cover - guarded by the tests
    raise RuntimeError("duplicate erratum id")


def errata(chapter: str | None = None, kind: str | None = None) -> list[Erratum]:
    """The errata, optionally of one chapter (key of :data:`CHAPTERS`) and/or one kind."""
    if chapter is not None and chapter not in CHAPTERS:
        raise ValueError(f"chapter must be one of {tuple(CHAPTERS)}, got {chapter!r}")
    if kind is not None and kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    return [e for e in ERRATA if (chapter is None or e.chapter == chapter) and (kind is None or e.kind == kind)]


def by_id(ident: str) -> Erratum:
    try:
        return _IDS[ident]
    except KeyError:
        raise KeyError(f"no erratum {ident!r}; ids are {', '.join(_IDS)}") from None


def evidence(ident: str):
    """Compute the evidence of erratum ``ident`` (None for a textual one)."""
    return by_id(ident).compute()


def counts_by_kind() -> dict[str, int]:
    out = {k: 0 for k in KINDS}
    for e in ERRATA:
        out[e.kind] += 1
    return out


@dataclass(frozen=True, repr=False)
class ErrataSummary:
    """The summary table of the errata page: id, where, kind, one line, evidence type."""

    rows: tuple

    def to_markdown(self) -> str:
        lines = ["| id | where | kind | summary | evidence |", "|---|---|---|---|---|"]
        lines += [f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]} |" for r in self.rows]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_markdown()

    __repr__ = __str__

    def _repr_html_(self) -> str:
        from ..reference import provenance_html, split_line_refs
        refs: list[str] = []

        def cell(c):
            text, found = split_line_refs(str(c))
            refs.extend(found)
            return html.escape(text)
        body = "".join("<tr>" + "".join(f"<td>{cell(c)}</td>" for c in r) + "</tr>" for r in self.rows)
        return ("<table class='table table-striped'><thead><tr><th>id</th><th>where</th><th>kind</th>"
                f"<th>summary</th><th>evidence</th></tr></thead><tbody>{body}</tbody></table>"
                + provenance_html(refs))


def summary(chapter: str | None = None) -> ErrataSummary:
    """Summary rows (id, where, kind, summary, 'computed' | 'textual')."""
    return ErrataSummary(tuple((e.id, e.where, e.kind, e.summary, "computed" if e.evidence else "textual")
                               for e in errata(chapter)))


# numeric comparisons for the scorecard (printed vs recomputed)
TABLES: dict[str, Callable[[], ComparisonTable]] = {
    "errata-table3.1-si-units": evidence_table_3_1,
    "errata-eq6.3-6.9-tau": evidence_tau,
    "errata-table6.2-6.4-roots": evidence_roots_tables,
    "errata-table6.10-6.11-derived": evidence_table_6_10_6_11,
    "errata-table6.5-6.7-6.12-means": evidence_means_vs_appendix_b,
}


#: The groups that belong on the scorecard: printed tables recomputed from other printed inputs.
#: ("errata-eq6.3-6.9-tau" is evidence for the tau erratum; the designs themselves are scored in ch5.)
SCORECARD = ("errata-table3.1-si-units", "errata-table6.2-6.4-roots", "errata-table6.10-6.11-derived",
             "errata-table6.5-6.7-6.12-means")


# group-level classifications (simulated-cell rows, by construction, borderline) for direct calls too
from ._rules import scored_tables  # noqa: E402

TABLES = scored_tables(TABLES, globals())
