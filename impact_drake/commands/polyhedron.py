"""`impact-drake polyhedron`: the impulse polyhedron (QP paper eq. 12) at one
robot configuration and pre-impact tool velocity, with its projections
(eqs. 13-18), in world coordinates."""

import json

import numpy as np

from impact_drake.commands.common import (
    ParseImpactState, UsageError, add_impact_state_arguments, parse_vector)
from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.impulses import SeparatingVelocityError
from impact_drake.impact.polyhedron import APPROXIMATIONS
from impact_drake.impact.projections import DEFAULT_IMPACT_DURATION, DEFAULT_PEAK_FACTOR, bounds
from impact_drake.impact.predictions import SingularConfigurationError
from impact_drake.paths import DEFAULT_SCENARIO, shown_path
from impact_drake.impact.polyhedron_parameters import (
    INVERSE_INERTIAS, PolyhedronParameterError, PolyhedronParameters)
from impact_drake.impact_point import CalcPolyhedronSnapshot
from impact_drake.scenario import ScenarioError, check_impact_duration

# The projections of PolyhedronProjections: JSON key, label, unit, equation.
PROJECTIONS = (
    ("velocity_jump_vertices", "contact velocity jump", "m/s", 13),
    ("force_vertices", "peak contact force", "N", 14),
    ("dq_vertices", "joint velocity jump", "rad/s", 15),
    ("torque_vertices", "impulsive joint torque", "N m", 16),
    ("com_velocity_vertices", "COM velocity jump", "m/s", 17),
    ("angular_momentum_vertices", "angular momentum jump", "kg m^2/s", 18),
)
JOINT_SPACE = ("dq_vertices", "torque_vertices")


def add_parser(sub):
    polyhedron = sub.add_parser(
        "polyhedron", help="the impulse polyhedron and its projections at one configuration",
        description="The impulse polyhedron X_iota (QP paper eq. 12: the discretised "
                    "friction cone, eq. 7, between the planes of restitution, eqs. 10-11) "
                    "and its projections (eqs. 13-18). Every vector is in world "
                    "coordinates; write a value that starts with a minus sign as "
                    "--velocity=-0.1,0,-0.15.")
    add_impact_state_arguments(polyhedron, DEFAULT_SCENARIO)
    polyhedron.add_argument("--friction", type=float,
                            help="Coulomb friction mu > 0 (default: the scenario wall's)")
    polyhedron.add_argument("--restitution", default="0,0.3",
                            help="coefficient of restitution range LO,HI in [0, 1] "
                                 "(default: %(default)s)")
    polyhedron.add_argument("--generators", type=int, default=8,
                            help="friction cone edges N_mu >= 3 (default: %(default)s)")
    polyhedron.add_argument("--approximation", choices=APPROXIMATIONS, default="outer",
                            help="cone polygon circumscribing (outer) or inscribed in "
                                 "(inner) the Coulomb cone (default: %(default)s)")
    polyhedron.add_argument("--inverse-inertia", choices=INVERSE_INERTIAS, default="crb",
                            help="W: composite rigid body (QP paper eq. 24, jump paper "
                                 "eq. 20) or J M^-1 J^T (jump paper eq. 22) "
                                 "(default: %(default)s)")
    polyhedron.add_argument("--peak-factor", type=float, default=DEFAULT_PEAK_FACTOR,
                            help="a in f <= a iota / dt, eq. 14 (default: %(default)s)")
    polyhedron.add_argument("--impact-duration", type=float, default=DEFAULT_IMPACT_DURATION,
                            help="dt in f <= a iota / dt, s (default: %(default)s)")
    polyhedron.add_argument("--json", action="store_true",
                            help="print JSON instead of a summary")
    polyhedron.set_defaults(func=run)


#: PolyhedronParameters field -> the flag that sets it.
_FLAGS = {"friction": "--friction", "restitution": "--restitution",
          "num_generators": "--generators", "approximation": "--approximation",
          "inverse_inertia": "--inverse-inertia", "peak_factor": "--peak-factor",
          "impact_duration": "--impact-duration"}


def _parameters(args, scenario):
    """The PolyhedronParameters the flags name (the scenario's friction unless
    --friction); UsageError naming the bad flag and value."""
    values = dict(
        friction=scenario.wall.friction if args.friction is None else args.friction,
        restitution=tuple(parse_vector(args.restitution, 2, "--restitution").tolist()),
        num_generators=args.generators, approximation=args.approximation,
        inverse_inertia=args.inverse_inertia, peak_factor=args.peak_factor,
        impact_duration=args.impact_duration)
    try:
        parameters = PolyhedronParameters(**values)
    except PolyhedronParameterError as error:
        raise UsageError(f"{_FLAGS[error.field]}: {error}") from None
    try:
        check_impact_duration("--impact-duration", args.impact_duration,
                              scenario.controller.control_period,
                              whose=" of the --scenario controller")
    except ScenarioError as error:
        raise UsageError(str(error)) from None
    return parameters


def run(args):
    state = ParseImpactState(args)
    parameters = _parameters(args, state.scenario)
    q, velocity, normal, kinematics = state.q, state.velocity, state.normal, state.kinematics
    try:
        snapshot = CalcPolyhedronSnapshot(kinematics, normal, velocity, parameters)
    except SeparatingVelocityError as error:
        raise UsageError(f"--velocity {velocity.tolist()}, normal {normal.tolist()}: "
                         f"{error}; there is no impact") from None
    except SingularConfigurationError as error:
        raise UsageError(f"--q {q.tolist()} is a singular configuration: {error}") from None
    except ImpactValueError as error:  # the math's check of its input: overflow, unbounded set
        raise UsageError(f"--velocity {velocity.tolist()}, --friction {parameters.friction:g}, "
                         f"--peak-factor {args.peak_factor:g}, --impact-duration "
                         f"{args.impact_duration:g}: {error}") from None
    poly = snapshot.polyhedron
    projections = snapshot.projections.as_dict()
    joints = kinematics.actuated_velocity_indices
    for name in JOINT_SPACE:
        projections[name] = np.asarray(projections[name])[:, joints].tolist()
    data = {
        "scenario": shown_path(args.scenario),
        "W": poly.W.tolist(),
        "normal_W": poly.normal.tolist(),
        "controller_model": state.model.name,
        "friction": poly.friction,
        "restitution": list(poly.restitution),
        "generators_W": poly.generators.T.tolist(),
        "vertices_W": poly.vertices.tolist(),
        "A": poly.A.tolist(),
        "b": poly.b.tolist(),
        **projections,
    }
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        print(_summary(data, poly, args))
    return 0


def _bounds_line(label, vertices, fmt="{:+.4f}"):
    lower, upper = bounds(vertices)
    return f"  {label:<42}" + "  ".join(f"[{fmt.format(lo)}, {fmt.format(hi)}]"
                                         for lo, hi in zip(lower, upper))


def _summary(data, poly, args):
    """The human-readable report: the set, then component-wise bounds (min, max
    over the vertices) of the impulse and of each projection."""
    c_lo, c_hi = poly.restitution
    lines = [
        f"scenario {data['scenario']}, controller model {data['controller_model']}",
        f"impulse polyhedron (QP paper eq. 12): {len(data['vertices_W'])} vertices "
        f"({poly.num_generators} cone edges x 2 planes of restitution), "
        f"{len(data['b'])} half-spaces",
        f"  friction mu = {poly.friction:g} ({poly.approximation}), c_r in [{c_lo:g}, {c_hi:g}], "
        f"W = W_{args.inverse_inertia}, a = {args.peak_factor:g}, "
        f"dt = {args.impact_duration:g} s",
        f"  n = {np.round(poly.normal, 4).tolist()}, v^- = {poly.v_minus.tolist()} m/s, "
        f"v_n^- = {poly.v_n:+.4f} m/s",
        "  W (1/kg) = " + "; ".join(
            " ".join(f"{x:+.4f}" for x in row) for row in poly.W),
        "component-wise bounds over the vertices [min, max], world x, y, z or joints 1..n:",
        _bounds_line("impulse (N s)", data["vertices_W"]),
    ]
    for key, label, unit, equation in PROJECTIONS:
        lines.append(_bounds_line(f"{label} ({unit}), eq. {equation}", data[key],
                                  fmt="{:+.3f}" if unit in ("N", "N m") else "{:+.4f}"))
    return "\n".join(lines)
