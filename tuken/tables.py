"""HTML layout of the book's printed-versus-computed tables (a renderer, no data).

:class:`tuken.scorecard.ComparisonTable` and :class:`tuken.scorecard.Scorecard` call these
functions from their ``_repr_html_``; what the rows contain (values, tolerances, statuses,
reasons) is theirs.  The layout is built to be read, also on a phone:

* five narrow columns: item | printed | computed | Δ (with its unit and the tolerance it
  was judged by) | status as a coloured badge;
* the source (``Table 6.1``) and the reason shared by most rows are said once, in the
  caption; a row with a different reason gets a footnote number, the footnotes follow;
* a table longer than :data:`COLLAPSE_AFTER` rows is folded into a ``<details>`` element
  whose summary line gives the counts per status;
* the table sits in a ``div.tk-scroll`` that scrolls sideways inside the content column
  instead of widening the page (the CSS is ``_static/tuken.css`` of the book).
"""
from __future__ import annotations

import html
import re
from collections import Counter
from collections.abc import Callable, Iterable, Sequence

from .reference import split_provenance  # noqa: F401  (re-exported)

__all__ = ["COLLAPSE_AFTER", "BADGE", "badge", "comparison_table_html", "scorecard_html"]

COLLAPSE_AFTER = 12
"""Tables with more rows than this are collapsed behind a summary line."""

BADGE = {"reproduced": "tk-ok", "consistent": "tk-partly", "not reproduced": "tk-no",
         "by construction": "tk-bc"}
"""CSS class of the status badge per status."""


def badge(status: str, borderline: bool = False) -> str:
    """A status as a coloured badge (``<span class="tk-badge tk-ok">reproduced</span>``); a
    borderline row (its status within numerical noise of the next one) is marked so."""
    text = html.escape(status) + (" (borderline)" if borderline else "")
    return f'<span class="tk-badge {BADGE.get(status, "")}">{text}</span>'


_DETAIL = re.compile(r"\s*\[([^\[\]]+)\]\s*$")


def _split_detail(reason: str) -> tuple[str, str]:
    """A reason's shared part and its row-specific ``[...]`` tail (e.g. a rounding band)."""
    m = _DETAIL.search(reason)
    return (reason[:m.start()].rstrip(), m.group(1)) if m else (reason, "")


def _provenance(ids: list[str]) -> str:
    if not ids:
        return ""
    # for maintainers only: an HTML comment, which no reader of the book or of JupyterLab sees
    uniq = ", ".join(dict.fromkeys(ids)).replace("--", "- -")
    return f"<!-- provenance (engineering notes): {html.escape(uniq)} -->"


def _summary(counts: dict) -> str:
    parts = [f"{n} {s}" for s, n in counts.items() if n]
    return ", ".join(parts) if parts else "no items"


def _delta(row, fmt: Callable) -> str:
    d = row.deviation
    if d is None:
        return "—"
    unit = f" {html.escape(row.unit)}" if row.unit else ""
    sign = "+" if d > 0 else ""
    text = f"{sign}{fmt(d, 3)}{unit}"
    rel = row.relative_deviation
    if row.relative and rel is not None:
        text += f' <span class="tk-muted">({100 * rel:+.2g} %)</span>'
    tol = row.abs_tolerance
    kind = f"{100 * row.tolerance:g} %" if row.relative else f"{fmt(tol, 2)}{unit}"
    return f'{text}<br><span class="tk-muted">tol. {kind}</span>'


def comparison_table_html(title: str, rows: Sequence, note: str = "", counts: dict | None = None,
                          fmt: Callable | None = None) -> str:
    """HTML of one comparison group (see the module docstring for the layout).

    ``rows`` are :class:`tuken.scorecard.Comparison` objects (read through ``source, item,
    printed, computed, unit, deviation, relative_deviation, abs_tolerance, tolerance,
    relative, status, reason``); ``counts`` the per-status counts; ``fmt(x, digits)`` the
    number formatter.
    """
    esc = html.escape
    fmt = fmt or (lambda x, digits=4: "—" if x is None else f"{x:.{digits}g}")
    counts = counts if counts is not None else dict(Counter(r.status for r in rows))
    sources = [r.source for r in rows]
    one_source = len(set(sources)) == 1
    ids: list[str] = []

    def clean(text):
        out, found = split_provenance(text)
        ids.extend(found)
        return out
    split = [_split_detail(clean(r.reason)) if r.reason else ("", "") for r in rows]
    reasons = Counter(base for base, _ in split if base)
    shared, n_shared = reasons.most_common(1)[0] if reasons else ("", 0)
    if n_shared < 2 and len(rows) > 1:
        shared = ""
    notes: list[str] = []
    body = []
    for r, (base, detail) in zip(rows, split):
        item = esc(clean(r.item)) if one_source else f"{esc(r.source)}: {esc(clean(r.item))}"
        if base and base != shared:
            if base not in notes:
                notes.append(base)
            item += f' <sup class="tk-fn">[{notes.index(base) + 1}]</sup>'
        if detail:
            item += f'<br><span class="tk-muted">{esc(detail)}</span>'
        unit = f" {esc(r.unit)}" if r.unit else ""
        printed = "—" if r.printed is None else f"{fmt(r.printed)}{unit}"
        computed = "—" if r.computed is None else f"{fmt(r.computed)}{unit}"
        body.append(f'<tr><td class="tk-item">{item}</td><td class="tk-num">{printed}</td>'
                    f'<td class="tk-num">{computed}</td><td class="tk-num">{_delta(r, fmt)}</td>'
                    f"<td>{badge(r.status, getattr(r, 'borderline', False))}</td></tr>")
    title = clean(title)
    caption = f"<b>{esc(title)}</b>"
    if one_source and sources and sources[0] not in title:
        caption += f" ({esc(sources[0])})"
    if shared:
        label = "Reason" if n_shared == len(rows) else "Reason, unless a note says otherwise"
        caption += f'<br><span class="tk-reason">{label}: {esc(shared)}</span>'
    table = ('<div class="tk-scroll"><table class="tk-compare">'
             f"<caption>{caption}</caption><thead><tr><th>item</th><th>printed</th>"
             "<th>computed</th><th>Δ</th><th>status</th></tr></thead>"
             f"<tbody>{''.join(body)}</tbody></table></div>")
    foot = "".join(f"<li>{esc(n)}</li>" for n in notes)
    foot = f'<ol class="tk-notes">{foot}</ol>' if foot else ""
    extra = f'<p class="tk-note">{esc(clean(note))}</p>' if note else ""
    extra += _provenance(ids)
    summary = f"{esc(title)}: {len(rows)} items ({_summary(counts)})"
    if len(rows) > COLLAPSE_AFTER:
        return (f'<details class="tk-details"><summary>{summary} — show the table</summary>'
                f"{table}{foot}</details>{extra}")
    return f'<div class="tk-compare-wrap">{table}{foot}{extra}</div>'


def scorecard_html(rows: Iterable[tuple], totals: dict, labels: dict | None = None) -> str:
    """HTML of the scorecard summary.

    ``rows`` has one tuple per group, ``(name, title, count, ...)`` with one count per status of
    :data:`BADGE` in its order; ``totals`` maps each total's name to its counts by status (the
    scorecard keeps two totals, never one); ``labels`` maps group names to readable labels
    (default: the title alone).
    """
    esc = html.escape
    statuses = tuple(BADGE)
    body = []
    for name, title, *counts in rows:
        label = (labels or {}).get(name, title)
        body.append(f'<tr><td class="tk-item">{esc(label)}</td>'
                    + "".join(f'<td class="tk-num">{n}</td>' for n in counts) + "</tr>")
    for name, counts in totals.items():
        cells = "".join(f'<td class="tk-num"><b>{counts[s]}</b></td>' for s in statuses)
        body.append(f'<tr class="tk-total"><td><b>{esc(name)}</b></td>{cells}</tr>')
    head = "".join(f"<th>{badge(s)}</th>" for s in statuses)
    return ('<div class="tk-scroll"><table class="tk-compare tk-scorecard"><thead><tr><th>group</th>'
            f"{head}</tr></thead><tbody>{''.join(body)}</tbody></table></div>")
