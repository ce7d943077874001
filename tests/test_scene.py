"""directives.py's directive loading from model text (ProcessDirectives' fast
path) against Drake's ProcessModelDirectives, and the per-process controller
model."""

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.multibody.parsing import LoadModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import BodyIndex, FrameIndex, JointIndex, ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder

from impact_drake import directives as loading
from impact_drake import scene
from impact_drake.paths import MODELS_DIR, PACKAGE_XML

DIRECTIVES = sorted(path.name for path in MODELS_DIR.glob("*.dmd.yaml"))
#: The shipped directives of only add_model and add_weld, which load from text.
FROM_TEXT = ["panda_wall.dmd.yaml", "panda_vertical_wall.dmd.yaml",
             "panda_controller.dmd.yaml", "panda_cad_controller.dmd.yaml"]


def load(name, fast):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=5e-4), builder)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    directives = LoadModelDirectives(str(MODELS_DIR / name))
    if not (fast and loading._add_models_from_text(directives, plant, parser)):
        assert not fast or name not in FROM_TEXT
        ProcessModelDirectives(directives, plant, parser)
    plant.Finalize()
    return plant, scene_graph


def exact(array):
    """`array`'s values as text (NaN equal to NaN, no tolerance)."""
    return repr(np.asarray(array).tolist())


def value_text(value):
    """A geometry property as text (CoulombFriction by its coefficients)."""
    if hasattr(value, "static_friction"):
        return repr((value.static_friction(), value.dynamic_friction()))
    return repr(value)


def description(plant, scene_graph):
    """Everything of the plant a simulation reads, as comparable values."""
    inspector = scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    out = {"instances": [plant.GetModelInstanceName(ModelInstanceIndex(i))
                         for i in range(plant.num_model_instances())]}
    out["bodies"] = []
    for i in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(i))
        M = body.CalcSpatialInertiaInBodyFrame(context)
        geometries = []
        for role in (Role.kProximity, Role.kIllustration, Role.kPerception):
            for g in plant.GetCollisionGeometriesForBody(body) if role == Role.kProximity \
                    else inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(body.index()),
                                                 role):
                props = inspector.GetProperties(g, role)
                values = {} if props is None else {
                    (group, name): value_text(props.GetProperty(group, name))
                    for group in props.GetGroupNames()
                    for name in props.GetPropertiesInGroup(group)}
                geometries.append((role, inspector.GetName(g),
                                   repr(inspector.GetShape(g)),
                                   exact(inspector.GetPoseInFrame(g).GetAsMatrix4()),
                                   values))
        out["bodies"].append((body.scoped_name().get_full(), int(body.model_instance()),
                              exact(M.CopyToFullMatrix6()), sorted(geometries, key=str)))
    out["joints"] = [(j.name(), j.type_name(), int(j.model_instance()),
                      j.parent_body().name(), j.child_body().name(),
                      exact(j.frame_on_parent().GetFixedPoseInBodyFrame().GetAsMatrix4()),
                      exact(j.frame_on_child().GetFixedPoseInBodyFrame().GetAsMatrix4()),
                      exact(j.position_lower_limits()), exact(j.position_upper_limits()),
                      exact(j.velocity_upper_limits()), exact(j.default_positions()))
                     for j in (plant.get_joint(JointIndex(i)) for i in range(plant.num_joints()))]
    out["frames"] = [(f.scoped_name().get_full(), f.body().name(),
                      exact(f.GetFixedPoseInBodyFrame().GetAsMatrix4()))
                     for f in (plant.get_frame(FrameIndex(i)) for i in range(plant.num_frames()))]
    out["actuators"] = [(a.name(), a.effort_limit(), a.default_rotor_inertia(),
                         a.default_gear_ratio(), a.has_controller())
                        for a in (plant.get_joint_actuator(i)
                                  for i in plant.GetJointActuatorIndices())]
    return out


@pytest.mark.parametrize("name", DIRECTIVES)
def test_models_from_text_build_the_plant_the_directives_do(name):
    """Every shipped directives file gives the same plant through
    _add_models_from_text (or its fallback) as through ProcessModelDirectives."""
    fast, drake = description(*load(name, True)), description(*load(name, False))
    assert fast["instances"] == drake["instances"]
    for key in ("bodies", "joints", "frames", "actuators"):
        assert len(fast[key]) == len(drake[key]), key
        for a, b in zip(fast[key], drake[key]):
            assert a == b, key
    plant_fast, _ = load(name, True)
    plant_drake, _ = load(name, False)
    rng = np.random.default_rng(1)
    for _ in range(3):
        q = rng.uniform(-1, 1, plant_fast.num_positions())
        c1, c2 = plant_fast.CreateDefaultContext(), plant_drake.CreateDefaultContext()
        plant_fast.SetPositions(c1, q)
        plant_drake.SetPositions(c2, q)
        np.testing.assert_array_equal(plant_fast.CalcMassMatrix(c1),
                                      plant_drake.CalcMassMatrix(c2))


def test_other_directives_fall_back_to_drake(tmp_path):
    """A model file with a relative URI is not parsed from its text."""
    model = tmp_path / "box.sdf"
    model.write_text('<?xml version="1.0"?><sdf version="1.9"><model name="box"><link '
                     'name="b"><visual name="v"><geometry><mesh><uri>box.obj</uri></mesh>'
                     '</geometry></visual></link></model></sdf>')
    directives_file = tmp_path / "d.dmd.yaml"
    directives_file.write_text(f"directives:\n- add_model:\n    name: box\n"
                               f"    file: file://{model}\n")
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=5e-4), builder)
    parser = Parser(plant)
    assert not loading._add_models_from_text(LoadModelDirectives(str(directives_file)), plant,
                                           parser)
    assert plant.num_model_instances() == 2  # world and default: nothing added


def test_the_controller_model_is_built_once_per_model(experiment, reference_scenario):
    assert scene.MakeControllerModel(experiment) is scene.MakeControllerModel(experiment)
    assert scene.MakeControllerModel(experiment, "cad") is not \
        scene.MakeControllerModel(experiment, "gaz")


def test_the_controller_model_names_are_the_built_ones():
    """scenario.CONTROLLER_MODEL_NAMES (what validation accepts) names exactly
    the models scene.CONTROLLER_MODELS can build."""
    from impact_drake.scenario import CONTROLLER_MODEL_NAMES
    from impact_drake.scene import CONTROLLER_MODELS
    assert tuple(CONTROLLER_MODELS) == CONTROLLER_MODEL_NAMES


def test_the_controller_model_cache_is_keyed_and_bounded(experiment):
    """One model per (name, mass scale, ...) reused while it is kept; at most
    MAX_BUILT_CONTROLLER_MODELS are kept, the least recently used dropped."""
    import dataclasses
    from impact_drake import directives
    first = scene.MakeControllerModel(experiment)
    assert scene.MakeControllerModel(experiment) is first
    for k in range(scene.MAX_BUILT_CONTROLLER_MODELS + 1):
        scaled = dataclasses.replace(experiment, faults=dataclasses.replace(
            experiment.faults, controller_mass_scale=1.0 + 0.01 * (k + 1)))
        scene.MakeControllerModel(scaled)
        assert len(scene._BUILT_CONTROLLER_MODELS) <= scene.MAX_BUILT_CONTROLLER_MODELS
    assert scene.MakeControllerModel(experiment) is not first   # dropped, built again
