"""`impact-drake simulate` for a dual-arm scenario (a file with `dual_arm:`)."""

import math
import sys
from pathlib import Path

from impact_drake.commands.common import (
    MakeMeshcat, UsageError, check_output_file, make_output_directory, write_json)
from impact_drake.scenario import scenario_name


def run(args) -> int:
    from impact_drake.dual_arm.plots import WriteDualArmPlots
    from impact_drake.dual_arm.scenario import LoadDualArmScenario
    from impact_drake.dual_arm.simulation import RunDualArmSimulation
    from impact_drake.dual_arm.summary import SummarizeDualArm

    if getattr(args, "overrides", None):
        raise UsageError("--set is not supported for dual-arm scenarios; write an overlay "
                         "file with `base:` instead")
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise UsageError(f"--duration must be finite and > 0, got {args.duration}")
    scenario = LoadDualArmScenario(args.scenario)
    name, out = scenario_name(args.scenario), Path(args.out)
    record = (check_output_file(args.record, "--record") if args.record
              else check_output_file(out / f"{name}.html", "--out"))
    summary_path = (check_output_file(args.summary, "--summary") if args.summary
                    else check_output_file(out / f"{name}.summary.json", "--out"))
    plots_dir = (make_output_directory(args.plots, "--plots") if args.plots
                 else make_output_directory(out, "--out"))
    meshcat = MakeMeshcat()
    print(f"Simulating {args.scenario} (dual arm) ...", file=sys.stderr)
    result = RunDualArmSimulation(scenario, meshcat=meshcat, duration=args.duration,
                                  record=True)
    summary = SummarizeDualArm(result)
    record.write_text(meshcat.StaticHtml())
    write_json(summary_path, summary)
    plots = WriteDualArmPlots(result, plots_dir, name, summary)
    for contact in summary["contacts"]:
        print(f"{contact['name']}: impact at {contact['impact_time']} s, approach speed "
              f"{contact.get('approach_speed_at_impact')} m/s, impulse {contact['impulse_W']} "
              f"N s, inside polyhedron: {contact['impulse_inside_polyhedron']}")
    print(f"impact time difference {summary['impact_time_difference']} s; box lifted "
          f"{summary['box_lift_height']:.3f} m, held: {summary['box_held']}")
    print(f"Meshcat replay: {record}")
    print(f"Summary:        {summary_path}")
    for plot in plots:
        print(f"Plot:           {plot}")
    return 0
