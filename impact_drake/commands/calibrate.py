"""`impact-drake calibrate`: learn the impact from the robot's own impacts, in
the loop that will use it, and write the calibrated form's scenario overlay."""

import json
import sys
from pathlib import Path

from impact_drake.commands.common import (
    UsageError, add_set_argument, LoadCommandScenario, scenario_outputs)
from impact_drake.dual_arm.kind import DUAL_ARM
from impact_drake.dual_arm.scenario import IsDualArmScenarioFile
from impact_drake.scenario import ImpactAwareQpConfig
from impact_drake.scene import MakeScene
from impact_drake.output import OutputPath
from impact_drake.impact.calibrated_impulses import MIN_IMPACTS
from impact_drake.scenario.calibrated_set import MAX_RECORDED_IMPACTS

#: The default number of calibration impacts, and of hits when learning online.
DEFAULT_IMPACTS, DEFAULT_HITS = 6, 12


def add_parser(sub):
    parser = sub.add_parser(
        "calibrate",
        help="fit the calibrated form's impulse set to impacts in the scenario's own loop",
        description="Runs N impacts in the scenario's own closed loop (from its start, its "
                    "impact-aware QP with the robust form's rows and the approach held to "
                    "the calibration speed, Franka's rate limiter, its detector and switch), "
                    "at speeds evenly spaced over 0.5 to 1 x the lower of the robust and "
                    "predicted forms' model limits at the impact posture; measures each "
                    "one's whole-contact impulse (the force sensor), contact speed (the "
                    "joint encoders) and verdict, and stops, writing nothing, at an impact "
                    "that breaks a bound; fits the impulse along the normal, "
                    "the tangential direction and their cross product as offset + slope x "
                    "speed with a margin from the spread, valid up to 1.5 x the fastest "
                    "calibration speed (docs/calibration.md). Writes OUT/calibration.yaml, "
                    "a scenario overlay with controller.form: calibrated, and "
                    "OUT/calibration.json, all or none. A scenario with "
                    "controller.calibration: online learns instead: N hits of the same spot, "
                    "the set refitted after each, a mismatch sending the next hit back to "
                    "the predicted set; it writes OUT/learning.json, OUT/learning.png (with "
                    "the closed-loop oracle's safe speed) and the last set's "
                    "OUT/calibration.yaml. A dual-arm scenario calibrates both palms in N "
                    "grabs of its own loop (dual_arm.max_approach_speed holding both), one "
                    "set per arm, the overlay setting dual_arm.form: calibrated.")
    parser.add_argument("scenario", help="scenario YAML with the impact-aware QP, e.g. "
                                         "diagrams/experiment1_predicted.yaml")
    parser.add_argument("--impacts", type=int, default=None, metavar="N",
                        help=f"calibration impacts (online: hits), {MIN_IMPACTS} to "
                             f"{MAX_RECORDED_IMPACTS} (default {DEFAULT_IMPACTS}, online "
                             f"{DEFAULT_HITS}; 3-10 s each)")
    add_set_argument(parser)
    parser.add_argument("--out", default="out/calibration",
                        help="output directory (default: out/calibration)")
    parser.add_argument("--json", action="store_true",
                        help="print calibration.json (online: learning.json) on standard "
                             "output instead of the table")
    parser.set_defaults(func=run)


def run(args):
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.calibration import dual_arm as dual_arm_study, study

    dual_arm = IsDualArmScenarioFile(args.scenario)
    scenario = LoadCommandScenario(args, DUAL_ARM if dual_arm else None,
                                   lacks="no single impact posture to calibrate")
    config = scenario.dual_arm if dual_arm else scenario.controller
    if not (dual_arm or isinstance(config, ImpactAwareQpConfig)) or not config.impact_aware:
        raise UsageError(f"scenario '{args.scenario}': the calibrated form needs the "
                         "impact-aware QP (" + ("dual_arm.impact_aware: true" if dual_arm else
                                                "controller: !ImpactAwareQpConfig with "
                                                "impact_aware: true") + ")")
    online = not dual_arm and config.calibration == "online"
    impacts = (DEFAULT_HITS if online else DEFAULT_IMPACTS) if args.impacts is None \
        else args.impacts
    if not MIN_IMPACTS <= impacts <= MAX_RECORDED_IMPACTS:
        raise UsageError(f"--impacts must be in [{MIN_IMPACTS}, {MAX_RECORDED_IMPACTS}] (the "
                         f"fit's line and its spread need {MIN_IMPACTS}), got {impacts}")
    study.overrides_mapping(args.overrides)  # each one recordable in calibration.yaml
    out = OutputPath("--out", args.out)
    outputs = scenario_outputs(args.scenario, scenario)
    paths = {name: outputs.File("--out", out / name) for name in (
        ("learning.json", "calibration.yaml") if online
        else ("calibration.yaml", "calibration.json"))}
    if online:
        paths["plots"] = outputs.Directory("--out", out)
    path, overrides = str(Path(args.scenario).resolve()), tuple(args.overrides)
    with outputs.Writing() as staged:
        if online:
            report, table = _Learn(staged, paths, path, overrides, scenario,
                                   MakeScene(scenario), impacts)
        else:
            calibration = (
                dual_arm_study.RunDualArmCalibration(path, overrides, scenario, impacts)
                if dual_arm else
                study.RunCalibration(path, overrides, scenario, MakeScene(scenario), impacts))
            staged.WriteText(paths["calibration.yaml"], calibration.overlay)
            staged.WriteJson(paths["calibration.json"], calibration.report)
            report, table = calibration.report, study.calibration_table(calibration.report)
    for warning in report.get("warnings", ()):
        print(f"warning: {warning}", file=sys.stderr)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(table, end="")
    stream = sys.stderr if args.json else sys.stdout
    for name, file in paths.items():
        print(f"{name}: {file / 'learning.png' if name == 'plots' else file}", file=stream)
    return 0


def _Learn(staged, paths, path, overrides, scenario, scene, hits) -> tuple:
    """Runs the online learning and stages its files; returns (its report,
    its table)."""
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.calibration.learning import RunOnlineLearning, learning_table
    from impact_drake.calibration.plots import PlotLearning
    from impact_drake.calibration.study import CalibrationOverlay
    learning, config = RunOnlineLearning(path, overrides, scenario, scene, hits)
    staged.WriteText(paths["calibration.yaml"],
                     CalibrationOverlay(path, overrides, scenario, config))
    staged.WriteJson(paths["learning.json"], learning)
    with staged.Directory(paths["plots"]) as staging:
        PlotLearning(learning, staging / "learning.png")
    return learning, learning_table(learning)
