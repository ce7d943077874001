"""A compiled twin of the MultibodyPlant calls a controller makes each tick on
its nominal plant: M, C(q, v) v - tau_g and, for a few frames, pose, spatial
Jacobian, bias acceleration and a composite rigid body's inertia, in one numba
call (impact_drake.impact.compiled_multibody.tree_quantities) from (q, v).

`CompiledTreeKinematics` reads the tree (joints, frame poses) and its
parameters (inertias, reflected inertia, gravity) from the plant and a context
once, at construction; tests/test_compiled_kinematics.py holds every output
to Drake's at random states. It needs numba (the `fast` extra). A plant it
does not model raises UnsupportedTreeError, on which a caller can run its
numpy path instead.
"""

import dataclasses
import sys
from collections import deque

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, RevoluteJoint, WeldJoint
from pydrake.systems.framework import Context

from impact_drake.errors import ImpactDrakeError
from impact_drake.impact.compiled_multibody import (
    TreeModel, TreeOutputs, TreeWorkspace, tree_quantities)
from impact_drake.robot import ImpactPointKinematics


class UnsupportedTreeError(ImpactDrakeError):
    """The plant or a point is outside what the kernels model (a joint other
    than revolute or weld, a floating base, joints that are not a tree from
    the world, a model instance without gravity, a point or composite rigid
    body on the world body): Drake's own calls handle it, so a caller can
    fall back to its numpy path (`controller.compiled: false` does that
    everywhere). An ImpactDrakeError, not a ValueError, as the project's
    expected failures are (impact_drake/errors.py); a caller's bug (a plant
    not finalized, a state of the wrong size) stays a ValueError."""


@dataclasses.dataclass(frozen=True)
class TreeKinematics:
    """What `CompiledTreeKinematics.Calc` writes, in world coordinates W (the
    arrays are overwritten by the next Calc). Point i's fields are [i]:

      M (nv, nv): plant.CalcMassMatrix, reflected inertia included;
      h (nv,): plant.CalcBiasTerm - plant.CalcGravityGeneralizedForces;
      X_WF (npts, 3, 4): F's pose [R_WF | p_WF], of which R_WF (npts, 3, 3)
        and p_WF (npts, 3) are views;
      J_V (npts, 6, nv): CalcJacobianSpatialVelocity of F at Fo, rows
        [angular; translational];
      bias_V (npts, 6): CalcBiasSpatialAcceleration's coefficients, same rows;
      mass (npts,), com_W (npts, 3), inertia_com_W (npts, 3, 3): the CRB's
        CalcSpatialInertia in W, its centre of mass and its rotational inertia
        about that centre.
    """

    M: np.ndarray
    h: np.ndarray
    X_WF: np.ndarray
    R_WF: np.ndarray
    p_WF: np.ndarray
    J_V: np.ndarray
    bias_V: np.ndarray
    mass: np.ndarray
    com_W: np.ndarray
    inertia_com_W: np.ndarray


def _tree_order(plant):
    """(bodies parents first, each body's inboard joint), from the world down.
    UnsupportedTreeError naming a joint that is neither revolute nor weld."""
    inboard, children = {}, {}
    for joint_index in plant.GetJointIndices():
        joint = plant.get_joint(joint_index)
        if not isinstance(joint, (RevoluteJoint, WeldJoint)):
            raise UnsupportedTreeError(
                f"joint {joint.name()!r} is a {joint.type_name()} joint; "
                "CompiledTreeKinematics models revolute and weld joints only")
        inboard[joint.child_body().index()] = joint
        children.setdefault(joint.parent_body().index(), []).append(joint.child_body().index())
    order, queue = [], deque([plant.world_body().index()])
    while queue:
        for child in children.get(queue.popleft(), []):
            order.append(child)
            queue.append(child)
    if len(order) != plant.num_bodies() - 1:
        raise UnsupportedTreeError("the plant's joints do not form a tree from the world")
    return order, inboard


def _tree_arrays(plant, context, order, inboard, tree_index):
    """TreeModel's first fields: parent, position_index, velocity_index, X_PF,
    axis_F, X_MB, mass, com_B, inertia_com_B (bodies in `order`) and the
    reflected inertia (nv), the parameters read from `context`."""
    nb = len(order)
    parent = np.full(nb, -1, dtype=np.int64)
    position_index = np.full(nb, -1, dtype=np.int64)
    velocity_index = np.full(nb, -1, dtype=np.int64)
    X_PF, X_MB = np.empty((nb, 3, 4)), np.empty((nb, 3, 4))
    axis_F = np.zeros((nb, 3))
    mass, com_B, inertia_com_B = np.empty(nb), np.empty((nb, 3)), np.empty((nb, 3, 3))
    for k, body_index in enumerate(order):
        joint = inboard[body_index]
        parent[k] = tree_index.get(joint.parent_body().index(), -1)
        X_PJ = joint.frame_on_parent().GetFixedPoseInBodyFrame()
        X_MB_joint = joint.frame_on_child().GetFixedPoseInBodyFrame().inverse()
        if isinstance(joint, RevoluteJoint):
            position_index[k] = joint.position_start()
            velocity_index[k] = joint.velocity_start()
            axis_F[k] = joint.revolute_axis()
            X_PF[k], X_MB[k] = X_PJ.GetAsMatrix34(), X_MB_joint.GetAsMatrix34()
        else:
            X_PF[k], X_MB[k] = (X_PJ @ joint.X_FM() @ X_MB_joint).GetAsMatrix34(), np.eye(3, 4)
        M_BBo_B = plant.get_body(body_index).CalcSpatialInertiaInBodyFrame(context)
        mass[k], com_B[k] = M_BBo_B.get_mass(), M_BBo_B.get_com()
        inertia_com_B[k] = M_BBo_B.Shift(com_B[k]).CalcRotationalInertia().CopyToFullMatrix3()
    reflected = np.zeros(plant.num_velocities())
    for actuator_index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(actuator_index)
        reflected[actuator.joint().velocity_start()] += actuator.calc_reflected_inertia(context)
    return (parent, position_index, velocity_index, X_PF, axis_F, X_MB, mass, com_B,
            inertia_com_B, reflected)


def _point_arrays(points, tree_index):
    """TreeModel's points: point_body, X_BF, crb_bodies."""
    point_body = np.empty(len(points), dtype=np.int64)
    X_BF = np.empty((len(points), 3, 4))
    crb_bodies = np.zeros((len(points), len(tree_index)), dtype=np.int64)
    for i, (frame, bodies) in enumerate(points):
        for body in [frame.body().index(), *bodies]:
            if body not in tree_index:
                raise UnsupportedTreeError(
                    f"point {frame.name()!r}: body {int(body)} is the world body; "
                    "a point and its composite rigid body must be off it")
        point_body[i] = tree_index[frame.body().index()]
        X_BF[i] = frame.GetFixedPoseInBodyFrame().GetAsMatrix34()
        for body in bodies:
            crb_bodies[i, tree_index[body]] = 1
    return point_body, X_BF, crb_bodies


class CompiledTreeKinematics:
    """The compiled twin of a fixed-base plant's dynamics and of some frames'
    kinematics: `Calc(q, v)` fills and returns `result`, a TreeKinematics.

    Args:
      plant: a finalized MultibodyPlant (double) whose joints are revolute or
        weld (UnsupportedTreeError naming any other joint, a floating base's
        included; ValueError if it is not finalized).
      context: a context of `plant`, whose parameters are read once: each
        body's spatial inertia, each actuator's reflected inertia (as
        CalcMassMatrix adds it); gravity is the plant's gravity field.
      points: a sequence of (F, bodies): a Frame F on a body of the plant and
        the BodyIndex list of its composite rigid body.
    """

    def __init__(self, plant: MultibodyPlant, context: Context, points):
        if not plant.is_finalized():
            raise ValueError("CompiledTreeKinematics needs a finalized plant")
        gravity_field = plant.gravity_field()
        for i in map(ModelInstanceIndex, range(plant.num_model_instances())):
            if not gravity_field.is_enabled(i):
                raise UnsupportedTreeError(
                    f"gravity is disabled for model instance "
                    f"{plant.GetModelInstanceName(i)!r}; "
                    "CompiledTreeKinematics applies it to every body")
        order, inboard = _tree_order(plant)
        tree_index = {body: k for k, body in enumerate(order)}
        point_body, X_BF, crb_bodies = _point_arrays(points, tree_index)
        # The kernel's records (compiled_multibody.py), as the tuples it takes.
        self._tree = tuple(TreeModel(
            *_tree_arrays(plant, context, order, inboard, tree_index),
            gravity=np.array(gravity_field.gravity_vector()), point_body=point_body, X_BF=X_BF,
            crb_bodies=crb_bodies))
        nb, nv, npts = len(order), plant.num_velocities(), len(points)
        self._workspace = tuple(TreeWorkspace(
            X_WM=np.empty((nb, 3, 4)), X_WB=np.empty((nb, 3, 4)), S=np.empty((nb, 6)),
            V=np.empty((nb, 6)), A=np.empty((nb, 6)), f=np.empty((nb, 6)),
            I=np.empty((nb, 6, 6))))
        X_WF = np.empty((npts, 3, 4))
        self.result = TreeKinematics(
            M=np.empty((nv, nv)), h=np.empty(nv), X_WF=X_WF, R_WF=X_WF[:, :, :3],
            p_WF=X_WF[:, :, 3], J_V=np.empty((npts, 6, nv)), bias_V=np.empty((npts, 6)),
            mass=np.empty(npts), com_W=np.empty((npts, 3)),
            inertia_com_W=np.empty((npts, 3, 3)))
        r = self.result
        self._outputs = tuple(TreeOutputs(
            M=r.M, h=r.h, X_WF=r.X_WF, J_V=r.J_V, bias_V=r.bias_V, crb_mass=r.mass,
            crb_com=r.com_W, crb_inertia=r.inertia_com_W))

    def Calc(self, q: np.ndarray, v: np.ndarray) -> TreeKinematics:
        """Evaluates everything at (q, v) (float arrays, nv each) in one numba
        call; returns `result`, overwritten in place."""
        tree_quantities(q, v, self._tree, self._workspace, self._outputs)
        return self.result

    def ImpactPoint(self, i: int, q: np.ndarray, v: np.ndarray,
                    actuated_velocity_indices: np.ndarray) -> ImpactPointKinematics:
        """Point i of the last Calc (at q, v) as the ImpactPointKinematics that
        RobotImpactModel.CalcFromContextWithFrame gives for a frame at the
        contact point, with the CRB of the point's bodies: views of `result`'s
        buffers (J, Jdot_v the translational rows of J_V, bias_V), valid until
        the next Calc."""
        tree = self.result
        J = tree.J_V[i, 3:]
        return ImpactPointKinematics(
            q=q, v=v, M=tree.M, J=J, Jdot_v=tree.bias_V[i, 3:], contact_point_W=tree.p_WF[i],
            contact_velocity_W=J @ v, mass=float(tree.mass[i]), com_W=tree.com_W[i],
            inertia_com_W=tree.inertia_com_W[i],
            actuated_velocity_indices=actuated_velocity_indices)


def CompiledTreeKinematicsOrNone(plant: MultibodyPlant, plant_context: Context,
                                 points) -> "CompiledTreeKinematics | None":
    """CompiledTreeKinematics(plant, plant_context, points), or None with one
    `warning:` line on stderr when the model is one it does not represent
    (UnsupportedTreeError): the caller then runs its numpy path, the same
    ticks through Drake's own calls."""
    try:
        return CompiledTreeKinematics(plant, plant_context, points)
    except UnsupportedTreeError as error:
        print(f"warning: the compiled kinematics cannot represent this model ({error}): "
              "the controller runs its numpy path", file=sys.stderr)
        return None
