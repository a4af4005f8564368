"""The simulated cell's clock on the compiled plant stepping (:mod:`tuken.plant._kernels`).

:class:`FastClock` is :class:`~tuken.hardware.clock.SimulatedClock` with its stepping loop
``while plant.t < target: plant.step()`` done by :func:`tuken.plant._kernels.advance_until`,
the compiled mirror of that loop.  :func:`clock_for` picks it for the two simulated cells'
plants when the compiled path is available and wanted, else the reference clock.
"""
from __future__ import annotations

import time

from tuken.plant import _jit, _kernels

from .clock import SimulatedClock

__all__ = ["FastClock", "clock_for"]


class FastClock(SimulatedClock):
    """:class:`SimulatedClock` whose plant periods run compiled (same periods, same bits)."""

    compiled = True

    def advance_to(self, t: float) -> None:
        """Step the plant until its time reaches ``t`` (paced by ``speedup``).

        Parameters
        ----------
        t : float
            Cell time (s).
        """
        p = self.plant
        if self.lock is None:
            _kernels.advance_until(p, t - 1e-9)
        else:
            with self.lock:
                _kernels.advance_until(p, t - 1e-9)
        if self.speedup:
            wall = self._wall0 + (p.t - self._t0) / self.speedup
            delay = wall - time.monotonic()
            if delay > 0:
                time.sleep(delay)


def clock_for(plant, lock=None, speedup: float | None = None, fast: bool | None = None) -> SimulatedClock:
    """The clock of a simulated cell: compiled stepping when available and ``fast`` is not False.

    Parameters
    ----------
    plant : EngineDynoPlant or IdentifiedPlant
    lock : threading.Lock, optional
    speedup : float or None
        As for :class:`SimulatedClock`.
    fast : bool or None
        False forces the reference path (Python ``plant.step``).

    Returns
    -------
    SimulatedClock
    """
    if _jit.enabled(fast) and _kernels.supported(plant):
        return FastClock(plant, lock=lock, speedup=speedup)
    return SimulatedClock(plant, lock=lock, speedup=speedup)
