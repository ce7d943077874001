"""ToolVelocityReferenceController: drive the tool into the wall, pull back."""

import typing

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex
from pydrake.systems.framework import BasicVector, LeafSystem

from impact_drake.impact import COMPILED_KERNELS_AVAILABLE
from impact_drake.impact.linalg import DLS_DAMPING, damped_least_squares, unit_vector
from impact_drake.robot import CalcFramePoseAndJacobian, orientation_error_W
from impact_drake.scenario import ReferenceControllerConfig


class ToolVelocityReferenceController(LeafSystem):
    """A kinematic (joint-velocity) reference controller, as the papers' Panda
    runs it: at every control tick it solves the tool-tip twist command for
    joint velocities, integrates them into the PD desired state (q_d, v_d),
    and never reads the measured state.

    Phases: approach along `approach_direction_W` at `approach_speed` (ramped
    over `ramp_time`), holding the initial tool orientation and the initial
    approach line; once `impact_detected` is 1, retract along
    `retract_direction_W` (default: opposite the approach; the jump paper
    Sec. V pulls back along the contact normal) at `retract_speed` for
    `retract_duration`, then hold.

    Input port `impact_detected` (1,).
    Output port `desired_state` (2 n,): [q_d; v_d] for the plant's PD actuators.
    """

    def __init__(self, plant: MultibodyPlant, model_instance: ModelInstanceIndex,
                 tool_frame: Frame, approach_direction_W: typing.Sequence[float],
                 initial_q: typing.Sequence[float], config: ReferenceControllerConfig,
                 retract_direction_W: typing.Sequence[float] | None = None):
        super().__init__()
        self._plant = plant
        self._instance = model_instance
        self._tool_frame = tool_frame
        self._plant_context = plant.CreateDefaultContext()
        direction = unit_vector(approach_direction_W, "approach direction")
        retract = (-direction if retract_direction_W is None else
                   unit_vector(retract_direction_W, "retract direction"))
        # Plain floats: the tick's 3-vector arithmetic (see _update).
        self._direction, self._negated_retract_direction = direction.tolist(), (-retract).tolist()
        self._config = config
        self._n = plant.num_velocities(model_instance)
        self._q0 = np.asarray(initial_q, float)
        plant.SetPositions(self._plant_context, model_instance, self._q0)
        X_WT0 = tool_frame.CalcPoseInWorld(self._plant_context)
        self._R_WT0 = X_WT0.rotation()
        self._p_WT0 = X_WT0.translation().tolist()
        self._v_max = plant.GetVelocityUpperLimits()
        self._kernels = None
        if config.compiled and COMPILED_KERNELS_AVAILABLE:
            from impact_drake.impact import compiled  # compiles or loads numba's cache once
            self._kernels = compiled
            self._R_WT0_matrix = self._R_WT0.matrix()
            self._p_WT0_array, self._direction_array = np.array(self._p_WT0), direction
            self._negated_retract_array = -retract
        self._detected_port = self.DeclareVectorInputPort("impact_detected", 1)
        # State: the desired state [q_d (n), v_d (n)], the output port as it is,
        # and the retract start time (-1 before).
        self._desired = self.DeclareDiscreteState(
            BasicVector(np.concatenate([self._q0, np.zeros(self._n)])))
        self._retract_start = self.DeclareDiscreteState(BasicVector([-1.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(config.control_period, 0.0, self._update)
        self.DeclareStateOutputPort("desired_state", self._desired)

    def tool_speed_command(self, time: float, retract_start: float) -> float:
        """The commanded tool-tip speed (m/s): along the approach direction
        while approaching; negative while retracting, i.e. along the retract
        direction."""
        c = self._config
        if retract_start < 0:
            ramp = 1.0 if c.ramp_time <= 0 else min(1.0, time / c.ramp_time)
            return c.approach_speed * (3 * ramp**2 - 2 * ramp**3)
        if time - retract_start < c.retract_duration:
            return -c.retract_speed
        return 0.0

    @property
    def uses_compiled_kernels(self) -> bool:
        """Whether the ticks run compiled.reference_joint_velocity (numba)."""
        return self._kernels is not None

    def _update(self, context, discrete_state):
        c, n = self._config, self._n
        q_d = context.get_discrete_state(self._desired).get_value()[:n]
        retract_start = context.get_discrete_state(self._retract_start).get_value()[0]
        time = context.get_time()
        if retract_start < 0 and self._detected_port.Eval(context)[0] > 0.5:
            retract_start = time
            discrete_state.set_value(self._retract_start, np.array([time]))
        self._plant.SetPositions(self._plant_context, self._instance, q_d)
        X_WT, J = CalcFramePoseAndJacobian(self._plant, self._plant_context, self._tool_frame)
        speed = self.tool_speed_command(time, retract_start)
        motion = self._direction if retract_start < 0 else self._negated_retract_direction
        desired = discrete_state.get_mutable_vector(self._desired).get_mutable_value()
        if self._kernels is None or not self._kernels.reference_joint_velocity(
                J, self._R_WT0_matrix, X_WT.rotation().matrix(), X_WT.translation(),
                self._p_WT0_array, self._direction_array,
                self._direction_array if retract_start < 0 else self._negated_retract_array,
                speed, c.orientation_gain, c.posture_gain, self._q0, q_d, self._v_max,
                DLS_DAMPING, c.control_period, desired):
            self._numpy_desired_state(X_WT, J, q_d, speed, motion, desired)

    def _numpy_desired_state(self, X_WT, J, q_d, speed, motion, desired):
        """The twist that moves the tool tip at `speed` along `motion` (a unit
        3-vector) while holding the initial orientation and approach line,
        solved for the joint velocities v_d = J^+ twist + (I - J^+ J) posture
        (J^+ damped), scaled into the velocity limits; writes desired =
        [q_d + v_d dt; v_d]."""
        c, n = self._config, self._n
        # The 3-vectors in plain floats: numpy's per-call overhead exceeds
        # their arithmetic (the same operations in the same order).
        (x, y, z), (x0, y0, z0) = X_WT.translation().tolist(), self._p_WT0
        (dx, dy, dz), gain = self._direction, c.orientation_gain
        x, y, z = x - x0, y - y0, z - z0
        along = dx * x + dy * y + dz * z
        x, y, z = x - dx * along, y - dy * along, z - dz * along  # lateral drift
        ax, ay, az = motion
        wx, wy, wz = orientation_error_W(self._R_WT0, X_WT.rotation()).tolist()
        twist = np.array([gain * wx, gain * wy, gain * wz,
                          speed * ax - gain * x, speed * ay - gain * y, speed * az - gain * z])
        posture = c.posture_gain * (self._q0 - q_d)
        # J^+ twist + (I - J^+ J) posture, J^+ the damped pseudo-inverse: one solve.
        v_d = posture + damped_least_squares(J, twist - J @ posture)
        scale = (np.abs(v_d) / self._v_max).max()
        if scale > 1.0:
            v_d /= scale
        desired[:n] = q_d + v_d * c.control_period
        desired[n:] = v_d
