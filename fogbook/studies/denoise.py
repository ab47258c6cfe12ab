"""Static strapdown navigation with real-time-filtered gyro outputs (Book §1.5.3).

The book applies the real-time filter of §1.4.2 (:mod:`fogbook.denoise`) to the static navigation of a
FOG INS. This study runs that test on the full strapdown navigation and predicts it with the error model:

* :func:`static_navigation` — a static IMU (:func:`fogbook.sim.static`, :class:`fogbook.sim.Imu`, perfect
  accelerometers unless given) measured once per seed; every gyro output is navigated
  (:func:`fogbook.strapdown.navigate`, all runs and variants at once) raw and after the steady-state
  filter of :func:`fogbook.denoise.steady_state_denoise`, in the variants of :data:`VARIANTS`.
* :func:`gyro_error_process` — the gyro error as a discrete state-space process (interval-mean rates,
  exact for the simulator's ARW and first-order Markov terms), raw or seen through the filter; its
  :meth:`GyroErrorProcess.psd` is the noise PSD the navigation sees.
* :func:`static_covariance` — the 9-state error model of :func:`fogbook.ins_errors.error_dynamics`
  (vertical channel held) driven by that process: the covariance the Monte Carlo is checked against.

The filter's DC gain G (:attr:`fogbook.denoise.SteadyState.dc_gain`) is below 1: it scales every slow
input, the Earth rate included. The variants say what is done about it:

* ``"raw"`` — the gyro output as measured;
* ``"filtered"`` — the filter as built, run on the output minus the Earth rate the navigation computer
  knows (latitude and attitude at rest), which is added back: the error's slow part comes out times G;
* ``"unit_dc_gain"`` — the same rescaled by 1/G, a filter that passes slow inputs at their true size
  (it then needs no knowledge of the Earth rate: a unit-DC-gain filter passes any constant unchanged);
* ``"earth_rate_in"`` — the filter run on the output as it comes, so the Earth rate is scaled by G.

The gyro is filtered from the first sample of a warm-up (default 300 s, the alignment time of a real
INS) and navigated after it, so that the filter has reached its steady state; the navigation starts
from the true attitude, velocity and position, and the error model's gyro-process state starts from
its stationary covariance.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_discrete_lyapunov
from scipy.signal import lfilter, ss2tf

from .._random import check_seeds
from ..denoise import ArNoiseModel, ar_state_space, steady_state
from ..earth import radii
from ..ins_errors import STATE, discretize, error_dynamics, expm_small, propagate_covariance
from ..sim import AccelSpec, FogSpec, Imu, static
from ..strapdown import NavErrors, nav_errors, navigate
from ..validate import check_choice, check_int, check_positive

__all__ = [
    "VARIANTS",
    "filter_coefficients",
    "filter_rates",
    "FilteredNavigation",
    "static_navigation",
    "GyroErrorProcess",
    "gyro_error_process",
    "static_covariance",
    "position_variance_m2",
]

#: how the filter's DC gain is treated (see the module docstring)
VARIANTS = ("raw", "filtered", "unit_dc_gain", "earth_rate_in")
#: FogSpec terms the error-process model represents; every other additive term must be zero
_MODELLED = ("arw_deg_sqrt_h", "markov_sigma_deg_h")
_UNMODELLED = ("bias_instability_deg_h", "rrw_deg_h_sqrt_h", "ramp_deg_h2", "quant_arcsec", "sine_amp_deg_h",
               "bias_deg_h", "scale_factor_ppm", "nonlinearity_ppm")


def _check_model(model) -> ArNoiseModel:
    if not isinstance(model, ArNoiseModel):
        raise TypeError(f"model must be a fogbook.denoise.ArNoiseModel, got {type(model).__name__}")
    return model


def _filter_matrices(model: ArNoiseModel):
    """Steady-state filter x+_t = A x+_{t-1} + K z_t, output H x+_t, and its DC gain (as in fogbook.denoise)."""
    ss = steady_state(_check_model(model))
    F, H, _ = ar_state_space(model.ar, model.q)
    A = (np.eye(F.shape[0]) - np.outer(ss.K, H[0])) @ F
    return A, ss.K, H[0], ss.dc_gain


def filter_coefficients(model: ArNoiseModel) -> tuple[np.ndarray, np.ndarray, float]:
    """Transfer function ``(num, den)`` of :func:`fogbook.denoise.steady_state_denoise`'s filter, and its DC gain.

    For the AR(1) model the filter is ``y_t = a y_{t-1} + K z_t`` with ``a = (1 - K) phi``: DC gain
    ``K / (1 - a)`` and, at low frequency, a delay of ``a / (1 - a)`` samples.

    Parameters
    ----------
    model : fogbook.denoise.ArNoiseModel
        The AR-plus-noise model the filter is built from.

    Returns
    -------
    num, den : numpy.ndarray
        Numerator and denominator in powers of z^-1.
    dc_gain : float
        The filter's DC gain.
    """
    A, K, H, dc = _filter_matrices(model)
    num, den = ss2tf(A, K[:, None], (H @ A)[None, :], np.array([[K[0]]]))
    return np.asarray(num[0], float), np.asarray(den, float), float(dc)


def filter_rates(rates, model: ArNoiseModel, *, known_rate=0.0, variant: str = "filtered") -> np.ndarray:
    """Filter gyro rates (..., N, 3) along time, causally, from a zero filter state, per axis.

    Equals :func:`fogbook.denoise.steady_state_denoise` with ``mean=known_rate[i]`` on each axis.

    Parameters
    ----------
    rates : (..., N, 3) array_like
        Gyro rates (rad/s).
    model : fogbook.denoise.ArNoiseModel
        The filter's model.
    known_rate : (3,) array_like or float
        The rate the navigation computer knows (the Earth rate at rest), removed before and added back after
        filtering for ``variant="filtered"`` and ``"unit_dc_gain"``.
    variant : str
        One of :data:`VARIANTS`: ``"earth_rate_in"`` filters the rates as they come; ``"raw"`` returns them
        unchanged.

    Returns
    -------
    numpy.ndarray
        The filtered rates, shaped like ``rates``.

    Raises
    ------
    ValueError
        If ``rates`` is not (..., N, 3).
    """
    check_choice(variant, "variant", VARIANTS)
    rates = np.asarray(rates, float)
    if rates.ndim < 2 or rates.shape[-1] != 3:
        raise ValueError(f"rates must have shape (..., N, 3), got {rates.shape}")
    if variant == "raw":
        return rates.copy()
    num, den, dc = filter_coefficients(model)
    c = np.zeros(3) if variant == "earth_rate_in" else np.broadcast_to(np.asarray(known_rate, float), (3,))
    y = lfilter(num, den, rates - c, axis=-2)
    if variant == "unit_dc_gain":
        y = y / dc
    return y + c


@dataclass(frozen=True)
class FilteredNavigation:
    """Errors of static navigations with raw and filtered gyro outputs.

    Attributes
    ----------
    errors : dict
        Variant name -> :class:`fogbook.strapdown.NavErrors` with a leading run axis (n_runs, m+1, 3).
    seeds : tuple of int
        The seed of each run.
    dc_gain : float
        The filter's DC gain.
    known_rate : numpy.ndarray
        The body Earth rate (rad/s) removed before filtering.
    warmup, duration, fs, lat : float
        The scenario: warm-up and navigation time (s), IMU rate (Hz), latitude (rad).
    """

    errors: dict
    seeds: tuple
    dc_gain: float
    known_rate: np.ndarray
    warmup: float
    duration: float
    fs: float
    lat: float

    @property
    def t(self) -> np.ndarray:
        """Navigation node times (s) from the start of navigation."""
        return next(iter(self.errors.values())).t

    def horizontal_rms_m(self, variant: str) -> np.ndarray:
        """Per run, RMS over the nodes of the horizontal position error (m).

        Parameters
        ----------
        variant : str
            One of the variants navigated.

        Returns
        -------
        numpy.ndarray
            (n_runs,) RMS (m).
        """
        p = self.errors[variant].pos_m[..., :2]
        return np.sqrt(np.mean(np.sum(p**2, axis=-1), axis=-1))

    def heading_rms(self, variant: str) -> np.ndarray:
        """Per run, RMS over the nodes of the heading (up) attitude error phi_U (rad).

        Parameters
        ----------
        variant : str
            One of the variants navigated.

        Returns
        -------
        numpy.ndarray
            (n_runs,) RMS (rad).
        """
        return np.sqrt(np.mean(self.errors[variant].att[..., 2] ** 2, axis=-1))


def static_navigation(gyro: FogSpec, model: ArNoiseModel, seeds, *, lat: float, duration: float = 3600.0,
                      warmup: float = 300.0, fs: float = 1.0, accel: AccelSpec | None = None,
                      variants=VARIANTS, euler=(0.0, 0.0, 0.0)) -> FilteredNavigation:
    """Navigate a static IMU once per seed with raw and filtered gyro outputs (Book §1.5.3).

    Parameters
    ----------
    gyro : FogSpec
        The three gyros (one spec); ``model`` is the filter's AR-plus-noise model for samples at ``fs``.
    seeds : sequence of int
        One seed per run (:func:`fogbook.book.claims.seed_set`); run k's IMU data come from seeds[k] alone,
        and every variant navigates the same data.
    lat : float
        Latitude (rad). The IMU is level at heading ``euler`` (default north), at rest.
    duration, warmup : float
        Navigation time and the filter's warm-up before it (s).
    fs : float
        IMU rate (Hz); one navigation cycle per sample.
    accel : AccelSpec, optional
        Accelerometers (default: error-free, so only the gyros act).
    variants : sequence of names from :data:`VARIANTS`.

    euler : (3,) array_like
        Body attitude [pitch, roll, yaw] (rad), level and heading north by default.
    model : fogbook.denoise.ArNoiseModel
        The filter's AR-plus-noise model for samples at ``fs``.

    Returns
    -------
    FilteredNavigation
        The errors of every variant.

    Raises
    ------
    TypeError
        If ``gyro`` is not a FogSpec.
    ValueError
        If ``variants`` are not distinct names of :data:`VARIANTS`, or ``warmup`` is negative.
    """
    if not isinstance(gyro, FogSpec):
        raise TypeError(f"gyro must be a FogSpec, got {type(gyro).__name__}")
    _check_model(model)
    seeds = check_seeds(seeds, "seeds")
    variants = tuple(check_choice(v, "variant", VARIANTS) for v in variants)
    if not variants or len(set(variants)) != len(variants):
        raise ValueError(f"variants must be distinct names from {VARIANTS}, got {variants!r}")
    duration = check_positive(duration, "duration")
    warmup = float(warmup)
    if not warmup >= 0.0:
        raise ValueError(f"warmup must be >= 0 s, got {warmup}")
    fs = check_positive(fs, "fs")
    accel = AccelSpec() if accel is None else accel
    n_warm = int(round(warmup * fs))
    truth = static(warmup + duration, fs, lat, euler=euler)
    imu = Imu(gyro, accel)
    data = [imu.measure(truth, rng=s) for s in seeds]
    dt = truth.dt
    rates = np.stack([d.dtheta for d in data]) / dt
    dv = np.stack([d.dv for d in data])[:, n_warm:]
    known = truth.dtheta[0] / dt                      # the Earth rate in the body frame, known at rest
    runs = len(seeds)
    dtheta = np.concatenate([filter_rates(rates, model, known_rate=known, variant=v)[:, n_warm:] * dt
                             for v in variants])
    res = navigate(dtheta, np.concatenate([dv] * len(variants)), dt, att0=truth.q_bn[0], vel0=truth.vel_n[0],
                   pos0=truth.pos[0], n_samples=1, vertical="fixed")
    err = nav_errors(res, truth)
    errors = {v: NavErrors(t=err.t, att=err.att[k * runs:(k + 1) * runs], vel=err.vel[k * runs:(k + 1) * runs],
                           pos=err.pos[k * runs:(k + 1) * runs], pos_m=err.pos_m[k * runs:(k + 1) * runs])
              for k, v in enumerate(variants)}
    return FilteredNavigation(errors, seeds, filter_coefficients(model)[2], known, n_warm / fs,
                              (truth.n - n_warm) / fs, fs, float(lat))


# ----------------------------------------------------------------------------- error-model prediction
@dataclass(frozen=True)
class GyroErrorProcess:
    """One gyro axis's error as a discrete process: xi_{k+1} = A xi_k + B w_k, e_k = C xi_k + D w_k.

    e_k is the mean rate error over sample interval k (rad/s), w_k ~ N(0, I) white. ``variance`` is Var(e_k).

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        The state-space matrices.
    P0 : numpy.ndarray
        The stationary covariance of xi.
    dt : float
        The sample interval (s).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    P0: np.ndarray
    dt: float

    @property
    def variance(self) -> float:
        """Stationary variance of e_k ((rad/s)^2)."""
        return float(self.C @ self.P0 @ self.C + self.D @ self.D)

    def psd(self, f) -> np.ndarray:
        """Two-sided PSD of e (rad^2/s^2/Hz): dt ``|H(e^{i 2 pi f dt})|^2``.

        Parameters
        ----------
        f : array_like
            Frequencies (Hz), ``|f| <= 1/(2 dt)``.

        Returns
        -------
        numpy.ndarray
            The PSD, shaped like ``f``.
        """
        f = np.atleast_1d(np.asarray(f, float))
        z = np.exp(2j * np.pi * f * self.dt)
        n = self.A.shape[0]
        out = np.empty(f.size)
        for i, zi in enumerate(z):
            h = self.C @ np.linalg.solve(zi * np.eye(n) - self.A, self.B) + self.D
            out[i] = self.dt * float(np.sum(np.abs(h) ** 2))
        return out


def _raw_process(gyro: FogSpec, dt: float) -> GyroErrorProcess:
    """ARW + first-order Markov, interval means: the Markov point value x is the state (exact discretisation)."""
    sigma, tc = gyro.markov_sigma, gyro.markov_tc_s
    if sigma > 0:
        F = np.array([[-1.0 / tc, 0.0], [1.0, 0.0]])            # [x, integral of x]
        G = np.array([[1.0], [0.0]])
        Phi, Qd = discretize(F, G, np.array([[2.0 * sigma**2 / tc]]), dt)
        w, V = np.linalg.eigh(Qd)
        L = V * np.sqrt(np.clip(w, 0.0, None))               # Qd = L L'
        a, c_int = Phi[0, 0], Phi[1, 0] / dt
    else:
        L, a, c_int = np.zeros((2, 2)), 0.0, 0.0
    white = gyro.arw / math.sqrt(dt)
    A = np.array([[a]])
    B = np.array([[L[0, 0], L[0, 1], 0.0]])
    C = np.array([c_int])
    D = np.array([L[1, 0] / dt, L[1, 1] / dt, white])
    return GyroErrorProcess(A, B, C, D, np.array([[sigma**2]]), dt)


def gyro_error_process(gyro: FogSpec, dt: float, model: ArNoiseModel | None = None, *,
                       unit_dc_gain: bool = False) -> GyroErrorProcess:
    """The gyro rate error of :func:`static_navigation`'s data, raw (``model=None``) or filtered.

    Exact for the simulator's ARW and first-order Markov terms (interval means of white noise and of an
    Ornstein-Uhlenbeck process, Book eqs. 1-3, 1-13). With a filter model the process is the error after the
    steady-state filter (variants ``"filtered"``, ``"unit_dc_gain"``: the known Earth rate is removed before
    filtering, so only the error is filtered).

    Parameters
    ----------
    gyro : fogbook.sim.FogSpec
        The gyro.
    dt : float
        Sample interval (s).
    model : fogbook.denoise.ArNoiseModel, optional
        The filter's model; None for the raw error.
    unit_dc_gain : bool
        Scale the filter to unit DC gain.

    Returns
    -------
    GyroErrorProcess
        The process.

    Raises
    ------
    TypeError
        If ``gyro`` is not a FogSpec.
    ValueError
        If the spec has additive terms other than ARW and the Markov term.
    """
    if not isinstance(gyro, FogSpec):
        raise TypeError(f"gyro must be a FogSpec, got {type(gyro).__name__}")
    dt = check_positive(dt, "dt")
    extra = [name for name in _UNMODELLED if getattr(gyro, name) != 0.0]
    if extra:
        raise ValueError(f"the error process models {', '.join(_MODELLED)} only; the spec also has {', '.join(extra)}")
    raw = _raw_process(gyro, dt)
    if model is None:
        return raw
    Af, K, H, dc = _filter_matrices(model)
    p = Af.shape[0]
    g = 1.0 / dc if unit_dc_gain else 1.0
    # state [xi; f] with f = x+_{t-1}: f_{k+1} = Af f + K e_k, output y_k = H (Af f + K e_k)
    A = np.block([[raw.A, np.zeros((1, p))], [np.outer(K, raw.C), Af]])
    B = np.vstack([raw.B, np.outer(K, raw.D)])
    C = g * np.concatenate([(H @ K) * raw.C, H @ Af])
    D = g * (H @ K) * raw.D
    P0 = solve_discrete_lyapunov(A, B @ B.T)
    return GyroErrorProcess(A, B, C, D, 0.5 * (P0 + P0.T), dt)


def static_covariance(lat: float, process: GyroErrorProcess, duration: float, *, C_bn=None) -> tuple:
    """Covariance of the 9 navigation error states of a static INS whose three gyros err like ``process``.

    The error dynamics are :func:`fogbook.ins_errors.error_dynamics` (vertical channel held, as
    :func:`static_navigation` navigates), the gyro error held over each sample interval (it is the
    interval mean), the three axes independent; the navigation errors start at zero and the gyro
    process from its stationary covariance.

    Parameters
    ----------
    lat : float
        Latitude (rad).
    process : GyroErrorProcess
        Each gyro's error.
    duration : float
        Navigation time (s).
    C_bn : (3, 3) array_like, optional
        Body attitude; default level, heading north.

    Returns
    -------
    t : (n+1,) numpy.ndarray
        Times from 0 in steps of ``process.dt`` (s).
    P : (n+1, 9, 9) numpy.ndarray
        Covariances in the order of :data:`fogbook.ins_errors.STATE` (phi, dv, dlat, dlon, dh).

    Raises
    ------
    TypeError
        If ``process`` is not a GyroErrorProcess.
    """
    if not isinstance(process, GyroErrorProcess):
        raise TypeError(f"process must be a GyroErrorProcess, got {type(process).__name__}")
    dt = process.dt
    n = check_int(int(round(check_positive(duration, "duration") / dt)), "steps", minimum=1)
    C = np.eye(3) if C_bn is None else np.asarray(C_bn, float)
    F = error_dynamics(lat, C_bn=C, vertical="fixed")
    nav, eps = STATE.nav, STATE.eps
    M = np.zeros((12, 12))
    M[:9, :9] = F[nav, nav]
    M[:9, 9:] = F[nav, eps]                              # -C_bn into phi
    E = expm_small(M * dt)
    Phi_n, Gam = E[:9, :9], E[:9, 9:]                    # zero-order hold of the interval-mean gyro error
    d = process.A.shape[0]
    Ax, Bx = np.kron(np.eye(3), process.A), np.kron(np.eye(3), process.B)
    Cx, Dx = np.kron(np.eye(3), process.C[None, :]), np.kron(np.eye(3), process.D[None, :])
    size = 9 + 3 * d
    Phi = np.zeros((size, size))
    Phi[:9, :9] = Phi_n
    Phi[:9, 9:] = Gam @ Cx
    Phi[9:, 9:] = Ax
    Bw = np.vstack([Gam @ Dx, Bx])
    P0 = np.zeros((size, size))
    P0[9:, 9:] = np.kron(np.eye(3), process.P0)
    P = propagate_covariance(Phi, Bw @ Bw.T, P0, n)
    return dt * np.arange(n + 1), P[:, :9, :9]


def position_variance_m2(P, lat: float, h: float = 0.0) -> np.ndarray:
    """East and north position variances (m^2) from the dlat, dlon variances of ``P``.

    Parameters
    ----------
    P : (..., 9, 9) array_like
        Navigation error covariances (:func:`static_covariance`).
    lat : float
        Latitude (rad).
    h : float
        Height (m).

    Returns
    -------
    numpy.ndarray
        (..., 2) east and north variances (m^2).
    """
    P = np.asarray(P, float)
    R_M, R_N = (float(r) for r in radii(lat))
    iL, il = STATE.index("dlat"), STATE.index("dlon")
    east = P[..., il, il] * ((R_N + h) * math.cos(lat)) ** 2
    north = P[..., iL, iL] * (R_M + h) ** 2
    return np.stack([east, north], axis=-1)
