"""The design report of the real loop: the discrete-time delay margin against a direct search,
and the closed loop of RST + Smith model around a mismatched plant against python-control."""
import control
import numpy as np
import pytest

from tuken.design import RSTController, pole_placement, simulate_loop, zoh


def _first_unstable_delay_by_python_control(d, k_max=60):
    """Brute force: the smallest extra delay k whose loop L z^-k, closed by python-control, has a
    pole on or outside the unit circle."""
    L = control.tf(np.polymul(d.b, d.S), np.polymul(d.a, d.R), d.h)
    for k in range(0, k_max + 1):
        Lk = L * control.tf([1.0], np.r_[1.0, np.zeros(k)], d.h) if k else L
        if np.max(np.abs(control.poles(control.feedback(Lk, 1)))) >= 1.0:
            return k
    return np.inf


PLANTS = {
    # (continuous num, den, h, tau, cancel_zeros)
    "first order": ([2.0], [1.0, 1.0], 0.1, 0.25, True),
    "lightly damped": ([1.5, 3.0], [1.0, 1.2, 4.0], 0.1, 0.4, True),
    "non-minimum phase": ([-1.0, 1.0], [1.0, 2.0, 1.0], 0.1, 0.3, "stable"),
}


@pytest.mark.parametrize("name", list(PLANTS))
def test_delay_margin_is_the_first_destabilising_whole_sample(name):
    num, den, h, tau, cz = PLANTS[name]
    b, a = zoh(num, den, h)
    d = pole_placement(b, a, h, tau=tau, cancel_zeros=cz)
    rep = d.report
    assert rep.implementable
    k = _first_unstable_delay_by_python_control(d)
    assert 1 <= k < np.inf
    assert rep.destabilising_delay_samples == k
    assert rep.delay_margin == pytest.approx((k - 1) * h)
    assert rep.delay_margin_samples == pytest.approx(k - 1)
    if name == "non-minimum phase":
        # the crossover formula misses z = -1 (|L(-1)| > 1): it claims more than 3 samples
        # where one sample already destabilises the loop
        assert k == 1 and rep.delay_margin_continuous / h > 3.0


def _smith_case():
    h, k = 0.05, 6
    b0, a0 = zoh([2.0], [1.0, 1.0], h)
    d = pole_placement(b0, a0, h, tau=0.25)
    return h, k, b0, a0, d


def _python_control_smith_loop(d, b0, a0, k, true_b, true_a, true_k, path):
    """The Smith loop built from python-control blocks (an independent closed loop)."""
    h = d.h
    zk = control.tf([1.0], np.r_[1.0, np.zeros(k)], h)
    M = control.tf(b0, a0, h)
    deg = len(d.R) - 1
    q = np.r_[1.0, np.zeros(deg)]
    R, S, T = (control.tf(p, q, h) for p in (d.R, d.S, d.T))
    Gp = control.tf(true_b, np.r_[true_a, np.zeros(true_k)], h)
    if path == "feedback":      # R u = T r - S (y_hat + y - z^-k y_hat)
        C = control.feedback(S / R, (1 - zk) * M)
    else:                       # R u = T (r - y + z^-k y_hat) - S y_hat
        C = control.feedback(1 / R, (S - T * zk) * M) * T
    return control.feedback(Gp * C, 1)


@pytest.mark.parametrize("path", ["feedback", "reference"])
def test_mismatched_smith_loop_agrees_with_python_control(path):
    h, k, b0, a0, d = _smith_case()
    ctl = RSTController(d.R, d.S, d.T, smith=(b0, a0, k), mismatch_path=path)
    nominal = ctl.closed_loop((b0, a0, k), h)
    assert nominal.implementable and nominal.spectral_radius < 1
    true = (1.3 * b0, a0, k + 1)                          # gain x1.3, one more sample of delay
    lp = ctl.closed_loop(true, h)
    cl = _python_control_smith_loop(d, b0, a0, k, 1.3 * b0, a0, k + 1, path)
    pc = control.poles(cl)
    # every pole of the report is a pole of python-control's loop and the largest agree
    assert lp.spectral_radius == pytest.approx(np.max(np.abs(pc)), rel=1e-6)
    unstable_pc = np.sort_complex(pc[np.abs(pc) >= 1.0])
    unstable_lp = np.sort_complex(lp.poles[np.abs(lp.poles) >= 1.0])
    np.testing.assert_allclose(unstable_lp, unstable_pc, atol=1e-6)
    # margins of the same loop gain as python-control's
    gm, pm, *_ = control.stability_margins(lp.loop_tf)
    assert lp.margins["gain_margin"] == pytest.approx(gm) and lp.margins["phase_margin"] == pytest.approx(pm)
    # the loop simulated by the toolkit's own controller: bounded exactly when the report says stable
    sim = simulate_loop(RSTController(d.R, d.S, d.T, smith=(b0, a0, k), mismatch_path=path), 1.3 * b0, a0, k + 1,
                        np.ones(600), h=h)
    diverges = not np.all(np.isfinite(sim.y)) or np.max(np.abs(sim.y[-100:])) > 1e3
    assert diverges == (not lp.stable)
    if path == "feedback":
        assert not lp.implementable and "unstable" in lp.reasons[0]
        assert d.report.implementable                     # the nominal report alone says it is fine
    else:
        assert lp.implementable


def test_mismatch_scan_one_call_one_plot():
    import matplotlib
    matplotlib.use("Agg")
    h, k, b0, a0, d = _smith_case()
    ctl = RSTController(d.R, d.S, d.T, smith=(b0, a0, k), mismatch_path="feedback")
    scan = ctl.mismatch_scan(gains=[0.8, 1.0, 1.3], extra_delays=[-1, 0, 1], h=h)
    assert scan.spectral_radius.shape == (3, 3)
    assert scan.stable[1, 1]                              # the nominal plant
    assert not scan.stable[2, 2]                          # gain x1.3, +1 sample
    # each cell is the loop closed_loop() reports
    lp = ctl.closed_loop((0.8 * b0, a0, k - 1), h)
    assert scan.spectral_radius[0, 0] == pytest.approx(lp.spectral_radius)
    fig = scan.plot()
    assert fig.axes
    scan2 = d.mismatch_scan(gains=[1.0, 1.3], extra_delays=[0, 1], smith=(b0, a0, k), mismatch_path="feedback")
    np.testing.assert_allclose(scan2.spectral_radius, scan.spectral_radius[1:, 1:], rtol=1e-12)


def test_closed_loop_takes_python_control_plants():
    h, k, b0, a0, d = _smith_case()
    g = control.tf([2.0 * 1.3], [1.0, 1.0])
    g.delay_s = (k + 1) * h
    lp = d.closed_loop(g, smith=(b0, a0, k), mismatch_path="feedback")
    ref = d.closed_loop((1.3 * b0, a0, k + 1), smith=(b0, a0, k), mismatch_path="feedback")
    assert lp.spectral_radius == pytest.approx(ref.spectral_radius, rel=1e-9)
    lss = d.closed_loop(control.tf2ss(control.tf(b0, a0, h)), smith=(b0, a0, 0))
    assert lss.stable
    with pytest.raises(ValueError, match="plant"):
        d.closed_loop((b0,))


def test_pole_placement_takes_state_space_and_says_what_a_biproper_plant_lacks():
    g = control.tf([2.0], [1.0, 1.0])
    g.delay_s = 0.2
    ss = control.tf2ss(g)
    ss.delay_s = 0.2
    d_tf = pole_placement(g, h=0.1, tau=0.3)
    d_ss = pole_placement(ss, h=0.1, tau=0.3)
    np.testing.assert_allclose(d_ss.R, d_tf.R, rtol=1e-9)
    np.testing.assert_allclose(d_ss.S, d_tf.S, rtol=1e-9)
    with pytest.raises(ValueError, match=r"strictly proper.*deg b = 1 >= deg a = 1.*biproper"):
        pole_placement([1.0, 0.5], [1.0, -0.5], 0.1, tau=0.3)
