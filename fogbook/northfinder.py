"""FOG north finder: multi-position heading, its error budget, the dwell-time optimum and the
12-state Kalman filter (Book §7.1-7.4).

The instrument (§7.1.1). One or two horizontal fibre-optic gyros (FOGs) and two horizontal
accelerometers sit on an indexing table whose axis is (nearly) vertical. The table holds each
position phi_j (rad, measured like the yaw: counter-clockwise seen from above) for a dwell of
``dwell`` seconds. With the carrier heading psi (the library's yaw: counter-clockwise from north,
C_bn = C_z(psi) C_x(theta) C_y(gamma)), the body yaw at position j is psi + phi_j.

Error model of the north finder and of its FOGs (§7.1.2-7.1.3), stated once. Gyro k has its
sensitive axis at angle alpha_k in the table plane, counted from body x towards body y (x gyro
alpha = 0, forward y gyro alpha = pi/2; ``n_gyros=1`` uses the forward gyro alone). A level gyro
whose axis lies at the angle beta from north (counter-clockwise) reads Omega_N cos beta; body x
points east at zero yaw, so gyro k's axis lies at beta = psi + phi_j + alpha_k - pi/2 and reads
Omega_N sin(psi + phi_j + alpha_k) (the forward gyro Omega_N cos(psi + phi_j)). Its mean reading
over dwell j, after levelling, is::

    m_jk = (1 + s_k) Omega_N sin(psi + phi_j + alpha_k + mu_k)          Earth rate, scale factor, misalignment
           + v_E cos(psi + phi_j + alpha_k) + v_N sin(psi + phi_j + alpha_k)  magnetic field / base motion
           + b_k                                                            constant bias (estimated)
           + db_jk                                                          bias change between positions
           + n_jk                                                           angle random walk: Var = N^2 / dwell
           - (Omega_U / g) df_jk                                            accelerometer error through levelling

with Omega_N = Omega cos L, Omega_U = Omega sin L the horizontal and vertical Earth rate, s_k the
scale-factor error, mu_k the gyro's horizontal misalignment, (v_E, v_N) a horizontal disturbing rate
fixed in the navigation frame (the Faraday-effect bias of the horizontal geomagnetic field H_h along
magnetic north, declination D: v = k_a H_h (sin D, cos D) from the coil's axial sensitivity k_a, and
v = k_r H_h (cos D, -sin D), 90 deg away, from its radial (in-plane) sensitivity k_r, usually the
larger term in polarisation-maintaining fibre coils; a slow rotation of the base; or, with the
accelerometers on the base, their tilt error -(Omega_U / g) b_n),
db_jk the change of the dwell mean of the gyro's correlated noise (bias instability, Markov, rate
random walk, rate ramp) between positions and df_jk the accelerometer error in the tilt used to level.

Levelling (§7.1.1): the accelerometers give pitch theta = asin(f_y / g), roll gamma =
asin(-f_x / (g cos theta)); then h_y = (omega_y - Omega_U sin theta) / cos theta and
h_x = (omega_x + Omega_U cos theta sin gamma - sin theta sin gamma h_y) / cos gamma are the exact
horizontal readings Omega_N sin(psi_b + alpha).

Estimation (§7.1.1, §7.3.1). Writing m_jk = A cos(phi_j + alpha_k) + B sin(phi_j + alpha_k) + b_k with
A = Omega_N sin psi, B = Omega_N cos psi, least squares over all positions and gyros gives (A, B, b_k)
and psi = atan2(A, B): the multi-position scheme. For the two-position (0, 180 deg) and four-position
(0, 90, 180, 270 deg) schemes it reduces to the classic differences (A, B from readings 180 deg apart),
and the constant bias cancels exactly. One gyro in two positions cannot separate A from B: then
sin(psi + phi_1 + alpha) = (m_1 - m_2) / (2 Omega_N) needs the latitude and a coarse ``hint`` to pick
the branch, and its error grows as 1 / |cos(psi + phi_1 + alpha)|: the heading-dependent classic.

Error budget (§7.2). To first order delta psi = sum_jk w_jk e_jk, w = (cos psi L_A - sin psi L_B) /
Omega_N, with L_A, L_B the rows of the least-squares pseudo-inverse (each row sums to zero over the
positions of a gyro: the bias cancels). Deterministic terms are w.e; random terms are
sqrt(Var(w.e)). For ARW Var = N^2 |w|^2 / dwell. For any stationary-rate noise described by its
Allan deviation sigma_A(tau), the dwell means are differences of the angle process, and::

    Var(sum_a c_a theta(t_a)) = -1/2 sum_ab c_a c_b D(|t_a - t_b|)   (sum c = 0),
    D(u) = E[(theta(t+u) - theta(t))^2] = (u^2 / 2) sum_{k>=0} sigma_A^2(2^k u),

the second line inverting sigma_A^2(tau) = (4 D(tau) - D(2 tau)) / (2 tau^2). For two gyros at
0/180 deg with no gap between dwells this is exactly sigma_psi = sigma_A(dwell) / (sqrt(2) Omega_N):
the north-finding error follows the Allan curve, and the best dwell is where the Allan deviation is
smallest (§7.3.2-7.3.3). Rate random walk uses Cov(W(t), W(t')) = K^2 min(t, t'), the ramp R t is
deterministic.

Table errors (§7.1.2, §7.2). An **index error** (转位误差) delta phi_j -- the table stops at phi_j + delta phi_j
while the estimator uses the nominal phi_j -- rotates the reading vector of position j: to first order
e_jk = Omega_N cos(psi + phi_j + alpha_k) delta phi_j, so delta psi = sum_j c_j delta phi_j with
c_j = sum_k w_jk Omega_N cos(psi + phi_j + alpha_k). The c_j sum to 1 (a common offset of every position is
a heading offset, a table-zero error that only calibration removes); for two gyros at P equally spaced
positions every c_j = 1/P, so the heading error is the mean index error and independent random index
errors of rms sigma give sigma / sqrt(P). They cannot be estimated from the readings: a rotation of one
position's reading vector is what a heading change at that position looks like. A **tilted table axis**
(the base frame, the body at table angle 0, at pitch theta_0 and roll gamma_0) turns the body about an
axis off the vertical: unlevelled, part of Omega_U reaches the gyros, a horizontal rate Omega_U x tilt fixed
in n (first order, not cancelled); levelled, the readings are exact horizontal readings at the body's
Euler yaw Psi_j = Psi_0 + phi_j + eps_j, eps_j = yaw(C_x(theta_0) C_y(gamma_0) C_z(phi_j)) - phi_j, which
differs from phi_j at second order in the tilt (about 0.2 tilt^2): an index error the tilt makes. It can be
estimated: the accelerometer dwell means, f_x + i f_y = U e^(-i phi_j) + C over the positions, give the
base-frame tilt from U (C holds the accelerometer bias and a tilt of the table top), and
``fit_positions(..., tilt_correction=True)`` solves with the positions phi_j + eps_j
(:func:`table_axis_tilt`, :func:`tilted_axis_positions`). The budget's ``table_tilt`` term propagates the
exact reading errors of the tilted table through w (levelled or not, corrected or not).

Kalman filter (§7.4). Each of the four sensor outputs at a position is a constant c_i plus AR(2)
noise s_i plus white noise v_i (the model of §1.4.2, identified with
:func:`fogbook.denoise.fit_ar_plus_noise`); the states [c_i, s_i,t, s_i,t-1] of the four sensors make the
12-state filter. Its estimate of c_i at the end of a dwell replaces the plain mean.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
from scipy.linalg import block_diag, solve_toeplitz
from scipy.special import gammaincinv

from . import earth
from .denoise import ArNoiseModel, ar_state_space, rls_ar
from .filters import run_linear
from .rotation import dcm_from_euler, euler_from_dcm
from .units import DEG, from_si
from .validate import as_array, check_choice, check_int, check_nonnegative, check_positive

__all__ = [
    "SCHEMES", "MAX_LATITUDE", "scheme_positions", "axis_angles", "check_latitude", "level_from_accel",
    "levelled_rates", "HeadingSolution", "fit_positions", "heading_from_positions", "heading_weights",
    "structure_function", "NorthFinderErrors", "NorthFinderBudget", "error_budget", "error_vs_dwell",
    "optimal_dwell", "allan_optimal_dwell", "sensor_model_12", "kalman_12_reference", "kalman_means",
    "gls_weights", "ar2_autocov", "online_ar2_model", "check_positions", "wrap_angle", "parabolic_min",
    "RANDOM_TERMS", "DETERMINISTIC_TERMS", "TERMS", "NorthFinderWarning", "table_axis_tilt", "tilted_axis_positions",
    "index_weights", "SIGNAL_BAND",
]

#: the schemes of §7.3.1
SCHEMES = ("two", "four", "multi")
#: north finding refuses |latitude| at or beyond this (rad): Omega_N = Omega cos L vanishes at the pole
MAX_LATITUDE = 89.0 * DEG
_DISTINCT = 1e-6  # rad: positions closer than this (mod 2 pi) count as repeated
_LEVELS = 44      # octaves summed in the structure function (2^44 u > 1e13 u: far beyond any correlation time)
#: fitted horizontal Earth rate / Omega cos L outside this band: the readings do not show the Earth rate
SIGNAL_BAND = (0.5, 2.0)
_NO_SIGNAL = 1e-3           # below this ratio the readings carry no Earth-rate signal at all: refused
_RESIDUAL_OF_SIGNAL = 0.25  # a fit residual above this fraction of Omega cos L swamps the signal
_NOISE_QUANTILE = 0.999     # residual / stated noise above this chi-square quantile: the readings do not fit
#: (name, readings in that unit / readings in rad/s) checked when the fitted amplitude is far too large
_UNIT_GUESSES = (("deg/h (or arcsec/s)", 180.0 / math.pi * 3600.0),
                 ("deg/s", 180.0 / math.pi), ("mrad/s", 1e3), ("urad/s", 1e6), ("deg/min", 180.0 / math.pi * 60.0))


class NorthFinderWarning(UserWarning):
    """A north-finding fit whose readings do not look like the Earth rate at the given latitude."""


# ------------------------------------------------------------------------------------ geometry
def scheme_positions(scheme: str, n_positions: int | None = None, start: float = 0.0) -> np.ndarray:
    """Table positions (rad) of a scheme (Book §7.3.1).

    "two": start + [0, pi]; "four": start + [0, pi/2, pi, 3 pi/2]; "multi": ``n_positions`` (>= 3,
    default 8) equally spaced, start + 2 pi j / n.

    Parameters
    ----------
    scheme : {"two", "four", "multi"}
        The scheme.
    n_positions : int, optional
        Positions of "multi" (>= 3, default 8); must match the others.
    start : float
        First table angle (rad).

    Returns
    -------
    numpy.ndarray
        (P,) positions (rad).

    Raises
    ------
    ValueError
        If ``n_positions`` does not fit the scheme.
    """
    check_choice(scheme, "scheme", SCHEMES)
    start = float(earth.check_angles_rad(start, "start"))
    if scheme == "two":
        n = 2
    elif scheme == "four":
        n = 4
    else:
        n = 8 if n_positions is None else check_int(n_positions, "n_positions", minimum=3)
    if scheme != "multi" and n_positions not in (None, n):
        raise ValueError(f"n_positions must be {n} (or None) for the {scheme}-position scheme, got {n_positions}")
    return start + 2.0 * math.pi * np.arange(n) / n


def axis_angles(n_gyros: int) -> np.ndarray:
    """Sensitive-axis angles alpha_k (rad) in the table plane: (pi/2,) for one gyro (forward), (0, pi/2) for two.

    Parameters
    ----------
    n_gyros : int
        1 (forward gyro) or 2.

    Returns
    -------
    numpy.ndarray
        The angles.

    Raises
    ------
    ValueError
        If ``n_gyros`` is not 1 or 2.
    """
    n_gyros = check_int(n_gyros, "n_gyros", minimum=1)
    if n_gyros > 2:
        raise ValueError(f"n_gyros must be 1 or 2, got {n_gyros}")
    return np.array([math.pi / 2]) if n_gyros == 1 else np.array([0.0, math.pi / 2])


def check_latitude(latitude) -> float:
    """Latitude (rad) for north finding: finite, not in degrees, ``|L|`` < 89 deg (Omega cos L must not vanish).

    Parameters
    ----------
    latitude : float
        Latitude (rad).

    Returns
    -------
    float
        The latitude.

    Raises
    ------
    ValueError
        If it is not finite, looks like degrees, or is at or beyond ±89 deg.
    """
    lat = float(earth.check_enu_latitude(latitude, "latitude"))
    if abs(lat) >= MAX_LATITUDE:
        raise ValueError(f"latitude = {math.degrees(lat):.3f} deg is at or beyond +-89 deg: the horizontal Earth "
                         "rate Omega cos L is too small to find north")
    return lat


def _earth_components(lat: float) -> tuple[float, float]:
    w = earth.earth_rate_n(lat)
    return float(w[1]), float(w[2])


def check_positions(positions, n_rows: int | None = None) -> np.ndarray:
    """Table positions (rad): 1-D, finite, at least 2, not in degrees, distinct modulo 2 pi (one per rates row).

    Parameters
    ----------
    positions : array_like
        Table angles (rad).
    n_rows : int, optional
        Rows of the readings they must match.

    Returns
    -------
    numpy.ndarray
        The positions.

    Raises
    ------
    ValueError
        For fewer than 2, a count other than ``n_rows``, or repeated positions (or degrees, non-finite values).
    """
    pos = as_array(positions, "positions", ndim=1)
    if pos.size < 2:
        raise ValueError(f"positions needs at least 2 table positions, got {pos.size}")
    earth.check_angles_rad(pos, "positions", limit=4 * math.pi)
    if n_rows is not None and pos.size != n_rows:
        raise ValueError(f"positions has {pos.size} entries but rates has {n_rows} rows (one per position)")
    diff = np.abs(np.angle(np.exp(1j * (pos[:, None] - pos[None, :]))))
    diff[np.diag_indices(pos.size)] = np.inf
    if np.min(diff) < _DISTINCT:
        i, j = np.unravel_index(np.argmin(diff), diff.shape)
        raise ValueError(f"positions must be distinct (mod 2 pi): positions[{min(i, j)}] and positions[{max(i, j)}] "
                         "repeat the same table angle")
    return pos


def _design(pos: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Least-squares design (P*K, 2+K): rows [cos(phi_j+alpha_k), sin(phi_j+alpha_k), e_k], position-major."""
    ang = pos[:, None] + alpha[None, :]
    p, k = ang.shape
    h = np.zeros((p, k, 2 + k))
    h[..., 0], h[..., 1] = np.cos(ang), np.sin(ang)
    h[:, np.arange(k), 2 + np.arange(k)] = 1.0
    return h.reshape(p * k, 2 + k)


def _single_gyro_two(pos: np.ndarray, alpha: np.ndarray) -> bool:
    """True for the one-gyro two-position scheme (latitude-aided, needs a hint)."""
    if alpha.size != 1 or pos.size != 2:
        return False
    if abs(abs(np.angle(np.exp(1j * (pos[1] - pos[0])))) - math.pi) > 1e-9:
        raise ValueError("positions of the single-gyro two-position scheme must be 180 deg apart, got "
                         f"{np.degrees(pos[1] - pos[0]):.6g} deg")
    return True


def _check_rank(h: np.ndarray, pos: np.ndarray, n_gyros: int) -> None:
    if np.linalg.matrix_rank(h, tol=1e-9) < h.shape[1]:
        raise ValueError(f"positions: {pos.size} table positions with {n_gyros} gyro(s) cannot separate the heading "
                         f"from the gyro bias (need {h.shape[1]} independent readings; one gyro needs >= 3 positions "
                         "or the two-position scheme with a hint)")


def wrap_angle(angle):
    """Angle(s) wrapped to (-pi, pi] (rad).

    Parameters
    ----------
    angle : float or array_like
        Angles (rad).

    Returns
    -------
    float or numpy.ndarray
        The wrapped angles.
    """
    return np.angle(np.exp(1j * np.asarray(angle, float)))


# ------------------------------------------------------------------------------------ levelling
def level_from_accel(accel, latitude) -> tuple[np.ndarray, np.ndarray]:
    """Pitch and roll (rad) from the two horizontal accelerometers (Book §7.1.1).

    With f_x = -g cos(theta) sin(gamma), f_y = g sin(theta) and g the WGS-84 normal gravity at ``latitude``:
    theta = asin(f_y / g), gamma = asin(-f_x / (g cos theta)).

    Parameters
    ----------
    accel : (..., 2) array_like
        Mean specific force [f_x, f_y] (m/s^2).
    latitude : float
        Latitude (rad).

    Returns
    -------
    theta, gamma : numpy.ndarray
        Pitch and roll (rad).

    Raises
    ------
    ValueError
        If the specific force is not horizontal (``|f|`` < g/2: a table within 30 deg of level).
    """
    lat = check_latitude(latitude)
    f = as_array(accel, "accel", shape=(2,))
    g = earth.normal_gravity(lat)
    if np.any(np.abs(f) >= 0.5 * g):
        raise ValueError("accel must be horizontal specific force (|f| < g/2 m/s^2, a table within 30 deg of level); "
                         f"got max |f| = {np.max(np.abs(f)):.4g}")
    pitch = np.arcsin(f[..., 1] / g)
    roll = np.arcsin(-f[..., 0] / (g * np.cos(pitch)))
    return pitch, roll


def levelled_rates(rates, accel, latitude) -> np.ndarray:
    """Remove the tilt from the horizontal gyro readings (Book §7.1.1).

    h_y = (omega_y - Omega_U sin theta) / cos theta,
    h_x = (omega_x + Omega_U cos theta sin gamma - sin theta sin gamma h_y) / cos gamma.

    Parameters
    ----------
    rates : (P,) or (P, 2) array_like
        Forward gyro or [x, y] gyro means (rad/s).
    accel : (P, 2) array_like
        [f_x, f_y] means (m/s^2).
    latitude : float
        Latitude (rad).

    Returns
    -------
    numpy.ndarray
        The levelled readings, shaped like ``rates``.

    Raises
    ------
    ValueError
        If ``accel`` does not have one row per position.
    """
    lat = check_latitude(latitude)
    w = as_array(rates, "rates", ndim=(1, 2))
    f = as_array(accel, "accel", ndim=2, shape=(None, 2))
    if f.shape[0] != w.shape[0]:
        raise ValueError(f"accel must have one row per position ({w.shape[0]}), got {f.shape[0]}")
    _, omega_u = _earth_components(lat)
    pitch, roll = level_from_accel(f, lat)
    st, ct, sg, cg = np.sin(pitch), np.cos(pitch), np.sin(roll), np.cos(roll)
    wy = w if w.ndim == 1 else w[:, 1]
    hy = (wy - omega_u * st) / ct
    if w.ndim == 1:
        return hy
    hx = (w[:, 0] + omega_u * ct * sg - st * sg * hy) / cg
    return np.column_stack([hx, hy])


# ------------------------------------------------------------------------------------ heading
@dataclass(frozen=True)
class HeadingSolution:
    """Heading fix from the position means (Book §7.1.1).

    Attributes
    ----------
    heading : float
        rad, (-pi, pi], the library's yaw.
    horizontal_rate : float
        Estimated Omega_N (rad/s).
    biases : (K,) numpy.ndarray
        Estimated gyro biases (rad/s).
    residual_rms : float
        RMS fit residual (rad/s; 0 when the scheme has no redundancy).
    scheme : str
        "lsq" or "two-single".
    """

    heading: float
    horizontal_rate: float
    biases: np.ndarray
    residual_rms: float
    scheme: str

    def summary(self) -> str:
        """One line: heading, scheme, Omega_N, biases and residual.

        Returns
        -------
        str
            The line.
        """
        return (f"heading {math.degrees(self.heading):.4f} deg ({self.scheme}); Omega_N "
                f"{from_si(self.horizontal_rate, 'deg/h'):.4f} deg/h; biases "
                f"{np.array2string(from_si(self.biases, 'deg/h'), precision=4)} deg/h; residual "
                f"{from_si(self.residual_rms, 'deg/h'):.3g} deg/h")


def _rates_matrix(rates) -> np.ndarray:
    w = as_array(rates, "rates", ndim=(1, 2))
    w = w[:, None] if w.ndim == 1 else w
    if w.shape[1] not in (1, 2):
        raise ValueError(f"rates must be (P,) for one gyro or (P, 2) for two, got shape {w.shape}")
    return w


def fit_positions(rates, positions, latitude, *, accel=None, hint=None, noise=None,
                  tilt_correction: bool = False) -> HeadingSolution:
    """Solve the heading and the gyro biases from the mean readings at each table position (Book §7.1.1).

    Parameters
    ----------
    rates : (P,) forward-gyro means or (P, 2) [x, y] gyro means (rad/s), one row per position.
    positions : (P,) distinct table angles (rad).
    latitude : rad, |L| < 89 deg.
    accel : (P, 2) mean [f_x, f_y] (m/s^2), optional: level the readings first (:func:`levelled_rates`).
    hint : rad, a coarse heading; required by the one-gyro two-position scheme to choose between the
        two solutions of sin(psi + phi_1 + alpha) = (m_1 - m_2) / (2 Omega_N), ignored otherwise.
    noise : rad/s, optional: the 1-sigma noise of one dwell-mean reading. When given, a fit residual
        beyond the 99.9 % chi-square quantile of that noise raises a :class:`NorthFinderWarning`.
    tilt_correction : with ``accel``, estimate the tilt of the table axis from the accelerometer means
        (:func:`table_axis_tilt`) and solve with the positions that tilt makes (:func:`tilted_axis_positions`),
        removing the second-order index error of a tilted table (module docstring). The heading is then
        the Euler yaw of the body at table angle 0.

    Raises
    ------
    ValueError
        Readings with no Earth-rate signal (all zero, or a fitted horizontal Earth rate below 1e-3 of
        Omega cos L), or a fitted amplitude that matches Omega cos L in another unit (deg/h, deg/s, ...):
        the message names the unit the readings look like; ``tilt_correction`` without ``accel``; no
        ``hint`` for the one-gyro two-position scheme.
    TypeError
        If ``tilt_correction`` is not a bool.

    Warns
    -----
    NorthFinderWarning
        When the fitted horizontal Earth rate lies outside ``SIGNAL_BAND`` (0.5 - 2) times Omega cos L, the
        fit residual exceeds a quarter of Omega cos L, or (with ``noise``) the residual does not fit the
        stated noise: the heading is then not to be trusted (noise, a disturbed dwell, a wrong latitude or
        a disturbing rate as large as the Earth rate).

    Returns
    -------
    HeadingSolution
        The heading, the horizontal Earth rate and the biases.
    """
    lat = check_latitude(latitude)
    w = _rates_matrix(rates)
    pos = check_positions(positions, w.shape[0])
    if noise is not None:
        noise = check_positive(noise, "noise")
    if not isinstance(tilt_correction, (bool, np.bool_)):
        raise TypeError(f"tilt_correction must be True or False, got {tilt_correction!r}")
    if tilt_correction and accel is None:
        raise ValueError("tilt_correction needs the accelerometer means (accel=): they measure the table-axis tilt")
    alpha = axis_angles(w.shape[1])
    single = _single_gyro_two(pos, alpha)
    if accel is not None:
        if tilt_correction:
            pos = tilted_axis_positions(pos, table_axis_tilt(accel, pos, lat))
        w = _rates_matrix(levelled_rates(w[:, 0] if w.shape[1] == 1 else w, accel, lat))
    omega_n, _ = _earth_components(lat)
    if single:
        if hint is None:
            raise ValueError("hint (a coarse heading, rad) is required by the single-gyro two-position scheme: "
                             "sin(psi + phi_1 + alpha) has two solutions")
        hint = float(earth.check_angles_rad(hint, "hint", limit=4 * math.pi))
        _check_nonzero(w)
        x_raw = float((w[0, 0] - w[1, 0]) / (2.0 * omega_n))
        _check_signal(abs(x_raw), lat, lower=False)
        x = float(np.clip(x_raw, -1.0, 1.0))
        base = math.asin(x)
        cands = wrap_angle(np.array([base, math.pi - base]) - pos[0] - alpha[0])
        psi = float(cands[np.argmin(np.abs(wrap_angle(cands - hint)))])
        return HeadingSolution(psi, omega_n, np.array([0.5 * (w[0, 0] + w[1, 0])]), 0.0, "two-single")
    h = _design(pos, alpha)
    _check_rank(h, pos, alpha.size)
    _check_nonzero(w)
    sol, *_ = np.linalg.lstsq(h, w.ravel(), rcond=None)
    resid = w.ravel() - h @ sol
    dof = h.shape[0] - h.shape[1]
    rms = float(np.sqrt(resid @ resid / dof)) if dof > 0 else 0.0
    amplitude = float(math.hypot(sol[0], sol[1]))
    _check_signal(amplitude / omega_n, lat)
    _check_residual(rms, dof, omega_n, noise)
    return HeadingSolution(float(math.atan2(sol[0], sol[1])), amplitude, sol[2:], rms, "lsq")


def _check_nonzero(w: np.ndarray) -> None:
    if not np.any(w):
        raise ValueError("rates are all zero: the readings carry no Earth-rate signal (is the gyro output connected, "
                         "and are these the dwell means in rad/s?)")


def _check_signal(ratio: float, lat: float, *, lower: bool = True) -> None:
    """Refuse or warn when the fitted horizontal Earth rate is ``ratio`` times Omega cos L (see fit_positions)."""
    omega_n = float(earth.earth_rate_n(lat)[1])
    where = f"Omega cos L = {from_si(omega_n, 'deg/h'):.4g} deg/h at latitude {math.degrees(lat):.3f} deg"
    if lower and ratio < _NO_SIGNAL:
        raise ValueError(f"the readings carry no Earth-rate signal: the fitted horizontal Earth rate is {ratio:.3g} x "
                         f"{where} (constant readings? a gyro axis not horizontal?)")
    if ratio > 10 * SIGNAL_BAND[1]:
        for unit, factor in _UNIT_GUESSES:
            if abs(math.log(ratio / factor)) < math.log(1.5):
                raise ValueError(f"the fitted horizontal Earth rate is {ratio:.4g} x {where}: the readings look like "
                                 f"{unit}, not rad/s (convert with fogbook.units.to_si(x, {unit.split()[0]!r}))")
    if ratio > SIGNAL_BAND[1] or (lower and ratio < SIGNAL_BAND[0]):
        what = "(m1 - m2) / 2" if not lower else "the fitted horizontal Earth rate"
        warnings.warn(f"{what} is {ratio:.3g} x {where}, outside {SIGNAL_BAND[0]:g}-{SIGNAL_BAND[1]:g} x: the readings "
                      "do not show the Earth rate (noise or a disturbing rate as large as it, wrong units or latitude); "
                      "the heading is unreliable", NorthFinderWarning, stacklevel=3)


def _check_residual(rms: float, dof: int, omega_n: float, noise: float | None) -> None:
    """Warn when the fit residual swamps the Earth rate or does not fit the stated noise (see fit_positions)."""
    if dof <= 0:
        return
    if rms > _RESIDUAL_OF_SIGNAL * omega_n:
        warnings.warn(f"the fit residual {from_si(rms, 'deg/h'):.4g} deg/h is {rms / omega_n:.2g} x the horizontal Earth "
                      f"rate Omega cos L = {from_si(omega_n, 'deg/h'):.4g} deg/h: noise or a disturbance swamps the "
                      "signal, the heading is unreliable", NorthFinderWarning, stacklevel=3)
    elif noise is not None:
        limit = noise * math.sqrt(2.0 * float(gammaincinv(0.5 * dof, _NOISE_QUANTILE)) / dof)   # chi-square quantile
        if rms > limit:
            warnings.warn(f"the fit residual {from_si(rms, 'deg/h'):.4g} deg/h is {rms / noise:.3g} x the stated noise "
                          f"{from_si(noise, 'deg/h'):.4g} deg/h (99.9 % limit {limit / noise:.3g} x for {dof} degrees of "
                          "freedom): a reading does not fit the model (a disturbed dwell, a wrong table position, "
                          "or the noise is understated)", NorthFinderWarning, stacklevel=3)


def heading_from_positions(rates, positions, latitude, *, accel=None, hint=None, noise=None,
                           tilt_correction: bool = False) -> float:
    """Heading (rad, (-pi, pi], yaw counter-clockwise from north) from the position means (Book §7.1.1).

    Two-, four- and multi-position schemes by least squares with the constant gyro bias estimated
    and cancelled; see :func:`fit_positions` for the parameters, its errors and warnings.

    Parameters
    ----------
    rates : (P,) or (P, 2) array_like
        Gyro means per position (rad/s).
    positions : (P,) array_like
        Table angles (rad).
    latitude : float
        Latitude (rad), ``|L|`` < 89 deg.
    accel : (P, 2) array_like, optional
        Accelerometer means, to level the readings.
    hint : float, optional
        Coarse heading for the one-gyro two-position scheme.
    noise : float, optional
        1-sigma noise of one dwell-mean reading (rad/s).
    tilt_correction : bool
        Remove the table-axis tilt's index error.

    Returns
    -------
    float
        The heading (rad).
    """
    return fit_positions(rates, positions, latitude, accel=accel, hint=hint, noise=noise,
                         tilt_correction=tilt_correction).heading


def table_axis_tilt(accel, positions, latitude) -> np.ndarray:
    """Pitch and roll (rad) of the base frame -- the body at table angle 0 -- from the accelerometer means.

    The body at table angle phi is the base frame turned by phi about the table axis, so the horizontal
    specific force it measures is f_x + i f_y = U e^(-i phi) + C: U the base frame's own (f_x + i f_y), C a
    constant (the accelerometer bias and a tilt of the table top on its axis). Least squares over the
    positions (P >= 2 distinct) gives U, and theta_0 = asin(Im U / g), gamma_0 = asin(-Re U / (g cos theta_0)).
    ``accel`` (P, 2) [f_x, f_y] (m/s^2) in table axes, ``positions`` (P,) rad.

    Parameters
    ----------
    accel : (P, 2) array_like
        [f_x, f_y] means (m/s^2) in table axes.
    positions : (P,) array_like
        Table angles (rad).
    latitude : float
        Latitude (rad).

    Returns
    -------
    numpy.ndarray
        (2,) theta_0, gamma_0 (rad).
    """
    lat = check_latitude(latitude)
    pos = check_positions(positions)
    f = as_array(accel, "accel", ndim=2, shape=(pos.size, 2))
    z = f[:, 0] + 1j * f[:, 1]
    a = np.column_stack([np.exp(-1j * pos), np.ones(pos.size)])
    (u, _), *_ = np.linalg.lstsq(a, z, rcond=None)
    return np.array(level_from_accel([u.real, u.imag], lat))


def tilted_axis_positions(positions, tilt) -> np.ndarray:
    """Body Euler-yaw offsets of a tilted table: phi_j + eps_j, eps_j = yaw(C_x(theta_0) C_y(gamma_0) C_z(phi_j)) - phi_j.

    ``tilt`` = (theta_0, gamma_0), the pitch and roll (rad) of the base frame (:func:`table_axis_tilt`). With
    C_bn(phi) = C_z(Psi_0) C_x(theta_0) C_y(gamma_0) C_z(phi) the body's Euler yaw at table angle phi is
    Psi_0 + phi + eps: the levelled readings are exact horizontal readings at these angles (eps ~ tilt^2).

    Parameters
    ----------
    positions : (P,) array_like
        Table angles (rad).
    tilt : (2,) array_like
        (theta_0, gamma_0) (rad), below 30 deg.

    Returns
    -------
    numpy.ndarray
        (P,) phi_j + eps_j (rad).

    Raises
    ------
    ValueError
        If ``tilt`` is not two angles below 30 deg.
    """
    pos = as_array(positions, "positions", ndim=1)
    t = as_array(tilt, "tilt", ndim=1, shape=(2,))
    if np.any(np.abs(t) >= math.pi / 6):
        raise ValueError(f"tilt must be the table-axis pitch and roll in rad, below 30 deg; got {t.tolist()}")
    c0 = dcm_from_euler([t[0], t[1], 0.0])
    cz = dcm_from_euler(np.column_stack([np.zeros(pos.size), np.zeros(pos.size), pos]))
    yaw = euler_from_dcm(c0[None] @ cz)[:, 2]
    return pos + wrap_angle(yaw - pos)


def heading_weights(positions, heading, latitude, n_gyros: int = 2) -> np.ndarray:
    """First-order sensitivity w (P, K): delta psi = sum_jk w_jk e_jk for reading errors e (rad/s) (Book §7.2).

    Least squares: w = (cos psi L_A - sin psi L_B) / Omega_N with L = pinv(design). One gyro in two
    positions: w = [1, -1] / (2 Omega_N cos(psi + phi_1 + alpha)).

    Parameters
    ----------
    positions : (P,) array_like
        Table angles (rad).
    heading : float
        Heading psi (rad).
    latitude : float
        Latitude (rad), ``|L|`` < 89 deg.
    n_gyros : int
        1 (forward gyro) or 2.

    Returns
    -------
    numpy.ndarray
        (P, K) w (rad per rad/s).

    Raises
    ------
    ValueError
        If the heading puts the single gyro along the meridian in the two-position scheme.
    """
    lat = check_latitude(latitude)
    alpha = axis_angles(n_gyros)
    pos = check_positions(positions)
    psi = float(earth.check_angles_rad(heading, "heading", limit=4 * math.pi))
    omega_n, _ = _earth_components(lat)
    if _single_gyro_two(pos, alpha):
        c = math.cos(psi + pos[0] + alpha[0])
        if abs(c) < 1e-12:
            raise ValueError("heading puts the single gyro along the meridian: the two-position scheme is "
                             "insensitive there (infinite error)")
        return np.array([[0.5], [-0.5]]) / (omega_n * c)
    h = _design(pos, alpha)
    _check_rank(h, pos, alpha.size)
    lpinv = np.linalg.pinv(h)
    w = (math.cos(psi) * lpinv[0] - math.sin(psi) * lpinv[1]) / omega_n
    return w.reshape(pos.size, alpha.size)


# ------------------------------------------------------------------------------------ noise kernels
def structure_function(adev: Callable, u) -> np.ndarray:
    """Angle structure function D(u) = E[(theta(t+u) - theta(t))^2] from an Allan-deviation curve.

    D(u) = (u^2 / 2) sum_{k>=0} sigma_A^2(2^k u), the inverse of sigma_A^2(tau) = (4 D(tau) - D(2 tau)) /
    (2 tau^2), valid when sigma_A^2 falls at least as 1/tau at long tau (stationary rate noise: white,
    bias instability, Markov, quantisation). The series is summed over 44 octaves plus its geometric
    tail (equal to the last term when sigma_A^2 ~ 1/tau). ``adev`` maps an array of tau (s) to sigma_A.

    Parameters
    ----------
    adev : callable
        tau (s) array -> sigma_A.
    u : array_like
        Lags (s).

    Returns
    -------
    numpy.ndarray
        D(u) (rad^2 for a rate in rad/s).
    """
    u = np.asarray(u, float)
    out = np.zeros(u.shape)
    pos = u > 0
    if not np.any(pos):
        return out
    up = u[pos]
    taus = up[:, None] * 2.0 ** np.arange(_LEVELS)
    s2 = np.asarray(adev(taus.ravel()), float).reshape(taus.shape) ** 2
    out[pos] = 0.5 * up**2 * (s2.sum(axis=1) + s2[:, -1])
    return out


def _windows(n_pos: int, dwells: np.ndarray, gap: float) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (s) of each dwell, (n_d, P): dwell j covers [j (T + gap), j (T + gap) + T]."""
    j = np.arange(n_pos)
    start = j[None, :] * (dwells[:, None] + gap)
    return start, start + dwells[:, None]


def _stationary_var(w: np.ndarray, dwells: np.ndarray, gap: float, adev: Callable) -> np.ndarray:
    """Var(sum_jk w_jk mean_jk) for a stationary-rate noise of Allan deviation ``adev`` (same for every axis)."""
    s, e = _windows(w.shape[0], dwells, gap)
    t = np.concatenate([s, e], axis=1)                               # (n_d, 2P)
    lags = np.abs(t[:, :, None] - t[:, None, :])
    # the lags take few distinct values (|i - j| (T + gap) + {-T, 0, T}): evaluate D once per value
    values, inverse = np.unique(np.round(lags, 9), return_inverse=True)
    d = structure_function(adev, values)[inverse].reshape(lags.shape)
    out = np.zeros(dwells.size)
    for k in range(w.shape[1]):
        c = np.concatenate([-np.broadcast_to(w[:, k], s.shape), np.broadcast_to(w[:, k], e.shape)], axis=1)
        c = c / dwells[:, None]
        out += -0.5 * np.einsum("na,nab,nb->n", c, d, c)
    return np.maximum(out, 0.0)


def _rrw_var(w: np.ndarray, dwells: np.ndarray, gap: float, k_rrw: float) -> np.ndarray:
    """Var of the weighted dwell means of a rate random walk, Cov(W(t), W(t')) = K^2 min(t, t')."""
    a, b = _windows(w.shape[0], dwells, gap)
    ai, bi, bj_a = a[:, :, None], b[:, :, None], (b - a)[:, None, :]
    cross = 0.5 * (bi**2 - ai**2) * bj_a                              # window i before window j
    g = np.where(np.triu(np.ones((w.shape[0], w.shape[0]), bool), 1)[None], cross, 0.0)
    g = g + g.transpose(0, 2, 1)
    same = (b**3 - a**3) / 3.0 - a**2 * (b - a)
    idx = np.arange(w.shape[0])
    g[:, idx, idx] = same
    out = np.zeros(dwells.size)
    for k in range(w.shape[1]):
        out += np.einsum("a,nab,b->n", w[:, k], g, w[:, k])
    return k_rrw**2 * out / dwells**2


# ------------------------------------------------------------------------------------ budget
def _per_gyro(value, name: str, k: int) -> np.ndarray:
    v = as_array(value, name, ndim=(0, 1))
    if v.ndim == 0:
        return np.full(k, float(v))
    if v.size == 2 and k == 1:
        return v[1:]            # [x, y] given, one-gyro scheme: the forward (y) gyro
    if v.size != k:
        raise ValueError(f"{name} must be a scalar or have one entry per gyro ({k}), got {v.size}")
    return v


@dataclass(frozen=True)
class NorthFinderErrors:
    """Error sources of the north finder in SI units (Book §7.1.2-7.1.3, §7.2).

    Per-gyro values are a scalar or [x, y]; a one-gyro scheme uses the forward (y) entry.

    The magnetic term is the Faraday bias of the horizontal field expressed as one rate along magnetic
    north, ``magnetic_rate`` at ``declination``. A coil has an axial sensitivity (field along the gyro
    axis) and a radial one (field in the coil plane, from the fibre's twist and birefringence); in
    polarisation-maintaining (PM) fibre coils the radial term is usually the larger, and for a horizontal
    gyro it acts on the horizontal field component 90 deg away from the axis: the axial part gives a rate
    k_a H_h along the field direction, the radial part k_r H_h perpendicular to it, so their heading
    errors go as sin D and cos D respectively. :func:`fogbook.studies.northfinder.magnetic_rate_en`
    combines both into this one rate and declination.

    Attributes
    ----------
    gyro_bias : float or sequence of float
        Constant gyro bias (rad/s), scalar or per gyro.
    arw : float
        N (rad/sqrt(s)).
    bias_instability_adev : callable or None
        tau -> Allan deviation (rad/s) of the gyro's stationary correlated noise (bias instability, Markov,
        quantisation).
    rrw : float
        K (rad/s/sqrt(s)).
    ramp : float
        R (rad/s^2).
    scale_factor : float or sequence of float
        Scale-factor error per gyro (dimensionless).
    misalignment : float or sequence of float
        Horizontal axis misalignment per gyro (rad).
    magnetic_rate : float
        k_B H_h, the Faraday bias of the horizontal geomagnetic field along a gyro axis pointing to magnetic
        north (rad/s).
    declination : float
        D (rad, east positive).
    base_rate_en : (2,) sequence of float
        Horizontal angular rate of the base [east, north] (rad/s).
    latitude_error : float
        Error of the latitude given to the estimator (rad).
    accel_bias : (2,) sequence of float
        Accelerometer bias [x, y] (m/s^2).
    accel_vrw : float
        Accelerometer VRW (m/s/sqrt(s)).
    accel_bias_instability_adev : callable or None
        tau -> Allan deviation (m/s^2).
    accel_on_table : bool
        True (default) when the levelling accelerometers turn with the table: their constant bias is a
        constant tilt error, -Omega_U b / g on each gyro, cancelled; False when they sit on the base (aligned
        with the table axes at table angle 0): the bias is then a tilt error fixed in the navigation frame,
        the horizontal rate v = -(Omega_U / g) b_n (b_n the bias vector in E, N), and the budget's
        ``accel_bias`` term is its first-order error, about -tan L b_E / g.
    index_error : float or sequence of float
        rad, scalar (every position) or (P,): the table stops at phi_j + index_error_j while the estimator
        uses phi_j (deterministic, term ``index_error``: the exact reading errors through w).
    index_noise : float
        rad, 1 sigma of independent random index errors, one per position (term ``index_noise``:
        sigma sqrt(sum_j c_j^2), c_j of :func:`index_weights`).
    table_tilt : (2,) sequence of float
        (base_pitch, base_roll) (rad): the table axis tilted in the navigation frame as in
        :func:`fogbook.sim.turntable`, C_nt0 = C_x(base_pitch) C_y(base_roll) (term ``table_tilt``).
    levelled : bool
        The readings are levelled with the accelerometers (True, the default of the estimator and of
        :func:`fogbook.studies.northfinder.simulate`); False: the raw readings, where the tilt moves part of
        Omega_U onto the gyro axes (first order).
    tilt_corrected : bool
        The estimator corrects the levelled tilt's second-order index error
        (``fit_positions(..., tilt_correction=True)``): the ``table_tilt`` term is then 0.

    Raises
    ------
    TypeError
        If ``accel_on_table``, ``levelled`` or ``tilt_corrected`` is not a bool.
    ValueError
        If ``tilt_corrected`` without ``levelled``, or a negative ``index_noise``.
    """

    gyro_bias: float | Sequence[float] = 0.0
    arw: float = 0.0
    bias_instability_adev: Callable | None = None
    rrw: float = 0.0
    ramp: float = 0.0
    scale_factor: float | Sequence[float] = 0.0
    misalignment: float | Sequence[float] = 0.0
    magnetic_rate: float = 0.0
    declination: float = 0.0
    base_rate_en: Sequence[float] = (0.0, 0.0)
    latitude_error: float = 0.0
    accel_bias: Sequence[float] = (0.0, 0.0)
    accel_vrw: float = 0.0
    accel_bias_instability_adev: Callable | None = None
    accel_on_table: bool = True
    index_error: float | Sequence[float] = 0.0
    index_noise: float = 0.0
    table_tilt: Sequence[float] = (0.0, 0.0)
    levelled: bool = True
    tilt_corrected: bool = False

    def __post_init__(self):
        for name in ("accel_on_table", "levelled", "tilt_corrected"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise TypeError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if self.tilt_corrected and not self.levelled:
            raise ValueError("tilt_corrected needs levelled=True: the tilt is measured by the levelling accelerometers")
        check_nonnegative(self.index_noise, "index_noise")
        idx = as_array(self.index_error, "index_error", ndim=(0, 1))
        if np.any(np.abs(idx) >= 0.1):
            raise ValueError(f"index_error must be small table-angle errors in rad (|.| < 0.1 rad), got max "
                             f"{np.max(np.abs(idx)):.4g}: degrees? convert with fogbook.units.to_si(x, 'deg')")
        tilt = as_array(self.table_tilt, "table_tilt", ndim=1, shape=(2,))
        if np.any(np.abs(tilt) >= 0.5):
            raise ValueError(f"table_tilt must be the table-axis (base_pitch, base_roll) in rad, below 0.5 rad; "
                             f"got {tilt.tolist()}")
        for name in ("arw", "rrw", "accel_vrw"):
            check_nonnegative(getattr(self, name), name)
        for name in ("ramp", "magnetic_rate", "declination", "latitude_error"):
            float(as_array(getattr(self, name), name, ndim=0))
        as_array(self.base_rate_en, "base_rate_en", ndim=1, shape=(2,))
        as_array(self.accel_bias, "accel_bias", ndim=1, shape=(2,))
        for name in ("gyro_bias", "scale_factor", "misalignment"):
            as_array(getattr(self, name), name, ndim=(0, 1))
        for name in ("bias_instability_adev", "accel_bias_instability_adev"):
            v = getattr(self, name)
            if v is not None and not callable(v):
                raise TypeError(f"{name} must be a callable tau -> Allan deviation, or None")


#: budget terms that are 1-sigma random errors; the others are signed deterministic errors
RANDOM_TERMS = ("arw", "bias_instability", "rrw", "accel_noise", "index_noise")
DETERMINISTIC_TERMS = ("gyro_bias", "ramp", "scale_factor", "misalignment", "magnetic", "base_motion",
                       "latitude_error", "accel_bias", "index_error", "table_tilt")
TERMS = RANDOM_TERMS + DETERMINISTIC_TERMS


@dataclass(frozen=True)
class NorthFinderBudget:
    """Heading-error budget of one scheme (Book §7.2): each term (rad) and the total.

    Random terms (``RANDOM_TERMS``) are 1-sigma, the others signed first-order errors. Arrays of shape
    (n_dwell,) when made by :func:`error_vs_dwell`.

    Attributes
    ----------
    positions : (P,) table angles (rad).
    heading : float
        Heading (rad).
    latitude : float
        Latitude (rad).
    n_gyros : int
        1 or 2.
    dwell : numpy.ndarray
        Dwell per position (s).
    gap : float
        Time between dwells (s).
    terms : dict of str to numpy.ndarray
        Each term of :data:`TERMS` (rad).
    total : numpy.ndarray
        sqrt(sum of squares), the rms heading error (rad).
    total_time : numpy.ndarray
        P dwell + (P - 1) gap (s).
    """

    positions: np.ndarray
    heading: float
    latitude: float
    n_gyros: int
    dwell: np.ndarray
    gap: float
    terms: dict = field(repr=False)
    total: np.ndarray
    total_time: np.ndarray

    def __getattr__(self, name):
        terms = object.__getattribute__(self, "terms")
        if name in terms:
            return terms[name]
        raise AttributeError(name)

    def summary(self) -> str:
        """The scheme, then one line per term (arcsec) and the total.

        Returns
        -------
        str
            The text.
        """
        lines = [f"north-finding budget: {self.positions.size} positions, {self.n_gyros} gyro(s), heading "
                 f"{math.degrees(self.heading):.2f} deg, latitude {math.degrees(self.latitude):.2f} deg"]
        for name in TERMS:
            v = np.atleast_1d(self.terms[name])[0]
            lines.append(f"  {name:17s} {from_si(v, 'arcsec'):12.4g} arcsec {'(1 sigma)' if name in RANDOM_TERMS else ''}")
        lines.append(f"  {'total (rms)':17s} {from_si(np.atleast_1d(self.total)[0], 'arcsec'):12.4g} arcsec, "
                     f"time {np.atleast_1d(self.total_time)[0]:.0f} s")
        return "\n".join(lines)


def _random_variances(w: np.ndarray, dwells: np.ndarray, gap: float, errors: NorthFinderErrors,
                      lat: float, c_index: np.ndarray) -> dict:
    _, omega_u = _earth_components(lat)
    g = earth.normal_gravity(lat)
    ww = float(np.sum(w * w))
    out = {"arw": errors.arw**2 * ww / dwells, "rrw": _rrw_var(w, dwells, gap, errors.rrw)}
    out["bias_instability"] = (np.zeros(dwells.size) if errors.bias_instability_adev is None
                               else _stationary_var(w, dwells, gap, errors.bias_instability_adev))
    acc = errors.accel_vrw**2 * ww / dwells
    if errors.accel_bias_instability_adev is not None:
        acc = acc + _stationary_var(w, dwells, gap, errors.accel_bias_instability_adev)
    out["accel_noise"] = (omega_u / g) ** 2 * acc
    out["index_noise"] = np.full(dwells.size, errors.index_noise**2 * float(np.sum(c_index**2)))
    return out


def _deterministic(w: np.ndarray, pos: np.ndarray, psi: float, lat: float, dwells: np.ndarray, gap: float,
                   errors: NorthFinderErrors) -> dict:
    k = w.shape[1]
    alpha = axis_angles(k)
    omega_n, omega_u = _earth_components(lat)
    ang = psi + pos[:, None] + alpha[None, :]
    s, e = _windows(pos.size, dwells, gap)
    mid = 0.5 * (s + e)
    out = {"gyro_bias": np.sum(w * _per_gyro(errors.gyro_bias, "gyro_bias", k)[None, :])}
    out["ramp"] = errors.ramp * np.einsum("jk,nj->n", w, mid)
    out["scale_factor"] = np.sum(w * _per_gyro(errors.scale_factor, "scale_factor", k) * omega_n * np.sin(ang))
    out["misalignment"] = np.sum(w * _per_gyro(errors.misalignment, "misalignment", k) * omega_n * np.cos(ang))

    def horizontal(v_e, v_n):
        return np.sum(w * (v_e * np.cos(ang) + v_n * np.sin(ang)))

    out["magnetic"] = horizontal(errors.magnetic_rate * math.sin(errors.declination),
                                 errors.magnetic_rate * math.cos(errors.declination))
    out["base_motion"] = horizontal(*np.asarray(errors.base_rate_en, float))
    # latitude error: a wrong Omega_U only shifts the levelled readings by a constant (cancelled); the
    # one-gyro two-position scheme also divides by Omega_N: delta psi = tan(psi + phi_1 + alpha) tan L dL
    lat_term = 0.0
    if _single_gyro_two(pos, alpha):
        lat_term = math.tan(ang[0, 0]) * math.tan(lat) * errors.latitude_error
    out["latitude_error"] = lat_term
    # a constant accelerometer bias tilts the levelling by a constant: -Omega_U b_a / g on each gyro, cancelled
    # when the accelerometers turn with the table; on the base it is a tilt error fixed in n, the horizontal
    # rate -(Omega_U / g) b_n with b_n the bias vector in (E, N) (base axes at yaw psi), not cancelled
    g = earth.normal_gravity(lat)
    if errors.accel_on_table:
        ab = np.asarray(errors.accel_bias, float)[[1] if k == 1 else [0, 1]]
        out["accel_bias"] = np.sum(w * (-omega_u * ab / g)[None, :])
    else:
        bx, by = np.asarray(errors.accel_bias, float)
        b_east, b_north = bx * math.cos(psi) - by * math.sin(psi), bx * math.sin(psi) + by * math.cos(psi)
        out["accel_bias"] = horizontal(-omega_u * b_east / g, -omega_u * b_north / g)
    # index error: the exact reading errors of the rotated reading vectors, through w
    idx = np.broadcast_to(as_array(errors.index_error, "index_error", ndim=(0, 1)), pos.shape) \
        if np.ndim(errors.index_error) == 0 or np.size(errors.index_error) == pos.size else None
    if idx is None:
        raise ValueError(f"index_error must be a scalar or have one entry per position ({pos.size}), got "
                         f"{np.size(errors.index_error)}")
    out["index_error"] = np.sum(w * omega_n * (np.sin(ang + idx[:, None]) - np.sin(ang)))
    out["table_tilt"] = _table_tilt_error(w, pos, psi, lat, errors)
    return {name: np.broadcast_to(np.asarray(v, float), dwells.shape).copy() for name, v in out.items()}


def index_weights(positions, heading, latitude, n_gyros: int = 2) -> np.ndarray:
    """c (P,): delta psi = sum_j c_j delta phi_j for small index errors delta phi_j (rad) (Book §7.2).

    c_j = sum_k w_jk Omega_N cos(psi + phi_j + alpha_k) (:func:`heading_weights`). The c_j sum to 1 (a common
    index offset is a heading offset); two gyros at P equally spaced positions give c_j = 1/P.

    Parameters
    ----------
    positions : (P,) array_like
        Table angles (rad).
    heading : float
        Heading psi (rad).
    latitude : float
        Latitude (rad), ``|L|`` < 89 deg.
    n_gyros : int
        1 (forward gyro) or 2.

    Returns
    -------
    numpy.ndarray
        (P,) c_j.
    """
    lat = check_latitude(latitude)
    pos = check_positions(positions)
    psi = float(earth.check_angles_rad(heading, "heading", limit=4 * math.pi))
    w = heading_weights(pos, psi, lat, n_gyros)
    omega_n, _ = _earth_components(lat)
    return np.sum(w * omega_n * np.cos(psi + pos[:, None] + axis_angles(n_gyros)[None, :]), axis=1)


def _table_tilt_error(w: np.ndarray, pos: np.ndarray, psi: float, lat: float, errors: NorthFinderErrors) -> float:
    """Heading error of a tilted table axis: the exact reading errors through w, against the base frame's yaw.

    C_bn,j = C_nt0 C_z(psi + phi_j) (``table_tilt`` = (base_pitch, base_roll) of C_nt0); the truth is the Euler
    yaw Psi_0 of C_nt0 C_z(psi), the body at table angle 0. Levelled readings are Omega_N sin(Psi_j + alpha_k)
    with Psi_j the Euler yaw at position j; raw readings are omega_ie^n . (C_bn,j a_k). Either minus the model
    Omega_N sin(Psi_0 + phi_j + alpha_k) is the reading error; with ``tilt_corrected`` the levelled error is 0.
    """
    tilt = np.asarray(errors.table_tilt, float)
    if not np.any(tilt) or errors.tilt_corrected:
        return 0.0
    alpha = axis_angles(w.shape[1])
    omega_n, omega_u = _earth_components(lat)
    c_nt0 = dcm_from_euler([tilt[0], tilt[1], 0.0])
    c_bn = c_nt0[None] @ dcm_from_euler(np.column_stack([np.zeros(pos.size), np.zeros(pos.size), psi + pos]))
    psi0 = float(euler_from_dcm(c_nt0 @ dcm_from_euler([0.0, 0.0, psi]))[2])
    model = omega_n * np.sin(psi0 + pos[:, None] + alpha[None, :])
    if errors.levelled:
        yaw = euler_from_dcm(c_bn)[:, 2]
        reading = omega_n * np.sin(yaw[:, None] + alpha[None, :])
    else:
        axes = np.stack([np.cos(alpha), np.sin(alpha), np.zeros(alpha.size)])      # (3, K) in body axes
        reading = np.einsum("i,jik,kl->jl", np.array([0.0, omega_n, omega_u]), c_bn, axes)
    return float(np.sum(w * (reading - model)))


def error_vs_dwell(positions, heading, latitude, dwells, errors: NorthFinderErrors, *, gap: float = 0.0,
                   n_gyros: int = 2) -> NorthFinderBudget:
    """Error budget (Book §7.2, §7.3.3) for an array of dwell times (s) per position.

    ``gap`` (s) is the time between the end of one dwell's data and the start of the next (table slew
    plus settling); it matters for the correlated terms and the ramp.

    Parameters
    ----------
    positions : (P,) array_like
        Table angles (rad).
    heading : float
        Heading psi (rad).
    latitude : float
        Latitude (rad), ``|L|`` < 89 deg.
    dwells : array_like
        Dwells per position (s), > 0.
    errors : NorthFinderErrors
        The error sources.
    gap : float
        Time between the end of one dwell's data and the start of the next (s).
    n_gyros : int
        1 (forward gyro) or 2.

    Returns
    -------
    NorthFinderBudget
        The budget, each term an array over ``dwells``.

    Raises
    ------
    ValueError
        If a dwell is not positive.
    TypeError
        If ``errors`` is not a NorthFinderErrors.
    """
    lat = check_latitude(latitude)
    pos = check_positions(positions)
    dw = as_array(dwells, "dwells", ndim=(0, 1))
    dw = np.atleast_1d(dw)
    if np.any(dw <= 0):
        raise ValueError(f"dwell must be > 0 s, got min {np.min(dw)}")
    gap = check_nonnegative(gap, "gap")
    if not isinstance(errors, NorthFinderErrors):
        raise TypeError(f"errors must be a NorthFinderErrors, got {type(errors).__name__}")
    psi = float(earth.check_angles_rad(heading, "heading", limit=4 * math.pi))
    w = heading_weights(pos, psi, lat, n_gyros)
    c_index = np.sum(w * _earth_components(lat)[0] * np.cos(psi + pos[:, None] + axis_angles(n_gyros)[None, :]), axis=1)
    terms = {name: np.sqrt(v) for name, v in _random_variances(w, dw, gap, errors, lat, c_index).items()}
    terms.update(_deterministic(w, pos, psi, lat, dw, gap, errors))
    total = np.sqrt(sum(terms[name] ** 2 for name in TERMS))
    return NorthFinderBudget(pos, psi, lat, int(n_gyros), dw, gap, terms, total, pos.size * dw + (pos.size - 1) * gap)


def error_budget(positions, heading, latitude, dwell: float, errors: NorthFinderErrors, *, gap: float = 0.0,
                 n_gyros: int = 2) -> NorthFinderBudget:
    """Closed-form north-finding error budget of one scheme at one dwell (Book §7.2); terms are scalars.

    See the module docstring for the formulas and :func:`error_vs_dwell` for the arguments.

    Parameters
    ----------
    positions : (P,) array_like
        Table angles (rad).
    heading : float
        Heading psi (rad).
    latitude : float
        Latitude (rad), ``|L|`` < 89 deg.
    dwell : float
        Dwell per position (s).
    errors : NorthFinderErrors
        The error sources.
    gap : float
        Time between the end of one dwell's data and the start of the next (s).
    n_gyros : int
        1 (forward gyro) or 2.

    Returns
    -------
    NorthFinderBudget
        The budget.
    """
    dwell = check_positive(dwell, "dwell")
    b = error_vs_dwell(positions, heading, latitude, [dwell], errors, gap=gap, n_gyros=n_gyros)
    terms = {k: float(v[0]) for k, v in b.terms.items()}
    return NorthFinderBudget(b.positions, b.heading, b.latitude, b.n_gyros, np.float64(dwell), gap, terms,
                             float(b.total[0]), float(b.total_time[0]))


# ------------------------------------------------------------------------------------ dwell optimum
def parabolic_min(x: np.ndarray, y: np.ndarray) -> float:
    """Minimiser of y(x) on a log grid: the grid minimum refined by a parabola through its neighbours in log x.

    Parameters
    ----------
    x : numpy.ndarray
        The grid (> 0).
    y : numpy.ndarray
        Values on it.

    Returns
    -------
    float
        The minimiser.
    """
    i = int(np.argmin(y))
    if i == 0 or i == x.size - 1:
        return float(x[i])
    lx = np.log(x[i - 1:i + 2])
    a, b, _ = np.polyfit(lx, y[i - 1:i + 2], 2)
    return float(np.exp(-b / (2 * a))) if a > 0 else float(x[i])


def optimal_dwell(positions, heading, latitude, errors: NorthFinderErrors, *, gap: float = 0.0, n_gyros: int = 2,
                  dwells=None) -> tuple[float, float]:
    """Dwell (s) per position that minimises the total budgeted error, and that error (rad) (Book §7.3.3).

    Searched on ``dwells`` (default 200 log-spaced values, 1 s .. 1e5 s) and refined by a parabola in log dwell.

    Parameters
    ----------
    positions : (P,) array_like
        Table angles (rad).
    heading : float
        Heading psi (rad).
    latitude : float
        Latitude (rad), ``|L|`` < 89 deg.
    errors : NorthFinderErrors
        The error sources.
    gap : float
        Time between the end of one dwell's data and the start of the next (s).
    n_gyros : int
        1 (forward gyro) or 2.
    dwells : array_like, optional
        The search grid (s).

    Returns
    -------
    dwell : float
        The optimum dwell (s).
    error : float
        Its total error (rad).
    """
    grid = np.geomspace(1.0, 1e5, 200) if dwells is None else as_array(dwells, "dwells", ndim=1, min_len=3)
    b = error_vs_dwell(positions, heading, latitude, grid, errors, gap=gap, n_gyros=n_gyros)
    t = parabolic_min(grid, b.total)
    return t, float(error_budget(positions, heading, latitude, t, errors, gap=gap, n_gyros=n_gyros).total)


def allan_optimal_dwell(taus, adev) -> float:
    """The Allan-curve argument (Book §7.3.2-7.3.3): the best dwell is the tau of the smallest Allan deviation.

    For two gyros at 0/180 deg with contiguous dwells, sigma_psi(T) = sigma_A(T) / (sqrt(2) Omega_N)
    exactly, so the optimum dwell is argmin sigma_A. ``taus`` (s) and ``adev`` (any unit) describe the
    curve (e.g. :func:`fogbook.allan.allan_deviation` of a static record); the grid minimum is refined by
    a parabola in log tau.

    Parameters
    ----------
    taus : array_like
        Cluster times (s), > 0.
    adev : array_like
        Allan deviation at ``taus`` (any unit).

    Returns
    -------
    float
        The best dwell (s).

    Raises
    ------
    ValueError
        If a tau is not positive.
    """
    t = as_array(taus, "taus", ndim=1, min_len=3)
    a = as_array(adev, "adev", ndim=1, shape=(t.size,))
    if np.any(t <= 0):
        raise ValueError("taus must be > 0")
    return parabolic_min(t, a)


# ------------------------------------------------------------------------------------ 12-state filter
def ar2_autocov(ar, q: float, nlags: int) -> np.ndarray:
    """Autocovariances gamma_0..gamma_nlags of a stationary AR(2) s_t = a1 s_t-1 + a2 s_t-2 + w_t, Var w = q.

    Yule-Walker in closed form (Box & Jenkins eq. 3.2.27): gamma_0 = q (1 - a2) / ((1 + a2)((1 - a2)^2 - a1^2)),
    gamma_1 = a1 gamma_0 / (1 - a2), gamma_k = a1 gamma_k-1 + a2 gamma_k-2; exact and O(nlags) however close
    the roots are to the unit circle.

    Parameters
    ----------
    ar : (2,) array_like
        [a1, a2].
    q : float
        Var w.
    nlags : int
        Largest lag.

    Returns
    -------
    numpy.ndarray
        (nlags + 1,) gamma_0..gamma_nlags.

    Raises
    ------
    ValueError
        If the AR(2) is not stationary.
    """
    a = as_array(ar, "ar", ndim=1, shape=(2,))
    q = check_positive(q, "q")
    nlags = check_int(nlags, "nlags", minimum=1)
    a1, a2 = float(a[0]), float(a[1])
    if not (abs(a2) < 1 and a2 + a1 < 1 and a2 - a1 < 1):
        raise ValueError(f"ar = {a} is not a stationary AR(2) (need |a2| < 1, a1 + a2 < 1, a2 - a1 < 1)")
    g = np.empty(nlags + 1)
    g[0] = q * (1 - a2) / ((1 + a2) * ((1 - a2) ** 2 - a1**2))
    g[1] = a1 * g[0] / (1 - a2)
    for k in range(2, nlags + 1):
        g[k] = a1 * g[k - 1] + a2 * g[k - 2]
    return g


def online_ar2_model(x, lam: float = 1.0, white_fraction: float = 1e-6) -> ArNoiseModel:
    """Online AR(2) model of a static sensor output (Book §7.4.1) by recursive least squares.

    :func:`fogbook.denoise.rls_ar` (p = 2, forgetting factor ``lam``) on the de-meaned record gives the
    AR(2) coefficients and the one-step prediction-error variance q. The filter of §7.4.2 treats the
    record as constant + AR(2) noise; a white part of ``white_fraction`` Var(x) keeps its measurement
    covariance positive definite (the pure AR(2) model is its limit).

    Parameters
    ----------
    x : (n,) array_like
        The static record.
    lam : float
        Forgetting factor.
    white_fraction : float
        White part, as a fraction of Var(x).

    Returns
    -------
    fogbook.denoise.ArNoiseModel
        The AR(2)-plus-noise model.
    """
    z = as_array(x, "x", ndim=1, min_len=50)
    check_positive(white_fraction, "white_fraction")
    fit = rls_ar(z, 2, lam)
    ar, q = fit.final, float(fit.sigma2[-1])
    gam = ar2_autocov(ar, q, 1)          # raises when the estimate is not stationary
    return ArNoiseModel(ar, q, white_fraction * float(np.var(z)), float(gam[0]))


def _check_models(models) -> tuple[ArNoiseModel, ...]:
    models = tuple(models)
    if not models or not all(isinstance(m, ArNoiseModel) for m in models):
        raise TypeError("models must be a sequence of fogbook.denoise.ArNoiseModel (one per sensor)")
    for i, m in enumerate(models):
        if m.ar.size != 2:
            raise ValueError(f"models[{i}] must be AR(2) (Book §7.4.1), got AR({m.ar.size})")
    return models


def sensor_model_12(models, prior_var: float = 1e6):
    """12-state model of the north finder's four sensors (Book §7.4.2), blocks [c_i, s_i,t, s_i,t-1].

    Each sensor i: c_i constant (F = 1, no process noise), s_i AR(2) with driving variance q_i,
    z_i = c_i + s_i + v_i with Var(v_i) = r_i.

    Parameters
    ----------
    models : sequence of fogbook.denoise.ArNoiseModel
        One AR(2)-plus-noise model per sensor.
    prior_var : float
        Prior variance of each constant, in units of the sensor's output variance.

    Returns
    -------
    F, H, Q, R, P0 : numpy.ndarray
        Block-diagonal model; P0 holds ``prior_var`` times the sensor's output variance for c_i and the
        stationary AR(2) covariance for s_i.
    """
    models = _check_models(models)
    prior_var = check_positive(prior_var, "prior_var")
    fs, hs, qs, rs, ps = [], [], [], [], []
    for m in models:
        f_ar, _, q_ar = ar_state_space(m.ar, m.q)
        gam = ar2_autocov(m.ar, m.q, 1)
        fs.append(block_diag([[1.0]], f_ar))
        hs.append(np.array([[1.0, 1.0, 0.0]]))
        qs.append(block_diag([[0.0]], q_ar))
        rs.append([[m.r]])
        ps.append(block_diag([[prior_var * (m.signal_var + m.r)]], [[gam[0], gam[1]], [gam[1], gam[0]]]))
    return block_diag(*fs), block_diag(*hs), block_diag(*qs), block_diag(*rs), block_diag(*ps)


def kalman_12_reference(z, models, prior_mean=None, prior_var: float = 1e6) -> np.ndarray:
    """Plain 12-state Kalman filter over one dwell (Book §7.4.2), through :func:`fogbook.filters.run_linear`.

    The reference for :func:`kalman_means`.

    Parameters
    ----------
    z : (n, S) array_like
        Samples of the S sensors (rad/s or m/s^2).
    models : sequence of fogbook.denoise.ArNoiseModel
        One AR(2)-plus-noise model per sensor.
    prior_mean : (S,) array_like, optional
        Prior of the constants; default the first sample.
    prior_var : float
        Prior variance of each constant, in units of the sensor's output variance.

    Returns
    -------
    numpy.ndarray
        (S,) estimate of each c_i at the last sample.

    Raises
    ------
    ValueError
        If ``z`` does not have one column per model.
    """
    models = _check_models(models)
    zz = as_array(z, "z", ndim=2, min_len=3)
    if zz.shape[1] != len(models):
        raise ValueError(f"z must have one column per model ({len(models)}), got {zz.shape[1]}")
    F, H, Q, R, P0 = sensor_model_12(models, prior_var)
    m0 = zz[0] if prior_mean is None else as_array(prior_mean, "prior_mean", ndim=1, shape=(zz.shape[1],))
    x0 = np.zeros(3 * zz.shape[1])
    x0[0::3] = m0
    run = run_linear(F, H, Q, R, x0, P0, zz)
    return run.x[-1, 0::3]


def gls_weights(model: ArNoiseModel, n: int, prior_var: float = 1e6) -> tuple[np.ndarray, float]:
    """Weights g (n,) and prior weight g0 with c_hat = g . z + g0 m0: the Kalman estimate of c at the last sample.

    The filter with a N(m0, p0) prior on c and stationary AR(2)-plus-white noise is the Bayesian
    generalised least squares c_hat = (1' S^-1 z + m0 / p0) / (1' S^-1 1 + 1 / p0), S the Toeplitz noise
    covariance (solved by Levinson recursion, scipy ``solve_toeplitz``), p0 = prior_var (Var s + r).

    Parameters
    ----------
    model : fogbook.denoise.ArNoiseModel
        The sensor's AR(2)-plus-noise model.
    n : int
        Samples in the dwell.
    prior_var : float
        Prior variance of each constant, in units of the sensor's output variance.

    Returns
    -------
    g : (n,) numpy.ndarray
        Weights of the samples.
    g0 : float
        Weight of the prior mean.

    Raises
    ------
    TypeError
        If ``model`` is not an ArNoiseModel.
    """
    if not isinstance(model, ArNoiseModel):
        raise TypeError("model must be a fogbook.denoise.ArNoiseModel")
    n = check_int(n, "n", minimum=3)
    prior_var = check_positive(prior_var, "prior_var")
    col = ar2_autocov(model.ar, model.q, n - 1)
    col[0] += model.r
    u = solve_toeplitz(col, np.ones(n))
    p0 = prior_var * (model.signal_var + model.r)
    den = float(u.sum()) + 1.0 / p0
    return u / den, (1.0 / p0) / den


def kalman_means(z, models, prior_var: float = 1e6) -> np.ndarray:
    """Fast 12-state filter estimate of each sensor's constant at the end of a dwell (Book §7.4.2).

    Equal to :func:`kalman_12_reference` (prior mean = first sample) by the GLS identity of :func:`gls_weights`;
    vectorised over leading axes (Monte Carlo runs, positions).

    Parameters
    ----------
    z : (..., n, S) array_like
        Samples of the S sensors.
    models : sequence of fogbook.denoise.ArNoiseModel
        One AR(2)-plus-noise model per sensor.
    prior_var : float
        Prior variance of each constant, in units of the sensor's output variance.

    Returns
    -------
    numpy.ndarray
        (..., S) estimates.

    Raises
    ------
    ValueError
        If ``z`` does not have one column per model.
    """
    models = _check_models(models)
    zz = as_array(z, "z", ndim=(2, 3, 4))
    n, s = zz.shape[-2], zz.shape[-1]
    if s != len(models):
        raise ValueError(f"z must have one column per model ({len(models)}), got {s}")
    out = np.empty(zz.shape[:-2] + (s,))
    for i, m in enumerate(models):
        g, g0 = gls_weights(m, n, prior_var)
        out[..., i] = zz[..., :, i] @ g + g0 * zz[..., 0, i]
    return out
