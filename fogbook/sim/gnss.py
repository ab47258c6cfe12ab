"""GNSS receiver: position and velocity fixes with noise, latency, outages and faults (Book §6.3, §6.4).

A :class:`GnssReceiver` samples a :class:`~fogbook.sim.motion.MotionTruth` at its fix rate.
Each fix reported at time t_j describes the truth at t_j - latency (the receiver's
processing delay), plus white Gaussian errors (ENU, metres and m/s), plus any faults
active at t_j:

* ``"step"``: a constant offset from ``start`` (a multipath jump, a wrong ambiguity);
* ``"ramp"``: an offset growing at ``magnitude`` per second from ``start`` (a slowly
  drifting satellite clock: the hard-to-detect fault of Book §6.3.1);
* ``"noise"``: the noise standard deviation multiplied by ``magnitude`` (loss of satellites,
  jamming).

Outage intervals give invalid fixes (``valid`` False, values NaN).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._random import rng as as_rng
from ..earth import radii
from ..validate import as_array, check_choice, check_nonnegative, check_positive
from .motion import MotionTruth

__all__ = ["GnssFault", "GnssReceiver", "GnssData"]


@dataclass(frozen=True)
class GnssFault:
    """A fault injected from ``start`` to ``end`` (s) (Book §6.3).

    Attributes
    ----------
    kind : {"step", "ramp", "noise"}
        A constant offset, an offset growing in time, or a raised noise level.
    start : float
        Time the fault begins (s, >= 0).
    magnitude : array_like or float
        (3,) ENU offset (m or m/s) for "step", its rate (per s) for "ramp"; a scalar factor >= 0 on the noise
        standard deviation for "noise".
    end : float
        Time the fault ends (s, > ``start``; default never).
    target : {"pos", "vel"}
        Which fixes the fault corrupts.

    Raises
    ------
    ValueError
        If ``kind`` or ``target`` is not one of the choices, ``start`` is negative, ``end`` is not after
        ``start``, or ``magnitude`` has the wrong shape or sign.
    """

    kind: str
    start: float
    magnitude: object
    end: float = math.inf
    target: str = "pos"

    def __post_init__(self):
        check_choice(self.kind, "kind", ("step", "ramp", "noise"))
        check_choice(self.target, "target", ("pos", "vel"))
        start = check_nonnegative(self.start, "start")
        if not (isinstance(self.end, (int, float)) and self.end > start):
            raise ValueError(f"end must be > start, got {self.end}")
        if self.kind == "noise":
            check_nonnegative(self.magnitude, "magnitude")
        else:
            object.__setattr__(self, "magnitude", as_array(self.magnitude, "magnitude", ndim=1, shape=(3,)))

    def offset(self, t: np.ndarray) -> np.ndarray:
        """The additive error of the fault at times ``t``.

        Parameters
        ----------
        t : numpy.ndarray
            (n,) times (s).

        Returns
        -------
        numpy.ndarray
            (n, 3) ENU offset (m or m/s); zero outside the fault and for a "noise" fault.
        """
        active = (t >= self.start) & (t < self.end)
        if self.kind == "step":
            return active[:, None] * self.magnitude
        if self.kind == "ramp":
            return (active * (t - self.start))[:, None] * self.magnitude
        return np.zeros((t.size, 3))

    def noise_factor(self, t: np.ndarray) -> np.ndarray:
        """The factor on the noise standard deviation at times ``t``.

        Parameters
        ----------
        t : numpy.ndarray
            (n,) times (s).

        Returns
        -------
        numpy.ndarray
            (n,) factor: ``magnitude`` while a "noise" fault is active, 1 elsewhere (and for other kinds).
        """
        if self.kind != "noise":
            return np.ones(t.size)
        active = (t >= self.start) & (t < self.end)
        return np.where(active, float(self.magnitude), 1.0)


@dataclass(frozen=True)
class GnssData:
    """GNSS fixes (Book §6.3, §6.4).

    Attributes
    ----------
    t : numpy.ndarray
        (m,) report times (s).
    pos : numpy.ndarray
        (m, 3) [lat, lon, h] (rad, rad, m); NaN during an outage.
    vel : numpy.ndarray
        (m, 3) ENU velocity (m/s); NaN during an outage.
    valid : numpy.ndarray
        (m,) bool, False during an outage.
    pos_error : numpy.ndarray
        (m, 3) injected ENU position error (m).
    vel_error : numpy.ndarray
        (m, 3) injected ENU velocity error (m/s).
    fault : numpy.ndarray
        (m,) bool, True where any fault is active.
    """

    t: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    valid: np.ndarray
    pos_error: np.ndarray
    vel_error: np.ndarray
    fault: np.ndarray


@dataclass(frozen=True)
class GnssReceiver:
    """GNSS receiver model (Book §6.3, §6.4).

    Attributes
    ----------
    rate_hz : float
        Fix rate (Hz).
    pos_sigma_m : tuple of float
        (3,) ENU position noise standard deviation (m).
    vel_sigma_m_s : tuple of float
        (3,) ENU velocity noise standard deviation (m/s).
    latency_s : float
        Processing delay (s): a fix reported at t describes the truth at t - latency.
    outages : tuple
        (start, end) intervals (s) without valid fixes.
    faults : tuple of GnssFault
        Faults injected into the fixes.

    Raises
    ------
    ValueError
        If the rate is not positive, a noise level or the latency is negative, or an outage is not
        (start, end) with end > start.
    TypeError
        If ``faults`` holds anything but :class:`GnssFault`.
    """

    rate_hz: float = 1.0
    pos_sigma_m: tuple = (1.5, 1.5, 3.0)
    vel_sigma_m_s: tuple = (0.05, 0.05, 0.1)
    latency_s: float = 0.0
    outages: tuple = ()
    faults: tuple = field(default_factory=tuple)

    def __post_init__(self):
        check_positive(self.rate_hz, "rate_hz")
        for name in ("pos_sigma_m", "vel_sigma_m_s"):
            v = as_array(getattr(self, name), name, ndim=1, shape=(3,))
            if np.any(v < 0):
                raise ValueError(f"{name} must be >= 0, got {v}")
        check_nonnegative(self.latency_s, "latency_s")
        for o in self.outages:
            if len(o) != 2 or not o[1] > o[0]:
                raise ValueError(f"outages must be (start, end) pairs with end > start, got {o}")
        if not all(isinstance(f, GnssFault) for f in self.faults):
            raise TypeError("faults must be a sequence of GnssFault")

    def measure(self, truth: MotionTruth, rng=None) -> GnssData:
        """Sample ``truth`` at the fix rate (fixes from t = latency to the end of the record).

        Parameters
        ----------
        truth : MotionTruth
            The true motion the fixes describe.
        rng : seed or numpy.random.Generator, optional
            Source of the white fix errors.

        Returns
        -------
        GnssData
            The fixes with the errors and faults injected, and outages marked invalid.

        Raises
        ------
        TypeError
            If ``truth`` is not a :class:`~fogbook.sim.motion.MotionTruth`.
        """
        if not isinstance(truth, MotionTruth):
            raise TypeError(f"truth must be a MotionTruth, got {type(truth).__name__}")
        gen = as_rng(rng)
        step = 1.0 / self.rate_hz
        t_end = truth.t[-1]
        t = np.arange(math.ceil(self.latency_s / step - 1e-9), math.floor(t_end / step + 1e-9) + 1) * step
        t_true = t - self.latency_s
        pos = np.stack([np.interp(t_true, truth.t, truth.pos[:, i]) for i in range(3)], axis=1)
        vel = np.stack([np.interp(t_true, truth.t, truth.vel_n[:, i]) for i in range(3)], axis=1)
        perr = gen.standard_normal((t.size, 3)) * np.asarray(self.pos_sigma_m, float)
        verr = gen.standard_normal((t.size, 3)) * np.asarray(self.vel_sigma_m_s, float)
        fault = np.zeros(t.size, dtype=bool)
        for f in self.faults:  # noise-level faults scale the white noise only, whatever the order
            fault |= (t >= f.start) & (t < f.end)
            if f.kind == "noise":
                fac = f.noise_factor(t)[:, None]
                if f.target == "pos":
                    perr = perr * fac
                else:
                    verr = verr * fac
        for f in self.faults:
            if f.kind != "noise":
                if f.target == "pos":
                    perr = perr + f.offset(t)
                else:
                    verr = verr + f.offset(t)
        r_m, r_n = radii(pos[:, 0])
        out_pos = pos + np.stack([perr[:, 1] / (r_m + pos[:, 2]),
                                  perr[:, 0] / ((r_n + pos[:, 2]) * np.cos(pos[:, 0])), perr[:, 2]], axis=1)
        out_vel = vel + verr
        valid = np.ones(t.size, dtype=bool)
        for a, b in self.outages:
            valid &= ~((t >= a) & (t < b))
        out_pos[~valid] = np.nan
        out_vel[~valid] = np.nan
        return GnssData(t=t, pos=out_pos, vel=out_vel, valid=valid, pos_error=perr, vel_error=verr, fault=fault)
