"""Every chapter notebook executes without error, what it shows a reader is rounded, and it is stored stripped.

The notebooks are executed once per change of their inputs: by nbval under ``pytest``
(``conftest.py``) or by ``tests/nbcache.py``, into the book build's jupyter-cache; these tests reuse
that execution.  The science in a notebook is checked by its own ``assert`` cells (hidden from the
book), by the package tests, and by nbval's comparison of the cells marked
``# NBVAL_CHECK_OUTPUT`` (rounded headline results) with their stored outputs.  No other output is
stored: ``test_notebooks_are_stored_without_outputs`` checks what git stores (the index), so a
reader's Run All and Save, which keeps their outputs in their working file, changes nothing here.
"""
from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest
from nbcache import NOTEBOOKS, ROOT, execute

sys.path.insert(0, str(ROOT / "tools"))
from strip_notebooks import FILTER_EXTRA_KEYS, LANGUAGE_INFO, dumps, is_checked, strip  # noqa: E402

FLOAT = re.compile(r"(?<![\w.])(\d+)\.(\d+)(?:[eE][-+]?\d+)?(?![\w.])")
MAX_DIGITS = 8  # a float printed with more significant digits is a raw repr, not for a reader
# digits a reader is not shown: hex addresses, hashes, pixel sizes of figures
IGNORED = re.compile(r"0x[0-9a-fA-F]+|[0-9a-f]{32,}")


def _texts(nb):
    """(cell index, text) for every plain-text or HTML output of every code cell, and every
    evaluated inline expression of a markdown cell."""
    for i, cell in enumerate(nb.cells):
        for item in cell.get("metadata", {}).get("user_expressions", []):
            yield i, item["result"].get("data", {}).get("text/plain", "")
        if cell.cell_type != "code":
            continue
        for out in cell.get("outputs", []):
            if out.get("output_type") == "stream":
                yield i, out.get("text", "")
            for mime in ("text/plain", "text/html", "text/markdown", "text/latex"):
                data = out.get("data", {}).get(mime)
                if data:
                    yield i, data if isinstance(data, str) else "".join(data)


@pytest.fixture(scope="module", params=NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def executed(request):
    return execute(request.param)


@pytest.mark.slow
def test_notebook_executes(executed):
    assert executed.error is None, f"{executed.path.name} failed:\n{executed.error}"


@pytest.mark.slow
def test_shown_numbers_are_rounded(executed):
    """No output shows a float with more than 8 significant digits (issue: raw field dumps)."""
    assert executed.error is None, f"{executed.path.name} did not execute"
    bad = []
    for i, text in _texts(executed.notebook):
        clean = IGNORED.sub("", text)
        for m in FLOAT.finditer(clean):
            if len((m.group(1) + m.group(2)).lstrip("0")) > MAX_DIGITS:
                bad.append(f"cell {i}: ...{clean[max(0, m.start() - 40):m.end() + 10]!r}")
    assert not bad, f"{executed.path.name} shows unrounded floats:\n" + "\n".join(bad[:20])


@pytest.mark.slow
def test_cells_the_book_removes_show_nothing(executed):
    """A ``remove-cell`` cell (set-up, prose numbers, claims) produces no output: the book leaves it
    out, and JupyterLab would show its output (its input is folded, but running a cell unfolds
    what it prints), so the live page would read differently from the built one."""
    assert executed.error is None, f"{executed.path.name} did not execute"
    shown = [f"cell {i}: {c.outputs[0].get('output_type')} from {c.source.splitlines()[-1][:60]!r}"
             for i, c in enumerate(executed.notebook.cells)
             if c.cell_type == "code" and "remove-cell" in c.get("metadata", {}).get("tags", []) and c.get("outputs")]
    assert not shown, f"{executed.path.name}: hidden cells with output:\n" + "\n".join(shown)


def _stored(path):
    """The text git stores for *path* (its index entry), or the file itself outside a git checkout
    or for a notebook not yet added."""
    rel = path.relative_to(ROOT).as_posix()
    try:
        out = subprocess.run(["git", "show", f":{rel}"], cwd=ROOT, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        out = None
    if out is not None and out.returncode == 0:
        return out.stdout
    return path.read_text(encoding="utf-8")


def test_notebooks_are_stored_without_outputs():
    """What git stores of a notebook carries no outputs but those of its ``# NBVAL_CHECK_OUTPUT``
    cells (nbval's references, which must be there), no execution counts, no widget state, no
    evaluated inline expressions, and its helper cells hidden: the form that
    ``tools/strip_notebooks.py`` and the nbstripout git filter write.  A reader's saved outputs in the
    working file are not what git stores, so Run All and Save leave this test green."""
    dirty = []
    for p in NOTEBOOKS:
        text = _stored(p)
        nb = json.loads(text)
        for i, cell in enumerate(nb["cells"]):
            if cell["cell_type"] != "code":
                continue
            if is_checked(cell) and not cell.get("outputs"):
                dirty.append(f"{p.name} cell {i}: a # NBVAL_CHECK_OUTPUT cell without its stored output "
                             "(python tools/store_checked_outputs.py)")
        clean = json.loads(text)
        strip(clean)
        if dumps(clean) != text:
            dirty.append(f"{p.name}: not in its stored form (python tools/strip_notebooks.py)")
    assert not dirty, "\n".join(dirty)


def test_the_readme_filter_strips_what_a_save_adds():
    """The nbstripout filter of README "Tests" drops what a reader's Save writes that the stored
    form has not (the Python version, the inline expressions), and the stored form carries the
    language information ipykernel writes (so a Save changes nothing else)."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert f'git config filter.nbstripout.extrakeys "{FILTER_EXTRA_KEYS}"' in readme
    for p in NOTEBOOKS:
        info = json.loads(_stored(p))["metadata"]["language_info"]
        assert info == LANGUAGE_INFO, p.name


def test_every_notebook_checks_its_headline_results():
    """Each notebook has at least one ``# NBVAL_CHECK_OUTPUT`` cell, so nbval compares something."""
    missing = [p.name for p in NOTEBOOKS
               if not any(is_checked(c) for c in json.loads(p.read_text(encoding="utf-8"))["cells"])]
    assert not missing, f"notebooks without a # NBVAL_CHECK_OUTPUT cell: {missing}"


def _reader_text(path):
    """What a reader of the page can see or open: the markdown (dropdowns included) and the source
    of the code cells the book shows (comments included)."""
    if path.suffix == ".md":
        return path.read_text(encoding="utf-8")
    parts = []
    for cell in json.loads(path.read_text(encoding="utf-8"))["cells"]:
        tags = cell.get("metadata", {}).get("tags", [])
        if cell["cell_type"] == "code" and any(t in tags for t in ("remove-cell", "remove-input")):
            continue
        parts.append("".join(cell["source"]))
    return "\n".join(parts)


BOOK_PAGES = NOTEBOOKS + sorted((ROOT / "book").glob("*.md"))


@pytest.mark.parametrize("path", BOOK_PAGES, ids=[p.name for p in BOOK_PAGES])
def test_no_maintainer_notes_reach_the_reader(path):
    """No finding id, reference to the unpublished engineering notes, transcription line number,
    path into book/findings or project history in a page's text, its dropdowns or its shown code
    (the rules of tests/book_check.py, which also checks the built pages)."""
    from book_check import internal_notes

    name = path.relative_to(ROOT).with_suffix("").as_posix()
    text = _reader_text(path)
    text = re.sub(r"# NBVAL_\w+", "", text)      # the markers of hidden checked cells
    assert not internal_notes("", text, name), internal_notes("", text, name)


def test_the_notes_check_catches_todays_notes():
    from book_check import internal_notes

    for note in ("Engineering notes behind this paragraph: F2; F6",
                 "finding S10 of book/findings/findings_strategies.md", "# finding S18",
                 "(the engineering notes)", "(** the engineering notes**)",
                 "line 2689, line 2690", "The tables above were scored with the configuration this "
                 "book used before it followed the listing"):
        assert internal_notes("", note, "notebooks/x"), note
    assert not internal_notes("", "Eqs 6.3-6.9, Table 5.1, model 2, 1.45 rad/s, Figure 3.2", "notebooks/x")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_no_control_characters_in_the_text(path):
    """A TAB or other control character in markdown is a typing slip (a "\\tau" became TAB + "au")."""
    bad = []
    for i, cell in enumerate(json.loads(path.read_text(encoding="utf-8"))["cells"]):
        if cell["cell_type"] == "markdown":
            text = "".join(cell["source"])
            bad += [f"cell {i}: {text[max(0, m.start() - 30):m.end() + 10]!r}"
                    for m in re.finditer(r"[\x00-\x08\x09\x0b-\x1f]", text)]
    assert not bad, bad
