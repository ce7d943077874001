"""Compiled (numba) twins of the impact-aware QP's numpy math: the tick's
coefficients (tick_coefficients: the orientation error, the task cost, the
torque rows, the joint acceleration box, the normal-velocity prediction), the
robust form's aware block and vertex extremes. The reference controller's
tick and Franka's rate limiter's command are in compiled_commands.py, the
dual-arm program's own kernels in compiled_dual_arm.py.

`ImpactAwareQp` (impact_drake.control.single_arm) and `DualArmImpactAwareQp`
use them when numba is installed (the `fast` extra) and `controller.compiled`
is true; the numpy functions named in each docstring stay the reference, and
tests/test_compiled_kernels.py holds the two paths to 1e-12 (the acceleration
box bit for bit). The aware block takes about 6 us here instead of about
160 us of numpy calls; an aware tick, about 300 us less.

The kernels have explicit signatures, with any-layout arrays, so they are
compiled (or loaded from numba's cache) once, when this module is first
imported, and never inside the control loop. What a caller fixes once (the
task gains, the acceleration box, the polyhedron's parameters, the output
buffers) they take as small records (TaskGains, AccelerationBox, TickRows,
RobustPolyhedron, RobustBlock) instead of long positional lists. Importing this module without
numba raises ImportError, and without a writable numba cache RuntimeError;
impact_drake.impact.COMPILED_KERNELS_AVAILABLE says whether it imports.
"""

import typing

import numba
import numpy as np

from impact_drake.impact import note_first_compile

note_first_compile(__file__, 10)

#: The largest cond(J J^T) the cheap bound tr^3 / (4 det) may show before the
#: kernel defers to predictions.task_space_jump_map (its max_condition).
MAX_CONDITION = 1e8

#: Return codes of robust_aware_block: 0 written; otherwise nothing is
#: guaranteed and the caller runs the numpy path (which raises or decides).
OK, INERTIA_NOT_POSITIVE, RAY_NOT_REACHING, JACOBIAN_BOUND_EXCEEDED, NO_APPROACH_SPEED = \
    0, 1, 2, 3, 4

F1 = numba.float64[:]
F2 = numba.float64[:, :]
#: The kernels' argument types (compiled_dual_arm.py's too). Outputs: F1, F2.
#: Inputs: any layout, and read-only (Context values, Drake's arrays) or not.
R1 = numba.types.Array(numba.float64, 1, "A", readonly=True)
R2 = numba.types.Array(numba.float64, 2, "A", readonly=True)
I1 = numba.types.Array(numba.int64, 1, "A", readonly=True)
_F = numba.float64


# The records the kernels take instead of long positional lists: each a
# NamedTuple here, built once by its caller, and passed as tuple(record), a
# plain tuple, which numba converts element by element to the declared types
# (any layout, read-only or not); a namedtuple's arrays it would not convert.
class TaskGains(typing.NamedTuple):
    """The task cost's gains (control/single_arm_rows.TaskCostRows and the
    config's task_gains and posture weight)."""
    row_weights: np.ndarray         # 2 w per row of [J_w; J] (6)
    row_velocity_gains: np.ndarray  # gains on J_6 v (6)
    orientation_gain: float
    velocity_gain: float
    posture_kp: float
    posture_kd: float
    posture_weight: float
    q_ddot_diagonal: float          # 2 (w_r + w_p)


class AccelerationBox(typing.NamedTuple):
    """aware_constraints.JointAccelerationBounds' arrays."""
    q_limit: np.ndarray             # [q_hi; -q_lo] (2 x n)
    v_limit: np.ndarray             # [v_hi; -v_lo] (2 x n)
    acceleration_limit: np.ndarray  # a_max per joint
    two_a_b: np.ndarray             # 2 braking_fraction a_max per joint


class TickRows(typing.NamedTuple):
    """tick_coefficients' outputs: the q_ddot part of the program's arrays."""
    Q: np.ndarray
    b: np.ndarray
    A: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    box_lower: np.ndarray
    box_upper: np.ndarray
    g: np.ndarray                   # dt J_n


class RobustPolyhedron(typing.NamedTuple):
    """What robust_aware_block takes of the polyhedron and the bounds, fixed
    for a controller (per arm for the dual arm)."""
    normal: np.ndarray
    K: np.ndarray                   # the friction cone's generators (3 x N)
    scales: np.ndarray              # 1 + c_lo, 1 + c_hi
    peak: float                     # a / dt, eq. 14
    dt: float
    lower_maps: np.ndarray          # the bounds of eqs. 37, 30 (2 n)
    upper_maps: np.ndarray


class RobustBlock(typing.NamedTuple):
    """robust_aware_block's outputs: the rows and the maps it computed."""
    A: np.ndarray                   # 2 n + 1 x n
    lower: np.ndarray
    upper: np.ndarray
    coefficient: np.ndarray         # of the normal-velocity slack (2 n + 1)
    E: np.ndarray                   # [J_dq; J^T a / dt] C^T (2 n x 2N)
    W: np.ndarray                   # 3 x 3
    J_dq: np.ndarray                # n x 3


def robust_polyhedron(normal, K, parameters, dt, lower_maps, upper_maps) -> tuple:
    """The RobustPolyhedron of PolyhedronParameters `parameters`, as the
    tuple robust_aware_block takes."""
    return tuple(RobustPolyhedron(
        normal=normal, K=K, scales=1.0 + np.asarray(parameters.restitution, float),
        peak=float(parameters.peak_force_per_impulse), dt=float(dt), lower_maps=lower_maps,
        upper_maps=upper_maps))


TASK_GAINS = numba.types.Tuple((R1, R1) + (_F,) * 6)
ACCELERATION_BOX = numba.types.Tuple((R2, R2, R1, R1))
TICK_ROWS = numba.types.Tuple((F2, F1, F2, F1, F1, F1, F1, F1))
ROBUST_POLYHEDRON = numba.types.Tuple((R1, R2, R1, _F, _F, R1, R1))
ROBUST_BLOCK = numba.types.Tuple((F2, F1, F1, F1, F2, F2, F2))


@numba.njit(numba.types.Tuple((numba.float64[:, ::1], numba.float64))(R2), cache=True)
def _symmetric_3x3_inverse(A):
    """linalg.symmetric_3x3_inverse: adj(A) / det A (zeros when det A = 0), det A."""
    a, b, c = A[0, 0], A[0, 1], A[0, 2]
    d, e, f = A[1, 1], A[1, 2], A[2, 2]
    co_a, co_b, co_c = d * f - e * e, c * e - b * f, b * e - c * d
    co_d, co_e, co_f = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * co_a + b * co_b + c * co_c
    inverse = np.zeros((3, 3))
    if det != 0.0:
        inverse[0, 0], inverse[0, 1], inverse[0, 2] = co_a / det, co_b / det, co_c / det
        inverse[1, 0], inverse[1, 1], inverse[1, 2] = co_b / det, co_d / det, co_e / det
        inverse[2, 0], inverse[2, 1], inverse[2, 2] = co_c / det, co_e / det, co_f / det
    return inverse, det


@numba.njit(numba.types.UniTuple(numba.float64, 2)(R2, numba.int64), cache=True)
def _row_extremes(E, i):
    """(max_j E_ij, min_j E_ij): vertex_form_rows' e_max, e_min of row i."""
    e_max, e_min = E[i, 0], E[i, 0]
    for j in range(1, E.shape[1]):
        e_max, e_min = max(e_max, E[i, j]), min(e_min, E[i, j])
    return e_max, e_min


@numba.njit(numba.boolean(_F, R2, R1, F2), cache=True)
def _rigid_body_inverse_inertia(mass, inertia_com, com_to_contact, W):
    """inverse_inertia.rigid_body_inverse_inertia_unchecked into W (eq. 20):
    1/m + [r]^T I^-1 [r], r from the centre of mass to the contact; False,
    W unwritten, unless the inertia is positive definite (Sylvester)."""
    P, det = _symmetric_3x3_inverse(inertia_com)
    if not (inertia_com[0, 0] > 0.0 and inertia_com[0, 0] * inertia_com[1, 1]
            - inertia_com[0, 1] * inertia_com[0, 1] > 0.0 and det > 0.0):
        return False
    x, y, z = com_to_contact[0], com_to_contact[1], com_to_contact[2]
    p00, p01, p02, p11, p12, p22 = P[0, 0], P[0, 1], P[0, 2], P[1, 1], P[1, 2], P[2, 2]
    t01, t02 = p02 * x - p00 * z, p00 * y - p01 * x
    t10, t11, t12 = p11 * z - p12 * y, p12 * x - p01 * z, p01 * y - p11 * x
    t20, t21, t22 = p12 * z - p22 * y, p22 * x - p02 * z, p02 * y - p12 * x
    inverse_mass = 1.0 / mass
    W[0, 0] = inverse_mass + z * t10 - y * t20
    W[0, 1] = W[1, 0] = z * t11 - y * t21
    W[0, 2] = W[2, 0] = z * t12 - y * t22
    W[1, 1] = inverse_mass + x * t21 - z * t01
    W[1, 2] = W[2, 1] = x * t22 - z * t02
    W[2, 2] = inverse_mass + y * t02 - x * t12
    return True


@numba.njit(numba.boolean(R2, R1, R2, R1, F2), cache=True)
def _vertex_coefficients(W, normal, K, scales, C):
    """polyhedron.vertex_coefficients into C^T (3 x 2N, eqs. 10-12): ray i
    meets n^T W iota = 1 + c at (1 + c) k_i / (n^T W k_i); False if a ray
    does not reach the plane (n^T W k_i <= 1e-12 |W| |k_i|)."""
    num_generators = K.shape[1]
    norm_W = 0.0
    for r in range(3):
        for c in range(3):
            norm_W += W[r, c] * W[r, c]
    norm_W = np.sqrt(norm_W)
    for i in range(num_generators):
        reach, norm_k = 0.0, 0.0
        for r in range(3):
            reach += (W[0, r] * normal[0] + W[1, r] * normal[1] + W[2, r] * normal[2]) * K[r, i]
            norm_k += K[r, i] * K[r, i]
        if reach <= 1e-12 * norm_W * np.sqrt(norm_k):
            return False
        for r in range(3):
            per_speed = K[r, i] / reach
            C[r, i] = scales[0] * per_speed
            C[r, num_generators + i] = scales[1] * per_speed
    return True


@numba.njit(numba.boolean(R2, R2, R2, _F, F2, F2), cache=True)
def _jump_map_vertices(J, W, C, peak, J_dq, E):
    """predictions.task_space_jump_map into J_dq = J^T (J J^T)^-1 W (eq. 17)
    and E = [J_dq; J^T a / dt] C^T (2 n x 2N); False, nothing written, when
    cond(J J^T) may exceed MAX_CONDITION (tr^3 / (4 det) above it)."""
    n = J.shape[1]
    JJt = np.zeros((3, 3))
    for r in range(3):
        for c in range(3):
            for col in range(n):
                JJt[r, c] += J[r, col] * J[c, col]
    inverse, det = _symmetric_3x3_inverse(JJt)
    trace = JJt[0, 0] + JJt[1, 1] + JJt[2, 2]
    if not (det > 0.0 and trace**3 <= 4.0 * det * MAX_CONDITION):
        return False
    inverse_W = np.zeros((3, 3))  # (J J^T)^-1 W
    for r in range(3):
        for c in range(3):
            for k in range(3):
                inverse_W[r, c] += inverse[r, k] * W[k, c]
    for col in range(n):
        for c in range(3):
            J_dq[col, c] = (J[0, col] * inverse_W[0, c] + J[1, col] * inverse_W[1, c]
                            + J[2, col] * inverse_W[2, c])
        for j in range(C.shape[1]):
            E[col, j] = (J_dq[col, 0] * C[0, j] + J_dq[col, 1] * C[1, j]
                         + J_dq[col, 2] * C[2, j])
            E[n + col, j] = (J[0, col] * peak * C[0, j] + J[1, col] * peak * C[1, j]
                             + J[2, col] * peak * C[2, j])
    return True


@numba.njit(numba.int64(R2, _F, R2, R1, R1, _F, R1, ROBUST_POLYHEDRON, ROBUST_BLOCK),
            cache=True)
def robust_aware_block(J, mass, inertia_com, com_to_contact, v, c0, g, polyhedron, out):
    """The robust form's aware rows of eqs. 29-30 at the polyhedron's vertices,
    as ImpactAwareQp._aware_rows writes them with numpy (no centroidal rows):
    W (_rigid_body_inverse_inertia, eq. 20), C (_vertex_coefficients, eqs.
    10-12; `scales` = 1 + c_lo, 1 + c_hi), J_dq and E (_jump_map_vertices,
    eq. 17), then rows = aware_constraints.robust_form_rows(d = [v; 0]): eq.
    29's vertex rows and eq. 30's merged into one approach-speed row.

    At the impact point (J, mass, inertia_com, com_to_contact) and the tick's
    v, c0 and g; `polyhedron` a RobustPolyhedron, `out` a RobustBlock, both
    as tuples. Returns OK, or the code of the first check that fails (nothing
    complete), before the caller reads any of it.
    """
    normal, K, scales, peak, dt, lower_maps, upper_maps = polyhedron
    A, lower, upper, coefficient, E, W, J_dq = out
    n = J.shape[1]
    if not _rigid_body_inverse_inertia(mass, inertia_com, com_to_contact, W):
        return INERTIA_NOT_POSITIVE
    C = np.empty((3, 2 * K.shape[1]))
    if not _vertex_coefficients(W, normal, K, scales, C):
        return RAY_NOT_REACHING
    if not _jump_map_vertices(J, W, C, peak, J_dq, E):
        return JACOBIAN_BOUND_EXCEEDED
    for i in range(n):  # eq. 29's vertex rows: the max row i, the min row n + i
        e_max, e_min = _row_extremes(E, i)
        for col in range(n):
            d_qdd = dt if col == i else 0.0
            A[i, col] = d_qdd - e_max * g[col]
            A[n + i, col] = d_qdd - e_min * g[col]
        lower[i], upper[n + i] = -np.inf, np.inf
        upper[i] = upper_maps[i] - v[i] + e_max * c0
        lower[n + i] = lower_maps[i] - v[i] + e_min * c0
        coefficient[i], coefficient[n + i] = -e_max, -e_min
    # Eq. 30's rows (d = 0) as e s <= r in the approach speed s: one interval.
    s_lo, s_hi = -np.inf, np.inf
    for i in range(n, 2 * n):
        e_max, e_min = _row_extremes(E, i)
        for e, r in ((e_max, upper_maps[i]), (-e_min, -lower_maps[i])):
            if e != e or r != r:  # NaN: the numpy path raises
                return NO_APPROACH_SPEED
            if e > 0.0:
                s_hi = min(s_hi, r / e)
            elif e < 0.0:
                s_lo = max(s_lo, r / e)
            elif r < 0.0:
                return NO_APPROACH_SPEED
    if not s_lo <= s_hi:
        return NO_APPROACH_SPEED
    for col in range(n):
        A[2 * n, col] = g[col]
    lower[2 * n], upper[2 * n], coefficient[2 * n] = -s_hi - c0, -s_lo - c0, 1.0
    return OK


@numba.njit(numba.void(R2, R1, numba.float64, F1, F1), cache=True)
def vertex_extremes_pair(E, v_next, speed, velocity_bound, torque_bound):
    """aware_constraints.vertex_extremes for E = [E_dq; E_tau] (2 n rows):
    max_j |v_next_i + s E_dq_ij| and max_j |s E_tau_ij|, s = max(speed, 0)."""
    n = len(v_next)
    s = max(speed, 0.0)
    for i in range(n):
        velocity, torque = 0.0, 0.0
        for j in range(E.shape[1]):
            velocity = max(velocity, abs(v_next[i] + s * E[i, j]))
            torque = max(torque, abs(s * E[n + i, j]))
        velocity_bound[i], torque_bound[i] = velocity, torque


@numba.njit(numba.void(R1, R1, R2, R2, R1, R1, numba.float64, F1, F1), cache=True)
def joint_acceleration_bounds(q, v, q_limit, v_limit, acceleration_limit, two_a_b, dt,
                              lower, upper):
    """aware_constraints.JointAccelerationBounds.__call__, operation for
    operation: writes (lb, ub) on q_ddot at (q, v). `q_limit` = [q_hi; -q_lo]
    and `v_limit` = [v_hi; -v_lo] (2 x n); `acceleration_limit` a_max and
    `two_a_b` = 2 braking_fraction a_max per joint."""
    for i in range(len(q)):
        a = acceleration_limit[i]
        reach = q[i] + v[i] * dt
        bounds = np.empty(2)
        for row in range(2):
            sign = 1.0 if row == 0 else -1.0
            room = q_limit[row, i] - sign * reach
            speed = np.minimum(v_limit[row, i], np.sqrt(two_a_b[i] * np.maximum(room, 0.0)))
            bounds[row] = np.maximum(np.minimum(np.minimum((speed - sign * v[i]) / dt,
                                                           room / dt**2), a), -a)
        lb, ub = -bounds[1], bounds[0]
        if lb > ub:
            lb = ub = 0.5 * (lb + ub)
        lower[i], upper[i] = lb, ub


@numba.njit(numba.void(R2, R1, R1, R1, R1, R1, R1, TASK_GAINS, F2, F1), cache=True)
def task_cost(J6, bias, e_R, v_target, q, v, q0, gains, Q, b):
    """control/single_arm_rows.task_cost's Q_qq and b_q (eq. 5 in the tool frame's 6
    rows J_6 = [J_w; J]): Q_qq = J_6^T D J_6 + diagonal I, b_q = -J_6^T D r_6
    - 2 w_p r_p, r_6 = [k_o^2 e_R; K_v v_target] - gains J_6 v - Jdot_6 v,
    r_p = kp (q0 - q) - kd v; `gains` a TaskGains, as a tuple."""
    (row_weights, row_velocity_gains, orientation_gain, velocity_gain, posture_kp, posture_kd,
     posture_weight, q_ddot_diagonal) = gains
    n = J6.shape[1]
    weighted = np.empty(6)  # D r_6
    for r in range(6):
        Jv = 0.0
        for c in range(n):
            Jv += J6[r, c] * v[c]
        target = orientation_gain**2 * e_R[r] if r < 3 else velocity_gain * v_target[r - 3]
        weighted[r] = row_weights[r] * (target - row_velocity_gains[r] * Jv - bias[r])
    for i in range(n):
        for j in range(n):
            total = 0.0
            for r in range(6):
                total += J6[r, i] * (row_weights[r] * J6[r, j])
            Q[i, j] = total + q_ddot_diagonal if i == j else total
        total = 0.0
        for r in range(6):
            total += J6[r, i] * weighted[r]
        b[i] = -total - 2.0 * posture_weight * (posture_kp * (q0[i] - q[i]) - posture_kd * v[i])


@numba.njit(numba.float64[::1](R2, R2), cache=True)
def orientation_error(R_WD, R_WT):
    """robot.orientation_error_W: the rotation vector (world) of R = R_WD R_WT^T,
    from R's unit quaternion (Shepperd's method: the largest of 1 + tr R and
    1 + 2 R_ii - tr R first; w >= 0), angle 2 atan2(|v|, w) along v / |v|."""
    R = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            R[i, j] = R_WD[i, 0] * R_WT[j, 0] + R_WD[i, 1] * R_WT[j, 1] + R_WD[i, 2] * R_WT[j, 2]
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    if trace >= R[0, 0] and trace >= R[1, 1] and trace >= R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + trace)
        w, x, y, z = 0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, \
            (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        w, x, y, z = (R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, \
            (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] >= R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        w, x, y, z = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, \
            (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        w, x, y, z = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, \
            (R[1, 2] + R[2, 1]) / s, 0.25 * s
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    error = np.zeros(3)
    norm = np.sqrt(x * x + y * y + z * z)
    if norm > 0.0:
        per_norm = 2.0 * np.arctan2(norm, w) / norm
        error[0], error[1], error[2] = per_norm * x, per_norm * y, per_norm * z
    return error


@numba.njit(numba.types.UniTuple(_F, 2)(
    R2, R1, R2, R2, R1, R1, R1, R1, TASK_GAINS, R2, R1, R1, R1, R1, R1, _F, ACCELERATION_BOX,
    TICK_ROWS), cache=True)
def tick_coefficients(J6, bias, R_WD, R_WT, v_target, q, v, q0, gains, M, h, effort, normal,
                      contact_point, wall_point, dt, box, out):
    """ImpactAwareQp._numpy_plan's coefficients of every tick in one call:
    task_cost (eq. 5), with e_R = orientation_error(R_WD, R_WT), into Q, b;
    from h = C v - tau_g the torque rows (eq. 2),
    M q_ddot within [-effort - h, effort - h], into A, lower, upper;
    joint_acceleration_bounds into the box; and g = dt J_n of
    aware_constraints.normal_velocity_prediction (J_n = n^T J, J and Jdot v
    the translational rows of J6 and `bias`). Returns (c0, distance): c0 =
    J_n v + dt n.Jdot v, and the contact point's distance n.(p - p_wall).
    `gains` a TaskGains, `box` an AccelerationBox, `out` the TickRows, as
    tuples."""
    n = len(q)
    Q, b, A, lower, upper, box_lower, box_upper, g = out
    q_limit, v_limit, acceleration_limit, two_a_b = box
    e_R = orientation_error(R_WD, R_WT)
    task_cost(J6, bias, e_R, v_target, q, v, q0, gains, Q, b)
    joint_acceleration_bounds(q, v, q_limit, v_limit, acceleration_limit, two_a_b, dt,
                              box_lower, box_upper)
    J_n_v = 0.0
    for i in range(n):
        lower[i], upper[i] = -effort[i] - h[i], effort[i] - h[i]
        for j in range(n):
            A[i, j] = M[i, j]
        J_n = normal[0] * J6[3, i] + normal[1] * J6[4, i] + normal[2] * J6[5, i]
        J_n_v += J_n * v[i]
        g[i] = dt * J_n
    normal_bias = normal[0] * bias[3] + normal[1] * bias[4] + normal[2] * bias[5]
    distance = 0.0
    for r in range(3):
        distance += normal[r] * (contact_point[r] - wall_point[r])
    return J_n_v + dt * normal_bias, distance
