"""The reader's text: the package's one number formatter and its one provenance splitter.

:func:`format_value` writes a computed value as the book's tables and reports show it;
:func:`split_provenance` takes out of a text what belongs in a Provenance dropdown
(engineering-note ids, transcription line numbers) and :func:`provenance_html` renders that
dropdown.  Both are re-exported by :mod:`tuken.reference`.  Imports nothing of ``tuken``.
"""
from __future__ import annotations

import html
import math
import re
from typing import Any

import numpy as np

__all__ = ["format_value", "split_provenance", "split_line_refs", "provenance_html"]


def format_value(v: Any, digits: int = 4) -> str:
    """A computed value as the book's tables and reports show it: the package's one number formatter.

    Parameters
    ----------
    v : float, int, bool, complex, str, sequence or None
        The value.  Floats (numpy's too) get ``digits`` significant digits, in scientific
        notation outside ``1e-3 <= |v| < 1e5``; 0 is ``"0"`` and a non-finite value is
        ``str(v)``; integers and booleans are written out; a complex number with a zero
        imaginary part is its real part; a tuple, list or array is ``"(a, b, ...)"``; None is
        ``"–"``; anything else is ``str(v)``.
    digits : int
        Significant digits of a float (and of each part of a complex number).

    Returns
    -------
    str
    """
    if v is None:
        return "–"
    if isinstance(v, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if v == 0:
            return "0"
        if not math.isfinite(v):
            return str(v)
        return f"{v:.{digits}g}" if 1e-3 <= abs(v) < 1e5 else f"{v:.{digits - 1}e}"
    if isinstance(v, (complex, np.complexfloating)):
        z = complex(v)
        if z.imag == 0:
            return f"{z.real:.{digits}g}"
        return f"{z.real:.{digits}g}{z.imag:+.{digits}g}j"
    if isinstance(v, (tuple, list, np.ndarray)):
        return "(" + ", ".join(format_value(x, digits) for x in v) + ")"
    return str(v)


#: a citation of the transcription's line numbers: "(text line 1160)", "ONESHOT line 1849",
#: "(l. 4890-4914)", "lines 97-124": for maintainers, not for the book's reader
_LINE_REF = re.compile(r"\s*\((?:[A-Za-z ]+ )?(?:lines?|l\.) ?\d{2,}(?:\s*[-–,]\s*\d{2,})*\)"
                       r"|,?\s*\b(?:[A-Z][A-Za-z]* )?(?:text |transcription )?(?:lines?|l\.) ?\d{2,}"
                       r"(?:\s*[-–,]\s*\d{2,})*")


#: engineering-note ids: errata (E6.4, EC.16), findings (F6, S12, C10, A3)
_NOTE_IDS = r"(?:EC\.\d+|E\d+\.\d+|[SCFA]\d{1,2})"
_NOTE_LIST = _NOTE_IDS + r"(?:\s*(?:,|and)\s*" + _NOTE_IDS + r")*"
_NOTE_REF = re.compile(r"\s*\((?:see |cf\. )?(?:findings? )?" + _NOTE_LIST + r"\)"       # (finding F6), (F2, F6)
                   + r"|\s*[;,]\s*(?:findings? )?" + _NOTE_LIST + r"(?=\))"            # (...; F6)
                   + r"|\s*\bfindings? " + _NOTE_LIST
                   # a numbered finding of a findings file: (finding 2), (finding 4 of `book/...`)
                   + r"|\s*\((?:see )?findings? \d{1,2}(?: of `?[\w/.]+`?)?\)"
                   # transcription line numbers of the dissertation text: (line 1876), (l. 1416, 1454)
                   + r"|\s*\((?:text |transcription )?(?:lines?|l\.) ?\d+(?:\s*[-–,]\s*\d+)*\)")
#: a line of a notebook that says where a finding is recorded (``tools/provenance.py``)
_RECORDED = re.compile(r"^\*?\s*Recorded in `(book/findings/[\w.]+\.md)` \(([^)]*)\)\.?\s*$", re.M)


def split_provenance(text: str, ids: bool = True) -> tuple[str, list[str]]:
    """``text`` without what belongs in a Provenance dropdown, and what was taken out.

    The one place that strips provenance from the reader's text (comparison-table reasons,
    printed-table notes, errata, ``tools/provenance.py`` for notebook prose).

    Parameters
    ----------
    text : str
    ids : bool
        Also take out engineering-note ids (``(finding F6)``, ``(F2, F6)``, ``(...; F6)``,
        ``finding S12``, an errata id) and "Recorded in `book/findings/...`" lines; with
        False only the citations of transcription line numbers go (``(text line 1160)``,
        ``ONESHOT line 1849``, ``(l. 4890-4914)``).

    Returns
    -------
    (str, list of str)
        The clean text (no space left before punctuation) and the references, in order.
    """
    refs: list[str] = []
    clean = text
    if ids:
        def recorded(m):
            refs.append(f"{m.group(2)} (project file `{m.group(1)}`, not part of the book)")
            return ""

        def note(m):
            found = re.findall(_NOTE_IDS, m.group(0))
            refs.extend(found or [m.group(0).strip(" ()")])
            return ""
        clean = _NOTE_REF.sub(note, _RECORDED.sub(recorded, clean))

    def line(m):
        refs.append(m.group(0).strip(" ,()"))
        return ""
    clean = _LINE_REF.sub(line, clean)
    clean = re.sub(r"\(\s*\)", "", clean)
    return re.sub(r"\s+([.,;:)])", r"\1", clean).strip(), refs


def split_line_refs(text: str) -> tuple[str, list[str]]:
    """:func:`split_provenance` with ``ids=False``: only transcription line numbers go."""
    return split_provenance(text, ids=False)


def provenance_html(refs) -> str:
    """Where in the transcription things were read, for maintainers: an HTML comment that no reader
    sees ('' if none; the transcription is not published, so its line numbers mean nothing to a
    reader)."""
    refs = list(dict.fromkeys(r for r in refs if r))
    if not refs:
        return ""
    return "<!-- transcription references: " + html.escape("; ".join(refs)).replace("--", "- -") + " -->"
