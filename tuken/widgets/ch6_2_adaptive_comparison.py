"""Chapter 6 widget: one shortened transient cycle under a chosen strategy and seed.

Controls (issue 7, item 4): the strategy (``tuken.strategies.STRATEGY_NAMES``), the seed of the
simulated test cell, the length of the shortened cycle (120-300 s of the 1199-s cycle, so a
callback takes about a second) and the prefilter (1.45 or 6.5 rad/s, Section 6.6).  Shown:
reference vs measured engine torque and speed, and the Table 5.1 items of the run (a shortened
cycle is not a valid test length; the items show how well the strategy tracks, not a verdict
on the test).

:func:`run_short_cycle` does the work and returns a :class:`CycleView` (small, frozen, testable);
:func:`cycle_widget` wraps it in ``ipywidgets.interactive`` (result in ``widget.result``, not
auto-displayed).  The widget keeps one :class:`CycleFigure`, updated in place and shown as a
PNG, and runs each setting once (a setting seen before answers at once; a new one first says
what it runs).  A new setting costs what the run costs: a few tenths of a second for the
one-shot and fixed controllers, about a second for the adaptive regulator and for gain
scheduling, whose band step tests run first (``benchmarks/bench_widgets.py``).
``run_short_cycle(draw=True)`` calls ``plt.show()``, as a widget callback must.
"""
from __future__ import annotations

import textwrap
from dataclasses import dataclass

import numpy as np

from tuken.strategies import STRATEGY_NAMES
from tuken.widgets._common import Memo, interactive_figure

__all__ = ["CycleView", "CycleFigure", "run_short_cycle", "cycle_widget", "DURATIONS", "PREFILTERS"]

DURATIONS = (120, 300)
PREFILTERS = (1.45, 6.5)
ITEMS = ("speed_se", "torque_se", "power_se", "speed_m", "torque_m", "power_m", "speed_r2", "torque_r2",
         "power_r2", "speed_b", "torque_b", "power_b")


@dataclass(frozen=True, eq=False)
class CycleView:
    """What one widget update ran: per-second reference and measured torque/speed, the Table 5.1
    items (``items["torque_se"]`` ...), the items outside their limits, fallbacks and whether the
    shortened run completed."""
    strategy: str
    seed: int
    duration_s: int
    prefilter_rad_s: float
    time_s: np.ndarray
    ref_torque_ftlb: np.ndarray
    torque_ftlb: np.ndarray
    ref_speed_rpm: np.ndarray
    speed_rpm: np.ndarray
    items: dict
    failed: tuple
    n_fallbacks: int
    completed: bool
    stop_text: str
    #: one line: the configuration the strategy ran (estimator, tau, observer rule)
    configuration: str = ""

    def __repr__(self):
        state = "completed" if self.completed else self.stop_text
        return (f"CycleView({self.strategy}, seed {self.seed}, {self.duration_s} s, prefilter "
                f"{self.prefilter_rad_s:g} rad/s: torque SE {self.items['torque_se']:.2f} ft-lb, "
                f"m {self.items['torque_m']:.4f}, r2 {self.items['torque_r2']:.4f}; "
                f"{len(self.failed)} items outside Table 5.1; {state})")


def _check(strategy, seed, duration_s, prefilter):
    if strategy not in STRATEGY_NAMES:
        raise ValueError(f"strategy must be one of {STRATEGY_NAMES}, got {strategy!r}")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if not DURATIONS[0] <= duration_s <= DURATIONS[1]:
        raise ValueError(f"duration_s must lie in {DURATIONS[0]}..{DURATIONS[1]} s, got {duration_s}")
    if float(prefilter) not in PREFILTERS:
        raise ValueError(f"prefilter must be one of {PREFILTERS} rad/s, got {prefilter}")


def run_short_cycle(strategy: str = "one-shot", seed: int = 0, duration_s: int = 200, prefilter: float = 1.45,
                    draw: bool = True, config: str | None = None) -> CycleView:
    """Prepare ``strategy`` on ``SimulatedTestCell(seed=seed)`` and run the first ``duration_s``
    seconds of the cycle (``tuken.run.run_cycle`` on ``cycle.segment``); optionally draw it.
    ``config``: the strategy configuration (None: :data:`tuken.strategies.config.DEFAULT_CONFIG`,
    the listing's; or ``"robust"``; ignored for the adaptive regulator, which has one, and for
    ENGINE's fixed controller, which designs nothing)."""
    from tuken.cycle import denormalize
    from tuken.run import run_cycle
    from tuken.run.result import configuration_text
    _check(strategy, seed, duration_s, prefilter)
    cycle = denormalize().segment(0, int(duration_s) + 1)
    opts = {} if float(prefilter) == 1.45 else {"prefilter": float(prefilter)}
    from tuken.strategies.config import DEFAULT_CONFIG
    config = DEFAULT_CONFIG if config is None else config
    sopts = {"config": config} if strategy not in ("adaptive", "fixed") else None
    r = run_cycle(strategy, cycle=cycle, seed=int(seed), progress=False, cell_options=opts, strategy_options=sopts)
    items = {}
    for key in ITEMS:
        q, s = key.split("_")
        try:
            items[key] = r.item(q, s)
        except Exception:          # a run that stopped before any regression
            items[key] = float("nan")
    failed = tuple(r.reasons) if r.completed else (r.stop_text,)
    view = CycleView(strategy, int(seed), int(duration_s), float(prefilter), np.asarray(r.time_s, float),
                     np.asarray(r.reference.torque_ftlb, float), np.asarray(r.torque_ftlb, float),
                     np.asarray(r.reference.speed_rpm, float), np.asarray(r.speed_rpm, float), items, failed,
                     len(r.fallbacks), bool(r.completed), r.stop_text, configuration_text(r.configuration))
    if draw:
        import matplotlib.pyplot as plt
        fig = _draw(view)
        plt.show()
        plt.close(fig)
    return view


def _stop_time(v: CycleView) -> float:
    """The last second with a measured torque (where an early stop happened)."""
    ok = np.flatnonzero(np.isfinite(v.torque_ftlb))
    return float(v.time_s[ok[-1]]) if ok.size else 0.0


def _texts(v: CycleView) -> tuple[str, str]:
    """(title, why): the figure's title and, for a run that stopped early, why it stopped."""
    it = v.items
    txt = (f"torque: SE {it['torque_se']:.2f} ft-lb, m {it['torque_m']:.4f}, r² {it['torque_r2']:.4f}, "
           f"b {it['torque_b']:.2f} | power SE {it['power_se']:.2f} BHP | {len(v.failed)} items outside Table 5.1")
    why = ""
    if not v.completed:
        txt = f"run stopped early at {_stop_time(v):.0f} s: statistics not computed"
        why = "\n".join(textwrap.wrap(f"Why: {v.stop_text}", 90))
    title = (f"{v.strategy}, simulated test cell, seed {v.seed}, first {v.duration_s} s, prefilter "
             f"{v.prefilter_rad_s:g} rad/s\n{txt}")
    if v.configuration:
        title += "\n" + textwrap.shorten(v.configuration, 120)
    return title, why


def _why_box(ax, why: str):
    return ax.text(0.01, 0.04, why, transform=ax.transAxes, fontsize=8, color="C3", va="bottom",
                   bbox=dict(boxstyle="round", fc="white", ec="C3", alpha=0.9))


def _draw(v: CycleView):
    import matplotlib.pyplot as plt
    fig = CycleFigure(plt.figure(figsize=(10, 5)))
    fig.update(v)
    return fig.fig


class CycleFigure:
    """The widget's two panels, built once and updated in place.

    :meth:`update` replaces the data of the four traces, rescales the axes, moves the
    stop marker and sets the title and the "Why:" box (shown only for a run that stopped
    early); :meth:`png` renders with Agg (:mod:`tuken.widgets._common`).  It draws what
    :func:`_draw` draws.
    """

    def __init__(self, fig=None, dpi: float = 80):
        from matplotlib.figure import Figure
        self.fig = fig = Figure(figsize=(10, 5), dpi=dpi) if fig is None else fig
        self.at, self.asp = at, asp = fig.subplots(2, 1, sharex=True)
        self.ref_t = at.plot([], [], "k", lw=0.7, label="reference")[0]
        self.meas_t = at.plot([], [], "C1", lw=0.7, label="measured")[0]
        self.ref_s = asp.plot([], [], "k", lw=0.7, label="reference")[0]
        self.meas_s = asp.plot([], [], "C0", lw=0.7, label="measured")[0]
        at.set_ylabel("engine torque (ft-lb)")
        asp.set_ylabel("speed (rpm)")
        asp.set_xlabel("cycle time (s)")
        self.stops = [a.axvline(0.0, color="C3", lw=1.2, ls="--", visible=False) for a in (at, asp)]
        for a in (at, asp):
            a.grid(True, alpha=0.3)
            a.legend(fontsize=8, loc="upper right")
        self.why = _why_box(at, "")
        self.why.set_visible(False)
        self.title = at.set_title(" \n \n ", fontsize=9)
        fig.tight_layout()

    def update(self, v: CycleView) -> None:
        """Show ``v``."""
        for line, y in ((self.ref_t, v.ref_torque_ftlb), (self.meas_t, v.torque_ftlb),
                        (self.ref_s, v.ref_speed_rpm), (self.meas_s, v.speed_rpm)):
            line.set_data(v.time_s, y)
        for ax in (self.at, self.asp):
            ax.relim()
            ax.autoscale_view()
        title, why = _texts(v)
        for line in self.stops:
            line.set_xdata([_stop_time(v)] * 2)
            line.set_visible(not v.completed)
        self.why.set_text(why)
        self.why.set_visible(not v.completed)
        self.title.set_text(title)

    def png(self) -> bytes:
        from tuken.widgets._common import png
        return png(self.fig)


def _run_undrawn(strategy, seed, duration_s, prefilter, config) -> CycleView:
    return run_short_cycle(strategy, seed, duration_s, prefilter, draw=False, config=config)


_RUNS = Memo(_run_undrawn, maxsize=128)
"""The widget's runs per (strategy, seed, duration, prefilter, config): going back to a
setting seen before answers at once."""


def cycle_widget(strategy: str = "one-shot", seed: int = 0, duration_s: int = 200, prefilter: float = 1.45,
                 config: str | None = None):
    """``ipywidgets.interactive`` around :func:`run_short_cycle`.

    Children: ``strategy`` dropdown, ``seed`` slider (0-9), ``duration`` slider (120-300 s, step 30),
    ``prefilter`` toggle (1.45 / 6.5 rad/s), then the output.  ``widget.result`` is the latest
    :class:`CycleView`.  ``config``: the strategies' configuration, fixed for the widget (None:
    the listing's, :data:`tuken.strategies.config.DEFAULT_CONFIG`)."""
    import ipywidgets as W

    from tuken.strategies.config import DEFAULT_CONFIG
    config = DEFAULT_CONFIG if config is None else config
    _check(strategy, seed, duration_s, prefilter)
    style = {"description_width": "initial"}
    controls = dict(
        strategy=W.Dropdown(options=list(STRATEGY_NAMES), value=strategy, description="strategy"),
        seed=W.IntSlider(value=seed, min=0, max=9, step=1, description="seed", continuous_update=False),
        duration_s=W.IntSlider(value=duration_s, min=DURATIONS[0], max=DURATIONS[1], step=30,
                               description="cycle length [s]", continuous_update=False, style=style),
        prefilter=W.ToggleButtons(options=list(PREFILTERS), value=float(prefilter), description="prefilter rad/s",
                                  style=style),
    )

    figure = CycleFigure()
    calls = []

    def update(strategy, seed, duration_s, prefilter):
        # a new setting runs the cell (up to a few seconds for gain scheduling, which first
        # runs its band step tests): say so at once, then replace the message by the figure
        # (not on the first call, made while the cell runs: see
        # tuken.widgets.ch4_parameter_estimation.noise_widget)
        from IPython.display import clear_output
        key = (strategy, int(seed), int(duration_s), float(prefilter), config)
        if calls and key not in _RUNS:
            print(f"running the first {duration_s} s of the cycle with {strategy}, seed {seed} "
                  "(step tests, design, then the cycle) ...", flush=True)
            clear_output(wait=True)
        calls.append(1)
        _check(strategy, seed, duration_s, prefilter)
        return _RUNS(key)

    return interactive_figure(update, figure, controls)

