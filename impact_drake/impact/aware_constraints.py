"""The QP paper's constraints as linear rows in joint accelerations (Sec. 3.2, 5).

Pure numpy. The QP's decision variables are x = [q_ddot (n); lambda (N)]:
joint accelerations and the impulse generators of the friction cone
(iota = K_mu lambda, eq. 7). Each function returns `LinearRows`
(lower <= A x <= upper) or bounds on q_ddot, for a controller to stack into
one program and update in place every tick.

Discrete time (control period dt), semi-implicit Euler, the scheme the
controller integrates with:

    v+ = v + q_ddot dt,    q+ = q + v+ dt.

The pre-impact normal velocity at the next tick (Sec. 5.3) is linear in
q_ddot: v_n^- = J_n v + dt (J_n q_ddot + n.Jdot v) = c0 + g . q_ddot. The
paper drops the Jdot v term; it is kept here because it costs nothing.
Signs (world frame): n points out of the wall toward the robot, an approaching
tool has v_n^- < 0 and the approach speed is s = -v_n^- > 0.
"""

from dataclasses import dataclass

import numpy as np

from impact_drake.impact.impulses import ImpactSetError
from impact_drake.impact.linalg import scaled_identity


#: Fraction of the acceleration limit the position-limit braking bound assumes,
#: leaving the rest for the torque limits and the discretisation.
BRAKING_FRACTION = 0.5


@dataclass(frozen=True, eq=False)
class LinearRows:
    """lower <= A x <= upper, with x = [q_ddot; lambda].

    `normal_velocity_coefficient` (one per row, or None for zeros) is the
    coefficient of the pre-impact normal velocity v_n^- = c0 + g . q_ddot in
    each row: the column a normal-velocity slack sigma takes when the rows are
    enforced for v_n^- + sigma (see `normal_velocity_slack_column`).
    """
    A: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    normal_velocity_coefficient: np.ndarray = None


def normal_velocity_slack_column(blocks: list) -> np.ndarray:
    """The column of a slack sigma >= 0 that enforces stacked `blocks` for
    v_n^- + sigma instead of v_n^- (an approach speed smaller by sigma).

    With a large linear cost on sigma this is an exact penalty: sigma = 0
    whenever the hard rows are feasible, and sigma > 0 only while the tool is
    too fast for them to be met in one tick (e.g. when the aware constraints
    switch on at a high approach speed, Remark 5.1): the QP then slows the tool
    as fast as its other constraints allow, instead of failing.
    """
    return np.concatenate([
        np.zeros(len(b.lower)) if b.normal_velocity_coefficient is None
        else b.normal_velocity_coefficient for b in blocks])


def joint_acceleration_bounds(q: np.ndarray, v: np.ndarray, position_limits: tuple,
                              velocity_limits: tuple, acceleration_limit,
                              dt: float,
                              braking_fraction: float = BRAKING_FRACTION) -> tuple[np.ndarray,
                              np.ndarray]:
    """(lb, ub) on q_ddot from the joint position, velocity and acceleration
    limits (QP paper Sec. 3.2, "by numerical derivation scheme"):

      - |q_ddot| <= a_max;
      - v_lo <= v + q_ddot dt <= v_hi;
      - q_lo <= q + (v + q_ddot dt) dt <= q_hi;
      - braking distance: v+ <= sqrt(2 a_b (q_hi - q - v dt)) and
        v+ >= -sqrt(2 a_b (q - q_lo + v dt)), a_b = braking_fraction * a_max,
        so the joint can always stop before its limit at a_b (the bound falls
        by about a_b dt per tick while the joint can slow down by a_max dt).

    The acceleration limit has priority: when the state is already outside
    the safe set (the other bounds ask for more than a_max), the box is the
    best effort inside [-a_max, a_max] (full braking), never empty.
    `acceleration_limit` is a scalar or one per joint; q, v and the limits
    are (n,) arrays (infinite limits are allowed).
    """
    return JointAccelerationBounds(position_limits, velocity_limits, acceleration_limit, dt,
                                   braking_fraction)(q, v)


class JointAccelerationBounds:
    """joint_acceleration_bounds with the limits fixed, for a controller's
    every tick: the upper bound on q_ddot and the upper bound on -q_ddot are
    one expression in the signed limits `q_limit` = [q_hi; -q_lo], `v_limit` =
    [v_hi; -v_lo] (2 x n), so each numpy operation runs once on both rows
    (compiled.joint_acceleration_bounds is the same arithmetic, compiled)."""

    def __init__(self, position_limits, velocity_limits, acceleration_limit, dt: float,
                 braking_fraction: float = BRAKING_FRACTION):
        (q_lo, q_hi), (v_lo, v_hi) = position_limits, velocity_limits
        self._sign = np.array([[1.0], [-1.0]])
        self.q_limit = np.vstack([q_hi, -np.asarray(q_lo, float)])
        self.v_limit = np.vstack([v_hi, -np.asarray(v_lo, float)])
        self.acceleration_limit = np.broadcast_to(
            np.asarray(acceleration_limit, float), self.q_limit.shape[1:]).copy()
        self.two_a_b = 2.0 * braking_fraction * self.acceleration_limit  # 2 a_b per joint
        self.dt = float(dt)

    def __call__(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lb, ub) on q_ddot at (q, v)."""
        a, dt, sign = self.acceleration_limit, self.dt, self._sign
        room = self.q_limit - sign * (q + v * dt)  # [q_hi - q+; q+ - q_lo], q+ without q_ddot
        speed = np.minimum(self.v_limit, np.sqrt(self.two_a_b * np.maximum(room, 0.0)))
        bound = np.maximum(np.minimum(np.minimum((speed - sign * v) / dt, room / dt**2), a), -a)
        ub, lb = bound[0], -bound[1]
        middle = 0.5 * (lb + ub)
        crossed = lb > ub
        return np.where(crossed, middle, lb), np.where(crossed, middle, ub)


def jerk_limited_box(lower: np.ndarray, upper: np.ndarray, last_q_ddot: np.ndarray,
                     jerk_limit: np.ndarray, dt: float) -> None:
    """Narrows the box [lower, upper] on q_ddot in place to the jerk limit
    |q_ddot - last_q_ddot| <= j_max dt (libfranka's, so that the rate
    limiter passes the command), inside the box: the box has priority, so
    the result is never empty."""
    np.clip(last_q_ddot - jerk_limit * dt, lower, upper, out=lower)
    np.clip(last_q_ddot + jerk_limit * dt, lower, upper, out=upper)


def torque_limit_rows(M: np.ndarray, h: np.ndarray, effort_limits: np.ndarray,
                      num_lambda: int) -> "LinearRows":
    """Joint torque limits (eq. 2) for a fixed base without sustained contact:
    -tau_max <= M q_ddot + h <= tau_max, h = C v - tau_g (Coriolis and
    gravity: the PD actuators' output and the gravity feed-forward share one
    effort budget, clamped together by the plant)."""
    M = np.asarray(M, float)
    A = np.hstack([M, np.zeros((M.shape[0], num_lambda))])
    return LinearRows(A, -effort_limits - h, effort_limits - h)


def normal_velocity_prediction(J_n: np.ndarray, v: np.ndarray, normal_bias: float,
                               dt: float) -> tuple[float, np.ndarray]:
    """(c0, g) with v_n^-(t_k+1) = c0 + g . q_ddot (Sec. 5.3): c0 = J_n v +
    dt n.Jdot v, g = dt J_n."""
    J_n = np.asarray(J_n, float)
    return float(J_n @ v + dt * normal_bias), dt * J_n


def restitution_plane_rows(normal_reach: np.ndarray, c0: float, g: np.ndarray,
                           restitution: tuple) -> "LinearRows":
    """The planes of restitution (eq. 33) with v_n^- = c0 + g . q_ddot:

        -(1 + c_lo) v_n^- <= n^T W K lambda <= -(1 + c_hi) v_n^-,

    as two rows [(1 + c) g, n^T W K] x >= / <= -(1 + c) c0. `normal_reach`
    is the row n^T W K (N,). They admit lambda >= 0 only for v_n^- <= 0: while
    they are active the tool is not allowed to move away from the wall.
    """
    c_lo, c_hi = restitution
    A = np.vstack([np.concatenate([(1.0 + c_lo) * g, normal_reach]),
                   np.concatenate([(1.0 + c_hi) * g, normal_reach])])
    return LinearRows(A, np.array([-(1.0 + c_lo) * c0, -np.inf]),
                      np.array([np.inf, -(1.0 + c_hi) * c0]),
                      np.array([1.0 + c_lo, 1.0 + c_hi]))


def lambda_form_rows(d: np.ndarray, d_qdd: np.ndarray, jump_map_K: np.ndarray, lower: np.ndarray,
                     upper: np.ndarray) -> "LinearRows":
    """Template (eqs. 26-28) with iota = K lambda: lower <= d + d_qdd q_ddot +
    J_Delta K lambda <= upper, for one chosen impulse of the polyhedron.

    d (m,): the quantity at t_k; d_qdd (m x n): its change with q_ddot until
    t_k+1 (zero where the paper's d_k+1^- ~ d_tk is used); jump_map_K (m x N):
    J_Delta_d K_mu, the special Jacobian of eq. 27 times the generators.
    Eq. 29: d = q_dot, d_qdd = dt I, J_Delta = J^T (J J^T)^-1 W; eq. 30:
    d = 0, J_Delta = J^T a / dt; eqs. 31-32: centroidal momentum / velocity.
    """
    A = np.hstack([np.asarray(d_qdd, float), np.asarray(jump_map_K, float)])
    return LinearRows(A, np.asarray(lower, float) - d, np.asarray(upper, float) - d)


def vertex_form_rows(d: np.ndarray, d_qdd: np.ndarray, vertex_jumps: np.ndarray, c0: float,
                     g: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                     num_lambda: int, out: "LinearRows" = None) -> "LinearRows":
    """The robust form: the template (eq. 28) at every vertex of the impulse
    polyhedron instead of for one chosen lambda (beyond the papers).

    The vertices are iota_j = s c_j with s = -v_n^- = -(c0 + g . q_ddot)
    (`ImpulsePolyhedron.vertex_coefficients`), so the jump at vertex j is
    s E_j with E = J_Delta c_j^T (`vertex_jumps`, m x 2N). For s >= 0,
    `d + d_qdd q_ddot + s E_ij <= upper_i` for every j is the single row with
    max_j E_ij (and min_j for the lower bound): 2 m one-sided rows, linear in
    q_ddot only (lambda columns zero). A linear map takes its extremes over
    the polyhedron at vertices, so the bound holds for every impulse in it.

    `out`: LinearRows of that shape (a controller's program arrays, with a
    normal_velocity_coefficient array) to write into instead of new arrays.
    """
    E = np.asarray(vertex_jumps, float)
    m, n = E.shape[0], len(g)
    e_max, e_min = E.max(axis=1), E.min(axis=1)
    if out is None:
        out = LinearRows(np.zeros((2 * m, n + num_lambda)), np.empty(2 * m),
                         np.empty(2 * m), np.empty(2 * m))
    A, lower_rows, upper_rows, coefficient = (out.A, out.lower, out.upper,
                                              out.normal_velocity_coefficient)
    np.subtract(d_qdd, np.multiply.outer(e_max, g), out=A[:m, :n])
    np.subtract(d_qdd, np.multiply.outer(e_min, g), out=A[m:, :n])
    lower_rows[:m], upper_rows[m:] = -np.inf, np.inf
    np.subtract(upper, d, out=upper_rows[:m])
    upper_rows[:m] += e_max * c0
    np.subtract(lower, d, out=lower_rows[m:])
    lower_rows[m:] += e_min * c0
    np.negative(e_max, out=coefficient[:m])
    np.negative(e_min, out=coefficient[m:])
    return out


def robust_form_rows(d: np.ndarray, vertex_jumps: np.ndarray, c0: float, g: np.ndarray,
                     lower: np.ndarray, upper: np.ndarray, dt: float,
                     out: "LinearRows" = None, max_speed: float = np.inf) -> "LinearRows":
    """The robust form of a stacked template whose first n = len(g) quantities
    are the joint velocities (eq. 29: d = q_dot, d_qdd = dt I) and the rest do
    not change with q_ddot (eq. 30 and, if stacked, eqs. 31-32): eq. 29's 2 n
    vertex_form_rows, then the rest's rows merged into one
    (approach_speed_row, with the approach speed at most `max_speed`): 2 n + 1
    rows in q_ddot. `out`: LinearRows of that shape to write into instead of
    new arrays."""
    n = len(g)
    if out is None:
        out = LinearRows(np.zeros((2 * n + 1, n)), np.empty(2 * n + 1), np.empty(2 * n + 1),
                         np.empty(2 * n + 1))
    vertex_form_rows(d[:n], scaled_identity(n, dt), vertex_jumps[:n], c0, g, lower[:n],
                     upper[:n], 0,
                     out=LinearRows(out.A[:2 * n], out.lower[:2 * n], out.upper[:2 * n],
                                    out.normal_velocity_coefficient[:2 * n]))
    speed = approach_speed_row(d[n:], vertex_jumps[n:], c0, g, lower[n:], upper[n:],
                               max_speed)
    out.A[2 * n], out.normal_velocity_coefficient[2 * n] = speed.A[0], 1.0
    out.lower[2 * n], out.upper[2 * n] = speed.lower[0], speed.upper[0]
    return out


def approach_speed_row(d: np.ndarray, vertex_jumps: np.ndarray, c0: float, g: np.ndarray,
                       lower: np.ndarray, upper: np.ndarray,
                       max_speed: float = np.inf) -> "LinearRows":
    """The robust form's rows of the quantities that do not change with q_ddot
    until t_k+1 (d_qdd = 0: the impulsive torque, eq. 30, and the centroidal
    momentum and velocity, eqs. 31-32), merged into one row.

    Their vertex_form_rows are d_i + s max_j E_ij <= upper_i and
    d_i + s min_j E_ij >= lower_i with s = -v_n^- = -(c0 + g . q_ddot): each is
    a half-line in the one scalar s, so together they are an interval
    s_lo <= s <= s_hi, which is the single row

      -s_hi - c0 <= g . q_ddot <= -s_lo - c0    (normal_velocity_coefficient 1):

    the same feasible set in one row instead of 2 m (OSQP's iterations and
    their cost grow with the rows). `max_speed` lowers s_hi to it (the
    calibrated form's extrapolation limit, impact/calibrated_impulses.py).
    ImpactSetError when the interval is empty: then no q_ddot satisfies the
    rows.
    """
    E, d = np.asarray(vertex_jumps, float), np.asarray(d, float)
    # Each row as e s <= r: the max rows as they are, the min rows negated.
    e = np.concatenate([E.max(axis=1), -E.min(axis=1)])
    r = np.concatenate([np.asarray(upper, float) - d, -(np.asarray(lower, float) - d)])
    rising, falling = e > 0, e < 0
    s_hi = np.min(r[rising] / e[rising], initial=max_speed)
    s_lo = np.max(r[falling] / e[falling], initial=-np.inf)
    if not s_lo <= s_hi or np.isnan(e).any() or np.any(r[e == 0] < 0):
        raise ImpactSetError(f"the aware bounds of eqs. 30-32 admit no approach speed "
                         f"(s in [{s_lo}, {s_hi}])")
    return LinearRows(np.asarray(g, float).reshape(1, -1), np.array([-s_hi - c0]),
                      np.array([-s_lo - c0]), np.ones(1))


def vertex_extremes(d: np.ndarray, vertex_jumps: np.ndarray, speed: float) -> np.ndarray:
    """max_j |d + speed E_ij| per row i: the largest magnitude of a post-impact
    quantity over the polyhedron at approach speed `speed` (>= 0)."""
    E = np.asarray(vertex_jumps, float)
    return np.abs(np.asarray(d, float)[:, None] + max(speed, 0.0) * E).max(axis=1)
