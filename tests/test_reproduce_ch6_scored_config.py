"""Chapter 6 is scored on the listing's configuration on the physical cell (issue: the scorecard
scores the dissertation's controller, with the identified cell beside it).

* no Chapter 6 scorecard row reads a campaign of the robust configuration, or of the identified
  cell as the scored value: the campaigns every scored table loads are recorded;
* the identification tables use the listing's estimator;
* a campaign statistic says over how many runs it is taken, and one over fewer than ten
  completed runs is never reproduced.
"""
from __future__ import annotations

import re

import pytest

import tuken.run
from tuken.reproduce import ch6_1_runs, ch6_2_cells
from tuken.reproduce import ch6_1_self_tuning as ch61
from tuken.reproduce import ch6_2_adaptive_comparison as ch62

#: the scored groups that read cached campaigns (the others identify step tests)
CAMPAIGN_GROUPS = [(ch61, n) for n in ("table6.5-one-shot", "table6.6-one-shot-cancel", "table6.7-gain-scheduling",
                                       "sec6.1-6.2-valid-tests", "sec6.1-one-shot-designs")] + \
                  [(ch62, n) for n in ch62.TABLES]


@pytest.fixture
def loaded(monkeypatch):
    names = []
    real = tuken.run.load_campaign_results

    def record(name, directory=None):
        names.append(name)
        return real(name, directory)

    monkeypatch.setattr(tuken.run, "load_campaign_results", record)
    ch6_2_cells._cache.cache_clear()
    yield names
    ch6_2_cells._cache.cache_clear()


def test_the_scored_configuration_is_the_listing():
    assert ch6_1_runs.SCORED_CONFIG == "listing" and ch61.SCORED_CONFIG == "listing"
    assert ch6_1_runs.SCORED_CELL == "physical"
    assert ch6_1_runs.book_cache_name("one-shot") == "one-shot"
    assert ch6_1_runs.book_cache_name("one-shot", "identified", "robust") == "one-shot_robust_identified"


@pytest.mark.parametrize("mod,name", CAMPAIGN_GROUPS, ids=[n for _, n in CAMPAIGN_GROUPS])
def test_no_chapter_6_row_comes_from_the_robust_configuration(loaded, mod, name):
    tab = mod.TABLES[name].__wrapped__()
    assert tab.rows and loaded
    assert not [n for n in loaded if "robust" in n], loaded
    # the scored value is the physical cell's; the identified cell is read only to be shown beside it
    assert any(not n.endswith("_identified") for n in loaded)
    for row in tab.rows:
        if "identified cell" in row.reason:
            assert re.search(r"identified cell: \S+", row.reason)


def test_the_identification_tables_use_the_listing_estimator():
    t = ch6_1_runs.idle_test(0)
    assert t.ident_throttle.method == "pmf-1991" and t.ident_speed.method == "pmf-1991"
    cv = ch6_1_runs.convergence()
    assert cv.final == pytest.approx(cv.batch, rel=1e-9)      # the listing's rud ends at the identified model


@pytest.mark.parametrize("mod,name", CAMPAIGN_GROUPS, ids=[n for _, n in CAMPAIGN_GROUPS])
def test_a_campaign_row_says_its_runs_and_needs_ten_to_be_reproduced(mod, name):
    tab = mod.TABLES[name].__wrapped__()
    for row in tab.rows:
        if row.kind != "campaign" and "completed runs of" not in row.reason:
            continue
        m = re.search(r"over (\d+) completed runs of (\d+)", row.reason)
        assert m, (row.item, row.reason)
        if int(m.group(1)) < ch6_1_runs.MIN_COMPLETED:
            assert row.status != "reproduced", (row.item, row.reason)


def test_the_rule_caps_a_mean_over_too_few_runs():
    from dataclasses import replace

    from tuken.comparison import campaign_mean
    row = replace(campaign_mean("Table 6.5", "torque m: mean", 0.96, 0.0086, 0.961, 0.009, 5),
                  fixed_status="reproduced")
    assert row.status in ("reproduced", "inconclusive")
    capped = ch6_1_runs.campaign_row_rule(row, 5, 10)
    assert capped.status != "reproduced" and "over 5 completed runs of 10" in capped.reason
    kept = ch6_1_runs.campaign_row_rule(row, 10, 10)
    assert kept.status == row.status and "over 10 completed runs of 10" in kept.reason
    few = ch6_1_runs.too_few_runs("Table 6.5", "torque m: mean", 0.96, 0.95, 1, 10)
    assert few.status == "not reproduced" and "over 1 completed runs of 10" in few.reason
