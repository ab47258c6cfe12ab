"""Accelerometer error model, IMU triad and its measurement of a motion (Book §1.2.2, §3.1, §7.1).

The IMU holds three gyros and three accelerometers. Each sensor axis sees the projection of
the true body vector on its (slightly misaligned) sensitive axis,

    x_sensor = M x_body,   M = I + [[0, m_xy, m_xz], [m_yx, 0, m_yz], [m_zx, m_zy, 0]],

where the small angles m_ij (rad) combine mounting misalignment and axis non-orthogonality
(:func:`misalignment_matrix`), then adds its own errors (scale factor, bias, noise). Output is
angle/velocity increments (default) or interval-mean rates, optionally summed down to a lower
output rate.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .._random import rng as as_rng
from ..records import IncrementSeries
from ..rotation import dcm_from_quat
from ..units import DEG_PER_H, PPM, UG, UG_PER_SQRT_HZ, G0
from ..validate import as_array, check_choice, check_int, check_nonnegative, check_positive
from . import _noise
from .errors import FogSpec, SensorSpec, check_nyquist, error_increments, quantised_output, real_value, scale_factor_gain
from .motion import MotionTruth

__all__ = ["AccelSpec", "Imu", "ImuData", "field_in_body", "misalignment_matrix", "simulate_accel_error"]


@dataclass(frozen=True)
class AccelSpec(SensorSpec):
    """Error specification of one accelerometer axis in datasheet units.

    Attributes
    ----------
    bias_ug : constant bias (ug).
    vrw_ug_sqrt_hz : velocity random walk / white acceleration noise density (ug/sqrt(Hz));
        velocity-increment variance VRW^2 dt.
    bias_instability_ug : bias instability B (ug), flat Allan deviation 0.664 B over
        [bi_tau_min_s, bi_tau_max_s] (same Markov-sum model as the gyro, Book eq. 1-6).
    scale_factor_ppm : scale-factor error (ppm).
    k2_ug_per_g2 : second-order nonlinearity K2 (ug/g^2): adds K2 a^2.
    temp_coeff_ug_per_degC, temp_ref_degC : bias temperature sensitivity and reference.
    quant_m_s : velocity quantum (m/s per pulse); 0 = none.
    bi_tau_min_s, bi_tau_max_s : band (s) over which the bias-instability Allan curve is flat.
    """

    bias_ug: float = 0.0
    vrw_ug_sqrt_hz: float = 0.0
    bias_instability_ug: float = 0.0
    scale_factor_ppm: float = 0.0
    k2_ug_per_g2: float = 0.0
    temp_coeff_ug_per_degC: float = 0.0
    temp_ref_degC: float = 20.0
    quant_m_s: float = 0.0
    bi_tau_min_s: float = 1.0
    bi_tau_max_s: float = 1000.0

    def __post_init__(self):
        for name in ("vrw_ug_sqrt_hz", "bias_instability_ug", "quant_m_s"):
            check_nonnegative(getattr(self, name), name)
        for name in ("bias_ug", "scale_factor_ppm", "k2_ug_per_g2", "temp_coeff_ug_per_degC", "temp_ref_degC"):
            real_value(getattr(self, name), name)
        self._check_bi_band()

    # SI views -------------------------------------------------------------------------
    @property
    def bias(self) -> float:
        """Constant bias in m/s^2."""
        return self.bias_ug * UG

    @property
    def vrw(self) -> float:
        """Velocity random walk in m/s/sqrt(s) (white specific-force density)."""
        return self.vrw_ug_sqrt_hz * UG_PER_SQRT_HZ

    @property
    def bias_instability(self) -> float:
        """Bias instability B in m/s^2."""
        return self.bias_instability_ug * UG

    def _allan_terms(self) -> dict:
        """SI coefficients of :func:`fogbook.sim.allan_closed_form`: white VRW, bias instability and the
        velocity quantum q as the quantisation coefficient Q = q / sqrt(12) of eq. 1-12 (m/s^2 units)."""
        return {"white": self.vrw, "rrw": 0.0, "ramp": 0.0, "quant": self.quant_m_s / math.sqrt(12.0),
                "markov_sigma": 0.0, "markov_tc": math.inf, "bias_instability": self.bias_instability,
                "sine_amp": 0.0, "sine_freq": 0.0}


def _accel_error_increments(spec: AccelSpec, n: int, dt: float, rng: np.random.Generator) -> np.ndarray:
    out = np.full(n, spec.bias_ug * UG * dt)
    white = spec.vrw_ug_sqrt_hz * UG_PER_SQRT_HZ
    if spec.bias_instability_ug > 0:
        out += _noise.flicker_increments(spec.bias_instability_ug * UG, spec.bi_tau_min_s, spec.bi_tau_max_s,
                                         n, dt, rng, white=white)
    elif white > 0:
        out += _noise.white_increments(white, n, dt, rng)
    return out


def simulate_accel_error(spec: AccelSpec, n: int, fs: float, rng=None, output: str = "rate") -> np.ndarray:
    """Error-only output of one accelerometer with zero input: m/s^2 ("rate") or m/s ("increment").

    Parameters
    ----------
    spec : AccelSpec
        The accelerometer's error spec (bias, VRW, bias instability, velocity quantum are used).
    n : int
        Number of samples, >= 1.
    fs : float
        Sampling rate (Hz), > 0.
    rng : int, numpy.random.Generator or None, optional
        Seed or generator of the random terms; None draws a fresh one.
    output : {"rate", "increment"}, optional
        "rate" (default): interval-mean specific-force errors (m/s^2); "increment": velocity increments (m/s).

    Returns
    -------
    numpy.ndarray
        The error output, shape (n,).

    Raises
    ------
    TypeError
        If ``spec`` is not an AccelSpec, or ``n`` is not an integer.
    ValueError
        If ``n`` < 1, ``fs`` is not > 0, or ``output`` is not one of the choices.
    """
    if not isinstance(spec, AccelSpec):
        raise TypeError(f"spec must be an AccelSpec, got {type(spec).__name__}")
    n = check_int(n, "n", minimum=1)
    fs = check_positive(fs, "fs")
    check_choice(output, "output", ("rate", "increment"))
    gen = as_rng(rng)
    dt = 1.0 / fs
    inc = _accel_error_increments(spec, n, dt, gen)
    if spec.quant_m_s > 0:
        inc = _noise.quantise_increments(inc, spec.quant_m_s, gen)
    return inc if output == "increment" else inc / dt


def misalignment_matrix(xy: float = 0.0, xz: float = 0.0, yx: float = 0.0, yz: float = 0.0,
                        zx: float = 0.0, zy: float = 0.0) -> np.ndarray:
    """Small-angle misalignment / non-orthogonality matrix M = I + off-diagonal angles (rad).

    Row i is sensor axis i expressed in body axes: ``xy`` is the tilt of the x sensor axis
    towards body y, and so on.

    Parameters
    ----------
    xy, xz : float, optional
        Tilt of the x sensor axis towards body y and body z (rad); default 0.
    yx, yz : float, optional
        Tilt of the y sensor axis towards body x and body z (rad); default 0.
    zx, zy : float, optional
        Tilt of the z sensor axis towards body x and body y (rad); default 0.

    Returns
    -------
    numpy.ndarray
        M, shape (3, 3): the identity with the six angles off the diagonal (M[0, 1] = xy, ...).

    Raises
    ------
    TypeError
        If an angle is not a real number.
    ValueError
        If an angle is not finite.
    """
    m = np.eye(3)
    for (i, j), v, name in zip([(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)], (xy, xz, yx, yz, zx, zy),
                               ("xy", "xz", "yx", "yz", "zx", "zy")):
        m[i, j] = real_value(v, name)
    return m


@dataclass(frozen=True)
class ImuData(IncrementSeries):
    """IMU output: increments over each output interval.

    Attributes
    ----------
    t : (n+1,) node times (s).
    dt : output interval (s).
    dtheta : (n, 3) angle increments (rad).
    dv : (n, 3) velocity increments (m/s).
    """

    t: np.ndarray
    dt: float
    dtheta: np.ndarray
    dv: np.ndarray



def _triad(spec, cls, name: str):
    if isinstance(spec, cls):
        return (spec, spec, spec)
    if isinstance(spec, Sequence) and len(spec) == 3 and all(isinstance(s, cls) for s in spec):
        return tuple(spec)
    raise TypeError(f"{name} must be a {cls.__name__} or a sequence of 3 {cls.__name__}")


def _mounting(m, name: str) -> np.ndarray:
    if m is None:
        return np.eye(3)
    arr = as_array(m, name, ndim=2, shape=(3, 3))
    if np.max(np.abs(arr - np.eye(3))) > 0.1:
        raise ValueError(f"{name} must be close to the identity (small angles, < 0.1 rad)")
    return arr


def _check_field(field, n: int) -> np.ndarray:
    """Magnetic field (mT) as (3,) or (n, 3), finite."""
    b = as_array(field, "magnetic_field_mT", ndim=(1, 2))
    if b.shape not in ((3,), (n, 3)):
        raise ValueError(f"magnetic_field_mT must have shape (3,) or ({n}, 3) (mT, body frame), got {b.shape}")
    return b


def field_in_body(truth: MotionTruth, field_n_mT) -> np.ndarray:
    """(n, 3) body-frame field (mT) over each interval of ``truth`` for a field fixed in the navigation frame.

    B^b_k = (C_nb(t_k) + C_nb(t_k+1)) B^n / 2 (trapezoid): exact wherever the attitude is constant
    over the interval (a dwell), second order in the rotation over it otherwise. For the Faraday
    term of :meth:`Imu.measure` (Book §7.1.2: the geomagnetic field, ~0.05 mT, seen by a turning table).

    Parameters
    ----------
    truth : MotionTruth
        The motion whose attitude q_bn at the nodes turns the field into body axes.
    field_n_mT : array_like
        The field in the navigation frame (mT, ENU), shape (3,).

    Returns
    -------
    numpy.ndarray
        Interval-mean body-frame field (mT), shape (n, 3).

    Raises
    ------
    TypeError
        If ``truth`` is not a MotionTruth, or ``field_n_mT`` is not real numeric.
    ValueError
        If ``field_n_mT`` does not have shape (3,) or holds NaN/inf.
    """
    if not isinstance(truth, MotionTruth):
        raise TypeError(f"truth must be a MotionTruth, got {type(truth).__name__}")
    b_n = as_array(field_n_mT, "field_n_mT", ndim=1, shape=(3,))
    b_b = np.einsum("kji,j->ki", dcm_from_quat(truth.q_bn), b_n)
    return 0.5 * (b_b[:-1] + b_b[1:])


def _sensor_axis(row: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Projection x @ row of (n, 3) body vectors on one sensor axis, as three axpy passes: a BLAS
    (n, 3) @ (3, 3) product is no faster and, on a busy machine, its threads can cost far more."""
    return row[0] * x[:, 0] + row[1] * x[:, 1] + row[2] * x[:, 2]


class Imu:
    """Strapdown IMU triad: three FOGs and three accelerometers with mounting errors.

    Parameters
    ----------
    gyro : FogSpec or sequence of 3 FogSpec (x, y, z)
    accel : AccelSpec or sequence of 3 AccelSpec
    gyro_mounting, accel_mounting : (3, 3) array, optional
        Matrices M (see :func:`misalignment_matrix`) mapping body vectors to sensor inputs.
    """

    def __init__(self, gyro=FogSpec(), accel=AccelSpec(), gyro_mounting=None, accel_mounting=None):
        self.gyro = _triad(gyro, FogSpec, "gyro")
        self.accel = _triad(accel, AccelSpec, "accel")
        self.gyro_mounting = _mounting(gyro_mounting, "gyro_mounting")
        self.accel_mounting = _mounting(accel_mounting, "accel_mounting")

    def measure(self, truth: MotionTruth, rng=None, temperature=None, decimate: int = 1,
                magnetic_field_mT=None) -> ImuData:
        """Simulate the IMU output for ``truth`` (one gyro and one accelerometer sample per truth interval).

        Gyro axis i outputs (1 + SF_i + NL_i |w|/w_FS) w_i + errors, with w = M_g dtheta/dt; the
        accelerometers likewise with K2; angles and velocities are quantised as accumulated
        counts. ``temperature`` (degC, scalar or (n,)) drives the thermal bias terms.
        ``decimate`` sums blocks of that many samples (a lower output rate; a trailing
        partial block is dropped). ``magnetic_field_mT`` (mT, body frame, (3,) or (n, 3) interval
        means; :func:`field_in_body` for a field fixed in the navigation frame) drives the Faraday
        term: gyro i adds k_a B_i + k_1 B_(i+1) + k_2 B_(i+2) (indices mod 3,
        ``FogSpec.magnetic_deg_h_per_mT``).

        Parameters
        ----------
        truth : MotionTruth
            The exact motion; its n intervals of length dt give n raw samples.
        rng : int, numpy.random.Generator or None, optional
            Seed or generator of all random terms; None draws a fresh one.
        temperature : float or array_like, optional
            Sensor temperature (degC), a scalar or shape (n,); default None (no thermal bias).
        decimate : int, optional
            Number of raw samples summed per output sample, >= 1 and <= n; default 1.
        magnetic_field_mT : array_like, optional
            Body-frame magnetic field (mT), shape (3,) or (n, 3); default None (no Faraday term).

        Returns
        -------
        ImuData
            Angle increments (rad) and velocity increments (m/s), n // decimate of them, output interval
            decimate * dt (s).

        Raises
        ------
        TypeError
            If ``truth`` is not a MotionTruth, or ``decimate`` is not an integer.
        ValueError
            If ``temperature`` is neither a scalar nor of shape (n,), a gyro's sinusoid is at or above the
            Nyquist frequency 1/(2 dt), ``magnetic_field_mT`` has the wrong shape, or ``decimate`` < 1 or > n.
        """
        if not isinstance(truth, MotionTruth):
            raise TypeError(f"truth must be a MotionTruth, got {type(truth).__name__}")
        gen = as_rng(rng)
        decimate = check_int(decimate, "decimate", minimum=1)
        dt, n = truth.dt, truth.n
        fs = 1.0 / dt
        temp = None
        if temperature is not None:
            temp = as_array(temperature, "temperature")
            if temp.ndim not in (0, 1) or (temp.ndim == 1 and temp.size != n):
                raise ValueError(f"temperature must be a scalar or have shape ({n},), got {temp.shape}")
        for i, g in enumerate(self.gyro):
            check_nyquist(g, fs, f"gyro[{i}].sine_freq_hz")
        field = None if magnetic_field_mT is None else _check_field(magnetic_field_mT, n)
        rates, force = truth.rates, truth.specific_force
        dtheta = np.empty((n, 3))
        dv = np.empty((n, 3))
        for i in range(3):
            g = self.gyro[i]
            wi = _sensor_axis(self.gyro_mounting[i], rates)
            inc = scale_factor_gain(wi, g) * wi * dt + error_increments(g, n, dt, gen)
            if temp is not None:
                inc = inc + g.temp_coeff_deg_h_per_degC * DEG_PER_H * (temp - g.temp_ref_degC) * dt
            if field is not None:
                inc = inc + field[..., [i, (i + 1) % 3, (i + 2) % 3]] @ g.magnetic_rad_s_per_mT * dt
            dtheta[:, i] = quantised_output(inc, g, dt, gen, "increment")
            a = self.accel[i]
            fi = _sensor_axis(self.accel_mounting[i], force)
            vinc = (1.0 + a.scale_factor_ppm * PPM) * fi * dt + a.k2_ug_per_g2 * UG * (fi / G0) ** 2 * dt
            vinc = vinc + _accel_error_increments(a, n, dt, gen)
            if temp is not None:
                vinc = vinc + a.temp_coeff_ug_per_degC * UG * (temp - a.temp_ref_degC) * dt
            if a.quant_m_s > 0:
                vinc = _noise.quantise_increments(vinc, a.quant_m_s, gen)
            dv[:, i] = vinc
        t = truth.t
        if decimate > 1:
            m = n // decimate
            if m < 1:
                raise ValueError(f"decimate = {decimate} exceeds the number of samples {n}")
            dtheta = dtheta[: m * decimate].reshape(m, decimate, 3).sum(axis=1)
            dv = dv[: m * decimate].reshape(m, decimate, 3).sum(axis=1)
            t = t[: m * decimate + 1 : decimate]
            dt = dt * decimate
        return ImuData(t=t, dt=dt, dtheta=dtheta, dv=dv)
