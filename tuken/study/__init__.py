"""Plant-variation studies: how the valid-test rate of each strategy changes with the cell.

Section 6.6 argues that self-tuning is justified because it controls "different engines,
or the same engine with different components, without any prior design and testing",
and shows it on two modified set-ups (turbocharger removed; torque prefilter 6.5 rad/s
instead of 1.45).  :func:`study` tests that claim over a region: for every point of a
declared grid (or random sample) of cell parameters, every strategy and every seed, it
runs one full transient test on a simulated cell changed accordingly and records one row
(the parameters, strategy, seed, all twelve Table 5.1 regression items, the work
deviation, the verdict and the stop reason).

The cell parameters (:data:`PARAMETERS`; the nominal value is the shipped calibration):

==============  =====================================================================
``gain``        throttle-torque gain, a multiple of the calibrated torque per fuel
                ``K_e`` of Eq 3.6 (the engine's torque per mm^3/stroke; the full-load
                torque curve is kept)
``delay``       pure dead time of the throttle path at 1200 rpm (s): actuator latency
                + injection lag + firing delay of Eq 3.5; changed through the
                actuator latency
``gov_damping`` damping ratio of the governor's metering valve (Eq 3.1,
                ``beta / (2 sqrt(K m_e))``), changed through the viscous friction
``gov_wn``      natural frequency of the metering valve (rad/s, ``sqrt(K / m_e)``),
                changed through its effective mass (damping ratio kept)
``prefilter``   analog torque prefilter bandwidth (rad/s; 1.45 nominal, 6.5 in Section 6.6)
``noise``       multiple of every measurement and combustion noise level
``loss``        probability that the serial line loses a command of 5 counts or less
                (the fault of Section 5.6)
``turbo``       1 turbocharged, 0 turbocharger removed (Section 6.6)
==============  =====================================================================

The fixed controller is designed once on the *nominal* cell (:mod:`tuken.strategies.fixed`)
and used unchanged at every point -- the constant-parameter controller of Section 6.5;
the self-tuning strategies identify and design on each point's cell.

Runs go to any :class:`concurrent.futures.Executor` or a Dask ``distributed.Client``
(see :func:`tuken.pool.stream`); with ``out=DIR`` every finished row is appended to
``DIR/study.csv`` at once, and a study re-run on the same ``DIR`` skips the rows it
already has (resumable; a killed study loses only the runs in flight).
"""
from __future__ import annotations

import itertools
import json
import math
import time
from pathlib import Path

import numpy as np

from tuken.cycle import ReferenceCycle, denormalize
from tuken.run import REGRESSION_ITEMS, failed_run, run_cycle

from .table import (  # noqa: F401  (re-exported)
    _ITEM_COLS,
    COLUMNS,
    PARAMETERS,
    Parameter,
    Study,
    _calibrated,
    _idle_firing_delay,
    _key,
    _read_rows,
    _Writer,
    nominal,
    table_5_1_limits,
)

__all__ = ["PARAMETERS", "Parameter", "nominal", "cell_options", "grid", "random_points", "study",
           "Study", "STUDY_DIR", "load_study", "table_5_1_limits", "lock_study_dir"]

#: the cached study of the book (``study.csv`` and ``study.json``; see ``notebooks/ch8_robustness.ipynb``)
STUDY_DIR = Path(__file__).resolve().parent.parent / "data" / "results" / "study_robustness"






#: the strategy configuration a study runs in unless ``strategy_options`` says otherwise
#: (``tuken.strategies.config``): "robust", the one that works on the physical cell
DEFAULT_CONFIG = "robust"

def _check_point(point: dict, where: str = "point") -> dict:
    out = {}
    for k, v in point.items():
        if k not in PARAMETERS:
            raise ValueError(f"{where}: unknown parameter {k!r}; choose from {', '.join(PARAMETERS)}")
        p = PARAMETERS[k]
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{where}: {k} must be a number, got {v!r}") from None
        if not (math.isfinite(x) and p.low <= x <= p.high):
            raise ValueError(f"{where}: {k} = {v!r} outside its range {p.low:g}..{p.high:g} {p.unit}".rstrip())
        if p.integer:
            if x not in (0.0, 1.0):
                raise ValueError(f"{where}: {k} must be 0 or 1, got {v!r}")
            x = int(x)
        out[k] = x
    return out


def cell_options(point: dict) -> dict:
    """Options of :class:`tuken.hardware.SimulatedTestCell` for a study point.

    ``point`` holds some of :data:`PARAMETERS` (the others stay nominal).  Returns
    ``{"params": PlantParameters, "prefilter": ..., "turbocharged": ...,
    "serial_small_command_loss": ...}``.  Raises ValueError for an unknown parameter, a
    value outside its range, or a delay shorter than the injection lag and firing delay.
    """
    pt = {**nominal(), **_check_point(point)}
    p = _calibrated()
    changes = {}
    if pt["gain"] != 1.0:
        changes["ke_ftlb_mm3"] = p.ke_ftlb_mm3 * pt["gain"]
    latency = pt["delay"] - p.injection_lag_s - _idle_firing_delay()
    if latency < 0:
        raise ValueError(f"delay = {pt['delay']:g} s is shorter than the injection lag and firing delay "
                         f"({p.injection_lag_s + _idle_firing_delay():.3f} s)")
    if abs(latency - p.act_latency_s) > 1e-12:
        changes["act_latency_s"] = latency
    keff = p.gov_k_n_m
    me = keff / pt["gov_wn"] ** 2
    beta = pt["gov_damping"] * 2.0 * math.sqrt(keff * me)
    if abs(me - p.gov_me_kg) > 1e-9 * p.gov_me_kg:
        changes["gov_me_kg"] = me
    if abs(beta - p.gov_beta_ns_m) > 1e-9 * p.gov_beta_ns_m:
        changes["gov_beta_ns_m"] = beta
    if pt["noise"] != 1.0:
        for k in ("torque_noise_ftlb_rthz", "combustion_noise_ftlb", "speed_noise_rpm"):
            changes[k] = getattr(p, k) * pt["noise"]
    return {"params": p.replace(**changes) if changes else p, "prefilter": float(pt["prefilter"]),
            "turbocharged": bool(pt["turbo"]), "serial_small_command_loss": float(pt["loss"])}


def grid(**axes) -> list[dict]:
    """All combinations of the given values: ``grid(delay=[0.3, 0.45], gain=[0.8, 1.2])``
    gives four points (the first axis varies slowest)."""
    if not axes:
        return [{}]
    names = list(axes)
    vals = []
    for k in names:
        v = np.atleast_1d(np.asarray(axes[k], dtype=float)).tolist()
        if not v:
            raise ValueError(f"axis {k!r} has no values")
        vals.append(v)
    return [_check_point(dict(zip(names, combo)), "grid") for combo in itertools.product(*vals)]


def random_points(n: int, ranges: dict, seed: int = 0) -> list[dict]:
    """``n`` points drawn uniformly in ``ranges`` (``{"delay": (0.3, 0.6), ...}``;
    ``turbo`` is drawn as 0 or 1), reproducibly from ``seed``."""
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    rng = np.random.default_rng(seed)
    pts = []
    for _ in range(int(n)):
        pt = {}
        for k, (lo, hi) in ranges.items():
            if k in PARAMETERS and PARAMETERS[k].integer:
                pt[k] = int(rng.integers(int(lo), int(hi) + 1))
            else:
                pt[k] = float(rng.uniform(float(lo), float(hi)))
        pts.append(_check_point(pt, "random_points"))
    return pts


def _task(job) -> dict:
    """One cycle of a study (runs on a worker): the row of the table."""
    strategy, point, seed, cycle, strategy_options = job
    t0 = time.perf_counter()
    run = run_cycle(strategy, cycle=cycle, seed=seed, progress=False, cell_options=cell_options(point),
                    strategy_options=(strategy_options or {}).get(strategy))
    return _row(strategy, point, run, time.perf_counter() - t0)


def _row(strategy: str, point: dict, run, wall_s: float) -> dict:
    row = {k: point[k] for k in PARAMETERS}
    row.update({"strategy": strategy, "seed": run.seed})
    rep = run.report
    for (q, s), col in zip(REGRESSION_ITEMS, _ITEM_COLS):
        row[col] = float(rep.item(q, s).value) if run.completed else math.nan
    row.update({"work_deviation": float(rep.work_deviation) if run.completed else math.nan,
                "verdict": run.verdict, "valid": run.valid, "completed": run.completed,
                "stop_reason": run.abort_reason, "stopped_at_s": float(run.stopped_at_s),
                "n_fallbacks": len(run.fallbacks), "task_failed": run.strategy_info.get("task_failed", ""),
                "wall_s": float(wall_s)})
    return row


# --------------------------------------------------------------------------------------
# running a study
# --------------------------------------------------------------------------------------
def study(strategies=("one-shot", "gain-scheduling", "fixed"), points=None, seeds=3, *, vary: dict | None = None,
          cycle: ReferenceCycle | None = None, out=None, executor=None, workers: int | None = None,
          progress: bool | None = None, strategy_options: dict | None = None,
          lost_after_s: float | None = None) -> Study:
    """Run a plant-variation study and return its :class:`Study` table.

    Parameters
    ----------
    strategies : sequence of str
        Strategy names (``tuken.strategies.STRATEGY_NAMES``).
    points : list of dict, optional
        Study points (:func:`grid`, :func:`random_points`); or give ``vary``.
    vary : dict, optional
        ``{name: values}``: the grid of those values (``points = grid(**vary)``).
    seeds : int or sequence of int
        Seeds per point and strategy (an int ``k`` means ``0 .. k-1``); the same seeds at
        every point (common random numbers: the maps differ by the plant only).
    cycle : ReferenceCycle, optional
        Default: the full 1199-s cycle.
    out : path, optional
        Directory: ``study.csv`` gets every row as it finishes, ``study.json`` what was
        asked; rows already in ``study.csv`` are not run again (resume).  A study on a
        different cycle length in the same directory is refused.
    executor, workers, progress
        As for :func:`tuken.run.campaign`: default a local process pool of ``workers``
        processes; any ``concurrent.futures`` executor or a Dask ``distributed.Client``.
    strategy_options : dict, optional
        ``{strategy: options}`` passed to each strategy; default ``{"config": DEFAULT_CONFIG}``
        for every strategy but the adaptive regulator (which has one configuration).

    lost_after_s : float, optional
        A worker that reports no progress for this long (s) is declared lost (default
        :data:`tuken.pool.LOST_AFTER_S`, 30 s: local workers send a heartbeat every second).

    A failed task (dead, stopped or lost worker, lost scheduler, exception) gives a row with
    ``task_failed`` set and the verdict INVALID; the study goes on, and ``meta`` counts them
    (``n_failed``, ``n_lost``); a resume on the same ``out`` runs them again.  ``out`` is
    locked for the study (``study.lock``, ``flock``): a second study on it is refused.
    Rows on disk are read strictly (a bad field, a duplicate run: ValueError naming the file
    and the line).  Raises ValueError for bad arguments before any run.
    """
    from tuken.pool import LOST_AFTER_S
    if lost_after_s is None:
        lost_after_s = LOST_AFTER_S
    if not (isinstance(lost_after_s, (int, float)) and math.isfinite(lost_after_s) and lost_after_s > 1.0):
        raise ValueError(f"lost_after_s must be more than 1 s, got {lost_after_s!r}")
    from tuken.pool import stream
    from tuken.strategies import STRATEGY_NAMES
    if isinstance(strategies, str):
        strategies = [s for s in strategies.split(",") if s]
    strategies = list(strategies)
    if not strategies:
        raise ValueError("strategies: give at least one strategy")
    for s in strategies:
        if s not in STRATEGY_NAMES:
            raise ValueError(f"strategies: unknown strategy {s!r}; choose from {', '.join(STRATEGY_NAMES)}")
    if len(set(strategies)) != len(strategies):
        raise ValueError("strategies: a strategy is named twice")
    if (points is None) == (vary is None):
        raise ValueError("give either points or vary")
    if vary is not None:
        points = grid(**vary)
        names = list(vary)
    else:
        points = [_check_point(p) for p in points]
        names = sorted({k for p in points for k in p}, key=list(PARAMETERS).index)
    if not points:
        raise ValueError("points: the study has no points")
    if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        if seeds < 1:
            raise ValueError(f"seeds must be at least 1, got {seeds}")
        seeds = list(range(int(seeds)))
    seeds = [int(s) for s in seeds]
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError("seeds: give at least one seed, each once")
    if cycle is None:
        cycle = denormalize()
    if not isinstance(cycle, ReferenceCycle):
        raise TypeError("cycle must be a tuken.cycle.ReferenceCycle")
    if strategy_options is None:
        # the listing's own configuration fails at the nominal point of the physical cell (Chapter 6),
        # so a map of it would be blank: studies run the configuration that works there
        strategy_options = {s: {"config": DEFAULT_CONFIG} for s in strategies if s != "adaptive"}
    nom = nominal()
    full_points = [{**nom, **p} for p in points]
    for p in full_points:
        cell_options(p)                        # every point valid before any run
    meta = {"strategies": strategies, "vary": names, "seeds": seeds, "n_points": len(points),
            "cycle_length_s": len(cycle), "points": [{k: p[k] for k in names} for p in points],
            "strategy_options": strategy_options or {}}
    done_rows: list = []
    writer = None
    lock = None
    if out is not None:
        d = Path(out)
        lock = lock_study_dir(d)
        try:
            mpath = d / "study.json"
            old = _read_meta(mpath) if mpath.exists() else None
            if old is not None:
                if old.get("cycle_length_s") != len(cycle):
                    raise ValueError(f"out: {d} holds a study on a {old.get('cycle_length_s')}-s cycle, "
                                     f"this one runs {len(cycle)} s; use another directory")
                if old.get("strategy_options", meta["strategy_options"]) != meta["strategy_options"]:
                    raise ValueError(f"out: {d} holds a study run with strategy options "
                                     f"{old.get('strategy_options')}, this one uses {meta['strategy_options']}; "
                                     "use another directory")
            if (d / "study.csv").exists():
                done_rows = [r for r in _read_rows(d / "study.csv") if not r["task_failed"]]
            from tuken import __version__
            _write_meta(mpath, _merge_meta(old, meta), __version__)
        except BaseException:
            lock.close()
            raise
    done = {_key(r) for r in done_rows}
    jobs = [(s, p, seed, cycle, strategy_options) for s in strategies for p in full_points for seed in seeds
            if _key(p, s, seed) not in done]
    rows = [r for r in done_rows if _key(r) in {_key(p, s, seed) for s in strategies for p in full_points
                                                for seed in seeds}]
    t0 = time.perf_counter()
    n_failed = n_lost = 0
    from tuken.pool import TASK_LOST_ERRORS
    try:
        if out is not None:
            writer = _Writer(Path(out) / "study.csv")
        for i, row, err in stream(_task, jobs, executor=executor, workers=workers, progress=progress,
                                  desc="study", unit="cycle", lost_after_s=lost_after_s):
            if err is not None:
                s, p, seed = jobs[i][:3]
                row = _row(s, p, failed_run(s, seed, cycle, err), math.nan)
                n_failed += 1
                n_lost += isinstance(err, TASK_LOST_ERRORS)
            rows.append(row)
            if writer is not None:
                writer.write(row)
    finally:
        if writer is not None:
            writer.close()
        if lock is not None:
            lock.close()
    meta.update({"wall_s": time.perf_counter() - t0, "n_run": len(jobs), "n_resumed": len(rows) - len(jobs),
                 "n_failed": n_failed, "n_lost": n_lost})
    return Study(rows, names, strategies, meta)


STUDY_LOCK = "study.lock"


def lock_study_dir(d: Path):
    """Create ``d`` if needed and take its lock (``study.lock``, ``flock``) for one study.

    Parameters
    ----------
    d : pathlib.Path

    Returns
    -------
    file
        Close it to release the lock (the kernel releases it if the process dies).

    Raises
    ------
    ValueError
        For a path that is not a directory, or one that another study holds.
    """
    import fcntl
    if d.exists() and not d.is_dir():
        raise ValueError(f"out: {d} exists and is not a directory")
    d.mkdir(parents=True, exist_ok=True)
    fh = open(d / STUDY_LOCK, "a+")
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise ValueError(f"out: {d} is held by another study ({STUDY_LOCK} is locked); wait for it or use "
                         f"another directory") from None
    return fh


def _read_meta(path: Path) -> dict:
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a readable study description ({exc}); move it away to start "
                         f"a new study there") from None
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: not a study description (a JSON object)")
    return doc


def _merge_meta(old: dict | None, new: dict) -> dict:
    """What ``study.json`` says after a second study in the directory: the union of both
    requests (strategies, varied parameters, seeds and points), not only the last one's."""
    if not old:
        return dict(new)
    out = dict(new)
    out["strategies"] = list(dict.fromkeys(list(old.get("strategies") or []) + list(new["strategies"])))
    out["vary"] = [k for k in PARAMETERS if k in set(old.get("vary") or []) | set(new["vary"])]
    out["seeds"] = sorted(set(old.get("seeds") or []) | set(new["seeds"]))
    pts = []
    for p in list(old.get("points") or []) + list(new["points"]):
        if p not in pts:
            pts.append(p)
    out["points"] = pts
    out["n_points"] = len(pts)
    return out


def _write_meta(path: Path, meta: dict, version: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps({**meta, "tuken_version": version}, indent=1))
    tmp.replace(path)


def load_study(path=None) -> Study:
    """A study from its directory (``study.csv`` + ``study.json``), or the book's cached
    study (:data:`STUDY_DIR`, ``tuken/data/results/study_robustness``) when ``path`` is None."""
    d = STUDY_DIR if path is None else Path(path)
    csv_path, meta_path = d / "study.csv", d / "study.json"
    if not csv_path.exists():
        raise FileNotFoundError(f"no study table {csv_path}")
    meta = _read_meta(meta_path) if meta_path.exists() else {}
    rows = _read_rows(csv_path)
    strategies = meta.get("strategies") or sorted({r["strategy"] for r in rows})
    vary = meta.get("vary") or []
    return Study(rows, vary, strategies, meta)
