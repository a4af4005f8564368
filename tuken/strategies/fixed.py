"""The constant-parameter, non-adaptive controller (Sections 6.5 and 6.6).

Tuken et al. [1] designed a conventional digital torque controller -- RST with Smith
predictor and feedforward -- once, off-line, for the engine with the 1.45 rad/s analog
torque prefilter, "with methods similar to the ones explained in this dissertation"
(Section 6.5).  Its coefficients are not printed.  Three stand-ins, by ``model``:

``"engine"`` (the default)
    The closest printed design: the safe controller of ``PROGRAM ENGINE`` (Section 5.3.2,
    Appendix C.2) run as ENGINE runs it, with the listing's own constants
    (:func:`tuken.design.safe.engine_listing_controller`, typed in
    ``tuken/data/engine_safe_controller.json``: R, S, T with ``t2 = 0.3917``, which Eq 5.25
    prints as 0.392; the Smith model ``b = (0.0879, 0.0684)``, ``a = (-1.3509, 0.4711)``
    with ``KDEL = 2``; the Eq 5.31 feedforward ``(0.06464 z + 0.050272)/(0.0879 z +
    0.0684)``; 5 Hz with the speed reference sent in period 2 of each second (``JJ.EQ.8``);
    ENGINE's actuator limits 1.40-4.00 V and limit switches 0.80/4.80 V; and ENGINE's
    deadband: a change of the command below 5 counts is not made, ``CON1`` and ``DIS`` are
    held).  It was designed from Eq 4.35 at 5 Hz for the same engine with the 1.45 rad/s
    prefilter, like the controller of [1].  These constants are given, not reproduced: the
    comparison with Eqs 5.23-5.25 and 5.31 computes them from Eq 4.35
    (:mod:`tuken.design.safe`).  One difference from the listing, as for every strategy:
    Section 5.6's anti-reset windup (``antiwindup=False`` gives the listing's loop, which
    keeps the unlimited ``CON1``).
``"nominal-cell"``
    Re-identified: the one-shot procedure (:class:`~tuken.strategies.oneshot.OneShotDesign`,
    with the configuration's estimator) on the *nominal* simulated cell (prefilter
    1.45 rad/s, its own fixed seed, the same cell model -- ``"physical"`` or
    ``"identified"`` -- as the cell of the test), once per process.
``"eq4.35"``
    ONESHOT's design from the dissertation's nominal model (Eq 4.35:
    ``5.55/(s^2+3.76s+4.34) e^{-0.4s}`` throttle, ``4.15/(...)`` speed) at 0.2 s.

Whichever it is, the controller is then used unchanged on whatever cell the test runs on --
which is the point of Section 6.6: with the 6.5 rad/s prefilter the plant changes, the fixed
controller does not.  ``describe()["fixed_controller"]`` says which one ran.
"""
from __future__ import annotations

from dataclasses import dataclass

from tuken import cell as cells
from tuken.hardware.simulated import default_cell

from .base import ONESHOT_LIMITS, Action, ActuatorLimits
from .config import configuration_summary, get_config
from .oneshot import OneShotDesign, _FixedRSTStrategy, identify_cell

__all__ = ["FixedController", "EQ_4_35", "FIXED_MODELS", "EngineSafeDesign"]

#: the stand-ins for the controller of Tuken et al. [1] (see the module docstring)
FIXED_MODELS = ("engine", "nominal-cell", "eq4.35")

_LABELS = {
    "engine": "PROGRAM ENGINE's safe controller with the listing's constants (Eqs 5.23-5.25, 5.31 as "
              "typed in the listing; KDEL = 2, 5 Hz, ENGINE's limits and 5-count deadband), the stand-in "
              "for the unprinted constant-parameter controller of Tuken et al. [1] (Section 6.5)",
    "nominal-cell": "re-identified: ONESHOT's procedure on the nominal simulated cell (prefilter 1.45 rad/s, "
                    "fixed seed), a stand-in for the controller of Tuken et al. [1]",
    "eq4.35": "ONESHOT's design from Eq 4.35 at 0.2 s, a stand-in for the controller of Tuken et al. [1]",
}


class EngineSafeDesign:
    """ENGINE's safe controller with the listing's constants, in the shape the run-time law
    needs (``R, S, T, b, a, kdel, ff_num, ff_den, fsample``).

    Parameters
    ----------
    constants : tuken.design.safe.ListingSafeController, optional
        Default :func:`tuken.design.safe.engine_listing_controller`.
    """

    def __init__(self, constants=None):
        from tuken.design.safe import engine_listing_controller
        c = engine_listing_controller() if constants is None else constants
        self.constants = c
        self.R, self.S, self.T = list(c.R), list(c.S), list(c.T)
        self.b, self.a = list(c.b), list(c.a)
        self.ff_num, self.ff_den = list(c.ff_num), list(c.ff_den)
        self.kdel, self.h = int(c.kdel), float(c.h_s)
        self.fsample = int(round(1.0 / self.h))
        self.problems: list[str] = []

    def summary(self) -> dict:
        """Returns
        -------
        dict
            The constants, JSON-ready, with ``"given": True`` (typed from the listing, not designed).
        """
        d = self.constants.as_dict()
        d.update(given=True, fsample_hz=self.fsample, problems=[])
        return d


@dataclass(frozen=True)
class _Model:
    num: tuple
    den: tuple
    delay_s: float
    model: int = 2


#: Eq 4.35, the dissertation's nominal two-input model (throttle, speed reference)
EQ_4_35 = (_Model((5.55,), (1.0, 3.76, 4.34), 0.4), _Model((4.15,), (1.0, 3.76, 4.34), 0.4))

_CACHE: dict = {}


class FixedController(_FixedRSTStrategy):
    """The constant-parameter controller of Sections 6.5-6.6 (a stand-in for Tuken et al. [1]).

    Parameters
    ----------
    model : ``"engine"`` (default), ``"nominal-cell"`` or ``"eq4.35"``
        Which stand-in (see the module docstring): ENGINE's safe controller with the
        listing's constants, the re-identified design of the nominal cell, or ONESHOT's
        design from Eq 4.35.
    design_cell : callable, optional
        Factory of the cell to identify on for ``"nominal-cell"`` (default: the simulated
        cell with prefilter 1.45 rad/s and seed ``design_seed``).
    design_seed : int
        Seed of the nominal design cell (the design is "off-line": it does not depend on
        the seed of the test).
    tau, cancel_zeros, models, method, ident_options, observer, config : as for
        :class:`~tuken.strategies.OneShot` (default: the listing's configuration); used
        by ``"nominal-cell"`` and ``"eq4.35"`` only (``"engine"`` designs nothing).
    antiwindup : bool
        Section 5.6's anti-reset windup (True) or the listing's loop (False).
    deadband : float, optional
        ``"engine"``: command changes below this many counts are not made (default
        ENGINE's 5; 0 switches it off).
    """

    limits = ONESHOT_LIMITS

    def __init__(self, model: str = "engine", design_cell=None, design_seed: int = 1991,
                 tau: float | None = None, cancel_zeros: bool = False, antiwindup: bool = True,
                 models=None, method: str | None = None, ident_options: dict | None = None,
                 observer=None, config="listing", deadband: float | None = None):
        super().__init__(antiwindup)
        if model not in FIXED_MODELS:
            raise ValueError(f"model must be one of {', '.join(repr(m) for m in FIXED_MODELS)}, got {model!r}")
        cfg = get_config(config)
        self.config = cfg
        tau, models, observer = cfg.resolve(tau, models, observer)
        method, ident_options = cfg.identification(method, ident_options)
        self.observer = observer
        self.ident_options = ident_options
        self.deadband = 0.0
        if model == "engine":
            from tuken.design.safe import engine_listing_controller
            c = engine_listing_controller()
            lim = c.limits
            self.limits = ActuatorLimits(c_low=lim["c_low_v"], c_high=lim["c_high_v"],
                                         counts_per_volt=lim["counts_per_volt"], trip_low=lim["trip_low_v"],
                                         trip_high=lim["trip_high_v"])
            self.deadband = float(c.deadband_counts if deadband is None else deadband)
            if not (self.deadband >= 0 and self.deadband < 1e3):
                raise ValueError(f"deadband must be a number of counts >= 0, got {deadband!r}")
        elif deadband is not None:
            raise ValueError("deadband applies to model='engine' only")
        self.name = "fixed"
        self.model, self.design_cell, self.design_seed = model, design_cell, int(design_seed)
        self.tau, self.cancel_zeros = float(tau), bool(cancel_zeros)
        self.models, self.method = tuple(models), method

    def _nominal_models(self, cell_model: str = "physical"):
        key = (self.model, self.design_seed, self.models, self.method, tuple(sorted(self.ident_options.items())),
               cell_model, None if self.design_cell is None else id(self.design_cell))
        if key in _CACHE:
            return _CACHE[key]
        if self.model == "eq4.35":
            out = EQ_4_35
        else:
            if self.design_cell is None:
                opts = {} if cell_model == "physical" else {"model": cell_model}
                cell = default_cell(seed=self.design_seed, prefilter=1.45, **opts)
            else:
                cell = self.design_cell()
            cell.startup()
            gp, gd, _ = identify_cell(cell, models=self.models, method=self.method, config=self.config,
                                      **self.ident_options)
            cells.shutdown(cell)
            out = (gp, gd)
        _CACHE[key] = out
        return out

    def prepare(self, cell, rng=None) -> None:
        """Parameters
        ----------
        cell : tuken.cell.Cell
            The test cell.
        rng : numpy.random.Generator, optional
            Unused (the preparation is deterministic given the cell).
        """
        cell_model = _cell_model(cell)
        if self.model == "engine":
            self.design = EngineSafeDesign()
            self._set_timing(self.design)
            self.info = {"design_model": self.model, "fixed_controller": _LABELS[self.model],
                         "given_not_designed": True, "deadband_counts": self.deadband,
                         "config": None, "estimator": None, "design": self.design.summary()}
            self.prepared = True
            return
        gp, gd = self._nominal_models(cell_model)
        kw = {"h": 0.2} if self.model == "eq4.35" else {}
        self.design = OneShotDesign(gp, gd, cancel_zeros=self.cancel_zeros, tau=self.tau,
                                    observer=self.observer, timing_table=self.config.timing, **kw)
        self._set_timing(self.design)
        self.info = {"design_model": self.model, "fixed_controller": _LABELS[self.model],
                     "given_not_designed": False, "design_cell_model": cell_model,
                     "config": self.config.as_run(tau=self.tau, models=self.models, observer=self.observer,
                                                  estimator=self.method, ident_options=self.ident_options),
                     "estimator": self.method if self.model == "nominal-cell" else None,
                     "design": self.design.summary()}
        self.prepared = True

    def configuration(self) -> dict:
        """Which fixed controller runs, and for the designed ones the configuration of the
        design (see :meth:`Strategy.configuration`).

        Returns
        -------
        dict
        """
        if self.model == "engine":
            return {"name": None, "fixed_controller": _LABELS["engine"], "model": "engine", "estimator": None,
                    "tau_s": 0.25, "observer_rule": "pole (ENGINE control2i: a_o = a), constants given",
                    "deadband_counts": self.deadband, "modified": []}
        d = configuration_summary(self.config, tau=self.tau, models=self.models, observer=self.observer,
                                  estimator=self.method, ident_options=self.ident_options)
        if self.model == "eq4.35":
            d["estimator"] = None
        d.update(fixed_controller=_LABELS[self.model], model=self.model)
        return d

    def control(self, sample, r: float, de: float, u_prev: float) -> Action:
        """One control period; with ENGINE's deadband a change below ``deadband`` counts is
        not made (the law's feedback and feedforward outputs are held, as ENGINE holds
        ``CON1`` and ``DIS``).

        Parameters
        ----------
        sample : tuken.cell.Measurement
            The read of this period.
        r : float
            Load-torque reference (ft-lb).
        de : float
            Speed-reference change since the cycle start (rpm).
        u_prev : float
            Counts sent since the cycle start.

        Returns
        -------
        Action
        """
        act = super().control(sample, r, de, u_prev)
        if self.deadband and abs(act.u - u_prev) < self.deadband:
            self.law.hold()
            act.u = u_prev
        return act


def _cell_model(cell) -> str:
    """``"physical"`` or ``"identified"``: the kind of simulated cell ``cell`` is (what its
    ``describe()`` reports as ``model``; any other cell counts as physical)."""
    try:
        d = cell.describe()
    except Exception:  # a cell without describe(): a test double
        return "physical"
    m = d.get("model", "physical") if isinstance(d, dict) else "physical"
    return m if m in ("physical", "identified") else "physical"
