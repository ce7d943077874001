"""The dual-arm scene: the simulated plant (two Pandas with palm pads, a
table, a free box) and the controller's own nominal two-arm plant.

As in scene.py, the simulated plant is the testbed's truth (Gaz inertials plus
the FR3 reflected drive inertia unless `plant_drive_model: rigid`), and the
controller model is a second, never-simulated plant without drives, table or
box: the controller knows its robot, not the box.
"""

import dataclasses

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import Frame, ModelInstanceIndex, RigidBody
from pydrake.systems.framework import DiagramBuilder

from impact_drake.directives import ProcessDirectives
from impact_drake.dual_arm.scenario import ARMS, DualArmScenario
from impact_drake.robot import RobotImpactModel, reflected_inertia
from impact_drake.scenario import (
    DRIVE_MODELS, PlantDrive, ResolvePlantDrive, RigidDrive, ScenarioError)
from impact_drake.scene import RemoveDriveInertia

BOX_MODEL = "box"


def _arm_names(arm):
    return f"{arm}_panda", f"{arm}_palm"


@dataclasses.dataclass(frozen=True)
class ArmModel:
    """One arm in the controller model: its instance, palm contact frame, the
    impact model of its chain (arm + pad, CRB over those bodies only) and the
    indices of its joints in the controller plant's v. `plant` is the whole
    two-arm plant (so that the polyhedron builder can read the full state)."""
    name: str
    plant: MultibodyPlant
    robot: ModelInstanceIndex
    palm_frame: Frame
    impact_model: RobotImpactModel
    velocity_indices: np.ndarray


@dataclasses.dataclass(frozen=True)
class DualArmControllerModel:
    """The controller's two-arm nominal plant (finalized, never simulated)."""
    plant: MultibodyPlant
    arms: tuple   # (left, right) ArmModel


def MakeDualArmControllerModel(scenario: DualArmScenario) -> DualArmControllerModel:
    """Both Pandas with palm pads, Gaz inertials, no drive inertia."""
    plant = MultibodyPlant(time_step=0.0)
    ProcessDirectives(plant, scenario.controller_directives)
    for arm in ARMS:
        for name in _arm_names(arm):
            if not plant.HasModelInstanceNamed(name):
                raise ScenarioError(f"controller_directives have no model '{name}'")
        RemoveDriveInertia(plant, plant.GetModelInstanceByName(_arm_names(arm)[0]))
    plant.Finalize()
    if plant.num_velocities() != 14:
        raise ScenarioError(f"controller_directives give {plant.num_velocities()} "
                            "degrees of freedom; the dual-arm QP needs 14 (two arms)")
    arms = []
    for arm in ARMS:
        robot_name, palm_name = _arm_names(arm)
        robot, palm = (plant.GetModelInstanceByName(name) for name in (robot_name, palm_name))
        frame = plant.GetFrameByName("palm_contact", palm)
        impact_model = RobotImpactModel(plant, frame.body(),
                                        frame.GetFixedPoseInBodyFrame().translation(),
                                        model_instances=[robot, palm])
        arms.append(ArmModel(name=arm, plant=plant, robot=robot, palm_frame=frame,
                             impact_model=impact_model,
                             velocity_indices=impact_model.actuated_velocity_indices))
    return DualArmControllerModel(plant=plant, arms=tuple(arms))


@dataclasses.dataclass(frozen=True)
class SimulatedArm:
    """One arm of the simulated plant."""
    name: str
    robot: ModelInstanceIndex
    palm_body: RigidBody
    palm_frame: Frame


@dataclasses.dataclass(frozen=True)
class DualArmScene:
    """The simulated plant, its arms and box, and the controller's model."""
    plant: MultibodyPlant
    scene_graph: object
    arms: tuple                 # (left, right) SimulatedArm
    box_body: RigidBody
    drive: PlantDrive
    reflected_inertia: np.ndarray
    controller_model: DualArmControllerModel

    @property
    def drive_model(self) -> str:
        """The drive's `plant_drive_model` name (the summary's value)."""
        return self.drive.name

    @property
    def box_mass(self) -> float:
        return float(self.box_body.default_mass())


def MakeDualArmScene(scenario: DualArmScenario, builder: DiagramBuilder = None) -> DualArmScene:
    """Adds the simulated plant to `builder` (a new one if None) and builds the
    controller model beside it."""
    builder = DiagramBuilder() if builder is None else builder
    drive = ResolvePlantDrive(scenario, DRIVE_MODELS)
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    ProcessDirectives(plant, scenario.directives)
    for name in [n for arm in ARMS for n in _arm_names(arm)] + [BOX_MODEL]:
        if not plant.HasModelInstanceNamed(name):
            raise ScenarioError(f"directives '{scenario.directives}' have no model '{name}'")
    if isinstance(drive, RigidDrive):
        for arm in ARMS:
            RemoveDriveInertia(plant, plant.GetModelInstanceByName(_arm_names(arm)[0]))
    plant.Finalize()
    arms = []
    for arm in ARMS:
        robot_name, palm_name = _arm_names(arm)
        robot = plant.GetModelInstanceByName(robot_name)
        frame = plant.GetFrameByName("palm_contact", plant.GetModelInstanceByName(palm_name))
        arms.append(SimulatedArm(name=arm, robot=robot, palm_body=frame.body(),
                                 palm_frame=frame))
    box_body = plant.GetBodyByName("box", plant.GetModelInstanceByName(BOX_MODEL))
    if not box_body.is_floating_base_body():
        raise ScenarioError("the box must be a free body (no weld in the directives)")
    return DualArmScene(
        plant=plant, scene_graph=scene_graph, arms=tuple(arms), box_body=box_body,
        drive=drive,
        reflected_inertia=reflected_inertia(plant, arms[0].robot),
        controller_model=MakeDualArmControllerModel(scenario))
