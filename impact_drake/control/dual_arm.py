"""DualArmImpactAwareQp: one tick of the dual-arm impact-aware task-space QP
(QP paper eq. 39 with two fixed bases) on plain arrays.

ImpactAwareQp (single_arm.py) plans one arm against one wall; here one
program holds both arms (14 joints), so that a synchronisation task can couple
them. The math is the same: the impulse polyhedron's vertices
(impact.polyhedron.vertex_coefficients), the robust vertex form of eqs. 29-30
(impact.aware_constraints.robust_form_rows) for each arm independently, as the
paper formulates them (Sec. 6.2.2), or the predicted or calibrated form's set
(control/aware_forms.py, one form object per arm: each arm its own calibrated
set), the normal-velocity slack and the joint limits of aware_constraints.

x = [q_ddot (14); sigma_left / dt; sigma_right / dt].

  min  sum_arms w_v ||J_i q_ddot + Jdot_i v - K_v (v_target_i - J_i v)||^2   contact velocity
     + w_s (g_s q_ddot + b_s - (-kp e_s - kd de_s))^2                       synchronisation
     + sum_arms w_o ||orientation error acceleration||^2 + w_p posture + w_r ||x||^2
       (posture: q_ddot = kp (q0 - q) - kd v, with kp = 0 for a grasping arm)
  s.t. joint position / velocity / acceleration limits, torque limits (eq. 2),
       for each arm while aware: eqs. 29-30 at every vertex of its polyhedron.

Synchronisation: s_i = n_i.(p_i - p_face_i) is palm i's distance to its
expected box face (n_i out of the box toward palm i); the task drives
e_s = s_left - s_right + v_ref * arrival_offset to zero (Sec. 6.2.2: "The QP
synchronized the two impacts"), until the first detection.

After palm i's detection (Remark 5.1) its aware rows are off and its velocity
target becomes the grasp: the admittance k_a (f_squeeze - f_n,i) along its
approach direction, plus the common lift velocity once the lift started.
"""

import numpy as np
from pydrake.solvers import MathematicalProgram

from impact_drake.control import dual_arm_rows
from impact_drake.control.aware_forms import ResolveAwareForm
from impact_drake.control.solver import SLACK_COST, SLACK_SCALE, QpSolver
from impact_drake.control.ticks import ArmPlan, ArmTickState, DualArmTick, GraspInputs
from impact_drake.impact import COMPILED_KERNELS_AVAILABLE
from impact_drake.impact import aware_constraints as rows
from impact_drake.impact.impulses import ImpactSetError
from impact_drake.impact.linalg import unit_vector
from impact_drake.impact.polyhedron import friction_cone_generators
from impact_drake.robot import joint_effort_limits, joint_position_limits, joint_velocity_limits


class DualArmImpactAwareQp:
    """The dual-arm program, built once, updated in place every tick on the
    controller model's own plant (one kinematics pass per arm:
    RobotImpactModel.CalcFromContextWithFrame at the palm frame).

    `compiled` (with numba installed): the kinematics of both palms in one
    call (compiled_kinematics), the task cost, the torque rows, the
    acceleration box and, in the robust form with W_crb, each arm's aware
    block by impact/compiled.py's kernels; the plant's kinematics and the
    numpy methods the kernels name stay the reference
    (tests/test_dual_arm_kernels.py holds the two to 1e-12)."""

    def __init__(self, controller_model, expected_box_center_W, expected_box_width,
                 initial_q, config, grasp, parameters, compiled: bool = True,
                 command_limits=None):
        plant = controller_model.plant
        self._plant, self._arms = plant, controller_model.arms
        self._context = plant.CreateDefaultContext()
        self._config, self._grasp, self._parameters = config, grasp, parameters
        #: Per arm, the aware form (control/aware_forms.py): robust, predicted
        #: or calibrated on the arm's set in config.calibrated_sets.
        self.forms = [ResolveAwareForm(
            config.form, getattr(config.calibrated_sets, arm.name, None),
            config.max_approach_speed) for arm in self._arms]
        self.n = plant.num_velocities()
        self.dt = float(config.control_period)
        q0_arm = np.asarray(initial_q, float).reshape(7)
        self.q0 = np.concatenate([q0_arm for _ in self._arms])
        plant.SetPositions(self._context, self.q0)
        center = np.asarray(expected_box_center_W, float).reshape(3)
        # Per arm: approach direction a_i (the palm normal at q0), box normal
        # n_i = -a_i (out of the face toward the palm), the expected face point.
        self._R_WP0, self._normals, self._face_points, self._K = [], [], [], []
        self._R_WP0_matrix = []
        for arm in self._arms:
            # ValueError now, not at the first tick, for a palm frame off the contact point.
            arm.impact_model.CalcFromContextWithFrame(self._context, arm.palm_frame)
            X = arm.palm_frame.CalcPoseInWorld(self._context)
            self._R_WP0.append(X.rotation())
            self._R_WP0_matrix.append(X.rotation().matrix())
            normal = -unit_vector(X.rotation().matrix()[:, 2], "palm normal")
            self._normals.append(normal)
            self._face_points.append(center + 0.5 * expected_box_width * normal)
            self._K.append(friction_cone_generators(normal, None, parameters.friction,
                                                    parameters.num_generators,
                                                    parameters.approximation))
        self._position_limits = joint_position_limits(plant)
        self._velocity_limits = joint_velocity_limits(plant)
        self._effort = joint_effort_limits(plant)
        self._torque_bounds = np.asarray(config.impulsive_torque_bounds, float)
        # Within the robots' command limits (franka_limits.JointCommandLimits,
        # both arms) when they have them, so that their rate limiters pass it.
        self._command_limits = command_limits
        acceleration = (config.acceleration_limit if command_limits is None else
                        np.minimum(config.acceleration_limit, command_limits.acceleration))
        self._acceleration_bounds = rows.JointAccelerationBounds(
            self._position_limits, self._velocity_limits, acceleration, self.dt)
        # Each arm's bounds of eqs. 29-30 (eq. 37's velocity limits, tau_bar).
        self._maps_lower, self._maps_upper = [], []
        for arm in self._arms:
            idx = arm.velocity_indices
            self._maps_lower.append(np.concatenate([self._velocity_limits[0][idx],
                                                    -self._torque_bounds]))
            self._maps_upper.append(np.concatenate([self._velocity_limits[1][idx],
                                                    self._torque_bounds]))
        k, w = config.task_gains, config.weights
        self._gains = dual_arm_rows.TaskGains(
            velocity=k["contact_velocity"], orientation=k["orientation"],
            posture_kp=k["posture_kp"], posture_kd=k["posture_kd"],
            synchronization_kp=k["synchronization_kp"],
            synchronization_kd=k["synchronization_kd"])
        self._weights = dual_arm_rows.TaskWeights(
            velocity=w["contact_velocity"], orientation=w["orientation"],
            posture=w["posture"], regularization=w["regularization"],
            synchronization=w["synchronization"])
        self.rest_torque = -plant.CalcGravityGeneralizedForces(self._context)
        self._approach_targets = [-config.reference_velocity * normal for normal in self._normals]
        self._posture_gains = {}
        self._J_Delta = [None for _ in self._arms]  # each arm's last numpy aware block's maps
        self._build_program()
        self._kernels = self._load_kernels(compiled)

    @property
    def normals_W(self):
        """Per arm, the box face normal n_i (out of the box, toward palm i)."""
        return [normal.copy() for normal in self._normals]

    @property
    def face_points_W(self):
        return [point.copy() for point in self._face_points]

    @property
    def num_x(self) -> int:
        return self.n + len(self._arms)

    def _build_program(self):
        n, m = self.n, self.num_x
        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(m, "x")
        # The evaluators, held (Binding.evaluator() makes a new handle at every call).
        self._cost = prog.AddQuadraticCost(np.eye(m), np.zeros(m), x, is_convex=True).evaluator()
        self._box = prog.AddBoundingBoxConstraint(np.full(m, -np.inf), np.full(m, np.inf),
                                                  x).evaluator()
        self._rows_per_arm = 2 * 7 + 1  # the robust form of eqs. 29-30 (robust_form_rows)
        num_rows = n + len(self._arms) * self._rows_per_arm
        self._A = np.zeros((num_rows, m))
        self._lower = np.full(num_rows, -np.inf)
        self._upper = np.full(num_rows, np.inf)
        self._rows = prog.AddLinearConstraint(self._A, self._lower, self._upper, x).evaluator()
        self._prog = prog
        self._solver = QpSolver(self._config.solver)
        self._box_lower, self._box_upper = np.zeros(m), np.zeros(m)

    def _load_kernels(self, compiled):
        """impact_drake.impact.compiled when `compiled` and numba is installed,
        else None (the dual-arm kernels, compiled_dual_arm, then in
        _dual_kernels); with the buffers the kernels write."""
        self._compiled_block = False
        if not (compiled and COMPILED_KERNELS_AVAILABLE):
            return None
        # deferred: numba: its compile or cache load (0.8 s) only where the compiled kernels run
        from impact_drake.compiled_kinematics import CompiledTreeKinematicsOrNone
        from impact_drake.impact import compiled as kernels  # loads numba's cache once
        from impact_drake.impact import compiled_dual_arm
        self._tree = CompiledTreeKinematicsOrNone(
            self._plant, self._context,
            [(arm.palm_frame, arm.impact_model.moving_body_indices) for arm in self._arms])
        if self._tree is None:  # a model the kernels do not represent: numpy
            return None
        self._dual_kernels = compiled_dual_arm
        tree = self._tree.result  # the palms' views of its buffers, made once
        self._tree_palms = [dual_arm_rows.PalmKinematics(tree.J_V[i], tree.bias_V[i], tree.R_WF[i],
                                            tree.p_WF[i]) for i in range(len(self._arms))]
        n, num_arms = self.n, len(self._arms)
        self._Q, self._b = np.zeros((self.num_x, self.num_x)), np.zeros(self.num_x)
        self._J_n = [np.zeros(n) for _ in self._arms]
        self._g = [np.zeros(len(arm.velocity_indices)) for arm in self._arms]
        self._compiled_block = (all(form.robust_kernel for form in self.forms)
                                and self._parameters.inverse_inertia == "crb"
                                and self._config.max_approach_speed is None)  # no cap there
        self._blocks = [rows.LinearRows(np.zeros((self._rows_per_arm, 7)),
                                        np.zeros(self._rows_per_arm),
                                        np.zeros(self._rows_per_arm),
                                        np.zeros(self._rows_per_arm))
                        for _ in range(num_arms)]
        self._compiled_E = [np.zeros((14, 2 * K.shape[1])) for K in self._K]
        W, J_dq = np.zeros((3, 3)), np.zeros((7, 3))
        # Per arm, robust_aware_block's records (compiled.py), as the tuples it takes.
        self._robust_polyhedra = [kernels.robust_polyhedron(
            self._normals[i], self._K[i], self._parameters, self.dt, self._maps_lower[i],
            self._maps_upper[i]) for i in range(num_arms)]
        self._robust_blocks = [tuple(kernels.RobustBlock(
            block.A, block.lower, block.upper, block.normal_velocity_coefficient, E, W, J_dq))
            for block, E in zip(self._blocks, self._compiled_E)]
        return kernels

    @property
    def uses_compiled_kernels(self) -> bool:
        """Whether the ticks run impact/compiled.py's kernels (numba)."""
        return self._kernels is not None

    # ------------------------------------------------------------------

    def Step(self, q, v, now: float, grasp: GraspInputs, warm_start) -> DualArmTick:
        """Plans and solves one tick at the reference (q, v); the safe fallback
        (decelerate to rest at the acceleration limit) on any failure."""
        n, dt = self.n, self.dt
        box = self._acceleration_box(q, v)
        if self._command_limits is not None:
            rows.jerk_limited_box(*box, np.asarray(warm_start, float)[:n],
                                  self._command_limits.jerk, dt)
        x, arms = None, None
        try:
            arms = self._plan(q, v, now, grasp, box)
            x = self._solve(warm_start)
        except (ImpactSetError, np.linalg.LinAlgError):  # an unbounded set, a singular J
            x = None
        solved = x is not None
        if not solved:
            x = np.concatenate([np.clip(-v / dt, *box), np.zeros(len(self._arms))])
        qdd = x[:n]
        v_next = v + qdd * dt
        states = []
        for i, arm in enumerate(self._arms):
            plan = arms[i] if arms is not None else None
            if plan is None:
                states.append(ArmTickState(False, bool(grasp.detected[i]), 0.0, np.nan, 0.0,
                                           np.zeros(7), np.zeros(7)))
                continue
            idx = arm.velocity_indices
            v_n = float(plan.c0 + plan.g @ qdd[idx])
            torque, velocity = np.zeros(7), np.zeros(7)
            if plan.aware and solved:
                speed = max(-v_n, 0.0)
                if plan.compiled:
                    self._kernels.vertex_extremes_pair(plan.E, v_next[idx], speed, velocity,
                                                       torque)
                else:
                    velocity, torque = self.forms[i].extremes(
                        plan.E[:7], plan.E[7:], self._J_Delta[i], v_next[idx], speed)
            states.append(ArmTickState(plan.aware, bool(grasp.detected[i]), v_n,
                                       plan.distance, float(dt * x[n + i]),
                                       torque, velocity))
        return DualArmTick(x, solved, q + v_next * dt, v_next, tuple(states))

    def _acceleration_box(self, q, v):
        """(lb, ub) on q_ddot: aware_constraints.JointAccelerationBounds at (q, v)
        (its compiled twin, bit for bit, with the kernels)."""
        if self._kernels is None:
            return self._acceleration_bounds(q, v)
        bounds, lower, upper = self._acceleration_bounds, np.empty(self.n), np.empty(self.n)
        self._kernels.joint_acceleration_bounds(q, v, bounds.q_limit, bounds.v_limit,
                                                bounds.acceleration_limit, bounds.two_a_b,
                                                bounds.dt, lower, upper)
        return lower, upper

    def _posture_kp(self, detected: tuple) -> np.ndarray:
        """The posture task's kp per joint: toward q0 while approaching; zero
        (damping only) for an arm that grasps, whose posture then is wherever
        the grasp and the lift put it. One read-only array per `detected`."""
        kp = self._posture_gains.get(detected)
        if kp is None:
            kp = np.full(self.n, self._gains.posture_kp)
            for arm, grasping in zip(self._arms, detected):
                if grasping:
                    kp[arm.velocity_indices] = 0.0
            kp.flags.writeable = False
            self._posture_gains[detected] = kp
        return kp

    def _target_velocity(self, i, now, grasp):
        """Palm i's velocity target: v_ref along the approach before detection;
        after it, the admittance squeeze plus the lift."""
        if not grasp.detected[i]:
            return self._approach_targets[i]
        approach = -self._normals[i]
        f_n = float(self._normals[i] @ np.asarray(grasp.contact_force_W[i], float))
        target = self._grasp.admittance_gain * (self._grasp.squeeze_force - f_n) * approach
        lift = self._grasp
        if grasp.lift_start >= 0 and now - grasp.lift_start < lift.lift_height / lift.lift_speed:
            target = target + np.array([0.0, 0.0, lift.lift_speed])
        return target

    def _kinematics(self, q, v):
        """([PalmKinematics per arm], M, h = C v - tau_g) at (q, v): from the
        compiled twin (CompiledTreeKinematics, both palms in one call; views
        of its buffers) with the kernels, else from the plant
        (RobotImpactModel.CalcFromContextWithFrame per arm)."""
        if self._kernels is not None:
            tree = self._tree.Calc(q, v)
            return self._tree_palms, tree.M, tree.h
        plant, ctx = self._plant, self._context
        plant.SetPositionsAndVelocities(ctx, np.concatenate([q, v]))
        palms = []
        for arm in self._arms:
            point, palm = arm.impact_model.CalcFromContextWithFrame(ctx, arm.palm_frame)
            palms.append(dual_arm_rows.PalmKinematics(
                palm.J, palm.Jdot_v, palm.X_WF.rotation().matrix(), point.contact_point_W, point))
        # M: the whole plant's, as every arm's point holds it.
        return (palms, palms[0].point.M,
                plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx))

    def _plan(self, q, v, now, grasp, box):
        """Kinematics at (q, v) and the program's coefficients for this tick
        (the class docstring's cost and rows), written into the program."""
        c, dt, n = self._config, self.dt, self.n
        k, w = self._gains, self._weights
        palms, M, h = self._kinematics(q, v)
        kp = self._posture_kp(grasp.detected)
        if self._kernels is not None:
            Q, b = self._Q, self._b
            self._dual_kernels.dual_arm_common_rows(
                q, v, self.q0, kp, k.posture_kd, w.posture, w.regularization, SLACK_SCALE, M,
                h, self._effort, Q, b, self._A, self._lower, self._upper)
        else:
            Q, b = dual_arm_rows.common_rows(q, v, self.q0, kp, k.posture_kd, w, M, h,
                                             self._effort, self._A, self._lower, self._upper)
        A, lower, upper = self._A, self._lower, self._upper
        slack_box = self._box_upper
        slack_box[n:] = 0.0
        plans, sync = [], []
        for i, arm in enumerate(self._arms):
            palm = palms[i]
            target = self._target_velocity(i, now, grasp)
            if self._kernels is not None:
                J_n, g = self._J_n[i], self._g[i]
                J_n_v, normal_bias, distance, c0 = self._dual_kernels.dual_arm_arm_cost(
                    palm.J[3:], palm.Jdot_v[3:], palm.J[:3], palm.Jdot_v[:3],
                    self._R_WP0_matrix[i], palm.R_WF, target, v,
                    self._normals[i], palm.p_WF, self._face_points[i],
                    arm.velocity_indices, w.velocity, w.orientation, k.velocity,
                    k.orientation, dt, Q, b, J_n, g)
            else:
                J_n, J_n_v, normal_bias, distance, c0, g = dual_arm_rows.arm_cost(
                    palm.point, palm, self._R_WP0[i], self._normals[i], self._face_points[i],
                    arm.velocity_indices, target, v, k, w, dt, Q, b)
            sync.append((J_n, J_n_v, normal_bias, distance))
            plan = ArmPlan(c0=c0, g=g, distance=distance)
            if c.impact_aware and not grasp.detected[i] and distance <= c.aware_distance:
                plan.aware = True
                idx = arm.velocity_indices
                point = palm.point if palm.point is not None else self._tree.ImpactPoint(
                    i, q, v, arm.impact_model.actuated_velocity_indices)
                block = self._aware_rows(i, plan, point, v)
                start = n + i * self._rows_per_arm
                stop = start + self._rows_per_arm
                A[start:stop, idx] = block.A
                A[start:stop, n + i] = (dt * SLACK_SCALE) * block.normal_velocity_coefficient
                lower[start:stop], upper[start:stop] = block.lower, block.upper
                b[n + i] = SLACK_COST * SLACK_SCALE
                slack_box[n + i] = np.inf
            plans.append(plan)
        if not any(grasp.detected):  # synchronisation until the first detection
            (g_l, ds_l, bias_l, s_l), (g_r, ds_r, bias_r, s_r) = sync
            e = s_l - s_r + c.reference_velocity * c.arrival_offset
            builders = self._dual_kernels if self._kernels is not None else dual_arm_rows
            builders.synchronization_cost(
                g_l, g_r, e, ds_l - ds_r, bias_l - bias_r, k.synchronization_kp,
                k.synchronization_kd, w.synchronization, Q, b)
        self._box_lower[:n], slack_box[:n] = box
        self._cost.UpdateCoefficients(Q, b, 0.0, is_convex=True)
        self._box.set_bounds(self._box_lower, slack_box)
        self._rows.UpdateCoefficients(A, lower, upper)
        return plans

    def _aware_rows(self, i, plan, point, v):
        """Arm i's aware block (LinearRows in its 7 joint accelerations), with
        plan.E: compiled.robust_aware_block when it applies and its checks
        pass, else dual_arm_rows.aware_rows (which raises or decides)."""
        idx = self._arms[i].velocity_indices
        if self._compiled_block:
            status = self._kernels.robust_aware_block(
                point.J[:, idx], point.mass, point.inertia_com_W, point.com_to_contact_W,
                v[idx], plan.c0, plan.g, self._robust_polyhedra[i], self._robust_blocks[i])
            if status == self._kernels.OK:
                plan.E, plan.compiled = self._compiled_E[i], True
                return self._blocks[i]
        block, plan.E, self._J_Delta[i] = dual_arm_rows.aware_rows(
            point, self._normals[i], self._K[i], idx, v, plan.c0, plan.g, self._parameters,
            self.forms[i], self._maps_lower[i], self._maps_upper[i], self.dt)
        return block

    def _solve(self, warm_start):
        """x = [q_ddot; sigma / dt per arm], or None on failure; the program
        holds the slacks in units of SLACK_SCALE (see there)."""
        n = self.n
        program_start = np.array(warm_start, float)
        program_start[n:] /= SLACK_SCALE
        x = self._solver.Solve(self._prog, program_start)
        if x is not None:
            x[n:] *= SLACK_SCALE
        return x

    # For tests: the last tick's program data.
    def LastProgram(self):
        """(Q, b, A, lower, upper, x box) of the last planned tick (copies)."""
        lb, ub = self._box.lower_bound(), self._box.upper_bound()
        Q = self._cost.Q()
        return (Q.copy(), self._cost.b().copy(), self._A.copy(),
                self._lower.copy(), self._upper.copy(), (lb.copy(), ub.copy()))
