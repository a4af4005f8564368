"""Nothing measured is lost: journals hold one run, --out is checked and locked, signals and
unexpected errors end in the safe state with the run's record on disk."""
import json
import math
import os
import signal

import pytest

from tuken.__main__ import main
from tuken.cycle import denormalize
from tuken.hardware import (
    Journal,
    RunRecord,
    SimulatedTestCell,
    check_out_dir,
    emulated_test_cell,
    journal_samples,
    read_journal,
    read_run_record,
)
from tuken.run import run_cycle

SHORT = denormalize().segment(0, 41)


def test_journal_never_takes_a_second_run(tmp_path):
    j = tmp_path / "j.jsonl"
    with Journal(j) as jr:
        jr.sample(0.0, 1200.0, 10.0, 4.0)
    with pytest.raises(FileExistsError, match="never appended"):
        Journal(j)
    # a file appended to by hand (two runs) is refused, not merged
    j2 = tmp_path / "two.jsonl"
    j2.write_text(j.read_text() + j.read_text())
    with pytest.raises(ValueError, match="line 3: a second run"):
        journal_samples(j2)
    assert journal_samples(j)["t"].size == 1


def test_out_is_checked_before_any_work(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    for out, msg in (("", "empty directory name"), (str(f), "not a directory"),
                     (str(f / "sub"), "cannot create")):
        assert main(["run", "--out", out, "--duration", "40"]) == 1
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1
    with RunRecord(tmp_path / "held") as rec:        # another run holds the directory
        with pytest.raises(ValueError, match="holds this directory|already holds a run"):
            RunRecord(tmp_path / "held")
        assert main(["run", "--out", str(tmp_path / "held"), "--duration", "40"]) == 1
        assert "--out" in capsys.readouterr().err
        rec.finish(True)
    with pytest.raises(ValueError, match="already holds a run"):
        check_out_dir(tmp_path / "held")


def test_cli_duration_range_is_checked_before_the_run(capsys):
    for d in ("15", "nan", "5000", "-1"):
        assert main(["run", "--duration", d]) == 1
        err = capsys.readouterr().err
        assert "--duration must be" in err and err.count("\n") == 1
    for flag, v in (("--prefilter", "1e6"), ("--prefilter", "0"), ("--speedup", "-2")):
        assert main(["run", flag, v]) == 1
        assert flag in capsys.readouterr().err


class _Interrupting(SimulatedTestCell):
    """A cell that sends itself SIGINT (or raises) at its ``at``-th read in the loop."""

    def __init__(self, at, what, **kw):
        super().__init__(**kw)
        self.at, self.what, self.n = at, what, None

    def read(self):
        if self.n is not None:
            self.n += 1
            if self.n == self.at:
                if self.what == "signal":
                    os.kill(os.getpid(), signal.SIGINT)
                else:
                    raise KeyError("bug in the loop")
        return super().read()

    def to_idle(self):
        m = super().to_idle()
        self.n = 0                                   # count the reads of the cycle only
        return m


@pytest.mark.slow
def test_sigint_during_the_cycle_is_an_invalid_run_with_the_cell_safe(tmp_path):
    # a process started in the background of a shell has SIGINT ignored; the run must restore
    # whatever handler it found, not necessarily Python's default one
    before = signal.getsignal(signal.SIGINT)
    rec = RunRecord(tmp_path / "r")
    cell = _Interrupting(200, "signal", seed=1, journal=rec.journal_path)
    run = run_cycle("fixed", cell=cell, cycle=SHORT, progress=False, record=rec)
    rec.finish(run.completed, run.abort_reason, run.stopped_at_s)
    assert not run.completed and "SIGINT" in run.abort_reason and run.verdict == "INVALID"
    assert math.isfinite(run.stopped_at_s) and 0 < run.stopped_at_s < 40
    assert cell.safe_state["rack_closed"] and cell.plant.wset == 0.0
    r = read_run_record(tmp_path / "r")
    assert r["state"] == "stopped" and "SIGINT" in r["reason"] and r["n_seconds"] >= 5
    assert any(e.get("event") == "trip" and "SIGINT" in e["reason"] for e in read_journal(rec.journal_path))
    assert signal.getsignal(signal.SIGINT) is before                         # handlers restored


@pytest.mark.slow
def test_unexpected_error_without_with_block_stops_the_cell_then_raises():
    cell = _Interrupting(100, "raise", seed=1)
    with pytest.raises(KeyError):
        run_cycle("fixed", cell=cell, cycle=SHORT, progress=False)
    assert cell.tripped.startswith("unexpected error in the run: KeyError")
    assert cell.safe_state["rack_closed"] and cell.plant.wset == 0.0


@pytest.mark.slow
def test_disconnect_in_the_cycle_is_a_safety_stop_not_a_traceback(tmp_path):
    # before: termios.error escaped run_cycle and, without `with cell:`, nothing stopped
    cell = emulated_test_cell(seed=1, timeout=0.3, journal=tmp_path / "j.jsonl")
    orig, n = cell.to_idle, {"k": None}

    def to_idle():
        m = orig()
        n["k"] = 0
        return m

    def read():
        if n["k"] is not None:
            n["k"] += 1
            if n["k"] == 60:
                cell.emulator.disconnect()
        return type(cell).read(cell)

    cell.to_idle, cell.read = to_idle, read
    try:
        run = run_cycle("fixed", cell=cell, cycle=SHORT, progress=False)
    finally:
        cell.close()
    assert not run.completed and run.abort_reason.startswith("cell safety stop: actuator: serial line failed")
    assert cell.safe_state["rack_closed"] and cell.plant.wset == 0.0
    rows = read_journal(tmp_path / "j.jsonl")
    assert json.loads(json.dumps(rows[-1]))["k"] in ("s", "e")


@pytest.mark.slow
def test_sigterm_inside_with_cell_ends_in_the_safe_state(tmp_path):
    from tuken.hardware import RunInterrupted
    j = tmp_path / "j.jsonl"
    with pytest.raises(RunInterrupted, match="SIGTERM"):
        with SimulatedTestCell(seed=1, journal=j) as cell:
            cell.startup()
            cell.command_steps(80)
            cell.advance(2.0)
            os.kill(os.getpid(), signal.SIGTERM)     # before: the process died with the rack open
            for _ in range(100):
                cell.advance(0.02)
    assert cell.tripped.startswith("exception in control loop: RunInterrupted: SIGTERM")
    assert cell.safe_state["rack_closed"] and cell.plant.wset == 0.0
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
