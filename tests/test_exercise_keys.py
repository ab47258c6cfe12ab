"""The answer keys of the exercises (fogbook.book.exercises), each against a value worked out here by
hand, independently of the library function that computes the key (test_exercises.py covers the
closed forms of Sagnac, N/sqrt(tau), 0.664 B, the AR(1) std, 2/3, eps/(W cos L), nabla/g, W cos L and
the uncompensated coning drift; this file the others, among them the chapter 5 and 6 derivation items),
and the rule that chapters 0-7 each have at least two derivation items worked independently here.

Constants are typed from their sources, not imported: WGS-84 a = 6378137 m, f = 1/298.257223563,
Earth rate 7.292115e-5 rad/s, Somigliana normal gravity (NIMA TR8350.2 eq. 4-1), so a wrong constant
in fogbook.earth or fogbook.units would show. Every ``pytest.approx`` passes ``abs=0`` (its default
1e-12 absolute tolerance would swallow SI rates of 1e-6 rad/s).
"""
import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq

from fogbook.book import exercises as ex

DEG = math.pi / 180
HOUR = 3600.0
W_IE = 7.292115e-5                      # rad/s, WGS-84
A_WGS, F_WGS = 6378137.0, 1 / 298.257223563
E2 = F_WGS * (2 - F_WGS)


def key(exercise_id):
    return ex.EXERCISES[exercise_id].expected


def somigliana(lat):
    """WGS-84 normal gravity on the ellipsoid (TR8350.2 eq. 4-1)."""
    s2 = math.sin(lat) ** 2
    return 9.7803253359 * (1 + 0.00193185265241 * s2) / math.sqrt(1 - E2 * s2)


def radii(lat):
    """Meridian and prime-vertical radii of curvature R_M, R_N."""
    w = 1 - E2 * math.sin(lat) ** 2
    return A_WGS * (1 - E2) / w**1.5, A_WGS / math.sqrt(w)


# ----------------------------------------------------------------------------- chapter 1: read-off curve
def test_read_arw_key_is_what_the_curve_shows():
    """A student extends the -1/2 line: N = sigma(tau) sqrt(tau) at the shortest taus, where the white
    noise dominates. At tau = 0.2 s (m = 2 of 400,000 samples) the book's delta is 0.16 %; the bias
    instability adds at most (0.664 B)^2 tau / N^2 = 0.25 % to the variance there (its simulated
    roll-off below 1 s only lowers it), 0.12 % to sigma. So the key (READOFF_GYRO's N) is within
    4 delta + 0.12 % = 0.75 % of the read value, and the checker calls the read value right."""
    curve = ex.readoff_curve()
    i = int(np.flatnonzero(curve.m == 2)[0])
    n_read = curve.adev[i] * math.sqrt(curve.taus[i])                   # rad/sqrt(s)
    n_read_datasheet = n_read / (DEG / math.sqrt(HOUR))                 # deg/sqrt(h)
    N = 0.002 * DEG / 60.0                                              # 0.002 deg/sqrt(h) = 0.002/60 deg/sqrt(s)
    B = 0.02 * DEG / HOUR
    delta = 1 / math.sqrt(2 * (curve.n_samples / 2 - 1))
    tol = 4 * delta + 0.5 * (0.664 * B) ** 2 * curve.taus[i] / N**2
    assert key("ch1.read-arw") == pytest.approx(N, rel=1e-12, abs=0)
    assert n_read == pytest.approx(N, rel=tol, abs=0)
    assert ex.check("ch1.read-arw", f"{n_read_datasheet:.4f} deg/sqrt(h)").status == "right"


def test_read_bias_key_is_what_the_curve_shows():
    """The whole curve of readoff_curve() from 0.1 s to 2000 s against the closed form of its gyro,
    sigma^2 = N^2/tau + (0.664 B)^2 (eqs. 1-4, 1-6), within 4 book deltas per point plus the
    simulator's stated flatness of its bias-instability model over the gyro's 1-5000 s band
    (bias_instability_flatness, 1.7 %), plus, below the band (tau < 1 s), the B share of the variance
    halved, (0.664 B)^2 tau / (2 N^2) <= 0.5 %, by which the rolled-off simulated flicker may fall short
    of the flat model. Then the student's read-off, the flat bottom / 0.664, is right for the key B."""
    from fogbook.sim.errors import bias_instability_flatness

    curve = ex.readoff_curve()
    N, B = 0.002 * DEG / 60.0, 0.02 * DEG / HOUR
    b2 = (math.sqrt(2 * math.log(2) / math.pi) * B) ** 2
    model = np.sqrt(N**2 / curve.taus + b2)
    sel = curve.taus <= 2000.0
    t = curve.taus[sel]
    tol = (4 / np.sqrt(2 * (curve.n_samples / curve.m[sel] - 1)) + bias_instability_flatness(1.0, 5000.0)
           + np.where(t < 1.0, 0.5 * b2 * t / N**2, 0.0))
    assert np.all(np.abs(curve.adev[sel] / model[sel] - 1) <= tol)
    assert key("ch1.read-bias") == pytest.approx(B, rel=1e-12, abs=0)
    b_read = curve.adev.min() / 0.664 / (DEG / HOUR)
    assert ex.check("ch1.read-bias", f"{b_read:.4f} deg/h").status == "right"


# ----------------------------------------------------------------------------- chapter 2: ARW
def test_angle_walk_after_one_hour():
    """sigma_theta = N sqrt(t) = 0.01 deg/sqrt(h) * sqrt(1 h) = 0.01 deg exactly."""
    assert key("ch2.angle-walk-1h") == pytest.approx(0.01 * DEG, rel=1e-12, abs=0)


def test_crossover_time():
    """N sqrt(t) = eps t  ->  t = (N/eps)^2 = (0.005 deg/sqrt(h) / 0.01 deg/h)^2 = 0.25 h = 900 s."""
    assert key("ch2.crossover-time") == pytest.approx(900.0, rel=1e-12, abs=0)


def _static_error_matrix(lat):
    """F (7x7) of the static ENU phi-angle error equations written out in _static_ins_covariance."""
    R_M, R_N = radii(lat)
    g, s, c = somigliana(lat), math.sin(lat), math.cos(lat)
    F = np.zeros((7, 7))
    F[0, 1], F[0, 2], F[0, 4] = W_IE * s, -W_IE * c, -1 / R_M
    F[1, 0], F[1, 3], F[1, 5] = -W_IE * s, 1 / R_N, -W_IE * s
    F[2, 0], F[2, 3], F[2, 5] = W_IE * c, math.tan(lat) / R_N, W_IE * c
    F[3, 1], F[3, 4] = -g, 2 * W_IE * s
    F[4, 0], F[4, 3] = g, -2 * W_IE * s
    F[5, 4] = 1 / R_M
    F[6, 3] = 1 / (R_N * c)
    return F


def _static_ins_covariance(lat, t):
    """Covariance (per unit N^2) at t of the static ENU phi-angle error model driven by white gyro noise,
    by Van Loan's matrix exponential. States [phi_E, phi_N, phi_U, dv_E, dv_N, dL, dlambda]; the
    equations (Titterton & Weston 2004 §12.3; Qin Yongyuan, Inertial Navigation, static case):
        phi_E' =  W sinL phi_N - W cosL phi_U - dv_N/R_M - w_E
        phi_N' = -W sinL phi_E + dv_E/R_N - W sinL dL - w_N
        phi_U' =  W cosL phi_E + dv_E tanL/R_N + W cosL dL - w_U
        dv_E'  = -g phi_N + 2 W sinL dv_N,     dv_N' = g phi_E - 2 W sinL dv_E
        dL'    =  dv_N/R_M,                    dlambda' = dv_E/(R_N cosL)
    P(t) = int_0^t e^{F u} G G' e^{F' u} du = B22' B12 with expm([[-F, GG'], [0, F']] t) = [[., B12], [0, B22]]."""
    R_M, R_N = radii(lat)
    F = _static_error_matrix(lat)
    G = np.zeros((7, 3))
    G[:3] = -np.eye(3)
    Z = np.zeros((7, 7))
    E = expm(np.block([[-F, G @ G.T], [Z, F.T]]) * t)
    P = E[7:, 7:].T @ E[:7, 7:]
    pos_e, pos_n = R_N * math.cos(lat), R_M                         # m per rad of dlambda, dL
    return P, pos_e, pos_n


def test_static_heading_after_one_hour():
    """sigma_psi(1 h) at 45 deg N with N = 0.01 deg/sqrt(h) on all gyros: sqrt(P_UU) N from the Van Loan
    solution of the error equations (an independent solver from fogbook.arw's modal closed form; both
    exact, so 1e-7). It exceeds N sqrt(t) = 0.01 deg, as the hint says, by the tan L / R_N coupling."""
    lat = 45 * DEG
    P, _, _ = _static_ins_covariance(lat, HOUR)
    N = 0.01 * DEG / 60.0
    worked = N * math.sqrt(P[2, 2])
    assert key("ch2.static-heading-1h") == pytest.approx(worked, rel=1e-7, abs=0)
    assert worked > 0.01 * DEG


def test_required_arw_for_one_nautical_mile():
    """N with 1 sigma horizontal position error 1852 m after 1 h at 45 deg N: the errors are linear in N,
    so N = 1852 / sqrt(P_EE + P_NN) for N = 1 (east = R_N cosL dlambda, north = R_M dL); 1e-7."""
    P, pe, pn = _static_ins_covariance(45 * DEG, HOUR)
    worked = 1852.0 / math.sqrt(pe**2 * P[6, 6] + pn**2 * P[5, 5])
    assert key("ch2.required-arw-1nmi") == pytest.approx(worked, rel=1e-7, abs=0)


def _schuler_integral(omega, t):
    """I(t) = int_0^t (1 - cos omega u)^2 du = 3t/2 - 2 sin(omega t)/omega + sin(2 omega t)/(4 omega)."""
    return 1.5 * t - 2 * math.sin(omega * t) / omega + math.sin(2 * omega * t) / (4 * omega)


def _hand_heading_sigma(lat, t, N):
    """Exercise 2.3's hand result (Earth-rate terms dropped): sigma_psi = N sqrt(t + tan^2 L I_N(t))."""
    R_M, R_N = radii(lat)
    return N * math.sqrt(t + math.tan(lat) ** 2 * _schuler_integral(math.sqrt(somigliana(lat) / R_N), t))


def _hand_required_arw(lat, t, radial):
    """Exercise 2.4's hand result: N_max = r / sqrt(R_N^2 I_N + R_M^2 I_M), each channel at its own Schuler rate."""
    R_M, R_N = radii(lat)
    g = somigliana(lat)
    return radial / math.sqrt(R_N**2 * _schuler_integral(math.sqrt(g / R_N), t)
                              + R_M**2 * _schuler_integral(math.sqrt(g / R_M), t))


#: the inputs a graded course draws for exercises 2.3 and 2.4 span these (fogbook.book.exercises._ch2_draw)
DRAW_LATS_2 = [20 * DEG, 35 * DEG, 45 * DEG, 55 * DEG, 65 * DEG]
DRAW_HOURS_2 = [0.5, 1.0, 2.0]


def test_static_heading_hand_result_is_within_half_a_percent_of_the_full_model():
    """The hand result of exercise 2.3 drops the Earth-rate terms; the question says they move the answer
    by under 0.5 % over two hours. Checked here against the Van Loan solution of the full equations
    over the latitudes and times a graded course draws, and on the self-study key: 0.5 % is that printed
    bound, which leaves the checker's 3 % tolerance 2.5 % for a student's rounding, so the model solution
    (the hand result) is right in every course."""
    N = 0.01 * DEG / 60.0
    for lat in DRAW_LATS_2:
        for hours in DRAW_HOURS_2:
            P, _, _ = _static_ins_covariance(lat, hours * HOUR)
            full = N * math.sqrt(P[2, 2])
            assert _hand_heading_sigma(lat, hours * HOUR, N) == pytest.approx(full, rel=5e-3, abs=0), (lat, hours)
    assert key("ch2.static-heading-1h") == pytest.approx(_hand_heading_sigma(45 * DEG, HOUR, N), rel=5e-3, abs=0)


def test_required_arw_hand_result_is_within_half_a_percent_of_the_full_model():
    """Exercise 2.4's hand result against the Van Loan solution, as above (bound 0.5 %, the question's).
    The radial (DRMS) convention: the per-axis reading, N for sigma_E = 1852 m alone, is larger by about
    sqrt(2) and is judged wrong by the checker."""
    for lat in DRAW_LATS_2:
        for hours in DRAW_HOURS_2:
            P, pe, pn = _static_ins_covariance(lat, hours * HOUR)
            full = 1852.0 / math.sqrt(pe**2 * P[6, 6] + pn**2 * P[5, 5])
            assert _hand_required_arw(lat, hours * HOUR, 1852.0) == pytest.approx(full, rel=5e-3, abs=0), (lat, hours)
    hand = _hand_required_arw(45 * DEG, HOUR, 1852.0)
    assert key("ch2.required-arw-1nmi") == pytest.approx(hand, rel=5e-3, abs=0)
    P, pe, _ = _static_ins_covariance(45 * DEG, HOUR)
    per_axis = 1852.0 / (pe * math.sqrt(P[6, 6]))
    assert per_axis / hand == pytest.approx(math.sqrt(2), rel=0.02, abs=0)
    assert ex.check("ch2.required-arw-1nmi", per_axis).status == "wrong"


# ----------------------------------------------------------------------------- chapter 0 (06b): a bias as a position error
def _bias_latitude_sigma(lat, t, sigma_eps):
    """1 sigma of dlat at t from a random-constant east gyro bias of 1 sigma ``sigma_eps``, by covariance
    propagation as notebook 06b does: the bias is an eighth state (eps' = 0, driving phi_E' by -eps) of the
    static 7-state model of _static_ins_covariance's equations (Earth rate kept), P(t) = Phi P0 Phi' with
    Phi = expm(F t) (scipy's Pade solver, not the library's Taylor series) and P0 = sigma_eps^2 on the bias."""
    F = np.zeros((8, 8))
    F[:7, :7] = _static_error_matrix(lat)
    F[0, 7] = -1.0                                                # phi_E' = ... - eps_E
    Phi = expm(F * t)
    P0 = np.zeros((8, 8))
    P0[7, 7] = sigma_eps**2
    return math.sqrt((Phi @ P0 @ Phi.T)[5, 5])


def _hand_bias_latitude(lat, t, sigma_eps):
    """Exercise 0.4's hand result (Earth rate dropped): sigma_eps (t - sin(w t)/w), w = sqrt(g/R_M)."""
    w = math.sqrt(somigliana(lat) / radii(lat)[0])
    return sigma_eps * (t - math.sin(w * t) / w)


def test_bias_latitude_error_by_covariance_propagation_and_by_hand():
    """Key of exercise 0.4 (34 deg N, 0.01 deg/h, 1 h: 0.723 arcmin) against the covariance run above: 1e-7
    (both exact solutions of the same linear model, by two matrix exponentials; the constants are typed
    here). The hand result drops the Earth-rate terms; the question says they move it by under 2 % within
    an hour: checked over the latitudes and times a graded course draws (20-65 deg, 0.5-1 h). That leaves
    the checker's 3 % tolerance 1 % for rounding, so the model solution is right in every course. The
    growth rate R_M sigma_eps over whole Schuler periods is the '0.6 nmi/h for 0.01 deg/h' of the written
    answer."""
    eps = 0.01 * DEG / HOUR
    worked = _bias_latitude_sigma(34 * DEG, HOUR, eps)
    assert key("ch0.bias-latitude-error") == pytest.approx(worked, rel=1e-7, abs=0)
    assert worked / (DEG / 60) == pytest.approx(0.723, abs=5e-4)
    for lat in (20 * DEG, 34 * DEG, 45 * DEG, 55 * DEG, 65 * DEG):
        for hours in (0.5, 0.75, 1.0):
            full = _bias_latitude_sigma(lat, hours * HOUR, eps)
            assert _hand_bias_latitude(lat, hours * HOUR, eps) == pytest.approx(full, rel=0.02, abs=0), (lat, hours)
    assert radii(34 * DEG)[0] * eps * HOUR / 1852.0 == pytest.approx(0.6, abs=0.005)


# ----------------------------------------------------------------------------- chapter 4: coning
def _coning_drift_2sample(alpha, omega, T, k=2 / 3, samples=2):
    """Residual z drift (rad/s) of phi = sum dtheta + k dtheta_1 x dtheta_2 under exact classic coning.

    Attitude q(t) = [cos(a/2), sin(a/2) cos Wt, sin(a/2) sin Wt, 0] (rotation by a about the rotating
    horizontal axis); its body rate, 2 q* dq/dt, is W sin a (-sin Wt, cos Wt, 0) - W (1 - cos a) z, so the
    increments over [t1, t2] are sin a (cos Wt2 - cos Wt1, sin Wt2 - sin Wt1, 0) - W (1 - cos a)(t2 - t1) z.
    The exact rotation vector of one update of h = samples * T is that of q(0)* q(h). Drift = z
    component of (algorithm - exact) / h; ``samples=1``, ``k=0``: no coning compensation."""
    def q(t):
        return np.array([math.cos(alpha / 2), math.sin(alpha / 2) * math.cos(omega * t),
                         math.sin(alpha / 2) * math.sin(omega * t), 0.0])

    def dtheta(t1, t2):
        return np.array([math.sin(alpha) * (math.cos(omega * t2) - math.cos(omega * t1)),
                         math.sin(alpha) * (math.sin(omega * t2) - math.sin(omega * t1)),
                         -omega * (1 - math.cos(alpha)) * (t2 - t1)])

    h = samples * T
    inc = [dtheta(j * T, (j + 1) * T) for j in range(samples)]
    phi = sum(inc) + (k * np.cross(inc[0], inc[1]) if samples == 2 else 0.0)
    a, b = q(0.0), q(h)                                             # q(0)* (x) q(h)
    w = a[0] * b[0] + a[1:] @ b[1:]
    v = a[0] * b[1:] - b[0] * a[1:] - np.cross(a[1:], b[1:])
    exact = 2 * math.atan2(np.linalg.norm(v), w) * v / np.linalg.norm(v)
    return (phi - exact)[2] / h


def test_coning_reference_reproduces_the_classic_uncompensated_drift():
    """The reference above, without compensation and one sample per update, is the classic
    1/2 W sin^2 a (1 - sin WT/(WT)) (to its dropped relative order a^2 WT, 2e-5 here)."""
    a, om, T = 1.0 * DEG, 2 * math.pi * 5.0, 0.01
    ref = 0.5 * om * math.sin(a) ** 2 * (1 - math.sin(om * T) / (om * T))
    assert abs(_coning_drift_2sample(a, om, T, k=0.0, samples=1)) == pytest.approx(ref, rel=1e-5, abs=0)


def test_two_sample_residual_coning_drift():
    """a = 1 deg, W = 2 pi 5 Hz, T = 10 ms, k = 2/3: the exact-quaternion reference to 1e-6 (the
    per-update error is 3e-8 rad against angles of 0.3 rad: rounding 1e-9 relative). By hand, the
    series: 1/2 sin^2 a (2x - sin 2x) - (8/3) sin^2 a sin^2(x/2) sin x = sin^2 a (x^5/30 - x^7/252 ...),
    x = WT, so drift = sin^2 a W x^4/60 (1 - 5 x^2/42) = a^2 W (Wh)^4/960 (Ignagni 1990) to leading
    order. That series keeps only the second-order (Bortz) coning term; the exact motion adds
    relative corrections of order a^2 with a coefficient of order one (the third-order term
    phi x (phi x w)/12, 1 - cos a against sin^2 a / 2): a^2 = 3e-4 here, so 5e-3 leaves room for a
    coefficient up to 16."""
    a, om, T = 1.0 * DEG, 2 * math.pi * 5.0, 0.01
    x = om * T
    exact = abs(_coning_drift_2sample(a, om, T))
    assert key("ch4.two-sample-residual") == pytest.approx(exact, rel=1e-6, abs=0)
    series = math.sin(a) ** 2 * om * x**4 / 60 * (1 - 5 * x**2 / 42)
    assert key("ch4.two-sample-residual") == pytest.approx(series, rel=5e-3, abs=0)


def test_longest_sampling_period_for_the_coning_limit():
    """Solve |drift(T)| = 0.001 deg/h at a = 0.5 deg, W = 2 pi 20 Hz with the exact reference (1e-6,
    brentq to 1e-12 s); and by hand from the leading term, T = (60 L / (sin^2 a W))^(1/4) / W, to 1e-3:
    the drift goes as T^4, so T moves by a quarter of the drift's neglected relative terms, 5 x^2/42 =
    6.5e-4 (x = WT = 0.074) and order a^2 = 7.6e-5 (coefficient up to 16 as above): at most 4.7e-4."""
    a, om, limit = 0.5 * DEG, 2 * math.pi * 20.0, 0.001 * DEG / HOUR
    T_exact = brentq(lambda T: abs(_coning_drift_2sample(a, om, T)) - limit, 1e-4, 1e-2, xtol=1e-12)
    assert key("ch4.longest-period") == pytest.approx(T_exact, rel=1e-6, abs=0)
    T_hand = (60 * limit / (math.sin(a) ** 2 * om)) ** 0.25 / om
    assert key("ch4.longest-period") == pytest.approx(T_hand, rel=1e-3, abs=0)


def test_schuler_period_at_34_degrees():
    """2 pi sqrt(R/g) with R = sqrt(R_M R_N) (the Gaussian mean radius, the library's definition) and
    Somigliana g at 34 deg: 1e-9. The textbook figure 84.4 min (R = 6371 km, g = 9.80665) is within
    the exercise's 1 % (it differs by 0.04 %) and is accepted."""
    lat = 34 * DEG
    R_M, R_N = radii(lat)
    worked = 2 * math.pi * math.sqrt(math.sqrt(R_M * R_N) / somigliana(lat))
    assert key("ch4.schuler-period") == pytest.approx(worked, rel=1e-9, abs=0)
    assert ex.check("ch4.schuler-period", "84.4 min").status == "right"


# ----------------------------------------------------------------------------- chapter 6: grey model, fading factor
X0 = (2.874, 3.278, 3.337, 3.390, 3.679)


def _gm11_by_hand():
    """GM(1,1): x1 = cumulative sums (2.874, 6.152, 9.489, 12.879, 16.558); background z1(k) = (x1(k) +
    x1(k-1))/2 = (4.513, 7.8205, 11.184, 14.7185); least squares of x0(k) = -a z1(k) + b, k = 2..5, by the
    normal equations of a straight line y = p z + b: p = (n Szy - Sz Sy)/(n Szz - Sz^2), a = -p."""
    x1 = [sum(X0[: k + 1]) for k in range(5)]
    z = [(x1[k] + x1[k - 1]) / 2 for k in range(1, 5)]
    y = list(X0[1:])
    n = 4
    Sz, Sy = sum(z), sum(y)
    Szz, Szy = sum(v * v for v in z), sum(u * v for u, v in zip(z, y))
    p = (n * Szy - Sz * Sy) / (n * Szz - Sz**2)
    b = (Sy - p * Sz) / n
    return -p, b


def test_grey_development_coefficient():
    """a by hand (about -0.03720, b about 3.0654): 1e-9 (two least-squares routes, rounding only)."""
    a, b = _gm11_by_hand()
    assert key("ch6.grey-development-coefficient") == pytest.approx(a, rel=1e-9, abs=0)
    assert a == pytest.approx(-0.03720, abs=5e-6) and b == pytest.approx(3.0654, abs=5e-5)


def test_grey_forecast():
    """Time response x1_hat(k+1) = (x0(1) - b/a) e^{-a k} + b/a; restored x0_hat(6) = x1_hat(6) -
    x1_hat(5) = (x0(1) - b/a)(1 - e^a) e^{-5a} (about 3.7507): 1e-9."""
    a, b = _gm11_by_hand()
    worked = (X0[0] - b / a) * (1 - math.exp(a)) * math.exp(-5 * a)
    assert key("ch6.grey-forecast") == pytest.approx(worked, rel=1e-9, abs=0)


def test_fading_factor_key():
    """N = V - HQH' - beta R = 6 - 0.1 - 1 = 4.9, M = HFPF'H' = 1, lambda = max(1, 4.9/1) = 4.9."""
    assert key("ch6.fading-factor") == pytest.approx(4.9, rel=1e-14, abs=0)


# ----------------------------------------------------------------------------- chapter 7: north finder
def test_north_finder_readings_and_heading_by_hand():
    """Forward gyro (sensitive axis at 90 deg in the table plane, the north finder's model
    m = W_N sin(psi + phi + 90 deg) + bias = W_N cos(psi + phi) + bias), W_N = W cos 34.246 deg =
    12.4332 deg/h, psi = 37 deg, bias 0.5 deg/h: readings m0 = W_N cos psi + b, m90 = -W_N sin psi + b,
    m180 = -W_N cos psi + b, m270 = W_N sin psi + b (rounded to 1e-4 deg/h). Then
    psi = atan2(m270 - m90, m0 - m180), the bias cancelling: the key equals that to 1e-12, and the
    heading the readings came from within the rounding: |d psi| <= (|dA| + |dB|)/W_N with |dA|, |dB|
    <= 0.5e-4 deg/h, i.e. 8e-6 rad."""
    om_n = W_IE * math.cos(34.246 * DEG) / (DEG / HOUR)               # deg/h
    psi = 37.0 * DEG
    hand = [om_n * math.cos(psi + p * DEG) + 0.5 for p in (0, 90, 180, 270)]
    m = ex.nf_readings_deg_h()
    np.testing.assert_allclose(m, hand, rtol=0, atol=0.5e-4 + 1e-12)
    worked = math.atan2(m[3] - m[1], m[0] - m[2])
    assert key("ch7.heading-four-positions") == pytest.approx(worked, rel=1e-12, abs=0)
    assert abs(worked - ex.NF_HEADING_DEG * DEG) <= 1e-4 / om_n * 1.0000001


def test_north_finder_arw_error_by_hand():
    """Two gyros (axes 0 and 90 deg), four positions, dwell T = 60 s, white noise N = 0.01 deg/sqrt(h):
    each dwell mean has sigma = N/sqrt(T). Least squares of m = A cos(phi + alpha) + B sin(phi + alpha)
    + b_k over the 8 readings: sum cos^2 = sum sin^2 = 2 per gyro, the cross and bias terms vanish, so
    Var A = Var B = sigma^2/4; psi = atan2(A, B) with A^2 + B^2 = W_N^2 gives
    sigma_psi = sigma / (2 W_N) = N / (2 W_N sqrt(T)) for any heading: 1e-9."""
    N = 0.01 * DEG / 60.0
    om_n = W_IE * math.cos(34.246 * DEG)
    worked = N / (2 * om_n * math.sqrt(60.0))
    assert key("ch7.arw-heading-error") == pytest.approx(worked, rel=1e-9, abs=0)


def test_optimal_dwell_by_hand():
    """d/dtau (N^2/tau + K^2 tau/3) = 0 -> tau* = sqrt(3) N/K; N = 0.005/60 deg/sqrt(s), K = 0.3/3600/60
    deg/s/sqrt(s): N/K = 60 s, tau* = 60 sqrt(3) = 103.92 s. The key comes from a 4001-point log grid
    over 1-1e4 s refined by a parabola: within one grid step, 10^(4/4000) - 1 = 0.23 %."""
    worked = math.sqrt(3) * (0.005 / 60) / (0.3 / 3600 / 60)
    assert worked == pytest.approx(60 * math.sqrt(3), rel=1e-12, abs=0)
    assert key("ch7.optimal-dwell") == pytest.approx(worked, rel=10 ** (4 / 4000) - 1, abs=0)


def _heading_two_gyros(m, positions):
    """Least-squares heading of two gyros (axes alpha = 0, 90 deg in the table plane) from their readings
    m (..., P, 2), m_jk = A cos(phi_j + alpha_k) + B sin(phi_j + alpha_k) + b_k, A = W_N sin psi,
    B = W_N cos psi: psi = atan2(A, B). Written here from the reading model, not the library."""
    alpha = np.array([0.0, math.pi / 2])
    P = len(positions)
    rows = []
    for j, phi in enumerate(positions):
        for k, a in enumerate(alpha):
            rows.append([math.cos(phi + a), math.sin(phi + a), float(k == 0), float(k == 1)])
    sol = np.asarray(m).reshape(*np.shape(m)[:-2], 2 * P) @ np.linalg.pinv(np.array(rows)).T
    return np.arctan2(sol[..., 0], sol[..., 1])


def _readings_two_gyros(psi, stops, lat, bias=(0.3e-6, -0.2e-6)):
    """Exact readings W_N sin(psi + stop_j + alpha_k) + b_k of the two gyros with the table at ``stops``."""
    om_n = W_IE * math.cos(lat)
    stops = np.asarray(stops)[..., :, None]
    return om_n * np.sin(psi + stops + np.array([0.0, math.pi / 2])) + np.array(bias)


def test_index_noise_weights_by_hand_and_by_monte_carlo():
    """Exercise 7.4: the weights c_j = d psi_hat / d delta phi_j of the least-squares estimator written
    above, by central differences (step 1e-6 rad: truncation (1e-6)^2, rounding 1e-16/1e-6 = 1e-10
    relative), are 1/P to 1e-6 for every P a course draws (3, 5, 6, 8, 12) and two headings: they sum to 1
    and |c|^2 = 1/P. The key (6 positions, 10 arcsec) is sigma/sqrt(6) = 4.082 arcsec to 1e-9. A Monte
    Carlo of 20,000 tables with random index errors (seed 7) gives the same spread within 3 %: the
    sample sigma's own 1 sigma is 1/sqrt(2 x 20,000) = 0.5 %, so 3 % is six of them."""
    lat = 34.246 * DEG
    for P in (3, 5, 6, 8, 12):
        pos = 2 * math.pi * np.arange(P) / P
        for psi in (37 * DEG, 200 * DEG):
            h = 1e-6
            c = [(_heading_two_gyros(_readings_two_gyros(psi, pos + h * np.eye(P)[j], lat), pos)
                  - _heading_two_gyros(_readings_two_gyros(psi, pos - h * np.eye(P)[j], lat), pos)) / (2 * h)
                 for j in range(P)]
            np.testing.assert_allclose(c, 1 / P, rtol=1e-6, atol=0)
    sigma = 10.0 * DEG / 3600
    hand = sigma / math.sqrt(6)
    assert key("ch7.index-noise") == pytest.approx(hand, rel=1e-9, abs=0)
    pos = 2 * math.pi * np.arange(6) / 6
    stops = pos + sigma * np.random.default_rng(7).standard_normal((20_000, 6))
    err = _heading_two_gyros(_readings_two_gyros(37 * DEG, stops, lat), pos) - 37 * DEG
    assert err.std() == pytest.approx(hand, rel=0.03, abs=0)


# ----------------------------------------------------------------------------- chapter 5: dynamic self-alignment
def test_gravity_cone_angle_by_hand():
    """In the inertial frame frozen at t1 the up vector turns about the Earth's axis on a circle of radius
    cos L (its angle to the axis is 90 deg - L), through W dt: chord 2 cos L sin(W dt/2), so
    theta = 2 arcsin(cos L sin(W dt/2)) (34 deg N, 600 s: 2.078 deg, about cos L W dt); 1e-9. The chord of
    a small dt is horizontal to first order: checked on the rotated vectors built here by Rodrigues' formula."""
    lat, dt = 34 * DEG, 600.0
    worked = 2 * math.asin(math.cos(lat) * math.sin(W_IE * dt / 2))
    assert key("ch5.gravity-cone-angle") == pytest.approx(worked, rel=1e-9, abs=0)
    assert worked == pytest.approx(math.cos(lat) * W_IE * dt, rel=1e-4, abs=0)
    k = np.array([0.0, math.cos(lat), math.sin(lat)])              # Earth axis, ENU at t1
    u1 = np.array([0.0, 0.0, 1.0])
    a = W_IE * dt
    u2 = u1 * math.cos(a) + np.cross(k, u1) * math.sin(a) + k * (k @ u1) * (1 - math.cos(a))
    assert np.linalg.norm(u2 - u1) == pytest.approx(2 * math.cos(lat) * math.sin(a / 2), rel=1e-12, abs=0)
    assert (u2 - u1)[0] > 0 and abs((u2 - u1)[2]) < a * np.linalg.norm(u2 - u1)   # up moves east, g west


def test_fine_alignment_heading_limit_by_hand():
    """Steady state of phi_E' = W sinL phi_N - W cosL phi_U - eps_E, dv_E' = -g phi_N + grad_E,
    dv_N' = g phi_E + grad_N with dv = 0 (34 deg N, eps_E = 0.01 deg/h, grad_E = 200 ug, grad_N = 0),
    solved as a linear system here, equals the hand result phi_U = grad_E tanL/g - eps_E/(W cosL)
    (-0.6669 mrad; the east gyro alone would give -0.802 mrad); 1e-9."""
    lat = 34 * DEG
    g, s, c = somigliana(lat), math.sin(lat), math.cos(lat)
    eps, grad = 0.01 * DEG / HOUR, 200e-6 * 9.80665
    A = np.array([[0.0, W_IE * s, -W_IE * c], [0.0, -g, 0.0], [g, 0.0, 0.0]])
    phi = np.linalg.solve(A, np.array([eps, -grad, 0.0]))
    hand = grad * math.tan(lat) / g - eps / (W_IE * c)
    assert phi[2] == pytest.approx(hand, rel=1e-12, abs=0)
    assert key("ch5.fine-heading-limit") == pytest.approx(hand, rel=1e-9, abs=0)


def test_lever_arm_acceleration_by_hand():
    """theta = theta_m sin(2 pi t/T): the roll rate peaks at w = theta_m 2 pi/T (10 deg, 8 s: 0.1371 rad/s)
    as the ship passes upright, where theta'' = 0, so the whole acceleration of the IMU there is the
    centripetal w^2 r (5 m: 0.09395 m/s^2 = 9.58 mg). Checked against the second difference of the IMU's
    position r (0, -sin theta, cos theta) at t = 0 (1e-6) and the key (1e-12)."""
    th_m, T, r = 10 * DEG, 8.0, 5.0
    w = th_m * 2 * math.pi / T
    hand = w**2 * r

    def pos(t):
        th = th_m * math.sin(2 * math.pi * t / T)
        return r * np.array([0.0, -math.sin(th), math.cos(th)])

    h = 1e-3
    acc = (pos(h) - 2 * pos(0.0) + pos(-h)) / h**2
    assert np.linalg.norm(acc) == pytest.approx(hand, rel=1e-6, abs=0)
    assert key("ch5.lever-arm-acceleration") == pytest.approx(hand, rel=1e-12, abs=0)


# ----------------------------------------------------------------------------- chapter 6: fusion, NIS
def test_fusion_weight_by_hand():
    """Minimise w^2 s1^2 + (1 - w)^2 s2^2: w = s2^2/(s1^2 + s2^2) = (1/s1^2)/(1/s1^2 + 1/s2^2) = 25/29 for
    0.02 and 0.05 deg (the unit cancels); checked on the variance itself by a bounded scalar minimiser; 1e-12."""
    from scipy.optimize import minimize_scalar

    s1, s2 = 0.02, 0.05
    hand = s2**2 / (s1**2 + s2**2)
    assert hand == pytest.approx(25 / 29, rel=1e-12, abs=0)
    best = minimize_scalar(lambda w: w**2 * s1**2 + (1 - w) ** 2 * s2**2, bounds=(0, 1), method="bounded",
                           options={"xatol": 1e-12}).x
    assert best == pytest.approx(hand, rel=1e-6, abs=0)
    assert key("ch6.fusion-weight") == pytest.approx(hand, rel=1e-12, abs=0)


def test_nis_mean_std_by_hand():
    """NIS = z'z of m whitened unit normals: E = m, Var = m (E z^4 - 1) = 2m; the mean of K steps has
    sigma sqrt(2m/K) = sqrt(4/50) = 0.2828 (m = 2, K = 50): the key to 1e-12. Monte Carlo (seed 11) of
    20,000 windows of a filter with a non-diagonal S: within 3 % (the std estimate's own 1σ is 0.5 %,
    the mean within 6 of its sigmas)."""
    m, K = 2, 50
    hand = math.sqrt(2 * m / K)
    assert key("ch6.nis-mean-std") == pytest.approx(hand, rel=1e-12, abs=0)
    rng = np.random.default_rng(11)
    S = np.array([[2.0, 0.7], [0.7, 0.5]])
    nu = rng.standard_normal((20_000, K, m)) @ np.linalg.cholesky(S).T
    nis = np.einsum("wki,ij,wkj->wk", nu, np.linalg.inv(S), nu).mean(axis=1)
    assert abs(nis.mean() - m) < 6 * hand / math.sqrt(20_000)
    assert nis.std() == pytest.approx(hand, rel=0.03, abs=0)


# ----------------------------------------------------------------------------- derivation items
def test_every_chapter_has_two_derivation_items_worked_independently():
    """Chapters 0-7 each have at least two derivation items (Exercise.derivation set). Each has its key
    worked here or in test_exercises.closed_forms (by its id), and in its notebook a graded written cell
    (the derivation) right before the answer cell, whose model solution calls no fogbook function but the
    units and the Earth model: the number comes from the derived result, not from the function making the key."""
    import json
    import re
    from pathlib import Path

    from fogbook.book import coursedir

    here = Path(__file__).read_text(encoding="utf-8")
    closed = (Path(__file__).parent / "test_exercises.py").read_text(encoding="utf-8")
    derived = [e for e in ex.EXERCISES.values() if e.derivation]
    per_sheet = {s: sum(e.sheet == s for e in derived) for s in ex.SHEETS}
    assert {f"ch{k}" for k in range(8)} <= set(ex.SHEETS)
    assert all(per_sheet[f"ch{k}"] >= 2 for k in range(8)), per_sheet
    library = ("fogbook", "coning_drift", "error_budget", "static_error_sigma", "heading_from_positions", "gm11",
               "fading_factor", "readoff_curve")
    for e in derived:
        assert f'key("{e.id}")' in here or re.search(rf'"{re.escape(e.id)}":', closed), e.id
        path = Path(__file__).parent.parent / "notebooks" / "exercises" / f"{ex.SHEETS[e.sheet].notebook}.ipynb"
        cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
        j = next(i for i, c in enumerate(cells)
                 if (e.id, e.answer) in coursedir.CHECK_CALL.findall("".join(c["source"])))
        answer, written = cells[j - 1], cells[j - 2]
        assert answer["cell_type"] == "code" and answer["metadata"]["nbgrader"]["solution"], e.id
        assert written["cell_type"] == "markdown" and written["metadata"]["nbgrader"]["grade"], e.id
        src = "".join(answer["source"])
        assert not [name for name in library if name in src], (e.id, src)
