"""Tests of fogbook.integration.loosely_coupled_batch: R runs of the loosely coupled INS/GNSS filter at once.

Reference: :func:`fogbook.integration.loosely_coupled` run by run. The batch stacks the same algebra (error
dynamics, Van Loan discretisation, Joseph-form update, closed-loop feedback with the Markov decay of the
compensation) and makes one strapdown call per fix for all runs; the strapdown block iteration then stops on
the largest change over the runs (tolerance 1e-9 m/s), so the two agree to round-off and that tolerance:
attitude 1e-12, position 1e-15 rad, velocity 1e-9 m/s, sigmas 1e-10 relative.
"""
import numpy as np
import pytest

from fogbook.ins_errors import SensorErrorModel, discretize, error_dynamics, noise_input, noise_psd
from fogbook.integration import (IntegrationConfig, _discretize_batch, _error_dynamics_batch, loosely_coupled,
                                 loosely_coupled_batch)
from fogbook.rotation import dcm_from_euler, quat_from_rotvec, quat_multiply
from fogbook.sim import AccelSpec, FogSpec, GnssReceiver, Imu, Segment, driven
from fogbook.studies.integration import _configs
from fogbook.units import DEG, to_si


def test_batched_error_dynamics_and_discretisation_equal_the_single_ones():
    gen = np.random.default_rng(1)
    r = 6
    lat, h = gen.uniform(0.3, 0.9, r), gen.uniform(0.0, 500.0, r)
    v, f = gen.normal(0.0, 10.0, (r, 3)), gen.normal(0.0, 1.0, (r, 3)) + [0.0, 0.0, 9.8]
    C = dcm_from_euler(gen.uniform(-1.0, 1.0, (r, 3)))
    sens = [SensorErrorModel(gyro="markov", gyro_tc=100.0) if i % 2 else SensorErrorModel() for i in range(r)]
    G = noise_input()
    Qc = [noise_psd(1e-5 * (i + 1), 1e-4, 1e-6 * (i % 2), 0.0) for i in range(r)]
    for vertical in ("free", "fixed"):
        Fb = _error_dynamics_batch(lat, h, v, f, C, np.stack([s.diag() for s in sens]), vertical)
        Fs = np.stack([error_dynamics(lat[i], h[i], v[i], f[i], C[i], sensors=sens[i], vertical=vertical)
                       for i in range(r)])
        assert np.array_equal(Fb, Fs)
    for dt in (0.1, 1.0, 30.0):
        Phi, Qd = _discretize_batch(Fs, np.stack([G @ q @ G.T for q in Qc]), dt)
        for i in range(r):
            P1, Q1 = discretize(Fs[i], G, Qc[i], dt)
            assert np.allclose(Phi[i], P1, rtol=0.0, atol=1e-14 * np.abs(P1).max())
            assert np.allclose(Qd[i], Q1, rtol=0.0, atol=1e-13 * np.abs(Q1).max())


@pytest.fixture(scope="module")
def short_drive():
    lat = 34.0 * DEG
    S = Segment
    truth = driven([S.cruise(10.0), S.accelerate(10.0, 8.0), S.turn(10.0, 1.0), S.cruise(40.0), S.turn(10.0, -1.0),
                    S.cruise(20.0)], 10.0, lat)
    accel = AccelSpec(bias_ug=100.0, vrw_ug_sqrt_hz=20.0)
    gyro = FogSpec(markov_sigma_deg_h=2.0, markov_tc_s=100.0, arw_deg_sqrt_h=0.02)
    cfgs = _configs(gyro, accel, to_si(2.0, "deg/h"), measure="posvel",
                    att_sigma=(to_si(30.0, "arcsec"),) * 2 + (to_si(5.0, "arcmin"),), vel_sigma=0.05, pos_sigma=3.0,
                    accel_sigma=to_si(200.0, "ug"))
    q0 = quat_multiply(quat_from_rotvec(-np.array([1e-4, -1e-4, 1e-3])), truth.q_bn[0])
    gen = np.random.default_rng(5)
    runs = []
    for i in range(3):
        gnss = GnssReceiver(outages=((50.0, 80.0),)).measure(truth, rng=gen)
        imu = Imu(gyro=gyro, accel=accel).measure(truth, rng=gen)
        runs.append((imu, gnss, cfgs["markov" if i % 2 else "constant"]))
    return truth, q0, runs


def test_batch_equals_runs_one_by_one(short_drive):
    truth, q0, runs = short_drive
    batch = loosely_coupled_batch([r[0] for r in runs], [r[1] for r in runs], q0, truth.vel_n[0], truth.pos[0],
                                  [r[2] for r in runs])
    assert len(batch) == len(runs)
    for (imu, gnss, cfg), b in zip(runs, batch):
        a = loosely_coupled(imu, gnss, q0, truth.vel_n[0], truth.pos[0], cfg)
        assert np.array_equal(a.t_fix, b.t_fix) and np.array_equal(a.valid, b.valid)
        assert np.allclose(a.nav.q_bn, b.nav.q_bn, rtol=0.0, atol=1e-12)
        assert np.allclose(a.nav.pos[:, :2], b.nav.pos[:, :2], rtol=0.0, atol=1e-15)
        assert np.allclose(a.nav.vel_n, b.nav.vel_n, rtol=0.0, atol=1e-9)
        assert np.allclose(a.std, b.std, rtol=1e-10, atol=0.0)
        assert np.allclose(a.gyro_bias, b.gyro_bias, rtol=0.0, atol=1e-13)
        assert np.array_equal(np.isnan(a.nis), np.isnan(b.nis))
        assert np.allclose(a.nis[~np.isnan(a.nis)], b.nis[~np.isnan(b.nis)], rtol=1e-6)


def test_batch_rejects_mixed_configs_and_epochs(short_drive):
    truth, q0, runs = short_drive
    (imu, gnss, cfg), other = runs[0], IntegrationConfig(measure="pos")
    with pytest.raises(ValueError, match="same measure"):
        loosely_coupled_batch([imu, imu], [gnss, gnss], q0, truth.vel_n[0], truth.pos[0], [cfg, other])
    with pytest.raises(ValueError, match="one GNSS record per IMU"):
        loosely_coupled_batch([imu, imu], [gnss], q0, truth.vel_n[0], truth.pos[0], cfg)
    with pytest.raises(TypeError, match="IntegrationConfig"):
        loosely_coupled_batch([imu], [gnss], q0, truth.vel_n[0], truth.pos[0], ["posvel"])
