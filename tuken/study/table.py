"""The table of a study: its parameters, their nominal values, its rows on disk, and :class:`Study`."""
from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tuken.cycle import denormalize
from tuken.epa import validate
from tuken.plant.blocks import firing_delay_s
from tuken.plant.engine import load_calibrated
from tuken.run import REGRESSION_ITEMS

__all__ = ["Parameter", "PARAMETERS", "COLUMNS", "nominal", "Study", "table_5_1_limits"]


@dataclass(frozen=True)
class Parameter:
    """One cell parameter a study can vary: ``name``, ``unit``, what it is, its valid range."""
    name: str
    unit: str
    description: str
    low: float
    high: float
    integer: bool = False


PARAMETERS = {p.name: p for p in (
    Parameter("gain", "x nominal", "throttle-torque gain (multiple of the calibrated K_e, Eq 3.6)", 0.05, 20.0),
    Parameter("delay", "s", "dead time of the throttle path at 1200 rpm (latency + injection lag + Eq 3.5)",
              0.0, 0.9),
    Parameter("gov_damping", "", "damping ratio of the governor's metering valve (Eq 3.1)", 0.01, 5.0),
    Parameter("gov_wn", "rad/s", "natural frequency of the governor's metering valve (Eq 3.1)", 1.0, 200.0),
    Parameter("prefilter", "rad/s", "analog torque prefilter bandwidth (Section 5.5)", 0.1, 100.0),
    Parameter("noise", "x nominal", "multiple of the measurement and combustion noise levels", 0.0, 20.0),
    Parameter("loss", "", "probability that a command of 5 counts or less is lost (Section 5.6)", 0.0, 1.0),
    Parameter("turbo", "", "1: turbocharged; 0: turbocharger removed (Section 6.6)", 0.0, 1.0, integer=True),
)}

_STR_COLS = ("strategy", "verdict", "stop_reason", "task_failed")
_BOOL_COLS = ("valid", "completed")
_ITEM_COLS = tuple(f"{q}_{s}" for q, s in REGRESSION_ITEMS)
_RUN_COLS = ("strategy", "seed") + _ITEM_COLS + ("work_deviation", "verdict", "valid", "completed",
                                                 "stop_reason", "stopped_at_s", "n_fallbacks", "task_failed",
                                                 "wall_s")
COLUMNS = tuple(PARAMETERS) + _RUN_COLS


def _idle_firing_delay() -> float:
    return firing_delay_s(1200.0)


def _calibrated():
    return load_calibrated()


def nominal() -> dict:
    """The parameter values of the shipped (calibrated) cell: the centre of a study."""
    p = _calibrated()
    keff = p.gov_k_n_m
    return {"gain": 1.0,
            "delay": p.act_latency_s + p.injection_lag_s + _idle_firing_delay(),
            "gov_damping": p.gov_beta_ns_m / (2.0 * math.sqrt(keff * p.gov_me_kg)),
            "gov_wn": math.sqrt(keff / p.gov_me_kg),
            "prefilter": 1.45, "noise": 1.0, "loss": 0.0, "turbo": 1}


def _key(row_or_point: dict, strategy=None, seed=None) -> tuple:
    pt = tuple(f"{float(row_or_point[k]):.10g}" for k in PARAMETERS)
    return (strategy if strategy is not None else row_or_point["strategy"],
            int(seed if seed is not None else row_or_point["seed"])) + pt


# --------------------------------------------------------------------------------------
# the table
# --------------------------------------------------------------------------------------
def _fmt(v) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    return str(v)


_INT = re.compile(r"-?[0-9]+")
_FLOAT = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_VERDICTS = ("VALID", "INVALID")


def _parse(col: str, text: str):
    """One field of ``study.csv``, parsed strictly (as :func:`_fmt` writes it); ValueError naming the column."""
    if col in _STR_COLS:
        if col == "verdict" and text not in _VERDICTS:
            raise ValueError(f"column verdict: {text!r} is neither VALID nor INVALID")
        if col == "strategy":
            from tuken.strategies import STRATEGY_NAMES
            if text not in STRATEGY_NAMES:
                raise ValueError(f"column strategy: unknown strategy {text!r}")
        return text
    if col in _BOOL_COLS:
        if text not in ("0", "1"):
            raise ValueError(f"column {col}: {text!r} is not 0 or 1")
        return text == "1"
    if col in ("seed", "n_fallbacks", "turbo"):
        if not _INT.fullmatch(text):
            raise ValueError(f"column {col}: {text!r} is not an integer")
        return int(text)
    if text == "":
        return math.nan
    if not _FLOAT.fullmatch(text):
        raise ValueError(f"column {col}: {text!r} is not a number")
    return float(text)


class _Writer:
    """Appends rows to ``study.csv`` as they arrive (flushed, so a killed study keeps them).

    A last row cut short by a kill (no line end) is removed first: it is re-run, never
    completed by the next row's line end.
    """

    def __init__(self, path: Path):
        new = not path.exists() or path.stat().st_size == 0
        if not new:
            with open(path, "rb+") as fh:
                data = fh.read()
                if not data.endswith(b"\n"):
                    fh.truncate(data.rfind(b"\n") + 1)
        self.fh = open(path, "a", newline="")
        self.w = csv.writer(self.fh, lineterminator="\n")
        if new:
            self.w.writerow(COLUMNS)
            self.fh.flush()

    def write(self, row: dict) -> None:
        self.w.writerow([_fmt(row[c]) for c in COLUMNS])
        self.fh.flush()

    def close(self) -> None:
        self.fh.close()


def _read_rows(path: Path) -> list[dict]:
    """The rows of ``study.csv``: strictly parsed, one per (strategy, point, seed).

    A last row without its line end (cut by a kill) is left out (it is run again); a failed
    task's row is replaced by a later row of the same key (its re-run on resume).  Anything
    else -- a field that does not parse, a verdict that does not match ``valid``, two rows of
    one key -- is a ValueError naming the file and the line.
    """
    with open(path, newline="") as fh:
        text = fh.read()
    if text and not text.endswith("\n"):
        text = text[:text.rfind("\n") + 1]          # the row cut by a kill: dropped, re-run
    r = csv.reader(io.StringIO(text))
    head = next(r, None)
    if head is None:
        return []
    if tuple(head) != COLUMNS:
        raise ValueError(f"{path}, line 1: not a study table (columns {head[:4]}...)")
    rows: dict = {}
    lines: dict = {}
    for line_no, rec in enumerate(r, start=2):
        if len(rec) != len(COLUMNS):
            raise ValueError(f"{path}, line {line_no}: {len(rec)} fields, a study row has {len(COLUMNS)}")
        try:
            row = {c: _parse(c, t) for c, t in zip(COLUMNS, rec)}
            _check_point({k: row[k] for k in PARAMETERS}, "point")
        except ValueError as exc:
            raise ValueError(f"{path}, line {line_no}: {exc}") from None
        if row["valid"] != (row["verdict"] == "VALID"):
            raise ValueError(f"{path}, line {line_no}: valid = {int(row['valid'])} contradicts verdict "
                             f"{row['verdict']}")
        k = _key(row)
        if k in rows and not rows[k]["task_failed"]:
            raise ValueError(f"{path}, line {line_no}: duplicate of line {lines[k]} (strategy {row['strategy']}, "
                             f"seed {row['seed']}, the same point); a study holds each run once")
        rows[k], lines[k] = row, line_no
    return list(rows.values())


def _check_point(point: dict, where: str = "point") -> dict:
    for k, v in point.items():
        p = PARAMETERS[k]
        if not (math.isfinite(v) and p.low <= v <= p.high):
            raise ValueError(f"{where}: {k} = {v!r} outside its range {p.low:g}..{p.high:g} {p.unit}".rstrip())
    return point


class Study:
    """The tidy table of a plant-variation study: one row per cycle.

    ``rows``: dicts with the columns :data:`COLUMNS` (every parameter, ``strategy``,
    ``seed``, the twelve Table 5.1 items ``speed_se`` ... ``power_b``, ``work_deviation``,
    ``verdict``, ``valid``, ``completed``, ``stop_reason``, ``stopped_at_s``,
    ``n_fallbacks``, ``task_failed``, ``wall_s``); ``vary``: the parameters the study
    varies; ``strategies``; ``meta``: what was run (cycle length, seeds, version, wall time).
    """

    def __init__(self, rows, vary, strategies, meta=None):
        order = {s: i for i, s in enumerate(strategies)}
        self.rows = sorted(rows, key=lambda r: (order.get(r["strategy"], len(order)),) + _key(r)[2:]
                           + (r["seed"],))
        self.vary = tuple(vary)
        self.strategies = tuple(strategies)
        self.meta = dict(meta or {})

    def __len__(self) -> int:
        return len(self.rows)

    def column(self, name: str, strategy: str | None = None) -> np.ndarray:
        vals = [r[name] for r in self.rows if strategy is None or r["strategy"] == strategy]
        return np.asarray(vals, dtype=object if name in _STR_COLS else float)

    @property
    def failed(self) -> list[dict]:
        """Rows whose task failed (dead worker, exception): strategy, seed, parameters, reason."""
        return [r for r in self.rows if r["task_failed"]]

    def points(self) -> list[tuple]:
        """The distinct values of the varied parameters, in table order."""
        seen = []
        for r in self.rows:
            p = tuple(r[k] for k in self.vary)
            if p not in seen:
                seen.append(p)
        return seen

    def valid_rate(self, strategy: str) -> dict:
        """``{point: (n_valid, n)}`` of ``strategy`` (point: values of :attr:`vary`)."""
        out: dict = {}
        for r in self.rows:
            if r["strategy"] != strategy:
                continue
            p = tuple(r[k] for k in self.vary)
            v, n = out.get(p, (0, 0))
            out[p] = (v + bool(r["valid"]), n + 1)
        return out

    def failing_items(self, strategy: str) -> dict:
        """How often each Table 5.1 item is outside its limits in ``strategy``'s completed
        invalid runs, ``{"torque_r2": 12, ...}`` (most frequent first), and for the runs
        that did not complete, the kind of stop (``"stopped: cell safety stop: implausible
        torque"``, ``"stopped: unstable: RMS load-torque error"`` ...: the stop reason up to
        its first number)."""
        import re
        lim = table_5_1_limits()
        out: dict = {}
        for r in self.rows:
            if r["strategy"] != strategy or r["valid"]:
                continue
            if not r["completed"]:
                kind = re.split(r"[-\d(]", r["stop_reason"] or "unknown", maxsplit=1)[0].strip(" :,")
                kind = re.sub(r"\s+(at|of)$", "", kind)
                out[f"stopped: {kind}"] = out.get(f"stopped: {kind}", 0) + 1
                continue
            for col, (lo, hi) in lim.items():
                v = r[col]
                if not (math.isfinite(v) and (lo is None or v >= lo) and (hi is None or v <= hi)):
                    out[col] = out.get(col, 0) + 1
        return dict(sorted(out.items(), key=lambda kv: -kv[1]))

    def summary(self) -> str:
        lines = [f"plant-variation study: {len(self.rows)} cycles, varying {', '.join(self.vary) or 'nothing'}"]
        for s in self.strategies:
            rate = self.valid_rate(s)
            v = sum(a for a, _ in rate.values())
            n = sum(b for _, b in rate.values())
            full = sum(1 for a, b in rate.values() if a == b)
            lines.append(f"  {s:<16} {v}/{n} valid; all seeds valid at {full} of {len(rate)} points")
        if self.failed:
            lines.append(f"  {len(self.failed)} failed tasks: " + "; ".join(
                f"{r['strategy']} seed {r['seed']} ({r['task_failed']})" for r in self.failed[:3]))
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self.summary()

    def to_csv(self, path) -> Path:
        """Write the table (the format of ``study.csv``; NaN as an empty field)."""
        path = Path(path)
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(COLUMNS)
            for r in self.rows:
                w.writerow([_fmt(r[c]) for c in COLUMNS])
        return path

    def to_parquet(self, path) -> Path:
        """Write the table as Parquet (needs ``pyarrow``, not a dependency of tuken)."""
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise RuntimeError("to_parquet needs pyarrow (pip install pyarrow); to_csv needs nothing") from None
        cols = {c: [r[c] for r in self.rows] for c in COLUMNS}
        pq.write_table(pa.table(cols), str(path))
        return Path(path)

    def plot(self, x: str | None = None, y: str | None = None):
        """Valid-rate maps, one panel per strategy.

        With two varied parameters (or ``x`` and ``y`` named), each panel is a map of the
        fraction of valid tests (Table 5.1 hot) over the grid, the cell text giving
        ``valid/seeds``, the nominal cell marked with a cross; with one, valid rate
        against the parameter.  Points differing in the other parameters are pooled.
        Returns the Figure.
        """
        import matplotlib.pyplot as plt
        names = [v for v in self.vary]
        x = x or (names[0] if names else None)
        y = y or (names[1] if len(names) > 1 else None)
        if x is None:
            raise ValueError("the study varies no parameter: nothing to map")
        for a in (x, y):
            if a is not None and a not in PARAMETERS:
                raise ValueError(f"unknown parameter {a!r}")
        nom = nominal()
        n = len(self.strategies)
        if y is None:
            fig, ax = plt.subplots(figsize=(6, 3.5))
            for s in self.strategies:
                agg = self._pool(s, (x,))
                xs = sorted(agg)
                ax.plot([p[0] for p in xs], [agg[p][0] / agg[p][1] for p in xs], "o-", label=s)
            ax.axvline(nom[x], color="k", lw=0.6, ls=":")
            ax.set_xlabel(_label(x))
            ax.set_ylabel("valid tests (fraction)")
            ax.set_ylim(-0.05, 1.05)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
            fig.tight_layout()
            return fig
        ncol = min(n, 2 if n == 4 else 3)
        nrow = int(math.ceil(n / ncol))
        # 3.1 in per panel and 9-pt text: at least 9 px high in the book at 1280 px (the PNG is scaled
        # to the text column)
        fig, axes = plt.subplots(nrow, ncol, figsize=(3.1 * ncol, 3.0 * nrow), squeeze=False, layout="constrained")
        im = None
        for ax, s in zip(axes.flat, self.strategies):
            agg = self._pool(s, (x, y))
            xs = sorted({p[0] for p in agg})
            ys = sorted({p[1] for p in agg})
            z = np.full((len(ys), len(xs)), np.nan)
            for (px, py), (v, m) in agg.items():
                z[ys.index(py), xs.index(px)] = v / m
                ax.text(xs.index(px), ys.index(py), f"{v}/{m}", ha="center", va="center", fontsize=9,
                        color="k" if v / m > 0.35 else "w")
            im = ax.imshow(z, origin="lower", cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
            ax.set_xticks(range(len(xs)), [f"{v:.3g}" for v in xs], fontsize=9)
            ax.set_yticks(range(len(ys)), [f"{v:.3g}" for v in ys], fontsize=9)
            ax.set_xlabel(_label(x), fontsize=9)
            ax.set_ylabel(_label(y), fontsize=9)
            ax.plot(np.interp(nom[x], xs, range(len(xs))), np.interp(nom[y], ys, range(len(ys))),
                    "kx", ms=9, mew=2)
            ax.set_title(s, fontsize=10)
        for ax in list(axes.flat)[n:]:
            ax.set_visible(False)
        if im is not None:
            fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.8, label="valid tests (fraction)")
        return fig

    def _pool(self, strategy: str, names: tuple) -> dict:
        out: dict = {}
        for r in self.rows:
            if r["strategy"] != strategy:
                continue
            p = tuple(r[k] for k in names)
            v, n = out.get(p, (0, 0))
            out[p] = (v + bool(r["valid"]), n + 1)
        return out


def table_5_1_limits() -> dict:
    """``{"speed_se": (None, 100.0), "speed_m": (0.97, 1.03), ...}``: the Table 5.1 (hot)
    limits of every regression item for the John Deere engine (as :func:`tuken.epa.validate`
    applies them)."""
    cyc = denormalize()
    rep = validate(cyc, cyc, "1991-hot")
    return {f"{i.quantity}_{i.statistic}": (i.low, i.high) for i in rep.items}


def _label(name: str) -> str:
    p = PARAMETERS[name]
    return f"{name} ({p.unit})" if p.unit else name
