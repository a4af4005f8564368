"""The compiled plant stepping (tuken.plant._kernels) gives the Python blocks' periods, bit for bit.

The Python blocks are the reference; the kernels mirror them one to one.  These tests drive
both cells (physical and identified, both prefilters, with and without noise) through the
same commands -- relative moves, slews, stops, speed references, uneven advances -- once with
``plant.step`` and once with :func:`tuken.plant._kernels.advance_until`, and require every
state and output to be equal: a change of a block that the kernel does not follow fails here.
"""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from tuken.hardware.simulated import SimulatedTestCell
from tuken.plant import _jit, _kernels
from tuken.plant.engine import EngineDynoPlant
from tuken.plant.identified import IdentifiedPlant

pytestmark = pytest.mark.skipif(not _jit.AVAILABLE, reason="numba is pinned in requirements.txt")


def _drive(plant, fast: bool, n: int = 1500):
    rng = np.random.default_rng(5)
    rows = []
    for k in range(n):
        if k % 7 == 0:
            plant.command_steps(int(rng.integers(-80, 80)))
        if k % 53 == 0:
            plant.set_speed_reference(float(rng.uniform(900.0, 2300.0)))
        if k == 600:
            plant.slew(1)
        if k == 640:
            plant.stop_actuator()
        if k == 900:
            plant.slew(-1)
        if k == 1000:
            plant.stop_actuator()
        target = plant.t + 0.02 * (1 + k % 5) - 1e-9
        if fast:
            _kernels.advance_until(plant, target)
        else:
            while plant.t < target:
                plant.step()
        a, d = plant.actuator, plant.dyno
        rows.append((plant.t, *plant.counts, d.w, d.I, d.tl, d.wr, plant.tq_meas, plant.te, plant.q, a.steps,
                     a.target, a.slewing, a.limit_hit, plant._noise_i, plant.prefilter.n, plant._cn))
    return np.array(rows, dtype=float)


CASES = [(EngineDynoPlant, {}), (EngineDynoPlant, {"prefilter_rad_s": 6.5}),
         (EngineDynoPlant, {"noise": False, "turbocharged": False}),
         (IdentifiedPlant, {}), (IdentifiedPlant, {"prefilter_rad_s": 6.5})]


@pytest.mark.parametrize("cls,kw", CASES, ids=lambda v: getattr(v, "__name__", str(v)))
def test_kernel_periods_equal_the_python_blocks(cls, kw):
    runs = []
    for fast in (False, True):
        p = cls(seed=3, **kw)
        if cls is EngineDynoPlant:
            p.trim(1300.0, 60.0)
        runs.append(_drive(p, fast))
    ref, got = runs
    assert ref.shape == got.shape
    np.testing.assert_array_equal(got, ref)        # same bits: same operations in the same order
    assert ref[:, 12].max() > 0                    # the run did move the rack (the test can fail)


def test_torque_override_and_a_patched_step_take_the_reference_path():
    p = EngineDynoPlant(seed=0)
    p.trim(1200.0, 0.0)
    p.torque_override = float("nan")
    _kernels.advance_until(p, 0.5)
    assert p.t >= 0.5 - 1e-9
    calls = []
    q = EngineDynoPlant(seed=0)
    orig = q.step
    q.step = lambda: (calls.append(1), orig())
    _kernels.advance_until(q, 0.1)
    assert len(calls) == 5


def test_the_fuel_shutoff_is_followed():
    from tuken.hardware.shutoff import SimulatedFuelShutoff
    runs = []
    for fast in (False, True):
        p = EngineDynoPlant(seed=4)
        p.trim(1500.0, 120.0)
        SimulatedFuelShutoff(p).cut()                 # replaces full_load_fuel on the instance
        target = 2.0
        if fast:
            _kernels.advance_until(p, target)
        else:
            while p.t < target:
                p.step()
        runs.append((p.t, p.q, p.dyno.tl, p.counts))
    assert runs[0] == runs[1] and runs[0][1] == 0.0


def test_cells_use_the_compiled_clock_unless_told_not_to():
    assert type(SimulatedTestCell(seed=0).clock).__name__ == "FastClock"
    assert type(SimulatedTestCell(seed=0, model="identified").clock).__name__ == "FastClock"
    assert type(SimulatedTestCell(seed=0, fast=False).clock).__name__ == "SimulatedClock"


def test_without_numba_the_reference_path_runs_with_one_warning():
    code = ("import sys, warnings; sys.modules['numba'] = None\n"
            "warnings.simplefilter('always')\n"
            "with warnings.catch_warnings(record=True) as w:\n"
            "    from tuken.hardware.simulated import SimulatedTestCell\n"
            "    cells = [SimulatedTestCell(seed=s) for s in range(3)]\n"
            "print(type(cells[0].clock).__name__, sum('compiled simulation core' in str(x.message) for x in w))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env=dict(os.environ)).stdout.split()
    assert out == ["SimulatedClock", "1"]
