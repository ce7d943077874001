"""Tests for impact_drake.impact.aware_constraints: the QP paper's constraints
(eqs. 2, 29-33) as linear rows, checked against the polyhedron module and
against brute force over the polyhedron's vertices."""

import numpy as np
import pytest

from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact import aware_constraints as rows
from impact_drake.impact.polyhedron import (
    ImpulsePolyhedron, friction_cone_generators, vertex_coefficients)
from impact_drake.impact.projections import impulse_to_joint_velocity, impulse_to_torque
from impact_drake.impact.predictions import SingularConfigurationError, task_space_jump_map

DT = 0.001
W = np.array([[0.6, 0.1, 0.05],
              [0.1, 0.4, -0.08],
              [0.05, -0.08, 0.9]])
NORMAL = np.array([0.0, 0.0, 1.0])
MU = 0.279
RESTITUTION = (0.0, 0.3)
J = np.array([[0.1, -0.5, 0.2, 0.3, -0.1, 0.05, 0.0],
              [0.6, 0.1, -0.3, 0.1, 0.2, -0.05, 0.01],
              [0.0, 0.4, 0.1, -0.5, 0.1, 0.1, 0.0]])
N_JOINTS = 7


def satisfied(block, x, tol=1e-9):
    value = block.A @ x
    return bool(np.all(value >= block.lower - tol) and np.all(value <= block.upper + tol))


def test_joint_box_is_the_acceleration_limit_far_from_the_limits():
    lb, ub = rows.joint_acceleration_bounds(
        np.zeros(3), np.zeros(3), (-np.ones(3), np.ones(3)), (-2 * np.ones(3), 2 * np.ones(3)),
        15.0, DT)
    np.testing.assert_allclose(lb, -15.0)
    np.testing.assert_allclose(ub, 15.0)


def test_joint_box_keeps_the_velocity_limit():
    v = np.array([2.0, 1.99, -2.0])
    lb, ub = rows.joint_acceleration_bounds(
        np.zeros(3), v, (-np.ones(3), np.ones(3)), (-2 * np.ones(3), 2 * np.ones(3)), 15.0, DT)
    np.testing.assert_allclose(v + ub * DT, [2.0, 2.0, -2.0 + 15.0 * DT], atol=1e-12)
    np.testing.assert_allclose(v + lb * DT, [2.0 - 15.0 * DT, 1.99 - 15.0 * DT, -2.0],
                               atol=1e-12)


def test_driving_into_a_position_limit_at_the_box_never_crosses_it():
    """Forward invariance of the discrete scheme: always accelerate as hard as
    the box allows toward the upper limit, integrate v+ = v + a dt,
    q+ = q + v+ dt, and the joint stops at the limit."""
    q_limits, v_limits, a_max = (np.array([-1.0]), np.array([0.3])), (-np.array([2.0]),
                                                                       np.array([2.0])), 10.0
    q, v = np.array([0.0]), np.array([0.0])
    for _ in range(3000):
        lb, ub = rows.joint_acceleration_bounds(q, v, q_limits, v_limits, a_max, DT)
        assert lb[0] <= ub[0] and -a_max <= lb[0] and ub[0] <= a_max
        v = v + ub * DT
        q = q + v * DT
        assert q[0] <= 0.3 + 1e-12 and abs(v[0]) <= 2.0 + 1e-12
    assert q[0] > 0.29  # it does get there
    assert abs(v[0]) < 0.05


def test_joint_box_outside_the_safe_set_is_full_braking_not_empty():
    # Past the upper position limit and moving further at the velocity limit.
    lb, ub = rows.joint_acceleration_bounds(
        np.array([1.01]), np.array([2.0]), (-np.ones(1), np.ones(1)),
        (-2 * np.ones(1), 2 * np.ones(1)), 15.0, DT)
    assert lb[0] == pytest.approx(-15.0) and ub[0] == pytest.approx(-15.0)


def test_torque_rows_are_eq_2():
    rng = np.random.default_rng(0)
    B = rng.normal(size=(N_JOINTS, N_JOINTS))
    M = B @ B.T + N_JOINTS * np.eye(N_JOINTS)
    h = rng.normal(size=N_JOINTS)
    effort = np.full(N_JOINTS, 5.0)
    block = rows.torque_limit_rows(M, h, effort, num_lambda=3)
    for tau in (effort, -effort, 0.5 * effort):
        qdd = np.linalg.solve(M, tau - h)
        assert satisfied(block, np.concatenate([qdd, rng.uniform(size=3)]))
    qdd = np.linalg.solve(M, 1.01 * effort - h)
    assert not satisfied(block, np.concatenate([qdd, np.zeros(3)]))


def test_restitution_planes_are_the_polyhedron_for_the_predicted_v_n():
    """Eq. 33: with v_n^- = c0 + g . q_ddot, the two rows hold for
    iota = K lambda (lambda >= 0) exactly when iota is in the polyhedron
    built for that v_n^- (eq. 12)."""
    rng = np.random.default_rng(1)
    K = friction_cone_generators(NORMAL, None, MU, 8)
    v = rng.normal(size=N_JOINTS) * 0.1
    v -= np.linalg.pinv(J) @ ((NORMAL @ J @ v + 0.1) * NORMAL)  # v_n = -0.1 m/s
    J_n = NORMAL @ J
    c0, g = rows.normal_velocity_prediction(J_n, v, 0.02, DT)
    block = rows.restitution_plane_rows(NORMAL @ W @ K, c0, g, RESTITUTION)
    inside = outside = 0
    for _ in range(400):
        qdd = rng.normal(size=N_JOINTS) * 5.0
        v_n = c0 + g @ qdd
        lam = rng.uniform(size=8)  # scaled to a normal velocity jump of (1 + c) |v_n|
        lam *= (1.0 + rng.uniform(-0.2, 0.5)) * abs(v_n) / (NORMAL @ W @ K @ lam)
        x = np.concatenate([qdd, lam])
        if v_n >= 0:  # no polyhedron; the rows admit lambda = 0 only at v_n = 0
            assert not satisfied(block, x) or np.allclose(lam, 0)
            continue
        poly = ImpulsePolyhedron.build(W, NORMAL, v_n * NORMAL, MU, RESTITUTION)
        in_poly = poly.contains(K @ lam, tol=1e-9)
        assert satisfied(block, x) == in_poly
        inside += in_poly
        outside += not in_poly
    assert inside > 10 and outside > 10


def test_unit_speed_vertices_are_the_rays_cut_by_the_planes():
    """Eqs. 10-12 per unit approach speed: row i (ring c) lies on ray k_i and
    on the plane n^T W x = 1 + c."""
    K = friction_cone_generators(NORMAL, None, MU, 8)
    C = vertex_coefficients(W, NORMAL, K, RESTITUTION)
    assert C.shape == (16, 3)
    for ring, c in enumerate(RESTITUTION):
        rows_c = C[8 * ring:8 * (ring + 1)]
        np.testing.assert_allclose(rows_c @ W.T @ NORMAL, 1.0 + c, rtol=1e-12)
        scale = np.einsum("ij,ji->i", rows_c, K) / np.einsum("ij,ij->j", K, K)
        assert np.all(scale > 0)
        np.testing.assert_allclose(rows_c, scale[:, None] * K.T, rtol=1e-12, atol=1e-15)


def test_unit_speed_vertices_reject_an_unbounded_set():
    K = friction_cone_generators(NORMAL, None, 50.0, 8)  # rays almost tangential
    W_skew = np.array([[1.0, 0.0, 0.9], [0.0, 1.0, 0.0], [0.9, 0.0, 1.0]])
    with pytest.raises(ImpactValueError, match="unbounded"):
        vertex_coefficients(W_skew, NORMAL, K, RESTITUTION)


def test_vertex_form_is_the_template_at_every_vertex():
    """Robust form: a q_ddot satisfies the rows exactly when eqs. 29 and 30
    hold at all 2N vertices of the polyhedron at v_n^- = c0 + g . q_ddot."""
    rng = np.random.default_rng(2)
    K = friction_cone_generators(NORMAL, None, MU, 8)
    C = vertex_coefficients(W, NORMAL, K, RESTITUTION)
    J_dq = impulse_to_joint_velocity(J, W)
    J_tau = impulse_to_torque(J)
    v = np.full(N_JOINTS, 0.3)
    v -= np.linalg.pinv(J) @ ((NORMAL @ J @ v + 0.1) * NORMAL)  # v_n = -0.1 m/s
    c0, g = rows.normal_velocity_prediction(NORMAL @ J, v, 0.0, DT)
    v_max = np.full(N_JOINTS, 0.5)
    tau_max = np.full(N_JOINTS, 12.0)
    velocity = rows.vertex_form_rows(v, DT * np.eye(N_JOINTS), J_dq @ C.T, c0, g,
                                     -v_max, v_max, 0)
    torque = rows.vertex_form_rows(np.zeros(N_JOINTS), np.zeros((N_JOINTS, N_JOINTS)),
                                   J_tau @ C.T, c0, g, -tau_max, tau_max, 0)
    agree = {True: 0, False: 0}
    for _ in range(300):
        qdd = rng.normal(size=N_JOINTS) * 40.0
        speed = -(c0 + g @ qdd)
        if speed < 0:
            continue
        vertices = speed * C
        post_velocity = (v + DT * qdd)[None, :] + vertices @ J_dq.T
        brute = bool(np.all(np.abs(post_velocity) <= v_max + 1e-9)
                     and np.all(np.abs(vertices @ J_tau.T) <= tau_max + 1e-9))
        assert (satisfied(velocity, qdd) and satisfied(torque, qdd)) == brute
        agree[brute] += 1
    assert agree[True] > 10 and agree[False] > 10


def test_approach_speed_row_is_the_vertex_rows_of_eqs_30_32():
    """The merged row admits exactly the q_ddot the 2 m vertex rows (d_qdd = 0)
    admit, for any sign of the approach speed, with d != 0 (eqs. 31-32) and
    rows whose extremes have either sign or are zero."""
    rng = np.random.default_rng(4)
    m, agree = 9, {True: 0, False: 0}
    for _ in range(100):
        E = rng.normal(size=(m, 16)) * rng.uniform(0.5, 200.0)
        E[0] = np.abs(E[0])   # a row whose vertex jumps are all positive
        E[1] = -np.abs(E[1])  # and one all negative
        E[2] = 0.0            # a quantity the impact does not change
        d = rng.normal(size=m) * 0.1
        limit = np.abs(d) + rng.uniform(0.5, 20.0, m)
        c0, g = float(rng.uniform(-0.3, 0.1)), rng.normal(size=N_JOINTS) * DT
        full = rows.vertex_form_rows(d, np.zeros((m, N_JOINTS)), E, c0, g, -limit, limit, 0)
        merged = rows.approach_speed_row(d, E, c0, g, -limit, limit)
        assert merged.A.shape == (1, N_JOINTS)
        np.testing.assert_array_equal(merged.normal_velocity_coefficient, [1.0])
        for _ in range(50):
            qdd = rng.normal(size=N_JOINTS) * 10.0 ** rng.uniform(1.0, 4.0)
            margin = np.concatenate([full.A @ qdd - full.lower, full.upper - full.A @ qdd])
            if np.min(np.abs(margin)) < 1e-9:
                continue  # on a boundary: rounding decides
            verdict = satisfied(full, qdd, tol=0.0)
            assert satisfied(merged, qdd, tol=0.0) == verdict
            agree[verdict] += 1
    assert agree[True] > 100 and agree[False] > 100


@pytest.mark.parametrize("change", ["empty interval", "zero jump out of bounds", "nan"])
def test_approach_speed_row_refuses_bounds_no_speed_meets(change):
    E, d, limit = np.ones((2, 4)), np.zeros(2), np.ones(2)
    lower, upper = -limit, limit.copy()
    if change == "empty interval":  # s <= -1 and s >= 1 on one row
        lower, upper = np.array([1.0, -1.0]), np.array([-1.0, 1.0])
    elif change == "zero jump out of bounds":
        E[0], d[0] = 0.0, 2.0
    else:
        E[1, 2] = np.nan
    with pytest.raises(ImpactValueError, match="admit no approach speed"):
        rows.approach_speed_row(d, E, -0.1, np.ones(N_JOINTS) * DT, lower, upper)


def test_lambda_form_is_eq_29_for_one_impulse():
    """Eq. 29 written out: -v_max <= q_dot + dt q_ddot + J^T (J J^T)^-1 W K lambda
    <= v_max, against the rows' verdict on random (q_ddot, lambda) near the
    boundary, with a non-zero q_dot and dt I (the terms the template adds)."""
    rng = np.random.default_rng(3)
    K = friction_cone_generators(NORMAL, None, MU, 8)
    J_dq = J.T @ np.linalg.inv(J @ J.T) @ W
    v = rng.normal(size=N_JOINTS) * 0.3
    v_max = np.full(N_JOINTS, 1.0)
    block = rows.lambda_form_rows(v, DT * np.eye(N_JOINTS), impulse_to_joint_velocity(J, W) @ K,
                                  -v_max, v_max)
    verdicts = {True: 0, False: 0}
    for _ in range(400):
        qdd = rng.normal(size=N_JOINTS) * 150.0
        lam = rng.uniform(size=8) * 0.05
        post = v + DT * qdd + J_dq @ K @ lam
        expected = bool(np.all(np.abs(post) <= v_max))
        assert satisfied(block, np.concatenate([qdd, lam])) == expected
        verdicts[expected] += 1
    assert verdicts[True] > 20 and verdicts[False] > 20


def test_vertex_extremes_are_the_polyhedron_torque_bounds():
    K = friction_cone_generators(NORMAL, None, MU, 8)
    C = vertex_coefficients(W, NORMAL, K, RESTITUTION)
    speed = 0.2
    poly = ImpulsePolyhedron.build(W, NORMAL, -speed * NORMAL, MU, RESTITUTION)
    expected = np.abs(poly.torque_vertices(J)).max(axis=0)
    np.testing.assert_allclose(
        rows.vertex_extremes(np.zeros(N_JOINTS), impulse_to_torque(J) @ C.T, speed),
        expected, rtol=1e-12)


def test_per_tick_jump_map_rejects_a_singular_jacobian():
    W = np.diag([0.2, 0.3, 0.25])
    singular = np.vstack([J[:2], J[0]])
    with pytest.raises(SingularConfigurationError, match="singular"):
        task_space_jump_map(singular, W)


def test_the_jerk_box_narrows_the_acceleration_box_and_never_empties_it():
    """jerk_limited_box: |q_ddot - last| <= j dt inside [lower, upper]; where the
    two do not meet, the acceleration box wins (the nearest of its ends)."""
    lower, upper = np.array([-15.0, -7.5, 2.0]), np.array([15.0, 7.5, 3.0])
    last, jerk = np.array([0.0, 7.0, -5.0]), np.array([7500.0, 3750.0, 5000.0])
    rows.jerk_limited_box(lower, upper, last, jerk, 0.001)
    np.testing.assert_allclose(lower, [-7.5, 3.25, 2.0])
    np.testing.assert_allclose(upper, [7.5, 7.5, 2.0])
    assert np.all(lower <= upper)
