"""Evidence of the errata of Chapter 6 (results): one function per erratum, registered with
:func:`~tuken.reproduce.errata.catalogue.evidence_for`."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ... import reference as ref
from ...comparison import Comparison, ComparisonTable
from ._helpers import _a, _add, _case_polys, _hu, _match_roots
from .catalogue import Evidence, evidence_for

__all__ = ["evidence_tau", "evidence_eq_6_2_6_11", "evidence_eq_6_13", "evidence_eq_6_12_6_13",
           "evidence_table_6_4_damping", "evidence_dominant_pair",
           "evidence_eq_6_18_6_20", "evidence_roots_tables", "evidence_table_6_10_6_11",
           "evidence_means_vs_appendix_b", "TTestEvidence", "evidence_t_tests", "evidence_t_test_samples",
           "evidence_zero_cancellation_claim", "evidence_improvement_percentages", "evidence_prefilter_swap",
           "evidence_one_shot_delays", "evidence_damping_claim", "table_b1_zeros", "evidence_wn_trend",
           "evidence_text_bhp_se", "evidence_table_6_13_sds", "evidence_eq_6_9_t2"]


@evidence_for("E6.1", table="errata-eq6.3-6.9-tau")
def evidence_tau() -> ComparisonTable:
    """Eqs 6.3-6.9 designed with the text's tau = 0.25 s and the listing's 0.30 s (tuken.design)."""
    from ...design import pole_placement
    from ...design.dissertation import PLANT_6_1
    b, a = PLANT_6_1
    band = {"R": 0.01, "S": 0.07, "T": 0.02}   # rounding sensitivity of Eqs 6.3-6.9 (tuken.design.rounding_sensitivity)
    rows = []
    for cancel, eqs in ((True, ("6.3", "6.4", "6.5")), (False, ("6.7", "6.8", "6.9"))):
        for tau in (0.25, 0.30):
            d = pole_placement(b, a, 0.2, tau=tau, cancel_zeros=cancel, observer="pole")
            for eq, name in zip(eqs, ("R", "S", "T")):
                printed = ref.equation(eq)["num"]
                comp = np.asarray(getattr(d, name), float)
                for i, p in enumerate(printed):
                    if (name == "R" and i == 0) or (not isinstance(p, float) and p == 0):
                        continue
                    rows.append(Comparison(f"Eq {eq}", f"{name} coefficient {i} (tau = {tau:.2f} s)", p, float(comp[i]),
                                           band[name], reason=("text's tau" if tau == 0.25 else "listing's tau")
                                           + "; tolerance = how far the 3-decimal plant's rounding moves the "
                                             "design (findings_design)"))
    return ComparisonTable("Eqs 6.3-6.9 with tau = 0.25 s (text) and 0.30 s (ONESHOT listing)", tuple(rows))


@evidence_for("E6.2")
def evidence_eq_6_2_6_11() -> Evidence:
    """Eq 6.2 prints (1-a)^2 z^2/(z-a)^2 (improper Bm*); T_c of Eq 6.5 shows (1-a)^2 z was used."""
    tc = ref.equation("6.5")["num"]
    b = ref.equation("6.1")["num"]
    a = _a(0.30)
    t14 = ref.equation("6.14")["num"]
    b10 = ref.equation("6.10")["num"]
    vals = (("printed degree of T_c (Eq 6.5)", len(tc) - 1), ("printed T_c leading coefficient", tc[0]),
            ("(1-a)^2/b1 with a = exp(-0.2/0.3)", (1 - a) ** 2 / b[0]),
            ("printed Eq 6.14 T leading coefficient", t14[0]),
            ("(1-a)^3/B(1) of Eq 6.10 (non-cancelling model)", (1 - a) ** 3 / float(np.polyval(b10, 1))),
            ("(1-a)^3/b1 of Eq 6.10 (Eq 6.11 as printed)", (1 - a) ** 3 / b10[0]))
    holds = bool(len(tc) - 1 == 2 and abs(t14[0] - (1 - a) ** 3 / np.polyval(b10, 1)) < 0.1)
    return Evidence("desired models of Eqs 6.2 and 6.11", vals,
                    "the designs used Bm* = (1-a)^2 z (Eq 5.16) and, for Eqs 6.12-6.17, the non-cancelling "
                    "(1-a)^3 B(z)/(B(1)(z-a)^3) of Eq 5.19, not the printed models.", holds)


@evidence_for("E6.3")
def evidence_eq_6_13() -> Evidence:
    """Eq 6.13's z^2 coefficient 46.16: an integrating non-cancelling design has S(1) = T(1)."""
    s = list(ref.equation("6.13")["num"])
    t1 = float(np.polyval(ref.equation("6.14")["num"], 1))
    s_fixed = s.copy()
    s_fixed[1] = 10 * s[1]
    vals = (("printed S(1)", float(np.polyval(s, 1))), ("S(1) with 461.6 for 46.16", float(np.polyval(s_fixed, 1))),
            ("printed T(1) (Eq 6.14)", t1),
            ("z^2 coefficient that gives S(1) = T(1)", t1 - float(np.polyval(s, 1)) + float(s[1])))
    holds = bool(abs(np.polyval(s_fixed, 1) - t1) < 0.05 and abs(np.polyval(s, 1) - t1) > 100)
    return Evidence("Eq 6.13: S(1) = T(1)", vals, "46.16 is a dropped digit of 461.6.", holds)


@evidence_for("E6.4")
def evidence_eq_6_12_6_13() -> Evidence:
    """A R + B S for Eqs 6.10, 6.12, 6.13 against (z - a)^3 z^3, read as printed and with E6.3's 461.6.

    The residual of each coefficient is compared with the worst case the printed rounding of
    A, B (Eq 6.10), R (Eq 6.12) and S (Eq 6.13, 461.6 read to one decimal) allows:
    sum |A| h_R + h_A |R| + |B| h_S + h_B |S| (h: half a unit of the printed last digit).
    """
    p = ref.equation("6.10")
    A, B = p["den"], p["num"]
    R, S = list(ref.equation("6.12")["num"]), list(ref.equation("6.13")["num"])
    s_fixed = [float(v) for v in S]
    s_fixed[1] = 10 * float(S[1])
    target = np.polymul(np.poly([_a(0.30)] * 3), [1, 0, 0, 0])
    cl = _add(np.convolve(A, R), np.convolve(B, S))
    cl_fixed = _add(np.convolve(A, R), np.convolve(B, s_fixed))
    h = ref.half_unit
    hA = [0.0] + [h(v) for v in A[1:]]
    hR = [0.0] + [h(v) for v in R[1:]]
    hB = [h(v) for v in B]
    hS = [h(v) for v in S]
    hS[1] = 0.05                         # 461.6: one decimal
    bound = _add(np.convolve(np.abs(A), hR), np.convolve(hA, np.abs(R)), np.convolve(np.abs(B), hS),
                 np.convolve(hB, np.abs(s_fixed)))
    resid = cl_fixed - target
    vals = (("z^4 coefficient, printed R and S (46.16)", float(cl[2])),
            ("S z^2 coefficient, read with E6.3", s_fixed[1]),
            ("z^4 coefficient with 461.6", float(cl_fixed[2])), ("needed for (z-a)^3 z^3", float(target[2])),
            ("residuals with 461.6, z^5 .. z^0", tuple(resid[1:])),
            ("rounding bound of each residual", tuple(bound[1:])),
            ("printed unstable root of R", ref.claim("eq6_12_unstable_root")),
            ("root of the printed R", float(np.real(np.roots(R)[np.argmax(np.abs(np.roots(R)))]))))
    from ..ch5_controller_design import PLANT_6_10_JOINT, inside_rounding_misfits
    joint = inside_rounding_misfits(PLANT_6_10_JOINT)
    worst = max(max(joint[eq]) for eq in ("6.12", "6.13", "6.14"))
    vals += (("largest miss of Eqs 6.12-6.14 by the best plant found for Eqs 6.12-6.17 together (half-units)",
              round(worst, 1)),)
    holds = bool(abs(cl[2] - target[2]) > 10 and np.all(np.abs(resid) <= bound) and worst > 1)
    return Evidence("Eqs 6.12-6.13 on the plant of Eq 6.10", vals,
                    "as printed, A R + B S misses (z-a)^3 z^3 only through the dropped digit of E6.3; with 461.6 "
                    "every residual lies within the bound of A, B, R and S each rounded on its own. That bound "
                    "does not make one plant inside Eq 6.10's rounding give R and S: the best one found still "
                    "misses a coefficient by several half-units.", holds)


@evidence_for("E6.22")
def evidence_table_6_4_damping() -> Evidence:
    """Damping ratio and natural frequency of the complex poles printed in Table 6.4 (models 2-6)."""
    zetas, wns = [], []
    for d in ref.load("6.4").as_dicts():
        pair = [p for p in d["poles"] if complex(p).imag > 0]
        if pair:
            p = complex(pair[0])
            zetas.append(-p.real / abs(p))
            wns.append(abs(p))
    vals = (("damping ratios, models 2-6", tuple(round(z, 3) for z in zetas)),
            ("smallest and largest damping ratio", (round(min(zetas), 3), round(max(zetas), 3))),
            ("natural frequencies, models 2-6 (rad/s)", tuple(round(w, 2) for w in wns)),
            ("smallest and largest natural frequency (rad/s)", (round(min(wns), 2), round(max(wns), 2))),
            ("the text's damping ratio", ref.claim("speed_torque_damping_approx")))
    holds = bool(max(zetas) < ref.claim("speed_torque_damping_approx") - 0.03)
    return Evidence("Table 6.4: damping of the complex poles", vals,
                    "every printed model has a damping ratio below the text's 0.7.", holds)


@evidence_for("E6.23")
def evidence_dominant_pair() -> Evidence:
    """For each printed model of Tables 6.2 and 6.4 with a complex pair and a real pole: is the pair the
    slowest (nearest the imaginary axis)?"""
    rows, slower = [], []
    for t in ("6.2", "6.4"):
        for d in ref.load(t).as_dicts():
            poles = [complex(p) for p in d["poles"]]
            pair = [p for p in poles if p.imag > 0]
            real = [p.real for p in poles if p.imag == 0]
            if pair and real:
                r = max(real)
                rows.append((f"Table {t} case {d['case']}: slowest real pole, real part of the pair",
                             (r, pair[0].real)))
                if r > pair[0].real:
                    slower.append((t, d["case"]))
    zeros = [complex(z).real for z in ref.load("6.4").as_dicts()[4]["zeros"]]
    vals = tuple(rows) + (("models whose real pole is slower than the pair", tuple(f"{t}/{c}" for t, c in slower)),
                          ("Table 6.4 case 5: its zero", tuple(zeros)))
    holds = bool(slower == [("6.2", 5), ("6.2", 6), ("6.4", 5), ("6.4", 6)])
    return Evidence("Tables 6.2 and 6.4: which poles are slowest", vals,
                    "the complex pair is not the slowest pole in four of the six models with a real pole.", holds)


@evidence_for("E6.5")
def evidence_eq_6_18_6_20() -> Evidence:
    """Eqs 6.18-6.20: first-degree R, S; closed-loop poles with Eq 6.1 and Eq 6.10."""
    R, S, T = (ref.equation(n)["num"] for n in ("6.18", "6.19", "6.20"))
    out = []
    for eq in ("6.1", "6.10"):
        p = ref.equation(eq)
        cl = _add(np.convolve(p["den"], R), np.convolve(p["num"], S))
        out.append(np.sort_complex(np.roots(cl)))
    p1 = ref.equation("6.1")
    cl1 = _add(np.convolve(p1["den"], R), np.convolve(p1["num"], S))
    gain = float(np.polyval(p1["num"], 1) * np.polyval(T, 1) / np.polyval(cl1, 1))
    vals = (("closed-loop poles with Eq 6.10", tuple(out[1])), ("closed-loop poles with Eq 6.1", tuple(out[0])),
            ("static gain with Eq 6.1", gain), ("printed T (Eq 6.20)", tuple(T)),
            ("printed T_c (Eq 6.5)", tuple(ref.equation("6.5")["num"])))
    holds = bool(tuple(T) == tuple(ref.equation("6.5")["num"][:2]) and abs(gain - 1) > 0.05)
    return Evidence("Eqs 6.18-6.20", vals,
                    "neither plant gets (z-a)^n poles or unit gain; T is T_c(z)/z of Eq 6.5, so the equations "
                    "were most likely assembled from the second-order example.", holds)


@evidence_for("E6.6", table="errata-table6.2-6.4-roots")
def evidence_roots_tables() -> ComparisonTable:
    """Tables 6.2/6.4: poles and zeros recomputed from Tables 6.1/6.3 with numpy.roots."""
    half = {-16.0: 0.05, -63.1: 0.05, -99.0: 0.5}
    rows = []
    for roots_id, model_id in (("6.2", "6.1"), ("6.4", "6.3")):
        models = {d["case"]: d for d in ref.load(model_id).as_dicts()}
        for d in ref.load(roots_id).as_dicts():
            num, den = _case_polys(models[d["case"]])
            for kind, coeffs in (("pole", den), ("zero", num)):
                printed = list(d[kind + "s"])
                comp = list(np.roots(np.asarray(coeffs, float))) if len(coeffs) > 1 else []
                for p, c in _match_roots(comp, printed):
                    if p.imag < 0:
                        continue
                    h = half.get(p.real if not p.imag else None, 0.005)
                    dp = np.polyval(np.polyder(np.asarray(coeffs, float)), c)
                    n = len(coeffs) - 1
                    sens = sum(abs(c) ** (n - i) * _hu(v) for i, v in enumerate(coeffs) if not (i == 0 and v == 1))
                    tol = sens / abs(dp) + h * (math.sqrt(2) if p.imag else 1)
                    label = f"{p.real:.2f}{p.imag:+.2f}j" if p.imag else f"{p.real:.2f}"
                    parts = (("real part", p.real, c.real), ("imaginary part", p.imag, c.imag)) if p.imag else \
                        (("", p.real, c.real),)
                    for part, pv, cv in parts:
                        rows.append(Comparison(f"Table {roots_id}", f"case {d['case']} {kind} {label} {part}".rstrip(),
                                               float(pv), float(cv), float(tol),
                                               reason=f"numpy.roots of Table {model_id}; tolerance = printed rounding "
                                                      "of the roots and of the coefficients"))
    return ComparisonTable("Tables 6.2 and 6.4 vs the roots of Tables 6.1 and 6.3", tuple(rows),
                           note="complex pairs are listed once (upper half plane), by real and imaginary part")


def _jointly_reachable(a1: float, a2: float, b2: float, printed: dict, names) -> bool:
    """Whether one (a1, a2, b2) inside the printed rounding of a Table 6.8/6.9 row gives the printed
    derived values ``names`` (of K, xi, omega_n) of Table 6.10/6.11 to their printed digits at once.

    The three come from one a2, so they are judged jointly (the scorecard's rule for *consistent*):
    a grid of 2001 values over a2's rounding interval, and for each the intervals of a1 and b2."""
    for x2 in np.linspace(a2 - _hu(a2), a2 + _hu(a2), 2001):
        w, k, z = printed["omega_n"], printed["K"], printed["xi"]
        ok = {"omega_n": abs(math.sqrt(x2) - w) <= _hu(w),
              "K": (b2 - _hu(b2)) / x2 <= k + _hu(k) and (b2 + _hu(b2)) / x2 >= k - _hu(k),
              "xi": ((a1 - _hu(a1)) / (2 * math.sqrt(x2)) <= z + _hu(z)
                     and (a1 + _hu(a1)) / (2 * math.sqrt(x2)) >= z - _hu(z))}
        if all(ok[n] for n in names):
            return True
    return False


@evidence_for("E6.7", table="errata-table6.10-6.11-derived")
def evidence_table_6_10_6_11() -> ComparisonTable:
    """Tables 6.10/6.11: K = b2/a2, xi = a1/(2 sqrt a2), wn = sqrt a2 from Tables 6.8/6.9 (text l. 1314).

    A row is *consistent* when the rounding of its inputs reaches it, judged jointly per band: when
    no single (a1, a2, b2) inside the rounding gives the band's three printed values together
    (:func:`_jointly_reachable`), its rows that only the reach would accept are not reproduced."""
    rows = []
    for derived_id, model_id in (("6.10", "6.8"), ("6.11", "6.9")):
        for m, d in zip(ref.load(model_id).as_dicts(), ref.load(derived_id).as_dicts()):
            a1, a2, b2 = m["a_1"], m["a_2"], m["b_2"]
            comp = {"K": b2 / a2, "xi": a1 / (2 * math.sqrt(a2)), "omega_n": math.sqrt(a2)}
            tol = {"K": _hu(b2) / a2 + b2 * _hu(a2) / a2 ** 2,
                   "xi": _hu(a1) / (2 * math.sqrt(a2)) + a1 * _hu(a2) / (4 * a2 ** 1.5),
                   "omega_n": _hu(a2) / (2 * math.sqrt(a2))}
            band = [Comparison(f"Table {derived_id}", f"{d['speed_low']}-{d['speed_high']} rpm: {name}",
                               d[name], comp[name], tol[name] + _hu(d[name]),
                               reason=f"from Table {model_id}; tolerance = rounding of inputs and output")
                    for name in ("K", "xi", "omega_n")]
            # the items the reach accepts one by one must also be reachable together
            reached = [n for n, r in zip(("K", "xi", "omega_n"), band) if r.status != "not reproduced"]
            if not _jointly_reachable(a1, a2, b2, d, reached):
                band = [replace(r, reach=0.0, reason=r.reason + "; " + ", ".join(reached) + " of this band are "
                                "not reachable together from one set of inputs inside their rounding, so the "
                                "reach does not count") if r.status == "consistent" else r for r in band]
            rows += band
    return ComparisonTable("Tables 6.10-6.11 recomputed from Tables 6.8-6.9", tuple(rows))


@evidence_for("E6.8", table="errata-table6.5-6.7-6.12-means")
def evidence_means_vs_appendix_b() -> ComparisonTable:
    """Tables 6.5/6.7/6.12 means vs the column means of the per-test Tables B.3-B.6."""
    b_for = {"m": "B.3", "SE": "B.4", "r2": "B.5", "b": "B.6"}
    agg = {"one_shot": "6.5", "gain_scheduling": "6.7", "fully_adaptive": "6.12"}
    rows = []
    for strategy, tid in agg.items():
        for stat, bid in b_for.items():
            for var in ("torque", "bhp"):
                x = np.asarray(ref.load(bid).column(f"{var}_{strategy}"), float)
                row = ref.load(tid).row(variable=var, statistic=stat)
                rows.append(Comparison(f"Table {tid}", f"mean {var} {stat} vs Table {bid}", row["mean"], float(x.mean()),
                                       _hu(row["mean"]) + 1e-4,
                                       reason="column mean of the ten printed tests"))
    return ComparisonTable("Tables 6.5, 6.7, 6.12: printed means vs the means of Appendix B", tuple(rows))


@dataclass(frozen=True, repr=False)
class TTestEvidence(Evidence):
    """Evidence with the per-comparison rows (section, variable, statistic, t, critical t,
    printed significant, computed significant)."""

    rows: tuple = field(default=())

    def contradicted(self) -> list:
        return [r for r in self.rows if r[5] != r[6]]

    def to_text(self) -> str:
        head = f"{'section':8s} {'variable':8s} {'stat':4s} {'t':>8s} {'t_crit':>7s}  printed  computed"
        lines = [head] + [f"{s:8s} {v:8s} {st:4s} {t:8.3f} {c:7.3f}  {str(p):7s}  {str(q):7s}"
                          + ("  <- contradicted" if p != q else "") for s, v, st, t, c, p, q in self.rows]
        return super().to_text() + "\n" + "\n".join(lines)


@evidence_for("E6.9")
def evidence_t_tests() -> TTestEvidence:
    """Secs 6.4.1 and 6.5: the printed significance outcomes recomputed with tuken.epa.pooled_t_test
    (Eqs 6.21-6.22, two-sided, 10 %) from the printed means and standard deviations."""
    from ...epa import pooled_t_test
    alpha = ref.claim("ttest_significance")
    rows = []
    for d in ref.load("ttest6.4-6.5").as_dicts():
        a = ref.load(d["table_1"]).row(variable=d["variable"], statistic=d["statistic"])
        b = ref.load(d["table_2"]).row(variable=d["variable"], statistic=d["statistic"])
        r = pooled_t_test(a["mean"], a["sd"], d["n_1"], b["mean"], b["sd"], d["n_2"])
        rows.append((d["section"], d["variable"], d["statistic"], r.t, r.critical_t(alpha), bool(d["significant"]),
                     bool(r.significant(alpha))))
    bad = [r for r in rows if r[5] != r[6]]
    vals = (("comparisons printed", len(rows)), ("outcomes contradicted", len(bad)),
            ("largest t of a printed 'no difference'", max(r[3] for r in rows if not r[5])))
    return TTestEvidence("Student's t outcomes of Sections 6.4.1 and 6.5 (Eqs 6.21-6.22 on Tables 6.5-6.7, 6.13)",
                         vals, "most 'no significant difference' statements do not survive the test the text "
                               "names, applied to the text's own tables.", bool(len(bad) >= 10), rows=tuple(rows))


@evidence_for("E6.10")
def evidence_t_test_samples() -> Evidence:
    """BHP SE, gain scheduling vs one-shot, on the raw Appendix B.4 samples (tuken.epa.pooled_t_test_samples)."""
    from ...epa import pooled_t_test_samples
    t = ref.load("B.4")
    r = pooled_t_test_samples(t.column("bhp_gain_scheduling"), t.column("bhp_one_shot"))
    vals = (("t", r.t), ("p (two-sided)", r.p_value), ("dof", r.dof))
    return Evidence("BHP SE on the ten-test samples of Table B.4", vals,
                    "not significant at 10 % (the text: significant).", bool(r.p_value > 0.1))


@evidence_for("E6.11")
def evidence_zero_cancellation_claim() -> Evidence:
    """Sec 6.1 l. 1160: '30-35 % improvements' when zeros were cancelled; Tables 6.5/6.6."""
    no, yes = ref.load("6.5"), ref.load("6.6")
    vals, imps = [], []
    for var in ("torque", "bhp"):
        for stat in ("m", "r2"):
            d_no = 1 - no.row(variable=var, statistic=stat)["mean"]
            d_yes = 1 - yes.row(variable=var, statistic=stat)["mean"]
            imp = 100 * (1 - d_no / d_yes)
            imps.append(imp)
            vals.append((f"{var} {stat}: improvement of not cancelling [%]", imp))
    return Evidence("distance from 1 of m and r^2, non-cancelling (6.5) vs cancelling (6.6)", tuple(vals),
                    "not cancelling is better in every statistic; the sentence attributes the improvement "
                    "to the wrong case.", bool(all(i > 0 for i in imps)))


@evidence_for("E6.12")
def evidence_improvement_percentages() -> Evidence:
    """'up to 35 %' (l. 1416) and 'up to 30 %' (l. 1454): distance-from-1 improvements from the tables."""
    def imp(t_better, t_worse, var, stat):
        b = ref.load(t_better).row(variable=var, statistic=stat)["mean"]
        w = ref.load(t_worse).row(variable=var, statistic=stat)["mean"]
        if stat in ("m", "r2"):
            return 100 * (1 - abs(1 - b) / abs(1 - w))
        return 100 * (1 - abs(b) / abs(w))
    vals = (("gain scheduling vs one-shot: torque m [%]", imp("6.7", "6.5", "torque", "m")),
            ("gain scheduling vs one-shot: BHP m [%]", imp("6.7", "6.5", "bhp", "m")),
            ("gain scheduling vs one-shot: BHP SE [%]", imp("6.7", "6.5", "bhp", "SE")),
            ("vs non-adaptive: torque m [%]", imp("6.7", "6.13", "torque", "m")),
            ("vs non-adaptive: BHP m [%]", imp("6.7", "6.13", "bhp", "m")))
    ok = not any(abs(v - p) < 3 for _, v in vals for p in (30, 35))
    return Evidence("improvement percentages of Secs 6.4.1 and 6.5", vals,
                    "no plain reading of the tables gives 'up to 35 %' or 'up to 30 %'.", bool(ok))


@evidence_for("E6.13")
def evidence_prefilter_swap() -> Evidence:
    """Sec 6.6 (l. 1474, 1480): which damping/frequency pair belongs to which prefilter."""
    vals = []
    for eq in ("6.23", "6.24"):
        den = ref.equation(eq)["den"]
        vals.append((f"Eq {eq} (6.5 rad/s): zeta, wn", (den[1] / (2 * math.sqrt(den[2])), math.sqrt(den[2]))))
    for tid in ("6.10", "6.11"):
        r = ref.load(tid).row(speed_low=1200)
        vals.append((f"printed Table {tid} row 1 (1.45 rad/s): xi, wn", (r["xi"], r["omega_n"])))
    vals += [("printed 'with 1.45 rad/s' (throttle)", (ref.claim("eq6_23_damping"), ref.claim("eq6_23_wn_rad_s"))),
             ("printed 'with 6.5 rad/s' (throttle)", (ref.claim("throttle_torque_damping_other_filter"),
                                                    ref.claim("throttle_torque_wn_other_filter_rad_s")))]
    wn23 = math.sqrt(ref.equation("6.23")["den"][2])
    vals.append(("sqrt(47.25) (printed 6.85)", wn23))
    holds = bool(abs(vals[2][1][1] - ref.claim("throttle_torque_wn_other_filter_rad_s")) < 0.01
                 and abs(wn23 - ref.claim("eq6_23_wn_rad_s")) > 0.02)
    return Evidence("Section 6.6 prefilter attribution", tuple(vals),
                    "the (0.66, 6.85) pair is Eq 6.23, identified with the 6.5 rad/s prefilter; (0.89, 2.07) is "
                    "Table 6.10 row 1 with 1.45 rad/s: the text swaps them. Also sqrt(47.25) = 6.874.", holds)


@evidence_for("E6.14")
def evidence_one_shot_delays() -> Evidence:
    """Sec 6.1 l. 1277 ('delays from 0.36 to 0.44 s') vs Tables B.1-B.2; order counts."""
    b1, b2 = ref.load("B.1"), ref.load("B.2")
    delays = list(b1.column("T_f")) + list(b2.column("T_f"))
    orders = b1.column("n")
    vals = (("printed claim: min, max [s]", (ref.claim("one_shot_delay_min_s"), ref.claim("one_shot_delay_max_s"))),
            ("Tables B.1-B.2: min, max [s]", (min(delays), max(delays))),
            ("second-order / third-order tests (B.1)", (orders.count(2), orders.count(3))))
    return Evidence("one-shot delays of Appendix B", vals, "the smallest identified delay is 0.38 s, not 0.36 s.",
                    bool(min(delays) > ref.claim("one_shot_delay_min_s")))


@evidence_for("E6.15")
def evidence_damping_claim() -> Evidence:
    """Sec 6.1: damping about 0.9 and wn about 2.1 'in all models except the first order'; zeros 'between 0.3 and 0.8'."""
    out = []
    for d in ref.load("6.2").as_dicts():
        cx = [p for p in d["poles"] if p.imag > 0]
        if not cx:
            continue
        p = cx[0]
        out.append((f"Table 6.2 case {d['case']}: zeta, wn", (-p.real / abs(p), abs(p))))
    z61 = np.roots(ref.equation("6.1")["num"])
    z610 = np.roots(ref.equation("6.10")["num"])
    zb = table_b1_zeros()
    mags = np.abs(zb)
    inside = int(np.sum((mags >= 0.3) & (mags <= 0.8)))
    out += [("zero of Eq 6.1 B(z)", tuple(z61.real)), ("zeros of Eq 6.10 B(z)", tuple(np.sort(z610.real))),
            ("zeros of the ten Table B.1 models, ZOH at 0.2 s", tuple(np.round(np.sort(zb.real), 3))),
            ("Table B.1 zeros with magnitude in 0.3 .. 0.8", f"{inside} of {len(zb)}")]
    zetas = [v[0] for k, v in out if k.startswith("Table 6.2")]
    return Evidence("damping, frequency and zeros of the one-shot models", tuple(out),
                    "cases 5 and 6 have zeta 0.71 and 0.63, so the damping half does not hold; the zero half "
                    f"does, read as magnitudes: {inside} of the {len(zb)} B(z) zeros of the ten tests' models "
                    "(Table B.1, sampled at 0.2 s) lie between 0.3 and 0.8 (all but two are negative).",
                    bool(min(zetas) < 0.7 and inside >= len(zb) // 2))


def table_b1_zeros() -> np.ndarray:
    """Zeros of B(z) of the ten Table B.1 models (the ten one-shot tests), ZOH at h = 0.2 s, delay left out."""
    from ...ident.discretize import zoh
    out = []
    for d in ref.load("B.1").as_dicts():
        den = [1.0] + [d[f"a_{i}"] for i in range(1, d["n"] + 1)]
        num = [d[f"b_{i}"] for i in range(1, 4) if d[f"b_{i}"] is not None]
        numz, _, _ = zoh(num, den, 0.2)
        out += list(np.roots(numz))
    return np.array(out)


@evidence_for("E6.16")
def evidence_wn_trend() -> Evidence:
    """Sec 6.2: 'the natural frequency increased with increasing engine speed' vs Tables 6.10/6.11."""
    w10 = ref.load("6.10").column("omega_n")
    w9 = [math.sqrt(a2) for a2 in ref.load("6.9").column("a_2")]
    vals = (("printed Table 6.10 wn (1200 -> 2200 rpm)", tuple(w10)), ("sqrt(a2) of Table 6.9", tuple(w9)))
    return Evidence("natural frequency over the speed bands", vals,
                    "both systems' natural frequency falls with speed (2.07 -> 2.00, 2.66 -> 2.45).",
                    bool(w10[-1] < w10[0] and w9[-1] < w9[0]))


@evidence_for("E6.18")
def evidence_text_bhp_se() -> Evidence:
    """l. 1383: 'mean BHP SE 6.51' vs Table 6.12 (6.5) and the B.4 mean."""
    b4 = float(np.mean(ref.load("B.4").column("bhp_fully_adaptive")))
    vals = (("printed in the text", ref.claim("adaptive_bhp_se")),
            ("printed Table 6.12", ref.load("6.12").row(variable="bhp", statistic="SE")["mean"]),
            ("mean of Table B.4", b4))
    return Evidence("fully adaptive BHP SE", vals, "6.51 is neither 6.5 nor 6.553.",
                    bool(abs(b4 - ref.claim("adaptive_bhp_se")) > 0.02))


@evidence_for("E6.19")
def evidence_table_6_13_sds() -> Evidence:
    """Table 6.13's sd of torque and BHP m equal Table 6.6's (copy error?)."""
    a = [ref.load("6.13").row(variable=v, statistic="m")["sd"] for v in ("torque", "bhp")]
    b = [ref.load("6.6").row(variable=v, statistic="m")["sd"] for v in ("torque", "bhp")]
    return Evidence("standard deviations of m", (("printed Table 6.13", tuple(a)), ("printed Table 6.6", tuple(b))),
                    "identical to four digits in two independent test series; cannot be checked.", bool(a == b))


@evidence_for("E6.21")
def evidence_eq_6_9_t2() -> Evidence:
    """Eq 6.9: t2 = a^2 t0 for every plant, so the printed t0 fixes t2; and Eqs 6.3-6.9 tested jointly."""
    from ..ch5_controller_design import joint_fit_6_1
    fit = joint_fit_6_1()
    t = ref.equation("6.9")["num"]
    lo, hi = fit["t2_range"]
    r = fit["r"]
    others = [v for k, v in r.items() if not (k[1] == "6.9" and k[3] == 2)]
    vals = (("printed T (Eq 6.9)", tuple(t)), ("a = exp(-0.2/0.30)", fit["a"]), ("a^2", fit["a"] ** 2),
            ("designed t2/t0 (any plant)", fit["t2_ratio"]), ("t2 allowed by t0 = 1.635 +- 0.0005", (lo, hi)),
            ("coefficients of Eqs 6.3-6.9 but t2 within half a unit at one plant", f"{sum(v <= 1.001 for v in others)} "
                                                                                    f"of {len(others)}"),
            ("largest misfit of those [half units]", max(others)))
    holds = bool(abs(fit["t2_ratio"] - fit["a"] ** 2) < 1e-9 and not lo - ref.half_unit(t[2]) <= t[2] <= hi
                 + ref.half_unit(t[2]) and max(others) <= 1.001)
    return Evidence("Eq 6.9's t2 against t0", vals,
                    "T = t0 (z - a)^2 whatever the plant, so t0 = 1.635 needs t2 = 0.431; one plant inside the "
                    "rounding of Eq 6.1 gives the other 14 coefficients of Eqs 6.3-6.9 together, so 0.430 is a "
                    "misprint (or t2 was rounded from another t0).", holds)
