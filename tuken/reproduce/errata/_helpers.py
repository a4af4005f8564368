"""Small helpers shared by the evidence modules of the errata."""
from __future__ import annotations

import itertools
import math

import numpy as np

from ... import reference as ref


def _a(tau: float, h: float = 0.2) -> float:
    return math.exp(-h / tau)


def _add(*polys):
    n = max(len(p) for p in polys)
    return sum(np.pad(np.asarray(p, float), (n - len(p), 0)) for p in polys)


def _hu(v) -> float:
    return ref.half_unit(v)


def _match_roots(computed, printed):
    best = min(itertools.permutations(range(len(computed))),
               key=lambda perm: sum(abs(computed[p] - printed[i]) for i, p in enumerate(perm)))
    return [(printed[i], computed[p]) for i, p in enumerate(best)]


_CASE = {1: (1, 1), 2: (2, 1), 3: (2, 2), 4: (3, 1), 5: (3, 2), 6: (3, 3)}


def _case_polys(d):
    n, m = _CASE[d["case"]]
    return [d[f"b_{i}"] for i in range(1, m + 1)], [1] + [d[f"a_{i}"] for i in range(1, n + 1)]
