"""Scorecard of Chapter 4: every Comparison of tuken.reproduce.ch4_parameter_estimation has the status recorded here.

If a change in ``tuken.ident`` (filters, estimators, the Monte Carlo set-up) moves a reproduced
number across its tolerance, the corresponding assertion fails.  Statuses follow
``book/findings/findings_ident.md`` (2, 3, 5, 10-12) and the rules in ``tuken/reproduce/ch4_parameter_estimation.py``.
"""
import numpy as np
import pytest
from status_helpers import assert_statuses  # noqa: E402

from tuken.reproduce import ch4_parameter_estimation as ch4
from tuken.scorecard import ComparisonTable

R, P, N = "reproduced", "consistent", "not reproduced"
B, I = "by construction", "inconclusive"

EXPECTED = {
    'ch4-filter-constants': {
        'bf1 (1/(s+1)^1)': R,
        'af1 (1/(s+1)^1)': {N, R},
        'bs1 (1/(s+1)^2)': {N, R},
        'bs2 (1/(s+1)^2)': {N, R},
        'as1 (1/(s+1)^2)': {N, R},
        'as2 (1/(s+1)^2)': N,
        'bt1 (1/(s+1)^3)': N,
        'bt2 (1/(s+1)^3)': N,
        'bt3 (1/(s+1)^3)': N,
        'at1 (1/(s+1)^3)': {N, R},
        'at2 (1/(s+1)^3)': {N, R},
        'at3 (1/(s+1)^3)': {N, R},
        'bfo1 (1/(s+1)^4)': N,
        'bfo2 (1/(s+1)^4)': N,
        'bfo3 (1/(s+1)^4)': N,
        'bfo4 (1/(s+1)^4)': N,
        'afo1 (1/(s+1)^4)': {N, R},
        'afo2 (1/(s+1)^4)': {P, N},
        'afo3 (1/(s+1)^4)': {N, R},
        'afo4 (1/(s+1)^4)': {N, R},
    },
    'eq4.20-from-eq4.19': {
        'B(z): coefficient of z (x1e-4)': R,
        'B(z): coefficient of z^0 (x1e-4)': R,
        'A(z): coefficient of z': R,
        'A(z): coefficient of z^0': R,
    },
    'table4.2-monte-carlo': {
        'CMI NSR 0% a_1': R,
        'CMI NSR 0% a_2': R,
        'CMI NSR 0% b_1': {P, N},
        'CMI NSR 0% b_2': N,
        'CMI NSR 0% SSE': R,
        'CMI NSR 5% a_1': R,
        'CMI NSR 5% a_2': R,
        'CMI NSR 5% b_1': I,
        'CMI NSR 5% b_2': I,
        'CMI NSR 5% SSE': N,
        'CMI NSR 15% a_1': R,
        'CMI NSR 15% a_2': R,
        'CMI NSR 15% b_1': I,
        'CMI NSR 15% b_2': I,
        'CMI NSR 15% SSE': N,
        'CMI NSR 30% a_1': R,
        'CMI NSR 30% a_2': R,
        'CMI NSR 30% b_1': I,
        'CMI NSR 30% b_2': I,
        'CMI NSR 30% SSE': N,
        'CMI NSR 50% a_1': R,
        'CMI NSR 50% a_2': R,
        'CMI NSR 50% b_1': I,
        'CMI NSR 50% b_2': I,
        'CMI NSR 50% SSE': N,
        'CMI NSR 80% a_1': R,
        'CMI NSR 80% a_2': R,
        'CMI NSR 80% b_1': I,
        'CMI NSR 80% b_2': I,
        'CMI NSR 80% SSE': N,
        'DMI NSR 0% a_1': R,
        'DMI NSR 0% a_2': R,
        'DMI NSR 0% b_1': R,
        'DMI NSR 0% b_2': R,
        'DMI NSR 0% SSE': R,
        'DMI NSR 5% a_1': I,
        'DMI NSR 5% a_2': I,
        'DMI NSR 5% b_1': I,
        'DMI NSR 5% b_2': I,
        'DMI NSR 5% SSE': N,
        'DMI NSR 15% a_1': I,
        'DMI NSR 15% a_2': I,
        'DMI NSR 15% b_1': I,
        'DMI NSR 15% b_2': I,
        'DMI NSR 15% SSE': I,
        'DMI NSR 30% a_1': I,
        'DMI NSR 30% a_2': I,
        'DMI NSR 30% b_1': I,
        'DMI NSR 30% b_2': I,
        'DMI NSR 30% SSE': I,
        'DMI NSR 50% a_1': I,
        'DMI NSR 50% a_2': I,
        'DMI NSR 50% b_1': I,
        'DMI NSR 50% b_2': I,
        'DMI NSR 50% SSE': I,
        'DMI NSR 80% a_1': I,
        'DMI NSR 80% a_2': I,
        'DMI NSR 80% b_1': I,
        'DMI NSR 80% b_2': I,
        'DMI NSR 80% SSE': I,
    },
    'table4.3-monte-carlo': {
        'NSR 0% a_1': R,
        'NSR 0% a_2': R,
        'NSR 0% b_1': {P, N},
        'NSR 0% b_2': N,
        'NSR 0% SSE': R,
        'NSR 10% tau 0.2 s a_1': {P, N},
        'NSR 10% tau 0.2 s a_2': {P, N},
        'NSR 10% tau 0.2 s b_1': N,
        'NSR 10% tau 0.2 s b_2': N,
        'NSR 10% tau 0.2 s SSE': N,
        'NSR 30% tau 0.2 s a_1': N,
        'NSR 30% tau 0.2 s a_2': N,
        'NSR 30% tau 0.2 s b_1': N,
        'NSR 30% tau 0.2 s b_2': N,
        'NSR 30% tau 0.2 s SSE': N,
        'NSR 50% tau 0.2 s a_1': N,
        'NSR 50% tau 0.2 s a_2': N,
        'NSR 50% tau 0.2 s b_1': N,
        'NSR 50% tau 0.2 s b_2': N,
        'NSR 50% tau 0.2 s SSE': N,
        'NSR 10% tau 1.0 s a_1': N,
        'NSR 10% tau 1.0 s a_2': N,
        'NSR 10% tau 1.0 s b_1': N,
        'NSR 10% tau 1.0 s b_2': N,
        'NSR 10% tau 1.0 s SSE': N,
        'NSR 30% tau 1.0 s a_1': N,
        'NSR 30% tau 1.0 s a_2': N,
        'NSR 30% tau 1.0 s b_1': N,
        'NSR 30% tau 1.0 s b_2': N,
        'NSR 30% tau 1.0 s SSE': {N, R},
        'NSR 50% tau 1.0 s a_1': N,
        'NSR 50% tau 1.0 s a_2': N,
        'NSR 50% tau 1.0 s b_1': N,
        'NSR 50% tau 1.0 s b_2': N,
        'NSR 50% tau 1.0 s SSE': N,
        'NSR 10% tau 5.0 s a_1': N,
        'NSR 10% tau 5.0 s a_2': N,
        'NSR 10% tau 5.0 s b_1': N,
        'NSR 10% tau 5.0 s b_2': N,
        'NSR 10% tau 5.0 s SSE': N,
        'NSR 30% tau 5.0 s a_1': N,
        'NSR 30% tau 5.0 s a_2': N,
        'NSR 30% tau 5.0 s b_1': N,
        'NSR 30% tau 5.0 s b_2': N,
        'NSR 30% tau 5.0 s SSE': N,
        'NSR 50% tau 5.0 s a_1': N,
        'NSR 50% tau 5.0 s a_2': N,
        'NSR 50% tau 5.0 s b_1': N,
        'NSR 50% tau 5.0 s b_2': N,
        'NSR 50% tau 5.0 s SSE': N,
    },
    'eq4.35': {
        'A(z) at 0.2 s: coefficient of z (listing a1)': P,
        'A(z) at 0.2 s: coefficient of z^0 (listing a2)': P,
        'throttle part B(z): b1 (listing b1)': N,
        'throttle part B(z): b2 (listing b2)': N,
        'speed part: cb1 numerator': P,
        'speed part: cb2 numerator': P,
        'a1, MISO PMF + U-D RLS, FOH output': B,
        'a2, MISO PMF + U-D RLS, FOH output': B,
        'b1 (throttle), MISO PMF + U-D RLS, FOH output': B,
        'c1 (speed), MISO PMF + U-D RLS, FOH output': B,
        'a1, MISO PMF + U-D RLS, ZOH output': N,
        'a2, MISO PMF + U-D RLS, ZOH output': N,
        'b1 (throttle), MISO PMF + U-D RLS, ZOH output': N,
        'c1 (speed), MISO PMF + U-D RLS, ZOH output': N,
    },
    'table6.1-model1': {
        'model 1 delay T_f (from case 5, pmf-1991)': B,
        'model 1 a_1 (from case 5, pmf-1991)': P,
        'model 1 b_1 (from case 5, pmf-1991)': P,
        'model 1 SSE (from case 5, pmf-1991)': P,
    },
}


#: Table 4.2 under the second reading of N (250 samples)
EXPECTED['table4.2-monte-carlo-N250'] = {
    'CMI NSR 0% a_1': R,
    'CMI NSR 0% a_2': R,
    'CMI NSR 0% b_1': N,
    'CMI NSR 0% b_2': N,
    'CMI NSR 0% SSE': R,
    'CMI NSR 5% a_1': R,
    'CMI NSR 5% a_2': R,
    'CMI NSR 5% b_1': I,
    'CMI NSR 5% b_2': I,
    'CMI NSR 5% SSE': N,
    'CMI NSR 15% a_1': R,
    'CMI NSR 15% a_2': R,
    'CMI NSR 15% b_1': I,
    'CMI NSR 15% b_2': I,
    'CMI NSR 15% SSE': N,
    'CMI NSR 30% a_1': R,
    'CMI NSR 30% a_2': R,
    'CMI NSR 30% b_1': I,
    'CMI NSR 30% b_2': I,
    'CMI NSR 30% SSE': N,
    'CMI NSR 50% a_1': R,
    'CMI NSR 50% a_2': R,
    'CMI NSR 50% b_1': I,
    'CMI NSR 50% b_2': I,
    'CMI NSR 50% SSE': N,
    'CMI NSR 80% a_1': R,
    'CMI NSR 80% a_2': R,
    'CMI NSR 80% b_1': I,
    'CMI NSR 80% b_2': I,
    'CMI NSR 80% SSE': N,
    'DMI NSR 0% a_1': R,
    'DMI NSR 0% a_2': R,
    'DMI NSR 0% b_1': R,
    'DMI NSR 0% b_2': R,
    'DMI NSR 0% SSE': R,
    'DMI NSR 5% a_1': I,
    'DMI NSR 5% a_2': I,
    'DMI NSR 5% b_1': I,
    'DMI NSR 5% b_2': I,
    'DMI NSR 5% SSE': N,
    'DMI NSR 15% a_1': I,
    'DMI NSR 15% a_2': I,
    'DMI NSR 15% b_1': I,
    'DMI NSR 15% b_2': I,
    'DMI NSR 15% SSE': I,
    'DMI NSR 30% a_1': I,
    'DMI NSR 30% a_2': I,
    'DMI NSR 30% b_1': I,
    'DMI NSR 30% b_2': I,
    'DMI NSR 30% SSE': I,
    'DMI NSR 50% a_1': I,
    'DMI NSR 50% a_2': I,
    'DMI NSR 50% b_1': I,
    'DMI NSR 50% b_2': I,
    'DMI NSR 50% SSE': I,
    'DMI NSR 80% a_1': I,
    'DMI NSR 80% a_2': I,
    'DMI NSR 80% b_1': I,
    'DMI NSR 80% b_2': I,
    'DMI NSR 80% SSE': I,
}


@pytest.fixture(scope="module")
def tables():
    return {name: fn() for name, fn in ch4.TABLES.items()}


def test_every_group_is_registered(tables):
    assert set(tables) == set(EXPECTED)
    for t in tables.values():
        assert isinstance(t, ComparisonTable) and len(t) > 0


@pytest.mark.parametrize("name", list(EXPECTED))
def test_statuses(tables, name):
    assert_statuses(tables[name], EXPECTED[name])


def test_filter_constants_to_1e_6(tables):
    for r in tables["ch4-filter-constants"]:
        assert abs(r.relative_deviation) < 1e-6, r.item


def test_table_4_2_shape_of_the_claims(tables):
    rows = {r.item: r for r in tables["table4.2-monte-carlo"]}
    # noise-free PMF row equals Eq 4.20 (FOH output filters), ELS collapses at 5 % NSR
    assert rows["CMI NSR 0% a_1"].computed == pytest.approx(1.9404, abs=1e-4)
    assert rows["DMI NSR 5% a_1"].computed < 0.6
    # PMF b1 falls with the noise level (not "immune"): 80 % is below 75 % of the truth
    assert rows["CMI NSR 80% b_1"].computed < 0.75 * 0.6861


def test_table_4_2_both_readings_of_n(tables):
    """Table 4.2 leaves N unstated: the listing's 500 samples and the text's 250 (Section 4.4.1) are both
    scored, each row stating its record length, filter and reading."""
    first, second = tables["table4.2-monte-carlo"], tables["table4.2-monte-carlo-N250"]
    assert (ch4.MC_SAMPLES, ch4.MC_SAMPLES_TEXT) == (500, 250)
    assert [r.item for r in first] == [r.item for r in second] and len(second) == 60
    for table, n in ((first, 500), (second, 250)):
        assert f"N = {n}:" in table.title
        for r in table:
            assert r.kind == "monte-carlo" and f"N = {n}," in r.reason and "N read as" in r.reason
            assert ("FOH output filters" in r.reason) == r.item.startswith("CMI")
    a, b = ({r.item: r for r in t} for t in (first, second))
    # the shorter record hides less of the PMF bias: b1 at 80 % NSR is nearer the truth (0.6861e-3) at N = 250
    assert abs(b["CMI NSR 80% b_1"].computed - 0.6861) < 0.7 * abs(a["CMI NSR 80% b_1"].computed - 0.6861)
    # the noise-free rows do not depend on N
    for item in ("CMI NSR 0% a_1", "DMI NSR 0% b_1"):
        assert b[item].computed == pytest.approx(a[item].computed, abs=1e-4)


def test_both_readings_are_on_the_scorecard():
    from tuken.reproduce import MODULES
    assert ch4.__name__ in MODULES
    assert {"table4.2-monte-carlo", "table4.2-monte-carlo-N250"} <= set(getattr(ch4, "SCORECARD", ch4.TABLES))


def test_pmf_bias_grows_with_record_length_srivc_does_not():
    from tuken.ident import monte_carlo
    short = monte_carlo([30], 500, (0, 1), methods=("pmf", "srivc"))
    long_ = monte_carlo([30], 2000, (0, 1), methods=("pmf", "srivc"))
    assert long_.mean["pmf"][0, 2] < 0.6 * short.mean["pmf"][0, 2]
    assert abs(long_.mean["srivc"][0, 2] / 0.6861e-3 - 1) < 0.15


def test_side_by_side_tables_render():
    s2 = ch4.side_by_side_4_2()
    s3 = ch4.side_by_side_4_3()
    assert len(s2.printed) == 12 and set(s2.computed) == {"pmf-zoh", "pmf", "els", "srivc"}
    assert len(s3.printed) == 9 and "<table" in s3._repr_html_()
    assert "printed" in s2.to_text()


def test_fig_4_9_record_and_reidentification():
    rec = ch4.fig_4_9_record()
    assert rec.torque.shape == rec.t.shape and np.all(rec.torque == rec.torque_clean)
    th = ch4.reidentify_eq_4_35(rec)
    np.testing.assert_allclose(th, [3.76, 4.34, 5.55, 4.15], rtol=1e-3)
    with pytest.raises(ValueError, match="noise_std"):
        ch4.fig_4_9_record(noise_std=-1)


def test_eq_4_35_consistent_rows_are_reachable_jointly():
    """The four 'consistent' rows of eq4.35 (ENGINE's a1, a2, cb1, cb2) come from one computation (the ZOH of
    Eq 4.35's speed part at 5 Hz): one set of inputs inside Eq 4.35's printed rounding gives all four to half a
    unit of the listing's digits together; the throttle numerator (b1, b2) stays out of reach."""
    from scipy.optimize import minimize

    from tuken import reference
    from tuken.ident import zoh
    c = reference.claim
    names = ("listing.safe_a1", "listing.safe_a2", "listing.safe_cb1_numerator", "listing.safe_cb2_numerator")
    target = np.array([c(n) for n in names])
    half = np.array([reference.half_unit(c(n)) for n in names])

    def sampled(x):
        a1, a2, k = 3.76 + 0.005 * x[0], 4.34 + 0.005 * x[1], 4.15 + 0.005 * x[2]
        nz, dz, _ = zoh(np.array([k]), np.array([1.0, a1, a2]), 0.2)
        return np.array([dz[1], dz[2], nz[-2], nz[-1]])

    def excess(x):
        r = np.abs(sampled(np.clip(x, -1, 1)) - target) / half
        return float(np.sum(np.maximum(r - 1, 0) ** 2))

    assert excess(np.zeros(3)) > 1.0                      # the printed Eq 4.35 itself misses them
    best = min((minimize(excess, np.array(x0), method="Nelder-Mead",
                         options=dict(xatol=1e-6, fatol=1e-14, maxiter=4000)) for x0 in ([0, 0, 0], [0.5, -0.5, -0.5])),
               key=lambda r: r.fun)
    x = np.clip(best.x, -1, 1)
    assert np.all(np.abs(sampled(x) - target) <= half * (1 + 1e-6))
    rows = {r.item: r for r in ch4.eq_4_35_table()}
    assert [rows[i].status for i in rows if i.startswith(("A(z)", "speed part"))] == ["consistent"] * 4
    assert all(rows[i].status == "not reproduced" for i in rows if i.startswith("throttle part"))


# ----------------------------------------------------------------------------- Monte Carlo size
def test_a_second_seed_set_changes_no_settled_status(tables):
    """Every Monte Carlo group scored again with a second, disjoint seed set (cached like the
    tables): no status changes outside the rows that are borderline (within two Monte Carlo
    standard errors of a status boundary) under either set."""
    assert len(ch4.MC_SEEDS) >= 100 and not set(ch4.MC_SEEDS) & set(ch4.MC_SEEDS_SECOND)
    assert len(ch4.MC_SEEDS_SECOND) == len(ch4.MC_SEEDS)
    second = ch4.second_seed_set_tables()
    assert set(second) == set(ch4.MC_GROUPS)
    changed, borderline, total = [], 0, 0
    for name, t2 in second.items():
        t1 = tables[name]
        assert [r.item for r in t1] == [r.item for r in t2]
        for a, b in zip(t1, t2):
            total += 1
            assert a.n_computed == len(ch4.MC_SEEDS) and b.n_computed == len(ch4.MC_SEEDS_SECOND)
            if a.borderline or b.borderline:
                borderline += 1
                continue
            if a.status != b.status:
                changed.append(f"{name} {a.item}: {a.status} -> {b.status}")
    assert not changed, "\n".join(changed)
    assert borderline < total / 4          # the size settles most rows: few are borderline
