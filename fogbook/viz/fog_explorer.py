"""Interactive error-term explorer for notebook 01 (Book §1.2.2), on the :class:`~fogbook.viz.explorer.Explorer` base.

Sliders for the angle random walk N, the bias instability B and the gyro sampling time dt
drive two panels: a stretch of the simulated gyro output in time (noise per sample grows
as N / sqrt(dt)) and its Allan deviation with the closed form (which does not depend on dt:
the Allan curve describes the sensor, not the sampling). The record is simulated with a
fixed seed so that moving a slider changes only what the slider controls; artists are
moved in place and one PNG per update goes into the widget's image (no figure registered with
pyplot, so a later ``plt.show()`` cannot print it again). The τ axis is fixed (from half the
smallest dt to the record length), so moving dt shifts the curve's start along it; the other limits
move only when the curves leave them (:func:`~fogbook.viz.explorer.sticky_log_limits`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter, NullLocator

from ..allan import allan_deviation
from ..sim.errors import FogSpec, allan_closed_form, simulate_gyro_error
from ..units import DEG_PER_H
from ..validate import check_nonnegative, check_positive
from .explorer import Explorer, SliderSpec, sticky_log_limits, sticky_span
from .style import compact_ticks, loglog_grid

__all__ = ["AllanExplorer", "ExplorerState"]

_MIN_SAMPLES = 16


def _decade_label(value: float, _pos=None) -> str:
    """Tick label of a decade as plain text ("0.01", "1", "100", "1e-05")."""
    return f"{value:g}"


@dataclass(frozen=True)
class ExplorerState:
    """What the explorer shows after an update: the spec, the Allan curve and its closed form (deg/h).

    Attributes
    ----------
    spec : fogbook.sim.FogSpec
        The gyro the sliders describe.
    dt : float
        Sampling interval (s).
    taus : numpy.ndarray
        Cluster times (s).
    adev_deg_h : numpy.ndarray
        Allan deviation of the simulated record (deg/h).
    model_deg_h : numpy.ndarray
        Its closed form for the spec (deg/h).
    sample_std_deg_h : float
        Standard deviation of one sample (deg/h).
    """

    spec: FogSpec
    dt: float
    taus: np.ndarray
    adev_deg_h: np.ndarray
    model_deg_h: np.ndarray
    sample_std_deg_h: float

    def summary(self) -> str:
        """One line: the slider values and the per-sample standard deviation.

        Returns
        -------
        str
            The line.
        """
        return (f"N = {self.spec.arw_deg_sqrt_h:.3g} deg/sqrt(h), B = {self.spec.bias_instability_deg_h:.3g} deg/h, "
                f"dt = {self.dt:.3g} s: per-sample std {self.sample_std_deg_h:.3g} deg/h")


class AllanExplorer(Explorer):
    """ARW / bias-instability / sampling-time sliders over a simulated record and its Allan curve.

    Parameters
    ----------
    duration : float
        Record length (s) simulated on each update.
    seed : int
        Random seed used for every update.
    show_seconds : float
        Length of the time-series panel (s).
    """

    figsize = (8.4, 3.3)
    dpi = 90

    def __init__(self, duration: float = 1000.0, seed: int = 1, show_seconds: float = 60.0) -> None:
        self.duration = check_positive(duration, "duration")
        self.show_seconds = check_positive(show_seconds, "show_seconds")
        self.seed = seed
        super().__init__()

    def sliders(self) -> dict[str, SliderSpec]:
        return {
            "arw_deg_sqrt_h": SliderSpec(0.01, 1e-4, 1.0, log=True, step=0.05, label="N (°/√h)",
                                         continuous_update=False),
            "bias_instability_deg_h": SliderSpec(0.01, 1e-4, 1.0, log=True, step=0.05, label="B (°/h)",
                                                 continuous_update=False),
            "dt_s": SliderSpec(0.1, 0.01, 1.0, log=True, step=0.05, label="dt (s)", continuous_update=False),
        }

    def build(self, fig) -> None:
        a1, a2 = fig.subplots(1, 2)
        # above the spines (z-order 2.5), where a blitted frame draws it too: the trace starts on the left spine
        (self._trace,) = a1.plot([], [], lw=0.6, zorder=2.6)
        a1.set_xlabel("time (s)")
        a1.set_ylabel("gyro output error (°/h)")
        a1.set_xlim(0, self.show_seconds)
        compact_ticks(a1.yaxis)
        # the label at a fixed distance (room for five-character ticks): wider tick labels never move it,
        # so a slider frame never has to lay the figure out again
        a1.yaxis.set_label_coords(-0.15, 0.5)
        (self._est,) = a2.plot([], [], "o", ms=3, label="simulated")
        (self._model,) = a2.plot([], [], "-", label="closed form (eqs. 1-4, 1-6)")
        loglog_grid(a2, minor=False)
        for axis in (a2.xaxis, a2.yaxis):   # plain-text decade labels: mathtext labels cost ~5 ms each per frame
            axis.set_major_locator(LogLocator(base=10.0, numticks=8))
            axis.set_major_formatter(FuncFormatter(_decade_label))
            axis.set_minor_locator(NullLocator())
            axis.set_minor_formatter(NullFormatter())
        a2.set_xlabel("τ (s)")
        a2.set_ylabel("Allan deviation (°/h)")
        a2.legend(loc="upper right", fontsize=8)
        self._axes = (a1, a2)
        self._title = fig.suptitle(" ", fontsize=9)
        a2.set_xlim(0.5 * self.sliders()["dt_s"].lo, 10.0 ** np.ceil(np.log10(self.duration)))
        a2.set_ylim(1e-4, 10.0)      # update() moves the y limits (seldom)

    def update(self, *, arw_deg_sqrt_h: float, bias_instability_deg_h: float, dt_s: float) -> ExplorerState:
        """Simulate a record for (N, B, dt), move both panels' artists (no drawing).

        Parameters
        ----------
        arw_deg_sqrt_h : float
            Angle random walk N (deg/sqrt(h)).
        bias_instability_deg_h : float
            Bias instability B (deg/h).
        dt_s : float
            Sampling interval (s).

        Returns
        -------
        ExplorerState
            The spec, the Allan curve and its closed form.

        Raises
        ------
        ValueError
            If ``dt_s`` leaves too few samples in the record.
        """
        check_nonnegative(arw_deg_sqrt_h, "arw_deg_sqrt_h")
        check_nonnegative(bias_instability_deg_h, "bias_instability_deg_h")
        dt = check_positive(dt_s, "dt_s")
        spec = FogSpec(arw_deg_sqrt_h=arw_deg_sqrt_h, bias_instability_deg_h=bias_instability_deg_h,
                       bi_tau_min_s=1.0, bi_tau_max_s=1000.0)
        n = int(self.duration / dt)
        if n < _MIN_SAMPLES:
            raise ValueError(f"dt_s = {dt} gives fewer than {_MIN_SAMPLES} samples in {self.duration} s")
        y = simulate_gyro_error(spec, n, 1.0 / dt, rng=self.seed) / DEG_PER_H
        k = min(n, int(self.show_seconds / dt))
        self._trace.set_data(np.arange(k) * dt, y[:k])
        a1, a2 = self._axes
        span = sticky_span(a1.get_ylim()[1], float(np.max(np.abs(y[:k]))) if k else 1.0)
        a1.set_ylim(-span, span)
        res = allan_deviation(y, 1.0 / dt, taus="octave")
        model = allan_closed_form(spec, res.taus) / DEG_PER_H
        self._est.set_data(res.taus, res.adev)
        self._model.set_data(res.taus, model)
        positive = np.concatenate([res.adev, model])
        positive = positive[positive > 0]
        if positive.size:   # most slider moves keep the limits, so the frame is blitted
            a2.set_ylim(*sticky_log_limits(a2.get_ylim(), positive.min() / 2, positive.max() * 2))
        state = ExplorerState(spec=spec, dt=dt, taus=res.taus, adev_deg_h=res.adev, model_deg_h=model,
                              sample_std_deg_h=float(np.std(y)))
        self._title.set_text(state.summary())
        return state

    def describe(self, result: ExplorerState) -> str:
        return result.summary()

    def caption_artists(self) -> list:
        return [self._title]

    def dynamic_artists(self) -> list:
        return [self._trace, self._est, self._model, self._title]
