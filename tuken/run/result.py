"""The result of one transient test: :class:`CycleRun`, its figure, its files and its record.

:meth:`CycleRun.record` is the one serialiser of a run's summary: the results cache
(:mod:`tuken.run.cache`), :meth:`tuken.run.Campaign.as_dict` and :meth:`CycleRun.as_dict`
(``run.json``) all use it.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tuken import __version__
from tuken.cycle import FTLB_RPM_PER_BHP, ReferenceCycle
from tuken.epa import ValidationReport, slope_contributions, validate

__all__ = ["CycleRun", "failed_run", "configuration_text", "REGRESSION_ITEMS", "RULES"]

#: (quantity, statistic) of the twelve regression items, in Table 6.5's order
REGRESSION_ITEMS = tuple((q, s) for s in ("se", "m", "r2", "b") for q in ("speed", "torque", "power"))
#: the two validation rule sets every run is checked against
RULES = ("1991-hot", "1065")


@dataclass(frozen=True, eq=False)
class CycleRun:
    """One transient test.

    Per-second records (``len(reference)``): ``time_s``, ``speed_rpm``, ``load_torque_ftlb``,
    ``torque_ftlb`` (engine torque, the feedback the validation uses; NaN after an abort).
    Per-control-period records in ``control`` (dict of equal-length arrays): ``t``,
    ``r`` (load-torque reference), ``y`` (measured load torque), ``speed``, ``u``
    (applied actuator position, counts), ``u_unlimited``, ``de`` (speed-reference
    change), ``position_v`` and every parameter the strategy reported (``y_hat``,
    ``e_m``, estimates ``theta1..4``, forgetting ``lam``, controller ``R1``...).
    ``fallbacks``: ``(time_s, reason)`` of every fallback the strategy took.
    ``validation``: ``{"1991-hot": ValidationReport, "1065": ValidationReport}``.
    ``completed``: the whole cycle ran; ``abort_reason``: why not.
    """

    strategy: str
    seed: int
    reference: ReferenceCycle
    time_s: np.ndarray
    speed_rpm: np.ndarray
    load_torque_ftlb: np.ndarray
    torque_ftlb: np.ndarray
    control: dict
    fallbacks: tuple
    validation: dict
    completed: bool
    abort_reason: str = ""
    strategy_info: dict = field(default_factory=dict)
    cell_info: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    #: seconds into the cycle at which an incomplete run stopped (NaN if it completed)
    stopped_at_s: float = math.nan

    # ---- verdict
    @property
    def report(self) -> ValidationReport:
        """The Table 5.1 (hot) report, the dissertation's criterion."""
        return self.validation["1991-hot"]

    @property
    def valid(self) -> bool:
        return bool(self.completed and self.report.valid)

    @property
    def verdict(self) -> str:
        return "VALID" if self.valid else "INVALID"

    @property
    def stop_text(self) -> str:
        """'run stopped at t s of the N-s cycle: reason' ('' for a completed run)."""
        if self.completed:
            return ""
        t = self.stopped_at_s
        where = (f"at {t:.1f} s of the {len(self.reference)}-s cycle" if math.isfinite(t)
                 else "before the cycle started")
        return f"run stopped {where}: {self.abort_reason}"

    @property
    def configuration(self) -> dict:
        """The choices the strategy ran with: named configuration, estimator, tau, observer rule,
        models (``{}`` for a run whose task failed before the strategy existed)."""
        return dict(self.strategy_info.get("configuration") or {})

    @property
    def n_measured(self) -> int:
        """Number of per-second records measured (all of them for a completed run)."""
        return int(np.sum(np.isfinite(self.speed_rpm) & np.isfinite(self.torque_ftlb)))

    @property
    def reasons(self) -> list[str]:
        """Why the test is invalid: for a run that stopped early, the stop (time and
        reason) only -- its regression items are not computed; otherwise every Table 5.1
        item outside its limits."""
        if not self.completed:
            return [self.stop_text]
        return [_failure_text(i) for i in self.report.failed]

    def item(self, quantity: str, statistic: str, rules: str = "1991-hot") -> float:
        """The value of one regression item.

        Parameters
        ----------
        quantity : str
            ``"speed"``, ``"torque"`` or ``"power"``.
        statistic : str
            ``"se"``, ``"m"``, ``"r2"`` or ``"b"`` (Table 5.1).
        rules : str
            ``"1991-hot"`` (Table 5.1, the dissertation's criterion) or ``"1065"`` (40 CFR 1065.514).

        Returns
        -------
        float
            NaN when the run stopped before the end.
        """
        return float(self.validation[rules].item(quantity, statistic).value)

    @property
    def measured(self):
        """The feedback as an object ``tuken.epa.validate`` accepts."""
        return _Trace(self.time_s, self.speed_rpm, self.torque_ftlb)

    def slope_breakdown(self, quantity: str = "torque", ramp_rpm: float = 50.0,
                        high_rpm: float = 1700.0) -> dict:
        """Where the Table 5.1 slope's distance from 1 comes from (:func:`tuken.epa.slope_contributions`).

        The per-record contributions of ``quantity`` (engine values as validated) are summed over
        four groups of reference records: ``motoring`` (closed-rack records), ``ramp`` (the speed
        reference changes by more than ``ramp_rpm`` to the next second), ``high`` (the rest,
        reference speed above ``high_rpm``) and ``low`` (the rest).

        Parameters
        ----------
        quantity : str
            ``"torque"`` or ``"power"``.
        ramp_rpm : float
            Speed-reference change (rpm per second) that makes a record a ramp.
        high_rpm : float
            Reference speed (rpm) above which a record is ``high``.

        Returns
        -------
        dict
            ``motoring``, ``ramp``, ``high``, ``low`` and their sum ``total`` (= m - 1).

        Raises
        ------
        ValueError
            For another quantity, or a run with missing records (it stopped early).
        """
        cyc = self.reference
        n_ref, q_ref = cyc.speed_rpm, cyc.torque_ftlb
        if quantity == "torque":
            x, y = q_ref, self.torque_ftlb
        elif quantity == "power":
            x = n_ref * q_ref / FTLB_RPM_PER_BHP
            y = self.speed_rpm * self.torque_ftlb / FTLB_RPM_PER_BHP
        else:
            raise ValueError(f"quantity must be 'torque' or 'power', got {quantity!r}")
        if not (np.all(np.isfinite(y))):
            raise ValueError("the run has missing records (it stopped early)")
        c = slope_contributions(x, y)
        mot = np.asarray(cyc.motoring, bool)
        step = np.abs(np.diff(n_ref, append=n_ref[-1])) > ramp_rpm
        ramp = step & ~mot
        high = ~mot & ~ramp & (n_ref > high_rpm)
        low = ~mot & ~ramp & ~high
        out = {k: float(c[m].sum()) for k, m in
               (("motoring", mot), ("ramp", ramp), ("high", high), ("low", low))}
        out["total"] = float(c.sum())
        return out

    # ---- summaries
    def record(self) -> dict:
        """The run's summary record, JSON-safe (NaN and inf become None).

        The one serialiser of a run: a run of the results cache
        (:func:`tuken.run.save_campaign_results`), of :meth:`tuken.run.Campaign.as_dict`, and
        the core of :meth:`as_dict`.

        Returns
        -------
        dict
            ``seed``, ``verdict``, ``valid``, ``completed``, ``reasons``, ``abort_reason``,
            ``stopped_at_s``, ``n_measured``, ``configuration``, ``regression`` (the twelve Table 5.1 items,
            ``"<quantity>_<statistic>"``), ``work_deviation``, ``n_fallbacks``, ``timings_s``,
            ``strategy_info``.
        """
        return {
            "seed": self.seed, "verdict": self.verdict, "valid": self.valid, "completed": self.completed,
            "reasons": self.reasons, "abort_reason": self.abort_reason, "stopped_at_s": _f(self.stopped_at_s),
            "n_measured": self.n_measured,
            "regression": {f"{q}_{s}": _f(self.item(q, s)) for q, s in REGRESSION_ITEMS},
            "work_deviation": _f(self.report.work_deviation),
            "n_fallbacks": len(self.fallbacks),
            "configuration": _clean(self.configuration),
            "timings_s": _clean(self.timings),
            "strategy_info": _clean(self.strategy_info),
        }

    def as_dict(self, series: bool = False) -> dict:
        """Everything of the run but its per-period records, JSON-safe (``run.json``).

        Parameters
        ----------
        series : bool
            Add the per-second ``time_s``, ``speed_rpm`` and ``torque_ftlb`` (key ``series``).

        Returns
        -------
        dict
            :meth:`record` plus ``tuken_version``, ``strategy``, the work, every rule set's
            validation, the fallbacks and the cell's description (``cell``).
        """
        d = {"tuken_version": __version__, "strategy": self.strategy, **self.record(),
             "work_bhp_hr": _f(self.report.work_bhp_hr),
             "reference_work_bhp_hr": _f(self.report.reference_work_bhp_hr),
             "validation": {k: _clean(v.as_dict()) for k, v in self.validation.items()},
             "fallbacks": [{"time_s": _f(t), "reason": r} for t, r in self.fallbacks],
             "cell": _clean(self.cell_info)}
        if series:
            d["series"] = {"time_s": self.time_s.tolist(), "speed_rpm": _clean(self.speed_rpm.tolist()),
                           "torque_ftlb": _clean(self.torque_ftlb.tolist())}
        return d

    def to_text(self) -> str:
        """The run as text: verdict, fallbacks, and the Table 5.1 report or where the run stopped.

        Returns
        -------
        str
        """
        lines = [f"strategy {self.strategy}, seed {self.seed}: {self.verdict}"]
        cfg = self.configuration
        if cfg:
            lines.append(configuration_text(cfg))
        if self.fallbacks:
            lines.append(f"{len(self.fallbacks)} fallbacks, first at {self.fallbacks[0][0]:.1f} s: "
                         f"{self.fallbacks[0][1]}")
        if not self.completed:
            lines.append(self.stop_text)
            lines.append(f"the test is INVALID: not validated against Table 5.1 (regression items need "
                         f"the whole cycle); {self.n_measured} of {len(self.reference)} seconds were "
                         f"measured and are kept in the run")
        else:
            lines.append(self.report.to_text())
        return "\n".join(lines)

    def __str__(self):
        return self.to_text()

    def _repr_html_(self) -> str:
        import html
        head = (f"<p><b>{html.escape(self.strategy)}</b>, seed {self.seed}: "
                f"<b>{self.verdict}</b>")
        if not self.completed:
            return head + f" -- {html.escape(self.stop_text)}; {self.n_measured} seconds measured</p>"
        head += f"; {len(self.fallbacks)} fallbacks</p>"
        return head + self.report._repr_html_()

    # ---- figure
    def plot(self):
        """Reference and measured speed and torque, the errors, and the controller parameters over time (Fig 6.8).

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        c = self.control
        pkeys = [k for k in c if k.startswith(("theta", "R", "S", "T", "lam"))
                 and k not in ("t",)]
        nrows = 4 if pkeys else 3
        fig, axes = plt.subplots(nrows, 1, figsize=(10, 2.3 * nrows), sharex=True)
        ref = self.reference
        axes[0].plot(ref.time_s, ref.speed_rpm, lw=0.7, color="k", label="reference")
        axes[0].plot(self.time_s, self.speed_rpm, lw=0.7, color="C0", label="measured")
        axes[0].set_ylabel("speed (rpm)")
        axes[1].plot(ref.time_s, ref.torque_ftlb, lw=0.7, color="k", label="reference")
        axes[1].plot(self.time_s, self.torque_ftlb, lw=0.7, color="C1", label="measured")
        axes[1].set_ylabel("engine torque (ft-lb)")
        axes[2].plot(self.time_s, self.torque_ftlb - ref.torque_ftlb, lw=0.6, color="C1",
                     label="torque error (ft-lb)")
        axes[2].plot(self.time_s, (self.speed_rpm - ref.speed_rpm) / 10.0, lw=0.6, color="C0",
                     label="speed error / 10 (rpm)")
        axes[2].set_ylabel("error")
        if pkeys:
            for k in pkeys[:8]:
                axes[3].plot(c["t"], c[k], lw=0.7, label=k)
            axes[3].set_ylabel("parameters")
        for t, _ in self.fallbacks[:200]:
            axes[-1].axvline(t, color="r", lw=0.3, alpha=0.3)
        for a in axes:
            a.grid(True, alpha=0.3)
            a.legend(loc="upper right", fontsize=7, ncol=4)
        axes[-1].set_xlabel("time (s)")
        axes[0].set_title(f"{self.strategy}, seed {self.seed}: {self.verdict}"
                          + ("" if self.completed else f"\n{self.stop_text}"), fontsize=9)
        fig.tight_layout()
        return fig

    # ---- persistence
    def save(self, directory) -> Path:
        """Write the run to a directory.

        Parameters
        ----------
        directory : path
            Created if needed; receives ``run.csv`` (per-second records), ``control.csv``
            (per-period records) and ``run.json`` (:meth:`as_dict`: strategy, seed, cell, package
            version, validation).

        Returns
        -------
        pathlib.Path
            The directory.
        """
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        ref = self.reference
        cols = {"time_s": self.time_s, "ref_speed_rpm": ref.speed_rpm, "ref_torque_ftlb": ref.torque_ftlb,
                "ref_load_torque_ftlb": ref.load_torque_ftlb, "speed_rpm": self.speed_rpm,
                "load_torque_ftlb": self.load_torque_ftlb, "torque_ftlb": self.torque_ftlb}
        _write_csv(d / "run.csv", cols)
        _write_csv(d / "control.csv", self.control)
        with open(d / "run.json", "w") as fh:
            json.dump(self.as_dict(), fh, indent=2)
        return d


def _failure_text(i) -> str:
    if i.low is None and i.high is None:   # tuken.epa's "measurement missing" item has no limits
        return f"{i.name}: {i.basis or 'not computed'}"
    return f"{i.name} = {i.value:.4g} outside {i.limit_text()}"


@dataclass(frozen=True)
class _Trace:
    time_s: np.ndarray
    speed_rpm: np.ndarray
    torque_ftlb: np.ndarray


def _f(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _clean(obj):
    """JSON-safe copy: numpy -> lists/floats, NaN/inf -> None."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return _f(obj)
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)


def _write_csv(path, cols: dict):
    keys = list(cols)
    arrs = [np.asarray(cols[k], dtype=float) for k in keys]
    n = max((a.size for a in arrs), default=0)
    with open(path, "w") as fh:
        fh.write(",".join(keys) + "\n")
        for i in range(n):
            fh.write(",".join(("" if i >= a.size or not math.isfinite(a[i]) else repr(float(a[i])))
                              for a in arrs) + "\n")


def failed_run(strategy: str, seed: int, cycle: ReferenceCycle, error: BaseException) -> CycleRun:
    """The record of a run whose task failed (its worker died, or it raised).

    Parameters
    ----------
    strategy : str
        Strategy name.
    seed : int
        Seed of the run.
    cycle : ReferenceCycle
        The reference the run was to follow.
    error : BaseException
        What happened.

    Returns
    -------
    CycleRun
        INVALID, nothing measured, ``abort_reason`` naming the failure,
        ``strategy_info["task_failed"]``.
    """
    reason = f"task failed: {type(error).__name__}: {error}"
    nan = np.full(len(cycle), np.nan)
    validation = {rules: validate(cycle, _Trace(cycle.time_s, nan, nan), rules) for rules in RULES}
    return CycleRun(strategy=strategy, seed=int(seed), reference=cycle, time_s=cycle.time_s.copy(),
                    speed_rpm=nan, load_torque_ftlb=nan.copy(), torque_ftlb=nan.copy(), control={},
                    fallbacks=(), validation=validation, completed=False, abort_reason=reason,
                    strategy_info={"task_failed": reason})



def configuration_text(cfg: dict) -> str:
    """One line: the configuration a run used (:attr:`CycleRun.configuration`).

    Parameters
    ----------
    cfg : dict
        A run's configuration.

    Returns
    -------
    str
    """
    if cfg.get("fixed_controller") and cfg.get("model") == "engine":
        return f"controller: {cfg['fixed_controller']}"
    parts = [f"configuration {cfg.get('name')}"]
    if cfg.get("estimator"):
        parts.append(f"estimator {cfg['estimator']}")
    if cfg.get("tau_s") is not None:
        parts.append(f"tau {cfg['tau_s']:.2f} s")
    if cfg.get("observer_rule") is not None:
        parts.append(f"observer rule {cfg['observer_rule']}")
    if cfg.get("models"):
        parts.append("models " + ",".join(str(m) for m in cfg["models"]))
    if cfg.get("modified"):
        parts.append("modified: " + ", ".join(cfg["modified"]))
    text = "; ".join(parts)
    if cfg.get("fixed_controller"):
        text += f" ({cfg['fixed_controller']})"
    return text
