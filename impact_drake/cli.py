"""impact-drake: the command-line front end.

  impact-drake simulate SCENARIO [--duration S] [--meshcat] [--record PATH.html]
                                 [--summary PATH.json] [--plots DIR]
  impact-drake predict ...       joint-velocity-jump predictions (the jump paper)
  impact-drake polyhedron ...    the impulse polyhedron and its projections
  impact-drake bench ...         timing figures
  impact-drake sweep ...         the 250-impact benchmark

Bad input prints `error: ...` and exits with code 2, without a traceback.
"""

import argparse
import json
import sys
from pathlib import Path

from impact_drake.scenario import LoadScenario, ScenarioError, scenario_name

EXIT_BAD_INPUT = 2


class UsageError(ValueError):
    """Bad command-line input; the message says which."""


def _write_json(path, data):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")
    return path


def MakeMeshcat():
    """A Meshcat server on a free local port (offline: no CDN, no network)."""
    from pydrake.geometry import Meshcat, MeshcatParams
    return Meshcat(MeshcatParams(port=0))


def cmd_simulate(args):
    from impact_drake.plots import WriteSimulationPlots
    from impact_drake.simulation import RunSimulation, Summarize

    scenario = LoadScenario(args.scenario)
    if args.duration is not None and not args.duration > 0:
        raise UsageError(f"--duration must be > 0, got {args.duration}")
    name = scenario_name(args.scenario)
    out = Path(args.out)
    record = Path(args.record) if args.record else out / f"{name}.html"
    summary_path = Path(args.summary) if args.summary else out / f"{name}.summary.json"
    plots_dir = Path(args.plots) if args.plots else out
    meshcat = MakeMeshcat()
    if args.meshcat:
        print(f"Meshcat (live): {meshcat.web_url()}", flush=True)
    print(f"Simulating {args.scenario} ...", file=sys.stderr)
    result = RunSimulation(scenario, meshcat=meshcat, duration=args.duration, record=True)
    summary = Summarize(result)
    record.parent.mkdir(parents=True, exist_ok=True)
    record.write_text(meshcat.StaticHtml())
    _write_json(summary_path, summary)
    plots = WriteSimulationPlots(result, plots_dir, name)
    print(f"real-time factor {summary['real_time_factor']:.2f}; impact detected: "
          f"{summary['impact_detected']}; impulse_W {[round(x, 4) for x in summary['impulse_W']]} N s; "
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
            import time
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 0


def build_parser():
    parser = argparse.ArgumentParser(
        prog="impact-drake",
        description="Impact-aware control of a Franka Panda in Drake.")
    sub = parser.add_subparsers(dest="command", required=True)

    simulate = sub.add_parser("simulate", help="run a scenario's simulation diagram")
    simulate.add_argument("scenario", help="scenario YAML, e.g. diagrams/experiment1.yaml")
    simulate.add_argument("--duration", type=float, help="simulated seconds (default: scenario's)")
    simulate.add_argument("--meshcat", action="store_true",
                          help="serve live Meshcat, print its URL, keep serving after the run")
    simulate.add_argument("--record", help="Meshcat replay HTML (default: OUT/<scenario>.html)")
    simulate.add_argument("--summary", help="summary JSON (default: OUT/<scenario>.summary.json)")
    simulate.add_argument("--plots", help="directory for PNG plots (default: OUT)")
    simulate.add_argument("--out", default="out", help="output directory (default: out)")
    simulate.set_defaults(func=cmd_simulate)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ScenarioError, UsageError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
