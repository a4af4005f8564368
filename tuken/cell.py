"""The test-cell interface: what strategies and the run loop ask of a cell, and how it stops.

This is the bottom of the package: it imports nothing of ``tuken``.  Every layer that
talks to a test cell uses it -- :mod:`tuken.hardware` (the :class:`~tuken.hardware.TestCell`
of the simulator, the emulator and the RS-232 driver implements it), :mod:`tuken.plant`,
:mod:`tuken.strategies` (a strategy is prepared on a :class:`Cell`) and :mod:`tuken.run`
(the loop reads a :class:`Measurement`, sends commands, and catches a :class:`SafetyStop`
by type).

* :class:`Cell` -- the protocol (``read``, ``command``, ``set_speed_reference``,
  ``advance``, ``time_s``, ``startup``, ``shutdown``, ``step_tests``), with the optional
  ``to_idle``, ``safe_stop`` and ``describe``; :func:`to_idle`, :func:`safe_stop`,
  :func:`shutdown` and :func:`describe` apply them with the documented fallbacks for a
  cell that lacks them (a test double);
* :class:`Measurement` -- one read of the cell (``AING`` in engineering units);
* :class:`SafetyStop` and its subclasses -- a *trip*: raised after the cell has been brought
  to the safe state (rack closed, dynamometer stopped) with the reason journaled;
  :class:`RunInterrupted` -- SIGINT/SIGTERM during a run (the cell is *not* yet safe).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

__all__ = ["Cell", "Measurement", "STEPS_PER_VOLT", "to_idle", "safe_stop", "shutdown", "describe",
           "SafetyStop", "LimitSwitchTrip", "MeasurementTrip", "ActuatorTrip", "WatchdogTrip", "ControlLoopAbort",
           "EngineDoesNotFire", "RunInterrupted"]

#: actuator steps per volt of the position sensor (the listings' 490.2)
STEPS_PER_VOLT = 490.2


# --------------------------------------------------------------------------------------
# one read of the cell
# --------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Measurement:
    """One reading of the cell (what ``AING`` returns, in engineering units).

    Parameters
    ----------
    time_s : float
        Cell clock (s).
    speed_rpm : float
        Measured engine speed (rpm).
    torque_ftlb : float
        Measured, prefiltered load torque (ft-lb).
    actuator_volts : float
        Throttle-actuator position sensor (V; 4.40 V is the closed-rack mark).

    ``t`` and ``position_v`` are aliases of ``time_s`` and ``actuator_volts``.
    """

    time_s: float
    speed_rpm: float
    torque_ftlb: float
    actuator_volts: float

    @property
    def t(self) -> float:
        """Alias of ``time_s`` (s)."""
        return self.time_s

    @property
    def position_v(self) -> float:
        """Alias of ``actuator_volts`` (V)."""
        return self.actuator_volts

    def actuator_steps(self, v_zero: float = 4.40) -> float:
        """Actuator position in steps from a mark.

        Parameters
        ----------
        v_zero : float
            Position voltage of the zero mark (V).

        Returns
        -------
        float
            ``(v_zero - actuator_volts) * 490.2`` steps.
        """
        return (v_zero - self.actuator_volts) * STEPS_PER_VOLT


# --------------------------------------------------------------------------------------
# the protocol
# --------------------------------------------------------------------------------------
@runtime_checkable
class Cell(Protocol):
    """What :func:`tuken.run.run_cycle` and the strategies use of a test cell.

    :class:`tuken.hardware.TestCell` implements it (simulator, emulator, RS-232 driver);
    so does any test double with these members.  ``to_idle``, ``safe_stop`` and
    ``describe`` are optional: :func:`to_idle`, :func:`safe_stop` and :func:`describe`
    fall back when a cell lacks them.
    """

    @property
    def time_s(self) -> float:
        """Cell clock (s)."""

    def read(self) -> Measurement:
        """Read speed, torque and actuator position."""

    def command(self, steps: int):
        """Relative actuator command.

        Parameters
        ----------
        steps : int
            Steps; positive opens the throttle.
        """

    def set_speed_reference(self, rpm: float):
        """Dynamometer speed reference.

        Parameters
        ----------
        rpm : float
        """

    def advance(self, dt: float) -> None:
        """Let time pass (a simulation steps, hardware sleeps).

        Parameters
        ----------
        dt : float
            Seconds, >= 0.
        """

    def startup(self):
        """``START``: idle speed, engine firing (Appendix C)."""

    def shutdown(self):
        """``STOP``: close the rack, stop the dynamometer (Appendix C)."""

    def step_tests(self, throttle_step, speed_step, speed_rpm=None):
        """``IDENT``: the throttle and the speed step test.

        Parameters
        ----------
        throttle_step : float
            Throttle step (actuator steps).
        speed_step : float
            Speed-reference step (rpm).
        speed_rpm : float, optional
            Base speed (default idle).

        Returns
        -------
        tuple
            ``(throttle_record, speed_record)``, each with ``y``, ``step_index`` and ``h``.
        """


def to_idle(cell):
    """Back to idle (1200 rpm, about zero torque) after the step tests (``START``).

    Parameters
    ----------
    cell : Cell
        A cell with ``to_idle()``; one without is started up again.

    Returns
    -------
    object
        What the cell's method returns (a :class:`Measurement` for a ``TestCell``).
    """
    f = getattr(cell, "to_idle", None)
    return f() if callable(f) else cell.startup()


def shutdown(cell):
    """``STOP`` without raising: a shutdown after a safety stop must not mask its cause.

    Parameters
    ----------
    cell : Cell

    Returns
    -------
    object or None
        What ``cell.shutdown()`` returned, None if it raised.
    """
    try:
        return cell.shutdown()
    except Exception:
        return None


def safe_stop(cell, reason: str, exc_class=None):
    """Bring the cell to the safe state without raising (``TestCell.safe_stop``).

    Parameters
    ----------
    cell : Cell
        A cell with ``safe_stop(reason, raise_=False, exc_class=...)``; one without is shut
        down (:func:`shutdown`).
    reason : str
        Why; journaled by the cell.
    exc_class : type of SafetyStop, optional
        The kind of trip recorded (default: the cell's own).

    Returns
    -------
    object or None
        What the cell's method returned, None if it raised (the safe stop journals its own
        failures; its cause is never masked).
    """
    f = getattr(cell, "safe_stop", None)
    try:
        if callable(f):
            kw = {} if exc_class is None else {"exc_class": exc_class}
            return f(reason, raise_=False, **kw)
        return shutdown(cell)
    except Exception:
        return None


def describe(cell) -> dict:
    """What the cell says of itself (``cell.describe()``), or its class name.

    Parameters
    ----------
    cell : Cell

    Returns
    -------
    dict
        JSON-serialisable description; ``{"cell": <class name>}`` for a cell without
        ``describe``.
    """
    d = getattr(cell, "describe", None)
    return d() if callable(d) else {"cell": type(cell).__name__}


# --------------------------------------------------------------------------------------
# safety stops
# --------------------------------------------------------------------------------------
class SafetyStop(RuntimeError):
    """The cell was brought to the safe state; ``reason`` says why.

    Parameters
    ----------
    reason : str
        The trip's cause, as journaled.
    """

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class LimitSwitchTrip(SafetyStop):
    """Actuator position outside the limit-switch band (ONESHOT label 11)."""


class MeasurementTrip(SafetyStop):
    """A NaN or implausible measurement."""


class ActuatorTrip(SafetyStop):
    """The actuator did not do what it was told (timeout, garbled reply, stuck, lost commands)."""


class WatchdogTrip(SafetyStop):
    """The control loop missed its deadlines or stopped calling the cell."""


class ControlLoopAbort(SafetyStop):
    """An exception inside the control loop (the ``with`` block) stopped the run."""


class EngineDoesNotFire(SafetyStop):
    """START: the throttle reached 2.2 V without the torque rising above -10 ft-lb."""


class RunInterrupted(Exception):
    """SIGINT or SIGTERM arrived during a run (raised by ``tuken.hardware.stop_on_signals``).

    Not a :class:`SafetyStop`: when it is raised the cell is *not* yet safe; whoever
    catches it (``with cell:``, :func:`tuken.run.run_cycle`) runs the safe stop.

    Parameters
    ----------
    signal_name : str
        ``"SIGINT"`` or ``"SIGTERM"`` (attribute ``signal_name``).
    """

    def __init__(self, signal_name: str):
        super().__init__(f"{signal_name} received: run stopped by the operator or the system")
        self.signal_name = signal_name
