"""Printed-versus-reproduced comparisons: the building block of every table in the book.

A :class:`Comparison` holds one reproduced item: the value printed in the dissertation (reference
data from :mod:`tuken.reference`), the value computed by ``tuken`` code, the tolerance the
comparison uses, the *kind of evidence* it is, and a one-line reason.  A :class:`ComparisonTable`
renders a group of them; :class:`tuken.scorecard.Scorecard` collects every group of the book.
This module sits below :mod:`tuken.reproduce` (whose functions build the rows) and
:mod:`tuken.scorecard` (which collects them and re-exports everything here).

One scoring rule per kind of evidence (:data:`RULES`, shown on the scorecard page):

``recomputed``
    a deterministic recomputation from the dissertation's printed inputs.  *reproduced*: within half
    a unit of the printed last digit; *consistent*: outside that, but within ``reach``, the range
    that the rounding of the printed inputs allows (computed by the row's reproduction function);
    otherwise *not reproduced*.  A row's stated ``tolerance`` larger than the printed half unit is
    read as its reach.
``monte-carlo``
    the project's own Monte Carlo experiment against a printed single value (one random run of the
    dissertation): ``tolerance`` is two of *our* Monte Carlo standard deviations plus half a printed
    unit; *reproduced* within it, *consistent* within three standard deviations, else *not*.
``campaign``
    a simulated campaign (n runs) against a printed mean and standard deviation (n = 10): the
    Welch t-test of the kind of Eqs 6.21-6.22 and the effect size (difference over the pooled
    standard deviation).  *reproduced*: p >= 0.05 **and** |effect| < 0.5; *not reproduced*:
    p < 0.05 **and** |effect| >= 0.8; otherwise *consistent*.  A printed standard deviation is scored
    by the two-sided F test of the variances: *reproduced* p >= 0.05, *not* p < 0.01.  A mean
    further than half the printed magnitude from the printed one is never *reproduced*.
``cell``
    one simulated test on the cell against one printed test of the 1991 engine: ``tolerance`` is the
    dissertation's own test-to-test scatter (Appendix B) or the stated band; *consistent* within
    twice that.

A *categorical* row (``categorical=True``: a selected model number, a significant/not significant
verdict) has no distance between its values: *reproduced* on an exact match, otherwise *not
reproduced*, whatever its kind.  Counts (valid tests of ten) are numbers, not categories.

No tolerance (nor reach) may exceed half of the printed magnitude (:func:`tolerance_cap`; the test
suite checks every row).  Rows that cannot fail -- calibration targets of the cell, constants
copied from a listing, identities built into a design, the file format -- carry
``by_construction=True`` and the status ``by construction``; they are never counted as reproduced.
A status whose deviation sits within numerical noise of a boundary, or that is known to flip with
the BLAS kernel, is flagged ``borderline`` (:attr:`Comparison.borderline`) and tested as one of two.

The scorecard reports two totals (:data:`TOTALS`): "recomputed from the dissertation's printed
inputs" (``recomputed`` and ``monte-carlo`` rows) and "simulated cell against the 1991 engine"
(``campaign`` and ``cell`` rows).  :func:`tuken.scorecard.collect_cached` computes every row once
and keeps them in an on-disk JSON cache keyed by a hash of the package's source and data files.
"""
from __future__ import annotations

import html
import math
from dataclasses import dataclass, replace

from .reference import format_value as _fmt

__all__ = ["Comparison", "ComparisonTable", "STATUSES", "KINDS", "RULES", "COMMON_RULES", "TOTALS",
           "tolerance_cap", "capped", "welch", "campaign_mean", "campaign_sd", "monte_carlo", "render_html"]

STATUSES = ("reproduced", "consistent", "inconclusive", "not reproduced", "by construction")
#: from most to least favourable: a row read in several ways takes its least favourable reading's status
_RANK = {"reproduced": 0, "consistent": 1, "inconclusive": 2, "not reproduced": 3}
KINDS = ("recomputed", "monte-carlo", "campaign", "cell")

#: the scoring rule of each kind of evidence (shown on the scorecard page)
RULES = {
    "recomputed": "deterministic recomputation from the printed inputs: reproduced = within half a unit "
                  "of the printed last digit; consistent = reachable from inputs inside their printed "
                  "rounding (the row's reach); otherwise not reproduced",
    "monte-carlo": "our Monte Carlo against a printed single value: reproduced = within two of our Monte "
                   "Carlo standard deviations (plus half a printed unit); consistent = within three; "
                   "otherwise not reproduced (record length and filter stated in the row)",
    "campaign": "simulated campaign against a printed mean and standard deviation (n = 10): Welch t-test "
                "and effect size d = difference / pooled sd; reproduced = p >= 0.05 and |d| < 0.5; not "
                "reproduced = p < 0.05 and |d| >= 0.8; otherwise consistent. Standard deviations: F test, "
                "reproduced p >= 0.05, not reproduced p < 0.01",
    "cell": "one simulated test against one printed test: reproduced = within the dissertation's own "
            "test-to-test scatter (or the stated band); consistent = within twice; otherwise not reproduced. "
            "Categorical outcomes (a selected model, a significance verdict): exact match or not reproduced",
}

#: the rules every kind shares (shown on the scorecard page beside :data:`RULES`)
COMMON_RULES = {
    "one printed number, one row": "every row carries a source key (the table or equation, its row and column, "
                                   "or the places where a constant is printed); a number read in more than one "
                                   "defensible way (an unstated record length, a conversion from either of two "
                                   "printed inputs) or printed in more than one place is one counted row with its "
                                   "readings listed, and its status is the least favourable of its readings "
                                   "(reproduced only if it is reproduced under every reading); the totals count "
                                   "rows, not readings",
    "inconclusive (the power rule)": "a row is inconclusive when its test could not fail: when a value 20 % of the "
                                     "printed value away from it (one unit of the last digit for a printed zero; "
                                     "20 % outside a printed range) would still be scored reproduced or consistent "
                                     "with probability above 20 %. That covers Monte Carlo rows whose scatter is "
                                     "wide, campaign rows whose Welch or F test has too little power, and campaign "
                                     "rows over fewer than ten completed runs. An inconclusive row is never counted "
                                     "as reproduced or consistent",
    "borderline": "a Monte Carlo row is borderline when its distance to a status boundary (or the power rule's "
                  "decision) is within two Monte Carlo standard errors; other rows when their deviation sits "
                  "within numerical noise of a bound or is known to flip with the BLAS kernel",
    "range claims": "a printed range (\"between 0.3 and 0.8\") is reproduced when the computed value lies inside "
                    "it, within half a unit of its printed digits; consistent within the row's reach outside it",
}

#: power rule: the relative deviation a test must be able to detect, and the largest pass probability
POWER_DEVIATION, POWER_PASS_MAX, MIN_RUNS = 0.2, 0.2, 10

#: the two totals of the scorecard and the kinds each one counts
TOTALS = {"recomputed from the dissertation's printed inputs": ("recomputed", "monte-carlo"),
          "simulated cell against the 1991 engine": ("campaign", "cell")}

#: Welch/effect-size thresholds of the campaign rule
P_SIGNIFICANT, EFFECT_SMALL, EFFECT_LARGE, P_SD_NOT = 0.05, 0.5, 0.8, 0.01
_CONSISTENT_FACTOR = {"monte-carlo": 1.5, "cell": 2.0}
#: relative size (of the bound) of the numerical noise below which a deviation is "at" its boundary
NOISE = 1e-6


def capped(tolerance: float, printed) -> tuple[float, str]:
    """``(min(tolerance, cap), note)``: a row's tolerance held to :func:`tolerance_cap`, with a note
    for its reason when the cap binds."""
    cap = tolerance_cap(printed)
    if tolerance > cap:
        return cap, "; tolerance capped at half the printed magnitude"
    return tolerance, ""


def _half_unit(printed) -> float | None:
    text = getattr(printed, "text", None)
    if text is not None:
        return printed.half_unit
    if isinstance(printed, int) and not isinstance(printed, bool):
        return 0.5
    return None


def tolerance_cap(printed) -> float:
    """The largest tolerance a row may use: half the printed magnitude (at least half a printed unit).

    A tolerance above it would accept a value of the opposite sign or twice the printed one.
    """
    if printed is None:
        return math.inf
    hu = _half_unit(printed) or 0.0
    return max(0.5 * abs(float(printed)), hu)


def welch(m1: float, s1: float, n1: int, m2: float, s2: float, n2: int) -> tuple[float, float, float]:
    """Welch two-sample t-test from summary statistics: (t, two-sided p, effect size).

    The effect size is the difference of the means over the pooled standard deviation
    ``sqrt((s1^2 + s2^2)/2)`` (Cohen's d).  Eqs 6.21-6.22 are the pooled (equal-variance) form of
    the same test; for n1 = n2 both give the same t.
    """
    from scipy import stats
    v1, v2 = s1 ** 2 / n1, s2 ** 2 / n2
    se = math.sqrt(v1 + v2)
    diff = m2 - m1
    pooled = math.sqrt(0.5 * (s1 ** 2 + s2 ** 2))
    if se == 0:
        return (0.0 if diff == 0 else math.copysign(math.inf, diff)), (1.0 if diff == 0 else 0.0), \
            (0.0 if diff == 0 else math.copysign(math.inf, diff))
    t = diff / se
    df = (v1 + v2) ** 2 / (v1 ** 2 / (n1 - 1) + v2 ** 2 / (n2 - 1)) if v1 + v2 > 0 else n1 + n2 - 2
    p = float(2 * stats.t.sf(abs(t), df))
    return float(t), p, (diff / pooled if pooled > 0 else math.copysign(math.inf, diff))


def _f_test(s1: float, n1: int, s2: float, n2: int) -> float:
    from scipy import stats
    if s1 <= 0 or s2 <= 0:
        return 1.0 if s1 == s2 else 0.0
    f = (s2 / s1) ** 2
    p = 2 * min(stats.f.cdf(f, n2 - 1, n1 - 1), stats.f.sf(f, n2 - 1, n1 - 1))
    return float(min(p, 1.0))


def _within(d: float, bound: float) -> bool:
    """|d| <= bound up to floating-point noise (relative to the bound; 1e-15 for a zero bound)."""
    return abs(d) <= (bound * (1 + 1e-12) if bound > 0 else 1e-15)


def _normal_pass(delta: float, bound: float, se: float) -> float:
    """P(|delta + se Z| <= bound), Z standard normal (se = 0: 1 or 0)."""
    if se <= 0:
        return 1.0 if _within(delta, bound) else 0.0
    from scipy import stats
    return float(stats.norm.cdf((bound - delta) / se) - stats.norm.cdf((-bound - delta) / se))


def _campaign_pass_probability(row, delta: float) -> float:
    """Probability that a campaign row whose true mean (or sd) is ``delta`` from the printed one is
    still scored reproduced or consistent: Welch test with the row's sds and run counts (t
    noncentral with ``delta / se``; *not reproduced* needs p < 0.05 and |effect| >= 0.8); F test of
    the variances at a ratio 1 +- 20 % (*not reproduced* needs p < 0.01)."""
    from scipy import stats
    n1, n2 = row.n_printed, row.n_computed
    if n1 < 2 or n2 < 2:
        return 1.0
    if row.statistic == "sd":
        p = float(row.printed)
        lo = stats.f.ppf(P_SD_NOT / 2, n2 - 1, n1 - 1)
        hi = stats.f.ppf(1 - P_SD_NOT / 2, n2 - 1, n1 - 1)
        out = 0.0
        for ratio in (1 + delta / p, max(1 - delta / p, 1e-9)) if p > 0 else ():
            r2 = ratio ** 2          # F = (s2/s1)^2 ~ ratio^2 F(n2-1, n1-1)
            out = max(out, float(stats.f.cdf(hi / r2, n2 - 1, n1 - 1) - stats.f.cdf(lo / r2, n2 - 1, n1 - 1)))
        return out
    s1, s2 = float(row.printed_sd), float(row.computed_sd)
    v1, v2 = s1 ** 2 / n1, s2 ** 2 / n2
    if v1 + v2 == 0:
        return 0.0
    se = math.sqrt(v1 + v2)
    df = (v1 + v2) ** 2 / (v1 ** 2 / (n1 - 1) + v2 ** 2 / (n2 - 1))
    pooled = math.sqrt(0.5 * (s1 ** 2 + s2 ** 2))
    c = max(float(stats.t.ppf(1 - P_SIGNIFICANT / 2, df)), EFFECT_LARGE * pooled / se)
    ncp = delta / se
    fail = float(stats.nct.sf(c, df, ncp) + stats.nct.cdf(-c, df, ncp))
    return 1.0 - fail


@dataclass(frozen=True, repr=False)
class Comparison:
    """One reproduced item: printed against computed.

    ``tolerance`` is absolute unless ``relative`` is True (then a fraction of |printed|).
    ``kind`` is the kind of evidence (:data:`KINDS`), which fixes the scoring rule (:data:`RULES`).
    ``reach`` (``recomputed`` rows) is the deviation the rounding of the printed inputs allows.
    ``printed_sd``/``computed_sd``/``n_printed``/``n_computed`` are the campaign statistics
    (``campaign`` rows; ``statistic="sd"`` scores a standard deviation).  ``borderline`` names why
    a status is known to sit on its boundary (for example: flips with the BLAS kernel) and
    ``alt_status`` the status on the other side.  ``categorical`` marks an outcome without a
    distance (a model number, a yes/no verdict): exact match or *not reproduced*, never *consistent*.
    """

    source: str            # "Table 6.1", "Eq 5.23", "Section 5.1"
    item: str              # what the number is
    printed: float | None
    computed: float | None
    tolerance: float = 0.0
    relative: bool = False
    unit: str = ""
    reason: str = ""
    fixed_status: str | None = None
    kind: str = "recomputed"
    reach: float | None = None
    by_construction: bool = False
    printed_sd: float | None = None
    computed_sd: float | None = None
    n_printed: int = 10
    n_computed: int = 10
    statistic: str = "mean"
    borderline_reason: str = ""
    alt_status: str | None = None
    categorical: bool = False
    key: str = ""                      # machine-readable source key (default: source :: item)
    counted: bool = True               # False: a reading of a row counted elsewhere (see ``reason``)
    reading: str = ""                  # which reading of the printed number this row is
    readings: tuple = ()               # other readings of the same printed number (Comparisons)
    places: tuple = ()                 # every place the printed number appears
    computed_se: float | None = None   # Monte Carlo standard error of ``computed`` (mean of n runs)
    printed_range: tuple | None = None  # (low, high) of a printed range claim

    def __post_init__(self):
        object.__setattr__(self, "readings", tuple(self.readings))
        object.__setattr__(self, "places", tuple(self.places))
        if self.printed_range is not None:
            object.__setattr__(self, "printed_range", tuple(self.printed_range))
        if self.fixed_status is not None and self.fixed_status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.fixed_status!r}")
        if self.alt_status is not None and self.alt_status not in STATUSES:
            raise ValueError(f"alt_status must be one of {STATUSES}, got {self.alt_status!r}")
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")
        if self.kind == "campaign" and (self.printed_sd is None or self.computed_sd is None):
            raise ValueError(f"{self.item}: a campaign row needs printed_sd and computed_sd")

    @property
    def source_key(self) -> str:
        """The row's machine-readable source key: ``key`` if given, else ``"<source> :: <item>"``."""
        return self.key or f"{self.source} :: {self.item}"

    @property
    def deviation(self) -> float | None:
        """computed - printed; for a printed range, the distance outside it (0 inside)."""
        if self.computed is None:
            return None
        if self.printed_range is not None:
            lo, hi = (float(v) for v in self.printed_range)
            c = float(self.computed)
            return c - hi if c > hi else (c - lo if c < lo else 0.0)
        if self.printed is None:
            return None
        return self.computed - self.printed

    @property
    def relative_deviation(self) -> float | None:
        d = self.deviation
        if d is None or self.printed in (0, None):
            return None
        return d / abs(self.printed)

    @property
    def stated_tolerance(self) -> float:
        """The tolerance as the row states it (absolute)."""
        if self.relative and self.printed is not None:
            return self.tolerance * abs(self.printed)
        return self.tolerance

    @property
    def abs_tolerance(self) -> float:
        """The bound for *reproduced* (absolute): for ``recomputed`` rows at most half a printed unit."""
        if self.categorical:
            return 0.0
        tol = self.stated_tolerance
        if self.printed_range is not None:
            hus = [h for h in (_half_unit(v) for v in self.printed_range) if h is not None]
            return max(hus) if hus else tol
        if self.kind == "recomputed":
            hu = _half_unit(self.printed)
            if hu is not None:
                return min(tol, hu) if tol > 0 else hu
        if self.kind == "campaign" and self.statistic == "mean":
            return min(self.significant_difference, tolerance_cap(self.printed))
        return tol

    @property
    def consistent_bound(self) -> float | None:
        """The bound for *consistent* (absolute), or None if the rule has none."""
        if self.categorical:
            return None
        if self.printed_range is not None:
            return self.reach
        if self.kind == "recomputed":
            reach = self.reach
            if reach is None and self.stated_tolerance > self.abs_tolerance:
                reach = self.stated_tolerance
            return reach
        if self.kind in _CONSISTENT_FACTOR:
            # never beyond the cap (unless the tolerance itself already is: the cap test reports that)
            tol = self.abs_tolerance
            return min(_CONSISTENT_FACTOR[self.kind] * tol, max(tol, tolerance_cap(self.printed)))
        return None

    # ------------------------------------------------------------ campaign statistics
    @property
    def welch(self) -> tuple[float, float, float] | None:
        """(t, p, effect size) of a campaign mean row, else None."""
        if self.kind != "campaign" or self.printed is None or self.computed is None:
            return None
        return welch(float(self.printed), float(self.printed_sd), self.n_printed,
                     float(self.computed), float(self.computed_sd), self.n_computed)

    @property
    def significant_difference(self) -> float:
        """The difference of means that the Welch test finds significant at 5 % (campaign rows)."""
        from scipy import stats
        v1, v2 = self.printed_sd ** 2 / self.n_printed, self.computed_sd ** 2 / self.n_computed
        if v1 + v2 == 0:
            return 0.0
        df = (v1 + v2) ** 2 / (v1 ** 2 / (self.n_printed - 1) + v2 ** 2 / (self.n_computed - 1))
        return float(stats.t.ppf(1 - P_SIGNIFICANT / 2, df) * math.sqrt(v1 + v2))

    def _campaign_status(self) -> str:
        if self.statistic == "sd":
            p = _f_test(float(self.printed), self.n_printed, float(self.computed), self.n_computed)
            return "reproduced" if p >= P_SIGNIFICANT else ("not reproduced" if p < P_SD_NOT else "consistent")
        t, p, eff = self.welch
        if p >= P_SIGNIFICANT and abs(eff) < EFFECT_SMALL:
            # never wider than the cap: a mean of the wrong sign or twice the size is not reproduced
            return "reproduced" if abs(self.deviation) <= tolerance_cap(self.printed) else "consistent"
        if p < P_SIGNIFICANT and abs(eff) >= EFFECT_LARGE:
            return "not reproduced"
        return "consistent"

    # ------------------------------------------------------------ the status
    @property
    def status(self) -> str:
        """The row's status: :meth:`own_status` for one reading, else the least favourable over its
        ``readings`` (:data:`COMMON_RULES`)."""
        own = self.own_status
        if not self.readings or own == "by construction":
            return own
        return max([own] + [r.own_status for r in self.readings], key=lambda s: _RANK.get(s, 0))

    @property
    def own_status(self) -> str:
        """The status under this row's own reading: :meth:`rule_status` held to the power rule."""
        st = self.rule_status
        if st in ("reproduced", "consistent") and self.inconclusive:
            return "inconclusive"
        return st

    @property
    def rule_status(self) -> str:
        """The status by the rule of the row's kind alone (before the power rule)."""
        if self.by_construction:
            return "by construction"
        if self.fixed_status is not None:
            return self.fixed_status
        d = self.deviation
        if d is None or not math.isfinite(d):
            return "not reproduced"
        if self.categorical:
            return "reproduced" if d == 0 else "not reproduced"
        if self.kind == "campaign":
            return self._campaign_status()
        if _within(d, self.abs_tolerance):
            return "reproduced"
        second = self.consistent_bound
        if second is not None and _within(d, second):
            return "consistent"
        return "not reproduced"

    # ------------------------------------------------------------ the power rule
    @property
    def power_deviation(self) -> float | None:
        """The deviation the row's test must be able to detect: 20 % of |printed| (one printed unit
        for a printed zero; for a range, 20 % of its nearer edge outside it).  None: no rule applies
        (categorical rows, rows without a printed value)."""
        if self.categorical or self.by_construction:
            return None
        if self.printed_range is not None:
            return POWER_DEVIATION * min(abs(float(v)) for v in self.printed_range) or None
        if self.printed is None:
            return None
        p = abs(float(self.printed))
        if p == 0:
            hu = _half_unit(self.printed)
            return 2 * hu if hu else None
        return POWER_DEVIATION * p

    @property
    def pass_probability(self) -> float | None:
        """Probability that a value :attr:`power_deviation` away from the printed one would still be
        scored reproduced or consistent by this row's rule (None when no rule applies)."""
        delta = self.power_deviation
        if delta is None:
            return None
        if self.kind == "campaign":
            return _campaign_pass_probability(self, delta)
        bound = max(self.abs_tolerance, self.consistent_bound or 0.0)
        se = self.computed_se or 0.0
        return _normal_pass(delta, bound, se)

    @property
    def inconclusive(self) -> bool:
        """True when the row's test could not fail (:data:`COMMON_RULES`, the power rule)."""
        if self.kind == "campaign" and self.n_computed < MIN_RUNS:
            return True
        p = self.pass_probability
        return p is not None and p > POWER_PASS_MAX

    def _mc_borderline(self) -> bool:
        """A Monte Carlo row within two Monte Carlo standard errors of a status boundary, or of the
        power rule's decision."""
        d = self.deviation
        if self.kind != "monte-carlo" or self.computed_se is None or d is None or not math.isfinite(d):
            return False
        n = max(int(self.n_computed), 2)
        sd = self.computed_sd or 0.0
        se_bound = 2.0 * sd / math.sqrt(2 * (n - 1))          # the bound is 2 sd (+ half a unit)
        cap = tolerance_cap(self.printed)
        bounds = [(self.abs_tolerance, se_bound if self.abs_tolerance < cap else 0.0)]
        if self.consistent_bound is not None:
            cb = self.consistent_bound
            bounds.append((cb, 1.5 * se_bound if cb < cap else 0.0))
        for b, sb in bounds:
            if abs(abs(d) - b) <= 2.0 * math.hypot(self.computed_se, sb):
                return True
        delta = self.power_deviation
        if delta is not None:
            widest, sb = max(bounds)
            decide = [_normal_pass(delta, max(widest + k * 2 * sb, 0.0), self.computed_se) > POWER_PASS_MAX
                      for k in (-1, 1)]
            if decide[0] != decide[1]:
                return True
        return False

    @property
    def borderline(self) -> bool:
        """True when the status could flip under numerical noise (see the module docstring)."""
        if self.borderline_reason:
            return True
        if self._mc_borderline() or any(r.borderline for r in self.readings):
            return True
        d = self.deviation
        if self.by_construction or self.fixed_status is not None or d is None or not math.isfinite(d):
            return False
        if self.categorical:
            return False                  # an exact match has no boundary to sit near
        if self.kind == "campaign" or self.printed is None:
            return False
        p, c = float(self.printed), float(self.computed)
        if p.is_integer() and c.is_integer():
            return False                  # counts and outcomes: no numerical noise
        bounds = [self.abs_tolerance] + ([self.consistent_bound] if self.consistent_bound is not None else [])
        noise = lambda b: 1e-9 * max(abs(p), abs(c)) + NOISE * b      # noqa: E731
        return any(b > 0 and abs(abs(d) - b) <= noise(b) for b in bounds)

    @property
    def possible_statuses(self) -> frozenset:
        """The statuses a test may accept: one, or two for a borderline row."""
        if not self.borderline:
            return frozenset({self.status})
        if self.alt_status is not None:
            return frozenset({self.status, self.alt_status})
        # the statuses on both sides of the boundary: the deviation moved by twice the noise
        d = self.deviation
        if self.readings:
            out = set()
            for r in (replace(self, readings=()),) + self.readings:
                out |= r.possible_statuses
            return frozenset(out)
        if self.kind == "monte-carlo" and self.computed_se is not None:
            # a Monte Carlo row within two standard errors of a boundary may land on either side of it:
            # the statuses of the mean and of the bound moved by up to two standard errors
            n = max(int(self.n_computed), 2)
            rel_b = 1.0 / math.sqrt(2 * (n - 1))          # relative standard error of a standard deviation
            out = set()
            for k in (-2, -1, 0, 1, 2):
                for f in (1 - 2 * rel_b, 1.0, 1 + 2 * rel_b):
                    tol = min(self.tolerance * f, tolerance_cap(self.printed)) if not self.relative else self.tolerance
                    r = replace(self, computed=float(self.computed) + k * self.computed_se, tolerance=tol,
                                borderline_reason="")
                    out.add(r.status)
            return frozenset(out)
        scale = max(abs(float(self.printed)), abs(float(self.computed)), self.abs_tolerance, 1e-300)
        out = {self.status}
        for sign in (-1, 1):
            nudged = self.printed + d + sign * math.copysign(2 * NOISE * scale, d or 1.0)
            out.add(replace(self, computed=nudged, borderline_reason="").status)
        return frozenset(out)

    @property
    def total(self) -> str:
        """Which of the two :data:`TOTALS` the row counts in."""
        return next(name for name, kinds in TOTALS.items() if self.kind in kinds)

    # ------------------------------------------------------------ output
    def as_dict(self) -> dict:
        return {"source": self.source, "item": self.item, "printed": self.printed,
                "computed": self.computed, "deviation": self.deviation, "tolerance": self.abs_tolerance,
                "consistent_bound": self.consistent_bound, "unit": self.unit, "kind": self.kind,
                "status": self.status, "borderline": self.borderline, "reason": self.reason,
                "key": self.source_key, "counted": self.counted, "inconclusive": self.inconclusive,
                "readings": [{"reading": r.reading, "computed": r.computed, "status": r.own_status}
                             for r in self.readings]}

    def to_json(self) -> dict:
        """A JSON-safe dict that :meth:`from_json` turns back into an equal row (printed text kept)."""
        d = {}
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            if name == "printed" and getattr(v, "text", None) is not None:
                v = {"printed_text": v.text}
            elif name == "readings":
                v = [r.to_json() for r in v]
            elif name == "printed_range" and v is not None:
                v = [{"printed_text": x.text} if getattr(x, "text", None) is not None else x for x in v]
            elif name == "places":
                v = list(v)
            d[name] = v
        return d

    @classmethod
    def from_json(cls, d: dict) -> Comparison:
        from .reference import PrintedNumber
        d = dict(d)
        if isinstance(d.get("printed"), dict):
            d["printed"] = PrintedNumber(d["printed"]["printed_text"])
        if d.get("readings"):
            d["readings"] = tuple(cls.from_json(r) for r in d["readings"])
        if d.get("printed_range") is not None:
            d["printed_range"] = tuple(PrintedNumber(x["printed_text"]) if isinstance(x, dict) else x
                                       for x in d["printed_range"])
        return cls(**d)

    def _cells(self) -> tuple:
        u = f" {self.unit}" if self.unit else ""
        second = self.consistent_bound
        tol = _fmt(self.abs_tolerance, 2) + (f" / {_fmt(second, 2)}" if second is not None else "")
        status = self.status + (" (borderline)" if self.borderline else "")
        printed = (f"{_fmt(self.printed_range[0])}-{_fmt(self.printed_range[1])}" if self.printed_range is not None
                   else _fmt(self.printed)) + u
        reason = self.reason
        if self.readings:
            reason += "; readings: " + "; ".join(
                f"{r.reading or 'this one'}: {_fmt(r.computed)} {r.own_status}" for r in (self,) + self.readings)
        if not self.counted:
            status += " (not counted)"
        return (self.source, self.item, printed, _fmt(self.computed) + u,
                _fmt(self.deviation, 3), tol, status, reason)

    def __repr__(self) -> str:
        s, i, p, c, d, t, st, r = self._cells()
        return f"{s}, {i}: printed {p}, computed {c}, deviation {d}, tolerance {t}: {st}"

    __str__ = __repr__


_HEAD = ("source", "item", "printed", "computed", "deviation", "tolerance / consistent", "status", "reason")
_COLORS = {"reproduced": "#1a7f37", "consistent": "#9a6700", "inconclusive": "#6e40c9",
           "not reproduced": "#cf222e", "by construction": "#57606a"}


@dataclass(frozen=True, repr=False)
class ComparisonTable:
    """A titled group of comparisons (one dissertation table or equation group)."""

    title: str
    rows: tuple[Comparison, ...]
    note: str = ""

    def __post_init__(self):
        object.__setattr__(self, "rows", tuple(self.rows))

    def __iter__(self):
        return iter(self.rows)

    def __len__(self):
        return len(self.rows)

    def counts(self) -> dict[str, int]:
        """Rows per status (rows counted elsewhere, ``counted=False``, left out)."""
        out = {s: 0 for s in STATUSES}
        for r in self.rows:
            if r.counted:
                out[r.status] += 1
        return out

    def to_json(self) -> dict:
        """A JSON-safe dict that :meth:`from_json` turns back into an equal table."""
        return {"title": self.title, "note": self.note, "rows": [r.to_json() for r in self.rows]}

    @classmethod
    def from_json(cls, d: dict) -> ComparisonTable:
        return cls(d["title"], tuple(Comparison.from_json(r) for r in d["rows"]), d["note"])

    def to_markdown(self) -> str:
        lines = ["| " + " | ".join(_HEAD) + " |", "|" + "---|" * len(_HEAD)]
        lines += ["| " + " | ".join(r._cells()) + " |" for r in self.rows]
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        from .tables import comparison_table_html
        return comparison_table_html(self.title, self.rows, self.note, self.counts(), _fmt)

    def __str__(self) -> str:
        return self.title + "\n" + self.to_markdown()

    __repr__ = __str__


def render_html(table: ComparisonTable) -> str:
    """HTML of a comparison table (the book theme's table classes); swap this to change the layout."""
    body = []
    for r in table.rows:
        cells = [html.escape(c) for c in r._cells()]
        right = " style='text-align:right'"
        body.append("<tr>" + f"<td>{cells[0]}</td><td>{cells[1]}</td>"
                    + "".join(f"<td{right}>{c}</td>" for c in cells[2:6])
                    + f"<td style='color:{_COLORS[r.status]}'>{cells[6]}</td><td>{cells[7]}</td></tr>")
    note = f"<p><em>{html.escape(table.note)}</em></p>" if table.note else ""
    head = "".join(f"<th>{h}</th>" for h in _HEAD)
    return (f"<div><p><b>{html.escape(table.title)}</b></p>"
            f"<table class='table table-striped'><thead><tr>{head}</tr></thead>"
            f"<tbody>{''.join(body)}</tbody></table>{note}</div>")


# ----------------------------------------------------------------------------- row builders
def campaign_mean(source, item, printed_mean, printed_sd, computed_mean, computed_sd, n_computed,
                  n_printed: int = 10, **kw) -> Comparison:
    """A campaign row for a printed mean (rule ``campaign``)."""
    return Comparison(source, item, printed_mean, computed_mean, kind="campaign", printed_sd=printed_sd,
                      computed_sd=computed_sd, n_printed=n_printed, n_computed=n_computed, **kw)


def campaign_sd(source, item, printed_sd, computed_sd, n_computed, n_printed: int = 10, **kw) -> Comparison:
    """A campaign row for a printed standard deviation (F test)."""
    return Comparison(source, item, printed_sd, computed_sd, kind="campaign", printed_sd=printed_sd,
                      computed_sd=computed_sd, n_printed=n_printed, n_computed=n_computed, statistic="sd", **kw)


def monte_carlo(source, item, printed, mean, sd, half_unit: float, n_runs: int | None = None, **kw) -> Comparison:
    """A Monte Carlo row: tolerance two of our standard deviations plus half a printed unit, capped.

    Where the cap (half the printed magnitude) binds, the reason says so: our Monte Carlo scatter
    is then too wide to confirm the printed value at all, and the power rule makes the row
    *inconclusive*.  ``n_runs`` (the number of seeds behind ``mean``) gives the Monte Carlo
    standard error ``sd / sqrt(n_runs)`` that the borderline rule and the power rule use.
    """
    if n_runs is not None:
        kw.setdefault("computed_sd", float(sd))
        kw.setdefault("n_computed", int(n_runs))
        kw.setdefault("computed_se", float(sd) / math.sqrt(n_runs))
    tol = 2.0 * sd + half_unit
    cap = tolerance_cap(printed)
    reason = kw.pop("reason", "")
    if tol > cap:
        tol = cap
        reason += "; tolerance capped at half the printed magnitude (our scatter is wider)"
    return Comparison(source, item, printed, mean, tol, kind="monte-carlo", reason=reason, **kw)
