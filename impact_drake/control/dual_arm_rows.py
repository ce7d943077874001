"""The dual-arm QP's row builders in numpy (DualArmImpactAwareQp, dual_arm.py)
and the records they read (a palm's kinematics, the task gains and weights):
the arm-independent rows, each arm's task cost and aware block, and the
synchronisation cost. They are the reference of impact/compiled_dual_arm.py's
kernels (tests/test_dual_arm_kernels.py holds the two to 1e-12), and
synchronization_cost has its kernel's signature."""

import dataclasses
import typing

import numpy as np
from pydrake.math import RotationMatrix

from impact_drake.control.solver import SLACK_SCALE
from impact_drake.impact import aware_constraints as rows
from impact_drake.impact.inverse_inertia import rigid_body_inverse_inertia_unchecked
from impact_drake.impact.predictions import task_space_jump_map
from impact_drake.impact_point import CalcInverseInertia
from impact_drake.robot import orientation_error_W


class PalmKinematics(typing.NamedTuple):
    """A palm frame's spatial Jacobian J (6 x n) and bias acceleration Jdot_v
    (6), rows [angular; translational], its orientation R_WF (3 x 3) and
    origin, the contact point, p_WF (3); `point`, the arm's
    ImpactPointKinematics, None where the plan builds it only if its aware
    rows need it (the compiled kinematics)."""
    J: np.ndarray
    Jdot_v: np.ndarray
    R_WF: np.ndarray
    p_WF: np.ndarray
    point: object = None


@dataclasses.dataclass(frozen=True)
class TaskGains:
    """DualArmQpConfig.task_gains, read once."""
    velocity: float
    orientation: float
    posture_kp: float
    posture_kd: float
    synchronization_kp: float
    synchronization_kd: float


@dataclasses.dataclass(frozen=True)
class TaskWeights:
    """DualArmQpConfig.weights, read once."""
    velocity: float
    orientation: float
    posture: float
    regularization: float
    synchronization: float


def common_rows(q, v, q0, kp, kd, weights, M, h, effort, A, lower, upper):
    """The program's arm-independent coefficients, fresh Q and b:
    Q = 2 w_r I (slacks in SLACK_SCALE units) + 2 w_p I_qq, b_q = -2 w_p
    (kp (q0 - q) - kd v), the torque rows (eq. 2) -tau_max - h <= M q_ddot
    <= tau_max - h, every other row of (A, lower, upper) reset to unbounded."""
    n, num_x = len(q), A.shape[1]
    Q = 2.0 * weights.regularization * np.eye(num_x)
    Q[n:, n:] *= SLACK_SCALE**2  # the slacks in the program's unit (SLACK_SCALE)
    b = np.zeros(num_x)
    Q[range(n), range(n)] += 2.0 * weights.posture
    b[:n] -= 2.0 * weights.posture * (kp * (q0 - q) - kd * v)
    A[:] = 0.0
    lower[:], upper[:] = -np.inf, np.inf
    A[:n, :n] = M
    lower[:n], upper[:n] = -effort - h, effort - h
    return Q, b


def arm_cost(point, palm, R_WP0, normal, face_point, idx, target, v, gains, weights, dt,
             Q, b):
    """One arm's contact velocity and palm orientation tasks added into Q_qq
    and b_q (eq. 5; see compiled_dual_arm.dual_arm_arm_cost): `point` its
    ImpactPointKinematics, `palm` its palm kinematics, R_WP0 the palm's
    orientation at q0, `normal` and `face_point` its box face, `idx` its
    joints. Returns (J_n = n^T J, J_n v, n.Jdot v, distance to the face, c0, g)
    (normal_velocity_prediction over the arm's joints)."""
    n = len(v)
    J, J_w = point.J, palm.J[:3]
    r_v = gains.velocity * (target - J @ v) - point.Jdot_v
    e_R = orientation_error_W(R_WP0, RotationMatrix(palm.R_WF))
    r_o = gains.orientation**2 * e_R - 2.0 * gains.orientation * (J_w @ v) - palm.Jdot_v[:3]
    Q[:n, :n] += 2.0 * weights.velocity * (J.T @ J) + 2.0 * weights.orientation * (J_w.T @ J_w)
    b[:n] -= 2.0 * (weights.velocity * (J.T @ r_v) + weights.orientation * (J_w.T @ r_o))
    distance = float(normal @ (point.contact_point_W - face_point))
    J_n, normal_bias = normal @ J, float(normal @ point.Jdot_v)
    c0, g = rows.normal_velocity_prediction(normal @ J[:, idx], v[idx], normal_bias, dt)
    return J_n, float(J_n @ v), normal_bias, distance, c0, g


def aware_rows(point, normal, K, idx, v, c0, g, parameters, form, maps_lower, maps_upper,
               dt):
    """Eqs. 29-30 at every impulse of `form`'s set (aware_forms.py: one arm's
    polyhedron's vertices, robust, its predicted set, predicted, or its
    calibrated set's vertices, the bounds moved by the offset box and the
    approach held to max_speed, calibrated), in that arm's 7 joint
    accelerations `idx`; returns (the LinearRows, E = [J_dq; J^T a / dt] C,
    J_Delta = [J_dq; J^T a / dt])."""
    J = point.J[:, idx]
    W = (rigid_body_inverse_inertia_unchecked(point.mass, point.inertia_com_W,
                                              point.com_to_contact_W)
         if parameters.inverse_inertia == "crb" else CalcInverseInertia(point, "gm"))
    C = form.columns(point, W, normal, parameters, K)
    J_Delta = np.vstack([task_space_jump_map(J, W), J.T * parameters.peak_force_per_impulse])
    E = J_Delta @ C
    d = np.concatenate([v[idx], np.zeros(7)])
    lower, upper = form.bounds(J_Delta, maps_lower, maps_upper)
    block = rows.robust_form_rows(d, E, c0, g, lower, upper, dt, max_speed=form.max_speed)
    return block, E, J_Delta


def synchronization_cost(J_n_left, J_n_right, error, rate, bias, kp, kd, weight, Q, b):
    """The synchronisation task (compiled_dual_arm.synchronization_cost's
    numpy twin): g_s = J_n,left - J_n,right, r_s = -kp e_s - kd de_s - bias,
    Q_qq += 2 w_s g_s g_s^T, b_q -= 2 w_s r_s g_s."""
    n = len(J_n_left)
    g_s = J_n_left - J_n_right
    r_s = -kp * error - kd * rate - bias
    Q[:n, :n] += 2.0 * weight * np.outer(g_s, g_s)
    b[:n] -= 2.0 * weight * r_s * g_s
