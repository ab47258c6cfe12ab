"""Tests of the motions' exact truth and of the IMU triad (Book §3.1, §4.9, §5.2, §7.1).

References: the Earth model (fogbook.earth) for Earth rate and gravity, numerical
differentiation of the attitude for body rates, scipy quadrature for the position integral, and
H5's closed-form coning motion.
"""
import math

import numpy as np
import pytest

import fogbook.sim as sim
from fogbook.earth import earth_rate_n, gravity_n, radii, transport_rate_n
from fogbook.rotation import dcm_from_euler, dcm_from_quat
from fogbook.strapdown import navigate, position_error_m

LAT = math.radians(39.9)


def test_static_truth_is_earth_rate_and_gravity_in_body():
    euler = np.radians([1.5, -2.0, 30.0])
    tr = sim.static(10.0, 100.0, LAT, 0.2, 120.0, euler)
    c_nb = dcm_from_euler(euler).T
    np.testing.assert_allclose(tr.rates, np.tile(c_nb @ earth_rate_n(LAT), (tr.n, 1)), rtol=0, atol=1e-18)
    np.testing.assert_allclose(tr.specific_force, np.tile(c_nb @ -gravity_n(LAT, 120.0), (tr.n, 1)), atol=1e-12)
    np.testing.assert_allclose(tr.euler[0], euler, atol=1e-12)
    assert tr.n == 1000 and tr.t[-1] == pytest.approx(10.0)


def test_static_imu_mean_equals_earth_rate_and_gravity():
    euler = np.radians([0.5, 1.0, -45.0])
    tr = sim.static(600.0, 100.0, LAT, euler=euler)
    gyro = sim.FogSpec(arw_deg_sqrt_h=0.005, bias_instability_deg_h=0.003, quant_arcsec=0.05)
    acc = sim.AccelSpec(vrw_ug_sqrt_hz=20.0, bias_instability_ug=5.0)
    d = sim.Imu(gyro, acc).measure(tr, rng=11)
    c_nb = dcm_from_euler(euler).T
    # mean of N samples of white noise: std N/sqrt(T); bias instability adds ~0.664 B at T: allow 5x their sum
    T = 600.0
    tol_g = 5 * (0.005 * math.radians(1) / 60 / math.sqrt(T) + 0.003 * math.radians(1) / 3600)
    tol_a = 5 * (20e-6 * 9.80665 / math.sqrt(T) + 5e-6 * 9.80665)
    np.testing.assert_allclose(d.rates.mean(0), c_nb @ earth_rate_n(LAT), atol=tol_g)
    np.testing.assert_allclose(d.specific_force.mean(0), c_nb @ -gravity_n(LAT), atol=tol_a)


def test_error_free_imu_reproduces_truth_and_misalignment():
    tr = sim.static(1.0, 100.0, LAT, euler=np.radians([2.0, 3.0, 40.0]))
    m = sim.misalignment_matrix(xy=1e-3, zx=-2e-3)
    d = sim.Imu(gyro_mounting=m, accel_mounting=m).measure(tr, rng=0)
    np.testing.assert_allclose(d.dtheta, tr.dtheta @ m.T, rtol=1e-14, atol=1e-20)
    np.testing.assert_allclose(d.dv, tr.dv @ m.T, rtol=1e-14)
    dec = sim.Imu().measure(tr, rng=0, decimate=10)
    np.testing.assert_allclose(dec.dtheta, tr.dtheta.reshape(10, 10, 3).sum(1), rtol=1e-13)
    assert dec.dt == pytest.approx(0.1) and dec.t.size == 11


def test_per_axis_specs_and_scale_factor():
    tr = sim.static(1.0, 10.0, LAT)
    specs = [sim.FogSpec(bias_deg_h=b) for b in (1.0, 2.0, 3.0)]
    d = sim.Imu(gyro=specs).measure(tr, rng=0)
    bias = d.rates.mean(0) - tr.rates.mean(0)
    np.testing.assert_allclose(bias, np.radians([1.0, 2.0, 3.0]) / 3600, rtol=1e-9)
    acc = sim.AccelSpec(scale_factor_ppm=1000.0)
    d = sim.Imu(accel=acc).measure(tr, rng=0)
    np.testing.assert_allclose(d.dv, tr.dv * 1.001, rtol=1e-13)


def test_turntable_positions_give_earth_rate_components():
    yaws = np.radians([0.0, 90.0, 180.0, 270.0])
    tr, windows = sim.turntable(yaws, dwell=20.0, slew=5.0, fs=50.0, lat=LAT)
    w_n = earth_rate_n(LAT)
    for yaw, (a, b) in zip(yaws, windows):
        c_nb = dcm_from_euler([0.0, 0.0, yaw]).T
        np.testing.assert_allclose(tr.rates[a:b], np.tile(c_nb @ w_n, (b - a, 1)), atol=1e-17)
        assert b - a == 1000
    # x gyro sees -omega_N sin(yaw)... components: forward (y) axis sees omega_N cos(yaw)
    y_means = [tr.rates[a:b, 1].mean() for a, b in windows]
    np.testing.assert_allclose(y_means, w_n[1] * np.cos(yaws), atol=1e-17)
    # the yaw slews by 90 deg between positions: the integral of the z rate over a slew is 90 deg
    z_slew = tr.dtheta[windows[0, 1]:windows[1, 0], 2].sum() - w_n[2] * 5.0
    assert z_slew == pytest.approx(math.pi / 2, rel=1e-10)


def test_body_rate_from_euler_matches_numerical_derivative():
    rng = np.random.default_rng(0)
    e = rng.uniform(-1, 1, 3)
    de = rng.uniform(-1, 1, 3)
    h = 1e-6
    c_p, c_m = dcm_from_euler(e + h * de), dcm_from_euler(e - h * de)
    c = dcm_from_euler(e)
    omega_skew = c.T @ (c_p - c_m) / (2 * h)  # C^T dC/dt = [w x]
    w = np.array([omega_skew[2, 1], omega_skew[0, 2], omega_skew[1, 0]])
    np.testing.assert_allclose(sim.motion.body_rate_from_euler(e, de), w, atol=1e-8)


def test_ship_sway_increments_match_fine_quadrature():
    kw = dict(lat=LAT, amplitude=np.radians([5.0, 8.0, 3.0]), period=(7.0, 9.0, 11.0), heave_amplitude=0.5)
    coarse = sim.ship_sway(20.0, 10.0, **kw)
    fine = sim.ship_sway(20.0, 100.0, **kw)
    np.testing.assert_allclose(fine.dtheta.reshape(-1, 10, 3).sum(1), coarse.dtheta, atol=1e-15)
    np.testing.assert_allclose(fine.dv.reshape(-1, 10, 3).sum(1), coarse.dv, atol=1e-12)
    np.testing.assert_allclose(coarse.euler[0], [0.0, 0.0, 0.0], atol=1e-15)


def _navigate(tr):
    """Second-order strapdown velocity update with the exact attitude (midpoint) and trapezoidal gravity/Coriolis."""
    c_bn = dcm_from_quat(tr.q_bn)
    lat, h = tr.pos[:, 0], tr.pos[:, 2]
    w_ie = earth_rate_n(lat)
    w_en = transport_rate_n(lat, h, tr.vel_n)
    extra = gravity_n(lat, h) - np.cross(2 * w_ie + w_en, tr.vel_n)
    # the attitude at the interval midpoint, from half the node rotation
    from fogbook.rotation import dcm_from_rotvec, rotvec_from_dcm
    rel = np.einsum("kji,kjl->kil", c_bn[:-1], c_bn[1:])
    c_mid = c_bn[:-1] @ dcm_from_rotvec(0.5 * rotvec_from_dcm(rel))
    dv_n = np.einsum("kij,kj->ki", c_mid, tr.dv) + 0.5 * (extra[:-1] + extra[1:]) * tr.dt
    return tr.vel_n[0] + np.concatenate([np.zeros((1, 3)), np.cumsum(dv_n, axis=0)])


def test_driven_trajectory_is_consistent_with_strapdown_equations():
    S = sim.Segment
    segs = [S.accelerate(10.0, 10.0), S.cruise(5.0), S.turn(10.0, math.pi / 2), S(10.0, dspeed=5.0, dheight=20.0),
            S.accelerate(5.0, -15.0)]
    errs = []
    for fs in (20.0, 40.0):
        tr = sim.driven(segs, fs, LAT, 0.3, 50.0)
        errs.append(np.max(np.abs(_navigate(tr) - tr.vel_n)))
    # the navigator is second order, the truth is exact: halving dt quarters the error
    assert errs[1] < 1e-4
    assert 3.0 < errs[0] / errs[1] < 5.0
    tr = sim.driven(segs, 20.0, LAT, 0.3, 50.0)
    np.testing.assert_allclose(tr.vel_n[-1], 0.0, atol=1e-12)
    assert tr.pos[-1, 2] == pytest.approx(70.0, abs=1e-9)


def test_driven_angular_increments_match_attitude_and_earth_rate():
    """Attitude check independent of the code's omega formula: over each interval the body rotation
    relative to the rotating nav frame, corrected by that frame's own rotation (Earth rate plus
    transport rate, trapezoid), must equal dtheta up to the third-order terms this reference
    drops (~dt^3 |w| |w'|: 6e-13 rad at 100 Hz). Leaving out the nav-frame rotation would miss by
    |omega_in| dt ~ 6e-7 rad, so the check sees the Earth- and transport-rate terms of the truth."""
    from fogbook.rotation import dcm_from_rotvec, rotvec_from_dcm

    S = sim.Segment
    segs = [S.accelerate(10.0, 20.0), S.cruise(5.0), S.turn(10.0, math.pi / 2), S(10.0, dspeed=5.0, dheight=20.0),
            S.turn(7.0, -1.0), S.accelerate(5.0, -25.0)]
    errs = []
    for fs in (100.0, 200.0):
        tr = sim.driven(segs, fs, LAT, 0.3, 50.0)
        c = dcm_from_quat(tr.q_bn)
        w_in = earth_rate_n(tr.pos[:, 0]) + transport_rate_n(tr.pos[:, 0], tr.pos[:, 2], tr.vel_n)
        c_nn = dcm_from_rotvec(0.5 * (w_in[:-1] + w_in[1:]) * tr.dt)
        rel = np.einsum("kji,kjl,klm->kim", c[:-1], c_nn, c[1:])
        errs.append(np.max(np.abs(rotvec_from_dcm(rel) - tr.dtheta)))
    assert errs[0] < 5e-12
    assert errs[1] < errs[0] / 4  # the residual is the reference's own (third-order) truncation


def test_segment_boundaries_off_the_sample_grid_keep_quadrature_exact():
    # a 10.013 s leg puts every later boundary between samples; summing a 10x finer truth must
    # still reproduce the coarse increments to rounding (without splitting the quadrature at the
    # boundaries the error was 1.6e-5 m/s and 8e-7 rad at 10 Hz)
    S = sim.Segment
    segs = [S.accelerate(10.013, 20.0), S.cruise(5.0), S.turn(10.0, math.pi / 2), S(10.0, dspeed=5.0, dheight=20.0)]
    coarse = sim.driven(segs, 10.0, LAT)
    fine = sim.driven(segs, 100.0, LAT)
    m = coarse.n
    np.testing.assert_allclose(fine.dtheta[: 10 * m].reshape(m, 10, 3).sum(1), coarse.dtheta, rtol=0, atol=1e-15)
    np.testing.assert_allclose(fine.dv[: 10 * m].reshape(m, 10, 3).sum(1), coarse.dv, rtol=0, atol=1e-12)
    tc, _ = sim.turntable([0.0, 1.0, 2.5], dwell=3.013, slew=2.0, fs=10.0, lat=LAT)
    tf, _ = sim.turntable([0.0, 1.0, 2.5], dwell=3.013, slew=2.0, fs=100.0, lat=LAT)
    m = min(tc.n, tf.n // 10)
    np.testing.assert_allclose(tf.dtheta[: 10 * m].reshape(m, 10, 3).sum(1), tc.dtheta[:m], rtol=0, atol=1e-15)
    # a grid that ends past the last leg (20.06 s at 10 Hz -> 201 samples) cruises on: same as an explicit cruise
    segs = [S.accelerate(10.0, 20.0), S.turn(10.06, 1.0)]
    past = sim.driven(segs, 10.0, LAT)
    ref = sim.driven(segs + [S.cruise(1.0)], 100.0, LAT)
    m = past.n
    assert m == 201
    np.testing.assert_allclose(ref.dv[: 10 * m].reshape(m, 10, 3).sum(1), past.dv, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref.vel_n[10 * m], past.vel_n[-1], atol=1e-12)
    r_m, r_n = radii(LAT)
    assert abs(ref.pos[10 * m, 0] - past.pos[-1, 0]) * r_m < 1e-5  # metres; DOP853 at rtol 1e-12
    assert abs(ref.pos[10 * m, 1] - past.pos[-1, 1]) * r_n < 1e-5


def test_driven_position_is_integral_of_velocity():
    from scipy.integrate import simpson

    S = sim.Segment
    tr = sim.driven([S.accelerate(20.0, 20.0), S.turn(30.0, -1.0), S.cruise(10.0)], 100.0, LAT)
    r_m, r_n = radii(tr.pos[:, 0])
    dlat = simpson(tr.vel_n[:, 1] / (r_m + tr.pos[:, 2]), x=tr.t)
    dlon = simpson(tr.vel_n[:, 0] / ((r_n + tr.pos[:, 2]) * np.cos(tr.pos[:, 0])), x=tr.t)
    # about 1 km travelled: 1e-12 rad is 6 um
    assert abs(tr.pos[-1, 0] - tr.pos[0, 0] - dlat) < 1e-12
    assert abs(tr.pos[-1, 1] - tr.pos[0, 1] - dlon) < 1e-12
    # yaw follows the track: heading of v_n equals the body yaw
    yaw = np.arctan2(-tr.vel_n[1:, 0], tr.vel_n[1:, 1])
    np.testing.assert_allclose(np.unwrap(yaw), np.unwrap(tr.euler[1:, 2]), atol=1e-9)


def test_vehicle_sway_reproducible_and_small():
    a = sim.vehicle_sway(5.0, 200.0, LAT, rng=3)
    b = sim.vehicle_sway(5.0, 200.0, LAT, rng=3)
    np.testing.assert_array_equal(a.dtheta, b.dtheta)
    assert np.max(np.abs(a.euler[:, :2])) < 2e-3
    # specific force stays near gravity: engine heave 2e-5 m at 25 Hz -> 0.5 m/s^2 peak
    assert np.max(np.abs(a.specific_force[:, 2] - 9.80)) < 1.0


STEPS = [(5.013, 2.0, 3e-3, 0.0), (12.0, 1.5, 0.0, -2e-3)]  # someone gets in (pitch), someone else (roll)


def test_vehicle_sway_steps_match_closed_form():
    """People getting in: a settling step [dpitch, droll] S((t - t0)/T) added to the attitude.

    Closed forms: (1) the attitude after a step is the step-free attitude of the same seed plus
    [dpitch, droll, 0], before it the same (the steps draw nothing from rng) — to rounding, 1e-15 rad;
    (2) omega_nb^b = [cos(roll) pitch', roll', sin(roll) pitch'] (yaw fixed), so over a pitch step at
    constant roll gamma0 the body-rate integral is dpitch [cos gamma0, 0, sin gamma0] and over a roll step
    [0, droll, 0]. omega_nb^b is obtained from dtheta by removing the Earth rate C_nb omega_ie with the
    trapezoid rule; its error ~ dt^3 omega_ie |attitude''| per interval sums to < 1e-13 rad, tolerance 1e-12.
    (3) boundaries off the sample grid keep the quadrature exact: the 10x finer truth summed equals the
    coarse one to rounding (1e-15 rad, 1e-12 m/s as for the driven motion)."""
    quiet = dict(rocking_rms=(0.0, 0.0, 0.0), engine_amplitude=(0.0, 0.0, 0.0), engine_heave=0.0)
    e0 = np.array([0.01, -0.02, 0.7])
    tr = sim.vehicle_sway(20.0, 100.0, LAT, euler0=e0, rng=0, steps=STEPS, **quiet)
    np.testing.assert_allclose(tr.euler[-1], e0 + [3e-3, -2e-3, 0.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(tr.euler[400], e0, rtol=0, atol=1e-15)
    c = dcm_from_quat(tr.q_bn)
    w_ie = np.einsum("kji,j->ki", c, earth_rate_n(LAT))
    w_nb = tr.dtheta - 0.5 * (w_ie[:-1] + w_ie[1:]) * tr.dt
    np.testing.assert_allclose(w_nb[400:800].sum(0), 3e-3 * np.array([math.cos(e0[1]), 0.0, math.sin(e0[1])]),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(w_nb[1100:1500].sum(0), [0.0, -2e-3, 0.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(w_nb[:400].sum(0), 0.0, atol=1e-12)
    # with rocking: the same seed with and without steps differs by exactly the steps
    rock = sim.vehicle_sway(20.0, 100.0, LAT, rng=4, steps=STEPS)
    free = sim.vehicle_sway(20.0, 100.0, LAT, rng=4)
    np.testing.assert_allclose(rock.euler[-1] - free.euler[-1], [3e-3, -2e-3, 0.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(rock.euler[:500], free.euler[:500], rtol=0, atol=1e-15)
    quiet.pop("rocking_rms")
    coarse = sim.vehicle_sway(20.0, 10.0, LAT, rng=0, steps=STEPS, **quiet)
    fine = sim.vehicle_sway(20.0, 100.0, LAT, rng=0, steps=STEPS, **quiet)
    np.testing.assert_allclose(fine.dtheta.reshape(-1, 10, 3).sum(1), coarse.dtheta, rtol=0, atol=1e-15)
    np.testing.assert_allclose(fine.dv.reshape(-1, 10, 3).sum(1), coarse.dv, rtol=0, atol=1e-12)


def test_vehicle_sway_steps_bad_input():
    with pytest.raises(ValueError, match="steps"):
        sim.vehicle_sway(5.0, 10.0, LAT, steps=[(1.0, 0.0, 1e-3, 0.0)])
    with pytest.raises(ValueError, match="steps"):
        sim.vehicle_sway(5.0, 10.0, LAT, steps=[(-1.0, 1.0, 1e-3, 0.0)])
    with pytest.raises(ValueError, match="degrees"):
        sim.vehicle_sway(5.0, 10.0, LAT, steps=[(1.0, 1.0, 0.5, 0.0)])
    with pytest.raises(ValueError, match="steps"):
        sim.vehicle_sway(5.0, 10.0, LAT, steps=[(1.0, 1.0, 1e-3)])
    with pytest.raises(ValueError, match="steps"):
        sim.vehicle_sway(5.0, 10.0, LAT, steps=[(1.0, float("nan"), 1e-3, 0.0)])


def test_coning_wraps_exact_increments():
    from fogbook.exact_motion import ConingMotion

    alpha, w = math.radians(1.0), 2 * math.pi * 5.0
    tr = sim.coning_motion(alpha, w, 2.0, 200.0)
    motion = ConingMotion(alpha, w)
    x, wt = np.polynomial.legendre.leggauss(12)
    t0 = tr.t[:-1, None] + 0.5 * tr.dt * (1 + x)
    ref = 0.5 * tr.dt * np.einsum("j,kjc->kc", wt, motion.omega_b(t0))
    np.testing.assert_allclose(tr.dtheta, ref, atol=1e-16)
    np.testing.assert_allclose(tr.q_bn, motion.q_ib(tr.t), atol=0)


def test_motion_bad_inputs_raise():
    with pytest.raises(ValueError, match="fs"):
        sim.static(10.0, 0.0, LAT)
    with pytest.raises(ValueError, match="lat"):
        sim.static(10.0, 10.0, 2.0)
    with pytest.raises(ValueError, match="period"):
        sim.ship_sway(10.0, 10.0, LAT, period=(1.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="duration"):
        sim.Segment(0.0)
    with pytest.raises(ValueError, match="speed"):
        sim.driven([sim.Segment.accelerate(1.0, -1.0)], 10.0, LAT)
    with pytest.raises(ValueError, match="heading0"):  # NaN used to hang the position integrator
        sim.driven([sim.Segment.cruise(1.0)], 10.0, LAT, heading0=float("nan"))
    with pytest.raises(TypeError, match="dspeed"):
        sim.Segment(1.0, dspeed="fast")
    with pytest.raises(ValueError, match="pitch"):
        sim.turntable([0.0, 1.0], 1.0, 1.0, 10.0, LAT, pitch=float("nan"))
    with pytest.raises(TypeError, match="gyro"):
        sim.Imu(gyro=[sim.FogSpec()])
    with pytest.raises(ValueError, match="gyro_mounting"):
        sim.Imu(gyro_mounting=np.eye(3) * 2)
    with pytest.raises(ValueError, match="vrw_ug_sqrt_hz"):
        sim.AccelSpec(vrw_ug_sqrt_hz=-1.0)
    tr = sim.static(1.0, 100.0, LAT)
    with pytest.raises(ValueError, match="Nyquist|fs/2"):
        sim.Imu(gyro=sim.FogSpec(sine_amp_deg_h=1.0, sine_freq_hz=50.0)).measure(tr, rng=0)
    with pytest.raises(ValueError, match="temperature"):
        sim.Imu().measure(tr, rng=0, temperature=np.zeros(3))


def test_accelerometer_deterministic_terms_and_gyro_nonlinearity_sign():
    # closed forms written out here: dv = (1 + SF) f dt + K2 (f/g)^2 dt + k_T (T - T_ref) dt + bias dt;
    # the gyro nonlinearity scales |w|, so it is odd in w (a reversed input gives the reversed output)
    from fogbook.units import G0, UG

    tr = sim.static(1.0, 10.0, LAT, euler=np.radians([20.0, -30.0, 10.0]))
    acc = sim.AccelSpec(bias_ug=100.0, scale_factor_ppm=200.0, k2_ug_per_g2=50.0, temp_coeff_ug_per_degC=3.0,
                        temp_ref_degC=20.0)
    d = sim.Imu(accel=acc).measure(tr, rng=0, temperature=25.0)
    f = tr.specific_force
    expect = (1 + 200e-6) * f + 50.0 * UG * (f / G0) ** 2 + 3.0 * UG * 5.0 + 100.0 * UG
    np.testing.assert_allclose(d.specific_force, expect, rtol=1e-13)
    spec = sim.FogSpec(nonlinearity_ppm=100.0, full_scale_deg_s=100.0)
    w = np.radians(np.array([50.0, -50.0]))
    out = sim.apply_gyro_errors(w, spec, 100.0, rng=0)
    np.testing.assert_allclose(out, w * (1 + 100e-6 * 0.5), rtol=1e-14)


def test_motions_recognise_degrees():
    """Angles that are only plausible in degrees (issue 10 item 5) say so and how to convert."""
    with pytest.raises(ValueError, match="lat = 34 .*looks like degrees — convert with fogbook.units"):
        sim.static(10.0, 10.0, 34.0)
    with pytest.raises(ValueError, match="lon = 108.9 .*looks like degrees"):
        sim.static(10.0, 10.0, 0.6, lon=108.9)
    with pytest.raises(ValueError, match="euler .*looks like degrees"):
        sim.static(10.0, 10.0, 0.6, euler=(0.0, 0.0, 90.0))
    with pytest.raises(ValueError, match="amplitude .*looks like degrees"):
        sim.ship_sway(10.0, 10.0, 0.6, amplitude=(5.0, 3.0, 10.0))
    with pytest.raises(ValueError, match="euler0 .*looks like degrees"):
        sim.vehicle_sway(10.0, 10.0, 0.6, euler0=(0.0, 0.0, 30.0), rng=0)
    with pytest.raises(ValueError, match="positions .*looks like degrees"):
        sim.turntable([0.0, 90.0, 180.0], 10.0, 5.0, 10.0, 0.6)
    with pytest.raises(ValueError, match="pitch = 10 .*looks like degrees"):
        sim.turntable([0.0], 10.0, 0.0, 10.0, 0.6, pitch=10.0)
    with pytest.raises(ValueError, match="lat = 45 .*looks like degrees"):
        sim.driven([sim.Segment.cruise(5.0)], 10.0, 45.0)
    # a latitude beyond 90 is not degrees either: the plain range error
    with pytest.raises(ValueError, match="lat must be"):
        sim.static(10.0, 10.0, 100.0)


# ------------------------------------------------------------------------------------ turntable on a tilted base
def test_turntable_tilted_base_earth_rate_and_gravity_closed_form():
    """Table axis tilted in n by base pitch theta_b, roll gamma_b (fixed while the table turns): the base frame
    sees omega^t = [-sg (-st W_N + ct W_U), ct W_N + st W_U, cg (-st W_N + ct W_U)] and
    f^t = g [-sg ct, st, cg ct] (C_x(theta_b) C_y(gamma_b) transposed, written out), and the body at table yaw
    psi sees them turned by C_z(psi)^T: [c x + s y, -s x + c y, z]. A levelled table sees [W_N s, W_N c, W_U].
    So the z gyro reads the same at every position and the horizontal gyros carry a position-dependent share
    of the vertical Earth rate; a table-top tilt (which turns with the table) instead keeps the body tilt.
    Exact: 1e-17 rad/s, 1e-12 m/s^2, attitude 1e-12 rad."""
    yaws = np.radians([0.0, 90.0, 180.0, 270.0, 33.0])
    tb, gb = 0.02, -0.035
    tr, windows = sim.turntable(yaws, 20.0, 5.0, 50.0, LAT, base_pitch=tb, base_roll=gb)
    level, _ = sim.turntable(yaws, 20.0, 5.0, 50.0, LAT)
    top, _ = sim.turntable(yaws, 20.0, 5.0, 50.0, LAT, pitch=tb, roll=gb)
    w_n, w_u = earth_rate_n(LAT)[1:]
    g = -gravity_n(LAT)[2]
    st, ct, sg, cg = math.sin(tb), math.cos(tb), math.sin(gb), math.cos(gb)
    x, y, z = -sg * (-st * w_n + ct * w_u), ct * w_n + st * w_u, cg * (-st * w_n + ct * w_u)
    fx, fy, fz = -g * sg * ct, g * st, g * cg * ct
    for psi, (a, b) in zip(yaws, windows):
        c, s = math.cos(psi), math.sin(psi)
        np.testing.assert_allclose(tr.rates[a:b], np.tile([c * x + s * y, -s * x + c * y, z], (b - a, 1)),
                                   rtol=0, atol=1e-17)
        np.testing.assert_allclose(level.rates[a:b], np.tile([w_n * s, w_n * c, w_u], (b - a, 1)), rtol=0,
                                   atol=1e-17)
        np.testing.assert_allclose(tr.specific_force[a:b], np.tile([c * fx + s * fy, -s * fx + c * fy, fz], (b - a, 1)),
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(dcm_from_quat(tr.q_bn[a]), dcm_from_euler([tb, gb, 0.0]) @ dcm_from_euler([0, 0, psi]),
                                   rtol=0, atol=1e-12)
    a0, b0 = windows[0]
    np.testing.assert_allclose(top.rates[a0:b0], tr.rates[a0:b0], rtol=0, atol=1e-17)   # same attitude at yaw 0
    a1, b1 = windows[1]
    assert abs(top.rates[a1, 2] - tr.rates[a1, 2]) > 1e-3 * w_u                          # not elsewhere
    # the horizontal x gyro differs from the levelled reading by ~ the tilt times W_U, changing with psi
    dx = [tr.rates[a, 0] - level.rates[a, 0] for a, _ in windows[:4]]
    assert np.ptp(dx) > 0.03 * w_u


def test_turntable_tilted_rotating_base_increments_match_attitude():
    """Base tilt, table-top tilt, slews and a base turning at (1e-3, -2e-3, 5e-4) rad/s: over each interval the
    body rotation relative to n, corrected by the Earth rate, equals dtheta to the reference's own third-order
    truncation (< 1e-10 rad at 100 Hz, 8x smaller at 200 Hz); without the base rate < 5e-12 rad. The truth's
    final attitude is exp([w t] x) C_nt0 C_z(psi_last) C_x C_y (1e-12 rad)."""
    from fogbook.rotation import dcm_from_rotvec, rotvec_from_dcm

    yaws = np.radians([0.0, 90.0, 180.0, 270.0])
    w_base = np.array([1e-3, -2e-3, 5e-4])
    for rate, tol in (((0.0, 0.0, 0.0), 5e-12), (w_base, 1e-10)):
        errs = []
        for fs in (100.0, 200.0):
            tr, _ = sim.turntable(yaws, 20.0, 5.0, fs, LAT, pitch=0.01, roll=0.02, base_pitch=0.02, base_roll=-0.03,
                                  base_rate=rate)
            c = dcm_from_quat(tr.q_bn)
            c_nn = dcm_from_rotvec(np.tile(earth_rate_n(LAT) * tr.dt, (tr.n, 1)))
            rel = np.einsum("kji,kjl,klm->kim", c[:-1], c_nn, c[1:])
            errs.append(np.max(np.abs(rotvec_from_dcm(rel) - tr.dtheta)))
        assert errs[0] < tol and errs[1] < errs[0] / 4
        end = dcm_from_rotvec(np.asarray(rate) * tr.t[-1]) @ dcm_from_euler([0.02, -0.03, 0.0]) @ dcm_from_euler(
            [0.01, 0.02, yaws[-1]])
        np.testing.assert_allclose(dcm_from_quat(tr.q_bn[-1]), end, rtol=0, atol=1e-12)


def test_turntable_base_tilt_bad_inputs():
    """Base tilt: degrees recognised, NaN and out-of-range refused, a tilt that reaches 90 deg refused."""
    with pytest.raises(ValueError, match="base_pitch = 5 .*looks like degrees"):
        sim.turntable([0.0, 1.0], 10.0, 2.0, 10.0, LAT, base_pitch=5.0)
    with pytest.raises(ValueError, match="base_roll = 30 .*looks like degrees"):
        sim.turntable([0.0, 1.0], 10.0, 2.0, 10.0, LAT, base_roll=30.0)
    with pytest.raises(ValueError, match="base_pitch"):
        sim.turntable([0.0, 1.0], 10.0, 2.0, 10.0, LAT, base_pitch=float("nan"))
    with pytest.raises(ValueError, match="base_rate"):
        sim.turntable([0.0, 1.0], 10.0, 2.0, 10.0, LAT, base_rate=(0.0, 1e-3))
    with pytest.raises(ValueError, match="base_rate"):
        sim.turntable([0.0, 1.0], 10.0, 2.0, 10.0, LAT, base_rate=(0.0, np.nan, 0.0))
    with pytest.raises(ValueError, match="from level"):
        sim.turntable([0.0, 1.0], 10.0, 2.0, 10.0, LAT, base_pitch=1.0, pitch=0.6)
    with pytest.raises(ValueError, match="from level"):
        sim.turntable([0.0, 1.0], 10.0, 2.0, 10.0, LAT, base_rate=(0.1, 0.0, 0.0))


# ------------------------------------------------------------------------------------ 6-DOF moored ship
_SHIP = dict(euler0=(0.01, -0.02, 0.7), amplitude=np.radians([4.0, 6.0, 2.0]), period=(8.0, 10.0, 12.0),
             phase=(0.3, 1.0, 2.0), linear_amplitude=(0.3, 0.4, 0.5), linear_period=(9.0, 11.0, 7.0),
             linear_phase=(0.5, 1.5, 2.5), lever_arm=(1.0, 2.0, 1.5))


def test_body_rate_derivative_matches_numerical_derivative():
    """d/dt of body_rate_from_euler along a quadratic Euler path, against a central difference (h = 1e-5:
    truncation ~h^2 = 1e-10)."""
    rng = np.random.default_rng(3)
    e, r, a = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    w = lambda s: sim.motion.body_rate_from_euler(e + r * s + 0.5 * a * s * s, r + a * s)
    h = 1e-5
    np.testing.assert_allclose(sim.motion._body_rate_derivative(e, r, a), (w(h) - w(-h)) / (2 * h), atol=1e-9)


def test_moored_ship_increments_integrate_back_to_the_truth():
    """The exact increments of the 6-DOF ship (several degrees of sway, 0.3-0.5 m heave/surge/sway, 2.7 m
    lever arm), navigated with fogbook.strapdown.navigate from the true initial state, give back the truth's
    velocity and position; the error is the navigator's own and falls with dt at its order (velocity about
    third, position second order: ratios 8 and 4 per halving, measured 7.96 and 4.03), so the truth is
    consistent to far beyond that."""
    errs = []
    for fs in (50.0, 100.0):
        tr = sim.moored_ship(120.0, fs, LAT, **_SHIP)
        nav = navigate(tr.dtheta, tr.dv, tr.dt, att0=tr.q_bn[0], vel0=tr.vel_n[0], pos0=tr.pos[0], n_samples=2)
        k = np.arange(0, tr.n + 1, 2)
        errs.append((np.max(np.abs(nav.vel_n - tr.vel_n[k])),
                     np.max(np.abs(position_error_m(nav.pos, tr.pos[k]))),
                     np.max(np.abs(np.degrees(nav.euler - tr.euler[k])))))
    (v50, p50, a50), (v100, p100, a100) = errs
    assert v100 < 5e-8 and p100 < 5e-5 and a100 < 1e-7
    assert 6.0 < v50 / v100 < 10.0
    assert 3.0 < p50 / p100 < 5.0


def test_moored_ship_velocity_is_the_derivative_of_the_position():
    """Central differences of the geodetic position (in metres) equal the truth velocity to the difference's
    own truncation, (w dt)^2/6 of the velocity (< 1e-5 m/s at 100 Hz for periods >= 7 s), and the IMU's
    displacement is the hull's plus C_bn r (independent of the code's derivative formulas)."""
    tr = sim.moored_ship(30.0, 100.0, LAT, **_SHIP)
    r_m, r_n = radii(LAT)
    dpos = np.stack([(tr.pos[2:, 1] - tr.pos[:-2, 1]) * (r_n + tr.pos[1:-1, 2]) * np.cos(tr.pos[1:-1, 0]),
                     (tr.pos[2:, 0] - tr.pos[:-2, 0]) * (r_m + tr.pos[1:-1, 2]),
                     tr.pos[2:, 2] - tr.pos[:-2, 2]], axis=1) / (2 * tr.dt)
    np.testing.assert_allclose(dpos, tr.vel_n[1:-1], atol=2e-5)
    # angular sway and lever arm only: the IMU moves by C_bn(t) r - C_bn(0) r
    ang = dict(_SHIP, linear_amplitude=(0.0, 0.0, 0.0))
    tr = sim.moored_ship(30.0, 10.0, LAT, **ang)
    C = dcm_from_quat(tr.q_bn)
    d = C @ np.asarray(_SHIP["lever_arm"])
    east = (tr.pos[:, 1] - tr.pos[0, 1]) * (r_n + 0.0) * np.cos(LAT)
    north = (tr.pos[:, 0] - tr.pos[0, 0]) * (r_m + 0.0)
    np.testing.assert_allclose(np.stack([east, north, tr.pos[:, 2] - tr.pos[0, 2]], 1), d - d[0], atol=1e-6)


def test_moored_ship_without_linear_motion_is_ship_sway():
    """No linear motion and no lever arm: the same increments as ship_sway (rounding: 1e-15 rad, 1e-12 m/s)."""
    kw = dict(euler0=_SHIP["euler0"], amplitude=_SHIP["amplitude"], period=_SHIP["period"], phase=_SHIP["phase"])
    a = sim.moored_ship(20.0, 25.0, LAT, **kw)
    b = sim.ship_sway(20.0, 25.0, LAT, **kw)
    np.testing.assert_allclose(a.dtheta, b.dtheta, atol=1e-15)
    np.testing.assert_allclose(a.dv, b.dv, atol=1e-12)
    np.testing.assert_allclose(a.vel_n, 0.0, atol=1e-15)


def test_moored_ship_bad_inputs():
    with pytest.raises(ValueError, match="linear_amplitude"):
        sim.moored_ship(10.0, 10.0, LAT, linear_amplitude=(-0.1, 0.0, 0.0))
    with pytest.raises(ValueError, match="metres"):
        sim.moored_ship(10.0, 10.0, LAT, lever_arm=(1000.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="period"):
        sim.moored_ship(10.0, 10.0, LAT, linear_period=(0.0, 1.0, 1.0))
