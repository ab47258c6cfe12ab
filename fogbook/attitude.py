"""Strapdown attitude algorithms and the rotation-vector (coning) algorithms of Book ch. 4.

Contents
--------
* §4.2 attitude updates: Euler-angle kinematics (:func:`euler_rates`,
  :func:`integrate_euler`), direction-cosine and quaternion updates driven by a
  rotation vector (:func:`dcm_update`, :func:`quat_update`, :func:`propagate_attitude`).
* §4.3 the Bortz rotation-vector equation and its truncations (:func:`bortz_rate`,
  :func:`integrate_bortz`).
* §4.4 rate-input rotation-vector algorithms from a polynomial fit of sampled rates
  (:func:`rotvec_from_rates`), §4.5 increment-input algorithms with coning-optimised or
  polynomial (Taylor) coefficients (:func:`rotvec_from_increments`,
  :func:`coning_coefficients`), §4.7 improved forms that also use the previous cycle's
  samples (``previous=True``), §4.8 quaternion 4th-order Runge-Kutta (:func:`quat_rk4`).
* §4.6/§4.9 error analysis under exact classic coning (:func:`coning_drift`,
  :func:`residual_drift_series`, :func:`compensation_limit`).

Sample layouts (the sampling period ``T`` is the gyro output interval)
----------------------------------------------------------------------
*Increment input, n samples*: the update interval is ``h = n T``; the update uses the
``n`` increments ``dθ_1..dθ_n`` of its own interval, and with ``previous=True`` also the
``n`` increments of the previous update interval.

*Rate input, n samples*: the ``n`` rate samples sit at ``t_k + j h/(n-1)``,
``j = 0..n-1`` — both ends of the update interval, so consecutive updates share the end
sample and ``h = (n-1) T`` (2-sample: ``h = T``; 3-sample: ``h = 2 T``). With
``previous=True`` the ``n-1`` samples of the previous interval are added (2-sample
improved: 3 samples at ``t_k - T, t_k, t_k + T``; 3-sample improved: 5 samples over
``[t_k - 2T, t_k + 2T]``).

*RK4*: one step of ``h = 2 T`` uses the rate samples at ``t_k``, ``t_k + T``, ``t_k + 2 T``.

Derivation of the polynomial algorithms
---------------------------------------
The rotation vector over one update is approximated (Bortz equation truncated at the
second term, with ``phi ≈ θ(t) = ∫_{t_k}^{t} ω``) by::

    phi = Δθ + 1/2 ∫_{t_k}^{t_k+h} θ(t) × ω(t) dt

The rates (or the cumulative angle through the increments) are fitted exactly by a
polynomial; with Lagrange bases every coefficient is an exact rational number
(``fractions.Fraction``): ``phi = Σ w_j s_j + Σ_{i<j} K_ij s_i × s_j`` (``s`` the samples;
rate samples carry extra factors ``h`` and ``h^2``).

Coning-optimised coefficients
-----------------------------
Under classic coning (half-angle ``α``, cone rate ``Ω``) the z component of
``dθ_i × dθ_j`` depends only on the separation ``m = j - i``:
``4 sin^2 α sin^2(x/2) sin(m x)`` with ``x = Ω T``, while the exact coning term of an
interval of ``N`` sub-intervals is, for small ``α``, ``α^2/2 (N x - sin N x)``. Writing the
correction as ``Σ_i k_i dθ_i × dθ_N`` (the "cross-product with the last sample" form) the
``N - 1`` coefficients are fixed by cancelling the ``x^3 .. x^{2N-1}`` terms of
``8 sin^2(x/2) Σ_m k_{N-m} sin(m x) - (N x - sin N x)``; the first surviving power gives
the residual drift ``∝ α^2 Ω (Ω h)^{2N}``. :func:`coning_coefficients` solves this system
in exact arithmetic.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from math import factorial
from typing import Callable, Sequence

import numpy as np

from . import rotation as rot
from .exact_motion import coning_dtheta, coning_rate, coning_rotvec
from .validate import as_array, as_vectors, check_choice, check_finite, check_int, check_positive

__all__ = [
    "KINDS",
    "ALGORITHMS",
    "AlgorithmSpec",
    "ResidualSeries",
    "coning_coefficients",
    "cross_coefficients",
    "rate_coefficients",
    "rotvec_from_increments",
    "rotvec_from_rates",
    "quat_rk4",
    "quat_cumprod",
    "propagate_attitude",
    "quat_update",
    "dcm_update",
    "euler_rate_matrix",
    "euler_rates",
    "integrate_euler",
    "bortz_rate",
    "integrate_bortz",
    "algorithm_spec",
    "run_algorithm",
    "simulated_drift",
    "SAMPLE_TYPES",
    "coning_drift",
    "coning_drifts",
    "residual_drift_series",
    "compensation_limit",
    "small_angle_drift",
    "drift_floor",
]

KINDS = ("optimal", "taylor")
BORTZ_ORDERS = ("full", "third", "second", "first")
DRIFT_METRICS = ("attitude", "coning")
SAMPLE_TYPES = ("instantaneous", "mean")   # what a rate-input algorithm is fed (run_algorithm)

# ============================================================================ exact polynomial helpers
Poly = list  # ascending coefficients, Fractions


def _pmul(a: Poly, b: Poly) -> Poly:
    out = [Fraction(0)] * (len(a) + len(b) - 1)
    for i, ai in enumerate(a):
        for j, bj in enumerate(b):
            out[i + j] += ai * bj
    return out


def _padd(a: Poly, b: Poly, sb: Fraction = Fraction(1)) -> Poly:
    n = max(len(a), len(b))
    a = a + [Fraction(0)] * (n - len(a))
    b = b + [Fraction(0)] * (n - len(b))
    return [x + sb * y for x, y in zip(a, b)]


def _pint(a: Poly) -> Poly:
    """Antiderivative vanishing at 0."""
    return [Fraction(0)] + [c / (k + 1) for k, c in enumerate(a)]


def _pder(a: Poly) -> Poly:
    return [c * k for k, c in enumerate(a)][1:] or [Fraction(0)]


def _peval(a: Poly, t: Fraction) -> Fraction:
    return sum((c * t**k for k, c in enumerate(a)), Fraction(0))


def _lagrange(nodes: Sequence[Fraction], j: int) -> Poly:
    out: Poly = [Fraction(1)]
    for k, tk in enumerate(nodes):
        if k != j:
            out = _pmul(out, [-tk / (nodes[j] - tk), 1 / (nodes[j] - tk)])
    return out


def _cross_from_bases(theta: list[Poly], rate: list[Poly]) -> list[list[Fraction]]:
    """K_ij = 1/2 ∫_0^1 (θ_i ω_j - θ_j ω_i) dt for i < j (upper triangle)."""
    m = len(theta)
    K = [[Fraction(0)] * m for _ in range(m)]
    for i in range(m):
        for j in range(i + 1, m):
            integrand = _padd(_pmul(theta[i], rate[j]), _pmul(theta[j], rate[i]), Fraction(-1))
            K[i][j] = _peval(_pint(integrand), Fraction(1)) / 2
    return K


@dataclass(frozen=True)
class _Scheme:
    """One rotation-vector update as weights on its samples.

    ``phi = scale1 Σ w_j s_j + scale2 Σ_{i<j} K_ij s_i × s_j`` where ``s`` are the
    samples (increments: scale1 = scale2 = 1; rates: scale1 = h, scale2 = h^2).
    ``offsets`` are sample times (rates) or sub-interval starts (increments) in units
    of the sampling period relative to the update start; ``span`` = h / T.
    """

    input: str
    offsets: tuple
    w: tuple
    K: tuple
    span: int


@lru_cache(maxsize=None)
def _rate_scheme(n: int, previous: bool) -> _Scheme:
    """Polynomial rate-input scheme: n samples at j/(n-1) (units of h), plus n-1 previous."""
    p = n - 1 if previous else 0
    nodes = [Fraction(j - p, n - 1) for j in range(n + p)]
    basis = [_lagrange(nodes, j) for j in range(len(nodes))]
    theta = [_pint(b) for b in basis]
    w = tuple(_peval(th, Fraction(1)) for th in theta)
    K = _cross_from_bases(theta, basis)
    return _Scheme("rate", tuple(j - p for j in range(n + p)), w, tuple(map(tuple, K)), n - 1)


@lru_cache(maxsize=None)
def _taylor_increment_scheme(n: int, previous: bool) -> _Scheme:
    """Polynomial increment-input scheme: cumulative angle fitted through the sub-interval ends."""
    p = n if previous else 0
    bounds = [Fraction(k - p, n) for k in range(n + p + 1)]
    ell = [_lagrange(bounds, k) for k in range(len(bounds))]
    m = n + p
    # P(t) = Σ_k C_k ℓ_k(t), C_k = Σ_{j<k} dθ_j  ->  coefficient of dθ_j is Σ_{k>j} ℓ_k
    M = []
    for j in range(m):
        acc: Poly = [Fraction(0)]
        for k in range(j + 1, m + 1):
            acc = _padd(acc, ell[k])
        M.append(acc)
    theta = [_padd(Mj, [_peval(Mj, Fraction(0))], Fraction(-1)) for Mj in M]
    rate = [_pder(Mj) for Mj in M]
    w = tuple(_peval(th, Fraction(1)) for th in theta)
    K = _cross_from_bases(theta, rate)
    return _Scheme("increment", tuple(j - p for j in range(m)), w, tuple(map(tuple, K)), n)


def _sin_series(m: int, order: int) -> list[Fraction]:
    """Coefficients of x^0..x^order of sin(m x)."""
    out = [Fraction(0)] * (order + 1)
    for r in range(0, order // 2 + 1):
        k = 2 * r + 1
        if k <= order:
            out[k] = Fraction((-1) ** r * m**k, factorial(k))
    return out


def _one_minus_cos_series(order: int) -> list[Fraction]:
    """Coefficients of 8 sin^2(x/2) = 4 (1 - cos x)."""
    out = [Fraction(0)] * (order + 1)
    for q in range(1, order // 2 + 1):
        out[2 * q] = Fraction(4 * (-1) ** (q + 1), factorial(2 * q))
    return out


def _series_mul(a: list[Fraction], b: list[Fraction], order: int) -> list[Fraction]:
    out = [Fraction(0)] * (order + 1)
    for i, ai in enumerate(a):
        if ai:
            for j in range(0, order + 1 - i):
                out[i + j] += ai * b[j]
    return out


def _solve_fraction(A: list[list[Fraction]], b: list[Fraction]) -> list[Fraction]:
    """Gauss-Jordan elimination in exact arithmetic."""
    n = len(b)
    M = [row[:] + [bi] for row, bi in zip(A, b)]
    for c in range(n):
        piv = next(r for r in range(c, n) if M[r][c] != 0)
        M[c], M[piv] = M[piv], M[c]
        M[c] = [v / M[c][c] for v in M[c]]
        for r in range(n):
            if r != c and M[r][c] != 0:
                f = M[r][c]
                M[r] = [v - f * u for v, u in zip(M[r], M[c])]
    return [M[r][n] for r in range(n)]


def _increment_pair_series(sep: int, order: int) -> list[Fraction]:
    """Series of 8 sin^2(x/2) sin(sep x): coning z-response of dθ_i × dθ_{i+sep} per α^2/2."""
    return _series_mul(_one_minus_cos_series(order), _sin_series(sep, order), order)


def _required_series(span: int, order: int) -> list[Fraction]:
    """Series of span x - sin(span x): exact coning term per α^2/2 (small α)."""
    out = [-c for c in _sin_series(span, order)]
    out[1] += span
    return out


@lru_cache(maxsize=None)
def _optimal_coefficients(n: int, previous: bool) -> tuple[Fraction, ...]:
    """k_i for Σ k_i dθ_i × dθ_last over the n (and n previous) samples; cancels x^3..x^(2q+1)."""
    q = (2 * n - 1) if previous else (n - 1)  # number of unknowns = distinct separations
    order = 2 * q + 1
    seps = list(range(q, 0, -1))  # sample i (0-based) is separated from the last by q - i
    cols = [_increment_pair_series(s, order) for s in seps]
    req = _required_series(n, order)
    A = [[cols[c][2 * r + 3] for c in range(q)] for r in range(q)]
    b = [req[2 * r + 3] for r in range(q)]
    return tuple(_solve_fraction(A, b))


@lru_cache(maxsize=None)
def _optimal_increment_scheme(n: int, previous: bool) -> _Scheme:
    p = n if previous else 0
    m = n + p
    k = _optimal_coefficients(n, previous)
    K = [[Fraction(0)] * m for _ in range(m)]
    for i, ki in enumerate(k):
        K[i][m - 1] = ki
    w = tuple(Fraction(0) if j < p else Fraction(1) for j in range(m))
    return _Scheme("increment", tuple(j - p for j in range(m)), w, tuple(map(tuple, K)), n)


def _increment_scheme(n: int, kind: str, previous: bool) -> _Scheme:
    if n == 1 and not previous:
        return _Scheme("increment", (0,), (Fraction(1),), ((Fraction(0),),), 1)
    return _optimal_increment_scheme(n, previous) if kind == "optimal" else _taylor_increment_scheme(n, previous)


# ============================================================================ public coefficient API
def coning_coefficients(n: int, kind: str = "optimal", previous: bool = False) -> list[Fraction]:
    """Coning-compensation coefficients of the n-sample increment algorithm, exact (Book §4.5).

    Returned in the "cross-product with the last sample" form::

        phi = Δθ + Σ_i k_i dθ_i × dθ_last,    i over all earlier samples

    (``n - 1`` coefficients; with ``previous=True`` the ``n`` increments of the previous
    interval come first, giving ``2n - 1`` coefficients). ``kind="optimal"`` solves the
    linear system that cancels the lowest coning-drift orders (Miller/Ignagni; 2-sample
    2/3; 3-sample 9/20, 27/20; 4-sample 54/105, 92/105, 214/105; one-plus-previous 1/12).
    ``kind="taylor"`` returns the coning-equivalent coefficients of the polynomial
    (Taylor) algorithm: its cross terms summed per sample separation (the polynomial
    algorithm itself has cross terms between all pairs; see :func:`cross_coefficients`).
    For n = 3 the polynomial algorithm is ``33/80 dθ1×dθ3 + 57/80 dθ2×(dθ3 - dθ1)`` and
    the optimal one ``9/20 dθ1×dθ3 + 27/40 dθ2×(dθ3 - dθ1)`` (Ignagni's form).
    :func:`rotvec_from_increments` runs the optimal algorithms in the last-sample form
    itself (``9/20 dθ1×dθ3 + 27/20 dθ2×dθ3``); the two forms give the same response to
    classic coning (pairs with equal separation contribute equally) and differ only
    for other motions.

    Raises ``ValueError`` for ``n < 1`` or an unknown ``kind``.

    Parameters
    ----------
    n : int
        Samples per update, >= 1.
    kind : {"optimal", "taylor"}
        Coning-optimised or polynomial-fit coefficients.
    previous : bool
        Also use the previous interval's samples.

    Returns
    -------
    list of fractions.Fraction
        The coefficients k_i.

    Raises
    ------
    ValueError
        For ``n < 1`` or an unknown ``kind``.
    """
    n = check_int(n, "n", minimum=1)
    check_choice(kind, "kind", KINDS)
    scheme = _increment_scheme(n, kind, bool(previous))
    m = len(scheme.offsets)
    by_sep = [Fraction(0)] * m
    for i in range(m):
        for j in range(i + 1, m):
            by_sep[j - i] += scheme.K[i][j]
    return [by_sep[m - 1 - i] for i in range(m - 1)]


def cross_coefficients(n: int, kind: str = "optimal", previous: bool = False) -> dict[tuple[int, int], Fraction]:
    """Nonzero cross-term coefficients ``{(i, j): K_ij}`` of the increment algorithm actually run.

    ``phi = Σ_j w_j dθ_j + Σ_{i<j} K_ij dθ_i × dθ_j`` with samples numbered 1..n (and, with
    ``previous=True``, the previous interval's samples numbered -n+1..0).

    Parameters
    ----------
    n : int
        Samples per update, >= 1.
    kind : {"optimal", "taylor"}
        Coning-optimised or polynomial-fit coefficients.
    previous : bool
        Also use the previous interval's samples.

    Returns
    -------
    dict of (int, int) to fractions.Fraction
        K_ij by sample pair.
    """
    n = check_int(n, "n", minimum=1)
    check_choice(kind, "kind", KINDS)
    scheme = _increment_scheme(n, kind, bool(previous))
    first = 1 - (len(scheme.offsets) - n)
    m = len(scheme.offsets)
    return {(i + first, j + first): scheme.K[i][j] for i in range(m) for j in range(i + 1, m) if scheme.K[i][j]}


def rate_coefficients(n: int, previous: bool = False) -> tuple[list[Fraction], dict[tuple[int, int], Fraction]]:
    """Weights of the rate-input polynomial algorithm (Book §4.4, §4.7).

    ``phi = h Σ_j w_j ω_j + h^2 Σ_{i<j} K_ij ω_i × ω_j`` with samples numbered 0..n-1 at
    ``t_k + j h/(n-1)`` (previous-interval samples get negative numbers). The 2-sample
    algorithm is ``h (ω0 + ω1)/2 + h^2/12 ω0 × ω1``.

    Parameters
    ----------
    n : int
        Rate samples per update, >= 2.
    previous : bool
        Also fit the previous interval's samples.

    Returns
    -------
    w : list of fractions.Fraction
        The first-order weights.
    K : dict of (int, int) to fractions.Fraction
        The cross-term coefficients.
    """
    n = check_int(n, "n", minimum=2)
    scheme = _rate_scheme(n, bool(previous))
    m = len(scheme.offsets)
    first = scheme.offsets[0]
    K = {(i + first, j + first): scheme.K[i][j] for i in range(m) for j in range(i + 1, m) if scheme.K[i][j]}
    return list(scheme.w), K


# ============================================================================ applying schemes
def _scheme_arrays(scheme: _Scheme) -> tuple[np.ndarray, np.ndarray]:
    return (np.array([float(v) for v in scheme.w]),
            np.array([[float(v) for v in row] for row in scheme.K]))


def _apply(samples: np.ndarray, w: np.ndarray, K: np.ndarray, scale1, scale2) -> np.ndarray:
    """phi = scale1 Σ w_j s_j + scale2 Σ K_ij s_i × s_j for samples (..., m, 3)."""
    first = np.einsum("j,...jk->...k", w, samples)
    weighted = np.einsum("ij,...jk->...ik", K, samples)  # Σ_j K_ij s_j
    second = np.sum(np.cross(samples, weighted), axis=-2)
    return np.asarray(scale1)[..., None] * first + np.asarray(scale2)[..., None] * second


def _stack_previous(groups: np.ndarray) -> np.ndarray:
    """(..., m, n, 3) -> (..., m-1, 2n, 3): each update's previous group followed by its own."""
    return np.concatenate([groups[..., :-1, :, :], groups[..., 1:, :, :]], axis=-2)


def rotvec_from_increments(dtheta, n_samples: int, kind: str = "optimal", previous: bool = False) -> np.ndarray:
    """Rotation vectors from gyro angular increments, n-sample algorithm (Book §4.5, §4.7).

    Parameters
    ----------
    dtheta : (..., m * n_samples, 3) array
        Consecutive angular increments (rad), grouped into m updates of ``n_samples``;
        leading axes (independent runs) are carried through.
    n_samples : int
        Samples per update (>= 1). 1 without ``previous`` is ``phi = Δθ`` (no coning
        correction).
    kind : {"optimal", "taylor"}
        Coning-optimised or polynomial-fit coefficients (:func:`coning_coefficients`).
    previous : bool
        Also use the previous update interval's ``n_samples`` increments ("improved"
        algorithm; with ``n_samples=1`` the classic one-plus-previous
        ``phi = Δθ + 1/12 dθ_prev × dθ``). The first update has no previous interval and
        uses the basic algorithm of the same kind.

    Returns
    -------
    phi : (..., m, 3) rotation vectors of the m update intervals (body frame at each update start).

    Raises
    ------
    ValueError
        If ``dtheta`` has fewer than ``n_samples`` samples or a length that is not a multiple of it.
    """
    n = check_int(n_samples, "n_samples", minimum=1)
    check_choice(kind, "kind", KINDS)
    d = as_array(dtheta, "dtheta", shape=(None, 3))  # at least 2-D
    N = d.shape[-2]
    if N < n:
        raise ValueError(f"dtheta needs at least {n} samples, got {N}")
    if N % n:
        raise ValueError(f"dtheta length {N} is not a multiple of n_samples={n}")
    groups = d.reshape(d.shape[:-2] + (N // n, n, 3))
    basic = _scheme_arrays(_increment_scheme(n, kind, False))
    phi = _apply(groups, *basic, 1.0, 1.0)
    if previous and groups.shape[-3] > 1:
        phi[..., 1:, :] = _apply(_stack_previous(groups), *_scheme_arrays(_increment_scheme(n, kind, True)), 1.0, 1.0)
    return phi


def rotvec_from_rates(omega, dt: float, n_samples: int = 2, previous: bool = False) -> np.ndarray:
    """Rotation vectors from sampled angular rates, polynomial-fit algorithm (Book §4.4, §4.7).

    Parameters
    ----------
    omega : (N, 3) array
        Body rates (rad/s) sampled at ``t_0 + k dt``. Update j uses the samples
        ``j (n-1) .. j (n-1) + n-1`` (both ends of its interval, shared with the
        neighbours), so ``h = (n-1) dt`` and ``N - 1`` must be a multiple of ``n - 1``.
    dt : float
        Sampling period (s), > 0.
    n_samples : int
        Rate samples per update (>= 2); the book uses 2 and 3.
    previous : bool
        Improved algorithm: fit the polynomial through the previous interval's samples as
        well (degree ``2n - 2``) and integrate over the current interval only. The first
        update uses the basic algorithm.

    Returns
    -------
    phi : (m, 3) with ``m = (N - 1) / (n - 1)``.

    Notes
    -----
    The first-order part is the exact integral of the fitted polynomial: the trapezoidal
    rule for n = 2, Simpson's rule for n = 3. Fed instantaneous samples of a rotating rate
    vector (coning), the trapezoid shortens the x-y angle by ``(x/2) cot(x/2)``,
    ``x = Ω dt``, which costs a total-attitude drift of ``-α² Ω x²/12`` — as large as the
    uncompensated coning drift, although the cross product cancels the coning term itself.

    Raises
    ------
    ValueError
        If ``omega`` does not have 1 + m (n - 1) samples.
    """
    n = check_int(n_samples, "n_samples", minimum=2)
    dt = check_positive(dt, "dt")
    w = as_array(omega, "omega", ndim=2, shape=(None, 3), min_len=n)
    if (w.shape[0] - 1) % (n - 1):
        raise ValueError(f"omega needs 1 + m*{n - 1} samples for n_samples={n}, got {w.shape[0]}")
    h = (n - 1) * dt
    m = (w.shape[0] - 1) // (n - 1)
    idx = np.arange(m)[:, None] * (n - 1) + np.arange(n)[None, :]
    phi = _apply(w[idx], *_scheme_arrays(_rate_scheme(n, False)), h, h * h)
    if previous and m > 1:
        idx_p = np.arange(1, m)[:, None] * (n - 1) + np.arange(-(n - 1), n)[None, :]
        phi[1:] = _apply(w[idx_p], *_scheme_arrays(_rate_scheme(n, True)), h, h * h)
    return phi


# ============================================================================ quaternion RK4 (§4.8)
def _rk4_step(w0: np.ndarray, w1: np.ndarray, w2: np.ndarray, h) -> np.ndarray:
    """RK4 step of dq/dt = 1/2 q ⊗ ω from q = 1 with rates at 0, h/2, h; shape (..., 4)."""
    one = np.zeros(w0.shape[:-1] + (4,))
    one[..., 0] = 1.0
    h = np.asarray(h, dtype=float)[..., None]

    def f(q, w):
        return 0.5 * rot.quat_multiply(q, np.concatenate([np.zeros(w.shape[:-1] + (1,)), w], axis=-1))

    k1 = f(one, w0)
    k2 = f(one + 0.5 * h * k1, w1)
    k3 = f(one + 0.5 * h * k2, w1)
    k4 = f(one + h * k3, w2)
    return one + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def quat_rk4(q0, omega, dt: float, normalize: bool = True) -> np.ndarray:
    """Quaternion 4th-order Runge-Kutta from sampled rates (Book §4.8.1).

    ``dq/dt = 1/2 q ⊗ [0, ω]``; each step of ``h = 2 dt`` uses the rate samples at its
    start, middle and end (``omega`` has ``2m + 1`` rows). RK4 is linear in q, so
    ``q_{k+1} = q_k ⊗ P_k`` with ``P_k`` the step from the identity. With ``normalize`` the
    quaternion is renormalised after every step.

    Returns (m + 1, 4) quaternions at ``t_0, t_0 + h, ...``.

    Parameters
    ----------
    q0 : (4,) array_like
        Initial quaternion.
    omega : (2m+1, 3) array_like
        Body rates (rad/s) every ``dt``.
    dt : float
        Sampling period (s).
    normalize : bool
        Renormalise after every step.

    Returns
    -------
    numpy.ndarray
        (m + 1, 4) quaternions.

    Raises
    ------
    ValueError
        If ``omega`` does not have an odd number of samples.
    """
    q0 = rot.check_unit_quaternion(as_array(q0, "q0", ndim=1, shape=(4,)), "q0")
    dt = check_positive(dt, "dt")
    w = as_array(omega, "omega", ndim=2, shape=(None, 3), min_len=3)
    if w.shape[0] % 2 != 1:
        raise ValueError(f"omega needs an odd number (2m+1) of samples for RK4, got {w.shape[0]}")
    P = _rk4_step(w[0:-1:2], w[1::2], w[2::2], 2 * dt)
    if normalize:
        P = P / np.linalg.norm(P, axis=-1, keepdims=True)
        return quat_cumprod(P, q0)
    return quat_cumprod(P, q0, normalize=False)


# ============================================================================ §4.2 updates
def _qmul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product without validation (inner loops of :func:`quat_cumprod`)."""
    p0, p1, p2, p3 = np.moveaxis(p, -1, 0)
    q0, q1, q2, q3 = np.moveaxis(q, -1, 0)
    return np.stack([p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
                     p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
                     p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
                     p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0], axis=-1)


def _prefix_products(dq: np.ndarray) -> np.ndarray:
    """P_k = dq_0 ⊗ ... ⊗ dq_k by blocks: sequential inside blocks (vectorised across them),
    then the block totals recursively, then one product per sample."""
    m = dq.shape[0]
    if m <= 64:
        out = dq.copy()
        for k in range(1, m):
            out[k] = _qmul(out[k - 1], out[k])
        return out
    B = int(np.ceil(np.sqrt(m)))
    nb = -(-m // B)
    pad = np.zeros((nb * B - m, 4))
    pad[:, 0] = 1.0
    blocks = np.concatenate([dq, pad]).reshape(nb, B, 4)
    for k in range(1, B):
        blocks[:, k] = _qmul(blocks[:, k - 1], blocks[:, k])
    carry = _prefix_products(blocks[:, -1])  # totals up to the end of each block
    blocks[1:] = _qmul(carry[:-1, None, :], blocks[1:])
    return blocks.reshape(-1, 4)[:m]


def quat_cumprod(dq, q0=None, normalize: bool = True) -> np.ndarray:
    """Sequential products ``q_{k+1} = q_k ⊗ dq_k`` for all k, vectorised.

    Returns (m + 1, 4) starting with ``q0`` (identity if None). The prefix products are
    formed in blocks of about sqrt(m) (sequential inside a block, vectorised across
    blocks, block totals handled recursively), so there is no Python loop over samples;
    the association order differs from the plain loop only at rounding level.

    Parameters
    ----------
    dq : (m, 4) array_like
        The update quaternions.
    q0 : (4,) array_like, optional
        The start (identity if None).
    normalize : bool
        Normalise the products.

    Returns
    -------
    numpy.ndarray
        (m + 1, 4) q_0 .. q_m.
    """
    dq = as_array(dq, "dq", ndim=2, shape=(None, 4))
    start = np.array([1.0, 0.0, 0.0, 0.0]) if q0 is None else as_array(q0, "q0", ndim=1, shape=(4,))
    out = np.concatenate([start[None, :], _qmul(start, _prefix_products(dq))], axis=0)
    if normalize:
        out = out / np.linalg.norm(out, axis=-1, keepdims=True)
    return out


def propagate_attitude(q0, phi) -> np.ndarray:
    """Attitude sequence from update rotation vectors: ``q_{k+1} = q_k ⊗ q(phi_k)`` (Book §4.3).

    Parameters
    ----------
    q0 : (4,) array_like
        Initial quaternion.
    phi : (m, 3) array_like
        Rotation vectors of the updates (rad).

    Returns
    -------
    numpy.ndarray
        (m + 1, 4) quaternions.
    """
    phi = as_array(phi, "phi", ndim=2, shape=(None, 3))
    return quat_cumprod(rot.quat_from_rotvec(phi), q0)


def quat_update(q, phi) -> np.ndarray:
    """One quaternion update ``q ⊗ q(phi)`` (Book §4.2), normalised; broadcasts.

    Parameters
    ----------
    q : (..., 4) array_like
        Quaternions.
    phi : (..., 3) array_like
        Rotation vectors (rad).

    Returns
    -------
    numpy.ndarray
        (..., 4) updated quaternions.
    """
    q = as_array(q, "q", shape=(4,))
    return rot.quat_normalize(rot.quat_multiply(q, rot.quat_from_rotvec(as_array(phi, "phi", shape=(3,)))))


def dcm_update(C, phi) -> np.ndarray:
    """One direction-cosine update ``C_{k+1} = C_k · exp([phi×])`` (Book §4.2; Rodrigues form).

    ``exp([phi×]) = I + sin|phi|/|phi| [phi×] + (1 - cos|phi|)/|phi|^2 [phi×]^2``; broadcasts.

    Parameters
    ----------
    C : (..., 3, 3) array_like
        Direction cosine matrices.
    phi : (..., 3) array_like
        Rotation vectors (rad).

    Returns
    -------
    numpy.ndarray
        (..., 3, 3) C_{k+1}.
    """
    C = as_array(C, "C", shape=(3, 3))
    return C @ rot.dcm_from_rotvec(as_array(phi, "phi", shape=(3,)))


def euler_rate_matrix(euler) -> np.ndarray:
    """Matrix E with ``ω_nb^b = E(θ, γ) [dθ/dt, dγ/dt, dψ/dt]`` for ``C_bn = C_z(ψ) C_x(θ) C_y(γ)``.

    From ``C_bn^T dC_bn/dt = [ω×]``: ``ω = C_y(γ)^T C_x(θ)^T e_z dψ/dt + C_y(γ)^T e_x dθ/dt
    + e_y dγ/dt``, i.e. columns ``[cos γ, 0, sin γ]``, ``[0, 1, 0]``,
    ``[-sin γ cos θ, sin θ, cos γ cos θ]``. Singular at ``θ = ±90°``. Shape (..., 3, 3).

    Parameters
    ----------
    euler : (..., 3) array_like
        [pitch, roll, yaw] (rad).

    Returns
    -------
    numpy.ndarray
        (..., 3, 3) E.
    """
    e = as_array(euler, "euler", shape=(3,))
    th, ga = e[..., 0], e[..., 1]
    z, o = np.zeros_like(th), np.ones_like(th)
    col_pitch = np.stack([np.cos(ga), z, np.sin(ga)], axis=-1)
    col_roll = np.stack([z, o, z], axis=-1)
    col_yaw = np.stack([-np.sin(ga) * np.cos(th), np.sin(th), np.cos(ga) * np.cos(th)], axis=-1)
    return np.stack([col_pitch, col_roll, col_yaw], axis=-1)


def euler_rates(euler, omega_b) -> np.ndarray:
    """Euler-angle rates ``[dθ, dγ, dψ]/dt`` from the body rate ``ω_nb^b`` (Book §4.2).

    Parameters
    ----------
    euler : (..., 3) array_like
        [pitch, roll, yaw] (rad).
    omega_b : (..., 3) array_like
        Body rate (rad/s).

    Returns
    -------
    numpy.ndarray
        (..., 3) Euler-angle rates (rad/s).

    Raises
    ------
    ValueError
        Within 1e-9 of the pitch singularity (θ = ±90°).
    """
    E = euler_rate_matrix(euler)
    w = as_vectors(omega_b, "omega_b")
    th = as_array(euler, "euler", shape=(3,))[..., 0]
    if np.any(np.abs(np.cos(th)) < 1e-9):
        raise ValueError("euler pitch is at ±90°: Euler-angle kinematics are singular there")
    return np.linalg.solve(E, w[..., None])[..., 0]


def integrate_euler(euler0, omega, dt: float, mid: str = "sample") -> np.ndarray:
    """Integrate the Euler-angle equations with RK4 from rates sampled every ``dt`` (Book §4.2).

    ``mid="sample"``: like :func:`quat_rk4`, each step of ``2 dt`` takes its mid-step rate
    from the middle sample (``omega`` has ``2m + 1`` rows; returns (m + 1, 3) angles at
    ``0, 2 dt, ...``). ``mid="linear"``: steps of ``dt`` with the mid-step rate the mean of
    the two end samples (returns (N, 3)); that average shortens a rotating rate vector by
    ``cos(Ω dt / 2)`` and behaves like trapezoidal integration.

    Parameters
    ----------
    euler0 : (3,) array_like
        Initial [pitch, roll, yaw] (rad).
    omega : (N, 3) array_like
        Body rates (rad/s) every ``dt``.
    dt : float
        Sampling period (s).
    mid : {"sample", "linear"}
        Where the mid-step rate comes from (see above).

    Returns
    -------
    numpy.ndarray
        Euler angles, (m + 1, 3) or (N, 3).

    Raises
    ------
    ValueError
        If ``mid="sample"`` and ``omega`` does not have an odd number of samples.
    """
    dt = check_positive(dt, "dt")
    check_choice(mid, "mid", ("sample", "linear"))
    w = as_array(omega, "omega", ndim=2, shape=(None, 3), min_len=3 if mid == "sample" else 2)
    if mid == "sample":
        if w.shape[0] % 2 != 1:
            raise ValueError(f"omega needs an odd number (2m+1) of samples for mid='sample', got {w.shape[0]}")
        starts, mids, ends, h = w[0:-1:2], w[1::2], w[2::2], 2 * dt
    else:
        starts, ends, h = w[:-1], w[1:], dt
        mids = 0.5 * (starts + ends)
    e = np.array(as_array(euler0, "euler0", ndim=1, shape=(3,)))
    out = np.empty((starts.shape[0] + 1, 3))
    out[0] = e
    for k in range(starts.shape[0]):
        k1 = euler_rates(e, starts[k])
        k2 = euler_rates(e + 0.5 * h * k1, mids[k])
        k3 = euler_rates(e + 0.5 * h * k2, mids[k])
        k4 = euler_rates(e + h * k3, ends[k])
        e = e + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[k + 1] = e
    return out


# ============================================================================ §4.3 Bortz equation
def bortz_rate(phi, omega, order: str = "full") -> np.ndarray:
    """Bortz rotation-vector equation and its truncations (Book §4.3).

    ``dphi/dt = ω + 1/2 phi × ω + 1/|phi|^2 (1 - |phi| sin|phi| / (2 (1 - cos|phi|))) phi × (phi × ω)``

    ``order``: "full" (exact), "third" (last coefficient replaced by its limit 1/12),
    "second" (``ω + 1/2 phi × ω``, the form behind all coning algorithms) or "first"
    (``ω``: no non-commutativity at all). Broadcasts over (..., 3).

    Parameters
    ----------
    phi : (..., 3) array_like
        Rotation vector (rad).
    omega : (..., 3) array_like
        Body rate (rad/s).
    order : {"full", "third", "second", "first"}
        Which form.

    Returns
    -------
    numpy.ndarray
        (..., 3) dphi/dt.
    """
    check_choice(order, "order", BORTZ_ORDERS)
    phi = as_vectors(phi, "phi")
    w = as_vectors(omega, "omega")
    out = w + (0.0 if order == "first" else 0.5 * np.cross(phi, w))
    if order in ("full", "third"):
        a2 = np.sum(phi * phi, axis=-1)
        if order == "third":
            coef = np.full_like(a2, 1.0 / 12.0)
        else:
            a = np.sqrt(a2)
            small = a2 < 1e-4
            safe = np.where(small, 1.0, a)
            exact = (1.0 - safe * np.sin(safe) / (2.0 * (1.0 - np.cos(safe)))) / safe**2
            coef = np.where(small, 1.0 / 12.0 + a2 / 720.0, exact)
        out = out + coef[..., None] * np.cross(phi, np.cross(phi, w))
    return out


def integrate_bortz(omega_fn: Callable[[np.ndarray], np.ndarray], t0: float, t1: float,
                    steps: int = 64, order: str = "full") -> np.ndarray:
    """Rotation vector over ``[t0, t1]`` by RK4 integration of :func:`bortz_rate` from phi = 0.

    ``omega_fn(t)`` returns the body rate (3,) at time ``t``. With ``order="full"`` and
    enough steps this converges to the exact rotation vector; the truncations show
    what each neglected term costs.

    Parameters
    ----------
    omega_fn : callable
        t -> body rate (3,) (rad/s).
    t0, t1 : float
        The interval (s), t1 > t0.
    steps : int
        RK4 steps.
    order : {"full", "third", "second", "first"}
        Form of :func:`bortz_rate`.

    Returns
    -------
    numpy.ndarray
        (3,) rotation vector over the interval.

    Raises
    ------
    ValueError
        If t1 <= t0.
    """
    check_choice(order, "order", BORTZ_ORDERS)
    steps = check_int(steps, "steps", minimum=1)
    t0 = float(as_array(t0, "t0", ndim=0))
    t1 = float(as_array(t1, "t1", ndim=0))
    if not t1 > t0:
        raise ValueError(f"t1 must be > t0, got t0={t0}, t1={t1}")
    h = (t1 - t0) / steps

    def f(p, tt):
        return bortz_rate(p, check_finite(np.asarray(omega_fn(tt), dtype=float), "omega_fn(t)"), order)

    phi = np.zeros(3)
    for k in range(steps):
        t = t0 + k * h
        k1 = f(phi, t)
        k2 = f(phi + 0.5 * h * k1, t + 0.5 * h)
        k3 = f(phi + 0.5 * h * k2, t + 0.5 * h)
        k4 = f(phi + h * k3, t + h)
        phi = phi + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return phi


# ============================================================================ algorithm registry
@dataclass(frozen=True)
class AlgorithmSpec:
    """A named attitude algorithm for the coning studies.

    Attributes
    ----------
    name : str
        Its name in :data:`ALGORITHMS`.
    label : str
        Its label in figures.
    input : {"increment", "rate", "rk4"}
        What it integrates.
    n_samples : int
        Samples per update.
    kind : {"taylor", "optimal"}
        Coefficient family.
    previous : bool
        Whether it uses the previous interval's samples.
    """

    name: str
    label: str
    input: str
    n_samples: int
    kind: str = "taylor"
    previous: bool = False

    @property
    def span(self) -> int:
        """Update interval / sampling period."""
        if self.input == "increment":
            return self.n_samples
        return 2 if self.input == "rk4" else self.n_samples - 1


ALGORITHMS: dict[str, AlgorithmSpec] = {s.name: s for s in (
    AlgorithmSpec("inc-1", "1-sample increment (no coning term)", "increment", 1, "optimal"),
    AlgorithmSpec("inc-1+prev", "1-sample + previous (1/12)", "increment", 1, "optimal", True),
    AlgorithmSpec("inc-2-opt", "2-sample increment, optimal (=Taylor)", "increment", 2, "optimal"),
    AlgorithmSpec("inc-3-opt", "3-sample increment, optimal", "increment", 3, "optimal"),
    AlgorithmSpec("inc-4-opt", "4-sample increment, optimal", "increment", 4, "optimal"),
    AlgorithmSpec("inc-3-taylor", "3-sample increment, Taylor", "increment", 3, "taylor"),
    AlgorithmSpec("inc-4-taylor", "4-sample increment, Taylor", "increment", 4, "taylor"),
    AlgorithmSpec("inc-2-opt+prev", "2-sample increment + previous, optimal", "increment", 2, "optimal", True),
    AlgorithmSpec("rate-2", "2-sample rate", "rate", 2),
    AlgorithmSpec("rate-3", "3-sample rate", "rate", 3),
    AlgorithmSpec("rate-2+prev", "2-sample rate, improved", "rate", 2, previous=True),
    AlgorithmSpec("rate-3+prev", "3-sample rate, improved", "rate", 3, previous=True),
    AlgorithmSpec("rk4", "quaternion RK4 (rates)", "rk4", 3),
)}


def algorithm_spec(name: str) -> AlgorithmSpec:
    """Look up an algorithm by name.

    Parameters
    ----------
    name : str
        A name of :data:`ALGORITHMS`.

    Returns
    -------
    AlgorithmSpec
        The algorithm.

    Raises
    ------
    TypeError
        If ``name`` is not a string.
    ValueError
        For an unknown name (the message lists the known ones).
    """
    if not isinstance(name, str):
        raise TypeError(f"algorithm must be a name (str), got {type(name).__name__}")
    check_choice(name, "algorithm", tuple(ALGORITHMS))
    return ALGORITHMS[name]


def _scheme_of(spec: AlgorithmSpec) -> _Scheme | None:
    if spec.input == "increment":
        return _increment_scheme(spec.n_samples, spec.kind, spec.previous)
    if spec.input == "rate":
        return _rate_scheme(spec.n_samples, spec.previous)
    return None


def run_algorithm(name: str, motion, dt: float, n_updates: int, q0=None, *, samples: str = "instantaneous") -> np.ndarray:
    """Run a named algorithm on exact samples of ``motion`` (a ConingMotion) for ``n_updates``.

    Sampling period ``dt``; returns the (n_updates + 1, 4) attitude quaternions at the update
    times ``k * span * dt`` starting from ``q0`` (default: the exact attitude at t = 0).

    ``samples`` says what a rate-input algorithm (rate-n, RK4) is fed (Book §4.4 assumes
    instantaneous rates): ``"instantaneous"`` gives it omega(k dt); ``"mean"`` gives it the
    mean rate over each sample interval, dtheta_k / dt with dtheta_k over [(k-1) dt, k dt] (the
    sample type of a FOG, whose output is accumulated angle), read as if it were omega(k dt).
    Increment-input algorithms always get the exact increments.

    Parameters
    ----------
    name : str
        An algorithm of :data:`ALGORITHMS`.
    motion : fogbook.exact_motion.ConingMotion
        The exact coning motion.
    dt : float
        Sampling period (s).
    n_updates : int
        Updates to run.
    q0 : (4,) array_like, optional
        Start attitude (default the exact one at t = 0).
    samples : {"instantaneous", "mean"}
        What a rate-input algorithm is fed (see above).

    Returns
    -------
    numpy.ndarray
        (n_updates + 1, 4) quaternions.
    """
    spec = algorithm_spec(name)
    dt = check_positive(dt, "dt")
    n_updates = check_int(n_updates, "n_updates", minimum=1)
    check_choice(samples, "samples", SAMPLE_TYPES)
    q0 = motion.q_ib(0.0) if q0 is None else q0
    if spec.input == "increment":
        phi = rotvec_from_increments(motion.increments(dt, n_updates * spec.n_samples), spec.n_samples,
                                     spec.kind, spec.previous)
        return propagate_attitude(q0, phi)
    n_rates = n_updates * spec.span + 1
    if samples == "instantaneous":
        omega = motion.rates(dt, n_rates)
    else:
        # mean rate of the interval ending at each sample time k dt, k = 0..n_rates-1
        omega = motion.increments(dt, n_rates, t0=-dt) / dt
    if spec.input == "rate":
        return propagate_attitude(q0, rotvec_from_rates(omega, dt, spec.n_samples, spec.previous))
    return quat_rk4(q0, omega, dt)


def simulated_drift(name: str, motion, dt: float, n_updates: int, *, samples: str = "instantaneous") -> float:
    """Attitude drift (rad/s) of ``name`` under ``motion`` by brute force (Book §4.6 simulation).

    Runs :func:`run_algorithm` for ``n_updates``, takes the cone-axis (z) component of the attitude
    error rotation vector q_alg ⊗ q_true* at each update time, and fits a secular slope plus the
    first two harmonics of the cone rate by least squares; returns the slope. Independent of the
    one-update closed form of :func:`coning_drift`, which it checks. ``samples`` as in
    :func:`run_algorithm` (``"mean"``: a FOG's mean-rate samples fed to a rate-input algorithm).

    Parameters
    ----------
    name : str
        An algorithm of :data:`ALGORITHMS`.
    motion : fogbook.exact_motion.ConingMotion
        The exact coning motion.
    dt : float
        Sampling period (s).
    n_updates : int
        Updates to run.
    samples : {"instantaneous", "mean"}
        What a rate-input algorithm is fed (see above).

    Returns
    -------
    float
        The secular drift (rad/s).
    """
    spec = algorithm_spec(name)
    q = run_algorithm(name, motion, dt, n_updates, samples=samples)
    t = np.arange(1, n_updates + 1) * spec.span * dt
    err = rot.rotvec_from_quat(rot.quat_multiply(q, rot.quat_conjugate(motion.q_ib(np.r_[0.0, t]))))[1:, 2]
    wt = motion.cone_rate * t
    X = np.column_stack([np.ones_like(t), t, np.cos(wt), np.sin(wt), np.cos(2 * wt), np.sin(2 * wt)])
    return float(np.linalg.lstsq(X, err, rcond=None)[0][1])


# ============================================================================ coning error analysis
def _one_update(spec: AlgorithmSpec, alpha, Omega, T) -> tuple[np.ndarray, np.ndarray]:
    """(phi_alg, Δθ_alg) of the update starting at t = 0 under coning; broadcast (..., 3).

    The first-order part Δθ_alg is the algorithm's own angle estimate (the ``w`` sum for
    the rotation-vector schemes, Simpson's rule for RK4).
    """
    h = spec.span * T
    if spec.input == "rk4":
        w0, w1, w2 = (coning_rate(alpha, Omega, c * T) for c in (0.0, 1.0, 2.0))
        P = _rk4_step(w0, w1, w2, h)
        P = P / np.linalg.norm(P, axis=-1, keepdims=True)
        P = np.where(P[..., :1] < 0, -P, P)
        phi = _rotvec_unchecked(P)
        return phi, (np.asarray(h)[..., None] / 6.0) * (w0 + 4 * w1 + w2)
    scheme = _scheme_of(spec)
    w, K = _scheme_arrays(scheme)
    off = np.array(scheme.offsets, dtype=float)
    Tb = np.asarray(T, dtype=float)[..., None]
    if scheme.input == "increment":
        samples = coning_dtheta(np.asarray(alpha)[..., None], np.asarray(Omega)[..., None], off * Tb, (off + 1) * Tb)
        s1, s2 = 1.0, 1.0
    else:
        samples = coning_rate(np.asarray(alpha)[..., None], np.asarray(Omega)[..., None], off * Tb)
        s1, s2 = h, np.asarray(h) ** 2
    phi = _apply(samples, w, K, s1, s2)
    first = np.asarray(s1)[..., None] * np.einsum("j,...jk->...k", w, samples)
    return phi, first


def _rotvec_unchecked(q: np.ndarray) -> np.ndarray:
    s = np.linalg.norm(q[..., 1:], axis=-1)
    ang = 2.0 * np.arctan2(s, q[..., 0])
    safe = np.where(s > 0, s, 1.0)
    return q[..., 1:] * np.where(s > 0, ang / safe, 2.0)[..., None]


def _half_angle_pair(q: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sin, cos) of the half rotation angle of ``q`` signed by ``axis`` (no sign flip of q)."""
    sgn = np.where(np.sum(q[..., 1:] * axis, axis=-1) < 0, -1.0, 1.0)
    return sgn * np.linalg.norm(q[..., 1:], axis=-1), q[..., 0]


def _drift_of_update(spec: AlgorithmSpec, phi_a, first, alpha, Omega, T, metric: str) -> np.ndarray:
    """Drift rate (rad/s) under ``metric`` of one update (phi_a, Δθ_alg) of :func:`_one_update`."""
    h = spec.span * T
    if metric == "coning":
        exact = coning_rotvec(alpha, Omega, 0.0, h) - coning_dtheta(alpha, Omega, 0.0, h)
        return ((phi_a - first) - exact)[..., 2] / h
    # attitude metric: the error after k updates is r_k (g_e^-k g_a^k) r_k* with
    # g = q(phi) ⊗ r_1, r_1 the rotation Ω h about z; g_e rotates exactly Ω h about n_e.
    half = 0.5 * np.asarray(Omega) * h
    r1 = np.stack([np.cos(half), np.zeros_like(half), np.zeros_like(half), np.sin(half)], axis=-1)
    g_a = rot.quat_multiply(rot.quat_from_rotvec(phi_a), r1)
    a = np.asarray(alpha)
    n_e = np.stack([np.zeros_like(a), np.sin(a), np.cos(a)], axis=-1)  # inertial z in body axes at t=0
    g_e = np.concatenate([np.cos(half)[..., None], np.sin(half)[..., None] * n_e], axis=-1)
    # q and -q are the same rotation: take the sign of g_a closest to g_e, so that the
    # half-angle difference below is small and never wraps
    g_a = np.where(np.sum(g_a * g_e, axis=-1, keepdims=True) < 0, -g_a, g_a)
    sa, ca = _half_angle_pair(g_a, n_e)
    se, ce = np.sin(half), np.cos(half)
    return 2.0 * np.arctan2(sa * ce - ca * se, ca * ce + sa * se) / h


def coning_drift(algorithms, half_angle, cone_rate, dt, metric: str = "attitude",
                 compensate: bool = True) -> np.ndarray:
    """Drift rate (rad/s) of attitude algorithms under exact classic coning (Book §4.6, §4.9).

    Parameters
    ----------
    algorithms : str or sequence of str
        Names from :data:`ALGORITHMS`.
    half_angle, cone_rate, dt : float or array_like
        Half-cone angle (rad), cone rate ``Ω = 2π Ψ`` (rad/s) and gyro sampling period
        ``T`` (s); broadcast together to the grid shape S.
    metric : {"attitude", "coning"}
        "attitude": secular growth rate of the total attitude error against the exact
        quaternion — exact, no small-angle approximation: classic coning is invariant
        under a time shift plus a rotation about the cone axis, so after k updates
        ``q_alg = q_0 ⊗ (q(phi_0) ⊗ r)^k ⊗ r_k*`` with r the rotation ``Ω h`` about z; the
        error grows at (angle of ``q(phi_0) ⊗ r`` - ``Ω h``)/h about the cone axis.
        "coning": error of the coning-correction term alone,
        ``[(phi - Δθ_alg) - (phi_exact - Δθ_exact)]_z / h`` (body z), ignoring errors of the
        algorithm's first-order angle Δθ_alg.
    compensate : bool
        False drops the cross-product terms (``phi = Δθ_alg``): the same algorithm without
        coning compensation.

    Returns
    -------
    drift : array of shape S (one name) or (n_algorithms,) + S; positive = over-rotation.
        Attitude-metric values below :func:`drift_floor` are rounding noise.
    """
    check_choice(metric, "metric", DRIFT_METRICS)
    return coning_drifts(algorithms, half_angle, cone_rate, dt, (metric,), compensate)[metric]


def coning_drifts(algorithms, half_angle, cone_rate, dt, metrics=DRIFT_METRICS,
                  compensate: bool = True) -> dict[str, np.ndarray]:
    """:func:`coning_drift` under several ``metrics`` at once; each algorithm's update is computed once for all.

    Parameters
    ----------
    algorithms : str or sequence of str
        Names from :data:`ALGORITHMS`.
    half_angle, cone_rate, dt : float or array_like
        Half-cone angle (rad), cone rate (rad/s) and gyro sampling period (s), as in :func:`coning_drift`.
    metrics : sequence of str
        Names of :data:`DRIFT_METRICS`.
    compensate : bool
        False drops the cross-product terms.

    Returns
    -------
    dict of str to numpy.ndarray
        ``{metric: drift}``, each exactly what :func:`coning_drift` returns for it.

    Raises
    ------
    ValueError
        For no metric, ``dt`` <= 0 or a half angle outside [0, pi/2].
    """
    metrics = tuple(metrics)
    if not metrics:
        raise ValueError("metrics must name at least one of " + ", ".join(DRIFT_METRICS))
    for m in metrics:
        check_choice(m, "metric", DRIFT_METRICS)
    names = [algorithms] if isinstance(algorithms, str) else list(algorithms)
    specs = [algorithm_spec(n) for n in names]
    alpha = as_array(half_angle, "half_angle")
    Omega = as_array(cone_rate, "cone_rate")
    T = as_array(dt, "dt")
    if np.any(T <= 0):
        raise ValueError("dt must be > 0")
    if np.any(alpha < 0) or np.any(alpha > np.pi / 2):
        raise ValueError("half_angle must be in [0, pi/2]")
    alpha, Omega, T = np.broadcast_arrays(alpha, Omega, T)
    rows: dict[str, list] = {m: [] for m in metrics}
    for spec in specs:
        phi_a, first = _one_update(spec, alpha, Omega, T)
        if not compensate:
            phi_a = first
        for m in metrics:
            rows[m].append(_drift_of_update(spec, phi_a, first, alpha, Omega, T, m))
    return {m: (r[0] if isinstance(algorithms, str) else np.stack(r)) for m, r in rows.items()}


def drift_floor(cone_rate) -> np.ndarray:
    """Rounding floor (rad/s) of the "attitude" metric of :func:`coning_drift`: ``16 eps |Ω|``.

    The per-update angle difference is formed from quaternion components of size
    ``sin(Ω h / 2)`` carrying double-precision rounding, so drifts below about this value
    (measured scatter 2-8 ``eps |Ω|``) are rounding noise, not algorithm error. The
    "coning" metric resolves far smaller values.

    Parameters
    ----------
    cone_rate : float or array_like
        Ω (rad/s).

    Returns
    -------
    numpy.ndarray
        The floor (rad/s).
    """
    return 16.0 * np.finfo(float).eps * np.abs(as_array(cone_rate, "cone_rate"))


@dataclass(frozen=True)
class ResidualSeries:
    """Leading small-angle residual drift ``coefficient * α^2 Ω (Ω h)^power`` (metric "coning").

    Attributes
    ----------
    name : str
        The algorithm.
    coefficient : fractions.Fraction
        The exact coefficient.
    power : int
        The power of Ω h.
    """

    name: str
    coefficient: Fraction
    power: int

    def __call__(self, half_angle, cone_rate, h):
        """Evaluate the leading term (rad/s) for update interval ``h``."""
        return float(self.coefficient) * np.asarray(half_angle) ** 2 * np.asarray(cone_rate) * \
            (np.asarray(cone_rate) * np.asarray(h)) ** self.power


def residual_drift_series(name: str, order: int = 21) -> ResidualSeries:
    """Closed-form leading residual coning drift of a rotation-vector algorithm, exact fraction.

    For small ``α`` the drift (metric "coning", sign: algorithm minus exact) per update is
    ``α^2/2 [S(x) - (H x - sin H x)] / h`` with ``x = Ω T``, ``H = h/T`` and ``S`` the
    algorithm's response (increments: ``Σ K_ij 8 sin^2(x/2) sin((j-i)x)``; rates:
    ``Σ K_ij 2 H^2 x^2 sin((j-i)x)``). The first non-vanishing series term, rewritten in
    ``Ω h``, is returned. Not available for RK4 (no cross-product form).

    Parameters
    ----------
    name : str
        An algorithm with a cross-product form.
    order : int
        Highest power of x searched.

    Returns
    -------
    ResidualSeries
        The leading term.

    Raises
    ------
    ValueError
        For RK4 (no cross-product form), or no residual up to ``order``.
    """
    spec = algorithm_spec(name)
    scheme = _scheme_of(spec)
    if scheme is None:
        raise ValueError(f"algorithm {name!r} has no cross-product form; use coning_drift")
    H = scheme.span
    supplied = [Fraction(0)] * (order + 1)
    m = len(scheme.offsets)
    for i in range(m):
        for j in range(i + 1, m):
            k = scheme.K[i][j]
            if not k:
                continue
            sep = scheme.offsets[j] - scheme.offsets[i]
            if scheme.input == "increment":
                term = _increment_pair_series(sep, order)
            else:
                term = [Fraction(0), Fraction(0)] + [2 * H * H * c for c in _sin_series(sep, order - 2)]
            supplied = [a + k * b for a, b in zip(supplied, term)]
    resid = [a - b for a, b in zip(supplied, _required_series(H, order))]
    p = next((i for i, c in enumerate(resid) if c != 0), None)
    if p is None:
        raise ValueError(f"no residual up to x^{order}; raise order")
    # drift = α^2/2 * c x^p / (H x / Ω) = α^2 Ω c/(2H) x^(p-1) = α^2 Ω c/(2 H^p) (Ω h)^(p-1)
    return ResidualSeries(name, resid[p] / (2 * Fraction(H) ** p), p - 1)


def small_angle_drift(name: str, cone_rate, dt) -> np.ndarray:
    """Closed-form coning drift per unit α^2 (rad/s per rad^2), leading order in α, exact in Ω T.

    ``[S(x) - (H x - sin H x)] Ω / (2 H x)`` with ``x = Ω T`` and ``S`` as in
    :func:`residual_drift_series`; multiply by ``α^2`` for the drift (metric "coning").
    Its series expansion in ``Ω h`` starts with :func:`residual_drift_series`.

    Parameters
    ----------
    name : str
        An algorithm with a cross-product form.
    cone_rate : float or array_like
        Ω (rad/s).
    dt : float or array_like
        Sampling period T (s), > 0.

    Returns
    -------
    numpy.ndarray
        Drift per unit α^2 (rad/s per rad^2).

    Raises
    ------
    ValueError
        For an algorithm without cross-product form, or ``dt`` <= 0.
    """
    spec = algorithm_spec(name)
    scheme = _scheme_of(spec)
    if scheme is None:
        raise ValueError(f"algorithm {name!r} has no cross-product form; use coning_drift")
    Om = as_array(cone_rate, "cone_rate")
    T = as_array(dt, "dt")
    if np.any(T <= 0):
        raise ValueError("dt must be > 0")
    x = Om * T
    H = scheme.span
    supplied = np.zeros(np.broadcast(x, T).shape)
    m = len(scheme.offsets)
    for i in range(m):
        for j in range(i + 1, m):
            k = float(scheme.K[i][j])
            sep = scheme.offsets[j] - scheme.offsets[i]
            pair = 8 * np.sin(x / 2) ** 2 if scheme.input == "increment" else 2 * H * H * x * x
            supplied = supplied + k * pair * np.sin(sep * x)
    return (supplied - (H * x - np.sin(H * x))) / (2 * H * T)


def compensation_limit(name: str, metric: str = "attitude", half_angle: float = 0.01,
                       threshold: float = 1.0, baseline: str = "self",
                       ratio_range: tuple[float, float] = (1.05, 100.0), points: int = 2000) -> float:
    """Smallest ``f/Ψ`` above which an algorithm's coning compensation works (Book §4.9).

    ``f = 1/T`` is the sampling frequency and ``Ψ = Ω/(2π)`` the coning frequency in Hz,
    so ``f/Ψ`` is the number of gyro samples per coning cycle. Criterion: compensation
    works when ``|drift(algorithm)| < threshold * |drift(baseline)|`` under ``metric``, with
    ``baseline="self"`` the same algorithm without its cross-product terms (same update
    interval) or ``baseline="inc-1"`` the uncompensated update at every sample
    (``phi = dθ``, h = T). ``threshold=1`` asks "does compensation help at all";
    ``threshold=0.5`` "does it remove at least half of the drift". Returns the lowest ratio
    in ``ratio_range`` from which this holds for all larger ratios (bisection-refined),
    ``ratio_range[0]`` if it holds throughout, ``inf`` if it fails at the top of the range.

    Parameters
    ----------
    name : str
        The algorithm.
    metric : {"attitude", "coning"}
        The drift metric.
    half_angle : float
        Half-cone angle (rad).
    threshold : float
        Fraction of the baseline's drift the algorithm must stay below.
    baseline : {"self", "inc-1"}
        What compensation is compared with (see above).
    ratio_range : (float, float)
        The f/Ψ searched, 1 < lo < hi.
    points : int
        Grid size before bisection.

    Returns
    -------
    float
        The limit f/Ψ.

    Raises
    ------
    ValueError
        For a bad ``ratio_range``.
    """
    spec = algorithm_spec(name)
    check_choice(metric, "metric", DRIFT_METRICS)
    check_choice(baseline, "baseline", ("self", "inc-1"))
    threshold = check_positive(threshold, "threshold")
    lo, hi = (float(v) for v in ratio_range)
    if not 1.0 < lo < hi:
        raise ValueError(f"ratio_range must satisfy 1 < lo < hi, got {ratio_range}")
    ratios = np.geomspace(lo, hi, check_int(points, "points", minimum=10))

    def works(r):
        Om = 2 * np.pi / np.asarray(r)  # T = 1 s: only f/Ψ matters
        with_ = coning_drift(spec.name, half_angle, Om, 1.0, metric)
        if baseline == "self":
            ref = coning_drift(spec.name, half_angle, Om, 1.0, metric, compensate=False)
        else:
            ref = coning_drift("inc-1", half_angle, Om, 1.0, metric)
        return np.abs(with_) < threshold * np.abs(ref)

    ok = works(ratios)
    if ok.all():
        return lo
    last_bad = np.nonzero(~ok)[0][-1]
    if last_bad == len(ratios) - 1:
        return float("inf")
    a, b = ratios[last_bad], ratios[last_bad + 1]
    for _ in range(50):
        mid = np.sqrt(a * b)
        a, b = (a, mid) if works(mid) else (mid, b)
    return float(b)
