"""Tests of fogbook.viz.alignment: the explorer's pure update() and the figure functions."""
import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.figure import Figure

from fogbook.studies import alignment as study
from fogbook.viz import alignment as va


@pytest.fixture(scope="module")
def explorer():
    return va.AlignmentExplorer(fs=10.0)


def test_explorer_update_moves_artists(explorer):
    r = explorer.update(amplitude_deg=4.0, align_time_s=90.0)
    assert set(r.errors) == set(study.METHODS)
    assert all(np.all(np.isfinite(v)) for v in r.errors.values())
    x, y = explorer._lines["inertial"].get_data()
    assert x[-1] == pytest.approx(90.0) and np.all(y > 0)
    assert explorer._marker.get_xdata()[0] == 90.0
    # large sway: the inertial-frame heading beats the static one
    assert abs(r.errors["inertial"][2]) < abs(r.errors["static"][2])
    assert "inertial-frame" in str(r)


def test_explorer_rejects_out_of_range(explorer):
    with pytest.raises(ValueError, match="align_time_s"):
        explorer.update(amplitude_deg=1.0, align_time_s=5.0)


def test_explorer_sliders_and_static_figure(explorer):
    assert set(explorer.sliders()) == {"amplitude_deg", "align_time_s"}
    assert isinstance(explorer.static_figure(), Figure)


def test_figures_return_figures():
    tr = study.ship_motion(20.0, 20.0, (1.0, 1.0, 1.0))
    t, e = study.instantaneous_errors(tr, 1.0)
    figs = [va.fig_instantaneous(t, e), va.fig_self_align_flow(), va.fig_gravity_cone(),
            va.fig_sampling(study.sampling_study(fs=(20.0, 40.0), n_samples=(1,), duration=40.0))]
    assert all(isinstance(f, Figure) for f in figs)


def test_explorer_cached_runs_equal_aligning_the_first_T_seconds(explorer):
    """The explorer reads the errors off each amplitude's whole-record history (every 30 s) or aligns the
    first T s once; both must be exactly what aligning the first T s of the record gives."""
    from fogbook import alignment as al
    from fogbook.rotation import dcm_from_quat
    from fogbook.units import DEG

    for amplitude, T in ((2.0, 120.0), (3.5, 70.0), (0.0, 30.0), (10.0, 300.0)):
        r = explorer.update(amplitude_deg=amplitude, align_time_s=T)
        truth, data, _ = explorer._runs(amplitude)
        n = int(round(T * explorer.fs))
        for m in study.METHODS:
            direct = study.run_method(m, data.dtheta[:n], data.dv[:n], data.dt, 34.0 * DEG)
            # 1e-9 rad (2e-4 arcsec): after 30 s gravity has turned ~0.1 deg in inertial space, so the Wahba
            # fit is ill-conditioned and the rounding of a batched SVD against a single one grows to ~2e-10
            np.testing.assert_allclose(r.errors[m], al.attitude_error(direct.C_bn, dcm_from_quat(truth.q_bn[n])),
                                       rtol=0, atol=1e-9)
        x, _ = explorer._lines["sway"].get_data()
        assert x[-1] == pytest.approx(T) and np.all(np.diff(x) > 0)


def test_warm_up_simulates_every_amplitude_position():
    ex = va.AlignmentExplorer(fs=5.0)
    ex.warm_up()
    spec = ex.sliders()["amplitude_deg"]
    assert len(ex._cache) == int(round((spec.hi - spec.lo) / spec.step)) + 1
    n_cached = len(ex._cache)
    ex.update(amplitude_deg=7.5, align_time_s=50.0)
    assert len(ex._cache) == n_cached       # a slider move simulates nothing


def test_moving_base_figures():
    """The §5.4.1 and §5.5 figures draw from small studies (one line per variant, a panel per ensemble,
    RMS and two predictions per axis)."""
    names = ("velocity Wahba (present)", "position + offset + low-pass")
    c = study.coarse_motion_study((0, 1), (60.0, 120.0), variants=names)
    fig = va.fig_moving_base_coarse(c)
    assert isinstance(fig, Figure) and len(fig.axes[0].get_lines()) == 2
    e = study.moving_base_ensemble((0, 1), duration=300.0)
    fig = va.fig_moving_base_ensemble({"robust": e, "again": e})
    assert len(fig.axes) == 2
    h = study.navigation_after_self_alignment((0, 1), nav_time=300.0, align_time=300.0, gnss_time=10.0, gnss_runs=2)
    fig = va.fig_hand_over(h)
    assert len(fig.axes) == 2 and len(fig.axes[0].get_lines()) == 2 + 3
