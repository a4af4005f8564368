"""Move the maintainers' "Provenance" dropdowns out of the reader's text into the cell's metadata.

A dropdown such as::

    ```{dropdown} Provenance
    Engineering notes behind this paragraph: F2; F6 (errata page and the project's findings files).
    ```

points a reader to finding ids and files that the book does not publish.  This tool removes every
such dropdown (a ``Provenance`` dropdown whose text is an "Engineering notes behind this ..."
line) from the markdown cells and keeps its text in the cell's metadata, ``metadata.provenance``
(a list of strings), where maintainers find it and no reader sees it (nbstripout keeps it; the book
and JupyterLab do not render it).  A Provenance dropdown with other text is left alone.

Usage: ``python tools/move_provenance_notes.py [--check] notebooks/x.ipynb ...``; re-runnable;
``--check`` exits 1 if a notebook still has such a dropdown.  Then run
``python tools/strip_notebooks.py`` on the same notebooks.
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

OPEN = re.compile(r"^(`{3,}|:{3,})\{dropdown\}\s+Provenance\s*$")
NOTE = re.compile(r"^\s*Engineering notes behind this\b")


def _src(cell) -> str:
    s = cell.get("source", "")
    return "".join(s) if isinstance(s, list) else s


def move(cell) -> int:
    """Move the cell's provenance dropdowns into its metadata; return how many."""
    lines = _src(cell).split("\n")
    out, notes, i = [], [], 0
    while i < len(lines):
        m = OPEN.match(lines[i].strip())
        if m:
            fence = m.group(1)
            j = next((k for k in range(i + 1, len(lines)) if lines[k].strip() == fence), None)
            body = "\n".join(lines[i + 1:j]) if j is not None else ""
            if j is not None and NOTE.match(body):
                notes.append(body.strip())
                while out and not out[-1].strip():
                    out.pop()
                i = j + 1
                continue
        out.append(lines[i])
        i += 1
    if notes:
        text = "\n".join(out).rstrip("\n")
        if _src(cell).endswith("\n"):
            text += "\n"
        cell["source"] = text.splitlines(keepends=True)
        cell.setdefault("metadata", {}).setdefault("provenance", []).extend(notes)
    return len(notes)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    check = "--check" in args
    rc = 0
    for a in [a for a in args if a != "--check"]:
        p = Path(a)
        nb = json.loads(p.read_text(encoding="utf-8"))
        n = sum(move(c) for c in nb["cells"] if c["cell_type"] == "markdown")
        if check:
            if n:
                print(f"{p}: {n} Provenance dropdowns with engineering notes")
                rc = 1
            continue
        if n:
            p.write_text(json.dumps(nb, indent=1, ensure_ascii=False, sort_keys=True) + "\n", encoding="utf-8")
            print(f"{p}: {n} moved")
    return rc


if __name__ == "__main__":
    sys.exit(main())
