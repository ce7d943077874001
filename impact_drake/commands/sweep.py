"""`impact-drake sweep`: the jump paper's 250-impact benchmark in simulation."""

import dataclasses
import os
import sys

from impact_drake.commands.common import (
    UsageError, add_set_argument, make_output_directory, write_json)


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
    sweep.add_argument("--jobs", type=int, default=None,
                       help="worker processes (default: all cores)")
    sweep.add_argument("--repetitions", type=int, default=None,
                       help="repetitions per cell (default: the benchmark's)")
    add_set_argument(sweep)
    sweep.set_defaults(func=run)


def run(args):
    from impact_drake.scenario import ScenarioError
    from impact_drake.sweep import FormatTable, LoadBenchmark, RunSweep
    from impact_drake.sweep.config import ApplyScenarioOverrides
    from impact_drake.sweep.plots import WriteSweepPlots

    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {args.jobs}")
    if args.repetitions is not None and args.repetitions < 1:
        raise UsageError(f"--repetitions must be >= 1, got {args.repetitions}")
    benchmark = LoadBenchmark(args.benchmark)
    try:  # --set applies to the benchmark's base scenario
        benchmark = ApplyScenarioOverrides(benchmark, args.overrides)
    except ScenarioError as error:
        raise UsageError(f"--set {error}") from None
    if args.repetitions is not None:
        benchmark = dataclasses.replace(benchmark, repetitions=args.repetitions)
    jobs = args.jobs or os.cpu_count() or 1
    out = make_output_directory(args.out, "--out")
    print(f"Sweep {args.benchmark}: up to {jobs} processes ...", file=sys.stderr)
    results = RunSweep(benchmark, num_jobs=jobs)
    results_path = write_json(out / "results.json", results)
    table_path = out / "table.md"
    table_path.write_text(FormatTable(results))
    plots = WriteSweepPlots(results, out)
    summary = results["summary"]["all"]
    print(f"{results['run']['num_impacts']} impacts in {results['run']['wall_time']:.1f} s; "
          "mean average error " + ", ".join(
              f"{m} {summary['mean_average_error'][m]:.4f}"
              for m in ("crb", "classical", "gm")) + f" rad/s; lowest: {summary['best_model']}")
    print(f"Results: {results_path}")
    print(f"Table:   {table_path}")
    for plot in plots:
        print(f"Plot:    {plot}")
    return 0
