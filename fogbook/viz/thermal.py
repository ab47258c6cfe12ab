"""Figures of the thermal test and its compensation (notebook 01, Book §1.1.3).

Every function returns a matplotlib Figure and never calls ``plt.show()``.
"""
from __future__ import annotations

import numpy as np

from ..sim.thermal import ThermalRecord
from ..thermal import ThermalModel
from ..units import DEG_PER_H, HOUR
from ..validate import as_array, check_int, check_positive
from .style import loglog_grid, new_figure

__all__ = ["plot_thermal_test", "plot_thermal_allan"]


def _running_mean(x: np.ndarray, n: int) -> np.ndarray:
    c = np.concatenate([[0.0], np.cumsum(x)])
    out = (c[n:] - c[:-n]) / n
    return np.concatenate([np.full(n // 2, np.nan), out, np.full(x.size - out.size - n // 2, np.nan)])


def plot_thermal_test(record: ThermalRecord, model: ThermalModel, *, rate=None, run: int = 0,
                      smooth_s: float = 300.0):
    """Thermal test through time, before and after compensation.

    Three panels: (a) chamber and coil temperature; (b) the output minus the input rate (a running mean),
    the simulated thermal bias and the fitted model's bias; (c) the compensated rate minus the input, same
    running mean.

    Parameters
    ----------
    record : fogbook.sim.thermal.ThermalRecord
        The simulated thermal test.
    model : fogbook.thermal.ThermalModel
        The fitted compensation model.
    rate : array_like, optional
        The dT/dt the model uses (K/s); default the record's exact one.
    run : int
        Which run of the record to draw.
    smooth_s : float
        Length of the running mean (s).

    Returns
    -------
    matplotlib.figure.Figure
        The three-panel figure.

    Raises
    ------
    TypeError
        If ``record`` is not a ``ThermalRecord`` or ``model`` not a ``ThermalModel``.
    """
    if not isinstance(record, ThermalRecord) or not isinstance(model, ThermalModel):
        raise TypeError("plot_thermal_test needs a ThermalRecord and a ThermalModel")
    out = np.atleast_2d(record.output)[check_int(run, "run", minimum=0)]
    rate = record.temperature_rate if rate is None else as_array(rate, "rate", ndim=1, shape=(out.size,))
    n = max(1, int(round(check_positive(smooth_s, "smooth_s") * record.fs)))
    hours = record.t / HOUR
    fig, (a1, a2, a3) = new_figure(3, 1, figsize=(10, 8), sharex=True)
    a1.plot(hours, record.chamber, label="chamber")
    a1.plot(hours, record.temperature, label="coil (temperature sensor)")
    a1.set_ylabel("temperature (°C)")
    a1.legend(fontsize=8)
    a1.set_title("thermal test: ramps at 1 °C/min and soaks")
    a2.plot(hours, _running_mean(out - record.input_rate, n) / DEG_PER_H, color="0.6",
            label=f"output − input, {smooth_s:.0f} s mean")
    a2.plot(hours, (record.thermal_bias + record.scale_factor * record.input_rate) / DEG_PER_H,
            label="simulated thermal error")
    model_err = model.bias(record.temperature, rate) + model.scale_factor(record.temperature) * record.input_rate
    a2.plot(hours, model_err / DEG_PER_H, "--", label="fitted model")
    a2.set_ylabel("rate error (°/h)")
    a2.legend(fontsize=8)
    comp = model.compensate(out, record.temperature, rate) - record.input_rate
    a3.plot(hours, _running_mean(comp, n) / DEG_PER_H, color="C2", label=f"compensated − input, {smooth_s:.0f} s mean")
    a3.axhline(0.0, color="k", lw=0.8)
    a3.set_ylabel("rate error (°/h)")
    a3.set_xlabel("time (h)")
    a3.legend(fontsize=8)
    return fig


def plot_thermal_allan(taus, curves: dict, closed_form=None, *, title: str = ""):
    """Allan deviation (°/h) before and after compensation.

    Each curve is drawn as the ensemble's square root of the mean Allan variance (line) and its min-max range
    (shaded).

    Parameters
    ----------
    taus : array_like
        Cluster times (s).
    curves : dict of str to array_like
        Label → Allan deviations (rad/s), shape (runs, n_tau).
    closed_form : array_like, optional
        (n_tau,) the gyro's own noise (rad/s), drawn dashed.
    title : str
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        If a curve does not have one column per tau.
    """
    t = as_array(taus, "taus", ndim=1)
    fig, ax = new_figure(figsize=(7, 4.5))
    for i, (label, adev) in enumerate(curves.items()):
        a = np.atleast_2d(as_array(adev, label, ndim=(1, 2)))
        if a.shape[1] != t.size:
            raise ValueError(f"curves[{label!r}] must have one column per tau ({t.size}), got {a.shape[1]}")
        color = f"C{i}"
        ax.fill_between(t, a.min(axis=0) / DEG_PER_H, a.max(axis=0) / DEG_PER_H, color=color, alpha=0.2)
        ax.plot(t, np.sqrt(np.mean(a**2, axis=0)) / DEG_PER_H, "o-", color=color, ms=3,
                label=f"{label} ({a.shape[0]} runs)")
    if closed_form is not None:
        ax.plot(t, as_array(closed_form, "closed_form", ndim=1, shape=(t.size,)) / DEG_PER_H, "k--",
                label="gyro noise alone (closed form)")
    loglog_grid(ax)
    ax.set_xlabel("τ (s)")
    ax.set_ylabel("Allan deviation (°/h)")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    return fig
