"""`impact-drake sweep`: the jump paper's 250-impact benchmark in simulation."""

import dataclasses
import sys

from impact_drake.commands.common import (
    UsageError, add_batch_arguments, add_set_argument, check_batch_arguments,
    check_batch_size, scenario_outputs)
from impact_drake.output import OutputPath, to_json


def add_parser(sub):
    sweep = sub.add_parser(
        "sweep", help="the 250-impact benchmark (jump paper Sec. V-VI)",
        description="Simulates every impact of the benchmark over worker processes "
                    "(deterministic for a seed, whatever --jobs) and writes "
                    "OUT/results.json, OUT/table.md (Table I's layout) and the figures.")
    sweep.add_argument("benchmark", help="benchmark YAML, e.g. diagrams/benchmark.yaml")
    sweep.add_argument("--out", default="out/sweep",
                       help="output directory for results.json, table.md and the PNGs "
                            "(default: out/sweep)")
    add_batch_arguments(sweep, "repetitions per cell (default: the benchmark's)")
    add_set_argument(sweep)
    sweep.set_defaults(func=run)


def run(args):
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.batch import LoadJobScenario
    from impact_drake.scenario import ScenarioError
    from impact_drake.sweep import FormatTable, LoadBenchmark, RunSweep
    from impact_drake.sweep.config import ApplyScenarioOverrides
    from impact_drake.sweep.plots import WriteSweepPlots

    jobs = check_batch_arguments(args)
    benchmark = LoadBenchmark(args.benchmark)
    try:  # --set applies to the benchmark's base scenario
        benchmark = ApplyScenarioOverrides(benchmark, args.overrides)
    except ScenarioError as error:
        raise UsageError(f"--set {error}") from None
    if args.repetitions is not None:
        benchmark = dataclasses.replace(benchmark, repetitions=args.repetitions)
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.sweep.jobs import BenchmarkCells
    check_batch_size(len(BenchmarkCells(benchmark)), benchmark.repetitions, args.benchmark)
    out = OutputPath("--out", args.out)
    outputs = scenario_outputs(benchmark.scenario, LoadJobScenario(benchmark.scenario))
    outputs.AddInput(args.benchmark)
    results_path = outputs.File("--out", out / "results.json")
    table_path = outputs.File("--out", out / "table.md")
    plots_dir = outputs.Directory("--out", out)
    with outputs.Writing() as staged:
        where = args.scheduler or f"up to {jobs} processes"
        print(f"Sweep {args.benchmark}: {where} ...", file=sys.stderr)
        results = RunSweep(benchmark, num_jobs=jobs, scheduler=args.scheduler)
        staged.WriteJson(results_path, to_json(results))
        staged.WriteText(table_path, FormatTable(results))
        with staged.Directory(plots_dir) as staging:
            plots = [plots_dir / path.name for path in WriteSweepPlots(results, staging)]
    summary = results.summary.all
    print(f"{results.run.num_impacts} impacts in {results.run.wall_time:.1f} s; "
          "mean average error " + ", ".join(
              f"{m} {summary.mean_average_error[m]:.4f}"
              for m in ("crb", "classical", "gm")) + f" rad/s; lowest: {summary.best_model}")
    print(f"Results: {results_path}")
    print(f"Table:   {table_path}")
    for plot in plots:
        print(f"Plot:    {plot}")
    return 0
