"""Evidence of the errata of Chapter 4 (parameter estimation): one function per erratum, registered with
:func:`~tuken.reproduce.errata.catalogue.evidence_for`."""
from __future__ import annotations

import numpy as np

from ... import reference as ref
from ._helpers import _case_polys, _hu
from .catalogue import Evidence, evidence_for

__all__ = ["evidence_pmf_noise", "evidence_cmi_zero_row", "evidence_table_4_3_sse", "evidence_delay_grid",
           "evidence_eq_4_25"]


@evidence_for("E4.1")
def evidence_pmf_noise() -> Evidence:
    """Sec 4.2 'PMF is immune to zero-mean noise' vs Table 4.2 and a seeded run (N = 2000, seed 0)."""
    from ...ident import table_4_2_experiment
    t = ref.load("4.2")
    b0, b80 = t.row(method="CMI", NSR=0)["b_1"], t.row(method="CMI", NSR=80)["b_1"]
    run = table_4_2_experiment(80, n_samples=2000, seed=0, methods=("pmf", "srivc"))
    truth = float(run.truth[2])
    vals = (("printed CMI b1 at 0 % NSR [1e-3]", b0), ("printed CMI b1 at 80 % NSR [1e-3]", b80),
            ("printed change [%]", 100 * (b80 / b0 - 1)),
            ("true b1 [1e-3]", 1e3 * truth), ("PMF least squares b1 at 80 % [1e-3]", 1e3 * run.estimates["pmf"][2]),
            ("SRIVC b1 at 80 % [1e-3]", 1e3 * run.estimates["srivc"][2]))
    holds = bool(b80 / b0 < 0.85 and run.estimates["pmf"][2] < 0.5 * truth)
    return Evidence("PMF least squares under white output noise (Table 4.2 set-up)", vals,
                    "the printed table itself loses 22 % of b1 at 80 % NSR, and PMF least squares is an "
                    "equation-error estimator with an asymptotic bias; only an instrumental-variable "
                    "version (SRIVC) stays unbiased.", holds)


@evidence_for("E4.2")
def evidence_cmi_zero_row() -> Evidence:
    """Table 4.2 CMI 0 % row equals Eq 4.20 exactly; the listing's ZOH filters do not give that."""
    from ...ident import table_4_2_experiment
    run = table_4_2_experiment(0, n_samples=2000, seed=0, methods=("pmf-zoh", "pmf"))
    row = ref.load("4.2").row(method="CMI", NSR=0)
    zoh, foh = run.estimates["pmf-zoh"], run.estimates["pmf"]
    vals = (("printed CMI 0 % a1", row["a_1"]), ("printed CMI 0 % b1 [1e-3]", row["b_1"]),
            ("ZOH filters (listing) a1", zoh[0]), ("ZOH filters (listing) b1 [1e-3]", 1e3 * zoh[2]),
            ("FOH filters a1", foh[0]), ("FOH filters b1 [1e-3]", 1e3 * foh[2]))
    holds = bool(abs(zoh[2] * 1e3 - row["b_1"]) > 10 * _hu(row["b_1"]) and abs(foh[2] * 1e3 - row["b_1"]) <= 3 * _hu(row["b_1"]))
    return Evidence("Table 4.2, noise-free row", vals,
                    "the exact row is what FOH (or SRIVC) gives; the listing's ZOH output filters are 3 % low "
                    "on b1 even without noise, so the printed row was not produced with them.", holds)


@evidence_for("E4.4")
def evidence_table_4_3_sse() -> Evidence:
    """Tables 4.2 vs 4.3: SSE for comparable parameter errors (printed data only)."""
    t2, t3 = ref.load("4.2"), ref.load("4.3")
    r2 = t2.row(method="CMI", NSR=50)
    rows3 = [d for d in t3.as_dicts() if d["NSR"] == 50]
    true = t2.row(method="CMI", NSR=0)
    err2 = abs(r2["b_1"] / true["b_1"] - 1)
    sse3 = [d["SSE"] for d in rows3]
    err3 = [abs(d["b_1"] / true["b_1"] - 1) for d in rows3]
    cmi = [d["SSE"] for d in t2.where(method="CMI")]
    vals = (("printed Table 4.2 CMI 50 %: b1 error [%]", 100 * err2), ("printed Table 4.2 CMI 50 %: SSE", r2["SSE"]),
            ("printed Table 4.3 50 %: b1 errors [%]", tuple(100 * np.array(err3))), ("printed Table 4.3 50 %: SSE", tuple(sse3)),
            ("SSE ratio 4.3 / 4.2 (min)", min(sse3) / r2["SSE"]),
            ("printed Table 4.3, noisy rows: SSE min, max", (min(d["SSE"] for d in t3.as_dicts() if d["NSR"]),
                                                             max(t3.column("SSE")))),
            ("printed Table 4.2, CMI rows: SSE min, max", (min(cmi), max(cmi))))
    holds = bool(min(sse3) / r2["SSE"] > 10)
    return Evidence("Table 4.3 vs Table 4.2 SSE", vals,
                    "for parameter errors of the same size the SSEs differ by 10-1000x: the two tables cannot "
                    "share one SSE definition and record length, and neither is stated.", holds)


@evidence_for("E4.5")
def evidence_delay_grid() -> Evidence:
    """Sec 4.4.1 (30 delays 'between 0 and 0.6 s') vs the listing's grid T_d = k h, k = 1..30."""
    from ...ident import identify_step, step_record
    d = ref.load("6.1").row(case=2)
    num, den = _case_polys(d)
    y = step_record(num, den, d["T_f"], amplitude=100, noise_std=0.0)
    res = identify_step(y, 100, models=(2,), method="pmf-1991", refine_delay=False)
    g = np.asarray(res.delay_grid_s, float)
    vals = (("grid points", len(g)), ("first delay [s]", g[0]), ("last delay [s]", g[-1]),
            ("zero delay on the grid", bool(np.any(np.isclose(g, 0.0)))))
    holds = bool(len(g) == 30 and np.isclose(g[0], 0.02) and np.isclose(g[-1], 0.60))
    return Evidence("the one-shot delay grid of parest/tmodel* (tuken.ident, method 'pmf-1991')", vals,
                    "the listing searches 0.02-0.60 s in 0.02 s steps (no zero delay), and its error window "
                    "250+k..470 shrinks with the delay; the text's J = sum over 250 samples is not what it sums.", holds)


@evidence_for("E4.7")
def evidence_eq_4_25() -> Evidence:
    """Eq 4.25 as printed (``+ a_2`` without ``w``) against Eq 4.19's model, on Eq 4.19's numbers.

    With ``u = 0`` and ``w(0) = w'(0) = 0`` the printed equation is forced by the constant ``-a_2``
    (``w(t) = -a_2 t^2/2`` for small t, then the response to a step of ``-a_2``); the model of
    Eq 4.19, ``w'' + a_1 w' + a_2 w = b_1 u``, stays at rest.
    """
    from scipy.integrate import solve_ivp
    e = ref.equation("4.19")
    a1, a2, b1 = float(e["den"][1]), float(e["den"][2]), float(e["num"][0])
    printed = solve_ivp(lambda t, x: [x[1], -a1 * x[1] - a2], (0.0, 5.0), [0.0, 0.0], rtol=1e-9, atol=1e-12)
    model = solve_ivp(lambda t, x: [x[1], -a1 * x[1] - a2 * x[0]], (0.0, 5.0), [0.0, 0.0], rtol=1e-9, atol=1e-12)
    vals = (("Eq 4.19: a1, a2, b1", (a1, a2, b1)), ("printed Eq 4.25, u = 0: w(5 s)", float(printed.y[0, -1])),
            ("with a2 w, u = 0: w(5 s)", float(model.y[0, -1])),
            ("static gain of Eq 4.19 (b1/a2)", b1 / a2))
    holds = bool(abs(printed.y[0, -1]) > 1.0 and abs(model.y[0, -1]) < 1e-9)
    return Evidence("Eq 4.25 with the numbers of Eq 4.19", vals,
                    "as printed the equation moves without input (a constant -a2 drives it); with a2 w it is "
                    "the model of Eq 4.19, whose moments Eq 4.27 takes (a2 M_k[w]).", holds)
