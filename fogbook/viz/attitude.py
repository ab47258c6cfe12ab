"""Interactive coning-drift explorer for notebook 08b (Book §4.6, §4.9).

Three sliders — coning frequency Ψ (Hz), gyro sampling period T (ms) and half-cone
angle α (deg) — drive two log-log panels of |drift| against Ψ for every algorithm
(left: coning-term metric, right: total-attitude metric), a marker line at the
chosen Ψ and a table of the drifts there. All algorithms are evaluated together by
:func:`fogbook.attitude.coning_drift` (closed forms from a single update, vectorised
over the frequency grid, with the marker frequency as one extra grid point), so one
update is one vectorised evaluation (timed by benchmarks/bench_browser.py, figures in its results file).

:class:`ConingExplorer` is a :class:`fogbook.viz.explorer.Explorer`: ``sliders()``,
``build(fig)``, a pure ``update(**params)`` tested without a kernel, ``widget()`` and
``static_figure()``. Rendering is kept cheap: a small figure (~800 x 310 px) without
layout engine, minor ticks or automatic title/label placement, the legend drawn once as an
image in the right-hand margin (off the curves), y limits on whole decades, and
:meth:`ConingExplorer.draw` blitting the changing artists onto a cached background
(redrawn only when the y decades change); :meth:`ConingExplorer.render_png` is the base
class's PNG encoding over that blitted draw. The sampling-period slider is linear in
0.5-ms steps so that 3 ms and 5 ms (the book's §4.6 cases) are reached exactly.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.offsetbox import AnnotationBbox, OffsetImage
from matplotlib.ticker import LogLocator, NullLocator

from .. import attitude as att
from ..units import from_si, to_si
from ..validate import check_in_range, check_int, check_positive
from .explorer import Explorer, SliderSpec, sticky_log_limits
from .style import loglog_grid

__all__ = ["DEFAULT_ALGORITHMS", "DriftTable", "drift_table", "ConingExplorer"]

_AXES_RIGHT = 0.855                 # right edge of the plot panels; the legend sits in the margin beyond

DEFAULT_ALGORITHMS = ("inc-1", "inc-2-opt", "inc-3-opt", "inc-4-opt", "inc-1+prev",
                      "rate-2", "rate-3", "rate-2+prev", "rate-3+prev", "rk4")


@dataclass(frozen=True)
class DriftTable:
    """Drift of each algorithm at one operating point, deg/h (signed; + = over-rotation).

    Attributes
    ----------
    algorithms : tuple of str
        Algorithm names (:data:`fogbook.attitude.ALGORITHMS`).
    cone_freq_hz : float
        Coning frequency Ψ (Hz).
    dt : float
        Gyro sampling period T (s).
    half_angle_deg : float
        Cone half-angle α (deg).
    coning_deg_h : numpy.ndarray
        Drift by the coning-term metric, one per algorithm (deg/h).
    attitude_deg_h : numpy.ndarray
        Drift by the total-attitude metric, one per algorithm (deg/h).
    attitude_floor_deg_h : float
        The rounding floor of the attitude metric (:func:`fogbook.attitude.drift_floor`); attitude drifts below
        it are noise, and :attr:`attitude_resolved` marks the ones above it.
    """

    algorithms: tuple
    cone_freq_hz: float
    dt: float
    half_angle_deg: float
    coning_deg_h: np.ndarray
    attitude_deg_h: np.ndarray
    attitude_floor_deg_h: float = 0.0

    @property
    def attitude_resolved(self) -> np.ndarray:
        """True where the attitude drift is above the rounding floor."""
        return np.abs(self.attitude_deg_h) > self.attitude_floor_deg_h

    def __str__(self) -> str:
        head = (f"Psi = {self.cone_freq_hz:.3g} Hz, T = {self.dt * 1e3:.3g} ms, "
                f"alpha = {self.half_angle_deg:.3g} deg, f/Psi = {1 / (self.dt * self.cone_freq_hz):.3g}")
        rows = [f"{n:15s} coning {c: .3e} deg/h   attitude "
                + (f"{a: .3e} deg/h" if ok else f"below rounding floor {self.attitude_floor_deg_h:.1e} deg/h")
                for n, c, a, ok in zip(self.algorithms, self.coning_deg_h, self.attitude_deg_h,
                                       self.attitude_resolved)]
        return "\n".join([head] + rows)


def drift_table(cone_freq_hz: float, dt: float, half_angle_deg: float,
                algorithms=DEFAULT_ALGORITHMS) -> DriftTable:
    """Both drift metrics of ``algorithms`` for coning at ``cone_freq_hz`` sampled every ``dt`` s.

    Parameters
    ----------
    cone_freq_hz : float
        Coning frequency Ψ (Hz).
    dt : float
        Gyro sampling period T (s).
    half_angle_deg : float
        Cone half-angle α (deg).
    algorithms : sequence of str
        Names from :data:`fogbook.attitude.ALGORITHMS`.

    Returns
    -------
    DriftTable
        The drifts and the attitude metric's rounding floor.
    """
    psi = check_positive(cone_freq_hz, "cone_freq_hz")
    dt = check_positive(dt, "dt")
    alpha = to_si(check_in_range(half_angle_deg, "half_angle_deg", 0.0, 90.0), "deg")
    names = tuple(algorithms)
    Om = 2 * np.pi * psi
    both = att.coning_drifts(names, alpha, Om, dt)
    c, a = both["coning"], both["attitude"]
    return DriftTable(names, psi, dt, float(half_angle_deg), from_si(c, "deg/h"), from_si(a, "deg/h"),
                      float(from_si(att.drift_floor(Om), "deg/h")))


def _legend_image(fig, ax, handles, labels):
    """Draw the legend once into a separate canvas and place its pixels right of ``ax``.

    A live legend is re-laid-out on every redraw (about a third of the redraw time); the
    curves' styles never change, so a fixed image of it is identical and almost free to draw.
    It goes into the figure's right-hand margin, vertically centred on ``ax``, so it never
    covers a curve; anchored in axes coordinates and scaled with the renderer's dpi, it stays
    there when the figure is saved at another dpi.
    """
    scratch = Figure(figsize=fig.get_size_inches(), dpi=fig.dpi)
    FigureCanvasAgg(scratch)
    legend = scratch.legend(handles, labels, fontsize=7, ncol=1, loc="center", framealpha=1.0)
    scratch.canvas.draw()
    box = legend.get_window_extent()
    pixels = np.asarray(scratch.canvas.buffer_rgba())
    height = pixels.shape[0]
    x0, x1 = int(np.floor(box.x0)), int(np.ceil(box.x1))
    y0, y1 = int(np.floor(box.y0)), int(np.ceil(box.y1))
    image = OffsetImage(pixels[height - y1:height - y0, x0:x1].copy(), zoom=72.0 / fig.dpi, dpi_cor=True)
    art = AnnotationBbox(image, (1.02, 0.5), xycoords="axes fraction", box_alignment=(0.0, 0.5),
                         frameon=False, pad=0.0, annotation_clip=False, zorder=5)
    ax.add_artist(art)
    return art


class ConingExplorer(Explorer):
    """Figure + update function for the coning-drift sliders (an :class:`Explorer`).

    ``update(cone_freq_hz, dt_ms, half_angle_deg)`` returns the :class:`DriftTable` at the
    marker frequency (also kept as :attr:`table`).

    Parameters
    ----------
    algorithms : sequence of str
        Names from :data:`fogbook.attitude.ALGORITHMS`.
    freq_range_hz : (float, float)
        (lo, hi) range of the coning-frequency axis (and of the Ψ slider), Hz.
    points : int
        Frequency grid size of the curves (>= 10).

    Raises
    ------
    ValueError
        If ``freq_range_hz`` is not increasing.
    """

    figsize = (10.0, 3.9)
    dpi = 80                       # ~800 x 310 px keeps one blitted redraw + PNG near 10 ms

    def __init__(self, algorithms=DEFAULT_ALGORITHMS, freq_range_hz=(0.1, 200.0), points: int = 160) -> None:
        self.algorithms = tuple(att.algorithm_spec(n).name for n in algorithms)
        lo, hi = (check_positive(v, "freq_range_hz") for v in freq_range_hz)
        if not lo < hi:
            raise ValueError(f"freq_range_hz must be increasing, got {freq_range_hz}")
        self.freq_range_hz = (float(lo), float(hi))
        self.points = check_int(points, "points", minimum=10)
        self._psi = np.geomspace(lo, hi, self.points)
        self.table: DriftTable | None = None
        self._curves_for: tuple | None = None      # (T, alpha) of the drawn curves
        super().__init__()

    def sliders(self) -> dict[str, SliderSpec]:
        lo, hi = self.freq_range_hz
        return {
            "cone_freq_hz": SliderSpec(min(max(10.0, lo), hi), lo, hi, log=True,
                                       step=0.01, label="Ψ coning (Hz)", fmt=".3g"),
            "dt_ms": SliderSpec(5.0, 0.5, 20.0, step=0.5, label="T sampling (ms)", fmt=".1f"),
            "half_angle_deg": SliderSpec(1.0, 0.05, 10.0, step=0.05, label="α half-cone (°)", fmt=".2f"),
        }

    def build(self, fig) -> None:
        """Two log-log panels (coning-term, total-attitude metric), the legend image, the markers.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The explorer's figure.
        """
        fig.set_layout_engine("none")
        # margins through the grid spec (subplots_adjust is refused once a layout engine was set)
        axes = fig.subplots(1, 2, sharey=True, gridspec_kw=dict(left=0.095, right=_AXES_RIGHT, bottom=0.16,
                                                                top=0.86, wspace=0.06))
        self._lines = {}
        lo, hi = self.freq_range_hz
        for ax, metric, title in zip(axes, att.DRIFT_METRICS[::-1],
                                     ("coning-term drift", "total attitude drift")):
            loglog_grid(ax, minor=False)
            # no minor ticks: over ~15 decades they are ~150 tick artists per redraw
            ax.xaxis.set_minor_locator(NullLocator())
            ax.yaxis.set_minor_locator(NullLocator())
            # at most ~6 labelled decades on the ~15-decade y axis: tick labels are most of a redraw
            ax.yaxis.set_major_locator(LogLocator(numticks=6))
            # fixed title and label positions: matplotlib otherwise re-measures every tick label per draw
            ax.set_title(title, y=1.0)
            ax.set_xlabel("coning frequency Ψ (Hz)")
            ax.xaxis.set_label_coords(0.5, -0.12)
            for name in self.algorithms:
                style = "--" if name.startswith("inc") else "-"
                (line,) = ax.plot(self._psi, np.ones_like(self._psi), style, label=name)
                self._lines[(metric, name)] = line
            ax.set_xlim(lo, hi)
        axes[0].set_ylabel("|drift| (deg/h)")
        axes[0].yaxis.set_label_coords(-0.13, 0.5)
        handles = [self._lines[(att.DRIFT_METRICS[0], name)] for name in self.algorithms]
        self._legend = _legend_image(fig, axes[1], handles, list(self.algorithms))
        self._markers = [ax.axvline(1.0, color="k", lw=0.8) for ax in axes]
        self._title = fig.suptitle("")
        self._axes = axes

    def update(self, cone_freq_hz: float = 10.0, dt_ms: float = 5.0, half_angle_deg: float = 1.0) -> DriftTable:
        """Recompute every curve for (T, α) (kept while only Ψ moves), move the Ψ marker.

        Parameters
        ----------
        cone_freq_hz : float
            Coning frequency Ψ of the marker (Hz).
        dt_ms : float
            Gyro sampling period T (ms).
        half_angle_deg : float
            Cone half-angle α (deg).

        Returns
        -------
        DriftTable
            The drift table at Ψ.
        """
        dt = check_positive(dt_ms, "dt_ms") * 1e-3  # milliseconds -> s
        psi = check_positive(cone_freq_hz, "cone_freq_hz")
        alpha = to_si(check_in_range(half_angle_deg, "half_angle_deg", 0.0, 90.0), "deg")
        if self._curves_for != (dt, alpha):
            # the marker frequency rides along as one more grid point: one coning_drifts call for both metrics
            Om_all = 2 * np.pi * np.append(self._psi, psi)
            drifts = {m: from_si(d, "deg/h") for m, d in att.coning_drifts(self.algorithms, alpha, Om_all, dt).items()}
            table = DriftTable(self.algorithms, psi, dt, float(half_angle_deg), drifts["coning"][:, -1],
                               drifts["attitude"][:, -1], float(from_si(att.drift_floor(Om_all[-1]), "deg/h")))
            self._draw_curves({m: np.abs(d[:, :-1]) for m, d in drifts.items()})
            self._curves_for = (dt, alpha)
        else:            # only the marker moved (the Ψ slider): the curves stay, the table is one frequency
            table = drift_table(psi, dt, half_angle_deg, self.algorithms)
        for mk in self._markers:
            mk.set_xdata([cone_freq_hz, cone_freq_hz])
        self._title.set_text(f"T = {dt_ms:.3g} ms (f = {1 / dt:.0f} Hz), α = {half_angle_deg:.3g}°, "
                             f"marker Ψ = {cone_freq_hz:.3g} Hz (f/Ψ = {1 / (dt * cone_freq_hz):.3g})")
        self.table = table
        return table

    def _draw_curves(self, curves: dict) -> None:
        """Put |drift| (deg/h) of each metric and algorithm on the frequency grid into the lines; move the
        y limits when the curves leave them."""
        Om = 2 * np.pi * self._psi
        # attitude-metric values under the rounding floor are noise: hide them
        curves["attitude"] = np.where(curves["attitude"] > from_si(att.drift_floor(Om), "deg/h"),
                                      curves["attitude"], 0.0)
        finite = np.concatenate([c[c > 0].ravel() for c in curves.values()])
        for (metric, name), line in self._lines.items():
            y = curves[metric][self.algorithms.index(name)]
            line.set_ydata(np.where(y > 0, y, np.nan))
        if finite.size:
            # sticky whole decades: the axes (and the cached background of :meth:`draw`) change only
            # when the curves leave them (about once per decade of alpha), not on every slider step
            lo, hi = max(finite.min(), finite.max() * 1e-14), finite.max() * 3
            self._axes[0].set_ylim(*sticky_log_limits(self._axes[0].get_ylim(), lo, hi))

    def describe(self, result: DriftTable) -> str:
        """The drift table shown under the figure.

        Parameters
        ----------
        result : DriftTable
            What :meth:`update` returned.

        Returns
        -------
        str
            The table as text.
        """
        return str(result)

    def caption_artists(self) -> list:
        """The title repeats the table's first line: the live widget shows only the table.

        Returns
        -------
        list
            The title artist.
        """
        return [self._title]

    def dynamic_artists(self) -> list:
        """The artists an update changes (plus the legend image, drawn last so it stays on top).

        Returns
        -------
        list
            Lines, markers and the legend image.
        """
        return [*self._lines.values(), *self._markers, self._title, self._legend]

