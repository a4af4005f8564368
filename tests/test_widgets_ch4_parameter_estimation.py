"""Chapter 4 noise widget and figure helpers: set the controls, check the outputs change as they should."""
import matplotlib

matplotlib.use("Agg")
import ipywidgets  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from tuken.plots import ch4_parameter_estimation as figs  # noqa: E402
from tuken.widgets.ch4_parameter_estimation import NoiseView, explore_noise, noise_widget  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def widget():
    return noise_widget(nsr_percent=0.0, n_samples=500, n_seeds=2)


def controls(w):
    return {c.description: c for c in w.children if hasattr(c, "value") and c.description}


def test_widget_has_three_controls_and_a_result(widget):
    assert isinstance(widget, ipywidgets.interactive)
    assert set(controls(widget)) == {"NSR [%]", "record length N", "seeds"}
    assert isinstance(widget.result, NoiseView)
    assert not widget.auto_display


def test_noise_free_all_methods_recover_eq_4_20(widget):
    v = widget.result
    assert v.nsr_percent == 0.0
    for m in ("pmf", "srivc", "els"):
        assert v.mean[m][0] == pytest.approx(1.9404, abs=2e-3), m
        assert v.mean[m][2] == pytest.approx(0.6861e-3, rel=2e-3), m
        np.testing.assert_allclose(v.step[m], v.step_true, atol=2e-3)


def test_noise_collapses_els_and_longer_records_bias_pmf(widget):
    c = controls(widget)
    c["NSR [%]"].value = 30.0
    v500 = widget.result
    assert v500.nsr_percent == 30.0 and len(v500.seeds) == 2
    assert v500.mean["els"][0] < 0.7                       # ELS a1 far from 1.94
    c["record length N"].value = 2000
    v2000 = widget.result
    assert v2000.n_samples == 2000
    assert v2000.mean["pmf"][2] < 0.6 * v500.mean["pmf"][2]  # PMF b1 bias grows with N
    assert abs(v2000.mean["srivc"][2] / 0.6861e-3 - 1) < 0.2  # SRIVC stays near the truth
    c["seeds"].value = 3
    assert len(widget.result.seeds) == 3


def test_bad_input_is_rejected():
    with pytest.raises(ValueError, match="nsr_percent"):
        explore_noise(-5, draw=False)
    with pytest.raises(ValueError, match="n_samples"):
        explore_noise(10, n_samples=10, draw=False)


def test_table_4_1_identities_hold_to_round_off():
    err = figs.table_identities(n_samples=200)
    assert len(err) == 15
    assert max(err.values()) < 1e-9


def test_schematics_draw():
    for fig in (figs.poisson_chain(), figs.noise_diagram("4.2"), figs.noise_diagram("4.3"), figs.noise_diagram("4.5"),
                figs.miso_diagram("4.6"), figs.miso_diagram("4.7"), figs.model_structures()):
        assert fig.axes and fig.axes[0].texts
    with pytest.raises(ValueError):
        figs.noise_diagram("4.9")
    with pytest.raises(ValueError):
        figs.poisson_chain(0)


def test_fig_4_4_and_family():
    fig = figs.pmf_signals(n_samples=200)
    assert len(fig.axes) == 4
    fam = figs.noise_family(nsr_levels=(0, 30), lengths=(300,), seeds=(0,), methods=("pmf", "srivc"))
    mu0 = fam.curves[("pmf", 300)][0]
    assert mu0[0] == pytest.approx(0.6861e-3, rel=2e-3) and mu0[1] < mu0[0]
    assert figs.plot_family(fam, 0.6861e-3).axes


def test_the_widget_figure_shows_the_latest_result(widget):
    c = controls(widget)
    c["NSR [%]"].value = 20.0
    v = widget.result
    fig = widget.figure
    for m in ("pmf", "els", "srivc"):
        np.testing.assert_allclose(fig.steps[m].get_ydata(), v.step[m])
        np.testing.assert_allclose(fig.points[m].get_ydata(), 1e3 * v.estimates[m][:, 2])
    assert fig.title.get_text().startswith(f"NSR 20 %, N = {v.n_samples}:")
    lo, hi = fig.a1.get_ylim()
    b1 = np.concatenate([1e3 * v.estimates[m][:, 2] for m in v.estimates])
    assert lo < b1[b1 > 0].min() and b1.max() < hi          # every estimate inside the b1 panel
    assert fig.png()[:8] == b"\x89PNG\r\n\x1a\n"


def _pixels(data: bytes):
    import io

    from PIL import Image
    return np.asarray(Image.open(io.BytesIO(data)), float)


def test_figure_updated_in_place_matches_a_full_redraw():
    """The fast path (data, legends and title drawn over the kept image of the axes; the b1 panel
    redrawn when its limits change) draws the image that drawing the figure from scratch does."""
    from tuken.widgets.ch4_parameter_estimation import NoiseFigure
    fast = NoiseFigure()
    views = [explore_noise(nsr, 500, n, draw=False) for nsr, n in ((30.0, 3), (35.0, 3), (35.0, 4), (40.0, 4))]
    for v in views:
        fast.update(v)
        img = fast.png()
    assert not fast.full
    fresh = NoiseFigure()
    fresh.update(views[-1])
    fresh.a1.set_ylim(*fast.a1.get_ylim())         # the limits the fast figure kept
    fresh.png()
    a, b = _pixels(img), _pixels(fresh.png())
    assert a.shape == b.shape
    assert np.mean(np.abs(a - b) > 40) < 2e-3       # antialiasing of redrawn edges only
    blank = _pixels(NoiseFigure().png())             # the figure before any data
    assert np.mean(np.abs(a - blank) > 40) > 1e-2


def test_settings_seen_before_are_not_identified_again(widget, monkeypatch, capsys):
    import tuken.widgets.ch4_parameter_estimation as mod
    calls = []
    real = mod.table_4_2_experiment
    monkeypatch.setattr(mod, "table_4_2_experiment", lambda *a, **k: calls.append(a) or real(*a, **k))
    c = controls(widget)
    c["seeds"].value = 2
    c["NSR [%]"].value = 45.0                     # a new setting: both seeds run, and say so
    first = widget.result
    assert sorted(a[2] for a in calls) == [0, 1]
    assert "identifying seeds 0, 1 (2 new; NSR 45 %, N = " in capsys.readouterr().out
    c["NSR [%]"].value = 50.0
    capsys.readouterr()
    c["NSR [%]"].value = 45.0                     # back: nothing runs, nothing to say
    assert len(calls) == 4
    assert "identifying" not in capsys.readouterr().out
    np.testing.assert_array_equal(widget.result.estimates["els"], first.estimates["els"])
    c["seeds"].value = 3                          # one more seed: only that one runs
    assert [a[2] for a in calls[4:]] == [2]
