"""The single-arm QP's row builders in numpy (ImpactAwareQp, single_arm.py):
the task cost (eq. 5) in the tool frame's 6 rows, the aware maps (eqs. 26-32:
their constant template, the impact's maps at a point, the centroidal rows)
and the lambda form's block (eqs. 29-33). They are the reference of
impact/compiled.py's tick_coefficients and robust_aware_block
(tests/test_compiled_kernels.py)."""

import typing

import numpy as np

from impact_drake.impact import aware_constraints as rows
from impact_drake.impact.inverse_inertia import rigid_body_inverse_inertia_unchecked
from impact_drake.impact.linalg import skew
from impact_drake.impact.predictions import task_space_jump_map
from impact_drake.impact_point import CalcInverseInertia


class TaskCostRows(typing.NamedTuple):
    """The task cost (eq. 5) in the tool frame's 6 rows [J_w; J] (see
    task_cost): per-row weights 2 w, gains on J v, and q_ddot's diagonal
    2 (w_r + w_p)."""
    row_weights: np.ndarray
    row_velocity_gains: np.ndarray
    q_ddot_diagonal: float


def task_cost_rows(weights, gains) -> TaskCostRows:
    """TaskCostRows of ImpactAwareQpConfig's `weights` and `task_gains`."""
    return TaskCostRows(
        np.repeat([2.0 * weights["orientation"], 2.0 * weights["contact_velocity"]], 3),
        np.repeat([2.0 * gains["orientation"], gains["contact_velocity"]], 3),
        2.0 * weights["regularization"] + 2.0 * weights["posture"])


def task_cost(J6, bias, e_R, q, v, q0, v_target, gains, posture_weight, cost_rows, Q, b):
    """0.5 x^T Q x + b^T x = sum_i w_i ||A_i q_ddot - r_i||^2 + w_r ||x||^2 (eq. 5),
    with A_i = J (tool-tip velocity), J_w (orientation), I (posture), the
    first two as the tool frame's 6 rows J_6 = [J_w; J] (bias Jdot_6 v) with
    row weights D = 2 diag(w_o, w_o, w_o, w_v, w_v, w_v): writes Q's and b's
    q_ddot part,

      Q_qq = J_6^T D J_6 + 2 (w_r + w_p) I,  b_q = -J_6^T D r_6 - 2 w_p r_p,
      r_6 = [k_o^2 e_R - 2 k_o J_w v - Jdot_w v; K_v (v_target - J v) - Jdot v]."""
    n = len(q)
    targets = np.concatenate([gains["orientation"]**2 * e_R,
                              gains["contact_velocity"] * v_target])
    r6 = targets - cost_rows.row_velocity_gains * (J6 @ v) - bias
    r_p = gains["posture_kp"] * (q0 - q) - gains["posture_kd"] * v
    Q_qq = J6.T @ (cost_rows.row_weights[:, None] * J6)
    Q_qq.flat[::n + 1] += cost_rows.q_ddot_diagonal
    Q[:n, :n] = Q_qq
    b[:n] = -(J6.T @ (cost_rows.row_weights * r6)) - 2.0 * posture_weight * r_p


class AwareMaps(typing.NamedTuple):
    """The aware maps of eqs. 29-32 stacked into one template (eqs. 26-28),
    d + d_qdd q_ddot + J_Delta iota within [lower, upper]: their constant
    parts, and d and J_Delta's buffers that every aware tick fills."""
    d_qdd: np.ndarray
    d: np.ndarray
    J_Delta: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


def aware_maps(n, dt, velocity_limits, torque_bounds, config) -> AwareMaps:
    """The AwareMaps of eq. 29 (velocity limits), eq. 30 (tau_bar) and, with
    config.centroidal_constraints, eqs. 31-32 (L_bar, c_bar)."""
    centroidal = 5 if config.centroidal_constraints else 0
    d_qdd = np.zeros((2 * n + centroidal, n))
    d_qdd[:n] = dt * np.eye(n)  # eq. 29: q_dot+ = v + dt q_ddot
    (v_lo, v_hi), tau_bar = velocity_limits, torque_bounds
    lower, upper = np.concatenate([v_lo, -tau_bar]), np.concatenate([v_hi, tau_bar])
    if centroidal:
        L_bar = np.asarray(config.angular_momentum_bounds, float)
        c_bar = np.asarray(config.com_velocity_bounds, float)
        lower = np.concatenate([lower, -L_bar, -c_bar])
        upper = np.concatenate([upper, L_bar, c_bar])
    return AwareMaps(d_qdd, np.zeros(2 * n + centroidal), np.zeros((2 * n + centroidal, 3)),
                     lower, upper)


def lambda_block(normal, W, K, restitution, c0, g, maps) -> rows.LinearRows:
    """The lambda form's aware block in [q_ddot; lambda]: eq. 33's restitution
    planes above the maps' template at iota = K lambda (eqs. 29-32)."""
    planes = rows.restitution_plane_rows(normal @ W @ K, c0, g, restitution)
    template = rows.lambda_form_rows(maps.d, maps.d_qdd, maps.J_Delta @ K, maps.lower,
                                     maps.upper)
    return rows.LinearRows(
        np.vstack([planes.A, template.A]),
        np.concatenate([planes.lower, template.lower]),
        np.concatenate([planes.upper, template.upper]),
        np.concatenate([planes.normal_velocity_coefficient, np.zeros(len(template.lower))]))


def impact_maps(point, parameters):
    """The impact's maps at `point` (an ImpactPointKinematics): (W, its inverse
    inertia, W_crb or W_gm by parameters.inverse_inertia; J_dq = M^-1 J^T,
    eq. 21's joint velocity jump map; J^T a / dt, the impulsive torque map of
    eqs. 14, 16). The form (aware_forms.py) gives the impulse set's columns."""
    W = (rigid_body_inverse_inertia_unchecked(
        point.mass, point.inertia_com_W, point.com_to_contact_W)
         if parameters.inverse_inertia == "crb" else CalcInverseInertia(point, "gm"))
    return W, task_space_jump_map(point.J, W), point.J.T * parameters.peak_force_per_impulse


def CalcCentroidalMaps(plant, context, instances, point, maps, n):
    """Eqs. 31-32's rows of `maps` (after the 2 n of eqs. 29-30) at the plant
    context's state: d, the moving instances' angular momentum about their COM
    and their COM's horizontal velocity; J_Delta, [p_CP]x and I / m."""
    d, J_Delta = maps.d, maps.J_Delta
    d[2 * n:2 * n + 3] = plant.CalcSpatialMomentumInWorldAboutPoint(
        context, instances, point.com_W).rotational()                      # eq. 31
    d[2 * n + 3:] = plant.CalcCenterOfMassTranslationalVelocityInWorld(
        context, instances)[:2]                                            # eq. 32
    J_Delta[2 * n:2 * n + 3] = skew(point.com_to_contact_W)
    J_Delta[2 * n + 3:] = np.eye(3)[:2] / point.mass
