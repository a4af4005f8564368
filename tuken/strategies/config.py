"""The two named configurations of the Chapter 6 strategies: the listing's and ``"robust"``.

``config="listing"`` (the default of every strategy) is what ``PROGRAM ONESHOT`` and its
subroutines do (Appendix C):

=====================  =========================================  ================================
choice                 ``"listing"`` (default)                    ``"robust"``
=====================  =========================================  ================================
estimator              ``"pmf-1991"``: ``IDENT``/``parest``/      ``"pmf"``: the core's batch PMF
                       ``tmodel1-6`` to the letter (a candidate   least squares, FOH output
                       with any parameter <= 0 is rejected, delay filters, pre-step mean as
                       grid k = 1..30, baseline y(1), output      baseline, delays from 0 refined
                       zeroed before the delay, ZOH filters, U-D  below the grid; a candidate
                       RLS, SSE over samples 250+k..470)          needs stable poles only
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

Every strategy that identifies (one-shot, gain scheduling, the re-identified fixed controller)
takes its estimator from here (``method=None``); none picks its own.  Gain scheduling has no
printed program: it is ONESHOT's procedure per speed band, with this same configuration.

Why the ``"robust"`` choices differ (what each was chosen for before the listing's was
made the default; ``book/findings/findings_design.md`` F1-F2, ``findings_strategies.md``
S1, S11):

* the ``"pmf"`` estimator accepts a fit with a right-half-plane zero (any sign of the
  numerator), so on a record with dead time it can trade part of the delay for a Pade-like
  zero; the listing's positivity rule makes such a fit impossible;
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

__all__ = ["StrategyConfig", "CONFIGS", "DEFAULT_CONFIG", "get_config", "listing_observer", "configuration_summary"]


@dataclass(frozen=True)
class StrategyConfig:
    """One named configuration of the one-shot, gain-scheduling and fixed strategies.

    ``tau`` (s), ``observer`` (``"listing"``, ``"search"``, ``"pole"`` or a number),
    ``models`` (PMF structures searched), ``timing`` (``"listing"`` or ``"extended"``,
    see :func:`tuken.strategies.base.control_timing`), ``estimator`` (the ``method`` of
    :func:`tuken.ident.identify_step`) and ``ident_options`` (its further keywords, as
    ``(name, value)`` pairs).
    """
    name: str
    tau: float
    observer: object
    models: tuple
    timing: str
    estimator: str = "pmf-1991"
    ident_options: tuple = ()

    def __post_init__(self):
        from tuken.ident import METHODS
        if self.estimator not in METHODS:
            raise ValueError(f"estimator must be one of {', '.join(METHODS)}, got {self.estimator!r}")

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

    def identification(self, method=None, ident_options=None) -> tuple:
        """The estimator and its options, this configuration's wherever an argument is None.

        Parameters
        ----------
        method : str, optional
            Estimator of :func:`tuken.ident.identify_step` (default: :attr:`estimator`).
        ident_options : dict, optional
            Further keywords of ``identify_step``; given ones override the configuration's.

        Returns
        -------
        (str, dict)
            ``(method, options)``.
        """
        opts = dict(self.ident_options)
        opts.update(ident_options or {})
        return (self.estimator if method is None else method), opts

    def as_run(self, **used) -> dict:
        """What a strategy runs: :meth:`as_dict` with the values it actually uses.

        Parameters
        ----------
        **used
            The values in use for any of the fields (``tau``, ``models``, ``observer``,
            ``timing``, ``estimator``, ``ident_options``); None is ignored.

        Returns
        -------
        dict
            :meth:`as_dict` updated with ``used``, plus ``modified``: the names of the fields
            whose value differs from this configuration's (empty when the strategy runs the
            configuration as named).
        """
        d = self.as_dict()
        modified = []
        for k, v in used.items():
            if k not in d:
                raise ValueError(f"{k!r} is not a field of StrategyConfig")
            if v is None:
                continue
            if k == "models":
                v = [int(m) if not isinstance(m, tuple) else list(m) for m in v]
            elif k == "ident_options":
                v = dict(v)
            elif isinstance(v, (int, float)) and not isinstance(v, bool) and k != "observer":
                v = float(v)
            if v != d[k]:
                modified.append(k)
            d[k] = v
        d["modified"] = modified
        return d

    def as_dict(self) -> dict:
        """Returns
        -------
        dict
            The fields, ``models`` as a list and ``ident_options`` as a dict (JSON-ready).
        """
        d = asdict(self)
        d["models"] = list(self.models)
        d["ident_options"] = dict(self.ident_options)
        return d


CONFIGS = {
    "listing": StrategyConfig("listing", 0.30, "listing", (1, 2, 3, 4, 5, 6), "listing", "pmf-1991"),
    "robust": StrategyConfig("robust", 0.25, "search", (2,), "extended", "pmf"),
}


def configuration_summary(cfg: StrategyConfig, **used) -> dict:
    """The ``configuration()`` of a strategy that runs ``cfg`` with the values ``used``.

    Parameters
    ----------
    cfg : StrategyConfig
        The named configuration.
    **used
        The values in use (see :meth:`StrategyConfig.as_run`).

    Returns
    -------
    dict
        ``name``, ``estimator``, ``ident_options``, ``tau_s``, ``observer_rule``, ``models``,
        ``timing``, ``modified``.
    """
    d = cfg.as_run(**used)
    return {"name": d["name"], "estimator": d["estimator"], "ident_options": d["ident_options"],
            "tau_s": d["tau"], "observer_rule": d["observer"], "models": d["models"], "timing": d["timing"],
            "modified": d["modified"]}


#: the configuration every strategy, campaign, widget and CLI path uses unless told otherwise
DEFAULT_CONFIG = "listing"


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
