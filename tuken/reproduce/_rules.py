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
                                               "fingerprint (Tables 6.1-6.4, B.1-B.2, 6.8-6.9)")},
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
    "eq6.1-6.10-plants": {1: ("largest pole modulus", "no number is printed: the row checks that the printed "
                                                     "plant is stable")},
    "table6.13-fixed": {0: ("fraction of valid tests", "the printed 1.0 is an inference from the text (24 tests "
                                                       "reported, all used), not a printed number")},
}

#: the last delay of the identification's delay search grid (30 steps of 0.02 s, :mod:`tuken.ident.search`)
DELAY_GRID_END_S = 0.60


#: rows whose status is known to flip between machines (found by comparing runs on two CPUs):
#: group -> {row index: (what the item must contain, why, the status on the other side)}
BORDERLINE = {
    "table6.2-cell-roots": {7: ("model 4: pole -2.07", "the cell's third-order fit (model 4) is ill-conditioned: "
                                "a complex pole pair on one CPU, a real pole at -1.267 on another", "not reproduced")},
}


#: printed numbers that more than one group scores: group -> {row index: (the counted group, its row
#: index, what this row is)}; ``None`` as the index: row i of the group is row i of the counted one.
#: The scorecard counts the printed number once, as the counted row, with this row as one of its
#: readings (:func:`merge_readings`); this row stays in its own table, marked not counted.
READING_OF = {
    "table4.2-monte-carlo-N250": {None: ("table4.2-monte-carlo", None,
                                         "N = 250: the text's 5-s identification records (Section 4.4.1)")},
    "table4.3-monte-carlo": {i: ("table4.2-monte-carlo", i, "printed again as Table 4.3's noise-free row")
                             for i in range(5)},
    "errata-table3.1-si-units": {0: ("table3.1-derived", 2, "the Table 3.1 conversion, as the errata score it"),
                                 1: ("table3.1-derived", 3, "the Table 3.1 conversion, as the errata score it"),
                                 2: ("table3.1-derived", 1, "from the printed 276 in^3"),
                                 **{i: ("table3.1-derived", i + 1,
                                        "the Table 3.1 conversion, as the errata score it") for i in range(3, 10)}},
    "eq5.31-safe-feedforward": {0: ("eq4.35", 4, "printed again in Eq 5.31")},
}

#: the reading label of the counted row of a group that has other readings
READING_LABEL = {
    "table4.2-monte-carlo": "N = 500: the listing's identification records",
    "table3.1-derived": "from the printed SI inputs",
    "eq4.35": "Eq 4.35",
}


def _same_item(a, b) -> bool:
    return a.printed_range == b.printed_range and (
        a.printed is None and b.printed is None
        or a.printed is not None and b.printed is not None and float(a.printed) == float(b.printed))


def merge_readings(groups: dict) -> dict:
    """The groups with every printed number counted once (:data:`READING_OF`).

    A row declared a reading of another gets that row's source key and ``counted=False``; the
    counted row gets it as one of its ``readings`` (its status is then the least favourable of
    its readings) and the places where the number is printed.  A declared pair whose printed
    values differ raises: the declaration would be wrong.
    """
    out = {name: list(t.rows) for name, t in groups.items()}
    extra: dict = {}
    for name, decl in READING_OF.items():
        if name not in out:
            continue
        rows = out[name]
        for index, (target, tindex, why) in decl.items():
            for i in (range(len(rows)) if index is None else (index,)):
                j = i if tindex is None else tindex
                if target not in out:
                    continue
                primary, r = out[target][j], rows[i]
                if not _same_item(primary, r):
                    raise RuntimeError(f"{name}#{i} ({r.item!r}, {r.printed}) is not a reading of "
                                       f"{target}#{j} ({primary.item!r}, {primary.printed})")
                rows[i] = replace(r, key=primary.source_key, counted=False, reading=why,
                                  reason=f"counted once, as {target}#{j}; {r.reason}")
                extra.setdefault((target, j), []).append(rows[i])
    for (target, j), readings in extra.items():
        p = out[target][j]
        places = tuple(dict.fromkeys([p.source] + [r.source for r in readings]))
        out[target][j] = replace(p, key=p.source_key, reading=p.reading or READING_LABEL.get(target, ""),
                                 readings=p.readings + tuple(replace(r, readings=()) for r in readings),
                                 places=places if len(places) > 1 else p.places)
    return {name: ComparisonTable(groups[name].title, tuple(rows), groups[name].note) for name, rows in out.items()}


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
            if name.startswith("calibration") and r.rule_status != "reproduced":
                # a calibration target the cell misses (outside the dissertation's own test-to-test
                # scatter) is a failure of the calibration, not an identity
                rows[i] = replace(r, reason=f"calibration failure: the cell misses its calibration target ({why})"
                                  + (f"; {r.reason}" if r.reason else ""))
                continue
            rows[i] = replace(r, by_construction=True,
                              reason=f"by construction: {why}" + (f"; {r.reason}" if r.reason else ""))
    for i, r in enumerate(rows):
        # a delay identified at the end of the search grid is where the search stops, not a measurement
        if ("delay" in r.item and not r.by_construction and r.computed is not None and r.printed is not None
                and abs(float(r.computed) - DELAY_GRID_END_S) < 1e-9 and abs(float(r.printed) - DELAY_GRID_END_S) < 1e-9):
            rows[i] = replace(r, by_construction=True,
                              reason=f"by construction: {DELAY_GRID_END_S:.2f} s is the last delay of the search "
                                     f"grid, so a search that runs to its end returns it" + (f"; {r.reason}" if r.reason else ""))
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
