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

import numpy as np

from tuken.design import pole_placement
from tuken.design.reproduce import PLANT_6_1, PLANT_6_10
from tuken.design.safe import ENGINE_PLANT_Z
from tuken.plots.ch5 import max_r1_root, observer_sweep

__all__ = ["PLANTS", "DesignView", "explore_design", "design_widget"]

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
    sweep = observer_sweep(b, a, H, float(tau), bool(integrator), bool(cancel_zeros),
                           grid=np.round(np.arange(0.0, 0.951, 0.025), 3))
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
        fig = _draw(view, sweep)
        plt.show()
        plt.close(fig)
    return view


def _draw(v: DesignView, sweep):
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(2, 2, figsize=(10, 6.4))
    (ay, au), (az, ao) = axs
    ay.step(v.t, v.y, where="post", label="reference step")
    ay.step(v.t, v.y_dist, where="post", ls="--", label="output-disturbance step")
    ay.set_ylabel("torque (output)")
    au.step(v.t, v.u, where="post", label="reference step")
    au.step(v.t, v.u_dist, where="post", ls="--", label="output-disturbance step")
    au.set_ylabel("control signal u")
    for ax in (ay, au):
        ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    th = np.linspace(0, 2 * np.pi, 200)
    az.plot(np.cos(th), np.sin(th), "k-", lw=0.8)
    rr = v.r_roots
    inside = np.abs(rr) < 1.0 + 1e-9
    az.plot(rr[inside].real, rr[inside].imag, "x", color="C0", ms=8, mew=2, label="roots of R")
    if np.any(~inside):
        az.plot(rr[~inside].real, rr[~inside].imag, "x", color="C3", ms=8, mew=2,
                label="roots of R outside")
    lim = max(1.3, float(np.max(np.abs(rr))) * 1.1) if rr.size else 1.3
    az.set_xlim(-lim, lim)
    az.set_ylim(-lim, lim)
    az.set_aspect("equal", adjustable="box")
    az.grid(True, alpha=0.3)
    az.legend(fontsize="small", loc="lower left")
    az.set_title("z-plane", fontsize=9)
    ao.semilogy(sweep.a_o, np.maximum(sweep.max_r1_root, 1e-3), color="C0",
                label="max |root of R1|")
    ao.axhline(1.0, color="k", ls="--", lw=0.8)
    ao.axvline(v.a_o, color="C1", lw=1.5, label=f"chosen a_o = {v.a_o:.2f}")
    if np.isfinite(v.search_a_o):
        ao.axvline(v.search_a_o, color="C2", ls=":", lw=2,
                   label=f"modified search: a_o = {v.search_a_o:.2f}")
    ao.set_xlabel("observer zero a_o")
    ao.set_ylabel("max |root of R1|")
    ao2 = ao.twinx()
    ao2.plot(sweep.a_o, sweep.modulus_margin, color="C4", alpha=0.7)
    ao2.set_ylabel("modulus margin (purple)")
    ao2.set_ylim(bottom=0)
    ao.legend(fontsize="small", loc="upper right")
    state = "implementable" if v.implementable else "NOT implementable (unstable R)"
    fig.suptitle(f"{v.plant}, τ = {v.tau:.2f} s, a_o = {v.a_o:.2f}: modulus margin "
                 f"{v.modulus_margin:.3f}, {state}", fontsize=10)
    fig.tight_layout()
    return fig


def design_widget(plant: str = "Eq 6.10 (3rd order)", tau: float = 0.30, a_o: float = 0.0,
                  integrator: bool = True, cancel_zeros: bool = False):
    """``ipywidgets.interactive`` around :func:`explore_design`.

    Children (in order): plant dropdown, ``tau`` slider (0.10-1.00 s), ``a_o`` slider
    (0.00-0.95), ``integrator`` and ``cancel_zeros`` check boxes, then the output area.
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
        draw=W.fixed(True),
        n_step=W.fixed(26),
    )
    return W.interactive(explore_design, **controls)
