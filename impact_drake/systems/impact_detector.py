"""ImpactDetector: latches the first impact, by contact force or joint torque."""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class ImpactDetector(LeafSystem):
    """Detects the impact at 1 kHz and latches it.

    Rules (any active one fires):
      - "force": ||f|| > force_threshold (the HRP-4 rule of the QP paper
        Sec. 6.2.1, 20 N);
      - "torque": sum_{i in torque_joints} |tau_i - tau_i^ref| > torque_threshold
        (the QP paper Sec. 6.1.1, joints 5 and 6, 2.5 N m). tau is the measured
        joint actuation, tau^ref the torque the controller expects.

    Input ports: `contact_force_W` (3,), `joint_torque` (n,),
    `reference_torque` (n,). The torque ports may stay unconnected when the
    torque rule is off.
    Output ports: `impact_state` (2,: [detected, time], the latched state),
    `impact_detected` (1,: 0 or 1), `impact_time` (1,: seconds, NaN-free: -1
    until an impact is detected).
    """

    def __init__(self, num_joints, rules=("force",), force_threshold=20.0,
                 torque_threshold=2.5, torque_joints=(5, 6), period=0.001):
        super().__init__()
        unknown = set(rules) - {"force", "torque"}
        if unknown or not rules:
            raise ValueError(f"impact detector rules must be a non-empty subset of "
                             f"('force', 'torque'), got {list(rules)}")
        self._rules = tuple(rules)
        self._force_threshold = float(force_threshold)
        self._torque_threshold = float(torque_threshold)
        self._torque_joints = np.asarray(torque_joints, int) - 1
        if np.any(self._torque_joints < 0) or np.any(self._torque_joints >= num_joints):
            raise ValueError(f"torque_joints {list(torque_joints)} are not joints 1..{num_joints}")
        self._force_port = self.DeclareVectorInputPort("contact_force_W", 3)
        self._torque_port = self.DeclareVectorInputPort("joint_torque", num_joints)
        self._reference_port = self.DeclareVectorInputPort("reference_torque", num_joints)
        # State: [detected, impact_time].
        self._state = self.DeclareDiscreteState(BasicVector([0.0, -1.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("impact_state", self._state)
        self.DeclareVectorOutputPort("impact_detected", 1, self._calc_detected,
                                     {self.discrete_state_ticket(self._state)})
        self.DeclareVectorOutputPort("impact_time", 1, self._calc_time,
                                     {self.discrete_state_ticket(self._state)})

    def torque_error(self, context):
        """sum_{i in torque_joints} |tau_i - tau_i^ref| (N m)."""
        tau = self._torque_port.Eval(context)
        tau_ref = self._reference_port.Eval(context)
        return float(np.sum(np.abs(tau[self._torque_joints] - tau_ref[self._torque_joints])))

    def fires(self, context):
        """True if an active rule fires at the current inputs."""
        if "force" in self._rules and \
                np.linalg.norm(self._force_port.Eval(context)) > self._force_threshold:
            return True
        return "torque" in self._rules and self.torque_error(context) > self._torque_threshold

    def _update(self, context, discrete_state):
        detected, _ = context.get_discrete_state(self._state).get_value()
        if detected < 0.5 and self.fires(context):
            discrete_state.set_value(self._state, [1.0, context.get_time()])

    def _calc_detected(self, context, output):
        output.SetAtIndex(0, context.get_discrete_state(self._state).get_value()[0])

    def _calc_time(self, context, output):
        output.SetAtIndex(0, context.get_discrete_state(self._state).get_value()[1])
