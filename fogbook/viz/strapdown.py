"""Figures for notebook 06 (Book §4.1, §3.4): navigation solutions, their errors, free-inertial error growth,
error-model covariance against Monte Carlo, and INS/GNSS integration.

Every function builds its figure with :func:`fogbook.viz.style.new_figure` (constrained layout, so no
``tight_layout`` call) and returns the Figure; none calls ``plt.show()``.
"""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .. import earth
from ..ins_errors import STATE
from ..integration import IntegrationResult
from ..strapdown import NavErrors, NavResult
from ..units import from_si
from .style import new_figure

__all__ = ["plot_navigation", "plot_nav_errors", "plot_channel_errors", "plot_covariance_vs_monte_carlo",
           "plot_integration"]


def plot_navigation(result: NavResult, truth=None) -> Figure:
    """Attitude (deg), velocity (m/s) and position change (deg, height m) of ``result``.

    Parameters
    ----------
    result : fogbook.strapdown.NavResult
        A navigation solution (one run).
    truth : fogbook.sim.MotionTruth, optional
        The exact motion at the IMU rate, overlaid dashed.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    TypeError
        If ``result`` is not a NavResult.
    """
    if not isinstance(result, NavResult):
        raise TypeError(f"result must be a NavResult, got {type(result).__name__}")
    fig, axes = new_figure(3, 1, figsize=(8, 7.5), sharex=True)
    t = result.t
    labels = (("pitch", "roll", "yaw"), ("v_E", "v_N", "v_U"))
    for ax, y, lab in zip(axes[:2], (from_si(result.euler, "deg"), result.vel_n), labels):
        for j in range(3):
            ax.plot(t, y[..., j].T, label=lab[j])
    pos = result.pos
    ax = axes[2]
    ax.plot(t, from_si(pos[..., 0] - pos[..., :1, 0], "deg").T, label="lat - lat0")
    ax.plot(t, from_si(pos[..., 1] - pos[..., :1, 1], "deg").T, label="lon - lon0")
    ax2 = ax.twinx()
    ax2.plot(t, pos[..., 2].T, "k:", label="h")
    ax2.set_ylabel("height (m)")
    if truth is not None:
        idx = slice(None, None, result.n_samples)
        axes[0].plot(truth.t[idx], from_si(truth.euler[idx], "deg"), "k--", lw=0.8)
        axes[1].plot(truth.t[idx], truth.vel_n[idx], "k--", lw=0.8)
    axes[0].set_ylabel("attitude (deg)")
    axes[1].set_ylabel("velocity (m/s)")
    axes[2].set_ylabel("position change (deg)")
    axes[2].set_xlabel("time (s)")
    for a in axes:
        a.legend(loc="best", fontsize="small")
    return fig


def plot_nav_errors(errors: NavErrors, sigma=None) -> Figure:
    """Attitude (arcsec), velocity (m/s) and position (m) errors.

    Parameters
    ----------
    errors : fogbook.strapdown.NavErrors
        One run's errors.
    sigma : (m+1, 9) array_like, optional
        Standard deviations in the :data:`fogbook.ins_errors.STATE` order (phi rad, dv m/s, position already
        in m); adds +-1 sigma.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    TypeError
        If ``errors`` is not a NavErrors.
    """
    if not isinstance(errors, NavErrors):
        raise TypeError(f"errors must be a NavErrors, got {type(errors).__name__}")
    fig, axes = new_figure(3, 1, figsize=(8, 7.5), sharex=True)
    names = (("phi_E", "phi_N", "phi_U"), ("dv_E", "dv_N", "dv_U"), ("east", "north", "up"))
    ys = (from_si(errors.att, "arcsec"), errors.vel, errors.pos_m)
    blocks = (STATE.phi, STATE.dv, STATE.dpos)
    for ax, y, lab, block in zip(axes, ys, names, blocks):
        for j in range(3):
            lines = ax.plot(errors.t, np.moveaxis(y[..., j], -1, 0), lw=0.8)
            lines[0].set_label(lab[j])
        if sigma is not None:
            s = np.asarray(sigma, float)[:, block]
            if block == STATE.phi:
                s = from_si(s, "arcsec")
            for j in range(3):
                ax.plot(errors.t, s[:, j], "k--", lw=0.8)
                ax.plot(errors.t, -s[:, j], "k--", lw=0.8)
        ax.legend(loc="best", fontsize="small")
    axes[0].set_ylabel("attitude error (arcsec)")
    axes[1].set_ylabel("velocity error (m/s)")
    axes[2].set_ylabel("position error (m)")
    axes[2].set_xlabel("time (s)")
    return fig


def plot_channel_errors(errors: NavErrors, runs, *, hours: bool = True) -> Figure:
    """Velocity and position error of selected runs in one horizontal channel each.

    Parameters
    ----------
    errors : fogbook.strapdown.NavErrors
        Errors with a leading run axis (e.g. the free-inertial responses to single error sources).
    runs : sequence of (str, int)
        ``(label, channel)`` per leading run of ``errors``, channel 0 = east, 1 = north.
    hours : bool
        Time axis in hours (else seconds).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(2, 1, figsize=(8, 6), sharex=True)
    t = errors.t / 3600.0 if hours else errors.t
    for i, (label, ch) in enumerate(runs):
        name = ("east", "north")[ch]
        axes[0].plot(t, errors.vel[i, :, ch], label=f"{label}: {name}")
        axes[1].plot(t, errors.pos_m[i, :, ch], label=f"{label}: {name}")
    axes[0].set_ylabel("velocity error (m/s)")
    axes[1].set_ylabel("position error (m)")
    axes[1].set_xlabel("time (h)" if hours else "time (s)")
    axes[0].legend(fontsize="small")
    return fig


def plot_covariance_vs_monte_carlo(mc: NavErrors, t_model, std_model, *, n_traces: int = 20) -> Figure:
    """Monte Carlo runs, their spread and the model's +-1 sigma for phi_N, dv_N and dlat.

    Parameters
    ----------
    mc : fogbook.strapdown.NavErrors
        Monte Carlo errors with a leading run axis.
    t_model : (k,) array_like
        Times of the model's standard deviations (s).
    std_model : (k, 15) array_like
        Model standard deviations in :data:`fogbook.ins_errors.STATE` order.
    n_traces : int
        Runs drawn individually.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    std_model = np.asarray(std_model, float)
    panels = (("north tilt φ_N", mc.att[..., 1], STATE.index("phi_N"), "arcsec"),
              ("north velocity error δv_N", mc.vel[..., 1], STATE.index("dv_N"), "m/s"),
              ("latitude error δL", mc.pos[..., 0], STATE.index("dlat"), "arcsec"))
    fig, axes = new_figure(1, 3, figsize=(11, 3.4))
    for ax, (title, x_mc, k, unit) in zip(axes, panels):
        conv = (lambda y: from_si(y, "arcsec")) if unit == "arcsec" else (lambda y: y)
        ax.plot(mc.t / 60, conv(x_mc[:n_traces].T), color="0.7", lw=0.5)
        ax.plot(t_model / 60, conv(std_model[:, k]), "k--", label="model ±1σ")
        ax.plot(t_model / 60, -conv(std_model[:, k]), "k--")
        ax.plot(mc.t / 60, conv(x_mc.std(axis=0)), "r", label="Monte Carlo σ")
        ax.set_title(title)
        ax.set_xlabel("time (min)")
        ax.set_ylabel(unit)
    axes[0].legend(fontsize="small")
    return fig


def plot_integration(result: IntegrationResult, truth, outages=()) -> Figure:
    """Horizontal position and velocity errors of an INS/GNSS run with the filter's +-3 sigma, outages shaded.

    Parameters
    ----------
    result : fogbook.integration.IntegrationResult
        The loosely coupled run.
    truth : fogbook.sim.MotionTruth
        The exact motion.
    outages : sequence of (float, float)
        GNSS outages (start, end) in s, shaded.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    TypeError
        If ``result`` is not an IntegrationResult.
    """
    if not isinstance(result, IntegrationResult):
        raise TypeError(f"result must be an IntegrationResult, got {type(result).__name__}")
    err = result.errors(truth)
    lat0, h0 = result.nav.pos[0, 0], result.nav.pos[0, 2]
    R_M, R_N = earth.radii(lat0)
    s_dpos = result.std[:, STATE.dpos]
    s_pos = np.column_stack([s_dpos[:, 1] * (R_N + h0) * np.cos(lat0), s_dpos[:, 0] * (R_M + h0), s_dpos[:, 2]])
    fig, axes = new_figure(2, 1, figsize=(8, 6), sharex=True)
    for ax, e, s, unit, names in ((axes[0], err.pos_m, s_pos, "m", ("east", "north", "up")),
                                  (axes[1], err.vel, result.std[:, STATE.dv], "m/s", ("v_E", "v_N", "v_U"))):
        for j in range(2):
            line, = ax.plot(err.t, e[:, j], lw=0.8, label=f"{names[j]} error")
            ax.plot(result.t_fix, 3 * s[:, j], "--", color=line.get_color(), lw=0.8, label=f"{names[j]} 3σ")
            ax.plot(result.t_fix, -3 * s[:, j], "--", color=line.get_color(), lw=0.8)
        for a, b in outages:
            ax.axvspan(a, b, color="0.85", zorder=0)
        ax.set_ylabel(f"error ({unit})")
        ax.legend(loc="best", fontsize="small", ncol=2)
    axes[1].set_xlabel("time (s)")
    return fig
