"""Chapter 3 (system modelling) and the calibration of the simulated test cell.

Every *computed* number comes from ``tuken`` code: Table 3.1's derived items from its other
stated numbers and the listing's torque map (:data:`tuken.cycle.JOHN_DEERE_4276T`); Eq 3.5
from :func:`tuken.plant.firing_delay_s`; the listing's constants from the converter
calibrations of :mod:`tuken.plant.blocks` and from a simulation of the cell; the calibration
tables from identifying the *shipped* calibrated cell
(:class:`tuken.hardware.SimulatedTestCell`, ``tuken/data/cell_calibrated.json``) with the
dissertation's one-shot procedure (``step_tests`` = ``IDENT``, then
:func:`tuken.ident.identify_step` = ``parest``), seeded.  Every *printed* number comes from
:mod:`tuken.reference`, except the few listing constants of :data:`LISTING`, typed here with
their line numbers in the seed text because :mod:`tuken.reference` does not hold them yet.

Status rules (per table, stated in each table's note):

* Table 3.1, listing constants: tolerance half a unit of the printed last digit;
  ``consistent`` within the reach of the inputs' rounding (the ``recomputed`` rule of :data:`tuken.scorecard.RULES`).
* Eq 3.5 against the identified delays: always ``not reproduced`` -- Eq 3.5 is an order
  of magnitude too small and has the opposite trend (finding 2 of
  ``book/findings/findings_plant.md``); the rows show by how much.
* Calibration at idle (Tables 6.1/6.3 case 2): the computed value is the **median over
  ten seeded one-shot tests** (seeds 0-9) of the shipped cell; the tolerance is the
  distance from the printed Table 6.1/6.3 value to the farthest of the dissertation's own
  second-order identifications in Tables B.1/B.2 (the test-to-test spread of the real
  cell); ``consistent`` within twice that (the ``cell`` rule).
* Eqs 6.23-6.24 (6.5 rad/s prefilter): relative tolerance 15 %, ``consistent`` within 30 %.
* Speed-band trends (Tables 6.8-6.11): the least-squares slope over the five bands
  (per 1000 rpm) of the identified model-3 parameters; relative tolerance 50 % of the
  printed slope, ``consistent`` up to the cap (half the printed magnitude).

Findings referred to are those of ``book/findings/findings_plant.md`` (numbers 1-9).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import reference
from ..comparison import Comparison, ComparisonTable
from ..cycle import JOHN_DEERE_4276T

__all__ = ["TABLES", "LISTING", "SEEDS", "BAND_SEED", "PREFILTER_65_SEED", "OneShotTest", "one_shot",
           "campaign", "bands", "prefilter_65", "inertia_from_simulation", "delay_contributions", "table_3_1", "eq_3_5_delay",
           "listing_constants", "calibration_idle", "calibration_campaign", "calibration_prefilter_65",
           "calibration_bands", "calibration_fingerprint", "b_spread"]

#: listing constants not (yet) in :mod:`tuken.reference`, typed from the seed text
#: (value, line of /work/shared/seed/000_e9f129a275f5b287.txt, the Fortran text)
LISTING = {
    "inertia_coefficient": (0.2748081, 1876, "TORREF(J)=TORREF(J)-0.2748081*(SPREF(J+1)-SPREF(J-1))"),
    "counts_per_rpm": (1.808925, 2221, "isp=1.808925*1300.0"),
    "start_idle_count": (2168, 2103, "iint=2168"),
    "ident_torque_offset": (0.4046, 2233, "tor=48.43213*tor+0.4046"),
}

#: seeds of the ten one-shot tests of the calibration campaign
SEEDS = tuple(range(10))
#: first seed of the five speed-band tests (band i uses BAND_SEED + i), as ``calibrate.evaluate``
BAND_SEED = 10
#: seed of the 6.5 rad/s prefilter test, as ``calibrate.evaluate``
PREFILTER_65_SEED = 1

THROTTLE_STEP = 100
SPEED_STEP = 100
IDLE_RPM = 1200.0
BAND_CENTRES_RPM = (1300.0, 1500.0, 1700.0, 1900.0, 2100.0)

KW_PER_BHP = 0.745699872
NM_PER_FTLB = 1.3558179483314004
KG_PER_LB = 0.45359237


# ----------------------------------------------------------------------------- running the cell
@dataclass(frozen=True, eq=False)
class OneShotTest:
    """One ``IDENT`` run on the simulated cell and its ``parest`` identification.

    ``throttle``/``speed``: :class:`~tuken.hardware.StepTestRecord`;
    ``ident_throttle``/``ident_speed``: :class:`~tuken.ident.StepIdentification`.
    """

    seed: int
    prefilter_rad_s: float
    base_rpm: float
    throttle: object
    speed: object
    ident_throttle: object
    ident_speed: object


@lru_cache(maxsize=64)
def one_shot(seed: int = 0, prefilter_rad_s: float = 1.45, base_rpm: float = IDLE_RPM) -> OneShotTest:
    """Start the shipped calibrated cell, run ``step_tests`` and identify both records (cached).

    The throttle test runs at reference ``base_rpm + 100`` (``IDENT``'s 1300 rpm for the
    idle point), the speed test steps the reference down to ``base_rpm`` (finding 3).
    """
    from tuken.hardware import SimulatedTestCell
    from tuken.ident import identify_step
    with SimulatedTestCell(prefilter_rad_s=prefilter_rad_s, seed=seed) as cell:
        cell.startup()
        rt, rs = cell.step_tests(THROTTLE_STEP, SPEED_STEP, speed_rpm=base_rpm)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # scipy's bracket search on flat SSE curves
        it = identify_step(rt.y, THROTTLE_STEP, step_index=250, h=0.02)
        isp = identify_step(rs.y, SPEED_STEP, step_index=250, h=0.02)
    return OneShotTest(seed, prefilter_rad_s, base_rpm, rt, rs, it, isp)


def campaign(seeds=SEEDS) -> list[OneShotTest]:
    """The ten seeded one-shot tests at idle with the 1.45 rad/s prefilter."""
    return [one_shot(int(s)) for s in seeds]


def bands() -> list[OneShotTest]:
    """One test per gain-scheduling band (throttle test at the band centre), seeds 10-14."""
    return [one_shot(BAND_SEED + i, 1.45, c - SPEED_STEP) for i, c in enumerate(BAND_CENTRES_RPM)]


def prefilter_65() -> OneShotTest:
    """The one-shot test with the 6.5 rad/s prefilter (Section 6.6)."""
    return one_shot(PREFILTER_65_SEED, 6.5, IDLE_RPM)


def _second_order_stats(c) -> dict:
    return {"delay": c.delay_s, "a1": c.den[1], "a2": c.den[2], "gain": c.num[-1] / c.den[-1],
            "damping": c.damping, "wn": c.natural_frequency, "sse": c.sse}


def _printed_stats(row, delay_key) -> dict:
    """Delay, a1, a2, gain, damping, w_n and SSE of a printed second-order row (model 2 or 3)."""
    a1, a2 = row["a_1"], row["a_2"]
    b = row["b_2"] if row["b_2"] is not None else row["b_1"]
    return {"delay": row[delay_key], "a1": a1, "a2": a2, "gain": b / a2,
            "damping": a1 / (2 * math.sqrt(a2)), "wn": math.sqrt(a2), "sse": row["SSE"]}


def b_spread(table: str) -> list[dict]:
    """Stats of the second-order rows of Table B.1 or B.2 (the dissertation's ten tests)."""
    rows = [r for r in reference.load(table).as_dicts() if r["n"] == 2]
    return [_printed_stats(r, "T_f") for r in rows]


@lru_cache(maxsize=1)
def inertia_from_simulation(seed: int = 0) -> dict:
    """Combined inertia recovered from the simulated cell's own signals by Eq 3.7.

    The noise-free plant is trimmed at 1300 rpm, then driven by a speed-reference staircase
    (1300 -> 1500 -> 1200 rpm) and throttle steps, 40 s; ``T_E - T_L = J' dw/dt + B w +
    T_F0`` is fitted by least squares to the true engine torque, load torque and speed
    (``dw/dt`` over each 20 ms period, trapezoidal averages), and ``J = J' 60/(2 pi)``.  This checks that the
    simulator implements Eq 3.7 with the inertia the listing implies; it is not an
    independent measurement of the 1991 engine.
    """
    from tuken.plant import EngineDynoPlant
    p = EngineDynoPlant(noise=False, seed=seed)
    p.trim(1300.0, 20.0)
    n = 2000
    cmd = np.zeros(n)
    cmd[[100, 700, 1300]] = (150, -100, 80)
    ref = np.full(n, 1300.0)
    ref[400:1000] = 1500.0
    ref[1000:] = 1200.0
    run = p.simulate_open_loop(cmd, ref)
    dt = float(run.time_s[1] - run.time_s[0])
    w = np.r_[1300.0, run.true_speed_rpm]          # speed at the start and end of every period
    tl = np.r_[20.0, run.load_torque_ftlb]
    dw = np.diff(w) / dt
    # over one period T_E is held and T_L, w move: trapezoidal averages of the states
    net = run.engine_torque_ftlb - 0.5 * (tl[1:] + tl[:-1])
    X = np.column_stack([dw, 0.5 * (w[1:] + w[:-1]), np.ones_like(dw)])
    coef, *_ = np.linalg.lstsq(X, net, rcond=None)
    j_slugft2 = coef[0] * 60.0 / (2 * math.pi)
    return {"J_slugft2": float(j_slugft2), "B_ftlb_rpm": float(coef[1]), "T0_ftlb": float(coef[2]),
            "J_kgm2": float(j_slugft2 * NM_PER_FTLB), "coefficient": float(j_slugft2 * (2 * math.pi / 60) / 2),
            "max_dw_rpm_s": float(np.max(np.abs(dw)))}


@lru_cache(maxsize=1)
def delay_contributions() -> dict:
    """Identified model-2 delays (throttle, speed) of the noise-free cell with one block changed.

    Variants of the shipped parameters: as shipped; Eq 3.5 and the injection lag removed;
    actuator latency 0; the speed controller's reference dead time 0; the 2000 rad/s
    prefilter instead of 1.45 rad/s.  Records from
    :func:`tuken.plant.calibrate.step_records` (``IDENT``'s operating points), identified
    with ``identify_step(models=(2,))``.  Returns {label: (throttle delay s, speed delay s)}.
    """
    from tuken.ident import identify_step
    from tuken.plant import load_calibrated
    from tuken.plant.calibrate import step_records
    par = load_calibrated()
    variants = {
        "as shipped": (par, 1.45),
        "no Eq 3.5, no injection lag": (par.replace(firing_delay_scale=0.0, injection_lag_s=0.0), 1.45),
        "actuator latency 0": (par.replace(act_latency_s=0.0), 1.45),
        "dyno reference dead time 0": (par.replace(dyno_ref_delay_s=0.0), 1.45),
        "prefilter 2000 rad/s": (par, 2000.0),
    }
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for name, (pp, bw) in variants.items():
            yt, ys = step_records(pp, bw)
            out[name] = (float(identify_step(yt, THROTTLE_STEP, models=(2,)).candidate(2).delay_s),
                         float(identify_step(ys, SPEED_STEP, models=(2,)).candidate(2).delay_s))
    return out


# ----------------------------------------------------------------------------- Table 3.1
def _t31() -> dict:
    return {r["item"] if r["group"] != "actuator" or r["item"] != "stroke" else "actuator_stroke": r
            for r in reference.load("3.1").as_dicts()}


def table_3_1() -> ComparisonTable:
    """Table 3.1: the items that follow from its other numbers and from the listing."""
    t = _t31()
    bore, stroke, cyl = t["bore"], t["stroke"], t["number_of_cylinders"]
    disp_in3 = math.pi / 4 * bore["value"] ** 2 * stroke["value"] * cyl["value"]
    disp_cm3 = math.pi / 4 * (bore["value_si"] / 10) ** 2 * (stroke["value_si"] / 10) * cyl["value"]
    tq, pw = t["maximum_torque"], t["maximum_power"]
    e = JOHN_DEERE_4276T
    hu = reference.half_unit
    conv = "unit conversion of the printed value"
    # reach of the inputs' rounding (the recomputed rule): corners of the bore/stroke boxes, half a printed unit
    bmm, smm = bore["value_si"], stroke["value_si"]
    corners = [math.pi / 4 * ((bmm + db) / 10) ** 2 * ((smm + ds) / 10) * cyl["value"]
               for db in (-hu(bmm), hu(bmm)) for ds in (-hu(smm), hu(smm))]
    reach_cm3 = max(abs(v - disp_cm3) for v in corners)
    in3_as_cm3 = t["total_displacement"]["value"] * 2.54 ** 3
    rows = [
        Comparison("Table 3.1", "total displacement from bore 4.19 in, stroke 5.0 in, 4 cylinders",
                   t["total_displacement"]["value"], disp_in3, hu(t["total_displacement"]["value"]), unit="in^3",
                   reason="pi/4 B^2 S z; the 3-digit bore (4.185-4.195 in) alone would reach 276.0, but "
                          f"276.0 in^3 = {in3_as_cm3:.1f} cm^3 cannot be the same engine as the printed 4525.2 cm^3 "
                          "(276.05 in^3 at most is 4523.8 cm^3): jointly out of reach"),
        Comparison("Table 3.1", "total displacement from bore 106.5 mm, stroke 127.0 mm, 4 cylinders",
                   t["total_displacement"]["value_si"], disp_cm3, hu(t["total_displacement"]["value_si"]),
                   unit="cm^3", reach=reach_cm3,
                   reason="the metric bore and stroke give 4525.36 cm^3; inside their printed rounding (together "
                          "with the 4.19-in bore) they reach 4525.2"),
        Comparison("Table 3.1", "bore in mm", bore["value_si"], bore["value"] * 25.4, hu(bore["value_si"]),
                   unit="mm", reach=hu(bore["value"]) * 25.4,
                   reason="4.19 in = 106.43 mm; 4.185-4.195 in reach 106.30-106.55 mm, so 106.5 mm is consistent"),
        Comparison("Table 3.1", "stroke in mm", stroke["value_si"], stroke["value"] * 25.4, hu(stroke["value_si"]),
                   unit="mm", reason=conv),
        Comparison("Table 3.1", "maximum torque in N-m", tq["value_si"], tq["value"] * NM_PER_FTLB,
                   hu(tq["value_si"]), unit="N-m",
                   reason="230 ft-lb = 311.8 N-m; the printed 310.5 N-m is 229.0 ft-lb"),
        Comparison("Table 3.1", "maximum power in kW", pw["value_si"], pw["value"] * KW_PER_BHP, hu(pw["value_si"]),
                   unit="kW", reason=conv),
        Comparison("Table 3.1", "dynamometer maximum absorbed power in kW", t["maximum_absorbed_power"]["value_si"],
                   t["maximum_absorbed_power"]["value"] * KW_PER_BHP, hu(t["maximum_absorbed_power"]["value_si"]),
                   unit="kW", reach=hu(t["maximum_absorbed_power"]["value"]) * KW_PER_BHP,
                   reason="150 BHP = 111.85 kW; 149.5-150.5 BHP reach 111.48-112.23 kW, so 111.8 is consistent"),
        Comparison("Table 3.1", "dynamometer maximum delivered power in kW", t["maximum_delivered_power"]["value_si"],
                   t["maximum_delivered_power"]["value"] * KW_PER_BHP, hu(t["maximum_delivered_power"]["value_si"]),
                   unit="kW", reason=conv),
        Comparison("Table 3.1", "actuator maximum thrust in kg", t["maximum_thrust"]["value_si"],
                   t["maximum_thrust"]["value"] * KG_PER_LB, hu(t["maximum_thrust"]["value_si"]), unit="kg",
                   reason="125 lb = 56.7 kg; the printed 57.0 kg is 125.7 lb"),
        Comparison("Table 3.1", "actuator maximum velocity in cm/s", t["maximum_linear_velocity"]["value_si"],
                   t["maximum_linear_velocity"]["value"] * 2.54, hu(t["maximum_linear_velocity"]["value_si"]),
                   unit="cm/s", reason=conv),
        Comparison("Table 3.1", "actuator stroke in cm", t["actuator_stroke"]["value_si"],
                   t["actuator_stroke"]["value"] * 2.54, hu(t["actuator_stroke"]["value_si"]), unit="cm",
                   reason=conv),
        Comparison("Table 3.1", "maximum torque = maximum of the listing's torque map", tq["value"],
                   e.max_map_torque_ftlb, hu(tq["value"]), unit="ft-lb",
                   reason="ONESHOT's map peaks at 2.15 ft-lb per % = 215 ft-lb below 1400 rpm, and is "
                          "205 ft-lb at 1500 rpm; Table 5.1's SE limit uses 215"),
        Comparison("Table 3.1", "maximum power = max of T_map(N) N/5252 over the cycle's speeds", pw["value"],
                   e.max_map_power_bhp, hu(pw["value"]), unit="BHP",
                   reason="the listing's step map reaches 76.0 BHP (at 2100 rpm, 1.9 ft-lb/%); "
                          "230 ft-lb at 1500 rpm alone is 65.7 BHP"),
    ]
    return ComparisonTable("Table 3.1: items that follow from other stated numbers", tuple(rows),
                           note="recomputed rule: half a unit of the printed last digit; consistent within the reach of the inputs' rounding")


# ----------------------------------------------------------------------------- Eq 3.5
def eq_3_5_delay() -> ComparisonTable:
    """Eq 3.5 at the band-centre speeds beside the delays identified in Tables 6.1, 6.8 and 6.9.

    Evidence, not a reproduction: Eq 3.5 gives the firing delay, one part of the loop delay that
    the identification estimates (actuator, governor, dynamometer and measurement delays are
    others), so the two are different quantities and these rows are not counted on the scorecard
    (``counted=False``; the dissertation prints no firing-delay number to reproduce)."""
    from tuken.plant import firing_delay_s
    rows = []
    t61 = reference.load("6.1").as_dicts()[1]
    rows.append(Comparison("Table 6.1", "throttle-torque delay at idle (case 2) vs Eq 3.5 at 1200 rpm",
                           t61["T_f"], firing_delay_s(1200.0), reference.half_unit(t61["T_f"]), unit="s",
                           reason="a different quantity, not counted: Eq 3.5 = 45/N s for h = 4, e = 4 "
                                  "(0.0375 s) is the firing part of the identified loop delay",
                           counted=False))
    for tab, key, name in (("6.8", "T_f", "throttle-torque"), ("6.9", "T_d", "speed-torque")):
        for r in reference.load(tab).as_dicts():
            c = 0.5 * (r["speed_low"] + r["speed_high"])
            rows.append(Comparison(f"Table {tab}", f"{name} delay {r['speed_low']}-{r['speed_high']} rpm vs "
                                   f"Eq 3.5 at {c:.0f} rpm", r[key], firing_delay_s(c),
                                   reference.half_unit(r[key]), unit="s",
                                   reason="a different quantity, not counted: Eq 3.5 falls with speed "
                                          "(45/N s); the identified loop delay rises",
                                   counted=False))
    for tab, key, name in (("6.8", "T_f", "throttle-torque"), ("6.9", "T_d", "speed-torque")):
        rr = reference.load(tab).as_dicts()
        c0, c1 = [0.5 * (r["speed_low"] + r["speed_high"]) for r in (rr[0], rr[-1])]
        rows.append(Comparison(f"Table {tab}", f"{name} delay change from {c0:.0f} to {c1:.0f} rpm vs Eq 3.5's",
                               rr[-1][key] - rr[0][key], firing_delay_s(c1) - firing_delay_s(c0), 0.01, unit="s",
                               reason="a different quantity, not counted: opposite sign, so the firing delay "
                                      "cannot explain the trend of the identified loop delay",
                               counted=False))
    return ComparisonTable("Eq 3.5 (firing delay) against the identified delays", tuple(rows),
                           note="not counted on the scorecard: Eq 3.5's firing delay is one part of the loop "
                                "delay the tables identify. It is ten times smaller and falls with speed; in the "
                                "cell the rest of the delay comes from the actuator latency and the dynamometer "
                                "controller's reference dead time plus prefilter lag")


# ----------------------------------------------------------------------------- listing constants
def listing_constants() -> ComparisonTable:
    """Constants hard-coded in the listings against what the converter formulas and Eq 3.7 give."""
    from tuken.plant.blocks import speed_from_reference_count, speed_reference_count
    inert = inertia_from_simulation()
    cpr = 4095.0 * 245.0 / (2175.0 * 255.0)
    v, line, _ = LISTING["inertia_coefficient"]
    rows = [
        Comparison("App C ONESHOT", f"inertia coefficient {v} (line {line}) vs J of the simulated cell "
                   "recovered by Eq 3.7, times (2 pi/60)/2", v, inert["coefficient"], 0.005, relative=True,
                   unit="ft-lb/rpm",
                   reason=f"J = {inert['J_slugft2']:.3f} slug-ft^2 ({inert['J_kgm2']:.2f} kg m^2) from the cell's "
                          "signals; the cell is built with J = coefficient*60/pi (central difference over 2 s), "
                          "so this checks the simulator, not the 1991 engine (tolerance 0.5 %: the fit's "
                          "discretisation)"),
    ]
    v, line, _ = LISTING["counts_per_rpm"]
    rows.append(Comparison("App C IDENT", f"counts per rpm {v} (line {line}) vs ONESHOT's 4095(245/2175)/255",
                           v, cpr, 5e-7, unit="count/rpm",
                           reason="IDENT's constant is ONESHOT's output calibration, rounded to 7 digits"))
    v, line, _ = LISTING["start_idle_count"]
    rows.append(Comparison("App C START", f"idle speed-reference count {v} (line {line}) vs the formula at 1200 rpm",
                           v, speed_reference_count(IDLE_RPM), 0.5, unit="count",
                           reason=f"the formula gives 2170 for 1200 rpm; 2168 is "
                                  f"{speed_from_reference_count(2168):.1f} rpm (finding 8)"))
    v, line, _ = LISTING["ident_torque_offset"]
    rows.append(Comparison("App C IDENT", f"torque calibration offset {v} (line {line}) vs ONESHOT/START's 0.404608",
                           v, 0.404608, 5e-5, unit="ft-lb",
                           reason="the same calibration, rounded to 4 digits in IDENT"))
    return ComparisonTable("Listing constants: hard-coded counts and calibrations", tuple(rows),
                           note="tolerance: half a unit of the printed last digit")


# ----------------------------------------------------------------------------- calibration tables
_QUANT = (("delay", "delay T (model 2)", "s"), ("a1", "a_1 (model 2)", "1/s"), ("a2", "a_2 (model 2)", "1/s^2"),
          ("gain", "static gain b/a_2", None), ("damping", "damping a_1/(2 sqrt a_2)", ""),
          ("wn", "natural frequency sqrt(a_2)", "rad/s"), ("sse", "SSE of model 2", ""))


def calibration_idle() -> ComparisonTable:
    """Tables 6.1/6.3 (case 2) against the median of ten seeded one-shot tests of the shipped cell."""
    tests = campaign()
    rows = []
    for tab, btab, delay_key, attr, name, gunit in (
            ("6.1", "B.1", "T_f", "ident_throttle", "throttle-torque", "ft-lb/step"),
            ("6.3", "B.2", "T_d", "ident_speed", "speed-torque", "ft-lb/rpm")):
        printed = _printed_stats(reference.load(tab).as_dicts()[1], delay_key)
        spread = b_spread(btab)
        got = [_second_order_stats(getattr(t, attr).candidate(2)) for t in tests]
        for key, label, unit in _QUANT:
            med = float(np.median([g[key] for g in got]))
            tol = max(abs(s[key] - printed[key]) for s in spread)
            lo, hi = min(s[key] for s in spread), max(s[key] for s in spread)
            glo, ghi = min(g[key] for g in got), max(g[key] for g in got)
            derived = "" if key in ("delay", "a1", "a2", "sse") else " (printed: from a_1, a_2, b)"
            rows.append(Comparison(f"Table {tab}", f"{name} {label}{derived}", printed[key], med, tol,
                                   unit=gunit if unit is None else unit,
                                   reason=f"median of seeds 0-9 (range {glo:.3g}..{ghi:.3g}); "
                                          f"Table {btab} second-order tests span {lo:.3g}..{hi:.3g}"))
    return ComparisonTable("Calibration at idle: Tables 6.1/6.3 (second-order model) vs the simulated cell",
                           tuple(rows),
                           note="computed: median over ten one-shot tests of the shipped cell (seeds 0-9, 1.45 "
                                "rad/s prefilter); tolerance: the farthest of the dissertation's own second-order "
                                "tests (Tables B.1/B.2) from the printed value; consistent within twice that (cell rule)")


def calibration_campaign() -> ComparisonTable:
    """Section 6.1's statements about the ten one-shot tests against ten seeded tests of the cell."""
    tests = campaign()
    c6 = reference.claims()
    n2 = sum(1 for t in tests if t.ident_throttle.best is not None and t.ident_throttle.best.model in (2, 3))
    d2 = [t.ident_throttle.candidate(2).delay_s for t in tests]
    dbest = [t.ident_throttle.best.delay_s for t in tests]
    rows = [
        Comparison("Section 6.1", "one-shot tests selecting a second-order throttle model (of 10)",
                   c6["one_shot_second_order_tests"]["value"], float(n2), 1.0, unit="tests",
                   reason="parest's smallest-SSE rule on the cell picks third-order models "
                          "(often with zero delay) in every seed: the cell's records are not as close "
                          "to second order as the engine's"),
        Comparison("Section 6.1", "smallest identified delay of the ten tests (model 2)",
                   c6["one_shot_delay_min_s"]["value"], float(min(d2)), 0.02, unit="s",
                   reason="model-2 delays of seeds 0-9 (the selected models' delays range "
                          f"{min(dbest):.2f}..{max(dbest):.2f} s)"),
        Comparison("Section 6.1", "largest identified delay of the ten tests (model 2)",
                   c6["one_shot_delay_max_s"]["value"], float(max(d2)), 0.02, unit="s",
                   reason="model-2 delays of seeds 0-9"),
    ]
    return ComparisonTable("Section 6.1: the ten one-shot identifications vs ten seeded tests of the cell",
                           tuple(rows), note="tolerance 1 test / 0.02 s; consistent within twice (cell rule)")


def calibration_prefilter_65() -> ComparisonTable:
    """Eqs 6.23-6.24 (6.5 rad/s prefilter) against the cell identified with that prefilter (model 3)."""
    t = prefilter_65()
    rows = []
    for eq, attr, name in (("6.23", "ident_throttle", "throttle-torque"), ("6.24", "ident_speed", "speed-torque")):
        e = reference.equation(eq)
        num, den = e["num"], e["den"]
        c = getattr(t, attr).candidate(3)
        pr = {"damping": den[1] / (2 * math.sqrt(den[2])), "wn": math.sqrt(den[2]), "gain": num[-1] / den[-1],
              "zero": -num[1] / num[0]}
        co = {"damping": c.damping, "wn": c.natural_frequency, "gain": c.num[-1] / c.den[-1],
              "zero": -c.num[1] / c.num[0]}
        for key, label in (("damping", "damping"), ("wn", "natural frequency rad/s"), ("gain", "static gain"),
                           ("zero", "zero of B(s)")):
            rows.append(Comparison(f"Eq {eq}", f"{name} {label} (printed: from the coefficients)", pr[key],
                                   float(co[key]), 0.15, relative=True,
                                   reason="model 3 of the cell with the 6.5 rad/s prefilter, seed 1; Eqs 6.23-"
                                          "6.24 cannot come from the plant of Tables 6.1/6.3 (finding 4)"))
    return ComparisonTable("Eqs 6.23-6.24: the models identified with the 6.5 rad/s prefilter", tuple(rows),
                           note="relative tolerance 15 %; consistent within 30 % (cell rule)")


def _slope(x, y) -> float:
    return float(np.polyfit(np.asarray(x, float) / 1000.0, np.asarray(y, float), 1)[0])


def calibration_bands() -> ComparisonTable:
    """Speed-band trends of Tables 6.8-6.11 against the cell identified in each band (model 3)."""
    bt = bands()
    rows = []
    centres = list(BAND_CENTRES_RPM)
    for ptab, gtab, delay_key, attr, name in (("6.8", "6.10", "T_f", "ident_throttle", "throttle-torque"),
                                              ("6.9", "6.11", "T_d", "ident_speed", "speed-torque")):
        p_rows, g_rows = reference.load(ptab).as_dicts(), reference.load(gtab).as_dicts()
        cands = [getattr(t, attr).candidate(3) for t in bt]
        series = {
            "delay": ([r[delay_key] for r in p_rows], [c.delay_s for c in cands], "delay", "s", ptab),
            "gain": ([r["K"] for r in g_rows], [c.num[-1] / c.den[-1] for c in cands], "static gain K", "", gtab),
            "damping": ([r["xi"] for r in g_rows], [c.damping for c in cands], "damping", "", gtab),
            "wn": ([math.sqrt(r["a_2"]) for r in p_rows], [c.natural_frequency for c in cands],
                   "natural frequency (sqrt a_2)", "rad/s", ptab),
        }
        for key, (pv, cv, label, unit, src) in series.items():
            ps, cs = _slope(centres, pv), _slope(centres, cv)
            rows.append(Comparison(f"Table {src}", f"{name} {label}: slope over the bands per 1000 rpm", ps, cs,
                                   0.5, relative=True, unit=(unit + "/krpm").lstrip("/"),
                                   reason="bands: " + ", ".join(f"{v:.3g}" for v in cv) + " (printed "
                                          + ", ".join(f"{v:.3g}" for v in pv) + ")"))
    return ComparisonTable("Tables 6.8-6.11: trends over the speed bands, printed vs the simulated cell",
                           tuple(rows),
                           note="least-squares slope over the five band centres 1300-2100 rpm, model 3, seeds "
                                "10-14; relative tolerance 50 % of the printed slope, consistent up to the cap of 50 % (cell rule)")


def calibration_fingerprint() -> ComparisonTable:
    """The engine's identification fingerprint on both cells: the calibration targets of the cells.

    Every item of :func:`tuken.ident.calibration.fingerprint` (20 idle seeds per path and five
    band tests per cell, the listing's estimator ``"pmf-1991"``) is one row.  The cells are
    calibrated to these items, so the rows are labelled by construction and never counted as
    reproduced; an item the cell misses is a *calibration failure*, said so in the row's reason
    (and counted by :meth:`tuken.scorecard.Scorecard.calibration_failures`).
    """
    from tuken.ident.calibration import fingerprint
    rows = []
    for cell in ("physical", "identified"):
        fp = fingerprint(cell)
        for it in fp.items:
            # the item's own verdict is the row's status; a missed target then becomes a calibration
            # failure (tuken.reproduce._rules.classify), a met one a row by construction
            rows.append(Comparison(it.source, f"{cell} cell, {it.name} (target {it.target})", float(it.reference),
                                   float(it.value), kind="cell",
                                   fixed_status="reproduced" if it.passed else "not reproduced",
                                   reason=f"achieved {it.achieved}; {it.rule}"))
    return ComparisonTable("Calibration: the engine's identification fingerprint on both cells (pmf-1991)",
                           tuple(rows),
                           note="20 idle IDENT records per path and cell (seeds 0-19) and one per speed band, "
                                "identified with the listing's estimator; the cells are calibrated to these "
                                "items (by construction); a missed item is a calibration failure")


TABLES = {
    "table3.1-derived": table_3_1,
    "eq3.5-firing-delay": eq_3_5_delay,
    "ch3-listing-constants": listing_constants,
    "calibration-idle": calibration_idle,
    "calibration-one-shot-campaign": calibration_campaign,
    "calibration-prefilter-6.5": calibration_prefilter_65,
    "calibration-speed-bands": calibration_bands,
    "calibration-fingerprint": calibration_fingerprint,
}


# group-level classifications (simulated-cell rows, by construction, borderline) for direct calls too
from ._rules import scored_tables  # noqa: E402

TABLES = scored_tables(TABLES, globals())
