"""Shared pytest set-up: a non-interactive matplotlib backend, figure clean-up, BLAS threads.

The backend is chosen here, in the test process only: exporting ``MPLBACKEND=Agg`` would leak
into the notebook kernels and remove their figures.
"""
from __future__ import annotations

import os
import sys

if os.environ.get("PYTEST_XDIST_WORKER"):
    # parallel workers on a small machine: one BLAS thread each (as the notebook kernels of
    # tests/nbcache.py), or their spinning threads compete for the cores; numpy reads this when it
    # is first imported, which is below
    assert "numpy" not in sys.modules, "numpy was imported before tests/conftest.py"
    for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

# property tests draw the same examples on every run and machine (a CI run must not depend on
# which examples a random exploration happened to try)
settings.register_profile("tuken", derandomize=True, database=None)
settings.load_profile("tuken")


@pytest.fixture(autouse=True)
def _close_figures():
    """Close every figure a test opened, so figures do not pile up across the session."""
    yield
    plt.close("all")


#: test modules whose results depend on floating-point detail (least squares on ill-conditioned
#: regressors, pole placement, the reproductions' statuses): .ci/run runs them a second time under
#: another BLAS configuration (``pytest -m numerics``)
NUMERICS_MODULES = ("test_poly", "test_ident_", "test_design_", "test_reproduce_", "test_scorecard",
                    "test_errata", "test_plant_calibration", "test_epa", "test_scheduling_feedforward")




#: tests that take more than about 5 s on a quiet 2-core machine (module, test-name prefix). They
#: are marked ``slow`` here rather than by decorator so that one list says which they are; the
#: default run (and CI) still runs them, ``pytest -m "not slow"`` leaves them out.
SLOW_TESTS = (
    ("test_book_coverage", "test_scorecard_scores_every_table"),
    ("test_widgets_ch4_parameter_estimation", "test_noise_collapses"),
    ("test_widgets_ch6_2_adaptive_comparison", ""),
    ("test_reproduce_ch6_1_self_tuning", "test_feedforward_maps"),
    ("test_reproduce_ch6_1_self_tuning", "test_band_records"),
    ("test_reproduce_ch3_system_modelling", "test_delay_contributions"),
    ("test_run_cell", "test_regenerated_caches_are_current"),
    ("test_run_cell", "test_each_strategy_on_the_simulated_cell"),
    ("test_run_cell", "test_results_cache_is_current"),
    ("test_cli_identify", ""),
    ("test_cli_cycle", ""),
    ("test_hardware_cell", "test_prefilter_and_turbo_variants"),
    ("test_hardware_cell", "test_small_command_policies"),
    ("test_ident_experiments", "test_pmf_least_squares_is_biased"),
    ("test_widgets_ch5_controller_design", "test_tau_slider"),
)


def _mark(items):
    for item in items:
        mod = getattr(item, "module", None)          # notebook cells (nbval) have no module
        name = mod.__name__.rsplit(".", 1)[-1] if mod else ""
        if name.startswith(NUMERICS_MODULES):
            item.add_marker(pytest.mark.numerics)
        if any(name == mod and item.name.startswith(prefix) for mod, prefix in SLOW_TESTS):
            item.add_marker(pytest.mark.slow)


def pytest_collection_modifyitems(config, items):
    _mark(items)


@pytest.fixture(scope="session")
def _prepared_one_shot():
    """The robust one-shot strategy prepared once (step tests, identification, design) on the
    emulated cell of the fault tests (seed 1, 0.3-s echo timeout)."""
    from tuken.hardware import emulated_test_cell
    from tuken.strategies import make_strategy
    strat = make_strategy("one-shot", config="robust")
    with emulated_test_cell(seed=1, timeout=0.3) as cell:
        cell.startup()
        strat.prepare(cell)
    assert strat.design is not None
    strat.prepared = True      # (OneShot.prepare does not set it: its line sits after a return)
    return strat


@pytest.fixture
def prepared_one_shot(_prepared_one_shot):
    """A fresh copy of :func:`_prepared_one_shot` for a fault test whose fault comes after the
    preparation: the run goes from start-up straight into the cycle (``run_cycle`` uses a
    prepared strategy as it is)."""
    import copy
    return copy.deepcopy(_prepared_one_shot)
