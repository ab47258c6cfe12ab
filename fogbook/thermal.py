"""Thermal compensation of a fibre-optic gyro: least-squares fit of its bias and scale factor in the
temperature T and its rate dT/dt (Book §1.1.3, environment errors 环境误差).

A thermal test records the gyro output y, its temperature sensor T and the known input rate w through a
chamber profile. The compensation model is the polynomial

    y = w (1 + s_0 + s_1 (T - T_ref) + ... + s_q (T - T_ref)^q)
        + b_0 + b_1 (T - T_ref) + ... + b_p (T - T_ref)^p + k_S dT/dt + noise,

linear in its coefficients, so ordinary least squares gives them: with the design matrix A (one column
per coefficient: (T - T_ref)^i, dT/dt, w (T - T_ref)^i) and the readings minus the input, y - w,

    x_hat = (A'A)^-1 A'(y - w),      Cov(x_hat) = sigma^2 (A'A)^-1,   sigma^2 = |r|^2 / (n - m),

for white noise of variance sigma^2 (r the residual, m the number of coefficients). The k_S dT/dt column
is the Shupe term (thermally induced non-reciprocity; D. M. Shupe, Applied Optics 19, 654, 1980): it
matters on the ramps and vanishes in the soaks, so a profile needs both for the fit to separate it from
the T polynomial. A static test (one input rate) cannot tell the scale factor from the bias: the scale
factor needs at least two input rates (a rate table), else the fit refuses the scale-factor columns.

The compensated rate is the model solved for the input, w_hat = (y - b(T, dT/dt)) / (1 + s(T)).

:func:`fit_thermal_model` solves by the singular value decomposition of A on columns scaled to unit rms (the powers of
T - T_ref span many decades); :func:`fit_thermal_model_reference` is the textbook normal-equation solve on
the same scaled columns, kept beside it as the plain check. dT/dt, when not given, is the centred
difference of the temperature record (``numpy.gradient``), which is what a user has from a temperature
sensor.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .units import DEG_PER_H, MINUTE, PPM
from .validate import as_array, check_int, check_positive

__all__ = ["ThermalModel", "thermal_design", "fit_thermal_model", "fit_thermal_model_reference",
           "temperature_rate"]


def temperature_rate(temperature, fs: float) -> np.ndarray:
    """dT/dt (degC/s) of a temperature record: centred differences, one-sided at the ends.

    Parameters
    ----------
    temperature : (n,) array_like
        Temperature (degC).
    fs : float
        Sampling rate (Hz).

    Returns
    -------
    numpy.ndarray
        (n,) dT/dt (degC/s).
    """
    temp = as_array(temperature, "temperature", ndim=1, min_len=2)
    return np.gradient(temp, 1.0 / check_positive(fs, "fs"))


def _names(bias_degree: int, sf_degree: int | None, shupe: bool) -> tuple[str, ...]:
    names = [f"b{i}" for i in range(bias_degree + 1)]
    if shupe:
        names.append("k_shupe")
    if sf_degree is not None:
        names += [f"s{i}" for i in range(sf_degree + 1)]
    return tuple(names)


def thermal_design(temperature, rate=None, input_rate=0.0, *, bias_degree: int = 2, sf_degree: int | None = None,
                   shupe: bool = True, temp_ref: float = 20.0) -> tuple[np.ndarray, tuple[str, ...]]:
    """Design matrix A (n, m) of the compensation model and its column names (module docstring).

    Columns: ``b0 .. b<p>`` = (T - T_ref)^i; ``k_shupe`` = dT/dt (degC/s), when ``shupe``; ``s0 .. s<q>`` =
    w (T - T_ref)^i, when ``sf_degree`` is given.

    Parameters
    ----------
    temperature : (n,) array_like
        Gyro temperature (degC).
    rate : (n,) array_like, optional
        dT/dt (degC/s); needed with ``shupe``.
    input_rate : float or (n,) array_like
        True input rate w (rad/s).
    bias_degree : int
        Degree p of the bias polynomial.
    sf_degree : int, optional
        Degree q of the scale-factor polynomial; None for none.
    shupe : bool
        Include the dT/dt column.
    temp_ref : float
        T_ref (degC).

    Returns
    -------
    A : (n, m) numpy.ndarray
        The design matrix.
    names : tuple of str
        Its column names.

    Raises
    ------
    TypeError
        If ``shupe`` is not a bool.
    ValueError
        If the Shupe column is asked for without ``rate``.
    """
    temp = as_array(temperature, "temperature", ndim=1, min_len=2)
    bias_degree = check_int(bias_degree, "bias_degree", minimum=0)
    if sf_degree is not None:
        sf_degree = check_int(sf_degree, "sf_degree", minimum=0)
    if not isinstance(shupe, (bool, np.bool_)):
        raise TypeError(f"shupe must be True or False, got {shupe!r}")
    d = temp - float(as_array(temp_ref, "temp_ref", ndim=0))
    cols = [d**i for i in range(bias_degree + 1)]
    if shupe:
        if rate is None:
            raise ValueError("the Shupe column needs the temperature rate (rate=, degC/s; fogbook.thermal."
                             "temperature_rate gives it from the record)")
        cols.append(as_array(rate, "rate", ndim=1, shape=(temp.size,)))
    if sf_degree is not None:
        w = np.broadcast_to(as_array(input_rate, "input_rate", ndim=(0, 1)), temp.shape)
        cols += [w * d**i for i in range(sf_degree + 1)]
    return np.column_stack(cols), _names(bias_degree, sf_degree, bool(shupe))


@dataclass(frozen=True)
class ThermalModel:
    """A fitted thermal compensation model (SI: rad/s, degC, degC/s).

    Attributes
    ----------
    names : tuple of str
        Coefficient names (``b0``.., ``k_shupe``, ``s0``..).
    coefficients : (m,) numpy.ndarray
        In SI: b_i rad/s per degC^i, k_shupe rad/s per degC/s, s_i per degC^i.
    covariance : (m, m) numpy.ndarray
        sigma^2 (A'A)^-1.
    residual_rms : float
        sigma, the rms residual with n - m degrees of freedom (rad/s).
    temp_ref : float
        T_ref (degC).
    bias_degree, sf_degree, shupe : int, int or None, bool
        The model's form (bias polynomial degree, scale-factor polynomial degree or None, Shupe column).
    n : int
        Samples fitted.
    """

    names: tuple[str, ...]
    coefficients: np.ndarray
    covariance: np.ndarray
    residual_rms: float
    temp_ref: float
    bias_degree: int
    sf_degree: int | None
    shupe: bool
    n: int

    def __getitem__(self, name: str) -> float:
        return float(self.coefficients[self.names.index(name)])

    @property
    def standard_errors(self) -> np.ndarray:
        """sqrt(diag(covariance)): the least-squares standard error of each coefficient (white noise)."""
        return np.sqrt(np.diag(self.covariance))

    def bias(self, temperature, rate=None) -> np.ndarray:
        """b(T, dT/dt) (rad/s) of the fitted model.

        Parameters
        ----------
        temperature : array_like
            Gyro temperature (degC).
        rate : array_like, optional
            dT/dt (degC/s); needed when the model has the Shupe term.

        Returns
        -------
        numpy.ndarray
            The bias, shaped like ``temperature`` (rad/s).
        """
        a, _ = thermal_design(temperature, rate, 0.0, bias_degree=self.bias_degree, sf_degree=None,
                              shupe=self.shupe, temp_ref=self.temp_ref)
        return a @ self.coefficients[: a.shape[1]]

    def scale_factor(self, temperature) -> np.ndarray:
        """s(T) (relative) of the fitted model; 0 when the model has no scale-factor terms.

        Parameters
        ----------
        temperature : array_like
            Gyro temperature (degC).

        Returns
        -------
        numpy.ndarray
            The relative scale-factor error, shaped like ``temperature``.
        """
        temp = as_array(temperature, "temperature", ndim=1)
        if self.sf_degree is None:
            return np.zeros(temp.shape)
        d = temp - self.temp_ref
        s = self.coefficients[len(self.names) - self.sf_degree - 1:]
        return sum(c * d**i for i, c in enumerate(s))

    def compensate(self, output, temperature, rate=None) -> np.ndarray:
        """The input rate the model infers, (y - b(T, dT/dt)) / (1 + s(T)) (rad/s).

        Parameters
        ----------
        output : (n,) or (runs, n) array_like
            Gyro output y (rad/s).
        temperature : (n,) array_like
            Gyro temperature (degC).
        rate : (n,) array_like, optional
            dT/dt (degC/s); needed when the model has the Shupe term.

        Returns
        -------
        numpy.ndarray
            The compensated rate, shaped like ``output`` (rad/s).
        """
        y = as_array(output, "output", ndim=(1, 2))
        return (y - self.bias(temperature, rate)) / (1.0 + self.scale_factor(temperature))

    def datasheet(self) -> dict[str, float]:
        """Coefficients in datasheet units: b_i deg/h per degC^i, k_shupe deg/h per (degC/min), s_i ppm per degC^i.

        Returns
        -------
        dict of str to float
            Name → value.
        """
        out = {}
        for name, value in zip(self.names, self.coefficients):
            if name.startswith("b"):
                out[name] = value / DEG_PER_H
            elif name == "k_shupe":
                out[name] = value / (DEG_PER_H * MINUTE)
            else:
                out[name] = value / PPM
        return out

    def summary(self) -> str:
        """One line: samples fitted, T_ref, each coefficient in datasheet units and the residual rms.

        Returns
        -------
        str
            The line.
        """
        units = {"k_shupe": "deg/h per degC/min"}
        parts = []
        for name, value in self.datasheet().items():
            unit = units.get(name) or (f"deg/h per degC^{name[1:]}" if name.startswith("b") else f"ppm per degC^{name[1:]}")
            parts.append(f"{name} = {value:.4g} {unit}")
        return (f"thermal model ({self.n} samples, T_ref {self.temp_ref:g} degC): " + "; ".join(parts)
                + f"; residual {self.residual_rms / DEG_PER_H:.3g} deg/h")


def _prepare(output, temperature, rate, input_rate, fs, bias_degree, sf_degree, shupe, temp_ref):
    y = as_array(output, "output", ndim=(1, 2))
    if y.shape[-1] < 2:
        raise ValueError(f"output needs at least 2 samples, got {y.shape[-1]}")
    temp = as_array(temperature, "temperature", ndim=1, shape=(y.shape[-1],))
    if shupe and rate is None:
        if fs is None:
            raise ValueError("give the temperature rate (rate=, degC/s) or the sampling rate fs= to difference it")
        rate = temperature_rate(temp, fs)
    w = np.broadcast_to(as_array(input_rate, "input_rate", ndim=(0, 1)), temp.shape).astype(float)
    if sf_degree is not None and np.ptp(w) == 0.0:
        raise ValueError("a test with one input rate cannot separate the scale factor from the bias: give a test "
                         "with at least two input rates (a rate table), or sf_degree=None")
    a, names = thermal_design(temp, rate, w, bias_degree=bias_degree, sf_degree=sf_degree, shupe=shupe,
                              temp_ref=temp_ref)
    if a.shape[0] <= a.shape[1]:
        raise ValueError(f"{a.shape[0]} samples cannot fit {a.shape[1]} coefficients")
    scale = np.sqrt(np.mean(a * a, axis=0))
    if np.any(scale == 0.0):
        raise ValueError(f"column(s) {[n for n, s in zip(names, scale) if s == 0]} are zero: the test does not "
                         "excite them (a constant temperature has no rate; no input rate has no scale factor)")
    return a / scale, scale, y - w, names


def _model(x_scaled, gram_inv_scaled, resid, scale, names, n, bias_degree, sf_degree, shupe, temp_ref):
    """One ThermalModel, or a tuple of them for a (runs, n) output (x_scaled and resid then have a leading runs axis)."""
    if x_scaled.ndim == 2:
        return tuple(_model(x, gram_inv_scaled, r, scale, names, n, bias_degree, sf_degree, shupe, temp_ref)
                     for x, r in zip(x_scaled, resid))
    m = len(names)
    sigma2 = float(resid @ resid) / (n - m)
    cov = sigma2 * gram_inv_scaled / np.outer(scale, scale)
    return ThermalModel(names, x_scaled / scale, cov, float(np.sqrt(sigma2)), float(temp_ref), int(bias_degree),
                        None if sf_degree is None else int(sf_degree), bool(shupe), int(n))


def fit_thermal_model(output, temperature, rate=None, input_rate=0.0, *, fs: float | None = None,
                      bias_degree: int = 2, sf_degree: int | None = None, shupe: bool = True,
                      temp_ref: float = 20.0) -> ThermalModel:
    """Least-squares thermal compensation model from a thermal test record (Book §1.1.3; module docstring).

    Parameters
    ----------
    output : (n,) gyro output (rad/s); or (runs, n) records of one test (same temperature and input, e.g. the
        seeds of :func:`fogbook.sim.simulate_thermal_test`), fitted with one factorisation: a tuple of models.
    temperature : (n,) gyro temperature (degC).
    rate : (n,) dT/dt (degC/s); default: :func:`temperature_rate` of ``temperature`` at ``fs``.
    input_rate : scalar or (n,) true input rate (rad/s), subtracted from the output (a static test: the
        Earth-rate component along the axis).
    fs : sampling rate (Hz), needed only to difference the temperature.
    bias_degree : degree p of the bias polynomial in T - T_ref (b_0 .. b_p).
    sf_degree : degree q of the scale-factor polynomial (s_0 .. s_q), or None for none (a static test).
    shupe : include the k_S dT/dt column.
    temp_ref : T_ref (degC).

    Returns
    -------
    ThermalModel or tuple of ThermalModel
        The fitted model; one per record for (runs, n) ``output``.

    Raises
    ------
    ValueError
        If the columns are (nearly) dependent: the test cannot separate them (e.g. a constant temperature).
    """
    a, scale, target, names = _prepare(output, temperature, rate, input_rate, fs, bias_degree, sf_degree, shupe,
                                       temp_ref)
    u, sv, vt = np.linalg.svd(a, full_matrices=False)          # a = U S V': x = V S^-1 U' y, (A'A)^-1 = V S^-2 V'
    if sv[-1] <= sv[0] * 1e-12:
        raise ValueError(f"the columns {names} are (nearly) dependent: the test cannot separate them")
    x = ((target @ u) / sv) @ vt
    gram_inv = (vt.T / sv**2) @ vt
    return _model(x, gram_inv, target - x @ a.T, scale, names, a.shape[0], bias_degree, sf_degree, shupe, temp_ref)


def fit_thermal_model_reference(output, temperature, rate=None, input_rate=0.0, *, fs: float | None = None,
                                bias_degree: int = 2, sf_degree: int | None = None, shupe: bool = True,
                                temp_ref: float = 20.0) -> ThermalModel:
    """The same fit by the textbook normal equations, x = (A'A)^-1 A'(y - w), on the unit-rms columns.

    The plain reference for :func:`fit_thermal_model`.

    Parameters
    ----------
    output : (n,) array_like
        Gyro output (rad/s), one record.
    temperature : (n,) array_like
        Gyro temperature (degC).
    rate : (n,) array_like, optional
        dT/dt (degC/s); default :func:`temperature_rate` at ``fs``.
    input_rate : float or (n,) array_like
        True input rate (rad/s), subtracted from the output.
    fs : float, optional
        Sampling rate (Hz), needed only to difference the temperature.
    bias_degree : int
        Degree of the bias polynomial.
    sf_degree : int, optional
        Degree of the scale-factor polynomial; None for none.
    shupe : bool
        Include the dT/dt column.
    temp_ref : float
        T_ref (degC).

    Returns
    -------
    ThermalModel
        The fitted model.
    """
    a, scale, target, names = _prepare(output, temperature, rate, input_rate, fs, bias_degree, sf_degree, shupe,
                                       temp_ref)
    gram_inv = np.linalg.inv(a.T @ a)
    x = (target @ a) @ gram_inv             # (A'A)^-1 A'y, row-wise for (runs, n) outputs (A'A is symmetric)
    return _model(x, gram_inv, target - x @ a.T, scale, names, a.shape[0], bias_degree, sf_degree, shupe, temp_ref)
