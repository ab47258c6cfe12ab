"""Motions with exact truth: what an ideal IMU sees on a static base, a swaying ship, a parked
vehicle, a turntable, a driven trajectory or a coning fixture (Book §3.1, §4.9, §5.2, §7.1).

Every constructor returns a :class:`MotionTruth`: node times, attitude, velocity and position
at the nodes, and the ideal angular and velocity increments over each IMU interval,

    dtheta_k = integral of omega_ib^b dt,     dv_k = integral of f^b dt     over [t_k, t_{k+1}],

with the strapdown kinematics (ENU navigation frame, Book §4.1)

    omega_ib^b = omega_nb^b + C_nb (omega_ie^n + omega_en^n),
    f^b        = C_nb (dv_n/dt + (2 omega_ie^n + omega_en^n) x v_n - g^n).

Attitude, velocity and position are smooth analytic functions of time (the position of a
driven trajectory is the integral of its analytic velocity, computed with an 8th-order
Dormand-Prince integrator at rtol 1e-12), omega_nb^b follows analytically from the Euler-angle
rates, and the interval integrals use Gauss-Legendre quadrature with enough nodes
(3 to 12) that the quadrature error is far below double precision for the motion's highest
frequency: the increments are consistent with the strapdown equations to the order of the
quadrature (>= 6), i.e. to rounding for all practical purposes. Intervals that contain a segment
or slew boundary (where a higher derivative of the profile jumps) are integrated piecewise, cut
at the boundary, so this holds whether or not the boundaries fall on the sample grid.
"""
from __future__ import annotations

import bisect
import math
import numbers
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .._random import rng as as_rng
from ..earth import A, DEGREES_HINT, E2, check_angles_rad, earth_rate_n, gravity_n, transport_rate_n
from ..exact_motion import ConingMotion
from ..records import IncrementSeries
from ..rotation import dcm_from_euler, dcm_from_rotvec, euler_from_dcm, euler_from_quat, quat_from_euler
from ..validate import as_array, as_vectors, check_in_range, check_int, check_nonnegative, check_positive

__all__ = [
    "MotionTruth",
    "Segment",
    "static",
    "ship_sway",
    "vehicle_sway",
    "moored_ship",
    "turntable",
    "driven",
    "coning_motion",
    "body_rate_from_euler",
]


@dataclass(frozen=True)
class MotionTruth(IncrementSeries):
    """Exact truth of a motion sampled on a uniform grid.

    Attributes
    ----------
    t : (n+1,) node times (s).
    dt : IMU interval (s).
    q_bn : (n+1, 4) attitude quaternion body -> nav (ENU), scalar first.
    vel_n : (n+1, 3) velocity [v_E, v_N, v_U] (m/s).
    pos : (n+1, 3) position [lat (rad), lon (rad), h (m)].
    dtheta : (n, 3) ideal angular increments (rad), Earth rate included.
    dv : (n, 3) ideal velocity increments of specific force (m/s), gravity reaction included.

    Raises
    ------
    ValueError
        If an array's shape does not match n = len(dtheta) as listed above, or ``dt`` is not > 0.
    TypeError
        If ``dt`` is not a real number.
    """

    t: np.ndarray
    dt: float
    q_bn: np.ndarray
    vel_n: np.ndarray
    pos: np.ndarray
    dtheta: np.ndarray
    dv: np.ndarray

    def __post_init__(self):
        n = np.shape(self.dtheta)[0]
        for name, shape in (("t", (n + 1,)), ("q_bn", (n + 1, 4)), ("vel_n", (n + 1, 3)),
                            ("pos", (n + 1, 3)), ("dtheta", (n, 3)), ("dv", (n, 3))):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"{name} must have shape {shape}, got {np.shape(getattr(self, name))}")
        check_positive(self.dt, "dt")

    @property
    def euler(self) -> np.ndarray:
        """(n+1, 3) Euler angles [pitch, roll, yaw] (rad) at the nodes."""
        return euler_from_quat(self.q_bn)



# ------------------------------------------------------------------------------------ kinematics
def body_rate_from_euler(euler, euler_rate) -> np.ndarray:
    """Body rate omega_nb^b (rad/s) from Euler angles [pitch, roll, yaw] and their time derivatives.

    For C_bn = C_z(psi) C_x(theta) C_y(gamma):
    omega_nb^b = C_y(gamma)^T [theta', 0, 0] + C_y(gamma)^T C_x(theta)^T [0, 0, psi'] + [0, gamma', 0], i.e.
    [cg theta' - sg ct psi',  gamma' + st psi',  sg theta' + cg ct psi'].

    Parameters
    ----------
    euler : array_like
        Euler angles [pitch theta, roll gamma, yaw psi] (rad), shape (..., 3).
    euler_rate : array_like
        Their time derivatives (rad/s), shape (..., 3), broadcastable with ``euler``.

    Returns
    -------
    numpy.ndarray
        omega_nb^b (rad/s), shape (..., 3) (the broadcast of the two inputs).
    """
    e = as_vectors(euler, "euler")
    r = as_vectors(euler_rate, "euler_rate")
    st, ct = np.sin(e[..., 0]), np.cos(e[..., 0])
    sg, cg = np.sin(e[..., 1]), np.cos(e[..., 1])
    dth, dga, dps = r[..., 0], r[..., 1], r[..., 2]
    return np.stack([cg * dth - sg * ct * dps, dga + st * dps, sg * dth + cg * ct * dps], axis=-1)


def _radii_and_slopes(lat: np.ndarray):
    """R_M, R_N and their derivatives with respect to latitude."""
    s, c = np.sin(lat), np.cos(lat)
    w2 = 1.0 - E2 * s * s
    r_n = A / np.sqrt(w2)
    r_m = A * (1.0 - E2) / w2**1.5
    dr_n = A * E2 * s * c / w2**1.5
    dr_m = 3.0 * A * (1.0 - E2) * E2 * s * c / w2**2.5
    return r_m, r_n, dr_m, dr_n


def _velocity_from_geodetic(pos, pos_dot, pos_ddot):
    """ENU velocity and acceleration of a point whose geodetic coordinates are smooth in time.

    v_E = (R_N + h) cos L lon', v_N = (R_M + h) L', v_U = h'; the acceleration is the exact
    time derivative of this (product rule, with dR/dL).
    """
    lat, h = pos[..., 0], pos[..., 2]
    dl, dlon, dh = pos_dot[..., 0], pos_dot[..., 1], pos_dot[..., 2]
    ddl, ddlon, ddh = pos_ddot[..., 0], pos_ddot[..., 1], pos_ddot[..., 2]
    r_m, r_n, dr_m, dr_n = _radii_and_slopes(lat)
    c, s = np.cos(lat), np.sin(lat)
    ve = (r_n + h) * c * dlon
    vn = (r_m + h) * dl
    ae = ((dr_n * dl + dh) * c - (r_n + h) * s * dl) * dlon + (r_n + h) * c * ddlon
    an = (dr_m * dl + dh) * dl + (r_m + h) * ddl
    return np.stack([ve, vn, dh], axis=-1), np.stack([ae, an, ddh], axis=-1)


@dataclass(frozen=True)
class _Kinematics:
    """Analytic description of a motion: callables of time (vectorised)."""

    attitude: Callable  # t -> (euler (...,3), euler_rate (...,3))
    navigation: Callable  # t -> (pos (...,3), v_n (...,3), a_n (...,3))
    max_freq: float  # highest angular frequency in the motion (rad/s), sets the quadrature order
    breaks: tuple = ()  # times (s) where a derivative of the motion jumps (segment / slew boundaries)


def _omega_and_force(kin: _Kinematics, t: np.ndarray):
    euler, euler_rate = kin.attitude(t)
    pos, v_n, a_n = kin.navigation(t)
    c_bn = dcm_from_euler(euler)
    w_ie = earth_rate_n(pos[..., 0])
    w_en = transport_rate_n(pos[..., 0], pos[..., 2], v_n)
    w_in = w_ie + w_en
    omega = body_rate_from_euler(euler, euler_rate) + np.einsum("...ji,...j->...i", c_bn, w_in)
    f_n = a_n + np.cross(2.0 * w_ie + w_en, v_n) - gravity_n(pos[..., 0], pos[..., 2])
    force = np.einsum("...ji,...j->...i", c_bn, f_n)
    return omega, force


def _gl_nodes(max_freq: float, dt: float) -> int:
    """Smallest Gauss-Legendre order m (3..12) whose error bound for a sinusoid of the motion's
    highest frequency, (w dt)^(2m) (m!)^4 / ((2m+1) ((2m)!)^3), is below 1e-16."""
    x = max_freq * dt
    for m in range(3, 12):
        bound = x ** (2 * m) * math.factorial(m) ** 4 / ((2 * m + 1) * math.factorial(2 * m) ** 3)
        if bound < 1e-16:
            return m
    return 12


def _split_at_breaks(kin: _Kinematics, t: np.ndarray, x: np.ndarray, w: np.ndarray,
                     dtheta: np.ndarray, dv: np.ndarray) -> None:
    """Redo the quadrature of every interval that contains break points, piece by piece (in place).

    The profiles are smooth inside a segment but a higher derivative jumps at its ends; a
    Gauss-Legendre rule across such a point loses its high order (about 1e-5 m/s per
    boundary at 10 Hz), so the interval is cut at its break points and each piece integrated
    with the same rule.
    """
    dt = t[1] - t[0]
    n = t.size - 1
    cuts: dict[int, list[float]] = {}
    for b in kin.breaks:
        k = int(math.floor(b / dt + 1e-12))
        if 0 <= k < n and b - t[k] > 1e-9 * dt and t[k + 1] - b > 1e-9 * dt:
            cuts.setdefault(k, []).append(float(b))
    if not cuts:
        return
    lo, hi, owner = [], [], []
    for k, bs in cuts.items():
        edges = [t[k], *sorted(set(bs)), t[k + 1]]
        lo += edges[:-1]
        hi += edges[1:]
        owner += [k] * (len(edges) - 1)
    lo, hi, owner = np.array(lo), np.array(hi), np.array(owner)
    half = 0.5 * (hi - lo)
    nodes = (lo[:, None] + half[:, None] * (1.0 + x[None, :])).ravel()  # 1-D: no shared-offset shortcut
    omega, force = _omega_and_force(kin, nodes)
    keys = np.array(sorted(cuts))
    dtheta[keys] = 0.0
    dv[keys] = 0.0
    np.add.at(dtheta, owner, half[:, None] * np.einsum("j,kjc->kc", w, omega.reshape(lo.size, x.size, 3)))
    np.add.at(dv, owner, half[:, None] * np.einsum("j,kjc->kc", w, force.reshape(lo.size, x.size, 3)))



def _sample_grid(duration, fs) -> tuple[float, int]:
    """Check ``duration`` (s) and ``fs`` (Hz); return the sample interval and the number of intervals."""
    duration = check_positive(duration, "duration")
    fs = check_positive(fs, "fs")
    n = int(round(duration * fs))
    if n < 1:
        raise ValueError(f"duration * fs must give at least one sample, got {duration} s at {fs} Hz")
    return 1.0 / fs, n

def _truth(kin: _Kinematics, duration: float, fs: float, chunk: int = 65536) -> MotionTruth:
    dt, n = _sample_grid(duration, fs)
    t = dt * np.arange(n + 1)
    m = _gl_nodes(kin.max_freq, dt)
    x, w = np.polynomial.legendre.leggauss(m)
    dtheta = np.empty((n, 3))
    dv = np.empty((n, 3))
    for start in range(0, n, chunk):
        stop = min(n, start + chunk)
        tk = t[start:stop, None] + 0.5 * dt * (1.0 + x[None, :])
        omega, force = _omega_and_force(kin, tk)
        dtheta[start:stop] = 0.5 * dt * np.einsum("j,kjc->kc", w, omega)
        dv[start:stop] = 0.5 * dt * np.einsum("j,kjc->kc", w, force)
    _split_at_breaks(kin, t, x, w, dtheta, dv)
    euler, _ = kin.attitude(t)
    pos, v_n, _ = kin.navigation(t)
    return MotionTruth(t=t, dt=dt, q_bn=quat_from_euler(euler), vel_n=v_n, pos=pos, dtheta=dtheta, dv=dv)


def _fixed_position(lat: float, lon: float, h: float):
    def nav(t):
        shape = np.shape(t)
        pos = np.empty(shape + (3,))
        pos[..., 0], pos[..., 1], pos[..., 2] = lat, lon, h
        zero = np.zeros(shape + (3,))
        return pos, zero, zero
    return nav


def _check_site(lat, lon, h):
    """lat in [-pi/2, pi/2], lon in [-2 pi, 2 pi] (rad), h in m; degrees are recognised and refused."""
    _refuse_degrees(lat, "lat", math.pi / 2, 90.0)
    _refuse_degrees(lon, "lon", 2 * math.pi, 360.0)
    lat = check_in_range(lat, "lat", -math.pi / 2, math.pi / 2)
    lon = check_in_range(lon, "lon", -2 * math.pi, 2 * math.pi)
    h = check_in_range(h, "h", -1.0e4, 1.0e5)
    return lat, lon, h


def _refuse_degrees(angle, name: str, limit_rad: float, limit_deg: float) -> None:
    """ValueError when a real ``angle`` lies in (limit_rad, limit_deg]: impossible in rad, plausible in degrees."""
    if isinstance(angle, numbers.Real) and not isinstance(angle, bool) and limit_rad < abs(angle) <= limit_deg:
        raise ValueError(f"{name} = {angle:g} is beyond {limit_rad:.4g} rad: it {DEGREES_HINT}")


# ------------------------------------------------------------------------------------ static
def static(duration: float, fs: float, lat: float, lon: float = 0.0, h: float = 0.0,
           euler=(0.0, 0.0, 0.0)) -> MotionTruth:
    """IMU at rest on the Earth: dtheta = C_nb omega_ie^n dt, dv = C_nb [0, 0, g] dt (Book §3.1, §5.2).

    Parameters
    ----------
    duration : float
        Record length (s); the number of samples is round(duration * fs).
    fs : float
        IMU rate (Hz).
    lat, lon, h : float
        Geodetic latitude, longitude (rad) and height (m); ``lon`` and ``h`` default to 0.
    euler : array_like, optional
        Constant attitude [pitch, roll, yaw] (rad), shape (3,); default level, yaw 0.

    Returns
    -------
    MotionTruth
        Constant attitude, zero velocity, fixed position and constant increments over round(duration * fs)
        intervals.
    """
    lat, lon, h = _check_site(lat, lon, h)
    e = check_angles_rad(as_array(euler, "euler", shape=(3,), ndim=1), "euler")
    dt, n = _sample_grid(duration, fs)
    c_nb = dcm_from_euler(e).T
    w_b = c_nb @ earth_rate_n(lat)
    f_b = c_nb @ (-gravity_n(lat, h))
    t = dt * np.arange(n + 1)
    return MotionTruth(
        t=t, dt=dt, q_bn=np.tile(quat_from_euler(e), (n + 1, 1)), vel_n=np.zeros((n + 1, 3)),
        pos=np.tile([lat, lon, h], (n + 1, 1)), dtheta=np.tile(w_b * dt, (n, 1)), dv=np.tile(f_b * dt, (n, 1)),
    )


# ------------------------------------------------------------------------------------ sway
def _sinusoids(amp: np.ndarray, omega: np.ndarray, phase: np.ndarray, t: np.ndarray):
    """Value, first and second derivative of sum_j amp_j sin(omega_j t + phase_j) per channel.

    amp, omega, phase have shape (channels, terms); returns arrays (..., channels). For a
    quadrature grid t of shape (k, m) whose rows share the offsets t[:, i] - t[:, 0], sin and
    cos are evaluated once per row and rotated to the other nodes by the angle-sum formulas.
    """
    t = np.asarray(t, float)
    if t.ndim == 2 and t.shape[1] > 1:
        off = t[0] - t[0, 0]
        base = t[:, 0][:, None, None] * omega + phase  # (k, channels, terms)
        sb, cb = np.sin(base), np.cos(base)
        so, co = np.sin(off[:, None, None] * omega), np.cos(off[:, None, None] * omega)  # (m, ch, terms)
        out = []
        for w_pow, sign_c in ((0, 1.0), (1, 1.0), (2, -1.0)):
            weight = amp * omega**w_pow
            # sum_t weight_t sin(b + o) = sum sb w co + cb w so ;  sum_t weight_t cos(b + o) = sum cb w co - sb w so
            if w_pow == 1:
                val = np.einsum("kct,mct->kmc", cb * weight, co) - np.einsum("kct,mct->kmc", sb * weight, so)
            else:
                val = sign_c * (np.einsum("kct,mct->kmc", sb * weight, co) + np.einsum("kct,mct->kmc", cb * weight, so))
            out.append(val)
        return tuple(out)
    arg = t[..., None, None] * omega + phase
    s, c = np.sin(arg), np.cos(arg)
    return (amp * s).sum(-1), (amp * omega * c).sum(-1), (-amp * omega**2 * s).sum(-1)


def _sway_kinematics(euler0, amp, omega, phase, heave_amp, heave_omega, heave_phase, lat, lon, h,
                     steps: np.ndarray | None = None):
    """Euler angles euler0 + sum of sinusoids (+ settling steps), height h + sum of sinusoids (heave),
    fixed lat/lon. ``steps`` is an (m, 4) array of [t_start, duration, dpitch, droll] rows: each adds
    [dpitch, droll, 0] S((t - t_start)/duration) with the smooth step S of :func:`_smooth_step`."""
    amp, omega, phase = (np.asarray(a, float) for a in (amp, omega, phase))
    heave = tuple(np.atleast_2d(np.asarray(a, float)) for a in (heave_amp, heave_omega, heave_phase))
    steps = np.zeros((0, 4)) if steps is None else np.asarray(steps, float)

    def attitude(t):
        val, rate, _ = _sinusoids(amp, omega, phase, t)
        if steps.shape[0]:
            val, rate = val.copy(), rate.copy()
            for t0, dur, dpitch, droll in steps:
                s, ds, _ = _smooth_step((np.asarray(t, float) - t0) / dur)
                val[..., 0] += dpitch * s
                val[..., 1] += droll * s
                rate[..., 0] += dpitch * ds / dur
                rate[..., 1] += droll * ds / dur
        return euler0 + val, rate

    def navigation(t):
        hv, hd, hdd = _sinusoids(*heave, t)
        shape = np.shape(t)
        pos = np.empty(shape + (3,))
        pos[..., 0], pos[..., 1], pos[..., 2] = lat, lon, h + hv[..., 0]
        v = np.zeros(shape + (3,))
        a = np.zeros(shape + (3,))
        v[..., 2], a[..., 2] = hd[..., 0], hdd[..., 0]
        return pos, v, a

    max_freq = float(max(np.max(np.abs(omega), initial=0.0), np.max(np.abs(heave[1]), initial=0.0),
                         np.max(2.0 * math.pi / steps[:, 1], initial=0.0)))
    breaks = tuple(np.concatenate([steps[:, 0], steps[:, 0] + steps[:, 1]]).tolist())
    return _Kinematics(attitude, navigation, max_freq, breaks)


def ship_sway(duration: float, fs: float, lat: float, lon: float = 0.0, h: float = 0.0,
              euler0=(0.0, 0.0, 0.0), amplitude=(0.0, 0.0, 0.0), period=(8.0, 10.0, 12.0),
              phase=(0.0, 0.0, 0.0), heave_amplitude: float = 0.0, heave_period: float = 6.0,
              heave_phase: float = 0.0) -> MotionTruth:
    """Ship-like swaying base: sinusoidal pitch/roll/yaw about euler0 plus optional heave (Book §5.2).

    euler(t) = euler0 + amplitude * sin(2 pi t / period + phase) per axis [pitch, roll, yaw];
    h(t) = h + heave_amplitude * sin(2 pi t / heave_period + heave_phase). Angles in rad, m, s.

    Parameters
    ----------
    duration : float
        Record length (s), > 0; the number of IMU intervals is round(duration * fs) >= 1.
    fs : float
        IMU rate (Hz), > 0.
    lat : float
        Geodetic latitude (rad), in [-pi/2, pi/2].
    lon : float, optional
        Longitude (rad), in [-2 pi, 2 pi]; default 0.
    h : float, optional
        Height above the ellipsoid (m), in [-1e4, 1e5]; default 0.
    euler0 : array_like, optional
        Mean attitude [pitch, roll, yaw] (rad), shape (3,); default (0, 0, 0).
    amplitude : array_like, optional
        Sway amplitude per Euler angle (rad), shape (3,); default (0, 0, 0) (no sway).
    period : array_like, optional
        Sway period per Euler angle (s), shape (3,), each > 0; default (8, 10, 12).
    phase : array_like, optional
        Sway phase per Euler angle (rad), shape (3,); default (0, 0, 0).
    heave_amplitude : float, optional
        Heave amplitude (m), >= 0; default 0.
    heave_period : float, optional
        Heave period (s), > 0; default 6.
    heave_phase : float, optional
        Heave phase (rad); default 0.

    Returns
    -------
    MotionTruth
        The exact truth over round(duration * fs) intervals.

    Raises
    ------
    ValueError
        If ``lat``/``lon``/``h`` are out of range (a latitude or longitude that is plausible in degrees but not
        in rad is refused as degrees), a ``period`` is not > 0, ``heave_amplitude``
        < 0, ``heave_period`` <= 0, ``duration``/``fs`` are not > 0 or give no sample, or an array has the
        wrong shape or non-finite values, or an angle of ``euler0``/``amplitude`` exceeds 2 pi rad (degrees).
    TypeError
        If an argument is not real numeric.
    """
    lat, lon, h = _check_site(lat, lon, h)
    e0 = check_angles_rad(as_array(euler0, "euler0", ndim=1, shape=(3,)), "euler0")
    amp = check_angles_rad(as_array(amplitude, "amplitude", ndim=1, shape=(3,)), "amplitude")
    per = as_array(period, "period", ndim=1, shape=(3,))
    ph = as_array(phase, "phase", ndim=1, shape=(3,))
    if np.any(per <= 0):
        raise ValueError(f"period must be > 0 s, got {per}")
    check_nonnegative(heave_amplitude, "heave_amplitude")
    check_positive(heave_period, "heave_period")
    omega = 2.0 * math.pi / per
    kin = _sway_kinematics(e0, amp[:, None], omega[:, None], ph[:, None], [[heave_amplitude]],
                           [[2.0 * math.pi / heave_period]], [[float(heave_phase)]], lat, lon, h)
    return _truth(kin, duration, fs)


def _body_rate_derivative(euler: np.ndarray, rate: np.ndarray, acc: np.ndarray) -> np.ndarray:
    """Time derivative of :func:`body_rate_from_euler` (rad/s^2) from the Euler angles and their first and
    second derivatives (product rule on [cg th' - sg ct ps', ga' + st ps', sg th' + cg ct ps'])."""
    st, ct = np.sin(euler[..., 0]), np.cos(euler[..., 0])
    sg, cg = np.sin(euler[..., 1]), np.cos(euler[..., 1])
    dth, dga, dps = rate[..., 0], rate[..., 1], rate[..., 2]
    ath, aga, aps = acc[..., 0], acc[..., 1], acc[..., 2]
    wx = cg * ath - sg * dga * dth - cg * ct * dga * dps + sg * st * dth * dps - sg * ct * aps
    wy = aga + ct * dth * dps + st * aps
    wz = sg * ath + cg * dga * dth - sg * ct * dga * dps - cg * st * dth * dps + cg * ct * aps
    return np.stack([wx, wy, wz], axis=-1)


def moored_ship(duration: float, fs: float, lat: float, lon: float = 0.0, h: float = 0.0,
                euler0=(0.0, 0.0, 0.0), amplitude=(0.0, 0.0, 0.0), period=(8.0, 10.0, 12.0),
                phase=(0.0, 0.0, 0.0), linear_amplitude=(0.0, 0.0, 0.0), linear_period=(9.0, 11.0, 7.0),
                linear_phase=(0.0, 0.0, 0.0), lever_arm=(0.0, 0.0, 0.0)) -> MotionTruth:
    """Moored ship in six degrees of freedom: angular sway, heave/surge/sway of the hull and an IMU
    lever arm, with exact truth (Book §5.2, §5.4.1).

    The hull turns about its rotation centre O like :func:`ship_sway` (euler(t) = euler0 +
    ``amplitude`` sin(2 pi t / ``period`` + ``phase``) per axis [pitch, roll, yaw]). O itself moves
    about its mooring point (lat, lon, h) by

        s(t) = ``linear_amplitude`` sin(2 pi t / ``linear_period`` + ``linear_phase``)   (m, per axis),

    the axes being [sway (starboard, body X), surge (forward, body Y), heave (up)] of the hull's
    *mean* heading (the level frame turned by euler0's yaw). The IMU sits at ``lever_arm`` r (m, body
    axes) from O, so its displacement from the mooring point in local ENU axes is

        d(t) = C_z(yaw0) s(t) + C_bn(t) r,   d' = C_z s' + C_bn [w x] r,
        d''  = C_z s'' + C_bn ([w' x] + [w x]^2) r       (w = omega_nb^b, exact from the Euler rates),

    and its geodetic position lat0 + d_N/(R_M + h), lon0 + d_E/((R_N + h) cos L0), h + d_U (radii at the
    mooring point). Velocity and acceleration are the exact time derivatives of that position (as in
    the other motions), so the increments carry the lever-arm accelerations w' x r + w x (w x r) and
    the linear motion exactly, to the order of the quadrature. All angles in rad.

    Parameters
    ----------
    duration : float
        Record length (s), > 0; the number of IMU intervals is round(duration * fs) >= 1.
    fs : float
        IMU rate (Hz), > 0.
    lat : float
        Latitude of the mooring point (rad), in [-pi/2, pi/2].
    lon : float, optional
        Longitude of the mooring point (rad), in [-2 pi, 2 pi]; default 0.
    h : float, optional
        Height of the mooring point (m), in [-1e4, 1e5]; default 0.
    euler0 : array_like, optional
        Mean attitude [pitch, roll, yaw] (rad), shape (3,); default (0, 0, 0).
    amplitude : array_like, optional
        Angular sway amplitude per Euler angle (rad), shape (3,); default (0, 0, 0).
    period : array_like, optional
        Angular sway period per Euler angle (s), shape (3,), each > 0; default (8, 10, 12).
    phase : array_like, optional
        Angular sway phase per Euler angle (rad), shape (3,); default (0, 0, 0).
    linear_amplitude : array_like, optional
        Amplitude of [sway, surge, heave] of the rotation centre (m), shape (3,), each in [0, 50];
        default (0, 0, 0).
    linear_period : array_like, optional
        Periods of [sway, surge, heave] (s), shape (3,), each > 0; default (9, 11, 7).
    linear_phase : array_like, optional
        Phases of [sway, surge, heave] (rad), shape (3,); default (0, 0, 0).
    lever_arm : array_like, optional
        IMU position r relative to the rotation centre in body axes (m), shape (3,), |r_i| <= 200;
        default (0, 0, 0).

    Returns
    -------
    MotionTruth
        The exact truth of the IMU over round(duration * fs) intervals.

    Raises
    ------
    ValueError
        If ``lat``/``lon``/``h`` are out of range (a latitude or longitude that is plausible in degrees but not
        in rad is refused as degrees), a period is not > 0, a
        ``linear_amplitude`` is negative or > 50 m, a ``lever_arm`` component exceeds 200 m, ``duration``/``fs``
        are not > 0 or give no sample, or an array has the wrong shape or non-finite values, or an angle of
        ``euler0``/``amplitude`` exceeds 2 pi rad (degrees).
    TypeError
        If an argument is not real numeric.
    """
    lat, lon, h = _check_site(lat, lon, h)
    e0 = check_angles_rad(as_array(euler0, "euler0", ndim=1, shape=(3,)), "euler0")
    amp = check_angles_rad(as_array(amplitude, "amplitude", ndim=1, shape=(3,)), "amplitude")
    per = as_array(period, "period", ndim=1, shape=(3,))
    ph = as_array(phase, "phase", ndim=1, shape=(3,))
    lamp = as_array(linear_amplitude, "linear_amplitude", ndim=1, shape=(3,))
    lper = as_array(linear_period, "linear_period", ndim=1, shape=(3,))
    lph = as_array(linear_phase, "linear_phase", ndim=1, shape=(3,))
    r = as_array(lever_arm, "lever_arm", ndim=1, shape=(3,))
    if np.any(per <= 0) or np.any(lper <= 0):
        raise ValueError(f"period and linear_period must be > 0 s, got {per} and {lper}")
    if np.any(lamp < 0):
        raise ValueError(f"linear_amplitude must be >= 0 m, got {lamp}")
    if np.any(np.abs(lamp) > 50.0) or np.any(np.abs(r) > 200.0):
        raise ValueError(f"linear_amplitude (<= 50 m) and lever_arm (<= 200 m) are a ship's motion in metres, got "
                         f"{lamp} and {r}")
    omega, lomega = 2.0 * math.pi / per, 2.0 * math.pi / lper
    cz, sz = math.cos(e0[2]), math.sin(e0[2])
    C_z = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    r_m, r_n, _, _ = _radii_and_slopes(np.asarray(lat))
    scale = np.array([1.0 / (float(r_m) + h), 1.0 / ((float(r_n) + h) * math.cos(lat)), 1.0])   # d_N, d_E, d_U

    def attitude(t):
        val, rate, _ = _sinusoids(amp[:, None], omega[:, None], ph[:, None], t)
        return e0 + val, rate

    def navigation(t):
        val, rate, acc = _sinusoids(amp[:, None], omega[:, None], ph[:, None], t)
        e = e0 + val
        s, s1, s2 = _sinusoids(lamp[:, None], lomega[:, None], lph[:, None], t)
        c_bn = dcm_from_euler(e)
        w = body_rate_from_euler(e, rate)
        w1 = _body_rate_derivative(e, rate, acc)
        wr = np.cross(w, r)
        d0 = s @ C_z.T + c_bn @ r
        d1 = s1 @ C_z.T + np.einsum("...ij,...j->...i", c_bn, wr)
        d2 = s2 @ C_z.T + np.einsum("...ij,...j->...i", c_bn, np.cross(w1, r) + np.cross(w, wr))
        geo = [np.stack([x[..., 1] * scale[0], x[..., 0] * scale[1], x[..., 2]], axis=-1) for x in (d0, d1, d2)]
        pos = geo[0] + np.array([lat, lon, h])
        v_n, a_n = _velocity_from_geodetic(pos, geo[1], geo[2])
        return pos, v_n, a_n

    max_freq = float(max(np.max(omega), np.max(lomega)))
    return _truth(_Kinematics(attitude, navigation, max_freq), duration, fs)


def vehicle_sway(duration: float, fs: float, lat: float, lon: float = 0.0, h: float = 0.0,
                 euler0=(0.0, 0.0, 0.0), rng=None, rocking_rms=(2e-4, 2e-4, 5e-5),
                 rocking_band=(0.2, 2.0), n_rocking: int = 8, engine_freq: float = 25.0,
                 engine_amplitude=(5e-6, 5e-6, 2e-6), engine_heave: float = 2e-5,
                 steps: Sequence = ()) -> MotionTruth:
    """Parked vehicle with the engine running: random low-frequency rocking, engine vibration and
    optional settling steps of people getting in or out (Book §3.1).

    Rocking (wind, people moving inside): for each Euler angle a sum of ``n_rocking`` sinusoids with
    frequencies drawn uniformly in ``rocking_band`` (Hz), random phases and equal amplitudes
    scaled so the angle's RMS is ``rocking_rms`` (rad). Engine: sinusoidal angular vibration
    of ``engine_amplitude`` (rad) at ``engine_freq`` (Hz) and vertical vibration of
    ``engine_heave`` (m). Smooth and analytic, so the truth is exact; drawn from ``rng``.

    ``steps`` : sequence of ``(t_start_s, duration_s, dpitch_rad, droll_rad)``
        Someone gets in or out: from ``t_start_s`` the pitch and roll change by ``dpitch_rad`` and
        ``droll_rad`` and stay changed, settling over ``duration_s`` with the smooth step
        S(u) = u - sin(2 pi u)/(2 pi), u = (t - t_start)/duration in [0, 1] (zero rate at both ends).
        The steps add to the rocking; they draw nothing from ``rng`` (the rocking of a given seed is
        the same with or without them). Their boundaries are quadrature breaks, so the increments
        stay exact whether or not they fall on the sample grid.

    Parameters
    ----------
    duration : float
        Record length (s), > 0; the number of IMU intervals is round(duration * fs) >= 1.
    fs : float
        IMU rate (Hz), > 0.
    lat : float
        Geodetic latitude (rad), in [-pi/2, pi/2].
    lon : float, optional
        Longitude (rad), in [-2 pi, 2 pi]; default 0.
    h : float, optional
        Height above the ellipsoid (m), in [-1e4, 1e5]; default 0.
    euler0 : array_like, optional
        Mean attitude [pitch, roll, yaw] (rad), shape (3,); default (0, 0, 0).
    rng : int, numpy.random.Generator or None, optional
        Seed or generator of the random rocking frequencies and phases; None draws a fresh one.
    rocking_rms : array_like, optional
        RMS of the rocking per Euler angle (rad), shape (3,), each >= 0; default (2e-4, 2e-4, 5e-5).
    rocking_band : array_like, optional
        (f_lo, f_hi) band of the rocking frequencies (Hz), 0 < f_lo < f_hi; default (0.2, 2).
    n_rocking : int, optional
        Number of sinusoids per angle, >= 1; default 8.
    engine_freq : float, optional
        Engine vibration frequency (Hz), > 0; default 25.
    engine_amplitude : array_like, optional
        Angular engine vibration amplitude per Euler angle (rad), shape (3,); default (5e-6, 5e-6, 2e-6).
    engine_heave : float, optional
        Vertical engine vibration amplitude (m), >= 0; default 2e-5.
    steps : sequence of (float, float, float, float), optional
        Settling steps ``(t_start_s, duration_s, dpitch_rad, droll_rad)`` as described above; t_start_s >= 0,
        duration_s > 0, |dpitch_rad|, |droll_rad| <= 0.2 rad; default none.

    Returns
    -------
    MotionTruth
        The exact truth over round(duration * fs) intervals.

    Raises
    ------
    ValueError
        If ``lat``/``lon``/``h`` are out of range (a latitude or longitude that is plausible in degrees but not
        in rad is refused as degrees), a ``rocking_rms`` is negative,
        ``rocking_band`` is not 0 < f_lo < f_hi, ``n_rocking`` < 1, ``engine_freq`` <= 0, ``engine_heave`` < 0,
        a step is out of the ranges above, ``duration``/``fs`` are not > 0 or give no sample, or an array has
        the wrong shape or non-finite values, or an angle of ``euler0`` exceeds 2 pi rad (degrees).
    TypeError
        If an argument is not real numeric, or ``n_rocking`` is not an integer.
    """
    lat, lon, h = _check_site(lat, lon, h)
    gen = as_rng(rng)
    e0 = check_angles_rad(as_array(euler0, "euler0", ndim=1, shape=(3,)), "euler0")
    rms = as_array(rocking_rms, "rocking_rms", ndim=1, shape=(3,))
    band = as_array(rocking_band, "rocking_band", ndim=1, shape=(2,))
    if np.any(rms < 0):
        raise ValueError("rocking_rms must be >= 0")
    if not 0 < band[0] < band[1]:
        raise ValueError(f"rocking_band must be (f_lo, f_hi) with 0 < f_lo < f_hi, got {band}")
    k = check_int(n_rocking, "n_rocking", minimum=1)
    f_eng = check_positive(engine_freq, "engine_freq")
    eng = as_array(engine_amplitude, "engine_amplitude", ndim=1, shape=(3,))
    check_nonnegative(engine_heave, "engine_heave")
    freq = gen.uniform(band[0], band[1], size=(3, k))
    phase = gen.uniform(0.0, 2.0 * math.pi, size=(3, k + 1))
    amp = np.concatenate([np.repeat((rms * math.sqrt(2.0 / k))[:, None], k, axis=1), eng[:, None]], axis=1)
    omega = 2.0 * math.pi * np.concatenate([freq, np.full((3, 1), f_eng)], axis=1)
    step_rows = _check_steps(steps)
    heave_phase = gen.uniform(0.0, 2.0 * math.pi)
    kin = _sway_kinematics(e0, amp, omega, phase, [[engine_heave]], [[2.0 * math.pi * f_eng]],
                           [[heave_phase]], lat, lon, h, steps=step_rows)
    return _truth(kin, duration, fs)


def _check_steps(steps) -> np.ndarray:
    """(m, 4) array of settling steps [t_start_s, duration_s, dpitch_rad, droll_rad], checked."""
    if steps is None or (not isinstance(steps, np.ndarray) and len(steps) == 0):
        return np.zeros((0, 4))
    rows = as_array(steps, "steps", ndim=2, shape=(None, 4))
    if np.any(rows[:, 0] < 0):
        raise ValueError(f"steps: t_start_s must be >= 0 s, got {rows[:, 0]}")
    if np.any(rows[:, 1] <= 0):
        raise ValueError(f"steps: duration_s must be > 0 s, got {rows[:, 1]}")
    if np.any(np.abs(rows[:, 2:]) > 0.2):
        raise ValueError(f"steps: |dpitch_rad| and |droll_rad| must be <= 0.2 rad (a vehicle settling, about "
                         f"11 deg), got {rows[:, 2:].tolist()}: it {DEGREES_HINT}")
    return rows


# ------------------------------------------------------------------------------------ turntable
def _smooth_step(u: np.ndarray):
    """S(u) = u - sin(2 pi u)/(2 pi) on [0, 1] and its derivatives dS/du = 1 - cos(2 pi u), d2S/du2."""
    u = np.clip(u, 0.0, 1.0)
    inside = (u > 0) & (u < 1)
    s = u - np.sin(2 * math.pi * u) / (2 * math.pi)
    ds = np.where(inside, 1.0 - np.cos(2 * math.pi * u), 0.0)
    dds = np.where(inside, 2 * math.pi * np.sin(2 * math.pi * u), 0.0)
    return s, ds, dds


def turntable(positions, dwell: float, slew: float, fs: float, lat: float, lon: float = 0.0,
              h: float = 0.0, pitch: float = 0.0, roll: float = 0.0, base_pitch: float = 0.0,
              base_roll: float = 0.0, base_rate=(0.0, 0.0, 0.0)):
    """Indexing turntable for a multi-position north finder (Book §7.1, §7.3).

    The table (vertical axis) holds each yaw angle of ``positions`` (rad) for ``dwell`` s and
    moves between consecutive positions in ``slew`` s with a smooth S-profile
    (zero rate at both ends). The table top is tilted by ``pitch``/``roll`` (rad) on the table
    axis, so that tilt turns with the table.

    ``base_pitch``/``base_roll`` (rad) tilt the table axis itself in the navigation frame: the base
    frame t, whose z axis is the table axis, is C_nt0 = C_x(base_pitch) C_y(base_roll), and this tilt
    stays fixed in n while the table turns. ``base_rate`` (3,) (rad/s, ENU) turns the base slowly
    (a drifting or settling mount): C_nt(t) = exp([base_rate x] t) C_nt0. Then

        C_bn(t) = C_nt(t) C_z(yaw(t)) C_x(pitch) C_y(roll),   omega_nb^b = omega_tb^b + C_nb base_rate,

    with omega_tb^b the table's own rate; the Euler angles of C_bn and their rates (from omega_nb^b)
    feed the exact-truth quadrature. The table axis plus the top tilt must stay within 90 deg of
    the vertical over the run (the pitch of C_bn stays off +-90 deg).

    Parameters
    ----------
    positions : array_like
        Table yaw angle of each position (rad), shape (n_positions,), n_positions >= 1.
    dwell : float
        Time held at each position (s), > 0.
    slew : float
        Time of each move between positions (s), >= 0; > 0 when there is more than one position.
    fs : float
        IMU rate (Hz), > 0.
    lat : float
        Geodetic latitude (rad), in [-pi/2, pi/2].
    lon : float, optional
        Longitude (rad), in [-2 pi, 2 pi]; default 0.
    h : float, optional
        Height above the ellipsoid (m), in [-1e4, 1e5]; default 0.
    pitch, roll : float, optional
        Tilt of the table top on the table axis (rad), pitch in [-pi/2, pi/2], roll in [-pi, pi]; default 0.
    base_pitch, base_roll : float, optional
        Tilt of the table axis in the navigation frame (rad), each in [-pi/2, pi/2]; default 0.
    base_rate : array_like, optional
        Slow rotation of the base (rad/s, ENU), shape (3,); default (0, 0, 0).

    Returns
    -------
    truth : MotionTruth
        The exact truth over the whole run (n_positions dwells and n_positions - 1 slews).
    windows : (n_positions, 2) int array of [first, last+1] sample indices of each dwell.

    Raises
    ------
    ValueError
        If ``lat``/``lon``/``h`` are out of range (a latitude or longitude that is plausible in degrees but not
        in rad is refused as degrees), ``slew`` is 0 with more than
        one position, ``dwell``/``fs`` are not > 0, ``slew`` < 0, a tilt is out of range (or looks like
        degrees), the base and top tilts together come within 0.01 rad of 90 deg from level over the run, or
        an array has the wrong shape or non-finite values, or a position exceeds 2 pi rad (degrees).
    TypeError
        If an argument is not real numeric.
    """
    pos_arr = check_angles_rad(as_array(positions, "positions", ndim=1, min_len=1), "positions")
    dwell = check_positive(dwell, "dwell")
    slew = check_nonnegative(slew, "slew")
    if pos_arr.size > 1 and slew == 0:
        raise ValueError("slew must be > 0 s when there is more than one position")
    lat, lon, h = _check_site(lat, lon, h)
    fs = check_positive(fs, "fs")
    starts = np.arange(pos_arr.size) * (dwell + slew)  # dwell j covers [starts_j, starts_j + dwell]
    duration = starts[-1] + dwell
    _refuse_degrees(pitch, "pitch", math.pi / 2, 90.0)
    _refuse_degrees(roll, "roll", math.pi, 180.0)
    pitch = check_in_range(pitch, "pitch", -math.pi / 2, math.pi / 2)
    roll = check_in_range(roll, "roll", -math.pi, math.pi)
    base = _turntable_base(base_pitch, base_roll, base_rate, pitch, roll, duration)

    def table(t):
        t = np.asarray(t, float)
        yaw = np.full(t.shape, pos_arr[0])
        rate = np.zeros(t.shape)
        for j in range(1, pos_arr.size):
            u = (t - starts[j - 1] - dwell) / slew
            s, ds, _ = _smooth_step(u)
            yaw = yaw + (pos_arr[j] - pos_arr[j - 1]) * s
            rate = rate + (pos_arr[j] - pos_arr[j - 1]) * ds / slew
        zeros = np.zeros(t.shape)
        return np.stack([zeros + pitch, zeros + roll, yaw], -1), np.stack([zeros, zeros, rate], -1)

    def attitude(t):
        euler, rate = table(t)
        return (euler, rate) if base is None else _on_base(*base, np.asarray(t, float), euler, rate)

    max_freq = 2 * math.pi / slew if slew > 0 else 0.0
    if base is not None:
        max_freq += float(np.linalg.norm(base[1]))
    slew_start = starts[:-1] + dwell
    breaks = tuple(np.concatenate([slew_start, slew_start + slew]).tolist())
    truth = _truth(_Kinematics(attitude, _fixed_position(lat, lon, h), max_freq, breaks), duration, fs)
    first = np.ceil(starts * fs - 1e-9).astype(int)
    last = np.floor((starts + dwell) * fs + 1e-9).astype(int)
    return truth, np.stack([first, np.minimum(last, truth.n)], axis=1)


#: margin (rad) the tilted-base turntable keeps from pitch = +-90 deg, where its Euler rates are singular
_BASE_TILT_MARGIN = 0.01


def _turntable_base(base_pitch, base_roll, base_rate, pitch: float, roll: float, duration: float):
    """Checked base tilt of :func:`turntable`: None for a level, fixed base, else (C_nt0, base_rate)."""
    _refuse_degrees(base_pitch, "base_pitch", math.pi / 2, 90.0)
    _refuse_degrees(base_roll, "base_roll", math.pi / 2, 90.0)
    bp = check_in_range(base_pitch, "base_pitch", -math.pi / 2, math.pi / 2)
    br = check_in_range(base_roll, "base_roll", -math.pi / 2, math.pi / 2)
    w = as_array(base_rate, "base_rate", ndim=1, shape=(3,))
    if bp == 0.0 and br == 0.0 and not np.any(w):
        return None
    # angle of the body z axis from the vertical <= base tilt (growing at most |w_h| per s) + top tilt
    tilt = (math.acos(min(1.0, math.cos(bp) * math.cos(br))) + math.hypot(w[0], w[1]) * duration
            + math.acos(min(1.0, math.cos(pitch) * math.cos(roll))))
    if tilt > math.pi / 2 - _BASE_TILT_MARGIN:
        raise ValueError(f"base_pitch, base_roll, base_rate and the table-top pitch/roll tilt the table top by up to "
                         f"{math.degrees(tilt):.1f} deg from level over the run: must stay below "
                         f"{math.degrees(math.pi / 2 - _BASE_TILT_MARGIN):.1f} deg")
    return dcm_from_euler([bp, br, 0.0]), w


def _on_base(c_nt0: np.ndarray, w_base: np.ndarray, t: np.ndarray, euler: np.ndarray, euler_rate: np.ndarray):
    """Euler angles and Euler rates of C_bn = exp([w_base x] t) C_nt0 C_tb, C_tb the table's attitude ``euler``.

    omega_nb^b = omega_tb^b + C_nb w_base; the Euler rates invert :func:`body_rate_from_euler`:
    theta' = cg w_x + sg w_z, psi' = (cg w_z - sg w_x) / ct, gamma' = w_y - st psi'.
    """
    c_tb = dcm_from_euler(euler)
    c_bn = dcm_from_rotvec(t[..., None] * w_base) @ c_nt0 @ c_tb
    e = euler_from_dcm(c_bn)
    w = body_rate_from_euler(euler, euler_rate) + np.einsum("...ji,j->...i", c_bn, w_base)
    st, ct = np.sin(e[..., 0]), np.cos(e[..., 0])
    sg, cg = np.sin(e[..., 1]), np.cos(e[..., 1])
    yaw_rate = (cg * w[..., 2] - sg * w[..., 0]) / ct
    rate = np.stack([cg * w[..., 0] + sg * w[..., 2], w[..., 1] - st * yaw_rate, yaw_rate], axis=-1)
    return e, rate


# ------------------------------------------------------------------------------------ driven
@dataclass(frozen=True)
class Segment:
    """One leg of a driven trajectory (Book §3.4, §6.4).

    Over ``duration`` s the horizontal speed changes by ``dspeed`` (m/s), the heading by
    ``dheading`` (rad, positive = left turn, i.e. yaw counter-clockwise) and the height by
    ``dheight`` (m), each with the smooth profile S(t/T) = t/T - sin(2 pi t/T)/(2 pi), whose
    rate is zero at both ends, so legs join smoothly. Use the helpers :meth:`accelerate`,
    :meth:`cruise`, :meth:`turn`, :meth:`climb`, or combine changes in one segment.

    Parameters
    ----------
    duration : float
        Length T of the leg (s), > 0.
    dspeed : float, optional
        Change of horizontal speed over the leg (m/s); default 0.
    dheading : float, optional
        Change of heading (rad, positive = left turn); default 0.
    dheight : float, optional
        Change of height (m); default 0.

    Raises
    ------
    ValueError
        If ``duration`` is not > 0, or ``dspeed``, ``dheading`` or ``dheight`` is not finite.
    TypeError
        If a field is not a real number (a bool is refused).
    """

    duration: float
    dspeed: float = 0.0
    dheading: float = 0.0
    dheight: float = 0.0

    def __post_init__(self):
        check_positive(self.duration, "duration")
        for name in ("dspeed", "dheading", "dheight"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Real):
                raise TypeError(f"{name} must be a real number, got {type(v).__name__}")
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v}")

    @classmethod
    def accelerate(cls, duration: float, dspeed: float) -> "Segment":
        """A leg that changes the speed only.

        Parameters
        ----------
        duration : float
            Length of the leg (s), > 0.
        dspeed : float
            Speed change (m/s); negative brakes.

        Returns
        -------
        Segment
            The leg, heading and height unchanged.
        """
        return cls(duration, dspeed=dspeed)

    @classmethod
    def cruise(cls, duration: float) -> "Segment":
        """A leg at constant speed, heading and height.

        Parameters
        ----------
        duration : float
            Length of the leg (s), > 0.

        Returns
        -------
        Segment
            The leg with no changes.
        """
        return cls(duration)

    @classmethod
    def turn(cls, duration: float, dheading: float) -> "Segment":
        """A leg that changes the heading only.

        Parameters
        ----------
        duration : float
            Length of the leg (s), > 0.
        dheading : float
            Heading change (rad, positive = left turn).

        Returns
        -------
        Segment
            The leg, speed and height unchanged.
        """
        return cls(duration, dheading=dheading)

    @classmethod
    def climb(cls, duration: float, dheight: float) -> "Segment":
        """A leg that changes the height only.

        Parameters
        ----------
        duration : float
            Length of the leg (s), > 0.
        dheight : float
            Height change (m); negative descends.

        Returns
        -------
        Segment
            The leg, speed and heading unchanged.
        """
        return cls(duration, dheight=dheight)


def _segment_profiles(segments: Sequence[Segment], speed0: float, heading0: float):
    durations = np.array([s.duration for s in segments])
    starts = np.concatenate(([0.0], np.cumsum(durations)))
    ds = np.array([s.dspeed for s in segments])
    dpsi = np.array([s.dheading for s in segments])
    dh = np.array([s.dheight for s in segments])
    speed_start = speed0 + np.concatenate(([0.0], np.cumsum(ds)))
    psi_start = heading0 + np.concatenate(([0.0], np.cumsum(dpsi)))
    if np.any(speed_start < 0):
        raise ValueError("segments make the speed negative")

    def profiles(t):
        t = np.asarray(t, float)
        j = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(segments) - 1)
        T = durations[j]
        u = (t - starts[j]) / T
        s, d1, d2 = _smooth_step(u)
        speed = speed_start[j] + ds[j] * s
        speed_dot = ds[j] * d1 / T
        psi = psi_start[j] + dpsi[j] * s
        psi_dot = dpsi[j] * d1 / T
        vu = dh[j] * d1 / T
        vu_dot = dh[j] * d2 / T**2
        return speed, speed_dot, psi, psi_dot, vu, vu_dot

    return profiles, float(starts[-1])


def driven(segments: Sequence[Segment], fs: float, lat: float, lon: float = 0.0, h: float = 0.0,
           speed0: float = 0.0, heading0: float = 0.0) -> MotionTruth:
    """Driven trajectory from segments (accelerate, cruise, turn, climb) with exact truth (Book §3.4).

    The body's forward axis points along the horizontal track (yaw = heading, positive west of
    north) and is pitched to the flight-path angle atan2(v_U, v_h); roll is zero. Velocity
    v_n = [-v_h sin psi, v_h cos psi, v_U] and its derivative are analytic; the position is the
    integral of lat' = v_N/(R_M + h), lon' = v_E/((R_N + h) cos L), h' = v_U by an 8th-order
    Dormand-Prince integrator (rtol 1e-12, dense output) segment by segment.

    Parameters
    ----------
    segments : sequence of Segment
        The legs in order, at least one; the run lasts their total duration.
    fs : float
        IMU rate (Hz), > 0.
    lat : float
        Start latitude (rad), in [-pi/2, pi/2].
    lon : float, optional
        Start longitude (rad), in [-2 pi, 2 pi]; default 0.
    h : float, optional
        Start height (m), in [-1e4, 1e5]; default 0.
    speed0 : float, optional
        Initial horizontal speed (m/s), >= 0; default 0 (start at rest).
    heading0 : float, optional
        Initial heading (rad, positive west of north), finite; default 0 (north).

    Returns
    -------
    MotionTruth
        The exact truth over round(total duration * fs) intervals.

    Raises
    ------
    TypeError
        If ``segments`` is empty or holds something other than :class:`Segment`, or a number is not real.
    ValueError
        If the start site is out of range (or looks like degrees), ``speed0`` < 0, ``heading0`` is not
        finite, ``fs`` is not > 0, or the segments make the speed negative.
    """
    from scipy.integrate import solve_ivp  # lazy: scipy.integrate costs ~0.2 s; fogbook.sim loads numpy only

    if not segments or not all(isinstance(s, Segment) for s in segments):
        raise TypeError("segments must be a non-empty sequence of Segment")
    lat, lon, h = _check_site(lat, lon, h)
    speed0 = check_nonnegative(speed0, "speed0")
    heading0 = check_in_range(heading0, "heading0", -math.inf, math.inf)  # finite
    profiles, duration = _segment_profiles(segments, speed0, heading0)

    last = {}

    def velocity(t):
        # attitude() and navigation() are called with the same grid: evaluate it once
        if last.get("t") is t:
            return last["out"]
        out = _velocity(t)
        last.update(t=t, out=out)
        return out

    def _velocity(t):
        sp, spd, psi, psid, vu, vud = profiles(t)
        sn, cs = np.sin(psi), np.cos(psi)
        v = np.stack([-sp * sn, sp * cs, vu], -1)
        a = np.stack([-spd * sn - sp * cs * psid, spd * cs - sp * sn * psid, vud], -1)
        return v, a, sp, spd, psi, psid, vu, vud

    durations = [s.duration for s in segments]
    starts = np.concatenate(([0.0], np.cumsum(durations)))
    sp0 = speed0 + np.concatenate(([0.0], np.cumsum([s.dspeed for s in segments])))
    ps0 = heading0 + np.concatenate(([0.0], np.cumsum([s.dheading for s in segments])))

    def rhs(t, y):
        # scalar twin of velocity() for the integrator (plain floats: ~20x faster per call)
        j = min(max(bisect.bisect_right(starts, t) - 1, 0), len(segments) - 1)
        seg = segments[j]
        u = min(max((t - starts[j]) / seg.duration, 0.0), 1.0)
        shape = u - math.sin(2 * math.pi * u) / (2 * math.pi)
        speed = sp0[j] + seg.dspeed * shape
        psi = ps0[j] + seg.dheading * shape
        vu = seg.dheight * (1.0 - math.cos(2 * math.pi * u)) / seg.duration
        sl = math.sin(y[0])
        w2 = 1.0 - E2 * sl * sl
        r_n = A / math.sqrt(w2)
        r_m = A * (1.0 - E2) / w2**1.5
        return [speed * math.cos(psi) / (r_m + y[2]), -speed * math.sin(psi) / ((r_n + y[2]) * math.cos(y[0])), vu]

    bounds = np.concatenate(([0.0], np.cumsum([s.duration for s in segments])))
    # the sample grid may end just past the last segment (duration * fs rounded up): the motion then
    # cruises on at its final velocity, so integrate the last leg to the last node too
    ends = bounds[1:].copy()
    ends[-1] = max(ends[-1], int(round(duration * check_positive(fs, "fs"))) / fs)
    sols = []
    y0 = [lat, lon, h]
    for a, b in zip(bounds[:-1], ends):
        sol = solve_ivp(rhs, (a, b), y0, method="DOP853", rtol=1e-12, atol=[1e-15, 1e-15, 1e-9], dense_output=True)
        sols.append(sol.sol)
        y0 = sol.y[:, -1]

    def position(t):
        t = np.asarray(t, float)
        flat = t.ravel()
        j = np.clip(np.searchsorted(bounds, flat, side="right") - 1, 0, len(sols) - 1)
        out = np.empty((flat.size, 3))
        for k in np.unique(j):
            sel = j == k
            out[sel] = sols[k](flat[sel]).T
        return out.reshape(t.shape + (3,))

    def attitude(t):
        v, a, sp, spd, psi, psid, vu, vud = velocity(t)
        pitch = np.arctan2(vu, sp)
        den = sp * sp + vu * vu
        pitch_rate = np.where(den > 0, (sp * vud - vu * spd) / np.where(den > 0, den, 1.0), 0.0)
        zeros = np.zeros(np.shape(t))
        return np.stack([pitch, zeros, psi], -1), np.stack([pitch_rate, zeros, psid], -1)

    def navigation(t):
        v, a = velocity(t)[:2]
        return position(t), v, a

    max_freq = 2 * math.pi / min(s.duration for s in segments)
    return _truth(_Kinematics(attitude, navigation, max_freq, tuple(bounds[1:].tolist())), duration, fs)


# ------------------------------------------------------------------------------------ coning
def coning_motion(half_angle: float, cone_rate: float, duration: float, fs: float) -> MotionTruth:
    """Classic coning motion in inertial space (no Earth rate, no gravity) as a MotionTruth (Book §4.9).

    Wraps :class:`fogbook.exact_motion.ConingMotion` (exact closed-form increments). The "navigation"
    frame here is the inertial frame: q_bn holds q_ib, velocity, position and dv are zero.

    Parameters
    ----------
    half_angle : float
        Cone half-angle (rad), in [0, pi/2].
    cone_rate : float
        Coning angular frequency (rad/s).
    duration : float
        Record length (s), > 0; the number of IMU intervals is round(duration * fs) >= 1.
    fs : float
        IMU rate (Hz), > 0.

    Returns
    -------
    MotionTruth
        Inertial attitude q_ib and exact angular increments over round(duration * fs) intervals; velocity,
        position and dv are zero.
    """
    motion = ConingMotion(half_angle, cone_rate)
    dt, n = _sample_grid(duration, fs)
    t = dt * np.arange(n + 1)
    return MotionTruth(t=t, dt=dt, q_bn=motion.q_ib(t), vel_n=np.zeros((n + 1, 3)), pos=np.zeros((n + 1, 3)),
                       dtheta=motion.increments(dt, n), dv=np.zeros((n, 3)))
