"""`impact-drake feasible-speed`: how fast may the arm hit this wall, and what
limits it (the model limit of each form against the simulated safe speed)."""

import json
import sys
from pathlib import Path

from impact_drake.commands.common import (
    UsageError, add_set_argument, check_batch_arguments, LoadCommandScenario, scenario_outputs)
from impact_drake.output import OutputPath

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
                    "OUT/feasible_speed.png.")
    parser.add_argument("scenario", help="scenario YAML, e.g. diagrams/experiment1.yaml")
    add_set_argument(parser)
    parser.add_argument("--postures", type=int, default=1, metavar="N",
                        help="N seeded tool-horizontal postures with the same contact point "
                             "and normal (default 1: the scenario's impact posture only)")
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
    from impact_drake.feasible_speed.plots import PlotFeasibleSpeeds
    from impact_drake.feasible_speed.study import FormatFeasibleSpeedTable, RunFeasibleSpeedStudy

    jobs = check_batch_arguments(args)
    if not 1 <= args.postures <= MAX_POSTURES:
        raise UsageError(f"--postures must be in [1, {MAX_POSTURES}], got {args.postures}")
    scenario = LoadCommandScenario(  # checks the file and every --set first
        args, lacks="no single impact posture; each contacts[] entry of a dual-arm summary "
                    "(impact-drake simulate) carries its arm's feasible_speed block")
    out = OutputPath("--out", args.out)
    outputs = scenario_outputs(args.scenario, scenario)
    json_path = outputs.File("--out", out / "feasible_speed.json")
    table_path = outputs.File("--out", out / "table.md") if args.postures > 1 else None
    plots_dir = outputs.Directory("--out", out) if args.postures > 1 else None
    path = str(Path(args.scenario).resolve())
    with outputs.Writing() as staged:
        study = RunFeasibleSpeedStudy(path, tuple(args.overrides), args.postures,
                                      num_workers=jobs, scheduler=args.scheduler,
                                      simulate=not args.no_simulation)
        study["scenario"] = args.scenario
        table = FormatFeasibleSpeedTable(study)
        staged.WriteJson(json_path, study)
        if table_path is not None:
            staged.WriteText(table_path, table)
            with staged.Directory(plots_dir) as staging:
                PlotFeasibleSpeeds(study, staging / "feasible_speed.png")
    for warning in study["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    if args.json:
        print(json.dumps(study, indent=2))
    else:
        print(table, end="")
    print(f"Results: {json_path}", file=sys.stderr if args.json else sys.stdout)
    if table_path is not None:
        print(f"Table:   {table_path}\nPlot:    {plots_dir / 'feasible_speed.png'}",
              file=sys.stderr if args.json else sys.stdout)
    return 0
