"""Execute the chapter notebooks once and share the executed copies with the book build.

The book build (``jupyter-book build .``, ``execute_notebooks: cache``) keeps every executed
notebook in the jupyter-cache at ``_build/.jupyter_cache``, keyed by the hash of the notebook's
code cells.  This module reads and writes the *same* cache, so that a CI run executes each
notebook once: whichever of ``python tests/nbcache.py``, the book build or ``pytest`` comes first
executes, and the others reuse the result.

jupyter-cache knows nothing of the package the notebooks import.  A cached execution is used here
only if it was made from the same inputs: the same files of ``tuken/`` (and the non-notebook files
of ``notebooks/``), and the same *stripped* notebook (its cells' sources and the inline
expressions of its markdown, never its outputs).  The key is a content hash
(:func:`inputs_key`), not a time stamp, so a reader's Run All and Save, which rewrites the file
with outputs, changes nothing here: the next run reuses the executions.  Otherwise the notebook is
executed again and the cache entry replaced, so a changed package is never judged on stale
outputs.  The book build uses the same check (``tools/myst_eval_cache.py`` sends its cache misses
and stale entries here).

Inline expressions.  A markdown cell's MyST ``{eval}`expr``` is evaluated in the kernel when the
execution reaches that cell, as JupyterLab (jupyterlab-myst) evaluates it on Run All; the results
are stored with the execution (``record.data["user_expressions"]``) and in the executed copy's
markdown metadata (``user_expressions``, jupyterlab-myst's format), and the book build renders them
from there.  An expression that fails fails the execution.

Usage: ``python tests/nbcache.py [--jobs N] [notebooks/x.ipynb ...]`` executes every stale
notebook (default: all of ``notebooks/``), N at a time, and exits 1 if one fails.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import multiprocessing
import os
import re
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
#: the longest notebooks first, so that two kernels finish together; the scorecard after the
#: chapters, so that it reads back the tables they computed (:func:`tuken.reproduce._rules.cached_table`)
#: instead of computing them again; ch7 last, so that it finds the scorecard that the scorecard
#: notebook collected (and cached on disk)
ORDER = ("ch4_noise", "ch6_2_both_cells", "ch6_2_adaptive_comparison", "ch6_1_campaigns", "ch6_1_self_tuning",
         "ch4_throttle_speed_torque", "ch3_dynamics_calibration", "ch5_rounding_explorer", "ch5_section_6_1_designs",
         "ch4_parameter_estimation", "ch3_system_modelling", "ch5_controller_design", "errata", "ch5_1_epa_cycle",
         "scorecard", "toolkit_own_data", "ch8_robustness")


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
#: a MyST inline expression
EVAL_ROLE = re.compile(r"\{eval\}`([^`]+)`")


def _package_hash() -> str:
    """SHA-256 over the files an execution depends on besides the notebook itself: every file of
    ``tuken/`` and every non-notebook file of ``notebooks/`` (outputs and caches aside)."""
    h = hashlib.sha256()
    for folder in (ROOT / "tuken", ROOT / "notebooks"):
        for p in sorted(folder.rglob("*")):
            rel = p.relative_to(folder)
            if (not p.is_file() or any(part in _NOT_INPUTS for part in rel.parts)
                    or p.suffix in (".pyc", ".ipynb")):
                continue
            h.update(f"{folder.name}/{rel.as_posix()}".encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def stripped(nb):
    """A copy of *nb* as the tests and the cache read it: no outputs, no execution counts, no
    evaluated inline expressions, no widget state (what a reader's Save adds is gone)."""
    import copy

    nb = copy.deepcopy(nb)
    nb.metadata.pop("widgets", None)
    for cell in nb.cells:
        cell.metadata.pop("user_expressions", None)
        cell.metadata.pop("execution", None)
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
    return nb


def inline_expressions(source: str) -> list[str]:
    """The ``{eval}`` expressions of one markdown cell, in order, each once."""
    return list(dict.fromkeys(EVAL_ROLE.findall(source)))


def inputs_key(nb, package_hash: str | None = None) -> str:
    """Content hash of everything an execution of *nb* depends on: the package
    (:func:`_package_hash`), the code cells (sources and tags) and, of the markdown cells, only
    the inline expressions (and where they stand): prose edits leave the execution current."""
    h = hashlib.sha256((package_hash or _package_hash()).encode())
    for cell in nb.cells:
        if cell.cell_type == "code":
            h.update(json.dumps(["code", cell.source, cell.metadata.get("tags", [])]).encode())
        elif cell.cell_type == "markdown":
            exprs = inline_expressions(cell.source)
            if exprs:
                h.update(json.dumps(["eval", exprs]).encode())
    return h.hexdigest()[:32]


def _cache():
    from jupyter_cache import get_cache

    CACHE_DIR.parent.mkdir(parents=True, exist_ok=True)
    return get_cache(str(CACHE_DIR))


def _cached(cache, nb, key: str):
    """The cached executed copy of *nb* (and its record), or None if absent or made from other
    inputs than *key*."""
    try:
        record = cache.match_cache_notebook(nb)
    except KeyError:
        return None
    if record.data.get("inputs") != key:
        return None
    _, merged = cache.merge_match_into_notebook(nb)
    _attach_expressions(merged, record.data.get("user_expressions", {}))
    return merged


def _attach_expressions(nb, results: dict) -> None:
    """Put the evaluated inline expressions into the markdown cells' metadata (jupyterlab-myst's
    ``user_expressions`` format)."""
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            exprs = inline_expressions(cell.source)
            if exprs:
                cell.metadata["user_expressions"] = [
                    {"expression": e, "result": results[e]} for e in exprs if e in results]


def _client_class():
    """An nbclient NotebookClient that also evaluates each markdown cell's inline expressions when
    the execution reaches it (the kernel's ``user_expressions``, as jupyterlab-myst asks for them)."""
    from jupyter_client.utils import ensure_async
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    class EvalClient(NotebookClient):
        async def async_execute_cell(self, cell, cell_index, execution_count=None, store_history=True):
            if cell.cell_type == "markdown":
                exprs = inline_expressions(cell.source)
                if exprs:
                    await self._evaluate(cell, cell_index, exprs)
                return cell
            return await super().async_execute_cell(cell, cell_index, execution_count, store_history)

        async def _evaluate(self, cell, cell_index, exprs):
            request = {str(i): e for i, e in enumerate(exprs)}
            msg_id = self.kc.execute("", silent=True, store_history=False, user_expressions=request)
            deadline = time.monotonic() + (self.timeout or TIMEOUT_S)
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise CellExecutionError(f"markdown cell {cell_index}: no reply to its inline expressions",
                                             "", "TimeoutError")
                try:
                    msg = await ensure_async(self.kc.shell_channel.get_msg(timeout=min(left, POLL_SLICE_S)))
                except Exception:
                    continue
                if msg["parent_header"].get("msg_id") == msg_id:
                    break
            got = msg["content"].get("user_expressions", {})
            results = []
            for i, e in enumerate(exprs):
                r = got.get(str(i), {"status": "error", "ename": "NoReply", "evalue": e})
                if r.get("status") != "ok":
                    raise CellExecutionError(
                        f"markdown cell {cell_index}: inline expression {{eval}}`{e}` failed: "
                        f"{r.get('ename')}: {r.get('evalue')}", r.get("ename", ""), r.get("evalue", ""))
                results.append({"expression": e, "result": r})
            cell.metadata["user_expressions"] = results
            table = self.resources.setdefault("user_expressions", {})
            for item in results:
                old = table.get(item["expression"])
                if old is not None and old.get("data") != item["result"].get("data"):
                    raise CellExecutionError(
                        f"markdown cell {cell_index}: {{eval}}`{item['expression']}` shows "
                        f"{item['result'].get('data')} here and {old.get('data')} above; give the two "
                        "values names of their own", "", "")
                table[item["expression"]] = item["result"]

    return EvalClient


def _run(nb, cwd: str):
    """Execute *nb* in place in *cwd*; return (evaluated inline expressions, error text or None)."""
    from nbclient.exceptions import CellExecutionError, CellTimeoutError

    resources = {"metadata": {"path": cwd}}
    client = _client_class()(nb, resources=resources, timeout=TIMEOUT_S, allow_errors=False,
                             record_timing=False)
    try:
        client.execute()
    except (CellExecutionError, CellTimeoutError) as err:
        import traceback

        return resources.get("user_expressions", {}), err, "".join(traceback.format_exc())
    return resources.get("user_expressions", {}), None, None


def execute(path: Path, package_hash: str | None = None) -> Executed:
    """Return the executed notebook at *path*, from the cache if current, else by running it.

    The notebook is read stripped (:func:`stripped`), so the outputs a reader saved change neither
    the key nor the execution.  It runs in its own folder, errors not allowed, with its inline
    expressions evaluated (:func:`_client_class`), and a successful run is stored in the cache
    under the notebook's path, as the book build stores it.
    """
    import nbformat

    path = Path(path).resolve()
    package_hash = _package_hash() if package_hash is None else package_hash
    cache = _cache()
    nb = stripped(nbformat.read(path, as_version=4))
    key = inputs_key(nb, package_hash)
    merged = _cached(cache, nb, key)
    if merged is not None:
        return Executed(path, merged, 0.0, reused=True)
    from nbclient.exceptions import DeadKernelError

    _poll_in_slices()
    t0 = time.perf_counter()
    for attempt in range(1, ATTEMPTS + 1):
        run = stripped(nb)
        try:
            results, err, exc_string = _run(run, str(path.parent))
        except (DeadKernelError, TimeoutError) as e:
            results, err, exc_string = {}, e, f"{type(e).__name__}: {e}"
        if not isinstance(err, (DeadKernelError, TimeoutError)) or attempt == ATTEMPTS:
            break
        print(f"{path.name}: {type(err).__name__} on attempt {attempt}; starting a new kernel",
              file=sys.stderr, flush=True)
    seconds = time.perf_counter() - t0
    if err is not None:
        return Executed(path, None, seconds, reused=False, error=exc_string)
    store(path, run, seconds, key, results, cache)
    return Executed(path, run, seconds, reused=False)


def store(path: Path, run, seconds: float, key: str, results: dict, cache=None) -> None:
    """Put the executed notebook *run* of *path* into the cache, with its inputs *key* and its
    evaluated inline expressions *results* (also the route of nbval's executions, ``conftest.py``)."""
    from jupyter_cache.base import CacheBundleIn

    cache = cache or _cache()
    stage = cache.add_nb_to_project(str(Path(path).resolve()))
    cache.cache_notebook_bundle(
        CacheBundleIn(run, stage.uri, data={"execution_seconds": seconds, "inputs": key,
                                            "user_expressions": results}),
        check_validity=False, overwrite=True)


def execute_all(paths=NOTEBOOKS, jobs: int = 1) -> list[Executed]:
    """Execute (or reuse) every notebook in *paths*, *jobs* kernels at a time."""
    package_hash = _package_hash()
    _cache().db  # create the cache's sqlite index once, before the workers open it concurrently
    paths = _order(paths)
    if jobs <= 1 or len(paths) <= 1:
        return [execute(p, package_hash) for p in paths]
    # parallel kernels on a small machine: one BLAS thread each, or their spinning threads compete
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    ctx = multiprocessing.get_context("spawn")  # no inherited sqlite handles or kernel sockets
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        return list(pool.map(execute, paths, [package_hash] * len(paths)))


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
