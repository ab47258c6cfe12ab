"""Fault prediction of a FOG INS/GNSS system: data processing, grey models, hybrid detection (Book ch. 6).

Contents, by book section:

* §6.2 accelerated-stress data: :func:`reject_outliers` (Pauta 3-sigma, Grubbs, Chauvenet
  criteria) and :func:`adaptive_fusion` (weighted adaptive fusion with inverse-variance,
  minimum-variance weights; the noise variances from each record alone or from the
  cross-covariances between the records, :func:`record_variances`).
* §6.3 grey prediction: :func:`gm11` (GM(1,1) with its accuracy grades), its improvements —
  background value (an optimised weight, :func:`optimal_background`), the discrete grey model
  :func:`dgm11` (unbiased for exponential data),
  new-information initial condition (``initial="last"``), residual correction
  (:func:`gm11_residual_corrected`) and the metabolic (rolling) window
  (:func:`rolling_forecast`).
* §6.3.3-§6.4 GNSS checking and bridging: :func:`grey_gnss_check` predicts every GNSS fix from
  the previous ``window`` fixes and replaces those it rejects by the prediction.
* §6.6 hybrid prediction and its evaluation: :func:`hybrid_statistic` (grey residual and
  filter innovations summed over a short window), :func:`detection_statistics` and
  :func:`roc_curve`.

GM(1,1) (Deng's grey model; eqs. of §6.3.2 in plain text). For positive data x0(1..n):

    x1(k) = sum_{i<=k} x0(i)                      (1-AGO, accumulated generating operation)
    z1(k) = lam x1(k) + (1 - lam) x1(k-1)         (background value, lam = 1/2), k = 2..n
    x0(k) + a z1(k) = b                           (grey differential equation; least squares)
    x1_hat(k) = (x1(k0) - b/a) e^{-a (k - k0)} + b/a       (whitened response through x1(k0))
    x0_hat(k) = x1_hat(k) - x1_hat(k-1) = (b - a x1(k0)) (expm1(a)/a) e^{-a (k - k0)},  k >= 2

with k0 = 1 (classical: x0_hat(k+1) = (b - a x0(1)) (e^a - 1)/a e^{-a k}) or k0 = n (new-information
initial condition), written with expm1(a)/a so that a -> 0 (a linear trend) stays accurate. Accuracy: residuals
e(k) = x0(k) - x0_hat(k), relative errors |e|/x0, posterior-variance ratio C = S2/S1 (std of
the residuals over the std of the data) and small-error probability
P = Pr(|e(k) - mean e| < 0.6745 S1), graded I (good: P >= 0.95, C <= 0.35),
II (qualified: P >= 0.80, C <= 0.50), III (just: P >= 0.70, C <= 0.65), IV (unqualified).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import special

from .validate import as_array, check_choice, check_in_range, check_int, check_positive

__all__ = [
    "OutlierResult",
    "reject_outliers",
    "FusionResult",
    "FUSION_VARIANCES",
    "record_variances",
    "adaptive_fusion",
    "GreyAccuracy",
    "GreyModel",
    "gm11",
    "optimal_background",
    "grey_accuracy",
    "DiscreteGreyModel",
    "dgm11",
    "ResidualCorrectedModel",
    "gm11_residual_corrected",
    "rolling_forecast",
    "rolling_forecast_reference",
    "GreyCheck",
    "grey_gnss_check",
    "grey_forecast_variance_factor",
    "hybrid_statistic",
    "DetectionStats",
    "detection_statistics",
    "RocCurve",
    "roc_curve",
]

_OUTLIER_METHODS = ("pauta", "grubbs", "chauvenet")


# ----------------------------------------------------------------------------
# §6.2 outliers and fusion
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class OutlierResult:
    """Outcome of :func:`reject_outliers`.

    Attributes
    ----------
    kept : (n,) numpy.ndarray of bool
        True for the accepted points.
    cleaned : (n,) numpy.ndarray
        The data with the rejected points set to NaN.
    method : str
        The criterion used ("pauta", "grubbs" or "chauvenet").
    n_rejected : int
        Number of rejected points.
    residual : (n,) numpy.ndarray
        Deviation r = x - trend from the trend of the last pass (data units).
    """

    kept: np.ndarray
    cleaned: np.ndarray
    method: str
    n_rejected: int
    residual: np.ndarray

    def summary(self) -> str:
        """One line: method and how many points were rejected.

        Returns
        -------
        str
            ``"<method>: rejected <n_rejected> of <n> points"``.
        """
        return f"{self.method}: rejected {self.n_rejected} of {self.kept.size} points"


def _grubbs_critical(n: int, alpha: float) -> float:
    """Two-sided Grubbs critical value G = (n-1)/sqrt(n) sqrt(t^2 / (n - 2 + t^2)), t = t_{alpha/(2n), n-2}."""
    t = special.stdtrit(n - 2, 1.0 - alpha / (2.0 * n))   # Student-t quantile
    return (n - 1) / math.sqrt(n) * math.sqrt(t * t / (n - 2 + t * t))


def reject_outliers(x, method: str = "pauta", *, alpha: float = 0.05, trend_degree: int | None = None,
                    max_iter: int = 100) -> OutlierResult:
    """Reject outliers of a record by a statistical criterion (Book §6.2.1).

    The criteria judge the deviation r = x - trend (the trend is the mean, or a least-squares
    polynomial of ``trend_degree`` for drifting stress-test data) against the sample standard
    deviation s of the points still kept, and are applied repeatedly until nothing more is rejected:

    * ``"pauta"`` (Pauta / 3-sigma criterion, 拉依达准则): reject |r| > 3 s. Suits long records
      (n > ~50): for n <= 10 no point can exceed 3 s, since max |r|/s <= (n-1)/sqrt(n).
    * ``"grubbs"``: reject the largest |r| if |r|/s > G(n, alpha) (two-sided Grubbs test, one point
      per pass). Suits short records from a normal population (n >= 3).
    * ``"chauvenet"``: reject |r| when n * erfc(|r| / (s sqrt 2)) < 1/2 (fewer than half a point
      that large is expected). The bound grows with n (about 2.6 s at n = 50, 3.5 s at 1000);
      intermediate between the two.

    Parameters
    ----------
    x : (n,) data (finite).
    method : "pauta" | "grubbs" | "chauvenet".
    alpha : significance level of the Grubbs test, in (0, 0.5).
    trend_degree : None for a constant level, else the degree of the polynomial trend removed.
    max_iter : maximum number of passes.

    Returns
    -------
    OutlierResult
    """
    x = as_array(x, "x", ndim=1, min_len=3)
    method = check_choice(method, "method", _OUTLIER_METHODS)
    alpha = check_in_range(alpha, "alpha", 0.0, 0.5, inclusive=False)
    max_iter = check_int(max_iter, "max_iter", minimum=1)
    if trend_degree is not None:
        trend_degree = check_int(trend_degree, "trend_degree", minimum=0)
    n = x.size
    t = np.linspace(-1.0, 1.0, n)
    kept = np.ones(n, dtype=bool)
    r = x - x.mean()
    for _ in range(max_iter):
        m = int(kept.sum())
        if m < 3:
            break
        if trend_degree is None:
            trend = np.full(n, x[kept].mean())
        else:
            trend = np.polyval(np.polyfit(t[kept], x[kept], trend_degree), t)
        r = x - trend
        s = float(np.std(r[kept], ddof=1))
        if s == 0.0:
            break
        z = np.abs(r) / s
        if method == "pauta":
            new = kept & (z > 3.0)
        elif method == "chauvenet":
            new = kept & (m * special.erfc(z / math.sqrt(2.0)) < 0.5)
        else:
            i = int(np.argmax(np.where(kept, z, -np.inf)))
            new = np.zeros(n, dtype=bool)
            if m >= 3 and z[i] > _grubbs_critical(m, alpha):
                new[i] = True
        if not new.any():
            break
        kept &= ~new
    cleaned = np.where(kept, x, np.nan)
    return OutlierResult(kept=kept, cleaned=cleaned, method=method, n_rejected=int(n - kept.sum()), residual=r)


@dataclass(frozen=True)
class FusionResult:
    """Outcome of :func:`adaptive_fusion`.

    Attributes
    ----------
    fused : (n,) numpy.ndarray
        The fused record (NaN where every record is NaN).
    weights : (k,) numpy.ndarray
        Weight of each record, w_i = (1/var_i) / sum_j (1/var_j) (sum 1).
    variances : (k,) numpy.ndarray
        Noise variance estimated for each record (data units squared).
    fused_variance : float
        Variance of the fused record, 1 / sum(1/var_i) (the minimum over all weightings summing to 1).
    """

    fused: np.ndarray
    weights: np.ndarray
    variances: np.ndarray
    fused_variance: float

    def summary(self) -> str:
        """Weights and the variance gain over the best single record.

        Returns
        -------
        str
            One line: the weights, the fused variance and the smallest single-record variance.
        """
        w = ", ".join(f"{v:.3f}" for v in self.weights)
        return (f"weights [{w}], fused variance {self.fused_variance:.3g} "
                f"(best single record {np.min(self.variances):.3g})")


#: noise-variance estimators of :func:`record_variances` / :func:`adaptive_fusion`
FUSION_VARIANCES = ("diff", "sample", "cross", "cross-diff")


def _check_records(records) -> np.ndarray:
    X = as_array(records, "records", ndim=2, finite=False)
    if np.any(np.isinf(X)):
        raise ValueError("records must not hold inf (use NaN for a rejected point)")
    k, n = X.shape
    if k < 2:
        raise ValueError(f"records needs at least 2 records (rows), got {k}")
    if n < 3:
        raise ValueError(f"records needs at least 3 points per record, got {n}")
    return X


def _pairwise_cov(Y: np.ndarray) -> np.ndarray:
    """(k, k) sample covariances of the rows of Y, each pair over the points finite in both (NaN if < 2)."""
    k = Y.shape[0]
    ok = np.isfinite(Y)
    C = np.full((k, k), np.nan)
    for i in range(k):
        for j in range(i, k):
            m = ok[i] & ok[j]
            if m.sum() >= 2:
                a, b = Y[i, m] - Y[i, m].mean(), Y[j, m] - Y[j, m].mean()
                C[i, j] = C[j, i] = float(a @ b) / (m.sum() - 1)
    return C


def record_variances(records, variance: str = "diff") -> np.ndarray:
    """Noise variance of each of k records of one quantity, x_i = X + v_i (Book §6.2.2); (k,), may be <= 0
    for the cross-covariance estimators (:func:`adaptive_fusion` refuses such an estimate).

    * ``"diff"``: half the variance of the record's own first differences (blind to a slow trend of X);
    * ``"sample"``: the record's sample variance (for records of a constant);
    * ``"cross"``: the classic estimator of adaptive weighted fusion, from the cross-covariances between
      the records: R_ii - mean_{j != i} R_ij (sample covariances). The common signal X cancels in
      expectation, whatever its shape, but its sample cross terms with the noise, of order
      sigma_X sigma_i / sqrt(n), stay: a strong trend swamps the estimate;
    * ``"cross-diff"``: the same on the first differences, halved: blind to a slow trend (as ``"diff"``)
      *and* to a common fast fluctuation of X (which ``"diff"`` counts into every record's variance);
      its price is the sampling noise of the cross terms, about sigma_i sigma_j / sqrt(n) against
      sigma_i^2 — large for the best record when the others are much noisier.

    NaN points are skipped (each covariance over the points finite in both records).

    Parameters
    ----------
    records : (k, n) array_like
        k >= 2 records (rows) of n >= 3 points of one quantity; NaN marks a rejected point, inf is refused.
    variance : {"diff", "sample", "cross", "cross-diff"}
        The estimator (above); default "diff".

    Returns
    -------
    numpy.ndarray
        (k,) noise variance of each record (data units squared); the cross estimators may give values <= 0.

    Raises
    ------
    ValueError
        If ``records`` is not 2-D, holds inf, has fewer than 2 rows or 3 columns, ``variance`` is not one of
        :data:`FUSION_VARIANCES`, or a record has too few finite points to estimate its variance.
    """
    X = _check_records(records)
    variance = check_choice(variance, "variance", FUSION_VARIANCES)
    if variance == "diff":
        var = 0.5 * np.nanvar(np.diff(X, axis=1), axis=1, ddof=1)
    elif variance == "sample":
        var = np.nanvar(X, axis=1, ddof=1)
    else:
        Y = np.diff(X, axis=1) if variance == "cross-diff" else X
        C = _pairwise_cov(Y)
        k = C.shape[0]
        off = np.where(np.eye(k, dtype=bool), np.nan, C)
        var = (np.diag(C) - np.nanmean(off, axis=1)) * (0.5 if variance == "cross-diff" else 1.0)
    if not np.all(np.isfinite(var)):
        raise ValueError("records: a record has too few finite points to estimate its variance")
    return var


def adaptive_fusion(records, variance: str = "diff") -> FusionResult:
    """Weighted adaptive fusion of k records of one quantity (Book §6.2.2).

    With independent noise variances s_i^2, the unbiased combination sum_i w_i x_i
    (sum w_i = 1) of least variance has w_i = (1/s_i^2) / sum_j (1/s_j^2) and variance
    1 / sum_j (1/s_j^2) (Lagrange multiplier on sum w_i^2 s_i^2). The weights adapt to the data:
    each s_i^2 is estimated by :func:`record_variances` —

    * ``"diff"`` (default): half the variance of the record's first differences (insensitive to a
      slow common trend such as the bias drift of a stress test);
    * ``"sample"``: the sample variance (for records of a constant);
    * ``"cross"``, ``"cross-diff"``: from the cross-covariances between the records (the classic
      adaptive weighted fusion, R_ii - R_ij, which removes the common signal), on the records or on
      their first differences.

    NaN points (rejected outliers) are skipped: at such a point the weights of the remaining
    records are renormalised.

    Parameters
    ----------
    records : (k, n) array_like
        k >= 2 records (rows) of n >= 3 points of one quantity; NaN marks a rejected point, inf is refused.
    variance : {"diff", "sample", "cross", "cross-diff"}
        The noise-variance estimator of :func:`record_variances`; default "diff".

    Returns
    -------
    FusionResult
        The fused record, the weights, the estimated variances and the fused variance.

    Raises
    ------
    ValueError
        When an estimated variance is not positive (a record without noise, or a cross-covariance estimate
        swamped by its sampling noise: its weight would be infinite or negative); and, through
        :func:`record_variances`, for a malformed ``records`` or an unknown ``variance``.
    """
    X = _check_records(records)
    var = record_variances(X, variance)
    if np.any(var <= 0):
        bad = int(np.flatnonzero(var <= 0)[0])
        raise ValueError(f"records: the {variance!r} estimate of record {bad}'s noise variance is {var[bad]:.3g}, not "
                         "positive (a record of zero variance, or a cross-covariance estimate swamped by its sampling "
                         "noise): its weight would be infinite or negative (try variance='diff')")
    inv = 1.0 / var
    weights = inv / inv.sum()
    ok = np.isfinite(X)
    w_pt = np.where(ok, inv[:, None], 0.0)
    tot = w_pt.sum(axis=0)
    fused = np.where(tot > 0, np.nansum(np.where(ok, X, 0.0) * w_pt, axis=0) / np.where(tot > 0, tot, 1.0), np.nan)
    return FusionResult(fused=fused, weights=weights, variances=var, fused_variance=float(1.0 / inv.sum()))


# ----------------------------------------------------------------------------
# §6.3 grey models
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class GreyAccuracy:
    """Accuracy of a grey model over its input points.

    Attributes
    ----------
    residual : (n,) numpy.ndarray
        x0 - fitted.
    relative_error : (n,) numpy.ndarray
        |residual| / |x0|.
    mean_relative_error : float
        Mean relative error over points 2..n (the first is fitted exactly by construction).
    C : float
        Posterior-variance ratio S2/S1 (inf when the data are constant).
    P : float
        Small-error probability, the fraction of |e(k) - mean e| < 0.6745 S1 over points 2..n.
    grade : str
        "I (good)", "II (qualified)", "III (just qualified)" or "IV (unqualified)".
    """

    residual: np.ndarray
    relative_error: np.ndarray
    mean_relative_error: float
    C: float
    P: float
    grade: str

    def summary(self) -> str:
        """One line: mean relative error, C, P and the grade.

        Returns
        -------
        str
            The mean relative error (%), C, P and the grade.
        """
        return (f"mean relative error {100 * self.mean_relative_error:.3f} %, C = {self.C:.4f}, P = {self.P:.3f}: "
                f"grade {self.grade}")


_GRADES = ((0.95, 0.35, "I (good)"), (0.80, 0.50, "II (qualified)"), (0.70, 0.65, "III (just qualified)"))


def _grade(C: float, P: float) -> str:
    for p_min, c_max, name in _GRADES:
        if P >= p_min and C <= c_max:
            return name
    return "IV (unqualified)"


def grey_accuracy(x0, fitted) -> GreyAccuracy:
    """Accuracy of ``fitted`` against the data ``x0`` (points 2..n; the first is the initial condition).

    S1 = std(x0), S2 = std(e(2..n)), C = S2/S1, P = fraction of |e(k) - mean e| < 0.6745 S1.

    Parameters
    ----------
    x0 : (n,) array_like
        The data.
    fitted : (n,) array_like
        The model's values at the same points.

    Returns
    -------
    GreyAccuracy
        Residuals, relative errors, C, P and the grade.

    Raises
    ------
    ValueError
        Through the argument checks, if ``x0`` is not 1-D or not finite, or ``fitted`` has not its shape.
    """
    x0 = as_array(x0, "x0", ndim=1)
    fitted = as_array(fitted, "fitted", ndim=1, shape=(x0.size,))
    e = x0 - fitted
    rel = np.abs(e) / np.abs(x0)
    s1 = float(np.std(x0, ddof=0))
    s2 = float(np.std(e[1:], ddof=0))
    C = s2 / s1 if s1 > 0 else math.inf
    P = float(np.mean(np.abs(e[1:] - e[1:].mean()) < 0.6745 * s1))
    return GreyAccuracy(residual=e, relative_error=rel, mean_relative_error=float(rel[1:].mean()), C=C, P=P,
                        grade=_grade(C, P))


def _check_series(x0, name: str = "x0", min_len: int = 4) -> np.ndarray:
    x0 = as_array(x0, name, ndim=1)
    if x0.size < min_len:
        raise ValueError(f"{name} needs at least {min_len} points for a grey model, got {x0.size}")
    if np.any(x0 <= 0):
        raise ValueError(f"{name} must be positive for GM(1,1) (shift the data by a constant first)")
    return x0


def _expm1_over(a):
    """expm1(a) / a, equal to 1 at a = 0 (elementwise)."""
    a = np.asarray(a, dtype=float)
    small = np.abs(a) < 1e-12
    return np.where(small, 1.0, np.expm1(a) / np.where(small, 1.0, a))


@dataclass(frozen=True)
class GreyModel:
    """A fitted GM(1,1) (see :func:`gm11`).

    Attributes
    ----------
    x0 : (n,) numpy.ndarray
        The input data.
    a : float
        Development coefficient.
    b : float
        Grey input.
    background : str or float
        "mean" or the background weight lam in [0, 1].
    initial : str
        Initial condition, "first" or "last".
    fitted : (n,) numpy.ndarray
        The restored x0_hat over the input points.
    """

    x0: np.ndarray
    a: float
    b: float
    background: object
    initial: str
    fitted: np.ndarray

    def _x0hat(self, k: np.ndarray) -> np.ndarray:
        """x0_hat at 1-based indices k >= 1: (b - a x1(k0)) expm1(a)/a e^{-a (k - k0)} for k >= 2."""
        n = self.x0.size
        k0, x1k0 = (1, self.x0[0]) if self.initial == "first" else (n, float(np.sum(self.x0)))
        k = np.asarray(k, dtype=float)
        out = (self.b - self.a * x1k0) * _expm1_over(self.a) * np.exp(-self.a * (k - k0))
        # k = 1: x0_hat(1) = x1_hat(1) = x1(k0) e^{-a (1-k0)} + b (1 - e^{-a (1-k0)}) / a
        j = 1 - k0
        first = x1k0 * np.exp(-self.a * j) + self.b * j * _expm1_over(-self.a * j) if j else x1k0
        return np.where(k == 1, first, out)

    def predict(self, steps: int) -> np.ndarray:
        """The next ``steps`` values x0_hat(n+1 … n+steps).

        Parameters
        ----------
        steps : int
            Number of values to forecast (>= 1).

        Returns
        -------
        numpy.ndarray
            (steps,) the forecasts, in the data's unit.
        """
        steps = check_int(steps, "steps", minimum=1)
        n = self.x0.size
        return self._x0hat(np.arange(n + 1, n + steps + 1))

    def accuracy(self) -> GreyAccuracy:
        """Residual and relative errors, C, P and the grade.

        Returns
        -------
        GreyAccuracy
            :func:`grey_accuracy` of the fit over the input points.
        """
        return grey_accuracy(self.x0, self.fitted)

    def summary(self) -> str:
        """a, b and the accuracy line.

        Returns
        -------
        str
            One line: a, b and :meth:`GreyAccuracy.summary`.
        """
        return f"GM(1,1): a = {self.a:.6g}, b = {self.b:.6g}; " + self.accuracy().summary()


def _background(x1: np.ndarray, background) -> np.ndarray:
    if isinstance(background, str):
        check_choice(background, "background", ("mean",))
        return 0.5 * (x1[1:] + x1[:-1])
    lam = check_in_range(background, "background", 0.0, 1.0)
    return lam * x1[1:] + (1.0 - lam) * x1[:-1]


def gm11(x0, background="mean", initial: str = "first") -> GreyModel:
    """Fit a GM(1,1) grey model to positive data (Book §6.3.2).

    Parameters
    ----------
    x0 : (n,) array_like
        Positive, finite data, n >= 4 (equally spaced).
    background : "mean" or float
        "mean" (z1 = (x1(k) + x1(k-1))/2, the classical model) or a weight lam in [0, 1]
        (z1 = lam x1(k) + (1 - lam) x1(k-1); see :func:`optimal_background`).
    initial : {"first", "last"}
        "first" (classical: x1_hat(1) = x0(1)) or "last" (new-information initial
        condition: the response passes through x1(n), the newest point).

    Returns
    -------
    GreyModel
        ``a``, ``b``, ``fitted`` (the restored x0_hat over the input), ``predict(steps)``,
        ``accuracy()``.

    Raises
    ------
    ValueError
        If the least-squares fit gives a non-finite a or b (degenerate data); and, through the checks, if
        ``x0`` has fewer than 4 points or a point <= 0, ``background`` is neither "mean" nor in [0, 1], or
        ``initial`` is neither "first" nor "last".
    """
    x0 = _check_series(x0)
    initial = check_choice(initial, "initial", ("first", "last"))
    x1 = np.cumsum(x0)
    z1 = _background(x1, background)
    B = np.column_stack([-z1, np.ones(z1.size)])
    (a, b), *_ = np.linalg.lstsq(B, x0[1:], rcond=None)
    if not (np.isfinite(a) and np.isfinite(b)):
        raise ValueError("x0: the least-squares fit of GM(1,1) failed (degenerate data)")
    model = GreyModel(x0=x0, a=float(a), b=float(b), background=background, initial=initial,
                      fitted=np.empty(0))
    fitted = model._x0hat(np.arange(1, x0.size + 1))
    return GreyModel(x0=x0, a=float(a), b=float(b), background=background, initial=initial, fitted=fitted)


def optimal_background(x0, initial: str = "first") -> GreyModel:
    """GM(1,1) with the background weight lam in [0, 1] that minimises the mean relative error (Book §6.3.2).

    Parameters
    ----------
    x0 : (n,) array_like
        Positive, finite data, n >= 4 (equally spaced).
    initial : {"first", "last"}
        Initial condition, as in :func:`gm11`.

    Returns
    -------
    GreyModel
        :func:`gm11` with ``background`` set to the optimal lam (bounded search, tolerance 1e-6).

    Raises
    ------
    ValueError
        Through the checks, if ``x0`` has fewer than 4 points or a point <= 0, or ``initial`` is unknown; and
        if a least-squares fit fails (degenerate data).
    """
    from scipy.optimize import minimize_scalar  # lazy: scipy.optimize costs ~1 s to import

    x0 = _check_series(x0)
    initial = check_choice(initial, "initial", ("first", "last"))
    x1 = np.cumsum(x0)
    k = np.arange(1, x0.size + 1)

    def cost(lam):
        # gm11(x0, background=lam, initial=initial).accuracy().mean_relative_error, the same arithmetic without
        # the argument checks (the optimiser calls it some 25 times per fit)
        lam = float(lam)
        z1 = lam * x1[1:] + (1.0 - lam) * x1[:-1]
        (a, b), *_ = np.linalg.lstsq(np.column_stack([-z1, np.ones(z1.size)]), x0[1:], rcond=None)
        if not (np.isfinite(a) and np.isfinite(b)):
            raise ValueError("x0: the least-squares fit of GM(1,1) failed (degenerate data)")
        fitted = GreyModel(x0=x0, a=float(a), b=float(b), background=lam, initial=initial,
                           fitted=np.empty(0))._x0hat(k)
        return float((np.abs(x0 - fitted) / np.abs(x0))[1:].mean())

    res = minimize_scalar(cost, bounds=(0.0, 1.0), method="bounded", options={"xatol": 1e-6})
    return gm11(x0, background=float(res.x), initial=initial)


@dataclass(frozen=True)
class DiscreteGreyModel:
    """A fitted DGM(1,1) (see :func:`dgm11`).

    Attributes
    ----------
    x0 : (n,) numpy.ndarray
        The input data.
    beta1, beta2 : float
        Coefficients of x1(k+1) = beta1 x1(k) + beta2.
    fitted : (n,) numpy.ndarray
        The restored x0_hat over the input points.
    """

    x0: np.ndarray
    beta1: float
    beta2: float
    fitted: np.ndarray

    def _x1hat(self, k: np.ndarray) -> np.ndarray:
        """x1_hat(k) = beta1^(k-1) x0(1) + beta2 (1 - beta1^(k-1)) / (1 - beta1), k >= 1."""
        j = np.asarray(k, dtype=float) - 1.0
        p = self.beta1 ** j
        geo = j if abs(self.beta1 - 1.0) < 1e-12 else (1.0 - p) / (1.0 - self.beta1)
        return p * self.x0[0] + self.beta2 * geo

    def predict(self, steps: int) -> np.ndarray:
        """The next ``steps`` values.

        Parameters
        ----------
        steps : int
            Number of values to forecast (>= 1).

        Returns
        -------
        numpy.ndarray
            (steps,) the forecasts x0_hat(n+1 … n+steps), in the data's unit.
        """
        steps = check_int(steps, "steps", minimum=1)
        k = np.arange(self.x0.size + 1, self.x0.size + steps + 1)
        return self._x1hat(k) - self._x1hat(k - 1)

    def accuracy(self) -> GreyAccuracy:
        """Accuracy over the input points.

        Returns
        -------
        GreyAccuracy
            :func:`grey_accuracy` of the fit.
        """
        return grey_accuracy(self.x0, self.fitted)

    def summary(self) -> str:
        """beta1, beta2 and the accuracy line.

        Returns
        -------
        str
            One line: beta1, beta2 and :meth:`GreyAccuracy.summary`.
        """
        return f"DGM(1,1): beta1 = {self.beta1:.6g}, beta2 = {self.beta2:.6g}; " + self.accuracy().summary()


def dgm11(x0) -> DiscreteGreyModel:
    """Discrete grey model DGM(1,1) (Xie Naiming and Liu Sifeng, 2005; an improvement of §6.3.2).

    x1(k+1) = beta1 x1(k) + beta2 fitted by least squares over k = 1..n-1, then
    x1_hat(k+1) = beta1^k x0(1) + beta2 (1 - beta1^k)/(1 - beta1), x0_hat = differences.
    Unlike GM(1,1), which switches from the difference equation to the differential equation
    to restore its fit, DGM(1,1) fits and restores with the same equation, so it reproduces a
    homogeneous exponential sequence x0(k) = c q^k exactly (beta1 = q, beta2 = c q).

    Parameters
    ----------
    x0 : (n,) array_like
        Positive, finite data, n >= 4 (equally spaced).

    Returns
    -------
    DiscreteGreyModel
        beta1, beta2 and the fit over the input points.

    Raises
    ------
    ValueError
        If the least-squares fit gives non-finite coefficients (degenerate data); and, through the checks, if
        ``x0`` has fewer than 4 points or a point <= 0.
    """
    x0 = _check_series(x0)
    x1 = np.cumsum(x0)
    B = np.column_stack([x1[:-1], np.ones(x1.size - 1)])
    (b1, b2), *_ = np.linalg.lstsq(B, x1[1:], rcond=None)
    if not (np.isfinite(b1) and np.isfinite(b2)):
        raise ValueError("x0: the least-squares fit of DGM(1,1) failed (degenerate data)")
    m = DiscreteGreyModel(x0=x0, beta1=float(b1), beta2=float(b2), fitted=np.empty(0))
    k = np.arange(1, x0.size + 1)
    x1h = m._x1hat(k)
    fitted = np.concatenate([[x0[0]], np.diff(x1h)])
    return DiscreteGreyModel(x0=x0, beta1=float(b1), beta2=float(b2), fitted=fitted)


@dataclass(frozen=True)
class ResidualCorrectedModel:
    """GM(1,1) plus a GM(1,1) of its (shifted) residuals (see :func:`gm11_residual_corrected`).

    Attributes
    ----------
    base : GreyModel
        The GM(1,1) of the data.
    residual_model : GreyModel or None
        The GM(1,1) of the shifted residuals e + shift; None when there are fewer than 4 residuals or all are 0.
    shift : float
        The shift c = 2 max|e| (0 without a residual model).
    fitted : (n,) numpy.ndarray
        The corrected fit over the input points.
    """

    base: GreyModel
    residual_model: GreyModel | None
    shift: float
    fitted: np.ndarray

    def predict(self, steps: int) -> np.ndarray:
        """Base forecast plus the residual model's forecast.

        Parameters
        ----------
        steps : int
            Number of values to forecast (>= 1).

        Returns
        -------
        numpy.ndarray
            (steps,) the base forecast plus the residual forecast minus the shift (the base forecast alone
            without a residual model).
        """
        p = self.base.predict(steps)
        if self.residual_model is None:
            return p
        return p + self.residual_model.predict(steps) - self.shift

    def accuracy(self) -> GreyAccuracy:
        """Accuracy of the corrected fit (same definitions as :meth:`GreyModel.accuracy`).

        Returns
        -------
        GreyAccuracy
            :func:`grey_accuracy` of the corrected fit.
        """
        return grey_accuracy(self.base.x0, self.fitted)


def gm11_residual_corrected(x0, background="mean", initial: str = "first") -> ResidualCorrectedModel:
    """GM(1,1) with residual correction (Book §6.3.2).

    The residuals e(k) = x0(k) - x0_hat(k), k = 2..n, are shifted to be positive,
    e'(k) = e(k) + c with c = 2 max|e| (so the shifted series varies by at most a factor 3
    and a GM(1,1) can follow it), modelled by a second GM(1,1) and added back:
    x0_corrected = x0_hat + e'_hat - c. With fewer than 4 residuals (or all of them 0) the base fit is kept and
    ``residual_model`` is None.

    Parameters
    ----------
    x0 : (n,) array_like
        Positive, finite data, n >= 4 (equally spaced).
    background : "mean" or float
        Background value of both GM(1,1) fits, as in :func:`gm11`.
    initial : {"first", "last"}
        Initial condition of both fits, as in :func:`gm11`.

    Returns
    -------
    ResidualCorrectedModel
        The base model, the residual model (or None), the shift and the corrected fit.

    Raises
    ------
    ValueError
        Through :func:`gm11`, for invalid data or arguments.
    """
    base = gm11(x0, background=background, initial=initial)
    e = base.x0[1:] - base.fitted[1:]
    if e.size < 4 or np.max(np.abs(e)) == 0:
        return ResidualCorrectedModel(base=base, residual_model=None, shift=0.0, fitted=base.fitted)
    c = 2.0 * float(np.max(np.abs(e)))
    rm = gm11(e + c, background=background, initial=initial)
    fitted = base.fitted.copy()
    fitted[1:] = base.fitted[1:] + rm.fitted - c
    return ResidualCorrectedModel(base=base, residual_model=rm, shift=c, fitted=fitted)


def _rolling_params(W: np.ndarray):
    """Vectorised GM(1,1) (mean background) fits over the last axis of W (..., w): a, b, x1."""
    x1 = np.cumsum(W, axis=-1)
    z = 0.5 * (x1[..., 1:] + x1[..., :-1])
    y = W[..., 1:]
    m = z.shape[-1]
    sz, szz = z.sum(-1), (z * z).sum(-1)
    sy, szy = y.sum(-1), (z * y).sum(-1)
    det = m * szz - sz * sz
    det = np.where(det == 0, np.nan, det)
    # normal equations of y = -a z + b
    a = -(m * szy - sz * sy) / det
    b = (szz * sy - sz * szy) / det
    return a, b, x1


def _rolling_next(W: np.ndarray) -> np.ndarray:
    """x0_hat(w + 1) of a GM(1,1) fitted to each window W (..., w), classical initial condition."""
    a, b, x1 = _rolling_params(W)
    w = W.shape[-1]
    g = _expm1_over(a)
    # x0_hat(k+1) = (x0(1) - b/a)(1 - e^{a}) e^{-a k} = (b - a x0(1)) g(a) e^{-a k}, k = w
    return (b - a * W[..., 0]) * g * np.exp(-a * w)


def rolling_forecast(x, window: int = 6) -> np.ndarray:
    """One-step metabolic (rolling-window) GM(1,1) forecasts (Book §6.3.2, vectorised).

    out[k] is the GM(1,1) forecast of x[k] from x[k-window … k-1] (the oldest point leaves as
    the newest enters: the metabolic, equal-dimension model); out[:window] is NaN.
    ``x`` may have leading batch axes (..., n); the data must be positive.

    Parameters
    ----------
    x : (..., n) array_like
        Positive, finite data, equally spaced along the last axis.
    window : int
        Number of past points in each model (>= 4); default 6.

    Returns
    -------
    numpy.ndarray
        (..., n) the forecasts, NaN over the first ``window`` points.

    Raises
    ------
    ValueError
        If ``x`` has no more than ``window`` points along its last axis or a point <= 0 (and, through the checks,
        if ``window`` < 4 or ``x`` is not finite).
    """
    x = as_array(x, "x", ndim=None)
    window = check_int(window, "window", minimum=4)
    if x.ndim < 1 or x.shape[-1] <= window:
        raise ValueError(f"x needs more than window = {window} points along its last axis")
    if np.any(x <= 0):
        raise ValueError("x must be positive for GM(1,1) (shift the data by a constant first)")
    W = np.lib.stride_tricks.sliding_window_view(x, window, axis=-1)[..., :-1, :]
    out = np.full(x.shape, np.nan)
    out[..., window:] = _rolling_next(W)
    return out


def rolling_forecast_reference(x, window: int = 6) -> np.ndarray:
    """Plain reference of :func:`rolling_forecast` for 1-D x: one :func:`gm11` per window.

    Parameters
    ----------
    x : (n,) array_like
        Positive, finite data.
    window : int
        Number of past points in each model (>= 4); default 6.

    Returns
    -------
    numpy.ndarray
        (n,) the forecasts, NaN over the first ``window`` points.
    """
    x = as_array(x, "x", ndim=1)
    window = check_int(window, "window", minimum=4)
    out = np.full(x.size, np.nan)
    for k in range(window, x.size):
        out[k] = gm11(x[k - window:k]).predict(1)[0]
    return out


# ----------------------------------------------------------------------------
# §6.3.3-6.4 GNSS checking and bridging
# ----------------------------------------------------------------------------
def grey_forecast_variance_factor(window: int) -> float:
    """Variance of a one-step rolling GM(1,1) forecast error over the noise variance (white noise on a
    slow trend): 1 + 1/m + 3 w^2 / (m (m^2 - 1)), m = w - 1.

    Derivation: for data near a constant c (large offset, a -> 0) the GM(1,1) forecast is, to first
    order, the least-squares line through x0(2..w) (x0(1) only enters x1, which cancels) evaluated
    at k = w + 1; its variance is sigma^2 (1/m + (w + 1 - kbar)^2 / Sxx) with kbar = (w + 2)/2 and
    Sxx = m (m^2 - 1)/12, and the new point adds sigma^2 (2.1 for w = 6; checked against the
    numerical gradient of the forecast).

    Parameters
    ----------
    window : int
        Number w of past fixes in the model (>= 4).

    Returns
    -------
    float
        The ratio kappa (dimensionless).
    """
    w = check_int(window, "window", minimum=4)
    m = w - 1
    return 1.0 + 1.0 / m + 3.0 * w * w / (m * (m * m - 1))


@dataclass(frozen=True)
class GreyCheck:
    """Outcome of :func:`grey_gnss_check` (n fixes, d axes; leading batch axes as in ``z``).

    Attributes
    ----------
    pred : (n, d) numpy.ndarray
        Grey forecasts (NaN over the first ``window`` fixes).
    stat : (n,) numpy.ndarray
        Normalised squared residual sum_i ((z_i - pred_i) / (sigma_i sqrt kappa))^2, about chi-square(d) on
        fault-free data (kappa of :func:`grey_forecast_variance_factor`; NaN over the first ``window`` fixes
        and at outages).
    alarm : (n,) numpy.ndarray of bool
        stat > threshold.
    bridged : (n, d) numpy.ndarray
        The fixes with rejected or missing ones replaced by the forecast.
    """

    pred: np.ndarray
    stat: np.ndarray
    alarm: np.ndarray
    bridged: np.ndarray

    def summary(self) -> str:
        """Counts of alarms.

        Returns
        -------
        str
            ``"<alarms> of <fixes> fixes rejected and bridged"``.
        """
        return f"{int(self.alarm.sum())} of {self.alarm.size} fixes rejected and bridged"


def grey_gnss_check(z, sigma, window: int = 6, threshold: float = math.inf, offset: float = 1e4,
                    max_bridge: int = 30) -> GreyCheck:
    """Predict each GNSS fix by a rolling GM(1,1) on the previous fixes; reject and bridge outliers
    (Book §6.3.3, §6.3.4, §6.4).

    Each axis of the window is made positive by w' = w - min(w) + ``offset`` (GM(1,1) needs positive
    data), forecast, and shifted back. The offset, in the data's unit, sets how far from linear
    the model's exponential trend may bend: with an offset small against the window's span
    (100 m for a 10 m/s drive) the exponential extrapolation over-shoots and a long bridge
    diverges; with 1e3-1e4 m the model is close to a straight line. A fix whose statistic exceeds
    ``threshold`` (and a NaN fix, an outage) is replaced by the forecast in ``bridged`` and in the
    window, so a fault does not enter the model; after ``max_bridge`` consecutive replaced fixes the
    next ``window`` valid fixes are accepted whatever their statistic (re-acquisition: a bridge
    extrapolates its slope error, so it cannot last for ever).

    Parameters
    ----------
    z : (n, d) or (..., n, d) array_like
        Fixes (e.g. ENU positions in m); NaN rows are outages, inf is refused.
    sigma : (d,) array_like
        Noise standard deviation of each axis (unit of ``z``).
    window : int
        Number of past fixes in the model (>= 4).
    threshold : float
        Alarm level of the statistic (> 0; inf, the default: never reject, only outages are bridged).
    offset : float
        Positive shift applied to each window (unit of ``z``).
    max_bridge : int
        Longest run of consecutive bridged fixes before a valid fix is accepted again (>= 1).

    Returns
    -------
    GreyCheck
        Forecasts, statistics, alarms and the bridged fixes.

    Raises
    ------
    ValueError
        If ``z`` has fewer than 2 dimensions, holds inf, or has no more than ``window`` fixes; if ``sigma`` is not
        (d,) or not > 0 on every axis; if ``threshold`` is not > 0; or if one of the first ``window`` fixes is
        NaN. Through the checks also for ``window`` < 4, ``offset`` <= 0 or ``max_bridge`` < 1.
    """
    z = as_array(z, "z", finite=False)
    if z.ndim < 2:
        raise ValueError(f"z must have shape (n, d) or (..., n, d), got {z.shape}")
    if np.any(np.isinf(z)):
        raise ValueError("z must not hold inf (use NaN for an outage)")
    d = z.shape[-1]
    sigma = as_array(sigma, "sigma", ndim=1, shape=(d,))
    if np.any(sigma <= 0):
        raise ValueError("sigma must be > 0 on every axis")
    window = check_int(window, "window", minimum=4)
    offset = check_positive(offset, "offset")
    max_bridge = check_int(max_bridge, "max_bridge", minimum=1)
    n = z.shape[-2]
    if n <= window:
        raise ValueError(f"z needs more than window = {window} fixes, got {n}")
    if not float(threshold) > 0:
        raise ValueError(f"threshold must be > 0, got {threshold}")
    if np.any(np.isnan(z[..., :window, :])):
        raise ValueError("z: the first `window` fixes must be valid (they start the grey model)")
    scale = sigma * math.sqrt(grey_forecast_variance_factor(window))
    bridged = z.copy()
    pred = np.full(z.shape, np.nan)
    stat = np.full(z.shape[:-1], np.nan)
    alarm = np.zeros(z.shape[:-1], dtype=bool)
    run = np.zeros(z.shape[:-2], dtype=int)                           # consecutive bridged fixes
    warm = np.zeros(z.shape[:-2], dtype=int)                          # fixes to accept after a re-acquisition
    for k in range(window, n):
        W = np.moveaxis(bridged[..., k - window:k, :], -2, -1)        # (..., d, w)
        lo = W.min(axis=-1, keepdims=True)
        p = _rolling_next(W - lo + offset) + lo[..., 0] - offset      # (..., d)
        pred[..., k, :] = p
        r = (z[..., k, :] - p) / scale
        s = np.sum(r * r, axis=-1)
        stat[..., k] = s
        finite = np.isfinite(s)
        alarm[..., k] = finite & (s > threshold)
        reacquire = alarm[..., k] & (run >= max_bridge)
        warm = np.where(reacquire, window, np.maximum(warm - 1, 0))
        bad = ~finite | (alarm[..., k] & (warm == 0))                  # an outage is always bridged
        run = np.where(bad, run + 1, 0)
        bridged[..., k, :] = np.where(bad[..., None], p, z[..., k, :])
    return GreyCheck(pred=pred, stat=stat, alarm=alarm, bridged=bridged)


# ----------------------------------------------------------------------------
# §6.6 hybrid statistic and detection performance
# ----------------------------------------------------------------------------
def hybrid_statistic(filter_nis, grey_stat, window: int = 3) -> np.ndarray:
    """Hybrid (signal-processing + filter) fault statistic (Book §6.6).

    h_k = sum_{j = k-L+1 .. k} (NIS_j + g_j): the filter's normalised innovation squared (the
    INS/GNSS consistency) plus the grey GNSS residual statistic (the GNSS self-consistency),
    summed over the last L = ``window`` fixes so that slow (ramp) faults accumulate. About
    chi-square with L (m + d) degrees of freedom on fault-free data when both are consistent
    and independent. NaN entries count as 0; the first L - 1 values use the fixes available.
    Works on (..., n) arrays.

    Parameters
    ----------
    filter_nis : (..., n) array_like
        The filter's normalised innovation squared per fix (NaN: none).
    grey_stat : (..., n) array_like
        The grey GNSS statistic per fix (:attr:`GreyCheck.stat`), the shape of ``filter_nis``.
    window : int
        Number L of fixes summed (>= 1); default 3.

    Returns
    -------
    numpy.ndarray
        (..., n) the hybrid statistic h_k.

    Raises
    ------
    ValueError
        If ``filter_nis`` and ``grey_stat`` differ in shape (and, through the checks, if ``window`` < 1).
    """
    a = as_array(filter_nis, "filter_nis", finite=False)
    b = as_array(grey_stat, "grey_stat", finite=False)
    if a.shape != b.shape:
        raise ValueError(f"filter_nis and grey_stat must have one shape, got {a.shape} and {b.shape}")
    window = check_int(window, "window", minimum=1)
    s = np.nan_to_num(a, nan=0.0) + np.nan_to_num(b, nan=0.0)
    c = np.cumsum(s, axis=-1)
    out = c.copy()
    out[..., window:] = c[..., window:] - c[..., :-window]
    return out


@dataclass(frozen=True)
class DetectionStats:
    """Detection performance of a statistic with a threshold over R runs.

    Attributes
    ----------
    threshold : float
        The alarm level.
    false_alarm_rate : float
        Fraction of fault-free epochs (from ``start`` to before the onset) that alarm.
    detection_rate : float
        Fraction of runs with an alarm within ``horizon`` epochs of the onset.
    missed_rate : float
        1 - detection_rate.
    mean_delay, median_delay : float
        Epochs from onset to the first alarm, over the detected runs (NaN if none).
    delays : (R,) numpy.ndarray
        Delay per run in epochs (NaN if missed).
    """

    threshold: float
    false_alarm_rate: float
    detection_rate: float
    missed_rate: float
    mean_delay: float
    median_delay: float
    delays: np.ndarray

    def summary(self) -> str:
        """One line of the rates and delay.

        Returns
        -------
        str
            The threshold, the false-alarm rate (% of epochs), the missed rate (% of runs) and the mean delay.
        """
        return (f"threshold {self.threshold:.3g}: false alarms {100 * self.false_alarm_rate:.2f} % of epochs, "
                f"missed {100 * self.missed_rate:.1f} % of runs, mean delay {self.mean_delay:.2f} epochs")


def _check_stat(stat, onset, horizon):
    S = as_array(stat, "stat", ndim=(1, 2), finite=False)
    if S.ndim == 1:
        S = S[None]
    onset = check_int(onset, "onset", minimum=1)
    horizon = check_int(horizon, "horizon", minimum=1)
    if onset + horizon > S.shape[1]:
        raise ValueError(f"onset + horizon ({onset + horizon}) exceeds the {S.shape[1]} epochs of stat")
    return np.nan_to_num(S, nan=0.0), onset, horizon


def detection_statistics(stat, onset: int, threshold: float, horizon: int = 30, start: int = 0) -> DetectionStats:
    """False-alarm rate, missed-detection rate and detection delay of ``stat > threshold`` (Book §6.6).

    Parameters
    ----------
    stat : (R, n) or (n,) array_like
        Statistic of R runs (one run when 1-D); NaN counts as no alarm.
    onset : int
        Epoch index at which the fault starts (the same in every run, >= 1).
    threshold : float
        Alarm level.
    horizon : int
        Epochs after the onset within which an alarm counts as a detection (>= 1; onset + horizon <= n).
    start : int
        First epoch counted for false alarms (skip the filter's start-up); default 0.

    Returns
    -------
    DetectionStats
        The rates and delays at ``threshold``.

    Raises
    ------
    ValueError
        If ``start`` is not before ``onset``; through the checks, if onset + horizon exceeds the epochs of
        ``stat``, ``onset`` or ``horizon`` < 1, or ``start`` < 0.
    """
    S, onset, horizon = _check_stat(stat, onset, horizon)
    start = check_int(start, "start", minimum=0)
    if start >= onset:
        raise ValueError(f"start ({start}) must be before onset ({onset})")
    alarm = S > float(threshold)
    fa = float(alarm[:, start:onset].mean())
    post = alarm[:, onset:onset + horizon]
    hit = post.any(axis=1)
    delays = np.where(hit, np.argmax(post, axis=1).astype(float), np.nan)
    det = float(hit.mean())
    mean_d = float(np.nanmean(delays)) if hit.any() else math.nan
    med_d = float(np.nanmedian(delays)) if hit.any() else math.nan
    return DetectionStats(threshold=float(threshold), false_alarm_rate=fa, detection_rate=det, missed_rate=1.0 - det,
                          mean_delay=mean_d, median_delay=med_d, delays=delays)


@dataclass(frozen=True)
class RocCurve:
    """Receiver operating characteristic over thresholds; ``auc`` the area under P_D(P_FA).

    Attributes
    ----------
    thresholds : (t,) numpy.ndarray
        The alarm levels.
    false_alarm : (t,) numpy.ndarray
        False-alarm rate at each threshold.
    detection : (t,) numpy.ndarray
        Detection rate at each threshold.
    mean_delay : (t,) numpy.ndarray
        Mean detection delay at each threshold (epochs; NaN where nothing is detected).
    """

    thresholds: np.ndarray
    false_alarm: np.ndarray
    detection: np.ndarray
    mean_delay: np.ndarray

    @property
    def auc(self) -> float:
        """Area under the curve (trapezoidal, with the end points (0, 0) and (1, 1))."""
        fa = np.concatenate([[0.0], self.false_alarm, [1.0]])
        pd = np.concatenate([[0.0], self.detection, [1.0]])
        order = np.argsort(fa, kind="stable")
        return float(np.trapezoid(pd[order], fa[order]))

    def detection_at(self, false_alarm: float) -> float:
        """Largest detection rate with a false-alarm rate <= ``false_alarm``.

        Parameters
        ----------
        false_alarm : float
            The largest false-alarm rate allowed (a fraction).

        Returns
        -------
        float
            The detection rate (0 when no threshold meets the bound).
        """
        ok = self.false_alarm <= false_alarm
        return float(self.detection[ok].max()) if ok.any() else 0.0

    def summary(self) -> str:
        """AUC and the detection rate at 1 % false alarms.

        Returns
        -------
        str
            One line: the AUC and :meth:`detection_at` (0.01) in %.
        """
        return f"AUC {self.auc:.3f}, detection {100 * self.detection_at(0.01):.1f} % at <= 1 % false alarms"


def roc_curve(stat, onset: int, thresholds, horizon: int = 30, start: int = 0) -> RocCurve:
    """ROC of ``stat > threshold`` over ``thresholds`` (see :func:`detection_statistics`).

    Parameters
    ----------
    stat : (R, n) or (n,) array_like
        Statistic of R runs; NaN counts as no alarm.
    onset : int
        Epoch index at which the fault starts (>= 1).
    thresholds : (t,) array_like
        The alarm levels (at least one).
    horizon : int
        Epochs after the onset within which an alarm counts as a detection; default 30.
    start : int
        First epoch counted for false alarms; default 0.

    Returns
    -------
    RocCurve
        False-alarm rate, detection rate and mean delay at each threshold.
    """
    th = as_array(thresholds, "thresholds", ndim=1, min_len=1)
    rows = [detection_statistics(stat, onset, t, horizon, start) for t in th]
    return RocCurve(thresholds=th, false_alarm=np.array([r.false_alarm_rate for r in rows]),
                    detection=np.array([r.detection_rate for r in rows]),
                    mean_delay=np.array([r.mean_delay for r in rows]))
