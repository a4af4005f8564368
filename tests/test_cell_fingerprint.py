"""The engine's identification fingerprint on both simulated cells (Section 6.1, Tables 6.1-6.4,
B.1-B.2, 6.8-6.9), measured with the listing's estimator ``identify_step(method="pmf-1991")``
on the listing's ``IDENT`` records: 20 idle seeds per path and five band tests per cell.

The records and fits are computed once per version of the package
(:func:`tuken.ident.calibration.fingerprint` caches them through :mod:`tuken.memo`) and shared by
every test of this module (and by the scorecard's calibration rows).
"""
import pytest

from tuken.ident import calibration as cal
from tuken.plant.calibrate import FINGERPRINT

CELLS = ("physical", "identified")

#: items the frozen cells (commit 2177828) miss, measured at the freeze (notes/wave-2026-12-22/fingerprint.md):
#: calibration failures, reported on the scorecard (group calibration-fingerprint)
KNOWN_MISSES = {
    ("physical", "throttle", "models 2 or 3 selected"), ("physical", "throttle", "model 6 selected"),
    ("physical", "throttle", "selected delay in"), ("physical", "throttle", "median model-2 damping"),
    ("physical", "speed", "model 6 selected"), ("physical", "speed", "selected delay in"),
    ("physical", "speed", "median model-2 damping"), ("physical", "speed", "median model-2 natural frequency"),
    ("physical", "speed", "model 3 selected in the speed bands"),
    ("identified", "throttle", "models 2 or 3 selected"), ("identified", "throttle", "model 6 selected"),
    ("identified", "throttle", "selected delay in"), ("identified", "throttle", "model 3 selected in the speed bands"),
    ("identified", "speed", "model 6 selected"), ("identified", "speed", "selected delay in"),
}
PATHS = ("throttle", "speed")


@pytest.fixture(scope="module")
def prints():
    return {cell: cal.fingerprint(cell) for cell in CELLS}


def _item(fp, start):
    found = [i for i in fp.items if i.name.startswith(start)]
    assert len(found) == 1, (start, [i.name for i in fp.items])
    return found[0]


def test_fingerprint_is_measured_as_the_brief_says(prints):
    for cell, fp in prints.items():
        assert fp.cell == cell
        assert len(fp.seeds) >= 20
        for path in PATHS:
            assert len(fp.records[path]) == len(fp.seeds)
            assert len(fp.bands[path]) == 5
            # every record was searched over the listing's six structures
            assert all(set(r["sse"]) == {"1", "2", "3", "4", "5", "6"} for r in fp.records[path])


@pytest.mark.parametrize("cell", CELLS)
@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("item", ["models 2 or 3 selected", "model 6 selected", "selected delay in",
                                  "median model-2 SSE", "selected models with a right-half-plane zero",
                                  "median model-2 damping", "median model-2 natural frequency",
                                  "model 3 selected in the speed bands"])
def test_fingerprint_item_holds(prints, cell, path, item):
    """Every item holds except the calibration failures of the frozen cells (KNOWN_MISSES): those
    are reported as failures on the scorecard and must stay failures until the cell is re-frozen."""
    it = _item(prints[cell], f"{path}: {item}")
    if (cell, path, item) in KNOWN_MISSES:
        assert not it.passed, f"{cell} cell, {it.name} now holds: remove it from KNOWN_MISSES"
    else:
        assert it.passed, f"{cell} cell, {it.name}: target {it.target}, achieved {it.achieved}"


def test_fingerprint_items_can_fail():
    """The scoring is not true by construction: records like today's old cell (model 6 wins,
    short delays, small SSE, an RHP zero) fail the items."""
    bad = {"best": 6, "delay_s": 0.12, "rhp_zero": True, "sse": {str(m): 30.0 for m in range(1, 7)},
           "m2_valid": True, "m2_sse": 30.0, "m2_delay_s": 0.44, "m2_damping": 0.2, "m2_wn": 3.5,
           "m2_poles": [[-1.75, 3.0], [-1.75, -3.0]], "seed": 0, "rpm": 1200.0}
    recs = {p: [dict(bad, seed=s) for s in range(20)] for p in PATHS}
    bands = {p: [dict(bad, best=5) for _ in range(5)] for p in PATHS}
    fp = cal.score_fingerprint("physical", range(20), recs, bands)
    assert not fp.passed
    assert all(not i.passed for i in fp.items)


def test_fingerprint_thresholds_are_the_briefs():
    assert FINGERPRINT["models_2_3_min_share"] == 0.6 and FINGERPRINT["model_6_max_share"] == 0.1
    assert FINGERPRINT["delay_range_s"] == (0.36, 0.44) and FINGERPRINT["delay_min_share"] == 0.8
    assert FINGERPRINT["model2_sse_printed"] == {"throttle": (316.0, 393.0), "speed": (149.0, 288.0)}
    tol = cal._second_order_tolerance("B.1", "6.1")
    assert tol["damping"][0] == pytest.approx(0.891, abs=1e-3) and tol["wn"][0] == pytest.approx(2.166, abs=1e-3)
    tol = cal._second_order_tolerance("B.2", "6.3")
    assert tol["damping"][0] == pytest.approx(0.659, abs=1e-3) and tol["wn"][0] == pytest.approx(2.694, abs=1e-3)
