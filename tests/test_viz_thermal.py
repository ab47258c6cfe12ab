"""Headless tests of the notebook-01 thermal figures (fogbook.viz.thermal)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from fogbook import thermal  # noqa: E402
from fogbook.sim import FogSpec  # noqa: E402
from fogbook.sim.thermal import ThermalSpec, ramp_soak_profile, simulate_thermal_test  # noqa: E402
from fogbook.viz.thermal import plot_thermal_allan, plot_thermal_test  # noqa: E402


def test_thermal_figures_draw_the_record_and_the_curves():
    """The test figure has three panels (temperatures, thermal error with the model, compensated rate); the Allan
    figure one line per label plus the closed form, and refuses curves on another tau grid."""
    profile = ramp_soak_profile(20.0, [(0.0, 1.0, 20.0)])
    spec = ThermalSpec(bias_deg_h_per_degC=0.002, shupe_deg_h_per_degC_per_min=0.05, time_constant_s=100.0)
    rec = simulate_thermal_test(FogSpec(arw_deg_sqrt_h=0.005), spec, profile, 1.0, seeds=(1, 2))
    model = thermal.fit_thermal_model(rec.output[0], rec.temperature, rec.temperature_rate, bias_degree=1)
    fig = plot_thermal_test(rec, model, run=1)
    assert isinstance(fig, Figure) and len(fig.axes) == 3
    assert len(fig.axes[1].lines) == 3
    plt.close(fig)
    taus = np.array([1.0, 10.0, 100.0])
    fig = plot_thermal_allan(taus, {"raw": np.ones((2, 3)), "compensated": 0.5 * np.ones((2, 3))}, np.ones(3) * 0.1)
    assert len(fig.axes[0].lines) == 3
    plt.close(fig)
    with pytest.raises(ValueError, match="one column per tau"):
        plot_thermal_allan(taus, {"raw": np.ones((2, 4))})
    with pytest.raises(TypeError, match="ThermalRecord"):
        plot_thermal_test(model, rec)
