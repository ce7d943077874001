"""`impact-drake simulate`: run a scenario's diagram, write replay, summary, plots."""

import argparse
import dataclasses
import logging
import math
import select
import sys
import time
from pathlib import Path

from impact_drake.commands.common import (
    MakeMeshcat, UsageError, add_meshcat_host_argument, add_set_argument, LoadCommandScenario)
from impact_drake.output import OutputPath, OutputSet
from impact_drake.scenario import SaveScenario, scenario_name

#: The live Meshcat's default port (Drake's own first choice, MeshcatParams).
MESHCAT_PORT = 7000


def add_parser(sub):
    simulate = sub.add_parser(
        "simulate", help="run a scenario's simulation diagram",
        description="Runs the scenario's Diagram (headless unless --meshcat) and writes "
                    "the Meshcat replay OUT/<scenario>.html, the summary "
                    "OUT/<scenario>.summary.json (SI units) and PNG plots, all or none: "
                    "they are staged and renamed into place when every one is written.")
    simulate.add_argument("scenario", help="scenario YAML, e.g. diagrams/experiment1.yaml")
    simulate.add_argument("--duration", type=float, help="simulated seconds (default: scenario's)")
    simulate.add_argument("--meshcat", action="store_true",
                          help="serve live Meshcat on --meshcat-port and print its URL; the "
                               "run starts when a browser connects (see --meshcat-wait); "
                               "keep serving after the run")
    add_meshcat_host_argument(simulate)
    simulate.add_argument("--meshcat-port", type=int, default=MESHCAT_PORT, metavar="PORT",
                          help="port of the live Meshcat (default: %(default)s; 0 picks a "
                               "free one)")
    simulate.add_argument("--meshcat-wait", type=float, default=None, metavar="SECONDS",
                          help="with --meshcat, the longest wait for a browser before the "
                               "run starts (0: start at once; default: at a terminal until "
                               "a browser connects or Enter is pressed, else no wait)")
    simulate.add_argument("--record", help="Meshcat replay HTML (default: OUT/<scenario>.html)")
    simulate.add_argument("--no-record", action="store_true",
                          help="write no replay; without --meshcat no Meshcat server starts")
    simulate.add_argument("--summary", help="summary JSON (default: OUT/<scenario>.summary.json)")
    simulate.add_argument("--plots", help="directory for PNG plots (default: OUT)")
    simulate.add_argument("--out", default="out", help="output directory (default: out)")
    add_set_argument(simulate)
    simulate.set_defaults(func=run)


@dataclasses.dataclass
class SimulateOutputs:
    """The output paths of one `simulate` run, registered in `outputs`:
    the replay (None with --no-record), the summary JSON, the resolved
    scenario (OUT/<scenario>.scenario.yaml) and the plots' directory."""
    outputs: OutputSet
    record: Path | None
    summary: Path
    scenario: Path
    plots: Path


def PlanSimulateOutputs(args: argparse.Namespace, outputs: OutputSet) -> SimulateOutputs:
    """Checks --record/--no-record, --summary, --plots and --out (--duration
    is LoadCommandScenario's) and registers the outputs in `outputs` before
    anything is built; each
    error names its flag."""
    if args.record and args.no_record:
        raise UsageError(f"--record '{args.record}' and --no-record contradict each other")
    name = scenario_name(args.scenario)
    out = OutputPath("--out", args.out)
    record = None if args.no_record else (
        outputs.File("--record", args.record) if args.record
        else outputs.File("--out", out / f"{name}.html"))
    summary = (outputs.File("--summary", args.summary) if args.summary
               else outputs.File("--out", out / f"{name}.summary.json"))
    resolved = outputs.File("--out", out / f"{name}.scenario.yaml")
    plots = (outputs.Directory("--plots", args.plots) if args.plots
             else outputs.Directory("--out", out))
    return SimulateOutputs(outputs=outputs, record=record, summary=summary, scenario=resolved,
                           plots=plots)


def check_meshcat_flags(args: argparse.Namespace) -> None:
    """UsageError naming --meshcat-port (0 or 1024-65535, Meshcat's rule) or
    --meshcat-wait (a finite number >= 0) when it is out of range; a warning
    when either is given without --meshcat, where it does nothing."""
    if args.meshcat_port != 0 and not 1024 <= args.meshcat_port <= 65535:
        raise UsageError(f"--meshcat-port {args.meshcat_port} must be 0 (a free port) or "
                         "1024 to 65535")
    if args.meshcat_wait is not None and not 0.0 <= args.meshcat_wait < math.inf:
        raise UsageError(f"--meshcat-wait {args.meshcat_wait:g} must be a number of "
                         "seconds >= 0")
    if not args.meshcat and (args.meshcat_wait is not None
                             or args.meshcat_port != MESHCAT_PORT):
        print("warning: --meshcat-port and --meshcat-wait act only with --meshcat",
              file=sys.stderr)


def StartMeshcat(args: argparse.Namespace, paths: SimulateOutputs):
    """The Meshcat server the run needs (live with --meshcat on --meshcat-port,
    or on a free port to record the replay), else None; prints the live URL,
    and only with --meshcat (Drake's own 'listening' line is muted for a
    recording server, which dies with the run)."""
    if not args.meshcat:
        drake_log = logging.getLogger("drake")
        level = drake_log.level
        drake_log.setLevel(logging.WARNING)
        try:
            return MakeMeshcat(args.meshcat_host) if paths.record else None
        finally:
            drake_log.setLevel(level)
    meshcat = MakeMeshcat(args.meshcat_host, args.meshcat_port)
    print(f"Meshcat (live): {meshcat.web_url()}", flush=True)
    return meshcat


def WaitForBrowser(meshcat, timeout: float | None, stdin=None, poll: float = 0.1) -> str:
    """Holds the run until a browser has `meshcat` open ("browser"), Enter
    is pressed on `stdin` when it is a terminal ("key"), or `timeout`
    seconds pass ("timeout"; None: no limit). Says on stdout what it waits
    for and why it stopped waiting."""
    stdin = sys.stdin if stdin is None else stdin
    terminal = stdin is not None and not stdin.closed and stdin.isatty()
    print(f"Waiting for a browser at {meshcat.web_url()}"
          + (" (or press Enter)" if terminal else "")
          + ("" if timeout is None else f", at most {timeout:g} s")
          + " before the run starts ...", flush=True)
    deadline = None if timeout is None else time.monotonic() + timeout
    while meshcat.GetNumActiveConnections() == 0:
        left = poll if deadline is None else min(poll, deadline - time.monotonic())
        if left <= 0:
            print(f"No browser within {timeout:g} s; starting the run.", flush=True)
            return "timeout"
        if terminal and select.select([stdin], [], [], left)[0]:
            stdin.readline()
            print("Starting the run.", flush=True)
            return "key"
        if not terminal:
            time.sleep(left)
    print("A browser is connected; starting the run.", flush=True)
    return "browser"


def WaitBeforeLiveRun(args: argparse.Namespace, meshcat) -> str | None:
    """With --meshcat, WaitForBrowser for --meshcat-wait seconds; by default
    without limit at a terminal, and not at all when stdin is not one (a
    script or CI, where nobody can open a browser or press Enter)."""
    if not args.meshcat:
        return None
    timeout = args.meshcat_wait
    if timeout is None and not (sys.stdin is not None and not sys.stdin.closed
                                and sys.stdin.isatty()):
        print("Not waiting for a browser: stdin is not a terminal (--meshcat-wait SECONDS "
              "waits).", flush=True)
        return None
    return None if timeout == 0 else WaitForBrowser(meshcat, timeout)


def StageOutputs(staged, paths: SimulateOutputs, meshcat, summary: dict,
                 write_plots, resolved_scenario: str) -> list:
    """Stages the replay (unless --no-record), the summary, the resolved
    scenario's text and the PNGs that `write_plots(directory)` draws; returns
    the plots' final paths."""
    if paths.record is not None:
        staged.WriteText(paths.record, meshcat.StaticHtml())
    staged.WriteJson(paths.summary, summary)
    staged.WriteText(paths.scenario, resolved_scenario)
    with staged.Directory(paths.plots) as staging:
        return [paths.plots / path.name for path in write_plots(staging)]


def PrintOutputsAndServe(args: argparse.Namespace, paths: SimulateOutputs, plots: list,
                         meshcat) -> None:
    """Prints where the outputs went; with --meshcat keeps serving until Ctrl-C."""
    if paths.record is not None:
        print(f"Meshcat replay: {paths.record}")
    print(f"Summary:        {paths.summary}")
    print(f"Scenario:       {paths.scenario}")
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


def run(args):
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.registry import ScenarioKindOf

    kind = ScenarioKindOf(args.scenario)
    scenario = LoadCommandScenario(args, kind)
    name = scenario_name(args.scenario)
    check_meshcat_flags(args)
    paths = PlanSimulateOutputs(args, OutputSet(inputs=kind.Inputs(args.scenario, scenario)))
    warnings = kind.Check(scenario)
    for warning in warnings:
        print(f"warning: {warning}", file=sys.stderr)
    meshcat = StartMeshcat(args, paths)
    WaitBeforeLiveRun(args, meshcat)
    with paths.outputs.Writing() as staged:
        print(f"Simulating {args.scenario} ({kind.name}) ...", file=sys.stderr)
        run = kind.Simulate(scenario, meshcat, args.duration, paths.record is not None,
                            warnings)
        plots = StageOutputs(staged, paths, meshcat, run.summary,
                             lambda directory: run.write_plots(directory, name),
                             SaveScenario(scenario if args.duration is None else
                                          dataclasses.replace(scenario, duration=args.duration),
                                          args.scenario))
    for line in run.lines:
        print(line)
    for warning in run.warnings:  # the run's, after the scenario's
        print(f"warning: {warning}", file=sys.stderr)
    PrintOutputsAndServe(args, paths, plots, meshcat)
    return 0
