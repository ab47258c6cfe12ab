"""Plotting helpers shared by the library and the notebooks.

Every fogbook plotting function builds its figure with :func:`new_figure` and
returns the :class:`matplotlib.figure.Figure`; nothing here calls ``plt.show()``
(the notebook's inline backend displays figures at the end of a cell, and a
headless run saves them).

Data stay in SI inside fogbook. To show an SI axis in a datasheet unit without
converting the data, attach a unit axis::

    fig, ax = new_figure()
    ax.plot(t, yaw_error)            # yaw_error in rad
    deg_axis(ax, "y")                # ticks at round degree values, labelled in deg
    arcsec_axis(ax, "y", label="yaw error")

The tick positions are chosen in the displayed unit (so they fall on round numbers
of degrees or arc-seconds), then mapped back to the SI data coordinates:
``tick_SI = tick_unit * factor(unit)`` with the factors of :mod:`fogbook.units`.

Chinese text in figures (the Chinese edition's labels, bilingual titles, glossary terms) is drawn
with the CJK font that comes with fogbook, ``fonts/FogbookNotoSansSC-Regular.otf`` (a subset of Noto
Sans CJK SC, SIL Open Font License, ``fonts/OFL.txt``; ``tools/make_cjk_font.py`` makes it):
:func:`cjk_font` registers it with matplotlib and :func:`set_style` puts it after DejaVu Sans in the
font fallback list, so no system font is needed. Only if that file were missing (a broken install)
does :func:`cjk_font` look for a machine CJK font, and without one :func:`zh` turns the Chinese into a
readable transliteration (pinyin, through the ``anyascii`` package) rather than boxes.
"""
from __future__ import annotations

import dataclasses
import re
from functools import lru_cache
from pathlib import Path
from typing import Any

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np
from anyascii import anyascii
from matplotlib import font_manager, ft2font
from matplotlib.figure import Figure
from matplotlib.text import Text
from matplotlib.ticker import FuncFormatter, Locator, LogLocator, MaxNLocator, NullFormatter, ScalarFormatter

from ..units import UNITS
from ..validate import check_choice, check_int
from .labels import localize

__all__ = [
    "STYLE",
    "CJK_FONT_FILE",
    "CJK_FONT_FAMILY",
    "CJK_FONTS",
    "cjk_font",
    "zh",
    "set_style",
    "cjk_fallback",
    "EditionFigure",
    "new_figure",
    "loglog_grid",
    "compact_ticks",
    "unit_formatter",
    "deg_formatter",
    "arcsec_formatter",
    "unit_axis",
    "deg_axis",
    "arcsec_axis",
]

#: rcParams applied by :func:`set_style` (PNG-friendly sizes, light grids, constrained layout).
STYLE: dict[str, Any] = {
    "figure.figsize": (7.0, 4.0),
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "figure.constrained_layout.use": True,
    "axes.grid": True,
    "axes.grid.which": "major",
    "grid.alpha": 0.4,
    "grid.linestyle": "-",
    "axes.titlesize": "medium",
    "axes.labelsize": "medium",
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 10.0,
    "legend.fontsize": "small",
    "legend.framealpha": 0.8,
    "lines.linewidth": 1.4,
    "image.cmap": "viridis",
}


#: the CJK font that comes with fogbook (subset of Noto Sans CJK SC Regular; OFL, fonts/OFL.txt)
CJK_FONT_FILE = Path(__file__).with_name("fonts") / "FogbookNotoSansSC-Regular.otf"
#: its family name (renamed from Noto Sans CJK SC, so it is never confused with a system copy)
CJK_FONT_FAMILY = "Fogbook Noto Sans SC"
#: machine CJK font families tried in order when the packaged file is missing (first found wins)
CJK_FONTS = ("Noto Sans CJK SC", "Noto Sans CJK JP", "Source Han Sans SC", "Source Han Sans CN",
             "WenQuanYi Zen Hei", "WenQuanYi Micro Hei", "Microsoft YaHei", "SimHei", "PingFang SC",
             "Heiti SC", "Arial Unicode MS")
_CJK_FILE = re.compile(r"(notosanscjk|sourcehansans|wqy|msyh|simhei|pingfang|heiti|arialuni)", re.I)
_CJK_RUN = re.compile(r"[\u3000-\u303f\u3400-\u9fff\uff00-\uffef]+")


def _register_packaged_font() -> None:
    """Register :data:`CJK_FONT_FILE` with matplotlib, as its regular face and as its bold one.

    The packaged subset has one weight (Regular, to keep the install small): bold Chinese text (titles) is
    drawn in it. Listing the same file as the bold face says so to matplotlib, which would otherwise warn
    "Failed to find font weight bold" at every bold text and use the regular face anyway.
    """
    regular = font_manager.ttfFontProperty(ft2font.FT2Font(str(CJK_FONT_FILE)))
    font_manager.fontManager.ttflist.append(dataclasses.replace(regular, weight=700))
    font_manager.fontManager.addfont(str(CJK_FONT_FILE))      # the regular face; clears the font cache


@lru_cache(maxsize=1)
def cjk_font() -> str | None:
    """The name of the CJK font matplotlib uses: the packaged one (:data:`CJK_FONT_FAMILY`), or None.

    The packaged file is registered with matplotlib's font manager on the first call. Only when it is
    missing are the machine's fonts tried (:data:`CJK_FONTS`; fonts installed after matplotlib built its
    font cache are found too: the system font folders are scanned for the usual CJK font files).
    """
    if CJK_FONT_FILE.is_file():
        _register_packaged_font()
        return CJK_FONT_FAMILY
    known = {f.name for f in font_manager.fontManager.ttflist}
    found = next((name for name in CJK_FONTS if name in known), None)
    if found is None:
        for path in font_manager.findSystemFonts():
            if _CJK_FILE.search(path.replace("-", "").replace("_", "")):
                try:
                    font_manager.fontManager.addfont(path)
                except (OSError, RuntimeError, ValueError):
                    continue
        known = {f.name for f in font_manager.fontManager.ttflist}
        found = next((name for name in CJK_FONTS if name in known), None)
    return found


def zh(text: str) -> str:
    """``text`` as it can be drawn here: unchanged with a CJK font, else transliterated (no boxes).

    Parameters
    ----------
    text : str
        The text.

    Returns
    -------
    str
        The text to draw.

    Raises
    ------
    TypeError
        If ``text`` is not a string.
    """
    if not isinstance(text, str):
        raise TypeError(f"text must be a string, got {type(text).__name__}")
    if cjk_font() is not None or not _CJK_RUN.search(text):
        return text
    return _CJK_RUN.sub(lambda m: " " + anyascii(m.group(0)) + " ", text).replace("  ", " ").strip()


def set_style(**overrides: Any) -> None:
    """Apply fogbook's figure style to matplotlib's rcParams.

    Call once at the top of a notebook, after ``%matplotlib inline``. Keyword
    arguments override single rcParams, with dots written as double underscores
    (``set_style(figure__dpi=120)``) or passed with ``**{"figure.dpi": 120}``.

    Parameters
    ----------
    **overrides
        rcParams to override, dots written as double underscores.

    Raises
    ------
    ValueError
        If an override names an unknown rcParam.
    """
    rc = dict(STYLE)
    cjk = cjk_font()
    if cjk is not None:        # per-glyph fallback: Latin from DejaVu Sans, Chinese from the CJK font
        rc["font.family"] = ["DejaVu Sans", cjk, "sans-serif"]   # concrete names: generic ones do not fall back
    for key, value in overrides.items():
        rc[key.replace("__", ".")] = value
    unknown = [k for k in rc if k not in mpl.rcParams]
    if unknown:
        raise ValueError(f"overrides names unknown rcParams: {', '.join(unknown)}")
    mpl.rcParams.update(rc)


def cjk_fallback(fig: Figure) -> Figure:
    """Give every text of ``fig`` that holds Chinese the font list [its own font, the CJK font].

    Its Latin stays in the figure's font and its Chinese is drawn (per glyph) from :func:`cjk_font` — also when
    :func:`set_style` was never called (a generic family such as "sans-serif" does not fall back glyph by glyph).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``.
    """
    cjk = cjk_font()
    if cjk is None:
        return fig
    for artist in fig.findobj(Text):
        if _CJK_RUN.search(artist.get_text()) and cjk not in artist.get_fontfamily():
            own = font_manager.get_font(font_manager.findfont(artist.get_fontproperties())).family_name
            artist.set_fontfamily([own, cjk])
    return fig


class EditionFigure(Figure):
    """A matplotlib ``Figure`` drawn in the edition's language (:func:`fogbook.viz.labels.localize`) with
    the CJK font behind every Chinese text (:func:`cjk_fallback`), before each draw."""

    def draw(self, renderer) -> None:
        cjk_fallback(localize(self))
        super().draw(renderer)


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize=None, title: str | None = None,
               squeeze: bool = True, **kw: Any):
    """Create a figure with a grid of axes.

    The figure is made with ``matplotlib.pyplot`` so that the notebook's inline backend shows it once at the
    end of the cell; call ``plt.close(fig)`` when a loop makes many figures.

    Parameters
    ----------
    nrows, ncols : int
        Grid of axes (both >= 1).
    figsize : (float, float), optional
        Figure size in inches; default scales the style's size with the grid.
    title : str, optional
        Figure super-title.
    squeeze : bool
        As in ``plt.subplots``: a single Axes is returned unwrapped.
    **kw
        Passed to ``plt.subplots`` (``sharex``, ``sharey``, ``gridspec_kw``,
        ``subplot_kw={"projection": "3d"}``, ...).

    Returns
    -------
    fig : matplotlib.figure.Figure
        The figure.
    axes : matplotlib.axes.Axes or numpy.ndarray of Axes
        Its axes.
    """
    nrows = check_int(nrows, "nrows", minimum=1)
    ncols = check_int(ncols, "ncols", minimum=1)
    if figsize is None:
        w, h = plt.rcParams["figure.figsize"]
        figsize = (w * min(ncols, 2) * (0.75 if ncols > 1 else 1.0),
                   h * min(nrows, 3) * (0.75 if nrows > 1 else 1.0))
    kw.setdefault("layout", "constrained")
    kw.setdefault("FigureClass", EditionFigure)    # drawn in the edition's language (viz.labels)
    fig, axes = plt.subplots(nrows, ncols, figsize=figsize, squeeze=squeeze, **kw)
    if title:
        fig.suptitle(title)
    return fig, axes


def loglog_grid(ax, *, set_scale: bool = True, minor: bool = True):
    """Dress ``ax`` as a log-log plot (Allan deviation, PSD): log axes, major and minor grids.

    Major grid lines are solid, minor ones dotted, so decades stay readable.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    set_scale : bool
        Set both scales to log (False leaves them as they are).
    minor : bool
        Draw the minor grid.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    if set_scale:
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.grid(True, which="major", linestyle="-", alpha=0.45)
    if minor:
        ax.minorticks_on()
        ax.grid(True, which="minor", linestyle=":", alpha=0.3)
    else:
        ax.grid(False, which="minor")
    return ax


def compact_ticks(axis, *, lo_exp: int = -2, hi_exp: int = 4):
    """Tick labels of at most five characters on a linear y ``axis`` whose range follows a slider.

    Ticks fall on 1, 2 or 5 times a power of ten. When the ticks' order of magnitude is <= ``lo_exp``
    or >= ``hi_exp`` the labels are mantissas with one multiplier ("1e-3"), so a range of 0.0005 reads
    "-5 ... 5" and not "-0.0005": the labels never grow wider than the layout made room for, and a
    slider frame never has to lay the figure out again. The multiplier is drawn just inside the axes'
    top-left corner, where the frozen layout always has room for it.

    Parameters
    ----------
    axis : matplotlib.axis.YAxis
        The y axis (``ax.yaxis``).
    lo_exp, hi_exp : int
        Orders of magnitude at and beyond which a multiplier is used.

    Returns
    -------
    matplotlib.ticker.Formatter
        The formatter set on ``axis``.

    Raises
    ------
    ValueError
        For an x axis or ``lo_exp >= hi_exp``.
    """
    if getattr(axis, "axis_name", None) != "y":
        raise ValueError(f"compact_ticks needs a y axis (ax.yaxis), got {axis!r}")
    if not lo_exp < hi_exp:
        raise ValueError(f"compact_ticks needs lo_exp < hi_exp, got {lo_exp}, {hi_exp}")
    formatter = ScalarFormatter(useOffset=False)
    formatter.set_powerlimits((lo_exp, hi_exp))
    axis.set_major_formatter(formatter)
    axis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 5, 10]))   # no 2.5 steps: "-0.075" needs 6 characters
    offset = axis.get_offset_text()
    offset.set_x(0.01)
    offset.set_verticalalignment("top")
    offset.set_fontsize("small")
    return formatter


def _unit_factor(unit: str) -> float:
    if not isinstance(unit, str):
        raise TypeError(f"unit must be a unit string such as 'deg', got {type(unit).__name__}")
    check_choice(unit, "unit", tuple(UNITS))
    return UNITS[unit]


def unit_formatter(unit: str, fmt: str | None = None):
    """Tick formatter showing SI data in ``unit``: label = format(value_SI / factor(unit)).

    Parameters
    ----------
    unit : str
        A :mod:`fogbook.units` unit string.
    fmt : str, optional
        ``str.format`` spec such as ``"{:.1f}"``; default ``"{:g}"``.

    Returns
    -------
    matplotlib.ticker.FuncFormatter
        The formatter.
    """
    factor = _unit_factor(unit)
    pattern = fmt or "{:g}"

    def _format(x, pos=None):
        v = x / factor
        v = round(v, 12) + 0.0  # kill rounding noise and negative zero
        return pattern.format(v)

    return FuncFormatter(_format)


def deg_formatter(fmt: str | None = None):
    """Formatter showing radian data in degrees (see :func:`unit_formatter`).

    Parameters
    ----------
    fmt : str, optional
        ``str.format`` spec such as ``"{:.1f}"``; default ``"{:g}"``.

    Returns
    -------
    matplotlib.ticker.FuncFormatter
        The formatter.
    """
    return unit_formatter("deg", fmt)


def arcsec_formatter(fmt: str | None = None):
    """Formatter showing radian data in arc-seconds (see :func:`unit_formatter`).

    Parameters
    ----------
    fmt : str, optional
        ``str.format`` spec such as ``"{:.1f}"``; default ``"{:g}"``.

    Returns
    -------
    matplotlib.ticker.FuncFormatter
        The formatter.
    """
    return unit_formatter("arcsec", fmt)


def _scaled_locator(base, factor: float):
    """Locator choosing ticks with ``base`` in display units, returned in SI data units."""
    class _ScaledLocator(Locator):
        def set_axis(self, axis):
            super().set_axis(axis)
            base.set_axis(axis)

        def __call__(self):
            vmin, vmax = self.axis.get_view_interval()
            return self.tick_values(vmin, vmax)

        def tick_values(self, vmin, vmax):
            return np.asarray(base.tick_values(vmin / factor, vmax / factor)) * factor

        def view_limits(self, vmin, vmax):
            lo, hi = base.view_limits(vmin / factor, vmax / factor)
            return lo * factor, hi * factor

    return _ScaledLocator()


def unit_axis(ax, which: str = "y", unit: str = "deg", *, label: str | None = None,
              fmt: str | None = None, nbins: int | str = "auto"):
    """Show the SI data of one axis of ``ax`` in ``unit`` (ticks on round values of that unit).

    Works on linear and log axes (call after setting the scale).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    which : {"x", "y"}
        Axis to convert.
    unit : str
        A :mod:`fogbook.units` unit string ("deg", "arcsec", "deg/h", ...).
    label : str, optional
        Axis label; the unit is appended in brackets.
    fmt : str, optional
        ``str.format`` spec for the tick labels.
    nbins : int or "auto"
        Target number of intervals for linear axes.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    check_choice(which, "which", ("x", "y"))
    factor = _unit_factor(unit)
    axis = ax.xaxis if which == "x" else ax.yaxis
    if axis.get_scale() == "log":
        major = _scaled_locator(LogLocator(base=10.0), factor)
        minor = _scaled_locator(LogLocator(base=10.0, subs="auto"), factor)
        axis.set_minor_locator(minor)
        axis.set_minor_formatter(NullFormatter())
    else:
        major = _scaled_locator(MaxNLocator(nbins=nbins, steps=[1, 2, 2.5, 5, 10]), factor)
    axis.set_major_locator(major)
    axis.set_major_formatter(unit_formatter(unit, fmt))
    if label is not None:
        axis.set_label_text(f"{label} [{unit}]")
    return ax


def deg_axis(ax, which: str = "y", *, label: str | None = None, fmt: str | None = None):
    """Show radian data of ``ax``'s ``which`` axis in degrees (see :func:`unit_axis`).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    which : {"x", "y"}
        Axis to convert.
    label : str, optional
        Axis label; the unit is appended in brackets.
    fmt : str, optional
        ``str.format`` spec for the tick labels.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    return unit_axis(ax, which, "deg", label=label, fmt=fmt)


def arcsec_axis(ax, which: str = "y", *, label: str | None = None, fmt: str | None = None):
    """Show radian data of ``ax``'s ``which`` axis in arc-seconds (see :func:`unit_axis`).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    which : {"x", "y"}
        Axis to convert.
    label : str, optional
        Axis label; the unit is appended in brackets.
    fmt : str, optional
        ``str.format`` spec for the tick labels.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    return unit_axis(ax, which, "arcsec", label=label, fmt=fmt)
