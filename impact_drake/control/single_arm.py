"""ImpactAwareQp: one tick of the single-arm impact-aware task-space QP (QP paper eqs. 34-36)
on plain arrays, without a Context. ImpactAwareQpController wraps it in Drake state."""

import numpy as np
from pydrake.solvers import MathematicalProgram

from impact_drake.control import single_arm_rows
from impact_drake.control.aware_forms import ResolveAwareForm
from impact_drake.control.solver import SLACK_COST, SLACK_SCALE, QpSolver
from impact_drake.control.ticks import AwarePredictions, QpTick, TickPlan
from impact_drake.impact import COMPILED_KERNELS_AVAILABLE
from impact_drake.impact import aware_constraints as rows
from impact_drake.impact.impulses import ImpactSetError
from impact_drake.impact.linalg import unit_vector
from impact_drake.impact.polyhedron import friction_cone_generators
from impact_drake.robot import (
    joint_effort_limits, joint_position_limits, joint_velocity_limits, orientation_error_W)
from impact_drake.scenario import ValidateQpConfig, controller_form


class ImpactAwareQp:
    """The program of ImpactAwareQpController (see there for the QP, eqs. 5,
    29-36), built once and updated in place every tick, on the controller
    model's own plant context. `Step` takes the reference (q, v), the time and
    the retract start time (< 0 before detection) and returns a QpTick."""

    def __init__(self, controller_model, normal_W, expected_wall_point_W, initial_q, config,
                 parameters, command_limits=None):
        plant, model_instance = controller_model.plant, controller_model.robot
        tool_frame = controller_model.tool_frame
        self._plant = plant
        self._impact_model = controller_model.impact_model
        self._tool_frame = tool_frame
        self._config = config
        self._parameters = parameters
        self._plant_context = plant.CreateDefaultContext()
        tool_instance = tool_frame.body().model_instance()
        self._moving_instances = [model_instance] + (
            [tool_instance] if tool_instance != model_instance else [])
        n = plant.num_velocities(model_instance)
        if plant.num_positions(model_instance) != n or plant.num_velocities() != n:
            raise ValueError("ImpactAwareQpController needs a fixed-base arm whose "
                             "joints are the plant's only degrees of freedom")
        self.n = n
        self._normal = unit_vector(normal_W, "wall normal")
        self._wall_point = np.asarray(expected_wall_point_W, float).reshape(3)
        self.q0 = np.asarray(initial_q, float).reshape(n)
        self.dt = float(config.control_period)
        ValidateQpConfig(config)
        #: The aware form (control/aware_forms.py): its set's columns C, its
        #: bounds' offsets, its approach-speed cap, its predictions' extremes.
        self.form = ResolveAwareForm(controller_form(config), config.calibrated_set,
                                     config.max_approach_speed)
        self._restitution = parameters.restitution
        self._torque_bounds = np.asarray(config.impulsive_torque_bounds, float)
        self._position_limits = joint_position_limits(plant, model_instance)
        self._velocity_limits = joint_velocity_limits(plant, model_instance)
        self._effort = joint_effort_limits(plant, model_instance)
        # Within the robot's command limits (franka_limits.JointCommandLimits)
        # when it has them, so that its rate limiter passes every command.
        self._command_limits = command_limits
        acceleration = (config.acceleration_limit if command_limits is None else
                        np.minimum(config.acceleration_limit, command_limits.acceleration))
        self._acceleration_bounds = rows.JointAccelerationBounds(
            self._position_limits, self._velocity_limits, acceleration, self.dt)
        plant.SetPositions(self._plant_context, model_instance, self.q0)
        self._R_WT0 = tool_frame.CalcPoseInWorld(self._plant_context).rotation()
        self._R_WT0_matrix = self._R_WT0.matrix()
        #: The expected torque at rest: the model's gravity torque at q0.
        self.rest_torque = -plant.CalcGravityGeneralizedForces(self._plant_context)
        # ValueError now, not at the first tick, for a tool frame off the contact point.
        self._impact_model.CalcFromContextWithFrame(self._plant_context, tool_frame)
        self._build_program()

    @property
    def num_x(self) -> int:
        """Size of x = [q_ddot (n); lambda (N); slack (0 or 1)]."""
        return self._num_x

    @property
    def uses_compiled_kernels(self) -> bool:
        """Whether the ticks run the compiled kernels: the kinematics
        (compiled_kinematics), the task cost and the acceleration box on every
        tick (impact/compiled.py), the robust form's aware block."""
        return self._kernels is not None

    @property
    def num_lambda(self) -> int:
        return self._num_lambda

    def _build_program(self):
        c, p, n = self._config, self._parameters, self.n
        # K_mu, fixed by n, mu and the discretisation (eq. 7).
        self._K = friction_cone_generators(self._normal, None, p.friction, p.num_generators,
                                           p.approximation)
        self._K_norms = np.linalg.norm(self._K, axis=0)
        # lambda only where the lambda form needs it; the robust rows are in q_ddot only.
        N = self._K.shape[1] if c.impact_aware and not self.form.vertex else 0
        self._num_lambda = N
        self._num_slack = 1 if c.impact_aware else 0
        self._num_x = n + N + self._num_slack
        prog = MathematicalProgram()
        qdd = prog.NewContinuousVariables(n, "q_ddot")
        lam = prog.NewContinuousVariables(N, "lambda")
        slack = prog.NewContinuousVariables(self._num_slack, "normal_velocity_slack")
        x = np.concatenate([qdd, lam, slack])
        # The program's three evaluators, updated in place every tick (held here:
        # Binding.evaluator() makes a new Python handle at every call).
        self._cost = prog.AddQuadraticCost(np.eye(self._num_x), np.zeros(self._num_x), x,
                                           is_convex=True).evaluator()
        self._box = prog.AddBoundingBoxConstraint(
            np.full(self._num_x, -np.inf), np.full(self._num_x, np.inf), x).evaluator()
        # Rows: torque limits (n), then the aware block.
        centroidal = 5 if c.centroidal_constraints else 0
        # The vertex forms: eq. 29's vertex rows (2 n) and eqs. 30-32's merged
        # into one (aware_constraints.robust_form_rows).
        aware_rows = 2 * n + 1 if self.form.vertex else 2 + 2 * n + centroidal
        num_rows = n + aware_rows
        self._rows = prog.AddLinearConstraint(
            np.zeros((num_rows, self._num_x)), np.full(num_rows, -np.inf),
            np.full(num_rows, np.inf), x).evaluator()
        self._prog = prog
        # The row coefficients and the box, rewritten in place every tick; the
        # aware block (rows n:) stays zero and unbounded while it is off.
        self._A = np.zeros((num_rows, self._num_x))
        self._lower = np.full(num_rows, -np.inf)
        self._upper = np.full(num_rows, np.inf)
        self._box_lower = np.zeros(self._num_x)  # lambda, slack >= 0
        self._box_upper = np.zeros(self._num_x)  # <= 0 while the aware rows are off
        self._aware_rows_written = False
        # The robust form's rows are written in place (robust_form_rows' `out`).
        self._aware_block = rows.LinearRows(
            self._A[n:, :n], self._lower[n:], self._upper[n:], np.empty(aware_rows))
        self._maps = single_arm_rows.aware_maps(n, self.dt, self._velocity_limits,
                                                self._torque_bounds, c)
        w, k = c.weights, c.task_gains
        self._weights = w
        self._cost_rows = single_arm_rows.task_cost_rows(w, k)
        self._Q = 2.0 * w["regularization"] * np.eye(self._num_x)
        self._Q[n + N:, n + N:] *= SLACK_SCALE**2
        #: x in the program's units is x / _x_unit: sigma / dt over SLACK_SCALE.
        self._x_unit = np.ones(self._num_x)
        self._x_unit[n + N:] = SLACK_SCALE
        self._b = np.zeros(self._num_x)
        self._solver = QpSolver(c.solver)
        self._approach_target = -c.reference_velocity * self._normal
        self._retract_target = c.retract_speed * self._normal
        self._rest_target = np.zeros(3)
        for target in (self._approach_target, self._retract_target, self._rest_target):
            target.flags.writeable = False
        self._kernels = self._load_kernels()

    def _load_kernels(self):
        """impact_drake.impact.compiled when `compiled` asks for it and numba is
        installed, else None; then also the compiled kinematics, and the
        buffers of the robust block when the tick is that block's (robust
        form, W_crb, no centroidal rows, no max_approach_speed)."""
        c = self._config
        self._compiled_block = False
        if not (c.compiled and COMPILED_KERNELS_AVAILABLE):
            return None
        # deferred: numba: its compile or cache load (0.8 s) only where the compiled kernels run
        from impact_drake.compiled_kinematics import CompiledTreeKinematicsOrNone
        from impact_drake.impact import compiled  # compiles or loads numba's cache once
        self._tree = CompiledTreeKinematicsOrNone(
            self._plant, self._plant_context,
            [(self._tool_frame, self._impact_model.moving_body_indices)])
        if self._tree is None:  # a model the kernels do not represent: numpy
            return None
        self._compiled_block = (c.impact_aware and self.form.robust_kernel
                                and not c.centroidal_constraints
                                and self._parameters.inverse_inertia == "crb"
                                and c.max_approach_speed is None)  # the kernel has no cap
        n, k, bounds = self.n, c.task_gains, self._acceleration_bounds
        self._compiled_g = np.zeros(n)
        # The kernels' records (compiled.py), as the tuples they take.
        self._task_gains = tuple(compiled.TaskGains(
            row_weights=self._cost_rows.row_weights,
            row_velocity_gains=self._cost_rows.row_velocity_gains,
            orientation_gain=float(k["orientation"]), velocity_gain=float(k["contact_velocity"]),
            posture_kp=float(k["posture_kp"]), posture_kd=float(k["posture_kd"]),
            posture_weight=float(self._weights["posture"]),
            q_ddot_diagonal=float(self._cost_rows.q_ddot_diagonal)))
        self._acceleration_box = tuple(compiled.AccelerationBox(
            bounds.q_limit, bounds.v_limit, bounds.acceleration_limit, bounds.two_a_b))
        self._plan_rows = tuple(compiled.TickRows(  # the q_ddot part of the program's arrays
            Q=self._Q[:n, :n], b=self._b[:n], A=self._A[:n, :n], lower=self._lower[:n],
            upper=self._upper[:n], box_lower=self._box_lower[:n], box_upper=self._box_upper[:n],
            g=self._compiled_g))
        if self._compiled_block:
            block = self._aware_block
            self._compiled_E = np.zeros((2 * n, 2 * self._K.shape[1]))
            self._compiled_W, self._compiled_J_dq = np.zeros((3, 3)), np.zeros((n, 3))
            self._robust_polyhedron = compiled.robust_polyhedron(
                self._normal, self._K, self._parameters, self.dt, self._maps.lower,
                self._maps.upper)
            self._robust_block = tuple(compiled.RobustBlock(
                block.A, block.lower, block.upper, block.normal_velocity_coefficient,
                self._compiled_E, self._compiled_W, self._compiled_J_dq))
        return compiled

    # ------------------------------------------------------------------
    # One tick

    def Step(self, q: np.ndarray, v: np.ndarray, now: float, retract_start: float,
             warm_start: np.ndarray, sensor_ok: bool = True) -> QpTick:
        """Plans and solves the tick at the reference (q, v); on any failure
        (or `sensor_ok` False: no solve) the safe fallback: decelerate to rest
        at the acceleration limit inside the joint limits. Then integrates
        v+ = v + q_ddot dt, q+ = q + v+ dt."""
        n, dt = self.n, self.dt
        q, v = np.asarray(q, float), np.asarray(v, float)  # the kernels take float arrays
        plan, x = None, None
        try:
            plan = self._plan(q, v, now, retract_start)
            if sensor_ok:
                x = self._solve(plan, warm_start)
        except (ImpactSetError, np.linalg.LinAlgError):  # an unbounded set, a singular J
            x = None
        solved = x is not None
        if solved:
            qdd = x[:n]
        else:
            qdd = np.clip(-v / dt, *self._acceleration_bounds(q, v))
            x = np.concatenate([qdd, np.zeros(self._num_lambda + self._num_slack)])
        v_next = v + qdd * dt
        if plan is None:
            return QpTick(x, solved, False, q + v_next * dt, v_next, 0.0, np.zeros(n))
        v_n = plan.c0 + plan.g @ qdd
        predictions = (self._predictions_at(plan, v_next, v_n, x[n:])
                       if solved and plan.aware else None)
        return QpTick(x, solved, plan.aware, q + v_next * dt, v_next, float(v_n),
                      plan.M @ qdd + plan.h, predictions)

    def _plan(self, q, v, now, retract_start):
        """Kinematics at (q, v) and the program's coefficients for this tick,
        written into the arrays the program is updated from."""
        c, n = self._config, self.n
        v_target = self._target_velocity(now, retract_start)
        plan = (self._compiled_plan if self._kernels is not None else self._numpy_plan)(
            v_target, q, v)
        plan.aware = aware = bool(c.impact_aware and retract_start < 0
                                  and plan.distance <= c.aware_distance)
        self._b[n + self._num_lambda:] = SLACK_COST * SLACK_SCALE if aware else 0.0
        self._box_upper[n:] = np.inf if aware else 0.0
        A, lower, upper = self._A, self._lower, self._upper
        if aware:
            if plan.point is None:  # the compiled kinematics' point, at (q, v)
                plan.point = self._tree.ImpactPoint(
                    0, q, v, self._impact_model.actuated_velocity_indices)
            self._aware_rows(plan, v)
        elif self._aware_rows_written:
            A[n:] = 0.0
            lower[n:], upper[n:] = -np.inf, np.inf
        self._aware_rows_written = aware
        return plan

    def _numpy_plan(self, v_target, q, v):
        """_plan's kinematics from the plant (RobotImpactModel) and its
        coefficients of every tick in numpy: the task cost (eq. 5), the
        torque rows (eq. 2: -tau_max <= M q_ddot + h <= tau_max), the
        acceleration box and v_n^- = c0 + g . q_ddot; returns the TickPlan."""
        n, dt = self.n, self.dt
        plant, ctx = self._plant, self._plant_context
        # The arm's joints are the plant's only ones (checked in __init__).
        plant.SetPositionsAndVelocities(ctx, np.concatenate([q, v]))
        point, tool = self._impact_model.CalcFromContextWithFrame(ctx, self._tool_frame)
        # h = C v - tau_g
        plan = TickPlan(point.M, plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx),
                     point)
        plan.c0, plan.g = rows.normal_velocity_prediction(
            self._normal @ point.J, v, self._normal @ point.Jdot_v, dt)
        plan.distance = self._normal @ (point.contact_point_W - self._wall_point)
        e_R = orientation_error_W(self._R_WT0, tool.X_WF.rotation())
        single_arm_rows.task_cost(tool.J, tool.Jdot_v, e_R, q, v, self.q0, v_target,
                                  self._config.task_gains, self._weights["posture"],
                                  self._cost_rows, self._Q, self._b)
        self._A[:n, :n] = point.M
        np.subtract(-self._effort, plan.h, out=self._lower[:n])
        np.subtract(self._effort, plan.h, out=self._upper[:n])
        self._box_lower[:n], self._box_upper[:n] = self._acceleration_bounds(q, v)
        return plan

    def _compiled_plan(self, v_target, q, v):
        """_numpy_plan by the compiled kinematics (CompiledTreeKinematics: the
        tool frame at the contact point, the arm's CRB) and
        compiled.tick_coefficients. The TickPlan's arrays are the kernels'
        buffers, overwritten at the next tick."""
        tree = self._tree.Calc(q, v)
        plan = TickPlan(tree.M, tree.h)
        plan.g = self._compiled_g
        plan.c0, plan.distance = self._kernels.tick_coefficients(
            tree.J_V[0], tree.bias_V[0], self._R_WT0_matrix, tree.R_WF[0], v_target,
            q, v, self.q0, self._task_gains, tree.M, tree.h, self._effort, self._normal,
            tree.p_WF[0], self._wall_point, self.dt, self._acceleration_box,
            self._plan_rows)
        return plan

    def _aware_rows(self, plan, v):
        """Writes the impact-aware block (rows n:) of the program: eq. 33 and
        eqs. 29-32 (lambda form), or eqs. 29-32 at the polyhedron's vertices
        (robust form), at the predicted set (predicted form) or at the
        calibrated set's vertices (calibrated form), with the slack's column."""
        coefficient = self._compiled_aware_rows(plan, v) if self._compiled_block else None
        if coefficient is None:
            coefficient = self._numpy_aware_rows(plan, v)
        if self._num_slack:
            np.multiply(coefficient, self.dt * SLACK_SCALE, out=self._A[self.n:, -1])

    def _numpy_aware_rows(self, plan, v):
        """_aware_rows' block (without the slack column) in numpy; returns its
        normal_velocity_coefficient."""
        c, n, point = self._config, self.n, plan.point
        W, J_dq, J_tau = single_arm_rows.impact_maps(point, self._parameters)
        plan.W, plan.J_dq = W, J_dq
        # The stacked maps: eq. 29 (d = q_dot, J_Delta = J_dq), eq. 30 (d = 0,
        # J_Delta = J^T a / dt) and, if on, eqs. 31-32 (centroidal).
        d, J_Delta = self._maps.d, self._maps.J_Delta
        d[:n], J_Delta[:n], J_Delta[n:2 * n] = v, J_dq, J_tau
        if c.centroidal_constraints:
            ctx, instances = self._plant_context, self._moving_instances
            if self._kernels is not None:  # compiled kinematics: the context is not at (q, v)
                self._plant.SetPositionsAndVelocities(ctx, np.concatenate([point.q, v]))
            single_arm_rows.CalcCentroidalMaps(self._plant, ctx, instances, point, self._maps, n)
        form = self.form
        C = form.columns(point, W, self._normal, self._parameters, self._K, self._K_norms)
        plan.J_Delta = J_Delta
        if form.vertex:
            lower, upper = form.bounds(J_Delta, self._maps.lower, self._maps.upper)
            E = J_Delta @ C
            plan.E_dq, plan.E_tau = E[:n], E[n:2 * n]
            block = rows.robust_form_rows(d, E, plan.c0, plan.g, lower, upper, self.dt,
                                          out=self._aware_block, max_speed=form.max_speed)
        else:
            plan.E_dq, plan.E_tau = J_dq @ C, J_tau @ C
            block = single_arm_rows.lambda_block(self._normal, W, self._K, self._restitution,
                                                 plan.c0, plan.g, self._maps)
            N = self._num_lambda
            self._A[n:, :n + N] = block.A
            self._lower[n:], self._upper[n:] = block.lower, block.upper
        return block.normal_velocity_coefficient

    def _compiled_aware_rows(self, plan, v):
        """_aware_rows' robust block (without the slack column) by
        compiled.robust_aware_block; returns its normal_velocity_coefficient,
        or None (nothing written that the numpy path does not rewrite) when one
        of the kernel's checks fails, for the numpy path to raise or to decide."""
        point, kernels = plan.point, self._kernels
        status = kernels.robust_aware_block(
            point.J, point.mass, point.inertia_com_W, point.com_to_contact_W, v, plan.c0,
            plan.g, self._robust_polyhedron, self._robust_block)
        if status != kernels.OK:
            return None
        plan.compiled = True
        plan.W, plan.J_dq = self._compiled_W, self._compiled_J_dq
        plan.E_dq, plan.E_tau = self._compiled_E[:self.n], self._compiled_E[self.n:]
        return self._aware_block.normal_velocity_coefficient

    def _solve(self, plan, warm_start):
        """x from the solver (QpSolver), or None on its failure."""
        self._cost.UpdateCoefficients(self._Q, self._b, 0.0, is_convex=True)
        if self._command_limits is not None:
            n = self.n
            rows.jerk_limited_box(self._box_lower[:n], self._box_upper[:n], warm_start[:n],
                                  self._command_limits.jerk, self.dt)
        self._box.set_bounds(self._box_lower, self._box_upper)
        self._rows.UpdateCoefficients(self._A, self._lower, self._upper)
        x = self._solver.Solve(self._prog, warm_start / self._x_unit)
        return None if x is None else x * self._x_unit

    def _predictions_at(self, plan, v_next, v_n, lam):
        """The AwarePredictions at the commanded v_n^-."""
        speed = max(-v_n, 0.0)
        jump = np.zeros(self.n)
        if speed > 0:  # eq. 12 with c_lo, then eq. 21: J_dq iota_n
            jump = plan.J_dq @ ((1.0 + self._restitution[0]) * speed
                                / (self._normal @ plan.W @ self._normal) * self._normal)
        N = self._num_lambda
        chosen = self._K @ lam[:N] if N else np.zeros(3)
        if plan.compiled:
            velocity_bound, torque_bound = np.empty(self.n), np.empty(self.n)
            self._kernels.vertex_extremes_pair(self._compiled_E, v_next, speed,
                                               velocity_bound, torque_bound)
        else:
            velocity_bound, torque_bound = self.form.extremes(
                plan.E_dq, plan.E_tau, plan.J_Delta, v_next, speed)
        return AwarePredictions(
            approach_speed=speed, impulsive_torque_bound=torque_bound,
            post_impact_velocity_bound=velocity_bound,
            joint_velocity_jump=jump, chosen_impulse=chosen,
            normal_velocity_slack=float(self.dt * lam[N]) if self._num_slack else 0.0)

    def _target_velocity(self, now, retract_start):
        """The tool tip's velocity target: the approach, the retract or rest
        (arrays made once, read-only)."""
        if retract_start < 0:
            return self._approach_target
        if now - retract_start < self._config.retract_duration:
            return self._retract_target
        return self._rest_target
