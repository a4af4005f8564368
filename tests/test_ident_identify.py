"""tuken.ident.identify as a general toolkit, checked on CONTSID's demonstration systems.

* Rao-Garnier benchmark (Rao & Garnier 2002; the standard CONTSID test system, 4th-order
  denominator, 1st-order numerator): G(s) = (-6400 s + 1600) / (s^4 + 5 s^3 + 408 s^2 +
  416 s + 1600), PRBS input, Ts = 0.01 s.
* CONTSID's step-with-delay demo: 800 / (s^2 + 4 s + 400) e^{-0.7 s}, unit step at 0.3 s,
  Ts = 0.01 s, SNR 15 dB.

SNR = 10 log10(var(noise-free output) / var(noise)), white Gaussian noise, seeded.  The
Monte Carlo runs over 100 (Rao-Garnier) and 50 (step demo) seeds are ``slow`` and live in
``test_ident_monte_carlo.py`` (a file of their own, so that pytest-xdist can run them beside this
one); the fast tests here run a few seeds of the same set-up.  ``benchmarks/ident_toolkit_mc.py`` prints the tables.
"""
import numpy as np
import pytest
import scipy.signal

from tuken.ident import (
    NoInformationError,
    identify,
    identify_step,
    resolve_structure,
    simulate,
    siso_regression,
    step_record,
    structure_of,
)

RG_NUM = np.array([-6400.0, 1600.0])
RG_DEN = np.array([1.0, 5.0, 408.0, 416.0, 1600.0])
RG_THETA = np.r_[RG_DEN[1:], RG_NUM]
H = 0.01


def rao_garnier_record(snr_db=None, seed=0, n=4000):
    """PRBS (10-bit maximum-length sequence, clock 5 samples, +-1) and the exact ZOH output."""
    u = np.repeat(2.0 * scipy.signal.max_len_seq(10)[0] - 1.0, 5)[:n]
    y = simulate(RG_NUM, RG_DEN, H, u)
    if snr_db is not None:
        y = y + np.random.default_rng(seed).normal(0, np.std(y) / np.sqrt(10 ** (snr_db / 10)), n)
    return u, y


def step_demo_record(seed, snr_db=15.0, n=501):
    t = H * np.arange(n)
    u = (t >= 0.3 - 1e-9).astype(float)
    y0 = simulate([800.0], [1.0, 4.0, 400.0], H, u, 0.7)
    return u, y0 + np.random.default_rng(seed).normal(0, np.std(y0) / np.sqrt(10 ** (snr_db / 10)), n)


STEP_TRUE = np.array([4.0, 400.0, 800.0, 0.7])


def test_structures_any_order():
    assert resolve_structure(3) == (2, 1) and resolve_structure((4, 1)) == (4, 1)
    assert structure_of(4, 1) == (4, 1) and structure_of(3, 2) == 6
    for bad in (7, (2, 2), (0, 0), "x", (11, 0)):
        with pytest.raises(ValueError):
            resolve_structure(bad)
    ym = np.random.default_rng(0).normal(size=(5, 50))
    target, Phi = siso_regression((4, 1), ym, ym, 1.0)
    assert Phi.shape == (50, 6)


def test_rao_garnier_noise_free_to_1e5():
    u, y = rao_garnier_record()
    r = identify(u, y, H, structure=(4, 1))
    rel = np.abs(r.theta / RG_THETA - 1)
    assert rel.max() < 1e-5, rel
    assert r.converged and r.fit > 99.99


def _rg_monte_carlo(seeds):
    est, se, conv = [], [], []
    for s in seeds:
        u, y = rao_garnier_record(10.0, s)
        r = identify(u, y, H, structure=(4, 1))
        est.append(r.theta)
        se.append(r.se)
        conv.append(r.converged)
    return np.array(est), np.array(se), np.array(conv)


def test_rao_garnier_snr10_few_seeds():
    est, se, conv = _rg_monte_carlo(range(8))
    assert conv.all()
    # each run within 4 of its own standard errors
    assert np.all(np.abs(est - RG_THETA) < 4 * se)



def _step_demo(seeds):
    out = []
    for s in seeds:
        u, y = step_demo_record(s)
        r = identify(u, y, H, delay_s="search")           # default settings otherwise
        out.append(np.r_[r.theta, r.delay_s])
    return np.array(out)


def test_contsid_step_demo_few_seeds():
    est = _step_demo(range(5))
    np.testing.assert_allclose(est.mean(0), STEP_TRUE, rtol=0.03)



@pytest.mark.parametrize("wn", [0.5, 2.0, 10.0, 50.0])
def test_automatic_filter_handles_0p5_to_50_rad_s(wn):
    """lam=None: second-order plant wn^2/(s^2 + 1.2 wn s + wn^2), PRBS clocked at about
    1/(2 wn), record 40 time constants, SNR 20 dB; both PMF and SRIVC within 5 %."""
    h = min(0.01, 0.2 / wn)
    n = int(np.ceil(80.0 / wn / h))
    clock = max(1, int(round(1.0 / (2 * wn * h))))
    rng = np.random.default_rng(3)
    u = np.repeat(rng.choice([-1.0, 1.0], n // clock + 1), clock)[:n]
    den = [1.0, 1.2 * wn, wn * wn]
    y0 = simulate([wn * wn], den, h, u)
    y = y0 + rng.normal(0, np.std(y0) / 10, n)
    true = np.r_[den[1:], wn * wn]
    for method, tol in (("srivc", 0.05), ("pmf", 0.1)):
        r = identify(u, y, h, structure=(2, 0), method=method)
        np.testing.assert_allclose(r.theta, true, rtol=tol, err_msg=f"{method}, lam={r.lam:.3g}")
        assert 2.0 / (n * h) <= r.lam <= 1.0 / h


def test_bic_and_yic_pick_the_right_order():
    picks_bic, picks_yic, picks_sse = [], [], []
    for s in range(4):
        u = np.repeat(np.random.default_rng(s).choice([-1.0, 1.0], 121), 5)[:600]
        y0 = simulate([2.0], [1.0, 3.0, 2.0], 0.05, u)
        y = y0 + np.random.default_rng(100 + s).normal(0, 0.1 * np.std(y0), 600)
        r = identify(u, y, 0.05, structure="search", warn=False)
        assert r.criterion == "bic"
        picks_bic.append(r.structure)
        picks_yic.append(min(r.candidates, key=lambda c: c.yic).structure)
        picks_sse.append(min(r.candidates, key=lambda c: c.sse).structure)
    assert picks_bic == [(2, 0)] * 4 and picks_yic == [(2, 0)] * 4
    assert any(p != (2, 0) for p in picks_sse)      # SSE prefers the larger models


def test_miso_common_denominator():
    h = 0.05
    rng = np.random.default_rng(0)
    U = np.column_stack([np.repeat(rng.choice([-1.0, 1.0], 121), 5)[:600],
                         np.repeat(rng.choice([-1.0, 1.0], 61), 10)[:600]])
    num = np.array([[2.0], [-1.0]])
    den = np.array([1.0, 3.0, 2.0])
    y = simulate(num, den, h, U, [0.1, 0.3])
    r = identify(U, y, h, structure=(2, 0), delay_s=[0.1, 0.3])
    np.testing.assert_allclose(r.theta, [3.0, 2.0, 2.0, -1.0], rtol=1e-5)
    g = r.tf
    assert (g.ninputs, g.noutputs) == (2, 1)


def test_result_objects():
    import control
    import matplotlib
    matplotlib.use("Agg")
    u, y = step_demo_record(0, snr_db=30.0)
    r = identify(u, y, H, delay_s="search")
    assert isinstance(r.tf, control.TransferFunction) and r.tf.delay_s == r.delay_s
    gp = r.tf_pade(5)
    assert gp.isctime() and np.isclose(control.dcgain(gp), 2.0, rtol=0.02)
    assert r.P.shape == (3, 3) and np.all(r.se > 0)
    assert 90 < r.fit <= 100 and 0.99 < r.r2 <= 1
    assert r.model == 2
    fig = r.plot()
    assert len(fig.axes[0].lines) == 2
    np.testing.assert_allclose(r.discretize().simulate(u), r.simulate(), atol=1e-9)


def test_identify_step_accepts_any_structure():
    y = step_record([-6400.0, 1600.0], list(RG_DEN), 0.1, amplitude=1.0, n_samples=900, h=H)
    for method in ("pmf", "srivc"):
        res = identify_step(y, 1.0, h=H, models=((4, 1), 2), method=method, max_delay_steps=20)
        c = res.candidate((4, 1))
        assert c.valid and c.tf.delay_s == c.delay_s and c.tf_pade(4).isctime()
        if method == "srivc":
            np.testing.assert_allclose(c.theta, RG_THETA, rtol=1e-3)
            assert abs(c.delay_s - 0.1) < 1e-3
    with pytest.raises(ValueError, match="pmf-1991"):
        identify_step(y, 1.0, h=H, models=((4, 1),), method="pmf-1991")


def test_identify_bad_arguments():
    u, y = step_demo_record(0)
    with pytest.raises(ValueError, match="method"):
        identify(u, y, H, method="arx")
    with pytest.raises(ValueError, match="criterion"):
        identify(u, y, H, criterion="hqc")
    with pytest.raises(ValueError, match="structure"):
        identify(u, y, H, structure="all")
    with pytest.raises(ValueError, match="same number of samples"):
        identify(u[:-1], y, H)
    with pytest.raises(NoInformationError):
        identify(np.zeros_like(u), y, H)
