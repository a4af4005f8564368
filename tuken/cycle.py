"""The EPA heavy-duty transient cycle: schedule loading, engine description, denormalisation.

Dissertation Section 5.1 (Eq 5.1, Figure 5.1) and the start of ``PROGRAM ONESHOT``
(Appendix C.1, loops 999/998/994).

The normalised schedule is 1199 one-second records of speed and torque in per cent.  The
shipped file is a *reconstruction* of the EPA "Engine Dynamometer Schedule for Heavy-Duty
Diesel Engines" recovered from public test-cell logs (see ``tuken/data/hd_ftp_reconstructed.SOURCE.md``);
the official CFR table can be loaded instead when a user has it.

Units follow the dissertation: rpm, ft-lb, brake horsepower (bhp), bhp-hr.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .schedule import (  # noqa: F401  (the schedule file and its limits, re-exported)
    MAX_GAP_S,
    MAX_SCHEDULE_BYTES,
    N_RECORDS,
    SHIPPED_SCHEDULE,
    SPEED_PCT_RANGE,
    TORQUE_PCT_RANGE,
    CycleFileError,
    Schedule,
    load_schedule,
)

__all__ = [
    "CycleFileError",
    "Schedule",
    "StepTorqueMap",
    "LinearTorqueMap",
    "EngineSpec",
    "JOHN_DEERE_4276T",
    "ReferenceCycle",
    "load_schedule",
    "denormalize",
    "engine_torque_from_load",
    "positive_work_bhp_hr",
    "FTLB_RPM_PER_BHP",
    "N_RECORDS",
]

#: ft-lb * rpm per brake horsepower: P[bhp] = T[ft-lb] * N[rpm] / 5252.
FTLB_RPM_PER_BHP = 5252.0
# --------------------------------------------------------------------------------------
# the engine
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StepTorqueMap:
    """Maximum torque as a step function of speed, the way ``PROGRAM ONESHOT`` stores it.

    ``bounds_rpm[i]`` is an upper speed bound and ``ftlb_per_pct[i]`` the ft-lb per torque per
    cent below it; ``above_ftlb_per_pct`` applies at and above the last bound.  Maximum torque is
    100 times the factor.
    """

    bounds_rpm: tuple[float, ...]
    ftlb_per_pct: tuple[float, ...]
    above_ftlb_per_pct: float

    def __post_init__(self):
        if len(self.bounds_rpm) != len(self.ftlb_per_pct):
            raise ValueError("bounds_rpm and ftlb_per_pct must have the same length")
        if any(b2 <= b1 for b1, b2 in zip(self.bounds_rpm, self.bounds_rpm[1:])):
            raise ValueError("bounds_rpm must increase")

    def factor(self, rpm) -> np.ndarray:
        """ft-lb per per cent of torque at a speed (``PROGRAM ONESHOT``'s step table).

        Parameters
        ----------
        rpm : float or array_like
            Engine speed (rpm).

        Returns
        -------
        numpy.ndarray
        """
        rpm = np.asarray(rpm, dtype=float)
        idx = np.searchsorted(np.asarray(self.bounds_rpm), rpm, side="right")
        table = np.append(np.asarray(self.ftlb_per_pct), self.above_ftlb_per_pct)
        return table[idx]

    def max_torque_ftlb(self, rpm) -> np.ndarray:
        """Maximum (100 %) torque at a speed.

        Parameters
        ----------
        rpm : float or array_like
            Engine speed (rpm).

        Returns
        -------
        numpy.ndarray
            ft-lb.
        """
        return 100.0 * self.factor(rpm)

    @property
    def peak_ftlb(self) -> float:
        """Largest torque on the map (ft-lb)."""
        return 100.0 * max(max(self.ftlb_per_pct), self.above_ftlb_per_pct)

    def peak_power_bhp(self, lo_rpm: float, hi_rpm: float) -> float:
        """Largest ``T*N/5252`` over a speed range (the supremum at each step's upper edge).

        Parameters
        ----------
        lo_rpm, hi_rpm : float
            The range (rpm).

        Returns
        -------
        float
            bhp.
        """
        edges = [lo_rpm, hi_rpm] + [b for b in self.bounds_rpm if lo_rpm < b <= hi_rpm]
        best = 0.0
        for e in edges:
            # the step below e extends up to (but not including) e
            f_below = self.factor(np.nextafter(e, -np.inf))
            best = max(best, float(100.0 * f_below * e / FTLB_RPM_PER_BHP))
        return best


@dataclass(frozen=True)
class LinearTorqueMap:
    """Maximum torque interpolated linearly between measured map points (rpm, ft-lb)."""

    rpm: tuple[float, ...]
    torque_ftlb: tuple[float, ...]

    def __post_init__(self):
        if len(self.rpm) != len(self.torque_ftlb) or len(self.rpm) < 2:
            raise ValueError("a torque map needs at least two (rpm, ft-lb) points")
        if any(b <= a for a, b in zip(self.rpm, self.rpm[1:])):
            raise ValueError("map speeds must increase")

    def max_torque_ftlb(self, rpm) -> np.ndarray:
        """Maximum (100 %) torque at a speed, interpolated linearly between the map points.

        Parameters
        ----------
        rpm : float or array_like
            Engine speed (rpm).

        Returns
        -------
        numpy.ndarray
            ft-lb.
        """
        return np.interp(np.asarray(rpm, dtype=float), self.rpm, self.torque_ftlb)

    def factor(self, rpm) -> np.ndarray:
        """ft-lb per per cent of torque at a speed.

        Parameters
        ----------
        rpm : float or array_like
            Engine speed (rpm).

        Returns
        -------
        numpy.ndarray
        """
        return self.max_torque_ftlb(rpm) / 100.0

    @property
    def peak_ftlb(self) -> float:
        return float(max(self.torque_ftlb))

    def peak_power_bhp(self, lo_rpm: float, hi_rpm: float) -> float:
        """Largest ``T*N/5252`` over a speed range (on a 2001-point grid).

        Parameters
        ----------
        lo_rpm, hi_rpm : float
            The range (rpm).

        Returns
        -------
        float
            bhp.
        """
        n = np.linspace(lo_rpm, hi_rpm, 2001)
        return float(np.max(self.max_torque_ftlb(n) * n / FTLB_RPM_PER_BHP))


@dataclass(frozen=True)
class EngineSpec:
    """What the cycle needs to know about an engine and its dynamometer.

    Attributes
    ----------
    name
    idle_rpm : curb idle speed (0 % speed)
    rated_rpm : measured rated speed (100 % speed); Eq 5.1
    torque_map : maximum-torque curve used to unnormalise torque
    motoring_ftlb : torque used for closed-rack motoring records (the listing's rule: one value)
    motoring_idle_ftlb, motoring_rated_ftlb : motoring torques at idle and rated speed for the EPA
        rule of Section 5.1 (linear interpolation between them); ``None`` when not measured
    inertia_ftlb_per_rpm : coefficient on the central speed difference N[j+1]-N[j-1] (rpm over 2 s)
        that turns engine torque into the load-torque reference (``PROGRAM ONESHOT`` loop 994)
    max_power_bhp : the engine's rated maximum power (spec sheet)
    """

    name: str
    idle_rpm: float
    rated_rpm: float
    torque_map: StepTorqueMap | LinearTorqueMap
    motoring_ftlb: float
    inertia_ftlb_per_rpm: float
    max_power_bhp: float
    motoring_idle_ftlb: float | None = None
    motoring_rated_ftlb: float | None = None

    def __post_init__(self):
        if not self.rated_rpm > self.idle_rpm > 0:
            raise ValueError("need rated_rpm > idle_rpm > 0")
        if self.inertia_ftlb_per_rpm < 0:
            raise ValueError("inertia coefficient must not be negative")

    @property
    def rpm_per_pct(self) -> float:
        """Speed per cent of the normalised schedule (9 rpm for the John Deere engine)."""
        return (self.rated_rpm - self.idle_rpm) / 100.0

    @property
    def max_map_torque_ftlb(self) -> float:
        """Maximum torque on the map (the base of Table 5.1's 13 % SE limit, footnote b)."""
        return self.torque_map.peak_ftlb

    @property
    def max_map_power_bhp(self) -> float:
        """Maximum of T_max(N)*N/5252 between idle and 112 % speed, from the torque map."""
        return self.torque_map.peak_power_bhp(self.idle_rpm, self.idle_rpm + 112 * self.rpm_per_pct)

    @property
    def inertia_slug_ft2(self) -> float:
        """Combined engine+dyno inertia J implied by the inertia coefficient.

        T = J * dω/dt with dω/dt ≈ (2π/60) (N[j+1]-N[j-1]) / 2 s, so
        coefficient = J * 2π/60 / 2 and J = coefficient * 60 / π  (lbf·ft·s² = slug·ft²).
        """
        return self.inertia_ftlb_per_rpm * 60.0 / math.pi

    def speed_rpm(self, speed_pct) -> np.ndarray:
        """Eq 5.1: actual speed from per cent speed.

        Parameters
        ----------
        speed_pct : float or array_like
            Per cent of (rated - idle) above idle.

        Returns
        -------
        numpy.ndarray
            rpm.
        """
        return self.idle_rpm + np.asarray(speed_pct, dtype=float) * self.rpm_per_pct

    def max_torque_ftlb(self, rpm) -> np.ndarray:
        """Maximum torque of the engine's map at a speed.

        Parameters
        ----------
        rpm : float or array_like
            Engine speed (rpm).

        Returns
        -------
        numpy.ndarray
            ft-lb.
        """
        return self.torque_map.max_torque_ftlb(rpm)

    def epa_motoring_ftlb(self, rpm) -> np.ndarray:
        """Section 5.1: motoring torque interpolated linearly between idle and rated speed.

        Parameters
        ----------
        rpm : float or array_like
            Engine speed (rpm).

        Returns
        -------
        numpy.ndarray
            ft-lb (negative).

        Raises
        ------
        ValueError
            If the engine has no motoring torques at idle and rated speed.
        """
        if self.motoring_idle_ftlb is None or self.motoring_rated_ftlb is None:
            raise ValueError(
                f"engine {self.name!r} has no motoring torques at idle and rated speed; "
                "give motoring_idle_ftlb and motoring_rated_ftlb (dataclasses.replace) to use the EPA rule")
        rpm = np.asarray(rpm, dtype=float)
        frac = (rpm - self.idle_rpm) / (self.rated_rpm - self.idle_rpm)
        return self.motoring_idle_ftlb + frac * (self.motoring_rated_ftlb - self.motoring_idle_ftlb)


#: The John Deere 4276T turbocharged diesel and GE TLC-2544 dynamometer of the dissertation
#: (Table 3.1 and ``PROGRAM ONESHOT``): idle 1200 rpm, 9 rpm per per cent (rated 2100 rpm), the
#: listing's step torque map (2.15 ft-lb per per cent below 1400 rpm ... 1.30 above 2200 rpm),
#: closed-rack motoring at -20 ft-lb, inertia coefficient 0.2748081 ft-lb per rpm of central
#: difference, and the 78 bhp maximum power of Table 3.1.  The map's peak is 215 ft-lb although
#: Table 3.1 states 230 ft-lb at 1500 rpm (see the book's errata page); Table 5.1's 28.0 ft-lb SE
#: limit is 13 % of the map's 215 ft-lb.
JOHN_DEERE_4276T = EngineSpec(
    name="John Deere 4276T / GE TLC-2544",
    idle_rpm=1200.0,
    rated_rpm=2100.0,
    torque_map=StepTorqueMap(
        bounds_rpm=(1400.0, 1700.0, 1900.0, 2100.0, 2150.0, 2175.0, 2190.0, 2200.0),
        ftlb_per_pct=(2.15, 2.05, 2.0, 1.9, 1.8, 1.7, 1.55, 1.40),
        above_ftlb_per_pct=1.30,
    ),
    motoring_ftlb=-20.0,
    inertia_ftlb_per_rpm=0.2748081,
    max_power_bhp=78.0,
)


# --------------------------------------------------------------------------------------
# the denormalised cycle
# --------------------------------------------------------------------------------------
def positive_work_bhp_hr(time_s, speed_rpm, torque_ftlb) -> float:
    """Positive brake work: the sum of ``max(0, T*N/5252)`` over the records times ``dt/3600``.

    Records are assumed equally spaced (the step is taken from ``time_s``); this is the rectangle
    rule the dissertation's 5.46 bhp-hr implies (the cycle starts and ends at zero power, so the
    trapezoid rule gives the same number).

    Parameters
    ----------
    time_s : array_like
        Record times (s).
    speed_rpm, torque_ftlb : array_like
        Speed (rpm) and engine torque (ft-lb) per record.

    Returns
    -------
    float
        bhp-hr.

    Raises
    ------
    ValueError
        With fewer than two records, or times that do not increase (reversed or repeated
        times would give a negative or zero work).
    """
    t = np.asarray(time_s, dtype=float)
    if t.size < 2:
        raise ValueError("need at least two records to integrate work")
    d = np.diff(t)
    if not np.all(d > 0):
        k = int(np.argmax(~(d > 0)))
        raise ValueError(f"time_s must increase: record {k + 1} is at {t[k + 1]!r} s after {t[k]!r} s")
    dt = float(np.median(d))
    power = np.asarray(speed_rpm, dtype=float) * np.asarray(torque_ftlb, dtype=float) / FTLB_RPM_PER_BHP
    return float(np.sum(np.clip(power, 0.0, None)) * dt / 3600.0)


@dataclass(frozen=True, eq=False)
class ReferenceCycle:
    """The cycle in engine units.

    Attributes
    ----------
    time_s : seconds, 1 .. n
    speed_rpm : reference speed (Eq 5.1)
    torque_ftlb : reference engine torque (motoring records at the motoring torque)
    load_torque_ftlb : the load-torque reference the torque controller tracks: engine torque less
        the inertia torque (Section 3.6, approach 2; ``PROGRAM ONESHOT`` loop 994)
    motoring : closed-rack motoring records
    engine : the EngineSpec used
    """

    time_s: np.ndarray
    speed_rpm: np.ndarray
    torque_ftlb: np.ndarray
    load_torque_ftlb: np.ndarray
    motoring: np.ndarray
    engine: EngineSpec
    schedule: Schedule | None = None

    def __len__(self) -> int:
        return int(self.time_s.size)

    @property
    def power_bhp(self) -> np.ndarray:
        return self.speed_rpm * self.torque_ftlb / FTLB_RPM_PER_BHP

    def reference_work_bhp_hr(self) -> float:
        """Positive reference work (Section 5.1 states 5.46 bhp-hr for the John Deere engine).

        Returns
        -------
        float
            bhp-hr.
        """
        return positive_work_bhp_hr(self.time_s, self.speed_rpm, self.torque_ftlb)

    def summary(self) -> dict:
        """Records, duration, motoring records, speed and torque ranges and the reference work.

        Returns
        -------
        dict
        """
        return {
            "engine": self.engine.name,
            "records": len(self),
            "duration_s": float(len(self)),
            "motoring_records": int(self.motoring.sum()),
            "speed_rpm_range": (float(self.speed_rpm.min()), float(self.speed_rpm.max())),
            "torque_ftlb_range": (float(self.torque_ftlb.min()), float(self.torque_ftlb.max())),
            "reference_work_bhp_hr": self.reference_work_bhp_hr(),
        }

    def segment(self, start_s: float, stop_s: float) -> ReferenceCycle:
        """A shortened cycle for quick runs.

        Parameters
        ----------
        start_s, stop_s : float
            The records with ``start_s <= time_s < stop_s``.

        Returns
        -------
        ReferenceCycle

        Raises
        ------
        ValueError
            If no record lies in the range.
        """
        sel = (self.time_s >= start_s) & (self.time_s < stop_s)
        if not sel.any():
            raise ValueError(f"no records in [{start_s}, {stop_s})")
        return ReferenceCycle(self.time_s[sel], self.speed_rpm[sel], self.torque_ftlb[sel],
                              self.load_torque_ftlb[sel], self.motoring[sel], self.engine, None)

    def plot(self):
        """Figure 5.1 in engine units: reference speed, engine torque and load-torque reference.

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
        axes[0].plot(self.time_s, self.speed_rpm, lw=0.8)
        axes[0].set_ylabel("speed (rpm)")
        axes[1].plot(self.time_s, self.torque_ftlb, lw=0.8, color="C1", label="engine torque")
        axes[1].plot(self.time_s, self.load_torque_ftlb, lw=0.6, color="C2", alpha=0.8,
                     label="load-torque reference")
        axes[1].set_ylabel("torque (ft-lb)")
        axes[1].set_xlabel("time (s)")
        axes[1].legend(loc="upper right", fontsize=8)
        axes[0].set_title(f"Reference cycle for the {self.engine.name}")
        for a in axes:
            a.grid(True, alpha=0.3)
        fig.tight_layout()
        return fig


def _inertia_correction(speed_rpm: np.ndarray, torque: np.ndarray, coeff: float, rule: str,
                        skip: np.ndarray) -> np.ndarray:
    """Inertia torque coeff*(N[j+1]-N[j-1]) for the interior records, zero elsewhere.

    rule="listing": as ``PROGRAM ONESHOT`` loop 994, no correction where N[j+1] == N[j] (even if
    N[j-1] differs) and none on motoring records; rule="central": wherever the central difference
    is non-zero, except on motoring records.
    """
    n = speed_rpm.size
    corr = np.zeros(n)
    if n < 3:
        return corr
    central = speed_rpm[2:] - speed_rpm[:-2]
    apply = ~skip[1:-1]
    if rule == "listing":
        apply &= speed_rpm[2:] != speed_rpm[1:-1]
    elif rule != "central":
        raise ValueError(f"unknown inertia rule {rule!r} (use 'listing' or 'central')")
    corr[1:-1] = np.where(apply, coeff * central, 0.0)
    return corr


def denormalize(schedule: Schedule | None = None, engine: EngineSpec = JOHN_DEERE_4276T, *,
                motoring: str = "listing", inertia_rule: str = "listing") -> ReferenceCycle:
    """Turn a normalised schedule into the reference cycle of one engine.

    Speed by Eq 5.1; torque as per cent of the engine's maximum torque at the *reference* speed;
    closed-rack motoring records at ``engine.motoring_ftlb`` or at the EPA interpolation between
    idle and rated motoring torque (Section 5.1).  The load-torque reference subtracts the inertia
    torque ``engine.inertia_ftlb_per_rpm * (N[j+1] - N[j-1])`` (loop 994 of ``PROGRAM ONESHOT``).
    The listing sets the motoring torque for any record whose scaled torque is negative; in the
    normalised table only the "M" records are negative, so the two are the same here.

    Parameters
    ----------
    schedule : Schedule, optional
        Default: the shipped schedule (:func:`load_schedule`).
    engine : EngineSpec
        Default the John Deere 4276T.
    motoring : str
        ``"listing"`` (the listing's -20 ft-lb) or ``"epa"``.
    inertia_rule : str
        ``"listing"`` (the listing's skip rule) or ``"central"`` (a plain central difference).

    Returns
    -------
    ReferenceCycle

    Raises
    ------
    ValueError
        For an unknown rule.
    """
    if schedule is None:
        schedule = load_schedule()
    speed = engine.speed_rpm(schedule.speed_pct)
    factor = engine.torque_map.factor(speed)
    torque = np.where(schedule.motoring, 0.0, np.nan_to_num(schedule.torque_pct)) * factor
    if motoring == "listing":
        mot_t = np.full_like(speed, engine.motoring_ftlb)
    elif motoring == "epa":
        mot_t = engine.epa_motoring_ftlb(speed)
    else:
        raise ValueError(f"unknown motoring rule {motoring!r} (use 'listing' or 'epa')")
    mot = schedule.motoring | (torque < 0)
    torque = np.where(mot, mot_t, torque)
    load = torque - _inertia_correction(speed, torque, engine.inertia_ftlb_per_rpm, inertia_rule, mot)
    return ReferenceCycle(
        time_s=schedule.time_s.copy(),
        speed_rpm=speed,
        torque_ftlb=torque,
        load_torque_ftlb=load,
        motoring=mot,
        engine=engine,
        schedule=schedule,
    )


def engine_torque_from_load(load_torque_ftlb, speed_rpm, engine: EngineSpec = JOHN_DEERE_4276T, *,
                            reference: ReferenceCycle | None = None) -> np.ndarray:
    """Estimate engine torque from measured load torque and measured speed (1 Hz records).

    The inverse of the load-torque reference: ``T_engine[j] = T_load[j] + c*(N[j+1] - N[j-1])``,
    as ``PROGRAM ONESHOT`` does when it writes its output file (loop 39).

    Parameters
    ----------
    load_torque_ftlb, speed_rpm : array_like
        Measured load torque (ft-lb) and speed (rpm), equal lengths.
    engine : EngineSpec
        Gives the inertia coefficient ``c``.
    reference : ReferenceCycle, optional
        If given, the listing's rule is followed exactly: no correction on records where the
        reference speed does not change forward or the reference is motoring.

    Returns
    -------
    numpy.ndarray
        Engine torque (ft-lb).

    Raises
    ------
    ValueError
        If the lengths differ.
    """
    load = np.asarray(load_torque_ftlb, dtype=float)
    speed = np.asarray(speed_rpm, dtype=float)
    if load.shape != speed.shape:
        raise ValueError("load torque and speed must have the same length")
    n = speed.size
    corr = np.zeros(n)
    if n >= 3:
        central = speed[2:] - speed[:-2]
        apply = np.ones(n - 2, dtype=bool)
        if reference is not None:
            ref = reference.speed_rpm
            if ref.size != n:
                raise ValueError("reference and measurement lengths differ")
            apply &= (ref[2:] != ref[1:-1]) & ~reference.motoring[1:-1]
        corr[1:-1] = np.where(apply, engine.inertia_ftlb_per_rpm * central, 0.0)
    return load + corr
