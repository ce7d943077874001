"""Compiled (numba) twins of the dual-arm program's numpy math
(control/dual_arm.py): the rows both arms share (posture, regularisation,
torque limits), each arm's task cost with its normal-velocity prediction, and
the synchronisation task. The aware block, the acceleration box and the
vertex extremes are compiled.py's, shared with the single-arm program. The
numpy methods of DualArmImpactAwareQp stay the reference
(tests/test_dual_arm_kernels.py holds the two to 1e-12)."""

import numba
import numpy as np

from impact_drake.impact.compiled import F1, F2, I1, R1, R2, orientation_error


@numba.njit(numba.void(R1, R1, R1, R1, numba.float64, numba.float64, numba.float64,
                       numba.float64, R2, R1, R1, F2, F1, F2, F1, F1),
            cache=True)
def dual_arm_common_rows(q, v, q0, posture_kp, posture_kd, posture_weight,
                         regularization_weight, slack_scale, M, h, effort,
                         Q, b, A, lower, upper):
    """control/dual_arm_rows.common_rows: resets the program's arrays and
    writes what does not depend on an arm: Q = 2 w_r I (the slacks' diagonal
    times slack_scale^2) + 2 w_p I_qq, b_q = -2 w_p (kp (q0 - q) - kd v)
    (posture, kp per joint) and, from h = C v - tau_g, the torque rows
    (eq. 2), M q_ddot within [-effort - h, effort - h]; every other row
    unbounded."""
    n, m = len(q), Q.shape[0]
    for i in range(m):
        for j in range(m):
            Q[i, j] = 0.0
        Q[i, i] = 2.0 * regularization_weight
        if i >= n:
            Q[i, i] *= slack_scale**2
            b[i] = 0.0
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            A[i, j] = 0.0
        lower[i], upper[i] = -np.inf, np.inf
    for i in range(n):
        Q[i, i] += 2.0 * posture_weight
        b[i] = 0.0 - 2.0 * posture_weight * (posture_kp[i] * (q0[i] - q[i]) - posture_kd * v[i])
        lower[i], upper[i] = -effort[i] - h[i], effort[i] - h[i]
        for j in range(n):
            A[i, j] = M[i, j]


@numba.njit(numba.types.UniTuple(numba.float64, 4)(
    R2, R1, R2, R1, R2, R2, R1, R1, R1, R1, R1, I1, numba.float64,
    numba.float64, numba.float64, numba.float64, numba.float64, F2, F1, F1, F1),
    cache=True)
def dual_arm_arm_cost(J, bias, J_w, bias_w, R_WD, R_WT, v_target, v, normal, contact_point,
                      face_point, indices, velocity_weight, orientation_weight, velocity_gain,
                      orientation_gain, dt, Q, b, J_n, g):
    """One arm's part of control/dual_arm_rows.arm_cost, added into Q_qq
    and b_q: the contact velocity and palm orientation tasks (eq. 5),

      Q_qq += 2 w_v J^T J + 2 w_o J_w^T J_w,  b_q -= 2 (w_v J^T r_v + w_o J_w^T r_o),
      r_v = K_v (v_target - J v) - Jdot v,  r_o = k_o^2 e_R - 2 k_o J_w v - Jdot_w v,

    e_R = orientation_error(R_WD, R_WT); writes J_n = n^T J (all joints) and g
    = dt J_n over the arm's `indices`. Returns (J_n v, n.Jdot v, the distance
    n.(p - p_face), c0 = J_n v + dt n.Jdot v over the arm's joints) (eq. 36's
    v_n^- = c0 + g . q_ddot, aware_constraints.normal_velocity_prediction)."""
    n = len(v)
    e_R = orientation_error(R_WD, R_WT)
    r_v, r_o = np.empty(3), np.empty(3)
    for r in range(3):
        Jv, Jwv = 0.0, 0.0
        for c in range(n):
            Jv += J[r, c] * v[c]
            Jwv += J_w[r, c] * v[c]
        r_v[r] = velocity_gain * (v_target[r] - Jv) - bias[r]
        r_o[r] = orientation_gain**2 * e_R[r] - 2.0 * orientation_gain * Jwv - bias_w[r]
    for i in range(n):
        for j in range(n):
            JtJ, JwtJw = 0.0, 0.0
            for r in range(3):
                JtJ += J[r, i] * J[r, j]
                JwtJw += J_w[r, i] * J_w[r, j]
            Q[i, j] += 2.0 * velocity_weight * JtJ + 2.0 * orientation_weight * JwtJw
        Jr_v, Jwr_o = 0.0, 0.0
        for r in range(3):
            Jr_v += J[r, i] * r_v[r]
            Jwr_o += J_w[r, i] * r_o[r]
        b[i] -= 2.0 * (velocity_weight * Jr_v + orientation_weight * Jwr_o)
        J_n[i] = normal[0] * J[0, i] + normal[1] * J[1, i] + normal[2] * J[2, i]
    J_n_v = 0.0
    for i in range(n):
        J_n_v += J_n[i] * v[i]
    normal_bias = normal[0] * bias[0] + normal[1] * bias[1] + normal[2] * bias[2]
    distance = 0.0
    for r in range(3):
        distance += normal[r] * (contact_point[r] - face_point[r])
    arm_J_n_v = 0.0
    for k in range(len(indices)):
        arm_J_n_v += J_n[indices[k]] * v[indices[k]]
        g[k] = dt * J_n[indices[k]]
    return J_n_v, normal_bias, distance, arm_J_n_v + dt * normal_bias


@numba.njit(numba.void(R1, R1, numba.float64, numba.float64, numba.float64, numba.float64,
                       numba.float64, numba.float64, F2, F1), cache=True)
def synchronization_cost(J_n_left, J_n_right, error, rate, bias, kp, kd, weight, Q, b):
    """The synchronisation task of DualArmImpactAwareQp (eq. 5's form for the
    distance difference e_s, its rate and bias term), added into Q_qq and b_q:
    g_s = J_n,left - J_n,right, r_s = -kp e_s - kd de_s - bias,
    Q_qq += 2 w_s g_s g_s^T, b_q -= 2 w_s r_s g_s."""
    n = len(J_n_left)
    g_s = np.empty(n)
    for i in range(n):
        g_s[i] = J_n_left[i] - J_n_right[i]
    r_s = -kp * error - kd * rate - bias
    for i in range(n):
        for j in range(n):
            Q[i, j] += 2.0 * weight * (g_s[i] * g_s[j])
        b[i] -= 2.0 * weight * r_s * g_s[i]
