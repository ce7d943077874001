"""Impact postures on the controller's model: the posture at which a scenario's
tool meets the wall, the arm's self-motion through it (the 1-D null space of
the 7-joint arm at a fixed tool pose: 7 joints minus 6 task constraints), and
postures sampled along that self-motion with the same contact point, normal
and tool orientation.

Inverse kinematics by damped Gauss-Newton on the tool-tip frame (Nakamura and
Hanafusa 1986's damped least squares), inside the joint limits. The
self-motion is traced by predictor-corrector continuation: a step along the
null space of the tool's 6-row Jacobian, then the IK back onto the pose.
Along it the elbow's swivel angle (the arm angle of Kreutz-Delgado, Long and
Seraji 1992: the elbow's rotation about the shoulder-wrist line) says where a
posture is.

A posture is feasible (`PostureCheck`) with LIMIT_MARGIN from every joint
limit, every link (link_spheres.py's sphere model) WALL_CLEARANCE from the
wall (its collision boxes, or its plane), and no two spheres of a
self-collision pair closer than SELF_CLEARANCE.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Box
from pydrake.math import RotationMatrix

from impact_drake.errors import ImpactDrakeError
from impact_drake.link_spheres import LinkSphereModel, SphereClearances, WallBox
from impact_drake.robot import (
    CalcFramePoseAndJacobian, joint_limit_violations, joint_position_limits,
    orientation_error_W)
from impact_drake.scene import ControllerModel

#: IK tolerance on the tool-tip position (m) and on the axis or orientation (rad).
IK_TOLERANCE = 1e-9

#: Margin (rad) kept from every joint limit by a feasible posture (2.9 deg).
LIMIT_MARGIN = 0.05

#: Gap (m) kept between the wall and every link's spheres: about 3x the tip's
#: compression into the 8e4 N/m wall at the QP's 0.5 m/s reference with the
#: heaviest effective mass (14.5 kg), 0.5 sqrt(14.5 / 8e4) = 6.7 mm.
WALL_CLEARANCE = 0.02

#: Gap (m) kept between the spheres of a self-collision pair (the spheres
#: already enclose every vertex of the links' meshes).
SELF_CLEARANCE = 0.0

#: The self-motion's continuation step (joint-space norm, rad), and at most
#: this many steps each way (a self-motion loop is a few radians long).
TRACE_STEP = 0.02
MAX_TRACE_STEPS = 1500

#: Random seeds (uniform in the joint limits, numpy default_rng) projected
#: onto the tool pose to find the self-motion's other IK branches.
BRANCH_SEEDS = 32

_MAX_ITERATIONS = 200


class PostureError(ImpactDrakeError):
    """No impact posture: the IK did not converge inside the joint limits."""


@dataclass(frozen=True)
class PostureCheck:
    """Whether a posture is feasible (see the module docstring), with its
    smallest joint-limit margin (rad, and its joint, 1-based) and the sphere
    model's clearances."""
    joint_margin: float
    margin_joint: int
    clearances: SphereClearances

    @property
    def feasible(self) -> bool:
        return bool(self.joint_margin >= LIMIT_MARGIN
                    and self.clearances.wall >= WALL_CLEARANCE
                    and self.clearances.self >= SELF_CLEARANCE)

    def to_json(self) -> dict:
        c = self.clearances
        return {"feasible": self.feasible,
                "joint_margin_rad": self.joint_margin, "margin_joint": self.margin_joint,
                "wall_clearance_m": c.wall, "wall_body": c.wall_body,
                "self_clearance_m": c.self, "self_pair": list(c.self_pair),
                "required": {"joint_margin_rad": LIMIT_MARGIN,
                             "wall_clearance_m": WALL_CLEARANCE,
                             "self_clearance_m": SELF_CLEARANCE}}


@dataclass(frozen=True)
class ContactTarget:
    """Where the tool meets the wall: the contact point (world), the wall
    normal n (out of the wall), and the tool's axis in its own frame that
    points along -n (the approach direction); the wall's collision boxes
    when known (SceneWallBox), else its plane stands for it."""
    point_W: np.ndarray
    normal_W: np.ndarray
    tool_axis_T: np.ndarray
    wall_box: WallBox | None = None


def SceneWallBox(scenario, scene) -> WallBox | None:
    """The collision boxes of the scene's wall body (models/wall.sdf: a 0.6 m
    x 0.6 m x 0.02 m plate), posed where the directives weld it; None when
    one of its collision shapes is not a box. The wall's extent is scene
    geometry, like the wall point and normal the targets already take."""
    plant = scene.plant
    body = plant.GetBodyByName(scenario.wall_model,
                               plant.GetModelInstanceByName(scenario.wall_model))
    inspector = scene.scene_graph.model_inspector()
    X_WB = body.EvalPoseInWorld(plant.CreateDefaultContext())
    rotations, centres, half_sizes = [], [], []
    for geometry in plant.GetCollisionGeometriesForBody(body):
        shape = inspector.GetShape(geometry)
        if not isinstance(shape, Box):
            return None
        X_WG = X_WB @ inspector.GetPoseInFrame(geometry)
        rotations.append(X_WG.rotation().matrix())
        centres.append(X_WG.translation())
        half_sizes.append(np.array([shape.width(), shape.depth(), shape.height()]) / 2.0)
    return WallBox(tuple(rotations), tuple(centres), tuple(half_sizes)) if centres else None


class ImpactPostureSolver:
    """IK on the controller model's plant (a private context)."""

    def __init__(self, model: ControllerModel):
        self._model = model
        self._plant = model.plant
        self._context = model.plant.CreateDefaultContext()
        self._limits = joint_position_limits(model.plant, model.robot)
        # The Panda's sphere model and elbow bodies, built on first use (the
        # IK alone needs neither).
        self._spheres = None
        self._elbow_chain = None

    @property
    def limits(self) -> tuple:
        """The joint position limits (lo, hi)."""
        return self._limits

    def ToolPose(self, q: np.ndarray):
        """(X_WT, J6) of the tool-tip frame at q."""
        self._plant.SetPositions(self._context, self._model.robot, q)
        return CalcFramePoseAndJacobian(self._plant, self._context, self._model.tool_frame)

    def Check(self, q: np.ndarray, target: "ContactTarget") -> PostureCheck:
        """The posture's feasibility against the target's wall."""
        lo, hi = self._limits
        margins = np.minimum(q - lo, hi - q)
        if self._spheres is None:
            self._spheres = LinkSphereModel(self._plant, self._model.robot,
                                            self._model.impact_model.contact_body)
        self._plant.SetPositions(self._context, self._model.robot, q)
        return PostureCheck(float(margins.min()), int(np.argmin(margins)) + 1,
                            self._spheres.CalcClearances(self._context, target.normal_W,
                                                         target.point_W, target.wall_box))

    def SwivelAngle(self, q: np.ndarray) -> float:
        """The elbow's swivel angle (deg): the rotation of the elbow (link 4's
        origin) about the shoulder (link 2's) to wrist (link 7's) line, 0 with
        the elbow straight above the line (world +z; +x when the line is
        vertical), positive about the shoulder-to-wrist direction."""
        if self._elbow_chain is None:
            self._elbow_chain = [self._plant.GetBodyByName(name, self._model.robot)
                                 for name in ("panda_link2", "panda_link4", "panda_link7")]
        self._plant.SetPositions(self._context, self._model.robot, q)
        S, E, W = (body.EvalPoseInWorld(self._context).translation()
                   for body in self._elbow_chain)
        axis = (W - S) / np.linalg.norm(W - S)
        up = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
        ref = up - (up @ axis) * axis
        ref /= np.linalg.norm(ref)
        elbow = E - S
        return float(np.degrees(np.arctan2(np.cross(ref, elbow) @ axis, ref @ elbow)))

    def SelfMotionTangent(self, q: np.ndarray) -> np.ndarray:
        """A unit joint velocity that keeps the tool's pose (the null space of
        its 6-row Jacobian), oriented to raise the swivel angle."""
        _, J6 = self.ToolPose(q)
        t = np.linalg.svd(J6)[2][-1]
        step = 1e-4
        gain = self.SwivelAngle(q + step * t) - self.SwivelAngle(q - step * t)
        return t if (gain + 180.0) % 360.0 - 180.0 >= 0 else -t

    def Solve(self, q_seed: np.ndarray, point_W: np.ndarray, tool_axis_T: np.ndarray,
              axis_W: np.ndarray, R_WT: RotationMatrix | None = None) -> np.ndarray | None:
        """q with the tool tip at `point_W` and either the full orientation
        `R_WT` or (None) the tool axis `tool_axis_T` along `axis_W`; None when
        it does not converge to IK_TOLERANCE inside the joint limits."""
        q = np.array(q_seed, float)
        lo, hi = self._limits
        for _ in range(_MAX_ITERATIONS):
            X_WT, J6 = self.ToolPose(q)
            position_error = point_W - X_WT.translation()
            if R_WT is None:
                axis = X_WT.rotation() @ tool_axis_T
                rotation_error = np.cross(axis, axis_W)   # the small rotation taking axis to axis_W
                # Only the rotations normal to the axis matter (2 rows).
                basis = np.linalg.svd(np.eye(3) - np.outer(axis_W, axis_W))[0][:, :2].T
                rows, error = (np.vstack([basis @ J6[:3], J6[3:]]),
                               np.concatenate([basis @ rotation_error, position_error]))
            else:
                rows = J6
                error = np.concatenate([orientation_error_W(R_WT, X_WT.rotation()),
                                        position_error])
            if np.abs(error).max() < IK_TOLERANCE:
                return q if not joint_limit_violations(self._plant, self._model.robot, q) \
                    else None
            step = rows.T @ np.linalg.solve(rows @ rows.T + 1e-8 * np.eye(len(error)), error)
            q = np.clip(q + step, lo, hi)
        return None


def ImpactTarget(solver: ImpactPostureSolver, initial_q: np.ndarray, normal_W: np.ndarray,
                 wall_point_W: np.ndarray) -> tuple[ContactTarget, RotationMatrix]:
    """The contact target of a tool that starts at `initial_q` and approaches
    the wall along -n holding its orientation: the tip's projection onto the
    wall plane (through `wall_point_W`); with the initial orientation."""
    n = np.asarray(normal_W, float)
    X_WT0, _ = solver.ToolPose(initial_q)
    tip = X_WT0.translation()
    distance = n @ (tip - wall_point_W)
    if distance <= 0:
        raise PostureError(f"the tool tip is {-distance:.4f} m behind the wall face at "
                           "initial_q: no approach to meet it")
    R = X_WT0.rotation()
    return ContactTarget(point_W=tip - distance * n, normal_W=n,
                         tool_axis_T=R.inverse() @ (-n)), R


def ImpactPosture(solver: ImpactPostureSolver, initial_q: np.ndarray,
                  target: ContactTarget, R_WT: RotationMatrix) -> np.ndarray:
    """The posture at `target` with orientation R_WT, from `initial_q`."""
    q = solver.Solve(initial_q, target.point_W, target.tool_axis_T, -target.normal_W, R_WT)
    if q is None:
        raise PostureError(f"no posture reaches the contact point "
                           f"{np.round(target.point_W, 4).tolist()} inside the joint limits")
    return q


@dataclass(frozen=True)
class SelfMotion:
    """One IK branch of the self-motion at a tool pose: its postures in
    order (about TRACE_STEP apart), their swivel angles (deg, unwrapped so
    that the curve is continuous), and whether the branch closes on itself
    inside the joint limits (else it ends at a limit)."""
    postures: list
    swivel_deg: np.ndarray
    closed: bool


def _walk(solver: ImpactPostureSolver, q0: np.ndarray, sign: float) -> tuple[list, bool]:
    """The self-motion from q0 one way (sign +1: the swivel rising): the
    postures after q0, and whether it came back to q0."""
    X_WT, _ = solver.ToolPose(q0)
    out, q, previous = [], q0, sign * solver.SelfMotionTangent(q0)
    for k in range(MAX_TRACE_STEPS):
        t = solver.SelfMotionTangent(q)
        t = t if t @ previous >= 0 else -t
        q_next = solver.Solve(q + TRACE_STEP * t, X_WT.translation(), None, None,
                              X_WT.rotation())
        # None at a joint limit; a long or a stalled step left the branch.
        if q_next is None or not (0.25 * TRACE_STEP < np.linalg.norm(q_next - q)
                                  < 3.0 * TRACE_STEP):
            return out, False
        if k > 2 and np.linalg.norm(q_next - q0) < TRACE_STEP:
            return out, True
        out.append(q_next)
        q, previous = q_next, t
    return out, False


def TraceSelfMotion(solver: ImpactPostureSolver, q0: np.ndarray) -> SelfMotion:
    """The branch of the self-motion through q0 (q0's tool pose held), both
    ways from q0 until a joint limit or the loop closes."""
    q0 = np.asarray(q0, float)
    ahead, closed = _walk(solver, q0, +1.0)
    behind = [] if closed else _walk(solver, q0, -1.0)[0]
    postures = behind[::-1] + [q0] + ahead
    swivel = np.degrees(np.unwrap(np.radians([solver.SwivelAngle(q) for q in postures])))
    swivel += 360.0 * np.round((solver.SwivelAngle(q0) - swivel[len(behind)]) / 360.0)
    return SelfMotion(postures=postures, swivel_deg=swivel, closed=closed)


def TraceImpactSelfMotions(solver: ImpactPostureSolver, q_impact: np.ndarray,
                           seed: int = 0, num_seeds: int = BRANCH_SEEDS) -> list[SelfMotion]:
    """Every branch found of the self-motion at q_impact's tool pose: the
    branch through q_impact first, then each branch that one of `num_seeds`
    random postures (uniform in the joint limits, default_rng(seed)) projects
    onto by the IK and that no earlier branch passes within 2 TRACE_STEP of."""
    X_WT, _ = solver.ToolPose(q_impact)
    branches = [TraceSelfMotion(solver, q_impact)]
    rng = np.random.default_rng(seed)
    lo, hi = solver.limits
    for _ in range(num_seeds):
        q = solver.Solve(rng.uniform(lo, hi), X_WT.translation(), None, None, X_WT.rotation())
        if q is None or any(np.min(np.linalg.norm(np.array(b.postures) - q, axis=1))
                            < 2.0 * TRACE_STEP for b in branches):
            continue
        branches.append(TraceSelfMotion(solver, q))
    return branches


def SampleImpactPostures(solver: ImpactPostureSolver, q_impact: np.ndarray,
                         target: ContactTarget, count: int, seed: int,
                         num_seeds: int = BRANCH_SEEDS) -> list[np.ndarray]:
    """`count` postures at q_impact's tool pose (the contact point, normal
    and orientation), the first `q_impact` itself, the others spread over
    the whole self-motion (TraceImpactSelfMotions with `num_seeds`, every
    branch found): the
    feasible traced postures (PostureCheck) in order, stratified into
    count - 1 equal runs with one drawn uniformly from each
    (numpy.random.default_rng(seed)). PostureError when fewer feasible
    postures are traced."""
    feasible = [q for branch in TraceImpactSelfMotions(solver, q_impact, seed, num_seeds)
                for q in branch.postures if solver.Check(q, target).feasible]
    others = count - 1
    if len(feasible) < others:
        raise PostureError(f"found only {len(feasible)} feasible postures along the "
                           f"self-motion at the contact point, not {others}")
    rng = np.random.default_rng(seed)
    runs = np.linspace(0, len(feasible), others + 1)
    picks = np.minimum(np.floor(runs[:-1] + rng.uniform(0, 1, others) * np.diff(runs)),
                       len(feasible) - 1).astype(int)
    return [np.asarray(q_impact, float)] + [feasible[i] for i in picks]
