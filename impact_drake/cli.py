"""impact-drake: the command-line front end.

  impact-drake simulate SCENARIO ...   run a scenario's diagram (replay, summary, plots)
  impact-drake predict ...             joint-velocity-jump predictions (the jump paper)
  impact-drake polyhedron ...          the impulse polyhedron and its projections
  impact-drake bench ...               timing figures
  impact-drake sweep ...               the 250-impact benchmark

Bad input prints `error: ...` and exits with code 2, without a traceback.
"""

import argparse
import importlib
import sys

from impact_drake.commands.common import UsageError
from impact_drake.scenario import ScenarioError

EXIT_BAD_INPUT = 2
COMMANDS = ("simulate", "predict", "polyhedron", "bench", "sweep")


def build_parser():
    parser = argparse.ArgumentParser(
        prog="impact-drake",
        description="Impact-aware control of a Franka Panda in Drake.")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        importlib.import_module(f"impact_drake.commands.{name}").add_parser(sub)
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
