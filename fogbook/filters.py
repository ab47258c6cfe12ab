"""Kalman-filter layer: thin, checked wrappers over filterpy (Book §1.4, §3.2, §5.3), and the
adaptive filters of fault prediction (Book §6.5): the strong tracking Kalman filter (fading
factor, forgetting-factor innovation covariance, multiple fading), the central-difference
Kalman filter (Stirling interpolation, h = sqrt(3)) and the strong-tracking CDKF.

The book estimates FOG random errors (§1.4), alignment errors (§3.2, §5.3) and
integrated-navigation errors (§3.4) with discrete Kalman filters. This module
wraps :class:`filterpy.kalman.KalmanFilter` and
:class:`filterpy.kalman.UnscentedKalmanFilter` so that every filter in fogbook

* validates its model (shapes, finite values, a symmetric positive-definite P0,
  a positive semi-definite Q, a positive-definite R),
* updates the covariance in Joseph form and keeps it symmetric,
* treats NaN measurement components as "not measured" (a row that is all NaN
  is a pure prediction step; a partly NaN row updates with the finite part),
* records innovations, their covariances and the normalised innovation squared.

Equations (discrete linear model x_k = F x_{k-1} + w, z_k = H x_k + v)::

    predict:  x- = F x,  P- = F P F' + Q
    update:   y = z - H x-,  S = H P- H' + R,  K = P- H' S^-1
              x = x- + K y,  P = (I - K H) P- (I - K H)' + K R K'   (Joseph form)
    NIS:      y' S^-1 y  (chi-square with m degrees of freedom if consistent)
    NEES:     e' P^-1 e  (chi-square with n degrees of freedom)
    RTS:      C_k = P_k F_{k+1}' (P-_{k+1})^-1,
              xs_k = x_k + C_k (xs_{k+1} - x-_{k+1}),
              Ps_k = P_k + C_k (Ps_{k+1} - P-_{k+1}) C_k'

filterpy is imported when a filter is built, so ``import fogbook`` stays light.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .validate import as_array, check_positive

__all__ = [
    "LinearKF",
    "KFRun",
    "run_linear",
    "SmootherResult",
    "rts_smooth",
    "nees",
    "nis",
    "chi2_bounds",
    "UKF",
    "UKFRun",
    "run_ukf",
    "check_covariance",
    "check_forgetting_factor",
    "check_weakening_factor",
    "fading_factor",
    "InnovationCovariance",
    "AdaptiveRun",
    "StrongTrackingKF",
    "run_strong_tracking",
    "cdkf_transform",
    "CDKF",
    "run_cdkf",
    "cdkf_transform_batch",
    "BatchRun",
    "run_cdkf_batch",
]


# ----------------------------------------------------------------------------
# model checks
# ----------------------------------------------------------------------------
def check_covariance(P, name: str, dim: int | None = None, *, definite: bool = True,
                     rtol: float = 1e-9) -> np.ndarray:
    """Return ``P`` as a symmetric float matrix; raise ``ValueError`` unless it is a valid covariance.

    Parameters
    ----------
    P : array_like, shape (dim, dim)
        Candidate covariance.
    name : str
        Argument name used in error messages.
    dim : int, optional
        Required size.
    definite : bool
        True: require positive definite (Cholesky succeeds). False: positive
        semi-definite (smallest eigenvalue >= -rtol * largest).
    rtol : float
        Relative tolerance of the symmetry (and semi-definiteness) test.

    Returns
    -------
    numpy.ndarray
        P, symmetrised.

    Raises
    ------
    ValueError
        Unless P is a square (dim x dim), symmetric, positive (semi-)definite matrix.
    """
    P = as_array(P, name, ndim=2)
    if P.shape[0] != P.shape[1]:
        raise ValueError(f"{name} must be square, got shape {P.shape}")
    if dim is not None and P.shape[0] != dim:
        raise ValueError(f"{name} must have shape ({dim}, {dim}), got {P.shape}")
    scale = max(float(np.max(np.abs(P))), np.finfo(float).tiny)
    if np.max(np.abs(P - P.T)) > rtol * scale:
        raise ValueError(f"{name} must be symmetric")
    P = 0.5 * (P + P.T)
    if definite:
        try:
            np.linalg.cholesky(P)
        except np.linalg.LinAlgError:
            raise ValueError(f"{name} must be positive definite") from None
    else:
        w = np.linalg.eigvalsh(P)
        if w[0] < -rtol * max(w[-1], 0.0) - np.finfo(float).tiny:
            raise ValueError(f"{name} must be positive semi-definite (smallest eigenvalue {w[0]:.3g})")
    return P


def _sequence_of_matrices(A, name: str, shape: tuple[int, int], n: int) -> np.ndarray:
    """Return ``A`` as an (n, *shape) array: a constant matrix is broadcast (as a view)."""
    A = as_array(A, name, ndim=(2, 3))
    if A.ndim == 2:
        if A.shape != shape:
            raise ValueError(f"{name} must have shape {shape} or ({n}, {shape[0]}, {shape[1]}), got {A.shape}")
        return np.broadcast_to(A, (n,) + shape)
    if A.shape != (n,) + shape:
        raise ValueError(f"{name} must have shape {shape} or ({n}, {shape[0]}, {shape[1]}), got {A.shape}")
    return A


def _symmetrize(P: np.ndarray) -> np.ndarray:
    return 0.5 * (P + P.T)


# ----------------------------------------------------------------------------
# linear Kalman filter
# ----------------------------------------------------------------------------
class LinearKF:
    """Linear discrete Kalman filter (Joseph-form update, symmetric P) over filterpy.

    Parameters
    ----------
    F : array_like (n, n)
        State transition matrix.
    H : array_like (m, n)
        Measurement matrix.
    Q : array_like (n, n)
        Process-noise covariance (positive semi-definite).
    R : array_like (m, m)
        Measurement-noise covariance (positive definite).
    x0 : array_like (n,)
        Initial state estimate.
    P0 : array_like (n, n)
        Initial covariance (symmetric positive definite).

    Attributes
    ----------
    x, P : current estimate and covariance.
    innov, S : last innovation (NaN where not measured) and its covariance.
    nis : last normalised innovation squared (NaN after a prediction-only step).

    Raises
    ------
    ValueError
        If x0 is empty, or F, H, Q, R, P0 do not fit it (shapes, covariances).
    """

    def __init__(self, F, H, Q, R, x0, P0):
        from filterpy.kalman import KalmanFilter  # lazy: filterpy.kalman costs ~1.5 s to import

        x0 = as_array(x0, "x0", ndim=1)
        n = x0.size
        if n < 1:
            raise ValueError("x0 must hold at least one state")
        F = as_array(F, "F", ndim=2)
        if F.shape != (n, n):
            raise ValueError(f"F must have shape ({n}, {n}) to match x0, got {F.shape}")
        H = as_array(H, "H", ndim=2)
        if H.shape[1] != n:
            raise ValueError(f"H must have {n} columns to match x0, got shape {H.shape}")
        m = H.shape[0]
        self._kf = KalmanFilter(dim_x=n, dim_z=m)
        self._kf.F = F.copy()
        self._kf.H = H.copy()
        self._kf.Q = check_covariance(Q, "Q", n, definite=False)
        self._kf.R = check_covariance(R, "R", m)
        self._kf.x = x0.copy()
        self._kf.P = check_covariance(P0, "P0", n)
        self.dim_x, self.dim_z = n, m
        self.innov = np.full(m, np.nan)
        self.S = np.full((m, m), np.nan)
        self.nis = np.nan

    # state access ---------------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        """Current state estimate (n,)."""
        return self._kf.x

    @x.setter
    def x(self, value) -> None:
        self._kf.x = as_array(value, "x", shape=(self.dim_x,), ndim=1).copy()

    @property
    def P(self) -> np.ndarray:
        """Current covariance (n, n)."""
        return self._kf.P

    @P.setter
    def P(self, value) -> None:
        self._kf.P = check_covariance(value, "P", self.dim_x)

    @property
    def F(self) -> np.ndarray:
        """Default transition matrix."""
        return self._kf.F

    @property
    def H(self) -> np.ndarray:
        """Default measurement matrix."""
        return self._kf.H

    @property
    def Q(self) -> np.ndarray:
        """Default process-noise covariance."""
        return self._kf.Q

    @property
    def R(self) -> np.ndarray:
        """Default measurement-noise covariance."""
        return self._kf.R

    # steps -----------------------------------------------------------------
    def predict(self, F=None, Q=None) -> None:
        """Time update ``x = F x``, ``P = F P F' + Q``.

        Parameters
        ----------
        F : (n, n) array_like, optional
            This step's transition (default the filter's).
        Q : (n, n) array_like, optional
            This step's process noise (default the filter's).
        """
        F = None if F is None else as_array(F, "F", shape=(self.dim_x, self.dim_x), ndim=2)
        Q = None if Q is None else as_array(Q, "Q", shape=(self.dim_x, self.dim_x), ndim=2)
        self._predict(F, Q)

    def _predict(self, F, Q) -> None:
        self._kf.predict(F=F, Q=Q)
        self._kf.P = _symmetrize(self._kf.P)

    def update(self, z, H=None, R=None) -> None:
        """Measurement update with ``z`` (m,); NaN components are not used.

        A fully NaN ``z`` leaves x and P unchanged and sets ``nis`` to NaN.

        Parameters
        ----------
        z : (m,) array_like
            The measurement.
        H : (m, n) array_like, optional
            This step's measurement matrix (default the filter's).
        R : (m, m) array_like, optional
            This step's measurement noise (needed when H has another number of rows).

        Raises
        ------
        ValueError
            If H, R or z do not fit, or z holds inf.
        """
        H = self._kf.H if H is None else as_array(H, "H", ndim=2)
        if H.shape[1] != self.dim_x:
            raise ValueError(f"H must have {self.dim_x} columns, got shape {H.shape}")
        m = H.shape[0]
        if R is None and m != self.dim_z:
            raise ValueError(f"R must be given when H has {m} rows instead of {self.dim_z}")
        R = self._kf.R if R is None else as_array(R, "R", shape=(m, m), ndim=2)
        z = as_array(z, "z", finite=False)
        z = z.reshape(-1)
        if z.size != m:
            raise ValueError(f"z must have {m} components to match H, got {z.size}")
        if np.any(np.isinf(z)):
            raise ValueError("z must not hold inf (use NaN for a missing component)")
        self._update(z, H, R)

    def _update(self, z: np.ndarray, H: np.ndarray, R: np.ndarray) -> None:
        ok = ~np.isnan(z)
        n_ok = int(np.count_nonzero(ok))
        if n_ok == 0:
            m = z.size
            self.innov = np.full(m, np.nan)
            self.S = np.full((m, m), np.nan)
            self.nis = np.nan
            return
        partial = n_ok < z.size
        if partial:
            H, R, z_used = H[ok], R[np.ix_(ok, ok)], z[ok]
        else:
            z_used = z
        kf = self._kf
        kf.update(z_used, R=R, H=H)           # filterpy: Joseph form
        kf.P = _symmetrize(kf.P)
        y = np.asarray(kf.y, dtype=float).reshape(-1)
        S = np.asarray(kf.S, dtype=float)
        self.nis = float(y @ kf.SI @ y)
        if partial:
            m = z.size
            self.innov = np.full(m, np.nan)
            self.S = np.full((m, m), np.nan)
            self.innov[ok] = y
            self.S[np.ix_(ok, ok)] = S
        else:
            self.innov, self.S = y, S


@dataclass(frozen=True)
class KFRun:
    """Result of :func:`run_linear` (n steps, state size d, measurement size m).

    Attributes
    ----------
    x : (n, d) posterior estimates.
    P : (n, d, d) posterior covariances.
    x_prior : (n, d) predictions before each update.
    P_prior : (n, d, d) their covariances.
    innov : (n, m) innovations (NaN where not measured).
    S : (n, m, m) their covariances.
    nis : (n,) normalised innovation squared (NaN on prediction-only steps).
    dof : (n,) number of measured components at each step.
    """

    x: np.ndarray
    P: np.ndarray
    x_prior: np.ndarray
    P_prior: np.ndarray
    innov: np.ndarray
    S: np.ndarray
    nis: np.ndarray
    dof: np.ndarray

    @property
    def std(self) -> np.ndarray:
        """(n, d) posterior standard deviations sqrt(diag P)."""
        return np.sqrt(np.einsum("kii->ki", self.P))


def run_linear(F, H, Q, R, x0, P0, zs) -> KFRun:
    """Run a linear Kalman filter over the measurement rows ``zs``.

    Each step k predicts from step k-1 (``x0, P0`` describe the state one step
    before ``zs[0]``) and then updates with ``zs[k]``. NaN entries mean "not
    measured"; an all-NaN row is a prediction-only step.

    Parameters
    ----------
    F, Q : array_like (d, d) or (n, d, d)
        Transition matrix and process-noise covariance, constant or per step
        (``F[k]`` maps step k-1 to step k).
    H, R : array_like (m, d)/(m, m) or (n, m, d)/(n, m, m)
        Measurement model, constant or per step.
    x0, P0 : array_like (d,), (d, d)
        Initial estimate and covariance (P0 symmetric positive definite).
    zs : array_like (n, m) or (n,) when m == 1
        Measurements.

    Returns
    -------
    KFRun

    Raises
    ------
    ValueError
        If ``zs`` is empty or holds inf, or the model does not fit (as :class:`LinearKF`).
    """
    x0 = as_array(x0, "x0", ndim=1)
    d = x0.size
    zs = as_array(zs, "zs", ndim=(1, 2), finite=False)
    if np.any(np.isinf(zs)):
        raise ValueError("zs must not hold inf (use NaN for a missing measurement)")
    if zs.ndim == 1:
        zs = zs[:, None]
    n, m = zs.shape
    if n < 1:
        raise ValueError("zs needs at least 1 row")
    Fs = _sequence_of_matrices(F, "F", (d, d), n)
    Qs = _sequence_of_matrices(Q, "Q", (d, d), n)
    Hs = _sequence_of_matrices(H, "H", (m, d), n)
    Rs = _sequence_of_matrices(R, "R", (m, m), n)
    for name, arr in (("Q", Qs), ("R", Rs)):
        # validate every distinct matrix once (a broadcast constant is checked once)
        mats = arr[:1] if arr.strides[0] == 0 else arr
        for A in mats:
            check_covariance(A, name, definite=(name == "R"))
    kf = LinearKF(Fs[0], Hs[0], Qs[0], Rs[0], x0, P0)
    out_x = np.empty((n, d))
    out_P = np.empty((n, d, d))
    pri_x = np.empty((n, d))
    pri_P = np.empty((n, d, d))
    innov = np.full((n, m), np.nan)
    S = np.full((n, m, m), np.nan)
    nis_ = np.full(n, np.nan)
    for k in range(n):
        kf._predict(Fs[k], Qs[k])
        pri_x[k] = kf.x
        pri_P[k] = kf.P
        kf._update(zs[k], Hs[k], Rs[k])
        out_x[k] = kf.x
        out_P[k] = kf.P
        innov[k] = kf.innov
        S[k] = kf.S
        nis_[k] = kf.nis
    dof = np.count_nonzero(~np.isnan(zs), axis=1)
    return KFRun(out_x, out_P, pri_x, pri_P, innov, S, nis_, dof)


@dataclass(frozen=True)
class SmootherResult:
    """Rauch–Tung–Striebel smoothed estimates.

    Attributes
    ----------
    x : (n, d) smoothed estimates.
    P : (n, d, d) their covariances.
    gain : (n, d, d) the smoother gains C.
    """

    x: np.ndarray
    P: np.ndarray
    gain: np.ndarray

    @property
    def std(self) -> np.ndarray:
        """(n, d) smoothed standard deviations."""
        return np.sqrt(np.einsum("kii->ki", self.P))


def rts_smooth(run: KFRun, F) -> SmootherResult:
    """Rauch–Tung–Striebel fixed-interval smoother over a :func:`run_linear` result.

    Parameters
    ----------
    run : KFRun
        Forward filter result (its stored predictions are reused, so Q is not needed).
    F : array_like (d, d) or (n, d, d)
        The same transition matrices given to :func:`run_linear`.

    Returns
    -------
    SmootherResult
        ``x[k]``, ``P[k]`` condition on all n measurements.

    Raises
    ------
    TypeError
        If ``run`` is not a KFRun.
    """
    if not isinstance(run, KFRun):
        raise TypeError(f"run must be a KFRun from run_linear, got {type(run).__name__}")
    n, d = run.x.shape
    Fs = _sequence_of_matrices(F, "F", (d, d), n)
    xs = run.x.copy()
    Ps = run.P.copy()
    C = np.zeros((n, d, d))
    for k in range(n - 2, -1, -1):
        Fn = Fs[k + 1]
        # C = P F' (P-)^-1, computed as a solve with the symmetric P-
        C[k] = np.linalg.solve(run.P_prior[k + 1], Fn @ run.P[k]).T
        xs[k] = run.x[k] + C[k] @ (xs[k + 1] - run.x_prior[k + 1])
        Ps[k] = _symmetrize(run.P[k] + C[k] @ (Ps[k + 1] - run.P_prior[k + 1]) @ C[k].T)
    return SmootherResult(xs, Ps, C)


# ----------------------------------------------------------------------------
# consistency
# ----------------------------------------------------------------------------
def _quadratic_form(v, M, name_v: str, name_M: str) -> np.ndarray:
    v = as_array(v, name_v, finite=False)
    M = as_array(M, name_M, finite=False)
    if v.ndim == 0 or M.ndim < 2 or M.shape[-1] != M.shape[-2] or M.shape[-1] != v.shape[-1]:
        raise ValueError(f"{name_v} (..., m) and {name_M} (..., m, m) do not match: {v.shape}, {M.shape}")
    out = np.full(np.broadcast_shapes(v.shape[:-1], M.shape[:-2]), np.nan)
    vv, MM = np.broadcast_to(v, out.shape + v.shape[-1:]), np.broadcast_to(M, out.shape + M.shape[-2:])
    ok = np.all(np.isfinite(vv), axis=-1) & np.all(np.isfinite(MM), axis=(-2, -1))
    if np.any(ok):
        sol = np.linalg.solve(MM[ok], vv[ok][..., None])[..., 0]
        out[ok] = np.einsum("...i,...i->...", vv[ok], sol)
    return out


def nees(err, P) -> np.ndarray:
    """Normalised estimation error squared ``e' P^-1 e`` over leading axes.

    Parameters
    ----------
    err : array_like (..., d)
        Estimation errors (estimate minus truth).
    P : array_like (..., d, d)
        Covariances reported by the filter.

    Returns
    -------
    ndarray (...,)
        Chi-square distributed with d degrees of freedom if the filter is
        consistent; NaN where ``err`` or ``P`` is not finite.
    """
    return _quadratic_form(err, P, "err", "P")


def nis(innov, S) -> np.ndarray:
    """Normalised innovation squared ``y' S^-1 y`` over leading axes (NaN rows give NaN).

    Parameters
    ----------
    innov : (..., m) array_like
        Innovations y.
    S : (..., m, m) array_like
        Their covariances.

    Returns
    -------
    numpy.ndarray
        (...,) NIS.
    """
    return _quadratic_form(innov, S, "innov", "S")


def chi2_bounds(dof: int, n_runs: int = 1, prob: float = 0.95) -> tuple[float, float]:
    """Two-sided ``prob`` interval of the mean of ``n_runs`` chi-square(dof) values.

    n_runs * mean ~ chi2(n_runs * dof), so the interval of the averaged NEES/NIS is
    ``chi2.ppf([(1-prob)/2, (1+prob)/2], n_runs*dof) / n_runs``.

    Parameters
    ----------
    dof : int
        Degrees of freedom of one value.
    n_runs : int
        Values averaged.
    prob : float
        Two-sided probability, in (0, 1).

    Returns
    -------
    (float, float)
        The interval.

    Raises
    ------
    ValueError
        If ``prob`` is outside (0, 1).
    """
    from scipy.stats import chi2  # lazy: scipy.stats costs ~0.3 s to import

    dof = check_positive(dof, "dof")
    n_runs = check_positive(n_runs, "n_runs")
    if not 0 < prob < 1:
        raise ValueError(f"prob must be in (0, 1), got {prob}")
    lo, hi = chi2.ppf([(1 - prob) / 2, (1 + prob) / 2], n_runs * dof) / n_runs
    return float(lo), float(hi)


# ----------------------------------------------------------------------------
# unscented Kalman filter
# ----------------------------------------------------------------------------
class UKF:
    """Unscented Kalman filter over filterpy's ``UnscentedKalmanFilter`` (Merwe scaled sigma points).

    Parameters
    ----------
    fx : callable ``fx(x, dt, **kw) -> x_next``
        State transition function.
    hx : callable ``hx(x, **kw) -> z``
        Measurement function returning an (m,) vector.
    Q, R : array_like
        Process (d, d, positive semi-definite) and measurement (m, m, positive
        definite) noise covariances.
    x0, P0 : array_like
        Initial estimate and symmetric positive-definite covariance.
    dt : float
        Step passed to ``fx``.
    alpha, beta, kappa : float
        Sigma-point spread parameters (alpha in (0, 1], beta = 2 optimal for
        Gaussian priors).

    Notes
    -----
    For a linear model the unscented transform is exact, so the UKF reproduces
    the linear Kalman filter (to 1e-14 with alpha = 0.5; the sigma-point weights
    grow as 1/alpha^2, so alpha = 1e-3 loses about 1e-9 relative to cancellation);
    the covariance is symmetrised after every step.

    Raises
    ------
    TypeError
        If ``fx`` or ``hx`` is not callable.
    """

    def __init__(self, fx: Callable, hx: Callable, Q, R, x0, P0, dt: float = 1.0,
                 alpha: float = 1e-3, beta: float = 2.0, kappa: float = 0.0):
        from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter  # lazy: as LinearKF

        if not callable(fx):
            raise TypeError("fx must be callable fx(x, dt)")
        if not callable(hx):
            raise TypeError("hx must be callable hx(x)")
        x0 = as_array(x0, "x0", ndim=1)
        d = x0.size
        R = as_array(R, "R", ndim=2)
        m = R.shape[0]
        dt = check_positive(dt, "dt")
        alpha = check_positive(alpha, "alpha")
        points = MerweScaledSigmaPoints(d, alpha=alpha, beta=float(beta), kappa=float(kappa))
        self._ukf = UnscentedKalmanFilter(dim_x=d, dim_z=m, dt=dt, hx=hx, fx=fx, points=points)
        self._ukf.x = x0.copy()
        self._ukf.P = check_covariance(P0, "P0", d)
        self._ukf.Q = check_covariance(Q, "Q", d, definite=False)
        self._ukf.R = check_covariance(R, "R", m)
        self.dim_x, self.dim_z = d, m
        self.innov = np.full(m, np.nan)
        self.S = np.full((m, m), np.nan)
        self.nis = np.nan

    @property
    def x(self) -> np.ndarray:
        """Current state estimate."""
        return self._ukf.x

    @property
    def P(self) -> np.ndarray:
        """Current covariance."""
        return self._ukf.P

    def predict(self, dt: float | None = None, **fx_args) -> None:
        """Propagate sigma points through ``fx``.

        Parameters
        ----------
        dt : float, optional
            Step (default the filter's).
        **fx_args
            Passed to ``fx``.
        """
        self._ukf.predict(dt=dt, **fx_args)
        self._ukf.P = _symmetrize(self._ukf.P)

    def update(self, z, R=None, **hx_args) -> None:
        """Measurement update; an all-NaN ``z`` skips the update (partial NaN is not supported).

        Parameters
        ----------
        z : (m,) array_like
            The measurement.
        R : (m, m) array_like, optional
            This step's measurement noise.
        **hx_args
            Passed to ``hx``.

        Raises
        ------
        ValueError
            If ``z`` has the wrong size or is partly NaN.
        """
        z = as_array(z, "z", finite=False).reshape(-1)
        if z.size != self.dim_z:
            raise ValueError(f"z must have {self.dim_z} components, got {z.size}")
        if np.all(np.isnan(z)):
            self.innov = np.full(self.dim_z, np.nan)
            self.S = np.full((self.dim_z, self.dim_z), np.nan)
            self.nis = np.nan
            return
        if not np.all(np.isfinite(z)):
            raise ValueError("z must be all finite or all NaN for the UKF")
        R = None if R is None else check_covariance(R, "R", self.dim_z)
        self._ukf.update(z, R=R, **hx_args)
        self._ukf.P = _symmetrize(self._ukf.P)
        self.innov = np.asarray(self._ukf.y, dtype=float).reshape(-1).copy()
        self.S = np.asarray(self._ukf.S, dtype=float).copy()
        self.nis = float(self.innov @ np.linalg.solve(self.S, self.innov))


@dataclass(frozen=True)
class UKFRun:
    """Result of :func:`run_ukf`.

    Attributes
    ----------
    x : (n, d) estimates.
    P : (n, d, d) covariances.
    innov : (n, m) innovations.
    nis : (n,) normalised innovation squared.
    """

    x: np.ndarray
    P: np.ndarray
    innov: np.ndarray
    nis: np.ndarray


def run_ukf(ukf: UKF, zs) -> UKFRun:
    """Predict-then-update ``ukf`` over the rows of ``zs`` (all-NaN rows: predict only).

    Parameters
    ----------
    ukf : UKF
        The filter (changed in place).
    zs : (n, m) array_like
        Measurements.

    Returns
    -------
    UKFRun
        The estimates.

    Raises
    ------
    TypeError
        If ``ukf`` is not a UKF.
    """
    if not isinstance(ukf, UKF):
        raise TypeError(f"ukf must be a fogbook.filters.UKF, got {type(ukf).__name__}")
    zs = as_array(zs, "zs", ndim=(1, 2), finite=False)
    if zs.ndim == 1:
        zs = zs[:, None]
    n = zs.shape[0]
    xs = np.empty((n, ukf.dim_x))
    Ps = np.empty((n, ukf.dim_x, ukf.dim_x))
    innov = np.full((n, ukf.dim_z), np.nan)
    nis_ = np.full(n, np.nan)
    for k in range(n):
        ukf.predict()
        ukf.update(zs[k])
        xs[k], Ps[k], innov[k], nis_[k] = ukf.x, ukf.P, ukf.innov, ukf.nis
    return UKFRun(xs, Ps, innov, nis_)


# ----------------------------------------------------------------------------
# strong tracking filter (Book §6.5.2)
# ----------------------------------------------------------------------------
def check_forgetting_factor(rho) -> float:
    """``rho`` as a float, checked to lie in (0, 1].

    Parameters
    ----------
    rho : float
        The forgetting factor.

    Returns
    -------
    float
        rho.

    Raises
    ------
    TypeError
        If ``rho`` is not a real number.
    ValueError
        Unless 0 < rho <= 1.
    """
    if isinstance(rho, bool) or not isinstance(rho, (int, float, np.floating, np.integer)):
        raise TypeError(f"rho must be a real number in (0, 1], got {type(rho).__name__}")
    rho = float(rho)
    if not (0.0 < rho <= 1.0):
        raise ValueError(f"rho (forgetting factor) must be in (0, 1], got {rho}")
    return rho


def check_weakening_factor(beta) -> float:
    """``beta`` as a float, checked to be >= 1 (the softening factor).

    Parameters
    ----------
    beta : float
        The weakening factor.

    Returns
    -------
    float
        beta.

    Raises
    ------
    TypeError
        If ``beta`` is not a real number.
    ValueError
        Unless beta >= 1.
    """
    if isinstance(beta, bool) or not isinstance(beta, (int, float, np.floating, np.integer)):
        raise TypeError(f"beta must be a real number >= 1, got {type(beta).__name__}")
    beta = float(beta)
    if not (np.isfinite(beta) and beta >= 1.0):
        raise ValueError(f"beta (weakening factor) must be >= 1, got {beta}")
    return beta


def fading_factor(V, F, P, H, Q, R, beta: float = 1.0) -> float:
    """Suboptimal fading factor of the strong tracking filter (Book §6.5.2).

    lambda = max(1, tr N / tr M), with

        N = V - H Q H' - beta R,     M = H F P F' H',

    where V is the estimate of the innovation covariance (see :class:`InnovationCovariance`),
    P the previous posterior covariance and beta >= 1 a weakening (softening) factor that makes
    the estimate smoother. lambda > 1 inflates the predicted covariance
    P- = lambda F P F' + Q so that the gain follows an abrupt change (the orthogonality
    principle: the filter keeps its innovations white).

    Parameters
    ----------
    V : (m, m) innovation covariance estimate.
    F : (n, n) transition matrix.
    P : (n, n) posterior covariance of the previous step.
    H : (m, n) measurement matrix.
    Q : (n, n) process noise.
    R : (m, m) measurement noise.
    beta : float >= 1.

    Returns
    -------
    float
        lambda >= 1.

    Raises
    ------
    ValueError
        If ``H`` does not have the columns of ``P``.
    """
    beta = check_weakening_factor(beta)
    P = check_covariance(P, "P", definite=False)
    n = P.shape[0]
    F = as_array(F, "F", ndim=2, shape=(n, n))
    H = as_array(H, "H", ndim=2)
    if H.shape[1] != n:
        raise ValueError(f"H must have {n} columns to match P, got shape {H.shape}")
    m = H.shape[0]
    V = as_array(V, "V", ndim=2, shape=(m, m))
    Q = check_covariance(Q, "Q", n, definite=False)
    R = check_covariance(R, "R", m)
    return _fading_factor(V, F, P, H, Q, R, beta)


def _fading_factor(V, F, P, H, Q, R, beta: float) -> float:
    """:func:`fading_factor` on checked arrays (the filters' inner loop)."""
    N = V - H @ Q @ H.T - beta * R
    M = H @ F @ P @ F.T @ H.T
    tr_m = float(np.trace(M))
    if not tr_m > 0:
        raise ValueError("M = H F P F' H' has zero trace: the fading factor is undefined (P or H is zero)")
    return max(1.0, float(np.trace(N)) / tr_m)


class InnovationCovariance:
    """Recursive innovation-covariance estimate with forgetting factor rho (Book §6.5.2).

        V_1 = g_1 g_1',    V_k = (rho V_{k-1} + g_k g_k') / (1 + rho),   0 < rho <= 1

    (rho = 0.95 is the usual choice: older innovations are forgotten geometrically).

    Parameters
    ----------
    rho : float
        Forgetting factor in (0, 1].
    """

    def __init__(self, rho: float = 0.95):
        self.rho = check_forgetting_factor(rho)
        self.V: np.ndarray | None = None

    def update(self, innov) -> np.ndarray:
        """Add the innovation ``innov`` and return the new estimate V_k.

        Parameters
        ----------
        innov : (m,) array_like
            The innovation g_k.

        Returns
        -------
        numpy.ndarray
            (m, m) V_k.

        Raises
        ------
        ValueError
            If ``innov`` has another size than the estimate.
        """
        g = as_array(innov, "innov", ndim=1)
        gg = np.outer(g, g)
        if self.V is None:
            self.V = gg
        else:
            if self.V.shape != gg.shape:
                raise ValueError(f"innov must have {self.V.shape[0]} components, got {g.size}")
            self.V = (self.rho * self.V + gg) / (1.0 + self.rho)
        return self.V


def _solve_spd(S: np.ndarray, B: np.ndarray, name: str = "S") -> np.ndarray:
    """S^-1 B for a symmetric positive-definite S; ``ValueError`` naming S when it is singular."""
    try:
        c = np.linalg.cholesky(S)
    except np.linalg.LinAlgError:
        raise ValueError(f"innovation covariance {name} is singular or not positive definite") from None
    y = np.linalg.solve(c, B)
    return np.linalg.solve(c.T, y)


@dataclass(frozen=True)
class AdaptiveRun:
    """Result of an adaptive filter run.

    Attributes
    ----------
    x : (n, d) estimates.
    P : (n, d, d) covariances.
    innov : (n, m) innovations.
    S : (n, m, m) their covariances.
    nis : (n,) normalised innovation squared.
    lam : (n, d) fading factors (one column for a single fading factor, repeated).
    """

    x: np.ndarray
    P: np.ndarray
    innov: np.ndarray
    S: np.ndarray
    nis: np.ndarray
    lam: np.ndarray

    def summary(self) -> str:
        """One line: steps, mean NIS and the largest fading factor.

        Returns
        -------
        str
            The line.
        """
        return (f"{self.x.shape[0]} steps, mean NIS {np.nanmean(self.nis):.3g}, "
                f"max fading factor {np.max(self.lam):.3g}")


class StrongTrackingKF:
    """Strong tracking Kalman filter (Zhou Donghua's suboptimal fading filter; Book §6.5.2).

    Each step (x_{k-1}, P_{k-1} -> x_k, P_k):

        x- = F x,   g = z - H x-,   V = forgetting-factor estimate of E[g g'] (rho)
        lambda = max(1, tr(V - H Q H' - beta R) / tr(H F P F' H'))      (fading_factor)
        P- = lambda F P F' + Q
        S = H P- H' + R,  K = P- H' S^-1,  x = x- + K g,  P = (I - K H) P- (I - K H)' + K R K'

    With ``alpha`` (n,) the multiple-fading variant is used: lambda_i = max(1, alpha_i c) with
    c = tr N / sum_i alpha_i M_ii (M = H F P F' H' written in state space as F P F' weighted by
    H'H, see notes) and P- = L F P F' L + Q with L = diag(sqrt(lambda_i)) (the symmetric form of
    Zhou's Lambda F P F'). ``alpha`` states a priori which states change fast (alpha_i > 1).

    Parameters
    ----------
    F, H, Q, R, x0, P0 : linear model and initial state (as :class:`LinearKF`).
    rho : forgetting factor in (0, 1].
    beta : weakening factor >= 1.
    alpha : optional (n,) positive weights of the multiple fading factors.

    Raises
    ------
    ValueError
        For an invalid model (as :class:`LinearKF`), ``rho`` or ``beta``, or a non-positive ``alpha``.

    Notes
    -----
    For the multiple-fading factor, M_ii is the i-th diagonal entry of
    F P F' (H'H) (the state-space projection of H F P F' H': tr(H F P F' H') = tr(F P F' H'H)),
    so that with alpha = 1 the common factor c is the single fading factor.
    """

    def __init__(self, F, H, Q, R, x0, P0, rho: float = 0.95, beta: float = 1.0, alpha=None):
        self._kf = LinearKF(F, H, Q, R, x0, P0)   # validates the model
        self.innov_cov = InnovationCovariance(rho)
        self.beta = check_weakening_factor(beta)
        n = self._kf.dim_x
        if alpha is None:
            self.alpha = None
        else:
            a = as_array(alpha, "alpha", ndim=1, shape=(n,))
            if np.any(a <= 0):
                raise ValueError("alpha must be > 0 (one weight per state)")
            self.alpha = a
        self.lam = np.ones(n)
        self.innov = np.full(self._kf.dim_z, np.nan)
        self.S = np.full((self._kf.dim_z,) * 2, np.nan)
        self.nis = np.nan

    @property
    def x(self) -> np.ndarray:
        """Current estimate."""
        return self._kf.x

    @property
    def P(self) -> np.ndarray:
        """Current covariance."""
        return self._kf.P

    def _lambda(self, V, F, P, H, Q, R) -> np.ndarray:
        n = P.shape[0]
        if self.alpha is None:
            return np.full(n, _fading_factor(V, F, P, H, Q, R, self.beta))
        N = V - H @ Q @ H.T - self.beta * R
        Mdiag = np.diag(F @ P @ F.T @ H.T @ H)
        denom = float(np.sum(self.alpha * Mdiag))
        if not denom > 0:
            raise ValueError("sum(alpha_i M_ii) is zero: the multiple fading factors are undefined")
        c = float(np.trace(N)) / denom
        return np.maximum(1.0, self.alpha * c)

    def step(self, z) -> None:
        """Predict and update with ``z``; an all-NaN ``z`` is a prediction-only step (lambda = 1).

        Parameters
        ----------
        z : (m,) array_like
            The measurement.

        Raises
        ------
        ValueError
            If ``z`` has the wrong size or is partly NaN.
        """
        kf = self._kf._kf
        F, H, Q, R = kf.F, kf.H, kf.Q, kf.R
        z = as_array(z, "z", finite=False).reshape(-1)
        if z.size != H.shape[0]:
            raise ValueError(f"z must have {H.shape[0]} components, got {z.size}")
        x_prior = F @ kf.x
        P_prev = kf.P
        if np.all(np.isnan(z)):
            self.lam = np.ones(P_prev.shape[0])
            kf.x, kf.P = x_prior, _symmetrize(F @ P_prev @ F.T + Q)
            self.innov, self.nis = np.full(z.size, np.nan), np.nan
            self.S = np.full((z.size, z.size), np.nan)
            return
        if not np.all(np.isfinite(z)):
            raise ValueError("z must be all finite or all NaN for the strong tracking filter")
        g = z - H @ x_prior
        V = self.innov_cov.update(g)
        lam = self._lambda(V, F, P_prev, H, Q, R)
        L = np.sqrt(lam)
        P_prior = _symmetrize(L[:, None] * (F @ P_prev @ F.T) * L[None, :] + Q)
        S = _symmetrize(H @ P_prior @ H.T + R)
        K = _solve_spd(S, H @ P_prior).T
        IKH = np.eye(P_prior.shape[0]) - K @ H
        kf.x = x_prior + K @ g
        kf.P = _symmetrize(IKH @ P_prior @ IKH.T + K @ R @ K.T)
        self.lam, self.innov, self.S = lam, g, S
        self.nis = float(g @ _solve_spd(S, g))


def _run_adaptive(filt, zs) -> AdaptiveRun:
    zs = as_array(zs, "zs", ndim=(1, 2), finite=False)
    if zs.ndim == 1:
        zs = zs[:, None]
    n = zs.shape[0]
    d = filt.x.size
    m = zs.shape[1]
    out = dict(x=np.empty((n, d)), P=np.empty((n, d, d)), innov=np.full((n, m), np.nan),
               S=np.full((n, m, m), np.nan), nis=np.full(n, np.nan), lam=np.ones((n, d)))
    for k in range(n):
        filt.step(zs[k])
        out["x"][k], out["P"][k] = filt.x, filt.P
        out["innov"][k], out["S"][k], out["nis"][k], out["lam"][k] = filt.innov, filt.S, filt.nis, filt.lam
    return AdaptiveRun(**out)


def run_strong_tracking(F, H, Q, R, x0, P0, zs, rho: float = 0.95, beta: float = 1.0, alpha=None) -> AdaptiveRun:
    """Run a :class:`StrongTrackingKF` over the rows of ``zs`` (all-NaN rows: predict only).

    Parameters
    ----------
    F, H, Q, R, x0, P0 : array_like
        Linear model and initial state (as :class:`LinearKF`).
    zs : (n, m) array_like
        Measurements.
    rho : float
        Forgetting factor in (0, 1].
    beta : float
        Weakening factor >= 1.
    alpha : (d,) array_like, optional
        Weights of the multiple fading factors.

    Returns
    -------
    AdaptiveRun
        The estimates and fading factors.
    """
    return _run_adaptive(StrongTrackingKF(F, H, Q, R, x0, P0, rho=rho, beta=beta, alpha=alpha), zs)


# ----------------------------------------------------------------------------
# central-difference Kalman filter (Book §6.5.3)
# ----------------------------------------------------------------------------
def cdkf_transform(fx: Callable, mean, cov, h: float = float(np.sqrt(3.0))):
    """Second-order Stirling-interpolation transform of ``y = fx(x)``, x ~ N(mean, cov) (Book §6.5.3).

    With S the lower Cholesky factor of cov (columns s_j), the 2n + 1 points
    x_0 = mean, x_{+-j} = mean +- h s_j and y_0, y_{+-j} their images::

        y_bar = (h^2 - n)/h^2 y_0 + 1/(2 h^2) sum_j (y_{+j} + y_{-j})
        P_yy  = 1/(4 h^2) sum_j (y_{+j} - y_{-j})(...)'
              + (h^2 - 1)/(4 h^4) sum_j (y_{+j} + y_{-j} - 2 y_0)(...)'
        P_xy  = 1/(2 h) sum_j s_j (y_{+j} - y_{-j})'

    h^2 = 3 (the kurtosis of a Gaussian) is optimal; with it the transform is exact for
    quadratic scalar functions of a Gaussian x (e.g. y = x^2: mean m^2 + P, variance
    4 m^2 P + 2 P^2, cross-covariance 2 m P) and exact for linear functions at any h.

    Parameters
    ----------
    fx : callable (n,) -> (m,)
    mean : (n,) array_like.
    cov : (n, n) positive semi-definite.
    h : interval length > 0.

    Returns
    -------
    (y_mean (m,), P_yy (m, m), P_xy (n, m))

    Raises
    ------
    TypeError
        If ``fx`` is not callable.
    ValueError
        If ``fx`` returns arrays of different shapes, or ``cov`` is not a covariance.
    """
    if not callable(fx):
        raise TypeError("fx must be callable fx(x) -> y")
    mean = as_array(mean, "mean", ndim=1)
    n = mean.size
    cov = check_covariance(cov, "cov", n, definite=False)
    h = check_positive(h, "h")
    try:
        S = np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:   # semi-definite: symmetric square root from the eigen-decomposition
        w, U = np.linalg.eigh(cov)
        S = U * np.sqrt(np.clip(w, 0.0, None))
    y0 = np.atleast_1d(np.asarray(fx(mean), dtype=float))
    yp = np.array([np.atleast_1d(np.asarray(fx(mean + h * S[:, j]), dtype=float)) for j in range(n)])
    ym = np.array([np.atleast_1d(np.asarray(fx(mean - h * S[:, j]), dtype=float)) for j in range(n)])
    if yp.shape[1:] != y0.shape or ym.shape[1:] != y0.shape:
        raise ValueError("fx must return arrays of one shape at every point")
    h2 = h * h
    y_mean = (h2 - n) / h2 * y0 + (yp + ym).sum(axis=0) / (2.0 * h2)
    d1 = yp - ym                       # (n, m) first differences
    d2 = yp + ym - 2.0 * y0            # (n, m) second differences
    P_yy = d1.T @ d1 / (4.0 * h2) + (h2 - 1.0) / (4.0 * h2 * h2) * (d2.T @ d2)
    P_xy = S @ d1 / (2.0 * h)
    return y_mean, _symmetrize(P_yy), P_xy


class CDKF:
    """Central-difference Kalman filter (Stirling interpolation; Book §6.5.3), optionally strong tracking.

    Model x_k = fx(x_{k-1}) + w (Q), z_k = hx(x_k) + v (R). Each step:

        x-, Pf = cdkf_transform(fx, x, P)[:2];   P- = lambda Pf + Q
        z-, Pzz, Pxz = cdkf_transform(hx, x-, P-);   S = Pzz + R
        K = Pxz S^-1,  x = x- + K (z - z-),  P = P- - K S K'

    With ``strong_tracking=True`` (the strong-tracking CDKF) lambda comes from
    :func:`fading_factor` with the statistically linearised matrices
    H~ = Pxz' (P-)^-1 (from a first pass with lambda = 1), F P F' -> Pf:
    lambda = max(1, tr(V - H~ Q H~' - beta R) / tr(H~ Pf H~')), and the measurement transform
    is repeated with the inflated P-. On a linear model H~ = H, so the CDKF equals the Kalman
    filter and the strong-tracking CDKF equals :class:`StrongTrackingKF`.

    Parameters
    ----------
    fx : callable x -> x_next.
    hx : callable x -> z (m,).
    Q, R, x0, P0 : covariances and initial state.
    h : Stirling interval (sqrt(3)).
    strong_tracking : bool, use the fading factor.
    rho, beta : as StrongTrackingKF.

    Raises
    ------
    TypeError
        If ``fx`` or ``hx`` is not callable.
    """

    def __init__(self, fx: Callable, hx: Callable, Q, R, x0, P0, h: float = float(np.sqrt(3.0)),
                 strong_tracking: bool = False, rho: float = 0.95, beta: float = 1.0):
        if not callable(fx):
            raise TypeError("fx must be callable fx(x)")
        if not callable(hx):
            raise TypeError("hx must be callable hx(x)")
        self.fx, self.hx = fx, hx
        self.x = as_array(x0, "x0", ndim=1).copy()
        n = self.x.size
        self.P = check_covariance(P0, "P0", n)
        self.Q = check_covariance(Q, "Q", n, definite=False)
        R = as_array(R, "R", ndim=2)
        self.R = check_covariance(R, "R", R.shape[0])
        self.h = check_positive(h, "h")
        self.strong_tracking = bool(strong_tracking)
        self.innov_cov = InnovationCovariance(rho)
        self.beta = check_weakening_factor(beta)
        m = self.R.shape[0]
        self.lam = 1.0
        self.innov = np.full(m, np.nan)
        self.S = np.full((m, m), np.nan)
        self.nis = np.nan

    def _measure(self, x_prior, P_prior):
        z_pred, Pzz, Pxz = cdkf_transform(self.hx, x_prior, P_prior, self.h)
        if z_pred.size != self.R.shape[0]:
            raise ValueError(f"hx must return {self.R.shape[0]} components, got {z_pred.size}")
        return z_pred, _symmetrize(Pzz + self.R), Pxz

    def predict_ahead(self, steps: int) -> tuple[np.ndarray, np.ndarray]:
        """Mean (steps, n) and covariances (steps, n, n) of the next ``steps`` states (Book §6.5.4).

        The current estimate is propagated through ``fx`` by the Stirling transform,
        P_{j+1} = lambda_j P_f + Q with the latest fading factor on the first step only
        (the filter's present view of how fast the system changes); the filter is not changed.

        Parameters
        ----------
        steps : int
            Steps ahead, >= 1.

        Returns
        -------
        mean : (steps, n) numpy.ndarray
            Predicted states.
        cov : (steps, n, n) numpy.ndarray
            Their covariances.

        Raises
        ------
        ValueError
            If ``steps`` is not an integer >= 1.
        """
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
        n = self.x.size
        means, covs = np.empty((steps, n)), np.empty((steps, n, n))
        x, P = self.x, self.P
        for j in range(steps):
            x, Pf, _ = cdkf_transform(self.fx, x, P, self.h)
            P = _symmetrize((self.lam if j == 0 else 1.0) * Pf + self.Q)
            means[j], covs[j] = x, P
        return means, covs

    def step(self, z) -> None:
        """Predict through fx and update with ``z`` (all-NaN z: predict only).

        Parameters
        ----------
        z : (m,) array_like
            The measurement.

        Raises
        ------
        ValueError
            If ``z`` or fx's output has the wrong size, or ``z`` is partly NaN.
        """
        z = as_array(z, "z", finite=False).reshape(-1)
        m = self.R.shape[0]
        if z.size != m:
            raise ValueError(f"z must have {m} components, got {z.size}")
        x_prior, Pf, _ = cdkf_transform(self.fx, self.x, self.P, self.h)
        if x_prior.size != self.x.size:
            raise ValueError(f"fx must return {self.x.size} components, got {x_prior.size}")
        P_prior = _symmetrize(Pf + self.Q)
        self.lam = 1.0
        if np.all(np.isnan(z)):
            self.x, self.P = x_prior, P_prior
            self.innov, self.S, self.nis = np.full(m, np.nan), np.full((m, m), np.nan), np.nan
            return
        if not np.all(np.isfinite(z)):
            raise ValueError("z must be all finite or all NaN for the CDKF")
        z_pred, S, Pxz = self._measure(x_prior, P_prior)
        g = z - z_pred
        if self.strong_tracking:
            V = self.innov_cov.update(g)
            H_lin = _solve_spd(P_prior, Pxz, name="P-").T          # H~ = Pxz' (P-)^-1
            self.lam = _fading_factor(V, np.eye(x_prior.size), Pf, H_lin, self.Q, self.R, self.beta)
            if self.lam > 1.0:
                P_prior = _symmetrize(self.lam * Pf + self.Q)
                z_pred, S, Pxz = self._measure(x_prior, P_prior)
                g = z - z_pred
        K = _solve_spd(S, Pxz.T).T
        self.x = x_prior + K @ g
        self.P = _symmetrize(P_prior - K @ S @ K.T)
        self.innov, self.S = g, S
        self.nis = float(g @ _solve_spd(S, g))


def run_cdkf(filt: CDKF, zs) -> AdaptiveRun:
    """Run a :class:`CDKF` over the rows of ``zs``.

    Parameters
    ----------
    filt : CDKF
        The filter (changed in place).
    zs : (n, m) array_like
        Measurements (all-NaN rows: predict only).

    Returns
    -------
    AdaptiveRun
        The estimates; ``lam`` holds the fading factor (1 without strong tracking).

    Raises
    ------
    TypeError
        If ``filt`` is not a CDKF.
    """
    if not isinstance(filt, CDKF):
        raise TypeError(f"filt must be a fogbook.filters.CDKF, got {type(filt).__name__}")
    return _run_adaptive(filt, zs)


# ----------------------------------------------------------------------------
# many runs at once: the CDKF and strong-tracking CDKF over a stack of R runs (Monte Carlo)
# ----------------------------------------------------------------------------
def _batch_sqrt(cov: np.ndarray) -> np.ndarray:
    """(R, n, n) square roots S S' = cov: Cholesky, or the eigen-decomposition root where that fails."""
    try:
        return np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:
        out = np.empty_like(cov)
        for r in range(cov.shape[0]):
            try:
                out[r] = np.linalg.cholesky(cov[r])
            except np.linalg.LinAlgError:   # semi-definite: symmetric root, as cdkf_transform
                w, U = np.linalg.eigh(cov[r])
                out[r] = U * np.sqrt(np.clip(w, 0.0, None))
        return out


def _sym_batch(P: np.ndarray) -> np.ndarray:
    return 0.5 * (P + np.swapaxes(P, -1, -2))


def cdkf_transform_batch(fx: Callable, mean, cov, h: float = float(np.sqrt(3.0))):
    """:func:`cdkf_transform` of R Gaussians at once.

    Parameters
    ----------
    fx : callable
        Maps the (R, 2n+1, n) sigma points (point 0 the mean, 1..n the +h s_j, n+1..2n the -h s_j) to
        (R, 2n+1, m).
    mean : (R, n) array_like
        The means.
    cov : (R, n, n) array_like
        The covariances.
    h : float
        Stirling interval, > 0.

    Returns
    -------
    (y_mean (R, m), P_yy (R, m, m), P_xy (R, n, m))
        Each equal to :func:`cdkf_transform` of that run.

    Raises
    ------
    TypeError
        If ``fx`` is not callable.
    ValueError
        If ``fx`` returns the wrong shape.
    """
    if not callable(fx):
        raise TypeError("fx must be callable fx(points) -> values")
    mean = as_array(mean, "mean", ndim=2)
    r, n = mean.shape
    cov = as_array(cov, "cov", ndim=3, shape=(r, n, n))
    h = check_positive(h, "h")
    S = _batch_sqrt(_sym_batch(cov))
    offs = h * np.swapaxes(S, -1, -2)                                   # (R, n, n): row j = h s_j
    X = np.concatenate([mean[:, None, :], mean[:, None, :] + offs, mean[:, None, :] - offs], axis=1)
    Y = np.asarray(fx(X), dtype=float)
    if Y.ndim != 3 or Y.shape[:2] != (r, 2 * n + 1):
        raise ValueError(f"fx must return an array of shape ({r}, {2 * n + 1}, m), got {Y.shape}")
    y0, yp, ym = Y[:, 0], Y[:, 1:n + 1], Y[:, n + 1:]
    h2 = h * h
    y_mean = (h2 - n) / h2 * y0 + (yp + ym).sum(axis=1) / (2.0 * h2)
    d1 = yp - ym
    d2 = yp + ym - 2.0 * y0[:, None]
    d1T, d2T = np.swapaxes(d1, -1, -2), np.swapaxes(d2, -1, -2)
    P_yy = d1T @ d1 / (4.0 * h2) + (h2 - 1.0) / (4.0 * h2 * h2) * (d2T @ d2)
    P_xy = S @ d1 / (2.0 * h)
    return y_mean, _sym_batch(P_yy), P_xy


@dataclass(frozen=True)
class BatchRun:
    """Result of :func:`run_cdkf_batch` for R runs of K steps.

    Attributes
    ----------
    x : (R, K, n) estimates.
    std : (R, K, n) their standard deviations.
    P : (R, K, n, n) covariances, or None.
    innov : (R, K, m) innovations (NaN where a run had no measurement).
    S : (R, K, m, m) their covariances.
    nis : (R, K) NIS with the S the filter used.
    nis_unfaded : (R, K) NIS with the S of lambda = 1 (the innovation test of the filter's past, which the fading
        factor of the same step cannot hide; equal to nis without strong tracking).
    lam : (R, K) fading factors.
    """

    x: np.ndarray
    std: np.ndarray
    P: np.ndarray | None
    innov: np.ndarray
    S: np.ndarray
    nis: np.ndarray
    nis_unfaded: np.ndarray
    lam: np.ndarray


def _per_step(value, name: str, r: int, dim: int):
    """A constant (dim, dim) / (R, dim, dim) matrix or a callable k -> such a matrix, as a callable -> (R, dim, dim)."""
    if callable(value):
        def get(k):
            return np.broadcast_to(np.asarray(value(k), dtype=float), (r, dim, dim))
        return get
    arr = as_array(value, name, ndim=(2, 3))
    arr = np.broadcast_to(arr, (r, dim, dim))
    return lambda k: arr


def run_cdkf_batch(fx: Callable, hx: Callable, Q, R, x0, P0, zs, *, h: float = float(np.sqrt(3.0)),
                   strong_tracking: bool = False, rho: float = 0.95, beta: float = 1.0,
                   keep_cov: bool = False) -> BatchRun:
    """The :class:`CDKF` (optionally strong tracking) of R runs at once, each step's algebra stacked over the runs.

    Parameters
    ----------
    fx, hx : callables ``fx(X, k)``, ``hx(X, k)`` on stacks of sigma points X (R, S, n) for the step k into
        epoch k (so the model may change per run and per step), returning (R, S, n) and (R, S, m). ``hx`` may
        instead be a linear measurement matrix H: (m, n), (R, m, n) or (R, K, m, n) — the Stirling transform
        of a linear map is exact, so z- = H x-, P_zz = H P- H', P_xz = P- H' are used directly (the same
        numbers up to round-off, without the sigma points of the measurement).
    Q : (n, n), (R, n, n) or a callable ``k -> Q_k`` giving either (process noise of the step into epoch k).
    R : (m, m) or (R, m, m) measurement noise.
    x0, P0 : (n,) / (R, n) and (n, n) / (R, n, n).
    zs : (R, K, m) measurements; a run whose row is all NaN at step k only predicts there.
    h, strong_tracking, rho, beta : as :class:`CDKF`.
    keep_cov : also return every posterior covariance (R, K, n, n).

    Returns
    -------
    BatchRun
        Each run's result equals :func:`run_cdkf` on that run alone (tested), including the strong-tracking
        fading factor lambda = max(1, tr(V - H~ Q H~' - beta R) / tr(H~ P_f H~')), H~ = P_xz' (P-)^-1.

    Raises
    ------
    ValueError
        For arrays of the wrong shape, a covariance that is not one, or a measurement row that is partly NaN.
    """
    zs = as_array(zs, "zs", ndim=3, finite=False)
    r, K, m = zs.shape
    x = np.broadcast_to(as_array(x0, "x0", ndim=(1, 2)), (r, np.shape(x0)[-1])).astype(float).copy()
    n = x.shape[1]
    P = np.broadcast_to(as_array(P0, "P0", ndim=(2, 3)), (r, n, n)).astype(float).copy()
    for i in range(r):
        check_covariance(P[i], "P0", n)
    Qk = _per_step(Q, "Q", r, n)
    H_lin = None
    if not callable(hx):
        Harr = as_array(hx, "hx (a linear measurement matrix)", ndim=(2, 3, 4))
        if Harr.ndim == 4:
            if Harr.shape[:2] != (r, K) or Harr.shape[-1] != n:
                raise ValueError(f"hx as a matrix stack must have shape ({r}, {K}, m, {n}), got {Harr.shape}")
            H_lin = lambda k: Harr[:, k]
        else:
            Hb = np.broadcast_to(Harr, (r,) + Harr.shape[-2:])
            if Hb.shape[-1] != n:
                raise ValueError(f"hx as a matrix must have {n} columns, got {Harr.shape}")
            H_lin = lambda k: Hb
    R = as_array(R, "R", ndim=(2, 3))
    for Ri in ([R] if R.ndim == 2 else R):
        check_covariance(Ri, "R", m)
    Rm = np.broadcast_to(R, (r, m, m))
    h = check_positive(h, "h")
    beta = check_weakening_factor(beta)
    rho = check_forgetting_factor(rho)
    out = dict(x=np.empty((r, K, n)), std=np.empty((r, K, n)), innov=np.full((r, K, m), np.nan),
               S=np.full((r, K, m, m), np.nan), nis=np.full((r, K), np.nan), nis_unfaded=np.full((r, K), np.nan),
               lam=np.ones((r, K)))
    Ps = np.empty((r, K, n, n)) if keep_cov else None
    V = np.zeros((r, m, m))
    started = np.zeros(r, bool)
    for k in range(K):
        x_prior, Pf, _ = cdkf_transform_batch(lambda X: fx(X, k), x, P, h)
        Q_k = Qk(k)
        P_prior = _sym_batch(Pf + Q_k)
        z = zs[:, k]
        nan = np.isnan(z)
        if np.any(nan.any(axis=1) & ~nan.all(axis=1)):
            raise ValueError(f"zs[:, {k}]: a run's measurement is partly NaN (all finite or all NaN per run)")
        use = ~nan.any(axis=1)
        x, P = x_prior.copy(), P_prior.copy()
        if np.any(use):
            xu, Pu, Pfu, Qu, Ru = x_prior[use], P_prior[use], Pf[use], Q_k[use], Rm[use]
            if H_lin is not None:
                Hk = H_lin(k)[use]

                def hk(X, P, Hk=Hk):
                    PHT = P @ np.swapaxes(Hk, -1, -2)
                    return np.einsum("rij,rj->ri", Hk, X), _sym_batch(Hk @ PHT), PHT
            else:
                if use.all():
                    def hfun(X, k=k):
                        return np.asarray(hx(X, k), dtype=float)
                else:
                    def hfun(X, k=k, use=use):
                        return _hx_subset(hx, X, k, use, r)

                def hk(X, P, hfun=hfun):
                    return cdkf_transform_batch(hfun, X, P, h)
            zp, Pzz, Pxz = hk(xu, Pu)
            S = _sym_batch(Pzz + Ru)
            g = z[use] - zp
            nis0 = np.einsum("ri,ri->r", g, np.linalg.solve(S, g[..., None])[..., 0])
            lam = np.ones(int(use.sum()))
            if strong_tracking:
                gg = np.einsum("ri,rj->rij", g, g)
                st = started[use]
                Vu = np.where(st[:, None, None], (rho * V[use] + gg) / (1.0 + rho), gg)
                V[use] = Vu
                started[use] = True
                Hl = np.swapaxes(np.linalg.solve(Pu, Pxz), -1, -2)       # H~ = Pxz' (P-)^-1
                Nm = Vu - Hl @ Qu @ np.swapaxes(Hl, -1, -2) - beta * Ru
                Mm = Hl @ Pfu @ np.swapaxes(Hl, -1, -2)
                trM = np.trace(Mm, axis1=-2, axis2=-1)
                if not np.all(trM > 0):
                    raise ValueError("M = H~ P_f H~' has zero trace: the fading factor is undefined")
                lam = np.maximum(1.0, np.trace(Nm, axis1=-2, axis2=-1) / trM)
                up = lam > 1.0
                if np.any(up):
                    Pu = Pu.copy()
                    Pu[up] = _sym_batch(lam[up, None, None] * Pfu[up] + Qu[up])
                    zp2, Pzz2, Pxz2 = hk(xu, Pu)
                    zp, Pxz = zp.copy(), Pxz.copy()
                    zp[up], Pxz[up] = zp2[up], Pxz2[up]
                    S = S.copy()
                    S[up] = _sym_batch(Pzz2[up] + Ru[up])
                    g = z[use] - zp
            Kg = np.swapaxes(np.linalg.solve(S, np.swapaxes(Pxz, -1, -2)), -1, -2)
            x[use] = xu + np.einsum("rij,rj->ri", Kg, g)
            P[use] = _sym_batch(Pu - Kg @ S @ np.swapaxes(Kg, -1, -2))
            out["innov"][use, k], out["S"][use, k] = g, S
            out["nis"][use, k] = np.einsum("ri,ri->r", g, np.linalg.solve(S, g[..., None])[..., 0])
            out["nis_unfaded"][use, k] = nis0
            out["lam"][use, k] = lam
        out["x"][:, k] = x
        out["std"][:, k] = np.sqrt(np.clip(np.diagonal(P, axis1=-2, axis2=-1), 0.0, None))
        if keep_cov:
            Ps[:, k] = P
    return BatchRun(P=Ps, **out)


def _hx_subset(hx: Callable, X: np.ndarray, k: int, use: np.ndarray, r: int) -> np.ndarray:
    """hx on the sigma points of the runs ``use`` only: the points are placed in a full (R, S, n) stack
    (other runs at zero) so that hx, which may index per-run data, sees the run order it expects."""
    full = np.zeros((r,) + X.shape[1:])
    full[use] = X
    return np.asarray(hx(full, k), dtype=float)[use]
