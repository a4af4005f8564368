"""Group-level scoring classifications of the scorecard (see :mod:`tuken.reproduce`)."""
from __future__ import annotations

import functools
from dataclasses import replace

from .. import memo
from ..comparison import ComparisonTable

#: groups whose (non-campaign) rows compare the simulated test cell with the 1991 engine
CELL_GROUPS = ("calibration-fingerprint", "calibration-idle", "calibration-one-shot-campaign", "calibration-prefilter-6.5",
               "calibration-speed-bands", "table6.1-cell-models", "table6.2-cell-roots", "table6.3-cell-models",
               "table6.4-cell-roots", "table6.1-6.3-selection", "fig6.5-convergence", "sec6.1-6.2-valid-tests",
               "sec6.1-one-shot-designs", "table6.8-bands-throttle", "table6.9-bands-speed",
               "table6.10-bands-throttle-derived", "table6.11-bands-speed-derived", "table6.12-adaptive",
               "table6.13-fixed", "sec6.4-6.5-ttests", "sec6.6-prefilter", "tableB.1-B.2-models",
               "tableB.3-B.6-items")

#: rows true by construction: group -> {row index: (what the item must contain, why)}; ``None`` as
#: the index marks every row of the group.  The item text guards against a shifted index.
BY_CONSTRUCTION = {
    "calibration-idle": {None: ("", "the shipped cell is calibrated to the second-order idle models of "
                                    "Tables 6.1/6.3: its identified models match them by calibration")},
    "calibration-fingerprint": {None: ("cell", "the cells are calibrated to the engine's identification "
                                               "fingerprint (a missed item is a calibration failure)")},
    "calibration-prefilter-6.5": {6: ("static gain", "the cell's speed-torque gain is calibrated to Eq 6.24")},
    "calibration-speed-bands": {5: ("static gain", "the cell's band gains are calibrated to Table 6.11")},
    "ch3-listing-constants": {0: ("inertia coefficient", "the simulated cell is built with J = coefficient*60/pi, "
                                                         "so recovering it checks the simulator")},
    "eq5.31-safe-feedforward": {2: ("denominator", "ENGINE's b1, b2 copied into the design"),
                                3: ("denominator", "ENGINE's b1, b2 copied into the design")},
    "eq6.2-6.6-6.11-desired": {None: ("static gain", "unit static gain is built into the desired model")},
    "sec5.1-cycle": {0: ("number of observations", "the file format: one record per second")},
    "table4.1-identities": {None: ("relative residual", "a mathematical identity of the Poisson moment "
                                                        "functional, checked numerically")},
}


#: rows whose status is known to flip between machines (found by comparing runs on two CPUs):
#: group -> {row index: (what the item must contain, why, the status on the other side)}
BORDERLINE = {
    "table6.2-cell-roots": {7: ("model 4: pole -2.07", "the cell's third-order fit (model 4) is ill-conditioned: "
                                "a complex pole pair on one CPU, a real pole at -1.267 on another", "not reproduced")},
}


def classify(name: str, table: ComparisonTable) -> ComparisonTable:
    """``table`` with the group-level classifications of group ``name`` applied."""
    rows = list(table.rows)
    if name in CELL_GROUPS:
        rows = [replace(r, kind="cell") if r.kind == "recomputed" else r for r in rows]
    for index, (must, why) in BY_CONSTRUCTION.get(name, {}).items():
        for i in (range(len(rows)) if index is None else (index,)):
            r = rows[i]
            if must not in r.item:
                raise RuntimeError(f"{name} row {i} ({r.item!r}) is not the {must!r} row marked by construction")
            rows[i] = replace(r, by_construction=True,
                              reason=f"by construction: {why}" + (f"; {r.reason}" if r.reason else ""))
    for index, (must, why, alt) in BORDERLINE.get(name, {}).items():
        r = rows[index]
        if must not in r.item:
            raise RuntimeError(f"{name} row {index} ({r.item!r}) is not the {must!r} row marked borderline")
        rows[index] = replace(r, borderline_reason=why, alt_status=alt)
    return ComparisonTable(table.title, tuple(rows), table.note)


def cached_table(name: str, compute) -> ComparisonTable:
    """``compute()``, or the table that an earlier call for group *name* stored on disk.

    The file is ``<cache dir>/tables-<source hash>/<name>.json`` (:mod:`tuken.memo`): the chapter
    notebooks, the scorecard page and the tests of one version of the package compute each table
    once between them.  A table computed in another process is read back equal, row for row.
    """
    path = memo.cache_dir() / f"tables-{memo.source_hash()}" / f"{name}.json"
    return memo.cached(path, compute, ComparisonTable.to_json, ComparisonTable.from_json)


def scored_tables(tables: dict, namespace: dict) -> dict:
    """Wrap every function of a module's ``TABLES`` with :func:`classify` (also under its own name
    in ``namespace``, the module's globals), and return the new ``TABLES``.  A call without
    arguments, the scorecard's, is cached on disk (:func:`cached_table`)."""
    out = {}
    for name, f in tables.items():
        @functools.wraps(f)
        def wrapped(*args, _f=f, _name=name, **kwargs):
            if args or kwargs:
                return classify(_name, _f(*args, **kwargs))
            return cached_table(_name, lambda: classify(_name, _f()))
        out[name] = wrapped
        if namespace.get(f.__name__) is f:
            namespace[f.__name__] = wrapped
    return out
