"""Wires the dual-arm Diagram around the DualArmScene: per palm a contact
force sensor (the HRP-4's wrist F/T sensors), a 20 N force detector
(ImpactDetector) and an impulse polyhedron; one DualArmQpController for both
arms; the gravity feed-forward on the controller model (C++)."""

import dataclasses

import numpy as np
from pydrake.geometry import Rgba
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    Demultiplexer, DiscreteTimeIntegrator, MatrixGain, Multiplexer)

from impact_drake.diagram_parts import AddCommandPath, AddLoggers, AddMeshcatVisualization
from impact_drake.dual_arm.scenario import DualArmScenario, ResolveDualArmPolyhedronParameters
from impact_drake.dual_arm.scene import DualArmScene, MakeDualArmScene
from impact_drake.errors import ImpactDrakeError
from impact_drake.franka_limits import JointCommandLimits
from impact_drake.robot import describe_limit_violations, joint_limit_violations
from impact_drake.scenario import ScenarioError
from impact_drake.systems.contact_force_sensor import ContactForceSensor
from impact_drake.systems.dual_arm_qp_controller import (
    DUAL_ARM_DEBUG_PORTS, DualArmQpController)
from impact_drake.systems.impact_detector import ImpactDetector
from impact_drake.systems.impulse_polyhedron_builder import ImpulsePolyhedronBuilder
from impact_drake.systems.impulse_polyhedron_visualizer import ImpulsePolyhedronVisualizer


@dataclasses.dataclass
class DualArmDiagram:
    diagram: object
    scene: DualArmScene
    polyhedron_parameters: object
    controller: DualArmQpController
    detectors: list
    polyhedron_builders: list
    loggers: dict             # name -> LoggedSignal (diagram_parts.AddLoggers)
    rate_limiters: list = dataclasses.field(default_factory=list)  # per arm, when on
    visualizer: object = None

    @property
    def plant(self):
        return self.scene.plant


def _state_permutation():
    """P with [q_l; q_r; v_l; v_r] = P [q_l; v_l; q_r; v_r] (7 joints per arm)."""
    order = np.r_[0:7, 14:21, 7:14, 21:28]
    return np.eye(28)[order]


def _add_controller_state(builder, scene):
    """The controller plant's state from the two arms' measured states (C++:
    a Multiplexer and the _state_permutation's MatrixGain); its output port."""
    mux = builder.AddSystem(Multiplexer([14, 14]))
    for i, arm in enumerate(scene.arms):
        builder.Connect(scene.plant.get_state_output_port(arm.robot), mux.get_input_port(i))
    permute = builder.AddSystem(MatrixGain(_state_permutation()))
    permute.set_name("controller_state")
    builder.Connect(mux.get_output_port(), permute.get_input_port())
    return permute.get_output_port()


def _add_polyhedron_visualizers(builder, scene, sensors, builders, meshcat, scenario,
                                parameters):
    """Per arm, its impulse polyhedron and measured impulse (the contact force
    integrated at the plant's step) drawn in Meshcat."""
    period = scenario.plant_config.time_step
    for arm, sensor, polyhedron in zip(scene.arms, sensors, builders):
        impulse = builder.AddSystem(DiscreteTimeIntegrator(3, period))
        impulse.set_name(f"{arm.name}_measured_impulse")
        builder.Connect(sensor.get_output_port(), impulse.get_input_port())
        drawing = builder.AddSystem(ImpulsePolyhedronVisualizer(
            meshcat, num_generators=parameters.num_generators,
            publish_period=scenario.visualization.publish_period,
            meters_per_newton_second=scenario.visualization.polyhedron_scale,
            prefix=f"{arm.name}_impulse_polyhedron",
            rgba=Rgba(0.15, 0.75, 0.3, 0.35)))
        drawing.set_name(f"{arm.name}_impulse_polyhedron_visualizer")
        builder.Connect(polyhedron.GetOutputPort("impulse_polyhedron"),
                        drawing.GetInputPort("impulse_polyhedron"))
        builder.Connect(impulse.get_output_port(), drawing.GetInputPort("measured_impulse_W"))


def MakeDualArmDiagram(scenario: DualArmScenario, meshcat=None) -> DualArmDiagram:
    builder = DiagramBuilder()
    scene = MakeDualArmScene(scenario, builder)
    plant, model = scene.plant, scene.controller_model
    for arm in scene.arms:
        outside = joint_limit_violations(plant, arm.robot, scenario.initial_q)
        if outside:
            raise ScenarioError(f"'initial_q' is outside the joint limits: "
                                f"{describe_limit_violations(outside)}")
    parameters = ResolveDualArmPolyhedronParameters(scenario)
    state = _add_controller_state(builder, scene)

    gravity = builder.AddSystem(InverseDynamics(
        model.plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    gravity.set_name("gravity_compensation")
    builder.Connect(state, gravity.get_input_port_estimated_state())
    split = builder.AddSystem(Demultiplexer([7, 7]))
    builder.Connect(gravity.get_output_port_generalized_force(), split.get_input_port())

    config = scenario.dual_arm
    try:
        controller = builder.AddSystem(DualArmQpController(
            model, scenario.expected_box_center, scenario.expected_box_width,
            scenario.initial_q, config, scenario.grasp, parameters,
            JointCommandLimits.Panda(2) if scenario.franka_rate_limiter else None))
    except ImpactDrakeError as error:  # a code bug keeps its traceback
        raise ScenarioError(f"'dual_arm': {error}") from None
    controller.set_name("dual_arm_controller")
    builder.Connect(state, controller.GetInputPort("robot_state"))
    normals = controller.program.normals_W

    detectors, builders, sensors, limiters = [], [], [], []
    for i, arm in enumerate(scene.arms):
        builder.Connect(split.get_output_port(i), plant.get_actuation_input_port(arm.robot))
        limiter, _ = AddCommandPath(
            builder, controller.GetOutputPort(f"{arm.name}_desired_state"),
            plant.get_desired_state_input_port(arm.robot), scenario.initial_q,
            scenario.franka_rate_limiter, config.control_period, "dual_arm.control_period")
        if limiter is not None:
            limiter.set_name(f"{arm.name}_franka_rate_limiter")
            limiters.append(limiter)
        sensor = builder.AddSystem(ContactForceSensor(plant, [arm.palm_body]))
        sensor.set_name(f"{arm.name}_contact_force_sensor")
        builder.Connect(plant.get_contact_results_output_port(), sensor.get_input_port())
        builder.Connect(sensor.get_output_port(),
                        controller.GetInputPort(f"{arm.name}_contact_force_W"))
        detector = builder.AddSystem(ImpactDetector(
            7, rules=["force"], force_threshold=scenario.force_threshold))
        detector.set_name(f"{arm.name}_impact_detector")
        builder.Connect(sensor.get_output_port(), detector.GetInputPort("contact_force_W"))
        builder.Connect(detector.GetOutputPort("impact_detected"),
                        controller.GetInputPort(f"{arm.name}_impact_detected"))
        polyhedron = builder.AddSystem(
            ImpulsePolyhedronBuilder(model.arms[i], normals[i], parameters))
        polyhedron.set_name(f"{arm.name}_impulse_polyhedron_builder")
        builder.Connect(state, polyhedron.GetInputPort("robot_state"))
        detectors.append(detector)
        builders.append(polyhedron)
        sensors.append(sensor)

    period = scenario.plant_config.time_step
    sources = {"plant_state": plant.get_state_output_port()}
    for arm, sensor, detector in zip(scene.arms, sensors, detectors):
        sources[f"{arm.name}_contact_force_W"] = sensor.get_output_port()
        sources[f"{arm.name}_impact_state"] = detector.GetOutputPort("impact_state")
    loggers = AddLoggers(builder, sources, period, controller,
                         DUAL_ARM_DEBUG_PORTS + ("grasp_times",), config.control_period)

    visualizer = None
    if meshcat is not None:
        visualizer = AddMeshcatVisualization(builder, scene, meshcat, scenario.visualization)
        if scenario.visualization.show_polyhedron:
            _add_polyhedron_visualizers(builder, scene, sensors, builders, meshcat, scenario,
                                        parameters)
    diagram = builder.Build()
    diagram.set_name("impact_drake_dual_arm")
    return DualArmDiagram(diagram=diagram, scene=scene, polyhedron_parameters=parameters,
                          controller=controller, detectors=detectors,
                          polyhedron_builders=builders, loggers=loggers,
                          rate_limiters=limiters, visualizer=visualizer)
