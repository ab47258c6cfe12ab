"""fogbook.thermal (Book §1.1.3): least-squares thermal compensation in T and dT/dt.

References: data built as A x (exact recovery), the LS covariance sigma^2 (A'A)^-1 against the scatter of an
ensemble of noisy fits, the normal-equation reference fit, the simulator's own thermal record (fogbook.sim),
and the centred difference of a quadratic (exact).
"""
import numpy as np
import pytest

from fogbook import thermal
from fogbook.sim import FogSpec
from fogbook.sim.thermal import ThermalSpec, ramp_soak_profile, simulate_thermal_test
from fogbook.units import DEG_PER_H, MINUTE, PPM, to_si

PROFILE = ramp_soak_profile(20.0, [(-40.0, 1.0, 60.0), (60.0, 1.0, 60.0), (20.0, 1.0, 30.0)])
FS = 0.5
T_EDGE, RATE_EDGE = PROFILE.coil(np.arange(int(PROFILE.duration * FS)) / FS, 200.0)
W_TABLE = np.where((np.arange(T_EDGE.size) // 150) % 2 == 0, 1.0, -1.0) * to_si(10.0, "deg/s")
TRUE = {"b0": 2e-7, "b1": 1e-8, "b2": -2e-10, "k_shupe": 2e-4, "s0": 3e-5, "s1": 2e-6}


def _design():
    a, names = thermal.thermal_design(T_EDGE, RATE_EDGE, W_TABLE, bias_degree=2, sf_degree=1)
    assert names == ("b0", "b1", "b2", "k_shupe", "s0", "s1")
    return a, np.array([TRUE[n] for n in names])


def test_least_squares_recovers_exact_coefficients_on_noise_free_data():
    """y = w + A x exactly: both solvers (SVD and the normal equations) return x to 1e-9 relative (the scaled columns keep A'A well conditioned),
    with a residual below 1e-15 rad/s (round-off of 0.17 rad/s readings); compensate() returns the input rate (rel 1e-12)."""
    a, x = _design()
    y = W_TABLE + a @ x
    for fit in (thermal.fit_thermal_model, thermal.fit_thermal_model_reference):
        m = fit(y, T_EDGE, RATE_EDGE, W_TABLE, bias_degree=2, sf_degree=1)
        np.testing.assert_allclose(m.coefficients, x, rtol=1e-9)
        assert m.residual_rms < 1e-15
        np.testing.assert_allclose(m.compensate(y, T_EDGE, RATE_EDGE), W_TABLE, rtol=1e-12)
    assert m["k_shupe"] == pytest.approx(TRUE["k_shupe"], rel=1e-9)
    assert m.datasheet()["k_shupe"] == pytest.approx(TRUE["k_shupe"] / (DEG_PER_H * MINUTE), rel=1e-9)
    assert "k_shupe" in m.summary()


def test_coefficient_errors_follow_the_least_squares_covariance():
    """White noise sigma = 1e-5 rad/s: over 400 noisy fits the std of each coefficient's error equals its LS standard
    error sqrt(sigma^2 (A'A)^-1)_ii within 15 % (the std of 400 draws has a 3.5 % standard error: over 4 of them), the
    mean error lies within 4 standard errors / sqrt(400) of 0, each fit's residual_rms is sigma within 3.5 % (5 standard errors,
    1/sqrt(2 x 10494)) and its
    stated covariance equals sigma^2 (A'A)^-1 of the unscaled design (rel 1e-6)."""
    a, x = _design()
    sigma = 1e-5
    expected = np.sqrt(np.diag(sigma**2 * np.linalg.inv(a.T @ a)))
    gen = np.random.default_rng(5)
    y = W_TABLE + a @ x + gen.normal(0.0, sigma, (400, a.shape[0]))
    models = thermal.fit_thermal_model(y, T_EDGE, RATE_EDGE, W_TABLE, bias_degree=2, sf_degree=1)
    errs = np.array([m.coefficients - x for m in models])
    np.testing.assert_allclose([m.residual_rms for m in models], sigma, rtol=0.035)
    m = models[-1]
    np.testing.assert_allclose(errs.std(axis=0, ddof=1), expected, rtol=0.15)
    assert np.all(np.abs(errs.mean(axis=0)) < 4 * expected / np.sqrt(400))
    np.testing.assert_allclose(m.covariance, m.residual_rms**2 * np.linalg.inv(a.T @ a), rtol=1e-6)


def test_fit_recovers_the_simulators_coefficients():
    """Noise-free simulated thermal test through fogbook.sim (lag 200 s, rate table +-10 deg/s): the fit with the
    record's exact interval-mean rate recovers the simulated k_1, k_2, k_S, s_1 (rel 1e-5: the fit takes the square
    of the mean temperature, the simulator the mean of the square, which differ by the temperature's variance within
    a sample) and a zero b_0 within 1e-6 of the largest thermal bias; with dT/dt differenced from the temperature
    record (what a user has) k_S comes back within 1 %."""
    spec = ThermalSpec(bias_deg_h_per_degC=0.002, bias_deg_h_per_degC2=-5e-5, shupe_deg_h_per_degC_per_min=0.05,
                       scale_factor_ppm_per_degC=2.0, temp_ref_degC=20.0, time_constant_s=200.0)
    rec = simulate_thermal_test(FogSpec(), spec, PROFILE, FS, 1, input_rate=W_TABLE)
    m = thermal.fit_thermal_model(rec.output, rec.temperature, rec.temperature_rate, rec.input_rate, bias_degree=2,
                                  sf_degree=1)
    assert m["b1"] == pytest.approx(spec.bias_coefficients[0], rel=1e-5)
    assert m["b2"] == pytest.approx(spec.bias_coefficients[1], rel=1e-5)
    assert m["k_shupe"] == pytest.approx(spec.shupe, rel=1e-5)
    assert m["s1"] == pytest.approx(2.0 * PPM, rel=1e-5)
    assert abs(m["b0"]) < 1e-6 * np.max(np.abs(rec.thermal_bias))
    d = thermal.fit_thermal_model(rec.output, rec.temperature, None, rec.input_rate, fs=FS, bias_degree=2, sf_degree=1)
    assert d["k_shupe"] == pytest.approx(spec.shupe, rel=0.01)


def test_temperature_rate_is_exact_for_a_quadratic():
    """Centred differences are exact for a quadratic in the interior (1e-12), one-sided at the ends."""
    t = np.arange(50) / 2.0
    temp = 3.0 + 0.2 * t - 0.01 * t**2
    rate = thermal.temperature_rate(temp, 2.0)
    np.testing.assert_allclose(rate[1:-1], 0.2 - 0.02 * t[1:-1], rtol=1e-12, atol=1e-14)


def test_thermal_fit_refusals():
    """A static test cannot separate the scale factor; a constant temperature does not excite the Shupe column;
    the Shupe column needs a rate or fs; too few samples are refused."""
    a, x = _design()
    y = a @ x
    with pytest.raises(ValueError, match="cannot separate the scale factor"):
        thermal.fit_thermal_model(y, T_EDGE, RATE_EDGE, 0.0, sf_degree=0)
    with pytest.raises(ValueError, match="zero"):
        thermal.fit_thermal_model(np.ones(100), np.full(100, 25.0), np.zeros(100), bias_degree=0)
    with pytest.raises(ValueError, match="fs="):
        thermal.fit_thermal_model(y, T_EDGE)
    with pytest.raises(ValueError, match="samples cannot fit"):
        thermal.fit_thermal_model(y[:3], T_EDGE[:3], RATE_EDGE[:3], bias_degree=2)
    with pytest.raises(ValueError, match="temperature"):
        thermal.fit_thermal_model(y, T_EDGE[:-1], RATE_EDGE)


def test_records_of_one_test_are_fitted_together():
    """A (runs, n) output gives one model per run, equal to fitting each run alone (rel 1e-10), for both solvers."""
    a, x = _design()
    gen = np.random.default_rng(2)
    y = W_TABLE + a @ x + gen.normal(0.0, 1e-5, (3, a.shape[0]))
    for fit in (thermal.fit_thermal_model, thermal.fit_thermal_model_reference):
        many = fit(y, T_EDGE, RATE_EDGE, W_TABLE, bias_degree=2, sf_degree=1)
        assert isinstance(many, tuple) and len(many) == 3
        one = fit(y[2], T_EDGE, RATE_EDGE, W_TABLE, bias_degree=2, sf_degree=1)
        np.testing.assert_allclose(many[2].coefficients, one.coefficients, rtol=1e-10)
        assert many[2].residual_rms == pytest.approx(one.residual_rms, rel=1e-10)
