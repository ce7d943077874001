"""ImpactAwareQpController: the impact-aware task-space QP (QP paper eqs. 34-36)
as a LeafSystem; the program itself is impact_drake.control.single_arm.ImpactAwareQp."""

import dataclasses
import math
import time
from typing import Optional

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from impact_drake.control.single_arm import ImpactAwareQp
from impact_drake.control.ticks import AwarePredictions

#: The output ports besides `desired_state`, for loggers.
#: The row of `qp_status` that holds the tick's wall-clock step time (ms).
STEP_MS_ROW = 3

QP_DEBUG_PORTS = ("expected_torque", "qp_status", "commanded_normal_velocity",
                  "predicted_impulsive_torque", "predicted_post_impact_velocity",
                  "predicted_joint_velocity_jump", "chosen_impulse")


@dataclasses.dataclass(frozen=True)
class ControllerStatistics:
    """What one run of the controller did, read from its Context: `steps`
    ticks, of which `failures` took their command from the safe fallback;
    `last_aware` holds the AwarePredictions of the last tick with the aware
    constraints on, at `last_aware_time` (both None if there was none). The
    step times are an output (`qp_status`' STEP_MS_ROW), so a logger holds them."""
    steps: int
    failures: int
    last_aware_time: float
    last_aware: AwarePredictions


class ImpactAwareQpController(LeafSystem):
    """The impact-aware task-space QP (eqs. 34-36) as a kinematic controller.

    Every control period it solves one MathematicalProgram, built once and
    updated in place (ImpactAwareQp), with OSQP (or DAQP, Clarabel: `solver`), in
    x = [q_ddot (n); lambda (N); sigma / dt (1)] (lambda only in the lambda form,
    the normal-velocity slack sigma only with the aware constraints):

      min  sum_i w_i ||e_i||^2                                     (eq. 5)
      e_v = J q_ddot + Jdot v - K_v (v_target - J v)   tool-tip velocity
      e_o = J_w q_ddot + Jdot_w v - (k^2 e_R - 2 k w)  tool orientation
      e_p = q_ddot - (kp (q0 - q) - kd v)              posture
      e_r = [q_ddot; lambda]                           regularisation
      s.t. joint position, velocity, acceleration limits (discrete time,
           see `aware_constraints.joint_acceleration_bounds`), torque limits
           M q_ddot + h within the effort limits (eq. 2), and, while the
           reference tool tip is within `aware_distance` of the expected wall
           plane (n.(p - p_wall) <= aware_distance) and no impact was
           detected: the impulse polyhedron (eq. 33), post-impact joint velocity
           (eq. 29, bounds eq. 37 = the joint velocity limits),
           impulsive joint torque (eq. 30) and, if enabled, the centroidal
           constraints (eqs. 31-32); `form` robust enforces eqs. 29-32 at
           every vertex of the polyhedron instead of for one chosen lambda,
           predicted at every impulse of the model's predicted set.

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

    Switching the aware constraints on while the tool is faster than they
    allow would make them infeasible (Remark 5.1); the slack sigma
    (aware_constraints.normal_velocity_slack_column) enforces them for
    v_n^- + sigma at a large linear cost instead, so the QP brakes as hard as it
    can, and `normal_velocity_slack` reports sigma > 0. `aware_distance` should
    cover the braking distance, or the impact comes with sigma > 0.

    Command limits: given the robot's (franka_limits.JointCommandLimits, with
    the rate limiter on), q_ddot stays within its per-joint acceleration limit
    and within j_max dt of the last tick's, so that the rate limiter passes
    every planned command; what it still cuts is the post-impact switch
    (the re-initialisation to the measured state, Remark 5.1), which a real
    Panda's limitRate smooths the same way.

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
        AwarePredictions; updated on aware ticks and held otherwise.
    """

    def __init__(self, controller_model, normal_W, expected_wall_point_W, initial_q, config,
                 parameters, command_limits=None):
        super().__init__()
        self._qp = qp = ImpactAwareQp(controller_model, normal_W, expected_wall_point_W,
                                      initial_q, config, parameters, command_limits)
        n = self._n = qp.n

        def group(value: object, output: Optional[str] = None) -> int:
            index = self.DeclareDiscreteState(BasicVector(value))
            if output is not None:
                self.DeclareStateOutputPort(output, index)
            return index

        self._reference = group(np.concatenate([qp.q0, np.zeros(n)]), "desired_state")
        self._expected_torque = group(qp.rest_torque, "expected_torque")
        # [solved, failures, aware, step ms]
        self._status = group(np.zeros(4), "qp_status")
        self._normal_velocity = group(np.zeros(1), "commanded_normal_velocity")
        # The predictions of the last solved aware tick (held otherwise).
        self._torque_bound = group(np.zeros(n), "predicted_impulsive_torque")
        self._velocity_bound = group(np.zeros(n), "predicted_post_impact_velocity")
        self._jump = group(np.zeros(n), "predicted_joint_velocity_jump")
        self._impulse = group(np.zeros(3), "chosen_impulse")
        # What only this system reads, one group read and written once a tick:
        # [the last x (the warm start); approach speed, normal-velocity slack
        # sigma (of the last aware tick); retract start, last aware time (-1: not
        # yet); failures (as qp_status holds them); ticks].
        self._num_x = qp.num_x
        self._memory = group(np.concatenate([np.zeros(qp.num_x),
                                             [0.0, 0.0, -1.0, -1.0, 0.0, 0.0]]))
        self._state_port = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._detected_port = self.DeclareVectorInputPort("impact_detected", 1)
        self.DeclarePeriodicDiscreteUpdateEvent(qp.dt, 0.0, self._update)

    def _update(self, context, discrete_state):
        # Scalars leave the state as Python floats and enter it as numpy
        # arrays: pybind converts a list to a vector about 7 us slower.
        start = time.perf_counter()
        n = self._n
        reference = context.get_discrete_state(self._reference).get_value()
        q, v = reference[:n], reference[n:]
        memory = context.get_discrete_state(self._memory).get_value()
        warm_start = memory[:self._num_x]
        speed, slack, retract_start, last_aware, failures, ticks = \
            memory[self._num_x:].tolist()
        measured = self._state_port.Eval(context)
        # A sum is finite only if every entry is (an overflowing one is refused too).
        sensor_ok = math.isfinite(measured.sum())
        now = context.get_time()
        if retract_start < 0 and self._detected_port.Eval(context)[0] > 0.5:
            retract_start = now
            if sensor_ok:  # Remark 5.1: switch by full initialisation.
                q, v = measured[:n], measured[n:]
        tick = self._qp.Step(q, v, now, retract_start, warm_start, sensor_ok)
        failures += not tick.solved
        if tick.predictions is not None:
            last_aware = now
            p = tick.predictions
            speed, slack = p.approach_speed, p.normal_velocity_slack
            discrete_state.set_value(self._torque_bound, p.impulsive_torque_bound)
            discrete_state.set_value(self._velocity_bound, p.post_impact_velocity_bound)
            discrete_state.set_value(self._jump, p.joint_velocity_jump)
            discrete_state.set_value(self._impulse, p.chosen_impulse)
        discrete_state.set_value(self._reference, np.concatenate([tick.q_next, tick.v_next]))
        discrete_state.set_value(self._memory, np.concatenate(
            [tick.x, (speed, slack, retract_start, last_aware, failures, ticks + 1)]))
        discrete_state.set_value(self._expected_torque, tick.expected_torque)
        discrete_state.set_value(self._normal_velocity, np.array([tick.normal_velocity]))
        step_ms = 1e3 * (time.perf_counter() - start)
        discrete_state.set_value(self._status, np.array([float(tick.solved), failures,
                                                         float(tick.aware), step_ms]))

    # ------------------------------------------------------------------
    # Read-out

    @property
    def uses_compiled_kernels(self) -> bool:
        """Whether the ticks run impact/compiled.py's kernels (numba)."""
        return self._qp.uses_compiled_kernels

    def SetReferenceState(self, context: Context, q: np.ndarray, v: np.ndarray) -> None:
        """Sets the reference (q_d, v_d) the QP integrates from, in `context`
        (this system's), e.g. to start it moving."""
        context.get_mutable_discrete_state(self._reference).SetFromVector(
            np.concatenate([np.asarray(q, float).reshape(self._n),
                            np.asarray(v, float).reshape(self._n)]))

    def GetStatistics(self, context: Context) -> ControllerStatistics:
        """A ControllerStatistics from `context` (this system's)."""
        def value(group: int) -> np.ndarray:
            return context.get_discrete_state(group).get_value().copy()

        speed, slack, _, last_aware_time, _, ticks = value(self._memory)[self._num_x:]
        seen = last_aware_time >= 0
        last_aware = AwarePredictions(
            approach_speed=float(speed), impulsive_torque_bound=value(self._torque_bound),
            post_impact_velocity_bound=value(self._velocity_bound),
            joint_velocity_jump=value(self._jump), chosen_impulse=value(self._impulse),
            normal_velocity_slack=float(slack)) if seen else None
        return ControllerStatistics(
            steps=int(ticks), failures=int(value(self._status)[1]),
            last_aware_time=float(last_aware_time) if seen else None,
            last_aware=last_aware)
