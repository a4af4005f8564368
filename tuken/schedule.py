"""The normalised EPA schedule and its file: :class:`Schedule`, :func:`load_schedule`.

Dissertation Section 5.1 (1199 one-second records of speed and torque in per cent).  A file
that cannot be read ends in a one-line :class:`CycleFileError` naming the file and the line,
before any work is done.  :mod:`tuken.cycle` re-exports everything here.
"""
from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

__all__ = ["CycleFileError", "Schedule", "load_schedule", "N_RECORDS", "MAX_SCHEDULE_BYTES", "MAX_GAP_S",
           "SPEED_PCT_RANGE", "TORQUE_PCT_RANGE", "SHIPPED_SCHEDULE"]

#: Number of one-second records in the heavy-duty FTP (Section 5.1: n = 1199).
N_RECORDS = 1199
#: largest schedule file read (bytes): the CFR table is about 30 kB
MAX_SCHEDULE_BYTES = 2_000_000
#: longest run of seconds a file may leave out (filled by repeating the last record); the
#: longest constant run of the schedule is 53 s, which Part 1036 lists once
MAX_GAP_S = 60
#: accepted normalised speed (%): the schedule itself spans -2.1 .. 111.9 %
SPEED_PCT_RANGE = (-5.0, 120.0)
#: accepted normalised torque (%): 0..100 on records that fire, -100..100 on motoring rows
TORQUE_PCT_RANGE = (-100.0, 100.0)

SHIPPED_SCHEDULE = "hd_ftp_reconstructed.csv"


class CycleFileError(ValueError):
    """A cycle file could not be read. The message names the file, the line and the problem.

    Parameters
    ----------
    path : str
        The file.
    line : int or None
        Its line (1-based), None for the file as a whole.
    problem : str
        What is wrong.
    """

    def __init__(self, path: str, line: int | None, problem: str):
        self.path = path
        self.line = line
        self.problem = problem
        where = f"{path}, line {line}" if line is not None else path
        super().__init__(f"{where}: {problem}")


# --------------------------------------------------------------------------------------
# the normalised schedule
# --------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Schedule:
    """A normalised 1 Hz duty-cycle schedule.

    Attributes
    ----------
    time_s : seconds, 1 .. n
    speed_pct : per cent of (rated - idle) above idle (Eq 5.1)
    torque_pct : per cent of the maximum torque at that speed; NaN on closed-rack motoring records
    motoring : True where the record is closed-rack motoring ("M" in the CFR table)
    source : where the data came from (a path, or the shipped file's name)
    """

    time_s: np.ndarray
    speed_pct: np.ndarray
    torque_pct: np.ndarray
    motoring: np.ndarray
    source: str = ""

    def __len__(self) -> int:
        return int(self.time_s.size)

    @property
    def duration_s(self) -> float:
        """Length of the cycle in seconds (one record per second)."""
        return float(len(self))

    def summary(self) -> dict:
        """Counts a reader checks first.

        Returns
        -------
        dict
            ``source``, ``records``, ``duration_s``, ``motoring_records``, ``idle_records`` and the
            speed and torque ranges (per cent).
        """
        idle = (self.speed_pct == 0) & (np.nan_to_num(self.torque_pct) == 0) & ~self.motoring
        return {
            "source": self.source,
            "records": len(self),
            "duration_s": self.duration_s,
            "motoring_records": int(self.motoring.sum()),
            "idle_records": int(idle.sum()),
            "speed_pct_range": (float(self.speed_pct.min()), float(self.speed_pct.max())),
            "torque_pct_range": (float(np.nanmin(self.torque_pct)), float(np.nanmax(self.torque_pct))),
        }

    def plot(self, ax=None, motoring_value: float = -10.0):
        """Figure 5.1: the normalised speed and torque trajectories.

        Parameters
        ----------
        ax : sequence of two matplotlib Axes, optional
            Where to draw (default a new figure).
        motoring_value : float
            As in the dissertation, closed-rack motoring records are drawn at this torque
            (-10 %) "for clarity".

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        if ax is None:
            fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
        else:
            axes = ax
            fig = axes[0].figure
        torque = np.where(self.motoring, motoring_value, self.torque_pct)
        axes[0].plot(self.time_s, self.speed_pct, lw=0.8)
        axes[0].set_ylabel("speed (%)")
        axes[1].plot(self.time_s, torque, lw=0.8, color="C1")
        axes[1].set_ylabel("torque (%)")
        axes[1].set_xlabel("time (s)")
        axes[0].set_title("Normalised EPA heavy-duty transient cycle (motoring drawn at "
                          f"{motoring_value:g} %)")
        for a in axes:
            a.grid(True, alpha=0.3)
        fig.tight_layout()
        return fig


def _read_text(path) -> tuple[str, str]:
    if path is None:
        ref = resources.files("tuken.data").joinpath(SHIPPED_SCHEDULE)
        return ref.read_text(encoding="utf-8"), f"tuken/data/{SHIPPED_SCHEDULE}"
    p = Path(path)
    import os
    import stat
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise CycleFileError(str(p), None, "file not found") from None
    except OSError as exc:
        raise CycleFileError(str(p), None, f"cannot be read ({exc.strerror})") from None
    if not stat.S_ISREG(st.st_mode):
        kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "not a regular file")
        raise CycleFileError(str(p), None, f"is {kind}; a schedule must be a regular text file")
    if st.st_size > MAX_SCHEDULE_BYTES:
        raise CycleFileError(str(p), None, f"{st.st_size} bytes: too large for a schedule "
                                           f"(limit {MAX_SCHEDULE_BYTES} bytes; the CFR table is about 30 kB)")
    try:
        return p.read_text(encoding="utf-8-sig"), str(p)
    except FileNotFoundError:
        raise CycleFileError(str(p), None, "file not found") from None
    except UnicodeDecodeError as exc:
        raise CycleFileError(str(p), None, f"not a text file ({exc.reason})") from None


def _split(line: str) -> list[str]:
    if "," in line:
        return [c.strip() for c in next(csv.reader([line]))]
    if ";" in line:
        return [c.strip() for c in line.split(";")]
    if "\t" in line:                      # tab-separated: an empty field (motoring torque) is a field
        return [c.strip() for c in line.split("\t")]
    return line.split()


_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


def _number(text: str, src: str, lineno: int, what: str) -> float:
    text = text.strip()
    if text.lower() in ("nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity", "+infinity", "-infinity"):
        raise CycleFileError(src, lineno, f"{what} is {text!r} (NaN or infinite values are not allowed)")
    if not _NUMBER.fullmatch(text):            # float() would read "5_0" as 50
        raise CycleFileError(src, lineno, f"{what} is not a number: {text!r}")
    value = float(text)
    if not math.isfinite(value):
        raise CycleFileError(src, lineno, f"{what} is {text!r} (NaN or infinite values are not allowed)")
    return value


_MOTORING_MARKS = {"m", "ct", "cm"}  # "M" in 40 CFR 86 App. I / Part 1036 App. B; "CT" seen in some copies


def load_schedule(path: str | Path | None = None, *, expected_records: int | None = N_RECORDS) -> Schedule:
    """Load a normalised transient-cycle schedule.

    Parameters
    ----------
    path
        ``None`` loads the shipped reconstruction of the EPA heavy-duty diesel schedule.
        Otherwise a text file in one of two layouts:

        * the project's CSV: header ``time_s,speed_pct,torque_pct,motoring``; ``motoring`` is 0/1
          and ``torque_pct`` is empty on motoring rows;
        * a copy of the official CFR table (40 CFR 86 App. I (f)(2) or 40 CFR 1036 App. B),
          three columns ``time, speed %, torque %`` separated by commas, tabs or spaces, with any
          number of leading title/header lines; closed-rack motoring is the letter ``M`` in the
          torque column.

        In either layout, seconds that are missing from the time column (Part 1036 lists a run of
        equal 1 Hz records only once) are filled by repeating the last listed record.
    expected_records
        The number of one-second records the schedule must have after filling (1199 for the
        heavy-duty FTP, Section 5.1).  ``None`` accepts any length.

    Raises
    ------
    CycleFileError
        For a file that is not a regular file (a FIFO, a device) or larger than
        :data:`MAX_SCHEDULE_BYTES`, a missing column, text in a number field, NaN, a time that
        does not increase, a gap of more than :data:`MAX_GAP_S` seconds, a time beyond the
        cycle, a speed outside :data:`SPEED_PCT_RANGE`, a torque outside
        :data:`TORQUE_PCT_RANGE` or negative on a record that is not motoring, a record count
        other than ``expected_records``, or an unknown motoring mark.  The message names the
        file and line.

    Returns
    -------
    Schedule
    """
    text, src = _read_text(path)
    lines = text.splitlines()
    rows: list[tuple[int, float, float, bool]] = []  # (time, speed, torque, motoring)
    header_cols: list[str] | None = None
    data_started = False
    for lineno, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = _split(line)
        if not data_started:
            try:
                float(cells[0])
            except ValueError:
                # a title or header line; remember the last one that looks like column names
                header_cols = [c.lower() for c in cells]
                continue
            data_started = True
            if header_cols is not None and "time_s" in header_cols:
                missing = [c for c in ("time_s", "speed_pct", "torque_pct", "motoring") if c not in header_cols]
                if missing:
                    raise CycleFileError(src, lineno - 1, f"missing column(s): {', '.join(missing)}")
        layout_csv = header_cols is not None and "time_s" in header_cols
        ncols = len(header_cols) if layout_csv else 3
        if len(cells) < ncols:
            raise CycleFileError(src, lineno, f"expected {ncols} columns, found {len(cells)}: {line!r}")
        if layout_csv:
            col = {name: cells[i] for i, name in enumerate(header_cols) if i < len(cells)}
            t = _number(col["time_s"], src, lineno, "time_s")
            speed = _number(col["speed_pct"], src, lineno, "speed_pct")
            mot_text = col["motoring"].strip()
            if mot_text not in ("0", "1"):
                raise CycleFileError(src, lineno, f"motoring must be 0 or 1, found {mot_text!r}")
            motoring = mot_text == "1"
            tq_text = col["torque_pct"].strip()
            if motoring:
                torque = float("nan") if tq_text == "" else _number(tq_text, src, lineno, "torque_pct")
                if torque > 0:
                    raise CycleFileError(src, lineno, f"torque_pct {torque:g} % on a motoring row (motoring=1): a "
                                                      f"closed-rack motoring record has no positive torque; leave "
                                                      f"it empty, or set motoring=0")
            else:
                if tq_text == "":
                    raise CycleFileError(src, lineno, "torque_pct is empty on a record that is not motoring")
                torque = _number(tq_text, src, lineno, "torque_pct")
        else:
            t = _number(cells[0], src, lineno, "time")
            speed = _number(cells[1], src, lineno, "speed %")
            tq_text = cells[2]
            if tq_text.lower() in _MOTORING_MARKS:
                motoring, torque = True, float("nan")
            else:
                motoring, torque = False, _number(tq_text, src, lineno, "torque %")
        if t != int(t):
            raise CycleFileError(src, lineno, f"time must be a whole number of seconds, found {t!r}")
        if rows and t <= rows[-1][0]:
            raise CycleFileError(src, lineno, f"time {t:g} s does not increase (previous {rows[-1][0]} s)")
        if not rows and t < 0:
            raise CycleFileError(src, lineno, f"negative time {t:g} s")
        lo, hi = SPEED_PCT_RANGE
        if not lo <= speed <= hi:
            raise CycleFileError(src, lineno, f"speed {speed:g} % outside {lo:g} .. {hi:g} % (normalised speed)")
        tlo, thi = TORQUE_PCT_RANGE
        if math.isfinite(torque) and not tlo <= torque <= thi:
            raise CycleFileError(src, lineno, f"torque {torque:g} % outside {tlo:g} .. {thi:g} %")
        if not motoring and torque < 0:
            raise CycleFileError(src, lineno, f"negative torque {torque:g} % on a record that is not motoring "
                                              f"(mark closed-rack motoring with M, or motoring=1 in the CSV)")
        if expected_records is not None and rows and t - rows[0][0] >= expected_records:
            raise CycleFileError(src, lineno, f"time {t:g} s is beyond the {expected_records}-s cycle "
                                              f"(which starts at {rows[0][0]} s)")
        if rows and t - rows[-1][0] - 1 > MAX_GAP_S:
            raise CycleFileError(src, lineno, f"{t - rows[-1][0] - 1:g} s missing between {rows[-1][0]} s and "
                                              f"{t:g} s (at most {MAX_GAP_S} s are filled)")
        # fill the seconds Part 1036 leaves out by repeating the last listed record
        if rows:
            for missing_t in range(rows[-1][0] + 1, int(t)):
                rows.append((missing_t, *rows[-1][1:]))
        rows.append((int(t), speed, torque, motoring))
    if not rows:
        raise CycleFileError(src, None, "no data records found")
    if expected_records is not None and len(rows) != expected_records:
        raise CycleFileError(
            src, None,
            f"wrong record count: {len(rows)} one-second records (after filling gaps), expected {expected_records}")
    arr = np.array([r[:3] for r in rows], dtype=float)
    return Schedule(
        time_s=arr[:, 0],
        speed_pct=arr[:, 1],
        torque_pct=arr[:, 2],
        motoring=np.array([r[3] for r in rows], dtype=bool),
        source=src,
    )
