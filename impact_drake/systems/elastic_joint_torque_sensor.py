"""The link-side joint torque sensor behind an elastic drive:
tau_J = K (theta - q) + D (theta_d - q_d) (the rigid drive's: joint_torque_sensor.py)."""

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain


class ElasticJointTorqueSensor(Diagram):
    """What a link-side joint torque sensor measures behind an elastic drive:
    the torque of the spring-damper between rotor and link (scene.py's
    elastic drive model),

        tau_J = K (theta - q) + D (theta_d - q_d),

    theta the rotor's angle, q the link joint's. One MatrixGain (C++) on the
    plant's full state x: [diag(K) diag(D)] times the deflection map x ->
    [theta - q; theta_d - q_d].

    Input port: `state` (nx,), the plant's state. Output port: `joint_torque`
    (n,), N m. Direct feedthrough, no state.
    """

    def __init__(self, stiffness: np.ndarray, damping: np.ndarray,
                 deflection_map: np.ndarray):
        super().__init__()
        stiffness, damping = np.asarray(stiffness, float), np.asarray(damping, float)
        deflection_map = np.asarray(deflection_map, float)
        n = stiffness.size
        if damping.shape != (n,) or deflection_map.ndim != 2 \
                or deflection_map.shape[0] != 2 * n:
            raise ValueError(f"stiffness {stiffness.shape}, damping {damping.shape} and "
                             f"deflection_map {deflection_map.shape} do not match "
                             f"(n, n, (2 n, nx))")
        gain = np.hstack([np.diag(stiffness), np.diag(damping)]) @ deflection_map
        builder = DiagramBuilder()
        spring = builder.AddNamedSystem("spring_torque", MatrixGain(gain))
        builder.ExportInput(spring.get_input_port(), "state")
        builder.ExportOutput(spring.get_output_port(), "joint_torque")
        builder.BuildInto(self)
