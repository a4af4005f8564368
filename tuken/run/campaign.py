"""Campaigns of seeded runs: Table 6.5-style statistics and the t-tests of Section 6.4."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tuken import __version__
from tuken.epa import pooled_t_test

from .result import REGRESSION_ITEMS, _clean

__all__ = ["Campaign", "ItemStats", "TTestRow"]


@dataclass(frozen=True)
class ItemStats:
    """Mean and sample standard deviation (ddof=1) of one regression item over a campaign."""
    quantity: str
    statistic: str
    mean: float
    sd: float
    n: int


@dataclass(frozen=True)
class TTestRow:
    """Eqs 6.21-6.22 for one item between two campaigns."""
    quantity: str
    statistic: str
    mean_a: float
    mean_b: float
    t: float
    p_value: float
    significant: bool
    closer_to_ideal: str  # "a", "b" or "" (m, r2 ideal 1; se, b ideal 0)



@dataclass(frozen=True, eq=False)
class Campaign:
    """``n`` seeded runs of one strategy (Tables 6.5-6.7, 6.12).

    ``runs``: the :class:`CycleRun` objects (seeds ``seed .. seed+n-1``); ``stats``:
    :class:`ItemStats` of every regression item over *all* runs (as Tables 6.5-6.12 do,
    which average the invalid tests too); ``n_valid``.
    """
    strategy: str
    seeds: tuple
    runs: tuple
    wall_s: float
    workers: int

    @property
    def n(self) -> int:
        return len(self.runs)

    @property
    def n_valid(self) -> int:
        return sum(r.valid for r in self.runs)

    @property
    def failed(self) -> tuple:
        """``(seed, reason)`` of every run whose task failed (dead worker, exception)."""
        return tuple((r.seed, r.abort_reason) for r in self.runs if r.strategy_info.get("task_failed"))

    def values(self, quantity: str, statistic: str, only_valid: bool = False) -> np.ndarray:
        """Per-run values of one regression item, in seed order.

        Parameters
        ----------
        quantity, statistic : str
            A regression item of Table 5.1: quantity ``"speed"``, ``"torque"`` or ``"power"``,
            statistic ``"se"``, ``"m"``, ``"r2"`` or ``"b"``.
        only_valid : bool
            Only the valid runs.

        Returns
        -------
        numpy.ndarray
            One value per run (NaN for a run that stopped before the end).
        """
        return np.array([r.item(quantity, statistic) for r in self.runs
                         if (r.valid or not only_valid)], dtype=float)

    def stats(self, only_valid: bool = False) -> dict:
        """Mean and sample SD (ddof=1) of every regression item over the runs (Tables 6.5-6.7, 6.12).

        Parameters
        ----------
        only_valid : bool
            Over the valid runs only (the dissertation's tables average all ten tests).

        Returns
        -------
        dict
            ``(quantity, statistic)`` -> :class:`ItemStats` (NaN runs left out of each item).
        """
        out = {}
        for q, s in REGRESSION_ITEMS:
            v = self.values(q, s, only_valid)
            v = v[np.isfinite(v)]
            out[(q, s)] = ItemStats(q, s, float(v.mean()) if v.size else math.nan,
                                    float(v.std(ddof=1)) if v.size > 1 else math.nan, int(v.size))
        return out

    def compare(self, other: Campaign, alpha: float = 0.10) -> list[TTestRow]:
        """Student's t (Eqs 6.21-6.22, :func:`tuken.epa.pooled_t_test`) for every regression item.

        Parameters
        ----------
        other : Campaign
            Campaign ``b`` of the comparison (this one is ``a``).
        alpha : float
            Significance level (Section 6.4: ten per cent).

        Returns
        -------
        list of TTestRow
            One row per item with at least two values in both campaigns; ``closer_to_ideal`` says
            which campaign is closer to the ideal value (1 for m and r², 0 for SE and b) when the
            difference is significant.
        """
        a, b = self.stats(), other.stats()
        rows = []
        for key in REGRESSION_ITEMS:
            sa, sb = a[key], b[key]
            if sa.n < 2 or sb.n < 2:
                continue
            tt = pooled_t_test(sa.mean, sa.sd, sa.n, sb.mean, sb.sd, sb.n)
            ideal = 1.0 if key[1] in ("m", "r2") else 0.0
            da, db = abs(sa.mean - ideal), abs(sb.mean - ideal)
            closer = "" if not tt.significant(alpha) else ("a" if da < db else "b")
            rows.append(TTestRow(key[0], key[1], sa.mean, sb.mean, tt.t, tt.p_value,
                                 tt.significant(alpha), closer))
        return rows

    def table(self) -> str:
        """The campaign in Table 6.5's layout: rows SE, m, r², b; columns speed, torque, BHP.

        Returns
        -------
        str
            One line per statistic, each cell ``"mean, sd"``; when no run completed, a line
            saying there is nothing to average (instead of a table of NaN).
        """
        st = self.stats()
        units = {"speed": "rpm", "torque": "ft-lb", "power": "BHP"}
        head = f"{self.strategy}: {self.n} runs, {self.n_valid} valid (Table 5.1 hot)"
        if not any(r.completed for r in self.runs):
            return (head + "\nnothing to average: no run completed the cycle (the regression items need the "
                    "whole cycle; see each run's stop reason)")
        lines = [head, f"{'':<8}{'Speed':<22}{'Torque':<22}{'BHP':<22}"]
        for s, lab in (("se", "SE"), ("m", "m"), ("r2", "r2"), ("b", "b")):
            cells = []
            for q in ("speed", "torque", "power"):
                x = st[(q, s)]
                u = f" {units[q]}" if s in ("se", "b") else ""
                cells.append(f"{x.mean:.4g}{u}, {x.sd:.2g}")
            lines.append(f"{lab:<8}" + "".join(f"{c:<22}" for c in cells))
        return "\n".join(lines)

    def as_dict(self) -> dict:
        """The campaign, JSON-safe: statistics and one :meth:`CycleRun.record` per run.

        Returns
        -------
        dict
            ``tuken_version``, ``strategy``, ``n``, ``n_valid``, ``seeds``, ``workers``,
            ``wall_s``, ``stats`` (``"<quantity>_<statistic>"`` -> mean, sd, n) and ``runs``.
        """
        return _clean({
            "tuken_version": __version__, "strategy": self.strategy, "n": self.n,
            "n_valid": self.n_valid, "seeds": list(self.seeds), "workers": self.workers,
            "wall_s": self.wall_s, "stats": self.stats_dict(), "runs": [r.record() for r in self.runs],
        })

    def stats_dict(self, only_valid: bool = False) -> dict:
        """:meth:`stats` keyed by name.

        Parameters
        ----------
        only_valid : bool
            As for :meth:`stats`.

        Returns
        -------
        dict
            ``"<quantity>_<statistic>"`` -> ``{"mean", "sd", "n"}``.
        """
        return {f"{q}_{s}": {"mean": v.mean, "sd": v.sd, "n": v.n} for (q, s), v in self.stats(only_valid).items()}

    def _repr_html_(self) -> str:
        import html
        return f"<pre>{html.escape(self.table())}</pre>"

    def plot(self):
        """Per-run torque and BHP slope and SE (Tables B.3-B.4 as a figure).

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
        seeds = [r.seed for r in self.runs]
        for ax, s in zip(axes, ("m", "se")):
            for q, c in (("torque", "C1"), ("power", "C2")):
                v = self.values(q, s)
                ax.plot(seeds, v, "o-", color=c, label=q)
            ax.set_xlabel("seed")
            ax.set_title({"m": "regression slope m", "se": "standard error SE"}[s])
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
        fig.suptitle(f"{self.strategy}: {self.n_valid}/{self.n} valid")
        fig.tight_layout()
        return fig


def _executor_workers(executor) -> int:
    """Number of workers of an executor, as far as it tells (0 if it does not)."""
    for attr in ("workers", "_max_workers"):
        v = getattr(executor, attr, None)
        if isinstance(v, int):
            return v
    info = getattr(executor, "scheduler_info", None)         # a dask Client
    if callable(info):
        try:
            return len(info().get("workers", {}))
        except Exception:
            return 0
    return 0

