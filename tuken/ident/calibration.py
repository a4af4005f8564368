"""Calibrating the simulated test cell by identifying it (the fit behind ``cell_calibrated.json``).

The targets, the free parameters and the fast step records are in
:mod:`tuken.plant.calibrate`; the fit needs the identification of Chapter 4 (``identify_step``,
``step_record``), so it sits here, above the plant.

Procedure (:func:`calibrate`):

1. the noise-free cell's throttle and speed step records (operating point as ``IDENT``:
   reference 1300 rpm, zero torque; speed step 1300 -> 1200 rpm) are fitted in the
   least-squares sense to the step responses of the target second-order models
   (Table 6.1 case 2 and Table 6.3 case 2, 1.45 rad/s prefilter; Eqs 6.23-6.24 with the
   6.5 rad/s prefilter and the 0.40 s delay of the continuously adapted model, Section
   6.3, at a lower weight), plus the static gain ratios over the speed bands of Tables
   6.10-6.11;
2. the measurement noise is set so that the residual SSE of the identified second-order
   model is of the printed size (Tables 6.1, 6.3: 224-355);
3. :func:`evaluate` runs the real procedure on the noisy cell
   (``SimulatedTestCell.step_tests``) and ``identify_step`` on the records, for the
   idle point, the five speed bands and the 6.5 rad/s prefilter, and tabulates target
   versus achieved (:class:`CalibrationReport`).

:func:`calibrate` takes about a minute; ``save=True`` writes
``tuken/data/cell_calibrated.json`` (parameters plus the achieved table).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from tuken.hardware.simulated import SimulatedTestCell
from tuken.plant.calibrate import (
    FREE_PARAMETERS,
    IDLE_RPM,
    SPEED_STEP_RPM,
    TARGETS,
    THROTTLE_STEP,
    band_speeds,
    save_calibration,
    static_gains,
    step_records,
)
from tuken.plant.engine import PlantParameters, load_calibrated
from tuken.reference import format_value

from .search import identify_step, step_record

__all__ = ["calibrate", "evaluate", "CalibrationReport"]


def _target_records():
    recs = {}
    for key in ("table_6_1_case2", "table_6_3_case2", "eq_6_23", "eq_6_24"):
        t = TARGETS[key]
        recs[key] = np.asarray(step_record(t["num"], t["den"], t["delay_s"], amplitude=100.0, n_samples=500,
                                           step_index=250, h=0.02))
    return recs


def _pack(params: PlantParameters, names):
    lo = np.array([FREE_PARAMETERS[n][0] for n in names])
    hi = np.array([FREE_PARAMETERS[n][1] for n in names])
    x = np.array([getattr(params, n) for n in names], float)
    return np.clip(x, lo, hi), lo, hi


def _residuals(x, names, base, targets, w65, wtrend):
    try:
        par = base.replace(**dict(zip(names, map(float, x))))
        yt, ys = step_records(par, 1.45)
        res = [(yt - yt[0] - targets["table_6_1_case2"]) / 10.0, (ys - ys[0] - targets["table_6_3_case2"]) / 10.0]
        if w65 > 0:
            yt6, ys6 = step_records(par, 6.5)
            res += [w65 * (yt6 - yt6[0] - targets["eq_6_23"]) / 10.0, w65 * (ys6 - ys6[0] - targets["eq_6_24"]) / 10.0]
        if wtrend > 0:
            g = [static_gains(par, r) for r in band_speeds()]
            kt = np.array([a for a, _ in g])
            ks = np.array([b for _, b in g])
            res.append(wtrend * (kt / kt[0] - np.array(TARGETS["table_6_10_gain"]) / TARGETS["table_6_10_gain"][0]))
            res.append(wtrend * (ks / ks[0] - np.array(TARGETS["table_6_11_gain"]) / TARGETS["table_6_11_gain"][0]))
        return np.concatenate(res)
    except ValueError:
        return np.full(1000 + (1000 if w65 > 0 else 0) + (10 if wtrend > 0 else 0), 1e3)


# --------------------------------------------------------------------------------------
# evaluation with the real procedure and identify_step
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CalibrationReport:
    """Target versus achieved, from identifying the (noisy) simulated cell.

    ``rows``: tuples ``(quantity, source, target, achieved)``; ``models``: the identified
    candidates per case (dicts); ``parameters``: the plant parameters evaluated.
    """

    rows: tuple
    models: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)
    seconds: float = 0.0

    def table(self) -> str:
        lines = [f"{'quantity':44s} {'source':18s} {'target':>10s} {'achieved':>10s}"]
        for q, src, tgt, ach in self.rows:
            lines.append(f"{q:44s} {src:18s} {_fmt(tgt):>10s} {_fmt(ach):>10s}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()

    def _repr_html_(self) -> str:
        body = "".join(f"<tr><td>{q}</td><td>{s}</td><td>{_fmt(t)}</td><td>{_fmt(a)}</td></tr>"
                       for q, s, t, a in self.rows)
        return ("<table><tr><th>quantity</th><th>source</th><th>target</th><th>achieved</th></tr>"
                f"{body}</table>")

    def as_dict(self) -> dict:
        return {"rows": [list(r) for r in self.rows], "models": self.models, "seconds": self.seconds}


def _fmt(v) -> str:
    """A target or achieved value of the report: ranges as ``lo..hi``, numbers to 3 digits."""
    if isinstance(v, (tuple, list)):
        return "..".join(_fmt(x) for x in v)
    return format_value(v, 3)


def _second_order(res):
    c = res.candidate(2)
    gain = c.num[-1] / c.den[-1]
    return c, gain


def _cand_dict(c):
    return {"model": c.model, "delay_s": float(c.delay_s), "num": [float(v) for v in c.num],
            "den": [float(v) for v in c.den], "sse": float(c.sse),
            "damping": None if c.damping is None else float(c.damping),
            "natural_frequency": None if c.natural_frequency is None else float(c.natural_frequency)}


def evaluate(params: PlantParameters | None = None, seed: int = 0, bands: bool = True, prefilter_65: bool = True,
             progress: bool = False) -> CalibrationReport:
    """Run the identification procedure on the simulated cell and tabulate target vs achieved.

    The noisy :class:`~tuken.hardware.SimulatedTestCell` runs ``step_tests`` (the
    ``IDENT`` procedure) at idle, optionally at the five band centre speeds and with the
    6.5 rad/s prefilter; ``tuken.ident.identify_step`` identifies each record.
    """
    t0 = time.time()
    par = load_calibrated() if params is None else params
    rows, models = [], {}

    def ident(prefilter, rpm, s):
        with SimulatedTestCell(prefilter_rad_s=prefilter, seed=s, params=par) as cell:
            cell.startup()
            rt, rs = cell.step_tests(THROTTLE_STEP, SPEED_STEP_RPM, speed_rpm=rpm)
        return (identify_step(rt.y, THROTTLE_STEP, step_index=250, h=0.02),
                identify_step(rs.y, SPEED_STEP_RPM, step_index=250, h=0.02))

    it, isp = ident(1.45, IDLE_RPM, seed)
    ct, gt = _second_order(it)
    cs, gs = _second_order(isp)
    T1, T3 = TARGETS["table_6_1_case2"], TARGETS["table_6_3_case2"]
    rows += [
        ("throttle-torque damping (2nd order)", "Table 6.1/6.2", T1["damping"], ct.damping),
        ("throttle-torque natural frequency rad/s", "Table 6.1/6.2", T1["natural_frequency"], ct.natural_frequency),
        ("throttle-torque delay s (2nd order)", "Table 6.1", T1["delay_s"], ct.delay_s),
        ("throttle-torque gain ft-lb/step", "Table 6.1 b/a2", T1["num"][-1] / T1["den"][-1], gt),
        ("throttle-torque SSE (2nd order)", "Table 6.1", T1["sse"], ct.sse),
        ("throttle-torque selected model", "Table 6.1", 5, it.best.model if it.best else None),
        ("speed-torque damping (2nd order)", "Table 6.3/6.4", T3["damping"], cs.damping),
        ("speed-torque natural frequency rad/s", "Table 6.3/6.4", T3["natural_frequency"], cs.natural_frequency),
        ("speed-torque delay s (2nd order)", "Table 6.3", T3["delay_s"], cs.delay_s),
        ("speed-torque gain ft-lb/rpm", "Table 6.3 b/a2", T3["num"][-1] / T3["den"][-1], gs),
        ("speed-torque SSE (2nd order)", "Table 6.3", T3["sse"], cs.sse),
        ("speed-torque selected model", "Table 6.3", 5, isp.best.model if isp.best else None),
    ]
    models["idle_1.45"] = {"throttle": [_cand_dict(c) for c in it.candidates],
                           "speed": [_cand_dict(c) for c in isp.candidates]}
    if prefilter_65:
        it6, is6 = ident(6.5, IDLE_RPM, seed + 1)
        c6, _ = _second_order(it6)
        d6, _ = _second_order(is6)
        b3t = it6.candidate(3)
        b3s = is6.candidate(3)
        e23, e24 = TARGETS["eq_6_23"], TARGETS["eq_6_24"]
        z23 = e23["den"][1] / (2 * math.sqrt(e23["den"][2]))
        z24 = e24["den"][1] / (2 * math.sqrt(e24["den"][2]))
        rows += [
            ("6.5 rad/s: throttle damping (model 3)", "Eq 6.23", z23, b3t.damping),
            ("6.5 rad/s: throttle natural freq rad/s", "Eq 6.23", math.sqrt(e23["den"][2]), b3t.natural_frequency),
            ("6.5 rad/s: throttle gain ft-lb/step", "Eq 6.23", e23["num"][-1] / e23["den"][-1],
             b3t.num[-1] / b3t.den[-1]),
            ("6.5 rad/s: speed damping (model 3)", "Eq 6.24", z24, b3s.damping),
            ("6.5 rad/s: speed natural freq rad/s", "Eq 6.24", math.sqrt(e24["den"][2]), b3s.natural_frequency),
            ("6.5 rad/s: speed gain ft-lb/rpm", "Eq 6.24", e24["num"][-1] / e24["den"][-1],
             b3s.num[-1] / b3s.den[-1]),
            ("6.5 rad/s: throttle 2nd-order damping", "Eq 6.23", z23, c6.damping),
            ("6.5 rad/s: throttle 2nd-order wn rad/s", "Eq 6.23", math.sqrt(e23["den"][2]), c6.natural_frequency),
            ("6.5 rad/s: speed 2nd-order damping", "Eq 6.24", z24, d6.damping),
            ("6.5 rad/s: speed 2nd-order wn rad/s", "Eq 6.24", math.sqrt(e24["den"][2]), d6.natural_frequency),
        ]
        models["idle_6.5"] = {"throttle": [_cand_dict(c) for c in it6.candidates],
                              "speed": [_cand_dict(c) for c in is6.candidates]}
    if bands:
        bt = {"delay": [], "gain": [], "damping": [], "wn": []}
        bs = {"delay": [], "gain": [], "damping": [], "wn": []}
        for i, rpm in enumerate(band_speeds()):
            a, b = ident(1.45, rpm - SPEED_STEP_RPM, seed + 10 + i)
            for res, acc in ((a, bt), (b, bs)):
                c = res.candidate(3)   # Tables 6.8-6.9 list the model-3 parameters (b1, b2, a1, a2)
                acc["delay"].append(c.delay_s)
                acc["gain"].append(c.num[-1] / c.den[-1])
                acc["damping"].append(c.damping)
                acc["wn"].append(c.natural_frequency)
        r = lambda v: tuple(round(float(x), 3) for x in v)  # noqa: E731
        rows += [
            ("bands: throttle delay s", "Table 6.8", TARGETS["table_6_8_delay_s"], r(bt["delay"])),
            ("bands: throttle gain K", "Table 6.10", TARGETS["table_6_10_gain"], r(bt["gain"])),
            ("bands: throttle damping", "Table 6.10", TARGETS["table_6_10_damping"], r(bt["damping"])),
            ("bands: throttle w_n rad/s", "Table 6.10", TARGETS["table_6_10_wn"], r(bt["wn"])),
            ("bands: speed delay s", "Table 6.9", TARGETS["table_6_9_delay_s"], r(bs["delay"])),
            ("bands: speed gain K", "Table 6.11", TARGETS["table_6_11_gain"], r(bs["gain"])),
            ("bands: speed damping", "Table 6.11", TARGETS["table_6_11_damping"], r(bs["damping"])),
            ("bands: speed w_n rad/s", "Table 6.11", TARGETS["table_6_11_wn"], r(bs["wn"])),
        ]
        models["bands"] = {"throttle": bt, "speed": bs}
    return CalibrationReport(tuple(rows), models, par.as_dict(), time.time() - t0)


# --------------------------------------------------------------------------------------
# the fit
# --------------------------------------------------------------------------------------
def calibrate(start: PlantParameters | None = None, names=None, w65: float = 0.3, wtrend: float = 30.0,
              noise_sse_target: float | None = None, max_nfev: int = 300, seed: int = 0, save: bool = False,
              evaluate_result: bool = True, progress: bool = False):
    """Fit the physical parameters (see module docstring); returns ``(params, report, fit_info)``.

    ``names``: which parameters to adjust (default :data:`FREE_PARAMETERS`); ``w65``:
    weight of the 6.5 rad/s targets; ``wtrend``: weight of the band gain ratios;
    ``noise_sse_target``: residual SSE of the identified second-order model the noise is
    scaled to (default: mean of the printed Table 6.1/6.3 values); ``save``: write
    ``tuken/data/cell_calibrated.json``.
    """
    t0 = time.time()
    base = PlantParameters() if start is None else start
    names = tuple(FREE_PARAMETERS) if names is None else tuple(names)
    for n in names:
        if n not in FREE_PARAMETERS:
            raise ValueError(f"{n!r} is not a calibratable parameter ({sorted(FREE_PARAMETERS)})")
    targets = _target_records()
    x0, lo, hi = _pack(base, names)
    # log-scale for strictly positive bounds
    logm = lo > 0
    def to_x(z):
        x = z.copy()
        x[logm] = np.exp(z[logm])
        return x
    z0 = x0.copy()
    z0[logm] = np.log(np.maximum(x0[logm], lo[logm]))
    zlo, zhi = lo.copy(), hi.copy()
    zlo[logm], zhi[logm] = np.log(lo[logm]), np.log(hi[logm])
    z0 = np.clip(z0, zlo + 1e-9, zhi - 1e-9)
    fit = least_squares(lambda z: _residuals(to_x(z), names, base, targets, w65, wtrend), z0,
                        bounds=(zlo, zhi), max_nfev=max_nfev, x_scale=1.0, diff_step=0.05)
    par = base.replace(**dict(zip(names, map(float, to_x(fit.x)))))
    par = _refine_delays(par)
    par = _scale_noise(par, noise_sse_target, seed)
    info = {"cost": float(fit.cost), "nfev": int(fit.nfev), "status": int(fit.status), "names": list(names),
            "seconds_fit": time.time() - t0}
    report = evaluate(par, seed=seed) if evaluate_result else None
    info["seconds_total"] = time.time() - t0
    if save:
        save_calibration(par, report, info)
    return par, report, info


def _refine_delays(par: PlantParameters, iterations: int = 3) -> PlantParameters:
    """Stage 1b: shift the two dead times so the identified second-order delays hit the targets.

    The least-squares fit trades dead time against lag; this fixed-point iteration moves the
    actuator latency (throttle path) and the controller's reference dead time (speed path)
    by the difference between the target delay and the delay ``identify_step`` finds on
    the noise-free records (model 2).
    """
    tt, ts = TARGETS["table_6_1_case2"]["delay_s"], TARGETS["table_6_3_case2"]["delay_s"]
    for _ in range(iterations):
        yt, ys = step_records(par, 1.45)
        dt_ = tt - identify_step(yt, 100, models=(2,)).candidate(2).delay_s
        ds_ = ts - identify_step(ys, 100, models=(2,)).candidate(2).delay_s
        lo, hi = FREE_PARAMETERS["act_latency_s"]
        lo2, hi2 = FREE_PARAMETERS["dyno_ref_delay_s"]
        par = par.replace(act_latency_s=float(np.clip(par.act_latency_s + dt_, lo, hi)),
                          dyno_ref_delay_s=float(np.clip(par.dyno_ref_delay_s + ds_, lo2, hi2)))
        if abs(dt_) < 0.01 and abs(ds_) < 0.01:
            break
    return par


def _scale_noise(par: PlantParameters, sse_target: float | None, seed: int) -> PlantParameters:
    """Scale both noise sources so the identified 2nd-order SSE (mean of both tests) hits the target."""
    if sse_target is None:
        sse_target = 0.5 * (TARGETS["table_6_1_case2"]["sse"] + TARGETS["table_6_3_case2"]["sse"])
    yt0, ys0 = step_records(par, 1.45, noise=False)
    fit_sse = 0.5 * (identify_step(yt0, 100, models=(2,), refine_delay=False).candidate(2).sse
                     + identify_step(ys0, 100, models=(2,), refine_delay=False).candidate(2).sse)
    noise_sse = max(sse_target - fit_sse, 0.2 * sse_target)
    # measure the noise-only SSE at unit scale over a few seeds (residual ~ noise variance * n)
    unit = par.replace(torque_noise_ftlb_rthz=1.0, combustion_noise_ftlb=0.6, speed_noise_rpm=par.speed_noise_rpm)
    acc = []
    for s in range(seed, seed + 4):
        yt, ys = step_records(unit, 1.45, noise=True, seed=s)
        yt0n, ys0n = yt - yt0, ys - ys0
        acc.append(0.5 * (np.sum((yt0n - yt0n.mean()) ** 2) + np.sum((ys0n - ys0n.mean()) ** 2)) * 250 / 500)
    unit_sse = float(np.mean(acc))
    k = math.sqrt(noise_sse / unit_sse) if unit_sse > 0 else 1.0
    return par.replace(torque_noise_ftlb_rthz=round(1.0 * k, 4), combustion_noise_ftlb=round(0.6 * k, 4))


