"""Chapter 5 design widget: set the controls, check that the results change as they should."""
import matplotlib

matplotlib.use("Agg")
import ipywidgets  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from tuken.plots import ch5_controller_design as figs  # noqa: E402
from tuken.widgets.ch5_controller_design import PLANTS, DesignView, design_widget, explore_design  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def widget():
    return design_widget()


def controls(w):
    return {c.description: c for c in w.children if hasattr(c, "value") and c.description}


def test_widget_is_interactive_with_the_five_controls(widget):
    assert isinstance(widget, ipywidgets.interactive)
    c = controls(widget)
    assert set(c) == {"plant", "τ [s]", "observer a_o", "integrator", "cancel zeros"}
    assert isinstance(widget.result, DesignView)
    assert not widget.auto_display  # the result is not displayed below the figure


def test_observer_at_origin_gives_unstable_R_and_search_choice_is_marked(widget):
    c = controls(widget)
    c["plant"].value = "Eq 6.10 (3rd order)"
    c["τ [s]"].value = 0.30
    c["observer a_o"].value = 0.0
    v0 = widget.result
    assert not v0.implementable
    assert v0.max_r1_root > 10                     # root near -20 (Eq 6.12's story)
    assert v0.search_a_o == pytest.approx(0.46)
    c["observer a_o"].value = 0.46
    v1 = widget.result
    assert v1.implementable and v1.max_r1_root < 1.0
    assert v1.modulus_margin > 5 * v0.modulus_margin
    # the observer cancels in the reference response (finding F11) but not in the disturbance one
    np.testing.assert_allclose(v1.y, v0.y, atol=1e-8)
    np.testing.assert_allclose(v1.u, v0.u, atol=1e-6)
    assert np.max(np.abs(v0.u_dist)) > 10 * np.max(np.abs(v1.u_dist))


def test_tau_slider_slows_the_loop_and_lowers_the_first_control_sample(widget):
    c = controls(widget)
    c["plant"].value = "Eq 6.1 (2nd order)"
    c["observer a_o"].value = 0.5
    c["τ [s]"].value = 0.2
    fast = widget.result
    c["τ [s]"].value = 0.8
    slow = widget.result
    assert slow.tau == pytest.approx(0.8) and fast.tau == pytest.approx(0.2)
    k = 5  # after 1 s the fast loop is much closer to 1
    assert fast.y[k] > slow.y[k] + 0.2
    assert fast.u[0] > 3 * slow.u[0]
    for v in (fast, slow):
        a = np.exp(-0.2 / v.tau)
        b = np.array(PLANTS["Eq 6.1 (2nd order)"][0])
        assert v.u[0] == pytest.approx((1 - a) ** 2 / b.sum(), rel=1e-9)


def test_integrator_checkbox_removes_the_root_at_one(widget):
    c = controls(widget)
    c["plant"].value = "Eq 6.1 (2nd order)"
    c["τ [s]"].value = 0.3
    c["integrator"].value = True
    with_i = widget.result
    assert np.min(np.abs(with_i.r_roots - 1.0)) < 1e-9
    assert abs(with_i.y_dist[-1]) < 1e-3            # integrator removes a step disturbance
    c["integrator"].value = False
    without = widget.result
    assert without.integrator is False
    assert np.min(np.abs(without.r_roots - 1.0)) > 1e-3
    assert abs(without.y_dist[-1]) > 0.05           # steady-state error without integrator
    c["integrator"].value = True


def test_cancel_checkbox_puts_the_plant_zero_into_R(widget):
    c = controls(widget)
    c["plant"].value = "Eq 6.1 (2nd order)"
    c["cancel zeros"].value = True
    v = widget.result
    zero = -0.064 / 0.081
    assert np.min(np.abs(v.r_roots - zero)) < 1e-9
    assert np.sum(np.diff(np.sign(np.diff(v.u))) != 0) > 8      # ringing control signal
    c["cancel zeros"].value = False
    v2 = widget.result
    assert np.min(np.abs(v2.r_roots - zero)) > 0.5
    assert np.max(np.abs(v2.u)) < np.max(np.abs(v.u))


def test_callback_shows_a_figure(monkeypatch):
    shown = []
    monkeypatch.setattr(plt, "show", lambda *a, **k: shown.append(plt.gcf()))
    v = explore_design("safe plant (ENGINE)", tau=0.25, a_o=float(np.exp(-0.8)))
    assert len(shown) == 1 and len(shown[0].axes) >= 4
    assert v.implementable
    np.testing.assert_allclose(v.R, [1, -0.822, -0.178], atol=5e-4)   # Eq 5.23 (a_o = a)
    assert explore_design(draw=False, a_o=0.3).a_o == pytest.approx(0.3)


@pytest.mark.parametrize("kw", [dict(plant="Eq 9.9"), dict(tau=0.0), dict(a_o=1.0)])
def test_bad_input_is_refused(kw):
    with pytest.raises(ValueError):
        explore_design(draw=False, **kw)
    with pytest.raises(ValueError):
        design_widget(**kw)


def test_figures_build():
    for f in ("5.2", "5.4", "5.5"):
        assert figs.block_diagram(f).axes
    with pytest.raises(ValueError):
        figs.block_diagram("5.3")
    assert figs.software_organization().axes
    b, a = PLANTS["Eq 6.10 (3rd order)"]
    sw = figs.observer_sweep(b, a, grid=[0.0, 0.46, 0.8])
    assert sw.max_r1_root[0] > 10 > 1 > sw.max_r1_root[1]
    assert sw.search_a_o == pytest.approx(0.46)
    assert len(figs.structure_family(*PLANTS["Eq 6.1 (2nd order)"]).axes) == 4


def test_figure_updated_in_place_matches_a_full_redraw():
    """The widget's fast path (blitting only what a move of a_o changes) draws the same image
    as drawing the figure from scratch."""
    import io

    from PIL import Image

    from tuken.widgets.ch5_controller_design import DesignFigure, _sweep
    fast = DesignFigure()
    for a_o in (0.70, 0.71, 0.72):             # the last move needs no new axis limits
        v = explore_design(draw=False, a_o=a_o)
        fast.update(v, _sweep(v.plant, v.tau, v.integrator, v.cancel_zeros))
        img_fast = fast.png()
    assert fast.full is False
    fresh = DesignFigure()
    for a_o in (0.70, 0.71):                    # the same axis limits as the fast figure
        fresh.update(explore_design(draw=False, a_o=a_o), _sweep(v.plant, v.tau, v.integrator, v.cancel_zeros))
        fresh.png()
    fresh.update(v, _sweep(v.plant, v.tau, v.integrator, v.cancel_zeros))
    fresh.full = True
    a = np.asarray(Image.open(io.BytesIO(img_fast)), float)
    b = np.asarray(Image.open(io.BytesIO(fresh.png())), float)
    assert a.shape == b.shape
    assert np.mean(np.abs(a - b) > 40) < 2e-3   # antialiasing of redrawn edges only


def test_panels_redrawn_after_a_limit_change_match_a_full_redraw():
    """A tau move that changes the limits of some panels redraws only those panels; the
    image is the one a full redraw gives."""
    import io

    from PIL import Image

    from tuken.widgets.ch5_controller_design import DesignFigure, _sweep
    fast = DesignFigure()
    for tau in (0.30, 0.60):
        v = explore_design(draw=False, tau=tau, a_o=0.0)
        fast.update(v, _sweep(v.plant, v.tau, v.integrator, v.cancel_zeros))
        img_fast = fast.png()
    assert fast.full is False and fast.stale and len(fast.stale) < 4   # some panels, not all
    fresh = DesignFigure()
    for tau in (0.30, 0.60):
        v = explore_design(draw=False, tau=tau, a_o=0.0)
        fresh.update(v, _sweep(v.plant, v.tau, v.integrator, v.cancel_zeros))
    fresh.full = True
    a = np.asarray(Image.open(io.BytesIO(img_fast)), float)
    b = np.asarray(Image.open(io.BytesIO(fresh.png())), float)
    assert a.shape == b.shape
    assert np.mean(np.abs(a - b) > 40) < 2e-3


def test_busy_indicator_shows_while_the_callback_runs():
    """The line above the figure says "updating" during the callback and, after it, how long the
    update took in the kernel (also kept in ``busy.seconds``)."""
    from tuken.widgets import _common
    from tuken.widgets.ch5_controller_design import design_widget

    w = design_widget()
    seen = []
    w.busy.widget.observe(lambda ch: seen.append(ch["new"]), "value")
    slider = {c.description: c for c in w.children if hasattr(c, "value") and c.description}["observer a_o"]
    slider.value = 0.2
    assert seen and seen[0] == _common.BUSY_HTML and seen[-1] != _common.BUSY_HTML
    dt = w.busy.seconds[-1]
    assert len(w.busy.seconds) == 2 and 0 < dt < 60          # the first update, then this one
    assert w.busy.widget.value == _common.done_html(dt, 2) and f"updated in {dt:.2f} s" in w.busy.widget.value
    assert w.children[-1] is w.out
