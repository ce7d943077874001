"""The compiled (numba) path of the robust QP tick against its numpy path
(impact_drake/impact/compiled.py): the kernel against the numpy functions it
twins at random states, its refusals, and ImpactAwareQp with `compiled` on
and off on the recorded closed-loop ticks (tests/data/qp_ticks.npz)."""

import dataclasses

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RotationMatrix

from impact_drake.impact import COMPILED_KERNELS_AVAILABLE
from impact_drake.impact import aware_constraints as rows
from impact_drake.impact.inverse_inertia import rigid_body_inverse_inertia_unchecked
from impact_drake.impact.polyhedron import friction_cone_generators, vertex_coefficients
from impact_drake.impact.predictions import task_space_jump_map
from impact_drake.control.single_arm import ImpactAwareQp
from impact_drake.paths import DIAGRAMS_DIR
from impact_drake.robot import orientation_error_W
from impact_drake.scenario import LoadScenario, ResolvePolyhedronParameters
from impact_drake.scene import MakeScene

from conftest import QP_TICKS, flat, ticks

pytestmark = pytest.mark.skipif(
    not COMPILED_KERNELS_AVAILABLE,
    reason="numba is not installed (the `fast` and `test` extras install it)")

#: Same arithmetic in another order (loops instead of BLAS products).
RTOL, ATOL = 1e-12, 1e-12
N_JOINTS, DT, PEAK = 7, 1e-3, 3.0 / 0.018
NORMAL = np.array([-1.0, 0.0, 0.0])
RESTITUTION = (0.0, 0.3)


def random_state(rng):
    """A plausible contact: J (3 x 7), a positive-definite CRB inertia, p_cp."""
    J = rng.normal(0.0, 0.4, (3, N_JOINTS))
    L = rng.normal(0.0, 0.3, (3, 3))
    inertia = L @ L.T + 0.2 * np.eye(3)
    return J, float(rng.uniform(10.0, 20.0)), inertia, rng.normal(0.0, 0.5, 3)


def numpy_block(J, mass, inertia, r, K, v, c0, g, lower_maps, upper_maps):
    """The robust block exactly as ImpactAwareQp's numpy path builds it."""
    W = rigid_body_inverse_inertia_unchecked(mass, inertia, r)
    C = vertex_coefficients(W, NORMAL, K, RESTITUTION).T
    J_dq = task_space_jump_map(J, W)
    E = np.vstack([J_dq, J.T * PEAK]) @ C
    d = np.concatenate([v, np.zeros(N_JOINTS)])
    return rows.robust_form_rows(d, E, c0, g, lower_maps, upper_maps, DT), E, W, J_dq


def compiled_block(J, mass, inertia, r, K, v, c0, g, lower_maps, upper_maps):
    from impact_drake.impact import compiled
    m = 2 * N_JOINTS + 1  # eq. 29's vertex rows and eq. 30's approach-speed row
    out = rows.LinearRows(np.full((m, N_JOINTS), np.nan), np.full(m, np.nan),
                          np.full(m, np.nan), np.full(m, np.nan))
    E, W, J_dq = np.full((2 * N_JOINTS, 2 * K.shape[1]), np.nan), np.full((3, 3), np.nan), \
        np.full((N_JOINTS, 3), np.nan)
    polyhedron = compiled.RobustPolyhedron(
        normal=NORMAL, K=K, scales=1.0 + np.array(RESTITUTION), peak=PEAK, dt=DT,
        lower_maps=lower_maps, upper_maps=upper_maps)
    status = compiled.robust_aware_block(
        J, mass, inertia, r, v, c0, g, tuple(polyhedron),
        (out.A, out.lower, out.upper, out.normal_velocity_coefficient, E, W, J_dq))
    return status, out, E, W, J_dq


def test_the_kernel_writes_the_numpy_block_at_random_states():
    from impact_drake.impact import compiled
    rng = np.random.default_rng(7)
    K = friction_cone_generators(NORMAL, None, 0.3, 8, "outer")
    limits = np.concatenate([np.full(N_JOINTS, 2.175), [87.0] * 4 + [12.0] * 3])
    for _ in range(200):
        J, mass, inertia, r = random_state(rng)
        v, g = rng.normal(0.0, 0.5, N_JOINTS), DT * (NORMAL @ J)
        c0 = float(rng.uniform(-0.5, 0.0))
        args = (J, mass, inertia, r, K, v, c0, g, -limits, limits)
        expected, E, W, J_dq = numpy_block(*args)
        status, out, E_c, W_c, J_dq_c = compiled_block(*args)
        assert status == compiled.OK
        for a, b in ((out.A, expected.A), (out.lower, expected.lower),
                     (out.upper, expected.upper),
                     (out.normal_velocity_coefficient, expected.normal_velocity_coefficient),
                     (E_c, E), (W_c, W), (J_dq_c, J_dq)):
            np.testing.assert_allclose(a, b, rtol=RTOL, atol=ATOL * np.abs(b[np.isfinite(b)]).max())


def test_vertex_extremes_pair_is_vertex_extremes():
    from impact_drake.impact import compiled
    rng = np.random.default_rng(3)
    E, v_next = rng.normal(size=(2 * N_JOINTS, 16)), rng.normal(size=N_JOINTS)
    for speed in (0.0, 0.07, 0.4, -0.1):
        velocity, torque = np.empty(N_JOINTS), np.empty(N_JOINTS)
        compiled.vertex_extremes_pair(E, v_next, speed, velocity, torque)
        np.testing.assert_array_equal(velocity,
                                      rows.vertex_extremes(v_next, E[:N_JOINTS], speed))
        np.testing.assert_array_equal(torque,
                                      rows.vertex_extremes(np.zeros(N_JOINTS), E[N_JOINTS:],
                                                           speed))


def test_the_kernel_refuses_what_the_numpy_path_must_decide():
    """Each check returns its code instead of writing a block: a
    non-positive-definite inertia, a ray that never reaches the planes (n^T W
    k <= 0), a J J^T whose cheap conditioning bound exceeds 1e8, and torque
    bounds no approach speed meets (joint 1 without a lever, bound -1 N m)."""
    from impact_drake.impact import compiled
    rng = np.random.default_rng(11)
    K = friction_cone_generators(NORMAL, None, 0.3, 8, "outer")
    J, mass, inertia, r = random_state(rng)
    v, g, limits = np.zeros(N_JOINTS), DT * (NORMAL @ J), np.ones(2 * N_JOINTS)
    cases = {
        compiled.INERTIA_NOT_POSITIVE: dict(inertia=-inertia),
        compiled.RAY_NOT_REACHING: dict(K=-K),
        compiled.JACOBIAN_BOUND_EXCEEDED: dict(J=np.vstack([J[:2], J[1] * (1 + 1e-9)])),
        compiled.NO_APPROACH_SPEED: dict(J=np.hstack([np.zeros((3, 1)), J[:, 1:]]),
                                         upper_maps=np.where(np.arange(2 * N_JOINTS)
                                                             == N_JOINTS, -1.0, limits)),
    }
    for code, change in cases.items():
        args = dict(J=J, mass=mass, inertia=inertia, r=r, K=K, v=v, c0=-0.1, g=g,
                    lower_maps=-limits, upper_maps=limits)
        args.update(change)
        status = compiled_block(**args)[0]
        assert status == code, change


@pytest.fixture(scope="module")
def scene():
    return MakeScene(LoadScenario(DIAGRAMS_DIR / "experiment1.yaml"))


def make_qp(scene, compiled):
    base = LoadScenario(DIAGRAMS_DIR / "experiment1.yaml")
    config = dataclasses.replace(base.controller, solver="daqp", compiled=compiled)
    normal = scene.wall_normal_W
    return ImpactAwareQp(scene.controller_model, normal,
                         scene.wall_point_W + config.expected_wall_offset * normal,
                         base.initial_q, config, ResolvePolyhedronParameters(base))


def test_the_program_is_the_same_with_and_without_the_kernels(scene):
    """On the 104 recorded ticks (approach, aware with and without slack,
    detection, retract): the same program (Q, b, rows, box), solution and
    predictions; the compiled QP took the kernel's path on its aware ticks."""
    with np.load(QP_TICKS) as data:
        recorded = {key: data[key] for key in data.files}
    numpy_qp, compiled_qp = make_qp(scene, False), make_qp(scene, True)
    assert not numpy_qp.uses_compiled_kernels and compiled_qp.uses_compiled_kernels
    aware = 0
    for t in ticks(recorded, "robust_daqp"):
        inputs = (t["q"], t["v"], float(t["now"]), float(t["retract_start"]), t["warm_start"])
        expected, result = numpy_qp.Step(*inputs), compiled_qp.Step(*inputs)
        where = f"t = {float(t['now']):.3f} s"
        assert (result.solved, result.aware) == (expected.solved, expected.aware), where
        aware += result.aware
        for name in ("_Q", "_b", "_A", "_lower", "_upper", "_box_lower", "_box_upper"):
            np.testing.assert_allclose(getattr(compiled_qp, name), getattr(numpy_qp, name),
                                       rtol=RTOL, atol=1e-10, err_msg=f"{name}, {where}")
        np.testing.assert_allclose(result.x, expected.x, rtol=1e-9, atol=1e-9, err_msg=where)
        np.testing.assert_allclose(flat(result.predictions), flat(expected.predictions),
                                   rtol=1e-9, atol=1e-9, err_msg=where)
    assert aware >= 20


def test_a_refused_tick_is_the_numpy_paths(scene, monkeypatch):
    """When the block's kernel refuses (here: every tick), the block is planned
    by numpy and predicted from numpy's arrays: the tick without the kernels,
    to the task-cost kernel's rounding."""
    from impact_drake.impact import compiled
    with np.load(QP_TICKS) as data:
        recorded = {key: data[key] for key in data.files}
    numpy_qp, compiled_qp = make_qp(scene, False), make_qp(scene, True)
    calls = []

    def refuse(*args):
        calls.append(args)
        return compiled.JACOBIAN_BOUND_EXCEEDED

    monkeypatch.setattr(compiled, "robust_aware_block", refuse)
    for t in [t for t in ticks(recorded, "robust_daqp") if t["aware"]][:10]:
        inputs = (t["q"], t["v"], float(t["now"]), float(t["retract_start"]), t["warm_start"])
        expected, result = numpy_qp.Step(*inputs), compiled_qp.Step(*inputs)
        np.testing.assert_allclose(result.x, expected.x, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(flat(result.predictions), flat(expected.predictions),
                                   rtol=1e-9, atol=1e-9)
    assert len(calls) == 10


def test_joint_acceleration_bounds_kernel_is_the_numpy_bounds_bit_for_bit():
    """Inside, at and beyond the position and velocity limits (crossed boxes
    included), and with infinite limits."""
    from impact_drake.impact import compiled
    rng = np.random.default_rng(5)
    q_hi = np.array([2.9, 1.76, 2.9, -0.07, 2.9, 3.75, 2.9])
    q_lo = np.array([-2.9, -1.76, -2.9, -3.07, -2.9, -0.02, -2.9])
    v_hi = np.array([2.175] * 4 + [2.61] * 3)
    for limits in (((q_lo, q_hi), (-v_hi, v_hi)),
                   ((np.full(7, -np.inf), np.full(7, np.inf)), (-v_hi, v_hi))):
        numpy_bounds = rows.JointAccelerationBounds(*limits, 15.0, DT)
        crossed = 0
        for _ in range(2000):
            q = rng.uniform(q_lo - 0.05, q_hi + 0.05)
            v = rng.uniform(-1.2 * v_hi, 1.2 * v_hi)
            lower, upper = np.full(7, np.nan), np.full(7, np.nan)
            compiled.joint_acceleration_bounds(
                q, v, numpy_bounds.q_limit, numpy_bounds.v_limit,
                numpy_bounds.acceleration_limit, numpy_bounds.two_a_b, numpy_bounds.dt,
                lower, upper)
            expected = numpy_bounds(q, v)
            np.testing.assert_array_equal(lower, expected[0])
            np.testing.assert_array_equal(upper, expected[1])
            crossed += int(np.sum(lower == upper))
        assert crossed > 0 or np.isinf(limits[0][0]).all()


def test_the_task_cost_kernel_is_eq_5_written_out():
    """Q_qq and b_q of eq. 5 from the six task rows, written out here."""
    from impact_drake.impact import compiled
    rng = np.random.default_rng(9)
    weights = {"orientation": 10.0, "contact_velocity": 100.0, "posture": 1.0,
               "regularization": 1e-4}
    k_o, k_v, kp, kd = 50.0, 50.0, 10.0, 6.0
    for _ in range(50):
        J6, bias = rng.normal(size=(6, N_JOINTS)), rng.normal(size=6)
        e_R, v_target = rng.normal(size=3), rng.normal(size=3)
        q, v, q0 = rng.normal(size=N_JOINTS), rng.normal(size=N_JOINTS), rng.normal(size=N_JOINTS)
        w6 = np.repeat([weights["orientation"], weights["contact_velocity"]], 3)
        gains = np.repeat([2.0 * k_o, k_v], 3)
        r6 = np.concatenate([k_o**2 * e_R, k_v * v_target]) - gains * (J6 @ v) - bias
        r_p = kp * (q0 - q) - kd * v
        diagonal = 2.0 * (weights["regularization"] + weights["posture"])
        # sum_i w_i ||A_i q_ddot - r_i||^2 = q^T (A^T W A) q - 2 (A^T W r)^T q + const
        Q_expected = 2.0 * (J6.T @ np.diag(w6) @ J6) + diagonal * np.eye(N_JOINTS)
        b_expected = -2.0 * (J6.T @ (w6 * r6)) - 2.0 * weights["posture"] * r_p
        Q, b = np.full((N_JOINTS, N_JOINTS), np.nan), np.full(N_JOINTS, np.nan)
        task_gains = compiled.TaskGains(2.0 * w6, gains, k_o, k_v, kp, kd, weights["posture"],
                                        diagonal)
        compiled.task_cost(J6, bias, e_R, v_target, q, v, q0, tuple(task_gains), Q, b)
        np.testing.assert_allclose(Q, Q_expected, rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(b, b_expected, rtol=1e-12, atol=1e-9)


def test_a_tick_from_plain_lists_is_the_tick_from_arrays(scene):
    """Step takes any sequence for q and v (the kernels need float arrays)."""
    with np.load(QP_TICKS) as data:
        recorded = {key: data[key] for key in data.files}
    t = [t for t in ticks(recorded, "robust_daqp") if t["aware"]][0]
    qp = make_qp(scene, True)
    from_arrays = qp.Step(t["q"], t["v"], float(t["now"]), float(t["retract_start"]),
                          t["warm_start"])
    from_lists = qp.Step(t["q"].tolist(), t["v"].tolist(), float(t["now"]),
                         float(t["retract_start"]), t["warm_start"])
    assert from_lists.aware and from_lists.solved
    np.testing.assert_array_equal(from_lists.x, from_arrays.x)


def random_rotation(rng, max_angle):
    """A rotation matrix about a random axis by an angle up to `max_angle`."""
    axis = rng.normal(size=3)
    return RotationMatrix(AngleAxis(rng.uniform(0.0, max_angle),
                                    axis / np.linalg.norm(axis))).matrix()


def test_orientation_error_kernel_is_drakes_rotation_vector():
    """Against robot.orientation_error_W (Drake's ToAngleAxis) for relative
    angles from 0 to pi - 1e-3 (at pi the axis' sign is arbitrary), each
    branch of the quaternion's construction taken."""
    from impact_drake.impact import compiled
    rng = np.random.default_rng(13)
    for angle in (0.0, 1e-12, 1e-8, 1e-4, 0.1, 1.0, 2.0, 3.0, np.pi - 1e-3):
        for _ in range(200):
            R_WT = random_rotation(rng, np.pi)
            axis = rng.normal(size=3)
            R_WD = RotationMatrix(AngleAxis(angle, axis / np.linalg.norm(axis))).matrix() @ R_WT
            expected = orientation_error_W(RotationMatrix(R_WD), RotationMatrix(R_WT))
            np.testing.assert_allclose(compiled.orientation_error(R_WD, R_WT), expected,
                                       rtol=0, atol=1e-13)


def test_tick_coefficients_is_the_numpy_plan_at_random_states():
    """Every tick's coefficients in one kernel against the numpy functions:
    the task cost kernel (held to eq. 5 above), the torque rows
    (aware_constraints.torque_limit_rows, bit for bit), the acceleration box
    (bit for bit), v_n^- = c0 + g . q_ddot (normal_velocity_prediction) and
    the contact point's distance to the wall plane, into strided slices of
    larger arrays as the program's are."""
    from impact_drake.impact import compiled
    rng = np.random.default_rng(21)
    q_hi = np.array([2.9, 1.76, 2.9, -0.07, 2.9, 3.75, 2.9])
    q_lo = np.array([-2.9, -1.76, -2.9, -3.07, -2.9, -0.02, -2.9])
    v_hi = np.array([2.175] * 4 + [2.61] * 3)
    bounds = rows.JointAccelerationBounds((q_lo, q_hi), (-v_hi, v_hi), 15.0, DT)
    effort = np.array([87.0] * 4 + [12.0] * 3)
    n, gains = N_JOINTS, (50.0, 40.0, 10.0, 6.0, 1.0, 2.0)
    for _ in range(200):
        J6, bias = rng.normal(size=(6, n)), rng.normal(size=6)
        R_WD, R_WT = random_rotation(rng, np.pi), random_rotation(rng, np.pi)
        v_target = rng.normal(size=3)
        q, v, q0 = rng.uniform(q_lo, q_hi), rng.normal(size=n), rng.normal(size=n)
        L = rng.normal(size=(n, n))
        M, bias_term, gravity = L @ L.T + np.eye(n), rng.normal(size=n), rng.normal(size=n)
        normal = NORMAL if rng.uniform() < 0.5 else rng.normal(size=3) / np.sqrt(3.0)
        p, p_wall = rng.normal(size=3), rng.normal(size=3)
        weights, velocity_gains = rng.uniform(1.0, 100.0, 6), rng.uniform(1.0, 100.0, 6)
        Q, b = np.full((n + 2, n + 2), np.nan), np.full(n + 2, np.nan)
        A, lower, upper = np.full((n + 5, n + 2), np.nan), np.full(n + 5, np.nan), \
            np.full(n + 5, np.nan)
        box_lower, box_upper, g = (np.full(n + 1, np.nan) for _ in range(3))
        task_gains = (weights, velocity_gains, *gains)
        box = compiled.AccelerationBox(bounds.q_limit, bounds.v_limit,
                                       bounds.acceleration_limit, bounds.two_a_b)
        out = compiled.TickRows(Q[:n, :n], b[:n], A[:n, :n], lower[:n], upper[:n],
                                box_lower[:n], box_upper[:n], g[:n])
        c0, distance = compiled.tick_coefficients(
            J6, bias, R_WD, R_WT, v_target, q, v, q0, task_gains, M, bias_term - gravity,
            effort, normal, p, p_wall, DT, tuple(box), tuple(out))
        Q_task, b_task = np.empty((n, n)), np.empty(n)
        compiled.task_cost(J6, bias, compiled.orientation_error(R_WD, R_WT), v_target, q, v,
                           q0, task_gains, Q_task, b_task)
        np.testing.assert_array_equal(Q[:n, :n], Q_task)
        np.testing.assert_array_equal(b[:n], b_task)
        torque = rows.torque_limit_rows(M, bias_term - gravity, effort, 0)
        np.testing.assert_array_equal(A[:n, :n], torque.A)
        np.testing.assert_array_equal(lower[:n], torque.lower)
        np.testing.assert_array_equal(upper[:n], torque.upper)
        expected_box = bounds(q, v)
        np.testing.assert_array_equal(box_lower[:n], expected_box[0])
        np.testing.assert_array_equal(box_upper[:n], expected_box[1])
        expected_c0, expected_g = rows.normal_velocity_prediction(
            normal @ J6[3:], v, normal @ bias[3:], DT)
        assert c0 == pytest.approx(expected_c0, rel=RTOL, abs=ATOL)
        np.testing.assert_allclose(g[:n], expected_g, rtol=RTOL, atol=ATOL)
        assert distance == pytest.approx(normal @ (p - p_wall), rel=RTOL, abs=ATOL)
        # Nothing is written outside the slices.
        for array in (Q[n:], Q[:, n:], b[n:], A[n:], A[:, n:], lower[n:], upper[n:],
                      box_lower[n:], box_upper[n:], g[n:]):
            assert np.isnan(array).all()


def test_solve_in_place_is_numpys_solve():
    """Gaussian elimination with partial pivoting against numpy.linalg.solve
    (LAPACK's dgesv) on random 6 x 6 systems, some needing row swaps (a zero
    leading entry), and False on a singular matrix."""
    from impact_drake.impact import compiled_commands
    rng = np.random.default_rng(17)
    for k in range(500):
        A, b = rng.normal(size=(6, 6)), rng.normal(size=6)
        if k % 5 == 0:
            A[0, 0] = 0.0  # the first pivot must come from another row
        x = b.copy()
        assert compiled_commands._solve_in_place(A.copy(), x)
        np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-9,
                                   atol=1e-12 * np.linalg.cond(A))
    singular = rng.normal(size=(6, 6))
    singular[3] = singular[1]
    singular[5] = 0.0
    assert not compiled_commands._solve_in_place(singular, np.ones(6))


def test_a_model_the_kinematics_refuse_runs_the_numpy_path(scene, monkeypatch):
    """When the compiled kinematics refuse the model (CompiledTreeKinematicsOrNone
    gives None after its warning), the QP runs without the kernels: the same
    ticks as with compiled: false."""
    import impact_drake.compiled_kinematics as kinematics
    monkeypatch.setattr(kinematics, "CompiledTreeKinematicsOrNone", lambda *args: None)
    refused, numpy_qp = make_qp(scene, True), make_qp(scene, False)
    assert not refused.uses_compiled_kernels
    with np.load(QP_TICKS) as data:
        recorded = {key: data[key] for key in data.files}
    for t in list(ticks(recorded, "robust_daqp"))[::10]:
        inputs = (t["q"], t["v"], float(t["now"]), float(t["retract_start"]), t["warm_start"])
        np.testing.assert_array_equal(refused.Step(*inputs).x, numpy_qp.Step(*inputs).x)
