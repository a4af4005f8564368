"""Evidence of the errata of Appendix A (regression equations): one function per erratum, registered with
:func:`~tuken.reproduce.errata.catalogue.evidence_for`."""
from __future__ import annotations

import numpy as np

from ... import reference as ref
from .catalogue import Evidence, evidence_for

__all__ = ['evidence_eq_a15_sign', 'evidence_eq_a21']


@evidence_for("EA.1")
def evidence_eq_a15_sign() -> Evidence:
    """Eqs A.15-A.24: the third-derivative moment T0 - 3T1 + 3T2 + T3 vs Table 4.1 (- T3).

    Checked on a smooth signal y(t) = t^3 e^(-t/2), whose third derivative is known in
    closed form, with FOH Poisson moments (tuken.ident.pmf_moments, h = 1 ms, lam = 1).
    The correct form is exact up to the sampling of y''' (which jumps to 6 at t = 0): 0.2 %."""
    from ...ident import derivative_moment, pmf_moments
    h = 0.001
    t = np.arange(0.0, 8.0, h)
    y = t ** 3 * np.exp(-t / 2)
    # third derivative of t^3 e^(-t/2)
    y3 = np.exp(-t / 2) * (6 - 9 * t + 2.25 * t ** 2 - t ** 3 / 8)
    fm = pmf_moments(y, h, 1.0, 3, "foh")
    m3 = pmf_moments(y3, h, 1.0, 3, "foh")[3]
    tuken_form = derivative_moment(fm, 3, 3, 1.0)
    printed_form = fm[0] - 3 * fm[1] + 3 * fm[2] + fm[3]
    scale = float(np.max(np.abs(m3)))
    e_ok = float(np.max(np.abs(tuken_form - m3)) / scale)
    e_bad = float(np.max(np.abs(printed_form - m3)) / scale)
    vals = (("relative error, Table 4.1 form (- T3)", e_ok), ("relative error, printed A.15 form (+ T3)", e_bad))
    return Evidence("M_3[y'''] from the moments of y", vals,
                    "the printed sign is wrong; Table 4.1 and the listing (ynew = f0-3f1+3f2-f3) are right.",
                    bool(e_ok < 5e-3 and e_bad > 0.1))


@evidence_for("EA.3")
def evidence_eq_a21() -> Evidence:
    """Eq A.21 as printed (``+ b_3`` without ``u``): a constant torque with no input, on Table 6.1's case 6."""
    d = ref.load("6.1").row(case=6)
    a3, b3 = float(d["a_3"]), float(d["b_3"])
    vals = (("Table 6.1 case 6: a3, b3", (a3, b3)), ("printed Eq A.21, u = 0: steady T_L = b3/a3", b3 / a3),
            ("with b3 u, u = 0: steady T_L", 0.0), ("printed Eq A.24 term (moment of u)", "b3 M_k[u]"))
    return Evidence("Eq A.21 with the case-6 model of Table 6.1", vals,
                    "as printed a third-order model would hold a torque of b3/a3 with no input; the moment "
                    "equation A.22-A.24 that follows uses b3 M_k[u], i.e. b3 u.", bool(b3 / a3 > 1.0))
