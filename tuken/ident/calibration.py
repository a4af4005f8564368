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
    FINGERPRINT,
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

__all__ = ["calibrate", "evaluate", "CalibrationReport", "fingerprint", "Fingerprint", "FingerprintItem",
           "fingerprint_records", "score_fingerprint", "summarise_identification"]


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
    par = _scale_noise(par, noise_sse_target, seed)
    par = _refine_delays(par)
    par = _scale_noise(par, noise_sse_target, seed)
    info = {"cost": float(fit.cost), "nfev": int(fit.nfev), "status": int(fit.status), "names": list(names),
            "seconds_fit": time.time() - t0}
    report = evaluate(par, seed=seed) if evaluate_result else None
    info["seconds_total"] = time.time() - t0
    if save:
        save_calibration(par, report, info)
    return par, report, info


def _noisy_summaries(par: PlantParameters, seeds, models=(1, 2, 3, 4, 5, 6)):
    """The listing's identification (``"pmf-1991"``) of the noisy fast-path records
    (:func:`~tuken.plant.calibrate.step_records`, the ``IDENT`` operating points) of a few seeds."""
    import warnings
    out = {"throttle": [], "speed": []}
    for s in seeds:
        yt, ys = step_records(par, 1.45, noise=True, seed=int(s))
        for path, y in (("throttle", yt), ("speed", ys)):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                out[path].append(identify_step(y, 100, models=models, method="pmf-1991"))
    return out


def _refine_delays(par: PlantParameters, iterations: int = 3, seeds=(0, 1, 2, 3),
                   target_s: float | None = None) -> PlantParameters:
    """Stage 2b: shift the two dead times so the selected delays sit in the middle of the printed range.

    The least-squares fit trades dead time against lag, and with noise the listing's search
    selects longer delays than the noise-free record has (model 3 trades a far zero for
    dead time).  This fixed-point iteration moves the actuator latency (throttle path) and
    the controller's reference dead time (speed path) by the difference between
    ``target_s`` (default: the middle of Section 6.1's 0.36-0.44 s) and the median delay of
    the model ``identify_step(method="pmf-1991")`` selects on the noisy records of ``seeds``.
    """
    lo_d, hi_d = FINGERPRINT["delay_range_s"]
    target = 0.5 * (lo_d + hi_d) if target_s is None else float(target_s)
    for _ in range(iterations):
        res = _noisy_summaries(par, seeds)
        dt_ = target - float(np.median([r.best.delay_s for r in res["throttle"] if r.best is not None]))
        ds_ = target - float(np.median([r.best.delay_s for r in res["speed"] if r.best is not None]))
        lo, hi = FREE_PARAMETERS["act_latency_s"]
        lo2, hi2 = FREE_PARAMETERS["dyno_ref_delay_s"]
        par = par.replace(act_latency_s=float(np.clip(par.act_latency_s + dt_, lo, hi)),
                          dyno_ref_delay_s=float(np.clip(par.dyno_ref_delay_s + ds_, lo2, hi2)))
        if abs(dt_) < 0.015 and abs(ds_) < 0.015:
            break
    return par


def _scale_noise(par: PlantParameters, sse_target: float | None, seed: int, seeds=(0, 1, 2, 3),
                 iterations: int = 2) -> PlantParameters:
    """Stage 2a: scale the converter-input noise so the median model-2 SSE hits the target.

    The target (default) is the geometric mean of the middles of the printed SSE ranges of
    Tables B.1 and B.2 (throttle 316-393, speed 149-288): one white noise serves both paths.
    The median model-2 SSE of ``identify_step(method="pmf-1991")`` over the noisy records
    of ``seeds`` (offset by ``seed``) is noise plus misfit; the noise part scales with the
    noise variance, so the white noise is scaled by the square root of the ratio of the
    noise parts.
    """
    if sse_target is None:
        mids = [0.5 * (a + b) for a, b in FINGERPRINT["model2_sse_printed"].values()]
        sse_target = float(np.sqrt(np.prod(mids)))
    yt0, ys0 = step_records(par, 1.45, noise=False)
    fit_sse = 0.5 * (identify_step(yt0, 100, models=(2,), method="pmf-1991").candidate(2).sse
                     + identify_step(ys0, 100, models=(2,), method="pmf-1991").candidate(2).sse)
    if par.adc_noise_ftlb <= 0:
        par = par.replace(adc_noise_ftlb=1.0)
    for _ in range(iterations):
        res = _noisy_summaries(par, [seed + s for s in seeds], models=(2,))
        med = float(np.median([r.candidate(2).sse for path in res for r in res[path]]))
        k = math.sqrt(max(sse_target - fit_sse, 0.2 * sse_target) / max(med - fit_sse, 1e-6))
        par = par.replace(adc_noise_ftlb=round(par.adc_noise_ftlb * k, 4))
        if abs(k - 1) < 0.05:
            break
    return par


# --------------------------------------------------------------------------------------
# the identification fingerprint of the engine (Section 6.1, Tables 6.1-6.4, B.1-B.2, 6.8-6.9)
# --------------------------------------------------------------------------------------
#: seeds of the idle records of the fingerprint (20 per path and cell)
FINGERPRINT_SEEDS = tuple(range(20))
#: first seed of the five band tests of the fingerprint (band i uses this + i)
FINGERPRINT_BAND_SEED = 100
#: centre speeds of the five bands of Tables 6.8-6.9 (rpm); the throttle test runs there
FINGERPRINT_BAND_CENTRES = (1300.0, 1500.0, 1700.0, 1900.0, 2100.0)


@dataclass(frozen=True)
class FingerprintItem:
    """One item of the fingerprint: what is required, what the cell gives, whether it holds.

    ``name`` says what is measured, ``source`` where the engine's value is printed,
    ``target`` the requirement and ``achieved`` the cell's value (text), ``value`` the
    achieved number the requirement is checked on, ``passed`` the verdict and ``rule`` how
    the tolerance is set, ``reference`` the number of the requirement (a threshold, the
    printed value or the middle of the band).
    """

    name: str
    source: str
    target: str
    achieved: str
    value: float
    passed: bool
    rule: str = ""
    reference: float = float("nan")

    def as_dict(self) -> dict:
        return {"name": self.name, "source": self.source, "target": self.target, "achieved": self.achieved,
                "value": self.value, "passed": self.passed, "rule": self.rule, "reference": self.reference}


@dataclass(frozen=True)
class Fingerprint:
    """The engine's identification fingerprint measured on a cell (:func:`fingerprint`).

    ``cell``: ``"physical"`` or ``"identified"``; ``items``: :class:`FingerprintItem` s;
    ``records``: per path (``"throttle"``, ``"speed"``) the per-seed summaries of the
    ``"pmf-1991"`` identification (:func:`summarise_identification`); ``bands``: per path
    the five band summaries.
    """

    cell: str
    seeds: tuple
    items: tuple
    records: dict
    bands: dict

    @property
    def passed(self) -> bool:
        """True when every item holds."""
        return all(i.passed for i in self.items)

    def failures(self) -> list:
        """The items that do not hold."""
        return [i for i in self.items if not i.passed]

    def table(self) -> str:
        """Plain-text table of the items."""
        lines = [f"{'item':58s} {'target':26s} {'achieved':30s} ok"]
        for i in self.items:
            lines.append(f"{i.name:58s} {i.target:26s} {i.achieved:30s} {'yes' if i.passed else 'NO'}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()

    def _repr_html_(self) -> str:
        body = "".join(f"<tr><td>{i.name}</td><td>{i.source}</td><td>{i.target}</td><td>{i.achieved}</td>"
                       f"<td>{'yes' if i.passed else '<b>no</b>'}</td></tr>" for i in self.items)
        return ("<table><tr><th>item</th><th>source</th><th>target</th><th>achieved</th><th>holds</th></tr>"
                f"{body}</table>")

    def as_dict(self) -> dict:
        return {"cell": self.cell, "seeds": list(self.seeds), "items": [i.as_dict() for i in self.items],
                "records": self.records, "bands": self.bands}

    @classmethod
    def from_dict(cls, d: dict) -> Fingerprint:
        return cls(d["cell"], tuple(d["seeds"]), tuple(FingerprintItem(**i) for i in d["items"]), d["records"],
                   d["bands"])


def summarise_identification(y, amplitude: float = 100.0, step_index: int = 250, h: float = 0.02) -> dict:
    """Identify one ``IDENT`` record with the listing's estimator and keep what the fingerprint needs.

    ``identify_step(method="pmf-1991")`` (``parest``/``tmodel1-6``: all six structures, delay
    grid k = 1..30, least SSE).

    Parameters
    ----------
    y : array_like
        The 500-sample torque record (ft-lb).
    amplitude : float
        The step (100 steps or 100 rpm).
    step_index, h : int, float
        The listing's step sample and period.

    Returns
    -------
    dict
        ``best`` (model), ``delay_s`` (its delay), ``rhp_zero`` (its zeros in the right
        half plane), ``sse`` per model, and the model-2 ``m2_sse``, ``m2_delay_s``,
        ``m2_damping``, ``m2_wn``, ``m2_poles`` (re, im pairs).
    """
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = identify_step(np.asarray(y, float), amplitude, step_index=step_index, h=h, method="pmf-1991")
    b = res.best
    c2 = res.candidate(2)
    zeros = np.atleast_1d(b.zeros) if b is not None else np.array([])
    fin = lambda v: float(v) if v is not None and np.isfinite(v) else None  # noqa: E731
    return {"best": None if b is None else int(b.model), "delay_s": None if b is None else float(b.delay_s),
            "rhp_zero": bool(np.any(np.real(zeros) > 0)),
            "sse": {str(c.model): fin(c.sse) for c in res.candidates},
            "m2_valid": bool(c2.valid), "m2_sse": fin(c2.sse), "m2_delay_s": float(c2.delay_s),
            "m2_damping": fin(c2.damping) if c2.valid else None,
            "m2_wn": fin(c2.natural_frequency) if c2.valid else None,
            "m2_poles": [[float(np.real(p)), float(np.imag(p))] for p in np.atleast_1d(c2.poles)] if c2.valid else []}


def fingerprint_records(cell: str = "physical", seeds=FINGERPRINT_SEEDS, band_seed: int = FINGERPRINT_BAND_SEED,
                        params: PlantParameters | None = None, bands: bool = True, progress: bool = False):
    """Run ``IDENT`` on the cell for every seed (and once per speed band) and summarise each record.

    Parameters
    ----------
    cell : str
        ``"physical"`` or ``"identified"`` (:class:`~tuken.hardware.SimulatedTestCell`'s ``model``).
    seeds : sequence of int
        Seeds of the idle tests (1.45 rad/s prefilter, 1200 rpm).
    band_seed : int
        Band i (centre :data:`FINGERPRINT_BAND_CENTRES` [i]) uses seed ``band_seed + i``.
    params : PlantParameters, optional
        Plant parameters (default: the shipped calibration).
    bands : bool
        Run the band tests.
    progress : bool
        Show a tqdm bar.

    Returns
    -------
    (dict, dict)
        ``records[path]`` and ``band_records[path]``: lists of
        :func:`summarise_identification` dicts, path ``"throttle"`` or ``"speed"``.
    """
    from tqdm.auto import tqdm
    par = load_calibrated() if params is None else params
    jobs = [(int(s), IDLE_RPM, "idle") for s in seeds]
    if bands:
        jobs += [(band_seed + i, c - SPEED_STEP_RPM, "band") for i, c in enumerate(FINGERPRINT_BAND_CENTRES)]
    rec = {"throttle": [], "speed": []}
    brec = {"throttle": [], "speed": []}
    for s, rpm, kind in tqdm(jobs, desc=f"fingerprint ({cell} cell)", disable=not progress):
        with SimulatedTestCell(seed=s, params=par, model=cell) as c:
            c.startup()
            rt, rs = c.step_tests(THROTTLE_STEP, SPEED_STEP_RPM, speed_rpm=rpm)
        out = rec if kind == "idle" else brec
        for path, r in (("throttle", rt), ("speed", rs)):
            d = summarise_identification(r.y, THROTTLE_STEP if path == "throttle" else SPEED_STEP_RPM,
                                         r.step_index, r.h)
            d["seed"] = s
            d["rpm"] = rpm
            out[path].append(d)
    return rec, brec


def _second_order_tolerance(btab: str, ptab: str) -> dict:
    """Printed case-2 damping and natural frequency, and their tolerance: twice the largest
    deviation of the engine's own second-order tests (models 2-3 rows of Table B.1/B.2)."""
    from tuken import reference
    p = reference.load(ptab).as_dicts()[1]
    zeta = p["a_1"] / (2.0 * math.sqrt(p["a_2"]))
    wn = math.sqrt(p["a_2"])
    rows = [r for r in reference.load(btab).as_dicts() if r["case"] in (2, 3)]
    zs = [r["a_1"] / (2.0 * math.sqrt(r["a_2"])) for r in rows]
    ws = [math.sqrt(r["a_2"]) for r in rows]
    return {"damping": (zeta, 2.0 * max(abs(z - zeta) for z in zs)),
            "wn": (wn, 2.0 * max(abs(w - wn) for w in ws))}


def score_fingerprint(cell: str, seeds, records: dict, band_records: dict) -> Fingerprint:
    """The fingerprint items (see :func:`fingerprint`) from the per-record summaries."""
    from tuken import reference
    items = []
    fp = FINGERPRINT
    for path, btab, ptab, rtab in (("throttle", "B.1", "6.1", "6.2"), ("speed", "B.2", "6.3", "6.4")):
        rs = records[path]
        n = len(rs)
        best = [r["best"] for r in rs]
        n23 = sum(1 for b in best if b in (2, 3))
        n6 = sum(1 for b in best if b == 6)
        counts = ", ".join(f"{m}:{best.count(m)}" for m in sorted({b for b in best if b is not None}))
        lo, hi = fp["delay_range_s"]
        dd = [r["delay_s"] for r in rs if r["delay_s"] is not None]
        nd = sum(1 for d in dd if lo - 1e-9 <= d <= hi + 1e-9)
        items.append(FingerprintItem(f"{path}: models 2 or 3 selected (share of {n} idle records)",
                                     f"Table {btab}", f">= {fp['models_2_3_min_share']:.0%}",
                                     f"{n23 / n:.0%} (selected {counts})", n23 / n,
                                     n23 / n >= fp["models_2_3_min_share"] - 1e-12,
                                     "the engine: 8 of 10 tests", fp["models_2_3_min_share"]))
        items.append(FingerprintItem(f"{path}: model 6 selected (share of {n} idle records)", f"Table {btab}",
                                     f"<= {fp['model_6_max_share']:.0%}", f"{n6 / n:.0%}", n6 / n,
                                     n6 / n <= fp["model_6_max_share"] + 1e-12, "the engine: 0 of 10 tests",
                                     fp["model_6_max_share"]))
        items.append(FingerprintItem(f"{path}: selected delay in {lo:.2f}-{hi:.2f} s (share)",
                                     "Section 6.1, Table " + btab, f">= {fp['delay_min_share']:.0%}",
                                     f"{nd / n:.0%} (range {min(dd):.2f}..{max(dd):.2f} s)" if dd else "none",
                                     nd / n, nd / n >= fp["delay_min_share"] - 1e-12,
                                     "the engine: 10 of 10 tests", fp["delay_min_share"]))
        slo, shi = fp["model2_sse_printed"][path]
        f = fp["sse_factor"]
        s2 = [r["m2_sse"] for r in rs if r["m2_sse"] is not None]
        med = float(np.median(s2)) if s2 else float("nan")
        ins = sum(1 for s in s2 if slo / f <= s <= shi * f)
        items.append(FingerprintItem(f"{path}: median model-2 SSE", f"Table {btab}",
                                     f"{slo / f:.0f}..{shi * f:.0f}",
                                     f"{med:.0f} (range {min(s2):.0f}..{max(s2):.0f}; {ins} of {n} inside)"
                                     if s2 else "none", med, bool(s2) and slo / f <= med <= shi * f,
                                     f"half to twice the printed range {slo:g}-{shi:g}", 0.5 * (slo + shi)))
        nr = sum(1 for r in rs if r["rhp_zero"])
        items.append(FingerprintItem(f"{path}: selected models with a right-half-plane zero", f"Table {rtab}",
                                     "0", f"{nr}", float(nr), nr == 0,
                                     "by construction of the estimator: tmodel1-6 reject a parameter <= 0", 0.0))
        tol = _second_order_tolerance(btab, ptab)
        for key, label in (("damping", "damping"), ("wn", "natural frequency (rad/s)")):
            v = [r["m2_" + key] for r in rs if r["m2_" + key] is not None]
            med = float(np.median(v)) if v else float("nan")
            pv, t = tol[key]
            items.append(FingerprintItem(f"{path}: median model-2 {label}", f"Table {rtab} case 2",
                                         f"{pv:.3g} +- {t:.2g}",
                                         f"{med:.3g} (range {min(v):.3g}..{max(v):.3g})" if v else "none", med,
                                         bool(v) and abs(med - pv) <= t,
                                         f"twice the largest deviation of Table {btab}'s second-order tests", pv))
        bb = [r["best"] for r in band_records.get(path, [])]
        if bb:
            want = fp["band_model"]
            nb = sum(1 for b in bb if b == want)
            items.append(FingerprintItem(f"{path}: model {want} selected in the speed bands",
                                         "Table 6.8" if path == "throttle" else "Table 6.9", f"{len(bb)} of {len(bb)}",
                                         f"{nb} of {len(bb)} (selected {', '.join(str(b) for b in bb)})",
                                         float(nb), nb == len(bb), "the engine: model 3 in all five bands",
                                         float(len(bb))))
    del reference
    return Fingerprint(cell, tuple(int(s) for s in seeds), tuple(items), records, band_records)


def fingerprint(cell: str = "physical", seeds=FINGERPRINT_SEEDS, band_seed: int = FINGERPRINT_BAND_SEED,
                params: PlantParameters | None = None, bands: bool = True, cache: bool = True,
                progress: bool = False) -> Fingerprint:
    """Measure the engine's identification fingerprint on a simulated cell.

    ``IDENT`` runs on the cell at idle for every seed (throttle and speed step test, 1.45
    rad/s prefilter) and once in each speed band of Tables 6.8-6.9; every record is
    identified with the listing's estimator (``identify_step(method="pmf-1991")``).  The
    items (:data:`tuken.plant.calibrate.FINGERPRINT`), per path:

    * models 2 or 3 win the least-SSE search in at least 60 % of the idle records, model 6
      in at most 10 % (Tables B.1-B.2: models 2-3 in 8 of 10 tests, model 6 in none);
    * the selected delay lies in 0.36-0.44 s in at least 80 % (Section 6.1);
    * the median model-2 SSE lies within half to twice the printed range (Tables B.1-B.2:
      throttle 316-393, speed 149-288);
    * no selected model has a right-half-plane zero (true by the estimator's positivity rule);
    * the median model-2 damping and natural frequency lie within twice the largest
      deviation of the engine's own second-order tests (Tables B.1/B.2) from the printed
      case-2 values (Tables 6.2/6.4: 0.89, 2.17 rad/s and 0.66, 2.69 rad/s);
    * model 3 is selected in all five bands (Tables 6.8-6.9).

    Parameters
    ----------
    cell : str
        ``"physical"`` or ``"identified"``.
    seeds : sequence of int
        Idle seeds (default 0-19).
    band_seed : int
        Seed of the first band test.
    params : PlantParameters, optional
        Plant parameters (default: the shipped calibration; then the result is cached).
    bands : bool
        Include the band tests.
    cache : bool
        Read/write the result in the package's on-disk cache (:mod:`tuken.memo`; only for
        the shipped parameters).
    progress : bool
        Show a tqdm bar.

    Returns
    -------
    Fingerprint
    """
    if cell not in ("physical", "identified"):
        raise ValueError(f"cell must be 'physical' or 'identified', got {cell!r}")
    seeds = tuple(int(s) for s in seeds)

    def compute():
        rec, brec = fingerprint_records(cell, seeds, band_seed, params, bands, progress)
        return score_fingerprint(cell, seeds, rec, brec)

    if not cache or params is not None:
        return compute()
    from tuken import memo
    key = f"{cell}-{len(seeds)}-{seeds[0] if seeds else 0}-{band_seed}-{int(bands)}"
    path = memo.cache_dir() / f"fingerprint-{key}-{memo.source_hash()}.json"
    return memo.cached(path, compute, lambda f: f.as_dict(), Fingerprint.from_dict)
