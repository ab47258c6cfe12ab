"""fogbook.arw (Book chapter 2): ARW units, the three estimators, static navigation error, LOS jitter.

Every closed form is checked against an independent reference: the Van Loan covariance
propagation of fogbook.ins_errors (its own F matrix, written separately), numerical quadrature
of the impulse responses, the short-time Taylor terms, simulated white noise of known N from
fogbook.sim, and a time-domain simulation of the line-of-sight loop.
"""
import numpy as np
import pytest
from scipy.integrate import quad

from fogbook import arw, earth, units
from fogbook.data import find_psins_file, read_psins_imu
from fogbook.ins_errors import STATE, ImuErrorSpec, static_covariance
from fogbook.sim import FogSpec, simulate_gyro_error

LAT = units.to_si(34.246, "deg")
N01 = units.to_si(0.01, "deg/sqrt(h)")


# ----------------------------------------------------------------------------- units and definitions
def test_units_of_arw():
    """1 deg/sqrt(h) = 60 deg/h/sqrt(Hz) = pi/180/60 rad/sqrt(s) (exact factors, 1e-15)."""
    assert units.to_si(1.0, "deg/sqrt(h)") == pytest.approx(np.pi / 180 / 60, rel=1e-15)
    assert units.to_si(60.0, "deg/h/sqrt(Hz)") == pytest.approx(units.to_si(1.0, "deg/sqrt(h)"), rel=1e-15)


def test_rate_sigma_conventions_on_simulated_noise():
    """sigma of 1 s averages equals N (fs = 1); sigma in a B-Hz bandwidth is N sqrt(2B).

    Simulated 100 Hz white noise, 1 h, averaged to 1 s: 3600 values, sample sigma within 5 %
    (1/sqrt(2*3600) = 1.2 % standard error, 4 sigma)."""
    x = simulate_gyro_error(FogSpec(arw_deg_sqrt_h=0.01), 360_000, 100.0, rng=3)
    one_s = x.reshape(-1, 100).mean(axis=1)
    assert arw.arw_from_rate_sigma(np.std(one_s), fs=1.0) == pytest.approx(N01, rel=0.05)
    assert arw.arw_from_rate_sigma(2.0, bandwidth_hz=2.0) == pytest.approx(1.0, rel=1e-15)
    assert arw.rate_sigma_from_arw(N01, bandwidth_hz=0.5) == pytest.approx(N01, rel=1e-15)
    assert arw.arw_from_psd(4.0) == 2.0 and arw.arw_from_psd(8.0, sided="one") == 2.0
    with pytest.raises(ValueError, match="exactly one"):
        arw.arw_from_rate_sigma(1.0, fs=1.0, bandwidth_hz=1.0)


def test_angle_walk_and_crossover():
    """N sqrt(t*) = eps t* at t* = (N/eps)^2 (algebra, 1e-12)."""
    eps = units.to_si(0.01, "deg/h")
    tc = arw.arw_bias_crossover(N01, eps)
    assert tc == pytest.approx(3600.0, rel=1e-12)       # 0.01 deg/sqrt(h) vs 0.01 deg/h: 1 h
    assert arw.angle_walk_sigma(N01, tc)[0] == pytest.approx(eps * tc, rel=1e-12)


# ----------------------------------------------------------------------------- estimators
@pytest.fixture(scope="module")
def white_record():
    """1 h of 100 Hz white rate noise, N = 0.01 deg/sqrt(h), fixed seed."""
    return simulate_gyro_error(FogSpec(arw_deg_sqrt_h=0.01), 360_000, 100.0, rng=11)


@pytest.mark.parametrize("method, rel", [("allan", 0.03), ("psd", 0.01), ("angle", 0.05)])
def test_estimators_hit_known_arw(white_record, method, rel):
    """Each estimator recovers the simulated N. Tolerances from each method's own spread on 1 h:
    Allan at 1 s ~1 % (EDF ~5400), PSD ~0.2 % (dof 3.6e5), angle (360 records of 10 s) ~3.7 %;
    the 95 % interval contains the truth."""
    e = arw.estimate_arw(white_record, 100.0, method)
    assert e.value == pytest.approx(N01, rel=rel)
    assert e.contains(N01)
    assert e.ci_low < e.value < e.ci_high


def test_estimators_agree_within_intervals(white_record):
    """The three 95 % intervals overlap pairwise on the same white record."""
    est = [arw.estimate_arw(white_record, 100.0, m) for m in arw.METHODS]
    for a in est:
        for b in est:
            assert a.ci_low <= b.ci_high and b.ci_low <= a.ci_high


def test_estimator_intervals_have_their_coverage():
    """Coverage of the PSD and angle 95 % intervals over 200 short records (2 min each): the count
    of misses is binomial(200, 0.05) = 10 +- 3; accept 2..22 (the chi-square intervals are exact
    for white Gaussian noise)."""
    rng = np.random.default_rng(7)
    misses = {"psd": 0, "angle": 0}
    for _ in range(200):
        x = rng.standard_normal(12_000) * N01 * np.sqrt(100.0)
        for m in misses:
            misses[m] += not arw.estimate_arw(x, 100.0, m, segment_s=4.0).contains(N01)
    assert all(2 <= v <= 22 for v in misses.values()), misses


def test_quantisation_biases_short_tau_estimators_as_documented():
    """Quantisation (angle step sqrt(12) Q, error variance Q^2 per sample) biases the estimators that
    look at short times: Allan at 1 s and the full-band PSD read far above N. The angle spread over
    records of T s has variance N^2 T + 2 Q^2, so it reads sqrt(N^2 + 2 Q^2/T): checked at T = 10 s
    (within 5 %) and it falls back to N at T = 100 s (within 10 %). N = 0.01 deg/sqrt(h), Q = 1 arcsec.
    (The textbook 3 Q^2/tau^2 Allan term assumes independent quantisation errors; here the angle moves
    less than one step per second, the errors are correlated and the Allan excess is smaller.)"""
    x = simulate_gyro_error(FogSpec(arw_deg_sqrt_h=0.01, quant_arcsec=1.0), 360_000, 100.0, rng=2)
    a, p = (arw.estimate_arw(x, 100.0, m) for m in ("allan", "psd"))
    assert a.ci_low > 1.5 * N01 and p.ci_low > 2 * N01
    Q = units.to_si(1.0, "arcsec")
    g10 = arw.estimate_arw(x, 100.0, "angle", segment_s=10.0)
    assert g10.value == pytest.approx(np.sqrt(N01**2 + 2 * Q**2 / 10.0), rel=0.05)
    assert arw.estimate_arw(x, 100.0, "angle", segment_s=100.0).value == pytest.approx(N01, rel=0.1)


def test_bias_instability_biases_long_records_as_documented():
    """Bias instability raises the angle-spread estimate for long records and the low PSD bins;
    the Allan value at 1 s and the PSD above 1 Hz stay near N. B = 0.05 deg/h over 1-1000 s."""
    spec = FogSpec(arw_deg_sqrt_h=0.01, bias_instability_deg_h=0.05)
    x = simulate_gyro_error(spec, 720_000, 100.0, rng=4)
    a = arw.estimate_arw(x, 100.0, "allan")
    p = arw.estimate_arw(x, 100.0, "psd", band_hz=(1.0, 49.0))
    g = arw.estimate_arw(x, 100.0, "angle", segment_s=200.0)
    assert a.value == pytest.approx(N01, rel=0.05)
    assert p.value == pytest.approx(N01, rel=0.03)
    assert g.ci_low > 1.2 * N01


def test_two_dimensional_records_for_the_angle_method():
    """k records as rows: sigma_theta(T)^2 = N^2 T with T the row length (500 rows of 20 s)."""
    x = np.random.default_rng(1).standard_normal((500, 2000)) * N01 * np.sqrt(100.0)
    e = arw.estimate_arw(x, 100.0, "angle")
    assert e.dof == 499 and e.contains(N01)


def test_estimators_on_the_real_record():
    """The PSINS parked-vehicle RLG record: all three estimates are finite and positive, and on the
    horizontal axes they disagree by more than their intervals — the record is not white noise
    (vehicle disturbances), which is exactly what the disagreement signals."""
    path = find_psins_file()
    if path is None:
        pytest.skip("PSINS record not available")
    rec = read_psins_imu(path)
    rate = rec.dtheta[:, 1] / rec.dt
    est = {m: arw.estimate_arw(rate, 1.0 / rec.dt, m) for m in arw.METHODS}
    assert all(np.isfinite(e.value) and e.value > 0 for e in est.values())
    assert est["allan"].ci_low > est["psd"].ci_high


@pytest.mark.parametrize("method, n", [("allan", 900), ("psd", 1500), ("angle", 1900)])
def test_record_too_short_is_named(method, n):
    with pytest.raises(ValueError, match="too short"):
        arw.estimate_arw(np.zeros(n) + np.arange(n) * 1e-9, 100.0, method)


def test_estimator_bad_inputs():
    x = np.random.default_rng(0).standard_normal(5000)
    with pytest.raises(ValueError, match="method"):
        arw.estimate_arw(x, 100.0, "fft")
    with pytest.raises(ValueError, match="rate"):
        arw.estimate_arw(np.r_[x[:-1], np.nan], 100.0)
    with pytest.raises(ValueError, match="fs"):
        arw.estimate_arw(x, -1.0)
    with pytest.raises(ValueError, match="band_hz"):
        arw.estimate_arw(x, 100.0, "psd", band_hz=(10.0, 1.0))
    with pytest.raises(ValueError, match="confidence"):
        arw.estimate_arw(x, 100.0, confidence=1.5)


# ----------------------------------------------------------------------------- static navigation error
def _covariance_reference(lat, duration, step):
    t, P = static_covariance(lat, np.eye(3), ImuErrorSpec(arw=N01), duration, step)
    R_M, R_N = earth.radii(lat)
    i = {n: STATE.index(n) for n in STATE.names}
    d = lambda n: np.sqrt(P[:, i[n], i[n]])
    return t, {"tilt_east": d("phi_E"), "tilt_north": d("phi_N"), "heading": d("phi_U"),
               "velocity_east": d("dv_E"), "velocity_north": d("dv_N"),
               "position_east": d("dlon") * R_N * np.cos(lat), "position_north": d("dlat") * R_M}


@pytest.mark.parametrize("lat_deg", [0.0, 34.246, -45.0, 75.0])
def test_closed_form_matches_covariance_propagation_over_24h(lat_deg):
    """Modal closed form vs fogbook.ins_errors.static_covariance (Van Loan, its own F): < 1 % over
    0-24 h required; agreement is ~1e-9 because both solve the same linear model exactly."""
    lat = units.to_si(lat_deg, "deg")
    t, ref = _covariance_reference(lat, 86400.0, 120.0)
    s = arw.static_error_sigma(N01, t, lat)
    for name, r in ref.items():
        np.testing.assert_allclose(getattr(s, name)[1:], r[1:], rtol=1e-6, err_msg=name)
    assert np.all(getattr(s, "heading")[0] == 0.0)


@pytest.mark.parametrize("lat_deg", [0.0, 34.246, 60.0])
def test_earth_rate_coupling_is_small_for_white_noise(lat_deg):
    """What Earth-rate coupling changes: the Schuler-only form (W = 0) differs from the covariance by
    at most 4 % per axis and 2 % in the horizontal sums anywhere in 0-24 h (measured: 3.2 % north
    position and 1.6 % horizontal position at the equator, where W cos L couples the heading error
    into the north channel; under 1 % at 1 h). White noise rotated by the Earth-rate terms is still
    white with the same PSD, so the coupling mostly exchanges variance between axes of equal growth."""
    lat = units.to_si(lat_deg, "deg")
    t, ref = _covariance_reference(lat, 86400.0, 300.0)
    s = arw.static_error_sigma(N01, t, lat, model="schuler")
    for name, r in ref.items():
        np.testing.assert_allclose(getattr(s, name)[1:], r[1:], rtol=0.04, err_msg=name)
    exact = arw.static_error_sigma(N01, t, lat)
    for q in ("velocity", "position"):
        np.testing.assert_allclose(s.quantity(q)[1:], exact.quantity(q)[1:], rtol=0.02, err_msg=q)
    k = int(np.searchsorted(t, 3600.0))
    for q in arw.QUANTITIES:
        assert s.quantity(q)[k] == pytest.approx(exact.quantity(q)[k], rel=0.01), q


def test_schuler_forms_against_quadrature_of_impulse_responses():
    """sigma^2 = N^2 int_0^t h(u)^2 du with h = cos(w u), (g/w) sin(w u), R (1 - cos(w u)): scipy quad, 1e-8."""
    R_M, R_N = (float(r) for r in earth.radii(LAT))
    g = float(earth.normal_gravity(LAT, 0.0))
    w = np.sqrt(g / R_N)
    t = 7000.0
    s = arw.static_error_sigma(1.0, t, LAT, model="schuler")
    ints = [quad(f, 0, t, limit=400)[0] for f in (lambda u: np.cos(w * u) ** 2,
                                                  lambda u: (g / w * np.sin(w * u)) ** 2,
                                                  lambda u: (R_N * (1 - np.cos(w * u))) ** 2)]
    assert s.tilt_north[0] ** 2 == pytest.approx(ints[0], rel=1e-8)
    assert s.velocity_east[0] ** 2 == pytest.approx(ints[1], rel=1e-8)
    assert s.position_east[0] ** 2 == pytest.approx(ints[2], rel=1e-8)
    assert s.heading[0] ** 2 == pytest.approx(t + np.tan(LAT) ** 2 * ints[2] / R_N**2, rel=1e-8)


def test_short_time_forms_are_the_limit_and_fail_later():
    """At t = 10 s all forms agree to 1e-4 (Taylor remainder ~ (w t)^2/10 ~ 1.5e-5); at one Schuler
    period the short position form is over 5x the exact one (measured 7.2x)."""
    short = arw.static_error_sigma(N01, [10.0, 5067.0], LAT, model="short")
    full = arw.static_error_sigma(N01, [10.0, 5067.0], LAT)
    for q in arw.QUANTITIES:
        assert short.quantity(q)[0] == pytest.approx(full.quantity(q)[0], rel=1e-4), q
    assert short.position[1] > 5 * full.position[1]


_SHORT_T = [1e-3, 1e-2, 0.05]
_AXES = ("tilt_east", "tilt_north", "heading", "velocity_east", "velocity_north", "position_east", "position_north")


@pytest.mark.parametrize("model", ["earth", "schuler"])
def test_short_times_follow_the_power_laws_without_cancellation(model):
    """At t = 1 ms, 10 ms and 50 ms every sigma equals its short-time power law to 1e-9 relative:
    tilt and heading N sqrt(t), velocity g N sqrt(t^3/3), position g N sqrt(t^5/20). The Taylor remainder
    is below (omega_s t)^2 / 6 = 6.4e-10 at 50 ms, so 1e-9 leaves room only for it and round-off. Before the
    series branch the modal form gave position sigma exactly 0 at 10 ms and 100 ms (t^5 lost against O(t)
    modal terms) and the Schuler form 270x the power law at 10 ms."""
    full = arw.static_error_sigma(N01, _SHORT_T, LAT, model=model)
    short = arw.static_error_sigma(N01, _SHORT_T, LAT, model="short")
    for name in _AXES:
        np.testing.assert_allclose(getattr(full, name), getattr(short, name), rtol=1e-9, atol=0.0, err_msg=name)
    g = float(earth.normal_gravity(LAT, 0.0))
    t = np.array(_SHORT_T)
    np.testing.assert_allclose(full.position_north, g * N01 * np.sqrt(t**5 / 20), rtol=1e-9, atol=0.0)
    np.testing.assert_allclose(full.velocity_east, g * N01 * np.sqrt(t**3 / 3), rtol=1e-9, atol=0.0)
    np.testing.assert_allclose(full.tilt_east, N01 * np.sqrt(t), rtol=1e-9, atol=0.0)


def test_series_and_modal_forms_agree_at_the_switch_and_are_continuous():
    """The default model switches from the Taylor series to the modal form at omega_s t = SERIES_PHASE: the two
    agree to 1e-12 there (measured 3e-14) and beyond (both exact), and 0.1 s / 1 s (where the old modal form had
    position sigma 0 and a 7e-4 error) now lie within their second-order Schuler correction of the power law:
    |sigma / sigma_short - 1| <= (omega t)^2 / 5 (tilt: 1/6, velocity: 1/10, position: 0.06, times omega^2 t^2)."""
    Fs, Gs, Hs, w = arw._scaled_system(LAT)
    t0 = arw.SERIES_PHASE / w
    for t in (0.5 * t0, t0, 2 * t0):
        a = arw._series_variances(LAT, np.array([t]))
        b = arw._modal_closed_form(Fs, Gs, Hs, np.array([t]))
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=0.0)
    s = arw.static_error_sigma(N01, [t0 * (1 - 1e-9), t0 * (1 + 1e-9)], LAT)
    for name in _AXES:
        v = getattr(s, name)
        assert v[1] / v[0] - 1 == pytest.approx(0.0, abs=1e-8), name
    t = np.array([0.1, 1.0])
    full = arw.static_error_sigma(N01, t, LAT)
    short = arw.static_error_sigma(N01, t, LAT, model="short")
    for name in _AXES:
        rel = getattr(full, name) / getattr(short, name) - 1
        assert np.all(np.abs(rel) <= (w * t) ** 2 / 5), name
        assert np.all(getattr(full, name) > 0), name


def test_heading_slope_and_unbounded_position():
    """Heading grows as N sqrt(t) (log-log slope 0.5 within 1 % over 1-60 s); horizontal position is
    not bounded by the Schuler loop: slope over 5-24 h is 0.5 within 10 % (random walk of position)."""
    t = np.array([1.0, 60.0, 5 * 3600.0, 24 * 3600.0])
    s = arw.static_error_sigma(N01, t, LAT)
    slope = lambda y, i, j: np.log(y[j] / y[i]) / np.log(t[j] / t[i])
    assert slope(s.heading, 0, 1) == pytest.approx(0.5, rel=0.01)
    assert slope(s.position, 2, 3) == pytest.approx(0.5, rel=0.1)


def test_errors_scale_linearly_with_arw_and_summary():
    a = arw.static_error_sigma(N01, [600.0, 3600.0], LAT)
    b = arw.static_error_sigma(3 * N01, [600.0, 3600.0], LAT)
    np.testing.assert_allclose(b.position, 3 * a.position, rtol=1e-12)
    assert "heading" in a.summary() and a.tilt.shape == (2,)


@pytest.mark.parametrize("quantity", arw.QUANTITIES)
@pytest.mark.parametrize("model", arw.MODELS)
def test_required_arw_inverts_static_error_sigma(quantity, model):
    """required_arw(sigma(N)) = N to 1e-9 (relative)."""
    t = 3600.0
    target = arw.static_error_sigma(N01, t, LAT, model=model).quantity(quantity)[0]
    assert arw.required_arw(target, t, LAT, quantity, model=model) == pytest.approx(N01, rel=1e-9)


@pytest.mark.parametrize("bad, match", [(0.0, "arw"), (-1e-6, "arw"), (np.nan, "arw")])
def test_static_error_bad_arw(bad, match):
    with pytest.raises(ValueError, match=match):
        arw.static_error_sigma(bad, 10.0, LAT)


def test_static_error_bad_times_and_latitudes():
    with pytest.raises(ValueError, match="t must be >= 0"):
        arw.static_error_sigma(N01, [-1.0, 2.0], LAT)
    with pytest.raises(ValueError, match="empty"):
        arw.static_error_sigma(N01, [], LAT)
    with pytest.raises(ValueError, match="degrees"):
        arw.static_error_sigma(N01, 10.0, 34.246)
    with pytest.raises(ValueError, match="latitude"):
        arw.static_error_sigma(N01, 10.0, -np.pi)
    with pytest.raises(ValueError, match="pole"):
        arw.static_error_sigma(N01, 10.0, np.pi / 2)
    with pytest.raises(ValueError, match="model"):
        arw.static_error_sigma(N01, 10.0, LAT, model="exact")
    with pytest.raises(ValueError, match="quantity"):
        arw.required_arw(1e-3, 3600.0, LAT, "attitude")
    with pytest.raises(ValueError, match="target"):
        arw.required_arw(-1.0, 3600.0, LAT)
    with pytest.raises(ValueError, match="bias"):
        arw.arw_bias_crossover(N01, 0.0)


# ----------------------------------------------------------------------------- line of sight
def test_los_jitter_h2_norm_matches_closed_form_and_ignores_rate_bandwidth():
    """python-control H2 norm (Lyapunov) vs N/sqrt(2 w_t): 1e-9; the rate-loop bandwidth drops out."""
    for rate_bw in (20.0, 200.0):
        j = arw.los_jitter(N01, 2.0, rate_bw)
        assert j.sigma == pytest.approx(j.sigma_closed_form, rel=1e-9)
    assert "urad" in j.summary()


def test_los_jitter_matches_time_domain_simulation():
    """Simulated LOS angle (ZOH discretisation at 500 Hz, 200 s, track 2 Hz, rate 50 Hz) has the
    steady-state sigma of the closed form within 6 %: the correlation time ~1/w_t = 0.08 s gives
    ~1.5 % standard error on sigma, plus a small O(w_r dt) discretisation bias (measured -0.5 .. -2.6 %
    over four seeds)."""
    t, th = arw.simulate_los(N01, 2.0, 50.0, 200.0, 500.0, rng=3)
    j = arw.los_jitter(N01, 2.0, 50.0)
    assert np.std(th[t > 5.0]) == pytest.approx(j.sigma, rel=0.06)


def test_los_bad_bandwidths():
    with pytest.raises(ValueError, match="rate_bandwidth_hz"):
        arw.los_jitter(N01, 10.0, 5.0)
    with pytest.raises(ValueError, match="track_bandwidth_hz"):
        arw.los_jitter(N01, 0.0, 5.0)


def test_simulate_los_matches_forced_response_and_seeds():
    """The time-domain LOS angle is python-control's forced response of the ZOH system (to round-off),
    and with seeds= row k is the run drawn from seeds[k]."""
    import control as ct

    t, th = arw.simulate_los(N01, 2.0, 50.0, 20.0, 500.0, rng=3)
    dsys = ct.sample_system(ct.tf([-2 * np.pi * 50.0], [1.0, 2 * np.pi * 50.0, (2 * np.pi) ** 2 * 100.0]), 1 / 500.0,
                            method="zoh")
    u = np.random.default_rng(3).standard_normal(t.size) * N01 * np.sqrt(500.0)
    ref = np.squeeze(ct.forced_response(dsys, t, u).outputs)
    assert np.max(np.abs(th - ref)) < 1e-8 * np.std(ref)
    _, many = arw.simulate_los(N01, 2.0, 50.0, 20.0, 500.0, seeds=[7, 3])
    assert many.shape == (2, t.size)
    np.testing.assert_array_equal(many[1], th)
