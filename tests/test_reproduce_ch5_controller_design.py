"""Scorecard of Chapter 5 / Section 6.1 designs: every Comparison has the status the notes claim.

If a change in ``tuken.design`` moves a recomputed coefficient across its tolerance (or out of
the rounding band of its stated plant), the corresponding assertion fails. Statuses follow
``book/findings/findings_design.md`` (F1, F2, F5, F6, F9) and the rule in ``tuken/reproduce/ch5_controller_design.py``.
"""
import math

import numpy as np
import pytest
from status_helpers import assert_statuses  # noqa: E402

from tuken import reference
from tuken.reproduce import ch5_controller_design as ch5
from tuken.scorecard import ComparisonTable

R, P, N = "reproduced", "consistent", "not reproduced"
B, I = "by construction", "inconclusive"

# (source, item) -> status, per table
EXPECTED = {
    'eq5.23-5.25-safe-controller': {
        ('Eq 5.23', 'R: coefficient of z'): R,
        ('Eq 5.23', 'R: coefficient of z^0'): R,
        ('Eq 5.24', 'S: coefficient of z^2'): R,
        ('Eq 5.24', 'S: coefficient of z'): R,
        ('Eq 5.24', 'S: coefficient of z^0'): R,
        ('Eq 5.25', 'T: coefficient of z^2'): R,
        ('Eq 5.25', 'T: coefficient of z'): P,
        ('Eq 5.25', 'T: coefficient of z^0'): R,
    },
    'eq5.31-safe-feedforward': {
        ('Eq 5.31', 'numerator: coefficient of z'): P,
        ('Eq 5.31', 'numerator: coefficient of z^0'): R,
        ('Eq 5.31', 'denominator: coefficient of z'): B,
        ('Eq 5.31', 'denominator: coefficient of z^0'): B,
    },
    'eq6.3-6.5-cancelling': {
        ('Eq 6.3', 'R_c: coefficient of z'): P,
        ('Eq 6.3', 'R_c: coefficient of z^0'): P,
        ('Eq 6.4', 'S_c: coefficient of z^2'): P,
        ('Eq 6.4', 'S_c: coefficient of z'): P,
        ('Eq 6.4', 'S_c: coefficient of z^0'): P,
        ('Eq 6.5', 'T_c: coefficient of z^2'): P,
        ('Eq 6.5', 'T_c: coefficient of z'): P,
    },
    'eq6.7-6.9-non-cancelling': {
        ('Eq 6.7', 'R: coefficient of z'): P,
        ('Eq 6.7', 'R: coefficient of z^0'): P,
        ('Eq 6.8', 'S: coefficient of z^2'): P,
        ('Eq 6.8', 'S: coefficient of z'): P,
        ('Eq 6.8', 'S: coefficient of z^0'): P,
        ('Eq 6.9', 'T: coefficient of z^2'): P,
        ('Eq 6.9', 'T: coefficient of z'): P,
        ('Eq 6.9', 'T: coefficient of z^0'): N,
    },
    'eq6.12-6.14-origin-observer': {
        ('Eq 6.12', 'R: coefficient of z^2'): P,
        ('Eq 6.12', 'R: coefficient of z'): N,
        ('Eq 6.12', 'R: coefficient of z^0'): P,
        ('Eq 6.13', 'S: coefficient of z^3'): N,
        ('Eq 6.13', 'S: coefficient of z^2'): N,
        ('Eq 6.13', 'S: coefficient of z'): N,
        ('Eq 6.13', 'S: coefficient of z^0'): N,
        ('Eq 6.14', 'T: coefficient of z^3'): P,
        ('Section 6.1', 'unstable root of R (Eq 6.12)'): P,
    },
    'eq6.15-6.17-modified-search': {
        ('Eq 6.15', 'R*: coefficient of z^2'): N,
        ('Eq 6.15', 'R*: coefficient of z'): P,
        ('Eq 6.15', 'R*: coefficient of z^0'): P,
        ('Eq 6.16', 'S*: coefficient of z^3'): P,
        ('Eq 6.16', 'S*: coefficient of z^2'): N,
        ('Eq 6.16', 'S*: coefficient of z'): N,
        ('Eq 6.16', 'S*: coefficient of z^0'): N,
        ('Eq 6.17', 'T*: coefficient of z^3'): P,
        ('Eq 6.17', 'T*: coefficient of z^2'): N,
        ('Eq 6.17', 'T*: coefficient of z'): P,
        ('Eq 6.17', 'T*: coefficient of z^0'): P,
        ('Section 6.1', 'observer zero a_o where the search stops'): P,
    },
    'eq6.18-6.20-no-integrator': {
        ('Eq 6.18', 'R: coefficient of z^0'): N,
        ('Eq 6.19', 'S: coefficient of z'): N,
        ('Eq 6.19', 'S: coefficient of z^0'): N,
        ('Eq 6.20', 'T: coefficient of z'): N,
        ('Eq 6.20', 'T: coefficient of z^0'): N,
    },
}


@pytest.fixture(scope="module")
def tables():
    return {name: fn() for name, fn in ch5.TABLES.items()}


def test_tables_cover_expected_groups(tables):
    assert set(tables) == set(EXPECTED)
    for t in tables.values():
        assert isinstance(t, ComparisonTable) and len(t) > 0


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_comparison_has_the_claimed_status(tables, name):
    assert_statuses(tables[name], EXPECTED[name], key=lambda r: (r.source, r.item))


def test_printed_values_come_from_reference_and_tolerance_is_half_unit(tables):
    for t in tables.values():
        for r in t:
            assert isinstance(r.printed, reference.PrintedNumber), (r.source, r.item)
            assert r.abs_tolerance == pytest.approx(reference.half_unit(r.printed))
            assert r.reason, (r.source, r.item)


def test_one_comparison_per_printed_coefficient(tables):
    # every printed coefficient except a monic R's leading 1 and terms the text does not print
    for eq in ("5.23", "5.24", "5.25", "6.3", "6.4", "6.5", "6.7", "6.8", "6.9", "6.12", "6.13",
               "6.14", "6.15", "6.16", "6.17", "6.18", "6.19", "6.20"):
        row = reference.equation(eq)
        n_printed = sum(1 for i, c in enumerate(row["num"])
                        if isinstance(c, float) and not (i == 0 and row["name"].startswith("R")))
        n_rows = sum(1 for t in tables.values() for r in t if r.source == f"Eq {eq}")
        assert n_rows == n_printed, eq


def test_reproduced_rows_are_really_within_half_a_unit(tables):
    for t in tables.values():
        for r in t:
            if r.status == R:
                assert abs(r.computed - r.printed) <= reference.half_unit(r.printed) * (1 + 1e-9)
            elif r.status == "by construction":
                assert "by construction" in r.reason
            elif r.computed is not None and abs(r.computed - r.printed) <= reference.half_unit(r.printed):
                # within half a unit at the stated plant, but no plant gives it with the other coefficients
                assert r.status == N and "misprint" in r.reason, r.item
            else:
                assert r.computed is None or abs(r.computed - r.printed) > reference.half_unit(r.printed)


def test_eqs_6_3_6_9_jointly_one_plant_but_t2():
    """One plant inside Eq 6.1's rounding gives 14 of the 15 coefficients of Eqs 6.3-6.9 together;
    t2 of Eq 6.9 = a^2 t0 for every plant, so the printed t0 = 1.635 forces t2 = 0.431, not 0.430."""
    fit = ch5.joint_fit_6_1()
    assert np.all(np.abs(fit["x"]) <= 1.0)
    others = {k: v for k, v in fit["r"].items() if not (k[1] == "6.9" and k[3] == 2)}
    assert len(others) == 14 and max(others.values()) <= 1.001
    lo, hi = fit["t2_range"]
    assert 0.4308 < lo < hi < 0.4312 and fit["t2_ratio"] == pytest.approx(fit["a"] ** 2, rel=1e-9)
    t2 = [r for r in ch5.non_cancelling_table() if r.source == "Eq 6.9" and r.item.endswith("z^0")][0]
    assert t2.status == N and "misprint" in t2.reason


def test_eqs_6_12_6_17_from_a_plant_inside_the_rounding():
    """The Chapter 5 page's claim, measured: R of Eqs 6.12/6.15 and a_o to the printed digits,
    Eqs 6.14, 6.16, 6.17 within 2.5 half units, S of Eq 6.13 27-59 half units off."""
    m = ch5.inside_rounding_misfits()
    assert max(m["6.12"] + m["6.15"]) <= 1.0 and m["a_o"] == pytest.approx(0.42)
    assert max(m["6.14"] + m["6.16"] + m["6.17"]) <= 2.5
    assert 26 < min(m["6.13"][i] for i in (0, 2, 3)) and max(m["6.13"]) < 60


def test_eqs_6_12_6_17_are_judged_jointly(tables):
    """The joint rule: the consistent rows of Eqs 6.12-6.17 are exactly those that one plant inside Eq 6.10's
    rounding (PLANT_6_10_JOINT) reaches together; the rest are not reproduced, although the stated plant's
    rounding band (coefficient by coefficient) contains every one of them."""
    assert ch5.in_box_6_10(ch5.PLANT_6_10_JOINT) and ch5.in_box_6_10(ch5.PLANT_6_10_INSIDE_ROUNDING)
    assert not ch5.in_box_6_10(((0.0756, 0.00236, -0.049), (1.0, -2.245, 1.717, -0.450)))
    m = ch5.inside_rounding_misfits(ch5.PLANT_6_10_JOINT)
    # every coefficient of Eqs 6.12-6.17 within 7 half units together (the corner plant leaves S of 6.13 27-59 off)
    assert max(max(m[eq]) for eq in ("6.12", "6.13", "6.14", "6.15", "6.16", "6.17")) < 7.5
    assert m["a_o"] == pytest.approx(0.42) and abs(m["root"] - (-14.4)) <= 0.05
    n_joint = 0
    for name in ("eq6.12-6.14-origin-observer", "eq6.15-6.17-modified-search"):
        for r in tables[name]:
            if not r.source.startswith("Eq") or r.item == "S: coefficient of z^2":
                continue
            eq = r.source.split()[1]
            printed = list(reference.equation(eq)["num"])
            k = int(r.item.rsplit("^", 1)[1]) if "^" in r.item else (1 if r.item.endswith("z") else 0)
            misfit = m[eq][len(printed) - 1 - k]
            assert (r.status in (R, P)) == (misfit <= 1.001), (r.item, misfit, r.status)
            n_joint += misfit <= 1.001
    assert n_joint == 9
    # the joint search itself: a short run from the nominal plant stays in the box and improves on it
    b, a, f = ch5.joint_search_6_10(starts=[np.zeros(6)], maxfev=60)
    assert ch5.in_box_6_10((b, a))
    b0, a0, f0 = ch5.joint_search_6_10(starts=[np.zeros(6)], maxfev=1)
    assert f < f0


def test_partly_rows_lie_inside_the_rounding_band(tables):
    # a 'partly' row of Eqs 6.3-6.17 must have its printed value inside the seeded band
    for name in ("eq6.3-6.5-cancelling", "eq6.7-6.9-non-cancelling",
                 "eq6.12-6.14-origin-observer", "eq6.15-6.17-modified-search"):
        for r in tables[name]:
            if r.status == P and r.source.startswith("Eq"):
                assert "rounding band" in r.reason
                lo, hi = (float(x) for x in r.reason.split("rounding band ")[1].rstrip("]").split(" .. "))
                assert lo - 1e-3 * abs(lo) - r.abs_tolerance <= r.printed <= hi + 1e-3 * abs(hi) + r.abs_tolerance


def test_misprint_6_13_would_be_partly_with_461_6():
    # F5: with 461.6 the printed S satisfies S(1) = T(1) ~ 4.106 and lies inside the band
    s = [-180.55, 461.6, -387.59, 110.66]
    assert sum(s) == pytest.approx(4.106, abs=0.02)
    lo, hi = ch5.bands("6.12-6.14")["S"]
    assert lo[1] <= 461.6 <= hi[1]
    assert not lo[1] <= 46.16 <= hi[1]


def test_unstable_root_and_search_end_from_stated_plant():
    c = ch5.computed()
    assert c["6.12 root"] < -1.0                    # outside the unit circle, as the text says
    # erratum E6.4's number, at the tolerance its test had before it moved into the Ch 5 notebook
    # (abs 0.02; the notebook's round(.., 1) == -20.4 allows +-0.05): tuken's design for the stated
    # Eq 6.10 plant, tau 0.30 s, observer at the origin
    assert c["6.12 root"] == pytest.approx(-20.38, abs=0.02)
    from tuken.design import pole_placement
    from tuken.design.dissertation import PLANT_6_10
    d = pole_placement(*PLANT_6_10, 0.2, tau=0.30, observer=0.0)
    poles = d.report.controller_poles
    assert float(np.real(poles[np.argmax(np.abs(poles))])) == pytest.approx(c["6.12 root"], abs=1e-9)
    assert math.isclose(c["6.15 a_o"], 0.46, abs_tol=1e-9)
    assert np.all(np.abs(np.roots(c["6.15"])) <= 1.0 + 1e-9)
