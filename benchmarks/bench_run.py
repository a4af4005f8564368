"""The reference (Python) and the fast (compiled kernels) path side by side: one full cycle per
strategy, its preparation and its cycle, with the load average (issues 6 and 26).

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_run.py [--strategies one-shot,adaptive] [--seed 0]
        [--campaign N]

Each strategy runs once on each path (the reference inside ``TUKEN_REFERENCE=1``, what
``tuken.plant._jit.reference_path`` also does), with the same seed: the two runs are the same
test (the last column says so, from :func:`tuken.run._equivalence.differences`).  Times are
the loop's own phase timings (``run --json``'s ``timings_s``) measured in process CPU time
(``--wall``: wall time), and the CPU time of the whole run: on a loaded machine the CPU time is
what a quiet one gives as wall time, near enough (one BLAS thread).  Targets of issue 26 (quiet 2-core
machine, fast path): cycle < 0.05 s (one-shot, gain scheduling, fixed), < 0.2 s (adaptive);
preparation < 0.05 s (one-shot), < 0.25 s (gain scheduling).
"""
from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("TQDM_DISABLE", "1")


CPU = True


def _one(name, seed, reference, **kw):
    from tuken.run import run_cycle
    if reference:
        os.environ["TUKEN_REFERENCE"] = "1"
    wall = time.perf_counter
    if CPU:             # the loop's phase timings in process CPU time (what a quiet machine would show)
        time.perf_counter = time.process_time
    try:
        c0 = time.process_time()
        r = run_cycle(name, seed=seed, progress=False, signals=False, **kw)
        return r, time.process_time() - c0
    finally:
        time.perf_counter = wall
        os.environ.pop("TUKEN_REFERENCE", None)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--strategies", default="one-shot,one-shot-cancel,gain-scheduling,fixed,adaptive")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cell", default="physical", help="physical or identified")
    ap.add_argument("--config", default="", help="configuration of the one-shot and gain-scheduling strategies "
                    "(robust: the one that completes the cycle on the physical cell)")
    ap.add_argument("--wall", action="store_true", help="phase times in wall time (default: process CPU time)")
    ap.add_argument("--campaign", type=int, default=0, help="runs of a campaign on both paths (0: skip)")
    ap.add_argument("--campaign-strategy", default="one-shot")
    args = ap.parse_args()
    global CPU
    CPU = not args.wall
    from tuken.run import campaign
    from tuken.run._equivalence import differences

    _one("fixed", 0, False, cycle=None, cell_options={"model": args.cell})   # load the compiled kernels once
    print(f"load average {' '.join(f'{v:.2f}' for v in os.getloadavg())}; cell {args.cell}; seed {args.seed}; "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}; phase times in "
          f"{'wall' if args.wall else 'process CPU'} seconds")
    print(f"{'strategy':<17}{'path':<5}{'prepare s':>10}{'cycle s':>9}{'total s':>9}{'CPU s':>8}"
          f"{'load':>6}  verdict / equivalence")
    for name in args.strategies.split(","):
        runs = {}
        for label, ref in (("ref", True), ("fast", False)):
            so = {"config": args.config} if args.config and name.startswith(("one-shot", "gain")) else None
            r, cpu = _one(name, args.seed, ref, cell_options={"model": args.cell}, strategy_options=so)
            runs[label] = r
            t = r.timings
            stop = "" if r.completed else f" (stopped at {r.stopped_at_s:.1f} s)"
            print(f"{name:<17}{label:<5}{t['prepare']:>10.3f}{t['cycle']:>9.3f}{t['total']:>9.3f}{cpu:>8.2f}"
                  f"{os.getloadavg()[0]:>6.1f}  {r.verdict}{stop}", flush=True)
        a, b = runs["fast"].timings, runs["ref"].timings
        diff = differences(runs["fast"], runs["ref"])
        print(f"{'':<17}{'x':<5}{b['prepare'] / max(a['prepare'], 1e-9):>10.1f}"
              f"{b['cycle'] / max(a['cycle'], 1e-9):>9.1f}{b['total'] / max(a['total'], 1e-9):>9.1f}"
              f"{'':>14}  {'same test' if not diff else 'DIFFERENT: ' + '; '.join(diff[:3])}")
    if args.campaign:
        for label, ref in (("ref", True), ("fast", False)):
            if ref:
                os.environ["TUKEN_REFERENCE"] = "1"
            t0 = time.perf_counter()
            c = campaign(args.campaign_strategy, n=args.campaign, seed=0, workers=2, progress=False)
            os.environ.pop("TUKEN_REFERENCE", None)
            w = time.perf_counter() - t0
            print(f"campaign {args.campaign_strategy} n={args.campaign} 2 workers {label}: {w:.1f} s "
                  f"({args.campaign / w:.1f} cycles/s), {c.n_valid}/{c.n} valid, load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
