"""Errata and discrepancies of Tuken (1991), each with its evidence computed by ``tuken`` code.

The book's errata page (``notebooks/errata.ipynb``) is generated from this package. Each
:class:`Erratum` says *where* (section, equation, table or listing line of the seed text
``000_e9f129a275f5b287.txt``), *what is printed*, *what holds instead*, and which kind of
error it is:

``misprint``
    a typo: a sign, a digit, a cross-reference or a formula printed wrongly while the
    surrounding work used the right one;
``does not follow``
    a printed number that cannot be obtained from the inputs the dissertation states for it;
``claim does not hold``
    a statement of the running text that the dissertation's own data (or a computation on
    them) contradicts;
``listing vs text``
    the Fortran listing of Appendix C does something other than the text says (the printed
    numbers usually follow the listing);
``listing error``
    a slip inside the listing itself (wrong index, swapped branch, lost operator).

The catalogue is data: one TOML file per chapter in ``tuken/data/errata/`` (read by
:mod:`.catalogue`).  The evidence is code: one module per chapter (:mod:`.ch3`, :mod:`.ch4`,
:mod:`.ch5`, :mod:`.ch6`, :mod:`.appendix_a`, :mod:`.appendix_c`), each function registered
for its erratum with ``@evidence_for("E6.4")``.  An erratum with registered evidence has
``evidence`` set to the function's name (exported here); the function returns a small
:class:`Evidence` object (named values, a conclusion, ``.holds`` telling whether the erratum
is confirmed) or a :class:`~tuken.scorecard.ComparisonTable`.  Errata without one
(``evidence=None``) are textual: the erratum quotes the text or the listing and nothing can be
computed.

Printed values come only from :mod:`tuken.reference` and appear labelled as *printed*; every
other number is computed here or by the package layers (design, ident, epa, plant, strategies).
The findings were recorded by the engineers who built each layer: ``book/findings/findings_*.md``.

:data:`TABLES` registers the numeric comparisons (printed vs recomputed) for the scorecard.
"""
from __future__ import annotations

from collections.abc import Callable

from ...comparison import ComparisonTable
from . import catalogue
from .appendix_a import *  # noqa: F403  (the evidence functions, registered on import)
from .appendix_a import __all__ as _all_a
from .appendix_c import *  # noqa: F403
from .appendix_c import __all__ as _all_c
from .catalogue import (
                        CHAPTERS,
                        KINDS,
                        ErrataSummary,
                        Erratum,
                        Evidence,
                        by_id,
                        counts_by_kind,
                        errata,
                        evidence,
                        evidence_for,
                        evidence_status,
                        summary,
)
from .ch3 import *  # noqa: F403
from .ch3 import __all__ as _all_3
from .ch4 import *  # noqa: F403
from .ch4 import __all__ as _all_4
from .ch5 import *  # noqa: F403
from .ch5 import __all__ as _all_5
from .ch6 import *  # noqa: F403
from .ch6 import __all__ as _all_6

#: every erratum, in catalogue order (chapter by chapter, as in ``tuken/data/errata/index.toml``)
ERRATA: tuple[Erratum, ...] = catalogue.load()

#: numeric comparisons for the scorecard (printed vs recomputed), registered with ``evidence_for(..., table=...)``
TABLES: dict[str, Callable[[], ComparisonTable]] = catalogue.tables()

#: The groups that belong on the scorecard: printed tables recomputed from other printed inputs.
#: ("errata-eq6.3-6.9-tau" is evidence for the tau erratum; the designs themselves are scored in ch5.)
SCORECARD = ("errata-table3.1-si-units", "errata-table6.2-6.4-roots", "errata-table6.10-6.11-derived",
             "errata-table6.5-6.7-6.12-means")

__all__ = ["KINDS", "CHAPTERS", "Erratum", "Evidence", "ERRATA", "TABLES", "SCORECARD", "errata", "by_id",
           "evidence", "evidence_for", "summary", "ErrataSummary", "counts_by_kind", "evidence_status",
           *_all_3, *_all_4, *_all_5, *_all_6, *_all_a, *_all_c]
