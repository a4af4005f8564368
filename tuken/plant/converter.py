"""The RTI-820 converter and the listings' calibrations, Eq 3.5's firing delay, the state-space ZOH.

:mod:`tuken.plant.blocks` re-exports everything here.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

# --------------------------------------------------------------------------------------
# RTI-820 converter and the listings' calibrations (ONESHOT, ENGINE, IDENT, START)
# --------------------------------------------------------------------------------------
ADC_COUNTS = 4095
SPEED_GAIN_RPM_PER_V = 491.4704
SPEED_OFFSET_RPM = 8.6656
TORQUE_GAIN_FTLB_PER_V = 48.43213
TORQUE_OFFSET_FTLB = 0.404608


def counts_to_volts(count: float) -> float:
    """12-bit converter count to volts, ``10*count/4095 - 5`` (listing).

    Parameters
    ----------
    count : float
        0..4095.

    Returns
    -------
    float
        Volts (-5..5).
    """
    return 10.0 * count / ADC_COUNTS - 5.0


def volts_to_counts(volts: float) -> int:
    """Volts to the nearest 12-bit count, saturating at 0 and 4095.

    NaN volts give count 0 (an open channel reads the bottom of the range), so that a
    broken sensor shows up as an implausible reading rather than an exception.

    Parameters
    ----------
    volts : float
        -5..5 V.

    Returns
    -------
    int
    """
    if volts != volts:
        return 0
    c = int(round((volts + 5.0) * (ADC_COUNTS / 10.0)))
    return 0 if c < 0 else (ADC_COUNTS if c > ADC_COUNTS else c)


def speed_from_volts(v: float) -> float:
    """Speed channel calibration of ``PROGRAM ENGINE``: ``491.4704*V + 8.6656`` rpm.

    ONESHOT adds a further ``+5.0`` rpm (a finding of the engineering notes); the simulated
    tachometer follows ENGINE.

    Parameters
    ----------
    v : float
        Tachometer volts.

    Returns
    -------
    float
        rpm.
    """
    return SPEED_GAIN_RPM_PER_V * v + SPEED_OFFSET_RPM


def volts_from_speed(rpm: float) -> float:
    """Inverse of :func:`speed_from_volts` (the simulated tachometer output).

    Parameters
    ----------
    rpm : float

    Returns
    -------
    float
        Volts.
    """
    return (rpm - SPEED_OFFSET_RPM) / SPEED_GAIN_RPM_PER_V


def torque_from_volts(v: float) -> float:
    """Load-cell calibration of the listings: ``48.43213*V + 0.404608`` ft-lb.

    Parameters
    ----------
    v : float
        Load-cell volts.

    Returns
    -------
    float
        ft-lb.
    """
    return TORQUE_GAIN_FTLB_PER_V * v + TORQUE_OFFSET_FTLB


def volts_from_torque(ftlb: float) -> float:
    """Inverse of :func:`torque_from_volts`.

    Parameters
    ----------
    ftlb : float

    Returns
    -------
    float
        Volts.
    """
    return (ftlb - TORQUE_OFFSET_FTLB) / TORQUE_GAIN_FTLB_PER_V


def speed_reference_count(rpm: float) -> int:
    """Analog-output count for a speed reference: ``IOUT = 4095*(245*rpm/2175)/255``.

    Truncated toward zero like the Fortran ``IOUT=REFSP`` and saturated to 0..4095
    (1.808925 counts per rpm; IDENT writes ``1.808925*1300`` directly).

    Parameters
    ----------
    rpm : float

    Returns
    -------
    int

    Raises
    ------
    ValueError
        For a non-finite reference.
    """
    if not math.isfinite(rpm):
        raise ValueError(f"speed reference must be finite, got {rpm!r}")
    c = int(4095.0 * (245.0 * rpm / 2175.0) / 255.0)
    return 0 if c < 0 else (ADC_COUNTS if c > ADC_COUNTS else c)


def speed_from_reference_count(count: int) -> float:
    """The dynamometer controller's reading of the reference output.

    Parameters
    ----------
    count : int

    Returns
    -------
    float
        rpm.
    """
    return count * 255.0 * 2175.0 / (4095.0 * 245.0)


def firing_delay_s(rpm: float, strokes: int = 4, cylinders: int = 4) -> float:
    """Eq 3.5: effective firing delay ``T_f = 60h/(2e w) + 60/(4w)``.

    For the John Deere 4276T (h = 4, e = 4) this is ``45/w``: 0.0375 s at 1200 rpm,
    0.020 s at 2200 rpm -- it *falls* with speed and is ten times smaller than the
    identified delays of Tables 6.1-6.9 (see :class:`FiringDelay`).

    Parameters
    ----------
    rpm : float
        Engine speed ``w`` (at least 100 rpm is used).
    strokes, cylinders : int
        ``h`` and ``e`` of Eq 3.5.

    Returns
    -------
    float
        Seconds.
    """
    w = max(float(rpm), 100.0)
    return 60.0 * strokes / (2.0 * cylinders * w) + 60.0 / (4.0 * w)


def zoh(A, B, dt: float):
    """Exact zero-order-hold discretisation of ``x' = A x + B u`` (the package's one state-space ZOH).

    Parameters
    ----------
    A : array_like
        ``(n, n)``.
    B : array_like
        ``(n, m)`` (a vector is a column).
    dt : float
        Sampling period (s).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``(Ad, Bd)`` = ``(e^{A dt}, int_0^dt e^{As} ds B)``.
    """
    A = np.atleast_2d(np.asarray(A, float))
    B = np.asarray(B, float).reshape(A.shape[0], -1)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A * dt
    M[:n, n:] = B * dt
    E = expm(M)
    return E[:n, :n], E[:n, n:]
