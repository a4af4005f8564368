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

import ast
import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))

_REF_WORDS = r"(?:Eqs?\.?|Equations?|Tables?|Tab\.|Sections?|Secs?\.?|Figures?|Figs?\.?|Appendix|Chapter|Ch\.?|§|l\.|lines?)"
_NUMBER = re.compile(r"(?<![\w.\-−])[-−]?\d+\.\d+(?![\w.]*\w)")
_REF_ID = r"(?:[A-C](?:\.\d+)+|[A-C]?\d+(?:\.\d+)+)"      # 6.13, A.21, B.1
_REF_RUN = re.compile(_REF_WORDS + r"\s*((?:" + _REF_ID + r"(?:\s*[-–,/]\s*|\s+and\s+|\s+or\s+|\s+to\s+)?)+)")


def _strip(text: str) -> str:
    text = re.sub(r"```.*?```", " ", text, flags=re.S)
    text = re.sub(r"`[^`]*`", " ", text)
    text = re.sub(r"\$\$.*?\$\$", " ", text, flags=re.S)
    text = re.sub(r"\$[^$]*\$", " ", text)
    text = re.sub(r"\{glue(?::\w+)?\}`[^`]*`", " ", text)
    text = re.sub(r"\]\([^)]*\)", "]", text)          # link targets
    text = re.sub(r"</?[A-Za-z][^<>]*>", " ", text)     # html tags (not "r² < 0.88, SE > 6.4")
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


def _backing(source: str) -> str:
    """The parts of a hidden cell that back a number: its ``assert`` statements and its
    ``quoted(...)`` calls (a number in a comment or an assignment backs nothing)."""
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return ""
    parts = []
    for node in ast.walk(tree):
        func = getattr(node, "func", None)
        name = getattr(func, "attr", None) or getattr(func, "id", "")
        if isinstance(node, ast.Assert) or (isinstance(node, ast.Call) and name == "quoted"):
            parts.append(ast.get_source_segment(source, node) or "")
    return "\n".join(parts)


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
            backing += _backing("".join(cells[j]["source"])) + "\n"
            j += 1
        for num in prose_numbers("".join(cell["source"])):
            if not re.search(r"(?<![\d.])" + re.escape(num) + r"(?!\d)", backing):
                out.append((i, num))
    return out


# ----------------------------------------------------------------------------- claims of a status
#: words that claim a printed number is reproduced
CLAIM = re.compile(r"(?<![-\w])(reproduc(?:e|es|ed)|holds?|match(?:es|ed)?|agrees?|agreed)(?![-\w])", re.I)
#: a denial just before the claim word ("is not reproduced", "does not hold", "cannot match")
_DENIAL = re.compile(r"\b(not|no|never|none|neither|nor|fails?|failed|cannot)\b|n't\b", re.I)
#: words that make a sentence a condition, a hypothesis or a claim with exceptions
_CONDITION = re.compile(r"\b(if|whether|unless|except|would|could|might|should|can|expected|why|\?)\b|\?", re.I)
_SRC_WORDS = {"eq": "Eq", "eqs": "Eq", "equation": "Eq", "equations": "Eq", "table": "Table", "tables": "Table"}
_SRC_RUN = re.compile(r"\b(Eqs?|Equations?|Tables?)\.?\s+((?:[A-C]?\d+\.\d+(?:\s*[-–]\s*[A-C]?\d+\.\d+)?"
                      r"(?:\s*,\s*|\s+and\s+|\s+or\s+)?)+)", re.I)


def sources(text: str) -> set[str]:
    """The equations and tables a text names, ranges expanded: ``"Eqs 6.12-6.14"`` ->
    ``{"Eq 6.12", "Eq 6.13", "Eq 6.14"}``."""
    out = set()
    for m in _SRC_RUN.finditer(text):
        kind = _SRC_WORDS[m.group(1).lower().rstrip(".")]
        for part in re.finditer(r"([A-C]?)(\d+)\.(\d+)(?:\s*[-–]\s*([A-C]?)(\d+)\.(\d+))?", m.group(2)):
            pre, ch, lo = part.group(1), part.group(2), int(part.group(3))
            hi = int(part.group(6)) if part.group(6) and part.group(5) == ch else lo
            for k in range(lo, hi + 1):
                out.add(f"{kind} {pre}{ch}.{k}")
    return out


def sentences(text: str) -> list[str]:
    """The sentences of one markdown cell (code, math and glue roles blanked, line breaks joined)."""
    text = re.sub(r"```.*?```", " ", text, flags=re.S)
    text = re.sub(r"\$\$.*?\$\$", " ", text, flags=re.S)
    text = re.sub(r"\$[^$]*\$", " x ", text)
    text = re.sub(r"\{glue(?::\w+)?\}`[^`]*`", " x ", text)
    text = re.sub(r"`[^`]*`", " x ", text)
    out = []
    for block in re.split(r"\n\s*\n|\n(?=\s*(?:#|[*-] |\d+\. |>|\|))", text):   # paragraphs, headings, items
        block = re.sub(r"\s+", " ", block).strip()
        out += [s.strip() for s in re.split(r"(?<=[.!?;])\s+(?=[A-Z*(\[])", block) if s.strip()]
    return out


def positive_claims(text: str) -> list[tuple[str, set[str]]]:
    """(sentence, sources) of every sentence of ``text`` that claims, without denial or condition,
    that something is reproduced, holds, matches or agrees, and names equations or tables."""
    out = []
    for s in sentences(text):
        if _CONDITION.search(s):
            continue
        for m in CLAIM.finditer(s):
            before = " ".join(s[:m.start()].split()[-4:])
            if not _DENIAL.search(before):
                src = sources(s)
                if src:
                    out.append((s, src))
                break
    return out


#: item words a claim may narrow itself to: the word in a sentence -> what the row's item contains
ITEM_WORDS = {r"\bSEs?\b": ("SE",), r"r²|\br2\b|\br\^2": ("r2", "r²"), r"\bdelays?\b": ("delay",),
              r"\bslopes?\b": (" m ", " m"), r"\bintercepts?\b": (" b ", " b"), r"\bdamping\b": ("damping",),
              r"\bmeans?\b": ("mean",), r"\bstandard deviations?\b": (" sd",)}


def item_words(sentence: str) -> list[tuple[str, ...]]:
    """The item words a sentence narrows its claim to (every group must match, e.g. SE and mean)."""
    return [want for pat, want in ITEM_WORDS.items() if re.search(pat, sentence)]


def row_sources(row) -> set[str]:
    """The equations and tables a scorecard row's source names (``"Eq 4.35 / ENGINE"`` -> Eq 4.35)."""
    return sources(row.source.replace("/", " and "))


def overstated(path: Path, card) -> list[tuple[int, str, list[str]]]:
    """(cell, sentence, failing rows) of every positive claim of notebook ``path`` about equations or
    tables whose counted scorecard rows are not all reproduced (or true by construction)."""
    by_source: dict[str, list] = {}
    for rid, row in card.ids().items():
        if row.counted:
            for s in row_sources(row):
                by_source.setdefault(s, []).append((rid, row))
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    out = []
    for i, cell in enumerate(cells):
        if cell["cell_type"] != "markdown":
            continue
        for sentence, src in positive_claims("".join(cell["source"])):
            rows = [(rid, r) for s in sorted(src) for rid, r in by_source.get(s, [])]
            narrow = item_words(sentence)
            if narrow:
                rows = [(rid, r) for rid, r in rows if all(any(w in f" {r.item} " for w in ws) for ws in narrow)
                        or not any(any(w in f" {r.item} " for w in ws) for ws in ITEM_WORDS.values())
                        and False]
            strict = any(m.group(1).lower().startswith("reproduc") for m in CLAIM.finditer(sentence))
            ok = ("reproduced", "by construction") if strict else ("reproduced", "consistent", "by construction")
            bad = [f"{rid} {r.status}" for rid, r in rows if r.status not in ok]
            if rows and bad:
                out.append((i, sentence, bad))
    return out


if __name__ == "__main__":   # pragma: no cover - a report for the notebook authors
    for nb in NOTEBOOKS:
        bad = unbacked(nb)
        print(f"{nb.name}: {len(bad)} unbacked: " + ", ".join(f"[{i}] {n}" for i, n in bad[:40]))
