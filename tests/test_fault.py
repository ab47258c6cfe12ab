"""Tests of fogbook.fault (Book ch. 6): outlier criteria, adaptive fusion, grey models, GNSS check,
hybrid statistic and detection rates.

References: a published GM(1,1) worked example re-derived in exact rational arithmetic; the
closed-form Grubbs/Chauvenet bounds; the minimum-variance weights of independent estimates; exact
exponential sequences (DGM(1,1) is unbiased on them); hand-counted detection rates.
"""
import math
from fractions import Fraction

import numpy as np
import pytest

from fogbook.fault import (
    adaptive_fusion,
    record_variances,
    detection_statistics,
    dgm11,
    gm11,
    gm11_residual_corrected,
    grey_forecast_variance_factor,
    grey_gnss_check,
    hybrid_statistic,
    optimal_background,
    reject_outliers,
    roc_curve,
    rolling_forecast,
    rolling_forecast_reference,
)

#: Liu Sifeng's textbook example (刘思峰 等《灰色系统理论及其应用》, Science Press; also in Liu & Lin,
#: "Grey Systems: Theory and Applications", Springer 2010, GM(1,1) chapter), printed there with
#: a = -0.0372, b = 3.0653 (four decimals).
LIU_X0 = [2.874, 3.278, 3.337, 3.390, 3.679]


def _exact_ab(x0):
    """a, b of GM(1,1) from the 2x2 normal equations in exact rational arithmetic (the data as decimals)."""
    x = [Fraction(str(v)) for v in x0]
    x1 = [sum(x[:k + 1]) for k in range(len(x))]
    z = [(x1[k] + x1[k - 1]) / 2 for k in range(1, len(x))]
    y = x[1:]
    m = len(z)
    sz, szz, sy, szy = sum(z), sum(v * v for v in z), sum(y), sum(a * b for a, b in zip(z, y))
    det = m * szz - sz * sz
    return float(-(m * szy - sz * sy) / det), float((szz * sy - sz * szy) / det)


def test_gm11_reproduces_published_example():
    """Liu's example: a and b equal the exact-arithmetic least squares to 1e-12 and round to the
    printed -0.0372 and 3.0653 within 1e-4 (exact: -0.037204, 3.065363, so the printed b is truncated
    rather than rounded, or computed from rounded intermediate sums). Fitted values and
    forecasts equal the whitened response (b - a x0(1)) (e^a - 1)/a e^{-a (k-1)} evaluated with the
    exact a, b (1e-12); all to far better than the 1e-6 of the issue."""
    a_ex, b_ex = _exact_ab(LIU_X0)
    m = gm11(LIU_X0)
    assert m.a == pytest.approx(a_ex, abs=1e-12)
    assert m.b == pytest.approx(b_ex, abs=1e-12)
    assert abs(m.a - (-0.0372)) <= 1e-4 and abs(m.b - 3.0653) <= 1e-4
    k = np.arange(2, 9)
    ref = (b_ex - a_ex * LIU_X0[0]) * (math.exp(a_ex) - 1) / a_ex * np.exp(-a_ex * (k - 1))
    np.testing.assert_allclose(m.fitted[1:], ref[:4], rtol=0, atol=1e-12)
    assert m.fitted[0] == LIU_X0[0]
    np.testing.assert_allclose(m.predict(3), ref[4:], rtol=0, atol=1e-12)
    acc = m.accuracy()
    # residuals by hand from the same closed form; C and P from their definitions
    e = np.asarray(LIU_X0) - np.concatenate([[LIU_X0[0]], ref[:4]])
    np.testing.assert_allclose(acc.residual, e, atol=1e-12)
    assert acc.C == pytest.approx(np.std(e[1:]) / np.std(LIU_X0), rel=1e-12)
    assert acc.grade.startswith("I ")          # C = 0.24 <= 0.35, P = 1


def test_gm11_exact_on_exponential_limit_and_linear_limit():
    """a -> 0: data b, b, b … give a = 0 (to round-off) and the forecast b (expm1(a)/a handles a = 0)."""
    m = gm11([5.0, 5.0, 5.0, 5.0, 5.0])
    assert abs(m.a) < 1e-12
    np.testing.assert_allclose(m.predict(3), 5.0, rtol=1e-12)


def test_dgm11_unbiased_on_exponential_and_gm11_biased():
    """x0(k) = 3 * 1.1^k: DGM(1,1) reproduces it (beta1 = 1.1, 1e-12 relative) and forecasts it exactly;
    GM(1,1) has a known bias (mean relative error ~0.1 %, measured 1.0e-3 > 5e-4)."""
    k = np.arange(1, 9)
    x = 3.0 * 1.1**k
    d = dgm11(x)
    assert d.beta1 == pytest.approx(1.1, rel=1e-12)
    np.testing.assert_allclose(d.fitted, x, rtol=1e-12)
    np.testing.assert_allclose(d.predict(2), 3.0 * 1.1 ** np.array([9, 10]), rtol=1e-12)
    assert gm11(x).accuracy().mean_relative_error > 5e-4


def test_improvements_each_measured_on_liu_example():
    """Optimised background weight: never worse than lam = 1/2 (it contains it; 1e-9); the residual
    correction lowers the fitting error on a longer series (measured 1.71 % -> 0.99 %)."""
    base = gm11(LIU_X0).accuracy().mean_relative_error
    opt = optimal_background(LIU_X0).accuracy().mean_relative_error
    assert opt <= base + 1e-9
    x = LIU_X0 + [3.9, 4.2]
    assert gm11_residual_corrected(x).accuracy().mean_relative_error < gm11(x).accuracy().mean_relative_error
    last = gm11(LIU_X0, initial="last")
    # the new-information initial condition passes through the newest accumulated point exactly
    assert np.sum(last.fitted) == pytest.approx(np.sum(LIU_X0), rel=1e-12)


def test_rolling_forecast_equals_reference_loop():
    """Vectorised metabolic forecasts equal one gm11 per window (1e-10 relative), batch axis too."""
    rng = np.random.default_rng(0)
    y = 3 + np.arange(40) * 0.1 + np.abs(rng.normal(size=40))
    ref = rolling_forecast_reference(y, window=6)
    np.testing.assert_allclose(rolling_forecast(y, window=6), ref, rtol=1e-10, equal_nan=True)
    both = rolling_forecast(np.stack([y, 2 * y]), window=6)
    np.testing.assert_allclose(both[1], rolling_forecast_reference(2 * y, 6), rtol=1e-10, equal_nan=True)


def test_pauta_grubbs_chauvenet_on_planted_outliers():
    """200 N(0,1) points with 4 planted 8-sigma outliers: every criterion rejects all 4 (8 sigma
    exceeds each bound); each rejects at most 2 % of the clean points (the repeated 3-sigma test
    alone expects ~0.3 % per pass on normal data; measured 1.0 %). On 8 points Pauta can never reject (max |r|/s <= (n-1)/sqrt n = 2.47),
    while Grubbs rejects one gross outlier."""
    rng = np.random.default_rng(4)
    x = rng.normal(size=200)
    idx = [20, 77, 140, 199]
    x[idx] += np.array([8, -8, 8, -8.0])
    clean = np.setdiff1d(np.arange(200), idx)
    for method, frac in (("pauta", 0.02), ("grubbs", 0.02), ("chauvenet", 0.02)):
        r = reject_outliers(x, method)
        assert not r.kept[idx].any(), method
        assert np.mean(~r.kept[clean]) <= frac, method
        assert np.isnan(r.cleaned[idx]).all()
    short = np.array([0.1, -0.2, 0.05, 0.15, -0.1, 0.0, 0.12, 5.0])
    assert reject_outliers(short, "pauta").n_rejected == 0
    assert not reject_outliers(short, "grubbs").kept[-1]


def test_grubbs_critical_value_matches_table():
    """Grubbs' two-sided 5 % critical value for n = 10 is 2.290 (published tables; 1e-3)."""
    from fogbook.fault import _grubbs_critical
    assert _grubbs_critical(10, 0.05) == pytest.approx(2.290, abs=1e-3)


def test_reject_outliers_with_trend():
    """On a drifting record (slope 10 sigma over the record) the constant-level criterion misses a
    planted 6-sigma outlier (the trend inflates s); trend_degree = 1 finds it."""
    rng = np.random.default_rng(1)
    n = 300
    x = np.linspace(0, 10, n) + rng.normal(size=n)
    x[150] += 6.0
    assert reject_outliers(x, "pauta").kept[150]
    assert not reject_outliers(x, "pauta", trend_degree=1).kept[150]


def test_adaptive_fusion_minimum_variance():
    """Three records of one constant with sigma 1, 2, 4: weights (1/s^2)/sum = 16/21, 4/21, 1/21
    within the estimation error of the variances (5 %, 20 000 points); the fused variance is below the
    best record's and below the plain mean's (sum s^2/9 = 7/3) and equals 1/sum(1/s^2) = 16/21
    within 5 %."""
    rng = np.random.default_rng(2)
    s = np.array([1.0, 2.0, 4.0])
    X = 5.0 + s[:, None] * rng.normal(size=(3, 20000))
    res = adaptive_fusion(X)
    np.testing.assert_allclose(res.weights, np.array([16, 4, 1]) / 21, rtol=0.05)
    assert np.var(res.fused) == pytest.approx(16 / 21, rel=0.05)
    assert np.var(res.fused) < np.var(X.mean(axis=0))
    # NaN points (rejected outliers) renormalise the weights at that point
    X[0, 10] = np.nan
    out = adaptive_fusion(X).fused[10]
    w = 1 / res.variances[1:]
    assert out == pytest.approx(np.sum(X[1:, 10] * w) / w.sum(), rel=0.05)


def test_cross_covariance_variances_remove_a_common_fluctuation():
    """Records x_i = X + v_i of one quantity whose X has a fast common part (white, sigma 0.5, plus a
    sinusoid of amplitude 1) and noise sigma 0.1, 0.2, 0.4; reference: the true sigma_i^2. The cross-covariance
    estimators R_ii - mean R_ij (on the records, and on their differences) recover them within 25 % (five times
    their standard error: the cross terms sigma_X sigma_i / sqrt(n) = 4.4 % of 0.01 at n = 40 000 for the best
    record); the own-record estimators count the common part into every variance (diff: +0.25 and more, 25x the
    best record's), so the fused weights come out near equal."""
    rng = np.random.default_rng(4)
    n = 40000
    X = 0.5 * rng.normal(size=n) + np.sin(np.arange(n) / 50.0)
    s = np.array([0.1, 0.2, 0.4])
    R = X + s[:, None] * rng.normal(size=(3, n))
    for kind in ("cross", "cross-diff"):
        np.testing.assert_allclose(record_variances(R, kind), s**2, rtol=0.25)
    assert np.all(record_variances(R, "diff") > s**2 + 0.2)
    w = adaptive_fusion(R, "cross-diff").weights
    np.testing.assert_allclose(w, np.array([16, 4, 1]) / 21, rtol=0.25)
    # NaN points are skipped pair by pair
    R[1, 100:110] = np.nan
    assert np.all(np.isfinite(record_variances(R, "cross")))


def test_cross_covariance_estimate_can_be_negative_and_is_refused():
    """A strong common trend with few points: the sample cross terms swamp the smallest variance (a negative
    estimate); adaptive_fusion refuses it, naming the estimator, instead of giving a negative weight."""
    t = np.arange(12.0)
    R = np.array([t + 0.01 * np.array([1, -1] * 6), t + np.array([3.0, -3.0, 0, 0] * 3), t - np.array([2.0, 0, -2.0] * 4)])
    v = record_variances(R, "cross")
    assert v[0] <= 0
    with pytest.raises(ValueError, match="'cross' estimate of record 0"):
        adaptive_fusion(R, "cross")
    with pytest.raises(ValueError, match="variance"):
        record_variances(R, "median")


def test_grey_gnss_check_statistic_is_chi_square_and_bridges():
    """Straight line at 10 m/s with white noise (1.5, 1.5, 3 m): the grey residual statistic
    averages 3 (chi-square(3)) within 5 % over 40 runs x 190 fixes (standard error of the mean
    ~0.5 %; the variance factor 1 + 1/m + 3 w^2/(m(m^2-1)), m = w - 1, is the first-order one); a 30 m step is rejected
    and bridged (the bridged fix within 10 m of the true line); an outage (NaN) is bridged."""
    rng = np.random.default_rng(7)
    n = 200
    t = np.arange(n)
    truth = np.stack([0 * t, 10.0 * t, 0 * t], axis=1)
    sigma = np.array([1.5, 1.5, 3.0])
    z = truth + sigma * rng.normal(size=(40, n, 3))
    chk = grey_gnss_check(z, sigma, window=6)
    assert np.nanmean(chk.stat[:, 10:]) == pytest.approx(3.0, rel=0.05)
    z1 = z[0].copy()
    z1[100, 0] += 30.0
    z1[150] = np.nan
    chk1 = grey_gnss_check(z1, sigma, window=6, threshold=16.27)
    assert chk1.alarm[100] and not chk1.alarm[150]
    assert np.linalg.norm(chk1.bridged[100] - truth[100]) < 10.0
    assert np.isfinite(chk1.bridged[150]).all()
    assert grey_forecast_variance_factor(6) == pytest.approx(2.1)


def test_detection_statistics_counted_by_hand():
    """Two runs, onset 5, horizon 3, threshold 1: run 0 alarms at 2 (false) and 6 (delay 1); run 1 never
    after the onset (missed). False alarms 1 of 10 pre-onset epochs; detection 1/2; delay 1."""
    s = np.zeros((2, 10))
    s[0, 2] = s[0, 6] = 2.0
    d = detection_statistics(s, onset=5, threshold=1.0, horizon=3)
    assert d.false_alarm_rate == pytest.approx(0.1)
    assert d.detection_rate == 0.5 and d.missed_rate == 0.5
    assert d.mean_delay == 1.0
    roc = roc_curve(s, 5, [0.5, 1.5, 3.0], horizon=3)
    np.testing.assert_allclose(roc.detection, [0.5, 0.5, 0.0])
    assert 0 <= roc.auc <= 1


def test_hybrid_statistic_windowed_sum():
    """h_k = sum of the last L (NIS + g), NaN as 0: by hand for L = 2."""
    a = np.array([1.0, 2.0, np.nan, 4.0])
    b = np.array([0.5, 0.5, 1.0, np.nan])
    np.testing.assert_allclose(hybrid_statistic(a, b, window=2), [1.5, 4.0, 3.5, 5.0])


def test_bad_inputs_named():
    with pytest.raises(ValueError, match="at least 4 points"):
        gm11([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="positive"):
        gm11([1.0, 2.0, 0.0, 3.0])
    with pytest.raises(ValueError, match="positive"):
        dgm11([1.0, -2.0, 1.0, 3.0])
    with pytest.raises(ValueError, match="x0"):
        gm11([1.0, np.nan, 2.0, 3.0])
    with pytest.raises(ValueError, match="background"):
        gm11(LIU_X0, background=1.5)
    with pytest.raises(ValueError, match="method"):
        reject_outliers([1.0, 2.0, 3.0], "dixon")
    with pytest.raises(ValueError, match="records"):
        adaptive_fusion([[1.0, 2.0, 3.0]])
    with pytest.raises(ValueError, match="zero variance"):
        adaptive_fusion([[1.0, 1.0, 1.0, 1.0], [1.0, 2.0, 1.0, 2.0]])
    with pytest.raises(ValueError, match="positive"):
        rolling_forecast([1.0, 2.0, -3.0, 4.0, 5.0, 6.0, 7.0], window=4)
    with pytest.raises(ValueError, match="window"):
        grey_gnss_check(np.ones((5, 3)), [1, 1, 1], window=6)
    with pytest.raises(ValueError, match="sigma"):
        grey_gnss_check(np.ones((10, 3)), [1, 0, 1])
    with pytest.raises(ValueError, match="onset"):
        detection_statistics(np.zeros((2, 10)), onset=9, threshold=1.0, horizon=5)
