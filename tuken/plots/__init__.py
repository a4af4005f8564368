"""Figure helpers for the book notebooks (matplotlib; functions return Figures).

Every figure of the chapter modules goes through :func:`readable` on its way out, so that its text
is legible in the book: the notebook shows a figure as a PNG of its own size (about 100 px per inch),
scaled down to the text column when it is wider.  :func:`readable` enlarges any text that would be
smaller than :data:`MIN_TEXT_PX` at the desktop width (1280 px, column :data:`COLUMN_PX`) and any
legend text smaller than :data:`MIN_LEGEND_PX` on a phone (420 px, column :data:`PHONE_COLUMN_PX`).
"""
from __future__ import annotations

import functools
import inspect

#: width of a cell output in the book at a 1280-px window and at a 420-px window (sphinx-book-theme,
#: measured in Chromium on the built pages: 688 and 388 px)
COLUMN_PX = 688
PHONE_COLUMN_PX = 388
#: smallest text height (font size in px) of any figure text at 1280 px, and of legend text at 420 px
MIN_TEXT_PX = 9.0
MIN_LEGEND_PX = 6.0


def _shown_scale(fig, column_px: float) -> float:
    """Displayed px per figure px: the PNG is scaled down to the column when it is wider."""
    width_px = fig.get_size_inches()[0] * fig.dpi
    return min(1.0, column_px / width_px) if width_px > 0 else 1.0


def readable(fig, min_px: float = MIN_TEXT_PX, min_legend_px: float = MIN_LEGEND_PX):
    """Enlarge the text of *fig* that the book would show too small; return *fig*.

    A text of ``s`` points is ``s * dpi / 72`` figure px high, shown at :func:`_shown_scale` of
    that.  Text under *min_px* at 1280 px, and legend text under *min_legend_px* at 420 px, is set
    to the smallest size that meets the rule (titles and labels keep their order of sizes as far
    as the rule allows).
    """
    from matplotlib.legend import Legend
    from matplotlib.text import Text

    px_per_pt = fig.dpi / 72.0
    desk = _shown_scale(fig, COLUMN_PX) * px_per_pt
    phone = _shown_scale(fig, PHONE_COLUMN_PX) * px_per_pt
    legend_texts = set()
    for leg in fig.findobj(Legend):
        legend_texts.update(id(t) for t in leg.get_texts())
        title = leg.get_title()
        if title is not None:
            legend_texts.add(id(title))
    for t in fig.findobj(Text):
        if not t.get_visible() or not t.get_text().strip():
            continue
        need = min_px / desk
        if id(t) in legend_texts:
            need = max(need, min_legend_px / phone)
        if t.get_fontsize() < need:
            t.set_fontsize(round(need + 0.05, 1))
    # tick labels are made again at each draw, from the axis' tick parameters
    need = round(min_px / desk + 0.05, 1)
    for ax in fig.axes:
        for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            ticks = axis.get_major_ticks()
            if ticks and ticks[0].label1.get_fontsize() < need:
                ax.tick_params(axis=name, which="both", labelsize=need)
    return fig


def readable_figures(namespace: dict) -> None:
    """Wrap every public function of a module (its ``globals()``) so that a Figure it returns goes
    through :func:`readable`."""
    from matplotlib.figure import Figure

    for name, f in list(namespace.items()):
        if name.startswith("_") or not inspect.isfunction(f) or f.__module__ != namespace["__name__"]:
            continue

        @functools.wraps(f)
        def wrapped(*args, _f=f, **kwargs):
            out = _f(*args, **kwargs)
            if isinstance(out, Figure):
                readable(out)
            return out

        namespace[name] = wrapped
