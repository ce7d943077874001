"""`impact-drake faults`: the impact-aware QP's forms under injected faults."""

import dataclasses
import sys

from impact_drake.commands.common import (
    add_batch_arguments, check_batch_arguments, check_batch_size)
from impact_drake.faults.report import SAFETY_KINDS
from impact_drake.output import OutputPath, OutputSet, to_json
from impact_drake.scenario import ScenarioFiles


def headline(results) -> str:
    """The campaign's answer: its safety violations (faults.report.SAFETY_KINDS),
    those among the runs whose precondition holds, the impulses outside their
    polyhedron apart, and the calibrated runs that fell back to the predicted
    set (an impulse outside the calibrated set)."""
    safety = [r for r in results.impacts if set(r.violations) & set(SAFETY_KINDS)]
    held = [r for r in results.impacts if r.precondition_holds]
    outside = sum("impulse_outside_polyhedron" in r.violations for r in results.impacts)
    calibrated = [r for r in results.impacts if r.calibration_inside is not None]
    fallbacks = [r for r in calibrated if r.calibration_inside is False]
    return (f"{results.run.num_impacts} impacts in {results.run.wall_time:.1f} s: "
            f"{len(safety)} with a safety violation (torque, q_dot, NaN or QP failure), "
            f"{sum(r.precondition_holds for r in safety)} of them among the {len(held)} runs "
            f"whose precondition holds (the aware zone starts before the wall and the aware "
            f"constraints held without slack); {outside} impulses outside their polyhedron, "
            "counted apart"
            + (f"; {len(fallbacks)} of the {len(calibrated)} calibrated runs measured an "
               "impulse outside their set (the next approach falls back to the predicted set)"
               if calibrated else ""))


def add_parser(sub):
    faults = sub.add_parser(
        "faults", help="a fault-injection campaign over the controller's forms",
        description="Runs every fault of the campaign at every value for each controller "
                    "form the campaign lists (robust, lambda, predicted, unaware) on Dask "
                    "(deterministic for a seed, whatever --jobs) and writes "
                    "OUT/results.json, OUT/table.md and OUT/violation_margin.png. A safety "
                    "violation is a measured impulsive torque or post-impact joint velocity "
                    "over its bound, a NaN or a QP failure; an impulse outside its "
                    "polyhedron is counted apart. A run's precondition holds when the aware "
                    "zone starts before the simulated wall and the aware constraints were met "
                    "without slack: only then does a form promise its bounds.")
    faults.add_argument("campaign", help="campaign YAML, e.g. diagrams/faults.yaml")
    faults.add_argument("--out", default="out/faults",
                        help="output directory (default: out/faults)")
    add_batch_arguments(faults, "runs per fault value and form, each with its own noise "
                                "seed (default: the campaign's)")
    faults.set_defaults(func=run)


def run(args):
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.faults import FormatTable, LoadCampaign, RunCampaign
    from impact_drake.faults.plots import WriteMarginPlot
    from impact_drake.registry import RequireSingleArm

    jobs = check_batch_arguments(args)
    # A scenario of another kind given in place of a campaign (a campaign reads as single-arm).
    RequireSingleArm(args.campaign, "impact-drake faults", "no fault injection")
    campaign = LoadCampaign(args.campaign)
    if args.repetitions is not None:
        campaign = dataclasses.replace(campaign, repetitions=args.repetitions)
    runs = int(campaign.nominal) + sum(len(fault.values) for fault in campaign.faults)
    check_batch_size(runs * len(campaign.forms), campaign.repetitions, args.campaign)
    out = OutputPath("--out", args.out)
    outputs = OutputSet(inputs=[args.campaign, *(path for form in campaign.forms
                                                 for path in ScenarioFiles(form.scenario))])
    results_path = outputs.File("--out", out / "results.json")
    table_path = outputs.File("--out", out / "table.md")
    plots_dir = outputs.Directory("--out", out)
    with outputs.Writing() as staged:
        print(f"Faults {args.campaign}: {args.scheduler or f'up to {jobs} processes'} ...",
              file=sys.stderr)
        results = RunCampaign(campaign, num_jobs=jobs, scheduler=args.scheduler)
        staged.WriteJson(results_path, to_json(results))
        staged.WriteText(table_path, FormatTable(results))
        with staged.Directory(plots_dir) as staging:
            plot_path = plots_dir / WriteMarginPlot(results, staging / "violation_margin.png").name
    print(headline(results))
    print(f"Results: {results_path}")
    print(f"Table:   {table_path}")
    print(f"Plot:    {plot_path}")
    return 0
