"""Builds the simulation Diagram from a Scenario.

AddMultibodyPlant(config) -> ProcessModelDirectives -> wall contact
properties -> Finalize -> controller, gravity compensation, force sensor,
impact detector, loggers -> Meshcat (optional).
"""

import contextlib
import dataclasses

import numpy as np
from pydrake.geometry import (
    MeshcatVisualizer, MeshcatVisualizerParams, ProximityProperties, Role, RoleAssign)
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.multibody.parsing import LoadModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import DiscreteTimeIntegrator, LogVectorOutput

from impact_drake.paths import PACKAGE_XML
from impact_drake.robot import (
    RobotImpactModel, describe_limit_violations, joint_limit_violations)
from impact_drake.scenario import (
    ImpactAwareQpConfig, ReferenceControllerConfig, ScenarioError, resolve_model_path)
from impact_drake.systems.contact_force_sensor import ContactForceSensor
from impact_drake.systems.gravity_compensation import GravityCompensation
from impact_drake.systems.impact_aware_qp_controller import (
    QP_DEBUG_PORTS, ImpactAwareQpController)
from impact_drake.systems.impact_detector import ImpactDetector
from impact_drake.systems.impulse_polyhedron_builder import ImpulsePolyhedronBuilder
from impact_drake.systems.impulse_polyhedron_visualizer import ImpulsePolyhedronVisualizer
from impact_drake.systems.reference_controller import ToolVelocityReferenceController


@dataclasses.dataclass
class SimulationDiagram:
    """The built Diagram and the handles a caller needs to run and read it."""
    diagram: object
    plant: object
    scene_graph: object
    robot: object             # ModelInstanceIndex of the arm
    tool_frame: object        # the tool-tip Frame (contact point)
    impact_model: RobotImpactModel
    wall_normal_W: np.ndarray
    wall_point_W: np.ndarray
    controller: object
    detector: ImpactDetector
    loggers: dict             # name -> VectorLogSink
    visualizer: object = None
    polyhedron_builder: object = None


@contextlib.contextmanager
def _scenario_values(key):
    """Reports the ValueError of a system that checks the parameters it is
    built from (the scenario's `key` block) as a ScenarioError."""
    try:
        yield
    except ValueError as error:
        raise ScenarioError(f"'{key}': {error}") from None


def wall_pose(wall_config):
    """X_WWall from the scenario's wall block."""
    return RigidTransform(RollPitchYaw(np.radians(wall_config.rpy_deg)),
                          np.asarray(wall_config.translation, float))


def _load_directives(scenario):
    path = resolve_model_path(scenario.directives)
    try:
        directives = LoadModelDirectives(str(path))
    except RuntimeError as error:
        raise ScenarioError(f"directives '{scenario.directives}' is not a Drake model "
                            f"directives (*.dmd.yaml) file: {error}") from None
    wall_body = f"{scenario.wall_model}::{scenario.wall_model}"
    for directive in directives.directives:
        if directive.add_weld is not None and directive.add_weld.child == wall_body:
            directive.add_weld.X_PC = Transform(wall_pose(scenario.wall))
            return directives
    raise ScenarioError(f"directives '{scenario.directives}' have no weld of '{wall_body}'")


def _update_proximity_properties(plant, scene_graph, body, values):
    """Sets `values` ({name: value} in group "material") on every collision
    geometry of `body`, replacing what the model file had."""
    inspector = scene_graph.model_inspector()
    for geometry_id in plant.GetCollisionGeometriesForBody(body):
        props = ProximityProperties(inspector.GetProximityProperties(geometry_id))
        for name, value in values.items():
            if props.HasProperty("material", name):
                props.UpdateProperty("material", name, value)
            else:
                props.AddProperty("material", name, value)
        scene_graph.AssignRole(plant.get_source_id(), geometry_id, props, RoleAssign.kReplace)


def _apply_wall_contact(plant, scene_graph, wall_instance, tool_body, wall_config):
    """Gives the wall the scenario's friction, stiffness and dissipation.

    Drake combines the friction of two geometries as 2 mu1 mu2 / (mu1 + mu2),
    so the tool gets the same friction: the contact's friction is then exactly
    `wall.friction` (the papers' mu = 0.279 or 0.114).
    """
    friction = CoulombFriction(wall_config.friction, wall_config.friction)
    for body_index in plant.GetBodyIndices(wall_instance):
        _update_proximity_properties(plant, scene_graph, plant.get_body(body_index), {
            "coulomb_friction": friction,
            "point_contact_stiffness": wall_config.stiffness,
            "hunt_crossley_dissipation": wall_config.dissipation})
    _update_proximity_properties(plant, scene_graph, tool_body,
                                 {"coulomb_friction": friction})


def _add_meshcat(builder, plant, scene_graph, meshcat, config):
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat,
        MeshcatVisualizerParams(publish_period=config.publish_period, role=Role.kIllustration))
    if config.show_contact_forces:
        ContactVisualizer.AddToBuilder(
            builder, plant, meshcat,
            ContactVisualizerParams(publish_period=config.publish_period,
                                    newtons_per_meter=200.0, radius=0.004))
    meshcat.SetCameraPose(np.asarray(config.camera_position, float),
                          np.asarray(config.camera_target, float))
    return visualizer


def _add_polyhedron_builder(builder, scene, scenario):
    """The impulse polyhedron at the arm's state (QP paper eq. 12), with the QP
    controller's parameters when it is an ImpactAwareQpConfig, else the QP
    paper's (c_r in [0, 0.3], N_mu = 8, outer, W_crb, a = 3, dt = 18 ms) and
    the wall's friction."""
    parameters = {"friction": scenario.wall.friction}
    config = scenario.controller
    if isinstance(config, ImpactAwareQpConfig):
        parameters.update(
            restitution=config.restitution, num_generators=config.num_generators,
            approximation=config.approximation, inverse_inertia=config.inverse_inertia,
            peak_factor=config.peak_factor, impact_duration=config.impact_duration)
        if config.friction is not None:
            parameters["friction"] = config.friction
    with _scenario_values("controller"):
        polyhedron = builder.AddSystem(ImpulsePolyhedronBuilder(
            scene.plant, scene.robot, scene.impact_model, scene.wall_normal_W, **parameters))
    polyhedron.set_name("impulse_polyhedron_builder")
    builder.Connect(scene.plant.get_state_output_port(scene.robot),
                    polyhedron.GetInputPort("robot_state"))
    return polyhedron


def _add_polyhedron_visualizer(builder, polyhedron, sensor, meshcat, scenario):
    """Draws the polyhedron and the impulse integrated from the contact force."""
    impulse = builder.AddSystem(DiscreteTimeIntegrator(3, scenario.plant_config.time_step))
    impulse.set_name("measured_impulse")
    builder.Connect(sensor.get_output_port(), impulse.get_input_port())
    visualizer = builder.AddSystem(ImpulsePolyhedronVisualizer(
        meshcat, num_generators=polyhedron.parameters["num_generators"],
        publish_period=scenario.visualization.publish_period,
        meters_per_newton_second=scenario.visualization.polyhedron_scale))
    visualizer.set_name("impulse_polyhedron_visualizer")
    builder.Connect(polyhedron.GetOutputPort("impulse_polyhedron"),
                    visualizer.GetInputPort("impulse_polyhedron"))
    builder.Connect(impulse.get_output_port(), visualizer.GetInputPort("measured_impulse_W"))


@dataclasses.dataclass
class ScenarioPlant:
    """The finalized plant of a scenario and the names resolved in it."""
    plant: object
    scene_graph: object
    robot: object             # ModelInstanceIndex of the arm
    tool_body: object         # the contact body
    tool_frame: object        # the tool-tip Frame (contact point)
    impact_model: RobotImpactModel
    wall_normal_W: np.ndarray  # out of the wall, toward the robot
    wall_point_W: np.ndarray   # a point on the wall's contact face


def MakeScenarioPlant(scenario, builder=None):
    """Adds the scenario's plant and SceneGraph to `builder` (a new one if
    None), loads its directives, applies the wall block and finalizes."""
    builder = DiagramBuilder() if builder is None else builder
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    try:
        ProcessModelDirectives(_load_directives(scenario), plant, parser)
    except RuntimeError as error:
        message = str(error).removeprefix("error: ")
        raise ScenarioError(f"directives '{scenario.directives}': {message}") from None
    for name in (scenario.robot_model, scenario.wall_model):
        if not plant.HasModelInstanceNamed(name):
            raise ScenarioError(f"directives '{scenario.directives}' have no model '{name}'")
    robot = plant.GetModelInstanceByName(scenario.robot_model)
    wall = plant.GetModelInstanceByName(scenario.wall_model)
    for kind, name, has in (("body", scenario.contact_body, plant.HasBodyNamed),
                            ("frame", scenario.tool_tip_frame, plant.HasFrameNamed)):
        if not has(name):
            raise ScenarioError(f"the scene has no {kind} named '{name}'")
    tool_body = plant.GetBodyByName(scenario.contact_body)
    _apply_wall_contact(plant, scene_graph, wall, tool_body, scenario.wall)
    plant.Finalize()
    if plant.num_positions(robot) != len(scenario.initial_q):
        raise ScenarioError(f"'initial_q' has {len(scenario.initial_q)} entries; model "
                            f"'{scenario.robot_model}' has {plant.num_positions(robot)} joints")
    tool_frame = plant.GetFrameByName(scenario.tool_tip_frame)
    if tool_frame.body().index() != tool_body.index():
        raise ScenarioError(f"frame '{scenario.tool_tip_frame}' is not on body "
                            f"'{scenario.contact_body}'")
    impact_model = RobotImpactModel(
        plant, tool_body, tool_frame.GetFixedPoseInBodyFrame().translation(),
        model_instances=[robot, tool_body.model_instance()])
    X_WWall = wall_pose(scenario.wall)
    return ScenarioPlant(
        plant=plant, scene_graph=scene_graph, robot=robot, tool_body=tool_body,
        tool_frame=tool_frame, impact_model=impact_model,
        wall_normal_W=X_WWall.rotation().matrix()[:, 2].copy(),
        wall_point_W=X_WWall.translation().copy())


def MakeSimulationDiagram(scenario, meshcat=None):
    """Builds the Diagram of `scenario`; draws it in `meshcat` when given.
    Raises ScenarioError when `initial_q` is outside the joint limits."""
    builder = DiagramBuilder()
    scene = MakeScenarioPlant(scenario, builder)
    plant, scene_graph, robot = scene.plant, scene.scene_graph, scene.robot
    outside = joint_limit_violations(plant, robot, scenario.initial_q)
    if outside:
        raise ScenarioError(f"'initial_q' is outside the joint limits: "
                            f"{describe_limit_violations(outside)}")
    tool_body, tool_frame, normal_W = scene.tool_body, scene.tool_frame, scene.wall_normal_W

    gravity = builder.AddSystem(GravityCompensation(plant, robot))
    gravity.set_name("gravity_compensation")
    builder.Connect(plant.get_state_output_port(robot), gravity.get_input_port())
    builder.Connect(gravity.get_output_port(), plant.get_actuation_input_port(robot))

    sensor = builder.AddSystem(ContactForceSensor(plant, [tool_body]))
    sensor.set_name("contact_force_sensor")
    builder.Connect(plant.get_contact_results_output_port(), sensor.get_input_port())

    detector_config = scenario.impact_detector
    detector = builder.AddSystem(ImpactDetector(
        plant.num_actuated_dofs(robot), rules=detector_config.rules,
        force_threshold=detector_config.force_threshold,
        torque_threshold=detector_config.torque_threshold,
        torque_joints=detector_config.torque_joints))
    detector.set_name("impact_detector")
    builder.Connect(sensor.get_output_port(), detector.GetInputPort("contact_force_W"))
    builder.Connect(plant.get_net_actuation_output_port(robot),
                    detector.GetInputPort("joint_torque"))
    builder.Connect(gravity.get_output_port(), detector.GetInputPort("reference_torque"))
    polyhedron = _add_polyhedron_builder(builder, scene, scenario)

    controller_config = scenario.controller
    if isinstance(controller_config, ReferenceControllerConfig):
        direction = (controller_config.approach_direction_W
                     if controller_config.approach_direction_W is not None else -normal_W)
        controller = builder.AddSystem(ToolVelocityReferenceController(
            plant, robot, tool_frame, direction, scenario.initial_q, controller_config,
            retract_direction_W=normal_W))
    else:
        with _scenario_values("controller"):
            controller = builder.AddSystem(ImpactAwareQpController(
                plant, robot, scene.impact_model, tool_frame, normal_W,
                scene.wall_point_W + controller_config.expected_wall_offset * normal_W,
                scenario.initial_q, controller_config, scenario.wall.friction))
        builder.Connect(plant.get_state_output_port(robot),
                        controller.GetInputPort("robot_state"))
    controller.set_name("controller")
    builder.Connect(detector.GetOutputPort("impact_detected"),
                    controller.GetInputPort("impact_detected"))
    builder.Connect(controller.GetOutputPort("desired_state"),
                    plant.get_desired_state_input_port(robot))

    period = scenario.plant_config.time_step
    loggers = {
        "state": LogVectorOutput(plant.get_state_output_port(robot), builder, period),
        "contact_force_W": LogVectorOutput(sensor.get_output_port(), builder, period),
        "desired_state": LogVectorOutput(controller.GetOutputPort("desired_state"),
                                         builder, period),
        "impact_state": LogVectorOutput(detector.GetOutputPort("impact_state"),
                                        builder, period),
        "net_actuation": LogVectorOutput(plant.get_net_actuation_output_port(robot),
                                         builder, period),
    }
    if isinstance(controller_config, ImpactAwareQpConfig):
        for name in QP_DEBUG_PORTS:
            loggers[name] = LogVectorOutput(controller.GetOutputPort(name), builder,
                                            controller_config.control_period)
    for name, logger in loggers.items():
        logger.set_name(f"log_{name}")

    visualizer = None
    if meshcat is not None:
        visualizer = _add_meshcat(builder, plant, scene_graph, meshcat, scenario.visualization)
        if scenario.visualization.show_polyhedron:
            _add_polyhedron_visualizer(builder, polyhedron, sensor, meshcat, scenario)
    diagram = builder.Build()
    diagram.set_name("impact_drake")
    return SimulationDiagram(
        diagram=diagram, plant=plant, scene_graph=scene_graph, robot=robot,
        tool_frame=tool_frame, impact_model=scene.impact_model, wall_normal_W=normal_W,
        wall_point_W=scene.wall_point_W, controller=controller,
        detector=detector, loggers=loggers, visualizer=visualizer,
        polyhedron_builder=polyhedron)
