"""Shared helpers for the tuken.ident tests (random stable models of the six structures)."""
import numpy as np

from tuken.ident import MODEL_STRUCTURES


def random_model(model, rng):
    """Random stable model of structure ``model`` with well-separated poles and zeros.

    Poles: a complex pair (zeta 0.45-0.95, wn 1.2-3.5 rad/s) and/or real poles in
    [-0.8, -6]; zeros in [-0.6, -6] at least 0.4 rad/s from every pole; gain so that a
    100-unit step moves the output by 40-150 units.
    """
    n, m = MODEL_STRUCTURES[model]
    while True:
        poles = []
        if n == 1:
            poles = [-rng.uniform(0.8, 4.0)]
        else:
            z, w = rng.uniform(0.45, 0.95), rng.uniform(1.2, 3.5)
            poles = [complex(-z * w, w * np.sqrt(1 - z * z)), complex(-z * w, -w * np.sqrt(1 - z * z))]
            if n == 3:
                poles.append(-rng.uniform(0.8, 6.0))
        zeros = [-rng.uniform(0.6, 6.0) for _ in range(m)]
        if m == 2 and rng.uniform() < 0.5:
            zw, zz = rng.uniform(1.5, 4.0), rng.uniform(0.5, 0.9)
            zeros = [complex(-zz * zw, zw * np.sqrt(1 - zz * zz)), complex(-zz * zw, -zw * np.sqrt(1 - zz * zz))]
        if all(abs(zr - p) > 0.4 for zr in zeros for p in poles):
            break
    den = np.real(np.poly(poles))
    numz = np.real(np.poly(zeros)) if zeros else np.array([1.0])
    gain = rng.uniform(0.4, 1.5)
    num = numz * gain * den[-1] / numz[-1]
    return num, den
