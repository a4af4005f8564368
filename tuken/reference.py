"""Printed reference data of Tuken (1991): tables, numbered equations and claims.

The dissertation's printed tables (3.1, 4.1-4.3, 5.1, 6.1-6.13, B.1-B.6), the
coefficients of every equation with printed numbers (4.19-4.20, 4.35,
5.23-5.25, 5.31, 6.1-6.24) and the scalar numbers printed in the running text
of Chapters 4-6 are typed once, as JSON, in ``tuken/data/printed/``. This
module loads them so that notebooks and tests can show *printed* next to
*reproduced* values.

These are reference values only. No tuken function returns them as its own
result; misprints are typed as printed and described in each entry's ``notes``
(and in ``book/findings/findings_printed.md``), never corrected.

Every number keeps the text it was printed with: numbers in the JSON files are
parsed into :class:`PrintedNumber`, a ``float`` that also carries ``.text``
(e.g. ``"0.960"``) and ``.half_unit`` (half a unit of the last printed digit,
0.0005 for ``"0.960"``), which is the rounding tolerance of the printed value.

Findings (details, evidence and the tests that assert them:
``book/findings/findings_printed.md``): the one-shot designs of Eqs 6.3-6.17 follow the
listing's tau = 0.30 s, not the text's 0.25 s; the safe controller and
compensator (Eqs 5.23-5.25, 5.31) use a plant gain of about 5.64, not Eq 4.35's
5.55; Eqs 6.12-6.13 and 6.18-6.20 do not solve the pole-placement equation for
their stated plant; several roots of Tables 6.2/6.4 and two entries of Table
6.11 do not follow from Tables 6.1/6.3/6.9; Tables 6.5/6.7/6.12 do not follow
from the per-test Tables B.3-B.6; Table 5.1's SE limits do not follow from
Table 3.1; most "not significant" t-test outcomes of Secs 6.4-6.5 are
contradicted by Eqs 6.21-6.22 on the printed statistics; Sec 6.6 swaps the two
prefilters; Sec 6.1 attributes the zero-cancellation improvement to the wrong
case.

Example
-------
>>> from tuken import reference
>>> t = reference.load("6.1")
>>> t.column("a_1")[:2]
[1.29, 3.86]
>>> reference.claim("reference_work_bhp_hr")
5.46
>>> reference.equation("6.3")["num"]
(1, -0.205, -0.795)
"""
from __future__ import annotations

import difflib
import html
import json
import re
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from typing import Any

from .text import format_value, provenance_html, split_line_refs, split_provenance

__all__ = [
    "format_value",
    "split_provenance",
    "split_line_refs",
    "PrintedNumber",
    "Column",
    "PrintedTable",
    "load",
    "available",
    "claim",
    "claims",
    "equation",
    "from_dict",
    "half_unit",
    "SEED_LINES",
    "quoted",
]

#: Number of lines of the dissertation text the ``source_lines`` refer to
#: (``/work/shared/seed/000_e9f129a275f5b287.txt``).
SEED_LINES = 4914

KINDS = ("table", "equation", "claim")
COLUMN_TYPES = ("number", "string", "latex", "bool", "number[]", "complex[]", "term[]")
_REQUIRED = ("id", "kind", "title", "section", "source_lines", "columns", "rows", "notes")
_COLUMN_KEYS = {"name", "unit", "type", "scale", "label"}


class PrintedNumber(float):
    """A float that remembers how it was printed.

    ``PrintedNumber("0.960")`` equals 0.96 and has ``.text == "0.960"``,
    ``.decimals == 3`` and ``.half_unit == 0.0005``. Arithmetic returns plain
    floats.
    """

    __slots__ = ("text",)

    def __new__(cls, text: str):
        if not isinstance(text, str):
            raise TypeError(f"PrintedNumber takes the printed text, got {type(text).__name__}")
        value = float.__new__(cls, text)
        value.text = text
        return value

    @property
    def decimals(self) -> int:
        """Number of printed digits after the decimal point (negative for 1e3-style)."""
        mantissa, _, exponent = self.text.lower().partition("e")
        frac = mantissa.partition(".")[2]
        return len(frac) - (int(exponent) if exponent else 0)

    @property
    def half_unit(self) -> float:
        """Half a unit of the last printed digit: the rounding error bound."""
        return 0.5 * 10.0 ** (-self.decimals)

    def __repr__(self) -> str:
        return self.text

    __str__ = __repr__

    def __reduce__(self):
        return (PrintedNumber, (self.text,))


def half_unit(value: Any) -> float:
    """Rounding bound of a printed value: half a unit of its last digit.

    Integers count as printed without decimals (0.5); a :class:`PrintedNumber`
    uses its printed text. Plain floats have no printed text: ``TypeError``.
    """
    if isinstance(value, PrintedNumber):
        return value.half_unit
    if isinstance(value, bool):
        raise TypeError("a bool has no printed precision")
    if isinstance(value, int):
        return 0.5
    raise TypeError(f"{value!r} is not a printed number (PrintedNumber or int)")


@dataclass(frozen=True)
class Column:
    """One column: ``name``, ``unit`` (None if dimensionless or mixed), cell
    ``type`` (see ``COLUMN_TYPES``), ``scale`` (printed value * scale = value;
    e.g. 1e-3 for a column headed "b_1 10^-3") and an optional LaTeX ``label``."""

    name: str
    unit: str | None = None
    type: str = "number"
    scale: float | None = None
    label: str | None = None

    @property
    def heading(self) -> str:
        text = self.name
        if self.scale not in (None, 1):
            text += f" (\u00d7{self.scale:g})"
        if self.unit:
            text += f" [{self.unit}]"
        return text


@dataclass(frozen=True)
class PrintedTable:
    """A printed table, equation group or list of claims, as typed from the text.

    Fields follow the JSON data model: ``id`` (e.g. "6.1", "eq6.3-6.5"),
    ``kind`` ("table" | "equation" | "claim"), ``title`` (the caption),
    ``section``, ``source_lines`` (first, last line in the seed text),
    ``columns``, ``rows`` (tuples; blank printed cells are None) and ``notes``
    (misprints and how the entry was typed). ``file`` is the JSON file name.
    """

    id: str
    kind: str
    title: str
    section: str
    source_lines: tuple[int, int]
    columns: tuple[Column, ...]
    rows: tuple[tuple, ...]
    notes: tuple[str, ...]
    file: str = ""

    @property
    def column_names(self) -> list[str]:
        return [c.name for c in self.columns]

    def _index(self, name: str) -> int:
        for i, c in enumerate(self.columns):
            if c.name == name:
                return i
        raise KeyError(f"{self.label}: no column {name!r}; columns are {self.column_names}")

    def column(self, name: str) -> list:
        """The values of column ``name``, top to bottom (None for blank cells)."""
        i = self._index(name)
        return [row[i] for row in self.rows]

    def as_dicts(self) -> list[dict]:
        """Rows as dicts keyed by column name."""
        names = self.column_names
        return [dict(zip(names, row)) for row in self.rows]

    def where(self, **criteria) -> list[dict]:
        """Rows (as dicts) whose cells equal every ``column=value`` given."""
        for name in criteria:
            self._index(name)
        return [d for d in self.as_dicts() if all(d[k] == v for k, v in criteria.items())]

    def row(self, **criteria) -> dict:
        """The single row matching ``column=value`` criteria; KeyError if none or several."""
        found = self.where(**criteria)
        if len(found) != 1:
            raise KeyError(f"{self.label}: {len(found)} rows match {criteria}, expected exactly 1")
        return found[0]

    @property
    def label(self) -> str:
        if self.kind == "table":
            return f"Table {self.id}"
        if self.kind == "equation":
            return "Eqs " + self.id[2:] if "-" in self.id else "Eq " + self.id[2:]
        return f"Claims {self.id}"

    # ---------------------------------------------------------------- display
    def to_text(self) -> str:
        """Plain-text rendering (tab separated) with caption and notes."""
        lines = [f"{self.label}: {self.title}  (Sec {self.section}, lines "
                 f"{self.source_lines[0]}-{self.source_lines[1]})"]
        lines.append("\t".join(c.heading for c in self.columns))
        for row in self.rows:
            lines.append("\t".join(_fmt(v, c) for v, c in zip(row, self.columns)))
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_text()

    def _repr_html_(self) -> str:
        esc = html.escape

        def cell(v, c):
            text = esc(_fmt(v, c))
            # LaTeX columns are typeset by MathJax in the book: delimit them as inline math
            is_tex = c.type == "latex" or c.name == "latex"
            return f"\\({text}\\)" if is_tex and v is not None else _inline_math(text)

        head = "".join(f"<th>{esc(c.heading)}</th>" for c in self.columns)
        body = "".join(
            "<tr>" + "".join(f"<td>{cell(v, c)}</td>" for v, c in zip(row, self.columns)) + "</tr>"
            for row in self.rows
        )
        refs: list[str] = []
        clean = []
        for n in self.notes:
            text, found = split_line_refs(n)
            clean.append(text)
            refs += found
        notes = "".join(f"<li>{esc(n)}</li>" for n in clean)
        return (
            f'<table class="tuken-printed">'
            f"<caption>{esc(self.label)}: {_inline_math(esc(self.title))} "
            f"<small title='transcription lines {self.source_lines[0]}-{self.source_lines[1]}'>"
            f"(printed; Section {esc(self.section)})</small></caption>"
            f"<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
            + (f"<ul class='tuken-printed-notes'>{notes}</ul>" if notes else "")
            + provenance_html(refs)
        )


def _inline_math(text: str) -> str:
    """``$...$`` spans of a printed title or cell as ``\\(...\\)`` (the delimiters MathJax 3 uses here)."""
    return re.sub(r"\$([^$]+)\$", r"\\(\1\\)", text)


def _fmt(value: Any, column: Column) -> str:
    if value is None:
        return "\u2014"
    if column.type == "complex[]":
        return ", ".join(format_value(complex(z), 6) for z in value) if value else "\u2014"
    if column.type == "number[]":
        return "[" + ", ".join(str(v) for v in value) + "]"
    if column.type == "term[]":
        return "; ".join(f"{c}\u00b7\u03bb^{p}\u00b7f_(k-{s})" for s, c, p in value)
    return str(value)


# -------------------------------------------------------------- validation
def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _check_cell(value: Any, ctype: str, where: str) -> Any:
    """Validate one cell and convert it to its Python form."""
    if value is None:
        return None
    if ctype == "number":
        if not _is_number(value):
            raise ValueError(f"{where}: expected a number or null, got {value!r}")
        return value
    if ctype in ("string", "latex"):
        if not isinstance(value, str):
            raise ValueError(f"{where}: expected a string or null, got {value!r}")
        return value
    if ctype == "bool":
        if not isinstance(value, bool):
            raise ValueError(f"{where}: expected true/false or null, got {value!r}")
        return value
    if ctype == "number[]":
        if not isinstance(value, list) or not all(_is_number(v) for v in value):
            raise ValueError(f"{where}: expected a list of numbers, got {value!r}")
        return tuple(value)
    if ctype == "complex[]":
        if not isinstance(value, list) or not all(
            isinstance(p, list) and len(p) == 2 and all(_is_number(v) for v in p) for p in value
        ):
            raise ValueError(f"{where}: expected a list of [re, im] pairs, got {value!r}")
        return tuple(complex(p[0], p[1]) for p in value)
    if ctype == "term[]":
        if not isinstance(value, list) or not all(
            isinstance(t, list) and len(t) == 3 and all(_is_number(v) for v in t) for t in value
        ):
            raise ValueError(f"{where}: expected a list of [shift, coefficient, power] triples, got {value!r}")
        return tuple(tuple(t) for t in value)
    raise ValueError(f"{where}: unknown column type {ctype!r}")


def from_dict(data: dict, source: str = "<dict>") -> PrintedTable:
    """Validate a decoded JSON entry against the data model and build a PrintedTable.

    Raises ``ValueError`` naming ``source`` and the offending field for any
    violation: missing or extra keys, unknown kind, bad ``source_lines``,
    duplicate or untyped columns, a row whose length differs from the number
    of columns, or a cell of the wrong type.
    """
    if not isinstance(data, dict):
        raise TypeError(f"{source}: expected a JSON object, got {type(data).__name__}")
    missing = [k for k in _REQUIRED if k not in data]
    extra = sorted(set(data) - set(_REQUIRED))
    if missing or extra:
        raise ValueError(f"{source}: missing keys {missing}, unexpected keys {extra}")
    ident, kind = data["id"], data["kind"]
    if not isinstance(ident, str) or not ident:
        raise ValueError(f"{source}: 'id' must be a non-empty string")
    if kind not in KINDS:
        raise ValueError(f"{source}: 'kind' must be one of {KINDS}, got {kind!r}")
    if kind == "table" and not re.fullmatch(r"(\d+|[A-Z])\.\d+", ident):
        raise ValueError(f"{source}: table id must look like '6.1' or 'B.3', got {ident!r}")
    if kind == "equation" and not re.fullmatch(r"eq\d+\.\d+(-\d+\.\d+)?", ident):
        raise ValueError(f"{source}: equation id must look like 'eq6.3-6.5', got {ident!r}")
    for key in ("title", "section"):
        if not isinstance(data[key], str) or not data[key]:
            raise ValueError(f"{source}: {key!r} must be a non-empty string")
    lines = data["source_lines"]
    if (
        not isinstance(lines, list)
        or len(lines) != 2
        or not all(isinstance(x, int) and not isinstance(x, bool) for x in lines)
        or not 1 <= lines[0] <= lines[1] <= SEED_LINES
    ):
        raise ValueError(f"{source}: 'source_lines' must be [first, last] with 1 <= first <= last <= {SEED_LINES}, got {lines!r}")
    if not isinstance(data["columns"], list) or not data["columns"]:
        raise ValueError(f"{source}: 'columns' must be a non-empty list")
    columns = []
    for i, c in enumerate(data["columns"]):
        if not isinstance(c, dict) or not isinstance(c.get("name"), str) or not c["name"]:
            raise ValueError(f"{source}: column {i} must be an object with a non-empty 'name'")
        if set(c) - _COLUMN_KEYS:
            raise ValueError(f"{source}: column {c['name']!r} has unknown keys {sorted(set(c) - _COLUMN_KEYS)}")
        ctype = c.get("type", "number")
        if ctype not in COLUMN_TYPES:
            raise ValueError(f"{source}: column {c['name']!r} has unknown type {ctype!r}")
        if c.get("unit") is not None and not isinstance(c["unit"], str):
            raise ValueError(f"{source}: column {c['name']!r} unit must be a string or null")
        if c.get("scale") is not None and not _is_number(c["scale"]):
            raise ValueError(f"{source}: column {c['name']!r} scale must be a number")
        columns.append(Column(c["name"], c.get("unit"), ctype, c.get("scale"), c.get("label")))
    names = [c.name for c in columns]
    if len(set(names)) != len(names):
        raise ValueError(f"{source}: duplicate column names in {names}")
    if not isinstance(data["rows"], list):
        raise ValueError(f"{source}: 'rows' must be a list")
    rows = []
    for r, row in enumerate(data["rows"]):
        if not isinstance(row, list) or len(row) != len(columns):
            n = len(row) if isinstance(row, list) else "not a list"
            raise ValueError(f"{source}: row {r} has {n} cells, expected {len(columns)} ({names})")
        rows.append(tuple(_check_cell(v, c.type, f"{source}: row {r}, column {c.name!r}") for v, c in zip(row, columns)))
    notes = data["notes"]
    if not isinstance(notes, list) or not all(isinstance(n, str) for n in notes):
        raise ValueError(f"{source}: 'notes' must be a list of strings")
    return PrintedTable(ident, kind, data["title"], data["section"], (lines[0], lines[1]),
                        tuple(columns), tuple(rows), tuple(notes), source)


# ------------------------------------------------------------------ loading
def _data_dir():
    return resources.files("tuken").joinpath("data", "printed")


def _read(name: str) -> PrintedTable:
    text = _data_dir().joinpath(name).read_text(encoding="utf-8")
    try:
        data = json.loads(text, parse_float=PrintedNumber)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{name}: invalid JSON at line {exc.lineno}: {exc.msg}") from exc
    return from_dict(data, source=name)


@lru_cache(maxsize=1)
def _catalogue() -> dict[str, PrintedTable]:
    out: dict[str, PrintedTable] = {}
    for entry in sorted(_data_dir().iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".json"):
            table = _read(entry.name)
            if table.id in out:
                raise ValueError(f"{entry.name}: id {table.id!r} already used by {out[table.id].file}")
            out[table.id] = table
    return out


def _sort_key(ident: str):
    return [(0, int(t), "") if t.isdigit() else (1, 0, t) for t in re.split(r"[.\-]", ident)]


def available(kind: str | None = None) -> list[str]:
    """Ids of all typed entries (optionally of one ``kind``), in a natural order."""
    if kind is not None and kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS} or None, got {kind!r}")
    ids = [i for i, t in _catalogue().items() if kind is None or t.kind == kind]
    return sorted(ids, key=lambda i: (KINDS.index(_catalogue()[i].kind), _sort_key(i.removeprefix("eq"))))


def _normalise(ident: str) -> str:
    s = ident.strip()
    s = re.sub(r"^(table|tab\.?)\s*", "", s, flags=re.I)
    s = re.sub(r"^(eqs?\.?|equations?)\s*", "eq", s, flags=re.I)
    return s


def load(ident: str) -> PrintedTable:
    """The printed entry ``ident``: "6.1" or "Table 6.1", "B.3", "eq6.3-6.5", "claims-ch6".

    A single equation number ("eq6.4") loads the group that contains it.
    Unknown ids raise ``KeyError`` listing close matches.
    """
    if not isinstance(ident, str):
        raise TypeError(f"id must be a string, got {type(ident).__name__}")
    cat = _catalogue()
    key = _normalise(ident)
    if key in cat:
        return cat[key]
    if key.startswith("eq"):
        number = key[2:]
        for t in cat.values():
            if t.kind == "equation" and number in t.column("eq"):
                return t
    close = difflib.get_close_matches(key, list(cat), n=5)
    raise KeyError(f"no printed entry {ident!r}; close matches: {close}; see tuken.reference.available()")


def equation(number: str) -> dict:
    """The row (as a dict) of printed equation ``number`` ("6.3" or "eq6.3").

    For a group printed under one number (Eq 4.35 has two transfer functions)
    use ``load("eq4.35").as_dicts()``.
    """
    num = _normalise(str(number)).removeprefix("eq")
    rows = load("eq" + num).where(eq=num)
    if len(rows) != 1:
        raise KeyError(f"equation {number!r} has {len(rows)} printed parts; use load('eq{num}').as_dicts()")
    return rows[0]


@lru_cache(maxsize=1)
def _claims() -> dict[str, dict]:
    out: dict[str, dict] = {}
    for t in _catalogue().values():
        if t.kind != "claim" or not {"name", "value"} <= set(t.column_names):
            continue
        for d in t.as_dicts():
            if d["name"] in out:
                raise ValueError(f"claim {d['name']!r} is typed twice ({t.file})")
            out[d["name"]] = {**d, "table": t.id}
    return out


def claims() -> dict[str, dict]:
    """All scalar claims: name -> row dict (value, unit, section, line, text, table)."""
    return dict(_claims())


def claim(name: str) -> float:
    """The printed value of scalar claim ``name`` (a :class:`PrintedNumber` or int).

    >>> claim("n_observations")
    1199
    """
    table = _claims()
    if name not in table:
        close = difflib.get_close_matches(name, list(table), n=5)
        raise KeyError(f"no printed claim {name!r}; close matches: {close}")
    return table[name]["value"]



@lru_cache(maxsize=1)
def _typed_numbers() -> frozenset:
    """Every number as typed in the JSON files of ``tuken/data/printed`` (its printed text)."""
    out = set()
    for entry in _data_dir().iterdir():
        if entry.name.endswith(".json"):
            text = entry.read_text(encoding="utf-8")
            out.update(m.lstrip("-") for m in re.findall(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?", text))
    return frozenset(out)


def quoted(*texts: str) -> None:
    """Mark numbers that a page's prose quotes from the dissertation (printed values, not results).

    Each ``text`` must be a number typed in ``tuken/data/printed/`` exactly as written (``"0.36"``,
    ``"46.16"``), so a computed number cannot pass as a quotation; ``ValueError`` otherwise.  The
    notebooks call it in a hidden cell right after a prose cell that quotes printed values (the
    prose-number check of the test suite reads these calls).  It returns nothing, so that the
    hidden cell shows no output in JupyterLab either (the book removes the cell).

    >>> quoted("5.46", "0.36")
    >>> quoted("5.461")
    Traceback (most recent call last):
    ...
    ValueError: not printed values typed in tuken/data/printed: ['5.461']
    """
    typed = _typed_numbers()
    missing = [t for t in texts if t.lstrip("-\u2212") not in typed]
    if missing:
        raise ValueError(f"not printed values typed in tuken/data/printed: {missing}")
