"""Execute the chapter notebooks once and share the executed copies with the book build.

The book build (``jupyter-book build .``, ``execute_notebooks: cache``) keeps every executed
notebook in the jupyter-cache at ``_build/.jupyter_cache``, keyed by the hash of the notebook's
code cells.  This module reads and writes the *same* cache, so that a CI run executes each
notebook once: whichever of ``python tests/nbcache.py``, the book build or ``pytest`` comes first
executes, and the others reuse the result.

jupyter-cache knows nothing of the package the notebooks import.  A cached execution is used here
only if it is newer than every file of ``tuken/`` and ``notebooks/``; otherwise the notebook is
executed again and the cache entry replaced (so a changed package is never judged on stale
outputs).  The book build itself does not make that check: after changing the package locally,
run ``python tests/nbcache.py`` (or delete ``_build/.jupyter_cache``) before building the book.

Usage: ``python tests/nbcache.py [--jobs N] [notebooks/x.ipynb ...]`` executes every stale
notebook (default: all of ``notebooks/``), N at a time, and exits 1 if one fails.
"""
from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from datetime import UTC
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
#: the longest notebooks first, so that two kernels finish together; the scorecard after the
#: chapters, so that it reads back the tables they computed (:func:`tuken.reproduce._rules.cached_table`)
#: instead of computing them again; ch7 last, so that it finds the scorecard that the scorecard
#: notebook collected (and cached on disk)
ORDER = ("ch6_2_adaptive_comparison", "ch6_1_self_tuning", "ch4_parameter_estimation", "ch3_system_modelling",
         "ch5_controller_design", "errata", "ch5_1_epa_cycle", "scorecard", "toolkit_own_data", "ch8_robustness")


def _order(paths):
    rank = {name: i for i, name in enumerate(ORDER)}
    return sorted(paths, key=lambda p: (Path(p).stem == "ch7_conclusions",
                                        rank.get(Path(p).stem, len(ORDER)), Path(p).stem))
# the book build's cache; TUKEN_NB_CACHE points elsewhere (the second-BLAS check of .ci/run uses
# its own, so that its executions never stand in for the default ones)
CACHE_DIR = Path(os.environ.get("TUKEN_NB_CACHE", ROOT / "_build" / ".jupyter_cache")).resolve()
#: per cell: the slowest cell takes about 30 s on a quiet 2-core machine; a cell that outlasts this
#: has hung (see :func:`_poll_in_slices`) or the machine is overloaded
TIMEOUT_S = 240
#: executions of one notebook before it counts as failed: a timed-out or dead kernel is started
#: again once, and said so.
ATTEMPTS = 2
#: longest single wait of the kernel client for a message (see :func:`_poll_in_slices`)
POLL_SLICE_S = 0.5


def _poll_in_slices() -> None:
    """Make the kernel client's waits for a message short, repeated polls.

    nbclient waits for a cell's reply with one ``socket.poll(timeout)`` of the whole cell timeout.
    With an ipywidgets cell (the Ch 4 noise widget, less often the Ch 5 explorer) that poll
    sometimes misses the wake-up of a message that has already arrived: the kernel is idle, the
    client sleeps, and the poll returns the waiting reply only when its timeout ends, so the cell
    "takes" the whole timeout and then succeeds.  Reproduced with 60 calls of ``noise_widget()``
    under a 60-s cell timeout: 2 of the first 8 cells took 60.1 s, none after this change.  Polls of
    at most :data:`POLL_SLICE_S` look at the socket again, so a missed wake-up costs at most that.
    The semantics are jupyter_client's ``AsyncZMQSocketChannel.get_msg`` (``queue.Empty`` after
    ``timeout`` seconds, ``None`` waits for ever).
    """
    from queue import Empty

    from jupyter_client.channels import AsyncZMQSocketChannel

    if getattr(AsyncZMQSocketChannel.get_msg, "_sliced", False):
        return

    async def get_msg(self, timeout=None):
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            left = POLL_SLICE_S if deadline is None else max(0.0, deadline - time.monotonic())
            if await self.socket.poll(int(1000 * min(POLL_SLICE_S, left))):
                return await self._recv()
            if deadline is not None and time.monotonic() >= deadline:
                raise Empty

    get_msg._sliced = True
    AsyncZMQSocketChannel.get_msg = get_msg


@dataclass
class Executed:
    """One executed notebook: where it came from and what it produced."""

    path: Path
    notebook: object | None             # nbformat.NotebookNode (nbformat is imported when needed:
                                        # it takes about 2 s, most of it in jsonschema's format checkers)
    seconds: float
    reused: bool
    error: str | None = None


#: folders whose files are outputs, not inputs: bytecode, build products and caches (a relative
#: ``TUKEN_CACHE_DIR`` would put a results cache under ``notebooks/``, where the kernels run)
_NOT_INPUTS = ("__pycache__", "_build", ".ipynb_checkpoints")


def _inputs_mtime() -> float:
    """Latest modification time of anything a notebook's execution depends on in this repo."""
    latest = 0.0
    for folder in (ROOT / "tuken", ROOT / "notebooks"):
        for p in folder.rglob("*"):
            if p.is_file() and not any(part in _NOT_INPUTS for part in p.relative_to(folder).parts):
                latest = max(latest, p.stat().st_mtime)
    return latest


def _cache():
    from jupyter_cache import get_cache

    CACHE_DIR.parent.mkdir(parents=True, exist_ok=True)
    return get_cache(str(CACHE_DIR))


def _cached(cache, nb, newer_than: float):
    """The cached executed copy of *nb*, or None if absent or older than *newer_than*."""
    try:
        record = cache.match_cache_notebook(nb)
    except KeyError:
        return None
    created = record.created
    if created.tzinfo is None:  # jupyter-cache stores naive UTC
        created = created.replace(tzinfo=UTC)
    if created.timestamp() < newer_than:
        return None
    _, merged = cache.merge_match_into_notebook(nb)
    return merged


def execute(path: Path, newer_than: float | None = None) -> Executed:
    """Return the executed notebook at *path*, from the cache if current, else by running it.

    The execution is the book build's own (``jupyter_cache.executors.utils.single_nb_execution``
    in the notebook's folder, errors not allowed), and a successful run is stored in the cache
    under the notebook's path, as the book build stores it.
    """
    import nbformat
    from jupyter_cache.base import CacheBundleIn
    from jupyter_cache.executors.utils import single_nb_execution

    path = Path(path).resolve()
    newer_than = _inputs_mtime() if newer_than is None else newer_than
    cache = _cache()
    nb = nbformat.read(path, as_version=4)
    merged = _cached(cache, nb, newer_than)
    if merged is not None:
        return Executed(path, merged, 0.0, reused=True)
    from nbclient.exceptions import CellTimeoutError, DeadKernelError

    _poll_in_slices()
    t0 = time.perf_counter()
    for attempt in range(1, ATTEMPTS + 1):
        run = nbformat.read(path, as_version=4)
        result = single_nb_execution(run, cwd=str(path.parent), allow_errors=False,
                                     timeout=TIMEOUT_S, meta_override=True)
        if not isinstance(result.err, (CellTimeoutError, DeadKernelError)) or attempt == ATTEMPTS:
            break
        print(f"{path.name}: {type(result.err).__name__} on attempt {attempt}; starting a new kernel",
              file=sys.stderr, flush=True)
    nb = run
    seconds = time.perf_counter() - t0
    if result.err is not None:
        return Executed(path, None, seconds, reused=False, error=result.exc_string)
    stage = cache.add_nb_to_project(str(path))
    cache.cache_notebook_bundle(CacheBundleIn(nb, stage.uri, data={"execution_seconds": seconds}),
                                check_validity=False, overwrite=True)
    return Executed(path, nb, seconds, reused=False)


def execute_all(paths=NOTEBOOKS, jobs: int = 1) -> list[Executed]:
    """Execute (or reuse) every notebook in *paths*, *jobs* kernels at a time."""
    newer_than = _inputs_mtime()
    _cache().db  # create the cache's sqlite index once, before the workers open it concurrently
    paths = _order(paths)
    if jobs <= 1 or len(paths) <= 1:
        return [execute(p, newer_than) for p in paths]
    # parallel kernels on a small machine: one BLAS thread each, or their spinning threads compete
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    ctx = multiprocessing.get_context("spawn")  # no inherited sqlite handles or kernel sockets
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        return list(pool.map(execute, paths, [newer_than] * len(paths)))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="notebooks executed at once (default: the number of CPUs)")
    ap.add_argument("notebooks", nargs="*", type=Path)
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error(f"--jobs must be at least 1, got {args.jobs}")
    paths = args.notebooks or NOTEBOOKS
    for p in paths:
        if not Path(p).is_file():
            ap.error(f"no such notebook: {p}")
    failed = 0
    for ex in execute_all(paths, args.jobs):
        how = "reused" if ex.reused else f"executed in {ex.seconds:.1f} s"
        print(f"{ex.path.relative_to(ROOT)}: {'FAILED' if ex.error else how}", flush=True)
        if ex.error:
            failed += 1
            print(ex.error, file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
