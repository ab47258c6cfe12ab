"""Figures and the sway / alignment-time explorer of chapters 3 and 5 (Book §3.1–§3.3, §5.2–§5.5).

Figure functions return a :class:`matplotlib.figure.Figure` and never show it. The explorer
:class:`AlignmentExplorer` follows :class:`fogbook.viz.explorer.Explorer`: sliders for the sway
amplitude (deg) and the alignment time (s), a pure :meth:`AlignmentExplorer.update` that moves
the artists in place and returns the attitude errors of each method.
"""
from __future__ import annotations

from dataclasses import dataclass

import matplotlib.patches as mpatches
import numpy as np

from .. import alignment as al
from ..earth import earth_rate_n
from ..rotation import dcm_from_euler, dcm_from_quat, dcm_from_rotvec
from ..sim import AccelSpec, FogSpec, Imu
from ..studies import alignment as study
from ..studies import integration as integration_study
from ..units import DEG, from_si
from ..validate import check_in_range
from .explorer import Explorer, SliderSpec
from .style import loglog_grid, new_figure

__all__ = [
    "fig_instantaneous",
    "fig_sway_windows",
    "fig_settling_step",
    "fig_gyro_model_navigation",
    "fig_sampling",
    "fig_fine_alignment",
    "fig_method_histories",
    "fig_free_inertial",
    "fig_self_align_flow",
    "fig_gravity_cone",
    "fig_moving_base_coarse",
    "fig_moving_base_ensemble",
    "fig_hand_over",
    "ExplorerResult",
    "AlignmentExplorer",
]

_COLORS = {"static": "C0", "sway": "C1", "inertial": "C2"}
_LABELS = {"static": "static (mean)", "sway": "sway-compensated", "inertial": "inertial-frame"}
#: s between the explorer's history points: the slider's step, except for the sway method, which re-aligns
#: the whole record up to each point (its other times are aligned when the slider reaches them)
_HISTORY_STEP = {"static": 10.0, "sway": 30.0, "inertial": 10.0}
_LATITUDE = 34.0 * DEG    # of the explorer's swaying base


def fig_instantaneous(t, err):
    """Attitude error of the instantaneous (short-window) analytic alignment against time (Book §3.1.2).

    Parameters
    ----------
    t : array_like
        Times (s).
    err : (n, 3) array_like
        Attitude errors [phi_E, phi_N, phi_U] (rad).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(2, 1, figsize=(8, 5), sharex=True)
    a = from_si(np.asarray(err), "arcsec")
    axes[0].plot(t, a[:, 0], label="φ_E")
    axes[0].plot(t, a[:, 1], label="φ_N")
    axes[0].set_ylabel("level error (arcsec)")
    axes[0].legend(fontsize="small")
    axes[1].plot(t, from_si(np.asarray(err)[:, 2], "deg"), color="C3")
    axes[1].set_ylabel("heading error φ_U (deg)")
    axes[1].set_xlabel("time (s)")
    return fig


def fig_sway_windows(s):
    """RMS attitude error of each coarse method against the window length (Book §3.1.4).

    Parameters
    ----------
    s : fogbook.studies.alignment.SwayStudy
        The study.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(1, 2, figsize=(10, 3.8))
    rms = from_si(s.rms(), "arcsec")
    for i, m in enumerate(s.methods):
        axes[0].plot(s.durations, np.hypot(rms[i, :, 0], rms[i, :, 1]), "o-", color=_COLORS[m], label=_LABELS[m])
        axes[1].plot(s.durations, rms[i, :, 2], "o-", color=_COLORS[m], label=_LABELS[m])
    pred = from_si(np.sqrt(np.mean(s.net_sway_heading**2, axis=0)), "arcsec")
    axes[1].plot(s.durations, pred, "k--", label="-Δ_E/(T Ω cos L)")
    for ax, lab in zip(axes, ("level error RMS (arcsec)", "heading error RMS (arcsec)")):
        loglog_grid(ax)
        ax.set_xlabel("alignment time T (s)")
        ax.set_ylabel(lab)
    axes[1].legend(fontsize="small")
    return fig


def fig_settling_step(s):
    """Someone gets in (Book §3.1.2/§3.1.4): the level and heading errors a step adds to each method.

    Left, the 1-s instantaneous level error through the step; middle, the heading error of each method
    against T with -Delta_E/(T W cos L) and its full form; right, the level error the step adds to each method
    with the static mean's lag (t_mid/T) ``|Delta_h|`` (log axes: values below 0.1 arcsec heading / 0.01
    arcsec level are drawn at that floor).

    Parameters
    ----------
    s : fogbook.studies.alignment.StepStudy
        The study.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(1, 3, figsize=(13, 3.8))
    t0, dur = s.step[0], s.step[1]
    near = (s.t_inst > t0 - 20.0) & (s.t_inst < t0 + dur + 20.0)
    lvl = from_si(s.inst_err[near, :2], "arcsec")
    axes[0].plot(s.t_inst[near], lvl[:, 0], ".-", label="φ_E")
    axes[0].plot(s.t_inst[near], lvl[:, 1], ".-", label="φ_N")
    axes[0].axvspan(t0, t0 + dur, color="0.85", label="step")
    axes[0].set_xlabel("time (s)")
    axes[0].set_ylabel("1-s level error (arcsec)")
    axes[0].legend(fontsize="x-small")
    eff = from_si(s.step_effect(), "arcsec")
    for i, m in enumerate(s.methods):
        axes[1].plot(s.durations, np.maximum(np.abs(from_si(s.errors[i, :, 2], "arcsec")), 1e-1), "o-",
                     color=_COLORS[m], label=_LABELS[m])
        axes[2].plot(s.durations, np.maximum(np.hypot(eff[i, :, 0], eff[i, :, 1]), 1e-2), "o-", color=_COLORS[m],
                     label=_LABELS[m])
    axes[1].plot(s.durations, np.abs(from_si(s.predicted_heading(), "arcsec")), "k:", label="|Δ_E|/(T Ω cos L)")
    axes[1].plot(s.durations, np.abs(from_si(s.predicted_heading_full(), "arcsec")), "k--", label="full form")
    axes[2].plot(s.durations, from_si(s.predicted_level_lag(), "arcsec"), "k--", label="(t_mid/T)|Δ_h|")
    for ax, lab in zip(axes[1:], ("|heading error| with the step (arcsec)", "level error added by the step (arcsec)")):
        loglog_grid(ax)
        ax.set_xlabel("alignment time T (s)")
        ax.set_ylabel(lab)
        ax.legend(fontsize="x-small")
    return fig


def fig_gyro_model_navigation(s, run: int = 0):
    """Markov gyro truth integrated with both filter models (Book §3.4).

    Heading error and horizontal position error of run ``run`` with each filter's ±3σ; the GNSS outage shaded.

    Parameters
    ----------
    s : fogbook.studies.integration.GyroModelNavStudy
        The study.
    run : int
        Which run to draw.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(2, 2, figsize=(11, 6), sharex=True)
    for j, m in enumerate(integration_study.MODELS):
        key = ("markov", m)
        he = from_si(s.heading_err[key][run], "arcmin")
        hs = from_si(s.heading_sigma[key][run], "arcmin")
        axes[0, j].plot(s.t, he, color="C3", lw=1, label="φ_U error")
        axes[0, j].fill_between(s.t, -3 * hs, 3 * hs, color="C0", alpha=0.2, label="±3σ (filter)")
        pe = np.hypot(*s.pos_err[key][run].T)
        ps = np.hypot(*s.pos_sigma[key][run].T)
        axes[1, j].plot(s.t, pe, color="C3", lw=1, label="|horizontal error|")
        axes[1, j].plot(s.t, 3 * ps, color="C0", label="3σ (filter, horizontal)")
        axes[1, j].set_yscale("log")
        axes[0, j].set_title(f"truth: Markov gyro · filter: {m} model", fontsize="medium")
        for ax in axes[:, j]:
            ax.axvspan(*s.outage, color="0.9", zorder=0)
        axes[1, j].set_xlabel("time (s; GNSS outage shaded)")
    axes[0, 0].set_ylabel("heading error (arcmin)")
    axes[1, 0].set_ylabel("horizontal position (m)")
    axes[0, 0].legend(fontsize="x-small", loc="upper right")
    axes[1, 0].legend(fontsize="x-small", loc="upper left")
    return fig


def fig_sampling(s):
    """Inertial-frame alignment error against the sampling interval, per coning order (Book §5.4).

    Parameters
    ----------
    s : fogbook.studies.alignment.SamplingStudy
        The study.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = new_figure(figsize=(6, 4))
    for j, n in enumerate(s.n_samples):
        ax.plot(1.0 / s.fs, from_si(s.errors[:, j], "arcsec"), "o-", label=f"{n}-sample (slope {s.orders()[j]:.2f})")
    loglog_grid(ax)
    ax.set_xlabel("sampling interval (s)")
    ax.set_ylabel("max |φ| after alignment (arcsec)")
    ax.legend(fontsize="small")
    return fig


def fig_fine_alignment(f):
    """True attitude error and the filter's 1σ during fine alignment, with the predicted limits.

    Parameters
    ----------
    f : fogbook.studies.alignment.FineStudy
        The study.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(3, 1, figsize=(8, 7), sharex=True)
    err = from_si(f.err, "arcsec")
    sig = from_si(f.result.fine.sigma[:, :3], "arcsec")
    lim = from_si(f.limit, "arcsec")
    for i, (ax, name) in enumerate(zip(axes, ("φ_E", "φ_N", "φ_U"))):
        ax.plot(f.t, err[:, i], label=f"{name} true error")
        ax.plot(f.t, lim[i] + sig[:, i], "k:", lw=0.8, label="limit ± 1σ")
        ax.plot(f.t, lim[i] - sig[:, i], "k:", lw=0.8)
        ax.axhline(lim[i], color="C3", ls="--", lw=1, label="predicted limit")
        ax.set_ylabel(f"{name} (arcsec)")
        ax.legend(fontsize="x-small", loc="upper right")
    axes[0].set_ylim(lim[0] - 60, lim[0] + 60)
    axes[1].set_ylim(lim[1] - 60, lim[1] + 60)
    axes[2].set_ylim(lim[2] - 1500, lim[2] + 1500)
    axes[-1].set_xlabel("time (s)")
    return fig


def fig_method_histories(results: dict):
    """Pitch, roll and yaw against time for each alignment method.

    Parameters
    ----------
    results : dict
        Method → its alignment result (``RealAlignment.results``).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(3, 1, figsize=(8, 7), sharex=True)
    for name, r in results.items():
        if isinstance(r, al.SelfAlignResult):
            t, e = r.fine.t, r.fine.euler_history
        else:
            t, e = r.t, r.euler_history
        for i in range(3):
            axes[i].plot(t, from_si(e[:, i], "deg"), label=name, lw=1)
    for ax, name in zip(axes, ("pitch (deg)", "roll (deg)", "yaw (deg)")):
        ax.set_ylabel(name)
    final = np.array([r.euler for r in results.values() if not isinstance(r, al.SelfAlignResult)])
    centre = from_si(np.median(final, axis=0), "deg")
    axes[0].set_ylim(centre[0] - 0.3, centre[0] + 0.3)
    axes[1].set_ylim(centre[1] - 0.3, centre[1] + 0.3)
    axes[2].set_ylim(-100, -70)
    axes[0].legend(fontsize="x-small", ncol=2)
    axes[-1].set_xlabel("time (s)")
    return fig


def fig_free_inertial(nav, t_align: float):
    """Free-inertial velocity and position drift of a navigation after alignment.

    Parameters
    ----------
    nav : fogbook.strapdown.NavResult
        The navigation.
    t_align : float
        When the alignment ended (s).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(2, 1, figsize=(8, 5.5), sharex=True)
    axes[0].plot(nav.t, nav.vel_n[:, 0], label="v_E")
    axes[0].plot(nav.t, nav.vel_n[:, 1], label="v_N")
    axes[0].set_ylabel("velocity (m/s)")
    axes[0].legend(fontsize="small")
    from_start = study.position_drift_m(nav)
    axes[1].plot(nav.t, from_start[:, 0], label="east")
    axes[1].plot(nav.t, from_start[:, 1], label="north")
    axes[1].plot(nav.t, np.hypot(from_start[:, 0], from_start[:, 1]), "k", label="horizontal")
    axes[1].set_ylabel("position drift (m)")
    axes[1].set_xlabel(f"time (s; alignment ended at {t_align:.0f} s)")
    axes[1].legend(fontsize="small")
    return fig


def fig_self_align_flow():
    """Software flow of the self-aligning INS (Book §5.5.2) as a block diagram.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = new_figure(figsize=(9, 3.2))
    ax.set_axis_off()
    boxes = [("IMU increments\nΔθ, Δv (100 Hz)", 0.02), ("coarse: inertial frame\nC_b^ib0 (coning) · V fit", 0.22),
             ("fine: Kalman\nφ, δv, ε, ∇ · z = v", 0.44), ("hand-over\nC_bn, ε̂, ∇̂", 0.66),
             ("navigation\nstrapdown.navigate", 0.84)]
    for text, x in boxes:
        ax.add_patch(mpatches.FancyBboxPatch((x, 0.35), 0.15, 0.3, boxstyle="round,pad=0.01", fc="#eef3fb", ec="k"))
        ax.text(x + 0.075, 0.5, text, ha="center", va="center", fontsize=8)
    for (_, x0), (_, x1) in zip(boxes[:-1], boxes[1:]):
        ax.annotate("", xy=(x1, 0.5), xytext=(x0 + 0.15, 0.5), arrowprops=dict(arrowstyle="->"))
    ax.text(0.295, 0.2, "t < T_c (60 s)", ha="center", fontsize=8)
    ax.text(0.515, 0.2, "T_c < t < T (feedback φ, δv)", ha="center", fontsize=8)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    return fig


def fig_gravity_cone(lat: float = 34.0 * DEG, hours: float = 24.0):
    """Gravity's apparent motion in the inertial frame i_n0 over a day: a cone about the Earth axis (Book §5.2.1).

    Parameters
    ----------
    lat : float
        Latitude (rad).
    hours : float
        Time span (h).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = new_figure(figsize=(5, 5), subplot_kw={"projection": "3d"})
    t = np.linspace(0, hours * 3600.0, 200)
    C_n_in0 = dcm_from_rotvec(t[:, None] * earth_rate_n(lat))
    g = C_n_in0 @ np.array([0.0, 0.0, 1.0])
    ax.plot(g[:, 0], g[:, 1], g[:, 2])
    ax.quiver(0, 0, 0, 0, np.cos(lat), np.sin(lat), color="k")
    ax.set_xlabel("E (i_n0)")
    ax.set_ylabel("N")
    ax.set_zlabel("U")
    return fig


# ----------------------------------------------------------------------------------------- explorer
@dataclass(frozen=True)
class ExplorerResult:
    """Attitude errors after ``align_time_s`` for each method.

    Attributes
    ----------
    amplitude_deg : float
        Sway amplitude (deg).
    align_time_s : float
        Alignment time (s).
    errors : dict
        Method → [phi_E, phi_N, phi_U] (rad).
    """

    amplitude_deg: float
    align_time_s: float
    errors: dict

    def __str__(self) -> str:
        return "  ".join(f"{_LABELS[k]}: level {from_si(np.hypot(*v[:2]), 'arcsec'):.1f}\", "
                         f"heading {from_si(abs(v[2]), 'arcsec'):.0f}\"" for k, v in self.errors.items())


class AlignmentExplorer(Explorer):
    """Sway amplitude and alignment time against the attitude error of the three coarse methods.

    A swaying base (pitch/roll/yaw sway of the slider's amplitude at 8, 10, 12 s periods) carries
    an IMU with a 0.01 deg/h gyro bias and 50 ug accelerometer bias (fixed seed). The left panel
    shows each method's heading error against alignment time (estimate from the data up to t),
    the right the final level and heading errors as bars. Each amplitude's record is simulated and
    aligned once (history every 10 s, the sway method every 30 s; :meth:`warm_up` does all 21 slider
    positions before the widget shows), so an alignment-time move reads the history, and the sway
    method aligns the record's first T s once for times between its points.

    Parameters
    ----------
    fs : float
        IMU rate (Hz).
    seed : int
        Seed of the simulated records.
    """

    figsize = (9.0, 3.6)
    max_time = 300.0

    def __init__(self, fs: float = 20.0, seed: int = 3):
        self.fs = fs
        self.seed = seed
        self._cache: dict = {}
        self._finals: dict = {}
        self._imu = Imu(gyro=FogSpec(bias_deg_h=0.01, arw_deg_sqrt_h=0.001), accel=AccelSpec(bias_ug=50.0))
        super().__init__()

    def sliders(self) -> dict[str, SliderSpec]:
        return {"amplitude_deg": SliderSpec(2.0, 0.0, 10.0, step=0.5, label="sway amplitude (deg)"),
                "align_time_s": SliderSpec(120.0, 30.0, self.max_time, step=10.0, label="alignment time (s)",
                                           continuous_update=False)}

    def build(self, fig) -> None:
        self._ax_t, self._ax_b = fig.subplots(1, 2, width_ratios=(2, 1))
        self._lines = {m: self._ax_t.plot([], [], color=_COLORS[m], label=_LABELS[m])[0] for m in study.METHODS}
        self._ax_t.set_yscale("log")
        self._ax_t.set_xlim(0, self.max_time)
        self._ax_t.set_ylim(1e-1, 1e5)
        self._ax_t.set_xlabel("time (s)")
        self._ax_t.set_ylabel("|heading error| (arcsec)")
        self._ax_t.legend(fontsize="x-small", loc="upper right")
        self._marker = self._ax_t.axvline(0.0, color="k", ls=":")
        x = np.arange(len(study.METHODS))
        self._bars_l = self._ax_b.bar(x - 0.2, np.ones(x.size), 0.4, label="level")
        self._bars_h = self._ax_b.bar(x + 0.2, np.ones(x.size), 0.4, label="heading")
        self._ax_b.set_yscale("log")
        self._ax_b.set_ylim(1e-1, 1e5)
        self._ax_b.set_xticks(x, ["static", "sway-c.", "inertial"])
        self._ax_b.set_ylabel("final error (arcsec)")
        self._ax_b.legend(fontsize="x-small")

    def _runs(self, amplitude_deg: float) -> tuple:
        """Truth, IMU data and each method's run over the whole record (history every 10 s, sway every
        30 s) for one amplitude; kept for every amplitude seen (the slider has 21 positions)."""
        key = round(amplitude_deg, 6)
        if key not in self._cache:
            amp = (amplitude_deg, 0.8 * amplitude_deg, 0.5 * amplitude_deg)
            truth = study.ship_motion(self.max_time, self.fs, amp)
            data = self._imu.measure(truth, rng=self.seed)
            runs = {}
            for m in study.METHODS:
                r = study.run_method(m, data.dtheta, data.dv, data.dt, _LATITUDE, history_step=_HISTORY_STEP[m])
                idx = np.round(r.t * self.fs).astype(int)
                hist = al.attitude_error(dcm_from_euler(r.euler_history), dcm_from_quat(truth.q_bn[idx]))
                runs[m] = (r.t, hist)
            self._cache[key] = (truth, data, runs)
        return self._cache[key]

    def _final(self, amplitude_deg: float, n: int) -> dict:
        """Each method's attitude error (rad) from the first ``n`` samples: read off the history when
        n / fs is one of its times (the history point is the estimate from the data up to then),
        otherwise aligned on the spot (once per amplitude and time)."""
        truth, data, runs = self._runs(amplitude_deg)
        key = (round(amplitude_deg, 6), n)
        if key not in self._finals:
            C_true = dcm_from_quat(truth.q_bn[n])
            out = {}
            for m in study.METHODS:
                t, hist = runs[m]
                k = np.flatnonzero(np.isclose(t * self.fs, n))
                if k.size:
                    out[m] = hist[k[0]]
                else:
                    r = study.run_method(m, data.dtheta[:n], data.dv[:n], data.dt, _LATITUDE, history_step=n / self.fs)
                    out[m] = al.attitude_error(r.C_bn, C_true)
            self._finals[key] = out
        return self._finals[key]

    def warm_up(self) -> None:
        """Simulate and align every amplitude position of the slider once, and every alignment time at the
        default amplitude: no slider move waits for a simulation, and a time move at another
        amplitude aligns once (benchmarks/bench_browser.py times both kinds of move)."""
        specs = self.sliders()
        amp, times = specs["amplitude_deg"], specs["align_time_s"]
        for amplitude in np.arange(amp.lo, amp.hi + amp.step / 2, amp.step):
            self._runs(float(amplitude))
        for t in np.arange(times.lo, times.hi + times.step / 2, times.step):
            self._final(amp.value, int(round(t * self.fs)))

    def update(self, *, amplitude_deg: float, align_time_s: float) -> ExplorerResult:
        """Move the heading curves' marker and the bars to the amplitude and alignment time.

        Parameters
        ----------
        amplitude_deg : float
            Sway amplitude (deg), 0 to 10.
        align_time_s : float
            Alignment time (s), 30 to the record's length.

        Returns
        -------
        ExplorerResult
            Each method's final errors.
        """
        check_in_range(amplitude_deg, "amplitude_deg", 0.0, 10.0)
        check_in_range(align_time_s, "align_time_s", 30.0, self.max_time)
        _, _, runs = self._runs(amplitude_deg)
        n = int(round(align_time_s * self.fs))
        errors = self._final(amplitude_deg, n)
        for i, m in enumerate(study.METHODS):
            t, hist = runs[m]
            shown = t < n / self.fs - 1e-9
            # the history before the alignment time, ending at the estimate at that time
            line_t = np.append(t[shown], n / self.fs)
            line_err = np.append(hist[shown, 2], errors[m][2])
            self._lines[m].set_data(line_t, np.maximum(from_si(np.abs(line_err), "arcsec"), 1e-1))
            err = errors[m]
            self._bars_l[i].set_height(max(from_si(np.hypot(err[0], err[1]), "arcsec"), 1e-1))
            self._bars_h[i].set_height(max(from_si(abs(err[2]), "arcsec"), 1e-1))
        self._marker.set_xdata([align_time_s, align_time_s])
        return ExplorerResult(float(amplitude_deg), float(align_time_s), errors)

    def dynamic_artists(self) -> list:
        return [*self._lines.values(), self._marker, *self._bars_l, *self._bars_h]


def fig_moving_base_coarse(s):
    """RMS heading error of each coarse variant against the window on the 6-DOF moored ship (Book §5.4.1).

    The book's velocity vectors against the robust ones.

    Parameters
    ----------
    s : fogbook.studies.alignment.CoarseMotionStudy
        The study.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = new_figure(figsize=(7.5, 4.5))
    r = from_si(s.rms_heading(), "arcsec")
    for i, name in enumerate(s.variants):
        ax.semilogy(s.durations, r[i], marker="o", label=name, lw=1.2 if "present" in name else 1.8,
                    ls="--" if "present" in name else "-")
    ax.set_xlabel("coarse window (s)")
    ax.set_ylabel(f"RMS heading error over {len(s.seeds)} seas (arcsec)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="x-small")
    return fig


def fig_moving_base_ensemble(ensembles: dict):
    """Final heading error of each run against the filter's own ±3σ.

    Parameters
    ----------
    ensembles : dict
        Label → :class:`fogbook.studies.alignment.MovingBaseEnsemble`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(1, len(ensembles), figsize=(3.6 * len(ensembles), 4), sharey=False, squeeze=False)
    for ax, (label, e) in zip(axes[0], ensembles.items()):
        err, sig = from_si(e.err[:, 2], "arcsec"), from_si(e.sigma[:, 2], "arcsec")
        k = np.arange(err.size)
        ax.fill_between(k, -3 * sig, 3 * sig, color="0.85", step="mid", label="±3σ (filter)")
        ax.plot(k, err, "o", ms=4, color="C3" if e.method == "present" else "C0", label="φ_U")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_title(label, fontsize="small")
        ax.set_xlabel("run (seed)")
    axes[0][0].set_ylabel("heading error φ_U (arcsec)")
    axes[0][0].legend(fontsize="x-small")
    return fig


def fig_hand_over(s):
    """Free-inertial position error after self-alignment against the phi-angle model's prediction (Book §5.5).

    The ensemble's RMS against the prediction from the alignment covariance, with and without its cross terms.

    Parameters
    ----------
    s : fogbook.studies.alignment.HandOverStudy
        The study.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(1, 2, figsize=(10, 4), sharey=True)
    t = s.t / 60.0
    for i, (ax, name) in enumerate(zip(axes, ("east", "north"))):
        rms = np.sqrt(np.mean(s.pos_err[:, :, i] ** 2, axis=0))
        ax.plot(t, np.abs(s.pos_err[:, :, i]).T, color="0.8", lw=0.6)
        ax.plot(t, rms, "k", lw=2, label=f"RMS of {len(s.seeds)} runs")
        ax.plot(t, np.sqrt(np.mean(s.sigma[:, :, i] ** 2, axis=0)), "C0--", lw=2, label="φ-model, full P0")
        ax.plot(t, np.sqrt(np.mean(s.sigma_diag[:, :, i] ** 2, axis=0)), "C1:", lw=2, label="φ-model, diagonal P0")
        ax.set_title(f"{name} position error", fontsize="small")
        ax.set_xlabel("time since hand-over (min)")
    axes[0].set_ylabel("|error| (m)")
    axes[0].legend(fontsize="x-small")
    return fig
