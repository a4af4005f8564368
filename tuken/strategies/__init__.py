"""The four control strategies of Chapter 6 (plus the zero-cancelling one-shot variant).

=====================  ==============================================  ===========
name                   class                                           dissertation
=====================  ==============================================  ===========
``one-shot``           :class:`OneShot` (no zero cancellation)         6.1, Table 6.5
``one-shot-cancel``    :class:`OneShot` ``(cancel_zeros=True)``        6.1, Table 6.6
``gain-scheduling``    :class:`GainScheduling`                         6.2, Table 6.7
``adaptive``           :class:`AdaptiveRegulator`                      6.3, Table 6.12
``fixed``              :class:`FixedController`                        6.5/6.6, Table 6.13
=====================  ==============================================  ===========

Every strategy has the interface of :class:`tuken.strategies.base.Strategy`:
``prepare(cell, rng)``, ``begin(torque0, speed0)``, ``control(sample, r, de, u_prev)``
and ``observe(sample, u, de)``; :func:`tuken.run.run_cycle` drives them.
"""
from tuken.cell import Measurement as Sample  # the former name of the read passed to control()

from .adaptive import AdaptiveRegulator
from .base import (
    STRATEGY_NAMES,
    Action,
    ActuatorLimits,
    RSTLaw,
    Strategy,
    Timing,
    control_timing,
    interp_poly_sets,
)
from .config import CONFIGS, StrategyConfig, get_config, listing_observer
from .fixed import FixedController
from .oneshot import ALL_MODELS, DEFAULT_MODELS, OneShot, OneShotDesign, design_from_models, identify_cell
from .scheduling import GainScheduling

__all__ = ["Action", "ActuatorLimits", "RSTLaw", "STRATEGY_NAMES", "Sample", "Strategy", "Timing",
           "control_timing", "interp_poly_sets", "OneShot", "OneShotDesign", "design_from_models",
           "identify_cell", "ALL_MODELS", "DEFAULT_MODELS", "CONFIGS", "StrategyConfig", "get_config", "listing_observer", "FixedController", "GainScheduling", "AdaptiveRegulator", "make_strategy"]


def make_strategy(name: str, **options) -> Strategy:
    """A fresh strategy by its CLI name (see the table above).

    Parameters
    ----------
    name : str
        ``"one-shot"``, ``"one-shot-cancel"``, ``"gain-scheduling"``, ``"adaptive"`` or ``"fixed"``.
    **options
        Keyword arguments of the class (``config``, ``tau``, ``models``, ...).

    Returns
    -------
    Strategy
        Unprepared.

    Raises
    ------
    ValueError
        For an unknown name.
    """
    if name == "one-shot":
        return OneShot(cancel_zeros=False, **options)
    if name == "one-shot-cancel":
        return OneShot(cancel_zeros=True, **options)
    if name == "gain-scheduling":
        return GainScheduling(**options)
    if name == "adaptive":
        return AdaptiveRegulator(**options)
    if name == "fixed":
        return FixedController(**options)
    raise ValueError(f"unknown strategy {name!r}; choose one of {', '.join(STRATEGY_NAMES)}")
