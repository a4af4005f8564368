"""Compiled mirrors of the plant's blocks: many 50 Hz base periods in one call.

The Python blocks (:mod:`tuken.plant.blocks`, :mod:`tuken.plant.actuator`,
:class:`tuken.plant.engine.EngineDynoPlant`, :class:`tuken.plant.identified.IdentifiedPlant`)
are the reference.  Each block has one kernel here that does the same floating-point
operations in the same order (no ``fastmath``), so a period stepped here gives the bits a
period stepped there gives; ``tests/test_fast_plant.py`` holds that, block by block and over
whole runs of both cells.

:func:`advance_until` is the hook's entry point: it copies the plant's state into arrays,
runs base periods until the plant's time reaches a target, and writes the state back, so
that everything outside the stepping (the converter reads, the actuator commands, ``trim``,
the fault injection) keeps working on the Python objects; the delay lines are numpy arrays
that the Python block and the kernel share.  A period that needs a fresh block of noise
samples, a plant with a torque override, or a plant with a method replaced on the instance
(fault injection, e.g. the fuel shutoff's ``full_load_fuel``) is stepped by the Python
reference.

State layout: ``fs`` (floats) and ``ist`` (integers) below; the constants of the blocks are
collected once per plant (:func:`_constants`).
"""
from __future__ import annotations

import math

import numpy as np

from . import _jit
from ._jit import AVAILABLE, njit

__all__ = ["advance_until", "supported", "AVAILABLE"]

# ---------------------------------------------------------------- float state
T, Q, TE, TQ, CN, WSET, ASTEPS, ATARGET, GX, GV, CZ, DW, DI, DTL, DWR, PY, PN = range(17)
NOP, CNF, XP0, XP1, XD0, XD1, UP0, UP1 = range(17, 25)
NFS = 25
# ---------------------------------------------------------------- integer state
SLEW, LIMIT_HIT, STUCK, DEL_I, REF_I, NOISE_I, NQ, C0, C1, C2 = range(10)
NIS = 10
# ---------------------------------------------------------------- constants
(K_DT, K_ASPI, K_AMAXSTEP, K_ASLEWSTEP, K_AMIN, K_AMAX, K_AVZERO, K_ASPV,
 K_GM, K_GR0, K_GGEAR, K_GKL, K_GAREA, K_GKT, K_GF0, K_GKM, K_GXMAX, K_GGRID,
 K_DEXTRA, K_DSCALE, K_CKE, K_CEPS, K_CA, K_CNA, K_CNG, K_TF0, K_B, K_ABS, K_MOT, K_MAXT,
 K_PFA, K_PFGN, K_REFFRAC, K_SPNOISE, K_NOISE, K_REFON, K_REFN,
 K_PIDLE, K_LAT, K_PQ, K_NOPA, K_KE, K_FLOOR, K_IDENT, K_CINVQB, K_ADC) = range(46)
NK = 46

# converter and calibration constants (tuken.plant.converter)
_ADC = 4095
_SPEED_GAIN = 491.4704
_SPEED_OFFSET = 8.6656
_TORQUE_GAIN = 48.43213
_TORQUE_OFFSET = 0.404608


# ================================================================ converter
@njit
def _volts_to_counts(volts):
    """Mirror of :func:`tuken.plant.converter.volts_to_counts` (``round`` is half-to-even, as ``rint``)."""
    if volts != volts:
        return 0
    c = int(np.rint((volts + 5.0) * (_ADC / 10.0)))
    return 0 if c < 0 else (_ADC if c > _ADC else c)


@njit
def _firing_delay_s(rpm):
    """Mirror of :func:`tuken.plant.converter.firing_delay_s` (h = 4, e = 4)."""
    w = max(rpm, 100.0)
    return 60.0 * 4 / (2.0 * 4 * w) + 60.0 / (4.0 * w)


# ================================================================ blocks
@njit
def _actuator_update(fs, ist, c, qt, qk, qv):
    """Mirror of :meth:`tuken.plant.actuator.StepMotorActuator.update` at time ``fs[T]``."""
    t = fs[T]
    nq = ist[NQ]
    if nq:
        keep = 0
        for j in range(nq):
            if qt[j] <= t + 1e-12:
                kind = qk[j]
                if kind == 0:
                    ist[SLEW] = 0
                    fs[ATARGET] = fs[ATARGET] + qv[j]
                elif kind == 1:
                    ist[SLEW] = int(qv[j])
                else:
                    ist[SLEW] = 0
                    fs[ATARGET] = fs[ASTEPS]
            else:
                qt[keep] = qt[j]
                qk[keep] = qk[j]
                qv[keep] = qv[j]
                keep += 1
        ist[NQ] = keep
    if ist[STUCK]:
        fs[ATARGET] = fs[ASTEPS]
        return
    if ist[SLEW]:
        fs[ATARGET] = fs[ASTEPS] + ist[SLEW] * c[K_ASLEWSTEP]
    d = fs[ATARGET] - fs[ASTEPS]
    if d != 0.0:
        ms = c[K_AMAXSTEP]
        if d > ms:
            d = ms
        elif d < -ms:
            d = -ms
        s = fs[ASTEPS] + d
        if s >= c[K_AMAX]:
            s = c[K_AMAX]
            fs[ATARGET] = s
            ist[SLEW] = 0
            ist[LIMIT_HIT] = 1
        elif s <= c[K_AMIN]:
            s = c[K_AMIN]
            fs[ATARGET] = s
            ist[SLEW] = 0
            ist[LIMIT_HIT] = 1
        fs[ASTEPS] = s


@njit
def _governor_update(fs, c, table, rpm, x_a_in):
    """Mirror of :meth:`tuken.plant.blocks.Governor.update`; returns the valve position (m)."""
    i = int(rpm / c[K_GGRID] + 0.5)
    if i < 0:
        i = 0
    elif i >= table.shape[0]:
        i = table.shape[0] - 1
    a00, a01, a10, a11, b0, b1 = table[i, 0], table[i, 1], table[i, 2], table[i, 3], table[i, 4], table[i, 5]
    wg = c[K_GGEAR] * rpm * (2.0 * math.pi / 60.0)
    f = c[K_GM] * c[K_GR0] * wg * wg - c[K_GKL] * x_a_in - c[K_GAREA] * c[K_GKT] * wg + c[K_GF0]
    x, v = fs[GX], fs[GV]
    x, v = a00 * x + a01 * v + b0 * f, a10 * x + a11 * v + b1 * f
    if x < 0.0:
        x = 0.0
        v = 0.0 if v < 0.0 else v
    elif x > c[K_GXMAX]:
        x = c[K_GXMAX]
        v = 0.0 if v > 0.0 else v
    fs[GX], fs[GV] = x, v
    return x


@njit
def _full_load_fuel(fl_rpm, fl_q, rpm):
    """Mirror of :meth:`tuken.plant.engine.EngineDynoPlant.full_load_fuel`."""
    if rpm <= fl_rpm[0]:
        return fl_q[0]
    for i in range(1, fl_rpm.shape[0]):
        if rpm <= fl_rpm[i]:
            f = (rpm - fl_rpm[i - 1]) / (fl_rpm[i] - fl_rpm[i - 1])
            return fl_q[i - 1] + f * (fl_q[i] - fl_q[i - 1])
    return fl_q[fl_q.shape[0] - 1]


@njit
def _delay_update(ist, c, buf, q, rpm):
    """Mirror of :meth:`tuken.plant.blocks.FiringDelay.update`."""
    n = buf.shape[0]
    i = (ist[DEL_I] + 1) % n
    ist[DEL_I] = i
    buf[i] = q
    d = (c[K_DSCALE] * _firing_delay_s(rpm) + c[K_DEXTRA]) / c[K_DT]
    if d > n - 2:
        d = n - 2.0
    k = int(d)
    fr = d - k
    a = buf[(i - k) % n]
    b = buf[(i - k - 1) % n]
    return a + fr * (b - a)


@njit
def _combustion_update(fs, c, q):
    """Mirror of :meth:`tuken.plant.blocks.Combustion.update`."""
    z = fs[CZ]
    e = c[K_CEPS]
    if c[K_CINVQB] != 0.0:
        b = z * c[K_CINVQB]
        e = e * (1.0 if b > 1.0 else (b if b > 0.0 else 0.0))
    te = c[K_CKE] * ((1.0 - e) * q + e * z)
    fs[CZ] = c[K_CA] * z + (1.0 - c[K_CA]) * q
    return te


@njit
def _dyno_limits(c, rpm):
    """Mirror of :meth:`tuken.plant.blocks.InertiaDyno.limits`."""
    w = max(abs(rpm), 300.0)
    lo = -min(c[K_MAXT], 5252.0 * c[K_MOT] / w)
    hi = min(c[K_MAXT], 5252.0 * c[K_ABS] / w)
    return lo, hi


@njit
def _dyno_update(fs, c, a, b, te, wset):
    """Mirror of :meth:`tuken.plant.blocks.InertiaDyno.update`."""
    w, I, tl, wr = fs[DW], fs[DI], fs[DTL], fs[DWR]
    u0 = te - (c[K_TF0] if w > 1.0 else 0.0)
    nw = a[0, 0] * w + a[0, 1] * I + a[0, 2] * tl + a[0, 3] * wr + b[0, 0] * u0 + b[0, 1] * wset
    nI = a[1, 0] * w + a[1, 1] * I + a[1, 2] * tl + a[1, 3] * wr + b[1, 0] * u0 + b[1, 1] * wset
    ntl = a[2, 0] * w + a[2, 1] * I + a[2, 2] * tl + a[2, 3] * wr + b[2, 0] * u0 + b[2, 1] * wset
    nwr = a[3, 0] * w + a[3, 1] * I + a[3, 2] * tl + a[3, 3] * wr + b[3, 0] * u0 + b[3, 1] * wset
    lo, hi = _dyno_limits(c, nw)
    if ntl > hi:
        ntl, nI = hi, I
    elif ntl < lo:
        ntl, nI = lo, I
    if nw < 0.0:
        nw = 0.0
    fs[DW], fs[DI], fs[DTL], fs[DWR] = nw, nI, ntl, nwr


@njit
def _reference_delayed(fs, ist, c, rbuf):
    """Mirror of :meth:`tuken.plant.engine.EngineDynoPlant._reference_delayed`."""
    if c[K_REFON] == 0.0:
        return fs[WSET]
    nb = rbuf.shape[0]
    i = (ist[REF_I] + 1) % nb
    ist[REF_I] = i
    rbuf[i] = fs[WSET]
    rn = int(c[K_REFN])
    a = rbuf[(i - rn) % nb]
    return a + c[K_REFFRAC] * (rbuf[(i - rn - 1) % nb] - a)


@njit
def _normal(ist, noise):
    """Mirror of :meth:`EngineDynoPlant._normal` (the caller keeps enough samples in the buffer)."""
    v = noise[ist[NOISE_I]]
    ist[NOISE_I] += 1
    return v


@njit
def _update_outputs(fs, ist, c, noise):
    """Mirror of :meth:`tuken.plant.engine.EngineDynoPlant._update_outputs` (no torque override)."""
    torque_v = (fs[TQ] - _TORQUE_OFFSET) / _TORQUE_GAIN
    if c[K_NOISE] != 0.0 and c[K_SPNOISE] != 0.0:
        sp = fs[DW] + c[K_SPNOISE] * _normal(ist, noise)
    else:
        sp = fs[DW] + 0.0
    ist[C0] = _volts_to_counts((sp - _SPEED_OFFSET) / _SPEED_GAIN)
    ist[C1] = _volts_to_counts(torque_v)
    ist[C2] = _volts_to_counts(c[K_AVZERO] - fs[ASTEPS] / c[K_ASPV])


@njit
def _physical_step(fs, ist, c, gtab, ad, bd, fl_rpm, fl_q, dbuf, rbuf, noise, qt, qk, qv):
    """Mirror of :meth:`tuken.plant.engine.EngineDynoPlant.step`."""
    t = fs[T]
    _actuator_update(fs, ist, c, qt, qk, qv)
    w = fs[DW]
    x = _governor_update(fs, c, gtab, w, fs[ASTEPS] / c[K_ASPI])
    q = c[K_GKM] * (c[K_GXMAX] - x)
    qmax = _full_load_fuel(fl_rpm, fl_q, w)
    if q > qmax:
        q = qmax
    elif q < 0.0:
        q = 0.0
    if w < 50.0:
        q = 0.0
    fs[Q] = q
    qd = _delay_update(ist, c, dbuf, q, w)
    te = _combustion_update(fs, c, qd)
    if c[K_NOISE] != 0.0 and c[K_CNG] != 0.0:
        fs[CN] = c[K_CNA] * fs[CN] + c[K_CNG] * _normal(ist, noise)
        te += fs[CN]
    fs[TE] = te
    _dyno_update(fs, c, ad, bd, te, _reference_delayed(fs, ist, c, rbuf))
    white = _normal(ist, noise) if c[K_NOISE] != 0.0 else 0.0
    fs[PY] = c[K_PFA] * fs[PY] + (1.0 - c[K_PFA]) * fs[DTL]
    fs[PN] = c[K_PFA] * fs[PN] + c[K_PFGN] * white
    tq = fs[PY] + fs[PN]
    if c[K_NOISE] != 0.0 and c[K_ADC] != 0.0:
        tq += c[K_ADC] * _normal(ist, noise)        # white at the converter input
    fs[TQ] = tq
    fs[T] = t + c[K_DT]
    _update_outputs(fs, ist, c, noise)


# ---------------------------------------------------------------- identified cell
@njit
def _index(rpm):
    """Mirror of :meth:`IdentifiedPlant._index` (``round`` half-to-even)."""
    return int(np.rint((min(max(rpm, 600.0), 2600.0) - 600.0) / 10.0))


@njit
def _ident_limits(c, fl_rpm, fl_q, rpm):
    """Mirror of :meth:`IdentifiedPlant._limits`."""
    if rpm < 50.0:
        return 0.0, 0.0
    mot = -(c[K_TF0] + c[K_B] * rpm)
    fl = c[K_KE] * _full_load_fuel(fl_rpm, fl_q, rpm) - (c[K_TF0] + c[K_B] * rpm)
    return mot, fl


@njit
def _delayed(buf, samples):
    """Mirror of :meth:`IdentifiedPlant._delayed`."""
    k = int(samples)
    f = samples - k
    n = buf.shape[0]
    if k >= n - 1:
        return buf[n - 1]
    return buf[k] + f * (buf[k + 1] - buf[k])


@njit
def _identified_step(fs, ist, c, tp, td, p0t, vt, ad, bd, fl_rpm, fl_q, bp, bdl, rbuf, noise, qt, qk, qv):
    """Mirror of :meth:`tuken.plant.identified.IdentifiedPlant.step`."""
    t = fs[T]
    _actuator_update(fs, ist, c, qt, qk, qv)
    w = fs[DW]
    fs[NOP] += c[K_NOPA] * (w - fs[NOP])
    nop = fs[NOP]
    ip = _index(nop)
    # _inputs(act.steps, w, wset)
    kp = tp[ip, 7]
    floor = c[K_FLOOR]
    p0 = c[K_PIDLE] + p0t[_index(max(nop, floor))]
    lo, hi = _ident_limits(c, fl_rpm, fl_q, w)
    vn = vt[_index(max(nop, floor))]
    vs = vt[_index(max(fs[WSET], floor))]
    p = min(max(fs[ASTEPS], p0 + (lo - vn + vs) / kp), p0 + (hi - vn + vs) / kp)
    wp = kp * (p - p0) + vn
    wd = -vs
    for j in range(bp.shape[0] - 1, 0, -1):
        bp[j] = bp[j - 1]
        bdl[j] = bdl[j - 1]
    bp[0] = wp
    bdl[0] = wd
    y = 0.0
    # throttle path
    dly = max(tp[ip, 0] - c[K_LAT], 0.0)
    u = _delayed(bp, dly / c[K_DT])
    du = u - fs[UP0]
    fs[UP0] = u
    x0, x1 = fs[XP0] + tp[ip, 5] * du, fs[XP1] + tp[ip, 6] * du
    fs[XP0] = tp[ip, 1] * x0 + tp[ip, 2] * x1
    fs[XP1] = tp[ip, 3] * x0 + tp[ip, 4] * x1
    y += u + fs[XP0]
    # speed path
    u = _delayed(bdl, td[ip, 0] / c[K_DT])
    du = u - fs[UP1]
    fs[UP1] = u
    x0, x1 = fs[XD0] + td[ip, 5] * du, fs[XD1] + td[ip, 6] * du
    fs[XD0] = td[ip, 1] * x0 + td[ip, 2] * x1
    fs[XD1] = td[ip, 3] * x0 + td[ip, 4] * x1
    y += u + fs[XD0]
    lo, hi = _ident_limits(c, fl_rpm, fl_q, w)
    y = min(max(y, lo), hi)
    fs[Q] = 0.0
    te = y + (c[K_TF0] + c[K_B] * w) if w > 1.0 else y
    fs[TE] = te
    _dyno_update(fs, c, ad, bd, te, _reference_delayed(fs, ist, c, rbuf))
    n = 0.0
    if c[K_NOISE] != 0.0:
        fs[PN] = c[K_PFA] * fs[PN] + c[K_PFGN] * _normal(ist, noise)
        if c[K_CNG] != 0.0:
            fs[CN] = c[K_CNA] * fs[CN] + c[K_CNG] * _normal(ist, noise)
            fs[CNF] = c[K_PQ] * fs[CNF] + (1 - c[K_PQ]) * fs[CN]
        n = fs[PN] + fs[CNF]
        if c[K_ADC] != 0.0:
            n += c[K_ADC] * _normal(ist, noise)
    fs[TQ] = y + n
    fs[T] = t + c[K_DT]
    _update_outputs(fs, ist, c, noise)


@njit
def _run_physical(target, fs, ist, c, gtab, ad, bd, fl_rpm, fl_q, dbuf, rbuf, noise, qt, qk, qv):
    """Physical periods while ``fs[T] < target`` and four noise samples are left.

    Returns
    -------
    int
        1 when the target was reached, 0 when the noise buffer runs low first.
    """
    nn = noise.shape[0] if c[K_NOISE] != 0.0 else 1 << 62
    while fs[T] < target:
        if ist[NOISE_I] + 4 > nn:
            return 0
        _physical_step(fs, ist, c, gtab, ad, bd, fl_rpm, fl_q, dbuf, rbuf, noise, qt, qk, qv)
    return 1


@njit
def _run_identified(target, fs, ist, c, tp, td, p0t, vt, ad, bd, fl_rpm, fl_q, bp, bdl, rbuf, noise, qt, qk, qv):
    """Identified-cell periods while ``fs[T] < target`` and four noise samples are left (see :func:`_run_physical`)."""
    nn = noise.shape[0] if c[K_NOISE] != 0.0 else 1 << 62
    while fs[T] < target:
        if ist[NOISE_I] + 4 > nn:
            return 0
        _identified_step(fs, ist, c, tp, td, p0t, vt, ad, bd, fl_rpm, fl_q, bp, bdl, rbuf, noise, qt, qk, qv)
    return 1


# ================================================================ Python side: state in and out
def supported(plant) -> bool:
    """Whether the compiled stepping mirrors this plant (the two cells' classes exactly).

    Parameters
    ----------
    plant : object

    Returns
    -------
    bool
    """
    from .engine import EngineDynoPlant
    from .identified import IdentifiedPlant
    if not (AVAILABLE and type(plant) in (EngineDynoPlant, IdentifiedPlant)):
        return False
    return True


def _constants(plant) -> tuple:
    from .identified import IdentifiedPlant
    p = plant.params
    act, g, dl, cb, dy, pf = plant.actuator, plant.governor, plant.delay, plant.combustion, plant.dyno, plant.prefilter
    ident = isinstance(plant, IdentifiedPlant)
    c = np.zeros(NK)
    c[K_DT] = plant.dt
    c[K_ASPI] = p.act_steps_per_in
    c[K_AMAXSTEP], c[K_ASLEWSTEP], c[K_AMIN], c[K_AMAX] = act.max_step, act.slew_step, act.min_steps, act.max_steps
    c[K_AVZERO], c[K_ASPV] = act.v_zero, act.steps_per_volt
    c[K_GM], c[K_GR0], c[K_GGEAR], c[K_GKL] = g.m, g.r0, g.gear, g.kl
    c[K_GAREA], c[K_GKT], c[K_GF0], c[K_GKM], c[K_GXMAX], c[K_GGRID] = g.area, g.kt, g.f0, g.km, g.x_max, g.grid_rpm
    c[K_DEXTRA], c[K_DSCALE] = dl.extra_s, dl.scale
    c[K_CKE], c[K_CEPS], c[K_CA], c[K_CINVQB] = cb.ke, cb.eps, cb.a, cb.inv_qb
    c[K_ADC] = p.adc_noise_ftlb
    c[K_CNA], c[K_CNG] = plant._cn_a, plant._cn_g
    c[K_TF0], c[K_B], c[K_ABS], c[K_MOT], c[K_MAXT] = dy.tf0, dy.B, dy.absorb_hp, dy.motor_hp, dy.max_torque
    c[K_PFA], c[K_PFGN] = pf.a, pf.gn
    c[K_REFFRAC], c[K_REFON], c[K_REFN] = plant._ref_frac, float(plant._ref_on), plant._ref_n
    c[K_SPNOISE], c[K_NOISE] = p.speed_noise_rpm, float(plant.noise)
    c[K_KE] = p.ke_ftlb_mm3
    arrays = {"gtab": np.array(g.table, dtype=float), "ad": np.array(dy.Ad, dtype=float),
              "bd": np.array(dy.Bd, dtype=float), "fl_rpm": np.array(plant._fl_rpm, dtype=float),
              "fl_q": np.array(plant._fl_q, dtype=float)}
    if ident:
        from .identified import SREF_FLOOR_RPM
        c[K_IDENT] = 1.0
        c[K_PIDLE], c[K_LAT], c[K_PQ], c[K_NOPA], c[K_FLOOR] = (plant.p_idle, plant.latency, plant._pq,
                                                               plant._nop_a, SREF_FLOOR_RPM)
        c[K_ADC] = plant._adc
        arrays.update(tp=np.array(plant._tab["throttle"], dtype=float), td=np.array(plant._tab["speed"], dtype=float),
                      p0t=np.array(plant._tab["p0"], dtype=float), vt=np.array(plant._tab["V"], dtype=float))
    # the signature of everything copied, to notice a block replaced or retuned after the first call
    key = (id(act), id(g), id(dl), id(cb), id(dy), id(pf), pf.gn, plant._cn_g, plant.noise)
    return key, c, arrays, ident


class _State:
    """The arrays of one plant's compiled stepping (kept on the plant between calls)."""

    __slots__ = ("key", "c", "a", "ident", "fs", "ist", "noise_src", "noise", "qt", "qk", "qv")

    def __init__(self, plant):
        self.key, self.c, self.a, self.ident = _constants(plant)
        self.fs = np.zeros(NFS)
        self.ist = np.zeros(NIS, dtype=np.int64)
        self.noise_src = None
        self.noise = np.zeros(0)
        self._queue(16)

    def _queue(self, n):
        self.qt, self.qk, self.qv = np.empty(n), np.empty(n, dtype=np.int64), np.empty(n)


def _key(plant) -> tuple:
    return (plant.actuator, plant.governor, plant.delay, plant.combustion, plant.dyno, plant.prefilter,
            plant.prefilter.gn, plant._cn_g, plant.noise)


def _state(plant) -> _State:
    st = plant.__dict__.get("_fast_state")
    if st is None or st.key != _key(plant):
        st = _State(plant)
        st.key = _key(plant)
        plant.__dict__["_fast_state"] = st
    return st


def _shared(owner, name: str):
    """The block's buffer as a float array the Python block and the kernel both use in place
    (the Python code only indexes it; a ``reset`` or ``trim`` that puts a new list there is
    seen here and copied once)."""
    buf = getattr(owner, name)
    if type(buf) is not np.ndarray:
        buf = np.array(buf, dtype=float)
        setattr(owner, name, buf)
    return buf


_METHODS: dict = {}


def _methods(cls) -> frozenset:
    """Names of the plant class's methods (an instance attribute of one of them is a patch)."""
    m = _METHODS.get(cls)
    if m is None:
        m = _METHODS[cls] = frozenset(n for n in dir(cls) if callable(getattr(cls, n, None)) and not n.startswith("__"))
    return m


def advance_until(plant, target: float) -> None:
    """Step ``plant`` while ``plant.t < target``: the compiled mirror of ``while p.t < target: p.step()``.

    Parameters
    ----------
    plant : EngineDynoPlant or IdentifiedPlant
        (:func:`supported` must be true).
    target : float
        Plant time (s).
    """
    while True:
        if plant.t >= target:
            return
        if plant.torque_override is not None or not _methods(type(plant)).isdisjoint(plant.__dict__):
            # fault injection (a torque override, or a method replaced on the instance, as the
            # fuel shutoff replaces full_load_fuel): the reference path
            while plant.t < target:
                plant.step()
            return
        if _advance(plant, target):
            return
        # the noise buffer runs low: one period on the reference path (it draws the next block)
        plant.step()


def _advance(plant, target: float) -> int:
    st = _state(plant)
    fs, ist, a = st.fs, st.ist, st.a
    act, dy, pf = plant.actuator, plant.dyno, plant.prefilter
    ident = st.ident
    # ---- state in
    fs[:17] = (plant.t, plant.q, plant.te, plant.tq_meas, plant._cn, plant.wset, act.steps, act.target,
               0.0 if ident else plant.governor.x, 0.0 if ident else plant.governor.v,
               0.0 if ident else plant.combustion.z, dy.w, dy.I, dy.tl, dy.wr, 0.0 if ident else pf.y, pf.n)
    queue = act.queue
    nq = len(queue)
    if nq > st.qt.size:
        st._queue(2 * nq)
    qt, qk, qv = st.qt, st.qk, st.qv
    for j, item in enumerate(queue):
        qt[j], qk[j], qv[j] = item
    if plant._noise_buf is not st.noise_src:
        st.noise_src = plant._noise_buf
        st.noise = np.array(plant._noise_buf, dtype=float)
    ist[:7] = (act.slewing, act.limit_hit, act.stuck, 0 if ident else plant.delay.i, plant._ref_i, plant._noise_i, nq)
    rbuf = _shared(plant, "_ref_buf")
    if ident:
        fs[17:] = (plant._nop, plant._cnf, plant._xp[0], plant._xp[1], plant._xd[0], plant._xd[1], plant._up[0],
                   plant._up[1])
        bp, bdl = np.array(plant._bp, dtype=float), np.array(plant._bd, dtype=float)
        done = _jit.call(_run_identified, target, fs, ist, st.c, a["tp"], a["td"], a["p0t"], a["vt"], a["ad"],
                         a["bd"], a["fl_rpm"], a["fl_q"], bp, bdl, rbuf, st.noise, qt, qk, qv)
    else:
        done = _jit.call(_run_physical, target, fs, ist, st.c, a["gtab"], a["ad"], a["bd"], a["fl_rpm"], a["fl_q"],
                         _shared(plant.delay, "buf"), rbuf, st.noise, qt, qk, qv)
    # ---- state out
    (plant.t, plant.q, plant.te, plant.tq_meas, plant._cn, _, act.steps, act.target, gx, gv, cz,
     dy.w, dy.I, dy.tl, dy.wr, py, pf.n, *rest) = fs.tolist()
    slew, hit, _, di, plant._ref_i, plant._noise_i, nq2, c0, c1, c2 = ist.tolist()
    act.slewing, act.limit_hit = slew, bool(hit)
    if nq2 != nq:
        act.queue = [(float(qt[j]), int(qk[j]), int(qv[j])) for j in range(nq2)]
    plant.counts = (c0, c1, c2)
    if ident:
        plant._nop, plant._cnf = rest[0], rest[1]
        plant._xp[0], plant._xp[1], plant._xd[0], plant._xd[1], plant._up[0], plant._up[1] = rest[2:]
        plant._bp, plant._bd = bp.tolist(), bdl.tolist()
    else:
        plant.governor.x, plant.governor.v, plant.combustion.z, pf.y = gx, gv, cz, py
        plant.delay.i = di
    return done
