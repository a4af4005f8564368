"""Find the computed-looking numbers in a notebook's prose that no code backs.

A decimal number in a markdown cell of ``notebooks/*.ipynb`` is *backed* when

* it is inserted by myst-nb: inside a ``{glue:text}`` / ``{glue}`` role (then it is not in the
  source at all), or
* a hidden code cell (tag ``remove-cell``) directly after the markdown cell (possibly after
  other hidden cells) contains the same digits, either in an ``assert`` (a computed number,
  checked at the printed precision) or in a call ``ref.quoted("0.36", ...)`` of
  :func:`tuken.reference.quoted`, which marks a value quoted from the dissertation and fails
  unless that text is typed in ``tuken/data/printed/``.

References that look like decimals (``Eq 6.13``, ``Tables 6.8-6.11``, ``Section 5.5.1``,
``Figure 4.9``, erratum ids ``E6.4``) and numbers inside inline code or math are not prose numbers.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))

_REF_WORDS = r"(?:Eqs?\.?|Equations?|Tables?|Tab\.|Sections?|Secs?\.?|Figures?|Figs?\.?|Appendix|Chapter|Ch\.?|§|l\.|lines?)"
_NUMBER = re.compile(r"(?<![\w.\-−])[-−]?\d+\.\d+(?![\w.]*\w)")
_REF_RUN = re.compile(_REF_WORDS + r"\s*((?:[A-C]?\d+(?:\.\d+)+(?:\s*[-–,/]\s*|\s+and\s+|\s+or\s+|\s+to\s+)?)+)")


def _strip(text: str) -> str:
    text = re.sub(r"```.*?```", " ", text, flags=re.S)
    text = re.sub(r"`[^`]*`", " ", text)
    text = re.sub(r"\$\$.*?\$\$", " ", text, flags=re.S)
    text = re.sub(r"\$[^$]*\$", " ", text)
    text = re.sub(r"\{glue(?::\w+)?\}`[^`]*`", " ", text)
    text = re.sub(r"\]\([^)]*\)", "]", text)          # link targets
    text = re.sub(r"<[^>]+>", " ", text)                # html tags
    text = re.sub(r"^#+\s*[A-C]?[\d.]+", " ", text, flags=re.M)   # section numbers of headings
    return text


def prose_numbers(text: str) -> list[str]:
    """The decimal numbers of one markdown cell that are not references."""
    text = _strip(text)
    text = _REF_RUN.sub(" ", text)
    text = re.sub(r"(?<=\d)[-–](?=\d)", " ", text)      # a range a-b: two numbers
    return [m.group(0).replace("−", "-").lstrip("-") for m in _NUMBER.finditer(text)]


def _hidden(cell) -> bool:
    return cell["cell_type"] == "code" and "remove-cell" in cell.get("metadata", {}).get("tags", [])


def unbacked(path: Path) -> list[tuple[int, str]]:
    """(cell index, number) of every prose number of notebook ``path`` that nothing backs."""
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    out = []
    for i, cell in enumerate(cells):
        if cell["cell_type"] != "markdown":
            continue
        backing = ""
        j = i + 1
        while j < len(cells) and _hidden(cells[j]):
            backing += "".join(cells[j]["source"]) + "\n"
            j += 1
        for num in prose_numbers("".join(cell["source"])):
            if not re.search(r"(?<![\d.])" + re.escape(num) + r"(?!\d)", backing):
                out.append((i, num))
    return out


if __name__ == "__main__":   # pragma: no cover - a report for the notebook authors
    for nb in NOTEBOOKS:
        bad = unbacked(nb)
        print(f"{nb.name}: {len(bad)} unbacked: " + ", ".join(f"[{i}] {n}" for i, n in bad[:40]))
