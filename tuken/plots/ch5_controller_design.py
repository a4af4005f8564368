"""Figures for the Chapter 5 notebook (controller design).

Schematics drawn in code from the dissertation's text (the original images are not
available): Fig 5.2 (RST control law), Fig 5.4 (Smith predictor), Fig 5.5 (Smith
predictor with feedforward compensator), Fig 5.6 (software organisation of ONESHOT).
Data figures built from :mod:`tuken.design` results: the observer search path
(Eqs 6.12-6.17), the loss of stability under plant-gain mismatch, and the static
stand-ins of the Chapter 5 widget (families of step responses over the slider range).

Every function returns a matplotlib Figure and never calls ``plt.show()``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tuken.design import pole_placement
from tuken.poly import polyadd, polymul, roots

__all__ = ["block_diagram", "software_organization", "ObserverSweep", "observer_sweep",
           "plot_search", "plot_gain_mismatch", "compare_steps", "tau_family",
           "observer_family", "structure_family", "max_r1_root"]


# ------------------------------------------------------------------ drawing primitives

from ._schematic import _arrow, _box, _canvas, _sum  # noqa: E402  (shared drawing helpers)


def block_diagram(figure: str = "5.2"):
    """Block diagram of Fig 5.2, 5.4 or 5.5, drawn from the text of Sections 5.2-5.5.

    * ``"5.2"``: the RST law ``R u = T T_r - S T_a`` around the delay-free plant B/A.
    * ``"5.4"``: the Smith predictor: the controller feeds back the model output
      ``B^/A^ u`` (point B) plus the mismatch ``T_a - z^-k^ B^/A^ u`` (outer loop).
    * ``"5.5"``: Fig 5.4 plus the speed reference S_ref acting through ``D/C z^-kd``
      on the torque and the feedforward compensator ``C_d(z)`` of Eq 5.26.
    """
    if figure == "5.2":
        fig, ax = _canvas(11, 4, (8.5, 3.1))
        _box(ax, 2.0, 2.6, "$T(z)$")
        _sum(ax, 3.6, 2.6, signs={"left": "+", "bottom": "−"})
        _box(ax, 5.2, 2.6, r"$\dfrac{1}{R(z)}$")
        _box(ax, 7.8, 2.6, r"$\dfrac{B(z)}{A(z)}$", w=1.5)
        _box(ax, 5.2, 0.9, "$S(z)$")
        _arrow(ax, [(0.3, 2.6), (1.35, 2.6)], "$T_r$")
        _arrow(ax, [(2.65, 2.6), (3.42, 2.6)])
        _arrow(ax, [(3.78, 2.6), (4.55, 2.6)])
        _arrow(ax, [(5.85, 2.6), (7.05, 2.6)], "$u$")
        _arrow(ax, [(8.55, 2.6), (10.7, 2.6)], "$T_a$")
        _arrow(ax, [(9.6, 2.6), (9.6, 0.9), (5.85, 0.9)])
        _arrow(ax, [(4.55, 0.9), (3.6, 0.9), (3.6, 2.42)])
        ax.set_title("Fig 5.2: pole assignment control law $R u = T\\,T_r - S\\,T_a$", fontsize=10)
        return fig
    if figure in ("5.4", "5.5"):
        ff = figure == "5.5"
        fig, ax = _canvas(13, 7.2 if ff else 5.6, (9.5, 5.2 if ff else 4.1))
        y0 = 4.6 if ff else 3.8
        _box(ax, 1.6, y0, "$T(z)$")
        _sum(ax, 3.0, y0, signs={"left": "+", "bottom": "−"})
        _box(ax, 4.4, y0, r"$\dfrac{1}{R(z)}$")
        _box(ax, 8.2, y0, r"$\dfrac{B(z)}{A(z)}$", w=1.5)
        _box(ax, 10.0, y0, "$z^{-k}$", w=1.0)
        out_x = 11.3
        if ff:
            _sum(ax, 5.5, y0, signs={"left": "+", "top": "−"})
            _sum(ax, out_x, y0, signs={"left": "+", "top": "+"})
            _box(ax, 8.2, 6.55, r"$\dfrac{D(z)}{C(z)} z^{-k_d}$", w=1.9)
            _box(ax, 5.5, 5.6, "$C_d(z)$", w=1.1)
            _arrow(ax, [(0.2, 6.55), (7.25, 6.55)], "$S_{ref}$")
            ax.plot([5.5], [6.55], "ko", ms=3)
            _arrow(ax, [(5.5, 6.55), (5.5, 5.95)])
            _arrow(ax, [(9.15, 6.55), (out_x, 6.55), (out_x, y0 + 0.18)])
            _arrow(ax, [(5.5, 5.25), (5.5, y0 + 0.18)])
            _arrow(ax, [(5.05, y0), (5.32, y0)])
            _arrow(ax, [(5.68, y0), (7.45, y0)], "$u$", offset=(0.5, 0.15))
            _arrow(ax, [(10.5, y0), (out_x - 0.18, y0)])
            _arrow(ax, [(out_x + 0.18, y0), (12.8, y0)], "$T_a$")
            tap = 12.2
        else:
            _arrow(ax, [(5.05, y0), (7.45, y0)], "$u$")
            _arrow(ax, [(10.5, y0), (12.8, y0)], "$T_a$")
            tap = 11.6
        _arrow(ax, [(8.95, y0), (9.5, y0)])
        _arrow(ax, [(0.2, y0), (0.95, y0)], "$T_r$")
        _arrow(ax, [(2.25, y0), (2.82, y0)])
        _arrow(ax, [(3.18, y0), (3.75, y0)])
        ym = y0 - 1.5
        uxm = 6.6
        _box(ax, 8.2, ym, r"$\dfrac{\hat B(z)}{\hat A(z)}$", w=1.5)
        _box(ax, 10.0, ym, r"$z^{-\hat k}$", w=1.0)
        _sum(ax, tap, ym, signs={"top": "+", "left": "−"})
        _arrow(ax, [(uxm, y0), (uxm, ym), (7.45, ym)])
        _arrow(ax, [(8.95, ym), (9.5, ym)])
        _arrow(ax, [(10.5, ym), (tap - 0.18, ym)])
        _arrow(ax, [(tap, y0), (tap, ym + 0.18)])
        # point B: the predicted, delay-free output
        ax.plot([9.2], [ym], "ko", ms=4)
        ax.text(9.2, ym + 0.2, "B", fontsize=9, ha="center")
        ys = ym - 1.4
        _sum(ax, 9.2, ys, signs={"left": "+", "top": "+"})
        _arrow(ax, [(9.2, ym), (9.2, ys + 0.18)])
        _arrow(ax, [(tap, ym - 0.18), (tap, ys), (9.38, ys)], "$e_m$", label_at=1,
               offset=(0.9, 0.1))
        _box(ax, 4.4, ys, "$S(z)$")
        _arrow(ax, [(9.02, ys), (5.05, ys)])
        _arrow(ax, [(3.75, ys), (3.0, ys), (3.0, y0 - 0.18)])
        title = ("Fig 5.5: Smith predictor with feedforward compensator $C_d(z)$ (Eq 5.26)" if ff
                 else "Fig 5.4: Smith predictor for the throttle-torque system")
        ax.set_title(title, fontsize=10)
        return fig
    raise ValueError(f"figure must be '5.2', '5.4' or '5.5', got {figure!r}")


def software_organization():
    """Fig 5.6: organisation of ONESHOT (Section 5.7, Appendix C listing)."""
    fig, ax = _canvas(14, 7, (10, 5))
    _box(ax, 7, 6.2, "Main program (ONESHOT)\ntrajectories, sampling period from the delay,\n"
                     "safety checks, torque loop, GE speed reference", w=6.2, h=1.1, fontsize=9)
    subs = [(1.2, "Start"), (3.2, "Ident"), (5.6, "Parest"), (8.4, "Design"),
            (10.7, "Feedcom"), (12.8, "Stop")]
    for x, name in subs:
        _box(ax, x, 4.1, name, w=1.7, h=0.6, fc="#fdf3e1")
        _arrow(ax, [(7, 5.65), (x, 4.4)])
    leaves = {
        "Parest": [(3.9, "Model1-6\n(PMF + RLS)"), (6.2, "Convert1-6,\nTustin24-55")],
        "Design": [(8.7, "Control1, 1i,\n2, 2c, 2i, 2ic,\n3, 3c, 3i, 3ic")],
        "Feedcom": [(11.2, "Convert, Tustin\n(ZOH of ratios)")],
    }
    xs = dict((n, x) for x, n in subs)
    for parent, kids in leaves.items():
        for x, text in kids:
            _box(ax, x, 2.3, text, w=2.1, h=1.1, fc="#eaf6ea", fontsize=8.5)
            _arrow(ax, [(xs[parent], 3.8), (x, 2.85)])
    _box(ax, 3.9, 0.6, "Rud\n(U-D RLS)", w=2.1, h=0.8, fc="#eaf6ea", fontsize=8.5)
    _arrow(ax, [(3.9, 1.75), (3.9, 1.0)])
    _box(ax, 7.45, 0.6, "Roots (cubic)", w=2.0, h=0.6, fc="#eaf6ea", fontsize=8.5)
    _arrow(ax, [(6.2, 1.75), (7.1, 0.9)])
    _arrow(ax, [(8.7, 1.75), (7.8, 0.9)])
    ax.set_title("Fig 5.6: organisation of the one-shot self-tuning software (Section 5.7)",
                 fontsize=10)
    return fig


# ------------------------------------------------------------------ observer sweep
def max_r1_root(design) -> float:
    """Largest |root of R1| of a design (0 when R1 is constant)."""
    rr = roots(design.R1)
    return float(np.max(np.abs(rr))) if rr.size else 0.0


@dataclass(frozen=True)
class ObserverSweep:
    """Designs over a grid of fixed observer zeros ``a_o`` (same plant and settings)."""
    a_o: np.ndarray
    max_r1_root: np.ndarray
    modulus_margin: np.ndarray
    delay_margin: np.ndarray
    search_a_o: float


def observer_sweep(b, a, h=0.2, tau=0.30, integrator=True, cancel_zeros=False,
                   grid=None, delay_margins: bool = True) -> ObserverSweep:
    """max |root of R1|, modulus and delay margin for each fixed ``a_o`` in ``grid``,
    and where the modified search (Section 5.3) stops for the same settings.

    ``delay_margins=False`` leaves the delay margins NaN: finding each one closes the loop for
    every delay up to the first that destabilises it, more than half of a sweep's time, and the
    Chapter 5 explorer does not show them."""
    grid = np.round(np.arange(0.0, 0.951, 0.01), 2) if grid is None else np.asarray(grid, float)
    mr, mm, dm = [], [], []
    for ao in grid:
        d = pole_placement(b, a, h, tau, integrator=integrator, cancel_zeros=cancel_zeros,
                           observer=float(ao))
        mr.append(max_r1_root(d))
        mm.append(d.report.modulus_margin)
        dm.append(d.report.delay_margin if delay_margins else float("nan"))
    s = pole_placement(b, a, h, tau, integrator=integrator, cancel_zeros=cancel_zeros,
                       observer="search")
    return ObserverSweep(grid, np.array(mr), np.array(mm), np.array(dm),
                         float(s.a_o) if s.search_succeeded else float("nan"))


def plot_search(search_design, sweep: ObserverSweep, printed_a_o=None, fig=None):
    """The modified search: max |root of R1| (log scale) and modulus margin against a_o.

    ``search_design.search_path`` supplies the steps the search actually took (dots);
    ``sweep`` the curve over the full range; ``printed_a_o`` marks the text's value.
    """
    import matplotlib.pyplot as plt
    if fig is None:
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    ax, ax2 = fig.axes[:2]
    ax.semilogy(sweep.a_o, sweep.max_r1_root, "-", color="C0", lw=1.2, label="fixed $a_o$ sweep")
    path = search_design.search_path
    ax.semilogy([s.a_o for s in path], [max(s.max_root, 1e-3) for s in path], "o", ms=3,
                color="C0", label="search steps")
    ax.axhline(1.0, color="k", ls="--", lw=0.8)
    ax.axvline(search_design.a_o, color="C2", lw=1.2,
               label=f"search stops: $a_o$ = {search_design.a_o:.2f}")
    if printed_a_o is not None:
        ax.axvline(float(printed_a_o), color="C3", ls=":", lw=1.4,
                   label=f"printed $a_o$ = {float(printed_a_o):.2f}")
    ax.set_xlabel("observer zero $a_o$")
    ax.set_ylabel("max |root of $R_1$|")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    ax2.plot(sweep.a_o, sweep.modulus_margin, color="C1", label="modulus margin $1/M_s$")
    ax2.axvline(search_design.a_o, color="C2", lw=1.2)
    ax2.set_xlabel("observer zero $a_o$")
    ax2.set_ylabel("modulus margin $1/M_s$")
    ax2.set_ylim(bottom=0)
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def plot_gain_mismatch(designs: dict, b, a, gains=None, fig=None):
    """Largest closed-loop pole modulus when the controllers in ``designs`` (label ->
    design) run on the plant ``g B/A`` instead of ``B/A``, for each gain factor ``g``."""
    import matplotlib.pyplot as plt
    gains = np.linspace(0.9, 1.1, 81) if gains is None else np.asarray(gains, float)
    if fig is None:
        fig, _ = plt.subplots(figsize=(6, 3.6))
    ax = fig.axes[0]
    b = np.asarray(b, float)
    a = np.asarray(a, float)
    for label, d in designs.items():
        m = [np.max(np.abs(roots(polyadd(polymul(a, d.R), polymul(g * b, d.S))))) for g in gains]
        ax.plot(gains, m, label=label)
    ax.axhline(1.0, color="k", ls="--", lw=0.8)
    ax.set_xlabel("plant gain / model gain")
    ax.set_ylabel("max |closed-loop pole|")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig


# ------------------------------------------------------------------ step families
def compare_steps(designs: dict, fig=None, disturbance=False):
    """Step responses (top) and control signals (bottom) of several designs, overlaid
    (Figs 5.3, 6.3, 6.4 are single designs of this plot)."""
    import matplotlib.pyplot as plt
    if fig is None:
        fig, _ = plt.subplots(2, 1, sharex=True, figsize=(6.5, 5))
    ay, au = fig.axes[:2]
    for label, d in designs.items():
        st = d.report.step
        y, u = (st.y_dist, st.u_dist) if disturbance else (st.y, st.u)
        ay.step(st.t, y, where="post", label=label)
        au.step(st.t, u, where="post", label=label)
    ay.set_ylabel("output-disturbance response" if disturbance else "torque (unit reference step)")
    au.set_ylabel("control signal $u$")
    au.set_xlabel("time [s]")
    for ax in (ay, au):
        ax.grid(True, alpha=0.3)
    ay.legend(fontsize="small")
    fig.tight_layout()
    return fig


def tau_family(b, a, h=0.2, taus=(0.15, 0.2, 0.3, 0.5, 0.8), **design_kw):
    """Stand-in for the τ slider: reference-step output and control over ``taus``."""
    kw = dict(observer="search")
    kw.update(design_kw)
    designs = {f"τ = {t:.2f} s": pole_placement(b, a, h, t, **kw) for t in taus}
    return compare_steps(designs)


def observer_family(b, a, h=0.2, tau=0.30, a_os=(0.0, 0.2, 0.46, 0.7, 0.9), **design_kw):
    """Stand-in for the a_o slider: the *reference* step does not depend on a_o
    (finding F11), so this shows the unit output-disturbance step for each a_o."""
    designs = {}
    for ao in a_os:
        d = pole_placement(b, a, h, tau, observer=float(ao), **design_kw)
        flag = "" if d.implementable else " (unstable R)"
        designs[f"$a_o$ = {ao:.2f}{flag}"] = d
    return compare_steps(designs, disturbance=True)


def structure_family(b, a, h=0.2, tau=0.30, observer="search"):
    """Stand-in for the integrator / zero-cancellation check boxes: all four designs.

    Left column: unit reference step (identical with and without integrator, since
    both realise Bm/Am); right column: unit output-disturbance step, where the missing
    integrator leaves a steady-state error.
    """
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(2, 2, sharex=True, figsize=(10, 5.5))
    styles = {(True, False): ("C0", "-"), (True, True): ("C1", "-"),
              (False, False): ("C2", "--"), (False, True): ("C3", "--")}
    for (integ, cancel), (col, ls) in styles.items():
        d = pole_placement(b, a, h, tau, integrator=integ, cancel_zeros=cancel,
                           observer=observer)
        st = d.report.step
        lab = (f"{'integrator' if integ else 'no integrator'}, "
               f"{'cancel zeros' if cancel else 'keep zeros'}")
        for j, (y, u) in enumerate(((st.y, st.u), (st.y_dist, st.u_dist))):
            axs[0, j].step(st.t, y, where="post", color=col, ls=ls, label=lab)
            axs[1, j].step(st.t, u, where="post", color=col, ls=ls, label=lab)
    axs[0, 0].set_ylabel("torque")
    axs[1, 0].set_ylabel("control signal $u$")
    axs[0, 0].set_title("unit reference step", fontsize=9)
    axs[0, 1].set_title("unit output-disturbance step", fontsize=9)
    for ax in axs.flat:
        ax.grid(True, alpha=0.3)
    for ax in axs[1]:
        ax.set_xlabel("time [s]")
    axs[0, 1].legend(fontsize="small")
    fig.tight_layout()
    return fig


from . import readable_figures  # noqa: E402

readable_figures(globals())
