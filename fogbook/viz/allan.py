"""Figures and the slider explorer of the Allan variance (Book §1.2): one curve with its fit,
a whole IMU noise report, and the sampling-time / record-length explorer of notebook 02.

Every function returns a :class:`matplotlib.figure.Figure` made through
:func:`fogbook.viz.style.new_figure` and never calls ``plt.show()``. The explorer follows
:class:`fogbook.viz.explorer.Explorer`: its figure is never registered with pyplot, so a
later ``plt.show()`` cannot print it a second time.
"""
from __future__ import annotations

import math

import numpy as np
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter, NullLocator

from ..allan import (_ACCEL_NAMES, _TERM_NAMES, AllanResult, ImuNoiseReport, NoiseFit, allan_deviation,
                     quantity_of_unit)
from ..units import UNITS
from ..validate import as_array, check_in_range, check_positive
from .explorer import Explorer, SliderSpec
from .style import loglog_grid, new_figure

__all__ = ["plot_allan", "plot_noise_report", "AllanExplorer", "allan_explorer"]

#: unit in which each quantity is plotted
_PLOT_UNIT = {"rate of turn": "deg/h", "specific force": "ug"}


def _scale_for(result: AllanResult, unit_scale: float | None, unit_label: str, unit: str | None = None
               ) -> tuple[float, str]:
    """(divisor, label) for plotting: an explicit ``unit_scale`` wins; then a display ``unit`` (the
    data taken in the result's unit, or in SI — rad/s, m/s^2 — when the result carries none); else
    the datasheet unit of the result's quantity (deg/h, ug) when it carries its unit; else as they are."""
    if unit_scale is not None:
        return check_positive(unit_scale, "unit_scale"), unit_label
    if unit is not None:
        source = result.unit or ("rad/s" if quantity_of_unit(unit) == "rate of turn" else "m/s^2")
        if quantity_of_unit(source) != quantity_of_unit(unit):
            raise ValueError(f"unit {unit!r} is not a unit of the result's quantity ({result.quantity})")
        return UNITS[unit] / UNITS[source], unit_label or f"({unit})"
    if result.unit is None:
        return 1.0, unit_label
    shown = _PLOT_UNIT[result.quantity]
    return UNITS[shown] / UNITS[result.unit], unit_label or f"({shown})"


def plot_allan(result: AllanResult, fit: NoiseFit | None = None, *, ax=None, unit: str | None = None,
               unit_scale: float | None = None, unit_label: str = "", show_ci: bool = True,
               show_book: bool = False, label: str = "Allan deviation"):
    """Log-log Allan deviation with its confidence band, the fitted terms and the total model.

    The fitted model is drawn over the tau range it was fitted on (solid) and, faintly, beyond it.

    Parameters
    ----------
    result : fogbook.allan.AllanResult
        The Allan curve.
    fit : fogbook.allan.NoiseFit, optional
        Fitted noise terms to overlay.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into; default a new figure's.
    unit : str, optional
        Display unit (e.g. "deg/h"); a result without a unit is then taken to be in SI. Default: deg/h for a
        gyro, ug for an accelerometer, when ``result`` carries its unit.
    unit_scale : float, optional
        Divides every plotted value instead (e.g. ``fogbook.units.DEG_PER_H``).
    unit_label : str
        Label of the y axis unit with ``unit_scale``.
    show_ci : bool
        Draw the confidence band.
    show_book : bool
        Draw the book's relative error bounds 1/sqrt(2 (N/n - 1)) (§1.2.3) dotted.
    label : str
        Legend label of the curve.

    Returns
    -------
    matplotlib.figure.Figure
        The figure of ``ax`` (or the new one).

    Raises
    ------
    TypeError
        If ``result`` is not an AllanResult.
    """
    if not isinstance(result, AllanResult):
        raise TypeError(f"result must be an AllanResult, got {type(result).__name__}")
    if ax is None:
        fig, ax = new_figure(figsize=(7, 4.5))
    else:
        fig = ax.figure
    div, ylabel = _scale_for(result, unit_scale, unit_label, unit)
    s = 1.0 / div
    ax.loglog(result.taus, result.adev * s, "o-", ms=3, label=label)
    if show_ci:
        ax.fill_between(result.taus, result.ci_low * s, result.ci_high * s, alpha=0.25,
                        label=f"chi-square {100 * result.confidence:.0f}% CI")
    if show_book:
        lo, hi = result.book_bounds()
        ax.loglog(result.taus, np.maximum(lo, 0) * s, "k:", lw=1, label="book 1/sqrt(2(N/n-1))")
        ax.loglog(result.taus, hi * s, "k:", lw=1)
    if fit is not None:
        names = _ACCEL_NAMES if fit.quantity == "specific force" else _TERM_NAMES
        lo_t, hi_t = fit.tau_range
        tt = np.geomspace(lo_t, hi_t, 200)
        for k, c in fit.coefficients.items():
            if c > 0:
                ax.loglog(tt, np.sqrt(fit.term_avar(k, tt)) * s, "--", lw=1, label=names[k])
        ax.loglog(tt, fit.model_adev(tt) * s, "k-", lw=1.5, label="fitted model")
        full = np.geomspace(result.taus[0], result.taus[-1], 200)
        ax.loglog(full, fit.model_adev(full) * s, "k-", lw=0.6, alpha=0.3)
        ax.axvspan(lo_t, hi_t, color="0.9", zorder=0, label="fitted tau range")
    ax.set_xlabel("cluster time tau (s)")
    ax.set_ylabel(f"Allan deviation {ylabel}".strip())
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def plot_noise_report(report: ImuNoiseReport, *, show_fit: bool = True):
    """One panel per quantity (gyros, accelerometers): every axis's curve, band and fitted model.

    Parameters
    ----------
    report : fogbook.allan.ImuNoiseReport
        The noise report.
    show_fit : bool
        Draw the fitted models.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    TypeError
        If ``report`` is not an ImuNoiseReport.
    """
    if not isinstance(report, ImuNoiseReport):
        raise TypeError(f"report must be an ImuNoiseReport, got {type(report).__name__}")
    groups = {}
    for a in report.axes:
        groups.setdefault(a.quantity, []).append(a)
    fig, axes = new_figure(1, len(groups), squeeze=False, figsize=(5.5 * len(groups), 4.2))
    for ax, (quantity, members) in zip(axes[0], groups.items()):
        shown = _PLOT_UNIT[quantity]
        for i, a in enumerate(members):
            s = UNITS[a.unit] / UNITS[shown]
            r = a.allan
            ax.loglog(r.taus, r.adev * s, "o", ms=3, color=f"C{i}", label=a.name)
            ax.fill_between(r.taus, r.ci_low * s, r.ci_high * s, color=f"C{i}", alpha=0.15)
            if show_fit:
                lo, hi = a.fit.tau_range
                tt = np.geomspace(lo, hi, 100)
                ax.loglog(tt, a.fit.model_adev(tt) * s, "-", color=f"C{i}", lw=1.2)
        ax.set_xlabel("cluster time tau (s)")
        ax.set_ylabel(f"Allan deviation ({shown})")
        ax.set_title("gyros" if quantity == "rate of turn" else "accelerometers")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    return fig


def _decade_label(value: float, _pos=None) -> str:
    """Tick label of a decade as plain text (mathtext labels cost milliseconds per frame)."""
    return f"{value:g}"


class AllanExplorer(Explorer):
    """Sampling-time and record-length sliders over one record's Allan curve (notebook 02).

    ``update(sample_time=..., length_fraction=...)`` averages the record to ``sample_time``
    seconds per sample, keeps its first ``length_fraction``, recomputes the Allan curve with
    its intervals and moves the lines in place; it returns the new :class:`AllanResult`.

    Parameters
    ----------
    rate : (n,) array_like
        The record.
    fs : float
        Its sampling rate (Hz).
    unit : str
        Unit of ``rate`` (plotted in deg/h for a gyro, ug for an accelerometer).
    max_sample_time : float, optional
        Upper end of the sample-time slider (default: record length / 50).

    Raises
    ------
    ValueError
        If ``max_sample_time`` does not exceed one sample interval 1/fs.
    """

    figsize = (8.0, 3.6)
    dpi = 90

    def __init__(self, rate, fs: float, *, unit: str = "rad/s", max_sample_time: float | None = None) -> None:
        self.rate = as_array(rate, "rate", ndim=1, min_len=64)
        self.fs = check_positive(fs, "fs")
        self.unit = unit
        self.full = allan_deviation(self.rate, self.fs, unit=unit)
        self.max_sample_time = (check_positive(max_sample_time, "max_sample_time") if max_sample_time
                                else self.rate.size / self.fs / 50)
        if self.max_sample_time <= 1.0 / self.fs:
            raise ValueError("max_sample_time must exceed one sample interval 1/fs")
        self.scale = UNITS[unit] / UNITS[_PLOT_UNIT[self.full.quantity]]
        super().__init__()

    def sliders(self) -> dict[str, SliderSpec]:
        return {
            # one step doubles the averaging: every step changes the curve (a tenth of a decade did not
            # change the whole number of samples averaged at the low end)
            "sample_time": SliderSpec(1.0 / self.fs, 1.0 / self.fs, self.max_sample_time, log=True,
                                      step=math.log10(2.0), label="sample time (s)", continuous_update=False),
            "length_fraction": SliderSpec(1.0, 0.05, 1.0, step=0.05, label="record fraction",
                                          fmt=".2f", continuous_update=False),
        }

    def build(self, fig) -> None:
        ax = fig.subplots()
        s, full = self.scale, self.full
        ax.loglog(full.taus, full.adev * s, color="0.7", lw=1, label="full record, native rate")
        (self._adev,) = ax.loglog(full.taus, full.adev * s, "o-", ms=3, label="Allan deviation")
        (self._low,) = ax.loglog(full.taus, full.ci_low * s, "C0:", lw=1, label="68% CI")
        (self._high,) = ax.loglog(full.taus, full.ci_high * s, "C0:", lw=1)
        loglog_grid(ax, minor=False)
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(LogLocator(base=10.0, numticks=8))
            axis.set_major_formatter(FuncFormatter(_decade_label))
            axis.set_minor_locator(NullLocator())
            axis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("cluster time τ (s)")
        ax.set_ylabel(f"Allan deviation ({_PLOT_UNIT[full.quantity]})")
        ax.legend(fontsize=8, loc="lower left")
        ax.set_xlim(full.taus[0] / 1.5, full.taus[-1] * 1.5)
        ax.set_ylim(full.ci_low.min() * s / 3, full.ci_high.max() * s * 3)
        self._ax = ax
        self._title = fig.suptitle(" ", fontsize=9)   # a figure text: blitted like the lines

    def update(self, *, sample_time: float, length_fraction: float) -> AllanResult:
        """Recompute for the averaged, truncated record and move the lines.

        Parameters
        ----------
        sample_time : float
            Seconds per averaged sample.
        length_fraction : float
            Fraction of the record kept (from its start).

        Returns
        -------
        fogbook.allan.AllanResult
            The new Allan curve.

        Raises
        ------
        ValueError
            If fewer than 3 samples remain.
        """
        sample_time = check_positive(sample_time, "sample_time")
        length_fraction = check_in_range(length_fraction, "length_fraction", 0.0, 1.0)
        k = max(int(round(sample_time * self.fs)), 1)
        n = int(self.rate.size * length_fraction) // k * k
        if n < 3 * k:
            raise ValueError("length_fraction too small for this sample_time: fewer than 3 samples remain")
        r = self.rate[:n].reshape(-1, k).mean(axis=1)
        res = allan_deviation(r, self.fs / k, unit=self.unit)
        s = self.scale
        self._adev.set_data(res.taus, res.adev * s)
        self._low.set_data(res.taus, res.ci_low * s)
        self._high.set_data(res.taus, res.ci_high * s)
        self._title.set_text(f"sample time {k / self.fs:g} s, record {n / self.fs:.0f} s, {res.taus.size} taus")
        return res

    def describe(self, result: AllanResult) -> str:
        """The title's line (sample time, record length, number of taus): the live widget shows it as text.

        Parameters
        ----------
        result : fogbook.allan.AllanResult
            What :meth:`update` returned.

        Returns
        -------
        str
            The line.
        """
        return self._title.get_text()

    def caption_artists(self) -> list:
        return [self._title]

    def dynamic_artists(self) -> list:
        """The axis limits are fixed in build(): every frame is blitted.

        Returns
        -------
        list
            The curve, its confidence limits and the title.
        """
        return [self._adev, self._low, self._high, self._title]


def allan_explorer(rate, fs: float, *, unit: str = "rad/s", max_sample_time: float | None = None) -> AllanExplorer:
    """Build an :class:`AllanExplorer`; ``.widget()`` gives the sliders and the figure.

    Parameters
    ----------
    rate : (n,) array_like
        The record.
    fs : float
        Its sampling rate (Hz).
    unit : str
        Unit of ``rate``.
    max_sample_time : float, optional
        Upper end of the sample-time slider.

    Returns
    -------
    AllanExplorer
        The explorer.
    """
    return AllanExplorer(rate, fs, unit=unit, max_sample_time=max_sample_time)
