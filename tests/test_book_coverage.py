"""The book covers every table and figure of the dissertation (issue: the book), and the scorecard
scores every numeric item of the list."""
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

TABLES = (["3.1", "4.1", "4.2", "4.3", "5.1"] + [f"6.{i}" for i in range(1, 14)]
          + [f"B.{i}" for i in range(1, 7)])
FIGURES = (["3.2", "3.3", "4.1"] + [f"4.{i}" for i in range(2, 11)] + [f"5.{i}" for i in range(1, 7)]
           + [f"6.{i}" for i in range(1, 11)])
EQUATIONS = (["4.20", "4.35", "5.23", "5.24", "5.25", "5.31"] + [f"6.{i}" for i in range(1, 21)]
             + ["6.23", "6.24"])


def _book_text() -> str:
    """Markdown of every page in the toc: notebook markdown cells and prose pages."""
    parts = []
    for line in (ROOT / "_toc.yml").read_text().splitlines():
        m = re.match(r"\s*(?:-\s*)?(?:root|file):\s*(\S+)", line)
        if not m:
            continue
        stem = ROOT / m.group(1)
        if stem.with_suffix(".ipynb").exists():
            nb = json.loads(stem.with_suffix(".ipynb").read_text(encoding="utf-8"))
            parts += ["".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown"]
        elif stem.with_suffix(".md").exists():
            parts.append(stem.with_suffix(".md").read_text())
        else:
            raise AssertionError(f"toc entry {m.group(1)} has no page")
    return "\n".join(parts)


def mentioned(text: str, words: str) -> set[str]:
    """Numbers cited after ``words`` (a regex such as ``Tables?``), with lists and ranges expanded:
    "Tables 6.1-6.4", "Figs 6.9/6.10", "Tables B.3-B.6", "Tables 6.5, 6.7 and 6.12"."""
    found = set()
    num = r"(?:[0-9]|B)\.\d+"
    for m in re.finditer(rf"(?:{words})\s*({num}(?:\s*(?:[-–/,]|and)\s*(?:{num}|\d+(?![.\d])))*)", text):
        items = re.findall(rf"[-–/,]|and|{num}|\d+", m.group(1))
        prev = None
        pending_range = False
        for tok in items:
            if tok in ("-", "–"):
                pending_range = True
                continue
            if tok in ("/", ",", "and"):
                continue
            if "." not in tok and prev:            # "6.9/10" style: same chapter
                tok = prev.split(".")[0] + "." + tok
            if pending_range and prev and prev.split(".")[0] == tok.split(".")[0]:
                head = prev.split(".")[0]
                for k in range(int(prev.split(".")[1]) + 1, int(tok.split(".")[1])):
                    found.add(f"{head}.{k}")
            found.add(tok)
            prev, pending_range = tok, False
    return found


@pytest.fixture(scope="module")
def text():
    return _book_text()


def test_mentioned_expands_lists_and_ranges():
    got = mentioned("see Tables 6.1-6.4 and Figs 6.9/6.10; Table B.3-B.6, Tables 6.5, 6.7 and 6.12", r"Tables?|Figs?\.?")
    assert {"6.1", "6.2", "6.3", "6.4", "6.9", "6.10", "B.3", "B.4", "B.5", "B.6", "6.5", "6.7", "6.12"} <= got
    assert "6.6" not in got and "6.8" not in got


@pytest.mark.parametrize("number", TABLES)
def test_every_table_is_in_the_book(text, number):
    assert number in mentioned(text, r"Tables?"), f"Table {number} is not discussed in the book"


@pytest.mark.parametrize("number", FIGURES)
def test_every_figure_is_in_the_book(text, number):
    assert number in mentioned(text, r"Figures?|Figs?\.?"), f"Figure {number} is not in the book"


@pytest.fixture(scope="module")
def sources():
    # the scorecard notebook's collection, from the on-disk cache keyed by the package's source hash
    from tuken.scorecard import collect_cached
    card = collect_cached()
    return {r.source for t in card.groups.values() for r in t}


def _covered(sources, prefix):
    return any(re.match(rf"{re.escape(prefix)}(?![0-9.])", s) for s in sources)


@pytest.mark.parametrize("number", TABLES)
def test_scorecard_scores_every_table(sources, number):
    assert _covered(sources, f"Table {number}"), f"no scorecard row for Table {number}"


@pytest.mark.parametrize("number", EQUATIONS)
def test_scorecard_scores_every_equation(sources, number):
    assert _covered(sources, f"Eq {number}"), f"no scorecard row for Eq {number}"
