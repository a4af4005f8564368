"""The physical parameters of the simulated test cell and the shipped calibration.

:mod:`tuken.plant.engine` re-exports :class:`PlantParameters` and :func:`load_calibrated`.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields, replace
from importlib import resources


@dataclass(frozen=True)
class PlantParameters:
    """Physical parameters of the simulated John Deere 4276T / GE TLC-2544 test cell.

    Units are in each name's suffix.  Actuator (Section 3.1, listings): ``act_latency_s``
    microprocessor latency; ``act_v_zero`` sensor voltage at lever position 0 (rack
    closed); ``act_steps_per_in`` (1/8 in = 100 steps, Section 6.1); ``act_max_speed_in_s``
    (15 in/s, Table 3.1); ``act_slew_steps_s`` speed of the ``M+5``/``M-5`` slew.
    Governor (Eqs 3.1-3.4): flyweight mass ``gov_m_kg``, radius ``gov_r0_m`` and its growth
    with valve travel ``gov_lam`` (m/m), drive ratio ``gov_gear``, effective mass
    ``gov_me_kg``, viscous friction ``gov_beta_ns_m``, spring ``gov_k_n_m``, lever constant
    ``gov_kl_n_in``, metering piston area ``gov_area_m2``, transfer-pump constant
    ``gov_kt_pa_s`` (Pa per rad/s), preload ``gov_f0_n``, metering constant
    ``gov_km_mm3_m`` (mm^3/stroke per m), valve travel ``gov_x_max_m``.
    Combustion (Eqs 3.5-3.6): ``ke_ftlb_mm3`` torque per mm^3/stroke, ``firing_delay_scale``
    (1 = Eq 3.5), ``injection_lag_s``, turbocharger ``turbo_fraction`` and ``turbo_tau_s``,
    ``na_full_load_factor`` (full load without turbocharger).  Inertia and friction (Eqs
    3.7-3.8): ``inertia_slugft2`` (5.248 slug-ft^2 = 7.12 kg m^2 from the listing's
    0.2748081), ``friction_b_ftlb_rpm``, ``friction_t0_ftlb``.  Dynamometer controller (Eq
    3.9): ``dyno_kp_ftlb_rpm``, ``dyno_ki_ftlb_rpms``, ``dyno_tau_c_s`` (current loop),
    ``dyno_tau_r_s`` (reference lag), ``dyno_ref_delay_s`` (dead time of the controller's
    reference input).  Measurement: ``torque_noise_ftlb_rthz`` load-cell
    noise density, ``combustion_noise_ftlb`` cycle-to-cycle torque variation (std),
    ``combustion_noise_tau_s``, ``speed_noise_rpm``, ``adc_noise_ftlb`` (std of the white
    noise the torque signal picks up between the prefilter and the converter).
    """

    act_latency_s: float = 0.10
    act_v_zero: float = 4.40
    act_steps_per_in: float = 800.0
    act_max_speed_in_s: float = 15.0
    act_slew_steps_s: float = 25.0
    gov_m_kg: float = 0.40
    gov_r0_m: float = 0.030
    gov_lam: float = 0.05
    gov_gear: float = 0.5
    gov_me_kg: float = 2.0
    gov_beta_ns_m: float = 90.0
    gov_k_n_m: float = 2000.0
    gov_kl_n_in: float = 96.0
    gov_area_m2: float = 1.0e-5
    gov_kt_pa_s: float = 4800.0
    gov_f0_n: float = 24.6
    gov_km_mm3_m: float = 9300.0
    gov_x_max_m: float = 0.015
    ke_ftlb_mm3: float = 2.3
    firing_delay_scale: float = 1.0
    injection_lag_s: float = 0.01
    turbo_fraction: float = 0.10
    turbo_tau_s: float = 1.0
    na_full_load_factor: float = 0.85
    inertia_slugft2: float = 5.248
    friction_b_ftlb_rpm: float = 0.015
    friction_t0_ftlb: float = 15.0
    dyno_kp_ftlb_rpm: float = 3.0
    dyno_ki_ftlb_rpms: float = 12.0
    dyno_tau_c_s: float = 0.05
    dyno_tau_r_s: float = 0.3
    dyno_ref_delay_s: float = 0.0
    torque_noise_ftlb_rthz: float = 1.5
    combustion_noise_ftlb: float = 1.0
    combustion_noise_tau_s: float = 0.1
    speed_noise_rpm: float = 1.0
    adc_noise_ftlb: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"plant parameter {f.name} must be a finite number, got {v!r}")
        positive = ("act_steps_per_in", "act_max_speed_in_s", "act_slew_steps_s", "gov_m_kg", "gov_r0_m",
                    "gov_gear", "gov_me_kg", "gov_beta_ns_m", "gov_k_n_m", "gov_kl_n_in", "gov_km_mm3_m",
                    "gov_x_max_m", "ke_ftlb_mm3", "turbo_tau_s", "inertia_slugft2", "dyno_kp_ftlb_rpm",
                    "dyno_ki_ftlb_rpms", "dyno_tau_c_s", "dyno_tau_r_s", "combustion_noise_tau_s")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ValueError(f"plant parameter {name} must be positive, got {getattr(self, name)!r}")
        for name in ("act_latency_s", "injection_lag_s", "dyno_ref_delay_s", "firing_delay_scale", "torque_noise_ftlb_rthz",
                     "combustion_noise_ftlb", "speed_noise_rpm", "adc_noise_ftlb", "friction_b_ftlb_rpm", "friction_t0_ftlb",
                     "gov_lam", "gov_area_m2", "gov_kt_pa_s"):
            if getattr(self, name) < 0:
                raise ValueError(f"plant parameter {name} must be >= 0, got {getattr(self, name)!r}")
        if not 0 <= self.turbo_fraction < 1 or not 0 < self.na_full_load_factor <= 1:
            raise ValueError("turbo_fraction must lie in [0, 1) and na_full_load_factor in (0, 1]")
        # the governor must stay statically stable up to 3200 rpm
        wg = self.gov_gear * 3200 * 2 * math.pi / 60
        if self.gov_k_n_m - self.gov_m_kg * self.gov_lam * wg * wg <= 0:
            raise ValueError("governor effective stiffness K - m*lam*w_g^2 must stay positive up to 3200 rpm")

    def replace(self, **changes) -> PlantParameters:
        """A copy with some parameters changed (a different engine).

        Parameters
        ----------
        **changes
            Parameter name -> new value.

        Returns
        -------
        PlantParameters
        """
        return replace(self, **changes)

    def as_dict(self) -> dict:
        """Returns
        -------
        dict
            Parameter name -> value (units in the names).
        """
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> PlantParameters:
        """Parameters from a dict (``cell_calibrated.json``'s ``parameters``).

        Parameters
        ----------
        d : dict
            Parameter name -> value.

        Returns
        -------
        PlantParameters

        Raises
        ------
        ValueError
            For an unknown parameter name.
        """
        names = {f.name for f in fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise ValueError(f"unknown plant parameters: {sorted(unknown)}")
        return cls(**{k: float(v) for k, v in d.items()})


def load_calibrated() -> PlantParameters:
    """The calibrated parameters shipped in ``tuken/data/cell_calibrated.json``.

    Falls back to the uncalibrated defaults of :class:`PlantParameters` if the file is
    missing (documented fallback; :func:`tuken.plant.calibrate.save_calibration` writes it).

    Returns
    -------
    PlantParameters
    """
    try:
        text = resources.files("tuken.data").joinpath("cell_calibrated.json").read_text()
    except (FileNotFoundError, ModuleNotFoundError):
        return PlantParameters()
    return PlantParameters.from_dict(json.loads(text)["parameters"])
