"""Monte Carlo tables of tuken.ident.identify on CONTSID's demonstration systems.

Run: .venv/bin/python benchmarks/ident_toolkit_mc.py [n_rao_garnier=100] [n_step=50]
     .venv/bin/python benchmarks/ident_toolkit_mc.py structure [n_seeds=30] [n_seeds_delay_search=n_seeds]

     .venv/bin/python benchmarks/ident_toolkit_mc.py noise [n_seeds=200] [n_seeds_delay_search=40]

``noise``: SRIVC against RIVC-BJ (``method="rivcbj"``) under AR(1) 0.9 noise at 10 dB on the
same benchmark records (1000 samples, PRBS, delay 0.35 s known): empirical SD over the RMS
standard error of every parameter and the 95 % coverage, for (1,0), (2,1) and (3,1); then the
(2,1) plant with the delay searched at 10 and 0 dB: delay mean and SD, coverage of the
profile-likelihood interval, and how many fits raised ``IdentificationWarning``.  Writes
``ident_toolkit_mc_noise.json`` and ``ident_toolkit_mc_noise.md``.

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


def noise_tables(n_seeds, n_search):
    """SD/SE calibration of SRIVC and RIVC-BJ under AR(1) 0.9 noise at 10 dB (known delay), and
    the delay, its profile-likelihood interval and the warnings with the delay searched."""
    import warnings

    from test_ident_structure import PLANTS, benchmark_record

    from tuken.ident import IdentificationWarning, NoInformationError
    rows = []
    for nm in ((1, 0), (2, 1), (3, 1)):
        num, den = PLANTS[nm]
        truth = np.r_[den[1:], num]
        for method in ("srivc", "rivcbj"):
            th, se, secs, failed = [], [], 0.0, 0
            for s in range(n_seeds):
                u, y, td = benchmark_record(nm, 5000 + s, snr_db=10.0, noise=0.9, delay=0.35)
                t0 = time.perf_counter()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", IdentificationWarning)
                    try:
                        r = identify(u, y, 0.05, structure=nm, method=method, delay_s=td)
                    except NoInformationError:
                        failed += 1              # the iteration went astray: no model returned
                        continue
                    finally:
                        secs += time.perf_counter() - t0
                th.append(r.theta), se.append(r.se)
            th, se = np.array(th), np.array(se)
            ratio = th.std(0, ddof=1) / np.sqrt(np.mean(se ** 2, 0))
            cover = np.mean(np.abs(th - truth) <= 1.959964 * se, 0)
            rows.append(dict(table="calibration", structure=list(nm), method=method, seeds=n_seeds, failed=failed,
                             sd_over_se=ratio.tolist(), coverage_95=cover.tolist(), seconds_per_run=secs / n_seeds))
            print(nm, method, "SD/SE", np.round(ratio, 2), "coverage", np.round(cover, 2), "failed", failed, flush=True)
    for snr in (10.0, 0.0):
        for method in ("srivc", "rivcbj"):
            d, cov, wid, warned, secs = [], 0, [], 0, 0.0
            for s in range(n_search):
                u, y, td = benchmark_record((2, 1), 6000 + s, snr_db=snr, noise=0.9, delay=0.35)
                t0 = time.perf_counter()
                with warnings.catch_warnings(record=True) as w:
                    warnings.simplefilter("always", IdentificationWarning)
                    r = identify(u, y, 0.05, structure=(2, 1), method=method, delay_s="search", max_delay_s=1.2)
                secs += time.perf_counter() - t0
                warned += any(issubclass(x.category, IdentificationWarning) for x in w)
                lo, hi = r.delay_interval
                cov += lo <= td <= hi
                d.append(float(r.delay_s)), wid.append(hi - lo)
            rows.append(dict(table="delay", snr_db=snr, method=method, seeds=n_search, delay_mean=float(np.mean(d)),
                             delay_sd=float(np.std(d, ddof=1)), interval_coverage=cov / n_search,
                             median_interval_width_s=float(np.median(wid)), warned=warned,
                             seconds_per_run=secs / n_search))
            print(snr, method, rows[-1], flush=True)
    md = ["| plant (n, m) | method | seeds | no model | SD/SE per parameter | 95 % coverage | s/run |",
          "|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["table"] == "calibration":
            md.append(f"| {tuple(r['structure'])} | {r['method']} | {r['seeds']} | {r['failed']} | "
                      + ", ".join(f"{v:.2f}" for v in r["sd_over_se"]) + " | "
                      + ", ".join(f"{100 * v:.0f} %" for v in r["coverage_95"]) + f" | {r['seconds_per_run']:.2f} |")
    md += ["", "| SNR (dB) | method | seeds | delay mean (s) | delay SD (s) | 95 % interval covers 0.35 s "
           "| median width (s) | warned | s/run |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["table"] == "delay":
            md.append(f"| {r['snr_db']:g} | {r['method']} | {r['seeds']} | {r['delay_mean']:.4f} | {r['delay_sd']:.4f} "
                      f"| {100 * r['interval_coverage']:.0f} % | {r['median_interval_width_s']:.4f} | {r['warned']} "
                      f"| {r['seconds_per_run']:.2f} |")
    here = pathlib.Path(__file__)
    here.with_name("ident_toolkit_mc_noise.json").write_text(json.dumps(rows, indent=1) + "\n")
    here.with_name("ident_toolkit_mc_noise.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__" and len(sys.argv) > 1 and sys.argv[1] == "noise":
    n1 = int(sys.argv[2]) if len(sys.argv) > 2 else 200
    noise_tables(n1, int(sys.argv[3]) if len(sys.argv) > 3 else 40)
elif __name__ == "__main__" and len(sys.argv) > 1 and sys.argv[1] == "structure":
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
