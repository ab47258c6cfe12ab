"""fogbook.sim.thermal (Book §1.1.3): thermal error model, ramp-and-soak profiles, the simulated thermal test.

References: closed forms written out here (a linear ramp's constant Shupe bias k dT/dt, the mean of a
quadratic over a linear sample (a^2 + ab + b^2) / 3, the first-order lag's response to a ramp), scipy's
ODE solver for the lag, and the Shupe integral (Shupe 1980) against its linear-gradient closed form.
"""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fogbook.sim import FogSpec
from fogbook.sim.thermal import (ThermalProfile, ThermalSpec, ramp_soak_profile, shupe_linear_gradient,
                                 shupe_rate_error, simulate_thermal_test)
from fogbook.units import DEG_PER_H, MINUTE, PPM, to_si

PROFILE = ramp_soak_profile(20.0, [(-40.0, 1.0, 60.0), (60.0, 1.0, 60.0), (20.0, 1.0, 30.0)])


def test_ramp_soak_profile_corners():
    """-40 .. +60 degC at 1 degC/min with soaks: corners at 0, 60, 120, 220, 280, 320, 350 min (exact)."""
    np.testing.assert_array_equal(PROFILE.times / MINUTE, [0, 60, 120, 220, 280, 320, 350])
    np.testing.assert_array_equal(PROFILE.temperatures, [20, -40, -40, 60, 60, 20, 20])
    assert PROFILE.chamber(90 * MINUTE) == -40.0 and PROFILE.chamber(170 * MINUTE) == 10.0
    with pytest.raises(ValueError, match="rate"):
        ramp_soak_profile(20.0, [(30.0, 0.0, 10.0)])
    with pytest.raises(ValueError, match="increase"):
        ThermalProfile([0.0, 10.0, 10.0], [20.0, 30.0, 40.0])


def test_linear_ramp_gives_a_constant_shupe_bias_exactly():
    """No lag, a ramp of 1 degC/min: every sample on the ramp has the Shupe bias k_S dT/dt = 0.05 deg/h exactly
    (rel 1e-12), every soak sample 0 (abs 1e-20); the noise-free output equals the thermal bias (static, no input)."""
    profile = ramp_soak_profile(20.0, [(20.0, 1.0, 10.0), (60.0, 1.0, 10.0)])
    spec = ThermalSpec(shupe_deg_h_per_degC_per_min=0.05)
    rec = simulate_thermal_test(FogSpec(), spec, profile, 1.0, 1)
    ramp = (rec.t >= 600.0) & (rec.t < 600.0 + 2400.0)
    np.testing.assert_allclose(rec.thermal_bias[ramp], 0.05 * DEG_PER_H, rtol=1e-12)
    np.testing.assert_allclose(rec.temperature_rate[ramp], 1.0 / MINUTE, rtol=1e-12)
    assert np.all(np.abs(rec.thermal_bias[~ramp]) < 1e-20)
    np.testing.assert_allclose(rec.output, rec.thermal_bias, rtol=1e-12, atol=1e-20)


def test_interval_means_of_the_polynomial_terms():
    """Bias k_1 d + k_2 d^2 and scale factor s_1 d + s_2 d^2 (d = T - T_ref) as interval means: with T linear over a
    sample from a to b, mean d = (a + b)/2 and mean d^2 = (a^2 + ab + b^2)/3 (closed form, rel 1e-12); the output
    with an input rate w is (1 + s) w + b (rel 1e-12)."""
    spec = ThermalSpec(bias_deg_h_per_degC=0.003, bias_deg_h_per_degC2=-4e-5, scale_factor_ppm_per_degC=3.0,
                       scale_factor_ppm_per_degC2=0.05, temp_ref_degC=25.0)
    w = to_si(10.0, "deg/s")
    rec = simulate_thermal_test(FogSpec(), spec, PROFILE, 0.5, 1, input_rate=w)
    edges = PROFILE.chamber(np.arange(rec.t.size + 1) * 2.0) - 25.0
    a, b = edges[:-1], edges[1:]
    m1, m2 = (a + b) / 2, (a * a + a * b + b * b) / 3
    np.testing.assert_allclose(rec.temperature - 25.0, m1, rtol=1e-12, atol=1e-12)
    bias = (0.003 * m1 - 4e-5 * m2) * DEG_PER_H
    np.testing.assert_allclose(rec.thermal_bias, bias, rtol=1e-12, atol=1e-22)
    np.testing.assert_allclose(rec.scale_factor, (3.0 * m1 + 0.05 * m2) * PPM, rtol=1e-12, atol=1e-22)
    np.testing.assert_allclose(rec.output, (1 + rec.scale_factor) * w + rec.thermal_bias, rtol=1e-12)


def test_coil_lag_follows_the_first_order_ode():
    """Lag 300 s: the closed-form coil temperature equals scipy's solution of tau T' = T_c - T (1e-7 degC) over the
    whole profile, and its rate is (T_c - T)/tau; on the first ramp (slope r = -1 degC/min) the rate is
    r (1 - e^(-t/tau)) (rel 1e-12)."""
    tau = 300.0
    t = np.linspace(0.0, PROFILE.duration, 4001)
    temp, rate = PROFILE.coil(t, tau)
    sol = solve_ivp(lambda s, y: (PROFILE.chamber(s) - y) / tau, (0.0, PROFILE.duration), [20.0], t_eval=t,
                    rtol=1e-11, atol=1e-11, max_step=20.0)
    np.testing.assert_allclose(temp, sol.y[0], atol=1e-7)
    np.testing.assert_allclose(rate, (PROFILE.chamber(t) - temp) / tau, rtol=1e-12, atol=1e-15)
    first = t < 3600.0
    np.testing.assert_allclose(rate[first], -(1.0 - np.exp(-t[first] / tau)) / MINUTE, rtol=1e-12, atol=1e-15)


def test_shupe_integral_and_its_linear_gradient_closed_form():
    """Shupe 1980: a heating rate growing linearly along the fibre by dR gives n_g beta L dR / (6 D) (trapezoid exact for
    a linear rate: rel 1e-12); a uniform rate and one symmetric about the midpoint give 0 (1e-20 rad/s); the error
    changes sign with the gradient and grows with L. For the book-scale coil (1 km, 10 cm) and a 1 % end-to-end
    difference of a 1 degC/min ramp it is about 0.9 deg/h (0.5-1.5)."""
    L, D, dr = 1000.0, 0.1, 0.01 / MINUTE
    z = np.linspace(0.0, 1.0, 201)
    closed = shupe_linear_gradient(dr, L, D)
    assert shupe_rate_error(1.0 / MINUTE + dr * z, L, D) == pytest.approx(closed, rel=1e-12)
    assert shupe_rate_error(1.0 / MINUTE - dr * z, L, D) == pytest.approx(-closed, rel=1e-12)
    assert abs(shupe_rate_error(np.full(201, 1.0 / MINUTE), L, D)) < 1e-20
    assert abs(shupe_rate_error(1.0 / MINUTE + dr * np.abs(z - 0.5), L, D)) < 1e-20
    assert shupe_linear_gradient(dr, 2 * L, D) == pytest.approx(2 * closed, rel=1e-15)
    assert 0.5 < closed / DEG_PER_H < 1.5


def test_seeds_give_each_run_its_own_stream_and_noise_is_the_fogspec():
    """seeds=: row k equals the single run with seed k (exactly); the noise of a soak with ARW only has the
    per-sample std N sqrt(fs) (within 5 %, 4.5 standard errors of 2000 samples)."""
    gyro = FogSpec(arw_deg_sqrt_h=0.01)
    spec = ThermalSpec(shupe_deg_h_per_degC_per_min=0.05)
    many = simulate_thermal_test(gyro, spec, PROFILE, 1.0, seeds=(3, 8))
    one = simulate_thermal_test(gyro, spec, PROFILE, 1.0, 8)
    np.testing.assert_array_equal(many.output[1], one.output)
    assert many.seeds == (3, 8) and one.seeds is None
    soak = (one.t >= 60 * MINUTE) & (one.t < 120 * MINUTE)
    noise = one.output[soak] - one.thermal_bias[soak]
    assert np.std(noise) == pytest.approx(gyro.arw * math.sqrt(1.0), rel=0.05)


def test_thermal_bad_inputs():
    with pytest.raises(TypeError, match="FogSpec"):
        simulate_thermal_test(ThermalSpec(), ThermalSpec(), PROFILE, 1.0)
    with pytest.raises(TypeError, match="ThermalProfile"):
        simulate_thermal_test(FogSpec(), ThermalSpec(), [(20, 1, 10)], 1.0)
    with pytest.raises(ValueError, match="time_constant_s"):
        ThermalSpec(time_constant_s=-1.0)
    with pytest.raises(ValueError, match="finite"):
        ThermalSpec(bias_deg_h_per_degC=float("nan"))
    with pytest.raises(ValueError, match="within the profile"):
        PROFILE.coil([PROFILE.duration + 10.0])
    with pytest.raises(ValueError, match="input_rate"):
        simulate_thermal_test(FogSpec(), ThermalSpec(), PROFILE, 1.0, input_rate=np.zeros(5))
