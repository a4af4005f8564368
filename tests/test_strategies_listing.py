"""The listing's configuration runs what it names (Sections 5.3.2, 6.1-6.6; Appendix C).

* every path that identifies under ``config="listing"`` -- one-shot, one-shot with
  cancellation, gain scheduling, the re-identified fixed controller, ``identify_cell``, a
  campaign, the Ch 6.2 widget, ``python -m tuken run`` and ``identify`` -- calls
  ``identify_step`` with the listing's estimator ``"pmf-1991"``; ``"robust"`` with ``"pmf"``;
* ``FixedController()`` is PROGRAM ENGINE's safe controller with the listing's constants,
  given (typed in ``tuken/data``), not the computed rows of Eqs 5.23-5.25.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

import tuken.ident
from tuken.cycle import denormalize
from tuken.hardware import SimulatedTestCell
from tuken.run import campaign, run_cycle
from tuken.strategies import CONFIGS, FixedController, GainScheduling, OneShot, get_config
from tuken.strategies.oneshot import identify_cell


class _Stop(RuntimeError):
    pass


@pytest.fixture
def calls(monkeypatch):
    """Replace ``tuken.ident.identify_step`` by a recorder that stops the preparation."""
    seen = []

    def fake(y, amplitude, *args, method="pmf", **kw):
        seen.append(method)
        raise _Stop("identification recorded")

    monkeypatch.setattr(tuken.ident, "identify_step", fake)
    return seen


@pytest.fixture(scope="module")
def short():
    return denormalize().segment(0, 60)


def test_the_configurations_name_their_estimators():
    assert CONFIGS["listing"].estimator == "pmf-1991" and CONFIGS["robust"].estimator == "pmf"
    assert get_config("listing").as_dict()["estimator"] == "pmf-1991"
    assert OneShot().method == "pmf-1991" and GainScheduling().method == "pmf-1991"
    assert FixedController(model="nominal-cell").method == "pmf-1991"
    assert OneShot(config="robust").method == "pmf"
    # an explicit estimator is a modification, and says so
    conf = OneShot(method="pmf").configuration()
    assert conf["name"] == "listing" and conf["estimator"] == "pmf" and conf["modified"] == ["estimator"]
    conf = OneShot().configuration()
    assert conf["estimator"] == "pmf-1991" and conf["tau_s"] == 0.30 and conf["observer_rule"] == "listing"
    assert conf["modified"] == []
    assert "ONESHOT" in GainScheduling().configuration()["procedure"]
    assert "no gain-scheduling program is printed" in GainScheduling().configuration()["procedure"]


@pytest.mark.parametrize("strategy,options", [
    ("one-shot", None), ("one-shot-cancel", None), ("gain-scheduling", None),
    ("fixed", {"model": "nominal-cell"}), ("one-shot", {"config": "listing"})])
def test_every_listing_strategy_identifies_with_pmf_1991(calls, short, strategy, options):
    run = run_cycle(strategy, cycle=short, seed=0, progress=False, strategy_options=options)
    assert not run.completed and "identification recorded" in run.abort_reason
    assert calls and set(calls) == {"pmf-1991"}
    assert run.configuration["estimator"] == "pmf-1991"


def test_robust_identifies_with_pmf(calls, short):
    """The recorder tells the estimators apart (the test above can fail)."""
    run_cycle("one-shot", cycle=short, seed=0, progress=False, strategy_options={"config": "robust"})
    FixedController(model="nominal-cell", config="robust", design_seed=77)
    with pytest.raises(_Stop):
        identify_cell(SimulatedTestCell(seed=0), config="robust")
    assert calls and set(calls) == {"pmf"}


def test_identify_cell_campaign_widget_and_cli_use_the_listing_estimator(calls, short, capsys):
    cell = SimulatedTestCell(seed=0)
    cell.startup()
    with pytest.raises(_Stop):
        identify_cell(cell)
    camp = campaign("one-shot", n=1, workers=1, cycle=short, progress=False)
    assert not camp.runs[0].completed
    from tuken.widgets.ch6_2_adaptive_comparison import run_short_cycle
    view = run_short_cycle("gain-scheduling", 0, 120, draw=False)
    assert not view.completed and "pmf-1991" in view.configuration
    from tuken.__main__ import main
    assert main(["run", "--strategy", "one-shot", "--duration", "40", "--json"]) == 3
    doc = json.loads(capsys.readouterr().out)
    assert doc["configuration"]["estimator"] == "pmf-1991"
    assert main(["identify", "--json"]) == 1
    n = len(calls)
    assert n >= 5 and set(calls) == {"pmf-1991"}


def test_fixed_default_is_engines_safe_controller_given_not_designed(short):
    from tuken.design.safe import ENGINE_LISTING_FILE, engine_listing_controller
    doc = json.loads(ENGINE_LISTING_FILE.read_text())
    c = engine_listing_controller()
    assert c.T == (1.94, -1.744, 0.3917) and doc["T"]["coefficients"][2] == 0.3917
    assert c.R == (1.0, -0.822, -0.178) and c.S == (4.271, -5.506, 1.823)
    assert c.ff_num == (0.06464, 0.050272) and c.ff_den == (0.0879, 0.0684)
    f = FixedController()
    assert f.model == "engine" and f.deadband == 5.0
    assert (f.limits.c_low, f.limits.c_high, f.limits.trip_low, f.limits.trip_high) == (1.40, 4.00, 0.80, 4.80)
    run = run_cycle(f, cycle=short, seed=0, progress=False)
    assert run.completed, run.stop_text
    info = run.strategy_info
    assert info["design_model"] == "engine" and info["given_not_designed"] is True
    assert "Tuken et al. [1]" in info["fixed_controller"] and "ENGINE" in info["fixed_controller"]
    assert info["periods_per_second"] == 5 and info["delay_periods"] == 2 and info["speed_output_period"] == 2
    assert info["design"]["T"] == [1.94, -1.744, 0.3917]
    assert run.configuration["model"] == "engine" and run.configuration["estimator"] is None
    # ENGINE's deadband: no applied change below 5 counts
    steps = np.abs(np.diff(run.control["u"]))
    assert np.all((steps == 0) | (steps >= 5 - 1e-9))
    # the re-identified design stays available under its own name
    assert FixedController(model="nominal-cell").configuration()["model"] == "nominal-cell"
    with pytest.raises(ValueError, match="model must be one of"):
        FixedController(model="tuken1990")
    with pytest.raises(ValueError, match="deadband"):
        FixedController(model="eq4.35", deadband=5.0)


def test_the_given_constants_do_not_feed_the_eq_5_23_rows(monkeypatch):
    """Eqs 5.23-5.25 and 5.31 are computed by tuken.design.safe, never read from the listing file."""
    import tuken.design.safe as safe
    from tuken.reproduce import ch5_controller_design as ch5

    def boom():
        raise AssertionError("the scorecard read the listing's typed constants")

    monkeypatch.setattr(safe, "engine_listing_controller", boom)
    tab = ch5.safe_controller_table()
    r1 = [r for r in tab.rows if r.item == "R: coefficient of z"]
    assert r1 and abs(r1[0].computed - (-0.822)) > 1e-5      # computed (-0.82185), not the typed r1
    ch5.safe_feedforward_table()


def test_cli_fixed_json_says_which_fixed_controller(capsys):
    from tuken.__main__ import main
    rc = main(["run", "--strategy", "fixed", "--duration", "40", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc in (0, 3)
    assert doc["configuration"]["model"] == "engine"
    assert "Tuken et al. [1]" in doc["configuration"]["fixed_controller"]
    assert main(["run", "--strategy", "fixed", "--config", "robust", "--duration", "40"]) == 1
    assert "fixed-model" in capsys.readouterr().err


def test_the_listing_estimator_keeps_the_rules_of_parest_and_tmodel():
    """On a cell record, ``"pmf-1991"`` keeps IDENT/parest/tmodel1-6's rules: baseline y(1),
    delays k = 1..30 (0.02-0.60 s), SSE over samples 250+k..470, every parameter of a valid
    candidate positive (so no right-half-plane zero), first model wins ties."""
    from tuken.ident import identify_step
    with SimulatedTestCell(seed=2) as c:
        c.startup()
        rt, _ = c.step_tests(100, 100)
    res = identify_step(rt.y, 100.0, step_index=rt.step_index, h=rt.h, method="pmf-1991")
    assert res.baseline == rt.y[0]
    assert np.allclose(res.delay_grid_s, 0.02 * np.arange(1, 31))
    for cand in res.candidates:
        if not cand.valid:
            continue
        k = int(round(cand.delay_s / 0.02))
        assert 1 <= k <= 30
        assert np.all(cand.theta > 0), cand
        assert np.all(np.real(cand.zeros) < 0)
        assert cand.n_window == 470 - (250 + k) + 1         # samples 250+k .. 470 of the listing
    valid = [c for c in res.candidates if c.valid]
    assert res.best is min(valid, key=lambda c: (c.sse, c.model))
