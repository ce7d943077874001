"""JointTorqueSensor: tau_J = u - B qdd, by hand and on a one-joint pendulum."""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import RevoluteJoint, RotationalInertia, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from impact_drake.systems.joint_torque_sensor import JointTorqueSensor

MASS, LENGTH, GRAVITY = 1.0, 0.5, 9.81      # kg, m, m/s^2: m l^2 = 0.25 kg m^2
ROTOR_INERTIA, GEAR_RATIO = 1e-4, 50.0      # B = 50^2 * 1e-4 = 0.25 kg m^2
TIME_STEP = 1e-4


def test_output_is_actuation_minus_reflected_inertia_times_acceleration():
    sensor = JointTorqueSensor(np.array([0.0, 0.5, 2.0]))
    context = sensor.CreateDefaultContext()
    sensor.GetInputPort("actuation").FixValue(context, [1.0, 2.0, -3.0])
    sensor.GetInputPort("generalized_acceleration").FixValue(context, [7.0, 4.0, -1.0])
    # [1 - 0*7, 2 - 0.5*4, -3 - 2*(-1)]
    np.testing.assert_array_equal(
        sensor.GetOutputPort("joint_torque").Eval(context), [1.0, 0.0, -1.0])


@pytest.mark.parametrize("value, word", [
    ([0.1, -0.2], r"reflected_inertia\[1\] = -0.2"),
    ([np.nan], r"reflected_inertia\[0\] = nan"),
    ([np.inf, 0.0], r"reflected_inertia\[0\] = inf"),
    ([], "non-empty"), ([[0.1]], "non-empty")])
def test_bad_reflected_inertia_is_named(value, word):
    with pytest.raises(ValueError, match=word):
        JointTorqueSensor(np.array(value, dtype=float))


def _released_pendulum(approximation, rotor_inertia, actuation, duration=0.3):
    """A point mass on a revolute joint about +y, released from horizontal
    (q = 0: the mass on +x); returns (q, v, tau_J) after `duration`."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=TIME_STEP, discrete_contact_approximation=approximation), builder)
    link = plant.AddRigidBody("link", SpatialInertia.MakeFromCentralInertia(
        MASS, [LENGTH, 0.0, 0.0], RotationalInertia(0.0, 0.0, 0.0)))
    joint = plant.AddJoint(RevoluteJoint("pin", plant.world_frame(), link.body_frame(),
                                         [0.0, 1.0, 0.0]))
    motor = plant.AddJointActuator("motor", joint)
    motor.set_default_rotor_inertia(rotor_inertia)
    motor.set_default_gear_ratio(GEAR_RATIO)
    plant.Finalize()
    sensor = builder.AddSystem(JointTorqueSensor(np.array([GEAR_RATIO**2 * rotor_inertia])))
    builder.Connect(plant.get_net_actuation_output_port(), sensor.GetInputPort("actuation"))
    builder.Connect(plant.get_generalized_acceleration_output_port(),
                    sensor.GetInputPort("generalized_acceleration"))
    simulator = Simulator(builder.Build())
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.get_actuation_input_port().FixValue(plant_context, [actuation])
    simulator.AdvanceTo(duration)
    tau_J = sensor.GetOutputPort("joint_torque").Eval(
        sensor.GetMyContextFromRoot(simulator.get_context()))[0]
    return plant.GetPositions(plant_context)[0], plant.GetVelocities(plant_context)[0], tau_J


@pytest.mark.parametrize("approximation", ["sap", "similar", "lagged"])
@pytest.mark.parametrize("actuation", [0.0, 1.0])
def test_pendulum_link_torque_matches_hand_derivation(approximation, actuation):
    # Rotating by q about +y takes the mass to (l cos q, 0, -l sin q): the
    # potential is -m g l sin q, the gravity torque +m g l cos q, and the
    # plant's mass matrix is m l^2 + B, so
    #   qdd = (m g l cos q + u) / (m l^2 + B),   tau_J = u - B qdd.
    q, v, tau_J = _released_pendulum(approximation, ROTOR_INERTIA, actuation)
    assert q > 0.4   # it has swung well away from horizontal
    # The plant's output ports are sampled: they report the last step, taken
    # from q_prev = q - h v (the discrete step is v+ = v + h qdd(q), q+ = q + h v+).
    # At q itself the difference would be h v tan q ~ 1.4e-4 relative.
    q_prev = q - TIME_STEP * v
    B = GEAR_RATIO**2 * ROTOR_INERTIA
    qdd = (MASS * GRAVITY * LENGTH * np.cos(q_prev) + actuation) / (MASS * LENGTH**2 + B)
    assert tau_J == pytest.approx(actuation - B * qdd, rel=1e-9)
    assert actuation - tau_J > 1.5   # B qdd: the sensor does not just pass u through


def test_rigid_drive_link_torque_is_the_actuation():
    _, _, tau_J = _released_pendulum("similar", 0.0, 1.0)
    assert tau_J == 1.0
