"""pytest set-up for the notebooks: nbval reads the stored form of each notebook, not the reader's file.

``pytest`` runs nbval over ``notebooks/`` (``--nbval-lax`` in ``pyproject.toml``): every notebook is
executed in a fresh kernel, fails on any error, and the cells marked ``# NBVAL_CHECK_OUTPUT`` are
compared with their stored outputs (rounded headline results, ``tools/store_checked_outputs.py``).

A reader may have run and saved a notebook: nbval then reads it as it is stored
(``tools/strip_notebooks.py``): the outputs of every other cell are dropped (so what a reader saved is
never a reference), and the checked cells get an execution count (nbstripout clears the counts, and
nbval compares only cells it takes as run).  The tests under ``tests/`` have their own set-up
(``tests/conftest.py``).

One execution serves everything.  nbval's run of a notebook is the execution the book build and the
tests reuse: the markdown cells' ``{eval}`` inline expressions are evaluated where they stand (one
test item per such cell, which fails if an expression fails, as in JupyterLab's Run All), and
when every item of a notebook has passed, the executed notebook goes into the shared execution
cache (``tests/nbcache.py``, keyed by the stripped notebook and the package).  So CI runs
``pytest notebooks`` first, two notebooks at a time, and the book build then executes nothing.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT / "tests"))

if os.environ.get("PYTEST_XDIST_WORKER"):
    # one BLAS thread per worker and kernel on a small machine (as tests/conftest.py and
    # tests/nbcache.py); the kernels inherit it
    for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")
os.environ.setdefault("TQDM_DISABLE", "1")


def read_for_nbval(path, as_version=4, **kwargs):
    """The notebook at *path* as nbval compares it: stored form, checked cells taken as run."""
    import nbformat
    from strip_notebooks import is_checked

    nb = nbformat.read(path, as_version=as_version, **kwargs)
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        if is_checked(cell) and cell.get("outputs"):
            cell.execution_count = 1
        else:
            cell.outputs = []
            cell.execution_count = None
    return nb


class _NbformatForNbval:
    """nbformat as nbval's plugin sees it: ``read`` gives :func:`read_for_nbval`."""

    def __getattr__(self, name):
        import nbformat

        return read_for_nbval if name == "read" else getattr(nbformat, name)


def _nbval_on(config) -> bool:
    return bool(getattr(config.option, "nbval", False) or getattr(config.option, "nbval_lax", False))


def pytest_configure(config):
    if not _nbval_on(config):
        return
    import nbval.plugin

    nbval.plugin.nbformat = _NbformatForNbval()
    _patch_collect(nbval.plugin.IPyNbFile)
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        import nbcache

        nbcache._cache().db       # the cache's sqlite index, once, before the workers write to it


def _item_class():
    import time

    import pytest

    class _InlineExpressions(pytest.Item):
        """The ``{eval}`` expressions of one markdown cell, evaluated in the notebook's kernel when
        the run reaches the cell (the kernel's ``user_expressions``, as jupyterlab-myst asks)."""

        def __init__(self, *, cell, index, **kw):
            super().__init__(**kw)
            self.cell, self.index = cell, index

        def runtest(self):
            import nbcache

            exprs = nbcache.inline_expressions(self.cell.source)
            kernel = self.parent.kernel
            msg_id = kernel.kc.execute("", silent=True, store_history=False,
                                       user_expressions={str(i): e for i, e in enumerate(exprs)})
            deadline = time.monotonic() + 120
            while True:
                msg = kernel.get_message(stream="shell", timeout=max(0.1, deadline - time.monotonic()))
                if msg["parent_header"].get("msg_id") == msg_id:
                    break
            got = msg["content"].get("user_expressions", {})
            results = []
            for i, e in enumerate(exprs):
                r = got.get(str(i), {"status": "error", "ename": "NoReply", "evalue": e})
                if r.get("status") != "ok":
                    raise AssertionError(f"markdown cell {self.index}: {{eval}}`{e}` failed: "
                                         f"{r.get('ename')}: {r.get('evalue')}")
                results.append({"expression": e, "result": r})
                old = self.parent._tuken_results.get(e)
                if old is not None and old.get("data") != r.get("data"):
                    raise AssertionError(f"markdown cell {self.index}: {{eval}}`{e}` shows {r.get('data')} "
                                         f"here and {old.get('data')} above; give the values names of their own")
                self.parent._tuken_results[e] = r
            self.cell.metadata["user_expressions"] = results

        def reportinfo(self):
            return self.path, 0, f"{self.path.name}::Markdown {self.index}"

    return _InlineExpressions


def _patch_collect(cls):
    if getattr(cls, "_tuken_patched", False):
        return
    collect = cls.collect

    def collect_with_expressions(self):
        import nbcache

        item = _item_class()
        cells = list(collect(self))      # reads self.nb: one item per code cell, in order
        self._tuken_results, self._tuken_failed, self._tuken_t0 = {}, False, None
        out, code = [], iter(cells)
        for i, cell in enumerate(self.nb.cells):
            if cell.cell_type == "code":
                out.append(next(code))
            elif cell.cell_type == "markdown" and nbcache.inline_expressions(cell.source):
                out.append(item.from_parent(self, name=f"Markdown {i}", cell=cell, index=i))
        self._tuken_items = len(out)
        return out

    cls.collect = collect_with_expressions
    cls._tuken_patched = True


def _nb_file(item):
    parent = getattr(item, "parent", None)
    return parent if parent is not None and hasattr(parent, "_tuken_items") else None


def pytest_runtest_setup(item):
    f = _nb_file(item)
    if f is not None and f._tuken_t0 is None:
        import time

        f._tuken_t0, f._tuken_done = time.perf_counter(), 0


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    f = _nb_file(item)
    if f is not None and outcome.get_result().failed:
        f._tuken_failed = True


def pytest_runtest_teardown(item, nextitem):
    """After the last item of a notebook: if all passed, the executed notebook goes to the cache."""
    f = _nb_file(item)
    if f is None:
        return
    f._tuken_done += 1
    if nextitem is not None and _nb_file(nextitem) is f:
        return
    if f._tuken_failed or f._tuken_done != f._tuken_items:
        return
    import copy
    import time

    import nbcache

    run = copy.deepcopy(f.nb)
    count = 0
    code_items = [i for i in f.session.items if getattr(i, "parent", None) is f and hasattr(i, "test_outputs")]
    code_cells = [c for c in run.cells if c.cell_type == "code"]
    if len(code_items) != len(code_cells):
        return
    for cell, it in zip(code_cells, code_items):
        count += 1
        cell.outputs = list(it.test_outputs or [])
        cell.execution_count = count
    for cell in run.cells:
        if cell.cell_type == "markdown":
            cell.metadata.pop("user_expressions", None)
    key = nbcache.inputs_key(nbcache.stripped(run))
    nbcache.store(f.path, run, time.perf_counter() - f._tuken_t0, key, dict(f._tuken_results))


def pytest_collection_modifyitems(config, items):
    """Notebooks in the executor's order (tests/nbcache.py ORDER: the longest first, the scorecard
    after the chapters whose tables it reads back, ch7 last); other items keep their order."""
    if not _nbval_on(config):
        return
    import nbcache

    rank = {name: i for i, name in enumerate(nbcache.ORDER)}

    def key(pair):
        i, item = pair
        f = _nb_file(item)
        if f is None:
            return (0, 0, "", i)
        stem = Path(str(f.path)).stem
        return (1, stem == "ch7_conclusions", rank.get(stem, len(rank)), stem, i)

    items[:] = [it for _, it in sorted(enumerate(items), key=key)]
    for it in items:           # a notebook takes from seconds to minutes: `pytest -m "not slow"` skips them
        if _nb_file(it) is not None:
            it.add_marker(pytest.mark.slow)
