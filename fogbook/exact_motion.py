"""Exact classic coning motion: the test motion of the rotation-vector algorithms.

Book §4.4.4, §4.6, §4.9 judge attitude algorithms under *coning*: the body's
z axis sweeps a cone of half-angle ``alpha`` about the inertial z axis at the
cone rate ``Omega`` (rad/s) while the body does not spin about the cone axis on
average. Every quantity of the motion has a closed form, so it is the reference
against which an algorithm's attitude error and drift are measured. Frames: body
b and inertial i (no Earth rate); quaternions scalar-first, Hamilton product,
``v_i = q_ib ⊗ v_b ⊗ q_ib*``.

Formulas (``c = cos(alpha/2)``, ``s = sin(alpha/2)``)
-----------------------------------------------------
Attitude (a rotation by ``alpha`` about the horizontal axis
``[cos(Omega t), sin(Omega t), 0]``, which itself turns at ``Omega``)::

    q_ib(t) = [c, s cos(Omega t), s sin(Omega t), 0]

Body angular rate, from ``omega_b = 2 q_ib* ⊗ dq_ib/dt``::

    omega_b(t) = [-Omega sin(alpha) sin(Omega t),
                   Omega sin(alpha) cos(Omega t),
                  -Omega (1 - cos(alpha))]

Exact angular increment ``dtheta(t0, t1) = ∫_{t0}^{t1} omega_b dt`` (closed-form
integral, no quadrature)::

    dtheta = [sin(alpha) (cos(Omega t1) - cos(Omega t0)),
              sin(alpha) (sin(Omega t1) - sin(Omega t0)),
              -Omega (1 - cos(alpha)) (t1 - t0)]

Exact body rotation over ``[t0, t1]``, ``dq = q_ib(t0)* ⊗ q_ib(t1)``, with
``u = Omega (t1 - t0)``::

    dq = [c^2 + s^2 cos(u),
          c s (cos(Omega t1) - cos(Omega t0)),
          c s (sin(Omega t1) - sin(Omega t0)),
          -s^2 sin(u)]

and the rotation vector is ``phi = 2 atan2(|dq_v|, dq_0) dq_v / |dq_v|``
(principal value, angle <= pi). The z component of ``phi - dtheta`` is the
non-commutativity (coning) term an attitude algorithm must supply; for small
``alpha`` it is ``alpha^2/2 (u - sin u)`` per interval, i.e. the classic mean
coning rate ``alpha^2 Omega / 2 (1 - sin(u)/u)``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .validate import as_array, check_int, check_in_range, check_positive

__all__ = ["ConingMotion", "ConingTruth", "coning_dtheta", "coning_rate", "coning_rotvec"]


def _times(t, name: str) -> np.ndarray:
    return as_array(t, name)


def coning_dtheta(half_angle, cone_rate, t0, t1) -> np.ndarray:
    """Exact increment ``∫_{t0}^{t1} omega_b dt`` of classic coning; all arguments broadcast.

    ``[sin a (cos W t1 - cos W t0), sin a (sin W t1 - sin W t0), -W (1 - cos a)(t1 - t0)]``,
    evaluated with product formulas so that short intervals keep full precision.
    Returns shape ``broadcast(...) + (3,)``.

    Parameters
    ----------
    half_angle : array_like
        Half-cone angle alpha (rad).
    cone_rate : array_like
        Cone angular frequency Omega (rad/s).
    t0, t1 : array_like
        Interval start and end times (s).

    Returns
    -------
    numpy.ndarray
        The angular increment (rad), shape ``broadcast(half_angle, cone_rate, t0, t1) + (3,)``.
    """
    a, w, t0, t1 = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (half_angle, cone_rate, t0, t1)))
    sa = np.sin(a)
    two_sin_half = 2.0 * np.sin(0.5 * w * (t1 - t0))
    mid = 0.5 * w * (t1 + t0)
    return np.stack([-sa * two_sin_half * np.sin(mid), sa * two_sin_half * np.cos(mid),
                     -w * (1.0 - np.cos(a)) * (t1 - t0)], axis=-1)


def coning_rate(half_angle, cone_rate, t) -> np.ndarray:
    """Exact body rate of classic coning at ``t``; arguments broadcast; shape ``(..., 3)``.

    Parameters
    ----------
    half_angle : array_like
        Half-cone angle alpha (rad).
    cone_rate : array_like
        Cone angular frequency Omega (rad/s).
    t : array_like
        Times (s).

    Returns
    -------
    numpy.ndarray
        omega_b (rad/s), shape ``broadcast(half_angle, cone_rate, t) + (3,)``.
    """
    a, w, t = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (half_angle, cone_rate, t)))
    wt = w * t
    return np.stack([-w * np.sin(a) * np.sin(wt), w * np.sin(a) * np.cos(wt), -w * (1.0 - np.cos(a))], axis=-1)


def coning_rotvec(half_angle, cone_rate, t0, t1) -> np.ndarray:
    """Exact rotation vector of the body over ``[t0, t1]`` (principal value); arguments broadcast.

    From ``dq = q_ib(t0)* ⊗ q_ib(t1) = [c^2 + s^2 cos u, c s (cos W t1 - cos W t0),
    c s (sin W t1 - sin W t0), -s^2 sin u]`` with ``u = W (t1 - t0)``.

    Parameters
    ----------
    half_angle : array_like
        Half-cone angle alpha (rad).
    cone_rate : array_like
        Cone angular frequency Omega (rad/s).
    t0, t1 : array_like
        Interval start and end times (s).

    Returns
    -------
    numpy.ndarray
        The rotation vector phi (rad, angle |phi| <= pi), shape ``broadcast(half_angle, cone_rate, t0, t1) + (3,)``.
    """
    a, w, t0, t1 = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (half_angle, cone_rate, t0, t1)))
    c, s = np.cos(a / 2), np.sin(a / 2)
    u = w * (t1 - t0)
    two_sin_half = 2.0 * np.sin(0.5 * u)
    mid = 0.5 * w * (t1 + t0)
    scalar = c * c + s * s * np.cos(u)
    vec = np.stack([-c * s * two_sin_half * np.sin(mid), c * s * two_sin_half * np.cos(mid),
                    -s * s * np.sin(u)], axis=-1)
    flip = np.where(scalar < 0, -1.0, 1.0)
    scalar = scalar * flip
    vec = vec * flip[..., None]
    norm = np.linalg.norm(vec, axis=-1)
    angle = 2.0 * np.arctan2(norm, scalar)
    safe = np.where(norm > 0, norm, 1.0)
    factor = np.where(norm > 0, angle / safe, 2.0 / scalar)  # angle/norm -> 2/scalar as norm -> 0
    return vec * factor[..., None]


@dataclass(frozen=True)
class ConingTruth:
    """Sampled exact coning truth on a uniform grid (see :meth:`ConingMotion.to_truth`).

    Attributes
    ----------
    t : (n+1,) node times, s.
    dt : sample interval, s.
    q_ib : (n+1, 4) exact attitude quaternions (body -> inertial) at the nodes.
    omega_b : (n+1, 3) exact body rates at the nodes, rad/s.
    dtheta : (n, 3) exact angular increments over [t_k, t_k+1], rad.
    """

    t: np.ndarray
    dt: float
    q_ib: np.ndarray
    omega_b: np.ndarray
    dtheta: np.ndarray

    @property
    def rates(self) -> np.ndarray:
        """Mean body rate over each interval, ``dtheta / dt`` (n, 3)."""
        return self.dtheta / self.dt


@dataclass(frozen=True)
class ConingMotion:
    """Classic coning motion with closed-form attitude, rate, increments and rotation vectors.

    Parameters
    ----------
    half_angle : float
        Half-cone angle ``alpha`` in rad, 0 <= alpha <= pi/2.
    cone_rate : float
        Cone (coning) angular frequency ``Omega`` in rad/s (sign gives the sense);
        ``Omega = 2 pi f_cone`` for a coning frequency ``f_cone`` in Hz.

    Raises
    ------
    ValueError
        If ``half_angle`` is outside [0, pi/2] or either value is not finite.
    TypeError
        If ``cone_rate`` is not a scalar, or a value is not real numeric.
    """

    half_angle: float
    cone_rate: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "half_angle", check_in_range(self.half_angle, "half_angle", 0.0, np.pi / 2))
        rate = as_array(self.cone_rate, "cone_rate")
        if rate.ndim != 0:
            raise TypeError(f"cone_rate must be a scalar, got shape {rate.shape}")
        object.__setattr__(self, "cone_rate", float(rate))

    # -- closed forms -----------------------------------------------------------------
    def q_ib(self, t) -> np.ndarray:
        """Exact attitude quaternion body -> inertial at times ``t`` (..., 4).

        Parameters
        ----------
        t : array_like
            Times (s), any shape.

        Returns
        -------
        numpy.ndarray
            q_ib (scalar first, unit norm), shape ``t.shape + (4,)``.
        """
        t = _times(t, "t")
        a, w = self.half_angle, self.cone_rate
        wt = w * t
        c, s = np.cos(a / 2), np.sin(a / 2)
        return np.stack([np.full_like(wt, c), s * np.cos(wt), s * np.sin(wt), np.zeros_like(wt)], axis=-1)

    def omega_b(self, t) -> np.ndarray:
        """Exact body angular rate (rad/s) at times ``t`` (..., 3).

        Parameters
        ----------
        t : array_like
            Times (s), any shape.

        Returns
        -------
        numpy.ndarray
            omega_b (rad/s), shape ``t.shape + (3,)``.
        """
        return coning_rate(self.half_angle, self.cone_rate, _times(t, "t"))

    def dtheta(self, t0, t1) -> np.ndarray:
        """Exact angular increment ``∫_{t0}^{t1} omega_b dt`` (closed form), shape (..., 3).

        Parameters
        ----------
        t0, t1 : array_like
            Interval start and end times (s), broadcast together.

        Returns
        -------
        numpy.ndarray
            The increment (rad), shape ``broadcast(t0, t1) + (3,)``.
        """
        return coning_dtheta(self.half_angle, self.cone_rate, _times(t0, "t0"), _times(t1, "t1"))

    def rotvec_over(self, t0, t1) -> np.ndarray:
        """Exact rotation vector of the body from ``t0`` to ``t1`` (body frame at ``t0``), (..., 3).

        ``q_ib(t1) = q_ib(t0) ⊗ q(phi)``; principal value (rotation angle <= pi).

        Parameters
        ----------
        t0, t1 : array_like
            Interval start and end times (s), broadcast together.

        Returns
        -------
        numpy.ndarray
            The rotation vector phi (rad), shape ``broadcast(t0, t1) + (3,)``.
        """
        return coning_rotvec(self.half_angle, self.cone_rate, _times(t0, "t0"), _times(t1, "t1"))

    def coning_term_over(self, t0, t1) -> np.ndarray:
        """Exact non-commutativity term ``rotvec_over(t0, t1) - dtheta(t0, t1)`` (..., 3).

        Parameters
        ----------
        t0, t1 : array_like
            Interval start and end times (s), broadcast together.

        Returns
        -------
        numpy.ndarray
            The coning term (rad), shape ``broadcast(t0, t1) + (3,)``.
        """
        return self.rotvec_over(t0, t1) - self.dtheta(t0, t1)

    def mean_coning_rate(self, h: float) -> float:
        """Exact mean rate (rad/s) of the coning term's z component for update interval ``h``.

        ``coning_term_over(0, h)[2] / h`` — identical for every interval of length ``h``
        because the motion is invariant under a time shift combined with a rotation
        about z. This is the drift an algorithm that ignores coning (``phi = dtheta``)
        makes along the body z axis; for small alpha it is
        ``alpha^2 Omega / 2 (1 - sin(Omega h) / (Omega h))``.

        Parameters
        ----------
        h : float
            Attitude update interval (s), > 0.

        Returns
        -------
        float
            The mean coning rate about body z (rad/s).

        Raises
        ------
        ValueError
            If ``h`` is not > 0 or not finite.
        TypeError
            If ``h`` is not a real number.
        """
        h = check_positive(h, "h")
        return float(self.coning_term_over(0.0, h)[2] / h)

    # -- samplers -----------------------------------------------------------------------
    def increments(self, dt: float, n: int, t0: float = 0.0) -> np.ndarray:
        """Exact increments over ``[t0 + k dt, t0 + (k+1) dt]``, k = 0..n-1, shape (n, 3).

        Parameters
        ----------
        dt : float
            Sample interval (s), > 0.
        n : int
            Number of samples, >= 1.
        t0 : float, optional
            Start time (s); default 0.

        Returns
        -------
        numpy.ndarray
            Angular increments (rad), shape (n, 3).

        Raises
        ------
        ValueError
            If ``dt`` is not > 0, ``n`` < 1, or ``t0`` is not a finite scalar.
        TypeError
            If ``n`` is not an integer, or ``dt``/``t0`` is not a real number.
        """
        dt = check_positive(dt, "dt")
        n = check_int(n, "n", minimum=1)
        t0 = float(as_array(t0, "t0", ndim=0))
        k = np.arange(n, dtype=float)
        return self.dtheta(t0 + k * dt, t0 + (k + 1.0) * dt)

    def rates(self, dt: float, n: int, t0: float = 0.0) -> np.ndarray:
        """Exact body rates sampled at ``t0 + k dt``, k = 0..n-1, shape (n, 3).

        Parameters
        ----------
        dt : float
            Sample interval (s), > 0.
        n : int
            Number of samples, >= 1.
        t0 : float, optional
            Start time (s); default 0.

        Returns
        -------
        numpy.ndarray
            Body rates omega_b (rad/s) at the sample times, shape (n, 3).

        Raises
        ------
        ValueError
            If ``dt`` is not > 0, ``n`` < 1, or ``t0`` is not a finite scalar.
        TypeError
            If ``n`` is not an integer, or ``dt``/``t0`` is not a real number.
        """
        dt = check_positive(dt, "dt")
        n = check_int(n, "n", minimum=1)
        t0 = float(as_array(t0, "t0", ndim=0))
        return self.omega_b(t0 + np.arange(n, dtype=float) * dt)

    def to_truth(self, dt: float, n: int, t0: float = 0.0) -> ConingTruth:
        """Sample the motion on ``n`` intervals of ``dt`` starting at ``t0``.

        Parameters
        ----------
        dt : float
            Sample interval (s), > 0.
        n : int
            Number of intervals, >= 1.
        t0 : float, optional
            Start time (s); default 0.

        Returns
        -------
        ConingTruth
            Node times, attitudes and rates at the n + 1 nodes and the n exact increments.

        Raises
        ------
        ValueError
            If ``dt`` is not > 0, ``n`` < 1, or ``t0`` is not a finite scalar.
        TypeError
            If ``n`` is not an integer, or ``dt``/``t0`` is not a real number.
        """
        dt = check_positive(dt, "dt")
        n = check_int(n, "n", minimum=1)
        t0 = float(as_array(t0, "t0", ndim=0))
        t = t0 + np.arange(n + 1, dtype=float) * dt
        return ConingTruth(t=t, dt=dt, q_ib=self.q_ib(t), omega_b=self.omega_b(t),
                           dtheta=self.dtheta(t[:-1], t[1:]))
