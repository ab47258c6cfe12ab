"""fogbook.viz.style: style, figure factory, log-log grids and unit axes; nothing shows."""
import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

from fogbook.viz import style as P
from fogbook import units as U


@pytest.fixture(autouse=True)
def _forbid_show(monkeypatch):
    """Any call of plt.show() from the library fails the test."""
    def _show(*a, **k):
        raise AssertionError("fogbook.viz.style must not call plt.show()")

    monkeypatch.setattr(plt, "show", _show)
    with matplotlib.rc_context():
        yield


def labels(axis):
    axis.axes.figure.canvas.draw()
    lo, hi = axis.get_view_interval()
    locs = axis.get_majorticklocs()
    keep = (locs >= min(lo, hi) * (1 - 1e-9)) & (locs <= max(lo, hi) * (1 + 1e-9))
    ticks = axis.get_major_ticks()
    return [t.label1.get_text() for t, k in zip(ticks, keep) if k], locs[keep]


def test_set_style_applies_rcparams():
    P.set_style()
    for key, value in P.STYLE.items():
        got = matplotlib.rcParams[key]
        assert (tuple(got) if isinstance(got, list) else got) == value, key


def test_set_style_overrides_and_unknown_key():
    P.set_style(figure__dpi=123, **{"lines.linewidth": 3.0})
    assert matplotlib.rcParams["figure.dpi"] == 123
    assert matplotlib.rcParams["lines.linewidth"] == 3.0
    with pytest.raises(ValueError, match="unknown rcParams: no.such"):
        P.set_style(no__such=1)


def test_new_figure_returns_figure_and_axes_grid():
    fig, ax = P.new_figure()
    assert isinstance(fig, Figure) and ax.figure is fig
    fig, axes = P.new_figure(2, 3, title="grid", sharex=True)
    assert isinstance(fig, Figure) and axes.shape == (2, 3)
    assert fig.get_suptitle() == "grid"
    fig, axes = P.new_figure(1, 1, squeeze=False, figsize=(3, 2))
    assert axes.shape == (1, 1) and tuple(fig.get_size_inches()) == (3, 2)


@pytest.mark.parametrize("kw, exc, msg", [
    ({"nrows": 0}, ValueError, "nrows must be >= 1"),
    ({"ncols": 1.5}, TypeError, "ncols must be an integer"),
])
def test_new_figure_bad_grid(kw, exc, msg):
    with pytest.raises(exc, match=msg):
        P.new_figure(**kw)


def test_loglog_grid_sets_log_scales_and_grids():
    fig, ax = P.new_figure()
    tau = np.logspace(-1, 3, 20)
    ax.plot(tau, 1e-3 / np.sqrt(tau))
    assert P.loglog_grid(ax) is ax
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    fig.canvas.draw()
    assert any(line.get_visible() for line in ax.xaxis.get_gridlines())
    assert any(t.gridline.get_visible() for t in ax.xaxis.get_minor_ticks())


def test_loglog_grid_can_keep_scale():
    fig, ax = P.new_figure()
    P.loglog_grid(ax, set_scale=False, minor=False)
    assert ax.get_xscale() == "linear"


def test_deg_axis_puts_ticks_on_round_degrees():
    fig, ax = P.new_figure()
    t = np.linspace(0.0, 1.0, 50)
    ax.plot(t, U.to_si(3.0 * np.sin(2 * np.pi * t), "deg"))  # data in rad, +-3 deg
    P.deg_axis(ax, label="pitch")
    text, locs = labels(ax.yaxis)
    values = locs / U.DEG
    np.testing.assert_allclose(values, np.round(values), atol=1e-9)  # integer degrees here
    assert text == [f"{v:g}" for v in np.round(values) + 0.0]
    assert ax.get_ylabel() == "pitch [deg]"


def test_arcsec_axis_on_x_and_custom_format():
    fig, ax = P.new_figure()
    x = U.to_si(np.array([0.0, 10.0]), "arcsec")
    ax.plot(x, [0.0, 1.0])
    P.arcsec_axis(ax, "x", fmt="{:.1f}")
    text, locs = labels(ax.xaxis)
    assert text[0] == "0.0" and text[-1] == "10.0"
    np.testing.assert_allclose(locs / U.ARCSEC, [float(s) for s in text], atol=1e-9)


def test_unit_axis_on_log_scale_uses_decades_of_the_unit():
    fig, ax = P.new_figure()
    tau = np.logspace(0, 3, 10)
    ax.plot(tau, U.to_si(0.5 / np.sqrt(tau), "deg/h"))  # 0.5 ... 0.016 deg/h, in rad/s
    P.loglog_grid(ax)
    P.unit_axis(ax, "y", "deg/h", label="Allan deviation")
    text, locs = labels(ax.yaxis)
    np.testing.assert_allclose(np.log10(locs / U.DEG_PER_H), [-1.0], atol=1e-9)
    assert text == ["0.1"]


def test_formatters_convert_si_values():
    assert P.deg_formatter()(np.pi / 2) == "90"
    assert P.arcsec_formatter("{:.2f}")(U.ARCSEC * 1.5) == "1.50"
    assert P.unit_formatter("deg/h")(-0.0) == "0"


def test_unit_axis_bad_arguments():
    fig, ax = P.new_figure()
    with pytest.raises(ValueError, match="which must be one of"):
        P.unit_axis(ax, "z", "deg")
    with pytest.raises(ValueError, match="unit must be one of"):
        P.unit_axis(ax, "y", "degree")
    with pytest.raises(TypeError, match="unit must be a unit string"):
        P.unit_formatter(1.0)


def test_library_figures_can_be_saved_headless(tmp_path):
    fig, ax = P.new_figure()
    ax.plot([0, 1], [0, 1])
    P.deg_axis(ax)
    target = tmp_path / "f.png"
    fig.savefig(target)
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------- Chinese text in figures
def test_zh_keeps_text_with_a_cjk_font_and_transliterates_without(monkeypatch):
    monkeypatch.setattr(P, "cjk_font", lambda: "Noto Sans CJK SC")
    assert P.zh("Allan variance · Allan 方差") == "Allan variance · Allan 方差"
    monkeypatch.setattr(P, "cjk_font", lambda: None)
    assert P.zh("Allan variance · Allan 方差") == "Allan variance · Allan FangCha"
    assert P.zh("角随机游走") == "JiaoSuiJiYouZou"
    assert P.zh("no Chinese here") == "no Chinese here"
    with pytest.raises(TypeError, match="text must be a string"):
        P.zh(3)


def test_set_style_puts_the_cjk_font_in_the_fallback_list(monkeypatch):
    import matplotlib as mpl

    monkeypatch.setattr(P, "cjk_font", lambda: "Noto Sans CJK SC")
    with mpl.rc_context():
        P.set_style()
        assert mpl.rcParams["font.family"][:2] == ["DejaVu Sans", "Noto Sans CJK SC"]


def test_chinese_title_draws_without_missing_glyph_warnings(recwarn):
    """With the machine's font (or the transliteration) no 'Glyph ... missing' warning is raised."""
    import matplotlib as mpl

    with mpl.rc_context():
        P.set_style()
        fig, ax = P.new_figure()
        ax.set_title(P.zh("光纤惯导技术 · Allan 方差"))
        fig.canvas.draw()
    assert not [w for w in recwarn if "missing from" in str(w.message)]


def test_compact_ticks_keep_labels_short_at_any_magnitude():
    """A slider can scale a linear axis over decades; compact_ticks keeps every tick label within five
    characters (a multiplier such as "1e-4" carries the magnitude), so the frozen layout stays valid."""
    fig = plt.figure()
    ax = fig.add_subplot()
    P.compact_ticks(ax.yaxis)
    for span in (5e-5, 2e-4, 0.05, 0.1, 0.12, 0.2, 0.3, 1.0, 2.5, 20.0, 500.0, 5e4, 2e5):
        ax.set_ylim(-span, span)
        fig.canvas.draw()
        labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
        assert labels and max(len(s) for s in labels) <= 5, (span, labels)
        offset = ax.yaxis.get_offset_text().get_text()
        # a multiplier when the ticks' order of magnitude is <= -2 or >= 4 (the default powerlimits)
        assert bool(offset) == (span <= 0.05 or span >= 5e4), (span, offset)
    with pytest.raises(ValueError, match="y axis"):
        P.compact_ticks(ax.xaxis)
    with pytest.raises(ValueError, match="lo_exp < hi_exp"):
        P.compact_ticks(ax.yaxis, lo_exp=3, hi_exp=3)
    plt.close(fig)
