"""One tick of the humanoid's whole-body QP (humanoid/whole_body_qp.py) at
hand-built states of the nominal G1: its equations of motion and contact
forces, and the aware rows in both forms with palms approaching at
0.25 m/s."""

import dataclasses

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from impact_drake.humanoid.kinematics import ArmChain
from impact_drake.humanoid.model import (
    ARM_JOINTS, MakeG1NominalPlant, PALM_FRAMES, SOLE_FRICTION, SoleSpheres, StandingPosition)
from impact_drake.humanoid.whole_body_qp import G1Bounds, SIDES, TaskTargets, WholeBodyQp

DT = 1.0 / 200.0


@pytest.fixture(scope="module")
def nominal():
    return MakeG1NominalPlant()


def _approaching(nominal, speed):
    """The standing posture with both arms moving so that each palm
    approaches the box centre at `speed` along its normal; the targets
    that keep that speed."""
    context = nominal.CreateDefaultContext()
    nominal.SetPositions(context, StandingPosition(nominal))
    v = np.zeros(nominal.num_velocities())
    targets = dict(palm_position={}, palm_velocity={}, palm_acceleration={},
                   palm_orientation={})
    for side in SIDES:
        chain = ArmChain(nominal, side)
        arm = [nominal.GetJointByName(n).velocity_start() for n in ARM_JOINTS[side]]
        n = chain.PalmNormalWorld(context)
        J = chain.PalmJacobianWorld(context)[:, arm]
        v[arm] = np.linalg.pinv(J) @ (-speed * n)
        X = nominal.GetFrameByName(PALM_FRAMES[side]).CalcPoseInWorld(context)
        targets["palm_position"][side] = X.translation()
        targets["palm_velocity"][side] = -speed * n
        targets["palm_acceleration"][side] = np.zeros(3)
        targets["palm_orientation"][side] = X.rotation()
    nominal.SetVelocities(context, v)
    q = nominal.GetPositions(context)
    targets = TaskTargets(**targets, com=nominal.CalcCenterOfMassPositionInWorld(context),
                          pelvis_orientation=nominal.GetBodyByName("pelvis").EvalPoseInWorld(
                              context).rotation(), posture=q)
    return context, targets


def test_the_solution_obeys_the_floating_base_dynamics_and_friction(nominal):
    context, targets = _approaching(nominal, 0.0)
    qp = WholeBodyQp(nominal, G1Bounds(nominal), DT)
    solution = qp.Solve(context, targets, aware=False)
    assert solution.success
    M = nominal.CalcMassMatrix(context)
    h = nominal.CalcBiasTerm(context) - nominal.CalcGravityGeneralizedForces(context)
    J = np.vstack([nominal.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, nominal.GetBodyByName(body).body_frame(), points,
        nominal.world_frame(), nominal.world_frame()) for body, points in _sole_points()])
    generalized = M @ solution.q_ddot + h - J.T @ solution.sole_forces.ravel()
    np.testing.assert_allclose(generalized[:6], 0.0, atol=0.05)  # eq. 1, unactuated rows
    f = solution.sole_forces
    assert np.all(f[:, 2] >= -1e-3)
    assert np.all(np.hypot(f[:, 0], f[:, 1]) <= SOLE_FRICTION * f[:, 2] + 1e-3)
    assert f[:, 2].sum() == pytest.approx(nominal.CalcTotalMass(context) * 9.81, rel=0.02)
    assert np.all(np.abs(solution.tau) <= qp.effort_limits * (1 + 1e-3))
    assert all(np.all(i == 0.0) for i in solution.iota.values())


def _sole_points():
    return [(body, (centres - [0, 0, radius]).T) for body, (centres, radius)
            in SoleSpheres().items()]


def test_the_lambda_form_keeps_the_speed_and_the_robust_form_cuts_it(nominal):
    """At 0.25 m/s the G1's wrist yaw (5 N m) takes up to twice its bound at
    some vertex of the chain-CRB polyhedron (eq. 30 with a = 3, 18 ms), so
    the robust form brakes the palms while the paper's lambda form finds
    one impulse of the polyhedron that satisfies the rows."""
    context, targets = _approaching(nominal, 0.25)
    speeds = {}
    for form in ("lambda", "robust"):
        solution = WholeBodyQp(nominal, G1Bounds(nominal), DT, form).Solve(
            context, targets, aware=True)
        assert solution.success
        speeds[form] = solution.approach_speed
        if form == "lambda":
            assert all(s < 1e-6 for s in solution.sigma.values())
    for side in SIDES:
        assert speeds["lambda"][side] == pytest.approx(0.25, abs=0.01)
        assert speeds["robust"][side] < 0.25 - 0.02


def test_a_nan_in_the_program_is_a_failed_tick_not_a_nan_command(nominal):
    """Drake aborts the process on a NaN constraint bound; the QP refuses
    the tick instead (here a NaN target), and its zero solution carries no
    NaN."""
    context, targets = _approaching(nominal, 0.25)
    targets.palm_position["left"] = np.full(3, np.nan)
    solution = WholeBodyQp(nominal, G1Bounds(nominal), DT).Solve(context, targets, True)
    assert not solution.success
    assert np.all(np.isfinite(solution.q_ddot)) and np.all(np.isfinite(solution.tau))


def test_the_position_limit_rows_brake_a_joint_before_its_urdf_limit(nominal):
    """At rest with the waist pitch 1 mrad under its URDF upper limit and
    moving toward it at 0.5 rad/s, the commanded acceleration keeps the next
    tick's position q + dt (v + dt q_ddot) within the limit (aware_constraints
    .JointAccelerationBounds); 0.3 rad from the limit the same motion is not
    braked so hard (the rows are what binds)."""
    joint = nominal.GetJointByName("waist_pitch_joint")
    upper = joint.position_upper_limits()[0]
    found = {}
    for gap in (1e-3, 0.3):
        context, targets = _approaching(nominal, 0.0)
        joint.set_angle(context, upper - gap)
        joint.set_angular_rate(context, 0.5)
        targets = dataclasses.replace(targets, posture=nominal.GetPositions(context))
        solution = WholeBodyQp(nominal, G1Bounds(nominal), DT).Solve(context, targets, False)
        assert solution.success
        q_ddot = solution.q_ddot[joint.velocity_start()]
        found[gap] = (upper - gap) + DT * (0.5 + DT * q_ddot)
        if gap == 1e-3:
            assert found[gap] <= upper + 1e-9
    assert found[0.3] > upper - 0.3 + 0.5 * DT * 0.5  # far from the limit: still moving on
