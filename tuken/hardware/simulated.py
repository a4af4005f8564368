"""The simulated test cell: :class:`TestCell` on :class:`tuken.plant.EngineDynoPlant`.

:class:`SimulatedTestCell` drives the plant directly (fast path); :func:`emulated_test_cell`
puts the real serial driver between the cell and the plant, through the actuator
emulator on a pseudo-terminal (hardware-in-the-loop without hardware).
"""
from __future__ import annotations

import threading

from tuken.plant.engine import EngineDynoPlant, PlantParameters

from ._fast import clock_for
from .actuator import SerialActuator, SimulatedActuator
from .cell import SimulatedClock, TestCell
from .daq import SimulatedDAQ
from .emulator import ActuatorEmulator, Faults
from .safety import SafetyLimits
from .shutoff import SimulatedFuelShutoff

__all__ = ["SimulatedTestCell", "emulated_test_cell", "default_cell"]


def default_cell(seed: int = 0, **options) -> SimulatedTestCell:
    """The default test cell of a run: the simulated cell with ``seed``.

    Parameters
    ----------
    seed : int
        Noise seed of the cell.
    **options
        Keyword arguments of :class:`SimulatedTestCell` (``prefilter``, ``model``, ...).

    Returns
    -------
    SimulatedTestCell
    """
    return SimulatedTestCell(seed=seed, **options)


class SimulatedTestCell(TestCell):
    """The simulated engine-dynamometer cell behind the :class:`TestCell` interface.

    Parameters
    ----------
    prefilter_rad_s : torque prefilter (1.45 default; 6.5 for Section 6.6).
    turbocharged : False removes the turbocharger (Section 6.6).
    seed : noise seed (deterministic given the seed).
    params : :class:`~tuken.plant.PlantParameters` (default: the shipped calibration) --
        a different engine is ``params=load_calibrated().replace(...)``.
    journal : path or :class:`~tuken.hardware.Journal` (None: no journal).
    speedup : None = as fast as possible; k = paced at k times real time.
    serial_small_command_loss : probability that a command with ``|n| <= 5`` is lost
        (the serial-line fault of Section 5.6; True means 0.5).
    prefilter : alias of ``prefilter_rad_s``.
    noise : False for noise-free measurements.
    fast : None/True steps the plant with the compiled mirror of its blocks
        (:mod:`tuken.plant._kernels`, same periods and bits) when numba loads; False forces
        the Python reference path.
    model : ``"physical"`` (default: the Chapter 3 plant, :class:`~tuken.plant.EngineDynoPlant`)
        or ``"identified"`` (the dissertation's identified models with the physical
        cell's static parts, :class:`~tuken.plant.identified.IdentifiedPlant`; prefilter
        1.45 or 6.5 rad/s).
    Other keywords go to :class:`TestCell` (``limits``, ``small_command_policy``,
    ``hang_timeout_s``, ``check_position``).

    The plant starts at rest (speed 0, rack closed, reference 0); :meth:`startup`
    brings it to idle.
    """

    def __init__(self, prefilter_rad_s: float = 1.45, turbocharged: bool = True, seed: int | None = 0,
                 params: PlantParameters | None = None, journal=None, speedup: float | None = None,
                 serial_small_command_loss: float = 0.0, prefilter: float | None = None, noise: bool = True,
                 limits: SafetyLimits | None = None, model: str = "physical", fast: bool | None = None, **kw):
        if prefilter is not None:
            prefilter_rad_s = prefilter
        loss = 0.5 if serial_small_command_loss is True else float(serial_small_command_loss)
        if not 0.0 <= loss <= 1.0:
            raise ValueError(f"serial_small_command_loss must lie in [0, 1], got {serial_small_command_loss!r}")
        if model not in ("physical", "identified"):
            raise ValueError(f"model must be 'physical' or 'identified', got {model!r}")
        self.model = model
        if model == "identified":
            from tuken.plant.identified import IdentifiedPlant
            plant_cls = IdentifiedPlant
        else:
            plant_cls = EngineDynoPlant
        self.plant = plant_cls(params, prefilter_rad_s=prefilter_rad_s, turbocharged=turbocharged,
                               seed=seed, noise=noise, lose_small=loss)
        lim = limits or SafetyLimits()
        clock = clock_for(self.plant, speedup=speedup, fast=fast)   # compiled stepping unless fast=False
        act = SimulatedActuator(self.plant, max_rate_hz=lim.max_command_rate_hz, rate_tolerance_s=lim.rate_tolerance_s)
        kw.setdefault("check_position", loss == 0.0)
        kw.setdefault("shutoff", SimulatedFuelShutoff(self.plant))
        super().__init__(SimulatedDAQ(self.plant), act, clock, journal=journal, limits=lim,
                         v_zero=self.plant.params.act_v_zero, **kw)
        self.seed = seed

    def describe(self) -> dict:
        """Returns
        -------
        dict
            :meth:`TestCell.describe` plus the model, prefilter, turbocharger, seed and the
            serial-loss probability (Section 5.6).
        """
        d = super().describe()
        d.update({"cell": "SimulatedTestCell", "model": self.model, "prefilter_rad_s": self.plant.prefilter_rad_s,
                  "turbocharged": self.plant.turbocharged, "seed": self.seed,
                  # Section 5.6: probability that the actuator loses a command of 5 counts or less
                  "serial_small_command_loss": self.plant.actuator.lose_small})
        return d


class _EmulatedCell(TestCell):
    def __init__(self, plant, emulator, actuator, clock, lock, **kw):
        kw.setdefault("shutoff", SimulatedFuelShutoff(plant, lock))
        super().__init__(SimulatedDAQ(plant, lock), actuator, clock, lock=lock, v_zero=plant.params.act_v_zero, **kw)
        self.plant = plant
        self.emulator = emulator

    def close(self) -> None:
        try:
            super().close()
        finally:
            self.emulator.close()

    def describe(self) -> dict:
        d = super().describe()
        d.update({"cell": "emulated", "port": self.emulator.port})
        return d


def emulated_test_cell(faults: Faults | None = None, prefilter_rad_s: float = 1.45, turbocharged: bool = True,
                       seed: int | None = 0, params: PlantParameters | None = None, timeout: float = 0.5,
                       journal=None, speedup: float | None = None, **kw) -> TestCell:
    """A :class:`TestCell` whose actuator is the real :class:`SerialActuator` over a pty.

    The emulator (:class:`~tuken.hardware.emulator.ActuatorEmulator`) serves the plant's
    actuator on a pseudo-terminal.  Closing the cell closes the port and the emulator.

    Parameters
    ----------
    faults : Faults, optional
        Serial faults to inject.
    prefilter_rad_s, turbocharged, seed, params, journal, speedup
        As for :class:`SimulatedTestCell`.
    timeout : float
        Echo timeout of the serial driver (s).
    **kw
        Keywords of :class:`TestCell`.

    Returns
    -------
    TestCell
    """
    lock = threading.RLock()
    plant = EngineDynoPlant(params, prefilter_rad_s=prefilter_rad_s, turbocharged=turbocharged, seed=seed)
    emu = ActuatorEmulator(plant, faults=faults, lock=lock, seed=0 if seed is None else seed)
    return serial_cell(plant, emu, lock, timeout=timeout, journal=journal, speedup=speedup, **kw)


def serial_cell(plant, emulator, lock, timeout: float = 0.5, journal=None, speedup: float | None = None,
                **kw) -> TestCell:
    """The cell over an emulator: the serial driver on its port, the plant's converter, a simulated clock.

    Parameters
    ----------
    plant : tuken.plant.EngineDynoPlant
    emulator : object with ``port`` and ``close()``
        Closed with the cell (or here, if the port cannot be opened).
    lock : threading.RLock
        Shared by the cell, the converter and the emulator.
    timeout, journal, speedup, **kw
        As for :func:`emulated_test_cell`.

    Returns
    -------
    TestCell
    """
    clock = SimulatedClock(plant, lock=lock, speedup=speedup)
    lim = kw.get("limits") or SafetyLimits()
    try:
        act = SerialActuator(emulator.port, timeout=timeout, clock=clock.now, max_rate_hz=lim.max_command_rate_hz,
                             rate_tolerance_s=lim.rate_tolerance_s)
    except Exception:
        emulator.close()
        raise
    return _EmulatedCell(plant, emulator, act, clock, lock, journal=journal, **kw)
