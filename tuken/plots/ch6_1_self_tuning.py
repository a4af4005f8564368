"""Figures of Sections 6.1-6.2 (one-shot and gain-scheduled self-tuning), drawn from tuken results.

Every function returns a matplotlib Figure and never calls ``plt.show()``.  The originals'
images are not available; each figure draws what its caption describes from the
simulated test cell (seeded) or from a design, and says so in its title.

* :func:`fig_6_1_6_2` -- measured vs model step responses (``ch3.one_shot`` results);
* :func:`fig_6_3_6_4` -- closed-loop step response and control signal of a one-shot
  design (``OneShotDesign.placement.report.plot``);
* :func:`fig_6_5` -- the recursive estimates over the identification record
  (:func:`tuken.reproduce.ch6_1_self_tuning.convergence`);
* :func:`fig_6_6_6_7` -- model step responses of the two extreme speed bands;
* :func:`cycle_window` -- reference and measured torque and speed of cycle runs over a
  window, with the torque error; :func:`regression_scatter` -- measured vs reference torque;
* :func:`feedforward_maps` -- the steady feedforward of the one-shot and gain-scheduled
  designs against what the cell needs (finding C10).
"""
from __future__ import annotations

import numpy as np

__all__ = ["fig_6_1_6_2", "fig_6_3_6_4", "fig_6_5", "fig_6_6_6_7", "cycle_window", "regression_scatter",
           "feedforward_maps", "needed_feedforward"]


def _model_response(c_num, c_den, delay, rec):
    from tuken.ident import step_record
    return step_record(c_num, c_den, delay, amplitude=rec.amplitude, n_samples=rec.y.size,
                       step_index=rec.step_index, h=rec.h)


def fig_6_1_6_2(test, kind: str = "throttle", models=(5, 2), printed=None):
    """Measured load torque of one step test and the responses of identified models.

    ``test``: :class:`tuken.reproduce.ch3_system_modelling.OneShotTest`; ``kind``: "throttle" (Fig 6.1) or
    "speed" (Fig 6.2); ``models``: candidates to draw (default the third-order model 5
    the dissertation plots, and model 2); ``printed``: optional ``(label, num, den, delay)``
    of a printed model, drawn dashed on the record's baseline.
    """
    import matplotlib.pyplot as plt
    if kind not in ("throttle", "speed"):
        raise ValueError(f"kind must be 'throttle' or 'speed', got {kind!r}")
    rec = test.throttle if kind == "throttle" else test.speed
    res = test.ident_throttle if kind == "throttle" else test.ident_speed
    base = float(np.mean(rec.y[:rec.step_index]))
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    ax.plot(rec.t, rec.y, ".", ms=2, color="0.55", label="measured (simulated cell)")
    for m in models:
        c = res.candidate(m)
        tag = ", selected" if res.best is not None and res.best.model == m else ""
        ax.plot(rec.t, _model_response(c.num, c.den, c.delay_s, rec) + base, lw=1.3,
                label=f"model {m}{tag} (T = {c.delay_s:.2f} s, SSE {c.sse:.0f})")
    if printed is not None:
        lab, num, den, delay = printed
        ax.plot(rec.t, _model_response(np.asarray(num, float), np.asarray(den, float), delay, rec) + base,
                "--", color="k", lw=1.0, label=lab)
    ax.axvline((rec.step_index - 1) * rec.h, color="k", lw=0.5)
    what = ("throttle +100 steps at 1300 rpm" if kind == "throttle"
            else "speed reference 1300 -> 1200 rpm")
    fig_no = "6.1" if kind == "throttle" else "6.2"
    ax.set_title(f"Fig {fig_no}: {what} (simulated test cell, seed {test.seed})", fontsize=9)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("load torque (ft-lb)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7.5)
    fig.tight_layout()
    return fig


def fig_6_3_6_4(designs: dict, title: str):
    """Overlay of closed-loop unit-step responses and control signals of one-shot designs.

    ``designs``: label -> :class:`tuken.strategies.OneShotDesign` (or anything with
    ``.placement.report``).  Delegates to ``DesignReport.plot`` (delay-free loop, the
    Smith predictor's design model, as Figs 6.3/6.4).
    """
    fig = None
    for label, d in designs.items():
        fig = d.placement.report.plot(fig=fig, label=label)
    fig.axes[0].set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def fig_6_5(conv):
    """Recursive estimates against time after the step (Fig 6.5).

    ``conv``: :class:`tuken.reproduce.ch6_1_self_tuning.Convergence`.  Each parameter in its
    own panel with its final value (dashed), the convergence band and the time at which
    every parameter has entered it for good.
    """
    import matplotlib.pyplot as plt
    p = len(conv.names)
    fig, axes = plt.subplots(p, 1, sharex=True, figsize=(7.5, 1.9 * p + 0.6))
    axes = np.atleast_1d(axes)
    for i, (ax, name) in enumerate(zip(axes, conv.names)):
        f = conv.final[i]
        ax.plot(conv.t_s, conv.theta[:, i], lw=1.2, label=f"{name} (recursive)")
        ax.axhline(f, color="k", ls="--", lw=0.8, label=f"final {f:.3f}")
        ax.axhspan(f - conv.tolerance * abs(f), f + conv.tolerance * abs(f), color="0.88", zorder=0)
        # the first second is far off (as in the dissertation's figure): clip the scale
        ax.set_ylim(f - 0.6 * abs(f), f + 0.6 * abs(f))
        ax.axvline(conv.converged_s, color="C3", lw=0.8)
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7.5, loc="lower right")
    axes[-1].set_xlabel("time after the step (s); 50 samples per second")
    axes[0].set_title(f"Fig 6.5: model-{conv.model} estimates, U-D RLS with forgetting 1 ({conv.kind} record, "
                      f"simulated test cell, seed {conv.seed}); red: within {conv.tolerance:.0%} from "
                      f"{conv.converged_s:.2f} s", fontsize=8.5)
    fig.tight_layout()
    return fig


def fig_6_6_6_7(bands, kind: str = "throttle", printed_rows=None, model: int = 3, t_end: float = 6.0):
    """Step responses (100 units) of the identified models of the lowest and highest band.

    ``bands``: tuple of :class:`tuken.reproduce.ch6_1_self_tuning.BandTest`; ``kind``:
    "throttle" (Fig 6.6) or "speed" (Fig 6.7); ``printed_rows``: optional pair of printed
    table rows (dicts with ``a_1, a_2, b_1, b_2`` and the delay) drawn dashed.
    """
    import matplotlib.pyplot as plt

    from tuken.ident import step_record
    if kind not in ("throttle", "speed"):
        raise ValueError(f"kind must be 'throttle' or 'speed', got {kind!r}")
    h = 0.02
    n = int(round(t_end / h)) + 1
    t = h * np.arange(n)
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    for col, bt in zip(("C0", "C3"), (bands[0], bands[-1])):
        res = bt.ident_throttle if kind == "throttle" else bt.ident_speed
        c = res.candidate(model)
        y = step_record(c.num, c.den, c.delay_s, amplitude=100.0, n_samples=n, step_index=1, h=h)
        lo, hi = bt.centre_rpm - 100, bt.centre_rpm + 100
        ax.plot(t, y, color=col, lw=1.4, label=f"{lo:.0f}-{hi:.0f} rpm, simulated (model {model}, "
                f"T = {c.delay_s:.2f} s, K = {c.gain:.2f})")
    if printed_rows is not None:
        dk = "T_f" if kind == "throttle" else "T_d"
        for col, r in zip(("C0", "C3"), printed_rows):
            y = step_record(np.array([r["b_1"], r["b_2"]]), np.array([1.0, r["a_1"], r["a_2"]]), r[dk],
                            amplitude=100.0, n_samples=n, step_index=1, h=h)
            ax.plot(t, y, "--", color=col, lw=1.0,
                    label=f"{r['speed_low']}-{r['speed_high']} rpm, printed (Table {'6.8' if kind == 'throttle' else '6.9'})")
    fig_no = "6.6" if kind == "throttle" else "6.7"
    what = "throttle +100 steps" if kind == "throttle" else "speed reference -100 rpm"
    ax.set_title(f"Fig {fig_no}: {what}, the two extreme speed bands (gain-scheduling preparation, "
                 f"simulated test cell, seed 0)", fontsize=8.5)
    ax.set_xlabel("time after the step (s)")
    ax.set_ylabel("load torque change (ft-lb)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7.5)
    fig.tight_layout()
    return fig


def cycle_window(runs: dict, t0: float = 100.0, t1: float = 220.0):
    """Reference vs measured engine torque and speed, and the torque error, of cycle runs.

    ``runs``: label -> :class:`tuken.run.CycleRun`; the window ``t0..t1`` s of the cycle.
    """
    import matplotlib.pyplot as plt
    if not t1 > t0:
        raise ValueError("t1 must be larger than t0")
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 7))
    first = next(iter(runs.values()))
    ref = first.reference
    w = (ref.time_s >= t0) & (ref.time_s <= t1)
    axes[0].plot(ref.time_s[w], ref.torque_ftlb[w], color="k", lw=1.0, label="reference")
    axes[1].plot(ref.time_s[w], ref.speed_rpm[w], color="k", lw=1.0, label="reference")
    for i, (lab, r) in enumerate(runs.items()):
        tw = (r.time_s >= t0) & (r.time_s <= t1)
        col = f"C{i}"
        axes[0].plot(r.time_s[tw], r.torque_ftlb[tw], color=col, lw=0.9, label=f"{lab} (seed {r.seed})")
        axes[1].plot(r.time_s[tw], r.speed_rpm[tw], color=col, lw=0.9, label=f"{lab} (seed {r.seed})")
        err = r.torque_ftlb - r.reference.torque_ftlb
        axes[2].plot(r.time_s[tw], err[tw], color=col, lw=0.8, label=f"{lab}")
    axes[0].set_ylabel("engine torque (ft-lb)")
    axes[1].set_ylabel("speed (rpm)")
    axes[2].set_ylabel("torque error (ft-lb)")
    axes[2].set_xlabel("cycle time (s)")
    for a in axes:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7.5, loc="upper right", ncol=2)
    axes[0].set_title(f"cycle runs on the simulated test cell, {t0:.0f}-{t1:.0f} s of the cycle", fontsize=9)
    fig.tight_layout()
    return fig


def regression_scatter(runs: dict):
    """Measured vs reference engine torque (the Table 5.1 regression) of cycle runs."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(runs), figsize=(4.2 * len(runs), 4), squeeze=False)
    for ax, (lab, r) in zip(axes[0], runs.items()):
        ok = np.isfinite(r.torque_ftlb)
        x, y = r.reference.torque_ftlb[ok], r.torque_ftlb[ok]
        ax.plot(x, y, ".", ms=1.5, alpha=0.5)
        lim = [min(x.min(), y.min()), max(x.max(), y.max())]
        ax.plot(lim, lim, "k-", lw=0.8, label="ideal (m = 1, b = 0)")
        if r.completed:
            m, b = r.item("torque", "m"), r.item("torque", "b")
            xs = np.array(lim)
            ax.plot(xs, m * xs + b, "r--", lw=0.9, label=f"fit m = {m:.3f}, b = {b:+.2f}")
        ax.set_title(f"{lab}, seed {r.seed}: {r.verdict}", fontsize=9)
        ax.set_xlabel("reference torque (ft-lb)")
        ax.set_ylabel("measured torque (ft-lb)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7.5)
    fig.tight_layout()
    return fig


def needed_feedforward(speeds_rpm, torque_ftlb: float = 0.0, speed0_rpm: float | None = None, cell=None):
    """Throttle change (counts) that holds a load torque while the speed goes from ``speed0_rpm``
    to each of ``speeds_rpm``, from the cell's static model (``EngineDynoPlant.trim``).
    Default cell: a fresh ``SimulatedTestCell(seed=0)`` (the shipped calibration)."""
    if cell is None:
        from tuken.hardware import SimulatedTestCell
        cell = SimulatedTestCell(seed=0)
    plant = getattr(cell, "plant", cell)
    speeds = np.asarray(speeds_rpm, float)
    n0 = float(speeds[0] if speed0_rpm is None else speed0_rpm)
    base = plant.trim(n0, torque_ftlb)
    return np.array([plant.trim(float(n), torque_ftlb) - base for n in speeds])


def feedforward_maps(one_shot_run, gs_run, torques=(0.0,), cell=None):
    """Steady feedforward (throttle counts) against the speed reference, from two cycle runs.

    One-shot: its compensator's DC gain times the speed change since the cycle start (the
    listing's ``DIS`` on ``DS(J)``).  Gain scheduling: the map of the interpolated band gains
    (``tuken.strategies.scheduling.feedforward_map_table``).  Dashed: the throttle change the
    simulated cell needs to hold each load torque of ``torques`` (:func:`needed_feedforward`).
    """
    import matplotlib.pyplot as plt

    from tuken.strategies.scheduling import dc_gain, feedforward_map_table
    n0 = float(gs_run.reference.speed_rpm[0])
    speeds = np.linspace(n0, 2200.0, 51)
    ff1 = one_shot_run.strategy_info["design"]["feedforward"]
    g1 = dc_gain(ff1["num"], ff1["den"])
    designs = gs_run.strategy_info["designs"]
    centres = [0.5 * (a + b) for a, b in gs_run.strategy_info["bands_rpm"]]
    gains = [dc_gain(d["feedforward"]["num"], d["feedforward"]["den"]) for d in designs]
    de, u = feedforward_map_table(centres, gains, n0)
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    ax.plot(speeds, g1 * (speeds - n0), label=f"one-shot: {g1:.2f} counts/rpm (idle identification)")
    ax.plot(speeds, np.interp(speeds - n0, de, u), label="gain scheduling: map of the five band gains")
    for tq in torques:
        ax.plot(speeds, needed_feedforward(speeds, tq, n0, cell), "--", lw=1,
                label=f"cell needs, {tq:g} ft-lb held")
    ax.set_xlabel("speed reference (rpm)")
    ax.set_ylabel("steady feedforward (counts)")
    ax.set_title(f"Feedforward vs what the simulated cell needs (seed {gs_run.seed})", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7.5)
    fig.tight_layout()
    return fig
