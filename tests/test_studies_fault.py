"""Tests of fogbook.studies.fault (simulated chapter-6 studies).

References: the simulator's own truth (planted outliers, true bias, injected GNSS faults), the
chi-square distribution of a consistent filter's NIS, and fixed generators (same seed, same numbers).
"""
import numpy as np
import pytest

from fogbook.fault import adaptive_fusion
from fogbook.sim import StressSpec, simulate_stress_test
from fogbook.studies.fault import (
    STRESS_PROFILE,
    bridge_demo,
    bridge_demos,
    clean_channels,
    detection_scenario,
    detection_study,
    enu_from_geodetic,
    grey_improvement_gains,
    make_fault,
    stress_channels,
)


@pytest.fixture(scope="module")
def scenario():
    return detection_scenario(n_seeds=12, duration_s=150.0, rng=0)


def predicted_fusion_weights(ch, cleaned):
    """Expected inverse-variance fusion weights of ``clean_channels`` output and their standard deviations.

    adaptive_fusion estimates each channel's variance as v = 1/2 var(diff(x)) over the finite
    differences. Channel i's points are b_j + s_i g_j e_j (true bias b, the simulator's noise profile
    g_j = sigma_j / noise0, e standard normal), so d_j = mu_j + n_j with mu = diff(b) and n Gaussian with
    covariance C_jj = s^2 (g_{j+1}^2 + g_j^2), C_{j,j+1} = -s^2 g_{j+1}^2. Hence
        E v = (tr C / M + var(mu)) / 2,   Var v = (2 tr C^2 + 4 mu_c' C mu_c) / (4 (M - 1)^2)
    (Gaussian quadratic form; mu_c = mu minus its mean; O(1/M) terms of the mean removal dropped),
    relative sd r = sqrt(Var v) / E v. The weights w_i = (1/v_i) / sum_k (1/v_k) then have, to first
    order in the independent relative errors of the v_k, mean w_i = (1/E v_i) / sum(1/E v_k) and
    Var w_i = w_i^2 [r_i^2 (1 - w_i)^2 + sum_{k != i} w_k^2 r_k^2]. The common bias trend adds the same
    var(mu)/2 to every v, which pulls the weights a little from the noise-only ratio 16:4:1."""
    g = simulate_stress_test(StressSpec(noise0_deg_h=1.0, unit_spread=0.0, outlier_prob=0.0), STRESS_PROFILE,
                             sample_interval=(ch.t_h[1] - ch.t_h[0]) * 3600.0, rng=0).sigma
    mu_all = np.diff(ch.true_bias)
    ev, r = [], []
    for i, s in enumerate(ch.noise_deg_h):
        ok = np.isfinite(cleaned[i])
        J = np.flatnonzero(ok[:-1] & ok[1:])
        M = J.size
        C = np.diag(s**2 * (g[J + 1] ** 2 + g[J] ** 2))
        nxt = np.flatnonzero(np.diff(J) == 1)              # d_j and d_{j+1} share the point j+1
        C[nxt, nxt + 1] = C[nxt + 1, nxt] = -s**2 * g[J[nxt] + 1] ** 2
        mu = mu_all[J] - mu_all[J].mean()
        e = 0.5 * (np.trace(C) / M + mu @ mu / (M - 1))
        var = (2 * np.sum(C * C) + 4 * mu @ C @ mu) / (4 * (M - 1) ** 2)
        ev.append(e)
        r.append(np.sqrt(var) / e)
    u = 1 / np.array(ev)
    w, r = u / u.sum(), np.array(r)
    sd = np.array([w[i] * np.sqrt(r[i] ** 2 * (1 - w[i]) ** 2 + sum(w[k] ** 2 * r[k] ** 2 for k in range(w.size) if k != i))
                   for i in range(w.size)])
    return w, sd


def test_stress_channels_fusion_beats_mean_and_outliers_found():
    """Three channels (noise 0.004/0.008/0.016 deg/h) over three stress steps: Pauta rejection step by
    step with a linear trend finds every planted outlier (11) with at most 5 false rejections of 432
    points; each fusion weight is within 4 of its predicted standard deviations of its predicted value
    (``predicted_fusion_weights``: about 0.73 +- 0.07, 0.22 +- 0.06, 0.053 +- 0.017 here, the variance
    estimates having only ~32 effective degrees of freedom each); the fused RMS error against the true
    bias is below 0.75 of the plain mean's (measured 0.64)."""
    ch = stress_channels(rng=5)
    cleaned = clean_channels(ch, "pauta", trend_degree=1)
    rejected = np.isnan(cleaned)
    assert np.all(rejected[ch.outlier])
    assert np.sum(rejected & ~ch.outlier) <= 5
    res = adaptive_fusion(cleaned)
    w, sd = predicted_fusion_weights(ch, cleaned)
    assert np.all(np.abs(res.weights - w) <= 4 * sd), (res.weights, w, sd)
    rms = lambda e: float(np.sqrt(np.mean(e**2)))  # noqa: E731
    mean = np.nanmean(cleaned, axis=0)
    assert rms(res.fused - ch.true_bias) < 0.75 * rms(mean - ch.true_bias)


def test_fusion_weights_on_a_long_record_are_the_inverse_variance_ratio():
    """The same three channels recorded every 2 min instead of 30 min (2160 points each): the bias step
    between samples is 15 times smaller, so the trend hardly pulls the weights (predicted about 0.766,
    0.188, 0.046 against 16:4:1 = 0.762, 0.190, 0.048; the rest is which points the cleaning removed
    from each channel), and the variance estimates have ~15 times more degrees of freedom. Each weight
    is within 4 predicted standard deviations (predicted_fusion_weights, 0.004-0.016) of its
    prediction. Weights proportional to the inverse standard deviations (4:2:1, w_3 = 0.14) or equal
    weights would miss w_3 by more than 20 of them.

    On 40 other seeds at both sample intervals the standardised deviations (observed - predicted)/sd
    had standard deviation 1.15 and maximum 3.2: the first-order formula leaves out the trimming by
    the outlier rejection and the rare missed outlier, so 4 predicted sd are about 3.5 actual ones."""
    ch = stress_channels(sample_interval_s=120.0, rng=6)
    cleaned = clean_channels(ch, "pauta", trend_degree=1)
    res = adaptive_fusion(cleaned)
    w, sd = predicted_fusion_weights(ch, cleaned)
    assert np.all(np.abs(res.weights - w) <= 4 * sd), (res.weights, w, sd)
    assert np.abs(np.array([4, 2, 1]) / 7 - w)[2] > 20 * sd[2]


def test_grey_gains_reported_for_every_variant():
    """Every variant has an RMSE; DGM(1,1) on an exact exponential has zero error (1e-9) so its gain is 1."""
    x = 2.0 * 1.05 ** np.arange(30)
    g = grey_improvement_gains(x, window=8)
    assert set(g.rmse) == {"GM(1,1)", "optimised background", "new-information IC", "residual correction",
                           "DGM(1,1)"}
    assert g.rmse["DGM(1,1)"] < 1e-9 and g.gain["DGM(1,1)"] == pytest.approx(1.0)


def test_enu_from_geodetic_small_offsets():
    """10 m north and east at 34 deg: back to 10 m within 1e-6 m (small-offset form)."""
    from fogbook import earth
    lat = np.deg2rad(34.0)
    r_m, r_n = earth.radii(lat)
    ref = np.array([lat, 0.1, 5.0])
    p = ref + np.array([10.0 / (r_m + 5.0), 10.0 / ((r_n + 5.0) * np.cos(lat)), 1.0])
    np.testing.assert_allclose(enu_from_geodetic(p, ref), [10.0, 10.0, 1.0], atol=1e-6)


def test_detection_study_fault_free_nis_is_chi_square(scenario):
    """No fault: the filter NIS averages 3 (chi-square, 3 axes) within 15 % over 12 runs x ~130 fixes
    after start-up (the INS error model [dp, dv, da] is an approximation of the free INS: the tolerance
    covers its model error, measured 2.8)."""
    st = detection_study(scenario, "none", 1.0, onset_s=120.0, rng=1)
    assert np.mean(st.stats["chi2"][:, 15:]) == pytest.approx(3.0, rel=0.15)
    assert np.mean(st.stats["grey"][:, 15:]) == pytest.approx(3.0, rel=0.15)


def test_detection_study_large_step_always_detected_and_reproducible(scenario):
    """A 20 m step (13 sigma): every detector finds it in every run within 1 fix at 1 % false alarms;
    the same seeds give the same numbers."""
    a = detection_study(scenario, "step", 20.0, rng=1)
    b = detection_study(scenario, "step", 20.0, rng=1)
    for name in ("chi2", "grey", "hybrid"):
        assert a.at_fa[name].missed_rate == 0.0
        assert a.at_fa[name].mean_delay <= 1.0
        np.testing.assert_array_equal(a.stats[name], b.stats[name])
    assert "chi2" in a.summary()


def test_make_fault_kinds():
    assert make_fault("none", 1.0, 10.0) == ()
    f, = make_fault("ramp", 0.5, 10.0, 20.0)
    assert f.kind == "ramp" and f.end == 30.0
    with pytest.raises(ValueError, match="kind"):
        make_fault("spike", 1.0, 10.0)
    with pytest.raises(ValueError, match="size"):
        make_fault("step", -1.0, 10.0)


def test_bridge_demo_excluding_rejected_fixes_helps():
    """A 15 m step for 20 s: leaving the rejected fixes out (INS coasting) keeps the horizontal error
    below half of that with the raw fixes (measured 1.8 m against 16 m; 20 Hz IMU)."""
    d = bridge_demo()
    assert d.max_error("excluded") < 0.5 * d.max_error("raw")
    assert d.check.alarm.any()


def test_bridge_demos_equal_the_one_run_demo():
    """bridge_demos(seeds) batches the 3 x R integrations (loosely_coupled_batch); each run equals
    bridge_demo(rng=seed) to the strapdown block iteration's stop tolerance (1e-6 m; measured 4e-9 m)."""
    kw = dict(kind="step", size=15.0, fault_window=(100.0, 120.0), duration_s=130.0, window=10)
    batch = bridge_demos((0, 1), **kw)
    for seed, b in zip((0, 1), batch):
        one = bridge_demo(rng=seed, **kw)
        for attr in ("err_raw", "err_bridged", "err_excluded"):
            np.testing.assert_allclose(getattr(b, attr), getattr(one, attr), rtol=0, atol=1e-6)
        np.testing.assert_array_equal(b.check.alarm, one.check.alarm)


def test_detection_runs_from_stated_seeds():
    """seeds= / gnss_seeds= fix every run's generators: the same seeds give the same statistics, one
    changed GNSS seed changes only that run, and bad seed lists are refused."""
    from fogbook.studies.fault import detection_scenario as make

    sc = make(seeds=(3, 4, 5), duration_s=150.0)
    assert list(sc.seeds) == [3, 4, 5] and sc.ins_pos.shape[0] == 3
    a = detection_study(sc, "step", 5.0, gnss_seeds=(10, 11, 12))
    b = detection_study(sc, "step", 5.0, gnss_seeds=(10, 11, 12))
    c = detection_study(sc, "step", 5.0, gnss_seeds=(10, 11, 99))
    np.testing.assert_array_equal(a.stats["hybrid"], b.stats["hybrid"])
    np.testing.assert_array_equal(a.stats["chi2"][:2], c.stats["chi2"][:2])
    assert not np.array_equal(a.stats["chi2"][2], c.stats["chi2"][2])
    with pytest.raises(ValueError, match="one seed per run"):
        detection_study(sc, "step", 5.0, gnss_seeds=(10, 11))
    with pytest.raises(ValueError, match="distinct"):
        make(seeds=(3, 3), duration_s=150.0)


def test_trend_prediction_rmse_between_matches_rmse_after():
    """rmse_between(change, change + 4 steps) is the study's own rmse_after; the whole range is rmse."""
    from fogbook.studies.fault import trend_prediction_study

    x = 1.0 + 0.02 * np.arange(36) + np.where(np.arange(36) >= 20, 0.05 * (np.arange(36) - 20), 0.0)
    p = trend_prediction_study(x, steps=3, window=6, change=12)
    assert p.rmse_between(12, 24) == pytest.approx(p.rmse_after)
    assert p.rmse_between(0, 36) == pytest.approx(p.rmse)
    with pytest.raises(ValueError, match="no forecasts"):
        p.rmse_between(40, 50)


def test_step_tracking_study():
    """An 8-sigma jump: the converged KF (gain ~0.01) is still more than 1 sigma off 100 steps later in every
    run; the strong tracking KF is within 1 sigma at once, its error RMS after the jump below 0.2 of the KF's
    (measured ~0.07) and above the KF's before it (it reacts to noise). Same seeds, same runs."""
    from fogbook.studies.fault import step_tracking_study

    s = step_tracking_study((0, 1, 2, 3))
    assert np.all(s.settle("kf") == 100) and np.all(s.settle("stkf") < 5)
    assert np.all(s.rms_ratio(100, 130) < 0.2) and np.mean(s.rms_ratio(50, 100)) > 1.0
    np.testing.assert_array_equal(step_tracking_study((2, 3)).stkf, s.stkf[2:])
    assert s.lam.shape == s.z.shape == (4, 200) and np.all(s.lam >= 1.0)
    with pytest.raises(ValueError, match="onset"):
        step_tracking_study((0, 1), n=50, onset=60)
