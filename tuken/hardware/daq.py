"""Data-acquisition interface: three analog inputs, one analog output (RTI-820, listings).

Channels as ``AIG820(LCHAN, BOARD, CHA, COUNT)`` configures them: input 0 speed, input 1
load torque, input 2 actuator position; output 0 the dynamometer speed reference.
:class:`DAQ` returns volts (``10*count/4095 - 5``); the engineering calibrations are in
:mod:`tuken.plant.blocks` (re-exported here).  :class:`SimulatedDAQ` reads the
simulated plant's converter counts.  No hardware implementation ships: the RTI-820 is
an ISA board of 1990 and cannot be tested here.
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod

from tuken.plant.blocks import (
    counts_to_volts,
    speed_from_volts,
    speed_reference_count,
    torque_from_volts,
    volts_from_speed,
    volts_from_torque,
    volts_to_counts,
)

__all__ = ["DAQ", "SimulatedDAQ", "counts_to_volts", "volts_to_counts", "speed_from_volts", "torque_from_volts",
           "volts_from_speed", "volts_from_torque", "speed_reference_count"]


class DAQ(ABC):
    """Three analog inputs and one analog output."""

    @abstractmethod
    def read_volts(self) -> tuple[float, float, float]:
        """(speed, torque, actuator position) channel voltages, V."""

    @abstractmethod
    def write_count(self, count: int) -> None:
        """Write the analog output (the speed reference).

        Parameters
        ----------
        count : int
            0..4095 counts.
        """

    def close(self) -> None:  # pragma: no cover - nothing to release in the simulation
        pass


class SimulatedDAQ(DAQ):
    """The converter of the simulated plant (:class:`tuken.plant.EngineDynoPlant`).

    ``plant.torque_override`` (fault injection) replaces the load-cell reading; a NaN
    there is returned as a NaN voltage (a failed channel read).

    Parameters
    ----------
    plant : tuken.plant.EngineDynoPlant
    lock : threading.Lock, optional
        Held while writing the output (an emulator thread shares the plant).
    """

    def __init__(self, plant, lock=None):
        self.plant = plant
        self.lock = lock

    def read_volts(self):
        """The three channels' voltages from the plant's converter counts.

        Returns
        -------
        (float, float, float)
            Speed, torque and actuator-position volts.
        """
        p = self.plant
        c = p.counts
        k = 10.0 / 4095.0
        vt = c[1] * k - 5.0
        ov = p.torque_override
        if ov is not None and ov != ov:
            vt = math.nan
        return c[0] * k - 5.0, vt, c[2] * k - 5.0

    def write_count(self, count: int) -> None:
        """Write the speed-reference output to the plant.

        Parameters
        ----------
        count : int
            0..4095 counts.
        """
        if self.lock is None:
            self.plant.write_speed_count(count)
        else:
            with self.lock:
                self.plant.write_speed_count(count)
