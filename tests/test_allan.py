"""Tests of fogbook.allan (Book §1.2): estimator vs allantools, confidence, closed forms vs eq. 1-2,
and the eq. 1-1 reference; the noise fit is tested in test_allan_fit.py, figures in test_viz_allan.py.

Noise is generated directly with numpy (independent of fogbook.sim) by tests/allan_noise.py:
ARW = white rate of variance N^2 fs; quantisation = white *angle* noise of std Q
(its Allan variance is exactly 3 Q^2/tau^2 for tau = m/fs); bias instability by
spectral synthesis of the PSD of eq. 1-5; RRW = integrated white noise; ramp = R t.
"""
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import sici

from allan_noise import flicker, gyro_noise
from fogbook import allan as al

FS = 100.0


# ----------------------------------------------------------------------------- estimator vs allantools
TAU_OPTIONS = ["octave", "decade", "all", 25, np.array([0.01, 0.5, 3.3, 3.31, 200.0, 0.5])]


@pytest.mark.parametrize("overlapping", [True, False])
@pytest.mark.parametrize("taus", TAU_OPTIONS, ids=["octave", "decade", "all", "count", "array"])
def test_matches_allantools_rate_input(overlapping, taus):
    """Same m values as allantools (we pass our taus), relative agreement 1e-12.

    The data has a large mean and a random-walk part, the hardest case for the
    cumulative-sum route; the octave path sums clusters instead, which is more
    accurate, so its difference to allantools is allantools' own rounding (~1e-14).
    """
    at = pytest.importorskip("allantools")
    rng = np.random.default_rng(1)
    n = 4000 if isinstance(taus, str) and taus == "all" else 100000
    y = 7e-5 + 1e-3 * rng.standard_normal(n) + 1e-6 * np.cumsum(rng.standard_normal(n))
    r = al.allan_deviation(y, FS, taus=taus, overlapping=overlapping)
    fn = at.oadev if overlapping else at.adev
    t2, d2, _, n2 = fn(y, rate=FS, data_type="freq", taus=r.taus)
    np.testing.assert_allclose(t2, r.taus, rtol=1e-15)
    np.testing.assert_allclose(r.adev, d2, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(n2, r.n_terms)


@pytest.mark.parametrize("overlapping", [True, False])
@pytest.mark.parametrize("taus", TAU_OPTIONS, ids=["octave", "decade", "all", "count", "array"])
def test_matches_allantools_angle_input(overlapping, taus):
    """Angle (integrated) input against allantools' phase route, every tau option, 1e-12."""
    at = pytest.importorskip("allantools")
    rng = np.random.default_rng(2)
    n = 4001 if isinstance(taus, str) and taus == "all" else 100001
    angle = np.cumsum(rng.standard_normal(n)) * 1e-4
    r = al.allan_deviation(angle, FS, taus=taus, overlapping=overlapping, input="angle")
    fn = at.oadev if overlapping else at.adev
    t2, d2, _, n2 = fn(angle, rate=FS, data_type="phase", taus=r.taus)
    np.testing.assert_allclose(t2, r.taus, rtol=1e-15)
    np.testing.assert_allclose(r.adev, d2, rtol=1e-12)
    np.testing.assert_array_equal(n2, r.n_terms)


def test_increment_input_equals_rate_input():
    rng = np.random.default_rng(3)
    rate = rng.standard_normal(10000)
    a = al.allan_deviation(rate, FS)
    b = al.allan_deviation(rate / FS, FS, input="increment")
    np.testing.assert_allclose(a.adev, b.adev, rtol=1e-12)


@pytest.mark.parametrize("kind", ["white", "random_walk", "quantisation", "ramp"])
def test_octave_path_equals_cumsum_path(kind):
    """The cluster-doubling route (octave taus) and the cumulative-sum route (any other tau list)
    agree to 1e-12 on records that stress each: cancellation in the octave identities (random walk,
    quantisation) and growth of the cumulative sum (ramp)."""
    rng = np.random.default_rng(4)
    n = 60000
    rate = {"white": 3.0 + rng.standard_normal(n),
            "random_walk": np.cumsum(rng.standard_normal(n)),
            "quantisation": np.diff(rng.standard_normal(n + 1)),
            "ramp": 1e-3 * np.arange(n) + 1e-6 * rng.standard_normal(n)}[kind]
    a = al.allan_deviation(rate, FS, taus="octave")
    b = al.allan_deviation(rate, FS, taus=np.r_[a.taus, 3 / FS])  # not all powers of 2: cumsum route
    keep = np.isin(b.m, a.m)
    np.testing.assert_allclose(a.adev, b.adev[keep], rtol=1e-12 if kind != "ramp" else 1e-11)


def test_ramp_exact():
    """A rate ramp R t has Allan variance exactly R^2 tau^2 / 2 (eq. 1-10), both estimators."""
    R = 2e-3
    t = (np.arange(5000) + 0.5) / FS
    for ov in (True, False):
        r = al.allan_deviation(R * t, FS, taus="decade", overlapping=ov)
        np.testing.assert_allclose(r.avar, al.avar_ramp(r.taus, R), rtol=1e-9)


def test_quantisation_exact_in_expectation():
    """White angle noise of std Q: avar = 3 Q^2 / tau^2 (eq. 1-12); 4e5 samples -> ~1% at tau0."""
    rng = np.random.default_rng(5)
    Q = 1e-5
    angle = Q * rng.standard_normal(400001)
    r = al.allan_deviation(angle, FS, taus=np.array([0.01, 0.04, 0.16]), input="angle")
    np.testing.assert_allclose(r.avar, al.avar_quantization(r.taus, Q), rtol=0.03)


# ----------------------------------------------------------------------------- confidence
def test_edf_matches_allantools_simple():
    """Same NIST Table 5 formulas as allantools.ci.edf_simple, except flicker rate at m = 1, where
    allantools drops the square of (N - 2) (its value, 0.87, is below 1 for any N)."""
    ci = pytest.importorskip("allantools.ci")
    for alpha in (2, 0, -1, -2):
        for m in (1, 2, 7, 100, 1000):
            ours = al.edf_overlapping(10001, m, alpha)
            ref = ci.edf_simple(10001, m, alpha)
            if alpha == -1 and m == 1:
                assert ref < 1 and ours == pytest.approx(2 * 9999**2 / (2.3 * 10001 - 4.9), rel=1e-12)
            else:
                assert ours == pytest.approx(ref, rel=1e-12)


def test_edf_close_to_greenhall():
    """The simple formulas approximate Greenhall's exact overlapping-ADEV edf (allantools.ci.edf_greenhall):
    within 16 % for every tabulated case on 4097 points, 3 % for flicker rate at m = 1 (the case
    allantools' simple formula gets wrong), 32 % for random-walk rate at m = 1."""
    ci = pytest.importorskip("allantools.ci")
    n_phase = 4097
    for alpha in (2, 0, -1, -2):
        for m in (1, 2, 8, 64, 512):
            ref = ci.edf_greenhall(alpha=alpha, d=2, m=m, N=n_phase, overlapping=True, modified=False)
            tol = 0.32 if (alpha, m) == (-2, 1) else 0.03 if (alpha, m) == (-1, 1) else 0.16
            assert al.edf_overlapping(n_phase, m, alpha) == pytest.approx(ref, rel=tol), (alpha, m)


def test_chi2_bounds_match_scipy_stats():
    stats = pytest.importorskip("scipy.stats")
    rng = np.random.default_rng(6)
    r = al.allan_deviation(rng.standard_normal(20000), FS, noise="arw", confidence=0.9)
    lo = np.sqrt(r.avar * r.edf / stats.chi2.ppf(0.95, r.edf))
    hi = np.sqrt(r.avar * r.edf / stats.chi2.ppf(0.05, r.edf))
    np.testing.assert_allclose(r.ci_low, lo, rtol=1e-10)
    np.testing.assert_allclose(r.ci_high, hi, rtol=1e-10)
    assert np.all(r.alpha == 0)


def test_book_delta_formula():
    assert al.book_relative_error(1000, 10) == pytest.approx(1 / math.sqrt(2 * 99))
    r = al.allan_deviation(np.random.default_rng(0).standard_normal(1024), FS)
    np.testing.assert_allclose(r.book_delta, 1 / np.sqrt(2 * (1024 / r.m - 1)))
    lo, hi = r.book_bounds()
    np.testing.assert_allclose(hi - r.adev, r.adev * r.book_delta)


def test_ci_coverage_white_noise():
    """The 68.3% chi-square interval covers the true ARW curve about 68% of the time (200 records)."""
    rng = np.random.default_rng(7)
    N = 1e-3
    hits, total = 0, 0
    for _ in range(200):
        r = al.allan_deviation(N * math.sqrt(FS) * rng.standard_normal(2000), FS, noise="arw")
        true = np.sqrt(al.avar_arw(r.taus, N))
        hits += np.count_nonzero((r.ci_low <= true) & (true <= r.ci_high))
        total += r.taus.size
    # binomial std for ~2000 correlated trials is ~1-2%; allow 0.60-0.78
    assert 0.60 < hits / total < 0.78


def test_noise_alpha_from_slope():
    taus = np.logspace(-1, 3, 30)
    assert np.all(al.noise_alpha_from_slope(taus, 1 / taus**2) == 2)
    assert np.all(al.noise_alpha_from_slope(taus, 1 / taus) == 0)
    assert np.all(al.noise_alpha_from_slope(taus, np.ones(30)) == -1)
    assert np.all(al.noise_alpha_from_slope(taus, taus) == -2)


def test_noise_alpha_lag1_identifies_power_laws():
    """Lag-1 autocorrelation noise identification (NIST SP 1065 5.6) of the four rate power laws on 2^16
    samples: white angle (r1 = -1/2) -> 2, white rate -> 0, flicker rate -> -1, random-walk rate -> -2."""
    rng = np.random.default_rng(30)
    n, ms = 2**16, [1, 4, 16, 64, 256]
    assert list(al.noise_alpha_lag1(np.diff(rng.standard_normal(n + 1)), ms)) == [2] * 5
    assert list(al.noise_alpha_lag1(rng.standard_normal(n), ms)) == [0] * 5
    # flicker sits between the two: averages of continuous 1/f noise give delta ~ -0.28 after one
    # difference (alpha estimate ~ -1.45), so either neighbour may come out; both have similar edf
    assert set(al.noise_alpha_lag1(flicker(1.0, FS / 2, n, FS, rng), ms)) <= {-1, -2}
    assert al.noise_alpha_lag1(flicker(1.0, FS / 2, n, FS, rng), [1])[0] == -1
    assert list(al.noise_alpha_lag1(np.cumsum(rng.standard_normal(n)), ms)) == [-2] * 5
    # fewer than 30 clusters: the exponent of the longest identifiable tau is carried over
    assert list(al.noise_alpha_lag1(np.cumsum(rng.standard_normal(3000)), [1, 100, 1000])) == [-2, -2, -2]


@pytest.mark.parametrize("seed", [9, 21])
def test_auto_ci_not_collapsed_at_long_tau(seed):
    """Regression: bias instability (f0 = 0.05 Hz) plus weak ARW, 2^16 samples. The local slope of the
    scattered last points reads as white angle noise (alpha 2), whose edf ~ N/2 gave a 68% interval of
    +/-0.1% from 4 clusters. The lag-1 identification keeps a flicker/random-walk exponent there, and the
    interval from 4-8 clusters is tens of percent wide (chi-square with edf 2-6)."""
    x = gyro_noise(np.random.default_rng(seed), 2**16, FS, N=1e-6, B=1e-5, f0=0.05)
    r = al.allan_deviation(x, FS)
    assert 2 in al.noise_alpha_from_slope(r.taus, r.avar)[-2:]  # the slope rule would be fooled here
    assert np.all(r.alpha[-4:] < 2)
    assert np.all(r.ci_high[-2:] / r.adev[-2:] - 1 > 0.3)
    assert np.all(r.edf[-2:] < 10)


def test_auto_ci_coverage_flicker_rate():
    """Flicker rate noise (eq. 1-5 synthesis), 200 records of 4096 samples, noise="auto": the 68.3%
    interval covers the Monte Carlo mean of adev (the truth up to 1/sqrt(200) of the scatter) about 68%
    of the time at every tau, the longest taus (4-8 clusters) included; binomial std 3.3% per tau."""
    rng = np.random.default_rng(31)
    runs = [al.allan_deviation(flicker(1e-5, FS / 2, 4096, FS, rng), FS) for _ in range(200)]
    adev = np.array([r.adev for r in runs])
    lo, hi = np.array([r.ci_low for r in runs]), np.array([r.ci_high for r in runs])
    truth = adev.mean(axis=0)
    cover = np.mean((lo <= truth) & (truth <= hi), axis=0)
    assert np.all((cover > 0.55) & (cover < 0.82)), cover


# ----------------------------------------------------------------------------- closed forms vs eq. 1-2
def eq_1_2(S, tau, f_max=np.inf, f_min=0.0):
    """4 int S(f) sin^4(pi f tau)/(pi f tau)^2 df by quad in u = pi f tau, split at multiples of pi."""
    u_hi = np.pi * f_max * tau if np.isfinite(f_max) else 400 * np.pi
    edges = np.concatenate([[np.pi * f_min * tau], np.arange(math.floor(np.pi * f_min * tau / np.pi) + 1,
                                                            math.ceil(u_hi / np.pi)) * np.pi, [u_hi]])
    g = lambda u: S(u / (np.pi * tau)) * np.sin(u) ** 4 / u**2 if u > 0 else 0.0
    total = sum(quad(g, a, b, epsabs=0, epsrel=1e-12, limit=200)[0] for a, b in zip(edges[:-1], edges[1:]))
    return 4 / (np.pi * tau) * total


TAUS = [0.05, 0.7, 3.0, 40.0]


@pytest.mark.parametrize("tau", TAUS)
def test_arw_closed_form_vs_integral(tau):
    N = 2e-4
    # tail beyond u = 400 pi: int sin^4/u^2 ~ 3/8 / u -> relative 3e-4/(pi/4)... keep 1e-3
    assert al.avar_arw(tau, N) == pytest.approx(eq_1_2(lambda f: N**2, tau), rel=1e-3, abs=0)


@pytest.mark.parametrize("tau", TAUS)
def test_rrw_closed_form_vs_integral(tau):
    K = 3e-6
    S = lambda f: (K / (2 * np.pi)) ** 2 / f**2
    assert al.avar_rrw(tau, K) == pytest.approx(eq_1_2(S, tau), rel=1e-8, abs=0)


@pytest.mark.parametrize("tau", TAUS)
@pytest.mark.parametrize("f0", [0.1, 1.0, 30.0])
def test_bias_instability_exact_vs_integral(tau, f0):
    B = 1e-5
    S = lambda f: B**2 / (2 * np.pi * f)
    assert al.avar_bias_instability(tau, B, f0) == pytest.approx(eq_1_2(S, tau, f_max=f0), rel=1e-9, abs=0)


def test_bias_instability_book_print_differs():
    """The literal print of eq. 1-6 (4x cos x outside the factor) does not match eq. 1-2."""
    B, f0, tau = 1e-5, 1.0, 3.0
    x = np.pi * f0 * tau
    s, c = np.sin(x), np.cos(x)
    printed = 2 * B**2 / np.pi * abs(math.log(2) - s**3 / (2 * x**2) * s + 4 * x * c + sici(2 * x)[1] - sici(4 * x)[1])
    exact = eq_1_2(lambda f: B**2 / (2 * np.pi * f), tau, f_max=f0)
    assert abs(printed / exact - 1) > 1.0
    assert al.avar_bias_instability(tau, B, f0) == pytest.approx(exact, rel=1e-9, abs=0)


def test_bias_instability_flat_value():
    B = 1e-5
    assert al.avar_bias_instability(1e5, B, 10.0) == pytest.approx(al.avar_bias_instability_flat(B), rel=1e-6, abs=0)
    assert math.sqrt(al.avar_bias_instability_flat(B)) / B == pytest.approx(0.6643, abs=1e-4)


@pytest.mark.parametrize("tau", [0.02, 0.2, 1.0, 3.0])
def test_quantization_closed_form_vs_integral(tau):
    """Low-frequency branch of eq. 1-11, (2 pi f)^2 tau0 Q^2 up to 1/(2 tau0), gives 3Q^2/tau^2 for tau = m tau0."""
    Q, tau0 = 1e-6, 0.01
    S = lambda f: (2 * np.pi * f) ** 2 * tau0 * Q**2
    assert al.avar_quantization(tau, Q) == pytest.approx(eq_1_2(S, tau, f_max=0.5 / tau0), rel=1e-8, abs=0)


@pytest.mark.parametrize("tau", [0.01, 0.5, 5.0, 50.0, 2000.0])
def test_markov_closed_form_vs_integral(tau):
    sigma, tc = 1e-5, 7.0
    qc = sigma * math.sqrt(2 / tc)
    S = lambda f: (qc * tc) ** 2 / (1 + (2 * np.pi * f * tc) ** 2)
    ref = eq_1_2(S, tau)
    assert al.avar_markov(tau, sigma, tc) == pytest.approx(ref, rel=2e-3, abs=0)  # truncation of the white-like tail
    # limits eq. 1-15 / 1-16
    assert al.avar_markov(1e-4, sigma, tc) == pytest.approx(qc**2 * 1e-4 / 3, rel=1e-4, abs=0)
    assert al.avar_markov(1e6, sigma, tc) == pytest.approx((qc * tc) ** 2 / 1e6, rel=1e-4, abs=0)


def test_markov_series_branch_continuous():
    x = np.array([0.5 - 1e-12, 0.5])
    v = al.avar_markov(x * 3.0, 1.0, 3.0)
    assert v[0] == pytest.approx(v[1], rel=1e-9, abs=0)


def test_sinusoid_closed_form_vs_estimator():
    """Exact angle samples of A sin(2 pi f t), averaged over random phases, give A^2 sin^4(pi f tau)/(pi f tau)^2."""
    rng = np.random.default_rng(8)
    A, f = 1e-3, 0.37
    t = np.arange(200001) / FS
    vals = []
    for ph in rng.uniform(0, 2 * np.pi, 8):
        ang = -A / (2 * np.pi * f) * np.cos(2 * np.pi * f * t + ph)
        vals.append(al.allan_deviation(ang, FS, taus=np.array([0.3, 1.0, 2.0, 4.0]), input="angle").avar)
    ref = al.avar_sinusoid(np.array([0.3, 1.0, 2.0, 4.0]), A, f)
    # 740 periods in the record: residual phase dependence ~1/740
    np.testing.assert_allclose(np.mean(vals, axis=0), ref, rtol=5e-3)


def test_avar_from_psd_matches_closed_form():
    B = 1e-5
    v = al.avar_from_psd(np.array([0.5, 5.0]), lambda f: B**2 / (2 * np.pi * f), f_max=2.0)
    np.testing.assert_allclose(v, al.avar_bias_instability(np.array([0.5, 5.0]), B, 2.0), rtol=1e-9)


# ----------------------------------------------------------------------------- errors
def test_bad_inputs():
    good = np.random.default_rng(0).standard_normal(100)
    with pytest.raises(ValueError, match="rate"):
        al.allan_deviation(np.r_[good, np.nan], FS)
    with pytest.raises(ValueError, match="rate"):
        al.allan_deviation(np.r_[good, np.inf], FS)
    with pytest.raises(ValueError, match="fs"):
        al.allan_deviation(good, 0.0)
    with pytest.raises(ValueError, match="fs"):
        al.allan_deviation(good, -1.0)
    with pytest.raises(ValueError, match="rate"):
        al.allan_deviation(good.reshape(5, 5, 4), FS)
    with pytest.raises(ValueError, match="rate"):
        al.allan_deviation(good[:2], FS)
    with pytest.raises(ValueError, match="too short"):
        al.allan_deviation(good, FS, taus=np.array([0.1, 10.0]))
    with pytest.raises(ValueError, match="taus"):
        al.allan_deviation(good, FS, taus=np.array([0.001]))
    with pytest.raises(ValueError, match="taus"):
        al.allan_deviation(good, FS, taus="weekly")
    with pytest.raises(ValueError, match="input"):
        al.allan_deviation(good, FS, input="phase")
    with pytest.raises(ValueError, match="noise"):
        al.allan_deviation(good, FS, noise="pink")
    with pytest.raises(TypeError, match="rate"):
        al.allan_deviation("abc", FS)
    with pytest.raises(ValueError, match="confidence"):
        al.allan_deviation(good, FS, confidence=1.5)


def test_bad_closed_form_and_fit_inputs():
    with pytest.raises(ValueError, match="tau"):
        al.avar_arw(0.0, 1.0)
    with pytest.raises(ValueError, match="N"):
        al.avar_arw(1.0, -1.0)
    with pytest.raises(ValueError, match="f0"):
        al.avar_bias_instability(1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="tc"):
        al.avar_markov(1.0, 1.0, -2.0)
    r = al.allan_deviation(np.random.default_rng(0).standard_normal(64), FS, unit="rad/s")
    with pytest.raises(ValueError, match="terms"):
        al.fit_noise_terms(r, ("X",))
    with pytest.raises(ValueError, match="support"):
        al.fit_noise_terms(r, ("Q", "N", "B", "K", "R"), tau_range=(0.01, 0.03))
    with pytest.raises(TypeError, match="result"):
        al.fit_noise_terms(np.ones(3))
    with pytest.raises(ValueError, match="rate_unit"):
        al.fit_noise_terms(r, ("N",), rate_unit="furlong")


@pytest.mark.parametrize("noise,alpha", [("white_angle", 2), ("arw", 0), ("bias_instability", -1), ("rrw", -2)])
def test_edf_nonoverlapping_vs_monte_carlo(noise, alpha):
    """edf = 2 E[S]^2/Var[S] of the non-overlapping sum, checked on 4000 records of 9 clusters (M = 8).

    The Monte Carlo estimate of 2 mean^2/var from 4000 samples has ~3-4 % sampling error; tolerance 10 %.
    Flicker rate noise comes from the eq. 1-5 spectral synthesis at 1024 samples per cluster."""
    rng = np.random.default_rng(20)
    m, K, n_rec = (1, 9, 4000) if alpha != -1 else (1024, 9, 1500)
    n = m * K
    sums = []
    for _ in range(n_rec):
        if alpha == 2:
            x = np.diff(rng.standard_normal(n + 1))
        elif alpha == 0:
            x = rng.standard_normal(n)
        elif alpha == -1:
            x = flicker(1.0, FS / 2, n, FS, rng)
        else:
            x = np.cumsum(rng.standard_normal(n))
        means = x.reshape(K, m).mean(axis=1)
        sums.append(np.sum(np.diff(means) ** 2))
    sums = np.array(sums)
    mc_edf = 2 * sums.mean() ** 2 / sums.var()
    tol = 0.10 if alpha != -1 else 0.15  # flicker: fewer records and a finite band
    assert al.edf_nonoverlapping(K - 1, alpha, m)[0] == pytest.approx(mc_edf, rel=tol)


def test_edf_nonoverlapping_white_closed_form():
    M = np.array([1, 5, 40])
    np.testing.assert_allclose(al.edf_nonoverlapping(M, 0), 2 * M**2 / (3 * M - 1))
    np.testing.assert_allclose(al.edf_nonoverlapping(M[1:], 2), 36 * M[1:] ** 2 / (70 * M[1:] - 36))


def test_edf_nonoverlapping_rrw_large_m():
    """Random walk with m = 64 samples per cluster: rho -> 1/4; Monte Carlo on 3000 records, 10 %."""
    rng = np.random.default_rng(21)
    m, K = 64, 9
    sums = []
    for _ in range(3000):
        means = np.cumsum(rng.standard_normal(m * K)).reshape(K, m).mean(axis=1)
        sums.append(np.sum(np.diff(means) ** 2))
    sums = np.array(sums)
    assert al.edf_nonoverlapping(K - 1, -2, m)[0] == pytest.approx(2 * sums.mean() ** 2 / sums.var(), rel=0.10)


