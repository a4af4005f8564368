"""Re-execute notebooks in place so their stored outputs (which nbval compares) are current.

Usage: ``python tests/refresh_notebooks.py [notebooks/x.ipynb ...]`` (default: every notebook in
``notebooks/``).  Runs each with nbclient in the notebook's own folder, then drops the stored
ipywidgets state from the metadata (the static book does not load widget JS, and the state is
large and changes every run).
"""
from __future__ import annotations

import sys
from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]


def refresh(path: Path, timeout: int = 900) -> None:
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=timeout, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    nb.metadata.pop("widgets", None)
    nbformat.write(nb, path)


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    paths = [Path(a) for a in args] or sorted((ROOT / "notebooks").glob("*.ipynb"))
    for p in paths:
        print(f"executing {p}")
        refresh(p.resolve())
    return 0


if __name__ == "__main__":
    sys.exit(main())
