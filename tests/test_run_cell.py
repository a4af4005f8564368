"""The strategies and the run loop on the REAL simulated test cell (tuken.hardware.SimulatedTestCell).

Shortened cycles (the first 90 s of the schedule) keep these fast; one test re-runs a
full cycle of the cached one-shot campaign so the book's results cache cannot go stale.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tuken.cycle import denormalize
from tuken.hardware import SimulatedTestCell
from tuken.run import REGRESSION_ITEMS, load_campaign_results, run_cycle
from tuken.strategies import OneShot, RSTLaw

SHORT_S = 90


@pytest.fixture(scope="module")
def short():
    return denormalize().segment(0, SHORT_S)


@pytest.mark.parametrize("strategy,seed", [("one-shot", 7), ("one-shot-cancel", 1), ("gain-scheduling", 2),
                                           ("adaptive", 0), ("fixed", 3)])
def test_each_strategy_on_the_simulated_cell(short, strategy, seed):
    # the robust configuration: the listing's (the default) stops within seconds on this cell (finding S11)
    opts = None if strategy == "adaptive" else {"config": "robust"}
    run = run_cycle(strategy, cycle=short, seed=seed, progress=False, strategy_options=opts)
    assert run.completed, run.stop_text
    assert run.n_measured == len(short)
    # the control loop keeps its rate on the cell's 20 ms grid (absolute schedule)
    P = run.strategy_info["periods_per_second"]
    t = run.control["t"]
    assert len(t) == P * (len(short) + 1)
    assert abs((t[-1] - t[0]) - (len(t) - 1) / P) < 0.021
    # the engine torque follows its reference
    assert run.item("torque", "se") < 0.4 * float(np.std(short.torque_ftlb))
    for q, s in REGRESSION_ITEMS:
        assert math.isfinite(run.item(q, s))
    assert run.item("torque", "r2") > 0.8
    assert abs(run.item("speed", "m") - 1.0) < 0.05


class _PositiveFeedback(OneShot):
    """A deliberately wrong design: the one-shot law with the feedback sign reversed."""

    def begin(self, torque0, speed0):
        super().begin(torque0, speed0)
        d = self.design
        self.law.set_coefficients(d.R, -np.asarray(d.S), -np.asarray(d.T))


def test_unstable_run_ends_safely_and_reports_the_stop(short):
    cell = SimulatedTestCell(seed=0)
    run = run_cycle(_PositiveFeedback(), cell=cell, cycle=short, seed=0, progress=False)
    assert not run.completed and not run.valid and run.verdict == "INVALID"
    assert 0 < run.stopped_at_s < SHORT_S
    assert run.reasons == [run.stop_text]
    assert run.stop_text.startswith(f"run stopped at {run.stopped_at_s:.1f} s of the {len(short)}-s cycle: ")
    assert run.abort_reason and run.abort_reason in run.stop_text
    text = run.to_text()
    assert "run stopped at" in text and "NaN" not in text
    # the records measured before the stop are kept, the rest are NaN
    k = run.n_measured
    assert k >= int(run.stopped_at_s) - 2 and k < len(short)
    assert np.isfinite(run.speed_rpm[:k - 1]).all() and np.isnan(run.speed_rpm[k + 1:]).all()
    # the cell ended in the safe state: rack closed, dynamometer reference 0
    assert cell.plant.actuator.volts > 4.3
    assert cell.speed_reference_rpm == 0.0
    d = run.as_dict()
    assert d["stopped_at_s"] == pytest.approx(run.stopped_at_s) and d["reasons"] == [run.stop_text]


def test_fixed_controller_with_the_65_prefilter(short):
    """Section 6.6 path: the 1.45 rad/s design on the 6.5 rad/s cell gives a result either way,
    never an exception; the report matches the completion state."""
    run = run_cycle("fixed", cycle=short, seed=0, progress=False, cell_options={"prefilter": 6.5})
    assert run.cell_info["prefilter_rad_s"] == 6.5
    assert run.strategy_info["design_model"] == "engine"
    if not run.completed:
        assert run.reasons == [run.stop_text]


def test_rstlaw_starts_at_equilibrium_and_incremental_form_is_the_same_law():
    rng = np.random.default_rng(3)
    R, S, T = [1.0, -1.2, 0.2], [2.0, -1.5, 0.3], [1.5, -0.8, 0.1]
    b, a, fn, fd = [0.1, 0.05], [1.0, -1.3, 0.45], [0.5, -0.3], [1.0, -0.5]
    # the past predicted torque is the idle torque (Y(1..5) = AVE): at y = AVE = 45, r = 0 the
    # first move is -S(1)*AVE (toward the reference), not the -S0*AVE kick of a zero history
    law = RSTLaw(R, S, T, b, a, 2, fn, fd, offset=45.0)
    u, *_ = law.step(0.0, 45.0, 0.0)
    assert u == pytest.approx(-sum(S) * 45.0, abs=1e-9)
    l1 = RSTLaw(R, S, T, b, a, 2, fn, fd, offset=3.0)
    l2 = RSTLaw(R, S, T, b, a, 2, fn, fd, offset=3.0, incremental=True)
    for _ in range(200):
        r, y, de = rng.normal(), rng.normal(), 10 * rng.normal()
        assert l1.step(r, y, de, (-5, 5)) == pytest.approx(l2.step(r, y, de, (-5, 5)), abs=1e-9)


def test_cell_accepts_long_moves_and_limits_commands_in_flight():
    cell = SimulatedTestCell(seed=0)
    cell.startup()
    v0 = cell.read().actuator_volts
    assert cell.command_steps(300) == 300          # more than one 20 ms tick of carriage travel
    for _ in range(40):
        cell.advance(0.02)
        cell.read()                                 # no trip while the carriage moves
    assert cell.read().actuator_volts == pytest.approx(v0 - 300 / 490.2, abs=0.02)
    # closing bursts sent faster than the latency: the target never passes IMIN (4.40 V)
    total = 0
    for _ in range(6):
        total += cell.command_steps(-400)
        cell.advance(0.15)
    v_target = v0 - (300 + total) / 490.2
    assert v_target <= 4.40 + 1e-6
    cell.advance(1.0)
    assert cell.read().actuator_volts <= 4.41
    cell.shutdown()


def test_cli_run_json_on_the_cell(capsys):
    from tuken.__main__ import main
    rc = main(["run", "--strategy", "one-shot", "--seed", "1", "--duration", "40", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc in (0, 3)
    assert out["strategy"] == "one-shot" and out["seed"] == 1 and out["verdict"] in ("VALID", "INVALID")
    assert set(out["regression"]) == {f"{q}_{s}" for q, s in REGRESSION_ITEMS}
    assert all(isinstance(v, float) for v in out["regression"].values())
    assert out["work_bhp_hr"] > 0 and out["completed"] is True
    assert (rc == 0) == (out["verdict"] == "VALID")
    # the configuration the run used: the listing's estimator, tau 0.30 s, its observer rule
    conf = out["configuration"]
    assert conf["name"] == "listing" and conf["estimator"] == "pmf-1991" and conf["modified"] == []
    assert conf["tau_s"] == 0.30 and conf["observer_rule"] == "listing"


def test_results_cache_is_current():
    """Re-run seed 0 of the cached one-shot campaign (full cycle, ~1 s): identical items."""
    cached = load_campaign_results("one-shot")
    assert cached["strategy"] == "one-shot" and cached["n"] == 10 and len(cached["seeds"]) == 10
    rec = next(r for r in cached["runs"] if r["seed"] == 0)
    run = run_cycle("one-shot", seed=0, progress=False)
    # the default is the listing's configuration: tau 0.30 s and its observer rule, visible in the run
    design = run.strategy_info["design"]
    assert design["tau_s"] == 0.30 and design["observer_rule"] == "listing"
    assert rec["strategy_info"]["design"]["tau_s"] == 0.30
    assert run.valid == rec["valid"] and run.reasons == rec["reasons"]
    assert run.completed == rec["completed"] and run.reasons == rec["reasons"]
    for key, value in rec["regression"].items():
        q, s = key.split("_")
        if value is None:                  # a stopped run has no regression items
            assert not math.isfinite(run.item(q, s)), key
        else:
            assert run.item(q, s) == pytest.approx(value, rel=0, abs=1e-9), key
    with pytest.raises(FileNotFoundError, match="no cached campaign"):
        load_campaign_results("no-such-strategy")


@pytest.mark.parametrize("name,strategy,options,cell", [
    ("gain-scheduling_robust", "gain-scheduling", {"config": "robust"}, None),
    ("adaptive_serial-loss", "adaptive", {"serial_loss": True}, None),
    ("one-shot_prefilter6.5_identified", "one-shot", None, {"model": "identified", "prefilter": 6.5})])
def test_regenerated_caches_are_current(name, strategy, options, cell):
    """Seed 0 of the robust gain-scheduling (finding C10), serial-loss adaptive (Table 6.12) and
    identified-cell Section 6.6 one-shot caches."""
    cached = load_campaign_results(name)
    assert cached["strategy_options"] == (options or {})
    assert cached.get("cell_model", "physical") == (cell or {}).get("model", "physical")
    rec = next(r for r in cached["runs"] if r["seed"] == 0)
    run = run_cycle(strategy, seed=0, progress=False, strategy_options=options, cell_options=cell)
    assert run.valid == rec["valid"]
    assert run.completed == rec["completed"] and run.reasons == rec["reasons"]
    for key, value in rec["regression"].items():
        q, s = key.split("_")
        if value is None:                  # a stopped run has no regression items
            assert not math.isfinite(run.item(q, s)), key
        else:
            assert run.item(q, s) == pytest.approx(value, rel=0, abs=1e-9), key


def test_serial_loss_reaches_the_cell_and_its_record(short):
    lossy = run_cycle("adaptive", cycle=short, seed=0, progress=False, strategy_options={"serial_loss": True})
    clean = run_cycle("adaptive", cycle=short, seed=0, progress=False)
    assert lossy.cell_info["serial_small_command_loss"] == 0.5
    assert clean.cell_info["serial_small_command_loss"] == 0.0
    assert lossy.strategy_info["serial_loss"] is True and clean.strategy_info["serial_loss"] is False
    # the regulator holds changes below 5 counts: no applied step is smaller than that
    steps = np.abs(np.diff(lossy.control["u"]))
    assert np.all((steps == 0) | (steps >= 5 - 1e-9))
    assert np.any((np.abs(np.diff(clean.control["u"])) > 0) & (np.abs(np.diff(clean.control["u"])) < 5))
