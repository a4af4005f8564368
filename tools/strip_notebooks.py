"""Put the chapter notebooks into their stored form: no outputs but the checked ones, helper cells hidden.

The notebooks in ``notebooks/`` are kept as ``nbstripout --keep-id`` leaves them (the git filter
contributors install, README "Tests"), with three rules of this project on top:

* the outputs of the cells marked ``# NBVAL_CHECK_OUTPUT`` stay: they are the rounded headline
  results that nbval compares a fresh run against (``pytest --nbval-lax``).  Such a cell carries
  ``"keep_output": true`` in its metadata, so that nbstripout keeps its outputs too; its
  execution count is cleared like every other (the tests read the notebook with the counts of
  the checked cells set, ``conftest.py``).  ``python tools/store_checked_outputs.py`` writes them;
* every other output, execution count, widget state and evaluated inline expression
  (``user_expressions``, which jupyterlab-myst adds to a markdown cell on Run All) goes;
* the cells the book hides (tags ``remove-cell``, ``remove-input``, ``hide-input``) are hidden in
  JupyterLab as well (``metadata.jupyter.source_hidden``; the outputs too for ``remove-cell``), so a
  reader of the live notebook sees what a reader of the book sees;
* the kernel's display name is the one JupyterLab writes on Save (``Python 3 (ipykernel)``).

A reader may open, run and save a notebook freely: the tests and the execution cache read the
stripped form of the file (``tests/nbcache.py``, ``conftest.py``), never the reader's outputs.

Usage: ``python tools/strip_notebooks.py [--check] [notebooks/x.ipynb ...]`` (default: every
notebook in ``notebooks/``).  ``--check`` changes nothing and exits 1 if a notebook is not in its
stored form.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHECK_MARK = "# NBVAL_CHECK_OUTPUT"
#: cell metadata nbstripout removes by default, and what jupyterlab-myst adds on Run All
DROPPED_CELL_KEYS = ("collapsed", "ExecuteTime", "execution", "heading_collapsed", "hidden", "scrolled",
                     "user_expressions")
HIDDEN_SOURCE_TAGS = ("remove-cell", "remove-input", "hide-input")
KERNEL_DISPLAY_NAME = "Python 3 (ipykernel)"
#: the language information ipykernel writes on Save, without the Python version (which differs
#: between readers' machines; the nbstripout filter drops it, FILTER_EXTRA_KEYS)
LANGUAGE_INFO = {"codemirror_mode": {"name": "ipython", "version": 3}, "file_extension": ".py",
                 "mimetype": "text/x-python", "name": "python", "nbconvert_exporter": "python",
                 "pygments_lexer": "ipython3"}
#: what the nbstripout git filter strips besides outputs (README "Tests"): the inline expressions
#: jupyterlab-myst evaluated and the Python version of the kernel that saved the notebook
FILTER_EXTRA_KEYS = "cell.metadata.user_expressions metadata.language_info.version"


def _src(cell) -> str:
    s = cell.get("source", "")
    return "".join(s) if isinstance(s, list) else s


def is_checked(cell) -> bool:
    """A code cell whose output nbval compares (its first line is ``# NBVAL_CHECK_OUTPUT``)."""
    return cell.get("cell_type") == "code" and _src(cell).lstrip().startswith(CHECK_MARK)


def strip(nb: dict) -> bool:
    """Put *nb* into its stored form in place; return True if anything changed."""
    before = json.dumps(nb, sort_keys=True)
    for key in ("widgets", "signature"):
        nb.get("metadata", {}).pop(key, None)
    spec = nb.get("metadata", {}).get("kernelspec", {})
    if spec.get("name") == "python3":
        # the name JupyterLab writes back on Save (ipykernel's kernelspec): stored so, a save
        # changes nothing
        spec["display_name"] = KERNEL_DISPLAY_NAME
        nb["metadata"]["language_info"] = json.loads(json.dumps(LANGUAGE_INFO))
    for cell in nb.get("cells", []):
        md = cell.setdefault("metadata", {})
        for key in DROPPED_CELL_KEYS:
            md.pop(key, None)
        tags = md.get("tags", [])
        hide = any(t in tags for t in HIDDEN_SOURCE_TAGS)
        jup = md.get("jupyter", {})
        # a helper cell's input is folded; its output is not (JupyterLab unfolds it when the cell
        # runs, so a folded output would only make a reader's Save change the file): a cell the
        # book removes prints nothing (tests/test_notebooks.py)
        jup.pop("outputs_hidden", None)
        if hide:
            jup["source_hidden"] = True
        else:
            jup.pop("source_hidden", None)
        if jup:
            md["jupyter"] = jup
        else:
            md.pop("jupyter", None)
        if cell.get("cell_type") != "code":
            continue
        if is_checked(cell):
            md["keep_output"] = True
            for out in cell.get("outputs", []):
                if "execution_count" in out:
                    out["execution_count"] = None
        else:
            md.pop("keep_output", None)
            cell["outputs"] = []
        cell["execution_count"] = None
    return json.dumps(nb, sort_keys=True) != before


def dumps(nb: dict) -> str:
    """The stored text of *nb*, as nbformat (and so nbstripout and JupyterLab) writes it: sources
    and texts split into lines, sorted keys, one-space indent."""
    import nbformat

    text = nbformat.writes(nbformat.from_dict(nb), version=4)
    return text if text.endswith("\n") else text + "\n"


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    check = "--check" in args
    paths = [Path(a) for a in args if a != "--check"] or sorted((ROOT / "notebooks").glob("*.ipynb"))
    dirty = []
    for p in paths:
        text = p.read_text(encoding="utf-8")
        nb = json.loads(text)
        strip(nb)
        if dumps(nb) != text:
            dirty.append(p)
            if not check:
                p.write_text(dumps(nb), encoding="utf-8")
    if check and dirty:
        print("notebooks not in their stored form (run python tools/strip_notebooks.py):",
              *[str(p) for p in dirty], sep="\n  ")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
