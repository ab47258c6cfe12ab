"""Angle random walk (ARW) of a FOG and what it does to an INS (Book chapter 2, §2.2-§2.7).

Definition and units (Book §2.2.1, §2.2.2)
------------------------------------------
The angle random walk coefficient N is the square root of the *two-sided* power spectral
density of the white part of the gyro rate error, S_Omega(f) = N^2 (Book eq. 1-3, IEEE Std 952;
the convention of :mod:`fogbook.allan` and :mod:`fogbook.sim`). Integrated, white rate noise
is a random walk of angle with sigma_theta(t) = N sqrt(t), and its Allan deviation is
sigma_A(tau) = N / sqrt(tau) (eq. 1-4): N is the Allan deviation at tau = 1 s. SI unit
rad/sqrt(s) = rad/s/sqrt(Hz); datasheets use deg/sqrt(h) (1 deg/sqrt(h) = 60 deg/h/sqrt(Hz)),
see :mod:`fogbook.units`. A rate noise "sigma at 1 Hz" means either the standard deviation of
1 s averages (then N = sigma * sqrt(1 s)) or the sigma in a 1 Hz noise-equivalent bandwidth
(then N = sigma / sqrt(2 * 1 Hz), one-sided PSD 2 N^2): :func:`arw_from_rate_sigma`.

Three estimators (Book §2.2.3): :func:`estimate_arw` with ``method="allan"`` (Allan deviation
at tau = 1 s, chi-square interval from its equivalent degrees of freedom), ``"psd"`` (Bartlett-
Welch periodogram level, exact chi-square interval for white Gaussian noise) and ``"angle"``
(spread of the integrated angle over many records, sigma_theta(T)^2 = N^2 T).

Static navigation error (Book §2.5.2, §2.5.3)
---------------------------------------------
Static local-level INS (ENU, phi-angle errors, vertical channel held), white gyro noise N on
every axis, no other error. With the Earth rate W, latitude L, radii R_M, R_N, gravity g::

    phi_E' =  W sinL phi_N - W cosL phi_U - dv_N / R_M                 - w_E
    phi_N' = -W sinL phi_E                + dv_E / R_N - W sinL dL      - w_N
    phi_U' =  W cosL phi_E + dv_E tanL / R_N            + W cosL dL     - w_U
    dv_E'  = -g phi_N + 2 W sinL dv_N
    dv_N'  =  g phi_E - 2 W sinL dv_E
    dL'    =  dv_N / R_M,        dlambda' = dv_E secL / R_N

(the static rows of :func:`fogbook.ins_errors.error_dynamics`, written out here). With
E[w w'] = N^2 I delta, the covariance is P(t) = int_0^t e^{F u} N^2 G G' e^{F' u} du.

* ``model="earth"`` (default): the exact modal closed form of that integral. With
  F = V diag(lambda) V^-1 and M = V^-1 G G' V^-H,
  P(t) = N^2 V [M_ij (e^{(lambda_i + conj lambda_j) t} - 1) / (lambda_i + conj lambda_j)] V^H;
  the modes are the Schuler frequency split by the Foucault rate W sinL, and the Earth rate.
  At short times (omega_s t < ``SERIES_PHASE`` = 0.5, about 400 s) the t^5 position and t^3 velocity
  variances are tiny differences of O(t) modal terms, so there the Taylor series of the same integral,
  P(t) = sum_n t^(n+1)/(n+1)! C_n, C_0 = G G', C_n = F C_(n-1) + C_(n-1) F', is summed instead: its leading
  terms are the short-time power laws and nothing cancels (the two forms agree to 1e-13 at the switch).
* ``model="schuler"``: W = 0, the two level channels decouple into Schuler oscillators
  (omega_M = sqrt(g/R_M) north channel, omega_N = sqrt(g/R_N) east channel) driven by white
  noise; per level axis, with omega the channel's Schuler rate,

      sigma_phi^2 = N^2 (t/2 + sin(2 omega t) / (4 omega))
      sigma_v^2   = N^2 (g/omega)^2 (t/2 - sin(2 omega t) / (4 omega))
      sigma_p^2   = N^2 (g/omega^2)^2 (3t/2 - 2 sin(omega t)/omega + sin(2 omega t)/(4 omega))
      sigma_psi^2 = N^2 t + tan^2 L sigma_pE^2 / R_N^2

  (psi = phi_U, the heading error; below omega t = 0.5 the velocity and position forms, which cancel
  there, are summed as their Taylor series in omega t). None of them is bounded: the undamped Schuler loop only
  turns the t^{3/2}, t^{5/2} growth of velocity and position into t^{1/2} growth, it does not
  stop it (an undamped oscillator driven by white noise gains energy linearly in time).
* ``model="short"``: the first terms for t << 84 min: sigma_phi = N sqrt(t),
  sigma_psi = N sqrt(t), per-axis sigma_v = g N sqrt(t^3/3), sigma_p = g N sqrt(t^5/20).

Line of sight (Book §2.7): :func:`los_jitter`, gyro ARW through a rate-stabilised line of sight
with a track loop, with python-control.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal
from scipy.special import gammaincinv

from . import earth
from .allan import allan_deviation
from .earth import check_enu_latitude
from .units import DEG_PER_SQRT_H, from_si
from ._random import check_seeds
from ._random import rng as as_rng
from .validate import as_array, check_choice, check_in_range, check_int, check_positive

__all__ = [
    "METHODS",
    "MODELS",
    "QUANTITIES",
    "angle_walk_sigma",
    "arw_from_rate_sigma",
    "rate_sigma_from_arw",
    "arw_from_psd",
    "ArwEstimate",
    "estimate_arw",
    "StaticErrorSigma",
    "static_error_sigma",
    "static_error_matrices",
    "required_arw",
    "arw_bias_crossover",
    "LosJitter",
    "los_jitter",
    "simulate_los",
]

#: the three estimators of :func:`estimate_arw`
METHODS = ("allan", "psd", "angle")
#: the solution forms of :func:`static_error_sigma`
MODELS = ("earth", "schuler", "short")
#: the error quantities of :class:`StaticErrorSigma` that :func:`required_arw` can target
QUANTITIES = ("tilt", "heading", "velocity", "position")

_MIN_RECORD_S = {"allan": 10.0, "psd": 16.0, "angle": 20.0}   # records shorter than this are refused


# ----------------------------------------------------------------------------- definition and units
def _check_arw(arw) -> float:
    return check_positive(arw, "arw")


def angle_walk_sigma(arw: float, t) -> np.ndarray:
    """1 sigma of the integrated angle of white rate noise, N sqrt(t) (rad), Book §2.3.2.

    Parameters
    ----------
    arw : N (rad/sqrt(s)), > 0.
    t : times (s), >= 0.

    Returns
    -------
    numpy.ndarray
        sigma_theta at ``t`` (rad).
    """
    return _check_arw(arw) * np.sqrt(_check_times(t))


def arw_from_rate_sigma(sigma, *, fs: float | None = None, bandwidth_hz: float | None = None) -> float:
    """N (rad/sqrt(s)) from a rate-noise standard deviation ``sigma`` (rad/s), Book §2.2.2.

    Parameters
    ----------
    sigma : float
        Rate-noise standard deviation (rad/s).
    fs : float, optional
        Sample rate of interval means: sigma^2 = N^2 fs (so "sigma of 1 s averages" is fs = 1).
    bandwidth_hz : float, optional
        One-sided noise-equivalent bandwidth B: sigma^2 = 2 N^2 B, since the one-sided PSD is 2 N^2.

    Returns
    -------
    float
        N (rad/sqrt(s)).

    Raises
    ------
    ValueError
        Unless exactly one of ``fs`` and ``bandwidth_hz`` is given.
    """
    sigma = check_positive(sigma, "sigma")
    if (fs is None) == (bandwidth_hz is None):
        raise ValueError("give exactly one of fs (sample rate of interval means) or bandwidth_hz")
    if fs is not None:
        return sigma / np.sqrt(check_positive(fs, "fs"))
    return sigma / np.sqrt(2.0 * check_positive(bandwidth_hz, "bandwidth_hz"))


def rate_sigma_from_arw(arw: float, *, fs: float | None = None, bandwidth_hz: float | None = None) -> float:
    """Inverse of :func:`arw_from_rate_sigma`: rate sigma (rad/s) = N sqrt(fs) or N sqrt(2 B).

    Parameters
    ----------
    arw : float
        N (rad/sqrt(s)).
    fs : float, optional
        Sample rate of interval means.
    bandwidth_hz : float, optional
        One-sided noise-equivalent bandwidth.

    Returns
    -------
    float
        Rate sigma (rad/s).
    """
    arw = _check_arw(arw)
    return arw / arw_from_rate_sigma(1.0, fs=fs, bandwidth_hz=bandwidth_hz)


def arw_from_psd(psd, *, sided: str = "two") -> float:
    """N (rad/sqrt(s)) from a white rate PSD level (rad^2/s^2/Hz): sqrt(S2) or sqrt(S1 / 2).

    Parameters
    ----------
    psd : float
        The PSD level.
    sided : {"two", "one"}
        Whether ``psd`` is two-sided (S2) or one-sided (S1).

    Returns
    -------
    float
        N (rad/sqrt(s)).
    """
    psd = check_positive(psd, "psd")
    check_choice(sided, "sided", ("one", "two"))
    return float(np.sqrt(psd / 2.0 if sided == "one" else psd))


# ----------------------------------------------------------------------------- estimators
@dataclass(frozen=True)
class ArwEstimate:
    """An ARW estimate with its confidence interval (Book §2.2.3).

    Attributes
    ----------
    value, ci_low, ci_high : float
        N and its two-sided interval (rad/sqrt(s)).
    method : str
        "allan", "psd" or "angle".
    dof : float
        Degrees of freedom of the chi-square interval.
    confidence : float
        Two-sided probability of the interval.
    n_samples : int
        Samples in the record.
    fs : float
        Its sampling rate (Hz).
    """

    value: float
    ci_low: float
    ci_high: float
    method: str
    dof: float
    confidence: float
    n_samples: int
    fs: float

    @property
    def value_deg_sqrt_h(self) -> float:
        """N in deg/sqrt(h)."""
        return self.value / DEG_PER_SQRT_H

    def contains(self, arw: float) -> bool:
        """Whether ``arw`` lies in [ci_low, ci_high].

        Parameters
        ----------
        arw : float
            N (rad/sqrt(s)).

        Returns
        -------
        bool
            True inside the interval.
        """
        return bool(self.ci_low <= arw <= self.ci_high)

    def summary(self) -> str:
        """One line: method, N and its interval in deg/sqrt(h), degrees of freedom.

        Returns
        -------
        str
            The text.
        """
        lo, hi = (from_si(v, "deg/sqrt(h)") for v in (self.ci_low, self.ci_high))
        return (f"{self.method:>5}: N = {self.value_deg_sqrt_h:.4g} deg/sqrt(h) "
                f"[{lo:.4g}, {hi:.4g}] at {self.confidence:.0%}, dof {self.dof:.0f}")


def _chi2_interval(value_sq: float, dof: float, confidence: float) -> tuple[float, float]:
    """Interval of sqrt(value_sq) when value_sq * dof / true_sq ~ chi2(dof)."""
    p = (1.0 - confidence) / 2.0
    lo = np.sqrt(value_sq * dof / (2.0 * gammaincinv(dof / 2.0, 1.0 - p)))
    hi = np.sqrt(value_sq * dof / (2.0 * gammaincinv(dof / 2.0, p)))
    return float(lo), float(hi)


def _arw_allan(rate: np.ndarray, fs: float, confidence: float) -> tuple[float, float, float, float]:
    res = allan_deviation(rate, fs, taus=np.array([1.0]), confidence=confidence, noise="arw")
    if abs(res.taus[0] - 1.0) > 1e-9:
        raise ValueError(f"fs = {fs} Hz has no cluster of exactly 1 s; use an integer sample rate")
    return float(res.adev[0]), float(res.ci_low[0]), float(res.ci_high[0]), float(res.edf[0])


def _arw_psd(rate: np.ndarray, fs: float, confidence: float, segment_s: float,
             band_hz: tuple[float, float] | None) -> tuple[float, float, float, float]:
    nper = int(round(segment_s * fs))
    if nper < 8:
        raise ValueError(f"segment_s = {segment_s} s holds fewer than 8 samples at fs = {fs} Hz")
    n_seg = rate.size // nper
    if n_seg < 1:
        raise ValueError(f"rate: a record of {rate.size / fs:g} s is shorter than one PSD segment ({segment_s} s)")
    # Bartlett's form of Welch's method: boxcar window, no overlap, so every bin of every segment is an
    # independent chi2(2) variable for white Gaussian noise and the interval below is exact
    f, p1 = signal.welch(rate[: n_seg * nper], fs=fs, window="boxcar", nperseg=nper, noverlap=0,
                         detrend="constant", scaling="density", return_onesided=True)
    lo, hi = (f[1], f[-1]) if band_hz is None else band_hz
    sel = (f >= lo) & (f <= hi) & (f > 0) & (f < fs / 2.0)
    if not np.any(sel):
        raise ValueError(f"band_hz {band_hz} holds no frequency bin between 0 and fs/2")
    s2 = float(np.mean(p1[sel])) / 2.0              # two-sided level
    dof = 2.0 * n_seg * int(np.count_nonzero(sel))
    ci = _chi2_interval(s2, dof, confidence)
    return float(np.sqrt(s2)), ci[0], ci[1], dof


def _arw_angle(records: np.ndarray, fs: float, confidence: float) -> tuple[float, float, float, float]:
    T = records.shape[1] / fs
    theta = records.sum(axis=1) / fs                 # integrated angle at the end of each record
    k = theta.size
    if k < 3:
        raise ValueError(f"rate: the angle method needs at least 3 records, got {k}")
    var = float(np.var(theta, ddof=1))               # mean removed: a constant bias does not count
    dof = float(k - 1)
    ci = _chi2_interval(var / T, dof, confidence)
    return float(np.sqrt(var / T)), ci[0], ci[1], dof


def estimate_arw(rate, fs: float, method: str = "allan", *, confidence: float = 0.95, segment_s: float = 10.0,
                 band_hz: tuple[float, float] | None = None) -> ArwEstimate:
    """Estimate the ARW coefficient N (rad/sqrt(s)) of a gyro record, with an interval (Book §2.2.3).

    Parameters
    ----------
    rate : (n,) or (k, n) array
        Rate samples (rad/s) as interval means; a 2-D array is k records of n samples
        (the angle method uses them as they are, the other methods concatenate them).
    fs : float
        Sample rate (Hz).
    method : {"allan", "psd", "angle"}
        "allan": overlapping Allan deviation at tau = 1 s, sigma_A(1 s) = N (eq. 1-4), with its
        chi-square interval (EDF for white rate noise). Raised by quantisation (up to 3 Q^2/tau^2
        added to sigma_A^2 at 1 s, eq. 1-12, for independent quantisation errors) and by bias
        instability only if its floor reaches 1 s.
        "psd": mean of the Bartlett-Welch periodogram (segments of ``segment_s``, boxcar window, no
        overlap) over ``band_hz`` (default every bin between 0 and fs/2, both excluded); two-sided
        S = N^2; chi2(2 x segments x bins) interval. Quantisation raises the high bins (S ~ f^2),
        bias instability the low ones (S ~ 1/f): choose ``band_hz`` where the spectrum is flat.
        "angle": 1-D records are cut into records of ``segment_s`` s; the sample variance of their
        integrated angles is N^2 T (sigma_theta = N sqrt(T), mean removed), chi2(k - 1) interval.
        Quantisation adds 2 Q^2 to that variance (it reads sqrt(N^2 + 2 Q^2/T): use long T);
        bias instability and rate random walk raise it at long T.
    confidence : two-sided probability of the interval (default 0.95).
    segment_s : float
        Segment length (s) of the "psd" and "angle" methods.
    band_hz : (float, float), optional
        Frequency band (Hz) of the "psd" method.

    Returns
    -------
    ArwEstimate

    Raises
    ------
    ValueError
        Unknown method, non-finite data, records too short for the method (Allan needs
        10 s, PSD 16 s, angle 20 s and at least 3 records).
    """
    check_choice(method, "method", METHODS)
    fs = check_positive(fs, "fs")
    confidence = check_in_range(confidence, "confidence", 0.0, 1.0, inclusive=False)
    segment_s = check_positive(segment_s, "segment_s")
    data = as_array(rate, "rate", ndim=(1, 2))
    if data.shape[-1] < 2:
        raise ValueError(f"rate needs at least 2 samples per record, got shape {data.shape}")
    total_s = data.size / fs
    if total_s < _MIN_RECORD_S[method]:
        raise ValueError(f"rate: a record of {total_s:g} s is too short for method={method!r} "
                         f"(needs at least {_MIN_RECORD_S[method]:g} s)")
    if band_hz is not None:
        band_hz = tuple(float(b) for b in as_array(band_hz, "band_hz", shape=(2,), ndim=1))
        if not 0 <= band_hz[0] < band_hz[1]:
            raise ValueError(f"band_hz must be (lo, hi) with 0 <= lo < hi, got {band_hz}")
    if method == "allan":
        value, lo, hi, dof = _arw_allan(data.ravel(), fs, confidence)
    elif method == "psd":
        value, lo, hi, dof = _arw_psd(data.ravel(), fs, confidence, segment_s, band_hz)
    else:
        if data.ndim == 1:
            nper = int(round(segment_s * fs))
            if nper < 1:
                raise ValueError(f"segment_s = {segment_s} s is shorter than one sample at fs = {fs} Hz")
            data = data[: (data.size // nper) * nper].reshape(-1, nper)
        value, lo, hi, dof = _arw_angle(data, fs, confidence)
    return ArwEstimate(value=value, ci_low=lo, ci_high=hi, method=method, dof=dof, confidence=confidence,
                       n_samples=int(data.size), fs=fs)


# ----------------------------------------------------------------------------- static navigation error
def _check_times(t) -> np.ndarray:
    arr = as_array(t, "t", ndim=(0, 1))
    arr = np.atleast_1d(arr)
    if arr.size == 0:
        raise ValueError("t must hold at least one time, got an empty array")
    if np.any(arr < 0):
        raise ValueError(f"t must be >= 0 s, got min {arr.min():g}")
    return arr


def _check_latitude(latitude) -> float:
    lat = as_array(latitude, "latitude", ndim=0)
    if abs(float(lat)) > np.pi / 2:
        raise ValueError(f"latitude = {float(lat):g} is beyond +-pi/2 rad (latitude is in rad; "
                         f"degrees? convert with fogbook.units.to_si(x, 'deg'))")
    return float(check_enu_latitude(lat, "latitude"))


@dataclass(frozen=True)
class StaticErrorSigma:
    """1 sigma errors of a static INS driven by white gyro noise (Book §2.5.3), arrays over ``t``.

    Properties ``tilt`` (rms of the two level axes, the sigma of one level axis), ``velocity`` and
    ``position`` (horizontal: sqrt(sigma_E^2 + sigma_N^2)).

    Attributes
    ----------
    t : numpy.ndarray
        Times (s).
    tilt_east, tilt_north : numpy.ndarray
        Level errors phi_E, phi_N (rad).
    heading : numpy.ndarray
        Heading (azimuth) error phi_U (rad).
    velocity_east, velocity_north : numpy.ndarray
        Velocity errors (m/s).
    position_east, position_north : numpy.ndarray
        Position errors (m).
    arw : float
        N (rad/sqrt(s)).
    latitude : float
        Latitude (rad).
    model : str
        Which model made them: one of :data:`MODELS`, "covariance" (propagated) or "monte-carlo" (sampled).
    """

    t: np.ndarray
    tilt_east: np.ndarray
    tilt_north: np.ndarray
    heading: np.ndarray
    velocity_east: np.ndarray
    velocity_north: np.ndarray
    position_east: np.ndarray
    position_north: np.ndarray
    arw: float
    latitude: float
    model: str

    @property
    def tilt(self) -> np.ndarray:
        """Level error per axis, sqrt((sigma_phiE^2 + sigma_phiN^2)/2) (rad)."""
        return np.sqrt(0.5 * (self.tilt_east**2 + self.tilt_north**2))

    @property
    def velocity(self) -> np.ndarray:
        """Horizontal velocity error sqrt(sigma_vE^2 + sigma_vN^2) (m/s)."""
        return np.hypot(self.velocity_east, self.velocity_north)

    @property
    def position(self) -> np.ndarray:
        """Horizontal position error sqrt(sigma_E^2 + sigma_N^2) (m)."""
        return np.hypot(self.position_east, self.position_north)

    def quantity(self, name: str) -> np.ndarray:
        """One of the four errors by name.

        Parameters
        ----------
        name : {"tilt", "heading", "velocity", "position"}
            The error.

        Returns
        -------
        numpy.ndarray
            Its sigma over ``t``.
        """
        check_choice(name, "quantity", QUANTITIES)
        return getattr(self, name)

    def summary(self) -> str:
        """The four errors at the last time, in arcsec, arcmin, m/s and m.

        Returns
        -------
        str
            The text.
        """
        return (f"ARW {from_si(self.arw, 'deg/sqrt(h)'):.4g} deg/sqrt(h), lat "
                f"{from_si(self.latitude, 'deg'):.2f} deg, t = {self.t[-1] / 3600:.3g} h ({self.model}): "
                f"tilt {from_si(self.tilt[-1], 'arcsec'):.3g} arcsec, heading "
                f"{from_si(self.heading[-1], 'arcmin'):.3g} arcmin, velocity {self.velocity[-1]:.3g} m/s, "
                f"position {self.position[-1]:.4g} m")


def static_error_matrices(latitude: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """F (7x7), G (7x3) and the output map of the static white-gyro-noise error model (module docstring).

    States x = [phi_E, phi_N, phi_U, dv_E, dv_N, dL, dlambda]; noise w = gyro white noise (nav axes).

    Parameters
    ----------
    latitude : float
        Latitude (rad).

    Returns
    -------
    F : (7, 7) numpy.ndarray
        The dynamics.
    G : (7, 3) numpy.ndarray
        The noise input.
    H : (7, 7) numpy.ndarray
        Maps x to [phi_E, phi_N, phi_U, dv_E, dv_N, east m, north m].
    """
    lat = _check_latitude(latitude)
    R_M, R_N = (float(r) for r in earth.radii(lat))
    g = float(earth.normal_gravity(lat, 0.0))
    W = earth.OMEGA_IE
    s, c = np.sin(lat), np.cos(lat)
    F = np.zeros((7, 7))
    F[0, 1], F[0, 2], F[0, 4] = W * s, -W * c, -1.0 / R_M
    F[1, 0], F[1, 3], F[1, 5] = -W * s, 1.0 / R_N, -W * s
    F[2, 0], F[2, 3], F[2, 5] = W * c, s / c / R_N, W * c
    F[3, 1], F[3, 4] = -g, 2 * W * s
    F[4, 0], F[4, 3] = g, -2 * W * s
    F[5, 4] = 1.0 / R_M
    F[6, 3] = 1.0 / (c * R_N)
    G = np.zeros((7, 3))
    G[0:3, 0:3] = -np.eye(3)
    H = np.diag([1.0, 1, 1, 1, 1, 0, 0])
    H[5, 6] = R_N * c
    H[6, 5] = R_M
    return F, G, H


def _phi1(z: np.ndarray) -> np.ndarray:
    """(e^z - 1)/z, with its series 1 + z/2 + z^2/6 where |z| is tiny."""
    small = np.abs(z) < 1e-6
    zs = np.where(small, 1.0, z)
    return np.where(small, 1.0 + z / 2.0 + z * z / 6.0, np.expm1(zs) / zs)


#: below this Schuler phase omega_s t the default "earth" model sums the Taylor series of P(t) instead of the
#: modal form, whose position (t^5) and velocity (t^3) terms are small differences of O(t) modal terms
#: (relative round-off about 20 eps / (omega_s t)^4, 1e-3 at 1 s); at 0.5 both agree to about 1e-13
SERIES_PHASE = 0.5
_SERIES_TERMS = 40      # (0.5)^40 / 40! ~ 1e-60: far below round-off at the switch


def _scaled_system(latitude: float):
    """F, G, H of :func:`static_error_matrices` with velocities scaled by 1/sqrt(g R) (O(1) states)."""
    F, G, H = static_error_matrices(latitude)
    R_M, R_N = (float(r) for r in earth.radii(latitude))
    g = float(earth.normal_gravity(latitude, 0.0))
    scale = np.array([1.0, 1, 1, 1 / np.sqrt(g * R_N), 1 / np.sqrt(g * R_M), 1, 1])
    return scale[:, None] * F / scale[None, :], scale[:, None] * G, H / scale[None, :], np.sqrt(g / min(R_M, R_N))


def _series_variances(latitude: float, t: np.ndarray) -> np.ndarray:
    """Diagonal of H P(t) H' per unit N^2 by the Taylor series of P(t) = int_0^t e^{Fu} G G' e^{F'u} du; (n, 7).

    P(t) = sum_n t^{n+1} / (n+1)! C_n with C_0 = G G', C_n = F C_{n-1} + C_{n-1} F' (the derivatives of P at 0).
    Velocity entries start at C_2 (t^3) and position entries at C_4 (t^5) exactly, so the leading terms are
    the short-time power laws and no term cancels while omega_s t < 1: accurate to round-off for small t.
    """
    Fs, Gs, Hs, _ = _scaled_system(latitude)
    c = Gs @ Gs.T
    coef = np.empty((_SERIES_TERMS, 7))
    for n in range(_SERIES_TERMS):
        coef[n] = np.einsum("ij,jk,ik->i", Hs, c, Hs)
        c = Fs @ c + c @ Fs.T
    # t^{n+1} / (n+1)! as a running product (no overflow), (len(t), terms)
    powers = np.cumprod(t[:, None] / np.arange(1, _SERIES_TERMS + 1)[None, :], axis=1)
    return np.maximum(powers @ coef, 0.0)


def _modal_variances(latitude: float, t: np.ndarray) -> np.ndarray:
    """Diagonal of H P(t) H' per unit N^2 by the modal closed form; (n, 7).

    Times with omega_s t < ``SERIES_PHASE`` are taken from the Taylor series (:func:`_series_variances`),
    where the modal form loses the t^5 position and t^3 velocity terms to cancellation.
    """
    Fs, Gs, Hs, w_s = _scaled_system(latitude)
    short = w_s * t < SERIES_PHASE
    out = np.empty((t.size, 7))
    if np.any(short):
        out[short] = _series_variances(latitude, t[short])
    if np.all(short):
        return out
    out[~short] = _modal_closed_form(Fs, Gs, Hs, t[~short])
    return out


def _modal_closed_form(Fs: np.ndarray, Gs: np.ndarray, Hs: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The modal closed form on the scaled system (module docstring)."""
    lam, V = np.linalg.eig(Fs)
    Vinv = np.linalg.inv(V)
    B = Vinv @ Gs
    M = B @ B.conj().T
    z = lam[:, None] + lam.conj()[None, :]
    HV = Hs @ V                                         # (7, 7) outputs by modes
    Pm = M[None] * (t[:, None, None] * _phi1(z[None] * t[:, None, None]))     # (n, 7, 7) modal covariances
    out = np.real(np.einsum("im,kmn,in->ki", HV, Pm, HV.conj(), optimize=True))
    return np.maximum(out, 0.0)


def _schuler_variances(latitude: float, t: np.ndarray) -> np.ndarray:
    R_M, R_N = (float(r) for r in earth.radii(latitude))
    g = float(earth.normal_gravity(latitude, 0.0))
    out = np.empty((t.size, 7))
    for col_phi, col_v, col_p, R in ((0, 4, 6, R_M), (1, 3, 5, R_N)):   # north channel, east channel
        w = np.sqrt(g / R)
        s1, s2 = np.sin(w * t), np.sin(2 * w * t)
        out[:, col_phi] = t / 2 + s2 / (4 * w)
        out[:, col_v] = (g / w) ** 2 * (t / 2 - s2 / (4 * w))
        out[:, col_p] = R**2 * (1.5 * t - 2 * s1 / w + s2 / (4 * w))
        short = w * t < SERIES_PHASE        # the velocity and position forms cancel there: their Taylor series
        if np.any(short):
            v_series, p_series = _schuler_series(w * t[short])
            out[short, col_v] = (g / w) ** 2 / w * v_series
            out[short, col_p] = R**2 / w * p_series
    out[:, 2] = t + np.tan(latitude) ** 2 * out[:, 5] / R_N**2
    return np.maximum(out, 0.0)


def _schuler_series(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Taylor series of x/2 - sin(2x)/4 and 3x/2 - 2 sin x + sin(2x)/4 (x = omega t < 1), term by term.

    x/2 - sin(2x)/4 = sum_{k>=1} (-1)^(k+1) (2x)^(2k+1) / (4 (2k+1)!)            (leading x^3/3);
    3x/2 - 2 sin x + sin(2x)/4 = sum_{k>=2} (-1)^k (2^(2k-1) - 2) x^(2k+1) / (2k+1)!   (leading x^5/20).
    """
    v = np.zeros(x.shape)
    p = np.zeros(x.shape)
    for k in range(1, 16):                  # x < 0.5: the 16th term is below 1e-40 of the first
        fact = float(np.prod(np.arange(1, 2 * k + 2, dtype=float)))
        v += (-1) ** (k + 1) * (2 * x) ** (2 * k + 1) / (4 * fact)
        if k >= 2:
            p += (-1) ** k * (2.0 ** (2 * k - 1) - 2.0) * x ** (2 * k + 1) / fact
    return v, p


def _short_variances(latitude: float, t: np.ndarray) -> np.ndarray:
    g = float(earth.normal_gravity(latitude, 0.0))
    out = np.empty((t.size, 7))
    out[:, 0:3] = t[:, None]
    out[:, 3:5] = (g**2 * t**3 / 3)[:, None]
    out[:, 5:7] = (g**2 * t**5 / 20)[:, None]
    return out


def static_error_sigma(arw: float, t, latitude: float, *, model: str = "earth") -> StaticErrorSigma:
    """1 sigma static-INS errors caused by white gyro noise N on all axes (Book §2.5.2-§2.5.3).

    Parameters
    ----------
    arw : float
        N (rad/sqrt(s)), > 0.
    t : float or (n,) array
        Times since the start of navigation (s), >= 0 (the errors start from zero).
    latitude : float
        Geodetic latitude (rad), |L| < pi/2 (the ENU equations divide by cos L).
    model : {"earth", "schuler", "short"}
        "earth": exact modal closed form with Earth-rate coupling (Schuler, Foucault and Earth
        periods); "schuler": Earth rate neglected, the analytic forms of the module docstring;
        "short": the leading t^{1/2}, t^{3/2}, t^{5/2} terms.

    Returns
    -------
    StaticErrorSigma
        Every sigma is linear in N (the model is linear).
    """
    arw = _check_arw(arw)
    times = _check_times(t)
    lat = _check_latitude(latitude)
    check_choice(model, "model", MODELS)
    var = {"earth": _modal_variances, "schuler": _schuler_variances, "short": _short_variances}[model](lat, times)
    sd = arw * np.sqrt(var)
    return StaticErrorSigma(t=times, tilt_east=sd[:, 0], tilt_north=sd[:, 1], heading=sd[:, 2],
                            velocity_east=sd[:, 3], velocity_north=sd[:, 4], position_east=sd[:, 5],
                            position_north=sd[:, 6], arw=arw, latitude=lat, model=model)


def required_arw(target: float, t: float, latitude: float, quantity: str = "heading", *,
                 model: str = "earth") -> float:
    """ARW N whose 1 sigma ``quantity`` error at time ``t`` equals ``target`` (Book §2.5.4).

    The errors are linear in N, so N = target / sigma(N = 1).

    Parameters
    ----------
    target : float
        The error, SI (rad for tilt and heading, m/s for velocity, m for position).
    t : float
        Time (s), > 0.
    latitude : float
        Latitude (rad).
    quantity : {"tilt", "heading", "velocity", "position"}
        The error.
    model : str
        The error model of :func:`static_error_sigma`.

    Returns
    -------
    float
        N (rad/sqrt(s)).
    """
    target = check_positive(target, "target")
    t = check_positive(t, "t")
    check_choice(quantity, "quantity", QUANTITIES)
    unit = static_error_sigma(1.0, t, latitude, model=model).quantity(quantity)[0]
    return float(target / unit)


def arw_bias_crossover(arw: float, bias: float) -> float:
    """Time where the ARW angle N sqrt(t) equals the bias-drift angle eps t: t* = (N/eps)^2 (Book §2.4).

    Parameters
    ----------
    arw : float
        N (rad/sqrt(s)).
    bias : float
        eps (rad/s).

    Returns
    -------
    float
        t* (s).
    """
    return (_check_arw(arw) / check_positive(bias, "bias")) ** 2


# ----------------------------------------------------------------------------- line of sight (Book §2.7)
@dataclass(frozen=True)
class LosJitter:
    """Line-of-sight jitter from gyro ARW (Book §2.7).

    Attributes
    ----------
    sigma : float
        Steady-state 1 sigma LOS angle (rad) from the closed loop's H2 norm (python-control).
    sigma_closed_form : float
        N / sqrt(2 omega_t).
    track_bandwidth_hz, rate_bandwidth_hz : float
        The loops' bandwidths (Hz).
    arw : float
        N (rad/sqrt(s)).
    system : control.TransferFunction
        From gyro rate noise to LOS angle, H(s) = -omega_r / (s^2 + omega_r s + omega_r omega_t).
    """

    sigma: float
    sigma_closed_form: float
    track_bandwidth_hz: float
    rate_bandwidth_hz: float
    arw: float
    system: object

    def summary(self) -> str:
        """One line: the two bandwidths and the jitter in microradians.

        Returns
        -------
        str
            The text.
        """
        return (f"track {self.track_bandwidth_hz:.3g} Hz, rate {self.rate_bandwidth_hz:.3g} Hz: jitter "
                f"{self.sigma * 1e6:.4g} urad (closed form {self.sigma_closed_form * 1e6:.4g} urad)")


def _los_system(track_bandwidth_hz: float, rate_bandwidth_hz: float):
    import control as ct  # lazy: python-control costs about 1.2 s to import

    wt = 2 * np.pi * check_positive(track_bandwidth_hz, "track_bandwidth_hz")
    wr = 2 * np.pi * check_positive(rate_bandwidth_hz, "rate_bandwidth_hz")
    if wr <= wt:
        raise ValueError("rate_bandwidth_hz must exceed track_bandwidth_hz (the inner loop is the faster one)")
    return ct, ct.tf([-wr], [1.0, wr, wr * wt], name="gyro_noise_to_los"), wt


def los_jitter(arw: float, track_bandwidth_hz: float, rate_bandwidth_hz: float) -> LosJitter:
    """Pointing jitter of a rate-stabilised line of sight with a track loop, driven by gyro ARW (Book §2.7).

    Model: the rate loop (bandwidth omega_r) makes the measured LOS rate follow the track loop's
    command, omega' = omega_r (omega_t (-theta) - (omega + n)), theta' = omega, with n the gyro's
    white rate noise (two-sided PSD N^2) and omega_t the track-loop bandwidth. Then
    theta = H(s) n, H(s) = -omega_r / (s^2 + omega_r s + omega_r omega_t), and
    sigma_theta^2 = N^2 ||H||_2^2 = N^2 / (2 omega_t): the jitter depends on the track bandwidth only.
    Without a track loop (omega_t -> 0) the LOS angle is the gyro's angle random walk N sqrt(t).

    The H2 norm is computed with python-control (controllability Gramian of the state-space form).

    Parameters
    ----------
    arw : float
        N (rad/sqrt(s)).
    track_bandwidth_hz : float
        omega_t / 2 pi (Hz).
    rate_bandwidth_hz : float
        omega_r / 2 pi (Hz), above the track bandwidth.

    Returns
    -------
    LosJitter
        The jitter and the loop.

    Raises
    ------
    ValueError
        If the rate loop is not faster than the track loop.
    """
    arw = _check_arw(arw)
    ct, sys, wt = _los_system(track_bandwidth_hz, rate_bandwidth_hz)
    ss = ct.tf2ss(sys)
    Wc = ct.lyap(ss.A, ss.B @ ss.B.T)
    h2 = float(np.sqrt(np.trace(ss.C @ Wc @ ss.C.T)))
    return LosJitter(sigma=arw * h2, sigma_closed_form=arw / np.sqrt(2 * wt),
                     track_bandwidth_hz=float(track_bandwidth_hz), rate_bandwidth_hz=float(rate_bandwidth_hz),
                     arw=arw, system=sys)


def simulate_los(arw: float, track_bandwidth_hz: float, rate_bandwidth_hz: float, duration: float, fs: float,
                 rng=None, *, seeds=None) -> tuple[np.ndarray, np.ndarray]:
    """Time-domain LOS angle (rad) for white gyro rate noise through the loop of :func:`los_jitter`.

    The loop is discretised exactly for piecewise-constant input (zero-order hold) with python-control;
    the gyro output is the interval mean of white noise, variance N^2 fs per sample.

    Parameters
    ----------
    arw : float
        N (rad/sqrt(s)).
    track_bandwidth_hz, rate_bandwidth_hz : float
        The loops' bandwidths (Hz).
    duration : float
        Simulated time (s).
    fs : float
        Gyro sample rate (Hz).
    rng : numpy.random.Generator or int, optional
        Source of the noise without ``seeds``.
    seeds : sequence of int, optional
        One seed per run (e.g. :func:`fogbook.book.claims.seed_set`): theta then has one row per seed, run k
        driven by noise drawn from ``seeds[k]`` alone.

    Returns
    -------
    t : numpy.ndarray
        Times (s).
    theta : numpy.ndarray
        LOS angle (rad); (len(seeds), n) with ``seeds``.
    """
    from scipy.signal import lfilter  # lazy: scipy.signal costs ~0.3 s

    arw = _check_arw(arw)
    duration = check_positive(duration, "duration")
    fs = check_positive(fs, "fs")
    n = check_int(int(round(duration * fs)), "duration * fs", minimum=16)
    ct, sys, _ = _los_system(track_bandwidth_hz, rate_bandwidth_hz)
    dsys = ct.sample_system(sys, 1.0 / fs, method="zoh", name="gyro_noise_to_los_d")
    t = np.arange(n) / fs
    if seeds is None:
        u = as_rng(rng).standard_normal(n) * arw * np.sqrt(fs)
    else:
        u = np.stack([as_rng(s).standard_normal(n) for s in check_seeds(seeds)]) * arw * np.sqrt(fs)
    # the discrete transfer function num(z)/den(z) (zero initial state), as python-control's forced_response
    # computes it, filtered along time: lfilter wants both polynomials in powers of z^-1 of the same length
    num, den = np.atleast_1d(np.squeeze(dsys.num[0][0])), np.atleast_1d(np.squeeze(dsys.den[0][0]))
    num = np.concatenate([np.zeros(den.size - num.size), num])
    return t, lfilter(num, den, u, axis=-1)
