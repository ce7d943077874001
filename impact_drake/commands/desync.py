"""`impact-drake desync`: the non-synchronous dual-arm grab, swept over the
right palm's arrival offset (Experiment 2 beyond the paper, dual_arm/desync.py)."""

import math
import sys

from impact_drake.commands.common import UsageError
from impact_drake.output import OutputPath, OutputSet
from impact_drake.scenario import ScenarioFiles

#: The offsets a run may ask for (s): the issue's 0-30 ms, with room.
MAX_OFFSET = 0.05
#: The most offsets one run sweeps: each is a dual-arm simulation of ~1 s.
MAX_OFFSETS = 50


def add_parser(sub):
    desync = sub.add_parser(
        "desync", help="the dual-arm grab swept over one palm's arrival offset",
        description="Runs a dual-arm scenario (e.g. diagrams/experiment2_desync.yaml) once "
                    "per arrival offset and writes OUT/desync.json and OUT/desync.md.")
    desync.add_argument("scenario", help="dual-arm scenario YAML")
    desync.add_argument("--offsets", default="0,0.005,0.01,0.02,0.03",
                        help="arrival offsets in seconds, comma-separated "
                             "(default: %(default)s)")
    desync.add_argument("--out", default="out/desync",
                        help="output directory (default: %(default)s)")
    desync.set_defaults(func=run)


def parse_offsets(text: str) -> list[float]:
    """--offsets as a list of seconds in [0, MAX_OFFSET]; UsageError naming it."""
    try:
        offsets = [float(x) for x in text.split(",")]
    except ValueError:  # float()'s own: not a number
        raise UsageError(f"--offsets '{text}' is not a list of numbers") from None
    if len(offsets) > MAX_OFFSETS:
        raise UsageError(f"--offsets has {len(offsets)} entries, more than {MAX_OFFSETS} "
                         "(each is a dual-arm run)")
    if not all(math.isfinite(x) and 0.0 <= x <= MAX_OFFSET for x in offsets):
        raise UsageError(f"--offsets '{text[:80]}' must be within [0, {MAX_OFFSET:g}] s")
    return offsets


def run(args) -> int:
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.dual_arm.desync import (
        TIME_AFTER_CONTACT, format_desync_table, SweepArrivalOffset)
    from impact_drake.dual_arm.scenario import IsDualArmScenarioFile, LoadDualArmScenario

    offsets = parse_offsets(args.offsets)
    if not IsDualArmScenarioFile(args.scenario):
        raise UsageError(f"'{args.scenario}' is not a dual-arm scenario (no `dual_arm:` key)")
    scenario = LoadDualArmScenario(args.scenario)
    outputs = OutputSet(inputs=ScenarioFiles(args.scenario))
    out = OutputPath("--out", args.out)
    records_path = outputs.File("--out", out / "desync.json")
    table_path = outputs.File("--out", out / "desync.md")
    # Time to the synchronised contact at the reference speed, plus margin.
    duration = min(scenario.duration, 0.9 + max(offsets) + TIME_AFTER_CONTACT)
    with outputs.Writing() as staged:
        records = SweepArrivalOffset(scenario, offsets, duration)
        table = format_desync_table(records)
        staged.WriteJson(records_path, records)
        staged.WriteText(table_path, table)
    sys.stdout.write(table)
    print(f"Records: {records_path}")
    print(f"Table:   {table_path}")
    return 0
