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
import threading
import time
import uuid

import numpy as np

__all__ = ["Journal", "read_journal", "journal_samples", "RunRecord", "read_run_record", "check_out_dir",
           "StopRecord", "read_stop_record"]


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

    def __init__(self, path, fsync: bool = False, reserve=None):
        self.path = os.fspath(path)
        self.fsync = bool(fsync)
        self.reserve = reserve
        #: why the journal could not be written (the file named), or None
        self.error: str | None = None
        self._unwritten: list = []
        self._wlock = threading.RLock()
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
        with self._wlock:                   # watchdog and heartbeat threads journal too: whole lines
            if self._f.closed:
                raise ValueError(f"journal {self.path} is closed")
            if self.error is not None:      # the file failed: keep the lines for the stop record
                self._unwritten.append(line)
                return
            try:
                self._f.write(line)
                if self.fsync:
                    self._f.flush()
                    os.fsync(self._f.fileno())
            except OSError as exc:          # a full disk, a file-size limit, a lost directory
                self.fail(f"{os.path.basename(self.path)}: {exc.strerror or exc}", exc)
                self._unwritten.append(line)

    def fail(self, why: str, exc: BaseException | None = None) -> None:
        """Record that the run's record cannot be written (the cell trips on it).

        From then on the journal keeps its lines in memory; :meth:`sync` writes them into the
        reserved stop record (:class:`StopRecord`).

        Parameters
        ----------
        why : str
            The file and the reason (``"journal.jsonl: No space left on device"``).
        exc : BaseException, optional
        """
        if self.error is None:
            self.error = str(why)

    @property
    def unwritten(self) -> list:
        """The lines that could not be written to the file (JSON text)."""
        return list(self._unwritten)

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

    def sync(self) -> None:
        """Flush the journal and force it to the disk (``os.fsync``), after a trip and the safe
        stop; lines the file could not take go into the reserved stop record."""
        with self._wlock:
            if not self._f.closed and self.error is None:
                try:
                    self._f.flush()
                    os.fsync(self._f.fileno())
                except OSError as exc:
                    self.fail(f"{os.path.basename(self.path)}: {exc.strerror or exc}", exc)
            if self._unwritten and self.reserve is not None:
                self.reserve.store(journal=os.path.basename(self.path), journal_error=self.error,
                                   journal_tail=[json.loads(ln) for ln in self._unwritten if ln.endswith("\n")])

    def close(self) -> None:
        if not self._f.closed:
            try:
                self.sync()
            finally:
                if self.error is not None:  # drop what the failed file's buffer holds: those lines
                    try:                    # are in the stop record, never half on disk twice
                        null = os.open(os.devnull, os.O_WRONLY)
                        os.dup2(null, self._f.fileno())
                        os.close(null)
                    except OSError:
                        pass
                try:
                    self._f.close()
                except (OSError, ValueError):
                    pass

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
    tail = _stop_record_tail(path)
    for row in tail:
        if row.get("k") == "s":
            if row.get("n") != n_next:        # on disk already (or not this run's)
                continue
            n_next += 1
        out.append(row)
    return out


def _stop_record_tail(journal_path) -> list:
    """The journal lines a full disk kept out of ``journal_path``, from the stop record beside it."""
    d = os.path.dirname(os.path.abspath(os.fspath(journal_path)))
    doc = read_stop_record(os.path.join(d, STOP_NAME))
    if not doc or doc.get("journal") != os.path.basename(os.fspath(journal_path)):
        return []
    return list(doc.get("journal_tail") or [])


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
STOP_NAME = "stop_record.json"
#: size of the stop record, written in full before the run (bytes): the trip, the safe state,
#: the final status and up to some 20,000 journal lines of the safe stop fit in it
STOP_RECORD_BYTES = 1024 * 1024
OUTPUT_NAMES = ("run.csv", "control.csv", "run.json", "run.png")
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


class StopRecord:
    """A file written to its full size before the run, into which the stop is recorded.

    A full disk (or a file-size limit) cannot keep the record of the stop out: the space is
    taken before the run (``size`` bytes written and synced), and :meth:`store` overwrites it
    in place (``pwrite`` + ``fsync``, no new block).  It holds one JSON document padded with
    spaces: the final status, the files that could not be written (``missing``) and the
    journal lines the journal file could not take (``journal_tail``: the trip, the
    ``safe_state`` and the safe-stop samples).  :func:`read_journal` and
    :func:`read_run_record` read it.

    Parameters
    ----------
    path : path
        A new file.
    size : int
        Bytes to reserve.

    Raises
    ------
    OSError
        When the space cannot be reserved (a full disk before the run: nothing is run).
    """

    def __init__(self, path, size: int = STOP_RECORD_BYTES):
        self.path = os.fspath(path)
        self.size = int(size)
        self.doc: dict = {"k": "stop", "state": "reserved"}
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
        try:
            head = json.dumps(self.doc).encode()
            block = b" " * 65536
            os.write(fd, head)
            left = self.size - len(head) - 1
            while left > 0:
                left -= os.write(fd, block[:min(left, len(block))])
            os.write(fd, b"\n")
            os.fsync(fd)
        except OSError:
            os.close(fd)
            os.unlink(self.path)
            raise
        self._fd = fd

    def store(self, **fields) -> bool:
        """Merge ``fields`` into the record and write it in place (flushed and synced).

        Journal lines beyond the reserved size are dropped from the middle (the first and
        the last are kept) and the record says how many.

        Parameters
        ----------
        **fields
            JSON fields (``status``, ``missing``, ``journal``, ``journal_error``, ``journal_tail``).

        Returns
        -------
        bool
            Whether it was written.
        """
        if self._fd is None:
            return False
        self.doc.update(fields)
        self.doc["state"] = "written"
        self.doc["written"] = time.time()
        data = json.dumps(self.doc, default=str).encode()
        tail = self.doc.get("journal_tail") or []
        while len(data) > self.size - 1 and len(tail) > 50:
            keep = max(50, len(tail) * 3 // 4)
            dropped = len(tail) - keep
            tail = tail[:keep // 2] + tail[len(tail) - (keep - keep // 2):]
            self.doc["journal_tail"] = tail
            self.doc["journal_tail_dropped"] = self.doc.get("journal_tail_dropped", 0) + dropped
            data = json.dumps(self.doc, default=str).encode()
        if len(data) > self.size - 1:
            return False
        try:
            os.pwrite(self._fd, data + b" " * (self.size - 1 - len(data)), 0)
            os.fsync(self._fd)
        except OSError:
            return False
        return True

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def read_stop_record(path) -> dict | None:
    """The stop record's document, or None when it is missing or still only reserved.

    Parameters
    ----------
    path : path

    Returns
    -------
    dict or None
    """
    try:
        with open(path, "rb") as fh:
            text = fh.read()
    except (FileNotFoundError, NotADirectoryError):
        return None
    try:
        doc = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        return None
    return doc if isinstance(doc, dict) and doc.get("state") == "written" else None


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
        try:
            self.stop = StopRecord(os.path.join(self.path, STOP_NAME))
        except OSError as exc:
            self.release()
            raise ValueError(f"--out {self.path}: cannot reserve the stop record {STOP_NAME} "
                             f"({STOP_RECORD_BYTES} bytes) before the run: {exc.strerror or exc}") from None
        self._write_status({"state": "running", "pid": os.getpid(), "started": self.started, **self.meta})
        self._sec = open(os.path.join(self.path, SECONDS_NAME), "x", buffering=1, encoding="utf-8", newline="")
        self._csv = csv.writer(self._sec, lineterminator="\n")
        self._csv.writerow(SECOND_FIELDS)
        self.n_seconds = 0
        self.finished = False
        #: why a file of the record could not be written (the file named), or None
        self.error: str | None = None
        self._journal = None

    @property
    def journal(self) -> Journal:
        """The run's :class:`Journal` (opened on first use, with the stop record as its reserve)."""
        if self._journal is None:
            self._journal = Journal(self.journal_path, reserve=self.stop)
        return self._journal

    def _fail(self, name: str, exc: OSError) -> None:
        why = f"{name}: {exc.strerror or exc}"
        if self.error is None:
            self.error = why
        if self._journal is not None:          # the cell trips on its next read
            self._journal.fail(why, exc)

    def _write_status(self, doc: dict) -> None:
        tmp = os.path.join(self.path, STATUS_NAME + ".tmp")
        try:
            with open(tmp, "w", encoding="utf-8") as fh:
                json.dump(doc, fh, indent=1, default=str)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, os.path.join(self.path, STATUS_NAME))
        except OSError:
            try:
                os.unlink(tmp)
            except OSError:
                pass
            raise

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
        if self.error is not None:
            return
        try:
            self._csv.writerow([int(j)] + [_num(v) if math.isfinite(v) else "" for v in
                                           (time_s, ref_speed, ref_load, speed, load)])
        except OSError as exc:      # a full disk: a trip naming the file (through the journal)
            self._fail(SECONDS_NAME, exc)
            return
        self.n_seconds += 1

    def write_outputs(self, run, safe: dict | None = None) -> list:
        """Write ``run.csv``, ``control.csv``, ``run.json`` and ``run.png`` to temporary names,
        then rename each into place.

        Parameters
        ----------
        run : tuken.run.CycleRun
        safe : dict, optional
            How the cell was left (``run.json`` gets it as ``safe_state`` and
            ``cell_verified_safe``).

        Returns
        -------
        list of str
            ``"file: reason"`` of every output that is not in place (empty when all are).
        """
        import shutil
        import tempfile
        missing = []
        try:
            tmp = tempfile.mkdtemp(prefix=".outputs-", dir=self.path)
        except OSError as exc:
            return [f"{n}: {exc.strerror or exc}" for n in OUTPUT_NAMES]
        try:
            try:
                run.save(tmp)
                jp = os.path.join(tmp, "run.json")
                with open(jp, encoding="utf-8") as fh:
                    doc = json.load(fh)
                if safe is not None:
                    doc = {"cell_verified_safe": bool(safe.get("verified")), "safe_state": safe, **doc}
                with open(jp, "w", encoding="utf-8") as fh:
                    json.dump(doc, fh, indent=2, default=str)
                    fh.flush()
                    os.fsync(fh.fileno())
            except OSError as exc:
                missing += [f"{n}: {exc.strerror or exc}" for n in OUTPUT_NAMES[:3]]
            try:
                import matplotlib
                matplotlib.use("Agg")
                import matplotlib.pyplot as plt
                fig = run.plot()
                try:
                    fig.savefig(os.path.join(tmp, "run.png"), dpi=110)
                finally:
                    plt.close(fig)
            except OSError as exc:
                missing.append(f"run.png: {exc.strerror or exc}")
            bad = {m.split(":")[0] for m in missing}
            for n in OUTPUT_NAMES:
                if n in bad:
                    continue
                try:
                    os.replace(os.path.join(tmp, n), os.path.join(self.path, n))
                except OSError as exc:
                    missing.append(f"{n}: {exc.strerror or exc}")
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return missing

    def finish(self, completed: bool, reason: str = "", stopped_at_s: float = math.nan, **extra) -> None:
        """Write the final status and release the lock.

        ``completed`` is written only for a completed run whose record is complete (no file
        of the record failed).  The final status also goes into the reserved stop record
        (:class:`StopRecord`); when ``status.json`` itself cannot be written, the stop record
        holds it and says so (``missing``).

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
        missing = list(extra.pop("missing", None) or [])
        if self.error is None and self._journal is not None and self._journal.error is not None:
            self.error = self._journal.error
        if self.error is not None:
            missing.insert(0, self.error)
            completed = False
            if self.error not in reason:
                reason = (reason + "; " if reason else "") + f"record incomplete: {self.error}"
        doc = {"state": "completed" if completed else "stopped", "pid": os.getpid(), "started": self.started,
               "ended": time.time(), "reason": reason,
               "stopped_at_s": stopped_at_s if math.isfinite(stopped_at_s) else None,
               "n_seconds": self.n_seconds, **self.meta, **extra, "missing": missing}
        try:
            try:
                self._sec.close()
            except OSError as exc:
                if self.error is None:
                    self._fail(SECONDS_NAME, exc)
                    doc["missing"].insert(0, self.error)
                    doc["state"] = "stopped"
            if self._journal is not None:
                self._journal.close()
            try:
                self._write_status(doc)
            except OSError as exc:
                doc["missing"].append(f"{STATUS_NAME}: {exc.strerror or exc}")
                if doc["state"] == "completed":
                    doc["state"] = "stopped"
            self.stop.store(status=doc, missing=doc["missing"])
        finally:
            self.stop.close()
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
    ``trips`` (reasons journaled), ``safe_state`` (the last journaled one), ``missing`` (files
    of the record that could not be written), ``stop_record`` (:func:`read_stop_record`),
    ``seconds`` (dict of arrays) and ``status`` (the status document; the stop record's when
    ``status.json`` could not take the final one).

    Parameters
    ----------
    path : path
        The run directory.
    """
    p = os.fspath(path)
    stop = read_stop_record(os.path.join(p, STOP_NAME))
    try:
        with open(os.path.join(p, STATUS_NAME), encoding="utf-8") as fh:
            status = json.load(fh)
    except (OSError, json.JSONDecodeError) as exc:
        if not (stop and stop.get("status")):
            raise ValueError(f"{os.path.join(p, STATUS_NAME)}: cannot be read ({exc}) and the stop record "
                             f"holds no status") from None
        status = stop["status"]
    if stop and stop.get("status") and status.get("state") == "running":
        status = stop["status"]            # status.json could not take the final status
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
    safe = [r for r in rows if r.get("event") == "safe_state"]
    missing = list(status.get("missing") or [])
    if stop and stop.get("journal_error") and not any(stop["journal_error"] in m for m in missing):
        missing.insert(0, stop["journal_error"])
    return {"state": state, "reason": reason, "last_sample_t": last_t, "n_samples": len(samples),
            "n_seconds": len(secs["second"]), "trips": trips, "safe_state": safe[-1] if safe else None,
            "missing": missing, "stop_record": stop,
            "seconds": {k: np.array(v, dtype=float) for k, v in secs.items()}, "status": status}
