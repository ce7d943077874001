"""ImpactAwareQpController: the impact-aware task-space QP (QP paper eqs. 34-36)."""

import dataclasses
import time

import numpy as np
from pydrake.solvers import (
    ClarabelSolver, MathematicalProgram, MathematicalProgramResult, OsqpSolver, SolverOptions)
from pydrake.systems.framework import BasicVector, LeafSystem

from impact_drake.impact import aware_constraints as rows
from impact_drake.impact.impulses import normal_impulse
from impact_drake.impact.inverse_inertia import inverse_inertia_crb, inverse_inertia_gm
from impact_drake.impact.linalg import skew, unit_vector
from impact_drake.impact.polyhedron import (
    friction_cone_generators, impulse_to_joint_velocity, impulse_to_torque)
from impact_drake.robot import (
    CalcFrameKinematics, joint_effort_limits, joint_position_limits, joint_velocity_limits)
from impact_drake.systems.reference_controller import orientation_error_W

#: OSQP statuses that count as a solution: OSQP_SOLVED, OSQP_SOLVED_INACCURATE.
OSQP_SUCCESS = (1, 2)

SOLVERS = ("osqp", "clarabel")

#: The output ports besides `desired_state`, for loggers.
QP_DEBUG_PORTS = ("expected_torque", "qp_status", "commanded_normal_velocity",
                  "predicted_impulsive_torque", "predicted_post_impact_velocity",
                  "predicted_joint_velocity_jump", "chosen_impulse")
TASKS = ("contact_velocity", "orientation", "posture", "regularization")
GAINS = ("contact_velocity", "orientation", "posture_kp", "posture_kd")


@dataclasses.dataclass(frozen=True)
class ControllerStatistics:
    """What one run of the controller did. Step times are wall-clock
    milliseconds of the whole discrete update (kinematics, assembly, solve);
    `failures` counts ticks whose command came from the safe fallback.
    The predictions are those of the last tick with the aware constraints on
    (None if there was none): the approach speed -v_n^- the QP commanded,
    max over the polyhedron of |J^T a iota / dt| (eq. 30) and of the
    post-impact |q_dot| (eq. 29) per joint, the eq. 21 joint-velocity jump and
    the lambda form's chosen impulse K lambda (zeros in the robust form)."""
    steps: int
    step_ms_median: float
    step_ms_p99: float
    failures: int
    last_aware_time: float
    approach_speed: float
    impulsive_torque_bound: np.ndarray
    post_impact_velocity_bound: np.ndarray
    joint_velocity_jump: np.ndarray
    chosen_impulse: np.ndarray


def _check_keys(name, mapping, keys):
    missing = [key for key in keys if key not in mapping]
    unknown = [key for key in mapping if key not in keys]
    if missing or unknown:
        raise ValueError(f"controller.{name} must have exactly the keys {list(keys)}; "
                         f"missing {missing}, unknown {unknown}")
    bad = {key: value for key, value in mapping.items() if not value >= 0}
    if bad:
        raise ValueError(f"controller.{name} must be >= 0, got {bad}")


class ImpactAwareQpController(LeafSystem):
    """The impact-aware task-space QP (eqs. 34-36) as a kinematic controller.

    Every control period it solves, with OSQP, one MathematicalProgram built
    once and updated in place, in x = [q_ddot (n); lambda (N)]:

      min  sum_i w_i ||e_i||^2                                     (eq. 5)
      e_v = J q_ddot + Jdot v - K_v (v_target - J v)   tool-tip velocity
      e_o = J_w q_ddot + Jdot_w v - (k^2 e_R - 2 k w)  tool orientation
      e_p = q_ddot - (kp (q0 - q) - kd v)              posture
      e_r = [q_ddot; lambda]                           regularisation
      s.t. joint position, velocity, acceleration limits (discrete time,
           see `aware_constraints.joint_acceleration_bounds`), torque limits
           M q_ddot + h within the effort limits (eq. 2), and, while the tool
           tip is within `aware_distance` of the expected wall plane and no
           impact was detected: the impulse polyhedron (eq. 33), post-impact
           joint velocity (eq. 29, bounds eq. 37 = the joint velocity limits),
           impulsive joint torque (eq. 30) and, if enabled, the centroidal
           constraints (eqs. 31-32); `robust` enforces eqs. 29-32 at every
           vertex of the polyhedron instead of for one chosen lambda.

    v_target is -reference_velocity n (toward the wall). K_v = 1/dt would
    make the next tick's velocity J (v + q_ddot dt) equal v_target; the
    configured gain reaches it at a finite rate.

    Kinematic (open-loop) control, as the papers run the Panda: the QP's state
    is the controller's own reference (q_d, v_d), integrated by semi-implicit
    Euler v_d += q_ddot dt, q_d += v_d dt, and sent to the plant's stiff joint
    PD as `desired_state`. Closing the QP on the measured velocity would turn
    this integrator into an integral velocity loop around the PD. The
    measured state is read at the switch: on `impact_detected` the reference
    is re-initialised to it (Remark 5.1, "full initialization": the post-impact
    state, which the aware constraints kept within bounds, is feasible for
    the impact-unaware QP) and the tool pulls back along n at `retract_speed`
    for `retract_duration`, then holds.

    Faults: on a solver failure, an infeasible QP, a numerical error or a
    non-finite measured state, the command is the safe fallback (decelerate
    the reference to rest at the acceleration limit inside the joint limits)
    and `failures` is incremented; the output is never NaN.

    The controller knows only `expected_wall_point_W`, not the true wall.

    Input ports: `robot_state` (2n: measured q, v), `impact_detected` (1).
    Output ports:
      `desired_state` (2n): [q_d; v_d] for the PD actuators;
      `expected_torque` (n): M q_ddot + h, the torque the QP expects the
        actuators to deliver (a reference for the detector's torque rule);
      `qp_status` (4): [solved (0/1), failures, aware (0/1), step time ms];
      `commanded_normal_velocity` (1): v_n^-(t_k+1) = n.J v_d+ (m/s, < 0
        toward the wall);
      `predicted_impulsive_torque` (n), `predicted_post_impact_velocity` (n),
      `predicted_joint_velocity_jump` (n), `chosen_impulse` (3): see
        ControllerStatistics; updated on aware ticks and held otherwise.
    """

    def __init__(self, plant, model_instance, impact_model, tool_frame, normal_W,
                 expected_wall_point_W, initial_q, config, wall_friction):
        super().__init__()
        self._plant = plant
        self._instance = model_instance
        self._impact_model = impact_model
        self._tool_frame = tool_frame
        self._config = config
        self._plant_context = plant.CreateDefaultContext()
        tool_instance = tool_frame.body().model_instance()
        self._moving_instances = [model_instance] + (
            [tool_instance] if tool_instance != model_instance else [])
        n = plant.num_velocities(model_instance)
        if plant.num_positions(model_instance) != n or plant.num_velocities() != n:
            raise ValueError("ImpactAwareQpController needs a fixed-base arm whose "
                             "joints are the plant's only degrees of freedom")
        self._n = n
        self._normal = unit_vector(normal_W, "wall normal")
        self._wall_point = np.asarray(expected_wall_point_W, float).reshape(3)
        self._q0 = np.asarray(initial_q, float).reshape(n)
        self._dt = float(config.control_period)
        self._mu = float(config.friction if config.friction is not None else wall_friction)
        self._validate(config)
        self._restitution = tuple(float(c) for c in config.restitution)
        self._torque_bounds = np.asarray(config.impulsive_torque_bounds, float)
        self._position_limits = joint_position_limits(plant, model_instance)
        self._velocity_limits = joint_velocity_limits(plant, model_instance)
        self._effort = joint_effort_limits(plant, model_instance)
        plant.SetPositions(self._plant_context, model_instance, self._q0)
        self._R_WT0 = tool_frame.CalcPoseInWorld(self._plant_context).rotation()
        self._step_ms = []
        self._build_program()

        # Discrete state groups; one periodic update writes them all.
        self._reference = self.DeclareDiscreteState(
            BasicVector(np.concatenate([self._q0, np.zeros(n)])))
        # [retract start (-1 before), solved, failures, aware, step ms, last aware time].
        self._mode = self.DeclareDiscreteState(BasicVector([-1.0, 0, 0, 0, 0, -1.0]))
        self._solution = self.DeclareDiscreteState(self._num_x)
        # [commanded v_n (1), expected torque (n)].
        self._command = self.DeclareDiscreteState(1 + n)
        # [approach speed (1), torque bound (n), velocity bound (n), jump (n), impulse (3)].
        self._predictions = self.DeclareDiscreteState(4 + 3 * n)
        self._state_port = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._detected_port = self.DeclareVectorInputPort("impact_detected", 1)
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._update)

        def output(name, size, group, start):
            ticket = {self.discrete_state_ticket(group)}

            def calc(context, value):
                value.SetFromVector(
                    context.get_discrete_state(group).get_value()[start:start + size])
            self.DeclareVectorOutputPort(name, size, calc, ticket)

        output("desired_state", 2 * n, self._reference, 0)
        output("expected_torque", n, self._command, 1)
        output("qp_status", 4, self._mode, 1)
        output("commanded_normal_velocity", 1, self._command, 0)
        output("predicted_impulsive_torque", n, self._predictions, 1)
        output("predicted_post_impact_velocity", n, self._predictions, 1 + n)
        output("predicted_joint_velocity_jump", n, self._predictions, 1 + 2 * n)
        output("chosen_impulse", 3, self._predictions, 1 + 3 * n)

    @staticmethod
    def _validate(config):
        if config.solver not in SOLVERS:
            raise ValueError(f"controller.solver must be one of {SOLVERS}, got '{config.solver}'")
        _check_keys("weights", config.weights, TASKS)
        _check_keys("task_gains", config.task_gains, GAINS)
        for name in ("reference_velocity", "peak_factor", "impact_duration",
                     "acceleration_limit", "control_period", "retract_duration"):
            value = getattr(config, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"controller.{name} must be finite and > 0, got {value}")
        if not np.isfinite(config.aware_distance) or not np.isfinite(config.retract_speed) \
                or config.retract_speed < 0:
            raise ValueError("controller.aware_distance must be finite and "
                             f"controller.retract_speed finite and >= 0, got "
                             f"{config.aware_distance}, {config.retract_speed}")
        if not np.all(np.asarray(config.impulsive_torque_bounds, float) > 0):
            raise ValueError("controller.impulsive_torque_bounds must be > 0, got "
                             f"{config.impulsive_torque_bounds}")
        if config.centroidal_constraints:
            for name, size in (("com_velocity_bounds", 2), ("angular_momentum_bounds", 3)):
                value = np.asarray(getattr(config, name), float)
                if value.shape != (size,) or not np.all(value > 0):
                    raise ValueError(f"controller.{name} must be {size} values > 0, "
                                     f"got {getattr(config, name)}")

    # ------------------------------------------------------------------
    # The program, built once

    def _build_program(self):
        c, n = self._config, self._n
        # K_mu, fixed by n, mu and the discretisation (eq. 7).
        self._K = friction_cone_generators(self._normal, None, self._mu, c.num_generators,
                                           c.approximation)
        N = self._K.shape[1]
        self._num_x = n + N
        prog = MathematicalProgram()
        self._qdd = prog.NewContinuousVariables(n, "q_ddot")
        self._lam = prog.NewContinuousVariables(N, "lambda")
        x = np.concatenate([self._qdd, self._lam])
        self._cost = prog.AddQuadraticCost(np.eye(self._num_x), np.zeros(self._num_x), x,
                                           is_convex=True)
        self._box = prog.AddBoundingBoxConstraint(
            np.full(self._num_x, -np.inf), np.full(self._num_x, np.inf), x)
        # Rows: torque limits (n), then the aware block.
        centroidal = 5 if c.centroidal_constraints else 0
        aware_rows = 2 * (2 * n + centroidal) if c.robust else 2 + 2 * n + centroidal
        self._num_aware_rows = aware_rows
        num_rows = n + aware_rows
        self._rows = prog.AddLinearConstraint(
            np.zeros((num_rows, self._num_x)), np.full(num_rows, -np.inf),
            np.full(num_rows, np.inf), x)
        self._prog = prog
        self._options = SolverOptions()
        if c.solver == "osqp":
            self._solver = OsqpSolver()
            # rho: the task costs are stiff (weights / dt^2) next to the rows.
            for name, value in (("eps_abs", 1e-5), ("eps_rel", 1e-5), ("max_iter", 4000),
                                ("rho", 1e-3)):
                self._options.SetOption(OsqpSolver.id(), name, value)
        else:
            self._solver = ClarabelSolver()
        self._result = MathematicalProgramResult()

    # ------------------------------------------------------------------
    # One tick

    def _kinematics(self, q, v):
        plant, ctx = self._plant, self._plant_context
        plant.SetPositions(ctx, self._instance, q)
        plant.SetVelocities(ctx, self._instance, v)
        point = self._impact_model.CalcFromContext(ctx)
        tool = CalcFrameKinematics(plant, ctx, self._tool_frame)
        h = plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx)
        return point, tool, h

    def _task_cost(self, point, tool, q, v, v_target):
        """0.5 x^T Q x + b^T x = sum_i w_i ||A_i q_ddot - r_i||^2 (+ regularisation)."""
        w, k = self._config.weights, self._config.task_gains
        J_w = tool.J[:3]
        omega = J_w @ v
        e_R = orientation_error_W(self._R_WT0, tool.X_WF.rotation())
        k_o = k["orientation"]
        tasks = (
            (w["contact_velocity"], point.J,
             k["contact_velocity"] * (v_target - point.J @ v) - point.Jdot_v),
            (w["orientation"], J_w, k_o**2 * e_R - 2.0 * k_o * omega - tool.Jdot_v[:3]),
            (w["posture"], np.eye(self._n), k["posture_kp"] * (self._q0 - q)
             - k["posture_kd"] * v),
        )
        Q = np.eye(self._num_x) * (2.0 * w["regularization"])
        b = np.zeros(self._num_x)
        n = self._n
        for weight, A, r in tasks:
            Q[:n, :n] += 2.0 * weight * A.T @ A
            b[:n] -= 2.0 * weight * A.T @ r
        return Q, b

    def _aware_rows(self, point, v, prediction, W):
        """The impact-aware block (eqs. 29-33) and the maps the predictions use."""
        c, n, dt = self._config, self._n, self._dt
        c0, g = prediction
        C = rows.unit_speed_vertices(W, self._normal, self._K, self._restitution).T
        J_dq = impulse_to_joint_velocity(point.J, W)
        J_tau = impulse_to_torque(point.J, c.peak_factor, c.impact_duration)
        maps = [(v, dt * np.eye(n), J_dq, *self._velocity_limits),
                (np.zeros(n), np.zeros((n, n)), J_tau, -self._torque_bounds,
                 self._torque_bounds)]
        if c.centroidal_constraints:
            p_cp = point.com_to_contact_W
            L = self._angular_momentum(point)
            com_velocity = self._com_velocity()
            L_bar = np.asarray(c.angular_momentum_bounds, float)
            c_bar = np.asarray(c.com_velocity_bounds, float)
            maps += [(L, np.zeros((3, n)), skew(p_cp), -L_bar, L_bar),      # eq. 31
                     (com_velocity[:2], np.zeros((2, n)), np.eye(3)[:2] / point.mass,
                      -c_bar, c_bar)]                                          # eq. 32
        if c.robust:
            blocks = [rows.vertex_form_rows(d, d_qdd, J @ C, c0, g, lo, hi, self._K.shape[1])
                      for d, d_qdd, J, lo, hi in maps]
        else:
            blocks = [rows.restitution_plane_rows(self._normal @ W @ self._K, c0, g,
                                                  self._restitution)]
            blocks += [rows.lambda_form_rows(d, d_qdd, J @ self._K, lo, hi)
                       for d, d_qdd, J, lo, hi in maps]
        return blocks, C, J_dq, J_tau

    def _angular_momentum(self, point):
        plant, ctx = self._plant, self._plant_context
        return plant.CalcSpatialMomentumInWorldAboutPoint(
            ctx, self._moving_instances, point.com_W).rotational()

    def _com_velocity(self):
        return self._plant.CalcCenterOfMassTranslationalVelocityInWorld(
            self._plant_context, self._moving_instances)

    def _solve(self, Q, b, box, blocks, warm_start):
        self._cost.evaluator().UpdateCoefficients(Q, b, 0.0, is_convex=True)
        self._box.evaluator().set_bounds(*box)
        A = np.vstack([block.A for block in blocks])
        lower = np.concatenate([block.lower for block in blocks])
        upper = np.concatenate([block.upper for block in blocks])
        self._rows.evaluator().UpdateCoefficients(A, lower, upper)
        self._solver.Solve(self._prog, warm_start, self._options, self._result)
        if self._config.solver == "osqp":
            success = self._result.get_solver_details().status_val in OSQP_SUCCESS
        else:
            success = self._result.is_success()
        x = self._result.get_x_val()
        return x if success and np.all(np.isfinite(x)) else None

    def _update(self, context, discrete_state):
        start = time.perf_counter()
        c, n, dt = self._config, self._n, self._dt
        reference = context.get_discrete_state(self._reference).get_value()
        q, v = reference[:n].copy(), reference[n:].copy()
        retract_start, _, failures, _, _, last_aware = \
            context.get_discrete_state(self._mode).get_value()
        predictions = context.get_discrete_state(self._predictions).get_value().copy()
        measured = self._state_port.Eval(context)
        sensor_ok = bool(np.all(np.isfinite(measured)))
        now = context.get_time()
        if retract_start < 0 and self._detected_port.Eval(context)[0] > 0.5:
            retract_start = now
            if sensor_ok:  # Remark 5.1: switch by full initialisation.
                q, v = measured[:n].copy(), measured[n:].copy()
        box_qdd = rows.joint_acceleration_bounds(
            q, v, self._position_limits, self._velocity_limits, c.acceleration_limit, dt)
        N = self._K.shape[1]
        x, aware, point = None, False, None
        try:
            point, tool, h = self._kinematics(q, v)
            prediction = rows.normal_velocity_prediction(
                self._normal @ point.J, v, self._normal @ point.Jdot_v, dt)
            distance = self._normal @ (point.contact_point_W - self._wall_point)
            aware = bool(c.impact_aware and retract_start < 0 and distance <= c.aware_distance)
            v_target = self._target_velocity(now, retract_start)
            Q, b = self._task_cost(point, tool, q, v, v_target)
            blocks = [rows.torque_limit_rows(point.M, h, self._effort, N)]
            lambda_box = (np.zeros(N), np.zeros(N))
            if aware:
                W = self._inverse_inertia(point)
                aware_blocks, C, J_dq, J_tau = self._aware_rows(point, v, prediction, W)
                blocks += aware_blocks
                if not c.robust:
                    lambda_box = (np.zeros(N), np.full(N, np.inf))
            else:
                blocks.append(rows.LinearRows(np.zeros((self._num_aware_rows, self._num_x)),
                                              np.full(self._num_aware_rows, -np.inf),
                                              np.full(self._num_aware_rows, np.inf)))
            box = (np.concatenate([box_qdd[0], lambda_box[0]]),
                   np.concatenate([box_qdd[1], lambda_box[1]]))
            warm = context.get_discrete_state(self._solution).get_value()
            x = self._solve(Q, b, box, blocks, warm) if sensor_ok else None
        except (ValueError, RuntimeError):
            x = None
        solved = x is not None
        if solved:
            qdd = x[:n]
        else:
            failures += 1
            qdd = np.clip(-v / dt, *box_qdd)  # decelerate to rest within the limits
            x = np.concatenate([qdd, np.zeros(N)])
        v_next = v + qdd * dt
        q_next = q + v_next * dt
        v_n, torque = 0.0, np.zeros(n)
        if point is not None:
            c0, g = prediction
            v_n, torque = c0 + g @ qdd, point.M @ qdd + h
        if solved and aware:
            last_aware = now
            predictions = self._predictions_at(point, W, C, J_dq, J_tau, v_next, v_n,
                                               x[n:])
        discrete_state.set_value(self._reference, np.concatenate([q_next, v_next]))
        discrete_state.set_value(self._solution, x)
        discrete_state.set_value(self._command, np.concatenate([[v_n], torque]))
        discrete_state.set_value(self._predictions, predictions)
        step_ms = 1e3 * (time.perf_counter() - start)
        self._step_ms.append(step_ms)
        discrete_state.set_value(self._mode, [retract_start, float(solved), failures,
                                              float(aware), step_ms, last_aware])

    def _inverse_inertia(self, point):
        if self._config.inverse_inertia == "gm":
            return inverse_inertia_gm(point.M, point.J)
        return inverse_inertia_crb(point.mass, point.com_W, point.inertia_com_W,
                                   point.contact_point_W)

    def _predictions_at(self, point, W, C, J_dq, J_tau, v_next, v_n, lam):
        """[speed, max |torque|, max |q_dot+|, eq. 21 jump, K lambda] at v_n^-;
        C (3 x 2N): the polyhedron's vertices per unit approach speed."""
        speed = max(-v_n, 0.0)
        jump = np.zeros(self._n)
        if speed > 0:
            v_minus = point.J @ v_next
            v_minus += (v_n - self._normal @ v_minus) * self._normal  # n . v^- = v_n^-
            jump = J_dq @ normal_impulse(W, self._normal, v_minus, self._restitution[0])
        chosen = np.zeros(3) if self._config.robust else self._K @ lam
        return np.concatenate([
            [speed], rows.vertex_extremes(np.zeros(self._n), J_tau @ C, speed),
            rows.vertex_extremes(v_next, J_dq @ C, speed), jump, chosen])

    def _target_velocity(self, now, retract_start):
        c = self._config
        if retract_start < 0:
            return -c.reference_velocity * self._normal
        if now - retract_start < c.retract_duration:
            return c.retract_speed * self._normal
        return np.zeros(3)

    # ------------------------------------------------------------------
    # Read-out

    def GetStatistics(self, context):
        """A ControllerStatistics from `context` (this system's) and the step times
        measured since construction."""
        mode = context.get_discrete_state(self._mode).get_value()
        p = context.get_discrete_state(self._predictions).get_value()
        n = self._n
        times = np.asarray(self._step_ms) if self._step_ms else np.zeros(1)
        aware_seen = mode[5] >= 0
        return ControllerStatistics(
            steps=len(self._step_ms), step_ms_median=float(np.median(times)),
            step_ms_p99=float(np.percentile(times, 99)), failures=int(mode[2]),
            last_aware_time=float(mode[5]) if aware_seen else None,
            approach_speed=float(p[0]) if aware_seen else None,
            impulsive_torque_bound=p[1:1 + n].copy() if aware_seen else None,
            post_impact_velocity_bound=p[1 + n:1 + 2 * n].copy() if aware_seen else None,
            joint_velocity_jump=p[1 + 2 * n:1 + 3 * n].copy() if aware_seen else None,
            chosen_impulse=p[1 + 3 * n:].copy() if aware_seen else None)
