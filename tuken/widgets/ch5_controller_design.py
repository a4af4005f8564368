"""Chapter 5 widget: explore the RST pole-zero placement design (Sections 5.2-5.3).

Controls (issue 7, item 4): the plant (Eq 6.10, Eq 6.1 or ENGINE's safe plant), the
closed-loop time constant τ, the observer zero ``a_o`` (fixed; the modified search's
choice for the same settings is marked), integrator on/off, zero cancellation on/off.
Shown: the unit reference step (output and control signal), the unit output-disturbance
step (dashed, the only response the observer changes: finding F11), the roots of R in
the z-plane, and max |root of R1| and the modulus margin over ``a_o``.

:func:`explore_design` does the work and returns a :class:`DesignView`, a small frozen
result that tests can check; :func:`design_widget` wraps it in
``ipywidgets.interactive`` (the result is in ``widget.result`` and is not
auto-displayed). Both call ``plt.show()`` when they draw, as a widget callback must.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from tuken.design import pole_placement
from tuken.design.dissertation import PLANT_6_1, PLANT_6_10
from tuken.design.safe import ENGINE_PLANT_Z
from tuken.plots.ch5_controller_design import max_r1_root, observer_sweep
from tuken.widgets._common import BlitFigure, interactive_figure

__all__ = ["PLANTS", "DesignView", "DesignFigure", "explore_design", "design_widget"]

PLANTS = {
    "Eq 6.10 (3rd order)": PLANT_6_10,
    "Eq 6.1 (2nd order)": PLANT_6_1,
    "safe plant (ENGINE)": (ENGINE_PLANT_Z["b"], ENGINE_PLANT_Z["a"]),
}
"""Plants the widget offers: name -> (b, a), z-domain, h = 0.2 s, delay-free."""

H = 0.2


@dataclass(frozen=True, eq=False)
class DesignView:
    """What one widget update computed (all polynomials in descending powers of z).

    ``search_a_o``: where the modified search stops for the same plant, τ, integrator
    and cancellation (NaN if it fails); ``r_roots``: roots of R; ``max_r1_root``:
    largest |root of R1|; ``t, y, u``: unit reference step; ``y_dist, u_dist``: unit
    output-disturbance step; ``peak_u``: max |u| of the reference step.
    """
    plant: str
    tau: float
    a_o: float
    integrator: bool
    cancel_zeros: bool
    search_a_o: float
    R: np.ndarray
    S: np.ndarray
    T: np.ndarray
    r_roots: np.ndarray
    max_r1_root: float
    implementable: bool
    reasons: tuple
    modulus_margin: float
    delay_margin: float
    peak_u: float
    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    y_dist: np.ndarray
    u_dist: np.ndarray

    def __repr__(self):
        state = "implementable" if self.implementable else "NOT implementable"
        return (f"DesignView({self.plant}, tau={self.tau:.2f} s, a_o={self.a_o:.2f} "
                f"(search: {self.search_a_o:.2f}), integrator={self.integrator}, "
                f"cancel={self.cancel_zeros}: max|root R1|={self.max_r1_root:.3g}, "
                f"modulus margin={self.modulus_margin:.3f}, {state})")


def _check(plant, tau, a_o):
    if plant not in PLANTS:
        raise ValueError(f"plant must be one of {list(PLANTS)}, got {plant!r}")
    if not (np.isfinite(tau) and tau > 0):
        raise ValueError(f"tau must be a positive time constant in seconds, got {tau}")
    if not -1.0 < a_o < 1.0:
        raise ValueError(f"a_o must lie in (-1, 1), got {a_o}")


@lru_cache(maxsize=64)
def _sweep(plant: str, tau: float, integrator: bool, cancel_zeros: bool):
    """The fixed-``a_o`` sweep for one setting (cached: moving ``a_o`` does not change it);
    without the delay margins, which the explorer does not show."""
    b, a = PLANTS[plant]
    return observer_sweep(b, a, H, tau, integrator, cancel_zeros, grid=SWEEP_GRID, delay_margins=False)


SWEEP_GRID = np.round(np.arange(0.0, 0.951, 0.025), 3)
Z_LIMITS = (1.3, 2.0, 3.0, 5.0, 10.0, 20.0, 30.0, 50.0, 100.0)


def explore_design(plant: str = "Eq 6.10 (3rd order)", tau: float = 0.30, a_o: float = 0.0,
                   integrator: bool = True, cancel_zeros: bool = False, draw: bool = True,
                   n_step: int = 26) -> DesignView:
    """Design with a fixed observer zero ``a_o`` and (if ``draw``) show the four panels.

    ``tau`` [s] sets ``Am = (z - exp(-0.2/tau))^n``; ``a_o`` the observer
    ``Ao = (z - a_o)^l`` (Eq 5.11). The modified search (Section 5.3) is run for the same
    settings so its choice can be marked.
    """
    _check(plant, float(tau), float(a_o))
    b, a = PLANTS[plant]
    d = pole_placement(b, a, H, float(tau), integrator=bool(integrator),
                       cancel_zeros=bool(cancel_zeros), observer=float(a_o), n_step=n_step)
    sweep = _sweep(plant, float(tau), bool(integrator), bool(cancel_zeros))
    rep = d.report
    st = rep.step
    view = DesignView(
        plant=plant, tau=float(tau), a_o=float(a_o), integrator=bool(integrator),
        cancel_zeros=bool(cancel_zeros), search_a_o=sweep.search_a_o, R=d.R, S=d.S, T=d.T,
        r_roots=rep.controller_poles, max_r1_root=max_r1_root(d),
        implementable=rep.implementable, reasons=rep.reasons,
        modulus_margin=rep.modulus_margin, delay_margin=rep.delay_margin,
        peak_u=rep.peak_control, t=st.t, y=st.y, u=st.u, y_dist=st.y_dist, u_dist=st.u_dist)
    if draw:
        import matplotlib.pyplot as plt
        fig = plt.figure(figsize=(10, 6.4))
        DesignFigure(fig).update(view, sweep)
        plt.show()
        plt.close(fig)
    return view


class DesignFigure(BlitFigure):
    """The four panels of the design explorer, built once and updated in place.

    :meth:`update` changes only the data of the existing artists (step responses, roots of
    R, the sweep curves and the two a_o markers), the title and, in steps, the axis limits;
    :meth:`png` (:class:`tuken.widgets._common.BlitFigure`) renders the figure with Agg,
    without the two-pass tight bounding box of the inline backend, and redraws only the data
    artists when no limit changed.  This is what keeps one move of any control of the widget
    under 0.3 s.
    """

    def __init__(self, fig=None, dpi: float = 80):
        if fig is None:
            from matplotlib.figure import Figure
            fig = Figure(figsize=(10, 6.4), dpi=dpi)
        self.fig = fig
        (ay, au), (az, ao) = fig.subplots(2, 2)
        self.ay, self.au, self.az, self.ao = ay, au, az, ao
        self.panels = (ay, au, az, ao)
        self.lines = {}
        for ax, key in ((ay, "y"), (au, "u")):
            self.lines[key] = ax.step([0], [0], where="post", label="reference step")[0]
            self.lines[key + "_dist"] = ax.step([0], [0], where="post", ls="--",
                                                label="output-disturbance step")[0]
            ax.set_xlabel("time [s]")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize="small", loc="best")
        ay.set_ylabel("torque (output)")
        au.set_ylabel("control signal u")
        th = np.linspace(0, 2 * np.pi, 200)
        az.plot(np.cos(th), np.sin(th), "k-", lw=0.8)
        self.r_in = az.plot([], [], "x", color="C0", ms=8, mew=2, label="roots of R")[0]
        self.r_out = az.plot([], [], "x", color="C3", ms=8, mew=2,
                             label="roots of R outside the unit circle")[0]
        az.set_aspect("equal", adjustable="box")
        az.grid(True, alpha=0.3)
        az.legend(fontsize="small", loc="lower left")
        az.set_title("z-plane", fontsize=9)
        self.sweep_line = ao.semilogy([0, 0.95], [1, 1], color="C0", label="max |root of R1|")[0]
        ao.axhline(1.0, color="k", ls="--", lw=0.8)
        self.chosen = ao.axvline(0.0, color="C1", lw=1.5, label="chosen a_o")
        self.search = ao.axvline(0.0, color="C2", ls=":", lw=2, label="modified search stops")
        ao.set_xlabel("observer zero a_o")
        ao.set_ylabel("max |root of R1|")
        ao.set_xlim(0.0, 0.95)
        self.ao2 = ao.twinx()
        self.mm_line = self.ao2.plot([0, 0.95], [0, 0], color="C4", alpha=0.7)[0]
        self.ao2.set_ylabel("modulus margin (purple)")
        ao.legend(fontsize="small", loc="upper right")
        self.title = fig.suptitle("", fontsize=10)
        self._sweep = None
        self._laid_out = False

    def _dynamic(self):
        # drawn in this order over the kept image: data, then the legends (so that no
        # line runs over a legend box), then the title
        return (*self.lines.values(), self.r_in, self.r_out, self.sweep_line, self.mm_line,
                self.chosen, self.search,
                *(ax.get_legend() for ax in (self.ay, self.au, self.az, self.ao)), self.title)

    @staticmethod
    def _limits(values, old, pad=0.06):
        """New y-limits for ``values``, or None when ``old`` still fits them well (the data
        inside, and spanning at least a quarter of the range)."""
        lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
        span = max(hi - lo, 1e-9)
        if old is not None and old[0] <= lo and hi <= old[1] and span >= (old[1] - old[0]) / 4:
            return None
        return lo - pad * span, hi + pad * span

    @staticmethod
    def _set_ylim(ax, lim) -> bool:
        """Set ``lim`` on ``ax`` if it differs; True when it did (a full redraw is needed)."""
        if np.allclose(ax.get_ylim(), lim, rtol=1e-9):
            return False
        ax.set_ylim(*lim)
        return True

    def update(self, v: DesignView, sweep=None) -> None:
        """Show ``v`` and ``sweep``, by default the explorer's sweep for ``v``'s settings.

        Sets ``self.full`` (the next :meth:`png` must draw everything: the first time) and
        ``self.stale``, the panels whose axis limits changed, which :meth:`png` redraws;
        everything else is the kept image of axes, ticks and legends, with only the data
        drawn over it.  Axis limits change in steps (hysteresis on the step responses,
        decades on the sweep, fixed steps in the z-plane), so most moves of any control
        redraw only data, and the others one or two panels.
        """
        if sweep is None:
            sweep = _sweep(v.plant, v.tau, v.integrator, v.cancel_zeros)
        full = not self._laid_out
        stale = set()
        for key in ("y", "u", "y_dist", "u_dist"):
            self.lines[key].set_data(v.t, getattr(v, key))
        for ax, key in ((self.ay, "y"), (self.au, "u")):
            lim = self._limits(np.concatenate([getattr(v, key), getattr(v, key + "_dist")]),
                               None if full else ax.get_ylim())
            if lim is not None:
                ax.set_ylim(*lim)
                stale.add(ax)
            if not np.allclose(ax.get_xlim(), (float(v.t[0]), float(v.t[-1]))):
                ax.set_xlim(float(v.t[0]), float(v.t[-1]))
                stale.add(ax)
        rr = v.r_roots
        inside = np.abs(rr) < 1.0 + 1e-9
        self.r_in.set_data(rr[inside].real, rr[inside].imag)
        self.r_out.set_data(rr[~inside].real, rr[~inside].imag)
        need = float(np.max(np.abs(rr))) * 1.1 if rr.size else 0.0
        lim = next((x for x in Z_LIMITS if x >= need), need)   # steps: fewer full redraws
        if not np.isclose(self.az.get_xlim()[1], lim, rtol=1e-6):
            self.az.set_xlim(-lim, lim)
            self.az.set_ylim(-lim, lim)
            stale.add(self.az)
        mr = np.maximum(sweep.max_r1_root, 1e-3)
        self.sweep_line.set_data(sweep.a_o, mr)
        decades = (10.0 ** np.floor(np.log10(min(1e-3, mr.min()) * 0.8)),
                   10.0 ** np.ceil(np.log10(max(10.0, mr.max()) * 1.5)))
        if self._set_ylim(self.ao, decades):
            stale.add(self.ao)
        self.mm_line.set_data(sweep.a_o, sweep.modulus_margin)
        top = max(1e-3, float(np.nanmax(sweep.modulus_margin))) * 1.1
        old = self.ao2.get_ylim()[1]
        if full or not (top <= old <= 2 * top):
            if self._set_ylim(self.ao2, (0.0, top)):
                stale.add(self.ao)
        s = sweep.search_a_o if np.isfinite(sweep.search_a_o) else np.nan
        self.search.set_xdata([s, s])
        self._sweep = sweep
        self.chosen.set_xdata([v.a_o, v.a_o])
        state = "implementable" if v.implementable else "NOT implementable (unstable R)"
        search = f"{v.search_a_o:.2f}" if np.isfinite(v.search_a_o) else "fails"
        self.title.set_text(
            f"{v.plant}, τ = {v.tau:.2f} s, a_o = {v.a_o:.2f} (search: {search}): "
            f"modulus margin {v.modulus_margin:.3f}, {state}")
        if not self._laid_out:
            self.fig.tight_layout(rect=(0, 0, 1, 0.95))
            self._laid_out = True
        self.full = full
        self.stale = stale

    def _panels(self, ax):
        return (self.ao, self.ao2) if ax is self.ao else (ax,)


def design_widget(plant: str = "Eq 6.10 (3rd order)", tau: float = 0.30, a_o: float = 0.0,
                  integrator: bool = True, cancel_zeros: bool = False):
    """``ipywidgets.interactive`` around :func:`explore_design`.

    Children (in order): plant dropdown, ``tau`` slider (0.10-1.00 s), ``a_o`` slider
    (0.00-0.95), ``integrator`` and ``cancel_zeros`` check boxes, the busy indicator (says
    "updating" while a new setting computes), then the output area.
    ``widget.result`` holds the latest :class:`DesignView`.
    """
    import ipywidgets as W
    _check(plant, float(tau), float(a_o))
    style = {"description_width": "initial"}
    controls = dict(
        plant=W.Dropdown(options=list(PLANTS), value=plant, description="plant"),
        tau=W.FloatSlider(value=tau, min=0.10, max=1.00, step=0.05, description="τ [s]",
                          readout_format=".2f", continuous_update=False, style=style),
        a_o=W.FloatSlider(value=a_o, min=0.0, max=0.95, step=0.01, description="observer a_o",
                          readout_format=".2f", continuous_update=False, style=style),
        integrator=W.Checkbox(value=integrator, description="integrator"),
        cancel_zeros=W.Checkbox(value=cancel_zeros, description="cancel zeros"),
    )

    def update(plant, tau, a_o, integrator, cancel_zeros):
        return explore_design(plant, tau, a_o, integrator, cancel_zeros, draw=False)

    return interactive_figure(update, DesignFigure(), controls)
