"""Fibre-optic gyro error model ``FogSpec`` and its exact simulation (Book §1.2.2).

A gyro's output error is modelled as the sum of the seven terms of Book §1.2.2 (the
IEEE Std 952 set) plus the deterministic terms engineers calibrate:

* angle random walk N: white rate noise, PSD N^2 (eq. 1-3), Allan sigma^2 = N^2/tau (eq. 1-4);
* bias instability B: a 1/f-like process (eq. 1-5), flat Allan sigma = 0.664 B (eq. 1-6);
  realised as a sum of first-order Markov processes, ceil(band decades) + 1 of them with log-spaced correlation times
  over [bi_tau_min_s/10^0.25, bi_tau_max_s*10^0.25], weights fitted (non-negative least
  squares on the closed-form Allan variance) so that the Allan deviation is flat at
  0.664 B over [bi_tau_min_s, bi_tau_max_s]; for the default 1 s .. 1000 s band the
  model curve stays within 2.7 % of 0.664 B (see :func:`bias_instability_flatness`);
* rate random walk K: integrated white noise, PSD (K/2 pi)^2/f^2 (eq. 1-7), sigma^2 = K^2 tau/3 (eq. 1-8);
* rate ramp R: Omega = R t (eq. 1-9), sigma^2 = R^2 tau^2/2 (eq. 1-10);
* quantisation Q: the *angle* is quantised in steps of sqrt(12) Q (eq. 1-11),
  sigma^2 = 3 Q^2/tau^2 (eq. 1-12);
* first-order Markov (sigma, T_c): exact discrete form, sigma^2(tau) of eq. 1-14 with
  (q_c T_c)^2 = 2 sigma^2 T_c;
* sinusoid A sin(2 pi f t + phase): sigma^2 = A^2 (sin^2(pi f tau)/(pi f tau))^2;
* constant bias, scale-factor error and nonlinearity, temperature sensitivity
  (the last three act on the true rate: :func:`apply_gyro_errors`).

Discretisation. Every random term is drawn as the exact integral of the continuous
process over each sample interval [t_k, t_k + dt], so ``output="increment"`` returns angle
increments (rad) whose white part has variance N^2 dt, and ``output="rate"`` returns the
interval *means* (rad/s) whose white part has variance N^2/dt. Because the samples are
interval means (what an integrating FOG reports), the Allan variance of a simulated record
equals the closed form of each term at every tau = m dt, including tau = dt, where point
samples of a Markov process would differ.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields

import numpy as np

from .._random import rng as as_rng
from ..units import ARCSEC, DEG_PER_H, DEG_PER_H2, DEG_PER_H_PER_SQRT_H, DEG_PER_S, DEG_PER_SQRT_H, PPM, DEG
from ..validate import as_array, check_choice, check_int, check_nonnegative, check_positive
from . import _noise

__all__ = [
    "SensorSpec",
    "FogSpec",
    "BI_FLAT_FACTOR",
    "simulate_gyro_error",
    "apply_gyro_errors",
    "bias_instability_flatness",
    "allan_closed_form",
    "real_value",
    "check_nyquist",
    "error_increments",
    "quantised_output",
    "scale_factor_gain",
]

BI_FLAT_FACTOR = _noise.BI_FLAT_FACTOR

_NONNEG = ("arw_deg_sqrt_h", "bias_instability_deg_h", "rrw_deg_h_sqrt_h", "quant_arcsec",
           "markov_sigma_deg_h", "sine_amp_deg_h", "sine_freq_hz")
_REAL = ("ramp_deg_h2", "bias_deg_h", "scale_factor_ppm", "nonlinearity_ppm", "temp_coeff_deg_h_per_degC",
         "sine_phase_deg", "temp_ref_degC")


class SensorSpec:
    """Behaviour shared by the sensor spec dataclasses (:class:`FogSpec`, ``AccelSpec``)."""

    bi_tau_min_s: float
    bi_tau_max_s: float

    def _check_bi_band(self) -> None:
        """The bias-instability band [bi_tau_min_s, bi_tau_max_s] must be positive and non-empty."""
        lo = check_positive(self.bi_tau_min_s, "bi_tau_min_s")
        hi = check_positive(self.bi_tau_max_s, "bi_tau_max_s")
        if hi <= lo:
            raise ValueError(f"bi_tau_max_s must exceed bi_tau_min_s, got {hi} <= {lo}")

    def replace(self, **changes):
        """Return a copy with some fields changed (validated again by ``__post_init__``).

        Parameters
        ----------
        **changes
            New values of fields, by field name.

        Returns
        -------
        SensorSpec
            A spec of the same class with those fields changed.

        Raises
        ------
        TypeError
            If a name is not a field of the spec.
        """
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise TypeError(f"unknown {type(self).__name__} field(s): {', '.join(sorted(unknown))}")
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class FogSpec(SensorSpec):
    """Error specification of one gyro axis in datasheet units (Book §1.2.2).

    Attributes
    ----------
    arw_deg_sqrt_h : angle random walk N (deg/sqrt(h)).
    bias_instability_deg_h : bias instability B (deg/h); Allan floor 0.664 B.
    rrw_deg_h_sqrt_h : rate random walk K (deg/h/sqrt(h)).
    ramp_deg_h2 : rate ramp R (deg/h^2), may be negative.
    quant_arcsec : quantisation coefficient Q of eq. 1-12 (arcsec); angle step = sqrt(12) Q.
    markov_sigma_deg_h : standard deviation sigma of the first-order Markov bias (deg/h). The book
        writes its autocorrelation as (q_c^2 T_c / 2) e^(-|t|/T_c), so sigma^2 = q_c^2 T_c / 2 and the
        PSD of eq. 1-13 is (q_c T_c)^2 / (1 + (2 pi f T_c)^2) = 2 sigma^2 T_c / (1 + (2 pi f T_c)^2).
    markov_tc_s : its correlation time T_c (s); must be finite and > 0 when markov_sigma_deg_h > 0.
    sine_amp_deg_h, sine_freq_hz, sine_phase_deg : sinusoidal rate error A sin(2 pi f t + phase).
    bias_deg_h : constant bias (deg/h).
    scale_factor_ppm : scale-factor error (ppm).
    nonlinearity_ppm : scale-factor nonlinearity (ppm at full scale): the scale factor grows
        linearly with |rate| / full_scale_deg_s, reaching this value at full scale.
    full_scale_deg_s : input range used by the nonlinearity (deg/s).
    temp_coeff_deg_h_per_degC : bias temperature sensitivity (deg/h per degC).
    temp_ref_degC : temperature at which the bias is ``bias_deg_h`` (degC).
    bi_tau_min_s, bi_tau_max_s : band (s) over which the bias-instability Allan curve is flat.
    magnetic_deg_h_per_mT : Faraday-effect (magneto-optic) sensitivity of the coil (deg/h per mT),
        (k_a, k_1, k_2) in the gyro's own axes: a field B (mT) gives the bias k_a B_a + k_1 B_1 + k_2 B_2
        with B_a along the sensitive axis and B_1, B_2 along the next two body axes in cyclic order
        (x gyro: y, z; y gyro: z, x; z gyro: x, y), so one spec serves all three gyros of a triad. A
        scalar is the axial sensitivity k_a alone. The field is an input of
        :meth:`fogbook.sim.Imu.measure` (``magnetic_field_mT``, body frame).

    Raises
    ------
    TypeError
        If a field is not a real number (``markov_tc_s``, the magnetic sensitivity, any other field).
    ValueError
        If a field that must be >= 0 is negative, a value is not finite, ``markov_tc_s`` is not > 0 (or is
        infinite with a Markov term), ``full_scale_deg_s`` is not > 0 or the bias-instability band is empty.
    """

    arw_deg_sqrt_h: float = 0.0
    bias_instability_deg_h: float = 0.0
    rrw_deg_h_sqrt_h: float = 0.0
    ramp_deg_h2: float = 0.0
    quant_arcsec: float = 0.0
    markov_sigma_deg_h: float = 0.0
    markov_tc_s: float = math.inf
    sine_amp_deg_h: float = 0.0
    sine_freq_hz: float = 0.0
    bias_deg_h: float = 0.0
    scale_factor_ppm: float = 0.0
    nonlinearity_ppm: float = 0.0
    temp_coeff_deg_h_per_degC: float = 0.0
    sine_phase_deg: float = 0.0
    full_scale_deg_s: float = 500.0
    temp_ref_degC: float = 20.0
    bi_tau_min_s: float = 1.0
    bi_tau_max_s: float = 1000.0
    magnetic_deg_h_per_mT: float | tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "magnetic_deg_h_per_mT", _magnetic_sensitivity(self.magnetic_deg_h_per_mT))
        for name in _NONNEG:
            object.__setattr__(self, name, check_nonnegative(getattr(self, name), name))
        for name in _REAL:
            object.__setattr__(self, name, real_value(getattr(self, name), name))
        tc = self.markov_tc_s
        if isinstance(tc, bool) or not isinstance(tc, (int, float, np.floating, np.integer)):
            raise TypeError(f"markov_tc_s must be a real number, got {type(tc).__name__}")
        if not tc > 0:
            raise ValueError(f"markov_tc_s must be > 0 (correlation time), got {tc}")
        if self.markov_sigma_deg_h > 0 and not math.isfinite(tc):
            raise ValueError("markov_tc_s must be finite when markov_sigma_deg_h > 0")
        object.__setattr__(self, "markov_tc_s", float(tc))
        check_positive(self.full_scale_deg_s, "full_scale_deg_s")
        self._check_bi_band()

    @classmethod
    def from_noise_fit(cls, fit, **fields) -> "FogSpec":
        """The gyro a fitted Allan curve describes: one path from a noise fit to the simulator (Book §1.2.4).

        ``fit`` is a :class:`fogbook.allan.NoiseFit` of a gyro record; each identified term
        ``fit[name]`` (``"Q"``, ``"N"``, ``"B"``, ``"K"``, ``"R"``, ``"markov"``, ``"sine"``) is read
        through its SI value ``value_si`` and converted to this spec's datasheet units (terms
        the fit does not have or did not activate are 0). ``fit.markov_tc`` and ``fit.sine_freq``
        give the Markov correlation time and the sinusoid frequency. Keyword ``fields`` set or
        override other fields (``bias_deg_h``, ``bi_tau_min_s`` ...).

        Parameters
        ----------
        fit : fogbook.allan.NoiseFit
            The noise fit of a gyro (rad/s) record.
        **fields
            Other fields of the spec, set or overriding what the fit gives.

        Returns
        -------
        FogSpec
            The spec whose simulated Allan curve is the fitted one.
        """
        values = {}
        for term, (field, unit) in _FIT_TERMS.items():
            est = _fit_term(fit, term)
            if est is not None:
                values[field] = abs(float(est.value_si)) / _UNIT_SI[unit]
        if "markov_sigma_deg_h" in values:
            values["markov_tc_s"] = float(fit.markov_tc)
        if "sine_amp_deg_h" in values:
            values["sine_freq_hz"] = float(fit.sine_freq)
        values.update(fields)
        return cls(**values)

    # SI views -------------------------------------------------------------------------
    @property
    def arw(self) -> float:
        """N in rad/sqrt(s)."""
        return self.arw_deg_sqrt_h * DEG_PER_SQRT_H

    @property
    def bias_instability(self) -> float:
        """B in rad/s."""
        return self.bias_instability_deg_h * DEG_PER_H

    @property
    def rrw(self) -> float:
        """K in rad/s/sqrt(s)."""
        return self.rrw_deg_h_sqrt_h * DEG_PER_H_PER_SQRT_H

    @property
    def ramp(self) -> float:
        """R in rad/s^2."""
        return self.ramp_deg_h2 * DEG_PER_H2

    @property
    def quant(self) -> float:
        """Q in rad (eq. 1-12 coefficient)."""
        return self.quant_arcsec * ARCSEC

    @property
    def quant_step(self) -> float:
        """Angle quantisation step sqrt(12) Q in rad."""
        return math.sqrt(12.0) * self.quant

    @property
    def markov_sigma(self) -> float:
        """Markov standard deviation in rad/s."""
        return self.markov_sigma_deg_h * DEG_PER_H

    @property
    def bias(self) -> float:
        """Constant bias in rad/s."""
        return self.bias_deg_h * DEG_PER_H

    @property
    def magnetic_rad_s_per_mT(self) -> np.ndarray:
        """Faraday sensitivity (k_a, k_1, k_2) in rad/s per mT (gyro axes, see the class docstring)."""
        return np.asarray(self.magnetic_deg_h_per_mT) * DEG_PER_H

    def _allan_terms(self) -> dict:
        """SI coefficients of the Allan closed form (:func:`allan_closed_form`)."""
        return {"white": self.arw, "rrw": self.rrw, "ramp": self.ramp, "quant": self.quant,
                "markov_sigma": self.markov_sigma, "markov_tc": self.markov_tc_s,
                "bias_instability": self.bias_instability, "sine_amp": self.sine_amp_deg_h * DEG_PER_H,
                "sine_freq": self.sine_freq_hz}


def _magnetic_sensitivity(value) -> tuple:
    """``magnetic_deg_h_per_mT`` as a 3-tuple of finite floats; a scalar is the axial sensitivity alone."""
    if isinstance(value, (bool, str, bytes)):
        raise TypeError(f"magnetic_deg_h_per_mT must be a real number or 3 real numbers, got {type(value).__name__}")
    k = as_array(value, "magnetic_deg_h_per_mT", ndim=(0, 1))
    if k.ndim == 0:
        return (float(k), 0.0, 0.0)
    if k.size != 3:
        raise ValueError(f"magnetic_deg_h_per_mT must be a scalar (axial) or (axial, next axis, axis after), got "
                         f"{k.size} values")
    return tuple(float(v) for v in k)



#: NoiseFit term -> (FogSpec field, datasheet unit of that field)
_FIT_TERMS = {"Q": ("quant_arcsec", "arcsec"), "N": ("arw_deg_sqrt_h", "deg/sqrt(h)"),
              "B": ("bias_instability_deg_h", "deg/h"), "K": ("rrw_deg_h_sqrt_h", "deg/h/sqrt(h)"),
              "R": ("ramp_deg_h2", "deg/h^2"), "markov": ("markov_sigma_deg_h", "deg/h"),
              "sine": ("sine_amp_deg_h", "deg/h")}
_UNIT_SI = {"arcsec": ARCSEC, "deg/sqrt(h)": DEG_PER_SQRT_H, "deg/h": DEG_PER_H, "deg/h/sqrt(h)": DEG_PER_H_PER_SQRT_H,
            "deg/h^2": DEG_PER_H2}


def _fit_term(fit, name: str):
    """The fitted term ``name`` of a NoiseFit if it is present and active, else None; refuses non-gyro fits."""
    try:
        est = fit[name]
    except (KeyError, TypeError):
        return None
    if not getattr(est, "active", True) or not float(est.value_si) > 0:
        return None
    unit = str(getattr(est, "unit_si", "rad"))
    if not unit.startswith("rad"):
        raise ValueError(f"fit term {name} has SI unit {unit!r}: FogSpec.from_noise_fit needs a gyro (rad/s) fit")
    return est


def real_value(value, name: str) -> float:
    """``value`` as a finite float.

    Parameters
    ----------
    value : int or float
        The number to check.
    name : str
        The argument's name, for the error message.

    Returns
    -------
    float
        ``value`` as a float.

    Raises
    ------
    TypeError
        If ``value`` is not a real number (a bool is refused too).
    ValueError
        If ``value`` is NaN or infinite.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def _check_spec(spec) -> FogSpec:
    if not isinstance(spec, FogSpec):
        raise TypeError(f"spec must be a FogSpec, got {type(spec).__name__}")
    return spec


def check_nyquist(spec: FogSpec, fs: float, name: str = "sine_freq_hz") -> None:
    """Refuse a spec whose sinusoid lies at or above the Nyquist frequency fs/2.

    Parameters
    ----------
    spec : FogSpec
        The gyro spec (its ``sine_amp_deg_h`` and ``sine_freq_hz``).
    fs : float
        Sampling rate (Hz).
    name : str, optional
        The name the error message gives the frequency.

    Raises
    ------
    ValueError
        If the spec has a sinusoid at or above fs/2.
    """
    freq = spec.sine_freq_hz
    if spec.sine_amp_deg_h > 0 and freq >= fs / 2.0:
        raise ValueError(f"{name} = {freq} Hz must be below the Nyquist frequency fs/2 = {fs / 2.0} Hz")


def error_increments(spec: FogSpec, n: int, dt: float, rng: np.random.Generator) -> np.ndarray:
    """Sum of the additive error terms of ``spec`` as exact interval integrals, without quantisation (Book §1.2.2).

    Parameters
    ----------
    spec : FogSpec
        The gyro's error terms.
    n : int
        Number of intervals.
    dt : float
        Interval length (s).
    rng : numpy.random.Generator
        Source of the random terms.

    Returns
    -------
    numpy.ndarray
        (n,) error angle accumulated over each interval (rad).
    """
    out = np.full(n, spec.bias * dt)
    white = spec.arw
    if spec.bias_instability > 0:
        # the white noise is absorbed exactly into the first Markov term (one normal fewer per sample)
        out += _noise.flicker_increments(spec.bias_instability, spec.bi_tau_min_s, spec.bi_tau_max_s, n, dt, rng,
                                         white=white)
        white = 0.0
    if white > 0:
        out += _noise.white_increments(white, n, dt, rng)
    if spec.rrw > 0:
        out += _noise.rrw_increments(spec.rrw, n, dt, rng)
    if spec.ramp != 0:
        out += _noise.ramp_increments(spec.ramp, n, dt)
    if spec.markov_sigma > 0:
        out += _noise.markov_increments(spec.markov_sigma, spec.markov_tc_s, n, dt, rng)
    if spec.sine_amp_deg_h > 0:
        out += _noise.sine_increments(spec.sine_amp_deg_h * DEG_PER_H, spec.sine_freq_hz,
                                      spec.sine_phase_deg * DEG, n, dt)
    return out


def quantised_output(inc: np.ndarray, spec: FogSpec, dt: float, rng: np.random.Generator,
                     output: str) -> np.ndarray:
    """Quantise the accumulated angle of increments ``inc`` (if the spec has Q) and return increments or rates.

    Parameters
    ----------
    inc : numpy.ndarray
        (n,) angle increments (rad).
    spec : FogSpec
        The gyro spec (its quantisation coefficient Q).
    dt : float
        Interval length (s).
    rng : numpy.random.Generator
        Source of the random start of the quantiser.
    output : {"rate", "increment"}
        What to return.

    Returns
    -------
    numpy.ndarray
        (n,) quantised increments (rad), or those divided by ``dt`` (rad/s) for "rate".
    """
    if spec.quant > 0:
        inc = _noise.quantise_increments(inc, spec.quant_step, rng)
    return inc if output == "increment" else inc / dt


def simulate_gyro_error(spec: FogSpec, n: int, fs: float, rng=None, output: str = "rate") -> np.ndarray:
    """Simulate the error-only output of one gyro at rest with zero input (Book §1.2.2).

    Parameters
    ----------
    spec : FogSpec
    n : int
        Number of samples (>= 1).
    fs : float
        Sampling rate (Hz), > 0; a sinusoid must lie below fs/2.
    rng : seed or numpy.random.Generator
    output : {"rate", "increment"}
        "rate": interval-mean rates (rad/s), white part variance N^2 fs;
        "increment": angle increments (rad), white part variance N^2/fs.

    Returns
    -------
    numpy.ndarray, shape (n,)
        Quantisation (if any) is applied to the accumulated error angle; scale-factor and
        temperature terms need a true rate and a temperature and are applied by
        :func:`apply_gyro_errors`.
    """
    spec = _check_spec(spec)
    n = check_int(n, "n", minimum=1)
    fs = check_positive(fs, "fs")
    check_choice(output, "output", ("rate", "increment"))
    check_nyquist(spec, fs)
    gen = as_rng(rng)
    dt = 1.0 / fs
    return quantised_output(error_increments(spec, n, dt, gen), spec, dt, gen, output)


def scale_factor_gain(rate: np.ndarray, spec: FogSpec) -> np.ndarray:
    """Scale-factor gain of the output: 1 + k0 + k1 |rate| / full_scale, with k0, k1 from ppm (Book §1.2.2).

    Parameters
    ----------
    rate : numpy.ndarray
        True input rates (rad/s).
    spec : FogSpec
        The gyro spec (``scale_factor_ppm``, ``nonlinearity_ppm``, ``full_scale_deg_s``).

    Returns
    -------
    numpy.ndarray
        The gain applied to each rate (same shape as ``rate``).
    """
    return 1.0 + spec.scale_factor_ppm * PPM + spec.nonlinearity_ppm * PPM * np.abs(rate) / (
        spec.full_scale_deg_s * DEG_PER_S)


def apply_gyro_errors(true_rate, spec: FogSpec, fs: float, rng=None, temperature=None,
                      output: str = "rate") -> np.ndarray:
    """Return the measured output of one gyro for a true input rate (Book §1.2.2, §1.1.3).

    measured = (1 + SF + NL |w|/w_FS) w + bias + k_T (T - T_ref) + random terms, then the
    accumulated angle is quantised.

    Parameters
    ----------
    true_rate : array_like, shape (n,)
        True input rate (rad/s) as the mean over each sample interval.
    spec : FogSpec
    fs : float
        Sampling rate (Hz).
    rng : seed or Generator
    temperature : array_like (n,) or float, optional
        Gyro temperature (degC); default: the reference temperature (no thermal bias).
    output : {"rate", "increment"}

    Returns
    -------
    numpy.ndarray
        (n,) measured rates (rad/s) or angle increments (rad).

    Raises
    ------
    ValueError
        If ``temperature`` is neither a scalar nor one value per sample.
    """
    spec = _check_spec(spec)
    w = as_array(true_rate, "true_rate", ndim=1, min_len=1)
    fs = check_positive(fs, "fs")
    check_choice(output, "output", ("rate", "increment"))
    check_nyquist(spec, fs)
    gen = as_rng(rng)
    dt = 1.0 / fs
    inc = scale_factor_gain(w, spec) * w * dt + error_increments(spec, w.size, dt, gen)
    if temperature is not None:
        temp = as_array(temperature, "temperature")
        if temp.ndim not in (0, 1) or (temp.ndim == 1 and temp.size != w.size):
            raise ValueError(f"temperature must be a scalar or have shape ({w.size},), got {temp.shape}")
        inc = inc + spec.temp_coeff_deg_h_per_degC * DEG_PER_H * (temp - spec.temp_ref_degC) * dt
    return quantised_output(inc, spec, dt, gen, output)


def bias_instability_flatness(tau_min: float = 1.0, tau_max: float = 1000.0) -> float:
    """Worst relative deviation of the model bias-instability Allan deviation from 0.664 B over a band (Book §1.2.2).

    Parameters
    ----------
    tau_min, tau_max : float
        The band (s) over which the Markov sum is designed to be flat.

    Returns
    -------
    float
        The largest relative deviation of the model's Allan deviation from 0.664 B in the band.

    Raises
    ------
    ValueError
        If ``tau_max`` does not exceed ``tau_min``.
    """
    lo = check_positive(tau_min, "tau_min")
    hi = check_positive(tau_max, "tau_max")
    if hi <= lo:
        raise ValueError("tau_max must exceed tau_min")
    return _noise.flicker_design(lo, hi)[2]


def allan_closed_form(spec: SensorSpec, tau) -> np.ndarray:
    """Closed-form Allan deviation of the random and ramp terms of ``spec`` at ``tau`` (s) (Book §1.2.2).

    Sum of the variances of eqs. 1-4, 1-8, 1-10, 1-12, 1-14, the sinusoid term and, for the
    bias instability, the exact Allan variance of the Markov sum used to simulate it. A
    :class:`FogSpec` gives rad/s; an ``AccelSpec`` (same noise model: white VRW as eq. 1-4, bias
    instability as the same Markov sum, velocity quantum q as eq. 1-12 with Q = q / sqrt(12)) gives m/s^2.

    Parameters
    ----------
    spec : FogSpec or AccelSpec
        The sensor's error terms.
    tau : float or array_like
        Averaging times (s), > 0.

    Returns
    -------
    numpy.ndarray
        The Allan deviation at each ``tau`` (rad/s for a gyro, m/s^2 for an accelerometer).

    Raises
    ------
    TypeError
        If ``spec`` is not a sensor spec.
    ValueError
        If a ``tau`` is not > 0.
    """
    if not isinstance(spec, SensorSpec):
        raise TypeError(f"spec must be a FogSpec or an AccelSpec, got {type(spec).__name__}")
    tau = as_array(tau, "tau")
    if np.any(tau <= 0):
        raise ValueError("tau must be > 0")
    t = spec._allan_terms()
    var = t["white"] ** 2 / tau + t["rrw"] ** 2 * tau / 3.0 + t["ramp"] ** 2 * tau**2 / 2.0 + 3.0 * t["quant"] ** 2 / tau**2
    if t["markov_sigma"] > 0:
        var = var + _noise._markov_avar(tau, t["markov_sigma"] ** 2, t["markov_tc"])
    if t["bias_instability"] > 0:
        tcs, vs, _ = _noise.flicker_design(spec.bi_tau_min_s, spec.bi_tau_max_s)
        for tc, v in zip(tcs, vs):
            var = var + _noise._markov_avar(tau, v * t["bias_instability"] ** 2, float(tc))
    if t["sine_amp"] > 0 and t["sine_freq"] > 0:
        x = math.pi * t["sine_freq"] * tau
        var = var + t["sine_amp"] ** 2 * (np.sin(x) ** 2 / x) ** 2
    return np.sqrt(var)
