"""Chapter 6 widget: strategy and seed for a shortened cycle run (tuken.widgets.ch6_2_adaptive_comparison)."""
import matplotlib

matplotlib.use("Agg")
import ipywidgets
import numpy as np
import pytest

from tuken.widgets.ch6_2_adaptive_comparison import CycleView, cycle_widget, run_short_cycle


@pytest.fixture(scope="module")
def widget():
    return cycle_widget(duration_s=120)


def controls(w):
    return {c.description: c for c in w.children if hasattr(c, "value") and c.description}


def test_widget_has_four_controls_and_a_result(widget):
    assert isinstance(widget, ipywidgets.interactive)
    assert set(controls(widget)) == {"strategy", "seed", "cycle length [s]", "prefilter rad/s"}
    v = widget.result
    assert isinstance(v, CycleView) and v.strategy == "one-shot" and v.duration_s == 120
    assert v.time_s.size == v.torque_ftlb.size == v.ref_torque_ftlb.size == 120
    assert v.completed and 0.8 < v.items["torque_m"] < 1.0


def test_strategy_and_seed_sliders_rerun_the_cycle(widget):
    c = controls(widget)
    c["strategy"].value = "adaptive"
    a0 = widget.result
    assert a0.strategy == "adaptive" and a0.n_fallbacks > 0
    c["seed"].value = 3
    a3 = widget.result
    assert a3.seed == 3
    assert not np.allclose(a0.torque_ftlb, a3.torque_ftlb, equal_nan=True)   # other noise, other run
    c["strategy"].value = "fixed"
    assert widget.result.strategy == "fixed" and widget.result.n_fallbacks == 0


def test_prefilter_toggle_reruns_on_the_other_cell(widget):
    c = controls(widget)
    c["strategy"].value = "one-shot"
    c["seed"].value = 0
    base = widget.result
    c["prefilter rad/s"].value = 6.5
    wide = widget.result
    assert wide.prefilter_rad_s == 6.5 and base.prefilter_rad_s == 1.45
    assert not np.allclose(wide.torque_ftlb, base.torque_ftlb, equal_nan=True)
    # the widget runs the listing's configuration and says so
    assert "estimator pmf-1991" in wide.configuration and "tau 0.30 s" in wide.configuration
    c["prefilter rad/s"].value = 1.45


def test_deterministic_and_bad_input():
    a = run_short_cycle("gain-scheduling", 1, 120, draw=False, config="robust")
    b = run_short_cycle("gain-scheduling", 1, 120, draw=False, config="robust")
    np.testing.assert_array_equal(a.torque_ftlb, b.torque_ftlb)
    for bad in (dict(strategy="pid"), dict(seed=-1), dict(duration_s=50), dict(prefilter=3.0)):
        with pytest.raises(ValueError):
            run_short_cycle(draw=False, **bad)


def test_a_run_that_stops_early_says_why_in_the_figure():
    import matplotlib.pyplot as plt

    from tuken.widgets.ch6_2_adaptive_comparison import ITEMS, _draw
    t = np.arange(0.0, 120.0)
    torque = np.where(t < 80, 50.0, np.nan)
    reason = "run stopped at 80.0 s of the 120-s cycle: cell safety stop: implausible torque"
    v = CycleView("adaptive", 0, 120, 6.5, t, np.full_like(t, 50.0), torque, np.full_like(t, 1200.0),
                  np.full_like(t, 1200.0), {k: float("nan") for k in ITEMS}, (reason,), 0, False, reason)
    fig = _draw(v)
    texts = " ".join(x.get_text() for ax in fig.axes for x in ax.texts) + fig.axes[0].get_title()
    assert "Why: " in texts and "implausible torque" in texts
    assert "stopped early at 79 s" in fig.axes[0].get_title()
    assert "nan" not in fig.axes[0].get_title()
    plt.close(fig)


def test_the_widget_figure_says_why_a_run_stopped():
    from tuken.widgets.ch6_2_adaptive_comparison import ITEMS, CycleFigure
    t = np.arange(0.0, 120.0)
    torque = np.where(t < 80, 50.0, np.nan)
    reason = "run stopped at 80.0 s of the 120-s cycle: cell safety stop: implausible torque"
    stopped = CycleView("adaptive", 0, 120, 6.5, t, np.full_like(t, 50.0), torque, np.full_like(t, 1200.0),
                        np.full_like(t, 1200.0), {k: float("nan") for k in ITEMS}, (reason,), 0, False, reason)
    fig = CycleFigure()
    fig.update(stopped)
    assert fig.why.get_visible() and "Why: " in fig.why.get_text() and "implausible torque" in fig.why.get_text()
    assert all(line.get_visible() and line.get_xdata()[0] == 79.0 for line in fig.stops)
    assert "stopped early at 79 s" in fig.title.get_text() and "nan" not in fig.title.get_text()
    done = CycleView("adaptive", 0, 120, 1.45, t, np.full_like(t, 50.0), np.full_like(t, 49.0),
                     np.full_like(t, 1200.0), np.full_like(t, 1190.0), {k: 0.5 for k in ITEMS}, (), 0, True, "")
    fig.update(done)                               # the same figure, a run that completed
    assert not fig.why.get_visible() and not any(line.get_visible() for line in fig.stops)
    assert "torque: SE 0.50 ft-lb" in fig.title.get_text()
    np.testing.assert_array_equal(fig.meas_t.get_ydata(), done.torque_ftlb)
    assert fig.png()[:4] == b"\x89PNG"


def test_widget_runs_each_setting_once(widget, monkeypatch, capsys):
    import tuken.widgets.ch6_2_adaptive_comparison as mod
    calls = []
    real = mod.run_short_cycle
    monkeypatch.setattr(mod, "run_short_cycle", lambda *a, **k: calls.append(a) or real(*a, **k))
    c = controls(widget)
    c["strategy"].value = "one-shot"
    c["prefilter rad/s"].value = 1.45
    c["seed"].value = 5                            # new: runs, and says so first
    assert len(calls) == 1 and "running the first 120 s" in capsys.readouterr().out
    five = widget.result
    c["seed"].value = 0
    c["seed"].value = 5                            # seen: no run, no message
    assert len(calls) <= 2 and "running" not in capsys.readouterr().out
    assert widget.result is five
    np.testing.assert_array_equal(widget.figure.meas_t.get_ydata(), five.torque_ftlb)
