"""The Monte Carlo runs of tuken.ident.identify on CONTSID's demonstration systems (slow).

The set-ups, records and true values are those of ``test_ident_identify.py`` (its docstring
describes them); ``benchmarks/ident_toolkit_mc.py`` prints the same runs as tables.
"""
import numpy as np
import pytest
from test_ident_identify import RG_THETA, STEP_TRUE, _rg_monte_carlo, _step_demo


@pytest.mark.slow
def test_rao_garnier_snr10_100_seeds_unbiased():
    est, se, conv = _rg_monte_carlo(range(100))
    mean, sd = est.mean(0), est.std(0, ddof=1)
    assert np.all(np.abs(mean - RG_THETA) < 3 * sd / np.sqrt(100)), (mean, sd)
    # the reported covariance matches the Monte Carlo spread (within 25 %)
    assert np.all(np.abs(np.median(se, 0) / sd - 1) < 0.25)
    assert conv.mean() >= 0.95


@pytest.mark.slow
def test_contsid_step_demo_50_seeds_unbiased():
    est = _step_demo(range(50))
    mean, sd = est.mean(0), est.std(0, ddof=1)
    assert np.all(np.abs(mean - STEP_TRUE) < 3 * sd / np.sqrt(50)), (mean, sd)
