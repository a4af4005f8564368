"""Structure selection and residual validation of tuken.ident.identify on benchmark-like records.

Records (as the independent benchmark of the toolkit): PRBS input (+-1, clock 4 samples),
1000 samples at h = 0.05 s, white Gaussian noise at 15 dB (SNR = 10 log10(var y0 / var e)),
delay drawn from 0-1 s on a grid of h/50; the noise-free output is simulated with scipy on a
grid 50 times finer than h (``scipy.signal.cont2discrete`` + ``lfilter``), independently of the
toolkit's own simulator.  Plants: 2/(s+1), (1.5s+3)/(s^2+1.2s+4), (2s+4)/((s+1)(s^2+2s+4)),
(s^2+2s+4)/((s+0.8)(s+2)(s^2+s+6.25)).

Sizes (seeded, ``slow``): known delay, 10 seeds per plant, each plant's true structure picked
in at least 9 of 10 (if a rate were 60 %, a plant passes with probability 0.05); delay searched
over 0-1.2 s, 3 seeds per plant, all picked.  ``benchmarks/ident_toolkit_mc.py structure``
runs 30 seeds per plant and mode and prints the table of every criterion.
"""
import warnings

import numpy as np
import pytest
import scipy.signal

from tuken.ident import IdentificationWarning, identify, simulate

H = 0.05
PLANTS = {(1, 0): ([2.0], [1.0, 1.0]),
          (2, 1): ([1.5, 3.0], [1.0, 1.2, 4.0]),
          (3, 1): ([2.0, 4.0], list(np.polymul([1, 1], [1, 2, 4]))),
          (4, 2): ([1.0, 2.0, 4.0], list(np.polymul(np.polymul([1, 0.8], [1, 2]), [1, 1, 6.25])))}
FINE = 50


def benchmark_record(structure, seed, snr_db=15.0, n=1000, clock=4, delay=None, noise=None):
    """(u, y, true delay) of a benchmark-like record (module docstring); ``delay=None``: drawn
    from 0-1 s; ``noise``: None (white) or an AR(1) pole, e.g. 0.9 (coloured)."""
    rng = np.random.default_rng(seed)
    num, den = PLANTS[structure]
    u = np.repeat(rng.choice([-1.0, 1.0], n // clock + 1), clock)[:n]
    td = float(rng.integers(0, 20 * FINE + 1)) * H / FINE if delay is None else float(delay)
    bz, az, _ = scipy.signal.cont2discrete((num, den), H / FINE, method="zoh")
    d = int(round(td / (H / FINE)))
    uf = np.r_[np.zeros(d), np.repeat(u, FINE)][: n * FINE]
    y0 = scipy.signal.lfilter(np.ravel(bz), az, uf)[::FINE]
    e = rng.normal(0.0, 1.0, n)
    if noise is not None:
        e = scipy.signal.lfilter([1.0], [1.0, -noise], e)
    e *= np.std(y0) / np.std(e) / np.sqrt(10 ** (snr_db / 10))
    return u, y0 + e, td


def test_benchmark_record_matches_the_toolkit_simulator():
    u, y, td = benchmark_record((3, 1), 0, snr_db=300.0)
    num, den = PLANTS[(3, 1)]
    # the fine-grid recursion keeps about 7 digits (poles within 1e-3 of z = 1)
    np.testing.assert_allclose(y, simulate(num, den, H, u, td), atol=1e-6 * np.max(np.abs(y)))


def _picks(structures, seeds, delay_search):
    out = {}
    for nm in structures:
        got = []
        for s in seeds:
            u, y, td = benchmark_record(nm, 1000 + s)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", IdentificationWarning)
                r = identify(u, y, H, structure="search", max_order=4,
                             delay_s="search" if delay_search else td, max_delay_s=1.2)
            got.append(r.structure)
        out[nm] = got
    return out


@pytest.mark.slow
def test_default_criterion_finds_the_structure_known_delay_10_seeds():
    picks = _picks(list(PLANTS), range(10), False)
    for nm, got in picks.items():
        assert sum(g == nm for g in got) >= 9, (nm, got)


@pytest.mark.slow
def test_default_criterion_finds_the_structure_searched_delay_3_seeds():
    picks = _picks(list(PLANTS), range(3), True)
    for nm, got in picks.items():
        assert all(g == nm for g in got), (nm, got)


def test_criteria_on_one_fourth_order_record():
    u, y, td = benchmark_record((4, 2), 1001)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentificationWarning)
        res = {c: identify(u, y, H, structure="search", max_order=4, delay_s=td, criterion=c) for c in ("bic", "yic")}
    assert res["bic"].structure == (4, 2) and res["bic"].criterion == "bic"
    assert res["yic"].structure[0] < 4                   # YIC alone refuses the true model
    cands = {c.structure: c for c in res["bic"].candidates}
    assert min(cands.values(), key=lambda c: c.bic).structure == (4, 2)
    c = cands[(4, 2)]
    N, p = y.size, c.theta.size
    assert c.bic == pytest.approx(N * np.log(c.sse / N) + p * np.log(N))
    assert c.aicc == pytest.approx(c.aic + 2 * p * (p + 1) / (N - p - 1))


# ----------------------------------------------------------------------------------- validation
def test_white_noise_fit_passes_and_says_so():
    u, y, td = benchmark_record((2, 1), 3)
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)
        r = identify(u, y, H, structure=(2, 1), delay_s=td)
    v = r.validation
    assert v.passed and v.white and v.independent and r.converged
    assert "validation passed" in repr(r) and "passes its residual tests" in r.summary()
    assert v.as_dict()["passed"] is True


def test_wrong_structure_is_flagged_in_repr_summary_and_warning():
    u, y, td = benchmark_record((4, 2), 2)
    with pytest.warns(IdentificationWarning, match="correlated with the input"):
        r = identify(u, y, H, structure=(1, 0), delay_s=td)
    assert r.converged and not r.validation.passed and not r.validation.independent
    assert "VALIDATION FAILED" in repr(r) and "FAILS" in r.summary()


def test_delay_at_the_end_of_its_grid_is_flagged():
    u, y, _ = benchmark_record((1, 0), 4, delay=0.9)
    with pytest.warns(IdentificationWarning, match="end of the searched grid"):
        r = identify(u, y, H, structure=(1, 0), delay_s="search", max_delay_s=0.4)
    assert r.validation.delay_at_grid_end and not r.validation.passed


def test_coloured_noise_alone_is_reported_and_names_the_noise_model():
    u, y, td = benchmark_record((2, 1), 5, snr_db=10.0, noise=0.9)
    with pytest.warns(IdentificationWarning, match="noise model"):
        r = identify(u, y, H, structure=(2, 1), delay_s=td)
    v = r.validation
    assert not v.white and v.independent and not v.passed and r.converged
    assert any("coloured" in n and "rivcbj" in n for n in v.notes)


AR_SILENT = dict(snr_db=0.0, noise=0.9, delay=0.35)


@pytest.mark.slow
def test_ar1_0db_delay_search_failure_raises_the_warning_8_seeds():
    """The benchmark's silent failure (AR(1) 0.9 noise at 0 dB, delay searched): the delay and
    b0 come out wrong while SRIVC converges; every one of 8 seeds must raise the warning (its
    standard errors are several times too small), those whose delay is off by more than h/2 or
    whose gain by more than 20 % included."""
    num, den = PLANTS[(2, 1)]
    bad, warned = 0, 0
    for s in range(8):
        u, y, td = benchmark_record((2, 1), 50 + s, **AR_SILENT)
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always", IdentificationWarning)
            r = identify(u, y, H, structure=(2, 1), delay_s="search", max_delay_s=1.2)
        flagged = any(issubclass(x.category, IdentificationWarning) for x in w)
        off = abs(r.delay_s - td) > H / 2 or abs(r.tf.dcgain() / (num[-1] / den[-1]) - 1) > 0.2
        bad += off
        warned += flagged and off
        assert flagged == (not r.validation.passed)
        assert flagged and r.converged
    assert bad >= 1 and warned == bad, (bad, warned)


def test_reproduction_path_reports_validation_without_warning():
    """The listing's estimator on a cell-like step record (coloured noise by design): the tests
    are reported on the result, no IdentificationWarning is raised."""
    from tuken.ident import identify_step, step_record
    rng = np.random.default_rng(7)
    y = step_record([6.0], [1.0, 3.8, 4.5], 0.4) + scipy.signal.lfilter([1.0], [1.0, -0.9], rng.normal(0, 1.0, 500))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = identify_step(y, 100.0, method="pmf-1991")
        v = res.validation
    assert v is not None and not v.white and v.lags == 20
    assert set(v.as_dict()) >= {"white", "independent", "passed", "notes"}
