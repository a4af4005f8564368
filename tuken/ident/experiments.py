"""Section 4.3.3 experiments: PMF versus discrete-time ELS (Table 4.2, white noise) and
PMF in coloured noise (Table 4.3, Fig 4.5), as seeded Monte-Carlo runs.

Set-up as stated in the text: G(s) = 3.5/(s^2 + 3s + 3.5) (Eq 4.19), sampled at 50 Hz
(Eq 4.20), driven by an i.i.d. input "uniformly distributed between 0 and 1" (the text
also calls it "gaussian"; uniform is used, ``input="gaussian"`` is available), zero
initial conditions, additive zero-mean measurement noise.  Parameters are reported in
the table's convention: a1, a2 are the coefficients of y(k-1), y(k-2) (so the true
values are +1.9404 and -0.9418), b1, b2 those of u(k-1), u(k-2).  SSE is the sum over
the record of (model output - noise-free output)^2.

What the text does not state, and is therefore a parameter here:

* the record length ``n_samples``;
* the noise definition: ``"input_variance"`` (the text: "ratio of the variances of the
  noise and input signals"), ``"output_variance"`` (variance of the noise-free output),
  or ``"output_std"`` (ratio of standard deviations, output);
* P(0) of the ELS (``els_p0``).

Columns: ``"pmf-zoh"`` (Eq 4.30, lam = 1, the listing's ZOH filters on both signals,
least squares = RLS with lam = 1), ``"pmf"`` (the same with first-order-hold output
filters), ``"els"`` (recursive extended least squares, Eqs 4.21-4.24) and ``"srivc"``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from .discretize import zoh
from .models import siso_regression
from .pmf import pmf_moments
from .rls import batch_least_squares, recursive_els
from .srivc import srivc

__all__ = ["EQ_4_19", "ExperimentRun", "MonteCarloTable", "table_4_2_experiment", "table_4_3_experiment",
           "monte_carlo"]

#: Eq 4.19 numerator and denominator.
EQ_4_19 = (np.array([3.5]), np.array([1.0, 3.0, 3.5]))
H = 0.02
METHODS = ("pmf-zoh", "pmf", "els", "srivc")
_NOISE_DEFS = ("input_variance", "output_variance", "output_std")


@dataclass(frozen=True)
class ExperimentRun:
    """One seeded run.  ``estimates[method] = (a1, a2, b1, b2, sse)`` (table convention)."""

    nsr_percent: float
    tau: float | None
    n_samples: int
    seed: int
    noise_definition: str
    estimates: dict
    truth: tuple

    def _repr_html_(self):
        rows = "".join(f"<tr><td>{m}</td>" + "".join(f"<td>{v:.4f}</td>" for v in (e[0], e[1], 1e3 * e[2],
                                                                                     1e3 * e[3], e[4])) + "</tr>"
                       for m, e in self.estimates.items())
        return (f"<table><caption>NSR {self.nsr_percent}% tau {self.tau} N {self.n_samples} seed {self.seed}"
                f"</caption><tr><th>method</th><th>a1</th><th>a2</th><th>b1 1e-3</th><th>b2 1e-3</th>"
                f"<th>SSE</th></tr>{rows}</table>")


def _discrete(num, den):
    nz, dz, _ = zoh(num, den, H)
    nz = np.concatenate([np.zeros(3 - 1 - (nz.size - 1) - 1 + 1), nz])[-2:]
    return (-dz[1], -dz[2], nz[0], nz[1]), (nz, dz)


def _simulate(b1, b2, a1, a2, u):
    return scipy.signal.lfilter([0.0, b1, b2], [1.0, -a1, -a2], u)


def _run(nsr_percent, n_samples, seed, tau, noise_definition, els_p0, methods, input_kind):
    if not (np.isfinite(nsr_percent) and nsr_percent >= 0):
        raise ValueError(f"nsr_percent must be >= 0, got {nsr_percent!r}")
    if int(n_samples) != n_samples or n_samples < 50:
        raise ValueError(f"n_samples must be an integer >= 50, got {n_samples!r}")
    if noise_definition not in _NOISE_DEFS:
        raise ValueError(f"noise_definition must be one of {_NOISE_DEFS}, got {noise_definition!r}")
    bad = set(methods) - set(METHODS)
    if bad:
        raise ValueError(f"unknown methods {sorted(bad)}; choose from {METHODS}")
    if tau is not None and not (np.isfinite(tau) and tau > 0):
        raise ValueError(f"tau must be positive, got {tau!r}")
    rng = np.random.default_rng(seed)
    n_samples = int(n_samples)
    u = rng.uniform(0.0, 1.0, n_samples) if input_kind == "uniform" else rng.normal(0.5, np.sqrt(1 / 12), n_samples)
    truth, (nz, dz) = _discrete(*EQ_4_19)
    w = scipy.signal.lfilter(np.r_[0.0, nz], dz, u)
    e = rng.normal(size=n_samples)
    if tau is not None:
        pz, pd, _ = zoh([1.0], [tau, 1.0], H)
        e = scipy.signal.lfilter(np.r_[0.0, pz], pd, e)
    e = e - e.mean()
    ratio = nsr_percent / 100.0
    if noise_definition == "input_variance":
        target_var = ratio * np.var(u)
    elif noise_definition == "output_variance":
        target_var = ratio * np.var(w)
    else:
        target_var = (ratio * np.std(w)) ** 2
    sd = np.std(e)
    e = e * (np.sqrt(target_var) / sd if sd > 0 else 0.0)
    y = w + e
    est = {}
    lam = 1.0
    um = pmf_moments(u, H, lam, 2, "zoh")
    pmf_cont = None
    for m in methods:
        if m in ("pmf-zoh", "pmf") or (m == "srivc" and pmf_cont is None):
            hold = "zoh" if m == "pmf-zoh" else "foh"
            ym = pmf_moments(y, H, lam, 2, hold)
            target, Phi = siso_regression(2, ym, um, lam)
            th = batch_least_squares(Phi, target, p0=1e10)
            den, num = np.r_[1.0, th[:2]], th[2:]
            if hold == "foh":
                pmf_cont = (den, num)
        if m in ("pmf-zoh", "pmf"):
            (a1, a2, b1, b2), _ = _discrete(num, den)
        elif m == "els":
            r = recursive_els(u, y, 2, 2, 2, p0=els_p0)
            a1, a2 = r.theta[0], r.theta[1]
            b1, b2 = r.theta[2], r.theta[3]
        if m == "srivc":
            res = srivc(u, y, 2, H, pmf_cont[0], pmf_cont[1])
            (a1, a2, b1, b2), _ = _discrete(res.num, res.den)
        yhat = _simulate(b1, b2, a1, a2, u)
        sse = float(np.sum((yhat - w) ** 2))
        est[m] = (float(a1), float(a2), float(b1), float(b2), sse)
    return ExperimentRun(float(nsr_percent), tau, n_samples, int(seed), noise_definition, est, truth)


def table_4_2_experiment(nsr_percent, n_samples: int = 2000, seed: int = 0, *,
                         noise_definition: str = "input_variance", els_p0: float = 1e3,
                         methods=METHODS, input: str = "uniform") -> ExperimentRun:
    """One run of the Table 4.2 comparison (white measurement noise).

    Parameters
    ----------
    nsr_percent : float
        Noise-to-signal ratio [%] (``noise_definition``).
    n_samples : int
        Record length (50 Hz samples).
    seed : int
        Seed of the input and noise generator.
    noise_definition : {"input_variance", "output_variance", "output_std"}
        How the NSR is defined (module docstring).
    els_p0 : float
        P(0) of the ELS.
    methods : sequence of str
        Estimators among ``"pmf-zoh"``, ``"pmf"``, ``"els"``, ``"srivc"``.
    input : {"uniform", "gaussian"}
        The input sequence.

    Returns
    -------
    ExperimentRun
        ``estimates[method] = (a1, a2, b1, b2, sse)`` in the table's convention, and ``truth``.

    Examples
    --------
    >>> r = table_4_2_experiment(0.0, n_samples=500, methods=("pmf",))
    >>> np.round(r.estimates["pmf"][:2], 3), np.round(r.truth[:2], 4)
    (array([ 1.94 , -0.942]), array([ 1.9404, -0.9418]))
    """
    return _run(nsr_percent, n_samples, seed, None, noise_definition, els_p0, tuple(methods), input)


def table_4_3_experiment(nsr_percent, tau: float, n_samples: int = 2000, seed: int = 0, *,
                         noise_definition: str = "input_variance", els_p0: float = 1e3,
                         methods=("pmf-zoh", "pmf", "srivc"), input: str = "uniform") -> ExperimentRun:
    """One run of the Table 4.3 experiment: the noise is white noise through 1/(tau s + 1)
    (Fig 4.5), scaled to the NSR.

    Parameters
    ----------
    nsr_percent : float
        Noise-to-signal ratio [%].
    tau : float
        Time constant [s] of the noise colouring filter 1/(tau s + 1) (Fig 4.5).
    n_samples, seed, noise_definition, els_p0, methods, input
        As :func:`table_4_2_experiment`.

    Returns
    -------
    ExperimentRun

    Examples
    --------
    >>> r = table_4_3_experiment(10.0, 0.5, n_samples=500, methods=("srivc",))
    >>> sorted(r.estimates), len(r.estimates["srivc"])
    (['srivc'], 5)
    """
    return _run(nsr_percent, n_samples, seed, float(tau), noise_definition, els_p0, tuple(methods), input)


@dataclass(frozen=True)
class MonteCarloTable:
    """Mean and standard deviation over seeds.  ``mean[method]``, ``std[method]``: arrays
    (levels x 5) of (a1, a2, b1, b2, SSE); ``levels``: list of (nsr, tau)."""

    levels: tuple
    n_samples: int
    seeds: tuple
    noise_definition: str
    mean: dict
    std: dict

    def _repr_html_(self):
        head = "<tr><th>method</th><th>NSR %</th><th>tau</th>" + "".join(
            f"<th>{c}</th>" for c in ("a1", "a2", "b1 1e-3", "b2 1e-3", "SSE")) + "</tr>"
        rows = []
        for m in self.mean:
            for i, (nsr, tau) in enumerate(self.levels):
                mu, sd = self.mean[m][i], self.std[m][i]
                sc = np.array([1, 1, 1e3, 1e3, 1])
                cells = "".join(f"<td>{a:.4f} &plusmn; {b:.4f}</td>" for a, b in zip(mu * sc, sd * sc))
                rows.append(f"<tr><td>{m}</td><td>{nsr:g}</td><td>{'-' if tau is None else tau}</td>{cells}</tr>")
        return (f"<table><caption>Monte Carlo over {len(self.seeds)} seeds, N = {self.n_samples}, "
                f"NSR = {self.noise_definition}</caption>{head}{''.join(rows)}</table>")

    def plot(self, column: int = 0):
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 3.5))
        x = np.arange(len(self.levels))
        for m in self.mean:
            ax.errorbar(x, self.mean[m][:, column], self.std[m][:, column], marker="o", capsize=3, label=m)
        ax.set_xticks(x, [f"{n:g}%" + ("" if t is None else f"\ntau={t:g}") for n, t in self.levels])
        ax.set_ylabel(["a1", "a2", "b1", "b2", "SSE"][column])
        ax.legend()
        return fig


def monte_carlo(levels, n_samples: int = 2000, seeds=range(10), *, noise_definition: str = "input_variance",
                methods=METHODS, els_p0: float = 1e3, progress: bool = False) -> MonteCarloTable:
    """Repeat the experiments over ``seeds``.  ``levels``: iterable of NSR values (white
    noise, Table 4.2) or of (nsr, tau) pairs (coloured noise, Table 4.3).

    Parameters
    ----------
    levels : iterable
        NSR values [%] (white noise, Table 4.2) or ``(nsr, tau)`` pairs (coloured, Table 4.3).
    n_samples : int
        Record length.
    seeds : iterable of int
        One run per seed and level.
    noise_definition, methods, els_p0
        As :func:`table_4_2_experiment`.
    progress : bool
        tqdm bar over the runs.

    Returns
    -------
    MonteCarloTable
        ``mean[method]``, ``std[method]``: (levels x 5) arrays of (a1, a2, b1, b2, SSE).

    Examples
    --------
    >>> mc = monte_carlo([0.0], n_samples=300, seeds=range(2), methods=("pmf",))
    >>> mc.mean["pmf"].shape, np.round(mc.mean["pmf"][0, :2], 2)       # truth 1.9404, -0.9418
    ((1, 5), array([ 1.94, -0.94]))
    """
    lv = tuple((float(x), None) if np.isscalar(x) else (float(x[0]), None if x[1] is None else float(x[1]))
               for x in levels)
    seeds = tuple(int(s) for s in seeds)
    runs = {m: np.zeros((len(lv), len(seeds), 5)) for m in methods}
    it = [(i, j) for i in range(len(lv)) for j in range(len(seeds))]
    if progress:
        from tqdm.auto import tqdm
        it = tqdm(it, desc="Monte Carlo")
    for i, j in it:
        nsr, tau = lv[i]
        r = _run(nsr, n_samples, seeds[j], tau, noise_definition, els_p0, tuple(methods), "uniform")
        for m in methods:
            runs[m][i, j] = r.estimates[m]
    return MonteCarloTable(lv, int(n_samples), seeds, noise_definition,
                           {m: v.mean(axis=1) for m, v in runs.items()},
                           {m: v.std(axis=1) for m, v in runs.items()})
