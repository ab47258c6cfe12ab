"""Tests of the adaptive filters of fault prediction (fogbook.filters, Book §6.5).

References: hand-computed fading factors; the exact moments of y = x^2 for Gaussian x (closed form);
the linear Kalman filter (fogbook.filters.run_linear over filterpy) for the CDKF on a linear model;
the strong tracking KF for the strong-tracking CDKF on a linear model; a simulated step for the
tracking speed.
"""
import numpy as np
import pytest

from fogbook.filters import (
    CDKF,
    InnovationCovariance,
    StrongTrackingKF,
    cdkf_transform,
    fading_factor,
    run_cdkf,
    run_linear,
    run_strong_tracking,
)
from kf_models import cv_model


def test_fading_factor_hand_computed():
    """Scalar case by hand: F = 1, P = 1, H = 1, Q = 0.5, R = 1, V = 6, beta = 2:
    N = 6 - 0.5 - 2 = 3.5, M = 1, lambda = 3.5 (exact; tolerance 1e-15 for round-off).
    With V = 2: N = -0.5 < M, lambda = 1 (clipped). 2-D case: F = diag(2, 1), P = I, H = I,
    Q = 0, R = I, V = diag(12, 8), beta = 1: tr N = 18, tr M = 4 + 1 = 5, lambda = 3.6."""
    assert fading_factor([[6.0]], [[1.0]], [[1.0]], [[1.0]], [[0.5]], [[1.0]], beta=2.0) == pytest.approx(3.5, abs=1e-15)
    assert fading_factor([[2.0]], [[1.0]], [[1.0]], [[1.0]], [[0.5]], [[1.0]], beta=2.0) == 1.0
    lam = fading_factor(np.diag([12.0, 8.0]), np.diag([2.0, 1.0]), np.eye(2), np.eye(2), np.zeros((2, 2)), np.eye(2))
    assert lam == pytest.approx(3.6, abs=1e-15)


def test_innovation_covariance_recursion_by_hand():
    """V1 = g1 g1' = 4; V2 = (0.5*4 + 1)/(1.5) = 2; V3 = (0.5*2 + 9)/1.5 = 20/3 (rho = 0.5, exact)."""
    ic = InnovationCovariance(rho=0.5)
    assert ic.update([2.0])[0, 0] == 4.0
    assert ic.update([1.0])[0, 0] == pytest.approx(2.0, abs=1e-15)
    assert ic.update([3.0])[0, 0] == pytest.approx(20.0 / 3.0, abs=1e-14)


@pytest.mark.parametrize("m, P", [(1.3, 0.7), (-2.0, 0.05), (0.0, 3.0)])
def test_cdkf_transform_exact_on_square(m, P):
    """y = x^2, x ~ N(m, P): E y = m^2 + P, var y = 4 m^2 P + 2 P^2, cov(x, y) = 2 m P (closed
    form of Gaussian moments); with h^2 = 3 the Stirling transform is exact (1e-12 relative)."""
    y, Pyy, Pxy = cdkf_transform(lambda x: x**2, [m], [[P]])
    assert y[0] == pytest.approx(m * m + P, rel=1e-12, abs=1e-14)
    assert Pyy[0, 0] == pytest.approx(4 * m * m * P + 2 * P * P, rel=1e-12)
    assert Pxy[0, 0] == pytest.approx(2 * m * P, rel=1e-12, abs=1e-14)


def test_cdkf_transform_exact_on_linear_map_any_h():
    """y = A x + c: mean A m + c, covariance A P A', cross P A' for any h (1e-12)."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(2, 3))
    c = np.array([1.0, -2.0])
    m = rng.normal(size=3)
    L = rng.normal(size=(3, 3))
    P = L @ L.T + np.eye(3)
    for h in (1.0, np.sqrt(3.0), 2.5):
        y, Pyy, Pxy = cdkf_transform(lambda x: A @ x + c, m, P, h=h)
        np.testing.assert_allclose(y, A @ m + c, atol=1e-12)
        np.testing.assert_allclose(Pyy, A @ P @ A.T, atol=1e-12)
        np.testing.assert_allclose(Pxy, P @ A.T, atol=1e-12)


def test_cdkf_equals_kalman_filter_on_linear_model():
    """On a linear model the transform is exact, so the CDKF equals the KF (Joseph form versus
    P - K S K' differ only by round-off): 1e-12 on x and P over 200 steps with an outage."""
    F, H, Q, R = cv_model()
    rng = np.random.default_rng(5)
    zs = np.cumsum(rng.normal(size=200))[:, None]
    zs[50:60] = np.nan
    kf = run_linear(F, H, Q, R, [0.0, 0.0], np.eye(2), zs)
    cd = run_cdkf(CDKF(lambda x: F @ x, lambda x: H @ x, Q, R, [0.0, 0.0], np.eye(2)), zs)
    np.testing.assert_allclose(cd.x, kf.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cd.P, kf.P, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cd.nis, kf.nis, rtol=0, atol=1e-12)


def test_strong_tracking_cdkf_equals_strong_tracking_kf_on_linear_model():
    """Linear model: the statistically linearised H~ = Pxz'(P-)^-1 equals H, so the strong-tracking
    CDKF reproduces the strong tracking KF including its fading factors (1e-10: the fading factor
    amplifies round-off by up to ~20 after the step)."""
    F, H, Q, R = cv_model()
    rng = np.random.default_rng(1)
    zs = np.cumsum(rng.normal(size=80))[:, None]
    zs[40:] += 15.0
    st = run_strong_tracking(F, H, Q, R, [0, 0], np.eye(2), zs)
    sc = run_cdkf(CDKF(lambda x: F @ x, lambda x: H @ x, Q, R, [0, 0], np.eye(2), strong_tracking=True), zs)
    np.testing.assert_allclose(sc.x, st.x, atol=1e-10)
    np.testing.assert_allclose(sc.lam[:, 0], st.lam[:, 0], atol=1e-10)
    assert st.lam[40, 0] > 5.0                   # the step is seen


def _step_scenario(seed):
    """Constant level with small process noise, measured with unit noise; the level jumps by 8 at step 100."""
    rng = np.random.default_rng(seed)
    n = 200
    truth = np.where(np.arange(n) >= 100, 8.0, 0.0)
    zs = (truth + rng.normal(size=n))[:, None]
    return truth, zs


def _first(mask):
    idx = np.flatnonzero(mask)
    return int(idx[0]) if idx.size else mask.size


def test_strong_tracking_recovers_from_step_faster_than_kf():
    """After a step of 8 sigma the plain KF (tuned for a slowly varying level, q = 1e-4, gain ~0.01)
    needs more than 100 steps; the strong tracking KF (rho = 0.95, beta = 3) re-opens its gain at
    once. Criteria in every one of 20 seeds: the STKF error falls below 1 (the noise level) within 2
    steps, the KF's not within 50; the error RMS over the 30 steps after the step is below a fifth of
    the KF's (measured: at most 0.13). Before the step (steps 50-99) the STKF's error RMS is within
    a factor 3 of the KF's in the median (measured 2.4: the price of adaptivity, it also reacts to
    noise; 7.2 with beta = 1)."""
    F, H, Q, R = np.eye(1), np.eye(1), np.array([[1e-4]]), np.eye(1)
    ratios = []
    for seed in range(20):
        truth, zs = _step_scenario(seed)
        kf = run_linear(F, H, Q, R, [0.0], [[1.0]], zs).x[:, 0]
        st = run_strong_tracking(F, H, Q, R, [0.0], [[1.0]], zs, rho=0.95, beta=3.0).x[:, 0]
        e_kf, e_st = np.abs(kf - truth), np.abs(st - truth)
        assert _first(e_st[100:] < 1.0) <= 1
        assert _first(e_kf[100:] < 1.0) > 50
        assert np.sqrt(np.mean(e_st[100:130]**2)) < 0.2 * np.sqrt(np.mean(e_kf[100:130]**2))
        ratios.append(np.sqrt(np.mean(e_st[50:100]**2) / np.mean(e_kf[50:100]**2)))
    assert np.median(ratios) < 3.0


def test_multiple_fading_puts_the_factor_on_the_fast_state():
    """alpha = (1, 4) on [position, velocity]: after a velocity change the velocity factor is 4x the
    position factor where both exceed 1 (lambda_i = max(1, alpha_i c), exact ratio)."""
    F, H, Q, R = cv_model(dt=1.0, q=1e-3, r=1.0)
    rng = np.random.default_rng(2)
    n = 60
    v = np.where(np.arange(n) >= 30, 2.0, 0.0)
    zs = (np.cumsum(v) + rng.normal(size=n))[:, None]
    run = run_strong_tracking(F, H, Q, R, [0, 0], np.eye(2), zs, alpha=[1.0, 4.0])
    both = (run.lam[:, 0] > 1) & (run.lam[:, 1] > 1)
    assert both.any()
    np.testing.assert_allclose(run.lam[both, 1] / run.lam[both, 0], 4.0, rtol=1e-12)


def _multiple_fading_by_hand(F, H, Q, R, P, V, alpha, beta):
    """Multiple suboptimal fading factors written out from the literature (Book §6.5.2; Zhou & Frank
    1996, Xia et al. 1994): N = V - beta R - H Q H', M = F P F' H' H (n x n, the state-space form of
    H F P F' H', whose trace it shares), c = tr N / sum_i alpha_i M_ii, lambda_i = max(1, alpha_i c).
    Loops over indices, no matrix helper from fogbook."""
    n, m = F.shape[0], H.shape[0]
    FPF = [[sum(F[i, a] * P[a, b] * F[j, b] for a in range(n) for b in range(n)) for j in range(n)] for i in range(n)]
    HtH = [[sum(H[k, i] * H[k, j] for k in range(m)) for j in range(n)] for i in range(n)]
    M_diag = [sum(FPF[i][j] * HtH[j][i] for j in range(n)) for i in range(n)]
    HQH_trace = sum(H[k, a] * Q[a, b] * H[k, b] for k in range(m) for a in range(n) for b in range(n))
    tr_N = sum(V[k, k] - beta * R[k, k] for k in range(m)) - HQH_trace
    c = tr_N / sum(alpha[i] * M_diag[i] for i in range(n))
    return c, np.array([max(1.0, alpha[i] * c) for i in range(n)]), np.array(FPF)


def test_multiple_fading_factors_equal_the_hand_formula_with_non_identity_h():
    """Three states, two measurements, H not the identity (so H'H weighs the states unequally), alpha
    (1, 2, 0.5), rho = 0.9, beta = 1.5: two steps of the filter against the formulas written out by
    hand (V_1 = g g', V_2 = (rho V_1 + g g')/(1 + rho); P- = L F P F' L + Q with L = diag(sqrt(lambda));
    Joseph update). Equal to 1e-12 (round-off of a few dozen products of O(1) numbers). The step is
    made so that alpha_3 c < 1 (lambda_3 clipped at 1) while lambda_1, lambda_2 > 1, and so that the
    factors without H'H (M_ii of F P F' alone) differ from the right ones by far more than 1e-12."""
    F = np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.1], [0.0, 0.0, 0.9]])
    H = np.array([[1.0, 0.0, 0.5], [0.0, 2.0, 0.0]])
    Q = np.diag([0.01, 0.02, 0.03])
    R = np.diag([0.5, 0.2])
    P = np.array([[1.0, 0.2, 0.0], [0.2, 0.5, 0.1], [0.0, 0.1, 2.0]])
    x = np.zeros(3)
    alpha, rho, beta = np.array([1.0, 2.0, 0.5]), 0.9, 1.5
    zs = [np.array([2.5, -1.6]), np.array([0.4, 3.0])]
    filt = StrongTrackingKF(F, H, Q, R, x, P, rho=rho, beta=beta, alpha=alpha)
    V = None
    for k, z in enumerate(zs):
        g = z - H @ (F @ x)
        V = np.outer(g, g) if V is None else (rho * V + np.outer(g, g)) / (1 + rho)
        c, lam, FPF = _multiple_fading_by_hand(F, H, Q, R, P, V, alpha, beta)
        if k == 0:
            assert lam[2] == 1.0 and lam[0] > 1.0 and lam[1] > 1.0
            without_hth = np.trace(V - beta * R - H @ Q @ H.T) / np.sum(alpha * np.diag(FPF))
            assert abs(without_hth - c) > 0.1 * c
        L = np.diag(np.sqrt(lam))
        P_prior = L @ FPF @ L + Q
        S = H @ P_prior @ H.T + R
        K = P_prior @ H.T @ np.linalg.inv(S)
        x = F @ x + K @ g
        IKH = np.eye(3) - K @ H
        P = IKH @ P_prior @ IKH.T + K @ R @ K.T
        filt.step(z)
        np.testing.assert_allclose(filt.lam, lam, rtol=1e-12, atol=0)
        np.testing.assert_allclose(filt.P, P, rtol=0, atol=1e-12)
        np.testing.assert_allclose(filt.x, x, rtol=0, atol=1e-12)


def test_multiple_fading_with_unit_alpha_is_the_single_fading_factor():
    """alpha = 1: c = tr N / tr(F P F' H'H) = tr N / tr(H F P F' H'), the single fading factor (the
    trace identity tr(AB) = tr(BA)); same model as above, first step, 1e-12."""
    F = np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.1], [0.0, 0.0, 0.9]])
    H = np.array([[1.0, 0.0, 0.5], [0.0, 2.0, 0.0]])
    Q, R = np.diag([0.01, 0.02, 0.03]), np.diag([0.5, 0.2])
    P = np.array([[1.0, 0.2, 0.0], [0.2, 0.5, 0.1], [0.0, 0.1, 2.0]])
    z = np.array([2.5, -1.6])
    multi = StrongTrackingKF(F, H, Q, R, np.zeros(3), P, beta=1.5, alpha=np.ones(3))
    multi.step(z)
    single = fading_factor(np.outer(z, z), F, P, H, Q, R, beta=1.5)
    np.testing.assert_allclose(multi.lam, single, rtol=1e-12, atol=0)


def test_cdkf_predict_ahead_linear_matches_powers_of_F():
    """predict_ahead on a linear model: means F^j x, covariances by the recursion P_{j+1} = F P_j F' + Q (1e-12)."""
    F, H, Q, R = cv_model()
    f = CDKF(lambda x: F @ x, lambda x: H @ x, Q, R, [1.0, 0.5], np.diag([2.0, 0.3]))
    means, covs = f.predict_ahead(5)
    x, P = np.array([1.0, 0.5]), np.diag([2.0, 0.3])
    for j in range(5):
        x, P = F @ x, F @ P @ F.T + Q
        np.testing.assert_allclose(means[j], x, atol=1e-12)
        np.testing.assert_allclose(covs[j], P, atol=1e-12)


def test_bad_inputs_named():
    F, H, Q, R = cv_model()
    with pytest.raises(ValueError, match="rho"):
        InnovationCovariance(rho=0.0)
    with pytest.raises(ValueError, match="rho"):
        InnovationCovariance(rho=1.5)
    with pytest.raises(ValueError, match="beta"):
        fading_factor([[1.0]], [[1.0]], [[1.0]], [[1.0]], [[0.0]], [[1.0]], beta=0.5)
    with pytest.raises(ValueError, match="beta"):
        StrongTrackingKF(F, H, Q, R, [0, 0], np.eye(2), beta=0.9)
    with pytest.raises(ValueError, match="rho"):
        CDKF(lambda x: x, lambda x: x[:1], Q, R, [0, 0], np.eye(2), rho=-0.1)
    with pytest.raises(ValueError, match="zero trace"):
        fading_factor([[1.0]], [[1.0]], [[0.0]], [[1.0]], [[0.0]], [[1.0]])
    with pytest.raises(ValueError, match="V"):
        fading_factor([[np.nan]], [[1.0]], [[1.0]], [[1.0]], [[0.0]], [[1.0]])
    with pytest.raises(ValueError, match="alpha"):
        StrongTrackingKF(F, H, Q, R, [0, 0], np.eye(2), alpha=[1.0, -1.0])
    # a singular innovation covariance: hx with zero sensitivity and R = 0 is refused at R; a zero-H
    # model with positive R is fine, but a rank-deficient S from a CDKF measuring a constant and R -> 0:
    with pytest.raises(ValueError, match="R must be positive definite"):
        CDKF(lambda x: x, lambda x: np.zeros(1), Q, [[0.0]], [0, 0], np.eye(2))
    with pytest.raises(ValueError, match="singular"):
        f = CDKF(lambda x: x, lambda x: np.array([x[0], x[0]]), Q, np.diag([1.0, 1.0]), [0, 0], np.eye(2))
        f.R = np.zeros((2, 2))
        f.step([1.0, 1.0])
    with pytest.raises(TypeError, match="fx"):
        cdkf_transform(None, [0.0], [[1.0]])
    with pytest.raises(ValueError, match="cov"):
        cdkf_transform(lambda x: x, [0.0], [[-1.0]])
