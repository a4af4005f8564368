"""The scorecard of the book: every comparison group, its counts, the two totals, the on-disk cache.

:class:`Scorecard` runs every registered reproduction function (:mod:`tuken.reproduce`) and
collects its :class:`~tuken.comparison.ComparisonTable`; :func:`collect_cached` keeps the result in
an on-disk JSON cache keyed by a hash of the package's source and data files.  The rows, their
scoring rules and the row builders are in :mod:`tuken.comparison` (re-exported here).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .comparison import (  # noqa: F401  (the rows and their rules, re-exported)
    _COLORS,
    _CONSISTENT_FACTOR,
    _HEAD,
    EFFECT_LARGE,
    EFFECT_SMALL,
    KINDS,
    NOISE,
    P_SD_NOT,
    P_SIGNIFICANT,
    RULES,
    STATUSES,
    TOTALS,
    Comparison,
    ComparisonTable,
    _f_test,
    _fmt,
    _half_unit,
    campaign_mean,
    campaign_sd,
    capped,
    monte_carlo,
    render_html,
    tolerance_cap,
    welch,
)
from .memo import cache_dir, cached, source_hash
from .plots.tables import scorecard_html
from .reproduce import MODULES, all_tables

__all__ = ["Comparison", "ComparisonTable", "Scorecard", "STATUSES", "KINDS", "RULES", "TOTALS",
           "tolerance_cap", "capped", "welch", "campaign_mean", "campaign_sd", "monte_carlo", "collect_cached",
           "source_hash", "cache_path"]


# ----------------------------------------------------------------------------- the scorecard
@dataclass(frozen=True, repr=False)
class Scorecard:
    """All comparison groups of the book, with per-group counts and the two totals."""

    groups: dict

    @classmethod
    def collect(cls, modules=None) -> Scorecard:
        """Run every registered reproduction (minutes; :func:`collect_cached` reuses a stored run)."""
        return cls(all_tables(modules or MODULES))

    @classmethod
    def cached(cls, refresh: bool = False) -> Scorecard:
        """:func:`collect_cached`: computed once per package version, then read from disk."""
        return collect_cached(refresh)

    def all_rows(self) -> list[Comparison]:
        return [r for t in self.groups.values() for r in t]

    def counts(self) -> dict[str, int]:
        out = {s: 0 for s in STATUSES}
        for r in self.all_rows():
            out[r.status] += 1
        return out

    def totals(self) -> dict[str, dict[str, int]]:
        """The two totals (:data:`TOTALS`), each with its counts by status."""
        out = {name: {s: 0 for s in STATUSES} for name in TOTALS}
        for r in self.all_rows():
            out[r.total][r.status] += 1
        return out

    def borderline(self) -> ComparisonTable:
        return ComparisonTable("Items whose status sits on its boundary",
                               tuple(r for r in self.all_rows() if r.borderline))

    def rows(self) -> list[tuple]:
        out = []
        for name, t in self.groups.items():
            c = t.counts()
            out.append((name, t.title) + tuple(c[s] for s in STATUSES))
        return out

    def to_markdown(self) -> str:
        lines = ["| group | what | " + " | ".join(STATUSES) + " |", "|---|---|" + "---|" * len(STATUSES)]
        for row in self.rows():
            lines.append("| " + " | ".join(str(c) for c in row) + " |")
        for name, c in self.totals().items():
            lines.append(f"| **{name}** | | " + " | ".join(f"**{c[s]}**" for s in STATUSES) + " |")
        lines.append(f"\nCalibration failures (targets the cells miss, among the rows by construction): "
                     f"{len(self.calibration_failures().rows)}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_markdown()

    __repr__ = __str__

    def _repr_html_(self) -> str:
        return scorecard_html(self.rows(), self.totals())

    def not_reproduced(self) -> ComparisonTable:
        rows = [r for r in self.all_rows() if r.status not in ("reproduced", "by construction")]
        return ComparisonTable("Items not (fully) reproduced", tuple(rows))

    def calibration_failures(self) -> ComparisonTable:
        """Calibration rows whose target the cell misses (by construction, but failed)."""
        return ComparisonTable("Calibration targets the cells miss (calibration failures)",
                               tuple(r for r in self.all_rows()
                                     if r.by_construction and r.reason.startswith("by construction")
                                     and "calibration failure" in r.reason))

    def by_construction(self) -> ComparisonTable:
        return ComparisonTable("Items true by construction (not counted as reproduced)",
                               tuple(r for r in self.all_rows() if r.status == "by construction"))

    # ------------------------------------------------------------ JSON
    def to_json(self) -> dict:
        return {name: t.to_json() for name, t in self.groups.items()}

    @classmethod
    def from_json(cls, data: dict) -> Scorecard:
        return cls({name: ComparisonTable.from_json(g) for name, g in data.items()})


# ----------------------------------------------------------------------------- the on-disk cache
def cache_path() -> Path:
    """``$TUKEN_CACHE_DIR/scorecard-<source hash>.json`` (:mod:`tuken.memo`; default directory
    ``_build/.tuken_cache`` of the project root)."""
    return cache_dir() / f"scorecard-{source_hash()}.json"


def collect_cached(refresh: bool = False) -> Scorecard:
    """The scorecard, computed once per package version and reused from the on-disk cache.

    The cache file is :func:`cache_path` (keyed by :func:`~tuken.memo.source_hash`);
    ``refresh=True`` recomputes it (every table included) and rewrites it, and so does an
    unreadable cache file.  With ``TUKEN_NO_CACHE=1`` it is always recomputed and never written.
    Each table of the collection is itself cached (:func:`tuken.reproduce._rules.cached_table`), so
    a collection after the chapter notebooks reads most of its tables back.
    """
    return cached(cache_path(), Scorecard.collect, Scorecard.to_json, Scorecard.from_json, refresh)
