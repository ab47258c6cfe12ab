"""Tests of the nonlinear SINS/GNSS error model and the open-loop filters of fogbook.integration (Book §6.4.1,
§6.5.3), with the simulator's runs from fogbook.studies.fault.

References: the exact rotation of a velocity increment by a heading error (Rodrigues, fogbook.rotation); the
linear Kalman filter (on the linear model the CDKF is the KF, to round-off; on a near-linear case it is close);
the chi-square distribution of the NEES of a consistent filter over a Monte Carlo ensemble whose initial errors
and biases are drawn from the filter's own prior."""
import math

import numpy as np
import pytest

from fogbook import earth
from fogbook.filters import chi2_bounds
from fogbook.integration import nonlinear_error_transition, open_loop_batch
from fogbook.ins_errors import STATE
from fogbook.rotation import dcm_from_rotvec, skew
from fogbook.studies.fault import consistency_study, detection_scenario, detection_study, nonlinear_scenario

LAT = 34.0 * math.pi / 180


def test_nonlinear_term_is_the_exact_rotation_of_the_velocity_increment():
    """With Phi = I and no sensor errors, x+ - x = D(x): for an attitude error phi and a specific-force
    increment dV the exact velocity error of the interval is (I - exp([phi x])) dV; the linear model has
    dV x phi; D must be the difference (1e-14). For a 20-deg heading error and 10 m/s of acceleration the
    along-track part the linear model misses is 10 (1 - cos 20 deg) = 0.60 m/s."""
    gen = np.random.default_rng(0)
    phis = np.vstack([gen.normal(size=(5, 3)) * 0.3, [[0.0, 0.0, math.radians(20.0)]]])
    dV = np.array([0.0, 10.0, 0.0])
    x = np.zeros((1, phis.shape[0], 15))
    x[0, :, STATE.phi] = phis
    out = nonlinear_error_transition(x, np.eye(15)[None], dV[None], np.eye(3)[None], 1.0, np.array([LAT]))
    for i, phi in enumerate(phis):
        exact = (np.eye(3) - dcm_from_rotvec(phi)) @ dV
        np.testing.assert_allclose(out[0, i, STATE.dv], exact - np.cross(dV, phi), rtol=0, atol=1e-14)
    assert out[0, -1, 4] == pytest.approx(10.0 * (1 - math.cos(math.radians(20.0))), rel=1e-12)
    # position takes half the velocity change (trapezoid), in rad; the fixed vertical channel has no D
    R_M, _ = earth.radii(LAT)
    assert out[0, -1, 6] == pytest.approx(0.5 * out[0, -1, 4] / R_M, rel=1e-12)
    fixed = nonlinear_error_transition(x, np.eye(15)[None], np.array([[0.0, 0.0, 9.8]]), np.eye(3)[None], 1.0,
                                       np.array([LAT]), vertical="fixed")
    assert np.all(fixed[..., 5] == 0.0)


def test_nonlinear_term_is_second_order_for_small_errors():
    """|D| falls as |phi|^2 (slope 2.0 within 0.05 in log-log) when the sensor errors are zero."""
    sizes = np.array([1e-2, 1e-3, 1e-4])
    x = np.zeros((1, 3, 15))
    x[0, :, 2] = sizes
    x[0, :, 0] = 0.5 * sizes
    out = nonlinear_error_transition(x, np.eye(15)[None], np.array([[3.0, 4.0, 9.8]]), np.eye(3)[None], 1.0,
                                     np.array([LAT]))
    d = np.linalg.norm(out[0, :, STATE.dv], axis=1)
    assert np.polyfit(np.log(sizes), np.log(d), 1)[0] == pytest.approx(2.0, abs=0.05)


@pytest.fixture(scope="module")
def small_errors():
    """20 runs with a 0.1-deg heading prior (a near-linear case)."""
    sc = nonlinear_scenario(range(20), heading_sigma_deg=0.1)
    return sc, consistency_study(sc, range(100, 120), methods=("kf", "cdkf"))


def test_cdkf_on_the_linear_model_is_the_kalman_filter(small_errors):
    """model="linear": the CDKF's transforms are exact, so it equals the batched KF to round-off
    (1e-6 of the KF's sigma: 180 steps of 15 states scaled over 16 orders of magnitude)."""
    sc, cs = small_errors
    ins = sc.ins
    z = cs.runs["kf"].innov      # the identity holds for any data: the KF's own innovations serve
    z = np.where(np.isnan(z), 0.0, z)
    kf = open_loop_batch(z, ins.pos, ins.vel, ins.f_n, ins.C_bn, ins.dt, sc.config, method="kf")
    cd = open_loop_batch(z, ins.pos, ins.vel, ins.f_n, ins.C_bn, ins.dt, sc.config, method="cdkf", model="linear")
    assert np.max(np.abs(cd.x - kf.x) / kf.std) < 1e-6
    assert np.max(np.abs(cd.std / kf.std - 1.0)) < 1e-6


def test_cdkf_on_a_near_linear_case_is_close_to_the_kalman_filter(small_errors):
    """Nonlinear model, 0.1-deg heading prior: the CDKF stays within 0.05 sigma of the KF at every fix of every run
    (the first-order terms phi x nabla of D: 1.7e-3 rad x 1e-3 m/s^2 x 180 s = 3e-4 m/s, 0.006 sigma_v); both
    are consistent there (mean NEES 7 within 20 %)."""
    _, cs = small_errors
    dx = np.abs(cs.runs["cdkf"].x - cs.runs["kf"].x) / cs.runs["kf"].std
    assert dx.max() < 0.05
    for m in ("kf", "cdkf"):
        assert 5.6 < cs.mean_nees(m).mean() < 8.4


def test_monte_carlo_nees_band_large_heading_error():
    """40 runs with a 10-deg heading prior (initial errors and biases drawn from the filter's prior): the
    ensemble-mean NEES of the CDKF (7 states) lies inside the two-sided 99 % band of chi-square(7 x 40)/40 at
    >= 90 % of the fixes (a consistent filter: ~99 %, the fixes are correlated); the linearised KF's leaves it at
    more than a third of them."""
    sc = nonlinear_scenario(range(40), heading_sigma_deg=10.0)
    cs = consistency_study(sc, range(500, 540), methods=("kf", "cdkf"))
    lo, hi = chi2_bounds(7, 40, 0.99)
    inside = {m: np.mean((cs.nees(m).mean(axis=0) >= lo) & (cs.nees(m).mean(axis=0) <= hi)) for m in ("kf", "cdkf")}
    assert inside["cdkf"] >= 0.9
    assert inside["kf"] < 2 / 3


def test_detection_study_with_the_open_loop_filters():
    """detection_study(filters=...) adds the filter's innovation test and its hybrid; on the fault-free fixes
    (15 to 120 s) the strong-tracking CDKF's unfaded NIS averages 3 (chi-square(3)) within 15 % (4 runs x 105
    fixes: standard error ~4 %, plus the model's approximations)."""
    sc = detection_scenario(seeds=range(4), duration_s=150.0)
    st = detection_study(sc, "step", 5.0, onset_s=120.0, gnss_seeds=range(100, 104), filters=("st-cdkf",),
                         beta=3.0, horizon=20)
    assert {"st-cdkf", "hybrid st-cdkf"} <= set(st.stats)
    assert np.mean(st.stats["st-cdkf"][:, 15:st.onset]) == pytest.approx(3.0, rel=0.15)
    with pytest.raises(ValueError, match="method"):
        detection_study(sc, "step", 5.0, onset_s=120.0, gnss_seeds=range(100, 104), filters=("ukf",), horizon=20)
