"""Issue 26 item 3, the full set: every strategy on both simulated cells and both prefilters,
``--seeds`` seeds each (default 50), on the fast and on the reference path.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/compare_paths.py [--seeds 50] [--workers 2]
        [--strategies one-shot,one-shot-cancel,gain-scheduling,fixed,adaptive] [--out compare.csv]

For each test (strategy, cell, prefilter, seed) both runs are made in one worker process and
compared by :func:`tuken.run._equivalence.differences` (same verdict and model selections,
regression items within 1e-9 relative on completed runs, same stop reason and a stop time
within one control period).  One line per test goes to ``--out``; the summary counts the
equivalent tests and lists every one that is not, with its differences (a near-tie of the
least-SSE search or an unstable loop amplifying a last-bit difference would show here).
Exit code 1 if any test differs.
"""
from __future__ import annotations

import argparse
import csv
import os
import sys
import time

os.environ.setdefault("TQDM_DISABLE", "1")


def _pair(job):
    strategy, cell, prefilter, seed = job
    from tuken.run._equivalence import compare_paths
    t0 = time.process_time()
    fast, ref, diff = compare_paths(strategy, seed, cell_options={"model": cell, "prefilter": prefilter})
    return dict(strategy=strategy, cell=cell, prefilter=prefilter, seed=seed, verdict=ref.verdict,
                completed=ref.completed, stopped_at_s=ref.stopped_at_s, fast_s=fast.timings["total"],
                ref_s=ref.timings["total"], cpu_s=time.process_time() - t0, differences=" | ".join(diff))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--strategies", default="one-shot,one-shot-cancel,gain-scheduling,fixed,adaptive")
    ap.add_argument("--cells", default="physical,identified")
    ap.add_argument("--prefilters", default="1.45,6.5")
    ap.add_argument("--out", default="compare_paths.csv")
    args = ap.parse_args()
    from tuken.pool import stream
    jobs = [(s, c, float(p), seed) for s in args.strategies.split(",") for c in args.cells.split(",")
            for p in args.prefilters.split(",") for seed in range(args.seeds)]
    print(f"{len(jobs)} tests on both paths, {args.workers} workers; load average {os.getloadavg()[0]:.2f}",
          flush=True)
    t0 = time.perf_counter()
    rows, bad = [], []
    with open(args.out, "w", newline="") as f:
        w = None
        for _i, row, err in stream(_pair, jobs, workers=args.workers, progress=False, desc="compare", unit="test"):
            if err is not None:
                row = dict(zip(("strategy", "cell", "prefilter", "seed"), jobs[_i]), differences=f"ERROR {err}")
            if w is None:
                w = csv.DictWriter(f, fieldnames=["strategy", "cell", "prefilter", "seed", "verdict", "completed",
                                                  "stopped_at_s", "fast_s", "ref_s", "cpu_s", "differences"],
                                   extrasaction="ignore")
                w.writeheader()
            w.writerow(row)
            f.flush()
            rows.append(row)
            if row.get("differences"):
                bad.append(row)
    wall = time.perf_counter() - t0
    print(f"{len(rows) - len(bad)}/{len(rows)} tests equivalent ({wall:.0f} s, load {os.getloadavg()[0]:.2f})")
    groups = {}
    for r in rows:
        k = (r["strategy"], r["cell"], r["prefilter"])
        g = groups.setdefault(k, [0, 0, 0])
        g[0] += 1
        g[1] += r.get("verdict") == "VALID"
        g[2] += not r.get("differences")
    for (s, c, p), (n, v, e) in sorted(groups.items()):
        print(f"  {s:<16}{c:<11}{p:>5}: {e}/{n} equivalent, {v} valid")
    for r in bad:
        print(f"DIFFERS {r['strategy']} {r['cell']} {r['prefilter']} seed {r['seed']}: {r['differences']}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
