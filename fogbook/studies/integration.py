"""Gyro error model in integrated INS/GNSS navigation: random constant against first-order Markov
(Book §3.4).

Both gyro-error truths are simulated through :mod:`fogbook.sim` (a driven vehicle, :class:`fogbook.sim.Imu`
with :class:`fogbook.sim.FogSpec`, a :class:`fogbook.sim.GnssReceiver` with an outage) and each record is
integrated by :func:`fogbook.integration.loosely_coupled` with both filter models:

* random constant  eps' = 0             (``SensorErrorModel(gyro="constant")``, no driving noise);
* first-order Markov eps' = -eps/tau + w, E[w w] = 2 sigma^2/tau   (``IntegrationConfig.from_specs`` of the
  Markov FogSpec: ``SensorErrorModel(gyro="markov", gyro_tc=tau)``, drive sqrt(2 sigma^2 / tau)).

Consistency is judged at the GNSS epochs by the fraction of epochs whose error lies inside the filter's
own +-3 sigma (0.997 for an honest Gaussian filter) and by the normalised error squared per state,
e_i^2 / sigma_i^2, averaged over epochs (1 for an honest filter; the filter reports only its marginal
sigmas, so this is the diagonal NEES, one state at a time).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..earth import radii
from ..ins_errors import STATE
from .._random import check_seeds
from ..integration import IntegrationConfig, loosely_coupled, loosely_coupled_batch
from ..rotation import quat_from_rotvec, quat_multiply
from ..sim import AccelSpec, FogSpec, GnssReceiver, Imu, Segment, driven
from ..units import DEG, from_si, to_si
from ..validate import check_int, check_positive

__all__ = ["GyroModelNavStudy", "gyro_model_navigation_study", "drive_segments", "TRUTHS", "MODELS"]

TRUTHS = ("constant", "markov")
MODELS = ("constant", "markov")


def drive_segments() -> list:
    """A 600-s drive (Book §3.4): start, accelerate to 12 m/s, two turns, an S-bend, braking and restart.

    The heading is observable through the accelerations before the outage.

    Returns
    -------
    list of fogbook.sim.motion.Segment
        The segments, for :func:`fogbook.sim.driven`.
    """
    S = Segment
    return [S.cruise(20.0), S.accelerate(20.0, 12.0), S.cruise(60.0), S.turn(20.0, np.pi / 2), S.cruise(60.0),
            S(20.0, dspeed=-6.0, dheading=-np.pi / 2), S.cruise(60.0), S.turn(15.0, 1.0), S.turn(15.0, -1.0),
            S.accelerate(20.0, 6.0), S.cruise(140.0), S.turn(30.0, np.pi / 3), S.cruise(120.0)]


@dataclass(frozen=True)
class GyroModelNavStudy:
    """Both gyro truths against both filter models in loosely coupled INS/GNSS navigation (Book §3.4).

    Keys of the dicts are (truth, model) pairs of :data:`TRUTHS` and :data:`MODELS`.

    Attributes
    ----------
    t : (k,) GNSS epochs (s).
    outage : (start, end) of the GNSS outage (s).
    valid : (k,) whether each fix was used.
    heading_err, heading_sigma : dict
        (truth, model) -> (runs, k) heading error phi_U of the integrated solution and the filter's 1 sigma (rad).
    pos_err, pos_sigma : dict
        (truth, model) -> (runs, k, 2) east/north position error and 1 sigma (m).
    nav_nees : dict
        (truth, model) -> (runs, k) diagonal NEES of the 9 navigation states averaged over them.
    sigma_deg_h, tc_s : float
        The gyro error's sigma (deg/h) and correlation time (s).
    seeds : tuple of int or None
        The runs' seeds, when the study was run on a seed set.
    """

    t: np.ndarray
    outage: tuple
    valid: np.ndarray
    heading_err: dict
    heading_sigma: dict
    pos_err: dict
    pos_sigma: dict
    nav_nees: dict
    sigma_deg_h: float
    tc_s: float
    seeds: tuple | None = None

    def _during(self) -> np.ndarray:
        return (self.t >= self.outage[0]) & (self.t <= self.outage[1])

    def inside_3sigma(self, key) -> dict:
        """Fraction of (run, epoch) pairs inside +-3 sigma: heading, horizontal position (both axes).

        Parameters
        ----------
        key : (str, str)
            (truth, model).

        Returns
        -------
        dict of str to float
            "heading" and "position" fractions.
        """
        h = np.abs(self.heading_err[key]) <= 3 * self.heading_sigma[key]
        p = np.all(np.abs(self.pos_err[key]) <= 3 * self.pos_sigma[key], axis=-1)
        return {"heading": float(h.mean()), "position": float(p.mean())}

    def rms_heading(self, key) -> float:
        """RMS heading error (rad) over runs and the epochs after the first 100 s (converged).

        Parameters
        ----------
        key : (str, str)
            (truth, model).

        Returns
        -------
        float
            The RMS (rad).
        """
        late = self.t > 100.0
        return float(np.sqrt(np.mean(self.heading_err[key][:, late] ** 2)))

    def outage_drift(self, key) -> float:
        """Largest horizontal position error (m) during the outage, RMS over runs.

        Parameters
        ----------
        key : (str, str)
            (truth, model).

        Returns
        -------
        float
            The drift (m).
        """
        d = np.hypot(*np.moveaxis(self.pos_err[key][:, self._during()], -1, 0)).max(axis=1)
        return float(np.sqrt(np.mean(d**2)))

    def mean_nees(self, key) -> float:
        """Diagonal NEES of the navigation states, averaged over runs and epochs (1 if honest).

        Parameters
        ----------
        key : (str, str)
            (truth, model).

        Returns
        -------
        float
            The mean NEES.
        """
        return float(np.mean(self.nav_nees[key]))

    def run_inside_3sigma(self, key) -> dict:
        """Per run: fraction of epochs inside +-3 sigma, heading and horizontal position (both axes).

        Parameters
        ----------
        key : (str, str)
            (truth, model).

        Returns
        -------
        dict of str to numpy.ndarray
            "heading" and "position", each (runs,).
        """
        h = np.abs(self.heading_err[key]) <= 3 * self.heading_sigma[key]
        p = np.all(np.abs(self.pos_err[key]) <= 3 * self.pos_sigma[key], axis=-1)
        return {"heading": h.mean(axis=1), "position": p.mean(axis=1)}

    def run_outage_drift(self, key) -> np.ndarray:
        """Per run: largest horizontal position error (m) during the outage.

        Parameters
        ----------
        key : (str, str)
            (truth, model).

        Returns
        -------
        numpy.ndarray
            (runs,) drifts (m).
        """
        return np.hypot(*np.moveaxis(self.pos_err[key][:, self._during()], -1, 0)).max(axis=1)

    def run_nees(self, key) -> np.ndarray:
        """Per run: diagonal NEES of the 9 navigation states averaged over the epochs.

        Parameters
        ----------
        key : (str, str)
            (truth, model).

        Returns
        -------
        numpy.ndarray
            (runs,) NEES.
        """
        return np.mean(self.nav_nees[key], axis=1)

    def table(self) -> str:
        """One row per (truth, model): RMS heading, outage drift, fractions inside 3 sigma, NEES.

        Returns
        -------
        str
            The table.
        """
        lines = [f"{'truth':>9} {'model':>9} {'RMS psi (arcmin)':>17} {'outage drift (m)':>17} "
                 f"{'in 3sig: psi':>13} {'pos':>6} {'NEES':>7}"]
        for tr in TRUTHS:
            for m in MODELS:
                k = (tr, m)
                f = self.inside_3sigma(k)
                lines.append(f"{tr:>9} {m:>9} {from_si(self.rms_heading(k), 'arcmin'):17.2f} "
                             f"{self.outage_drift(k):17.1f} {f['heading']:13.3f} {f['position']:6.3f} "
                             f"{self.mean_nees(k):7.2f}")
        return "\n".join(lines)

    def summary(self) -> str:
        """The gyro error, the outage and :meth:`table`.

        Returns
        -------
        str
            The text.
        """
        return (f"gyro error sigma {self.sigma_deg_h} deg/h, tau {self.tc_s:.0f} s, outage {self.outage[0]:.0f}-"
                f"{self.outage[1]:.0f} s\n" + self.table())


def _configs(gyro_markov: FogSpec, accel: AccelSpec, sigma: float, **common) -> dict:
    """The two filter models of the same gyro: random constant (prior sigma, no drive) and Markov
    (from_specs of the Markov FogSpec: state -1/tau, drive sqrt(2 sigma^2/tau))."""
    markov = IntegrationConfig.from_specs(gyro_markov, accel, **common)
    constant = IntegrationConfig(arw=markov.arw, vrw=markov.vrw, gyro_sigma=sigma, gyro_drive=0.0, **common)
    return {"constant": constant, "markov": markov}


def gyro_model_navigation_study(n_runs: int = 1, *, sigma_deg_h: float = 0.5, tc_s: float = 120.0,
                                outage=(420.0, 510.0), fs: float = 20.0, lat: float = 34.0 * DEG,
                                arw_deg_sqrt_h: float = 0.02, accel_bias_ug: float = 100.0,
                                rng=0, seeds=None) -> GyroModelNavStudy:
    """Both gyro truths through both filter models in loosely coupled INS/GNSS navigation (Book §3.4).

    Simulate a drive (:func:`drive_segments`) with a gyro whose error is either a random constant (per axis
    N(0, sigma^2), held) or a first-order Markov process (sigma, tau = ``tc_s``), GNSS position and velocity at
    1 Hz with an ``outage``, and integrate each record with both filter models. The initial attitude is off by
    [20", -20", 3'] and covered by the filter's prior.

    Parameters
    ----------
    n_runs : int
        Runs (without ``seeds``).
    sigma_deg_h : float
        The gyro error's sigma (deg/h).
    tc_s : float
        The Markov correlation time (s).
    outage : (float, float)
        GNSS outage (start, end) (s).
    fs : float
        IMU rate (Hz).
    lat : float
        Latitude (rad).
    arw_deg_sqrt_h : float
        Gyro ARW (deg/sqrt(h)).
    accel_bias_ug : float
        Accelerometer bias sigma (ug).
    rng : numpy.random.Generator or int
        Source of the draws without ``seeds``.
    seeds : sequence of int, optional
        One seed per run (e.g. :func:`fogbook.book.claims.seed_set`): run k draws its GNSS noise, constant
        biases and IMU noise from ``seeds[k]`` alone, exactly as the one-run study with ``rng=seeds[k]`` does,
        and all runs go through the filters together (:func:`fogbook.integration.loosely_coupled_batch`);
        ``n_runs`` and ``rng`` are then not used.

    Returns
    -------
    GyroModelNavStudy
        Errors, sigmas and NEES per (truth, model).
    """
    if seeds is not None:
        return _navigation_ensemble(check_seeds(seeds), sigma_deg_h=sigma_deg_h, tc_s=tc_s, outage=outage, fs=fs,
                                    lat=lat, arw_deg_sqrt_h=arw_deg_sqrt_h, accel_bias_ug=accel_bias_ug)
    n_runs = check_int(n_runs, "n_runs", minimum=1)
    check_positive(sigma_deg_h, "sigma_deg_h")
    check_positive(tc_s, "tc_s")
    gen = np.random.default_rng(rng) if not isinstance(rng, np.random.Generator) else rng
    truth, accel, gyro_markov, cfgs, q0 = _navigation_setup(sigma_deg_h, tc_s, fs, lat, arw_deg_sqrt_h,
                                                            accel_bias_ug)
    keys = [(t, m) for t in TRUTHS for m in MODELS]
    out = {name: {k: [] for k in keys} for name in ("he", "hs", "pe", "ps", "nees")}
    r_m, r_n = radii(lat)
    for _ in range(n_runs):
        gnss = GnssReceiver(outages=(tuple(outage),)).measure(truth, rng=gen)
        for tr in TRUTHS:
            if tr == "constant":
                gyro = [FogSpec(bias_deg_h=b, arw_deg_sqrt_h=arw_deg_sqrt_h) for b in gen.normal(0.0, sigma_deg_h, 3)]
            else:
                gyro = gyro_markov
            data = Imu(gyro=gyro, accel=accel).measure(truth, rng=gen)
            for m in MODELS:
                res = loosely_coupled(data, gnss, q0, truth.vel_n[0], truth.pos[0], cfgs[m])
                e = res.errors(truth)
                idx = np.searchsorted(e.t, res.t_fix - 1e-9)
                err = np.concatenate([e.att[idx], e.vel[idx], e.pos[idx]], axis=1)
                std = res.std[:, STATE.nav]
                k = (tr, m)
                out["he"][k].append(err[:, 2])
                out["hs"][k].append(std[:, 2])
                out["pe"][k].append(e.pos_m[idx, :2])
                out["ps"][k].append(np.stack([std[:, 7] * r_n * np.cos(lat), std[:, 6] * r_m], axis=1))
                out["nees"][k].append(np.mean((err / std) ** 2, axis=1))
    arr = {name: {k: np.array(v) for k, v in d.items()} for name, d in out.items()}
    return GyroModelNavStudy(res.t_fix, tuple(float(x) for x in outage), res.valid, arr["he"], arr["hs"], arr["pe"],
                             arr["ps"], arr["nees"], float(sigma_deg_h), float(tc_s))


def _navigation_setup(sigma_deg_h, tc_s, fs, lat, arw_deg_sqrt_h, accel_bias_ug):
    """Truth, sensor specs, the two filter configs and the initial attitude shared by every run."""
    truth = driven(drive_segments(), fs, lat)
    accel = AccelSpec(bias_ug=accel_bias_ug, vrw_ug_sqrt_hz=20.0)
    gyro_markov = FogSpec(markov_sigma_deg_h=sigma_deg_h, markov_tc_s=tc_s, arw_deg_sqrt_h=arw_deg_sqrt_h)
    sigma = to_si(sigma_deg_h, "deg/h")
    att_sigma = (to_si(30.0, "arcsec"),) * 2 + (to_si(5.0, "arcmin"),)
    cfgs = _configs(gyro_markov, accel, sigma, measure="posvel", att_sigma=att_sigma, vel_sigma=0.05,
                    pos_sigma=3.0, accel_sigma=to_si(2 * accel_bias_ug, "ug"))
    phi0 = np.array([to_si(20.0, "arcsec"), -to_si(20.0, "arcsec"), to_si(3.0, "arcmin")])
    q0 = quat_multiply(quat_from_rotvec(-phi0), truth.q_bn[0])
    return truth, accel, gyro_markov, cfgs, q0


def _navigation_ensemble(seeds, *, sigma_deg_h, tc_s, outage, fs, lat, arw_deg_sqrt_h,
                         accel_bias_ug) -> GyroModelNavStudy:
    """The study with one seed per run, all 4 x len(seeds) filter runs in one batch."""
    check_positive(sigma_deg_h, "sigma_deg_h")
    check_positive(tc_s, "tc_s")
    truth, accel, gyro_markov, cfgs, q0 = _navigation_setup(sigma_deg_h, tc_s, fs, lat, arw_deg_sqrt_h,
                                                            accel_bias_ug)
    keys = [(t, m) for t in TRUTHS for m in MODELS]
    imus, fixes, configs, labels = [], [], [], []
    for seed in seeds:
        gen = np.random.default_rng(seed)       # the draw order of the one-run study with rng=seed
        gnss = GnssReceiver(outages=(tuple(outage),)).measure(truth, rng=gen)
        for tr in TRUTHS:
            if tr == "constant":
                gyro = [FogSpec(bias_deg_h=b, arw_deg_sqrt_h=arw_deg_sqrt_h) for b in gen.normal(0.0, sigma_deg_h, 3)]
            else:
                gyro = gyro_markov
            data = Imu(gyro=gyro, accel=accel).measure(truth, rng=gen)
            for m in MODELS:
                imus.append(data), fixes.append(gnss), configs.append(cfgs[m]), labels.append((tr, m))
    results = loosely_coupled_batch(imus, fixes, q0, truth.vel_n[0], truth.pos[0], configs)
    out = {name: {k: [] for k in keys} for name in ("he", "hs", "pe", "ps", "nees")}
    r_m, r_n = radii(lat)
    for res, k in zip(results, labels):
        e = res.errors(truth)
        idx = np.searchsorted(e.t, res.t_fix - 1e-9)
        err = np.concatenate([e.att[idx], e.vel[idx], e.pos[idx]], axis=1)
        std = res.std[:, STATE.nav]
        out["he"][k].append(err[:, 2])
        out["hs"][k].append(std[:, 2])
        out["pe"][k].append(e.pos_m[idx, :2])
        out["ps"][k].append(np.stack([std[:, 7] * r_n * np.cos(lat), std[:, 6] * r_m], axis=1))
        out["nees"][k].append(np.mean((err / std) ** 2, axis=1))
    arr = {name: {k: np.array(v) for k, v in d.items()} for name, d in out.items()}
    res = results[-1]
    return GyroModelNavStudy(res.t_fix, tuple(float(x) for x in outage), res.valid, arr["he"], arr["hs"], arr["pe"],
                             arr["ps"], arr["nees"], float(sigma_deg_h), float(tc_s), tuple(seeds))
