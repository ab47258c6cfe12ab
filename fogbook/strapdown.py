"""Strapdown inertial navigation in the ENU frame: multi-rate attitude, velocity and position update
(Book §4.1 for how the errors arise; the attitude algorithms are those of §4.3–§4.7).

Each navigation cycle k (interval T = n_samples * dt) uses the n IMU sub-samples
dtheta_i, dv_i of that cycle:

* attitude::

      phi_k  = dtheta + coning term            (fogbook.attitude.rotvec_from_increments)
      zeta_k = w_in^n(mid) T,  w_in = w_ie + w_en
      q_bn(k) = q(zeta_k)* ⊗ q_bn(k-1) ⊗ q(phi_k)

* velocity (rotation and sculling compensation in the b(k-1) frame)::

      dV'    = dV + 1/2 dtheta x dV + 1/6 dtheta x (dtheta x dV)
               + sum_i k_i (dtheta_i x dV_n + dV_i x dtheta_n)
      dv_sf  = (I - 1/2 [zeta_k x]) C_bn(k-1) dV'
      v_k    = v_{k-1} + dv_sf + (g(mid) - (2 w_ie + w_en)(mid) x v(mid)) T

* position: L += vN/(R_M+h) T, lambda += vE/((R_N+h) cos L) T, h += vU T, all
  at the interval mid-point (mean of the two node values).

The frame-rate, gravity and Coriolis terms use interval mid-point values, so the
low-rate recursion is the implicit trapezoidal scheme (second order in T).

The third-order rotation term 1/6 dtheta x (dtheta x dV) is the next term of
int_0^T exp([alpha(t) x]) f dt for a steady turn (alpha = w t): without it a vehicle turning
steadily accumulates a velocity error (w T)^2/6 |dV| per cycle. A cross-check against an
independent INS library on a 30-min drive with steady turns at the default two-sample cycle put
the missing term at 0.155 m / 2.5e-4 m/s against exact truth, and about 90x less (1.7 mm) with it;
tests/test_strapdown.py measures, on repeated 180 deg turns at 100 Hz, 6.9e-5 m/s without the term
and 3.9e-7 m/s with it, and the order of convergence in T.

:func:`navigate_reference` is the same scheme as a plain per-cycle loop, written as the
equations above read; tests/test_strapdown.py holds the two equal: to 1e-12 relative with 1 s
blocks, 2e-11 with the default 60 s blocks, 2e-12 rad for an 8 g flight in one 60 s block (each
test states what it measured).

Multi-rate implementation. The attitude splits into a body part and a navigation-frame part:
over a block of ``block_time`` seconds starting at node k0, ``q_bn(k) = q(theta_k)* ⊗ X_k`` with
``X_k = q_bn(k0) ⊗ q(phi_{k0+1}) ⊗ ... ⊗ q(phi_k)`` (the body attitude relative to the frame
n(k0), frozen) and theta_k the rotation vector of ``q(zeta_{k0+1}) ⊗ ... ⊗ q(zeta_k)`` (how far
n(k) has turned from n(k0)). What depends only on the IMU data is computed with numpy over all
cycles or a whole block at once: the coning terms and ``q(phi)``, their running products in chunks
of 8 or 64 cycles (:func:`_chunked_prefix`, one pass over the data, then the chunk totals), and for
each block its sculling terms and the specific-force increments in n(k0). Only the coupled
velocity/position/frame recursion is iterated, block by block: inside a block the implicit
scheme is solved by fixed-point (Picard) iteration with vectorised cumulative sums
(:func:`_solve_block`). The first pass takes the frame terms of the block's constant start in
closed form (:func:`_start_terms`), the next ones in full at the iterate (:func:`_frame_terms`,
the frame rotation summed to third order by :func:`_frame_rotation`) while it moves by more than
1 mm/s (horizontal velocity) or 1e-9 rad (latitude) from the reference, and corrected linearly
(:func:`_linear_update`) after that. Within a pass the vertical velocity and height are solved together exactly for gravity
linear in height (the free-air coupling, :func:`_vertical_weights`) and then the east and north
velocities one after the other (Gauss-Seidel: each Coriolis term uses the components already
updated), so that the strongest couplings of a block do not slow the iteration; what is left
shrinks the change by about 1e-4 per pass, and a block typically takes three passes (five for an
8 g flight); a pass is added while the change (or the change the observed contraction predicts
for the next pass) exceeds 1e-9 m/s, 1e-12 rad, 1e-6 m, and a warning is raised if twelve do not
reach it. The iteration converges to the same implicit solution a per-cycle loop finds. The hot
path works on contiguous per-component arrays (x, y, z or q0..q3 each (..., m)) with explicit
component arithmetic, evaluates cos and sin of small angles by their series, and evaluates the
Earth model without the input checks of :mod:`fogbook.earth` (``pos0`` is validated once in
:func:`navigate`). Changing ``block_time`` from 1 s to 60 s changes the results by < 1e-6 arcsec
and < 1e-7 m (tests/test_strapdown.py).

Speed: ``benchmarks/bench_strapdown.py`` times :func:`navigate` against a peer library at equal
cycles; the figures are in the results file ``python benchmarks/run.py --only strapdown`` writes,
``benchmarks/results/strapdown.json`` (machine, date, repeats, medians, paired ratios).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from . import earth
from .attitude import KINDS, coning_coefficients, rotvec_from_increments
from .earth import POLE_MARGIN, check_angles_rad, check_enu_latitude
from .rotation import (
    euler_from_quat,
    quat_conjugate,
    quat_from_euler,
    quat_from_rotvec,
    quat_multiply,
    quat_rotate,
    rotvec_from_quat,
)
from .validate import as_array, check_choice, check_int, check_positive

__all__ = ["NavResult", "NavErrors", "navigate", "navigate_reference", "velocity_increment", "navigate_truth",
           "nav_errors", "position_error_m"]

_VERTICAL = ("free", "fixed")
_INPUTS = ("increment", "rate")
_MAX_ITER = 12
_REFRESH = (1e-3, 1e-9)   # full re-evaluation of the frame terms while horizontal v / lat move more (m/s, rad)
_TOL_V, _TOL_LL, _TOL_H = 1e-9, 1e-12, 1e-6   # Picard stop (m/s, rad, m); remaining error ~1e-3 of these


# ----------------------------------------------------------------------------
# results
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class NavResult:
    """Navigation solution at the m+1 cycle nodes (leading run axis for batch input).

    Attributes
    ----------
    t : (m+1,) node times (s).
    q_bn : (..., m+1, 4) attitude quaternions (body -> ENU).
    vel_n : (..., m+1, 3) ENU velocity (m/s).
    pos : (..., m+1, 3) [latitude rad, longitude rad, height m].
    n_samples : IMU samples per navigation cycle (node k is IMU node k * n_samples).
    """

    t: np.ndarray
    q_bn: np.ndarray
    vel_n: np.ndarray
    pos: np.ndarray
    n_samples: int

    @property
    def euler(self) -> np.ndarray:
        """(..., m+1, 3) Euler angles [pitch, roll, yaw] (rad)."""
        return euler_from_quat(self.q_bn)


@dataclass(frozen=True)
class NavErrors:
    """Navigation errors (computed minus true) at the nav nodes.

    Attributes
    ----------
    t : (m+1,) node times (s).
    att : (..., m+1, 3) attitude error phi (rad, ENU; C_bn_computed = (I - [phi x]) C_bn_true).
    vel : (..., m+1, 3) velocity error (m/s).
    pos : (..., m+1, 3) [dlat rad, dlon rad, dh m].
    pos_m : (..., m+1, 3) position error as east, north, up metres.
    """

    t: np.ndarray
    att: np.ndarray
    vel: np.ndarray
    pos: np.ndarray
    pos_m: np.ndarray


# ----------------------------------------------------------------------------
# quaternion helpers on component tuples (hot path: no validation, no stacking)
# ----------------------------------------------------------------------------
def _qmul(a, b):
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return (a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0)


def _unit(j: int) -> float:
    """Component j of the identity quaternion."""
    return 1.0 if j == 0 else 0.0


def _doubling(comp: list) -> list:
    """Inclusive prefix product along axis -2 of component arrays (..., L, n) (Hillis–Steele doubling).

    Works in place on the (copied) components; along axis -2 every slice is a whole contiguous row.
    """
    L = comp[0].shape[-2]
    shift = 1
    while shift < L:
        prod = _qmul([c[..., :-shift, :] for c in comp], [c[..., shift:, :] for c in comp])
        for c, p in zip(comp, prod):
            c[..., shift:, :] = p
        shift *= 2
    return comp


def _running(comp: list) -> list:
    """Inclusive prefix product along axis -2 of component arrays (..., L, n), one row after the other.

    L - 1 row products instead of the log2(L) whole-array passes of :func:`_doubling`: the cheaper
    choice when the rows are long enough (n in the thousands) for the per-call cost not to count.
    """
    for i in range(1, comp[0].shape[-2]):
        prod = _qmul([c[..., i - 1, :] for c in comp], [c[..., i, :] for c in comp])
        for c, p in zip(comp, prod):
            c[..., i, :] = p
    return comp


def _blocked_prefix_product(comp: list, block: int = 8) -> list:
    """Inclusive prefix product q_1 ⊗ ... ⊗ q_k of component arrays (..., m), in levels: a prefix product
    inside blocks of ``block`` entries, recursion on the block totals.

    The blocks are laid out as (..., block, nb) so that each step works on whole rows of nb block
    entries. Inside the blocks the product runs row after row (:func:`_running`, about one pass over
    the data) when there are many blocks, by doubling (:func:`_doubling`) when there are few; the
    block totals are combined by one more pass. Long inputs use blocks of 16.
    """
    m = comp[0].shape[-1]
    lead = comp[0].shape[:-1]
    if m <= 4 * block:
        return [c[..., 0] for c in _doubling([np.array(c[..., :, None]) for c in comp])]
    if m >= 16 * 2048:
        block = 16
    nb = -(-m // block)
    pad = nb * block - m
    if pad:
        comp = [np.concatenate([c, np.full(lead + (pad,), _unit(j))], axis=-1) for j, c in enumerate(comp)]
    inner = [np.ascontiguousarray(np.swapaxes(c.reshape(lead + (nb, block)), -1, -2)) for c in comp]
    inner = _running(inner) if nb >= 1024 else _doubling(inner)
    totals = _blocked_prefix_product([c[..., -1, :] for c in inner], block)    # running totals of the blocks
    prev = [np.concatenate([np.full(lead + (1,), _unit(j)), t[..., :-1]], axis=-1) for j, t in enumerate(totals)]
    out = _qmul([p[..., None, :] for p in prev], inner)
    return [np.swapaxes(o, -1, -2).reshape(lead + (nb * block,))[..., :m] for o in out]


def _chunked_prefix(phi, chunk: int) -> tuple:
    """The attitude increments q(phi_r) of all cycles and their running products, in chunks.

    Cycle r belongs to chunk i = r // chunk, at position j = r % chunk; the chunks are laid out as
    (..., chunk, nb) so that a step over j works on whole rows of nb chunk entries. Returns
    ``inner`` (4 components (..., chunk, nb)), inner[j, i] = q(phi_{i chunk}) ⊗ ... ⊗ q(phi_r),
    and ``before`` (4 components (..., nb)), the normalised product of all earlier chunks, so that
    the attitude after cycle r relative to the start is before[i] ⊗ inner[j, i]. Inside the chunks
    the product runs row after row when there are many chunks (about one pass over the data, each
    row's q(phi) formed just before it is used), by doubling (:func:`_doubling`) when there are few.
    """
    m = phi[0].shape[-1]
    lead = phi[0].shape[:-1]
    nb = -(-m // chunk)
    pad = nb * chunk - m
    rows = []
    for p in phi:
        if pad:       # zero rotation (identity) after the last cycle
            p = np.concatenate([p, np.zeros(lead + (pad,))], axis=-1)
        rows.append(np.ascontiguousarray(np.swapaxes(p.reshape(lead + (nb, chunk)), -1, -2)))
    if nb >= 1024:
        inner = [np.empty(lead + (chunk, nb)) for _ in range(4)]
        for j in range(chunk):
            q = _quat_from_rotvec([r[..., j, :] for r in rows])
            if j:
                q = _qmul([c[..., j - 1, :] for c in inner], q)
            for c, x in zip(inner, q):
                c[..., j, :] = x
    else:
        inner = _doubling(_quat_from_rotvec(rows))
    totals = _normalized(_blocked_prefix_product([c[..., -1, :] for c in inner]))
    before = [np.concatenate([np.full(lead + (1,), _unit(j)), t[..., :-1]], axis=-1) for j, t in enumerate(totals)]
    return inner, before


def _chunk_nodes(inner, before, H, r0: int, r1: int, chunk: int, first) -> list:
    """``first`` followed by H ⊗ before[i] ⊗ inner[j, i] for the cycles r0..r1-1 in order (components
    (..., r1 - r0 + 1)): with H = A* of the attitude A after cycle r0 - 1 (relative to the start) times
    the current attitude ``first``, the attitude at the block start and after each of its cycles."""
    i0, i1 = r0 // chunk, (r1 - 1) // chunk + 1
    Y = _qmul(H, [b[..., i0:i1] for b in before])
    X = _qmul([y[..., None, :] for y in Y], [c[..., :, i0:i1] for c in inner])
    lead = X[0].shape[:-2]
    out = []
    for f, x in zip(first, X):
        o = np.empty(lead + (r1 - r0 + 1,))
        o[..., :1] = f
        nodes = np.swapaxes(x, -1, -2).reshape(lead + (-1,))   # (a copy: the chunks back in cycle order)
        o[..., 1:] = nodes[..., r0 - i0 * chunk:r1 - i0 * chunk]
        out.append(o)
    return out


def _chunk_node(inner, before, r: int, chunk: int) -> list:
    """before[i] ⊗ inner[j, i] for the single cycle r (the attitude after it, relative to the start)."""
    i, j = r // chunk, r % chunk
    return _qmul([b[..., i:i + 1] for b in before], [c[..., j, i:i + 1] for c in inner])


def _normalized(q: list) -> list:
    """q / |q| for component arrays (the sum of squares in the order numpy's norm uses)."""
    norm = np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return [c / norm for c in q]


_SERIES_A2 = 1e-4     # |phi| below 0.01 rad: cos(|phi|/2) and sin(|phi|/2)/|phi| by their series


def _quat_from_rotvec(phi, inverse: bool = False) -> list:
    """Components of q(phi) = [cos(|phi|/2), sin(|phi|/2) phi/|phi|] from components (x, y, z) of phi
    (of its conjugate q(phi)* = q(-phi) when ``inverse``).

    When every |phi| < 0.01 rad (a navigation cycle's rotation, or a 60 s block's frame rotation) the two
    functions are evaluated by their series in u = |phi|^2/4 to u^3; the first omitted term is below
    u^4/8! < 1e-22, under the rounding of the trigonometric functions themselves.
    """
    a2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    if a2.size and np.max(a2) < _SERIES_A2:
        u = 0.25 * a2
        cos = 1.0 - u * (0.5 - u * (1.0 / 24.0 - u * (1.0 / 720.0)))
        half = (u * (1.0 / 12.0 - u * (1.0 / 240.0 - u * (1.0 / 10080.0))) - 0.5 if inverse else
                0.5 - u * (1.0 / 12.0 - u * (1.0 / 240.0 - u * (1.0 / 10080.0))))
        return [cos, half * phi[0], half * phi[1], half * phi[2]]
    a = np.sqrt(a2)
    small = a2 < 1e-8
    half = np.where(small, 0.5 - a2 / 48.0, np.sin(0.5 * a) / np.where(small, 1.0, a))
    if inverse:
        half = -half
    return [np.cos(0.5 * a), half * phi[0], half * phi[1], half * phi[2]]


def _rotate(q, v, out=None) -> tuple:
    """v' = q ⊗ v ⊗ q* for unit q: v + 2 q0 (u x v) + 2 u x (u x v) (components; into the rows of
    ``out`` when given)."""
    u = q[1:]
    t = [2.0 * c for c in _cross(u, v)]
    c2 = _cross(u, t)
    if out is None:
        return tuple(v[j] + q[0] * t[j] + c2[j] for j in range(3))
    for o, tj, vj, cj in zip(out, t, v, c2):
        np.multiply(q[0], tj, out=o)
        o += vj
        o += cj
    return tuple(out)


# ----------------------------------------------------------------------------
# high-rate part: coning and sculling over all cycles at once
# ----------------------------------------------------------------------------
def _weighted(k: np.ndarray, xs: list) -> list:
    """sum_i k_i x_i over the first k.size samples of ``xs`` (a list of component triples)."""
    out = [k[0] * c for c in xs[0]]
    for i in range(1, k.size):
        out = [o + k[i] * c for o, c in zip(out, xs[i])]
    return out


def _sample_sum(xs: list) -> list:
    """Component sums over the n <= 5 sub-samples ``xs`` (a list of component triples); for one
    sample the components themselves (no copy)."""
    if len(xs) == 1:
        return list(xs[0])
    out = [a + b for a, b in zip(xs[0], xs[1])]
    for x in xs[2:]:
        for o, c in zip(out, x):
            o += c
    return out


def _coefficients(n: int, kind: str, previous: bool) -> np.ndarray:
    return np.array([float(c) for c in coning_coefficients(n, kind=kind, previous=previous)])


def _samples(x, n: int) -> np.ndarray:
    """(..., N, 3) increments as a contiguous (..., n, 3, m) array: sample i of every cycle, component j."""
    lead, m = x.shape[:-2], x.shape[-2] // n
    return np.ascontiguousarray(np.moveaxis(x.reshape(lead + (m, n, 3)), -3, -1))


def _sculling(th: list, vv: list, k: np.ndarray) -> list:
    """The sculling dual of the coning term, (sum k_i dth_i) x dV_last + (sum k_i dV_i) x dth_last."""
    s1, s2 = _cross(_weighted(k, th), vv[-1]), _cross(_weighted(k, vv), th[-1])
    return [a + b for a, b in zip(s1, s2)]


def _cycle_increments(dtheta, dv, n, coning, previous, rotvec=True, velocity=True, th4=None):
    """Per-cycle rotation vector phi and compensated velocity increment dV' as component lists
    (three (..., m) arrays each; ``rotvec`` / ``velocity`` False skips one and returns None for it;
    ``th4`` is ``_samples(dtheta, n)`` when already formed).

    The coning term is fogbook.attitude's n-sample algorithm: for ``coning="optimal"`` its
    cross-with-last-sample form ``phi = dth + (sum k_i dth_i) x dth_n`` with
    :func:`fogbook.attitude.coning_coefficients` is evaluated here directly (the same
    algorithm as :func:`fogbook.attitude.rotvec_from_increments`, vectorised over runs);
    other kinds call ``rotvec_from_increments``. The sculling term uses the same
    coefficients in the coning/sculling-dual form (with the previous cycle's samples when
    ``previous``; the first cycle has none and uses the basic form).
    """
    lead = dv.shape[:-2]
    m = dv.shape[-2] // n
    # sample i of every cycle, component j: contiguous (..., m) arrays (one transposing copy; the
    # many products below then read a third of the memory strided views would)
    th4 = _samples(dtheta, n) if th4 is None else th4
    th = [tuple(th4[..., i, j, :] for j in range(3)) for i in range(n)]
    dth = _sample_sum(th)
    phi = dV = None
    if velocity:
        vv4 = _samples(dv, n)
        vv = [tuple(vv4[..., i, j, :] for j in range(3)) for i in range(n)]
        dvc = _sample_sum(vv)
        rot = _cross(dth, dvc)
        rot3 = _cross(dth, rot)
        dV = [dvc[j] + 0.5 * rot[j] + rot3[j] / 6.0 for j in range(3)]
        if n >= 2:
            scul = _sculling(th, vv, _coefficients(n, coning, False))
            for j in range(3):
                dV[j] += scul[j]
        if previous and m > 1:
            th2 = [tuple(c[..., :-1] for c in x) for x in th] + [tuple(c[..., 1:] for c in x) for x in th]
            vv2 = [tuple(c[..., :-1] for c in x) for x in vv] + [tuple(c[..., 1:] for c in x) for x in vv]
            scul2 = _sculling(th2, vv2, _coefficients(n, coning, True))
            for j in range(3):
                dV[j][..., 1:] = dvc[j][..., 1:] + 0.5 * rot[j][..., 1:] + rot3[j][..., 1:] / 6.0 + scul2[j]
    if not rotvec:
        return phi, dV
    if coning != "optimal":
        flat = dtheta.reshape((-1,) + dtheta.shape[-2:])
        phi = np.stack([rotvec_from_increments(f, n, kind=coning, previous=previous) for f in flat])
        return [np.ascontiguousarray(phi[..., j].reshape(lead + (m,))) for j in range(3)], dV
    if n >= 2:
        k = _coefficients(n, coning, False)
        con = _cross(_weighted(k, th), th[-1])
        phi = [dth[j] + con[j] for j in range(3)]
    else:
        phi = [c.copy() for c in dth] if previous and m > 1 else list(dth)
    if previous and m > 1:
        th2 = [tuple(c[..., :-1] for c in x) for x in th] + [tuple(c[..., 1:] for c in x) for x in th]
        k = _coefficients(n, coning, True)
        con2 = _cross(_weighted(k, th2), th2[-1])
        for j in range(3):
            phi[j][..., 1:] = dth[j][..., 1:] + con2[j]
    return phi, dV


# ----------------------------------------------------------------------------
# low-rate part: blocked velocity / position / frame recursion
# ----------------------------------------------------------------------------
def _cross(a, b):
    """Cross product of component tuples (x, y, z) of equally shaped arrays."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _cross_into(a, b, out) -> None:
    """out[..., j, :] = (a x b)_j for component tuples a, b (out: a (..., 3, n) array or rows of one)."""
    for j in range(3):
        p, q = (j + 1) % 3, (j + 2) % 3
        o = out[j]
        np.multiply(a[p], b[q], out=o)
        o -= a[q] * b[p]


def _comps(x) -> tuple:
    """The three component views x[..., j, :] of a stacked (..., 3, n) array."""
    return x[..., 0, :], x[..., 1, :], x[..., 2, :]


def _padded(lead, shape, first=0.0) -> np.ndarray:
    """An empty (lead + shape[:-1] + (n + 1,)) array whose entry 0 along the last axis is ``first``:
    entries 1..n hold a block's nodes, entries 0..n-1 the nodes one cycle earlier (views, no copy)."""
    out = np.empty(lead + shape[:-1] + (shape[-1] + 1,))
    out[..., 0] = first
    return out


def _sin_cos_near(lat, s0, c0, lat0):
    """sin and cos of ``lat`` (..., B) from those of the block-start latitude ``lat0`` (..., 1):
    angle addition with the series of sin and cos of the offset (to its 7th / 6th power) while the
    offset is below 0.01 rad (a block's latitude change; the first omitted term is < 3e-21), the
    library functions otherwise."""
    dl = lat - lat0
    if np.max(np.abs(dl)) >= 1e-2:
        return np.sin(lat), np.cos(lat)
    x = dl * dl
    cos = 1.0 - x * (0.5 - x * (1.0 / 24.0 - x * (1.0 / 720.0)))
    sin = dl * (1.0 - x * (1.0 / 6.0 - x * (1.0 / 120.0 - x * (1.0 / 5040.0))))
    return s0 * cos + c0 * sin, c0 * cos - s0 * sin


@dataclass
class _Frame:
    """Frame-rate terms of one block evaluated at a reference iterate (see :func:`_frame_terms`).

    Components are (..., B) arrays, or (..., 1) when the reference is the block's constant start.
    """

    dd: list           # specific-force increments in n(k-1) incl. (I - 1/2 [zeta x])
    e: list            # the same before the (I - 1/2 [zeta x]) factor
    theta: np.ndarray  # (..., 3, B + 1) rotation vector of n(k) relative to n(k0), entry 0 = 0
    w_cor: tuple       # Coriolis rate 2 w_ie + w_en
    vm: tuple          # horizontal mid-point velocity (E, N) the terms were evaluated with
    iM: np.ndarray     # 1 / (R_M + h) and 1 / (R_N + h) at the reference height
    iN: np.ndarray
    R_M: np.ndarray
    R_N: np.ndarray
    cL: np.ndarray
    tL: np.ndarray
    h: np.ndarray
    gamma0: np.ndarray   # normal gravity at the reference latitude: g(h) = gamma0 (1 - k1 h + 3 h^2 / a^2)
    k1: np.ndarray
    aM: np.ndarray       # v_N / (R_M + h)^2 and v_E / (R_N + h)^2: the height derivatives of w_en
    aN: np.ndarray
    start: tuple = ()  # what :func:`_start_e` needs, for a start reference


_K2 = 3.0 / earth.A**2


def _geometry(vm, sL, cL, h, T) -> tuple:
    """Radii, gravity terms, transport rate, zeta = w_in T and the Coriolis rate at mid-point values
    (the formulas of :func:`fogbook.earth.radii`, :func:`fogbook.earth.normal_gravity` and
    :func:`fogbook.earth.transport_rate_n` without their input checks: inputs are validated in
    :func:`navigate`). Returns the pieces of a :class:`_Frame` other than the rotated increments."""
    W = earth.OMEGA_IE
    s2 = sL * sL
    w2 = 1.0 - earth.E2 * s2
    w = np.sqrt(w2)
    R_N = earth.A / w
    R_M = earth.A * (1.0 - earth.E2) / (w2 * w)
    gamma0 = earth.GAMMA_E * (1.0 + earth.SOMIGLIANA_K * s2) / w
    k1 = (2.0 / earth.A) * (1.0 + earth.F + earth.M_RATIO - 2.0 * earth.F * s2)
    iM, iN = 1.0 / (R_M + h), 1.0 / (R_N + h)
    tL = sL / cL
    w_en = (-vm[1] * iM, vm[0] * iN, vm[0] * iN * tL)
    zeta = (w_en[0] * T, (W * cL + w_en[1]) * T, (W * sL + w_en[2]) * T)
    w_cor = (w_en[0], 2 * W * cL + w_en[1], 2 * W * sL + w_en[2])
    return dict(w_cor=w_cor, vm=tuple(vm[:2]), iM=iM, iN=iN, R_M=R_M, R_N=R_N, cL=cL, tL=tL, h=h,
                gamma0=gamma0, k1=k1, aM=vm[1] * iM * iM, aN=vm[0] * iN * iN), zeta


def _start_terms(d, v0, sL0, cL0, h0, T) -> _Frame:
    """Frame-rate terms of a block at its constant start (v0, L0, h0), in closed form.

    zeta is then the same in every cycle, so n(k) is n(k0) turned by theta_k = k zeta exactly, and
    the rotation into n(k-1) together with the (I - 1/2 [zeta x]) factor is one matrix per cycle,
    dd_k = (I - gamma_k K + delta_k K^2) d_k with K = [zeta x] and, for j = k - 1 and s = |zeta|^2,
    a = 1 - j^2 s/6, b = 1/2 - j^2 s/24 (the series of :func:`_frame_terms`), gamma = j a + 1/2 - j^2 b s/2,
    delta = j^2 b + j a/2 (K^3 = -s K); K^2 d = zeta (zeta . d) - s d. The rotated increments e
    without the (I - 1/2 [zeta x]) factor, needed only for a linear update about this start, are
    formed when first asked for (:func:`_start_e`).
    """
    B = d.shape[-1]
    geo, z = _geometry(v0[:2], sL0, cL0, h0, T)
    s = z[0] * z[0] + z[1] * z[1] + z[2] * z[2]
    j, j2_2, j3_6, j4_24 = _counts(B)
    ja = j - s * j3_6                     # j a   = j - j^3 s / 6
    j2b = j2_2 - s * j4_24                # j^2 b = j^2 / 2 - j^4 s / 24
    gam = ja + 0.5 - 0.5 * j2b * s
    dlt = j2b + 0.5 * ja
    dc = _comps(d)
    zxd = _cross(z, dc)
    zd = z[0] * dc[0] + z[1] * dc[1] + z[2] * dc[2]
    dzd = dlt * zd
    mu = 1.0 - dlt * s
    dd = [mu * dc[i] - gam * zxd[i] + dzd * z[i] for i in range(3)]
    fr = _Frame(dd, None, None, **geo)      # theta_k = k zeta is formed only if asked for (_theta)
    fr.start = (dc, z, s, ja, j2b, zxd, zd)
    return fr


def _theta(fr: _Frame) -> np.ndarray:
    """The frame's theta, (..., 3, B + 1); for a start reference k zeta, formed here."""
    if fr.theta is None:
        z = fr.start[1]
        k = np.arange(fr.dd[0].shape[-1] + 1, dtype=float)
        fr.theta = np.stack([k * c for c in z], axis=-2)      # each c is (..., 1)
    return fr.theta


_COUNTS: dict = {}


def _counts(B: int) -> tuple:
    """j, j^2 / 2, j^3 / 6 and j^4 / 24 for j = 0..B-1 as floats (kept for the block length last asked for)."""
    if B not in _COUNTS:
        _COUNTS.clear()
        j = np.arange(B, dtype=float)
        j2 = j * j
        _COUNTS[B] = (j, 0.5 * j2, j2 * j / 6.0, j2 * j2 / 24.0)
    return _COUNTS[B]


def _start_e(fr: _Frame) -> list:
    """e = C(theta_{k-1})^T d of a start reference (:func:`_start_terms`): d - j a K d + j^2 b K^2 d."""
    dc, z, s, ja, j2b, zxd, zd = fr.start
    zd = j2b * zd
    nu = 1.0 - j2b * s
    return [nu * dc[i] - ja * zxd[i] + zd * z[i] for i in range(3)]


def _frame_terms(d, vm, sL, cL, h, T) -> _Frame:
    """Frame-rate terms of one block at the iterate's mid-point velocity ``vm``, latitude (sin, cos)
    and height.

    Rotates the specific-force increments into n(k-1) (with the (I - 1/2 [zeta x]) factor),
    forms theta (n(k) relative to n(k0)) and the Coriolis rate, and keeps the
    latitude-dependent geometry (R_M, R_N, cos L, tan L) and gravity at the reference heights,
    so that each iteration can re-evaluate gravity (linear in height) and the radii + h cheaply.
    """
    geo, zeta = _geometry(vm, sL, cL, h, T)
    theta = _frame_rotation(zeta)
    th_prev = _comps(theta[..., :-1])
    dc = _comps(d)
    # C(theta_prev)^T d (into n(k-1)), small-angle Rodrigues with series coefficients
    t2 = th_prev[0] ** 2 + th_prev[1] ** 2 + th_prev[2] ** 2
    c1 = _cross(th_prev, dc)
    c2 = _cross(th_prev, c1)
    a, b = 1.0 - t2 / 6.0, 0.5 - t2 / 24.0
    e = [dc[j] - a * c1[j] + b * c2[j] for j in range(3)]
    c3 = _cross(zeta, e)
    dd = [e[j] - 0.5 * c3[j] for j in range(3)]
    return _Frame(dd, e, theta, **geo)


def _frame_rotation(zeta) -> np.ndarray:
    """Rotation vector theta_k of q(zeta_1) ⊗ ... ⊗ q(zeta_k) for small zeta_k (components (..., B)),
    returned as a (..., 3, B + 1) array with theta_0 = 0 first.

    Right-multiplying by q(zeta) adds J^-1(theta) zeta with J^-1(theta) = I + 1/2 [theta x]
    + 1/12 [theta x]^2 + O(theta^4), so theta_k = sum_i (zeta_i + 1/2 theta_{i-1} x zeta_i
    + 1/12 theta_{i-1} x (theta_{i-1} x zeta_i)). The recursion is solved by two vectorised
    passes: theta_{i-1} ~ Z_{i-1} (the plain sum, error O(theta^2)) gives theta to O(theta^3);
    inserting that once more leaves O(theta^4) (|theta| < 1e-2 rad in a 60 s block). The first
    pass alone differed from a per-cycle loop by 6e-10 rad in an 8 g, 270 m/s flight at 60 deg
    latitude, where the frame's rotation axis swings during a block; both passes: 4e-13 rad.
    """
    lead, B = zeta[0].shape[:-1], zeta[0].shape[-1]
    Z = _padded(lead, (3, B))
    for j in range(3):
        np.cumsum(zeta[j], axis=-1, out=Z[..., j, 1:])
    half = _padded(lead, (3, B))
    _cross_into(_comps(Z[..., :-1]), zeta, _comps(half[..., 1:]))
    np.cumsum(half, axis=-1, out=half)
    half *= 0.5
    prev = _comps(np.add(Z[..., :-1], half[..., :-1], out=half[..., :-1]))    # theta_{k-1} to O(theta^3)
    c1 = _cross(prev, zeta)
    out = _padded(lead, (3, B))
    rows = _comps(out[..., 1:])
    _cross_into(prev, c1, rows)
    for r, z, c in zip(rows, zeta, c1):
        r *= 1.0 / 12.0
        r += z
        r += 0.5 * c
    return np.cumsum(out, axis=-1, out=out)


def _linear_update(fr: _Frame, vm, hm, T) -> tuple[list, np.ndarray, tuple]:
    """Frame terms for a mid-point velocity ``vm`` and height ``hm`` close to the reference ones.

    w_en is linear in v, so dzeta = dw_en T exactly in the velocity (and to first order in the
    height, whose relative effect is (dh / R)^2 after that); theta and the rotated increments are
    corrected to first order (dtheta x e), leaving terms of order |theta| |dtheta| — below
    1e-11 rad per block for the velocity changes this is used for (< _REFRESH[0]).
    """
    dvE, dvN = vm[0] - fr.vm[0], vm[1] - fr.vm[1]
    dh = hm - fr.h
    dwN = dvE * fr.iN - fr.aN * dh
    dw = (fr.aM * dh - dvN * fr.iM, dwN, dwN * fr.tL)
    dz = [x * T for x in dw]
    lead, B = dz[0].shape[:-1], dz[0].shape[-1]
    dth = _padded(lead, (3, B))
    for j in range(3):
        np.cumsum(dz[j], axis=-1, out=dth[..., j, 1:])
    prev = _comps(dth[..., :-1])
    c1 = _cross(prev, fr.e)
    c2 = _cross(dz, fr.e)
    dd = [fr.dd[j] - c1[j] - 0.5 * c2[j] for j in range(3)]
    w_cor = tuple(fr.w_cor[j] + dw[j] for j in range(3))
    return dd, dth, w_cor


def _vertical_weights(g1, T, B):
    """Modal weights of the vertical channel's trapezoidal recursion with gravity linear in height.

    With g(h) ~ g(h^) + g' (h - h^) (g' < 0) the cycle equations
    u_k = u_{k-1} + a_k + c h_m,k (c = -g' T, h_m the mid-point height) and
    h_k = h_{k-1} + T (u_k + u_{k-1}) / 2 are a linear recursion with constant coefficients; with
    w = sqrt(-g') and r = w T / 2 its modes p = u + w h and q = u - w h obey
    p_k = l p_{k-1} + a_k / (1 - r), q_k = q_{k-1} / l + a_k / (1 + r), l = (1 + r) / (1 - r),
    solved by sums: p_k = l^k (p_0 + sum_i l^-i a_i / (1 - r)). Returns w and, over k = 0..B,
    l^k, l^-k / (1 - r) and l^k / (1 + r) (the last two from k = 1 are the weights of a_k).
    """
    w = np.sqrt(-g1)
    r = 0.5 * T * w
    k = np.arange(B + 1, dtype=float)
    up = np.exp(k * np.log((1.0 + r) / (1.0 - r)))
    return w, up, 1.0 / (up * (1.0 - r)), up / (1.0 + r)


def _solve_block(d, v0, p0, T, fixed):
    """Solve one block of the implicit trapezoidal recursion by (preconditioned) Picard iteration.

    d : (..., 3, B) specific-force increments expressed in the frame n(k0) (block start);
    v0, p0 : (..., 3) velocity and position at the block start.
    Returns V (..., 3, B + 1) (velocity at the block start and its B nodes), the latitude, longitude
    and height at the B nodes, and theta (..., 3, B + 1), the rotation vector of n(k) relative to n(k0).

    Each pass takes the frame-rate terms from the previous iterate: for the first pass those of the
    constant start in closed form (:func:`_start_terms`), then in full (:func:`_frame_terms`) while
    the horizontal velocity or the latitude of the iterate move by more than _REFRESH from the
    reference, and corrected linearly in the change (:func:`_linear_update`) after that. Within a
    pass the vertical velocity and height are solved first, together and exactly for gravity linear
    in height about the previous iterate (:func:`_vertical_weights`), then the east and north
    velocities are summed one after the other (Gauss-Seidel: the Coriolis term of each uses the
    components already updated), so that the Earth-rate and free-air couplings, the strongest in a
    block, do not slow the iteration. Latitude and longitude, which feed back only through the
    slowly varying frame terms, are summed when a full re-evaluation needs them and at the end;
    their moves are bounded by those of the north velocity (by v_N itself from the constant start),
    and the iterate's moves from the reference by the sum of the passes' changes. Arrays are padded
    with the block start first (:func:`_padded`), so that the values one cycle earlier are views.
    """
    lead, B = d.shape[:-2], d.shape[-1]
    L0, lon0, h0 = (p0[..., j, None] for j in range(3))
    v0c = [v0[..., j, None] for j in range(3)]
    sL0, cL0 = np.sin(L0), np.cos(L0)
    fr = _start_terms(d, v0c, sL0, cL0, h0, T)
    dd, w_cor, dth = fr.dd, fr.w_cor, None
    V, V_old = _padded(lead, (3, B)), _padded(lead, (3, B))
    V[..., :, 0] = v0
    V_old[..., :, 0] = v0
    V_old[..., :, 1:] = v0[..., None]
    H = _padded(lead, (B,), h0[..., 0])
    if fixed:
        H[..., 1:] = h0
        V[..., 2, :] = 0.0
        V_old[..., 2, :] = 0.0
    else:
        g1 = fr.gamma0 * (2.0 * _K2 * h0 - fr.k1)               # dg/dh at the block start
        w, up, wp, wq = _vertical_weights(g1, T, B)
        up_half, down_half, inv_w = 0.5 * up, 0.5 / up, 1.0 / w
        pq = _padded(lead, (2, B))
        pq0, pq1 = pq[..., 0, :], pq[..., 1, :]
    vm = v0c                                   # interval mid-points of the iterate
    hm = np.broadcast_to(h0, lead + (B,))
    gfr = wT_of = None
    Lm = None
    moved_v = moved_l = 0.0                    # bounds on the iterate's move from the reference
    last = np.inf
    R_min = earth.A * (1.0 - earth.E2) - 2e4   # below R_M + h anywhere a navigation is valid
    for it in range(_MAX_ITER):
        if it > 0:
            if moved_v > _REFRESH[0] or moved_l > _REFRESH[1]:
                Lm = _mid_latitude(vm[1], fr, hm, L0, T)
                fr = _frame_terms(d, vm, *_sin_cos_near(Lm, sL0, cL0, L0), hm, T)
                dd, w_cor, dth = fr.dd, fr.w_cor, None
                moved_v = moved_l = 0.0
            else:
                if fr.e is None:
                    fr.e = _start_e(fr)
                dd, dth, w_cor = _linear_update(fr, vm, hm, T)
            V, V_old = V_old, V
        if w_cor is not wT_of:
            wT_of, wT = w_cor, [x * T for x in w_cor]
        vm = list(vm)
        if not fixed:
            # vertical velocity and height first (the free vertical channel moves most), solved together
            # exactly for gravity linear about the previous iterate's heights hm
            if gfr is not fr:      # (g(h) - g1 h) T = gT0 - h (gT1 - gT2 h), exact in h for the frame's latitude
                gfr, gT0, gT1, gT2 = fr, fr.gamma0 * T, (fr.gamma0 * fr.k1 + g1) * T, fr.gamma0 * (_K2 * T)
            acc = dd[2] - (wT[0] * vm[1] - wT[1] * vm[0])
            acc -= gT0 - hm * (gT1 - gT2 * hm)
            pq0[..., 0] = V[..., 2, 0] + w[..., 0] * h0[..., 0]
            pq1[..., 0] = V[..., 2, 0] - w[..., 0] * h0[..., 0]
            np.multiply(acc, wp[..., 1:], out=pq0[..., 1:])
            np.multiply(acc, wq[..., 1:], out=pq1[..., 1:])
            np.cumsum(pq, axis=-1, out=pq)
            p, q = pq0 * up_half, pq1 * down_half           # halves of the modes
            np.add(p, q, out=V[..., 2, :])
            np.subtract(p[..., 1:], q[..., 1:], out=H[..., 1:])
            H[..., 1:] *= inv_w
            vm[2] = 0.5 * (V[..., 2, 1:] + V[..., 2, :-1])
            hm_new = 0.5 * (H[..., 1:] + H[..., :-1])
        else:
            hm_new = hm
        for j in (0, 1):      # then east, then north with the new east velocity (Gauss-Seidel)
            x = V[..., j, :]
            a, b = (j + 1) % 3, (j + 2) % 3
            np.subtract(dd[j], wT[a] * vm[b] - wT[b] * vm[a], out=x[..., 1:])
            np.cumsum(x, axis=-1, out=x)
            vm[j] = 0.5 * (x[..., 1:] + x[..., :-1])
        diff = np.subtract(V[..., 1:], V_old[..., 1:])
        dv = np.maximum(np.max(diff, axis=-1), -np.min(diff, axis=-1))
        dv = np.max(dv.reshape(-1, 3), axis=0)
        dh = float(np.max(np.abs(hm_new - hm))) if not fixed else 0.0
        hm = hm_new
        # the latitude moves with v_N itself from the constant start iterate, with the change of v_N after
        dl = float(np.max(np.abs(vm[1])) if it == 0 else dv[1]) * B * T / R_min
        change = max(float(np.max(dv)) / _TOL_V, dl / _TOL_LL, dh / _TOL_H)
        moved_v += float(max(dv[0], dv[1]))
        moved_l += dl
        # stop when the change is below tolerance, or when the observed contraction predicts that
        # the next one would be (linear convergence: next ~ change^2 / previous change)
        if change < 1.0 or (change < 1e3 and change * change < last):
            break
        last = change
    else:
        warnings.warn(f"strapdown block iteration stopped after {_MAX_ITER} passes {change:.1f} tolerances from "
                      "convergence; use a shorter block_time", RuntimeWarning, stacklevel=3)
    L = L0 + np.cumsum(vm[1] / (fr.R_M + hm), axis=-1) * T
    lon = lon0 + np.cumsum(vm[0] / ((fr.R_N + hm) * fr.cL), axis=-1) * T
    return V, (L, lon, H[..., 1:]), _theta(fr) if dth is None else _theta(fr) + dth


def _mid_latitude(vmN, fr, hm, L0, T):
    """Mid-point latitudes of the iterate, (L_k + L_{k-1}) / 2, from its north velocity."""
    L = L0 + np.cumsum(vmN / (fr.R_M + hm), axis=-1) * T
    return L - 0.5 * (L - np.concatenate([L0, L[..., :-1]], axis=-1))


def _check_block_pole(L) -> None:
    if np.any(np.abs(L) >= np.pi / 2 - POLE_MARGIN):
        raise ValueError("pos: the trajectory reached a pole, where the ENU navigation frame is singular")


def navigate(dtheta, dv, dt: float, *, att0, vel0, pos0, inputs: str = "increment", n_samples: int = 2,
             coning: str = "optimal", previous: bool = False, vertical: str = "free",
             block_time: float = 60.0, t0: float = 0.0) -> NavResult:
    """Strapdown navigation (attitude, velocity, position) from IMU increments or rates.

    Parameters
    ----------
    dtheta, dv : array_like (N, 3) or (R, N, 3)
        Body angular increments (rad) and velocity increments (m/s) per IMU interval,
        or rates (rad/s) and specific force (m/s^2) as interval means when
        ``inputs="rate"``. A leading axis runs R navigations at once (Monte Carlo).
        N must be a multiple of ``n_samples``.
    dt : float
        IMU sample interval (s).
    att0 : array_like (..., 4) quaternion q_bn or (..., 3) Euler [pitch, roll, yaw] (rad)
    vel0 : array_like (..., 3) ENU velocity (m/s)
    pos0 : array_like (..., 3) [lat rad, lon rad, h m]
    inputs : {"increment", "rate"}
    n_samples : int
        IMU samples per attitude/velocity cycle (1–5), the coning algorithm's order.
    coning : {"optimal", "taylor"}
        Coning-coefficient family of :func:`fogbook.attitude.rotvec_from_increments`
        (coning-optimised or polynomial-fit); the sculling term uses the same family.
    previous : bool
        Also use the previous cycle's samples (Book §4.7).
    vertical : {"free", "fixed"}
        "fixed" holds height at pos0[2] and vertical velocity at 0 (the usual
        damping of the unstable free-inertial vertical channel in long runs).
    block_time : float
        Length (s, at most 60) of the blocks of the low-rate recursion.
    t0 : float
        Time of the first node.

    Returns
    -------
    NavResult

    See Also
    --------
    navigate_reference : the same equations as a plain per-cycle loop (tested equal).

    Raises
    ------
    ValueError
        For inputs of the wrong shape or kind (named), or ``block_time`` above 60 s.
    """
    dtheta, dv, dt, n = _check_increments(dtheta, dv, dt, inputs, n_samples, coning, vertical)
    N = dtheta.shape[-2]
    block_time = check_positive(block_time, "block_time")
    if block_time > 60.0:
        raise ValueError(f"block_time must be <= 60 s, got {block_time}")
    lead = dtheta.shape[:-2]
    q0, v0, p0 = _initial_state(att0, vel0, pos0, lead)
    T = n * dt
    m = N // n
    fixed = vertical == "fixed"
    if fixed:
        v0[..., 2] = 0.0
    # attitude increments of all cycles and their products in chunks (relative to the start)
    chunk = 64 if m >= 64 * 1024 else 8
    th4 = _samples(dtheta, n)
    inner, before = _chunked_prefix(_cycle_increments(dtheta, dv, n, coning, previous, velocity=False, th4=th4)[0],
                                    chunk)
    vel = np.empty(lead + (m + 1, 3))
    pos = np.empty(lead + (m + 1, 3))
    q_bn = np.empty(lead + (m + 1, 4))
    vel[..., 0, :], pos[..., 0, :] = v0, p0
    q_start = [q0[..., j, None] * np.where(q0[..., :1] < 0, -1.0, 1.0) for j in range(4)]
    for j in range(4):
        q_bn[..., 0, j] = q_start[j][..., 0]
    A_start = [np.full(lead + (1,), _unit(j)) for j in range(4)]   # inertial attitude change up to the block start
    B = max(1, int(round(block_time / T)))
    vk, pk = v0, p0
    for k0 in range(0, m, B):
        k1 = min(m, k0 + B)
        # X: body attitude relative to the block-start frame n(k0) at nodes k0..k1 (X_k0 = q_bn(k0))
        H = _qmul(q_start, [A_start[0]] + [-c for c in A_start[1:]])
        X = _chunk_nodes(inner, before, H, k0, k1, chunk, q_start)
        first = k0 - 1 if previous and k0 > 0 else k0      # the previous cycle's samples, for its sculling term
        dV = _cycle_increments(None, dv[..., first * n:k1 * n, :], n, coning, previous, rotvec=False,
                               th4=th4[..., first:k1])[1]
        if first < k0:
            dV = [c[..., 1:] for c in dV]
        d_in = np.empty(lead + (3, k1 - k0))
        _rotate([c[..., :-1] for c in X], dV, out=_comps(d_in))
        V, P, theta = _solve_block(d_in, vk, pk, T, fixed)
        if fixed:
            P = (P[0], P[1], np.broadcast_to(p0[..., 2, None], P[0].shape))
        _check_block_pole(P[0])
        for j in range(3):
            vel[..., k0 + 1:k1 + 1, j] = V[..., j, 1:]
            pos[..., k0 + 1:k1 + 1, j] = P[j]
        vk, pk = vel[..., k1, :], pos[..., k1, :]
        # attitude at the block's nodes: q_bn = (Q_n(k0) ⊗ q(theta_k))* ⊗ q_bi = q(theta_k)* ⊗ X
        qb = _normalized(_qmul(_quat_from_rotvec(_comps(theta[..., 1:]), inverse=True), [c[..., 1:] for c in X]))
        sign = np.where(qb[0] < 0, -1.0, 1.0)
        for j in range(4):
            np.multiply(qb[j], sign, out=q_bn[..., k0 + 1:k1 + 1, j])
        q_start = [q_bn[..., k1, j, None] for j in range(4)]
        A_start = _chunk_node(inner, before, k1 - 1, chunk)
    t = t0 + T * np.arange(m + 1)
    return NavResult(t=t, q_bn=q_bn, vel_n=vel, pos=pos, n_samples=n)


def velocity_increment(dtheta_s, dv_s, k, n: int) -> np.ndarray:
    """Compensated velocity increment dV' of one cycle in the body frame b(k-1) (Book §4.1, §4.7).

    ``dV' = dV + 1/2 dtheta x dV + 1/6 dtheta x (dtheta x dV) + sum_i k_i (dtheta_i x dv_last + dv_i x dtheta_last)``

    with dtheta, dV the sums of the cycle's last ``n`` sub-samples (rotation compensation to
    third order) and the sculling term over all given samples, the coning coefficients used in their
    coning/sculling dual form.

    Parameters
    ----------
    dtheta_s, dv_s : (n, 3) or (2n, 3) array_like
        The cycle's angle (rad) and velocity (m/s) increments; (2n, 3) with the previous cycle's samples first.
    k : array_like
        Coning coefficients of :func:`fogbook.attitude.coning_coefficients` in the cross-with-last-sample
        form (len(dtheta_s) - 1 of them).
    n : int
        Samples of the cycle itself.

    Returns
    -------
    numpy.ndarray
        (3,) dV' (m/s).
    """
    dtheta_s, dv_s = np.asarray(dtheta_s, float), np.asarray(dv_s, float)
    dth, dV = dtheta_s[-n:].sum(axis=0), dv_s[-n:].sum(axis=0)
    rotation = np.cross(dth, dV)
    out = dV + 0.5 * rotation + np.cross(dth, rotation) / 6.0
    for i, k_i in enumerate(k):
        out = out + k_i * (np.cross(dtheta_s[i], dv_s[-1]) + np.cross(dv_s[i], dtheta_s[-1]))
    return out


def navigate_reference(dtheta, dv, dt: float, *, att0, vel0, pos0, inputs: str = "increment", n_samples: int = 2,
                       coning: str = "optimal", previous: bool = False, vertical: str = "free",
                       t0: float = 0.0) -> NavResult:
    """Strapdown navigation as a plain per-cycle loop of the book's update equations (Book §4.1).

    Reference version of :func:`navigate` (same arguments, one run, no ``block_time``), written
    to be read beside the equations. For each cycle k of ``n_samples`` IMU samples (T = n dt):

    1. rotation vector with coning (eq. of §4.5): phi_k = dtheta + sum_i k_i dtheta_i x dtheta_n
       (:func:`fogbook.attitude.rotvec_from_increments`);
    2. compensated velocity increment dV'_k (:func:`velocity_increment`, rotation and sculling);
    3. mid-point frame terms, solved by fixed-point iteration on the cycle's end values
       (v_k, p_k): L_m, h_m, v_m = means of the cycle's two nodes,
       w_ie = [0, W cos L_m, W sin L_m], w_en = [-v_N/(R_M+h), v_E/(R_N+h), v_E tan L_m/(R_N+h)],
       zeta_k = (w_ie + w_en) T;
    4. velocity: v_k = v_{k-1} + (I - 1/2 [zeta_k x]) C_bn(k-1) dV'_k + (g_n - (2 w_ie + w_en) x v_m) T;
    5. position: L_k = L_{k-1} + v_N,m/(R_M+h_m) T, lambda_k = lambda_{k-1} + v_E,m/((R_N+h_m) cos L_m) T,
       h_k = h_{k-1} + v_U,m T;
    6. attitude: q_bn(k) = q(zeta_k)* ⊗ q_bn(k-1) ⊗ q(phi_k).

    The per-cycle coupling of the fixed point is about 2 W T + |f| T^2 / R < 1e-5, so a few
    passes reach rounding level; the loop stops when a pass changes v by < 1e-13 m/s and the
    latitude/longitude step by < 1e-17 rad. The position is kept as p_0 plus the summed steps, so
    that adding 1e-7 rad steps to a latitude of ~0.6 rad does not accumulate rounding.
    With ``vertical="fixed"`` v_U = 0 and h = h_0.

    Parameters
    ----------
    dtheta, dv : (N, 3) array_like
        Body angle (rad) and velocity (m/s) increments, or rates and specific force with ``inputs="rate"``.
    dt : float
        IMU sample interval (s).
    att0, vel0, pos0 : array_like
        Initial attitude (quaternion q_bn or Euler [pitch, roll, yaw] rad), ENU velocity (m/s) and
        [lat rad, lon rad, h m].
    inputs : {"increment", "rate"}
        What ``dtheta`` and ``dv`` hold.
    n_samples : int
        IMU samples per cycle (1–5).
    coning : {"optimal", "taylor"}
        Coning-coefficient family.
    previous : bool
        Also use the previous cycle's samples (Book §4.7).
    vertical : {"free", "fixed"}
        "fixed" holds the height and zero vertical velocity.
    t0 : float
        Time of the first node.

    Returns
    -------
    NavResult
        The navigation solution at the cycle nodes.

    Raises
    ------
    ValueError
        If ``dtheta`` is not (N, 3) (one run only), or the trajectory reaches a pole.
    """
    dtheta, dv, dt, n = _check_increments(dtheta, dv, dt, inputs, n_samples, coning, vertical)
    if dtheta.ndim != 2:
        raise ValueError(f"navigate_reference runs one navigation: dtheta must be (N, 3), got {dtheta.shape}")
    q0, v0, p0 = _initial_state(att0, vel0, pos0, ())
    fixed = vertical == "fixed"
    T = n * dt
    m = dtheta.shape[0] // n
    phi = rotvec_from_increments(dtheta, n, kind=coning, previous=previous)
    k_cycle = [float(c) for c in coning_coefficients(n, coning, previous=False)]
    k_prev = [float(c) for c in coning_coefficients(n, coning, previous=True)] if previous else k_cycle
    q, v, p = (-q0 if q0[0] < 0 else q0), v0.copy(), p0.copy()
    if fixed:
        v[2] = 0.0
    moved = np.zeros(3)       # p = p0 + moved: the change is summed apart from the large latitude (no rounding drift)
    qs, vs, ps = [q], [v], [p]
    for k in range(m):
        first = k * n - (n if previous and k > 0 else 0)
        dV = velocity_increment(dtheta[first:(k + 1) * n], dv[first:(k + 1) * n],
                                k_prev if previous and k > 0 else k_cycle, n)
        v_new, step = v.copy(), np.zeros(3)
        for _ in range(_MAX_ITER):
            vm, pm = 0.5 * (v + v_new), p + 0.5 * step
            w_ie = earth.earth_rate_n(pm[0])
            w_en = earth.transport_rate_n(pm[0], pm[2], vm)
            zeta = (w_ie + w_en) * T
            dv_sf = quat_rotate(q, dV)
            dv_sf = dv_sf - 0.5 * np.cross(zeta, dv_sf)
            v_next = v + dv_sf + (earth.gravity_n(pm[0], pm[2]) - np.cross(2 * w_ie + w_en, vm)) * T
            if fixed:
                v_next[2] = 0.0
            vm = 0.5 * (v + v_next)
            R_M, R_N = earth.radii(pm[0])
            step_next = np.array([vm[1] / (R_M + pm[2]), vm[0] / ((R_N + pm[2]) * np.cos(pm[0])), vm[2]]) * T
            done = np.max(np.abs(v_next - v_new)) < 1e-13 and np.max(np.abs(step_next[:2] - step[:2])) < 1e-17
            v_new, step = v_next, step_next
            if done:
                break
        moved = moved + step
        p_new = p0 + moved
        if abs(p_new[0]) >= np.pi / 2 - POLE_MARGIN:
            raise ValueError("pos: the trajectory reached a pole, where the ENU navigation frame is singular")
        q = quat_multiply(quat_multiply(quat_conjugate(quat_from_rotvec(zeta)), q), quat_from_rotvec(phi[k]))
        q = q / np.linalg.norm(q)
        q = -q if q[0] < 0 else q
        v, p = v_new, p_new
        qs.append(q), vs.append(v), ps.append(p)
    return NavResult(t=t0 + T * np.arange(m + 1), q_bn=np.array(qs), vel_n=np.array(vs), pos=np.array(ps),
                     n_samples=n)


def _check_increments(dtheta, dv, dt, inputs, n_samples, coning, vertical):
    """Validated (dtheta, dv) as increments, dt and n_samples (shared by navigate and navigate_reference)."""
    check_choice(inputs, "inputs", _INPUTS)
    check_choice(vertical, "vertical", _VERTICAL)
    check_choice(coning, "coning", KINDS)
    dt = check_positive(dt, "dt")
    n = check_int(n_samples, "n_samples", minimum=1)
    if n > 5:
        raise ValueError(f"n_samples must be 1..5, got {n}")
    dtheta = as_array(dtheta, "dtheta", ndim=(2, 3), shape=(None, 3))
    dv = as_array(dv, "dv", ndim=(2, 3), shape=(None, 3))
    if dv.shape != dtheta.shape:
        raise ValueError(f"dv must have the same shape as dtheta {dtheta.shape}, got {dv.shape}")
    N = dtheta.shape[-2]
    if N < n or N % n:
        raise ValueError(f"dtheta length {N} must be a positive multiple of n_samples={n}")
    if inputs == "rate":
        dtheta, dv = dtheta * dt, dv * dt
    return dtheta, dv, dt, n


def _initial_state(att0, vel0, pos0, lead):
    att0 = as_array(att0, "att0")
    if att0.shape[-1:] == (3,):
        q0 = quat_from_euler(check_angles_rad(att0, "att0 (Euler angles)"))
    elif att0.shape[-1:] == (4,):
        norm = np.linalg.norm(att0, axis=-1, keepdims=True)
        if np.any(np.abs(norm - 1.0) > 1e-6):
            raise ValueError("att0 quaternion must have unit norm")
        q0 = att0 / norm
    else:
        raise ValueError(f"att0 must be a quaternion (..., 4) or Euler angles (..., 3), got shape {att0.shape}")
    v0 = as_array(vel0, "vel0", shape=(3,))
    p0 = as_array(pos0, "pos0", shape=(3,))
    check_enu_latitude(p0[..., 0], "pos0 latitude")
    check_angles_rad(p0[..., 1], "pos0 longitude")
    try:
        q0 = np.broadcast_to(q0, lead + (4,)).copy()
        v0 = np.broadcast_to(v0, lead + (3,)).copy()
        p0 = np.broadcast_to(p0, lead + (3,)).copy()
    except ValueError:
        raise ValueError(f"att0, vel0, pos0 must broadcast to the run shape {lead}") from None
    return q0, v0, p0


def navigate_truth(imu, truth, **kwargs) -> NavResult:
    """Navigate ``imu`` starting from ``truth``'s first node.

    Parameters
    ----------
    imu : ImuData or MotionTruth
        Anything with ``dtheta``, ``dv`` and ``dt``.
    truth : fogbook.sim.MotionTruth
        The exact motion (q_bn, vel_n, pos, t); its first node is the initial state.
    **kwargs
        Passed to :func:`navigate`.

    Returns
    -------
    NavResult
        The navigation solution.

    Raises
    ------
    TypeError
        If ``imu`` lacks dtheta, dv or dt, or ``truth`` is not a MotionTruth.
    """
    for name in ("dtheta", "dv", "dt"):
        if not hasattr(imu, name):
            raise TypeError(f"imu must have dtheta, dv and dt (an ImuData or MotionTruth); missing {name}")
    for name in ("q_bn", "vel_n", "pos"):
        if not hasattr(truth, name):
            raise TypeError(f"truth must be a MotionTruth; missing {name}")
    t0 = float(truth.t[0]) if hasattr(truth, "t") else 0.0
    return navigate(imu.dtheta, imu.dv, imu.dt, att0=truth.q_bn[0], vel0=truth.vel_n[0], pos0=truth.pos[0],
                    t0=t0, **kwargs)


def position_error_m(pos, pos_true) -> np.ndarray:
    """Position difference [dlat, dlon, dh] converted to east, north, up metres at the true position.

    Parameters
    ----------
    pos, pos_true : (..., 3) array_like
        Computed and true [lat rad, lon rad, h m].

    Returns
    -------
    numpy.ndarray
        (..., 3) east, north, up errors (m).
    """
    pos = as_array(pos, "pos", shape=(3,))
    pos_true = as_array(pos_true, "pos_true", shape=(3,))
    d = pos - pos_true
    R_M, R_N = earth.radii(pos_true[..., 0])
    h = pos_true[..., 2]
    return np.stack([d[..., 1] * (R_N + h) * np.cos(pos_true[..., 0]), d[..., 0] * (R_M + h), d[..., 2]], axis=-1)


def nav_errors(result: NavResult, truth) -> NavErrors:
    """Errors of ``result`` against ``truth`` at the nav nodes.

    Parameters
    ----------
    result : NavResult
        A navigation solution.
    truth : fogbook.sim.MotionTruth
        The exact motion, sampled at the IMU rate.

    Returns
    -------
    NavErrors
        Computed minus true.

    Raises
    ------
    TypeError
        If ``result`` is not a NavResult.
    ValueError
        If ``truth`` has fewer nodes than the navigation needs.
    """
    if not isinstance(result, NavResult):
        raise TypeError(f"result must be a NavResult, got {type(result).__name__}")
    m1 = result.t.size
    idx = np.arange(m1) * result.n_samples
    if truth.q_bn.shape[0] <= idx[-1]:
        raise ValueError(f"truth has {truth.q_bn.shape[0]} nodes, the navigation needs {idx[-1] + 1}")
    q_t = truth.q_bn[idx]
    att = rotvec_from_quat(quat_multiply(q_t, quat_conjugate(result.q_bn)))
    vel = result.vel_n - truth.vel_n[idx]
    p_t = truth.pos[idx]
    dpos = result.pos - p_t
    return NavErrors(t=result.t, att=att, vel=vel, pos=dpos, pos_m=position_error_m(result.pos, p_t))
