"""Simulated and real-record alignment runs for chapters 3 and 5 (Book §3.1–§3.3, §5.2–§5.5).

Everything here drives :mod:`fogbook.alignment` with motions of :mod:`fogbook.sim` (``static``,
``vehicle_sway``, ``ship_sway``, ``moored_ship``) and the simulator's :class:`fogbook.sim.Imu` (FogSpec,
AccelSpec) for the sensor errors, or with the shipped PSINS record. Truth attitudes come from the motion
(``MotionTruth.q_bn``) and errors are :func:`fogbook.alignment.attitude_error` (rad, ENU). The moving-base
studies (§5.4.1) use the 6-DOF moored ship :data:`SHIP_6DOF`; the hand-over study (§5.5) navigates on
after the alignment (:func:`fogbook.strapdown.navigate`, :func:`fogbook.integration.loosely_coupled_batch`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import alignment as al
from .._random import check_seeds
from .. import earth
from ..rotation import dcm_from_euler, dcm_from_quat
from ..ins_errors import STATE, discretize, error_dynamics, noise_input, noise_psd, propagate_covariance
from ..integration import IntegrationConfig, loosely_coupled_batch
from ..sim import AccelSpec, FogSpec, GnssReceiver, Imu, moored_ship, ship_sway, vehicle_sway
from ..strapdown import NavResult, navigate, position_error_m
from ..units import DEG, from_si, to_si
from ..validate import as_array, check_choice, check_int, check_positive

__all__ = [
    "SwayStudy",
    "sway_window_study",
    "StepStudy",
    "settling_step_study",
    "instantaneous_errors",
    "SamplingStudy",
    "sampling_study",
    "FineStudy",
    "fine_alignment_run",
    "FineEnsemble",
    "fine_alignment_ensemble",
    "GyroModelStudy",
    "gyro_model_study",
    "RealAlignment",
    "real_record_alignment",
    "free_inertial",
    "ship_motion",
    "method_errors",
    "INERTIAL_FAMILY",
    "METHODS",
    "run_method",
    "position_drift_m",
    "velocity_disturbances",
    "SHIP_6DOF",
    "ROBUST_COARSE",
    "COARSE_VARIANTS",
    "MOVING_IMU",
    "six_dof_ship",
    "CoarseMotionStudy",
    "coarse_motion_study",
    "MovingBaseEnsemble",
    "moving_base_ensemble",
    "predicted_navigation_covariance",
    "HandOverStudy",
    "navigation_after_self_alignment",
]

METHODS = ("static", "sway", "inertial")


def _run_generators(rng, n_runs: int, seeds) -> tuple[list[np.random.Generator], tuple[int, ...] | None]:
    """``(generators, seeds)``: one generator per run, seeded ``seeds[k]`` when seeds are given (checked,
    ``n_runs`` and ``rng`` unused), else ``n_runs`` runs drawing in turn from the one generator ``rng``."""
    if seeds is not None:
        seeds = check_seeds(seeds)
        return [np.random.default_rng(s) for s in seeds], seeds
    n_runs = check_int(n_runs, "n_runs", minimum=1)
    return [np.random.default_rng(rng) if not isinstance(rng, np.random.Generator) else rng] * n_runs, None


def run_method(name: str, dtheta, dv, dt, lat, *, history_step: float | None = None) -> al.AlignResult:
    """Run coarse method ``name`` (one of METHODS) on a record.

    Static without the motion check, sway-compensated, or inertial-frame with the Wahba fit.

    Parameters
    ----------
    name : str
        The method.
    dtheta, dv : (N, 3) array_like
        Angle (rad) and velocity (m/s) increments.
    dt : float
        IMU sample interval (s).
    lat : float
        Latitude (rad).
    history_step : float, optional
        Spacing of the attitude history (s); default each method's own.

    Returns
    -------
    fogbook.alignment.AlignResult
        The alignment.
    """
    step = {} if history_step is None else {"history_step": history_step}
    if name == "static":
        return al.static_align(dtheta, dv, dt, lat, check_motion=False, **step)
    if name == "sway":
        return al.sway_compensated_align(dtheta, dv, dt, lat, check_heading=False, **step)   # its error is the study
    return al.inertial_frame_align(dtheta, dv, dt, lat, fit="wahba", **step)


def method_errors(truth, data, lat, durations, methods=METHODS) -> np.ndarray:
    """(len(methods), len(durations), 3) attitude errors (rad) of each method on the first T s of ``data``.

    Against ``truth``'s attitude at T. Only the final attitude is used, so each method's attitude history stops at
    the window's end (``history_step=T``: the same result, less work).

    Parameters
    ----------
    truth : fogbook.sim.MotionTruth
        The exact motion.
    data : ImuData or MotionTruth
        The increments aligned.
    lat : float
        Latitude (rad).
    durations : sequence of float
        Windows (s).
    methods : sequence of str
        Names of METHODS.

    Returns
    -------
    numpy.ndarray
        The errors.
    """
    out = np.empty((len(methods), len(durations), 3))
    for j, T in enumerate(durations):
        n = int(round(T / data.dt))
        C_true = dcm_from_quat(truth.q_bn[n])
        for i, name in enumerate(methods):
            r = run_method(name, data.dtheta[:n], data.dv[:n], data.dt, lat, history_step=float(T))
            out[i, j] = al.attitude_error(r.C_bn, C_true)
    return out


@dataclass(frozen=True)
class SwayStudy:
    """Errors of the coarse methods on a parked, rocking vehicle against window length (Book §3.1.4).

    Attributes
    ----------
    durations : numpy.ndarray
        Windows (s).
    methods : tuple of str
        Method names.
    errors : (runs, methods, durations, 3) attitude errors phi (rad).
    net_sway_heading : (runs, durations) the predicted net-sway heading error -Delta_E/(T W cos L) (rad).
    seeds : tuple of int or None
        The seed of each run when they were given (``seeds=``), else None.
    """

    durations: np.ndarray
    methods: tuple
    errors: np.ndarray
    net_sway_heading: np.ndarray
    seeds: tuple | None = None

    def rms(self) -> np.ndarray:
        """(methods, durations, 3) RMS over runs (rad).

        Returns
        -------
        numpy.ndarray
            The RMS errors.
        """
        return np.sqrt(np.mean(self.errors**2, axis=0))

    def summary(self) -> str:
        """Each method's RMS phi at the longest window (arcsec).

        Returns
        -------
        str
            The text.
        """
        r = from_si(self.rms()[:, -1], "arcsec")
        return "; ".join(f"{m}: RMS phi at {self.durations[-1]:.0f} s = {np.round(r[i], 1)} arcsec"
                         for i, m in enumerate(self.methods))


def sway_window_study(durations=(30.0, 60.0, 120.0, 300.0), n_runs: int = 4, *, lat: float = 34.0 * DEG,
                      fs: float = 50.0, rocking_rms=(2e-4, 2e-4, 5e-5), rng=0, seeds=None) -> SwayStudy:
    """Coarse methods on parked-vehicle records against window length (Book §3.1.4).

    ``n_runs`` noise-free records (:func:`fogbook.sim.vehicle_sway`, random yaw), each aligned over each window by
    the static, sway-compensated and inertial-frame methods.

    Parameters
    ----------
    durations : sequence of float
        Alignment windows T (s), all starting at 0.
    n_runs : int
        Records.
    lat : float
        Latitude (rad).
    fs : float
        IMU rate (Hz).
    rocking_rms : (3,) array_like
        RMS rocking per axis (rad).
    rng : numpy.random.Generator or int
        Source of the draws.
    seeds : sequence of int, optional
        One seed per run (e.g. :func:`fogbook.book.claims.seed_set`): run k draws from ``seeds[k]`` alone, as the
        one-run study with ``rng=seeds[k]``; ``n_runs`` and ``rng`` are then not used.

    Returns
    -------
    SwayStudy
        The errors.
    """
    durations = as_array(durations, "durations", ndim=1, min_len=1)
    gens, seeds = _run_generators(rng, n_runs, seeds)
    errs, pred = [], []
    for gen in gens:
        e0 = np.array([gen.normal(0, 0.01), gen.normal(0, 0.01), gen.uniform(-np.pi, np.pi)])
        tr = vehicle_sway(float(durations.max()), fs, lat, euler0=e0, rng=gen, rocking_rms=rocking_rms)
        errs.append(method_errors(tr, tr, lat, durations))
        row = []
        for T in durations:
            n = int(round(T * fs))
            C0, C1 = dcm_from_quat(tr.q_bn[0]), dcm_from_quat(tr.q_bn[n])
            delta_n = al.attitude_error(C0, C1)        # net rotation: C1 = exp([delta x]) C0 (nav axes)
            row.append(-delta_n[0] / (T * earth.OMEGA_IE * np.cos(lat)))
        pred.append(row)
    return SwayStudy(durations, METHODS, np.array(errs), np.array(pred), seeds)


@dataclass(frozen=True)
class StepStudy:
    """Someone gets into a parked vehicle during its coarse alignment (Book §3.1.2, §3.1.4).

    Attributes
    ----------
    step : tuple
        (t_start_s, duration_s, dpitch_rad, droll_rad) of the settling step.
    durations : numpy.ndarray
        Windows T (s), all starting at 0.
    methods : tuple of str
        Names (METHODS).
    errors : (methods, durations, 3) attitude errors phi (rad) of the run with the step.
    errors_free : the same rocking (same seed) without it.
    step_n : (3,) the step's own rotation in navigation axes [Delta_E, Delta_N, Delta_U] (rad).
    net_n : (durations, 3) the net rotation over each window of the run with the step (rocking + step, rad).
    lat : float
        Latitude (rad).
    t_inst, inst_err : numpy.ndarray
        The 1-s instantaneous alignment through the step (s, rad).
    """

    step: tuple
    durations: np.ndarray
    methods: tuple
    errors: np.ndarray
    errors_free: np.ndarray
    step_n: np.ndarray
    net_n: np.ndarray
    lat: float
    t_inst: np.ndarray
    inst_err: np.ndarray

    def step_effect(self) -> np.ndarray:
        """(methods, durations, 3) error caused by the step: errors - errors_free (rad).

        Returns
        -------
        numpy.ndarray
            The step effect.
        """
        return self.errors - self.errors_free

    def predicted_heading(self) -> np.ndarray:
        """(durations,) first-order heading error -Delta_E/(T W cos L) of the static method (rad).

        Returns
        -------
        numpy.ndarray
            The prediction.
        """
        return -self.net_n[:, 0] / (self.durations * earth.OMEGA_IE * np.cos(self.lat))

    def predicted_heading_full(self) -> np.ndarray:
        """(durations,) -atan2(Delta_E/T, W cos L + Delta_N/T) (rad).

        The north axis follows the horizontal apparent Earth rate w_ie^n + Delta/T, valid when Delta/T is not small
        against W cos L.

        Returns
        -------
        numpy.ndarray
            The prediction.
        """
        return np.array([al.net_rotation_heading_error(d, T, self.lat) for d, T in zip(self.net_n, self.durations)])

    def predicted_level_lag(self) -> np.ndarray:
        """(durations,) level error the step gives the static window mean (rad).

        The mean tilt lags the end tilt by the part of the window before the step's midpoint,
        (t_start + duration/2)/T ``|Delta_h|``.

        Returns
        -------
        numpy.ndarray
            The prediction.
        """
        t_mid = self.step[0] + 0.5 * self.step[1]
        return (t_mid / self.durations) * float(np.hypot(*self.step_n[:2]))

    def formula_deviation(self) -> dict:
        """How well the formulas explain the step, as relative numbers (one run).

        Returns
        -------
        dict of str to float
            ``heading``: largest ``|static heading error / predicted_heading_full - 1|`` over the windows;
            ``level``: largest ``|static level step effect / predicted_level_lag - 1|``;
            ``instantaneous``: the lasting level offset of the 1-s alignments (mean after the settling + 1 s minus
            mean before the step) over ``|Delta_h|``.
        """
        eff = self.step_effect()
        before = self.inst_err[self.t_inst < self.step[0], :2].mean(axis=0)
        after = self.inst_err[self.t_inst > self.step[0] + self.step[1] + 1.0, :2].mean(axis=0)
        return {"heading": float(np.max(np.abs(self.errors[0, :, 2] / self.predicted_heading_full() - 1.0))),
                "level": float(np.max(np.abs(np.hypot(eff[0, :, 0], eff[0, :, 1]) / self.predicted_level_lag() - 1.0))),
                "instantaneous": float(np.hypot(*(after - before)) / np.hypot(*self.step_n[:2]))}

    def recovery(self) -> dict:
        """At the longest window, the step effect of each method against the static one (one run).

        Returns
        -------
        dict of str to float
            ``level``: ``|sway-compensated| / |static|`` level effect; ``heading_kept``: sway-compensated / static
            heading effect; ``inertial``: ``|inertial-frame / static|`` heading effect.
        """
        eff = self.step_effect()
        return {"level": float(np.hypot(*eff[1, -1, :2]) / np.hypot(*eff[0, -1, :2])),
                "heading_kept": float(eff[1, -1, 2] / eff[0, -1, 2]),
                "inertial": float(abs(eff[2, -1, 2] / eff[0, -1, 2]))}

    def summary(self) -> str:
        """Each method's step effect (level and heading) at the longest window.

        Returns
        -------
        str
            The text.
        """
        eff = from_si(self.step_effect(), "arcsec")
        parts = [f"{m}: step effect at T = {self.durations[-1]:.0f} s level "
                 f"{np.hypot(*eff[i, -1, :2]):.1f} arcsec, heading {eff[i, -1, 2]:.0f} arcsec"
                 for i, m in enumerate(self.methods)]
        return "; ".join(parts)


def settling_step_study(step=(60.0, 2.0, 2e-3, 1e-3), durations=(90.0, 120.0, 200.0, 300.0), *,
                        lat: float = 34.0 * DEG, fs: float = 20.0, euler0=(0.01, -0.02, 0.7),
                        rng=2) -> StepStudy:
    """A rocking parked vehicle with one settling step, aligned over each window against the same record without it.

    The vehicle is :func:`fogbook.sim.vehicle_sway`, the IMU noise-free; the methods are the static,
    sway-compensated and inertial-frame ones. The step is a net rotation Delta: by Book §3.1.1 it acts as a gyro
    bias Delta/T, so the gyro-Earth-rate methods err in heading by about -Delta_E/(T W cos L).

    Parameters
    ----------
    step : tuple
        (t_start_s, duration_s, dpitch_rad, droll_rad).
    durations : sequence of float
        Alignment windows T (s), all starting at 0.
    lat : float
        Latitude (rad).
    fs : float
        IMU rate (Hz).
    euler0 : (3,) array_like
        Initial [pitch, roll, yaw] (rad).
    rng : numpy.random.Generator or int
        Source of the draws.

    Returns
    -------
    StepStudy
        The errors with and without the step.

    Raises
    ------
    ValueError
        If a window ends before the step does.
    """
    durations = as_array(durations, "durations", ndim=1, min_len=1)
    step = tuple(float(x) for x in as_array(step, "step", ndim=1, shape=(4,)))
    if np.any(durations <= step[0] + step[1]):
        raise ValueError(f"every window in durations must end after the step (t_start + duration = "
                         f"{step[0] + step[1]} s), got {durations}")
    seed = int(rng.integers(2**32)) if isinstance(rng, np.random.Generator) else rng
    T_max = float(durations.max())
    with_step = vehicle_sway(T_max, fs, lat, euler0=euler0, rng=seed, steps=[step])
    free = vehicle_sway(T_max, fs, lat, euler0=euler0, rng=seed)
    C = dcm_from_quat(with_step.q_bn)
    step_n = al.attitude_error(dcm_from_quat(free.q_bn[-1]), C[-1])
    ends = np.round(durations * fs).astype(int)
    net = al.attitude_error(np.broadcast_to(C[0], (ends.size, 3, 3)), C[ends])
    t_inst, inst = instantaneous_errors(with_step, 1.0, lat)
    return StepStudy(step, durations, METHODS, method_errors(with_step, with_step, lat, durations),
                     method_errors(free, free, lat, durations), step_n, net, float(lat), t_inst, inst)


def instantaneous_errors(truth, window: float = 1.0, lat: float = 34.0 * DEG) -> tuple[np.ndarray, np.ndarray]:
    """The 'instantaneous' analytic alignment on consecutive windows of ``window`` s (Book §3.1.2).

    Shows the character of the sway error (large, at the rocking frequencies, zero mean).

    Parameters
    ----------
    truth : fogbook.sim.MotionTruth
        The (noise-free) motion.
    window : float
        Window length (s).
    lat : float
        Latitude (rad).

    Returns
    -------
    t : numpy.ndarray
        Window ends (s).
    errors : (k, 3) numpy.ndarray
        Attitude errors (rad) against the truth at each end.
    """
    window = check_positive(window, "window")
    k = int(round(window / truth.dt))
    m = truth.n // k
    f = truth.dv[: m * k].reshape(m, k, 3).sum(axis=1)
    w = truth.dtheta[: m * k].reshape(m, k, 3).sum(axis=1)
    C = al._triad_rows(f, w)
    idx = k * np.arange(1, m + 1)
    return idx * truth.dt, al.attitude_error(C, dcm_from_quat(truth.q_bn[idx]))


def ship_motion(duration: float, fs: float, amplitude_deg=(6.0, 4.0, 3.0), *, lat: float = 34.0 * DEG,
                euler0=(0.01, -0.02, 0.7), periods=(8.0, 10.0, 12.0), phase=(0.3, 1.0, 2.0)):
    """Noise-free swaying base of ``amplitude_deg`` (deg per axis) at 8–12 s periods (Book §5.2.3).

    Parameters
    ----------
    duration : float
        Length (s).
    fs : float
        IMU rate (Hz).
    amplitude_deg : (3,) array_like
        Pitch, roll, yaw sway amplitudes (deg).
    lat : float
        Latitude (rad).
    euler0 : (3,) array_like
        Mean attitude (rad).
    periods, phase : (3,) array_like
        Sway periods (s) and phases (rad).

    Returns
    -------
    fogbook.sim.MotionTruth
        The exact motion.
    """
    return ship_sway(duration, fs, lat, euler0=euler0, amplitude=to_si(np.asarray(amplitude_deg, float), "deg"),
                     period=periods, phase=phase)


@dataclass(frozen=True)
class SamplingStudy:
    """Inertial-frame alignment error on a noise-free swaying base against IMU rate and coning order.

    Attributes
    ----------
    fs : numpy.ndarray
        IMU rates (Hz).
    n_samples : tuple of int
        Coning orders.
    errors : (len(fs), len(n_samples)) max ``|phi|`` (rad) at the end of ``duration``.
    duration : float
        Window (s).
    """

    fs: np.ndarray
    n_samples: tuple
    errors: np.ndarray
    duration: float

    def orders(self) -> np.ndarray:
        """Fitted log-log slope of error against sampling interval, per n_samples.

        Returns
        -------
        numpy.ndarray
            One slope per coning order.
        """
        x = np.log(1.0 / self.fs)
        return np.array([np.polyfit(x, np.log(self.errors[:, j]), 1)[0] for j in range(len(self.n_samples))])

    def summary(self) -> str:
        """The error slopes against dt per coning order.

        Returns
        -------
        str
            The text.
        """
        return (f"inertial-frame alignment over {self.duration:.0f} s: error slopes against dt "
                + ", ".join(f"{n}-sample {o:.2f}" for n, o in zip(self.n_samples, self.orders())))


def sampling_study(fs=(25.0, 50.0, 100.0, 200.0), n_samples=(1, 2, 3), *, duration: float = 120.0,
                   amplitude_deg=(6.0, 4.0, 3.0), lat: float = 34.0 * DEG, coning: str = "optimal",
                   periods=(8.0, 10.0, 12.0), phase=(0.3, 1.0, 2.0)) -> SamplingStudy:
    """Book §5.4.2–§5.4.3: inertial-frame alignment error against sampling and coning compensation.

    Each algorithm's attitude is compared with the truth at the epoch it refers to, the end of its last
    complete ``n``-sample update (a record that is not a multiple of ``n`` samples leaves a remainder).
    ``periods`` (s) and ``phase`` (rad) of the pitch, roll and yaw sway go to :func:`ship_motion`: equal
    pitch and roll periods a quarter period apart (``phase=(0, pi/2, 0)``) make a coning sway.

    Parameters
    ----------
    fs : sequence of float
        IMU rates (Hz).
    n_samples : sequence of int
        Coning orders.
    duration : float
        Window (s).
    amplitude_deg : (3,) array_like
        Sway amplitudes (deg).
    lat : float
        Latitude (rad).
    coning : {"optimal", "taylor"}
        Coning-coefficient family.
    periods, phase : (3,) array_like
        Sway periods (s) and phases (rad).

    Returns
    -------
    SamplingStudy
        The errors.
    """
    fs = as_array(fs, "fs", ndim=1, min_len=2)
    errs = np.empty((fs.size, len(n_samples)))
    for i, f in enumerate(fs):
        tr = ship_motion(duration, float(f), amplitude_deg, lat=lat, periods=periods, phase=phase)
        for j, n in enumerate(n_samples):
            r = al.inertial_frame_align(tr.dtheta, tr.dv, tr.dt, lat, n_samples=n, coning=coning, fit="wahba")
            # the attitude refers to the last complete n-sample update: compare with the truth there
            C_true = dcm_from_quat(tr.q_bn[int(round(r.duration / tr.dt))])
            errs[i, j] = np.max(np.abs(al.attitude_error(r.C_bn, C_true)))
    return SamplingStudy(fs, tuple(n_samples), errs, duration)


@dataclass(frozen=True)
class FineStudy:
    """One self-alignment on a simulated base with known biases (Book §3.2, §5.3).

    Attributes
    ----------
    result : fogbook.alignment.SelfAlignResult
        The alignment.
    t : numpy.ndarray
        Filter times (s).
    err : (J+1, 3) true phi after each update (rad).
    limit : (3,) predicted observability limit [phi_E, phi_N, phi_U] (rad) from the biases.
    """

    result: object
    t: np.ndarray
    err: np.ndarray
    limit: np.ndarray

    def summary(self) -> str:
        """The final phi against the predicted limit (arcsec).

        Returns
        -------
        str
            The text.
        """
        e, l = from_si(self.err[-1], "arcsec"), from_si(self.limit, "arcsec")
        return (f"final phi = {np.round(e, 1)} arcsec; predicted limit = {np.round(l, 1)} arcsec")


_FINE_EULER0 = (0.01, -0.02, 0.7)


def _fine_motion(sway: str, duration: float, fs: float, lat: float, rng):
    """The base of the fine-alignment runs: a rocking vehicle (random, from ``rng``) or the 3/2/1 deg ship sway."""
    check_choice(sway, "sway", ("vehicle", "ship"))
    if sway == "vehicle":
        return vehicle_sway(duration, fs, lat, euler0=_FINE_EULER0, rng=rng)
    return ship_motion(duration, fs, (3.0, 2.0, 1.0), lat=lat, euler0=_FINE_EULER0)


def _fine_imu(gb, ab, arw_deg_sqrt_h: float, vrw_ug_sqrt_hz: float) -> Imu:
    return Imu(gyro=[FogSpec(bias_deg_h=b, arw_deg_sqrt_h=arw_deg_sqrt_h) for b in gb],
               accel=[AccelSpec(bias_ug=b, vrw_ug_sqrt_hz=vrw_ug_sqrt_hz) for b in ab])


def _fine_filter_options(arw_deg_sqrt_h: float, vrw_ug_sqrt_hz: float, fine_options: dict) -> dict:
    opts = dict(gyro_bias_sigma=to_si(0.05, "deg/h"), accel_bias_sigma=to_si(300.0, "ug"),
                arw=to_si(max(arw_deg_sqrt_h, 1e-4), "deg/sqrt(h)"), vrw=to_si(max(vrw_ug_sqrt_hz, 1.0), "ug/sqrt(Hz)"))
    opts.update(fine_options)
    return opts


def fine_alignment_run(gyro_bias_deg_h=(0.02, -0.01, 0.01), accel_bias_ug=(100.0, -50.0, 80.0), *,
                       duration: float = 600.0, coarse_time: float = 60.0, fs: float = 50.0, lat: float = 34.0 * DEG,
                       sway: str = "vehicle", arw_deg_sqrt_h: float = 0.0, vrw_ug_sqrt_hz: float = 0.0,
                       vel_noise: float = 1e-3, rng=1, **fine_options) -> FineStudy:
    """Self-alignment (inertial-frame coarse + Kalman fine) of a biased IMU on a swaying base.

    Parameters
    ----------
    gyro_bias_deg_h : (3,) array_like
        Gyro biases (deg/h).
    accel_bias_ug : (3,) array_like
        Accelerometer biases (ug).
    duration : float
        Length of the alignment (s).
    coarse_time : float
        Length of the coarse stage (s).
    fs : float
        IMU rate (Hz).
    lat : float
        Latitude (rad).
    sway : {"vehicle", "ship"}
        The swaying base.
    arw_deg_sqrt_h : float
        Gyro ARW (deg/sqrt(h)).
    vrw_ug_sqrt_hz : float
        Accelerometer VRW (ug/sqrt(Hz)).
    vel_noise : float
        Zero-velocity measurement noise (m/s).
    **fine_options
        Passed to :func:`fogbook.alignment.fine_align`.
    rng : numpy.random.Generator or int
        Source of the draws.

    Returns
    -------
    FineStudy
        The alignment and its true errors.
    """
    gb = as_array(gyro_bias_deg_h, "gyro_bias_deg_h", ndim=1, shape=(3,))
    ab = as_array(accel_bias_ug, "accel_bias_ug", ndim=1, shape=(3,))
    tr = _fine_motion(sway, duration, fs, lat, rng)
    imu = _fine_imu(gb, ab, arw_deg_sqrt_h, vrw_ug_sqrt_hz)
    d = imu.measure(tr, rng=rng)
    opts = _fine_filter_options(arw_deg_sqrt_h, vrw_ug_sqrt_hz, fine_options)
    res = al.self_align(d.dtheta, d.dv, d.dt, lat, coarse_time=coarse_time, vel_noise=vel_noise, **opts)
    idx = np.round(res.fine.t / d.dt).astype(int)
    C_true = dcm_from_quat(tr.q_bn[idx])
    from_euler = al.attitude_error(dcm_from_euler(res.fine.euler_history), C_true)
    limit = al.coarse_align_errors(C_true[-1], to_si(ab, "ug"), to_si(gb, "deg/h"), lat)
    return FineStudy(res, res.fine.t, from_euler, limit)


@dataclass(frozen=True)
class FineEnsemble:
    """Self-alignments of one biased, noisy IMU on one base, one per seed (Book §3.2, §5.3).

    Attributes
    ----------
    seeds : tuple of int
        The seeds of the IMU noise.
    err : (runs, 3) true phi [phi_E, phi_N, phi_U] at the end (rad).
    limit : (3,) the bias limit of :func:`fogbook.alignment.coarse_align_errors` at the final attitude (rad).
    sigma : (3,) the filter's final 1-sigma (rad, mean over runs).
    fine_time : float
        Length of the Kalman stage (s).
    arw_heading : float
        The heading 1-sigma the gyro ARW alone gives a static alignment of that length, N / (W cos L
        sqrt(fine_time)) (rad).
    lat : float
        Latitude (rad).
    """

    seeds: tuple
    err: np.ndarray
    limit: np.ndarray
    sigma: np.ndarray
    fine_time: float
    arw_heading: float
    lat: float

    def excess(self) -> np.ndarray:
        """(runs, 3) ``|phi| - |limit|`` per axis (rad): negative where a run ends better than the static limit.

        Returns
        -------
        numpy.ndarray
            The excess.
        """
        return np.abs(self.err) - np.abs(self.limit)

    def summary(self) -> str:
        """Mean phi, the heading range and the bias limit (arcsec).

        Returns
        -------
        str
            The text.
        """
        e, l = from_si(self.err, "arcsec"), from_si(self.limit, "arcsec")
        return (f"{len(self.seeds)} runs: mean phi = {np.round(e.mean(0), 1)} arcsec, heading "
                f"{e[:, 2].min():.0f} ... {e[:, 2].max():.0f}; bias limit = {np.round(l, 1)} arcsec")


def fine_alignment_ensemble(seeds, gyro_bias_deg_h=(0.02, -0.01, 0.01), accel_bias_ug=(100.0, -50.0, 80.0), *,
                            duration: float = 400.0, coarse_time: float = 60.0, fs: float = 25.0,
                            lat: float = 34.0 * DEG, sway: str = "ship", arw_deg_sqrt_h: float = 0.005,
                            vrw_ug_sqrt_hz: float = 0.0, vel_noise: float = 1e-3, **fine_options) -> FineEnsemble:
    """:func:`fine_alignment_run` once per seed of ``seeds`` with sensor noise (ARW, VRW), final errors only.

    The base is simulated once (``sway="ship"``: deterministic; ``"vehicle"``: drawn from the first
    seed) and each seed draws the IMU noise; the filter options are those of :func:`fine_alignment_run`.

    Parameters
    ----------
    seeds : sequence of int
        Two or more seeds.
    gyro_bias_deg_h : (3,) array_like
        Gyro biases (deg/h).
    accel_bias_ug : (3,) array_like
        Accelerometer biases (ug).
    duration : float
        Length of the alignment (s).
    coarse_time : float
        Length of the coarse stage (s).
    fs : float
        IMU rate (Hz).
    lat : float
        Latitude (rad).
    sway : {"vehicle", "ship"}
        The swaying base.
    arw_deg_sqrt_h : float
        Gyro ARW (deg/sqrt(h)).
    vrw_ug_sqrt_hz : float
        Accelerometer VRW (ug/sqrt(Hz)).
    vel_noise : float
        Zero-velocity measurement noise (m/s).
    **fine_options
        Passed to :func:`fogbook.alignment.fine_align`.

    Returns
    -------
    FineEnsemble
        The final errors.

    Raises
    ------
    ValueError
        For fewer than two seeds.
    """
    seeds = tuple(int(check_int(s, "seed", minimum=0)) for s in seeds)
    if len(seeds) < 2:
        raise ValueError("fine_alignment_ensemble needs two or more seeds")
    gb = as_array(gyro_bias_deg_h, "gyro_bias_deg_h", ndim=1, shape=(3,))
    ab = as_array(accel_bias_ug, "accel_bias_ug", ndim=1, shape=(3,))
    tr = _fine_motion(sway, duration, fs, lat, seeds[0])
    imu = _fine_imu(gb, ab, arw_deg_sqrt_h, vrw_ug_sqrt_hz)
    opts = _fine_filter_options(arw_deg_sqrt_h, vrw_ug_sqrt_hz, fine_options)
    errs, sig = [], []
    for seed in seeds:
        d = imu.measure(tr, rng=seed)
        res = al.self_align(d.dtheta, d.dv, d.dt, lat, coarse_time=coarse_time, vel_noise=vel_noise, **opts)
        errs.append(al.attitude_error(res.C_bn, dcm_from_quat(tr.q_bn[res.n_used])))
        sig.append(res.sigma)
    C_end = dcm_from_quat(tr.q_bn[res.n_used])
    limit = al.coarse_align_errors(C_end, to_si(ab, "ug"), to_si(gb, "deg/h"), lat)
    fine_time = float(res.fine.t[-1] - res.fine.t[0])
    arw_heading = float(to_si(arw_deg_sqrt_h, "deg/sqrt(h)") / (earth.OMEGA_IE * np.cos(lat) * np.sqrt(fine_time)))
    return FineEnsemble(seeds, np.array(errs), limit, np.mean(sig, axis=0), fine_time, arw_heading, float(lat))


@dataclass(frozen=True)
class GyroModelStudy:
    """Random constant against first-order Markov gyro error in fine alignment (Book §3.3).

    Keys of the dicts are (truth, model) pairs.

    Attributes
    ----------
    truths, models : tuple of str
        The gyro-error truths simulated and the filter models.
    heading_error : dict
        (truth, model) -> (runs,) phi_U at the end of alignment (rad).
    nees : dict
        (truth, model) -> (runs,) phi_U^2 / sigma_U^2 at the end (consistency: about 1 for a matched model).
    nav_drift : dict
        (truth, model) -> (runs,) horizontal position drift (m) after ``nav_time`` s of free-inertial navigation
        with the filter's bias estimates removed (Book §3.4 in free inertial).
    tc_s : float
        Markov correlation time (s).
    duration : float
        Alignment time (s).
    nav_time : float
        Free-inertial time (s).
    seeds : tuple of int or None
        The seed of each run when they were given (``seeds=``), else None.
    """

    truths: tuple
    models: tuple
    heading_error: dict
    nees: dict
    nav_drift: dict
    tc_s: float
    duration: float
    nav_time: float
    seeds: tuple | None = None

    def table(self) -> str:
        """One row per (truth, model): RMS phi_U, mean NEES, RMS drift.

        Returns
        -------
        str
            The text.
        """
        lines = [f"{'truth':>9} {'model':>9} {'RMS phi_U (arcsec)':>19} {'mean NEES':>10} "
                 f"{'RMS drift (m)':>14}"]
        for tr in self.truths:
            for m in self.models:
                e = from_si(np.sqrt(np.mean(self.heading_error[tr, m] ** 2)), "arcsec")
                d = np.sqrt(np.mean(self.nav_drift[tr, m] ** 2))
                lines.append(f"{tr:>9} {m:>9} {e:19.1f} {np.mean(self.nees[tr, m]):10.2f} {d:14.1f}")
        return "\n".join(lines)

    def summary(self) -> str:
        """The same as :meth:`table`.

        Returns
        -------
        str
            The text.
        """
        return self.table()


def gyro_model_study(n_runs: int = 4, *, duration: float = 600.0, nav_time: float = 600.0, fs: float = 20.0,
                     lat: float = 34.0 * DEG, sigma_deg_h: float = 0.02, tc_s: float = 200.0, rng=0,
                     seeds=None) -> GyroModelStudy:
    """Simulate both gyro-error truths (constant bias of ``sigma_deg_h`` 1-sigma, or a first-order Markov
    bias of the same sigma and correlation time ``tc_s``), align each with both filter models over
    ``duration`` s on a rocking vehicle (inertial-frame coarse + Kalman fine), then navigate ``nav_time`` s
    free-inertially with the estimated biases removed.

    ``seeds`` (optional, e.g. :func:`fogbook.book.claims.seed_set`): one seed per run; run k draws its
    motion, biases and noise from ``seeds[k]`` alone (as the one-run study with ``rng=seeds[k]``);
    ``n_runs`` and ``rng`` are then not used.

    Parameters
    ----------
    n_runs : int
        Runs, without ``seeds``.
    duration : float
        Alignment time (s).
    nav_time : float
        Free-inertial time (s).
    fs : float
        IMU rate (Hz).
    lat : float
        Latitude (rad).
    sigma_deg_h : float
        1-sigma of the gyro error (deg/h).
    tc_s : float
        Markov correlation time (s).
    rng : numpy.random.Generator or int
        Source of the draws.
    seeds : sequence of int, optional
        One seed per run (e.g. :func:`fogbook.book.claims.seed_set`): run k draws from ``seeds[k]`` alone, as the
        one-run study with ``rng=seeds[k]``; ``n_runs`` and ``rng`` are then not used.

    Returns
    -------
    GyroModelStudy
        Heading errors, NEES and drifts per (truth, model).
    """
    gens, seeds = _run_generators(rng, n_runs, seeds)
    truths, models = ("constant", "markov"), ("constant", "markov")
    herr = {(t, m): [] for t in truths for m in models}
    nees = {(t, m): [] for t in truths for m in models}
    drift = {(t, m): [] for t in truths for m in models}
    nav_time = check_positive(nav_time, "nav_time")
    sigma = to_si(sigma_deg_h, "deg/h")
    for gen in gens:
        e0 = (0.0, 0.0, gen.uniform(-np.pi, np.pi))
        tr = vehicle_sway(duration + nav_time, fs, lat, euler0=e0, rng=gen)
        for t in truths:
            if t == "constant":
                spec = [FogSpec(bias_deg_h=gen.normal(0.0, sigma_deg_h), arw_deg_sqrt_h=0.001) for _ in range(3)]
            else:
                spec = FogSpec(markov_sigma_deg_h=sigma_deg_h, markov_tc_s=tc_s, arw_deg_sqrt_h=0.001)
            d = Imu(gyro=spec, accel=AccelSpec(vrw_ug_sqrt_hz=10.0)).measure(tr, rng=gen)
            for m in models:
                res = al.self_align(d.dtheta, d.dv, d.dt, lat, duration=duration, coarse_time=60.0, gyro_model=m,
                                    gyro_tc=tc_s,
                                    gyro_bias_sigma=sigma, accel_bias_sigma=to_si(100.0, "ug"),
                                    arw=to_si(0.001, "deg/sqrt(h)"), vrw=to_si(10.0, "ug/sqrt(Hz)"), vel_noise=1e-3,
                                    kf_step=2.0)
                err = al.attitude_error(res.C_bn, dcm_from_quat(tr.q_bn[res.n_used]))
                herr[t, m].append(err[2])
                nees[t, m].append(err[2] ** 2 / res.sigma[2] ** 2)
                nav = al.navigate_after_alignment(res, d.dtheta, d.dv, d.dt, tr.pos[0], compensate_bias=True,
                                                  vertical="fixed")
                drift[t, m].append(float(np.hypot(*position_drift_m(nav)[-1, :2])))
    arrays = [{k: np.array(v) for k, v in x.items()} for x in (herr, nees, drift)]
    return GyroModelStudy(truths, models, *arrays, tc_s, duration, nav_time, seeds)


@dataclass(frozen=True)
class RealAlignment:
    """Every method on the first ``window`` s of a real record (Book §5.4.3).

    Attributes
    ----------
    window : float
        The window (s).
    results : dict
        Name -> AlignResult / SelfAlignResult.
    euler : dict
        Name -> (3,) final [pitch, roll, yaw] (rad).
    spread_inertial : (3,) max - min over the inertial-family methods (rad).
    spread_all : (3,) max - min over all methods (rad).
    windows : dict
        (start, stop) -> yaw (rad) of each method on sub-windows.
    """

    window: float
    results: dict
    euler: dict
    spread_inertial: np.ndarray
    spread_all: np.ndarray
    windows: dict

    def table(self) -> str:
        """One row per method: pitch, roll, yaw (deg).

        Returns
        -------
        str
            The text.
        """
        lines = [f"{'method':>22} {'pitch (deg)':>12} {'roll (deg)':>11} {'yaw (deg)':>10}"]
        for k, e in self.euler.items():
            p, r, y = from_si(e, "deg")
            lines.append(f"{k:>22} {p:12.4f} {r:11.4f} {y:10.3f}")
        return "\n".join(lines)

    def summary(self) -> str:
        """The same as :meth:`table`.

        Returns
        -------
        str
            The text.
        """
        return self.table()


INERTIAL_FAMILY = ("inertial two-point", "inertial wahba", "self-align (kalman)")


def real_record_alignment(record, window: float = 300.0, *, sub_windows=((0.0, 150.0), (150.0, 300.0),
                          (0.0, 200.0), (100.0, 300.0)), vel_noise: float = 0.01) -> RealAlignment:
    """Static, sway-compensated, inertial-frame (two-point, Wahba) and self-alignment (inertial + Kalman)
    on the first ``window`` s of ``record`` (an :class:`fogbook.data.ImuRecord`), and the yaw of each
    method on ``sub_windows`` (stability under window choice). The Kalman stage uses an RLG-like
    noise model (ARW 0.005 deg/sqrt(h), VRW 50 ug/sqrt(Hz), gyro bias 0.05 deg/h, accel bias 300 ug)
    and zero-velocity noise ``vel_noise`` m/s for the disturbances.

    Parameters
    ----------
    record : fogbook.data.ImuRecord
        The record.
    window : float
        Seconds aligned over.
    sub_windows : sequence of (float, float)
        (start, stop) sub-windows (s).
    vel_noise : float
        Zero-velocity noise (m/s).

    Returns
    -------
    RealAlignment
        Each method's attitude and the spreads.
    """
    window = check_positive(window, "window")
    n = int(round(window / record.dt))
    th, dv, dt, lat = record.dtheta[:n], record.dv[:n], record.dt, record.lat
    opts = dict(arw=to_si(0.005, "deg/sqrt(h)"), vrw=to_si(50.0, "ug/sqrt(Hz)"), gyro_bias_sigma=to_si(0.05, "deg/h"),
                accel_bias_sigma=to_si(300.0, "ug"), vel_noise=vel_noise)
    res = {
        "static": al.static_align(th, dv, dt, lat, check_motion=False),
        "sway-compensated": al.sway_compensated_align(th, dv, dt, lat, check_heading=False),   # compared below
        "inertial two-point": al.inertial_frame_align(th, dv, dt, lat, h=record.h, fit="two-point"),
        "inertial wahba": al.inertial_frame_align(th, dv, dt, lat, h=record.h, fit="wahba"),
        "self-align (kalman)": al.self_align(th, dv, dt, lat, h=record.h, **opts),
    }
    eul = {k: np.asarray(r.euler) for k, r in res.items()}
    fam = np.array([eul[k] for k in INERTIAL_FAMILY])
    allm = np.array(list(eul.values()))
    wins = {}
    for a, b in sub_windows:
        sl = slice(int(round(a / dt)), int(round(b / dt)))
        wins[a, b] = {"static": al.static_align(record.dtheta[sl], record.dv[sl], dt, lat, check_motion=False).yaw,
                      "inertial wahba": al.inertial_frame_align(record.dtheta[sl], record.dv[sl], dt, lat,
                                                                h=record.h, fit="wahba").yaw}
    return RealAlignment(window, res, eul, fam.max(0) - fam.min(0), allm.max(0) - allm.min(0), wins)


def free_inertial(record, alignment: al.SelfAlignResult, *, compensate_bias: bool = True,
                  vertical: str = "fixed") -> NavResult:
    """Navigate the whole rest of ``record`` from the aligned attitude (Book §5.5 hand-over).

    Parameters
    ----------
    record : fogbook.data.ImuRecord
        The record.
    alignment : fogbook.alignment.SelfAlignResult
        The alignment on its start.
    compensate_bias : bool
        Subtract the fine alignment's bias estimates.
    vertical : {"fixed", "free"}
        Vertical channel.

    Returns
    -------
    fogbook.strapdown.NavResult
        The navigation.
    """
    return al.navigate_after_alignment(alignment, record.dtheta, record.dv, record.dt,
                                       np.array([record.lat, record.lon, record.h]), compensate_bias=compensate_bias,
                                       vertical=vertical)


def position_drift_m(nav: NavResult) -> np.ndarray:
    """(m+1, 3) east, north, up displacement (m) of a navigation from its first node.

    Parameters
    ----------
    nav : fogbook.strapdown.NavResult
        The navigation.

    Returns
    -------
    numpy.ndarray
        The displacement (m).
    """
    return position_error_m(nav.pos, np.broadcast_to(nav.pos[0], nav.pos.shape))


def velocity_disturbances(nav: NavResult, *, smooth_s: float = 10.0, threshold: float = 0.008) -> np.ndarray:
    """Start times of episodes where the horizontal velocity departs from its moving average.

    Knocks and movements of a parked vehicle seen in free-inertial navigation (a drive-off shows as a departure
    that does not come back).

    Parameters
    ----------
    nav : fogbook.strapdown.NavResult
        The navigation.
    smooth_s : float
        Moving-average length (s).
    threshold : float
        Departure that counts (m/s).

    Returns
    -------
    numpy.ndarray
        Start times (s, rounded down to 10 s).

    Raises
    ------
    ValueError
        If the navigation is shorter than twice ``smooth_s``.
    """
    smooth_s = check_positive(smooth_s, "smooth_s")
    threshold = check_positive(threshold, "threshold")
    dt = float(nav.t[1] - nav.t[0])
    k = max(1, int(round(smooth_s / dt)))
    v = nav.vel_n[:, :2]
    if v.shape[0] <= 2 * k:
        raise ValueError(f"the navigation is shorter than twice smooth_s = {smooth_s} s")
    mean = np.stack([np.convolve(v[:, i], np.ones(k) / k, mode="same") for i in range(2)], axis=1)
    dev = np.hypot(*(v - mean).T)
    dev[:k] = dev[-k:] = 0.0
    return np.unique(np.floor(nav.t[dev > threshold] / 10.0) * 10.0)


# ----------------------------------------------------------------------------------- moving base (§5.4.1, §5.5)
#: fogbook's 6-DOF moored-ship test motion (Book §5.4.1 reading): pitch/roll/yaw sway of 4/6/2 deg at
#: 8/10/12 s, sway/surge/heave of the hull's rotation centre of 0.3/0.4/0.5 m at 9/11/7 s, and an IMU
#: mounted 2.7 m from that centre (1 m starboard, 2 m forward, 1.5 m up)
SHIP_6DOF = {"amplitude_deg": (4.0, 6.0, 2.0), "period": (8.0, 10.0, 12.0), "phase": (0.3, 1.0, 2.0),
             "linear_amplitude": (0.3, 0.4, 0.5), "linear_period": (9.0, 11.0, 7.0), "linear_phase": (0.5, 1.5, 2.5),
             "lever_arm": (1.0, 2.0, 1.5)}

#: the coarse vectors robust to periodic linear motion (:func:`fogbook.alignment.inertial_frame_align`)
ROBUST_COARSE = {"fit": "wahba", "observation": "position", "offset": True, "lowpass": 10.0}

#: coarse variants compared on the moving base: the book's vectors (two-point, Wahba) and the robust options
COARSE_VARIANTS = {
    "velocity two-point (present)": {"fit": "two-point"},
    "velocity Wahba (present)": {"fit": "wahba"},
    "velocity + offset": {"fit": "wahba", "offset": True},
    "velocity + offset + low-pass": {"fit": "wahba", "offset": True, "lowpass": 10.0},
    "position + offset": {"fit": "wahba", "observation": "position", "offset": True},
    "position + offset + low-pass": dict(ROBUST_COARSE),
    "position + offset + low-pass + lever arm": dict(ROBUST_COARSE, lever_arm="given"),
}


def six_dof_ship(duration: float, fs: float, *, lat: float = 34.0 * DEG, euler0=(0.01, -0.02, 0.7),
                 linear: float = 1.0, lever: bool = True, rng=None, **overrides):
    """The 6-DOF moored ship :data:`SHIP_6DOF` as a :class:`fogbook.sim.MotionTruth` (exact truth).

    ``linear`` scales the sway/surge/heave amplitudes (0: angular sway only); ``lever=False`` puts the IMU
    at the rotation centre. ``rng`` (a seed) draws other periods (6–14 s) and phases for the angular and
    the linear motion, amplitudes unchanged: a different sea for comparisons across motions. ``overrides``
    replace entries of :data:`SHIP_6DOF` (e.g. ``linear_amplitude=(0.05, 0, 0)``).

    Parameters
    ----------
    duration : float
        Length (s).
    fs : float
        IMU rate (Hz).
    lat : float
        Latitude (rad).
    euler0 : (3,) array_like
        Mean attitude (rad).
    linear : float
        Scale of the ship's linear motion (0: angular sway only).
    lever : bool
        Put the IMU off the rotation centre (False: at it).
    rng : int, optional
        Seed of another sea.
    **overrides
        Entries of :data:`SHIP_6DOF` to replace.

    Returns
    -------
    fogbook.sim.MotionTruth
        The exact motion.
    """
    spec = dict(SHIP_6DOF, **overrides)
    if rng is not None:
        gen = np.random.default_rng(rng)
        spec.update(period=tuple(gen.uniform(6.0, 14.0, 3)), phase=tuple(gen.uniform(0, 2 * np.pi, 3)),
                    linear_period=tuple(gen.uniform(6.0, 14.0, 3)), linear_phase=tuple(gen.uniform(0, 2 * np.pi, 3)))
    return moored_ship(duration, fs, lat, euler0=euler0,
                       amplitude=to_si(np.asarray(spec["amplitude_deg"], float), "deg"),
                       period=spec["period"], phase=spec["phase"],
                       linear_amplitude=linear * np.asarray(spec["linear_amplitude"], float),
                       linear_period=spec["linear_period"], linear_phase=spec["linear_phase"],
                       lever_arm=np.asarray(spec["lever_arm"], float) if lever else np.zeros(3))


def _coarse(name_opts: dict, dtheta, dv, dt, lat, lever_arm, T):
    opts = dict(name_opts)
    if opts.get("lever_arm") == "given":
        opts["lever_arm"] = lever_arm
    return al.inertial_frame_align(dtheta, dv, dt, lat, history_step=T, min_time=min(T, 40.0), **opts)


@dataclass(frozen=True)
class CoarseMotionStudy:
    """Coarse-alignment errors on noise-free 6-DOF moored-ship motions (Book §5.4.1).

    Attributes
    ----------
    durations : numpy.ndarray
        Windows (s).
    variants : tuple of str
        Keys of :data:`COARSE_VARIANTS`.
    errors : (runs, variants, durations, 3) attitude errors phi (rad).
    seeds : tuple
        The sea of each run (:func:`six_dof_ship` ``rng``; None: the fixed motion).
    """

    durations: np.ndarray
    variants: tuple
    errors: np.ndarray
    seeds: tuple

    def rms_heading(self) -> np.ndarray:
        """(variants, durations) RMS ``|phi_U|`` over the runs (rad).

        Returns
        -------
        numpy.ndarray
            The RMS.
        """
        return np.sqrt(np.mean(self.errors[..., 2] ** 2, axis=0))

    def table(self) -> str:
        """RMS heading error (arcsec) per variant and window.

        Returns
        -------
        str
            The text.
        """
        r = from_si(self.rms_heading(), "arcsec")
        head = f"{'coarse vectors':>42} " + " ".join(f"{f'{T:.0f} s':>10}" for T in self.durations)
        return "\n".join([head] + [f"{v:>42} " + " ".join(f"{x:10.1f}" for x in r[i])
                                   for i, v in enumerate(self.variants)])

    def summary(self) -> str:
        """A heading line and :meth:`table`.

        Returns
        -------
        str
            The text.
        """
        return "RMS heading error (arcsec)\n" + self.table()


def coarse_motion_study(seeds, durations=(60.0, 120.0, 300.0), *, fs: float = 25.0, lat: float = 34.0 * DEG,
                        variants=tuple(COARSE_VARIANTS), linear: float = 1.0, lever: bool = True) -> CoarseMotionStudy:
    """Each coarse variant on the first T s of noise-free :func:`six_dof_ship` records, one sea per seed.

    Random periods and phases per seed; error against the exact truth at T.

    Parameters
    ----------
    seeds : sequence of int
        One sea per seed.
    durations : sequence of float
        Windows (s).
    fs : float
        IMU rate (Hz).
    lat : float
        Latitude (rad).
    variants : sequence of str
        Keys of :data:`COARSE_VARIANTS`.
    linear : float
        Scale of the ship's linear motion (0: angular sway only).
    lever : bool
        Put the IMU off the rotation centre (False: at it).

    Returns
    -------
    CoarseMotionStudy
        The errors.
    """
    seeds = check_seeds(seeds)
    durations = as_array(durations, "durations", ndim=1, min_len=1)
    errs = np.empty((len(seeds), len(variants), durations.size, 3))
    for i, s in enumerate(seeds):
        tr = six_dof_ship(float(durations.max()), fs, lat=lat, linear=linear, lever=lever, rng=s)
        r = np.asarray(SHIP_6DOF["lever_arm"], float) if lever else np.zeros(3)
        for j, name in enumerate(variants):
            for k, T in enumerate(durations):
                n = int(round(T * fs))
                res = _coarse(COARSE_VARIANTS[name], tr.dtheta[:n], tr.dv[:n], tr.dt, lat, r, float(T))
                errs[i, j, k] = al.attitude_error(res.C_bn, dcm_from_quat(tr.q_bn[int(round(res.duration / tr.dt))]))
    return CoarseMotionStudy(durations, tuple(variants), errs, seeds)


#: the FOG IMU of the moving-base ensembles: turn-on biases drawn per run (1-sigma), white noise
MOVING_IMU = {"gyro_bias_deg_h": 0.01, "accel_bias_ug": 50.0, "arw_deg_sqrt_h": 0.005, "vrw_ug_sqrt_hz": 10.0}


def _moving_imus(truth, seeds, spec: dict):
    """One IMU record per seed: biases drawn N(0, sigma) per axis from the seed, then the noise."""
    out = []
    for s in seeds:
        gen = np.random.default_rng(s)
        gb = gen.normal(0.0, spec["gyro_bias_deg_h"], 3)
        ab = gen.normal(0.0, spec["accel_bias_ug"], 3)
        imu = Imu(gyro=[FogSpec(bias_deg_h=b, arw_deg_sqrt_h=spec["arw_deg_sqrt_h"]) for b in gb],
                  accel=[AccelSpec(bias_ug=b, vrw_ug_sqrt_hz=spec["vrw_ug_sqrt_hz"]) for b in ab])
        out.append((imu.measure(truth, rng=gen), gb, ab))
    return out


def _filter_options(spec: dict) -> dict:
    """The fine filter's sensor model: exactly the simulated one (biases' 1-sigma, ARW, VRW)."""
    return dict(gyro_bias_sigma=to_si(spec["gyro_bias_deg_h"], "deg/h"),
                accel_bias_sigma=to_si(spec["accel_bias_ug"], "ug"), arw=to_si(spec["arw_deg_sqrt_h"], "deg/sqrt(h)"),
                vrw=to_si(spec["vrw_ug_sqrt_hz"], "ug/sqrt(Hz)"))


METHODS_MOVING = ("present", "robust")


def _align_batch(datas, dt, lat, method: str, *, coarse_time: float, duration: float, spec: dict,
                 lever_arm: str | None, vel_noise: float | None):
    """Self-align each record with ``method``: "present" is :func:`fogbook.alignment.self_align`'s default
    (inertial-frame Wahba on velocity vectors, 12-state filter with white velocity noise); "robust" the
    moving-base options (position vectors with offset and low-pass, lever arm, oscillator disturbance)."""
    check_choice(method, "method", METHODS_MOVING)
    Nc = int(round(coarse_time / dt))
    Nc -= Nc % 2
    N = int(round(duration / dt))
    Nf = (N - Nc) - (N - Nc) % 2
    opts = _filter_options(spec)
    coarse, dists = [], []
    for d in datas:
        th, v = d.dtheta[:Nc], d.dv[:Nc]
        if method == "present":
            coarse.append(al.inertial_frame_align(th, v, dt, lat, fit="wahba", history_step=coarse_time))
        else:
            c = al.inertial_frame_align(th, v, dt, lat, history_step=coarse_time, **ROBUST_COARSE)
            coarse.append(c)
            dists.append(al.estimate_velocity_disturbance(th, v, dt, lat, c.C_bn))
    th = np.stack([d.dtheta[Nc:Nc + Nf] for d in datas])
    dv = np.stack([d.dv[Nc:Nc + Nf] for d in datas])
    C0 = np.stack([c.C_bn for c in coarse])
    if method == "present":
        fine = al.fine_align_batch(th, dv, dt, lat, C0, t0=Nc * dt, vel_noise=0.01 if vel_noise is None else vel_noise,
                                   **opts)
    else:
        lev = {} if lever_arm is None else (
            {"estimate_lever_arm": True, "lever_arm_sigma": 3.0} if lever_arm == "estimate"
            else {"lever_arm": np.asarray(SHIP_6DOF["lever_arm"], float)})
        fine = al.fine_align_batch(th, dv, dt, lat, C0, t0=Nc * dt, vel_noise=1e-3 if vel_noise is None else vel_noise,
                                   disturbance=dists, **lev, **opts)
    out = []
    for c, f in zip(coarse, fine):
        n_used = Nc + int(round((f.t[-1] - f.t[0]) / dt))
        out.append(al.SelfAlignResult(f.C_bn, float(f.t[-1]), n_used, c, f, f.attitude_sigma, f.gyro_bias,
                                      f.accel_bias))
    return out


@dataclass(frozen=True)
class MovingBaseEnsemble:
    """Self-alignments of a biased, noisy FOG IMU on the 6-DOF moored ship, one per seed (Book §5.3, §5.4.1).

    Attributes
    ----------
    seeds : tuple of int
        The seeds.
    method : str
        "present" or "robust".
    linear : float
        Scale of the linear motion (0: angular sway only).
    err : (runs, 3) true phi at the end (rad).
    sigma : (runs, 3) the filter's own 1-sigma (rad).
    coarse_err : (runs, 3) phi of the coarse stage (rad).
    results : tuple of fogbook.alignment.SelfAlignResult
        The alignments.
    duration : float
        Alignment time (s).
    """

    seeds: tuple
    method: str
    linear: float
    err: np.ndarray
    sigma: np.ndarray
    coarse_err: np.ndarray
    results: tuple
    duration: float

    def nees(self, axis: int = 2) -> np.ndarray:
        """(runs,) (phi / sigma)^2 of one axis.

        Parameters
        ----------
        axis : int
            0, 1, 2 for E, N, U (default heading).

        Returns
        -------
        numpy.ndarray
            The NEES.
        """
        return (self.err[:, axis] / self.sigma[:, axis]) ** 2

    def attitude_nees(self) -> np.ndarray:
        """(runs,) phi' P_phi^-1 phi / 3 with the filter's full 3x3 attitude covariance (mean 1 when consistent).

        Returns
        -------
        numpy.ndarray
            The NEES.
        """
        P = np.stack([r.fine.P[:3, :3] for r in self.results])
        return np.einsum("ri,ri->r", self.err, np.linalg.solve(P, self.err[..., None])[..., 0]) / 3.0

    def summary(self) -> str:
        """RMS phi_U, mean sigma_U and mean NEES.

        Returns
        -------
        str
            The text.
        """
        e = from_si(self.err[:, 2], "arcsec")
        return (f"{self.method}, linear x{self.linear:g}: RMS phi_U {np.sqrt(np.mean(e**2)):.0f} arcsec, mean sigma_U "
                f"{from_si(self.sigma[:, 2].mean(), 'arcsec'):.0f} arcsec, mean NEES {self.nees().mean():.2f}")


def moving_base_ensemble(seeds, *, method: str = "robust", linear: float = 1.0, lever: bool = True,
                         duration: float = 480.0, coarse_time: float | None = None, fs: float = 25.0,
                         lat: float = 34.0 * DEG, imu: dict | None = None, lever_arm: str | None = "estimate",
                         vel_noise: float | None = None) -> MovingBaseEnsemble:
    """Self-alignment on :func:`six_dof_ship` (the fixed sea; ``linear``/``lever`` as there), one run per seed:
    each seed draws the IMU's turn-on biases (1-sigma of :data:`MOVING_IMU` or ``imu``) and its noise.

    ``method="present"``: the book's inertial-frame vectors (velocity, Wahba) over ``coarse_time`` (default
    60 s) and the 12-state filter with white velocity noise (``vel_noise`` default 0.01 m/s, fine_align's);
    ``"robust"``: position vectors with offset and 10-s low-pass over ``coarse_time`` (default 120 s), the
    disturbance estimated from the coarse window, ``lever_arm`` "estimate" (filter states), "given" or None,
    ``vel_noise`` default 1e-3 m/s. Both filters get the simulated sensor model.

    Parameters
    ----------
    seeds : sequence of int
        One run per seed.
    method : {"present", "robust"}
        See above.
    linear : float
        Scale of the ship's linear motion (0: angular sway only).
    lever : bool
        Put the IMU off the rotation centre (False: at it).
    duration : float
        Alignment time (s).
    coarse_time : float, optional
        Coarse stage (s); default by method.
    fs : float
        IMU rate (Hz).
    lat : float
        Latitude (rad).
    imu : dict, optional
        Sensor 1-sigmas instead of :data:`MOVING_IMU`.
    lever_arm : {"estimate", "given"} or None
        Lever-arm handling of the robust method.
    vel_noise : float, optional
        Zero-velocity noise (m/s); default by method.

    Returns
    -------
    MovingBaseEnsemble
        The alignments and their errors.
    """
    seeds = check_seeds(seeds)
    spec = dict(MOVING_IMU, **(imu or {}))
    if coarse_time is None:
        coarse_time = 60.0 if method == "present" else 120.0
    truth = six_dof_ship(duration, fs, lat=lat, linear=linear, lever=lever)
    datas = [d for d, _, _ in _moving_imus(truth, seeds, spec)]
    res = _align_batch(datas, truth.dt, lat, method, coarse_time=coarse_time, duration=duration, spec=spec,
                       lever_arm=lever_arm, vel_noise=vel_noise)
    err = np.array([al.attitude_error(r.C_bn, dcm_from_quat(truth.q_bn[r.n_used])) for r in res])
    sig = np.array([r.sigma for r in res])
    ce = np.array([al.attitude_error(r.coarse.C_bn, dcm_from_quat(truth.q_bn[int(round(r.coarse.duration / truth.dt))]))
                   for r in res])
    return MovingBaseEnsemble(seeds, method, float(linear), err, sig, ce, tuple(res), float(duration))


def _position_sigma_m(P: np.ndarray, lat: float, h: float) -> np.ndarray:
    """(..., 2) east and north 1-sigma (m) from 15-state covariances (..., 15, 15)."""
    r_m, r_n = earth.radii(lat)
    return np.stack([np.sqrt(P[..., 7, 7]) * (r_n + h) * np.cos(lat), np.sqrt(P[..., 6, 6]) * (r_m + h)], axis=-1)


def predicted_navigation_covariance(result: al.SelfAlignResult, spec: dict, duration: float, step: float,
                                    lat: float, h: float = 0.0, *, cross_terms: bool = True):
    """The phi-angle model's covariance of free navigation after a self-alignment (Book §5.5 hand-over).

    P0 = the alignment's covariance (:meth:`fogbook.alignment.SelfAlignResult.nav_covariance`, position known), or
    only its diagonal, propagated at rest with the alignment's attitude (:func:`fogbook.ins_errors.error_dynamics`,
    vertical channel held) and the IMU's white noise.

    Parameters
    ----------
    result : fogbook.alignment.SelfAlignResult
        The alignment.
    spec : dict
        The IMU's noise (as :data:`MOVING_IMU`).
    duration : float
        Time span (s).
    step : float
        Propagation step (s).
    lat : float
        Latitude (rad).
    h : float
        Height (m).
    cross_terms : bool
        Keep the covariance's cross terms (False: its diagonal only).

    Returns
    -------
    t : (k+1,) numpy.ndarray
        0, step, ... (s).
    P : (k+1, 15, 15) numpy.ndarray
        The covariances.
    """
    P0 = result.nav_covariance()
    if not cross_terms:
        P0 = np.diag(np.diag(P0))
    dv_up = STATE.index("dv_U")
    P0[dv_up, :], P0[:, dv_up] = 0.0, 0.0
    g = float(earth.normal_gravity(lat, h))
    F = error_dynamics(lat, h, np.zeros(3), np.array([0.0, 0.0, g]), result.C_bn, vertical="fixed")
    G = noise_input(result.C_bn, vertical="fixed")
    Qc = noise_psd(to_si(spec["arw_deg_sqrt_h"], "deg/sqrt(h)"), to_si(spec["vrw_ug_sqrt_hz"], "ug/sqrt(Hz)"))
    Phi, Qd = discretize(F, G, Qc, step)
    k = int(round(duration / step))
    return step * np.arange(k + 1), propagate_covariance(Phi, Qd, P0, k)


@dataclass(frozen=True)
class HandOverStudy:
    """Free and GNSS-aided navigation after a self-alignment on the 6-DOF moored ship (Book §5.5).

    Attributes
    ----------
    seeds : tuple of int
        The seeds.
    t : (k,) times since the hand-over (s).
    pos_err : (runs, k, 2) east/north error of free navigation (m).
    sigma : (runs, k, 2) the phi-angle model's 1-sigma from the alignment covariance (m).
    sigma_diag : (runs, k, 2) the same from its diagonal only (cross terms dropped).
    align_err, align_sigma : (runs, 3) attitude error and 1-sigma at the hand-over (rad).
    t_fix : (f,) GNSS fix times since the hand-over (s).
    gnss_pos_err : (runs, f, 2) east/north error of the INS/GNSS solution (m).
    gnss_att_err, gnss_att_sigma : (runs, f, 3) its attitude error and the filter's 1-sigma (rad) with P0 = the
        alignment covariance.
    gnss_att_err_default, gnss_att_sigma_default : the same with the filter's default diagonal P0.
    """

    seeds: tuple
    t: np.ndarray
    pos_err: np.ndarray
    sigma: np.ndarray
    sigma_diag: np.ndarray
    align_err: np.ndarray
    align_sigma: np.ndarray
    t_fix: np.ndarray
    gnss_pos_err: np.ndarray
    gnss_att_err: np.ndarray
    gnss_att_sigma: np.ndarray
    gnss_att_err_default: np.ndarray
    gnss_att_sigma_default: np.ndarray

    def index(self, t: float) -> int:
        """Index of the sample time nearest ``t`` (s since the hand-over).

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        int
            The index.
        """
        return int(np.argmin(np.abs(self.t - t)))

    def nees(self, t: float, *, cross_terms: bool = True) -> np.ndarray:
        """(runs,) horizontal NEES / 2 at time t: (e_E/sigma_E)^2 + (e_N/sigma_N)^2 over 2 (mean 1 if consistent).

        Parameters
        ----------
        t : float
            Time since the hand-over (s).
        cross_terms : bool
            Use the sigma with the cross terms (False: the diagonal-only one).

        Returns
        -------
        numpy.ndarray
            The NEES.
        """
        i = self.index(t)
        s = self.sigma if cross_terms else self.sigma_diag
        return np.mean((self.pos_err[:, i] / s[:, i]) ** 2, axis=1)

    def summary(self) -> str:
        """RMS horizontal errors at the end against the prediction, free and GNSS-aided.

        Returns
        -------
        str
            The text.
        """
        i = -1
        rms = np.sqrt(np.mean(np.sum(self.pos_err[:, i] ** 2, axis=1)))
        pred = np.sqrt(np.mean(np.sum(self.sigma[:, i] ** 2, axis=1)))
        return (f"{len(self.seeds)} runs: horizontal error after {self.t[i]:.0f} s RMS {rms:.0f} m, predicted "
                f"{pred:.0f} m; INS/GNSS RMS {np.sqrt(np.mean(np.sum(self.gnss_pos_err[:, -1] ** 2, axis=1))):.1f} m")


def navigation_after_self_alignment(seeds, *, nav_time: float = 3600.0, align_time: float = 480.0,
                                    coarse_time: float = 120.0, fs: float = 10.0, lat: float = 34.0 * DEG,
                                    step: float = 60.0, imu: dict | None = None, gnss_rate: float = 1.0,
                                    gnss_sigma_m: float = 1.5, gnss_time: float = 300.0,
                                    gnss_runs: int = 12) -> HandOverStudy:
    """Self-align on :func:`six_dof_ship` (robust options, :func:`moving_base_ensemble`), then hand over
    (Book §5.5): attitude, the filter's velocity and bias estimates start (a) free-inertial navigation
    (:func:`fogbook.strapdown.navigate`, vertical channel held) for ``nav_time`` s, compared every ``step``
    s with the phi-angle model's prediction from the alignment covariance
    (:func:`predicted_navigation_covariance`, with and without its cross terms), and (b) loosely coupled
    INS/GNSS (:func:`fogbook.integration.loosely_coupled_batch`, position fixes at ``gnss_rate`` Hz of
    ``gnss_sigma_m`` m) for ``gnss_time`` s on the first ``gnss_runs`` seeds, with P0 = the alignment
    covariance and with the filter's default diagonal P0 (attitude 1-sigma 21, 21, 206 arcsec). The
    ship stays moored throughout. (The integration filter linearises with the mean specific force
    between fixes: on the heaving ship keep fixes at about 1 Hz, shorter than the sea's periods.)

    Parameters
    ----------
    seeds : sequence of int
        One run per seed.
    nav_time : float
        Free-inertial time (s).
    align_time : float
        Alignment time (s).
    coarse_time : float
        Coarse stage (s).
    fs : float
        IMU rate (Hz).
    lat : float
        Latitude (rad).
    step : float
        Comparison step (s).
    imu : dict, optional
        Sensor 1-sigmas instead of :data:`MOVING_IMU`.
    gnss_rate : float
        Fix rate (Hz).
    gnss_sigma_m : float
        Fix noise (m).
    gnss_time : float
        INS/GNSS time (s).
    gnss_runs : int
        Runs with GNSS.

    Returns
    -------
    HandOverStudy
        Free and aided errors with their predictions.
    """
    seeds = check_seeds(seeds)
    spec = dict(MOVING_IMU, **(imu or {}))
    truth = six_dof_ship(align_time + nav_time, fs, lat=lat)
    dt = truth.dt
    draws = _moving_imus(truth, seeds, spec)
    datas = [d for d, _, _ in draws]
    res = _align_batch(datas, dt, lat, "robust", coarse_time=coarse_time, duration=align_time, spec=spec,
                       lever_arm="estimate", vel_noise=None)
    n0 = res[0].n_used
    if any(r.n_used != n0 for r in res):
        raise RuntimeError("the alignments of one batch must end at the same sample")
    N = (truth.n - n0) - (truth.n - n0) % 2
    th = np.stack([d.dtheta[n0:n0 + N] - r.gyro_bias * dt for d, r in zip(datas, res)])
    dv = np.stack([d.dv[n0:n0 + N] - r.accel_bias * dt for d, r in zip(datas, res)])
    q0 = np.stack([r.q_bn for r in res])
    v0 = np.stack([r.fine.velocity[-1] for r in res])
    p0 = truth.pos[n0]
    nav = navigate(th, dv, dt, att0=q0, vel0=v0, pos0=p0, vertical="fixed", t0=res[0].t_end)
    k_step = int(round(step / (2 * dt)))
    idx = np.arange(0, nav.t.size, k_step)
    t = nav.t[idx] - nav.t[0]
    err = np.stack([position_error_m(nav.pos[i, idx], truth.pos[n0 + 2 * idx])[:, :2] for i in range(len(seeds))])
    h = float(p0[2])
    sig, sig_d = [], []
    for r in res:
        for cross, out in ((True, sig), (False, sig_d)):
            tp, P = predicted_navigation_covariance(r, spec, float(t[-1]), step, lat, h, cross_terms=cross)
            out.append(_position_sigma_m(P, lat, h)[: t.size])
    C_true0 = dcm_from_quat(truth.q_bn[n0])
    a_err = np.array([al.attitude_error(r.C_bn, C_true0) for r in res])
    a_sig = np.array([r.sigma for r in res])
    # (b) INS/GNSS from the same hand-over
    r_m, r_n = earth.radii(lat)
    pos_sigma = (gnss_sigma_m / (r_m + h), gnss_sigma_m / ((r_n + h) * np.cos(lat)), gnss_sigma_m)
    rx = GnssReceiver(rate_hz=gnss_rate, pos_sigma_m=(gnss_sigma_m,) * 3)
    gnss_runs = min(check_int(gnss_runs, "gnss_runs", minimum=1), len(seeds))
    n_gnss = int(round(check_positive(gnss_time, "gnss_time") / dt))
    n_gnss -= n_gnss % 2
    fixes = [rx.measure(truth, rng=np.random.default_rng(s + 7919)) for s in seeds[:gnss_runs]]
    imus = [type("Inc", (), {"dtheta": th[i, :n_gnss], "dv": dv[i, :n_gnss], "dt": dt})() for i in range(gnss_runs)]
    cfg = IntegrationConfig(measure="pos", arw=to_si(spec["arw_deg_sqrt_h"], "deg/sqrt(h)"),
                            vrw=to_si(spec["vrw_ug_sqrt_hz"], "ug/sqrt(Hz)"), pos_noise=(gnss_sigma_m,) * 3,
                            vertical="fixed", gyro_sigma=to_si(spec["gyro_bias_deg_h"], "deg/h"),
                            accel_sigma=to_si(spec["accel_bias_ug"], "ug"), vel_sigma=0.05, pos_sigma=gnss_sigma_m)
    P0 = np.stack([r.nav_covariance(pos_sigma) for r in res])
    dvu = STATE.index("dv_U")
    P0[:, dvu, :], P0[:, :, dvu] = 0.0, 0.0
    P0[:, dvu, dvu] = 1e-6                       # the vertical channel is held: its velocity error is not used
    runs = {}
    for key, p_init in (("alignment", P0), ("default", None)):
        runs[key] = loosely_coupled_batch(imus, fixes, q0[:gnss_runs], v0[:gnss_runs], p0, cfg, t0=res[0].t_end,
                                          P0=None if p_init is None else p_init[:gnss_runs])
    out = {}
    for key, rr in runs.items():
        t_fix = rr[0].t_fix
        kk = np.round((t_fix - res[0].t_end) / (2 * dt)).astype(int)
        pe, ae, asg = [], [], []
        for i, r in enumerate(rr):
            pe.append(position_error_m(r.nav.pos[kk], truth.pos[n0 + 2 * kk])[:, :2])
            C_true = dcm_from_quat(truth.q_bn[n0 + 2 * kk])
            ae.append(al.attitude_error(dcm_from_quat(r.nav.q_bn[kk]), C_true))
            asg.append(r.std[:, STATE.phi])
        out[key] = (t_fix - res[0].t_end, np.array(pe), np.array(ae), np.array(asg))
    return HandOverStudy(seeds, t, err, np.array(sig), np.array(sig_d), a_err, a_sig, out["alignment"][0],
                         out["alignment"][1], out["alignment"][2], out["alignment"][3], out["default"][2],
                         out["default"][3])
