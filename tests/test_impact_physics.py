"""Physics check of the impact model against Drake's own simulation.

A free rigid box (0.3 x 0.2 x 0.1 m, 1 kg) falls corner-first onto a
frictionless half-space. The contact force, integrated over the first contact
interval, is compared with the normal impulse of the jump paper eq. 12,
iota_n = -(1 + c_r) v_n^- / (n^T W n), with c_r estimated from the simulated
rebound and W the box's inverse inertia at the corner, computed by
RobotImpactModel (for one free body W_gm == W_crb, eqs. 20, 22).
"""

import types

import numpy as np
import pytest
from pydrake.geometry import AddContactMaterial, Box, HalfSpace, ProximityProperties
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from impact_drake.analysis import first_impact_interval
from impact_drake.impact.inverse_inertia import (
    inverse_inertia_crb, inverse_inertia_gm, rigid_body_inverse_inertia)
from impact_drake.robot import RobotImpactModel
from impact_drake.systems.contact_force_sensor import ContactForceSensor

SIZE = np.array([0.3, 0.2, 0.1])
MASS = 1.0
GRAVITY = 9.81
TIME_STEP = 1e-4
# Both geometries carry k, so the contact's series stiffness is k / 2 = 5e6 N/m:
# the impact lasts about 1 ms (10 steps), short against the box's motion.
STIFFNESS = 1e7
DISSIPATION = 0.5     # Hunt-Crossley, s/m: a partly elastic rebound (c_r ~ 0.5)
APPROACH_SPEED = 1.0  # m/s, straight down, no initial rotation
TILT_RPY_DEG = [25.0, -35.0, 10.0]
NORMAL = np.array([0.0, 0.0, 1.0])


def _contact_properties():
    properties = ProximityProperties()
    AddContactMaterial(DISSIPATION, STIFFNESS, CoulombFriction(0.0, 0.0), properties)
    return properties


@pytest.fixture(scope="module")
def drop():
    """Simulates the drop; returns the logs and the pre/post-impact kinematics."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=TIME_STEP, discrete_contact_approximation="similar",
        contact_model="point"), builder)
    box = plant.AddRigidBody("box", SpatialInertia(
        MASS, np.zeros(3), UnitInertia.SolidBox(*SIZE)))
    plant.RegisterCollisionGeometry(box, RigidTransform(), Box(*SIZE), "box",
                                    _contact_properties())
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform(), HalfSpace(),
                                    "ground", _contact_properties())
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -GRAVITY])
    plant.Finalize()
    sensor = builder.AddSystem(ContactForceSensor(plant, [box]))
    builder.Connect(plant.get_contact_results_output_port(), sensor.get_input_port())
    state_log = LogVectorOutput(plant.get_state_output_port(), builder, TIME_STEP)
    force_log = LogVectorOutput(sensor.get_output_port(), builder, TIME_STEP)
    diagram = builder.Build()

    # The lowest corner of the tilted box touches first; the next one is
    # 6.9 cm higher, far beyond the sub-millimetre penetration.
    R_WB = RollPitchYaw(np.radians(TILT_RPY_DEG)).ToRotationMatrix()
    corners_B = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1)
                          for z in (-1, 1)]) * SIZE / 2
    heights = (R_WB.matrix() @ corners_B.T)[2]
    p_BC = corners_B[np.argmin(heights)]
    assert np.sort(heights)[1] - heights.min() > 0.05

    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetFreeBodyPose(plant_context, box,
                          RigidTransform(R_WB, [0.0, 0.0, 0.001 - heights.min()]))
    plant.SetFreeBodySpatialVelocity(
        plant_context, box, SpatialVelocity(np.zeros(3), [0.0, 0.0, -APPROACH_SPEED]))
    simulator.AdvanceTo(0.006)

    times = state_log.FindLog(context).sample_times()
    states = state_log.FindLog(context).data()
    forces = force_log.FindLog(context).data()
    interval = first_impact_interval(times, forces)
    assert interval is not None
    # A discrete plant's contact force at sample k is the one that took the
    # state from k-1 to k: the state at the sample before the first non-zero
    # force is pre-impact, the state at the first zero force after it post-impact.
    before = int(np.searchsorted(times, interval.start)) - 1
    after = int(np.searchsorted(times, interval.end))
    assert np.all(forces[:, before] == 0) and np.all(forces[:, after] == 0)
    nq = plant.num_positions()
    model = RobotImpactModel(plant, box, p_BC)
    return types.SimpleNamespace(
        plant=plant, R_WB=R_WB.matrix(), p_BC=p_BC, interval=interval,
        dt=times[after] - times[before],
        pre=model.Calc(states[:nq, before], states[nq:, before]),
        post=model.Calc(states[:nq, after], states[nq:, after]))


def test_adapter_inverse_inertia_of_a_free_box(drop):
    k = drop.pre
    W_gm = inverse_inertia_gm(k.M, k.J)
    W_crb = inverse_inertia_crb(k.mass, k.com_W, k.inertia_com_W, k.contact_point_W)
    # By hand, from the box's parameters and the simulated orientation.
    I_W = drop.R_WB @ UnitInertia.SolidBox(*SIZE).CopyToFullMatrix3() @ drop.R_WB.T * MASS
    W_hand = rigid_body_inverse_inertia(MASS, I_W, drop.R_WB @ drop.p_BC)
    np.testing.assert_allclose(W_gm, W_hand, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(W_crb, W_hand, rtol=1e-9, atol=1e-12)
    assert k.mass == pytest.approx(MASS)
    # The tilt couples the axes: the corner feels much less than 1 kg along n.
    assert NORMAL @ W_gm @ NORMAL > 2.0 / MASS


def _tolerance(drop):
    """First-order bound on what eq. 12 neglects, relative to |dv_n|.

    Over the simulated contact time dt (about 1 ms here), eq. 12 ignores
    (a) gravity: it changes v_n by g dt (0.7 %);
    (b) the corner's centripetal acceleration |w|^2 |r| from the rotation the
        impact itself starts, at most |w+|^2 |r| dt (1.2 %);
    (c) the change of W while the box turns by about |w+| dt / 2: at most
        the relative change of n^T W n between pre and post (1.3 %).
    The discrete integration of the force is exact (a discrete plant's
    momentum balance uses that force times the step), so nothing else enters.
    """
    pre, post = drop.pre, drop.post
    dv_n = NORMAL @ (post.contact_velocity_W - pre.contact_velocity_W)
    omega_post = post.v[:3]
    r = np.linalg.norm(post.com_to_contact_W)
    W_nn = [NORMAL @ inverse_inertia_gm(k.M, k.J) @ NORMAL for k in (pre, post)]
    return (GRAVITY * drop.dt / abs(dv_n)
            + omega_post @ omega_post * r * drop.dt / abs(dv_n)
            + abs(W_nn[1] / W_nn[0] - 1.0))


def test_contact_impulse_matches_eq12(drop):
    pre, post = drop.pre, drop.post
    v_n_minus = NORMAL @ pre.contact_velocity_W
    v_n_plus = NORMAL @ post.contact_velocity_W
    assert v_n_minus < -0.9 * APPROACH_SPEED
    c_r = -v_n_plus / v_n_minus
    assert 0.2 < c_r < 0.9
    W = inverse_inertia_gm(pre.M, pre.J)
    predicted = -(1.0 + c_r) * v_n_minus / (NORMAL @ W @ NORMAL)
    measured = NORMAL @ drop.interval.impulse_W
    tolerance = _tolerance(drop)
    assert drop.interval.duration < 1.5e-3
    assert tolerance < 0.04  # the impact is short: the comparison is sharp
    assert measured == pytest.approx(predicted, rel=tolerance)


def test_impulse_is_along_the_normal(drop):
    impulse = drop.interval.impulse_W
    assert NORMAL @ impulse > 0
    tangential = impulse - (NORMAL @ impulse) * NORMAL
    assert np.linalg.norm(tangential) <= 1e-9 * np.linalg.norm(impulse)


def test_corner_velocity_jump_is_W_times_impulse(drop):
    """Eq. 15, dv = W iota, with all three components of the corner's jump."""
    pre, post = drop.pre, drop.post
    dv = post.contact_velocity_W - pre.contact_velocity_W
    assert np.linalg.norm(dv - NORMAL * (NORMAL @ dv)) > 0.5  # the corner slides
    W = inverse_inertia_gm(pre.M, pre.J)
    error = np.linalg.norm(dv - W @ drop.interval.impulse_W) / np.linalg.norm(dv)
    assert error < _tolerance(drop)
