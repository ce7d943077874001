"""CompiledTreeKinematics (impact_drake/compiled_kinematics.py, the numba
kernel impact/compiled_multibody.py) against Drake's own MultibodyPlant calls
at seeded random states: Experiment 1's controller models (gaz, gaz_reflected,
cad), the dual-arm controller model with a point per palm, and a branched
tree with offset joint frames, damping, changed context parameters and a
tilted gravity; its refusal (UnsupportedTreeError, on which a caller can
fall back to numpy) of a prismatic joint, a floating body, a model instance
without gravity and a point on the world, and (ValueError, a caller's bug) of
a plant not finalized and a state of the wrong size."""

import numpy as np
import pytest

pytest.importorskip("numba", reason="numba is not installed (the `fast` extra installs it)")

from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix  # noqa: E402
from pydrake.multibody.plant import MultibodyPlant  # noqa: E402
from pydrake.multibody.tree import (  # noqa: E402
    FixedOffsetFrame, JacobianWrtVariable, PrismaticJoint, RevoluteJoint, RotationalInertia,
    SpatialInertia, WeldJoint)

from impact_drake.compiled_kinematics import (  # noqa: E402
    CompiledTreeKinematics, CompiledTreeKinematicsOrNone, UnsupportedTreeError)
from impact_drake.dual_arm.scenario import LoadDualArmScenario  # noqa: E402
from impact_drake.dual_arm.scene import MakeDualArmControllerModel  # noqa: E402
from impact_drake.paths import DIAGRAMS_DIR  # noqa: E402
from impact_drake.scenario import LoadScenario  # noqa: E402
from impact_drake.scene import MakeControllerModel  # noqa: E402

N_STATES = 30
#: |compiled - Drake| <= TOLERANCE (1 + |Drake|), entry by entry.
TOLERANCE = 1e-10


def _close(actual, drake, what):
    np.testing.assert_allclose(actual, drake, rtol=TOLERANCE, atol=TOLERANCE, err_msg=what)


def _point_values(plant, context, frame, bodies):
    """Drake's values of one point, by TreeKinematics field name."""
    world, origin = plant.world_frame(), np.zeros(3)
    X_WF = frame.CalcPoseInWorld(context)
    crb = plant.CalcSpatialInertia(context, world, bodies)
    return {
        "R_WF": X_WF.rotation().matrix(),
        "p_WF": X_WF.translation(),
        "J_V": plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, frame, origin, world, world),
        "bias_V": plant.CalcBiasSpatialAcceleration(
            context, JacobianWrtVariable.kV, frame, origin, world, world).get_coeffs(),
        "mass": crb.get_mass(),
        "com_W": crb.get_com(),
        "inertia_com_W": crb.Shift(crb.get_com()).CalcRotationalInertia().CopyToFullMatrix3(),
    }


def assert_matches_drake(plant, context, points, seed):
    """Every output at N_STATES states, q uniform within the joint limits
    (within [-pi, pi] where unlimited), v ~ N(0, 1 rad/s)."""
    compiled = CompiledTreeKinematics(plant, context, points)
    rng = np.random.default_rng(seed)
    lower = np.maximum(plant.GetPositionLowerLimits(), -np.pi)
    upper = np.minimum(plant.GetPositionUpperLimits(), np.pi)
    for _ in range(N_STATES):
        q, v = rng.uniform(lower, upper), rng.normal(0.0, 1.0, plant.num_velocities())
        plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))
        result = compiled.Calc(q, v)
        _close(result.M, plant.CalcMassMatrix(context), "M")
        _close(result.h, plant.CalcBiasTerm(context)
               - plant.CalcGravityGeneralizedForces(context), "h")
        for i, (frame, bodies) in enumerate(points):
            for name, drake in _point_values(plant, context, frame, bodies).items():
                _close(getattr(result, name)[i], drake, f"{name} of {frame.name()}")


@pytest.mark.parametrize("name", ["gaz", "gaz_reflected", "cad"])
def test_experiment1_controller_models_match_drake(name):
    model = MakeControllerModel(LoadScenario(DIAGRAMS_DIR / "experiment1.yaml"), name)
    if name == "gaz_reflected":  # the drives' inertia is there to be matched
        assert model.reflected_inertia.min() > 0.1
    assert_matches_drake(model.plant, model.plant.CreateDefaultContext(),
                         [(model.tool_frame, model.impact_model.moving_body_indices)], seed=1)


def test_dual_arm_controller_model_matches_drake():
    model = MakeDualArmControllerModel(LoadDualArmScenario(DIAGRAMS_DIR / "experiment2_box.yaml"))
    assert model.plant.num_velocities() == 14
    assert_matches_drake(model.plant, model.plant.CreateDefaultContext(),
                         [(arm.palm_frame, arm.impact_model.moving_body_indices)
                          for arm in model.arms], seed=2)


def _branched_plant():
    """A world-welded base carrying two revolute chains (one through a weld),
    every joint frame offset from its body, off-axis inertias, damped joints
    with actuators (gear ratio, rotor inertia) and gravity not along -z."""
    rng = np.random.default_rng(7)
    plant = MultibodyPlant(time_step=0.0)
    plant.mutable_gravity_field().set_gravity_vector([0.5, -1.0, -9.0])

    def pose():
        return RigidTransform(RollPitchYaw(rng.uniform(-np.pi, np.pi, 3)), rng.normal(0, 0.3, 3))

    def inertia():
        central = RotationalInertia(*rng.uniform(0.02, 0.05, 3)).ReExpress(
            RotationMatrix(RollPitchYaw(rng.uniform(-np.pi, np.pi, 3))))
        return SpatialInertia.MakeFromCentralInertia(rng.uniform(0.5, 3.0),
                                                     rng.normal(0, 0.2, 3), central)

    def frame(body):
        return plant.AddFrame(FixedOffsetFrame(f"{body.name()}_offset_{rng.integers(1e9)}",
                                               body.body_frame(), pose()))

    bodies = {name: plant.AddRigidBody(name, inertia())
              for name in ["base", "a", "b", "c", "d", "e"]}
    plant.AddJoint(WeldJoint("base_weld", plant.world_frame(), bodies["base"].body_frame(),
                             pose()))
    joints = []
    for name, parent, child in [("ja", "base", "a"), ("jb", "a", "b"), ("jc", "a", "c"),
                                ("je", "d", "e")]:
        axis = rng.normal(size=3)
        joints.append(plant.AddJoint(RevoluteJoint(
            name, frame(bodies[parent]), frame(bodies[child]), axis / np.linalg.norm(axis),
            damping=2.0)))
    plant.AddJoint(WeldJoint("d_weld", frame(bodies["c"]), frame(bodies["d"]), pose()))
    for joint in joints:
        actuator = plant.AddJointActuator(f"{joint.name()}_motor", joint)
        actuator.set_default_gear_ratio(rng.uniform(1.0, 5.0))
        actuator.set_default_rotor_inertia(rng.uniform(0.01, 0.1))
    tool = frame(bodies["e"])
    plant.Finalize()
    return plant, bodies, tool


def test_a_branched_tree_with_offset_frames_and_context_parameters_matches_drake():
    """Drake's CalcBiasTerm leaves joint damping out, as the twin does; the
    twin reads the inertias and reflected inertia of the context it is given."""
    plant, bodies, tool = _branched_plant()
    context = plant.CreateDefaultContext()
    bodies["c"].SetSpatialInertiaInBodyFrame(context, SpatialInertia.MakeFromCentralInertia(
        4.0, [0.1, -0.2, 0.05], RotationalInertia(0.1, 0.2, 0.3)))
    actuator = plant.GetJointActuatorByName("jb_motor")
    actuator.SetRotorInertia(context, 0.5)
    actuator.SetGearRatio(context, 3.0)
    index = {name: body.index() for name, body in bodies.items()}
    points = [(tool, [index[n] for n in "bcde"]), (bodies["b"].body_frame(), [index["b"]]),
              (bodies["c"].body_frame(), [index[n] for n in "acde"])]
    assert_matches_drake(plant, context, points, seed=3)


def _plant_with(add_joint, finalize=True):
    plant = MultibodyPlant(time_step=0.0)
    body = plant.AddRigidBody("box", SpatialInertia.SolidBoxWithMass(1.0, 0.1, 0.2, 0.3))
    add_joint(plant, body)
    if finalize:
        plant.Finalize()
    return plant


def _hinge(plant, body):
    plant.AddJoint(RevoluteJoint("hinge", plant.world_frame(), body.body_frame(), [0.0, 0.0, 1.0]))


def test_a_prismatic_joint_is_refused_by_name():
    plant = _plant_with(lambda plant, body: plant.AddJoint(PrismaticJoint(
        "slider", plant.world_frame(), body.body_frame(), [1.0, 0.0, 0.0])))
    with pytest.raises(UnsupportedTreeError, match="joint 'slider' is a prismatic joint"):
        CompiledTreeKinematics(plant, plant.CreateDefaultContext(), [])


def test_a_model_the_kernels_do_not_represent_gives_none_and_one_warning(capsys):
    """The controllers' constructor of the compiled kinematics: None, and one
    `warning:` line naming why, so that they run their numpy path (Drake's own
    calls) instead of stopping."""
    plant = _plant_with(lambda plant, body: plant.AddJoint(PrismaticJoint(
        "slider", plant.world_frame(), body.body_frame(), [1.0, 0.0, 0.0])))
    assert CompiledTreeKinematicsOrNone(plant, plant.CreateDefaultContext(), []) is None
    err = capsys.readouterr().err
    assert err.startswith("warning: the compiled kinematics cannot represent this model ")
    assert "'slider' is a prismatic joint" in err and err.count("\n") == 1
    hinge = _plant_with(_hinge)
    assert isinstance(CompiledTreeKinematicsOrNone(hinge, hinge.CreateDefaultContext(), []),
                      CompiledTreeKinematics)


def test_a_floating_body_is_refused_by_its_joint_name():
    plant = _plant_with(lambda plant, body: None)
    with pytest.raises(UnsupportedTreeError, match="joint 'box' is a quaternion_floating joint"):
        CompiledTreeKinematics(plant, plant.CreateDefaultContext(), [])


def test_a_model_instance_without_gravity_is_refused_by_name():
    plant = _plant_with(_hinge, finalize=False)
    plant.mutable_gravity_field().set_enabled(plant.GetModelInstanceByName("DefaultModelInstance"),
                                              False)
    plant.Finalize()
    with pytest.raises(UnsupportedTreeError, match="'DefaultModelInstance'"):
        CompiledTreeKinematics(plant, plant.CreateDefaultContext(), [])


def test_a_point_on_the_world_and_a_state_of_the_wrong_size_are_refused():
    plant = _plant_with(_hinge)
    context = plant.CreateDefaultContext()
    with pytest.raises(UnsupportedTreeError, match="point 'world': body 0 is the world body"):
        CompiledTreeKinematics(plant, context, [(plant.world_frame(), [])])
    compiled = CompiledTreeKinematics(plant, context, [])
    with pytest.raises(ValueError, match="nv entries") as refused:
        compiled.Calc(np.zeros(2), np.zeros(2))
    assert not isinstance(refused.value, UnsupportedTreeError)  # a caller's bug, no fallback


def test_a_plant_not_finalized_is_a_callers_bug_not_an_unsupported_tree():
    plant = _plant_with(_hinge, finalize=False)
    with pytest.raises(ValueError, match="finalized plant"):  # before any context is read
        CompiledTreeKinematics(plant, None, [])
    assert not issubclass(UnsupportedTreeError, ValueError)  # no except ValueError takes it
