"""Helpers shared by the fault tests that watch a subprocess's files."""
from __future__ import annotations

import time


def poll(cond, timeout_s: float, what: str, interval_s: float = 0.05):
    """Call ``cond`` every ``interval_s`` s until it returns something true, and return that.

    Raises AssertionError naming ``what`` after ``timeout_s`` s (wall time).
    """
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        v = cond()
        if v:
            return v
        time.sleep(interval_s)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
