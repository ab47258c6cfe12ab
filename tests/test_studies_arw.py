"""fogbook.studies.arw: Monte Carlo of the nonlinear strapdown with ARW-only gyros, angle walks and
the FOG-design chain (Book §2.3-§2.5).

Statistical tolerances come from the chi-square distribution of the sample variance: with
n zero-mean runs, n sigma_hat^2/sigma^2 ~ chi2(n); a bound at two-sided probability 1e-4 per
check keeps the family of checks below ~1e-2 false alarms (the seeds are fixed anyway).
"""
import numpy as np
import pytest
from scipy.stats import chi2

from fogbook import arw, units
from fogbook.sim import FogDesign
from fogbook.studies import arw as study

LAT = units.to_si(34.246, "deg")
N_RUNS = 120          # runs of the nonlinear strapdown (all in one batch call)
DURATION = 5400.0     # 1.5 h: through one Schuler period (84.4 min)


def _bounds(dof: int, p: float = 1e-4) -> tuple[float, float]:
    lo, hi = chi2.ppf([p / 2, 1 - p / 2], dof)
    return float(np.sqrt(lo / dof)), float(np.sqrt(hi / dof))


@pytest.fixture(scope="module")
def monte_carlo():
    return study.monte_carlo_static(0.05, DURATION, LAT, N_RUNS, rng=1, fs=1.0, n_samples=1)


def test_monte_carlo_matches_closed_form(monte_carlo):
    """120 runs of fogbook.strapdown.navigate on fogbook.sim.Imu data (N = 0.05 deg/sqrt(h) on every
    gyro, perfect accelerometers, vertical held) against the Earth-rate closed form at 10 min,
    45 min, one Schuler period and 1.5 h: each axis within the chi2(120) bound [0.74, 1.31] of the
    sample sigma ratio, each horizontal sum (east + north pooled, 240 dof) within [0.80, 1.22]."""
    mc = monte_carlo
    cf = arw.static_error_sigma(mc.arw, mc.t, LAT)
    idx = [int(np.searchsorted(mc.t, x)) for x in (600.0, 2700.0, 5067.0, DURATION)]
    lo1, hi1 = _bounds(N_RUNS)
    lo2, hi2 = _bounds(2 * N_RUNS)
    for name in ("tilt_east", "tilt_north", "heading", "velocity_east", "velocity_north",
                 "position_east", "position_north"):
        ratio = getattr(mc.errors, name)[idx] / getattr(cf, name)[idx]
        assert np.all((lo1 < ratio) & (ratio < hi1)), (name, ratio)
    for q in ("tilt", "velocity", "position"):
        ratio = mc.errors.quantity(q)[idx] / cf.quantity(q)[idx]
        assert np.all((lo2 < ratio) & (ratio < hi2)), (q, ratio)
    assert mc.n_runs == N_RUNS and "runs" in mc.summary()


def test_angle_walks_spread_is_n_sqrt_t():
    """400 walks of 10 min at 10 Hz: sample sigma of the end angle / (N sqrt(T)) within chi2(400) bounds."""
    t, walks = study.angle_walks(0.02, 600.0, 10.0, 400, rng=2)
    assert walks.shape == (400, t.size) and np.all(walks[:, 0] == 0)
    sigma = np.sqrt(np.mean(walks[:, -1] ** 2))
    lo, hi = _bounds(400)
    assert lo < sigma / (units.to_si(0.02, "deg/sqrt(h)") * np.sqrt(600.0)) < hi


# ----------------------------------------------------------------------------- FOG design chain
def test_doubling_fiber_length_halves_arw_without_attenuation():
    """K_s = 2 pi L D/(lambda c) doubles, currents unchanged: the shot, RIN and detector terms halve
    (1e-12). The total also holds the design's up-converted 1/f excess, which scales as 1/sqrt(L)
    (it goes with sqrt(corner / modulation frequency) and f_mod = 1/(2 tau) ~ 1/L), so the total
    ratio lies between 1/2 and 1/sqrt(2)."""
    d = FogDesign()
    d2 = study.with_fiber_length(d, 2 * d.fiber_length_m)
    for name in ("arw_shot", "arw_rin", "arw_detector"):
        assert getattr(d2, name) == pytest.approx(getattr(d, name) / 2, rel=1e-12), name
    assert 0.5 - 1e-12 <= d2.arw / d.arw <= 2**-0.5 + 1e-12


def test_fiber_attenuation_changes_shot_noise_as_physics_says():
    """With alpha dB/km the detector power falls by 10^(-alpha dL/10): N_shot ~ 1/(L sqrt(P_d)) gives
    ratio 0.5 * 10^(alpha dL/20); the RIN term (I/G independent of P_d) still halves; the detector
    term ~ 1/(L P_d) gives 0.5 * 10^(alpha dL/10). Exact to 1e-12."""
    d = FogDesign(fiber_length_m=1000.0)
    alpha, dl_km = 1.0, 1.0
    d2 = study.with_fiber_length(d, 2000.0, attenuation_db_per_km=alpha)
    assert d2.loss_db == pytest.approx(d.loss_db + alpha * dl_km, rel=1e-12)
    assert d2.arw_shot / d.arw_shot == pytest.approx(0.5 * 10 ** (alpha * dl_km / 20), rel=1e-12)
    assert d2.arw_rin / d.arw_rin == pytest.approx(0.5, rel=1e-12)
    assert d2.arw_detector / d.arw_detector == pytest.approx(0.5 * 10 ** (alpha * dl_km / 10), rel=1e-12)


def test_chain_from_coil_to_navigation_error():
    """fog_to_navigation = static_error_sigma at the design's total ARW (1e-12)."""
    d = FogDesign()
    c = study.fog_to_navigation(d, LAT, 3600.0)
    s = arw.static_error_sigma(d.arw, 3600.0, LAT)
    assert c.heading == pytest.approx(s.heading[0], rel=1e-12)
    assert c.position == pytest.approx(s.position[0], rel=1e-12)
    assert "N =" in c.summary()


@pytest.mark.parametrize("alpha", [0.0, 0.5])
@pytest.mark.parametrize("quantity", ["heading", "position"])
def test_design_for_target_inverts_the_chain(quantity, alpha):
    """The coil length found for a target error gives back that error (1e-9), with and without attenuation."""
    d = FogDesign()
    target = 0.5 * getattr(study.fog_to_navigation(d, LAT), quantity)
    req = study.design_for_target(target, quantity, LAT, d, attenuation_db_per_km=alpha)
    assert getattr(study.fog_to_navigation(req.design, LAT), quantity) == pytest.approx(target, rel=1e-9)
    assert req.fiber_length_m > d.fiber_length_m
    assert "needs N" in req.summary()


def test_unreachable_target_is_named():
    """With 3 dB/km attenuation no length beats ~3 km of fibre: a 100x smaller error is unreachable."""
    d = FogDesign()
    target = 0.01 * study.fog_to_navigation(d, LAT).heading
    with pytest.raises(ValueError, match="target"):
        study.design_for_target(target, "heading", LAT, d, attenuation_db_per_km=3.0)


def test_study_bad_inputs():
    with pytest.raises(ValueError, match="arw_deg_sqrt_h"):
        study.monte_carlo_static(0.0, 100.0, LAT, 4)
    with pytest.raises(ValueError, match="n_runs"):
        study.monte_carlo_static(0.01, 100.0, LAT, 1)
    with pytest.raises(ValueError, match="fiber_length_m"):
        study.with_fiber_length(FogDesign(), -5.0)
    with pytest.raises(TypeError, match="design"):
        study.fog_to_navigation("fog", LAT)
    with pytest.raises(ValueError, match="quantity"):
        study.design_for_target(1e-3, "yaw", LAT, FogDesign())


def test_monte_carlo_static_seeds_give_each_run_its_own_noise():
    """With seeds=, a run's errors depend on its own seed only, and the normalised squared errors
    average (sigma_MC / sigma)^2 per quantity."""
    a = study.monte_carlo_static(0.05, 600.0, LAT, seeds=[11, 12, 13], fs=1.0, n_samples=1)
    b = study.monte_carlo_static(0.05, 600.0, LAT, seeds=[13, 99], fs=1.0, n_samples=1)
    assert a.n_runs == 3 and a.seeds == (11, 12, 13) and a.runs.att.shape[0] == 3
    # the same draws; only the batch navigation's round-off differs with the batch size
    np.testing.assert_allclose(a.runs.att[2], b.runs.att[0], rtol=0, atol=1e-6 * np.max(np.abs(a.runs.att[2])))
    cf = arw.static_error_sigma(a.arw, a.t, LAT)
    for q in arw.QUANTITIES:
        v = a.normalised_squared_errors(cf, q)
        assert v.shape == (3, a.t.size) and np.all(np.isnan(v[:, 0]))
    # the per-run ratios pool to the returned sample sigma
    sq = a.normalised_squared_errors(cf, "heading")[:, -1]
    assert np.sqrt(sq.mean()) == pytest.approx(a.errors.heading[-1] / cf.heading[-1], rel=1e-12)
    with pytest.raises(ValueError, match="one seed per run"):
        study.monte_carlo_static(0.05, 100.0, LAT, 4, seeds=[1, 2, 3])
    with pytest.raises(ValueError, match="distinct"):
        study.monte_carlo_static(0.05, 100.0, LAT, seeds=[1, 1])
    with pytest.raises(ValueError, match="n_runs or seeds"):
        study.monte_carlo_static(0.05, 100.0, LAT)
