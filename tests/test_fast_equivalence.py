"""Issue 26 item 3 on a small set: the fast path gives the reference path's tests.

Every strategy on both simulated cells over a shortened cycle, one seed each (the full
50-seed comparison: ``python benchmarks/compare_paths.py``): the same verdict and model
selections, regression items within 1e-9 relative, the same stop reason and a stop time
within one control period.  The kernels mirror the Python blocks operation by operation, so
in practice the two runs are equal to the bit; the rules allow last-bit differences.
"""
from __future__ import annotations

import numpy as np
import pytest

from tuken.cycle import denormalize
from tuken.plant._jit import AVAILABLE
from tuken.run._equivalence import compare_paths, differences

pytestmark = [pytest.mark.skipif(not AVAILABLE, reason="numba is pinned in requirements.txt"), pytest.mark.slow]

CYCLE = denormalize().segment(0.0, 150.0)


@pytest.mark.parametrize("strategy,cell", [("one-shot", "physical"), ("one-shot", "identified"),
                                           ("fixed", "physical"), ("fixed", "identified"),
                                           ("gain-scheduling", "physical"), ("adaptive", "identified")])
def test_fast_and_reference_paths_give_the_same_test(strategy, cell):
    fast, ref, diff = compare_paths(strategy, seed=1, cycle=CYCLE, cell_options={"model": cell})
    assert diff == [], "\n".join(diff)
    assert fast.cell_info == ref.cell_info
    np.testing.assert_allclose(fast.torque_ftlb, ref.torque_ftlb, rtol=1e-9, atol=1e-9)


def test_the_comparison_sees_a_difference():
    fast, ref, _ = compare_paths("fixed", seed=2, cycle=denormalize().segment(0.0, 30.0))
    assert differences(fast, ref) == []
    import dataclasses
    other = dataclasses.replace(ref, abort_reason="unstable: x", completed=False, stopped_at_s=3.0)
    assert any("completed" in d for d in differences(fast, other))
