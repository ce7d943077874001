"""WholeBodyQpController: the humanoid's 200 Hz whole-body QP, aware until
the 20 N rule fires, then unaware (Remark 5.1), commanding the joint PD;
box after box."""

import dataclasses
import time

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from impact_drake.humanoid.grab import DETECTION_FORCE, Detected, cosine_profile
from impact_drake.humanoid.grasp import (
    SETTLE_TIME, GraspConfig, GraspTarget, SwingAxisXy, admittance_rate, cycle_time)
from impact_drake.humanoid.model import FLOATING_BODY, PALM_FRAMES
from impact_drake.humanoid.scene import ActuatedIndices
from impact_drake.humanoid.whole_body_qp import SIDES, AwareBounds, TaskTargets, WholeBodyQp

CONTROL_PERIOD = 1.0 / 200.0  # the HRP-4's control rate (QP paper Sec. 6.2.1)
#: qp_log's entries, in order.
LOG_FIELDS = ("aware", "success", "sigma_left", "sigma_right", "approach_left",
              "approach_right", "torque_ratio", "iota_left_x", "iota_left_y", "iota_left_z",
              "iota_right_x", "iota_right_y", "iota_right_z", "box", "step_ms")
#: The mode state's slots: the box being grabbed (0, 1, ...), whether its
#: impacts were detected, the palms' positions then (2 x 3), the detection
#: time, the admittance offsets (2) and the box's approach start time.
BOX, DETECTED, HOLD, DETECTION_TIME, OFFSETS, APPROACH_START = 0, 1, slice(2, 8), 8, \
    slice(9, 11), 11
#: Before a later box's approach, the palms move from their start (where the
#: previous grasp returned them) to that approach's start, straight, on a
#: cosine profile over this time (s), then hold still SETTLE_TIME.
REPOSITION_TIME = 0.6


def later_approach_start(turn_start: float) -> float:
    """When a later box's approach leaves its start (s): REPOSITION_TIME and
    SETTLE_TIME after its turn began (the controller's `box` log steps then)."""
    return turn_start + REPOSITION_TIME + SETTLE_TIME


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

    `references` holds one approach per box, in order. The first starts at
    its start_time. Every grasp returns the palms to the first's start; a
    later box's turn begins grasp.cycle_time after the previous box's
    detection: the palms move to its approach's start (REPOSITION_TIME,
    then SETTLE_TIME) and approach.

    Input ports: `estimated_state` (nq + nv), `left_wrist_force_W`,
    `right_wrist_force_W` (3 each). Output ports: `desired_state` (2 nu),
    `feedforward_torque` (nu), `qp_log` (LOG_FIELDS).
    """

    def __init__(self, nominal: MultibodyPlant, bounds: AwareBounds,
                 references: list, q_initial: np.ndarray, form: str = "lambda",
                 detection_force: float = DETECTION_FORCE, grasp: GraspConfig = None,
                 solver: str = "daqp"):
        super().__init__()
        self._plant, self._context = nominal, nominal.CreateDefaultContext()
        self._qp = WholeBodyQp(nominal, bounds, CONTROL_PERIOD, form, solver)
        self._references, self._detection_force = list(references), detection_force
        self._grasp = GraspConfig() if grasp is None else grasp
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
        mode = np.zeros(APPROACH_START + 1)
        mode[APPROACH_START] = self._references[0].start_time
        self._mode = self.DeclareDiscreteState(mode)  # the slots BOX, ...
        self._log = self.DeclareDiscreteState(len(LOG_FIELDS))
        self.DeclarePeriodicDiscreteUpdateEvent(CONTROL_PERIOD, 0.0, self._update)
        self.DeclareStateOutputPort("desired_state", self._command)
        self.DeclareStateOutputPort("feedforward_torque", self._torque)
        self.DeclareStateOutputPort("qp_log", self._log)

    def _update(self, context, state):
        """One tick (_tick), its wall time (ms) the log's last entry: the
        timing record of `impact-drake bench`, in the state like the rest."""
        start = time.perf_counter()
        self._tick(context, state)
        log = state.get_mutable_vector(self._log)
        log.SetAtIndex(len(LOG_FIELDS) - 1, 1e3 * (time.perf_counter() - start))

    def _tick(self, context, state):
        plant, plant_context, dt = self._plant, self._context, CONTROL_PERIOD
        x = self._state_port.Eval(context)
        plant.SetPositionsAndVelocities(plant_context, x)
        t = context.get_time()
        forces = [port.Eval(context) for port in self._force_ports]
        mode = self._advance_mode(context.get_discrete_state(self._mode).value().copy(), t,
                                  forces, plant_context)
        aware = not mode[DETECTED]
        targets = self._task_targets(mode, t, forces, aware)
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
               *solution.iota["left"], *solution.iota["right"], mode[BOX],
               0.0]  # step_ms: _update writes it
        state.get_mutable_vector(self._log).SetFromVector(log)

    def _advance_mode(self, mode, t, forces, plant_context) -> np.ndarray:
        """The mode after this tick's events: the detection (Remark 5.1: from
        eq. 34 to eq. 5) and, a cycle_time later, the next box's turn (aware
        again: eq. 34)."""
        if not mode[DETECTED] and Detected(forces, self._detection_force):
            mode[DETECTED] = 1.0
            mode[HOLD] = np.concatenate([self._frames[s].CalcPoseInWorld(plant_context)
                                         .translation() for s in SIDES])
            mode[DETECTION_TIME] = t
        next_start = mode[DETECTION_TIME] + cycle_time(self._grasp)
        if mode[DETECTED] and mode[BOX] + 1 < len(self._references) and t >= next_start:
            mode[BOX] += 1
            mode[DETECTED], mode[OFFSETS] = 0.0, 0.0
            mode[APPROACH_START] = later_approach_start(next_start)
        return mode

    def _task_targets(self, mode, t, forces, aware) -> TaskTargets:
        """The palms on the box's approach reference, after the move to its
        start (aware), or on the grasp's plan from the detection (updating
        the admittance offsets in `mode`)."""
        box = int(mode[BOX])
        reference = dataclasses.replace(self._references[box],
                                        start_time=mode[APPROACH_START])
        first_start = self._references[0].start
        position, velocity, acceleration, palm_force = {}, {}, {}, None
        orientation = self._targets.palm_orientation
        if aware and t < mode[APPROACH_START] and box > 0:
            s, s_dot, s_ddot = cosine_profile(
                t - (mode[APPROACH_START] - SETTLE_TIME - REPOSITION_TIME), REPOSITION_TIME, 1.0)
            for side in SIDES:
                move = reference.start[side] - first_start[side]
                position[side], velocity[side], acceleration[side] = (
                    first_start[side] + s * move, s_dot * move, s_ddot * move)
        elif aware:
            for side in SIDES:
                position[side], velocity[side], acceleration[side] = reference.At(t, side)
        else:
            palm_force, orientation = {}, {}
            for i, side in enumerate(SIDES):
                target = GraspTarget(self._grasp, t - mode[DETECTION_TIME],
                                     mode[HOLD][3 * i:3 * i + 3], -reference.direction[side],
                                     mode[OFFSETS][i], self._swing_axis_xy, first_start[side])
                position[side], velocity[side], acceleration[side] = (
                    target.position, target.velocity, target.acceleration)
                palm_force[side] = target.force
                orientation[side] = target.rotation @ self._targets.palm_orientation[side]
                mode[OFFSETS.start + i] += CONTROL_PERIOD * admittance_rate(
                    self._grasp, forces[i], target)
        return TaskTargets(position, velocity, acceleration, orientation,
                           self._targets.com, self._targets.pelvis_orientation,
                           self._targets.posture, palm_force)
