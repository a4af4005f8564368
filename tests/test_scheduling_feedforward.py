"""The gain-scheduled feedforward: a static map of the interpolated band gains plus
unit-gain dynamics (finding C10, tuken.strategies.scheduling).

The bands here are synthetic second-order-plus-delay models (no cell, no step tests):
``identify_cell`` is replaced by a function that returns a known throttle model and a
speed model whose gain grows with the band, as Table 6.11's does.
"""
from __future__ import annotations

import numpy as np
import pytest

from tuken.ident.candidates import Candidate
from tuken.strategies import GainScheduling, RSTLaw
from tuken.strategies import scheduling as sched


def _candidate(gain, a1, a2, delay):
    return Candidate(model=2, num=np.array([gain * a2]), den=np.array([1.0, a1, a2]),
                     delay_s=delay, sse=1.0)


def _prepared(monkeypatch, bands, speed_gains):
    """GainScheduling prepared on synthetic band models (throttle gain 1.33 ft-lb/count)."""
    models = iter([(_candidate(1.33, 3.4, 3.3, 0.42), _candidate(k, 4.6, 7.5, 0.42))
                   for k in speed_gains])

    def fake_identify(cell, **kw):
        gp, gd = next(models)
        return gp, gd, None

    monkeypatch.setattr(sched, "identify_cell", fake_identify)
    gs = GainScheduling(bands=bands)
    gs.prepare(cell=None)
    return gs


def test_one_band_is_the_one_shot_law(monkeypatch):
    gs = _prepared(monkeypatch, ((1200.0, 1400.0),), [0.85])
    d = gs.designs[0]
    gs.begin(45.0, 1200.0)
    ref = RSTLaw(d.R, d.S, d.T, d.b, d.a, d.kdel, d.ff_num, d.ff_den, offset=45.0)
    rng = np.random.default_rng(4)
    de = np.cumsum(rng.normal(0.0, 30.0, 300))
    for k in range(300):
        r, y = 100.0 * rng.random(), 100.0 * rng.random()
        a = gs.law.step(r, y, gs._map(float(de[k])))
        b = ref.step(r, y, float(de[k]))
        assert a == pytest.approx(b, rel=1e-9, abs=1e-7)
    assert gs.ff_gains[0] == pytest.approx(d.ff_num.sum() / d.ff_den.sum(), rel=1e-12)


def test_map_is_the_integral_of_the_interpolated_gain(monkeypatch):
    bands = ((1200.0, 1400.0), (1400.0, 1600.0), (1600.0, 1800.0))
    gs = _prepared(monkeypatch, bands, [0.85, 1.0, 1.2])
    g = gs.ff_gains
    assert np.all(np.diff(g) < 0) or np.all(np.diff(g) > 0)   # monotone with the speed gain
    gs.begin(45.0, 1200.0)
    assert gs.feedforward_map(0.0) == pytest.approx(0.0, abs=1e-12)
    # below the first centre (1300 rpm) the gain is constant: U = g0 * de
    assert gs.feedforward_map(100.0) == pytest.approx(100.0 * g[0], rel=1e-9)
    # from 1300 to 1500 rpm the gain rises linearly from g0 to g1
    u = gs.feedforward_map(300.0) - gs.feedforward_map(100.0)
    assert u == pytest.approx(200.0 * (g[0] + g[1]) / 2, rel=1e-6)
    # the slope of the map is the interpolated gain, and _map matches feedforward_map
    for de in (37.0, 251.5, 433.0, 620.0):
        slope = (gs.feedforward_map(de + 0.5) - gs.feedforward_map(de - 0.5))
        assert slope == pytest.approx(float(gs.ff_gain_at(1200.0 + de)), rel=1e-3)
        assert gs._map(de) == pytest.approx(float(gs.feedforward_map(de)), rel=1e-12)


def test_feedforward_returns_to_zero_after_an_excursion(monkeypatch):
    """Up to 2100 rpm and back: the map leaves no residue; the velocity form did."""
    bands = ((1200.0, 1400.0), (1600.0, 1800.0), (2000.0, 2200.0))
    gs = _prepared(monkeypatch, bands, [0.85, 1.05, 1.3])
    gs.begin(0.0, 1200.0)
    R0, S0, T0, b0, a0, fn0, fd0 = gs._sets[0]
    old = RSTLaw(R0, S0, T0, b0, a0, gs.designs[0].kdel, fn0, fd0, incremental=True)
    up = np.linspace(0.0, 900.0, 60)
    profile = np.concatenate([up, np.full(30, 900.0), np.linspace(900.0, 0.0, 8), np.zeros(150)])
    for k, de in enumerate(profile):
        # the coefficients follow the reference speed with a lag, as the measured speed does
        speed = 1200.0 + profile[max(0, k - 3)]
        R, S, T, b, a, fn, fd = gs._params_at(speed)
        gs.law.set_coefficients(R, S, T, b, a, gs._delay_at(speed), fn, fd)
        gs.law.step(0.0, 0.0, gs._map(float(de)))
        i = int(np.argmin(np.abs(gs.centres - speed)))
        old.set_coefficients(*gs._sets[i][:5], gs._delay_at(speed), *gs._sets[i][5:])
        old.step(0.0, 0.0, float(de))
    assert abs(gs.law.h_ff[0]) < 1e-6
    assert abs(old.h_ff[0]) > 20.0      # the path-dependent residue of the velocity form


def test_unstable_band_compensator_contributes_nothing():
    assert sched.dc_gain([0.0], [1.0]) == 0.0
    with pytest.raises(ValueError):
        sched.dc_gain([1.0], [1.0, -1.0])
