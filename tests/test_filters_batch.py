"""Tests of the batched CDKF of fogbook.filters (Book §6.5.3): each run of run_cdkf_batch against the one-run
CDKF (the reference implementation, tested against the Kalman filter and closed forms in
test_filters_adaptive.py), with and without strong tracking and with missing measurements; the linear-matrix
measurement path against the sigma-point one; the batched Stirling transform against cdkf_transform."""
import numpy as np
import pytest

from fogbook.filters import CDKF, cdkf_transform, cdkf_transform_batch, run_cdkf, run_cdkf_batch, run_linear

A = np.array([[0.95, 0.1, 0.0], [0.0, 0.9, 0.1], [0.0, 0.0, 0.9]])
Q = np.diag([1e-2, 1e-2, 1e-3])
RM = np.diag([0.05, 0.02])
P0 = 0.5 * np.eye(3)


def f_one(x):
    return A @ x + np.array([0.05 * np.sin(x[0]), 0.0, 0.02 * x[1] ** 2])


def h_one(x):
    return np.array([x[0] + 0.1 * x[2] ** 2, 0.8 * x[1] + 0.1 * np.sin(x[1])])


def f_batch(X, k):
    return X @ A.T + np.stack([0.05 * np.sin(X[..., 0]), 0.0 * X[..., 0], 0.02 * X[..., 1] ** 2], axis=-1)


def h_batch(X, k):
    return np.stack([X[..., 0] + 0.1 * X[..., 2] ** 2, 0.8 * X[..., 1] + 0.1 * np.sin(X[..., 1])], axis=-1)


def _data(r=4, k=60, seed=3):
    """Measurements from the model itself (so the filters stay bounded), a jump of 1 at step 30 (the strong
    tracking acts), a missing fix in run 1 and three in run 2."""
    gen = np.random.default_rng(seed)
    zs = np.empty((r, k, 2))
    for i in range(r):
        x = gen.normal(size=3) * np.sqrt(0.5)
        for j in range(k):
            x = f_one(x) + gen.multivariate_normal(np.zeros(3), Q)
            zs[i, j] = h_one(x) + gen.multivariate_normal(np.zeros(2), RM)
    zs[:, 30:] += 1.0
    zs[1, 10] = np.nan
    zs[2, 11:14] = np.nan
    return zs


def test_cdkf_transform_batch_equals_one_run_transform():
    gen = np.random.default_rng(0)
    means = gen.normal(size=(5, 3))
    covs = np.stack([np.eye(3) * 0.3 + 0.1 * np.outer(v, v) for v in gen.normal(size=(5, 3))])
    y, Pyy, Pxy = cdkf_transform_batch(lambda X: h_batch(X, 0), means, covs)
    for i in range(5):
        y1, Pyy1, Pxy1 = cdkf_transform(h_one, means[i], covs[i])
        np.testing.assert_allclose(y[i], y1, rtol=0, atol=1e-14)
        np.testing.assert_allclose(Pyy[i], Pyy1, rtol=0, atol=1e-14)
        np.testing.assert_allclose(Pxy[i], Pxy1, rtol=0, atol=1e-14)


@pytest.mark.parametrize("strong", [False, True])
def test_run_cdkf_batch_equals_run_cdkf_per_run(strong):
    """Every run of the batch equals the one-run filter to round-off (relative 1e-9: 60 steps of 1e-15
    round-off, amplified by the fading factor's inflation), the fading factors included; NaN rows only predict."""
    zs = _data()
    b = run_cdkf_batch(f_batch, h_batch, Q, RM, np.zeros(3), P0, zs, strong_tracking=strong, beta=2.0, keep_cov=True)
    assert (b.lam.max() > 1.0) == strong
    for i in range(zs.shape[0]):
        s = run_cdkf(CDKF(f_one, h_one, Q, RM, np.zeros(3), P0, strong_tracking=strong, beta=2.0), zs[i])
        np.testing.assert_allclose(b.x[i], s.x, rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(b.P[i], s.P, rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(b.lam[i], s.lam[:, 0], rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(b.nis[i], s.nis, rtol=1e-9, atol=0, equal_nan=True)
    assert np.isnan(b.nis[1, 10]) and np.all(np.isnan(b.innov[2, 11:14]))
    if not strong:
        np.testing.assert_allclose(b.nis_unfaded, b.nis, rtol=0, atol=0, equal_nan=True)


def test_linear_measurement_matrix_equals_sigma_point_measurement_and_kalman_filter():
    """On a linear model the CDKF is the Kalman filter; the matrix form of hx (no measurement sigma points)
    gives the same numbers as the callable (1e-10), and both equal run_linear (1e-9)."""
    H = np.array([[1.0, 0.0, 0.2], [0.0, 1.0, 0.0]])
    zs = _data()
    zs[:, :, :] = np.nan_to_num(zs, nan=0.0)
    lin = lambda X, k: X @ A.T
    a = run_cdkf_batch(lin, lambda X, k: X @ H.T, Q, RM, np.zeros(3), P0, zs, keep_cov=True)
    b = run_cdkf_batch(lin, H, Q, RM, np.zeros(3), P0, zs, keep_cov=True)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.P, b.P, rtol=0, atol=1e-10)
    for i in range(zs.shape[0]):
        kf = run_linear(A, H, Q, RM, np.zeros(3), P0, zs[i])
        np.testing.assert_allclose(b.x[i], kf.x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(b.P[i], kf.P, rtol=0, atol=1e-9)


def test_run_cdkf_batch_bad_inputs():
    zs = _data()
    bad = zs.copy()
    bad[0, 5, 0] = np.nan
    with pytest.raises(ValueError, match="partly NaN"):
        run_cdkf_batch(f_batch, h_batch, Q, RM, np.zeros(3), P0, bad)
    with pytest.raises(ValueError, match="columns"):
        run_cdkf_batch(f_batch, np.ones((2, 4)), Q, RM, np.zeros(3), P0, zs)
    with pytest.raises(ValueError, match="P0"):
        run_cdkf_batch(f_batch, h_batch, Q, RM, np.zeros(3), -P0, zs)
    with pytest.raises(ValueError, match="beta"):
        run_cdkf_batch(f_batch, h_batch, Q, RM, np.zeros(3), P0, zs, strong_tracking=True, beta=0.5)
