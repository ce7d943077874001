"""The model's speed limits at one impact posture: the highest approach speed
each form of the impact-aware constraints admits in one tick (QP paper eqs.
29-30 at the pre-impact state), what binds it, and the effective masses.
Kind-neutral: a run's summary (both kinds) and the feasible-speed study read
it (CalcPostureLimits).

Every limit reads the controller's own model (`ControllerModel`); the
simulated plant's effective mass is an optional input, for comparison only.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.solvers import MathematicalProgram, Solve

from impact_drake.impact.inverse_inertia import inverse_inertia_gm
from impact_drake.impact.polyhedron import friction_cone_generators, vertex_coefficients
from impact_drake.impact.polyhedron_parameters import PolyhedronParameters
from impact_drake.impact.predicted_impulses import predicted_impulse_coefficients
from impact_drake.impact.predictions import task_space_jump_map
from impact_drake.impact.calibrated_impulses import CalibratedSet
from impact_drake.impact.speed_limits import (
    CALIBRATION_MAX_SPEED, QUANTITIES, SpeedLimit, effective_mass,
    frictionless_normal_coefficients, vertex_speed_limit)
from impact_drake.impact_point import CalcInverseInertia
from impact_drake.postures import ImpactPostureSolver
from impact_drake.robot import ImpactPointKinematics, joint_velocity_limits
from impact_drake.scenario import (
    ImpactAwareQpConfig, ResolveCalibratedSet, ResolvePolyhedronParameters)
from impact_drake.verdict import impact_bounds

#: The forms whose limits are reported, in table order.
FORMS = ("frictionless_normal", "robust", "lambda", "predicted")

#: The QP paper's Experiment 1 contact speed (Sec. 6.1, Figs. 3-4), m/s.
PAPER_SPEED = 0.175


@dataclass(frozen=True)
class PostureMaps:
    """The linear maps of eqs. 29-30 at one posture, per unit approach speed:
    torque J^T a / dt (n x 3), velocity J_dq (n x 3, eq. 15 with the form's W),
    the pre-impact joint velocity of a unit approach v1 (n,), and W_crb, W_gm."""
    torque_map: np.ndarray
    velocity_map: np.ndarray
    unit_approach_velocity: np.ndarray
    W_crb: np.ndarray
    W_gm: np.ndarray


@dataclass(frozen=True)
class FeasibleSpeedLimits:
    """What `CalcFeasibleSpeedLimits` returns (see `to_json` for the keys)."""
    effective_mass: dict
    limits: dict              # form -> SpeedLimit
    factors: dict
    paper: dict

    def to_json(self) -> dict:
        return {"effective_mass": dict(self.effective_mass),
                "limits": {form: limit.to_json() for form, limit in self.limits.items()},
                "factors": dict(self.factors), "paper": dict(self.paper)}


def CalcPostureMaps(kinematics: ImpactPointKinematics, tool_jacobian: np.ndarray,
                    normal: np.ndarray, parameters: PolyhedronParameters) -> PostureMaps:
    """The maps at `kinematics` (the controller model at the impact posture,
    at rest); v1 is the damped pseudo-inverse of the tool's 6-row Jacobian
    [J_w; J] (`tool_jacobian`) applied to the twist [0; -n]: the approach the
    QP commands, orientation held."""
    actuated = kinematics.actuated_velocity_indices
    J = kinematics.J
    W_crb, W_gm = CalcInverseInertia(kinematics, "crb"), inverse_inertia_gm(kinematics.M, J)
    W = W_crb if parameters.inverse_inertia == "crb" else W_gm
    twist = np.concatenate([np.zeros(3), -np.asarray(normal, float)])
    v1 = np.linalg.lstsq(tool_jacobian, twist, rcond=None)[0]
    return PostureMaps(torque_map=(J.T * parameters.peak_force_per_impulse)[actuated],
                       velocity_map=task_space_jump_map(J, W)[actuated],
                       unit_approach_velocity=v1[actuated], W_crb=W_crb, W_gm=W_gm)


#: How far below the largest |value| / bound at the lambda LP's optimum a row
#: still counts as at its bound (the LP solver's tolerance is about 1e-9).
BINDING_TOLERANCE = 1e-6


def LambdaSpeedLimit(maps: PostureMaps, W: np.ndarray, normal: np.ndarray, K: np.ndarray,
                     parameters: PolyhedronParameters, torque_bounds: np.ndarray,
                     velocity_limits: tuple) -> SpeedLimit:
    """The lambda form's limit (eqs. 29-30, 33 for one impulse K lambda): the
    LP max s over (s, lambda >= 0) with (1 + c_lo) s <= n^T W K lambda <=
    (1 + c_hi) s, |J_tau K lambda| <= tau_bar, v_lo <= s v1 + J_dq K lambda
    <= v_hi, K the generators of the cone (eq. 7). The binding row is the
    first (by joint, torques before velocities) within BINDING_TOLERANCE of
    the largest |value| / bound at the optimum."""
    n = np.asarray(normal, float)
    c_lo, c_hi = parameters.restitution
    reach = n @ W @ K
    tau_K, dq_K = maps.torque_map @ K, maps.velocity_map @ K
    v1 = maps.unit_approach_velocity
    lo, hi = (np.asarray(x, float) for x in velocity_limits)
    bounds = np.asarray(torque_bounds, float)
    prog = MathematicalProgram()
    s = prog.NewContinuousVariables(1, "s")
    lam = prog.NewContinuousVariables(K.shape[1], "lambda")
    x = np.concatenate([s, lam])
    prog.AddBoundingBoxConstraint(0.0, np.inf, x)
    planes = np.vstack([np.concatenate([[1.0 + c_lo], -reach]),
                        np.concatenate([[-(1.0 + c_hi)], reach])])
    prog.AddLinearConstraint(planes, np.full(2, -np.inf), np.zeros(2), x)
    prog.AddLinearConstraint(np.hstack([np.zeros((len(bounds), 1)), tau_K]), -bounds, bounds, x)
    prog.AddLinearConstraint(np.hstack([v1[:, None], dq_K]), lo, hi, x)
    prog.AddLinearCost(-s[0])
    result = Solve(prog)
    if not result.is_success():
        return SpeedLimit(0.0, None, None)
    speed, lam_value = float(result.GetSolution(s[0])), result.GetSolution(lam)
    torque = tau_K @ lam_value
    velocity = speed * v1 + dq_K @ lam_value
    ratios = np.concatenate([np.abs(torque) / bounds,
                             np.where(velocity >= 0, velocity / hi, velocity / lo)])
    # The first of the rows at their bound: the LP's optimum often holds several
    # there, and which one is nearest is round-off.
    i = int(np.argmax(ratios >= ratios.max() - BINDING_TOLERANCE))
    return SpeedLimit(speed, i % len(bounds) + 1, QUANTITIES[i // len(bounds)])


def CalcFeasibleSpeedLimits(kinematics: ImpactPointKinematics, tool_jacobian: np.ndarray,
                            normal: np.ndarray, parameters: PolyhedronParameters,
                            torque_bounds: np.ndarray, velocity_limits: tuple,
                            plant_effective_mass: float | None = None,
                            calibrated: CalibratedSet | None = None) -> FeasibleSpeedLimits:
    """Each form's limit at the posture of `kinematics` (the controller model):

      - frictionless_normal: eq. 12's normal impulse with c_lo and the
        polyhedron's W (no friction, no restitution plane);
      - robust: every vertex of the polyhedron (eq. 12);
      - lambda: the LP of LambdaSpeedLimit;
      - predicted: every impulse of predicted_impulse_coefficients;
      - calibrated, given a `calibrated` set: every impulse of it (its offset
        box plus s times its slope box), and at most its max_speed (binding
        CALIBRATION_MAX_SPEED there).

    `factors`: robust = frictionless_normal / (restitution x friction), where
    restitution is the frictionless limit at c_lo over that at c_hi and
    friction the frictionless c_hi limit over the robust one; effective_mass
    is m_W / m_gm (the polyhedron's W against W_gm). `paper`: PAPER_SPEED and
    the frictionless normal effective mass it implies here at c 0 and 0.3."""
    n = np.asarray(normal, float)
    maps = CalcPostureMaps(kinematics, tool_jacobian, n, parameters)
    W = maps.W_crb if parameters.inverse_inertia == "crb" else maps.W_gm
    c_lo, c_hi = parameters.restitution

    def limit_of(coefficients, offsets=None):
        return vertex_speed_limit(coefficients, maps.torque_map, maps.velocity_map,
                                  maps.unit_approach_velocity, torque_bounds, velocity_limits,
                                  offsets)

    K = friction_cone_generators(n, None, parameters.friction, parameters.num_generators,
                                 parameters.approximation)
    limits = {
        "frictionless_normal": limit_of(frictionless_normal_coefficients(W, n, c_lo)),
        "robust": limit_of(vertex_coefficients(W, n, K, parameters.restitution)),
        "lambda": LambdaSpeedLimit(maps, W, n, K, parameters, torque_bounds, velocity_limits),
        "predicted": limit_of(predicted_impulse_coefficients(
            maps.W_crb, maps.W_gm, n, parameters.friction, parameters.restitution)),
    }
    if calibrated is not None:
        limit = limit_of(calibrated.per_speed_vertices(), calibrated.offset_vertices())
        limits["calibrated"] = (limit if limit.speed <= calibrated.max_speed else
                                SpeedLimit(calibrated.max_speed, None, CALIBRATION_MAX_SPEED))
    frictionless_hi = limit_of(frictionless_normal_coefficients(W, n, c_hi)).speed
    masses = {"crb": effective_mass(maps.W_crb, n), "gm": effective_mass(maps.W_gm, n),
              "plant": plant_effective_mass}
    factors = {"restitution": limits["frictionless_normal"].speed / frictionless_hi,
               "friction": frictionless_hi / limits["robust"].speed,
               "effective_mass": effective_mass(W, n) / masses["gm"]}
    # The frictionless normal torque is linear in m (1 + c) s: the mass at
    # which the paper's speed meets the same binding bound.
    per_mass_speed = limits["frictionless_normal"].speed * effective_mass(W, n) * (1.0 + c_lo)
    paper = {"speed": PAPER_SPEED,
             "implied_effective_mass": {f"c_r_{c:g}": per_mass_speed / (PAPER_SPEED * (1.0 + c))
                                        for c in (0.0, 0.3)}}
    return FeasibleSpeedLimits(effective_mass=masses, limits=limits, factors=factors,
                               paper=paper)


def PlantEffectiveMass(scene, q: np.ndarray) -> float | None:
    """1 / (n^T J M^-1 J^T n) of the simulated plant at q (drives included; an
    elastic plant's rotors are coordinates of their own, so its M holds them
    apart from the links), for comparison only; None when the plant's arm has
    other coordinates than q."""
    plant, robot = scene.plant, scene.robot
    if plant.num_positions(robot) != len(q):
        return None
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, robot, q)
    world = plant.world_frame()
    J = plant.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV,
                                                scene.tool_frame, np.zeros(3), world, world)
    n = scene.wall_normal_W
    Jn = n @ J
    return float(1.0 / (Jn @ np.linalg.solve(plant.CalcMassMatrix(context), Jn)))


def CalcPostureLimits(scenario, scene, q: np.ndarray) -> dict:
    """The model limits at posture q as a JSON-ready dict (limits.py's
    to_json keys), with the simulated plant's effective mass; the calibrated
    form's too when the scenario's controller has a calibrated_set."""
    model = scene.controller_model
    config = scenario.controller
    calibrated = (ResolveCalibratedSet(config.calibrated_set)
                  if isinstance(config, ImpactAwareQpConfig) and config.calibrated_set
                  else None)
    solver = ImpactPostureSolver(model)
    _, J6 = solver.ToolPose(q)
    kinematics = model.impact_model.Calc(q, np.zeros(len(q)))
    limits = CalcFeasibleSpeedLimits(
        kinematics, J6, scene.wall_normal_W, ResolvePolyhedronParameters(scenario),
        np.asarray(impact_bounds(scenario).impulsive_torque_bounds, float),
        joint_velocity_limits(model.plant, model.robot), PlantEffectiveMass(scene, q),
        calibrated)
    return limits.to_json()
