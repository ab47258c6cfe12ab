"""Tests of fogbook.denoise (Book §1.4-1.5): RLS vs batch, Kalman filter vs the Riccati prediction
(scipy.linalg.solve_discrete_are as the independent reference), and the simple application models."""
import math

import numpy as np
import pytest
from scipy.optimize import approx_fprime, minimize
from scipy.signal import lfilter

from fogbook import denoise as dn
from fogbook import timeseries as ts
from fogbook.sim.errors import FogSpec, simulate_gyro_error
from fogbook.units import EARTH_RATE

PHI = np.array([1.5, -0.6])
QV, RV = 0.04, 1.0


def ar_plus_noise(n, seed):
    rng = np.random.default_rng(seed)
    s = lfilter([1.0], np.r_[1.0, -PHI], rng.standard_normal(n + 1000) * math.sqrt(QV))[1000:]
    return s, s + rng.standard_normal(n) * math.sqrt(RV)


TRUE = dn.ArNoiseModel(PHI, QV, RV, float(ts.arma_acf(PHI, [], QV, 0)[0]))


def test_rls_ar_equals_batch_ls_with_lambda_one():
    """lam = 1: RLS is batch LS up to the prior, worth 1/delta = 1e-8 samples against 5000."""
    x = lfilter([1.0], [1, -0.9, 0.2], np.random.default_rng(0).standard_normal(5000))
    r = dn.rls_ar(x, 2, 1.0, delta=1e8)
    np.testing.assert_allclose(r.final, ts.fit_ar(x, 2, "ls").ar, atol=1e-9)
    assert r.params.shape == (5000, 2)


def test_rls_ar_forgetting_tracks_batch():
    """lam = 0.999 (window ~1000 samples): final estimate within 4 standard errors of a 1000-sample fit
    (stderr ~ sqrt((1-phi2^2)/1000) ~ 0.03) of the batch value."""
    x = lfilter([1.0], [1, -0.9, 0.2], np.random.default_rng(1).standard_normal(20000))
    r = dn.rls_ar(x, 2, 0.999)
    np.testing.assert_allclose(r.final, ts.fit_ar(x, 2, "ls").ar, atol=0.12)
    assert r.sigma2[-1] == pytest.approx(1.0, rel=0.15)


def test_rls_arma_converges_to_batch_css():
    """RPEM converges to the batch CSS estimate: at n = 1e4 the batch standard errors are ~0.01 and the
    recursive estimate is within 0.02 of the batch one; extended LS is consistent too but slower (0.04)."""
    x = lfilter([1.0, 0.5], [1, -0.7], np.random.default_rng(2).standard_normal(10000))
    b = ts.fit_arma(x, 1, 1)
    np.testing.assert_allclose(dn.rls_arma(x, 1, 1).final, np.r_[b.ar, b.ma], atol=0.02)
    np.testing.assert_allclose(dn.rls_arma(x, 1, 1, method="els").final, np.r_[b.ar, b.ma], atol=0.04)
    with pytest.raises(ValueError, match="method"):
        dn.rls_arma(x, 1, 1, method="lms")
    with pytest.raises(ValueError, match="theta0"):
        dn.rls_arma(x, 1, 1, theta0=[0.5])


def test_steady_state_matches_solve_discrete_are():
    linalg = pytest.importorskip("scipy.linalg")
    ss = dn.steady_state(TRUE)
    F, H, Q = dn.ar_state_space(PHI, QV)
    P = linalg.solve_discrete_are(F.T, H.T, Q, np.array([[RV]]))
    np.testing.assert_allclose(ss.P_prior, P, rtol=1e-10)
    K = P @ H.T / (H @ P @ H.T + RV)
    np.testing.assert_allclose(ss.K, K[:, 0], rtol=1e-10)
    assert ss.raw_var == pytest.approx(TRUE.signal_var + RV)


def test_kalman_filter_reduces_variance_as_predicted():
    """n = 4e4 samples; the error and filtered-output variances are averages of correlated squares
    (correlation time ~10 samples), so their relative sampling error is ~2-3 %: tolerance 6 %."""
    s, z = ar_plus_noise(40000, 3)
    kd = dn.kalman_denoise(z, TRUE)
    ss = kd.steady
    assert np.var(kd.filtered[500:] - s[500:]) == pytest.approx(ss.error_var, rel=0.06)
    assert np.var(kd.filtered[500:]) == pytest.approx(ss.filtered_var, rel=0.06)
    assert np.var(kd.filtered) / np.var(z) == pytest.approx(ss.variance_ratio, rel=0.08)
    assert kd.std[-1] == pytest.approx(math.sqrt(ss.error_var), rel=1e-6)


def test_steady_state_filter_equals_kalman_after_transient():
    _, z = ar_plus_noise(3000, 4)
    kd = dn.kalman_denoise(z, TRUE)
    fast = dn.steady_state_denoise(z, TRUE)
    np.testing.assert_allclose(fast[1000:], kd.filtered[1000:], atol=1e-9)


@pytest.mark.parametrize("seed", [5, 6, 7])
def test_fit_ar_plus_noise_recovers_model(seed):
    """Whittle fit on 4e4 samples: phi to 0.05, q and r to 20 % / 5 % (r is set by the flat high-frequency
    periodogram, many ordinates; q by the narrow low-frequency peak, fewer)."""
    _, z = ar_plus_noise(40000, seed)
    m = dn.fit_ar_plus_noise(z, 2)
    np.testing.assert_allclose(m.ar, PHI, atol=0.05)
    assert m.q == pytest.approx(QV, rel=0.2)
    assert m.r == pytest.approx(RV, rel=0.05)


# AR(1) + white: a first-order Markov drift (phi = 0.95, sigma_w = 0.3) under white noise sigma_v = 1
PHI1, SIGMA_W, SIGMA_V = 0.95, 0.3, 1.0


def ar1_plus_white(n, seed):
    rng = np.random.default_rng(seed)
    s = lfilter([1.0], [1.0, -PHI1], rng.standard_normal(n + 2000) * SIGMA_W)[2000:]
    return s + rng.standard_normal(n) * SIGMA_V


def whittle_standard_errors(n):
    """Asymptotic standard errors of the Whittle estimate of (phi, ln q, ln r) for AR(1) + white noise,
    computed here from the true spectrum f(w) = q / (1 - 2 phi cos w + phi^2) + r: the inverse of the
    Whittle information sum_k D_k D_k', D_k = d ln f(w_k) / d(phi, ln q, ln r) (Brockwell & Davis
    §10.8), over w_k = 2 pi k / n, k = 1..(n-1)//2."""
    q, r = SIGMA_W**2, SIGMA_V**2
    w = 2.0 * np.pi * np.arange(1, (n - 1) // 2 + 1) / n
    den = 1.0 - 2.0 * PHI1 * np.cos(w) + PHI1**2
    f = q / den + r
    D = np.column_stack([q * (2.0 * np.cos(w) - 2.0 * PHI1) / den**2 / f, q / den / f, r / f])
    return np.sqrt(np.diag(np.linalg.inv(D.T @ D)))


@pytest.mark.parametrize("seed", range(5))
def test_fit_ar_plus_noise_ar1_within_standard_errors(seed):
    """1 500 samples (the size that took 90 s before): phi, ln q, ln r within 4 asymptotic standard errors
    of the truth (SE 0.012, 0.19, 0.045 from whittle_standard_errors; their Monte Carlo check is below)."""
    m = dn.fit_ar_plus_noise(ar1_plus_white(1500, seed), 1)
    err = np.array([m.ar[0] - PHI1, math.log(m.q / SIGMA_W**2), math.log(m.r / SIGMA_V**2)])
    assert np.all(np.abs(err) < 4.0 * whittle_standard_errors(1500)), err / whittle_standard_errors(1500)
    assert m.signal_var == pytest.approx(m.q / (1.0 - m.ar[0] ** 2), rel=1e-10)


def test_fit_ar_plus_noise_spread_matches_the_standard_errors():
    """60 records of 1 500 samples: the spread of (phi, ln q, ln r) matches the asymptotic standard
    errors within 35 % (sampling error of a standard deviation from 60 draws is ~9 %, and phi's
    distribution is skewed by the bound at 1 at this length), and the mean error is below 0.6 SE
    (the mean of 60 draws has 0.13 SE of noise; Whittle's O(1/n) bias adds a little)."""
    se = whittle_standard_errors(1500)
    est = np.array([[m.ar[0], math.log(m.q), math.log(m.r)] for m in
                    (dn.fit_ar_plus_noise(ar1_plus_white(1500, 100 + s), 1) for s in range(60))])
    truth = np.array([PHI1, math.log(SIGMA_W**2), math.log(SIGMA_V**2)])
    np.testing.assert_allclose(est.std(axis=0), se, rtol=0.35)
    assert np.all(np.abs(est.mean(axis=0) - truth) < 0.6 * se)


def _criterion(z, p):
    """The Whittle criterion fit_ar_plus_noise minimises, on the unit-variance record."""
    d = z - z.mean()
    d = d / d.std()
    n = d.size
    k = np.arange(1, (n - 1) // 2 + 1)
    basis = np.exp(-1j * np.outer(2 * np.pi * k / n, np.arange(1, p + 1)))
    return dn._Whittle(np.abs(np.fft.rfft(d)[k]) ** 2 / n, basis)


@pytest.mark.parametrize("p", [1, 2, 3])
def test_whittle_gradient_and_step_up_jacobian_match_finite_differences(p):
    """Reference: central-ish finite differences (scipy approx_fprime, step 1e-7: error ~1e-7 relative),
    at a random point. The step-up Jacobian d phi / d kappa likewise."""
    rng = np.random.default_rng(p)
    crit = _criterion(ar_plus_noise(800, p)[1], p)
    theta = np.r_[rng.uniform(-1.0, 1.0, p), -1.0, -0.5]
    _, grad, fisher = crit.scoring_terms(theta)
    np.testing.assert_allclose(grad, approx_fprime(theta, crit.value, 1e-7), rtol=1e-4, atol=1e-7)
    assert np.all(np.linalg.eigvalsh(fisher) > 0)
    kappa = rng.uniform(-0.9, 0.9, p)
    _, jac = dn._ar_from_reflections_jac(kappa)
    fd = np.column_stack([(dn._ar_from_reflections(kappa + 1e-7 * e) - dn._ar_from_reflections(kappa - 1e-7 * e))
                          / 2e-7 for e in np.eye(p)])
    np.testing.assert_allclose(jac, fd, atol=1e-8)


@pytest.mark.parametrize("p", [1, 2])
def test_fit_ar_plus_noise_is_a_minimum_an_independent_optimiser_cannot_improve(p):
    """Reference: scipy's Nelder-Mead (derivative-free) restarted from the fit. It may not lower the
    Whittle log-likelihood (K times the criterion) by more than 1e-5, i.e. the fit is a minimum to far
    below any statistically meaningful difference (which is ~1)."""
    z = ar_plus_noise(3000, 11)[1] if p == 2 else ar1_plus_white(3000, 11)
    m = dn.fit_ar_plus_noise(z, p)
    crit = _criterion(z, p)
    var = np.var(z)
    theta = np.r_[np.arctanh(dn._reflections_from_ar(m.ar)), math.log(m.q / var), math.log(m.r / var)]
    polished = minimize(crit.value, theta, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-14,
                                                                          "maxiter": 20000})
    assert crit.periodogram.size * (crit.value(theta) - polished.fun) < 1e-5


def test_fit_ar_plus_noise_on_a_bias_instability_record():
    """The reported failure: a simulated FOG (N = 0.005 deg/sqrt(h), B = 0.05 deg/h, 1 Hz, 1 500 s;
    seed 1) made the old fit ask for ~2 GiB in arma_acf (phi within 1e-8 of 1). Now the fit returns a
    stationary model whose Var(s) equals arma_acf's (rtol 1e-5: the AR(1) system's condition number
    is 2/(1 - phi^2)), and the Kalman filter runs on it."""
    spec = FogSpec(arw_deg_sqrt_h=0.005, bias_instability_deg_h=0.05)
    for seed in (0, 1, 2):
        z = simulate_gyro_error(spec, 1500, 1.0, rng=seed)
        m = dn.fit_ar_plus_noise(z, 1)
        assert abs(m.ar[0]) < 1.0 and m.q > 0 and m.r > 0 and math.isfinite(m.signal_var)
        assert m.signal_var == pytest.approx(float(ts.arma_acf(m.ar, [], m.q, 0)[0]), rel=1e-5)
        kd = dn.kalman_denoise(z, m)
        assert np.all(np.isfinite(kd.filtered)) and np.all(np.isfinite(kd.std))


def test_fit_ar_plus_noise_bad_inputs():
    with pytest.raises(ValueError, match="constant"):
        dn.fit_ar_plus_noise(np.full(200, 3.0), 1)
    with pytest.raises(ValueError, match="z"):
        dn.fit_ar_plus_noise(np.r_[np.zeros(199), np.nan], 1)
    with pytest.raises(ValueError, match="p"):
        dn.fit_ar_plus_noise(np.arange(200.0), 0)


def test_ar_reflection_roundtrip():
    phi = np.array([1.2, -0.5, 0.1])
    np.testing.assert_allclose(dn._ar_from_reflections(dn._reflections_from_ar(phi)), phi, atol=1e-12)


def test_schuler_constant_drift_closed_form():
    eps, fs = 1e-7, 10.0
    dp = dn.schuler_position_error(np.full(36000, eps), fs)
    R, ws = 6378137.0, math.sqrt(9.80665 / 6378137.0)
    t = np.arange(1, 36001) / fs
    np.testing.assert_allclose(dp, -R * eps * (t - np.sin(ws * t) / ws), rtol=1e-9, atol=1e-6)


def test_alignment_heading_error_constant():
    lat = math.radians(34.0)
    eps = 1e-8
    h = dn.alignment_heading_errors(np.full(1000, eps), 10.0, 20.0, lat)
    assert h.size == 5
    np.testing.assert_allclose(h, eps / (EARTH_RATE * math.cos(lat)))


def test_precision_summary_white_plus_ar():
    s, z = ar_plus_noise(2**15, 8)
    kd = dn.steady_state_denoise(z, TRUE)
    ps = dn.precision_summary(z, kd, 100.0)
    assert ps.std_filtered < ps.std_raw
    assert ps.arw_filtered < ps.arw_raw
    assert ps.std_raw == pytest.approx(np.std(z))


def test_bad_inputs():
    x = np.random.default_rng(0).standard_normal(100)
    with pytest.raises(ValueError, match="lam"):
        dn.rls_ar(x, 2, 1.5)
    with pytest.raises(ValueError, match="lam"):
        dn.rls_ar(x, 2, 0.0)
    with pytest.raises(ValueError, match="cannot be supported"):
        dn.rls_ar(x[:20], 8)
    with pytest.raises(ValueError, match="cannot be supported"):
        dn.fit_ar_plus_noise(x, 6)
    with pytest.raises(ValueError, match="x"):
        dn.rls_ar(np.r_[x, np.nan], 2)
    with pytest.raises(ValueError, match="fs"):
        dn.schuler_position_error(x, 0.0)
    with pytest.raises(ValueError, match="align_time"):
        dn.alignment_heading_errors(x, 10.0, 100.0, 0.5)
    with pytest.raises(ValueError, match="lat"):
        dn.alignment_heading_errors(x, 10.0, 1.0, 2.0)
    with pytest.raises(ValueError, match="q"):
        dn.ar_state_space([0.5], 0.0)


def test_ar1_noise_from_arma11_roundtrip_and_fit():
    """Exact inverse of the spectral factorisation, and on data: AR(1) + white noise fitted as ARMA(1,1)
    (n = 4e4) gives r within 15 % and q within 30 % (q rests on the low-frequency part: fewer effective
    samples)."""
    phi, q, r = 0.95, 0.01, 1.0
    # ARMA(1,1) of the truth by factorising the MA(1) part: g0 = q + r(1+phi^2), g1 = -phi r
    g0, g1 = q + r * (1 + phi**2), -phi * r
    rho = g1 / g0
    theta = (1 - math.sqrt(1 - 4 * rho**2)) / (2 * rho)  # invertible root
    sigma2 = g1 / theta
    m = dn.ar1_noise_from_arma11(phi, theta, sigma2)
    assert m.q == pytest.approx(q, rel=1e-10) and m.r == pytest.approx(r, rel=1e-10)
    rng = np.random.default_rng(30)
    s = lfilter([1.0], [1, -phi], rng.standard_normal(41000) * math.sqrt(q))[1000:]
    z = s + rng.standard_normal(40000) * math.sqrt(r)
    f = ts.fit_arma(z, 1, 1)
    est = dn.ar1_noise_from_arma11(f.ar[0], f.ma[0], f.sigma2)
    assert est.r == pytest.approx(r, rel=0.15) and est.q == pytest.approx(q, rel=0.3)
    with pytest.raises(ValueError, match="split"):
        dn.ar1_noise_from_arma11(0.9, 0.5, 1.0)


def test_dc_gain_ar1_closed_form_and_filter():
    """AR(1): DC gain K / (1 - (1 - K) phi); the steady-state filter's response to a long step matches it."""
    m = dn.ArNoiseModel(np.array([0.98]), 0.01, 1.0, 0.01 / (1 - 0.98**2))
    ss = dn.steady_state(m)
    K = ss.K[0]
    assert ss.dc_gain == pytest.approx(K / (1 - (1 - K) * 0.98), rel=1e-12)
    step = np.r_[np.zeros(2000), np.ones(2000)]
    out = dn.steady_state_denoise(step, m) - dn.steady_state_denoise(step, m)[1999]
    assert out[-1] == pytest.approx(ss.dc_gain, rel=1e-6)


def test_arma11_from_ar1_noise_matches_the_autocovariance_of_the_sum():
    """Reference: the ARMA(1,1) autocovariance (fogbook.timeseries.arma_acf, itself tested against
    statsmodels) of the returned (theta, sigma2) must equal that of AR(1) + white noise,
    gamma_k = q phi^k / (1 - phi^2) + r [k = 0], at lags 0..5 (1e-12: closed forms on both sides);
    and the round trip through ar1_noise_from_arma11 returns (q, r)."""
    phi, q, r = 0.951, 0.0384, 0.09
    theta, sigma2 = dn.arma11_from_ar1_noise(phi, q, r)
    assert -1 < theta < 0
    k = np.arange(6)
    target = q * phi**k / (1 - phi**2) + r * (k == 0)
    got = ts.arma_acf([phi], [theta], sigma2, 5)
    np.testing.assert_allclose(got, target, rtol=1e-12)
    back = dn.ar1_noise_from_arma11(phi, theta, sigma2)
    assert back.q == pytest.approx(q, rel=1e-10) and back.r == pytest.approx(r, rel=1e-10)
    assert dn.arma11_from_ar1_noise(0.5, 1.0, 0.0) == (0.0, 1.0)
    with pytest.raises(ValueError, match="r must"):
        dn.arma11_from_ar1_noise(0.5, 1.0, -1.0)
    with pytest.raises(ValueError, match="phi"):
        dn.arma11_from_ar1_noise(1.0, 1.0, 1.0)


def test_filters_are_causal_with_a_given_mean():
    """With mean=0.0 the output at t depends only on samples up to t (a change of the future leaves
    the past output unchanged, exactly); with mean=None (whole-record mean) it does not."""
    m = dn.ArNoiseModel(np.array([0.9]), 0.02, 1.0, 0.02 / (1 - 0.81))
    rng = np.random.default_rng(3)
    z = rng.standard_normal(500)
    z2 = z.copy()
    z2[400:] += 5.0
    for f in (lambda x, **kw: dn.steady_state_denoise(x, m, **kw),
              lambda x, **kw: dn.kalman_denoise(x, m, **kw).filtered):
        np.testing.assert_array_equal(f(z, mean=0.0)[:400], f(z2, mean=0.0)[:400])
        assert not np.allclose(f(z)[:400], f(z2)[:400])
    with pytest.raises(ValueError, match="mean"):
        dn.steady_state_denoise(z, m, mean=float("nan"))


@pytest.mark.parametrize("p, q, method", [(1, 1, "rpem"), (1, 1, "els"), (2, 0, "rpem"), (2, 2, "rpem")])
def test_rls_arma_final_equals_the_recursion_row_by_row(p, q, method):
    """The vectorised recursion over records gives each record's rls_arma(...).final to round-off."""
    spec = FogSpec(arw_deg_sqrt_h=0.01, markov_sigma_deg_h=0.3, markov_tc_s=60.0)
    x = np.array([simulate_gyro_error(spec, 1500, 1.0, rng=s) for s in (1, 2, 3)])
    batched = dn.rls_arma_final(x, p, q, method=method)
    rows = np.array([dn.rls_arma(r, p, q, method=method).final for r in x])
    assert batched.shape == (3, p + q)
    np.testing.assert_allclose(batched, rows, rtol=0, atol=1e-8)


def test_rls_arma_final_warm_start_and_bad_inputs():
    x = np.array([simulate_gyro_error(FogSpec(arw_deg_sqrt_h=0.01, markov_sigma_deg_h=0.3, markov_tc_s=60.0),
                                      800, 1.0, rng=s) for s in (4, 5)])
    warm = dn.rls_arma_final(x, 1, 1, theta0=[0.9, -0.5])
    np.testing.assert_allclose(warm[1], dn.rls_arma(x[1], 1, 1, theta0=[0.9, -0.5]).final, atol=1e-8)
    with pytest.raises(ValueError, match="records"):
        dn.rls_arma_final(x[0], 1, 1)
    with pytest.raises(ValueError, match="theta0"):
        dn.rls_arma_final(x, 1, 1, method="els", theta0=[0.9, -0.5])
    with pytest.raises(ValueError, match="p \\+ q"):
        dn.rls_arma_final(x, 0, 0)


def test_first_order_invertibility_check_matches_the_roots():
    """The degree-1 fast path of the MA invertibility check agrees with numpy's roots."""
    for c in (-1.5, -1.0, -0.999, -0.3, 0.0, 0.4, 0.999, 1.0, 2.0):
        poly = np.array([1.0, c])
        slow = bool(np.all(np.abs(np.roots(poly[::-1])) > 1.0))
        assert dn._roots_outside(poly) == slow
