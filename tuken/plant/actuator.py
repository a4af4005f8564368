"""The PP-125 step-motor actuator of Section 3.1 (re-exported by :mod:`tuken.plant.blocks`)."""
from __future__ import annotations

import numpy as np

from tuken.cell import STEPS_PER_VOLT


# --------------------------------------------------------------------------------------
# 3.1 step-motor actuator
# --------------------------------------------------------------------------------------
class StepMotorActuator:
    """PP-125 step-motor linear actuator with its own microprocessor (Section 3.1).

    Position ``steps`` counts from the closed-rack end (positive steps open the throttle,
    the sign convention of the listings: ``+dddd`` moves toward lower sensor voltage).
    Sensor voltage ``v = v_zero - steps/490.2``.  A command received at time ``t`` takes
    effect at ``t + latency_s`` (the microprocessor's parse-and-start time); the carriage
    then moves at ``max_speed_steps_s`` (15 in/s, Table 3.1) -- practically within one
    50 Hz period for the controller's commands.  ``slew(+1|-1)`` starts a constant-speed
    move (the listings' ``M+5``/``M-5``) that runs until ``stop()`` or a limit switch;
    the limit switches at ``limit_low_v``/``limit_high_v`` (about 1.2 and 4.6 V, the
    listing's limit-switch test) stop any motion.

    Faults (for the emulator and fault tests): ``stuck`` (commands accepted, no motion),
    ``lose_small`` (probability that a command with ``|n| <= 5`` is lost, Section 5.6).

    Section 3.1 describes a linearised third-order step-motor model; at 15 in/s and
    800 steps per inch its settling is a few milliseconds, far below the 20 ms base
    period, so the motor is modelled by its latency, speed and travel limits only.

    Parameters
    ----------
    dt : float
        Base period (s; the plant's 0.02).
    latency_s : float
        Command latency (s).
    steps_per_volt, v_zero : float
        Position-sensor calibration.
    max_speed_steps_s, slew_speed_steps_s : float
        Carriage speed for moves and for slews (steps/s).
    limit_low_v, limit_high_v : float
        Limit switches (V).
    steps : float
        Initial position (steps).
    lose_small : float
        Probability of losing a command of 5 steps or less.
    rng : numpy.random.Generator, optional
        For the losses.
    """

    def __init__(self, dt: float, latency_s: float = 0.05, steps_per_volt: float = STEPS_PER_VOLT,
                 v_zero: float = 4.40, max_speed_steps_s: float = 12000.0, slew_speed_steps_s: float = 150.0,
                 limit_low_v: float = 1.2, limit_high_v: float = 4.6, steps: float = 0.0,
                 lose_small: float = 0.0, rng=None):
        if dt <= 0 or latency_s < 0 or max_speed_steps_s <= 0 or slew_speed_steps_s <= 0:
            raise ValueError("actuator: dt, speeds must be positive and latency_s >= 0")
        if not limit_low_v < limit_high_v:
            raise ValueError("actuator: limit_low_v must be below limit_high_v")
        self.dt = float(dt)
        self.latency_s = float(latency_s)
        self.steps_per_volt = float(steps_per_volt)
        self.v_zero = float(v_zero)
        self.max_step = float(max_speed_steps_s) * dt
        self.slew_step = float(slew_speed_steps_s) * dt
        # travel limits in steps (limit switches)
        self.min_steps = (v_zero - limit_high_v) * steps_per_volt
        self.max_steps = (v_zero - limit_low_v) * steps_per_volt
        self.steps = float(steps)
        self.target = float(steps)
        self.slewing = 0          # +1 opening, -1 closing, 0 idle
        self.queue: list = []     # (activation time, kind, value)
        self.limit_hit = False
        self.stuck = False
        self.lose_small = float(lose_small)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.received = 0
        self.lost = 0

    @property
    def volts(self) -> float:
        """Position-sensor voltage (V)."""
        return self.v_zero - self.steps / self.steps_per_volt

    def command(self, n: int, t: float) -> bool:
        """Relative move of ``n`` steps received at time ``t``; returns False if lost.

        Parameters
        ----------
        n : int
            Steps; positive opens.
        t : float
            Plant time (s).

        Returns
        -------
        bool
        """
        self.received += 1
        if self.lose_small > 0.0 and abs(n) <= 5 and n != 0:
            if self.lose_small >= 1.0 or self.rng.random() < self.lose_small:
                self.lost += 1
                return False
        self.queue.append((t + self.latency_s, 0, int(n)))
        return True

    def slew(self, direction: int, t: float) -> None:
        """Start a slew move (``M+5`` opens, ``M-5`` closes) after the latency.

        Parameters
        ----------
        direction : int
            +1 opens, -1 closes.
        t : float
            Plant time (s).
        """
        self.received += 1
        self.queue.append((t + self.latency_s, 1, 1 if direction > 0 else -1))

    def stop(self, t: float) -> None:
        """``@``: stop any motion (after the latency).

        Parameters
        ----------
        t : float
            Plant time (s).
        """
        self.received += 1
        self.queue.append((t + self.latency_s, 2, 0))

    def update(self, t: float) -> None:
        """Advance one base period ending at time ``t + dt`` (commands due by ``t`` apply).

        Parameters
        ----------
        t : float
            Plant time (s).
        """
        q = self.queue
        if q:
            keep = []
            for item in q:
                if item[0] <= t + 1e-12:
                    kind = item[1]
                    if kind == 0:
                        self.slewing = 0
                        self.target = self.target + item[2]
                    elif kind == 1:
                        self.slewing = item[2]
                    else:
                        self.slewing = 0
                        self.target = self.steps
                else:
                    keep.append(item)
            self.queue = keep
        if self.stuck:
            self.target = self.steps
            return
        if self.slewing:
            self.target = self.steps + self.slewing * self.slew_step
        d = self.target - self.steps
        if d != 0.0:
            if d > self.max_step:
                d = self.max_step
            elif d < -self.max_step:
                d = -self.max_step
            s = self.steps + d
            if s >= self.max_steps:
                s = self.max_steps
                self.target = s
                self.slewing = 0
                self.limit_hit = True
            elif s <= self.min_steps:
                s = self.min_steps
                self.target = s
                self.slewing = 0
                self.limit_hit = True
            self.steps = s
