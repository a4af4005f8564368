"""``python -m tuken campaign``: n seeded transient tests of one strategy (Tables 6.5-6.13)."""
from __future__ import annotations

import argparse
import json

from ..strategies import STRATEGY_NAMES
from .run import add_cell_flag, add_strategy_flags


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "campaign", help="run n seeded cycles of a strategy and tabulate the regression statistics",
        description="Run n transient tests (seeds seed..seed+n-1) over the machine's cores, print the "
                    "Table 6.5-style mean and standard deviation of every regression item and the number "
                    "of valid tests; with --compare, Student's t-tests (Eqs 6.21-6.22) against a second "
                    "strategy's campaign.")
    p.add_argument("--strategy", choices=STRATEGY_NAMES, default="one-shot")
    p.add_argument("-n", type=int, default=10, help="number of runs (default 10, as Chapter 6)")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    add_cell_flag(p)
    add_strategy_flags(p)
    p.add_argument("--prefilter", type=float, default=None, metavar="RAD_S",
                   help="analog torque prefilter bandwidth of the cell")
    p.add_argument("--compare", choices=STRATEGY_NAMES, default=None,
                   help="also run this strategy and t-test the two campaigns (10 %% level)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="run only the first S seconds of the cycle")
    p.add_argument("--out", metavar="DIR", default=None, help="write campaign.json (and plots) to DIR")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--save-results", action="store_true",
                   help="store the campaign in the book's results cache "
                        "(tuken/data/results/campaign_<strategy>[_<variant>][_prefilter<x>][_identified].json; full cycle only)")
    p.set_defaults(func=main)
    return p


def main(args) -> int:
    try:
        return _main(args)
    except (RuntimeError, ValueError) as exc:   # e.g. no simulated cell; bad option
        import sys
        print(f"error: {exc}", file=sys.stderr)
        return 1


def _check_out(path: str) -> None:
    import os
    if not path.strip():
        raise ValueError("--out: empty directory name")
    if os.path.exists(path) and not os.path.isdir(path):
        raise ValueError(f"--out {path}: exists and is not a directory")
    parent = path if os.path.isdir(path) else os.path.dirname(os.path.abspath(path))
    while parent and not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent) or not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"--out {path}: {parent} is not a writable directory")


def _main(args) -> int:
    from ..run import campaign
    from .run import cell_options, reference_cycle, strategy_options

    if args.n < 2:
        raise ValueError("-n must be at least 2 for a standard deviation")
    from .run import check_seed
    check_seed(args.seed)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be at least 1, got {args.workers}")
    if args.out is not None:
        _check_out(args.out)      # before the campaign, not after it
    opts = cell_options(args)
    cyc = reference_cycle(args)
    show = not args.json
    sopts = strategy_options(args)
    if getattr(args, "save_results", False):
        from ..run import campaign_variant
        campaign_variant(sopts)       # ValueError for a configuration the cache does not hold
    a = campaign(args.strategy, n=args.n, seed=args.seed, workers=args.workers, cycle=cyc,
                 cell_options=opts, strategy_options=sopts, progress=show)
    b = None
    if args.compare:
        b = campaign(args.compare, n=args.n, seed=args.seed, workers=args.workers, cycle=cyc,
                     cell_options=opts, progress=show)
    rows = a.compare(b) if b is not None else []
    if getattr(args, "save_results", False):
        if args.duration is not None:
            raise ValueError("--save-results stores full-cycle campaigns only (drop --duration)")
        from ..run import save_campaign_results
        for c in (a, b):
            if c is not None:
                path = save_campaign_results(c, prefilter=args.prefilter, cell_options=opts,
                                            strategy_options=sopts if c is a else None)
                if show:
                    print(f"results saved to {path}")
    if args.out:
        from pathlib import Path

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        d = Path(args.out)
        d.mkdir(parents=True, exist_ok=True)
        doc = {"a": a.as_dict(), "b": b.as_dict() if b else None,
               "t_tests": [r.__dict__ for r in rows]}
        (d / "campaign.json").write_text(json.dumps(doc, indent=2))
        fig = a.plot()
        fig.savefig(d / f"campaign_{a.strategy}.png", dpi=110)
        plt.close(fig)
    failed = [(c.strategy, seed, why) for c in (a, b) if c is not None for seed, why in c.failed]
    code = 0
    if failed:
        import sys
        s0, seed0, why0 = failed[0]
        print(f"error: {len(failed)} of {a.n + (b.n if b else 0)} runs failed (first: {s0} seed {seed0}: {why0}); "
              f"the campaign is incomplete -- resume: run the same command again", file=sys.stderr)
        code = EXIT_TASKS_FAILED
    if args.json:
        out = {"campaign": a.as_dict()}
        if b is not None:
            out["compare"] = b.as_dict()
            out["t_tests"] = [dict(r.__dict__) for r in rows]
        print(json.dumps(out, indent=2))
        return code
    print(a.table())
    for r in a.runs:
        print(f"  seed {r.seed}: {r.verdict}" + ("" if r.valid else f" ({'; '.join(r.reasons[:2])})"))
    print(f"wall time {a.wall_s:.1f} s on {a.workers} workers")
    if b is not None:
        print()
        print(b.table())
        print()
        print(f"t-tests {a.strategy} (a) vs {b.strategy} (b), 10 % level (Eqs 6.21-6.22):")
        for r in rows:
            sig = f"significant, closer to ideal: {r.closer_to_ideal}" if r.significant else "not significant"
            print(f"  {r.quantity:<7}{r.statistic:<4} a={r.mean_a:9.4g} b={r.mean_b:9.4g} "
                  f"t={r.t:6.2f} p={r.p_value:.3f}  {sig}")
    return code


#: exit code of a campaign in which some runs failed (a dead, stopped or lost worker; an error)
EXIT_TASKS_FAILED = 5
