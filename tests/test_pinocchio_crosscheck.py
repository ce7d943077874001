"""Cross-check against Pinocchio (an independent rigid-body library): the
mass matrix M(q), the tool-tip Jacobian, and the classical impulse and
joint-velocity jump of the jump paper (eqs. 5-6) against Pinocchio's
`impulseDynamics`, on the same URDF (models/panda_arm.urdf) and the same tool.

Pinocchio reads the URDF without geometry (no meshes) and ignores the
Drake-specific tags. In particular it ignores drake:rotor_inertia and
drake:gear_ratio: its `model.armature` stays zero, so the model it builds is
the controller's `gaz` model (Drake's plant with the drive inertia removed),
and setting armature = gear_ratio^2 rotor_inertia gives the simulated plant's
`fr3_reflected_inertia` drive model.

The tool (models/impact_tool.sdf, welded to panda_link8) is added to
Pinocchio's last joint from the SDF's own numbers, read here with ElementTree,
not through Drake's parser.
"""

import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest

from impact_drake.impact.predictions import predict_jumps
from impact_drake.paths import DIAGRAMS_DIR, MODELS_DIR
from impact_drake.scenario import LoadScenario
from impact_drake.scene import MakeControllerModel, MakeScene

pin = pytest.importorskip("pinocchio", reason="the test extra's `pin` is not installed")

URDF = MODELS_DIR / "panda_arm.urdf"
TOOL_SDF = MODELS_DIR / "impact_tool.sdf"
FLANGE = "panda_link8"
RESTITUTION = 0.2
NUM_CONFIGURATIONS = 6


def sdf_pose(element):
    """The translation of an SDF <pose> (the tool's poses have no rotation)."""
    values = [float(x) for x in element.find("pose").text.split()]
    assert values[3:] == [0.0, 0.0, 0.0], "the tool's poses are pure translations"
    return np.array(values[:3])


def tool_from_sdf():
    """(spatial inertia about the tool frame's origin, tool-tip offset), from the SDF."""
    # The SDF uses the drake: prefix without declaring it; rename those tags.
    text = TOOL_SDF.read_text().replace("<drake:", "<drake_").replace("</drake:", "</drake_")
    model = ElementTree.fromstring(text).find("model")
    inertial = model.find("link").find("inertial")
    inertia = inertial.find("inertia")
    I = np.zeros((3, 3))
    for (i, j), name in {(0, 0): "ixx", (1, 1): "iyy", (2, 2): "izz",
                         (0, 1): "ixy", (0, 2): "ixz", (1, 2): "iyz"}.items():
        I[i, j] = I[j, i] = float(inertia.find(name).text)
    spatial = pin.Inertia(float(inertial.find("mass").text), sdf_pose(inertial), I)
    tip, = (frame for frame in model.findall("frame") if frame.get("name") == "tool_tip")
    return spatial, sdf_pose(tip)


@pytest.fixture(scope="module")
def pinocchio_model():
    """Pinocchio's Panda with the tool welded at the flange and a `tool_tip` frame."""
    model = pin.buildModelFromUrdf(str(URDF))
    flange = model.frames[model.getFrameId(FLANGE)]
    tool_inertia, p_tool_tip = tool_from_sdf()
    model.appendBodyToJoint(flange.parentJoint, tool_inertia, flange.placement)
    model.addFrame(pin.Frame("tool_tip", flange.parentJoint, flange.placement
                             * pin.SE3(np.eye(3), p_tool_tip), pin.FrameType.OP_FRAME))
    return model


@pytest.fixture(scope="module")
def scenario():
    return LoadScenario(DIAGRAMS_DIR / "experiment1.yaml")


@pytest.fixture(scope="module")
def gaz(scenario):
    return MakeControllerModel(scenario, "gaz")


def random_states(model, count=NUM_CONFIGURATIONS, seed=11):
    """Configurations inside the joint limits and velocities of 0.3 m/s scale."""
    rng = np.random.default_rng(seed)
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    for _ in range(count):
        q = lower + (upper - lower) * rng.uniform(0.1, 0.9, size=model.nq)
        yield q, rng.normal(scale=0.3, size=model.nv)


def pinocchio_tip(model, data, q):
    """(M, translational tool-tip Jacobian in world axes) from Pinocchio."""
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
    J = pin.computeFrameJacobian(model, data, q, model.getFrameId("tool_tip"),
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
    return M, J


def test_pinocchio_ignores_the_drake_drive_tags(pinocchio_model, gaz):
    assert np.all(pinocchio_model.armature == 0.0)
    assert np.all(gaz.reflected_inertia == 0.0)


def test_mass_matrix_and_tool_tip_jacobian(pinocchio_model, gaz):
    data = pinocchio_model.createData()
    for q, v in random_states(pinocchio_model):
        k = gaz.impact_model.Calc(q, v)
        M, J = pinocchio_tip(pinocchio_model, data, q)
        np.testing.assert_allclose(k.M, M, rtol=0, atol=1e-10 * np.abs(M).max())
        np.testing.assert_allclose(k.J, J, rtol=0, atol=1e-12)
        tip = pinocchio_model.getFrameId("tool_tip")
        pin.framesForwardKinematics(pinocchio_model, data, q)
        np.testing.assert_allclose(k.contact_point_W, data.oMf[tip].translation, atol=1e-12)


def test_reflected_inertia_is_pinocchio_armature(pinocchio_model, scenario):
    """The simulated plant's M is the link M plus diag(gear_ratio^2 rotor_inertia)."""
    scene = MakeScene(scenario)
    assert scene.drive_model == "fr3_reflected_inertia" and np.all(scene.reflected_inertia > 0)
    model = pin.Model(pinocchio_model)
    model.armature = scene.reflected_inertia
    data = model.createData()
    context = scene.plant.CreateDefaultContext()
    for q, _ in random_states(model):
        scene.plant.SetPositions(context, scene.robot, q)
        M, _ = pinocchio_tip(model, data, q)
        np.testing.assert_allclose(scene.plant.CalcMassMatrix(context), M,
                                   rtol=0, atol=1e-10 * np.abs(M).max())


def test_classical_impulse_and_jump_match_impulse_dynamics(pinocchio_model, gaz):
    """Jump paper eqs. 5-6: iota_c = (J M^-1 J^T)^-1 (-(1 + c_r) v^-),
    dq = M^-1 J^T iota_c; Pinocchio solves J dq^+ = -c_r J dq^- with the
    same contact Jacobian and returns dq^+ and the impulse."""
    data = pinocchio_model.createData()
    normal = np.array([-1.0, 0.0, 0.0])
    for q, v in random_states(pinocchio_model):
        k = gaz.impact_model.Calc(q, v)
        _, J = pinocchio_tip(pinocchio_model, data, q)
        if normal @ (J @ v) >= 0.0:  # predict_jumps needs an approaching contact
            v = -v
        v_after = pin.impulseDynamics(pinocchio_model, data, q, v, J, RESTITUTION)
        # W_crb (here I) enters only the CRB prediction, not compared here.
        ours = predict_jumps(k.M, k.J, np.eye(3), normal, k.J @ v, RESTITUTION)
        impulse = np.asarray(data.impulse_c)
        np.testing.assert_allclose(ours.impulse_classical, impulse,
                                   rtol=1e-8, atol=1e-10 * np.abs(impulse).max())
        np.testing.assert_allclose(ours.dq_classical, v_after - v,
                                   rtol=1e-8, atol=1e-9 * np.abs(v_after - v).max())
