"""The fast kernels of the QP tick, the polyhedron and the prediction against
independent computations: the one-pass kinematics against the two separate
Drake queries, the float 3x3 inverse and W_crb against numpy's inverse, the
cond(J J^T) bound against the eigenvalues, JointAccelerationBounds against
the per-joint formulas of its docstring in plain Python, the cached
PolyhedronTemplate against the polyhedron's defining inequalities, the
damped least-squares solve against the explicit damped pseudo-inverse, and
the polyhedron snapshot and the three predictions against the papers'
equations written out with numpy's solves."""

import dataclasses
import math

import numpy as np
import pytest

from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.aware_constraints import JointAccelerationBounds
from impact_drake.impact.impulses import (
    SeparatingVelocityError, classical_impulse_unchecked, normal_impulse_unchecked)
from impact_drake.impact.inverse_inertia import (
    cholesky_solve_3x3, rigid_body_inverse_inertia_unchecked)
from impact_drake.impact.linalg import (
    damped_least_squares, skew, symmetric_3x3_inverse, unit_vector)
from impact_drake.impact.polyhedron import ImpulsePolyhedron, friction_cone_generators
from impact_drake.impact.projections import PROJECTIONS, project_polyhedron
from impact_drake.impact.polyhedron_parameters import PolyhedronParameters
from impact_drake.impact.predictions import (
    SingularConfigurationError, predict_jumps, predict_task_space_unchecked, task_space_jump_map)
from impact_drake.impact_point import CalcPolyhedronSnapshot
from impact_drake.robot import CalcFrameKinematics
from impact_drake.scene import MakeScene


@pytest.fixture(scope="module")
def model(experiment):
    return MakeScene(experiment).controller_model


def random_spd(rng, scale=1.0):
    A = rng.normal(size=(3, 3))
    return scale * (A @ A.T + 0.5 * np.eye(3))


def test_one_pass_kinematics_equal_the_two_queries(model, rng=np.random.default_rng(3)):
    plant, context = model.plant, model.plant.CreateDefaultContext()
    for _ in range(5):
        plant.SetPositions(context, rng.uniform(-1.5, 1.5, 7))
        plant.SetVelocities(context, rng.normal(size=7))
        point, tool = model.impact_model.CalcFromContextWithFrame(context, model.tool_frame)
        separate = model.impact_model.CalcFromContext(context)
        frame = CalcFrameKinematics(plant, context, model.tool_frame)
        for name in ("J", "Jdot_v", "contact_point_W", "M", "inertia_com_W", "com_W"):
            np.testing.assert_allclose(getattr(point, name), getattr(separate, name),
                                       rtol=1e-12, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(tool.J, frame.J, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(tool.Jdot_v, frame.Jdot_v, rtol=1e-12, atol=1e-12)
        assert tool.X_WF.IsNearlyEqualTo(frame.X_WF, 1e-12)


def test_one_pass_kinematics_refuse_a_frame_away_from_the_contact_point(model):
    context = model.plant.CreateDefaultContext()
    link = model.plant.GetBodyByName("panda_link5").body_frame()
    with pytest.raises(ValueError, match="not at the contact point"):
        model.impact_model.CalcFromContextWithFrame(context, link)


def test_symmetric_3x3_inverse_and_float_w_crb(rng=np.random.default_rng(4)):
    for _ in range(50):
        A = random_spd(rng, 10.0 ** rng.uniform(-3, 3))
        inverse, det = symmetric_3x3_inverse(A)
        np.testing.assert_allclose(inverse, np.linalg.inv(A), rtol=1e-10)
        assert det == pytest.approx(np.linalg.det(A), rel=1e-10)
        mass, r = rng.uniform(0.5, 20.0), rng.normal(size=3)
        expected = np.eye(3) / mass - skew(r) @ np.linalg.inv(A) @ skew(r)  # eq. 20
        W = rigid_body_inverse_inertia_unchecked(mass, A, r)
        np.testing.assert_allclose(W, expected, rtol=1e-10, atol=1e-12 * np.abs(expected).max())
        assert np.array_equal(W, W.T)
    not_positive = np.diag([1.0, -1.0, -1.0])  # det > 0, second minor < 0
    with pytest.raises(ImpactValueError, match="not positive definite"):
        rigid_body_inverse_inertia_unchecked(1.0, not_positive, np.ones(3))


def test_jump_map_condition_bound_agrees_with_the_eigenvalues(rng=np.random.default_rng(5)):
    W = random_spd(rng)
    for condition in (1e2, 1e6, 0.5e8, 2e8, 1e12):
        U, _, Vt = np.linalg.svd(rng.normal(size=(3, 7)), full_matrices=False)
        J = U @ np.diag([1.0, 0.7, 1.0 / math.sqrt(condition)]) @ Vt  # cond(J J^T) = condition
        eigenvalues = np.linalg.eigvalsh(J @ J.T)
        if eigenvalues[-1] / eigenvalues[0] > 1e8:
            with pytest.raises(SingularConfigurationError):
                task_space_jump_map(J, W)
        else:
            np.testing.assert_allclose(task_space_jump_map(J, W),
                                       J.T @ np.linalg.solve(J @ J.T, W), rtol=1e-6,
                                       atol=1e-9 * condition)


def reference_bounds(q, v, limits, a, dt, fraction=0.5):
    """The docstring of joint_acceleration_bounds, joint by joint, in floats."""
    lb, ub = [], []
    for i in range(len(q)):
        q_lo, q_hi, v_lo, v_hi = (limit[i] for limit in limits)
        q_next = q[i] + v[i] * dt
        v_up = min(v_hi, math.sqrt(2 * fraction * a * max(q_hi - q_next, 0.0)))
        v_down = max(v_lo, -math.sqrt(2 * fraction * a * max(q_next - q_lo, 0.0)))
        upper = max(min((v_up - v[i]) / dt, (q_hi - q_next) / dt**2, a), -a)
        lower = min(max((v_down - v[i]) / dt, (q_lo - q_next) / dt**2, -a), a)
        if lower > upper:
            lower = upper = 0.5 * (lower + upper)
        lb.append(lower)
        ub.append(upper)
    return np.array(lb), np.array(ub)


def test_joint_acceleration_bounds_follow_the_per_joint_formulas(rng=np.random.default_rng(6)):
    q_lo, q_hi = -rng.uniform(0.5, 3, 7), rng.uniform(0.5, 3, 7)
    v_lo, v_hi = -rng.uniform(0.5, 2.5, 7), rng.uniform(0.5, 2.5, 7)
    q_lo[0], q_hi[1] = -np.inf, np.inf
    bounds = JointAccelerationBounds((q_lo, q_hi), (v_lo, v_hi), 15.0, 1e-3)
    for _ in range(300):
        q, v = rng.normal(size=7) * 2, rng.normal(size=7) * 2
        lb, ub = bounds(q, v)
        expected = reference_bounds(q, v, (q_lo, q_hi, v_lo, v_hi), 15.0, 1e-3)
        np.testing.assert_allclose(lb, expected[0], rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(ub, expected[1], rtol=1e-12, atol=1e-9)
        assert np.all(lb <= ub)


def test_cached_polyhedron_template_follows_its_parameters(rng=np.random.default_rng(7)):
    """Two parameter sets through the cache: each polyhedron has its own cone,
    and every vertex lies on its ray's restitution plane inside the cone."""
    class Kinematics:  # what CalcPolyhedronSnapshot reads of ImpactPointKinematics
        mass, com_W, contact_point_W = 3.0, np.zeros(3), np.array([0.3, -0.1, 0.5])
        inertia_com_W = random_spd(rng, 0.1)
        J = rng.normal(size=(3, 7))
        com_to_contact_W = contact_point_W - com_W

    normal, v_minus = np.array([-1.0, 0.0, 0.0]), np.array([0.4, 0.05, -0.02])
    first = PolyhedronParameters(friction=0.3, restitution=(0.0, 0.2), num_generators=6)
    second = dataclasses.replace(first, friction=0.8, num_generators=10)
    for parameters in (first, second, first):
        poly = CalcPolyhedronSnapshot(Kinematics, normal, v_minus, parameters).polyhedron
        np.testing.assert_allclose(poly.generators, friction_cone_generators(
            normal, None, parameters.friction, parameters.num_generators), rtol=1e-15)
        W, v_n = poly.W, float(normal @ v_minus)
        N = parameters.num_generators
        for c, ring in zip(parameters.restitution, (poly.vertices[:N], poly.vertices[N:])):
            # v_n^+ = v_n + n^T W iota = -c v_n on each ring (eqs. 10-11)
            np.testing.assert_allclose(v_n + ring @ W @ normal, -c * v_n, rtol=1e-12,
                                       atol=1e-12 * abs(v_n))
        assert all(poly.contains(vertex) for vertex in poly.vertices)
    with pytest.raises(SeparatingVelocityError):
        CalcPolyhedronSnapshot(Kinematics, normal, -v_minus, first)


def test_damped_least_squares_without_damping_of_a_rank_deficient_J_raises():
    """A zero row makes J J^T exactly singular: like numpy.linalg.solve, it
    raises LinAlgError; any damping > 0 makes it solvable."""
    J = np.random.default_rng(3).normal(size=(6, 7))
    J[5] = 0.0
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        damped_least_squares(J, np.ones(6), damping=0.0)
    x = damped_least_squares(J, np.ones(6))
    np.testing.assert_allclose(J[:5] @ x, np.ones(5), atol=1e-6)


def test_damped_least_squares_equals_the_explicit_damped_pseudo_inverse(
        rng=np.random.default_rng(8)):
    for _ in range(10):
        J, b = rng.normal(size=(6, 7)), rng.normal(size=6)
        explicit = J.T @ np.linalg.inv(J @ J.T + 1e-8 * np.eye(6))
        np.testing.assert_allclose(damped_least_squares(J, b), explicit @ b, rtol=1e-9,
                                   atol=1e-12)


def random_approach(rng, normal):
    """A pre-impact velocity with n . v in [-0.5, -0.05] and a tangential part."""
    v = rng.normal(size=3) * 0.2
    return v - (normal @ v + rng.uniform(0.05, 0.5)) * normal


def assert_close(actual, expected, name):
    """Equal to 1e-12 of the largest entry of `expected`."""
    expected = np.asarray(expected, float)
    np.testing.assert_allclose(actual, expected, rtol=1e-12,
                               atol=1e-12 * np.abs(expected).max(), err_msg=name)


def robot_states(model, rng, count=6):
    plant, context = model.plant, model.plant.CreateDefaultContext()
    for _ in range(count):
        plant.SetPositions(context, rng.uniform(-1.2, 1.2, 7))
        plant.SetVelocities(context, rng.normal(size=7))
        yield model.impact_model.CalcFromContext(context)


@pytest.mark.parametrize("inverse_inertia", ["crb", "gm"])
def test_polyhedron_snapshot_follows_the_papers_equations(model, inverse_inertia,
                                                          rng=np.random.default_rng(9)):
    """CalcPolyhedronSnapshot against the QP paper's eqs. 10-18 (and the jump
    paper's eqs. 20, 22) written out with numpy's solves, ray by ray."""
    parameters = PolyhedronParameters(friction=0.4, restitution=(0.1, 0.3), num_generators=7,
                                      inverse_inertia=inverse_inertia)
    normal = np.array([0.6, 0.0, 0.8])
    for k in robot_states(model, rng):
        v_minus = random_approach(rng, normal)
        snapshot = CalcPolyhedronSnapshot(k, normal, v_minus, parameters)
        poly, projections = snapshot.polyhedron, snapshot.projections
        r = k.contact_point_W - k.com_W
        W = (np.eye(3) / k.mass - skew(r) @ np.linalg.inv(k.inertia_com_W) @ skew(r)
             if inverse_inertia == "crb" else k.J @ np.linalg.solve(k.M, k.J.T))
        assert_close(poly.W, W, "W (eq. 20 / 22)")
        K = friction_cone_generators(normal, None, parameters.friction, 7)
        v_n = normal @ v_minus
        vertices = np.array([-(1.0 + c) * v_n / (normal @ W @ K[:, i]) * K[:, i]
                             for c in parameters.restitution for i in range(7)])  # eqs. 10-12
        assert_close(poly.vertices, vertices, "vertices")
        w = W.T @ normal
        assert_close(poly.A[7:], [-w / np.linalg.norm(w), w / np.linalg.norm(w)], "planes A")
        assert_close(poly.b, np.r_[np.zeros(7), np.array([1.0 + 0.1, -(1.0 + 0.3)]) * v_n
                                   / np.linalg.norm(w)], "b")
        f = parameters.peak_factor / parameters.impact_duration
        jump_map = k.J.T @ np.linalg.solve(k.J @ k.J.T, W)
        expected = {"velocity_jump_vertices": vertices @ W.T,                 # eq. 13
                    "force_vertices": f * vertices,                           # eq. 14
                    "dq_vertices": vertices @ jump_map.T,                     # eq. 15
                    "torque_vertices": f * vertices @ k.J,                    # eq. 16
                    "com_velocity_vertices": vertices / k.mass,               # eq. 17
                    "angular_momentum_vertices": np.cross(r, vertices)}       # eq. 18
        for name, value in expected.items():
            assert_close(getattr(projections, name), value, name)
            assert not getattr(projections, name).flags.writeable


def test_predict_jumps_follow_the_papers_equations(model, rng=np.random.default_rng(10)):
    """predict_jumps (and the CRB chain `bench` times) against eqs. 5-6, 12,
    17, 20-23 written out with numpy's solves."""
    normal = np.array([0.0, -0.6, 0.8])
    for k in robot_states(model, rng):
        v_minus, c_r = random_approach(rng, normal), rng.uniform(0.0, 0.5)
        r = k.contact_point_W - k.com_W
        W_crb = np.eye(3) / k.mass - skew(r) @ np.linalg.inv(k.inertia_com_W) @ skew(r)
        p = predict_jumps(k.M, k.J, W_crb, normal, v_minus, c_r)
        W_gm = k.J @ np.linalg.solve(k.M, k.J.T)                              # eq. 22
        iota_c = np.linalg.solve(W_gm, -(1.0 + c_r) * v_minus)                # eq. 5
        iota_gm, iota_crb = (-(1.0 + c_r) * (normal @ v_minus) / (normal @ W @ normal) * normal
                             for W in (W_gm, W_crb))                          # eq. 12
        jump = lambda W, iota: k.J.T @ np.linalg.solve(k.J @ k.J.T, W @ iota)  # eq. 17
        expected = {"W_gm": W_gm, "impulse_classical": iota_c, "impulse_gm": iota_gm,
                    "impulse_crb": iota_crb,
                    "dq_classical": np.linalg.solve(k.M, k.J.T @ iota_c),     # eq. 6
                    "dq_gm": jump(W_gm, iota_gm), "dq_crb": jump(W_crb, iota_crb)}
        for name, value in expected.items():
            assert_close(getattr(p, name), value, name)
        W = rigid_body_inverse_inertia_unchecked(k.mass, k.inertia_com_W, r)
        assert_close(predict_task_space_unchecked(
            k.J, W, normal_impulse_unchecked(W, normal, v_minus, c_r)), p.dq_crb, "dq_crb chain")
        measured = rng.normal(size=3)
        m = predict_jumps(k.M, k.J, W_crb, normal, v_minus, c_r, measured_impulse=measured)
        assert_close(m.dq_classical, np.linalg.solve(k.M, k.J.T @ measured), "measured dq_c")
        assert_close(m.dq_crb, jump(W_crb, measured), "measured dq_crb")


def test_cholesky_solve_3x3_equals_numpy_and_refuses_indefinite(rng=np.random.default_rng(11)):
    for _ in range(50):
        A, b = random_spd(rng, 10.0 ** rng.uniform(-3, 3)), rng.normal(size=3)
        np.testing.assert_allclose(cholesky_solve_3x3(A, b, "A"), np.linalg.solve(A, b),
                                   rtol=1e-10)
    for indefinite in (np.diag([-1.0, 1.0, 1.0]), np.diag([1.0, -1.0, 1.0]),
                       np.diag([1.0, 1.0, 0.0])):
        with pytest.raises(ImpactValueError, match="A is not positive definite"):
            cholesky_solve_3x3(indefinite, np.ones(3), "A")


def test_unchecked_impulses_raise_what_the_checked_ones_do():
    W, n = np.diag([0.2, 0.3, 0.4]), np.array([0.0, 0.0, 1.0])
    with pytest.raises(SeparatingVelocityError):
        normal_impulse_unchecked(W, n, np.array([0.0, 0.0, 0.1]), 0.0)
    with pytest.raises(ImpactValueError, match="not positive definite along the normal"):
        normal_impulse_unchecked(-W, n, np.array([0.0, 0.0, -0.1]), 0.0)
    with pytest.raises(ImpactValueError, match="not finite"):
        normal_impulse_unchecked(W * 1e-310, n, np.array([0.0, 0.0, -1e10]), 0.0)
    with pytest.raises(ImpactValueError, match="W_gm is not positive definite"):
        classical_impulse_unchecked(-W, np.ones(3), 0.0)


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning")
def test_projection_overflow_bound_holds_and_overflow_is_still_raised_at_once(
        rng=np.random.default_rng(12)):
    """The lazily computed projections: the bound project_polyhedron trusts
    is above every entry (and every intermediate product) it covers, and an
    overflow the bound cannot rule out is raised by project_polyhedron itself,
    naming the projection, as when all six were computed at once."""
    normal = np.array([0.0, 0.0, 1.0])
    for _ in range(20):
        W = (random_spd(rng, 0.1) + np.eye(3)) * 10.0 ** rng.uniform(-2, 1)
        J = rng.normal(size=(3, 7))
        poly = ImpulsePolyhedron.build(W, normal, random_approach(rng, normal), 0.5)
        mass, com, contact = rng.uniform(0.5, 20.0), rng.normal(size=3), rng.normal(size=3)
        projections = project_polyhedron(poly, J, mass, com, contact, 2.0, 0.01)
        V, jump_map = poly.vertices, J.T @ np.linalg.solve(J @ J.T, W)
        largest = max(np.abs(value).max() for value in (
            V @ W.T, V @ W.T @ np.linalg.inv(J @ J.T), V @ jump_map.T, 200.0 * V,
            200.0 * V @ J, V / mass, np.cross(contact - com, V)))
        assert largest <= projections.overflow_bound()
        assert projections.as_dict().keys() == set(PROJECTIONS)
    poly = ImpulsePolyhedron.build(np.eye(3), normal, np.array([0.0, 0.0, -1e306]), 0.5)
    assert np.isfinite(poly.vertices).all()  # the polyhedron itself is representable
    with pytest.raises(ImpactValueError, match=r"^force_vertices: not finite \(overflow\)"):
        project_polyhedron(poly, J, 1.0, np.zeros(3), np.ones(3), 3.0, 0.018)
    with pytest.raises(ImpactValueError, match=r"^com_velocity_vertices: not finite \(overflow\)"):
        project_polyhedron(poly, J, 1e-10, np.zeros(3), np.ones(3), 1.0, 1.0)


def test_polyhedron_planes_computed_when_read_match_their_definition(
        rng=np.random.default_rng(13)):
    """A and b (read lazily) hold the cone's faces through the apex and the two
    planes of restitution: every vertex is on its ring's plane and inside."""
    normal = np.array([0.0, 0.6, 0.8])
    for _ in range(10):
        W = random_spd(rng, 0.1) + np.eye(3)  # coupled, but every ray reaches the planes
        poly = ImpulsePolyhedron.build(W, normal, random_approach(rng, normal), 0.6,
                                       restitution=(0.1, 0.4), num_generators=5)
        A, b = poly.A, poly.b
        assert A.shape == (7, 3) and b.shape == (7,) and not A.flags.writeable
        np.testing.assert_allclose(np.linalg.norm(A, axis=1), 1.0, rtol=1e-14)
        assert_close(A[:5], poly.faces, "faces")
        assert np.all(poly.generators.T @ A[:5].T <= 1e-12)  # every ray inside every face
        on_plane = A[5:] @ poly.vertices.T - b[5:, None]
        assert np.all(np.abs(on_plane[0, :5]) <= 1e-12 * np.abs(b).max())   # c_lo ring
        assert np.all(np.abs(on_plane[1, 5:]) <= 1e-12 * np.abs(b).max())   # c_hi ring
        assert all(poly.contains(vertex) for vertex in poly.vertices)


def test_unit_vector_of_a_3_vector_is_numpys_scaled_division_to_round_off():
    """The plain-float path against (v / s) / (||v / s|| s / s), s = max |v_i|,
    in numpy, on vectors from 1e-10 to 1e300, to 2 ulp (numpy 2.5's norm sums
    in another order than x x + y y + z z, so bit equality is numpy's
    version's, not the math's); and its refusals name the value."""
    rng = np.random.default_rng(17)
    for _ in range(5000):
        v = rng.normal(size=3) * 10.0 ** rng.uniform(-10, 300)
        s = np.max(np.abs(v))
        np.testing.assert_allclose(unit_vector(v), (v / s) / (s * np.linalg.norm(v / s) / s),
                                   rtol=4.5e-16, atol=0)
    for bad, words in (([0.0, 0.0, 0.0], "is zero"), ([1e-13, 0.0, 0.0], "is zero"),
                       ([np.nan, 1.0, 0.0], "not finite"), ([np.inf, 1.0, 0.0], "not finite")):
        with pytest.raises(ImpactValueError, match=f"normal .*{words}"):
            unit_vector(bad, "normal")
