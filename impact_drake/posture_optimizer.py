"""The impact posture with the highest model speed limit: a search over the
arm's self-motion at a scenario's contact point, normal and tool orientation
(the 1-D null space of the 7-joint arm under the tool's 6 pose constraints),
for one form of the impact-aware constraints (form_limits.FORMS).

Walker (1994) chose impact configurations of redundant arms by their
impulse; Khatib (1995) by the effective mass along the contact direction.
Here the measure is the form's own one-tick limit (QP paper eqs. 29-30 at the
pre-impact state, form_limits.CalcFeasibleSpeedLimits), which counts the
effective mass, friction, restitution and every joint's torque and velocity
bound together.

The search is gradient-free and multistart: every branch of the self-motion
found (postures.TraceImpactSelfMotions: the scenario's, and the ones random
seeds project onto) is traced in TRACE_STEP steps, the form's limit is
evaluated at every SEARCH_STRIDE-th feasible traced posture
(postures.PostureCheck: joint margins, wall clearance, self-collision), and
the best one is refined by a golden-section search along the curve between
its two evaluated neighbours. Every candidate is an IK solution to
postures.IK_TOLERANCE of the tool pose.

The tool's rotation about the normal is not searched: the tool's axis is
joint 7's (the hemispherical tip sits on it), so a roll about the normal is
joint 7 alone, whose torque an impulse at the tip cannot load; it moved the
robust limit at Experiment 1's posture by 0.03 % over 0.5 rad.
"""

from dataclasses import dataclass

import numpy as np

from impact_drake.form_limits import CalcFeasibleSpeedLimits
from impact_drake.postures import (
    BRANCH_SEEDS, ContactTarget, ImpactPosture, ImpactPostureSolver, ImpactTarget,
    PostureCheck, PostureError, TraceImpactSelfMotions, TraceSelfMotion)
from impact_drake.robot import joint_velocity_limits
from impact_drake.scenario import ResolvePolyhedronParameters
from impact_drake.verdict import impact_bounds

#: The form's limit is evaluated at every SEARCH_STRIDE-th traced posture
#: (2 x postures.TRACE_STEP = 0.04 rad apart), the refinement between the
#: best one's evaluated neighbours.
SEARCH_STRIDE = 2

#: Golden-section iterations of the refinement (the bracket, 4 traced steps,
#: shrinks to 0.618^n of itself: 1e-7 rad at 30).
REFINE_ITERATIONS = 30


class FormLimit:
    """The model limit (m/s) of one form at a posture, on the controller's
    model, at the wall normal; the polyhedron, bounds and limits read once."""

    def __init__(self, scenario, solver: ImpactPostureSolver, model, normal_W, form: str):
        self._solver, self._model, self.form = solver, model, form
        self._normal = np.asarray(normal_W, float)
        self._parameters = ResolvePolyhedronParameters(scenario)
        self._bounds = np.asarray(impact_bounds(scenario).impulsive_torque_bounds, float)
        self._velocity_limits = joint_velocity_limits(model.plant, model.robot)

    def __call__(self, q: np.ndarray) -> float:
        _, J6 = self._solver.ToolPose(q)
        kinematics = self._model.impact_model.Calc(q, np.zeros(len(q)))
        limits = CalcFeasibleSpeedLimits(kinematics, J6, self._normal, self._parameters,
                                         self._bounds, self._velocity_limits)
        return float(limits.limits[self.form].speed)


@dataclass(frozen=True)
class PostureProfile:
    """The form's limit along one traced branch: swivel angle (deg), limit
    (m/s, None where infeasible) and feasibility per evaluated posture."""
    branch: int
    swivel_deg: list
    speed: list
    feasible: list


@dataclass(frozen=True)
class ApproachStartPosture:
    """A scenario start for an impact posture: initial_q, its feasibility
    check, the impact posture the study finds from it (ImpactPosture) and
    that posture's form limit."""
    q: np.ndarray
    check: PostureCheck
    impact_q: np.ndarray
    impact_speed: float


@dataclass(frozen=True)
class OptimizedPosture:
    """The search's result: the best posture, its form limit, where it lies
    (branch, swivel), its feasibility check; the scenario posture's limit of
    the same form; the profiles; how many postures were evaluated; the
    scenario start that reaches it (ApproachStart)."""
    q: np.ndarray
    form: str
    speed: float
    branch: int
    swivel_deg: float
    check: PostureCheck
    scenario_speed: float
    profiles: list
    evaluations: int
    start: ApproachStartPosture


def _golden_section(objective, lo: float, hi: float, iterations: int) -> tuple[float, float]:
    """(x, f(x)) of the highest f found by golden-section search on [lo, hi]."""
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    fc, fd = objective(c), objective(d)
    for _ in range(iterations):
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = objective(c)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = objective(d)
    return (c, fc) if fc >= fd else (d, fd)


def OptimizeImpactPosture(scenario, scene, q_impact: np.ndarray, target: ContactTarget,
                          form: str = "predicted", seed: int = 0,
                          num_seeds: int = BRANCH_SEEDS) -> OptimizedPosture:
    """The feasible posture at q_impact's tool pose with the highest limit of
    `form` (see the module docstring) over the branches that `num_seeds`
    random seeds find (postures.TraceImpactSelfMotions); q_impact is the
    scenario's impact posture (postures.ImpactPosture)."""
    model = scene.controller_model
    solver = ImpactPostureSolver(model)
    limit = FormLimit(scenario, solver, model, target.normal_W, form)
    X_WT, _ = solver.ToolPose(q_impact)
    count = [0]

    def objective(q):
        if q is None or not solver.Check(q, target).feasible:
            return -np.inf
        count[0] += 1
        return limit(q)

    profiles, best = [], (-np.inf, None, None, None)
    for b, branch in enumerate(TraceImpactSelfMotions(solver, q_impact, seed, num_seeds)):
        evaluated = list(range(0, len(branch.postures), SEARCH_STRIDE))
        speeds = [objective(branch.postures[i]) for i in evaluated]
        profiles.append(PostureProfile(
            b, branch.swivel_deg[evaluated].tolist(),
            [s if np.isfinite(s) else None for s in speeds],
            [bool(np.isfinite(s)) for s in speeds]))
        k = int(np.argmax(speeds))
        if speeds[k] > best[0]:
            best = (speeds[k], b, evaluated[k], branch)
    if best[1] is None:
        raise PostureError("no posture along the self-motion at the contact point is "
                           "feasible (joint margins, wall clearance, self-collision)")
    speed, b, i, branch = best
    postures = branch.postures
    previous = postures[max(i - SEARCH_STRIDE, 0)]
    following = postures[min(i + SEARCH_STRIDE, len(postures) - 1)]

    def on_curve(t):
        """The IK posture nearest the chord point at t in [-1, 1] between the
        best posture's evaluated neighbours (through it at 0)."""
        seed_q = (postures[i] + t * (following - postures[i]) if t >= 0
                  else postures[i] - t * (previous - postures[i]))
        return solver.Solve(seed_q, X_WT.translation(), None, None, X_WT.rotation())

    t, refined = _golden_section(lambda t: objective(on_curve(t)), -1.0, 1.0,
                                 REFINE_ITERATIONS)
    q_best = on_curve(t) if refined > speed else postures[i]
    swivel = solver.SwivelAngle(q_best)
    swivel += 360.0 * np.round((branch.swivel_deg[i] - swivel) / 360.0)  # the profile's turn
    return OptimizedPosture(
        q=q_best, form=form, speed=max(refined, speed), branch=b, swivel_deg=float(swivel),
        check=solver.Check(q_best, target), scenario_speed=limit(q_impact),
        profiles=profiles, evaluations=count[0],
        start=ApproachStart(solver, np.asarray(scenario.initial_q, float), target, q_best,
                            limit))


def ApproachStart(solver: ImpactPostureSolver, initial_q: np.ndarray, target: ContactTarget,
                  q_best: np.ndarray, limit: FormLimit) -> ApproachStartPosture:
    """The initial_q of a scenario that meets `target` at q_best: the tool at
    q_best's orientation with its tip as far back along n as the scenario's
    `initial_q` puts it; of the feasible postures along that pose's
    self-motion (the branch the IK from q_best reaches), the one whose
    impact posture (the IK along the approach, as the study finds it) lands
    nearest q_best. The QP's posture task pulls toward initial_q, so it
    brings the arm near the same impact posture."""
    n = target.normal_W
    X_WT0, _ = solver.ToolPose(initial_q)
    X_WT, _ = solver.ToolPose(q_best)
    distance = n @ (X_WT0.translation() - target.point_W)
    q_back = solver.Solve(q_best, target.point_W + distance * n, None, None, X_WT.rotation())
    if q_back is None:
        raise PostureError(f"the optimised posture cannot back off {distance:.3f} m from the "
                           "wall inside the joint limits")
    best = None
    for q in TraceSelfMotion(solver, q_back).postures:
        check = solver.Check(q, target)
        if not check.feasible:
            continue
        start_target, R = ImpactTarget(solver, q, n, target.point_W)
        try:
            reached = ImpactPosture(solver, q, start_target, R)
        except PostureError:  # no IK from this start reaches the wall
            continue
        error = np.linalg.norm(reached - q_best)
        if best is None or error < best[0]:
            best = (error, q, check, reached)
    if best is None:
        raise PostureError(f"no feasible posture {distance:.3f} m back from the wall along "
                           "the optimised posture's self-motion")
    _, q, check, reached = best
    return ApproachStartPosture(q=q, check=check, impact_q=reached, impact_speed=limit(reached))
