"""Tests of fogbook.northfinder: heading from positions, error budget, dwell optimum, 12-state filter
(Book §7.1-7.4).

References are independent of the estimator: exact tilted readings built with fogbook.rotation and
fogbook.earth (C_nb omega_ie^n, C_nb g), the classic difference formulas of the two- and four-position
schemes written out by hand, the estimator itself re-run on perturbed readings (for the first-order
weights), the Allan closed forms of fogbook.allan (structure-function inversion), the textbook
Allan-minimum dwell sqrt(3) N / K, and fogbook.filters.run_linear for the 12-state filter.
"""
import math
import warnings

import numpy as np
import pytest

from fogbook import northfinder as nf
from fogbook.allan import allan_deviation, avar_markov
from fogbook.data import read_psins_imu
from fogbook.denoise import ArNoiseModel
from fogbook.earth import earth_rate_n, gravity_n
from fogbook.rotation import dcm_from_euler, euler_from_dcm
from fogbook.timeseries import arma_acf

LAT = math.radians(34.246)
OMEGA_N = float(earth_rate_n(LAT)[1])
QUADRANTS = np.radians([17.0, 106.0, -163.0, -72.0, 0.0, 180.0])
SCHEMES = [("two", None), ("four", None), ("multi", 3), ("multi", 8)]


def exact_readings(psi, positions, n_gyros, pitch=0.0, roll=0.0, bias=(0.0, 0.0)):
    """Gyro means (x, y or forward y) and accelerometer means [f_x, f_y] of a tilted instrument at each position."""
    rates, force = [], []
    for phi in positions:
        c_nb = dcm_from_euler([pitch, roll, psi + phi]).T
        w = c_nb @ earth_rate_n(LAT)
        f = c_nb @ -gravity_n(LAT)
        rates.append(w[:2] + np.asarray(bias))
        force.append(f[:2])
    rates = np.array(rates)
    return (rates[:, 1] if n_gyros == 1 else rates), np.array(force)


@pytest.mark.parametrize("n_gyros", [1, 2])
@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_ideal_sensors_recover_heading_in_every_quadrant(scheme, n, n_gyros):
    """Exact readings (tilted 0.6 deg / -1.1 deg, biases 0.3 / -0.7 deg/h) -> heading to 1e-12 rad in all quadrants."""
    pos = nf.scheme_positions(scheme, n)
    for psi in QUADRANTS:
        rates, f = exact_readings(psi, pos, n_gyros, math.radians(0.6), math.radians(-1.1), (1.45e-6, -3.4e-6))
        est = nf.heading_from_positions(rates, pos, LAT, accel=f, hint=psi + 0.5)
        assert abs(nf.wrap_angle(est - psi)) < 1e-12, (scheme, n_gyros, math.degrees(psi))
        sol = nf.fit_positions(rates, pos, LAT, accel=f, hint=psi + 0.5)
        if sol.scheme == "lsq":
            assert sol.horizontal_rate == pytest.approx(OMEGA_N, rel=1e-12)


def test_two_position_two_gyros_equals_classic_differences():
    """LSQ on 0/180 deg with x, y gyros equals A = (x1 - x2)/2, B = (y1 - y2)/2, psi = atan2(A, B), noisy readings."""
    rng = np.random.default_rng(3)
    m = OMEGA_N * rng.normal(size=(2, 2))
    est = nf.heading_from_positions(m, [0.0, math.pi], LAT)
    assert est == pytest.approx(math.atan2(0.5 * (m[0, 0] - m[1, 0]), 0.5 * (m[0, 1] - m[1, 1])), abs=1e-13)


def test_four_position_single_gyro_equals_classic_formula():
    """Forward gyro m(phi) = Omega_N cos(psi + phi) + b: psi = atan2(m270 - m90, m0 - m180), even for noisy readings."""
    rng = np.random.default_rng(4)
    m = OMEGA_N * rng.normal(size=4)
    with warnings.catch_warnings():     # random readings are not the Earth rate: the fit warns, the identity holds
        warnings.simplefilter("ignore", nf.NorthFinderWarning)
        est = nf.heading_from_positions(m, nf.scheme_positions("four"), LAT)
    assert est == pytest.approx(math.atan2(m[3] - m[1], m[0] - m[2]), abs=1e-13)


def test_single_gyro_two_position_classic_formula_and_hint():
    """sin(psi + pi/2) = (m0 - m180) / (2 Omega_N): the hint picks +-acos; no hint is refused."""
    psi = math.radians(-63.0)
    m = OMEGA_N * np.cos(psi + np.array([0.0, math.pi])) + 2e-6
    assert nf.heading_from_positions(m, [0.0, math.pi], LAT, hint=-1.0) == pytest.approx(psi, abs=1e-12)
    assert nf.heading_from_positions(m, [0.0, math.pi], LAT, hint=1.0) == pytest.approx(-psi, abs=1e-12)
    with pytest.raises(ValueError, match="hint"):
        nf.heading_from_positions(m, [0.0, math.pi], LAT)


@pytest.mark.parametrize("n_gyros", [1, 2])
@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_weights_are_the_estimators_first_order_sensitivity(scheme, n, n_gyros):
    """w . e equals the re-solved heading change for a random 1e-4 Omega_N reading error (to 1e-7 relative: 2nd order)."""
    psi = math.radians(38.0)
    pos = nf.scheme_positions(scheme, n)
    rates, _ = exact_readings(psi, pos, n_gyros)
    w = nf.heading_weights(pos, psi, LAT, n_gyros)
    e = 1e-4 * OMEGA_N * np.random.default_rng(5).normal(size=w.shape)
    pert = rates + (e[:, 0] if n_gyros == 1 else e)
    d = nf.wrap_angle(nf.heading_from_positions(pert, pos, LAT, hint=psi) - psi)
    assert float(np.sum(w * e)) == pytest.approx(float(d), rel=2e-3)
    np.testing.assert_allclose(w.sum(axis=0), 0.0, atol=1e-9 / OMEGA_N)   # the bias cancels


@pytest.mark.parametrize("scheme,n,n_gyros", [(s, n, k) for s, n in SCHEMES for k in (1, 2) if (s, k) != ("two", 1)])
def test_arw_term_closed_form(scheme, n, n_gyros):
    """Equally spaced P >= 3 (or two gyros): sigma = N sqrt(2 / (P K T)) / Omega_N (rel 1e-12); one gyro at
    0/180 deg is the heading-dependent case of the next test."""
    pos = nf.scheme_positions(scheme, n)
    N, T = 3e-6, 120.0
    b = nf.error_budget(pos, 0.4, LAT, T, nf.NorthFinderErrors(arw=N), n_gyros=n_gyros)
    assert b.arw == pytest.approx(N * math.sqrt(2.0 / (pos.size * n_gyros * T)) / OMEGA_N, rel=1e-12)
    assert b.total == pytest.approx(b.arw, rel=1e-12)


def test_single_gyro_two_position_arw_depends_on_heading():
    """sigma = N / (Omega_N sqrt(2T) |sin psi|): 1/|sin psi| growth towards north; two gyros: independent of psi."""
    N, T = 3e-6, 120.0
    errs = nf.NorthFinderErrors(arw=N)
    for psi in np.radians([90.0, 30.0, 5.0, -150.0]):
        b = nf.error_budget([0.0, math.pi], psi, LAT, T, errs, n_gyros=1)
        assert b.arw == pytest.approx(N / (OMEGA_N * math.sqrt(2 * T) * abs(math.sin(psi))), rel=1e-12)
        b2 = nf.error_budget([0.0, math.pi], psi, LAT, T, errs, n_gyros=2)
        assert b2.arw == pytest.approx(N / (OMEGA_N * math.sqrt(2 * T)), rel=1e-12)


def test_structure_function_inverts_the_allan_variance():
    """White: D = N^2 u; Markov: D = 2 s^2 Tc^2 (u/Tc - 1 + e^(-u/Tc)) from fogbook.allan.avar_markov (rel 1e-9)."""
    u = np.array([0.0, 0.3, 1.0, 10.0, 500.0, 1e4])
    np.testing.assert_allclose(nf.structure_function(lambda t: 2.0 / np.sqrt(t), u), 4.0 * u, rtol=1e-12)
    s, tc = 1e-6, 50.0
    d = nf.structure_function(lambda t: np.sqrt(avar_markov(t, s, tc)), u)
    ref = 2 * s**2 * tc**2 * (u / tc - 1 + np.exp(-u / tc))
    np.testing.assert_allclose(d, ref, rtol=1e-9, atol=1e-30)


def test_two_gyro_two_position_error_is_the_allan_deviation():
    """Contiguous dwells (gap 0), two gyros at 0/180 deg: sigma_psi = sigma_A(T) / (sqrt(2) Omega_N) for a
    Markov noise (stationary-term kernel) and for rate random walk (min(t, t') kernel), rel 1e-9."""
    s, tc, K = 1e-6, 80.0, 2e-8
    errs = nf.NorthFinderErrors(bias_instability_adev=lambda t: np.sqrt(avar_markov(t, s, tc)), rrw=K)
    for T in (5.0, 80.0, 900.0):
        b = nf.error_budget([0.0, math.pi], 1.1, LAT, T, errs)
        assert b.bias_instability == pytest.approx(math.sqrt(avar_markov(T, s, tc)) / (math.sqrt(2) * OMEGA_N), rel=1e-9)
        assert b.rrw == pytest.approx(K * math.sqrt(T / 3.0) / (math.sqrt(2) * OMEGA_N), rel=1e-9)


def _perturbed_error(psi, pos, n_gyros, transform, lat_est=LAT):
    rates, f = exact_readings(psi, pos, n_gyros)
    rates = transform(rates)
    return float(nf.wrap_angle(nf.heading_from_positions(rates, pos, lat_est, accel=f, hint=psi) - psi))


@pytest.mark.parametrize("n_gyros", [1, 2])
@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_deterministic_terms_match_the_estimator(scheme, n, n_gyros):
    """Scale factor, misalignment, magnetic field, base motion, ramp, bias: budget vs the estimator re-run on
    readings carrying exactly that error (first order: rel 2e-3 at 1e-4-size errors); bias gives 0."""
    psi = math.radians(52.0)
    pos = nf.scheme_positions(scheme, n)
    k = n_gyros
    alpha = nf.axis_angles(k)
    ang = psi + pos[:, None] + alpha[None, :]
    sf = np.array([3e-4, -1e-4])[:k]
    mis = np.array([2e-4, -3e-4])[:k]
    v = (4e-4 * OMEGA_N, -2e-4 * OMEGA_N)
    ramp, T, gap = 1e-11, 60.0, 7.0
    mid = np.arange(pos.size) * (T + gap) + T / 2

    def shape(x):
        return x[:, 0] if k == 1 else x

    cases = {
        "scale_factor": (nf.NorthFinderErrors(scale_factor=sf), sf * OMEGA_N * np.sin(ang)),
        "misalignment": (nf.NorthFinderErrors(misalignment=mis), OMEGA_N * (np.sin(ang + mis) - np.sin(ang))),
        "magnetic": (nf.NorthFinderErrors(magnetic_rate=math.hypot(*v), declination=math.atan2(*v)),
                     v[0] * np.cos(ang) + v[1] * np.sin(ang)),
        "base_motion": (nf.NorthFinderErrors(base_rate_en=v), v[0] * np.cos(ang) + v[1] * np.sin(ang)),
        "ramp": (nf.NorthFinderErrors(ramp=ramp), np.repeat((ramp * mid)[:, None], k, axis=1)),
        "gyro_bias": (nf.NorthFinderErrors(gyro_bias=[2e-6, -5e-6][:k]), np.tile([2e-6, -5e-6][:k], (pos.size, 1))),
    }
    for name, (errs, e) in cases.items():
        b = nf.error_budget(pos, psi, LAT, T, errs, gap=gap, n_gyros=k)
        d = _perturbed_error(psi, pos, k, lambda r, e=e: r + shape(e))
        if name == "gyro_bias":
            assert abs(b.gyro_bias) < 1e-12 and abs(d) < 1e-11
        else:
            assert getattr(b, name) == pytest.approx(d, rel=2e-3, abs=1e-12), name


def test_magnetic_term_symmetric_closed_form():
    """Two gyros, any scheme: delta psi = atan2(kH sin D, Omega_N + kH cos D) ~ (kH / Omega_N) sin D."""
    kh, dec = 1e-3 * OMEGA_N, math.radians(-7.0)
    b = nf.error_budget(nf.scheme_positions("four"), 0.9, LAT, 60.0,
                        nf.NorthFinderErrors(magnetic_rate=kh, declination=dec))
    assert b.magnetic == pytest.approx(kh * math.sin(dec) / OMEGA_N, rel=1e-12)


def test_latitude_error_and_accel_bias():
    """Latitude error: cancels in the LSQ schemes, tan(psi + pi/2) tan L dL for one gyro at 0/180 deg;
    accelerometer bias: cancels (constant tilt error = constant gyro error) - checked by re-running the
    estimator with the wrong latitude and with biased accelerometers on a 1 deg tilted instrument."""
    psi, dl = math.radians(-41.0), 1e-4
    for scheme, n, k in [("two", None, 1), ("two", None, 2), ("four", None, 1), ("multi", 6, 2)]:
        pos = nf.scheme_positions(scheme, n)
        b = nf.error_budget(pos, psi, LAT, 60.0, nf.NorthFinderErrors(latitude_error=dl, accel_bias=(3e-3, -2e-3)),
                            n_gyros=k)
        rates, f = exact_readings(psi, pos, k, math.radians(1.0), math.radians(-0.5))
        d_lat = nf.wrap_angle(nf.heading_from_positions(rates, pos, LAT + dl, accel=f, hint=psi) - psi)
        d_acc = nf.wrap_angle(nf.heading_from_positions(rates, pos, LAT, accel=f + [3e-3, -2e-3], hint=psi) - psi)
        if scheme == "two" and k == 1:
            assert b.latitude_error == pytest.approx(math.tan(psi + math.pi / 2) * math.tan(LAT) * dl, rel=1e-12)
            assert b.latitude_error == pytest.approx(d_lat, rel=2e-3)
        else:
            # only through g(L) in the levelling: 2nd order (tilt x dg/g ~ 1e-10)
            assert b.latitude_error == 0.0 and abs(d_lat) < 1e-9
        assert abs(b.accel_bias) < 1e-15
        # second order: tilt 0.017 rad x tilt error 3e-4 rad (x |tan(psi + pi/2)| = 1.15 for one gyro at 0/180)
        assert abs(d_acc) < 1.5 * math.radians(1.0) * 3e-4 * max(1.0, abs(math.tan(psi + math.pi / 2)))


def test_base_fixed_accelerometer_bias_budget():
    """Accelerometers on the base (accel_on_table=False): the bias b = (b_x, b_y) in base axes (body axes at table
    angle 0) is a tilt error fixed in n, the rate v = -(Omega_U / g) b_n, so the LSQ schemes give exactly
    delta psi = -tan L (b_x cos psi - b_y sin psi) / g to first order (rel 1e-12); the estimator re-run on exact
    readings whose accelerometer means carry that bias rotated into each position agrees to 1e-3. On the table
    (the default) the same bias gives 0."""
    psi, bias = math.radians(-41.0), np.array([3e-3, -2e-3])
    g = float(np.linalg.norm(gravity_n(LAT)))
    expect = -math.tan(LAT) * (bias[0] * math.cos(psi) - bias[1] * math.sin(psi)) / g
    for scheme, n, k in [("two", None, 2), ("four", None, 1), ("four", None, 2), ("multi", 6, 2)]:
        pos = nf.scheme_positions(scheme, n)
        on_base = nf.error_budget(pos, psi, LAT, 60.0, nf.NorthFinderErrors(accel_bias=bias, accel_on_table=False),
                                  n_gyros=k)
        on_table = nf.error_budget(pos, psi, LAT, 60.0, nf.NorthFinderErrors(accel_bias=bias), n_gyros=k)
        assert on_base.accel_bias == pytest.approx(expect, rel=1e-12)
        assert abs(on_table.accel_bias) < 1e-15
        rates, f = exact_readings(psi, pos, k)
        turned = np.column_stack([np.cos(pos) * bias[0] + np.sin(pos) * bias[1],
                                  -np.sin(pos) * bias[0] + np.cos(pos) * bias[1]])
        d_acc = nf.wrap_angle(nf.heading_from_positions(rates, pos, LAT, accel=f + turned) - psi)
        assert d_acc == pytest.approx(expect, rel=1e-3)
    with pytest.raises(TypeError, match="accel_on_table"):
        nf.NorthFinderErrors(accel_on_table=1)


def test_more_positions_trade_arw_against_drift():
    """Fixed dwell per position: the ARW term falls as 1/sqrt(P), the ramp term grows with the run length."""
    errs_arw, errs_ramp = nf.NorthFinderErrors(arw=3e-6), nf.NorthFinderErrors(ramp=1e-11)
    arw = [nf.error_budget(nf.scheme_positions("multi", p), 0.3, LAT, 60.0, errs_arw).arw for p in (4, 8, 16)]
    np.testing.assert_allclose(np.array(arw[:-1]) / arw[1:], math.sqrt(2), rtol=1e-12)
    ramp = [abs(nf.error_budget(nf.scheme_positions("multi", p), 0.3, LAT, 60.0, errs_ramp, gap=10.0).ramp)
            for p in (4, 8, 16)]
    assert ramp[0] < ramp[1] < ramp[2]


def test_numerical_dwell_optimum_matches_allan_minimum():
    """ARW N + RRW K, two gyros at 0/180 deg, gap 0: the budget's optimum dwell equals argmin sigma_A =
    sqrt(3) N / K (analytic) and allan_optimal_dwell on the tabulated curve (rel 1 %: parabolic refinement)."""
    N, K = 3e-6, 3e-8
    t_star = math.sqrt(3) * N / K
    t_opt, _ = nf.optimal_dwell([0.0, math.pi], 0.2, LAT, nf.NorthFinderErrors(arw=N, rrw=K))
    assert t_opt == pytest.approx(t_star, rel=0.01)
    taus = np.geomspace(1, 1e4, 60)
    assert nf.allan_optimal_dwell(taus, np.sqrt(N**2 / taus + K**2 * taus / 3)) == pytest.approx(t_star, rel=0.01)


def test_error_vs_dwell_is_vectorised_budget():
    """error_vs_dwell(T grid) equals error_budget at each T (rel 1e-12)."""
    errs = nf.NorthFinderErrors(arw=3e-6, rrw=2e-8, ramp=1e-11, bias_instability_adev=lambda t: np.sqrt(avar_markov(t, 1e-7, 30.0)))
    grid = np.array([10.0, 100.0, 1000.0])
    curve = nf.error_vs_dwell(nf.scheme_positions("four"), 0.3, LAT, grid, errs, gap=5.0)
    for i, T in enumerate(grid):
        assert curve.total[i] == pytest.approx(nf.error_budget(nf.scheme_positions("four"), 0.3, LAT, T, errs,
                                                               gap=5.0).total, rel=1e-12)
    assert "total (rms)" in nf.error_budget(nf.scheme_positions("four"), 0.3, LAT, 10.0, errs).summary()


# ------------------------------------------------------------------------------------ 12-state filter
def _models():
    return (ArNoiseModel(np.array([1.2, -0.3]), 1e-12, 4e-12, float(arma_acf([1.2, -0.3], [], 1e-12, 0)[0])),
            ArNoiseModel(np.array([0.5, 0.2]), 2e-12, 1e-12, float(arma_acf([0.5, 0.2], [], 2e-12, 0)[0])),
            ArNoiseModel(np.array([0.9, -0.1]), 1e-8, 1e-8, float(arma_acf([0.9, -0.1], [], 1e-8, 0)[0])),
            ArNoiseModel(np.array([0.1, 0.0]), 1e-8, 3e-8, float(arma_acf([0.1, 0.0], [], 1e-8, 0)[0])))


def test_kalman_means_equal_the_12_state_filter():
    """GLS weights (Levinson) give the 12-state run_linear filter's final c estimates (rel 1e-8, Joseph-form rounding)."""
    rng = np.random.default_rng(7)
    z = rng.normal(size=(300, 4)) * np.sqrt([5e-12, 3e-12, 2e-8, 4e-8]) + [6e-5, -2e-5, 0.01, -0.02]
    models = _models()
    ref = nf.kalman_12_reference(z, models)
    fast = nf.kalman_means(z, models)
    np.testing.assert_allclose(fast, ref, rtol=1e-8)
    F, H, Q, R, P0 = nf.sensor_model_12(models)
    assert F.shape == (12, 12) and H.shape == (4, 12) and Q.shape == (12, 12) and R.shape == (4, 4)


def test_kalman_means_of_white_noise_is_the_sample_mean():
    """AR coefficients 0 (white noise only): the filter's constant is the sample mean (rel 1e-6: the prior)."""
    white = ArNoiseModel(np.array([0.0, 0.0]), 1e-12, 1e-6, 1e-12)
    z = np.random.default_rng(8).normal(size=(2, 500, 1)) + 3.0
    np.testing.assert_allclose(nf.kalman_means(z, [white])[..., 0], z[..., 0].mean(axis=1), rtol=1e-6)


# ------------------------------------------------------------------------------------ bad inputs
def test_bad_inputs_are_named():
    good = np.zeros((4, 2))
    four = nf.scheme_positions("four")
    with pytest.raises(ValueError, match="positions needs at least 2"):
        nf.heading_from_positions(np.zeros((1, 2)), [0.0], LAT)
    with pytest.raises(ValueError, match="180 deg apart"):
        nf.heading_from_positions(np.zeros(2), [0.0, math.pi / 2], LAT, hint=0.0)
    with pytest.raises(ValueError, match="distinct"):
        nf.heading_from_positions(good, [0.0, 1.0, 1.0, 2.0], LAT)
    with pytest.raises(ValueError, match="distinct"):
        nf.heading_from_positions(good, [0.0, 1.0, 1.0 + 2 * math.pi, 2.0], LAT)
    with pytest.raises(ValueError, match="rates has 4 rows"):
        nf.heading_from_positions(good, [0.0, math.pi], LAT)
    for lat in (math.radians(89.0), math.radians(-89.5), math.pi / 2):
        with pytest.raises(ValueError, match="latitude"):
            nf.heading_from_positions(good, four, lat)
    with pytest.raises(ValueError, match="latitude.*degrees"):
        nf.heading_from_positions(good, four, 34.2)
    with pytest.raises(ValueError, match="positions.*degrees"):
        nf.heading_from_positions(good, [0.0, 90.0, 180.0, 270.0], LAT)
    bad = good.copy()
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match="rates must be finite"):
        nf.heading_from_positions(bad, four, LAT)
    with pytest.raises(ValueError, match="accel must be finite"):
        nf.heading_from_positions(good, four, LAT, accel=bad)
    with pytest.raises(ValueError, match="rates must be"):
        nf.heading_from_positions(np.zeros((4, 3)), four, LAT)
    errs = nf.NorthFinderErrors(arw=1e-6)
    for dwell in (0.0, -5.0):
        with pytest.raises(ValueError, match="dwell"):
            nf.error_budget(four, 0.0, LAT, dwell, errs)
        with pytest.raises(ValueError, match="dwell"):
            nf.error_vs_dwell(four, 0.0, LAT, [10.0, dwell], errs)
    with pytest.raises(ValueError, match="dwell"):
        nf.error_budget(four, 0.0, LAT, float("nan"), errs)
    with pytest.raises(ValueError, match="n_gyros"):
        nf.error_budget(four, 0.0, LAT, 10.0, errs, n_gyros=3)
    with pytest.raises(ValueError, match="n_positions"):
        nf.scheme_positions("multi", 2)
    with pytest.raises(ValueError, match="scheme"):
        nf.scheme_positions("three")
    with pytest.raises(ValueError, match="arw"):
        nf.NorthFinderErrors(arw=-1.0)
    with pytest.raises(ValueError, match="meridian"):
        nf.heading_weights([0.0, math.pi], 0.0, LAT, n_gyros=1)


def test_levelling_recovers_pitch_roll_and_rejects_vertical_input():
    """level_from_accel inverts f = C_nb [0, 0, g] (1e-12 rad); levelled_rates gives Omega_N sin(psi_b + alpha)."""
    pitch, roll, psi = math.radians(1.3), math.radians(-2.1), math.radians(77.0)
    rates, f = exact_readings(psi, [0.0, 1.0], 2, pitch, roll)
    p, r = nf.level_from_accel(f, LAT)
    np.testing.assert_allclose(p, pitch, atol=1e-12)
    np.testing.assert_allclose(r, roll, atol=1e-12)
    h = nf.levelled_rates(rates, f, LAT)
    ang = psi + np.array([0.0, 1.0])[:, None] + nf.axis_angles(2)[None, :]
    np.testing.assert_allclose(h, OMEGA_N * np.sin(ang), rtol=1e-10)
    with pytest.raises(ValueError, match="accel"):
        nf.level_from_accel([[0.0, 9.8]], LAT)
    with pytest.raises(ValueError, match="accel must have one row per position"):
        nf.levelled_rates(rates, f[:1], LAT)


def test_real_record_allan_dwell_and_online_model():
    """PSINS parked-vehicle RLG record (fogbook.data): the Allan-curve dwell lies on the record's tau grid and
    the online AR(2) model of the 1 Hz gyro output is stationary (the vehicle's disturbances dominate; see notebook 12)."""
    rec = read_psins_imu()
    res = allan_deviation(rec.rates[:, 0], rec.fs, taus="octave")
    t = nf.allan_optimal_dwell(res.taus, res.adev)
    assert res.taus[0] <= t <= res.taus[-1]
    m = nf.online_ar2_model(rec.rates[::100, 0])
    assert m.signal_var > 0 and np.all(np.abs(np.roots([1.0, -m.ar[0], -m.ar[1]])) < 1)


# ------------------------------------------------------------------------------------ no silent wrong answers
def _four_exact(psi=math.radians(35.0)):
    four = nf.scheme_positions("four")
    rates, force = exact_readings(psi, four, 2)
    return four, rates, force


def test_fit_refuses_readings_without_earth_rate_or_in_other_units():
    """All-zero or constant readings (fitted Omega_N below 1e-3 of Omega cos L) are refused as carrying no Earth-rate
    signal; Earth-rate readings in deg/h (2.06e5 x) or deg/s (57.3 x) are refused with the unit they look like
    (before: heading 0 and Omega_N 0, or a heading from deg/h numbers, without a word)."""
    four, rates, _ = _four_exact()
    with pytest.raises(ValueError, match="all zero"):
        nf.fit_positions(np.zeros((4, 2)), four, LAT)
    with pytest.raises(ValueError, match="no Earth-rate signal"):
        nf.fit_positions(np.full((4, 2), 1e-5), four, LAT)
    with pytest.raises(ValueError, match="look like deg/h"):
        nf.fit_positions(np.degrees(rates) * 3600.0, four, LAT)
    with pytest.raises(ValueError, match="look like deg/s"):
        nf.fit_positions(np.degrees(rates), four, LAT)
    with pytest.raises(ValueError, match="look like deg/h"):     # the latitude-aided single gyro (|sin| = 0.97 here)
        m = OMEGA_N * np.cos(math.radians(-14.0) + np.array([0.0, math.pi]))
        nf.fit_positions(np.degrees(m) * 3600.0, [0.0, math.pi], LAT, hint=math.radians(-10.0))


def test_fit_warns_when_amplitude_or_residual_does_not_show_the_earth_rate():
    """Exact readings pass silently. Readings 14 x too large, or a tenth of the Earth rate, warn (outside 0.5-2 x
    Omega cos L); 1e-3 rad/s noise (14 x the Earth rate, residual about 200 deg/h) warns; a stated noise that the
    residual exceeds beyond its 99.9 % chi-square limit warns; the single gyro's (m1 - m2) / 2 above 2 Omega_N warns."""
    four, rates, _ = _four_exact()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sol = nf.fit_positions(rates, four, LAT)
    assert sol.horizontal_rate == pytest.approx(OMEGA_N, rel=1e-12)
    for factor in (14.0, 0.1):
        with pytest.warns(nf.NorthFinderWarning, match="outside 0.5-2"):
            nf.fit_positions(rates * factor, four, LAT)
    noisy = rates + np.random.default_rng(1).normal(0.0, 1e-3, rates.shape)
    with pytest.warns(nf.NorthFinderWarning, match="outside 0.5-2"):
        with pytest.warns(nf.NorthFinderWarning, match="residual .* swamps"):
            nf.fit_positions(noisy, four, LAT)
    disturbed = rates.copy()
    disturbed[2, 0] += 20 * 1e-7                      # one dwell off by 20 sigma of a 1e-7 rad/s noise
    with pytest.warns(nf.NorthFinderWarning, match="stated noise"):
        nf.fit_positions(disturbed, four, LAT, noise=1e-7)
    with pytest.warns(nf.NorthFinderWarning, match="outside 0.5-2"):
        nf.fit_positions(OMEGA_N * np.array([3.0, -3.0]), [0.0, math.pi], LAT, hint=0.0)


def test_stated_noise_check_has_its_false_alarm_rate():
    """Readings with exactly the stated white noise (1e-7 rad/s) warn in about 0.1 % of fits: 2000 fits of the
    8-position scheme (12 degrees of freedom) give at most 8 warnings (binomial, expected 2, P(> 8) < 1e-3)."""
    positions = nf.scheme_positions("multi", 8)
    rates, _ = exact_readings(math.radians(35.0), positions, 2)
    gen = np.random.default_rng(7)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", nf.NorthFinderWarning)
        for _ in range(2000):
            nf.fit_positions(rates + gen.normal(0.0, 1e-7, rates.shape), positions, LAT, noise=1e-7)
    assert len(caught) <= 8


# ------------------------------------------------------------------------------------ table index error and tilt
def test_index_weights_and_budget_terms_closed_form():
    """c_j sum to 1 in every scheme (a common offset is a heading offset); two gyros at P equally spaced positions give
    c_j = 1/P (1e-12), so random index errors give sigma / sqrt(P) and a fixed one its mean. The deterministic term
    equals the estimator re-run on readings taken at the disturbed table angles (10 arcsec errors: first order, rel
    1e-4)."""
    psi = math.radians(35.0)
    idx = np.radians(np.array([0.0, 10.0, -20.0, 15.0]) / 3600.0)
    for scheme, n in SCHEMES:
        pos = nf.scheme_positions(scheme, n)
        for n_gyros in (1, 2):
            if scheme == "two" and n_gyros == 1:
                continue
            c = nf.index_weights(pos, psi, LAT, n_gyros)
            assert c.sum() == pytest.approx(1.0, abs=1e-12)
            if n_gyros == 2:
                np.testing.assert_allclose(c, 1.0 / pos.size, atol=1e-12)
                b = nf.error_budget(pos, psi, LAT, 30.0, nf.NorthFinderErrors(index_noise=1e-5))
                assert b.index_noise == pytest.approx(1e-5 / math.sqrt(pos.size), rel=1e-12)
    four = nf.scheme_positions("four")
    for n_gyros in (1, 2):
        rates, _ = exact_readings(psi, four + idx, n_gyros)
        err = nf.heading_from_positions(rates, four, LAT) - psi
        b = nf.error_budget(four, psi, LAT, 30.0, nf.NorthFinderErrors(index_error=idx), n_gyros=n_gyros)
        assert b.index_error == pytest.approx(err, rel=1e-4)
        assert b.index_error == pytest.approx(float(nf.index_weights(four, psi, LAT, n_gyros) @ idx), rel=1e-4)
    assert nf.error_budget(four, psi, LAT, 30.0, nf.NorthFinderErrors(index_error=idx)).index_error == \
        pytest.approx(np.mean(idx), rel=1e-4)
    with pytest.raises(ValueError, match="one entry per position"):
        nf.error_budget(four, psi, LAT, 30.0, nf.NorthFinderErrors(index_error=idx[:3]))
    with pytest.raises(ValueError, match="degrees"):
        nf.NorthFinderErrors(index_error=0.5)
    with pytest.raises(ValueError, match="levelled"):
        nf.NorthFinderErrors(levelled=False, tilt_corrected=True)


def _tilted_readings(psi, positions, tilt, bias=(0.0, 0.0), accel_bias=(0.0, 0.0)):
    """Gyro and accelerometer means of a table whose axis is tilted in n: C_bn,j = C_x(tilt0) C_y(tilt1) C_z(psi + phi_j)."""
    c_nt = dcm_from_euler([tilt[0], tilt[1], 0.0])
    rates, force = [], []
    for phi in positions:
        c = (c_nt @ dcm_from_euler([0.0, 0.0, psi + phi])).T
        rates.append((c @ earth_rate_n(LAT))[:2] + np.asarray(bias))
        force.append((c @ -gravity_n(LAT))[:2] + np.asarray(accel_bias))
    base = euler_from_dcm(c_nt @ dcm_from_euler([0.0, 0.0, psi]))
    return np.array(rates), np.array(force), base


def test_table_axis_tilt_is_estimated_and_its_index_error_removed():
    """Exact readings of a table axis tilted by (0.6, -0.35) deg in n (no gyro bias: through the levelling's 1/cos theta_j
    a bias adds a bias x tilt^2 cross term that three positions do not cancel, 7e-7 rad for 0.6 deg/h): the accelerometer fit
    recovers the base frame's pitch and roll (1e-12 rad, also with an accelerometer bias, which is the fit's constant
    part); the levelled fit's error is the second-order index error, equal to the budget's table_tilt term (rel 1e-6)
    and to its closed form theta_0 gamma_0 / 2 for P >= 3 equally spaced positions and two gyros (rel 2e-3: the next
    order), 0 at 0/180 deg; with tilt_correction the heading is the base frame's yaw to 1e-12 rad (with a 400 ug
    accelerometer bias: within 1.5 x tilt x bias tilt, the cross term the levelling leaves in both fits). Unlevelled,
    the tilt's first-order error (Omega_U x tilt) equals the budget's unlevelled term (rel 1e-2: the fit's own
    nonlinearity)."""
    psi, tilt = math.radians(35.0), (math.radians(0.6), math.radians(-0.35))
    for scheme, n in SCHEMES:
        pos = nf.scheme_positions(scheme, n)
        rates, force, base = _tilted_readings(psi, pos, tilt)
        _, biased, _ = _tilted_readings(psi, pos, tilt, accel_bias=(4e-3, -3e-3))
        np.testing.assert_allclose(nf.table_axis_tilt(force, pos, LAT), base[:2], atol=1e-12)
        np.testing.assert_allclose(nf.table_axis_tilt(biased, pos, LAT), base[:2], atol=1e-12)
        plain = nf.heading_from_positions(rates, pos, LAT, accel=force) - base[2]
        fixed = nf.heading_from_positions(rates, pos, LAT, accel=force, tilt_correction=True) - base[2]
        assert abs(fixed) < 1e-12
        fixed_biased = nf.heading_from_positions(rates, pos, LAT, accel=biased, tilt_correction=True) - base[2]
        assert abs(fixed_biased) < 1.5 * math.hypot(*tilt) * 5e-3 / 9.79
        b = nf.error_budget(pos, psi, LAT, 30.0, nf.NorthFinderErrors(table_tilt=tilt))
        assert plain == pytest.approx(b.table_tilt, rel=1e-6, abs=1e-15)
        closed = 0.0 if scheme == "two" else base[0] * base[1] / 2
        assert plain == pytest.approx(closed, rel=2e-3, abs=1e-15)
        assert nf.error_budget(pos, psi, LAT, 30.0, nf.NorthFinderErrors(table_tilt=tilt, tilt_corrected=True)
                               ).table_tilt == 0.0
        raw = nf.heading_from_positions(rates, pos, LAT) - base[2]
        unlevelled = nf.error_budget(pos, psi, LAT, 30.0, nf.NorthFinderErrors(table_tilt=tilt, levelled=False))
        assert raw == pytest.approx(unlevelled.table_tilt, rel=1e-2)
    eps = nf.tilted_axis_positions(nf.scheme_positions("multi", 8), base[:2]) - nf.scheme_positions("multi", 8)
    phi = nf.scheme_positions("multi", 8)
    th, ga = base[:2]
    approx = (th**2 - ga**2) / 4 * np.sin(2 * phi) - th * ga / 2 * np.cos(2 * phi) + th * ga / 2
    np.testing.assert_allclose(eps, approx, atol=0.02 * (th**2 + ga**2))
    with pytest.raises(ValueError, match="accel"):
        nf.fit_positions(rates, pos, LAT, tilt_correction=True)
