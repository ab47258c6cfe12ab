"""Accuracy, structure and bad-input tests of fogbook.strapdown.

Accuracy: the simulator's exact (error-free) IMU output is navigated and compared with the
exact truth. Measured figures (this machine) are quoted next to each limit; limits leave a
factor of about 2-3 of margin. Order checks halve the interval and compare the error ratio
with the algorithm's order: frame/position update 2nd order in T (ratio 4), the steady-turn
velocity term 3rd order with the 1/6 dtheta x (dtheta x dV) term (ratio 8), 2-sample coning 4th
order (ratio 16). navigate is also compared with navigate_reference, the plain per-cycle loop.
"""
import numpy as np
import pytest

from fogbook import sim
from fogbook.attitude import rotvec_from_increments
from fogbook.rotation import quat_conjugate, quat_multiply, rotvec_from_quat
from fogbook.strapdown import (NavResult, nav_errors, navigate, navigate_reference, navigate_truth,
                               position_error_m, velocity_increment)
from fogbook.units import ARCSEC, DEG

LAT = 34 * DEG


def max_errors(truth, **kw):
    e = nav_errors(navigate_truth(truth, truth, **kw), truth)
    return (np.max(np.abs(e.att)), np.max(np.abs(e.vel)), np.max(np.abs(e.pos_m[..., :2])),
            np.max(np.abs(e.pos_m[..., 2])))


# ------------------------------------------------------------------ accuracy against exact truth
def test_static_24h_reproduces_rest():
    # 24 h at 2 Hz, vertical channel held (free, it diverges as exp(t sqrt(2g/R)) from rounding
    # alone). What is left is the update's own second-order error, (W T)^2 ~ 1e-9 of g T per cycle,
    # which acts like a 1e-9 g accelerometer bias (Schuler-bounded). Measured at 2 Hz: att 2.5e-4",
    # vel 8.5e-6 m/s, pos 7.8e-3 m; at 4 Hz each is 4.0x smaller.
    truth = sim.static(86400.0, 2.0, LAT, 0.3, 50.0, euler=(0.01, -0.02, 0.7))
    att, vel, pos, h = max_errors(truth, n_samples=1, vertical="fixed")
    assert att < 1e-3 * ARCSEC
    assert vel < 1e-5
    assert pos < 1e-2
    assert h == 0.0
    fine = max_errors(sim.static(86400.0, 4.0, LAT, 0.3, 50.0, euler=(0.01, -0.02, 0.7)), n_samples=1,
                      vertical="fixed")
    for a, b in zip((att, vel, pos), fine[:3]):
        assert 3.5 < a / b < 4.5


def test_static_1h_free_vertical():
    # measured after 1 h with the free (unstable) vertical channel: h error 2.8e-4 m, vel 4.8e-7 m/s,
    # att 3.9e-7", horizontal position 1.3e-5 m
    truth = sim.static(3600.0, 100.0, LAT, euler=(0.0, 0.0, 0.3))
    att, vel, pos, h = max_errors(truth, n_samples=2)
    assert att < 1e-4 * ARCSEC and vel < 1e-5 and pos < 1e-3 and h < 1e-2


def test_ship_sway_second_order():
    # pitch/roll/yaw sway 5/3/2 deg with 1 m heave. Before the third-order rotation term the velocity
    # error was 2.3e-4 m/s at 100 Hz (ratio 4); with it, measured 1.3e-8 m/s at 100 Hz, 1.7e-9 at 200 Hz
    # (ratio 7.4), 4.2e-10 at 400 Hz (then the O(T^2) frame terms: ratio 4.2).
    kw = dict(amplitude=(5 * DEG, 3 * DEG, 2 * DEG), period=(8.0, 10.0, 12.0), heave_amplitude=1.0)
    e1 = max_errors(sim.ship_sway(120.0, 100.0, LAT, **kw), n_samples=2)
    e2 = max_errors(sim.ship_sway(120.0, 200.0, LAT, **kw), n_samples=2)
    assert e2[1] < 5e-9 and e2[0] < 2e-6 * ARCSEC  # measured 1.1e-7 arcsec
    assert e1[1] / e2[1] > 3.5
    # attitude errors are ~1e-12 rad, near the solver's own tolerance, so only their decrease is checked
    assert e1[0] > 2 * e2[0]


def test_coning_attitude_error_fourth_order():
    # two-axis 1 deg, 2 Hz oscillation 90 deg out of phase = coning on an Earth-fixed base.
    # 2-sample optimal coning: measured 0.196" at 100 Hz, 0.0123" at 200 Hz (ratio 16: (Omega h)^4).
    kw = dict(amplitude=(1 * DEG, 1 * DEG, 0.0), period=(0.5, 0.5, 12.0), phase=(0.0, np.pi / 2, 0.0))
    a1 = max_errors(sim.ship_sway(60.0, 100.0, LAT, **kw), n_samples=2)[0]
    a2 = max_errors(sim.ship_sway(60.0, 200.0, LAT, **kw), n_samples=2)[0]
    assert a2 < 0.03 * ARCSEC
    assert 13 < a1 / a2 < 19
    # without coning compensation (1 sample) the error is far larger; 4 samples smaller again
    cone = sim.ship_sway(60.0, 200.0, LAT, **kw)
    a_one = max_errors(cone, n_samples=1)[0]
    a_four = max_errors(cone, n_samples=4)[0]
    assert a_one > 10 * a2
    assert a_four < a2


def test_previous_cycle_term_reduces_coning_error():
    kw = dict(amplitude=(1 * DEG, 1 * DEG, 0.0), period=(0.5, 0.5, 12.0), phase=(0.0, np.pi / 2, 0.0))
    cone = sim.ship_sway(20.0, 200.0, LAT, **kw)
    basic = max_errors(cone, n_samples=1)[0]
    improved = max_errors(cone, n_samples=1, previous=True)[0]
    # one-plus-previous cancels the leading coning drift: measured 960x smaller
    assert improved < basic / 100


def test_sculling_compensation_removes_rectified_velocity_drift():
    # roll oscillation about the forward (y) axis in phase with a vertical (z) oscillation: the
    # classic sculling motion, which rectifies into a velocity drift along x (east).
    # Measured east velocity error at 100 Hz: 2.2e-3 m/s without sculling compensation (1 sample),
    # 7.4e-6 with the one-plus-previous term, 3.5e-6 with the 2-sample dual of the coning term.
    truth = sim.ship_sway(60.0, 100.0, LAT, amplitude=(0.0, 1 * DEG, 0.0), period=(8.0, 0.5, 12.0),
                          heave_amplitude=0.01, heave_period=0.5)
    east = {}
    for n, prev in ((1, False), (1, True), (2, False)):
        e = nav_errors(navigate_truth(truth, truth, n_samples=n, previous=prev), truth)
        east[n, prev] = np.max(np.abs(e.vel[:, 0]))
    assert east[1, False] > 1e-3
    assert east[1, True] < east[1, False] / 100
    assert east[2, False] < east[1, False] / 100


def test_vehicle_sway():
    truth = sim.vehicle_sway(60.0, 200.0, LAT, euler0=(0.0, 0.0, 1.0), rng=4, engine_freq=12.0)
    att, vel, pos, h = max_errors(truth, n_samples=2)
    # measured: att 6.7e-6", vel 6.1e-8 m/s, horizontal position 2.7e-7 m, height 3.0e-6 m
    assert att < 3e-5 * ARCSEC and vel < 5e-7 and pos < 3e-6 and h < 3e-5


def test_driven_trajectory_second_order():
    segs = [sim.Segment.accelerate(20, 15), sim.Segment.turn(15, np.pi / 2), sim.Segment.climb(20, 30),
            sim.Segment(30, dspeed=-5, dheading=-1.0)]
    e1 = max_errors(sim.driven(segs, 50.0, LAT), n_samples=2)
    e2 = max_errors(sim.driven(segs, 100.0, LAT), n_samples=2)
    # measured at 100 Hz: att 2.7e-6", vel 2.9e-8 m/s, horizontal position 8.4e-5 m over 85 s, 1.05 km
    # (before the third-order rotation term: vel 2.9e-5 m/s, position 1.7e-3 m). Attitude and position
    # halve by 4 (second order); velocity by 7.8 (its steady-turn term is now third order).
    assert e2[0] < 1e-5 * ARCSEC and e2[1] < 1e-7 and e2[2] < 3e-4
    for a, b in (e1[0], e2[0]), (e1[2], e2[2]):
        assert 3.5 < a / b < 4.5
    assert e1[1] / e2[1] > 6.0


def reference_minus_fast(truth, **kw):
    """Largest attitude (rad), relative velocity and relative position differences between navigate()
    (blocked multi-rate solver) and navigate_reference() (plain per-cycle loop of the same equations).

    Velocity is relative to the largest speed; latitude and longitude relative to the latitude (their
    float64 floor is 1 ulp of ~0.6 rad, 2e-16 relative, 1.4 nm), height relative to the path length."""
    r = navigate_truth(truth, truth, **kw)
    kw.pop("block_time", None)
    ref = navigate_reference(truth.dtheta, truth.dv, truth.dt, att0=truth.q_bn[0], vel0=truth.vel_n[0],
                             pos0=truth.pos[0], **kw)
    dq = rotvec_from_quat(quat_multiply(ref.q_bn, quat_conjugate(r.q_bn)))
    path = np.sum(np.linalg.norm(np.diff(position_error_m(ref.pos, ref.pos[0]), axis=0), axis=-1))
    d = np.abs(r.pos - ref.pos)
    pos = max(np.max(d[:, :2]) / abs(ref.pos[0, 0]), np.max(d[:, 2]) / path)
    return np.max(np.abs(dq)), np.max(np.abs(r.vel_n - ref.vel_n)) / np.max(np.abs(ref.vel_n)), pos


DRIVE = [sim.Segment.accelerate(10, 15), sim.Segment.turn(10, np.pi / 2), sim.Segment.climb(10, 30),
         sim.Segment(10, dspeed=-5, dheading=-1.0)]


def test_fast_equals_reference_to_1e_12_relative():
    """navigate equals navigate_reference on a 40 s drive (accelerate, turn, climb, turning deceleration).

    Same equations; with 1 s blocks the blocked solver's Picard stop (1e-9 m/s change per pass,
    remaining ~1e-12) and its third-order frame-rotation sum leave, measured: up to 6.3e-14 rad,
    2.6e-14 relative velocity, 2.5e-14 relative position; limit 1e-12 each."""
    truth = sim.driven(DRIVE, 100.0, LAT, speed0=5.0)
    for kw in ({}, {"previous": True}, {"n_samples": 1, "vertical": "fixed"}):
        att, vel, pos = reference_minus_fast(truth, block_time=1.0, **kw)
        assert att < 1e-12 and vel < 1e-12 and pos < 1e-12, kw


def test_fast_default_blocks_equal_reference():
    """With the default 60 s blocks the frame rotation over a block is summed to third order and the
    Picard iteration stops at 1e-9 m/s: measured 2.2e-14 rad, 9.2e-14 relative velocity, 3.2e-14
    relative position (before the vertical channel was solved exactly in each pass: 6.3e-12 relative
    velocity, 1.0e-12 position); limits 1e-12 rad and 2e-11 relative."""
    truth = sim.driven(DRIVE, 100.0, LAT, speed0=5.0)
    att, vel, pos = reference_minus_fast(truth)
    assert att < 1e-12 and vel < 2e-11 and pos < 2e-11


def test_blocked_solver_equals_reference_at_high_dynamics():
    # One 60 s block of an 8 g flight: 0 -> 250 m/s in 20 s, a 180 deg turn in 20 s, then a climbing
    # turn, at 60 deg latitude (transport rate ~7e-5 rad/s, so the nav frame turns ~5e-3 rad in the
    # block while its rotation axis swings). Summing the frame rotation with only its first
    # commutator term left 3.6e-10 rad, 8e-8 m/s, 1e-6 m here; with the third-order sum, measured
    # 3.1e-13 rad, 3.6e-13 relative velocity, 8.9e-14 relative position.
    segs = [sim.Segment.accelerate(20, 250), sim.Segment.turn(20, np.pi), sim.Segment(20, dheight=500, dheading=-1.5)]
    truth = sim.driven(segs, 50.0, 60 * DEG)
    att, vel, pos = reference_minus_fast(truth)
    assert att < 2e-12
    assert vel < 1e-11
    assert pos < 1e-11


def test_velocity_increment_third_order_in_a_steady_turn():
    """Order of the compensated velocity increment for constant body rate w and specific force f.

    Exact: int_0^T exp([w t x]) f dt = f T + (1 - cos a)/|w|^2 w x f ... written with the closed form of
    int exp([w t x]) dt. Without the 1/6 dtheta x (dtheta x dV) term the local error is
    T^3/6 w x (w x f) (halving T: ratio 8); with it the next term T^4/24 (ratio 16)."""
    w = np.array([0.3, -0.2, 0.5])
    f = np.array([1.0, 2.0, 9.8])
    W = np.linalg.norm(w)
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / W

    def exact(T):
        a = W * T
        return (T * np.eye(3) + (1 - np.cos(a)) / W * K + (T - np.sin(a) / W) * K @ K) @ f

    errs, errs_2nd = [], []
    for T in (0.02, 0.01, 0.005):
        th = np.tile(w * T / 2, (2, 1))
        dv = np.tile(f * T / 2, (2, 1))       # constant f over the cycle (a steady turn)
        errs.append(np.linalg.norm(velocity_increment(th, dv, [2 / 3], 2) - exact(T)))
        dth, dV = th.sum(0), dv.sum(0)
        errs_2nd.append(np.linalg.norm(dV + 0.5 * np.cross(dth, dV) - exact(T)))
    for a, b in zip(errs, errs[1:]):
        assert 15 < a / b < 17
    for a, b in zip(errs_2nd, errs_2nd[1:]):
        assert 7.5 < a / b < 8.5
    assert errs[0] < errs_2nd[0] / 50


def test_steady_turns_third_order_velocity():
    """Repeated 180 deg turns (6 deg/s) after a 20 s acceleration to 15 m/s, exact increments.

    With the third-order rotation term the velocity error falls 8x per halving of T (the steady-turn
    term dominates and is now O(T^3)); without it, it fell 4x. Measured max velocity error:
    3.1e-6, 3.9e-7, 5.0e-8 m/s at 50, 100, 200 Hz (without the term: 2.7e-4, 6.9e-5, 1.7e-5 m/s)."""
    segs = [sim.Segment.accelerate(20, 15)] + [sim.Segment.turn(30, np.pi), sim.Segment.turn(30, -np.pi)] * 3
    vel = []
    for fs in (50.0, 100.0, 200.0):
        truth = sim.driven(segs, fs, LAT)
        vel.append(np.max(np.abs(nav_errors(navigate_truth(truth, truth), truth).vel)))
    assert vel[1] < 1e-6
    for a, b in zip(vel, vel[1:]):
        assert 6.5 < a / b < 9.5


def test_block_length_does_not_change_the_solution():
    # 140 s drive with two half turns at 60 deg latitude; blocks of 1 s versus the default 60 s.
    # Measured differences: 6.2e-8 arcsec, 5.7e-11 m/s, 4.3e-9 m (the true errors are 1.5e-4 arcsec, 4.6e-3 m)
    segs = [sim.Segment.accelerate(20, 20), sim.Segment.turn(30, np.pi), sim.Segment.cruise(20),
            sim.Segment.turn(30, -np.pi), sim.Segment(40, dspeed=-5, dheading=-1.0)]
    truth = sim.driven(segs, 100.0, 60 * DEG)
    short = navigate_truth(truth, truth, block_time=1.0)
    long = navigate_truth(truth, truth)
    dq = rotvec_from_quat(quat_multiply(long.q_bn, quat_conjugate(short.q_bn)))
    assert np.max(np.abs(dq)) < 3e-6 * ARCSEC
    assert np.max(np.abs(long.vel_n - short.vel_n)) < 1e-8
    assert np.max(np.abs(position_error_m(long.pos, short.pos))) < 3e-7


def test_batch_runs_equal_single_runs():
    truth = sim.ship_sway(20.0, 100.0, LAT, amplitude=(2 * DEG, 1 * DEG, 1 * DEG))
    rng = np.random.default_rng(2)
    dth = truth.dtheta + rng.normal(0, 1e-6, (3,) + truth.dtheta.shape)
    dvv = truth.dv + rng.normal(0, 1e-4, (3,) + truth.dv.shape)
    batch = navigate(dth, dvv, truth.dt, att0=truth.q_bn[0], vel0=truth.vel_n[0], pos0=truth.pos[0])
    # the block solver's stop and refresh decisions are taken over all runs of a batch, so runs
    # agree to the solver's tolerance (1e-9 m/s per block), not to rounding
    for i in range(3):
        one = navigate(dth[i], dvv[i], truth.dt, att0=truth.q_bn[0], vel0=truth.vel_n[0], pos0=truth.pos[0])
        np.testing.assert_allclose(batch.vel_n[i], one.vel_n, atol=1e-8)
        np.testing.assert_allclose(batch.q_bn[i], one.q_bn, atol=1e-12)
        np.testing.assert_allclose(position_error_m(batch.pos[i], one.pos), 0.0, atol=1e-7)


def test_rate_input_equals_increment_input():
    truth = sim.ship_sway(10.0, 100.0, LAT, amplitude=(2 * DEG, 1 * DEG, 1 * DEG))
    a = navigate_truth(truth, truth)
    b = navigate(truth.rates, truth.specific_force, truth.dt, att0=truth.euler[0], vel0=truth.vel_n[0],
                 pos0=truth.pos[0], inputs="rate")
    np.testing.assert_allclose(a.vel_n, b.vel_n, atol=1e-12)
    np.testing.assert_allclose(a.q_bn, b.q_bn, atol=1e-12)


def test_optimal_coning_matches_attitude_module():
    # the optimal-kind coning term evaluated inside strapdown equals fogbook.attitude's algorithm
    from fogbook.strapdown import _cycle_increments

    rng = np.random.default_rng(0)
    dth = rng.normal(0, 1e-3, (60, 3))
    dvv = rng.normal(0, 1e-2, (60, 3))
    for n in (1, 2, 3, 4):
        for prev in (False, True):
            phi, _ = _cycle_increments(dth, dvv, n, "optimal", prev)
            np.testing.assert_allclose(np.stack(phi, axis=-1), rotvec_from_increments(dth, n, previous=prev), rtol=0, atol=1e-16)
    # other kinds are delegated to fogbook.attitude; the polynomial 3-sample algorithm is also accurate
    truth = sim.ship_sway(6.0, 100.0, LAT, amplitude=(1 * DEG, 1 * DEG, 0))
    taylor = navigate_truth(truth, truth, n_samples=3, coning="taylor")
    assert isinstance(taylor, NavResult)
    assert np.max(np.abs(nav_errors(taylor, truth).att)) < 1e-3 * ARCSEC


# ------------------------------------------------------------------ pieces of the fast kernel
def test_chunked_attitude_products_equal_a_sequential_product():
    """The chunked running products of q(phi) (one pass inside chunks, doubling for few chunks) and
    their per-block combination equal a plain quaternion loop, to the rounding both accumulate:
    measured 5.6e-16 over 100 cycles (doubling), 7.4e-15 over 9000 and 2.0e-15 over 2100 in chunks of 2
    (row after row, as 64-cycle chunks of long records), 1.7e-15 for a batch of two; limit 5e-14."""
    from fogbook.rotation import quat_from_rotvec
    from fogbook.strapdown import _chunk_node, _chunk_nodes, _chunked_prefix

    rng = np.random.default_rng(3)
    for m, chunk, lead in ((100, 8, ()), (9000, 8, ()), (2100, 2, ()), (300, 16, (2,))):
        phi = rng.normal(0.0, 2e-3, lead + (m, 3))
        inner, before = _chunked_prefix([phi[..., j] for j in range(3)], chunk)
        q = np.broadcast_to(np.array([1.0, 0.0, 0.0, 0.0]), lead + (4,)).copy()
        seq = []
        for r in range(m):
            q = quat_multiply(q, quat_from_rotvec(phi[..., r, :]))
            seq.append(q)
        seq = np.stack(seq, axis=-2)
        ident = [np.full(lead + (1,), x) for x in (1.0, 0.0, 0.0, 0.0)]
        r0, r1 = m // 3, m
        got = np.stack(_chunk_nodes(inner, before, ident, r0, r1, chunk, ident), axis=-1)
        np.testing.assert_allclose(got[..., 1:, :], seq[..., r0:r1, :], rtol=0, atol=5e-14)
        one = np.stack(_chunk_node(inner, before, r0, chunk), axis=-1)[..., 0, :]
        np.testing.assert_allclose(one, seq[..., r0, :], rtol=0, atol=5e-14)


def test_closed_form_start_terms_equal_full_terms():
    """The first pass's frame terms in closed form (constant zeta: theta_k = k zeta) equal the general
    evaluation at the constant iterate, to the rounding of the latter's sums over 6000 cycles:
    measured 4.9e-17 m/s in dd and e (of 0.1 m/s), 4.9e-16 rad in theta (of 3.5e-3 rad)."""
    from fogbook.strapdown import _comps, _frame_terms, _start_e, _start_terms, _theta

    rng = np.random.default_rng(4)
    B = 6000
    d = rng.normal(0.0, 1e-3, (3, B)) + np.array([0.0, 0.0, 9.8 * 0.01])[:, None]
    v0 = [np.array([x]) for x in (12.0, -7.0, 0.5)]
    L0, h0, T = np.array([0.7]), np.array([250.0]), 0.01
    s0, c0 = np.sin(L0), np.cos(L0)
    start = _start_terms(d, v0, s0, c0, h0, T)
    full = _frame_terms(d, [np.broadcast_to(x, (B,)) for x in v0], np.broadcast_to(s0, (B,)),
                        np.broadcast_to(c0, (B,)), np.broadcast_to(h0, (B,)), T)
    np.testing.assert_allclose(np.stack(start.dd), np.stack(full.dd), rtol=0, atol=5e-16)
    np.testing.assert_allclose(np.stack(_start_e(start)), np.stack(full.e), rtol=0, atol=5e-16)
    np.testing.assert_allclose(_theta(start), full.theta, rtol=0, atol=5e-15)
    assert len(_comps(_theta(start))) == 3


def test_vertical_modes_solve_the_trapezoidal_recursion():
    """The modal sums of the vertical channel reproduce the per-cycle recursion
    u_k = u_{k-1} + a_k + c (h_k + h_{k-1}) / 2, h_k = h_{k-1} + T (u_k + u_{k-1}) / 2 (each step solved
    as its 2x2 system) over 6000 cycles of a climb to 13 km at up to 150 m/s, to the rounding of either
    (the loop adds 1e-16 of h per step): measured 1.7e-13 of the largest speed and 4.6e-12 of the
    largest height; limits 1e-12 and 2e-11."""
    from fogbook.strapdown import _vertical_weights

    rng = np.random.default_rng(5)
    B, T, g1 = 6000, 0.01, -3.08e-6
    a = rng.normal(0.0, 1e-3, B) + 0.02
    u0, h0 = 30.0, 8000.0
    w, up, wp, wq = _vertical_weights(np.array([g1]), T, B)
    p = np.cumsum(np.concatenate([[u0 + w[0] * h0], a * wp[1:]])) * up
    q = np.cumsum(np.concatenate([[u0 - w[0] * h0], a * wq[1:]])) / up
    u_modal, h_modal = 0.5 * (p + q), (p - q) / (2.0 * w[0])
    c = -g1 * T
    lhs, rhs = np.array([[1.0, -c / 2], [-T / 2, 1.0]]), np.array([[1.0, c / 2], [T / 2, 1.0]])
    x, loop = np.array([u0, h0]), [np.array([u0, h0])]
    for k in range(B):
        x = np.linalg.solve(lhs, rhs @ x + np.array([a[k], 0.0]))
        loop.append(x)
    loop = np.array(loop)
    assert np.max(np.abs(loop[:, 0] - u_modal)) < 1e-12 * np.max(np.abs(u_modal))
    assert np.max(np.abs(loop[:, 1] - h_modal)) < 2e-11 * np.max(np.abs(h_modal))


def test_small_angle_series_equal_library_functions():
    """cos/sin of half a cycle's rotation and of a block's latitude offset by their series equal the
    library functions to rounding (measured 4e-19 for the quaternion, 1.1e-16 for sin and cos)."""
    from fogbook.rotation import quat_from_rotvec
    from fogbook.strapdown import _quat_from_rotvec, _sin_cos_near

    rng = np.random.default_rng(6)
    phi = rng.uniform(-5.7e-3, 5.7e-3, (1000, 3))
    q = np.stack(_quat_from_rotvec([phi[:, j] for j in range(3)]), axis=-1)
    np.testing.assert_allclose(q, quat_from_rotvec(phi), rtol=0, atol=1e-15)
    lat0 = np.array([0.6])
    lat = lat0 + rng.uniform(-9e-3, 9e-3, 1000)
    s, c = _sin_cos_near(lat, np.sin(lat0), np.cos(lat0), lat0)
    np.testing.assert_allclose(s, np.sin(lat), rtol=0, atol=1e-15)
    np.testing.assert_allclose(c, np.cos(lat), rtol=0, atol=1e-15)


def test_result_helpers():
    truth = sim.ship_sway(10.0, 50.0, LAT, amplitude=(2 * DEG, 1 * DEG, 1 * DEG))
    r = navigate_truth(truth, truth)
    assert r.t.shape == (r.q_bn.shape[0],) and r.euler.shape == r.vel_n.shape
    np.testing.assert_allclose(r.t[-1], truth.t[-1])
    e = nav_errors(r, truth)
    assert e.att.shape == r.vel_n.shape


# ------------------------------------------------------------------ bad input
def _static(n=20):
    truth = sim.static(n / 10, 10.0, LAT)
    return truth.dtheta, truth.dv, dict(att0=(0, 0, 0), vel0=(0, 0, 0), pos0=(LAT, 0, 0))


def test_nan_increment_rejected():
    dth, dvv, init = _static()
    dth = dth.copy()
    dth[5, 1] = np.nan
    with pytest.raises(ValueError, match="dtheta must be finite"):
        navigate(dth, dvv, 0.1, **init)
    dth, dvv, init = _static()
    dvv = dvv.copy()
    dvv[3, 2] = np.inf
    with pytest.raises(ValueError, match="dv must be finite"):
        navigate(dth, dvv, 0.1, **init)
    with pytest.raises(ValueError, match="pos0 must be finite"):
        navigate(dth, dth, 0.1, att0=(0, 0, 0), vel0=(0, 0, 0), pos0=(np.nan, 0, 0))


def test_inconsistent_lengths_rejected():
    dth, dvv, init = _static()
    with pytest.raises(ValueError, match="dv must have the same shape"):
        navigate(dth, dvv[:-2], 0.1, **init)
    with pytest.raises(ValueError, match="multiple of n_samples"):
        navigate(dth[:-1], dvv[:-1], 0.1, n_samples=2, **init)


def test_non_positive_interval_rejected():
    dth, dvv, init = _static()
    with pytest.raises(ValueError, match="dt must be > 0"):
        navigate(dth, dvv, 0.0, **init)
    with pytest.raises(ValueError, match="dt must be > 0"):
        navigate(dth, dvv, -0.1, **init)


def test_pole_latitude_rejected():
    dth, dvv, init = _static()
    init["pos0"] = (np.pi / 2, 0.0, 0.0)
    with pytest.raises(ValueError, match="pos0 latitude is at .* pole"):
        navigate(dth, dvv, 0.1, **init)


def test_bad_options_rejected():
    dth, dvv, init = _static()
    with pytest.raises(ValueError, match="vertical must be one of"):
        navigate(dth, dvv, 0.1, vertical="baro", **init)
    with pytest.raises(ValueError, match="coning must be one of"):
        navigate(dth, dvv, 0.1, coning="fast", **init)
    with pytest.raises(ValueError, match="n_samples must be 1..5"):
        navigate(dth, dvv, 0.1, n_samples=10, **init)
    with pytest.raises(ValueError, match="att0 must be a quaternion"):
        navigate(dth, dvv, 0.1, att0=(0, 0), vel0=(0, 0, 0), pos0=(LAT, 0, 0))
    with pytest.raises(TypeError, match="imu must have"):
        navigate_truth(object(), sim.static(1.0, 10.0, LAT))


def test_degrees_are_recognised():
    """Angles only plausible in degrees (issue 10 item 5) get a message that says so."""
    dth, dvv, init = _static()
    with pytest.raises(ValueError, match="att0 .*looks like degrees"):
        navigate(dth, dvv, 0.1, att0=(0.0, 0.0, 45.0), vel0=(0, 0, 0), pos0=(LAT, 0, 0))
    with pytest.raises(ValueError, match="pos0 latitude .*looks like degrees"):
        navigate(dth, dvv, 0.1, att0=(0, 0, 0), vel0=(0, 0, 0), pos0=(34.0, 0, 0))
    with pytest.raises(ValueError, match="pos0 longitude .*looks like degrees"):
        navigate(dth, dvv, 0.1, att0=(0, 0, 0), vel0=(0, 0, 0), pos0=(LAT, 108.9, 0))
    with pytest.raises(ValueError, match="looks like degrees"):
        navigate_reference(dth, dvv, 0.1, att0=(0, 0, 0), vel0=(0, 0, 0), pos0=(34.0, 0, 0))
    # radians at the edge of the plausible range are accepted
    navigate(dth, dvv, 0.1, att0=(0.0, 0.0, 6.2), vel0=(0, 0, 0), pos0=(1.5, 0, 0))


def test_reference_bad_input():
    dth, dvv, init = _static()
    with pytest.raises(ValueError, match="runs one navigation"):
        navigate_reference(np.stack([dth, dth]), np.stack([dvv, dvv]), 0.1, **init)
    with pytest.raises(ValueError, match="dtheta must be finite"):
        navigate_reference(np.full_like(dth, np.nan), dvv, 0.1, **init)
