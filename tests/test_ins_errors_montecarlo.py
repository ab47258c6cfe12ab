"""The phi-angle error model's covariance against Monte Carlo runs of the nonlinear mechanization
(fogbook.studies.ins_errors.monte_carlo: the simulator's Imu corrupts the increments).

150 runs of 1 h static navigation (1 Hz increments, vertical channel held) with random turn-on
gyro and accelerometer biases, ARW, VRW and initial attitude/velocity errors, all navigated at
once by fogbook.strapdown.navigate; the model is the 15-state error equation discretised by Van
Loan and propagated, its spec built from the same FogSpec/AccelSpec (ImuErrorSpec.from_specs).
Statistical tolerance: with N = 150 runs the sample standard deviation has a relative spread of
1/sqrt(2N) = 5.8 %, so per-state ratios must lie within +-20 % (3.5 sigma); the mean NEES over
the 7 horizontal states must be within 4 sigma of 7 (sigma = sqrt(2*7/N)).
"""
import numpy as np
import pytest

from fogbook import sim
from fogbook.filters import nees
from fogbook.ins_errors import STATE, ImuErrorSpec, static_covariance
from fogbook.rotation import dcm_from_euler
from fogbook.studies.ins_errors import monte_carlo
from fogbook.units import DEG, to_si

LAT = 34 * DEG
EULER = (0.0, 0.0, 0.5)
GYRO = sim.FogSpec(bias_deg_h=0.02, arw_deg_sqrt_h=0.01)
ACCEL = sim.AccelSpec(bias_ug=100, vrw_ug_sqrt_hz=to_si(0.01, "m/s/sqrt(h)") / to_si(1, "ug/sqrt(Hz)"))
ATT0 = (to_si(20, "arcsec"), to_si(20, "arcsec"), to_si(3, "arcmin"))
HORIZONTAL = STATE.indices("phi_E", "phi_N", "phi_U", "dv_E", "dv_N", "dlat", "dlon")


@pytest.fixture(scope="module")
def study():
    duration = 3600.0
    truth = sim.static(duration, 1.0, LAT, euler=EULER)
    err = monte_carlo(truth, GYRO, ACCEL, 150, rng=11, att0=ATT0, vel0=0.01)
    spec = ImuErrorSpec.from_specs(GYRO, ACCEL, att0=ATT0, vel0=0.01)
    t, P = static_covariance(LAT, dcm_from_euler(np.array(EULER)), spec, duration, 1.0)
    x = np.concatenate([err.att, err.vel, err.pos], axis=-1)     # STATE.phi, .dv, .dpos
    return t, P, x


def test_monte_carlo_std_matches_model(study):
    t, P, x = study
    epochs = [600, 1200, 2400, 3600]
    mc = x[:, epochs][..., HORIZONTAL].std(axis=0)
    model = np.sqrt(np.einsum("kii->ki", P[epochs]))[:, HORIZONTAL]
    ratio = mc / model
    assert np.all((ratio > 0.8) & (ratio < 1.2)), ratio


def test_monte_carlo_nees_matches_model(study):
    t, P, x = study
    epochs = [900, 1800, 2700, 3600]
    sel = np.ix_(HORIZONTAL, HORIZONTAL)
    for k in epochs:
        m = np.mean(nees(x[:, k, HORIZONTAL], P[k][sel]))
        assert abs(m - 7.0) < 4 * np.sqrt(14 / x.shape[0]), (k, m)


def test_monte_carlo_without_errors_is_exact():
    err = monte_carlo(sim.static(600.0, 1.0, LAT), sim.FogSpec(), sim.AccelSpec(), 2, rng=0)
    assert err.att.shape == (2, 601, 3)
    # only the 1 Hz mechanization's own second-order error is left: measured 1.1 mm, 5e-6 m/s in 10 min
    assert np.max(np.abs(err.pos_m)) < 5e-3 and np.max(np.abs(err.vel)) < 2e-5


def test_monte_carlo_bad_input():
    truth = sim.static(10.0, 1.0, LAT)
    with pytest.raises(TypeError, match="gyro must be a FogSpec"):
        monte_carlo(truth, {"bias_deg_h": 0.1}, sim.AccelSpec(), 3, rng=0)
    with pytest.raises(ValueError, match="n_runs must be >= 1"):
        monte_carlo(truth, GYRO, ACCEL, 0, rng=0)
    with pytest.raises(ValueError, match="att0 must be >= 0"):
        monte_carlo(truth, GYRO, ACCEL, 2, rng=0, att0=-1.0)
    with pytest.raises(TypeError, match="truth must be a MotionTruth"):
        monte_carlo(object(), GYRO, ACCEL, 2, rng=0)


def test_monte_carlo_seeds_give_each_run_its_own_draws():
    """With seeds=, each run's biases, noise and initial errors come from its own seed only."""
    truth = sim.static(300.0, 1.0, LAT)
    a = monte_carlo(truth, GYRO, ACCEL, seeds=[5, 6], att0=ATT0, vel0=0.01)
    b = monte_carlo(truth, GYRO, ACCEL, seeds=[6, 7, 8], att0=ATT0, vel0=0.01)
    assert a.att.shape[0] == 2 and b.att.shape[0] == 3
    # the same draws; only the batch navigation's round-off differs with the batch size
    for x, y in ((a.att[1], b.att[0]), (a.pos_m[1], b.pos_m[0])):
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-6 * np.max(np.abs(x)))
    with pytest.raises(ValueError, match="one seed per run"):
        monte_carlo(truth, GYRO, ACCEL, 3, seeds=[1, 2])
    with pytest.raises(ValueError, match="n_runs or seeds"):
        monte_carlo(truth, GYRO, ACCEL)
