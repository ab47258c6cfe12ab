"""Headless tests of the coning-drift sliders (fogbook.viz.attitude)."""
import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

from fogbook import attitude as A  # noqa: E402
from fogbook.viz.attitude import DEFAULT_ALGORITHMS, ConingExplorer, drift_table  # noqa: E402
from fogbook.units import from_si  # noqa: E402


def test_drift_table_matches_library_drifts():
    tab = drift_table(12.0, 0.005, 1.0)
    ref = A.coning_drift(list(DEFAULT_ALGORITHMS), np.deg2rad(1.0), 2 * np.pi * 12.0, 0.005, "attitude")
    np.testing.assert_allclose(tab.attitude_deg_h, from_si(ref, "deg/h"), rtol=1e-12)
    assert "rate-2" in str(tab) and "f/Psi = 16.7" in str(tab)


def test_update_moves_marker_and_rescales_curves():
    ex = ConingExplorer(points=40)
    t1 = ex.update(10.0, 5.0, 1.0)
    line = ex._lines[("attitude", "inc-1")]
    y1 = np.array(line.get_ydata(), dtype=float)
    ex.update(20.0, 5.0, 2.0)
    y2 = np.array(line.get_ydata(), dtype=float)
    # drift scales with alpha^2 at small angles: doubling alpha multiplies the curve by ~4
    # (the O(alpha^2) relative corrections are ~1e-3 at 2 deg)
    np.testing.assert_allclose(y2 / y1, 4.0, rtol=5e-3)
    assert ex._markers[0].get_xdata()[0] == 20.0
    assert ex.table.cone_freq_hz == 20.0 and t1.cone_freq_hz == 10.0
    # the plotted value at the marker frequency equals the table value
    ex2 = ConingExplorer(algorithms=("rate-2",), freq_range_hz=(5.0, 5.0 * 1.0001), points=10)
    tab = ex2.update(5.0, 3.0, 1.0)
    assert ex2._lines[("coning", "rate-2")].get_ydata()[0] == pytest.approx(abs(tab.coning_deg_h[0]), rel=1e-3)


def test_widget_sliders_fire_update():
    pytest.importorskip("ipywidgets")
    ex = ConingExplorer(points=20)
    box = ex.widget()
    s_psi, s_dt, s_a = (box.sliders[n] for n in ("cone_freq_hz", "dt_ms", "half_angle_deg"))
    s_dt.value = 3.0
    s_psi.value = 7.5
    assert ex.table.dt == pytest.approx(3e-3)
    assert ex.table.cone_freq_hz == pytest.approx(7.5)
    s_a.value = 0.5
    assert ex.table.half_angle_deg == pytest.approx(0.5)


def test_bad_slider_values():
    ex = ConingExplorer(points=20)
    with pytest.raises(ValueError, match="dt_ms"):
        ex.update(10.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="cone_freq_hz"):
        ex.update(-1.0, 5.0, 1.0)
    with pytest.raises(ValueError, match="half_angle_deg"):
        ex.update(10.0, 5.0, 120.0)
    with pytest.raises(ValueError, match="algorithm"):
        ConingExplorer(algorithms=("nope",))


def test_widget_slider_move_rerenders_the_figure():
    # a slider change must run the real callback: new table text and a new PNG frame
    pytest.importorskip("ipywidgets")
    ex = ConingExplorer(points=20)
    box = ex.widget(cone_freq_hz=10.0, dt_ms=5.0, half_angle_deg=1.0)
    png0 = box.image.value
    assert png0[:8] == b"\x89PNG\r\n\x1a\n"
    box.sliders["half_angle_deg"].value = 3.0  # alpha: 1 deg -> 3 deg
    assert box.image.value != png0
    assert ex.table.half_angle_deg == pytest.approx(3.0)
    ref = A.coning_drift(list(DEFAULT_ALGORITHMS), np.deg2rad(3.0), 2 * np.pi * 10.0, 5e-3, "coning")
    np.testing.assert_allclose(ex.table.coning_deg_h, from_si(ref, "deg/h"), rtol=1e-12)


def test_explorer_figure_has_no_layout_engine_under_notebook_style():
    # set_style() turns constrained layout on; the explorer must not inherit it (it would warn
    # on subplots_adjust and multiply the redraw cost)
    import warnings

    from fogbook.viz.style import set_style
    with matplotlib.rc_context():
        set_style()
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            ex = ConingExplorer(points=20)
        engine = ex.fig.get_layout_engine()
        assert engine is None or engine.__class__.__name__ == "PlaceHolderLayoutEngine"


def test_drift_table_flags_attitude_values_below_the_rounding_floor():
    # at 3 ms / 2 Hz the 3-sample optimal attitude drift (~2e-14 rad/s) is below 16 eps Ω (4.5e-14 rad/s)
    tab = drift_table(2.0, 0.003, 1.0, ("inc-1", "inc-3-opt"))
    assert tab.attitude_floor_deg_h == pytest.approx(from_si(16 * np.finfo(float).eps * 2 * np.pi * 2.0, "deg/h"))
    assert list(tab.attitude_resolved) == [True, False]
    assert "below rounding floor" in str(tab).splitlines()[2] and "below" not in str(tab).splitlines()[1]


def _rgba(ex):
    return np.asarray(ex.fig.canvas.buffer_rgba())[..., :3].astype(int).copy()


def test_blitted_redraw_gives_the_full_redraw_picture():
    # ConingExplorer.draw pastes a cached background and draws only the changing artists; the
    # picture must be the one a full draw makes. Tolerance: a few anti-aliased pixels where the
    # legend image meets the curves may differ (measured: 6 of 250 000).
    ex = ConingExplorer()
    ex.update(10.0, 5.0, 1.0)
    ex.draw()
    blit = _rgba(ex)
    ex.fig.canvas.draw()
    full = _rgba(ex)
    assert np.count_nonzero(np.abs(blit - full).max(axis=-1)) <= 50
    # alpha 1 -> 8 deg (64x the drift) stays inside the sticky limits: the background is reused
    ylim0, background = ex._axes[0].get_ylim(), ex._background
    ex.update(10.0, 5.0, 8.0)
    ex.draw()
    assert ex._axes[0].get_ylim() == ylim0 and ex._background is background
    blit = _rgba(ex)
    ex.fig.canvas.draw()
    assert np.count_nonzero(np.abs(blit - _rgba(ex)).max(axis=-1)) <= 50
    # T 5 -> 0.5 ms at alpha 0.05 deg leaves them: the background is rebuilt with the new ticks
    ex.update(10.0, 0.5, 0.05)
    assert ex._axes[0].get_ylim() != ylim0
    ex.draw()
    blit = _rgba(ex)
    ex.fig.canvas.draw()
    assert np.count_nonzero(np.abs(blit - _rgba(ex)).max(axis=-1)) <= 50


def test_psi_slider_move_redraws_only_the_marker_and_title():
    # Moving Psi leaves the curves and the y range unchanged: the new frame differs from the old
    # one only in the title band and in the pixel columns of the old and new marker lines.
    ex = ConingExplorer()
    ex.update(10.0, 5.0, 1.0)
    ex.draw()
    before = _rgba(ex)
    background = ex._background
    ex.update(30.0, 5.0, 1.0)
    ex.draw()
    after = _rgba(ex)
    assert ex._background is background          # reused, not re-rendered
    rows, cols = np.nonzero(np.abs(after - before).max(axis=-1))
    height = before.shape[0]
    top_of_axes = height - ex._axes[0].get_window_extent().y1
    below_title = rows > top_of_axes
    marker_cols = [ax.transData.transform((f, 1.0))[0] for ax in ex._axes for f in (10.0, 30.0)]
    near = np.min(np.abs(cols[below_title, None] - np.array(marker_cols)[None, :]), axis=1)
    assert below_title.any() and np.all(near <= 3)
    assert (~below_title).any()                  # the title text changed too


def test_widget_frames_stay_right_after_the_figure_was_saved_under_notebook_style():
    # savefig (and the notebook's inline display) re-install the rc layout engine, constrained
    # under set_style(); the blitted frame must still be laid out as the full redraw of the same figure
    import io

    from fogbook.viz.style import set_style
    with matplotlib.rc_context():
        set_style()
        ex = ConingExplorer()
        ex.update(10.0, 5.0, 1.0)
        ex.fig.savefig(io.BytesIO(), format="png", bbox_inches="tight")
        ex.update(30.0, 2.0, 3.0)
        ex.draw()
        blit = _rgba(ex)
        from matplotlib.layout_engine import PlaceHolderLayoutEngine
        engine = ex.fig.get_layout_engine()
        assert engine is None or isinstance(engine, PlaceHolderLayoutEngine)   # no active layout engine
        ex.fig.canvas.draw()
        assert np.count_nonzero(np.abs(blit - _rgba(ex)).max(axis=-1)) <= 50


def test_explorer_is_an_explorer_and_its_sliders_reach_the_books_cases():
    # issue 17: asking for 5 ms must read 5 ms, not 5.01 (log-slider step); 3 ms likewise (Book §4.6)
    from fogbook.viz.explorer import Explorer
    pytest.importorskip("ipywidgets")
    ex = ConingExplorer(points=20)
    assert isinstance(ex, Explorer)
    box = ex.widget()
    s_dt = box.sliders["dt_ms"]
    # issue 17: the slider row wraps inside the output area instead of overflowing it
    assert box.children[0].layout.flex_flow == "row wrap" and box.layout.max_width == "100%"
    for ms in (3.0, 5.0):
        s_dt.value = ms
        assert s_dt.value == ms
        assert ex.table.dt == pytest.approx(ms * 1e-3, rel=1e-12)
    assert f"{ex.sliders()['dt_ms'].value:{ex.sliders()['dt_ms'].fmt}}" == "5.0"
    # the figure is not registered with pyplot (a later plt.show() cannot print it again)
    import matplotlib.pyplot as plt
    assert ex.fig not in [plt.figure(n) for n in plt.get_fignums()]


def test_legend_sits_beside_the_curves_not_on_them():
    # issue 17: the right-hand legend covered the curves; it now lies in the right margin, also
    # when the figure is saved at another dpi (the static cell, HTML export)
    import io
    ex = ConingExplorer(points=20)
    for dpi in (ex.fig.dpi, 2 * ex.fig.dpi):
        ex.fig.savefig(io.BytesIO(), format="png", dpi=dpi)
        renderer = ex.fig.canvas.get_renderer()
        legend = ex._legend.get_window_extent(renderer)
        axes = ex._axes[1].get_window_extent(renderer)
        assert legend.x0 >= axes.x1 - 1e-6
        assert legend.x1 <= ex.fig.bbox.width + 1
        assert axes.y0 <= legend.y0 and legend.y1 <= axes.y1


def test_static_figure_is_the_default_state():
    ex = ConingExplorer(points=20)
    fig = ex.static_figure()
    assert fig is ex.fig
    assert ex.table.cone_freq_hz == pytest.approx(10.0) and ex.table.dt == pytest.approx(5e-3)


def test_psi_move_keeps_the_curves_and_gives_the_fresh_table():
    """A Ψ-only move recomputes just the marker column: its table equals a fresh explorer's at that Ψ
    exactly (the same elementwise arithmetic), and the curves are left as they were."""
    moved, fresh = ConingExplorer(), ConingExplorer()
    moved.update(10.0, 5.0, 1.0)
    before = {k: line.get_ydata().copy() for k, line in moved._lines.items()}
    t_moved = moved.update(37.0, 5.0, 1.0)
    t_fresh = fresh.update(37.0, 5.0, 1.0)
    np.testing.assert_array_equal(t_moved.coning_deg_h, t_fresh.coning_deg_h)
    np.testing.assert_array_equal(t_moved.attitude_deg_h, t_fresh.attitude_deg_h)
    assert str(t_moved) == str(t_fresh)
    assert all(np.array_equal(before[k], line.get_ydata(), equal_nan=True) for k, line in moved._lines.items())
    moved.update(37.0, 2.0, 1.0)                      # a T move recomputes the curves
    assert not np.array_equal(before[next(iter(before))], moved._lines[next(iter(before))].get_ydata(), equal_nan=True)
