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

__all__ = ["SEED", "SCORED_CONFIG", "SCORED_CELL", "MIN_COMPLETED", "campaign_row_rule", "too_few_runs", "BAND_CENTRES_RPM", "book_cache_name", "BandTest", "Convergence", "idle_test",
           "gain_scheduling_bands", "convergence", "campaign_stats", "campaign_items"]

#: seed of "a particular run" (Tables 6.1-6.4, 6.8-6.11, the figures)
SEED = 0

#: Every Chapter 6 row of the scorecard (this module, :mod:`tuken.reproduce.ch6_1_self_tuning`,
#: :mod:`tuken.reproduce.ch6_2_adaptive_comparison`) is scored on the listing's configuration
#: (:mod:`tuken.strategies.config`: the dissertation's own controller) on the default, physical
#: cell, with the identified cell beside it; the ``"robust"`` configuration is shown as an
#: alternative in :func:`tuken.reproduce.ch6_2_adaptive_comparison.cells_side_by_side`, never scored.
SCORED_CONFIG = "listing"
#: the cell every scored row comes from (the other one is shown beside it)
SCORED_CELL = "physical"
#: a campaign mean over fewer completed runs than this is never counted as reproduced: the
#: dissertation averaged all ten tests (Tables 6.5-6.7, 6.12)
MIN_COMPLETED = 10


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


def campaign_row_rule(row, n_completed: int, n_runs: int, other: str = ""):
    """A campaign row with the number of runs it is taken over in its reason, and never
    *reproduced* when fewer than :data:`MIN_COMPLETED` runs completed (then at most
    *consistent*: the mean of the runs that completed is not the dissertation's mean of ten).

    Parameters
    ----------
    row : tuken.comparison.Comparison
        The row as the scorecard's rule scores it.
    n_completed, n_runs : int
        Completed runs the statistic is taken over, and runs of the campaign.
    other : str
        The same statistic on the other cell, shown beside it (text).

    Returns
    -------
    tuken.comparison.Comparison
    """
    from dataclasses import replace
    why = f"{row.reason}; over {n_completed} completed runs of {n_runs}"
    if other:
        why += f"; {other}"
    if n_completed < MIN_COMPLETED and row.status == "reproduced":
        return replace(row, reason=why + f"; fewer than {MIN_COMPLETED} completed runs: never counted as "
                                         "reproduced (the dissertation averaged all ten tests)",
                       fixed_status="consistent")
    return replace(row, reason=why)


def too_few_runs(source: str, item: str, printed, computed, n_completed: int, n_runs: int, unit: str = "",
                 reason: str = "", other: str = ""):
    """The row of a campaign statistic that cannot be taken: fewer than two completed runs (a
    spread needs two; a Welch test needs two).  Scored *not reproduced*, saying why.

    Parameters
    ----------
    source, item : str
        As for :class:`tuken.comparison.Comparison`.
    printed : float
        The printed statistic.
    computed : float or None
        The statistic of the runs that completed (a mean of one run), or None.
    n_completed, n_runs : int
        Completed runs and runs of the campaign.
    unit, reason, other : str
        Unit, the row's reason, and the other cell's value (text).

    Returns
    -------
    tuken.comparison.Comparison
    """
    from ..comparison import Comparison
    why = f"{reason}; over {n_completed} completed runs of {n_runs}: too few for the campaign rule"
    if other:
        why += f"; {other}"
    c = None if computed is None or not math.isfinite(computed) else float(computed)
    return Comparison(source, item, float(printed), c, 0.0, unit=unit, reason=why, fixed_status="not reproduced")


#: band centres of :data:`tuken.strategies.scheduling.BANDS_RPM`
BAND_CENTRES_RPM = (1300.0, 1500.0, 1700.0, 1900.0, 2100.0)

# ----------------------------------------------------------------------------- computations
@lru_cache(maxsize=16)
def idle_test(seed: int = SEED, cell: str = "physical"):
    """The seed's one-shot step tests at idle and their six-model identification with the scored
    configuration's estimator (:data:`SCORED_CONFIG`: the listing's ``"pmf-1991"``).

    The records are those of ``run_cycle("one-shot", seed=seed)``: the same cell calls in the same
    order (:func:`ch3.one_shot` on the physical cell, ``SimulatedTestCell(model=cell)`` otherwise);
    returns a :class:`ch3.OneShotTest` whose ``ident_throttle``/``ident_speed`` are
    :func:`tuken.ident.identify_step` with that estimator.
    """
    from dataclasses import replace

    from tuken.ident import identify_step
    from tuken.strategies import get_config
    method, opts = get_config(SCORED_CONFIG).identification()
    if cell == "physical":
        base = ch3.one_shot(int(seed))
        rt, rs = base.throttle, base.speed
    else:
        from tuken.hardware import SimulatedTestCell
        with SimulatedTestCell(seed=int(seed), model=cell) as tc:
            tc.startup()
            rt, rs = tc.step_tests(ch3.THROTTLE_STEP, ch3.SPEED_STEP, speed_rpm=ch3.IDLE_RPM)
        base = ch3.OneShotTest(int(seed), 1.45, ch3.IDLE_RPM, rt, rs, None, None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        it = identify_step(rt.y, ch3.THROTTLE_STEP, step_index=rt.step_index, h=rt.h, method=method, **opts)
        isp = identify_step(rs.y, ch3.SPEED_STEP, step_index=rs.step_index, h=rs.h, method=method, **opts)
    return replace(base, ident_throttle=it, ident_speed=isp)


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
    ``cell``: ``"physical"`` or ``"identified"`` (``SimulatedTestCell(model=cell)``).  The records
    are identified with the scored configuration's estimator (the listing's ``"pmf-1991"``).
    """
    from tuken.hardware import SimulatedTestCell
    from tuken.ident import identify_step
    from tuken.strategies import get_config
    method, opts = get_config(SCORED_CONFIG).identification()
    out = []
    with SimulatedTestCell(seed=int(seed), model=cell) as tc:
        tc.startup()
        for c in BAND_CENTRES_RPM:
            rt, rs = tc.step_tests(100.0, 100.0, speed_rpm=c - 100.0)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                it = identify_step(rt.y, 100.0, step_index=rt.step_index, h=rt.h, models=(2, 3), method=method,
                                   **opts)
                isp = identify_step(rs.y, 100.0, step_index=rs.step_index, h=rs.h, models=(2, 3), method=method,
                                    **opts)
            out.append(BandTest(c, rt, rs, it, isp))
    return tuple(out)


@dataclass(frozen=True, eq=False)
class Convergence:
    """Recursive estimate of one model over a step record (Fig 6.5).

    ``t_s``: time after the step (s) of each sample; ``theta``: (N, p) estimates after
    each sample; ``names``: parameter names; ``final``: the last estimate; ``batch``:
    the identified model's parameters (``identify_step``'s candidate; equal to ``final``
    with forgetting 1);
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
    """The listing's recursive estimate of ``model`` over the seed's ``kind`` record, sample by sample.

    ``tmodelN`` of the listing at the delay its search selected (:func:`idle_test`, estimator
    ``"pmf-1991"``): output ``y - y(1)`` zeroed up to the delayed step, ZOH Poisson filters
    (lam = 1), U-D RLS (``rud``, P(0) = 1e10 I, 1e3 I for model 5) over samples n+2 .. 470 with
    forgetting ``lam`` (1, as Fig 6.5's caption says).  With ``lam = 1`` the estimate ends at the
    identified model (``batch`` holds it); the trajectory shows how fast it gets there (Section 6.1:
    "converged in less than 250 samples", "at three seconds").  Raises ValueError for an unknown
    ``kind`` or ``model``.
    """
    from tuken.ident.models import MODEL_STRUCTURES, siso_regression
    from tuken.ident.rls import ud_update
    from tuken.ident.search import _ListingFilters
    if kind not in ("throttle", "speed"):
        raise ValueError(f"kind must be 'throttle' or 'speed', got {kind!r}")
    if model not in MODEL_STRUCTURES:
        raise ValueError(f"model must be one of 1..6, got {model!r}")
    if not 0 < tolerance < 1:
        raise ValueError("tolerance must be a fraction between 0 and 1")
    if not 0 < lam <= 1:
        raise ValueError("lam must be a forgetting factor in (0, 1]")
    test = idle_test(seed)
    rec = test.throttle if kind == "throttle" else test.speed
    res = test.ident_throttle if kind == "throttle" else test.ident_speed
    cand = res.candidate(model)
    y = np.asarray(rec.y, float)
    h, k0 = float(rec.h), int(rec.step_index)
    N, s0, last = y.size, k0 - 1, y.size - 30
    k = int(round(cand.delay_s / h))
    n, m = MODEL_STRUCTURES[model]
    idx = np.arange(N)
    b = np.where(idx > s0 + k, y - y[0], 0.0)
    filt = _ListingFilters(h, 3)
    target, Phi = siso_regression((n, m), filt.moments(b)[: n + 1],
                                  filt.step_moments(s0 + k, res.amplitude, N)[: n + 1], 1.0)
    npar = n + m + 1
    D = [1e3 if model == 5 else 1e10] * npar
    U = [[1.0 if i == j else 0.0 for j in range(npar)] for i in range(npar)]
    th = [0.0] * npar
    win = np.arange(s0, last)                      # from the step on: the samples Fig 6.5 shows
    traj = np.empty((win.size, npar))
    for i, j in enumerate(win):
        row, yj = Phi[j].tolist(), float(target[j])
        if j >= n + 1 and (yj != 0.0 or any(row)):
            ud_update(U, D, th, row, yj - sum(t * q for t, q in zip(th, row)), lam)
        traj[i] = th
    final = traj[-1].copy()
    ts = h * (win - s0)
    off = np.any(np.abs(traj - final) > tolerance * np.abs(final), axis=1)
    last_off = int(np.flatnonzero(off)[-1]) if off.any() else -1
    conv = float(ts[last_off + 1]) if last_off + 1 < ts.size else math.nan
    names = tuple(f"a_{i}" for i in range(1, n + 1)) + tuple(f"b_{j}" for j in range(1, m + 2))
    return Convergence(ts, traj, names, final, np.asarray(cand.theta, float), float(tolerance), conv, int(seed),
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
