"""Wall time of one fixed plant-variation study on 1 worker, 2 local workers and a 2-worker
Dask LocalCluster (loopback only), measured one after the other, and the projected time of
a larger study on a bigger cluster from the measured cost per cycle (issue 18).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_study.py [--cycles 40] [--project 5000 --cores 32]

The study: strategies one-shot and fixed, gain 0.85 / 1.15 x delay 0.3 / 0.4 s, full 1199-s
cycles, seeds 0.. so that there are --cycles cycles in all (default 40).  Set
OPENBLAS_NUM_THREADS=1 (Dask's worker processes do so themselves): a multi-threaded BLAS in
every worker of a busy machine costs more than the cycles.

Issue 26: every configuration runs on the reference path (``TUKEN_REFERENCE=1``, inherited by
the worker processes) and on the fast path (the compiled kernels), side by side, with the
cycles per second; ``--paths fast`` runs the fast path only.
"""
from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("TQDM_DISABLE", "1")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cycles", type=int, default=40)
    ap.add_argument("--project", type=int, default=5000, help="cycles of the projected study")
    ap.add_argument("--cores", type=int, default=32, help="cores of the projected cluster")
    ap.add_argument("--skip", default="", help="comma-separated configurations to skip (1,2,dask)")
    ap.add_argument("--paths", default="ref,fast", help="ref,fast (side by side) or one of them")
    args = ap.parse_args()
    from tuken.study import study

    strategies = ["one-shot", "fixed"]
    vary = {"gain": [0.85, 1.15], "delay": [0.3, 0.4]}
    per_seed = len(strategies) * 4
    seeds = max(1, args.cycles // per_seed)
    n = per_seed * seeds
    skip = set(args.skip.split(","))
    print(f"load average {os.getloadavg()[0]:.2f}; study of {n} full cycles ({', '.join(strategies)}; "
          f"gain x delay 2 x 2; {seeds} seeds); OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}")
    results = {}
    ref = None

    def run(label, **kw):
        nonlocal ref
        for path in args.paths.split(","):
            if path == "ref":
                os.environ["TUKEN_REFERENCE"] = "1"
            try:
                t0 = time.perf_counter()
                res = study(strategies, vary=vary, seeds=seeds, progress=False, **kw)
                wall = time.perf_counter() - t0
            finally:
                os.environ.pop("TUKEN_REFERENCE", None)
            rows = sorted((r["strategy"], r["gain"], r["delay"], r["seed"], r["verdict"], r["torque_m"])
                          for r in res.rows)       # rows stream in as they finish: compare them sorted
            same = "reference" if ref is None else ("identical rows" if rows == ref else "ROWS DIFFER")
            ref = ref or rows
            results[label] = wall
            print(f"{label + ' ' + path:<33}{wall:9.1f} s   {wall / n:6.2f} s/cycle   {n / wall:6.1f} cycles/s   "
                  f"load {os.getloadavg()[0]:5.2f}   {same}", flush=True)

    if "1" not in skip:
        run("1 worker (in process)", workers=1)
    if "2" not in skip:
        run("2 local workers (LocalPool)", workers=2)
    if "dask" not in skip:
        from distributed import Client, LocalCluster
        t0 = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None, silence_logs=50) as cluster, Client(cluster) as client:
            print(f"{'(LocalCluster start-up)':<28}{time.perf_counter() - t0:9.1f} s")
            run("2-worker Dask LocalCluster", executor=client)
    base = results.get("2 local workers (LocalPool)") or results.get("1 worker (in process)")
    workers = 2 if "2 local workers (LocalPool)" in results else 1
    if base:
        core_s = base * workers / n
        proj = args.project * core_s / args.cores
        print(f"cost {core_s:.2f} core-s per cycle -> {args.project} cycles on {args.cores} cores: "
              f"{proj / 60:.1f} min (perfect scaling; this machine's load inflates the cost)")


if __name__ == "__main__":
    main()
