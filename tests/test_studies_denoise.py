"""fogbook.studies.denoise: static strapdown navigation with real-time-filtered gyro outputs and its
error-model prediction (Book §1.5.3).

References, each independent of the code under test:

* the filter: :func:`fogbook.denoise.steady_state_denoise` (the algorithm the study vectorises) and the
  AR(1) closed form y_t = (1 - K) phi y_{t-1} + K z_t, DC gain K / (1 - (1 - K) phi);
* the gyro-error process: the closed-form variance of the interval mean of an Ornstein-Uhlenbeck process
  plus white noise, its PSD at 0 Hz (2 sigma^2 T_c + N^2), and simulated records (:mod:`fogbook.sim`);
* the navigation covariance: :func:`fogbook.arw.static_error_sigma` (closed form, white noise) and the
  continuous 15-state model of :mod:`fogbook.ins_errors` with a Markov gyro state (Van Loan);
* the Monte Carlo: the nonlinear navigation against those, with chi-square bounds on the sample variance.

Statistical bounds are set at two-sided probability 1e-4 per check (the seeds are fixed anyway).
"""
import math

import numpy as np
import pytest
from scipy.stats import chi2

from fogbook import arw, denoise, ins_errors, sim, strapdown
from fogbook.ins_errors import STATE
from fogbook.studies import denoise as study

LAT = math.radians(34.0)
MARKOV = sim.FogSpec(arw_deg_sqrt_h=0.01, markov_sigma_deg_h=0.3, markov_tc_s=60.0)
WHITE = sim.FogSpec(arw_deg_sqrt_h=0.01)


def _model(spec: sim.FogSpec, dt: float = 1.0) -> denoise.ArNoiseModel:
    """The AR(1)-plus-white model of an ARW + Markov gyro sampled every dt (Book §1.4.2)."""
    phi = math.exp(-dt / spec.markov_tc_s)
    q = spec.markov_sigma**2 * (1 - phi**2)
    return denoise.ArNoiseModel(np.array([phi]), q, spec.arw**2 / dt, q / (1 - phi**2))


MODEL = _model(MARKOV)


def _bounds(dof: int, p: float = 1e-4) -> tuple[float, float]:
    """Bounds of (sample variance / true variance) for ``dof`` zero-mean Gaussian samples."""
    lo, hi = chi2.ppf([p / 2, 1 - p / 2], dof)
    return float(lo / dof), float(hi / dof)


# ----------------------------------------------------------------------------- the filter
def test_filter_coefficients_are_the_ar1_closed_form():
    """num = [K, 0], den = [1, -(1 - K) phi], DC gain K / (1 - (1 - K) phi), K from the Riccati solution."""
    num, den, dc = study.filter_coefficients(MODEL)
    K, phi = denoise.steady_state(MODEL).K[0], MODEL.ar[0]
    assert num == pytest.approx([K, 0.0], abs=1e-15)
    assert den == pytest.approx([1.0, -(1 - K) * phi], rel=1e-13)
    assert dc == pytest.approx(K / (1 - (1 - K) * phi), rel=1e-12)
    assert dc == pytest.approx(denoise.steady_state(MODEL).dc_gain, rel=1e-12)


@pytest.mark.parametrize("variant", study.VARIANTS)
def test_filter_rates_equals_steady_state_denoise(variant):
    """Vectorised over runs and axes, the filter is fogbook.denoise.steady_state_denoise axis by axis
    (round-off only: < 1e-12 of the signal)."""
    gen = np.random.default_rng(3)
    known = np.array([1e-5, 6e-5, 4e-5])
    rates = known + 3e-6 * gen.standard_normal((2, 400, 3))
    y = study.filter_rates(rates, MODEL, known_rate=known, variant=variant)
    dc = denoise.steady_state(MODEL).dc_gain
    for r in range(2):
        for i in range(3):
            z = rates[r, :, i]
            if variant == "raw":
                ref = z
            elif variant == "earth_rate_in":
                ref = denoise.steady_state_denoise(z, MODEL, mean=0.0)
            else:
                ref = denoise.steady_state_denoise(z, MODEL, mean=float(known[i]))
                if variant == "unit_dc_gain":
                    ref = (ref - known[i]) / dc + known[i]
            assert np.max(np.abs(y[r, :, i] - ref)) < 1e-12 * np.max(np.abs(ref))


def test_filter_rates_checks_input():
    with pytest.raises(ValueError):
        study.filter_rates(np.zeros((10, 2)), MODEL)
    with pytest.raises(ValueError):
        study.filter_rates(np.zeros((10, 3)), MODEL, variant="smoothed")
    with pytest.raises(TypeError):
        study.filter_rates(np.zeros((10, 3)), "model")


# ----------------------------------------------------------------------------- the gyro-error process
def test_raw_process_variance_and_psd_are_closed_forms():
    """Interval mean of OU (sigma, T_c) + white N over dt: variance 2 sigma^2 T_c^2 (u - 1 + e^-u) / dt^2 + N^2/dt
    (u = dt/T_c), two-sided PSD at 0 Hz 2 sigma^2 T_c + N^2 (round-off: 1e-10)."""
    for dt in (1.0, 0.1):
        p = study.gyro_error_process(MARKOV, dt)
        s, tc, n = MARKOV.markov_sigma, MARKOV.markov_tc_s, MARKOV.arw
        u = dt / tc
        var = 2 * s**2 * tc**2 * (u - 1 + math.exp(-u)) / dt**2 + n**2 / dt
        assert p.variance == pytest.approx(var, rel=1e-10)
        assert p.psd(0.0)[0] == pytest.approx(2 * s**2 * tc + n**2, rel=1e-10)
    w = study.gyro_error_process(WHITE, 1.0)
    assert w.variance == pytest.approx(WHITE.arw**2, rel=1e-12)
    assert w.psd([0.0, 0.3]) == pytest.approx([WHITE.arw**2] * 2, rel=1e-12)


def test_filtered_process_psd_is_filter_gain_squared():
    """Through the filter the PSD is |H(f)|^2 times the raw PSD; at 0 Hz that is G^2 (1 with unit DC gain)."""
    num, den, G = study.filter_coefficients(MODEL)
    raw = study.gyro_error_process(MARKOV, 1.0)
    filt = study.gyro_error_process(MARKOV, 1.0, MODEL)
    unit = study.gyro_error_process(MARKOV, 1.0, MODEL, unit_dc_gain=True)
    f = np.array([0.0, 2e-4, 0.01, 0.1, 0.4])
    zinv = np.exp(-2j * np.pi * f)
    H = (num[0] + num[1] * zinv) / (den[0] + den[1] * zinv)
    assert filt.psd(f) == pytest.approx(np.abs(H) ** 2 * raw.psd(f), rel=1e-9)
    assert unit.psd(f) == pytest.approx(np.abs(H / G) ** 2 * raw.psd(f), rel=1e-9)
    assert unit.psd(0.0)[0] == pytest.approx(raw.psd(0.0)[0], rel=1e-10)


def test_filtered_process_variance_matches_simulated_records():
    """40 simulated 20 000-s records (fogbook.sim), filtered by fogbook.denoise.steady_state_denoise (first 200 s
    dropped): the mean sample variance and lag-20 autocovariance are the process's within 4 standard errors of the
    40-record mean."""
    filt = study.gyro_error_process(MARKOV, 1.0, MODEL)
    A, C, D, P0 = filt.A, filt.C, filt.D, filt.P0
    B = filt.B
    # lag-k autocovariance of the state-space process: C A^k (A P0 C' + B D') for k >= 1
    lag = 20
    cross = A @ P0 @ C + B @ D
    acov = float(C @ np.linalg.matrix_power(A, lag - 1) @ cross)
    v, c = [], []
    for seed in range(40):
        e = denoise.steady_state_denoise(sim.simulate_gyro_error(MARKOV, 20000, 1.0, rng=seed), MODEL, mean=0.0)[200:]
        v.append(np.mean(e**2))
        c.append(np.mean(e[lag:] * e[:-lag]))
    for vals, ref in ((v, filt.variance), (c, acov)):
        vals = np.asarray(vals)
        assert abs(vals.mean() - ref) < 4 * vals.std(ddof=1) / math.sqrt(vals.size), (vals.mean(), ref)


def test_process_refuses_unmodelled_terms():
    for field in ("bias_instability_deg_h", "rrw_deg_h_sqrt_h", "bias_deg_h", "quant_arcsec", "scale_factor_ppm"):
        with pytest.raises(ValueError, match=field):
            study.gyro_error_process(MARKOV.replace(**{field: 0.01}), 1.0)
    with pytest.raises(TypeError):
        study.gyro_error_process("gyro", 1.0)
    with pytest.raises(TypeError):
        study.static_covariance(LAT, "process", 10.0)


# ----------------------------------------------------------------------------- navigation covariance
def test_white_noise_covariance_matches_arw_closed_form():
    """ARW only: the interval-held discrete model against fogbook.arw.static_error_sigma (continuous white noise,
    exact modal form) at 10 min, 30 min and 1 h; they differ by the 1-s hold only (measured < 1e-6; bound 1e-5)."""
    t, P = study.static_covariance(LAT, study.gyro_error_process(WHITE, 1.0), 3600.0)
    idx = [600, 1800, 3600]
    cf = arw.static_error_sigma(WHITE.arw, t[idx], LAT)
    pos = np.sqrt(study.position_variance_m2(P[idx], LAT))
    got = {"tilt_east": np.sqrt(P[idx, 0, 0]), "tilt_north": np.sqrt(P[idx, 1, 1]), "heading": np.sqrt(P[idx, 2, 2]),
           "velocity_east": np.sqrt(P[idx, 3, 3]), "velocity_north": np.sqrt(P[idx, 4, 4]),
           "position_east": pos[:, 0], "position_north": pos[:, 1]}
    for name, val in got.items():
        assert val == pytest.approx(getattr(cf, name), rel=1e-5), name


def test_markov_covariance_matches_continuous_15_state_model():
    """Markov only: against fogbook.ins_errors' continuous 15-state model with a first-order Markov gyro state
    (drive sqrt(2 sigma^2 / T_c), stationary start), discretised by Van Loan; the interval-mean process and the
    continuous state drive the navigation identically to first order (measured < 1e-6; bound 1e-5)."""
    spec = sim.FogSpec(markov_sigma_deg_h=0.3, markov_tc_s=60.0)
    t, P = study.static_covariance(LAT, study.gyro_error_process(spec, 1.0), 3600.0)
    F = ins_errors.error_dynamics(LAT, sensors=ins_errors.SensorErrorModel(gyro="markov", gyro_tc=60.0),
                                  vertical="fixed")
    G = ins_errors.noise_input(vertical="fixed")
    Qc = ins_errors.noise_psd(gyro_drive=math.sqrt(2 * spec.markov_sigma**2 / 60.0))
    Phi, Qd = ins_errors.discretize(F, G, Qc, 1.0)
    P0 = np.zeros((15, 15))
    P0[STATE.eps, STATE.eps] = np.eye(3) * spec.markov_sigma**2
    ref = ins_errors.propagate_covariance(Phi, Qd, P0, 3600)
    for name in ("phi_E", "phi_N", "phi_U", "dv_E", "dv_N", "dlat", "dlon"):
        i = STATE.index(name)
        assert P[[600, 3600], i, i] == pytest.approx(ref[[600, 3600], i, i], rel=1e-5), name


# ----------------------------------------------------------------------------- the Monte Carlo
def test_raw_variant_is_plain_navigation_of_the_imu_data():
    """Without warm-up the raw variant is fogbook.strapdown.navigate on sim.Imu(gyro).measure(truth, rng=seed)."""
    seeds = (5, 6)
    nav = study.static_navigation(MARKOV, MODEL, seeds, lat=LAT, duration=120.0, warmup=0.0, variants=("raw",))
    truth = sim.static(120.0, 1.0, LAT)
    for k, s in enumerate(seeds):
        d = sim.Imu(MARKOV, sim.AccelSpec()).measure(truth, rng=s)
        ref = strapdown.nav_errors(strapdown.navigate(d.dtheta, d.dv, d.dt, att0=truth.q_bn[0], vel0=truth.vel_n[0],
                                                      pos0=truth.pos[0], n_samples=1, vertical="fixed"), truth)
        assert np.array_equal(nav.errors["raw"].pos_m[k], ref.pos_m)
        assert np.array_equal(nav.errors["raw"].att[k], ref.att)
    assert nav.t[-1] == 120.0 and nav.warmup == 0.0
    assert nav.known_rate == pytest.approx(sim.static(1.0, 1.0, LAT).dtheta[0], rel=1e-12)


def test_static_navigation_checks_input():
    with pytest.raises(TypeError):
        study.static_navigation("gyro", MODEL, (1, 2), lat=LAT)
    with pytest.raises(ValueError):
        study.static_navigation(MARKOV, MODEL, (1, 2), lat=LAT, variants=("raw", "raw"))
    with pytest.raises(ValueError):
        study.static_navigation(MARKOV, MODEL, (1, 2), lat=LAT, warmup=-1.0)


@pytest.fixture(scope="module")
def white_runs():
    """200 static 30-min navigations of an ARW-only IMU, raw and with the unit-DC-gain filter."""
    return study.static_navigation(WHITE, MODEL, tuple(range(200)), lat=LAT, duration=1800.0, warmup=100.0,
                                   variants=("raw", "unit_dc_gain"))


def test_white_noise_monte_carlo_matches_closed_form(white_runs):
    """White noise only, raw: the sample variance of 200 runs at 30 min over fogbook.arw's closed form (and the
    study's covariance) within the chi2(200) bounds for the east/north position and heading errors."""
    nav = white_runs
    cf = arw.static_error_sigma(WHITE.arw, 1800.0, LAT)
    e = nav.errors["raw"]
    lo, hi = _bounds(200)
    for val, sd in ((e.pos_m[:, -1, 0], cf.position_east[0]), (e.pos_m[:, -1, 1], cf.position_north[0]),
                    (e.att[:, -1, 2], cf.heading[0])):
        assert lo < np.mean(val**2) / sd**2 < hi


def test_white_noise_monte_carlo_with_filter_matches_its_prediction(white_runs):
    """White noise through the unit-DC-gain filter: the same 200 runs against the study's covariance of the filtered
    process within the chi2(200) bounds, and the per-run ratio filtered / raw of the position mean square over the
    30 min against the predicted ratio within 4 standard errors."""
    nav = white_runs
    t, P = study.static_covariance(LAT, study.gyro_error_process(WHITE, 1.0, MODEL, unit_dc_gain=True), 1800.0)
    _, P_raw = study.static_covariance(LAT, study.gyro_error_process(WHITE, 1.0), 1800.0)
    e = nav.errors["unit_dc_gain"]
    lo, hi = _bounds(200)
    pv = study.position_variance_m2(P[-1], LAT)
    for val, var in ((e.pos_m[:, -1, 0], pv[0]), (e.pos_m[:, -1, 1], pv[1]), (e.att[:, -1, 2], P[-1, 2, 2])):
        assert lo < np.mean(val**2) / var < hi
    ratio = (nav.horizontal_rms_m("unit_dc_gain") / nav.horizontal_rms_m("raw")) ** 2
    pred = (study.position_variance_m2(P, LAT).sum(-1).mean()
            / study.position_variance_m2(P_raw, LAT).sum(-1).mean())
    assert abs(ratio.mean() - pred) < 4 * ratio.std(ddof=1) / math.sqrt(ratio.size), (ratio.mean(), pred)


def test_markov_monte_carlo_ratio_matches_prediction():
    """ARW + Markov gyro, 60 runs of 30 min: the per-run ratio (filtered / raw RMS horizontal position error over
    the run) for the as-built and the unit-DC-gain filter against the model's ratio within 4 standard errors; the
    Earth rate left in the filtered record makes the error larger than raw on every run."""
    nav = study.static_navigation(MARKOV, MODEL, tuple(range(300, 360)), lat=LAT, duration=1800.0, warmup=300.0)
    _, P_raw = study.static_covariance(LAT, study.gyro_error_process(MARKOV, 1.0), 1800.0)
    raw_ms = study.position_variance_m2(P_raw, LAT).sum(-1).mean()
    for variant, unit in (("filtered", False), ("unit_dc_gain", True)):
        _, P = study.static_covariance(LAT, study.gyro_error_process(MARKOV, 1.0, MODEL, unit_dc_gain=unit), 1800.0)
        pred = math.sqrt(study.position_variance_m2(P, LAT).sum(-1).mean() / raw_ms)
        ratio = nav.horizontal_rms_m(variant) / nav.horizontal_rms_m("raw")
        assert abs(ratio.mean() - pred) < 4 * ratio.std(ddof=1) / math.sqrt(ratio.size), (variant, ratio.mean(), pred)
    assert np.all(nav.horizontal_rms_m("earth_rate_in") > nav.horizontal_rms_m("raw"))
    assert nav.dc_gain == pytest.approx(denoise.steady_state(MODEL).dc_gain, rel=1e-12)
