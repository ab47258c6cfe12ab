"""WGS-84 Earth model: radii of curvature, normal gravity, Earth and transport rates,
geodetic <-> ECEF (Book §4.1 navigation equations, §5.2 gravity and Earth rate in alignment).

Constants are the defining WGS-84 values (NIMA TR8350.2, 3rd edition, Table 3.1 and 3.3):
semi-major axis ``A``, flattening ``F``, ``GM`` and Earth rate ``OMEGA_IE``; the first
eccentricity squared ``E2 = F (2 - F)``.

Frames: navigation n = East-North-Up at the point; Earth frame e = ECEF (x through
latitude 0 / longitude 0, z through the North pole). Latitudes ``lat`` are geodetic, in
rad, in [-pi/2, pi/2] (anything outside raises ``ValueError`` naming ``lat``); longitudes
in rad; heights in m above the ellipsoid.
"""
from __future__ import annotations

import numpy as np

from .units import EARTH_RATE
from .validate import as_array

__all__ = [
    "A",
    "F",
    "B",
    "E2",
    "GM",
    "OMEGA_IE",
    "GAMMA_E",
    "GAMMA_P",
    "SOMIGLIANA_K",
    "M_RATIO",
    "radii",
    "normal_gravity",
    "gravity_n",
    "earth_rate_n",
    "transport_rate_n",
    "geodetic_to_ecef",
    "ecef_to_geodetic",
    "dcm_ne",
    "POLE_MARGIN",
    "DEGREES_HINT",
    "check_enu_latitude",
    "check_angles_rad",
]

A = 6378137.0  #: semi-major axis a, m
F = 1.0 / 298.257223563  #: flattening f
B = A * (1.0 - F)  #: semi-minor axis b = a (1 - f), m
E2 = F * (2.0 - F)  #: first eccentricity squared e^2 = f (2 - f)
GM = 3.986004418e14  #: Earth's gravitational constant, m^3/s^2
OMEGA_IE = EARTH_RATE  #: Earth rotation rate, rad/s
GAMMA_E = 9.7803253359  #: normal gravity at the equator, m/s^2 (TR8350.2 Table 3.4)
GAMMA_P = 9.8321849378  #: normal gravity at the poles, m/s^2
SOMIGLIANA_K = 0.00193185265241  #: k = b gamma_p / (a gamma_e) - 1
M_RATIO = OMEGA_IE**2 * A**2 * B / GM  #: m = omega^2 a^2 b / GM (about 0.00344978650684)

#: iterations of Bowring's method. Measured: after one, the latitude error is < 1 um for
#: |h| <= 10 km and ~0.5 m for h = -3000 km or +10000 km; after two it is at the double-precision
#: floor (~1e-16 rad, 1e-9 m) for all of those; three leave a margin.
_BOWRING_ITERATIONS = 3

#: ENU mechanization and error model are singular at the poles (sec L); refuse within this margin (rad)
POLE_MARGIN = 1e-6
#: how an angle given in degrees where radians are expected is reported
DEGREES_HINT = "looks like degrees — convert with fogbook.units.to_si(x, 'deg')"


def _degrees_latitude(lat: np.ndarray) -> bool:
    """True when some |lat| lies in (pi/2, 90]: impossible in rad, plausible in degrees."""
    a = np.abs(lat)
    return bool(np.any((a > np.pi / 2) & (a <= 90.0)))


def _lat(lat) -> np.ndarray:
    lat = as_array(lat, "lat")
    if np.any(np.abs(lat) > np.pi / 2):
        hint = f"; {DEGREES_HINT}" if _degrees_latitude(lat) else ""
        raise ValueError(f"lat must be a geodetic latitude in [-pi/2, pi/2] rad, got max |lat| = "
                         f"{np.max(np.abs(lat))}{hint}")
    return lat


def check_enu_latitude(lat, name: str = "lat") -> np.ndarray:
    """Latitude (rad) checked for the ENU navigation equations (Book §4.1), returned as an array.

    Raises ``ValueError`` naming ``name`` when a value lies in (pi/2, 90] ("looks like degrees"),
    beyond pi/2 otherwise, or within :data:`POLE_MARGIN` of a pole, where the ENU equations divide
    by cos L (sec L, tan L are infinite).

    Parameters
    ----------
    lat : array_like
        Geodetic latitude, rad.
    name : str, optional
        Argument name used in error messages (default ``"lat"``).

    Returns
    -------
    numpy.ndarray
        ``lat`` as a float array.

    Raises
    ------
    ValueError
        As above: degrees, beyond pi/2, or at a pole.
    """
    lat = as_array(lat, name)
    if _degrees_latitude(lat):
        raise ValueError(f"{name} = {np.max(np.abs(lat)):g} is beyond pi/2 rad: it {DEGREES_HINT}")
    if np.any(np.abs(lat) >= np.pi / 2 - POLE_MARGIN):
        raise ValueError(f"{name} is at (or beyond) a pole; the ENU navigation frame is singular there "
                         "(sec L is infinite)")
    return lat


def check_angles_rad(angles, name: str, limit: float = 2 * np.pi) -> np.ndarray:
    """Angles in rad (Euler angles, amplitudes) checked for values only plausible in degrees.

    Raises ``ValueError`` naming ``name`` when some |angle| exceeds ``limit`` (default 2 pi):
    no attitude needs such an angle in rad, while 10 or 45 is an ordinary angle in degrees.

    Parameters
    ----------
    angles : array_like
        Angles, rad.
    name : str
        Argument name used in error messages.
    limit : float, optional
        The largest |angle| accepted, rad (default 2 pi).

    Returns
    -------
    numpy.ndarray
        ``angles`` as a float array.

    Raises
    ------
    ValueError
        If some |angle| exceeds ``limit``.
    """
    angles = as_array(angles, name)
    if np.any(np.abs(angles) > limit):
        raise ValueError(f"{name} has |value| = {np.max(np.abs(angles)):g} > {limit:.4g} rad: it {DEGREES_HINT}")
    return angles


def radii(lat) -> tuple[np.ndarray, np.ndarray]:
    """Meridian and prime-vertical radii of curvature (bare, without height).

    ``R_M = a (1 - e^2) / (1 - e^2 sin^2 L)^(3/2)`` and ``R_N = a / (1 - e^2 sin^2 L)^(1/2)``;
    the navigation equations use ``R_M + h`` and ``R_N + h``.

    Parameters
    ----------
    lat : array_like
        Geodetic latitude, rad.

    Returns
    -------
    (R_M, R_N) : tuple of numpy.ndarray (float for scalar input), m
    """
    lat = _lat(lat)
    w2 = 1.0 - E2 * np.sin(lat) ** 2
    r_n = A / np.sqrt(w2)
    r_m = A * (1.0 - E2) / w2**1.5
    return _out(r_m), _out(r_n)


def _out(x: np.ndarray):
    return float(x) if np.ndim(x) == 0 else x


def normal_gravity(lat, h=0.0):
    """WGS-84 normal gravity magnitude (m/s^2) at geodetic latitude ``lat`` and height ``h``.

    On the ellipsoid, Somigliana's closed form (TR8350.2 eq. 4-1)::

        gamma_0 = gamma_e (1 + k sin^2 L) / sqrt(1 - e^2 sin^2 L)

    Above it, the second-order free-air expansion (TR8350.2 eq. 4-3)::

        gamma_h = gamma_0 [1 - (2/a)(1 + f + m - 2 f sin^2 L) h + (3/a^2) h^2]

    with ``m = omega^2 a^2 b / GM``; accurate to about 1e-6 m/s^2 up to ~20 km
    (the truncated series; valid for the heights of terrestrial and airborne INS).

    Parameters
    ----------
    lat : array_like
        Geodetic latitude, rad.
    h : array_like, optional
        Height above the ellipsoid, m (default 0).

    Returns
    -------
    float or numpy.ndarray
        Normal gravity, m/s^2 (a float for scalar input).
    """
    lat = _lat(lat)
    h = as_array(h, "h")
    s2 = np.sin(lat) ** 2
    gamma0 = GAMMA_E * (1.0 + SOMIGLIANA_K * s2) / np.sqrt(1.0 - E2 * s2)
    factor = 1.0 - (2.0 / A) * (1.0 + F + M_RATIO - 2.0 * F * s2) * h + (3.0 / A**2) * h**2
    return _out(gamma0 * factor)


def gravity_n(lat, h=0.0) -> np.ndarray:
    """Normal gravity vector in the ENU navigation frame, ``g_n = [0, 0, -g(L, h)]`` (m/s^2).

    Parameters
    ----------
    lat : array_like
        Geodetic latitude, rad.
    h : array_like, optional
        Height above the ellipsoid, m (default 0).

    Returns
    -------
    numpy.ndarray
        Shape ``broadcast(lat, h).shape + (3,)``, m/s^2.
    """
    g = np.asarray(normal_gravity(lat, h))
    zeros = np.zeros_like(g)
    return np.stack([zeros, zeros, -g], axis=-1)


def earth_rate_n(lat) -> np.ndarray:
    """Earth rate in the ENU frame, ``omega_ie^n = [0, omega cos L, omega sin L]`` (rad/s).

    Parameters
    ----------
    lat : array_like
        Geodetic latitude, rad.

    Returns
    -------
    numpy.ndarray
        Shape ``lat.shape + (3,)``, rad/s.
    """
    lat = _lat(lat)
    return np.stack([np.zeros_like(lat), OMEGA_IE * np.cos(lat), OMEGA_IE * np.sin(lat)], axis=-1)


def transport_rate_n(lat, h, v_n) -> np.ndarray:
    """Transport rate ``omega_en^n`` (rad/s): the ENU frame's turn as it is carried over the ellipsoid.

    ``omega_en^n = [-v_N/(R_M + h), v_E/(R_N + h), v_E tan L/(R_N + h)]`` (Book §4.1).
    Singular at the poles (``tan L``): the ENU frame is undefined there.

    Parameters
    ----------
    lat, h : array_like
        Geodetic latitude (rad) and height (m).
    v_n : array_like, shape (..., 3)
        Velocity ``[v_E, v_N, v_U]`` in m/s; broadcast against ``lat`` and ``h``.

    Returns
    -------
    numpy.ndarray
        Shape ``(..., 3)``, rad/s.
    """
    lat = _lat(lat)
    h = as_array(h, "h")
    v_n = as_array(v_n, "v_n", shape=(3,))
    r_m, r_n = (np.asarray(r) for r in radii(lat))
    v_e, v_north = v_n[..., 0], v_n[..., 1]
    return np.stack(
        [-v_north / (r_m + h), v_e / (r_n + h), v_e * np.tan(lat) / (r_n + h)], axis=-1
    )


def geodetic_to_ecef(lat, lon, h=0.0) -> np.ndarray:
    """ECEF position (m) of a geodetic point.

    ``x = (R_N + h) cos L cos lon``, ``y = (R_N + h) cos L sin lon``,
    ``z = (R_N (1 - e^2) + h) sin L``. Returns shape ``broadcast(lat, lon, h).shape + (3,)``.

    Parameters
    ----------
    lat : array_like
        Geodetic latitude, rad.
    lon : array_like
        Longitude, rad.
    h : array_like, optional
        Height above the ellipsoid, m (default 0).

    Returns
    -------
    numpy.ndarray
        ECEF position, m, shape ``broadcast(lat, lon, h).shape + (3,)``.
    """
    lat = _lat(lat)
    lon = as_array(lon, "lon")
    h = as_array(h, "h")
    r_n = A / np.sqrt(1.0 - E2 * np.sin(lat) ** 2)
    cos_lat = np.cos(lat)
    x = (r_n + h) * cos_lat * np.cos(lon)
    y = (r_n + h) * cos_lat * np.sin(lon)
    z = (r_n * (1.0 - E2) + h) * np.sin(lat)
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def ecef_to_geodetic(r) -> tuple:
    """Geodetic latitude (rad), longitude (rad) and height (m) of ECEF positions ``r`` (..., 3).

    Bowring's method iterated: with ``p = hypot(x, y)`` and ``e'^2 = e^2/(1 - e^2)``, start
    from the reduced latitude ``beta = atan2(z, (1 - f) p)`` and repeat::

        L    = atan2(z + e'^2 b sin^3 beta, p - e^2 a cos^3 beta)
        beta = atan2((1 - f) sin L, cos L)

    then ``h = p cos L + z sin L - a sqrt(1 - e^2 sin^2 L)`` (well conditioned at all
    latitudes, including the poles). Converges to below 1e-9 m in a few iterations for
    points from deep below the surface to far above it; points within ``a/2`` of the
    Earth's centre (where the geodetic latitude is ill-defined) raise ``ValueError``.

    Parameters
    ----------
    r : array_like, shape (..., 3)
        ECEF positions, m.

    Returns
    -------
    (lat, lon, h) : tuple of float or numpy.ndarray
        Latitude and longitude in rad, height in m (floats for a single position).

    Raises
    ------
    ValueError
        If a position lies within a/2 of the Earth's centre.
    """
    r = as_array(r, "r", shape=(3,))
    if np.any(np.linalg.norm(r, axis=-1) < 0.5 * A):
        raise ValueError("r must lie at least a/2 (about 3189 km) from the Earth's centre")
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    p = np.hypot(x, y)
    ep2 = E2 / (1.0 - E2)
    beta = np.arctan2(z, (1.0 - F) * p)
    for _ in range(_BOWRING_ITERATIONS):
        lat = np.arctan2(z + ep2 * B * np.sin(beta) ** 3, p - E2 * A * np.cos(beta) ** 3)
        beta = np.arctan2((1.0 - F) * np.sin(lat), np.cos(lat))
    lat = np.clip(lat, -np.pi / 2, np.pi / 2)
    lon = np.arctan2(y, x)
    h = p * np.cos(lat) + z * np.sin(lat) - A * np.sqrt(1.0 - E2 * np.sin(lat) ** 2)
    return _out(lat), _out(lon), _out(h)


def dcm_ne(lat, lon) -> np.ndarray:
    """``C_ne`` mapping ENU navigation vectors to ECEF vectors, ``v_e = C_ne @ v_n``.

    Its columns are the local East, North and Up unit vectors in ECEF::

        E = [-sin lon, cos lon, 0]
        N = [-sin L cos lon, -sin L sin lon, cos L]
        U = [cos L cos lon, cos L sin lon, sin L]

    Parameters
    ----------
    lat : array_like
        Geodetic latitude, rad.
    lon : array_like
        Longitude, rad.

    Returns
    -------
    numpy.ndarray
        Shape ``broadcast(lat, lon).shape + (3, 3)``.
    """
    lat = _lat(lat)
    lon = as_array(lon, "lon")
    lat, lon = np.broadcast_arrays(lat, lon)
    sl, cl = np.sin(lat), np.cos(lat)
    so, co = np.sin(lon), np.cos(lon)
    east = np.stack([-so, co, np.zeros_like(so)], axis=-1)
    north = np.stack([-sl * co, -sl * so, cl], axis=-1)
    up = np.stack([cl * co, cl * so, sl], axis=-1)
    return np.stack([east, north, up], axis=-1)
