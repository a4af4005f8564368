"""Move engineering-note references out of a notebook's visible prose into Provenance dropdowns.

The book's reader sees the argument; the finding ids ("finding S18", "(C10)") and the paths of
the engineers' notes go into a closed ``{dropdown} Provenance`` at the end of the same markdown
cell, where a maintainer still finds them.  Usage: ``python tools/provenance.py NOTEBOOK...``
(rewrites the notebooks in place; prints what it moved).
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from tuken.reference import split_provenance


def move(text: str) -> tuple[str, list[str]]:
    """Return the prose without note references, and the references removed
    (:func:`tuken.reference.split_provenance`, the package's one such function), with a
    Provenance dropdown holding them at the end."""
    if "{dropdown} Provenance" in text:
        return text, []
    out, refs = split_provenance(text)
    if not refs:
        return text, []
    out = re.sub(r"\n{3,}", "\n\n", out).rstrip()
    uniq = "; ".join(dict.fromkeys(refs))
    out += ("\n\n```{dropdown} Provenance\nEngineering notes behind this cell: " + uniq
            + " (the errata page and the project's findings files).\n```\n")
    return out, refs


def main(argv: list[str]) -> int:
    for p in map(Path, argv):
        nb = json.loads(p.read_text(encoding="utf-8"))
        n = 0
        for cell in nb["cells"]:
            if cell["cell_type"] != "markdown":
                continue
            src = "".join(cell["source"])
            new, refs = move(src)
            if refs:
                cell["source"] = new.splitlines(True)
                n += 1
                print(f"{p.name}: moved {refs}")
        p.write_text(json.dumps(nb, indent=1, sort_keys=True, ensure_ascii=False) + "\n", encoding="utf-8")
        print(f"{p}: {n} cells")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
