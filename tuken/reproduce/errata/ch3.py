"""Evidence of the errata of Chapter 3 (system modelling): one function per erratum, registered with
:func:`~tuken.reproduce.errata.catalogue.evidence_for`."""
from __future__ import annotations

import math

import numpy as np

from ... import reference as ref
from ...comparison import Comparison, ComparisonTable
from ._helpers import _hu
from .catalogue import Evidence, evidence_for

__all__ = ['evidence_table_3_1', 'evidence_eq_3_5', 'evidence_eq_3_1_3_4_signs', 'evidence_ff_gain_trend']


@evidence_for("E3.1", table="errata-table3.1-si-units")
def evidence_table_3_1() -> ComparisonTable:
    """Table 3.1: the SI column recomputed from the English units (exact conversion factors)."""
    factor = {("in", "mm"): 25.4, ("in^3", "cm^3"): 16.387064, ("ft-lb", "N-m"): 1.3558179483,
              ("BHP", "kW"): 0.745699872, ("lb", "kg"): 0.45359237, ("in/s", "cm/s"): 2.54, ("in", "cm"): 2.54}
    rows = []
    for d in ref.load("3.1").as_dicts():
        if d["value_si"] is None:
            continue
        conv = d["value"] * factor[d["unit"], d["unit_si"]]
        f = factor[d["unit"], d["unit_si"]]
        # reproduced: within half a unit of the printed SI digit (stricter than the earlier
        # max(half unit, 0.15 % of the conversion), which let the 2.4-cm^3 displacement miss pass).
        # consistent: the reach hu(English) * f + hu(SI), the largest gap between the two columns
        # when both are honest roundings of one true value: |x - V_e| <= hu_e and |f x - V_si| <=
        # hu_si give |f V_e - V_si| <= f hu_e + hu_si.  It is the right band because the column that
        # was rounded first is not known: the engine's metric 106.5 mm bore and 4525 cm^3 were
        # rounded to 4.19 in and 276 in^3, the actuator's 3 in, 15 in/s and 125 lb look like the
        # originals.  The reach is wide where the English value has few digits (3 in: 1.275 cm), but
        # every row of that kind converts exactly (deviation 0), so no status rests on it; the test
        # pins every row's status (tests/test_errata.py::test_chapter_3).
        rows.append(Comparison("Table 3.1", f"{d['item']} ({d['group']}): {d['value']} {d['unit']} in {d['unit_si']}",
                               d["value_si"], conv, _hu(d["value_si"]), reach=_hu(d["value"]) * f + _hu(d["value_si"]),
                               unit=d["unit_si"], reason="exact conversion; consistent: within the rounding of both "
                                                         "printed values"))
    return ComparisonTable("Table 3.1: SI values vs the converted English values", tuple(rows))


@evidence_for("E3.3")
def evidence_eq_3_5() -> Evidence:
    """Eq 3.5 (firing delay 45/N s for a four-stroke four-cylinder engine) vs the identified delays."""
    from ...plant import firing_delay_s
    t8, t9 = ref.load("6.8"), ref.load("6.9")
    speeds = [0.5 * (d["speed_low"] + d["speed_high"]) for d in t8.as_dicts()]
    eq35 = [firing_delay_s(n) for n in speeds]
    d8 = [d["T_f"] for d in t8.as_dicts()]
    d9 = [d["T_d"] for d in t9.as_dicts()]
    vals = (("band centre speeds [rpm]", tuple(speeds)), ("Eq 3.5 delay [s]", tuple(eq35)),
            ("printed Table 6.8 throttle delay [s]", tuple(d8)), ("printed Table 6.9 speed delay [s]", tuple(d9)),
            ("ratio identified / Eq 3.5 (min)", min(min(d8), min(d9)) / max(eq35)))
    holds = bool(np.all(np.diff(eq35) < 0) and min(min(d8), min(d9)) > 5 * max(eq35) and d8[-1] > d8[0])
    return Evidence("Eq 3.5 vs Tables 6.8-6.9", vals,
                    "Eq 3.5 falls with speed and is 10x smaller than the identified delays, which rise with "
                    "speed; the identified delay is not the firing delay.", holds)


@evidence_for("E3.2")
def evidence_eq_3_1_3_4_signs() -> Evidence:
    """Eqs 3.1-3.4 as printed: static fuel q = K_m x with x from the printed force balance."""
    from ...plant import load_calibrated
    p = load_calibrated()
    w = np.array([1000.0, 1500.0, 2000.0]) * 2 * math.pi / 60 * p.gov_gear
    xa = 0.0
    # printed: K x = m r0 w^2 - K_l x_a - A K_t w + F_0 (lam -> 0), q = K_m x
    x = (p.gov_m_kg * p.gov_r0_m * w ** 2 - p.gov_kl_n_in * xa - p.gov_area_m2 * p.gov_kt_pa_s * w + p.gov_f0_n) / p.gov_k_n_m
    q_printed = p.gov_km_mm3_m * x
    q_model = p.gov_km_mm3_m * (p.gov_x_max_m - x)
    vals = (("engine speed [rpm]", (1000, 1500, 2000)), ("valve travel x [mm]", tuple(1e3 * x)),
            ("fuel, printed q = K_m x", tuple(q_printed)), ("fuel, q = K_m (x_max - x)", tuple(q_model)))
    holds = bool(np.all(np.diff(q_printed) > 0) and np.all(np.diff(q_model) < 0))
    return Evidence("Eqs 3.1-3.4 with the calibrated governor constants", vals,
                    "with the printed signs fuel rises with speed (positive feedback); reading x as travel "
                    "toward shut-off restores governing action.", holds)


@evidence_for("E3.4")
def evidence_ff_gain_trend() -> Evidence:
    """Tables 6.10/6.11 against the governor of Eqs 3.1-3.4: the speed/throttle gain ratio over the bands.

    In the static balance of Eqs 3.1-3.3 (valve travel ``x`` toward shut-off, finding E3.2),
    ``K_eff x = m r w^2 - K_l x_a - A K_t w + F_0`` with ``K_eff = K - m lam w^2``, the speed and
    throttle sensitivities of ``x`` share the factor ``1/K_eff`` and the torque per unit of
    fuel, so their ratio is ``(2 m r0 w - A K_t + 2 m lam w x) / K_l``: with the printed constants
    all positive it grows at least in proportion to the speed ``w``.  That ratio is what the
    feedforward compensator has to supply per rpm (counts/rpm, Sec 5.5).
    """
    t10, t11 = ref.load("6.10").as_dicts(), ref.load("6.11").as_dicts()
    centres = [0.5 * (d["speed_low"] + d["speed_high"]) for d in t10]
    ratio = [s_["K"] / t_["K"] for t_, s_ in zip(t10, t11)]
    from ...run import load_campaign_results
    from ...strategies.scheduling import dc_gain
    # the physical cell under the robust configuration, as the scored Chapter 6 tables
    designs = load_campaign_results("gain-scheduling_robust")["runs"][0]["strategy_info"]["designs"]
    cell = [abs(dc_gain(d["feedforward"]["num"], d["feedforward"]["den"])) for d in designs]
    printed_growth = ratio[-1] / ratio[0]
    bound = centres[-1] / centres[0]
    vals = (("band centre speeds [rpm]", tuple(centres)),
            ("printed Table 6.11 K / Table 6.10 K", tuple(ratio)),
            ("printed growth, last band / first", printed_growth),
            ("Eqs 3.1-3.4 lower bound (speed ratio)", bound),
            ("simulated cell, seed 0: feedforward DC gain [counts/rpm]", tuple(cell)),
            ("simulated cell growth", cell[-1] / cell[0]))
    holds = bool(printed_growth < bound and ratio[1] < ratio[0] * centres[1] / centres[0]
                 and cell[-1] / cell[0] >= 0.95 * bound)
    return Evidence("Tables 6.10-6.11 vs the governor of Eqs 3.1-3.4", vals,
                    "the printed band gains need a speed/throttle gain ratio that grows 1.30x from 1300 to 2100 rpm "
                    "(and not at all over the first three bands); a governor of Eqs 3.1-3.4 with constant positive "
                    "parameters makes it grow at least 1.62x, as the simulated cell built on it does. Parameters "
                    "that vary with speed, or the dynamometer controller (Sec 6.2), are outside this bound.", holds)
