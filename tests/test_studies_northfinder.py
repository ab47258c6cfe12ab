"""Simulated north-finding runs through fogbook.sim against the closed-form budget (Book §7.2-7.4).

Monte Carlo: one turntable truth, fresh IMU noise per run, fixed seeds. A standard deviation estimated
from n runs has a relative standard error 1/sqrt(2(n-1)); with n = 400 that is 3.5 %, so random terms
are checked to 12 % (3.4 standard errors). Deterministic terms are checked on one run to 1 % (they are
first-order formulas, applied to 1e-4-size errors), cancelled terms to 1e-9 rad.
"""
import math

import numpy as np
import pytest

from fogbook import northfinder as nf
from fogbook.allan import allan_deviation
from fogbook.earth import earth_rate_n, gravity_n
from fogbook.rotation import dcm_from_euler, euler_from_dcm
from fogbook.sim import AccelSpec, FogSpec, misalignment_matrix, simulate_gyro_error
from fogbook.studies import northfinder as st
from fogbook.timeseries import arma_acf, fit_ar
from fogbook.units import DEG_PER_H

LAT = math.radians(34.246)
SCHEMES = [("two", None), ("four", None), ("multi", 6)]
N_RUNS = 400
RANDOM_TOL = 0.12
OMEGA_N = float(earth_rate_n(LAT)[1])


@pytest.mark.parametrize("n_gyros", [1, 2])
@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_ideal_run_recovers_heading_in_every_quadrant(scheme, n, n_gyros):
    """Error-free sensors except constant gyro bias 0.5 deg/h, tilted table: heading to 1e-9 rad in all quadrants."""
    for psi in np.radians([23.0, 111.0, -147.0, -66.0]):
        run = st.simulate(scheme, psi, FogSpec(bias_deg_h=0.5), AccelSpec(), 20.0, LAT, 1, n_gyros=n_gyros,
                          n_positions=n, pitch=0.01, roll=-0.02)
        assert abs(run.error) < 1e-9, (scheme, n_gyros, math.degrees(psi))
    assert run.record.dtheta.shape[1] == 3 and run.rates.shape == (run.positions.size, n_gyros)
    assert "arcsec" in run.summary()


@pytest.mark.parametrize("n_gyros", [1, 2])
@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_arw_monte_carlo_matches_budget(scheme, n, n_gyros):
    """ARW 0.005 deg/sqrt(h), 60 s dwell: Monte Carlo std within 12 % of the budget, mean within 4 std errors."""
    mc = st.monte_carlo(scheme, math.radians(41.0), FogSpec(arw_deg_sqrt_h=0.005), AccelSpec(), 60.0, LAT, N_RUNS,
                        11, n_gyros=n_gyros, n_positions=n)
    assert mc.std == pytest.approx(mc.budget.arw, rel=RANDOM_TOL)
    if not (scheme == "two" and n_gyros == 1):      # asin nonlinearity biases the single-gyro two-position fix
        assert abs(mc.mean) < 4 * mc.std / math.sqrt(N_RUNS)


@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_correlated_terms_monte_carlo_match_budget(scheme, n):
    """Bias instability 0.01 deg/h (bias change between positions, through the Allan-curve structure function),
    rate random walk 0.02 deg/h/sqrt(h), accelerometer white noise through the levelling: std within 12 %."""
    cases = {
        "bias_instability": (FogSpec(bias_instability_deg_h=0.01), AccelSpec()),
        "rrw": (FogSpec(rrw_deg_h_sqrt_h=0.02), AccelSpec()),
        "accel_noise": (FogSpec(), AccelSpec(vrw_ug_sqrt_hz=300.0)),
    }
    for name, (gyro, accel) in cases.items():
        mc = st.monte_carlo(scheme, math.radians(-128.0), gyro, accel, 40.0, LAT, N_RUNS, 12, n_positions=n, fs=2.0)
        assert mc.std == pytest.approx(getattr(mc.budget, name), rel=RANDOM_TOL), name
        assert mc.budget.total == pytest.approx(getattr(mc.budget, name), rel=1e-12)


@pytest.mark.parametrize("n_gyros", [1, 2])
@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_deterministic_terms_match_budget(scheme, n, n_gyros):
    """Scale factor (300, -150 ppm), horizontal misalignment, rate ramp: one run's error equals the budget (1 %);
    constant gyro and accelerometer biases are cancelled (|error| < 1e-9 rad, budget 0)."""
    psi = math.radians(63.0)
    m = misalignment_matrix(xy=2e-4, yx=-3e-4, xz=1e-4, yz=-2e-4)
    cases = [
        ("scale_factor", [FogSpec(scale_factor_ppm=300.0), FogSpec(scale_factor_ppm=-150.0)][2 - n_gyros:],
         AccelSpec(), None),
        ("misalignment", FogSpec(), AccelSpec(), m),
        ("ramp", FogSpec(ramp_deg_h2=0.5), AccelSpec(), None),
    ]
    for name, gyro, accel, mount in cases:
        run = st.simulate(scheme, psi, gyro, accel, 30.0, LAT, 3, n_gyros=n_gyros, n_positions=n, gyro_mounting=mount)
        b = nf.error_budget(run.positions, psi, LAT, 30.0, st.errors_from_specs(gyro, accel, n_gyros, mount),
                            gap=7.0, n_gyros=n_gyros)
        assert run.error == pytest.approx(getattr(b, name), rel=0.01), name
    for gyro, accel, tol in ((FogSpec(bias_deg_h=-2.0), AccelSpec(), 1e-9),
                             # a 500 ug bias tilts the levelling by 5e-4 rad: cancelled to first order, the
                             # second order (cross-coupling sin(theta) sin(gamma) ~ 2.5e-7) remains
                             (FogSpec(), AccelSpec(bias_ug=500.0), (500e-6 * 9.80665 / 9.79) ** 2)):
        run = st.simulate(scheme, psi, gyro, accel, 30.0, LAT, 3, n_gyros=n_gyros, n_positions=n)
        b = nf.error_budget(run.positions, psi, LAT, 30.0, st.errors_from_specs(gyro, accel, n_gyros), n_gyros=n_gyros)
        assert abs(run.error) < tol and abs(b.gyro_bias) < 1e-15 and abs(b.accel_bias) < 1e-15


def test_accuracy_scales_with_dwell_as_the_budget_says():
    """ARW only: the Monte Carlo std at 20 s and 180 s dwell are in the budget's ratio sqrt(9) = 3 (12 %)."""
    spec = FogSpec(arw_deg_sqrt_h=0.005)
    short = st.monte_carlo("four", 0.5, spec, AccelSpec(), 20.0, LAT, N_RUNS, 21, fs=2.0)
    long = st.monte_carlo("four", 0.5, spec, AccelSpec(), 180.0, LAT, N_RUNS, 22, fs=2.0)
    assert short.budget.arw / long.budget.arw == pytest.approx(3.0, rel=1e-12)
    assert short.std / long.std == pytest.approx(3.0, rel=RANDOM_TOL)


def test_numerical_dwell_optimum_matches_allan_curve_on_simulated_data():
    """ARW 0.005 deg/sqrt(h) + RRW 0.3 deg/h/sqrt(h): the Allan minimum of a simulated 60 h static record
    (fogbook.allan) and the dwell minimising the Monte Carlo heading error of the two-gyro two-position scheme
    (quadratic fit of log sigma against log dwell over 7 dwells 20-600 s, 150 runs each; analytic optimum
    sqrt(3) N / K = 104 s) agree within a factor 1.4;
    the budget's optimum is within 10 % of the Allan one (the minimum is flat: sigma rises 12 % at 2x)."""
    spec = FogSpec(arw_deg_sqrt_h=0.005, rrw_deg_h_sqrt_h=0.3)
    rate = simulate_gyro_error(spec, 216_000, 1.0, rng=5)
    res = allan_deviation(rate, 1.0, taus="octave")
    t_allan = nf.allan_optimal_dwell(res.taus, res.adev)
    dwells = np.geomspace(20.0, 600.0, 7)
    sig = np.array([st.monte_carlo("two", 0.3, spec, AccelSpec(), T, LAT, 150, 30 + i, fs=1.0, slew=2.0,
                                   settle=0.0).std for i, T in enumerate(dwells)])
    a, b, _ = np.polyfit(np.log(dwells), np.log(sig), 2)
    t_mc = math.exp(-b / (2 * a))
    t_budget, _ = nf.optimal_dwell([0.0, math.pi], 0.3, LAT, st.errors_from_specs(spec, AccelSpec()), gap=2.0)
    assert a > 0
    assert 1 / 1.4 < t_mc / t_allan < 1.4
    assert t_budget == pytest.approx(t_allan, rel=0.10)


def test_kalman_filter_runs_and_is_no_worse_than_the_mean():
    """12-state filter with online AR(2) models (calibration record 300 s at 5 Hz): same runs, heading errors
    within 5 % of the plain-mean errors in std (ARW-dominated FOG noise: the mean is already efficient)."""
    gyro = FogSpec(arw_deg_sqrt_h=0.003, markov_sigma_deg_h=0.05, markov_tc_s=3.0)
    accel = AccelSpec(vrw_ug_sqrt_hz=50.0)
    models = st.calibrate_models(gyro, accel, LAT, 300.0, 5.0, 4)
    assert len(models) == 4
    mc = st.monte_carlo("four", 0.5, gyro, accel, 20.0, LAT, 100, 5, models=models, fs=5.0)
    assert np.all(np.isfinite(mc.errors_kf))
    assert np.std(mc.errors_kf) == pytest.approx(mc.std, rel=0.05)
    assert "12-state" in mc.summary()


def test_online_ar2_model_equals_batch_least_squares():
    """RLS with lam = 1 reproduces the batch LS AR(2) fit (fogbook.timeseries.fit_ar, method 'ls') to 1e-4."""
    x = np.random.default_rng(9).normal(size=3000)
    for k in range(2, 3000):
        x[k] += 0.6 * x[k - 1] - 0.2 * x[k - 2]
    m = nf.online_ar2_model(x)
    np.testing.assert_allclose(m.ar, fit_ar(x, 2, "ls").ar, atol=1e-4)


def test_ar2_autocov_matches_timeseries():
    """Closed-form AR(2) autocovariance equals fogbook.timeseries.arma_acf (rel 1e-10)."""
    np.testing.assert_allclose(nf.ar2_autocov([1.2, -0.5], 2.0, 30), arma_acf([1.2, -0.5], [], 2.0, 30), rtol=1e-10)
    with pytest.raises(ValueError, match="stationary"):
        nf.ar2_autocov([1.2, -0.1], 1.0, 3)


def test_bad_inputs_of_the_studies_are_named():
    for bad in (0.0, -1.0):
        with pytest.raises(ValueError, match="dwell"):
            st.simulate("four", 0.0, FogSpec(), AccelSpec(), bad, LAT, 1)
    with pytest.raises(ValueError, match="latitude"):
        st.simulate("four", 0.0, FogSpec(), AccelSpec(), 10.0, math.radians(89.2), 1)
    with pytest.raises(TypeError, match="gyro"):
        st.simulate("four", 0.0, [FogSpec()] * 3, AccelSpec(), 10.0, LAT, 1)
    with pytest.raises(ValueError, match="distinct"):
        st.simulate([0.0, 1.0, 1.0], 0.0, FogSpec(), AccelSpec(), 10.0, LAT, 1)
    with pytest.raises(ValueError, match="n_runs"):
        st.monte_carlo("two", 0.0, FogSpec(), AccelSpec(), 10.0, LAT, 1, 1)


# ------------------------------------------------------------------------------------ installation errors
# Simulated through fogbook.sim (turntable base tilt / base rate, FogSpec Faraday term), no injected readings.
# Monte Carlo: N_RUNS = 400 runs per case; std within RANDOM_TOL = 12 % of the budget (3.4 standard errors of a
# std from 400 runs); mean within 4 standard errors of the mean (4 std / sqrt(400)) plus 1 % of the deterministic
# term (first-order formula applied to 1e-3-size rates). The single-gyro two-position fix is checked for std only
# (its asin nonlinearity biases the mean under noise); its deterministic terms are checked on a noise-free run.
B_FIELD = np.array([-0.004, 0.030, -0.045])     # mT [E, N, U]: mid-latitude geomagnetic field, declination -7.6 deg
K_FARADAY = (1.0, 0.4, -0.4)                   # deg/h per mT: axial, next axis, axis after (x k_1 = -y k_2)
BASE_RATE = (3e-8, -2e-8)                      # rad/s [east, north]: a base creeping by 0.04 arcsec/s
TILT = (math.radians(0.5), math.radians(-0.3))  # table axis tilted in n (fixed while the table turns)
ARW_SMALL = 0.0005                             # deg/sqrt(h): noise that leaves the deterministic terms visible


def _mean_ok(mc, term, scheme, n_gyros):
    if scheme == "two" and n_gyros == 1:
        return True
    return abs(mc.mean - term) < 4 * mc.std / math.sqrt(N_RUNS) + 0.01 * abs(term)


@pytest.mark.parametrize("n_gyros", [1, 2])
@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_tilted_base_is_levelled_to_second_order(scheme, n, n_gyros):
    """Table axis tilted in n by (theta_b, gamma_b) = (0.5, -0.3) deg, so each position is tilted differently;
    the true heading is the body's Euler yaw at position 0. The accelerometer levelling removes the tilt
    exactly; what remains is that on a tilted axis the body yaw at table angle phi_j is not psi + phi_j but
    psi + phi_j + eps_j, eps_j = yaw(C_x C_y C_z(psi + phi_j)) - yaw(C_x C_y C_z(psi)) - phi_j = O(tilt^2)
    (computed here with fogbook.rotation), a reading error Omega_N cos(psi + phi_j + alpha_k) eps_j. Reference:
    the budget's first-order weights on that error (rel 1e-3; seen 1e-5), 0 for 0/180 deg (eps = 0 there:
    |error| < 1e-12); below theta_b^2 + gamma_b^2 and quartered when the tilt is halved (rel 1e-3) — second
    order; error_budget carries it as its table_tilt term (rel 1e-3), and fit_positions(tilt_correction=True)
    removes it (|error| < 1e-12 rad). Without levelling the tilt acts as the horizontal rate
    v = Omega_U (-gamma_b, theta_b) (the axis's lean times the vertical Earth rate), i.e. the budget's
    base_motion term with that v (first order: 3 %; 6 % for the single gyro at 0/180 deg, whose
    1 / cos(psi + phi_1 + alpha) gain makes its second-order terms larger)."""
    psi = math.radians(63.0)
    tb, gb = TILT
    runs = [st.simulate(scheme, psi, FogSpec(), AccelSpec(), 30.0, LAT, 3, n_gyros=n_gyros, n_positions=n,
                        base_pitch=tb / f, base_roll=gb / f) for f in (1.0, 2.0)]
    run = runs[0]
    c_nt = dcm_from_euler([tb, gb, 0.0])
    yaw = np.array([euler_from_dcm(c_nt @ dcm_from_euler([0.0, 0.0, psi + p]))[2] for p in run.positions])
    assert run.heading_true == pytest.approx(yaw[0], abs=1e-12)
    eps = nf.wrap_angle(yaw - yaw[0] - run.positions)
    w = nf.heading_weights(run.positions, yaw[0], LAT, n_gyros)
    ang = yaw[0] + run.positions[:, None] + nf.axis_angles(n_gyros)[None, :]
    expect = float(np.sum(w * OMEGA_N * np.cos(ang) * eps[:, None]))
    if scheme == "two":
        assert abs(run.error) < 1e-12
    else:
        assert run.error == pytest.approx(expect, rel=1e-3)
        assert abs(run.error) < tb**2 + gb**2
        assert run.error / runs[1].error == pytest.approx(4.0, rel=1e-3)
    budget = nf.error_budget(run.positions, psi, LAT, 30.0, st.errors_from_specs(FogSpec(), AccelSpec(), n_gyros,
                             table_tilt=TILT), gap=7.0, n_gyros=n_gyros)
    assert run.error == pytest.approx(budget.table_tilt, rel=1e-3, abs=1e-12)
    corrected = st.simulate(scheme, psi, FogSpec(), AccelSpec(), 30.0, LAT, 3, n_gyros=n_gyros, n_positions=n,
                            base_pitch=tb, base_roll=gb, tilt_correction=True)
    assert abs(corrected.error) < 1e-12
    raw = st.simulate(scheme, psi, FogSpec(), AccelSpec(), 30.0, LAT, 3, n_gyros=n_gyros, n_positions=n,
                      base_pitch=tb, base_roll=gb, level=False)
    omega_u = float(earth_rate_n(LAT)[2])
    b = nf.error_budget(raw.positions, psi, LAT, 30.0, nf.NorthFinderErrors(base_rate_en=(-omega_u * gb, omega_u * tb)),
                        gap=7.0, n_gyros=n_gyros)
    assert raw.error == pytest.approx(b.base_motion, rel=0.06 if (scheme, n_gyros) == ("two", 1) else 0.03)
    unlevelled = nf.error_budget(raw.positions, psi, LAT, 30.0, nf.NorthFinderErrors(table_tilt=TILT, levelled=False),
                                 gap=7.0, n_gyros=n_gyros)
    assert raw.error == pytest.approx(unlevelled.table_tilt, rel=0.06 if (scheme, n_gyros) == ("two", 1) else 0.01)


@pytest.mark.parametrize("n_gyros", [1, 2])
@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_tilted_base_accelerometer_bias_and_noise_monte_carlo(scheme, n, n_gyros):
    """Tilted table axis (0.5, -0.3 deg) with accelerometer biases (500, -300) ug and white noise 300 ug/sqrt(Hz):
    the budget's accel_bias term is 0 (a constant tilt error is a constant gyro error, cancelled) and its
    accel_noise term the 1-sigma error. Monte Carlo (400 runs): std within 12 % of accel_noise; mean within 4 standard
    errors of the noise-free tilted run without biases (the biases cancel to second order: their effect stays below
    1.5 tilt x bias tilt = 1.5 x 0.01 x 5e-4 rad, checked on noise-free runs)."""
    psi, (tb, gb) = math.radians(-128.0), TILT
    kw = dict(n_gyros=n_gyros, n_positions=n, base_pitch=tb, base_roll=gb, fs=2.0)
    biased = [AccelSpec(bias_ug=500.0), AccelSpec(bias_ug=-300.0)]
    clean = st.simulate(scheme, psi, FogSpec(), AccelSpec(), 40.0, LAT, 1, **kw).error
    bias_only = st.simulate(scheme, psi, FogSpec(), biased, 40.0, LAT, 1, **kw).error
    assert abs(bias_only - clean) < 1.5 * math.hypot(tb, gb) * 5e-4
    noisy = [a.replace(vrw_ug_sqrt_hz=300.0) for a in biased]
    mc = st.monte_carlo(scheme, psi, FogSpec(), noisy, 40.0, LAT, N_RUNS, 13, **kw)
    assert abs(mc.budget.accel_bias) < 1e-15
    assert mc.std == pytest.approx(mc.budget.accel_noise, rel=RANDOM_TOL)
    assert _mean_ok(mc, clean, scheme, n_gyros)


@pytest.mark.parametrize("n_gyros", [1, 2])
@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_magnetic_monte_carlo_matches_budget(scheme, n, n_gyros):
    """Faraday bias of the geomagnetic field B = (-4, 30, -45) uT through FogSpec.magnetic_deg_h_per_mT = (1, 0.4,
    -0.4) deg/h/mT (axial and cross-axis, fogbook.sim): the budget's magnetic term (k_B H_h, D from
    errors_from_specs) equals a noise-free run's error to 1 %; with ARW 0.0005 deg/sqrt(h) (std ~ 1/3 of the term)
    the Monte Carlo (400 runs) std is within 12 % of the ARW term and the mean within 4 standard errors + 1 % of the
    magnetic term (about 9 % of it)."""
    psi = math.radians(41.0)
    gyro = FogSpec(magnetic_deg_h_per_mT=K_FARADAY)
    kw = dict(n_gyros=n_gyros, n_positions=n, magnetic_field_mT=B_FIELD)
    run = st.simulate(scheme, psi, gyro, AccelSpec(), 40.0, LAT, 1, fs=2.0, **kw)
    b = nf.error_budget(run.positions, psi, LAT, 40.0, st.errors_from_specs(gyro, AccelSpec(), n_gyros,
                        magnetic_field_mT=B_FIELD), gap=7.0, n_gyros=n_gyros)
    assert abs(b.magnetic) > 3e-4
    assert run.error == pytest.approx(b.magnetic, rel=0.01)
    mc = st.monte_carlo(scheme, psi, gyro.replace(arw_deg_sqrt_h=ARW_SMALL), AccelSpec(), 40.0, LAT, N_RUNS, 14,
                        fs=2.0, **kw)
    assert mc.budget.magnetic == pytest.approx(b.magnetic, rel=1e-12)
    assert mc.std == pytest.approx(mc.budget.arw, rel=RANDOM_TOL)
    assert _mean_ok(mc, mc.budget.magnetic, scheme, n_gyros)


@pytest.mark.parametrize("n_gyros", [1, 2])
@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_base_motion_monte_carlo_matches_budget(scheme, n, n_gyros):
    """A base turning at (3, -2) x 1e-8 rad/s [east, north] (fogbook.sim.turntable base_rate: the table axis itself
    turns, levelled position by position): a noise-free run's error equals the budget's base_motion term to 1 %;
    with ARW 0.0005 deg/sqrt(h), Monte Carlo (400 runs) std within 12 % of the ARW term, mean within 4 standard
    errors + 1 % of base_motion (about 10 % of it)."""
    psi = math.radians(-66.0)
    kw = dict(n_gyros=n_gyros, n_positions=n, base_rate_en=BASE_RATE, fs=2.0)
    run = st.simulate(scheme, psi, FogSpec(), AccelSpec(), 40.0, LAT, 1, **kw)
    b = nf.error_budget(run.positions, psi, LAT, 40.0, st.errors_from_specs(FogSpec(), AccelSpec(), n_gyros,
                        base_rate_en=BASE_RATE), gap=7.0, n_gyros=n_gyros)
    assert abs(b.base_motion) > 1e-4
    assert run.error == pytest.approx(b.base_motion, rel=0.01)
    mc = st.monte_carlo(scheme, psi, FogSpec(arw_deg_sqrt_h=ARW_SMALL), AccelSpec(), 40.0, LAT, N_RUNS, 15, **kw)
    assert mc.budget.base_motion == pytest.approx(b.base_motion, rel=1e-12)
    assert mc.std == pytest.approx(mc.budget.arw, rel=RANDOM_TOL)
    assert _mean_ok(mc, mc.budget.base_motion, scheme, n_gyros)


def test_magnetic_rate_closed_form_and_unrepresentable_sensitivities():
    """magnetic_rate_en written out: v = k_a (B_E, B_N) + k_1 (B_N, -B_E) for the x gyro, k_a (B_E, B_N) -
    k_2 (B_N, -B_E) for the y gyro (rad/s, rel 1e-14); errors_from_specs gives k_B H_h = |v|, D = atan2(v_E, v_N).
    Two gyros that would see different rates are refused (the budget holds one), as are bad fields."""
    ka, k1, k2 = K_FARADAY
    be, bn = B_FIELD[:2]
    v = np.array([ka * be + k1 * bn, ka * bn - k1 * be]) * DEG_PER_H
    np.testing.assert_allclose(st.magnetic_rate_en(FogSpec(magnetic_deg_h_per_mT=K_FARADAY), 2, B_FIELD), v, rtol=1e-14)
    one = st.magnetic_rate_en(FogSpec(magnetic_deg_h_per_mT=(ka, 0.0, 0.7)), 1, B_FIELD)
    np.testing.assert_allclose(one, np.array([ka * be - 0.7 * bn, ka * bn + 0.7 * be]) * DEG_PER_H, rtol=1e-14)
    e = st.errors_from_specs(FogSpec(magnetic_deg_h_per_mT=K_FARADAY), AccelSpec(), magnetic_field_mT=B_FIELD)
    assert e.magnetic_rate == pytest.approx(math.hypot(*v), rel=1e-14)
    assert e.declination == pytest.approx(math.atan2(v[0], v[1]), rel=1e-14)
    with pytest.raises(ValueError, match="one"):
        st.errors_from_specs(FogSpec(magnetic_deg_h_per_mT=(1.0, 0.4, 0.4)), AccelSpec(), magnetic_field_mT=B_FIELD)
    with pytest.raises(ValueError, match="magnetic_field_mT"):
        st.simulate("four", 0.0, FogSpec(), AccelSpec(), 10.0, LAT, 1, magnetic_field_mT=[0.0, 0.03])
    with pytest.raises(ValueError, match="base_rate_en"):
        st.simulate("four", 0.0, FogSpec(), AccelSpec(), 10.0, LAT, 1, base_rate_en=[0.0, 1e-8, 0.0])
    with pytest.raises(ValueError, match="base_pitch .*degrees"):
        st.simulate("four", 0.0, FogSpec(), AccelSpec(), 10.0, LAT, 1, base_pitch=2.0)


# ------------------------------------------------------------------------------------ accelerometer layout, seeds
ACCEL_BIAS_UG = (500.0, -300.0)


@pytest.mark.parametrize("n_gyros", [1, 2])
@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_base_fixed_accelerometer_bias_matches_closed_form(scheme, n, n_gyros):
    """Accelerometers on the base (simulate(accel_on_table=False)), biases (500, -300) ug, noise-free: the bias is a
    tilt error fixed in n, not cancelled. The run's error equals the budget's accel_bias term (rel 1e-3: first order
    in a 5e-4 rad tilt error) and, except for the single gyro at 0/180 deg (whose weights see only one axis), the
    closed form -tan L (b_x cos psi - b_y sin psi) / g, of size tan L |b| / g (rel 1e-3). The same accelerometers on
    the table leave only the second order (below the square of the tilt error)."""
    psi = math.radians(63.0)
    accel = [AccelSpec(bias_ug=b) for b in ACCEL_BIAS_UG]
    bx, by = (b * 9.80665e-6 for b in ACCEL_BIAS_UG)
    g = float(np.linalg.norm(gravity_n(LAT)))
    closed = -math.tan(LAT) * (bx * math.cos(psi) - by * math.sin(psi)) / g
    kw = dict(n_gyros=n_gyros, n_positions=n)
    base = st.simulate(scheme, psi, FogSpec(), accel, 30.0, LAT, 3, accel_on_table=False, **kw)
    b = nf.error_budget(base.positions, psi, LAT, 30.0, st.errors_from_specs(FogSpec(), accel, n_gyros,
                        accel_on_table=False), gap=7.0, n_gyros=n_gyros)
    assert abs(base.error) > 1e-5
    assert base.error == pytest.approx(b.accel_bias, rel=1e-3)
    if not (scheme == "two" and n_gyros == 1):
        assert base.error == pytest.approx(closed, rel=1e-3)
    table = st.simulate(scheme, psi, FogSpec(), accel, 30.0, LAT, 3, **kw)
    assert abs(table.error) < (500e-6 * 9.80665 / 9.79) ** 2
    assert base.accel.shape == (base.positions.size, 2)


@pytest.mark.parametrize("n_gyros", [1, 2])
@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_base_fixed_accelerometers_level_a_tilted_base_like_table_ones(scheme, n, n_gyros):
    """Ideal accelerometers on the base of a tilted table axis (0.5, -0.3 deg): rotated into each position they level
    the gyros exactly as accelerometers on the table do (same heading error to 1e-12 rad, the O(tilt^2) yaw effect);
    without the rotation (levelling every position with the base reading as it is) the tilt would leak as Omega_U x
    tilt. A table-top tilt is not seen by base accelerometers (documented), so none is used here."""
    psi, (tb, gb) = math.radians(-128.0), TILT
    kw = dict(n_gyros=n_gyros, n_positions=n, base_pitch=tb, base_roll=gb)
    table = st.simulate(scheme, psi, FogSpec(), AccelSpec(), 30.0, LAT, 1, **kw)
    base = st.simulate(scheme, psi, FogSpec(), AccelSpec(), 30.0, LAT, 1, accel_on_table=False, **kw)
    assert base.error == pytest.approx(table.error, abs=1e-12)
    np.testing.assert_allclose(base.accel, table.accel, atol=1e-9)


@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_base_fixed_accelerometer_noise_monte_carlo(scheme, n):
    """Base accelerometers with biases (500, -300) ug and white noise 300 ug/sqrt(Hz): Monte Carlo (400 runs) std within
    12 % of the budget's accel_noise term (the white noise is isotropic, so the layout does not change it), mean within
    4 standard errors + 1 % of the budget's accel_bias term."""
    psi = math.radians(41.0)
    accel = [AccelSpec(bias_ug=b, vrw_ug_sqrt_hz=300.0) for b in ACCEL_BIAS_UG]
    mc = st.monte_carlo(scheme, psi, FogSpec(), accel, 40.0, LAT, N_RUNS, 16, n_positions=n, fs=2.0,
                        accel_on_table=False)
    assert abs(mc.budget.accel_bias) > 1e-4
    assert mc.std == pytest.approx(mc.budget.accel_noise, rel=RANDOM_TOL)
    assert _mean_ok(mc, mc.budget.accel_bias, scheme, 2)


def test_monte_carlo_seeds_give_each_run_its_own_stream():
    """seeds=: run k draws from seeds[k] alone, so a run's error does not depend on the other seeds and equals
    simulate() with that seed (both layouts; with the 12-state filter too); n_runs may be omitted or must match;
    the filter refuses base accelerometers; the layout flag must be a bool."""
    gyro, accel = FogSpec(arw_deg_sqrt_h=0.005), AccelSpec(bias_ug=200.0, vrw_ug_sqrt_hz=50.0)
    for on_table in (True, False):
        a = st.monte_carlo("four", 0.4, gyro, accel, 20.0, LAT, None, fs=2.0, seeds=(5, 6, 7), accel_on_table=on_table)
        b = st.monte_carlo("four", 0.4, gyro, accel, 20.0, LAT, 2, fs=2.0, seeds=[6, 9], accel_on_table=on_table)
        one = st.simulate("four", 0.4, gyro, accel, 20.0, LAT, 6, fs=2.0, accel_on_table=on_table)
        assert a.seeds == (5, 6, 7) and b.seeds == (6, 9)
        assert a.errors[1] == b.errors[0] == pytest.approx(one.error, rel=1e-12, abs=1e-15)
    models = st.calibrate_models(gyro, accel, LAT, 100.0, 2.0, 4)
    k1 = st.monte_carlo("four", 0.4, gyro, accel, 20.0, LAT, None, fs=2.0, seeds=(3, 4), models=models)
    k2 = st.monte_carlo("four", 0.4, gyro, accel, 20.0, LAT, None, fs=2.0, seeds=(4, 8), models=models)
    assert k1.errors_kf[1] == k2.errors_kf[0]
    assert st.monte_carlo("four", 0.4, gyro, accel, 20.0, LAT, 3, 11, fs=2.0).seeds is None
    with pytest.raises(ValueError, match="one seed per run"):
        st.monte_carlo("four", 0.4, gyro, accel, 20.0, LAT, 3, fs=2.0, seeds=(1, 2))
    with pytest.raises(ValueError, match="n_runs or seeds"):
        st.monte_carlo("four", 0.4, gyro, accel, 20.0, LAT, None, fs=2.0)
    with pytest.raises(ValueError, match="distinct"):
        st.monte_carlo("four", 0.4, gyro, accel, 20.0, LAT, None, fs=2.0, seeds=(1, 1))
    with pytest.raises(ValueError, match="accel_on_table"):
        st.monte_carlo("four", 0.4, gyro, accel, 20.0, LAT, None, fs=2.0, seeds=(1, 2), models=models,
                       accel_on_table=False)
    with pytest.raises(TypeError, match="accel_on_table"):
        st.simulate("four", 0.4, gyro, accel, 20.0, LAT, 1, accel_on_table="base")


# ------------------------------------------------------------------------------------ table index error and tilt
ARW_TINY = 0.0001      # deg/sqrt(h): a 1-sigma error of a few arcsec, so 400 runs resolve arcsec-size terms
INDEX = np.radians(np.array([0.0, 12.0, -25.0, 18.0]) / 3600.0)   # rad: a fixed index error per position


@pytest.mark.parametrize("n_gyros", [1, 2])
def test_index_error_monte_carlo_matches_budget(n_gyros):
    """Four positions, a fixed index error (0, 12, -25, 18) arcsec (the estimator uses the nominal angles) under ARW
    0.0001 deg/sqrt(h): a noise-free run's error equals the budget's index_error term (rel 1e-3), for two gyros the mean
    index error (rel 1e-3); the Monte Carlo (400 runs) std within 12 % of the ARW term and mean within 4 standard
    errors + 1 % of the index term."""
    psi = math.radians(41.0)
    run = st.simulate("four", psi, FogSpec(), AccelSpec(), 40.0, LAT, 1, n_gyros=n_gyros, index_error=INDEX, fs=2.0)
    b = nf.error_budget(run.positions, psi, LAT, 40.0, st.errors_from_specs(FogSpec(), AccelSpec(), n_gyros,
                        index_error=INDEX), gap=7.0, n_gyros=n_gyros)
    assert run.error == pytest.approx(b.index_error, rel=1e-3)
    if n_gyros == 2:
        assert run.error == pytest.approx(np.mean(INDEX), rel=1e-3)
    mc = st.monte_carlo("four", psi, FogSpec(arw_deg_sqrt_h=ARW_TINY), AccelSpec(), 40.0, LAT, N_RUNS, 17,
                        n_gyros=n_gyros, index_error=INDEX, fs=2.0)
    assert mc.budget.index_error == pytest.approx(b.index_error, rel=1e-12)
    assert mc.std == pytest.approx(mc.budget.arw, rel=RANDOM_TOL)
    assert _mean_ok(mc, mc.budget.index_error, "four", n_gyros)


@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_random_index_error_monte_carlo_matches_budget(scheme, n):
    """Independent random index errors of 20 arcsec rms per position, drawn afresh for each of 300 runs (seeds
    0-299, through simulate) with ARW 0.0001 deg/sqrt(h): the mean of (error / budget total)^2 lies within
    4 x sqrt(2/300) = 0.33 of 1 (its standard error for a normal error is sqrt(2/n)); the budget's index_noise term
    is 20 arcsec / sqrt(P) for two gyros."""
    psi, sigma = math.radians(-66.0), math.radians(20.0 / 3600.0)
    gyro = FogSpec(arw_deg_sqrt_h=ARW_TINY)
    positions = nf.scheme_positions(scheme, n)
    b = nf.error_budget(positions, psi, LAT, 40.0, st.errors_from_specs(gyro, AccelSpec(), index_noise=sigma), gap=7.0)
    assert b.index_noise == pytest.approx(sigma / math.sqrt(positions.size), rel=1e-12)
    ratios = []
    for seed in range(300):
        gen = np.random.default_rng(seed)
        run = st.simulate(scheme, psi, gyro, AccelSpec(), 40.0, LAT, gen, n_positions=n, fs=2.0,
                          index_error=gen.normal(0.0, sigma, positions.size))
        ratios.append((run.error / b.total) ** 2)
    assert abs(np.mean(ratios) - 1.0) < 4 * math.sqrt(2 / 300)


@pytest.mark.parametrize("scheme,n", SCHEMES)
def test_table_tilt_monte_carlo_matches_budget(scheme, n):
    """Table axis tilted by (0.6, -0.35) deg, ARW 0.0001 deg/sqrt(h), 400 runs on seeds 0-399: the budget of monte_carlo
    carries the levelled tilt's second-order term (5.8 arcsec here for P >= 3, 0 at 0/180 deg); the mean error lies
    within 4 standard errors + 1 % of it; with tilt_correction on the same seeds the mean lies within 4 standard
    errors of 0 and the paired difference (plain - corrected) equals the term (rel 2 %: the corrected fit also uses
    the noisy accelerometer tilt, here noise-free, so the difference is nearly deterministic)."""
    psi, tilt = math.radians(35.0), (math.radians(0.6), math.radians(-0.35))
    kw = dict(n_positions=n, base_pitch=tilt[0], base_roll=tilt[1], fs=2.0, seeds=range(N_RUNS))
    gyro = FogSpec(arw_deg_sqrt_h=ARW_TINY)
    plain = st.monte_carlo(scheme, psi, gyro, AccelSpec(), 40.0, LAT, None, **kw)
    fixed = st.monte_carlo(scheme, psi, gyro, AccelSpec(), 40.0, LAT, None, tilt_correction=True, **kw)
    term = plain.budget.table_tilt
    assert fixed.budget.table_tilt == 0.0
    if scheme == "two":
        assert abs(term) < 1e-12
    else:
        assert abs(term) > 2e-5
        assert np.mean(plain.errors - fixed.errors) == pytest.approx(term, rel=0.02)
    assert _mean_ok(plain, term, scheme, 2)
    assert _mean_ok(fixed, 0.0, scheme, 2)
    with pytest.raises(ValueError, match="level=True"):
        st.simulate(scheme, psi, gyro, AccelSpec(), 40.0, LAT, 1, n_positions=n, level=False, tilt_correction=True)
    with pytest.raises(ValueError, match="one entry per position"):
        st.simulate(scheme, psi, gyro, AccelSpec(), 40.0, LAT, 1, n_positions=n, index_error=[0.0] * 9)
