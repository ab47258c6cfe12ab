"""Headless tests of the chapter-6 figures and the detection explorer (fogbook.viz.fault)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from fogbook.fault import adaptive_fusion, detection_statistics, gm11, reject_outliers  # noqa: E402
from fogbook.studies.fault import clean_channels, detection_scenario, detection_study, stress_channels  # noqa: E402
from fogbook.viz.fault import (ChoiceSpec, DetectionExplorer, fusion_figure, grey_figure, outlier_figure,  # noqa: E402
                               roc_figure, taxonomy_figure, tracking_figure)


@pytest.fixture(scope="module")
def scenario():
    return detection_scenario(n_seeds=6, duration_s=150.0, rng=0)


def test_static_figures_return_figures():
    ch = stress_channels(rng=1)
    row = ch.value[0]
    res = {m: reject_outliers(row, m, trend_degree=3) for m in ("pauta", "grubbs", "chauvenet")}
    cleaned = clean_channels(ch)
    figs = [taxonomy_figure(), outlier_figure(ch.t_h, row, res, planted=ch.outlier[0]),
            fusion_figure(ch, adaptive_fusion(cleaned).fused, np.nanmean(cleaned, axis=0)),
            grey_figure(np.arange(5), [2.874, 3.278, 3.337, 3.390, 3.679],
                        {"GM(1,1)": gm11([2.874, 3.278, 3.337, 3.390, 3.679]).fitted}),
            tracking_figure(np.arange(3), np.zeros(3), {"kf": np.ones(3)})]
    for f in figs:
        assert isinstance(f, Figure)
        plt.close(f)


def test_roc_figure(scenario):
    st = detection_study(scenario, "step", 5.0, rng=1)
    f = roc_figure([st])
    assert isinstance(f, Figure) and len(f.axes[0].lines) == 3
    plt.close(f)


def test_explorer_update_matches_detection_statistics(scenario):
    """update() reports exactly what detection_statistics gives for the chosen fault size and moves
    the operating point in place; a larger threshold never raises the false-alarm rate; a size that
    was not computed is refused (no snapping to a neighbour while the readout names another size)."""
    ex = DetectionExplorer(scenario, "step", sizes=(3.0, 8.0))
    r = ex.update(threshold=10.0, size=8.0)
    assert r.size == 8.0
    st = ex.studies[1]
    d = detection_statistics(st.stats["chi2"], st.onset, 10.0, st.horizon, start=15)
    assert r.false_alarm["chi2"] == d.false_alarm_rate and r.missed["chi2"] == d.missed_rate
    assert ex._points["chi2"].get_ydata()[0] == d.detection_rate
    r2 = ex.update(threshold=50.0, size=8.0)
    assert r2.false_alarm["hybrid"] <= r.false_alarm["hybrid"]
    assert "fault size 8" in str(r2)
    with pytest.raises(ValueError, match="threshold"):
        ex.update(threshold=-1.0, size=3.0)
    with pytest.raises(ValueError, match="not computed"):
        ex.update(threshold=10.0, size=7.0)
    assert ex.render_png()[:4] == b"\x89PNG"


def test_explorer_offers_only_computed_sizes(scenario):
    """Every value the fault-size slider offers is a computed study: the widget is a selection slider
    over exactly the sizes given (uneven steps 2, 3, 5, 8, 12 included), its readout label is that
    size, and moving it to each option shows that option's own study."""
    import ipywidgets as w

    sizes = (2.0, 3.0, 5.0, 8.0, 12.0)
    ex = DetectionExplorer(scenario, "step", sizes=sizes)
    box = ex.widget()
    slider = box.sliders["size"]
    assert isinstance(slider, w.SelectionSlider)
    offered = [value for _, value in slider.options]
    assert offered == list(sizes) == [st.size for st in ex.studies]
    assert [label for label, _ in slider.options] == ["2", "3", "5", "8", "12"]
    for j, value in enumerate(offered):
        slider.value = value
        assert slider.label == f"{value:g}"
        assert ex.result.size == value == ex.studies[j].size
        assert f"fault size {value:g}," in str(ex.result)
        st = ex.studies[j]
        d = detection_statistics(st.stats["hybrid"], st.onset, box.sliders["threshold"].value, st.horizon, start=15)
        assert ex.result.missed["hybrid"] == d.missed_rate
    with pytest.raises(ValueError, match="options"):
        ChoiceSpec(3.0, 3.0, 8.0, options=(8.0, 3.0))
    with pytest.raises(ValueError, match="one of the options"):
        ChoiceSpec(7.0, 3.0, 8.0, options=(3.0, 8.0))


def test_explorer_bad_sizes(scenario):
    with pytest.raises(ValueError, match="sizes"):
        DetectionExplorer(scenario, sizes=(3.0,))


def test_nees_figure():
    """One line per filter plus the consistency band; a wrong argument is refused."""
    from fogbook.studies.fault import consistency_study, nonlinear_scenario
    from fogbook.viz.fault import nees_figure

    cs = consistency_study(nonlinear_scenario(range(3), duration_s=80.0), range(10, 13), methods=("kf", "cdkf"))
    fig = nees_figure(cs, labels={"kf": "linear KF"})
    assert isinstance(fig, Figure)
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()][:2] == ["linear KF", "cdkf"]
    plt.close(fig)
    with pytest.raises(TypeError, match="ConsistencyStudy"):
        nees_figure(None)
