"""Figures of Chapter 4 (parameter estimation), drawn from the text and from ``tuken.ident``.

The dissertation's figure images are not available (only captions); every schematic here is
drawn from what the caption and the text describe, and every data figure says what it is
computed from.  Functions return a matplotlib Figure and never call ``plt.show()``.

* :func:`poisson_chain` - Fig 4.1, the Poisson filter chain (Eqs 4.6-4.8).
* :func:`noise_diagram` - Figs 4.2, 4.3 (a-d), 4.5: SISO systems with measurement noise.
* :func:`pmf_signals` - Fig 4.4, Poisson moments of an input and output record (Eq 4.19).
* :func:`miso_diagram` - Figs 4.6 (MISO throttle-speed-torque) and 4.7 (two SISO problems).
* :func:`model_structures` - Fig 4.8 (a-f), the six candidate models of Section 4.4.1.
* :func:`fig_4_9` / :func:`fig_4_10` - step inputs and estimated vs actual load torque for
  Eq 4.35, on a seeded synthetic record (:func:`tuken.reproduce.ch4_parameter_estimation.fig_4_9_record`).
* :func:`noise_family` / :func:`record_length_family` - PMF vs ELS vs SRIVC over noise level
  and record length (the static stand-in of the Chapter 4 widget).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["poisson_chain", "noise_diagram", "pmf_signals", "miso_diagram", "model_structures",
           "fig_4_9", "fig_4_10", "NoiseFamily", "noise_family", "record_length_family", "plot_family",
           "table_identities"]

_EC = "#1f3b68"

from ..reproduce.ch4_parameter_estimation import table_identities  # noqa: E402,F401  (Table 4.1's check)
from ._schematic import _arrow as _schematic_arrow  # noqa: E402  (shared drawing helpers)
from ._schematic import _canvas


def _box(ax, x, y, text, w=1.4, h=0.7, fc="#eef3fb", fontsize=10):
    from matplotlib.patches import FancyBboxPatch
    ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h, boxstyle="round,pad=0.02", fc=fc, ec=_EC, lw=1.2))
    ax.text(x, y, text, ha="center", va="center", fontsize=fontsize)


def _sum(ax, x, y, r=0.2, labels=None):
    from matplotlib.patches import Circle
    ax.add_patch(Circle((x, y), r, fc="white", ec=_EC, lw=1.2))
    ax.text(x, y, "+", ha="center", va="center", fontsize=11)


def _arrow(ax, pts, label=None, at=0, dy=0.12, fontsize=10):
    _schematic_arrow(ax, pts, label, label_at=at, offset=(0, dy), fontsize=fontsize)


# --------------------------------------------------------------------------- Fig 4.1
def poisson_chain(stages: int = 4):
    """Fig 4.1: f(t) through identical stages 1/(s+λ); stage k+1 outputs the k-th PMF f_k^0."""
    if int(stages) != stages or not 1 <= stages <= 6:
        raise ValueError(f"stages must be an integer in 1..6, got {stages!r}")
    w = 1.2 + 2.0 * stages + 0.6
    fig, ax = _canvas(w, 2.6, (1.7 * stages + 1.5, 2.4))
    x = 0.3
    _arrow(ax, [(x, 1.6), (x + 0.9, 1.6)], "f(t)")
    x += 0.9
    for k in range(stages):
        _box(ax, x + 0.7, 1.6, r"$\frac{1}{s+\lambda}$", w=1.4, fontsize=13)
        x2 = x + 1.4
        _arrow(ax, [(x2, 1.6), (x2 + 0.6, 1.6)])
        ax.plot([x2 + 0.3, x2 + 0.3], [1.6, 0.75], color="k", lw=1.0)
        ax.annotate("", xy=(x2 + 0.3, 0.45), xytext=(x2 + 0.3, 0.75),
                    arrowprops=dict(arrowstyle="-|>", color="k", lw=1.0))
        ax.text(x2 + 0.3, 0.3, f"$f_{k}^0$", ha="center", va="top", fontsize=12)
        x = x2 + 0.6
    ax.set_title(r"Fig 4.1: Poisson filter chain, $f_k^0 = M_k[f] = [1/(s+\lambda)^{k+1}]\,f$ at $t_0$",
                 fontsize=10)
    return fig


# --------------------------------------------------------------- Figs 4.2, 4.3, 4.5
def _noise_panel(ax, x0, y0, plant, noise_path, title):
    """u -> plant -> (+) -> y with a noise path (list of boxes) entering the sum from above."""
    _arrow(ax, [(x0, y0), (x0 + 0.8, y0)], "u")
    _box(ax, x0 + 1.5, y0, plant, w=1.4)
    _arrow(ax, [(x0 + 2.2, y0), (x0 + 3.1, y0)], "w")
    _sum(ax, x0 + 3.3, y0)
    _arrow(ax, [(x0 + 3.5, y0), (x0 + 4.3, y0)], "y")
    yy = y0 + 1.2
    if noise_path:
        ax.text(x0 + 1.0, yy, "e", ha="center", va="center", fontsize=11)
        _arrow(ax, [(x0 + 1.2, yy), (x0 + 2.4, yy)])
        _box(ax, x0 + 3.3 - 0.0, yy, noise_path, w=1.6, fc="#fbf1e6")
        _arrow(ax, [(x0 + 3.3, yy - 0.35), (x0 + 3.3, y0 + 0.2)], r"$d$" if "\\tau" in noise_path else None)
    else:
        ax.text(x0 + 3.3, yy, "e (white)", ha="center", va="center", fontsize=10)
        _arrow(ax, [(x0 + 3.3, yy - 0.2), (x0 + 3.3, y0 + 0.2)])
    ax.text(x0 + 2.2, y0 - 0.75, title, ha="center", va="top", fontsize=9)


def noise_diagram(figure: str = "4.2"):
    """Fig 4.2 (SISO system with measurement noise), 4.3 (output noise of special types,
    panels a-d after Eqs 4.13-4.18) or 4.5 (coloured noise: white noise through 1/(τs+1))."""
    if figure == "4.2":
        fig, ax = _canvas(5.0, 2.6, (5.5, 2.6))
        _noise_panel(ax, 0.3, 0.9, r"$\frac{B(s)}{A(s)}$", None, "y(t) = w(t) + e(t)   (Eq 4.9)")
        ax.set_title("Fig 4.2: a SISO system with measurement noise", fontsize=10)
    elif figure == "4.5":
        fig, ax = _canvas(5.0, 2.6, (5.5, 2.6))
        _noise_panel(ax, 0.3, 0.9, r"$\frac{B(s)}{A(s)}$", r"$\frac{1}{\tau s+1}$",
                     "coloured noise d = e / (τs + 1), Table 4.3")
        ax.set_title("Fig 4.5: SISO system with coloured measurement noise", fontsize=10)
    elif figure == "4.3":
        fig, ax = _canvas(10.0, 5.6, (10, 5.4))
        panels = ((r"$\frac{1}{A(z)}$", "(a) Eq 4.13: A y = B u + e  (LS unbiased)"),
                  (None, "(b) Eq 4.14: white output noise, A y = B u + A e  (ELS)"),
                  (r"$\frac{1}{C(z)A(z)}$", "(c) Eq 4.18: AR residual, C A y = C B u + e  (GLS)"),
                  (r"$\frac{D(z)}{C(z)A(z)}$", "(d) ARMA noise model"))
        for i, (path, title) in enumerate(panels):
            x0 = 0.2 + 5.0 * (i % 2)
            y0 = 3.5 - 2.8 * (i // 2)
            _noise_panel(ax, x0, y0, r"$\frac{B(z)}{A(z)}$", path, title)
        ax.set_title("Fig 4.3: systems with output noise of special types (Section 4.3.2)", fontsize=10)
    else:
        raise ValueError(f"figure must be '4.2', '4.3' or '4.5', got {figure!r}")
    return fig


# -------------------------------------------------------------------------- Fig 4.4
def pmf_signals(n_samples: int = 500, nsr_percent: float = 30.0, seed: int = 0, lam: float = 1.0):
    """Fig 4.4: the input and (noisy) output of the Eq 4.19 example and their Poisson moments
    u_k, y_k (k = 0..2, ZOH input / FOH output filters), with the clean-output moments dashed.
    The record is :func:`tuken.ident.table_4_2_experiment`'s construction (uniform input,
    white noise of variance ``nsr_percent`` % of the input variance, ``seed``)."""
    import matplotlib.pyplot as plt
    import scipy.signal

    from ..ident import pmf_moments, zoh
    rng = np.random.default_rng(seed)
    h = 0.02
    u = rng.uniform(0.0, 1.0, n_samples)
    nz, dz, _ = zoh([3.5], [1.0, 3.0, 3.5], h)
    w = scipy.signal.lfilter(np.r_[0.0, nz], dz, u)
    e = rng.normal(size=n_samples)
    e = (e - e.mean()) / e.std() * np.sqrt(nsr_percent / 100 * np.var(u))
    y = w + e
    t = h * np.arange(n_samples)
    um = pmf_moments(u, h, lam, 2, "zoh")
    ym = pmf_moments(y, h, lam, 2, "foh")
    wm = pmf_moments(w, h, lam, 2, "foh")
    fig, axs = plt.subplots(2, 2, figsize=(10, 5.6), sharex=True)
    axs[0, 0].plot(t, u, lw=0.6, color="C0")
    axs[0, 0].set_title("input u (uniform 0..1)", fontsize=9)
    axs[0, 1].plot(t, y, lw=0.6, color="C1", label="measured y = w + e")
    axs[0, 1].plot(t, w, lw=1.2, color="k", label="noise-free w")
    axs[0, 1].legend(fontsize="small")
    axs[0, 1].set_title(f"output, NSR {nsr_percent:g} % (var e / var u), seed {seed}", fontsize=9)
    for k in range(3):
        axs[1, 0].plot(t, um[k], label=f"$u_{k}$")
        axs[1, 1].plot(t, ym[k], color=f"C{k}", label=f"$y_{k}$")
        axs[1, 1].plot(t, wm[k], color="k", ls="--", lw=0.8)
    axs[1, 0].set_title("Poisson moments of u", fontsize=9)
    axs[1, 1].set_title("Poisson moments of y (dashed: of w)", fontsize=9)
    for ax in axs.ravel():
        ax.grid(True, alpha=0.3)
    for ax in axs[1]:
        ax.set_xlabel("t0 [s]")
        ax.legend(fontsize="small")
    fig.suptitle("Fig 4.4: PMFs of input and output signals (λ = 1)", fontsize=10)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------- Figs 4.6, 4.7
def miso_diagram(figure: str = "4.6"):
    """Fig 4.6 (throttle-speed-torque MISO system, Eq 4.31) or Fig 4.7 (the two SISO
    identification problems: a throttle step with S_ref held, a speed step with u held)."""
    if figure == "4.6":
        fig, ax = _canvas(6.5, 3.2, (6.5, 3.0))
        _arrow(ax, [(0.3, 2.3), (1.6, 2.3)], "u (throttle)")
        _box(ax, 2.6, 2.3, r"$\frac{B(s)}{A(s)}e^{-T_f s}$", w=2.0)
        _arrow(ax, [(0.3, 0.9), (1.6, 0.9)], r"$S_{ref}$")
        _box(ax, 2.6, 0.9, r"$\frac{C(s)}{D(s)}e^{-T_d s}$", w=2.0)
        _sum(ax, 4.6, 1.6)
        _arrow(ax, [(3.6, 2.3), (4.6, 2.3), (4.6, 1.8)])
        _arrow(ax, [(3.6, 0.9), (4.6, 0.9), (4.6, 1.4)])
        _arrow(ax, [(4.8, 1.6), (6.2, 1.6)], r"$T_L$")
        ax.set_title("Fig 4.6: throttle-speed-torque system (Eq 4.31)", fontsize=10)
    elif figure == "4.7":
        fig, ax = _canvas(9.0, 2.4, (9, 2.2))
        for x0, inp, blk, held in ((0.2, "u step", r"$\frac{B(s)}{A(s)}e^{-T_f s}$", r"$S_{ref}$ constant"),
                                   (4.8, r"$S_{ref}$ step", r"$\frac{C(s)}{D(s)}e^{-T_d s}$", "u constant")):
            _arrow(ax, [(x0, 1.3), (x0 + 1.1, 1.3)], inp)
            _box(ax, x0 + 2.1, 1.3, blk, w=2.0)
            _arrow(ax, [(x0 + 3.1, 1.3), (x0 + 3.9, 1.3)], r"$T_L$")
            ax.text(x0 + 2.1, 0.5, held + ", 50 Hz for 5 s", ha="center", fontsize=9)
        ax.set_title("Fig 4.7: two SISO representations for identification", fontsize=10)
    else:
        raise ValueError(f"figure must be '4.6' or '4.7', got {figure!r}")
    return fig


_FIG48 = {
    1: r"$\frac{b_1}{s+a_1}$",
    2: r"$\frac{b_1}{s^2+a_1s+a_2}$",
    3: r"$\frac{b_1s+b_2}{s^2+a_1s+a_2}$",
    4: r"$\frac{b_1}{s^3+a_1s^2+a_2s+a_3}$",
    5: r"$\frac{b_1s+b_2}{s^3+a_1s^2+a_2s+a_3}$",
    6: r"$\frac{b_1s^2+b_2s+b_3}{s^3+a_1s^2+a_2s+a_3}$",
}


def model_structures():
    """Fig 4.8 (a-f): the six candidate models, each u -> G(s) e^{-T_d s} -> T_L."""
    fig, ax = _canvas(12.0, 6.0, (11, 5.4))
    for i in range(6):
        x0 = 0.2 + 6.0 * (i % 2)
        y0 = 5.0 - 2.0 * (i // 2)
        _arrow(ax, [(x0, y0), (x0 + 0.8, y0)], "u")
        _box(ax, x0 + 2.6, y0, _FIG48[i + 1] + r"$\,e^{-T_d s}$", w=3.6, h=0.95, fontsize=12)
        _arrow(ax, [(x0 + 4.4, y0), (x0 + 5.2, y0)], r"$T_L$")
        ax.text(x0 + 2.6, y0 - 0.75, f"({'abcdef'[i]}) model {i + 1}", ha="center", fontsize=9)
    ax.set_title('Fig 4.8: representation of the system model in the "s" domain', fontsize=10)
    return fig


# ------------------------------------------------------------------ Figs 4.9, 4.10
def fig_4_9(record):
    """Fig 4.9: the throttle and speed-reference steps of a :class:`Fig49Record`."""
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(2, 1, figsize=(8, 4.2), sharex=True)
    axs[0].step(record.t, record.u, where="post", color="C0")
    axs[0].set_ylabel("throttle u")
    axs[1].step(record.t, record.s_ref, where="post", color="C2")
    axs[1].set_ylabel(r"$S_{ref}$")
    axs[1].set_xlabel("time [s]")
    for ax in axs:
        ax.grid(True, alpha=0.3)
    fig.suptitle("Fig 4.9: step inputs to the throttle valve and speed reference command (synthetic)", fontsize=10)
    fig.tight_layout()
    return fig


def fig_4_10(record, theta, label="re-identified"):
    """Fig 4.10: 'actual' torque of the record beside the response of the second-order MISO
    model with parameters ``theta`` = (a1, a2, b1, c1) and the 0.4 s delay (Eq 4.35 form)."""
    import matplotlib.pyplot as plt
    import scipy.signal

    from ..ident import zoh
    a1, a2, b1, c1 = (float(v) for v in theta)
    h = float(record.t[1] - record.t[0])
    est = np.zeros(record.t.size)
    for gain, x in ((b1, record.u_delayed), (c1, record.s_delayed)):
        nz, dz, _ = zoh([gain], [1.0, a1, a2], h)
        est += scipy.signal.lfilter(np.concatenate([np.zeros(dz.size - nz.size), nz]), dz, x)
    fig, ax = plt.subplots(figsize=(8, 3.4))
    ax.plot(record.t, record.torque, lw=0.7, color="C7", label=f"'actual' (Eq 4.35 + noise σ={record.noise_std:g}, "
                                                               f"seed {record.seed})")
    ax.plot(record.t, est, lw=1.4, color="C3", label=f"{label}: a1={a1:.3f} a2={a2:.3f} b1={b1:.3f} c1={c1:.3f}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("load torque (deviation)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title("Fig 4.10: estimated and actual load torque", fontsize=10)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------- noise / length families
@dataclass(frozen=True)
class NoiseFamily:
    """Monte-Carlo means and spreads of one parameter over a grid.

    ``x``: the swept values (NSR % or record length); ``curves[(method, other)]`` =
    (mean array, std array) of ``column`` (0 a1, 1 a2, 2 b1, 3 b2, 4 SSE), where ``other`` is
    the fixed record length (for an NSR sweep) or NSR (for a length sweep)."""

    sweep: str
    x: tuple
    column: int
    seeds: tuple
    curves: dict


def noise_family(nsr_levels=(0, 5, 15, 30, 50, 80), lengths=(250, 500, 1000), seeds=(0, 1, 2),
                 methods=("pmf", "els", "srivc"), column: int = 2) -> NoiseFamily:
    """Mean ± spread of one estimate over the NSR levels, one curve per (method, length)."""
    from ..ident import monte_carlo
    curves = {}
    for n in lengths:
        mc = monte_carlo(nsr_levels, int(n), tuple(seeds), methods=tuple(dict.fromkeys(("pmf",) + tuple(methods))),
                         els_p0=1e10)
        for m in methods:
            curves[(m, int(n))] = (mc.mean[m][:, column].copy(), mc.std[m][:, column].copy())
    return NoiseFamily("nsr", tuple(float(x) for x in nsr_levels), int(column), tuple(seeds), curves)


def record_length_family(lengths=(500, 2000, 8000), nsr_levels=(30,), seeds=(0, 1, 2),
                         methods=("pmf", "srivc"), column: int = 2) -> NoiseFamily:
    """Mean ± spread of one estimate over record lengths, one curve per (method, NSR)."""
    from ..ident import monte_carlo
    curves = {}
    for m in methods:
        for nsr in nsr_levels:
            mu, sd = [], []
            for n in lengths:
                # "pmf" is always run: tuken.ident.monte_carlo needs it to start SRIVC
                mc = monte_carlo([nsr], int(n), tuple(seeds), methods=tuple(dict.fromkeys(("pmf", m))),
                                 els_p0=1e10)
                mu.append(mc.mean[m][0, column])
                sd.append(mc.std[m][0, column])
            curves[(m, float(nsr))] = (np.array(mu), np.array(sd))
    return NoiseFamily("length", tuple(int(n) for n in lengths), int(column), tuple(seeds), curves)


def plot_family(fam: NoiseFamily, truth: float | None = None, printed=None, ax=None):
    """Plot a :class:`NoiseFamily` (b in units of 1e-3); ``printed``: optional (x, y) to mark."""
    import matplotlib.pyplot as plt
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 3.8))
    else:
        fig = ax.figure
    scale = 1e3 if fam.column in (2, 3) else 1.0
    styles = {"pmf": "-", "pmf-zoh": "-.", "els": ":", "srivc": "--"}
    for i, ((m, other), (mu, sd)) in enumerate(fam.curves.items()):
        lab = f"{m}, " + (f"N = {other}" if fam.sweep == "nsr" else f"NSR {other:g} %")
        ax.errorbar(np.array(fam.x) * (1.0 + 0.01 * i), mu * scale, sd * scale, ls=styles.get(m, "-"),
                    marker="o", ms=3, capsize=2, label=lab)
    if truth is not None:
        ax.axhline(truth * scale, color="k", lw=1.6, ls=(0, (6, 3)), zorder=5, label="true (Eq 4.20)")
    if printed is not None:
        ax.plot(printed[0], np.asarray(printed[1]), "k*", ms=9, label="printed (Table 4.2 CMI)")
    name = ["a1", "a2", "b1 [1e-3]", "b2 [1e-3]", "SSE"][fam.column]
    ax.set_ylabel(name)
    if fam.sweep == "nsr":
        ax.set_xlabel("NSR [%] (noise variance / input variance)")
    else:
        ax.set_xscale("log")
        ax.set_xlabel("record length N [samples at 50 Hz]")
    if fam.column in (2, 3) and fam.sweep == "nsr":
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", ncol=2)
    ax.set_title(f"mean ± spread over seeds {list(fam.seeds)}", fontsize=9)
    fig.tight_layout()
    return fig


from . import readable_figures  # noqa: E402

readable_figures(globals())
