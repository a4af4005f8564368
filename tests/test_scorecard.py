"""The scorecard: comparison statuses, rendering, and that every registered group runs."""
import math

import pytest

from tuken.scorecard import Comparison, ComparisonTable, Scorecard


def test_status_rules():
    assert Comparison("x", "a", 1.00, 1.004, 0.005).status == "reproduced"
    assert Comparison("x", "a", 1.00, 1.02, 0.005).status == "partly"
    assert Comparison("x", "a", 1.00, 1.2, 0.005).status == "not reproduced"
    assert Comparison("x", "a", 2.0, 2.1, 0.1, relative=True).status == "reproduced"
    assert Comparison("x", "a", 2.0, None, 0.1).status == "not reproduced"
    assert Comparison("x", "a", 2.0, math.nan, 0.1).status == "not reproduced"
    assert Comparison("x", "a", 2.0, 2.0, 0.1, fixed_status="partly").status == "partly"
    with pytest.raises(ValueError):
        Comparison("x", "a", 1, 1, fixed_status="maybe")


def test_table_rendering_and_counts():
    t = ComparisonTable("T", [Comparison("Eq 1", "k", 1.0, 1.0, 0.1, unit="s"),
                              Comparison("Eq 2", "m", 1.0, 3.0, 0.1, reason="typo")])
    assert t.counts() == {"reproduced": 1, "partly": 0, "not reproduced": 1}
    md = t.to_markdown()
    assert "| Eq 2 | m | 1 | 3 | 2 | 0.1 | not reproduced | typo |" in md
    assert "<table" in t._repr_html_()


@pytest.fixture(scope="module")
def card():
    return Scorecard.collect()


def test_every_registered_group_has_rows(card):
    assert card.groups
    for name, table in card.groups.items():
        assert len(table) > 0, name
        for row in table:
            assert row.printed is not None or row.fixed_status is not None, (name, row.item)


def test_scorecard_totals_match_groups(card):
    tot = card.counts()
    assert sum(tot.values()) == sum(len(t) for t in card.groups.values())
    assert "**all**" in card.to_markdown()
    assert all(r.status != "reproduced" for r in card.not_reproduced())
