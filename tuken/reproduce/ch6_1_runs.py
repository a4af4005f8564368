"""The runs behind Sections 6.1-6.2's tables: the idle and band step tests, Fig 6.5's convergence,
the cached campaigns' items, and the names of the campaigns the scored tables read.

:mod:`tuken.reproduce.ch6_1_self_tuning` re-exports all of it.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import ch3_system_modelling as ch3

__all__ = ["SEED", "SCORED_CONFIG", "BAND_CENTRES_RPM", "book_cache_name", "BandTest", "Convergence", "idle_test",
           "gain_scheduling_bands", "convergence", "campaign_stats", "campaign_items"]

#: seed of "a particular run" (Tables 6.1-6.4, 6.8-6.11, the figures)
SEED = 0

#: The scored tables of this module and of :mod:`tuken.reproduce.ch6_2_adaptive_comparison` read the
#: physical cell's campaigns under the ``"robust"`` configuration (tau 0.25 s, observer
#: search, model 2: the configuration they were scored with before the listing's became the
#: strategies' default).  The dissertation's own controller (the listing's configuration)
#: on both cells is in :func:`tuken.reproduce.ch6_2_adaptive_comparison.cells_side_by_side`.
SCORED_CONFIG = "robust"


def book_cache_name(name: str, cell: str = "physical", config: str = SCORED_CONFIG) -> str:
    """Cache name of a campaign named as before the configurations existed (``"one-shot"``,
    ``"fixed_prefilter6.5"``, ``"adaptive_serial-loss"``) for a cell and configuration.

    The adaptive regulator has one configuration; the others get ``_robust`` for
    ``config="robust"``; ``cell="identified"`` appends ``_identified``."""
    base, _, rest = name.partition("_")
    if base.startswith("campaign"):
        raise ValueError(f"give the name without 'campaign_': {name!r}")
    parts = [base]
    if config == "robust" and base != "adaptive":
        parts.append("robust")
    elif config != "listing" and base != "adaptive":
        raise ValueError(f"config must be 'listing' or 'robust', got {config!r}")
    if rest:
        parts.append(rest)
    if cell == "identified":
        parts.append("identified")
    elif cell != "physical":
        raise ValueError(f"cell must be 'physical' or 'identified', got {cell!r}")
    return "_".join(parts)
#: band centres of :data:`tuken.strategies.scheduling.BANDS_RPM`
BAND_CENTRES_RPM = (1300.0, 1500.0, 1700.0, 1900.0, 2100.0)

# ----------------------------------------------------------------------------- computations
def idle_test(seed: int = SEED):
    """The seed's one-shot step tests and their six-model identification (:func:`ch3.one_shot`)."""
    return ch3.one_shot(int(seed))


@dataclass(frozen=True, eq=False)
class BandTest:
    """One band of a gain-scheduling preparation: the records and models 2 and 3.

    ``centre_rpm``: band centre passed to ``step_tests`` as ``speed_rpm``;
    ``throttle``/``speed``: :class:`~tuken.hardware.StepTestRecord`;
    ``ident_throttle``/``ident_speed``: :class:`~tuken.ident.StepIdentification` (models 2, 3).
    """

    centre_rpm: float
    throttle: object
    speed: object
    ident_throttle: object
    ident_speed: object


@lru_cache(maxsize=4)
def gain_scheduling_bands(seed: int = SEED, cell: str = "physical") -> tuple:
    """The five band step tests of ``GainScheduling.prepare`` on ``SimulatedTestCell(seed)``.

    Same calls in the same order as ``run_cycle("gain-scheduling", seed=seed)``: start the
    cell, then ``step_tests(100, 100, speed_rpm=centre - 100)`` for centres 1300, 1500, ...,
    2100 rpm: ``step_tests``' ``speed_rpm`` is IDENT's base speed, so the throttle test runs at the
    band centre and the speed reference steps from the centre down to ``centre - 100``, as IDENT
    does at idle (test at 1300, step to 1200 rpm).  Returns a tuple of :class:`BandTest`.
    ``cell``: ``"physical"`` or ``"identified"`` (``SimulatedTestCell(model=cell)``).
    """
    from tuken.hardware import SimulatedTestCell
    from tuken.ident import identify_step
    out = []
    with SimulatedTestCell(seed=int(seed), model=cell) as tc:
        tc.startup()
        for c in BAND_CENTRES_RPM:
            rt, rs = tc.step_tests(100.0, 100.0, speed_rpm=c - 100.0)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                it = identify_step(rt.y, 100.0, step_index=rt.step_index, h=rt.h, models=(2, 3))
                isp = identify_step(rs.y, 100.0, step_index=rs.step_index, h=rs.h, models=(2, 3))
            out.append(BandTest(c, rt, rs, it, isp))
    return tuple(out)


@dataclass(frozen=True, eq=False)
class Convergence:
    """Recursive estimate of one model over a step record (Fig 6.5).

    ``t_s``: time after the step (s) of each update; ``theta``: (N, p) estimates after
    each update; ``names``: parameter names; ``final``: the last estimate; ``batch``:
    the batch least-squares solution of the same regression (the identified model);
    ``tolerance``: relative band that defines convergence; ``converged_s``: first time
    after which every parameter stays within ``tolerance`` of ``final``; ``seed``,
    ``kind``, ``model``, ``delay_s``.
    """

    t_s: np.ndarray
    theta: np.ndarray
    names: tuple
    final: np.ndarray
    batch: np.ndarray
    tolerance: float
    converged_s: float
    seed: int
    kind: str
    model: int
    delay_s: float

    @property
    def converged_samples(self) -> int:
        """Samples (50 Hz) after the step until convergence."""
        return int(round(self.converged_s / 0.02))


@lru_cache(maxsize=8)
def convergence(seed: int = SEED, kind: str = "throttle", model: int = 2, tolerance: float = 0.05,
                lam: float = 1.0) -> Convergence:
    """U-D RLS (``tuken.ident.UDRLS``, P(0) = 1e10 I, forgetting ``lam``) on the PMF
    regression (Appendix A, FOH output moments, exact step-input moments, Poisson pole 1)
    of ``model`` at the delay ``identify_step`` found, over the seed's ``kind`` record.

    The regression is the one ``identify_step(method="pmf")`` solves in batch, so the
    recursive estimate ends at the identified model (``batch``); the trajectory shows how
    fast it gets there (Section 6.1: "converged in less than 250 samples", "at three
    seconds").  Raises ValueError for an unknown ``kind`` or ``model``.
    """
    from tuken.ident import UDRLS, batch_least_squares, pmf_moments, siso_regression, step_moments
    from tuken.ident.models import MODEL_STRUCTURES
    if kind not in ("throttle", "speed"):
        raise ValueError(f"kind must be 'throttle' or 'speed', got {kind!r}")
    if model not in MODEL_STRUCTURES:
        raise ValueError(f"model must be one of 1..6, got {model!r}")
    if not 0 < tolerance < 1:
        raise ValueError("tolerance must be a fraction between 0 and 1")
    test = idle_test(seed)
    rec = test.throttle if kind == "throttle" else test.speed
    res = test.ident_throttle if kind == "throttle" else test.ident_speed
    cand = res.candidate(model)
    y = np.asarray(rec.y, float)
    h, k0 = float(rec.h), int(rec.step_index)
    t = h * np.arange(y.size)
    t_step = (k0 - 1) * h
    yb = y - float(np.mean(y[:k0]))
    n, m = MODEL_STRUCTURES[model]
    ymom = pmf_moments(yb, h, 1.0, order=3, hold="foh")
    umom = step_moments(res.amplitude, t_step + cand.delay_s, t, 1.0, order=n)
    target, Phi = siso_regression(model, ymom[: n + 1], umom, 1.0)
    win = np.flatnonzero(t >= t_step - 1e-12)
    est = UDRLS(n + m + 1, p0=1e10, lam=lam)
    traj = np.empty((win.size, n + m + 1))
    for i, j in enumerate(win):
        est.update(Phi[j], target[j])
        traj[i] = est.theta
    final = traj[-1].copy()
    batch = batch_least_squares(Phi[win], target[win])
    ts = t[win] - t_step
    off = np.any(np.abs(traj - final) > tolerance * np.abs(final), axis=1)
    last_off = int(np.flatnonzero(off)[-1]) if off.any() else -1
    conv = float(ts[last_off + 1]) if last_off + 1 < ts.size else math.nan
    names = tuple(f"a_{i}" for i in range(1, n + 1)) + tuple(f"b_{j}" for j in range(1, m + 2))
    return Convergence(ts, traj, names, final, np.asarray(batch, float), float(tolerance), conv, int(seed),
                       kind, int(model), float(cand.delay_s))


def campaign_items(strategy: str, cell: str = "physical", config: str = SCORED_CONFIG) -> dict:
    """{(quantity, statistic): array over the completed runs} of a cached campaign."""
    from tuken.run import REGRESSION_ITEMS, load_campaign_results
    d = load_campaign_results(book_cache_name(strategy, cell, config))
    out = {}
    for q, s in REGRESSION_ITEMS:
        v = np.array([r["regression"].get(f"{q}_{s}") for r in d["runs"] if r["completed"]], dtype=float)
        out[(q, s)] = v[np.isfinite(v)]
    return out


def campaign_stats(strategy: str, cell: str = "physical", config: str = SCORED_CONFIG) -> dict:
    """Cached campaign summary: ``n``, ``n_valid``, ``n_completed``, ``seeds``, ``reasons``
    (seed -> list), ``items`` (as :func:`campaign_items`), ``mean``/``sd`` (ddof 1) per item."""
    from tuken.run import load_campaign_results
    d = load_campaign_results(book_cache_name(strategy, cell, config))
    items = campaign_items(strategy, cell, config)
    return {"n": int(d["n"]), "n_valid": int(sum(bool(r["valid"]) for r in d["runs"])),
            "n_completed": int(sum(bool(r["completed"]) for r in d["runs"])), "seeds": list(d["seeds"]),
            "reasons": {int(r["seed"]): list(r["reasons"]) for r in d["runs"]}, "items": items,
            "mean": {k: float(v.mean()) if v.size else math.nan for k, v in items.items()},
            "sd": {k: float(v.std(ddof=1)) if v.size > 1 else math.nan for k, v in items.items()}}
