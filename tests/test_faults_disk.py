"""Records that survive a full disk.

Before the run ``--out`` gets a stop record written to its full size (``stop_record.json``);
when the disk fills the cell trips with a reason naming the file, the trip, the ``safe_state``
and the safe-stop samples go into that reserved space (``read_journal`` merges them back),
the outputs are written to temporary names and renamed, ``completed`` is written only after
all of them, and the record says what is missing.  A full disk is injected (``ENOSPC`` from
every file opened for writing, and from the journal after a number of lines) and, in a
subprocess, made real with a file-size limit (``RLIMIT_FSIZE``, as ``ulimit -f``).
"""
import builtins
import errno
import json
import os
import resource
import subprocess
import sys

import pytest

from tuken.hardware import journal as jmod
from tuken.hardware import read_journal, read_run_record

FULL = {"on": False}


class _FullFile:
    """A journal file that runs out of space after ``after`` lines."""

    def __init__(self, f, after):
        self._f, self._n, self._after = f, 0, after

    def write(self, s):
        self._n += 1
        if FULL["on"] or self._n > self._after:
            FULL["on"] = True
            raise OSError(errno.ENOSPC, "No space left on device")
        return self._f.write(s)

    def __getattr__(self, k):
        return getattr(self._f, k)


@pytest.fixture
def full_disk(monkeypatch):
    FULL["on"] = False
    real_open = builtins.open

    def open_(file, mode="r", *a, **k):
        if FULL["on"] and any(c in mode for c in "wax+"):
            raise OSError(errno.ENOSPC, "No space left on device", str(file))
        return real_open(file, mode, *a, **k)
    monkeypatch.setattr(builtins, "open", open_)
    return monkeypatch


def _run(d, capsys):
    from tuken.__main__ import main
    code = main(["run", "--duration", "40", "--config", "robust", "--no-progress", "--out", str(d)])
    return code, capsys.readouterr().out


def test_full_disk_mid_run_is_a_trip_and_the_stop_record_is_complete(tmp_path, full_disk, capsys):
    init = jmod.Journal.__init__

    def init_full(self, *a, **k):
        init(self, *a, **k)
        self._f = _FullFile(self._f, after=3200)        # in the cycle (a 40-s run journals some 4,200 lines)
    full_disk.setattr(jmod.Journal, "__init__", init_full)
    d = tmp_path / "run"
    code, out = _run(d, capsys)
    assert code == 3 and "outputs NOT complete" in out
    st = json.loads((d / "status.json").read_text())
    assert st["state"] == "running"                    # status.json itself could not be written ...
    rec = read_run_record(d)                            # ... the stop record holds the final status
    assert rec["state"] == "stopped" and "journal.jsonl: No space left on device" in rec["reason"]
    assert rec["missing"][0].startswith("journal.jsonl") and any(m.startswith("status.json") for m in rec["missing"])
    assert any(m.startswith("run.json") for m in rec["missing"])
    rows = read_journal(d / "journal.jsonl")           # the reserved tail merged back
    trips = [r for r in rows if r.get("event") == "trip"]
    assert trips and trips[0]["kind"] == "RecordTrip" and "journal.jsonl" in trips[0]["reason"]
    safe = [r for r in rows if r.get("event") == "safe_state"]
    assert safe and safe[-1]["verified"] and safe[-1]["rack_closed"]
    t_trip = trips[0]["t"]
    stop_samples = [r for r in rows if r["k"] == "s" and r["t"] >= t_trip]
    assert len(stop_samples) > 10 and stop_samples[-1]["pos_v"] > 4.35     # the safe-stop samples
    ns = [r["n"] for r in rows if r["k"] == "s"]
    assert ns == list(range(len(ns)))                                      # none lost, none twice


def test_full_disk_while_writing_the_outputs_is_not_completed(tmp_path, full_disk, capsys):
    real = jmod.RunRecord.write_outputs

    def write_outputs(self, run, safe=None):
        FULL["on"] = True
        return real(self, run, safe)
    full_disk.setattr(jmod.RunRecord, "write_outputs", write_outputs)
    d = tmp_path / "run"
    code, out = _run(d, capsys)
    assert code == 3 and "outputs NOT complete" in out
    rec = read_run_record(d)
    assert rec["state"] == "stopped" and "outputs not written" in rec["reason"]
    assert {m.split(":")[0] for m in rec["missing"]} >= {"run.csv", "control.csv", "run.json", "run.png"}
    assert not any((d / n).exists() for n in ("run.csv", "control.csv", "run.json", "run.png"))
    assert not [p for p in os.listdir(d) if p.startswith(".outputs-")]    # no temporary left behind


@pytest.mark.slow
def test_file_size_limit_in_a_subprocess(tmp_path):
    d = tmp_path / "run"
    limit = jmod.STOP_RECORD_BYTES + 64 * 1024

    def lim():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    env = dict(os.environ, TQDM_DISABLE="1")
    p = subprocess.run([sys.executable, "-m", "tuken", "run", "--config", "robust",
                        "--no-progress", "--out", str(d)], env=env, preexec_fn=lim, capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 3, p.stderr[-2000:]
    rec = read_run_record(d)
    assert rec["state"] == "stopped" and "journal.jsonl: File too large" in rec["reason"]
    rows = read_journal(d / "journal.jsonl")
    trips = [r for r in rows if r.get("event") == "trip"]
    assert trips and trips[0]["kind"] == "RecordTrip"
    assert [r for r in rows if r.get("event") == "safe_state"][-1]["verified"]
    assert os.path.getsize(d / "journal.jsonl") <= limit


@pytest.fixture
def denied_out(monkeypatch):
    """``--out`` made unwritable mid-run, as ``chmod a-w`` does for root's non-root twin: from
    the moment ``DENY["dir"]`` is set, no new file or directory can be made in it and nothing
    can be renamed into it (``EACCES``); the files the run already holds open (the journal,
    ``seconds.csv``, the reserved stop record) keep working, as they do after a ``chmod``."""
    DENY = {"dir": None}

    def inside(p):
        if DENY["dir"] is None or not isinstance(p, (str, bytes, os.PathLike)):
            return False
        p = os.path.abspath(os.fsdecode(p))
        return p == DENY["dir"] or p.startswith(DENY["dir"] + os.sep)

    def denied(p):
        return PermissionError(errno.EACCES, "Permission denied", os.fsdecode(p))

    real_open, real_os_open, real_mkdir, real_replace, real_rename = (builtins.open, os.open, os.mkdir,
                                                                      os.replace, os.rename)

    def open_(file, mode="r", *a, **k):
        if any(c in mode for c in "wax+") and inside(file):
            raise denied(file)
        return real_open(file, mode, *a, **k)

    def os_open(path, flags, *a, **k):
        if flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT) and inside(path):
            raise denied(path)
        return real_os_open(path, flags, *a, **k)

    def mkdir(path, *a, **k):
        if inside(path):
            raise denied(path)
        return real_mkdir(path, *a, **k)

    def replace(src, dst, *a, **k):
        if inside(dst):
            raise denied(dst)
        return real_replace(src, dst, *a, **k)

    def rename(src, dst, *a, **k):
        if inside(dst):
            raise denied(dst)
        return real_rename(src, dst, *a, **k)
    for mod, name, fn in ((builtins, "open", open_), (os, "open", os_open), (os, "mkdir", mkdir),
                          (os, "replace", replace), (os, "rename", rename)):
        monkeypatch.setattr(mod, name, fn)
    return DENY


def test_out_made_unwritable_mid_run_is_not_left_running(tmp_path, denied_out, monkeypatch, capsys):
    d = tmp_path / "run"
    real = jmod.RunRecord.second

    def second(self, j, *a, **k):
        if j == 10:                                   # ten seconds into the cycle
            denied_out["dir"] = os.path.abspath(d)
        return real(self, j, *a, **k)
    monkeypatch.setattr(jmod.RunRecord, "second", second)
    code, out = _run(d, capsys)
    assert denied_out["dir"] is not None, "the directory was never made unwritable"
    assert code == 3
    # one line names every file that is not in place and why
    lines = [ln for ln in out.splitlines() if "NOT complete" in ln]
    assert len(lines) == 1 and str(d) in lines[0]
    for n in ("run.csv", "control.csv", "run.json", "run.png"):
        assert f"{n}: Permission denied" in lines[0], lines[0]
    st = json.loads((d / "status.json").read_text())
    assert st["state"] == "running"                    # status.json itself could not be replaced ...
    rec = read_run_record(d)                            # ... the stop record holds the final status
    assert rec["state"] == "stopped" and "outputs not written" in rec["reason"]
    assert "Permission denied" in rec["reason"]
    assert {m.split(":")[0] for m in rec["missing"]} >= {"run.csv", "control.csv", "run.json", "run.png",
                                                          "status.json"}
    assert all("Permission denied" in m for m in rec["missing"]), rec["missing"]
    assert rec["status"]["exit_code"] == 3 and rec["status"]["verdict"] in ("VALID", "INVALID")
    # what the run already held open is complete: every sample, every second of the cycle
    assert rec["n_seconds"] >= 40
    ns = [r["n"] for r in read_journal(d / "journal.jsonl") if r["k"] == "s"]
    assert ns == list(range(len(ns))) and len(ns) == rec["n_samples"] > 1000
    assert not any((d / n).exists() for n in ("run.csv", "control.csv", "run.json", "run.png"))
    assert not [p for p in os.listdir(d) if p.startswith(".outputs-") or p.endswith(".tmp")]
