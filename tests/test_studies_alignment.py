"""Tests of fogbook.studies.alignment: simulated runs through fogbook.sim and the real-record run.
References: the net-sway heading formula, second-order convergence, the bias observability limits,
and the agreement criteria justified in tests/test_alignment.py."""
import numpy as np
import pytest

from fogbook import alignment as al
from fogbook.data import find_psins_file, read_psins_imu
from fogbook.ins_errors import ImuErrorSpec, static_covariance
from fogbook.studies import alignment as study
from fogbook.units import ARCSEC, DEG, to_si


def test_sway_window_study_heading_follows_net_sway():
    """Static-method heading error on a rocking vehicle follows -Delta_E/(T W cos L) (RMS within 15 %);
    the inertial-frame method is better than 1 % of it."""
    s = study.sway_window_study(durations=(60.0, 120.0), n_runs=2, fs=20.0)
    rms = s.rms()
    pred = np.sqrt(np.mean(s.net_sway_heading**2, axis=0))
    assert np.allclose(rms[0, :, 2], pred, rtol=0.15)
    assert np.all(rms[2, :, 2] < 0.01 * pred)
    assert "static" in s.summary()


def test_sampling_study_orders():
    """1-sample (no coning/sculling terms): second order in dt; 2-sample with the dtheta x (dtheta x dV)/6
    rotation term: third order (slopes within 0.2 / 0.5 of 2 / 3; measured 2.00 and 2.95)."""
    s = study.sampling_study(fs=(25.0, 50.0, 100.0), n_samples=(1, 2), duration=60.0)
    o = s.orders()
    assert 1.8 < o[0] < 2.2
    assert 2.5 < o[1] < 3.5


def test_sampling_study_compares_at_the_epoch_of_the_last_update():
    """33.3 Hz for 120 s is 4000 samples, not a multiple of 3: the 3-sample attitude refers to sample 3999. Compared
    there, the error stays third order (the 3-sample error at 33.3 Hz is about 3^3 = 27x the 100-Hz value, measured 29;
    at the record end it would carry the sway of one more sample, hundreds of arcsec)."""
    s = study.sampling_study(fs=(100.0 / 3.0, 100.0), n_samples=(3,), duration=120.0)
    ratio = s.errors[0, 0] / s.errors[1, 0]
    assert 20.0 < ratio < 40.0
    assert s.errors[0, 0] < 1 * ARCSEC


def test_sampling_study_coning_sway_favours_compensation():
    """Equal pitch and roll periods a quarter period apart make the base cone: there the 2- and 3-sample
    (coning-compensated) algorithms beat the 1-sample one at the same IMU rate."""
    s = study.sampling_study(fs=(50.0, 100.0), n_samples=(1, 2, 3), duration=60.0, amplitude_deg=(3.0, 3.0, 0.0),
                             periods=(8.0, 8.0, 8.0), phase=(0.0, np.pi / 2, 0.0))
    assert np.all(s.errors[:, 1] < s.errors[:, 0]) and np.all(s.errors[:, 2] < s.errors[:, 0])


def test_fine_alignment_ensemble_matches_single_runs():
    """The ensemble's run for a seed is fine_alignment_run with that seed (same base, IMU and filter), final epoch."""
    kw = dict(duration=200.0, fs=10.0, sway="ship", coarse_time=60.0, arw_deg_sqrt_h=0.005)
    e = study.fine_alignment_ensemble((3, 4), **kw)
    one = study.fine_alignment_run(rng=4, **kw)
    assert e.err.shape == (2, 3)
    assert np.allclose(e.err[1], one.err[-1], atol=1e-9)
    assert np.allclose(e.limit, one.limit, atol=1e-12)
    assert e.excess().shape == (2, 3) and "runs" in e.summary()
    assert e.arw_heading > 0
    with pytest.raises(ValueError):
        study.fine_alignment_ensemble((3,), **kw)


def test_fine_alignment_run_limits():
    """Tolerances as in test_alignment.test_fine_alignment_reaches_observability_limits."""
    f = study.fine_alignment_run(duration=300.0, fs=20.0)
    assert np.all(np.abs(f.err[-1, :2] - f.limit[:2]) < 3 * ARCSEC)
    assert abs(f.err[-1, 2] - f.limit[2]) < 0.02 * abs(f.limit[2]) + 5 * ARCSEC
    assert "predicted limit" in f.summary()


def test_gyro_model_study_runs():
    """Both truths against both models: finite heading errors, NEES and navigation drift; the drift after
    300 s from a 0.02 deg/h-class gyro stays below 2 km (Schuler-bounded tilt plus heading error)."""
    g = study.gyro_model_study(n_runs=1, duration=200.0, nav_time=300.0, fs=10.0)
    assert set(g.heading_error) == {(t, m) for t in g.truths for m in g.models}
    assert all(np.all(np.isfinite(v)) for v in g.nees.values())
    assert all(np.all(v < 2000.0) for v in g.nav_drift.values())
    assert len(g.table().splitlines()) == 5


def test_instantaneous_errors_shape():
    tr = study.ship_motion(20.0, 20.0, (1.0, 1.0, 1.0))
    t, e = study.instantaneous_errors(tr, 1.0)
    assert t.shape == (20,) and e.shape == (20, 3)


@pytest.fixture(scope="module")
def real():
    return read_psins_imu(find_psins_file())


def test_real_record_alignment_and_free_inertial(real):
    """Methods on the first 300 s: the inertial family agrees within 0.25 deg heading (justified in
    test_alignment.test_real_record_methods_agree); free-inertial navigation of the rest starts at the
    alignment end and drifts less than 1 km in 25 min (a navigation-grade RLG drifts ~1 nmi/h)."""
    ra = study.real_record_alignment(real)
    assert ra.spread_inertial[2] < 0.25 * DEG
    assert np.ptp([w["inertial wahba"] for w in ra.windows.values()]) < 0.15 * DEG
    assert "static" in ra.table()
    nav = study.free_inertial(real, ra.results["self-align (kalman)"])
    assert nav.t[0] == pytest.approx(300.0)
    drift = study.position_drift_m(nav)
    assert np.allclose(drift[0], 0.0)
    assert np.hypot(*drift[-1, :2]) < 1000.0


def test_settling_step_study_follows_closed_forms():
    """A person getting in (a 2-s step of [2e-3, 1e-3] rad at 60 s) on a rocking vehicle, noise-free IMU.
    References (derived in notebook 07 from Book §3.1.1): static heading = -atan2(Delta_E/T, W cos L + Delta_N/T)
    with Delta the window's net rotation, within 2 % (measured <= 0.4 %: the residual is the rocking's coupling
    through the tilt); the level the step adds to the static mean = (t_mid/T)|Delta_h| within 2 % (measured
    <= 1 %); the sway-compensated method keeps < 10 % of that level error (measured 6 %) but all of the
    heading error (ratio 1 +- 5 %); the inertial-frame method is immune (< 1 % of the static heading effect)."""
    s = study.settling_step_study(durations=(90.0, 300.0), fs=10.0)
    eff = s.step_effect()
    assert np.allclose(s.errors[0, :, 2], s.predicted_heading_full(), rtol=0.02)
    assert np.allclose(np.hypot(eff[0, :, 0], eff[0, :, 1]), s.predicted_level_lag(), rtol=0.02)
    assert np.all(np.hypot(eff[1, :, 0], eff[1, :, 1]) < 0.1 * np.hypot(eff[0, :, 0], eff[0, :, 1]))
    assert np.allclose(eff[1, :, 2] / eff[0, :, 2], 1.0, atol=0.05)
    assert np.all(np.abs(eff[2, :, 2]) < 0.01 * np.abs(eff[0, :, 2]))
    # the step in nav axes: a pitch step about the body x axis, which points along yaw 0.7 rad
    assert np.hypot(*s.step_n[:2]) == pytest.approx(np.hypot(2e-3, 1e-3), rel=1e-3)
    assert "static" in s.summary()


def test_settling_step_study_rejects_windows_before_the_step():
    with pytest.raises(ValueError, match="durations"):
        study.settling_step_study(step=(60.0, 2.0, 2e-3, 0.0), durations=(30.0, 90.0), fs=10.0)
    with pytest.raises(ValueError, match="step"):
        study.settling_step_study(step=(60.0, 2.0, 2e-3), fs=10.0)


def test_seeded_studies_equal_one_run_studies():
    """seeds=: run k of the sway and gyro-model studies is the one-run study with rng=seeds[k]."""
    s = study.sway_window_study(durations=(30.0, 60.0), fs=20.0, seeds=(4, 7))
    one = study.sway_window_study(durations=(30.0, 60.0), n_runs=1, fs=20.0, rng=7)
    assert s.seeds == (4, 7) and np.array_equal(s.errors[1], one.errors[0])
    g = study.gyro_model_study(duration=200.0, nav_time=100.0, fs=10.0, seeds=(2, 5))
    g1 = study.gyro_model_study(n_runs=1, duration=200.0, nav_time=100.0, fs=10.0, rng=5)
    assert g.seeds == (2, 5)
    assert all(g.nees[k][1] == g1.nees[k][0] for k in g.nees)
    with pytest.raises(ValueError, match="seeds"):
        study.gyro_model_study(seeds=(1,))


def test_step_study_formula_deviation_and_recovery():
    """The relative numbers notebook 07 judges, against the arrays they come from (tolerances as in
    test_settling_step_study_follows_closed_forms)."""
    s = study.settling_step_study(durations=(90.0, 300.0), fs=10.0)
    dev, rec = s.formula_deviation(), s.recovery()
    eff = s.step_effect()
    assert dev["heading"] == pytest.approx(np.max(np.abs(s.errors[0, :, 2] / s.predicted_heading_full() - 1)))
    assert dev["heading"] < 0.02 and dev["level"] < 0.02 and dev["instantaneous"] < 0.1
    assert rec["heading_kept"] == pytest.approx(eff[1, -1, 2] / eff[0, -1, 2])
    assert rec["level"] < 0.1 and abs(rec["heading_kept"] - 1) < 0.05 and rec["inertial"] < 0.01


# ----------------------------------------------------------------------------------------- moving base (§5.4.1, §5.5)
def test_six_dof_ship_scales_and_draws_seas():
    """linear=0 and lever=False leave the angular sway only (zero velocity); a seed changes the periods."""
    still = study.six_dof_ship(20.0, 10.0, linear=0.0, lever=False)
    assert np.max(np.abs(still.vel_n)) < 1e-12
    a, b = study.six_dof_ship(20.0, 10.0, rng=1), study.six_dof_ship(20.0, 10.0, rng=2)
    assert np.max(np.abs(a.dv - b.dv)) > 1e-3


def test_coarse_motion_study_robust_vectors_beat_the_present_ones():
    """Two noise-free seas, 120 s: the book's velocity vectors err by degrees (RMS over 1 deg, measured
    2.6 deg), the position + offset + low-pass vectors by arcminutes at most (below 300", measured 86")."""
    names = ("velocity Wahba (present)", "position + offset + low-pass")
    s = study.coarse_motion_study((0, 1), (120.0,), variants=names)
    r = s.rms_heading()
    assert r[0, 0] > 1.0 * DEG
    assert r[1, 0] < 300 * ARCSEC
    assert "position + offset + low-pass" in s.table()


def test_moving_base_ensemble_robust_is_consistent_and_present_is_not():
    """8 seeds on the fixed 6-DOF sea (biases drawn from the filter's prior): the robust alignment's heading
    NEES averages near 1 (below 3: a 3-sigma-consistent filter; measured 0.8) and its RMS heading error is
    below the present method's (measured 420" against 1100"), whose level NEES is far above 1 (> 10)."""
    seeds = tuple(range(8))
    rob = study.moving_base_ensemble(seeds, method="robust", duration=420.0)
    pre = study.moving_base_ensemble(seeds, method="present", duration=420.0)
    assert rob.nees().mean() < 3.0
    assert np.sqrt(np.mean(rob.err[:, 2] ** 2)) < np.sqrt(np.mean(pre.err[:, 2] ** 2))
    assert np.mean(pre.nees(0)) > 10.0
    assert rob.results[0].fine.lever_arm is not None and "robust" in rob.summary()


def test_predicted_navigation_covariance_equals_static_covariance_for_a_diagonal_p0():
    """With a diagonal hand-over covariance the prediction is ins_errors.static_covariance of the same
    sigmas (the independent path through ImuErrorSpec), to rounding."""
    spec = dict(study.MOVING_IMU)
    sig = np.array([1e-5, 1e-5, 2e-3, 0.01, 0.01, 0.0, 5e-8, 5e-8, 5e-8, 5e-4, 5e-4, 5e-4])
    C = np.eye(3)
    fine = al.FineAlignResult(C, np.zeros(2), np.zeros((2, 3)), np.zeros((2, 12)), np.zeros(3), np.zeros(3),
                              np.zeros((2, 6)), np.zeros((2, 3)), "constant", np.diag(sig**2))
    res = al.SelfAlignResult(C, 0.0, 0, None, fine, sig[:3], np.zeros(3), np.zeros(3))
    t, P = study.predicted_navigation_covariance(res, spec, 1800.0, 60.0, 34 * DEG)
    ies = ImuErrorSpec(gyro_bias=5e-8, accel_bias=5e-4, arw=to_si(spec["arw_deg_sqrt_h"], "deg/sqrt(h)"),
                       vrw=to_si(spec["vrw_ug_sqrt_hz"], "ug/sqrt(Hz)"), att0=(1e-5, 1e-5, 2e-3), vel0=0.01)
    t2, P2 = static_covariance(34 * DEG, C, ies, 1800.0, 60.0)
    np.testing.assert_allclose(t, t2)
    np.testing.assert_allclose(P, P2, rtol=1e-9, atol=1e-30)


def test_navigation_after_self_alignment_small():
    """4 seeds, 10 min of free navigation and 20 s of INS/GNSS: the free-inertial error grows, the aided one
    stays at the fixes' level (< 10 m), the prediction's sigma is positive and grows."""
    s = study.navigation_after_self_alignment((0, 1, 2, 3), nav_time=600.0, align_time=300.0, gnss_time=20.0,
                                              gnss_runs=2)
    assert s.pos_err.shape == (4, s.t.size, 2) and s.sigma.shape == s.pos_err.shape
    assert np.all(s.sigma[:, -1] > s.sigma[:, 1])
    assert np.sqrt(np.mean(s.pos_err[:, -1] ** 2)) > np.sqrt(np.mean(s.pos_err[:, 1] ** 2))
    assert s.gnss_pos_err.shape[0] == 2 and np.max(np.abs(s.gnss_pos_err)) < 10.0
    assert s.nees(600.0).shape == (4,) and "INS/GNSS" in s.summary()
