"""Angle random walk through the simulator (Book chapter 2, §2.3-§2.5).

* :func:`monte_carlo_static` — many static runs of the full nonlinear strapdown
  (:func:`fogbook.strapdown.navigate`) on IMU data from :class:`fogbook.sim.Imu` whose gyros have
  ARW only (perfect accelerometers), all runs navigated at once; the sample sigmas are the check
  on :func:`fogbook.arw.static_error_sigma`.
* :func:`angle_walks` — many integrated angles of ARW-only gyro output (Book §2.3.2 figure).
* The FOG-design chain (Book §2.3.1 causes -> §2.5 consequences): :func:`fog_to_navigation`
  takes a :class:`fogbook.sim.FogDesign` (source power, fibre length, coil diameter, detector)
  to its ARW N and on to the 1 sigma heading and position errors of a static INS after ``t``;
  :func:`design_for_target` answers the inverse question: which N, and which fibre length at
  the same coil and optics, a target error needs. :func:`with_fiber_length` changes the coil
  length with the fibre's attenuation added to the loss budget.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .._random import run_generators
from .._random import rng as as_rng
from ..arw import QUANTITIES, StaticErrorSigma, required_arw, static_error_sigma
from ..sim import AccelSpec, FogDesign, FogSpec, Imu, static
from ..strapdown import NavErrors, nav_errors, navigate
from ..units import DEG_PER_SQRT_H, from_si
from ..validate import check_choice, check_int, check_nonnegative, check_positive

__all__ = [
    "StaticMonteCarlo",
    "monte_carlo_static",
    "angle_walks",
    "with_fiber_length",
    "FogChain",
    "fog_to_navigation",
    "FogRequirement",
    "design_for_target",
]


# ----------------------------------------------------------------------------- Monte Carlo
@dataclass(frozen=True)
class StaticMonteCarlo:
    """Sample 1 sigma errors of ``n_runs`` static nonlinear strapdown runs (RMS about zero, n_runs dof).

    Attributes
    ----------
    t : numpy.ndarray
        Nav node times (s).
    errors : fogbook.arw.StaticErrorSigma
        Sample sigmas, shaped as the closed form's (model="monte-carlo").
    n_runs : int
        Number of runs.
    arw : float
        N (rad/sqrt(s)).
    latitude : float
        Latitude (rad).
    fs : float
        IMU rate (Hz).
    runs : fogbook.strapdown.NavErrors or None
        The per-run errors (leading run axis).
    seeds : tuple of int or None
        The seed of each run when they were given (``seeds=``), else None.

    Raises
    ------
    ValueError
        From :meth:`normalised_squared_errors` when no per-run errors were kept or the closed form is at other
        times.
    """

    t: np.ndarray
    errors: StaticErrorSigma
    n_runs: int
    arw: float
    latitude: float
    fs: float
    runs: NavErrors | None = None
    seeds: tuple | None = None

    def normalised_squared_errors(self, closed_form: StaticErrorSigma, quantity: str) -> np.ndarray:
        """Per-run squared error over the closed-form variance, (n_runs, m+1), at the nav nodes (NaN at t = 0).

        ``tilt``, ``velocity`` and ``position`` pool the two level axes (east^2 + north^2 over
        sigma_E^2 + sigma_N^2), ``heading`` is the up axis; the mean over runs estimates the variance
        ratio (sigma_MC / sigma)^2, and n_runs times it is chi2 with 2 n_runs (heading: n_runs) dof.

        Parameters
        ----------
        closed_form : fogbook.arw.StaticErrorSigma
            Evaluated at :attr:`t` (e.g. ``static_error_sigma(mc.arw, mc.t, lat)``).
        quantity : {"tilt", "heading", "velocity", "position"}
            The error.

        Returns
        -------
        numpy.ndarray
            (n_runs, m+1) normalised squared errors.

        Raises
        ------
        ValueError
            If no per-run errors were kept, or ``closed_form`` is not at the Monte Carlo times.
        """
        check_choice(quantity, "quantity", QUANTITIES)
        if self.runs is None:
            raise ValueError("this Monte Carlo kept no per-run errors")
        if not isinstance(closed_form, StaticErrorSigma) or closed_form.t.shape != self.t.shape:
            raise ValueError(f"closed_form must be a StaticErrorSigma at the Monte Carlo times ({self.t.size} nodes)")
        e, c = self.runs, closed_form
        sq, var = {
            "tilt": (e.att[..., 0] ** 2 + e.att[..., 1] ** 2, c.tilt_east**2 + c.tilt_north**2),
            "heading": (e.att[..., 2] ** 2, c.heading**2),
            "velocity": (e.vel[..., 0] ** 2 + e.vel[..., 1] ** 2, c.velocity_east**2 + c.velocity_north**2),
            "position": (e.pos_m[..., 0] ** 2 + e.pos_m[..., 1] ** 2, c.position_east**2 + c.position_north**2),
        }[quantity]
        var = np.asarray(var, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            out = sq / var
        out[:, var == 0] = np.nan
        return out

    def summary(self) -> str:
        """The sample sigmas at the last node and the run count.

        Returns
        -------
        str
            The text.
        """
        return f"{self.n_runs} runs at {self.fs:g} Hz; " + self.errors.summary()


def monte_carlo_static(arw_deg_sqrt_h: float, duration: float, latitude: float, n_runs: int | None = None, rng=None,
                       *, fs: float = 10.0, n_samples: int = 2, euler=(0.0, 0.0, 0.0), seeds=None) -> StaticMonteCarlo:
    """Monte Carlo of a static INS whose gyros have ARW only (Book §2.5.1 "simulation method").

    The truth is :func:`fogbook.sim.static`; every run draws its own gyro noise through
    :meth:`fogbook.sim.Imu.measure` (accelerometers perfect); all start from the true state and
    are navigated with the vertical channel held (``vertical="fixed"``), as the closed form assumes.
    The returned sigmas are sqrt(mean(e^2)) over runs: the errors have zero mean, so
    n_runs sigma_hat^2 / sigma^2 ~ chi2(n_runs).

    Parameters
    ----------
    arw_deg_sqrt_h : float
        N of each gyro (deg/sqrt(h)), > 0.
    duration : float
        Navigation time (s).
    latitude : float
        Latitude (rad).
    n_runs : int, optional
        Number of runs (all navigated in one batch call).
    rng : numpy.random.Generator or int, optional
        Source of the noise without ``seeds``.
    fs : float
        IMU rate (Hz).
    n_samples : int
        IMU samples per navigation cycle.
    euler : (3,) array_like
        Body attitude [pitch, roll, yaw] (rad) of the static IMU.
    seeds : sequence of int, optional
        One seed per run (e.g. :func:`fogbook.book.claims.seed_set`): run k draws its gyro noise from
        ``seeds[k]`` alone, so its errors can enter an ensemble; ``rng`` is then not used and ``n_runs`` may be
        omitted (when given it must equal ``len(seeds)``).

    Returns
    -------
    StaticMonteCarlo
        The sample sigmas and the per-run errors.
    """
    check_positive(arw_deg_sqrt_h, "arw_deg_sqrt_h")
    n_runs, gens, seeds = run_generators(rng, n_runs, seeds, what="monte_carlo_static")
    truth = static(duration, fs, latitude, euler=euler)
    imu = Imu(gyro=FogSpec(arw_deg_sqrt_h=arw_deg_sqrt_h), accel=AccelSpec())
    data = [imu.measure(truth, rng=g) for g in gens]
    n_keep = (truth.n // n_samples) * n_samples
    dth = np.stack([d.dtheta[:n_keep] for d in data])
    dv = np.stack([d.dv[:n_keep] for d in data])
    res = navigate(dth, dv, truth.dt, att0=truth.q_bn[0], vel0=truth.vel_n[0], pos0=truth.pos[0],
                   n_samples=n_samples, vertical="fixed")
    err = nav_errors(res, truth)

    def rms(x):
        return np.sqrt(np.mean(x**2, axis=0))

    lat = float(truth.pos[0, 0])
    arw = arw_deg_sqrt_h * DEG_PER_SQRT_H
    errors = StaticErrorSigma(
        t=err.t, tilt_east=rms(err.att[..., 0]), tilt_north=rms(err.att[..., 1]), heading=rms(err.att[..., 2]),
        velocity_east=rms(err.vel[..., 0]), velocity_north=rms(err.vel[..., 1]),
        position_east=rms(err.pos_m[..., 0]), position_north=rms(err.pos_m[..., 1]),
        arw=arw, latitude=lat, model="monte-carlo")
    return StaticMonteCarlo(t=err.t, errors=errors, n_runs=n_runs, arw=arw, latitude=lat, fs=float(fs), runs=err,
                            seeds=seeds)


def angle_walks(arw_deg_sqrt_h: float, duration: float, fs: float, n_walks: int, rng=None) -> tuple:
    """``n_walks`` integrated angles (rad) of ARW-only gyro output, sigma N sqrt(t) (Book §2.3.2).

    The gyro output comes from :meth:`fogbook.sim.Imu.measure` on a static truth at the equator with its
    Earth-rate increments removed (only the error is integrated).

    Parameters
    ----------
    arw_deg_sqrt_h : float
        N (deg/sqrt(h)), > 0.
    duration : float
        Length of each walk (s).
    fs : float
        Sampling rate (Hz).
    n_walks : int
        Number of walks.
    rng : numpy.random.Generator or int, optional
        Source of the noise.

    Returns
    -------
    t : (m+1,) numpy.ndarray
        Times (s).
    theta : (n_walks, m+1) numpy.ndarray
        The walks (rad), theta(0) = 0.
    """
    check_positive(arw_deg_sqrt_h, "arw_deg_sqrt_h")
    n_walks = check_int(n_walks, "n_walks", minimum=1)
    gen = as_rng(rng)
    truth = static(duration, fs, 0.0)
    imu = Imu(gyro=FogSpec(arw_deg_sqrt_h=arw_deg_sqrt_h), accel=AccelSpec())
    walks = np.empty((n_walks, truth.n + 1))
    walks[:, 0] = 0.0
    for k in range(n_walks):
        walks[k, 1:] = np.cumsum(imu.measure(truth, rng=gen).dtheta[:, 0] - truth.dtheta[:, 0])
    return truth.t, walks


# ----------------------------------------------------------------------------- FOG design chain
def _check_design(design) -> None:
    if not isinstance(design, FogDesign):
        raise TypeError(f"design must be a FogDesign, got {type(design).__name__}")


def _loss_at_length(design: FogDesign, fiber_length_m: float, attenuation_db_per_km: float) -> float:
    """Loss budget (dB) of ``design`` with its coil re-wound to ``fiber_length_m``: the fibre's
    attenuation alpha (dB/km) over the length added, loss + alpha (L - L0) / 1000."""
    return design.loss_db + attenuation_db_per_km * (fiber_length_m - design.fiber_length_m) / 1000.0


def with_fiber_length(design: FogDesign, fiber_length_m: float, attenuation_db_per_km: float = 0.0) -> FogDesign:
    """``design`` with a new coil length; the fibre's extra attenuation is added to ``loss_db`` (Book §2.3.1).

    Physics of the shot-noise limit: K_s = 2 pi L D/(lambda c) grows as L, the detector power falls
    by 10^(-alpha dL/10), so N_shot ~ sqrt(P_d)/(P_d L) = 1/(L sqrt(P_d)): doubling L halves N at
    alpha = 0 and gains less (or loses, past L = 20/(alpha ln 10) km) with attenuation alpha.

    Parameters
    ----------
    design : fogbook.sim.fog.FogDesign
        The design.
    fiber_length_m : float
        The new fibre length (m).
    attenuation_db_per_km : float
        Fibre attenuation alpha (dB/km).

    Returns
    -------
    fogbook.sim.fog.FogDesign
        The new design.

    Raises
    ------
    ValueError
        If a shorter fibre would remove more attenuation than the loss budget holds.
    """
    _check_design(design)
    L = check_positive(fiber_length_m, "fiber_length_m")
    alpha = check_nonnegative(attenuation_db_per_km, "attenuation_db_per_km")
    loss = _loss_at_length(design, L, alpha)
    if loss < 0:
        raise ValueError(f"fiber_length_m = {L} m removes more attenuation than the loss budget holds")
    return dataclasses.replace(design, fiber_length_m=L, loss_db=loss)


@dataclass(frozen=True)
class FogChain:
    """Fibre coil -> N -> static navigation error (Book §2.3-§2.5).

    Attributes
    ----------
    design : fogbook.sim.fog.FogDesign
        The design.
    arw, arw_shot : float
        Its total and shot-noise ARW (rad/sqrt(s)).
    t : float
        Time of the errors (s).
    latitude : float
        Latitude (rad).
    heading, position, tilt, velocity : float
        1 sigma static errors at t (rad, m, rad, m/s).
    """

    design: FogDesign
    arw: float
    arw_shot: float
    t: float
    latitude: float
    heading: float
    position: float
    tilt: float
    velocity: float

    def summary(self) -> str:
        """L, D, N and the errors at t.

        Returns
        -------
        str
            The text.
        """
        return (f"L = {self.design.fiber_length_m:.0f} m, D = {self.design.coil_diameter_m * 100:.3g} cm: "
                f"N = {from_si(self.arw, 'deg/sqrt(h)'):.3g} deg/sqrt(h) "
                f"(shot {from_si(self.arw_shot, 'deg/sqrt(h)'):.3g}); "
                f"after {self.t / 3600:.3g} h heading {from_si(self.heading, 'arcmin'):.3g} arcmin, "
                f"position {self.position:.4g} m")


def fog_to_navigation(design: FogDesign, latitude: float, t: float = 3600.0) -> FogChain:
    """The design's total ARW (:attr:`FogDesign.arw`, all its white terms) and the static-INS errors after ``t``.

    Parameters
    ----------
    design : fogbook.sim.fog.FogDesign
        The design.
    latitude : float
        Latitude (rad).
    t : float
        Time of the errors (s).

    Returns
    -------
    FogChain
        The chain from coil to errors.
    """
    _check_design(design)
    t = check_positive(t, "t")
    s = static_error_sigma(design.arw, t, latitude)
    return FogChain(design=design, arw=design.arw, arw_shot=design.arw_shot, t=t, latitude=s.latitude,
                    heading=float(s.heading[0]), position=float(s.position[0]), tilt=float(s.tilt[0]),
                    velocity=float(s.velocity[0]))


@dataclass(frozen=True)
class FogRequirement:
    """What a target error needs: N, and the fibre length that gives it at the same coil and optics.

    Attributes
    ----------
    target : float
        The required 1 sigma error (SI).
    quantity : str
        Which error ("heading", "position", "tilt", "velocity").
    t : float
        At what time (s).
    arw_required : float
        The N that meets it (rad/sqrt(s)).
    fiber_length_m : float
        The coil length whose total ARW equals ``arw_required``.
    design : fogbook.sim.fog.FogDesign
        That design.
    """

    target: float
    quantity: str
    t: float
    arw_required: float
    fiber_length_m: float
    design: FogDesign

    def summary(self) -> str:
        """Required N (deg/sqrt(h)) and fibre length (m).

        Returns
        -------
        str
            The text.
        """
        return (f"{self.quantity} <= {self.target:.3g} (SI) after {self.t / 3600:.3g} h needs N <= "
                f"{from_si(self.arw_required, 'deg/sqrt(h)'):.3g} deg/sqrt(h): fibre {self.fiber_length_m:.0f} m")


def design_for_target(target: float, quantity: str, latitude: float, design: FogDesign, *, t: float = 3600.0,
                      attenuation_db_per_km: float = 0.0) -> FogRequirement:
    """The designer's inverse question (Book §2.5.4): N and fibre length for a target 1 sigma error at ``t``.

    Only the fibre length changes (coil diameter, source, detector as in ``design``). The shot, RIN
    and detector terms scale as 1/L at fixed loss (the design's other terms, such as the 1/f
    excess, more slowly), and fibre attenuation makes very long coils worse again; so the length
    is found by bracketing on a grid of L0 e^(-4..4) up to the length of lowest ARW and Brent's
    method.

    Parameters
    ----------
    target : float
        The required 1 sigma error (SI).
    quantity : str
        Which error ("heading", "position", "tilt", "velocity").
    latitude : float
        Latitude (rad).
    design : fogbook.sim.fog.FogDesign
        The starting design.
    t : float
        Time of the error (s).
    attenuation_db_per_km : float
        Fibre attenuation (dB/km).

    Returns
    -------
    FogRequirement
        The required N and fibre length.

    Raises
    ------
    ValueError
        Naming ``target``, when no length searched reaches it or the shortest already meets it.
    """
    check_choice(quantity, "quantity", QUANTITIES)
    _check_design(design)
    alpha = check_nonnegative(attenuation_db_per_km, "attenuation_db_per_km")
    n_req = required_arw(target, t, latitude, quantity)
    L0 = design.fiber_length_m

    def arw_at(log_l: float) -> float:
        return with_fiber_length(design, float(np.exp(log_l)), alpha).arw

    grid = [g for g in np.log(L0) + np.linspace(-4.0, 4.0, 161)
            if _loss_at_length(design, np.exp(g), alpha) >= 0]
    vals = np.array([arw_at(g) for g in grid])
    best = int(np.argmin(vals))
    if vals[best] > n_req:
        raise ValueError(f"target = {target:g} needs N <= {n_req:.3g} rad/sqrt(s), below the lowest ARW "
                         f"{vals[best]:.3g} rad/sqrt(s) of any fibre length from {np.exp(grid[0]):.0f} to "
                         f"{np.exp(grid[-1]):.0f} m with this design")
    hit = next(i for i in range(best + 1) if vals[i] <= n_req)
    if hit == 0:
        raise ValueError(f"target = {target:g} is already met by the shortest fibre searched "
                         f"({np.exp(grid[0]):.0f} m)")
    L = float(np.exp(brentq(lambda g: arw_at(g) - n_req, grid[hit - 1], grid[hit], xtol=1e-14, rtol=1e-14)))
    new = with_fiber_length(design, L, alpha)
    return FogRequirement(target=check_positive(target, "target"), quantity=quantity, t=float(t),
                          arw_required=n_req, fiber_length_m=float(L), design=new)
