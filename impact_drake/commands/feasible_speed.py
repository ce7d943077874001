"""`impact-drake feasible-speed`: how fast may the arm hit this wall, and what
limits it (the model limit of each form against the simulated safe speed)."""

import json
import os
import sys
from pathlib import Path

from impact_drake.commands.common import (
    UsageError, add_set_argument, check_batch_arguments, LoadCommandScenario, scenario_outputs)
from impact_drake.form_limits import FORMS
from impact_drake.output import OutputPath
from impact_drake.scenario import ImpactAwareQpConfig

#: The forms --optimize-posture can maximise (form_limits.FORMS less the
#: frictionless normal, a reference figure rather than a controller form).
OPTIMIZED_FORMS = tuple(form for form in FORMS if form != "frictionless_normal")

#: The overlay --optimize-posture writes into --out.
OVERLAY_NAME = "optimized_posture.yaml"

#: Most postures a study takes (each one a scan of 12 and a bisection of about
#: 8 impacts per oracle).
MAX_POSTURES = 500


def add_parser(sub):
    parser = sub.add_parser(
        "feasible-speed",
        help="the highest safe contact speed per controller form and what limits it",
        description="At the scenario's impact posture (the tool meets the wall along its "
                    "approach), each form's one-tick limit of eqs. 29-30 on the "
                    "controller's model (frictionless normal, robust, lambda, predicted), "
                    "its binding constraint, the effective masses, and the simulated safe "
                    "speed: the highest commanded approach speed whose simulated impact "
                    "keeps every measured impulsive torque and post-impact joint velocity "
                    "within bounds, below which every scanned speed is safe (a scan of 12 "
                    "speeds, then bisection to 2 percent, on Dask), in the closed loop of the "
                    "controller under test (its QP, rate limiter, detector and switch, the "
                    "aware rows replaced by the commanded speed) and, for a QP scenario, "
                    "the reference controller's baseline beside it. Efficiency: a form's "
                    "limit over an oracle's safe speed. Writes "
                    "OUT/feasible_speed.json; with --postures also OUT/table.md and "
                    "OUT/feasible_speed.png; with --optimize-posture also OUT/table.md, "
                    f"OUT/posture_profile.png and OUT/{OVERLAY_NAME}, an overlay of the "
                    "scenario that starts the arm so that it meets the wall at the "
                    "optimised posture.")
    parser.add_argument("scenario", help="scenario YAML, e.g. diagrams/experiment1.yaml")
    add_set_argument(parser)
    parser.add_argument("--postures", type=int, default=1, metavar="N",
                        help="N postures with the same contact point, normal and tool "
                             "orientation, spread over the arm's whole self-motion (default "
                             "1: the scenario's impact posture only)")
    parser.add_argument("--optimize-posture", action="store_true",
                        help="search the self-motion at the contact point for the feasible "
                             "posture (joint margins, wall clearance, no self-collision) with "
                             "the highest model limit of --form, simulate it with both "
                             f"oracles and write OUT/{OVERLAY_NAME}")
    parser.add_argument("--form", choices=OPTIMIZED_FORMS, default="predicted",
                        help="the form whose limit --optimize-posture maximises "
                             "(default: predicted)")
    parser.add_argument("--braking", action="store_true",
                        help="also the braking oracle at the scenario's posture: its own start "
                             "and reference velocity, braking in its aware zone to the "
                             "commanded contact speed as its form brakes (a QP scenario; "
                             "its slow approaches take a few minutes)")
    parser.add_argument("--jobs", type=int, default=None,
                        help="local worker processes (default: all cores)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="a running Dask scheduler (tcp://host:8786) to send the impacts to")
    parser.add_argument("--out", default="out/feasible_speed",
                        help="output directory (default: out/feasible_speed)")
    parser.add_argument("--no-simulation", action="store_true",
                        help="the model limits only, without the simulated safe speed")
    parser.add_argument("--json", action="store_true",
                        help="print the JSON on standard output instead of the table")
    parser.set_defaults(func=run, repetitions=None)


def run(args):
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.feasible_speed.plots import PlotFeasibleSpeeds, PlotPostureProfile
    from impact_drake.feasible_speed.study import FormatFeasibleSpeedTable, RunFeasibleSpeedStudy

    jobs = check_batch_arguments(args)
    if not 1 <= args.postures <= MAX_POSTURES:
        raise UsageError(f"--postures must be in [1, {MAX_POSTURES}], got {args.postures}")
    scenario = LoadCommandScenario(  # checks the file and every --set first
        args, lacks="no single impact posture; each contacts[] entry of a dual-arm summary "
                    "(impact-drake simulate) carries its arm's feasible_speed block")
    if args.form != "predicted" and not args.optimize_posture:
        raise UsageError(f"--form {args.form} needs --optimize-posture")
    if args.braking and args.no_simulation:
        raise UsageError("--braking simulates the braking approach: it cannot go with "
                         "--no-simulation")
    if args.braking and not isinstance(scenario.controller, ImpactAwareQpConfig):
        raise UsageError(f"--braking needs an impact-aware QP scenario (its aware zone and "
                         f"reference velocity); '{args.scenario}' runs the reference controller")
    out = OutputPath("--out", args.out)
    outputs = scenario_outputs(args.scenario, scenario)
    json_path = outputs.File("--out", out / "feasible_speed.json")
    tables = args.postures > 1 or args.optimize_posture
    table_path = outputs.File("--out", out / "table.md") if tables else None
    plots_dir = outputs.Directory("--out", out) if tables else None
    overlay_path = outputs.File("--out", out / OVERLAY_NAME) if args.optimize_posture else None
    path = str(Path(args.scenario).resolve())
    with outputs.Writing() as staged:
        study = RunFeasibleSpeedStudy(path, tuple(args.overrides), args.postures,
                                      num_workers=jobs, scheduler=args.scheduler,
                                      simulate=not args.no_simulation,
                                      optimize_form=args.form if args.optimize_posture
                                      else None, braking=args.braking)
        study["scenario"] = args.scenario
        if overlay_path is not None:
            study["optimized_posture"]["overlay"]["file"] = str(overlay_path)
            staged.WriteText(overlay_path, OptimizedPostureOverlay(
                path, overlay_path, args.overrides, study["optimized_posture"]))
        table = FormatFeasibleSpeedTable(study)
        staged.WriteJson(json_path, study)
        if table_path is not None:
            staged.WriteText(table_path, table)
            with staged.Directory(plots_dir) as staging:
                if args.postures > 1:
                    PlotFeasibleSpeeds(study, staging / "feasible_speed.png")
                if args.optimize_posture:
                    PlotPostureProfile(study, staging / "posture_profile.png")
    for warning in study["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    if args.json:
        print(json.dumps(study, indent=2))
    else:
        print(table, end="")
    print(f"Results: {json_path}", file=sys.stderr if args.json else sys.stdout)
    stream = sys.stderr if args.json else sys.stdout
    if table_path is not None:
        print(f"Table:   {table_path}", file=stream)
    if args.postures > 1:
        print(f"Plot:    {plots_dir / 'feasible_speed.png'}", file=stream)
    if overlay_path is not None:
        print(f"Plot:    {plots_dir / 'posture_profile.png'}\nOverlay: {overlay_path}",
              file=stream)
    return 0


def _nested(overrides) -> dict:
    """--set's "dotted.key=VALUE" entries as nested mappings of VALUE texts,
    a later entry replacing an earlier one of the same key (or a key inside a
    mapping an earlier one set whole)."""
    root = {}
    for override in overrides:
        key, _, value = override.partition("=")
        *parents, leaf = key.strip().split(".")
        node = root
        for name in parents:
            if not isinstance(node.get(name), dict):
                node[name] = {}
            node = node[name]
        node[leaf] = value.strip()
    return root


def _yaml_lines(mapping: dict, indent: str = "") -> list[str]:
    lines = []
    for key, value in mapping.items():
        if isinstance(value, dict):
            lines += [f"{indent}{key}:"] + _yaml_lines(value, indent + "  ")
        else:
            lines.append(f"{indent}{key}: {value}")
    return lines


def OptimizedPostureOverlay(scenario_path: str, overlay_path: Path, overrides,
                            block: dict) -> str:
    """The scenario overlay of --optimize-posture: `base:` the scenario
    (relative to the overlay), its --set overrides, and the initial_q from
    which the tool meets the wall at the optimised posture."""
    base = os.path.relpath(scenario_path, Path(overlay_path).resolve().parent)
    q = ", ".join(f"{x:.6f}" for x in block["overlay"]["initial_q"])
    return "\n".join([
        f"# Written by impact-drake feasible-speed --optimize-posture --form {block['form']}: "
        "the posture",
        f"# along the self-motion at the contact point with the highest {block['form']} "
        f"limit, {block['speed']:.4f} m/s",
        f"# against {block['scenario_speed']:.4f} at the scenario's posture. The arm starts "
        "as far from the wall as",
        "# the scenario's initial_q puts it, in the optimised posture's branch; the QP's "
        "posture task holds",
        "# it near there while the tool approaches along the normal.",
        f"base: {base}", *_yaml_lines(_nested(overrides)),
        f"initial_q: [{q}]", ""])
