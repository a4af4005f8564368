"""Evidence of the errata of Chapter 5 (controller design): one function per erratum, registered with
:func:`~tuken.reproduce.errata.catalogue.evidence_for`."""
from __future__ import annotations

import numpy as np

from ... import reference as ref
from ...comparison import Comparison, ComparisonTable
from ._helpers import _add
from .catalogue import Evidence, evidence_for

__all__ = ["evidence_eq_5_3", "evidence_table_5_1", "evidence_control_period", "evidence_safe_plant",
           "evidence_observer_search", "evidence_step7", "evidence_zero_test", "evidence_ratio_always_stable",
           "evidence_rud_vs_eq_5_32", "evidence_tustin_is_not_zoh"]


@evidence_for("E5.1")
def evidence_eq_5_3() -> Evidence:
    """Eq 5.3 as printed (sum of products in the denominator) vs r^2 of tuken.epa.regression."""
    from ...epa import regression
    rng = np.random.default_rng(0)
    x = np.linspace(0.0, 100.0, 200)
    y = 0.97 * x + 2.0 + rng.normal(0.0, 3.0, x.size)
    dx, dy = x - x.mean(), y - y.mean()
    r2_printed_formula = float(np.sum(dx * dy) ** 2 / np.sum(dx ** 2 * dy ** 2))
    r2 = regression(x, y).r2
    vals = (("r^2, tuken.epa.regression", r2), ("r^2, Eq 5.3 as printed", r2_printed_formula),
            ("r^2, Eq 5.3 corrected (product of sums)", float(np.sum(dx * dy) ** 2 / (np.sum(dx ** 2) * np.sum(dy ** 2)))))
    holds = bool(r2_printed_formula > 1 and 0.9 < r2 <= 1)
    return Evidence("Eq 5.3 on 200 seeded points (y = 0.97x + 2 + N(0, 3), seed 0)", vals,
                    "the printed denominator sum (x-x̄)^2 (y-ȳ)^2 makes r^2 exceed 1 (here by two orders of "
                    "magnitude); the coefficient of determination needs sum(x-x̄)^2 * sum(y-ȳ)^2.", holds)


@evidence_for("E5.2")
def evidence_table_5_1() -> ComparisonTable:
    """Table 5.1 SE limits vs 13 % / 8 % of the maxima (tuken.reproduce.ch5_1_epa_cycle)."""
    from ..ch5_1_epa_cycle import table_5_1_limits
    t = table_5_1_limits()
    t31 = ref.load("3.1")
    extra = (Comparison("Table 5.1", "torque SE limit = 13 % of Table 3.1's 230 ft-lb",
                        t.rows[0].printed, 0.13 * t31.row(item="maximum_torque")["value"], 0.05, unit="ft-lb",
                        reason="Table 3.1's maximum torque gives 29.9, not 28.0"),
             Comparison("Table 5.1", "power SE limit = 8 % of Table 3.1's 78 bhp",
                        t.rows[1].printed, 0.08 * t31.row(item="maximum_power")["value"], 0.05, unit="bhp",
                        reason="6.24, not 6.4"))
    return ComparisonTable("Table 5.1: SE limits from their stated bases", tuple(t.rows) + extra)


@evidence_for("E5.3")
def evidence_control_period() -> Evidence:
    """Sec 5.6 (period 0.15-0.30 s) vs ONESHOT's KDEL/FSAMPLE table (tuken.strategies.control_timing)."""
    from ...strategies import control_timing
    periods = {kp: 1.0 / control_timing(kp)[0] for kp in range(6, 30)}
    vals = (("delay steps KP", "6..29"), ("shortest period [s]", min(periods.values())),
            ("longest period [s]", max(periods.values())), ("printed range [s]", "0.15 .. 0.30"))
    holds = bool(min(periods.values()) < 0.15 and max(periods.values()) < 0.30)
    return Evidence("one-shot control period over the listing's table", vals,
                    "the table gives 4-7 Hz, 0.143-0.25 s; no entry gives 0.30 s.", holds)


@evidence_for("E5.9")
def evidence_safe_plant() -> Evidence:
    """Eqs 5.23-5.25/5.31: ENGINE's plant vs the ZOH of Eq 4.35 (tuken.design.safe_plant)."""
    from ...design import safe_controller, safe_plant
    be, ae = safe_plant("engine")
    bz, az = safe_plant("eq4.35")
    g = ref.load("eq4.35")
    gu, gd = g.row(name="G_L/u"), g.row(name="G_L/S_ref")
    eq531 = ref.equation("5.31")
    c = np.array(eq531["num"], float) / np.array(eq531["den"], float)
    s_engine, s_zoh = safe_controller("engine").S, safe_controller("eq4.35").S
    vals = (("ENGINE b1, b2 (listing)", tuple(be)), ("ZOH of Eq 4.35 b1, b2", tuple(bz)),
            ("ratio b (listing / ZOH)", tuple(be / bz)), ("listing b above the ZOH [%]", tuple(100 * (be / bz - 1))),
            ("implied throttle gain", gu["num"][0] * float(np.mean(be / bz))),
            ("printed Eq 4.35 throttle gain", gu["num"][0]), ("a1, a2 listing - ZOH", tuple(ae[1:] - az[1:])),
            ("Eq 5.31 as a constant (printed num/den)", tuple(c)), ("4.15/5.55", gd["num"][0] / gu["num"][0]),
            ("S (listing plant)", tuple(s_engine)), ("S (ZOH of Eq 4.35)", tuple(s_zoh)))
    holds = bool(np.allclose(be / bz, 1.016, atol=2e-3) and np.allclose(ae, az, atol=5e-4))
    return Evidence("the safe plant of Eqs 5.23-5.25 and 5.31", vals,
                    "the denominators agree, but the listing's b's are 1.6 % above the ZOH of 5.55/(s^2+...), "
                    "as if the gain were 5.64; Eq 5.31 reduces to the constant 0.7354 (pole and zero cancel).", holds)


@evidence_for("E5.4")
def evidence_observer_search() -> Evidence:
    """Sec 5.3 search vs the listing's hard-coded observer, on ENGINE's plant (Eqs 5.23-5.25)."""
    from ...design import pole_placement, safe_plant
    b, a = safe_plant("engine")
    pole = pole_placement(b, a, 0.2, tau=0.25, observer="pole")
    search = pole_placement(b, a, 0.2, tau=0.25, observer="search")
    s_printed = ref.equation("5.24")["num"]
    vals = (("printed Eq 5.24 S", tuple(s_printed)), ("S, observer at the desired pole (control2i)", tuple(pole.S)),
            ("a_o, desired pole", pole.a_o), ("S, Section 5.3 search", tuple(search.S)), ("a_o, search", search.a_o))
    holds = bool(np.max(np.abs(pole.S - np.array(s_printed, float))) < 0.002
                 and np.max(np.abs(search.S - np.array(s_printed, float))) > 0.1)
    return Evidence("observer of the second-order safe controller", vals,
                    "the printed design needs a_o = a (hard-coded in control2i/control2ic/control3ic); the "
                    "search of Section 5.3 stops at a_o = 0 and gives a different S. Only control3i searches.", holds)


@evidence_for("E5.5")
def evidence_step7() -> Evidence:
    """Sec 5.3 step 7 (move a_o while the peak control is too large): u/r does not depend on a_o."""
    from scipy.signal import lfilter

    from ...design import pole_placement
    from ...design.dissertation import PLANT_6_1
    b, a = PLANT_6_1
    peaks = []
    for ao in (0.0, 0.3, 0.6):
        d = pole_placement(b, a, 0.2, tau=0.30, observer=float(ao))
        num = np.convolve(a, d.T)
        den = _add(np.convolve(a, d.R), np.convolve(b, d.S))
        u = lfilter(num, den, np.ones(60))
        peaks.append(float(np.max(np.abs(u))))
    vals = (("observer root a_o", (0.0, 0.3, 0.6)), ("peak |u| for a unit reference step", tuple(peaks)))
    holds = bool(np.ptp(peaks) < 1e-6 * max(peaks))
    return Evidence("step 7 of the modified algorithm on the plant of Eq 6.1 (tau = 0.30 s)", vals,
                    "u/r = A T/(A R + B S) = A Bm*/(B+ Am): the observer cancels, so a reference step cannot "
                    "show a smaller control peak for another a_o; only the disturbance response changes.", holds)


@evidence_for("E5.7")
def evidence_zero_test() -> Evidence:
    """Secs 5.5.1-5.5.2 state the zero test backwards; tuken.design.zero_test follows the listing."""
    from ...design import safe_plant, zero_test
    b, _ = safe_plant("engine")
    cancel_inside, _ = zero_test(list(b))
    cancel_outside, _ = zero_test([0.05, 0.08])
    vals = (("zero of ENGINE's B(z)", -b[1] / b[0]), ("listing cancels it", cancel_inside),
            ("zero -1.6 (outside)", -0.08 / 0.05), ("listing cancels that", cancel_outside),
            ("text: cancel when no zero inside the unit circle", "would cancel -1.6, keep -0.78"))
    holds = bool(cancel_inside and not cancel_outside)
    return Evidence("feedforward zero test", vals,
                    "the listings cancel a zero inside the unit circle and switch to the safe compensator for "
                    "one outside, which is the only stable choice; the text says the opposite.", holds)


@evidence_for("E5.8")
def evidence_ratio_always_stable() -> Evidence:
    """Sec 5.5.1 item 2: Ξ[Gd(s)/Gp(s)] 'always' has stable poles -- not for a non-minimum-phase Gp."""
    from ...design import feedforward
    gp = ([-1.0, 5.0], [1, 3.76, 4.34])
    ff = feedforward(gp, ([4.15], [1, 3.76, 4.34]), 0.2)
    poles = np.roots(ff.den)
    vals = (("Gp(s)", "(-s + 5)/(s^2 + 3.76 s + 4.34)"), ("compensator kind", ff.kind),
            ("largest |pole| of the compensator", float(np.max(np.abs(poles)))), ("stable", ff.stable))
    holds = bool(not ff.stable)
    return Evidence("continuous-ratio feedforward with a right-half-plane zero", vals,
                    "a right-half-plane zero of Gp(s) becomes an unstable pole of Gd/Gp; the claim holds only "
                    "for minimum-phase Gp(s).", holds)


@evidence_for("E5.11")
def evidence_rud_vs_eq_5_32() -> Evidence:
    """Sec 5.6 Eq 5.32 vs the listing's rud with forgetting (tuken.ident.UDRLS forms)."""
    from ...ident import UDRLS
    rng = np.random.default_rng(0)
    a = UDRLS(2, p0=10.0, lam=0.95, form="rud")
    b = UDRLS(2, p0=10.0, lam=0.95, form="eq5.32")
    for _ in range(20):
        phi, y = rng.normal(size=2), rng.normal()
        a.update(phi, y)
        b.update(phi, y)
    ratio = float(np.mean(np.diag(b.P) / np.diag(a.P)))
    vals = (("lambda", 0.95), ("mean diag ratio P(Eq 5.32) / P(rud)", ratio),
            ("max |theta difference|", float(np.max(np.abs(a.theta - b.theta)))))
    holds = bool(abs(ratio - 0.95) > 1e-3 or np.max(np.abs(a.theta - b.theta)) > 1e-6)
    return Evidence("rud vs Eq 5.32 with constant forgetting, 20 seeded updates (seed 0)", vals,
                    "the listing applies the discount one step later (its P is Eq 5.32's P divided by lambda); "
                    "they coincide only for lambda = 1.", holds)


@evidence_for("E5.12")
def evidence_tustin_is_not_zoh() -> Evidence:
    """Sec 5.5.1: the Tustin substitution is not zero-order-hold sampling (Eq 4.35's speed part, h = 0.2 s)."""
    from ...ident import tustin, zoh
    g = ref.load("eq4.35").row(name="G_L/S_ref")
    num, den = list(g["num"]), list(g["den"])
    bt, at = tustin(num, den, 0.2)
    bz, az, _ = zoh(num, den, 0.2)
    vals = (("G(s)", f"{num[0]}/(s^2 + {den[1]} s + {den[2]})"), ("Tustin numerator", tuple(np.asarray(bt) / at[0])),
            ("Tustin denominator", tuple(np.asarray(at) / at[0])), ("ZOH numerator", tuple(bz)),
            ("ZOH denominator", tuple(az)))
    holds = bool(len(bt) != len(bz) or np.max(np.abs(np.asarray(at) / at[0] - az)) > 1e-3)
    return Evidence("Tustin against zero-order-hold sampling, h = 0.2 s", vals,
                    "the bilinear substitution s = (2/T)(z-1)/(z+1) gives a different model (a numerator of full "
                    "degree, other poles) from the zero-order-hold sampling the sentence names.", holds)
