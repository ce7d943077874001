"""WholeBodyQpController: the humanoid's 200 Hz whole-body QP, aware until
the 20 N rule fires, then unaware (Remark 5.1), commanding the joint PD."""

import time

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from impact_drake.humanoid.grab import DETECTION_FORCE, ApproachReference, Detected
from impact_drake.humanoid.grasp import (
    GraspConfig, GraspTarget, SwingAxisXy, admittance_rate)
from impact_drake.humanoid.model import FLOATING_BODY, PALM_FRAMES
from impact_drake.humanoid.scene import ActuatedIndices
from impact_drake.humanoid.whole_body_qp import SIDES, AwareBounds, TaskTargets, WholeBodyQp

CONTROL_PERIOD = 1.0 / 200.0  # the HRP-4's control rate (QP paper Sec. 6.2.1)
#: qp_log's entries, in order.
LOG_FIELDS = ("aware", "success", "sigma_left", "sigma_right", "approach_left",
              "approach_right", "torque_ratio", "iota_left_x", "iota_left_y", "iota_left_z",
              "iota_right_x", "iota_right_y", "iota_right_z")


class WholeBodyQpController(LeafSystem):
    """Each tick: the nominal plant at the measured state, the tasks'
    targets (the palms on `reference` until detection, then `grasp`'s
    squeeze and lift from where they were at detection, grasp.py; the CoM,
    pelvis orientation, palm orientations and posture of `q_initial`), one
    WholeBodyQp solve, and the command integrated from its q_ddot
    (v_d += q_ddot dt, q_d += v_d dt) for the plant's joint PD, with the
    QP's torques as feed-forward. Until detection the command integrates on
    its own; in the grasp it restarts from the measured state each tick, so
    that the PD does not wind up against the box and the squeeze is the
    QP's torques'. `form`: the
    aware rows' form (whole_body_qp.AWARE_FORMS).

    Input ports: `estimated_state` (nq + nv), `left_wrist_force_W`,
    `right_wrist_force_W` (3 each). Output ports: `desired_state` (2 nu),
    `feedforward_torque` (nu), `qp_log` (LOG_FIELDS).
    """

    def __init__(self, nominal: MultibodyPlant, bounds: AwareBounds,
                 reference: ApproachReference, q_initial: np.ndarray, form: str = "lambda",
                 detection_force: float = DETECTION_FORCE, grasp: GraspConfig = None,
                 solver: str = "daqp"):
        super().__init__()
        self._plant, self._context = nominal, nominal.CreateDefaultContext()
        self._qp = WholeBodyQp(nominal, bounds, CONTROL_PERIOD, form, solver)
        self._reference, self._detection_force = reference, detection_force
        self._grasp = GraspConfig() if grasp is None else grasp
        self._step_ms = []
        actuated_q, self._actuated_v = ActuatedIndices(nominal)
        self._actuated_q = actuated_q
        nu = len(self._actuated_v)
        nominal.SetPositions(self._context, q_initial)
        frames = {side: nominal.GetFrameByName(PALM_FRAMES[side]) for side in SIDES}
        self._targets = TaskTargets(
            palm_position={}, palm_velocity={}, palm_acceleration={},
            palm_orientation={s: f.CalcPoseInWorld(self._context).rotation()
                              for s, f in frames.items()},
            com=nominal.CalcCenterOfMassPositionInWorld(self._context),
            pelvis_orientation=nominal.GetBodyByName(FLOATING_BODY).EvalPoseInWorld(
                self._context).rotation(),
            posture=np.asarray(q_initial, float))
        self._frames = frames
        self._swing_axis_xy = SwingAxisXy(nominal, self._context)  # at q_initial
        self._state_port = self.DeclareVectorInputPort(
            "estimated_state", nominal.num_positions() + nominal.num_velocities())
        self._force_ports = [self.DeclareVectorInputPort(f"{side}_wrist_force_W", 3)
                             for side in SIDES]
        self._command = self.DeclareDiscreteState(
            np.concatenate([np.asarray(q_initial)[actuated_q], np.zeros(nu)]))
        self._torque = self.DeclareDiscreteState(nu)
        self._mode = self.DeclareDiscreteState(np.zeros(10))  # see _tick
        self._log = self.DeclareDiscreteState(len(LOG_FIELDS))
        self.DeclarePeriodicDiscreteUpdateEvent(CONTROL_PERIOD, 0.0, self._update)
        self.DeclareStateOutputPort("desired_state", self._command)
        self.DeclareStateOutputPort("feedforward_torque", self._torque)
        self.DeclareStateOutputPort("qp_log", self._log)

    def StepTimesMs(self) -> np.ndarray:
        """The wall time of each tick so far (ms): this process's timing
        record for `impact-drake bench`, never part of the controller's state."""
        return np.array(self._step_ms)

    def _update(self, context, state):
        start = time.perf_counter()
        self._tick(context, state)
        self._step_ms.append(1e3 * (time.perf_counter() - start))

    def _tick(self, context, state):
        plant, plant_context, dt = self._plant, self._context, CONTROL_PERIOD
        x = self._state_port.Eval(context)
        plant.SetPositionsAndVelocities(plant_context, x)
        t = context.get_time()
        forces = [port.Eval(context) for port in self._force_ports]
        # mode: [detected, hold positions (2 x 3), detection time, offsets (2)]
        mode = context.get_discrete_state(self._mode).value().copy()
        if not mode[0] and Detected(forces, self._detection_force):
            mode[0] = 1.0  # Remark 5.1: from eq. 34 to eq. 5, for good
            mode[1:7] = np.concatenate([self._frames[s].CalcPoseInWorld(plant_context)
                                        .translation() for s in SIDES])
            mode[7] = t
        aware = not mode[0]
        position, velocity, acceleration, palm_force = {}, {}, {}, None
        orientation = self._targets.palm_orientation
        if aware:
            for side in SIDES:
                position[side], velocity[side], acceleration[side] = self._reference.At(t, side)
        else:
            palm_force, orientation = {}, {}
            for i, side in enumerate(SIDES):
                target = GraspTarget(self._grasp, t - mode[7], mode[1 + 3 * i:4 + 3 * i],
                                     -self._reference.direction[side], mode[8 + i],
                                     self._swing_axis_xy, self._reference.start[side])
                position[side], velocity[side], acceleration[side] = (
                    target.position, target.velocity, target.acceleration)
                palm_force[side] = target.force
                orientation[side] = target.rotation @ self._targets.palm_orientation[side]
                mode[8 + i] += dt * admittance_rate(self._grasp, forces[i], target)
        targets = TaskTargets(position, velocity, acceleration, orientation,
                              self._targets.com, self._targets.pelvis_orientation,
                              self._targets.posture, palm_force)
        solution = self._qp.Solve(plant_context, targets, aware)
        command = context.get_discrete_state(self._command).value().copy()
        nu = len(self._actuated_v)
        if not aware:  # the grasp: integrated from the measured state (no windup on the box)
            command = np.concatenate([x[self._actuated_q],
                                      x[plant.num_positions() + self._actuated_v]])
        if solution.success:  # else the last command and torques stand (never a NaN)
            command[nu:] += dt * solution.q_ddot[self._actuated_v]
            command[:nu] += dt * command[nu:]
            state.get_mutable_vector(self._command).SetFromVector(command)
            state.get_mutable_vector(self._torque).SetFromVector(solution.tau)
        state.get_mutable_vector(self._mode).SetFromVector(mode)
        log = [float(aware), float(solution.success), solution.sigma["left"],
               solution.sigma["right"], solution.approach_speed.get("left", np.nan),
               solution.approach_speed.get("right", np.nan),
               np.max(np.abs(solution.tau) / self._qp.effort_limits),
               *solution.iota["left"], *solution.iota["right"]]
        state.get_mutable_vector(self._log).SetFromVector(log)
