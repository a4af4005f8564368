"""Chapter 4 widget: noise level and record length in the PMF vs ELS (and SRIVC) comparison.

The Section 4.3.3 experiment (:func:`tuken.ident.table_4_2_experiment`: Eq 4.19 sampled at
50 Hz, uniform input, white noise of variance NSR x var(u)) is run for a few seeds at the
chosen NSR and record length, for PMF least squares (FOH output filters), recursive ELS
(P(0) = 1e10, as the listing's ``rud``) and SRIVC.  Shown: the unit step responses of the
identified discrete models against Eq 4.20, and the b1 estimates per seed against the truth.

:func:`explore_noise` does the work and returns a :class:`NoiseView` (a small frozen result
that tests can check); :func:`noise_widget` wraps it in ``ipywidgets.interactive`` (the
result is in ``widget.result`` and is not auto-displayed).  ``explore_noise(draw=True)``
calls ``plt.show()``, as a widget callback must; the widget keeps one :class:`NoiseFigure`,
updated in place and shown as a PNG, and identifies each (NSR, N, seed) once.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from tuken.ident import table_4_2_experiment
from tuken.widgets._common import BlitFigure, Memo, interactive_figure

__all__ = ["METHODS", "NoiseView", "NoiseFigure", "explore_noise", "noise_widget"]

METHODS = ("pmf", "els", "srivc")


def _true_model():
    """Eq 4.19 sampled exactly (ZOH, 50 Hz) in Table 4.2's convention (a1, a2, b1, b2)."""
    from tuken.ident import zoh
    nz, dz, _ = zoh([3.5], [1.0, 3.0, 3.5], 0.02)
    return (-dz[1], -dz[2], nz[-2], nz[-1])


TRUE = _true_model()


@dataclass(frozen=True, eq=False)
class NoiseView:
    """What one widget update computed.

    ``estimates[method]``: array (n_seeds, 5) of (a1, a2, b1, b2, SSE) in Table 4.2's
    convention; ``mean``/``spread``: over seeds; ``gain_error[method]``: mean relative error
    of the static gain (b1+b2)/(1-a1-a2) against the true Eq 4.19 gain 1; ``t``,
    ``step[method]``: mean-parameter unit step response (50 Hz)."""

    nsr_percent: float
    n_samples: int
    seeds: tuple
    estimates: dict
    mean: dict
    spread: dict
    gain_error: dict
    t: np.ndarray
    step: dict
    step_true: np.ndarray

    def __repr__(self):
        parts = ", ".join(f"{m}: b1={1e3 * self.mean[m][2]:.3f}e-3 gain err {100 * self.gain_error[m]:+.1f}%"
                          for m in self.mean)
        return f"NoiseView(NSR {self.nsr_percent:g} %, N {self.n_samples}, seeds {list(self.seeds)}: {parts})"


def _check(nsr_percent, n_samples, n_seeds):
    if not (np.isfinite(nsr_percent) and 0 <= nsr_percent <= 500):
        raise ValueError(f"nsr_percent must be in [0, 500] %, got {nsr_percent!r}")
    if int(n_samples) != n_samples or not 100 <= n_samples <= 20000:
        raise ValueError(f"n_samples must be an integer in [100, 20000], got {n_samples!r}")
    if int(n_seeds) != n_seeds or not 1 <= n_seeds <= 20:
        raise ValueError(f"n_seeds must be an integer in [1, 20], got {n_seeds!r}")


def _step(th, n=150):
    a1, a2, b1, b2 = th[:4]
    return scipy.signal.lfilter([0.0, b1, b2], [1.0, -a1, -a2], np.ones(n))


def _identify(nsr_percent: float, n_samples: int, seed: int) -> dict:
    r = table_4_2_experiment(nsr_percent, n_samples, seed, methods=METHODS, els_p0=1e10)
    return {m: np.asarray(r.estimates[m]) for m in METHODS}


_RUNS = Memo(_identify, maxsize=512)


def _key(nsr_percent, n_samples, seed) -> tuple:
    return float(nsr_percent), int(n_samples), int(seed)


def _experiment(nsr_percent: float, n_samples: int, seed: int) -> dict:
    """One seeded run of the Section 4.3.3 experiment, cached (moving a slider back, or to
    a setting seen before, is instant)."""
    return _RUNS(_key(nsr_percent, n_samples, seed))


def explore_noise(nsr_percent: float = 30.0, n_samples: int = 500, n_seeds: int = 3, draw: bool = True
                  ) -> NoiseView:
    """Run the Section 4.3.3 experiment for seeds 0..n_seeds-1 and (if ``draw``) plot it."""
    _check(float(nsr_percent), n_samples, n_seeds)
    seeds = tuple(range(int(n_seeds)))
    runs = [_experiment(float(nsr_percent), int(n_samples), s) for s in seeds]
    est = {m: np.array([r[m] for r in runs]) for m in METHODS}
    mean = {m: v.mean(axis=0) for m, v in est.items()}
    spread = {m: v.std(axis=0) for m, v in est.items()}
    gain = {m: float(np.mean((v[:, 2] + v[:, 3]) / (1 - v[:, 0] - v[:, 1]) - 1.0)) for m, v in est.items()}
    t = 0.02 * np.arange(150)
    view = NoiseView(float(nsr_percent), int(n_samples), seeds, est, mean, spread, gain, t,
                     {m: _step(mean[m]) for m in METHODS}, _step(TRUE))
    if draw:
        import matplotlib.pyplot as plt
        fig = _draw(view)
        plt.show()
        plt.close(fig)
    return view


def _draw(v: NoiseView):
    import matplotlib.pyplot as plt
    fig = NoiseFigure(plt.figure(figsize=(10, 3.8)))
    fig.update(v)
    return fig.fig


class NoiseFigure(BlitFigure):
    """The two panels of the noise explorer, built once and updated in place.

    :meth:`update` changes the data of the step-response lines and of the b1 markers, the
    title and, when they no longer fit, the b1 axis limits; :meth:`png`
    (:class:`tuken.widgets._common.BlitFigure`) renders with Agg at the figure's dpi, drawing
    only the data, the legends and the title over the kept image of the axes when no limit
    changed, and the b1 panel again when one did.  It draws what :func:`_draw` draws.
    """

    def __init__(self, fig=None, dpi: float = 80):
        from matplotlib.figure import Figure
        from matplotlib.ticker import MaxNLocator
        self.fig = fig = Figure(figsize=(10, 3.8), dpi=dpi) if fig is None else fig
        self.a0, self.a1 = a0, a1 = fig.subplots(1, 2)
        self.panels = (a0, a1)
        t = 0.02 * np.arange(150)
        a0.plot(t, _step(TRUE), "k", lw=2, label="Eq 4.19 sampled (true)")
        self.steps, self.points = {}, {}
        for i, m in enumerate(METHODS):
            self.steps[m] = a0.plot(t, np.zeros_like(t), color=f"C{i}", ls=("-", ":", "--")[i],
                                    label=f"{m} (mean parameters)")[0]
            self.points[m] = a1.plot([], [], "o", color=f"C{i}", label=m)[0]
        a0.set_xlabel("time [s]")
        a0.set_ylabel("unit step response")
        a0.set_ylim(-0.2, 2.0)
        a1.axhline(1e3 * TRUE[2], color="k", lw=1, label="true b1")
        a1.set_yscale("log")
        a1.set_xlabel("seed")
        a1.set_ylabel("b1 [1e-3]")
        a1.xaxis.set_major_locator(MaxNLocator(integer=True))
        for ax in (a0, a1):
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize="small")
        self.title = fig.suptitle("", fontsize=10)
        fig.tight_layout(rect=(0, 0, 1, 0.93))
        self._drawn = False

    def _dynamic(self):
        return (*self.steps.values(), *self.points.values(), self.a0.get_legend(), self.a1.get_legend(),
                self.title)

    @staticmethod
    def _b1_limits(b1, old):
        """Log-axis limits for the b1 values ``b1`` (> 0), or None when ``old`` still shows them
        well: every value at least a factor 1.2 inside, and no more than ten times the range
        they need (so that most moves redraw only the data)."""
        lo, hi = b1.min() / 1.6, b1.max() * 1.6
        if old is not None and old[0] * 1.2 <= b1.min() and b1.max() * 1.2 <= old[1] \
                and np.log(old[1] / old[0]) <= np.log(hi / lo) + np.log(10.0):
            return None
        return lo, hi

    def update(self, v: NoiseView) -> None:
        """Show ``v`` (sets ``full`` and ``stale`` for :meth:`png`)."""
        b1 = [1e3 * TRUE[2]]
        for i, m in enumerate(METHODS):
            self.steps[m].set_ydata(v.step[m])
            self.points[m].set_data(np.arange(len(v.seeds)) + 0.1 * i, 1e3 * v.estimates[m][:, 2])
            b1 += list(1e3 * v.estimates[m][:, 2])
        b1 = np.abs(np.asarray(b1, float))
        b1 = b1[np.isfinite(b1) & (b1 > 0)]
        stale = set()
        xlim = (-0.4, len(v.seeds) - 0.4)
        if not np.allclose(self.a1.get_xlim(), xlim):
            self.a1.set_xlim(*xlim)
            stale.add(self.a1)
        lim = self._b1_limits(b1, self.a1.get_ylim() if self._drawn else None)
        if lim is not None:
            self.a1.set_ylim(*lim)
            stale.add(self.a1)
        self.title.set_text(_title(v))
        self.full, self.stale = not self._drawn, stale
        self._drawn = True


def _title(v: NoiseView) -> str:
    return f"NSR {v.nsr_percent:g} %, N = {v.n_samples}: " + ", ".join(
        f"{m} gain error {100 * v.gain_error[m]:+.1f} %" for m in METHODS)


def noise_widget(nsr_percent: float = 30.0, n_samples: int = 500, n_seeds: int = 3):
    """``ipywidgets.interactive`` around :func:`explore_noise`.

    Children (in order): NSR slider (0-100 %), record-length slider (250-4000 samples),
    seeds slider (1-5), then the output area.  ``widget.result`` holds the latest
    :class:`NoiseView`.  Every (NSR, N, seed) run is cached, so a setting seen before
    answers at once; a new one identifies only the seeds not yet run, saying which in one line.
    ``widget.figure`` is the :class:`NoiseFigure` the callback redraws."""
    import ipywidgets as W
    _check(float(nsr_percent), n_samples, n_seeds)
    style = {"description_width": "initial"}
    controls = dict(
        nsr_percent=W.FloatSlider(value=nsr_percent, min=0.0, max=100.0, step=5.0, description="NSR [%]",
                                  readout_format=".0f", continuous_update=False, style=style),
        n_samples=W.IntSlider(value=n_samples, min=250, max=4000, step=250, description="record length N",
                              continuous_update=False, style=style),
        n_seeds=W.IntSlider(value=n_seeds, min=1, max=5, step=1, description="seeds",
                            continuous_update=False, style=style),
    )
    figure = NoiseFigure()
    calls = []

    def update(nsr_percent, n_samples, n_seeds):
        # a long record takes a tenth of a second or more per seed: say in one line which seeds
        # run, then show the figure.  Not on the first call, made while the cell itself runs.
        from IPython.display import clear_output
        progress = bool(calls)
        calls.append(1)
        todo = [s for s in range(int(n_seeds)) if _key(nsr_percent, n_samples, s) not in _RUNS]
        if progress and todo:
            print(f"identifying seed{'s' if len(todo) > 1 else ''} {', '.join(map(str, todo))} "
                  f"({len(todo)} new; NSR {nsr_percent:g} %, N = {n_samples}) ...", flush=True)
        for s in todo:
            _experiment(float(nsr_percent), int(n_samples), s)
        if progress and todo:
            clear_output(wait=True)
        return explore_noise(nsr_percent, n_samples, n_seeds, draw=False)

    return interactive_figure(update, figure, controls)
