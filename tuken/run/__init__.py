"""Running the transient cycle under a control strategy, and campaigns of runs (Chapter 6).

:func:`run_cycle` is the main job: prepare a strategy on a test cell (step tests,
identification, design), run the 1199-s cycle with the loop timing of ``PROGRAM
ONESHOT`` / ``PROGRAM ENGINE``, and validate the run against Table 5.1 (and 40 CFR
1065).  :func:`campaign` runs ``n`` seeded cycles over the machine's cores and gives the
Table 6.5-style statistics and the Section 6.4 t-tests.

Loop timing (see :mod:`tuken.strategies.base`): per second ``j`` of the cycle, ``P``
control periods; in each, the cell is read, the strategy computes the actuator command,
the relative integer step is sent; in period ``speed_output_period`` the speed reference
of second ``j`` is sent and that period's read is recorded as the measurement of second
``j``.  Following the listing's output file (loop 39), the feedback paired with
reference record ``j`` is the measurement recorded one second later (when reference
``j+1`` is sent); one extra second is run with the last reference to measure it; the
engine torque is the measured load torque plus the inertia torque
``0.2748081 (N[j+2] - N[j])`` of the measured speed, applied on the records where the
listing applies it (reference speed changing, not motoring).

A run that goes unstable (actuator limit switch, non-finite measurement, a cell safety
stop, or a sustained torque error, see ``abort_rms_ftlb``) is ended safely: the
throttle is stopped, the cell shut down, the records after the stop are NaN, and the
run is reported INVALID with the reason.  No exception reaches the caller for an
unstable *run*; bad *arguments* raise ValueError/TypeError.

The package: :mod:`.result` (:class:`CycleRun`, its figure, its files and its one record
serialiser), :mod:`.loop` (:class:`~tuken.run.loop.CycleLoop`, the loop's state as an
object), :mod:`.campaign` (:class:`Campaign`, :class:`ItemStats`, :class:`TTestRow`) and
:mod:`.cache` (the results cache of the book).  :func:`run_cycle` and :func:`campaign` are
here; they look up :func:`default_cell` and ``_run_one`` in this module when they run.
"""
from __future__ import annotations

import copy
import os
import time

import numpy as np

from tuken.cycle import ReferenceCycle, denormalize
from tuken.hardware.simulated import default_cell
from tuken.pool import stream
from tuken.strategies import Strategy, make_strategy

from .cache import (
    CACHE_VARIANTS,
    RESULTS_DIR,
    campaign_results_name,
    campaign_variant,
    load_campaign_results,
    save_campaign_results,
)
from .campaign import Campaign, ItemStats, TTestRow, _executor_workers
from .loop import CycleLoop, _clock, _engine_torque  # noqa: F401  (private names kept importable)
from .result import (  # noqa: F401
    REGRESSION_ITEMS,
    RULES,
    CycleRun,
    _clean,
    _f,
    _failure_text,
    _Trace,
    _write_csv,
    failed_run,
)

__all__ = ["CycleRun", "run_cycle", "campaign", "Campaign", "ItemStats", "TTestRow",
           "save_campaign_results", "load_campaign_results", "failed_run", "campaign_results_name", "campaign_variant",
           "REGRESSION_ITEMS", "RULES", "RESULTS_DIR", "CACHE_VARIANTS", "CycleLoop", "default_cell"]


def run_cycle(strategy="one-shot", cell=None, cycle: ReferenceCycle | None = None, seed: int = 0,
              progress: bool | None = None, *, cell_options: dict | None = None,
              abort_rms_ftlb: float = 100.0, abort_window_s: float = 10.0,
              strategy_options: dict | None = None, record=None, signals: bool = True) -> CycleRun:
    """Run one transient test under ``strategy`` and validate it.

    Parameters
    ----------
    strategy : str or Strategy
        ``"one-shot"``, ``"one-shot-cancel"``, ``"gain-scheduling"``, ``"adaptive"``,
        ``"fixed"`` or an (unprepared) :class:`tuken.strategies.Strategy`; a prepared
        strategy is used as it is (no new step tests).
    cell : test cell, optional
        Default: ``SimulatedTestCell(seed=seed, **cell_options)``.
    cycle : ReferenceCycle, optional
        Default: the shipped schedule denormalised for the John Deere engine.  Use
        ``cycle.segment(a, b)`` for a shortened test.
    seed : int
        Seed of the default cell (and recorded in the result).
    progress : bool, optional
        tqdm bar over the seconds of the cycle (default: on for a full cycle in a
        terminal; TQDM_DISABLE=1 switches it off).
    cell_options : dict
        Options of the default cell (e.g. ``{"prefilter": 6.5}``).
    abort_rms_ftlb, abort_window_s : float
        Stop the run as unstable when the RMS load-torque error over the last
        ``abort_window_s`` seconds exceeds ``abort_rms_ftlb`` (the 1991 operator's
        judgement, made explicit; 100 ft-lb is about half the engine's torque range).
    strategy_options : dict
        Keyword arguments for the strategy when ``strategy`` is a name.
    record : object with ``second(j, time_s, ref_speed, ref_load, speed, load)``, optional
        Receives every per-second record as it is measured (raw: the reference sent in
        second ``j`` and the read of that period, before the pairing of loop 39), e.g. a
        :class:`tuken.hardware.RunRecord` streaming them to disk.
    signals : bool
        In the main thread, turn SIGINT and SIGTERM into a safe stop of the cell: the
        run returns INVALID with the signal as its reason (default True).

    Any exception other than a cell safety stop -- from the strategy, the serial line or
    the loop -- first brings the cell to the safe state (``cell.safe_stop``), with or
    without ``with cell:``; an interruption (signal) is then reported as an INVALID run,
    anything else is re-raised.

    Returns
    -------
    CycleRun
    """
    if isinstance(strategy, str):
        strat = make_strategy(strategy, **(strategy_options or {}))
    elif isinstance(strategy, Strategy):
        strat = strategy
    else:
        raise TypeError(f"strategy must be a name or a Strategy, got {type(strategy).__name__}")
    if cycle is None:
        cycle = denormalize()
    if not isinstance(cycle, ReferenceCycle):
        raise TypeError("cycle must be a tuken.cycle.ReferenceCycle")
    if not (abort_rms_ftlb > 0 and abort_window_s > 0):
        raise ValueError("abort_rms_ftlb and abort_window_s must be positive")
    opts = dict(cell_options or {})
    if getattr(strat, "serial_small_command_loss", False):
        opts.setdefault("serial_small_command_loss", True)
    if cell is None:
        cell = default_cell(seed=seed, **opts)
    loop = CycleLoop(strat, cell, cycle, seed=seed, progress=progress, abort_rms_ftlb=abort_rms_ftlb,
                     abort_window_s=abort_window_s, record=record)
    return loop.run(signals=signals)


def _run_one(args):
    strategy, seed, cycle, cell_options, strategy_options = args
    strat = copy.deepcopy(strategy) if isinstance(strategy, Strategy) else strategy
    r = run_cycle(strat, cycle=cycle, seed=seed, progress=False, cell_options=cell_options,
                  strategy_options=strategy_options)
    # keep the result small for the trip back from a worker
    return r


def campaign(strategy="one-shot", n: int = 10, seed: int = 0, workers: int | None = None, *,
             cycle: ReferenceCycle | None = None, cell_options: dict | None = None,
             strategy_options: dict | None = None, progress: bool | None = None,
             executor=None) -> Campaign:
    """Run ``n`` cycles with seeds ``seed .. seed+n-1`` (a fresh cell and a fresh
    preparation each, as the dissertation's ten tests each began with their own step
    tests).

    Parameters
    ----------
    executor : concurrent.futures.Executor or dask ``distributed.Client``, optional
        Where the runs go.  Default: a local process pool of ``workers`` processes
        (default: all cores; ``workers=1`` runs in this process) that survives dead
        workers (:class:`tuken.pool.LocalPool`).  Any ``concurrent.futures`` executor
        works (a ``ThreadPoolExecutor``, ``client.get_executor()`` of a Dask cluster, or
        the ``Client`` itself).  Results stream back as they finish (tqdm bar; off with
        ``progress=False``).
    progress : bool, optional
        Progress bar over the runs (default: on unless TQDM_DISABLE is set).

    A run whose task fails -- its worker process died, or it raised -- does not stop the
    campaign: it is kept as an INVALID run of its seed whose ``abort_reason`` says what
    happened (``Campaign.failed`` lists them).  Returns a :class:`Campaign` (runs in seed
    order); ``Campaign.compare(other)`` gives Section 6.4's t-tests.
    """
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    if isinstance(strategy, Strategy) and strategy.prepared:
        raise ValueError("a campaign needs an unprepared strategy (each run prepares its own)")
    if workers is None:
        workers = os.cpu_count() or 1
    workers = max(1, min(int(workers), int(n)))
    if cycle is None:
        cycle = denormalize()
    seeds = tuple(int(seed) + i for i in range(int(n)))
    jobs = [(strategy, s, cycle, cell_options, strategy_options) for s in seeds]
    name = strategy if isinstance(strategy, str) else strategy.name
    t0 = time.perf_counter()
    runs: list = [None] * len(jobs)
    for i, r, err in stream(_run_one, jobs, executor=executor, workers=workers, progress=progress,
                            desc=f"{name} campaign", unit="run"):
        runs[i] = r if err is None else failed_run(name, seeds[i], cycle, err)
    return Campaign(strategy=name, seeds=seeds, runs=tuple(runs), wall_s=time.perf_counter() - t0,
                    workers=workers if executor is None else _executor_workers(executor))

