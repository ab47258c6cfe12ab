"""One pattern for every slider explorer in fogbook.

An explorer is a figure, a few sliders, and a pure update function:

* :meth:`Explorer.update` takes the slider values as keyword arguments, recomputes the
  model, moves the existing artists in place (``set_data``, ``set_text`` …) and returns a
  small result object. It never draws, so it is tested in plain pytest with no kernel.
* :meth:`Explorer.widget` returns an ipywidgets box: the sliders, an ``Image`` widget holding
  the figure, and an optional text area. A slider change calls :meth:`update` and pushes one
  PNG of the figure into the image (one Agg draw, fast PNG encoding — no second "tight bbox"
  pass as ``display(fig)`` makes). Drags are debounced by the sliders' own
  ``continuous_update`` setting of each :class:`SliderSpec`.
* :meth:`Explorer.static_figure` returns the figure at the default values, for the static
  cell beside the widget so exported HTML reads well. Show it *before* the widget when one explorer
  serves both: the static figure carries the captions (below), and showing it after the widget would
  make the student's first slider move lay the figure out again.
* One redraw path for all: :meth:`Explorer.draw`. An explorer that lists the artists its update
  moves (:meth:`Explorer.dynamic_artists`) is blitted — the axes, grids and labels are drawn once per
  set of axis limits and kept as pixels, each frame restores them and draws only the moving artists
  (the same picture as a full draw, in a fraction of the time); one that lists none is redrawn
  whole. The layout is computed once and frozen; when a later frame's tick labels would be clipped
  at the figure edge (a wider y range, say) the layout is computed again once.
* Text that changes with every move (a title carrying the slider values, a panel of numbers) costs
  more to rasterise than the curves. An explorer lists such artists in :meth:`Explorer.caption_artists`;
  the live widget hides them and shows :meth:`Explorer.describe` as HTML under the image instead,
  the static figure keeps them.
* Axis limits that follow the data are chosen by :func:`sticky_log_limits` / :func:`sticky_span`:
  they move only when the data leave them or shrink well inside them, so most frames are blitted.
* :meth:`Explorer.warm_up` (called once by :meth:`Explorer.widget`) computes ahead what a slider
  move would otherwise compute on the spot (for instance one simulation per slider position).
* Frames are encoded by :func:`encode_png` (PNG "up" filter, zlib level 1: faster than Pillow's
  encoder at the same size).

The figure is a :class:`matplotlib.figure.Figure` with an Agg canvas, never registered with
``pyplot``: a later ``plt.show()`` cannot print it a second time.

Subclass contract::

    class MyExplorer(Explorer):
        def sliders(self):             # name -> SliderSpec, in display order
            return {"arw": SliderSpec(1e-3, 1e-4, 1e-1, log=True, label="N (°/√h)")}
        def build(self, fig):          # create axes and artists once
            ...
        def update(self, *, arw):      # recompute, move artists, return a result
            ...
"""
from __future__ import annotations

import math
import struct
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.layout_engine import PlaceHolderLayoutEngine

from .._extras import require_modules
from .labels import localize, translate
from .style import EditionFigure, cjk_fallback

__all__ = ["SliderSpec", "Explorer", "encode_png", "sticky_log_limits", "sticky_span", "widgets"]


def widgets():
    """The ``ipywidgets`` module, imported when the first slider is built.

    It is part of the ``notebooks`` extra: without it the explorers' figures (``static_figure``, ``update``)
    still work.

    Returns
    -------
    module
        ``ipywidgets``.

    Raises
    ------
    fogbook._extras.MissingExtraError
        An ``ImportError`` naming the extra, when ipywidgets is not installed.
    """
    require_modules("notebooks", "a slider (an explorer's widget())", "ipywidgets")
    import ipywidgets  # lazy: the `notebooks` extra; figures (and `fogbook analyse`) work without it
    return ipywidgets

_PNG_COMPRESSION = 1   # zlib level of slider frames (level 6 costs ~20 ms per frame, for ~10 % fewer bytes)


def _png_chunk(tag: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)


def encode_png(rgba) -> bytes:
    """PNG bytes (8-bit RGB) of an (h, w, 4) uint8 RGBA buffer such as ``canvas.buffer_rgba()``; alpha dropped.

    Every row is stored with PNG filter 2 ("up": each byte minus the byte above it, modulo 256, as
    numpy's uint8 subtraction gives), then deflated at zlib level 1. For a plot (flat backgrounds,
    thin lines) this compresses as well as Pillow's adaptive filters at ~2.5x the speed.

    Parameters
    ----------
    rgba : (h, w, 4) uint8 array_like
        The pixels.

    Returns
    -------
    bytes
        The PNG file.

    Raises
    ------
    ValueError
        If ``rgba`` is not an (h, w, 4) uint8 array.
    """
    a = np.asarray(rgba)
    if a.ndim != 3 or a.shape[2] != 4 or a.dtype != np.uint8:
        raise ValueError(f"rgba must be an (h, w, 4) uint8 array, got shape {a.shape} dtype {a.dtype}")
    h, width = a.shape[:2]
    raw = np.empty((h, 1 + 3 * width), np.uint8)
    raw[:, 0] = 2
    pixels = raw[:, 1:].reshape(h, width, 3)        # a view: the RGB bytes are written in place, no copies
    pixels[0] = a[0, :, :3]
    np.subtract(a[1:, :, :3], a[:-1, :, :3], out=pixels[1:])
    header = struct.pack(">IIBBBBB", width, h, 8, 2, 0, 0, 0)          # 8-bit truecolour, no interlace
    return (b"\x89PNG\r\n\x1a\n" + _png_chunk(b"IHDR", header)
            + _png_chunk(b"IDAT", zlib.compress(raw, _PNG_COMPRESSION)) + _png_chunk(b"IEND", b""))


def sticky_log_limits(current: tuple[float, float], lo: float, hi: float, *, margin: float = 1.0) -> tuple[float, float]:
    """Whole-decade log-axis limits for data in [lo, hi] (> 0) that change as seldom as possible.

    ``current`` is kept while it holds the data and is no more than ``2 margin + 2`` decades wider than
    them; otherwise the data range is widened by ``margin`` decades each side and rounded out to whole
    decades. A slider that scales the curves therefore redraws the axes once every ~``margin`` decades,
    not at every step.

    Parameters
    ----------
    current : (float, float)
        The axis limits now.
    lo, hi : float
        The data range, 0 < lo <= hi < inf.
    margin : float
        Decades of margin, finite and >= 0.

    Returns
    -------
    (float, float)
        The new limits.

    Raises
    ------
    ValueError
        For a bad data range, margin or ``current``.
    """
    if not (lo > 0 and hi >= lo and math.isfinite(hi)):
        raise ValueError(f"sticky_log_limits needs 0 < lo <= hi < inf, got lo={lo}, hi={hi}")
    if not (math.isfinite(margin) and margin >= 0):
        raise ValueError(f"sticky_log_limits needs a finite margin >= 0 (decades), got {margin}")
    if len(current) != 2:
        raise ValueError(f"current must be the axis limits (lo, hi), got {current!r}")
    d0, d1 = math.log10(lo), math.log10(hi)
    c0, c1 = (math.log10(c) if c > 0 else -math.inf for c in current)
    if c0 <= d0 and d1 <= c1 and (c1 - c0) - (d1 - d0) <= 2 * margin + 2:
        return current
    return 10.0 ** math.floor(d0 - margin), 10.0 ** math.ceil(d1 + margin)


def sticky_span(current: float, peak: float, *, shrink: float = 5.0) -> float:
    """Half-height of a symmetric linear axis for data of magnitude ``peak``.

    ``current`` while ``current / shrink <= peak <= current``, else the 1-2-5 step at or above 1.5 ``peak``.

    Parameters
    ----------
    current : float
        The half-height now.
    peak : float
        The data's largest magnitude, finite and >= 0.
    shrink : float
        How far the data may fall below ``current`` before it shrinks, finite and > 1.

    Returns
    -------
    float
        The new half-height.

    Raises
    ------
    ValueError
        For a bad ``peak`` or ``shrink``.
    """
    if not (math.isfinite(peak) and peak >= 0):
        raise ValueError(f"sticky_span needs a finite peak >= 0, got {peak}")
    if not (math.isfinite(shrink) and shrink > 1):
        raise ValueError(f"sticky_span needs a finite shrink > 1, got {shrink}")
    if current > 0 and current / shrink <= peak <= current:
        return current
    value = max(1.5 * peak, 1e-12)
    e = math.floor(math.log10(value))
    m = value / 10.0**e
    return next(c for c in (1.0, 2.0, 5.0, 10.0) if c >= m - 1e-12) * 10.0**e


@dataclass(frozen=True)
class SliderSpec:
    """One slider: default ``value``, range ``[lo, hi]``, ``log`` scale or linear ``step``.

    Attributes
    ----------
    value : float
        The default value.
    lo, hi : float
        The range.
    log : bool
        Log scale (needs lo > 0).
    step : float or None
        Step of a linear slider.
    label : str
        Text shown beside it (units included).
    fmt : str
        The value readout, a ``str.format`` spec such as ``".3g"``.
    continuous_update : bool
        False updates on release only.

    Raises
    ------
    ValueError
        If value, lo or hi is not finite, lo >= hi, the value is outside the range, or a log slider has lo <= 0.
    """

    value: float
    lo: float
    hi: float
    log: bool = False
    step: float | None = None
    label: str = ""
    fmt: str = ".3g"
    continuous_update: bool = True

    def __post_init__(self) -> None:
        for name in ("value", "lo", "hi"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"SliderSpec.{name} must be a finite number, got {v!r}")
        if not self.lo < self.hi:
            raise ValueError(f"SliderSpec needs lo < hi, got lo={self.lo}, hi={self.hi}")
        if not self.lo <= self.value <= self.hi:
            raise ValueError(f"SliderSpec.value {self.value} is outside [{self.lo}, {self.hi}]")
        if self.log and self.lo <= 0:
            raise ValueError(f"a log SliderSpec needs lo > 0, got {self.lo}")

    def make(self, name: str):
        """The ipywidgets slider for this spec (label wide enough for its text).

        Parameters
        ----------
        name : str
            The parameter the slider sets.

        Returns
        -------
        ipywidgets.FloatSlider or ipywidgets.FloatLogSlider
            The slider.
        """
        w = widgets()
        label = translate(self.label or name)     # the edition's language (viz.labels)
        # the label is shown in full (description_width "initial"), and the track keeps ~240 px beside it
        width = 240 + 7 * len(label) + 60
        common = dict(description=label, continuous_update=self.continuous_update,
                      readout_format=self.fmt, style={"description_width": "initial"},
                      layout=w.Layout(width=f"{width}px", max_width="100%"))
        if self.log:
            lo, hi = math.log10(self.lo), math.log10(self.hi)
            step = self.step or (hi - lo) / 200
            return w.FloatLogSlider(value=self.value, base=10, min=lo, max=hi, step=step, **common)
        step = self.step or (self.hi - self.lo) / 200
        return w.FloatSlider(value=self.value, min=self.lo, max=self.hi, step=step, **common)


class Explorer:
    """Base class of fogbook's explorers (see the module docstring for the contract)."""

    #: figure size (inches) and dpi of the live figure; modest sizes keep a blitted frame near 10 ms
    figsize: tuple[float, float] = (8.0, 3.6)
    dpi: int = 90

    def __init__(self) -> None:
        self.fig = EditionFigure(figsize=self.figsize, dpi=self.dpi, layout="constrained")
        FigureCanvasAgg(self.fig)
        self._background: tuple | None = None
        self.build(self.fig)
        # a subclass that places its axes by hand switches the engine off in build(); keep that
        self._auto_layout = not isinstance(self.fig.get_layout_engine(), PlaceHolderLayoutEngine)
        self.result = self.update(**self.defaults())
        if self._auto_layout:
            self._relayout()

    # --- the subclass's part -------------------------------------------------------------
    def sliders(self) -> dict[str, SliderSpec]:
        """Slider specs by parameter name, in display order."""
        raise NotImplementedError

    def build(self, fig) -> None:
        """Create the axes and artists once.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The explorer's figure.
        """
        raise NotImplementedError

    def update(self, **params: Any) -> Any:
        """Recompute for ``params``, move the artists in place, return a result (no drawing).

        Parameters
        ----------
        **params
            One value per slider name.

        Returns
        -------
        object
            What the explorer computed (shown by :meth:`describe`).
        """
        raise NotImplementedError

    def describe(self, result: Any) -> str:
        """Text shown under the figure (default: ``str(result)``; return "" for none).

        Parameters
        ----------
        result : object
            What :meth:`update` returned.

        Returns
        -------
        str
            The text.
        """
        return str(result) if result is not None else ""

    def dynamic_artists(self) -> list:
        """The artists :meth:`update` changes, drawn over a cached background.

        List only artists whose change never moves an axis limit or tick.

        Returns
        -------
        list
            The artists (default: none, so every frame is a full draw).
        """
        return []

    def caption_artists(self) -> list:
        """Texts that repeat :meth:`describe` inside the figure.

        The live widget hides them and shows the description as HTML; :meth:`static_figure` shows them.

        Returns
        -------
        list
            The texts (default: none).
        """
        return []

    def warm_up(self) -> None:
        """Compute ahead what slider moves need (called once by :meth:`widget`; default: nothing)."""

    # --- shared machinery ----------------------------------------------------------------
    def defaults(self) -> dict[str, float]:
        """The default slider values.

        Returns
        -------
        dict of str to float
            Slider name → its default.
        """
        return {name: spec.value for name, spec in self.sliders().items()}

    def _relayout(self) -> None:
        """Run the layout engine once on the current content, then freeze it (frames skip the engine)."""
        self.fig.set_layout_engine("constrained")
        self.fig.canvas.draw()
        self.fig.set_layout_engine("none")
        self._laid_out_widths = self._label_widths()
        self._background = None

    def _label_widths(self) -> tuple:
        """Longest tick label per axis of each axes: the layout can only be outgrown when one grows."""
        return tuple((max((len(t.get_text()) for t in ax.get_xticklabels()), default=0),
                      max((len(t.get_text()) for t in ax.get_yticklabels()), default=0)) for ax in self.fig.axes)

    def _clipped(self, renderer) -> bool:
        """True when an axes' labels or ticks reach past the figure edge (checked on full draws, and only
        when a tick label got longer than any checked before: the extent check costs a layout pass)."""
        widths = self._label_widths()
        before = getattr(self, "_laid_out_widths", None)
        if before is not None and len(before) == len(widths) and all(
                n <= o for new, old in zip(widths, before) for n, o in zip(new, old)):
            return False          # no label longer than at the last check: nothing can reach further out
        self._laid_out_widths = widths if before is None or len(before) != len(widths) else tuple(
            tuple(max(n, o) for n, o in zip(new, old)) for new, old in zip(widths, before))
        W, H = self.fig.bbox.width, self.fig.bbox.height
        for ax in self.fig.axes:
            box = ax.get_tightbbox(renderer)
            if box is not None and (box.x0 < -0.5 or box.y0 < -0.5 or box.x1 > W + 0.5 or box.y1 > H + 0.5):
                return True
        return False

    def _show_captions(self, visible: bool) -> None:
        """Show or hide :meth:`caption_artists`; lay the figure out again when that changes anything."""
        captions = self.caption_artists()
        if all(a.get_visible() == visible for a in captions):
            return
        for a in captions:
            a.set_visible(visible)
        if self._auto_layout:
            self._relayout()
        self._background = None

    def _key(self) -> tuple:
        """What the cached background depends on: the figure size and every axes' limits and position."""
        return (tuple(self.fig.bbox.bounds),
                tuple((ax.get_xlim(), ax.get_ylim(), tuple(ax.get_position().bounds)) for ax in self.fig.axes))

    def draw(self) -> None:
        """Render the current state into the figure's Agg buffer (see the module docstring)."""
        if not isinstance(self.fig.get_layout_engine(), PlaceHolderLayoutEngine):
            self.fig.set_layout_engine("none")      # savefig / inline display re-install the rc engine
        cjk_fallback(localize(self.fig))    # texts an update() set: the edition's language, drawable
        canvas = self.fig.canvas
        dynamic = [a for a in self.dynamic_artists() if a.get_visible()]
        if not (dynamic and self._background is not None and self._background[0] == self._key()):
            for artist in dynamic:
                artist.set_visible(False)
            try:
                canvas.draw()
                if self._auto_layout and self._clipped(canvas.get_renderer()):
                    self._relayout()        # its draw ran the layout first: the buffer is the new picture
            finally:
                for artist in dynamic:
                    artist.set_visible(True)
            if not dynamic:
                return
            self._background = (self._key(), canvas.copy_from_bbox(self.fig.bbox))
        else:
            canvas.restore_region(self._background[1])
        renderer = canvas.get_renderer()
        for artist in dynamic:
            artist.draw(renderer)

    def render_png(self) -> bytes:
        """Draw the figure once (:meth:`draw`) and return it as PNG bytes (what a slider move displays).

        Returns
        -------
        bytes
            The PNG.
        """
        self.draw()
        return encode_png(self.fig.canvas.buffer_rgba())   # RGB: the figure is opaque

    def static_figure(self, **params: float):
        """The figure at the default values (or ``params``), for a static, HTML-friendly cell.

        Parameters
        ----------
        **params
            Slider values to use instead of the defaults.

        Returns
        -------
        matplotlib.figure.Figure
            The figure, with its caption texts.
        """
        values = {**self.defaults(), **params}
        self._show_captions(True)
        self.result = self.update(**values)
        return self.fig

    def widget(self, **initial: float):
        """ipywidgets box: sliders, the figure as an ``Image`` widget, and the description text.

        Parameters
        ----------
        **initial
            Starting slider values instead of the defaults.

        Returns
        -------
        ipywidgets.VBox
            The box, with attributes ``sliders`` (name → slider), ``image`` and ``text``.

        Raises
        ------
        ValueError
            If ``initial`` names an unknown slider.
        """
        specs = self.sliders()
        unknown = set(initial) - set(specs)
        if unknown:
            raise ValueError(f"widget() got unknown slider names {sorted(unknown)}; known: {list(specs)}")
        sliders = {}
        for name, spec in specs.items():
            s = spec.make(name)
            if name in initial:
                s.value = initial[name]
            sliders[name] = s
        w = widgets()
        px_w = int(round(self.figsize[0] * self.dpi))
        image = w.Image(format="png", layout=w.Layout(width=f"{px_w}px", max_width="100%", height="auto"))
        text = w.HTML()

        def refresh(_change=None) -> None:
            self._show_captions(False)
            self.result = self.update(**{n: s.value for n, s in sliders.items()})
            description = "\n".join(translate(line) for line in self.describe(self.result).splitlines())
            text.value = f"<pre style='margin:0'>{description}</pre>" if description else ""
            image.value = self.render_png()

        for s in sliders.values():
            s.observe(refresh, names="value")
        self.warm_up()
        refresh()
        box = w.VBox([w.HBox(list(sliders.values()), layout=w.Layout(flex_flow="row wrap")), image, text],
                     layout=w.Layout(max_width="100%"))
        box.sliders, box.image, box.text, box.refresh = sliders, image, text, refresh
        return box
