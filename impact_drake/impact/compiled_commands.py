"""Compiled (numba) twins of the command paths outside the QP: the reference
controller's tick (reference_joint_velocity, ToolVelocityReferenceController
in systems/reference_controller.py) and Franka's rate limiter's command
(franka_rate_limited_command, systems/franka_rate_limiter.py). As in
compiled.py, whose argument types and orientation error they share: explicit
signatures, compiled or loaded from numba's cache when this module is first
imported; tests/test_compiled_kernels.py, test_reference_controller.py and
test_franka_rate_limiter.py hold them to their numpy references."""

import numba
import numpy as np

from impact_drake.impact import note_first_compile
from impact_drake.impact.compiled import F1, F2, R1, R2, orientation_error

note_first_compile(__file__, 2)


@numba.njit(numba.boolean(F2, F1), cache=True)
def _solve_in_place(A, b):
    """A x = b by Gaussian elimination with partial pivoting (the LU of
    LAPACK's dgesv, which linalg.damped_least_squares calls), for the small
    systems of a controller's tick; x overwrites b, A is destroyed. False
    (nothing usable) for a zero pivot."""
    n = len(b)
    for k in range(n):
        pivot = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[pivot, k]):
                pivot = i
        if A[pivot, k] == 0.0:
            return False
        if pivot != k:
            for j in range(n):
                A[k, j], A[pivot, j] = A[pivot, j], A[k, j]
            b[k], b[pivot] = b[pivot], b[k]
        for i in range(k + 1, n):
            factor = A[i, k] / A[k, k]
            for j in range(k + 1, n):
                A[i, j] -= factor * A[k, j]
            b[i] -= factor * b[k]
    for i in range(n - 1, -1, -1):
        total = b[i]
        for j in range(i + 1, n):
            total -= A[i, j] * b[j]
        b[i] = total / A[i, i]
    return True


@numba.njit(numba.boolean(R2, R2, R2, R1, R1, R1, R1, numba.float64, numba.float64,
                          numba.float64, R1, R1, R1, numba.float64, numba.float64, F1),
            cache=True)
def reference_joint_velocity(J, R_WD, R_WT, p_WT, p_WT0, direction, motion_direction, speed,
                             gain, posture_gain, q0, q_d, v_max, damping, dt, desired):
    """ToolVelocityReferenceController._numpy_desired_state: the twist
    [gain e_R; speed u - gain (lateral drift of p_WT from p_WT0 off
    `direction`)], solved for v_d = posture + J^T (J J^T + damping^2 I)^-1
    (twist - J posture) (linalg.damped_least_squares; the solve by
    _solve_in_place), posture = posture_gain (q0 - q_d), scaled into |v_d| <=
    v_max; writes desired = [q_d + v_d dt; v_d]. False, with nothing written,
    when J J^T + damping^2 I is singular: the numpy path then raises."""
    n = len(q_d)
    e_R = orientation_error(R_WD, R_WT)
    rx, ry, rz = p_WT[0] - p_WT0[0], p_WT[1] - p_WT0[1], p_WT[2] - p_WT0[2]
    along = direction[0] * rx + direction[1] * ry + direction[2] * rz
    twist = np.empty(6)
    twist[0], twist[1], twist[2] = gain * e_R[0], gain * e_R[1], gain * e_R[2]
    twist[3] = speed * motion_direction[0] - gain * (rx - direction[0] * along)
    twist[4] = speed * motion_direction[1] - gain * (ry - direction[1] * along)
    twist[5] = speed * motion_direction[2] - gain * (rz - direction[2] * along)
    posture = np.empty(n)
    for i in range(n):
        posture[i] = posture_gain * (q0[i] - q_d[i])
    m = J.shape[0]
    JJt, b = np.empty((m, m)), np.empty(m)
    for r in range(m):
        total = 0.0
        for c in range(n):
            total += J[r, c] * posture[c]
        b[r] = twist[r] - total
        for k in range(m):
            total = 0.0
            for c in range(n):
                total += J[r, c] * J[k, c]
            JJt[r, k] = total + (damping * damping if r == k else 0.0)
    if not _solve_in_place(JJt, b):
        return False
    x = b
    scale = 0.0
    v_d = np.empty(n)
    for c in range(n):
        total = 0.0
        for r in range(m):
            total += J[r, c] * x[r]
        v_d[c] = posture[c] + total
        scale = max(scale, abs(v_d[c]) / v_max[c])
    for c in range(n):
        if scale > 1.0:
            v_d[c] /= scale
        desired[c] = q_d[c] + v_d[c] * dt
        desired[n + c] = v_d[c]
    return True


@numba.njit(numba.void(R1, R1, numba.boolean, R1, R1, R1, numba.float64, F1), cache=True)
def franka_rate_limited_command(command, state, started, v_max, a_max, j_max, dt, out):
    """FrankaRateLimiter's output (systems/franka_rate_limiter.py), operation
    for operation: `command` [q_c; v_c], `state` [q_last; v_last; a_last; ...]
    (at rest at the command's start when not `started`); writes [q; v] with
    franka_limits.limit_joint_velocity_rate's velocity, q = q_last + v dt, and
    the command itself for a joint it passes unchanged."""
    n = len(v_max)
    for i in range(n):
        q_c, v_c = command[i], command[n + i]
        if started:
            q_last, v_last, a_last = state[i], state[n + i], state[2 * n + i]
        else:
            q_last, v_last, a_last = q_c - v_c * dt, 0.0, 0.0
        jerk = ((v_c - v_last) / dt - a_last) / dt
        acceleration = a_last + min(max(jerk, -j_max[i]), j_max[i]) * dt
        ratio = j_max[i] / a_max[i]
        safe_max = min(ratio * (v_max[i] - v_last), a_max[i])
        safe_min = max(ratio * (-v_max[i] - v_last), -a_max[i])
        velocity = v_last + max(min(acceleration, safe_max), safe_min) * dt
        cut = abs(velocity - v_c) > 1e-12 * (1.0 + abs(v_c))
        q = q_last + velocity * dt
        passed = (not cut) and abs(q - q_c) <= 1e-12 * (1.0 + abs(q_c))
        out[i] = q_c if passed else q
        out[n + i] = velocity if cut else v_c
