"""The constant-parameter, non-adaptive controller (Sections 6.5 and 6.6).

Tuken et al. [1] designed a conventional digital torque controller -- RST with Smith
predictor and feedforward -- once, off-line, for the engine with the 1.45 rad/s analog
torque prefilter.  Here that design is made by running the one-shot procedure
(:class:`~tuken.strategies.oneshot.OneShotDesign`) on the *nominal* simulated cell
(prefilter 1.45 rad/s, its own fixed seed, the same cell model -- ``"physical"`` or
``"identified"`` -- as the cell of the test), once per process, and the resulting
controller is then used unchanged on whatever cell the test runs on -- which is the
point of Section 6.6: with the 6.5 rad/s prefilter the plant changes, the fixed
controller does not.

``model="eq4.35"`` designs instead from the dissertation's nominal model
(Eq 4.35: ``5.55/(s^2+3.76s+4.34) e^{-0.4s}`` throttle, ``4.15/(...)`` speed) at the
ENGINE period of 0.2 s.
"""
from __future__ import annotations

from dataclasses import dataclass

from tuken import cell as cells
from tuken.hardware.simulated import default_cell

from .base import ONESHOT_LIMITS
from .config import get_config
from .oneshot import OneShotDesign, _FixedRSTStrategy, identify_cell

__all__ = ["FixedController", "EQ_4_35"]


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
    """Fixed RST + Smith + feedforward controller designed for the nominal cell.

    Parameters
    ----------
    model : ``"nominal-cell"`` or ``"eq4.35"``
        Where the design model comes from (see module docstring).
    design_cell : callable, optional
        Factory of the cell to identify on for ``"nominal-cell"`` (default: the simulated
        cell with prefilter 1.45 rad/s and seed ``design_seed``).
    design_seed : int
        Seed of the nominal design cell (the design is "off-line": it does not depend on
        the seed of the test).
    tau, cancel_zeros, antiwindup, models, observer, config : as for
        :class:`~tuken.strategies.OneShot` (default: the listing's configuration).
    """

    limits = ONESHOT_LIMITS

    def __init__(self, model: str = "nominal-cell", design_cell=None, design_seed: int = 1991,
                 tau: float | None = None, cancel_zeros: bool = False, antiwindup: bool = True,
                 models=None, method: str = "pmf", ident_options: dict | None = None,
                 observer=None, config="listing"):
        super().__init__(antiwindup)
        cfg = get_config(config)
        self.config = cfg
        tau, models, observer = cfg.resolve(tau, models, observer)
        self.observer = observer
        self.ident_options = dict(ident_options or {})
        if model not in ("nominal-cell", "eq4.35"):
            raise ValueError(f"model must be 'nominal-cell' or 'eq4.35', got {model!r}")
        self.name = "fixed"
        self.model, self.design_cell, self.design_seed = model, design_cell, int(design_seed)
        self.tau, self.cancel_zeros = float(tau), bool(cancel_zeros)
        self.models, self.method = tuple(models), method

    def _nominal_models(self, cell_model: str = "physical"):
        key = (self.model, self.design_seed, self.models, self.method, cell_model,
               None if self.design_cell is None else id(self.design_cell))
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
            gp, gd, _ = identify_cell(cell, models=self.models, method=self.method, **self.ident_options)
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
        gp, gd = self._nominal_models(cell_model)
        kw = {"h": 0.2} if self.model == "eq4.35" else {}
        self.design = OneShotDesign(gp, gd, cancel_zeros=self.cancel_zeros, tau=self.tau,
                                    observer=self.observer, timing_table=self.config.timing, **kw)
        self._set_timing(self.design)
        self.info = {"design_model": self.model, "design_cell_model": cell_model,
                     "config": self.config.as_dict(), "design": self.design.summary()}
        self.prepared = True


def _cell_model(cell) -> str:
    """``"physical"`` or ``"identified"``: the kind of simulated cell ``cell`` is (what its
    ``describe()`` reports as ``model``; any other cell counts as physical)."""
    try:
        d = cell.describe()
    except Exception:  # a cell without describe(): a test double
        return "physical"
    m = d.get("model", "physical") if isinstance(d, dict) else "physical"
    return m if m in ("physical", "identified") else "physical"
