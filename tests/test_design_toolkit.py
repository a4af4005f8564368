"""tuken.design with python-control objects in and out, one ZOH, margins against python-control.

Reference: K. J. Astrom and B. Wittenmark, *Adaptive Control*, 2nd ed., Addison-Wesley 1995,
Section 3.2, Examples 3.1 (cancellation of the process zero) and 3.2 (no cancellation):
G(s) = 1/(s(s+1)), h = 0.5 s, desired closed loop omega = 1 rad/s, zeta = 0.7.  The book's
printed (4-digit) numbers used here: the sampled process
B = b0 q + b1, A = q^2 + a1 q + a2 with b0 = 0.1065, b1 = 0.0902, a1 = -1.6065, a2 = 0.6065, and
the desired Am = q^2 + am1 q + am2 with am1 = -1.3205, am2 = 0.4966.  The controllers are
checked against the book's design equations solved here by hand from those printed numbers
(Example 3.1: r1 = b1/b0, s0 = (am1 - a1)/b0, s1 = (am2 - a2)/b0, t0 = (1 + am1 + am2)/b0;
Example 3.2: observer Ao = q, the 3 x 3 Diophantine system below, t0 = Am(1)/B(1)).
"""
import control
import numpy as np
import pytest

from tuken.design import feedforward, pole_placement, second_order_poles, tustin
from tuken.design import zoh as design_zoh
from tuken.ident import discretize, identify, simulate

AW_PRINTED = {"b0": 0.1065, "b1": 0.0902, "a1": -1.6065, "a2": 0.6065, "am1": -1.3205, "am2": 0.4966}
G_AW = control.tf([1.0], [1.0, 1.0, 0.0])
AM_AW = second_order_poles(0.5, 0.7, 1.0)


def test_aw_sampled_process_and_desired_model_match_the_book():
    d = pole_placement(G_AW, h=0.5, am=AM_AW, integrator=False, cancel_zeros=True, observer=0.0)
    p = AW_PRINTED
    np.testing.assert_allclose(d.b, [p["b0"], p["b1"]], atol=6e-5)
    np.testing.assert_allclose(d.a, [1.0, p["a1"], p["a2"]], atol=6e-5)
    np.testing.assert_allclose(d.Am, [1.0, p["am1"], p["am2"]], atol=6e-5)


def test_aw_example_3_1_cancellation():
    p = AW_PRINTED
    d = pole_placement(G_AW, h=0.5, am=AM_AW, integrator=False, cancel_zeros=True, observer=0.0)
    ref_R = [1.0, p["b1"] / p["b0"]]
    ref_S = [(p["am1"] - p["a1"]) / p["b0"], (p["am2"] - p["a2"]) / p["b0"]]
    ref_T = [(1 + p["am1"] + p["am2"]) / p["b0"], 0.0]
    # 4-digit printed inputs: the book's equations give the controller to about 1e-3
    np.testing.assert_allclose(d.R, ref_R, atol=2e-3)
    np.testing.assert_allclose(d.S, ref_S, atol=3e-3)
    np.testing.assert_allclose(d.T, ref_T, atol=3e-3)
    assert d.implementable
    # closed loop Bm/Am with Bm = Am(1) q^0 ... : y/r = t0 b0 / Am
    cl = control.minreal(d.closed_loop_tf, verbose=False)
    np.testing.assert_allclose(np.sort(cl.poles().real), np.sort(np.roots(AM_AW).real), atol=1e-6)
    assert control.dcgain(d.closed_loop_tf) == pytest.approx(1.0, abs=1e-9)


def test_aw_example_3_2_no_cancellation():
    p = AW_PRINTED
    d = pole_placement(G_AW, h=0.5, am=AM_AW, integrator=False, cancel_zeros=False, observer=0.0)
    b0, b1, a1, a2, am1, am2 = (p[k] for k in ("b0", "b1", "a1", "a2", "am1", "am2"))
    # (q^2 + a1 q + a2)(q + r1) + (b0 q + b1)(s0 q + s1) = q (q^2 + am1 q + am2)
    M = np.array([[1.0, b0, 0.0], [a1, b1, b0], [a2, 0.0, b1]])
    r1, s0, s1 = np.linalg.solve(M, [am1 - a1, am2 - a2, 0.0])
    t0 = (1 + am1 + am2) / (b0 + b1)
    np.testing.assert_allclose(d.R, [1.0, r1], atol=2e-3)
    np.testing.assert_allclose(d.S, [s0, s1], atol=5e-3)
    np.testing.assert_allclose(d.T, [t0, 0.0], atol=2e-3)
    np.testing.assert_allclose(d.Ao, [1.0, 0.0])
    # closed loop B T/(A R + B S) = t0 B/Am: the process zero stays
    cl = control.minreal(d.closed_loop_tf, verbose=False)
    np.testing.assert_allclose(cl.zeros().real, [-d.b[1] / d.b[0]], rtol=1e-6)
    assert control.dcgain(cl) == pytest.approx(1.0, abs=1e-9)


def test_tf_inputs_equal_array_inputs_and_tf_outputs():
    Gz = control.sample_system(G_AW, 0.5, method="zoh")
    d_tf = pole_placement(Gz, am=AM_AW, integrator=True, cancel_zeros=False)
    b, a = design_zoh([1.0], [1.0, 1.0, 0.0], 0.5)
    d_ar = pole_placement(b, a, 0.5, am=AM_AW, integrator=True, cancel_zeros=False)
    for x, y in ((d_tf.R, d_ar.R), (d_tf.S, d_ar.S), (d_tf.T, d_ar.T)):
        np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-12)
    ff, fb = d_tf.controller_tf
    assert ff.dt == 0.5 and fb.dt == 0.5
    S, Tc = d_tf.sensitivity_tf, d_tf.complementary_sensitivity_tf
    w = np.exp(1j * np.linspace(0.01, 3.1, 50))
    np.testing.assert_allclose(S(w) + Tc(w), 1.0, atol=1e-9)
    assert abs(control.dcgain(S)) < 1e-9            # integrator: no static error
    with pytest.raises(ValueError, match="needs the sampling period"):
        pole_placement(G_AW, am=AM_AW)
    with pytest.raises(TypeError):
        pole_placement(G_AW, [1, 2], 0.5)


def test_continuous_tf_with_delay_from_identify():
    h = 0.05
    u = np.sign(np.sin(0.5 * np.arange(600) * h))
    y = simulate([2.0], [1.0, 3.0, 2.0], h, u, 0.2)
    g = identify(u, y, h, structure=(2, 0), delay_s=0.2).tf
    assert g.delay_s == 0.2
    d = pole_placement(g, h=h, tau=0.5)
    assert len(d.a) - 1 == 2 + 4                    # 4 delay samples folded into A
    assert d.implementable


@pytest.mark.parametrize("seed", range(6))
def test_one_zoh_agrees_with_control_sample_system(seed):
    rng = np.random.default_rng(seed)
    n = rng.integers(1, 5)
    poles = -rng.uniform(0.3, 8.0, n)
    den = np.real(np.poly(poles))
    num = rng.normal(size=rng.integers(1, n + 1))
    h = rng.uniform(0.01, 0.5)
    ref = control.sample_system(control.tf(num, den), h, method="zoh")
    refn, refd = np.asarray(ref.num[0][0], float), np.asarray(ref.den[0][0], float)
    refn, refd = refn / refd[0], refd / refd[0]
    dm = discretize(num, den, h)
    b, a = design_zoh(num, den, h)
    np.testing.assert_allclose(a, refd, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(dm.den, refd, rtol=1e-8, atol=1e-10)
    k = len(refn) - len(b)
    np.testing.assert_allclose(b, refn[k:], rtol=1e-6, atol=1e-10 * np.abs(refn).max())
    np.testing.assert_allclose(refn[:k], 0.0, atol=1e-10 * np.abs(refn).max())
    # Tustin against python-control's bilinear
    reft = control.sample_system(control.tf(num, den), h, method="tustin")
    bt, at = tustin(num, den, h)
    rtn, rtd = np.asarray(reft.num[0][0], float), np.asarray(reft.den[0][0], float)
    np.testing.assert_allclose(at, rtd / rtd[0], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(bt[len(bt) - len(rtn):], rtn / rtd[0], rtol=1e-6, atol=1e-10)


@pytest.mark.parametrize("tau,integrator", [(0.25, True), (0.5, True), (0.3, False)])
def test_report_margins_agree_with_control_stability_margins(tau, integrator):
    b, a = design_zoh([5.5], [1.0, 3.76, 4.34], 0.02)
    d = pole_placement(b, a, 0.02, tau=tau, integrator=integrator)
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(d.loop_tf)
    m = d.report.margins
    assert m["stability_margin"] == pytest.approx(sm, rel=1e-9)
    # the report's own frequency-grid values
    assert d.report.modulus_margin == pytest.approx(sm, rel=2e-3)
    if np.isfinite(wgc) and wgc > 0:
        # the crossover estimate; the exact discrete-time margin is whole samples (test_design_loop.py)
        assert d.report.delay_margin_continuous == pytest.approx(np.deg2rad(pm) / wgc, rel=2e-3)
        assert d.report.delay_margin <= d.report.delay_margin_continuous + d.report.h


def test_feedforward_accepts_transfer_functions():
    gp = ([5.55], [1.0, 3.76, 4.34])
    gd = ([4.15], [1.0, 3.76, 4.34])
    ref = feedforward(gp, gd, 0.2, delay_p=0.2, delay_d=0.6)
    gpt, gdt = control.tf(*gp), control.tf(*gd)
    gpt.delay_s, gdt.delay_s = 0.2, 0.6
    ff = feedforward(gpt, gdt, 0.2)
    np.testing.assert_allclose(ff.num, ref.num)
    np.testing.assert_allclose(ff.den, ref.den)
    assert ff.delay == ref.delay == 2
    assert isinstance(ff.tf, control.TransferFunction) and ff.tf.dt == 0.2
    d = np.ones(30)
    np.testing.assert_allclose(control.forced_response(ff.tf, U=d).outputs, ff.filter(d), atol=1e-12)
    # discrete models: the exact cancellation
    gpz = control.sample_system(gpt, 0.2)
    gdz = control.sample_system(gdt, 0.2)
    ffz = feedforward(gpz, gdz, 0.2)
    assert ffz.kind == "cancellation"
    np.testing.assert_allclose(control.dcgain(ffz.tf), 4.15 / 5.55, rtol=1e-9)
