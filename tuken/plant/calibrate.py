"""Calibration of the simulated test cell against what the dissertation measured.

The cell is calibrated so that the dissertation's own one-shot identification
(``tuken.ident.identify_step``, the ``IDENT``/``parest`` procedure: 500 samples at 50 Hz,
step after sample 250, 1/8-inch = 100-step throttle step and a 100 rpm speed-reference
step) applied to it gives models like the printed ones.

:data:`TARGETS` holds the printed values the fit is calibrated **to**.  They are
calibration *inputs* (labelled with their table/equation numbers), never returned as
results: every "achieved" number comes from identifying the simulated cell.

The fit itself (:func:`tuken.ident.calibration.calibrate`) and its check with the real
procedure (:func:`tuken.ident.calibration.evaluate`) identify the cell, so they live in the
identification layer; this module holds what they need of the plant: the targets, the
free parameters with their bounds, the fast noise-free step records and static gains, and
:func:`save_calibration`.
"""
from __future__ import annotations

import json
from importlib import resources

import numpy as np

from .engine import EngineDynoPlant, PlantParameters

__all__ = ["TARGETS", "FINGERPRINT", "FREE_PARAMETERS", "step_records", "band_speeds", "static_gains", "save_calibration"]

# --------------------------------------------------------------------------------------
# printed calibration targets (reference data, Tuken 1991)
# --------------------------------------------------------------------------------------
#: Printed values the cell is calibrated to.  Keys name the table or equation.
TARGETS = {
    # Table 6.1 case 2 (second order, throttle-load torque, 1.45 rad/s prefilter); Sec 6.1
    # text: damping about 0.9, natural frequency about 2.1 rad/s
    "table_6_1_case2": {"num": (6.29,), "den": (1.0, 3.86, 4.69), "delay_s": 0.42, "sse": 355.0,
                        "damping": 0.9, "natural_frequency": 2.1},
    # Table 6.3 case 2 (second order, reference speed-load torque); Sec 6.1 text: about 0.7, 2.7 rad/s
    "table_6_3_case2": {"num": (6.21,), "den": (1.0, 3.55, 7.26), "delay_s": 0.42, "sse": 224.0,
                        "damping": 0.7, "natural_frequency": 2.7},
    # Table 6.1 case 5 and Table 6.3 case 5 (the selected third-order models), SSE only
    "table_6_1_case5_sse": 336.0,
    "table_6_3_case5_sse": 149.0,
    # Section 6.1: estimated delays in the ten tests ranged 0.36-0.44 s
    "delay_range_s": (0.36, 0.44),
    # Tables 6.8/6.10 (throttle) and 6.9/6.11 (speed) per speed band: delay, gain K = b2/a2,
    # damping, natural frequency (Table 6.11 last w_n printed 1.442; sqrt(a2) = 2.447)
    "bands_rpm": ((1200, 1400), (1400, 1600), (1600, 1800), (1800, 2000), (2000, 2200)),
    "table_6_8_delay_s": (0.42, 0.46, 0.48, 0.48, 0.52),
    "table_6_10_gain": (1.23, 1.26, 1.30, 1.28, 1.34),
    "table_6_10_damping": (0.890, 0.885, 0.882, 0.875, 0.830),
    "table_6_10_wn": (2.069, 2.061, 2.051, 2.044, 1.997),
    "table_6_9_delay_s": (0.38, 0.42, 0.44, 0.46, 0.46),
    "table_6_11_gain": (0.85, 0.87, 0.89, 1.11, 1.20),
    "table_6_11_damping": (0.611, 0.666, 0.672, 0.786, 0.803),
    "table_6_11_wn": (2.659, 2.624, 2.619, 2.501, 2.447),
    # Eqs 6.23-6.24: models identified with the 6.5 rad/s prefilter (Sec 6.6); delay not
    # printed -- the 0.40 s of the continuously adapted second-order model (Sec 6.3) is assumed
    "eq_6_23": {"num": (8.80, 55.30), "den": (1.0, 9.10, 47.25), "delay_s": 0.40},
    "eq_6_24": {"num": (39.94, 50.10), "den": (1.0, 14.52, 61.10), "delay_s": 0.40},
}

#: The engine's identification fingerprint (what the cell is calibrated to and checked
#: against, :func:`tuken.ident.calibration.fingerprint`), from the open-loop identification
#: results only: Tables 6.1-6.4 and B.1-B.2 at idle, Tables 6.8-6.9 in the speed bands.
#: The printed poles and second-order tests are read from :mod:`tuken.reference`.
FINGERPRINT = {
    # Tables B.1/B.2: models 2 or 3 won 8 of the 10 tests on each path, model 5 two, model 6 none
    "models_2_3_min_share": 0.6,
    "model_6_max_share": 0.1,
    # Section 6.1 and Tables B.1/B.2: the identified delays ranged 0.36-0.44 s
    "delay_range_s": (0.36, 0.44),
    "delay_min_share": 0.8,
    # Tables B.1/B.2: SSE of the selected (mostly second-order) models; the cell's model-2 SSE
    # must lie within half to twice this range
    "model2_sse_printed": {"throttle": (316.0, 393.0), "speed": (149.0, 288.0)},
    "sse_factor": 2.0,
    # Tables 6.8/6.9: the band models are model 3 (b_1 s + b_2)/(s^2 + a_1 s + a_2) in all five bands
    "band_model": 3,
}

#: parameters adjusted by :func:`calibrate`, with (lower, upper) bounds in their units
FREE_PARAMETERS = {
    "act_latency_s": (0.0, 0.30),
    "gov_beta_ns_m": (130.0, 3000.0),
    "injection_lag_s": (0.0, 0.20),
    "gov_kl_n_in": (10.0, 600.0),
    "gov_km_mm3_m": (1500.0, 60000.0),
    "gov_lam": (0.0, 0.3),
    "dyno_kp_ftlb_rpm": (0.2, 30.0),
    "dyno_ki_ftlb_rpms": (0.3, 150.0),
    "dyno_tau_c_s": (0.005, 0.6),
    "dyno_tau_r_s": (0.02, 3.0),
    "dyno_ref_delay_s": (0.0, 0.5),
}

IDLE_RPM = 1200.0
SPEED_STEP_RPM = 100.0
THROTTLE_STEP = 100


def band_speeds() -> tuple[float, ...]:
    """Centre speeds of the five gain-scheduling bands of Section 4.4.2.

    Returns
    -------
    tuple of float
        rpm.
    """
    return tuple(0.5 * (a + b) for a, b in TARGETS["bands_rpm"])


# --------------------------------------------------------------------------------------
# fast noise-free records and static gains (used inside the fit)
# --------------------------------------------------------------------------------------
def step_records(params: PlantParameters, prefilter_rad_s: float = 1.45, rpm: float = IDLE_RPM,
                 noise: bool = False, seed: int = 0, settle_s: float = 1.0):
    """Throttle and speed step records of the plant trimmed at zero torque (the fast path of the fit).

    The operating points follow ``IDENT``: the throttle test runs at reference
    ``rpm + 100``; the speed test steps the reference from ``rpm + 100`` to ``rpm`` after
    sample 250.  The full procedure with noise, converter and the START/IDENT torque
    adjustment is ``SimulatedTestCell.step_tests``.

    Parameters
    ----------
    params : PlantParameters
    prefilter_rad_s : float
        Torque prefilter (rad/s).
    rpm : float
        Base speed (rpm).
    noise : bool
        Add the plant's measurement and combustion noise.
    seed : int
        Noise seed.
    settle_s : float
        Time at the trimmed point before the record (s).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        500 prefiltered load-torque samples each (ft-lb, true filter output, no converter).
    """
    out = []
    for kind in ("throttle", "speed"):
        p = EngineDynoPlant(params, prefilter_rad_s=prefilter_rad_s, seed=seed, noise=noise)
        p.trim(rpm + SPEED_STEP_RPM, 0.0)
        p.advance(settle_s)
        y = np.empty(500)
        for j in range(500):
            y[j] = p.tq_meas
            if j == 249:
                if kind == "throttle":
                    p.command_steps(THROTTLE_STEP)
                else:
                    p.set_speed_reference(rpm)
            p.step()
        out.append(y)
    return out[0], out[1]


def static_gains(params: PlantParameters, rpm: float) -> tuple[float, float]:
    """Steady-state throttle and speed gains at zero torque, from the static model.

    The throttle gain is the load-torque change for +100 steps at fixed speed, /100; the
    speed gain is the change for a -100 rpm speed change at fixed lever, /100 (the sign
    convention of ``IDENT``'s downward speed step).

    Parameters
    ----------
    params : PlantParameters
    rpm : float
        Operating speed (rpm).

    Returns
    -------
    (float, float)
        ft-lb per step and ft-lb per rpm.
    """
    p = EngineDynoPlant(params, noise=False)
    s = p.trim(rpm, 0.0)
    kt = (p.steady_torque(p.wset, s + 100) - p.steady_torque(p.wset, s)) / 100.0
    ks = (p.steady_torque(p.wset - 100, s) - p.steady_torque(p.wset, s)) / 100.0
    return kt, ks


def save_calibration(par: PlantParameters, report, info: dict, path=None) -> str:
    """Write the calibrated parameters (and the achieved table) as JSON.

    Parameters
    ----------
    par : PlantParameters
        The calibrated parameters.
    report : object with ``as_dict()``, or None
        The :class:`tuken.ident.calibration.CalibrationReport` of the check (its ``rows``).
    info : dict
        What the fit reports of itself (cost, evaluations, seconds).
    path : str, optional
        Default ``tuken/data/cell_calibrated.json``.

    Returns
    -------
    str
        The path written.
    """
    if path is None:
        path = str(resources.files("tuken.data").joinpath("cell_calibrated.json"))
    doc = {"description": "Calibrated physical parameters of the simulated test cell (tuken.plant.calibrate). "
                          "Units in the parameter names.",
           "parameters": par.as_dict(), "fit": info,
           "achieved": None if report is None else report.as_dict()["rows"]}
    with open(path, "w") as f:
        json.dump(doc, f, indent=1, default=float)
        f.write("\n")
    return path
