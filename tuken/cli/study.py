"""``python -m tuken study``: a plant-variation study of several strategies (beyond Section 6.6).

Example::

    python -m tuken study --strategies one-shot,fixed,gain-scheduling \\
        --vary delay=0.3:0.6:7 gain=0.7:1.4:7 --seeds 20 --out runs/study
    python -m tuken study ... --scheduler tcp://host:8786      # on a Dask cluster

Every argument is checked before any run; a bad one gives a one-line error naming it.
"""
from __future__ import annotations

import argparse
import math
import sys

from ..strategies import STRATEGY_NAMES


def add_parser(subparsers) -> argparse.ArgumentParser:
    from ..study import PARAMETERS
    names = ", ".join(f"{p.name} ({p.unit})" if p.unit else p.name for p in PARAMETERS.values())
    p = subparsers.add_parser(
        "study", help="valid-test rate of strategies over a grid or random sample of cell parameters",
        description="Run every strategy at every point of a grid (--vary) or random sample (--sample) of "
                    "simulated-cell parameters, each point with --seeds seeded full cycles; write one row per "
                    f"cycle to DIR/study.csv and valid-rate maps to DIR/study.png. Parameters: {names}. "
                    "Re-running on the same --out skips the cycles already done.")
    p.add_argument("--strategies", default="one-shot,gain-scheduling,fixed",
                   help=f"comma-separated, from {','.join(STRATEGY_NAMES)} (default one-shot,gain-scheduling,fixed)")
    p.add_argument("--vary", nargs="+", metavar="NAME=SPEC", default=None,
                   help="grid axes: NAME=LO:HI:N (N values from LO to HI) or NAME=V1,V2,...; with --sample, "
                        "NAME=LO:HI ranges to draw from")
    p.add_argument("--sample", type=int, default=None, metavar="N",
                   help="draw N random points in the --vary ranges instead of a grid")
    p.add_argument("--sample-seed", type=int, default=0, help="seed of the random sample (default 0)")
    p.add_argument("--seeds", type=int, default=3, help="seeded cycles per point and strategy (default 3)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="run only the first S seconds of the cycle (>= 60; a quick look, not a valid test)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on a Dask cluster (e.g. tcp://host:8786; needs pip install tuken[cluster])")
    p.add_argument("--connect-timeout", type=float, default=10.0, metavar="S",
                   help="seconds to wait for the --scheduler to answer (default 10)")
    p.add_argument("--lost-after", type=float, default=None, metavar="S",
                   help="declare a worker lost when it reports no progress for S seconds (default 30; local "
                        "workers report every second); its cycle fails and the study exits 5")
    p.add_argument("--out", metavar="DIR", required=True, help="directory of study.csv, study.json, study.png")
    p.add_argument("--no-plot", action="store_true", help="do not write study.png")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=main)
    return p


def _fail(msg: str) -> int:
    print(f"error: {msg}", file=sys.stderr)
    return 1


def parse_vary(specs, sample: bool) -> dict:
    """``["delay=0.3:0.6:7", "turbo=0,1"]`` -> ``{"delay": [0.3, ..., 0.6], "turbo": [0, 1]}``
    (with ``sample``: ``{"delay": (0.3, 0.6)}``).  Raises ValueError naming the bad spec."""
    import numpy as np

    from ..study import PARAMETERS
    out = {}
    for spec in specs:
        name, eq, val = spec.partition("=")
        if not eq or not name or not val:
            raise ValueError(f"--vary {spec!r}: expected NAME=LO:HI:N or NAME=V1,V2,...")
        if name not in PARAMETERS:
            raise ValueError(f"--vary {spec!r}: unknown parameter {name!r}; choose from {', '.join(PARAMETERS)}")
        if name in out:
            raise ValueError(f"--vary {spec!r}: {name} is given twice")
        try:
            if ":" in val:
                parts = val.split(":")
                if sample:
                    if len(parts) != 2:
                        raise ValueError
                    lo, hi = float(parts[0]), float(parts[1])
                    if not lo < hi:
                        raise ValueError
                    out[name] = (lo, hi)
                    continue
                if len(parts) != 3:
                    raise ValueError
                lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
                if n < 1 or (n > 1 and not lo < hi) or n > 1000:
                    raise ValueError
                vals = np.linspace(lo, hi, n).tolist()
            else:
                if sample:
                    raise ValueError
                vals = [float(v) for v in val.split(",")]
        except ValueError:
            form = "NAME=LO:HI with LO < HI" if sample else "NAME=LO:HI:N (LO < HI, 1 <= N <= 1000) or NAME=V1,V2,..."
            raise ValueError(f"--vary {spec!r}: expected {form}") from None
        if len(set(vals)) != len(vals):
            raise ValueError(f"--vary {spec!r}: a value is given twice")
        out[name] = vals
    return out


def main(args) -> int:
    from pathlib import Path

    from ..study import cell_options, grid, random_points, study
    # ---- every argument checked before any work
    strategies = [s.strip() for s in args.strategies.split(",")]
    for s in strategies:
        if s not in STRATEGY_NAMES:
            return _fail(f"--strategies: unknown strategy {s!r}; choose from {', '.join(STRATEGY_NAMES)}")
    if len(set(strategies)) != len(strategies):
        return _fail("--strategies: a strategy is named twice")
    if args.sample_seed < 0:
        return _fail(f"--sample-seed must be a non-negative integer (numpy seeds), got {args.sample_seed}")
    if args.seeds < 1 or args.seeds > 10000:
        return _fail(f"--seeds must lie in 1..10000, got {args.seeds}")
    if args.workers is not None and args.workers < 1:
        return _fail(f"--workers must be at least 1, got {args.workers}")
    if not args.connect_timeout > 0:
        return _fail(f"--connect-timeout must be positive, got {args.connect_timeout}")
    if args.workers is not None and args.scheduler:
        return _fail("--workers and --scheduler exclude each other (the cluster has its own workers)")
    if args.sample is not None and args.sample < 1:
        return _fail(f"--sample must be at least 1, got {args.sample}")
    if args.sample is not None and not args.vary:
        return _fail("--sample needs --vary ranges NAME=LO:HI")
    if args.lost_after is not None and not (math.isfinite(args.lost_after) and 1 < args.lost_after <= 86400):
        return _fail(f"--lost-after must lie in 1..86400 s (more than the 1-s heartbeat), got {args.lost_after:g}")
    if args.duration is not None and not 60 <= args.duration <= 1199:
        return _fail(f"--duration must lie in 60..1199 s, got {args.duration:g}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        return _fail(f"--out {out}: exists and is not a directory")
    if (out / "study.json").exists() or (out / "study.csv").exists():
        from ..study import _read_meta, _read_rows
        try:                                  # a bad table or description: before any work
            if (out / "study.json").exists():
                _read_meta(out / "study.json")
            if (out / "study.csv").exists():
                _read_rows(out / "study.csv")
        except (ValueError, OSError) as exc:
            return _fail(str(exc))
    try:
        vary = parse_vary(args.vary or [], sample=args.sample is not None)
        points = (random_points(args.sample, vary, seed=args.sample_seed) if args.sample is not None
                  else grid(**vary))
        for pt in points:
            cell_options(pt)
    except ValueError as exc:
        msg = str(exc)
        return _fail(msg if msg.startswith("--vary") else f"--vary: {msg}")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        return _fail(f"--out {out}: cannot write there ({exc.strerror or exc})")
    client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            return _fail("--scheduler needs dask's distributed package (pip install tuken[cluster])")
        try:
            client = Client(args.scheduler, timeout=f"{args.connect_timeout}s")
        except (OSError, TimeoutError, ValueError) as exc:
            return _fail(f"--scheduler {args.scheduler}: cannot connect ({exc})")
    from ..cycle import denormalize
    cycle = denormalize()
    if args.duration is not None:
        cycle = cycle.segment(0, args.duration + 1)
    # ---- the study
    try:
        res = study(strategies, points, seeds=args.seeds, cycle=cycle, out=out, executor=client,
                    workers=args.workers, progress=not args.no_progress, lost_after_s=args.lost_after)
    except ValueError as exc:
        return _fail(str(exc))
    finally:
        if client is not None:
            try:
                client.close(timeout=5)
            except Exception:          # a lost scheduler: nothing to close
                pass
    print(res.summary())
    print(f"{res.meta['n_run']} cycles run, {res.meta['n_resumed']} already done; wall time "
          f"{res.meta['wall_s']:.1f} s; table {out / 'study.csv'}")
    if not args.no_plot and res.vary:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig = res.plot()
        fig.savefig(out / "study.png", dpi=110, bbox_inches="tight")
        plt.close(fig)
        print(f"maps {out / 'study.png'}")
    nf, nl = res.meta.get("n_failed", 0), res.meta.get("n_lost", 0)
    if nf:
        print(f"error: {nf} of {res.meta['n_run']} cycles failed ({nl} lost: a dead, stopped or lost worker or "
              f"scheduler); the rows done are kept in {out / 'study.csv'}; resume: run the same command again "
              f"with --out {out} (only the failed and missing cycles run)", file=sys.stderr)
        return EXIT_TASKS_FAILED
    return 0


#: exit code of a study or campaign in which some cycles failed (lost worker or scheduler, error)
EXIT_TASKS_FAILED = 5
