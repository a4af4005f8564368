"""Conversion to z: listing convert0-5 vs exact ZOH vs python-control / scipy; delays; Tustin."""
import control
import numpy as np
import pytest
import scipy.signal

from tuken.ident import convert_listing, discretize, listing_roots, sampled_step_response, tustin

CASES = [  # (model, num, den): both damping branches for 2nd order, complex / real for 3rd
    (1, [2.0], [1, 1.5]),
    (2, [3.0], [1, 2.0, 4.0]), (2, [3.0], [1, 5.0, 4.0]),
    (3, [1.0, 3.0], [1, 2.0, 4.0]), (3, [1.0, 3.0], [1, 5.0, 4.0]),
    (4, [6.0], [1, 6, 11, 6]), (4, [5.18], [1, 4.16, 8.24, 5.18]),
    (5, [4.73, 7.0], [1, 4.16, 8.24, 5.18]), (5, [1.0, 2.0], [1, 6, 11, 6]),
    (6, [1.05, 5.07, 23.96], [1, 5.76, 16.94, 18.07]), (6, [1, 2, 5.0], [1, 6, 11, 6]),
]


@pytest.mark.parametrize("model,num,den", CASES)
def test_listing_tables_equal_exact_zoh(model, num, den):
    h = 0.02
    theta = np.concatenate([den[1:], num])
    bz, az = convert_listing(theta, model, h)
    ref = control.sample_system(control.tf(num, den), h, method="zoh")
    rn, rd = np.ravel(ref.num[0][0]), np.ravel(ref.den[0][0])
    np.testing.assert_allclose(np.r_[1.0, az], rd / rd[0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(bz, (rn / rd[0])[-len(bz):], rtol=1e-6, atol=1e-12)
    numd, dend, _ = scipy.signal.cont2discrete((num, den), h, method="zoh")
    ours = discretize(num, den, h)
    np.testing.assert_allclose(ours.den, dend, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ours.num, np.ravel(numd)[-ours.num.size:], rtol=1e-6, atol=1e-12)
    via_listing = discretize(num, den, h, method="listing")
    np.testing.assert_allclose(via_listing.num, ours.num, rtol=1e-6, atol=1e-12)


def test_listing_roots_factorisation():
    for b, c, d in [(4.16, 8.24, 5.18), (6, 11, 6), (20.22, 71.87, 85.45)]:
        p1, p2, p3 = listing_roots(b, c, d)
        np.testing.assert_allclose(np.polymul([1, p1], [1, p2, p3]), [1, b, c, d], rtol=1e-9)


def test_table_6_2_case_5_poles_from_printed_parameters():
    """Printed Table 6.1 case 5 parameters vs printed Table 6.2 poles (finding F-T62).

    The real pole and the zero agree within the rounding of the printed parameters,
    the complex pair does not: -1.563 +/- 1.601j from Table 6.1 vs -1.59 +/- 1.56j printed.
    """
    p = np.sort_complex(np.roots([1, 4.16, 8.24, 5.18]))
    assert p[2].real == pytest.approx(-1.03, abs=0.01)             # printed -1.03
    assert np.roots([4.73, 7.0])[0] == pytest.approx(-1.47, abs=0.011)  # printed -1.47
    # worst case effect of rounding the printed coefficients to 0.005
    rng = np.random.default_rng(0)
    spread = max(np.abs(np.sort_complex(np.roots([1, *(np.array([4.16, 8.24, 5.18]) + rng.uniform(-.005, .005, 3))]))[1]
                        - p[1]) for _ in range(200))
    printed = complex(-1.59, 1.56)
    assert abs(p[1] - printed) > 3 * spread


def test_fractional_delay_step_response_exact():
    h = 0.02
    t = h * np.arange(200)
    a, K, ts = 1.7, 2.0, 0.987
    y = sampled_step_response([K * a], [1, a], t, ts, 3.0)
    ref = np.where(t > ts, 3.0 * K * (1 - np.exp(-a * (t - ts))), 0.0)
    np.testing.assert_allclose(y, ref, atol=1e-10)
    w, z = 2.0, 0.6   # second order, underdamped
    y2 = sampled_step_response([w * w], [1, 2 * z * w, w * w], t, ts, 1.0)
    wd = w * np.sqrt(1 - z * z)
    tau = np.clip(t - ts, 0, None)
    ref2 = 1 - np.exp(-z * w * tau) * (np.cos(wd * tau) + z / np.sqrt(1 - z * z) * np.sin(wd * tau))
    np.testing.assert_allclose(y2, ref2, atol=1e-10)


def test_discrete_model_delay_attributes():
    dm = discretize([3.5], [1, 3, 3.5], 0.02, delay_s=0.4)
    assert dm.delay_steps == 20 and dm.delay_s == pytest.approx(0.4)
    assert dm.tf.dt == 0.02
    # Eq 4.20 (the dissertation's 50 Hz model of Eq 4.19)
    np.testing.assert_allclose(dm.num, [6.861e-4, 6.725e-4], rtol=2e-4)
    np.testing.assert_allclose(dm.den, [1, -1.9404, 0.9418], atol=1e-4)
    assert dm.tf_with_delay.den[0][0].size == 3 + 20
    u = np.ones(100)
    y = dm.simulate(u)
    assert np.all(y[:21] == 0) and y[21] > 0
    frac = discretize([3.5], [1, 3, 3.5], 0.02, delay_s=0.41)
    assert frac.delay_steps == 20 and frac.den.size == 4


def test_tustin_matches_python_control():
    num, den = [1, 2, 5.0], [1, 3, 4, 5, 2]
    nz, dz = tustin(num, den, 0.2)
    ref = control.sample_system(control.tf(num, den), 0.2, method="tustin")
    rn, rd = np.ravel(ref.num[0][0]), np.ravel(ref.den[0][0])
    np.testing.assert_allclose(dz, rd / rd[0], rtol=1e-10)
    np.testing.assert_allclose(nz, rn / rd[0], rtol=1e-9, atol=1e-12)
    # a 4th-order model through method="listing" falls back to Tustin, as the text says
    assert np.allclose(discretize(num, den, 0.2, method="listing").den, dz)


def test_bad_inputs():
    with pytest.raises(ValueError, match="improper"):
        discretize([1, 2, 3], [1, 2], 0.02)
    with pytest.raises(ValueError, match="method"):
        discretize([1], [1, 2], 0.02, method="euler")
    with pytest.raises(ValueError, match="multiple of h"):
        discretize([1], [1, 2], 0.02, delay_s=0.011, method="listing")
    with pytest.raises(ValueError, match="model"):
        convert_listing([1, 2], 7)
