"""Section 5.1: the reference cycle, its work, and the limits of Table 5.1."""
from __future__ import annotations

from functools import lru_cache

from .. import reference
from ..comparison import Comparison, ComparisonTable
from ..cycle import JOHN_DEERE_4276T, denormalize, load_schedule
from ..epa import _rules_1991


@lru_cache(maxsize=1)
def _cycle():
    return denormalize(load_schedule(), JOHN_DEERE_4276T)


def reference_work() -> ComparisonTable:
    """Section 5.1: records, motoring records and reference work of the denormalised cycle."""
    c = _cycle()
    rows = [
        Comparison("Section 5.1", "number of observations n", reference.claim("n_observations"), len(c),
                   0, reason="1199 one-second records in the shipped schedule"),
        Comparison("Section 5.1", "reference work", reference.claim("reference_work_bhp_hr"),
                   c.reference_work_bhp_hr(), 0.005, unit="bhp-hr",
                   reason="positive work of the reconstructed cycle on the listing's torque map; "
                          "tolerance = half a unit of the printed last digit"),
    ]
    return ComparisonTable("Section 5.1: the reference cycle for the John Deere 4276T", tuple(rows))


def table_5_1_limits() -> ComparisonTable:
    """Table 5.1: the SE limits derived from the engine (13 % of map torque, 8 % of power)."""
    t51 = reference.load("5.1")
    printed = {(r["statistic"], r["variable"]): r for r in t51.as_dicts()}
    derived = {(l.quantity, l.statistic): l for l in _rules_1991(JOHN_DEERE_4276T, False, "engine")}
    rows = [
        Comparison("Table 5.1", "torque SE limit = 13 % of map maximum torque",
                   printed[("SE_max", "torque")]["upper"], derived[("torque", "se")].high, 0.05,
                   unit="ft-lb", reason="13 % of the listing's 215 ft-lb map maximum (Table 3.1's 230 ft-lb would give 29.9)"),
        Comparison("Table 5.1", "power SE limit = 8 % of maximum power",
                   printed[("SE_max", "bhp")]["upper"], derived[("power", "se")].high, 0.05, unit="bhp",
                   reason="8 % of Table 3.1's 78 bhp is 6.24; the printed 6.4 needs 80 bhp "
                          "(the listing's map peaks at 76 bhp: 6.08)"),
    ]
    return ComparisonTable("Table 5.1: SE limits from their stated bases", tuple(rows))


TABLES = {"sec5.1-cycle": reference_work, "table5.1-se-limits": table_5_1_limits}


# group-level classifications (simulated-cell rows, by construction, borderline) for direct calls too
from ._rules import scored_tables  # noqa: E402

TABLES = scored_tables(TABLES, globals())
