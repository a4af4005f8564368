"""The fast path against the reference path: one seeded cycle run on both, the differences.

:func:`compare_paths` runs :func:`tuken.run.run_cycle` twice with the same strategy, seed
and cell -- once as it runs by default (the compiled kernels of :mod:`tuken.plant._kernels`
and :mod:`tuken.ident._kernels`), once inside :func:`tuken.plant._jit.reference_path` (the
Python blocks) -- and lists what differs under the rules of issue 26's item 3: the same
verdict and model selections (the strategy's description, every number in it within
``rtol``), every regression item of a completed run within ``rtol`` (relative), and for a run
that stops, the same reason and a stop time within one control period.
"""
from __future__ import annotations

import math
import re

from tuken.plant._jit import reference_path

__all__ = ["compare_paths", "differences"]

_NUM = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _close(a: float, b: float, rtol: float) -> bool:
    if math.isnan(a) and math.isnan(b) or a == b:
        return True
    return abs(a - b) <= rtol * max(abs(a), abs(b)) + 1e-12


def _walk(a, b, path: str, rtol: float, out: list) -> None:
    import numpy as np
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b), key=str):
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only on one path")
            else:
                _walk(a[k], b[k], f"{path}.{k}", rtol, out)
    elif isinstance(a, (list, tuple, np.ndarray)) and isinstance(b, (list, tuple, np.ndarray)):
        if len(a) != len(b):
            out.append(f"{path}: lengths {len(a)} and {len(b)}")
        else:
            for i, (x, y) in enumerate(zip(a, b)):
                _walk(x, y, f"{path}[{i}]", rtol, out)
    elif isinstance(a, (float, np.floating)) and isinstance(b, (float, int, np.floating, np.integer)) \
            and not isinstance(b, bool):
        if not _close(float(a), float(b), rtol):
            out.append(f"{path}: {a!r} and {b!r}")
    elif a != b:
        out.append(f"{path}: {a!r} and {b!r}")


def differences(fast, ref, rtol: float = 1e-9) -> list[str]:
    """What differs between two runs of the same test under item 3's rules.

    Parameters
    ----------
    fast, ref : tuken.run.CycleRun
    rtol : float
        Relative tolerance of the regression items and the strategy's numbers.

    Returns
    -------
    list of str
        One line per difference (empty: equivalent).
    """
    out = []
    if fast.verdict != ref.verdict:
        out.append(f"verdict: {fast.verdict} and {ref.verdict}")
    if fast.completed != ref.completed:
        out.append(f"completed: {fast.completed} and {ref.completed}")
    _walk(fast.strategy_info, ref.strategy_info, "strategy", rtol, out)
    if fast.completed and ref.completed:
        for rules in fast.validation:
            for a, b in zip(fast.validation[rules].items, ref.validation[rules].items):
                if not _close(a.value, b.value, rtol):
                    out.append(f"{rules} {a.name}: {a.value!r} and {b.value!r}")
    elif not fast.completed and not ref.completed:
        if _NUM.sub("#", fast.abort_reason) != _NUM.sub("#", ref.abort_reason):
            out.append(f"stop reason: {fast.abort_reason!r} and {ref.abort_reason!r}")
        period = ref.timings.get("period", math.nan)
        ta, tb = fast.stopped_at_s, ref.stopped_at_s
        if not (math.isnan(ta) and math.isnan(tb)) and not abs(ta - tb) <= (period if period == period else 0.0) + 1e-9:
            out.append(f"stop time: {ta!r} and {tb!r} (period {period!r})")
    return out


def compare_paths(strategy: str, seed: int = 0, *, cycle=None, cell_options: dict | None = None,
                  strategy_options: dict | None = None, rtol: float = 1e-9) -> tuple:
    """One seeded test on the fast and on the reference path.

    Parameters
    ----------
    strategy : str
        A strategy name (:func:`tuken.strategies.make_strategy`).
    seed : int
    cycle : ReferenceCycle, optional
        Default: the full cycle.
    cell_options, strategy_options : dict, optional
        As for :func:`tuken.run.run_cycle`.
    rtol : float
        As for :func:`differences`.

    Returns
    -------
    (CycleRun, CycleRun, list of str)
        The fast run, the reference run and their differences.
    """
    from tuken.run import run_cycle
    kw = dict(seed=seed, cycle=cycle, progress=False, cell_options=cell_options, strategy_options=strategy_options,
              signals=False)
    fast = run_cycle(strategy, **kw)
    with reference_path():
        ref = run_cycle(strategy, **kw)
    return fast, ref, differences(fast, ref, rtol)
