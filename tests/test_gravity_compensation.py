"""GravityCompensation: with it the stiff PD holds the Panda still; without it
the arm sags by tau_g / K_p."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from impact_drake.diagram import MakeScenarioPlant
from impact_drake.systems.gravity_compensation import GravityCompensation


def _hold(scenario, compensate):
    builder = DiagramBuilder()
    scene = MakeScenarioPlant(scenario, builder)
    plant, robot = scene.plant, scene.robot
    q0 = np.asarray(scenario.initial_q)
    hold = builder.AddSystem(ConstantVectorSource(np.concatenate([q0, np.zeros(7)])))
    builder.Connect(hold.get_output_port(), plant.get_desired_state_input_port(robot))
    if compensate:
        gravity = builder.AddSystem(GravityCompensation(plant, robot))
        builder.Connect(plant.get_state_output_port(robot), gravity.get_input_port())
        builder.Connect(gravity.get_output_port(), plant.get_actuation_input_port(robot))
    else:
        zero = builder.AddSystem(ConstantVectorSource(np.zeros(7)))
        builder.Connect(zero.get_output_port(), plant.get_actuation_input_port(robot))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(plant_context, robot, q0)
    simulator.AdvanceTo(0.5)
    return np.abs(plant.GetPositions(plant_context, robot) - q0).max()


def test_compensated_arm_holds_its_pose(reference_scenario):
    compensated = _hold(reference_scenario, compensate=True)
    uncompensated = _hold(reference_scenario, compensate=False)
    assert compensated < 1e-4
    assert uncompensated > 10 * compensated


def test_output_cancels_the_gravity_generalized_force(reference_scenario):
    scene = MakeScenarioPlant(reference_scenario)
    plant, robot = scene.plant, scene.robot
    system = GravityCompensation(plant, robot)
    context = system.CreateDefaultContext()
    q = np.asarray(reference_scenario.initial_q)
    system.get_input_port().FixValue(context, np.concatenate([q, np.zeros(7)]))
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, robot, q)
    tau_g = plant.CalcGravityGeneralizedForces(plant_context)
    np.testing.assert_allclose(system.get_output_port().Eval(context), -tau_g, atol=1e-12)
    assert np.linalg.norm(tau_g) > 1.0
