"""The simulated engine-dynamometer test cell of Chapter 3 (Fig 3.2).

* :mod:`tuken.plant.blocks` -- one block per element of Fig 3.2 (actuator, governor,
  firing delay, combustion, inertia + dynamometer controller, prefilter) and the
  converter calibrations of the listings.
* :mod:`tuken.plant.engine` -- :class:`PlantParameters`, :class:`EngineDynoPlant`.
* :mod:`tuken.plant.calibrate` -- :data:`~tuken.plant.calibrate.TARGETS`, the free
  parameters and the fast step records of the calibration (the fit that identifies the
  cell is :func:`tuken.ident.calibration.calibrate`).

``SimulatedTestCell`` (the test-cell interface on this plant) lives in
:mod:`tuken.hardware`, the layer above.
"""
from .blocks import firing_delay_s, speed_reference_count
from .engine import DT, EngineDynoPlant, OpenLoopRun, PlantParameters, load_calibrated

__all__ = ["DT", "EngineDynoPlant", "OpenLoopRun", "PlantParameters", "load_calibrated", "firing_delay_s",
           "speed_reference_count"]

