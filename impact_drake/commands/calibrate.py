"""`impact-drake calibrate`: learn the impact from the robot's own impacts, in
the loop that will use it, and write the calibrated form's scenario overlay."""

import json
import sys
from pathlib import Path

from impact_drake.commands.common import (
    UsageError, add_set_argument, LoadCommandScenario, scenario_outputs)
from impact_drake.output import OutputPath
from impact_drake.impact.calibrated_impulses import MIN_IMPACTS
from impact_drake.scenario.calibrated_set import MAX_RECORDED_IMPACTS

#: The default number of calibration impacts.
DEFAULT_IMPACTS = 6


def add_parser(sub):
    parser = sub.add_parser(
        "calibrate",
        help="fit the calibrated form's impulse set to impacts in the scenario's own loop",
        description="Runs N impacts in the scenario's own closed loop (its impact-aware QP "
                    "with the robust form's rows, Franka's rate limiter, its detector and "
                    "switch) at the impact posture, at speeds evenly spaced over 0.5 to 1 x "
                    "the lower of the robust and predicted forms' model limits; measures "
                    "each one's whole-contact impulse (the force sensor), contact speed "
                    "(the joint encoders) and verdict; fits the impulse along the normal, "
                    "the tangential direction and their cross product as offset + slope x "
                    "speed with a margin from the spread, valid up to 1.5 x the fastest "
                    "calibration speed (docs/calibration.md). Writes OUT/calibration.yaml, "
                    "a scenario overlay with controller.form: calibrated, and "
                    "OUT/calibration.json, all or none.")
    parser.add_argument("scenario", help="scenario YAML with the impact-aware QP, e.g. "
                                         "diagrams/experiment1_predicted.yaml")
    parser.add_argument("--impacts", type=int, default=DEFAULT_IMPACTS, metavar="N",
                        help=f"calibration impacts, {MIN_IMPACTS} to {MAX_RECORDED_IMPACTS} "
                             f"(default {DEFAULT_IMPACTS}; 3-10 s each)")
    add_set_argument(parser)
    parser.add_argument("--out", default="out/calibration",
                        help="output directory (default: out/calibration)")
    parser.add_argument("--json", action="store_true",
                        help="print calibration.json on standard output instead of the table")
    parser.set_defaults(func=run)


def run(args):
    from impact_drake.calibration.study import RunCalibration, calibration_table
    from impact_drake.scene import MakeScene

    if not MIN_IMPACTS <= args.impacts <= MAX_RECORDED_IMPACTS:
        raise UsageError(f"--impacts must be in [{MIN_IMPACTS}, {MAX_RECORDED_IMPACTS}] (the "
                         f"fit's line and its spread need {MIN_IMPACTS}), got {args.impacts}")
    scenario = LoadCommandScenario(
        args, lacks="no single impact posture; calibrate each arm's scenario on its own")
    from impact_drake.scenario import ImpactAwareQpConfig
    if not (isinstance(scenario.controller, ImpactAwareQpConfig)
            and scenario.controller.impact_aware):
        raise UsageError(f"scenario '{args.scenario}': the calibrated form needs the "
                         "impact-aware QP (controller: !ImpactAwareQpConfig with "
                         "impact_aware: true)")
    out = OutputPath("--out", args.out)
    outputs = scenario_outputs(args.scenario, scenario)
    overlay_path = outputs.File("--out", out / "calibration.yaml")
    json_path = outputs.File("--out", out / "calibration.json")
    with outputs.Writing() as staged:
        calibration = RunCalibration(str(Path(args.scenario).resolve()), tuple(args.overrides),
                                     scenario, MakeScene(scenario), args.impacts)
        staged.WriteText(overlay_path, calibration.overlay)
        staged.WriteJson(json_path, calibration.report)
    for warning in calibration.report["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    if args.json:
        print(json.dumps(calibration.report, indent=2))
    else:
        print(calibration_table(calibration.report), end="")
    stream = sys.stderr if args.json else sys.stdout
    print(f"Overlay: {overlay_path}\nResults: {json_path}", file=stream)
    return 0
