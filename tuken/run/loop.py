"""The control loop of ``PROGRAM ONESHOT`` / ``PROGRAM ENGINE`` on a test cell.

:class:`CycleLoop` holds one run's state -- the strategy, the cell, the records being
measured, the fallbacks, the computing times and the outcome (abort reason, stop time,
preparation time) -- and :meth:`CycleLoop.run` goes through start-up, preparation, the
return to idle and the cycle, then builds the :class:`~tuken.run.CycleRun`.  Safety stops
are caught by type (:class:`tuken.cell.SafetyStop`); any other exception first brings the
cell to the safe state.
"""
from __future__ import annotations

import contextlib
import math
import os
import time

import numpy as np

from tuken import cell as cells
from tuken.cell import ControlLoopAbort, RunInterrupted, SafetyStop
from tuken.cycle import ReferenceCycle
from tuken.epa import validate
from tuken.hardware.safety import stop_on_signals

from .result import RULES, CycleRun, _Trace

__all__ = ["CycleLoop"]

_clock = time.perf_counter

#: the per-period records every run keeps (the strategy's parameters are added to these)
LOG_KEYS = ("t", "r", "y", "speed", "u", "u_unlimited", "de", "position_v")


def _engine_torque(rec_speed: np.ndarray, rec_load: np.ndarray, cycle: ReferenceCycle) -> tuple:
    """Feedback records paired with the reference as the listing's loop 39 does."""
    n = len(cycle)
    speed = rec_speed[1:n + 1].copy()
    load = rec_load[1:n + 1].copy()
    ext = np.concatenate([rec_speed[:n + 1], rec_speed[n:n + 1]])   # SPEED(1201) = SPEED(1200)
    ref = cycle.speed_rpm
    nxt = np.concatenate([ref[1:], ref[-1:]])                         # SPREF(1200) = SPREF(1199)
    apply = (nxt != ref) & ~cycle.motoring
    corr = cycle.engine.inertia_ftlb_per_rpm * (ext[2:n + 2] - ext[0:n])
    torque = load + np.where(apply, corr, 0.0)
    return speed, load, torque


class CycleLoop:
    """One transient test of ``strategy`` on ``cell``: its state and its phases.

    Parameters
    ----------
    strategy : Strategy
        Prepared or not (an unprepared one is prepared on the cell, with its step tests).
    cell : tuken.cell.Cell
        The test cell.
    cycle : ReferenceCycle
        The reference cycle (denormalised).
    seed : int
        Seed of the preparation's random generator (and recorded in the result).
    progress : bool or None
        tqdm bar over the seconds (None: on for cycles of 600 s or more unless
        ``TQDM_DISABLE`` is set).
    abort_rms_ftlb, abort_window_s : float
        The divergence monitor: stop as unstable when the RMS load-torque error over the last
        ``abort_window_s`` seconds exceeds ``abort_rms_ftlb``.
    record : object with ``second(j, time_s, ref_speed, ref_load, speed, load)``, optional
        Receives every per-second record as it is measured.

    Attributes
    ----------
    log : dict of lists
        The per-period records (:data:`LOG_KEYS` and the strategy's parameters).
    rec_speed, rec_load : numpy.ndarray
        The per-second reads (``len(cycle) + 1``; NaN where not measured).
    fallbacks : list of (float, str)
        ``(time_s, reason)`` of every fallback the strategy took.
    step_times : list of float
        Computing time of each control period (s; the strategy only, not the cell).
    abort : str
        Why the run stopped ('' while it runs or when it completed).
    stopped_at : float
        Seconds into the cycle at which it stopped (NaN if it did not).
    prepare_s : float
        Wall time of the preparation (s).
    t_loop : float or None
        ``perf_counter`` at the start of the cycle (None if it never started).
    t_cycle : float
        Cycle time reached by the loop (s from the cycle start).
    """

    def __init__(self, strategy, cell, cycle: ReferenceCycle, seed: int = 0, progress: bool | None = None,
                 abort_rms_ftlb: float = 100.0, abort_window_s: float = 10.0, record=None):
        self.strategy, self.cell, self.cycle, self.seed = strategy, cell, cycle, int(seed)
        self.progress, self.record = progress, record
        self.abort_rms_ftlb, self.abort_window_s = float(abort_rms_ftlb), float(abort_window_s)
        n = len(cycle)
        self.log: dict = {k: [] for k in LOG_KEYS}
        self.rec_speed = np.full(n + 1, np.nan)
        self.rec_load = np.full(n + 1, np.nan)
        self.fallbacks: list = []
        self.step_times: list = []
        self.abort = ""
        self.stopped_at = math.nan
        self.prepare_s = 0.0
        self.t_loop: float | None = None
        self.t_cycle = 0.0

    # ------------------------------------------------------------------ the whole run
    def run(self, signals: bool = True) -> CycleRun:
        """Start-up, preparation, idle, the cycle; then shut down, validate, return the result.

        Parameters
        ----------
        signals : bool
            In the main thread, turn SIGINT and SIGTERM into a safe stop (the run returns
            INVALID with the signal as its reason).

        Returns
        -------
        CycleRun

        Raises
        ------
        BaseException
            Any exception other than a safety stop or a signal, after the cell was brought
            to the safe state (``cell.safe_stop``).
        """
        t_start = time.perf_counter()
        guard = stop_on_signals() if signals else contextlib.nullcontext({"pending": [], "stopping": False})
        with guard as sig:
            try:
                self.phases()
            except RunInterrupted as exc:
                sig["stopping"] = True
                self.abort = f"interrupted: {exc}"
                cells.safe_stop(self.cell, self.abort, ControlLoopAbort)
            except BaseException as exc:
                # anything unexpected (a bug, a failure outside the cell's own checks): the
                # cell goes to the safe state first, then the error is raised
                sig["stopping"] = True
                cells.safe_stop(self.cell, f"unexpected error in the run: {type(exc).__name__}: {exc}",
                                ControlLoopAbort)
                raise
            if self.abort and self.t_loop is not None and not math.isfinite(self.stopped_at):
                self.stopped_at = float(self.t_cycle)
            sig["stopping"] = True
            t_loop = self.t_loop if self.t_loop is not None else time.perf_counter()
            loop_s = time.perf_counter() - t_loop
            cells.shutdown(self.cell)
        return self.result(loop_s, time.perf_counter() - t_start)

    def result(self, loop_s: float, total_s: float) -> CycleRun:
        """The :class:`CycleRun` of the records so far, validated against every rule set.

        Parameters
        ----------
        loop_s, total_s : float
            Wall time of the cycle and of the whole run (s).

        Returns
        -------
        CycleRun
        """
        cycle, strat = self.cycle, self.strategy
        speed, load, torque = _engine_torque(self.rec_speed, self.rec_load, cycle)
        validation = {rules: validate(cycle, _Trace(cycle.time_s, speed, torque), rules) for rules in RULES}
        length = len(self.log["t"])
        control = {k: np.asarray(v, dtype=float) for k, v in self.log.items() if len(v) == length}
        st = self.step_times
        return CycleRun(strategy=strat.name, seed=self.seed, reference=cycle, time_s=cycle.time_s.copy(),
                        speed_rpm=speed, load_torque_ftlb=load, torque_ftlb=torque, control=control,
                        fallbacks=tuple(self.fallbacks), validation=validation, completed=not self.abort,
                        abort_reason=self.abort, stopped_at_s=self.stopped_at, strategy_info=strat.describe(),
                        cell_info=cells.describe(self.cell),
                        timings={"prepare": self.prepare_s, "cycle": loop_s, "total": total_s,
                                 "step_mean": float(np.mean(st)) if st else math.nan,
                                 "step_max": float(np.max(st)) if st else math.nan,
                                 "period": strat.timing.h if strat.timing else math.nan})

    # ------------------------------------------------------------------ phases
    def phases(self) -> None:
        """Start-up, preparation, return to idle and the cycle; the outcome goes into ``abort``."""
        strat, cell = self.strategy, self.cell
        try:
            cell.startup()
        except SafetyStop as exc:
            self.abort = f"cell start-up failed: {exc}"
            return
        if not strat.prepared:
            t0 = time.perf_counter()
            try:
                try:
                    strat.prepare(cell, rng=np.random.default_rng(self.seed))
                except SafetyStop as exc:       # before RuntimeError: SafetyStop is one
                    self.abort = f"cell safety stop during preparation: {exc}"
                    return
                except (RuntimeError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
                    self.abort = f"preparation failed: {exc}"
                    return
                try:
                    cells.to_idle(cell)
                except SafetyStop as exc:
                    self.abort = f"cell safety stop returning to idle after preparation: {exc}"
                    return
            finally:
                self.prepare_s = time.perf_counter() - t0
        self.t_loop = time.perf_counter()
        self.abort = self.cycle_loop()

    def _bar(self):
        progress = self.progress
        if progress is None:
            progress = len(self.cycle) >= 600 and os.environ.get("TQDM_DISABLE", "") in ("", "0")
        if not progress:
            return None
        from tqdm.auto import tqdm
        return tqdm(total=len(self.cycle) + 1, desc=f"{self.strategy.name} cycle", unit="s", leave=False)

    def cycle_loop(self) -> str:
        """The control loop of ``PROGRAM ONESHOT`` / ``ENGINE`` over the whole cycle.

        ``step_times`` receives the computing time of each control period (the strategy's
        ``control`` plus its ``observe`` calls, without the cell), to compare with the
        real-time budget of one period.

        Returns
        -------
        str
            Why the run stopped ('' when it completed): a non-finite measurement, the actuator
            limit switch, a cell safety stop (caught by type), the divergence monitor, a
            controller failure or the strategy's own abort.
        """
        strat, port, cycle, record = self.strategy, self.cell, self.cycle, self.record
        rec_speed, rec_load, fallbacks, step_times = self.rec_speed, self.rec_load, self.fallbacks, self.step_times
        abort_rms = self.abort_rms_ftlb
        timing = strat.timing
        P, M, kout = timing.periods_per_second, timing.reads_per_period, timing.speed_output_period
        dt = timing.read_dt
        n = len(cycle)
        spref = cycle.speed_rpm.tolist()
        torref = cycle.load_torque_ftlb.tolist()
        ds = (cycle.speed_rpm - cycle.speed_rpm[0]).tolist()
        limits = strat.limits
        # AVE: the idle torque averaged over ten reads
        ave = 0.0
        for _ in range(10):
            ave += port.read().torque_ftlb
        ave /= 10.0
        s0 = port.read()
        if not all(math.isfinite(v) for v in (ave, s0.speed_rpm, s0.position_v)):
            return "non-finite measurement before the cycle start (idle torque, speed or actuator position)"
        strat.c_start = float(s0.position_v)
        strat.begin(ave, s0.speed_rpm)
        sent = 0
        err_sq = []          # squared torque error per second for the divergence monitor
        win = max(1, int(round(self.abort_window_s)))
        bar = self._bar()
        L = self.log
        # absolute schedule (ONESHOT: ``IF(T(JJ).LT.(H*IJ)) GO TO 333`` against the clock
        # started at the cycle start): read k of the cycle is due at t0 + k*dt.  Advancing by
        # dt per read instead let a cell that steps on a 20 ms grid round every 1/7, 1/6 or
        # 1/4 s period up (0.16, 0.18, 0.26 s), so the cycle ran 4-12 % slow.
        t0 = port.time_s
        k_read = 0
        self.t_cycle = 0.0
        try:
            for j in range(n + 1):
                jr = j if j < n else n - 1
                r = torref[jr]
                esum = 0.0
                for p in range(P):
                    de = ds[jr - 1] if (p < kout and jr > 0) else ds[jr]
                    for m in range(M):
                        s = port.read()
                        if m == 0:
                            if not (math.isfinite(s.torque_ftlb) and math.isfinite(s.speed_rpm)
                                    and math.isfinite(s.position_v)):
                                return f"non-finite measurement at {s.t:.2f} s"
                            if limits.tripped(s.position_v):
                                return (f"actuator limit switch at {s.t:.2f} s (position "
                                        f"{s.position_v:.2f} V outside {limits.trip_low}-{limits.trip_high} V)")
                            tc = _clock()
                            act = strat.control(s, r, de, float(sent))
                            step_times.append(_clock() - tc)
                            if act.abort:
                                return act.reason or "strategy stopped the run"
                            if act.fallback:
                                fallbacks.append((s.t, act.fallback))
                            if not math.isfinite(act.u):
                                return f"controller output not finite at {s.t:.2f} s"
                            step = int(act.u) - sent
                            if step:
                                port.command(step)
                                sent += step
                            if p == kout:
                                port.set_speed_reference(float(spref[jr]))
                                rec_speed[j] = s.speed_rpm
                                rec_load[j] = s.torque_ftlb
                                if record is not None:
                                    record.second(j, s.t, spref[jr], torref[jr], s.speed_rpm, s.torque_ftlb)
                            L["t"].append(s.t)
                            L["r"].append(r)
                            L["y"].append(s.torque_ftlb)
                            L["speed"].append(s.speed_rpm)
                            L["u"].append(float(sent))
                            L["u_unlimited"].append(act.u_unlimited)
                            L["de"].append(de)
                            L["position_v"].append(s.position_v)
                            for k, v in act.params.items():
                                L.setdefault(k, [math.nan] * (len(L["t"]) - 1)).append(v)
                            for k in L:
                                if len(L[k]) < len(L["t"]):
                                    L[k].append(math.nan)
                            esum += (s.torque_ftlb - r) ** 2
                        if M > 1:
                            tc = _clock()
                            strat.observe(s, float(sent), de)
                            step_times[-1] += _clock() - tc
                        else:
                            strat.observe(s, float(sent), de)
                        k_read += 1
                        self.t_cycle = k_read * dt
                        port.advance(max(0.0, t0 + k_read * dt - port.time_s))
                err_sq.append(esum / P)
                if j >= win and not cycle.motoring[jr]:
                    rms = math.sqrt(sum(err_sq[-win:]) / win)
                    if rms > abort_rms:
                        # no time in the reason: the run's stop text gives the cycle time of the stop
                        # (CycleRun.stop_text), and the cell's own clock would be a second time scale
                        return (f"unstable: RMS load-torque error {rms:.0f} ft-lb over the last "
                                f"{win} s (limit {abort_rms:g})")
                if bar is not None:
                    bar.update(1)
        except SafetyStop as exc:
            return f"cell safety stop: {exc}"
        except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
            return f"controller failure: {exc}"
        finally:
            if bar is not None:
                bar.close()
            try:
                if sent:
                    port.command(0)
            except Exception:
                pass
        return ""
