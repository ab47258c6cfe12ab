"""Tests of the loosely coupled INS/GNSS filter (fogbook.integration).

Reference: the statistical consistency of the filter with the simulated truth — the errors of
the integrated solution must stay inside the filter's own +-3 sigma and the normalised
innovations must average to their dimension (chi-square), including through a GNSS outage;
with error-free sensors the filter must leave the exact INS solution untouched.
"""
import dataclasses

import numpy as np
import pytest

from fogbook import sim
from fogbook.filters import chi2_bounds
from fogbook.ins_errors import STATE, SensorErrorModel
from fogbook.integration import IntegrationConfig, _initial_covariance, loosely_coupled, loosely_coupled_batch
from fogbook.rotation import quat_from_rotvec, quat_multiply
from fogbook.units import DEG, to_si

LAT = 34 * DEG
SEGS = [sim.Segment.accelerate(30, 15), sim.Segment.cruise(40), sim.Segment.turn(20, np.pi / 2),
        sim.Segment.cruise(60), sim.Segment(30, dspeed=5, dheading=-1.0), sim.Segment.cruise(120)]
OUTAGE = (150.0, 210.0)


def _drive(segs):
    """Navigate a drive with a FOG/accelerometer IMU (0.05 deg/h, 100 ug biases) and GNSS with an outage."""
    truth = sim.driven(segs, 100.0, LAT, speed0=0.0)
    imu = sim.Imu(gyro=sim.FogSpec(arw_deg_sqrt_h=0.005, bias_deg_h=0.05),
                  accel=sim.AccelSpec(bias_ug=100, vrw_ug_sqrt_hz=20))
    data = imu.measure(truth, rng=1)
    gnss = sim.GnssReceiver(outages=(OUTAGE,)).measure(truth, rng=2)
    cfg = IntegrationConfig(measure="posvel", arw=to_si(0.005, "deg/sqrt(h)"), vrw=to_si(20, "ug/sqrt(Hz)"),
                            gyro_sigma=to_si(0.1, "deg/h"), accel_sigma=to_si(200, "ug"),
                            att_sigma=(to_si(30, "arcsec"),) * 2 + (to_si(5, "arcmin"),), vel_sigma=0.05,
                            pos_sigma=3.0)
    phi0 = np.array([to_si(20, "arcsec"), -to_si(20, "arcsec"), to_si(3, "arcmin")])
    q0 = quat_multiply(quat_from_rotvec(-phi0), truth.q_bn[0])
    res = loosely_coupled(data, gnss, q0, truth.vel_n[0], truth.pos[0], cfg)
    return truth, gnss, cfg, res


@pytest.fixture(scope="module")
def scenario():
    return _drive(SEGS)


def fix_errors(res, truth):
    e = res.errors(truth)
    idx = np.searchsorted(e.t, res.t_fix - 1e-9)
    return e, np.concatenate([e.att[idx], e.vel[idx], e.pos[idx]], axis=1)


def test_errors_inside_three_sigma_including_outage(scenario):
    truth, gnss, cfg, res = scenario
    e, err = fix_errors(res, truth)
    inside = np.abs(err) <= 3 * res.std[:, STATE.nav]
    # a consistent filter: >= 99 % of the epochs inside +-3 sigma for every state (measured: 100 %)
    assert np.all(inside.mean(axis=0) >= 0.99)
    # the outage: no fixes used, the filter's horizontal sigma grows and still covers the error
    during = (res.t_fix > OUTAGE[0]) & (res.t_fix < OUTAGE[1])
    assert not np.any(res.valid[during]) and np.all(np.isnan(res.innov[during]))
    s_north = res.std[:, STATE.index("dlat")]
    assert s_north[during].max() > 2 * s_north[res.t_fix < OUTAGE[0]][-1]
    assert np.all(inside[during])


def test_nis_is_chi_square(scenario):
    truth, gnss, cfg, res = scenario
    used = ~np.isnan(res.nis)
    lo, hi = chi2_bounds(6, int(used.sum()), prob=0.999)
    # 6 measurements per fix; the innovations of neighbouring fixes are nearly independent
    assert lo < np.mean(res.nis[used]) < hi


def test_accelerometer_bias_estimated(scenario):
    truth, gnss, cfg, res = scenario
    # the vertical accelerometer bias (100 ug simulated) is observable through height and v_U:
    # estimated within 3 sigma and sigma much below the 200 ug prior
    b = res.accel_bias[-1, 2]
    s = res.std[-1, STATE.index("nabla_z")]
    assert abs(b - to_si(100, "ug")) < 3 * s
    assert s < 0.3 * to_si(200, "ug")


def test_position_error_bounded_by_gnss(scenario):
    truth, gnss, cfg, res = scenario
    e = res.errors(truth)
    outside = (e.t < OUTAGE[0]) | (e.t > OUTAGE[1] + 30)
    # the horizontal error outside the outage is at the GNSS noise level (1.5 m sigma), filtered below it
    assert np.sqrt(np.mean(e.pos_m[outside, :2] ** 2)) < 1.5


def test_feedback_estimates_converge_to_the_simulated_biases():
    # 16.5 min drive with five turns: the closed-loop estimates of the simulated sensor biases
    # (100 ug on every accelerometer, 0.05 deg/h on every gyro) end within 3 sigma of the truth,
    # with sigmas small enough that the estimates are informative. Measured: accel 105.9, 94.4,
    # 100.45 ug (sigma 5.8, 5.9, 0.8); gyro x, y 0.027, 0.039 deg/h (sigma 0.012, 0.014).
    segs = SEGS + [sim.Segment.turn(20, np.pi), sim.Segment.cruise(60), sim.Segment.turn(20, -np.pi),
                   sim.Segment(60, dspeed=-10), sim.Segment.cruise(200), sim.Segment.turn(30, 2.0),
                   sim.Segment.cruise(300)]
    truth, _, _, res = _drive(segs)
    acc, s_acc = res.accel_bias[-1], res.std[-1, STATE.nabla]
    assert np.all(np.abs(acc - to_si(100, "ug")) < 3 * s_acc)
    assert np.all(s_acc < to_si(10, "ug"))
    gyro, s_gyro = res.gyro_bias[-1, :2], res.std[-1, STATE.indices("eps_x", "eps_y")]
    assert np.all(np.abs(gyro - to_si(0.05, "deg/h")) < 3 * s_gyro)
    assert np.all(s_gyro < to_si(0.02, "deg/h"))   # 0.05 deg/h is resolved (> 2.5 sigma from zero)
    # the corrected INS follows the truth: attitude errors inside the filter's 3 sigma at the end
    e = res.errors(truth)
    assert np.all(np.abs(e.att[-1]) < 3 * res.std[-1, STATE.phi])


def test_error_free_sensors_leave_exact_ins_untouched():
    truth = sim.driven(SEGS[:3], 100.0, LAT, speed0=5.0)
    gnss = sim.GnssReceiver(pos_sigma_m=(0.0, 0.0, 0.0), vel_sigma_m_s=(0.0, 0.0, 0.0)).measure(truth, rng=0)
    cfg = IntegrationConfig(measure="posvel", pos_noise=(0.5, 0.5, 0.5), vel_noise=(0.01, 0.01, 0.01))
    res = loosely_coupled(truth, gnss, truth.q_bn[0], truth.vel_n[0], truth.pos[0], cfg)
    e = res.errors(truth)
    # the exact INS has ~1e-4 m / 1e-5 m/s algorithm error here; the filter corrections stay at that level
    assert np.max(np.abs(e.pos_m)) < 1e-2
    assert np.max(np.abs(e.vel)) < 1e-3
    assert np.max(np.abs(res.accel_bias)) < to_si(5, "ug")


def _markov_gyro_run(truth, gnss, tc, measure):
    """Integrate the drive with a gyro whose bias is a first-order Markov process (0.05 deg/h, time
    constant ``tc`` s) and a filter with the matching Markov model; returns (imu data, config, result)."""
    data = sim.Imu(gyro=sim.FogSpec(arw_deg_sqrt_h=0.005, markov_sigma_deg_h=0.05, markov_tc_s=tc),
                   accel=sim.AccelSpec(bias_ug=50, vrw_ug_sqrt_hz=20)).measure(truth, rng=5)
    s = to_si(0.05, "deg/h")
    cfg = IntegrationConfig(measure=measure, arw=to_si(0.005, "deg/sqrt(h)"), vrw=to_si(20, "ug/sqrt(Hz)"),
                            sensors=SensorErrorModel(gyro="markov", gyro_tc=tc), gyro_drive=np.sqrt(2 * s**2 / tc),
                            gyro_sigma=s, accel_sigma=to_si(100, "ug"), att_sigma=(1e-4, 1e-4, 1e-3))
    res = loosely_coupled(data, gnss, truth.q_bn[0], truth.vel_n[0], truth.pos[0], cfg)
    return data, cfg, res


def test_position_only_and_markov_gyro_model(scenario):
    truth, gnss, _, _ = scenario
    _, _, res = _markov_gyro_run(truth, gnss, 300.0, "pos")
    _, err = fix_errors(res, truth)
    assert np.all((np.abs(err) <= 3 * res.std[:, STATE.nav]).mean(axis=0) >= 0.98)
    assert res.innov.shape[1] == 3


def test_plot_returns_figure(scenario):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from fogbook.viz.strapdown import plot_integration, plot_nav_errors, plot_navigation

    truth, gnss, cfg, res = scenario
    assert isinstance(plot_integration(res, truth, outages=(OUTAGE,)), Figure)
    assert isinstance(plot_navigation(res.nav, truth), Figure)
    assert isinstance(plot_nav_errors(res.errors(truth), sigma=np.ones((res.nav.t.size, 9))), Figure)


def test_config_from_specs_is_the_datasheet_in_si():
    """IntegrationConfig.from_specs reads the FogSpec/AccelSpec SI views: equal to fogbook.units conversions."""
    gyro = sim.FogSpec(arw_deg_sqrt_h=0.005, bias_deg_h=0.05)
    accel = sim.AccelSpec(bias_ug=100, vrw_ug_sqrt_hz=20)
    cfg = IntegrationConfig.from_specs(gyro, accel, measure="posvel", gyro_sigma=to_si(0.1, "deg/h"))
    assert cfg.arw == pytest.approx(to_si(0.005, "deg/sqrt(h)"), rel=1e-15)
    assert cfg.vrw == pytest.approx(to_si(20, "ug/sqrt(Hz)"), rel=1e-15)
    assert cfg.accel_sigma == pytest.approx(to_si(100, "ug"), rel=1e-15)
    assert cfg.gyro_sigma == pytest.approx(to_si(0.1, "deg/h")) and cfg.measure == "posvel"
    markov = IntegrationConfig.from_specs(sim.FogSpec(markov_sigma_deg_h=0.05, markov_tc_s=300.0), accel)
    s = to_si(0.05, "deg/h")
    assert markov.sensors.gyro == "markov" and markov.sensors.gyro_tc == 300.0
    assert markov.gyro_drive == pytest.approx(np.sqrt(2 * s**2 / 300.0))


# ------------------------------------------------------------------ bad input
def test_bad_config_rejected():
    with pytest.raises(ValueError, match="measure must be one of"):
        IntegrationConfig(measure="heading")
    with pytest.raises(ValueError, match="pos_sigma must be >= 0"):
        IntegrationConfig(pos_sigma=-1.0)


def test_non_positive_definite_initial_covariance_rejected():
    truth = sim.static(5.0, 10.0, LAT)
    gnss = sim.GnssReceiver().measure(truth, rng=0)
    cfg = IntegrationConfig(att_sigma=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="positive definite"):
        loosely_coupled(truth, gnss, truth.q_bn[0], truth.vel_n[0], truth.pos[0], cfg)


def test_fixes_off_cycle_and_bad_imu_rejected():
    truth = sim.static(5.0, 10.0, LAT)
    gnss = sim.GnssReceiver().measure(truth, rng=0)
    shifted = dataclasses.replace(gnss, t=gnss.t + 0.05)   # fixes between INS cycles (0.2 s)
    with pytest.raises(ValueError, match="cycle boundaries"):
        loosely_coupled(truth, shifted, truth.q_bn[0], truth.vel_n[0], truth.pos[0])
    with pytest.raises(TypeError, match="imu must have"):
        loosely_coupled(object(), gnss, truth.q_bn[0], truth.vel_n[0], truth.pos[0])
    from types import SimpleNamespace

    bad = SimpleNamespace(dtheta=truth.dtheta, dv=truth.dv, dt=0.0)
    with pytest.raises(ValueError, match="imu.dt must be > 0"):
        loosely_coupled(bad, gnss, truth.q_bn[0], truth.vel_n[0], truth.pos[0])


def test_markov_compensation_decays_between_fixes_in_an_outage(scenario):
    """With a first-order Markov gyro model, the fed-back bias estimate relaxes as exp(-dt/T_c) while no
    fix corrects it (the GNSS outage): the estimate of the true error, whose expectation decays so."""
    truth, gnss, _, _ = scenario
    tc = 100.0
    data, cfg, res = _markov_gyro_run(truth, gnss, tc, "posvel")
    out = np.flatnonzero(~res.valid)
    assert out.size > 10
    a, b = out[1], out[-1]                    # both inside the outage: no update in between
    dt = res.t_fix[b] - res.t_fix[a]
    assert np.allclose(res.gyro_bias[b], res.gyro_bias[a] * np.exp(-dt / tc), rtol=1e-9, atol=1e-18)
    # the constant model keeps its estimate through the outage
    const = dataclasses.replace(cfg, sensors=SensorErrorModel(), gyro_drive=0.0)
    rc = loosely_coupled(data, gnss, truth.q_bn[0], truth.vel_n[0], truth.pos[0], const)
    assert np.array_equal(rc.gyro_bias[b], rc.gyro_bias[a])


def test_explicit_initial_covariance_equals_the_config_sigmas_and_reaches_the_batch():
    """P0 given explicitly as the config's own diagonal reproduces the run exactly (single and batch), and a
    different P0 (here 4x the attitude variance) changes the filter's first posterior sigma."""
    truth = sim.driven(SEGS[:2], 20.0, LAT, speed0=0.0)
    data = sim.Imu(gyro=sim.FogSpec(arw_deg_sqrt_h=0.005, bias_deg_h=0.05), accel=sim.AccelSpec(bias_ug=100)).measure(
        truth, rng=1)
    gnss = sim.GnssReceiver().measure(truth, rng=2)
    cfg = IntegrationConfig(measure="pos")
    P0 = _initial_covariance(cfg, truth.pos[0, 0], truth.pos[0, 2])
    a = loosely_coupled(data, gnss, truth.q_bn[0], truth.vel_n[0], truth.pos[0], cfg)
    b = loosely_coupled(data, gnss, truth.q_bn[0], truth.vel_n[0], truth.pos[0], cfg, P0=P0)
    np.testing.assert_array_equal(a.std, b.std)
    P1 = P0.copy()
    P1[STATE.phi, STATE.phi] *= 4.0
    c = loosely_coupled_batch([data], [gnss], truth.q_bn[0], truth.vel_n[0], truth.pos[0], cfg, P0=P1)[0]
    assert c.std[0, 2] > 1.5 * a.std[0, 2]
    with pytest.raises(ValueError, match="P0"):
        loosely_coupled(data, gnss, truth.q_bn[0], truth.vel_n[0], truth.pos[0], cfg, P0=np.zeros((15, 15)))
