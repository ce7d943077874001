"""Wires the simulation Diagram of a Scenario around its Scene (scene.py).

Data flows one way: the simulated plant's state and contact results ->
sensors (contact force, link-side joint torque) -> the controller, which
knows only its own nominal model (scene.ControllerModel) -> the PD
actuators' desired state and the gravity feed-forward -> the plant.
"""

import dataclasses

import numpy as np
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    DiscreteTimeDelay, DiscreteTimeIntegrator)

from impact_drake.errors import ImpactDrakeError
from impact_drake.diagram_parts import AddCommandPath, AddLoggers, AddMeshcatVisualization
from impact_drake.franka_limits import JointCommandLimits
from impact_drake.impact.polyhedron import max_bounded_friction
from impact_drake.impact.polyhedron_parameters import PolyhedronParameters
from impact_drake.impact_point import CalcInverseInertia
from impact_drake.robot import describe_limit_violations, joint_limit_violations
from impact_drake.scenario import (
    ImpactAwareQpConfig, ReferenceControllerConfig, Scenario, ScenarioError,
    ResolvePolyhedronParameters)
from impact_drake.scene import MakeScene, Scene
from impact_drake.systems.contact_force_sensor import ContactForceSensor
from impact_drake.systems.impact_aware_qp_controller import (
    QP_DEBUG_PORTS, ImpactAwareQpController)
from impact_drake.systems.impact_detector import ImpactDetector
from impact_drake.systems.impulse_polyhedron_builder import ImpulsePolyhedronBuilder
from impact_drake.systems.impulse_polyhedron_visualizer import ImpulsePolyhedronVisualizer
from impact_drake.systems.elastic_joint_torque_sensor import ElasticJointTorqueSensor
from impact_drake.systems.joint_torque_sensor import JointTorqueSensor
from impact_drake.systems.measurement_noise import MeasurementNoise
from impact_drake.systems.reference_controller import ToolVelocityReferenceController

#: Loggers every diagram has (the controller may add its QP_DEBUG_PORTS).
BASE_LOGGERS = ("state", "contact_force_W", "desired_state", "impact_state",
                "net_actuation")


@dataclasses.dataclass
class SimulationDiagram:
    """The built Diagram and the handles a caller needs to run and read it."""
    diagram: object
    scene: Scene
    polyhedron_parameters: PolyhedronParameters
    controller: object
    detector: ImpactDetector
    loggers: dict             # name -> LoggedSignal (AddLoggers)
    rate_limiter: object = None   # the FrankaRateLimiter; None with franka_rate_limiter: false
    visualizer: object = None
    polyhedron_builder: object = None

    @property
    def plant(self):
        """The simulated plant."""
        return self.scene.plant

    @property
    def robot(self):
        return self.scene.robot

    @property
    def controller_model(self):
        return self.scene.controller_model


def _add_polyhedron_visualizer(builder, polyhedron, sensor, meshcat, scenario, parameters):
    """Draws the polyhedron and the impulse integrated from the contact force."""
    impulse = builder.AddSystem(DiscreteTimeIntegrator(3, scenario.plant_config.time_step))
    impulse.set_name("measured_impulse")
    builder.Connect(sensor.get_output_port(), impulse.get_input_port())
    visualizer = builder.AddSystem(ImpulsePolyhedronVisualizer(
        meshcat, num_generators=parameters.num_generators,
        publish_period=scenario.visualization.publish_period,
        meters_per_newton_second=scenario.visualization.polyhedron_scale))
    visualizer.set_name("impulse_polyhedron_visualizer")
    builder.Connect(polyhedron.GetOutputPort("impulse_polyhedron"),
                    visualizer.GetInputPort("impulse_polyhedron"))
    builder.Connect(impulse.get_output_port(), visualizer.GetInputPort("measured_impulse_W"))


#: MeasurementNoise streams of the fault injection (independent noises).
JOINT_VELOCITY_NOISE_STREAM, FORCE_NOISE_STREAM = 0, 1


def _measured(builder, port, std, period, seed, stream, name):
    """`port`, or `port` through a MeasurementNoise of `std` per entry when
    any std is > 0 (the fault injection's sensor noise)."""
    if not np.any(np.asarray(std) > 0):
        return port
    noise = builder.AddSystem(MeasurementNoise(std, period, seed, stream))
    noise.set_name(name)
    builder.Connect(port, noise.get_input_port())
    return noise.get_output_port()


def _detection_signal(builder, detector, scenario):
    """The detector's `impact_detected`, delayed by `faults.detection_delay`
    (a DiscreteTimeDelay at the plant's time step) when that is > 0."""
    port = detector.GetOutputPort("impact_detected")
    delay = scenario.faults.detection_delay
    if delay <= 0:
        return port
    period = scenario.plant_config.time_step
    steps = int(round(delay / period))
    if steps < 1 or abs(steps * period - delay) > 1e-9:
        raise ScenarioError(f"'faults.detection_delay' ({delay} s) must be a whole number of "
                            f"plant time steps ({period} s)")
    delayed = builder.AddSystem(DiscreteTimeDelay(period, steps, 1))
    delayed.set_name("detection_delay")
    builder.Connect(port, delayed.get_input_port())
    return delayed.get_output_port()


def _add_controller(builder, scene, scenario, parameters):
    """The scenario's controller, on the controller model, reading the
    simulated plant's measured state (with `faults.joint_velocity_noise_std`
    on the joint velocities). It believes the wall where the nominal scene
    has it, shifted by `expected_wall_offset`: `faults.wall_shift` moves the
    simulated wall only."""
    config, model, normal_W = scenario.controller, scene.controller_model, scene.wall_normal_W
    if isinstance(config, ReferenceControllerConfig):
        direction = (config.approach_direction_W
                     if config.approach_direction_W is not None else -normal_W)
        controller = builder.AddSystem(ToolVelocityReferenceController(
            model.plant, model.robot, model.tool_frame, direction, scenario.initial_q, config,
            retract_direction_W=normal_W))
    else:
        believed_offset = config.expected_wall_offset - scenario.faults.wall_shift
        try:  # the controller checks its config and the impact math its posture
            controller = builder.AddSystem(ImpactAwareQpController(
                model, normal_W, scene.wall_point_W + believed_offset * normal_W,
                scenario.initial_q, config, parameters,
                JointCommandLimits.Panda() if scenario.franka_rate_limiter else None))
        except ImpactDrakeError as error:  # a code bug keeps its traceback
            raise ScenarioError(f"'controller': {error}") from None
        faults, n = scenario.faults, len(scenario.initial_q)
        state = _measured(builder, scene.plant.get_state_output_port(scene.robot),
                          [0.0] * n + [faults.joint_velocity_noise_std] * n,
                          config.control_period, faults.noise_seed,
                          JOINT_VELOCITY_NOISE_STREAM, "joint_velocity_noise")
        builder.Connect(state, controller.GetInputPort("robot_state"))
    controller.set_name("controller")
    return controller


def _add_joint_torque_sensor(builder, scene):
    """The link-side joint torque sensor of the scene's drive model: u - B qdd
    for a rigid drive, the spring torque for an elastic one."""
    plant = scene.plant
    if scene.elastic is None:
        sensor = builder.AddSystem(JointTorqueSensor(scene.reflected_inertia))
        builder.Connect(plant.get_net_actuation_output_port(scene.robot),
                        sensor.GetInputPort("actuation"))
        builder.Connect(plant.get_generalized_acceleration_output_port(scene.robot),
                        sensor.GetInputPort("generalized_acceleration"))
    else:
        elastic = scene.elastic
        sensor = builder.AddSystem(ElasticJointTorqueSensor(
            elastic.stiffness, elastic.damping, elastic.deflection_map))
        builder.Connect(plant.get_state_output_port(), sensor.GetInputPort("state"))
    sensor.set_name("joint_torque_sensor")
    return sensor


def _require_bounded_polyhedron(scenario, scene, parameters):
    """ScenarioError naming the friction key when the impact-aware QP's
    polyhedron (eq. 12) is unbounded at initial_q for its friction: a cone
    generator then never reaches the planes of restitution (n^T W k <= 0, W
    the controller model's), so the aware rows cannot be written and the QP
    would only fall back to rest (impact/polyhedron.max_bounded_friction)."""
    config = scenario.controller
    if not (isinstance(config, ImpactAwareQpConfig) and config.impact_aware):
        return
    kinematics = scene.controller_model.impact_model.Calc(
        np.asarray(scenario.initial_q, float), np.zeros(len(scenario.initial_q)))
    limit = max_bounded_friction(CalcInverseInertia(kinematics, parameters.inverse_inertia),
                                 scene.wall_normal_W, parameters.num_generators,
                                 parameters.approximation)
    if parameters.friction >= limit:
        key = "wall.friction" if config.friction is None else "controller.friction"
        raise ScenarioError(
            f"'{key}' {parameters.friction:g} makes the impulse polyhedron unbounded at "
            f"initial_q: above {limit:.3g} a friction cone generator never reaches the "
            f"planes of restitution for the controller model's W "
            f"({parameters.inverse_inertia}, {parameters.num_generators} generators, "
            f"{parameters.approximation})")


def _add_impact_detector(builder, scene, scenario, sensor, torque_sensor, gravity, controller):
    """The ImpactDetector on the measured contact force (with the scenario's
    force noise) and joint torques, its reference torque and its detection
    into the controller."""
    detector_config = scenario.impact_detector
    detector = builder.AddSystem(ImpactDetector(
        scene.plant.num_actuated_dofs(scene.drives), rules=detector_config.rules,
        force_threshold=detector_config.force_threshold,
        torque_threshold=detector_config.torque_threshold,
        torque_joints=detector_config.torque_joints))
    detector.set_name("impact_detector")
    faults = scenario.faults
    measured_force = _measured(builder, sensor.get_output_port(), [faults.force_noise_std] * 3,
                               scenario.plant_config.time_step, faults.noise_seed,
                               FORCE_NOISE_STREAM, "force_noise")
    builder.Connect(measured_force, detector.GetInputPort("contact_force_W"))
    builder.Connect(torque_sensor.GetOutputPort("joint_torque"),
                    detector.GetInputPort("joint_torque"))
    # tau_ref: the QP's expected torque M q_ddot + h, else the gravity feed-forward.
    reference_torque = (controller.GetOutputPort("expected_torque")
                        if isinstance(scenario.controller, ImpactAwareQpConfig)
                        else gravity.get_output_port_generalized_force())
    builder.Connect(reference_torque, detector.GetInputPort("reference_torque"))
    builder.Connect(_detection_signal(builder, detector, scenario),
                    controller.GetInputPort("impact_detected"))
    return detector


def MakeSimulationDiagram(scenario: Scenario, meshcat=None) -> SimulationDiagram:
    """Builds the Diagram of `scenario`; draws it in `meshcat` when given.
    Raises ScenarioError when `initial_q` is outside the joint limits."""
    builder = DiagramBuilder()
    scene = MakeScene(scenario, builder)
    plant, robot, model = scene.plant, scene.robot, scene.controller_model
    outside = joint_limit_violations(plant, robot, scenario.initial_q)
    if outside:
        raise ScenarioError(f"'initial_q' is outside the joint limits: "
                            f"{describe_limit_violations(outside)}")
    parameters = ResolvePolyhedronParameters(scenario)
    _require_bounded_polyhedron(scenario, scene, parameters)

    # Gravity feed-forward under the joint PD, on the controller's model (C++).
    gravity = builder.AddSystem(InverseDynamics(
        model.plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    gravity.set_name("gravity_compensation")
    builder.Connect(plant.get_state_output_port(robot), gravity.get_input_port_estimated_state())
    builder.Connect(gravity.get_output_port_generalized_force(),
                    plant.get_actuation_input_port(scene.drives))

    sensor = builder.AddSystem(ContactForceSensor(plant, [scene.tool_body]))
    sensor.set_name("contact_force_sensor")
    builder.Connect(plant.get_contact_results_output_port(), sensor.get_input_port())
    torque_sensor = _add_joint_torque_sensor(builder, scene)

    controller = _add_controller(builder, scene, scenario, parameters)
    limiter, desired_state = AddCommandPath(
        builder, controller.GetOutputPort("desired_state"),
        plant.get_desired_state_input_port(scene.drives), scenario.initial_q,
        scenario.franka_rate_limiter, scenario.controller.control_period,
        "controller.control_period")
    if limiter is not None:
        limiter.set_name("franka_rate_limiter")
    detector = _add_impact_detector(builder, scene, scenario, sensor, torque_sensor, gravity,
                                    controller)

    polyhedron = builder.AddSystem(
        ImpulsePolyhedronBuilder(model, scene.wall_normal_W, parameters))
    polyhedron.set_name("impulse_polyhedron_builder")
    builder.Connect(plant.get_state_output_port(robot), polyhedron.GetInputPort("robot_state"))

    period = scenario.plant_config.time_step
    sources = {
        "state": plant.get_state_output_port(robot),
        "contact_force_W": sensor.get_output_port(),
        "desired_state": desired_state,
        "impact_state": detector.GetOutputPort("impact_state"),
        "net_actuation": plant.get_net_actuation_output_port(scene.drives),
    }
    qp_ports = QP_DEBUG_PORTS if isinstance(scenario.controller, ImpactAwareQpConfig) else ()
    loggers = AddLoggers(builder, sources, period, controller, qp_ports,
                         scenario.controller.control_period)

    visualizer = None
    if meshcat is not None:
        visualizer = AddMeshcatVisualization(builder, scene, meshcat, scenario.visualization)
        if scenario.visualization.show_polyhedron:
            _add_polyhedron_visualizer(builder, polyhedron, sensor, meshcat, scenario,
                                       parameters)
    diagram = builder.Build()
    diagram.set_name("impact_drake")
    return SimulationDiagram(
        diagram=diagram, scene=scene, polyhedron_parameters=parameters,
        controller=controller, detector=detector, loggers=loggers, rate_limiter=limiter,
        visualizer=visualizer, polyhedron_builder=polyhedron)
