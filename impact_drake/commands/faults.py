"""`impact-drake faults`: the impact-aware QP's forms under injected faults."""

import dataclasses
import sys

from impact_drake.commands.common import (
    add_batch_arguments, check_batch_arguments, make_output_directory, write_json)


def add_parser(sub):
    faults = sub.add_parser(
        "faults", help="a fault-injection campaign over the controller's forms",
        description="Runs every fault of the campaign at every value for each controller "
                    "form (robust, lambda, unaware) on Dask (deterministic for a seed, "
                    "whatever --jobs) and writes OUT/results.json, OUT/table.md and "
                    "OUT/violation_margin.png.")
    faults.add_argument("campaign", help="campaign YAML, e.g. diagrams/faults.yaml")
    faults.add_argument("--out", default="out/faults",
                        help="output directory (default: out/faults)")
    add_batch_arguments(faults, "runs per fault value and form, each with its own noise "
                                "seed (default: the campaign's)")
    faults.set_defaults(func=run)


def run(args):
    from impact_drake.faults import FormatTable, LoadCampaign, RunCampaign
    from impact_drake.faults.plots import WriteMarginPlot
    from impact_drake.sweep.records import to_json

    jobs = check_batch_arguments(args)
    campaign = LoadCampaign(args.campaign)
    if args.repetitions is not None:
        campaign = dataclasses.replace(campaign, repetitions=args.repetitions)
    out = make_output_directory(args.out, "--out")
    print(f"Faults {args.campaign}: {args.scheduler or f'up to {jobs} processes'} ...",
          file=sys.stderr)
    results = RunCampaign(campaign, num_jobs=jobs, scheduler=args.scheduler)
    results_path = write_json(out / "results.json", to_json(results))
    table_path = out / "table.md"
    table_path.write_text(FormatTable(results))
    plot_path = WriteMarginPlot(results, out / "violation_margin.png")
    violating = sum(bool(r.violations) for r in results.impacts)
    print(f"{results.run.num_impacts} impacts in {results.run.wall_time:.1f} s; "
          f"{violating} with a violation")
    print(f"Results: {results_path}")
    print(f"Table:   {table_path}")
    print(f"Plot:    {plot_path}")
    return 0
