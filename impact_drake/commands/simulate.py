"""`impact-drake simulate`: run a scenario's diagram, write replay, summary, plots."""

import math
import sys
import time
from pathlib import Path

from impact_drake.commands.common import (
    MakeMeshcat, UsageError, add_set_argument, check_output_file, load_scenario,
    make_output_directory, write_json)
from impact_drake.scenario import scenario_name


def add_parser(sub):
    simulate = sub.add_parser(
        "simulate", help="run a scenario's simulation diagram",
        description="Runs the scenario's Diagram (headless unless --meshcat) and writes "
                    "the Meshcat replay OUT/<scenario>.html, the summary "
                    "OUT/<scenario>.summary.json (SI units) and PNG plots.")
    simulate.add_argument("scenario", help="scenario YAML, e.g. diagrams/experiment1.yaml")
    simulate.add_argument("--duration", type=float, help="simulated seconds (default: scenario's)")
    simulate.add_argument("--meshcat", action="store_true",
                          help="serve live Meshcat, print its URL, keep serving after the run")
    simulate.add_argument("--record", help="Meshcat replay HTML (default: OUT/<scenario>.html)")
    simulate.add_argument("--summary", help="summary JSON (default: OUT/<scenario>.summary.json)")
    simulate.add_argument("--plots", help="directory for PNG plots (default: OUT)")
    simulate.add_argument("--out", default="out", help="output directory (default: out)")
    add_set_argument(simulate)
    simulate.set_defaults(func=run)


def run(args):
    from impact_drake.impact_report import AnalyzeImpact
    from impact_drake.plots import WriteSimulationPlots
    from impact_drake.simulation import RunSimulation, Summarize

    from impact_drake.dual_arm.scenario import IsDualArmScenarioFile
    if IsDualArmScenarioFile(args.scenario):  # Experiment 2: two arms (dual_arm/)
        from impact_drake.dual_arm.command import run as run_dual_arm
        return run_dual_arm(args)
    scenario = load_scenario(args)
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise UsageError(f"--duration must be finite and > 0, got {args.duration}")
    name = scenario_name(args.scenario)
    out = Path(args.out)
    # Outputs are checked before simulating; each error names the flag that set the path.
    record = (check_output_file(args.record, "--record") if args.record
              else check_output_file(out / f"{name}.html", "--out"))
    summary_path = (check_output_file(args.summary, "--summary") if args.summary
                    else check_output_file(out / f"{name}.summary.json", "--out"))
    plots_dir = (make_output_directory(args.plots, "--plots") if args.plots
                 else make_output_directory(out, "--out"))
    meshcat = MakeMeshcat()
    if args.meshcat:
        print(f"Meshcat (live): {meshcat.web_url()}", flush=True)
    print(f"Simulating {args.scenario} ...", file=sys.stderr)
    result = RunSimulation(scenario, meshcat=meshcat, duration=args.duration, record=True)
    report = AnalyzeImpact(result)
    summary = Summarize(result, report)
    record.write_text(meshcat.StaticHtml())
    write_json(summary_path, summary)
    plots = WriteSimulationPlots(result, plots_dir, name, report, summary)
    print(f"real-time factor {summary['real_time_factor']:.2f}; impact detected: "
          f"{summary['impact_detected']}; impulse_W "
          f"{[round(x, 4) for x in summary['impulse_W']]} N s; "
          f"impact duration {summary['impact_duration'] * 1e3:.1f} ms; "
          f"peak force {summary['peak_contact_force']:.1f} N")
    print(f"Meshcat replay: {record}")
    print(f"Summary:        {summary_path}")
    for plot in plots:
        print(f"Plot:           {plot}")
    if args.meshcat:
        print(f"Serving Meshcat at {meshcat.web_url()} (the replay is loaded); "
              "press Ctrl-C to stop.", flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 0
