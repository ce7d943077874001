"""The humanoid's Diagrams: the simulated plant (scene.py) closed by a
controller that reads only the measured state and its own nominal model."""

import dataclasses

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from impact_drake.diagram_parts import AddMeshcatVisualization
from impact_drake.humanoid.grab import ApproachReference
from impact_drake.humanoid.grasp import GraspConfig, SwingAxisXy, swung_point
from impact_drake.humanoid.kinematics import ArmChain
from impact_drake.humanoid.model import (
    FLOATING_BODY, PALM_BODIES, PALM_FRAMES, MakeG1NominalPlant, StandingPosition)
from impact_drake.humanoid.scenario import HumanoidScenario
from impact_drake.humanoid.scene import PD_DAMPING, PD_STIFFNESS, AddHumanoidPlant
from impact_drake.humanoid.standing_controller import StandingController
from impact_drake.humanoid.whole_body_qp import SIDES, AwareBounds, G1Bounds
from impact_drake.humanoid.whole_body_qp_controller import WholeBodyQpController
from impact_drake.paths import PACKAGE_NAME, PACKAGE_XML
from impact_drake.systems.contact_force_sensor import ContactForceSensor


@dataclasses.dataclass(frozen=True)
class HumanoidDiagram:
    """A built Diagram, its simulated plant, the G1's instance and the
    initial positions of the G1 (nominal standing posture)."""
    diagram: Diagram
    plant: MultibodyPlant
    g1: object
    q0: np.ndarray

    def SetInitialState(self, root_context) -> None:
        self.plant.SetPositions(self.plant.GetMyContextFromRoot(root_context), self.g1, self.q0)

    def PelvisPose(self, root_context) -> RigidTransform:
        plant = self.plant
        return plant.EvalBodyPoseInWorld(plant.GetMyContextFromRoot(root_context),
                                         plant.GetBodyByName(FLOATING_BODY))


def MakeStandingDiagram(stiffness: float = PD_STIFFNESS, damping: float = PD_DAMPING,
                        feedforward: bool = True) -> HumanoidDiagram:
    """The G1 standing on the floor under the joint PD toward the nominal
    standing posture, with StandingController's static feed-forward (or
    none)."""
    builder = DiagramBuilder()
    scene = AddHumanoidPlant(builder, stiffness=stiffness, damping=damping)
    nominal = MakeG1NominalPlant()
    q0 = StandingPosition(nominal)
    _ConnectStandingController(builder, scene, nominal, q0, feedforward)
    return HumanoidDiagram(builder.Build(), scene.plant, scene.g1, q0)


def _ConnectStandingController(builder, scene, nominal, q0, feedforward: bool) -> None:
    """StandingController toward `q0` on `scene`'s G1, with its static
    feed-forward or none."""
    controller = builder.AddSystem(StandingController(nominal, q0))
    plant, g1 = scene.plant, scene.g1
    builder.Connect(plant.get_state_output_port(g1), controller.GetInputPort("estimated_state"))
    builder.Connect(controller.GetOutputPort("desired_state"),
                    plant.get_desired_state_input_port(g1))
    torque = (controller.GetOutputPort("feedforward_torque") if feedforward else
              builder.AddSystem(ConstantVectorSource(np.zeros(plant.num_actuators(g1))))
              .get_output_port())
    builder.Connect(torque, plant.get_actuation_input_port(g1))


#: The box's placement: centred between the palms of the standing posture,
#: level with them, on the table.
BOX_HALF_HEIGHT = 0.075
#: The second box (the paper gives no layout) this far ahead (+x, m) of the
#: first, so that the palms pass it by: the first box and the pads (6 cm)
#: clear it by 2 cm; on a second table (table.sdf, 0.30 m long) that abuts
#: the first one's front edge, the two one table top.
SECOND_BOX_OFFSET = 0.17
TABLE_LENGTH = 0.30
#: The boxes' model instance names: the first box's, then the second's
#: (models/humanoid/grab_box.sdf parsed with this prefix).
BOX_MODELS = ("grab_box", "second::grab_box")


@dataclasses.dataclass(frozen=True)
class GrabDiagram(HumanoidDiagram):
    """The grab Diagram: also the boxes' poses and masses (the first box's,
    then the second's if any), the loggers by name, the controller's bounds
    and its approach references (one per box), the Meshcat visualizer (or
    None), the controller (WholeBodyQpController) and the ramp's pose (None
    without a swing)."""
    box_poses: tuple = None
    loggers: dict = None
    bounds: AwareBounds = None
    references: tuple = None
    box_masses: tuple = None
    visualizer: object = None
    controller: object = None
    ramp_pose: RigidTransform = None

    @property
    def reference(self) -> ApproachReference:
        """The first box's approach."""
        return self.references[0]

    def box_body(self, box: int = 0):
        """The simulated plant's body of box `box` (0: the first)."""
        plant = self.plant
        return plant.GetBodyByName("grab_box", plant.GetModelInstanceByName(BOX_MODELS[box]))

    def SetInitialState(self, root_context) -> None:
        """The standing posture, each box on its table with its mass (its
        inertia scaled with it: the same uniform solid)."""
        super().SetInitialState(root_context)
        plant = self.plant
        context = plant.GetMyMutableContextFromRoot(root_context)
        for box, (pose, mass) in enumerate(zip(self.box_poses, self.box_masses)):
            plant.SetFreeBodyPose(context, self.box_body(box), pose)
            self.box_body(box).SetMass(context, mass)


def _AddGrabScene(builder: DiagramBuilder, nominal: MultibodyPlant, q0: np.ndarray,
                  scenario: HumanoidScenario):
    """Adds the simulated plant with the box centred between the palms of
    the standing posture `q0` (nominal model) on its table, the second box
    (if any) SECOND_BOX_OFFSET ahead on its own, and, when the plan swings
    the boxes, the ramp where it releases them (RampPose, under their mean);
    returns the HumanoidPlant, the boxes' poses, the palms' poses with the
    nominal context at q0, that context and the ramp's pose."""
    plan = scenario.grasp
    context = nominal.CreateDefaultContext()
    nominal.SetPositions(context, q0)
    palms = {side: nominal.GetFrameByName(PALM_FRAMES[side]).CalcPoseInWorld(context)
             for side in SIDES}
    centre = 0.5 * (palms["left"].translation() + palms["right"].translation())
    centres = [centre] + ([centre + [SECOND_BOX_OFFSET, 0.0, 0.0]]
                          if scenario.second_box_mass is not None else [])
    ramp_pose = (RampPose(plan, np.mean(centres, axis=0), SwingAxisXy(nominal, context))
                 if plan.swing_yaw != 0.0 else None)

    def add_models(parser):
        plant = parser.plant()
        for box, model in enumerate(BOX_MODELS[:len(centres)]):
            prefixed = Parser(plant, model.rpartition("::")[0])
            prefixed.package_map().AddPackageXml(str(PACKAGE_XML))
            prefixed.AddModels(url=f"package://{PACKAGE_NAME}/humanoid/grab_box.sdf")
            (table,) = prefixed.AddModels(url=f"package://{PACKAGE_NAME}/humanoid/table.sdf")
            plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("table", table),
                             RigidTransform(centre + [box * TABLE_LENGTH, 0.0,
                                                      -BOX_HALF_HEIGHT]))
        if ramp_pose is not None:
            (ramp,) = parser.AddModels(url=f"package://{PACKAGE_NAME}/humanoid/ramp.sdf")
            plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("ramp", ramp), ramp_pose)
    return (AddHumanoidPlant(builder, add_models=add_models),
            tuple(RigidTransform(c) for c in centres), palms, context, ramp_pose)


def _box_masses(scenario: HumanoidScenario) -> tuple:
    return (scenario.box_mass,) + ((scenario.second_box_mass,)
                                   if scenario.second_box_mass is not None else ())


#: The ramp (models/humanoid/ramp.sdf; the paper gives neither its place nor
#: its slope): its top face's centre this far below the released box's
#: bottom, descending away from the robot at this slope.
RAMP_DROP = 0.10
RAMP_SLOPE = np.radians(20.0)


def RampPose(plan: GraspConfig, box_centre: np.ndarray, axis_xy: np.ndarray) -> RigidTransform:
    """The ramp's pose: under the box where the plan releases it
    (grasp.swung_point), RAMP_DROP below its bottom, its x axis pointing away
    from the swing axis and down at RAMP_SLOPE."""
    released = swung_point(plan, box_centre, axis_xy)
    away = released[:2] - axis_xy
    heading = RotationMatrix.MakeZRotation(np.arctan2(away[1], away[0]))
    return RigidTransform(heading @ RotationMatrix.MakeYRotation(RAMP_SLOPE),
                          released - [0.0, 0.0, BOX_HALF_HEIGHT + RAMP_DROP])


def MakeHeldGrabSceneDiagram(scenario: HumanoidScenario) -> GrabDiagram:
    """The grab's scene (the box of `scenario` on its table) without its
    controller: the G1 held standing as MakeStandingDiagram holds it, the
    plant alone that bench measures the closed loop against."""
    builder = DiagramBuilder()
    nominal = MakeG1NominalPlant()
    q0 = StandingPosition(nominal)
    scene, box_poses, _, _, _ = _AddGrabScene(builder, nominal, q0, scenario)
    _ConnectStandingController(builder, scene, nominal, q0, True)
    return GrabDiagram(builder.Build(), scene.plant, scene.g1, q0, box_poses,
                       box_masses=_box_masses(scenario))


def MakeGrabDiagram(scenario: HumanoidScenario = None, bounds: AwareBounds = None,
                    log_period: float = 1e-3, meshcat=None) -> GrabDiagram:
    """The G1 standing before the box on its table; both palms approach the
    box's side faces at the scenario's reference speed from its
    approach_start_time under the whole-body impact-aware QP
    (WholeBodyQpController, aware rows in its form), the wrist sensors
    feeding the detection rule. `scenario` defaults to HumanoidScenario(),
    `bounds` to G1Bounds(plant). Logs the plant state, the wrist forces and
    the QP's log every `log_period`; draws the scene in `meshcat` if given."""
    scenario = HumanoidScenario() if scenario is None else scenario
    config = scenario.humanoid
    nominal = MakeG1NominalPlant()
    q0 = StandingPosition(nominal)
    builder = DiagramBuilder()
    scene, box_poses, palms, context, ramp_pose = _AddGrabScene(builder, nominal, q0, scenario)
    plant, g1 = scene.plant, scene.g1
    bounds = G1Bounds(nominal) if bounds is None else bounds
    first = box_poses[0].translation()
    references = tuple(ApproachReference(  # the later boxes' start times: the controller's
        start={side: palms[side].translation() + pose.translation() - first for side in SIDES},
        direction={side: -ArmChain(nominal, side).PalmNormalWorld(context) for side in SIDES},
        start_time=config.approach_start_time, speed=config.reference_velocity)
        for pose in box_poses)
    controller = builder.AddSystem(WholeBodyQpController(
        nominal, bounds, references, q0, config.form, config.detection_force, scenario.grasp,
        config.solver))
    builder.Connect(plant.get_state_output_port(g1), controller.GetInputPort("estimated_state"))
    builder.Connect(controller.GetOutputPort("desired_state"),
                    plant.get_desired_state_input_port(g1))
    builder.Connect(controller.GetOutputPort("feedforward_torque"),
                    plant.get_actuation_input_port(g1))
    loggers = {"state": LogVectorOutput(plant.get_state_output_port(), builder, log_period),
               "qp": LogVectorOutput(controller.GetOutputPort("qp_log"), builder, log_period),
               "actuation": LogVectorOutput(plant.get_net_actuation_output_port(g1), builder,
                                            log_period)}
    for side in SIDES:
        sensor = builder.AddSystem(ContactForceSensor(plant, [plant.GetBodyByName(
            PALM_BODIES[side])]))
        builder.Connect(plant.get_contact_results_output_port(), sensor.get_input_port())
        builder.Connect(sensor.get_output_port(), controller.GetInputPort(f"{side}_wrist_force_W"))
        loggers[f"{side}_force"] = LogVectorOutput(sensor.get_output_port(), builder, log_period)
    visualizer = (None if meshcat is None else
                  AddMeshcatVisualization(builder, scene, meshcat, scenario.visualization))
    return GrabDiagram(builder.Build(), plant, g1, q0, box_poses, loggers, bounds, references,
                       _box_masses(scenario), visualizer, controller, ramp_pose)
