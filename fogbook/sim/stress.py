"""A FOG under accelerated stress: drifting bias and noise, plus outliers (Book §6.2).

Accelerated-stress (life) tests run gyros at raised temperature so that slow degradation shows
within days. We model the recorded output (one averaged bias value per ``sample_interval``)
of ``n_units`` gyros as

    y(t) = b0 + d * a(t) + sigma(t) e(t) + outliers,   sigma(t) = sigma0 (1 + g * a(t) / 1 h),

where a(t) = integral of AF(T(s)) ds is the *equivalent age* at the reference temperature,
with the Arrhenius acceleration factor AF(T) = exp(Ea/k_B (1/T_ref - 1/T)) (temperatures in
K). Each unit has its own drift rate d (log-normal spread ``unit_spread``) so that the units'
records diverge, as in a real batch. Outliers (acquisition glitches) hit a fraction
``outlier_prob`` of the points with size ``outlier_scale`` sigma(t) and random sign: the
raw material for the outlier rejection and weighted fusion of §6.2.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._random import rng as as_rng
from ..units import HOUR
from ..validate import as_array, check_in_range, check_int, check_nonnegative, check_positive

__all__ = ["StressSpec", "StressRecord", "acceleration_factor", "simulate_stress_test"]

K_BOLTZMANN_EV = 8.617333262e-5  #: Boltzmann constant, eV/K
ZERO_CELSIUS = 273.15


@dataclass(frozen=True)
class StressSpec:
    """Degradation model of a FOG batch under accelerated stress (Book §6.2; deg/h units for bias and noise).

    Attributes
    ----------
    bias0_deg_h : float
        Initial bias (deg/h).
    drift_deg_h_per_h : float
        Bias drift per hour of equivalent age (deg/h per h).
    noise0_deg_h : float
        Standard deviation of one recorded point at the start (deg/h).
    noise_growth_per_h : float
        Relative growth of that standard deviation per hour of equivalent age.
    activation_energy_ev : float
        Arrhenius activation energy Ea (eV).
    ref_temp_degC : float
        Reference temperature of the equivalent age (degC).
    unit_spread : float
        Log-normal sigma of the drift rate across units.
    outlier_prob : float
        Fraction of recorded points hit by an outlier (0 to 1).
    outlier_scale : float
        Outlier size, in standard deviations of the point.
    """

    bias0_deg_h: float = 0.05
    drift_deg_h_per_h: float = 2e-4
    noise0_deg_h: float = 0.005
    noise_growth_per_h: float = 2e-3
    activation_energy_ev: float = 0.7
    ref_temp_degC: float = 25.0
    unit_spread: float = 0.3
    outlier_prob: float = 0.01
    outlier_scale: float = 8.0

    def __post_init__(self):
        for name in ("noise0_deg_h", "noise_growth_per_h", "activation_energy_ev", "unit_spread", "outlier_scale"):
            check_nonnegative(getattr(self, name), name)
        check_in_range(self.outlier_prob, "outlier_prob", 0.0, 1.0)
        check_in_range(self.ref_temp_degC, "ref_temp_degC", -ZERO_CELSIUS, 1000.0, inclusive=False)


@dataclass(frozen=True)
class StressRecord:
    """Accelerated-stress test record (Book §6.2).

    Attributes
    ----------
    t : numpy.ndarray
        (n,) time of each recorded point (s, at the end of its averaging interval).
    temperature : numpy.ndarray
        (n,) chamber temperature (degC).
    age : numpy.ndarray
        (n,) equivalent age at the reference temperature (s).
    value : numpy.ndarray
        (units, n) recorded bias (deg/h).
    true_bias : numpy.ndarray
        (units, n) noise-free bias (deg/h).
    sigma : numpy.ndarray
        (n,) noise standard deviation at each point (deg/h).
    outlier : numpy.ndarray
        (units, n) bool, True where an outlier was added.
    """

    t: np.ndarray
    temperature: np.ndarray
    age: np.ndarray
    value: np.ndarray
    true_bias: np.ndarray
    sigma: np.ndarray
    outlier: np.ndarray


def acceleration_factor(temperature_degC, activation_energy_ev: float, ref_temp_degC: float = 25.0) -> np.ndarray:
    """Arrhenius acceleration factor AF = exp(Ea/k_B (1/T_ref - 1/T)) of an accelerated-stress test (Book §6.2).

    Parameters
    ----------
    temperature_degC : float or array_like
        Test temperature(s) T (degC).
    activation_energy_ev : float
        Activation energy Ea (eV), >= 0.
    ref_temp_degC : float, optional
        Reference temperature T_ref (degC).

    Returns
    -------
    numpy.ndarray
        AF, the factor by which ageing at T outpaces ageing at T_ref (same shape as ``temperature_degC``).

    Raises
    ------
    ValueError
        If a temperature is not above absolute zero or ``activation_energy_ev`` is negative.
    """
    t = as_array(temperature_degC, "temperature_degC") + ZERO_CELSIUS
    if np.any(t <= 0):
        raise ValueError("temperature_degC must be above absolute zero")
    ea = check_nonnegative(activation_energy_ev, "activation_energy_ev")
    return np.exp(ea / K_BOLTZMANN_EV * (1.0 / (ref_temp_degC + ZERO_CELSIUS) - 1.0 / t))


def simulate_stress_test(spec: StressSpec, profile, sample_interval: float = 60.0, n_units: int = 1,
                         rng=None) -> StressRecord:
    """Simulate an accelerated-stress test (Book §6.2).

    Parameters
    ----------
    spec : StressSpec
    profile : sequence of (temperature_degC, duration_h)
        Stress steps applied one after the other.
    sample_interval : float
        Averaging interval of each recorded point (s).
    n_units : int
        Number of gyros tested together.
    rng : seed or Generator

    Returns
    -------
    StressRecord
        The recorded points of every unit with their noise-free bias, noise level and outlier flags.

    Raises
    ------
    TypeError
        If ``spec`` is not a :class:`StressSpec`.
    ValueError
        If a profile duration is not positive, or the profile is shorter than one ``sample_interval``.
    """
    if not isinstance(spec, StressSpec):
        raise TypeError(f"spec must be a StressSpec, got {type(spec).__name__}")
    prof = as_array(profile, "profile", ndim=2, shape=(None, 2), min_len=1)
    if np.any(prof[:, 1] <= 0):
        raise ValueError("profile durations must be > 0 h")
    dt = check_positive(sample_interval, "sample_interval")
    n_units = check_int(n_units, "n_units", minimum=1)
    gen = as_rng(rng)
    edges = np.concatenate(([0.0], np.cumsum(prof[:, 1] * HOUR)))
    n = int(math.floor(edges[-1] / dt + 1e-9))
    if n < 1:
        raise ValueError("the profile is shorter than one sample_interval")
    t = dt * np.arange(1, n + 1)
    step = np.clip(np.searchsorted(edges, t - 0.5 * dt, side="right") - 1, 0, len(prof) - 1)
    temp = prof[step, 0]
    af = acceleration_factor(temp, spec.activation_energy_ev, spec.ref_temp_degC)
    age = np.cumsum(af * dt)  # exact for the piecewise-constant profile sampled at interval centres
    drift = spec.drift_deg_h_per_h * np.exp(spec.unit_spread * gen.standard_normal((n_units, 1)))
    true_bias = spec.bias0_deg_h + drift * (age / HOUR)
    sigma = spec.noise0_deg_h * (1.0 + spec.noise_growth_per_h * age / HOUR)
    value = true_bias + sigma * gen.standard_normal((n_units, n))
    outlier = gen.random((n_units, n)) < spec.outlier_prob
    sign = np.where(gen.random((n_units, n)) < 0.5, -1.0, 1.0)
    value = np.where(outlier, value + sign * spec.outlier_scale * sigma, value)
    return StressRecord(t=t, temperature=temp, age=age, value=value, true_bias=true_bias, sigma=sigma,
                        outlier=outlier)
