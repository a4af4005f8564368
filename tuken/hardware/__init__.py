"""The test-cell interface and its implementations (simulator, emulator, hardware drivers).

* :class:`TestCell` (:mod:`.cell`), the procedures of Appendix C and :class:`StepTestRecord`
  (:mod:`.procedures`), :class:`SimulatedClock` and :class:`RealTimeClock` (:mod:`.clock`);
  :class:`Measurement` and the protocol it implements are :mod:`tuken.cell`'s;
* :class:`SimulatedTestCell`, :func:`emulated_test_cell` (:mod:`.simulated`);
* :class:`SerialActuator`, :class:`SimulatedActuator` and the command set (:mod:`.actuator`);
* :class:`DAQ`, :class:`SimulatedDAQ` (:mod:`.daq`);
* :class:`ActuatorEmulator`, :class:`Faults` (:mod:`.emulator`);
* :class:`FuelShutoff`, :class:`SimulatedFuelShutoff`: the second shutdown channel (:mod:`.shutoff`);
* :class:`Journal`, :func:`read_journal`, :func:`journal_samples` (:mod:`.journal`);
* :class:`SafetyLimits`, the watchdog, the signal guard and the trips (:mod:`.safety`; the trip
  classes are defined in :mod:`tuken.cell`).
"""
from .actuator import (
                       SLEW_CLOSE,
                       SLEW_OPEN,
                       STOP,
                       Actuator,
                       ActuatorError,
                       ActuatorLinkError,
                       ActuatorProtocolError,
                       ActuatorTimeout,
                       SerialActuator,
                       SimulatedActuator,
                       format_move,
                       parse_command,
)
from .cell import IDLE_RPM, Measurement, RealTimeClock, SimulatedClock, StepTestRecord, TestCell
from .daq import DAQ, SimulatedDAQ
from .emulator import ActuatorEmulator, Faults
from .journal import (
                       Journal,
                       RunRecord,
                       StopRecord,
                       check_out_dir,
                       journal_samples,
                       read_journal,
                       read_run_record,
                       read_stop_record,
)
from .safety import (
                       ActuatorTrip,
                       ControlLoopAbort,
                       EngineDoesNotFire,
                       HangWatchdog,
                       LimitSwitchTrip,
                       MeasurementTrip,
                       RecordTrip,
                       RunInterrupted,
                       SafetyLimits,
                       SafetyStop,
                       WatchdogTrip,
                       check_measurement,
                       stop_on_signals,
)
from .shutoff import FuelShutoff, SimulatedFuelShutoff
from .simulated import SimulatedTestCell, emulated_test_cell

__all__ = [
    "SLEW_CLOSE", "SLEW_OPEN", "STOP", "Actuator", "ActuatorError", "ActuatorLinkError", "ActuatorProtocolError",
    "ActuatorTimeout",
    "SerialActuator", "SimulatedActuator", "format_move", "parse_command",
    "IDLE_RPM", "Measurement", "RealTimeClock", "SimulatedClock", "StepTestRecord", "TestCell",
    "DAQ", "SimulatedDAQ", "ActuatorEmulator", "Faults", "Journal", "journal_samples", "read_journal", "RunRecord",
    "check_out_dir", "read_run_record", "StopRecord", "read_stop_record",
    "ActuatorTrip", "ControlLoopAbort", "EngineDoesNotFire", "HangWatchdog", "LimitSwitchTrip", "MeasurementTrip",
    "RecordTrip", "RunInterrupted", "SafetyLimits", "SafetyStop", "WatchdogTrip", "check_measurement", "stop_on_signals",
    "SimulatedTestCell", "emulated_test_cell", "FuelShutoff", "SimulatedFuelShutoff",
]
