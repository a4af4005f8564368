"""Running many independent tasks: a local process pool that survives dead workers, and
streaming results from any :class:`concurrent.futures.Executor` (a Dask cluster too).

:class:`LocalPool` is the default executor of :func:`tuken.run.campaign` and
:func:`tuken.study.study`.  Unlike :class:`multiprocessing.Pool` (whose lost task makes
the caller wait for ever when a worker is killed) and
:class:`concurrent.futures.ProcessPoolExecutor` (which breaks as a whole and fails every
pending task), each of its workers runs one task at a time over its own pipe; when a
worker process dies (SIGKILL, out of memory, a crash in compiled code) only the task it
was running fails, with :class:`WorkerDied`, a fresh worker takes its place and the
other tasks go on.

:func:`stream` submits a list of jobs to an executor (``None``: a :class:`LocalPool`;
a ``concurrent.futures`` executor; a Dask ``distributed.Client``, used through
``client.get_executor()``) and yields ``(index, result, error)`` as tasks finish, with a
tqdm bar that ``progress=False`` switches off.  A failed task is yielded with its error,
never raised, so one bad task does not stop a campaign.
"""
from __future__ import annotations

import asyncio
import concurrent.futures as cf
import multiprocessing as mp
import os
import threading
import time
import traceback
from collections import deque
from multiprocessing.connection import wait as _wait

__all__ = ["LocalPool", "WorkerDied", "WorkerLost", "SchedulerLost", "TaskError", "stream", "as_executor",
           "LOST_AFTER_S", "HEARTBEAT_S", "TASK_LOST_ERRORS"]

#: a worker that reports no progress for this long (s) is declared lost (its task fails)
LOST_AFTER_S = 30.0
#: each local worker reports progress (a heartbeat over its pipe) this often while it runs a task (s)
HEARTBEAT_S = 1.0


class WorkerDied(RuntimeError):
    """The worker process running a task died before returning its result."""


class WorkerLost(RuntimeError):
    """The worker running a task made no progress for :data:`LOST_AFTER_S` (stopped, hung, or
    no worker left on the cluster)."""


class SchedulerLost(RuntimeError):
    """The Dask scheduler went away: the tasks it held are lost."""


#: errors of a task that mean the task was lost, not that it failed on its own: a study or a
#: campaign with such a task ends with a non-zero exit and a resume hint
TASK_LOST_ERRORS = (WorkerDied, WorkerLost, SchedulerLost)


class TaskError(RuntimeError):
    """A task raised an exception that could not be sent back as it was (the text is kept)."""


def _worker(conn, beat_s: float = HEARTBEAT_S) -> None:
    send_lock = threading.Lock()
    busy = threading.Event()
    stop = threading.Event()

    def send(msg):
        with send_lock:
            conn.send(msg)

    def heartbeat():          # progress report: a stopped or dead process sends none
        while not stop.wait(beat_s):
            if busy.is_set():
                try:
                    send(("beat",))
                except (OSError, ValueError):
                    return
    threading.Thread(target=heartbeat, name="tuken-pool-heartbeat", daemon=True).start()
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            stop.set()
            return
        if msg is None:
            stop.set()
            return
        fn, args, kwargs = msg
        busy.set()
        try:
            out = (True, fn(*args, **kwargs))
        except BaseException as exc:      # sent back to the caller as the task's error
            out = (False, exc, traceback.format_exc())
        busy.clear()
        try:
            send(out)
        except Exception as exc:          # unpicklable result or exception
            send((False, TaskError(f"{type(exc).__name__}: {exc}"), ""))


class LocalPool(cf.Executor):
    """A process pool whose dead workers fail only their own task (see the module docstring).

    Parameters
    ----------
    workers : int, optional
        Number of worker processes (default: the machine's cores).
    context : str, optional
        Start method (default ``"fork"`` where available, so that the workers inherit the
        parent's state, as :mod:`multiprocessing`'s pool did here before).
    lost_after_s : float
        A worker running a task sends a heartbeat every :data:`HEARTBEAT_S`; one silent for
        this long (s; stopped with SIGSTOP, hung in compiled code, swapped out) is declared
        lost: it is killed, its task fails with :class:`WorkerLost` and a fresh worker takes
        its place.
    """

    def __init__(self, workers: int | None = None, context: str | None = None,
                 lost_after_s: float = LOST_AFTER_S):
        n = (os.cpu_count() or 1) if workers is None else int(workers)
        if n < 1:
            raise ValueError(f"workers must be at least 1, got {workers!r}")
        if not lost_after_s > HEARTBEAT_S:
            raise ValueError(f"lost_after_s must exceed the heartbeat period {HEARTBEAT_S:g} s, "
                             f"got {lost_after_s!r}")
        self.lost_after_s = float(lost_after_s)
        if context is None:
            context = "fork" if "fork" in mp.get_all_start_methods() else None
        self._ctx = mp.get_context(context)
        self.workers = n
        self._lock = threading.Lock()
        self._pending: deque = deque()
        self._procs: dict = {}           # conn -> [process, future or None]
        self._shutdown = False
        self._wake_r, self._wake_w = self._ctx.Pipe(duplex=False)
        for _ in range(n):
            self._spawn()
        self._thread = threading.Thread(target=self._dispatch, name="tuken-pool", daemon=True)
        self._thread.start()

    # ---- workers
    def _spawn(self) -> None:
        parent, child = self._ctx.Pipe()
        p = self._ctx.Process(target=_worker, args=(child,), daemon=True)
        p.start()
        child.close()
        self._procs[parent] = [p, None, time.monotonic()]

    @property
    def pids(self) -> list[int]:
        """Process ids of the current workers (a test kills one to show the pool survives)."""
        with self._lock:
            return [p.pid for p, _, _ in self._procs.values()]

    def busy_pids(self) -> list[int]:
        """Process ids of the workers that are running a task now."""
        with self._lock:
            return [p.pid for p, fut, _ in self._procs.values() if fut is not None]

    # ---- the Executor interface
    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        fut = cf.Future()
        with self._lock:
            if self._shutdown:
                raise RuntimeError("cannot submit to a LocalPool after shutdown")
            self._pending.append((fut, fn, args, kwargs))
        self._wake_w.send(b"")
        return fut

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Stop the workers once the submitted tasks are done; with ``cancel_futures``,
        cancel the pending tasks and terminate the running ones (they fail with WorkerDied)."""
        with self._lock:
            if self._shutdown:
                return
            self._shutdown = True
            if cancel_futures:         # and stop the running tasks: their futures fail
                while self._pending:
                    self._pending.popleft()[0].cancel()
                for proc, fut, _ in self._procs.values():
                    if fut is not None:
                        proc.terminate()
        self._wake_w.send(b"")
        if wait:
            self._thread.join()

    # ---- the dispatcher thread
    def _dispatch(self) -> None:
        while True:
            with self._lock:
                for conn, slot in self._procs.items():
                    if slot[1] is None and self._pending:
                        fut, fn, args, kwargs = self._pending.popleft()
                        if not fut.set_running_or_notify_cancel():
                            continue
                        try:
                            conn.send((fn, args, kwargs))
                        except Exception as exc:      # unpicklable task, or a dead pipe
                            fut.set_exception(exc)
                            continue
                        slot[1] = fut
                        slot[2] = time.monotonic()
                idle = all(s[1] is None for s in self._procs.values())
                if self._shutdown and idle and not self._pending:
                    break
                conns = list(self._procs)
                sentinels = {slot[0].sentinel: conn for conn, slot in self._procs.items()}
            ready = _wait(conns + list(sentinels) + [self._wake_r], timeout=min(1.0, self.lost_after_s / 4))
            with self._lock:
                now = time.monotonic()
                for conn, (proc, fut, seen) in list(self._procs.items()):
                    if fut is not None and now - seen > self.lost_after_s and conn not in ready:
                        proc.kill()            # stopped or hung: no progress for lost_after_s
                        proc.join(timeout=5.0)
                        del self._procs[conn]
                        conn.close()
                        if not fut.done():
                            fut.set_exception(WorkerLost(
                                f"worker process {proc.pid} made no progress for {self.lost_after_s:g} s "
                                f"(stopped or hung); declared lost and killed"))
                        if not self._shutdown:
                            self._spawn()

                for r in ready:
                    if r is self._wake_r:
                        while self._wake_r.poll():
                            self._wake_r.recv_bytes()
                        continue
                    conn = r if r in self._procs else sentinels.get(r)
                    if conn is None or conn not in self._procs:
                        continue
                    proc, fut, _ = self._procs[conn]
                    msg = None
                    if r is conn:
                        try:
                            msg = conn.recv()
                        except (EOFError, OSError):
                            msg = None
                    if msg is not None and msg[0] == "beat":
                        self._procs[conn][2] = time.monotonic()
                        continue
                    if msg is not None:
                        self._procs[conn][1] = None
                        if fut is not None:
                            if msg[0]:
                                fut.set_result(msg[1])
                            else:
                                fut.set_exception(msg[1])
                        continue
                    # the worker died (its pipe closed or its sentinel fired)
                    proc.join(timeout=1.0)
                    del self._procs[conn]
                    conn.close()
                    if fut is not None and not fut.done():
                        fut.set_exception(WorkerDied(
                            f"worker process {proc.pid} died (exit code {proc.exitcode}) while running the task"))
                    if not self._shutdown:
                        self._spawn()
        for conn, (proc, _, _) in list(self._procs.items()):
            try:
                conn.send(None)
            except OSError:
                pass
        for conn, (proc, _, _) in list(self._procs.items()):
            proc.join(timeout=5.0)
            if proc.is_alive():
                proc.terminate()
            conn.close()
        self._procs.clear()


def as_executor(executor):
    """``executor`` as a :class:`concurrent.futures.Executor`: a Dask ``distributed.Client``
    (anything with ``get_executor()``) gives its executor; an Executor is returned as it is."""
    if isinstance(executor, cf.Executor):
        return executor
    get = getattr(executor, "get_executor", None)
    if callable(get):
        return get()
    raise TypeError("executor must be a concurrent.futures.Executor or a dask distributed.Client, "
                    f"got {type(executor).__name__}")


def _cluster_state(executor) -> str:
    """'' when a Dask client's cluster can run tasks; else why not ('scheduler', 'workers')."""
    status = getattr(executor, "status", None)
    if status is None or not hasattr(executor, "scheduler_info"):
        return ""
    if status != "running":
        return "scheduler"
    try:
        info = executor.scheduler_info()
    except Exception:
        return "scheduler"
    return "" if info.get("workers") else "workers"


def stream(fn, jobs, executor=None, workers: int | None = None, progress: bool | None = None,
           desc: str = "tasks", unit: str = "task", lost_after_s: float = LOST_AFTER_S):
    """Run ``fn(job)`` for every job and yield ``(index, result, error)`` as they finish.

    ``executor``: None (a :class:`LocalPool` of ``workers`` processes, or in-process when
    ``workers == 1``), any :class:`concurrent.futures.Executor`, or a Dask
    ``distributed.Client``.  ``error`` is None, or the exception of a failed task (a
    :class:`WorkerDied` for a dead local worker, :class:`WorkerLost` for one that made no
    progress for ``lost_after_s`` seconds; Dask's ``KilledWorker`` when a task killed its
    workers too often) -- failed tasks never stop the stream.  It cannot hang: on a Dask
    cluster that has had no worker for ``lost_after_s`` seconds the tasks left fail with
    :class:`WorkerLost`, and when the scheduler goes away (or a task is cancelled) with
    :class:`SchedulerLost`.  A tqdm bar counts finished tasks unless ``progress`` is False
    (None: on unless TQDM_DISABLE is set).
    """
    jobs = list(jobs)
    if progress is None:
        progress = os.environ.get("TQDM_DISABLE", "") in ("", "0")
    bar = None
    if progress and jobs:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(jobs), desc=desc, unit=unit, leave=False)
    try:
        if executor is None and (workers or os.cpu_count() or 1) <= 1 or not jobs:
            for i, job in enumerate(jobs):
                try:
                    res, err = fn(job), None
                except Exception as exc:
                    res, err = None, exc
                if bar is not None:
                    bar.update(1)
                yield i, res, err
            return
        own = executor is None
        client = executor if hasattr(executor, "scheduler_info") else None
        ex = (LocalPool(min(int(workers or os.cpu_count() or 1), len(jobs)), lost_after_s=lost_after_s) if own
              else as_executor(executor))
        try:
            futs = {}
            for i, job in enumerate(jobs):
                try:
                    futs[ex.submit(fn, job)] = i
                except Exception as exc:         # the scheduler is gone before the task was sent
                    if bar is not None:
                        bar.update(1)
                    yield i, None, SchedulerLost(f"task not submitted: {type(exc).__name__}: {exc}")
            pending = set(futs)
            no_workers_since = None
            while pending:
                done, pending = cf.wait(pending, timeout=1.0, return_when=cf.FIRST_COMPLETED)
                for fut in done:
                    i = futs[fut]
                    try:
                        res, err = fut.result(), None
                    except (Exception, asyncio.CancelledError) as exc:   # CancelledError: a lost scheduler
                        res = None
                        err = exc if not isinstance(exc, (asyncio.CancelledError, cf.CancelledError)) else \
                            SchedulerLost(f"task cancelled ({type(exc).__name__}): the scheduler was lost")
                    if bar is not None:
                        bar.update(1)
                    yield i, res, err
                if not pending or client is None:
                    continue
                why = _cluster_state(client)
                now = time.monotonic()
                if not why:
                    no_workers_since = None
                    continue
                no_workers_since = now if no_workers_since is None else no_workers_since
                if now - no_workers_since < lost_after_s:
                    continue
                if why == "workers":
                    err_cls, text = WorkerLost, f"no Dask worker for {lost_after_s:g} s"
                else:
                    err_cls, text = SchedulerLost, (f"the Dask scheduler was lost (client {client.status} for "
                                                    f"{lost_after_s:g} s)")
                for fut in sorted(pending, key=futs.get):
                    try:
                        fut.cancel()
                    except Exception:
                        pass
                    if bar is not None:
                        bar.update(1)
                    yield futs[fut], None, err_cls(f"{text}: task lost")
                pending = set()
        finally:
            if own:
                ex.shutdown(wait=True, cancel_futures=True)
    finally:
        if bar is not None:
            bar.close()
