"""Campaigns and studies that cannot hang or double count.

A stopped (SIGSTOP) local worker is declared lost after ``lost_after_s`` of silence (its
heartbeat stops); a Dask cluster with no worker left, or without its scheduler, fails the
tasks it held instead of waiting for ever; a study directory is locked; a resume reads
``study.csv`` strictly (a bad field, a duplicate run: an error naming the file and line) and
runs by key only what is missing.  The study's cycles are replaced by a fast stand-in here
(``_fake_task``): these tests are about the bookkeeping, not the cycle.
"""
import json
import math
import os
import signal
import time

import pytest

import tuken.study as st
from tuken.cycle import denormalize
from tuken.pool import LocalPool, SchedulerLost, WorkerLost, stream
from tuken.study import PARAMETERS, load_study, lock_study_dir, study

SEG = denormalize().segment(0, 61)
STOP = {"gain": 0.5}       # the stand-in task stops its own process at this gain (seed 0)


def _fake_task(job):
    strategy, point, seed = job[:3]
    if point["gain"] == STOP["gain"] and seed == 0:
        os.kill(os.getpid(), signal.SIGSTOP)        # a stopped worker: no heartbeat any more
    row = {k: point[k] for k in PARAMETERS}
    row.update({"strategy": strategy, "seed": seed, "work_deviation": 0.01, "verdict": "VALID", "valid": True,
                "completed": True, "stop_reason": "", "stopped_at_s": math.nan, "n_fallbacks": 0,
                "task_failed": "", "wall_s": 0.001})
    for c in st._ITEM_COLS:
        row[c] = 1.0
    return row


@pytest.fixture
def fake(monkeypatch):
    monkeypatch.setattr(st, "_task", _fake_task)


def _stop_self(_):
    os.kill(os.getpid(), signal.SIGSTOP)


def test_a_stopped_local_worker_is_declared_lost(tmp_path):
    pool = LocalPool(2, lost_after_s=2.0)
    try:
        t0 = time.monotonic()
        stopped = pool.submit(_stop_self, 0)
        ok = pool.submit(abs, -3)
        assert ok.result(timeout=60) == 3
        with pytest.raises(WorkerLost, match="no progress for 2 s"):
            stopped.result(timeout=60)
        assert time.monotonic() - t0 < 60
        assert pool.submit(abs, -4).result(timeout=60) == 4     # a fresh worker took its place
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _sleep(x):
    time.sleep(x)
    return x


def test_dask_lost_worker_and_lost_scheduler_fail_the_tasks_left():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                       dashboard_address=None, silence_logs=50)
    client = distributed.Client(cluster)
    try:
        got = {}
        for i, res, err in stream(_sleep, [0.0, 2.0, 2.0], executor=client, progress=False, lost_after_s=2.0):
            got[i] = (res, err)
            if i == 0:
                cluster.scale(0)                   # the only worker leaves
        assert got[0] == (0.0, None)
        assert all(isinstance(got[i][1], WorkerLost) for i in (1, 2))
        cluster.scale(1)
        client.wait_for_workers(1, timeout=60)
        got = {}
        for i, res, err in stream(_sleep, [0.0, 2.0, 2.0], executor=client, progress=False, lost_after_s=2.0):
            got[i] = (res, err)
            if i == 0:
                client.sync(cluster.scheduler.close)    # the scheduler goes away
        assert got[0] == (0.0, None)
        assert all(isinstance(got[i][1], SchedulerLost) for i in (1, 2)), got
    finally:
        for close in (client.close, cluster.close):     # the scheduler is gone: closing may time out
            try:
                close(timeout=2)
            except Exception:
                pass


def test_study_with_a_stopped_worker_ends_and_exits_5_with_a_resume_hint(tmp_path, fake, capsys, monkeypatch):
    from tuken.__main__ import main
    out = tmp_path / "s"
    argv = ["study", "--strategies", "fixed", "--vary", "gain=0.5,1.0", "--seeds", "2", "--duration", "60",
            "--workers", "2", "--lost-after", "2", "--no-progress", "--no-plot", "--out", str(out)]
    assert main(argv) == 5
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "1 of 4 cycles failed (1 lost" in err[0] and "resume" in err[0]
    rows = load_study(out).rows
    assert len(rows) == 4 and sum(bool(r["task_failed"]) for r in rows) == 1
    # the resume runs the failed cycle only; it is replaced, not counted twice
    monkeypatch.setitem(STOP, "gain", -1.0)
    res = study(["fixed"], vary={"gain": [0.5, 1.0]}, seeds=2, cycle=SEG, out=out, workers=1)
    assert res.meta["n_run"] == 1 and res.meta["n_resumed"] == 3 and not res.meta["n_failed"]
    assert len(load_study(out)) == 4 and not load_study(out).failed


def test_a_study_directory_is_locked(tmp_path, fake):
    d = tmp_path / "s"
    held = lock_study_dir(d)
    try:
        with pytest.raises(ValueError, match="held by another study"):
            study(["fixed"], vary={"gain": [1.0]}, seeds=1, cycle=SEG, out=d, workers=1)
    finally:
        held.close()
    assert len(study(["fixed"], vary={"gain": [1.0]}, seeds=1, cycle=SEG, out=d, workers=1)) == 1


def test_two_grids_in_one_directory_are_both_described(tmp_path, fake):
    d = tmp_path / "s"
    study(["fixed"], vary={"gain": [0.8]}, seeds=1, cycle=SEG, out=d, workers=1)
    study(["fixed"], vary={"gain": [1.2]}, seeds=1, cycle=SEG, out=d, workers=1)
    meta = json.loads((d / "study.json").read_text())
    assert meta["points"] == [{"gain": 0.8}, {"gain": 1.2}] and len(load_study(d)) == 2


def _edit(path, line_no, col, value):
    lines = path.read_text().split("\n")
    head = lines[0].split(",")
    f = lines[line_no - 1].split(",")
    f[head.index(col)] = value
    lines[line_no - 1] = ",".join(f)
    path.write_text("\n".join(lines))


@pytest.mark.parametrize("col, value, match", [
    ("valid", "True", "column valid: 'True' is not 0 or 1"),
    ("verdict", "garbage", "column verdict: 'garbage' is neither VALID nor INVALID"),
    ("speed_se", "5_0", "column speed_se: '5_0' is not a number"),
    ("seed", "1.0", "column seed: '1.0' is not an integer"),
    ("valid", "0", "valid = 0 contradicts verdict VALID"),
])
def test_resume_parses_every_field_strictly(tmp_path, fake, col, value, match):
    d = tmp_path / "s"
    study(["fixed"], vary={"gain": [0.8, 1.2]}, seeds=1, cycle=SEG, out=d, workers=1)
    _edit(d / "study.csv", 3, col, value)
    with pytest.raises(ValueError, match=f"study.csv, line 3: {match}"):
        study(["fixed"], vary={"gain": [0.8, 1.2]}, seeds=1, cycle=SEG, out=d, workers=1)


def test_resume_refuses_a_duplicate_and_reruns_a_cut_row(tmp_path, fake):
    d = tmp_path / "s"
    study(["fixed"], vary={"gain": [0.8, 1.2]}, seeds=1, cycle=SEG, out=d, workers=1)
    csv = d / "study.csv"
    text = csv.read_text()
    lines = text.splitlines()
    csv.write_text(text + lines[1] + "\n")            # a row twice
    with pytest.raises(ValueError, match="study.csv, line 4: duplicate of line 2"):
        study(["fixed"], vary={"gain": [0.8, 1.2]}, seeds=1, cycle=SEG, out=d, workers=1)
    csv.write_text(text[:-3])                         # the last row cut inside its last field
    res = study(["fixed"], vary={"gain": [0.8, 1.2]}, seeds=1, cycle=SEG, out=d, workers=1)
    assert res.meta["n_run"] == 1 and res.meta["n_resumed"] == 1
    assert len(load_study(d)) == 2 and csv.read_text().count("\n") == 3


def test_a_corrupt_study_json_is_named(tmp_path, fake, capsys):
    from tuken.__main__ import main
    d = tmp_path / "s"
    d.mkdir()
    (d / "study.json").write_text("{not json")
    with pytest.raises(ValueError, match="study.json: not a readable study description"):
        study(["fixed"], vary={"gain": [1.0]}, seeds=1, cycle=SEG, out=d, workers=1)
    assert main(["study", "--strategies", "fixed", "--vary", "gain=1.0", "--seeds", "1", "--duration", "60",
                 "--no-progress", "--out", str(d)]) == 1
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "study.json: not a readable study description" in err


def test_campaign_with_failed_runs_exits_5_with_a_resume_hint(monkeypatch, capsys):
    import tuken.run as run_mod
    from tuken.__main__ import main

    def lost(*a, **k):
        raise RuntimeError("worker lost (stand-in)")
    monkeypatch.setattr(run_mod, "run_cycle", lost)
    assert main(["campaign", "--strategy", "fixed", "-n", "2", "--workers", "1", "--duration", "40"]) == 5
    cap = capsys.readouterr()
    err = [ln for ln in cap.err.splitlines() if ln.startswith("error:")]     # (the progress bar aside)
    assert len(err) == 1 and "2 of 2 runs failed" in err[0] and "resume" in err[0]
    assert "nothing to average" in cap.out
