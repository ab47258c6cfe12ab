"""Gyro rate noise made directly with numpy for the Allan tests (test_allan.py, test_allan_fit.py),
independent of fogbook.sim, so the estimators are checked against records whose statistics are known
in closed form (Book §1.2, eq. 1-2 and 1-5):

ARW = white rate of variance N^2 fs; quantisation = white *angle* noise of std Q (its Allan variance
is exactly 3 Q^2/tau^2 for tau = m/fs); bias instability by spectral synthesis of the PSD of eq. 1-5;
RRW = integrated white noise; ramp = R t. For the value-level fit tests (test_allan_fit_values.py),
rrw_mean_rates and markov_mean_rates draw the per-sample *mean* rate of the continuous process
exactly, so their Allan variance is the continuous closed form at every tau = m/fs.
"""
import math

import numpy as np
from scipy.signal import lfilter


def flicker(B, f0, n, fs, rng):
    """Rate noise with the two-sided PSD of eq. 1-5, (B^2/2pi)/f for 0 < f <= f0 (spectral synthesis)."""
    f = np.fft.rfftfreq(n, 1.0 / fs)
    S = np.zeros_like(f)
    ok = (f > 0) & (f <= f0)
    S[ok] = B**2 / (2 * np.pi * f[ok])
    X = np.sqrt(n * fs * S / 2) * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
    return np.fft.irfft(X, n)


def gyro_noise(rng, n, fs, Q=0.0, N=0.0, B=0.0, f0=5.0, K=0.0, R=0.0):
    """n rate samples (rad/s) at fs with ARW N, quantisation Q, bias instability B (flicker up to f0),
    RRW K and ramp R (SI); drawn from ``rng`` in that order (the white rate always, the others if non-zero)."""
    t = (np.arange(n) + 0.5) / fs
    x = N * math.sqrt(fs) * rng.standard_normal(n)
    if Q:
        x = x + np.diff(Q * rng.standard_normal(n + 1)) * fs
    if B:
        x = x + flicker(B, f0, n, fs, rng)
    if K:
        x = x + np.cumsum(rng.standard_normal(n)) * K / math.sqrt(fs)
    if R:
        x = x + R * t
    return x


def rrw_mean_rates(rng, n, fs, K):
    """n per-sample *mean* rates of a continuous rate random walk Omega(t) = K W(t), Omega(0) = 0.

    Exact in distribution (no discretisation error): over a sample of length d = 1/fs,
    Omega_{k+1} = Omega_k + K dW_k and the angle increment is Omega_k d + K J_k with
    J_k = int_0^d (d - s) dW(s); (dW, J) are jointly Gaussian with Var dW = d, Var J = d^3/3,
    Cov = d^2/2. The Allan variance of these mean rates is then exactly K^2 tau / 3 (eq. 1-8) at
    every tau = m/fs, where point samples of a discrete random walk add K^2/(6 fs^2 tau)."""
    d = 1.0 / fs
    L = np.linalg.cholesky(np.array([[d, d**2 / 2], [d**2 / 2, d**3 / 3]]))
    dW, J = L @ rng.standard_normal((2, n))
    omega = np.concatenate(([0.0], np.cumsum(dW[:-1]))) * K   # Omega at the start of each sample
    return (omega * d + K * J) * fs


def markov_mean_rates(rng, n, fs, sigma, tc):
    """n per-sample *mean* rates of a stationary first-order Gauss-Markov rate (std sigma,
    correlation time tc: autocorrelation sigma^2 e^{-|t|/tc}, dx = -x/tc dt + q dW, q^2 = 2 sigma^2/tc).

    Exact discretisation: with a = e^{-d/tc}, d = 1/fs,
        x_{k+1} = a x_k + w1,     theta_k = int_k x dt = tc (1 - a) x_k + w2,
        Var w1 = sigma^2 (1 - a^2),  Cov(w1, w2) = q^2 tc^2 (1 - a)^2 / 2,
        Var w2 = q^2 tc^2 [d - 2 tc (1 - a) + tc (1 - a^2) / 2]
    (each an integral of e^{-u/tc} kernels against q dW). The Allan variance of the mean rates
    theta_k / d is the continuous one, eq. 1-14, at every tau = m/fs."""
    d = 1.0 / fs
    a = math.exp(-d / tc)
    q2 = 2.0 * sigma**2 / tc
    c11 = sigma**2 * (1.0 - a * a)
    c12 = q2 * tc**2 * (1.0 - a) ** 2 / 2.0
    c22 = q2 * tc**2 * (d - 2.0 * tc * (1.0 - a) + tc * (1.0 - a * a) / 2.0)
    L = np.linalg.cholesky(np.array([[c11, c12], [c12, c22]]))
    w1, w2 = L @ rng.standard_normal((2, n))
    x0 = sigma * rng.standard_normal()
    # x_k = a x_{k-1} + w1_{k-1}, x_0 stationary
    x = lfilter([1.0], [1.0, -a], np.concatenate(([x0], w1[:-1])))
    return (tc * (1.0 - a) * x + w2) * fs
