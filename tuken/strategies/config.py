"""The two named configurations of the Chapter 6 strategies: the listing's and ``"robust"``.

``config="listing"`` (the default of every strategy) is what ``PROGRAM ONESHOT`` and its
subroutines do (Appendix C):

=====================  =========================================  ================================
choice                 ``"listing"`` (default)                    ``"robust"``
=====================  =========================================  ================================
desired time constant  0.30 s (ONESHOT ``design``:                0.25 s (Sections 5.3.1, 6.1)
                       ``tau=exp(-h/0.30)``)
observer zero a_o      the listing's rule: first order           the modified search of
                       ``Ao = z`` (``control1i``); second order  Section 5.3 from a_o = 0 for
                       at the desired pole ``a`` (``control2i``,  every order
                       ``control2ic``); third order the search
                       (``control3i``), or ``a`` with zero
                       cancellation (``control3ic``)
model structures       all six with their delays, least SSE      model 2 only (second order plus
                       (``parest``: first model wins ties)       delay)
control-rate table     ``KDEL``/``FSAMPLE`` as listed, also      the same table, but for delays
                       beyond its last row (5 Hz, ``KDEL = 3``)  beyond 0.64 s ``KDEL`` is the
                                                                  delay rounded to periods
=====================  =========================================  ================================

Why the ``"robust"`` choices differ (what each was chosen for before the listing's was
made the default; ``book/findings/findings_design.md`` F1-F2, ``findings_strategies.md``
S1, S11):

* 0.25 s is the value the text states twice (Sections 5.3.1 and 6.1, Eqs 6.2 and 6.11);
  only 0.30 s reproduces the printed one-shot designs (Eqs 6.3-6.17);
* the search from a_o = 0 is the algorithm Section 5.3 describes for every order; the
  listing hard-codes a_o = a for first- and second-order plants, which Eqs 5.23-5.25 and
  6.3-6.9 need;
* model 2 only: on the physical simulated cell the least-SSE search over all six models
  picks third-order models with a delay traded for a pole, or a pole near s = 0, and those
  designs drive the loop to the actuator stops (finding S11);
* the rounded ``KDEL`` beyond the table keeps the Smith delay equal to the identified one
  for long delays; the listing keeps ``KDEL = 3`` at 5 Hz (0.6 s) for any delay from
  0.58 s up.

The adaptive regulator (``PROGRAM ENGINE``) has one configuration: its listing already
uses 0.25 s, the observer at the desired pole (``control2i``), a fixed model and delay and
a fixed 5-Hz rate.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

__all__ = ["StrategyConfig", "CONFIGS", "get_config", "listing_observer"]


@dataclass(frozen=True)
class StrategyConfig:
    """One named configuration of the one-shot, gain-scheduling and fixed strategies.

    ``tau`` (s), ``observer`` (``"listing"``, ``"search"``, ``"pole"`` or a number),
    ``models`` (PMF structures searched), ``timing`` (``"listing"`` or ``"extended"``,
    see :func:`tuken.strategies.base.control_timing`).
    """
    name: str
    tau: float
    observer: object
    models: tuple
    timing: str

    def resolve(self, tau=None, models=None, observer=None) -> tuple:
        """A strategy's arguments with this configuration's value wherever one is None.

        Parameters
        ----------
        tau : float, optional
            Desired closed-loop time constant (s).
        models : sequence of int, optional
            Candidate model structures.
        observer : float or str, optional
            Observer rule of the pole placement.

        Returns
        -------
        tuple
            ``(tau, models, observer)``.
        """
        return (self.tau if tau is None else tau, self.models if models is None else models,
                self.observer if observer is None else observer)

    def as_dict(self) -> dict:
        """Returns
        -------
        dict
            The fields, ``models`` as a list (JSON-ready).
        """
        d = asdict(self)
        d["models"] = list(self.models)
        return d


CONFIGS = {
    "listing": StrategyConfig("listing", 0.30, "listing", (1, 2, 3, 4, 5, 6), "listing"),
    "robust": StrategyConfig("robust", 0.25, "search", (2,), "extended"),
}


def get_config(config) -> StrategyConfig:
    """A strategy configuration by name.

    Parameters
    ----------
    config : str or StrategyConfig
        ``"listing"`` or ``"robust"`` (:data:`CONFIGS`), or a configuration (returned as it is).

    Returns
    -------
    StrategyConfig

    Raises
    ------
    ValueError
        For an unknown name.
    """
    if isinstance(config, StrategyConfig):
        return config
    try:
        return CONFIGS[config]
    except (KeyError, TypeError):
        raise ValueError(f"config must be one of {', '.join(CONFIGS)}, got {config!r}") from None


def listing_observer(order: int, cancel_zeros: bool):
    """The observer rule of the listing's design routines for a plant of a given order.

    Parameters
    ----------
    order : int
        Order of the plant model.
    cancel_zeros : bool
        Whether the design cancels the plant's zeros.

    Returns
    -------
    float or str
        The ``observer`` argument of :func:`tuken.design.pole_placement`: ``0.0``
        (``Ao = z^l``, ``control1i``) for first order, ``"pole"`` (a_o = a: ``control2i``,
        ``control2ic``, ``control3ic``) for second order and for third order with zero
        cancellation, ``"search"`` (``control3i``) for third order without.
    """
    order = int(order)
    if order <= 1:
        return 0.0
    if order == 2 or cancel_zeros:
        return "pole"
    return "search"
