"""Tests of impact_drake.robot on tiny inline plants (no files, no network)."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from impact_drake.impact.inverse_inertia import inverse_inertia_crb
from impact_drake.impact.linalg import skew
from impact_drake.impact.predictions import predict_jumps
from impact_drake.robot import (
    ImpactPointKinematics,
    RobotImpactModel,
    joint_effort_limits,
    joint_position_limits,
    joint_velocity_limits,
)

BOX_MASS = 2.5
BOX_COM_B = np.array([0.03, -0.02, 0.05])
# A symmetric positive definite, non-diagonal inertia about the COM, in B.
BOX_I_COM_B = np.array([[0.020, 0.003, -0.002],
                        [0.003, 0.030, 0.004],
                        [-0.002, 0.004, 0.025]])

BOX_SDF = f"""<?xml version="1.0"?>
<sdf version="1.7">
  <model name="box">
    <link name="box">
      <inertial>
        <pose>{' '.join(map(str, BOX_COM_B))} 0 0 0</pose>
        <mass>{BOX_MASS}</mass>
        <inertia>
          <ixx>{BOX_I_COM_B[0, 0]}</ixx><ixy>{BOX_I_COM_B[0, 1]}</ixy>
          <ixz>{BOX_I_COM_B[0, 2]}</ixz><iyy>{BOX_I_COM_B[1, 1]}</iyy>
          <iyz>{BOX_I_COM_B[1, 2]}</iyz><izz>{BOX_I_COM_B[2, 2]}</izz>
        </inertia>
      </inertial>
    </link>
  </model>
</sdf>
"""

# Link geometry of the arm (URDF: a joint origin is the child frame in the
# parent frame; an inertial origin is the COM in the link frame).
M_BASE, M1, M2 = 3.0, 1.2, 0.8
P_BASE_J1 = np.array([0.0, 0.0, 0.1])   # joint 1 (about z) in base
COM1_L1 = np.array([0.05, 0.0, 0.2])
P_L1_J2 = np.array([0.0, 0.0, 0.4])     # joint 2 (about y) in link1
COM2_L2 = np.array([0.15, 0.01, 0.0])
P_L2_C = np.array([0.3, 0.0, 0.02])     # contact point in link2


def _inertial(mass, com, ixx):
    xyz = " ".join(map(str, com))
    return (f'<inertial><origin xyz="{xyz}"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="0.001" ixz="0" iyy="{1.5 * ixx}" '
            f'iyz="0" izz="{2 * ixx}"/></inertial>')


def arm_urdf(welded):
    """base -> link1 (revolute z) -> link2 (revolute y), actuated, limited.

    welded=True welds the base to the world; otherwise the base floats.
    """
    weld = ('<joint name="weld" type="fixed"><parent link="world"/>'
            '<child link="base"/></joint>') if welded else ""
    j1 = " ".join(map(str, P_BASE_J1))
    j2 = " ".join(map(str, P_L1_J2))

    def transmission(joint):
        return (f'<transmission name="t_{joint}" type="SimpleTransmission">'
                f'<joint name="{joint}"/><actuator name="a_{joint}"/>'
                '</transmission>')

    return f"""<?xml version="1.0"?>
<robot name="arm">
  <link name="base">{_inertial(M_BASE, [0, 0, 0.05], 0.01)}</link>
  <link name="link1">{_inertial(M1, COM1_L1, 0.02)}</link>
  <link name="link2">{_inertial(M2, COM2_L2, 0.005)}</link>
  {weld}
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="{j1}"/><axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.5" velocity="1.5" effort="40"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="{j2}"/><axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.2" velocity="2.5" effort="12"/>
  </joint>
  {transmission("j1")}
  {transmission("j2")}
</robot>
"""


def make_plant(text, extension):
    plant = MultibodyPlant(time_step=0.0)
    (instance,) = Parser(plant).AddModelsFromString(text, extension)
    plant.Finalize()
    return plant, instance


def rotation_z(a):
    return RotationMatrix.MakeZRotation(a).matrix()


def rotation_y(a):
    return RotationMatrix.MakeYRotation(a).matrix()


def arm_forward_kinematics(q):
    """By hand: link2's origin and rotation in world, for the welded arm."""
    R1 = rotation_z(q[0])
    p_W_L1 = P_BASE_J1
    R2 = R1 @ rotation_y(q[1])
    p_W_L2 = p_W_L1 + R1 @ P_L1_J2
    return p_W_L1, R1, p_W_L2, R2


@pytest.fixture
def rng():
    return np.random.default_rng(7)


# --- a single free rigid body -------------------------------------------------

def test_free_body_matches_rigid_body_inertia(rng):
    plant, instance = make_plant(BOX_SDF, "sdf")
    body = plant.GetBodyByName("box")
    p_BC = np.array([0.1, 0.07, -0.04])
    model = RobotImpactModel(plant, "box", p_BC)

    context = plant.CreateDefaultContext()
    X_WB = RigidTransform(RollPitchYaw(rng.uniform(-np.pi, np.pi, 3)),
                          rng.uniform(-1, 1, 3))
    plant.SetFloatingBaseBodyPoseInWorldFrame(context, body, X_WB)
    q = plant.GetPositions(context)
    v = rng.normal(size=plant.num_velocities())
    k = model.Calc(q, v)
    assert isinstance(k, ImpactPointKinematics)

    R_WB = X_WB.rotation().matrix()
    com_W = X_WB @ BOX_COM_B
    I_com_W = R_WB @ BOX_I_COM_B @ R_WB.T
    assert k.mass == pytest.approx(BOX_MASS)
    np.testing.assert_allclose(k.com_W, com_W, atol=1e-12)
    np.testing.assert_allclose(k.inertia_com_W, I_com_W, atol=1e-12)
    np.testing.assert_allclose(k.com_W, plant.CalcCenterOfMassPositionInWorld(
        context, [instance]), atol=1e-12)

    # The 6x6 free-body mass matrix for v = [w_WB; v_WBo] (world frame):
    # the spatial inertia about Bo, [[I_Bo, m c^], [-m c^, m 1]], c = p_BoBcm_W.
    c = R_WB @ BOX_COM_B
    I_Bo = I_com_W - BOX_MASS * skew(c) @ skew(c)
    M_expected = np.block([[I_Bo, BOX_MASS * skew(c)],
                           [-BOX_MASS * skew(c), BOX_MASS * np.eye(3)]])
    np.testing.assert_allclose(k.M, M_expected, atol=1e-12)

    # W_gm = J M^-1 J^T equals the rigid body's inverse inertia at C.
    r = k.contact_point_W - k.com_W
    np.testing.assert_allclose(k.contact_point_W, X_WB @ p_BC, atol=1e-12)
    np.testing.assert_allclose(r, k.com_to_contact_W)
    W_gm = k.J @ np.linalg.solve(k.M, k.J.T)
    W_rigid = (np.eye(3) / BOX_MASS
               - skew(r) @ np.linalg.inv(I_com_W) @ skew(r))
    np.testing.assert_allclose(W_gm, W_rigid, rtol=1e-10, atol=1e-12)

    # A free body: nothing is actuated; the contact velocity is J v.
    assert k.actuated_velocity_indices.shape == (0,)
    np.testing.assert_allclose(k.contact_velocity_W, k.J @ v)
    np.testing.assert_array_equal(k.q, q)
    np.testing.assert_array_equal(k.v, v)


# --- an arm welded to the world -----------------------------------------------

def test_welded_arm_excludes_welded_base_and_matches_hand_kinematics(rng):
    plant, instance = make_plant(arm_urdf(welded=True), "urdf")
    model = RobotImpactModel(plant, "link2", P_L2_C, model_instances=instance)
    assert [plant.get_body(i).name() for i in model.moving_body_indices] == [
        "link1", "link2"]

    q = rng.uniform(-1, 1, 2)
    v = rng.normal(size=2)
    k = model.Calc(q, v)

    # The welded base is not part of the CRB.
    assert k.mass == pytest.approx(M1 + M2)
    p_W_L1, R1, p_W_L2, R2 = arm_forward_kinematics(q)
    com1_W = p_W_L1 + R1 @ COM1_L1
    com2_W = p_W_L2 + R2 @ COM2_L2
    np.testing.assert_allclose(k.com_W, (M1 * com1_W + M2 * com2_W) / (M1 + M2),
                               atol=1e-12)
    np.testing.assert_allclose(k.contact_point_W, p_W_L2 + R2 @ P_L2_C,
                               atol=1e-12)

    # Rotational inertia about the CRB's COM: each link's central inertia
    # re-expressed in world plus the parallel-axis terms.
    I_expected = np.zeros((3, 3))
    for name, R, com in (("link1", R1, com1_W), ("link2", R2, com2_W)):
        body = plant.GetBodyByName(name)
        M_BBo_B = body.default_spatial_inertia()  # about Bo, not the COM
        I_cm_B = M_BBo_B.Shift(M_BBo_B.get_com()).CalcRotationalInertia()
        d = com - k.com_W
        I_expected += (R @ I_cm_B.CopyToFullMatrix3() @ R.T
                       - body.default_mass() * skew(d) @ skew(d))
    np.testing.assert_allclose(k.inertia_com_W, I_expected, atol=1e-12)

    # J is the derivative of the contact point position w.r.t. q (v = qdot).
    h = 1e-6
    J_fd = np.zeros((3, 2))
    for i in range(2):
        dq = np.zeros(2)
        dq[i] = h
        plus = model.Calc(q + dq, v).contact_point_W
        minus = model.Calc(q - dq, v).contact_point_W
        J_fd[:, i] = (plus - minus) / (2 * h)
    np.testing.assert_allclose(k.J, J_fd, atol=1e-8)

    # J v is link2's spatial velocity shifted to the contact point.
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    plant.SetVelocities(context, v)
    V_WL2 = plant.EvalBodySpatialVelocityInWorld(
        context, plant.GetBodyByName("link2"))
    v_WC = V_WL2.Shift(R2 @ P_L2_C).translational()
    np.testing.assert_allclose(k.contact_velocity_W, v_WC, atol=1e-12)

    # CalcFromContext on the caller's context gives the same numbers.
    k2 = model.CalcFromContext(context)
    for field in ("M", "J", "Jdot_v", "contact_point_W", "com_W",
                  "inertia_com_W"):
        np.testing.assert_allclose(getattr(k2, field), getattr(k, field),
                                   atol=1e-14)
    np.testing.assert_array_equal(k.actuated_velocity_indices, [0, 1])


def test_welded_arm_bias_acceleration_is_jdot_v(rng):
    plant, instance = make_plant(arm_urdf(welded=True), "urdf")
    model = RobotImpactModel(plant, "link2", P_L2_C, model_instances=instance)
    q, v = rng.uniform(-1, 1, 2), rng.normal(size=2)
    # d/dt (J(q) v) with v held fixed and q moving along v is J̇ v.
    h = 1e-6
    J_plus = model.Calc(q + h * v, v).J
    J_minus = model.Calc(q - h * v, v).J
    np.testing.assert_allclose(model.Calc(q, v).Jdot_v,
                               (J_plus - J_minus) @ v / (2 * h), atol=1e-7)


# --- a floating-base arm --------------------------------------------------------

def test_floating_base_arm(rng):
    plant, instance = make_plant(arm_urdf(welded=False), "urdf")
    assert plant.num_velocities() == 8
    model = RobotImpactModel(plant, "link2", P_L2_C, model_instances=[instance])
    assert len(model.moving_body_indices) == 3  # the base moves too

    context = plant.CreateDefaultContext()
    base = plant.GetBodyByName("base")
    plant.SetFloatingBaseBodyPoseInWorldFrame(
        context, base, RigidTransform(RollPitchYaw(0.2, -0.3, 0.5),
                                      [0.1, 0.2, 0.3]))
    plant.SetPositions(context, instance,
                       np.concatenate([plant.GetPositions(context)[:7],
                                       [0.4, -0.6]]))
    v = rng.normal(size=8)
    k = model.Calc(plant.GetPositions(context), v)

    j1, j2 = plant.GetJointByName("j1"), plant.GetJointByName("j2")
    np.testing.assert_array_equal(k.actuated_velocity_indices,
                                  [j1.velocity_start(), j2.velocity_start()])
    assert set(k.actuated_velocity_indices).isdisjoint(
        range(base.floating_velocities_start_in_v(),
              base.floating_velocities_start_in_v() + 6))
    assert k.mass == pytest.approx(M_BASE + M1 + M2)
    np.testing.assert_allclose(
        k.com_W, plant.CalcCenterOfMassPositionInWorld(context),
        atol=1e-12)
    assert k.J.shape == (3, 8)
    assert k.M.shape == (8, 8)
    np.testing.assert_allclose(k.contact_velocity_W, k.J @ v)


def test_floating_base_arm_predictions(rng):
    """Issue 3 on a floating base: the jump paper's predictions from
    RobotImpactModel kinematics, with J the full floating-base Jacobian (the
    QP paper eq. 38: base twist columns, then the joints) and M the full
    floating-base mass matrix; the reported jumps are the actuated joints'."""
    plant, instance = make_plant(arm_urdf(welded=False), "urdf")
    model = RobotImpactModel(plant, "link2", P_L2_C, model_instances=[instance])
    context = plant.CreateDefaultContext()
    plant.SetFloatingBaseBodyPoseInWorldFrame(
        context, plant.GetBodyByName("base"),
        RigidTransform(RollPitchYaw(0.1, 0.2, -0.4), [0.0, 0.1, 0.5]))
    q = plant.GetPositions(context)
    q[-2:] = [0.5, -0.7]
    v = rng.normal(size=8)
    k = model.Calc(q, v)
    plant.SetPositions(context, q)
    plant.SetVelocities(context, v)
    np.testing.assert_allclose(k.M, plant.CalcMassMatrix(context), atol=1e-14)
    assert k.J.shape == (3, 8)

    W_crb = inverse_inertia_crb(k.mass, k.com_W, k.inertia_com_W, k.contact_point_W)
    normal = np.array([0.0, 0.2, 1.0])
    v_minus = np.array([0.05, -0.02, -0.3])
    c_r = 0.2
    p = predict_jumps(k.M, k.J, W_crb, normal, v_minus, c_r)

    # Eq. 22 over the full floating-base M and J, base columns included.
    np.testing.assert_allclose(p.W_gm, k.J @ np.linalg.solve(k.M, k.J.T), rtol=1e-10)
    # Eqs. 5-6: the classical jump meets J dq = dv over the full J ...
    np.testing.assert_allclose(k.J @ p.dq_classical, -(1 + c_r) * v_minus, atol=1e-12)
    # ... and is a momentum jump: the robot's spatial momentum about its COM
    # changes by the impulse and its moment (the QP paper eqs. 17-18).
    h = plant.CalcSpatialMomentumInWorldAboutPoint(context, [instance], k.com_W)
    plant.SetVelocities(context, v + p.dq_classical)
    h_plus = plant.CalcSpatialMomentumInWorldAboutPoint(context, [instance], k.com_W)
    iota = p.impulse_classical
    np.testing.assert_allclose(h_plus.translational() - h.translational(), iota, atol=1e-12)
    np.testing.assert_allclose(h_plus.rotational() - h.rotational(),
                               np.cross(k.com_to_contact_W, iota), atol=1e-12)
    # Eq. 17: the task-space jumps meet J dq = W iota.
    np.testing.assert_allclose(k.J @ p.dq_gm, p.W_gm @ p.impulse_gm, atol=1e-12)
    np.testing.assert_allclose(k.J @ p.dq_crb, W_crb @ p.impulse_crb, atol=1e-12)
    # The actuated joints' jumps: two, at the joints' velocity indices.
    joints = k.actuated_velocity_indices
    assert joints.tolist() == [plant.GetJointByName(name).velocity_start()
                               for name in ("j1", "j2")]
    for dq in (p.dq_classical, p.dq_gm, p.dq_crb):
        assert dq[joints].shape == (2,) and np.all(np.isfinite(dq[joints]))


# --- limits ---------------------------------------------------------------------

def test_limit_helpers():
    plant, instance = make_plant(arm_urdf(welded=True), "urdf")
    lower, upper = joint_position_limits(plant)
    np.testing.assert_allclose(lower, [-2.0, -1.0])
    np.testing.assert_allclose(upper, [2.5, 1.2])
    lower, upper = joint_velocity_limits(plant, instance)
    np.testing.assert_allclose(lower, [-1.5, -2.5])
    np.testing.assert_allclose(upper, [1.5, 2.5])
    np.testing.assert_allclose(joint_effort_limits(plant), [40.0, 12.0])
    np.testing.assert_allclose(joint_effort_limits(plant, instance),
                               [40.0, 12.0])


def test_floating_base_limits_are_unbounded_for_the_base():
    plant, instance = make_plant(arm_urdf(welded=False), "urdf")
    lower, upper = joint_velocity_limits(plant, instance)
    assert lower.shape == upper.shape == (8,)
    j1 = plant.GetJointByName("j1")
    assert upper[j1.velocity_start()] == pytest.approx(1.5)
    assert np.sum(np.isinf(upper)) == 6


def test_contact_body_name_must_resolve():
    plant, instance = make_plant(arm_urdf(welded=True), "urdf")
    with pytest.raises(ValueError):
        RobotImpactModel(plant, "no_such_link", P_L2_C, model_instances=instance)
    body = plant.GetBodyByName("link2")
    model = RobotImpactModel(plant, body, P_L2_C)
    assert model.contact_body.name() == "link2"
