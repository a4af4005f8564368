"""``python -m tuken run``: one transient test on the simulated cell (the main job)."""
from __future__ import annotations

import argparse
import json
import math

from ..strategies import STRATEGY_NAMES

CELLS = ("physical", "identified", "emulated")
#: plausible range of the analog torque prefilter (rad/s): the cell samples at 50 Hz
PREFILTER_RANGE = (0.1, 50.0)


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "run", help="run the EPA transient cycle under a control strategy and validate it",
        description="Prepare a control strategy on the simulated engine-dynamometer cell (step tests, "
                    "identification, design), run the 1199-s EPA heavy-duty transient cycle, and print the "
                    "Table 5.1 validation (value, limit, pass/fail per regression item and the verdict).")
    p.add_argument("--strategy", choices=STRATEGY_NAMES, default="one-shot",
                   help="control strategy (default: one-shot, Section 6.1)")
    p.add_argument("--prefilter", type=float, default=None, metavar="RAD_S",
                   help="analog torque prefilter bandwidth of the cell (1.45 default; 6.5 for Section 6.6)")
    p.add_argument("--seed", type=int, default=0, help="seed of the simulated cell (default 0)")
    add_cell_flag(p, emulated=True)
    add_strategy_flags(p)
    p.add_argument("--out", metavar="DIR", default=None,
                   help="a new directory for the run: journal.jsonl (every sample, command and trip) and "
                        "seconds.csv (the per-second records) are written as the run goes, status.json says "
                        "where and why it ended; then run.csv, control.csv, run.json and run.png")
    p.add_argument("--speedup", type=float, default=None, metavar="K",
                   help="pace the cell at K times real time (default: as fast as possible)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="run only the first S seconds of the cycle (a quick look; not a valid test length)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=main)
    return p


def add_cell_flag(p, emulated: bool = False) -> None:
    """``--cell``: which simulated cell (and, for ``run``, ``emulated``: the physical cell behind the
    real serial driver)."""
    choices = CELLS if emulated else CELLS[:2]
    p.add_argument("--cell", choices=choices, default="physical",
                   help="physical: the simulated cell of Chapter 3 (default); identified: the cell built from "
                        "the dissertation's identified models (Tables 6.8-6.9, Eqs 6.23-6.24)"
                        + ("; emulated: the physical cell behind the real serial driver over a pseudo-terminal "
                           "to the actuator drive, which runs in its own process and closes the rack if this "
                           "process dies" if emulated else ""))


def add_strategy_flags(p) -> None:
    p.add_argument("--config", choices=("listing", "robust"), default=None,
                   help="one-shot, gain scheduling, re-identified fixed: the listing's configuration (default: "
                        "estimator pmf-1991 as IDENT/parest/tmodel1-6, tau 0.30 s, its observer rule, all six "
                        "models) or 'robust' (estimator pmf, tau 0.25 s, observer search, model 2)")
    p.add_argument("--fixed-model", choices=("engine", "nominal-cell", "eq4.35"), default=None,
                   help="fixed: which stand-in for the controller of Tuken et al. [1] (Section 6.5): engine "
                        "(default: PROGRAM ENGINE's safe controller with the listing's constants), nominal-cell "
                        "(re-identified on the nominal cell with --config's estimator) or eq4.35 (ONESHOT's "
                        "design from Eq 4.35)")
    p.add_argument("--fsample", type=int, default=None, metavar="HZ",
                   help="one-shot strategies: control rate instead of the listing's KDEL/FSAMPLE table "
                        "(finding S18)")
    p.add_argument("--serial-loss", action="store_true",
                   help="adaptive regulator: Table 6.12's conditions -- the cell loses actuator commands "
                        "below 5 counts and the regulator holds them (Section 5.6)")


def strategy_options(args) -> dict:
    opts = {}
    fixed_model = getattr(args, "fixed_model", None)
    if fixed_model is not None:
        if args.strategy != "fixed":
            raise ValueError("--fixed-model applies to the fixed strategy only")
        if fixed_model != "engine":
            opts["model"] = fixed_model
    if getattr(args, "config", None) not in (None, "listing"):
        if args.strategy == "adaptive":
            raise ValueError("--config applies to the one-shot, gain-scheduling and fixed strategies")
        if args.strategy == "fixed" and fixed_model in (None, "engine"):
            raise ValueError("--config applies to the fixed strategy with --fixed-model nominal-cell or eq4.35 "
                             "(ENGINE's safe controller designs nothing)")
        opts["config"] = args.config
    if getattr(args, "fsample", None) is not None:
        if args.strategy not in ("one-shot", "one-shot-cancel"):
            raise ValueError("--fsample applies to the one-shot strategies only")
        opts["fsample"] = args.fsample
    if getattr(args, "serial_loss", False):
        if args.strategy != "adaptive":
            raise ValueError("--serial-loss applies to the adaptive regulator only")
        opts["serial_loss"] = True
    return opts


def check_prefilter(value, name: str = "--prefilter") -> float:
    """A prefilter bandwidth in :data:`PREFILTER_RANGE` rad/s, else a one-line ValueError."""
    lo, hi = PREFILTER_RANGE
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ValueError(f"{name} must be a bandwidth of {lo:g} to {hi:g} rad/s (1.45 and 6.5 in the "
                         f"dissertation), got {value:g}")
    return float(value)


def cell_options(args) -> dict:
    opts = {}
    if args.prefilter is not None:
        opts["prefilter"] = check_prefilter(args.prefilter)
    sp = getattr(args, "speedup", None)
    if sp is not None:
        if not (math.isfinite(sp) and sp > 0):
            raise ValueError(f"--speedup must be a positive factor, got {sp:g}")
        opts["speedup"] = float(sp)
    if getattr(args, "cell", "physical") == "identified":
        opts["model"] = "identified"
    return opts


def min_duration(cycle) -> int:
    """Shortest ``--duration`` (s) whose reference can be validated: the cycle starts idle,
    and a regression on a constant reference is undefined (Table 5.1)."""
    from ..epa import validate
    for d in range(10, len(cycle)):
        seg = cycle.segment(0, d + 1)
        try:
            validate(seg, seg, "1991-hot")
        except ValueError:
            continue
        return d
    return len(cycle) - 1


def reference_cycle(args):
    from ..cycle import denormalize
    cycle = denormalize()
    if args.duration is not None:
        d = args.duration
        lo = min_duration(cycle)
        if not (math.isfinite(d) and lo <= d <= len(cycle)):
            raise ValueError(f"--duration must be {lo} to {len(cycle)} s (the first {lo} s of the cycle are "
                             f"idle and cannot be validated), got {d:g}")
        if d < len(cycle):
            cycle = cycle.segment(0, d + 1)
    return cycle


def check_seed(value, name: str = "--seed") -> int:
    """A seed for numpy's generators: a non-negative integer, else a one-line ValueError naming ``name``."""
    if isinstance(value, bool) or int(value) != value or value < 0:
        raise ValueError(f"{name} must be a non-negative integer (numpy seeds), got {value}")
    return int(value)


def check_args(args) -> None:
    """Every range and --out, before any work (a one-line ValueError naming the argument)."""
    check_seed(args.seed)
    if args.out is not None:
        from ..hardware.journal import check_out_dir
        check_out_dir(args.out)


def main(args) -> int:
    try:
        return _main(args)
    except RuntimeError as exc:   # e.g. no simulated cell in this installation
        import sys
        print(f"error: {exc}", file=sys.stderr)
        return 1


def make_cell(args, cell_opts: dict, journal=None, strategy_opts=None):
    """The cell of ``--cell`` (None: let run_cycle build the default simulated cell)."""
    if args.cell in ("physical", "identified"):
        return None
    import os
    import tempfile

    from ..hardware.drive import drive_test_cell
    state = os.path.join(args.out if args.out else tempfile.mkdtemp(prefix="tuken-drive-"), "actuator_drive.jsonl")
    if (strategy_opts or {}).get("serial_loss"):
        raise ValueError("--serial-loss needs a simulated --cell (the emulated line does not lose commands)")
    return drive_test_cell(state, seed=args.seed, prefilter_rad_s=cell_opts.get("prefilter", 1.45),
                           journal=journal, speedup=cell_opts.get("speedup"))


#: exit codes of ``python -m tuken run`` (README, "Reliability")
EXIT_VALID, EXIT_ERROR, EXIT_USAGE, EXIT_INVALID, EXIT_UNSAFE = 0, 1, 2, 3, 4


def safe_state_of(run) -> dict:
    """How the cell was left: ``verified`` (rack closed, or the fuel cut verified; the dynamometer
    stopped), ``how`` and ``notes``; the safe stop's outcome when there was one.

    Parameters
    ----------
    run : tuken.run.CycleRun

    Returns
    -------
    dict
    """
    ss = (run.cell_info or {}).get("safe_state")
    if ss is None:
        return {"verified": True, "how": "shutdown (STOP: rack closed, dynamometer stopped)", "notes": []}
    how = ("rack closed" if ss.get("rack_closed") else
           "fuel shutoff read back cut, torque at motoring" if ss.get("fuel_cut_verified") else "not verified")
    return {**ss, "verified": bool(ss.get("verified")), "how": how}


def unsafe_line(safe: dict) -> str:
    """The first printed line of a run whose cell is not verified safe ('' otherwise)."""
    if safe.get("verified"):
        return ""
    return "STOPPED, CELL NOT VERIFIED SAFE (exit 4): " + ("; ".join(safe.get("notes") or []) or "no safe state")


def _main(args) -> int:
    from ..hardware.journal import RunRecord
    from ..run import run_cycle

    # every argument is checked before any work
    check_args(args)
    cyc = reference_cycle(args)
    copts = cell_options(args)
    sopts = strategy_options(args)
    rec = None
    if args.out:
        rec = RunRecord(args.out, meta={"strategy": args.strategy, "seed": args.seed, "cell": args.cell,
                                        "cycle_s": len(cyc)})
    try:
        journal = rec.journal if rec is not None else None
        cell = make_cell(args, copts, journal, sopts)
        if cell is None and journal is not None:
            copts["journal"] = journal
        progress = False if (args.no_progress or args.json) else None
        if cell is None:
            run = run_cycle(args.strategy, cycle=cyc, seed=args.seed, progress=progress, cell_options=copts,
                            strategy_options=sopts, record=rec)
        else:
            with cell:
                run = run_cycle(args.strategy, cell=cell, cycle=cyc, seed=args.seed, progress=progress,
                                strategy_options=sopts, record=rec)
    except BaseException as exc:
        if rec is not None and not rec.finished:
            rec.finish(False, f"run ended by {type(exc).__name__}: {exc}")
        raise
    safe = safe_state_of(run)
    loud = unsafe_line(safe)
    code = EXIT_UNSAFE if loud else (EXIT_VALID if run.valid else EXIT_INVALID)
    missing = []
    if rec is not None:
        missing = rec.write_outputs(run, safe)
        rec.finish(run.completed and not missing, run.abort_reason if not missing else
                   (run.abort_reason + "; " if run.abort_reason else "") + "outputs not written: "
                   + "; ".join(missing),
                   run.stopped_at_s, verdict=run.verdict, stop_text=run.stop_text,
                   cell_verified_safe=safe["verified"], safe_state=safe, exit_code=code if not missing
                   else max(code, EXIT_INVALID), missing=missing)
        if missing and code == EXIT_VALID:
            code = EXIT_INVALID
    if args.json:
        out = run.as_dict()
        out["prefilter_rad_s"] = args.prefilter
        out = {"cell_verified_safe": safe["verified"], "safe_state": safe, **out}
        if loud:
            import sys
            print(loud, file=sys.stderr)
        print(json.dumps(out, indent=2, default=str))
    else:
        if loud:
            print(loud)
        print(run.to_text())
        t = run.timings
        print(f"time: preparation {t.get('prepare', 0):.1f} s, cycle {t.get('cycle', 0):.1f} s")
        if args.out:
            if missing:
                print(f"outputs NOT complete in {args.out}: " + "; ".join(missing))
            else:
                print(f"run written to {args.out}")
    return code
