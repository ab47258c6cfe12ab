"""The one explorer pattern (fogbook.viz.explorer): slider specs, the widget, one redraw path
(blitted or full), the layout re-run when a frame's labels would be clipped."""
import numpy as np
import pytest

from fogbook.viz.explorer import Explorer, SliderSpec, encode_png, sticky_log_limits, sticky_span


class Wave(Explorer):
    """A sine whose amplitude (and so its y tick labels' width) follows the slider."""

    blit = False

    def sliders(self):
        return {"amp": SliderSpec(1.0, 0.01, 1e6, log=True, label="amplitude A (units)")}

    def build(self, fig):
        self.ax = fig.add_subplot()
        self.ax.set_ylabel("a rather long y-axis label")
        self.t = np.linspace(0, 1, 200)
        self.line, = self.ax.plot(self.t, np.sin(2 * np.pi * self.t))

    def update(self, *, amp):
        self.line.set_ydata(amp * np.sin(2 * np.pi * self.t))
        self.ax.set_ylim(-1.1 * amp, 1.1 * amp)
        return amp

    def dynamic_artists(self):
        return [self.line] if self.blit else []


class BlitWave(Wave):
    blit = True


class CaptionedWave(BlitWave):
    """A wave whose figure title repeats the description (a caption artist)."""

    def build(self, fig):
        super().build(fig)
        self.title = fig.suptitle("")
        self.warmed = 0

    def update(self, *, amp):
        self.title.set_text(f"A = {amp:.3g}")
        return super().update(amp=amp)

    def describe(self, result):
        return f"A = {result:.3g}"

    def caption_artists(self):
        return [self.title]

    def dynamic_artists(self):
        return [self.line, self.title]

    def warm_up(self):
        self.warmed += 1


def rgba(ex):
    return np.asarray(ex.fig.canvas.buffer_rgba()).astype(int)


@pytest.mark.parametrize("cls", [Wave, BlitWave])
def test_frame_equals_a_full_draw(cls):
    ex = cls()
    for amp in (2.0, 2.0, 3.0):          # the second frame reuses the cached background when blitting
        ex.update(amp=amp)
        ex.render_png()
        frame = rgba(ex)
        ex.fig.canvas.draw()
        assert np.count_nonzero(np.abs(frame - rgba(ex)).max(axis=-1)) <= 20


def test_blitting_reuses_the_background_until_a_limit_changes():
    ex = BlitWave()
    ex.update(amp=2.0)
    ex.draw()
    first = ex._background
    ex.line.set_ydata(ex.line.get_ydata() * 0.5)       # moves the line only
    ex.draw()
    assert ex._background is first
    ex.update(amp=5.0)                                  # new y limits
    ex.draw()
    assert ex._background is not first


def test_labels_widened_by_a_frame_are_laid_out_again():
    ex = Wave()
    ex.update(amp=123456.0)                             # tick labels grow from "1.0" to "100000"
    ex.render_png()
    renderer = ex.fig.canvas.get_renderer()
    box = ex.ax.get_tightbbox(renderer)
    assert box.x0 >= -0.5, "the y label was clipped at the left edge"


def test_widget_wires_sliders_to_the_image():
    ex = Wave()
    box = ex.widget(amp=3.0)
    slider = box.sliders["amp"]
    assert slider.value == pytest.approx(3.0) and box.image.value[:4] == b"\x89PNG"
    before = box.image.value
    slider.value = 30.0
    assert box.image.value != before and ex.result == pytest.approx(30.0)
    assert slider.description == "amplitude A (units)"
    assert int(slider.layout.width.rstrip("px")) >= 240 + 7 * len(slider.description)
    with pytest.raises(ValueError, match="unknown slider names"):
        ex.widget(frequency=1.0)


def test_static_figure_is_the_default_state():
    ex = Wave()
    ex.update(amp=50.0)
    fig = ex.static_figure()
    assert fig is ex.fig and ex.result == pytest.approx(1.0)


def test_explorer_figures_are_not_registered_with_pyplot():
    import matplotlib.pyplot as plt

    n = len(plt.get_fignums())
    Wave()
    assert len(plt.get_fignums()) == n


@pytest.mark.parametrize("kwargs, match", [
    (dict(value=2.0, lo=1.0, hi=1.0), "lo < hi"),
    (dict(value=5.0, lo=0.0, hi=1.0), "outside"),
    (dict(value=0.5, lo=0.0, hi=1.0, log=True), "lo > 0"),
    (dict(value=float("nan"), lo=0.0, hi=1.0), "finite"),
])
def test_slider_spec_rejects_bad_ranges(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SliderSpec(**kwargs)


def _explorers():
    from fogbook import sim
    from fogbook.studies.fault import detection_scenario
    from fogbook.viz.alignment import AlignmentExplorer
    from fogbook.viz.allan import AllanExplorer as RecordAllan
    from fogbook.viz.arw import ArwExplorer
    from fogbook.viz.attitude import ConingExplorer
    from fogbook.viz.fault import DetectionExplorer
    from fogbook.viz.fog_explorer import AllanExplorer
    from fogbook.viz.frames import FramesExplorer
    from fogbook.viz.northfinder import DwellExplorer

    rate = sim.simulate_gyro_error(sim.FogSpec(arw_deg_sqrt_h=0.01, bias_instability_deg_h=0.01), 2**15, 100.0, rng=0)
    return {"frames": FramesExplorer, "fog": lambda: AllanExplorer(duration=300.0, seed=3),
            "allan": lambda: RecordAllan(rate, 100.0), "arw": ArwExplorer, "alignment": AlignmentExplorer,
            "coning": ConingExplorer, "dwell": DwellExplorer,
            "detection": lambda: DetectionExplorer(detection_scenario(n_seeds=3, duration_s=180.0, rng=0), "step",
                                                   sizes=(3.0, 8.0))}


@pytest.mark.parametrize("name", sorted(_explorers()))
def test_every_explorers_frames_are_full_draws(name):
    """Every slider of every notebook: a frame after a move shows what a full draw shows (titles and texts
    included; up to 100 of ~250,000 pixels may differ by antialiasing where lines cross the cached grid)."""
    ex = _explorers()[name]()
    d = ex.defaults()
    first = next(iter(d))
    spec = ex.sliders()[first]
    for frac in (0.3, 0.35):
        value = spec.lo * (spec.hi / spec.lo) ** frac if spec.log else spec.lo + frac * (spec.hi - spec.lo)
        ex.update(**{**d, first: value})
        ex.render_png()
        frame = rgba(ex)
        ex.fig.canvas.draw()
        assert np.count_nonzero(np.abs(frame - rgba(ex)).max(axis=-1)) <= 100


def test_png_frames_decode_to_the_figure_pixels():
    import io

    from PIL import Image

    rng = np.random.default_rng(0)
    for shape in ((1, 1, 4), (37, 51, 4), (300, 720, 4)):
        a = rng.integers(0, 256, shape, dtype=np.uint8)
        png = encode_png(a)
        decoded = np.asarray(Image.open(io.BytesIO(png)))
        assert decoded.shape == shape[:2] + (3,) and np.array_equal(decoded, a[..., :3])
    ex = BlitWave()
    frame = ex.render_png()
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(frame))), rgba(ex)[..., :3])
    with pytest.raises(ValueError, match="rgba"):
        encode_png(np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(ValueError, match="rgba"):
        encode_png(np.zeros((4, 4, 4)))


def test_sticky_log_limits_move_only_when_the_data_leave_them():
    lim = sticky_log_limits((1e-3, 1e2), 1e-2, 1e1)
    assert lim == (1e-3, 1e2)                                   # inside, 2 decades to spare: kept
    assert sticky_log_limits(lim, 2e-2, 5e1) == lim
    assert sticky_log_limits(lim, 1e-2, 5e2) == (1e-3, 1e4)     # leaves at the top: 1 decade margin
    assert sticky_log_limits((1e-9, 1e9), 1e-2, 1e1) == (1e-3, 1e2)   # far too wide: shrinks
    assert sticky_log_limits((0.0, 1.0), 1e-2, 1e1) == (1e-3, 1e2)    # a linear default start
    for bad in ((0.0, 1.0), (1.0, 0.5), (1.0, np.inf)):
        with pytest.raises(ValueError, match="sticky_log_limits"):
            sticky_log_limits((1.0, 10.0), *bad)
    with pytest.raises(ValueError, match="margin"):
        sticky_log_limits((1.0, 10.0), 2.0, 5.0, margin=-1.0)
    with pytest.raises(ValueError, match="current"):
        sticky_log_limits((1.0,), 2.0, 5.0)


def test_sticky_span_has_hysteresis():
    assert sticky_span(10.0, 3.0) == 10.0                       # within [span / 5, span]: kept
    assert sticky_span(10.0, 11.0) == 20.0                      # 1.5 x 11 = 16.5 -> 20
    assert sticky_span(10.0, 1.0) == 2.0                        # shrunk below span / 5 -> 1.5 -> 2
    assert sticky_span(0.0, 0.4) == 1.0
    with pytest.raises(ValueError, match="sticky_span"):
        sticky_span(1.0, np.nan)
    with pytest.raises(ValueError, match="shrink"):
        sticky_span(1.0, 0.5, shrink=1.0)


def test_captions_live_in_the_html_text_of_the_widget_and_in_the_static_figure():
    ex = CaptionedWave()
    box = ex.widget(amp=3.0)
    assert ex.warmed == 1 and not ex.title.get_visible()
    assert "A = 3" in box.text.value
    box.sliders["amp"].value = 40.0
    assert "A = 40" in box.text.value and not ex.title.get_visible()
    fig = ex.static_figure()
    assert ex.title.get_visible() and ex.title.get_text() == "A = 1"
    ex.render_png()                                             # the static picture is a full draw
    frame = rgba(ex)
    fig.canvas.draw()
    assert np.count_nonzero(np.abs(frame - rgba(ex)).max(axis=-1)) <= 20
    box.sliders["amp"].value = 41.0                              # back to the live view
    assert not ex.title.get_visible()
