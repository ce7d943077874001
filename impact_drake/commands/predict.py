"""`impact-drake predict`: the jump paper's three joint-velocity-jump predictions
(classical eq. 6, GM eq. 23, CRB eq. 21) at one robot configuration."""

import json

import numpy as np

from impact_drake.commands.common import (
    ParseImpactState, UsageError, add_impact_state_arguments, parse_vector)
from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.impulses import check_restitution
from impact_drake.impact.inverse_inertia import inverse_inertia_crb
from impact_drake.impact.metrics import condition_number, stick_coefficient
from impact_drake.impact.predictions import SingularConfigurationError, predict_jumps
from impact_drake.paths import DEFAULT_SCENARIO, shown_path
from impact_drake.scenario import resolve_model_path


def add_parser(sub):
    predict = sub.add_parser(
        "predict", help="joint-velocity-jump predictions at one configuration",
        description="Classical (eq. 6), GM (eq. 23) and CRB (eq. 21) predictions of the "
                    "impact-induced joint velocity jump. Every vector is in world "
                    "coordinates; write a value that starts with a minus sign as "
                    "--normal=-1,0,0.")
    add_impact_state_arguments(predict, DEFAULT_SCENARIO)
    predict.add_argument("--restitution", default="0",
                         help="coefficient of restitution in [0, 1] (default: 0)")
    predict.add_argument("--json", action="store_true", help="print JSON instead of a table")
    predict.set_defaults(func=run)


def run(args):
    restitution = parse_vector(args.restitution, 1, "--restitution")[0]
    try:
        check_restitution(restitution)
    except ImpactValueError:
        raise UsageError(f"--restitution must be in [0, 1], got {restitution:g}") from None
    state = ParseImpactState(args)
    scenario, scene, q, k = state.scenario, state.scene, state.q, state.kinematics
    plant, robot, velocity, normal = state.model.plant, state.model.robot, state.velocity, \
        state.normal
    if not float(normal @ velocity) < 0.0:
        raise UsageError(
            f"--velocity {velocity.tolist()} has n . v = {normal @ velocity:g} >= 0 along "
            f"the normal {normal.tolist()}: the tool is separating from the wall, "
            "there is no impact")
    W_crb = inverse_inertia_crb(k.mass, k.com_W, k.inertia_com_W, k.contact_point_W)
    try:
        p = predict_jumps(k.M, k.J, W_crb, normal, velocity, restitution)
    except SingularConfigurationError as error:
        raise UsageError(f"--q {q.tolist()} is a singular configuration: {error}") from None
    except ImpactValueError as error:  # the math's check of its input, e.g. an overflow
        raise UsageError(f"--velocity {velocity.tolist()}, --normal {normal.tolist()}: "
                         f"{error}") from None
    joints = k.actuated_velocity_indices
    data = {
        "scenario": shown_path(args.scenario),
        "q": q.tolist(),
        "model_directives": shown_path(resolve_model_path(scenario.directives)),
        "contact_body": scene.tool_body.name(),
        "contact_point_B": state.model.impact_model.p_BC.tolist(),
        "controller_model": state.model.name,
        "contact_point_W": k.contact_point_W.tolist(),
        "normal_W": normal.tolist(),
        "mass": k.mass,
        "com_W": k.com_W.tolist(),
        "cond_M": condition_number(k.M),
        "W_gm": p.W_gm.tolist(),
        "W_crb": p.W_crb.tolist(),
        "impulse_classical": p.impulse_classical.tolist(),
        "impulse_gm": p.impulse_gm.tolist(),
        "impulse_crb": p.impulse_crb.tolist(),
        "dq_classical": p.dq_classical[joints].tolist(),
        "dq_gm": p.dq_gm[joints].tolist(),
        "dq_crb": p.dq_crb[joints].tolist(),
        "stick_coefficient_crb": stick_coefficient(p.W_crb, normal),
    }
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        actuated_joints = [plant.get_joint_actuator(i).joint().name()
                           for i in plant.GetJointActuatorIndices(robot)]
        print(_table(data, velocity, restitution, actuated_joints))
    return 0


def _row(label, values, width=11, fmt="{:+.5f}"):
    return f"{label:<22}" + "".join(f"{fmt.format(x):>{width}}" for x in values)


def _table(data, velocity, restitution, joint_names):
    """The human-readable report of `data` (the JSON dict)."""
    n = np.asarray(data["normal_W"])
    lines = [
        f"scenario {data['scenario']}, controller model {data['controller_model']} "
        f"(directives {data['model_directives']})",
        f"contact body {data['contact_body']}, point B "
        f"{np.round(data['contact_point_B'], 4).tolist()}",
        _row("q (rad)", data["q"], width=9, fmt="{:+.3f}"),
        _row("contact point W (m)", data["contact_point_W"]),
        _row("normal W", data["normal_W"]),
        _row("velocity W (m/s)", velocity),
        f"v_n^- = {n @ velocity:+.5f} m/s, restitution {restitution:g}; CRB mass "
        f"{data['mass']:.4f} kg, COM W {np.round(data['com_W'], 4).tolist()}",
        f"cond(M) = {data['cond_M']:.4e}; stick coefficient (CRB, eq. 27) = "
        f"{data['stick_coefficient_crb']:.4f}",
        "",
        _row("impulse (N s)", ["x", "y", "z", "along n"], fmt="{}"),
    ]
    for name in ("classical", "gm", "crb"):
        impulse = np.asarray(data[f"impulse_{name}"])
        lines.append(_row(f"  {name}", [*impulse, n @ impulse]))
    lines += ["", _row("joint jump (rad/s)", ["classical", "gm", "crb"], width=13, fmt="{}")]
    for i, name in enumerate(joint_names):
        lines.append(_row(f"  {name}", [data[f"dq_{kind}"][i]
                                        for kind in ("classical", "gm", "crb")], width=13))
    return "\n".join(lines)
