"""The link-side joint torque sensor with a rigid drive: tau_J = u - B qdd
(the elastic drive's: elastic_joint_torque_sensor.py)."""

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, MatrixGain


class JointTorqueSensor(Diagram):
    """What Franka's link-side joint torque sensors measure, with a rigid drive.

    The rotor obeys B qdd = u - tau_J and the link M_link(q) qdd + h =
    tau_J + J^T f, so

        tau_J = u - B (.) qdd,   B_i = gear_ratio_i^2 * rotor_inertia_i,

    u the actuator torque the plant applies (its `net_actuation`), qdd the
    plant's generalized acceleration. With B = 0 (rigid drive model) tau_J = u.

    Built of Drake's C++ primitives, u + (-diag(B)) qdd (an Adder and a
    MatrixGain; the same rounding as u - B * qdd: the off-diagonal products are
    exact zeros; only a non-finite qdd entry now spreads to every joint), so
    that the closed loop makes no Python call for it.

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
        n = inertia.size
        builder = DiagramBuilder()
        drive = builder.AddNamedSystem("drive_torque", MatrixGain(-np.diag(inertia)))
        total = builder.AddNamedSystem("joint_torque", Adder(2, n))
        builder.Connect(drive.get_output_port(), total.get_input_port(1))
        builder.ExportInput(total.get_input_port(0), "actuation")
        builder.ExportInput(drive.get_input_port(), "generalized_acceleration")
        builder.ExportOutput(total.get_output_port(), "joint_torque")
        builder.BuildInto(self)
