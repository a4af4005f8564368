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
from .reproduce import MODULES, all_tables
from .reproduce._rules import merge_readings
from .tables import scorecard_html

__all__ = ["Comparison", "ComparisonTable", "Scorecard", "STATUSES", "KINDS", "RULES", "TOTALS",
           "tolerance_cap", "capped", "welch", "campaign_mean", "campaign_sd", "monte_carlo", "collect_cached",
           "source_hash", "cache_path", "PAGES"]

#: the book's pages of scorecard rows: page (notebook name) -> the group-name prefixes it shows.
#: Every group is on exactly one page (``tests/test_scorecard.py``).
PAGES = {
    "scorecard_ch3_ch4": ("table3", "eq3", "ch3", "ch4", "eq4", "table4", "table6.1-model1"),
    "scorecard_ch5": ("sec5", "table5", "eq5", "eq6", "errata"),
    "scorecard_ch6": ("table6.1-cell", "table6.2", "table6.3", "table6.4", "table6.1-6.3", "fig6", "table6.5",
                      "table6.6", "table6.7", "sec6.1"),
    "scorecard_ch6_bands": ("table6.8", "table6.9", "table6.10", "table6.11", "table6.12", "table6.13", "sec6.4",
                            "sec6.6", "tableB", "calibration"),
}


# ----------------------------------------------------------------------------- the scorecard
@dataclass(frozen=True, repr=False)
class Scorecard:
    """All comparison groups of the book, with per-group counts and the two totals."""

    groups: dict

    @classmethod
    def collect(cls, modules=None) -> Scorecard:
        """Run every registered reproduction (minutes; :func:`collect_cached` reuses a stored run)."""
        return cls(merge_readings(all_tables(modules or MODULES)))

    @classmethod
    def cached(cls, refresh: bool = False) -> Scorecard:
        """:func:`collect_cached`: computed once per package version, then read from disk."""
        return collect_cached(refresh)

    def all_rows(self) -> list[Comparison]:
        """Every row, counted or not (a row ``counted=False`` is a reading of a counted one)."""
        return [r for t in self.groups.values() for r in t]

    def counted_rows(self) -> list[Comparison]:
        """The rows the totals count: one per printed number."""
        return [r for r in self.all_rows() if r.counted]

    def ids(self) -> dict[str, Comparison]:
        """``{"group#index": row}`` over every row."""
        return {f"{g}#{i}": r for g, t in self.groups.items() for i, r in enumerate(t)}

    def counts(self) -> dict[str, int]:
        out = {s: 0 for s in STATUSES}
        for r in self.counted_rows():
            out[r.status] += 1
        return out

    def totals(self) -> dict[str, dict[str, int]]:
        """The two totals (:data:`TOTALS`), each with its counts by status (counted rows only)."""
        out = {name: {s: 0 for s in STATUSES} for name in TOTALS}
        for r in self.counted_rows():
            out[r.total][r.status] += 1
        return out

    def shared_keys(self) -> dict[str, list[str]]:
        """Source keys that more than one counted row carries (``{key: [ids]}``; empty when every
        printed number is counted once)."""
        seen: dict[str, list[str]] = {}
        for rid, r in self.ids().items():
            if r.counted:
                seen.setdefault(r.source_key, []).append(rid)
        return {k: v for k, v in seen.items() if len(v) > 1}

    def select(self, *prefixes: str) -> Scorecard:
        """The groups whose names start with one of ``prefixes`` (``card.select("table4", "eq4")``)."""
        return Scorecard({n: t for n, t in self.groups.items() if n.startswith(prefixes)})

    def page(self, name: str) -> Scorecard:
        """The groups of book page ``name`` (:data:`PAGES`), in the scorecard's order."""
        if name not in PAGES:
            raise KeyError(f"no scorecard page {name!r}; pages are {', '.join(PAGES)}")
        return self.select(*PAGES[name])

    def uncounted(self) -> ComparisonTable:
        """Rows that are not counted: readings of a counted row, or evidence that is not a reproduction."""
        return ComparisonTable("Rows shown but not counted (readings of a counted row, or evidence)",
                               tuple(r for r in self.all_rows() if not r.counted))

    def inconclusive(self) -> ComparisonTable:
        return ComparisonTable("Items whose test could not fail (inconclusive)",
                               tuple(r for r in self.counted_rows() if r.status == "inconclusive"))

    def calibration_failures(self) -> ComparisonTable:
        """Calibration rows of the cell that miss their target (labelled so in their reason)."""
        return ComparisonTable("Calibration targets the cell misses",
                               tuple(r for g, t in self.groups.items() if g.startswith("calibration")
                                     for r in t if "calibration failure" in r.reason))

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
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_markdown()

    __repr__ = __str__

    def _repr_html_(self) -> str:
        return scorecard_html(self.rows(), self.totals())

    def not_reproduced(self) -> ComparisonTable:
        rows = [r for r in self.counted_rows() if r.status not in ("reproduced", "by construction")]
        return ComparisonTable("Items not (fully) reproduced", tuple(rows))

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


# ----------------------------------------------------------------------------- the full-size run
def main(argv=None) -> int:
    """``python -m tuken.scorecard [--refresh]``: the whole scorecard at full size, one command.

    Collects every row (cached, :func:`collect_cached`), scores every Monte Carlo group again with
    the second, disjoint seed set (:func:`tuken.reproduce.ch4_parameter_estimation.second_seed_set_tables`)
    and prints the totals, the counts of inconclusive and borderline rows, and how many statuses
    the second seed set changes outside the borderline rows (0 when the size settles them).
    """
    import argparse
    ap = argparse.ArgumentParser(prog="python -m tuken.scorecard", description=main.__doc__.splitlines()[0])
    ap.add_argument("--refresh", action="store_true", help="compute everything again (and rewrite the cache)")
    a = ap.parse_args(argv)
    from .memo import refreshing
    from .reproduce import ch4_parameter_estimation as ch4
    card = collect_cached(refresh=a.refresh)
    if a.refresh:
        with refreshing():
            second = ch4.second_seed_set_tables()
    else:
        second = ch4.second_seed_set_tables()
    for name, c in card.totals().items():
        print(f"{name}: {sum(c.values())} rows: " + ", ".join(f"{n} {s}" for s, n in c.items()))
    print(f"inconclusive: {len(card.inconclusive())}; borderline: {len(card.borderline())}; "
          f"not counted (readings, evidence): {len(card.uncounted())}")
    changed = sum(1 for name, t2 in second.items() for r1, r2 in zip(card.groups[name], t2)
                  if not (r1.borderline or r2.borderline) and r1.own_status != r2.own_status)
    print(f"second seed set ({len(ch4.MC_SEEDS_SECOND)} seeds): {changed} statuses change outside the borderline rows")
    return 1 if changed else 0


if __name__ == "__main__":
    raise SystemExit(main())
