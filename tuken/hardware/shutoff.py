"""The second way to stop the engine: a fuel-shutoff digital output on the DAQ.

The rack is closed through the actuator's serial line; when that line, the drive or the
carriage fails, closing the rack cannot be verified.  A test cell therefore has a second
shutdown channel that shares nothing with the actuator line: a **digital output** of the
data-acquisition system that de-energises the injection pump's fuel-shutoff solenoid (or
a relay in its supply), and a **digital input** that reads the state of that circuit
back.  :class:`FuelShutoff` is the small interface a real relay or digital-I/O board
implements (two methods, :meth:`~FuelShutoff.cut` and :meth:`~FuelShutoff.read_back`);
:class:`SimulatedFuelShutoff` is the emulated line on the simulated plant.

The safe stop (:meth:`tuken.hardware.TestCell.safe_stop`) uses it whenever the rack
cannot be verified closed -- a dead host port or drive (the serial line fails), a
carriage that does not move (stuck), a position that stays open -- and verifies the cut
two ways: the line is read back as cut, **and** the measured torque falls to motoring
(at or below :attr:`SafetyLimits.fuel_cut_torque_ftlb` while the dynamometer holds the
speed).  Speed is no evidence: the dynamometer holds the speed whether the engine fires
or not.

What a real installation must wire (README, "Reliability"):

* a normally-open relay (or solid-state output) driven by a DAQ digital output, in series
  with the fuel-shutoff solenoid's supply, energised to run: a dead DAQ, a cut cable or a
  lost supply then cuts the fuel as well (fail-safe);
* an auxiliary contact of that relay (or a sense line across the solenoid) to a DAQ
  digital input, read back by :meth:`FuelShutoff.read_back`;
* nothing of it through the actuator's serial line, its drive or the host's serial port.

The cut is latched: the emulated line stays cut until a new cell is built (a real
installation resets it by hand once the cause is found).
"""
from __future__ import annotations

import types
from abc import ABC, abstractmethod

__all__ = ["FuelShutoff", "SimulatedFuelShutoff"]


class FuelShutoff(ABC):
    """A fuel-shutoff output and its read-back, independent of the actuator line."""

    @abstractmethod
    def cut(self) -> None:
        """De-energise the fuel-shutoff output (cut the fuel); latched.

        Raises
        ------
        Exception
            Whatever the digital-I/O board raises; the safe stop records it and goes on.
        """

    @abstractmethod
    def read_back(self) -> bool:
        """Read the shutoff circuit back on its digital input.

        Returns
        -------
        bool
            True when the line reads *cut* (solenoid de-energised).
        """

    def describe(self) -> str:
        """The shutoff's name in the cell's description.

        Returns
        -------
        str
        """
        return type(self).__name__


class SimulatedFuelShutoff(FuelShutoff):
    """The emulated fuel-shutoff line of the simulated plant.

    :meth:`cut` limits the plant's injected fuel to zero (the solenoid acts after the
    governor and the rack, so neither a stuck carriage nor a dead drive keeps the fuel on);
    :meth:`read_back` returns the line's state.

    Fault injection (``fault``): ``"dead"`` -- the output stage is dead, the line does not
    change and reads back *not cut*; ``"no_effect"`` -- the line reads back *cut* but the
    solenoid does not act (a jammed solenoid): only the torque shows it.

    Parameters
    ----------
    plant : tuken.plant.EngineDynoPlant
        The simulated plant (also :class:`~tuken.plant.identified.IdentifiedPlant`).
    lock : threading.Lock, optional
        Held while changing the plant (an emulator thread shares it).
    """

    def __init__(self, plant, lock=None):
        self.plant = plant
        self.lock = lock
        self.fault: str | None = None
        self._line_cut = False

    def cut(self) -> None:
        """Cut the fuel (see the class docstring for the injected faults)."""
        if self.fault == "dead":
            return
        self._line_cut = True
        if self.fault == "no_effect":
            return

        def no_fuel(rpm):
            return 0.0

        def apply():
            p = self.plant
            p.full_load_fuel = no_fuel
            # the compiled stepping (tuken.plant._kernels) copies the full-load table; a step
            # method of the instance's own sends it to the reference stepping, which honours the cut
            p.step = types.MethodType(type(p).step, p)
        if self.lock is None:
            apply()
        else:
            with self.lock:
                apply()

    def read_back(self) -> bool:
        """Returns
        -------
        bool
            True when the emulated line is cut.
        """
        return bool(self._line_cut)
