"""Kernel-side update latency of the book's widgets (one control change = one callback + one PNG).

Targets on a quiet machine: the Chapter 5 design explorer and the Chapter 4 noise explorer <= 0.3 s
per update (issue 25), the Chapter 6 cycle widget <= 0.5 s per new setting (issue 26).  Every control of every widget
is moved; each line gives the median and the maximum of the wall time and of the CPU time of
the process (``time.process_time``: with ``OPENBLAS_NUM_THREADS=1`` it is what the wall time
would be on a quiet machine, and it does not grow with the load of a shared one).  A move to a
setting seen before is served from the widget's cache; the lines marked "new" move to settings
not seen before (the cost a reader pays once).  The browser round trip adds a little
(``tests/live_widgets_check.py`` measures it in JupyterLab).

Issue 26 (target 0.5 s per new setting of the Chapter 6 widget): ``--ch6-paths`` moves the
Chapter 6 widget to new settings on the reference path (``tuken.plant._jit.reference_path``)
and on the fast path, side by side, and stops there.

Run: ``OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_widgets.py [--ch6-paths]`` (exit 1
if a CPU median misses its target).
"""
import os
import statistics
import sys
import time

import matplotlib

matplotlib.use("Agg")

RESULTS = []


def controls(w):
    return {c.description: c for c in w.children if hasattr(c, "value") and c.description}


def moves(w, name, values):
    c = controls(w)[name]
    wall, cpu = [], []
    for v in values:
        t, p = time.perf_counter(), time.process_time()
        c.value = v
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - p)
    return wall, cpu


def report(label, target, times):
    wall, cpu = times
    med = statistics.median(cpu)
    RESULTS.append((label, target, med))
    print(f"{label:52s} wall median {statistics.median(wall):.3f} max {max(wall):.3f} | "
          f"CPU median {med:.3f} max {max(cpu):.3f} s  (n={len(cpu)}, target {target} s)",
          flush=True)


def ch6_paths() -> int:
    from tuken.plant._jit import reference_path
    from tuken.widgets.ch6_2_adaptive_comparison import cycle_widget
    print("load average:", os.getloadavg())
    for label, ctx in (("reference", reference_path), ("fast", None)):
        w = cycle_widget()
        seeds = (1, 2) if label == "reference" else (3, 4)         # new settings on each path (slider 0-9)
        for strategy in ("one-shot", "fixed", "gain-scheduling", "adaptive"):
            controls(w)["strategy"].value = strategy
            if ctx is None:
                times = moves(w, "seed", list(seeds))
            else:
                with ctx():
                    times = moves(w, "seed", list(seeds))
            report(f"ch6 {strategy} new seeds, {label} path (200 s)", 0.5, times)
    print("load average:", os.getloadavg())
    return 0


def main() -> int:
    if "--ch6-paths" in sys.argv[1:]:
        return ch6_paths()
    from tuken.widgets.ch4_parameter_estimation import noise_widget
    from tuken.widgets.ch5_controller_design import PLANTS, design_widget
    from tuken.widgets.ch6_2_adaptive_comparison import cycle_widget
    print("load average:", os.getloadavg())
    w = design_widget(a_o=0.46)
    report("ch5 a_o moves (0.47..0.60)", 0.3, moves(w, "observer a_o", [0.47 + 0.01 * k for k in range(14)]))
    report("ch5 a_o moves (0.01..0.10)", 0.3, moves(w, "observer a_o", [0.01 * k for k in range(1, 11)]))
    report("ch5 tau moves, new", 0.3, moves(w, "τ [s]", [0.35, 0.40, 0.45, 0.50]))
    report("ch5 tau moves, seen", 0.3, moves(w, "τ [s]", [0.35, 0.40, 0.45, 0.50]))
    report("ch5 integrator / cancel toggles", 0.3,
           [a + b for a, b in zip(moves(w, "integrator", [False, True]), moves(w, "cancel zeros", [True, False]))])
    report("ch5 plant changes", 0.3, moves(w, "plant", list(PLANTS)[1:] + list(PLANTS)[:1]))
    w = noise_widget()
    report("ch4 NSR moves, new (N 500, 3 seeds)", 0.3, moves(w, "NSR [%]", [5.0, 10.0, 15.0, 20.0]))
    report("ch4 NSR moves, seen", 0.3, moves(w, "NSR [%]", [5.0, 10.0, 15.0, 20.0]))
    report("ch4 record length moves, new (N 1000..4000)", 0.3,
           moves(w, "record length N", [1000, 2000, 3000, 4000]))
    report("ch4 seeds moves, new (3 -> 4 -> 5 at N 4000)", 0.3, moves(w, "seeds", [4, 5]))
    report("ch4 seeds moves, seen", 0.3, moves(w, "seeds", [3, 4, 5]))
    w = cycle_widget()
    for strategy in ("one-shot", "gain-scheduling", "adaptive", "fixed", "one-shot-cancel"):
        report(f"ch6 strategy {strategy}, new (200 s)", 0.5, moves(w, "strategy", [strategy]))
    report("ch6 seed moves, new (one-shot-cancel, 200 s)", 0.5, moves(w, "seed", [1, 2]))
    controls(w)["strategy"].value = "one-shot"
    report("ch6 cycle length moves, new (one-shot, seed 2)", 0.5, moves(w, "cycle length [s]", [120, 300]))
    report("ch6 prefilter toggles, new (one-shot, 300 s)", 0.5, moves(w, "prefilter rad/s", [6.5]))
    report("ch6 moves back to settings seen", 0.5, moves(w, "prefilter rad/s", [1.45, 6.5, 1.45]))
    print("load average:", os.getloadavg())
    missed = [(label, target, med) for label, target, med in RESULTS if med > target]
    for label, target, med in missed:
        print(f"MISSED {label}: CPU median {med:.3f} s > {target} s")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
