"""``python -m tuken cycle``: summary of the reference cycle, and Figure 5.1."""
from __future__ import annotations

import argparse
import json


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("cycle", help="summarise the EPA heavy-duty transient cycle (Figure 5.1)",
                              description="Load the normalised schedule, denormalise it for the John Deere "
                                          "4276T engine and print a summary; optionally save Figure 5.1.")
    p.add_argument("--schedule", metavar="FILE", default=None,
                   help="a schedule file (project CSV or a copy of the CFR table); default: the shipped reconstruction")
    p.add_argument("--motoring", choices=("listing", "epa"), default="listing",
                   help="closed-rack motoring torque rule (default: the listing's -20 ft-lb); epa: interpolated "
                        "between the motoring torques at idle and rated speed (give --motoring-torques)")
    p.add_argument("--motoring-torques", metavar="IDLE,RATED", default=None,
                   help="with --motoring epa: the engine's motoring torques at idle and rated speed (ft-lb, "
                        "negative; the dissertation does not state them), e.g. --motoring-torques=-20,-45")
    p.add_argument("--plot", metavar="PNG", default=None, help="save the normalised and engine-unit trajectories")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=main)
    return p


_FORMATS = (".png", ".pdf", ".svg", ".jpg", ".jpeg")


def _plot_path(path: str) -> str:
    """The figure file of ``--plot``, checked before any work (the name printed is the file written)."""
    import os
    if not path.strip():
        raise ValueError("--plot: empty file name")
    if os.path.isdir(path):
        raise ValueError(f"--plot {path}: is a directory; give a file name such as {os.path.join(path, 'fig51.png')}")
    root, ext = os.path.splitext(path)
    if ext.lower() not in _FORMATS:
        raise ValueError(f"--plot {path}: the file name must end in one of {', '.join(_FORMATS)}")
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent) or not os.access(parent, os.W_OK):
        raise ValueError(f"--plot {path}: {parent} is not a writable directory")
    return path


def main(args) -> int:
    from .. import reference
    from ..cycle import JOHN_DEERE_4276T, denormalize, load_schedule

    plot_path = _plot_path(args.plot) if args.plot is not None else None
    engine = JOHN_DEERE_4276T
    mt = getattr(args, "motoring_torques", None)
    if args.motoring == "epa":
        if mt is None:
            raise ValueError("--motoring epa needs --motoring-torques IDLE,RATED (ft-lb): the dissertation gives "
                             "no motoring torques at idle and rated speed for the John Deere 4276T")
        try:
            idle, rated = (float(v) for v in mt.split(","))
        except ValueError:
            raise ValueError(f"--motoring-torques {mt!r}: expected two numbers IDLE,RATED (ft-lb)") from None
        import math
        if not all(math.isfinite(v) and -500.0 <= v <= 0.0 for v in (idle, rated)):
            raise ValueError(f"--motoring-torques {mt!r}: motoring torques are -500..0 ft-lb")
        import dataclasses
        engine = dataclasses.replace(engine, motoring_idle_ftlb=idle, motoring_rated_ftlb=rated)
    elif mt is not None:
        raise ValueError("--motoring-torques applies to --motoring epa only")
    schedule = load_schedule(args.schedule)
    cycle = denormalize(schedule, engine, motoring=args.motoring)
    s = schedule.summary()
    c = cycle.summary()
    out = {
        "source": s["source"],
        "records": s["records"],
        "duration_s": s["duration_s"],
        "motoring_records": s["motoring_records"],
        "idle_records": s["idle_records"],
        "speed_pct_range": s["speed_pct_range"],
        "engine": c["engine"],
        "speed_rpm_range": c["speed_rpm_range"],
        "torque_ftlb_range": c["torque_ftlb_range"],
        "reference_work_bhp_hr": round(c["reference_work_bhp_hr"], 4),
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print("EPA heavy-duty transient cycle")
        print(f"  schedule          {out['source']}")
        print(f"  records           {out['records']} (one per second, {out['duration_s']:.0f} s)")
        print(f"  motoring records  {out['motoring_records']}")
        print(f"  idle records      {out['idle_records']}")
        print(f"  speed             {s['speed_pct_range'][0]:.2f} .. {s['speed_pct_range'][1]:.2f} %")
        print(f"engine: {out['engine']}")
        print(f"  speed             {c['speed_rpm_range'][0]:.1f} .. {c['speed_rpm_range'][1]:.1f} rpm")
        print(f"  torque            {c['torque_ftlb_range'][0]:.1f} .. {c['torque_ftlb_range'][1]:.1f} ft-lb")
        printed = reference.claim("reference_work_bhp_hr")
        print(f"  reference work    {c['reference_work_bhp_hr']:.3f} bhp-hr "
              f"(printed in Section 5.1: {printed:g} bhp-hr)")
    if plot_path is not None:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(2, 2, figsize=(12, 6), sharex=True)
        schedule.plot(ax=axes[:, 0])
        cycle_fig_axes = axes[:, 1]
        cycle_fig_axes[0].plot(cycle.time_s, cycle.speed_rpm, lw=0.8)
        cycle_fig_axes[0].set_ylabel("speed (rpm)")
        cycle_fig_axes[1].plot(cycle.time_s, cycle.torque_ftlb, lw=0.8, color="C1")
        cycle_fig_axes[1].set_ylabel("engine torque (ft-lb)")
        cycle_fig_axes[1].set_xlabel("time (s)")
        cycle_fig_axes[0].set_title(cycle.engine.name)
        fig.tight_layout()
        fig.savefig(plot_path, dpi=120)
        plt.close(fig)
        if not args.json:
            print(f"figure written to {plot_path}")
    return 0
