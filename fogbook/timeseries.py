"""Time-series analysis of static FOG output: preprocessing, ACF/PACF, AR and ARMA models (Book §1.3).

The book models the random error left in a static FOG record (after removing
its mean and trend) as a stationary ARMA(n, m) process,

    x_t = phi_1 x_{t-1} + ... + phi_p x_{t-p} + e_t + theta_1 e_{t-1} + ... + theta_q e_{t-q},

with e_t white of variance sigma^2 (§1.3.2). Identification follows the classic
steps (§1.3.3): check the record is stationary and close to normal, look at the
sample autocorrelation (ACF) and partial autocorrelation (PACF) with their
confidence bands (an AR(p) has a PACF that cuts off after lag p, an MA(q) an ACF
that cuts off after lag q), estimate candidate models, choose the order by AIC or
BIC, and check that the residuals are white (Ljung-Box).

Estimators here:

* AR(p): Yule-Walker (Levinson-Durbin on the biased autocovariance), Burg
  (forward-backward lattice), least squares (conditional on the first p values).
* ARMA(p, q): Hannan-Rissanen (long-AR residuals, then one regression) refined by
  conditional sum of squares, minimising sum e_t^2 with e_t = 0 before the
  conditioning start, by ``scipy.optimize.least_squares``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import lfilter, lfiltic
from scipy.special import chdtrc, ndtri

from ._random import rng as _rng
from .validate import as_array, check_choice, check_in_range, check_int, check_positive

__all__ = [
    "Preprocessed", "preprocess", "remove_trend", "screen_outliers",
    "StationarityTest", "reverse_arrangements_test", "runs_test", "NormalityTest", "jarque_bera",
    "acf", "pacf", "acf_band", "ArmaModel", "fit_ar", "fit_arma", "OrderSelection", "select_order",
    "LjungBox", "ljung_box", "arma_acf", "arma_psd", "simulate_arma",
]


def _series(x, name: str = "x", min_len: int = 8) -> np.ndarray:
    return as_array(x, name, ndim=1, min_len=min_len)


# ----------------------------------------------------------------------------- preprocessing
def remove_trend(x, order: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Remove a polynomial trend of degree ``order`` (0: the mean) by least squares.

    Book §1.3.3: the ARMA model is fitted to the zero-mean, trend-free part of the static output.

    Parameters
    ----------
    x : (n,) array_like
        The series.
    order : int
        Degree of the trend.

    Returns
    -------
    residual, trend : numpy.ndarray
        x minus the trend, and the trend.
    """
    x = _series(x)
    order = check_int(order, "order", minimum=0)
    t = np.linspace(-1.0, 1.0, x.size)  # well-conditioned abscissa
    coef = np.polynomial.polynomial.polyfit(t, x, order)
    trend = np.polynomial.polynomial.polyval(t, coef)
    return x - trend, trend


def screen_outliers(x, k: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """Replace samples farther than ``k`` robust standard deviations from the median.

    The robust standard deviation is 1.4826 * MAD (equal to sigma for Gaussian data). Outliers are replaced by
    linear interpolation between their good neighbours.

    Parameters
    ----------
    x : (n,) array_like
        The series.
    k : float
        The threshold in robust standard deviations.

    Returns
    -------
    cleaned : numpy.ndarray
        The series with outliers replaced.
    outlier_mask : numpy.ndarray
        True at the replaced samples.
    """
    x = _series(x)
    k = check_positive(k, "k")
    med = np.median(x)
    s = 1.4826 * np.median(np.abs(x - med))
    bad = np.abs(x - med) > k * s if s > 0 else np.zeros(x.size, dtype=bool)
    out = x.copy()
    if np.any(bad) and not np.all(bad):
        idx = np.arange(x.size)
        out[bad] = np.interp(idx[bad], idx[~bad], x[~bad])
    return out, bad


@dataclass(frozen=True)
class StationarityTest:
    """Result of a nonparametric trend test on segment mean squares or values.

    Attributes
    ----------
    statistic : float
        The count (arrangements or runs).
    expected, std : float
        Its mean and standard deviation for a stationary record.
    z : float
        (statistic - expected) / std.
    p_value : float
        Two-sided p-value.
    stationary : bool
        Whether the test accepts stationarity at its level.
    name : str
        The test's name.
    """

    statistic: float
    expected: float
    std: float
    z: float
    p_value: float
    stationary: bool
    name: str


def _two_sided_p(z: float) -> float:
    return math.erfc(abs(z) / math.sqrt(2.0))


def reverse_arrangements_test(x, n_segments: int = 40, alpha: float = 0.05) -> StationarityTest:
    """Reverse-arrangements test of stationarity (Bendat & Piersol).

    The record is split into ``n_segments`` equal segments; A counts the pairs
    i < j with ms_i > ms_j of the segment mean squares. For a stationary record
    A has mean M(M-1)/4 and variance M(2M+5)(M-1)/72 (M segments); a trend in the
    mean square makes |z| large.

    Parameters
    ----------
    x : (n,) array_like
        The series.
    n_segments : int
        Number of equal segments.
    alpha : float
        Significance level.

    Returns
    -------
    StationarityTest
        The test.

    Raises
    ------
    ValueError
        If x has fewer than 2 samples per segment.
    """
    x = _series(x)
    M = check_int(n_segments, "n_segments", minimum=10)
    alpha = check_in_range(alpha, "alpha", 0.0, 1.0, inclusive=False)
    if x.size < 2 * M:
        raise ValueError(f"x needs at least {2 * M} samples for {M} segments, got {x.size}")
    seg = x[: x.size // M * M].reshape(M, -1)
    ms = np.mean((seg - x.mean()) ** 2, axis=1)
    A = float(np.sum(np.triu(ms[:, None] > ms[None, :], k=1)))
    mean = M * (M - 1) / 4.0
    std = math.sqrt(M * (2 * M + 5) * (M - 1) / 72.0)
    z = (A - mean) / std
    p = _two_sided_p(z)
    return StationarityTest(A, mean, std, z, p, p >= alpha, "reverse arrangements")


def runs_test(x, n_segments: int = 40, alpha: float = 0.05) -> StationarityTest:
    """Runs test on segment means above/below their median (Wald-Wolfowitz).

    For M segment means split evenly about the median the number of runs has mean
    M/2 + 1 and variance M(M-2)/(4(M-1)); too few runs indicate a slow drift.

    Parameters
    ----------
    x : (n,) array_like
        The series.
    n_segments : int
        Number of equal segments.
    alpha : float
        Significance level.

    Returns
    -------
    StationarityTest
        The test.

    Raises
    ------
    ValueError
        If x has fewer than 2 samples per segment.
    """
    x = _series(x)
    M = check_int(n_segments, "n_segments", minimum=10)
    alpha = check_in_range(alpha, "alpha", 0.0, 1.0, inclusive=False)
    if x.size < 2 * M:
        raise ValueError(f"x needs at least {2 * M} samples for {M} segments, got {x.size}")
    means = x[: x.size // M * M].reshape(M, -1).mean(axis=1)
    above = means > np.median(means)
    n1, n2 = int(above.sum()), int((~above).sum())
    runs = 1 + int(np.count_nonzero(above[1:] != above[:-1]))
    n = n1 + n2
    mean = 2.0 * n1 * n2 / n + 1.0
    var = 2.0 * n1 * n2 * (2.0 * n1 * n2 - n) / (n**2 * (n - 1))
    z = (runs - mean) / math.sqrt(var)
    p = _two_sided_p(z)
    return StationarityTest(float(runs), mean, math.sqrt(var), z, p, p >= alpha, "runs")


@dataclass(frozen=True)
class NormalityTest:
    """Jarque-Bera normality test.

    Attributes
    ----------
    skewness, excess_kurtosis : float
        The sample's S and K.
    statistic : float
        JB.
    p_value : float
        Its p-value.
    normal : bool
        Whether normality is accepted at the test's level.
    """

    skewness: float
    excess_kurtosis: float
    statistic: float
    p_value: float
    normal: bool


def jarque_bera(x, alpha: float = 0.05) -> NormalityTest:
    """Jarque-Bera test, JB = n/6 (S^2 + K^2/4), chi-square with 2 dof: p = exp(-JB/2).

    Parameters
    ----------
    x : (n,) array_like
        The series.
    alpha : float
        Significance level.

    Returns
    -------
    NormalityTest
        The test.

    Raises
    ------
    ValueError
        If x is constant.
    """
    x = _series(x)
    alpha = check_in_range(alpha, "alpha", 0.0, 1.0, inclusive=False)
    d = x - x.mean()
    m2 = np.mean(d**2)
    if m2 == 0:
        raise ValueError("x is constant; normality is undefined")
    s = float(np.mean(d**3) / m2**1.5)
    k = float(np.mean(d**4) / m2**2 - 3.0)
    jb = x.size / 6.0 * (s**2 + k**2 / 4.0)
    p = math.exp(-jb / 2.0)
    return NormalityTest(s, k, jb, p, p >= alpha)


@dataclass(frozen=True)
class Preprocessed:
    """Output of :func:`preprocess`: the model-ready series and what was removed.

    Attributes
    ----------
    x : numpy.ndarray
        The zero-mean, trend-free, outlier-screened series.
    trend : numpy.ndarray
        The removed trend.
    outliers : numpy.ndarray
        Mask of the replaced samples.
    stationarity : StationarityTest
        Reverse-arrangements test of the result.
    runs : StationarityTest
        Runs test of the result.
    normality : NormalityTest
        Jarque-Bera test of the result.
    """

    x: np.ndarray
    trend: np.ndarray
    outliers: np.ndarray
    stationarity: StationarityTest
    runs: StationarityTest
    normality: NormalityTest


def preprocess(x, trend_order: int = 1, outlier_k: float = 5.0, n_segments: int = 40) -> Preprocessed:
    """Book §1.3.3 preprocessing: outlier screening, trend removal, stationarity and normality checks.

    Parameters
    ----------
    x : (n,) array_like
        The series.
    trend_order : int
        Degree of the removed polynomial trend (0: the mean).
    outlier_k : float
        Robust standard deviations beyond which a sample is an outlier.
    n_segments : int
        Segments of the stationarity tests.

    Returns
    -------
    Preprocessed
        The series and the tests.
    """
    x = _series(x)
    clean, bad = screen_outliers(x, outlier_k)
    resid, trend = remove_trend(clean, trend_order)
    return Preprocessed(resid, trend, bad, reverse_arrangements_test(resid, n_segments),
                        runs_test(resid, n_segments), jarque_bera(resid))


# ----------------------------------------------------------------------------- ACF / PACF
def _autocov(x: np.ndarray, nlags: int) -> np.ndarray:
    """Biased autocovariance c_k = sum (x_t - m)(x_{t+k} - m) / n, k = 0..nlags, by FFT."""
    d = x - x.mean()
    nfft = 1 << int(math.ceil(math.log2(2 * x.size - 1)))
    f = np.fft.rfft(d, nfft)
    c = np.fft.irfft(f * np.conj(f), nfft)[: nlags + 1] / x.size
    return c


def acf(x, nlags: int = 40) -> np.ndarray:
    """Sample autocorrelation r_k = c_k / c_0, k = 0..nlags (biased, as in Box-Jenkins).

    Parameters
    ----------
    x : (n,) array_like
        The series.
    nlags : int
        Largest lag, < len(x).

    Returns
    -------
    numpy.ndarray
        (nlags + 1,) r_0..r_nlags.

    Raises
    ------
    ValueError
        If ``nlags`` is not below len(x).
    """
    x = _series(x)
    nlags = check_int(nlags, "nlags", minimum=1)
    if nlags >= x.size:
        raise ValueError(f"nlags must be < len(x) = {x.size}, got {nlags}")
    c = _autocov(x, nlags)
    return c / c[0]


def _levinson(r: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Durbin-Levinson on autocovariance r[0..order]: (phi, reflection coeffs, innovation variance)."""
    phi = np.zeros(order)
    refl = np.zeros(order)
    v = r[0]
    for k in range(order):
        a = (r[k + 1] - phi[:k] @ r[k:0:-1]) / v
        phi[:k] = phi[:k] - a * phi[:k][::-1]
        phi[k] = a
        refl[k] = a
        v *= 1.0 - a * a
    return phi, refl, float(v)


def pacf(x, nlags: int = 40) -> np.ndarray:
    """Sample partial autocorrelation (Durbin-Levinson on the biased ACF), lags 0..nlags.

    Parameters
    ----------
    x : (n,) array_like
        The series.
    nlags : int
        Largest lag.

    Returns
    -------
    numpy.ndarray
        (nlags + 1,) partial autocorrelations (1 at lag 0).
    """
    r = acf(x, nlags)
    _, refl, _ = _levinson(r, nlags)
    return np.concatenate([[1.0], refl])


def acf_band(n: int, nlags: int, confidence: float = 0.95, r=None) -> np.ndarray:
    """Half-width of the confidence band of the ACF/PACF under the white-noise null.

    Without ``r`` it is z / sqrt(n) for every lag (PACF, or ACF of white noise); with the sample ACF ``r`` it is
    Bartlett's z sqrt((1 + 2 sum_{j<k} r_j^2)/n) for the ACF at lag k (the band for an MA(k-1) null).

    Parameters
    ----------
    n : int
        Length of the series.
    nlags : int
        Largest lag.
    confidence : float
        Two-sided probability of the band.
    r : array_like, optional
        The sample ACF (for Bartlett's band).

    Returns
    -------
    numpy.ndarray
        (nlags + 1,) half-widths.
    """

    n = check_int(n, "n", minimum=2)
    nlags = check_int(nlags, "nlags", minimum=1)
    z = float(ndtri(0.5 + check_in_range(confidence, "confidence", 0.0, 1.0, inclusive=False) / 2.0))
    if r is None:
        return np.full(nlags + 1, z / math.sqrt(n))
    r = np.asarray(r, dtype=float)
    cum = np.concatenate([[0.0], np.cumsum(r[1:nlags] ** 2)])
    band = z * np.sqrt((1.0 + 2.0 * cum) / n)
    return np.concatenate([[0.0], band])


# ----------------------------------------------------------------------------- models
@dataclass(frozen=True)
class ArmaModel:
    """A fitted ARMA(p, q) model of a zero-mean series (Book §1.3.2).

    x_t = sum phi_i x_{t-i} + e_t + sum theta_j e_{t-j}.

    Attributes
    ----------
    ar : numpy.ndarray
        [phi_1..phi_p].
    ma : numpy.ndarray
        [theta_1..theta_q].
    sigma2 : float
        The variance of e_t.
    residuals : numpy.ndarray
        The fitted e_t over the conditioned sample.
    stderr : numpy.ndarray
        The asymptotic standard errors of [ar, ma] (nan when not available).
    n_obs : int
        Observations the likelihood is over.
    method : str
        How it was fitted.
    loglik : float
        The Gaussian (conditional) log-likelihood.
    aic, bic : float
        AIC = -2L + 2k and BIC = -2L + k ln n (k = p + q + 1 parameters).
    """

    ar: np.ndarray
    ma: np.ndarray
    sigma2: float
    residuals: np.ndarray
    stderr: np.ndarray
    n_obs: int
    method: str
    loglik: float
    aic: float
    bic: float

    @property
    def order(self) -> tuple[int, int]:
        """(p, q)."""
        return self.ar.size, self.ma.size

    @property
    def is_stationary(self) -> bool:
        """All roots of 1 - sum phi_i z^i outside the unit circle."""
        return _roots_outside(np.concatenate([[1.0], -self.ar]))

    @property
    def is_invertible(self) -> bool:
        """All roots of 1 + sum theta_j z^j outside the unit circle."""
        return _roots_outside(np.concatenate([[1.0], self.ma]))

    def variance(self) -> float:
        """Process variance gamma_0 implied by the model.

        Returns
        -------
        float
            gamma_0 (the series' unit squared).
        """
        return float(arma_acf(self.ar, self.ma, self.sigma2, 0)[0])


def _roots_outside(poly: np.ndarray) -> bool:
    if poly.size <= 1:
        return True
    return bool(np.all(np.abs(np.roots(poly[::-1])) > 1.0))


def _gaussian_criteria(rss: float, n: int, k: int) -> tuple[float, float, float, float]:
    sigma2 = rss / n
    ll = -0.5 * n * (math.log(2.0 * math.pi * sigma2) + 1.0)
    return sigma2, ll, -2.0 * ll + 2.0 * k, -2.0 * ll + k * math.log(n)


def _check_order(n: int, p: int, q: int) -> None:
    need = 2 * (p + q) + 10
    if n < need:
        raise ValueError(
            f"order (p={p}, q={q}) cannot be supported by {n} samples: need at least 2(p+q)+10 = {need} "
            "so that the residuals keep enough degrees of freedom")


def _lagged(x: np.ndarray, p: int, start: int) -> np.ndarray:
    """Matrix with columns x_{t-1}..x_{t-p} for t = start..n-1."""
    n = x.size
    return np.column_stack([x[start - i: n - i] for i in range(1, p + 1)]) if p else np.empty((n - start, 0))


def _burg(x: np.ndarray, p: int) -> tuple[np.ndarray, float]:
    f = x.copy()
    b = x.copy()
    phi = np.zeros(0)
    v = float(np.dot(x, x) / x.size)
    for k in range(p):
        ff, bb = f[k + 1:], b[k: x.size - 1]
        a = 2.0 * np.dot(ff, bb) / (np.dot(ff, ff) + np.dot(bb, bb))
        phi = np.concatenate([phi - a * phi[::-1], [a]])
        f_new = ff - a * bb
        b_new = bb - a * ff
        f[k + 1:] = f_new
        b[k + 1:] = b_new
        v *= 1.0 - a * a
    return phi, v


def fit_ar(x, p: int, method: str = "yule_walker", *, demean: bool = True) -> ArmaModel:
    """Fit an AR(p) model (Book §1.3.2).

    Standard errors are the asymptotic sqrt(diag(sigma2 Gamma_p^-1)/n).

    Parameters
    ----------
    x : (n,) array_like
        The series.
    p : int
        The order.
    method : {"yule_walker", "burg", "ls"}
        "yule_walker" (Levinson-Durbin on the biased autocovariance; sigma2 is its innovation variance),
        "burg" (lattice; sigma2 the Burg recursion value) or "ls" (ordinary least squares conditional on the
        first p samples).
    demean : bool
        Remove the mean first.

    Returns
    -------
    ArmaModel
        The fitted model.
    """
    x = _series(x)
    p = check_int(p, "p", minimum=1)
    check_choice(method, "method", ("yule_walker", "burg", "ls"))
    _check_order(x.size, p, 0)
    if demean:
        x = x - x.mean()
    if method == "yule_walker":
        c = _autocov(x, p)
        phi, _, sigma2 = _levinson(c, p)
    elif method == "burg":
        phi, sigma2 = _burg(x, p)
    else:
        X = _lagged(x, p, p)
        phi = np.linalg.lstsq(X, x[p:], rcond=None)[0]
        sigma2 = float(np.mean((x[p:] - X @ phi) ** 2))
    resid = x[p:] - _lagged(x, p, p) @ phi
    c = _autocov(x, p)
    gamma = c[np.abs(np.subtract.outer(np.arange(p), np.arange(p)))]
    stderr = np.sqrt(np.diag(sigma2 * np.linalg.inv(gamma)) / x.size)
    n_eff = resid.size
    _, ll, aic, bic = _gaussian_criteria(float(resid @ resid), n_eff, p + 1)
    return ArmaModel(np.asarray(phi, float), np.zeros(0), float(sigma2), resid, stderr, n_eff, method, ll, aic, bic)


def _css_residuals(params: np.ndarray, x: np.ndarray, p: int, q: int, start: int) -> np.ndarray:

    phi, theta = params[:p], params[p:]
    w = x[start:] - (_lagged(x, p, start) @ phi if p else 0.0)
    return lfilter([1.0], np.concatenate([[1.0], theta]), w) if q else w


def _hannan_rissanen(x: np.ndarray, p: int, q: int) -> np.ndarray:
    """Initial ARMA estimate: long AR residuals, then LS on lagged x and residuals."""
    if q == 0:
        return np.linalg.lstsq(_lagged(x, p, p), x[p:], rcond=None)[0]
    m = int(min(max(2 * (p + q), math.ceil(math.log(x.size) ** 1.5)), x.size // 10))
    long_ar = np.linalg.lstsq(_lagged(x, m, m), x[m:], rcond=None)[0]
    e = np.zeros(x.size)
    e[m:] = x[m:] - _lagged(x, m, m) @ long_ar
    start = m + max(p, q)
    X = np.column_stack([_lagged(x, p, start), _lagged(e, q, start)])
    return np.linalg.lstsq(X, x[start:], rcond=None)[0]


def fit_arma(x, p: int, q: int, *, demean: bool = True, start: int | None = None) -> ArmaModel:
    """Fit ARMA(p, q) by Hannan-Rissanen then conditional sum of squares (Book §1.3.2).

    The CSS objective conditions on the first ``start`` samples and sets e_t = 0 before them; it is minimised by
    ``scipy.optimize.least_squares`` (Levenberg-Marquardt) from the Hannan-Rissanen estimate. With q = 0 it is
    ordinary least squares. Standard errors from sigma2 (J'J)^-1 at the optimum.

    Parameters
    ----------
    x : (n,) array_like
        The series.
    p, q : int
        The orders, p + q >= 1.
    demean : bool
        Remove the mean first.
    start : int, optional
        Samples conditioned on (default p).

    Returns
    -------
    ArmaModel
        The fitted model.

    Raises
    ------
    ValueError
        If p + q < 1.
    """

    x = _series(x)
    p = check_int(p, "p", minimum=0)
    q = check_int(q, "q", minimum=0)
    if p + q == 0:
        raise ValueError("p + q must be >= 1")
    _check_order(x.size, p, q)
    start = p if start is None else check_int(start, "start", minimum=p)
    if demean:
        x = x - x.mean()
    x0 = _hannan_rissanen(x, p, q)
    if q and not _roots_outside(np.concatenate([[1.0], x0[p:]])):
        x0[p:] = 0.0  # start the MA part from an invertible point
    sol = least_squares(_css_residuals, x0, args=(x, p, q, start), method="lm", xtol=1e-12, ftol=1e-12)
    resid = sol.fun
    n_eff = resid.size
    sigma2, ll, aic, bic = _gaussian_criteria(float(resid @ resid), n_eff, p + q + 1)
    try:
        stderr = np.sqrt(np.diag(sigma2 * np.linalg.inv(sol.jac.T @ sol.jac)))
    except np.linalg.LinAlgError:
        stderr = np.full(p + q, np.nan)
    return ArmaModel(sol.x[:p].copy(), sol.x[p:].copy(), sigma2, resid, stderr, n_eff, "css", ll, aic, bic)


@dataclass(frozen=True)
class OrderSelection:
    """Information criteria over a grid of (p, q); ``best`` is the minimiser.

    Attributes
    ----------
    orders : list of (int, int)
        The (p, q) tried.
    aic, bic : numpy.ndarray
        Their criteria.
    criterion : str
        "aic" or "bic", the one minimised.
    best : (int, int)
        The chosen order.
    model : ArmaModel
        Its fitted model.
    """

    orders: list[tuple[int, int]]
    aic: np.ndarray
    bic: np.ndarray
    criterion: str
    best: tuple[int, int]
    model: ArmaModel

    def table(self) -> str:
        """Fixed-format table of the criteria.

        Returns
        -------
        str
            The table.
        """
        rows = [f"{'(p,q)':>7s} {'AIC':>14s} {'BIC':>14s}"]
        rows += [f"{str(o):>7s} {a:14.2f} {b:14.2f}" for o, a, b in zip(self.orders, self.aic, self.bic)]
        return "\n".join(rows)


def select_order(x, max_p: int = 4, max_q: int = 2, criterion: str = "bic") -> OrderSelection:
    """Choose (p, q) by AIC or BIC over 0 <= p <= max_p, 0 <= q <= max_q, p+q >= 1 (Book §1.3.3).

    Every candidate is fitted by :func:`fit_arma` conditioned on the same first max(max_p, 1) samples, so the
    likelihoods are over the same observations.

    Parameters
    ----------
    x : (n,) array_like
        The series.
    max_p, max_q : int
        Largest orders tried.
    criterion : {"aic", "bic"}
        The criterion minimised.

    Returns
    -------
    OrderSelection
        The criteria and the chosen model.

    Raises
    ------
    ValueError
        If max_p + max_q < 1.
    """
    x = _series(x)
    max_p = check_int(max_p, "max_p", minimum=0)
    max_q = check_int(max_q, "max_q", minimum=0)
    check_choice(criterion, "criterion", ("aic", "bic"))
    if max_p + max_q == 0:
        raise ValueError("max_p + max_q must be >= 1")
    start = max(max_p, 1)
    orders, models = [], []
    for p in range(max_p + 1):
        for q in range(max_q + 1):
            if p + q:
                orders.append((p, q))
                models.append(fit_arma(x, p, q, start=start))
    aic = np.array([m.aic for m in models])
    bic = np.array([m.bic for m in models])
    i = int(np.argmin(aic if criterion == "aic" else bic))
    return OrderSelection(orders, aic, bic, criterion, orders[i], models[i])


@dataclass(frozen=True)
class LjungBox:
    """Ljung-Box portmanteau test of residual whiteness.

    Attributes
    ----------
    lags : int
        h, the lags summed.
    statistic : float
        Q.
    dof : int
        h - model_df.
    p_value : float
        Its p-value.
    white : bool
        Whether whiteness is accepted at the test's level.
    """

    lags: int
    statistic: float
    dof: int
    p_value: float
    white: bool


def ljung_box(resid, lags: int = 20, model_df: int = 0, alpha: float = 0.05) -> LjungBox:
    """Q = n(n+2) sum_{k=1}^{h} r_k^2/(n-k), chi-square with h - model_df dof (Book §1.3.3).

    Parameters
    ----------
    resid : (n,) array_like
        Residuals of a fitted model.
    lags : int
        h.
    model_df : int
        Parameters fitted (p + q), subtracted from the dof.
    alpha : float
        Significance level.

    Returns
    -------
    LjungBox
        The test.

    Raises
    ------
    ValueError
        If ``lags`` does not exceed ``model_df``.
    """

    r = _series(resid, "resid")
    lags = check_int(lags, "lags", minimum=1)
    model_df = check_int(model_df, "model_df", minimum=0)
    if lags <= model_df:
        raise ValueError(f"lags ({lags}) must exceed model_df ({model_df})")
    n = r.size
    rk = acf(r, lags)[1:]
    Q = float(n * (n + 2) * np.sum(rk**2 / (n - np.arange(1, lags + 1))))
    dof = lags - model_df
    p = float(chdtrc(dof, Q))
    return LjungBox(lags, Q, dof, p, p >= check_in_range(alpha, "alpha", 0.0, 1.0, inclusive=False))


# ----------------------------------------------------------------------------- model properties
def _psi_weights(ar: np.ndarray, ma: np.ndarray, n: int) -> np.ndarray:
    """First ``n`` MA(inf) weights of C(z)/A(z): psi_0 = 1, psi_j = theta_j + sum_{i=1}^{min(j,p)} phi_i psi_{j-i}."""
    imp = np.zeros(n)
    imp[0] = 1.0
    return lfilter(np.concatenate([[1.0], ma]), np.concatenate([[1.0], -ar]), imp)


def arma_acf(ar, ma, sigma2: float, nlags: int) -> np.ndarray:
    """Theoretical autocovariance gamma_0..gamma_nlags of a stationary ARMA(p, q) model (Book §1.3.2).

    Exact, in O(max(p, q)^3 + nlags) work and memory, by the standard method of
    Brockwell & Davis, *Time Series: Theory and Methods*, §3.3 (eqs. 3.3.8-3.3.9).
    Multiplying x_t - sum_i phi_i x_{t-i} = e_t + sum_j theta_j e_{t-j} by x_{t-k} and
    taking expectations gives, with theta_0 = 1 and the MA(inf) weights psi_j of C(z)/A(z),

        gamma_k - sum_{i=1}^{p} phi_i gamma_{|k-i|} = sigma2 sum_{j=k}^{q} theta_j psi_{j-k}   (0 <= k <= q),
        gamma_k - sum_{i=1}^{p} phi_i gamma_{k-i} = 0                                          (k > q).

    The equations for k = 0..m, m = max(p, q), are a small (m+1) x (m+1) linear system in
    gamma_0..gamma_m; lags beyond m follow from the AR recursion gamma_k = sum_i phi_i gamma_{k-i}.

    Parameters
    ----------
    ar : array_like, shape (p,)
        [phi_1..phi_p] (may be empty); all roots of 1 - sum phi_i z^i must lie outside the unit circle.
    ma : array_like, shape (q,)
        [theta_1..theta_q] (may be empty; any values, invertibility is not needed).
    sigma2 : float
        Innovation variance of e_t, > 0.
    nlags : int
        Last lag returned, >= 0.

    Returns
    -------
    numpy.ndarray, shape (nlags + 1,)
        gamma_0..gamma_nlags in the squared unit of x.

    Raises
    ------
    ValueError
        Non-finite ``ar``/``ma``, a non-stationary ``ar`` (a root of 1 - sum phi_i z^i on or
        inside the unit circle), ``sigma2`` <= 0 or ``nlags`` < 0.
    """
    ar = np.atleast_1d(as_array(ar, "ar", ndim=(0, 1)))
    ma = np.atleast_1d(as_array(ma, "ma", ndim=(0, 1)))
    sigma2 = check_positive(sigma2, "sigma2")
    nlags = check_int(nlags, "nlags", minimum=0)
    a = np.concatenate([[1.0], -ar])
    if not _roots_outside(a):
        raise ValueError(f"ar {ar.tolist()} is not stationary: a root of 1 - sum phi_i z^i is on or inside "
                         "the unit circle")
    p, q = ar.size, ma.size
    m = max(p, q)
    theta = np.concatenate([[1.0], ma])
    psi = _psi_weights(ar, ma, q + 1)
    rhs = np.zeros(m + 1)
    rhs[: q + 1] = sigma2 * np.array([theta[k:] @ psi[: q + 1 - k] for k in range(q + 1)])
    system = np.zeros((m + 1, m + 1))
    lag = np.abs(np.subtract.outer(np.arange(m + 1), np.arange(p + 1)))  # |k - i|, k = 0..m, i = 0..p
    np.add.at(system, (np.repeat(np.arange(m + 1), p + 1), lag.ravel()), np.tile(a, m + 1))
    gamma = np.linalg.solve(system, rhs)
    if nlags <= m:
        return gamma[: nlags + 1]
    if p == 0:
        return np.concatenate([gamma, np.zeros(nlags - m)])
    past = gamma[m - p + 1:][::-1]  # gamma_m, gamma_{m-1}, .., gamma_{m-p+1}: the AR recursion's state
    tail = lfilter([1.0], a, np.zeros(nlags - m), zi=lfiltic([1.0], a, past))[0]
    return np.concatenate([gamma, tail])


def arma_psd(ar, ma, sigma2: float, f, fs: float) -> np.ndarray:
    """Two-sided PSD of an ARMA model sampled at fs.

    sigma2/fs ``|C(e^-iw)|^2/|A(e^-iw)|^2``, w = 2 pi f/fs.

    Parameters
    ----------
    ar, ma : array_like
        phi and theta coefficients.
    sigma2 : float
        Innovation variance.
    f : array_like
        Frequencies (Hz).
    fs : float
        Sampling rate (Hz).

    Returns
    -------
    numpy.ndarray
        The PSD at ``f`` (unit squared per Hz).
    """
    fs = check_positive(fs, "fs")
    f = as_array(f, "f")
    z = np.exp(-2j * np.pi * f / fs)
    A = np.polyval(np.concatenate([[1.0], -np.atleast_1d(ar)])[::-1], z)
    C = np.polyval(np.concatenate([[1.0], np.atleast_1d(ma)])[::-1], z)
    return sigma2 / fs * np.abs(C) ** 2 / np.abs(A) ** 2


def simulate_arma(ar, ma, sigma2: float, n: int, rng=None, *, burn_in: int = 1000) -> np.ndarray:
    """A sample path of x_t = sum phi_i x_{t-i} + e_t + sum theta_j e_{t-j}, e_t ~ N(0, sigma2) (Book §1.3.2).

    Parameters
    ----------
    ar, ma : array_like
        phi and theta coefficients.
    sigma2 : float
        Innovation variance.
    n : int
        Samples.
    rng : numpy.random.Generator or int, optional
        Source of the innovations.
    burn_in : int
        Samples drawn first and dropped, so that the path starts in the stationary state.

    Returns
    -------
    numpy.ndarray
        (n,) the path.

    Raises
    ------
    ValueError
        If a coefficient is not finite or the AR part is not stationary.
    """
    ar = np.atleast_1d(np.asarray(ar, dtype=float))
    ma = np.atleast_1d(np.asarray(ma, dtype=float))
    if not (np.all(np.isfinite(ar)) and np.all(np.isfinite(ma))):
        raise ValueError("ar and ma must be finite")
    if ar.size and not _roots_outside(np.r_[1.0, -ar]):
        raise ValueError(f"ar {ar.tolist()} is not stationary (a root of 1 - sum phi_i z^i is inside the unit circle)")
    sigma2 = check_positive(sigma2, "sigma2")
    n = check_int(n, "n", minimum=1)
    burn_in = check_int(burn_in, "burn_in", minimum=0)
    e = _rng(rng).standard_normal(n + burn_in) * math.sqrt(sigma2)
    return lfilter(np.r_[1.0, ma], np.r_[1.0, -ar], e)[burn_in:]
