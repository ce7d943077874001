"""ToolVelocityReferenceController: drive the tool into the wall, pull back."""

import typing

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex
from pydrake.systems.framework import BasicVector, LeafSystem

from impact_drake.impact import COMPILED_KERNELS_AVAILABLE
from impact_drake.impact.linalg import DLS_DAMPING, damped_least_squares, unit_vector
from impact_drake.robot import CalcFramePoseAndJacobian, orientation_error_W
from impact_drake.scenario import ReferenceControllerConfig


class Approach(typing.NamedTuple):
    """One impact's approach, as the ticks read it (the controller's abstract
    parameter; ToolVelocityReferenceController.MakeApproach builds it): the
    initial posture q0 and its tool pose (R_WT0, p_WT0), the approach speed
    (m/s) and direction, the negated retract direction; the 3-vectors both as
    plain floats (the numpy tick) and as arrays (the compiled one)."""
    q0: np.ndarray
    speed: float
    direction: list
    negated_retract_direction: list
    R_WT0: object                 # RotationMatrix
    p_WT0: list
    R_WT0_matrix: np.ndarray
    p_WT0_array: np.ndarray
    direction_array: np.ndarray
    negated_retract_array: np.ndarray
    rest_state: np.ndarray        # [q0; 0], the desired state before the first tick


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

    The impact's initial_q, approach direction and approach speed are an
    abstract parameter of the context (an `Approach`, with the initial tool
    pose they imply): the constructor's are the defaults, and `SetApproach`
    gives one context another impact, so that one built Diagram serves every
    impact of a sweep.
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
        retract = (None if retract_direction_W is None else
                   unit_vector(retract_direction_W, "retract direction"))
        self._retract = retract
        self._config = config
        self._n = plant.num_velocities(model_instance)
        self._v_max = plant.GetVelocityUpperLimits()
        self._kernels = None
        if config.compiled and COMPILED_KERNELS_AVAILABLE and \
                plant.num_positions() == self._n == plant.num_velocities():
            # deferred: numba: its compile or cache load (0.8 s) only where the compiled kernels run
            from impact_drake.compiled_kinematics import CompiledTreeKinematicsOrNone
            from impact_drake.impact import compiled_commands  # compiles or loads numba's cache
            # The tool frame's pose and Jacobian (its CRB, one body, goes unread).
            self._tree = CompiledTreeKinematicsOrNone(
                plant, self._plant_context, [(tool_frame, [tool_frame.body().index()])])
            self._kernels = None if self._tree is None else compiled_commands
            self._zero_v = np.zeros(self._n)
        default = self.MakeApproach(initial_q, approach_direction_W, config.approach_speed)
        self._approach = self.DeclareAbstractParameter(AbstractValue.Make(default))
        self._detected_port = self.DeclareVectorInputPort("impact_detected", 1)
        # State: the desired state [q_d (n), v_d (n)], the output port as it is,
        # and the retract start time (-1 before).
        self._desired = self.DeclareDiscreteState(BasicVector(default.rest_state))
        self._retract_start = self.DeclareDiscreteState(BasicVector([-1.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(config.control_period, 0.0, self._update)
        self.DeclareStateOutputPort("desired_state", self._desired)

    def MakeApproach(self, initial_q: typing.Sequence[float],
                     approach_direction_W: typing.Sequence[float],
                     approach_speed: float) -> "Approach":
        """The Approach of an impact from initial_q on this controller's model."""
        q0 = np.asarray(initial_q, float)
        direction = unit_vector(approach_direction_W, "approach direction")
        retract = -direction if self._retract is None else self._retract
        self._plant.SetPositions(self._plant_context, self._instance, q0)
        X_WT0 = self._tool_frame.CalcPoseInWorld(self._plant_context)
        return Approach(q0=q0, speed=float(approach_speed), direction=direction.tolist(),
                        negated_retract_direction=(-retract).tolist(),
                        R_WT0=X_WT0.rotation(), p_WT0=X_WT0.translation().tolist(),
                        R_WT0_matrix=X_WT0.rotation().matrix(),
                        p_WT0_array=X_WT0.translation().copy(), direction_array=direction,
                        negated_retract_array=-retract,
                        rest_state=np.concatenate([q0, np.zeros(self._n)]))

    def SetApproach(self, context, initial_q: typing.Sequence[float],
                    approach_direction_W: typing.Sequence[float],
                    approach_speed: float) -> None:
        """Gives `context` (this system's) the impact from `initial_q` along
        `approach_direction_W` at `approach_speed` (m/s), and the desired
        state at rest at initial_q, as a new context of a controller built
        with them would have."""
        approach = self.MakeApproach(initial_q, approach_direction_W, approach_speed)
        context.get_mutable_abstract_parameter(self._approach).set_value(approach)
        context.get_mutable_discrete_state(self._desired).SetFromVector(approach.rest_state)
        context.get_mutable_discrete_state(self._retract_start).SetFromVector([-1.0])

    def GetApproach(self, context) -> "Approach":
        """The Approach of `context` (this system's)."""
        return context.get_abstract_parameter(self._approach).get_value()

    def tool_speed_command(self, time: float, retract_start: float,
                           approach_speed: float | None = None) -> float:
        """The commanded tool-tip speed (m/s): along the approach direction
        while approaching (at `approach_speed`, default the configured one);
        negative while retracting, i.e. along the retract direction."""
        c = self._config
        if retract_start < 0:
            ramp = 1.0 if c.ramp_time <= 0 else min(1.0, time / c.ramp_time)
            speed = c.approach_speed if approach_speed is None else approach_speed
            return speed * (3 * ramp**2 - 2 * ramp**3)
        if time - retract_start < c.retract_duration:
            return -c.retract_speed
        return 0.0

    @property
    def uses_compiled_kernels(self) -> bool:
        """Whether the ticks run compiled_commands.reference_joint_velocity on the
        compiled kinematics (numba; a plant whose only joints are the arm's)."""
        return self._kernels is not None

    def _update(self, context, discrete_state):
        c, n = self._config, self._n
        a = context.get_abstract_parameter(self._approach).get_value()
        q_d = context.get_discrete_state(self._desired).get_value()[:n]
        retract_start = context.get_discrete_state(self._retract_start).get_value()[0]
        time = context.get_time()
        if retract_start < 0 and self._detected_port.Eval(context)[0] > 0.5:
            retract_start = time
            discrete_state.set_value(self._retract_start, np.array([time]))
        speed = self.tool_speed_command(time, retract_start, a.speed)
        motion = a.direction if retract_start < 0 else a.negated_retract_direction
        desired = discrete_state.get_mutable_vector(self._desired).get_mutable_value()
        if self._kernels is not None:  # the tool's pose and J by the compiled kinematics
            tool = self._tree.Calc(q_d, self._zero_v)
            if self._kernels.reference_joint_velocity(
                    tool.J_V[0], a.R_WT0_matrix, tool.R_WF[0], tool.p_WF[0],
                    a.p_WT0_array, a.direction_array,
                    a.direction_array if retract_start < 0 else a.negated_retract_array,
                    speed, c.orientation_gain, c.posture_gain, a.q0, q_d, self._v_max,
                    DLS_DAMPING, c.control_period, desired):
                return
        self._plant.SetPositions(self._plant_context, self._instance, q_d)
        X_WT, J = CalcFramePoseAndJacobian(self._plant, self._plant_context, self._tool_frame)
        self._numpy_desired_state(a, X_WT, J, q_d, speed, motion, desired)

    def _numpy_desired_state(self, a, X_WT, J, q_d, speed, motion, desired):
        """The twist that moves the tool tip at `speed` along `motion` (a unit
        3-vector) while holding the initial orientation and approach line,
        solved for the joint velocities v_d = J^+ twist + (I - J^+ J) posture
        (J^+ damped), scaled into the velocity limits; writes desired =
        [q_d + v_d dt; v_d]."""
        c, n = self._config, self._n
        # The 3-vectors in plain floats: numpy's per-call overhead exceeds
        # their arithmetic (the same operations in the same order).
        (x, y, z), (x0, y0, z0) = X_WT.translation().tolist(), a.p_WT0
        (dx, dy, dz), gain = a.direction, c.orientation_gain
        x, y, z = x - x0, y - y0, z - z0
        along = dx * x + dy * y + dz * z
        x, y, z = x - dx * along, y - dy * along, z - dz * along  # lateral drift
        ax, ay, az = motion
        wx, wy, wz = orientation_error_W(a.R_WT0, X_WT.rotation()).tolist()
        twist = np.array([gain * wx, gain * wy, gain * wz,
                          speed * ax - gain * x, speed * ay - gain * y, speed * az - gain * z])
        posture = c.posture_gain * (a.q0 - q_d)
        # J^+ twist + (I - J^+ J) posture, J^+ the damped pseudo-inverse: one solve.
        v_d = posture + damped_least_squares(J, twist - J @ posture)
        scale = (np.abs(v_d) / self._v_max).max()
        if scale > 1.0:
            v_d /= scale
        desired[:n] = q_d + v_d * c.control_period
        desired[n:] = v_d
