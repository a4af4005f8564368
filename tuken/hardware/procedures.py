"""The procedures of Appendix C on a test cell: ``START``, ``STOP``, ``IDENT`` and the return to idle.

:class:`CellProcedures` is the part of :class:`~tuken.hardware.TestCell` built only from its
primitives (``read``, ``advance``, ``wait_next``, ``set_speed_reference``, ``command_steps``,
the actuator's slew, ``safe_stop``); :class:`StepTestRecord` is what an ``IDENT`` step test
records.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tuken.cell import ActuatorTrip, EngineDoesNotFire, Measurement, SafetyStop

from .actuator import ActuatorError

__all__ = ["CellProcedures", "StepTestRecord", "IDLE_RPM"]

#: idle speed of the John Deere 4276T (rpm; ``START`` writes count 2168)
IDLE_RPM = 1200.0


@dataclass(frozen=True, eq=False)
class StepTestRecord:
    """One ``IDENT`` step test: 500 load-torque samples at 50 Hz, step after sample 250.

    ``y`` torque (ft-lb), ``t`` sample times from the first sample (s), ``speed_rpm``,
    ``actuator_volts``; ``step_index`` (1-based, the step is sent right after that
    sample, the convention of ``tuken.ident.identify_step``); ``h`` = 0.02 s;
    ``amplitude``: the input size the listing passes to ``parest`` (``ACTIN`` = 100);
    ``input_change``: the physical change (+100 steps, or -100 rpm for the speed test,
    whose reference steps *down* from 1300 to 1200 rpm in ``IDENT``);
    ``operating_rpm``: reference during the record before the step.
    """

    kind: str
    y: np.ndarray
    t: np.ndarray
    speed_rpm: np.ndarray
    actuator_volts: np.ndarray
    amplitude: float
    input_change: float
    operating_rpm: float
    step_index: int = 250
    h: float = 0.02
    info: dict = field(default_factory=dict)

    @property
    def u(self) -> np.ndarray:
        """Input sequence in the ``amplitude`` convention (0 up to the step, then amplitude)."""
        u = np.zeros_like(self.y)
        u[self.step_index:] = self.amplitude
        return u

    def plot(self):
        """The record: load torque and speed against time, the step marked.

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
        ax[0].plot(self.t, self.y, ".", ms=2)
        ax[0].axvline((self.step_index - 1) * self.h, color="k", lw=0.5)
        ax[0].set_ylabel("load torque (ft-lb)")
        ax[0].set_title(f"{self.kind} step test at {self.operating_rpm:.0f} rpm")
        ax[1].plot(self.t, self.speed_rpm)
        ax[1].set_ylabel("speed (rpm)")
        ax[1].set_xlabel("time (s)")
        fig.tight_layout()
        return fig



class CellProcedures:
    """``START``, ``STOP``, ``IDENT`` and the return to idle (mixed into :class:`~tuken.hardware.TestCell`)."""

    def _poll_until(self, cond, timeout_s: float, what: str, period: float = 0.02) -> Measurement:
        t_end = self.clock.now() + timeout_s
        while True:
            m = self.read()
            if cond(m):
                return m
            if self.clock.now() >= t_end:
                self.safe_stop(f"{what}: not reached within {timeout_s:.0f} s", SafetyStop)
            self.advance(period)

    def _slew(self, direction: int, what: str) -> None:
        self._rebaseline()
        self._slewing = True
        try:
            self.actuator.slew(direction)
        except ActuatorError as exc:
            self.safe_stop(f"actuator: {exc}", ActuatorTrip)
        self._event("slew", direction=direction, until=what)

    def _end_slew(self) -> None:
        if self.tripped is None:
            try:
                self.actuator.stop()
            except ActuatorError as exc:
                self.safe_stop(f"actuator: {exc}", ActuatorTrip)
            self.advance(self.limits.position_settle_s)   # let the stop take effect before re-tracking
        self._slewing = False
        self._rebaseline()

    def _slew_until(self, direction: int, cond, timeout_s: float, what: str) -> Measurement:
        self._slew(direction, what)
        try:
            m = self._poll_until(cond, timeout_s, what)
        finally:
            self._end_slew()
        return m

    def startup(self, idle_rpm: float = IDLE_RPM, settle_s: float = 5.0, zero_torque: bool = True,
                timeout_s: float = 60.0) -> Measurement:
        """``START``: idle speed reference, open the throttle until the engine fires.

        Sets the reference (count 2168 = 1200 rpm), lets the dynamometer bring the engine
        to speed (``settle_s``; the listing assumes it is already turning), then slews
        the throttle open (``M+5``) until the torque exceeds -10 ft-lb; if the actuator
        reaches 2.2 V first the engine "does not fire": the rack is closed, the reference
        set to 0 and :class:`~tuken.cell.EngineDoesNotFire` raised.

        Parameters
        ----------
        idle_rpm : float
            Idle speed reference (rpm).
        settle_s : float
            Time given to the dynamometer to bring the engine to speed (s).
        zero_torque : bool
            Then bring the torque into 0..20 ft-lb as ``IDENT`` does (:meth:`to_zero_torque`).
        timeout_s : float
            Longest slew (cell s).

        Returns
        -------
        tuken.cell.Measurement
            The last reading.

        Raises
        ------
        EngineDoesNotFire
            See above (the cell is then in the safe state).
        """
        self._shut = False
        self._event("startup", idle_rpm=idle_rpm)
        self.set_speed_reference(idle_rpm)
        self.advance(settle_s)
        m = self.read()
        if m.torque_ftlb <= -10.0:
            self._slew(+1, "torque > -10 ft-lb (START)")
            t_end = self.clock.now() + timeout_s
            while True:
                self.advance(0.02)
                m = self.read()
                if m.torque_ftlb > -10.0:
                    break
                if m.actuator_volts < 2.2 or self.clock.now() > t_end:
                    self._slewing = False
                    self.safe_stop("START: engine does not fire (throttle at "
                                   f"{m.actuator_volts:.2f} V, torque {m.torque_ftlb:.1f} ft-lb)", EngineDoesNotFire)
            self._end_slew()
        if zero_torque:
            m = self.to_zero_torque()
        self.reset_schedule()
        return m

    def to_zero_torque(self, low: float = 0.0, high: float = 20.0, settle_s: float = 3.0, passes: int = 4,
                       timeout_s: float = 90.0) -> Measurement:
        """Bring the load torque into ``low..high`` ft-lb by slewing (``IDENT``'s adjustment).

        ``IDENT`` makes one correction (``M-5`` until below 20, or ``M+5`` until above 0);
        here the correction is repeated after ``settle_s`` up to ``passes`` times because
        the prefiltered torque lags the throttle.

        Parameters
        ----------
        low, high : float
            The band (ft-lb).
        settle_s : float
            Wait after each correction (s).
        passes : int
            Largest number of corrections.
        timeout_s : float
            Longest slew (cell s); a slew that does not reach the band trips the cell.

        Returns
        -------
        tuken.cell.Measurement
            The last reading.
        """
        m = self.read()
        for _ in range(passes):
            if m.torque_ftlb > high:
                self._slew_until(-1, lambda r: r.torque_ftlb <= high, timeout_s, f"torque <= {high}")
            elif m.torque_ftlb < low:
                self._slew_until(+1, lambda r: r.torque_ftlb >= low, timeout_s, f"torque >= {low}")
            else:
                break
            self.advance(settle_s)
            m = self.read()
        return m

    def to_idle(self, ramp_rpm_s: float = 100.0) -> Measurement:
        """Back to idle: 1200 rpm reference and about zero torque.

        The reference is ramped (a step from the top speed band, 2100 -> 1200 rpm, made the
        dynamometer brake the engine so hard that the load torque reached the converter rail
        and tripped the cell).

        Parameters
        ----------
        ramp_rpm_s : float
            Ramp rate of the reference (rpm/s), > 0.

        Returns
        -------
        tuken.cell.Measurement
            The last reading.

        Raises
        ------
        ValueError
            For a rate that is not positive.
        """
        if not ramp_rpm_s > 0:
            raise ValueError(f"ramp_rpm_s must be positive, got {ramp_rpm_s!r}")
        rpm = float(self.speed_reference_rpm)
        step = ramp_rpm_s * 0.1
        while abs(rpm - IDLE_RPM) > step:
            rpm += step if IDLE_RPM > rpm else -step
            self.set_speed_reference(rpm)
            self.advance(0.1)
        self.set_speed_reference(IDLE_RPM)
        self.advance(3.0)
        return self.to_zero_torque()

    def shutdown(self, cooldown_rpm: float = IDLE_RPM, cooldown_s: float = 0.0, timeout_s: float = 120.0) -> None:
        """``STOP``: close the rack (``M-5`` until above 4.35 V), cool down at idle, stop the dyno.

        Nothing is done on a tripped cell (the safe stop has already run).

        Parameters
        ----------
        cooldown_rpm : float
            Reference during the cool-down (rpm).
        cooldown_s : float
            Length of the cool-down (s).
        timeout_s : float
            Longest slew closed (cell s).
        """
        if self.tripped is not None:
            return
        self._event("shutdown")
        self._slew_until(-1, lambda r: r.actuator_volts > 4.35, timeout_s, "rack closed (> 4.35 V)")
        self.set_speed_reference(cooldown_rpm)
        if cooldown_s > 0:
            self.advance(cooldown_s)
        self.set_speed_reference(0.0)
        self._shut = True

    def record(self, n_samples: int = 500, step_index: int = 250, action=None, h: float = 0.02):
        """Sample the cell at a fixed rate, with one action after a given sample.

        Parameters
        ----------
        n_samples : int
            Readings.
        step_index : int
            ``action()`` is called right after this (1-based) sample.
        action : callable, optional
        h : float
            Sampling period (s; 0.02 = 50 Hz).

        Returns
        -------
        list of tuken.cell.Measurement
        """
        self.reset_schedule()
        ms = []
        for j in range(1, n_samples + 1):
            ms.append(self.read())
            if j == step_index and action is not None:
                action()
            self.wait_next(h)
        self.reset_schedule()
        return ms

    def step_test(self, kind: str = "throttle", amplitude: float = 100, operating_rpm: float = 1300.0,
                  settle_s: float = 5.0, adjust: bool = True, n_samples: int = 500, step_index: int = 250,
                  h: float = 0.02) -> StepTestRecord:
        """One ``IDENT`` step test.

        ``kind="throttle"``: at reference ``operating_rpm`` a relative move of ``amplitude``
        steps is sent after sample ``step_index`` (then moved back after the record).
        ``kind="speed"``: the reference steps from ``operating_rpm`` to
        ``operating_rpm - amplitude`` (``IDENT``: 1300 -> 1200 rpm, recorded as input
        ``+amplitude``).

        Parameters
        ----------
        kind : str
            ``"throttle"`` or ``"speed"``.
        amplitude : float
            Steps (throttle) or rpm (speed), finite and non-zero.
        operating_rpm : float
            Reference before the step (rpm).
        settle_s : float
            Wait at the operating point (s).
        adjust : bool
            First bring the torque into 0..20 ft-lb.
        n_samples, step_index : int
            Record length and the sample after which the step is sent (500 and 250 in ``IDENT``).
        h : float
            Sampling period (s).

        Returns
        -------
        StepTestRecord

        Raises
        ------
        ValueError
            For an unknown kind, a bad record layout or amplitude.
        """
        if kind not in ("throttle", "speed"):
            raise ValueError(f"kind must be 'throttle' or 'speed', got {kind!r}")
        if not (isinstance(n_samples, int) and 1 <= step_index < n_samples):
            raise ValueError("need integer n_samples and 1 <= step_index < n_samples")
        if not math.isfinite(amplitude) or amplitude == 0:
            raise ValueError(f"amplitude must be finite and non-zero, got {amplitude!r}")
        self._event("step_test", kind=kind, amplitude=amplitude, operating_rpm=operating_rpm)
        self.set_speed_reference(operating_rpm)
        self.advance(settle_s)
        if adjust:
            self.to_zero_torque()
            self.advance(settle_s)
        if kind == "throttle":
            action = lambda: self._step_command(int(amplitude))    # noqa: E731
        else:
            action = lambda: self.set_speed_reference(operating_rpm - amplitude)  # noqa: E731
        ms = self.record(n_samples, step_index, action, h)
        if kind == "throttle":
            self._step_command(-int(amplitude))
        t0 = ms[0].time_s
        return StepTestRecord(kind, np.array([m.torque_ftlb for m in ms]), np.array([m.time_s - t0 for m in ms]),
                              np.array([m.speed_rpm for m in ms]), np.array([m.actuator_volts for m in ms]),
                              float(abs(amplitude)), float(amplitude if kind == "throttle" else -amplitude),
                              float(operating_rpm), step_index, h)

    def _step_command(self, n: int) -> None:
        # the identification step must go out whole: bypass the rate-limit hold
        self.actuator._last_send = -1e9
        sent = self.command_steps(n)
        if sent != n:
            self.safe_stop(f"step command {n} was clipped to {sent} by the travel limits", SafetyStop)

    def step_tests(self, throttle_step: float = 100, speed_step: float = 100, speed_rpm: float | None = None,
                   settle_s: float = 5.0):
        """``IDENT``: throttle test then speed test.

        The throttle test runs at ``speed_rpm + speed_step`` (``IDENT`` writes ``1.808925*1300``),
        the speed test steps the reference from there down to ``speed_rpm``; afterwards the torque
        is brought back into 0..30 ft-lb at ``speed_rpm``.

        Parameters
        ----------
        throttle_step : float
            Throttle step (actuator steps; 100 = 1/8 inch).
        speed_step : float
            Speed-reference step (rpm).
        speed_rpm : float, optional
            Base speed (default 1200 rpm).
        settle_s : float
            Wait at each operating point (s).

        Returns
        -------
        (StepTestRecord, StepTestRecord)
            The throttle and the speed record.
        """
        base = IDLE_RPM if speed_rpm is None else float(speed_rpm)
        rt = self.step_test("throttle", throttle_step, base + speed_step, settle_s)
        rs = self.step_test("speed", speed_step, base + speed_step, settle_s, adjust=False)
        self.set_speed_reference(base)
        self.advance(settle_s)
        self.to_zero_torque(0.0, 30.0)
        self.reset_schedule()
        return rt, rs
