"""FrankaRateLimiter: Franka's joint command limits (franka_limits.py) between
a controller and the simulated robot's joint PD, as libfranka applies them."""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from impact_drake.franka_limits import (
    FRANKA_PERIOD, PANDA_MAX_JOINT_ACCELERATION, PANDA_MAX_JOINT_JERK, PANDA_MAX_JOINT_VELOCITY,
    limit_joint_velocity_rate)
from impact_drake.impact import COMPILED_KERNELS_AVAILABLE


class FrankaRateLimiter(LeafSystem):
    """Limits a controller's desired joint state [q_c; v_c] to Franka's
    velocity, acceleration and jerk limits, as libfranka's limitRate does a
    joint-velocity command, and integrates the limited velocity into the
    position the PD tracks, as the robot does a velocity command:

        v = limitRate(v_max, a_max, j_max, v_c, v_last, a_last),
        q = q_last + v dt,  a = (v - v_last)/dt.

    A command the limits leave alone, and whose position is that integral
    (the controllers integrate q_c += v_c dt), passes as [q_c; v_c] unchanged,
    so that a feasible command reaches the plant exactly. A jump of q_c alone
    (the QP's re-initialisation to the measured state, Remark 5.1) moves
    nothing: a real Panda cannot jump either.

    Every FRANKA_PERIOD the state takes the output's value; between updates
    the output is the limit of the current command from the last state, so
    the command the controller wrote at a tick reaches the PD at that tick
    (no extra delay).

    Input port `commanded_state` (2n): the controller's [q_c; v_c].
    Output ports:
      `desired_state` (2n): the limited [q; v] for the PD actuators;
      `limiter_activity` (2n): per joint, the number of updates that cut the
        velocity command, then the largest cut |v - v_c| (rad/s) seen.
    """

    def __init__(self, initial_q, max_velocity=PANDA_MAX_JOINT_VELOCITY,
                 max_acceleration=PANDA_MAX_JOINT_ACCELERATION,
                 max_jerk=PANDA_MAX_JOINT_JERK, compiled: bool = True):
        super().__init__()
        # The output by one numba call (impact/compiled_commands.franka_rate_limited_command,
        # 42 -> a few us a tick) when numba is installed; else the numpy rule.
        self._kernel = None
        if compiled and COMPILED_KERNELS_AVAILABLE:
            # deferred: numba: its compile or cache load (0.8 s) only where the compiled kernels run
            from impact_drake.impact.compiled_commands import franka_rate_limited_command
            self._kernel = franka_rate_limited_command
        q0 = np.asarray(initial_q, float)
        n = self._n = len(q0)
        self._limits = tuple(np.broadcast_to(np.asarray(limit, float), (n,)).copy()
                             for limit in (max_velocity, max_acceleration, max_jerk))
        # [q_last; v_last; a_last; cut counts; largest cuts; started]. Until
        # its first update the robot is at rest where the first command starts
        # (the controller's rest state at whatever initial_q the run has).
        self._state = self.DeclareDiscreteState(
            BasicVector(np.concatenate([q0, np.zeros(4 * n), [0.0]])))
        self._command = self.DeclareVectorInputPort("commanded_state", 2 * n)
        prerequisites = {self.input_port_ticket(self._command.get_index()),
                         self.discrete_state_ticket(self._state)}
        self._desired = self.DeclareVectorOutputPort("desired_state", 2 * n, self._calc_desired,
                                                     prerequisites)
        self.DeclareVectorOutputPort("limiter_activity", 2 * n, self._calc_activity,
                                     {self.discrete_state_ticket(self._state)})
        self.DeclarePeriodicDiscreteUpdateEvent(FRANKA_PERIOD, 0.0, self._update)

    def _calc_desired(self, context, output):
        """[q; v]: the current command limited from the last state."""
        n = self._n
        state = context.get_discrete_state(self._state).get_value()
        if self._kernel is not None:
            self._kernel(self._command.Eval(context), state, state[-1] != 0.0,
                         *self._limits, FRANKA_PERIOD, output.get_mutable_value())
            return
        q_last, v_last, a_last = state[:n], state[n:2 * n], state[2 * n:3 * n]
        command = self._command.Eval(context)
        q_c, v_c = command[:n], command[n:]
        if state[-1] == 0.0:  # not started: at rest where the run's first command starts
            q_last, v_last, a_last = q_c - v_c * FRANKA_PERIOD, np.zeros(n), np.zeros(n)
        velocity = limit_joint_velocity_rate(v_c, v_last, a_last, *self._limits)
        cut = np.abs(velocity - v_c) > 1e-12 * (1.0 + np.abs(v_c))
        q = q_last + velocity * FRANKA_PERIOD
        # The controller's own position where it is the same integral.
        passed = ~cut & (np.abs(q - q_c) <= 1e-12 * (1.0 + np.abs(q_c)))
        output.SetFromVector(np.concatenate([np.where(passed, q_c, q),
                                             np.where(cut, velocity, v_c)]))

    def _calc_activity(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state).get_value()[3 * self._n:-1])

    def _update(self, context, discrete_state):
        """The state takes the output's (cached) value; a joint whose velocity
        is not the commanded one was cut."""
        n = self._n
        state = context.get_discrete_state(self._state).get_value()
        desired = self._desired.Eval(context)
        q, v = desired[:n], desired[n:]
        v_c = self._command.Eval(context)[n:]
        v_last = state[n:2 * n] if state[-1] != 0.0 else np.zeros(n)
        cut_size = np.abs(v - v_c)
        counts = state[3 * n:4 * n] + (cut_size > 0.0)
        largest = np.maximum(state[4 * n:5 * n], cut_size)
        discrete_state.set_value(self._state, np.concatenate(
            [q, v, (v - v_last) / FRANKA_PERIOD, counts, largest, [1.0]]))

    def GetActivity(self, context) -> dict:
        """The limiter's activity in `context` (this system's): per joint the
        updates that cut the command and the largest velocity cut (rad/s)."""
        activity = self.GetOutputPort("limiter_activity").Eval(context)
        return {"limited_ticks": [int(c) for c in activity[:self._n]],
                "largest_velocity_cut": [float(c) for c in activity[self._n:]]}
