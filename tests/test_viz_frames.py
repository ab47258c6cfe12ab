"""The frames picture and its pitch/roll/yaw explorer (fogbook.viz.frames), headless.

Guards for issue 17's defects of notebook 00's 3-D figure: the image is shown at the figure's own
pixel size (no stretching), no artist is clipped at any attitude on a 30-degree grid, the compass
labels are never covered by a body-axis label, and at the default attitude no two labels overlap.
"""
import itertools

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from mpl_toolkits.mplot3d import proj3d  # noqa: E402

from fogbook import rotation as rot  # noqa: E402
from fogbook.units import to_si  # noqa: E402
from fogbook.viz.frames import FramesExplorer, frames_widget, heading_from_yaw_deg  # noqa: E402

GRID = list(itertools.product(range(-90, 91, 30), range(-180, 181, 45), range(-180, 181, 45)))


def _screen(ax, xyz):
    """Pixel coordinates of 3-D data points (n, 3) after the last draw."""
    x, y, z = proj3d.proj_transform(*np.asarray(xyz, float).T, ax.get_proj())
    return ax.transData.transform(np.column_stack([x, y]))


def _label_boxes(ex):
    """Pixel boxes (x0, y0, x1, y1) of every label, centred on its projected anchor (ha = va = center)."""
    renderer = ex.fig.canvas.get_renderer()
    ax = ex.artists.ax
    boxes = []
    for text in ex.artists.labels():
        cx, cy = _screen(ax, [text.get_position_3d()])[0]
        ext = text.get_window_extent(renderer)
        boxes.append((cx - ext.width / 2, cy - ext.height / 2, cx + ext.width / 2, cy + ext.height / 2))
    return boxes


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def test_update_moves_the_axes_to_c_bn_and_reports_the_heading():
    ex = FramesExplorer()
    res = ex.update(pitch=30.0, roll=-45.0, yaw=90.0)
    expected = rot.dcm_from_euler(to_si(np.array([30.0, -45.0, 90.0]), "deg"))
    np.testing.assert_allclose(ex.artists.body_axes_n(), expected, atol=1e-15)
    np.testing.assert_allclose(res.C_bn, expected, atol=1e-15)
    assert res.heading_deg == pytest.approx(270.0)
    assert "heading 270.0°" in res.summary()
    with pytest.raises(ValueError, match="pitch"):
        ex.update(pitch=95.0, roll=0.0, yaw=0.0)
    with pytest.raises(ValueError, match="euler_deg"):
        ex.update(pitch=float("nan"), roll=0.0, yaw=0.0)


def test_heading_conversion_from_psins_yaw():
    """heading = (-yaw) mod 360: yaw +30 (towards West) is heading 330, yaw -90 (East) is 90."""
    np.testing.assert_allclose(heading_from_yaw_deg([0.0, 30.0, -90.0, 180.0, -180.0]),
                               [0.0, 330.0, 90.0, 180.0, 180.0])


def test_display_size_is_the_figure_size_and_no_pyplot_figure():
    pytest.importorskip("ipywidgets")
    plt.close("all")
    fw = frames_widget(euler_deg=(10.0, 20.0, 30.0))
    assert plt.get_fignums() == []
    png = fw.image.value
    width, height = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")
    ex = fw.explorer
    assert (width, height) == tuple(int(round(v * ex.dpi)) for v in ex.figsize)
    # shown at its own pixel width (height follows the aspect), shrinking only in a narrower output area
    assert fw.image.layout.width == f"{width}px" and fw.image.layout.height == "auto"
    assert fw.image.layout.max_width == "100%"
    assert height <= 450, "the picture and the three sliders must fit on one laptop screen together"


def test_nothing_clipped_and_compass_labels_never_covered():
    """Over a 30/45-degree grid of attitudes: every label box lies inside the image (texts are not clipped
    by the axes), the ground ring and every body-axis tip inside the axes (lines are clipped to it); no
    body-axis label touches a compass label (N, E, S, W)."""
    ex = FramesExplorer()
    ax = ex.artists.ax
    bbox = ax.bbox
    image = ex.fig.bbox
    ring = np.column_stack(ex.artists.ring.get_data_3d())
    ex.fig.canvas.draw()   # the view (projection) is fixed: one draw, then only the anchors move
    for pitch, roll, yaw in GRID:
        ex.update(pitch=float(pitch), roll=float(roll), yaw=float(yaw))
        boxes = _label_boxes(ex)
        for box in boxes:
            assert image.x0 <= box[0] and box[2] <= image.x1 and image.y0 <= box[1] and box[3] <= image.y1, \
                (pitch, roll, yaw, box)
        pts = np.vstack([_screen(ax, ring), _screen(ax, 1.0 * ex.artists.body_axes_n().T)])
        assert np.all((pts[:, 0] >= bbox.x0) & (pts[:, 0] <= bbox.x1) & (pts[:, 1] >= bbox.y0)
                      & (pts[:, 1] <= bbox.y1)), (pitch, roll, yaw)
        body, compass = boxes[:3], boxes[3:]
        assert not any(_overlap(b, c) for b in body for c in compass), (pitch, roll, yaw)
        if (pitch, roll, yaw) == (0, 0, 0):
            assert not any(_overlap(a, b) for a, b in itertools.combinations(boxes, 2))


def test_default_attitude_has_no_overlapping_labels_and_a_title_inside_the_figure():
    ex = FramesExplorer()
    ex.fig.canvas.draw()
    boxes = _label_boxes(ex)
    assert not any(_overlap(a, b) for a, b in itertools.combinations(boxes, 2))
    title = ex.artists.ax.title.get_window_extent(ex.fig.canvas.get_renderer())
    assert title.y1 <= ex.fig.bbox.y1 and title.x0 >= 0 and title.x1 <= ex.fig.bbox.x1


def test_bad_start_attitude():
    with pytest.raises(ValueError, match="pitch"):
        FramesExplorer(euler_deg=(95.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="euler_deg"):
        FramesExplorer(euler_deg=(0.0, 0.0))


def test_live_frames_are_blitted_and_equal_a_full_draw():
    """In the live widget (title hidden) the reference axes, ring and compass labels are a cached
    background and the body artists are drawn over it in the z-order a full 3-D draw gives them
    (the outline and fin sorted by depth): at any attitude the frame is the full draw's picture
    (measured: 0 pixels differ; allowed: 20 antialiased pixels)."""
    ex = FramesExplorer()
    box = ex.widget()
    assert ex.dynamic_artists() and ex._background is not None
    for pitch, roll, yaw in [(11, 20, 30), (-60, 150, -170), (80, -90, 45), (0, 0, 0), (-89, 179, 179)]:
        box.sliders["pitch"].value, box.sliders["roll"].value, box.sliders["yaw"].value = pitch, roll, yaw
        frame = np.asarray(ex.fig.canvas.buffer_rgba()).astype(int)
        ex.fig.canvas.draw()
        full = np.asarray(ex.fig.canvas.buffer_rgba()).astype(int)
        assert np.count_nonzero(np.abs(frame - full).max(axis=-1)) <= 20, (pitch, roll, yaw)
    ex.static_figure()
    assert ex.artists.ax.title.get_visible() and ex.dynamic_artists() == []
