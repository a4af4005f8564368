"""Every silent-wrong result and bad message of the fault-injection run is now a one-line error
naming the argument, file or line (or a documented clamp)."""
import math

import numpy as np
import pytest

from tuken.cycle import positive_work_bhp_hr
from tuken.schedule import CycleFileError, load_schedule
from tuken.statistics import regression

HEAD = "time_s,speed_pct,torque_pct,motoring\n"


def _csv(tmp_path, rows, head=HEAD, sep=","):
    p = tmp_path / "s.csv"
    p.write_text(head.replace(",", sep) + "".join(sep.join(r) + "\n" for r in rows))
    return p


def test_schedule_motoring_row_with_positive_torque_is_refused(tmp_path):
    p = _csv(tmp_path, [("0", "0", "0", "0"), ("1", "50", "50", "1"), ("2", "0", "0", "0")])
    with pytest.raises(CycleFileError, match=r"line 3: torque_pct 50 % on a motoring row"):
        load_schedule(p, expected_records=None)


@pytest.mark.parametrize("text", ["5_0", "0x10", "1e", "--1"])
def test_schedule_numbers_are_parsed_strictly(tmp_path, text):
    p = _csv(tmp_path, [("0", "0", "0", "0"), ("1", text, "10", "0")])
    with pytest.raises(CycleFileError, match=rf"line 3: speed_pct is not a number: '{text}'"):
        load_schedule(p, expected_records=None)


def test_schedule_time_message_shows_the_value_read(tmp_path):
    p = _csv(tmp_path, [("0", "0", "0", "0"), ("300.0000000000001", "0", "0", "0")])
    with pytest.raises(CycleFileError, match=r"found 300.0000000000001"):
        load_schedule(p, expected_records=None)


def test_tab_separated_schedule_with_motoring_rows(tmp_path):
    p = _csv(tmp_path, [("0", "0", "0", "0"), ("1", "40", "", "1"), ("2", "10", "20", "0")], sep="\t")
    s = load_schedule(p, expected_records=None)
    assert list(s.motoring) == [False, True, False] and math.isnan(s.torque_pct[1])


def test_work_on_reversed_time_is_refused():
    t = np.arange(10.0)
    with pytest.raises(ValueError, match="time_s must increase"):
        positive_work_bhp_hr(t[::-1], np.full(10, 1500.0), np.full(10, 100.0))


def test_regression_that_overflows_is_refused():
    x = np.linspace(1.0, 2.0, 50) * 1e200
    with pytest.raises(ValueError, match="overflows in double precision"):
        regression(x, 1.01 * x)


def test_rst_controller_refuses_a_nonfinite_reference_u0_and_deadband():
    from tuken.design.controller import RSTController
    kw = dict(R=[1.0, -1.0], S=[0.5], T=[0.5])
    c = RSTController(**kw)
    with pytest.raises(ValueError, match="reference r must be finite, got inf"):
        c.step(math.inf, 1.0)
    with pytest.raises(ValueError, match="u0 .* must be finite"):
        RSTController(**kw, u0=math.nan)
    with pytest.raises(ValueError, match="deadband=nan"):
        RSTController(**kw, deadband=math.nan)


def test_identify_step_refuses_a_record_beyond_floating_point_range():
    from tuken.ident import NoInformationError, identify_step
    y = np.r_[np.zeros(250), np.ones(250)] * 1e300
    with pytest.raises(NoInformationError, match="beyond the estimator's floating-point range"):
        identify_step(y, 100.0)


@pytest.mark.parametrize("argv, match", [
    (["run", "--seed", "-1"], "--seed must be a non-negative integer"),
    (["campaign", "--seed", "-1"], "--seed must be a non-negative integer"),
    (["cycle", "--motoring", "epa"], "--motoring epa needs --motoring-torques"),
    (["cycle", "--motoring-torques=-20,x", "--motoring", "epa"], "--motoring-torques '-20,x'"),
])
def test_cli_messages_name_the_argument(argv, match, capsys):
    from tuken.__main__ import main
    assert main(argv) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and match in err


def test_cycle_epa_motoring_runs_with_the_torques(capsys):
    from tuken.__main__ import main
    assert main(["cycle", "--motoring", "epa", "--motoring-torques=-20,-45", "--json"]) == 0


def test_sighup_is_a_safe_stop_with_its_reason():
    # before: a closed terminal (SIGHUP) killed the run and left the record "killed" with no reason
    import os
    import signal
    import time

    from tuken.hardware.safety import RunInterrupted, stop_on_signals
    with pytest.raises(RunInterrupted, match="SIGHUP"):
        with stop_on_signals():
            os.kill(os.getpid(), signal.SIGHUP)
            time.sleep(5)


def test_campaign_with_no_completed_run_says_there_is_nothing_to_average():
    from tuken.cycle import denormalize
    from tuken.run import Campaign, failed_run
    seg = denormalize().segment(0, 40)
    c = Campaign("fixed", (0, 1), (failed_run("fixed", 0, seg, RuntimeError("x")),
                                   failed_run("fixed", 1, seg, RuntimeError("y"))), 0.0, 1)
    text = c.table()
    assert "nothing to average" in text and "nan" not in text.lower()
