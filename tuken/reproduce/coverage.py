"""Items of the list that no other reproduction module scores: Table 4.1's identities, the plants
of Eqs 6.1 and 6.10 (inputs whose printed properties can be checked), and the symbolic desired
models of Eqs 6.2, 6.6 and 6.11 (checked through the designs that use them)."""
from __future__ import annotations

import numpy as np

from .. import reference
from ..comparison import Comparison, ComparisonTable
from .ch4_parameter_estimation import table_identities


def table_4_1() -> ComparisonTable:
    """Table 4.1: M_k[d^i f/dt^i] = sum_j C(i,j)(-lam)^j f^0_{k-i+j}, checked on a seeded random signal.

    The printed identities are exact; the computed value is the largest relative residual of the
    identity over 0 <= i <= k <= 4 (``tuken.reproduce.ch4_parameter_estimation.table_identities``, seed 0), so the item is
    reproduced when the residual is round-off.
    """
    res = table_identities(seed=0)
    rows = reference.load("4.1").as_dicts()
    out = []
    for r in rows:
        i = int(r["derivative_order"])
        worst = max(v for (ii, k), v in res.items() if ii == i)
        out.append(Comparison("Table 4.1", f"M_k of the derivative of order {i}: relative residual",
                              0.0, float(worst), 1e-8,
                              reason="identity checked on a seeded random signal (exact ZOH moments)"))
    return ComparisonTable("Table 4.1: the Poisson-moment identities, checked numerically", tuple(out))


def plants_6_1_6_10() -> ComparisonTable:
    """The printed properties of the plants of Eqs 6.1 and 6.10 (the zero of Eq 6.1 at -0.79)."""
    e61 = reference.load("eq6.1-6.2").row(eq="6.1")
    zero = float(np.roots(e61["num"])[0].real)
    printed_zero = reference.claim("eq6_1_zero")
    rows = [Comparison("Eq 6.1", "zero of B(z)", printed_zero, zero, reference.half_unit(printed_zero),
                       reason="root of the printed numerator 0.081z + 0.064")]
    e610 = reference.load("eq6.10-6.11").row(eq="6.10")
    poles = np.roots(e610["den"])
    rows.append(Comparison("Eq 6.10", "largest pole modulus (stable plant)", None, float(np.max(np.abs(poles))),
                           fixed_status="reproduced" if np.max(np.abs(poles)) < 1 else "not reproduced",
                           reason="the printed plant is stable; no number is printed for it"))
    return ComparisonTable("Eqs 6.1 and 6.10: the printed plants", tuple(rows))


def desired_models() -> ComparisonTable:
    """Eqs 6.2, 6.6 and 6.11: the desired models (1-a)^n z^n/(z-a)^n used by the designs.

    They print no numbers; they are scored through their defining property, unit static gain,
    which the designs of Eqs 6.3-6.17 (``tuken.reproduce.ch5_controller_design``) rely on.
    """
    from ..design.placement import desired_model

    p61 = reference.load("eq6.1-6.2").row(eq="6.1")
    p610 = reference.load("eq6.10-6.11").row(eq="6.10")
    rows = []
    for eq, plant, cancel, what in (("Eq 6.2", p61, True, "cancelling, Eq 6.1 plant"),
                                    ("Eq 6.6", p61, False, "non-cancelling, Eq 6.1 plant"),
                                    ("Eq 6.11", p610, False, "Eq 6.10 plant (used non-cancelling, see errata)")):
        dm = desired_model(plant["num"], plant["den"], 0.2, 0.30, cancel_zeros=cancel)
        gain = float(np.polyval(dm.Bm, 1.0) / np.polyval(dm.Am, 1.0))
        rows.append(Comparison(eq, f"static gain Bm(1)/Am(1) ({what})", 1.0, gain, 1e-12,
                               reason="symbolic in the text; a = exp(-h/tau), h = 0.2 s, tau = 0.30 s (listing)"))
    return ComparisonTable("Eqs 6.2, 6.6, 6.11: the desired closed-loop models", tuple(rows))


TABLES = {"table4.1-identities": table_4_1, "eq6.1-6.10-plants": plants_6_1_6_10,
          "eq6.2-6.6-6.11-desired": desired_models}


# group-level classifications (simulated-cell rows, by construction, borderline) for direct calls too
from ._rules import scored_tables  # noqa: E402

TABLES = scored_tables(TABLES, globals())
