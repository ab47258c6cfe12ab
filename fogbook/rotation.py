"""Attitude representations: quaternions, direction-cosine matrices, Euler angles,
rotation vectors and skew matrices (Book §4.2 attitude-update overview, §4.3 rotation vector).

Frames and naming
-----------------
* Navigation frame n: East-North-Up (ENU). Body frame b: Right-Forward-Up (x to the
  right, y forward along the vehicle's nose, z up through the roof).
* A direction-cosine matrix (DCM) is named after what it maps: ``C_bn`` takes body
  components to navigation components, ``v_n = C_bn @ v_b``. Its columns are the body
  axes written in the navigation frame.
* Quaternions are scalar-first ``q = [q0, q1, q2, q3]`` with the Hamilton product
  (``i*j = k``). ``q_bn`` is the quaternion of ``C_bn``: ``v_n = q_bn ⊗ [0, v_b] ⊗ q_bn*``.
  A rotation vector ``phi`` (rad) describes the same rotation as
  ``q = [cos(|phi|/2), sin(|phi|/2) * phi/|phi|]``; composing ``q_a ⊗ q_b`` applies
  ``q_b`` first (in the body) and ``q_a`` after it.

Euler angles (the convention of Chinese inertial-navigation texts)
-------------------------------------------------------------------
Arrays of Euler angles are ordered ``[pitch, roll, yaw]`` = ``[theta, gamma, psi]`` (rad)
and define::

    C_bn = C_z(psi) @ C_x(theta) @ C_y(gamma)

where ``C_x, C_y, C_z`` are right-handed (counter-clockwise when seen from the tip of
the axis) rotations of a vector about the x, y and z axes, e.g.
``C_z(psi) = [[cos psi, -sin psi, 0], [sin psi, cos psi, 0], [0, 0, 1]]``. Starting from
the body aligned with ENU (right = East, forward = North, up = Up), the body is turned
by yaw ``psi`` about Up, then by pitch ``theta`` about its own right axis, then by roll
``gamma`` about its own forward axis. Written out::

    C_bn = [[cg*cp - sg*st*sp,  -ct*sp,  sg*cp + cg*st*sp],
            [cg*sp + sg*st*cp,   ct*cp,  sg*sp - cg*st*cp],
            [-sg*ct,             st,     cg*ct           ]]

with ``st = sin(theta)``, ``cg = cos(gamma)``, ``sp = sin(psi)``, etc. Hence

* **pitch** ``theta = asin(C_bn[2, 1])`` in ``[-90°, 90°]``, positive nose up;
* **roll** ``gamma = atan2(-C_bn[2, 0], C_bn[2, 2])`` in ``(-180°, 180°]``, positive when
  the right wing goes down (a right-handed turn about the forward axis);
* **yaw** ``psi = atan2(-C_bn[0, 1], C_bn[1, 1])`` in ``(-180°, 180°]``, measured from
  North and **positive counter-clockwise seen from above, i.e. towards West**. A
  compass heading (clockwise from North) is ``-psi``.

At pitch exactly ±90° (gimbal lock; detected when ``cos(theta)`` is below
``GIMBAL_LOCK_TOL``) only ``psi + gamma`` (pitch +90°) or ``psi - gamma`` (pitch -90°)
is defined; :func:`euler_from_dcm` then returns roll = 0 and puts the whole angle in yaw,
``psi = atan2(C_bn[1, 0], C_bn[0, 0])``, which reproduces the same ``C_bn``.

Numerical care
--------------
* Small angles: the ratios ``sin(x/2)/x``, ``sin(x)/x``, ``(1-cos x)/x^2`` and
  ``angle/sin(angle/2)`` are evaluated by Taylor series below ``SMALL_ANGLE``
  (1e-3 rad; the first omitted term is below 1e-20 relative), so rotation vectors of
  1e-12 rad or exactly zero convert exactly.
* Near 180°: :func:`quat_from_dcm` uses Shepperd's method (take the square root of the
  largest of ``1 + trace`` and ``1 + 2*C_ii - trace``), and :func:`rotvec_from_quat`
  uses ``2*atan2(|q_v|, q0)`` after making ``q0 >= 0``, so ``|phi| <= pi`` always.
* Quaternions returned by :func:`quat_from_dcm`, :func:`quat_from_euler` have
  ``q0 >= 0`` (``q`` and ``-q`` are the same rotation).

Unit quaternions
----------------
Functions that read a quaternion as a rotation (:func:`quat_rotate`,
:func:`dcm_from_quat`, :func:`rotvec_from_quat`, :func:`euler_from_quat`) require
``| |q| - 1 | <= QUAT_UNIT_TOL`` (1e-6) and raise ``ValueError`` naming the argument
otherwise; within that tolerance they use ``q/|q|``, so their results are exact
rotations even for a quaternion that has drifted slightly off the unit sphere. The
algebraic operations (:func:`quat_multiply`, :func:`quat_conjugate`,
:func:`quat_normalize`) accept any finite quaternion. DCM inputs to
:func:`quat_from_dcm`, :func:`rotvec_from_dcm` and :func:`euler_from_dcm` must be
rotation matrices within ``DCM_ORTHO_TOL`` (``max|C^T C - I| <= 1e-6``, ``det > 0``);
use :func:`dcm_orthonormalize` first for a matrix that has drifted further.

All functions are vectorised over leading axes: ``(..., 3)`` vectors, ``(..., 4)``
quaternions, ``(..., 3, 3)`` matrices, with numpy broadcasting where two arrays meet.
"""
from __future__ import annotations

import numpy as np

from .validate import as_array, check_positive

__all__ = [
    "SMALL_ANGLE",
    "QUAT_UNIT_TOL",
    "DCM_ORTHO_TOL",
    "GIMBAL_LOCK_TOL",
    "skew",
    "quat_multiply",
    "quat_conjugate",
    "quat_normalize",
    "check_unit_quaternion",
    "check_rotation_matrix",
    "quat_rotate",
    "quat_from_rotvec",
    "rotvec_from_quat",
    "dcm_from_quat",
    "quat_from_dcm",
    "dcm_from_rotvec",
    "rotvec_from_dcm",
    "dcm_from_euler",
    "euler_from_dcm",
    "quat_from_euler",
    "euler_from_quat",
    "dcm_orthonormalize",
    "compose_rotvec",
]

#: below this angle (rad) the trigonometric ratios are evaluated by Taylor series
SMALL_ANGLE = 1e-3
#: allowed deviation of |q| from 1 where a unit quaternion is required
QUAT_UNIT_TOL = 1e-6
#: allowed max|C^T C - I| where a rotation matrix is required
DCM_ORTHO_TOL = 1e-6
#: cos(pitch) below this value is treated as gimbal lock by euler_from_dcm
GIMBAL_LOCK_TOL = 1e-12


# ----------------------------------------------------------------------------- input checks
def _vectors(v, name: str) -> np.ndarray:
    return as_array(v, name, shape=(3,))


def _quats(q, name: str) -> np.ndarray:
    return as_array(q, name, shape=(4,))


def _matrices(C, name: str) -> np.ndarray:
    return as_array(C, name, shape=(3, 3))


def _check_broadcast(a: np.ndarray, b: np.ndarray, names: str) -> None:
    """Raise ``ValueError`` naming both arguments unless their leading axes broadcast."""
    try:
        np.broadcast_shapes(a.shape[:-1], b.shape[:-1])
    except ValueError:
        raise ValueError(
            f"{names} must broadcast over their leading axes, got shapes {a.shape} and {b.shape}"
        ) from None


def check_unit_quaternion(q, name: str = "q", tol: float = QUAT_UNIT_TOL) -> np.ndarray:
    """Check that ``q`` holds finite unit quaternions and return them normalised.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Scalar-first quaternions.
    name : str
        Argument name used in the error message.
    tol : float
        Largest allowed ``| |q| - 1 |``.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        ``q / |q|``.

    Raises
    ------
    ValueError
        If ``q`` has the wrong shape, is not finite, or any ``| |q| - 1 | > tol``.
    """
    tol = check_positive(tol, "tol")
    q = _quats(q, name)
    norm = np.sqrt(np.einsum("...i,...i->...", q, q))
    worst = float(np.abs(norm - 1.0).max()) if norm.size else 0.0
    if worst > tol:
        raise ValueError(f"{name} must hold unit quaternions: | |{name}| - 1 | reaches {worst:.3g} > tol={tol:g}")
    return q / norm[..., None]


def check_rotation_matrix(C, name: str = "C", tol: float = DCM_ORTHO_TOL) -> np.ndarray:
    """Check that ``C`` holds proper rotation matrices (``C^T C = I`` within ``tol``, det > 0).

    Returns ``C`` as a float array of shape (..., 3, 3); raises ``ValueError`` naming ``name``.

    Parameters
    ----------
    C : array_like
        Matrices, shape (..., 3, 3).
    name : str, optional
        Argument name used in the error message; default ``"C"``.
    tol : float, optional
        Largest allowed max|C^T C - I|, > 0; default ``DCM_ORTHO_TOL`` (1e-6).

    Returns
    -------
    numpy.ndarray
        ``C`` as floats, shape (..., 3, 3), unchanged (not re-orthonormalised).

    Raises
    ------
    ValueError
        If ``C`` has the wrong shape or holds NaN/inf, max|C^T C - I| > ``tol``, a determinant is <= 0 (a
        reflection), or ``tol`` is not > 0.
    TypeError
        If ``C`` or ``tol`` is not real numeric.
    """
    tol = check_positive(tol, "tol")
    C = _matrices(C, name)
    e = [[C[..., r, c] for c in range(3)] for r in range(3)]  # e[r][c] = C_rc
    gram = [e[0][i] * e[0][j] + e[1][i] * e[1][j] + e[2][i] * e[2][j] - (i == j) for i in range(3) for j in range(i, 3)]
    worst = max(float(np.max(np.abs(g))) for g in gram) if C.size else 0.0
    if worst > tol:
        raise ValueError(f"{name} must be orthonormal: max|{name}^T {name} - I| = {worst:.3g} > tol={tol:g}")
    det = (
        e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1])
        - e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0])
        + e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0])
    )
    if C.size and np.any(det <= 0):
        raise ValueError(f"{name} must be a proper rotation (det = +1); a reflection was given")
    return C


# ----------------------------------------------------------------------------- series helpers
def _sinc_half(angle_sq: np.ndarray) -> np.ndarray:
    """``sin(x/2)/x`` from ``x^2``; series 1/2 - x^2/48 + x^4/3840 below SMALL_ANGLE."""
    x = np.sqrt(angle_sq)
    small = x < SMALL_ANGLE
    safe = np.where(small, 1.0, x)
    series = 0.5 - angle_sq / 48.0 + angle_sq**2 / 3840.0
    return np.where(small, series, np.sin(0.5 * safe) / safe)


def _rodrigues_coeffs(angle_sq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``a = sin(x)/x`` and ``b = (1 - cos x)/x^2 = 2 sin^2(x/2)/x^2`` from ``x^2``."""
    x = np.sqrt(angle_sq)
    small = x < SMALL_ANGLE
    safe = np.where(small, 1.0, x)
    a_series = 1.0 - angle_sq / 6.0 + angle_sq**2 / 120.0
    b_series = 0.5 - angle_sq / 24.0 + angle_sq**2 / 720.0
    a = np.where(small, a_series, np.sin(safe) / safe)
    b = np.where(small, b_series, 2.0 * (np.sin(0.5 * safe) / safe) ** 2)
    return a, b


# ----------------------------------------------------------------------------- basic algebra
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis with broadcasting (component form; several times faster
    than ``np.cross`` for small arrays)."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.result_type(a, b))
    out[..., 0] = ay * bz - az * by
    out[..., 1] = az * bx - ax * bz
    out[..., 2] = ax * by - ay * bx
    return out


def skew(v) -> np.ndarray:
    """Skew-symmetric (cross-product) matrix: ``skew(a) @ b == cross(a, b)``.

    ``skew(v) = [[0, -v3, v2], [v3, 0, -v1], [-v2, v1, 0]]`` (Book §4.3, the ``[phi x]`` matrix).

    Parameters
    ----------
    v : array_like, shape (..., 3)

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
    """
    v = _vectors(v, "v")
    out = np.zeros(v.shape + (3,))
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    out[..., 0, 1], out[..., 0, 2] = -z, y
    out[..., 1, 0], out[..., 1, 2] = z, -x
    out[..., 2, 0], out[..., 2, 1] = -y, x
    return out


def quat_multiply(p, q) -> np.ndarray:
    """Hamilton product ``p ⊗ q`` (Book §4.2): ``[p0 q0 - pv.qv, p0 qv + q0 pv + pv x qv]``.

    Broadcasts over leading axes; the inputs need not be unit quaternions.

    Parameters
    ----------
    p : array_like
        Left factor, scalar-first quaternions, shape (..., 4).
    q : array_like
        Right factor (applied first), shape (..., 4), broadcast against ``p``.

    Returns
    -------
    numpy.ndarray
        ``p ⊗ q``, shape broadcast(p, q).

    Raises
    ------
    ValueError
        If an input does not have a last axis of 4, holds NaN/inf, or their leading axes do not broadcast.
    TypeError
        If an input is not real numeric array-like.
    """
    p = _quats(p, "p")
    q = _quats(q, "q")
    _check_broadcast(p, q, "p and q")
    p0, p1, p2, p3 = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    q0, q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
            p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 + p2 * q0 + p3 * q1 - p1 * q3,
            p0 * q3 + p3 * q0 + p1 * q2 - p2 * q1,
        ],
        axis=-1,
    )


def quat_conjugate(q) -> np.ndarray:
    """Conjugate ``q* = [q0, -q1, -q2, -q3]`` (the inverse of a unit quaternion).

    Parameters
    ----------
    q : array_like
        Scalar-first quaternions, shape (..., 4), any norm.

    Returns
    -------
    numpy.ndarray
        ``q*``, same shape as ``q``.

    Raises
    ------
    ValueError
        If ``q`` does not have a last axis of length 4 or holds NaN/inf.
    TypeError
        If ``q`` is not real numeric array-like.
    """
    q = _quats(q, "q")
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_normalize(q) -> np.ndarray:
    """Return ``q / |q|``; raises ``ValueError`` for a zero quaternion.

    Parameters
    ----------
    q : array_like
        Scalar-first quaternions, shape (..., 4), each non-zero.

    Returns
    -------
    numpy.ndarray
        Unit quaternions ``q / |q|``, same shape as ``q``.

    Raises
    ------
    ValueError
        If a quaternion is zero, ``q`` does not have a last axis of 4, or holds NaN/inf.
    TypeError
        If ``q`` is not real numeric array-like.
    """
    q = _quats(q, "q")
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(norm == 0):
        raise ValueError("q must be non-zero to be normalised")
    return q / norm


def quat_rotate(q, v) -> np.ndarray:
    """Rotate vectors: ``v' = q ⊗ [0, v] ⊗ q*`` for unit ``q`` (so ``v_n = quat_rotate(q_bn, v_b)``).

    Evaluated as ``v + 2 q0 (qv x v) + 2 qv x (qv x v)``. ``q`` must be a unit quaternion
    within ``QUAT_UNIT_TOL`` (it is normalised before use).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Unit quaternions (scalar first), e.g. ``q_bn``.
    v : array_like, shape (..., 3)
        Broadcast against ``q`` over the leading axes.

    Returns
    -------
    numpy.ndarray
        The rotated vectors ``v'``, shape (broadcast of the leading axes) + (3,).

    Raises
    ------
    ValueError
        If ``q`` is not a unit quaternion within ``QUAT_UNIT_TOL``, an input has the wrong last axis or holds
        NaN/inf, or the leading axes do not broadcast.
    TypeError
        If an input is not real numeric array-like.
    """
    q = check_unit_quaternion(q, "q")
    v = _vectors(v, "v")
    _check_broadcast(q, v, "q and v")
    q0, qv = q[..., :1], q[..., 1:]
    t = 2.0 * _cross(qv, v)
    return v + q0 * t + _cross(qv, t)


# ----------------------------------------------------------------------------- rotation vector <-> quaternion
def quat_from_rotvec(phi) -> np.ndarray:
    """Quaternion of a rotation vector (Book §4.3): ``q = [cos(|phi|/2), sin(|phi|/2)/|phi| * phi]``.

    Exact for any length: ``|phi| > pi`` gives ``q0 < 0`` (the same rotation as
    ``phi - 2 pi phi/|phi|``); ``phi = 0`` gives ``[1, 0, 0, 0]``.

    Parameters
    ----------
    phi : array_like
        Rotation vectors (rad), shape (..., 3), any length.

    Returns
    -------
    numpy.ndarray
        Unit quaternions, shape (..., 4).

    Raises
    ------
    ValueError
        If ``phi`` does not have a last axis of length 3 or holds NaN/inf.
    TypeError
        If ``phi`` is not real numeric array-like.
    """
    phi = _vectors(phi, "phi")
    angle_sq = np.sum(phi * phi, axis=-1)
    q0 = np.cos(0.5 * np.sqrt(angle_sq))
    return np.concatenate([q0[..., None], _sinc_half(angle_sq)[..., None] * phi], axis=-1)


def rotvec_from_quat(q) -> np.ndarray:
    """Rotation vector of a unit quaternion, with ``|phi| <= pi``.

    After making ``q0 >= 0``, ``|phi| = 2 atan2(|qv|, q0)`` and ``phi = |phi|/|qv| * qv``;
    for ``|qv| / q0 < SMALL_ANGLE / 2`` the ratio is the series
    ``(2/q0) (1 - t^2/3 + t^4/5)`` with ``t = |qv|/q0``. At exactly 180° (``q0 = 0``) the
    sign of the returned axis follows ``qv``.

    Raises ``ValueError`` if ``q`` is not a unit quaternion within ``QUAT_UNIT_TOL``.

    Parameters
    ----------
    q : array_like
        Unit quaternions, shape (..., 4).

    Returns
    -------
    numpy.ndarray
        Rotation vectors phi (rad), |phi| <= pi, shape (..., 3).

    Raises
    ------
    ValueError
        If ``q`` does not have shape (..., 4), holds NaN/inf, or has ``| |q| - 1 |`` > ``QUAT_UNIT_TOL``.
    TypeError
        If ``q`` is not real numeric array-like.
    """
    q = check_unit_quaternion(q, "q")
    q = np.where(q[..., :1] < 0, -q, q)
    q0, qv = q[..., 0], q[..., 1:]
    s = np.linalg.norm(qv, axis=-1)
    small = s < 0.5 * SMALL_ANGLE * q0
    safe_s = np.where(small, 1.0, s)
    safe_q0 = np.where(small, q0, 1.0)
    t2 = np.where(small, (s / safe_q0) ** 2, 0.0)
    series = (2.0 / safe_q0) * (1.0 - t2 / 3.0 + t2**2 / 5.0)
    ratio = np.where(small, series, 2.0 * np.arctan2(s, q0) / safe_s)
    return ratio[..., None] * qv


# ----------------------------------------------------------------------------- quaternion <-> DCM
def _dcm_from_unit_quat(q: np.ndarray) -> np.ndarray:
    q0, q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    C = np.empty(q.shape[:-1] + (3, 3))
    C[..., 0, 0] = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    C[..., 0, 1] = 2.0 * (q1 * q2 - q0 * q3)
    C[..., 0, 2] = 2.0 * (q1 * q3 + q0 * q2)
    C[..., 1, 0] = 2.0 * (q1 * q2 + q0 * q3)
    C[..., 1, 1] = q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3
    C[..., 1, 2] = 2.0 * (q2 * q3 - q0 * q1)
    C[..., 2, 0] = 2.0 * (q1 * q3 - q0 * q2)
    C[..., 2, 1] = 2.0 * (q2 * q3 + q0 * q1)
    C[..., 2, 2] = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    return C


def dcm_from_quat(q) -> np.ndarray:
    """DCM of a unit quaternion (Book §4.2), ``C = (q0^2 - qv.qv) I + 2 qv qv^T + 2 q0 [qv x]``.

    ``dcm_from_quat(q_bn)`` is ``C_bn``. ``q`` must be unit within ``QUAT_UNIT_TOL``.

    Parameters
    ----------
    q : array_like
        Unit quaternions, shape (..., 4).

    Returns
    -------
    numpy.ndarray
        Rotation matrices, shape (..., 3, 3).

    Raises
    ------
    ValueError
        If ``q`` does not have shape (..., 4), holds NaN/inf, or has ``| |q| - 1 |`` > ``QUAT_UNIT_TOL``.
    TypeError
        If ``q`` is not real numeric array-like.
    """
    return _dcm_from_unit_quat(check_unit_quaternion(q, "q"))


def _quat_from_rotation(C: np.ndarray) -> np.ndarray:
    """Shepperd's method on already-validated rotation matrices; returns q0 >= 0, unit norm."""
    c00, c11, c22 = C[..., 0, 0], C[..., 1, 1], C[..., 2, 2]
    trace = c00 + c11 + c22
    # products[..., k, :] = 4 q_k [q0, q1, q2, q3]; its diagonal holds 4 q_k^2, the largest is used
    products = np.empty(C.shape[:-2] + (4, 4))
    products[..., 0, 0] = 1.0 + trace
    products[..., 1, 1] = 1.0 + 2.0 * c00 - trace
    products[..., 2, 2] = 1.0 + 2.0 * c11 - trace
    products[..., 3, 3] = 1.0 + 2.0 * c22 - trace
    products[..., 0, 1] = products[..., 1, 0] = C[..., 2, 1] - C[..., 1, 2]  # 4 q0 q1
    products[..., 0, 2] = products[..., 2, 0] = C[..., 0, 2] - C[..., 2, 0]  # 4 q0 q2
    products[..., 0, 3] = products[..., 3, 0] = C[..., 1, 0] - C[..., 0, 1]  # 4 q0 q3
    products[..., 1, 2] = products[..., 2, 1] = C[..., 0, 1] + C[..., 1, 0]  # 4 q1 q2
    products[..., 1, 3] = products[..., 3, 1] = C[..., 0, 2] + C[..., 2, 0]  # 4 q1 q3
    products[..., 2, 3] = products[..., 3, 2] = C[..., 1, 2] + C[..., 2, 1]  # 4 q2 q3
    k = np.argmax(np.diagonal(products, axis1=-2, axis2=-1), axis=-1)
    row = np.take_along_axis(products, k[..., None, None], axis=-2)[..., 0, :]
    q = row / np.linalg.norm(row, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def quat_from_dcm(C) -> np.ndarray:
    """Unit quaternion (``q0 >= 0``) of a rotation matrix by Shepperd's largest-diagonal method.

    With ``T = trace(C)``, the four quantities ``1 + T`` and ``1 + 2 C_ii - T`` equal
    ``4 q0^2`` and ``4 q_i^2``; the largest one is square-rooted and the other three
    components follow from ``C_ij -/+ C_ji`` divided by it, which stays accurate at 180°.
    ``quat_from_dcm(C_bn)`` is ``q_bn``. ``C`` must be a rotation matrix within ``DCM_ORTHO_TOL``.

    Parameters
    ----------
    C : array_like
        Rotation matrices, shape (..., 3, 3).

    Returns
    -------
    numpy.ndarray
        Unit quaternions with q0 >= 0, shape (..., 4).

    Raises
    ------
    ValueError
        If ``C`` does not have shape (..., 3, 3), holds NaN/inf, is not orthonormal within ``DCM_ORTHO_TOL``
        or has det <= 0.
    TypeError
        If ``C`` is not real numeric array-like.
    """
    return _quat_from_rotation(check_rotation_matrix(C, "C"))


# ----------------------------------------------------------------------------- rotation vector <-> DCM
def dcm_from_rotvec(phi) -> np.ndarray:
    """Rodrigues' formula (Book §4.3): ``C = I + sin(p)/p [phi x] + (1 - cos p)/p^2 [phi x]^2``, ``p = |phi|``.

    Parameters
    ----------
    phi : array_like
        Rotation vectors (rad), shape (..., 3).

    Returns
    -------
    numpy.ndarray
        Rotation matrices, shape (..., 3, 3).

    Raises
    ------
    ValueError
        If ``phi`` does not have a last axis of length 3 or holds NaN/inf.
    TypeError
        If ``phi`` is not real numeric array-like.
    """
    phi = _vectors(phi, "phi")
    angle_sq = np.sum(phi * phi, axis=-1)
    a, b = _rodrigues_coeffs(angle_sq)
    K = skew(phi)
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def rotvec_from_dcm(C) -> np.ndarray:
    """Rotation vector (``|phi| <= pi``) of a rotation matrix, via Shepperd's quaternion.

    Parameters
    ----------
    C : array_like
        Rotation matrices, shape (..., 3, 3).

    Returns
    -------
    numpy.ndarray
        Rotation vectors phi (rad), |phi| <= pi, shape (..., 3).

    Raises
    ------
    ValueError
        If ``C`` does not have shape (..., 3, 3), holds NaN/inf, is not orthonormal within ``DCM_ORTHO_TOL``
        or has det <= 0.
    TypeError
        If ``C`` is not real numeric array-like.
    """
    return rotvec_from_quat(_quat_from_rotation(check_rotation_matrix(C, "C")))


# ----------------------------------------------------------------------------- Euler angles
def dcm_from_euler(euler) -> np.ndarray:
    """``C_bn = C_z(psi) C_x(theta) C_y(gamma)`` from ``euler = [pitch theta, roll gamma, yaw psi]`` (rad).

    See the module docstring for the written-out matrix and the sign conventions.

    Parameters
    ----------
    euler : array_like
        Euler angles [pitch, roll, yaw] (rad), shape (..., 3).

    Returns
    -------
    numpy.ndarray
        ``C_bn``, shape (..., 3, 3).

    Raises
    ------
    ValueError
        If ``euler`` does not have a last axis of length 3 or holds NaN/inf.
    TypeError
        If ``euler`` is not real numeric array-like.
    """
    euler = _vectors(euler, "euler")
    st, sg, sp = np.sin(euler[..., 0]), np.sin(euler[..., 1]), np.sin(euler[..., 2])
    ct, cg, cp = np.cos(euler[..., 0]), np.cos(euler[..., 1]), np.cos(euler[..., 2])
    C = np.empty(euler.shape[:-1] + (3, 3))
    C[..., 0, 0] = cg * cp - sg * st * sp
    C[..., 0, 1] = -ct * sp
    C[..., 0, 2] = sg * cp + cg * st * sp
    C[..., 1, 0] = cg * sp + sg * st * cp
    C[..., 1, 1] = ct * cp
    C[..., 1, 2] = sg * sp - cg * st * cp
    C[..., 2, 0] = -sg * ct
    C[..., 2, 1] = st
    C[..., 2, 2] = cg * ct
    return C


def _wrap_pi(angle: np.ndarray) -> np.ndarray:
    """Map atan2's -pi onto +pi so angles lie in (-pi, pi]."""
    return np.where(angle <= -np.pi, np.pi, angle)


def _euler_from_rotation(C: np.ndarray) -> np.ndarray:
    cos_pitch = np.hypot(C[..., 2, 0], C[..., 2, 2])
    pitch = np.arctan2(C[..., 2, 1], cos_pitch)
    locked = cos_pitch < GIMBAL_LOCK_TOL
    roll = np.where(locked, 0.0, np.arctan2(-C[..., 2, 0], C[..., 2, 2]))
    yaw = np.where(
        locked, np.arctan2(C[..., 1, 0], C[..., 0, 0]), np.arctan2(-C[..., 0, 1], C[..., 1, 1])
    )
    return np.stack([pitch, _wrap_pi(roll), _wrap_pi(yaw)], axis=-1)


def euler_from_dcm(C_bn) -> np.ndarray:
    """Euler angles ``[pitch, roll, yaw]`` (rad) of ``C_bn``.

    ``pitch = atan2(C[2,1], hypot(C[2,0], C[2,2]))`` in [-pi/2, pi/2] (same as
    ``asin(C[2,1])`` but accurate near ±90°), ``roll = atan2(-C[2,0], C[2,2])`` and
    ``yaw = atan2(-C[0,1], C[1,1])`` in (-pi, pi]. At gimbal lock (``cos(pitch) <
    GIMBAL_LOCK_TOL``) roll is set to 0 and ``yaw = atan2(C[1,0], C[0,0])``.
    ``C_bn`` must be a rotation matrix within ``DCM_ORTHO_TOL``.

    Parameters
    ----------
    C_bn : array_like
        Rotation matrices body -> navigation, shape (..., 3, 3).

    Returns
    -------
    numpy.ndarray
        [pitch, roll, yaw] (rad), pitch in [-pi/2, pi/2], roll and yaw in (-pi, pi], shape (..., 3).

    Raises
    ------
    ValueError
        If ``C_bn`` does not have shape (..., 3, 3), holds NaN/inf, is not orthonormal within ``DCM_ORTHO_TOL``
        or has det <= 0.
    TypeError
        If ``C_bn`` is not real numeric array-like.
    """
    return _euler_from_rotation(check_rotation_matrix(C_bn, "C_bn"))


def quat_from_euler(euler) -> np.ndarray:
    """``q_bn = q_z(psi) ⊗ q_x(theta) ⊗ q_y(gamma)`` (``q0 >= 0``) from ``[pitch, roll, yaw]`` (rad).

    ``q_x(a) = [cos(a/2), sin(a/2), 0, 0]`` etc., matching :func:`dcm_from_euler`.

    Parameters
    ----------
    euler : array_like
        Euler angles [pitch, roll, yaw] (rad), shape (..., 3).

    Returns
    -------
    numpy.ndarray
        ``q_bn`` with q0 >= 0, shape (..., 4).

    Raises
    ------
    ValueError
        If ``euler`` does not have a last axis of length 3 or holds NaN/inf.
    TypeError
        If ``euler`` is not real numeric array-like.
    """
    euler = _vectors(euler, "euler")
    half = 0.5 * euler
    c, s = np.cos(half), np.sin(half)
    zeros = np.zeros(euler.shape[:-1])
    q_pitch = np.stack([c[..., 0], s[..., 0], zeros, zeros], axis=-1)
    q_roll = np.stack([c[..., 1], zeros, s[..., 1], zeros], axis=-1)
    q_yaw = np.stack([c[..., 2], zeros, zeros, s[..., 2]], axis=-1)
    q = quat_multiply(quat_multiply(q_yaw, q_pitch), q_roll)
    return np.where(q[..., :1] < 0, -q, q)


def euler_from_quat(q_bn) -> np.ndarray:
    """Euler angles ``[pitch, roll, yaw]`` (rad) of a unit quaternion ``q_bn`` (via its DCM).

    Parameters
    ----------
    q_bn : array_like
        Unit quaternions body -> navigation, shape (..., 4).

    Returns
    -------
    numpy.ndarray
        [pitch, roll, yaw] (rad), as :func:`euler_from_dcm`, shape (..., 3).

    Raises
    ------
    ValueError
        If ``q_bn`` does not have shape (..., 4), holds NaN/inf, or has ``| |q_bn| - 1 |`` > ``QUAT_UNIT_TOL``.
    TypeError
        If ``q_bn`` is not real numeric array-like.
    """
    return _euler_from_rotation(_dcm_from_unit_quat(check_unit_quaternion(q_bn, "q_bn")))


# ----------------------------------------------------------------------------- utilities
def dcm_orthonormalize(C) -> np.ndarray:
    """Nearest rotation matrix in the Frobenius norm: ``U V^T`` from the SVD ``C = U S V^T``.

    Used to remove the slow loss of orthogonality of an integrated DCM (Book §4.2).
    Raises ``ValueError`` if ``det(C) <= 0`` (no nearby proper rotation).

    Parameters
    ----------
    C : array_like
        Nearly orthonormal matrices, shape (..., 3, 3), det > 0.

    Returns
    -------
    numpy.ndarray
        The nearest rotation matrices, shape (..., 3, 3).

    Raises
    ------
    ValueError
        If a determinant is <= 0, or ``C`` does not have shape (..., 3, 3) or holds NaN/inf.
    TypeError
        If ``C`` is not real numeric array-like.
    """
    C = _matrices(C, "C")
    if C.size and np.any(np.linalg.det(C) <= 0):
        raise ValueError("C must have a positive determinant to be orthonormalised into a rotation")
    U, _, Vt = np.linalg.svd(C)
    return U @ Vt


def compose_rotvec(phi_a, phi_b) -> np.ndarray:
    """Rotation vector of ``q(phi_a) ⊗ q(phi_b)`` (rotate by ``phi_b`` first, then ``phi_a``).

    Finite rotations do not commute, so this is not ``phi_a + phi_b``; to second order
    it is ``phi_a + phi_b + (phi_a x phi_b)/2`` (the non-commutativity term behind
    coning, Book §4.3).

    Parameters
    ----------
    phi_a : array_like
        Second rotation (rad), shape (..., 3).
    phi_b : array_like
        First rotation (rad), shape (..., 3), broadcast against ``phi_a``.

    Returns
    -------
    numpy.ndarray
        The composed rotation vector (rad), |phi| <= pi, shape (broadcast) + (3,).

    Raises
    ------
    ValueError
        If an input does not have a last axis of 3, holds NaN/inf, or the two do not broadcast.
    TypeError
        If an input is not real numeric array-like.
    """
    qa = quat_from_rotvec(as_array(phi_a, "phi_a", shape=(3,)))
    qb = quat_from_rotvec(as_array(phi_b, "phi_b", shape=(3,)))
    return rotvec_from_quat(quat_multiply(qa, qb))
