"""The fast kernels of the QP tick, the polyhedron and the prediction against
independent computations: the one-pass kinematics against the two separate
Drake queries, the float 3x3 inverse and W_crb against numpy's inverse, the
cond(J J^T) bound against the eigenvalues, JointAccelerationBounds against
the per-joint formulas of its docstring in plain Python, the cached
PolyhedronTemplate against the polyhedron's defining inequalities, and the
damped least-squares solve against the explicit damped pseudo-inverse."""

import dataclasses
import math

import numpy as np
import pytest

from impact_drake.impact.aware_constraints import JointAccelerationBounds
from impact_drake.impact.impulses import SeparatingVelocityError
from impact_drake.impact.inverse_inertia import rigid_body_inverse_inertia_unchecked
from impact_drake.impact.linalg import damped_least_squares, skew, symmetric_3x3_inverse
from impact_drake.impact.polyhedron import friction_cone_generators
from impact_drake.impact.polyhedron_parameters import PolyhedronParameters
from impact_drake.impact.predictions import SingularConfigurationError, task_space_jump_map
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
    with pytest.raises(ValueError, match="not positive definite"):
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
