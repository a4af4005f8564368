"""``python -m tuken identify``: the one-shot step tests on the simulated cell (Tables 6.1-6.4).

Runs ``START`` and ``IDENT`` on :class:`tuken.hardware.SimulatedTestCell` and identifies
both records with ``tuken.ident.identify_step`` (all six models).  Prints the candidates
in the layout of Tables 6.1/6.3 (parameters) and 6.2/6.4 (poles and zeros), or with
``--json`` a document with, for ``throttle`` and ``speed``, the selected candidate and
every candidate (model, delay_s, num, den, sse, damping, natural_frequency).
"""
from __future__ import annotations

import json
import math
import sys

__all__ = ["add_parser", "main", "run_identification", "SPEED_RANGE_RPM"]

#: base speeds the step tests accept (rpm): idle 1200 in IDENT; the throttle test runs
#: 100 rpm above the base, the speed test steps down to it
SPEED_RANGE_RPM = (800.0, 2100.0)


def add_parser(subparsers):
    p = subparsers.add_parser("identify", help="run the one-shot step tests on the simulated cell (Tables 6.1-6.4)",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("--prefilter", type=float, default=1.45, help="torque prefilter bandwidth, rad/s (1.45, 6.5, ...)")
    p.add_argument("--seed", type=int, default=0, help="noise seed")
    p.add_argument("--speed", type=float, default=1200.0, help="base speed, rpm (IDENT: 1200)")
    p.add_argument("--no-turbo", action="store_true", help="turbocharger removed (Section 6.6)")
    p.add_argument("--config", choices=("listing", "robust"), default="listing",
                   help="the configuration whose estimator identifies the records: listing (default: pmf-1991, "
                        "IDENT/parest/tmodel1-6 to the letter) or robust (pmf)")
    p.add_argument("--method", default=None, choices=("pmf", "pmf-1991", "srivc"),
                   help="identification method of tuken.ident.identify_step instead of the configuration's")
    p.add_argument("--criterion", default=None, choices=("sse", "bic", "aicc", "aic", "yic"),
                   help="selection among the six models instead of the configuration's: sse (the listing's "
                        "least SSE), bic, aicc, aic or yic")
    p.add_argument("--cell", choices=("physical", "identified"), default="physical",
                   help="simulated cell: the physical model (default) or the dissertation's identified models")
    p.add_argument("--json", action="store_true", help="print JSON instead of tables")
    p.set_defaults(func=main)
    return p


def _cand(c) -> dict:
    fin = lambda v: None if v is None or not math.isfinite(v) else float(v)   # noqa: E731
    return {"model": int(c.model), "delay_s": float(c.delay_s), "num": [float(v) for v in c.num],
            "den": [float(v) for v in c.den], "sse": fin(c.sse),
            "damping": None if c.damping is None else fin(c.damping),
            "natural_frequency": None if c.natural_frequency is None else fin(c.natural_frequency)}


def run_identification(prefilter: float = 1.45, seed: int = 0, speed_rpm: float = 1200.0, turbocharged: bool = True,
                       method: str | None = None, cell: str = "physical", config: str = "listing",
                       criterion: str | None = None):
    """Run the step tests and identify them; returns ``{"throttle": res, "speed": res}``.
    ``cell``: ``"physical"`` or ``"identified"`` (``SimulatedTestCell(model=...)``); ``method``:
    the estimator (default: ``config``'s, :mod:`tuken.strategies.config`); ``criterion``: the
    selection rule of :func:`tuken.ident.identify_step` instead of the configuration's."""
    from tuken.hardware import SafetyStop, SimulatedTestCell
    from tuken.ident import identify_step
    from tuken.strategies import get_config

    method, ident_opts = get_config(config).identification(method)
    if criterion is not None:
        ident_opts = {**ident_opts, "criterion": criterion}

    from .run import check_prefilter
    check_prefilter(prefilter)
    lo, hi = SPEED_RANGE_RPM
    if not (math.isfinite(speed_rpm) and lo <= speed_rpm <= hi):
        raise ValueError(f"--speed must be a base speed of {lo:g} to {hi:g} rpm (IDENT: 1200; the throttle "
                         f"test runs 100 rpm above it, within the dynamometer's 2300 rpm), got {speed_rpm:g}")
    try:
        with SimulatedTestCell(prefilter_rad_s=prefilter, seed=seed, turbocharged=turbocharged,
                               model=cell) as tc:
            tc.startup()
            rt, rs = tc.step_tests(100, 100, speed_rpm=speed_rpm)
    except SafetyStop as exc:
        raise RuntimeError(f"the step tests stopped the cell safely: {exc}") from None
    return {"throttle": identify_step(rt.y, rt.amplitude, step_index=rt.step_index, h=rt.h, method=method,
                                      **ident_opts),
            "speed": identify_step(rs.y, rs.amplitude, step_index=rs.step_index, h=rs.h, method=method,
                                   **ident_opts)}


_CRITERION_NAMES = {"sse": "minimum SSE", "bic": "minimum BIC", "aicc": "minimum AICc", "aic": "minimum AIC",
                    "yic": "minimum YIC"}


def _table(name: str, delay_name: str, res) -> str:
    lines = [f"{name}", f"{'Case':>4} {'n':>2} {delay_name:>5} {'a1':>8} {'a2':>8} {'a3':>8} {'b1':>8} {'b2':>8} "
             f"{'b3':>8} {'SSE':>9}"]
    for c in res.candidates:
        a = list(c.den[1:]) + [None] * (3 - (len(c.den) - 1))
        b = list(c.num) + [None] * (3 - len(c.num))
        f = lambda v: f"{v:8.2f}" if v is not None else f"{'-':>8}"   # noqa: E731
        mark = "*" if res.best is not None and c.model == res.best.model else " "
        lines.append(f"{c.model:>3}{mark} {len(c.den) - 1:>2} {c.delay_s:5.2f} {f(a[0])} {f(a[1])} {f(a[2])} "
                     f"{f(b[0])} {f(b[1])} {f(b[2])} {c.sse:9.0f}")
    lines.append(f"  * selected ({_CRITERION_NAMES.get(res.criterion, res.criterion)})")
    lines.append("")
    lines.append(f"{'Case':>4}  {'pole locations':40s} {'zero locations'}")
    for c in res.candidates:
        fmt = lambda zs: ", ".join(f"{z.real:.2f}" if abs(z.imag) < 1e-9 else f"{z.real:.2f}{z.imag:+.2f}j"   # noqa
                                   for z in zs if z.imag >= -1e-9) or "-"
        lines.append(f"{c.model:>4}  {fmt(c.poles):40s} {fmt(c.zeros)}")
    return "\n".join(lines)


def main(args) -> int:
    cell = getattr(args, "cell", "physical")
    from .run import check_seed
    check_seed(args.seed)
    config = getattr(args, "config", "listing")
    from tuken.strategies import get_config
    method = get_config(config).identification(getattr(args, "method", None))[0]
    try:
        out = run_identification(args.prefilter, args.seed, args.speed, not args.no_turbo, method, cell, config,
                                 getattr(args, "criterion", None))
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        criterion = getattr(args, "criterion", None) or get_config(config).identification(method)[1].get(
            "criterion", "sse")
        doc = {"prefilter_rad_s": args.prefilter, "seed": args.seed, "cell": cell, "config": config,
               "estimator": method, "method": method, "criterion": criterion}
        for k, res in out.items():
            doc[k] = {"selected": None if res.best is None else _cand(res.best),
                      "candidates": [_cand(c) for c in res.candidates]}
        json.dump(doc, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(f"simulated cell ({cell}), prefilter {args.prefilter} rad/s, seed {args.seed}; estimator {method} "
              f"({config} configuration)")
        print(_table("Throttle-load torque system (as Tables 6.1/6.2)", "T_f", out["throttle"]))
        print()
        print(_table("Reference speed-load torque system (as Tables 6.3/6.4)", "T_d", out["speed"]))
    return 0
