"""Figures of Sections 6.3-6.6 and Appendix B (every function returns a Figure; none calls plt.show()).

* :func:`fig_6_8` -- convergence of the adaptive regulator's parameters during a cycle run
  (Fig 6.8), with the Eq 4.35 values the range checks fall back to;
* :func:`fig_prefilter` -- Figs 6.9/6.10: the simulated cell's open-loop step responses with the
  1.45 and the 6.5 rad/s prefilter beside the printed models (Table 6.1/6.3 model 2 for
  1.45 rad/s, Eq 6.23/6.24 for 6.5 rad/s);
* :func:`fig_ttests` -- Eqs 6.21-6.22 on the simulated campaigns against the critical t;
* :func:`fig_appendix_b` -- box plots of the per-test items of Tables B.3-B.6 beside the
  cached campaigns.
"""
from __future__ import annotations

import numpy as np

__all__ = ["fig_6_8", "fig_prefilter", "step_response", "fig_ttests", "fig_appendix_b", "fig_tracking"]

THETA_EQ_4_35 = (3.76, 4.34, 5.55, 4.15)   # the same constants as tuken.strategies.adaptive (Eq 4.35)


def fig_6_8(run):
    """Fig 6.8: the four estimates of the adaptive regulator and Ydstie's forgetting factor over the cycle.

    ``run``: a :class:`tuken.run.CycleRun` of the ``adaptive`` strategy (control records ``theta1..4``, ``lam``).
    """
    import matplotlib.pyplot as plt
    c = run.control
    if "theta1" not in c:
        raise ValueError("fig_6_8 needs a run of the adaptive regulator (control records theta1..theta4)")
    fig, (ax, al) = plt.subplots(2, 1, figsize=(10, 5.2), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    names = (r"$\theta_1 = a_1$", r"$\theta_2 = a_2$", r"$\theta_3 = b_u$", r"$\theta_4 = b_s$")
    for k in range(4):
        ax.plot(c["t"], c[f"theta{k + 1}"], lw=0.6, color=f"C{k}", label=names[k])
        ax.axhline(THETA_EQ_4_35[k], color=f"C{k}", ls="--", lw=0.8)
    ax.axhspan(2, 7, color="0.9", zorder=-1, label="range check [2, 7]")
    ax.set_ylabel("estimate")
    ax.legend(fontsize=8, ncol=5, loc="upper right")
    ax.grid(True, alpha=0.3)
    t_fb = np.array([t for t, _ in run.fallbacks], float)
    if "lam" in c:
        al.plot(c["t"], c["lam"], lw=0.6, color="k", label="forgetting factor λ")
    if t_fb.size:
        al.plot(t_fb, np.full(t_fb.size, 0.94), "|", color="C3", ms=4, alpha=0.5, label="reset to Eq 4.35")
    al.set_ylim(0.93, 1.005)
    al.set_ylabel("λ")
    al.set_xlabel("time (s)")
    al.legend(fontsize=8, loc="lower right")
    al.grid(True, alpha=0.3)
    ax.set_title(f"Fig 6.8: adaptive regulator estimates (dashed: Eq 4.35), simulated test cell, seed {run.seed}; "
                 f"{len(run.fallbacks)} resets in {len(c['t'])} periods", fontsize=9)
    fig.tight_layout()
    return fig


def step_response(num, den, t, delay_s: float = 0.0):
    """Unit step response of ``num/den`` (descending powers of s) delayed by ``delay_s``, on the grid ``t``."""
    from scipy import signal
    t = np.asarray(t, float)
    tt = t - t[0]
    _, y0 = signal.step(signal.lti(num, den), T=tt)
    return np.interp(t - delay_s, t, y0, left=0.0)


def _record_unit(rec, step):
    y = np.asarray(rec.y, float)
    k = int(rec.step_index)
    t = (np.arange(y.size) - k) * rec.h
    return t, (y - y[:k].mean()) / step


def fig_prefilter(system: str = "throttle", low=None, high=None, step: float = 100.0):
    """Fig 6.9 (``system="throttle"``) or Fig 6.10 (``"speed"``): unit step responses of the cell.

    ``low``/``high``: :class:`tuken.reproduce.ch3_system_modelling.OneShotTest` with the 1.45 and 6.5 rad/s prefilter
    (default: ``ch3.one_shot(1)`` and ``ch3.prefilter_65()``, both seed 1).  Drawn beside the printed
    model 2 of Table 6.1/6.3 (1.45 rad/s) and Eq 6.23/6.24 (6.5 rad/s, printed without a delay; drawn
    with the Table 6.1/6.3 delay).
    """
    import matplotlib.pyplot as plt

    from tuken import reference
    if system not in ("throttle", "speed"):
        raise ValueError("system must be 'throttle' or 'speed'")
    if low is None or high is None:
        from tuken.reproduce import ch3_system_modelling as ch3
        low = low if low is not None else ch3.one_shot(1)
        high = high if high is not None else ch3.prefilter_65()
    table, eq, dkey, attr = (("6.1", "6.23", "T_f", "throttle") if system == "throttle"
                             else ("6.3", "6.24", "T_d", "speed"))
    row = reference.load(table).row(case=2)
    e = reference.equation(eq)
    fig, ax = plt.subplots(figsize=(8, 4))
    for test, col, lab in ((low, "C0", "1.45 rad/s"), (high, "C3", "6.5 rad/s")):
        t, y = _record_unit(getattr(test, attr), step)
        ax.plot(t, y, color=col, lw=0.8, alpha=0.8, label=f"simulated cell, {lab} prefilter (seed {test.seed})")
    tg = np.linspace(0, 5, 251)
    ax.plot(tg, step_response([row["b_1"]], [1, row["a_1"], row["a_2"]], tg, row[dkey]), "C0--", lw=1.5,
            label=f"Table {table} model 2 (1.45 rad/s, printed)")
    ax.plot(tg, step_response(e["num"], e["den"], tg, row[dkey]), "C3--", lw=1.5,
            label=f"Eq {eq} (6.5 rad/s, printed; delay of Table {table})")
    ax.set_xlim(-1, 5)
    ax.set_xlabel("time after the step (s)")
    unit = "ft-lb per actuator step" if system == "throttle" else "ft-lb per rpm"
    ax.set_ylabel(f"load torque change ({unit})")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig_no = "6.9" if system == "throttle" else "6.10"
    name = "throttle-torque" if system == "throttle" else "speed-torque"
    ax.set_title(f"Fig {fig_no}: effect of prefiltering on the {name} open-loop step response", fontsize=10)
    fig.tight_layout()
    return fig


def fig_ttests(rows, alpha: float = 0.10):
    """|t| of Eqs 6.21-6.22 per item for each comparison (``ch6_adaptive.ttest_rows()``), with t_crit.

    Filled marker: printed 'significant'; open: printed 'not significant'; x: nothing printed (Sec 6.4.2)."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    comps = list(dict.fromkeys(r.comparison for r in rows))
    ncol = min(2, len(comps))
    nrow = -(-len(comps) // ncol)
    # at most two panels side by side, so the figure keeps the width of the text column
    fig, axes = plt.subplots(nrow, ncol, figsize=(10, 3.6 * nrow), sharey=True, squeeze=False)
    axes = axes.ravel()
    for ax in axes[len(comps):]:
        ax.remove()
    axes = axes[:len(comps)]
    for ax, comp in zip(axes, comps):
        rr = [r for r in rows if r.comparison == comp]
        x = np.arange(len(rr))
        t = np.array([max(r.t, 1e-2) if np.isfinite(r.t) else 1e-2 for r in rr])   # no test: shown at the floor
        ax.bar(x, t, color=["C2" if r.significant else "0.7" for r in rr])
        for xi, r, ti in zip(x, rr, t):
            if r.printed_significant is None:
                ax.plot(xi, ti * 1.25, "kx", ms=6)
            else:
                ax.plot(xi, ti * 1.25, "o", ms=6, mec="k", mfc="k" if r.printed_significant else "none")
        tc = next((r.t_crit for r in rr if np.isfinite(r.t_crit)), None)
        if tc is not None:
            ax.axhline(tc, color="C3", ls="--", lw=1)
        ax.set_yscale("log")
        ax.set_xticks(x)
        ax.set_xticklabels([f"{r.variable} {r.statistic}" for r in rr], rotation=60, fontsize=9)
        ax.set_title(comp, fontsize=10)
        ax.grid(True, axis="y", alpha=0.3)
    for ax in axes[::ncol]:
        ax.set_ylabel("|t| (simulated campaigns)")
    key = [plt.Rectangle((0, 0), 1, 1, color="C2"), plt.Rectangle((0, 0), 1, 1, color="0.7"),
           Line2D([], [], color="C3", ls="--"),
           Line2D([], [], marker="o", ls="", mec="k", mfc="k"),
           Line2D([], [], marker="o", ls="", mec="k", mfc="none"),
           Line2D([], [], marker="x", ls="", color="k")]
    fig.legend(key, ["significant here", "not significant here", f"t_crit ({100 * alpha:.0f} %)",
                     "printed: significant", "printed: not significant", "× nothing printed"],
               fontsize=9, loc="lower center", ncol=3, frameon=False)
    fig.suptitle("Eqs 6.21-6.22 on the cached 10-seed campaigns of the simulated test cell", fontsize=10)
    fig.tight_layout(rect=(0, 0.1 / nrow, 1, 1))
    return fig


def fig_appendix_b(table: str = "B.3"):
    """Box plots of one of Tables B.3-B.6: printed per-test values beside the cached campaigns (seeds 0-9)."""
    import matplotlib.pyplot as plt

    from tuken import reference
    from tuken.reproduce.ch6_2_adaptive_comparison import per_test_items
    pt = per_test_items(table)
    t = reference.load(table)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    ncol = len(pt.columns)
    for half, ax in enumerate(axes):
        idx = range(half * ncol // 2, (half + 1) * ncol // 2)
        data, labels, colors = [], [], []
        for i in idx:
            p = np.array([r[i] for r in pt.printed], float)
            s = np.array([r[i] for r in pt.simulated], float)
            data += [p, s[np.isfinite(s)]]
            labels.append(pt.columns[i].split(" ", 1)[1])
            colors += ["C0", "C1"]
        bp = ax.boxplot(data, patch_artist=True, widths=0.6)
        for patch, c in zip(bp["boxes"], colors):
            patch.set_facecolor(c)
            patch.set_alpha(0.5)
        # one label per printed/simulated pair, centred between the two boxes
        ax.set_xticks([2 * k + 1.5 for k in range(len(labels))])
        ax.set_xticklabels(labels, fontsize=8)
        item = t.title.split("Variation of the ")[-1].split(" in ")[0]
        unit = ("ft-lb" if half == 0 else "BHP") if item in ("standard error of equation", "intercept") else ""
        ax.set_ylabel(item + (f" ({unit})" if unit else ""), fontsize=8)
        ax.legend(bp["boxes"][:2], ["printed (10 tests)", "simulated (seeds 0-9)"], fontsize=7,
                  loc="best")
        ax.set_title(("torque" if half == 0 else "BHP") + " regression line", fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(f"{t.label}: {t.title} -- printed (10 tests) vs simulated test cell, seeds 0-9", fontsize=9)
    fig.tight_layout()
    return fig


def tracking_title(v) -> str:
    """A panel title of :func:`fig_tracking`: the torque statistics of a completed run, or where and why
    a run stopped (a stopped run has no statistics: never "nan")."""
    head = f"{v.strategy}, simulated test cell, seed {v.seed}: "
    if not v.completed:
        ok = np.flatnonzero(np.isfinite(v.torque_ftlb))
        t = float(v.time_s[ok[-1]]) if ok.size else 0.0
        why = v.stop_text.split(": ", 1)[-1] if v.stop_text else "stopped"
        return head + f"stopped at {t:.0f} s ({why[:70]})"
    return head + (f"torque SE {v.items['torque_se']:.1f} ft-lb, m {v.items['torque_m']:.3f}, "
                   f"r² {v.items['torque_r2']:.3f}")


def fig_tracking(views, window=None):
    """Reference vs measured engine torque for several short cycle runs (``tuken.widgets.ch6_2_adaptive_comparison.CycleView``).

    A run that stopped shows what it measured up to the stop, a dashed line at the stop, and the
    reason in its title (:func:`tracking_title`); the window starts earlier if every measured second of a
    run lies before it."""
    import matplotlib.pyplot as plt
    views = list(views)
    fig, axes = plt.subplots(len(views), 1, figsize=(10, 1.9 * len(views) + 0.6), sharex=True, squeeze=False)
    lo = None if window is None else window[0]
    for v in views:
        ok = np.flatnonzero(np.isfinite(v.torque_ftlb))
        if lo is not None and ok.size and v.time_s[ok[-1]] < lo:
            lo = max(0.0, float(v.time_s[ok[-1]]) - 20.0)
    for ax, v in zip(axes[:, 0], views):
        ax.plot(v.time_s, v.ref_torque_ftlb, color="k", lw=0.7, label="reference")
        ax.plot(v.time_s, v.torque_ftlb, color="C1", lw=0.7, label="measured")
        if not v.completed:
            ok = np.flatnonzero(np.isfinite(v.torque_ftlb))
            if ok.size:
                ax.axvline(float(v.time_s[ok[-1]]), color="C3", lw=1.0, ls="--")
        ax.set_ylabel("ft-lb", fontsize=9)
        ax.set_title(tracking_title(v), fontsize=9)
        ax.tick_params(labelsize=9)
        ax.grid(True, alpha=0.3)
        if window is not None:
            ax.set_xlim(lo, window[1])
    axes[0, 0].legend(fontsize=9, loc="upper right")
    axes[-1, 0].set_xlabel("cycle time (s)", fontsize=9)
    fig.tight_layout()
    return fig
