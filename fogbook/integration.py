"""Loosely coupled INS/GNSS integration with a closed-loop error-state Kalman filter
(Book §3.4 integrated navigation, the SINS/GPS filters of §6.4).

The INS (:func:`fogbook.strapdown.navigate`) runs on the IMU increments; at every GNSS fix
the 15-state phi-angle error model (:mod:`fogbook.ins_errors`) is discretised over the
interval since the previous fix (Van Loan) and a :class:`fogbook.filters.LinearKF` is
updated with

    z_pos = p_INS - p_GNSS = [dL, dlambda, dh] + v_p      (rad, rad, m)
    z_vel = v_INS - v_GNSS = dv + v_v                     (m/s)

(either or both; fixes of an outage are NaN, so the filter only predicts). The estimate is fed
back at once (closed loop) and the error state is reset to zero::

    C_bn <- (I + [phi x]) C_bn,   v <- v - dv,   p <- p - dp,
    eps_hat += eps,  nabla_hat += nabla   (subtracted from later increments; for a first-order
    Markov error model the compensation then decays as exp(-dt/T_c) between fixes, as the error does)

so the INS errors stay small and the linear error model stays valid however long the run.

Open loop, large errors (Book §6.4.1, the filters of §6.5.3): :func:`open_loop_batch` leaves R INS solutions
free-running and estimates their errors from the GNSS differences, all runs at once — a linear Kalman filter on
the linear model, or the CDKF / strong-tracking CDKF (:func:`fogbook.filters.run_cdkf_batch`) on the nonlinear
phi-angle model of :func:`nonlinear_error_transition`, whose (I - exp([phi x])) f_n term the linear model only
approximates to first order.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import earth
from .earth import check_angles_rad
from .filters import LinearKF, check_covariance, run_cdkf_batch
from .ins_errors import STATE, SensorErrorModel, discretize, error_dynamics, noise_input, noise_psd
from .rotation import dcm_from_quat, quat_from_euler, quat_from_rotvec, quat_multiply, quat_rotate
from .strapdown import NavErrors, NavResult, nav_errors, navigate
from .validate import as_array, check_choice, check_int, check_nonnegative, check_positive

__all__ = ["IntegrationConfig", "IntegrationResult", "loosely_coupled", "loosely_coupled_batch",
           "nonlinear_error_transition", "OpenLoopRun", "open_loop_batch"]

_MEASURE = ("pos", "vel", "posvel")


@dataclass(frozen=True)
class IntegrationConfig:
    """Filter tuning of :func:`loosely_coupled` (SI units).

    Attributes
    ----------
    measure : {"pos", "vel", "posvel"}
        GNSS quantities used.
    arw, vrw : float
        White gyro / accelerometer noise densities (rad/sqrt(s), m/s/sqrt(s)).
    gyro_drive, accel_drive : float
        Driving-noise densities of the bias states (see :func:`fogbook.ins_errors.noise_psd`); zero for random
        constants.
    sensors : fogbook.ins_errors.SensorErrorModel
        Models of the bias states (random constant, Markov, random walk; Book §3.4).
    att_sigma : (3,) tuple
        Initial attitude sigma [E, N, U] (rad).
    vel_sigma, pos_sigma : float
        Initial velocity (m/s) and position (m) sigmas.
    gyro_sigma, accel_sigma : float
        Initial gyro-bias (rad/s) and accelerometer-bias (m/s^2) sigmas.
    pos_noise, vel_noise : (3,) tuple
        ENU measurement sigmas (m, m/s) used in R.
    n_samples : int
        IMU samples per INS cycle.
    vertical : {"free", "fixed"}
        Vertical channel (see :func:`fogbook.strapdown.navigate`).

    Raises
    ------
    ValueError
        If a sigma or noise density is negative.
    TypeError
        If ``sensors`` is not a SensorErrorModel.
    """

    measure: str = "pos"
    arw: float = 0.0
    vrw: float = 0.0
    gyro_drive: float = 0.0
    accel_drive: float = 0.0
    sensors: SensorErrorModel = field(default_factory=SensorErrorModel)
    att_sigma: tuple = (1e-4, 1e-4, 1e-3)
    vel_sigma: float = 0.1
    pos_sigma: float = 5.0
    gyro_sigma: float = 1e-7
    accel_sigma: float = 1e-3
    pos_noise: tuple = (1.5, 1.5, 3.0)
    vel_noise: tuple = (0.05, 0.05, 0.1)
    n_samples: int = 2
    vertical: str = "free"

    def __post_init__(self) -> None:
        check_choice(self.measure, "measure", _MEASURE)
        check_choice(self.vertical, "vertical", ("free", "fixed"))
        check_int(self.n_samples, "n_samples", minimum=1)
        for name in ("arw", "vrw", "gyro_drive", "accel_drive", "vel_sigma", "pos_sigma", "gyro_sigma",
                     "accel_sigma"):
            check_nonnegative(getattr(self, name), name)
        for name in ("att_sigma", "pos_noise", "vel_noise"):
            v = as_array(getattr(self, name), name, ndim=1, shape=(3,))
            if np.any(v < 0):
                raise ValueError(f"{name} must be >= 0")
        if not isinstance(self.sensors, SensorErrorModel):
            raise TypeError(f"sensors must be a SensorErrorModel, got {type(self.sensors).__name__}")

    @classmethod
    def from_specs(cls, gyro, accel, **overrides) -> "IntegrationConfig":
        """Filter tuning whose sensor model comes from the simulator's datasheet specs.

        ``arw`` and ``vrw`` are taken as they are; a gyro Markov term (``markov_sigma``, ``markov_tc_s``) becomes a
        Markov bias state with driving density sqrt(2 sigma^2 / tau) and, without one, a rate random walk K a
        random-walk state driven by K; a non-zero constant bias sets the initial bias sigma
        (``gyro_sigma``/``accel_sigma``) to its magnitude.

        Parameters
        ----------
        gyro : fogbook.sim.FogSpec
            The gyro datasheet (read through its SI views).
        accel : fogbook.sim.AccelSpec
            The accelerometer datasheet.
        **overrides
            Any field by keyword (``measure="posvel"``, ``gyro_sigma=...`` for a deliberately wider prior, ...).

        Returns
        -------
        IntegrationConfig
            The tuning.
        """
        fields = {"arw": float(gyro.arw), "vrw": float(accel.vrw)}
        if getattr(gyro, "markov_sigma", 0.0) > 0:
            tc = float(gyro.markov_tc_s)
            fields["sensors"] = SensorErrorModel(gyro="markov", gyro_tc=tc)
            fields["gyro_drive"] = float(np.sqrt(2.0 * gyro.markov_sigma**2 / tc))
            fields["gyro_sigma"] = float(gyro.markov_sigma)
        elif getattr(gyro, "rrw", 0.0) > 0:
            fields["sensors"] = SensorErrorModel(gyro="random_walk")
            fields["gyro_drive"] = float(gyro.rrw)
        if gyro.bias != 0 and "gyro_sigma" not in fields:
            fields["gyro_sigma"] = abs(float(gyro.bias))
        if accel.bias != 0:
            fields["accel_sigma"] = abs(float(accel.bias))
        fields.update(overrides)
        return cls(**fields)


@dataclass(frozen=True)
class IntegrationResult:
    """Output of :func:`loosely_coupled`.

    Attributes
    ----------
    nav : fogbook.strapdown.NavResult
        The integrated (corrected) solution at every INS cycle.
    t_fix : (k,) fix epochs (s).
    x : (k, 15) error estimate at each fix (before the reset), in the :data:`fogbook.ins_errors.STATE` order.
    std : (k, 15) posterior standard deviations (same order).
    innov : (k, m) innovations (NaN during outages).
    nis : (k,) normalised innovation squared.
    gyro_bias, accel_bias : (k, 3) total estimated biases (body frame) after each fix.
    valid : (k,) whether the fix was used.
    """

    nav: NavResult
    t_fix: np.ndarray
    x: np.ndarray
    std: np.ndarray
    innov: np.ndarray
    nis: np.ndarray
    gyro_bias: np.ndarray
    accel_bias: np.ndarray
    valid: np.ndarray

    def errors(self, truth) -> NavErrors:
        """Errors of the integrated solution against ``truth``.

        Parameters
        ----------
        truth : fogbook.sim.MotionTruth
            The exact motion, sampled at the IMU rate.

        Returns
        -------
        fogbook.strapdown.NavErrors
            Computed minus true at the nav nodes.
        """
        return nav_errors(self.nav, truth)


def _measurement_model(measure: str, lat: float, h: float, cfg: IntegrationConfig):
    """H (m, 15) and R (m, m) for the chosen measurement at latitude ``lat``."""
    R_M, R_N = earth.radii(lat)
    pn = np.asarray(cfg.pos_noise, float)
    pos_var = np.array([(pn[1] / (R_M + h))**2, (pn[0] / ((R_N + h) * np.cos(lat)))**2, pn[2]**2])
    vel_var = np.asarray(cfg.vel_noise, float) ** 2
    rows, var = [], []
    if measure in ("pos", "posvel"):
        rows.append(np.eye(STATE.size)[STATE.dpos])
        var.append(pos_var)
    if measure in ("vel", "posvel"):
        rows.append(np.eye(STATE.size)[STATE.dv])
        var.append(vel_var)
    return np.vstack(rows), np.diag(np.concatenate(var))


def _initial_covariance(cfg: IntegrationConfig, lat: float, h: float) -> np.ndarray:
    R_M, R_N = earth.radii(lat)
    d = np.zeros(STATE.size)
    d[STATE.phi] = np.asarray(cfg.att_sigma, float)**2
    d[STATE.dv] = cfg.vel_sigma**2
    d[STATE.dpos] = [(cfg.pos_sigma / (R_M + h))**2, (cfg.pos_sigma / ((R_N + h) * np.cos(lat)))**2,
                     cfg.pos_sigma**2]
    d[STATE.eps] = cfg.gyro_sigma**2
    d[STATE.nabla] = cfg.accel_sigma**2
    return check_covariance(np.diag(d), "initial covariance (config sigmas)")


def _markov_decay(model: str, tc: float, dt: float) -> float:
    """exp(-dt / T_c) for a first-order Markov error state, 1 for a constant or random-walk one."""
    return float(np.exp(-dt / tc)) if model == "markov" else 1.0


def _fix_cycles(t_fix: np.ndarray, t0: float, T: float, m_total: int) -> tuple[np.ndarray, np.ndarray]:
    """The INS cycle of each GNSS fix and which fixes fall inside the run (cycles 1..m_total); raises
    ``ValueError`` when a fix is off a cycle boundary or the kept fixes do not increase."""
    cyc = np.rint((t_fix - t0) / T).astype(int)
    if np.any(np.abs(cyc * T - (t_fix - t0)) > 1e-6 * T):
        raise ValueError("gnss.t must fall on INS cycle boundaries (multiples of n_samples * dt after t0)")
    keep = (cyc > 0) & (cyc <= m_total)
    if not np.all(np.diff(cyc[keep]) > 0):
        raise ValueError("gnss.t must be increasing")
    return cyc, keep


def loosely_coupled(imu, gnss, att0, vel0, pos0, config: IntegrationConfig | None = None,
                    t0: float = 0.0, P0=None) -> IntegrationResult:
    """Loosely coupled INS/GNSS navigation with a 15-state error-state Kalman filter.

    Parameters
    ----------
    imu : ImuData-like
        dtheta (N, 3), dv (N, 3), dt of the IMU (the record starts at ``t0``).
    gnss : GnssData-like
        t (k,), pos (k, 3) [lat, lon, h], vel (k, 3), valid (k,); fixes at multiples of the
        INS cycle after ``t0`` (fixes outside the record are ignored). A fix is used as a
        measurement at its time stamp (receiver latency is not compensated).
    att0, vel0, pos0 : initial INS state (quaternion or Euler [pitch, roll, yaw]; ENU m/s;
        [lat, lon, h]) — e.g. from an alignment, with errors covered by the config sigmas.
    config : IntegrationConfig
    t0 : float
        Time of the first IMU node (s).
    P0 : (15, 15) initial covariance in the :data:`fogbook.ins_errors.STATE` order, optional: replaces the
        config's diagonal sigmas, e.g. a self-alignment's covariance with its cross terms
        (:meth:`fogbook.alignment.SelfAlignResult.nav_covariance`, Book §5.5); the increments are then
        expected already compensated with the alignment's bias estimates.

    Returns
    -------
    IntegrationResult

    Raises
    ------
    TypeError
        If ``config`` is not an IntegrationConfig, or ``imu`` / ``gnss`` lack a field.
    ValueError
        If ``imu.dv`` and ``imu.dtheta`` differ in shape.
    """
    cfg = IntegrationConfig() if config is None else config
    if not isinstance(cfg, IntegrationConfig):
        raise TypeError(f"config must be an IntegrationConfig, got {type(cfg).__name__}")
    for name in ("dtheta", "dv", "dt"):
        if not hasattr(imu, name):
            raise TypeError(f"imu must have dtheta, dv and dt; missing {name}")
    for name in ("t", "pos", "vel", "valid"):
        if not hasattr(gnss, name):
            raise TypeError(f"gnss must have t, pos, vel and valid (a GnssData); missing {name}")
    dtheta = as_array(imu.dtheta, "imu.dtheta", ndim=2, shape=(None, 3))
    dv = as_array(imu.dv, "imu.dv", ndim=2, shape=(None, 3))
    if dv.shape != dtheta.shape:
        raise ValueError(f"imu.dv must have the shape of imu.dtheta {dtheta.shape}, got {dv.shape}")
    dt = check_positive(imu.dt, "imu.dt")
    n = cfg.n_samples
    T = n * dt
    t_fix = as_array(gnss.t, "gnss.t", ndim=1)
    gpos = as_array(gnss.pos, "gnss.pos", shape=(t_fix.size, 3), ndim=2, finite=False)
    gvel = as_array(gnss.vel, "gnss.vel", shape=(t_fix.size, 3), ndim=2, finite=False)
    valid = np.asarray(gnss.valid, bool)
    m_total = dtheta.shape[0] // n
    cyc, keep = _fix_cycles(t_fix, t0, T, m_total)
    cyc, t_fix, gpos, gvel, valid = cyc[keep], t_fix[keep], gpos[keep], gvel[keep], valid[keep]

    att0 = as_array(att0, "att0")
    q = quat_from_euler(check_angles_rad(att0, "att0 (Euler angles)")) if att0.shape == (3,) \
        else att0 / np.linalg.norm(att0)
    v = as_array(vel0, "vel0", shape=(3,), ndim=1).copy()
    p = as_array(pos0, "pos0", shape=(3,), ndim=1).copy()
    P0 = _initial_covariance(cfg, p[0], p[2]) if P0 is None else check_covariance(P0, "P0", STATE.size)
    H, R = _measurement_model(cfg.measure, p[0], p[2], cfg)
    n_x = STATE.size
    kf = LinearKF(np.eye(n_x), H, np.zeros((n_x, n_x)), R, np.zeros(n_x), P0)
    G = noise_input()
    Qc = noise_psd(cfg.arw, cfg.vrw, cfg.gyro_drive, cfg.accel_drive)
    eps_hat, nab_hat = np.zeros(3), np.zeros(3)
    k = t_fix.size
    out = dict(x=np.zeros((k, n_x)), std=np.zeros((k, n_x)), innov=np.full((k, H.shape[0]), np.nan),
               nis=np.full(k, np.nan), gb=np.zeros((k, 3)), ab=np.zeros((k, 3)))
    qs, vs, ps = [q[None]], [v[None]], [p[None]]
    start = 0
    for j in range(k):
        i0, i1 = start * n, cyc[j] * n
        seg = navigate(dtheta[i0:i1] - eps_hat * dt, dv[i0:i1] - nab_hat * dt, dt, att0=q, vel0=v, pos0=p,
                       n_samples=n, vertical=cfg.vertical)
        seg_T = (cyc[j] - start) * T
        q, v, p = seg.q_bn[-1], seg.vel_n[-1], seg.pos[-1]
        # body-to-nav DCM and mean specific force over the interval at its mid-point (the sensor
        # errors enter through C_bn, which turns by up to ~0.1 rad per interval in a turn)
        q_mid = seg.q_bn[seg.q_bn.shape[0] // 2]
        C = dcm_from_quat(q_mid)
        f_n = quat_rotate(q_mid, dv[i0:i1].sum(axis=0) - nab_hat * seg_T) / seg_T
        F = error_dynamics(p[0], p[2], v, f_n, C, sensors=cfg.sensors, vertical=cfg.vertical)
        Phi, Qd = discretize(F, G, Qc, seg_T)
        kf.predict(Phi, Qd)
        # a first-order Markov sensor error relaxes toward zero between fixes, and so does its best
        # estimate: decaying the fed-back compensation keeps delta-eps = eps - eps_hat on the model's
        # d(delta-eps)/dt = -delta-eps / T_c (a constant model has T_c = inf: no decay)
        eps_hat = eps_hat * _markov_decay(cfg.sensors.gyro, cfg.sensors.gyro_tc, seg_T)
        nab_hat = nab_hat * _markov_decay(cfg.sensors.accel, cfg.sensors.accel_tc, seg_T)
        parts = []
        if cfg.measure in ("pos", "posvel"):
            parts.append(p - gpos[j])
        if cfg.measure in ("vel", "posvel"):
            parts.append(v - gvel[j])
        z = np.concatenate(parts)
        if not valid[j]:
            z[:] = np.nan
        Hj, Rj = _measurement_model(cfg.measure, p[0], p[2], cfg)
        kf.update(z, H=Hj, R=Rj)
        x = kf.x.copy()
        out["x"][j] = x
        out["std"][j] = np.sqrt(np.diag(kf.P))
        out["innov"][j] = kf.innov
        out["nis"][j] = kf.nis
        # feedback: correct the INS and the sensor compensation, reset the error state
        q = quat_multiply(quat_from_rotvec(x[STATE.phi]), q)
        q = q / np.linalg.norm(q)
        v = v - x[STATE.dv]
        p = p - x[STATE.dpos]
        eps_hat = eps_hat + x[STATE.eps]
        nab_hat = nab_hat + x[STATE.nabla]
        kf.x = np.zeros(n_x)
        seg_q, seg_v, seg_p = seg.q_bn[1:].copy(), seg.vel_n[1:].copy(), seg.pos[1:].copy()
        seg_q[-1], seg_v[-1], seg_p[-1] = q, v, p
        out["gb"][j], out["ab"][j] = eps_hat, nab_hat
        qs.append(seg_q), vs.append(seg_v), ps.append(seg_p)
        start = cyc[j]
    if start < m_total:  # INS after the last fix
        i0 = start * n
        seg = navigate(dtheta[i0:m_total * n] - eps_hat * dt, dv[i0:m_total * n] - nab_hat * dt, dt, att0=q,
                       vel0=v, pos0=p, n_samples=n, vertical=cfg.vertical)
        qs.append(seg.q_bn[1:]), vs.append(seg.vel_n[1:]), ps.append(seg.pos[1:])
    q_all = np.concatenate(qs)
    nav = NavResult(t=t0 + T * np.arange(q_all.shape[0]), q_bn=q_all, vel_n=np.concatenate(vs),
                    pos=np.concatenate(ps), n_samples=n)
    return IntegrationResult(nav=nav, t_fix=t_fix, x=out["x"], std=out["std"], innov=out["innov"], nis=out["nis"],
                             gyro_bias=out["gb"], accel_bias=out["ab"], valid=valid)


# --------------------------------------------------------------------------- many runs at once

def _skew_batch(v: np.ndarray) -> np.ndarray:
    """(R, 3, 3) cross-product matrices of (R, 3) vectors."""
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def _error_dynamics_batch(lat, h, v, f, C, sensor_diag, vertical: str) -> np.ndarray:
    """(R, 15, 15) :func:`fogbook.ins_errors.error_dynamics` of R states at once (same formulas, no checks)."""
    R_M, R_N = earth.radii(lat)
    RMh, RNh = R_M + h, R_N + h
    W = earth.OMEGA_IE
    sL, cL = np.sin(lat), np.cos(lat)
    tL, secL = sL / cL, 1.0 / cL
    vE, vN = v[:, 0], v[:, 1]
    zero = np.zeros_like(lat)
    w_ie = np.stack([zero, W * cL, W * sL], axis=-1)
    w_en = np.stack([-vN / RMh, vE / RNh, vE * tL / RNh], axis=-1)
    r = lat.size
    M1 = np.zeros((r, 3, 3))
    M1[:, 1, 0], M1[:, 2, 0] = -W * sL, W * cL
    Mav = np.zeros((r, 3, 3))
    Mav[:, 0, 1], Mav[:, 1, 0], Mav[:, 2, 0] = -1 / RMh, 1 / RNh, tL / RNh
    M2 = np.zeros((r, 3, 3))
    M2[:, 0, 2], M2[:, 1, 2] = vN / RMh**2, -vE / RNh**2
    M2[:, 2, 0], M2[:, 2, 2] = vE * secL**2 / RNh, -vE * tL / RNh**2
    S = STATE
    F = np.zeros((r, S.size, S.size))
    sv = _skew_batch(v)
    F[:, S.phi, S.phi] = -_skew_batch(w_ie + w_en)
    F[:, S.phi, S.dv] = Mav
    F[:, S.phi, S.dpos] = M1 + M2
    F[:, S.dv, S.phi] = _skew_batch(f)
    F[:, S.dv, S.dv] = sv @ Mav - _skew_batch(2 * w_ie + w_en)
    dl, dh = 1e-5, 1.0     # the central differences of ins_errors._gravity_derivatives
    dg_dl = (earth.normal_gravity(lat + dl, h) - earth.normal_gravity(lat - dl, h)) / (2 * dl)
    dg_dh = (earth.normal_gravity(lat, h + dh) - earth.normal_gravity(lat, h - dh)) / (2 * dh)
    dgrav = np.zeros((r, 3, 3))
    dgrav[:, 2, 0], dgrav[:, 2, 2] = -dg_dl, -dg_dh
    F[:, S.dv, S.dpos] = sv @ (2 * M1 + M2) + dgrav
    F[:, S.dpos, S.dv] = 0.0
    F[:, 6, 4], F[:, 7, 3], F[:, 8, 5] = 1 / RMh, secL / RNh, 1.0
    F[:, 6, 8] = -vN / RMh**2
    F[:, 7, 6], F[:, 7, 8] = vE * secL * tL / RNh, -vE * secL / RNh**2
    F[:, S.phi, S.eps] = -C
    F[:, S.dv, S.nabla] = C
    idx = np.arange(S.sensors.start, S.sensors.stop)
    F[:, idx, idx] = sensor_diag
    if vertical == "fixed":
        F[:, S.indices("dv_U", "dh"), :] = 0.0
    return F


def _expm_small_batch(M: np.ndarray) -> np.ndarray:
    """:func:`fogbook.ins_errors.expm_small` of a stack (R, n, n), each matrix with its own scaling."""
    norm = np.max(np.sum(np.abs(M), axis=-2), axis=-1)
    s = np.where(norm > 0.5, np.ceil(np.log2(np.maximum(norm, 0.5) / 0.5)), 0.0).astype(int)
    A = M / (2.0 ** s)[:, None, None]
    E = np.broadcast_to(np.eye(M.shape[-1]), M.shape).copy()
    term = E.copy()
    for k in range(1, 19):
        term = term @ A / k
        E = E + term
    for k in range(int(s.max(initial=0))):
        sel = s > k
        E[sel] = E[sel] @ E[sel]
    return E


def _discretize_batch(F: np.ndarray, GQG: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Van Loan's discretisation (:func:`fogbook.ins_errors.discretize`) of a stack (R, n, n) of models
    with their G Qc G' (R, n, n)."""
    r, n = F.shape[0], F.shape[-1]
    M = np.zeros((r, 2 * n, 2 * n))
    M[:, :n, :n] = -F
    M[:, :n, n:] = GQG
    M[:, n:, n:] = np.swapaxes(F, -1, -2)
    E = _expm_small_batch(M * dt)
    Phi = np.swapaxes(E[:, n:, n:], -1, -2)
    Qd = Phi @ E[:, :n, n:]
    return Phi, 0.5 * (Qd + np.swapaxes(Qd, -1, -2))


def loosely_coupled_batch(imus, gnss, att0, vel0, pos0, configs, t0: float = 0.0,
                          P0=None) -> list[IntegrationResult]:
    """:func:`loosely_coupled` for R runs at once (Monte Carlo): one strapdown call and stacked filter
    algebra per fix instead of R loops.

    Parameters
    ----------
    imus : sequence of R ImuData-like
        dtheta (N, 3), dv (N, 3) and the same dt and N for every run.
    gnss : sequence of R GnssData-like
        Fixes on the same epochs ``t`` for every run (values and ``valid`` may differ).
    att0, vel0, pos0 : initial INS state, shared (quaternion/Euler, (3,), (3,)) or one per run
        (leading axis R).
    configs : IntegrationConfig or sequence of R
        One filter tuning per run (or one for all); ``measure``, ``n_samples`` and ``vertical`` must be the
        same in all.
    t0 : time of the first IMU node.
    P0 : optional initial covariance (15, 15) shared or (R, 15, 15) one per run, replacing the configs'
        sigmas (as in :func:`loosely_coupled`).

    Returns
    -------
    list of R IntegrationResult, each equal to the :func:`loosely_coupled` result of that run up to the
    stop tolerance of the strapdown block iteration (which here stops on the largest change over the runs).
    A fix that is valid but holds NaN components (a partial fix) is not supported: use
    :func:`loosely_coupled` for such runs.

    Raises
    ------
    TypeError
        If ``configs`` is neither an IntegrationConfig nor R of them.
    ValueError
        If the runs differ in what a batch shares (GNSS record count, measure/n_samples/vertical, dt, epochs,
        increment shapes), or a valid fix holds NaN components.
    """
    imus, gnss = list(imus), list(gnss)
    r = len(imus)
    if r < 1 or len(gnss) != r:
        raise ValueError(f"loosely_coupled_batch needs one GNSS record per IMU record, got {r} and {len(gnss)}")
    cfgs = [configs] * r if isinstance(configs, IntegrationConfig) else list(configs)
    if len(cfgs) != r or not all(isinstance(c, IntegrationConfig) for c in cfgs):
        raise TypeError(f"configs must be an IntegrationConfig or {r} of them")
    cfg = cfgs[0]
    for c in cfgs[1:]:
        if (c.measure, c.n_samples, c.vertical) != (cfg.measure, cfg.n_samples, cfg.vertical):
            raise ValueError("every config of a batch needs the same measure, n_samples and vertical")
    dt = check_positive(imus[0].dt, "imu.dt")
    if any(abs(d.dt - dt) > 1e-12 * dt for d in imus):
        raise ValueError("every IMU record of a batch needs the same dt")
    dtheta = np.stack([as_array(d.dtheta, "imu.dtheta", ndim=2, shape=(None, 3)) for d in imus])
    dv = np.stack([as_array(d.dv, "imu.dv", ndim=2, shape=(None, 3)) for d in imus])
    if dv.shape != dtheta.shape:
        raise ValueError(f"imu.dv must have the shape of imu.dtheta {dtheta.shape}, got {dv.shape}")
    n = cfg.n_samples
    T = n * dt
    t_fix = as_array(gnss[0].t, "gnss.t", ndim=1)
    for g in gnss[1:]:
        if np.shape(g.t) != t_fix.shape or not np.allclose(g.t, t_fix, rtol=0.0, atol=1e-9):
            raise ValueError("every GNSS record of a batch needs the same epochs t")
    gpos = np.stack([as_array(g.pos, "gnss.pos", shape=(t_fix.size, 3), ndim=2, finite=False) for g in gnss])
    gvel = np.stack([as_array(g.vel, "gnss.vel", shape=(t_fix.size, 3), ndim=2, finite=False) for g in gnss])
    valid = np.stack([np.asarray(g.valid, bool) for g in gnss])
    m_total = dtheta.shape[1] // n
    cyc, keep = _fix_cycles(t_fix, t0, T, m_total)
    cyc, t_fix, gpos, gvel, valid = cyc[keep], t_fix[keep], gpos[:, keep], gvel[:, keep], valid[:, keep]

    att0 = as_array(att0, "att0")
    if att0.shape[-1] == 3:
        q = quat_from_euler(check_angles_rad(att0, "att0 (Euler angles)"))
    else:
        q = att0 / np.linalg.norm(att0, axis=-1, keepdims=True)
    q = np.broadcast_to(q, (r, 4)).copy()
    v = np.broadcast_to(as_array(vel0, "vel0"), (r, 3)).copy()
    p = np.broadcast_to(as_array(pos0, "pos0"), (r, 3)).copy()
    if P0 is None:
        P = np.stack([_initial_covariance(c, p[i, 0], p[i, 2]) for i, c in enumerate(cfgs)])
    else:
        P0 = np.broadcast_to(as_array(P0, "P0", shape=(STATE.size, STATE.size)), (r, STATE.size, STATE.size))
        P = np.stack([check_covariance(P0[i], "P0", STATE.size) for i in range(r)])
    H, _ = _measurement_model(cfg.measure, p[0, 0], p[0, 2], cfg)
    n_x, m = STATE.size, H.shape[0]
    G = noise_input()
    GQG = np.stack([G @ noise_psd(c.arw, c.vrw, c.gyro_drive, c.accel_drive) @ G.T for c in cfgs])
    sensor_diag = np.stack([c.sensors.diag() for c in cfgs])
    pn = np.stack([np.asarray(c.pos_noise, float) for c in cfgs])
    vel_var = np.stack([np.asarray(c.vel_noise, float) ** 2 for c in cfgs])
    eps_hat, nab_hat = np.zeros((r, 3)), np.zeros((r, 3))
    k = t_fix.size
    out = dict(x=np.zeros((r, k, n_x)), std=np.zeros((r, k, n_x)), innov=np.full((r, k, m), np.nan),
               nis=np.full((r, k), np.nan), gb=np.zeros((r, k, 3)), ab=np.zeros((r, k, 3)))
    qs, vs, ps = [q[:, None]], [v[:, None]], [p[:, None]]
    eye = np.eye(n_x)
    start = 0
    for j in range(k):
        i0, i1 = start * n, cyc[j] * n
        seg = navigate(dtheta[:, i0:i1] - eps_hat[:, None] * dt, dv[:, i0:i1] - nab_hat[:, None] * dt, dt,
                       att0=q, vel0=v, pos0=p, n_samples=n, vertical=cfg.vertical)
        seg_T = (cyc[j] - start) * T
        q, v, p = seg.q_bn[:, -1], seg.vel_n[:, -1], seg.pos[:, -1]
        q_mid = seg.q_bn[:, seg.q_bn.shape[1] // 2]
        C = dcm_from_quat(q_mid)
        f_n = quat_rotate(q_mid, dv[:, i0:i1].sum(axis=1) - nab_hat * seg_T) / seg_T
        F = _error_dynamics_batch(p[:, 0], p[:, 2], v, f_n, C, sensor_diag, cfg.vertical)
        Phi, Qd = _discretize_batch(F, GQG, seg_T)
        P = Phi @ P @ np.swapaxes(Phi, -1, -2) + Qd          # the error state is zero after each reset
        P = 0.5 * (P + np.swapaxes(P, -1, -2))
        eps_hat = eps_hat * np.array([_markov_decay(c.sensors.gyro, c.sensors.gyro_tc, seg_T) for c in cfgs])[:, None]
        nab_hat = nab_hat * np.array([_markov_decay(c.sensors.accel, c.sensors.accel_tc, seg_T)
                                      for c in cfgs])[:, None]
        parts = []
        if cfg.measure in ("pos", "posvel"):
            parts.append(p - gpos[:, j])
        if cfg.measure in ("vel", "posvel"):
            parts.append(v - gvel[:, j])
        z = np.concatenate(parts, axis=1)
        use = valid[:, j].copy()
        if np.any(np.isnan(z[use])):
            raise ValueError("a valid fix holds NaN components (a partial fix): use loosely_coupled for this run")
        x = np.zeros((r, n_x))
        if np.any(use):
            R_M, R_N = earth.radii(p[use, 0])
            h = p[use, 2]
            var = []
            if cfg.measure in ("pos", "posvel"):
                pnu = pn[use]
                var.append(np.stack([(pnu[:, 1] / (R_M + h))**2, (pnu[:, 0] / ((R_N + h) * np.cos(p[use, 0])))**2,
                                     pnu[:, 2]**2], axis=-1))
            if cfg.measure in ("vel", "posvel"):
                var.append(vel_var[use])
            Rm = np.zeros((int(use.sum()), m, m))
            Rm[:, np.arange(m), np.arange(m)] = np.concatenate(var, axis=1)
            Pu = P[use]
            PHT = Pu @ H.T
            S = H @ PHT + Rm
            SI = np.linalg.inv(S)
            K = PHT @ SI
            y = z[use]
            x[use] = np.einsum("rij,rj->ri", K, y)
            IKH = eye - K @ H
            Pu = IKH @ Pu @ np.swapaxes(IKH, -1, -2) + K @ Rm @ np.swapaxes(K, -1, -2)
            P[use] = 0.5 * (Pu + np.swapaxes(Pu, -1, -2))
            out["innov"][use, j] = y
            out["nis"][use, j] = np.einsum("ri,rij,rj->r", y, SI, y)
        out["x"][:, j] = x
        out["std"][:, j] = np.sqrt(np.diagonal(P, axis1=-2, axis2=-1))
        q = quat_multiply(quat_from_rotvec(x[:, STATE.phi]), q)
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
        v = v - x[:, STATE.dv]
        p = p - x[:, STATE.dpos]
        eps_hat = eps_hat + x[:, STATE.eps]
        nab_hat = nab_hat + x[:, STATE.nabla]
        seg_q, seg_v, seg_p = seg.q_bn[:, 1:].copy(), seg.vel_n[:, 1:].copy(), seg.pos[:, 1:].copy()
        seg_q[:, -1], seg_v[:, -1], seg_p[:, -1] = q, v, p
        out["gb"][:, j], out["ab"][:, j] = eps_hat, nab_hat
        qs.append(seg_q), vs.append(seg_v), ps.append(seg_p)
        start = cyc[j]
    if start < m_total:  # INS after the last fix
        i0 = start * n
        seg = navigate(dtheta[:, i0:m_total * n] - eps_hat[:, None] * dt, dv[:, i0:m_total * n] - nab_hat[:, None] * dt,
                       dt, att0=q, vel0=v, pos0=p, n_samples=n, vertical=cfg.vertical)
        qs.append(seg.q_bn[:, 1:]), vs.append(seg.vel_n[:, 1:]), ps.append(seg.pos[:, 1:])
    q_all, v_all, p_all = (np.concatenate(a, axis=1) for a in (qs, vs, ps))
    t_nav = t0 + T * np.arange(q_all.shape[1])
    return [IntegrationResult(nav=NavResult(t=t_nav, q_bn=q_all[i], vel_n=v_all[i], pos=p_all[i], n_samples=n),
                              t_fix=t_fix, x=out["x"][i], std=out["std"][i], innov=out["innov"][i], nis=out["nis"][i],
                              gyro_bias=out["gb"][i], accel_bias=out["ab"][i], valid=valid[i]) for i in range(r)]


# --------------------------------------------------------------------------- §6.4.1: the nonlinear error model
def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (broadcast), written out (faster than np.cross on small stacks)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _rotvec_coeffs(phi: np.ndarray):
    """(sin p / p - 1, (1 - cos p) / p^2) of p = |phi| (series where p is small: no cancellation), so that
    exp([phi x]) v = v + (1 + c1) phi x v + c2 phi x (phi x v)."""
    p2 = np.sum(phi * phi, axis=-1)
    small = p2 < 1e-6
    p = np.sqrt(np.where(small, 1.0, p2))
    c1 = np.where(small, -p2 / 6.0 + p2 * p2 / 120.0, (np.sin(p) - p) / p)
    c2 = np.where(small, 0.5 - p2 / 24.0 + p2 * p2 / 720.0, (1.0 - np.cos(p)) / np.where(small, 1.0, p2))
    return c1[..., None], c2[..., None]


def nonlinear_error_transition(x, Phi, dV_n, C_bn, dt: float, lat, h=0.0, *, vertical: str = "free") -> np.ndarray:
    """One interval of the nonlinear phi-angle INS error model, for stacks of states.

    Book §6.4.1, the SINS/GNSS model with large attitude errors. With E = C_bn,true C_bn,computed' = exp([phi x])
    (fogbook's phi: C_computed = (I - [phi x]) C_true to first order), a measured specific force f~ = f + nabla
    and rate w~ = w + eps, the exact error equations of the attitude-dependent terms are::

        dv'  = (I - E) f_n + E C_bn nabla + ...,      phi' = - E C_bn eps + ...     (f_n = C_bn f~, the INS's)

    whose linear parts, f_n x phi + C_bn nabla and -C_bn eps, are those of
    :func:`fogbook.ins_errors.error_dynamics`. The transition is the linear one plus the rest::

        x+ = Phi x + D(x),   D_dv = -(E - I - [phi x]) dV_n + (E - I) C_bn nabla dt,
                              D_phi = -(E - I) C_bn eps dt,   D_pos = D_dv dt / 2 (as dL, dlambda),

    D is of second order in phi (and first in phi times the sensor errors), so for small errors x+ = Phi x; a
    heading error of 20 deg makes |E - I - [phi x]| = 0.06.

    Parameters
    ----------
    x : (..., S, 15) array_like
        S error states per model (sigma points), :data:`fogbook.ins_errors.STATE` order.
    Phi : (..., 15, 15) array_like
        The interval's Van Loan transition.
    dV_n : (..., 3) array_like
        The INS's velocity increment of specific force C_bn f~ dt over the interval (m/s).
    C_bn : (..., 3, 3) array_like
        Its mid-interval attitude.
    dt : float
        The interval (s).
    lat, h : (...,) array_like
        Its position (rad, m).
    vertical : {"free", "fixed"}
        With "fixed" the vertical velocity row of D is zero.

    Returns
    -------
    numpy.ndarray
        (..., S, 15) the states at the interval's end.
    """
    check_choice(vertical, "vertical", ("free", "fixed"))
    x = np.asarray(x, dtype=float)
    out = x @ np.swapaxes(Phi, -1, -2)
    phi = x[..., STATE.phi]
    c1, c2 = _rotvec_coeffs(phi)
    Ct = np.swapaxes(C_bn, -1, -2)
    Cn = x[..., STATE.nabla] @ Ct                                   # C_bn nabla, (..., S, 3)
    Ce = x[..., STATE.eps] @ Ct
    dV = np.broadcast_to(np.asarray(dV_n, float)[..., None, :], phi.shape)

    def second(v):                   # (E - I - [phi x]) v
        pv = _cross3(phi, v)
        return c1 * pv + c2 * _cross3(phi, pv)

    def full(v):                     # (E - I) v
        pv = _cross3(phi, v)
        return (1.0 + c1) * pv + c2 * _cross3(phi, pv)

    d_v = -second(dV) + full(Cn) * dt
    if vertical == "fixed":
        d_v[..., 2] = 0.0
    out[..., STATE.phi] -= full(Ce) * dt
    out[..., STATE.dv] += d_v
    lat = np.asarray(lat, dtype=float)
    R_M, R_N = earth.radii(lat)
    h = np.asarray(h, dtype=float)
    out[..., 6] += d_v[..., 1] * (0.5 * dt) / (R_M + h)[..., None]
    out[..., 7] += d_v[..., 0] * (0.5 * dt) / ((R_N + h) * np.cos(lat))[..., None]
    return out


_OPEN_LOOP_METHODS = ("kf", "cdkf", "st-cdkf")


def _discretize_series_batch(F: np.ndarray, GQG: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Third-order Taylor discretisation of a stack of models (R, n, n) over dt:

        Phi = I + F dt + (F dt)^2/2 + (F dt)^3/6,
        Qd = Q dt + (F Q + Q F') dt^2/2 + (F^2 Q + 2 F Q F' + Q F'^2) dt^3/6,   Q = G Qc G'.

    For the INS error model over 1-s intervals the neglected terms are of the order of (w_s dt)^4 and
    (W dt)^4 (Schuler and Earth rates: 1e-12 and 3e-17): the Van Loan exponential of :func:`_discretize_batch`
    to that precision at a tenth of its cost (tested equal to 1e-9)."""
    A = F * dt
    A2 = A @ A
    eye = np.eye(F.shape[-1])
    Phi = eye + A + A2 / 2.0 + A2 @ A / 6.0
    Q = GQG
    FQ = F @ Q
    FQF = FQ @ np.swapaxes(F, -1, -2)
    FFQ = F @ FQ
    Qd = (Q * dt + (FQ + np.swapaxes(FQ, -1, -2)) * (dt**2 / 2.0)
          + (FFQ + 2.0 * FQF + np.swapaxes(FFQ, -1, -2)) * (dt**3 / 6.0))
    return Phi, 0.5 * (Qd + np.swapaxes(Qd, -1, -2))


@dataclass(frozen=True)
class OpenLoopRun:
    """Result of :func:`open_loop_batch` for R runs and K fixes: the INS error estimate, open loop.

    The INS is not corrected; states are in the :data:`fogbook.ins_errors.STATE` order.

    Attributes
    ----------
    method : {"kf", "cdkf", "st-cdkf"}
        The filter.
    model : {"linear", "nonlinear"}
        The error model it ran on.
    x, std : (R, K, 15) estimates and their standard deviations.
    P : (R, K, 15, 15) covariances, or None when not kept.
    innov : (R, K, 3) innovations, ENU m.
    nis, nis_unfaded, lam : (R, K) normalised innovation squared, before fading, and the fading factor (see
        :class:`fogbook.filters.BatchRun`).
    """

    method: str
    model: str
    x: np.ndarray
    std: np.ndarray
    P: np.ndarray | None
    innov: np.ndarray
    nis: np.ndarray
    nis_unfaded: np.ndarray
    lam: np.ndarray

    def nees(self, err, states=(0, 1, 2, 3, 4, 6, 7)) -> np.ndarray:
        """(R, K) normalised estimation error squared of ``states`` against the true INS error; needs ``P``.

        Parameters
        ----------
        err : (R, K, 15) array_like
            The true INS error at the fixes.
        states : sequence of int
            State indices (default the attitude and the horizontal velocity and position errors, 7 dof).

        Returns
        -------
        numpy.ndarray
            (R, K) NEES.

        Raises
        ------
        ValueError
            If the run kept no covariances (``open_loop_batch(..., keep_cov=True)``).
        """
        if self.P is None:
            raise ValueError("this run kept no covariances: open_loop_batch(..., keep_cov=True)")
        idx = np.asarray(states, int)
        e = (self.x - as_array(err, "err", shape=self.x.shape))[..., idx]
        P = self.P[..., idx[:, None], idx[None, :]]
        return np.einsum("rki,rki->rk", e, np.linalg.solve(P, e[..., None])[..., 0])


def open_loop_batch(z, pos, vel, f_n, C_bn, dt, config: IntegrationConfig, *, method: str = "kf",
                    model: str = "nonlinear", rho: float = 0.95, beta: float = 1.0, P0=None,
                    keep_cov: bool = False) -> OpenLoopRun:
    """Estimate the error of R free-running INS solutions from GNSS position differences, all runs at once.

    Book §6.4.1, the filters of §6.5.3: a linear Kalman filter on the linear 15-state model, or the CDKF /
    strong-tracking CDKF on the nonlinear model of :func:`nonlinear_error_transition` (``model="linear"`` gives
    them the linear one: then each equals the Kalman filter, to round-off). The state starts at zero with
    covariance P0. Each interval's Phi and Qd come from the third-order series of the error model
    (``_discretize_series_batch``; Van Loan's exponential to 1e-9 over 1-s intervals). The CDKF works in
    coordinates scaled by the prior sigmas (the states span 16 orders of magnitude in SI units).

    Parameters
    ----------
    z : (R, K, 3) array_like
        INS minus GNSS position at the fixes, ENU metres (a run's row NaN: no fix there).
    pos, vel : (R, K, 3) array_like
        The INS's position [lat, lon, h] and velocity at the fixes.
    f_n : (R, K, 3) array_like
        The INS's mean specific force in ENU over the interval ending at each fix (m/s^2).
    C_bn : (R, K, 3, 3) array_like
        The INS's attitude at each interval's middle.
    dt : (K,) array_like or float
        The intervals (s) (the first from the filter's start).
    config : IntegrationConfig
        Noise (arw, vrw, drives), sensor models, initial sigmas, ``pos_noise`` and ``vertical``.
    method : {"kf", "cdkf", "st-cdkf"}
        The filter.
    model : {"linear", "nonlinear"}
        The error model the CDKFs run on.
    rho, beta : float
        The strong tracking's forgetting and weakening factors.
    P0 : (15, 15) or (R, 15, 15) array_like, optional
        Initial covariance; overrides the config's sigmas.
    keep_cov : bool
        Keep every covariance (for :meth:`OpenLoopRun.nees`).

    Returns
    -------
    OpenLoopRun
        Estimates, standard deviations and innovations per run and fix.

    Raises
    ------
    TypeError
        If ``config`` is not an IntegrationConfig.
    ValueError
        If an interval is not positive or ``P0`` has a non-positive variance.
    """
    method = check_choice(method, "method", _OPEN_LOOP_METHODS)
    model = check_choice(model, "model", ("linear", "nonlinear"))
    if not isinstance(config, IntegrationConfig):
        raise TypeError(f"config must be an IntegrationConfig, got {type(config).__name__}")
    z = as_array(z, "z", ndim=3, shape=(None, None, 3), finite=False)
    r, K, _ = z.shape
    pos = as_array(pos, "pos", shape=(r, K, 3), ndim=3)
    vel = as_array(vel, "vel", shape=(r, K, 3), ndim=3)
    f_n = as_array(f_n, "f_n", shape=(r, K, 3), ndim=3)
    C_bn = as_array(C_bn, "C_bn", shape=(r, K, 3, 3), ndim=4)
    dts = np.broadcast_to(as_array(dt, "dt", ndim=(0, 1)), (K,)).astype(float)
    if np.any(dts <= 0):
        raise ValueError("dt must be > 0")
    n_x = STATE.size
    if P0 is None:
        P0 = np.stack([_initial_covariance(config, pos[i, 0, 0], pos[i, 0, 2]) for i in range(r)])
    else:
        P0 = np.broadcast_to(as_array(P0, "P0", shape=(n_x, n_x)), (r, n_x, n_x)).copy()
    G = noise_input(vertical=config.vertical)
    GQG = np.broadcast_to(G @ noise_psd(config.arw, config.vrw, config.gyro_drive, config.accel_drive) @ G.T,
                          (r, n_x, n_x))
    sensor_diag = np.broadcast_to(config.sensors.diag(), (r, 6))
    Rm = np.diag(np.asarray(config.pos_noise, float) ** 2)
    lat, h = pos[..., 0], pos[..., 2]
    R_M, R_N = earth.radii(lat)
    Hs = np.zeros((r, K, 3, n_x))
    Hs[..., 0, 7] = (R_N + h) * np.cos(lat)
    Hs[..., 1, 6] = R_M + h
    Hs[..., 2, 8] = 1.0
    cache = {}

    def model_at(k):
        if k not in cache:
            cache.clear()
            F = _error_dynamics_batch(lat[:, k], h[:, k], vel[:, k], f_n[:, k], C_bn[:, k], sensor_diag,
                                      config.vertical)
            cache[k] = _discretize_series_batch(F, GQG, dts[k])
        return cache[k]

    if method == "kf":
        x = np.zeros((r, n_x))
        P = P0.copy()
        out = dict(x=np.empty((r, K, n_x)), std=np.empty((r, K, n_x)), innov=np.full((r, K, 3), np.nan),
                   nis=np.full((r, K), np.nan))
        Ps = np.empty((r, K, n_x, n_x)) if keep_cov else None
        eye = np.eye(n_x)
        for k in range(K):
            Phi, Qd = model_at(k)
            x = np.einsum("rij,rj->ri", Phi, x)
            P = Phi @ P @ np.swapaxes(Phi, -1, -2) + Qd
            P = 0.5 * (P + np.swapaxes(P, -1, -2))
            use = np.all(np.isfinite(z[:, k]), axis=1)
            if np.any(use):
                H = Hs[use, k]
                Pu = P[use]
                PHT = Pu @ np.swapaxes(H, -1, -2)
                S = H @ PHT + Rm
                Kg = np.swapaxes(np.linalg.solve(S, np.swapaxes(PHT, -1, -2)), -1, -2)
                y = z[use, k] - np.einsum("rij,rj->ri", H, x[use])
                x[use] = x[use] + np.einsum("rij,rj->ri", Kg, y)
                IKH = eye - Kg @ H
                Pu = IKH @ Pu @ np.swapaxes(IKH, -1, -2) + Kg @ Rm @ np.swapaxes(Kg, -1, -2)
                P[use] = 0.5 * (Pu + np.swapaxes(Pu, -1, -2))
                out["innov"][use, k] = y
                out["nis"][use, k] = np.einsum("ri,ri->r", y, np.linalg.solve(S, y[..., None])[..., 0])
            out["x"][:, k] = x
            out["std"][:, k] = np.sqrt(np.diagonal(P, axis1=-2, axis2=-1))
            if keep_cov:
                Ps[:, k] = P
        return OpenLoopRun(method, "linear", out["x"], out["std"], Ps, out["innov"], out["nis"], out["nis"].copy(),
                           np.ones((r, K)))

    scale = np.sqrt(np.diagonal(P0, axis1=-2, axis2=-1))                 # (R, 15) prior sigmas
    if np.any(scale <= 0):
        raise ValueError("P0 must have positive variances (the CDKF scales its states by them)")
    ss = scale[:, :, None] * scale[:, None, :]
    dV = f_n * dts[None, :, None]

    def fx(U, k):
        Phi, _ = model_at(k)
        X = U * scale[:, None, :]
        if model == "linear":
            Xn = X @ np.swapaxes(Phi, -1, -2)
        else:
            Xn = nonlinear_error_transition(X, Phi, dV[:, k], C_bn[:, k], dts[k], lat[:, k], h[:, k],
                                            vertical=config.vertical)
        return Xn / scale[:, None, :]

    def Q(k):
        return model_at(k)[1] / ss

    res = run_cdkf_batch(fx, Hs * scale[:, None, None, :], Q, Rm, np.zeros(n_x), P0 / ss, z, strong_tracking=(method == "st-cdkf"),
                         rho=rho, beta=beta, keep_cov=keep_cov)
    return OpenLoopRun(method, model, res.x * scale[:, None, :], res.std * scale[:, None, :],
                       None if res.P is None else res.P * ss[:, None], res.innov, res.nis, res.nis_unfaded, res.lam)
