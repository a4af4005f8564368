"""Plant-variation studies (tuken.study), the executors they run on (tuken.pool, Dask), and
campaigns that survive dead workers.

The studies here are tiny (60-s segments of the cycle, two or four cycles per strategy) so
that the executor checks cost seconds; the one full-cycle check re-runs one point of the
book's cached study against the current code.
"""
from __future__ import annotations

import math
import os
import signal
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import tuken.run as tr
from tuken.cycle import denormalize
from tuken.plant import load_calibrated
from tuken.pool import LocalPool, WorkerDied, stream
from tuken.study import COLUMNS, PARAMETERS, cell_options, grid, load_study, nominal, random_points, study

ITEMS = [c for c in COLUMNS if c.endswith(("_se", "_m", "_r2", "_b"))] + ["work_deviation"]


@pytest.fixture(scope="module")
def seg():
    return denormalize().segment(0, 61)


@pytest.fixture(scope="module")
def reference(seg):
    """The tiny study on this process alone: the reference every executor must reproduce."""
    return study(["one-shot", "fixed"], vary={"gain": [0.8, 1.25]}, seeds=[0], cycle=seg, workers=1,
                 progress=False)


def _same(a, b):
    assert len(a) == len(b)
    for ra, rb in zip(a.rows, b.rows):
        for k in ("strategy", "seed", "verdict", "stop_reason", "task_failed") + tuple(PARAMETERS):
            assert ra[k] == rb[k], k
        x = np.array([ra[c] for c in ITEMS], float)
        y = np.array([rb[c] for c in ITEMS], float)
        np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-12, equal_nan=True)


# --------------------------------------------------------------------------------------
# the cell parameters
# --------------------------------------------------------------------------------------
def test_nominal_point_is_the_calibrated_cell():
    p = load_calibrated()
    o = cell_options({})
    assert o["params"] == p and o["prefilter"] == 1.45 and o["turbocharged"] and o["serial_small_command_loss"] == 0
    nom = nominal()
    # governor valve of the calibration (the damped governor of the frozen cell): K = 2000 N/m,
    # m_e = 2 kg, beta = 85.4 N s/m -> omega_n = sqrt(K/m_e), zeta = beta / (2 sqrt(K m_e))
    assert (p.gov_k_n_m, p.gov_me_kg, p.gov_beta_ns_m) == (2000.0, 2.0, 85.4)
    assert nom["gov_wn"] == pytest.approx(math.sqrt(1000.0), rel=1e-4)
    assert nom["gov_damping"] == pytest.approx(85.4 / (2 * math.sqrt(4000.0)), rel=1e-3)
    assert nom["delay"] == pytest.approx(p.act_latency_s + p.injection_lag_s + 45.0 / 1200.0)
    assert cell_options(nom)["params"] == p


def test_each_parameter_moves_its_physical_constant():
    p = load_calibrated()
    nom = nominal()
    assert cell_options({"gain": 1.3})["params"].ke_ftlb_mm3 == pytest.approx(1.3 * p.ke_ftlb_mm3)
    q = cell_options({"delay": nom["delay"] + 0.1})["params"]
    assert q.act_latency_s == pytest.approx(p.act_latency_s + 0.1)
    q = cell_options({"gov_wn": 10.0})["params"]
    assert math.sqrt(p.gov_k_n_m / q.gov_me_kg) == pytest.approx(10.0)
    assert q.gov_beta_ns_m / (2 * math.sqrt(p.gov_k_n_m * q.gov_me_kg)) == pytest.approx(nom["gov_damping"])
    q = cell_options({"gov_damping": 0.5})["params"]
    assert q.gov_beta_ns_m / (2 * math.sqrt(p.gov_k_n_m * q.gov_me_kg)) == pytest.approx(0.5)
    q = cell_options({"noise": 2.0})["params"]
    assert q.torque_noise_ftlb_rthz == pytest.approx(2 * p.torque_noise_ftlb_rthz)
    assert q.speed_noise_rpm == pytest.approx(2 * p.speed_noise_rpm)
    o = cell_options({"prefilter": 6.5, "turbo": 0, "loss": 0.5})
    assert o["prefilter"] == 6.5 and o["turbocharged"] is False and o["serial_small_command_loss"] == 0.5


@pytest.mark.parametrize("point, match", [
    ({"gian": 1.0}, "unknown parameter 'gian'"),
    ({"gain": -1.0}, "gain = -1.0 outside"),
    ({"loss": 1.5}, "loss = 1.5 outside"),
    ({"turbo": 0.5}, "turbo must be 0 or 1"),
    ({"delay": 0.01}, "shorter than the injection lag"),
    ({"noise": float("nan")}, "noise"),
])
def test_bad_points_are_refused(point, match):
    with pytest.raises(ValueError, match=match):
        cell_options(point)


def test_grid_and_random_points():
    g = grid(delay=[0.3, 0.4, 0.5], gain=[0.8, 1.2])
    assert len(g) == 6 and g[0] == {"delay": 0.3, "gain": 0.8} and g[1] == {"delay": 0.3, "gain": 1.2}
    r = random_points(20, {"gain": (0.7, 1.4), "turbo": (0, 1)}, seed=3)
    assert r == random_points(20, {"gain": (0.7, 1.4), "turbo": (0, 1)}, seed=3)
    assert all(0.7 <= p["gain"] <= 1.4 and p["turbo"] in (0, 1) for p in r)
    assert {p["turbo"] for p in r} == {0, 1}


def test_study_arguments_checked_before_any_run(seg, tmp_path):
    with pytest.raises(ValueError, match="unknown strategy 'one-shoot'"):
        study(["one-shoot"], vary={"gain": [1.0]}, cycle=seg)
    with pytest.raises(ValueError, match="either points or vary"):
        study(["fixed"], cycle=seg)
    with pytest.raises(ValueError, match="seeds must be at least 1"):
        study(["fixed"], vary={"gain": [1.0]}, seeds=0, cycle=seg)
    with pytest.raises(ValueError, match="gain = 50.0 outside"):
        study(["fixed"], vary={"gain": [1.0, 50.0]}, cycle=seg)
    (tmp_path / "f").write_text("")
    with pytest.raises(ValueError, match="not a directory"):
        study(["fixed"], vary={"gain": [1.0]}, cycle=seg, out=tmp_path / "f")


# --------------------------------------------------------------------------------------
# the local pool and dead workers (issue: a SIGKILLed worker made the campaign wait for ever)
# --------------------------------------------------------------------------------------
def test_local_pool_fails_only_the_task_of_a_killed_worker():
    pool = LocalPool(2)
    try:
        slow = pool.submit(time.sleep, 60)
        t0 = time.monotonic()
        while not pool.busy_pids() and time.monotonic() - t0 < 30:
            time.sleep(0.05)
        (victim,) = pool.busy_pids()
        os.kill(victim, signal.SIGKILL)
        with pytest.raises(WorkerDied, match=f"worker process {victim} died"):
            slow.result(timeout=30)
        assert time.monotonic() - t0 < 30
        # the pool replaced the worker and goes on
        assert [f.result(timeout=30) for f in [pool.submit(pow, 2, k) for k in range(6)]] == [2 ** k for k in range(6)]
        assert victim not in pool.pids and len(pool.pids) == 2
        with pytest.raises(ZeroDivisionError):
            pool.submit(divmod, 1, 0).result(timeout=30)
    finally:
        pool.shutdown()


def _die_on_seed_1(job):
    """Campaign task whose worker process is killed (SIGKILL) when it gets seed 1."""
    if job[1] == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    return _REAL_RUN_ONE(job)


_REAL_RUN_ONE = tr._run_one


@pytest.mark.slow
def test_campaign_finishes_when_a_worker_is_killed(seg, monkeypatch):
    monkeypatch.setattr(tr, "_run_one", _die_on_seed_1)
    t0 = time.monotonic()
    c = tr.campaign("fixed", n=3, seed=0, workers=2, cycle=seg, progress=False)
    assert time.monotonic() - t0 < 300
    assert c.n == 3 and c.seeds == (0, 1, 2)
    ((seed, reason),) = c.failed
    assert seed == 1 and "WorkerDied" in reason and "exit code -9" in reason
    dead = c.runs[1]
    assert dead.seed == 1 and not dead.valid and not dead.completed and dead.n_measured == 0
    assert "task failed" in dead.reasons[0]
    assert all(r.completed for r in (c.runs[0], c.runs[2]))
    assert "Torque" in c.table()


def test_stream_reports_failed_tasks_without_stopping():
    out = sorted(stream(lambda x: 1 // x, [1, 0, 2], workers=1, progress=False), key=lambda t: t[0])
    assert out[0][1:] == (1, None) and out[2][1:] == (0, None)
    assert out[1][1] is None and isinstance(out[1][2], ZeroDivisionError)


# --------------------------------------------------------------------------------------
# the same study on every executor
# --------------------------------------------------------------------------------------
@pytest.mark.slow
def test_same_study_on_local_pool_and_threads(seg, reference):
    assert len(reference) == 4 and not reference.failed
    assert {r["strategy"] for r in reference.rows} == {"one-shot", "fixed"}
    assert all(math.isfinite(r["torque_m"]) for r in reference.rows if r["completed"])
    pool = study(["one-shot", "fixed"], vary={"gain": [0.8, 1.25]}, seeds=[0], cycle=seg, workers=2,
                 progress=False)
    _same(reference, pool)
    with ThreadPoolExecutor(2) as ex:
        threads = study(["one-shot", "fixed"], vary={"gain": [0.8, 1.25]}, seeds=[0], cycle=seg, executor=ex,
                        progress=False)
    _same(reference, threads)


@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("distributed")   # pinned in requirements.txt: present in CI
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None, silence_logs=50)
    client = distributed.Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


@pytest.mark.slow
def test_same_study_on_a_dask_local_cluster(seg, reference, dask_cluster):
    res = study(["one-shot", "fixed"], vary={"gain": [0.8, 1.25]}, seeds=[0], cycle=seg, executor=dask_cluster,
                progress=False)
    _same(reference, res)
    # campaign() takes the client too
    c = tr.campaign("fixed", n=2, seed=0, cycle=seg, executor=dask_cluster, progress=False)
    assert c.n == 2 and not c.failed and c.workers == 2


@pytest.mark.slow
def test_a_killed_dask_worker_loses_no_results(seg, reference, dask_cluster, tmp_path):
    pids = dask_cluster.run(os.getpid)
    out = tmp_path / "s"
    killed = []

    def killer():
        t0 = time.monotonic()
        csv = out / "study.csv"
        while time.monotonic() - t0 < 600:
            if csv.exists() and len(csv.read_text().splitlines()) >= 2:   # the first row is in
                pid = next(iter(pids.values()))
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                return
            time.sleep(0.05)

    th = threading.Thread(target=killer, daemon=True)
    th.start()
    res = study(["one-shot", "fixed"], vary={"gain": [0.8, 1.25]}, seeds=[0, 1], cycle=seg, out=out,
                executor=dask_cluster, progress=False)
    th.join(timeout=5)
    assert killed, "the killer thread never saw a result"
    assert len(res) == 8 and not res.failed
    sub = [r for r in res.rows if r["seed"] == 0]
    _same(reference, type(res)(sub, res.vary, res.strategies))
    # the table on disk holds every row
    assert len(load_study(out)) == 8


# --------------------------------------------------------------------------------------
# the table: streaming to disk, resume, plot
# --------------------------------------------------------------------------------------
@pytest.mark.slow
def test_study_resumes_and_keeps_rows_on_disk(seg, reference, tmp_path):
    out = tmp_path / "s"
    a = study(["one-shot", "fixed"], vary={"gain": [0.8, 1.25]}, seeds=[0], cycle=seg, out=out, workers=1,
              progress=False)
    _same(reference, a)
    assert a.meta["n_run"] == 4
    # a row cut short by a kill is dropped and run again
    with open(out / "study.csv", "a") as fh:
        fh.write("0.8,0.3,")
    b = study(["one-shot", "fixed"], vary={"gain": [0.8, 1.25]}, seeds=[0, 1], cycle=seg, out=out, workers=1,
              progress=False)
    assert b.meta["n_run"] == 4 and b.meta["n_resumed"] == 4
    _same(reference, type(b)([r for r in b.rows if r["seed"] == 0], b.vary, b.strategies))
    again = load_study(out)
    assert len(again) == 8
    _same(b, again)
    with pytest.raises(ValueError, match=f"holds a study on a {len(seg)}-s cycle"):
        study(["fixed"], vary={"gain": [0.8]}, seeds=[0], cycle=seg.segment(0, 40), out=out)


def test_plot_maps_one_panel_per_strategy(reference):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = reference.plot()
    assert len(fig.axes) == 1 and len(fig.axes[0].lines) == 2 + 1
    plt.close(fig)
    from tuken.study import Study
    rows = [dict(r, delay=d) for r in reference.rows for d in (0.3, 0.4)]
    fig = Study(rows, ("gain", "delay"), reference.strategies).plot()
    maps = [a for a in fig.axes if a.images]
    assert [a.get_title() for a in maps] == ["one-shot", "fixed"]
    z = maps[0].images[0].get_array()
    assert z.shape == (2, 2)
    assert set(np.unique(np.asarray(z))) <= {0.0, 1.0}
    plt.close(fig)


# --------------------------------------------------------------------------------------
# the book's cached study
# --------------------------------------------------------------------------------------
@pytest.mark.slow
def test_cached_study_point_matches_current_code():
    """Re-run the nominal one-shot point, seed 0, of the book's study (full cycle): same items."""
    cached = load_study()
    assert cached.meta["cycle_length_s"] == 1199
    nom = nominal()
    rows = [r for r in cached.rows if r["strategy"] == "one-shot" and r["seed"] == 0
            and r["gain"] == 1.0 and r["prefilter"] == 1.45]
    assert len(rows) == 1
    row = rows[0]
    assert row["delay"] == pytest.approx(nom["delay"])
    fresh = study(["one-shot"], points=[{"gain": 1.0, "prefilter": 1.45}], seeds=[0], workers=1,
                  progress=False).rows[0]
    assert fresh["verdict"] == row["verdict"] and fresh["stop_reason"] == row["stop_reason"]
    np.testing.assert_allclose([fresh[c] for c in ITEMS], [row[c] for c in ITEMS], rtol=1e-6, atol=1e-9)


# --------------------------------------------------------------------------------------
# the command line: every argument checked before any work, one-line errors
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("argv, match", [
    (["--strategies", "one-shot,bogus"], "--strategies: unknown strategy 'bogus'"),
    (["--strategies", "fixed,fixed"], "named twice"),
    (["--vary", "delay=0.3:0.6"], "--vary 'delay=0.3:0.6': expected NAME=LO:HI:N"),
    (["--vary", "delay=0.6:0.3:4"], "--vary 'delay=0.6:0.3:4'"),
    (["--vary", "gian=1,2"], "unknown parameter 'gian'"),
    (["--vary", "gain=0.5,x"], "--vary 'gain=0.5,x'"),
    (["--vary", "gain=1,1"], "given twice"),
    (["--vary", "gain=1,50"], "gain = 50.0 outside"),
    (["--vary", "delay=0.01,0.3"], "shorter than the injection lag"),
    (["--vary", "turbo=0,0.5"], "turbo must be 0 or 1"),
    (["--sample", "5", "--vary", "gain=0.7:1.4:3"], "NAME=LO:HI with LO < HI"),
    (["--sample", "5"], "--sample needs --vary"),
    (["--sample", "0", "--vary", "gain=0.7:1.4"], "--sample must be at least 1"),
    (["--seeds", "0"], "--seeds must lie in 1..10000"),
    (["--workers", "0"], "--workers must be at least 1"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "exclude each other"),
    (["--duration", "20"], "--duration must lie in 60..1199"),
])
def test_cli_rejects_bad_arguments_before_any_work(argv, match, tmp_path, capsys):
    from tuken.__main__ import main
    out = tmp_path / "o"
    assert main(["study", "--out", str(out)] + argv) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and match in err
    assert not (out / "study.csv").exists()


def test_cli_rejects_an_out_that_is_a_file_or_unreachable_scheduler(tmp_path, capsys):
    from tuken.__main__ import main
    f = tmp_path / "f"
    f.write_text("")
    assert main(["study", "--out", str(f)]) == 1
    assert "exists and is not a directory" in capsys.readouterr().err
    pytest.importorskip("distributed")
    assert main(["study", "--out", str(tmp_path / "o"), "--connect-timeout", "0"]) == 1
    assert "--connect-timeout must be positive, got 0" in capsys.readouterr().err
    assert main(["study", "--out", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:9",
                 "--connect-timeout", "1"]) == 1
    err = capsys.readouterr().err.strip()
    assert "--scheduler tcp://127.0.0.1:9: cannot connect" in err and "\n" not in err


@pytest.mark.slow
def test_cli_runs_a_tiny_study(tmp_path, capsys):
    from tuken.__main__ import main
    out = tmp_path / "o"
    assert main(["study", "--strategies", "fixed", "--vary", "gain=0.8,1.25", "--seeds", "1",
                 "--duration", "60", "--workers", "1", "--no-progress", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "2 cycles run, 0 already done" in text and (out / "study.png").exists()
    st = load_study(out)
    assert len(st) == 2 and st.vary == ("gain",) and st.strategies == ("fixed",)
    # again: nothing to run
    assert main(["study", "--strategies", "fixed", "--vary", "gain=0.8,1.25", "--seeds", "1",
                 "--duration", "60", "--workers", "1", "--no-progress", "--no-plot", "--out", str(out)]) == 0
    assert "0 cycles run, 2 already done" in capsys.readouterr().out


def test_local_pool_shutdown_with_cancel_stops_running_tasks():
    pool = LocalPool(1)
    running = pool.submit(time.sleep, 60)
    queued = pool.submit(time.sleep, 60)
    t0 = time.monotonic()
    while not pool.busy_pids() and time.monotonic() - t0 < 30:
        time.sleep(0.05)
    pool.shutdown(wait=True, cancel_futures=True)
    assert time.monotonic() - t0 < 30
    assert queued.cancelled()
    with pytest.raises(WorkerDied):
        running.result(timeout=1)
    with pytest.raises(RuntimeError, match="after shutdown"):
        pool.submit(pow, 2, 2)
