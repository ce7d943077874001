"""ContactForceSensor against a resting body: the contact force equals m g."""

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from impact_drake.systems.contact_force_sensor import ContactForceSensor

BALL_ON_GROUND = """<?xml version="1.0"?>
<sdf version="1.9">
  <model name="scene">
    <link name="ground">
      <collision name="c"><pose>0 0 -0.05 0 0 0</pose>
        <geometry><box><size>1 1 0.1</size></box></geometry></collision>
    </link>
    <joint name="weld" type="fixed"><parent>world</parent><child>ground</child></joint>
    <link name="ball">
      <pose>0.1 0 0.06 0 0 0</pose>
      <inertial><mass>2.0</mass>
        <inertia><ixx>0.002</ixx><iyy>0.002</iyy><izz>0.002</izz></inertia></inertial>
      <collision name="c"><geometry><sphere><radius>0.05</radius></sphere></geometry></collision>
    </link>
  </model>
</sdf>
"""


def _resting_ball(tool_name):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=1e-3, discrete_contact_approximation="similar",
        contact_model="point"), builder)
    Parser(plant).AddModelsFromString(BALL_ON_GROUND, "sdf")
    plant.Finalize()
    sensor = builder.AddSystem(ContactForceSensor(plant, [plant.GetBodyByName(tool_name)]))
    builder.Connect(plant.get_contact_results_output_port(), sensor.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(1.0)
    context = sensor.GetMyContextFromRoot(simulator.get_context())
    return plant, sensor.get_output_port().Eval(context)


def test_force_on_a_resting_ball_is_its_weight():
    plant, force = _resting_ball("ball")
    weight = 2.0 * np.linalg.norm(plant.gravity_field().gravity_vector())
    np.testing.assert_allclose(force, [0.0, 0.0, weight], rtol=1e-3, atol=1e-3)


def test_sign_follows_the_tool_not_drakes_pair_order():
    # The same contact seen from the ground: the force on it points down.
    _, force_on_ball = _resting_ball("ball")
    _, force_on_ground = _resting_ball("ground")
    np.testing.assert_allclose(force_on_ground, -force_on_ball, rtol=1e-9)


def test_no_contact_is_zero_force():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    Parser(plant).AddModelsFromString(BALL_ON_GROUND.replace("0.1 0 0.06", "0.1 0 0.5"), "sdf")
    plant.Finalize()
    sensor = builder.AddSystem(ContactForceSensor(plant, [plant.GetBodyByName("ball")]))
    builder.Connect(plant.get_contact_results_output_port(), sensor.get_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    force = sensor.get_output_port().Eval(sensor.GetMyContextFromRoot(context))
    assert force == pytest.approx([0.0, 0.0, 0.0])
