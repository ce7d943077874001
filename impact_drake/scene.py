"""The two plants of a scenario: the simulated robot and the controller's model.

`MakeScene(scenario, builder)` adds the simulated plant (the scenario's
directives, its drive model and the wall's contact parameters) to a
DiagramBuilder, and builds the controller's own nominal plant beside it:

- the simulated plant is the testbed's "truth": Gaz et al.'s link inertials
  plus, by default, the drives' reflected inertia (models/panda_arm.urdf), or
  elastic joints (`plant_drive_model: elastic`, elastic_drives.py);
- the controller model is a second MultibodyPlant, never simulated, made from
  its own directives (`CONTROLLER_MODELS`). Every model-based part of the
  controller (impact model, polyhedron, QP, gravity compensation, the torque
  rule's reference) reads it and nothing else, as a real controller knows only
  its model of the robot.

Both plants hold the same arm (same joints, in the same order) and the same
tool, so a state of one is a state of the other.
"""

import dataclasses
import re
from pathlib import Path

import numpy as np
from pydrake.common.schema import Transform
from pydrake.geometry import ProximityProperties, RoleAssign
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import (
    Frame, JointActuatorIndex, ModelInstanceIndex, RigidBody)
from pydrake.systems.framework import DiagramBuilder

from impact_drake.directives import ProcessDirectives
from impact_drake.elastic_drives import (
    AddElasticDrives, ElasticDrives, joint_springs, RestElasticDrives)
from impact_drake.paths import PACKAGE_NAME
from impact_drake.robot import RobotImpactModel, reflected_inertia
from impact_drake.scenario import (
    ElasticDrive, PlantDrive, ResolvePlantDrive, RigidDrive, Scenario, ScenarioError)


@dataclasses.dataclass(frozen=True)
class ControllerModelSpec:
    """A nominal model the controller can use: its directives and whether it
    keeps the drive inertia the URDF declares."""
    directives: str
    drive_inertia: bool
    description: str


#: The controller models (`controller_model`).
CONTROLLER_MODELS = {
    "gaz": ControllerModelSpec(
        f"package://{PACKAGE_NAME}/panda_controller.dmd.yaml", False,
        "Gaz et al. (RA-L 2019) identified link inertials, no drive inertia: the papers' "
        "rigid-body model with today's published inertials"),
    "gaz_reflected": ControllerModelSpec(
        f"package://{PACKAGE_NAME}/panda_controller.dmd.yaml", True,
        "Gaz et al. link inertials plus the FR3 reflected drive inertia: a controller "
        "that knows its motors"),
    "cad": ControllerModelSpec(
        f"package://{PACKAGE_NAME}/panda_cad_controller.dmd.yaml", False,
        "the CAD-like inertials of the pre-2022 mc_panda model the papers used, no "
        "drive inertia"),
}


def RemoveDriveInertia(plant, model_instance):
    """Zeroes the rotor inertia of `model_instance`'s actuators. Before Finalize,
    GetJointActuatorIndices(model_instance) is empty: filter all actuators."""
    for index in range(plant.num_actuators()):
        actuator = plant.get_mutable_joint_actuator(JointActuatorIndex(index))
        if actuator.model_instance() == model_instance:
            actuator.set_default_rotor_inertia(0.0)


def _shift_wall_weld(wall_model: str, shift: float):
    """A directives edit (see ProcessDirectives) that moves the weld of
    `wall_model` by `shift` metres along the wall frame's +z (its normal,
    toward the robot): the `faults.wall_shift` of a scenario."""
    def edit(directives, parser, directory):
        welds = [d.add_weld for d in directives.directives
                 if d.add_weld is not None and d.add_weld.child.startswith(f"{wall_model}::")]
        if len(welds) != 1:
            raise ScenarioError(f"'faults.wall_shift' needs exactly one weld of model "
                                f"'{wall_model}' in the directives, found {len(welds)}")
        weld = welds[0]
        X_PC = (RigidTransform() if weld.X_PC is None
                else weld.X_PC.GetDeterministicValue())
        weld.X_PC = Transform(RigidTransform(
            X_PC.rotation(), X_PC.translation() + shift * X_PC.rotation().matrix()[:, 2]))
    return edit


#: Inertial values in model files: URDF attributes (<mass value=...>,
#: <inertia ixx=... .../>) and SDF elements (<mass>, <ixx>, ...).
_URDF_MASS = re.compile(r'(<mass\s+value=")([^"]+)(")')
_URDF_INERTIA = re.compile(r"<inertia\b[^>]*>")
_URDF_INERTIA_ENTRY = re.compile(r'(\bi(?:xx|xy|xz|yy|yz|zz)=")([^"]+)(")')
_SDF_INERTIAL = re.compile(r"(<(mass|ixx|ixy|ixz|iyy|iyz|izz)>)([^<]+)(</\2>)")


def scale_inertials(text: str, scale: float) -> str:
    """`text` (a URDF or SDF model) with every link's mass and rotational
    inertia multiplied by `scale` (the centres of mass unchanged): the
    spatial inertia scale * M_BBo_B."""
    def times(value: str) -> str:
        return repr(float(value) * scale)

    def attribute(match):  # prefix, value, suffix
        return match.group(1) + times(match.group(2)) + match.group(3)

    text = _URDF_MASS.sub(attribute, text)
    text = _URDF_INERTIA.sub(lambda tag: _URDF_INERTIA_ENTRY.sub(attribute, tag.group(0)), text)
    return _SDF_INERTIAL.sub(
        lambda m: m.group(1) + times(m.group(3)) + m.group(4), text)


def _scale_model_inertials(scale: float):
    """A directives edit (see ProcessDirectives) that loads every model of
    the directives with its link masses and inertias times `scale`: the
    `faults.controller_mass_scale` of the controller model."""
    def edit(directives, parser, directory):
        for index, directive in enumerate(directives.directives):
            if directive.add_model is None:
                continue
            source = Path(parser.package_map().ResolveUrl(directive.add_model.file))
            scaled = directory / f"{index}_{source.name}"
            scaled.write_text(scale_inertials(source.read_text(), scale))
            directive.add_model.file = f"file://{scaled}"
    return edit


def _require_names(plant, scenario, directives_url, models):
    for name in models:
        if not plant.HasModelInstanceNamed(name):
            raise ScenarioError(f"directives '{directives_url}' have no model '{name}'")
    for kind, name, has in (("body", scenario.contact_body, plant.HasBodyNamed),
                            ("frame", scenario.tool_tip_frame, plant.HasFrameNamed)):
        if not has(name):
            raise ScenarioError(f"directives '{directives_url}' have no {kind} named '{name}'")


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


@dataclasses.dataclass(frozen=True)
class ControllerModel:
    """The controller's nominal plant (finalized, never simulated) and what
    the controller reads from it."""
    name: str
    plant: MultibodyPlant
    robot: ModelInstanceIndex
    tool_frame: Frame
    impact_model: RobotImpactModel
    reflected_inertia: np.ndarray   # kg m^2 per joint that the model includes


#: The controller models built in this process, by what they are built from
#: (see MakeControllerModel), the most recently used last; at most
#: MAX_BUILT_CONTROLLER_MODELS (a fault campaign's mass scales each build one).
_BUILT_CONTROLLER_MODELS: dict[tuple, ControllerModel] = {}
MAX_BUILT_CONTROLLER_MODELS = 8


def MakeControllerModel(scenario: Scenario, name: str = None) -> ControllerModel:
    """The controller model `name` (default: the scenario's `controller_model`).

    Built once per process for each (name, controller mass scale, robot model,
    tool-tip frame, contact body), the only scenario values it depends on (the
    MAX_BUILT_CONTROLLER_MODELS most recently used are kept), and shared
    afterwards: the plant is finalized and never simulated, and every
    system that reads it keeps its own plant context. (Parsing its SDF tool is
    most of the cost: about 60 ms a model.)"""
    name = scenario.controller_model if name is None else name
    if name not in CONTROLLER_MODELS:
        raise ScenarioError(f"'controller_model' must be one of {list(CONTROLLER_MODELS)}, "
                            f"got '{name}'")
    key = (name, scenario.faults.controller_mass_scale, scenario.robot_model,
           scenario.tool_tip_frame, scenario.contact_body)
    model = _BUILT_CONTROLLER_MODELS.pop(key, None)
    if model is None:
        model = _build_controller_model(scenario, name)
        while len(_BUILT_CONTROLLER_MODELS) >= MAX_BUILT_CONTROLLER_MODELS:
            del _BUILT_CONTROLLER_MODELS[next(iter(_BUILT_CONTROLLER_MODELS))]
    _BUILT_CONTROLLER_MODELS[key] = model  # the most recently used, last
    return model


def _build_controller_model(scenario, name):
    spec = CONTROLLER_MODELS[name]
    plant = MultibodyPlant(time_step=0.0)
    mass_scale = scenario.faults.controller_mass_scale
    ProcessDirectives(plant, spec.directives,
                        _scale_model_inertials(mass_scale) if mass_scale != 1.0 else None)
    _require_names(plant, scenario, spec.directives, [scenario.robot_model])
    robot = plant.GetModelInstanceByName(scenario.robot_model)
    if not spec.drive_inertia:
        RemoveDriveInertia(plant, robot)
    plant.Finalize()
    tool_frame = plant.GetFrameByName(scenario.tool_tip_frame)
    tool_body = plant.GetBodyByName(scenario.contact_body)
    impact_model = RobotImpactModel(
        plant, tool_body, tool_frame.GetFixedPoseInBodyFrame().translation(),
        model_instances=[robot, tool_body.model_instance()])
    return ControllerModel(name=name, plant=plant, robot=robot, tool_frame=tool_frame,
                           impact_model=impact_model,
                           reflected_inertia=reflected_inertia(plant, robot))


@dataclasses.dataclass(frozen=True)
class Scene:
    """The simulated plant of a scenario, the names resolved in it, and the
    controller's own model."""
    plant: MultibodyPlant
    scene_graph: object
    robot: ModelInstanceIndex        # the arm in the simulated plant
    tool_body: RigidBody             # the contact body
    tool_frame: Frame                # the tool-tip frame (contact point)
    wall_normal_W: np.ndarray        # out of the wall, toward the robot
    wall_point_W: np.ndarray         # a point on the simulated wall's contact face
    drive: PlantDrive                # the simulated plant's (scenario/variants.py)
    reflected_inertia: np.ndarray    # of the simulated plant, kg m^2 per joint
    controller_model: ControllerModel
    # The instance whose actuators the joint PD and the feed-forward drive: the
    # robot, or with elastic joints its rotors (then `elastic` describes them).
    drives: ModelInstanceIndex
    elastic: ElasticDrives | None = None

    @property
    def drive_model(self) -> str:
        """The drive's `plant_drive_model` name (the summaries' value)."""
        return self.drive.name


def MakeScene(scenario: Scenario, builder: DiagramBuilder = None) -> Scene:
    """Adds the scenario's simulated plant and SceneGraph to `builder` (a new
    one if None): directives, drive model, wall contact, Finalize; and builds
    the controller model beside it. The wall's pose is the directives' weld.
    `scenario` is a validated one (ValidateScenario checks the model names)."""
    builder = DiagramBuilder() if builder is None else builder
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    shift = scenario.faults.wall_shift
    ProcessDirectives(plant, scenario.directives,
                        _shift_wall_weld(scenario.wall_model, shift) if shift != 0.0 else None)
    _require_names(plant, scenario, scenario.directives,
                   [scenario.robot_model, scenario.wall_model])
    robot = plant.GetModelInstanceByName(scenario.robot_model)
    wall = plant.GetModelInstanceByName(scenario.wall_model)
    tool_body = plant.GetBodyByName(scenario.contact_body)
    drive = ResolvePlantDrive(scenario)
    if isinstance(drive, RigidDrive):
        RemoveDriveInertia(plant, robot)
    springs = joint_springs(drive, scenario) if isinstance(drive, ElasticDrive) else None
    drives, elastic = robot, None
    if springs is not None:
        drives, pairs = AddElasticDrives(plant, robot, *springs)
    _apply_wall_contact(plant, scene_graph, wall, tool_body, scenario.wall)
    plant.Finalize()
    if plant.num_positions(robot) != len(scenario.initial_q):
        raise ScenarioError(f"'initial_q' has {len(scenario.initial_q)} entries; model "
                            f"'{scenario.robot_model}' has {plant.num_positions(robot)} joints")
    if springs is not None:
        elastic = RestElasticDrives(plant, robot, drives, pairs, *springs, scenario)
    tool_frame = plant.GetFrameByName(scenario.tool_tip_frame)
    if tool_frame.body().index() != tool_body.index():
        raise ScenarioError(f"frame '{scenario.tool_tip_frame}' is not on body "
                            f"'{scenario.contact_body}'")
    wall_body = plant.GetBodyByName(scenario.wall_model, wall)
    X_WWall = plant.EvalBodyPoseInWorld(plant.CreateDefaultContext(), wall_body)
    controller_model = MakeControllerModel(scenario)
    if controller_model.plant.num_positions() != plant.num_positions(robot):
        raise ScenarioError(f"controller model '{controller_model.name}' has "
                            f"{controller_model.plant.num_positions()} joints; the simulated "
                            f"arm has {plant.num_positions(robot)}")
    return Scene(
        plant=plant, scene_graph=scene_graph, robot=robot, tool_body=tool_body,
        tool_frame=tool_frame, wall_normal_W=X_WWall.rotation().matrix()[:, 2].copy(),
        wall_point_W=X_WWall.translation().copy(), drive=drive,
        reflected_inertia=reflected_inertia(plant, drives), controller_model=controller_model,
        drives=drives, elastic=elastic)
