"""One function per dissertation table, equation group or figure: printed beside reproduced.

Each function computes its values with ``tuken`` code from the dissertation's stated inputs and
returns a :class:`tuken.scorecard.ComparisonTable` (printed values come from
:mod:`tuken.reference`, typed once from the text, and appear only in the "printed" column).
:func:`all_tables` collects every group for the scorecard page and its tests.  Every module's
``TABLES`` functions are wrapped by :func:`tuken.reproduce._rules.scored_tables`, which applies the
classifications that belong to a group rather than to one function (simulated-cell rows,
rows true by construction, rows known to sit on their boundary), so a notebook calling a function
directly sees the same statuses as the scorecard; a call without arguments is also cached on disk
(:func:`tuken.reproduce._rules.cached_table`, keyed by :func:`tuken.memo.source_hash`), so the
chapter notebooks, the scorecard page and the tests compute each table once per package version.
"""
from __future__ import annotations

import importlib

from ..comparison import ComparisonTable

#: modules that contribute comparison groups; each exposes ``TABLES``: name -> function, and may
#: expose ``SCORECARD`` (a subset of the names) when some of its tables are evidence, not reproductions
MODULES = ("tuken.reproduce.ch3_system_modelling", "tuken.reproduce.ch4_parameter_estimation", "tuken.reproduce.ch5_1_epa_cycle", "tuken.reproduce.ch5_controller_design", "tuken.reproduce.ch6_1_self_tuning",
           "tuken.reproduce.ch6_2_adaptive_comparison",
           "tuken.reproduce.errata", "tuken.reproduce.coverage")

def all_tables(modules=MODULES) -> dict[str, ComparisonTable]:
    """Run every registered reproduction and return {name: ComparisonTable}."""
    out = {}
    for modname in modules:
        mod = importlib.import_module(modname)
        names = getattr(mod, "SCORECARD", tuple(mod.TABLES))
        for name in names:
            out[name] = mod.TABLES[name]()
    return out
