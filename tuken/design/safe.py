"""Safe controller and safe feedforward (Eqs 5.23-5.25, 5.31) and ENGINE's ``design``.

The adaptive regulator (PROGRAM ENGINE, Appendix C.2) falls back to a pre-designed
controller whenever the estimate is unreasonable. Its inputs, as the listing states
them (these are *inputs*: plant constants and design settings, not results):

* Eq 4.35 continuous model: ``theta = (3.76, 4.34, 5.55, 4.15)`` for
  ``(a1, a2, b_throttle, b_speed)`` of ``b/(s^2 + a1 s + a2) e^{-0.4 s}``;
* ``H=0.2`` s, ``tau=exp(-h/0.25)`` in ENGINE's ``design``;
* the discrete throttle model hard-coded in ENGINE: ``a1=-1.3509, a2=0.4711,
  b1=0.0879, b2=0.0684``.

Finding: those discrete constants are *not* the ZOH of Eq 4.35 at h = 0.2 s. The ZOH
gives ``a1=-1.35114, a2=0.47142, b1=0.08651, b2=0.06731``; the listing's b's are 1.6 %
larger (a numerator of 5.64 instead of 5.55) and its a's correspond to
``s^2 + 3.763 s + 4.338``. The printed safe controller (Eqs 5.23-5.25) and the
denominator of Eq 5.31 follow the listing's constants, so :func:`safe_controller`
defaults to ``source="engine"``; ``source="eq4.35"`` designs from the ZOH of Eq 4.35.

The safe controller is ENGINE's ``control2i``: non-cancelling, with integrator, and the
observer hard-coded at the desired pole (``Ao = (z-a)^2``, ``a = exp(-0.2/0.25)``).

:func:`engine_listing_controller` is something else: the safe controller's constants *as
the listing types them* (``r1 = -0.822`` ... ``t2 = 0.3917``, ``cb2 = 0.050272/b1``), read
from ``tuken/data/engine_safe_controller.json``.  They are given, not reproduced: they run
ENGINE's safe controller as the fixed controller of Sections 6.5-6.6
(:class:`tuken.strategies.FixedController`), and never feed the comparison with the printed
Eqs 5.23-5.25 and 5.31, which :func:`safe_controller` and :func:`safe_feedforward` compute.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from tuken.design._discrete import zoh
from tuken.design.feedforward import FeedforwardDesign, feedforward
from tuken.design.placement import PolePlacementDesign, pole_placement

__all__ = ["ENGINE_THETA", "ENGINE_H", "ENGINE_TAU", "ENGINE_DELAY", "ENGINE_PLANT_Z",
           "safe_plant", "safe_controller", "safe_feedforward", "parameters_reasonable",
           "engine_design", "ListingSafeController", "engine_listing_controller", "ENGINE_LISTING_FILE"]

ENGINE_LISTING_FILE = Path(__file__).resolve().parent.parent / "data" / "engine_safe_controller.json"
"""The safe controller's constants as PROGRAM ENGINE types them (listing input data)."""

ENGINE_THETA = (3.76, 4.34, 5.55, 4.15)
"""Eq 4.35 / ENGINE fallback ``theta``: (a1, a2, throttle gain, speed gain) in s-domain."""
ENGINE_H = 0.2
"""ENGINE sampling period [s]."""
ENGINE_TAU = 0.25
"""ENGINE ``design``: ``tau=exp(-h/0.25)``, i.e. closed-loop time constant 0.25 s."""
ENGINE_DELAY = 0.4
"""Eq 4.35 delay [s] (two samples at 0.2 s)."""
ENGINE_PLANT_Z = {"b": (0.0879, 0.0684), "a": (1.0, -1.3509, 0.4711)}
"""Discrete throttle-torque model hard-coded in PROGRAM ENGINE (listing input)."""


def safe_plant(source: str = "engine"):
    """Throttle-torque model ``(b, a)`` used by the safe design.

    ``"engine"``: the constants hard-coded in PROGRAM ENGINE; ``"eq4.35"``: ZOH of Eq 4.35
    at ``ENGINE_H``.

    Parameters
    ----------
    source : {"engine", "eq4.35"}
        The listing's hard-coded discrete plant, or the ZOH of Eq 4.35.

    Returns
    -------
    b, a : ndarray
        B(z) and monic A(z), descending powers of z.

    Raises
    ------
    ValueError
        Unknown ``source``.

    Examples
    --------
    >>> b, a = safe_plant()
    >>> b, a
    (array([0.0879, 0.0684]), array([ 1.    , -1.3509,  0.4711]))
    >>> np.round(safe_plant("eq4.35")[0], 5)
    array([0.08651, 0.06731])
    """
    if source == "engine":
        return np.array(ENGINE_PLANT_Z["b"]), np.array(ENGINE_PLANT_Z["a"])
    if source == "eq4.35":
        a1, a2, kp, _ = ENGINE_THETA
        return zoh([kp], [1.0, a1, a2], ENGINE_H)
    raise ValueError(f"source must be 'engine' or 'eq4.35', got {source!r}")


def safe_controller(source: str = "engine", tau: float = ENGINE_TAU,
                    h: float = ENGINE_H) -> PolePlacementDesign:
    """The safe controller of Eqs 5.23-5.25 (ENGINE ``control2i`` on the fallback plant).

    Non-cancelling, integrator, observer at the desired pole ``a = exp(-h/tau)``.

    Parameters
    ----------
    source : {"engine", "eq4.35"}
        The listing's hard-coded discrete plant, or the ZOH of Eq 4.35.

    tau : float
        Desired closed-loop time constant [s].
    h : float
        Sampling period [s].

    Returns
    -------
    PolePlacementDesign

    Examples
    --------
    >>> d = safe_controller()
    >>> np.round(d.R, 4), np.round(d.S, 4), d.report.implementable
    (array([ 1.    , -0.8219, -0.1781]), array([ 4.2712, -5.5058,  1.8229]), True)
    """
    b, a = safe_plant(source)
    if source == "eq4.35" and h != ENGINE_H:
        a1, a2, kp, _ = ENGINE_THETA
        b, a = zoh([kp], [1.0, a1, a2], h)
    return pole_placement(b, a, h, tau, integrator=True, cancel_zeros=False,
                          observer="pole")


def safe_feedforward(source: str = "engine", h: float = ENGINE_H) -> FeedforwardDesign:
    """Safe feedforward ``Cd = Gd(z)/Gp(z)`` of Eq 5.31 (ENGINE: ``cb=bd/b1, ca1=b2/b1``).

    ``Gd(z)`` is the ZOH of ``4.15/(s^2+3.76s+4.34)``; ``Gp(z)`` is :func:`safe_plant`.
    The common denominator cancels, leaving ``(bd1 z + bd2)/(b1 z + b2)``; the result is
    returned with a monic denominator (``z + b2/b1``), as the listing stores it.

    Parameters
    ----------
    source : {"engine", "eq4.35"}
        The listing's hard-coded discrete plant, or the ZOH of Eq 4.35.

    h : float
        Sampling period [s].

    Returns
    -------
    FeedforwardDesign

    Examples
    --------
    >>> ff = safe_feedforward()
    >>> np.round(ff.num, 4), np.round(ff.den, 4)
    (array([0.736 , 0.5726]), array([1.    , 0.7782]))
    """
    a1, a2, kp, kd = ENGINE_THETA
    bp, ap = safe_plant(source)
    if source == "eq4.35" and h != ENGINE_H:
        bp, ap = zoh([kp], [1.0, a1, a2], h)
    bd, ad = zoh([kd], [1.0, a1, a2], h)
    # ENGINE designs with the shared Eq 4.35 denominator: Cd = Gd/Gp = bd/bp exactly
    return feedforward(([kp], [1.0, a1, a2]), ([kd], [1.0, a1, a2]), h,
                       gp_z=(bp, ad), gd_z=(bd, ad))


def parameters_reasonable(theta, low: float = 2.0, high: float = 7.0,
                          zeta_range=(0.7, 1.2)) -> bool:
    """ENGINE's plausibility test of an estimate ``theta = (a1, a2, bp, bd)`` (Section 5.6).

    Every parameter within ``[low, high]`` and damping ``a1/(2 sqrt(a2))`` within
    ``zeta_range``; otherwise ENGINE resets theta to Eq 4.35.

    Parameters
    ----------
    theta : array_like, shape (4,)
        ``(a1, a2, bp, bd)`` of the MISO model.
    low, high : float
        Range every parameter must lie in.
    zeta_range : (float, float)
        Range of the damping a1 / (2 sqrt(a2)).

    Returns
    -------
    bool

    Examples
    --------
    >>> parameters_reasonable(ENGINE_THETA), parameters_reasonable((3.76, 4.34, 5.55, 9.0))
    (True, False)
    """
    th = np.asarray(theta, float)
    if th.shape != (4,) or not np.all(np.isfinite(th)):
        return False
    if np.any(th < low) or np.any(th > high):
        return False
    zeta = th[0] / (2.0 * math.sqrt(th[1]))
    return bool(zeta_range[0] <= zeta <= zeta_range[1])


def engine_design(theta, h: float = ENGINE_H, tau: float = ENGINE_TAU):
    """ENGINE's ``design`` routine: controller and feedforward for an estimate ``theta``.

    ``theta = (a1, a2, bp, bd)`` of ``bp/(s^2+a1 s+a2)`` and ``bd/(s^2+a1 s+a2)``.
    Discretises both (ZOH), and if the throttle zero ``-b2/b1`` is outside the unit
    circle (``abs(b2/b1) > 1``) returns the safe controller and safe feedforward;
    otherwise ``control2i`` (observer at the desired pole) and ``Cd = (bd1 z+bd2)/(b1 z+b2)``.
    Unreasonable ``theta`` (:func:`parameters_reasonable`) is replaced by Eq 4.35 first,
    as ENGINE does. Returns ``(design, feedforward, used_safe)``.

    Parameters
    ----------
    theta : array_like, shape (4,)
        ``(a1, a2, bp, bd)`` estimate.
    h : float
        Sampling period [s].
    tau : float
        Desired closed-loop time constant [s].

    Returns
    -------
    design : PolePlacementDesign
    feedforward : FeedforwardDesign
    used_safe : bool
        The safe controller and feedforward were returned.

    Examples
    --------
    >>> des, ff, used_safe = engine_design((3.8, 4.5, 5.0, 4.0))
    >>> used_safe, des.report.implementable, ff.stable
    (False, True, True)
    """
    th = np.asarray(theta, float)
    if not parameters_reasonable(th):
        th = np.array(ENGINE_THETA)
    a1, a2, kp, kd = th
    bp, ap = zoh([kp], [1.0, a1, a2], h)
    bd, ad = zoh([kd], [1.0, a1, a2], h)
    if abs(bp[1] / bp[0]) > 1.0:
        return safe_controller(tau=tau), safe_feedforward(), True
    des = pole_placement(bp, ap, h, tau, integrator=True, cancel_zeros=False,
                         observer="pole")
    ff = feedforward(([kp], [1.0, a1, a2]), ([kd], [1.0, a1, a2]), h,
                     gp_z=(bp, ap), gd_z=(bd, ad), zero_rule="unit_circle")
    return des, ff, False


@dataclass(frozen=True)
class ListingSafeController:
    """PROGRAM ENGINE's safe controller as the listing types it (given, not designed).

    Attributes
    ----------
    R, S, T : tuple of float
        Controller polynomials, descending powers of z (``1, r1, r2``; ``s0, s1, s2``;
        ``t0, t1, t2``).
    b, a : tuple of float
        Smith-predictor model ``(b1 z + b2)/(z^2 + a1 z + a2)``.
    ff_num, ff_den : tuple of float
        Feedforward ``(0.06464 z + 0.050272)/(b1 z + b2)`` (Eq 5.31 as the listing has it).
    h_s : float
        Control period (s): 5 Hz.
    kdel : int
        Smith-predictor delay (control periods): ``Y(JJ-2)``.
    speed_output_period : int
        Period of each second in which the speed reference is sent (``JJ.EQ.8``).
    deadband_counts : float
        A change of ``CON1 + DIS`` below this is not made (``CON1``, ``DIS`` held).
    limits : dict
        ENGINE's actuator position limits and limit-switch window (V) and counts per volt.
    source : str
        Where the constants come from.
    """

    R: tuple
    S: tuple
    T: tuple
    b: tuple
    a: tuple
    ff_num: tuple
    ff_den: tuple
    h_s: float
    kdel: int
    speed_output_period: int
    deadband_counts: float
    limits: dict
    source: str

    def as_dict(self) -> dict:
        """Returns
        -------
        dict
            The constants, JSON-ready.
        """
        return {"R": list(self.R), "S": list(self.S), "T": list(self.T), "b": list(self.b), "a": list(self.a),
                "ff_num": list(self.ff_num), "ff_den": list(self.ff_den), "h_s": self.h_s, "kdel": self.kdel,
                "speed_output_period": self.speed_output_period, "deadband_counts": self.deadband_counts,
                "limits": dict(self.limits), "source": self.source}


@lru_cache(maxsize=1)
def engine_listing_controller() -> ListingSafeController:
    """The safe controller of PROGRAM ENGINE with the listing's own constants.

    Read from :data:`ENGINE_LISTING_FILE` (typed once from Appendix C); the values are the
    listing's (``t2 = 0.3917``, which Eq 5.25 prints as 0.392), not a design.

    Returns
    -------
    ListingSafeController

    Examples
    --------
    >>> c = engine_listing_controller()
    >>> c.T, c.kdel, c.h_s
    ((1.94, -1.744, 0.3917), 2, 0.2)
    """
    d = json.loads(ENGINE_LISTING_FILE.read_text())
    lim = d["actuator_limits"]
    return ListingSafeController(
        R=tuple(d["R"]["coefficients"]), S=tuple(d["S"]["coefficients"]), T=tuple(d["T"]["coefficients"]),
        b=tuple(d["smith_model"]["b"]), a=tuple(d["smith_model"]["a"]),
        ff_num=tuple(d["feedforward"]["num"]), ff_den=tuple(d["feedforward"]["den"]),
        h_s=float(d["h_s"]), kdel=int(d["kdel"]), speed_output_period=int(d["speed_output_period"]),
        deadband_counts=float(d["deadband_counts"]),
        limits={k: float(v) for k, v in lim.items() if k != "listing"}, source=d["source"])
