"""Monte Carlo of the nonlinear strapdown mechanization with simulated sensor errors (Book §4.1, §3.2).

The study runs the simulator (:class:`fogbook.sim.Imu`, the one sensor-error model) through the
algorithm (:func:`fogbook.strapdown.navigate`) so that the 15-state error model of
:mod:`fogbook.ins_errors` can be checked against it: the sample spread of the runs against the
model covariance of :func:`fogbook.ins_errors.static_covariance` with
``ImuErrorSpec.from_specs(gyro, accel, ...)`` built from the same specs.
"""
from __future__ import annotations

import numpy as np

from .._random import check_seeds
from .._random import rng as as_rng
from ..rotation import quat_from_rotvec, quat_multiply
from ..sim import AccelSpec, FogSpec, Imu, MotionTruth
from ..strapdown import NavErrors, nav_errors, navigate
from ..validate import as_array, check_choice, check_int, check_nonnegative

__all__ = ["monte_carlo"]


def monte_carlo(truth: MotionTruth, gyro: FogSpec, accel: AccelSpec, n_runs: int | None = None, rng=None, *,
                att0=0.0, vel0: float = 0.0, n_samples: int = 1, vertical: str = "fixed", seeds=None) -> NavErrors:
    """Navigate ``n_runs`` IMUs with random turn-on biases and white noise over ``truth``; return the errors.

    Each run and axis draws a random-constant bias with standard deviation ``gyro.bias_deg_h``
    (``accel.bias_ug``) — the spec's bias read as a turn-on repeatability, as
    :meth:`fogbook.ins_errors.ImuErrorSpec.from_specs` models it — and the simulator adds every
    other term of the specs (ARW, VRW, ...) while measuring ``truth``. The initial attitude error
    phi0 enters as C_bn' = (I - [phi0 x]) C_bn. All runs are navigated at once.

    Parameters
    ----------
    truth : fogbook.sim.MotionTruth
        The exact motion (``sim.static``, ``sim.driven``, ...).
    gyro : fogbook.sim.FogSpec
        Gyro datasheet; its bias is drawn per run as a turn-on bias.
    accel : fogbook.sim.AccelSpec
        Accelerometer datasheet; its bias is drawn per run likewise.
    n_runs : int, optional
        Number of runs; may be omitted when ``seeds`` is given (when given it must equal ``len(seeds)``).
    rng : numpy.random.Generator or int, optional
        Source of every random draw when ``seeds`` is not given.
    att0 : float or (3,) array_like
        Initial attitude-error sigmas [E, N, U] (rad; a scalar for all three), >= 0.
    vel0 : float
        Initial velocity-error sigma (m/s).
    n_samples : int
        Sub-samples per navigation update (:func:`fogbook.strapdown.navigate`).
    vertical : str
        Vertical channel of the navigation (``"fixed"`` holds the height, as :func:`fogbook.strapdown.navigate`).
    seeds : sequence of int, optional
        One seed per run (e.g. :func:`fogbook.book.claims.seed_set`); run k then draws its biases, noise and
        initial errors from ``seeds[k]`` alone, so each run can enter an ensemble under its own seed, and
        ``rng`` is not used.

    Returns
    -------
    fogbook.strapdown.NavErrors
        Errors with a leading run axis (n_runs, m+1, 3).

    Raises
    ------
    TypeError
        If ``truth`` is not a ``MotionTruth`` or the specs are not a ``FogSpec`` and an ``AccelSpec``.
    ValueError
        If neither ``n_runs`` nor ``seeds`` is given, or ``att0`` is negative.
    """
    if not isinstance(truth, MotionTruth):
        raise TypeError(f"truth must be a MotionTruth, got {type(truth).__name__}")
    if not isinstance(gyro, FogSpec) or not isinstance(accel, AccelSpec):
        raise TypeError("gyro must be a FogSpec and accel an AccelSpec (fogbook.sim)")
    if seeds is not None:
        seeds = check_seeds(seeds, "seeds", None if n_runs is None else check_int(n_runs, "n_runs", minimum=1))
        n_runs = len(seeds)
    elif n_runs is None:
        raise ValueError("monte_carlo needs n_runs or seeds")
    n_runs = check_int(n_runs, "n_runs", minimum=1)
    check_choice(vertical, "vertical", ("free", "fixed"))
    vel0 = check_nonnegative(vel0, "vel0")
    att_sigma = np.broadcast_to(as_array(att0, "att0"), (3,))
    if np.any(att_sigma < 0):
        raise ValueError("att0 must be >= 0 (initial attitude-error sigmas)")
    gens = [as_rng(s) for s in seeds] if seeds is not None else [as_rng(rng)] * n_runs
    dtheta = np.empty((n_runs,) + truth.dtheta.shape)
    dv = np.empty_like(dtheta)
    for r, gen in enumerate(gens):
        g_bias = gen.normal(0.0, 1.0, 3) * gyro.bias_deg_h
        a_bias = gen.normal(0.0, 1.0, 3) * accel.bias_ug
        imu = Imu(gyro=[gyro.replace(bias_deg_h=float(b)) for b in g_bias],
                  accel=[accel.replace(bias_ug=float(b)) for b in a_bias])
        data = imu.measure(truth, rng=gen)
        dtheta[r], dv[r] = data.dtheta, data.dv
    if seeds is None:   # the shared generator's order, as before seeds= existed
        phi0 = gens[0].normal(0.0, 1.0, (n_runs, 3)) * att_sigma
        dv0 = gens[0].normal(0.0, 1.0, (n_runs, 3))
    else:               # each run's initial errors from its own seed
        phi0 = np.array([g.normal(0.0, 1.0, 3) for g in gens]) * att_sigma
        dv0 = np.array([g.normal(0.0, 1.0, 3) for g in gens])
    q0 = quat_multiply(quat_from_rotvec(-phi0), truth.q_bn[0])
    v0 = truth.vel_n[0] + dv0 * vel0
    if vertical == "fixed":
        v0[:, 2] = truth.vel_n[0, 2]
    res = navigate(dtheta, dv, truth.dt, att0=q0, vel0=v0, pos0=truth.pos[0], n_samples=n_samples,
                   vertical=vertical, t0=float(truth.t[0]))
    return nav_errors(res, truth)
