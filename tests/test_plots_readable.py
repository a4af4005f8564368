"""Figure text is legible in the book: at least 9 px at 1280 px, legends at least 6 px at 420 px."""
import matplotlib.pyplot as plt
import pytest

from tuken import plots
from tuken.plots import ch3_system_modelling, ch4_parameter_estimation, ch5_controller_design


def _shown_px(fig, text, column_px):
    return text.get_fontsize() * fig.dpi / 72 * plots._shown_scale(fig, column_px)


def test_small_text_is_enlarged_to_the_rule():
    fig, ax = plt.subplots(figsize=(12, 3), dpi=100)
    ax.plot([0, 1], [0, 1], label="a line")
    t = ax.set_title("tiny", fontsize=5)
    leg = ax.legend(fontsize=5)
    big = ax.text(0.5, 0.5, "big", fontsize=20)
    plots.readable(fig)
    assert _shown_px(fig, t, plots.COLUMN_PX) >= plots.MIN_TEXT_PX
    assert _shown_px(fig, leg.get_texts()[0], plots.PHONE_COLUMN_PX) >= plots.MIN_LEGEND_PX
    assert big.get_fontsize() == 20                       # large text is left alone
    for tick in ax.get_xticklabels():
        if tick.get_text():
            assert _shown_px(fig, tick, plots.COLUMN_PX) >= plots.MIN_TEXT_PX


def test_a_narrow_figure_is_not_scaled():
    fig, ax = plt.subplots(figsize=(5, 3), dpi=100)
    t = ax.set_title("x", fontsize=8)      # 11 px shown at its own size
    plots.readable(fig)
    assert t.get_fontsize() == 8


@pytest.mark.parametrize("module", [ch3_system_modelling, ch4_parameter_estimation, ch5_controller_design])
def test_chapter_figures_go_through_readable(module):
    wrapped = [name for name, f in vars(module).items()
               if callable(f) and not name.startswith("_") and getattr(f, "__wrapped__", None)]
    assert wrapped, module.__name__


def test_a_chapter_figure_meets_the_rule():
    fig = ch5_controller_design.block_diagram("5.2")
    for t in fig.findobj(plt.Text):
        if t.get_visible() and t.get_text().strip():
            assert _shown_px(fig, t, plots.COLUMN_PX) >= plots.MIN_TEXT_PX - 1e-6, t.get_text()
