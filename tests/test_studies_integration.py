"""Tests of fogbook.studies.integration: random-constant against first-order-Markov gyro model in loosely
coupled INS/GNSS navigation (Book §3.4).

References: the Markov filter model is the first-order Gauss-Markov process whose driving density is
sqrt(2 sigma^2 / tau) (stationary variance sigma^2); consistency is judged against what an honest Gaussian
filter gives — NEES about 1, >= 95 % of the epochs inside +-3 sigma — and the tolerances come from seeds 0-2
(measured in notebook 07 §3.4: matched Markov model NEES 0.7-1.4, position inside 3 sigma 0.97-1.0;
constant model on the Markov gyro NEES 8-26, inside 3 sigma 0.71-0.86).
"""
import numpy as np
import pytest

from fogbook.sim import AccelSpec, FogSpec
from fogbook.studies import integration as si
from fogbook.units import to_si


def test_configs_are_the_two_gyro_models():
    gyro = FogSpec(markov_sigma_deg_h=2.0, markov_tc_s=100.0, arw_deg_sqrt_h=0.02)
    sigma = to_si(2.0, "deg/h")
    cfg = si._configs(gyro, AccelSpec(vrw_ug_sqrt_hz=20.0), sigma, measure="posvel")
    m, c = cfg["markov"], cfg["constant"]
    assert m.sensors.gyro == "markov" and m.sensors.gyro_tc == 100.0
    assert m.gyro_drive == pytest.approx(np.sqrt(2 * sigma**2 / 100.0), rel=1e-12)
    assert m.gyro_sigma == pytest.approx(sigma, rel=1e-12)
    assert c.sensors.gyro == "constant" and c.gyro_drive == 0.0 and c.gyro_sigma == sigma
    assert c.arw == m.arw == pytest.approx(to_si(0.02, "deg/sqrt(h)"), rel=1e-12)
    assert c.measure == m.measure == "posvel"


@pytest.fixture(scope="module")
def nav_study():
    return si.gyro_model_navigation_study(n_runs=1, sigma_deg_h=2.0, tc_s=100.0, outage=(400.0, 520.0), fs=10.0,
                                          rng=0)


def test_markov_gyro_constant_model_is_overconfident(nav_study):
    s = nav_study
    mm, mc = ("markov", "markov"), ("markov", "constant")
    assert 0.5 <= s.mean_nees(mm) <= 2.0
    assert s.mean_nees(mc) >= 3.0
    assert s.inside_3sigma(mm)["position"] >= 0.95
    assert s.inside_3sigma(mc)["position"] < 0.95
    # the constant truth: both models honest, the constant model navigates the outage better
    cc, cm = ("constant", "constant"), ("constant", "markov")
    assert 0.5 <= s.mean_nees(cc) <= 2.0 and 0.5 <= s.mean_nees(cm) <= 2.0
    assert s.outage_drift(cc) <= s.outage_drift(cm)
    # the outage: no fix used inside it, and the horizontal sigma grows there
    during = (s.t >= 400.0) & (s.t < 520.0)
    assert not np.any(s.valid[during]) and np.all(s.valid[~during & (s.t > 1.0)])
    ps = np.hypot(*s.pos_sigma[mm][0].T)
    assert ps[during].max() > 10 * ps[s.t < 400.0][-1]
    assert len(s.table().splitlines()) == 5 and "outage" in s.summary()


def test_study_bad_inputs():
    with pytest.raises(ValueError, match="n_runs"):
        si.gyro_model_navigation_study(n_runs=0)
    with pytest.raises(ValueError, match="sigma_deg_h"):
        si.gyro_model_navigation_study(sigma_deg_h=0.0)
    with pytest.raises(ValueError, match="tc_s"):
        si.gyro_model_navigation_study(tc_s=-1.0)


def test_seeded_runs_equal_the_one_run_study(nav_study):
    """seeds=: run k is the one-run study with rng=seeds[k] (all runs through the batched filter); the per-run
    statistics pool to the study's own. The batched filter discretises with its own small-matrix exponential
    (a different summation order from scipy's expm), so the runs agree to round-off amplified by the
    covariance inverse in NEES — measured 1.3e-9 relative — not bit for bit: 1e-6 bounds that and still
    fails on any modelling difference (a different seed or noise draw moves NEES by tens of percent)."""
    s = si.gyro_model_navigation_study(sigma_deg_h=2.0, tc_s=100.0, outage=(400.0, 520.0), fs=10.0, seeds=(0, 1))
    assert s.seeds == (0, 1)
    for k in nav_study.nav_nees:
        assert s.run_nees(k)[0] == pytest.approx(nav_study.mean_nees(k), rel=1e-6, abs=0)
        assert s.run_outage_drift(k)[0] == pytest.approx(nav_study.outage_drift(k), rel=1e-6, abs=0)
        assert s.run_inside_3sigma(k)["position"][0] == nav_study.inside_3sigma(k)["position"]
        assert s.mean_nees(k) == pytest.approx(np.mean(s.run_nees(k)), rel=1e-12)
    with pytest.raises(ValueError, match="seeds"):
        si.gyro_model_navigation_study(seeds=(3, 3))
