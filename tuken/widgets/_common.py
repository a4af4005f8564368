"""What keeps the widgets fast: one figure redrawn with Agg, and a cache of their runs.

The inline backend of a notebook re-creates a figure on every callback and renders it
with a two-pass tight bounding box; that is most of a widget update.  The widgets here
keep one :class:`matplotlib.figure.Figure`, change the data of its artists in place and
render it with :func:`png`.  :class:`Memo` keeps the widgets' computations per setting,
so a setting seen before answers at once and a callback can say when it must compute.
"""
from __future__ import annotations

import io

__all__ = ["Memo", "busy_indicator", "canvas", "interactive_figure", "png", "show_png"]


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


class busy_indicator:
    """A line under a widget's controls that says "updating" while its callback runs.

    ``with busy:`` sets the text as the callback starts (the kernel sends it to the page at once,
    before the computation) and clears it when the callback ends, also after an error.
    :meth:`attach` puts the line just above the widget's output area.
    """

    def __init__(self):
        import ipywidgets as W
        self.widget = W.HTML(value="", layout=W.Layout(min_height="1.5em"))

    def __enter__(self):
        self.widget.value = BUSY_HTML
        return self

    def __exit__(self, *exc):
        self.widget.value = ""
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
