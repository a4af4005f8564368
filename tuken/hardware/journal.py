"""Append-only run journal: every sample and event is on disk as soon as it is taken.

One JSON object per line.  Samples: ``{"k":"s","t":..,"n":..,"speed":..,"torque":..,
"pos_v":..}``; events: ``{"k":"e","t":..,"event":"command"|"speed_ref"|"trip"|...,
...}``.  The file is opened line-buffered, so each line reaches the operating system
when it is written: a crash or a ``kill -9`` of the Python process loses nothing
already measured.  ``fsync=True`` additionally forces every line to the disk (survives a
power loss; costs a disk flush per sample).  :func:`read_journal` tolerates a truncated
last line.
"""
from __future__ import annotations

import json
import math
import os

import numpy as np

__all__ = ["Journal", "read_journal", "journal_samples"]


def _num(v: float) -> str:
    return repr(float(v)) if math.isfinite(v) else ("NaN" if v != v else ("Infinity" if v > 0 else "-Infinity"))


class Journal:
    """Append-only journal at ``path`` (created if missing, appended to if present)."""

    def __init__(self, path, fsync: bool = False):
        self.path = os.fspath(path)
        self.fsync = bool(fsync)
        self._f = open(self.path, "a", buffering=1, encoding="utf-8")
        self.n_samples = 0

    @property
    def closed(self) -> bool:
        return self._f.closed

    def _write(self, line: str) -> None:
        if self._f.closed:
            raise ValueError(f"journal {self.path} is closed")
        self._f.write(line)
        if self.fsync:
            self._f.flush()
            os.fsync(self._f.fileno())

    def sample(self, t: float, speed: float, torque: float, pos_v: float) -> None:
        """Append one measurement (fast path: no json.dumps)."""
        self._write(f'{{"k":"s","t":{_num(t)},"n":{self.n_samples},"speed":{_num(speed)},'
                    f'"torque":{_num(torque)},"pos_v":{_num(pos_v)}}}\n')
        self.n_samples += 1

    def event(self, t: float, event: str, **data) -> None:
        """Append an event (commands, references, trips, procedure steps)."""
        d = {"k": "e", "t": float(t), "event": str(event)}
        d.update(data)
        self._write(json.dumps(d, default=str) + "\n")

    def close(self) -> None:
        if not self._f.closed:
            self._f.flush()
            self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def read_journal(path) -> list[dict]:
    """All complete lines of a journal as dicts (a truncated last line is skipped)."""
    out = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            if not line.endswith("\n"):
                break
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                break
    return out


def journal_samples(path) -> dict:
    """The samples of a journal as arrays: ``t``, ``speed``, ``torque``, ``pos_v``."""
    rows = [r for r in read_journal(path) if r.get("k") == "s"]
    return {k: np.array([r[k] for r in rows], dtype=float) for k in ("t", "speed", "torque", "pos_v")}
