"""Kernel-side update latency of the book's widgets (one slider move = one callback + one PNG).

Targets on a quiet machine: the Chapter 5 design explorer <= 0.3 s per a_o move, the others
<= 1 s.  The browser round trip adds a little (``tests/live_widgets_check.py`` measures it in
JupyterLab).  Run: ``.venv/bin/python benchmarks/bench_widgets.py`` (prints the load average
too: on a shared machine the numbers scale with it).
"""
import os
import statistics
import time

import matplotlib

matplotlib.use("Agg")


def controls(w):
    return {c.description: c for c in w.children if hasattr(c, "value") and c.description}


def moves(w, name, values):
    c = controls(w)[name]
    out = []
    for v in values:
        t = time.perf_counter()
        c.value = v
        out.append(time.perf_counter() - t)
    return out


def report(label, ts):
    print(f"{label:44s} median {statistics.median(ts):.3f} s  max {max(ts):.3f} s  (n={len(ts)})")


if __name__ == "__main__":
    from tuken.widgets.ch4_parameter_estimation import noise_widget
    from tuken.widgets.ch5_controller_design import design_widget
    from tuken.widgets.ch6_2_adaptive_comparison import cycle_widget
    print("load average:", os.getloadavg())
    w = design_widget(a_o=0.46)
    report("ch5 design explorer, a_o moves (0.47..0.60)", moves(w, "observer a_o", [0.47 + 0.01 * k for k in range(14)]))
    report("ch5 design explorer, a_o moves (0.01..0.10)", moves(w, "observer a_o", [0.01 * k for k in range(1, 11)]))
    report("ch5 design explorer, tau moves", moves(w, "τ [s]", [0.35, 0.40, 0.45]))
    w = noise_widget()
    report("ch4 noise explorer, NSR moves", moves(w, "NSR [%]", [5.0, 10.0, 15.0]))
    w = cycle_widget(duration_s=120)
    report("ch6 cycle widget (120 s), seed moves", moves(w, "seed", [1, 2]))
