"""Tests of fogbook.alignment (Book §3.1–§3.3, §5.2–§5.5) against independent references: exact static
truth, the first-order error formulas derived in the module docstring, the closed-form gravity
velocity checked by quadrature, the simulator's exact swaying-base truth and the real PSINS record."""
import math
import warnings

import numpy as np
import pytest

from fogbook import alignment as al
from fogbook import earth
from fogbook.data import find_psins_file, read_psins_imu
from fogbook.ins_errors import STATE, discretize
from fogbook.rotation import dcm_from_euler, dcm_from_quat, dcm_from_rotvec, skew
from fogbook.sim import AccelSpec, FogSpec, Imu, driven, moored_ship, Segment, static, turntable, vehicle_sway
from fogbook.studies.alignment import ship_motion
from fogbook.units import ARCSEC, DEG, to_si

LAT = 34.0 * DEG


def _static_means(euler, lat=LAT, accel_bias=np.zeros(3), gyro_bias=np.zeros(3)):
    C = dcm_from_euler(euler)
    f = C.T @ np.array([0.0, 0.0, float(earth.normal_gravity(lat))]) + accel_bias
    w = C.T @ earth.earth_rate_n(lat) + gyro_bias
    return C, f, w


def _random_euler(gen):
    return np.array([gen.uniform(-1.2, 1.2), gen.uniform(-3.0, 3.0), gen.uniform(-np.pi, np.pi)])


def test_coarse_align_is_exact_without_errors():
    """Error-free means give the true attitude to rounding (< 1e-6 arcsec) for random attitudes."""
    gen = np.random.default_rng(1)
    for _ in range(20):
        C, f, w = _static_means(_random_euler(gen))
        assert np.max(np.abs(al.attitude_error(al.coarse_align(f, w, LAT), C))) < 1e-6 * ARCSEC


def test_coarse_align_errors_match_formulas():
    """phi from biased means equals the first-order formulas within 1 arcsec (the neglected terms are of
    order phi^2 ~ 1e-6 rad = 0.2 arcsec for 100 ug and 0.01 deg/h), for random attitudes and biases."""
    gen = np.random.default_rng(2)
    for _ in range(30):
        e = _random_euler(gen)
        ab = gen.uniform(-100, 100, 3) * 1e-6 * 9.80665
        gb = to_si(gen.uniform(-0.01, 0.01, 3), "deg/h")
        lat = gen.uniform(-60, 60) * DEG
        C, f, w = _static_means(e, lat, ab, gb)
        phi = al.attitude_error(al.coarse_align(f, w, lat), C)
        pred = al.coarse_align_errors(C, ab, gb, lat)
        assert np.max(np.abs(phi - pred)) < 1.0 * ARCSEC


def test_attitude_error_convention():
    """C = (I - [phi x]) C_true to first order gives back phi (tolerance: phi^2 = 1e-10 rad)."""
    C_true = dcm_from_euler([0.1, -0.2, 1.0])
    phi = np.array([1e-5, -2e-5, 3e-5])
    C = dcm_from_rotvec(-phi) @ C_true
    assert np.allclose(al.attitude_error(C, C_true), phi, atol=1e-12)
    assert np.allclose((np.eye(3) - skew(phi)) @ C_true, C, atol=1e-9)


def test_inertial_gravity_velocity_matches_quadrature():
    """Closed form of V^in0 against Simpson quadrature of exp([w tau x]) [0,0,g] (rel. 1e-10)."""
    from scipy.integrate import simpson

    t = 500.0
    tau = np.linspace(0, t, 2001)
    g = float(earth.normal_gravity(LAT))
    rot = dcm_from_rotvec(tau[:, None] * earth.earth_rate_n(LAT)) @ np.array([0, 0, g])
    ref = simpson(rot, x=tau, axis=0)
    assert np.allclose(al.inertial_gravity_velocity(t, LAT), ref, rtol=1e-10, atol=1e-9)


def test_static_align_on_simulated_static_record():
    """The static record of the simulator (exact increments) aligns to < 1e-3 arcsec."""
    e = [0.02, -0.01, 2.0]
    tr = static(30.0, 50.0, LAT, euler=e)
    r = al.static_align(tr.dtheta, tr.dv, tr.dt, LAT)
    assert np.max(np.abs(al.attitude_error(r.C_bn, dcm_from_euler(e)))) < 1e-3 * ARCSEC
    assert r.euler_history.shape == (r.t.size, 3)
    assert "static" in r.summary()


@pytest.fixture(scope="module")
def sway_errors():
    """Inertial-frame alignment of a noise-free 6/4/3 deg swaying base (8-12 s periods), 120 s, at
    25-200 Hz with 1-3 sample coning compensation (Wahba fit)."""
    out = {}
    for fs in (25.0, 50.0, 100.0, 200.0):
        tr = ship_motion(120.0, fs, (6.0, 4.0, 3.0))
        C_true = dcm_from_quat(tr.q_bn[-1])
        for n in (1, 2):
            r = al.inertial_frame_align(tr.dtheta, tr.dv, tr.dt, LAT, n_samples=n, fit="wahba")
            out[fs, n] = np.max(np.abs(al.attitude_error(r.C_bn, C_true)))
    return out


def test_inertial_frame_reaches_arcsec_at_100hz(sway_errors):
    """Several degrees of sway, no sensor errors: arcsecond-level error at 100 Hz (measured 0.6-0.9")."""
    assert sway_errors[100.0, 1] < 1.5 * ARCSEC
    assert sway_errors[100.0, 2] < 1.5 * ARCSEC


def test_inertial_frame_error_falls_with_sampling_interval(sway_errors):
    """The error falls monotonically as dt shrinks: at second order (log-log slope 1.8-2.2) without coning
    and sculling compensation (1 sample), faster with the 2-sample algorithm, whose velocity increment
    carries the rotation term dtheta x (dtheta x dV)/6 (slope above 2.5: halfway to third order)."""
    for n, (lo, hi) in ((1, (1.8, 2.2)), (2, (2.5, 3.5))):
        e = np.array([sway_errors[fs, n] for fs in (25.0, 50.0, 100.0, 200.0)])
        assert np.all(np.diff(e) < 0)
        slope = np.polyfit(np.log(1 / np.array([25.0, 50.0, 100.0, 200.0])), np.log(e), 1)[0]
        assert lo < slope < hi


def test_velocity_rotation_term_cuts_multi_sample_error():
    """With the rotation term dtheta x (dtheta x dV)/6 in the velocity increment the 2- and 3-sample
    errors on the 6/4/3 deg sway at 100 Hz are about 0.001 arcsec (measured 0.0002 and 0.001; without
    the term they were 0.88 and 1.99 arcsec, n^2 times one coefficient): bound 0.01 arcsec."""
    tr = ship_motion(120.0, 100.0, (6.0, 4.0, 3.0))
    for n in (2, 3):
        r = al.inertial_frame_align(tr.dtheta, tr.dv, tr.dt, LAT, n_samples=n, fit="wahba")
        C_true = dcm_from_quat(tr.q_bn[int(round(r.duration / tr.dt))])
        assert np.max(np.abs(al.attitude_error(r.C_bn, C_true))) < 0.01 * ARCSEC


def test_inertial_frame_two_point_and_history():
    """Two-point fit also reaches arcsec level; the history converges to the final value."""
    tr = ship_motion(90.0, 100.0, (5.0, 5.0, 2.0))
    r = al.inertial_frame_align(tr.dtheta, tr.dv, tr.dt, LAT, fit="two-point", history_step=10.0)
    assert np.max(np.abs(al.attitude_error(r.C_bn, dcm_from_quat(tr.q_bn[-1])))) < 2.0 * ARCSEC
    assert r.t[0] >= 30.0 and r.t[-1] == pytest.approx(90.0)
    assert np.allclose(r.euler_history[-1], r.euler)


def test_sway_compensation_removes_level_error():
    """Noise-free rocking vehicle (simulator default rocking, 120 s): the static method's level error is
    the sway (tens of arcsec); the compensated one's is below 15 % of it and 10 arcsec (what is left is
    the heading error's effect on the Earth-rate removal, dpsi W cos L level_window/2); both heading
    errors follow the net-sway term -Delta_E/(T W cos L) within 10 % (measured 3-5 %)."""
    tr = vehicle_sway(120.0, 50.0, LAT, euler0=(0.01, -0.02, 0.7), rng=4)
    C_end = dcm_from_quat(tr.q_bn[-1])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = al.static_align(tr.dtheta, tr.dv, tr.dt, LAT)
    with pytest.warns(UserWarning, match="whole sway periods"):      # the net sway gives degrees of heading
        c = al.sway_compensated_align(tr.dtheta, tr.dv, tr.dt, LAT)
    es, ec = al.attitude_error(s.C_bn, C_end), al.attitude_error(c.C_bn, C_end)
    assert np.hypot(*ec[:2]) < min(10 * ARCSEC, 0.15 * np.hypot(*es[:2]))
    delta = al.attitude_error(dcm_from_quat(tr.q_bn[0]), C_end)        # C_end = exp([delta x]) C_0
    pred = -delta[0] / (120.0 * earth.OMEGA_IE * math.cos(LAT))
    assert ec[2] == pytest.approx(pred, rel=0.1)
    assert es[2] == pytest.approx(pred, rel=0.1)


def test_fine_alignment_reaches_observability_limits():
    """Biased IMU on a rocking vehicle, 60 s coarse + 540 s Kalman: the final level errors equal
    -nabla_N/g, nabla_E/g within 3 arcsec and the heading -eps_E/(W cos L) + nabla_E tan L/g within
    2 % + 5 arcsec (the sway and the non-linear terms); the filter's 1-sigma covers the error."""
    gb, ab = np.array([0.02, -0.01, 0.01]), np.array([100.0, -50.0, 80.0])
    tr = vehicle_sway(600.0, 50.0, LAT, euler0=(0.01, -0.02, 0.7), rng=1)
    d = Imu(gyro=[FogSpec(bias_deg_h=b) for b in gb], accel=[AccelSpec(bias_ug=b) for b in ab]).measure(tr, rng=1)
    res = al.self_align(d.dtheta, d.dv, d.dt, LAT, coarse_time=60.0, gyro_bias_sigma=to_si(0.05, "deg/h"),
                        accel_bias_sigma=to_si(300.0, "ug"), vel_noise=1e-3)
    C_true = dcm_from_quat(tr.q_bn[res.n_used])
    err = al.attitude_error(res.C_bn, C_true)
    lim = al.coarse_align_errors(C_true, to_si(ab, "ug"), to_si(gb, "deg/h"), LAT)
    assert np.all(np.abs(err[:2] - lim[:2]) < 3 * ARCSEC)
    assert abs(err[2] - lim[2]) < 0.02 * abs(lim[2]) + 5 * ARCSEC
    assert np.all(np.abs(err) < 3 * res.sigma)
    assert res.t_end == pytest.approx(600.0)


def test_fine_alignment_markov_model_runs():
    """The first-order Markov gyro model gives a finite, consistent filter on a static record."""
    tr = static(120.0, 20.0, LAT, euler=(0.0, 0.0, 1.0))
    d = Imu(gyro=FogSpec(bias_deg_h=0.01)).measure(tr, rng=0)
    r = al.fine_align(d.dtheta, d.dv, d.dt, LAT, dcm_from_euler((1e-4, -1e-4, 1.0 + 1e-3)),
                      gyro_model="markov", gyro_tc=100.0, gyro_bias_sigma=to_si(0.02, "deg/h"))
    assert r.gyro_model == "markov" and np.all(np.isfinite(r.sigma))
    assert r.sigma.shape == (r.t.size, 12)


def test_self_align_hand_over_to_navigation():
    """Error-free static record: self-alignment then navigation keeps the velocity below 1 mm/s for 60 s."""
    tr = static(180.0, 50.0, LAT, euler=(0.01, 0.02, -1.0))
    res = al.self_align(tr.dtheta, tr.dv, tr.dt, LAT, duration=120.0, vel_noise=1e-3)
    nav = al.navigate_after_alignment(res, tr.dtheta, tr.dv, tr.dt, tr.pos[0], vertical="fixed")
    assert nav.t[0] == pytest.approx(res.t_end)
    assert np.max(np.abs(nav.vel_n)) < 1e-3
    coarse_only = al.self_align(tr.dtheta, tr.dv, tr.dt, LAT, fine=None, coarse="static")
    assert coarse_only.fine is None and np.all(np.isnan(coarse_only.sigma))


def test_choose_gyro_model():
    """A 50-s Markov bias (sigma 0.5 deg/h) is 'markov' for a 300-s window; a constant bias with white
    noise is 'constant' (its Allan deviation falls all the way)."""
    tr = static(2000.0, 10.0, LAT)
    mk = Imu(gyro=FogSpec(markov_sigma_deg_h=0.5, markov_tc_s=50.0, arw_deg_sqrt_h=0.001)).measure(tr, rng=1)
    cs = Imu(gyro=FogSpec(bias_deg_h=0.1, arw_deg_sqrt_h=0.01)).measure(tr, rng=1)
    m = al.choose_gyro_model(mk.rates, 10.0, 300.0)
    c = al.choose_gyro_model(cs.rates, 10.0, 300.0)
    assert m.model == "markov" and c.model == "constant"
    assert np.all((m.tau_s > 10) & (m.tau_s < 200))
    assert "AR(1)" in m.summary()


# ----------------------------------------------------------------------------------------- real record
@pytest.fixture(scope="module")
def record():
    path = find_psins_file()
    assert path is not None, "data/psins/lasergyro.imu ships with the repository"
    return read_psins_imu(path)


def test_real_record_methods_agree(record):
    """First 300 s of the RLG record: the inertial-frame fits and the self-alignment agree within 0.25 deg
    in heading (the Kalman heading 1-sigma there, set by a 0.05 deg/h gyro-bias prior, is 0.24 deg)
    and 20 arcsec in level (a 100 ug accelerometer bias moves the level by 20 arcsec)."""
    n = 30000
    th, dv = record.dtheta[:n], record.dv[:n]
    eul = [al.inertial_frame_align(th, dv, record.dt, record.lat, h=record.h, fit=f).euler
           for f in ("two-point", "wahba")]
    sa = al.self_align(th, dv, record.dt, record.lat, h=record.h, vel_noise=0.01, arw=to_si(0.005, "deg/sqrt(h)"),
                       vrw=to_si(50.0, "ug/sqrt(Hz)"), gyro_bias_sigma=to_si(0.05, "deg/h"),
                       accel_bias_sigma=to_si(300.0, "ug"))
    eul.append(sa.euler)
    e = np.array(eul)
    spread = e.max(0) - e.min(0)
    assert spread[2] < 0.25 * DEG
    assert np.all(spread[:2] < 20 * ARCSEC)
    assert sa.sigma[2] < 0.3 * DEG


def test_real_record_stable_under_window(record):
    """The inertial-frame heading on four sub-windows of the first 300 s varies by < 0.15 deg; the static
    method's varies by degrees (the sway's net rotation), which is why it is not used on this record."""
    yaws, static_yaws = [], []
    for a, b in ((0, 150), (150, 300), (0, 200), (100, 300)):
        sl = slice(a * 100, b * 100)
        yaws.append(al.inertial_frame_align(record.dtheta[sl], record.dv[sl], record.dt, record.lat,
                                            fit="wahba").yaw)
        static_yaws.append(al.static_align(record.dtheta[sl], record.dv[sl], record.dt, record.lat,
                                           check_motion=False).yaw)
    assert np.ptp(yaws) < 0.15 * DEG
    assert np.ptp(static_yaws) > 2 * DEG


# ----------------------------------------------------------------------------------------- bad input
@pytest.fixture(scope="module")
def still():
    return static(60.0, 50.0, LAT, euler=(0.0, 0.0, 0.5))


def test_too_short_window(still):
    with pytest.raises(ValueError, match="needs at least 10 s"):
        al.static_align(still.dtheta[:200], still.dv[:200], still.dt, LAT)
    with pytest.raises(ValueError, match="needs at least 30 s"):
        al.inertial_frame_align(still.dtheta[:1000], still.dv[:1000], still.dt, LAT)
    with pytest.raises(ValueError, match="no time for fine alignment"):
        al.self_align(still.dtheta, still.dv, still.dt, LAT, coarse_time=60.0)


def test_latitude_near_pole_and_degrees(still):
    with pytest.raises(ValueError, match="pole"):
        al.static_align(still.dtheta, still.dv, still.dt, 86.0 * DEG)
    with pytest.raises(ValueError, match="pole"):
        al.coarse_align([0, 0, 9.8], [0, 1e-5, 7e-5], math.pi / 2)
    with pytest.raises(ValueError, match="degrees"):
        al.inertial_frame_align(still.dtheta, still.dv, still.dt, 34.0)


def test_nan_in_record(still):
    th = still.dtheta.copy()
    th[100, 1] = np.nan
    with pytest.raises(ValueError, match="dtheta"):
        al.static_align(th, still.dv, still.dt, LAT)
    with pytest.raises(ValueError, match="dtheta"):
        al.inertial_frame_align(th, still.dv, still.dt, LAT)


def test_moving_data_to_static_method():
    """A drive (accelerating, turning) is refused; a turning table too; rocking only warns."""
    tr = driven([Segment(20.0, dspeed=10.0), Segment(20.0, dheading=1.0)], 50.0, LAT)
    with pytest.raises(ValueError, match="moving|turning"):
        al.static_align(tr.dtheta, tr.dv, tr.dt, LAT)
    tt, _ = turntable([0.0, 3.0], 10.0, 10.0, 50.0, LAT)
    with pytest.raises(ValueError, match="turning"):
        al.static_align(tt.dtheta, tt.dv, tt.dt, LAT)
    rock = vehicle_sway(60.0, 50.0, LAT, rng=1, rocking_rms=(3e-3, 3e-3, 6e-4))
    with pytest.warns(UserWarning, match="sway_compensated_align"):
        al.static_align(rock.dtheta, rock.dv, rock.dt, LAT)


def test_wrong_units(still):
    with pytest.raises(ValueError, match="velocity increments in m/s"):
        al.static_align(still.dtheta, still.dv / 9.8, still.dt, LAT)
    with pytest.raises(ValueError, match="in seconds"):
        al.static_align(still.dtheta, still.dv, 10.0, LAT)
    with pytest.raises(ValueError, match="fit"):
        al.inertial_frame_align(still.dtheta, still.dv, still.dt, LAT, fit="best")


def test_net_rotation_and_its_heading_error_on_a_settling_step():
    """People getting in (vehicle_sway steps, no rocking, exact truth). References: the truth's own net
    rotation attitude_error(C_start, C_end), which net_rotation_n must reproduce from the gyros to the
    terms it drops (Earth rate taken off with the end attitude: |Delta| W t ~ 2.2e-3 * 7.3e-5 * 50 = 8e-6 rad;
    the steps do not commute: ~1e-6 rad; tolerance 1e-5 rad, 0.5 % of Delta); and static_align's heading,
    which must follow -atan2(Delta_E/T, W cos L + Delta_N/T) to the
    tilt coupling phi_N tan L it leaves out (~1 % here: tolerance 2 %) while the first-order -Delta_E/(T W cos L)
    is off by > 20 % (Delta_N/T = 0.4 W cos L)."""
    quiet = dict(rocking_rms=(0.0, 0.0, 0.0), engine_amplitude=(0.0, 0.0, 0.0), engine_heave=0.0)
    tr = vehicle_sway(90.0, 20.0, LAT, euler0=(0.01, -0.02, 0.7), rng=0,
                      steps=[(30.0, 2.0, 2e-3, 0.0), (50.5, 1.5, 0.0, 1e-3)], **quiet)
    C0, C1 = dcm_from_quat(tr.q_bn[0]), dcm_from_quat(tr.q_bn[-1])
    delta = al.net_rotation_n(tr.dtheta, tr.dt, LAT, C1)
    np.testing.assert_allclose(delta, al.attitude_error(C0, C1), rtol=0, atol=1e-5)
    phi_u = al.net_rotation_heading_error(delta, 90.0, LAT)
    st = al.static_align(tr.dtheta, tr.dv, tr.dt, LAT, check_motion=False)
    measured = al.attitude_error(st.C_bn, C1)[2]
    assert measured == pytest.approx(phi_u, rel=0.02)
    first_order = -delta[0] / (90.0 * earth.OMEGA_IE * math.cos(LAT))
    assert abs(first_order / measured - 1.0) > 0.2
    # small rotations: the full form reduces to the first-order formula
    small = np.array([1e-7, 2e-7, 0.0])
    assert al.net_rotation_heading_error(small, 300.0, LAT) == pytest.approx(
        -1e-7 / (300.0 * earth.OMEGA_IE * math.cos(LAT)), rel=2e-2)


def test_net_rotation_bad_inputs():
    with pytest.raises(ValueError, match="lat"):
        al.net_rotation_heading_error(np.zeros(3), 100.0, 89.0 * DEG)
    with pytest.raises(ValueError, match="duration"):
        al.net_rotation_heading_error(np.zeros(3), 0.0, LAT)
    with pytest.raises(ValueError, match="delta_n"):
        al.net_rotation_heading_error(np.zeros(2), 100.0, LAT)
    with pytest.raises(ValueError, match="dtheta"):
        al.net_rotation_n(np.full((10, 3), np.nan), 0.01, LAT, np.eye(3))
    with pytest.raises(ValueError, match="C_bn"):
        al.net_rotation_n(np.zeros((10, 3)), 0.01, LAT, np.eye(2))


def test_real_record_static_heading_offset_is_the_net_rotation(record):
    """On the real parked RLG record the static-minus-inertial-frame yaw (1 to 19 deg over 150-300 s windows) is
    predicted by the gyro-measured net rotation through net_rotation_heading_error within 0.1 deg (measured
    0.046 deg; an RLG bias of 0.005 deg/h alone gives 0.02 deg of heading, the inertial-frame reference its own
    spread of a few hundredths)."""
    for T in (150.0, 200.0, 300.0):
        n = int(round(T / record.dt))
        th, dv = record.dtheta[:n], record.dv[:n]
        ref = al.inertial_frame_align(th, dv, record.dt, record.lat, h=record.h, fit="wahba")
        st = al.static_align(th, dv, record.dt, record.lat, check_motion=False)
        delta = al.net_rotation_n(th, record.dt, record.lat, ref.C_bn)
        measured = np.angle(np.exp(1j * (st.yaw - ref.yaw)))
        assert abs(measured + al.net_rotation_heading_error(delta, T, record.lat)) < 0.1 * DEG


# ----------------------------------------------------------------------------------------- sanity checks (issue 23)
def _small_sway(T):
    """0.05 deg of sway on all three axes at one 10-s period (noise-free): a window of T s holds T/10 periods."""
    return ship_motion(T, 50.0, (0.05, 0.05, 0.05), periods=(10.0, 10.0, 10.0))


def test_sway_method_warns_when_the_window_is_not_whole_periods():
    """63 and 65 s hold 6.3 and 6.5 periods: the sway-compensated heading is off by 10-13 deg (the net rotation
    read as Earth rate) and the method warns; 60 s (six periods) is quiet. The accelerometer prediction
    sway_heading_error follows the truth's net-rotation formula -atan2(Delta_E/T, W cos L + Delta_N/T) within
    6 %: three passes leave (level_window/T)^3 = 3 % at 63 s, 0.4 % at 125 s, and the tilt's projection with
    the mean attitude a further ~1 %. The method's own error differs from both by the gyro sum's coning term
    (net_rotation_n), which the accelerometers cannot see: as a heading, about a^2 Omega / (2 W cos L) = 817 arcsec
    for a = 0.05 deg at 10 s, whatever T (1049 arcsec over six whole periods, measured); bound three times that."""
    for T in (63.0, 65.0, 125.0):
        tr = _small_sway(T)
        C_end = dcm_from_quat(tr.q_bn[-1])
        with pytest.warns(UserWarning, match="whole sway periods"):
            c = al.sway_compensated_align(tr.dtheta, tr.dv, tr.dt, LAT)
        truth = al.net_rotation_heading_error(al.attitude_error(dcm_from_quat(tr.q_bn[0]), C_end), T, LAT)
        pred = al.sway_heading_error(tr.dtheta, tr.dv, tr.dt, LAT)
        assert abs(truth) > 5 * DEG
        assert pred == pytest.approx(truth, rel=0.06)
        coning = (0.05 * DEG) ** 2 * (2 * math.pi / 10.0) / (2 * earth.OMEGA_IE * math.cos(LAT))
        assert abs(al.attitude_error(c.C_bn, C_end)[2] - pred) < 3 * coning
    tr, off = _small_sway(60.0), _small_sway(63.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        al.sway_compensated_align(tr.dtheta, tr.dv, tr.dt, LAT)
        al.sway_compensated_align(off.dtheta, off.dv, off.dt, LAT, check_heading=False)
    assert abs(al.sway_heading_error(tr.dtheta, tr.dv, tr.dt, LAT)) < 0.2 * DEG


def test_sway_method_level_follows_its_heading_error():
    """The documented coupling: the step-1 heading error dpsi leaves phi_E = -W cos L dpsi level_window/2 in the
    level (2.2 arcsec per degree at 34 deg, 20-s window). Tolerance 3 arcsec: the level error the same sway
    leaves on a window of whole periods (1 arcsec, measured) plus second-order terms of a 0.2-rad heading error."""
    for T in (63.0, 65.0):
        tr = _small_sway(T)
        c = al.sway_compensated_align(tr.dtheta, tr.dv, tr.dt, LAT, check_heading=False)
        err = al.attitude_error(c.C_bn, dcm_from_quat(tr.q_bn[-1]))
        pred = -earth.OMEGA_IE * math.cos(LAT) * err[2] * 20.0 / 2.0
        assert abs(err[0]) > 15 * ARCSEC
        assert abs(err[0] - pred) < 3 * ARCSEC


def test_net_rotation_n_error_is_the_coning_term_not_delta_squared():
    """Over whole sway periods the net rotation is zero (|Delta|^2 = 0), yet the gyro sum keeps the coning term
    of the path, of the order a^2 Omega T / 2 (1.4e-5 rad for 0.05 deg, 10 s, 60 s): net_rotation_n returns it
    (measured 1.9e-5 rad); bounds a factor 2 either way (the phases set the exact factor)."""
    tr = _small_sway(60.0)
    C0, C1 = dcm_from_quat(tr.q_bn[0]), dcm_from_quat(tr.q_bn[-1])
    assert np.linalg.norm(al.attitude_error(C0, C1)) < 1e-12
    a, omega = 0.05 * DEG, 2 * math.pi / 10.0
    size = np.linalg.norm(al.net_rotation_n(tr.dtheta, tr.dt, LAT, C1))
    assert 0.5 < size / (0.5 * a**2 * omega * 60.0) < 2.0


def test_inertial_frame_align_checks_units():
    """Rates passed as increments (x 1/dt) and dv in g units are refused (mean specific force not g within 5 %);
    dtheta in degrees or as rates warns: on a swaying base the gyros then turn the body 57-180 x more across
    gravity than the accelerometers see (correct records: 0.9-2 x, measured; the warning is at 10 x), on a still
    base its horizontal rate is 47 x Earth rate (warning above 3 x). Correct records pass silently, a 30-s window
    of a 6/4/3 deg sway too (its mean rate is 84 x Earth rate: the net sway, not a unit error)."""
    tr = ship_motion(60.0, 100.0, (6.0, 4.0, 3.0))
    with pytest.raises(ValueError, match="dv: the mean specific force"):
        al.inertial_frame_align(tr.dtheta / tr.dt, tr.dv / tr.dt, tr.dt, LAT)
    with pytest.raises(ValueError, match="velocity increments in m/s"):
        al.inertial_frame_align(tr.dtheta, tr.dv / 9.80665, tr.dt, LAT)
    with pytest.warns(UserWarning, match="dtheta looks like degrees"):
        al.inertial_frame_align(np.degrees(tr.dtheta), tr.dv, tr.dt, LAT)
    with pytest.warns(UserWarning, match="rates instead of increments"):
        al.inertial_frame_align(tr.dtheta / tr.dt, tr.dv, tr.dt, LAT)
    still = static(60.0, 50.0, LAT, euler=(0.0, 0.0, 0.5))
    with pytest.warns(UserWarning, match="the base is still but its horizontal mean rate"):
        al.inertial_frame_align(np.degrees(still.dtheta), still.dv, still.dt, LAT)
    short = ship_motion(30.0, 100.0, (6.0, 4.0, 3.0))
    coning = ship_motion(60.0, 50.0, (6.0, 6.0, 0.0), periods=(10.0, 10.0, 10.0), phase=(0.0, math.pi / 2, 0.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for rec in (tr, still, short, coning):
            al.inertial_frame_align(rec.dtheta, rec.dv, rec.dt, LAT)


def test_coarse_align_refuses_a_rate_without_horizontal_part():
    """w = 0 (or w along f) leaves the east axis w x f undefined: a ValueError, not a NaN matrix."""
    for w in ([0.0, 0.0, 0.0], [0.0, 0.0, 5e-5]):
        with pytest.raises(ValueError, match="w_b .* heading is undetermined"):
            al.coarse_align([0.0, 0.0, 9.8], w, LAT)


def test_fine_align_refuses_datasheet_units(still):
    """A gyro-bias sigma of 0.01 meant in deg/h is 0.01 rad/s, above the Earth rate: refused, naming the unit;
    likewise 100 (ug) for accel_bias_sigma, 0.005 (deg/sqrt(h)) for arw, 50 (ug/sqrt(Hz)) for vrw."""
    args = (still.dtheta, still.dv, still.dt, LAT, np.eye(3))
    for kw, unit in ((dict(gyro_bias_sigma=0.01), "deg/h"), (dict(accel_bias_sigma=100.0), "'ug'"),
                     (dict(arw=0.005), "deg/sqrt"), (dict(vrw=50.0), "ug/sqrt")):
        name = next(iter(kw))
        with pytest.raises(ValueError, match=f"{name} = .*{unit}"):
            al.fine_align(*args, **kw)


def test_choose_gyro_model_never_calls_white_noise_markov():
    """White noise plus a constant bias: the Allan deviation falls as tau^-1/2 (the reference), so the answer is
    never "markov" at any record length: "undecided" below about 2.7 windows (the octave grid does not reach
    the window), "constant" from 3 windows on (5 seeds each)."""
    fs, window = 10.0, 300.0
    for windows, expected in ((0.8, "undecided"), (1.5, "undecided"), (2.5, "undecided"), (3.0, "constant"),
                              (6.0, "constant")):
        for seed in range(5):
            gen = np.random.default_rng(seed)
            rate = 1e-6 * gen.standard_normal((int(windows * window * fs), 3)) + 3e-7
            assert al.choose_gyro_model(rate, fs, window).model == expected, (windows, seed)


# ----------------------------------------------------------------------------------------- moving base (§5.4.1)
_SHIP6 = dict(euler0=(0.01, -0.02, 0.7), amplitude=np.radians([4.0, 6.0, 2.0]), period=(8.0, 10.0, 12.0),
              phase=(0.3, 1.0, 2.0), linear_amplitude=(0.3, 0.4, 0.5), linear_period=(9.0, 11.0, 7.0),
              linear_phase=(0.5, 1.5, 2.5), lever_arm=(1.0, 2.0, 1.5))
_ROBUST = dict(fit="wahba", observation="position", offset=True, lowpass=10.0)


def _ship6(duration, fs, **kw):
    return moored_ship(duration, fs, LAT, **dict(_SHIP6, **kw))


def test_inertial_gravity_position_matches_quadrature():
    """P^in0(t) closed form against Simpson quadrature of the closed-form V^in0 (rel. 1e-9) and its t^2/2 g
    leading term at short t."""
    from scipy.integrate import simpson

    tau = np.linspace(0.0, 400.0, 4001)
    ref = simpson(al.inertial_gravity_velocity(tau, LAT), x=tau, axis=0)
    np.testing.assert_allclose(al.inertial_gravity_position(400.0, LAT), ref, rtol=1e-9, atol=1e-6)
    g = float(earth.normal_gravity(LAT))
    assert al.inertial_gravity_position(1.0, LAT)[2] == pytest.approx(0.5 * g, rel=1e-9)


def test_present_vectors_fail_and_robust_vectors_survive_linear_motion():
    """Noise-free 6-DOF ship, 300 s at 25 Hz, against the exact truth: the book's velocity vectors take the
    hull's 0.3-0.5 m motion straight into V^ib0 and miss the heading by degrees (measured 2.2 deg); position
    vectors with the initial-velocity offset and the 10-s low-pass bring it to arcseconds (measured 1.3"):
    bounds 0.5 deg and 10"."""
    tr = _ship6(300.0, 25.0, lever_arm=(0.0, 0.0, 0.0))
    C_true = dcm_from_quat(tr.q_bn[-1])
    present = al.inertial_frame_align(tr.dtheta, tr.dv, tr.dt, LAT, fit="wahba", history_step=300.0)
    robust = al.inertial_frame_align(tr.dtheta, tr.dv, tr.dt, LAT, history_step=300.0, **_ROBUST)
    assert abs(al.attitude_error(present.C_bn, C_true)[2]) > 0.5 * DEG
    assert np.max(np.abs(al.attitude_error(robust.C_bn, C_true))) < 10.0 * ARCSEC
    assert "position" in robust.method and "low-pass" in robust.method


def test_lever_arm_compensation_is_exact_without_linear_motion():
    """Angular sway only, IMU 2.7 m from the centre: with the lever arm given, the velocity (and position)
    vectors reach the accuracy of the run without lever arm (within 0.5"; their integral of w' x r +
    w x (w x r) is exact up to the node-rate estimate), while the uncompensated velocity vectors lose about
    an arcminute (measured 60")."""
    kw = dict(linear_amplitude=(0.0, 0.0, 0.0))
    tr = _ship6(120.0, 25.0, **kw)
    ref = _ship6(120.0, 25.0, lever_arm=(0.0, 0.0, 0.0), **kw)
    C_true = dcm_from_quat(tr.q_bn[-1])
    r = np.asarray(_SHIP6["lever_arm"])
    e_ref = al.attitude_error(al.inertial_frame_align(ref.dtheta, ref.dv, ref.dt, LAT, fit="wahba", offset=True,
                                                      history_step=120.0).C_bn, C_true)
    for obs in ("velocity", "position"):
        res = al.inertial_frame_align(tr.dtheta, tr.dv, tr.dt, LAT, fit="wahba", offset=True, observation=obs,
                                      lever_arm=r, history_step=120.0)
        e = al.attitude_error(res.C_bn, C_true)
        assert np.max(np.abs(e - (e_ref if obs == "velocity" else e))) < 0.5 * ARCSEC
        assert np.max(np.abs(e)) < 5.0 * ARCSEC
    bad = al.inertial_frame_align(tr.dtheta, tr.dv, tr.dt, LAT, fit="wahba", offset=True, history_step=120.0)
    assert np.max(np.abs(al.attitude_error(bad.C_bn, C_true))) > 10.0 * ARCSEC


def test_robust_options_bad_input():
    tr = _ship6(60.0, 10.0)
    with pytest.raises(ValueError, match="offset"):
        al.inertial_frame_align(tr.dtheta, tr.dv, tr.dt, LAT, fit="two-point", offset=True)
    with pytest.raises(ValueError, match="lowpass"):          # 3 x 18 s of filter leave < 10 s of the 60 s
        al.inertial_frame_align(tr.dtheta, tr.dv, tr.dt, LAT, fit="wahba", lowpass=18.0)
    # a shorter filter leaves the history where it has data: from 10 s after the filter's 3 x 10 s
    r = al.inertial_frame_align(tr.dtheta, tr.dv, tr.dt, LAT, fit="wahba", lowpass=10.0, offset=True)
    assert r.t[0] >= 40.0 - 1e-9 and r.t[-1] == pytest.approx(60.0)
    with pytest.raises(ValueError, match="observation"):
        al.inertial_frame_align(tr.dtheta, tr.dv, tr.dt, LAT, observation="acceleration")


def test_velocity_disturbance_model_is_stationary():
    """The oscillator's P0 is its stationary covariance: Phi P0 Phi' + Qd = P0 (closed form var p = s^2/w0^2,
    var u = s^2, uncorrelated), and the velocity's variance is sigma^2."""
    d = al.VelocityDisturbance(9.0, (0.2, 0.3, 0.4), damping=0.4)
    F, G, Qc, P0 = d.model()
    Phi, Qd = discretize(F, G, Qc, 1.0)
    np.testing.assert_allclose(Phi @ P0 @ Phi.T + Qd, P0, atol=1e-12)
    np.testing.assert_allclose(np.diag(P0)[1::2], np.array([0.2, 0.3, 0.4]) ** 2)
    with pytest.raises(ValueError):
        al.VelocityDisturbance(9.0, -0.1)


def test_estimate_velocity_disturbance_reads_a_known_heave():
    """Pure heave a sin(2 pi t / P) (a = 0.5 m, P = 7 s), exact attitude: sigma_U = a (2 pi / P) / sqrt(2)
    within 5 % and the period within 5 % (the quadratic detrend and the window's partial cycle cost about 1 %);
    the horizontal sigmas stay at the floor."""
    tr = moored_ship(120.0, 25.0, LAT, euler0=(0.01, -0.02, 0.7), amplitude=np.radians([4.0, 6.0, 2.0]),
                     linear_amplitude=(0.0, 0.0, 0.5), linear_period=(9.0, 11.0, 7.0))
    d = al.estimate_velocity_disturbance(tr.dtheta, tr.dv, tr.dt, LAT, dcm_from_quat(tr.q_bn[-1]))
    assert d.sigma_vector[2] == pytest.approx(0.5 * 2 * np.pi / 7.0 / np.sqrt(2), rel=0.05)
    assert d.period == pytest.approx(7.0, rel=0.05)
    assert np.all(d.sigma_vector[:2] < 0.01)


def test_fine_align_batch_equals_fine_align():
    """The stacked filter of fine_align_batch is fine_align run by run (attitude within 1e-8", covariance
    and estimates to rounding), with lever-arm states and the oscillator disturbance."""
    tr = _ship6(200.0, 25.0)
    data = [Imu(gyro=FogSpec(bias_deg_h=0.01 * s, arw_deg_sqrt_h=0.005),
                accel=AccelSpec(bias_ug=50.0, vrw_ug_sqrt_hz=10.0)).measure(tr, rng=s) for s in range(3)]
    C0 = dcm_from_rotvec(np.array([1e-4, -1e-4, 3e-3])) @ dcm_from_quat(tr.q_bn[0])
    opts = dict(gyro_bias_sigma=to_si(0.01, "deg/h"), accel_bias_sigma=to_si(50.0, "ug"),
                arw=to_si(0.005, "deg/sqrt(h)"), vrw=to_si(10.0, "ug/sqrt(Hz)"), vel_noise=1e-3,
                estimate_lever_arm=True, lever_arm_sigma=3.0, disturbance=al.VelocityDisturbance(9.0, (0.2, 0.2, 0.3)))
    batch = al.fine_align_batch(np.stack([d.dtheta for d in data]), np.stack([d.dv for d in data]), tr.dt, LAT,
                                C0, **opts)
    for d, b in zip(data, batch):
        s = al.fine_align(d.dtheta, d.dv, d.dt, LAT, C0, **opts)
        assert np.max(np.abs(al.attitude_error(b.C_bn, s.C_bn))) < 1e-8 * ARCSEC
        np.testing.assert_allclose(b.sigma, s.sigma, rtol=1e-9)
        np.testing.assert_allclose(b.P, s.P, rtol=1e-7, atol=1e-20)
        np.testing.assert_allclose(b.lever_arm, s.lever_arm, atol=1e-9)
        np.testing.assert_allclose(b.disturbance, s.disturbance, atol=1e-9)


def test_fine_align_on_the_moving_base_noise_free():
    """Noise-free 6-DOF ship, coarse by the robust vectors, then the fine filter with the lever arm as states
    and the oscillator disturbance estimated from the coarse window: the level ends within 30" (measured
    1.5"), the heading within the filter's own 1-sigma (the periodic motion that leaks through is part of
    what that sigma covers: measured -217" against 789") and the lever arm within 0.3 m (the hull's own motion
    at nearby periods is partly read as lever-arm motion: measured 0.23 m; 4 mm without it); the
    filter without the disturbance model and with the default white velocity noise misses the heading by
    over 0.1 deg."""
    tr = _ship6(360.0, 25.0)
    Nc = 3000
    c = al.inertial_frame_align(tr.dtheta[:Nc], tr.dv[:Nc], tr.dt, LAT, history_step=120.0, **_ROBUST)
    dist = al.estimate_velocity_disturbance(tr.dtheta[:Nc], tr.dv[:Nc], tr.dt, LAT, c.C_bn)
    opts = dict(gyro_bias_sigma=to_si(0.01, "deg/h"), accel_bias_sigma=to_si(50.0, "ug"),
                arw=to_si(0.005, "deg/sqrt(h)"), vrw=to_si(10.0, "ug/sqrt(Hz)"))
    f = al.fine_align(tr.dtheta[Nc:], tr.dv[Nc:], tr.dt, LAT, c.C_bn, t0=120.0, vel_noise=1e-3, disturbance=dist,
                      estimate_lever_arm=True, lever_arm_sigma=3.0, **opts)
    k = Nc + int(round((f.t[-1] - f.t[0]) / tr.dt))
    e = al.attitude_error(f.C_bn, dcm_from_quat(tr.q_bn[k]))
    assert np.max(np.abs(e[:2])) < 30.0 * ARCSEC
    assert abs(e[2]) < f.attitude_sigma[2]
    np.testing.assert_allclose(f.lever_arm, _SHIP6["lever_arm"], atol=0.3)
    assert f.disturbance.shape == (f.t.size, 3) and f.P.shape == (12, 12)
    white = al.fine_align(tr.dtheta[Nc:], tr.dv[Nc:], tr.dt, LAT, c.C_bn, t0=120.0, **opts)
    assert abs(al.attitude_error(white.C_bn, dcm_from_quat(tr.q_bn[k]))[2]) > 0.1 * DEG


def test_self_align_moving_base_options_and_hand_over():
    """self_align passes the robust coarse options, the lever arm and an estimated disturbance through; the
    hand-over covariance has the STATE layout with the fine filter's block, and navigate_after_alignment
    can start from the filter's velocity (the IMU moves at the hand-over: within 3 cm/s of the truth,
    measured 5 mm/s; zero velocity would be off by the ship's 0.1-0.5 m/s)."""
    tr = _ship6(260.0, 25.0)
    r = al.self_align(tr.dtheta, tr.dv, tr.dt, LAT, duration=240.0, coarse_time=120.0,
                      coarse_options=dict(_ROBUST, history_step=120.0),
                      disturbance="estimate", estimate_lever_arm=True, lever_arm_sigma=3.0, vel_noise=1e-3,
                      gyro_bias_sigma=to_si(0.01, "deg/h"), accel_bias_sigma=to_si(50.0, "ug"))
    assert "position" in r.coarse.method
    P = r.nav_covariance(pos_sigma=(1e-7, 1e-7, 1.0))
    assert P.shape == (15, 15)
    np.testing.assert_allclose(P[STATE.phi, STATE.phi], r.fine.P[:3, :3])
    np.testing.assert_allclose(np.diag(P[STATE.dpos, STATE.dpos]), [1e-14, 1e-14, 1.0])
    nav = al.navigate_after_alignment(r, tr.dtheta, tr.dv, tr.dt, tr.pos[r.n_used], velocity="filter",
                                      vertical="fixed")
    assert np.max(np.abs(nav.vel_n[0] - tr.vel_n[r.n_used])[:2]) < 0.03
    with pytest.raises(ValueError, match="coarse_options"):
        al.self_align(tr.dtheta, tr.dv, tr.dt, LAT, coarse="static", coarse_options=_ROBUST)
    with pytest.raises(ValueError, match="disturbance"):
        al.self_align(tr.dtheta, tr.dv, tr.dt, LAT, disturbance="guess")
