"""Figures and the ARW slider of notebook 05 (Book chapter 2).

* :func:`angle_walk_figure` — many random angle walks with their +-N sqrt(t) envelope (§2.3.2);
* :func:`arw_vs_bias_figure` — N sqrt(t) against eps t and the crossover (N/eps)^2 (§2.4);
* :func:`static_error_figure` — the four static-navigation errors: exact (Earth-rate) closed
  form, Schuler-only form, short-time forms, covariance propagation and Monte Carlo (§2.5.3);
* :func:`estimator_figure` — the three ARW estimates with their intervals (§2.2.3);
* :func:`los_jitter_figure` — LOS jitter against track-loop bandwidth (§2.7);
* :class:`ArwExplorer` — ARW (log) and latitude sliders -> the four error curves (closed form
  and covariance) and the +-sigma envelope of simulated angle walks, moved in place.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.ticker import LogLocator, NullLocator

from ..arw import QUANTITIES, ArwEstimate, StaticErrorSigma, arw_bias_crossover, los_jitter, static_error_sigma
from ..ins_errors import STATE, ImuErrorSpec, static_covariance
from ..earth import radii
from ..studies.arw import angle_walks
from ..units import from_si, to_si
from ..validate import check_in_range, check_positive

from .explorer import Explorer, SliderSpec, sticky_log_limits, sticky_span
from .style import compact_ticks, loglog_grid, new_figure

__all__ = ["angle_walk_figure", "arw_vs_bias_figure", "static_error_figure", "estimator_figure",
           "los_jitter_figure", "covariance_sigma", "ArwExplorer", "ArwView"]

#: display unit and label of each static-error quantity
_DISPLAY = {"tilt": ("arcsec", "level error (arcsec)"), "heading": ("arcmin", "heading error (arcmin)"),
            "velocity": (None, "horizontal velocity error (m/s)"),
            "position": (None, "horizontal position error (m)")}


def _shown(quantity: str, values: np.ndarray) -> np.ndarray:
    unit = _DISPLAY[quantity][0]
    return np.asarray(values) if unit is None else from_si(values, unit)


def covariance_sigma(arw: float, latitude: float, duration: float, step: float) -> StaticErrorSigma:
    """The four static errors from :func:`fogbook.ins_errors.static_covariance` (Van Loan + propagation).

    Parameters
    ----------
    arw : float
        ARW coefficient N (rad/sqrt(s)).
    latitude : float
        Latitude (rad).
    duration : float
        Length of the static run (s).
    step : float
        Propagation step (s).

    Returns
    -------
    fogbook.arw.StaticErrorSigma
        Tilt, heading, velocity and position sigmas against time.
    """
    t, P = static_covariance(latitude, np.eye(3), ImuErrorSpec(arw=check_positive(arw, "arw")), duration, step)
    idx = {name: STATE.index(name) for name in ("phi_E", "phi_N", "phi_U", "dv_E", "dv_N", "dlat", "dlon")}
    R_M, R_N = (float(r) for r in radii(latitude))

    def sd(name):
        return np.sqrt(np.maximum(P[:, idx[name], idx[name]], 0.0))

    return StaticErrorSigma(t=t, tilt_east=sd("phi_E"), tilt_north=sd("phi_N"), heading=sd("phi_U"),
                            velocity_east=sd("dv_E"), velocity_north=sd("dv_N"),
                            position_east=sd("dlon") * R_N * np.cos(latitude), position_north=sd("dlat") * R_M,
                            arw=float(arw), latitude=float(latitude), model="covariance")


def angle_walk_figure(t, walks, arw: float, *, n_show: int = 30):
    """Random angle walks (arcmin) against time (min) with the +-N sqrt(t) and +-2 sigma envelopes.

    Parameters
    ----------
    t : (n,) array_like
        Times (s).
    walks : (runs, n) array_like
        Integrated angle of each run (rad).
    arw : float
        ARW coefficient N (rad/sqrt(s)).
    n_show : int
        Walks drawn.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    t = np.asarray(t, float)
    walks = np.asarray(walks, float)
    fig, ax = new_figure(figsize=(7.0, 3.6))
    ax.plot(t / 60, from_si(walks[:n_show], "arcmin").T, lw=0.6, alpha=0.6)
    s = from_si(check_positive(arw, "arw") * np.sqrt(t), "arcmin")
    for k, style in ((1, "k-"), (2, "k--")):
        ax.plot(t / 60, k * s, style, lw=1.4, label=f"±{k}σ = ±{k} N√t")
        ax.plot(t / 60, -k * s, style, lw=1.4)
    inside = float(np.mean(np.abs(walks[:, -1]) <= s[-1]))
    ax.set_title(f"{walks.shape[0]} angle random walks; {inside:.0%} end inside ±1σ (expected 68 %)")
    ax.set_xlabel("time (min)")
    ax.set_ylabel("integrated angle error (arcmin)")
    ax.legend(loc="upper left")
    return fig


def arw_vs_bias_figure(arw: float, bias: float, t_max: float = 36000.0):
    """Angle error N sqrt(t) against eps t (log-log, arcsec) with the crossover time (Book §2.4).

    Parameters
    ----------
    arw : float
        ARW coefficient N (rad/sqrt(s)).
    bias : float
        Bias drift eps (rad/s).
    t_max : float
        End of the time axis (s).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    t = np.logspace(-1, np.log10(check_positive(t_max, "t_max")), 300)
    tc = arw_bias_crossover(arw, bias)
    fig, ax = new_figure(figsize=(6.0, 3.8))
    ax.plot(t, from_si(arw * np.sqrt(t), "arcsec"), label=f"ARW: N√t, N = {from_si(arw, 'deg/sqrt(h)'):.3g} °/√h")
    ax.plot(t, from_si(bias * t, "arcsec"), label=f"bias: εt, ε = {from_si(bias, 'deg/h'):.3g} °/h")
    ax.axvline(tc, color="k", ls=":", label=f"crossover (N/ε)² = {tc:.4g} s")
    loglog_grid(ax)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("angle error (arcsec)")
    ax.legend(loc="upper left")
    return fig


def static_error_figure(arw: float, latitude: float, t_max: float = 86400.0, *, covariance=None,
                        monte_carlo=None):
    """The four static errors (Book §2.5.3) on log-log axes: exact, Schuler-only and short-time forms.

    Parameters
    ----------
    arw : float
        ARW coefficient N (rad/sqrt(s)).
    latitude : float
        Latitude (rad).
    t_max : float
        End of the time axis (s).
    covariance, monte_carlo : fogbook.arw.StaticErrorSigma, optional
        Covariance-propagation and Monte Carlo sigmas, drawn as markers.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    t = np.logspace(0, np.log10(check_positive(t_max, "t_max")), 120)
    forms = {m: static_error_sigma(arw, t, latitude, model=m) for m in ("earth", "schuler", "short")}
    fig, axes = new_figure(2, 2, figsize=(9.5, 6.5))
    for ax, q in zip(axes.ravel(), QUANTITIES):
        ax.plot(t, _shown(q, forms["earth"].quantity(q)), "C0-", lw=2, label="closed form (Earth rate)")
        ax.plot(t, _shown(q, forms["schuler"].quantity(q)), "C1--", label="Schuler only (W = 0)")
        ax.plot(t, _shown(q, forms["short"].quantity(q)), "C2:", label="short-time form")
        for res, style, lab in ((covariance, "k.", "covariance"), (monte_carlo, "C3o", "Monte Carlo")):
            if res is not None:
                sel = np.unique(np.round(np.logspace(0, np.log10(res.t.size - 1), 30)).astype(int))
                ax.plot(res.t[sel], _shown(q, res.quantity(q)[sel]), style, ms=3, label=lab)
        top = _shown(q, forms["earth"].quantity(q))
        ax.set_ylim(top[0] / 3, top[-1] * 3)
        loglog_grid(ax, minor=False)
        ax.axvline(5067, color="0.6", lw=0.8)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(_DISPLAY[q][1])
    axes[0, 0].legend(loc="upper left", fontsize="small")
    fig.suptitle(f"static INS, white gyro noise N = {from_si(arw, 'deg/sqrt(h)'):.3g} °/√h on all axes, "
                 f"L = {from_si(latitude, 'deg'):.2f}° (grey: Schuler period)")
    return fig


def estimator_figure(estimates: dict[str, list[ArwEstimate]], true_arw: float | None = None):
    """ARW estimates (deg/sqrt(h)) with intervals, grouped by case name (Book §2.2.3).

    Parameters
    ----------
    estimates : dict of str to list of fogbook.arw.ArwEstimate
        Case name → its estimates.
    true_arw : float, optional
        The simulated ARW (rad/sqrt(s)), drawn as a line.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = new_figure(figsize=(7.0, 3.6))
    for i, (case, ests) in enumerate(estimates.items()):
        for j, e in enumerate(ests):
            x = i + (j - 1) * 0.22
            v = e.value_deg_sqrt_h
            lo, hi = from_si(e.ci_low, "deg/sqrt(h)"), from_si(e.ci_high, "deg/sqrt(h)")
            ax.errorbar([x], [v], yerr=[[v - lo], [hi - v]], fmt="o", color=f"C{j}", capsize=3,
                        label=e.method if i == 0 else None)
    if true_arw is not None:
        ax.axhline(from_si(true_arw, "deg/sqrt(h)"), color="k", ls=":", label="simulated N")
    ax.set_xticks(range(len(estimates)), list(estimates))
    ax.set_ylabel("N (°/√h)")
    ax.legend(loc="best", fontsize="small")
    return fig


def los_jitter_figure(arw: float, track_bandwidths_hz, rate_bandwidth_hz: float, simulated=None):
    """LOS jitter (urad) against track-loop bandwidth: python-control H2 norm, closed form, simulation.

    Parameters
    ----------
    arw : float
        ARW coefficient N (rad/sqrt(s)).
    track_bandwidths_hz : array_like
        Track-loop bandwidths (Hz) on the x axis.
    rate_bandwidth_hz : float
        The rate loop's bandwidth (Hz).
    simulated : (array_like, array_like), optional
        Simulated (bandwidths Hz, jitter rad) points.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    bw = np.asarray(track_bandwidths_hz, float)
    sig = np.array([los_jitter(arw, b, rate_bandwidth_hz).sigma for b in bw])
    fig, ax = new_figure(figsize=(6.0, 3.8))
    ax.plot(bw, sig * 1e6, "C0-", label="H2 norm of the closed loop (python-control)")
    ax.plot(bw, arw / np.sqrt(2 * 2 * np.pi * bw) * 1e6, "k:", label="N / √(2 ω_t)")
    if simulated is not None:
        b, s = simulated
        ax.plot(b, np.asarray(s) * 1e6, "C3o", label="time-domain simulation")
    loglog_grid(ax, minor=False)
    ax.set_xlabel("track-loop bandwidth (Hz)")
    ax.set_ylabel("LOS jitter 1σ (µrad)")
    ax.set_title(f"rate loop {rate_bandwidth_hz:g} Hz, N = {from_si(arw, 'deg/sqrt(h)'):.3g} °/√h")
    ax.legend(loc="upper right", fontsize="small")
    return fig


# ----------------------------------------------------------------------------- the slider


@dataclass(frozen=True)
class ArwView:
    """What the ARW explorer shows.

    Attributes
    ----------
    arw : float
        N (rad/sqrt(s)).
    latitude : float
        Latitude (rad).
    at_1h, at_24h : dict
        The four errors at 1 h and 24 h: "tilt" (rad), "heading" (rad), "velocity" (m/s), "position" (m).
    """

    arw: float
    latitude: float
    at_1h: dict
    at_24h: dict

    def __str__(self) -> str:
        def fmt(d):
            return (f"tilt {from_si(d['tilt'], 'arcsec'):.3g}\", heading {from_si(d['heading'], 'arcmin'):.3g}'\n"
                    f"      v {d['velocity']:.3g} m/s, p {d['position']:.4g} m")
        return (f"N = {from_si(self.arw, 'deg/sqrt(h)'):.3g} °/√h, L = {from_si(self.latitude, 'deg'):.1f}°\n"
                f" 1 h: {fmt(self.at_1h)}\n24 h: {fmt(self.at_24h)}")


class ArwExplorer(Explorer):
    """ARW (log slider, deg/sqrt(h)) and latitude (deg) -> static errors and angle walks (Book §2.5).

    The closed form and the covariance are linear in N: both are computed for N = 1 once per
    latitude (cached), then scaled; the angle walks are simulated once for N = 1 (fixed seed)
    and scaled. An update therefore only rescales arrays and moves artists. Axis limits move in
    whole decades (log panels) and 1-2-5 steps (walk panel), so most slider frames are drawn by
    blitting the curves onto a cached background (:meth:`draw`).

    Parameters
    ----------
    n_walks : int
        Angle walks simulated (once, for N = 1).
    walk_minutes : float
        Length of the walks (min).
    seed : int
        Seed of the walks.
    """

    figsize = (10.0, 5.6)
    dpi = 80
    _T_CURVE = np.unique(np.concatenate([np.logspace(0, np.log10(86400.0), 120), [3600.0]]))
    _COV_STEP = 300.0

    def __init__(self, n_walks: int = 30, walk_minutes: float = 60.0, seed: int = 5) -> None:
        self._cache: dict[float, tuple[StaticErrorSigma, StaticErrorSigma]] = {}
        unit = to_si(1.0, "deg/sqrt(h)")
        t, walks = angle_walks(1.0, check_positive(walk_minutes, "walk_minutes") * 60.0, 1.0, n_walks, rng=seed)
        # every 20 s (180 points of an hour's walk: ~1.5 px apart at the panel's width), for N = 1 rad/sqrt(s)
        self._walk_t, self._walks_unit = t[::20], walks[:, ::20] / unit
        super().__init__()

    def sliders(self) -> dict[str, SliderSpec]:
        return {"arw_deg_sqrt_h": SliderSpec(0.01, 1e-4, 1.0, log=True, label="N (°/√h)", fmt=".3g"),
                "latitude_deg": SliderSpec(34.0, 0.0, 85.0, step=1.0, label="latitude (°)", fmt=".0f")}

    def build(self, fig) -> None:
        axes = fig.subplots(2, 3)
        self._axes = dict(zip(("walk", "tilt", "heading", "legend", "velocity", "position"), axes.ravel()))
        ax = self._axes["walk"]
        tm = self._walk_t / 60
        colours = [f"C{k % 10}" for k in range(self._walks_unit.shape[0])]
        # one collection for all walks: a single draw call per frame instead of one per walk
        self._walks = LineCollection(self._walk_segments(1.0), colors=colours, linewidths=0.5, alpha=0.6)
        ax.add_collection(self._walks)
        (self._env_hi,) = ax.plot(tm, tm, "k-", lw=1.5)
        (self._env_lo,) = ax.plot(tm, -tm, "k-", lw=1.5)
        ax.set_xlim(0, tm[-1])
        compact_ticks(ax.yaxis)
        ax.set_xlabel("time (min)")
        ax.set_ylabel("angle (arcmin)")
        # the label at a fixed distance (room for five-character ticks): wider tick labels never move it,
        # so a slider frame never has to lay the figure out again
        ax.yaxis.set_label_coords(-0.2, 0.5)
        ax.set_title("angle walks, ±N√t", fontsize="medium")
        self._curves = {}
        for q in QUANTITIES:
            ax = self._axes[q]
            (cf,) = ax.plot([], [], "C0-", lw=2, label="closed form")
            (cov,) = ax.plot([], [], "k.", ms=3, label="covariance")
            self._curves[q] = (cf, cov)
            loglog_grid(ax, minor=False)
            ax.xaxis.set_major_locator(LogLocator(base=100.0, numticks=4))
            ax.yaxis.set_major_locator(LogLocator(base=10.0, numticks=5))
            for axis in (ax.xaxis, ax.yaxis):
                axis.set_minor_locator(NullLocator())
            ax.set_xlim(self._T_CURVE[0], self._T_CURVE[-1])
            ax.set_xlabel("time (s)")
            ax.set_title(_DISPLAY[q][1], fontsize="medium")
        leg = self._axes["legend"]
        leg.axis("off")
        leg.legend(handles=list(self._curves["tilt"]), loc="upper left")
        self._text = leg.text(0.0, 0.62, "", va="top", family="monospace", fontsize="small")

    def _walk_segments(self, scale: float) -> np.ndarray:
        """(walks, samples, 2) vertices (minutes, arcmin) of the angle walks for N = ``scale`` rad/sqrt(s)."""
        tm = np.broadcast_to(self._walk_t / 60, self._walks_unit.shape)
        return np.stack([tm, from_si(self._walks_unit * scale, "arcmin")], axis=-1)

    def _unit_results(self, latitude: float) -> tuple[StaticErrorSigma, StaticErrorSigma]:
        key = round(latitude, 9)
        if key not in self._cache:
            closed = static_error_sigma(1.0, self._T_CURVE, latitude)
            cov = covariance_sigma(1.0, latitude, 86400.0, self._COV_STEP)
            self._cache[key] = (closed, cov)
        return self._cache[key]

    def update(self, *, arw_deg_sqrt_h: float, latitude_deg: float) -> ArwView:
        """Rescale the static errors and the walks for N and move the artists.

        Parameters
        ----------
        arw_deg_sqrt_h : float
            ARW coefficient N (deg/sqrt(h)), > 0.
        latitude_deg : float
            Latitude (deg), within +-89.

        Returns
        -------
        ArwView
            N, the latitude and the four errors at 1 h and 24 h.
        """
        check_positive(arw_deg_sqrt_h, "arw_deg_sqrt_h")
        check_in_range(latitude_deg, "latitude_deg", -89.0, 89.0)
        arw = to_si(arw_deg_sqrt_h, "deg/sqrt(h)")
        lat = to_si(latitude_deg, "deg")
        closed, cov = self._unit_results(lat)
        segments = self._walk_segments(arw)
        self._walks.set_segments(segments)
        env = from_si(arw * np.sqrt(self._walk_t), "arcmin")
        self._env_hi.set_ydata(env)
        self._env_lo.set_ydata(-env)
        peak = max(float(np.max(np.abs(segments[..., 1]))), float(env[-1]))
        span = sticky_span(self._axes["walk"].get_ylim()[1], peak)
        self._axes["walk"].set_ylim(-span, span)
        sel = np.unique(np.round(np.logspace(0, np.log10(cov.t.size - 1), 25)).astype(int))
        for q in QUANTITIES:
            cf, cv = self._curves[q]
            y = _shown(q, closed.quantity(q) * arw)
            cf.set_data(self._T_CURVE, y)
            cv.set_data(cov.t[sel], _shown(q, cov.quantity(q)[sel] * arw))
            self._axes[q].set_ylim(*sticky_log_limits(self._axes[q].get_ylim(), y[0] / 2, y[-1] * 2))
        k1 = int(np.searchsorted(self._T_CURVE, 3600.0))
        at_1h, at_24h = ({q: float(closed.quantity(q)[k] * arw) for q in QUANTITIES} for k in (k1, -1))
        view = ArwView(arw=arw, latitude=lat, at_1h=at_1h, at_24h=at_24h)
        self._text.set_text(str(view))
        return view

    def caption_artists(self) -> list:
        return [self._text]

    def dynamic_artists(self) -> list:
        curves = [a for pair in self._curves.values() for a in pair]
        return [self._walks, self._env_hi, self._env_lo, *curves, self._text]

