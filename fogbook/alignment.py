"""Initial alignment of a strapdown INS: analytic and sway-compensated coarse alignment, inertial-frame
(dynamic) coarse alignment with coning compensation, Kalman fine alignment, gyro-model choice and the
complete self-aligning INS (Book ch. 3 §3.1–§3.4, ch. 5 §5.2–§5.5).

Conventions (the library's): ENU navigation frame n, body frame b (X right, Y forward, Z up),
``C_bn`` maps body to navigation coordinates, Euler angles [pitch, roll, yaw] with
C_bn = C_z(yaw) C_x(pitch) C_y(roll), yaw counter-clockwise from north. Attitude error phi is
defined by ``C_bn_computed = (I - [phi x]) C_bn_true`` (as in :mod:`fogbook.ins_errors`).

At rest the accelerometers measure the reaction to gravity and the gyros the Earth rate::

    f^b = C_nb [0, 0, g],          w^b = C_nb [0, W cos L, W sin L].

**Double-vector (analytic) coarse alignment** (Book §3.1.1; gravity the primary vector): the
navigation axes in body coordinates are

    u_U = f/|f|,  u_E = (w x f)/|w x f|,  u_N = u_U x u_E,    C_bn = [u_E; u_N; u_U]  (rows).

Its errors for accelerometer bias nabla and gyro bias eps (body), projected into n
(nabla^n = C_bn nabla, eps^n = C_bn eps), are, to first order::

    phi_E = -nabla_N / g,   phi_N = nabla_E / g,   phi_U = nabla_E tan L / g - eps_E / (W cos L).

Level accuracy is set by the accelerometers, heading by the east gyro (and, through the tilt,
the east accelerometer); 1/cos L makes heading ill-conditioned near the poles.

**Sway** (Book §3.1.2–§3.1.4): on a rocking vehicle the mean body rate contains the net sway
rotation Delta over the window, a heading error of about -Delta_E / (T W cos L) that falls only
as 1/T, and the mean specific force gives the *mean* tilt, not the tilt at the end. The
compensation tracks the body's rotation relative to the Earth with the gyros (Earth rate taken
off), projects the specific force into the body frame at the end of the window and averages
there: the level error of the sway disappears; the 1/T heading term remains (the gyros cannot
tell a net sway from Earth rate), which is what the inertial-frame method removes. A person
getting in is such a net rotation. In full, the computed north axis follows the horizontal part of
the apparent Earth rate w_ie^n + Delta/T, so (:func:`net_rotation_heading_error`)

    phi_U = -atan2(Delta_E / T, W cos L + Delta_N / T)   (first order: -Delta_E / (T W cos L)),

and the net rotation itself is measured by the gyros once the attitude is known
(:func:`net_rotation_n`): Delta^n = C_bn (sum dtheta - C_nb w_ie^n T).

**Inertial-frame alignment** (Book §5.2, §5.4). With i_b0 / i_n0 the inertial frames frozen at
the start on the body / navigation axes::

    C_bn(t) = C_in0^n(t) · C_ib0^in0 · C_b^ib0(t),

C_b^ib0(t) from the gyro increments (rotation vectors with n-sample coning compensation,
:func:`fogbook.attitude.rotvec_from_increments`), C_in0^n(t) = exp(-[w_ie^n t x]) (Earth
rotation, known), and the constant C_ib0^in0 from the integrated specific force, which
traces gravity's cone in inertial space::

    V^ib0(t) = sum_k C_b^ib0(t_{k-1}) dV'_k   (rotation and sculling compensated),
    V^in0(t) = [t I + (1 - cos Wt)/W^2 [w x] + (t - sin(Wt)/W)/W^2 [w x]^2] [0, 0, g],

either from two instants (double vector at t1 = split * t, t2 = t) or by a least-squares
(Wahba, SVD) fit over all instants (dV' carries the rotation term dtheta x (dtheta x dV)/6 as
well as 1/2 dtheta x dV and the sculling terms).

What is compensated (Book §5.4.1). The *angular* motion of the base, of any size, exactly up to
the coning/sculling algorithm: the gyros carry it. The *linear* motion of the IMU is not: a
velocity u(t) relative to the Earth (heave, surge, sway, the lever arm between the rotation
centre and the IMU) adds u^ib0(t) - u(0) to V^ib0(t), a bounded disturbance next to a heading
signal that grows only as g W cos L t^2 / 2. :func:`inertial_frame_align` has options for it:
position-level vectors P = integral V (:func:`inertial_gravity_position`), the initial velocity
estimated with the rotation (``offset``), a low-pass over the sea's periods (``lowpass``) and the
exact lever-arm term (``lever_arm``, the integral of w' x r + w x (w x r)); a base that drifts
away (non-periodic motion) is not modelled.

**Fine alignment** (Book §3.2, §5.3): a Kalman filter on the phi-angle error model of
:mod:`fogbook.ins_errors` (12 states: phi, dv, eps, nabla; position known) with zero-velocity
measurements, feeding attitude and velocity back after every update. Its steady state is the
observability limit above (level from the accelerometer bias, heading from the east gyro bias).
The gyro error is a random constant or a first-order Markov process (Book §3.3). On a moving base
the true velocity is neither zero nor white: :func:`fine_align` takes the lever arm (given, or as
three states) and a :class:`VelocityDisturbance` (a damped oscillator per axis, six states; its
sigma and period measured by :func:`estimate_velocity_disturbance`); :func:`fine_align_batch` runs
many records at once. The hand-over covariance (Book §5.5) is
:meth:`SelfAlignResult.nav_covariance`.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from . import earth
from .allan import allan_deviation
from .attitude import coning_coefficients, propagate_attitude, rotvec_from_increments, KINDS
from .filters import LinearKF
from .ins_errors import STATE, SensorErrorModel, discretize, error_dynamics, noise_input, noise_psd
from .rotation import dcm_from_quat, dcm_from_rotvec, euler_from_dcm, quat_from_dcm, rotvec_from_dcm, skew
from .strapdown import NavResult, navigate
from .timeseries import fit_ar
from .units import ARCSEC, DEG, DEG_PER_H, from_si
from .validate import as_array, check_choice, check_in_range, check_int, check_nonnegative, check_positive

__all__ = [
    "MAX_LATITUDE",
    "AlignResult",
    "FineAlignResult",
    "SelfAlignResult",
    "GyroModelChoice",
    "coarse_align",
    "coarse_align_errors",
    "attitude_error",
    "net_rotation_n",
    "net_rotation_heading_error",
    "static_align",
    "sway_compensated_align",
    "sway_heading_error",
    "inertial_frame_align",
    "inertial_gravity_velocity",
    "inertial_gravity_position",
    "VelocityDisturbance",
    "estimate_velocity_disturbance",
    "fine_align",
    "fine_align_batch",
    "self_align",
    "navigate_after_alignment",
    "choose_gyro_model",
]

#: highest |latitude| (rad) the double-vector heading is computed at: the heading error grows as
#: 1/cos L (x 11.5 at 85 deg) and Earth rate becomes parallel to gravity at the pole
MAX_LATITUDE = 85.0 * DEG
#: mean body rate (multiples of Earth rate) above which a record is "turning", not static
_MAX_STATIC_RATE = 3.0
#: wander (rad) of the 1-s mean gravity direction: above _SWAY_WARN a static method warns, above
#: _MOVING_TILT it refuses (the base is not still)
_SWAY_WARN, _MOVING_TILT = 1.0e-3, 1.0e-2
#: minimum window lengths (s): static/sway methods average the Earth rate; the inertial-frame method
#: needs gravity to turn in inertial space (W cos L t / 2 ~ 1e-3 rad after 30 s at 34 deg)
MIN_STATIC_S, MIN_INERTIAL_S = 10.0, 30.0
#: predicted net-rotation heading error (rad) above which sway_compensated_align warns: 0.2 deg is above
#: what a FOG's gyros leave a 60-s coarse heading (ARW 0.005 deg/sqrt(h): 0.18 deg) and well above the
#: prediction's own noise (sway_heading_error)
_SWAY_HEADING_WARN = 0.2 * DEG
#: inertial_frame_align: |mean specific force| must be within this fraction of g (the position is fixed), and a
#: gyro tilt excursion above _MAX_TILT_RATIO x the accelerometers' tilt wander warns (degrees, rates as increments)
_GRAVITY_TOL, _MAX_TILT_RATIO = 0.05, 10.0
#: coarse_align refuses a horizontal rate below this fraction of W cos L: the heading is undetermined
_MIN_HORIZONTAL_RATE = 0.01


# ----------------------------------------------------------------------------------------- results
class _EndAttitude:
    """Euler angles of the attitude ``C_bn`` (body -> ENU) a result ends with; mixed into the results below."""

    @property
    def euler(self) -> np.ndarray:
        """(3,) [pitch, roll, yaw] (rad) at the end."""
        return euler_from_dcm(self.C_bn)

    @property
    def pitch(self) -> float:
        """Pitch (rad) at the end."""
        return float(self.euler[0])

    @property
    def roll(self) -> float:
        """Roll (rad) at the end."""
        return float(self.euler[1])

    @property
    def yaw(self) -> float:
        """Yaw (rad, counter-clockwise from north) at the end."""
        return float(self.euler[2])


@dataclass(frozen=True)
class AlignResult(_EndAttitude):
    """Result of a coarse alignment.

    Attributes
    ----------
    method : which method produced it.
    C_bn : (3, 3) attitude at the end of the window (body -> ENU).
    t : (h,) times (s from the record start) of the attitude history.
    euler_history : (h, 3) [pitch, roll, yaw] (rad) estimated with the data up to each time.
    duration : window length used (s).
    euler, pitch, roll, yaw : Euler angles (rad) of C_bn (properties).
    """

    method: str
    C_bn: np.ndarray
    t: np.ndarray
    euler_history: np.ndarray
    duration: float

    def summary(self) -> str:
        """One line: method, duration and the Euler angles (deg).

        Returns
        -------
        str
            The line.
        """
        p, r, y = from_si(self.euler, "deg")
        return (f"{self.method} alignment over {self.duration:.1f} s: pitch {p:.4f} deg, roll {r:.4f} deg, "
                f"yaw {y:.4f} deg")


@dataclass(frozen=True)
class FineAlignResult(_EndAttitude):
    """Result of the Kalman fine alignment.

    Attributes
    ----------
    C_bn : (3, 3) attitude at the end.
    t : (J+1,) filter times (s from the record start).
    euler_history : (J+1, 3) attitude after each update (rad).
    sigma : (J+1, 12) 1-sigma of the states [phi_E, phi_N, phi_U, dv_E, dv_N, dv_U, eps_x..z, nabla_x..z]
        (rad, m/s, rad/s, m/s^2).
    gyro_bias, accel_bias : (3,) final estimates in body axes (rad/s, m/s^2).
    bias_history : (J+1, 6) estimates of [eps, nabla] after each update.
    velocity : (J+1, 3) velocity of the mechanization after feedback (m/s; ~0 at rest).
    gyro_model : "constant" or "markov".
    P : (12, 12) final covariance of [phi, dv, eps, nabla] (the hand-over covariance, Book §5.5), or None.
    lever_arm : (3,) final lever-arm estimate (m, body axes) when it was estimated or given, else None.
    disturbance : (J+1, 3) estimated velocity of the base's periodic motion [E, N, U] (m/s) with a
        :class:`VelocityDisturbance` model, else None.
    euler, pitch, roll, yaw : Euler angles (rad) of C_bn (properties).
    """

    C_bn: np.ndarray
    t: np.ndarray
    euler_history: np.ndarray
    sigma: np.ndarray
    gyro_bias: np.ndarray
    accel_bias: np.ndarray
    bias_history: np.ndarray
    velocity: np.ndarray
    gyro_model: str
    P: np.ndarray | None = None
    lever_arm: np.ndarray | None = None
    disturbance: np.ndarray | None = None

    @property
    def attitude_sigma(self) -> np.ndarray:
        """(3,) final 1-sigma of [phi_E, phi_N, phi_U] (rad)."""
        return self.sigma[-1, :3]

    def summary(self) -> str:
        """One line: gyro model, end time, the Euler angles and the attitude 1-sigma.

        Returns
        -------
        str
            The line.
        """
        p, r, y = from_si(self.euler, "deg")
        s = from_si(self.attitude_sigma, "arcsec")
        return (f"fine alignment ({self.gyro_model} gyro model) to t = {self.t[-1]:.1f} s: pitch {p:.4f}, "
                f"roll {r:.4f}, yaw {y:.4f} deg; 1-sigma phi_E {s[0]:.1f}, phi_N {s[1]:.1f}, phi_U {s[2]:.1f} arcsec")


@dataclass(frozen=True)
class SelfAlignResult(_EndAttitude):
    """A complete self-alignment (Book §5.5): coarse stage, fine stage and the hand-over attitude.

    Attributes
    ----------
    C_bn : (3, 3) final attitude; pitch, roll, yaw (rad) the same as Euler angles.
    t_end : time (s from the record start) the attitude refers to; navigation starts there.
    n_used : number of IMU samples consumed (navigation starts at sample n_used).
    coarse : the coarse :class:`AlignResult`.
    fine : :class:`FineAlignResult` or None.
    sigma : (3,) 1-sigma of the attitude error (rad) from the filter (NaN without fine alignment).
    gyro_bias, accel_bias : (3,) bias estimates (zeros without fine alignment).
    """

    C_bn: np.ndarray
    t_end: float
    n_used: int
    coarse: AlignResult
    fine: FineAlignResult | None
    sigma: np.ndarray
    gyro_bias: np.ndarray
    accel_bias: np.ndarray

    @property
    def q_bn(self) -> np.ndarray:
        """(4,) attitude quaternion body -> ENU (scalar first), the att0 of the hand-over."""
        return quat_from_dcm(self.C_bn)

    def nav_covariance(self, pos_sigma=(0.0, 0.0, 0.0)) -> np.ndarray:
        """(15, 15) initial covariance of the navigation that follows (Book §5.5 hand-over).

        In the order of :data:`fogbook.ins_errors.STATE`: the fine filter's final covariance of [phi, dv, eps, nabla]
        with its cross terms, and the position variances.

        Parameters
        ----------
        pos_sigma : (3,) array_like
            1-sigma [dL (rad), dlambda (rad), dh (m)] (the alignment's position was given: default zero).

        Returns
        -------
        numpy.ndarray
            (15, 15) P0.

        Raises
        ------
        ValueError
            Without a fine stage.
        """
        if self.fine is None or self.fine.P is None:
            raise ValueError("nav_covariance needs a fine (Kalman) stage: self_align(..., fine='kalman')")
        ps = as_array(pos_sigma, "pos_sigma", ndim=1, shape=(3,))
        P = np.zeros((STATE.size, STATE.size))
        P[np.ix_(_IDX, _IDX)] = self.fine.P
        P[STATE.dpos, STATE.dpos] = np.diag(ps**2)
        return P

    def summary(self) -> str:
        """One line: the methods, the end time and the Euler angles (deg).

        Returns
        -------
        str
            The line.
        """
        p, r, y = from_si(self.euler, "deg")
        return (f"self-alignment ({self.coarse.method} + {'kalman' if self.fine else 'none'}) at t = "
                f"{self.t_end:.1f} s: pitch {p:.4f}, roll {r:.4f}, yaw {y:.4f} deg")


@dataclass(frozen=True)
class GyroModelChoice:
    """Evidence for the gyro error model of the alignment filter (Book §3.3).

    Attributes
    ----------
    block_s : averaging block (s) of the bias series the AR(1) model is fitted to.
    ar1 : (3,) lag-1 coefficient of that series per axis.
    tau_s : (3,) Markov correlation time implied, -block_s / ln(ar1) (inf when ar1 <= 0 or >= 1).
    allan_tau, allan_adev : Allan deviation of each axis (rad/s).
    min_adev_tau_s : (3,) tau where the Allan deviation is smallest.
    window_s : the alignment window the choice is for.
    model : "markov" when the Allan deviation rises significantly inside the window, "constant" when it
        does not and the record reaches tau >= window, else "undecided" (see :func:`choose_gyro_model`).
    """

    block_s: float
    ar1: np.ndarray
    tau_s: np.ndarray
    allan_tau: np.ndarray
    allan_adev: np.ndarray
    min_adev_tau_s: np.ndarray
    window_s: float
    model: str

    def summary(self) -> str:
        """One line: the AR(1) of the block means, the Allan minimum and the model chosen.

        Returns
        -------
        str
            The line.
        """
        tau = ", ".join("inf" if not np.isfinite(x) else f"{x:.0f}" for x in self.tau_s)
        return (f"AR(1) of {self.block_s:.0f}-s bias means: phi1 = {np.round(self.ar1, 3)}, tau = [{tau}] s; "
                f"Allan minimum at {np.round(self.min_adev_tau_s, 0)} s; window {self.window_s:.0f} s -> {self.model}")


# ----------------------------------------------------------------------------------------- checks
def _check_lat(lat) -> float:
    lat = float(earth.check_enu_latitude(as_array(lat, "lat", ndim=0), "lat"))
    if abs(lat) > MAX_LATITUDE:
        raise ValueError(f"lat = {math.degrees(lat):.2f} deg is within {90 - math.degrees(MAX_LATITUDE):.0f} deg "
                         "of a pole: Earth rate is nearly parallel to gravity and the heading error grows as "
                         "1/cos L; self-alignment is not possible there (use an external heading reference)")
    return lat


def _check_record(dtheta, dv, dt, min_duration: float, method: str) -> tuple[np.ndarray, np.ndarray, float]:
    dtheta = as_array(dtheta, "dtheta", ndim=2, shape=(None, 3))
    dv = as_array(dv, "dv", ndim=2, shape=(None, 3))
    if dv.shape != dtheta.shape:
        raise ValueError(f"dv must have the same shape as dtheta {dtheta.shape}, got {dv.shape}")
    dt = check_positive(dt, "dt")
    if dt > 1.0:
        raise ValueError(f"dt = {dt} s is longer than 1 s: give the IMU interval in seconds (10 ms is 0.01)")
    T = dtheta.shape[0] * dt
    if T < min_duration:
        raise ValueError(f"the window is {T:.3g} s long; {method} needs at least {min_duration:g} s "
                         "(give a longer record)")
    return dtheta, dv, dt


def _check_gravity(f_norm: float, g: float) -> None:
    if not 0.9 * g < f_norm < 1.1 * g:
        raise ValueError(f"mean specific force is {f_norm:.4g} m/s^2, expected about g = {g:.4g}: dv must be "
                         "velocity increments in m/s of a (nearly) static IMU")


def _check_inertial_units(dtheta: np.ndarray, dv: np.ndarray, dt: float, lat: float, h: float) -> None:
    """Units of an inertial-frame record, from 1-s block sums (rad, m/s):

    * the mean magnitude of the 1-s mean specific forces must be g(lat, h) within 5 % (raise: dv is not
      velocity increments in m/s per sample — rates, g units);
    * gyros and accelerometers must agree on how much the body tilts: the horizontal excursion of the gyro
      angle (cumulative sum with the mean rate taken off, the part across the mean specific force) more than
      10 x the accelerometers' tilt wander (at least 1e-3 rad) warns — dtheta in degrees reads 57.3 x, rates
      given as increments 1/dt x; correct records of sways, coning and the real RLG record give 0.9-2
      (an IMU far above the roll centre, whose lever-arm acceleration cancels its tilt, may also warn);
    * on a still base (tilt wander below 1e-3 rad) the horizontal mean rate must be at most 3 x Earth rate
      (it is W cos L; in degrees 57.3 x that).
    """
    k = max(1, min(dv.shape[0], int(round(1.0 / dt))))
    m = dv.shape[0] // k
    fb = dv[: m * k].reshape(m, k, 3).sum(axis=1)
    tb = dtheta[: m * k].reshape(m, k, 3).sum(axis=1)
    f_norm = float(np.mean(np.linalg.norm(fb, axis=1))) / (k * dt)
    g = float(earth.normal_gravity(lat, h))
    if abs(f_norm - g) > _GRAVITY_TOL * g:
        raise ValueError(f"dv: the mean specific force is {f_norm:.4g} m/s^2, expected g = {g:.4g} m/s^2 within "
                         f"{_GRAVITY_TOL:.0%} (the IMU stays at one place): dv must be velocity increments in m/s "
                         f"per sample (not rates in m/s^2, not g units), dt = {dt:g} s the sample interval")
    u = fb.sum(axis=0) / np.linalg.norm(fb.sum(axis=0))
    wander = float(np.max(np.arccos(np.clip(fb @ u / np.linalg.norm(fb, axis=1), -1.0, 1.0))))
    T = m * k * dt
    cum = np.cumsum(tb, axis=0) - np.outer(k * dt * np.arange(1, m + 1), tb.sum(axis=0) / T)
    excursion = float(np.max(np.linalg.norm(cum - np.outer(cum @ u, u), axis=1)))
    w_h = float(np.linalg.norm(np.cross(tb.sum(axis=0), u))) / T
    hint = (f"dtheta {earth.DEGREES_HINT}, or holds rates instead of increments (x 1/dt); dtheta must be angle "
            "increments in rad per sample")
    if excursion > _MAX_TILT_RATIO * max(wander, _SWAY_WARN):
        warnings.warn(f"dtheta: the gyros turn the body {excursion:.3g} rad across gravity, the accelerometers see "
                      f"its direction wander by {wander:.3g} rad: {hint} (an IMU high above the roll centre may "
                      "ignore this warning)", stacklevel=3)
    elif wander < _SWAY_WARN and w_h > _MAX_STATIC_RATE * earth.OMEGA_IE:
        warnings.warn(f"dtheta: the base is still but its horizontal mean rate is {w_h / earth.OMEGA_IE:.0f} x "
                      f"Earth rate ({from_si(w_h, 'deg/h'):.3g} deg/h; expected W cos L = "
                      f"{from_si(earth.OMEGA_IE * math.cos(lat), 'deg/h'):.3g} deg/h): {hint}", stacklevel=3)


def _tilt_wander(dv: np.ndarray, dt: float) -> float:
    """Largest angle (rad) between 1-s mean specific forces and the overall mean."""
    k = max(1, int(round(1.0 / dt)))
    m = dv.shape[0] // k
    blocks = dv[: m * k].reshape(m, k, 3).sum(axis=1) if m >= 1 else dv.sum(axis=0, keepdims=True)
    mean = dv.sum(axis=0)
    cosang = blocks @ mean / (np.linalg.norm(blocks, axis=1) * np.linalg.norm(mean))
    return float(np.max(np.arccos(np.clip(cosang, -1.0, 1.0))))


# ----------------------------------------------------------------------------------------- analytic coarse
def _triad_rows(f: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Rows [u_E; u_N; u_U] of the double-vector construction (vectorised over leading axes)."""
    u_u = f / np.linalg.norm(f, axis=-1, keepdims=True)
    e = np.cross(w, f)
    u_e = e / np.linalg.norm(e, axis=-1, keepdims=True)
    u_n = np.cross(u_u, u_e)
    return np.stack([u_e, u_n, u_u], axis=-2)


def coarse_align(f_b, w_b, lat) -> np.ndarray:
    """Analytic (double-vector, gravity-primary) coarse alignment on a static base (Book §3.1.1).

    Parameters
    ----------
    f_b : (3,) mean specific force in body axes (m/s^2).
    w_b : (3,) mean body angular rate (rad/s).
    lat : latitude (rad).

    Returns
    -------
    C_bn : (3, 3) with rows u_E = (w x f)/|w x f|, u_N = u_U x u_E, u_U = f/|f| (body coordinates).

    Raises
    ------
    ValueError
        When f is not about g, the rate is not about Earth rate (a moving or turning record, or wrong units),
        the rate has (almost) no part across f (below 1 % of the horizontal Earth rate W cos L, e.g.
        ``w_b = 0``: the east axis w x f, and with it the heading, is undetermined) or lat is within 5 deg of
        a pole.
    """
    f = as_array(f_b, "f_b", ndim=1, shape=(3,))
    w = as_array(w_b, "w_b", ndim=1, shape=(3,))
    lat = _check_lat(lat)
    _check_gravity(float(np.linalg.norm(f)), float(earth.normal_gravity(lat)))
    wn = float(np.linalg.norm(w))
    if wn > _MAX_STATIC_RATE * earth.OMEGA_IE:
        raise ValueError(f"mean body rate {from_si(wn, 'deg/h'):.3g} deg/h is more than {_MAX_STATIC_RATE:g}x Earth "
                         "rate: the base is turning (or w_b is not in rad/s); use inertial_frame_align for a "
                         "moving base")
    across = float(np.linalg.norm(np.cross(w, f)) / np.linalg.norm(f))
    if across < _MIN_HORIZONTAL_RATE * earth.OMEGA_IE * math.cos(lat):
        raise ValueError(f"w_b has {from_si(across, 'deg/h'):.3g} deg/h across the specific force, below "
                         f"{_MIN_HORIZONTAL_RATE:.0%} of the horizontal Earth rate W cos L = "
                         f"{from_si(earth.OMEGA_IE * math.cos(lat), 'deg/h'):.3g} deg/h: the heading is undetermined; "
                         "w_b must be the mean gyro rate in rad/s (Earth rate included), not zero or bias-removed")
    return _triad_rows(f, w)


def coarse_align_errors(C_bn, accel_bias, gyro_bias, lat, g: float | None = None) -> np.ndarray:
    """First-order attitude errors [phi_E, phi_N, phi_U] (rad) of :func:`coarse_align` (Book §3.1.1).

    phi_E = -nabla_N/g, phi_N = nabla_E/g, phi_U = nabla_E tan L/g - eps_E/(W cos L), with
    nabla^n = C_bn nabla^b and eps^n = C_bn eps^b.

    Parameters
    ----------
    C_bn : (3, 3) array_like
        The attitude.
    accel_bias : (3,) array_like
        Accelerometer bias in body axes (m/s^2).
    gyro_bias : (3,) array_like
        Gyro bias in body axes (rad/s).
    lat : float
        Latitude (rad).
    g : float, optional
        Gravity; default normal gravity at lat.

    Returns
    -------
    numpy.ndarray
        (3,) phi (rad).
    """
    C = as_array(C_bn, "C_bn", ndim=2, shape=(3, 3))
    lat = _check_lat(lat)
    g = float(earth.normal_gravity(lat)) if g is None else check_positive(g, "g")
    na = C @ as_array(accel_bias, "accel_bias", ndim=1, shape=(3,))
    ep = C @ as_array(gyro_bias, "gyro_bias", ndim=1, shape=(3,))
    return np.array([-na[1] / g, na[0] / g,
                     na[0] * math.tan(lat) / g - ep[0] / (earth.OMEGA_IE * math.cos(lat))])


def attitude_error(C_bn, C_bn_true) -> np.ndarray:
    """phi (rad, ENU) with C_bn = (I - [phi x]) C_bn_true, exactly: phi = rotvec(C_bn_true C_bn^T).

    Parameters
    ----------
    C_bn : (..., 3, 3) array_like
        The computed attitude.
    C_bn_true : (..., 3, 3) array_like
        The true attitude.

    Returns
    -------
    numpy.ndarray
        (..., 3) phi; broadcasts over leading axes.
    """
    C = as_array(C_bn, "C_bn", shape=(3, 3))
    Ct = as_array(C_bn_true, "C_bn_true", shape=(3, 3))
    return rotvec_from_dcm(Ct @ np.swapaxes(C, -1, -2))


def net_rotation_n(dtheta, dt, lat, C_bn) -> np.ndarray:
    """Net rotation of the body relative to the Earth over a record, in navigation axes (Book §3.1.2).

    Delta^n = C_bn (sum_k dtheta_k - C_bn^T w_ie^n T): the gyro sum with the Earth rate taken off,
    projected with an attitude ``C_bn`` known independently (e.g. :func:`inertial_frame_align`, the
    attitude at the end of the record); ``dtheta`` in rad, ``dt`` in s, ``lat`` in rad. Its two errors are
    both of *first* order in the motion, not of order |Delta|^2:

    * the Earth rate is taken off with the end attitude, so the time t_b the body spends in its earlier
      attitude leaves about |Delta| W t_b (0.2 % of |Delta| per 30 s; a step about east at 34 deg:
      0.87 |Delta| W t_b, measured);
    * the gyro sum equals the net rotation vector only while the rotation axis stays put: a path that turns
      about changing axes adds its coning term 1/2 sum alpha x dtheta, of the order of the area the motion
      sweeps — for a sway of amplitude a (rad) on two axes out of phase, angular frequency Omega, up to
      about a^2 Omega T / 2, which grows with T and remains when the net rotation itself is zero (0.05 deg
      on three axes at one 10-s period: 1.9e-5 rad over 60 s with Delta = 0, measured).

    Parameters
    ----------
    dtheta : (N, 3) array_like
        Gyro angle increments per sample (rad), body axes.
    dt : float
        Sample interval (s).
    lat : float
        Latitude (rad), |lat| <= :data:`MAX_LATITUDE`.
    C_bn : (3, 3) array_like
        Attitude body -> ENU (at the end of the record).

    Returns
    -------
    numpy.ndarray
        (3,) Delta^n [E, N, U] (rad).
    """
    th = as_array(dtheta, "dtheta", ndim=2, shape=(None, 3))
    dt = check_positive(dt, "dt")
    lat = _check_lat(lat)
    C = as_array(C_bn, "C_bn", ndim=2, shape=(3, 3))
    T = th.shape[0] * dt
    return C @ (th.sum(axis=0) - C.T @ earth.earth_rate_n(lat) * T)


def net_rotation_heading_error(delta_n, duration, lat) -> float:
    """Heading error phi_U (rad) a net rotation ``delta_n`` (rad, ENU) over ``duration`` s gives a coarse
    alignment that reads the Earth rate from the gyro sums (static or sway-compensated; Book §3.1.2):

        phi_U = -atan2(Delta_E / T, W cos L + Delta_N / T),

    the angle between the horizontal apparent Earth rate w_ie^n + Delta/T and north; first order
    -Delta_E / (T W cos L). The yaw estimate is off by -phi_U.

    Parameters
    ----------
    delta_n : (3,) array_like
        Net rotation Delta [E, N, U] (rad).
    duration : float
        Window length T (s).
    lat : float
        Latitude (rad), |lat| <= :data:`MAX_LATITUDE`.

    Returns
    -------
    float
        phi_U (rad).
    """
    d = as_array(delta_n, "delta_n", ndim=1, shape=(3,))
    T = check_positive(duration, "duration")
    lat = _check_lat(lat)
    return float(-math.atan2(d[0] / T, earth.OMEGA_IE * math.cos(lat) + d[1] / T))


# ----------------------------------------------------------------------------------------- static and sway
def _history_ends(n: int, dt: float, step: float, min_time: float) -> np.ndarray:
    """Node indices of an attitude history: every ``step`` s (at least one node apart) from ``min_time``
    on, and always the last node ``n`` (nodes k at times k * dt)."""
    k = max(1, int(round(step / dt)))
    ends = np.arange(k, n + 1, k)
    ends = ends[ends * dt >= min_time - 1e-9]
    if ends.size == 0 or ends[-1] != n:
        ends = np.append(ends, n)
    return ends


def _block_history(dtheta, dv, dt, step: float, min_time: float, estimate) -> tuple[np.ndarray, np.ndarray]:
    """Times k*step >= min_time and the Euler angles of ``estimate(n_samples)`` at each."""
    ends = _history_ends(dtheta.shape[0], dt, step, min_time)
    return ends * dt, np.stack([euler_from_dcm(estimate(int(e))) for e in ends])


def static_align(dtheta, dv, dt, lat, *, history_step: float = 10.0, check_motion: bool = True) -> AlignResult:
    """Analytic coarse alignment from the window means of a static record (Book §3.1.1).

    f = sum(dv)/T and w = sum(dtheta)/T go into :func:`coarse_align`. The attitude history holds
    the estimate from the data up to each multiple of ``history_step`` (s).

    With ``check_motion`` the record is screened: a 1-s mean gravity direction that wanders by
    more than 1e-2 rad from the mean raises ``ValueError`` (the base moves); more than 1e-3 rad
    warns that the sway corrupts the result (use :func:`sway_compensated_align` or
    :func:`inertial_frame_align`).

    Parameters
    ----------
    dtheta : (N, 3) array_like
        Gyro angle increments per sample (rad), body axes.
    dv : (N, 3) array_like
        Velocity increments per sample (m/s), body axes, the shape of ``dtheta``.
    dt : float
        IMU sample interval (s), at most 1 s.
    lat : float
        Latitude (rad), |lat| <= :data:`MAX_LATITUDE`.
    history_step : float
        Spacing (s) of the attitude history; default 10 s.
    check_motion : bool
        Screen the record for motion (above) and check it with :func:`coarse_align`; default True.

    Returns
    -------
    AlignResult
        Method "static", the attitude at the end, its history and the window length.

    Raises
    ------
    ValueError
        If the gravity direction wanders by more than 1e-2 rad (with ``check_motion``); through the checks, if ``dv``
        differs from ``dtheta`` in shape, ``dt`` is not in (0, 1] s, the window is shorter than 10 s, or ``lat`` is
        within 5 deg of a pole, the record holds NaN, or (with ``check_motion``) :func:`coarse_align` refuses it.
    """
    dtheta, dv, dt = _check_record(dtheta, dv, dt, MIN_STATIC_S, "static_align")
    lat = _check_lat(lat)
    if check_motion:
        wander = _tilt_wander(dv, dt)
        if wander > _MOVING_TILT:
            raise ValueError(f"the gravity direction wanders by {math.degrees(wander):.2f} deg over the window: the "
                             "base is moving; a static method needs a still (or only rocking) base — use "
                             "inertial_frame_align / self_align, or choose a stationary window")
        if wander > _SWAY_WARN:
            warnings.warn(f"the base sways (gravity direction wanders by {wander / ARCSEC:.0f} arcsec): static_align "
                          "returns the mean attitude and a sway-corrupted heading; use sway_compensated_align or "
                          "inertial_frame_align", stacklevel=2)
    T = dtheta.shape[0] * dt

    if check_motion:
        coarse_align(dv.sum(0) / T, dtheta.sum(0) / T, lat)        # raises for a turning base or non-gravity

    def estimate(n):
        return _triad_rows(dv[:n].sum(0), dtheta[:n].sum(0))

    t, hist = _block_history(dtheta, dv, dt, history_step, min(MIN_STATIC_S, T), estimate)
    return AlignResult("static", estimate(dtheta.shape[0]), t, hist, T)


def _cycle_increments(dtheta: np.ndarray, dv: np.ndarray, n: int, coning: str):
    """Per-cycle rotation vector (coning-compensated) and velocity increment with rotation and sculling
    compensation, both in the body frame at the cycle start (Book §4.5; sculling dual of the coning term):

        phi = rotvec_from_increments(dtheta, n),
        dV' = sum dv + 1/2 sum dtheta x sum dv + 1/6 sum dtheta x (sum dtheta x sum dv)
              + (sum_i k_i dth_i) x dv_n + (sum_i k_i dv_i) x dth_n,

    the rotation compensation to third order as in :func:`fogbook.strapdown.velocity_increment` (the
    1/6 term is the second-order part of rotating dv into the cycle-start frame; without it the
    inertial-frame alignment keeps an error second order in the update interval n dt).
    """
    m = dtheta.shape[0] // n
    th = dtheta[: m * n].reshape(m, n, 3)
    vv = dv[: m * n].reshape(m, n, 3)
    phi = rotvec_from_increments(dtheta[: m * n], n, kind=coning)
    dth, dvs = th.sum(axis=1), vv.sum(axis=1)
    dV = dvs + 0.5 * np.cross(dth, dvs) + np.cross(dth, np.cross(dth, dvs)) / 6.0
    if n >= 2:
        k = np.array([float(c) for c in coning_coefficients(n, kind=coning)])
        kth = np.einsum("i,mic->mc", k, th[:, :-1])
        kdv = np.einsum("i,mic->mc", k, vv[:, :-1])
        dV = dV + np.cross(kth, vv[:, -1]) + np.cross(kdv, th[:, -1])
    return phi, dV


def _body_tracking(dtheta, dv, n, coning):
    """C_b^ib0 at the m+1 cycle nodes and the specific-force increments dV^ib0 of each cycle."""
    phi, dV = _cycle_increments(dtheta, dv, n, coning)
    C = dcm_from_quat(propagate_attitude(np.array([1.0, 0.0, 0.0, 0.0]), phi))
    return C, np.einsum("kij,kj->ki", C[:-1], dV)


def _net_tilt_heading(dtheta, dv, dt, lat, n, coning, level_window, iterations: int = 3):
    """(phi_U, Delta_h^n) of :func:`sway_heading_error` on a checked record (see there)."""
    N = dtheta.shape[0] - dtheta.shape[0] % n
    th, v = dtheta[:N], dv[:N]
    m = N // n
    k = max(1, min(m, int(round(level_window / (n * dt)))))
    w_n = earth.earth_rate_n(lat)
    C0 = _triad_rows(v.sum(0), th.sum(0))
    C, phi_u, d_n = C0, 0.0, np.zeros(3)
    for _ in range(iterations):
        C_track, dV0 = _body_tracking(th - (C.T @ w_n) * dt, v, n, coning)     # Earth-fixed, in b(0)
        f0 = dV0[:k].sum(axis=0)                                              # first level window, b(0)
        f1 = C_track[-1].T @ dV0[m - k:].sum(axis=0)                          # last level window, b(T)
        d_n = C @ np.cross(f1 / np.linalg.norm(f1), f0 / np.linalg.norm(f0))  # tilt change, nav axes
        phi_u = net_rotation_heading_error(d_n, N * dt, lat)
        C = dcm_from_rotvec(np.array([0.0, 0.0, phi_u])) @ C0                 # heading corrected, again
    return phi_u, d_n


def sway_heading_error(dtheta, dv, dt, lat, *, n_samples: int = 2, coning: str = "optimal",
                       level_window: float = 20.0) -> float:
    """Heading error phi_U (rad) that the net rotation over a record gives the gyro-sum heading of
    :func:`static_align` and :func:`sway_compensated_align`, predicted from the accelerometers (Book §3.1.2,
    §3.1.4).

    The gyros cannot tell a net rotation Delta from Earth rate, but its level part is a change of tilt,
    which the accelerometers see: the specific force of the first and of the last ``level_window`` s,
    each projected by the gyro tracking (Earth rate taken off) into the body frame at its own end of the
    record, gives the gravity direction u(0) and u(T) in body axes, Delta_h^b = u(T) x u(0), and
    phi_U = :func:`net_rotation_heading_error` (C_bn Delta_h^b, T, lat). The Earth rate is taken off with the
    predicted heading, three times (the first pass, with the uncorrected heading, gives about
    (1 - level_window / T) of the error). A window of whole sway periods gives ~0; the error it misses is
    the gyro sum's own coning term (see :func:`net_rotation_n`), and the vertical part of Delta, which does
    not move the heading. It assumes the sway's linear accelerations average out over ``level_window``;
    it is a first-order prediction, reliable below about 10 deg (above, it says only "large").

    Parameters
    ----------
    dtheta : (N, 3) array_like
        Gyro angle increments per sample (rad), body axes.
    dv : (N, 3) array_like
        Velocity increments per sample (m/s), body axes, the shape of ``dtheta``.
    dt : float
        IMU sample interval (s), at most 1 s.
    lat : float
        Latitude (rad), |lat| <= :data:`MAX_LATITUDE`.
    n_samples : int
        Samples per coning-compensated update of the tracking (>= 1); default 2.
    coning : {"optimal", "taylor"}
        Coning coefficients (:data:`fogbook.attitude.KINDS`).
    level_window : float
        Length (s) of the first and last specific-force windows; default 20 s.

    Returns
    -------
    float
        Predicted phi_U (rad).

    Raises
    ------
    ValueError
        Through the checks, if ``dv`` differs from ``dtheta`` in shape, ``dt`` is not in (0, 1] s, the window is shorter
        than 10 s, or ``lat`` is within 5 deg of a pole, ``n_samples``, ``coning`` or ``level_window`` is invalid, or
        the mean specific force is not about g.
    """
    dtheta, dv, dt = _check_record(dtheta, dv, dt, MIN_STATIC_S, "sway_heading_error")
    lat = _check_lat(lat)
    n = check_int(n_samples, "n_samples", minimum=1)
    check_choice(coning, "coning", KINDS)
    level_window = check_positive(level_window, "level_window")
    _check_gravity(float(np.linalg.norm(dv.sum(0))) / (dtheta.shape[0] * dt), float(earth.normal_gravity(lat)))
    return float(_net_tilt_heading(dtheta, dv, dt, lat, n, coning, level_window)[0])


def sway_compensated_align(dtheta, dv, dt, lat, *, n_samples: int = 2, coning: str = "optimal",
                           level_window: float = 20.0, history_step: float = 10.0,
                           check_heading: bool = True) -> AlignResult:
    """Coarse alignment with the vehicle sway compensated by the gyros (Book §3.1.3–§3.1.4).

    1. A first analytic alignment from the window means gives the Earth rate in body axes
       w_ie^b = C_nb w_ie^n.
    2. The body's rotation relative to the Earth is tracked from the gyro increments with the
       Earth rate taken off (dtheta - w_ie^b dt, n-sample coning compensation), giving
       C_b(t)^b(T) to the body frame at the end of the window.
    3. The specific force of the last ``level_window`` seconds is projected into b(T) and
       averaged: the tilt at the end, free of the sway.
    4. Heading by the double vector with the mean gyro rate in b(T) (its net-sway error
       ~ Delta_E/(T W cos L) remains; see the module docstring).

    The level depends on the heading: the step-1 heading error dpsi leaves an Earth-rate error of
    W cos L dpsi in the tracking, which tilts the projected specific force by W cos L dpsi (T - t); averaged
    over ``level_window`` that is a level error phi_E of about -W cos L dpsi level_window / 2 — 2.2 arcsec
    per degree of heading error at 34 deg with the 20-s default, 44 arcsec for 20 deg. It is part of the
    method (the Earth rate can only be taken off with the heading one has), not removed by any window;
    a shorter ``level_window`` trades it for less averaging of noise and sway accelerations.

    With ``check_heading`` the net rotation over the window is predicted from the accelerometers
    (:func:`sway_heading_error`) and a heading error above 0.2 deg warns: it appears when the window is not
    a whole number of sway periods (or the vehicle settled), and is then tens of degrees for a sway of
    0.05 deg. Raises like :func:`static_align` (but accepts sway of any size: the rotation is tracked).

    Parameters
    ----------
    dtheta : (N, 3) array_like
        Gyro angle increments per sample (rad), body axes.
    dv : (N, 3) array_like
        Velocity increments per sample (m/s), body axes, the shape of ``dtheta``.
    dt : float
        IMU sample interval (s), at most 1 s.
    lat : float
        Latitude (rad), |lat| <= :data:`MAX_LATITUDE`.
    n_samples : int
        Samples per coning-compensated update of the tracking (>= 1); default 2.
    coning : {"optimal", "taylor"}
        Coning coefficients (:data:`fogbook.attitude.KINDS`).
    level_window : float
        Length (s) of the specific-force average at the end of the window; default 20 s.
    history_step : float
        Spacing (s) of the attitude history; default 10 s.
    check_heading : bool
        Predict the net-rotation heading error and warn above 0.2 deg; default True.

    Returns
    -------
    AlignResult
        Method "sway-compensated", the attitude at the end, its history and the window length.

    Raises
    ------
    ValueError
        Through the checks, if ``dv`` differs from ``dtheta`` in shape, ``dt`` is not in (0, 1] s, the window is shorter
        than 10 s, or ``lat`` is within 5 deg of a pole, an option is invalid, or the mean specific force is not about
        g.
    """
    dtheta, dv, dt = _check_record(dtheta, dv, dt, MIN_STATIC_S, "sway_compensated_align")
    lat = _check_lat(lat)
    n = check_int(n_samples, "n_samples", minimum=1)
    check_choice(coning, "coning", KINDS)
    level_window = check_positive(level_window, "level_window")
    w_n = earth.earth_rate_n(lat)
    T = dtheta.shape[0] * dt

    def estimate(N):
        N -= N % n
        th, v = dtheta[:N], dv[:N]
        C0 = _triad_rows(v.sum(0), th.sum(0))
        w_b = C0.T @ w_n
        C_track, _ = _body_tracking(th - w_b * dt, v, n, coning)          # C_b(k)^b(0), Earth-fixed
        C_end = np.swapaxes(C_track, -1, -2)[-1]                           # b(0) -> b(T)
        to_end = np.einsum("ij,kjl->kil", C_end, C_track[:-1])             # C_b(k)^b(T)
        m = N // n
        first = max(0, m - int(round(level_window / (n * dt))))
        vsum = v.reshape(m, n, 3).sum(axis=1)
        f_end = np.einsum("kij,kj->i", to_end[first:], vsum[first:])
        w_end = np.einsum("kij,kj->i", to_end, th.reshape(m, n, 3).sum(axis=1))
        return _triad_rows(f_end, w_end)

    _check_gravity(float(np.linalg.norm(dv.sum(0))) / T, float(earth.normal_gravity(lat)))
    if check_heading:
        phi_u, d_n = _net_tilt_heading(dtheta, dv, dt, lat, n, coning, level_window)
        if abs(phi_u) > _SWAY_HEADING_WARN:
            lvl = earth.OMEGA_IE * math.cos(lat) * abs(phi_u) * min(level_window, T) / 2.0
            warnings.warn(f"the body's tilt changed by {np.linalg.norm(d_n) / ARCSEC:.0f} arcsec over the {T:.0f}-s "
                          "window (a net rotation: not a whole number of sway periods, or the vehicle settled); the "
                          f"gyro sums read it as Earth rate and the heading is off by about {math.degrees(phi_u):.2f} "
                          f"deg (sway_heading_error), the level by about {lvl / ARCSEC:.0f} arcsec: choose a window of "
                          "whole sway periods or use inertial_frame_align", stacklevel=2)
    t, hist = _block_history(dtheta, dv, dt, history_step, min(MIN_STATIC_S, T), estimate)
    return AlignResult("sway-compensated", estimate(dtheta.shape[0]), t, hist, T)


# ----------------------------------------------------------------------------------------- inertial frame
def inertial_gravity_velocity(t, lat, h: float = 0.0) -> np.ndarray:
    """V^in0(t) = integral_0^t C_n^in0(tau) [0, 0, g] dtau (m/s), closed form (Book §5.2.1).

    C_n^in0(tau) = exp([w tau x]) with w = w_ie^n = [0, W cos L, W sin L]:
    V = [t I + (1 - cos Wt)/W^2 [w x] + (t - sin(Wt)/W)/W^2 [w x]^2] [0, 0, g].

    Parameters
    ----------
    t : array_like
        Times since the start (s), any shape (...).
    lat : float
        Latitude (rad).
    h : float
        Height (m) for normal gravity; default 0.

    Returns
    -------
    numpy.ndarray
        (..., 3) V^in0(t) (m/s).
    """
    t = as_array(t, "t")
    lat = float(earth.check_enu_latitude(lat, "lat"))
    W = earth.OMEGA_IE
    w = earth.earth_rate_n(lat)
    K = skew(w)
    fz = np.array([0.0, 0.0, float(earth.normal_gravity(lat, h))])
    a = (1.0 - np.cos(W * t)) / W**2
    b = (t - np.sin(W * t) / W) / W**2
    return t[..., None] * fz + a[..., None] * (K @ fz) + b[..., None] * (K @ K @ fz)


def _rotation_about(w: np.ndarray, t: np.ndarray) -> np.ndarray:
    """exp([w t x]) for each t (Rodrigues)."""
    return dcm_from_rotvec(np.asarray(t, float)[..., None] * w)


def _wahba(B: np.ndarray) -> np.ndarray:
    """Rotation A maximising trace(A^T B) (Wahba's problem, SVD): A = U diag(1, 1, det U det V) V^T."""
    U, _, Vt = np.linalg.svd(B)
    d = np.linalg.det(U) * np.linalg.det(Vt)
    D = np.zeros(B.shape)
    D[..., 0, 0] = D[..., 1, 1] = 1.0
    D[..., 2, 2] = d
    return U @ D @ Vt


def _double_vector(a1, a2, b1, b2) -> np.ndarray:
    """Rotation A with A b1 = a1 exactly in direction and A b2 as close to a2 as possible (triad)."""
    def triad(v1, v2):
        u1 = v1 / np.linalg.norm(v1, axis=-1, keepdims=True)
        c = np.cross(v1, v2)
        u2 = c / np.linalg.norm(c, axis=-1, keepdims=True)
        return np.stack([u1, u2, np.cross(u1, u2)], axis=-1)   # columns
    return triad(a1, a2) @ np.swapaxes(triad(b1, b2), -1, -2)


def inertial_gravity_position(t, lat, h: float = 0.0) -> np.ndarray:
    """P^in0(t) = integral_0^t V^in0(tau) dtau (m), the position-level gravity vector, closed form (Book §5.2.1
    integrated once more):

    P = [t^2/2 I + (t - sin(Wt)/W)/W^2 [w x] + (t^2/2 - (1 - cos Wt)/W^2)/W^2 [w x]^2] [0, 0, g].

    Parameters
    ----------
    t : array_like
        Times since the start (s), any shape (...).
    lat : float
        Latitude (rad).
    h : float
        Height (m) for normal gravity; default 0.

    Returns
    -------
    numpy.ndarray
        (..., 3) P^in0(t) (m).
    """
    t = as_array(t, "t")
    lat = float(earth.check_enu_latitude(lat, "lat"))
    W = earth.OMEGA_IE
    w = earth.earth_rate_n(lat)
    K = skew(w)
    fz = np.array([0.0, 0.0, float(earth.normal_gravity(lat, h))])
    x = W * t
    # x - sin x and x^2/2 - (1 - cos x) cancel for small x (hours of Earth rotation are x < 0.3): Taylor series
    # there (8 terms: error below x^19/19! relative), the closed forms beyond
    small = np.abs(x) < 0.5
    xs = np.where(small, x, 0.0)
    s1 = sum((-1) ** k * xs ** (2 * k + 3) / math.factorial(2 * k + 3) for k in range(8))
    s2 = sum((-1) ** k * xs ** (2 * k + 4) / math.factorial(2 * k + 4) for k in range(8))
    a = np.where(small, s1, x - np.sin(x)) / W**3
    b = np.where(small, s2, 0.5 * x**2 - 2.0 * np.sin(0.5 * x) ** 2) / W**4
    return (0.5 * t**2)[..., None] * fz + a[..., None] * (K @ fz) + b[..., None] * (K @ K @ fz)


def _node_rates(dtheta: np.ndarray, dt: float, n: int, m: int) -> np.ndarray:
    """(m+1, 3) body rate omega_ib^b (rad/s) at the cycle nodes k n dt: the mean of the two sample rates
    either side of the node (second order in dt), extrapolated linearly at the two ends."""
    w = dtheta[: m * n] / dt
    if w.shape[0] < 2:
        return np.repeat(w[:1], m + 1, axis=0)
    idx = n * np.arange(m + 1)
    out = np.empty((m + 1, 3))
    inner = idx[1:-1]
    out[1:-1] = 0.5 * (w[inner - 1] + w[inner])
    out[0] = 1.5 * w[0] - 0.5 * w[1]
    out[-1] = 1.5 * w[-1] - 0.5 * w[-2]
    return out


def _lowpass3(Y: np.ndarray, k: int) -> np.ndarray:
    """Three cascaded k-point moving averages along axis 0 ('valid' part only: len(Y) - 3 (k - 1) rows)."""
    for _ in range(3):
        c = np.concatenate([np.zeros((1,) + Y.shape[1:]), np.cumsum(Y, axis=0)])
        Y = (c[k:] - c[:-k]) / k
    return Y


def _fit_rotation(Y_n: np.ndarray, Y_b: np.ndarray, t: np.ndarray, degree: int) -> np.ndarray:
    """Rotation A minimising sum_k |Y_n(t_k) - A (Y_b(t_k) - c(t_k))|^2 with c a polynomial of ``degree``
    (-1: none) in t, per axis: the polynomial is projected out of both sides, then Wahba."""
    if degree >= 0:
        s = (t - t[0]) / max(t[-1] - t[0], 1e-300)
        Q, _ = np.linalg.qr(np.stack([s**j for j in range(degree + 1)], axis=1))
        Y_n = Y_n - Q @ (Q.T @ Y_n)
        Y_b = Y_b - Q @ (Q.T @ Y_b)
    return _wahba(Y_n.T @ Y_b)


_OBSERVATIONS = ("velocity", "position")


def inertial_frame_align(dtheta, dv, dt, lat, *, h: float = 0.0, n_samples: int = 2, coning: str = "optimal",
                         fit: str = "two-point", split: float = 0.5, history_step: float = 5.0,
                         min_time: float = MIN_INERTIAL_S, observation: str = "velocity", offset: bool = False,
                         lowpass: float | None = None, lever_arm=None) -> AlignResult:
    """Inertial-frame (dynamic) coarse alignment on a moving base (Book §5.2, coning compensation §5.4,
    error sources §5.4.1).

    C_bn(t) = C_in0^n(t) C_ib0^in0 C_b^ib0(t) (module docstring). ``fit="two-point"`` solves
    C_ib0^in0 by the double vector from the observation vectors at split * t and t; ``fit="wahba"`` by
    the least-squares rotation over all cycle instants up to t. ``n_samples`` (1–5) and ``coning``
    choose the coning compensation of the body attitude (``n_samples=1``: none) and the sculling of dV.

    What is compensated. The angular motion (sway of any size) exactly, up to the coning/sculling
    algorithm: the gyros carry it. *Linear* motion of the IMU is not sensed apart from gravity: a velocity
    u(t) of the IMU relative to the Earth adds u^ib0(t) - u(0) to V^ib0(t), a bounded disturbance next to
    a horizontal signal that grows only as g W cos L t^2 / 2 (4.3 m/s after 120 s at 34 deg) — 5 cm of
    horizontal oscillation costs degrees of heading with the default vectors. The options make the
    vectors robust to it:

    ``observation="position"``
        use P(t) = integral of V (closed form :func:`inertial_gravity_position` on the navigation side,
        trapezoidal sums of V^ib0 on the body side): the disturbance becomes the bounded displacement
        d(t) - d(0) - u(0) t while the signal grows as t^3.
    ``offset=True`` (``fit="wahba"`` only)
        estimate the unknown initial velocity -u(0) (velocity vectors: a constant per axis) or
        -d(0) - u(0) t (position vectors: constant + linear) with the rotation, by projecting that
        polynomial out of both sides before the Wahba fit.
    ``lowpass`` (s)
        filter both sides with three cascaded moving averages of ``lowpass`` s (a linear filter commutes
        with the constant rotation): a periodic disturbance of period P is attenuated by
        |sinc(lowpass / P)|^3; the first 3 * lowpass s of the window are used up by the filter.
    ``lever_arm`` (3,) m, body axes
        the IMU's offset r from the rotation centre; its motion is removed exactly: the integral of the
        lever-arm acceleration w' x r + w x (w x r) in i_b0 is C_b^ib0(t) (w(t) x r) - w(0) x r
        (velocity vectors; w the gyro rate at the node) or (C_b^ib0(t) - I) r - t w(0) x r (position).
        Without it the lever arm is one more bounded periodic disturbance (handled by the options above).

    Still left: the centre's own periodic motion that survives the filter and the fit (it falls fast with
    the window), and a non-periodic drift of the base (a ship that moves off) is not modelled.

    The history holds the estimate from the data up to each multiple of ``history_step`` from
    ``min_time`` on (the attitude at that time). Raises ``ValueError`` for windows shorter than
    ``min_time`` (default 30 s: gravity must turn in inertial space; with ``lowpass`` the history starts
    once 10 s of filtered data exist, and a window shorter than 3 lowpass + 10 s raises), NaN, lat near a
    pole, and when the mean of the 1-s mean specific forces is not g within 5 % (dv not in m/s per sample:
    rates, g units); warns when the gyros and the accelerometers
    disagree on the tilt by more than 10 x, or a still base turns at more than 3 x Earth rate
    horizontally (dtheta in degrees reads 57.3 x, rates given as increments 1/dt x).

    Parameters
    ----------
    dtheta : (N, 3) array_like
        Gyro angle increments per sample (rad), body axes.
    dv : (N, 3) array_like
        Velocity increments per sample (m/s), body axes, the shape of ``dtheta``.
    dt : float
        IMU sample interval (s), at most 1 s.
    lat : float
        Latitude (rad), |lat| <= :data:`MAX_LATITUDE`.
    h : float
        Height (m) for normal gravity; default 0.
    n_samples : int
        Samples per coning-compensated cycle, 1..5 (1: no coning compensation); default 2.
    coning : {"optimal", "taylor"}
        Coning coefficients (:data:`fogbook.attitude.KINDS`).
    fit : {"two-point", "wahba"}
        Double vector at split * t and t, or the least-squares rotation over all instants.
    split : float
        Earlier instant of the two-point fit as a fraction of t, in [0.05, 0.95]; default 0.5.
    history_step : float
        Spacing (s) of the attitude history; default 5 s.
    min_time : float
        Shortest window (s) and start of the history; default :data:`MIN_INERTIAL_S` (30 s).
    observation : {"velocity", "position"}
        Observation vectors V or P = integral V.
    offset : bool
        Estimate the initial velocity (and displacement) with the rotation; needs ``fit="wahba"``.
    lowpass : float, optional
        Length (s) of the three cascaded moving averages; None: no filter.
    lever_arm : (3,) array_like, optional
        IMU offset from the rotation centre (m, body axes); None: not compensated.

    Returns
    -------
    AlignResult
        Method "inertial-frame (...)" naming the options, the attitude at the end, its history and the
        window length.

    Raises
    ------
    ValueError
        If ``n_samples`` > 5, ``offset`` is given without ``fit="wahba"``, or ``lowpass`` leaves less than 10 s of
        filtered data; through the checks, if ``dv`` differs from ``dtheta`` in shape, ``dt`` is not in (0, 1] s, the
        window is shorter than ``min_time``, or ``lat`` is within 5 deg of a pole, the mean specific force is not g
        within 5 %, or an option is out of range.
    """
    min_time = check_positive(min_time, "min_time")
    dtheta, dv, dt = _check_record(dtheta, dv, dt, min_time, "inertial_frame_align")
    lat = _check_lat(lat)
    h = float(as_array(h, "h", ndim=0))
    _check_inertial_units(dtheta, dv, dt, lat, h)
    n = check_int(n_samples, "n_samples", minimum=1)
    if n > 5:
        raise ValueError(f"n_samples must be 1..5, got {n}")
    check_choice(coning, "coning", KINDS)
    check_choice(fit, "fit", ("two-point", "wahba"))
    check_choice(observation, "observation", _OBSERVATIONS)
    split = check_in_range(split, "split", 0.05, 0.95)
    history_step = check_positive(history_step, "history_step")
    if offset and fit != "wahba":
        raise ValueError("offset=True estimates the initial velocity with the rotation: it needs fit='wahba'")
    r = None if lever_arm is None else as_array(lever_arm, "lever_arm", ndim=1, shape=(3,))
    T = n * dt
    C_b, dV_i = _body_tracking(dtheta, dv, n, coning)
    m = dV_i.shape[0]
    V_b = np.concatenate([np.zeros((1, 3)), np.cumsum(dV_i, axis=0)])        # V^ib0 at the nodes
    t_nodes = T * np.arange(m + 1)
    w_n = earth.earth_rate_n(lat)
    ends = _history_ends(m, T, history_step, min_time)
    C_in_n = np.swapaxes(_rotation_about(w_n, t_nodes[ends]), -1, -2)
    plain = observation == "velocity" and not offset and lowpass is None and r is None
    if plain:                                                                # the book's vectors, vectorised
        V_n = inertial_gravity_velocity(t_nodes, lat, h)
        if fit == "two-point":
            mid = np.maximum(1, np.round(split * ends).astype(int))
            A = _double_vector(V_n[mid], V_n[ends], V_b[mid], V_b[ends])
        else:
            B = np.cumsum(np.einsum("ki,kj->kij", V_n, V_b), axis=0)
            A = _wahba(B[ends])
        C_hist = C_in_n @ A @ C_b[ends]
        return AlignResult(f"inertial-frame ({fit})", C_hist[-1], t_nodes[ends], euler_from_dcm(C_hist), t_nodes[-1])
    if r is not None:
        wr = np.cross(_node_rates(dtheta, dt, n, m), r)                      # w x r at the nodes (body axes)
        w0r = wr[0]
    if observation == "velocity":
        Y_n = inertial_gravity_velocity(t_nodes, lat, h)
        Y_b = V_b
        if r is not None:
            Y_b = Y_b - np.einsum("kij,kj->ki", C_b, wr) + w0r
        degree = 0
    else:
        Y_n = inertial_gravity_position(t_nodes, lat, h)
        Y_b = np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * (V_b[1:] + V_b[:-1]) * T, axis=0)])
        if r is not None:
            Y_b = Y_b - (np.einsum("kij,j->ki", C_b, r) - r) + t_nodes[:, None] * w0r
        degree = 1
    degree = degree if offset else -1
    t_f, lag = t_nodes, 0
    if lowpass is not None:
        k = max(1, int(round(check_positive(lowpass, "lowpass") / T)))
        lag = 3 * (k - 1)
        keep = ends - lag >= max(4, int(round(10.0 / T)))          # 10 s of filtered data at least
        if not np.any(keep):
            raise ValueError(f"lowpass = {lowpass:g} s uses up {lag * T:.1f} s of the {m * T:.1f}-s window, which "
                             "leaves less than 10 s of filtered data: give a longer record or shorten lowpass")
        ends, C_in_n = ends[keep], C_in_n[keep]                   # history only where the filter has data
        Y_n, Y_b, t_f = _lowpass3(Y_n, k), _lowpass3(Y_b, k), _lowpass3(t_nodes[:, None], k)[:, 0]
    A = np.empty((ends.size, 3, 3))
    for i, e in enumerate(ends):
        last = e - lag + 1                                       # filtered rows that use data up to node e only
        if fit == "two-point":
            j1, j2 = max(1, int(round(split * (last - 1)))), last - 1
            A[i] = _double_vector(Y_n[j1], Y_n[j2], Y_b[j1], Y_b[j2])
        else:
            A[i] = _fit_rotation(Y_n[:last], Y_b[:last], t_f[:last], degree)
    C_hist = C_in_n @ A @ C_b[ends]
    parts = [fit, observation] + (["offset"] if offset else []) + ([f"low-pass {lowpass:g} s"] if lowpass else []) \
        + (["lever arm"] if r is not None else [])
    return AlignResult(f"inertial-frame ({', '.join(parts)})", C_hist[-1], t_nodes[ends], euler_from_dcm(C_hist),
                       t_nodes[-1])


# ----------------------------------------------------------------------------------------- fine alignment
#: phi, dv, eps, nabla of the 15-state model (position known: dropped), and their slices in the 12-state filter
_IDX = np.r_[STATE.phi, STATE.dv, STATE.sensors]
_PHI, _DV, _EPS, _NABLA = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12)


def _interval_kernels(C_b, dV_i, t_mid, w_n, per: int):
    """K_j (3, 3, 3) with sum_k C_in0^n(t_k) A dV^ib0_k = einsum('iab,ab->i', K_j, A) per filter interval j,
    plus the mean body attitude relative to i_b0 at each interval's middle."""
    m = dV_i.shape[0]
    J = m // per
    C_in_n = np.swapaxes(_rotation_about(w_n, t_mid[: J * per]), -1, -2)
    K = np.einsum("kia,kb->kiab", C_in_n, dV_i[: J * per]).reshape(J, per, 3, 3, 3).sum(axis=1)
    return K, J


@dataclass(frozen=True)
class VelocityDisturbance:
    """Second-order (damped-oscillator) model of the periodic velocity of a moving base, per ENU axis.

    For the fine alignment (Book §5.3 on the base of §5.4.1: a moored ship's heave, surge and sway). Per axis the
    IMU's true velocity u (m/s) is the output of  p' = u,  u' = -w0^2 p - 2 zeta w0 u + w (w white, PSD
    q = 4 zeta w0 sigma^2, so u is stationary with 1-sigma ``sigma`` and p, the displacement, with sigma / w0):
    a band of power around the natural period and none at zero frequency, where the alignment's own signals live.

    Attributes
    ----------
    period : float
        Natural period 2 pi / w0 (s).
    sigma : (3,) tuple or float
        1-sigma of u per axis (m/s), >= 0.
    damping : float
        zeta (0.05–2; the default 0.5 spreads the model over about a factor 2 in period, for a sea of several
        periods).

    Raises
    ------
    ValueError
        For a negative sigma (or a period or damping out of range).
    """

    period: float
    sigma: tuple
    damping: float = 0.5

    def __post_init__(self) -> None:
        check_positive(self.period, "period")
        s = np.broadcast_to(as_array(self.sigma, "sigma"), (3,))
        if np.any(s < 0):
            raise ValueError(f"sigma must be >= 0 m/s, got {s}")
        check_in_range(self.damping, "damping", 0.05, 2.0)

    @property
    def sigma_vector(self) -> np.ndarray:
        """(3,) velocity 1-sigma [E, N, U] (m/s)."""
        return np.broadcast_to(np.asarray(self.sigma, float), (3,)).copy()

    def model(self):
        """The model's state space.

        Returns
        -------
        F : (6, 6) numpy.ndarray
            Dynamics of the states [p_E, u_E, p_N, u_N, p_U, u_U].
        G : (6, 3) numpy.ndarray
            Noise input.
        Qc : (3, 3) numpy.ndarray
            Noise PSD.
        P0 : (6, 6) numpy.ndarray
            Stationary covariance.
        """
        w0 = 2.0 * math.pi / self.period
        z = float(self.damping)
        s = self.sigma_vector
        F, G = np.zeros((6, 6)), np.zeros((6, 3))
        for i in range(3):
            F[2 * i, 2 * i + 1] = 1.0
            F[2 * i + 1, 2 * i], F[2 * i + 1, 2 * i + 1] = -w0**2, -2.0 * z * w0
            G[2 * i + 1, i] = 1.0
        Qc = np.diag(4.0 * z * w0 * s**2)
        P0 = np.diag(np.ravel(np.stack([(s / w0) ** 2, s**2], axis=1)))
        return F, G, Qc, P0


def estimate_velocity_disturbance(dtheta, dv, dt, lat, C_bn, *, h: float = 0.0, n_samples: int = 2,
                                  coning: str = "optimal", lever_arm=None, damping: float = 0.5,
                                  min_sigma: float = 1e-3) -> VelocityDisturbance:
    """A :class:`VelocityDisturbance` measured from the record of a coarse alignment (Book §5.4.1).

    With the attitude ``C_bn`` at the end of the record (e.g. :func:`inertial_frame_align` with the robust
    options), the integrated specific force in i_b0 is predicted as A^T V^in0(t); what is left, A V^ib0(t) -
    V^in0(t) ~ u^n(t) - u(0), is the base's velocity (minus its lever-arm part, removed when ``lever_arm``
    is given), plus a slow polynomial from the attitude error, which a quadratic per axis takes off. Its
    RMS per ENU axis is ``sigma`` (at least ``min_sigma``) and its mean period 2 pi sqrt(<u^2> / <u'^2>)
    over the three axes the ``period`` (clipped to [4 n dt, T/3]).

    Parameters
    ----------
    dtheta : (N, 3) array_like
        Gyro angle increments per sample (rad), body axes.
    dv : (N, 3) array_like
        Velocity increments per sample (m/s), body axes, the shape of ``dtheta``.
    dt : float
        IMU sample interval (s), at most 1 s.
    lat : float
        Latitude (rad), |lat| <= :data:`MAX_LATITUDE`.
    C_bn : (3, 3) array_like
        Attitude body -> ENU at the end of the record.
    h : float
        Height (m) for normal gravity; default 0.
    n_samples : int
        Samples per coning-compensated cycle (>= 1); default 2.
    coning : {"optimal", "taylor"}
        Coning coefficients (:data:`fogbook.attitude.KINDS`).
    lever_arm : (3,) array_like, optional
        IMU offset from the rotation centre (m, body axes), whose velocity is removed; None: not removed.
    damping : float
        Damping ratio of the returned model; default 0.5.
    min_sigma : float
        Lower bound of ``sigma`` (m/s); default 1e-3.

    Returns
    -------
    VelocityDisturbance
        The measured period and sigma with ``damping``.

    Raises
    ------
    ValueError
        Through the checks, if ``dv`` differs from ``dtheta`` in shape, ``dt`` is not in (0, 1] s, the window is shorter
        than 30 s, or ``lat`` is within 5 deg of a pole, or an argument is out of range.
    """
    dtheta, dv, dt = _check_record(dtheta, dv, dt, MIN_INERTIAL_S, "estimate_velocity_disturbance")
    lat = _check_lat(lat)
    C = as_array(C_bn, "C_bn", ndim=2, shape=(3, 3))
    n = check_int(n_samples, "n_samples", minimum=1)
    check_positive(min_sigma, "min_sigma")
    T = n * dt
    C_b, dV_i = _body_tracking(dtheta, dv, n, coning)
    m = dV_i.shape[0]
    V_b = np.concatenate([np.zeros((1, 3)), np.cumsum(dV_i, axis=0)])
    t = T * np.arange(m + 1)
    if lever_arm is not None:
        r = as_array(lever_arm, "lever_arm", ndim=1, shape=(3,))
        w = _node_rates(dtheta, dt, n, m)
        V_b = V_b - np.einsum("kij,kj->ki", C_b, np.cross(w, r)) + np.cross(w[0], r)
    w_n = earth.earth_rate_n(lat)
    A = _rotation_about(w_n, t[-1]) @ C @ C_b[-1].T
    res = V_b @ A.T - inertial_gravity_velocity(t, lat, h)
    s = t / t[-1]
    Q, _ = np.linalg.qr(np.stack([np.ones_like(s), s, s**2], axis=1))
    res = res - Q @ (Q.T @ res)
    sigma = np.maximum(np.sqrt(np.mean(res**2, axis=0)), min_sigma)
    rate = np.diff(res, axis=0) / T
    ms, ms_rate = float(np.sum(res**2)), float(np.sum(rate**2))
    period = 2.0 * math.pi * math.sqrt(ms / ms_rate) if ms_rate > 0 else 10.0
    return VelocityDisturbance(float(np.clip(period, 4 * T, t[-1] / 3)), tuple(sigma), damping)


#: fine_align's plausibility bounds: (argument, bound in SI, SI unit, datasheet unit, why)
_FINE_LIMITS = (
    ("gyro_bias_sigma", earth.OMEGA_IE, "rad/s", "deg/h", "the Earth rate, 15 deg/h: a gyro with a larger bias "
     "cannot sense it"),
    ("arw", 1e-3, "rad/sqrt(s)", "deg/sqrt(h)", "3.4 deg/sqrt(h): the 300-s mean would be as uncertain as the Earth rate"),
    ("accel_bias_sigma", 0.1 * 9.80665, "m/s^2", "ug", "0.1 g"),
    ("vrw", 1e-2, "m/s/sqrt(s)", "ug/sqrt(Hz)", "about 1000 ug/sqrt(Hz)"),
)


def fine_align(dtheta, dv, dt, lat, C_bn0, *, h: float = 0.0, t0: float = 0.0, n_samples: int = 2,
               coning: str = "optimal", kf_step: float = 1.0, gyro_model: str = "constant",
               gyro_tc: float = 300.0, arw: float = 0.0, vrw: float = 0.0, gyro_bias_sigma: float = 0.01 * DEG_PER_H,
               accel_bias_sigma: float = 1e-3, att_sigma=(1e-3, 1e-3, 1e-2), vel_noise: float = 0.01,
               g: float | None = None, lever_arm=None, estimate_lever_arm: bool = False,
               lever_arm_sigma: float = 1.0, disturbance: VelocityDisturbance | None = None) -> FineAlignResult:
    """Kalman fine alignment with zero-velocity measurements (Book §3.2, §5.3; gyro model §3.3; moving base §5.4.1).

    The mechanization runs from ``C_bn0`` (the coarse attitude at the record start) at a fixed,
    known position: C_bn(t) = C_in0^n(t) A C_b^ib0(t), velocity
    v += sum C_bn dV' + (g^n - 2 w_ie x v) T. Every ``kf_step`` s the 12-state filter
    [phi, dv, eps, nabla] (F, G of :func:`fogbook.ins_errors.error_dynamics` / ``noise_input`` at
    the current C_bn, Van Loan discretisation) predicts and updates with z = v (true velocity 0,
    white noise ``vel_noise`` m/s 1-sigma); phi and dv are fed back (A and v corrected, those states
    reset), the bias states are kept.

    On a base that moves (Book §5.4.1) the true velocity of the IMU is not zero, and not white:

    * ``lever_arm`` r (3,) m, body axes: the IMU's velocity C_bn (w_eb^b x r) about the rotation centre
      (w_eb^b the gyro rate at the epoch minus Earth rate) is taken off the measurement;
      ``estimate_lever_arm=True`` adds three states for the error of r (prior 1-sigma
      ``lever_arm_sigma`` m about the given r, or about 0), observed through H = C_bn [w_eb^b x];
    * ``disturbance`` (:class:`VelocityDisturbance`): six states per [p, u] x ENU model the centre's own
      periodic velocity u, so z = dv + u + noise. Without it such motion is treated as white noise of
      ``vel_noise``, which the filter's sigma then does not describe.

    Neither makes a drifting (non-periodic) base observable. Parameters (SI): ``arw`` rad/sqrt(s),
    ``vrw`` m/s/sqrt(s); ``gyro_bias_sigma`` rad/s and ``accel_bias_sigma`` m/s^2 initial 1-sigma (for
    ``gyro_model="markov"`` also the Markov steady-state sigma, correlation time ``gyro_tc`` s);
    ``att_sigma`` (3,) initial 1-sigma of phi (rad). ``g`` defaults to normal gravity. Plausibility bounds
    (a ``ValueError`` names the unit; a datasheet number in deg/h, ug ... given unconverted lands above
    them): ``gyro_bias_sigma`` <= the Earth rate 7.29e-5 rad/s (15 deg/h: a gyro with a larger bias cannot
    sense the Earth rate, the heading is unobservable); ``arw`` <= 1e-3 rad/sqrt(s) (3.4 deg/sqrt(h): the
    300-s mean rate would be as uncertain as the Earth rate); ``accel_bias_sigma`` <= 0.98 m/s^2 (0.1 g);
    ``vrw`` <= 0.01 m/s/sqrt(s) (about 1000 ug/sqrt(Hz)).

    Parameters
    ----------
    dtheta : (N, 3) array_like
        Gyro angle increments per sample (rad), body axes.
    dv : (N, 3) array_like
        Velocity increments per sample (m/s), body axes, the shape of ``dtheta``.
    dt : float
        IMU sample interval (s), at most 1 s.
    lat : float
        Latitude (rad), |lat| <= :data:`MAX_LATITUDE`.
    C_bn0 : (3, 3) array_like
        Coarse attitude body -> ENU at the record start.
    h : float
        Height (m); default 0.
    t0 : float
        Time (s) of the record start (the filter times start there); default 0.
    n_samples : int
        Samples per coning-compensated cycle (>= 1); default 2.
    coning : {"optimal", "taylor"}
        Coning coefficients (:data:`fogbook.attitude.KINDS`).
    kf_step : float
        Filter interval (s); the record must be at least 2 kf_step long; default 1 s.
    gyro_model : {"constant", "markov"}
        Gyro bias model: random constant or first-order Markov.
    gyro_tc : float
        Markov correlation time (s), used with ``gyro_model="markov"``; default 300 s.
    arw : float
        Gyro angle random walk (rad/sqrt(s)), >= 0.
    vrw : float
        Accelerometer velocity random walk (m/s/sqrt(s)), >= 0.
    gyro_bias_sigma : float
        Initial (and Markov steady-state) 1-sigma of the gyro bias (rad/s); default 0.01 deg/h.
    accel_bias_sigma : float
        Initial 1-sigma of the accelerometer bias (m/s^2); default 1e-3.
    att_sigma : (3,) array_like
        Initial 1-sigma of phi [E, N, U] (rad).
    vel_noise : float
        1-sigma of the zero-velocity measurement noise (m/s), > 0; default 0.01.
    g : float, optional
        Gravity (m/s^2); None: normal gravity at ``lat``, ``h``.
    lever_arm : (3,) array_like, optional
        Lever arm r (m, body axes); None: none (or 0 as the prior with ``estimate_lever_arm``).
    estimate_lever_arm : bool
        Add three states for the lever-arm error; default False.
    lever_arm_sigma : float
        Prior 1-sigma (m) of those states; default 1 m.
    disturbance : VelocityDisturbance, optional
        Model of the base's periodic velocity (six more states); None: none.

    Returns
    -------
    FineAlignResult
        Attitude, 1-sigma, bias estimates and histories, the final covariance.

    Raises
    ------
    TypeError
        If ``disturbance`` is not a :class:`VelocityDisturbance` (or None).
    ValueError
        If ``gyro_bias_sigma``, ``arw``, ``accel_bias_sigma`` or ``vrw`` is above its plausibility bound; through the
        checks, if ``dv`` differs from ``dtheta`` in shape, ``dt`` is not in (0, 1] s, the window is shorter than 2
        kf_step, or ``lat`` is within 5 deg of a pole, or another argument is out of range.
    """
    kf_step = check_positive(kf_step, "kf_step")
    dtheta, dv, dt = _check_record(dtheta, dv, dt, 2 * kf_step, "fine_align")
    lat = _check_lat(lat)
    C0 = as_array(C_bn0, "C_bn0", ndim=2, shape=(3, 3))
    n = check_int(n_samples, "n_samples", minimum=1)
    check_choice(gyro_model, "gyro_model", ("constant", "markov"))
    for val, name in ((arw, "arw"), (vrw, "vrw"), (gyro_bias_sigma, "gyro_bias_sigma"),
                      (accel_bias_sigma, "accel_bias_sigma")):
        check_nonnegative(val, name)
    given = {"gyro_bias_sigma": gyro_bias_sigma, "arw": arw, "accel_bias_sigma": accel_bias_sigma, "vrw": vrw}
    for name, limit, unit, sheet, why in _FINE_LIMITS:
        if float(given[name]) > limit:
            raise ValueError(f"{name} = {float(given[name]):g} {unit} is above {limit:.3g} {unit} ({why}): a datasheet "
                             f"value in {sheet} converts with fogbook.units.to_si(x, {sheet!r})")
    vel_noise = check_positive(vel_noise, "vel_noise")
    att_sigma = as_array(att_sigma, "att_sigma", ndim=1, shape=(3,))
    g = float(earth.normal_gravity(lat, h)) if g is None else check_positive(g, "g")
    r0 = np.zeros(3) if lever_arm is None else as_array(lever_arm, "lever_arm", ndim=1, shape=(3,))
    use_r = lever_arm is not None or estimate_lever_arm
    if estimate_lever_arm:
        lever_arm_sigma = check_positive(lever_arm_sigma, "lever_arm_sigma")
    if disturbance is not None and not isinstance(disturbance, VelocityDisturbance):
        raise TypeError(f"disturbance must be a VelocityDisturbance, got {type(disturbance).__name__}")
    T = n * dt
    per = max(1, int(round(kf_step / T)))
    Tk = per * T
    w_n = earth.earth_rate_n(lat)
    g_n = np.array([0.0, 0.0, -g])
    C_b, dV_i = _body_tracking(dtheta, dv, n, coning)
    t_mid = T * (np.arange(dV_i.shape[0]) + 0.5)
    K, J = _interval_kernels(C_b, dV_i, t_mid, w_n, per)
    if gyro_model == "markov":
        gyro_tc = check_positive(gyro_tc, "gyro_tc")
        sensors = SensorErrorModel(gyro="markov", gyro_tc=gyro_tc)
        drive = math.sqrt(2.0 * gyro_bias_sigma**2 / gyro_tc)
    else:
        sensors, drive = SensorErrorModel(), 0.0
    Qc = noise_psd(arw, vrw, drive, 0.0)
    P0_ins = np.diag(np.r_[att_sigma**2, np.full(3, vel_noise**2), np.full(3, gyro_bias_sigma**2),
                           np.full(3, accel_bias_sigma**2)])
    # augmented states after the 12 INS ones: lever-arm error (3) and the oscillator [p, u] x ENU (6)
    n_r = 3 if estimate_lever_arm else 0
    n_d = 6 if disturbance is not None else 0
    N = 12 + n_r + n_d
    R_SL, D_SL = slice(12, 12 + n_r), slice(12 + n_r, N)
    P0 = np.zeros((N, N))
    P0[:12, :12] = P0_ins
    Phi_aug, Qd_aug = np.eye(N), np.zeros((N, N))
    if n_r:
        P0[R_SL, R_SL] = np.eye(3) * lever_arm_sigma**2
    if n_d:
        Fd, Gd, Qcd, P0d = disturbance.model()
        Phi_d, Qd_d = discretize(Fd, Gd, Qcd, Tk)
        P0[D_SL, D_SL] = P0d
        Phi_aug[D_SL, D_SL], Qd_aug[D_SL, D_SL] = Phi_d, Qd_d
    H = np.zeros((3, N))
    H[:, _DV] = np.eye(3)
    if n_d:
        H[:, D_SL] = np.kron(np.eye(3), [0.0, 1.0])
    w_nodes = _node_rates(dtheta, dt, n, dV_i.shape[0]) if use_r else None
    v = np.zeros(3)
    if use_r or n_d:
        # the mechanization starts at the known lever-arm velocity C0 (w_eb x r0); its velocity error is then
        # -u(0) - C0 [w_eb x] dr: correlated with the oscillator's u and the lever-arm error states
        L = np.eye(N)
        if use_r:
            w_eb0 = w_nodes[0] - C0.T @ w_n
            v = C0 @ np.cross(w_eb0, r0)
            if n_r:
                L[_DV, R_SL] = -C0 @ skew(w_eb0)
        if n_d:
            L[_DV, D_SL] = -H[:, D_SL]
        P0 = L @ P0 @ L.T
    R = np.eye(3) * vel_noise**2
    kf = LinearKF(np.eye(N), H, np.zeros((N, N)), R, np.zeros(N), P0)
    A = C0.copy()
    t_kf = t0 + Tk * np.arange(J + 1)
    # F and G depend on the attitude only through the sensor-coupling blocks -C_bn (phi <- eps) and
    # C_bn (dv <- nabla): with D = blkdiag(I, I, C_bn, C_bn), F(C) = D' F(I) D, and for noise the same on
    # every axis G(C) Qc G(C)' = D' G(I) Qc G(I)' D, so Phi(C) = D' Phi(I) D and Qd(C) = D' Qd(I) D:
    # discretise once at C = I
    Phi0, Qd0 = discretize(error_dynamics(lat, h, np.zeros(3), np.array([0.0, 0.0, g]), np.eye(3), n_states=15,
                                          sensors=sensors)[np.ix_(_IDX, _IDX)],
                           noise_input(np.eye(3), n_states=15)[_IDX], Qc, Tk)
    D = np.eye(12)
    k_mid = np.arange(J) * per + per // 2
    k_end = (np.arange(J) + 1) * per
    C_in_n_mid = np.swapaxes(_rotation_about(w_n, t_mid[k_mid]), -1, -2)
    C_in_n_end = np.swapaxes(_rotation_about(w_n, T * k_end), -1, -2)
    w_end = w_nodes[k_end] if use_r else None
    C_hist, sig, bias, vel = [C0], [np.sqrt(np.diag(P0_ins))], [np.zeros(6)], [v.copy()]
    dist = [np.zeros(3)]
    for j in range(J):
        C_mid = C_in_n_mid[j] @ A @ C_b[k_mid[j]]
        D[_EPS, _EPS] = D[_NABLA, _NABLA] = C_mid
        Phi, Qd = D.T @ Phi0 @ D, D.T @ Qd0 @ D
        v = v + np.einsum("iab,ab->i", K[j], A) + (g_n - 2.0 * np.cross(w_n, v)) * Tk
        Phi_aug[:12, :12], Qd_aug[:12, :12] = Phi, Qd
        kf.predict(F=Phi_aug, Q=Qd_aug)
        z = v
        if use_r:
            Ce = C_in_n_end[j] @ A @ C_b[k_end[j]]
            w_eb = w_end[j] - Ce.T @ w_n
            z = v - Ce @ np.cross(w_eb, r0)
            if n_r:
                H[:, R_SL] = Ce @ skew(w_eb)
        kf.update(z, H=H)
        x = kf.x
        Ce = C_in_n_end[j]
        A = Ce.T @ dcm_from_rotvec(x[_PHI]) @ Ce @ A
        v = v - x[_DV]
        x[_PHI], x[_DV] = 0.0, 0.0
        kf.x = x
        C_hist.append(Ce @ A @ C_b[k_end[j]])
        sig.append(np.sqrt(np.diag(kf.P)[:12]))
        bias.append(x[_EPS.start:12].copy())
        vel.append(v.copy())
        if n_d:
            dist.append(x[D_SL][1::2].copy())
    C_end = C_hist[-1]
    eul = euler_from_dcm(np.array(C_hist))
    bias = np.array(bias)
    r_est = (r0 + kf.x[R_SL]) if n_r else (r0.copy() if lever_arm is not None else None)
    return FineAlignResult(C_end, t_kf, eul, np.array(sig), bias[-1, :3], bias[-1, 3:], bias,
                           np.array(vel), gyro_model, kf.P[:12, :12].copy(), r_est,
                           np.array(dist) if n_d else None)


def _skew_stack(v: np.ndarray) -> np.ndarray:
    """(..., 3, 3) cross-product matrices of (..., 3) vectors."""
    out = np.zeros(v.shape + (3,))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def fine_align_batch(dtheta, dv, dt, lat, C_bn0, *, h: float = 0.0, t0: float = 0.0, n_samples: int = 2,
                     coning: str = "optimal", kf_step: float = 1.0, arw: float = 0.0, vrw: float = 0.0,
                     gyro_bias_sigma: float = 0.01 * DEG_PER_H, accel_bias_sigma: float = 1e-3,
                     att_sigma=(1e-3, 1e-3, 1e-2), vel_noise: float = 0.01, g: float | None = None,
                     lever_arm=None, estimate_lever_arm: bool = False, lever_arm_sigma: float = 1.0,
                     disturbance=None) -> list[FineAlignResult]:
    """:func:`fine_align` of R records at once (Monte Carlo): the same filter (random-constant gyro model),
    with the R filters' algebra stacked, instead of R loops (tested equal to :func:`fine_align`).

    ``dtheta``, ``dv`` : (R, N, 3), the same dt and N for every run; ``C_bn0`` (3, 3) or (R, 3, 3);
    ``lever_arm`` None, (3,) or (R, 3); ``disturbance`` None, one :class:`VelocityDisturbance` or a
    sequence of R. The other parameters are those of :func:`fine_align`, shared. Returns R results.

    Parameters
    ----------
    dtheta : (R, N, 3) array_like
        Gyro angle increments per sample (rad), body axes, of R runs.
    dv : (R, N, 3) array_like
        Velocity increments per sample (m/s), the shape of ``dtheta``.
    dt : float
        IMU sample interval (s), at most 1 s.
    lat : float
        Latitude (rad), |lat| <= :data:`MAX_LATITUDE`.
    C_bn0 : (3, 3) or (R, 3, 3) array_like
        Coarse attitude at the record start, shared or per run.
    h, t0, n_samples, coning, kf_step : float, float, int, str, float
        As in :func:`fine_align`.
    arw, vrw, gyro_bias_sigma, accel_bias_sigma : float
        As in :func:`fine_align` (the gyro model is the random constant).
    att_sigma : (3,) array_like
        Initial 1-sigma of phi (rad).
    vel_noise : float
        1-sigma of the zero-velocity measurement noise (m/s).
    g : float, optional
        Gravity (m/s^2); None: normal gravity.
    lever_arm : (3,) or (R, 3) array_like, optional
        Lever arm (m, body axes), shared or per run.
    estimate_lever_arm : bool
        Add three lever-arm states.
    lever_arm_sigma : float
        Prior 1-sigma (m) of those states.
    disturbance : VelocityDisturbance or sequence of VelocityDisturbance, optional
        One model for every run, or one per run.

    Returns
    -------
    list of FineAlignResult
        One result per run.

    Raises
    ------
    ValueError
        If ``dv`` differs from ``dtheta`` in shape; through the checks, for a record or an argument
        :func:`fine_align` refuses (the plausibility bounds are not applied here).
    TypeError
        If ``disturbance`` is neither a :class:`VelocityDisturbance` nor a sequence of R of them.
    """
    dtheta = as_array(dtheta, "dtheta", ndim=3, shape=(None, None, 3))
    dv = as_array(dv, "dv", ndim=3, shape=(None, None, 3))
    if dv.shape != dtheta.shape:
        raise ValueError(f"dv must have the same shape as dtheta {dtheta.shape}, got {dv.shape}")
    Rn = dtheta.shape[0]
    kf_step = check_positive(kf_step, "kf_step")
    for i in range(Rn):
        _check_record(dtheta[i], dv[i], dt, 2 * kf_step, "fine_align_batch")
    dt = check_positive(dt, "dt")
    lat = _check_lat(lat)
    C0 = np.broadcast_to(as_array(C_bn0, "C_bn0", shape=(3, 3)), (Rn, 3, 3)).copy()
    n = check_int(n_samples, "n_samples", minimum=1)
    for val, name in ((arw, "arw"), (vrw, "vrw"), (gyro_bias_sigma, "gyro_bias_sigma"),
                      (accel_bias_sigma, "accel_bias_sigma")):
        check_nonnegative(val, name)
    vel_noise = check_positive(vel_noise, "vel_noise")
    att_sigma = as_array(att_sigma, "att_sigma", ndim=1, shape=(3,))
    g = float(earth.normal_gravity(lat, h)) if g is None else check_positive(g, "g")
    r0 = np.zeros((Rn, 3)) if lever_arm is None else np.broadcast_to(
        as_array(lever_arm, "lever_arm", shape=(3,)), (Rn, 3)).copy()
    use_r = lever_arm is not None or estimate_lever_arm
    if estimate_lever_arm:
        lever_arm_sigma = check_positive(lever_arm_sigma, "lever_arm_sigma")
    if disturbance is not None:
        dists = [disturbance] * Rn if isinstance(disturbance, VelocityDisturbance) else list(disturbance)
        if len(dists) != Rn or not all(isinstance(d, VelocityDisturbance) for d in dists):
            raise TypeError(f"disturbance must be a VelocityDisturbance or a sequence of {Rn} of them")
    T = n * dt
    per = max(1, int(round(kf_step / T)))
    Tk = per * T
    w_n = earth.earth_rate_n(lat)
    g_n = np.array([0.0, 0.0, -g])
    tracks = [_body_tracking(dtheta[i], dv[i], n, coning) for i in range(Rn)]
    C_b = np.stack([c for c, _ in tracks])                              # (R, m+1, 3, 3)
    dV_i = np.stack([d for _, d in tracks])                             # (R, m, 3)
    m = dV_i.shape[1]
    J = m // per
    t_mid = T * (np.arange(m) + 0.5)
    C_in_n_all = np.swapaxes(_rotation_about(w_n, t_mid[: J * per]), -1, -2)
    K = np.einsum("kia,rkb->rkiab", C_in_n_all, dV_i[:, : J * per]).reshape(Rn, J, per, 3, 3, 3).sum(axis=2)
    Qc = noise_psd(arw, vrw, 0.0, 0.0)
    P0_ins = np.diag(np.r_[att_sigma**2, np.full(3, vel_noise**2), np.full(3, gyro_bias_sigma**2),
                           np.full(3, accel_bias_sigma**2)])
    n_r = 3 if estimate_lever_arm else 0
    n_d = 6 if disturbance is not None else 0
    N = 12 + n_r + n_d
    R_SL, D_SL = slice(12, 12 + n_r), slice(12 + n_r, N)
    P0 = np.zeros((Rn, N, N))
    P0[:, :12, :12] = P0_ins
    Phi_aug = np.broadcast_to(np.eye(N), (Rn, N, N)).copy()
    Qd_aug = np.zeros((Rn, N, N))
    if n_r:
        P0[:, R_SL, R_SL] = np.eye(3) * lever_arm_sigma**2
    H = np.zeros((Rn, 3, N))
    H[:, :, _DV] = np.eye(3)
    if n_d:
        for i, d in enumerate(dists):
            Fd, Gd, Qcd, P0d = d.model()
            Phi_aug[i, D_SL, D_SL], Qd_aug[i, D_SL, D_SL] = discretize(Fd, Gd, Qcd, Tk)
            P0[i, D_SL, D_SL] = P0d
        H[:, :, D_SL] = np.kron(np.eye(3), [0.0, 1.0])
    v = np.zeros((Rn, 3))
    w_nodes = np.stack([_node_rates(dtheta[i], dt, n, m) for i in range(Rn)]) if use_r else None
    if use_r or n_d:
        L = np.broadcast_to(np.eye(N), (Rn, N, N)).copy()
        if use_r:
            w_eb0 = w_nodes[:, 0] - np.einsum("rji,j->ri", C0, w_n)
            v = np.einsum("rij,rj->ri", C0, np.cross(w_eb0, r0))
            if n_r:
                L[:, _DV, R_SL] = -C0 @ _skew_stack(w_eb0)
        if n_d:
            L[:, _DV, D_SL] = -H[:, :, D_SL]
        P0 = L @ P0 @ np.swapaxes(L, -1, -2)
    Rm = np.eye(3) * vel_noise**2
    x = np.zeros((Rn, N))
    P = P0
    A = C0.copy()
    Phi0, Qd0 = discretize(error_dynamics(lat, h, np.zeros(3), np.array([0.0, 0.0, g]), np.eye(3),
                                          n_states=15)[np.ix_(_IDX, _IDX)],
                           noise_input(np.eye(3), n_states=15)[_IDX], Qc, Tk)     # Phi(C) = D' Phi(I) D (fine_align)
    D = np.broadcast_to(np.eye(12), (Rn, 12, 12)).copy()
    k_mid = np.arange(J) * per + per // 2
    k_end = (np.arange(J) + 1) * per
    C_in_n_mid = np.swapaxes(_rotation_about(w_n, t_mid[k_mid]), -1, -2)
    C_in_n_end = np.swapaxes(_rotation_about(w_n, T * k_end), -1, -2)
    eye = np.eye(N)
    C_hist, sig, bias, vel, dist = [C0.copy()], [np.broadcast_to(np.sqrt(np.diag(P0_ins)), (Rn, 12)).copy()], \
        [np.zeros((Rn, 6))], [v.copy()], [np.zeros((Rn, 3))]
    for j in range(J):
        C_mid = C_in_n_mid[j] @ A @ C_b[:, k_mid[j]]
        D[:, _EPS, _EPS] = D[:, _NABLA, _NABLA] = C_mid
        Dt = np.swapaxes(D, -1, -2)
        Phi, Qd = Dt @ Phi0 @ D, Dt @ Qd0 @ D
        v = v + np.einsum("riab,rab->ri", K[:, j], A) + (g_n - 2.0 * np.cross(w_n, v)) * Tk
        Phi_aug[:, :12, :12], Qd_aug[:, :12, :12] = Phi, Qd
        x = np.einsum("rij,rj->ri", Phi_aug, x)
        P = Phi_aug @ P @ np.swapaxes(Phi_aug, -1, -2) + Qd_aug
        P = 0.5 * (P + np.swapaxes(P, -1, -2))
        z = v
        if use_r:
            Ce = C_in_n_end[j] @ A @ C_b[:, k_end[j]]
            w_eb = w_nodes[:, k_end[j]] - np.einsum("rji,j->ri", Ce, w_n)
            z = v - np.einsum("rij,rj->ri", Ce, np.cross(w_eb, r0))
            if n_r:
                H[:, :, R_SL] = Ce @ _skew_stack(w_eb)
        Ht = np.swapaxes(H, -1, -2)
        S = H @ P @ Ht + Rm
        Kg = np.swapaxes(np.linalg.solve(S, H @ P), -1, -2)                 # P H' S^-1 (S, P symmetric)
        x = x + np.einsum("rij,rj->ri", Kg, z - np.einsum("rij,rj->ri", H, x))
        IKH = eye - Kg @ H
        P = IKH @ P @ np.swapaxes(IKH, -1, -2) + Kg @ Rm @ np.swapaxes(Kg, -1, -2)
        P = 0.5 * (P + np.swapaxes(P, -1, -2))
        Ce = C_in_n_end[j]
        A = Ce.T @ dcm_from_rotvec(x[:, _PHI]) @ Ce @ A
        v = v - x[:, _DV]
        x[:, _PHI], x[:, _DV] = 0.0, 0.0
        C_hist.append(Ce @ A @ C_b[:, k_end[j]])
        sig.append(np.sqrt(np.diagonal(P, axis1=-2, axis2=-1)[:, :12]))
        bias.append(x[:, _EPS.start:12].copy())
        vel.append(v.copy())
        if n_d:
            dist.append(x[:, D_SL][:, 1::2].copy())
    t_kf = t0 + Tk * np.arange(J + 1)
    C_hist, sig, bias, vel, dist = (np.stack(a, axis=1) for a in (C_hist, sig, bias, vel, dist))
    out = []
    for i in range(Rn):
        r_est = (r0[i] + x[i, R_SL]) if n_r else (r0[i].copy() if lever_arm is not None else None)
        out.append(FineAlignResult(C_hist[i, -1], t_kf, euler_from_dcm(C_hist[i]), sig[i], bias[i, -1, :3],
                                   bias[i, -1, 3:], bias[i], vel[i], "constant", P[i, :12, :12].copy(), r_est,
                                   dist[i] if n_d else None))
    return out


# ----------------------------------------------------------------------------------------- self-alignment
_COARSE = ("inertial", "static", "sway")


def self_align(dtheta, dv, dt, lat, *, duration: float | None = None, coarse: str = "inertial",
               fine: str | None = "kalman", coarse_time: float = 60.0, h: float = 0.0, n_samples: int = 2,
               coarse_options: dict | None = None, lever_arm=None, disturbance=None,
               **fine_options) -> SelfAlignResult:
    """The complete self-aligning INS (Book §5.5): coarse alignment, then Kalman fine alignment.

    Flow: take the first ``duration`` s (default: the whole record); coarse alignment
    (``"inertial"`` :func:`inertial_frame_align` with Wahba fit, ``"static"`` :func:`static_align`,
    ``"sway"`` :func:`sway_compensated_align`) over the first ``coarse_time`` s gives C_bn at
    ``coarse_time``; fine alignment (``fine="kalman"``, :func:`fine_align` with ``fine_options``)
    over the rest of the window refines it and estimates the biases; ``fine=None`` stops after the
    coarse stage. Navigation (:func:`navigate_after_alignment`) starts at ``n_used``.

    On a base with linear motion (Book §5.4.1): ``coarse_options`` go to :func:`inertial_frame_align`
    (e.g. ``dict(observation="position", offset=True, lowpass=10.0)``, the vectors robust to periodic
    linear motion); ``lever_arm`` (3,) m is compensated in both stages; ``disturbance`` is a
    :class:`VelocityDisturbance` for the fine filter, or ``"estimate"``: measured from the coarse window
    by :func:`estimate_velocity_disturbance` with the coarse attitude.

    Parameters
    ----------
    dtheta : (N, 3) array_like
        Gyro angle increments per sample (rad), body axes.
    dv : (N, 3) array_like
        Velocity increments per sample (m/s), body axes, the shape of ``dtheta``.
    dt : float
        IMU sample interval (s), at most 1 s.
    lat : float
        Latitude (rad), |lat| <= :data:`MAX_LATITUDE`.
    duration : float, optional
        Length (s) of the window used; None: the whole record.
    coarse : {"inertial", "static", "sway"}
        Coarse method.
    fine : {"kalman"} or None
        Fine stage, or None for none.
    coarse_time : float
        Length (s) of the coarse stage; default 60 s.
    h : float
        Height (m); default 0.
    n_samples : int
        Samples per coning-compensated cycle (>= 1); default 2.
    coarse_options : dict, optional
        Options of :func:`inertial_frame_align` (only with ``coarse="inertial"``).
    lever_arm : (3,) array_like, optional
        Lever arm (m, body axes), compensated in both stages.
    disturbance : VelocityDisturbance or "estimate", optional
        Velocity-disturbance model of the fine filter.
    **fine_options
        Further keyword arguments of :func:`fine_align`.

    Returns
    -------
    SelfAlignResult
        The hand-over attitude, time, samples used, both stages, sigma and bias estimates.

    Raises
    ------
    ValueError
        If ``duration`` is longer than the record, no time (2 s) is left for the fine stage, ``coarse_options``
        are given without ``coarse="inertial"``, or ``disturbance`` is a string other than "estimate"; through
        the checks and the stages, for an invalid record or argument.
    """
    check_choice(coarse, "coarse", _COARSE)
    if fine is not None:
        check_choice(fine, "fine", ("kalman",))
    n = check_int(n_samples, "n_samples", minimum=1)
    dtheta, dv, dt = _check_record(dtheta, dv, dt, MIN_STATIC_S, "self_align")
    lat = _check_lat(lat)
    N = dtheta.shape[0] if duration is None else int(round(check_positive(duration, "duration") / dt))
    if N > dtheta.shape[0]:
        raise ValueError(f"duration = {duration} s is longer than the record ({dtheta.shape[0] * dt:.1f} s)")
    coarse_time = check_positive(coarse_time, "coarse_time")
    Nc = min(N, int(round(coarse_time / dt)))
    Nc -= Nc % n
    if fine is not None and N - Nc < int(round(2.0 / dt)):
        raise ValueError(f"the window ({N * dt:.1f} s) leaves no time for fine alignment after the "
                         f"{coarse_time:g}-s coarse stage: lengthen duration or shorten coarse_time")
    th, v = dtheta[:Nc], dv[:Nc]
    if coarse_options is not None and coarse != "inertial":
        raise ValueError(f"coarse_options are options of inertial_frame_align: they need coarse='inertial', "
                         f"got {coarse!r}")
    if isinstance(disturbance, str) and disturbance != "estimate":
        raise ValueError(f"disturbance must be a VelocityDisturbance, 'estimate' or None, got {disturbance!r}")
    if coarse == "inertial":
        copts = {"fit": "wahba", **(coarse_options or {})}
        c = inertial_frame_align(th, v, dt, lat, h=h, n_samples=n, lever_arm=lever_arm, **copts)
    elif coarse == "static":
        c = static_align(th, v, dt, lat, check_motion=False)
    else:
        c = sway_compensated_align(th, v, dt, lat, n_samples=n)
    if fine is None:
        z = np.zeros(3)
        return SelfAlignResult(c.C_bn, Nc * dt, Nc, c, None, np.full(3, np.nan), z, z)
    Nf = (N - Nc) - (N - Nc) % n
    if isinstance(disturbance, str):
        disturbance = estimate_velocity_disturbance(th, v, dt, lat, c.C_bn, h=h, n_samples=n, lever_arm=lever_arm)
    fr = fine_align(dtheta[Nc:Nc + Nf], dv[Nc:Nc + Nf], dt, lat, c.C_bn, h=h, t0=Nc * dt, n_samples=n,
                    lever_arm=lever_arm, disturbance=disturbance, **fine_options)
    n_used = Nc + int(round((fr.t[-1] - fr.t[0]) / dt))
    return SelfAlignResult(fr.C_bn, float(fr.t[-1]), n_used, c, fr, fr.attitude_sigma, fr.gyro_bias, fr.accel_bias)


def navigate_after_alignment(result: SelfAlignResult, dtheta, dv, dt, pos0, *, compensate_bias: bool = False,
                             velocity: str = "zero", **nav_options) -> NavResult:
    """Hand-over to :func:`fogbook.strapdown.navigate` (Book §5.5): navigate the record from sample
    ``result.n_used`` with att0 = the aligned attitude and zero velocity.

    ``compensate_bias`` subtracts the fine alignment's gyro and accelerometer bias estimates from
    the increments. ``velocity="filter"`` starts from the fine filter's velocity estimate instead of zero
    (on a moving base — heave, surge, sway, lever arm — the IMU is not at rest at the hand-over).
    ``nav_options`` go to ``navigate`` (``n_samples``, ``vertical`` ...); the record is cut to a multiple
    of its ``n_samples`` (default 2).

    Parameters
    ----------
    result : SelfAlignResult
        The alignment.
    dtheta : (N, 3) array_like
        The whole record's gyro angle increments (rad); navigation uses them from ``result.n_used`` on.
    dv : (N, 3) array_like
        The whole record's velocity increments (m/s).
    dt : float
        Sample interval (s).
    pos0 : array_like
        Initial position, as :func:`fogbook.strapdown.navigate` takes it.
    compensate_bias : bool
        Subtract the fine stage's bias estimates; default False.
    velocity : {"zero", "filter"}
        Initial velocity: zero, or the fine filter's last velocity.
    **nav_options
        Further keyword arguments of :func:`fogbook.strapdown.navigate`.

    Returns
    -------
    NavResult
        The navigation from ``result.t_end``.

    Raises
    ------
    TypeError
        If ``result`` is not a :class:`SelfAlignResult`.
    ValueError
        If ``velocity="filter"`` without a fine stage; through the checks, for an unknown ``velocity``, bad shapes
        or ``dt`` <= 0.
    """
    if not isinstance(result, SelfAlignResult):
        raise TypeError(f"result must be a SelfAlignResult, got {type(result).__name__}")
    check_choice(velocity, "velocity", ("zero", "filter"))
    if velocity == "filter" and result.fine is None:
        raise ValueError("velocity='filter' needs a fine (Kalman) stage")
    vel0 = result.fine.velocity[-1] if velocity == "filter" else np.zeros(3)
    dtheta = as_array(dtheta, "dtheta", ndim=2, shape=(None, 3))[result.n_used:]
    dv = as_array(dv, "dv", ndim=2, shape=(None, 3))[result.n_used:]
    dt = check_positive(dt, "dt")
    if compensate_bias:
        dtheta = dtheta - result.gyro_bias * dt
        dv = dv - result.accel_bias * dt
    ns = int(nav_options.get("n_samples", 2))
    N = dtheta.shape[0] - dtheta.shape[0] % ns
    return navigate(dtheta[:N], dv[:N], dt, att0=quat_from_dcm(result.C_bn), vel0=vel0, pos0=pos0,
                    t0=result.t_end, **nav_options)


# ----------------------------------------------------------------------------------------- gyro model
def choose_gyro_model(rate, fs: float, window_s: float, *, block_s: float = 10.0) -> GyroModelChoice:
    """Which gyro error model suits an alignment window (Book §3.3, using §1.2 Allan and §1.3 AR tools).

    The gyro output (rad/s, (n, 3), Earth rate and any mean included) is averaged over ``block_s``
    blocks and detrended by its mean; an AR(1) fit (:func:`fogbook.timeseries.fit_ar`) of each axis
    gives phi1 and the Markov time tau = -block_s/ln(phi1); the Allan deviation
    (:func:`fogbook.allan.allan_deviation`) shows where averaging stops helping.

    The decision: "markov" when the Allan deviation of some axis *rises significantly* after a tau
    between ``block_s`` and ``window_s`` (its 95 % chi-square interval at a later tau lies wholly above
    the one at that tau: a bias that wanders inside the window makes averaging stop helping there);
    else "constant" when the curve reaches tau >= ``window_s`` (averaging helps over the whole window),
    and "undecided" when it does not: the record is too short to see the window (about 2.7 windows are
    needed on the octave grid). Where the minimum lies is not the test: on white noise the last,
    few-cluster estimates scatter low or high, and a minimum before the window came out on 20-40 % of
    white-noise records 3-4 windows long (and on all shorter ones). Rises at tau < ``block_s`` (a sway's
    hump) are not a bias model. The AR(1) times are reported beside it; on a disturbed record the block
    means are dominated by the motion, so they are evidence only on still data.

    Parameters
    ----------
    rate : (n, 3) array_like
        Gyro output (rad/s) of a still record.
    fs : float
        Sampling rate (Hz).
    window_s : float
        Alignment window (s).
    block_s : float
        Averaging block (s) of the AR(1) series; default 10 s.

    Returns
    -------
    GyroModelChoice
        The evidence and the model ("markov", "constant" or "undecided").

    Raises
    ------
    ValueError
        If ``rate`` holds fewer than 20 blocks; through the checks, for a wrong shape or a non-positive ``fs``,
        ``window_s`` or ``block_s``.
    """
    x = as_array(rate, "rate", ndim=2, shape=(None, 3))
    fs = check_positive(fs, "fs")
    window_s = check_positive(window_s, "window_s")
    block_s = check_positive(block_s, "block_s")
    k = max(1, int(round(block_s * fs)))
    m = x.shape[0] // k
    if m < 20:
        raise ValueError(f"rate holds {m} blocks of {block_s:g} s; at least 20 are needed ({20 * block_s:g} s)")
    blocks = x[: m * k].reshape(m, k, 3).mean(axis=1)
    ar1 = np.array([fit_ar(blocks[:, i], 1).ar[0] for i in range(3)])
    with np.errstate(divide="ignore"):
        tau = np.where((ar1 > 0) & (ar1 < 1), -block_s / np.log(np.clip(ar1, 1e-300, 1 - 1e-16)), np.inf)
    taus, adev, rises = [], [], False
    for i in range(3):
        res = allan_deviation(x[:, i], fs, confidence=0.95)
        taus.append(res.taus)
        adev.append(res.adev)
        for j in np.flatnonzero((res.taus >= block_s) & (res.taus < window_s)):
            rises = rises or bool(np.any(res.ci_low[j + 1:] > res.ci_high[j]))
    min_tau = np.array([ta[np.argmin(ad)] for ta, ad in zip(taus, adev)])
    model = "markov" if rises else ("constant" if taus[0][-1] >= window_s else "undecided")
    return GyroModelChoice(block_s, ar1, tau, np.array(taus), np.array(adev), min_tau, window_s, model)
