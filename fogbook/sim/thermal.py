"""Temperature and the fibre-optic gyro: thermal error model, ramp-and-soak profiles, a simulated
thermal test (Book §1.1.3, environment errors 环境误差).

§1.1.3 names temperature as the first outside influence: a practical FOG must work over a wide
temperature range, yet its bias (零偏) and scale factor (标度因数) follow the temperature, and the coil's
thermally induced non-reciprocity is an important thermal error. This module gives the simulator that
behaviour with a standard engineering model (the form thermal calibrations fit), not a device-level
heat-flow model:

    output = (1 + s(T)) Omega_in + b(T, dT/dt) + gyro noise (FogSpec),
    b(T, dT/dt) = k_1 (T - T_ref) + k_2 (T - T_ref)^2 + k_S dT/dt,
    s(T)        = s_1 (T - T_ref) + s_2 (T - T_ref)^2,

with T the coil temperature. The dT/dt term is the **Shupe effect** (D. M. Shupe, "Thermally induced
nonreciprocity in the fiber-optic interferometer", Applied Optics 19(5), 654-655, 1980). The two
waves cross a given fibre element at different times (the clockwise wave at z n_g / c after entering,
the counter-clockwise one at (L - z) n_g / c); if the element's temperature is changing, its index has
changed in between, and the two waves return with a non-reciprocal phase. Summed over the coil,

    Delta phi = (2 pi / lambda) (n_g beta / c) int_0^L dT/dt(z) (2 z - L) dz,   beta = dn/dT + n alpha,

(alpha the fibre's expansion coefficient), i.e. a rate error Delta phi / K_s with K_s = 2 pi L D / (lambda c):

    Omega_S = (n_g beta / (L D)) int_0^L dT/dt(z) (2 z - L) dz         (:func:`shupe_rate_error`).

A uniform heating rate, or one symmetric about the coil's midpoint, cancels; what counts is a rate that
differs between the two halves of the fibre, as when the outer layers of a coil warm before the inner
ones. For a heating rate growing linearly from one fibre end to the other by Delta(dT/dt) the integral
is Delta(dT/dt) L^2 / 6, so Omega_S = n_g beta L Delta(dT/dt) / (6 D) (:func:`shupe_linear_gradient`): it
grows with the fibre length, which is why long coils are wound symmetrically (quadrupole winding) so
that fibre elements at equal distance from the midpoint lie side by side. In a chamber test the
gradient is proportional to the chamber's ramp rate, hence the bias k_S dT/dt.

Profiles. :func:`ramp_soak_profile` builds a chamber profile from a start temperature and
(target, rate, soak) steps. The coil follows the chamber through a first-order lag of time constant
``time_constant_s`` (0: it follows exactly), solved in closed form on each linear piece:
T(t) = T_c(t) - r tau (1 - e^(-u/tau)) + (T_0 - T_c0) e^(-u/tau) on a piece of slope r started at u = 0,
and dT/dt = (T_c - T)/tau.

Discretisation. Each output sample is the mean over its interval [t_k, t_k + dt], like the other sim
terms: the mean of dT/dt is exactly (T(t_k+1) - T(t_k)) / dt, and the means of T and T^2 are taken with
Simpson's rule on the closed-form T (exact when T is linear over the sample, i.e. with no lag and the
profile's corners on sample edges; O(dt^4) otherwise).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._random import check_seeds, rng as as_rng
from ..units import DEG_PER_H, MINUTE, PPM
from ..validate import as_array, check_nonnegative, check_positive
from .errors import FogSpec, check_nyquist, error_increments, quantised_output, real_value, scale_factor_gain

__all__ = ["ThermalSpec", "ThermalProfile", "ThermalRecord", "ramp_soak_profile", "simulate_thermal_test",
           "shupe_rate_error", "shupe_linear_gradient", "SILICA_THERMO_OPTIC"]

#: dn/dT + n alpha of silica fibre (1/degC): dn/dT about 1.0e-5, expansion n alpha about 8e-7
SILICA_THERMO_OPTIC = 1.08e-5


@dataclass(frozen=True)
class ThermalSpec:
    """Thermal error model of one gyro axis in datasheet units (Book §1.1.3).

    Attributes
    ----------
    bias_deg_h_per_degC, bias_deg_h_per_degC2 : k_1, k_2 of the bias against T - T_ref (deg/h per degC,
        per degC^2).
    shupe_deg_h_per_degC_per_min : k_S, bias per unit rate of the coil temperature (deg/h per degC/min).
    scale_factor_ppm_per_degC, scale_factor_ppm_per_degC2 : s_1, s_2 of the scale-factor error (ppm per
        degC, per degC^2).
    temp_ref_degC : T_ref (degC), where the thermal bias and scale-factor error vanish.
    time_constant_s : lag of the coil temperature behind the chamber (s); 0 = none.
    """

    bias_deg_h_per_degC: float = 0.0
    bias_deg_h_per_degC2: float = 0.0
    shupe_deg_h_per_degC_per_min: float = 0.0
    scale_factor_ppm_per_degC: float = 0.0
    scale_factor_ppm_per_degC2: float = 0.0
    temp_ref_degC: float = 20.0
    time_constant_s: float = 0.0

    def __post_init__(self):
        for name in ("bias_deg_h_per_degC", "bias_deg_h_per_degC2", "shupe_deg_h_per_degC_per_min",
                     "scale_factor_ppm_per_degC", "scale_factor_ppm_per_degC2", "temp_ref_degC"):
            object.__setattr__(self, name, real_value(getattr(self, name), name))
        object.__setattr__(self, "time_constant_s", check_nonnegative(self.time_constant_s, "time_constant_s"))

    # SI views ------------------------------------------------------------------------------
    @property
    def bias_coefficients(self) -> np.ndarray:
        """(k_1, k_2) in rad/s per degC and per degC^2."""
        return np.array([self.bias_deg_h_per_degC, self.bias_deg_h_per_degC2]) * DEG_PER_H

    @property
    def shupe(self) -> float:
        """k_S in rad/s per (degC/s) (= rad s / s per degC)."""
        return self.shupe_deg_h_per_degC_per_min * DEG_PER_H * MINUTE

    @property
    def scale_factor_coefficients(self) -> np.ndarray:
        """(s_1, s_2) per degC and per degC^2 (dimensionless)."""
        return np.array([self.scale_factor_ppm_per_degC, self.scale_factor_ppm_per_degC2]) * PPM

    def bias(self, temperature, temperature_rate) -> np.ndarray:
        """b(T, dT/dt) (rad/s) at coil temperature T (degC) and rate dT/dt (degC/s).

        Parameters
        ----------
        temperature : array_like
            Coil temperature T (degC), any shape.
        temperature_rate : array_like
            Coil temperature rate dT/dt (degC/s), broadcastable with ``temperature``.

        Returns
        -------
        numpy.ndarray
            k_1 (T - T_ref) + k_2 (T - T_ref)^2 + k_S dT/dt (rad/s), the broadcast shape of the inputs.
        """
        d = as_array(temperature, "temperature") - self.temp_ref_degC
        rate = as_array(temperature_rate, "temperature_rate")
        k1, k2 = self.bias_coefficients
        return k1 * d + k2 * d * d + self.shupe * rate

    def scale_factor_error(self, temperature) -> np.ndarray:
        """s(T), the relative scale-factor error at coil temperature T (degC).

        Parameters
        ----------
        temperature : array_like
            Coil temperature T (degC), any shape.

        Returns
        -------
        numpy.ndarray
            s_1 (T - T_ref) + s_2 (T - T_ref)^2 (dimensionless), same shape as ``temperature``.
        """
        d = as_array(temperature, "temperature") - self.temp_ref_degC
        s1, s2 = self.scale_factor_coefficients
        return s1 * d + s2 * d * d


@dataclass(frozen=True)
class ThermalProfile:
    """A piecewise-linear chamber temperature: ``times`` (s, increasing from 0) and ``temperatures`` (degC)
    at its corners; between corners the temperature is linear.

    Attributes
    ----------
    times : numpy.ndarray
        Corner times (s), shape (m,), m >= 2, starting at 0 and strictly increasing.
    temperatures : numpy.ndarray
        Chamber temperature at each corner (degC), shape (m,).

    Raises
    ------
    ValueError
        If ``times`` is not 1-D with at least 2 values, does not start at 0 or does not increase strictly, or
        ``temperatures`` does not have the same length, or a value is not finite.
    """

    times: np.ndarray
    temperatures: np.ndarray

    def __post_init__(self):
        t = as_array(self.times, "times", ndim=1, min_len=2)
        temp = as_array(self.temperatures, "temperatures", ndim=1, shape=(t.size,))
        if t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ValueError("times must start at 0 s and increase")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "temperatures", temp)

    @property
    def duration(self) -> float:
        """Length of the profile, the last corner time (s)."""
        return float(self.times[-1])

    def chamber(self, t) -> np.ndarray:
        """Chamber temperature (degC) at times ``t`` (s).

        Parameters
        ----------
        t : array_like
            Times (s), any shape; outside the profile the end temperatures hold.

        Returns
        -------
        numpy.ndarray
            Chamber temperature (degC), same shape as ``t``, linear between the corners.
        """
        return np.interp(as_array(t, "t"), self.times, self.temperatures)

    def coil(self, t, time_constant_s: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Coil temperature (degC) and its rate (degC/s) at times ``t`` (s, within the profile) for a
        first-order lag ``time_constant_s`` (closed form on each linear piece, see the module docstring).

        With no lag the rate is the slope of the piece (at a corner: of the piece that starts there).

        Parameters
        ----------
        t : array_like
            Times (s), shape (k,), each within 0 .. :attr:`duration`.
        time_constant_s : float, optional
            Lag tau of the coil behind the chamber (s), >= 0; default 0 (the coil follows exactly).

        Returns
        -------
        temperature : numpy.ndarray
            Coil temperature (degC), shape (k,).
        rate : numpy.ndarray
            Coil temperature rate dT/dt (degC/s), shape (k,).

        Raises
        ------
        ValueError
            If a time lies outside the profile, ``t`` is not 1-D, or ``time_constant_s`` < 0.
        """
        t = as_array(t, "t", ndim=1)
        tau = check_nonnegative(time_constant_s, "time_constant_s")
        if np.any(t < 0) or np.any(t > self.duration * (1 + 1e-12)):
            raise ValueError(f"t must lie within the profile, 0 .. {self.duration:g} s")
        slopes = np.diff(self.temperatures) / np.diff(self.times)
        piece = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, slopes.size - 1)
        if tau == 0.0:
            return self.chamber(t), slopes[piece]
        # coil temperature at each corner, then inside the pieces
        start = np.empty(self.times.size)
        start[0] = self.temperatures[0]
        for j, r in enumerate(slopes):
            start[j + 1] = self._lagged(start[j], self.temperatures[j], r, self.times[j + 1] - self.times[j], tau)
        u = t - self.times[piece]
        temp = self._lagged(start[piece], self.temperatures[piece], slopes[piece], u, tau)
        return temp, (self.temperatures[piece] + slopes[piece] * u - temp) / tau

    @staticmethod
    def _lagged(t0, tc0, r, u, tau):
        e = np.exp(-u / tau)
        return tc0 + r * u - r * tau * (1.0 - e) + (t0 - tc0) * e


def ramp_soak_profile(start_degC: float, steps) -> ThermalProfile:
    """Chamber profile from ``start_degC`` through ``steps`` of (target_degC, rate_degC_per_min, soak_min).

    Each step ramps linearly to its target at the given rate (> 0; a target equal to the current temperature
    is a pure soak) and then holds it for ``soak_min`` minutes (>= 0). Example: the -40 .. +60 degC test at
    1 degC/min with one-hour soaks, ``ramp_soak_profile(20, [(-40, 1, 60), (60, 1, 60), (20, 1, 30)])``.

    Parameters
    ----------
    start_degC : float
        Chamber temperature at t = 0 (degC).
    steps : array_like
        Rows (target_degC, rate_degC_per_min, soak_min), shape (k, 3), k >= 1; rate > 0, soak >= 0.

    Returns
    -------
    ThermalProfile
        The corners of the ramps and soaks, times in s.

    Raises
    ------
    ValueError
        If ``steps`` is not of shape (k, 3) with k >= 1, a rate is not > 0, a soak is negative, a value is not
        finite, or the steps neither change the temperature nor hold it for any time.
    TypeError
        If ``start_degC`` or ``steps`` is not real numeric.
    """
    temp = real_value(start_degC, "start_degC")
    rows = as_array(steps, "steps", ndim=2, shape=(None, 3), min_len=1)
    times, temps = [0.0], [temp]
    for target, rate, soak in rows:
        rate = check_positive(rate, "rate_degC_per_min")
        soak = check_nonnegative(soak, "soak_min")
        if target != temps[-1]:
            times.append(times[-1] + abs(target - temps[-1]) / rate * MINUTE)
            temps.append(float(target))
        if soak > 0:
            times.append(times[-1] + soak * MINUTE)
            temps.append(float(target))
    if len(times) < 2:
        raise ValueError("steps must change the temperature or hold it for some time")
    return ThermalProfile(np.array(times), np.array(temps))


@dataclass(frozen=True)
class ThermalRecord:
    """A simulated thermal test (Book §1.1.3), one value per output sample (interval means).

    Attributes
    ----------
    t : numpy.ndarray
        Interval start times (s), shape (n,).
    chamber : numpy.ndarray
        Chamber temperature (degC, interval mean), shape (n,).
    temperature : numpy.ndarray
        Coil temperature (degC, interval mean: what the gyro's temperature sensor reports), shape (n,).
    temperature_rate : numpy.ndarray
        Mean coil temperature rate (degC/s), shape (n,).
    input_rate : numpy.ndarray
        True input rate (rad/s), shape (n,).
    output : numpy.ndarray
        Measured rate (rad/s), shape (n,) for one run or (runs, n) with ``seeds``.
    thermal_bias : numpy.ndarray
        b(T, dT/dt) (rad/s, interval mean), shape (n,).
    scale_factor : numpy.ndarray
        s(T) (dimensionless, interval mean), shape (n,).
    seeds : tuple of int or None
        The seeds of the runs, or None for a single run drawn from ``rng``.
    fs : float
        Sampling rate (Hz).
    """

    t: np.ndarray
    chamber: np.ndarray
    temperature: np.ndarray
    temperature_rate: np.ndarray
    input_rate: np.ndarray
    output: np.ndarray
    thermal_bias: np.ndarray
    scale_factor: np.ndarray
    seeds: tuple[int, ...] | None
    fs: float


def simulate_thermal_test(gyro: FogSpec, thermal: ThermalSpec, profile: ThermalProfile, fs: float, rng=None, *,
                          input_rate=0.0, seeds=None) -> ThermalRecord:
    """Simulate one gyro axis through a chamber temperature profile (Book §1.1.3).

    measured = (1 + s(T)) (1 + SF + NL |w|/w_FS) w + b(T, dT/dt) + the FogSpec's bias and noise terms, then
    the accumulated angle is quantised (if the spec has Q).

    Parameters
    ----------
    gyro : FogSpec
        Noise, constant bias and scale factor; its ``temp_coeff_deg_h_per_degC`` is not used here: the
        thermal model is ``thermal``.
    thermal : ThermalSpec
        The thermal bias, Shupe and scale-factor model and the coil's lag.
    profile : ThermalProfile
        The chamber profile (:func:`ramp_soak_profile`); the record covers floor(duration * fs) samples.
    fs : float
        Sampling rate (Hz), > 0; a sinusoid of ``gyro`` must lie below fs/2.
    rng : int, numpy.random.Generator or None, optional
        Seed or generator for one run (``output`` (n,)); ignored when ``seeds`` is given.
    input_rate : float or array_like, optional
        True input rate (rad/s): a scalar (a static test: the Earth-rate component along the axis) or (n,)
        interval means (a rate table); default 0.
    seeds : sequence of int, optional
        One seed per run: ``output`` (runs, n), run k drawing its noise from ``seeds[k]`` alone.

    Returns
    -------
    ThermalRecord
        Interval-mean temperatures, thermal bias and scale-factor error and the measured output.

    Raises
    ------
    TypeError
        If ``gyro``, ``thermal`` or ``profile`` is not a FogSpec, ThermalSpec or ThermalProfile.
    ValueError
        If ``fs`` is not > 0, the gyro's sinusoid is at or above fs/2, the profile is shorter than one sample,
        ``input_rate`` is 1-D but not one value per sample, or ``seeds`` is not valid.
    """
    if not isinstance(gyro, FogSpec):
        raise TypeError(f"gyro must be a FogSpec, got {type(gyro).__name__}")
    if not isinstance(thermal, ThermalSpec):
        raise TypeError(f"thermal must be a ThermalSpec, got {type(thermal).__name__}")
    if not isinstance(profile, ThermalProfile):
        raise TypeError(f"profile must be a ThermalProfile (ramp_soak_profile), got {type(profile).__name__}")
    fs = check_positive(fs, "fs")
    check_nyquist(gyro, fs)
    dt = 1.0 / fs
    n = int(math.floor(profile.duration * fs + 1e-9))
    if n < 1:
        raise ValueError("the profile is shorter than one sample")
    edges = dt * np.arange(n + 1)
    mids = edges[:-1] + 0.5 * dt
    tau = thermal.time_constant_s
    t_edge, _ = profile.coil(edges, tau)
    t_mid, _ = profile.coil(mids, tau)
    simpson = lambda f0, fm, f1: (f0 + 4.0 * fm + f1) / 6.0    # noqa: E731 - interval mean of a quadratic
    d0, dm, d1 = t_edge[:-1] - thermal.temp_ref_degC, t_mid - thermal.temp_ref_degC, t_edge[1:] - thermal.temp_ref_degC
    mean_d, mean_d2 = simpson(d0, dm, d1), simpson(d0**2, dm**2, d1**2)
    rate = np.diff(t_edge) / dt
    k1, k2 = thermal.bias_coefficients
    s1, s2 = thermal.scale_factor_coefficients
    bias = k1 * mean_d + k2 * mean_d2 + thermal.shupe * rate
    sf = s1 * mean_d + s2 * mean_d2
    w = as_array(input_rate, "input_rate", ndim=(0, 1))
    if w.ndim == 1 and w.size != n:
        raise ValueError(f"input_rate must be a scalar or one value per sample ({n}), got {w.size}")
    w = np.broadcast_to(w, (n,)).astype(float)
    clean = ((1.0 + sf) * scale_factor_gain(w, gyro) * w + bias) * dt

    def one(gen):
        return quantised_output(clean + error_increments(gyro, n, dt, gen), gyro, dt, gen, "rate")

    if seeds is None:
        out, used = one(as_rng(rng)), None
    else:
        used = check_seeds(seeds)
        out = np.stack([one(as_rng(s)) for s in used])
    chamber = simpson(profile.chamber(edges[:-1]), profile.chamber(mids), profile.chamber(edges[1:]))
    return ThermalRecord(t=edges[:-1], chamber=chamber, temperature=thermal.temp_ref_degC + mean_d,
                         temperature_rate=rate, input_rate=w, output=out, thermal_bias=bias, scale_factor=sf,
                         seeds=used, fs=fs)


def shupe_rate_error(temperature_rate_along_fiber, fiber_length_m: float, coil_diameter_m: float, *,
                     group_index: float = 1.468, thermo_optic_per_degC: float = SILICA_THERMO_OPTIC) -> float:
    """Shupe rate error (rad/s) of a coil whose fibre heats at dT/dt(z) (Shupe 1980; module docstring).

    Omega_S = (n_g beta / (L D)) int_0^L dT/dt(z) (2 z - L) dz, with ``temperature_rate_along_fiber`` the
    heating rate (degC/s) at equally spaced points from the fibre's clockwise entry (z = 0) to its other end
    (z = L), taken as linear between the points and integrated exactly (a product of two linear functions on
    each interval: h (r_0 g_0 / 3 + (r_0 g_1 + r_1 g_0) / 6 + r_1 g_1 / 3), g = 2 z - L).

    Parameters
    ----------
    temperature_rate_along_fiber : array_like
        dT/dt (degC/s) at equally spaced points from z = 0 to z = L, shape (m,), m >= 2.
    fiber_length_m : float
        Fibre length L (m), > 0.
    coil_diameter_m : float
        Mean coil diameter D (m), > 0.
    group_index : float, optional
        Fibre group index n_g, > 0; default 1.468.
    thermo_optic_per_degC : float, optional
        beta = dn/dT + n alpha of the fibre (1/degC); default :data:`SILICA_THERMO_OPTIC`.

    Returns
    -------
    float
        The Shupe rate error Omega_S (rad/s).

    Raises
    ------
    ValueError
        If a length, diameter or group index is not > 0, or a value is not finite, or the rate array is not
        1-D with >= 2 values.
    TypeError
        If an argument is not real numeric.
    """
    rate = as_array(temperature_rate_along_fiber, "temperature_rate_along_fiber", ndim=1, min_len=2)
    length = check_positive(fiber_length_m, "fiber_length_m")
    diameter = check_positive(coil_diameter_m, "coil_diameter_m")
    n_g = check_positive(group_index, "group_index")
    beta = real_value(thermo_optic_per_degC, "thermo_optic_per_degC")
    z = np.linspace(0.0, length, rate.size)
    g = 2.0 * z - length
    r0, r1, g0, g1 = rate[:-1], rate[1:], g[:-1], g[1:]
    integral = float(np.sum(np.diff(z) * (r0 * g0 / 3.0 + (r0 * g1 + r1 * g0) / 6.0 + r1 * g1 / 3.0)))
    return n_g * beta * integral / (length * diameter)


def shupe_linear_gradient(rate_difference: float, fiber_length_m: float, coil_diameter_m: float, *,
                          group_index: float = 1.468, thermo_optic_per_degC: float = SILICA_THERMO_OPTIC) -> float:
    """Closed form n_g beta L Delta(dT/dt) / (6 D) (rad/s) for a heating rate that grows linearly along the fibre by
    ``rate_difference`` (degC/s) from its clockwise entry to its other end (Shupe 1980).

    Parameters
    ----------
    rate_difference : float
        Delta(dT/dt), heating rate at z = L minus that at z = 0 (degC/s).
    fiber_length_m : float
        Fibre length L (m), > 0.
    coil_diameter_m : float
        Mean coil diameter D (m), > 0.
    group_index : float, optional
        Fibre group index n_g, > 0; default 1.468.
    thermo_optic_per_degC : float, optional
        beta = dn/dT + n alpha of the fibre (1/degC); default :data:`SILICA_THERMO_OPTIC`.

    Returns
    -------
    float
        The Shupe rate error Omega_S (rad/s).

    Raises
    ------
    ValueError
        If a length, diameter or group index is not > 0, or a value is not finite.
    TypeError
        If an argument is not a real number.
    """
    length = check_positive(fiber_length_m, "fiber_length_m")
    diameter = check_positive(coil_diameter_m, "coil_diameter_m")
    return (check_positive(group_index, "group_index") * real_value(thermo_optic_per_degC, "thermo_optic_per_degC")
            * length * real_value(rate_difference, "rate_difference") / (6.0 * diameter))
