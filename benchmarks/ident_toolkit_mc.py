"""Monte Carlo tables of tuken.ident.identify on CONTSID's demonstration systems.

Run: .venv/bin/python benchmarks/ident_toolkit_mc.py [n_rao_garnier=100] [n_step=50]
     .venv/bin/python benchmarks/ident_toolkit_mc.py structure [n_seeds=30] [n_seeds_delay_search=n_seeds]

``structure``: the structure-selection rates of every criterion on the benchmark-like records
of ``tests/test_ident_structure.py`` (PRBS, 1000 samples at h = 0.05 s, 15 dB white noise,
delays drawn from 0-1 s, truth simulated by scipy on a grid 50 times finer; plants (1,0),
(2,1), (3,1), (4,2)), ``structure="search", max_order=4``, with the delay known and searched
(0-1.2 s); every criterion is applied to the same candidates.  Writes
``ident_toolkit_mc_structure.json`` and a markdown table (``ident_toolkit_mc_structure.md``)
next to this script.

1. Rao-Garnier benchmark (4th-order denominator, 1st-order numerator), PRBS (10-bit
   maximum-length sequence, clock 5 samples, +-1), N = 4000, Ts = 0.01 s, SNR 10 dB,
   SRIVC with the automatic Poisson filter (``identify(u, y, 0.01, structure=(4, 1))``).
2. CONTSID step-with-delay demo 800/(s^2 + 4 s + 400) e^{-0.7 s}, unit step at 0.3 s,
   Ts = 0.01 s, 0-5 s (501 samples), SNR 15 dB, ``identify(u, y, 0.01, delay_s="search")``
   with every other setting at its default.

Prints truth, mean, Monte Carlo SD, the bias in standard errors of the mean, the median
SRIVC standard error and the converged count, and writes the same table as JSON next to this
script (``ident_toolkit_mc.json``).  The record set-ups are those of
``tests/test_ident_identify.py`` (which runs the same Monte Carlo as slow tests).
"""
import json
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
from test_ident_identify import RG_THETA, STEP_TRUE, H, rao_garnier_record, step_demo_record  # noqa: E402

from tuken.ident import identify  # noqa: E402


def table(name, labels, truth, est, se, conv, secs):
    n = len(est)
    mean, sd = est.mean(0), est.std(0, ddof=1)
    z = (mean - truth) / (sd / np.sqrt(n))
    print(f"\n{name}: {n} seeds, {secs:.1f} s per run")
    print(f"{'':>6} {'true':>10} {'mean':>12} {'SD':>10} {'bias/SEmean':>12} {'median SE':>10}")
    rows = []
    for i, lab in enumerate(labels):
        mse = float(np.median(se[:, i])) if se is not None else float("nan")
        print(f"{lab:>6} {truth[i]:>10.4g} {mean[i]:>12.6g} {sd[i]:>10.4g} {z[i]:>12.2f} {mse:>10.4g}")
        rows.append(dict(param=lab, true=float(truth[i]), mean=float(mean[i]), sd=float(sd[i]),
                         bias_in_se=float(z[i]), median_se=mse))
    print(f"converged: {int(np.sum(conv))}/{n}")
    return dict(name=name, seeds=n, rows=rows, converged=int(np.sum(conv)), seconds_per_run=secs)


CRITERIA_SHOWN = ("bic", "aicc", "aic", "yic", "sse")


def structure_tables(n_seeds, n_search):
    import warnings

    from test_ident_structure import PLANTS, benchmark_record

    from tuken.ident import IdentificationWarning
    rows = []
    for mode, n in (("known delay", n_seeds), ("delay searched", n_search)):
        for nm in PLANTS:
            hits = {c: 0 for c in CRITERIA_SHOWN}
            derr, secs, warned = [], 0.0, 0
            for s in range(n):
                u, y, td = benchmark_record(nm, 1000 + s)
                t0 = time.perf_counter()
                with warnings.catch_warnings(record=True) as w:
                    warnings.simplefilter("always", IdentificationWarning)
                    r = identify(u, y, 0.05, structure="search", max_order=4,
                                 delay_s="search" if mode == "delay searched" else td, max_delay_s=1.2)
                warned += any(issubclass(x.category, IdentificationWarning) for x in w)
                secs += time.perf_counter() - t0
                for c in CRITERIA_SHOWN:
                    best = min((k for k in r.candidates if np.isfinite(getattr(k, c))), key=lambda k: getattr(k, c))
                    hits[c] += best.structure == nm
                derr.append(abs(float(r.delay_s) - td))
            row = dict(mode=mode, structure=list(nm), seeds=n, rates={c: hits[c] / n for c in CRITERIA_SHOWN},
                       median_abs_delay_error_s=float(np.median(derr)), max_abs_delay_error_s=float(np.max(derr)),
                       warned=warned, seconds_per_run=secs / n)
            rows.append(row)
            print(mode, nm, n, {c: f"{100 * v:.0f} %" for c, v in row["rates"].items()}, flush=True)
    md = ["| delay | true (n, m) | seeds | " + " | ".join(c.upper() for c in CRITERIA_SHOWN)
          + " | median abs delay error of the BIC pick (s) | warned | s/run |",
          "|---|---|---|" + "---|" * len(CRITERIA_SHOWN) + "---|---|---|"]
    for r in rows:
        md.append(f"| {r['mode']} | {tuple(r['structure'])} | {r['seeds']} | "
                  + " | ".join(f"{100 * r['rates'][c]:.0f} %" for c in CRITERIA_SHOWN)
                  + f" | {r['median_abs_delay_error_s']:.3g} | {r['warned']} | {r['seconds_per_run']:.1f} |")
    here = pathlib.Path(__file__)
    here.with_name("ident_toolkit_mc_structure.json").write_text(json.dumps(rows, indent=1) + "\n")
    here.with_name("ident_toolkit_mc_structure.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__" and len(sys.argv) > 1 and sys.argv[1] == "structure":
    n1 = int(sys.argv[2]) if len(sys.argv) > 2 else 30
    structure_tables(n1, int(sys.argv[3]) if len(sys.argv) > 3 else n1)
elif __name__ == "__main__":
    n_rg = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    n_st = int(sys.argv[2]) if len(sys.argv) > 2 else 50
    out = []
    est, se, conv = [], [], []
    t0 = time.perf_counter()
    for s in range(n_rg):
        u, y = rao_garnier_record(10.0, s)
        r = identify(u, y, H, structure=(4, 1))
        est.append(r.theta), se.append(r.se), conv.append(r.converged)
    out.append(table("Rao-Garnier, PRBS, SNR 10 dB, SRIVC", ["a1", "a2", "a3", "a4", "b0", "b1"], RG_THETA,
                     np.array(est), np.array(se), conv, (time.perf_counter() - t0) / n_rg))
    est, se, conv = [], [], []
    t0 = time.perf_counter()
    for s in range(n_st):
        u, y = step_demo_record(s)
        r = identify(u, y, H, delay_s="search")
        est.append(np.r_[r.theta, r.delay_s]), se.append(np.r_[r.se, np.nan]), conv.append(r.converged)
    out.append(table("CONTSID step demo, SNR 15 dB, defaults", ["a1", "a2", "b0", "Td"], STEP_TRUE,
                     np.array(est), np.array(se), conv, (time.perf_counter() - t0) / n_st))
    pathlib.Path(__file__).with_name("ident_toolkit_mc.json").write_text(json.dumps(out, indent=1) + "\n")
