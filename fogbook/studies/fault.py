"""Simulated studies of chapter 6: stress-test records, grey-model gains, GNSS faults, INS/GNSS fault
detection over many seeds (Book §6.2-§6.6).

Everything random takes ``rng`` (a seed or Generator) and draws from it in a fixed order, so a
study is reproducible. The simulator supplies the data (:func:`fogbook.sim.simulate_stress_test`,
:class:`fogbook.sim.Imu`, :class:`fogbook.sim.GnssReceiver` with :class:`fogbook.sim.GnssFault`);
the algorithms come from :mod:`fogbook.fault`, :mod:`fogbook.filters`, :mod:`fogbook.strapdown`
and :mod:`fogbook.integration`.

Detection study (§6.6). The free-running INS (strapdown on the simulated IMU) is compared with the
GNSS fixes: z_k = p_INS(t_k) - p_GNSS(t_k) (ENU, m). A per-axis Kalman filter with the state
[dp, dv, da] of the INS error (white jerk) predicts z_k; its normalised innovation squared NIS_k
(chi-square with 3 degrees of freedom) is the filter-based statistic and the baseline chi-square
test. The grey statistic is the rolling-GM(1,1) prediction residual of the GNSS fixes
(:func:`fogbook.fault.grey_gnss_check`); the hybrid statistic sums both over a short window
(:func:`fogbook.fault.hybrid_statistic`). The Kalman gains of a linear filter do not depend on the
data, so they are computed once and applied to all runs at once.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .. import earth
from .._random import rng as as_rng
from ..fault import (
    detection_statistics,
    dgm11,
    gm11,
    gm11_residual_corrected,
    grey_gnss_check,
    hybrid_statistic,
    optimal_background,
    reject_outliers,
    roc_curve,
)
from ..filters import CDKF, run_linear, run_strong_tracking
from ..alignment import attitude_error
from ..integration import IntegrationConfig, OpenLoopRun, loosely_coupled, loosely_coupled_batch, open_loop_batch
from ..sim import AccelSpec, FogSpec, GnssFault, GnssReceiver, Imu, Segment, StressSpec, driven, simulate_stress_test
from ..rotation import dcm_from_quat, dcm_from_rotvec, quat_from_dcm, quat_rotate
from ..strapdown import navigate
from ..units import DEG, from_si, to_si
from ..validate import as_array, check_choice, check_int, check_positive

__all__ = [
    "StressChannels",
    "stress_channels",
    "clean_channels",
    "GreyGain",
    "grey_improvement_gains",
    "enu_from_geodetic",
    "DetectionScenario",
    "detection_scenario",
    "DetectionStudy",
    "detection_study",
    "InsFixes",
    "ins_at_fixes",
    "nonlinear_scenario",
    "ConsistencyStudy",
    "consistency_study",
    "BridgeDemo",
    "bridge_demo",
    "bridge_demos",
    "TrendPrediction",
    "trend_prediction_study",
    "StepTracking",
    "step_tracking_study",
]

LAT = 34.246 * DEG             #: latitude of the scenarios (that of the shipped PSINS record)
STRESS_PROFILE = ((60.0, 24.0), (80.0, 24.0), (100.0, 24.0))   #: (degC, h) accelerated-stress steps


# ----------------------------------------------------------------------------
# §6.2 stress-test channels
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class StressChannels:
    """k channels recording one gyro's bias under accelerated stress (Book §6.2).

    Attributes
    ----------
    t_h : (n,) time (h).
    temperature : (n,) degC.
    value : (k, n) recorded bias (deg/h, with outliers).
    true_bias : (n,) the true bias (deg/h).
    outlier : (k, n) bool, where outliers were planted.
    noise_deg_h : (k,) each channel's noise std at the start (deg/h).
    """

    t_h: np.ndarray
    temperature: np.ndarray
    value: np.ndarray
    true_bias: np.ndarray
    outlier: np.ndarray
    noise_deg_h: np.ndarray

    def steps(self) -> list:
        """Index arrays of the constant-temperature stress steps.

        Returns
        -------
        list of numpy.ndarray
            One index array per step.
        """
        edges = np.flatnonzero(np.diff(self.temperature)) + 1
        return np.split(np.arange(self.t_h.size), edges)

    def summary(self) -> str:
        """Channels, points and planted outliers.

        Returns
        -------
        str
            The text.
        """
        return (f"{self.value.shape[0]} channels x {self.value.shape[1]} points, "
                f"{int(self.outlier.sum())} planted outliers")


def stress_channels(noise_deg_h=(0.004, 0.008, 0.016), profile=STRESS_PROFILE, sample_interval_s: float = 1800.0,
                    outlier_prob: float = 0.03, rng=None) -> StressChannels:
    """Record one degrading gyro on several channels of different noise (Book §6.2.2).

    The simulator's drift spread is set to zero so every channel sees the same bias trend; each
    channel has its own noise level and outliers (``outlier_prob``, 8 sigma).

    Parameters
    ----------
    noise_deg_h : sequence of float
        Each channel's noise std (deg/h), > 0.
    profile : sequence
        (degC, h) accelerated-stress steps, as :data:`STRESS_PROFILE`.
    sample_interval_s : float
        Sampling interval (s).
    outlier_prob : float
        Probability of an outlier per point.
    rng : numpy.random.Generator or int, optional
        Source of the noise.

    Returns
    -------
    StressChannels
        The channels.

    Raises
    ------
    ValueError
        If a channel's noise is not positive.
    """
    noise = as_array(noise_deg_h, "noise_deg_h", ndim=1, min_len=2)
    if np.any(noise <= 0):
        raise ValueError("noise_deg_h must be > 0 for every channel")
    gen = as_rng(rng)
    recs = [simulate_stress_test(StressSpec(noise0_deg_h=float(s), unit_spread=0.0, outlier_prob=outlier_prob),
                                 profile, sample_interval=sample_interval_s, rng=gen) for s in noise]
    return StressChannels(t_h=recs[0].t / 3600.0, temperature=recs[0].temperature,
                          value=np.vstack([r.value for r in recs]),
                          true_bias=recs[0].true_bias[0], outlier=np.vstack([r.outlier for r in recs]),
                          noise_deg_h=noise)


def clean_channels(ch: StressChannels, method: str = "pauta", trend_degree: int = 1) -> np.ndarray:
    """Outlier rejection step by step (Book §6.2.1): (k, n) values with rejected points NaN.

    Within a constant-temperature step the equivalent age grows linearly and the noise nearly
    constantly, so a criterion with a low-degree trend applies; across steps the noise grows
    ten-fold and the trend bends, and one global criterion misses outliers of the quiet early steps.

    Parameters
    ----------
    ch : StressChannels
        The channels.
    method : str
        Outlier criterion of :func:`fogbook.fault.reject_outliers`.
    trend_degree : int
        Degree of the trend within a step.

    Returns
    -------
    numpy.ndarray
        (k, n) values with rejected points NaN.

    Raises
    ------
    TypeError
        If ``ch`` is not StressChannels.
    """
    if not isinstance(ch, StressChannels):
        raise TypeError(f"ch must be StressChannels, got {type(ch).__name__}")
    out = np.array(ch.value, dtype=float)
    for i, row in enumerate(ch.value):
        for idx in ch.steps():
            r = reject_outliers(row[idx], method, trend_degree=trend_degree)
            out[i, idx] = r.cleaned
    return out


# ----------------------------------------------------------------------------
# §6.3 grey-model improvements: measured gains
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class GreyGain:
    """One-step-ahead forecast RMSE of each grey variant on a series, and its gain over GM(1,1).

    Attributes
    ----------
    rmse : dict
        Variant -> RMSE (unit of the data).
    gain : dict
        Variant -> 1 - rmse/rmse_GM(1,1) (positive: better).
    window : int
        Points per fit.
    """

    rmse: dict
    gain: dict
    window: int

    def summary(self) -> str:
        """One line per variant.

        Returns
        -------
        str
            The text.
        """
        return "\n".join(f"{k:<22s} RMSE {self.rmse[k]:.4g}  gain {100 * self.gain[k]:+.1f} %" for k in self.rmse)


_VARIANTS = ("GM(1,1)", "optimised background", "new-information IC", "residual correction", "DGM(1,1)")


def _forecast(variant: str, w: np.ndarray) -> float:
    if variant == "GM(1,1)":
        return float(gm11(w).predict(1)[0])
    if variant == "optimised background":
        return float(optimal_background(w).predict(1)[0])
    if variant == "new-information IC":
        return float(gm11(w, initial="last").predict(1)[0])
    if variant == "residual correction":
        return float(gm11_residual_corrected(w).predict(1)[0])
    return float(dgm11(w).predict(1)[0])


def grey_improvement_gains(x, window: int = 8, start: int | None = None) -> GreyGain:
    """Measure each grey improvement on ``x``: metabolic (rolling) one-step forecasts over
    ``window`` points, RMSE against the next point, for every variant (Book §6.3.2).

    The rolling window is itself the metabolic improvement; its gain is measured separately by
    :func:`fogbook.fault.rolling_forecast` against a single model fitted once (see the notebook).

    Parameters
    ----------
    x : (n,) array_like
        The series.
    window : int
        Points per fit.
    start : int, optional
        First forecast index (default ``window``).

    Returns
    -------
    GreyGain
        RMSE and gain per variant.

    Raises
    ------
    ValueError
        If ``x`` has no point after ``start``.
    """
    x = as_array(x, "x", ndim=1)
    window = check_int(window, "window", minimum=5)
    start = window if start is None else check_int(start, "start", minimum=window)
    if x.size <= start:
        raise ValueError(f"x needs more than start = {start} points, got {x.size}")
    err = {v: [] for v in _VARIANTS}
    for k in range(start, x.size):
        w = x[k - window:k]
        for v in _VARIANTS:
            err[v].append(_forecast(v, w) - x[k])
    rmse = {v: float(np.sqrt(np.mean(np.square(e)))) for v, e in err.items()}
    base = rmse["GM(1,1)"]
    return GreyGain(rmse=rmse, gain={v: 1.0 - r / base for v, r in rmse.items()}, window=window)


# ----------------------------------------------------------------------------
# GNSS and INS scenarios
# ----------------------------------------------------------------------------
def enu_from_geodetic(pos, ref) -> np.ndarray:
    """ENU offsets (m) of geodetic positions from ``ref`` (small-offset form).

    Parameters
    ----------
    pos : (..., 3) array_like
        [lat rad, lon rad, h m].
    ref : (3,) array_like
        The reference position.

    Returns
    -------
    numpy.ndarray
        (..., 3) east, north, up (m).
    """
    pos = as_array(pos, "pos", finite=False)
    ref = as_array(ref, "ref", shape=(3,), ndim=1)
    r_m, r_n = earth.radii(ref[0])
    return np.stack([(pos[..., 1] - ref[1]) * (r_n + ref[2]) * math.cos(ref[0]),
                     (pos[..., 0] - ref[0]) * (r_m + ref[2]), pos[..., 2] - ref[2]], axis=-1)


_FAULT_KINDS = ("none", "step", "ramp", "noise")


def make_fault(kind: str, size: float, start: float, duration: float = math.inf) -> tuple:
    """The GnssFault tuple of one fault on the east (and, for noise, all) position axes.

    kind "step": ``size`` m east; "ramp": ``size`` m/s east; "noise": noise std times ``size``;
    "none": no fault.
    """
    kind = check_choice(kind, "kind", _FAULT_KINDS)
    if kind == "none":
        return ()
    size = check_positive(size, "size")
    end = start + duration
    if kind == "noise":
        return (GnssFault("noise", start, size, end=end),)
    return (GnssFault(kind, start, (size, 0.0, 0.0), end=end),)


@dataclass(frozen=True)
class DetectionScenario:
    """Shared parts of a detection study: the drive, its IMU and the free-inertial solutions.

    Attributes
    ----------
    truth : fogbook.sim.MotionTruth
        The drive.
    ins_pos : (R, m+1, 3) INS positions at the navigation nodes.
    nav_t : (m+1,) node times (s).
    receiver : fogbook.sim.GnssReceiver
        The fault-free receiver.
    seeds : (R,) the IMU seed of each run.
    ins : InsFixes or None
        The INS at the receiver's fix epochs with its true error (for the open-loop filters of §6.4.1).
    config : fogbook.integration.IntegrationConfig or None
        The error-state filter tuning that matches the simulated IMU and the INS's initial errors.
    """

    truth: object
    ins_pos: np.ndarray
    nav_t: np.ndarray
    receiver: GnssReceiver
    seeds: np.ndarray
    ins: "InsFixes | None" = None
    config: IntegrationConfig | None = None


def _drive(duration_s: float, fs: float):
    lead = min(20.0, duration_s / 4)
    return driven([Segment.accelerate(lead, 10.0), Segment.cruise(duration_s - lead)], fs, LAT, speed0=0.0)


def _imu() -> Imu:
    return Imu(gyro=FogSpec(arw_deg_sqrt_h=0.005, bias_deg_h=0.05), accel=AccelSpec(bias_ug=100, vrw_ug_sqrt_hz=20))


def detection_scenario(n_seeds: int = 20, duration_s: float = 180.0, fs: float = 20.0, rng=0,
                       seeds=None) -> DetectionScenario:
    """Drive (accelerate, then cruise at 10 m/s), IMU realisations and free-inertial positions for ``n_seeds`` runs.

    ``seeds``: the IMU seed of each run (e.g. :func:`fogbook.book.claims.seed_set`); when given it sets the
    number of runs and ``n_seeds`` and ``rng`` are not used. By default the seeds are drawn from ``rng``.

    Parameters
    ----------
    n_seeds : int
        Runs, without ``seeds``.
    duration_s : float
        Length of the drive (s).
    fs : float
        IMU rate (Hz).
    rng : numpy.random.Generator or int
        Source of the seeds without ``seeds``.
    seeds : sequence of int, optional
        The IMU seed of each run.

    Returns
    -------
    DetectionScenario
        The shared parts.
    """
    duration_s = check_positive(duration_s, "duration_s")
    if seeds is None:
        n_seeds = check_int(n_seeds, "n_seeds", minimum=2)
        seeds = as_rng(rng).integers(0, 2**31, size=n_seeds)
    else:
        seeds = _check_seeds(seeds, "seeds")
    truth = _drive(duration_s, fs)
    imu = _imu()
    runs = [imu.measure(truth, rng=int(s)) for s in seeds]
    dth = np.stack([r.dtheta for r in runs])
    dv = np.stack([r.dv for r in runs])
    nav = navigate(dth, dv, truth.dt, att0=truth.q_bn[0], vel0=truth.vel_n[0], pos0=truth.pos[0], n_samples=2,
                   vertical="fixed")
    rcv = GnssReceiver()
    r = seeds.size                                 # the IMU of _imu(): the same constant biases on every axis and run
    ins = ins_at_fixes(truth, nav, dv, _fix_times(rcv, truth, nav.t), np.full((r, 3), to_si(0.05, "deg/h")),
                       np.full((r, 3), to_si(100.0, "ug")))
    cfg = _filter_config(rcv, att_sigma=(1e-4, 1e-4, 1e-3), vel_sigma=0.05, pos_sigma=1.0,
                         gyro_sigma=to_si(0.05, "deg/h"), accel_sigma=to_si(100.0, "ug"))
    return DetectionScenario(truth=truth, ins_pos=nav.pos, nav_t=nav.t, receiver=rcv, seeds=seeds, ins=ins, config=cfg)


def _check_seeds(seeds, name: str, n: int | None = None) -> np.ndarray:
    """Distinct whole seeds >= 0, two or more (exactly ``n`` when given)."""
    arr = np.asarray(seeds)
    if arr.ndim != 1 or arr.size < 2 or not np.issubdtype(arr.dtype, np.integer) or np.any(arr < 0):
        raise ValueError(f"{name} must be a 1-D sequence of two or more whole seeds >= 0, got {seeds!r}")
    if np.unique(arr).size != arr.size:
        raise ValueError(f"{name} must be distinct")
    if n is not None and arr.size != n:
        raise ValueError(f"{name} needs one seed per run: {n} runs, {arr.size} seeds")
    return arr.astype(np.int64)


def _detection_filter(dt: float, sigma: np.ndarray, jerk: float):
    """Per-axis INS-error model [dp, dv, da], white jerk of density ``jerk``: F, Q, H."""
    F = np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    q = jerk**2
    Q = q * np.array([[dt**5 / 20, dt**4 / 8, dt**3 / 6], [dt**4 / 8, dt**3 / 3, dt**2 / 2],
                      [dt**3 / 6, dt**2 / 2, dt]])
    return F, Q, np.array([[1.0, 0.0, 0.0]])


def filter_nis(z, dt: float, sigma, jerk: float = 0.02, p0=(10.0, 1.0, 0.1)) -> np.ndarray:
    """NIS (R, n) of the per-axis [dp, dv, da] Kalman filter on the INS-minus-GNSS differences z (R, n, 3).

    The gain sequence is computed once with :func:`fogbook.filters.run_linear` (it does not
    depend on the data) and applied to all runs and axes in one pass.
    """
    z = as_array(z, "z", ndim=3, shape=(None, None, 3))
    sigma = as_array(sigma, "sigma", ndim=1, shape=(3,))
    R_, n, _ = z.shape
    nis = np.zeros((R_, n))
    P0 = np.diag(np.square(as_array(p0, "p0", ndim=1, shape=(3,))))
    for ax in range(3):
        F, Q, H = _detection_filter(dt, sigma, jerk)
        Rm = np.array([[sigma[ax] ** 2]])
        gains = run_linear(F, H, Q, Rm, np.zeros(3), P0, np.zeros(n))   # data-independent P, S, K
        S = gains.S[:, 0, 0]
        K = np.einsum("kij,kj->ki", gains.P_prior, np.broadcast_to(H[0], (n, 3))) / S[:, None]
        x = np.zeros((R_, 3))
        for k in range(n):
            xp = x @ F.T
            g = z[:, k, ax] - xp[:, 0]
            x = xp + g[:, None] * K[k]
            nis[:, k] += g * g / S[k]
    return nis


@dataclass(frozen=True)
class DetectionStudy:
    """Fault-detection performance over many seeds for one fault (Book §6.6).

    Attributes
    ----------
    kind : str
        Fault kind.
    size : float
        Fault size.
    onset_s : float
        Fault onset (s).
    t_fix : (n,) fix times (s).
    stats : dict
        Detector -> (R, n) statistic.
    roc : dict
        Detector -> RocCurve.
    at_fa : dict
        Detector -> DetectionStats at the threshold whose false-alarm rate is closest below ``target_fa``.
    onset : int
        Onset index.
    horizon : int
        Epochs after the onset counted.
    """

    kind: str
    size: float
    onset_s: float
    t_fix: np.ndarray
    stats: dict
    roc: dict
    at_fa: dict
    onset: int
    horizon: int

    def summary(self) -> str:
        """One line per detector: AUC, detection, delay at the target false-alarm rate.

        Returns
        -------
        str
            The text.
        """
        lines = [f"{self.kind} fault, size {self.size:g}: {next(iter(self.stats.values())).shape[0]} runs"]
        for name in self.stats:
            d = self.at_fa[name]
            lines.append(f"  {name:<8s} AUC {self.roc[name].auc:.3f}  false alarms {100 * d.false_alarm_rate:.2f} %  "
                         f"missed {100 * d.missed_rate:.1f} %  delay {d.mean_delay:.2f} fixes")
        return "\n".join(lines)


def _threshold_at(stat, onset, start, target_fa) -> float:
    """Smallest threshold whose false-alarm rate over fault-free epochs is <= target_fa (empirical quantile)."""
    free = np.nan_to_num(stat[:, start:onset], nan=0.0).ravel()
    return float(np.quantile(free, 1.0 - target_fa, method="higher"))


def detection_study(scenario: DetectionScenario, kind: str = "step", size: float = 5.0, onset_s: float = 120.0,
                    rng=1, grey_window: int = 6, hybrid_window: int = 3, horizon: int = 30,
                    target_fa: float = 0.01, start: int = 15, gnss_seeds=None, filters=(),
                    rho: float = 0.95, beta: float = 1.0) -> DetectionStudy:
    """Detection delay, false alarms, missed detections and ROC of three detectors (Book §6.6).

    Detectors: ``"chi2"`` the per-fix chi-square test of the filter NIS (baseline), ``"grey"`` the
    grey GNSS residual, ``"hybrid"`` their windowed sum. GNSS faults (``kind``/``size``, see
    :func:`make_fault`) start at ``onset_s``; fixes at 1 Hz; one GNSS seed per run from ``rng``, or
    ``gnss_seeds`` (one per run of the scenario, e.g. from :func:`fogbook.book.claims.seed_set`; keep them
    apart from the scenario's IMU seeds). False alarms are counted over the fault-free fixes after ``start``.

    ``filters`` (§6.4.1): any of ``"cdkf"``, ``"st-cdkf"`` (and ``"kf"``) add detectors from the open-loop
    15-state filters of :func:`fogbook.integration.open_loop_batch` on the nonlinear INS error model (the
    scenario's ``ins`` and ``config``): ``name`` is that filter's innovation test (the NIS with the
    innovation covariance before this fix's fading, ``nis_unfaded``: the strong tracking would otherwise
    inflate S with the very innovation it tests) and ``"hybrid " + name`` its windowed sum with the grey
    statistic. ``rho``, ``beta``: the strong tracking's factors.

    Parameters
    ----------
    scenario : DetectionScenario
        The runs.
    kind : str
        Fault kind (:func:`make_fault`).
    size : float
        Fault size.
    onset_s : float
        Fault onset (s).
    rng : numpy.random.Generator or int
        Source of the GNSS seeds without ``gnss_seeds``.
    grey_window : int
        Points of the grey model.
    hybrid_window : int
        Fixes summed by the hybrid detector.
    horizon : int
        Fixes after the onset counted.
    target_fa : float
        False-alarm rate of the reported operating point.
    start : int
        First fix counted for false alarms.
    gnss_seeds : sequence of int, optional
        One GNSS seed per run.
    filters : sequence of str
        Open-loop filters to add as detectors.
    rho, beta : float
        The strong tracking's factors.

    Returns
    -------
    DetectionStudy
        Statistics, ROC curves and operating points.

    Raises
    ------
    TypeError
        If ``scenario`` is not a DetectionScenario.
    ValueError
        If ``filters`` need an INS the scenario lacks or whose epochs differ, or the fault horizon exceeds the run.
    """
    if not isinstance(scenario, DetectionScenario):
        raise TypeError(f"scenario must be a DetectionScenario, got {type(scenario).__name__}")
    gen = as_rng(rng)
    faults = make_fault(kind, size, onset_s) if kind != "none" else ()
    rcv = GnssReceiver(faults=faults)
    truth = scenario.truth
    R_ = scenario.ins_pos.shape[0]
    gseeds = (gen.integers(0, 2**31, size=R_) if gnss_seeds is None
              else _check_seeds(gnss_seeds, "gnss_seeds", R_))
    datas = [rcv.measure(truth, rng=int(s)) for s in gseeds]
    t_fix = datas[0].t
    keep = (t_fix > 0) & (t_fix <= scenario.nav_t[-1])
    t_fix = t_fix[keep]
    ref = truth.pos[0]
    gnss_enu = np.stack([enu_from_geodetic(d.pos[keep], ref) for d in datas])
    node = np.searchsorted(scenario.nav_t, t_fix - 1e-9)
    ins_enu = enu_from_geodetic(scenario.ins_pos[:, node], ref)
    sigma = np.asarray(rcv.pos_sigma_m, float)
    nis = filter_nis(ins_enu - gnss_enu, float(t_fix[1] - t_fix[0]), sigma)
    grey = grey_gnss_check(gnss_enu, sigma, window=grey_window).stat
    stats = {"chi2": nis, "grey": np.nan_to_num(grey, nan=0.0),
             "hybrid": hybrid_statistic(nis, grey, window=hybrid_window)}
    for name in filters:
        if scenario.ins is None or scenario.config is None:
            raise ValueError("filters= needs a scenario with its INS at the fixes (detection_scenario builds it)")
        if scenario.ins.t.shape != t_fix.shape or not np.allclose(scenario.ins.t, t_fix):
            raise ValueError("the scenario's INS fix epochs differ from the receiver's")
        run = open_loop_batch(ins_enu - gnss_enu, scenario.ins.pos, scenario.ins.vel, scenario.ins.f_n,
                              scenario.ins.C_bn, scenario.ins.dt, scenario.config, method=name, rho=rho, beta=beta)
        stats[name] = run.nis_unfaded
        stats["hybrid " + name] = hybrid_statistic(run.nis_unfaded, grey, window=hybrid_window)
    onset = int(np.searchsorted(t_fix, onset_s - 1e-9))
    if onset + horizon > t_fix.size:
        raise ValueError(f"onset_s + horizon fixes ({onset_s} s + {horizon}) exceed the run")
    roc, at_fa = {}, {}
    for name, s in stats.items():
        free = s[:, start:onset]
        th = np.unique(np.quantile(free, np.linspace(0.5, 1.0, 41)))
        th = np.concatenate([th, th[-1] * np.geomspace(1.05, 50.0, 20)])
        roc[name] = roc_curve(s, onset, th, horizon=horizon, start=start)
        at_fa[name] = detection_statistics(s, onset, _threshold_at(s, onset, start, target_fa), horizon, start)
    return DetectionStudy(kind=kind, size=float(size), onset_s=float(onset_s), t_fix=t_fix, stats=stats, roc=roc,
                          at_fa=at_fa, onset=onset, horizon=horizon)


# ----------------------------------------------------------------------------
# §6.4.1 the nonlinear SINS/GNSS model: the INS at the fixes, large initial errors, filter consistency
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class InsFixes:
    """R free-running INS solutions at the GNSS fix epochs, what the open-loop filters need, and their truth.

    Attributes
    ----------
    t, dt : (K,) fix epochs and the intervals ending there (s).
    pos, vel : (R, K, 3) INS position [lat, lon, h] and velocity.
    f_n : (R, K, 3) mean specific force in ENU over each interval (the IMU's velocity increments turned by the
        mid-interval attitude).
    C_bn : (R, K, 3, 3) mid-interval attitude.
    err : (R, K, 15) the true INS error in the :data:`fogbook.ins_errors.STATE` order (INS minus truth; eps, nabla
        the simulated biases).
    """

    t: np.ndarray
    dt: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    f_n: np.ndarray
    C_bn: np.ndarray
    err: np.ndarray


def _fix_times(receiver: GnssReceiver, truth, nav_t) -> np.ndarray:
    """The receiver's fix epochs inside the navigation (as detection_study keeps them)."""
    t = receiver.measure(truth, rng=0).t
    return t[(t > 0) & (t <= nav_t[-1] + 1e-9)]


def ins_at_fixes(truth, nav, dv, t_fix, gyro_bias, accel_bias) -> InsFixes:
    """The :class:`InsFixes` of a batch navigation at the epochs ``t_fix``.

    Parameters
    ----------
    truth : fogbook.sim.MotionTruth
        The drive.
    nav : fogbook.strapdown.NavResult
        Batch navigation with a leading run axis.
    dv : (R, N, 3) array_like
        The IMU velocity increments.
    t_fix : array_like
        Fix epochs, on navigation nodes (s).
    gyro_bias : (R, 3) array_like
        The simulated constant gyro biases (rad/s).
    accel_bias : (R, 3) array_like
        The simulated constant accelerometer biases (m/s^2).

    Returns
    -------
    InsFixes
        The INS at the fixes.

    Raises
    ------
    ValueError
        If an epoch is not on a navigation node after the start.
    """
    t_fix = as_array(t_fix, "t_fix", ndim=1)
    n = nav.n_samples
    T = n * truth.dt
    node = np.rint(t_fix / T).astype(int)
    if np.any(np.abs(node * T - t_fix) > 1e-6) or np.any(node < 1) or np.any(node >= nav.t.size):
        raise ValueError("t_fix must fall on navigation nodes after the start")
    prev = np.concatenate([[0], node[:-1]])
    q_mid = nav.q_bn[:, (prev + node) // 2]
    cs = np.concatenate([np.zeros((dv.shape[0], 1, 3)), np.cumsum(dv, axis=1)], axis=1)
    dV_b = cs[:, node * n] - cs[:, prev * n]
    dts = (node - prev) * T
    f_n = quat_rotate(q_mid, dV_b) / dts[None, :, None]
    i_true = np.rint(t_fix / truth.dt).astype(int)
    C_ins = dcm_from_quat(nav.q_bn[:, node])
    err = np.zeros(C_ins.shape[:2] + (15,))
    err[..., 0:3] = attitude_error(C_ins, dcm_from_quat(truth.q_bn[i_true])[None])
    err[..., 3:6] = nav.vel_n[:, node] - truth.vel_n[i_true][None]
    err[..., 6:9] = nav.pos[:, node] - truth.pos[i_true][None]
    err[..., 9:12] = np.asarray(gyro_bias, float)[:, None, :]
    err[..., 12:15] = np.asarray(accel_bias, float)[:, None, :]
    return InsFixes(t=t_fix, dt=dts, pos=nav.pos[:, node], vel=nav.vel_n[:, node], f_n=f_n,
                    C_bn=dcm_from_quat(q_mid), err=err)


_ARW_DEG_SQRT_H, _VRW_UG_SQRT_HZ = 0.005, 20.0       # the scenarios' IMU noise (as _imu())


def _filter_config(receiver: GnssReceiver, *, att_sigma, vel_sigma, pos_sigma, gyro_sigma, accel_sigma):
    return IntegrationConfig(measure="pos", arw=to_si(_ARW_DEG_SQRT_H, "deg/sqrt(h)"),
                             vrw=to_si(_VRW_UG_SQRT_HZ, "ug/sqrt(Hz)"), att_sigma=tuple(att_sigma),
                             vel_sigma=vel_sigma, pos_sigma=pos_sigma, gyro_sigma=gyro_sigma, accel_sigma=accel_sigma,
                             pos_noise=tuple(receiver.pos_sigma_m), vertical="fixed")


_DRIVES = ("straight", "turns")


def _drive_turns(duration_s: float, fs: float):
    """Accelerate to 10 m/s, then turn left and right by 90 deg (15 s each) between cruises."""
    lead = min(20.0, duration_s / 6)
    rest = duration_s - lead - 30.0
    if rest <= 0:
        raise ValueError(f"duration_s = {duration_s:g} s is too short for the turning drive (at least 60 s)")
    c = rest / 3
    return driven([Segment.accelerate(lead, 10.0), Segment.cruise(c), Segment.turn(15.0, math.pi / 2),
                   Segment.cruise(c), Segment.turn(15.0, -math.pi / 2), Segment.cruise(c)], fs, LAT, speed0=0.0)


def nonlinear_scenario(seeds, *, duration_s: float = 180.0, fs: float = 20.0, heading_sigma_deg: float = 10.0,
                       level_sigma_deg: float = 0.02, vel_sigma: float = 0.1, pos_sigma_m: float = 2.0,
                       gyro_bias_deg_h: float = 0.05, accel_bias_ug: float = 100.0,
                       drive: str = "turns") -> DetectionScenario:
    """R free-running INS whose initial errors and sensor biases are drawn from a stated prior (Book §6.4.1).

    Run k (seed ``seeds[k]``): the drive (``"turns"``: accelerate, then 90-deg turns left and right;
    ``"straight"``: as :func:`detection_scenario`); an IMU (ARW 0.005 deg/sqrt(h), VRW 20 ug/sqrt(Hz)) whose
    constant biases are drawn per axis, N(0, ``gyro_bias_deg_h``^2) and N(0, ``accel_bias_ug``^2); an INS started
    with an attitude error phi0 ~ N(0, diag(level^2, level^2, heading^2)) (C = exp(-[phi0 x]) C_true), horizontal
    velocity and position errors ~ N(0, ``vel_sigma``^2) and N(0, ``pos_sigma_m``^2), vertical channel fixed. The
    errors come from the seed's own generator (``default_rng((seed, 641))``), the IMU noise from ``rng=seed``.
    ``config`` is the filter tuning with exactly that prior, so a consistent filter has NEES ~ chi-square.

    Parameters
    ----------
    seeds : sequence of int
        One seed per run.
    duration_s : float
        Length of the drive (s).
    fs : float
        IMU rate (Hz).
    heading_sigma_deg, level_sigma_deg : float
        Prior 1-sigma of the initial heading and level errors (deg).
    vel_sigma : float
        Prior 1-sigma of the horizontal velocity error (m/s).
    pos_sigma_m : float
        Prior 1-sigma of the horizontal position error (m).
    gyro_bias_deg_h : float
        1-sigma of the gyro biases (deg/h).
    accel_bias_ug : float
        1-sigma of the accelerometer biases (ug).
    drive : {"turns", "straight"}
        The drive.

    Returns
    -------
    DetectionScenario
        The runs, with the INS at the fixes and the matching filter tuning.
    """
    seeds = _check_seeds(seeds, "seeds")
    drive = check_choice(drive, "drive", _DRIVES)
    duration_s = check_positive(duration_s, "duration_s")
    truth = _drive_turns(duration_s, fs) if drive == "turns" else _drive(duration_s, fs)
    r = seeds.size
    sl, sh = to_si(check_positive(level_sigma_deg, "level_sigma_deg"), "deg"), \
        to_si(check_positive(heading_sigma_deg, "heading_sigma_deg"), "deg")
    sg, sa = to_si(check_positive(gyro_bias_deg_h, "gyro_bias_deg_h"), "deg/h"), \
        to_si(check_positive(accel_bias_ug, "accel_bias_ug"), "ug")
    vel_sigma, pos_sigma_m = check_positive(vel_sigma, "vel_sigma"), check_positive(pos_sigma_m, "pos_sigma_m")
    phi0, dv0, dp0, gb, ab = (np.zeros((r, 3)) for _ in range(5))
    runs = []
    for i, sd in enumerate(seeds):
        g = np.random.default_rng((int(sd), 641))
        phi0[i] = g.normal(size=3) * [sl, sl, sh]
        dv0[i, :2] = g.normal(size=2) * vel_sigma
        dp0[i, :2] = g.normal(size=2) * pos_sigma_m
        gb[i], ab[i] = g.normal(size=3) * sg, g.normal(size=3) * sa
        imu = Imu(gyro=[FogSpec(arw_deg_sqrt_h=_ARW_DEG_SQRT_H, bias_deg_h=float(from_si(b, "deg/h"))) for b in gb[i]],
                  accel=[AccelSpec(bias_ug=float(from_si(b, "ug")), vrw_ug_sqrt_hz=_VRW_UG_SQRT_HZ) for b in ab[i]])
        runs.append(imu.measure(truth, rng=int(sd)))
    dth = np.stack([d.dtheta for d in runs])
    dv = np.stack([d.dv for d in runs])
    C0 = dcm_from_rotvec(-phi0) @ dcm_from_quat(truth.q_bn[0])[None]
    p_true = truth.pos[0]
    r_m, r_n = earth.radii(p_true[0])
    pos0 = p_true[None] + np.column_stack([dp0[:, 1] / (r_m + p_true[2]),
                                           dp0[:, 0] / ((r_n + p_true[2]) * math.cos(p_true[0])), np.zeros(r)])
    nav = navigate(dth, dv, truth.dt, att0=quat_from_dcm(C0), vel0=truth.vel_n[0][None] + dv0, pos0=pos0,
                   n_samples=2, vertical="fixed")
    rcv = GnssReceiver()
    ins = ins_at_fixes(truth, nav, dv, _fix_times(rcv, truth, nav.t), gb, ab)
    cfg = _filter_config(rcv, att_sigma=(sl, sl, sh), vel_sigma=vel_sigma, pos_sigma=pos_sigma_m, gyro_sigma=sg,
                         accel_sigma=sa)
    return DetectionScenario(truth=truth, ins_pos=nav.pos, nav_t=nav.t, receiver=rcv, seeds=seeds, ins=ins, config=cfg)


@dataclass(frozen=True)
class ConsistencyStudy:
    """Open-loop filters on R fault-free runs of a scenario (Book §6.4.1, §6.5.3).

    Attributes
    ----------
    t : (K,) fix epochs (s).
    runs : dict
        Method -> :class:`fogbook.integration.OpenLoopRun` (with covariances).
    err : (R, K, 15) the true INS error.
    seeds : (R,) the GNSS seeds.
    states : tuple of int
        The NEES states (attitude, horizontal velocity and position: 7 dof).
    """

    t: np.ndarray
    runs: dict
    err: np.ndarray
    seeds: np.ndarray
    states: tuple = (0, 1, 2, 3, 4, 6, 7)

    def nees(self, method: str) -> np.ndarray:
        """(R, K) NEES of ``method`` over :attr:`states`.

        Parameters
        ----------
        method : str
            A method run.

        Returns
        -------
        numpy.ndarray
            The NEES.
        """
        return self.runs[method].nees(self.err, self.states)

    def mean_nees(self, method: str, start: int = 0) -> np.ndarray:
        """(R,) per-run mean NEES over the fixes from ``start`` on (chi-square mean: len(states)).

        Parameters
        ----------
        method : str
            A method run.
        start : int
            First fix.

        Returns
        -------
        numpy.ndarray
            The means.
        """
        return self.nees(method)[:, start:].mean(axis=1)

    def heading_error(self, method: str) -> np.ndarray:
        """(R, K) heading error of the estimate, x_phiU - true phi_U (rad).

        Parameters
        ----------
        method : str
            A method run.

        Returns
        -------
        numpy.ndarray
            The errors.
        """
        return self.runs[method].x[..., 2] - self.err[..., 2]

    def summary(self) -> str:
        """One line per method: mean NEES against its chi-square mean, final heading error.

        Returns
        -------
        str
            The text.
        """
        dof = len(self.states)
        return "\n".join(f"{m:<8s} mean NEES {self.mean_nees(m).mean():8.2f} (chi-square {dof}); final |heading error| "
                         f"RMS {math.degrees(float(np.sqrt(np.mean(self.heading_error(m)[:, -1] ** 2)))):.3f} deg"
                         for m in self.runs)


def consistency_study(scenario: DetectionScenario, gnss_seeds, methods=("kf", "cdkf", "st-cdkf"), *,
                      rho: float = 0.95, beta: float = 1.0) -> ConsistencyStudy:
    """Run the open-loop filters on fault-free GNSS fixes and keep what a consistency test needs.

    The filters of :func:`fogbook.integration.open_loop_batch`: linear KF on the linear model; CDKF and
    strong-tracking CDKF on the nonlinear one.

    Parameters
    ----------
    scenario : DetectionScenario
        With its INS at the fixes (:func:`nonlinear_scenario`).
    gnss_seeds : sequence of int
        One GNSS seed per run, kept apart from the scenario's IMU seeds.
    methods : sequence of str
        Filters to run.
    rho, beta : float
        The strong tracking's factors.

    Returns
    -------
    ConsistencyStudy
        The runs and the true errors.

    Raises
    ------
    TypeError
        If ``scenario`` has no INS at the fixes.
    """
    if not isinstance(scenario, DetectionScenario) or scenario.ins is None or scenario.config is None:
        raise TypeError("scenario must be a DetectionScenario with its INS at the fixes (nonlinear_scenario)")
    r = scenario.seeds.size
    gseeds = _check_seeds(gnss_seeds, "gnss_seeds", r)
    ref = scenario.truth.pos[0]
    ins = scenario.ins
    datas = [scenario.receiver.measure(scenario.truth, rng=int(s)) for s in gseeds]
    keep = np.isin(np.round(datas[0].t, 9), np.round(ins.t, 9))
    gnss_enu = np.stack([enu_from_geodetic(d.pos[keep], ref) for d in datas])
    z = enu_from_geodetic(ins.pos, ref) - gnss_enu
    runs = {m: open_loop_batch(z, ins.pos, ins.vel, ins.f_n, ins.C_bn, ins.dt, scenario.config, method=m, rho=rho,
                               beta=beta, keep_cov=True) for m in methods}
    return ConsistencyStudy(t=ins.t, runs=runs, err=ins.err, seeds=scenario.seeds)


# ----------------------------------------------------------------------------
# §6.4 SINS/GNSS with the grey bridge
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class BridgeDemo:
    """Loosely coupled INS/GNSS with the raw faulty fixes and with grey-checked, bridged fixes (Book §6.4).

    Attributes
    ----------
    t : (m,) navigation times (s).
    err_raw, err_bridged, err_excluded : (m,) horizontal position error (m) with the raw fixes, the grey-bridged
        fixes and the rejected fixes left out.
    check : fogbook.fault.GreyCheck
        The grey check of the fixes.
    t_fix : (k,) fix times (s).
    fault_window : (start, end) of the fault (s).
    gnss_err : (k,) horizontal error of the raw fixes (m).
    """

    t: np.ndarray
    err_raw: np.ndarray
    err_bridged: np.ndarray
    err_excluded: np.ndarray
    check: object
    t_fix: np.ndarray
    fault_window: tuple
    gnss_err: np.ndarray

    def max_error(self, which: str = "raw") -> float:
        """Largest horizontal error (m) of a solution inside the fault window.

        Parameters
        ----------
        which : {"raw", "bridged", "excluded"}
            The solution.

        Returns
        -------
        float
            The error (m).
        """
        which = check_choice(which, "which", ("raw", "bridged", "excluded"))
        e = {"raw": self.err_raw, "bridged": self.err_bridged, "excluded": self.err_excluded}[which]
        a, b = self.fault_window
        sel = (self.t >= a) & (self.t <= b + 10.0)
        return float(np.max(e[sel]))

    def summary(self) -> str:
        """Largest errors in the fault window.

        Returns
        -------
        str
            The text.
        """
        return (f"max horizontal error in the fault window: raw fixes {self.max_error('raw'):.2f} m, "
                f"grey-bridged {self.max_error('bridged'):.2f} m, rejected fixes left out "
                f"{self.max_error('excluded'):.2f} m; {self.check.summary()}")


def _bridge_inputs(kind, size, fault_window, duration_s, threshold, window, max_bridge, rng):
    """Truth, IMU record, the raw / grey-bridged / rejected-left-out fixes and the grey check of one bridge run."""
    gen = as_rng(rng)
    truth = _drive(duration_s, 20.0)
    imu = _imu().measure(truth, rng=gen)
    a, b = fault_window
    rcv = GnssReceiver(faults=make_fault(kind, size, a, b - a))
    data = rcv.measure(truth, rng=gen)
    ref = truth.pos[0]
    enu = enu_from_geodetic(data.pos, ref)
    sigma = np.asarray(rcv.pos_sigma_m, float)
    chk = grey_gnss_check(enu, sigma, window=window, threshold=threshold, max_bridge=max_bridge)
    r_m, r_n = earth.radii(ref[0])
    be = chk.bridged
    pos_b = np.column_stack([ref[0] + be[:, 1] / (r_m + ref[2]),
                             ref[1] + be[:, 0] / ((r_n + ref[2]) * math.cos(ref[0])), ref[2] + be[:, 2]])
    bridged = dataclasses.replace(data, pos=pos_b)
    replaced = np.any(be != enu, axis=1)
    excluded = dataclasses.replace(data, pos=np.where(replaced[:, None], np.nan, data.pos), valid=data.valid & ~replaced)
    return truth, imu, (data, bridged, excluded), chk


_BRIDGE_CONFIG = dict(measure="pos", arw=to_si(0.005, "deg/sqrt(h)"), vrw=to_si(20, "ug/sqrt(Hz)"),
                      gyro_sigma=to_si(0.1, "deg/h"), accel_sigma=to_si(200, "ug"), pos_sigma=3.0, vel_sigma=0.05,
                      vertical="fixed")


def _bridge_result(truth, results, chk, fault_window, data) -> BridgeDemo:
    out = []
    for res in results:
        e = res.errors(truth).pos_m
        out.append((res.nav.t, np.hypot(e[:, 0], e[:, 1])))
    gerr = np.hypot(data.pos_error[:, 0], data.pos_error[:, 1])
    a, b = fault_window
    return BridgeDemo(t=out[0][0], err_raw=out[0][1], err_bridged=out[1][1], err_excluded=out[2][1], check=chk,
                      t_fix=data.t, fault_window=(float(a), float(b)), gnss_err=gerr)


def bridge_demo(kind: str = "step", size: float = 15.0, fault_window=(100.0, 120.0), duration_s: float = 180.0,
                threshold: float = 16.27, window: int = 10, max_bridge: int = 25, rng=3) -> BridgeDemo:
    """One INS/GNSS drive with a GNSS fault, integrated three ways (Book §6.4): with the raw fixes,
    with the grey-checked fixes bridged by the grey forecast, and with the rejected fixes excluded
    (the INS coasts). ``threshold`` 16.27 is the 99.9 % point of chi-square(3).

    Parameters
    ----------
    kind : str
        Fault kind (:func:`make_fault`).
    size : float
        Fault size.
    fault_window : (float, float)
        Start and end of the fault (s).
    duration_s : float
        Length of the drive (s).
    threshold : float
        Grey-check threshold (16.27 is the 99.9 % point of chi-square(3)).
    window : int
        Points of the grey model.
    max_bridge : int
        Longest run of fixes bridged by the forecast.
    rng : numpy.random.Generator or int
        Source of the records.

    Returns
    -------
    BridgeDemo
        The three integrations.
    """
    truth, imu, fixes, chk = _bridge_inputs(kind, size, fault_window, duration_s, threshold, window, max_bridge, rng)
    cfg = IntegrationConfig(**_BRIDGE_CONFIG)
    results = [loosely_coupled(imu, g, truth.q_bn[0], truth.vel_n[0], truth.pos[0], cfg) for g in fixes]
    return _bridge_result(truth, results, chk, fault_window, fixes[0])


def bridge_demos(seeds, kind: str = "step", size: float = 15.0, fault_window=(100.0, 120.0),
                 duration_s: float = 180.0, threshold: float = 16.27, window: int = 10,
                 max_bridge: int = 25) -> list:
    """:func:`bridge_demo` for each of ``seeds`` (``rng=seed``: the same records), all 3 x len(seeds)
    integrations in one :func:`fogbook.integration.loosely_coupled_batch` call (equal to the one-run
    filter up to the strapdown block iteration's stop tolerance).

    Parameters
    ----------
    seeds : sequence of int
        One seed per demo.
    kind : str
        Fault kind (:func:`make_fault`).
    size : float
        Fault size.
    fault_window : (float, float)
        Start and end of the fault (s).
    duration_s : float
        Length of the drive (s).
    threshold : float
        Grey-check threshold (16.27 is the 99.9 % point of chi-square(3)).
    window : int
        Points of the grey model.
    max_bridge : int
        Longest run of fixes bridged by the forecast.

    Returns
    -------
    list of BridgeDemo
        One per seed.
    """
    seeds = _check_seeds(seeds, "seeds")
    runs = [_bridge_inputs(kind, size, fault_window, duration_s, threshold, window, max_bridge, int(sd))
            for sd in seeds]
    truth = runs[0][0]
    imus = [r[1] for r in runs for _ in range(3)]
    gnss = [g for r in runs for g in r[2]]
    res = loosely_coupled_batch(imus, gnss, truth.q_bn[0], truth.vel_n[0], truth.pos[0],
                                IntegrationConfig(**_BRIDGE_CONFIG))
    return [_bridge_result(truth, res[3 * i:3 * i + 3], r[3], fault_window, r[2][0]) for i, r in enumerate(runs)]


# ----------------------------------------------------------------------------
# §6.5.4 nonlinear adaptive predictor on a degradation trend
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class TrendPrediction:
    """Forecast errors of ``steps``-ahead predictors along a positive trend series (Book §6.5.4).

    Attributes
    ----------
    k : (m,) indices at which forecasts were made.
    steps : int
        Steps ahead.
    forecasts : dict
        Name -> (m,) forecast of x[k + steps].
    rmse : dict
        Name -> RMSE over all k.
    rmse_after : dict
        Name -> RMSE over the forecasts made after ``change`` (the stress step), or NaN.
    lam : (n,) fading factors of the strong-tracking CDKF.
    truth : (m,) the values forecast, x[k + steps], or None.
    """

    k: np.ndarray
    steps: int
    forecasts: dict
    rmse: dict
    rmse_after: dict
    lam: np.ndarray
    truth: np.ndarray | None = None

    def rmse_between(self, lo: int, hi: int) -> dict:
        """RMSE of each predictor over the forecasts made at lo <= k < hi (e.g. the points after a stress step).

        Parameters
        ----------
        lo, hi : int
            The index range.

        Returns
        -------
        dict
            Name -> RMSE.

        Raises
        ------
        ValueError
            If the prediction holds no truth, or no forecast was made in the range.
        """
        if self.truth is None:
            raise ValueError("this TrendPrediction holds no truth (made by hand): rmse_between needs it")
        sel = (self.k >= lo) & (self.k < hi)
        if not sel.any():
            raise ValueError(f"no forecasts were made at {lo} <= k < {hi} (k = {self.k[0]} .. {self.k[-1]})")
        return {n: float(np.sqrt(np.mean((f[sel] - self.truth[sel]) ** 2))) for n, f in self.forecasts.items()}

    def summary(self) -> str:
        """One line per predictor.

        Returns
        -------
        str
            The text.
        """
        return "\n".join(f"{n:<22s} RMSE {self.rmse[n]:.4g}  after the change {self.rmse_after[n]:.4g}"
                         for n in self.rmse)


def _log_trend_model(dt: float):
    """State [ln x, rate of ln x]; fx constant-rate, hx = exp(first state) (a nonlinear measurement)."""
    F = np.array([[1.0, dt], [0.0, 1.0]])
    return (lambda s: F @ s), (lambda s: np.array([math.exp(s[0])]))


def trend_prediction_study(x, steps: int = 4, window: int = 8, change: int | None = None, q: float = 1e-6,
                           r: float | None = None, beta: float = 2.0, start: int | None = None) -> TrendPrediction:
    """Compare steps-ahead forecasts of a positive degradation trend (Book §6.5.4, §6.3):

    * ``"CDKF"`` and ``"strong-tracking CDKF"`` on the log-trend model (ln x, its rate; measurement
      exp(ln x)), forecasts by :meth:`fogbook.filters.CDKF.predict_ahead`;
    * ``"GM(1,1) rolling"``: a GM(1,1) on the last ``window`` points, ``predict(steps)``.

    ``r`` is the measurement variance (default: half the variance of the first differences,
    as :func:`fogbook.fault.adaptive_fusion`); ``q`` the rate random-walk variance per step.

    Parameters
    ----------
    x : (n,) array_like
        The positive trend series.
    steps : int
        Steps ahead.
    window : int
        Points of the rolling GM(1,1).
    change : int, optional
        Index of a stress step, for ``rmse_after``.
    q : float
        Rate random-walk variance per step.
    r : float, optional
        Measurement variance.
    beta : float
        Weakening factor of the strong tracking.
    start : int, optional
        First forecast index.

    Returns
    -------
    TrendPrediction
        The forecasts and their errors.

    Raises
    ------
    ValueError
        If ``x`` is not positive.
    """
    from_x = as_array(x, "x", ndim=1, min_len=window + steps + 2)
    if np.any(from_x <= 0):
        raise ValueError("x must be positive (the model works on ln x)")
    steps = check_int(steps, "steps", minimum=1)
    window = check_int(window, "window", minimum=4)
    start = window if start is None else check_int(start, "start", minimum=window)
    n = from_x.size
    r = 0.5 * float(np.var(np.diff(from_x), ddof=1)) if r is None else check_positive(r, "r")
    fx, hx = _log_trend_model(1.0)
    rate0 = math.log(from_x[window - 1] / from_x[0]) / (window - 1)
    x0 = np.array([math.log(from_x[0]), rate0])
    P0 = np.diag([0.01, rate0**2 + 1e-6])
    Q = np.diag([1e-8, check_positive(q, "q")])
    filters = {"CDKF": CDKF(fx, hx, Q, [[r]], x0, P0),
               "strong-tracking CDKF": CDKF(fx, hx, Q, [[r]], x0, P0, strong_tracking=True, beta=beta)}
    ks = np.arange(start, n - steps)
    fc = {name: np.full(ks.size, np.nan) for name in (*filters, "GM(1,1) rolling")}
    lam = np.ones(n)
    for k in range(n - steps):
        for name, f in filters.items():
            f.step([from_x[k]])
        lam[k] = filters["strong-tracking CDKF"].lam
        if k >= start:
            j = k - start
            for name, f in filters.items():
                means, _ = f.predict_ahead(steps)
                fc[name][j] = math.exp(means[-1, 0])
            fc["GM(1,1) rolling"][j] = gm11(from_x[k - window + 1:k + 1]).predict(steps)[-1]
    truth = from_x[ks + steps]
    rmse = {name: float(np.sqrt(np.mean((v - truth) ** 2))) for name, v in fc.items()}
    if change is None:
        after = {name: math.nan for name in fc}
    else:
        sel = (ks >= change) & (ks < change + 4 * steps)
        after = {name: float(np.sqrt(np.mean((v[sel] - truth[sel]) ** 2))) if sel.any() else math.nan
                 for name, v in fc.items()}
    return TrendPrediction(k=ks, steps=steps, forecasts=fc, rmse=rmse, rmse_after=after, lam=lam, truth=truth)


# ----------------------------------------------------------------------------
# §6.5.2 strong tracking after an abrupt change
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class StepTracking:
    """A Kalman filter and a strong tracking KF following a level that jumps (Book §6.5.2), one row per seed.

    Attributes
    ----------
    seeds : (R,) the seeds.
    level : (n,) true level.
    z : (R, n) measurements (unit white noise).
    kf, stkf : (R, n) estimates.
    lam : (R, n) fading factors of the STKF.
    onset : int
        Index of the jump.
    """

    seeds: np.ndarray
    level: np.ndarray
    z: np.ndarray
    kf: np.ndarray
    stkf: np.ndarray
    lam: np.ndarray
    onset: int

    def rms_ratio(self, lo: int, hi: int) -> np.ndarray:
        """(R,) RMS error of the STKF over steps lo <= k < hi divided by the KF's.

        Parameters
        ----------
        lo, hi : int
            The step range, 0 <= lo < hi <= n.

        Returns
        -------
        numpy.ndarray
            The ratios.

        Raises
        ------
        ValueError
            For a bad range.
        """
        if not 0 <= lo < hi <= self.level.size:
            raise ValueError(f"need 0 <= lo < hi <= {self.level.size}, got lo={lo}, hi={hi}")
        e_kf, e_st = self.kf[:, lo:hi] - self.level[lo:hi], self.stkf[:, lo:hi] - self.level[lo:hi]
        return np.sqrt(np.mean(e_st**2, axis=1) / np.mean(e_kf**2, axis=1))

    def settle(self, which: str = "kf", tol: float = 1.0) -> np.ndarray:
        """(R,) steps after the onset until ``|error|`` < ``tol`` first (n - onset when never within the run).

        Parameters
        ----------
        which : {"kf", "stkf"}
            The filter.
        tol : float
            The tolerance (noise sigmas).

        Returns
        -------
        numpy.ndarray
            The settling steps.
        """
        est = {"kf": self.kf, "stkf": self.stkf}[check_choice(which, "which", ("kf", "stkf"))]
        inside = np.abs(est[:, self.onset:] - self.level[self.onset:]) < check_positive(tol, "tol")
        return np.where(inside.any(axis=1), np.argmax(inside, axis=1), inside.shape[1])


def step_tracking_study(seeds, n: int = 200, onset: int = 100, step: float = 8.0, q: float = 1e-4,
                        rho: float = 0.95, beta: float = 3.0) -> StepTracking:
    """A KF and a strong tracking KF following a level that jumps (Book §6.5.2), one run per seed.

    The level is measured with unit white noise, modelled as a slow random walk, and jumps at ``onset``; the
    noise of run i comes from ``seeds[i]``.

    Parameters
    ----------
    seeds : sequence of int
        One seed per run.
    n : int
        Steps.
    onset : int
        Index of the jump, < n.
    step : float
        Size of the jump (noise sigmas).
    q : float
        Random-walk variance per step of the model.
    rho, beta : float
        The strong tracking's factors.

    Returns
    -------
    StepTracking
        The estimates.

    Raises
    ------
    ValueError
        If ``onset`` is not below n.
    """
    seeds = _check_seeds(seeds, "seeds")
    n = check_int(n, "n", minimum=4)
    onset = check_int(onset, "onset", minimum=1)
    if onset >= n:
        raise ValueError(f"onset must be < n = {n}, got {onset}")
    F, H, Q, R = np.eye(1), np.eye(1), np.array([[check_positive(q, "q")]]), np.eye(1)
    level = np.where(np.arange(n) >= onset, float(step), 0.0)
    z = np.stack([level + as_rng(int(s)).normal(size=n) for s in seeds])
    kf = np.stack([run_linear(F, H, Q, R, [0.0], [[1.0]], row[:, None]).x[:, 0] for row in z])
    runs = [run_strong_tracking(F, H, Q, R, [0.0], [[1.0]], row[:, None], rho=rho, beta=beta) for row in z]
    return StepTracking(seeds=seeds, level=level, z=z, kf=kf, stkf=np.stack([r.x[:, 0] for r in runs]),
                        lam=np.stack([r.lam[:, 0] for r in runs]), onset=onset)
