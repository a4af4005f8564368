"""The scorecard: one rule per kind of evidence, the tolerance cap, by-construction rows, two totals,
the on-disk cache, rounded reprs and borderline rows."""
import json
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tuken.comparison import POWER_DEVIATION, POWER_PASS_MAX
from tuken.reference import PrintedNumber
from tuken.scorecard import (
    RULES,
    STATUSES,
    TOTALS,
    Comparison,
    ComparisonTable,
    Scorecard,
    campaign_mean,
    campaign_sd,
    collect_cached,
    monte_carlo,
    tolerance_cap,
    welch,
)

P = PrintedNumber


def test_recomputed_rule_half_unit_then_reach():
    # reproduced only within half a unit of the printed digit, whatever tolerance the row states
    assert Comparison("x", "a", P("1.00"), 1.004, 0.005).status == "reproduced"
    assert Comparison("x", "a", P("1.00"), 1.006, 0.005).status == "not reproduced"
    # a stated tolerance beyond the half unit is the reach of the inputs' rounding: consistent
    row = Comparison("x", "a", P("1.00"), 1.02, 0.03)
    assert row.abs_tolerance == pytest.approx(0.005) and row.consistent_bound == pytest.approx(0.03)
    assert row.status == "consistent"
    assert Comparison("x", "a", P("1.00"), 1.02, 0.005, reach=0.025).status == "consistent"
    assert Comparison("x", "a", P("1.00"), 1.2, 0.005, reach=0.025).status == "not reproduced"
    # no five-tolerance "partly" any more
    assert Comparison("x", "a", 1.00, 1.02, 0.005).status == "not reproduced"
    assert Comparison("x", "a", 2.0, None, 0.1).status == "not reproduced"
    assert Comparison("x", "a", 2.0, math.nan, 0.1).status == "not reproduced"
    assert Comparison("x", "a", 2.0, 2.0, 0.1, fixed_status="consistent").status == "consistent"
    with pytest.raises(ValueError):
        Comparison("x", "a", 1, 1, fixed_status="partly")
    with pytest.raises(ValueError):
        Comparison("x", "a", 1, 1, kind="guess")


def test_relative_tolerance_is_a_fraction_of_the_printed_magnitude():
    # 10 % of |2.0| = 0.2: 2.15 passes relatively, not as an absolute 0.1
    row = Comparison("x", "a", 2.0, 2.15, 0.1, relative=True)
    assert row.stated_tolerance == pytest.approx(0.2) and row.abs_tolerance == pytest.approx(0.2)
    assert row.status == "reproduced"
    assert Comparison("x", "a", 2.0, 2.15, 0.1).status == "not reproduced"
    assert Comparison("x", "a", 2.0, 2.25, 0.1, relative=True).status == "not reproduced"
    # the magnitude, not the signed value: a negative printed value keeps a positive tolerance
    assert Comparison("x", "a", -2.0, -2.15, 0.1, relative=True).status == "reproduced"
    assert Comparison("x", "a", -2.0, -2.25, 0.1, relative=True).status == "not reproduced"
    # a printed number: reproduced stays within half its last unit, the relative tolerance is the reach
    pn = Comparison("x", "a", P("2.0"), 2.15, 0.1, relative=True)
    assert pn.abs_tolerance == pytest.approx(0.05) and pn.consistent_bound == pytest.approx(0.2)
    assert pn.status == "consistent"
    # a cell row (the SSE-ratio rows of Tables 6.1/6.3): 50 % of 10, consistent within twice
    cell = dict(kind="cell", relative=True)
    assert Comparison("x", "a", 10.0, 14.0, 0.5, **cell).rule_status == "reproduced"
    assert Comparison("x", "a", 10.0, 5.5, 0.5, **cell).rule_status == "reproduced"
    assert Comparison("x", "a", 10.0, 4.0, 0.5, **cell).status == "not reproduced"   # beyond the cap of 5
    assert Comparison("x", "a", 10.0, 2.0, 0.3, **cell).status == "not reproduced"
    assert Comparison("x", "a", 10.0, 14.0, 0.3, **cell).rule_status == "consistent"
    # a 50 % band passes a 20 % deviation: the power rule makes such rows inconclusive
    assert Comparison("x", "a", 10.0, 14.0, 0.5, **cell).status == "inconclusive"
    assert Comparison("x", "a", 10.0, 10.3, 0.05, **cell).status == "reproduced"


def test_categorical_rows_need_an_exact_match():
    # a selected model number: 6 against a printed 5 is not "consistent", whatever the tolerance says
    assert Comparison("T", "model", 5, 6, 0.5, kind="cell").rule_status == "consistent"
    for kind in ("cell", "recomputed"):
        six = Comparison("T", "model", 5, 6.0, 0.5, kind=kind, categorical=True)
        assert six.status == "not reproduced" and six.consistent_bound is None and not six.borderline
        assert Comparison("T", "model", 5, 5.0, 0.0, kind=kind, categorical=True).status == "reproduced"
    back = Comparison.from_json(json.loads(json.dumps(six.to_json())))
    assert back.categorical and back.status == "not reproduced"


def test_by_construction_is_never_reproduced():
    row = Comparison("x", "a", 1.0, 1.0, 0.1, by_construction=True)
    assert row.status == "by construction"
    t = ComparisonTable("T", [row, Comparison("x", "b", 1.0, 1.0, 0.1)])
    assert t.counts()["by construction"] == 1 and t.counts()["reproduced"] == 1


def test_welch_matches_the_pooled_t_for_equal_n():
    # Table 6.13 BHP SE: printed 5.3 (sd 0.15, 24 tests) against a campaign at 5.85 (sd 0.3, 10 runs)
    t, p, d = welch(5.3, 0.15, 24, 5.85, 0.3, 10)
    assert t > 5 and p < 0.001 and d > 0.8
    # equal n: Welch t equals the pooled t of Eqs 6.21-6.22
    t2, _, _ = welch(1.0, 0.2, 10, 1.1, 0.3, 10)
    sp = math.sqrt((9 * 0.04 + 9 * 0.09) / 18)
    assert t2 == pytest.approx(0.1 / (sp * math.sqrt(2 / 10)))


def test_campaign_rule():
    same = campaign_mean("T", "m", 1.00, 0.05, 1.005, 0.05, 10)
    assert same.status == "reproduced"
    far = campaign_mean("T", "m", 1.00, 0.05, 1.20, 0.05, 10)
    assert far.status == "not reproduced"
    # not significant, but not small either: consistent
    mid = campaign_mean("T", "m", 1.00, 0.30, 1.20, 0.30, 10)
    assert mid.welch[1] > 0.05 and abs(mid.welch[2]) > 0.5 and mid.rule_status == "consistent"
    # ... and a test that would still pass a 20 % deviation: inconclusive (the power rule)
    assert mid.inconclusive and mid.status == "inconclusive"
    # a two-printed-sd window would have passed this (about 4.5 standard errors)
    old = campaign_mean("T", "m", 5.3, 0.15, 5.59, 0.15, 10)
    assert abs(old.deviation) < 2 * 0.15 and old.status == "not reproduced"
    assert campaign_sd("T", "sd", 0.10, 0.11, 10).rule_status == "reproduced"
    assert campaign_sd("T", "sd", 0.10, 0.40, 10).status == "not reproduced"
    # an F test of ten against ten cannot see a 20 % larger standard deviation: inconclusive
    assert campaign_sd("T", "sd", 0.10, 0.11, 10).status == "inconclusive"
    # fewer than ten completed runs: inconclusive whatever the numbers
    assert campaign_mean("T", "m", 1.00, 0.05, 1.005, 0.05, 9).status == "inconclusive"


def test_monte_carlo_rule_and_cap():
    row = monte_carlo("T", "b1", P("0.55"), 0.50, 0.02, 0.005)
    assert row.abs_tolerance == pytest.approx(0.045) and row.status == "consistent"
    assert row.consistent_bound == pytest.approx(0.0675)
    wide = monte_carlo("T", "SSE", P("192"), 66.8, 200.0, 0.5)
    assert wide.abs_tolerance <= tolerance_cap(wide.printed) and wide.status == "not reproduced"
    assert "capped" in wide.reason
    # at the cap a value 20 % off still passes: "reproduced" at the cap is inconclusive
    capped_row = monte_carlo("T", "SSE", P("10.63"), 12.0, 8.0, 0.005, n_runs=100)
    assert capped_row.rule_status == "reproduced" and capped_row.status == "inconclusive"
    assert capped_row.pass_probability > 0.9


def test_monte_carlo_borderline_is_two_standard_errors():
    # bound 2 * 0.02 + 0.005 = 0.045; the mean of 100 runs has a standard error of 0.002
    near = monte_carlo("T", "b1", P("0.55"), 0.55 - 0.046, 0.02, 0.005, n_runs=100)
    far = monte_carlo("T", "b1", P("0.55"), 0.55 - 0.020, 0.02, 0.005, n_runs=100)
    assert near.computed_se == pytest.approx(0.002) and near.borderline and not far.borderline
    assert far.status == "reproduced" and far.possible_statuses == {"reproduced"}
    assert {"reproduced", "consistent"} <= near.possible_statuses


def test_readings_take_the_least_favourable_status():
    a = Comparison("Table 4.2", "b1", P("0.70"), 0.702, 0.005, reading="N = 500")
    b = Comparison("Table 4.2", "b1", P("0.70"), 0.760, 0.005, reading="N = 250", counted=False)
    both = Comparison("Table 4.2", "b1", P("0.70"), 0.702, 0.005, reading="N = 500", readings=(b,))
    assert a.status == "reproduced" and b.status == "not reproduced" and both.status == "not reproduced"
    assert both.own_status == "reproduced"
    back = Comparison.from_json(json.loads(json.dumps(both.to_json())))
    assert back == both and back.readings[0].reading == "N = 250"
    t = ComparisonTable("T", [both, b])
    assert sum(t.counts().values()) == 1            # the uncounted reading is not counted


def test_range_claims_are_scored_as_ranges():
    inside = Comparison("Section 6.1", "zero", None, 0.55, 0.0, printed_range=(P("0.3"), P("0.8")))
    edge = Comparison("Section 6.1", "zero", None, 0.86, 0.0, printed_range=(P("0.3"), P("0.8")))
    out = Comparison("Section 6.1", "zero", None, 0.0, 0.0, printed_range=(P("0.3"), P("0.5")))
    assert inside.deviation == 0 and inside.status == "reproduced"
    assert edge.deviation == pytest.approx(0.06) and edge.status == "not reproduced"
    assert out.status == "not reproduced" and out.deviation == pytest.approx(-0.3)
    back = Comparison.from_json(json.loads(json.dumps(inside.to_json())))
    assert back == inside and back.printed_range[0].text == "0.3"


def test_borderline_rows_accept_two_statuses():
    # -1.7435 against a printed -1.744 sits exactly on the half unit
    row = Comparison("Eq 5.24", "s", P("-1.744"), -1.7435, 0.0005)
    assert row.borderline and row.possible_statuses == {"reproduced", "not reproduced"}
    clear = Comparison("Eq 5.24", "s", P("-1.744"), -1.7441, 0.0005)
    assert not clear.borderline and clear.possible_statuses == {"reproduced"}
    known = Comparison("T", "pole", -1.267, -1.66, 0.2, kind="cell", borderline_reason="flips with BLAS",
                       alt_status="consistent")
    assert known.borderline and known.possible_statuses == {known.status, "consistent"}


def test_reprs_are_rounded():
    row = Comparison("Table 4.2", "b1", P("0.6862"), 0.686108649946018, 0.00005, unit="x1e-3")
    for text in (repr(row), str(ComparisonTable("T", [row])), ComparisonTable("T", [row])._repr_html_()):
        assert "08649946018" not in text and "partly_factor" not in text and "tolerance=" not in text
        assert not re.search(r"\d\.\d{9,}", text)
    card = Scorecard({"g": ComparisonTable("T", [row])})
    assert "08649946018" not in repr(card) + card._repr_html_()


def test_json_round_trip_keeps_printed_text():
    row = Comparison("Eq 6.9", "t2", P("0.430"), 0.43102, 0.0005, reason="r")
    back = Comparison.from_json(json.loads(json.dumps(row.to_json())))
    assert back == row and back.printed.text == "0.430" and back.status == row.status


@pytest.fixture(scope="module")
def card():
    return collect_cached()


def test_every_registered_group_has_rows(card):
    assert card.groups
    for name, table in card.groups.items():
        assert len(table) > 0, name
        for row in table:
            assert row.printed is not None or row.fixed_status is not None, (name, row.item)


def test_no_tolerance_exceeds_half_the_printed_magnitude(card):
    """The cap: a tolerance (or reach) above |printed|/2 would accept the opposite sign or twice the value."""
    too_wide = []
    for name, table in card.groups.items():
        for i, row in enumerate(table):
            if row.fixed_status is not None or row.by_construction or row.printed is None:
                continue
            cap = tolerance_cap(row.printed) * (1 + 1e-9)
            widest = max(row.abs_tolerance, row.consistent_bound or 0.0)
            if widest > cap:
                too_wide.append(f"{name} #{i} {row.item}: {widest:.4g} > {cap:.4g}")
    assert not too_wide, "\n".join(too_wide)


def test_by_construction_rows_are_marked(card):
    bc = {(n, i) for n, t in card.groups.items() for i, r in enumerate(t) if r.status == "by construction"}
    for must in [("eq5.31-safe-feedforward", 2), ("eq5.31-safe-feedforward", 3), ("eq6.2-6.6-6.11-desired", 0),
                 ("sec5.1-cycle", 0), ("eq4.35", 6), ("eq4.35", 9), ("eq6.1-6.10-plants", 1), ("table6.13-fixed", 0),
                 ("table6.1-model1", 0)]:
        assert must in bc, must


def test_calibration_rows_that_miss_their_target_say_so(card):
    """A calibration row is by construction only when it meets its target (reproduced by its rule);
    one that misses it is a calibration failure, scored by its rule and listed on the page."""
    from tuken.reproduce._rules import BY_CONSTRUCTION
    for name, marks in BY_CONSTRUCTION.items():
        if not name.startswith("calibration") or name not in card.groups:
            continue
        rows = card.groups[name].rows
        for i in (range(len(rows)) if None in marks else marks):
            r = rows[i]
            if r.by_construction:
                assert replace(r, by_construction=False).rule_status == "reproduced", (name, i)
            else:
                assert "calibration failure" in r.reason and r.status != "reproduced", (name, i)
    assert all(r.status != "reproduced" for r in card.calibration_failures())


def test_a_delay_at_the_end_of_the_search_grid_is_by_construction():
    from tuken.reproduce._rules import classify
    t = classify("x", ComparisonTable("T", [Comparison("Table 6.1", "model 1: delay T_f", P("0.60"), 0.6, 0.005),
                                            Comparison("Table 6.1", "model 2: delay T_f", P("0.40"), 0.4, 0.005)]))
    assert [r.status for r in t] == ["by construction", "reproduced"]


def test_two_totals_cover_every_counted_row(card):
    tot = card.totals()
    assert set(tot) == set(TOTALS)
    counted = sum(1 for t in card.groups.values() for r in t if r.counted)
    assert sum(sum(c.values()) for c in tot.values()) == counted == len(card.counted_rows())
    assert sum(card.counts().values()) == counted
    for c in tot.values():
        assert set(c) == set(STATUSES)
    md = card.to_markdown()
    assert all(name in md for name in TOTALS)
    assert all(r.status != "reproduced" for r in card.not_reproduced())
    assert set(RULES) == {k for kinds in TOTALS.values() for k in kinds}


def test_no_two_counted_rows_share_a_source_key(card):
    """One printed number, one row: every counted row has its own source key."""
    shared = card.shared_keys()
    assert not shared, "\n".join(f"{k}: {v}" for k, v in shared.items())
    # every declared reading points at a counted row that lists it
    ids = card.ids()
    for rid, r in ids.items():
        if not r.counted and r.reason.startswith("counted once, as "):
            primary = ids[r.reason.split("counted once, as ", 1)[1].split(";", 1)[0]]
            assert primary.counted and primary.source_key == r.source_key
            assert any(x.item == r.item and x.computed == r.computed for x in primary.readings), rid


def test_the_source_key_test_can_fail(card):
    """Without the merge of readings, Table 4.2's two record lengths share their keys."""
    unmerged = Scorecard({n: ComparisonTable(t.title, tuple(replace(r, counted=True, readings=()) for r in t), t.note)
                          for n, t in card.groups.items() if n.startswith("table4.2")})
    shared = unmerged.shared_keys()
    assert len(shared) == 60 and all(len(v) == 2 for v in shared.values())


def test_the_totals_count_each_printed_number_once(card):
    """The rows the issue found counted twice are one counted row each, their readings listed."""
    ids = card.ids()
    for i in range(60):
        assert not ids[f"table4.2-monte-carlo-N250#{i}"].counted
        assert len(ids[f"table4.2-monte-carlo#{i}"].readings) >= 1
    for i in range(5):
        assert not ids[f"table4.3-monte-carlo#{i}"].counted
    for i in range(10):
        assert not ids[f"errata-table3.1-si-units#{i}"].counted
    assert not ids["eq5.31-safe-feedforward#0"].counted and ids["eq4.35#4"].places == ("Eq 4.35 / ENGINE", "Eq 5.31")
    assert all(not r.counted for r in card.groups["eq3.5-firing-delay"])    # a different quantity


def _draws(row, sign, n, rng):
    """Re-scorings of ``row`` by its own rule when the truth is 20 % (power_deviation) off the
    printed value, drawn as the rule's own noise model: the deviation 'd' that the row would see."""
    delta = sign * row.power_deviation
    if row.kind == "campaign":
        p = float(row.printed)
        if row.statistic == "sd":
            s1 = p * np.sqrt(rng.chisquare(row.n_printed - 1, n) / (row.n_printed - 1))
            s2 = (p + delta) * np.sqrt(rng.chisquare(row.n_computed - 1, n) / (row.n_computed - 1))
            return [replace(row, printed=a, computed=b, printed_sd=a, computed_sd=b).rule_status
                    for a, b in zip(s1, s2)]
        m1 = p + rng.normal(0, row.printed_sd / np.sqrt(row.n_printed), n)
        m2 = p + delta + rng.normal(0, row.computed_sd / np.sqrt(row.n_computed), n)
        return [replace(row, printed=a, computed=b).rule_status for a, b in zip(m1, m2)]
    if row.printed_range is not None:
        lo, hi = (float(v) for v in row.printed_range)
        edge = hi if sign > 0 else lo
        return [replace(row, computed=edge + sign * POWER_DEVIATION * abs(edge)).rule_status]
    base = float(row.printed) + delta
    if row.computed_se:
        return [replace(row, computed=x).rule_status for x in base + rng.normal(0, row.computed_se, n)]
    return [replace(row, computed=base, fixed_status=None).rule_status if row.fixed_status is None
            else ("reproduced" if abs(delta) <= max(row.abs_tolerance, row.consistent_bound or 0) else "not")]


def test_the_power_rule_holds_for_every_row(card):
    """No row is reproduced or consistent whose test could not fail: re-scored by its own rule with
    the truth 20 % off the printed value (both sides), it would pass in at most about 20 % of draws
    (a simulation independent of :attr:`Comparison.pass_probability`)."""
    rng = np.random.default_rng(0)
    n = 300
    bad, checked = [], 0
    for rid, row in card.ids().items():
        for r in (row,) + row.readings:
            if r.status not in ("reproduced", "consistent") or r.power_deviation is None:
                continue
            checked += 1
            rate = max(np.mean([s in ("reproduced", "consistent") for s in _draws(r, sign, n, rng)])
                       for sign in (-1, 1))
            if rate > POWER_PASS_MAX + 0.1:
                bad.append(f"{rid}: {r.item}: {r.status}, passes {rate:.0%} of 20 %-off draws")
    assert checked > 50
    assert not bad, "\n".join(bad)
    # and the other way: every inconclusive row is one the rule flags
    for rid, row in card.ids().items():
        if row.own_status == "inconclusive":
            assert row.inconclusive, rid


def test_cache_round_trip(card, tmp_path, monkeypatch):
    monkeypatch.setenv("TUKEN_CACHE_DIR", str(tmp_path))
    from tuken import scorecard as sc
    path = sc.cache_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(card.to_json()))
    again = collect_cached()
    assert again.counts() == card.counts() and again.totals() == card.totals()
    assert path.name == f"scorecard-{sc.source_hash()}.json"


# ----------------------------------------------------------------------------- the per-table cache
def test_a_table_is_computed_once_and_read_back_equal(tmp_path, monkeypatch):
    """tuken.reproduce._rules.cached_table: the first call computes and stores, later calls (in
    any process of the same package version) read the stored table back, equal row for row."""
    from tuken import memo
    from tuken.reproduce import ch3_system_modelling as ch3
    from tuken.reproduce._rules import cached_table
    monkeypatch.setenv("TUKEN_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("TUKEN_NO_CACHE", raising=False)
    calls = []

    def compute():
        calls.append(1)
        return ch3.TABLES["table3.1-derived"].__wrapped__()

    first = cached_table("table3.1-derived", compute)
    again = cached_table("table3.1-derived", compute)
    assert len(calls) == 1 and again == first and again.counts() == first.counts()
    assert again.rows[0].printed.text == first.rows[0].printed.text   # the printed digits kept
    stored = tmp_path / f"tables-{memo.source_hash()}" / "table3.1-derived.json"
    assert stored.is_file()
    # the registered function goes through the same cache
    assert ch3.TABLES["table3.1-derived"]() == first and len(calls) == 1
    with memo.refreshing():                      # a refresh computes again
        cached_table("table3.1-derived", compute)
    assert len(calls) == 2
    stored.write_text("{not json")               # an unreadable entry is computed again
    assert cached_table("table3.1-derived", compute) == first and len(calls) == 3
    monkeypatch.setenv("TUKEN_NO_CACHE", "1")    # switched off: computed every time, nothing written
    stored.unlink()
    cached_table("table3.1-derived", compute)
    assert len(calls) == 4 and not stored.exists()


def test_the_cache_key_changes_with_any_package_file(tmp_path, monkeypatch):
    from tuken import memo
    (tmp_path / "data").mkdir()
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "data" / "t.csv").write_text("1,2\n")
    monkeypatch.setattr(memo, "_ROOT", tmp_path)
    before = memo.source_hash()
    (tmp_path / "__pycache__").mkdir()
    (tmp_path / "__pycache__" / "a.cpython-311.pyc").write_bytes(b"\0")
    assert memo.source_hash() == before          # bytecode is not part of the key
    (tmp_path / "data" / "t.csv").write_text("1,3\n")
    assert memo.source_hash() != before          # a data file is
    monkeypatch.setenv("TUKEN_CACHE_DIR", str(tmp_path / "c"))
    assert memo.cache_dir() == tmp_path / "c"
    monkeypatch.delenv("TUKEN_CACHE_DIR")
    assert memo.cache_dir() == tmp_path.parent / "_build" / ".tuken_cache"


def test_every_group_is_on_one_scorecard_page():
    """The book's row pages (tuken.scorecard.PAGES) show every group once, and each page exists."""
    from tuken.scorecard import PAGES, Scorecard
    card = Scorecard.cached()
    where = {name: [p for p in PAGES if name in card.page(p).groups] for name in card.groups}
    assert all(len(pages) == 1 for pages in where.values()), {n: p for n, p in where.items() if len(p) != 1}
    root = Path(__file__).resolve().parents[1]
    assert all((root / "notebooks" / f"{p}.ipynb").exists() for p in PAGES)
    with pytest.raises(KeyError, match="no scorecard page"):
        card.page("scorecard_ch9")
