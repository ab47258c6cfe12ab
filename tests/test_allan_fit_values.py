"""Value-level tests of the Allan noise-term fit (Book §1.2.4): the numbers a user reads off
``fit_noise_terms`` (Q, N, B, K, R, the Markov sigma and Tc) are the parameters of the noise that made
the curve, not just numbers inside their own intervals.

Two independent references:

* eq. 1-2, sigma^2(tau) = 4 int_0^inf S(f) sin^4(pi f tau) / (pi f tau)^2 df, integrated numerically
  here (``eq_1_2``) for each term's two-sided rate PSD as the literature defines it (IEEE Std 952-1997
  Annex C; El-Sheimy, Hou & Niu 2008): white angle noise (2 pi f)^2 tau0 Q^2, white rate N^2, flicker
  B^2/(2 pi f), random-walk rate K^2/(2 pi f)^2, and the Markov rate 2 sigma^2 Tc / (1 + (2 pi f Tc)^2)
  (the Fourier transform of its autocorrelation sigma^2 e^{-|t|/Tc}); the ramp R t directly from
  eq. 1-1 (neighbouring cluster means differ by R tau). A curve made this way has no estimation
  error, so the fit must return the parameter to its solver's convergence: any slip in a conversion
  factor (K^2/3, 2 ln2/pi, 2 Tc ...) shows at once.
* simulated records (tests/allan_noise.py, numpy only) in which one term alone makes the curve. The
  tolerance comes from the book's relative error of the Allan deviation, delta = 1/sqrt(2 (N/n - 1))
  (§1.2.3), before any fit is run: fitted in log(avar) with one free coefficient, the generalised
  least-squares estimate of ln C is no worse than reading ln C off the single best point of the range
  (which is one linear unbiased estimate among those GLS minimises over), whose standard error is
  2 delta; so the parameter p = sqrt(C / c) has standard error <= delta_best, and 4 delta_best
  (two-sided p = 6e-5) plus any stated model error is the tolerance. The book's delta (edf N/n - 1) is
  conservative for the overlapping estimator at n >= 2 samples per cluster: its EDF (NIST SP 1065
  Table 5) is 1.14 (n = 2) to 1.5 times N/n for white rate noise, 1.25 times for flicker, N/n - 3 for
  random-walk rate (2 fewer of >= 100) and about N/2 for white angle noise, while at n = 1 the white
  and flicker EDFs fall below N - 1; so the best point is taken among n >= 2 with >= 100 clusters.

Every ``pytest.approx`` here passes ``abs=0``: its default absolute tolerance of 1e-12 would otherwise
swallow any relative error of an SI Allan variance (1e-10 .. 1e-13 rad^2/s^2).
"""
import dataclasses
import itertools
import math
import warnings

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import digamma

from allan_noise import flicker, markov_mean_rates, rrw_mean_rates
from fogbook import allan as al

FS = 100.0


# ----------------------------------------------------------------------------- the reference: eq. 1-2
def eq_1_2(S, tau, f_max=math.inf, pieces=200):
    """4 int_0^f_max S(f) sin^4(pi f tau)/(pi f tau)^2 df, in u = pi f tau: (4/(pi tau)) int S sin^4 u/u^2 du.

    Split at multiples of pi up to min(pi f_max tau, pieces pi); beyond that (f_max infinite) sin^4 u is
    replaced by its mean 3/8, whose neglected oscillating part contributes O(S/U^2) relative to the
    O(S/U) tail: below 1e-7 of the total for these PSDs at U = 200 pi."""
    u_hi = math.pi * f_max * tau if math.isfinite(f_max) else pieces * math.pi
    edges = np.append(np.arange(0.0, u_hi, math.pi), u_hi)

    def g(u):
        return S(u / (math.pi * tau)) * math.sin(u) ** 4 / u**2 if u > 0 else 0.0

    total = sum(quad(g, a, b, epsabs=0.0, epsrel=1e-12, limit=200)[0] for a, b in zip(edges[:-1], edges[1:]) if b > a)
    if not math.isfinite(f_max):
        total += quad(lambda u: S(u / (math.pi * tau)) * 0.375 / u**2, u_hi, math.inf, epsabs=0.0, epsrel=1e-10)[0]
    return 4.0 / (math.pi * tau) * total


def psd_white_angle(Q, tau0):
    return lambda f: (2 * math.pi * f) ** 2 * tau0 * Q**2


def psd_white(N):
    return lambda f: N**2


def psd_flicker(B):
    return lambda f: B**2 / (2 * math.pi * f)


def psd_rrw(K):
    return lambda f: (K / (2 * math.pi)) ** 2 / f**2


def psd_markov(sigma, tc):
    """Wiener-Khinchin of R(t) = sigma^2 e^{-|t|/Tc}: int R(t) e^{-2 pi i f t} dt = 2 sigma^2 Tc / (1 + (2 pi f Tc)^2)."""
    return lambda f: 2 * sigma**2 * tc / (1 + (2 * math.pi * f * tc) ** 2)


# ----------------------------------------------------------------------------- closed forms vs eq. 1-2
@pytest.mark.parametrize("tau", [0.3, 7.0, 250.0])
def test_rrw_closed_form_k2_tau_over_3(tau):
    """K^2 tau / 3 (eq. 1-8) against eq. 1-2 with S = K^2/(2 pi f)^2: the integral is exact to 1e-9."""
    K = 2e-6
    ref = eq_1_2(psd_rrw(K), tau)
    assert al.avar_rrw(tau, K) == pytest.approx(ref, rel=1e-8, abs=0)
    assert ref == pytest.approx(K**2 * tau / 3, rel=1e-8, abs=0)


@pytest.mark.parametrize("tau", [0.05, 3.0, 400.0])
def test_bias_instability_floor_is_2ln2_over_pi(tau):
    """Unlimited flicker S = B^2/(2 pi f) has a flat Allan variance at every tau:
    (2 B^2/pi) int_0^inf sin^4 u / u^3 du = (2 ln 2 / pi) B^2 = (0.664 B)^2."""
    B = 1e-5
    ref = eq_1_2(psd_flicker(B), tau)
    assert ref == pytest.approx(2 * math.log(2) / math.pi * B**2, rel=1e-7, abs=0)
    assert al.avar_bias_instability_flat(B) == pytest.approx(ref, rel=1e-7, abs=0)
    assert math.sqrt(ref) / B == pytest.approx(0.6643, abs=5e-5)


@pytest.mark.parametrize("x", [0.02, 0.4, 1.0, 1.89, 6.0, 80.0])
def test_markov_closed_form_ieee_952(x):
    """The Markov form of IEEE Std 952 / El-Sheimy et al. 2008, written here with q_c^2 = 2 sigma^2 / Tc:
    q_c^2 Tc^2 / tau [1 - Tc/(2 tau)(3 - 4 e^{-tau/Tc} + e^{-2 tau/Tc})], against eq. 1-2 with the PSD of
    sigma^2 e^{-|t|/Tc} (1e-6: the tail beyond u = 200 pi, replaced by its mean, is known to O(1/U^2))."""
    sigma, tc = 3e-5, 4.0
    tau = x * tc
    qc2 = 2 * sigma**2 / tc
    closed = qc2 * tc**2 / tau * (1 - tc / (2 * tau) * (3 - 4 * math.exp(-tau / tc) + math.exp(-2 * tau / tc)))
    ref = eq_1_2(psd_markov(sigma, tc), tau)
    assert closed == pytest.approx(ref, rel=1e-6, abs=0)
    assert al.avar_markov(tau, sigma, tc) == pytest.approx(ref, rel=1e-6, abs=0)


# ----------------------------------------------------------------------------- the fit on exact curves
N_REC = 2**20  # the notional record behind the exact curves: it sets the taus, 0.01 s to 5243 s
EXACT_EDF = 1e12  # an exact curve is an estimate with infinitely many degrees of freedom


def exact_result(avar, alpha, taus=None):
    """An AllanResult holding an exact Allan variance at octave taus (or ``taus``), every point with
    EDF 1e12: the fit's small-EDF bias correction psi(nu/2) - ln(nu/2) of ln(avar) (-1/nu) then
    vanishes, as it must for a curve that is not an estimate, and all points weigh alike."""
    ms = al.averaging_factors(N_REC, "octave", FS) if taus is None else np.round(np.asarray(taus) * FS).astype(int)
    t = ms / FS
    av = np.array([avar(v) for v in t])
    a = np.full(t.size, alpha)
    adev = np.sqrt(av)
    return al.AllanResult(taus=t, adev=adev, avar=av, m=ms, n_clusters=N_REC // ms, n_terms=N_REC + 1 - 2 * ms,
                          edf=np.full(t.size, EXACT_EDF), alpha=a, ci_low=adev, ci_high=adev,
                          book_delta=al.book_relative_error(N_REC, ms), fs=FS, n_samples=N_REC,
                          overlapping=True, confidence=0.683, unit="rad/s")


def fit_quiet(result, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", al.FitWarning)
        return al.fit_noise_terms(result, *args, **kw)


TAU0 = 1.0 / FS
EXACT_CASES = {
    # term: (true value SI, avar(tau) from the reference, noise exponent alpha)
    "Q": (2e-6, lambda t: eq_1_2(psd_white_angle(2e-6, TAU0), t, f_max=0.5 / TAU0), 2),   # tau = m tau0, m <= 256
    "N": (1e-5, lambda t: eq_1_2(psd_white(1e-5), t), 0),
    "B": (3e-6, lambda t: eq_1_2(psd_flicker(3e-6), t), -1),
    "K": (4e-7, lambda t: eq_1_2(psd_rrw(4e-7), t), -2),
    "R": (2e-8, lambda t: 0.5 * (2e-8 * t) ** 2, -2),   # eq. 1-1: cluster means of R t differ by R tau
}


@pytest.mark.parametrize("term", sorted(EXACT_CASES))
def test_fit_returns_the_parameter_of_an_exact_curve(term):
    """One term's exact Allan curve (eq. 1-2 by quadrature, accurate to 1e-7), fitted with that term
    alone over every octave tau: the value equals the parameter to 1e-6 (the reference's accuracy
    halves in the square root; the Gauss-Newton solver stops at 1e-10 relative steps). A wrong
    conversion factor c in C = c p^2 (e.g. K^2/2 for K^2/3) moves p by sqrt(c_true/c_wrong)."""
    value, avar, alpha = EXACT_CASES[term]
    taus = 2.0 ** np.arange(9) * TAU0 if term == "Q" else None   # the discrete-angle PSD: pi f_max tau = m pi/2
    fit = fit_quiet(exact_result(avar, alpha, taus), (term,))
    assert fit[term].active
    assert fit[term].value_si == pytest.approx(value, rel=1e-6, abs=0)


def test_fit_separates_n_b_k_on_their_exact_sum():
    """The exact curve of N + B + K together (sum of the three PSDs in eq. 1-2), fitted with the
    default five terms: N, B, K come back to 1e-5 (the solver now balances three coefficients whose
    columns overlap) and Q, R are dropped."""
    N, B, K = 1e-5, 3e-6, 4e-7

    def S(f):
        return psd_white(N)(f) + psd_flicker(B)(f) + psd_rrw(K)(f)

    res = exact_result(lambda t: eq_1_2(S, t), 0)
    fit = fit_quiet(res)
    assert fit["N"].value_si == pytest.approx(N, rel=1e-5, abs=0)
    assert fit["B"].value_si == pytest.approx(B, rel=1e-5, abs=0)
    assert fit["K"].value_si == pytest.approx(K, rel=1e-5, abs=0)
    for k in "QR":
        assert not fit[k].active and k in fit.dropped


def test_fit_returns_markov_sigma_and_tc_of_an_exact_curve():
    """The exact Markov curve (PSD of sigma^2 e^{-|t|/Tc} through eq. 1-2) over octave taus from Tc/200
    to 2600 Tc: sigma and Tc to 1e-3 (Nelder-Mead stops at 1e-4 in ln Tc; sigma's conversion
    C = 2 sigma^2 Tc then holds to a few 1e-4). The conversion slip 2 Tc -> 1.5 Tc moves sigma by 15 %."""
    sigma, tc = 5e-5, 2.0
    res = exact_result(lambda t: eq_1_2(psd_markov(sigma, tc), t), 0)
    fit = fit_quiet(res, (), markov=True)
    assert fit.markov_tc == pytest.approx(tc, rel=1e-3, abs=0)
    assert fit["markov"].value_si == pytest.approx(sigma, rel=1e-3, abs=0)


# ----------------------------------------------------------------------------- the fit on simulated records
def book_delta(n, m):
    """The book's relative error of the Allan deviation with n samples and m per cluster (§1.2.3)."""
    return 1.0 / math.sqrt(2.0 * (n / m - 1.0))


def best_delta(res, sel=None):
    """Smallest book delta among the points a fit uses (m >= 2 samples per cluster, >= 100 clusters)."""
    sel = np.ones(res.taus.size, bool) if sel is None else sel
    ok = sel & (res.m >= 2) & (res.n_clusters >= 100)
    return min(book_delta(res.n_samples, int(m)) for m in res.m[ok])


@pytest.mark.parametrize("term", ["Q", "N", "K"])
def test_fit_recovers_a_single_term_within_four_book_deltas(term):
    """A record of one term alone (2^18 samples at 100 Hz for Q and N, 2^20 for K), fitted with that
    term over every octave tau: its value is within 4 delta_best of the truth (module docstring).
    delta_best is 0.2 % (Q, N: m = 2 of 2^18) and 0.1 % (K: m = 2 of 2^20). The records are exact
    in distribution: white angle noise of std Q has Allan variance exactly 3 Q^2/tau^2 at tau = m/fs,
    white rate exactly N^2/tau, and the random-walk rate is integrated exactly over each sample
    (allan_noise.rrw_mean_rates), so no model error is added. The conversion slip K^2/2 for K^2/3
    moves K by 18 %, 45 times the tolerance."""
    rng = np.random.default_rng({"Q": 21, "N": 22, "K": 23}[term])
    truth = {"Q": 2e-6, "N": 1e-5, "K": 1e-6}[term]
    if term == "K":
        rate = rrw_mean_rates(rng, 2**20, FS, truth)
    elif term == "N":
        rate = truth * math.sqrt(FS) * rng.standard_normal(2**18)         # white rate, N^2 = PSD
    else:
        rate = np.diff(truth * rng.standard_normal(2**18 + 1)) * FS      # white angle of std Q
    res = al.allan_deviation(rate, FS, unit="rad/s")
    tol = 4 * best_delta(res)
    fit = fit_quiet(res, (term,))
    assert fit[term].value_si == pytest.approx(truth, rel=tol, abs=0)


def test_fit_recovers_bias_instability_within_derived_tolerance():
    """Flicker rate alone (spectral synthesis of S = B^2/(2 pi f) up to the Nyquist frequency
    f0 = 50 Hz, 2^22 samples at 100 Hz, 11.7 h), fitted with B alone over tau 2.56 s .. T/64 = 655 s,
    where the curve is flat at 0.664 B. Tolerance, fixed from the set-up:
      statistics: 4 delta_best, delta at m = 256 of 2^22 (16384 clusters) = 0.55 % -> 2.2 %;
      the cut-off f0: eq. 1-6's bracket is int_0^x sin^4 u / u^3 du = ln 2 - int_x^inf sin^4 u / u^3 du,
        short of ln 2 by at most int_x^inf u^-3 du = 1/(2 x^2); x = pi f0 tau >= 402 -> 4.5e-6 relative;
      the record's lowest frequency 1/T: the missing power below it adds at most
        4 int_0^{1/T} S(f) (pi f tau)^2 df = pi B^2 tau^2/T^2, relative pi^2 tau^2/(2 ln2 T^2) = 0.17 %
        at T/64, 0.09 % in B;
      point samples: the estimator sums samples of the band-limited record, whose cluster response
        exceeds the continuous one by the factor (y / sin y)^2, y = pi f d <= pi/2 (d = 1/fs), and
        (y / sin y)^2 - 1 <= 0.595 y^2 there; with the kernel 4 sin^4(pi f tau)/(pi f tau)^2 <=
        4 min((pi f tau)^2, (pi f tau)^-2) this adds at most 0.595 (ln x + 1/4) / (ln 2 m^2) = 8e-5 at m = 256.
    Total 2.3 %. The conversion slip 0.5 for 2 ln2/pi = 0.441 moves B by -6.1 %."""
    rng = np.random.default_rng(24)
    B, n = 3e-6, 2**22
    res = al.allan_deviation(flicker(B, FS / 2, n, FS, rng), FS, unit="rad/s")
    lo, hi = 2.56, n / FS / 64
    sel = (res.taus >= lo - 1e-9) & (res.taus <= hi + 1e-9)
    x_min = math.pi * (FS / 2) * lo
    m_min = lo * FS
    tol = (4 * best_delta(res, sel) + 0.5 / (2 * x_min**2 * math.log(2))
           + 0.5 * math.pi**2 / (2 * math.log(2) * 64**2) + 0.5 * 0.595 * (math.log(x_min) + 0.25) / (math.log(2) * m_min**2))
    fit = fit_quiet(res, ("B",), tau_range=(lo, hi))
    assert fit.tau_range == pytest.approx((lo, hi), rel=1e-9, abs=0)
    assert fit["B"].value_si == pytest.approx(B, rel=tol, abs=0)


def test_fit_recovers_a_ramp_within_derived_tolerance():
    """A rate ramp R t with white rate noise N below it, fitted with R alone over the octave taus
    164-655 s (2^18 samples at 100 Hz). The ramp is deterministic: its second differences are
    R tau^2 exactly, so each point is avar_R (1 + 2 e_bar/c + mean(e^2)/c^2) with c = R tau^2 and e the
    noise's second differences (std sqrt(2) N sqrt(tau)). With D = R^2 tau^3/(2 N^2) >= 2e7 there, the
    noise term is <= 1/D and the cross term <= 4 * 2/sqrt(D) (4 sigma, no credit for averaging), so
    |ln(avar_i/avar_R)| <= eps = 0.18 % at every point.

    The fit is linear in the points' ln(avar) with weights w_i summing to one (read off the fit itself
    by perturbing each point). It also treats every point as a chi-square estimate and subtracts the
    small-EDF bias b_i = psi(nu_i/2) - ln(nu_i/2) from ln(avar_i) (fit_noise_terms docstring); on a
    deterministic ramp that correction is itself an error, predicted here as -sum w_i b_i. So
    ln(C_fit/C) = -sum w_i b_i within sum |w_i| eps, and R (= sqrt(2 C)) follows with half of each."""
    rng = np.random.default_rng(25)
    n, R, N = 2**18, 3e-5, 1e-5
    t = (np.arange(n) + 0.5) / FS
    res = al.allan_deviation(R * t + N * math.sqrt(FS) * rng.standard_normal(n), FS, unit="rad/s")
    lo, hi = 163.84, 655.36
    sel = np.flatnonzero((res.taus >= lo - 1e-9) & (res.taus <= hi + 1e-9))
    assert sel.size == 3
    D = R**2 * res.taus[sel] ** 3 / (2 * N**2)
    eps = float(np.max(1 / D + 8 / np.sqrt(D)))
    fit = fit_quiet(res, ("R",), tau_range=(lo, hi))
    c0 = fit.coefficients["R"]
    w = []
    for i in sel:  # w_i = d ln C / d ln avar_i
        av = res.avar.copy()
        av[i] *= math.exp(1e-6)
        pert = fit_quiet(dataclasses.replace(res, avar=av, adev=np.sqrt(av)), ("R",), tau_range=(lo, hi))
        w.append(math.log(pert.coefficients["R"] / c0) / 1e-6)
    w = np.array(w)
    assert w.sum() == pytest.approx(1.0, abs=1e-3)
    half = res.edf[sel] / 2
    shift = -float(w @ (digamma(half) - np.log(half)))
    assert math.log(fit["R"].value_si / R) == pytest.approx(0.5 * shift, abs=0.5 * np.abs(w).sum() * eps)


def _markov_h(x):
    """d ln g(tau/Tc) / d ln Tc = -x g'(x)/g(x) for g(x) = 1 - (3 - 4 e^-x + e^-2x)/(2x) (IEEE 952 form)."""
    e1, e2 = math.exp(-x), math.exp(-2 * x)
    g = 1 - (3 - 4 * e1 + e2) / (2 * x)
    dg = (3 - 4 * e1 + e2) / (2 * x * x) - (4 * e1 - 2 * e2) / (2 * x)
    return -x * dg / g


def test_fit_recovers_markov_sigma_and_tc_within_derived_tolerance():
    """A first-order Markov rate alone (sigma = 1e-4 rad/s, Tc = 1 s; exact discretisation,
    allan_noise.markov_mean_rates; 2^21 samples at 100 Hz, 5.8 h = 2e4 Tc), fitted with the Markov term
    over every octave tau. Two free parameters (ln C = ln 2 sigma^2 Tc, ln Tc): linearised, any two
    points i, j give an unbiased estimate, [1 h_i; 1 h_j] [d ln C, d ln Tc]' = [e_i, e_j]' with
    h = d ln g / d ln Tc and e the points' log errors (sd 2 delta); so d ln sigma = (d ln C - d ln Tc)/2
    = a_i e_i + a_j e_j has sd <= |a_i| 2 delta_i + |a_j| 2 delta_j whatever the correlation of the two.
    The fit (GLS, the best linear unbiased estimate) is no worse than the best pair: 4 times that
    bound, fixed before the fit, is the tolerance for sigma, and likewise for Tc. The conversion slip
    1.5 Tc for 2 Tc in C = 2 sigma^2 Tc moves sigma by +15 % and leaves Tc alone."""
    rng = np.random.default_rng(26)
    sigma, tc, n = 1e-4, 1.0, 2**21
    res = al.allan_deviation(markov_mean_rates(rng, n, FS, sigma, tc), FS, unit="rad/s")
    ok = [k for k in range(res.taus.size) if res.m[k] >= 2 and res.n_clusters[k] >= 100]
    best_s, best_t = math.inf, math.inf
    for i, j in itertools.combinations(ok, 2):
        hi_, hj = _markov_h(res.taus[i] / tc), _markov_h(res.taus[j] / tc)
        inv = np.linalg.inv(np.array([[1.0, hi_], [1.0, hj]]))          # [dlnC, dlnTc] = inv @ [e_i, e_j]
        a_sigma = 0.5 * (inv[0] - inv[1])
        s = 2 * np.array([book_delta(n, int(res.m[i])), book_delta(n, int(res.m[j]))])
        best_s = min(best_s, float(np.abs(a_sigma) @ s))
        best_t = min(best_t, float(np.abs(inv[1]) @ s))
    fit = fit_quiet(res, (), markov=True)
    assert fit.markov_tc == pytest.approx(tc, rel=4 * best_t, abs=0)
    assert fit["markov"].value_si == pytest.approx(sigma, rel=4 * best_s, abs=0)
