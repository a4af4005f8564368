"""Code cells stay readable (issue 15): no code line over 88 characters, no code cell over
15 lines, in every notebook of the book.

Hidden assert cells (tag ``remove-cell``) are exempt from the cell-length limit only: the
reader never sees them, and they hold one check per claim of the prose above them; their
lines still obey the 88-character limit, so they stay readable in JupyterLab.
"""
import json
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
MAX_LINE, MAX_LINES = 88, 15


def code_cells(path):
    for i, cell in enumerate(json.loads(path.read_text(encoding="utf-8"))["cells"]):
        if cell["cell_type"] == "code":
            yield i, "".join(cell["source"]), cell.get("metadata", {}).get("tags", [])


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 13


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_code_lines_and_cells_are_short(path):
    problems = []
    for i, src, tags in code_cells(path):
        lines = src.rstrip("\n").split("\n")
        for k, line in enumerate(lines, 1):
            if len(line) > MAX_LINE:
                problems.append(f"cell {i}, line {k}: {len(line)} characters: {line.strip()[:60]}...")
        if len(lines) > MAX_LINES and "remove-cell" not in tags:
            problems.append(f"cell {i}: {len(lines)} lines (first: {lines[0][:60]!r})")
    assert not problems, f"{path.name}:\n" + "\n".join(problems)


def test_the_check_catches_a_long_line_and_a_long_cell(tmp_path):
    nb = {"cells": [{"cell_type": "code", "metadata": {}, "source": ["x = 1\n"] * 16},
                    {"cell_type": "code", "metadata": {"tags": ["remove-cell"]},
                     "source": ["assert True\n"] * 20 + ["y = '" + "a" * 90 + "'"]}]}
    p = tmp_path / "bad.ipynb"
    p.write_text(json.dumps(nb))
    with pytest.raises(AssertionError) as err:
        test_code_lines_and_cells_are_short(p)
    assert "cell 0: 16 lines" in str(err.value) and "cell 1, line 21" in str(err.value)
    assert "cell 1: 21 lines" not in str(err.value)
