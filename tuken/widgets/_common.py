"""What keeps the widgets fast: one figure redrawn with Agg, and a cache of their runs.

The inline backend of a notebook re-creates a figure on every callback and renders it
with a two-pass tight bounding box; that is most of a widget update.  The widgets here
keep one :class:`matplotlib.figure.Figure`, change the data of its artists in place and
render it with :func:`png`.  :class:`Memo` keeps the widgets' computations per setting,
so a setting seen before answers at once and a callback can say when it must compute.
"""
from __future__ import annotations

import io
import time

__all__ = ["BlitFigure", "Memo", "busy_indicator", "canvas", "done_html", "interactive_figure", "png", "show_png"]


def canvas(fig):
    """The Agg canvas of ``fig`` (attached on first use)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    c = fig.canvas
    return c if isinstance(c, FigureCanvasAgg) else FigureCanvasAgg(fig)


def png(fig, draw: bool = True) -> bytes:
    """``fig`` as PNG bytes at its own dpi (``draw=False``: encode what the canvas holds)."""
    from PIL import Image
    c = canvas(fig)
    if draw:
        c.draw()
    buf = io.BytesIO()
    Image.frombuffer("RGBA", c.get_width_height(), bytes(c.buffer_rgba()), "raw", "RGBA", 0,
                     1).convert("RGB").save(buf, "png", compress_level=1)
    return buf.getvalue()


class BlitFigure:
    """Base of the widgets' figures: the static parts drawn once and kept as an image.

    A subclass sets ``self.fig`` and ``self.panels`` (its axes, one per panel), implements
    :meth:`_dynamic` (the artists drawn over the kept image on every update, in that order:
    data, then legends, then the title) and, in its ``update``, sets ``self.full`` (True: the next
    :meth:`png` draws everything, as the first one does) and ``self.stale``, the panels whose axis
    limits changed.  :meth:`png` then paints each stale panel over in the figure's colour, draws
    its static parts again into the kept image, and draws the dynamic artists over it
    (blitting).  :meth:`_panels` gives the axes drawn for a panel (a twin axis with its panel).
    """

    full = True
    stale: set = frozenset()
    _background = None

    def _dynamic(self) -> tuple:
        raise NotImplementedError

    def _panels(self, ax) -> tuple:
        return (ax,)

    def _box(self, ax, renderer):
        """The area of a panel with its ticks and labels (every axis of the panel)."""
        from matplotlib.transforms import Bbox
        return Bbox.union([a.get_tightbbox(renderer) for a in self._panels(ax)])

    def _redraw_panels(self, cnv, stale) -> None:
        """Paint the area of each stale panel (with its ticks and labels) in the figure's
        colour, draw the panel again (its static parts) and keep the new image."""
        from matplotlib.patches import Rectangle
        from matplotlib.transforms import Bbox
        renderer = cnv.get_renderer()
        for ax in self.panels:
            if ax not in stale:
                continue
            new = self._box(ax, renderer)
            box = Bbox.union([self._boxes.get(ax, new), new]).expanded(1.02, 1.04)
            Rectangle(box.p0, box.width, box.height, transform=None, lw=0,
                      facecolor=self.fig.get_facecolor()).draw(renderer)
            for a in self._panels(ax):
                a.draw(renderer)
            self._boxes[ax] = new
        self._background = cnv.copy_from_bbox(self.fig.bbox)

    def png(self) -> bytes:
        """The figure as PNG bytes (Agg, at the figure's dpi).

        A full redraw draws the static parts once (axes, ticks, grids, static lines) and keeps
        that image; otherwise the stale panels are painted over and redrawn into the kept
        image; then the dynamic artists are drawn over it.
        """
        cnv = canvas(self.fig)
        dyn = self._dynamic()
        if self.full or self._background is None:
            for art in dyn:
                art.set_animated(True)
            cnv.draw()
            self._background = cnv.copy_from_bbox(self.fig.bbox)
            self._boxes = {ax: self._box(ax, cnv.get_renderer()) for ax in self.panels}
        else:
            cnv.restore_region(self._background)
            if self.stale:
                self._redraw_panels(cnv, self.stale)
        renderer = cnv.get_renderer()
        for art in dyn:
            art.draw(renderer)
        return png(self.fig, draw=False)


def show_png(data: bytes) -> None:
    """Display PNG bytes in the current output (a widget's output area in a callback)."""
    from IPython.display import Image, display
    display(Image(data, format="png"))


class Memo:
    """A bounded cache of ``compute(*key)`` per ``key`` (oldest entries dropped first).

    ``key in memo`` tells whether a call will compute; ``memo(key)`` returns the value,
    computing it once.
    """

    def __init__(self, compute, maxsize: int = 256):
        self.compute, self.maxsize, self._values = compute, int(maxsize), {}

    def __contains__(self, key) -> bool:
        return key in self._values

    def __call__(self, key):
        if key not in self._values:
            value = self.compute(*key)
            if len(self._values) >= self.maxsize:
                self._values.pop(next(iter(self._values)))
            self._values[key] = value
        return self._values[key]


#: what the busy indicator shows while a callback computes
BUSY_HTML = ('<span class="tuken-busy" style="color:#8a6d00">&#8987; updating the figure for the new '
             'setting&hellip;</span>')


def done_html(seconds: float, update: int) -> str:
    """What the busy indicator shows once update number ``update`` has taken ``seconds``."""
    return (f'<span class="tuken-updated" data-seconds="{seconds:.4f}" data-update="{update}" '
            f'style="color:#777;font-size:small">updated in {seconds:.2f} s</span>')


class busy_indicator:
    """A line under a widget's controls that says "updating" while its callback runs, and then
    how long the update took in the kernel.

    ``with busy:`` sets the text as the callback starts (the kernel sends it to the page at once,
    before the computation) and, when the callback ends (also after an error), replaces it with
    "updated in 0.21 s": the kernel-side time from the new setting to the new figure, which is
    also kept in ``seconds`` (every update, in order).  The page carries it as the attributes
    ``data-seconds`` and ``data-update`` (a count) of the line, which is how the live check reads
    the kernel-side latency.  :meth:`attach` puts the line just above the widget's output area.
    """

    def __init__(self):
        import ipywidgets as W
        self.widget = W.HTML(value="", layout=W.Layout(min_height="1.5em"))
        self.seconds: list[float] = []

    def __enter__(self):
        self._t0 = time.perf_counter()
        self.widget.value = BUSY_HTML
        return self

    def __exit__(self, *exc):
        dt = time.perf_counter() - self._t0
        self.seconds.append(dt)
        self.widget.value = done_html(dt, len(self.seconds))
        return False

    def attach(self, w):
        kids = list(w.children)
        w.children = tuple(kids[:-1] + [self.widget, kids[-1]])
        w.busy = self
        return w


def interactive_figure(update, figure, controls: dict):
    """``ipywidgets.interactive`` whose callback returns ``update(**values)`` (a view) after
    showing it with ``figure`` (``figure.update(view)``, then its PNG), with a
    :class:`busy_indicator` above the figure; the widget's ``figure`` attribute is ``figure``."""
    import functools

    import ipywidgets as W

    busy = busy_indicator()

    @functools.wraps(update)
    def callback(**values):
        with busy:
            view = update(**values)
            figure.update(view)
            show_png(figure.png())
        return view

    w = W.interactive(callback, **controls)
    w.figure = figure
    return busy.attach(w)
