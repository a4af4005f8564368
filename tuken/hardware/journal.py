"""Append-only run journal: every sample and event is on disk as soon as it is taken.

One JSON object per line.  Samples: ``{"k":"s","t":..,"n":..,"speed":..,"torque":..,
"pos_v":..}``; events: ``{"k":"e","t":..,"event":"command"|"speed_ref"|"trip"|...,
...}``.  The file is opened line-buffered, so each line reaches the operating system
when it is written: a crash or a ``kill -9`` of the Python process loses nothing
already measured.  ``fsync=True`` additionally forces every line to the disk (survives a
power loss; costs a disk flush per sample).  :func:`read_journal` tolerates a truncated
last line.

A journal holds one run: its first line is a header (``{"k":"h","run":..,"pid":..}``),
an existing non-empty file is refused (:class:`FileExistsError`), and
:func:`read_journal` refuses a file holding two runs (a second header, or a sample
counter that restarts) instead of merging them.

:class:`RunRecord` is the durable output directory of a run (``--out``): a lock that
no second run can take, the journal, the per-second records streamed as they are
measured, and a status file that says where and why the run ended --
:func:`read_run_record` reads what a killed run left.
"""
from __future__ import annotations

import csv
import json
import math
import os
import time
import uuid

import numpy as np

__all__ = ["Journal", "read_journal", "journal_samples", "RunRecord", "read_run_record", "check_out_dir"]


def _num(v: float) -> str:
    return repr(float(v)) if math.isfinite(v) else ("NaN" if v != v else ("Infinity" if v > 0 else "-Infinity"))


class Journal:
    """Append-only journal of one run (JSON lines: samples, commands, references, trips).

    Parameters
    ----------
    path : path
        A new file, or an existing empty one.
    fsync : bool
        ``os.fsync`` after every line (slow; the file is line-buffered anyway).

    Raises
    ------
    FileExistsError
        For a file that already holds data or is locked by another run: a journal is never
        appended to by a second run.
    """

    def __init__(self, path, fsync: bool = False):
        self.path = os.fspath(path)
        self.fsync = bool(fsync)
        if os.path.exists(self.path) and (not os.path.isfile(self.path) or os.path.getsize(self.path) > 0):
            raise FileExistsError(f"journal {self.path} already exists and is not empty: a journal holds one "
                                  f"run and is never appended to; choose a new path")
        import fcntl
        self._f = open(self.path, "a", buffering=1, encoding="utf-8")
        try:
            fcntl.flock(self._f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._f.close()
            raise FileExistsError(f"journal {self.path} is held by another run (locked)") from None
        if self._f.tell() > 0 or os.path.getsize(self.path) > 0:
            self._f.close()
            raise FileExistsError(f"journal {self.path} already holds a run; a journal is never appended to")
        self.n_samples = 0
        self.run_id = uuid.uuid4().hex
        self._write(json.dumps({"k": "h", "run": self.run_id, "pid": os.getpid(), "started": time.time()}) + "\n")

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
        """Append one measurement (fast path: no json.dumps).

        Parameters
        ----------
        t : float
            Cell time (s).
        speed, torque, pos_v : float
            rpm, ft-lb, V.
        """
        self._write(f'{{"k":"s","t":{_num(t)},"n":{self.n_samples},"speed":{_num(speed)},'
                    f'"torque":{_num(torque)},"pos_v":{_num(pos_v)}}}\n')
        self.n_samples += 1

    def event(self, t: float, event: str, **data) -> None:
        """Append an event (commands, references, trips, procedure steps).

        Parameters
        ----------
        t : float
            Cell time (s).
        event : str
            Its name.
        **data
            Its fields (JSON; anything else as ``str``).
        """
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
    """All complete lines of a journal (a truncated last line is skipped).

    Parameters
    ----------
    path : path

    Returns
    -------
    list of dict

    Raises
    ------
    ValueError
        If the file holds more than one run (a second header line, or a sample counter ``n``
        that does not continue), naming the file and the line.
    """
    out = []
    headers = 0
    n_next = 0
    with open(path, encoding="utf-8") as f:
        for lineno, line in enumerate(f, 1):
            if not line.endswith("\n"):
                break
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                break
            k = row.get("k")
            if k == "h":
                headers += 1
                if headers > 1 or out:
                    raise ValueError(f"{path}, line {lineno}: a second run starts here; a journal holds one "
                                     f"run (the file was appended to)")
            elif k == "s":
                if row.get("n") != n_next:
                    raise ValueError(f"{path}, line {lineno}: sample counter {row.get('n')} where {n_next} was "
                                     f"expected; the file holds more than one run")
                n_next += 1
            out.append(row)
    return out


def journal_samples(path) -> dict:
    """The samples of a journal as arrays.

    Parameters
    ----------
    path : path

    Returns
    -------
    dict
        ``t``, ``speed``, ``torque``, ``pos_v`` (numpy arrays).
    """
    rows = [r for r in read_journal(path) if r.get("k") == "s"]
    return {k: np.array([r[k] for r in rows], dtype=float) for k in ("t", "speed", "torque", "pos_v")}


# --------------------------------------------------------------------------------------
# the durable output directory of a run
# --------------------------------------------------------------------------------------
JOURNAL_NAME = "journal.jsonl"
SECONDS_NAME = "seconds.csv"
STATUS_NAME = "status.json"
LOCK_NAME = "run.lock"
SECOND_FIELDS = ("second", "time_s", "ref_speed_rpm", "ref_load_torque_ftlb", "speed_rpm", "load_torque_ftlb")


def check_out_dir(path, what: str = "--out") -> str:
    """Check an output directory before any work.

    Parameters
    ----------
    path : path
    what : str
        The argument named in the error (``--out``).

    Returns
    -------
    str
        The path.

    Raises
    ------
    ValueError
        For an empty name, an existing non-directory, a directory that already holds a run
        (a status file) and a place where nothing can be written; one line naming ``what``.
    """
    p = os.fspath(path) if path is not None else ""
    if not p.strip():
        raise ValueError(f"{what}: empty directory name")
    if os.path.exists(p):
        if not os.path.isdir(p):
            raise ValueError(f"{what} {p}: exists and is not a directory")
        if os.path.exists(os.path.join(p, STATUS_NAME)) or os.path.exists(os.path.join(p, JOURNAL_NAME)):
            raise ValueError(f"{what} {p}: already holds a run (status.json/journal.jsonl); "
                             f"runs are never overwritten or appended to -- choose a new directory")
        if not os.access(p, os.W_OK | os.X_OK):
            raise ValueError(f"{what} {p}: directory is not writable")
    else:
        parent = os.path.dirname(os.path.abspath(p))
        while parent and not os.path.exists(parent):
            parent = os.path.dirname(parent)
        if not os.path.isdir(parent) or not os.access(parent, os.W_OK | os.X_OK):
            raise ValueError(f"{what} {p}: cannot create the directory ({parent} is not a writable directory)")
    return p


class RunRecord:
    """The durable record of one run in directory ``path`` (the CLI's ``--out``).

    On construction (before any work): checks the directory (:func:`check_out_dir`),
    creates it, takes an exclusive lock (``run.lock``, ``flock``: held while the process
    lives, released by the kernel if it dies) -- a second run on the same directory gets a
    clear error -- and writes ``status.json`` with ``state: "running"`` and the pid.
    During the run: :attr:`journal_path` is the cell's journal (every sample, command and
    trip, line-buffered); :meth:`second` appends one per-second record to
    ``seconds.csv`` (flushed per line).  At the end :meth:`finish` writes the final
    status (``completed``/``stopped``, where and why).  A run killed with SIGKILL leaves
    ``state: "running"`` with a dead pid; :func:`read_run_record` reports that.

    Parameters
    ----------
    path : path
        The run directory.
    meta : dict, optional
        Fields written into ``status.json`` (strategy, seed, cell ...).

    Raises
    ------
    ValueError
        From :func:`check_out_dir`, or when another run holds the directory's lock.
    """

    def __init__(self, path, meta: dict | None = None):
        import fcntl
        self.path = check_out_dir(path)
        os.makedirs(self.path, exist_ok=True)
        self._lock = open(os.path.join(self.path, LOCK_NAME), "a+")
        try:
            fcntl.flock(self._lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock.close()
            raise ValueError(f"--out {self.path}: another run holds this directory (run.lock is locked)") from None
        # re-check under the lock: a run that started between the check and the lock
        check_out_dir(self.path)
        self._lock.seek(0)
        self._lock.truncate()
        self._lock.write(f"{os.getpid()}\n")
        self._lock.flush()
        self.journal_path = os.path.join(self.path, JOURNAL_NAME)
        self.meta = dict(meta or {})
        self.started = time.time()
        self._write_status({"state": "running", "pid": os.getpid(), "started": self.started, **self.meta})
        self._sec = open(os.path.join(self.path, SECONDS_NAME), "x", buffering=1, encoding="utf-8", newline="")
        self._csv = csv.writer(self._sec, lineterminator="\n")
        self._csv.writerow(SECOND_FIELDS)
        self.n_seconds = 0
        self.finished = False

    def _write_status(self, doc: dict) -> None:
        tmp = os.path.join(self.path, STATUS_NAME + ".tmp")
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(doc, fh, indent=1, default=str)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, os.path.join(self.path, STATUS_NAME))

    def second(self, j: int, time_s: float, ref_speed: float, ref_load: float, speed: float, load: float) -> None:
        """Append the per-second record ``j`` (as measured; flushed at once).

        Parameters
        ----------
        j : int
            Second of the cycle.
        time_s : float
            Cell time of the read (s).
        ref_speed, ref_load : float
            The reference sent (rpm, ft-lb).
        speed, load : float
            The read (rpm, ft-lb).
        """
        self._csv.writerow([int(j)] + [_num(v) if math.isfinite(v) else "" for v in
                                       (time_s, ref_speed, ref_load, speed, load)])
        self.n_seconds += 1

    def finish(self, completed: bool, reason: str = "", stopped_at_s: float = math.nan, **extra) -> None:
        """Write the final status and release the lock.

        Parameters
        ----------
        completed : bool
        reason : str
            Why the run stopped.
        stopped_at_s : float
            Where in the cycle (s; NaN for a completed run).
        **extra
            More fields of ``status.json``.
        """
        if self.finished:
            return
        self.finished = True
        doc = {"state": "completed" if completed else "stopped", "pid": os.getpid(), "started": self.started,
               "ended": time.time(), "reason": reason,
               "stopped_at_s": stopped_at_s if math.isfinite(stopped_at_s) else None,
               "n_seconds": self.n_seconds, **self.meta, **extra}
        try:
            self._sec.close()
        finally:
            try:
                self._write_status(doc)
            finally:
                self.release()

    def release(self) -> None:
        if not self._lock.closed:
            self._lock.close()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if not self.finished:
            self.finish(False, f"run ended by {exc_type.__name__}: {exc}" if exc is not None else "run not finished")
        return False


def _pid_alive(pid) -> bool:
    try:
        os.kill(int(pid), 0)
    except (OSError, TypeError, ValueError):
        return False
    return True


def read_run_record(path) -> dict:
    """What a run directory holds, also after a kill: status, samples and seconds.

    Returns a dict with ``state`` (``completed``, ``stopped``, ``running`` -- the process
    still lives -- or ``killed``: the status says running but the process is gone),
    ``reason`` (for ``killed``: derived from the journal), ``last_sample_t`` (cell time of
    the last journaled sample), ``n_samples``, ``n_seconds`` (per-second records on disk),
    ``trips`` (reasons journaled), ``seconds`` (dict of arrays) and ``status`` (the raw
    status document).

    Parameters
    ----------
    path : path
        The run directory.
    """
    p = os.fspath(path)
    with open(os.path.join(p, STATUS_NAME), encoding="utf-8") as fh:
        status = json.load(fh)
    rows = read_journal(os.path.join(p, JOURNAL_NAME)) if os.path.exists(os.path.join(p, JOURNAL_NAME)) else []
    samples = [r for r in rows if r.get("k") == "s"]
    trips = [r.get("reason") for r in rows if r.get("event") == "trip"]
    with open(os.path.join(p, SECONDS_NAME), encoding="utf-8", newline="") as fh:
        lines = [ln for ln in fh.read().split("\n")[1:] if ln]
    secs = {k: [] for k in SECOND_FIELDS}
    for ln in lines:
        vals = ln.split(",")
        if len(vals) != len(SECOND_FIELDS):     # a line cut by the kill
            break
        for k, v in zip(SECOND_FIELDS, vals):
            secs[k].append(float(v) if v else math.nan)
    state = status.get("state")
    reason = status.get("reason", "")
    last_t = samples[-1]["t"] if samples else None
    if state == "running" and not _pid_alive(status.get("pid")):
        state = "killed"
        reason = (f"the process (pid {status.get('pid')}) ended without closing the record (killed); last "
                  f"sample at cell time {last_t} s, {len(lines)} per-second records"
                  + (f"; trips journaled: {trips}" if trips else ""))
    return {"state": state, "reason": reason, "last_sample_t": last_t, "n_samples": len(samples),
            "n_seconds": len(secs["second"]), "trips": trips,
            "seconds": {k: np.array(v, dtype=float) for k, v in secs.items()}, "status": status}
