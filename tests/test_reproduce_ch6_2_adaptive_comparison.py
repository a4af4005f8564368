"""Sections 6.3-6.6 and Appendix B comparisons (tuken.reproduce.ch6_2_adaptive_comparison, tuken.plots.ch6_2_adaptive_comparison)."""
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest

from tuken import reference
from tuken.epa import pooled_t_test_samples
from tuken.reproduce import ch6_2_adaptive_comparison as m
from tuken.scorecard import ComparisonTable


@pytest.fixture(scope="module")
def tables():
    return {k: f() for k, f in m.TABLES.items()}


def test_every_group_is_a_comparison_table_with_known_counts(tables):
    assert set(m.SCORECARD) == set(m.TABLES)
    sizes = {"table6.12-adaptive": 13, "table6.13-fixed": 13, "sec6.4-6.5-ttests": 25, "sec6.6-prefilter": 3,
             "tableB.1-B.2-models": 12, "tableB.3-B.6-items": 48}
    for k, t in tables.items():
        assert isinstance(t, ComparisonTable)
        assert len(t) == sizes[k], k
        for row in t:
            too_few = row.computed is None and ("too few for the campaign rule" in row.reason
                                                or "fewer than two completed runs" in row.reason)
            assert row.printed is not None
            assert too_few or (row.computed is not None and math.isfinite(row.computed))


def test_table_6_12_values_come_from_the_cache_not_from_print(tables):
    t = tables["table6.12-adaptive"]
    count = t.rows[0]
    # 2 tests off: over ten tests a count 20 % away would pass as often (the power rule)
    assert count.printed == 6 and count.computed == 8 and count.status == "inconclusive"
    se = next(r for r in t if r.item == "torque SE mean")
    v = m.campaign_values(m.ADAPTIVE, "torque", "se")
    assert np.isnan(v).sum() == 10 - m.campaign_valid(m.ADAPTIVE)[1]   # the runs that stopped
    assert "without them: 10/10 valid" in count.reason      # the clean-serial-line campaign
    assert se.computed == pytest.approx(np.nanmean(v))
    assert "completed runs of 10" in se.reason


def test_adaptive_regulator_resets_most_updates():
    r = m.adaptive_resets()
    assert 0.85 < r["reset_fraction"] < 0.995
    assert r["updates"] > 10 * 30000
    # the held small commands (Section 5.6) pause estimation more often than a clean line: fewer
    # updates per run in the typical (median) run of the seeds (a clean-line run can pause for
    # other reasons, so the sums need not order)
    per_run = {name: np.median([x["strategy_info"]["n_updates"] for x in m._cache(name)["runs"]])
               for name in (m.ADAPTIVE, m.ADAPTIVE_NO_LOSS)}
    assert per_run[m.ADAPTIVE] < per_run[m.ADAPTIVE_NO_LOSS]


def test_ttests_recompute_eqs_6_21_6_22_on_samples():
    rows = m.ttest_rows()
    assert len(rows) == 36
    r = next(x for x in rows if x.comparison == "gain-scheduling vs one-shot" and x.variable == "torque"
             and x.statistic == "m")
    a = m.campaign_values("gain-scheduling", "torque", "m")
    b = m.campaign_values("one-shot", "torque", "m")
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size < 2 or b.size < 2:            # too few completed runs: no test, and the row says so
        assert not r.computable and not r.significant and math.isnan(r.t)
    else:
        tt = pooled_t_test_samples(a, b)
        assert r.t == pytest.approx(tt.t) and r.significant == tt.significant(0.10)
    assert r.printed_significant
    assert all(x.printed_significant is None for x in rows if x.comparison.startswith("adaptive"))


def test_ttest_scoring_is_exact_match(tables):
    for row in tables["sec6.4-6.5-ttests"]:
        assert row.status == ("reproduced" if row.printed == row.computed else "not reproduced")
    c = tables["sec6.4-6.5-ttests"].counts()
    assert c["reproduced"] + c["not reproduced"] == 25 and c.get("consistent", 0) == 0


def test_section_6_6_the_fixed_controller_goes_unstable(tables):
    """ENGINE's safe controller, designed for 1.45 rad/s, on the 6.5 rad/s cell: every run stops."""
    rows = {r.item: r for r in tables["sec6.6-prefilter"]}
    unstable = rows["fixed controller, 6.5 rad/s prefilter: fraction of runs unstable"]
    v, c, n = m.campaign_valid("fixed_prefilter6.5")
    assert unstable.printed == 1 and unstable.computed == (n - c) / n
    assert m.campaign_valid("fixed")[0] >= 9                   # valid at the design prefilter


def test_appendix_b_models_and_items():
    sim = m.simulated_models("throttle")
    assert [s["seed"] for s in sim] == list(range(10)) and all(1 <= s["model"] <= 6 for s in sim)
    assert all(0.0 < s["delay_s"] <= 0.6 for s in sim)          # the listing's delay grid
    pt = m.per_test_models("B.2")
    assert len(pt.printed) == 10 and len(pt.simulated) == 10 and "not scored" in pt.note
    items = m.per_test_items("B.4")
    assert items.printed[0][0] == pytest.approx(17.624)
    assert items.simulated[0][2] == pytest.approx(m.campaign_values(m.ADAPTIVE, "torque", "se")[0])
    col = np.array(reference.load("B.3").column("torque_fully_adaptive"), float)
    row = next(r for r in m.table_b_3_b_6() if r.item == "adaptive torque m: mean")
    assert row.printed == pytest.approx(col.mean()) and row.printed_sd == pytest.approx(col.std(ddof=1))
    assert row.kind == "campaign" and row.n_printed == len(col) and row.welch is not None


def test_bad_input_is_rejected():
    with pytest.raises(ValueError):
        m.per_test_models("B.3")
    with pytest.raises(ValueError):
        m.per_test_items("B.1")
    with pytest.raises(ValueError):
        m.simulated_models("brake")
    with pytest.raises(ValueError):
        m.campaign_values("adaptive", "torque", "slope")


def test_figures_draw():
    from tuken.plots import ch6_2_adaptive_comparison as ch6b
    fig = ch6b.fig_ttests(m.ttest_rows())
    assert len(fig.axes) == 3
    fig2 = ch6b.fig_appendix_b("B.5")
    assert len(fig2.axes) == 2
    fig3 = ch6b.fig_prefilter("throttle")
    lines = fig3.axes[0].get_lines()
    assert len(lines) == 4
    # Eq 6.23's static gain 55.3/47.25 at the end of the printed-model curve
    assert lines[3].get_ydata()[-1] == pytest.approx(55.3 / 47.25, rel=0.02)
    y = ch6b.step_response([1.0], [1.0, 1.0], np.linspace(0, 5, 101), 1.0)
    assert y[19] == 0 and y[-1] == pytest.approx(1 - math.exp(-4), rel=1e-3)
    with pytest.raises(ValueError):
        ch6b.fig_prefilter("brake")
    plt.close("all")
