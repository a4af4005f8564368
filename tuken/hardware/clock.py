"""Cell clocks: simulated time that advances by stepping the plant, or the wall clock."""
from __future__ import annotations

import time

__all__ = ["SimulatedClock", "RealTimeClock"]


class SimulatedClock:
    """Cell clock of a simulated plant: time advances only by stepping the plant.

    Parameters
    ----------
    plant : object with ``t`` and ``step()``
        The simulated plant (:class:`tuken.plant.EngineDynoPlant`).
    lock : threading.Lock, optional
        Held around each plant step (an emulator thread shares the plant).
    speedup : float or None
        None: as fast as possible; ``k``: paced so that simulated time runs ``k`` times faster
        than the wall clock (``speedup=1`` is real time), like TCLab's
        ``setup(connected=False, speedup=...)``.

    Raises
    ------
    ValueError
        For a speed-up that is not positive.
    """

    def __init__(self, plant, lock=None, speedup: float | None = None):
        if speedup is not None and not speedup > 0:
            raise ValueError(f"speedup must be positive or None, got {speedup!r}")
        self.plant = plant
        self.lock = lock
        self.speedup = speedup
        self._wall0 = time.monotonic()
        self._t0 = plant.t

    def now(self) -> float:
        """Returns
        -------
        float
            The plant's time (s).
        """
        return self.plant.t

    def advance_to(self, t: float) -> None:
        """Step the plant until its time reaches ``t`` (paced by ``speedup``).

        Parameters
        ----------
        t : float
            Cell time (s).
        """
        p = self.plant
        lock = self.lock
        step = p.step
        target = t - 1e-9
        if lock is None:
            while p.t < target:
                step()
        else:
            while p.t < target:
                with lock:
                    step()
        if self.speedup:
            wall = self._wall0 + (p.t - self._t0) / self.speedup
            delay = wall - time.monotonic()
            if delay > 0:
                time.sleep(delay)


class RealTimeClock:
    """Wall-clock cell clock for hardware (seconds since construction)."""

    def __init__(self):
        self._t0 = time.monotonic()

    def now(self) -> float:
        """Returns
        -------
        float
            Wall seconds since construction.
        """
        return time.monotonic() - self._t0

    def advance_to(self, t: float) -> None:
        """Sleep until the clock reads ``t``.

        Parameters
        ----------
        t : float
            Clock time (s).
        """
        d = t - self.now()
        if d > 0:
            time.sleep(d)
