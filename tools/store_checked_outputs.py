"""Store the outputs of a notebook's ``# NBVAL_CHECK_OUTPUT`` cells, and of no other cell.

nbval (``pytest --nbval-lax``) compares a marked cell's fresh output with the output stored in the
notebook.  This tool executes the notebook (or reuses its current execution, ``tests/nbcache.py``),
copies the outputs of exactly the marked cells into the file, and writes the stored form
(``tools/strip_notebooks.py``: every other output stripped, helper cells hidden).  A marked cell
must print a rounded, portable summary (text only: no figure, no widget, no full-precision float),
or this tool refuses it.

Usage: ``python tools/store_checked_outputs.py notebooks/x.ipynb ...``; exits 1 if a notebook fails
to execute, has no marked cell, or a marked cell shows something other than text.
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "tools"))

from strip_notebooks import dumps, is_checked, strip  # noqa: E402

#: a float printed with more than this many significant digits is not a portable summary
MAX_DIGITS = 6
FLOAT = re.compile(r"(?<![\w.])(\d+)\.(\d+)(?![\w.])")


def _texts(outputs):
    for out in outputs:
        if out.get("output_type") == "stream":
            yield out.get("text", "")
        elif out.get("output_type") in ("execute_result", "display_data"):
            yield out.get("data", {}).get("text/plain", "")


def check_output(outputs) -> list[str]:
    """Why *outputs* are not a portable summary (empty: they are)."""
    bad = []
    if not outputs:
        bad.append("no output")
    for out in outputs:
        kind = out.get("output_type")
        if kind == "error":
            bad.append("an error")
        elif kind in ("execute_result", "display_data") and set(out.get("data", {})) - {"text/plain"}:
            bad.append(f"non-text output {sorted(out['data'])}")
    for text in _texts(outputs):
        text = "".join(text)
        for m in FLOAT.finditer(text):
            if len((m.group(1) + m.group(2)).lstrip("0")) > MAX_DIGITS:
                bad.append(f"unrounded float {m.group(0)}")
    return bad


def _coalesce(outputs):
    """Consecutive stream outputs of one stream joined (the kernel splits a print into chunks at
    random points; nbval joins them before comparing), so the stored text is the same every run."""
    out = []
    for o in outputs:
        if (o.get("output_type") == "stream" and out and out[-1].get("output_type") == "stream"
                and out[-1].get("name") == o.get("name")):
            out[-1]["text"] = "".join(out[-1]["text"]) + "".join(o.get("text", ""))
        else:
            out.append(o)
    return out


def store(path: Path) -> list[str]:
    import nbcache

    ex = nbcache.execute(path)
    if ex.error:
        return [f"execution failed:\n{ex.error}"]
    stored = json.loads(path.read_text(encoding="utf-8"))
    code = [c for c in stored["cells"] if c["cell_type"] == "code"]
    run = [c for c in ex.notebook.cells if c.cell_type == "code"]
    if len(code) != len(run):
        return ["the executed copy has another number of code cells"]
    problems, n = [], 0
    for i, (cell, done) in enumerate(zip(code, run)):
        if not is_checked(cell):
            continue
        n += 1
        outs = _coalesce([json.loads(json.dumps(o)) for o in done.get("outputs", [])])
        for o in outs:
            o.pop("execution_count", None) if o.get("output_type") != "execute_result" else None
        bad = check_output(outs)
        if bad:
            problems.append(f"code cell {i}: " + "; ".join(bad))
        cell["outputs"] = outs
    if n == 0:
        problems.append("no cell is marked # NBVAL_CHECK_OUTPUT")
    if problems:
        return problems
    strip(stored)
    path.write_text(dumps(stored), encoding="utf-8")
    return []


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    rc = 0
    for a in args:
        problems = store(Path(a))
        if problems:
            print(f"{a}:", *problems, sep="\n  ")
            rc = 1
        else:
            print(f"{a}: checked outputs stored")
    return rc


if __name__ == "__main__":
    sys.exit(main())
