"""The humanoid's whole-body impact-aware QP (QP paper eqs. 34 and 39, with
eq. 5 after detection, Remark 5.1), one program per 200 Hz tick, solved by
DAQP (or OSQP) through MathematicalProgram and control/solver.py. No LeafSystem here: the controller
(whole_body_qp_controller.py) calls `WholeBodyQp.Solve` with its nominal
plant context set to the measured state.

Decision variables x = [q_ddot (35); beta (32); lambda_L (8); lambda_R (8);
sigma_L; sigma_R]:

- q_ddot: the floating base's (Drake's [omega_dot; a] of the pelvis) and the
  29 joints' accelerations;
- beta >= 0: the eight sole points' forces f = K_f beta in 4-edge friction
  pyramids (inscribed in the Coulomb cone, mu = 1.0); every force acting at
  a corner of its foot keeps the CoP inside the feet, exactly;
- lambda_a >= 0: each palm's impulse iota_a = K_a lambda_a in its friction
  cone (eq. 7, mu = 0.79, 8 generators), cut by the planes of restitution
  (eq. 33, c_r in [0, 0.3], Sec. 6.2.1), with W_a the pelvis-to-palm
  chain's CRB inverse inertia (eq. 24) at the palm;
- sigma_a >= 0: a slack of the predicted approach speed in the aware rows,
  in acceleration units (the rows hold for v_n^- + dt sigma_a), with a large
  linear cost (an exact penalty: zero whenever the aware rows can hold at
  the current speed; else the palm brakes as hard as the rest allows).

Rows: the floating base's equations of motion (eq. 1, 6 rows) and the joint
torque limits (eq. 2, 29 rows) with the sole forces (and, while the palms
squeeze a box, its expected forces on the palms, known); the soles' spatial
accelerations zero; while aware, per arm eq. 33, eq. 29 on the arm's 7 joint
velocities and eq. 30 on its 7 impulsive torques through eq. 38's Jacobian
(never on the floating base or the waist, Sec. 6.2.2), in the lambda or the
robust form (AWARE_FORMS), and eqs. 31-32 on both palms' impulses together.
Tasks (weighted least squares): both palms' position and orientation, the
CoM, the pelvis's orientation, a posture.
"""

import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import Context

from impact_drake.control.solver import QpSolver
from impact_drake.humanoid.floating_base import capture_region, centroidal_jump_rows
from impact_drake.humanoid.kinematics import ArmChain
from impact_drake.humanoid.model import ARM_JOINTS, FLOATING_BODY, SOLE_FRICTION, SoleSpheres
from impact_drake.humanoid.qp_program import QpProgram
from impact_drake.humanoid.scene import ActuatedIndices
from impact_drake.impact.aware_constraints import (
    JointAccelerationBounds, normal_velocity_prediction, restitution_plane_rows,
    vertex_form_rows)
from impact_drake.impact.inverse_inertia import inverse_inertia_crb
from impact_drake.impact.linalg import skew
from impact_drake.impact.polyhedron import (
    DEFAULT_RESTITUTION, PolyhedronTemplate, friction_cone_generators, vertex_coefficients)
from impact_drake.impact.projections import (
    DEFAULT_IMPACT_DURATION, DEFAULT_PEAK_FACTOR, impulse_to_joint_velocity, impulse_to_torque)
from impact_drake.robot import CalcFrameKinematics, orientation_error_W

SIDES = ("left", "right")
#: "lambda": eqs. 29-30 hold for one impulse K lambda of the polyhedron, the
#: QP's choice (the paper's form); "robust": they hold at every vertex of
#: it, rows in q_ddot alone (aware_constraints.vertex_form_rows), lambda
#: kept for eqs. 31-32 only.
AWARE_FORMS = ("lambda", "robust")
FOOT_GENERATORS = 4
PALM_GENERATORS = 8


@dataclasses.dataclass(frozen=True)
class AwareBounds:
    """The bounds of eqs. 29-32 and the impact model's parameters.

    joint_velocity (29, actuator order): the URDF's <limit velocity>;
    impulsive_torque (29): the URDF's <limit effort> (the paper gives no
      HRP-4 value; the G1's published stall limits are the conservative
      choice); peak_factor a = 3 and impact_duration 18 ms: the QP paper's
      Panda values (Sec. 6.1.2), borrowed (none given for the HRP-4);
    angular_momentum (3): |L_c| <= 2 N m s per axis (chosen: no published
      value); restitution and palm_friction: Sec. 6.2.1.
    """
    joint_velocity: np.ndarray
    impulsive_torque: np.ndarray
    angular_momentum: np.ndarray = dataclasses.field(
        default_factory=lambda: np.full(3, 2.0))
    peak_factor: float = DEFAULT_PEAK_FACTOR
    impact_duration: float = DEFAULT_IMPACT_DURATION
    restitution: tuple = DEFAULT_RESTITUTION
    palm_friction: float = 0.79


@dataclasses.dataclass(frozen=True)
class TaskTargets:
    """What the tasks track at one tick (world frame): per side the palm's
    position, velocity and acceleration and its orientation; the CoM
    position; the pelvis orientation; the posture q (nq); and per side the
    force the box is expected to apply on the palm (the squeeze's, in eq. 1
    as a known contact force J_p^T f_p; None: no palm contact)."""
    palm_position: dict
    palm_velocity: dict
    palm_acceleration: dict
    palm_orientation: dict
    com: np.ndarray
    pelvis_orientation: object
    posture: np.ndarray
    palm_force: dict = None


@dataclasses.dataclass(frozen=True)
class WholeBodySolution:
    """One tick's result: q_ddot (nv), the actuator torques tau (nu) of
    eq. 1, the sole forces (8 x 3), per side the impulse iota (3) the QP
    chose and the slack sigma, the predicted approach speed -v_n^-(t_k+1)
    of each arm whose aware rows were on, and whether OSQP succeeded."""
    q_ddot: np.ndarray
    tau: np.ndarray
    sole_forces: np.ndarray
    iota: dict
    sigma: dict
    approach_speed: dict
    success: bool


def G1Bounds(plant: MultibodyPlant) -> AwareBounds:
    """AwareBounds from the G1's URDF limits, as `plant` (its actuators, in
    actuator order) carries them."""
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
    return AwareBounds(
        joint_velocity=np.array([a.joint().velocity_upper_limits()[0] for a in actuators]),
        impulsive_torque=np.array([a.effort_limit() for a in actuators]))


#: Task gains (1/s^2, 1/s) and weights; damping critical (kd = 2 sqrt(kp)).
GAINS = {"palm": 400.0, "palm_orientation": 100.0, "com": 100.0, "pelvis": 100.0,
         "posture": 25.0, "feet": 100.0}
WEIGHTS = {"palm": 100.0, "palm_orientation": 10.0, "com": 100.0, "pelvis": 10.0,
           "posture": 0.05, "force": 1e-5, "impulse": 1e-4, "slack": 1e-2}
#: The slack's price per m/s^2: above the palm task's marginal cost
#: (2 w e = 2e4 for a 100 m/s^2 residual at weight 100), so that the penalty
#: is exact. At 1e3 per m/s the robust rows were measured to be bought off
#: by 0.11 m/s of slack while the palm kept 0.234 m/s.
SLACK_PRICE = 1e5
#: Below this predicted approach speed (m/s) an arm's aware rows are off:
#: eq. 33 needs v_n^- < 0, and near 0 its two planes meet (the polyhedron
#: shrinks to the apex), which OSQP measured here as 4000 iterations without
#: convergence at 10-40 um/s. 1 cm/s is 4 % of the 0.25 m/s reference.
MIN_APPROACH_SPEED = 0.01
#: The joint position limits' rows (aware_constraints.JointAccelerationBounds)
#: brake each joint at this acceleration (rad/s^2; the G1 publishes none: the
#: Panda's largest, franka_limits.py) so that it stops at its URDF limit, and
#: cap |q_ddot| at ACCELERATION_CAP, far above any tick's (never binding).
BRAKING_ACCELERATION = 20.0
ACCELERATION_CAP = 1.0e3


class WholeBodyQp:
    """The program of one tick (see the module docstring) on the nominal
    plant `plant`, control period `dt`."""

    def __init__(self, plant: MultibodyPlant, bounds: AwareBounds, dt: float,
                 form: str = "lambda", solver: str = "daqp"):
        if form not in AWARE_FORMS:
            raise ValueError(f"form={form!r} is not one of {AWARE_FORMS}")
        self._plant, self._bounds, self._dt, self._form = plant, bounds, dt, form
        self._chains = {side: ArmChain(plant, side) for side in SIDES}
        self._effort = np.array([plant.get_joint_actuator(i).effort_limit()
                                 for i in plant.GetJointActuatorIndices()])
        self._actuated_q, self._actuated_v = ActuatedIndices(plant)
        self._actuated_selector = np.eye(plant.num_velocities())[self._actuated_v]
        q_a, v_a = self._actuated_q, self._actuated_v
        self._joint_bounds = JointAccelerationBounds(
            (plant.GetPositionLowerLimits()[q_a], plant.GetPositionUpperLimits()[q_a]),
            (plant.GetVelocityLowerLimits()[v_a], plant.GetVelocityUpperLimits()[v_a]),
            ACCELERATION_CAP, dt, BRAKING_ACCELERATION / ACCELERATION_CAP)
        self._arm_v = {side: np.array([plant.GetJointByName(n).velocity_start()
                                       for n in ARM_JOINTS[side]]) for side in SIDES}
        self._arm_actuator = {side: np.array([list(self._actuated_v).index(v)
                                              for v in self._arm_v[side]]) for side in SIDES}
        self._soles = [(plant.GetBodyByName(body).body_frame(), (centres - [0, 0, radius]).T)
                       for body, (centres, radius) in SoleSpheres().items()]
        self._sole_frames = [frame for frame, _ in self._soles]
        K = friction_cone_generators(np.array([0.0, 0.0, 1.0]), None, SOLE_FRICTION,
                                     FOOT_GENERATORS, "inner")
        self._K_foot = np.kron(np.eye(8), K)  # 24 x 32
        nv = plant.num_velocities()
        sizes = {"qdd": nv, "beta": 8 * FOOT_GENERATORS, "left": PALM_GENERATORS,
                 "right": PALM_GENERATORS, "sigma": 2}
        starts = np.cumsum([0] + list(sizes.values()))
        self._slice = {k: slice(a, a + n) for k, a, n in zip(sizes, starts, sizes.values())}
        self._nx = int(starts[-1])
        self._pelvis = plant.GetBodyByName(FLOATING_BODY).body_frame()
        self._solver = QpSolver(solver)

    @property
    def effort_limits(self) -> np.ndarray:
        return self._effort

    def Solve(self, context: Context, targets: TaskTargets, aware: bool) -> WholeBodySolution:
        """Builds and solves this tick's program at the state in `context`
        (the nominal plant's, set by the caller), aware (eq. 34/39) or not
        (eq. 5)."""
        plant, S = self._plant, self._slice
        q, v = plant.GetPositions(context), plant.GetVelocities(context)
        program = QpProgram(self._nx, S)
        palms = {side: CalcFrameKinematics(plant, context, self._chains[side].palm_frame)
                 for side in SIDES}
        dynamics = self._dynamics_rows(context, q, v, targets, palms, program)
        palm_J = self._task_costs(context, q, v, targets, palms, program)
        generators, approach = {}, {}
        if aware:
            com = plant.CalcCenterOfMassPositionInWorld(context)
            self._aware_rows(context, v, palm_J, com, program.rows, generators, approach)
        else:
            for side in SIDES:
                program.rows({side: np.eye(PALM_GENERATORS)}, np.zeros(PALM_GENERATORS),
                             np.zeros(PALM_GENERATORS))
        program.rows({"sigma": np.eye(2)}, np.zeros(2),
                     np.full(2, np.inf) if aware else np.zeros(2))
        solution = program.Solve(self._solver, {"sigma": SLACK_PRICE})
        if solution is None:  # a failed tick: zeros, never a NaN
            return WholeBodySolution(np.zeros(len(v)), np.zeros(len(self._actuated_v)),
                                     np.zeros((8, 3)), {s: np.zeros(3) for s in SIDES},
                                     {s: 0.0 for s in SIDES}, {}, False)
        M, h, JcK = dynamics
        q_ddot, beta = solution[S["qdd"]], solution[S["beta"]]
        return WholeBodySolution(
            q_ddot=q_ddot, tau=(M @ q_ddot + h - JcK @ beta)[self._actuated_v],
            sole_forces=(self._K_foot @ beta).reshape(8, 3),
            iota={side: generators[side] @ solution[S[side]] if side in generators
                  else np.zeros(3) for side in SIDES},
            sigma={side: self._dt * solution[S["sigma"]][i] for i, side in enumerate(SIDES)},
            approach_speed={side: -(c0 + g @ q_ddot) for side, (c0, g) in approach.items()},
            success=True)

    def _dynamics_rows(self, context, q, v, targets, palms, program) -> tuple:
        """The rows that hold at every tick: eq. 1's floating-base rows, eq. 2's
        torque limits (with the sole forces and the box's known palm forces),
        the soles' zero acceleration, the sole forces' pyramids and the joint
        position limits; returns (M, h, J_c^T K_f) for the torques."""
        plant = self._plant
        M = plant.CalcMassMatrix(context)
        h = plant.CalcBiasTerm(context) - plant.CalcGravityGeneralizedForces(context)
        world = plant.world_frame()
        J_c = np.vstack([plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, frame, points, world, world)
            for frame, points in self._soles])
        JcK = J_c.T @ self._K_foot  # generalized force per beta
        if targets.palm_force is not None:  # eq. 1's palm contact forces, known: into h
            h = h - sum(palms[side].J[3:].T @ targets.palm_force[side] for side in SIDES)
        # Eq. 1, floating-base rows (no actuation): M q_ddot + h = J_c^T f.
        fb = slice(0, 6)
        program.rows({"qdd": M[fb], "beta": -JcK[fb]}, -h[fb], -h[fb])
        # Eq. 2: tau = B^T (M q_ddot + h - J_c^T f) within the URDF efforts.
        a = self._actuated_v
        program.rows({"qdd": M[a], "beta": -JcK[a]}, -self._effort - h[a], self._effort - h[a])
        # The soles stay put: spatial acceleration -kd V (drift damping).
        for frame in self._sole_frames:
            k = CalcFrameKinematics(plant, context, frame)
            target = -2.0 * np.sqrt(GAINS["feet"]) * (k.J @ v) - k.Jdot_v
            program.rows({"qdd": k.J}, target, target)
        size = self._slice["beta"].stop - self._slice["beta"].start
        program.rows({"beta": np.eye(size)}, np.zeros(size), np.full(size, np.inf))
        # The joints' URDF position and velocity limits, braking in time (QP
        # paper eqs. 3-4 as aware_constraints.joint_acceleration_bounds).
        lower, upper = self._joint_bounds(q[self._actuated_q], v[a])
        program.rows({"qdd": self._actuated_selector}, lower, upper)
        return M, h, JcK

    def _task_costs(self, context, q, v, targets, palms, program) -> dict:
        """The tasks of the module docstring as weighted least squares on
        q_ddot (`palms`: each palm's FrameKinematics), and the small costs on
        the forces, the impulses and the slacks; returns per side the palm's
        (FrameKinematics, position)."""
        plant, world, task = self._plant, self._plant.world_frame(), program.task
        palm_J = {}
        for side in SIDES:
            k = palms[side]
            p, V = k.X_WF.translation(), k.J @ v
            kp = GAINS["palm"]
            task(k.J[3:], targets.palm_acceleration[side]
                 + kp * (targets.palm_position[side] - p)
                 + 2 * np.sqrt(kp) * (targets.palm_velocity[side] - V[3:]) - k.Jdot_v[3:],
                 WEIGHTS["palm"])
            kp = GAINS["palm_orientation"]
            task(k.J[:3], kp * orientation_error_W(targets.palm_orientation[side],
                                                   k.X_WF.rotation())
                 - 2 * np.sqrt(kp) * V[:3] - k.Jdot_v[:3], WEIGHTS["palm_orientation"])
            palm_J[side] = (k, p)
        kp = GAINS["com"]
        com = plant.CalcCenterOfMassPositionInWorld(context)
        J_com = plant.CalcJacobianCenterOfMassTranslationalVelocity(
            context, JacobianWrtVariable.kV, world, world)
        com_bias = plant.CalcBiasCenterOfMassTranslationalAcceleration(
            context, JacobianWrtVariable.kV, world, world)
        task(J_com, kp * (targets.com - com) - 2 * np.sqrt(kp) * (J_com @ v) - com_bias,
             WEIGHTS["com"])
        k = CalcFrameKinematics(plant, context, self._pelvis)
        kp = GAINS["pelvis"]
        task(k.J[:3], kp * orientation_error_W(targets.pelvis_orientation, k.X_WF.rotation())
             - 2 * np.sqrt(kp) * (k.J[:3] @ v) - k.Jdot_v[:3], WEIGHTS["pelvis"])
        kp = GAINS["posture"]
        posture_q = targets.posture[7:] - q[7:]  # joints after the quaternion and position
        task(np.eye(len(v))[6:], kp * posture_q - 2 * np.sqrt(kp) * v[6:], WEIGHTS["posture"])
        for key, weight in (("beta", WEIGHTS["force"]), ("left", WEIGHTS["impulse"]),
                            ("right", WEIGHTS["impulse"]), ("sigma", WEIGHTS["slack"])):
            size = self._slice[key].stop - self._slice[key].start
            task(np.eye(size), np.zeros(size), weight, key)
        return palm_J

    def _aware_rows(self, context, v, palm_J, com, rows, generators, approach):
        """Eqs. 29, 30, 33 per arm and eqs. 31-32 for both (see the module
        docstring); fills `generators` and `approach` per side."""
        plant, dt, bounds = self._plant, self._dt, self._bounds
        nv = plant.num_velocities()
        mass = plant.CalcTotalMass(context)
        com_velocity = plant.CalcCenterOfMassTranslationalVelocityInWorld(context)
        jump_maps = []
        for i, side in enumerate(SIDES):
            chain = self._chains[side]
            k, p = palm_J[side]
            crb = chain.CompositeRigidBody(context)
            W = inverse_inertia_crb(crb.mass, crb.com_W, crb.inertia_com_W, p)  # eq. 24
            n = chain.PalmNormalWorld(context)
            K = PolyhedronTemplate.Make(n, bounds.palm_friction, bounds.restitution,
                                        PALM_GENERATORS).generators
            generators[side] = K
            J_palm = k.J[3:]  # = chain.PalmJacobianWorld (eq. 38), tested equal
            c0, g = normal_velocity_prediction(n @ J_palm, v, n @ k.Jdot_v[3:], dt)
            if -c0 < MIN_APPROACH_SPEED:  # no impact worth preparing for (see the constant)
                rows({side: np.eye(PALM_GENERATORS)}, np.zeros(PALM_GENERATORS),
                     np.zeros(PALM_GENERATORS))
                jump_maps.append((np.zeros((3, 3)), np.zeros((3, 3))))
                continue
            approach[side] = (c0, g)
            planes = restitution_plane_rows(n @ W @ K, c0, g, bounds.restitution)
            slack = np.zeros((2, 2))
            slack[:, i] = dt * planes.normal_velocity_coefficient
            rows({"qdd": planes.A[:, :nv], side: planes.A[:, nv:], "sigma": slack},
                 planes.lower, planes.upper)
            # Eq. 38's chain Jacobian in world, 3 x 16 ([V_OB^b; q_dot_chain]);
            # its last 7 columns are the arm joints.
            R_We = k.X_WF.rotation().matrix()
            J_chain = R_We @ chain.BodyJacobian(context)[:3]
            arm = slice(9, 16)
            dq_map = impulse_to_joint_velocity(J_chain, W)[arm]  # eq. 29
            selector = np.zeros((7, nv))
            selector[np.arange(7), self._arm_v[side]] = dt
            torque_map = impulse_to_torque(J_chain, bounds.peak_factor,
                                           bounds.impact_duration)[arm]  # eq. 30
            d = np.concatenate([v[self._arm_v[side]], np.zeros(7)])
            d_qdd = np.vstack([selector, np.zeros((7, nv))])
            jump = np.vstack([dq_map, torque_map])
            limit = np.concatenate([bounds.joint_velocity[self._arm_actuator[side]],
                                    bounds.impulsive_torque[self._arm_actuator[side]]])
            if self._form == "lambda":
                rows({"qdd": d_qdd, side: jump @ K}, -limit - d, limit - d)
            else:
                vertices = vertex_coefficients(W, n, K, bounds.restitution)  # per unit speed
                robust = vertex_form_rows(d, d_qdd, jump @ vertices.T, c0, g, -limit, limit, 0)
                slack = np.zeros((len(robust.lower), 2))
                slack[:, i] = dt * robust.normal_velocity_coefficient
                rows({"qdd": robust.A, "sigma": slack}, robust.lower, robust.upper)
            jump_maps.append((skew(p - com), np.eye(3) / mass))
        L_c = plant.CalcSpatialMomentumInWorldAboutPoint(context, com).rotational()
        soles_W = np.hstack([plant.CalcPointsPositions(context, frame, points, plant.world_frame())
                             for frame, points in self._soles])
        capture = capture_region(soles_W[:2].T, com[:2], com[2] - soles_W[2].mean())
        centroidal = centroidal_jump_rows(jump_maps, [generators[s] for s in SIDES], 0,
                                          com_velocity[:2], capture, L_c,
                                          bounds.angular_momentum)
        rows({"left": centroidal.A[:, :PALM_GENERATORS],
              "right": centroidal.A[:, PALM_GENERATORS:]},
             centroidal.lower, centroidal.upper)

