"""Simulated north-finding runs and Monte Carlo checks of the error budget (Book §7.2-7.4).

:func:`simulate` drives :func:`fogbook.sim.turntable` (indexing motion with S-profile slews, then a
settling time and ``dwell`` seconds of data at each position) through :class:`fogbook.sim.Imu`
(FogSpec / AccelSpec errors), averages each dwell and solves the heading with
:func:`fogbook.northfinder.heading_from_positions`. :func:`monte_carlo` repeats the measurement of one
truth with fresh noise (vectorised over runs), and :func:`errors_from_specs` turns the sensor specs
into the :class:`fogbook.northfinder.NorthFinderErrors` of the closed-form budget.

Besides the sensor specs, a run can carry the installation errors of §7.1.2 through the simulator: a
table axis tilted in the navigation frame (``base_pitch``, ``base_roll``: the tilt stays fixed while the
table turns, so each position is levelled differently), a slowly turning base (``base_rate_en``,
horizontal, rad/s) and a magnetic field fixed in the navigation frame (``magnetic_field_mT``, ENU,
acting through ``FogSpec.magnetic_deg_h_per_mT``, the Faraday effect: axial and cross-axis (radial)
sensitivities, see :func:`magnetic_rate_en`).

Accelerometer layout (``accel_on_table``). By default the two levelling accelerometers turn with the
table, like the gyros (one IMU block on the table top): a constant accelerometer bias is then a constant
tilt error at every position, a constant error -Omega_U b/g on each levelled gyro reading, and it
cancels with the gyro bias. With ``accel_on_table=False`` they sit on the base (the common alternative:
a levelling pair under the indexing table): they measure the tilt of the table axis once, in base axes,
and the levelling rotates it into each table position. Their bias is then a tilt error fixed in the
navigation frame, a horizontal rate v = -(Omega_U / g) b_n fixed in n like the magnetic one, and it is
not cancelled: delta psi = -tan L b_E / g, with b_E the east component of the bias vector (magnitude
tan L |b| / g, about 70 arcsec for 500 ug at 34 deg). Base-fixed accelerometers see the tilt of the
table axis only, not a tilt of the table top on its axis (``pitch``, ``roll``).

Table errors. ``index_error`` (rad, scalar or one per position) makes the table stop at the nominal
positions plus that error while the estimator is given the nominal ones (the 转位 / indexing error);
``tilt_correction=True`` lets the estimator measure the table-axis tilt with the accelerometers and remove
its second-order index error (:func:`fogbook.northfinder.fit_positions`). The true heading is the Euler
yaw of the body at table angle 0 (the base frame with the table-top tilt), at the start of the first
dwell's data: the requested heading on a level, fixed base.

Seeds. :func:`monte_carlo` takes ``seeds=`` (one seed per run, e.g.
:func:`fogbook.book.claims.seed_set`): run k then draws its noise from ``seeds[k]`` alone, so that each
run's error can enter an ensemble under its own seed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .. import northfinder as nf
from .._random import rng as as_rng, run_generators
from ..denoise import ArNoiseModel
from ..earth import check_angles_rad
from ..sim import AccelSpec, FogSpec, Imu, ImuData, MotionTruth, allan_closed_form, field_in_body, static, turntable
from ..rotation import dcm_from_euler, dcm_from_rotvec, euler_from_dcm
from ..units import PPM, UG, UG_PER_SQRT_HZ, from_si
from ..validate import as_array, check_int, check_nonnegative, check_positive

__all__ = ["NorthFinderRun", "MonteCarloResult", "simulate", "monte_carlo", "errors_from_specs",
           "magnetic_rate_en", "calibrate_models", "gyro_specs"]


@dataclass(frozen=True)
class NorthFinderRun:
    """One simulated north-finding run.

    Attributes
    ----------
    heading_true : float
        The body yaw at position 0 (rad): the requested heading unless the base is tilted or turning.
    heading : float
        The estimated heading (rad).
    error : float
        heading - heading_true, wrapped to (-pi, pi] (rad).
    positions : (P,) table angles (rad).
    rates : (P, K) dwell-mean gyro readings (rad/s).
    accel : (P, 2) dwell-mean [f_x, f_y] (m/s^2).
    windows : (P, 2) sample indices of the data used.
    record : fogbook.sim.ImuData
        The raw record.
    truth : fogbook.sim.MotionTruth
        The exact motion.
    total_time : float
        Length of the run (s).
    """

    heading_true: float
    heading: float
    error: float
    positions: np.ndarray
    rates: np.ndarray
    accel: np.ndarray
    windows: np.ndarray
    record: ImuData
    truth: MotionTruth
    total_time: float

    def summary(self) -> str:
        """One line: positions, gyros, time, the heading, the true heading and the error.

        Returns
        -------
        str
            The line.
        """
        return (f"{self.positions.size}-position run, {self.rates.shape[1]} gyro(s), {self.total_time:.0f} s: heading "
                f"{math.degrees(self.heading):.4f} deg (true {math.degrees(self.heading_true):.4f}), error "
                f"{from_si(self.error, 'arcsec'):.1f} arcsec")


@dataclass(frozen=True)
class MonteCarloResult:
    """Monte Carlo heading errors (rad) of ``n_runs`` runs and the closed-form budget of the same scheme.

    Attributes
    ----------
    errors : (n_runs,) errors of the plain dwell means (rad).
    errors_kf : (n_runs,) errors with the 12-state filter's means (rad), or None unless asked.
    budget : fogbook.northfinder.NorthFinderBudget
        The closed-form budget.
    seeds : tuple of int or None
        The seed of each run when they were given (``seeds=``), else None.
    """

    errors: np.ndarray
    errors_kf: np.ndarray | None
    budget: nf.NorthFinderBudget
    seeds: tuple[int, ...] | None = None

    @property
    def mean(self) -> float:
        """Mean of :attr:`errors` (rad)."""
        return float(np.mean(self.errors))

    @property
    def std(self) -> float:
        """Sample standard deviation of :attr:`errors` (rad)."""
        return float(np.std(self.errors, ddof=1))

    def summary(self) -> str:
        """Runs, mean and spread of the errors against the budget's total (and the filter's spread, when run).

        Returns
        -------
        str
            The line.
        """
        s = (f"{self.errors.size} runs: mean {from_si(self.mean, 'arcsec'):.2f}, std {from_si(self.std, 'arcsec'):.2f} "
             f"arcsec; budget total {from_si(float(np.atleast_1d(self.budget.total)[0]), 'arcsec'):.2f} arcsec")
        if self.errors_kf is not None:
            s += f"; with the 12-state filter std {from_si(float(np.std(self.errors_kf, ddof=1)), 'arcsec'):.2f} arcsec"
        return s


def gyro_specs(gyro, n_gyros: int) -> tuple[FogSpec, FogSpec, FogSpec]:
    """IMU triad for the north finder: two gyros on body x, y; one gyro on the forward (y) axis; ideal others.

    Parameters
    ----------
    gyro : fogbook.sim.FogSpec or sequence of FogSpec
        One spec for every gyro, or ``n_gyros`` of them.
    n_gyros : int
        1 or 2.

    Returns
    -------
    tuple of fogbook.sim.FogSpec
        The x, y, z specs.

    Raises
    ------
    TypeError
        If ``gyro`` is neither a FogSpec nor ``n_gyros`` of them.
    """
    n_gyros = check_int(n_gyros, "n_gyros", minimum=1)
    nf.axis_angles(n_gyros)
    specs = [gyro] * n_gyros if isinstance(gyro, FogSpec) else list(gyro)
    if len(specs) != n_gyros or not all(isinstance(s, FogSpec) for s in specs):
        raise TypeError(f"gyro must be a FogSpec or a sequence of {n_gyros} FogSpec")
    return (specs[0], specs[1], FogSpec()) if n_gyros == 2 else (FogSpec(), specs[0], FogSpec())


def _accel_triad(accel) -> tuple[AccelSpec, AccelSpec, AccelSpec]:
    specs = [accel] * 2 if isinstance(accel, AccelSpec) else list(accel)
    if len(specs) != 2 or not all(isinstance(s, AccelSpec) for s in specs):
        raise TypeError("accel must be an AccelSpec or a sequence of 2 AccelSpec (x, y)")
    return specs[0], specs[1], AccelSpec()


def _positions(scheme, n_positions, start) -> np.ndarray:
    if isinstance(scheme, str):
        return nf.scheme_positions(scheme, n_positions, start)
    return nf.check_positions(scheme)


def _truth(positions, heading, dwell, slew, settle, fs, latitude, pitch, roll, base_pitch=0.0, base_roll=0.0,
           base_rate_en=(0.0, 0.0), index_error=None):
    """Turntable truth, the samples used at each position and the true heading.

    The table stops at ``positions + index_error``. On a level, fixed base the true heading is ``heading``
    (the body yaw at table angle 0). On a tilted or turning base the table angle is not the body yaw
    (C_nt C_z(yaw) has Euler yaw yaw + O(tilt^2)), so the true heading is the Euler yaw of the body at
    table angle 0, C_nt(t_0) C_z(heading) C_x(pitch) C_y(roll), at the start t_0 of the first dwell's data.
    """
    heading = float(check_angles_rad(heading, "heading", limit=4 * math.pi))
    dwell = check_positive(dwell, "dwell")
    settle = check_nonnegative(settle, "settle")
    yaw = heading + positions + _index_error(index_error, positions.size)
    yaw = yaw - 2.0 * math.pi * math.floor(np.max(yaw) / (2.0 * math.pi)) if np.max(yaw) > 2 * math.pi else yaw
    w = as_array(base_rate_en, "base_rate_en", ndim=1, shape=(2,))
    truth, windows = turntable(yaw, dwell + settle, slew, fs, latitude, pitch=pitch, roll=roll, base_pitch=base_pitch,
                               base_roll=base_roll, base_rate=(w[0], w[1], 0.0))
    first = windows[:, 0] + int(round(settle * fs))
    used = np.stack([first, first + int(round(dwell * fs))], axis=1)
    if np.any(used[:, 1] > windows[:, 1] + 1):
        raise ValueError("dwell * fs must be a whole number of samples")
    used[:, 1] = np.minimum(used[:, 1], windows[:, 1])
    if base_pitch != 0.0 or base_roll != 0.0 or np.any(w):
        t0 = float(truth.t[used[0, 0]])
        c_nt = dcm_from_rotvec(t0 * np.array([w[0], w[1], 0.0])) @ dcm_from_euler([base_pitch, base_roll, 0.0])
        heading = float(euler_from_dcm(c_nt @ dcm_from_euler([pitch, roll, heading]))[2])
    return heading, truth, used


def _index_error(index_error, n: int) -> np.ndarray:
    """Index errors (rad) of the n positions: 0, a scalar for every position, or one per position."""
    if index_error is None:
        return np.zeros(n)
    e = as_array(index_error, "index_error", ndim=(0, 1))
    if e.ndim == 1 and e.size != n:
        raise ValueError(f"index_error must be a scalar or have one entry per position ({n}), got {e.size}")
    if np.any(np.abs(e) >= 0.1):
        raise ValueError(f"index_error must be small table-angle errors in rad (|.| < 0.1 rad), got max "
                         f"{np.max(np.abs(e)):.4g}: degrees? convert with fogbook.units.to_si(x, 'deg')")
    return np.broadcast_to(e, (n,)).astype(float)


def _window_means(x: np.ndarray, windows: np.ndarray, dt: float) -> np.ndarray:
    """(..., n, c) increments -> (..., P, c) dwell-mean rates."""
    c = np.concatenate([np.zeros(x.shape[:-2] + (1, x.shape[-1])), np.cumsum(x, axis=-2)], axis=-2)
    return (c[..., windows[:, 1], :] - c[..., windows[:, 0], :]) / ((windows[:, 1] - windows[:, 0])[:, None] * dt)


def _columns(n_gyros: int) -> list[int]:
    return [1] if n_gyros == 1 else [0, 1]


def simulate(scheme, heading: float, gyro, accel, dwell: float, latitude: float, rng=None, *, n_gyros: int = 2,
             n_positions: int | None = None, start: float = 0.0, slew: float = 5.0, settle: float = 2.0,
             fs: float = 10.0, pitch: float = 0.0, roll: float = 0.0, gyro_mounting=None, accel_mounting=None,
             level: bool = True, hint: float | None = None, base_pitch: float = 0.0, base_roll: float = 0.0,
             base_rate_en=(0.0, 0.0), magnetic_field_mT=None, accel_on_table: bool = True, index_error=None,
             tilt_correction: bool = False) -> NorthFinderRun:
    """A complete simulated north-finding run through :mod:`fogbook.sim` (Book §7.1, §7.3).

    Parameters
    ----------
    scheme : "two", "four", "multi" or an array of table positions (rad)
    heading : true carrier heading (rad, yaw counter-clockwise from north)
    gyro : FogSpec (every gyro) or a sequence of ``n_gyros`` FogSpec
    accel : AccelSpec (both) or a sequence of 2 AccelSpec (x, y)
    dwell : s of data per position (after ``settle`` s of settling)
    latitude : rad
    rng : seed or Generator
    n_gyros : 1 (classic single forward gyro) or 2 (the book's two orthogonal horizontal FOGs)
    n_positions, start : positions of the "multi" scheme and the first table angle (rad)
    slew : s per table move (S-profile); fs : IMU rate (Hz); pitch, roll : table-top tilt (rad)
    gyro_mounting, accel_mounting : (3, 3) misalignment matrices (:func:`fogbook.sim.misalignment_matrix`)
    level : level the readings with the accelerometers before solving
    hint : coarse heading for the single-gyro two-position scheme (default: the true heading + 20 deg)
    base_pitch, base_roll : tilt of the table axis in the navigation frame (rad; fixed while the table turns)
    base_rate_en : (2,) horizontal angular rate [east, north] of the base (rad/s), turning the table axis
    magnetic_field_mT : (3,) field [E, N, U] (mT) fixed in the navigation frame (e.g. the geomagnetic
        field), seen through each gyro's ``magnetic_deg_h_per_mT``
    accel_on_table : True (default): the accelerometers turn with the table (the IMU block on the table
        top); False: they sit on the base, aligned with the table axes at table angle 0, and measure the
        table-axis tilt in base axes, which the levelling rotates into each position (their bias is then not
        cancelled, see the module docstring). ``run.accel`` holds the specific force used for levelling,
        in table axes; ``run.record`` then carries ideal accelerometers (the base pair is measured apart).
    index_error : rad, scalar or (P,): the table stops at the nominal positions plus this error; the
        estimator (and the rotation of base-fixed accelerometer readings) uses the nominal positions
    tilt_correction : estimate the table-axis tilt from the accelerometer means and remove its second-order
        index error (:func:`fogbook.northfinder.fit_positions`; needs ``level=True``)

    settle : float
        Seconds of settling after each move before the dwell's data.
    fs : float
        IMU rate (Hz).
    pitch, roll : float
        Table-top tilt (rad).

    Returns
    -------
    NorthFinderRun
        The run with its estimate and error.

    Raises
    ------
    ValueError
        If ``tilt_correction`` is asked without ``level``.
    """
    lat = nf.check_latitude(latitude)
    positions = _positions(scheme, n_positions, start)
    psi, truth, used = _truth(positions, heading, dwell, slew, settle, fs, lat, pitch, roll, base_pitch, base_roll,
                              base_rate_en, index_error)
    gen = as_rng(rng)
    on_table = _check_layout(accel_on_table)
    imu = Imu(gyro_specs(gyro, n_gyros), _accel_triad(accel) if on_table else AccelSpec(), gyro_mounting,
              accel_mounting if on_table else None)
    base = None if on_table else _base_accelerometers(positions, heading, dwell, slew, settle, fs, lat, base_pitch,
                                                      base_roll, base_rate_en, accel, accel_mounting)
    rec = imu.measure(truth, gen, magnetic_field_mT=_body_field(truth, magnetic_field_mT))
    rates = _window_means(rec.dtheta, used, rec.dt)[:, _columns(n_gyros)]
    f = _window_means(rec.dv, used, rec.dt)[:, :2] if base is None else _base_accel_means(base, used, positions, gen)
    hint = psi + math.radians(20.0) if hint is None else hint
    if tilt_correction and not level:
        raise ValueError("tilt_correction needs level=True: the accelerometers measure the tilt")
    est = nf.heading_from_positions(rates[:, 0] if n_gyros == 1 else rates, positions, lat,
                                    accel=f if level else None, hint=hint, tilt_correction=tilt_correction)
    return NorthFinderRun(psi, est, float(nf.wrap_angle(est - psi)), positions, rates, f, used, rec, truth,
                          float(truth.t[-1]))


def errors_from_specs(gyro, accel, n_gyros: int = 2, gyro_mounting=None, *, magnetic_field_mT=None,
                      base_rate_en=(0.0, 0.0), accel_on_table: bool = True, index_error=0.0, index_noise: float = 0.0,
                      table_tilt=(0.0, 0.0), levelled: bool = True,
                      tilt_corrected: bool = False) -> nf.NorthFinderErrors:
    """The budget's error sources (SI) from the sensor specs and installation used by :func:`simulate`.

    The gyros' stationary correlated terms (bias instability, Markov, quantisation) enter through their
    closed-form Allan curve (:func:`fogbook.sim.allan_closed_form`); ARW, RRW and ramp are taken from the
    first gyro (the budget assumes equal random specs); scale factor and horizontal misalignment per gyro
    (x gyro: M[0, 1]; forward gyro: -M[1, 0]). The accelerometer bias instability and velocity quantum
    enter through the closed-form Allan curve of an ``AccelSpec`` holding just those terms (the white part
    is ``accel_vrw``). ``base_rate_en`` and ``accel_on_table`` (the accelerometer layout of
    :func:`simulate`) pass through; the magnetic term is :func:`magnetic_rate_en`. The table errors
    (``index_error``, ``index_noise``, ``table_tilt`` = (base_pitch, base_roll)) and the estimator's
    ``levelled`` / ``tilt_corrected`` pass through to :class:`fogbook.northfinder.NorthFinderErrors`.

    Parameters
    ----------
    gyro : fogbook.sim.FogSpec or sequence of FogSpec
        Every gyro's spec, or one per gyro.
    accel : fogbook.sim.AccelSpec or sequence of AccelSpec
        Both accelerometers' spec, or one each (x, y).
    n_gyros : int
        1 (the forward gyro) or 2.
    gyro_mounting : (3, 3) array_like, optional
        Gyro misalignment matrix M (:func:`fogbook.sim.misalignment_matrix`).
    magnetic_field_mT : (3,) array_like, optional
        Field [E, N, U] (mT) fixed in the navigation frame.
    base_rate_en : (2,) array_like
        Horizontal angular rate of the base [east, north] (rad/s).
    accel_on_table : bool
        The accelerometers turn with the table (else they sit on the base).
    index_error : float or (P,) array_like
        Deterministic table index error (rad).
    index_noise : float
        1 sigma of independent random index errors (rad).
    table_tilt : (2,) array_like
        (base_pitch, base_roll) of the table axis (rad).
    levelled, tilt_corrected : bool
        Whether the estimator levels with the accelerometers and removes the table tilt.

    Returns
    -------
    fogbook.northfinder.NorthFinderErrors
        The error sources in SI.
    """
    triad = gyro_specs(gyro, n_gyros)
    g = [triad[c] for c in _columns(n_gyros)]
    acc = _accel_triad(accel)
    g0 = g[0]
    corr = FogSpec(bias_instability_deg_h=g0.bias_instability_deg_h, markov_sigma_deg_h=g0.markov_sigma_deg_h,
                   markov_tc_s=g0.markov_tc_s, quant_arcsec=g0.quant_arcsec, bi_tau_min_s=g0.bi_tau_min_s,
                   bi_tau_max_s=g0.bi_tau_max_s)
    has_corr = corr.bias_instability_deg_h > 0 or corr.markov_sigma_deg_h > 0 or corr.quant_arcsec > 0
    m = np.eye(3) if gyro_mounting is None else np.asarray(gyro_mounting, float)
    mis = [m[0, 1], -m[1, 0]] if n_gyros == 2 else [-m[1, 0]]
    a0 = acc[0]
    accel_corr = AccelSpec(bias_instability_ug=a0.bias_instability_ug, quant_m_s=a0.quant_m_s,
                           bi_tau_min_s=a0.bi_tau_min_s, bi_tau_max_s=a0.bi_tau_max_s)
    has_accel_corr = a0.bias_instability_ug > 0 or a0.quant_m_s > 0
    v = np.zeros(2) if magnetic_field_mT is None else magnetic_rate_en(gyro, n_gyros, magnetic_field_mT)
    return nf.NorthFinderErrors(
        gyro_bias=[s.bias for s in g], arw=g0.arw, rrw=g0.rrw, ramp=g0.ramp,
        bias_instability_adev=(lambda tau: allan_closed_form(corr, tau)) if has_corr else None,
        scale_factor=[s.scale_factor_ppm * PPM for s in g], misalignment=mis,
        magnetic_rate=float(np.hypot(*v)), declination=float(math.atan2(v[0], v[1])),
        base_rate_en=tuple(float(x) for x in as_array(base_rate_en, "base_rate_en", ndim=1, shape=(2,))),
        accel_bias=[acc[0].bias_ug * UG, acc[1].bias_ug * UG], accel_vrw=a0.vrw_ug_sqrt_hz * UG_PER_SQRT_HZ,
        accel_bias_instability_adev=(lambda tau: allan_closed_form(accel_corr, tau)) if has_accel_corr else None,
        accel_on_table=_check_layout(accel_on_table), index_error=index_error, index_noise=index_noise,
        table_tilt=tuple(float(x) for x in as_array(table_tilt, "table_tilt", ndim=1, shape=(2,))), levelled=levelled,
        tilt_corrected=tilt_corrected)


def magnetic_rate_en(gyro, n_gyros: int, magnetic_field_mT) -> np.ndarray:
    """Horizontal disturbing rate v = (v_E, v_N) (rad/s) a field fixed in n gives each horizontal gyro (Book §7.1.2).

    A level gyro whose axis points along (cos a, sin a) in (E, N) reads k_a (B_E cos a + B_N sin a) from
    the axial sensitivity; the x gyro's next axis (body y) adds k_1 (B_N cos a - B_E sin a) and the y
    gyro's axis after (body x) adds -k_2 (B_N cos a - B_E sin a); the vertical field is constant over the
    positions (cancelled). So v = k_a (B_E, B_N) + k_1 (B_N, -B_E) for the x gyro and
    k_a (B_E, B_N) - k_2 (B_N, -B_E) for the y gyro: the budget's k_B H_h (sin D, cos D). The budget holds
    one v for all gyros, so two gyros must give the same v (ValueError otherwise).

    The axial term k_a acts along the field (a heading error (k_a H_h / Omega_N) sin D, small for a small
    declination D); the in-plane terms k_1, k_2 are the coil's radial sensitivity, which acts 90 deg from
    the field (a heading error (k_r H_h / Omega_N) cos D). In polarisation-maintaining fibre coils the
    radial sensitivity is usually the larger, so a model with the axial term alone understates the
    magnetic north-finding error. Identical coils mounted 90 deg apart on the table give x-gyro k_1 =
    -y-gyro k_2, the representable case.

    Parameters
    ----------
    gyro : fogbook.sim.FogSpec or sequence of FogSpec
        The gyros' specs (their magnetic sensitivities).
    n_gyros : int
        1 (the forward gyro) or 2.
    magnetic_field_mT : (3,) array_like
        Field [E, N, U] (mT) fixed in the navigation frame.

    Returns
    -------
    numpy.ndarray
        (2,) v = (v_E, v_N) (rad/s).

    Raises
    ------
    ValueError
        If two gyros' sensitivities give different horizontal rates.
    """
    triad = gyro_specs(gyro, n_gyros)
    b = as_array(magnetic_field_mT, "magnetic_field_mT", ndim=1, shape=(3,))
    axial, turned = b[:2], np.array([b[1], -b[0]])
    vs = []
    for c in _columns(n_gyros):
        ka, k1, k2 = triad[c].magnetic_rad_s_per_mT
        vs.append(ka * axial + (k1 if c == 0 else -k2) * turned)
    if len(vs) == 2 and not np.allclose(vs[0], vs[1], rtol=1e-12, atol=0.0):
        raise ValueError("the gyros' magnetic sensitivities give different horizontal rates "
                         f"{vs[0].tolist()} and {vs[1].tolist()} rad/s: the budget's magnetic term holds one "
                         "k_B H_h for both gyros (equal axial sensitivities, x-gyro k_1 = -y-gyro k_2)")
    return vs[-1]


def _check_layout(accel_on_table) -> bool:
    if not isinstance(accel_on_table, (bool, np.bool_)):
        raise TypeError(f"accel_on_table must be True (accelerometers on the table) or False (on the base), "
                        f"got {accel_on_table!r}")
    return bool(accel_on_table)


def _base_accelerometers(positions, heading, dwell, slew, settle, fs, lat, base_pitch, base_roll, base_rate_en,
                         accel, accel_mounting):
    """Truth and IMU of accelerometers fixed to the base, aligned with the table axes at table angle 0.

    The base frame is the body frame with the table at angle 0 and no table-top tilt: the same turntable
    truth with the table held still (every position equal), so it carries the base tilt and base rate.
    """
    _, base_truth, _ = _truth(np.zeros_like(positions), heading, dwell, slew, settle, fs, lat, 0.0, 0.0, base_pitch,
                              base_roll, base_rate_en)
    return base_truth, Imu(FogSpec(), _accel_triad(accel), None, accel_mounting)


def _base_accel_means(base, used, positions, gen) -> np.ndarray:
    """(P, 2) dwell-mean base-accelerometer specific force rotated into the table axes of each position."""
    truth, imu = base
    rec = imu.measure(truth, gen)
    f = _window_means(rec.dv, used, rec.dt)[:, :2]
    c, s = np.cos(positions), np.sin(positions)
    # body axes at table angle phi are the base axes turned by phi about the table axis: f_b = C_z(phi)^T f_base
    return np.column_stack([c * f[:, 0] + s * f[:, 1], -s * f[:, 0] + c * f[:, 1]])


def _body_field(truth: MotionTruth, magnetic_field_mT):
    """(n, 3) body-frame field (mT) of a navigation-frame field over the truth, or None."""
    if magnetic_field_mT is None:
        return None
    return field_in_body(truth, as_array(magnetic_field_mT, "magnetic_field_mT", ndim=1, shape=(3,)))


def calibrate_models(gyro, accel, latitude: float, duration: float, fs: float, rng=None, *,
                     n_gyros: int = 2) -> tuple[ArNoiseModel, ...]:
    """Online AR(2) models of the static outputs of the gyros and both accelerometers (Book §7.4.1).

    A static record through :class:`fogbook.sim.Imu`; each sensor output identified with
    :func:`fogbook.northfinder.online_ar2_model` (recursive least squares).

    Parameters
    ----------
    gyro : fogbook.sim.FogSpec or sequence of FogSpec
        The gyros.
    accel : fogbook.sim.AccelSpec or sequence of AccelSpec
        The accelerometers.
    latitude : float
        Latitude (rad).
    duration : float
        Length of the static record (s).
    fs : float
        Sampling rate (Hz).
    rng : numpy.random.Generator or int, optional
        Source of the noise.
    n_gyros : int
        1 or 2.

    Returns
    -------
    tuple of fogbook.northfinder.ArNoiseModel
        Gyros first, then accelerometers x, y.
    """
    lat = nf.check_latitude(latitude)
    truth = static(duration, fs, lat)
    rec = Imu(gyro_specs(gyro, n_gyros), _accel_triad(accel)).measure(truth, as_rng(rng))
    cols = [rec.dtheta[:, c] / rec.dt for c in _columns(n_gyros)] + [rec.dv[:, c] / rec.dt for c in (0, 1)]
    return tuple(nf.online_ar2_model(x) for x in cols)


def monte_carlo(scheme, heading: float, gyro, accel, dwell: float, latitude: float, n_runs: int | None, rng=None, *,
                n_gyros: int = 2, n_positions: int | None = None, start: float = 0.0, slew: float = 5.0,
                settle: float = 2.0, fs: float = 10.0, pitch: float = 0.0, roll: float = 0.0,
                gyro_mounting=None, accel_mounting=None, level: bool = True, models: Sequence | None = None,
                hint: float | None = None, base_pitch: float = 0.0, base_roll: float = 0.0,
                base_rate_en=(0.0, 0.0), magnetic_field_mT=None, accel_on_table: bool = True,
                seeds=None, index_error=None, tilt_correction: bool = False) -> MonteCarloResult:
    """Monte Carlo of the north-finding error: one truth, ``n_runs`` fresh IMU records (Book §7.2-7.4).

    The heading is solved for every run from the dwell means (``errors``) and, when ``models`` (AR(2)
    models of the sensors, :func:`calibrate_models`) are given, from the 12-state filter's estimates
    (``errors_kf``, :func:`fogbook.northfinder.kalman_means`). The budget is computed for the same
    scheme, dwell and gap (slew + settle), with the magnetic field, the base rate, the base tilt (its
    ``table_tilt`` term: second order when levelled, first order when not, 0 with ``tilt_correction``) and
    the ``index_error`` (one fixed table error for every run, as in :func:`simulate`). ``accel_on_table`` as in :func:`simulate` (the
    budget's accelerometer-bias term follows the layout); the 12-state filter needs the accelerometers on
    the table. ``seeds`` (optional): one seed per run, run k drawing its noise from ``seeds[k]`` alone
    (e.g. :func:`fogbook.book.claims.seed_set`, so that each run's error can enter an ensemble); ``rng`` is
    then not used and ``n_runs`` may be None (when given it must equal ``len(seeds)``).

    Parameters
    ----------
    scheme : str or array_like
        "two", "four", "multi" or an array of table positions (rad), as in :func:`simulate`.
    heading, gyro, accel, dwell, latitude, n_gyros, n_positions, start, slew, settle, fs, pitch, roll, gyro_mounting, accel_mounting, level, hint, base_pitch, base_roll, base_rate_en, magnetic_field_mT, accel_on_table, index_error, tilt_correction : as in :func:`simulate`
        The same truth and installation for every run.
    n_runs : int or None
        Number of runs (None with ``seeds``).
    rng : numpy.random.Generator or int, optional
        Source of every run's noise without ``seeds``.
    models : sequence, optional
        AR(2) models of the sensors (:func:`calibrate_models`): also solve with the 12-state filter.
    seeds : sequence of int, optional
        One seed per run (see above).

    Returns
    -------
    MonteCarloResult
        The errors and the budget.

    Raises
    ------
    ValueError
        If ``models`` are given with the accelerometers off the table, or ``tilt_correction`` without
        ``level``.
    """
    lat = nf.check_latitude(latitude)
    n_runs, gens, seeds = run_generators(rng, n_runs, seeds, what="monte_carlo")
    on_table = _check_layout(accel_on_table)
    if models is not None and not on_table:
        raise ValueError("models (the 12-state filter) need the accelerometers on the table (accel_on_table=True)")
    if tilt_correction and not level:
        raise ValueError("tilt_correction needs level=True: the accelerometers measure the tilt")
    positions = _positions(scheme, n_positions, start)
    psi, truth, used = _truth(positions, heading, dwell, slew, settle, fs, lat, pitch, roll, base_pitch, base_roll,
                              base_rate_en, index_error)
    field = _body_field(truth, magnetic_field_mT)
    imu = Imu(gyro_specs(gyro, n_gyros), _accel_triad(accel) if on_table else AccelSpec(), gyro_mounting,
              accel_mounting if on_table else None)
    base = None if on_table else _base_accelerometers(positions, heading, dwell, slew, settle, fs, lat, base_pitch,
                                                      base_roll, base_rate_en, accel, accel_mounting)
    hint = psi + math.radians(20.0) if hint is None else hint
    cols = _columns(n_gyros)
    errs, errs_kf = np.empty(n_runs), np.empty(n_runs) if models is not None else None
    for r, gen in enumerate(gens):
        rec = imu.measure(truth, gen, magnetic_field_mT=field)
        rates = _window_means(rec.dtheta, used, rec.dt)[:, cols]
        if base is None:
            f = _window_means(rec.dv, used, rec.dt)[:, :2]
        else:
            f = _base_accel_means(base, used, positions, gen)
        errs[r] = _solve_error(rates, f, positions, lat, psi, level, hint, tilt_correction)
        if models is not None:
            kr, kf_ = _kalman_position_means(rec, used, cols, models)
            errs_kf[r] = _solve_error(kr, kf_, positions, lat, psi, level, hint, tilt_correction)
    errors = errors_from_specs(gyro, accel, n_gyros, gyro_mounting, magnetic_field_mT=magnetic_field_mT,
                               base_rate_en=base_rate_en, accel_on_table=on_table,
                               index_error=0.0 if index_error is None else _index_error(index_error, positions.size),
                               table_tilt=(base_pitch, base_roll), levelled=bool(level),
                               tilt_corrected=bool(tilt_correction))
    budget = nf.error_budget(positions, psi, lat, dwell, errors, gap=slew + settle, n_gyros=n_gyros)
    return MonteCarloResult(errs, errs_kf, budget, seeds)


def _solve_error(rates, f, positions, lat, psi, level, hint, tilt_correction=False) -> float:
    est = nf.heading_from_positions(rates[:, 0] if rates.shape[1] == 1 else rates, positions, lat,
                                    accel=f if level else None, hint=hint, tilt_correction=tilt_correction)
    return float(nf.wrap_angle(est - psi))


def _kalman_position_means(rec: ImuData, used: np.ndarray, cols, models):
    z = np.concatenate([rec.dtheta[:, cols], rec.dv[:, :2]], axis=1) / rec.dt
    n = int(used[0, 1] - used[0, 0])
    blocks = np.stack([z[a:a + n] for a in used[:, 0]])          # (P, n, S)
    est = nf.kalman_means(blocks, models)
    k = len(cols)
    return est[:, :k], est[:, k:]
