"""Figures and the detection explorer of chapter 6 (fault prediction; Book §6.1-§6.6).

Every function returns a :class:`matplotlib.figure.Figure` built with :func:`fogbook.viz.style.new_figure`
and never calls ``plt.show()``. :class:`DetectionExplorer` is a :class:`fogbook.viz.explorer.Explorer`:
a slider over the alarm threshold and a selection slider over the precomputed fault sizes move the
operating point on the ROC curve and report detection delay, false alarms and missed detections.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.patches import FancyBboxPatch

from ..fault import detection_statistics
from ..filters import chi2_bounds
from ..studies.fault import (BridgeDemo, ConsistencyStudy, DetectionScenario, DetectionStudy, StressChannels,
                             detection_study)
from ..validate import check_positive
from .explorer import Explorer, SliderSpec, widgets
from .style import new_figure

__all__ = [
    "taxonomy_figure",
    "outlier_figure",
    "fusion_figure",
    "grey_figure",
    "bridge_figure",
    "roc_figure",
    "tracking_figure",
    "nees_figure",
    "ChoiceSpec",
    "DetectionResult",
    "DetectionExplorer",
]

_TAXONOMY = {
    "by method": ["model-based:\nKF, strong tracking KF,\nstrong-tracking CDKF (§6.5)",
                  "signal processing / data:\ngrey models GM(1,1) (§6.3),\ntime series, outlier tests",
                  "knowledge-based:\nexpert rules, fuzzy logic",
                  "hybrid (§6.6):\ngrey + filter statistics"],
    "by object": ["component:\nFOG, accelerometer\n(stress tests, §6.2)",
                  "subsystem:\nSINS, GNSS receiver\n(§6.3, §6.4)",
                  "system level:\nFOG INS/GNSS\n(§6.5, §6.6)"],
    "by horizon": ["detection (now):\nchi-square, GLR",
                   "short-term prediction:\nnext fix / next step",
                   "trend prediction:\ntime to threshold"],
}


def taxonomy_figure():
    """The classes of system-level fault prediction (Book §6.1.3) as a three-branch tree.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = new_figure(figsize=(10, 4.6))
    ax.set_axis_off()
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    root = (0.5, 0.93)
    ax.text(*root, "system-level fault prediction · 系统级故障预测", ha="center", va="center", fontsize=11,
            bbox=dict(boxstyle="round", fc="0.92"))
    cols = len(_TAXONOMY)
    for i, (branch, leaves) in enumerate(_TAXONOMY.items()):
        x = (i + 0.5) / cols
        ax.annotate("", xy=(x, 0.80), xytext=root, arrowprops=dict(arrowstyle="->", color="0.4"))
        ax.text(x, 0.77, branch, ha="center", va="center", fontsize=10, weight="bold")
        for j, leaf in enumerate(leaves):
            y = 0.64 - j * 0.18
            box = FancyBboxPatch((x - 0.14, y - 0.07), 0.28, 0.14, boxstyle="round,pad=0.005", fc="white",
                                 ec="0.5", transform=ax.transAxes)
            ax.add_patch(box)
            ax.text(x, y, leaf, ha="center", va="center", fontsize=7.5)
    return fig


def outlier_figure(t_h, x, results: dict, planted=None):
    """A record with the points each outlier criterion rejects (one row per criterion; Book §6.2.1).

    Parameters
    ----------
    t_h : array_like
        Times (h).
    x : array_like
        The record.
    results : dict
        Criterion name → its :func:`fogbook.fault.reject_outliers` result.
    planted : array_like, optional
        Indices of the planted outliers, marked.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(len(results), 1, figsize=(8, 1.9 * len(results) + 0.6), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, (name, res) in zip(axes, results.items()):
        ax.plot(t_h, x, ".", ms=2.5, color="0.6", label="record")
        rej = ~res.kept
        ax.plot(t_h[rej], x[rej], "x", color="C3", ms=6, label=f"rejected ({res.n_rejected})")
        if planted is not None:
            ax.plot(t_h[planted], x[planted], "o", mfc="none", color="C0", ms=7, label="planted outlier")
        ax.set_ylabel("bias (deg/h)")
        ax.set_title(name, loc="left")
        ax.legend(loc="upper left", fontsize=7, ncol=3)
    axes[-1].set_xlabel("time (h)")
    return fig


def fusion_figure(ch: StressChannels, fused, mean):
    """Channels, their plain mean and the weighted adaptive fusion against the true bias (Book §6.2.2).

    Parameters
    ----------
    ch : fogbook.sim.stress.StressChannels
        The redundant channels and their true bias.
    fused : array_like
        The adaptive fusion.
    mean : array_like
        The plain mean of the channels.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, (a1, a2) = new_figure(1, 2, figsize=(10, 3.6))
    for i, row in enumerate(ch.value):
        a1.plot(ch.t_h, row, lw=0.6, alpha=0.6, label=f"channel {i + 1} ({ch.noise_deg_h[i]:.3g} deg/h)")
    a1.plot(ch.t_h, ch.true_bias, "k", lw=1.2, label="true bias")
    a1.set_xlabel("time (h)")
    a1.set_ylabel("bias (deg/h)")
    a1.legend(fontsize=7)
    a2.plot(ch.t_h, mean - ch.true_bias, lw=0.8, label="plain mean")
    a2.plot(ch.t_h, fused - ch.true_bias, lw=0.8, label="weighted adaptive fusion")
    a2.set_xlabel("time (h)")
    a2.set_ylabel("error (deg/h)")
    a2.legend(fontsize=7)
    return fig


def grey_figure(t, x, fits: dict, t_future=None, x_future=None, forecasts: dict | None = None):
    """Data, grey fits over the input points and their forecasts (Book §6.3).

    Parameters
    ----------
    t, x : array_like
        Times and values of the input points.
    fits : dict
        Model name → its fitted values at ``t``.
    t_future, x_future : array_like, optional
        Times and true values after the input.
    forecasts : dict, optional
        Model name → its forecasts at ``t_future``.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = new_figure(figsize=(8, 3.6))
    ax.plot(t, x, "ko", ms=4, label="data")
    if x_future is not None:
        ax.plot(t_future, x_future, "ks", mfc="none", ms=5, label="held-out data")
    for i, (name, fitted) in enumerate(fits.items()):
        line, = ax.plot(t, fitted, "-", lw=1, color=f"C{i}", label=f"{name} fit")
        if forecasts and name in forecasts:
            ax.plot(t_future, forecasts[name], "--", lw=1, color=line.get_color())
    ax.set_xlabel("index k")
    ax.legend(fontsize=7)
    return fig


def bridge_figure(demo: BridgeDemo):
    """Horizontal INS/GNSS error with raw, grey-bridged and excluded faulty fixes (Book §6.4).

    Parameters
    ----------
    demo : fogbook.studies.fault.BridgeDemo
        The three runs.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, (a1, a2) = new_figure(2, 1, figsize=(8, 5), sharex=True)
    a, b = demo.fault_window
    a1.plot(demo.t_fix, demo.check.stat, lw=0.8, label="grey residual statistic")
    a1.plot(demo.t_fix[demo.check.alarm], demo.check.stat[demo.check.alarm], "x", color="C3", ms=4,
            label="rejected")
    a1.set_yscale("log")
    a1.set_ylabel("statistic")
    a1.legend(fontsize=7)
    for name, e in (("raw fixes", demo.err_raw), ("grey-bridged fixes", demo.err_bridged),
                    ("rejected fixes left out", demo.err_excluded)):
        a2.plot(demo.t, e, lw=0.9, label=name)
    for ax in (a1, a2):
        ax.axvspan(a, b, color="0.9", zorder=0)
    a2.set_xlabel("time (s)")
    a2.set_ylabel("horizontal error (m)")
    a2.legend(fontsize=7)
    return fig


def roc_figure(studies: list):
    """ROC curves (detection rate against false-alarm rate) of each detector, one panel per fault (Book §6.6).

    Parameters
    ----------
    studies : list of fogbook.studies.fault.DetectionStudy
        One study per fault.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(1, len(studies), figsize=(3.4 * len(studies), 3.4), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, st in zip(axes, studies):
        for name, roc in st.roc.items():
            ax.plot(roc.false_alarm, roc.detection, ".-", ms=3, lw=1, label=f"{name} (AUC {roc.auc:.2f})")
        ax.set_xscale("log")
        ax.set_xlim(1e-3, 1)
        ax.set_title(f"{st.kind}, size {st.size:g}", loc="left")
        ax.set_xlabel("false alarms per fix")
        ax.legend(fontsize=7, loc="lower right")
    axes[0].set_ylabel(f"detected within {studies[0].horizon} fixes")
    return fig


def tracking_figure(t, truth, runs: dict, ylabel: str = "state"):
    """Estimates of several filters against the truth (e.g. the step recovery of §6.5.2).

    Parameters
    ----------
    t : array_like
        Times (s).
    truth : array_like
        The true state.
    runs : dict
        Filter name → its estimates at ``t``.
    ylabel : str
        Label of the y axis.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = new_figure(figsize=(8, 3.4))
    ax.plot(t, truth, "k", lw=1.2, label="truth")
    for name, est in runs.items():
        ax.plot(t, est, lw=0.9, label=name)
    ax.set_xlabel("step")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)
    return fig


def nees_figure(study: ConsistencyStudy, prob: float = 0.95, labels: dict | None = None):
    """Ensemble-mean NEES of each filter of a consistency study against time, with a consistent filter's band.

    The band is the two-sided ``prob`` interval of chi-square with len(states) x R degrees of freedom over R
    (Book §6.4.1).

    Parameters
    ----------
    study : fogbook.studies.fault.ConsistencyStudy
        The study.
    prob : float
        Probability of the band.
    labels : dict, optional
        Filter name → legend label.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    TypeError
        If ``study`` is not a ConsistencyStudy.
    """
    if not isinstance(study, ConsistencyStudy):
        raise TypeError(f"study must be a ConsistencyStudy, got {type(study).__name__}")
    labels = labels or {}
    dof, r = len(study.states), study.err.shape[0]
    lo, hi = chi2_bounds(dof, r, prob)
    fig, ax = new_figure(figsize=(8, 3.4))
    for m in study.runs:
        ax.semilogy(study.t, study.nees(m).mean(axis=0), lw=1, label=labels.get(m, m))
    ax.axhspan(lo, hi, color="0.85", zorder=0, label=f"{100 * prob:.0f} % band of a consistent filter ({r} runs)")
    ax.axhline(dof, color="0.5", lw=0.6)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"mean NEES ({dof} states)")
    ax.legend(fontsize=7)
    return fig


@dataclass(frozen=True)
class ChoiceSpec(SliderSpec):
    """A slider that offers only the values in ``options`` (an ipywidgets ``SelectionSlider``).

    For a parameter whose results were computed at a few values only (the fault sizes of the detection
    explorer): every position of the slider is one of them, so the readout never names a value that
    was not computed.

    Attributes
    ----------
    value : float
        The default value.
    lo, hi : float
        The range.
    log : bool
        Log scale (needs lo > 0).
    step : float or None
        Step of a linear slider.
    label : str
        Text shown beside it (units included).
    fmt : str
        The value readout, a ``str.format`` spec such as ``".3g"``.
    continuous_update : bool
        False updates on release only.
    options : tuple of float
        The values offered, increasing; ``lo``/``hi`` are the smallest and largest, ``value`` one of them.

    Raises
    ------
    ValueError
        If the options are not two or more finite increasing values, or value, lo, hi do not fit them.
    """

    options: tuple = ()

    def __post_init__(self) -> None:
        super().__post_init__()
        opts = tuple(float(o) for o in self.options)
        if len(opts) < 2 or not all(math.isfinite(o) for o in opts) or list(opts) != sorted(set(opts)):
            raise ValueError(f"ChoiceSpec.options must be two or more finite values in increasing order, "
                             f"got {self.options!r}")
        if self.value not in opts or self.lo != opts[0] or self.hi != opts[-1]:
            raise ValueError(f"ChoiceSpec: value {self.value} must be one of the options {opts}, lo and hi "
                             "their ends")
        object.__setattr__(self, "options", opts)

    def make(self, name: str):
        """The ipywidgets ``SelectionSlider`` over the options (labels formatted with ``fmt``).

        Parameters
        ----------
        name : str
            The parameter the slider sets.

        Returns
        -------
        ipywidgets.SelectionSlider
            The slider.
        """
        w = widgets()
        label = self.label or name
        width = 240 + 7 * len(label) + 60
        return w.SelectionSlider(options=[(format(o, self.fmt), o) for o in self.options], value=self.value,
                                 description=label, continuous_update=self.continuous_update,
                                 style={"description_width": "initial"},
                                 layout=w.Layout(width=f"{width}px", max_width="100%"))


@dataclass(frozen=True)
class DetectionResult:
    """What the explorer shows.

    Attributes
    ----------
    size : float
        Fault size.
    threshold : float
        Detection threshold.
    false_alarm, missed : dict
        Detector → false-alarm and missed-detection rate.
    delay : dict
        Detector → mean detection delay (fixes).
    """

    size: float
    threshold: float
    false_alarm: dict
    missed: dict
    delay: dict

    def __str__(self) -> str:
        rows = [f"fault size {self.size:g}, threshold {self.threshold:.3g}"]
        for k in self.false_alarm:
            rows.append(f"{k:<7s} false alarms {100 * self.false_alarm[k]:5.2f} %  missed {100 * self.missed[k]:5.1f} %"
                        f"  delay {self.delay[k]:.2f} fixes")
        return "\n".join(rows)


class DetectionExplorer(Explorer):
    """Threshold and fault-size sliders over precomputed detection studies (Book §6.6).

    Parameters
    ----------
    scenario : fogbook.studies.fault.DetectionScenario
        The runs.
    kind : str
        Fault kind.
    sizes : sequence of float
        Fault sizes precomputed (the size slider is a selection slider over exactly these; :meth:`update`
        refuses any other size), two or more, distinct and positive.
    detectors : sequence of str
        Which statistics to show.
    rng : numpy.random.Generator or int
        Source of the studies' faults.

    Raises
    ------
    ValueError
        For bad ``sizes`` or unknown ``detectors``.
    """

    figsize = (9.0, 3.6)

    def __init__(self, scenario: DetectionScenario, kind: str = "step", sizes=(2.0, 3.0, 5.0, 8.0, 12.0),
                 detectors=("chi2", "hybrid"), rng=1):
        self.sizes = np.asarray(sizes, float)
        if self.sizes.ndim != 1 or self.sizes.size < 2 or np.any(self.sizes <= 0):
            raise ValueError("sizes must hold at least 2 positive fault sizes")
        if np.unique(self.sizes).size != self.sizes.size:
            raise ValueError(f"sizes must be distinct, got {sizes!r}")
        self.sizes = np.sort(self.sizes)
        self.detectors = tuple(detectors)
        self.studies = [detection_study(scenario, kind, float(s), rng=rng) for s in self.sizes]
        unknown = set(self.detectors) - set(self.studies[0].stats)
        if unknown:
            raise ValueError(f"detectors {sorted(unknown)} unknown; known: {list(self.studies[0].stats)}")
        self.kind = kind
        super().__init__()

    def sliders(self):
        return {"threshold": SliderSpec(12.0, 2.0, 200.0, log=True, label="threshold"),
                # only the computed sizes: the readout always names the study shown
                "size": ChoiceSpec(float(self.sizes[len(self.sizes) // 2]), float(self.sizes[0]),
                                   float(self.sizes[-1]), label="fault size", fmt="g",
                                   options=tuple(float(s) for s in self.sizes))}

    def build(self, fig) -> None:
        self._ax_t, self._ax_r = fig.subplots(1, 2)
        st = self.studies[0]
        t = st.t_fix
        self._lines, self._rocs, self._points = {}, {}, {}
        for i, d in enumerate(self.detectors):
            self._lines[d], = self._ax_t.plot(t, np.zeros(t.size), lw=0.9, color=f"C{i}", label=f"{d} (median run)")
            self._rocs[d], = self._ax_r.plot([], [], lw=1, color=f"C{i}", label=d)
            self._points[d], = self._ax_r.plot([], [], "o", color=f"C{i}")
        self._thr = self._ax_t.axhline(1.0, color="k", ls="--", lw=0.8, label="threshold")
        self._ax_t.axvline(st.onset_s, color="C3", lw=0.8)
        self._ax_t.set_yscale("log")
        self._ax_t.set_ylim(0.1, 1e4)
        self._ax_t.set_xlabel("time (s)")
        self._ax_t.set_ylabel("statistic")
        self._ax_t.legend(fontsize=7, loc="upper left")
        self._ax_r.set_xscale("log")
        self._ax_r.set_xlim(1e-3, 1)
        self._ax_r.set_ylim(0, 1.02)
        self._ax_r.set_xlabel("false alarms per fix")
        self._ax_r.set_ylabel("detection rate")
        self._ax_r.legend(fontsize=7, loc="lower right")
        self._title = fig.suptitle("", fontsize=8)   # a figure text: blitted like the curves

    def update(self, *, threshold: float, size: float) -> DetectionResult:
        """Move the curves, the threshold line and the operating points to ``threshold`` and ``size``.

        Parameters
        ----------
        threshold : float
            Detection threshold, > 0.
        size : float
            Fault size; one of the computed sizes.

        Returns
        -------
        DetectionResult
            The rates and delays per detector.

        Raises
        ------
        ValueError
            If ``size`` was not computed.
        """
        threshold = check_positive(threshold, "threshold")
        size = check_positive(size, "size")
        j = int(np.argmin(np.abs(self.sizes - size)))
        if not math.isclose(float(self.sizes[j]), size, rel_tol=1e-9):
            raise ValueError(f"size {size:g} was not computed; the computed sizes are "
                             f"{', '.join(f'{s:g}' for s in self.sizes)}")
        st: DetectionStudy = self.studies[j]
        fa, miss, delay = {}, {}, {}
        for d in self.detectors:
            s = st.stats[d]
            self._lines[d].set_ydata(np.clip(np.median(s, axis=0), 1e-1, None))
            self._rocs[d].set_data(st.roc[d].false_alarm, st.roc[d].detection)
            r = detection_statistics(s, st.onset, threshold, st.horizon, start=15)
            self._points[d].set_data([max(r.false_alarm_rate, 1e-3)], [r.detection_rate])
            fa[d], miss[d], delay[d] = r.false_alarm_rate, r.missed_rate, r.mean_delay
        self._thr.set_ydata([threshold, threshold])
        self._title.set_text(f"{self.kind} fault of size {self.sizes[j]:g}")
        return DetectionResult(size=float(self.sizes[j]), threshold=float(threshold), false_alarm=fa, missed=miss,
                               delay=delay)

    def dynamic_artists(self) -> list:
        """Fixed limits: every move only redraws the curves, the threshold line and the title (blitted).

        Returns
        -------
        list
            Those artists.
        """
        return [*self._lines.values(), *self._rocs.values(), *self._points.values(), self._thr, self._title]
