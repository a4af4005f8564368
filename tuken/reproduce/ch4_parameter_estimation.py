"""Chapter 4 (parameter estimation): the printed numbers, printed beside recomputed.

Every *computed* value comes from :mod:`tuken.ident` run on the dissertation's stated
inputs; every *printed* value comes from :mod:`tuken.reference` (or, for the Poisson
filter constants, from :data:`LISTING_FILTER_CONSTANTS`, typed from the Fortran listing).
One :class:`~tuken.scorecard.Comparison` per printed number.

Groups (:data:`TABLES`):

``ch4-filter-constants``
    the ZOH discretisation of 1/(s+1)^(k+1), k = 0..3, at h = 0.02 s against the constants
    typed into ``tmodel4``-``tmodel6`` (``bf1 .. afo4``); half a unit of the listing's last digit.
``eq4.20-from-eq4.19``
    exact ZOH sampling of Eq 4.19 at 50 Hz against Eq 4.20; tolerance half a unit of the
    printed last digit.
``table4.2-monte-carlo`` / ``table4.3-monte-carlo``
    seeded Monte Carlo of the Section 4.3.3 experiment (:func:`tuken.ident.monte_carlo`),
    :data:`MC_SEEDS` seeds, :data:`MC_SAMPLES` samples (the text gives no record length;
    500 is the length of the listing's identification records), NSR = noise variance /
    input variance (the text's definition, line 425).  The printed value is *one* run of
    an unknown seed, so the tolerance is twice the spread (standard deviation over seeds)
    of a single run plus half a unit of the printed digit: "reproduced" means the printed
    number is a plausible draw of the same experiment.  CMI is compared with ``"pmf"``
    (PMF least squares, lam = 1, first-order-hold output filters: the only PMF variant that
    gives the printed noise-free row, which equals Eq 4.20), DMI with ``"els"``
    (Eqs 4.21-4.24, P(0) = 1e10 as the listing's ``rud``).  SRIVC and the listing-style ZOH PMF are shown beside
    them by :func:`side_by_side_4_2` / :func:`side_by_side_4_3` (not printed, so not scored).
``table4.2-monte-carlo-N250``
    the same experiment and rule under the *second reading* of Table 4.2's unstated record
    length: :data:`MC_SAMPLES_TEXT` = 250 samples, the 5 s at 50 Hz of the text's own
    identification records (Section 4.4.1: "sampled at a 50 Hz sampling rate for 5 seconds",
    J summed over 250 samples).  The first reading (:data:`MC_SAMPLES`, 500) is the length of
    the listing's identification arrays.  Both groups are scored; the record length and the
    filters are stated in every row's reason.
``eq4.35``
    (i) Eq 4.35's common denominator sampled (ZOH) at the 5 Hz control rate against the
    plant hard-coded in PROGRAM ENGINE's design (a1, a2 agree; b1, b2 are 1.6 % above the
    sampled 5.55 part: ``book/findings/findings_printed.md`` A2), and the 4.15 part against the
    listing's ``cb1``/``cb2`` numerators; (ii) a round trip: the streaming MISO estimator
    (:class:`tuken.ident.MISOEstimator`) re-identifies Eq 4.35 from a noise-free record
    *generated from Eq 4.35* with Fig 4.9-style steps (:func:`fig_4_9_record`); the 1991
    record does not exist, so this checks the estimator, not the printed numbers.
``table6.1-model1``
    the printed selected case-5 model of Table 6.1 (delay 0.38 s, 100-unit step, no noise)
    re-identified with model 1 by ``identify_step(method="pmf-1991")``; tolerance half a
    unit of the printed digit plus the spread that rounding of the case-5 coefficients
    (+-0.005, :data:`ROUNDING_SAMPLES` uniform samples, ``seed=0``) causes.

Findings used: ``book/findings/findings_ident.md`` items 2, 3, 5, 10-12; ``book/findings/findings_printed.md``
A2.  The full Monte Carlo (more seeds, longer records) is one call:
``tuken.ident.monte_carlo(levels, n_samples=2000, seeds=range(50))``.
"""
from __future__ import annotations

import html
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import scipy.signal

from .. import reference
from ..comparison import RULES, Comparison, ComparisonTable
from ..comparison import monte_carlo as monte_carlo_row
from ..ident import MISOEstimator, identify_step, monte_carlo, poisson_filter_coefficients, step_record, zoh

__all__ = ["TABLES", "LISTING_FILTER_CONSTANTS", "MC_SEEDS", "MC_SAMPLES", "MC_SAMPLES_TEXT",
           "TABLE_4_2_READINGS", "ROUNDING_SAMPLES", "MC_SEEDS_SECOND", "SIDE_SEEDS", "MC_GROUPS",
           "second_seed_set_tables", "table_4_2_text_reading_table",
           "TABLE_4_2_LEVELS", "ELS_P0", "TABLE_4_3_LEVELS", "filter_constants_table", "eq_4_20_table",
           "table_4_2_table", "table_4_3_table", "eq_4_35_table", "table_6_1_model1_table",
           "table_4_2_monte_carlo", "table_4_3_monte_carlo", "side_by_side_4_2", "side_by_side_4_3",
           "SideBySide", "fig_4_9_record", "Fig49Record", "reidentify_eq_4_35", "case5_model"]

#: Poisson filter constants typed in the Fortran listing (``tmodel4``-``tmodel6``, seed text
#: lines 2689-2713; the same values appear in every ``tmodel*`` and PROGRAM ENGINE).
#: Reference data, name -> (value, line).
LISTING_FILTER_CONSTANTS = {
    "bf1": (0.0198013267, 2689), "af1": (-.980198673306755, 2690),
    "bs1": (0.197353227109592e-3, 2691), "bs2": (0.19473931170301e-3, 2692),
    "as1": (-1.960397346613511, 2693), "as2": (0.9607894391522323, 2694),
    "bt1": (0.131349244814061e-5, 2695), "bt2": (0.517578714848144e-5, 2696),
    "bt3": (0.127467285840344e-5, 2697),
    "at1": (-2.940596019920266, 2698), "at2": (2.88236831745697, 2699), "at3": (-0.941764533584249, 2700),
    "bfo1": (0.065608839472375e-7, 2701), "bfo2": (0.710248151403192e-7, 2702),
    "bfo3": (0.698974599311342e-7, 2703), "bfo4": (0.062533999506398e-7, 2704),
    "afo1": (-3.920794693227021, 2710), "afo2": (5.764736634913939, 2711),
    "afo3": (-3.767058134336995, 2712), "afo4": (0.923116346386636, 2713),
}

#: the seeds of the scored Monte Carlo of Tables 4.2 and 4.3: enough that a second, disjoint set
#: (:data:`MC_SEEDS_SECOND`) changes no status outside the borderline rows
#: (``tests/test_reproduce_ch4_parameter_estimation.py::test_a_second_seed_set_changes_no_settled_status``)
#: the same constants as the listing prints them (their digits fix the half unit of the rule)
LISTING_FILTER_TEXT = {
    "bf1": "0.0198013267",
    "af1": "-.980198673306755",
    "bs1": "0.197353227109592e-3",
    "bs2": "0.19473931170301e-3",
    "as1": "-1.960397346613511",
    "as2": "0.9607894391522323",
    "bt1": "0.131349244814061e-5",
    "bt2": "0.517578714848144e-5",
    "bt3": "0.127467285840344e-5",
    "at1": "-2.940596019920266",
    "at2": "2.88236831745697",
    "at3": "-0.941764533584249",
    "bfo1": "0.065608839472375e-7",
    "bfo2": "0.710248151403192e-7",
    "bfo3": "0.698974599311342e-7",
    "bfo4": "0.062533999506398e-7",
    "afo1": "-3.920794693227021",
    "afo2": "5.764736634913939",
    "afo3": "-3.767058134336995",
    "afo4": "0.923116346386636",
}

MC_SEEDS = tuple(range(100))
#: the second, disjoint seed set (:func:`second_seed_set_tables`)
MC_SEEDS_SECOND = tuple(range(100, 200))
#: the seeds of the side-by-side tables of every estimator (:func:`side_by_side_4_2`): not scored
SIDE_SEEDS = tuple(range(5))
#: P(0) of the ELS: the listing's ``rud`` starts every estimator at 1e10 I; with 1e3 (the
#: ``tuken.ident`` default) ELS has not converged on the noise-free record in 500 samples
#: (a1 = 1.35 instead of the exact 1.9404 the printed DMI 0 % row shows).
ELS_P0 = 1e10
MC_SAMPLES = 500
#: the second reading of Table 4.2's unstated record length: 250 samples, the 5 s at 50 Hz of the
#: text's identification records (Section 4.4.1); :data:`MC_SAMPLES` is the listing's 500
MC_SAMPLES_TEXT = 250
#: the two readings of Table 4.2's N: record length -> where it comes from
TABLE_4_2_READINGS = {MC_SAMPLES: "the listing's identification records (500 samples, 10 s at 50 Hz)",
                      MC_SAMPLES_TEXT: "the text's identification records (Section 4.4.1: 5 s at 50 Hz, "
                                       "250 samples)"}
ROUNDING_SAMPLES = 8
TABLE_4_2_LEVELS = (0, 5, 15, 30, 50, 80)
TABLE_4_3_LEVELS = ((10, 0.2), (30, 0.2), (50, 0.2), (10, 1.0), (30, 1.0), (50, 1.0),
                    (10, 5.0), (30, 5.0), (50, 5.0))
_COLS = ("a_1", "a_2", "b_1", "b_2", "SSE")
_SCALE = np.array([1.0, 1.0, 1e3, 1e3, 1.0])   # b in units of 1e-3, as printed


def _half(v) -> float:
    try:
        return reference.half_unit(v)
    except TypeError:
        return 0.0


# ------------------------------------------------------------------ filter constants
def _bank_constants() -> dict:
    bank = poisson_filter_coefficients(h=0.02, lam=1.0, order=3, hold="zoh")
    names = (("bf1",), ("bs1", "bs2"), ("bt1", "bt2", "bt3"), ("bfo1", "bfo2", "bfo3", "bfo4"))
    anames = (("af1",), ("as1", "as2"), ("at1", "at2", "at3"), ("afo1", "afo2", "afo3", "afo4"))
    out = {}
    for k in range(4):
        for i, n in enumerate(names[k]):
            out[n] = float(bank.num[k][i + 1])
        for i, n in enumerate(anames[k]):
            out[n] = float(bank.den[k][i + 1])
    return out


def filter_constants_table() -> ComparisonTable:
    """Eqs 4.6-4.8 / Fig 4.1: ZOH Poisson filters (h = 0.02 s, lam = 1) vs the listing's constants.

    The recomputed rule: within half a unit of the last digit the listing prints; *consistent*
    within the floating-point precision of our computation (four units in the last place of a
    double), which is coarser than the half unit for a constant typed to 16 significant digits.
    """
    ours = _bank_constants()
    rows = []
    for name, (val, line) in LISTING_FILTER_CONSTANTS.items():
        k = {"f": 0, "s": 1, "t": 2, "o": 3}[name[-2] if name[-2] in "fsto" else name[1]]
        printed = reference.PrintedNumber(LISTING_FILTER_TEXT[name])
        ulp4 = 4 * float(np.spacing(abs(ours[name])))
        hu = printed.half_unit
        rel = abs(ours[name] / float(printed) - 1)
        row = Comparison("Listing (tmodel4-6)", f"{name} (1/(s+1)^{k + 1})", printed, ours[name], hu,
                         reach=ulp4 if ulp4 > hu else None, key=f"Listing tmodel4-6 | {name}",
                         reason=f"exact ZOH of 1/(s+1)^(k+1) at h = 0.02 s (sampled step response); "
                                f"relative deviation {rel:.1e}")
        if row.borderline:
            row = replace(row, borderline_reason="the deviation is within the precision of a double of the "
                                                 "printed half unit, so which side of it the value falls on "
                                                 "is rounding noise")
        rows.append(row)
    return ComparisonTable("Poisson filter constants: computed vs typed in the listing", tuple(rows),
                           note="recomputed rule at the listing's own digits: half a unit of the last printed "
                                "digit; consistent within four units in the last place of a double. "
                                "Numerator z^0 terms are 0 (ZOH).")


# -------------------------------------------------------------------------- Eq 4.20
def eq_4_20_table() -> ComparisonTable:
    """Eq 4.20 from Eq 4.19 by exact zero-order-hold sampling at 50 Hz."""
    e19 = reference.equation("4.19")
    e20 = reference.equation("4.20")
    nz, dz, _ = zoh(np.array(e19["num"], float) * float(e19["scale"]), np.array(e19["den"], float), 0.02)
    nz = nz[-2:] / float(e20["scale"])
    rows = [
        Comparison("Eq 4.20", "B(z): coefficient of z (x1e-4)", e20["num"][0], float(nz[0]), _half(e20["num"][0]),
                   reason="ZOH of Eq 4.19 at T = 0.02 s"),
        Comparison("Eq 4.20", "B(z): coefficient of z^0 (x1e-4)", e20["num"][1], float(nz[1]), _half(e20["num"][1]),
                   reason="ZOH of Eq 4.19 at T = 0.02 s"),
        Comparison("Eq 4.20", "A(z): coefficient of z", e20["den"][1], float(dz[1]), _half(e20["den"][1]),
                   reason="ZOH of Eq 4.19 at T = 0.02 s"),
        Comparison("Eq 4.20", "A(z): coefficient of z^0", e20["den"][2], float(dz[2]), _half(e20["den"][2]),
                   reason="ZOH of Eq 4.19 at T = 0.02 s"),
    ]
    return ComparisonTable("Eq 4.20: Eq 4.19 sampled at 50 Hz", tuple(rows))


# ---------------------------------------------------------------- Tables 4.2 / 4.3
@lru_cache(maxsize=8)
def table_4_2_monte_carlo(n_samples: int = MC_SAMPLES, seeds: tuple = SIDE_SEEDS,
                          methods: tuple = ("pmf-zoh", "pmf", "els", "srivc")):
    """:func:`tuken.ident.monte_carlo` at the Table 4.2 noise levels (default: all four methods,
    :data:`SIDE_SEEDS`; the scored table runs ``pmf`` and ``els`` over :data:`MC_SEEDS`)."""
    return monte_carlo(TABLE_4_2_LEVELS, n_samples, tuple(seeds), methods=tuple(methods), els_p0=ELS_P0)


@lru_cache(maxsize=8)
def table_4_3_monte_carlo(n_samples: int = MC_SAMPLES, seeds: tuple = SIDE_SEEDS,
                          methods: tuple = ("pmf-zoh", "pmf", "srivc")):
    """:func:`tuken.ident.monte_carlo` at the Table 4.3 (NSR, tau) levels (default: PMF variants and
    SRIVC, :data:`SIDE_SEEDS`; the scored table runs ``pmf`` over :data:`MC_SEEDS`)."""
    return monte_carlo(TABLE_4_3_LEVELS, n_samples, tuple(seeds), methods=tuple(methods))


def _mc_rows(source, label, printed_row, mean, std, n_seeds, reason):
    rows = []
    for j, col in enumerate(_COLS):
        p = printed_row[col]
        mu, sd = float(mean[j] * _SCALE[j]), float(std[j] * _SCALE[j])
        unit = "x1e-3" if col.startswith("b") else ""
        rows.append(monte_carlo_row(source, f"{label} {col}", p, mu, sd, _half(p), n_runs=n_seeds, unit=unit,
                                    key=f"{source} | {label} | {col}",
                                    reason=f"mean of {n_seeds} seeds, spread of one run {sd:.4g}; {reason}"))
    return rows


def table_4_2_table(n_samples: int = MC_SAMPLES, seeds: tuple = MC_SEEDS) -> ComparisonTable:
    """Table 4.2: CMI (PMF) and DMI (ELS) at every printed NSR, seeded Monte Carlo of ``n_samples``
    samples per record (the text gives no record length: :data:`TABLE_4_2_READINGS`)."""
    mc = table_4_2_monte_carlo(n_samples, tuple(seeds), ("pmf", "els"))
    t = reference.load("4.2")
    reading = TABLE_4_2_READINGS.get(n_samples, "a record length of the caller's choice")
    rows = []
    for r in t.as_dicts():
        i = TABLE_4_2_LEVELS.index(int(r["NSR"]))
        method = "pmf" if r["method"] == "CMI" else "els"
        why = (f"PMF LS, lam = 1, FOH output filters, N = {n_samples:d}, NSR = var(e)/var(u)" if method == "pmf"
               else f"recursive ELS (Eqs 4.21-4.24), P(0) = 1e10, N = {n_samples:d}, NSR = var(e)/var(u)")
        rows += _mc_rows("Table 4.2", f"{r['method']} NSR {r['NSR']}%", r, mc.mean[method][i], mc.std[method][i],
                         len(mc.seeds), f"{why}; N read as {reading}")
    return ComparisonTable(f"Table 4.2: PMF vs ELS, seeded Monte Carlo ({_seed_text(mc.seeds)}, N = {n_samples}: "
                           f"{reading})", tuple(rows), note=RULES["monte-carlo"])


def _seed_text(seeds) -> str:
    seeds = tuple(seeds)
    if seeds == tuple(range(seeds[0], seeds[0] + len(seeds))):
        return f"{len(seeds)} seeds, {seeds[0]}-{seeds[-1]}"
    return f"seeds {list(seeds)}"


def table_4_2_text_reading_table(seeds: tuple = MC_SEEDS) -> ComparisonTable:
    """Table 4.2 under the second reading of its unstated N: :data:`MC_SAMPLES_TEXT` (250) samples,
    the 5-s records of Section 4.4.1 (same estimators, filters, seeds and rule as :func:`table_4_2_table`)."""
    return table_4_2_table(MC_SAMPLES_TEXT, seeds)


def table_4_3_table(n_samples: int = MC_SAMPLES, seeds: tuple = MC_SEEDS) -> ComparisonTable:
    """Table 4.3: PMF in coloured noise (white noise through 1/(tau s + 1), Fig 4.5)."""
    mc3 = table_4_3_monte_carlo(n_samples, tuple(seeds), ("pmf",))
    mc2 = table_4_2_monte_carlo(n_samples, tuple(seeds), ("pmf", "els"))
    t = reference.load("4.3")
    rows = []
    for r in t.as_dicts():
        if r["tau"] is None:
            mean, std = mc2.mean["pmf"][0], mc2.std["pmf"][0]
            label = "NSR 0%"
        else:
            i = TABLE_4_3_LEVELS.index((int(r["NSR"]), float(r["tau"])))
            mean, std = mc3.mean["pmf"][i], mc3.std["pmf"][i]
            label = f"NSR {r['NSR']}% tau {r['tau']} s"
        rows += _mc_rows("Table 4.3", label, r, mean, std, len(mc3.seeds),
                         f"PMF LS (FOH output), coloured noise scaled to var(u), N = {n_samples:d}")
    return ComparisonTable(f"Table 4.3: PMF in coloured noise, seeded Monte Carlo ({_seed_text(mc3.seeds)}, "
                           f"N = {n_samples})", tuple(rows),
                           note=RULES["monte-carlo"])


@dataclass(frozen=True)
class SideBySide:
    """Printed rows beside the Monte-Carlo mean +- spread of several estimators.

    ``printed``: list of (label, printed 5-tuple in table units); ``computed[method]``: list of
    (mean 5-array, std 5-array) in table units (b in 1e-3), aligned with ``printed``."""

    title: str
    printed: tuple
    computed: dict
    note: str = ""

    def to_text(self) -> str:
        lines = [self.title]
        for i, (label, p) in enumerate(self.printed):
            lines.append(f"{label}")
            lines.append("  printed        " + "  ".join(f"{c}={v:9.4f}" for c, v in zip(_COLS, p)))
            for m, vals in self.computed.items():
                mu, sd = vals[i]
                lines.append(f"  {m:13s}  " + "  ".join(f"{c}={a:9.4f}±{b:.4f}" for c, a, b in zip(_COLS, mu, sd)))
        return "\n".join(lines)

    __str__ = to_text

    def _repr_html_(self) -> str:
        head = "<tr><th>level</th><th>estimator</th>" + "".join(
            f"<th>{c}{' ×1e-3' if c.startswith('b') else ''}</th>" for c in _COLS) + "</tr>"
        body = []
        for i, (label, p) in enumerate(self.printed):
            n = 1 + len(self.computed)
            body.append(f"<tr><td rowspan='{n}'>{html.escape(label)}</td><td><b>printed</b></td>"
                        + "".join(f"<td><b>{v:.4f}</b></td>" for v in p) + "</tr>")
            for m, vals in self.computed.items():
                mu, sd = vals[i]
                body.append(f"<tr><td>{html.escape(m)}</td>" + "".join(
                    f"<td>{a:.4f} ± {b:.4f}</td>" for a, b in zip(mu, sd)) + "</tr>")
        note = f"<p><em>{html.escape(self.note)}</em></p>" if self.note else ""
        return (f"<div><p><b>{html.escape(self.title)}</b></p><table class='table table-striped'>"
                f"<thead>{head}</thead><tbody>{''.join(body)}</tbody></table>{note}</div>")


def _pack(mc, i, m):
    return (np.asarray(mc.mean[m][i]) * _SCALE, np.asarray(mc.std[m][i]) * _SCALE)


def side_by_side_4_2(n_samples: int = MC_SAMPLES, seeds: tuple = SIDE_SEEDS) -> SideBySide:
    """Table 4.2 printed beside pmf-zoh (the listing's filters), pmf, els and srivc."""
    mc = table_4_2_monte_carlo(n_samples, tuple(seeds))
    t = reference.load("4.2")
    pr = {(r["method"], int(r["NSR"])): tuple(float(r[c]) for c in _COLS) for r in t.as_dicts()}
    printed, comp = [], {m: [] for m in ("pmf-zoh", "pmf", "els", "srivc")}
    for i, nsr in enumerate(TABLE_4_2_LEVELS):
        for meth, cols in (("CMI", ("pmf-zoh", "pmf", "srivc")), ("DMI", ("els",))):
            printed.append((f"{meth} NSR {nsr}%", pr[(meth, nsr)]))
            for m in comp:
                comp[m].append(_pack(mc, i, m))
    return SideBySide(f"Table 4.2, printed vs mean ± spread over seeds {list(mc.seeds)} (N = {n_samples})",
                      tuple(printed), {m: tuple(v) for m, v in comp.items()},
                      note="Every estimator is shown on every printed row; CMI rows compare with the PMF "
                           "estimators and SRIVC, DMI rows with ELS.")


def side_by_side_4_3(n_samples: int = MC_SAMPLES, seeds: tuple = SIDE_SEEDS) -> SideBySide:
    """Table 4.3 printed beside pmf-zoh, pmf and srivc."""
    mc3 = table_4_3_monte_carlo(n_samples, tuple(seeds))
    t = reference.load("4.3")
    printed, comp = [], {m: [] for m in ("pmf-zoh", "pmf", "srivc")}
    for r in t.as_dicts():
        if r["tau"] is None:
            continue
        i = TABLE_4_3_LEVELS.index((int(r["NSR"]), float(r["tau"])))
        printed.append((f"NSR {r['NSR']}% tau {r['tau']} s", tuple(float(r[c]) for c in _COLS)))
        for m in comp:
            comp[m].append(_pack(mc3, i, m))
    return SideBySide(f"Table 4.3, printed vs mean ± spread over seeds {list(mc3.seeds)} (N = {n_samples})",
                      tuple(printed), {m: tuple(v) for m, v in comp.items()})


# -------------------------------------------------------------------------- Eq 4.35
@dataclass(frozen=True)
class Fig49Record:
    """A synthetic Fig 4.9/4.10 record generated from Eq 4.35 (h = 0.02 s).

    ``u``, ``s_ref``: the commanded step inputs (throttle units, speed-reference units);
    ``u_delayed``, ``s_delayed``: the same delayed by 0.4 s (what the estimator is fed, as
    in PROGRAM ENGINE); ``torque``: exact sampled response of Eq 4.35 plus white noise of
    standard deviation ``noise_std`` (``seed``); ``torque_clean``: without noise."""

    t: np.ndarray
    u: np.ndarray
    s_ref: np.ndarray
    u_delayed: np.ndarray
    s_delayed: np.ndarray
    torque: np.ndarray
    torque_clean: np.ndarray
    noise_std: float
    seed: int | None


def _zoh_step(num, den, h, n, k_on, amp):
    nz, dz, _ = zoh(num, den, h)
    b = np.concatenate([np.zeros(dz.size - nz.size), nz])
    u = np.zeros(n)
    u[k_on:] = amp
    return scipy.signal.lfilter(b, dz, u)


def fig_4_9_record(noise_std: float = 0.0, seed: int | None = 0, duration_s: float = 30.0,
                   throttle_step=(1.0, 50.0), speed_step=(12.0, 30.0), h: float = 0.02) -> Fig49Record:
    """Step inputs to the throttle and the speed reference (Fig 4.9, whose image and data are
    not available: the step times and sizes here are ours) and the load torque of Eq 4.35.

    ``throttle_step``/``speed_step``: (time [s], size).  Steps fall on sample instants; the
    0.4 s delay of Eq 4.35 is 20 samples."""
    if noise_std < 0 or not np.isfinite(noise_std):
        raise ValueError(f"noise_std must be >= 0, got {noise_std!r}")
    rows = reference.load("eq4.35").as_dicts()
    den = np.array(rows[0]["den"], float)
    delay = float(rows[0]["delay_s"])
    n = int(round(duration_s / h))
    t = h * np.arange(n)
    d = int(round(delay / h))
    ku, ks = int(round(throttle_step[0] / h)), int(round(speed_step[0] / h))
    if not (0 <= ku < n - d and 0 <= ks < n - d):
        raise ValueError("step times must lie inside the record (minus the 0.4 s delay)")
    u = np.where(np.arange(n) >= ku, throttle_step[1], 0.0)
    s = np.where(np.arange(n) >= ks, speed_step[1], 0.0)
    clean = (_zoh_step(np.array(rows[0]["num"], float), den, h, n, ku + d, throttle_step[1])
             + _zoh_step(np.array(rows[1]["num"], float), den, h, n, ks + d, speed_step[1]))
    noisy = clean + (np.random.default_rng(seed).normal(0.0, noise_std, n) if noise_std > 0 else 0.0)
    ud = np.where(np.arange(n) >= ku + d, throttle_step[1], 0.0)
    sd = np.where(np.arange(n) >= ks + d, speed_step[1], 0.0)
    return Fig49Record(t, u, s, ud, sd, noisy, clean, float(noise_std), seed)


def reidentify_eq_4_35(record: Fig49Record | None = None, output_hold: str = "foh", forgetting=1.0,
                       return_history: bool = False):
    """Run :class:`tuken.ident.MISOEstimator` (PMF lam = 1, U-D RLS, P(0) = 1e6) over a
    Fig 4.9 record; returns theta = (a1, a2, b1, c1) (and the history, shape (N, 4))."""
    rec = fig_4_9_record() if record is None else record
    est = MISOEstimator(output_hold=output_hold, forgetting=forgetting)
    hist = np.empty((rec.t.size, 4))
    for j in range(rec.t.size):
        hist[j] = est.update(rec.torque[j], rec.u_delayed[j], rec.s_delayed[j])
    return (est.theta.copy(), hist) if return_history else est.theta.copy()


def _sampled_35(bu, bs, den):
    nz_u, dz, _ = zoh([bu], den, 0.2)
    nz_s, _, _ = zoh([bs], den, 0.2)
    return np.array([dz[1], dz[2], nz_u[-2], nz_u[-1], nz_s[-2], nz_s[-1]])


@lru_cache(maxsize=1)
def _eq_4_35_band():
    """ZOH(0.2 s) of Eq 4.35 and the largest change when its printed coefficients move
    within their rounding (+-0.005; 200 uniform samples, seed 0)."""
    rows35 = reference.load("eq4.35").as_dicts()
    den = np.array(rows35[0]["den"], float)
    bu, bs = float(rows35[0]["num"][0]), float(rows35[1]["num"][0])
    nominal = _sampled_35(bu, bs, den)
    rng = np.random.default_rng(0)
    dev = np.zeros(6)
    for _ in range(200):
        e = rng.uniform(-0.005, 0.005, 4)
        v = _sampled_35(bu + e[0], bs + e[1], den + np.r_[0.0, e[2:]])
        dev = np.maximum(dev, np.abs(v - nominal))
    return nominal, dev


def eq_4_35_table() -> ComparisonTable:
    """Eq 4.35 against the listing's safe plant, and the MISO round trip.

    Tolerance of the sampled coefficients: half a unit of the listing's digit plus the
    change that rounding Eq 4.35's printed coefficients (+-0.005) can cause."""
    rows35 = reference.load("eq4.35").as_dicts()
    den = np.array(rows35[0]["den"], float)
    (a1z, a2z, b1z, b2z, c1z, c2z), band = _eq_4_35_band()
    dz = (1.0, a1z, a2z)
    nz_u, nz_s = (b1z, b2z), (c1z, c2z)
    c = reference.claim
    order = ("listing.safe_a1", "listing.safe_a2", "listing.safe_b1", "listing.safe_b2",
             "listing.safe_cb1_numerator", "listing.safe_cb2_numerator")

    def tol(name):
        return _half(c(name)) + float(band[order.index(name)])
    out = [
        Comparison("Eq 4.35 / ENGINE", "A(z) at 0.2 s: coefficient of z (listing a1)", c("listing.safe_a1"),
                   float(dz[1]), tol("listing.safe_a1"), reason="ZOH of the Eq 4.35 denominator at 5 Hz"),
        Comparison("Eq 4.35 / ENGINE", "A(z) at 0.2 s: coefficient of z^0 (listing a2)", c("listing.safe_a2"),
                   float(dz[2]), tol("listing.safe_a2"), reason="ZOH of the Eq 4.35 denominator at 5 Hz"),
        Comparison("Eq 4.35 / ENGINE", "throttle part B(z): b1 (listing b1)", c("listing.safe_b1"), float(nz_u[0]),
                   tol("listing.safe_b1"), reason="listing's b1, b2 are 1.6 % above the sampled 5.55 part "
                                                       "(gain ~5.64; findings_printed A2)"),
        Comparison("Eq 4.35 / ENGINE", "throttle part B(z): b2 (listing b2)", c("listing.safe_b2"), float(nz_u[1]),
                   tol("listing.safe_b2"), reason="as b1: the listing's safe plant has gain ~5.64"),
        Comparison("Eq 4.35 / ENGINE", "speed part: cb1 numerator", c("listing.safe_cb1_numerator"),
                   float(nz_s[0]), tol("listing.safe_cb1_numerator"),
                   reason="ZOH of 4.15/(s^2+3.76s+4.34) at 5 Hz"),
        Comparison("Eq 4.35 / ENGINE", "speed part: cb2 numerator", c("listing.safe_cb2_numerator"),
                   float(nz_s[1]), tol("listing.safe_cb2_numerator"),
                   reason="ZOH of 4.15/(s^2+3.76s+4.34) at 5 Hz"),
    ]
    printed = (den[1], den[2], rows35[0]["num"][0], rows35[1]["num"][0])
    names = ("a1", "a2", "b1 (throttle)", "c1 (speed)")
    for hold, rtol, why in (("foh", 0.01, "round trip, FOH torque filters: recovers the generating model"),
                           ("zoh", 0.01, "round trip with the listing's ZOH torque filters: ~3-4 % bias "
                                         "(findings_ident 3)")):
        th = reidentify_eq_4_35(output_hold=hold)
        for nm, p, v in zip(names, printed, th):
            out.append(Comparison("Eq 4.35 (round trip)", f"{nm}, MISO PMF + U-D RLS, {hold.upper()} output",
                                  p, float(v), rtol, relative=True, by_construction=hold == "foh",
                                  reason=why + "; record generated from Eq 4.35 (the 1991 record does not exist)"))
    return ComparisonTable("Eq 4.35: the MISO model, sampled and re-identified", tuple(out))


# ---------------------------------------------------------------- Table 6.1, model 1
def case5_model(row=None):
    """(num, den, delay_s) of the selected case-5 model of Table 6.1 (printed values)."""
    r = reference.load("6.1").row(case=5) if row is None else row
    return (np.array([r["b_1"], r["b_2"]], float), np.array([1.0, r["a_1"], r["a_2"], r["a_3"]], float),
            float(r["T_f"]))


def _model1(num, den, delay):
    y = step_record(num, den, delay, amplitude=100.0)
    c = identify_step(y, 100.0, models=(1,), method="pmf-1991").candidate(1)
    return np.array([c.delay_s, c.den[1], c.num[0], c.sse])


@lru_cache(maxsize=1)
def _model1_band():
    num, den, delay = case5_model()
    nominal = _model1(num, den, delay)
    rng = np.random.default_rng(0)
    samples = []
    for _ in range(ROUNDING_SAMPLES):
        dn = num + rng.uniform(-0.005, 0.005, num.size)
        dd = den + np.r_[0.0, rng.uniform(-0.005, 0.005, 3)]
        samples.append(_model1(dn, dd, delay + rng.uniform(-0.005, 0.005)))
    return nominal, np.max(np.abs(np.array(samples) - nominal), axis=0)


def table_6_1_model1_table() -> ComparisonTable:
    """Table 6.1 row 1: case 5 re-identified with model 1, the listing's way (pmf-1991)."""
    row = reference.load("6.1").row(case=1)
    nominal, band = _model1_band()
    out = []
    for j, (col, label) in enumerate((("T_f", "delay T_f"), ("a_1", "a_1"), ("b_1", "b_1"), ("SSE", "SSE"))):
        p = row[col]
        out.append(Comparison("Table 6.1", f"model 1 {label} (from case 5, pmf-1991)", p, float(nominal[j]),
                              _half(p) + float(band[j]), unit="s" if col == "T_f" else "",
                              reason="synthetic noise-free record of the printed case-5 model; tolerance "
                                     "includes the effect of its rounding"))
    return ComparisonTable("Table 6.1, model 1: re-identification of the selected case-5 model", tuple(out),
                           note="The 1991 torque records do not exist; the record is generated from the printed "
                                "case-5 model, so only the model-1 row (a misfit of that model) can be checked.")


TABLES = {
    "ch4-filter-constants": filter_constants_table,
    "eq4.20-from-eq4.19": eq_4_20_table,
    "table4.2-monte-carlo": table_4_2_table,
    "table4.2-monte-carlo-N250": table_4_2_text_reading_table,
    "table4.3-monte-carlo": table_4_3_table,
    "eq4.35": eq_4_35_table,
    "table6.1-model1": table_6_1_model1_table,
}


# group-level classifications (simulated-cell rows, by construction, borderline) for direct calls too
def table_identities(n_samples: int = 400, seed: int = 0, lam: float = 1.0, h: float = 0.02) -> dict:
    """Table 4.1 checked numerically on a random signal with :func:`tuken.ident.derivative_moment`.

    f = G v with G(s) = 1/(s+2)^5 and v seeded white noise held constant between samples,
    so every derivative f^(i) (i <= 4) and every moment is an exact ZOH computation:
    M_k[f^(i)] = s^i G/(s+lam)^(k+1) v (the left side of Table 4.1, zero initial state) and
    f_j^0 = G/(s+lam)^(j+1) v (the moments the right side combines).  Returns
    ``{(i, k): max |lhs - rhs| / max |lhs|}`` for 0 <= i <= k <= 4 (round-off, ~1e-10)."""
    from ..ident import derivative_moment
    if lam <= 0:
        raise ValueError(f"lam must be positive, got {lam!r}")
    v = np.random.default_rng(seed).normal(size=n_samples)
    G = np.poly([-2.0] * 5)

    def through(num, den):
        # state-space recursion (a direct-form filter with ten poles near z = 1 is ill-conditioned)
        A, B, C, D = scipy.signal.tf2ss(num, den)
        Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete((A, B, C, D), h, method="zoh")
        x = np.zeros(A.shape[0])
        out = np.empty(v.size)
        for j, vj in enumerate(v):
            out[j] = Cd[0] @ x
            x = Ad @ x + Bd[:, 0] * vj
        return out

    chain = [np.poly([-lam] * (j + 1)) for j in range(5)]
    fmom = np.array([through([1.0], np.polymul(G, chain[j])) for j in range(5)])
    out = {}
    for k in range(5):
        for i in range(k + 1):
            lhs = through(np.r_[1.0, np.zeros(i)], np.polymul(G, chain[k]))
            rhs = derivative_moment(fmom, i, k, lam)
            out[(i, k)] = float(np.max(np.abs(lhs - rhs)) / np.max(np.abs(lhs)))
    return out


from ._rules import scored_tables  # noqa: E402

TABLES = scored_tables(TABLES, globals())

#: the Monte Carlo groups and their table functions (re-scored with :data:`MC_SEEDS_SECOND`)
MC_GROUPS = {"table4.2-monte-carlo": lambda seeds: table_4_2_table(MC_SAMPLES, seeds),
             "table4.2-monte-carlo-N250": lambda seeds: table_4_2_table(MC_SAMPLES_TEXT, seeds),
             "table4.3-monte-carlo": lambda seeds: table_4_3_table(MC_SAMPLES, seeds)}


def second_seed_set_tables() -> dict:
    """Every Monte Carlo group scored again with the disjoint seed set :data:`MC_SEEDS_SECOND`.

    Cached like the tables (``tables-<source hash>/<group>@second-seeds.json``, :mod:`tuken.memo`),
    so the test that compares the two seed sets computes it once per package version.

    Returns
    -------
    dict
        ``{group: ComparisonTable}``, the same groups and rows as :data:`MC_GROUPS` with the first set.
    """
    from .. import memo
    out = {}
    for name, f in MC_GROUPS.items():
        path = memo.cache_dir() / f"tables-{memo.source_hash()}" / f"{name}@second-seeds.json"
        out[name] = memo.cached(path, lambda f=f: f(MC_SEEDS_SECOND), ComparisonTable.to_json,
                                ComparisonTable.from_json)
    return out
