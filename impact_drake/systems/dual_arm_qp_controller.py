"""DualArmQpController: the dual-arm impact-aware QP (dual_arm/program.py) as a
kinematic controller LeafSystem."""

import math
import time

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from impact_drake.control.dual_arm import DualArmImpactAwareQp
from impact_drake.control.ticks import GraspInputs

#: The output ports besides the two desired states, for loggers.
#: The row of `qp_status` that holds the tick's wall-clock step time (ms).
DUAL_ARM_STEP_MS_ROW = 2

DUAL_ARM_DEBUG_PORTS = ("qp_status", "arm_phase", "commanded_normal_velocity",
                        "palm_distance", "normal_velocity_slack",
                        "predicted_impulsive_torque", "predicted_post_impact_velocity")


class DualArmQpController(LeafSystem):
    """Every control period, one DualArmImpactAwareQp tick on the controller's
    own reference (q_d, v_d) (kinematic control, as ImpactAwareQpController),
    sent to each arm's joint PD.

    On palm i's `*_impact_detected` rising edge, arm i's reference is
    re-initialised to its measured state (Remark 5.1, full initialisation),
    its aware rows switch off and its grasp (admittance squeeze) starts; when
    both have detected, the lift starts `grasp.hold_time` later.

    Input ports: `robot_state` (28: [q_left; q_right; v_left; v_right], the
    controller plant's order), `left_impact_detected`, `right_impact_detected`
    (1 each), `left_contact_force_W`, `right_contact_force_W` (3 each, N).
    Output ports: `left_desired_state`, `right_desired_state` (14 each);
    `qp_status` (4: solved, failures, step ms, ticks); `arm_phase` (4: aware left,
    aware right, grasping left, grasping right); `commanded_normal_velocity`
    (2); `palm_distance` (2, m, to the expected faces); `normal_velocity_slack`
    (2, m/s); `predicted_impulsive_torque`, `predicted_post_impact_velocity`
    (14: left 7, right 7; of the last aware tick of each arm, held after).
    `grasp_times` (3: first detection, second detection, lift start; -1 until).
    """

    def __init__(self, controller_model, expected_box_center_W, expected_box_width,
                 initial_q, config, grasp, parameters, command_limits=None):
        super().__init__()
        self._qp = qp = DualArmImpactAwareQp(controller_model, expected_box_center_W,
                                             expected_box_width, initial_q, config, grasp,
                                             parameters, command_limits=command_limits)
        self._arms = controller_model.arms
        self._hold_time = grasp.hold_time
        n = self._n = qp.n

        def group(value, output=None):
            index = self.DeclareDiscreteState(BasicVector(value))
            if output is not None:
                self.DeclareStateOutputPort(output, index)
            return index

        # The reference (q_d, v_d), one group per arm: [q_d,i; v_d,i], its
        # `*_desired_state` output (read by the plant every step, no Python call).
        self._indices = [arm.velocity_indices for arm in self._arms]
        self._references = [group(np.concatenate([qp.q0[idx], np.zeros(len(idx))]),
                                  f"{arm.name}_desired_state")
                            for arm, idx in zip(self._arms, self._indices)]
        self._status = group(np.zeros(4), "qp_status")
        self._phase = group(np.zeros(4), "arm_phase")
        self._normal_velocity = group(np.zeros(2), "commanded_normal_velocity")
        self._distance = group(np.zeros(2), "palm_distance")
        self._slack = group(np.zeros(2), "normal_velocity_slack")
        self._torque_bound = group(np.zeros(n), "predicted_impulsive_torque")
        self._velocity_bound = group(np.zeros(n), "predicted_post_impact_velocity")
        self._grasp_times = group(-np.ones(3), "grasp_times")
        self._solution = group(np.zeros(qp.num_x))
        self._state_port = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._detected_ports = [self.DeclareVectorInputPort(f"{arm.name}_impact_detected", 1)
                                for arm in self._arms]
        self._force_ports = [self.DeclareVectorInputPort(f"{arm.name}_contact_force_W", 3)
                             for arm in self._arms]
        self.DeclarePeriodicDiscreteUpdateEvent(qp.dt, 0.0, self._update)

    @property
    def program(self) -> DualArmImpactAwareQp:
        return self._qp

    def _update(self, context, discrete_state):
        start = time.perf_counter()
        n, now = self._n, context.get_time()
        q, v = np.empty(n), np.empty(n)
        for idx, group in zip(self._indices, self._references):
            reference = context.get_discrete_state(group).get_value()
            q[idx], v[idx] = reference[:len(idx)], reference[len(idx):]
        grasping = context.get_discrete_state(self._phase).get_value()[2:].copy()
        first, second, lift = context.get_discrete_state(self._grasp_times).get_value()
        measured = self._state_port.Eval(context)
        # A sum is finite only if every entry is (an overflowing one is refused too).
        sensor_ok = math.isfinite(measured.sum())
        forces = [port.Eval(context) for port in self._force_ports]
        for i, arm in enumerate(self._arms):
            if grasping[i] < 0.5 and self._detected_ports[i].Eval(context)[0] > 0.5:
                grasping[i] = 1.0
                first = now if first < 0 else first
                second = now if grasping.all() else second
                if sensor_ok:  # Remark 5.1: full initialisation of this arm
                    idx = arm.velocity_indices
                    q[idx], v[idx] = measured[idx], measured[n + idx]
        if second >= 0 and lift < 0 and now >= second + self._hold_time:
            lift = now
        if not all(math.isfinite(f.sum()) for f in forces):
            forces = [np.zeros(3) for _ in forces]
        tick = self._qp.Step(q, v, now, GraspInputs(tuple(grasping > 0.5), tuple(forces), lift),
                             context.get_discrete_state(self._solution).get_value())
        _, failures, _, ticks = context.get_discrete_state(self._status).get_value()
        torque = context.get_discrete_state(self._torque_bound).get_value().copy()
        velocity = context.get_discrete_state(self._velocity_bound).get_value().copy()
        for arm, state in zip(self._arms, tick.arms):
            if state.aware:
                torque[arm.velocity_indices] = state.impulsive_torque_bound
                velocity[arm.velocity_indices] = state.post_impact_velocity_bound
        for idx, group in zip(self._indices, self._references):
            discrete_state.set_value(group, np.concatenate([tick.q_next[idx], tick.v_next[idx]]))
        discrete_state.set_value(self._solution, tick.x)
        # Vectors enter the state as numpy arrays: pybind converts a Python list
        # about 7 us slower.
        discrete_state.set_value(self._phase, np.array([float(s.aware) for s in tick.arms]
                                                       + list(grasping)))
        discrete_state.set_value(self._normal_velocity,
                                 np.array([s.normal_velocity for s in tick.arms]))
        discrete_state.set_value(self._distance,
                                 np.array([s.distance if np.isfinite(s.distance) else 0.0
                                           for s in tick.arms]))
        discrete_state.set_value(self._slack, np.array([s.slack for s in tick.arms]))
        discrete_state.set_value(self._torque_bound, torque)
        discrete_state.set_value(self._velocity_bound, velocity)
        discrete_state.set_value(self._grasp_times, np.array([first, second, lift]))
        step_ms = 1e3 * (time.perf_counter() - start)
        discrete_state.set_value(self._status, np.array([float(tick.solved),
                                                         failures + (not tick.solved),
                                                         step_ms, ticks + 1]))
