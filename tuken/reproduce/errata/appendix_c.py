"""Evidence of the errata of Appendix C (the Fortran listings): one function per erratum, registered with
:func:`~tuken.reproduce.errata.catalogue.evidence_for`."""
from __future__ import annotations

import numpy as np

from .catalogue import Evidence, evidence_for

__all__ = ['evidence_forget_index', 'evidence_convert_zeta_one', 'evidence_start_count', 'evidence_tustin55',
           'evidence_as2_digits', 'evidence_filter_digits',
           'evidence_engine_parentheses']


@evidence_for("EC.1")
def evidence_forget_index() -> Evidence:
    """forget reads rud's column-packed U with row-packed indexing (tuken.ident.forget_listing)."""
    from ...ident import UDRLS, forget_listing
    rng = np.random.default_rng(0)
    out = []
    for n in (2, 4):
        est = UDRLS(n, p0=10.0)
        for _ in range(12):
            est.update(rng.normal(size=n), rng.normal())
        phi = rng.normal(size=n)
        diag, ofdiag = est.packed()
        _, w_listing = forget_listing(phi, est.theta, diag, ofdiag)
        w = float(phi @ est.P @ phi)
        out.append((n, w, float(w_listing)))
    vals = tuple((f"n = {n}: phi' P phi, listing's w", (w, wl)) for n, w, wl in out)
    ok = abs(out[0][1] - out[0][2]) < 1e-9 * out[0][1] and abs(out[1][1] - out[1][2]) > 1e-3 * out[1][1]
    return Evidence("forget's w = phi' P phi after 12 seeded rud updates (seed 0)", vals,
                    "correct for n <= 2, wrong for the four-parameter MISO estimator of ENGINE (U14 and U23 are "
                    "read in each other's place).", bool(ok))


@evidence_for("EC.6")
def evidence_convert_zeta_one() -> Evidence:
    """convert1/convert2 divide by zero at zeta = 1; tuken.ident.convert_listing falls back to exact ZOH."""
    from ...ident import convert_listing, zoh
    theta = [2.0, 1.0, 1.0]     # s^2 + 2 s + 1: zeta = 1 exactly, model 2 [a1, a2, b1]
    bz, az = convert_listing(theta, 2, h=0.2)
    num, den, _ = zoh([1.0], [1.0, 2.0, 1.0], 0.2)
    near = convert_listing([2.0, 1.0 - 1e-6, 1.0], 2, h=0.2)
    vals = (("listing formula at zeta = 1", "b - a = 0 in a denominator"), ("tuken B(z)", tuple(bz)),
            ("exact ZOH B(z)", tuple(np.trim_zeros(np.atleast_1d(np.squeeze(num)), "f"))),
            ("listing formula at zeta = 1 - 5e-7: B(z)", tuple(near[0])))
    ok = np.allclose(bz, np.trim_zeros(np.atleast_1d(np.squeeze(num)), "f"), atol=1e-6)
    return Evidence("discretising a critically damped model", vals,
                    "the closed form is singular at zeta = 1; tuken returns the exact ZOH there.", bool(ok))


@evidence_for("EC.12")
def evidence_start_count() -> Evidence:
    """START's hard-coded speed reference 2168 vs ONESHOT's formula 1.808925 * 1200."""
    from ...plant.blocks import speed_from_reference_count, speed_reference_count
    vals = (("count for 1200 rpm (formula)", speed_reference_count(1200)),
            ("rpm of START's count 2168", speed_from_reference_count(2168)))
    return Evidence("START's speed reference", vals, "a 1.5 rpm offset from the 1200 rpm idle of the text.",
                    bool(speed_reference_count(1200) != 2168))


@evidence_for("EC.5")
def evidence_tustin55() -> Evidence:
    """tustin55's cb3 line lost its operator; tuken.ident.tustin agrees with python-control."""
    import control

    from ...ident import tustin
    num, den = [1.0, 3.0, 2.0, 1.0, 0.5], [1.0, 4.0, 6.0, 4.0, 1.0, 0.2]
    b, a = tustin(num, den, 0.2)
    ref_tf = control.c2d(control.tf(num, den), 0.2, method="tustin")
    rb, ra = np.squeeze(ref_tf.num[0][0]), np.squeeze(ref_tf.den[0][0])
    err = float(max(np.max(np.abs(np.asarray(b) / a[0] - rb / ra[0])), np.max(np.abs(np.asarray(a) / a[0] - ra / ra[0]))))
    return Evidence("fifth-order Tustin transform", (("max coefficient difference vs python-control", err),),
                    "the generic transform replaces the six hand-expanded tustin* routines.", bool(err < 1e-9))


@evidence_for("EC.19")
def evidence_as2_digits() -> Evidence:
    """The listing's as2 against the exact zero-order hold of 1/(s + 1)^2 at h = 0.02 s."""
    from ...ident import poisson_filter_coefficients
    from ..ch4_parameter_estimation import LISTING_FILTER_TEXT
    h = 0.02
    bank = poisson_filter_coefficients(h=h, lam=1.0, order=3, hold="zoh")
    exact = float(bank.den[1][2])
    printed = LISTING_FILTER_TEXT["as2"]
    exact_text = f"{exact:.16f}"
    vals = (("sampling period h (s)", h), ("last five digits as printed", int(printed[-5:])),
            ("last five digits, exact", int(exact_text[-5:])),
            ("leading digits that agree", next(i for i, (a, b) in enumerate(zip(printed[2:], exact_text[2:]))
                                               if a != b)),
            ("relative error", abs(float(printed) / exact - 1)))
    holds = bool(printed[:-5] == exact_text[:-5] and printed[-5:] == exact_text[-5] + exact_text[-5:-1])
    return Evidence("as2 of tmodel4-tmodel6 against the exact zero-order hold", vals,
                    "the exact digits with one typed twice and the last one lost.", holds)


@evidence_for("EC.20")
def evidence_filter_digits() -> Evidence:
    """The listing's third- and fourth-order Poisson filter numerators against the exact zero-order hold."""
    from ...ident import poisson_filter_coefficients
    from ..ch4_parameter_estimation import LISTING_FILTER_TEXT
    bank = poisson_filter_coefficients(h=0.02, lam=1.0, order=3, hold="zoh")
    names = {2: ("bt1", "bt2", "bt3"), 3: ("bfo1", "bfo2", "bfo3", "bfo4")}
    vals, correct = [("sampling period h (s)", 0.02)], []
    for k, group in names.items():
        for i, n in enumerate(group):
            exact = float(bank.num[k][i + 1])
            rel = abs(float(LISTING_FILTER_TEXT[n]) / exact - 1)
            digits = int(np.floor(-np.log10(rel)))        # significant digits that agree
            correct.append(digits)
            vals.append((f"{n}: relative error", rel))
    vals.append(("fewest correct significant digits", min(correct)))
    vals.append(("most correct significant digits", max(correct)))
    holds = bool(max(correct) < 13)
    return Evidence("bt1-bt3 and bfo1-bfo4 against the exact zero-order hold of 1/(s + 1)^3 and 1/(s + 1)^4", tuple(vals),
                    "typed to 15 digits but right to fewer; harmless to the filters.", holds)


@evidence_for("EC.21")
def evidence_engine_parentheses() -> Evidence:
    """ENGINE's two damping-ratio tests, as the listing prints them: parentheses opened and closed."""
    from ... import reference
    vals, extra = [], []
    for name, test in (("listing.engine_damping_min", "< 0.7"), ("listing.engine_damping_max", "> 1.2")):
        text = reference.claims()[name]["text"]
        opened, closed = text.count("("), text.count(")")
        extra.append(closed - opened)
        vals += [(f"test {test}: parentheses opened", opened), (f"test {test}: closed", closed)]
    return Evidence("ENGINE's damping-ratio tests (theta(1)/(2 sqrt(theta(2))) against 0.7 and 1.2)", tuple(vals),
                    "each line closes one parenthesis more than it opens; a Fortran compiler rejects it, so the "
                    "program that ran had them balanced.", bool(extra == [1, 1]))
