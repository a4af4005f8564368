"""Status snapshots of the scorecard groups that no chapter test pins (Section 5.1, Table 5.1, the
coverage rows, Sections 6.3-6.6 and Appendix B, the errata tables), and a check that every group
of :func:`tuken.reproduce.all_tables` is pinned by some test.

Before the notebooks were stored without outputs, nbval compared these statuses as part of the
stored outputs; now this file does, row by row.  A row known to flip between machines is flagged
in ``tuken/reproduce/_rules.py`` (``BORDERLINE``) and listed as a set of two statuses; no row here
is.  When a change moves a row across its bound, re-read the page that discusses it and update both.
"""
import importlib

import pytest
from status_helpers import assert_statuses

from tuken.reproduce import MODULES, _rules

R, P, N = "reproduced", "consistent", "not reproduced"
B, I = "by construction", "inconclusive"

EXPECTED = {
    # tuken.reproduce.ch5_1_epa_cycle
    'sec5.1-cycle': {
        ('Section 5.1', 'number of observations n'): B,
        ('Section 5.1', 'reference work'): R,
    },
    'table5.1-se-limits': {
        ('Table 5.1', 'torque SE limit = 13 % of map maximum torque'): R,
        ('Table 5.1', 'power SE limit = 8 % of maximum power'): N,
    },
    # tuken.reproduce.coverage
    'table4.1-identities': {
        ('Table 4.1', 'M_k of the derivative of order 0: relative residual'): B,
        ('Table 4.1', 'M_k of the derivative of order 1: relative residual'): B,
        ('Table 4.1', 'M_k of the derivative of order 2: relative residual'): B,
        ('Table 4.1', 'M_k of the derivative of order 3: relative residual'): B,
        ('Table 4.1', 'M_k of the derivative of order 4: relative residual'): B,
    },
    'eq6.1-6.10-plants': {
        ('Eq 6.1', 'zero of B(z)'): R,
        ('Eq 6.10', 'largest pole modulus (stable plant)'): B,
    },
    'eq6.2-6.6-6.11-desired': {
        ('Eq 6.2', 'static gain Bm(1)/Am(1) (cancelling, Eq 6.1 plant)'): B,
        ('Eq 6.6', 'static gain Bm(1)/Am(1) (non-cancelling, Eq 6.1 plant)'): B,
        ('Eq 6.11', 'static gain Bm(1)/Am(1) (Eq 6.10 plant (used non-cancelling, see errata))'): B,
    },
    # tuken.reproduce.ch6_2_adaptive_comparison
    'table6.12-adaptive': {
        ('Section 6.3', 'valid tests of 10 (adaptive regulator)'): I,
        ('Table 6.12', 'speed SE mean'): N,
        ('Table 6.12', 'torque SE mean'): N,
        ('Table 6.12', 'bhp SE mean'): N,
        ('Table 6.12', 'speed m mean'): N,
        ('Table 6.12', 'torque m mean'): N,
        ('Table 6.12', 'bhp m mean'): N,
        ('Table 6.12', 'speed r2 mean'): N,
        ('Table 6.12', 'torque r2 mean'): N,
        ('Table 6.12', 'bhp r2 mean'): N,
        ('Table 6.12', 'speed b mean'): N,
        ('Table 6.12', 'torque b mean'): N,
        ('Table 6.12', 'bhp b mean'): N,
    },
    'table6.13-fixed': {
        ('Section 6.5', 'fraction of valid tests (non-adaptive controller)'): B,
        ('Table 6.13', 'speed SE mean'): N,
        ('Table 6.13', 'torque SE mean'): N,
        ('Table 6.13', 'bhp SE mean'): N,
        ('Table 6.13', 'speed m mean'): N,
        ('Table 6.13', 'torque m mean'): R,
        ('Table 6.13', 'bhp m mean'): N,
        ('Table 6.13', 'speed r2 mean'): N,
        ('Table 6.13', 'torque r2 mean'): R,
        ('Table 6.13', 'bhp r2 mean'): N,
        ('Table 6.13', 'speed b mean'): N,
        ('Table 6.13', 'torque b mean'): N,
        ('Table 6.13', 'bhp b mean'): N,
    },
    'sec6.4-6.5-ttests': {
        ('Section 6.4.1', 'gain-scheduling vs one-shot: speed SE significant at 10 %'): R,
        ('Section 6.4.1', 'gain-scheduling vs one-shot: speed m significant at 10 %'): R,
        ('Section 6.4.1', 'gain-scheduling vs one-shot: speed r2 significant at 10 %'): R,
        ('Section 6.4.1', 'gain-scheduling vs one-shot: speed b significant at 10 %'): R,
        ('Section 6.4.1', 'gain-scheduling vs one-shot: torque SE significant at 10 %'): N,
        ('Section 6.4.1', 'gain-scheduling vs one-shot: torque m significant at 10 %'): R,
        ('Section 6.4.1', 'gain-scheduling vs one-shot: torque r2 significant at 10 %'): R,
        ('Section 6.4.1', 'gain-scheduling vs one-shot: torque b significant at 10 %'): N,
        ('Section 6.4.1', 'gain-scheduling vs one-shot: bhp SE significant at 10 %'): N,
        ('Section 6.4.1', 'gain-scheduling vs one-shot: bhp m significant at 10 %'): R,
        ('Section 6.4.1', 'gain-scheduling vs one-shot: bhp r2 significant at 10 %'): R,
        ('Section 6.4.1', 'gain-scheduling vs one-shot: bhp b significant at 10 %'): N,
        ('Section 6.5', 'gain-scheduling vs fixed: speed SE significant at 10 %'): R,
        ('Section 6.5', 'gain-scheduling vs fixed: speed m significant at 10 %'): N,
        ('Section 6.5', 'gain-scheduling vs fixed: speed r2 significant at 10 %'): R,
        ('Section 6.5', 'gain-scheduling vs fixed: speed b significant at 10 %'): N,
        ('Section 6.5', 'gain-scheduling vs fixed: torque SE significant at 10 %'): R,
        ('Section 6.5', 'gain-scheduling vs fixed: torque m significant at 10 %'): R,
        ('Section 6.5', 'gain-scheduling vs fixed: torque r2 significant at 10 %'): R,
        ('Section 6.5', 'gain-scheduling vs fixed: torque b significant at 10 %'): N,
        ('Section 6.5', 'gain-scheduling vs fixed: bhp SE significant at 10 %'): N,
        ('Section 6.5', 'gain-scheduling vs fixed: bhp m significant at 10 %'): N,
        ('Section 6.5', 'gain-scheduling vs fixed: bhp r2 significant at 10 %'): R,
        ('Section 6.5', 'gain-scheduling vs fixed: bhp b significant at 10 %'): R,
        ('Section 6.4.2', 'items where the adaptive regulator is significantly closer to ideal than gain scheduling'): N,
    },
    'sec6.6-prefilter': {
        ('Section 6.6', 'fixed controller, 6.5 rad/s prefilter: fraction of runs unstable'): N,
        ('Section 6.6', 'fixed controller, 6.5 rad/s prefilter: fraction of valid tests'): N,
        ('Section 6.6', 'one-shot self-tuner, 6.5 rad/s prefilter: fraction of valid tests'): N,
    },
    'tableB.1-B.2-models': {
        ('Table B.1', 'throttle-torque delay: mean over the tests'): I,
        ('Table B.1', 'throttle-torque a1: mean over the tests'): N,
        ('Table B.1', 'throttle-torque a2: mean over the tests'): N,
        ('Table B.1', 'throttle-torque static gain: mean over the tests'): N,
        ('Table B.1', 'throttle-torque damping ratio: mean over the tests'): N,
        ('Table B.1', 'throttle-torque natural frequency: mean over the tests'): N,
        ('Table B.2', 'speed-torque delay: mean over the tests'): N,
        ('Table B.2', 'speed-torque a1: mean over the tests'): I,
        ('Table B.2', 'speed-torque a2: mean over the tests'): N,
        ('Table B.2', 'speed-torque static gain: mean over the tests'): I,
        ('Table B.2', 'speed-torque damping ratio: mean over the tests'): N,
        ('Table B.2', 'speed-torque natural frequency: mean over the tests'): N,
    },
    'tableB.3-B.6-items': {
        ('Table B.3', 'one-shot torque m: mean'): N,
        ('Table B.3', 'one-shot torque m: sd over the tests'): I,
        ('Table B.3', 'gain-scheduling torque m: mean'): N,
        ('Table B.3', 'gain-scheduling torque m: sd over the tests'): I,
        ('Table B.3', 'adaptive torque m: mean'): N,
        ('Table B.3', 'adaptive torque m: sd over the tests'): I,
        ('Table B.3', 'one-shot bhp m: mean'): N,
        ('Table B.3', 'one-shot bhp m: sd over the tests'): I,
        ('Table B.3', 'gain-scheduling bhp m: mean'): N,
        ('Table B.3', 'gain-scheduling bhp m: sd over the tests'): I,
        ('Table B.3', 'adaptive bhp m: mean'): N,
        ('Table B.3', 'adaptive bhp m: sd over the tests'): N,
        ('Table B.4', 'one-shot torque SE: mean'): N,
        ('Table B.4', 'one-shot torque SE: sd over the tests'): I,
        ('Table B.4', 'gain-scheduling torque SE: mean'): N,
        ('Table B.4', 'gain-scheduling torque SE: sd over the tests'): I,
        ('Table B.4', 'adaptive torque SE: mean'): N,
        ('Table B.4', 'adaptive torque SE: sd over the tests'): I,
        ('Table B.4', 'one-shot bhp SE: mean'): N,
        ('Table B.4', 'one-shot bhp SE: sd over the tests'): I,
        ('Table B.4', 'gain-scheduling bhp SE: mean'): N,
        ('Table B.4', 'gain-scheduling bhp SE: sd over the tests'): I,
        ('Table B.4', 'adaptive bhp SE: mean'): N,
        ('Table B.4', 'adaptive bhp SE: sd over the tests'): I,
        ('Table B.5', 'one-shot torque r2: mean'): N,
        ('Table B.5', 'one-shot torque r2: sd over the tests'): I,
        ('Table B.5', 'gain-scheduling torque r2: mean'): N,
        ('Table B.5', 'gain-scheduling torque r2: sd over the tests'): I,
        ('Table B.5', 'adaptive torque r2: mean'): N,
        ('Table B.5', 'adaptive torque r2: sd over the tests'): I,
        ('Table B.5', 'one-shot bhp r2: mean'): N,
        ('Table B.5', 'one-shot bhp r2: sd over the tests'): I,
        ('Table B.5', 'gain-scheduling bhp r2: mean'): N,
        ('Table B.5', 'gain-scheduling bhp r2: sd over the tests'): I,
        ('Table B.5', 'adaptive bhp r2: mean'): N,
        ('Table B.5', 'adaptive bhp r2: sd over the tests'): I,
        ('Table B.6', 'one-shot torque b: mean'): N,
        ('Table B.6', 'one-shot torque b: sd over the tests'): I,
        ('Table B.6', 'gain-scheduling torque b: mean'): N,
        ('Table B.6', 'gain-scheduling torque b: sd over the tests'): I,
        ('Table B.6', 'adaptive torque b: mean'): N,
        ('Table B.6', 'adaptive torque b: sd over the tests'): I,
        ('Table B.6', 'one-shot bhp b: mean'): N,
        ('Table B.6', 'one-shot bhp b: sd over the tests'): I,
        ('Table B.6', 'gain-scheduling bhp b: mean'): N,
        ('Table B.6', 'gain-scheduling bhp b: sd over the tests'): I,
        ('Table B.6', 'adaptive bhp b: mean'): N,
        ('Table B.6', 'adaptive bhp b: sd over the tests'): I,
    },
    # tuken.reproduce.errata
    'errata-table3.1-si-units': {
        ('Table 3.1', 'bore (engine): 4.19 in in mm'): P,
        ('Table 3.1', 'stroke (engine): 5.0 in in mm'): R,
        ('Table 3.1', 'total_displacement (engine): 276.0 in^3 in cm^3'): N,
        ('Table 3.1', 'maximum_torque (engine): 230 ft-lb in N-m'): N,
        ('Table 3.1', 'maximum_power (engine): 78 BHP in kW'): R,
        ('Table 3.1', 'maximum_absorbed_power (dynamometer): 150 BHP in kW'): P,
        ('Table 3.1', 'maximum_delivered_power (dynamometer): 120 BHP in kW'): R,
        ('Table 3.1', 'maximum_thrust (actuator): 125 lb in kg'): N,
        ('Table 3.1', 'maximum_linear_velocity (actuator): 15 in/s in cm/s'): R,
        ('Table 3.1', 'stroke (actuator): 3 in in cm'): R,
    },
    'errata-table6.2-6.4-roots': {
        ('Table 6.2', 'case 1 pole -1.29'): R,
        ('Table 6.2', 'case 2 pole -1.93+0.98j real part'): R,
        ('Table 6.2', 'case 2 pole -1.93+0.98j imaginary part'): R,
        ('Table 6.2', 'case 3 pole -1.84+1.03j real part'): R,
        ('Table 6.2', 'case 3 pole -1.84+1.03j imaginary part'): R,
        ('Table 6.2', 'case 3 zero -99.00'): R,
        ('Table 6.2', 'case 4 pole -16.00'): N,
        ('Table 6.2', 'case 4 pole -2.07+1.01j real part'): R,
        ('Table 6.2', 'case 4 pole -2.07+1.01j imaginary part'): R,
        ('Table 6.2', 'case 5 pole -1.03'): R,
        ('Table 6.2', 'case 5 pole -1.59+1.56j real part'): N,
        ('Table 6.2', 'case 5 pole -1.59+1.56j imaginary part'): N,
        ('Table 6.2', 'case 5 zero -1.47'): N,
        ('Table 6.2', 'case 6 pole -1.86'): R,
        ('Table 6.2', 'case 6 pole -1.95+2.42j real part'): R,
        ('Table 6.2', 'case 6 pole -1.95+2.42j imaginary part'): R,
        ('Table 6.2', 'case 6 zero -2.41+4.25j real part'): R,
        ('Table 6.2', 'case 6 zero -2.41+4.25j imaginary part'): N,
        ('Table 6.4', 'case 1 pole -2.51'): R,
        ('Table 6.4', 'case 2 pole -1.77+2.03j real part'): R,
        ('Table 6.4', 'case 2 pole -1.77+2.03j imaginary part'): R,
        ('Table 6.4', 'case 3 pole -1.79+2.04j real part'): R,
        ('Table 6.4', 'case 3 pole -1.79+2.04j imaginary part'): R,
        ('Table 6.4', 'case 3 zero -63.10'): R,
        ('Table 6.4', 'case 4 pole -9.98'): N,
        ('Table 6.4', 'case 4 pole -1.71+2.16j real part'): R,
        ('Table 6.4', 'case 4 pole -1.71+2.16j imaginary part'): R,
        ('Table 6.4', 'case 5 pole -0.48'): R,
        ('Table 6.4', 'case 5 pole -1.50+2.11j real part'): R,
        ('Table 6.4', 'case 5 pole -1.50+2.11j imaginary part'): R,
        ('Table 6.4', 'case 5 zero -0.54'): R,
        ('Table 6.4', 'case 6 pole -1.13'): R,
        ('Table 6.4', 'case 6 pole -1.44+2.16j real part'): R,
        ('Table 6.4', 'case 6 pole -1.44+2.16j imaginary part'): R,
        ('Table 6.4', 'case 6 zero -1.29'): N,
        ('Table 6.4', 'case 6 zero -19.05'): R,
    },
    'errata-table6.10-6.11-derived': {
        ('Table 6.10', '1200-1400 rpm: K'): R,
        ('Table 6.10', '1200-1400 rpm: xi'): P,
        ('Table 6.10', '1200-1400 rpm: omega_n'): R,
        ('Table 6.10', '1400-1600 rpm: K'): P,
        ('Table 6.10', '1400-1600 rpm: xi'): R,
        ('Table 6.10', '1400-1600 rpm: omega_n'): P,
        ('Table 6.10', '1600-1800 rpm: K'): N,
        ('Table 6.10', '1600-1800 rpm: xi'): R,
        ('Table 6.10', '1600-1800 rpm: omega_n'): N,
        ('Table 6.10', '1800-2000 rpm: K'): R,
        ('Table 6.10', '1800-2000 rpm: xi'): P,
        ('Table 6.10', '1800-2000 rpm: omega_n'): P,
        ('Table 6.10', '2000-2200 rpm: K'): R,
        ('Table 6.10', '2000-2200 rpm: xi'): P,
        ('Table 6.10', '2000-2200 rpm: omega_n'): R,
        ('Table 6.11', '1200-1400 rpm: K'): R,
        ('Table 6.11', '1200-1400 rpm: xi'): R,
        ('Table 6.11', '1200-1400 rpm: omega_n'): R,
        ('Table 6.11', '1400-1600 rpm: K'): N,
        ('Table 6.11', '1400-1600 rpm: xi'): P,
        ('Table 6.11', '1400-1600 rpm: omega_n'): P,
        ('Table 6.11', '1600-1800 rpm: K'): N,
        ('Table 6.11', '1600-1800 rpm: xi'): R,
        ('Table 6.11', '1600-1800 rpm: omega_n'): R,
        ('Table 6.11', '1800-2000 rpm: K'): R,
        ('Table 6.11', '1800-2000 rpm: xi'): R,
        ('Table 6.11', '1800-2000 rpm: omega_n'): P,
        ('Table 6.11', '2000-2200 rpm: K'): R,
        ('Table 6.11', '2000-2200 rpm: xi'): R,
        ('Table 6.11', '2000-2200 rpm: omega_n'): N,
    },
    'errata-table6.5-6.7-6.12-means': {
        ('Table 6.5', 'mean torque m vs Table B.3'): N,
        ('Table 6.5', 'mean bhp m vs Table B.3'): N,
        ('Table 6.5', 'mean torque SE vs Table B.4'): N,
        ('Table 6.5', 'mean bhp SE vs Table B.4'): N,
        ('Table 6.5', 'mean torque r2 vs Table B.5'): N,
        ('Table 6.5', 'mean bhp r2 vs Table B.5'): N,
        ('Table 6.5', 'mean torque b vs Table B.6'): N,
        ('Table 6.5', 'mean bhp b vs Table B.6'): N,
        ('Table 6.7', 'mean torque m vs Table B.3'): N,
        ('Table 6.7', 'mean bhp m vs Table B.3'): N,
        ('Table 6.7', 'mean torque SE vs Table B.4'): N,
        ('Table 6.7', 'mean bhp SE vs Table B.4'): N,
        ('Table 6.7', 'mean torque r2 vs Table B.5'): N,
        ('Table 6.7', 'mean bhp r2 vs Table B.5'): N,
        ('Table 6.7', 'mean torque b vs Table B.6'): R,
        ('Table 6.7', 'mean bhp b vs Table B.6'): N,
        ('Table 6.12', 'mean torque m vs Table B.3'): R,
        ('Table 6.12', 'mean bhp m vs Table B.3'): R,
        ('Table 6.12', 'mean torque SE vs Table B.4'): N,
        ('Table 6.12', 'mean bhp SE vs Table B.4'): N,
        ('Table 6.12', 'mean torque r2 vs Table B.5'): N,
        ('Table 6.12', 'mean bhp r2 vs Table B.5'): N,
        ('Table 6.12', 'mean torque b vs Table B.6'): N,
        ('Table 6.12', 'mean bhp b vs Table B.6'): N,
    },
}

_MODULES = ("tuken.reproduce.ch5_1_epa_cycle", "tuken.reproduce.coverage",
            "tuken.reproduce.ch6_2_adaptive_comparison", "tuken.reproduce.errata")
#: the chapter tests that pin the other groups, each with its own ``EXPECTED``
_CHAPTER_TESTS = ("test_reproduce_ch3_system_modelling", "test_reproduce_ch4_parameter_estimation",
                  "test_reproduce_ch5_controller_design", "test_reproduce_ch6_1_self_tuning")


def _group_names(modname):
    mod = importlib.import_module(modname)
    return tuple(getattr(mod, "SCORECARD", tuple(mod.TABLES)))


@pytest.fixture(scope="module")
def tables():
    out = {}
    for modname in _MODULES:
        mod = importlib.import_module(modname)
        for name in _group_names(modname):
            out[name] = mod.TABLES[name]()
    return out


def test_every_scorecard_group_is_pinned():
    """Every group the scorecard collects has a status snapshot here or in its chapter's test."""
    pinned = set(EXPECTED)
    for test in _CHAPTER_TESTS:
        pinned |= set(importlib.import_module(test).EXPECTED)
    groups = {name for modname in MODULES for name in _group_names(modname)}
    assert groups - pinned == set(), sorted(groups - pinned)
    assert pinned - groups == set(), sorted(pinned - groups)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_statuses(tables, name):
    assert_statuses(tables[name], EXPECTED[name], key=lambda r: (r.source, r.item))
    for i, r in enumerate(tables[name]):
        # only the rows _rules.py flags may be tested as one of two
        if r.borderline and i not in _rules.BORDERLINE.get(name, {}):
            assert (name, r.item) == ("table5.1-se-limits", "torque SE limit = 13 % of map maximum torque")


def test_table_5_1_torque_limit_is_exact(tables):
    """13 % of the listing's 215 ft-lb map maximum is 27.95, exactly half a unit from the printed
    28.0: the status rule flags it as at its bound, but it is exact IEEE arithmetic on shipped
    data (no BLAS), the same on every machine, and 27.95 rounds to the printed 28.0 (half up and
    half even), so it is pinned as reproduced, not tested as one of two."""
    row = next(r for r in tables["table5.1-se-limits"] if r.item.startswith("torque SE limit"))
    from decimal import ROUND_HALF_EVEN, ROUND_HALF_UP, Decimal
    assert row.computed == 0.13 * 215 and row.printed == 28.0
    exact = Decimal("0.13") * 215                     # the binary float is 27.9499..., the number 27.95
    assert exact == Decimal("27.95")
    for mode in (ROUND_HALF_UP, ROUND_HALF_EVEN):
        assert exact.quantize(Decimal("0.1"), rounding=mode) == Decimal("28.0")
    assert row.status == R
