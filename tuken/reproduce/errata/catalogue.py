"""The errata catalogue: its entries (read from ``tuken/data/errata/*.toml``), the evidence registry and the views.

The entries are data, one TOML file per chapter, listed in ``tuken/data/errata/index.toml`` in
page order; each ``[[erratum]]`` table holds the fields of :class:`Erratum` but ``chapter`` (the
file's) and ``evidence``.  The evidence functions live in the chapter modules of this package and
register themselves with :func:`evidence_for`; :func:`load` joins the two and refuses an entry or a
registration without its counterpart.
"""
from __future__ import annotations

import html
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources

from ...text import format_value as _fmt
from .._rules import scored_tables

__all__ = ["KINDS", "CHAPTERS", "Erratum", "Evidence", "evidence_for", "load", "errata", "by_id", "evidence",
           "summary", "ErrataSummary", "counts_by_kind", "tables", "evidence_status"]

KINDS = ("misprint", "does not follow", "claim does not hold", "listing vs text", "listing error")


def _data():
    return resources.files("tuken").joinpath("data", "errata")


def _read(name: str) -> dict:
    text = _data().joinpath(name).read_text(encoding="utf-8")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"tuken/data/errata/{name}: {exc}") from None


_INDEX = _read("index.toml")["chapter"]
#: chapter key -> title, in page order (from ``tuken/data/errata/index.toml``)
CHAPTERS: dict[str, str] = {c["key"]: c["title"] for c in _INDEX}


# ----------------------------------------------------------------------------- result objects
@dataclass(frozen=True, repr=False)
class Evidence:
    """Computed evidence for one erratum.

    ``values``: ordered (name, value) pairs (printed values are labelled "printed" in the name);
    ``holds``: True when the computation confirms the erratum; ``conclusion``: one sentence.
    """

    title: str
    values: tuple
    conclusion: str
    holds: bool = True

    def __getitem__(self, name):
        for k, v in self.values:
            if k == name:
                return v
        raise KeyError(f"{self.title}: no value {name!r}; have {[k for k, _ in self.values]}")

    def to_text(self) -> str:
        w = max(len(k) for k, _ in self.values) if self.values else 0
        lines = [self.title] + [f"  {k:<{w}} : {_fmt(v)}" for k, v in self.values]
        lines.append(("confirmed: " if self.holds else "NOT confirmed: ") + self.conclusion)
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_text()

    __repr__ = __str__

    def _repr_html_(self) -> str:
        rows = "".join(f"<tr><td>{html.escape(k)}</td><td style='text-align:right'>{html.escape(_fmt(v))}</td></tr>"
                       for k, v in self.values)
        mark = "confirmed" if self.holds else "NOT confirmed"
        return (f"<div><p><b>{html.escape(self.title)}</b></p><table class='table'><tbody>{rows}</tbody></table>"
                f"<p><em>{mark}:</em> {html.escape(self.conclusion)}</p></div>")


# ----------------------------------------------------------------------------- the evidence registry
_FUNCTIONS: dict[str, Callable] = {}      # function name -> evidence function
_FOR: dict[str, str] = {}                 # erratum id -> function name
_TABLES: dict[str, Callable] = {}         # scorecard group -> (classified) evidence function


def evidence_for(ident: str, table: str | None = None):
    """Register the decorated function as the computed evidence of erratum ``ident``.

    The function takes no argument and returns an :class:`Evidence` or a
    :class:`~tuken.scorecard.ComparisonTable`.  With ``table`` (a scorecard group name such as
    ``"errata-table3.1-si-units"``) it is also a numeric comparison group of :func:`tables`, and
    the decorator returns it wrapped by :func:`tuken.reproduce._rules.scored_tables`, so a direct
    call sees the scorecard's group-level statuses.
    """
    def register(f: Callable) -> Callable:
        if ERRATA:
            raise RuntimeError(f"{f.__name__}: evidence registered after the catalogue was loaded")
        if ident in _FOR:
            raise ValueError(f"{f.__name__}: erratum {ident} already has evidence {_FOR[ident]}")
        if f.__name__ in _FUNCTIONS:
            raise ValueError(f"evidence function {f.__name__} registered twice")
        if table is not None:
            if table in _TABLES:
                raise ValueError(f"{f.__name__}: scorecard group {table} registered twice")
            f = _TABLES[table] = scored_tables({table: f}, {})[table]
        _FUNCTIONS[f.__name__] = f
        _FOR[ident] = f.__name__
        return f
    return register


def tables() -> dict[str, Callable]:
    """The numeric comparison groups registered with ``evidence_for(..., table=...)``: name -> function."""
    return dict(_TABLES)


# ----------------------------------------------------------------------------- the entries
@dataclass(frozen=True)
class Erratum:
    """One erratum: ``id`` (e.g. "E6.3"), ``chapter`` (key of :data:`CHAPTERS`), ``where``,
    ``kind`` (one of :data:`KINDS`), ``summary`` (one line), ``printed``, ``holds`` (what is
    true instead), ``evidence`` (name of a registered evidence function of
    :mod:`tuken.reproduce.errata`, or None for a textual erratum), ``finding`` (where it was
    recorded), ``quoted`` (the decimal numbers of the text that are printed values, typed as
    printed in ``tuken/data/printed/``; every other decimal number of the text is a value the
    evidence shows, at the precision written: ``tests/test_errata.py`` checks both)."""

    id: str
    chapter: str
    where: str
    kind: str
    summary: str
    printed: str
    holds: str
    evidence: str | None = None
    finding: str = ""
    quoted: tuple[str, ...] = ()

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"{self.id}: kind must be one of {KINDS}, got {self.kind!r}")
        if self.chapter not in CHAPTERS:
            raise ValueError(f"{self.id}: chapter must be one of {tuple(CHAPTERS)}, got {self.chapter!r}")

    def compute(self):
        """Run the evidence function (None for a textual erratum)."""
        if self.evidence is None:
            return None
        try:
            f = _FUNCTIONS[self.evidence]
        except KeyError:
            raise KeyError(f"{self.id}: no registered evidence function {self.evidence!r}") from None
        return f()

    def to_markdown(self) -> str:
        ev = f"`tuken.reproduce.errata.{self.evidence}()`" if self.evidence else "textual (nothing to compute)"
        return (f"**{self.id}** ({self.kind}), {self.where}. {self.summary}\n\n"
                f"* printed: {self.printed}\n* holds instead: {self.holds}\n* evidence: {ev}"
                + (f"\n* recorded in: {self.finding}" if self.finding else ""))

    def to_page_markdown(self) -> str:
        """The entry as the errata page shows it under its heading (MyST Markdown): kind and place,
        what is printed, what holds instead.  Written for the reader: the transcription's line
        numbers and the engineers' note ids stay in the catalogue (:attr:`finding`, the TOML
        files), not on the page."""
        from ...reference import split_line_refs

        def clean(text: str) -> str:
            cleaned, found = split_line_refs(text)
            return cleaned.lstrip(";, ") if found else text
        where, printed, holds = clean(self.where), clean(self.printed), clean(self.holds)
        lines = [f"*{self.kind}*" + (f"; {where}." if where else "."), "",
                 f"* **Printed:** {printed}", f"* **Holds instead:** {holds}"]
        if self.evidence is None:
            lines += ["", "*Textual erratum: quoted from the text or the listing; nothing to compute.*"]
        return "\n".join(lines)

    def _repr_markdown_(self) -> str:
        return self.to_page_markdown()


_FIELDS = ("id", "kind", "where", "summary", "printed", "holds", "finding", "quoted")
ERRATA: tuple[Erratum, ...] = ()
_IDS: dict[str, Erratum] = {}


def _entry(d: dict, chapter: str, name: str) -> Erratum:
    ident = d.get("id", "?")
    unknown = set(d) - set(_FIELDS)
    missing = {"id", "kind", "where", "summary", "printed", "holds"} - set(d)
    if unknown or missing:
        raise ValueError(f"tuken/data/errata/{name}: erratum {ident}: "
                         + (f"unknown fields {sorted(unknown)}" if unknown else f"missing fields {sorted(missing)}"))
    quoted = d.get("quoted", [])
    if not (all(isinstance(v, str) for k, v in d.items() if k != "quoted")
            and isinstance(quoted, list) and all(isinstance(q, str) for q in quoted)):
        raise ValueError(f"tuken/data/errata/{name}: erratum {ident}: every field must be a string "
                         "('quoted' a list of strings)")
    return Erratum(d["id"], chapter, d["where"], d["kind"], d["summary"], d["printed"], d["holds"],
                   _FOR.get(ident), d.get("finding", ""), tuple(quoted))


def load() -> tuple[Erratum, ...]:
    """Read the catalogue once, after every chapter module has registered its evidence.

    ``ValueError`` names the file and the entry when an entry is malformed, an id is used twice,
    or a registered evidence names an erratum the data do not hold.
    """
    global ERRATA
    if ERRATA:
        return ERRATA
    out: list[Erratum] = []
    for c in _INDEX:
        data = _read(c["file"])
        if data.get("chapter") != c["key"]:
            raise ValueError(f"tuken/data/errata/{c['file']}: chapter {data.get('chapter')!r}, "
                             f"index.toml says {c['key']!r}")
        out += [_entry(d, c["key"], c["file"]) for d in data.get("erratum", [])]
    ids = [e.id for e in out]
    twice = sorted({i for i in ids if ids.count(i) > 1})
    if twice:
        raise ValueError(f"tuken/data/errata: duplicate erratum ids {twice}")
    orphans = sorted(set(_FOR) - set(ids))
    if orphans:
        raise ValueError(f"evidence registered for errata not in tuken/data/errata: {orphans}")
    ERRATA = tuple(out)
    _IDS.update((e.id, e) for e in ERRATA)
    return ERRATA


def errata(chapter: str | None = None, kind: str | None = None) -> list[Erratum]:
    """The errata, optionally of one chapter (key of :data:`CHAPTERS`) and/or one kind."""
    if chapter is not None and chapter not in CHAPTERS:
        raise ValueError(f"chapter must be one of {tuple(CHAPTERS)}, got {chapter!r}")
    if kind is not None and kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    return [e for e in ERRATA if (chapter is None or e.chapter == chapter) and (kind is None or e.kind == kind)]


def by_id(ident: str) -> Erratum:
    """The erratum ``ident`` ("E6.4"); ``KeyError`` listing the ids otherwise."""
    try:
        return _IDS[ident]
    except KeyError:
        raise KeyError(f"no erratum {ident!r}; ids are {', '.join(_IDS)}") from None


def evidence(ident: str):
    """Compute the evidence of erratum ``ident`` (None for a textual one)."""
    return by_id(ident).compute()


def evidence_status(ident: str) -> str:
    """One line on what the evidence of erratum ``ident`` shows: ``"textual"`` (nothing to
    compute), ``"confirmed"`` / ``"NOT confirmed"`` (an :class:`Evidence`), or the status counts of
    a comparison table (``"1 reproduced, 17 consistent, ..."``)."""
    ev = evidence(ident)
    if ev is None:
        return "textual"
    if isinstance(ev, Evidence):
        return "confirmed" if ev.holds else "NOT confirmed"
    return ", ".join(f"{n} {s}" for s, n in ev.counts().items() if n)


def counts_by_kind() -> dict[str, int]:
    """Number of errata of each kind, in the order of :data:`KINDS`."""
    out = {k: 0 for k in KINDS}
    for e in ERRATA:
        out[e.kind] += 1
    return out


@dataclass(frozen=True, repr=False)
class ErrataSummary:
    """The summary table of the errata page: id, where, kind, one line, evidence type."""

    rows: tuple

    def to_markdown(self) -> str:
        lines = ["| id | where | kind | summary | evidence |", "|---|---|---|---|---|"]
        lines += [f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]} |" for r in self.rows]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_markdown()

    __repr__ = __str__

    def _repr_html_(self) -> str:
        from ...reference import provenance_html, split_line_refs
        refs: list[str] = []

        def cell(c):
            text, found = split_line_refs(str(c))
            refs.extend(found)
            return html.escape(text)
        body = "".join("<tr>" + "".join(f"<td>{cell(c)}</td>" for c in r) + "</tr>" for r in self.rows)
        return ("<table class='table table-striped'><thead><tr><th>id</th><th>where</th><th>kind</th>"
                f"<th>summary</th><th>evidence</th></tr></thead><tbody>{body}</tbody></table>"
                + provenance_html(refs))


def summary(chapter: str | None = None) -> ErrataSummary:
    """Summary rows (id, where, kind, summary, 'computed' | 'textual')."""
    return ErrataSummary(tuple((e.id, e.where, e.kind, e.summary, "computed" if e.evidence else "textual")
                               for e in errata(chapter)))

