"""Tests of fogbook.attitude: coefficients, rate/increment algorithms, RK4, Bortz, coning drift.

Independent references: published coefficient and residual-drift values (Miller 1983,
Ignagni 1990/1996, Savage 1998), exact polynomial motions for which the polynomial
algorithms must be exact, brute-force sequential propagation against the exact coning
quaternion, scipy's Rotation and solve_ivp for the attitude updates.
"""
from fractions import Fraction as F

import numpy as np
import pytest

from fogbook import attitude as A
from fogbook import rotation as R
from fogbook.exact_motion import ConingMotion


# ----------------------------------------------------------------------------- coefficients
def test_optimal_coefficients_match_published_values():
    assert A.coning_coefficients(1) == []
    assert A.coning_coefficients(2) == [F(2, 3)]
    assert A.coning_coefficients(3) == [F(9, 20), F(27, 20)]
    # Ignagni / Savage 4-sample: 54/105, 92/105, 214/105
    assert A.coning_coefficients(4) == [F(54, 105), F(92, 105), F(214, 105)]
    assert all(isinstance(c, F) for c in A.coning_coefficients(4))
    # classic one-plus-previous algorithm: 1/12
    assert A.coning_coefficients(1, previous=True) == [F(1, 12)]


def test_three_sample_forms_taylor_is_miller_optimal_is_ignagni():
    # Form k_a dθ1×dθ3 + k_b dθ2×(dθ3 - dθ1): the polynomial fit gives 33/80, 57/80,
    # the coning-optimised system gives Ignagni's 9/20, 27/40.
    taylor = A.cross_coefficients(3, "taylor")
    assert taylor == {(1, 2): F(57, 80), (1, 3): F(33, 80), (2, 3): F(57, 80)}
    k13, k23 = A.coning_coefficients(3, "optimal")
    assert (k13, k23 / 2) == (F(9, 20), F(27, 40))
    # the Taylor coning-equivalent last-sample form sums the equal-separation pairs
    assert A.coning_coefficients(3, "taylor") == [F(33, 80), F(57, 40)]
    assert A.coning_coefficients(2, "taylor") == [F(2, 3)]


def test_four_sample_taylor_pairs_match_polynomial_algorithm_in_the_literature():
    # Qin Yongyuan, Inertial Navigation, p. 314, as coded in the PSINS toolbox (conepolyn):
    # 736/945 (dθ1×dθ2 + dθ3×dθ4) + 334/945 (dθ1×dθ3 + dθ2×dθ4) + 526/945 dθ1×dθ4 + 654/945 dθ2×dθ3
    assert A.cross_coefficients(4, "taylor") == {(1, 2): F(736, 945), (3, 4): F(736, 945), (1, 3): F(334, 945),
                                                 (2, 4): F(334, 945), (1, 4): F(526, 945), (2, 3): F(654, 945)}


def test_residual_drift_series_match_published():
    # leading residual drift α²Ω (Ωh)^p · c: 2-sample 1/960 (Ωh)^4, 3-sample 1/204120 (Ωh)^6,
    # 4-sample 1/82575360 (Ωh)^8, uncompensated 1/12 (Ωh)^2, one-plus-previous 1/60 (Ωh)^4
    expect = {"inc-1": (F(-1, 12), 2), "inc-2-opt": (F(-1, 960), 4), "inc-3-opt": (F(-1, 204120), 6),
              "inc-4-opt": (F(-1, 82575360), 8), "inc-1+prev": (F(-1, 60), 4)}
    for name, (c, p) in expect.items():
        s = A.residual_drift_series(name)
        assert (s.coefficient, s.power) == (c, p), name


def test_residual_series_against_high_precision_evaluation():
    # Independent of the library's exact-series code: evaluate the small-α coning residual of the
    # published last-sample coefficients (PSINS manual Tab. 10-1) with 60-digit decimals at
    # Ωh = 1e-4 and divide by (Ωh)^p; the next series term is relative (Ωh)^2 = 1e-8.
    from decimal import Decimal, getcontext

    getcontext().prec = 60

    def dsin(x):
        total, term, k = Decimal(0), x, 1
        while abs(term) > Decimal(10) ** -58:
            total += term
            term = -term * x * x / ((k + 1) * (k + 2))
            k += 2
        return total

    published = {2: [F(2, 3)], 3: [F(9, 20), F(27, 20)], 4: [F(54, 105), F(92, 105), F(214, 105)]}
    xh = Decimal("1e-4")
    for n, ks in published.items():
        x = xh / n  # Ω T
        supplied = sum(Decimal(k.numerator) / Decimal(k.denominator) * 4 * dsin(x / 2) ** 2 * dsin((n - i) * x)
                       for i, k in enumerate(ks, start=1))
        drift = (supplied - (n * x - dsin(n * x)) / 2) / (n * x)  # per α²Ω
        s = A.residual_drift_series(f"inc-{n}-opt")
        value = drift / xh ** s.power
        assert float(value) == pytest.approx(float(s.coefficient), rel=1e-6), n


def test_rate_input_two_sample_is_classic_formula():
    w, K = A.rate_coefficients(2)
    assert w == [F(1, 2), F(1, 2)] and K == {(0, 1): F(1, 12)}
    w3, K3 = A.rate_coefficients(3)
    assert w3 == [F(1, 6), F(2, 3), F(1, 6)]  # Simpson's rule
    # the textbook 3-sample rate form h/6 (ω1 + 4ω2 + ω3) + h²/15 (ω1×ω2 + ω2×ω3) + h²/60 ω1×ω3
    assert K3 == {(0, 1): F(1, 15), (1, 2): F(1, 15), (0, 2): F(1, 60)}


def test_small_angle_closed_form_starts_with_series():
    # pure arithmetic check of the two closed forms at Ωh = 0.02 (next term relative ~ (Ωh)^2)
    for name in ["inc-2-opt", "inc-3-opt", "inc-3-taylor", "rate-2", "rate-3", "rate-2+prev"]:
        spec = A.ALGORITHMS[name]
        T = 1e-3
        h = spec.span * T
        Om = 0.02 / h
        s = A.residual_drift_series(name)
        assert A.small_angle_drift(name, Om, T) == pytest.approx(s(1.0, Om, h), rel=2e-3), name


# ----------------------------------------------------------------------------- exactness on polynomial motion
def _poly_rate(coefs):
    """ω(t) = Σ c_k t^k with (K, 3) coefficients; returns ω(t) and θ(t0, t1) = ∫ ω."""
    def omega(t):
        t = np.asarray(t, float)[..., None]
        return sum(c * t**k for k, c in enumerate(coefs))

    def theta(t0, t1):
        t0 = np.asarray(t0, float)[..., None]
        t1 = np.asarray(t1, float)[..., None]
        return sum(c * (t1 ** (k + 1) - t0 ** (k + 1)) / (k + 1) for k, c in enumerate(coefs))
    return omega, theta


def _truncated_bortz(omega, h, steps=4000):
    """Δθ + 1/2 ∫ θ × ω by a fine trapezoid rule (the target of the polynomial algorithms)."""
    t = np.linspace(0.0, h, steps + 1)
    w = omega(t)
    th = np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t)[:, None], axis=0)])
    integrand = np.cross(th, w)
    return th[-1] + 0.5 * np.trapezoid(integrand, t, axis=0)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_taylor_increment_algorithm_exact_for_polynomial_rate(n):
    rng = np.random.default_rng(n)
    coefs = rng.normal(size=(n, 3)) * 0.5  # degree n-1 rate
    omega, theta = _poly_rate(coefs)
    h = 0.1
    k = np.arange(n)
    inc = theta(k * h / n, (k + 1) * h / n)
    phi = A.rotvec_from_increments(inc, n, "taylor")[0]
    # fine trapezoid reference: error ~ h^2/steps^2 ~ 1e-9 relative
    np.testing.assert_allclose(phi, _truncated_bortz(omega, h), rtol=1e-7, atol=1e-10)


@pytest.mark.parametrize("n", [2, 3])
def test_rate_and_increment_inputs_are_equivalent(n):
    # Book §4.5: when the rate is the polynomial both fit, rate input and increment input
    # give the same rotation vector (to rounding).
    rng = np.random.default_rng(10 + n)
    omega, theta = _poly_rate(rng.normal(size=(n, 3)))
    h = 0.05
    rates = omega(np.arange(n) * h / (n - 1))
    k = np.arange(n)
    inc = theta(k * h / n, (k + 1) * h / n)
    phi_rate = A.rotvec_from_rates(rates, h / (n - 1), n)[0]
    phi_inc = A.rotvec_from_increments(inc, n, "taylor")[0]
    np.testing.assert_allclose(phi_rate, phi_inc, rtol=1e-12, atol=1e-16)
    if n == 2:  # and for 2 samples the optimal algorithm is the same one
        np.testing.assert_allclose(A.rotvec_from_increments(inc, 2, "optimal")[0], phi_rate, rtol=1e-12)


def test_improved_rate_algorithms_exact_for_higher_degree_polynomials():
    # previous-cycle samples raise the fitted degree: 2-sample improved is exact for quadratic rates
    rng = np.random.default_rng(3)
    for n, deg in [(2, 3), (3, 5)]:
        omega, _ = _poly_rate(rng.normal(size=(deg, 3)))
        T = 0.02
        span = n - 1
        t = np.arange(2 * span + 1) * T - span * T  # previous interval then current
        phi = A.rotvec_from_rates(omega(t), T, n, previous=True)
        t0 = 0.0
        ref = _truncated_bortz(lambda s: omega(s + t0), span * T)
        np.testing.assert_allclose(phi[1], ref, rtol=1e-7, atol=1e-11)


def test_one_plus_previous_formula():
    rng = np.random.default_rng(4)
    inc = rng.normal(size=(5, 3)) * 1e-2
    phi = A.rotvec_from_increments(inc, 1, previous=True)
    np.testing.assert_allclose(phi[0], inc[0])
    np.testing.assert_allclose(phi[1:], inc[1:] + np.cross(inc[:-1], inc[1:]) / 12.0, rtol=1e-14)


def test_increment_algorithms_carry_leading_axes():
    rng = np.random.default_rng(7)
    runs = rng.normal(size=(2, 3, 12, 3)) * 1e-3
    out = A.rotvec_from_increments(runs, 2, "optimal", previous=True)
    assert out.shape == (2, 3, 6, 3)
    np.testing.assert_allclose(out[1, 2], A.rotvec_from_increments(runs[1, 2], 2, "optimal", previous=True), rtol=1e-15)


def test_increment_algorithms_output_shapes():
    inc = np.zeros((12, 3))
    assert A.rotvec_from_increments(inc, 3).shape == (4, 3)
    assert A.rotvec_from_increments(inc, 4, "taylor", previous=True).shape == (3, 3)
    assert A.rotvec_from_rates(np.zeros((9, 3)), 0.01, 3).shape == (4, 3)


# ----------------------------------------------------------------------------- RK4, updates, Bortz
def test_rk4_constant_rate_matches_exact_rotation():
    Rotation = pytest.importorskip("scipy.spatial.transform").Rotation
    w = np.array([0.3, -0.2, 0.5])
    dt = 0.01
    q = A.quat_rk4([1, 0, 0, 0], np.tile(w, (201, 1)), dt)
    ref = Rotation.from_rotvec(w * 2.0).as_quat()[[3, 0, 1, 2]]
    # RK4 local error ~ (|w| h)^5/5! per step -> ~1e-12 over 100 steps
    np.testing.assert_allclose(q[-1], ref, atol=1e-10)


def test_rk4_against_solve_ivp_on_coning():
    ivp = pytest.importorskip("scipy.integrate").solve_ivp
    m = ConingMotion(np.deg2rad(5.0), 2 * np.pi * 2.0)
    dt = 1e-3
    q = A.quat_rk4(m.q_ib(0.0), m.rates(dt, 401), dt, normalize=False)

    def f(t, y):
        return 0.5 * R.quat_multiply(y, np.concatenate([[0.0], m.omega_b(t)]))
    sol = ivp(f, (0.0, 0.4), m.q_ib(0.0), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(q[-1], sol.y[:, -1], atol=1e-9)
    np.testing.assert_allclose(q[-1], m.q_ib(0.4), atol=1e-9)


@pytest.mark.parametrize("m", [1, 37, 1000])  # direct path and blocked path
def test_quat_cumprod_equals_loop(m):
    rng = np.random.default_rng(5)
    dq = R.quat_from_rotvec(rng.normal(size=(m, 3)) * 0.1)
    q0 = R.quat_from_rotvec([0.1, 0.2, 0.3])
    out = A.quat_cumprod(dq, q0)
    q = q0
    for k in range(m):
        q = R.quat_multiply(q, dq[k])
        # a different association order: rounding grows ~ sqrt(k) eps
        np.testing.assert_allclose(out[k + 1], q, atol=1e-13)


def test_dcm_and_quaternion_updates_agree():
    rng = np.random.default_rng(6)
    q = R.quat_from_rotvec(rng.normal(size=3))
    phi = rng.normal(size=3) * 0.2
    np.testing.assert_allclose(A.dcm_update(R.dcm_from_quat(q), phi), R.dcm_from_quat(A.quat_update(q, phi)),
                               atol=1e-14)


def test_euler_rates_reproduce_dcm_kinematics():
    # dC_bn/dt = C_bn [ω×]: finite difference of C_bn(euler + rates dt) against the kinematics
    e = np.array([0.2, -0.4, 1.1])
    w = np.array([0.05, -0.02, 0.03])
    rates = A.euler_rates(e, w)
    h = 1e-6
    dC = (R.dcm_from_euler(e + h * rates) - R.dcm_from_euler(e - h * rates)) / (2 * h)
    np.testing.assert_allclose(dC, R.dcm_from_euler(e) @ R.skew(w), atol=1e-9)


def test_integrate_euler_tracks_quaternion_truth():
    m = ConingMotion(np.deg2rad(10.0), 2 * np.pi * 0.5)
    dt = 1e-3
    e = A.integrate_euler(R.euler_from_quat(m.q_ib(0.0)), m.rates(dt, 1001), dt, mid="linear")
    q = R.quat_from_euler(e[-1])
    err = R.rotvec_from_quat(R.quat_multiply(R.quat_conjugate(m.q_ib(1.0)), q))
    # the linearly interpolated mid-step rate is off by h^2/8 |d2w/dt2| ~ 7e-7 rad/s, i.e. a local
    # error ~ h^3 |d2w/dt2|/8 ~ 7e-10 rad per step -> ~7e-7 rad bound over 1000 steps
    assert np.linalg.norm(err) < 1e-6
    # with true mid-step samples (steps of 2 dt) Euler-angle RK4 matches quaternion RK4 closely
    e2 = A.integrate_euler(R.euler_from_quat(m.q_ib(0.0)), m.rates(dt, 1001), dt, mid="sample")
    q_rk4 = A.quat_rk4(m.q_ib(0.0), m.rates(dt, 1001), dt)
    err2 = R.rotvec_from_quat(R.quat_multiply(R.quat_conjugate(q_rk4[-1]), R.quat_from_euler(e2[-1])))
    assert e2.shape == (501, 3) and np.linalg.norm(err2) < 1e-9


# tolerances: "full" is limited by the RK4 steps (~1e-14); "third" neglects (|phi|^2/720) phi×(phi×ω)
# with |phi| <= 0.22 rad over the 0.1 s interval (measured 3e-8); "second" neglects the whole
# 1/12 phi×(phi×ω) term (measured 6e-5). Upper bounds are ~3x the measured errors.
@pytest.mark.parametrize("order,tol", [("full", 1e-12), ("third", 1e-7), ("second", 2e-4)])
def test_bortz_truncations_against_exact_rotation_vector(order, tol):
    m = ConingMotion(np.deg2rad(20.0), 2 * np.pi * 1.0)
    phi = A.integrate_bortz(m.omega_b, 0.0, 0.1, steps=200, order=order)
    ref = m.rotvec_over(0.0, 0.1)
    err = np.linalg.norm(phi - ref)
    assert err < tol
    if order != "full":  # the truncation really costs something
        assert err > 1e-3 * tol


def test_bortz_first_order_gives_plain_increment():
    m = ConingMotion(np.deg2rad(20.0), 2 * np.pi * 1.0)
    np.testing.assert_allclose(A.integrate_bortz(m.omega_b, 0.0, 0.1, 50, "first"), m.dtheta(0.0, 0.1), atol=1e-12)


# ----------------------------------------------------------------------------- coning drift
def _simulated_drift(name, motion, T, n_updates):
    """Brute force: propagate, compare with exact attitude, slope of inertial-z error."""
    spec = A.ALGORITHMS[name]
    q = A.run_algorithm(name, motion, T, n_updates)
    t = np.arange(n_updates + 1) * spec.span * T
    err = R.rotvec_from_quat(R.quat_multiply(q, R.quat_conjugate(motion.q_ib(t))))
    # regress the inertial-z error on [1, t] plus the bounded periodic parts at Ω and 2Ω;
    # skip t = 0: "+prev" algorithms start with one basic update, a one-off error step
    t, err = t[1:], err[1:]
    wt = motion.cone_rate * t
    X = np.column_stack([np.ones_like(t), t, np.cos(wt), np.sin(wt), np.cos(2 * wt), np.sin(2 * wt)])
    return np.linalg.lstsq(X, err[:, 2], rcond=None)[0][1]


@pytest.mark.parametrize("name", sorted(A.ALGORITHMS))
def test_fast_attitude_drift_equals_brute_force_simulation(name):
    a, Om, T = np.deg2rad(1.0), 2 * np.pi * 10.0, 0.005
    spec = A.ALGORITHMS[name]
    n = int(round(100 / 10.0 / (spec.span * T)))  # 100 coning cycles
    sim = _simulated_drift(name, ConingMotion(a, Om), T, n)
    fast = A.coning_drift(name, a, Om, T, "attitude")
    # the regression removes the bounded periodic error; 0.5 % covers rounding and leakage
    assert fast == pytest.approx(sim, rel=5e-3)


@pytest.mark.parametrize("name,alpha_deg,x", [("inc-2-opt", 0.5, 0.3), ("inc-3-opt", 0.1, 0.6),
                                             ("inc-4-opt", 0.02, 1.6), ("inc-3-taylor", 0.5, 0.4),
                                             ("inc-1+prev", 0.5, 0.3)])
def test_closed_form_residual_matches_simulation(name, alpha_deg, x):
    # x = Ω h. Small α keeps the α^4 terms (neglected Bortz third term) below 0.2 %;
    # the exact-in-x small-angle closed form must match the brute-force simulation within 0.5 %,
    # and its leading power term within a few % (next term is relative O((Ωh)^2)).
    spec = A.ALGORITHMS[name]
    a, T = np.deg2rad(alpha_deg), 1e-3
    h = spec.span * T
    Om = x / h
    n = int(round(40 * 2 * np.pi / x))  # 40 coning cycles
    sim = _simulated_drift(name, ConingMotion(a, Om), T, n)
    closed = a**2 * A.small_angle_drift(name, Om, T)
    # measured: closed/sim within 0.17 %, leading-term/sim within 1.1 % (4.3 % for 4 samples at Ωh = 1.6)
    assert closed == pytest.approx(sim, rel=5e-3)
    assert A.residual_drift_series(name)(a, Om, h) == pytest.approx(sim, rel=2e-2 if spec.n_samples < 4 else 6e-2)


@pytest.mark.parametrize("name,H", [("rate-2", 1), ("rate-3", 2)])
@pytest.mark.parametrize("ratio", [8.0, 20.0, 100.0])
def test_attitude_metric_small_angle_closed_form_for_rate_inputs(name, H, ratio):
    # Independent small-α derivation of the total-attitude drift (not used by the library):
    # the rotation angle of q(φ)⊗r grows by δφ_z + cot(x/2)/4 · δ|φ_xy|² per update (x = Ωh),
    # so a first-order angle whose x–y part is too short by δ|φ_xy| adds to the coning error.
    # Trapezoid (rate-2): |φ_xy| = sin α · x cos(x/2); Simpson (rate-3): sin α · x (2 + cos(x/2))/3;
    # exact: 2 sin α sin(x/2). Neglected terms are O(α²) relative (~3e-6 at α = 0.1°);
    # measured agreement <= 4e-6, tolerance 2e-5.
    a, T = np.deg2rad(0.1), 1e-3
    Om = 2 * np.pi / (ratio * T)
    h = H * T
    x = Om * h
    first = x * np.cos(x / 2) if name == "rate-2" else x * (2 + np.cos(x / 2)) / 3
    d_mag2 = np.sin(a) ** 2 * (first**2 - (2 * np.sin(x / 2)) ** 2)
    closed = a**2 * A.small_angle_drift(name, Om, T) + d_mag2 / np.tan(x / 2) / (4 * h)
    att = A.coning_drift(name, a, Om, T, "attitude")
    assert att == pytest.approx(closed, rel=2e-5)
    # leading terms: rate-2 drifts like no compensation at all, -α²Ω(ΩT)²/12 (the trapezoid's
    # shortening cancels the cross product's gain); rate-3's Simpson error +(Ωh)^4/2880 turns its
    # coning residual -(Ωh)^4/720 into -(Ωh)^4/960, the 2-sample increment value
    if ratio == 100.0:
        lead = -a**2 * Om * x**2 / 12 if name == "rate-2" else -a**2 * Om * x**4 / 960
        assert att == pytest.approx(lead, rel=1e-3)
        assert att == pytest.approx(A.coning_drift("inc-1" if name == "rate-2" else "inc-2-opt", a, Om,
                                                   T if name == "rate-2" else h / 2, "attitude"), rel=1e-3)


def test_coning_metric_equals_closed_form_for_increment_algorithms():
    # α small enough that the α^4 terms of the exact coning term stay below 1 % of the residual
    a, T = np.deg2rad(0.05), 2e-3
    Om = 2 * np.pi * np.array([10.0, 20.0, 50.0])
    for name in ["inc-1", "inc-2-opt", "inc-3-taylor", "rate-2", "rate-3+prev"]:
        np.testing.assert_allclose(A.coning_drift(name, a, Om, T, "coning"), a**2 * A.small_angle_drift(name, Om, T),
                                   rtol=2e-2)


def test_uncompensated_drift_is_classic_coning_rate():
    m = ConingMotion(np.deg2rad(1.0), 2 * np.pi * 10)
    assert A.coning_drift("inc-1", m.half_angle, m.cone_rate, 0.004, "coning") == pytest.approx(
        -m.mean_coning_rate(0.004), rel=1e-12)


def test_coning_drift_vectorised_shapes():
    out = A.coning_drift(["rate-2", "rk4"], 0.01, 2 * np.pi * np.array([1.0, 2.0, 3.0]), np.array([[1e-3], [5e-3]]))
    assert out.shape == (2, 2, 3)
    single = A.coning_drift("rk4", 0.01, 2 * np.pi * 2.0, 5e-3)
    assert single == pytest.approx(out[1, 1, 1], rel=1e-12)


def test_compensation_limit_is_two_for_strict_criterion():
    # at f/Ψ = 2 every cross product's cone-axis component vanishes (sin(mπ) = 0): compensation
    # stops helping exactly there for every cross-product algorithm
    for name in ["inc-2-opt", "rate-2", "rate-3+prev"]:
        assert A.compensation_limit(name, "coning") == pytest.approx(2.0, rel=1e-6)
    # a stricter criterion (remove half of the drift) gives a higher limit
    assert A.compensation_limit("rate-2", "coning", threshold=0.5) > 2.5


def test_rate_algorithms_fed_mean_rates_as_a_fog_gives_them():
    """samples="mean" feeds dtheta_k/dt (what a FOG's accumulated-angle output gives, notebook 01).
    References: (1) for a constant rate about a fixed axis the mean rate equals the instantaneous
    rate, so both runs give the same attitude (1e-13: rounding of 200 updates); (2) under coning the
    mean-rate samples are the instantaneous ones shortened by sinc(Omega dt / 2) and delayed dt/2 --
    checked on the first sample against the closed form of the exact increment over [-dt, 0]."""
    from fogbook.exact_motion import ConingMotion

    class Spin:
        w = np.array([0.1, -0.2, 0.3])

        def q_ib(self, t):
            return A.propagate_attitude(np.array([1.0, 0, 0, 0]), (np.atleast_1d(t)[:, None] * self.w))[-1]

        def rates(self, dt, n, t0=0.0):
            return np.tile(self.w, (n, 1))

        def increments(self, dt, n, t0=0.0):
            return np.tile(self.w * dt, (n, 1))

    for name in ("rate-2", "rate-3+prev", "rk4"):
        qi = A.run_algorithm(name, Spin(), 0.01, 200)
        qm = A.run_algorithm(name, Spin(), 0.01, 200, samples="mean")
        np.testing.assert_allclose(qm, qi, atol=1e-13)
    m = ConingMotion(np.deg2rad(1.0), 2 * np.pi * 10.0)
    dt = 0.005
    mean0 = m.increments(dt, 1, t0=-dt)[0] / dt
    assert np.linalg.norm(mean0[:2]) == pytest.approx(
        np.linalg.norm(m.rates(dt, 1)[0][:2]) * np.sinc(m.cone_rate * dt / 2 / np.pi), rel=1e-9)
    with pytest.raises(ValueError, match="samples"):
        A.run_algorithm("rate-2", m, dt, 10, samples="averaged")


def test_simulated_drift_agrees_with_the_one_update_closed_form():
    """Brute force (60 coning cycles, secular slope + 2 harmonics) against coning_drift's exact
    one-update closed form, attitude metric: 0.5 % (the fit's leakage from the finite record)."""
    m = ConingMotion(np.deg2rad(1.0), 2 * np.pi * 10.0)
    T = 0.005
    for name in ("inc-1", "inc-2-opt", "rate-2", "rate-3+prev", "rk4"):
        n = int(round(6.0 / (A.ALGORITHMS[name].span * T)))
        assert A.simulated_drift(name, m, T, n) == pytest.approx(
            A.coning_drift(name, m.half_angle, m.cone_rate, T, "attitude"), rel=5e-3)
    # mean-rate samples change nothing for an increment algorithm
    assert A.simulated_drift("inc-2-opt", m, T, 600, samples="mean") == A.simulated_drift("inc-2-opt", m, T, 600)


def test_coning_drifts_equal_coning_drift_per_metric():
    """The all-metrics form shares each algorithm's update between the metrics: every value is bit for
    bit the single-metric one, with and without compensation, for one name or many."""
    Om = 2 * np.pi * np.geomspace(0.1, 200.0, 17)
    for names in (list(A.ALGORITHMS), "rk4"):
        for compensate in (True, False):
            both = A.coning_drifts(names, 0.02, Om, 5e-3, compensate=compensate)
            assert set(both) == set(A.DRIFT_METRICS)
            for m in A.DRIFT_METRICS:
                np.testing.assert_array_equal(both[m], A.coning_drift(names, 0.02, Om, 5e-3, m, compensate))
    assert set(A.coning_drifts("inc-1", 0.02, Om, 5e-3, ("coning",))) == {"coning"}
    with pytest.raises(ValueError, match="metric"):
        A.coning_drifts("inc-1", 0.02, Om, 5e-3, ("coning", "speed"))
    with pytest.raises(ValueError, match="metrics"):
        A.coning_drifts("inc-1", 0.02, Om, 5e-3, ())
