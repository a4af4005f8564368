"""Wall time of the main job (issue 6): one full cycle per strategy, a 10-run campaign with
1 and with all workers, and the mean / worst computing time of one control period against
its real-time budget (0.2 s for ENGINE; 1/FSAMPLE for ONESHOT).

    .venv/bin/python benchmarks/bench_run.py [--strategies one-shot,adaptive] [--campaign N]

Targets (2-core machine): full cycle < 3 s (one-shot, gain scheduling), < 10 s (adaptive);
the preparation (step tests and identification, tuken.ident) is reported separately.
"""
from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("TQDM_DISABLE", "1")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--strategies", default="one-shot,one-shot-cancel,gain-scheduling,adaptive,fixed")
    ap.add_argument("--campaign", type=int, default=10, help="runs in the campaign benchmark (0: skip)")
    ap.add_argument("--campaign-strategy", default="adaptive")
    args = ap.parse_args()
    from tuken.run import campaign, run_cycle

    print(f"load average {os.getloadavg()[0]:.2f} (measure on a quiet machine)")
    print(f"{'strategy':<18}{'prepare s':>10}{'cycle s':>9}{'step mean ms':>14}{'step max ms':>13}"
          f"{'budget ms':>11}  verdict")
    for name in args.strategies.split(","):
        r = run_cycle(name, seed=0, progress=False)
        t = r.timings
        print(f"{name:<18}{t['prepare']:>10.2f}{t['cycle']:>9.2f}{1e3 * t['step_mean']:>14.3f}"
              f"{1e3 * t['step_max']:>13.3f}{1e3 * t['period']:>11.0f}  {r.verdict}"
              + ("" if r.completed else f" (stopped: {r.abort_reason})"))
    if args.campaign:
        for w in (1, os.cpu_count() or 1):
            t0 = time.perf_counter()
            c = campaign(args.campaign_strategy, n=args.campaign, seed=0, workers=w, progress=False)
            print(f"campaign {args.campaign_strategy} n={args.campaign} workers={w}: "
                  f"{time.perf_counter() - t0:.1f} s, {c.n_valid}/{c.n} valid")


if __name__ == "__main__":
    main()
