"""Online modelling and real-time Kalman filtering of FOG random error, and its uses (Book §1.4-1.5).

§1.4.1 online modelling: the AR/ARMA coefficients of the static FOG output are
estimated sample by sample with recursive least squares (RLS) and a forgetting
factor lambda (0 < lambda <= 1):

    k_t = P_{t-1} h_t / (lambda + h_t' P_{t-1} h_t)
    theta_t = theta_{t-1} + k_t (x_t - h_t' theta_{t-1})
    P_t = (P_{t-1} - k_t h_t' P_{t-1}) / lambda

with h_t = [x_{t-1} .. x_{t-p}] for AR(p); for ARMA(p, q) the regressor also
holds the last q a-posteriori residuals (extended least squares). With lambda = 1
RLS reproduces the batch least-squares estimate.

§1.4.2 real-time filtering: the gyro random error is modelled as an AR(p)
"signal" s_t plus white measurement noise v_t,

    s_t = phi_1 s_{t-1} + ... + phi_p s_{t-p} + w_t,   z_t = s_t + v_t,

and a Kalman filter with the companion-form state [s_t .. s_{t-p+1}] estimates
s_t, removing the white part. :func:`fit_ar_plus_noise` identifies (phi, Var w,
Var v) from the record (Whittle likelihood of the AR-plus-white spectrum),
:func:`kalman_denoise`
filters (through :class:`fogbook.filters.LinearKF`), and :func:`steady_state`
gives what the model predicts: the steady-state error covariance P from the
Riccati recursion, the filtered output's variance Var(s) - P_00 and the
estimation error's variance P_00.

What the filter removes: the state s (the slow, correlated drift) is kept -- it is the
model's "signal" -- and only the white part v is removed. The steady-state filter has a
DC gain below 1 (:attr:`SteadyState.dc_gain`), so it also *shrinks* whatever slow
content its input has: the drift, a bias, and the Earth rate too if it is left in. The
filters take ``mean``: ``None`` removes the whole-record mean before and adds it back
after (that looks at the future: not causal); a number (0.0, or a known Earth-rate
component) keeps them causal.

§1.5 applications, with deliberately simple **toy models** (not the full strapdown or
error-state model):

* :func:`precision_summary` -- std and Allan terms before / after filtering;
* :func:`alignment_heading_errors` -- toy static analytic coarse alignment: heading
  error from the east-equivalent gyro error alone, delta_psi = eps_E / (omega_ie cos L);
* :func:`schuler_position_error` -- toy single-channel Schuler-loop position error
  driven by a horizontal gyro error, delta_p(s) = -g eps(s) / (s (s^2 + omega_s^2)).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy.signal import fftconvolve, lfilter, ss2tf

from . import earth
from .allan import BIAS_INSTABILITY_FACTOR, allan_deviation
from .filters import run_linear
from .timeseries import arma_acf, fit_ar
from .units import EARTH_RATE, G0
from .validate import as_array, check_choice, check_in_range, check_int, check_positive

__all__ = [
    "RlsResult", "rls_ar", "rls_arma", "rls_arma_final", "ArNoiseModel", "fit_ar_plus_noise", "ar1_noise_from_arma11",
    "arma11_from_ar1_noise",
    "ar_state_space",
    "SteadyState", "steady_state", "KalmanDenoise", "kalman_denoise", "steady_state_denoise",
    "PrecisionSummary", "precision_summary", "alignment_heading_errors",
    "schuler_position_error",
]



# ----------------------------------------------------------------------------- RLS
@dataclass(frozen=True)
class RlsResult:
    """Recursive estimate history.

    Attributes
    ----------
    params : (n, p+q) numpy.ndarray
        The estimate after each step.
    final : (p+q,) numpy.ndarray
        The final [phi, theta].
    sigma2 : numpy.ndarray
        The running one-step prediction-error variance.
    lam : float
        The forgetting factor.
    order : (int, int)
        (p, q).
    """

    params: np.ndarray
    final: np.ndarray
    sigma2: np.ndarray
    lam: float
    order: tuple[int, int]


def _recursive_fit(x: np.ndarray, p: int, q: int, lam: float, delta: float, *, rpem: bool = False,
                   theta0=None) -> RlsResult:
    """One recursion for RLS / extended least squares (``rpem=False``) and RPEM (``rpem=True``).

    The regressor h_t holds x_{t-1..t-p} and the last q a-posteriori residuals. RLS/ELS
    updates along h_t; RPEM updates along the prediction-error gradient
    psi_t = h_t - sum_j c_j psi_{t-j} and projects the MA part back to invertibility.
    """
    d = p + q
    theta = np.zeros(d) if theta0 is None else np.array(theta0, dtype=float)
    P = np.eye(d) * (delta / max(float(np.var(x)), np.finfo(float).tiny))
    hist = np.zeros((x.size, d))
    s2 = np.zeros(x.size)
    e_hist = np.zeros(q)  # past residuals, newest first
    psi_hist = np.zeros((q, d))  # past gradients, newest first (RPEM only)
    var, wsum = 0.0, 0.0
    for t in range(p, x.size):
        h = np.concatenate([x[t - 1:: -1][:p], e_hist])
        psi = h - theta[p:] @ psi_hist if (rpem and q) else h
        err = x[t] - h @ theta
        Ppsi = P @ psi
        k = Ppsi / (lam + psi @ Ppsi)
        new = theta + k * err
        if rpem and q and not _roots_outside(np.concatenate([[1.0], new[p:]])):
            new[p:] = theta[p:]  # keep the MA part invertible (projection)
        theta = new
        P = (P - np.outer(k, Ppsi)) / lam
        P = 0.5 * (P + P.T)
        post = x[t] - h @ theta
        if q:
            e_hist = np.concatenate([[post], e_hist[:-1]])
            if rpem:
                psi_hist = np.vstack([psi[None, :], psi_hist[:-1]])
        wsum = lam * wsum + 1.0
        var += (err * err - var) / wsum
        hist[t] = theta
        s2[t] = var
    hist[:p] = hist[p] if x.size > p else 0.0
    return RlsResult(hist, theta.copy(), s2, lam, (p, q))


def _roots_outside(poly: np.ndarray) -> bool:
    if poly.size == 2:  # 1 + c z: its root -1/c lies outside the unit circle exactly when |c| < 1 (none for c = 0)
        return bool(abs(poly[1]) < abs(poly[0]))
    return poly.size <= 1 or bool(np.all(np.abs(np.roots(poly[::-1])) > 1.0))


def rls_ar(x, p: int, lam: float = 1.0, *, delta: float = 1e6, demean: bool = True) -> RlsResult:
    """Recursive least-squares AR(p) estimate with forgetting factor ``lam`` (Book §1.4.1).

    ``sigma2`` is the running (exponentially weighted) one-step prediction-error variance. With lam = 1 the final
    estimate equals batch least squares (:func:`fogbook.timeseries.fit_ar` with method="ls") up to the prior's
    weight (the prior does not depend on the unit of x).

    Parameters
    ----------
    x : (n,) array_like
        The record.
    p : int
        The AR order.
    lam : float
        Forgetting factor, > 0 (1: none).
    delta : float
        Initial covariance delta / Var(x) * I, a prior at theta = 0 worth 1/delta samples.
    demean : bool
        Remove the mean first.

    Returns
    -------
    RlsResult
        The estimate history.

    Raises
    ------
    ValueError
        If ``lam`` is not positive or the record is too short for the order.
    """
    x = as_array(x, "x", ndim=1, min_len=10)
    p = check_int(p, "p", minimum=1)
    lam = check_in_range(lam, "lam", 0.0, 1.0)
    if lam == 0.0:
        raise ValueError("lam must be > 0")
    if x.size < 2 * p + 10:
        raise ValueError(f"order p={p} cannot be supported by {x.size} samples (need >= {2 * p + 10})")
    delta = check_positive(delta, "delta")
    return _recursive_fit(x - x.mean() if demean else x, p, 0, lam, delta)


def rls_arma(x, p: int, q: int, lam: float = 1.0, *, delta: float = 1e6, demean: bool = True,
             method: str = "rpem", theta0=None) -> RlsResult:
    """Recursive ARMA(p, q) estimate with forgetting factor (Book §1.4.1).

    The regressor h_t holds x_{t-1..t-p} and the last q residuals. ``method="els"``
    (extended least squares) runs RLS on h_t directly; it is simple but converges
    badly when the AR and MA polynomials nearly cancel, which is typical of a
    slow drift under white noise. ``method="rpem"`` (recursive prediction error,
    the default) runs the same recursion on the prediction-error gradient
    psi_t = h_t - sum_j theta_j psi_{t-j} (h filtered by 1/C(z)) and keeps C(z)
    invertible; it converges to the batch conditional-sum-of-squares estimate.
    Near pole-zero cancellation the criterion is flat around theta = 0, so start
    from ``theta0`` = [phi, theta] of a short batch fit (a warm start, rpem only).

    Parameters
    ----------
    x : (n,) array_like
        The record.
    p, q : int
        The orders, p + q >= 1.
    lam : float
        Forgetting factor, > 0 (1: none).
    delta : float
        Initial covariance delta / Var(x) * I, a prior at theta = 0 worth 1/delta samples.
    demean : bool
        Remove the mean first.
    method : {"rpem", "els"}
        The recursion (see above).
    theta0 : array_like, optional
        Warm start [phi, theta] (rpem only).

    Returns
    -------
    RlsResult
        The estimate history.

    Raises
    ------
    ValueError
        If p + q < 1, ``lam`` is not positive, the record is too short, or ``theta0`` has the wrong length.
    """
    x = as_array(x, "x", ndim=1, min_len=10)
    p = check_int(p, "p", minimum=0)
    q = check_int(q, "q", minimum=0)
    if p + q == 0:
        raise ValueError("p + q must be >= 1")
    lam = check_in_range(lam, "lam", 0.0, 1.0)
    if lam == 0.0:
        raise ValueError("lam must be > 0")
    if x.size < 2 * (p + q) + 10:
        raise ValueError(f"order (p={p}, q={q}) cannot be supported by {x.size} samples")
    delta = check_positive(delta, "delta")
    check_choice(method, "method", ("rpem", "els"))
    x = x - x.mean() if demean else x
    if method == "els":
        return _recursive_fit(x, p, q, lam, delta)
    if theta0 is not None:
        theta0 = as_array(theta0, "theta0", ndim=1)
        if theta0.size != p + q:
            raise ValueError(f"theta0 must hold p + q = {p + q} values, got {theta0.size}")
    return _recursive_fit(x, p, q, lam, delta, rpem=True, theta0=theta0)


def _roots_outside_rows(c: np.ndarray) -> np.ndarray:
    """Row-wise :func:`_roots_outside` of 1 + c_1 z + ... + c_q z^q for a (R, q) array of coefficients."""
    if c.shape[1] == 1:
        return np.abs(c[:, 0]) < 1.0
    comp = np.zeros((c.shape[0], c.shape[1], c.shape[1]))   # reciprocal roots = eigenvalues of the companion matrix
    comp[:, 0, :] = -c
    comp[:, 1:, :-1] = np.eye(c.shape[1] - 1)
    return np.all(np.abs(np.linalg.eigvals(comp)) < 1.0, axis=1)


def rls_arma_final(records, p: int, q: int, lam: float = 1.0, *, delta: float = 1e6, demean: bool = True,
                   method: str = "rpem", theta0=None) -> np.ndarray:
    """Final recursive ARMA(p, q) estimate of each of several records, in one vectorised recursion.

    The same recursion as :func:`rls_arma`, run on all rows at once so that an ensemble of records costs about as
    much as one; each row equals ``rls_arma(row, ...).final`` up to floating-point round-off.

    Parameters
    ----------
    records : (R, n) array_like
        One record per row, n >= 10.
    p, q : int
        The orders, p + q >= 1.
    lam : float
        Forgetting factor, > 0 (1: none).
    delta : float
        Initial covariance delta / Var(x) * I, a prior at theta = 0 worth 1/delta samples.
    demean : bool
        Remove the mean first.
    method : {"rpem", "els"}
        The recursion.
    theta0 : array_like, optional
        None, one start for all rows or one per row (rpem only).

    Returns
    -------
    numpy.ndarray
        (R, p + q) final ``[phi, theta]`` of each row.

    Raises
    ------
    ValueError
        For a bad ``records`` array, p + q < 1, ``lam`` not positive, too few samples, or ``theta0`` with
        method "els".
    """
    x = np.asarray(records, dtype=float)
    if x.ndim != 2 or x.shape[0] < 1 or x.shape[1] < 10 or not np.all(np.isfinite(x)):
        raise ValueError(f"records must be a finite (R, n) array with n >= 10, got shape {x.shape}")
    p = check_int(p, "p", minimum=0)
    q = check_int(q, "q", minimum=0)
    if p + q == 0:
        raise ValueError("p + q must be >= 1")
    lam = check_in_range(lam, "lam", 0.0, 1.0)
    if lam == 0.0:
        raise ValueError("lam must be > 0")
    if x.shape[1] < 2 * (p + q) + 10:
        raise ValueError(f"order (p={p}, q={q}) cannot be supported by {x.shape[1]} samples")
    delta = check_positive(delta, "delta")
    check_choice(method, "method", ("rpem", "els"))
    rpem = method == "rpem" and q > 0
    if demean:
        x = x - x.mean(axis=1, keepdims=True)
    n_rec, d = x.shape[0], p + q
    theta = np.zeros((n_rec, d))
    if theta0 is not None:
        if method != "rpem":
            raise ValueError("theta0 is a warm start for method='rpem' only")
        theta = np.array(np.broadcast_to(np.asarray(theta0, dtype=float), (n_rec, d)))
    tiny = np.finfo(float).tiny
    P = np.eye(d)[None, :, :] * (delta / np.maximum(np.var(x, axis=1), tiny))[:, None, None]
    e_hist = np.zeros((n_rec, q))
    psi_hist = np.zeros((n_rec, q, d))
    for t in range(p, x.shape[1]):
        h = np.concatenate([x[:, t - p:t][:, ::-1], e_hist], axis=1)
        psi = h - np.einsum("rj,rjd->rd", theta[:, p:], psi_hist) if rpem else h
        err = x[:, t] - np.einsum("rd,rd->r", h, theta)
        Ppsi = np.einsum("rij,rj->ri", P, psi)
        k = Ppsi / (lam + np.einsum("rd,rd->r", psi, Ppsi))[:, None]
        new = theta + k * err[:, None]
        if rpem:
            bad = ~_roots_outside_rows(new[:, p:])
            new[bad, p:] = theta[bad, p:]   # keep the MA part invertible (projection)
        theta = new
        P = (P - k[:, :, None] * Ppsi[:, None, :]) / lam
        P = 0.5 * (P + np.swapaxes(P, 1, 2))
        if q:
            post = x[:, t] - np.einsum("rd,rd->r", h, theta)
            e_hist = np.concatenate([post[:, None], e_hist[:, :-1]], axis=1)
            if rpem:
                psi_hist = np.concatenate([psi[:, None, :], psi_hist[:, :-1]], axis=1)
    return theta


# ----------------------------------------------------------------------------- AR + noise model
@dataclass(frozen=True)
class ArNoiseModel:
    """AR(p) signal plus white noise: s_t = sum phi_i s_{t-i} + w_t, z_t = s_t + v_t.

    Attributes
    ----------
    ar : numpy.ndarray
        [phi_1..phi_p].
    q : float
        Var(w).
    r : float
        Var(v).
    signal_var : float
        Var(s).
    """

    ar: np.ndarray
    q: float
    r: float
    signal_var: float


def _ar_autocov(ar: np.ndarray, q: float, nlags: int) -> np.ndarray:

    return arma_acf(ar, [], q, nlags)


def _ar_from_reflections(kappa: np.ndarray) -> np.ndarray:
    """Levinson step-up: reflection coefficients in (-1, 1) -> stationary AR coefficients."""
    phi = np.zeros(0)
    for k in kappa:
        phi = np.concatenate([phi - k * phi[::-1], [k]])
    return phi


def _ar_from_reflections_jac(kappa: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Step-up with its Jacobian: (phi, d phi / d kappa of shape (p, p)).

    phi^(m)_i = phi^(m-1)_i - kappa_m phi^(m-1)_{m-i} (i < m), phi^(m)_m = kappa_m, differentiated
    along the recursion.
    """
    p = kappa.size
    phi = np.zeros(0)
    jac = np.zeros((0, p))
    for m, k in enumerate(kappa):
        step = np.zeros((m + 1, p))
        step[:m] = jac - k * jac[::-1]
        step[:m, m] = -phi[::-1]
        step[m, m] = 1.0
        phi = np.concatenate([phi - k * phi[::-1], [k]])
        jac = step
    return phi, jac


def _reflections_from_ar(phi: np.ndarray) -> np.ndarray:
    """Levinson step-down (inverse of :func:`_ar_from_reflections`)."""
    phi = phi.copy()
    kappa = np.zeros(phi.size)
    for m in range(phi.size, 0, -1):
        k = phi[m - 1]
        kappa[m - 1] = k
        if m > 1:
            phi = (phi[: m - 1] + k * phi[: m - 1][::-1]) / (1.0 - k * k)
    return kappa


@dataclass(frozen=True)
class _Whittle:
    """Whittle criterion of the AR(p)-plus-white spectrum on a unit-variance record's periodogram.

    Parameters theta = [atanh(kappa_1..kappa_p), ln q, ln r]; the spectrum at w_k is
    f_k = q g_k + r with g_k = 1 / |A(e^{-i w_k})|^2, A(z) = 1 - sum phi_j z^j, and the
    criterion L = mean_k [ln f_k + I_k / f_k] (the negative Whittle log-likelihood over K).
    theta is kept in a box: |kappa_i| <= 1 - 1e-10 (a pole closer to the unit circle is a random
    walk over any record, and the bound keeps phi stationary in floating point) and
    -60 <= ln q, ln r <= 5 (variances of a unit-variance record).
    """

    periodogram: np.ndarray  # I_k at w_k = 2 pi k / n, k = 1..(n-1)//2
    basis: np.ndarray  # e^{-i w_k j}, shape (K, p)
    kappa_margin: ClassVar[float] = 1e-10
    log_var_bounds: ClassVar[tuple[float, float]] = (-60.0, 5.0)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds of theta."""
        p = self.basis.shape[1]
        t = math.atanh(1.0 - self.kappa_margin)
        lo, hi = self.log_var_bounds
        return np.r_[np.full(p, -t), lo, lo], np.r_[np.full(p, t), hi, hi]

    def _spectrum(self, theta: np.ndarray) -> tuple:
        """(kappa, d phi/d kappa, A_k, g_k, q, r, f_k) at theta."""
        p = self.basis.shape[1]
        kappa = np.tanh(theta[:p])
        phi, jac = _ar_from_reflections_jac(kappa)
        A = 1.0 - self.basis @ phi
        g = 1.0 / (A.real**2 + A.imag**2)
        q, r = math.exp(theta[p]), math.exp(theta[p + 1])
        return kappa, jac, A, g, q, r, q * g + r

    def value(self, theta: np.ndarray) -> float:
        """L(theta)."""
        f = self._spectrum(theta)[-1]
        return float(np.mean(np.log(f) + self.periodogram / f))

    def scoring_terms(self, theta: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """(L, gradient, Fisher information) at theta.

        With D_kj = d ln f_k / d theta_j: gradient = mean_k (1 - I_k/f_k) D_k and Fisher
        information = mean_k D_k D_k' (E I_k = f_k, Var I_k = f_k^2). The AR columns use
        d g_k / d phi_j = 2 g_k^2 Re(conj(A_k) e^{-i w_k j}), d phi / d kappa from the step-up
        recursion and d kappa / d theta = 1 - kappa^2.
        """
        p = self.basis.shape[1]
        kappa, jac, A, g, q, r, f = self._spectrum(theta)
        D = np.empty((f.size, p + 2))
        D[:, :p] = (((2.0 * q * g * g / f)[:, None] * (np.conj(A)[:, None] * self.basis).real) @ jac) \
            * (1.0 - kappa**2)
        D[:, p] = q * g / f
        D[:, p + 1] = r / f
        u = self.periodogram / f
        return float(np.mean(np.log(f) + u)), (1.0 - u) @ D / f.size, D.T @ D / f.size

    def start(self, phi: np.ndarray) -> np.ndarray:
        """Starting theta for a given stationary phi: q and r by least squares of I_k on [g_k, 1],
        each floored at 5 % of the mean periodogram (a start on the q = 0 or r = 0 edge stalls)."""
        A = 1.0 - self.basis @ phi
        g = 1.0 / (A.real**2 + A.imag**2)
        qr = np.linalg.lstsq(np.column_stack([g, np.ones_like(g)]), self.periodogram, rcond=None)[0]
        kappa = np.clip(_reflections_from_ar(phi), -0.999, 0.999)
        floor = 0.05 * float(np.mean(self.periodogram))
        return np.concatenate([np.arctanh(kappa), np.log(np.maximum(qr, floor))])


def _fisher_scoring(crit: _Whittle, theta: np.ndarray, *, max_iter: int = 100) -> tuple[np.ndarray, float]:
    """Minimise the Whittle criterion by Fisher scoring with Levenberg-Marquardt damping.

    Each step solves (F + mu diag F) delta = -grad (F the Fisher information), projected onto the
    box; a step that lowers the criterion is taken and mu divided by 3, otherwise mu is multiplied
    by 4 (the damping turns scoring into scaled gradient descent along the flat ridges of a
    near-white record). Stops when a step gains less than 1e-7 in log-likelihood (K times the
    criterion), far below any statistically meaningful change, or when mu exceeds 1e10.
    """
    lo, hi = crit.bounds
    theta = np.clip(theta, lo, hi)
    val, grad, fisher = crit.scoring_terms(theta)
    K = crit.periodogram.size
    mu = 1e-3
    for _ in range(max_iter):
        scale = np.diag(fisher) + 1e-12 * float(np.trace(fisher))
        new = np.clip(theta - np.linalg.solve(fisher + mu * np.diag(scale), grad), lo, hi)
        new_val = crit.value(new)
        if new_val < val:
            gain = K * (val - new_val)
            theta = new
            val, grad, fisher = crit.scoring_terms(theta)
            mu /= 3.0
            if gain < 1e-7:
                break
        else:
            mu *= 4.0
            if mu > 1e10:
                break
    return theta, val


def _starting_ar(d: np.ndarray, p: int) -> list[np.ndarray]:
    """Candidate AR starts (all stationary).

    Yule-Walker AR(p); the modified Yule-Walker estimate of the ARMA(p, p) that AR(p) plus white
    noise is (gamma_k = sum_i phi_i gamma_{k-i} for k = p+1..2p involves lags >= 1 only, which the
    white part does not enter), when stationary; and slow drifts kappa_1 = 1 - c/n, c = 100, 10, 1
    (correlation times of 1 %, 10 % and 100 % of the record), which a white-dominated record's
    moment estimates miss.
    """
    n = d.size
    starts = [fit_ar(d, p, "yule_walker").ar]
    for frac in (100.0, 10.0, 1.0):
        kappa = np.zeros(p)
        kappa[0] = 1.0 - frac / n
        starts.append(_ar_from_reflections(kappa))
    c = np.fft.irfft(np.abs(np.fft.rfft(d, 2 * n)) ** 2)[: 2 * p + 1] / n  # biased autocovariance
    k = np.arange(p + 1, 2 * p + 1)
    try:
        phi = np.linalg.solve(c[np.abs(np.subtract.outer(k, np.arange(1, p + 1)))], c[k])
    except np.linalg.LinAlgError:  # singular (e.g. c_1 = 0 for p = 1): no modified Yule-Walker start
        return starts
    if np.all(np.abs(_reflections_from_ar(phi)) < 1.0):
        starts.insert(1, phi)
    return starts


def fit_ar_plus_noise(z, p: int = 2) -> ArNoiseModel:
    """Identify an AR(p)-plus-white-noise model of a record by Whittle likelihood (Book §1.4.2).

    The periodogram I_k = ``|sum_t z_t e^{-i w_k t}|^2`` / n at the Fourier frequencies
    w_k = 2 pi k / n, k = 1..(n-1)//2, has mean f(w) = q / ``|A(e^{-iw})|^2`` + r, the AR
    spectrum of s plus the flat spectrum of v. The Whittle criterion
    mean_k [ln f(w_k) + I_k / f(w_k)] is minimised over the reflection coefficients
    (tanh-mapped, so the AR part is always stationary; kept within 1e-10 of +-1) and
    ln q, ln r by Fisher scoring (exact gradient and information), on the record scaled
    to unit variance. Because the criterion can have several local minima (a near-white
    record is explained about equally well by a fast or a slow AR part), it is started from
    several AR polynomials (Yule-Walker, the modified Yule-Walker estimate of the equivalent
    ARMA(p, p), and slow drifts with correlation times of 1 %, 10 % and 100 % of the record)
    with q and r from least squares of the periodogram on [1/|A|^2, 1], and the lowest
    minimum is kept. Var(s) = q / prod(1 - kappa_i^2) (Levinson). O(n log n) for the
    periodogram, then O(n p^2) per iteration.

    A near-white record (little low-frequency excess) leaves the split between q and r
    poorly determined; a record dominated by a drift with a correlation time longer than the
    record gives phi close to 1 and a large Var(s).

    Parameters
    ----------
    z : (n,) array_like
        The record.
    p : int
        The AR order.

    Returns
    -------
    ArNoiseModel
        The identified model.

    Raises
    ------
    ValueError
        When the record cannot support the model (too short or constant).
    """

    z = as_array(z, "z", ndim=1, min_len=10)
    p = check_int(p, "p", minimum=1)
    if z.size < 10 * p + 50:
        raise ValueError(f"order p={p} cannot be supported by {z.size} samples (need >= {10 * p + 50})")
    d = z - z.mean()
    scale = float(np.std(d))
    if scale == 0.0:
        raise ValueError("z is constant: there is no random error to model")
    d = d / scale
    n = d.size
    k = np.arange(1, (n - 1) // 2 + 1)
    crit = _Whittle(np.abs(np.fft.rfft(d)[k]) ** 2 / n,
                    np.exp(-1j * np.outer(2.0 * np.pi * k / n, np.arange(1, p + 1))))
    fits = [_fisher_scoring(crit, crit.start(phi0)) for phi0 in _starting_ar(d, p)]
    theta = min(fits, key=lambda fit: fit[1])[0]
    qv, r = math.exp(theta[p]) * scale**2, math.exp(theta[p + 1]) * scale**2
    return ArNoiseModel(_ar_from_reflections(np.tanh(theta[:p])), qv, r,
                        float(qv * np.prod(np.cosh(theta[:p]) ** 2)))


def ar1_noise_from_arma11(phi: float, theta: float, sigma2: float) -> ArNoiseModel:
    """AR(1)-plus-white-noise model equivalent to an ARMA(1,1) fit (Book §1.4.1 -> §1.4.2).

    z = s + v with s_t = phi s_{t-1} + w_t gives (1 - phi B) z_t = w_t + v_t - phi v_{t-1},
    an MA(1) with lag-0/1 autocovariances q + r(1 + phi^2) and -phi r; the ARMA(1,1)
    (1 - phi B) z = (1 + theta B) e has sigma2 (1 + theta^2) and theta sigma2. So
    r = -theta sigma2 / phi and q = sigma2 (1 + theta^2) - r (1 + phi^2). This turns an
    online ARMA(1,1) estimate (:func:`rls_arma`) into the Kalman filter's model.
    Raises ``ValueError`` when the ARMA(1,1) has no such split (r <= 0 or q <= 0).

    Parameters
    ----------
    phi, theta : float
        The ARMA(1,1) coefficients.
    sigma2 : float
        Its innovation variance.

    Returns
    -------
    ArNoiseModel
        The equivalent AR(1)-plus-noise model.

    Raises
    ------
    ValueError
        When phi is zero or the ARMA(1,1) has no such split (r <= 0 or q <= 0).
    """
    phi = check_in_range(phi, "phi", -1.0, 1.0, inclusive=False)
    theta = float(theta)
    sigma2 = check_positive(sigma2, "sigma2")
    if phi == 0.0:
        raise ValueError("phi must be nonzero for an AR(1)-plus-noise split")
    r = -theta * sigma2 / phi
    q = sigma2 * (1.0 + theta**2) - r * (1.0 + phi**2)
    if r <= 0 or q <= 0:
        raise ValueError(f"ARMA(1,1) (phi={phi:.4g}, theta={theta:.4g}) has no AR(1)-plus-white-noise split")
    return ArNoiseModel(np.array([phi]), float(q), float(r), float(q / (1.0 - phi**2)))


def arma11_from_ar1_noise(phi: float, q: float, r: float) -> tuple[float, float]:
    """The ARMA(1,1) ``(theta, sigma2)`` of an AR(1) signal plus white noise (inverse of
    :func:`ar1_noise_from_arma11`; Book §1.3.4 -> §1.4.2).

    Matching the lag-0 and lag-1 autocovariances of the MA(1) part,
    gamma0 = q + r (1 + phi^2) = sigma2 (1 + theta^2) and gamma1 = -phi r = theta sigma2,
    gives theta / (1 + theta^2) = rho = gamma1 / gamma0; the invertible root is
    theta = (1 - sqrt(1 - 4 rho^2)) / (2 rho) (|theta| < 1) and sigma2 = gamma1 / theta
    (sigma2 = gamma0 when rho = 0). For a first-order Markov drift sampled every dt,
    phi = exp(-dt / T_c) and q = sigma_M^2 (1 - phi^2); white noise of ARW N gives
    r = N^2 / dt (Book eq. 1-3, 1-4).

    Parameters
    ----------
    phi : float
        The AR(1) coefficient.
    q : float
        Var(w) of the AR part.
    r : float
        Var(v) of the white part, finite and >= 0.

    Returns
    -------
    theta, sigma2 : float
        The ARMA(1,1) MA coefficient and innovation variance.

    Raises
    ------
    ValueError
        If ``r`` is negative or not finite.
    """
    phi = check_in_range(phi, "phi", -1.0, 1.0, inclusive=False)
    q = check_positive(q, "q")
    if isinstance(r, bool) or not isinstance(r, (int, float, np.floating)) or not math.isfinite(r) or r < 0:
        raise ValueError(f"r must be a finite number >= 0 (variance of the white part), got {r!r}")
    g0 = q + r * (1.0 + phi**2)
    g1 = -phi * r
    rho = g1 / g0
    if rho == 0.0:
        return 0.0, float(g0)
    theta = (1.0 - math.sqrt(1.0 - 4.0 * rho**2)) / (2.0 * rho)
    return float(theta), float(g1 / theta)


def ar_state_space(ar, q: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Companion form of AR(p): F (p,p), H (1,p) = [1,0..0], Q (p,p) with q at [0,0].

    Parameters
    ----------
    ar : array_like
        [phi_1..phi_p].
    q : float
        Var(w).

    Returns
    -------
    F, H, Q : numpy.ndarray
        The state-space matrices.
    """
    ar = as_array(ar, "ar", ndim=1, min_len=1)
    q = check_positive(q, "q")
    p = ar.size
    F = np.zeros((p, p))
    F[0] = ar
    F[1:, :-1] = np.eye(p - 1)
    H = np.zeros((1, p))
    H[0, 0] = 1.0
    Q = np.zeros((p, p))
    Q[0, 0] = q
    return F, H, Q


@dataclass(frozen=True)
class SteadyState:
    """Steady-state Kalman filter of an :class:`ArNoiseModel`.

    Attributes
    ----------
    P_prior, P_post : (p, p) numpy.ndarray
        Steady covariances.
    K : (p,) numpy.ndarray
        The gain.
    error_var : float
        P_post[0,0].
    filtered_var : float
        Var(s) - error_var (variance of the filtered output).
    raw_var : float
        Var(s) + r.
    variance_ratio : float
        filtered_var / raw_var.
    dc_gain : float
        e1' (I - (I - K H) F)^-1 K, the filter's gain for a constant (or very slow) input: below 1, the filter
        shrinks slow errors -- and slow true rates -- by it.
    """

    P_prior: np.ndarray
    P_post: np.ndarray
    K: np.ndarray
    error_var: float
    filtered_var: float
    raw_var: float
    variance_ratio: float
    dc_gain: float


def steady_state(model: ArNoiseModel, *, tol: float = 1e-14, max_iter: int = 100000) -> SteadyState:
    """Iterate the Riccati recursion P <- F (P - P H'(H P H' + r)^-1 H P) F' + Q to convergence.

    By orthogonality of the optimal estimate and its error, Var(s_hat) =
    Var(s) - P_post[0,0].

    Parameters
    ----------
    model : ArNoiseModel
        The filter's model.
    tol : float
        Convergence tolerance of P.
    max_iter : int
        Iterations allowed.

    Returns
    -------
    SteadyState
        The steady-state filter.

    Raises
    ------
    ValueError
        If the recursion does not converge.
    """
    F, H, Q = ar_state_space(model.ar, model.q)
    p = F.shape[0]
    P = np.eye(p) * model.signal_var
    for _ in range(max_iter):
        S = P[0, 0] + model.r
        post = P - np.outer(P[:, 0], P[0, :]) / S
        new = F @ post @ F.T + Q
        if np.max(np.abs(new - P)) <= tol * max(model.signal_var, model.r):
            P = new
            break
        P = new
    else:
        raise ValueError("Riccati recursion did not converge")
    S = P[0, 0] + model.r
    K = P[:, 0] / S
    post = P - np.outer(P[:, 0], P[0, :]) / S
    err = float(post[0, 0])
    filt = model.signal_var - err
    raw = model.signal_var + model.r
    A = (np.eye(p) - np.outer(K, H[0])) @ F
    dc = float(np.linalg.solve(np.eye(p) - A, K)[0])
    return SteadyState(P, post, K, err, filt, raw, filt / raw, dc)


@dataclass(frozen=True)
class KalmanDenoise:
    """Filtered record.

    Attributes
    ----------
    filtered : (n,) numpy.ndarray
        Estimate of s_t (mean added back).
    std : (n,) numpy.ndarray
        Its sigma.
    model : ArNoiseModel
        The filter's model.
    steady : SteadyState
        Its steady state.
    """

    filtered: np.ndarray
    std: np.ndarray
    model: ArNoiseModel
    steady: SteadyState


def kalman_denoise(z, model: ArNoiseModel | None = None, p: int = 2, *, mean: float | None = None) -> KalmanDenoise:
    """Real-time Kalman filter of a gyro record with the AR-plus-noise model (Book §1.4.2).

    Uses :func:`fogbook.filters.run_linear` (filterpy underneath, Joseph update),
    one predict + update per sample, started from the stationary prior. ``mean`` is
    removed before and added back after: ``None`` takes the whole-record mean (not
    causal), a number keeps the filter causal. ``model`` defaults to
    :func:`fit_ar_plus_noise` (z, p). The filter keeps the AR state s (the drift) and
    removes the white part.

    Parameters
    ----------
    z : (n,) array_like
        The record.
    model : ArNoiseModel, optional
        Default :func:`fit_ar_plus_noise` (z, p).
    p : int
        AR order of the default model.
    mean : float, optional
        Removed before and added back after: None takes the whole-record mean (not causal), a number keeps the
        filter causal.

    Returns
    -------
    KalmanDenoise
        The filtered record.
    """

    z = as_array(z, "z", ndim=1, min_len=10)
    if model is None:
        model = fit_ar_plus_noise(z, p)
    F, H, Q = ar_state_space(model.ar, model.q)
    pdim = F.shape[0]
    gam = _ar_autocov(model.ar, model.q, pdim)
    P0 = gam[np.abs(np.subtract.outer(np.arange(pdim), np.arange(pdim)))]
    mu = _offset(z, mean)
    run = run_linear(F, H, Q, np.array([[model.r]]), np.zeros(pdim), P0, z - mu)
    return KalmanDenoise(run.x[:, 0] + mu, np.sqrt(run.P[:, 0, 0]), model, steady_state(model))


def _offset(z: np.ndarray, mean: float | None) -> float:
    """The value removed before and added back after filtering (``None``: the record mean)."""
    if mean is None:
        return float(z.mean())
    if isinstance(mean, bool) or not isinstance(mean, (int, float, np.floating, np.integer)) \
            or not math.isfinite(mean):
        raise ValueError(f"mean must be None or a finite number (rad/s), got {mean!r}")
    return float(mean)


def steady_state_denoise(z, model: ArNoiseModel, *, mean: float | None = None) -> np.ndarray:
    """The same filter with its steady-state gain, as one linear recursive filter (fast).

    x+_t = (I - K H) F x+_{t-1} + K z_t, output e1' x+_t: run by ``scipy.signal.lfilter``
    on its transfer function, so long records filter in milliseconds; agrees with
    :func:`kalman_denoise` once the time-varying gain has converged. ``mean`` as in
    :func:`kalman_denoise`: ``None`` subtracts the whole-record mean (not causal);
    ``mean=0.0`` filters the record as it comes, so its slow content (drift, bias, Earth
    rate) comes out scaled by the DC gain.

    Parameters
    ----------
    z : (n,) array_like
        The record.
    model : ArNoiseModel
        The filter's model.
    mean : float, optional
        Removed before and added back after: None takes the whole-record mean (not causal), a number keeps the
        filter causal.

    Returns
    -------
    numpy.ndarray
        (n,) the filtered record.
    """

    z = as_array(z, "z", ndim=1, min_len=2)
    ss = steady_state(model)
    F, H, _ = ar_state_space(model.ar, model.q)
    A = (np.eye(F.shape[0]) - np.outer(ss.K, H[0])) @ F
    num, den = ss2tf(A, ss.K[:, None], (H[0] @ A)[None, :], np.array([[ss.K[0]]]))
    mu = _offset(z, mean)
    return lfilter(num[0], den, z - mu) + mu


# ----------------------------------------------------------------------------- applications (§1.5)
@dataclass(frozen=True)
class PrecisionSummary:
    """Std and Allan-identified N and B of a record before and after filtering (rate units).

    Attributes
    ----------
    std_raw, std_filtered : float
        Standard deviations.
    arw_raw, arw_filtered : float
        N (rate unit times sqrt(s)).
    bias_instability_raw, bias_instability_filtered : float
        B.
    """

    std_raw: float
    std_filtered: float
    arw_raw: float
    arw_filtered: float
    bias_instability_raw: float
    bias_instability_filtered: float


def precision_summary(raw, filtered, fs: float) -> PrecisionSummary:
    """Book §1.5.1: gyro precision before and after filtering.

    N is read from the overlapping Allan deviation at the largest tau <= 1 s
    scaled by sqrt(tau) (its white-noise asymptote), B as the Allan minimum / 0.664.

    Parameters
    ----------
    raw, filtered : (n,) array_like
        The record before and after filtering.
    fs : float
        Sampling rate (Hz).

    Returns
    -------
    PrecisionSummary
        The two sets of figures.

    Raises
    ------
    ValueError
        If the two records differ in length.
    """

    raw = as_array(raw, "raw", ndim=1, min_len=16)
    filtered = as_array(filtered, "filtered", ndim=1, min_len=16)
    fs = check_positive(fs, "fs")
    if raw.size != filtered.size:
        raise ValueError("raw and filtered must have the same length")

    def terms(x):
        r = allan_deviation(x, fs)
        i = int(np.searchsorted(r.taus, 1.0, side="right")) - 1
        i = max(i, 0)
        return float(r.adev[i] * math.sqrt(r.taus[i])), float(r.adev.min() / BIAS_INSTABILITY_FACTOR)

    (nr, br), (nf, bf) = terms(raw), terms(filtered)
    return PrecisionSummary(float(raw.std()), float(filtered.std()), nr, nf, br, bf)


def alignment_heading_errors(east_gyro_error, fs: float, align_time: float, lat: float) -> np.ndarray:
    """Book §1.5.2 (toy model): coarse-alignment heading errors from consecutive windows.

    Each window of ``align_time`` seconds is one static analytic coarse alignment;
    its heading error is the window-mean east-equivalent gyro error over the
    horizontal Earth rate, delta_psi = eps_E / (omega_ie cos L) (rad). Returns one
    value per whole window. The input is the gyro *error* alone, so a filter that scales
    its input looks better here than it is: judge a filter with
    :func:`fogbook.alignment.coarse_align` on outputs that include the Earth rate.

    Parameters
    ----------
    east_gyro_error : (n,) array_like
        The east-equivalent gyro error (rad/s).
    fs : float
        Sampling rate (Hz).
    align_time : float
        Window length (s).
    lat : float
        Latitude (rad).

    Returns
    -------
    numpy.ndarray
        One heading error (rad) per whole window.

    Raises
    ------
    ValueError
        If a window holds no sample.
    """
    e = as_array(east_gyro_error, "east_gyro_error", ndim=1, min_len=2)
    fs = check_positive(fs, "fs")
    align_time = check_positive(align_time, "align_time")
    lat = check_in_range(lat, "lat", -math.pi / 2 + 1e-6, math.pi / 2 - 1e-6)
    k = int(round(align_time * fs))
    if k < 1 or e.size < k:
        raise ValueError(f"align_time {align_time} s needs at least {max(k, 1)} samples, record has {e.size}")
    means = e[: e.size // k * k].reshape(-1, k).mean(axis=1)
    return means / (EARTH_RATE * math.cos(lat))


def schuler_position_error(gyro_error, fs: float, *, radius: float = earth.A, g: float = G0) -> np.ndarray:
    """Book §1.5.3 (toy model): single-channel Schuler-loop position error (m) from a gyro error.

    phi' = dv/R + eps, dv' = -g phi, dp' = dv, i.e. dp(s) = -g eps(s) / (s (s^2 + w_s^2)),
    w_s^2 = g/R, evaluated exactly for piecewise-constant rate samples as the
    convolution of the samples with the loop's pulse response (FFT, O(n log n)). A constant drift eps gives
    dp = -R eps (t - sin(w_s t)/w_s). (A toy: one horizontal channel, no Earth-rate coupling.)
    Returns dp at the end of each sample interval.

    Parameters
    ----------
    gyro_error : (n,) array_like
        Gyro error samples (rad/s).
    fs : float
        Sampling rate (Hz).
    radius : float
        Earth radius R (m).
    g : float
        Gravity (m/s^2).

    Returns
    -------
    numpy.ndarray
        (n,) dp (m).
    """

    e = as_array(gyro_error, "gyro_error", ndim=1, min_len=1)
    fs = check_positive(fs, "fs")
    radius = check_positive(radius, "radius")
    g = check_positive(g, "g")
    ws = math.sqrt(g / radius)
    t = np.arange(e.size + 1) / fs
    step = -(radius) * (t - np.sin(ws * t) / ws)  # response to a unit step of eps
    pulse = np.diff(step)  # response at t_{k+1} to a unit-rate sample over [t_0, t_1]
    return fftconvolve(e, pulse)[: e.size]
