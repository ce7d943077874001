"""JointTorqueSensor: the link-side joint torque tau_J = u - B qdd."""

import numpy as np
from pydrake.systems.framework import LeafSystem


class JointTorqueSensor(LeafSystem):
    """What Franka's link-side joint torque sensors measure, with a rigid drive.

    The rotor obeys B qdd = u - tau_J and the link M_link(q) qdd + h =
    tau_J + J^T f, so

        tau_J = u - B (.) qdd,   B_i = gear_ratio_i^2 * rotor_inertia_i,

    u the actuator torque the plant applies (its `net_actuation`), qdd the
    plant's generalized acceleration. With B = 0 (rigid drive model) tau_J = u.

    Input ports: `actuation` (n,), `generalized_acceleration` (n,).
    Output port: `joint_torque` (n,), N m. Direct feedthrough, no state.
    """

    def __init__(self, reflected_inertia: np.ndarray):
        super().__init__()
        inertia = np.asarray(reflected_inertia, dtype=float)
        if inertia.ndim != 1 or inertia.size == 0:
            raise ValueError(f"reflected_inertia must be a non-empty vector, "
                             f"got shape {inertia.shape}")
        bad = ~np.isfinite(inertia) | (inertia < 0)
        if np.any(bad):
            index = int(np.flatnonzero(bad)[0])
            raise ValueError(f"reflected_inertia[{index}] = {inertia[index]} must be "
                             f"finite and >= 0 (kg m^2)")
        self._inertia = inertia
        n = inertia.size
        self._actuation_port = self.DeclareVectorInputPort("actuation", n)
        self._acceleration_port = self.DeclareVectorInputPort("generalized_acceleration", n)
        self.DeclareVectorOutputPort("joint_torque", n, self._calc_joint_torque)

    def _calc_joint_torque(self, context, output):
        output.SetFromVector(self._actuation_port.Eval(context)
                             - self._inertia * self._acceleration_port.Eval(context))
