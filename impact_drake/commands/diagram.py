"""`impact-drake diagram`: the scenario's built Diagram as Graphviz (.dot, .svg, .png)."""

import argparse
import shutil
import subprocess
from pathlib import Path

from impact_drake.commands.common import (
    UsageError, add_set_argument, load_scenario, scenario_outputs)
from impact_drake.output import OutputPath, OutputSet
from impact_drake.scenario import scenario_name

# Output extensions; .svg and .png are rendered by Graphviz's `dot`.
FORMATS = (".dot", ".svg", ".png")


def add_parser(sub: argparse._SubParsersAction) -> None:
    diagram = sub.add_parser(
        "diagram", help="write the scenario's Diagram as Graphviz (.dot, .svg, .png)",
        description="Builds the scenario's simulation Diagram and writes its Graphviz "
                    "picture: .dot as is, .svg or .png through Graphviz's `dot` "
                    "(Debian package graphviz).")
    diagram.add_argument("scenario", help="scenario YAML, e.g. diagrams/experiment1.yaml")
    diagram.add_argument("--out", help="output file, .dot, .svg or .png "
                                       "(default: out/<scenario>.dot)")
    diagram.add_argument("--max-depth", type=int,
                         help="levels of nested diagrams to expand (default: all)")
    add_set_argument(diagram)
    diagram.set_defaults(func=run)


def _check_out(args: argparse.Namespace, outputs: OutputSet) -> Path:
    """The output Path, registered in `outputs`; UsageError naming --out
    (extension, an input, a directory) or --max-depth, and when `dot` is needed
    but not on PATH."""
    out = (OutputPath("--out", args.out) if args.out is not None
           else Path("out") / f"{scenario_name(args.scenario)}.dot")
    if out.suffix.lower() not in FORMATS:
        raise UsageError(f"--out '{out}': the extension must be one of "
                         f"{', '.join(FORMATS)}, got '{out.suffix}'")
    if out.suffix.lower() != ".dot" and shutil.which("dot") is None:
        raise UsageError(f"--out '{out}' needs Graphviz's `dot` on PATH (Debian package "
                         "graphviz); write a .dot file instead")
    if args.max_depth is not None and args.max_depth < 0:
        raise UsageError(f"--max-depth must be >= 0, got {args.max_depth}")
    return outputs.File("--out", out)


def run(args: argparse.Namespace) -> int:
    from impact_drake.diagram import MakeSimulationDiagram

    scenario = load_scenario(args)
    outputs = scenario_outputs(args.scenario, scenario)
    out = _check_out(args, outputs)
    diagram = MakeSimulationDiagram(scenario).diagram
    depth = {} if args.max_depth is None else {"max_depth": args.max_depth}
    dot_text = diagram.GetGraphvizString(**depth)
    with outputs.Writing() as staged:
        if out.suffix.lower() == ".dot":
            staged.WriteText(out, dot_text)
        else:
            rendered = subprocess.run(["dot", f"-T{out.suffix.lower()[1:]}"], check=True,
                                      input=dot_text.encode(), capture_output=True)
            staged.WriteBytes(out, rendered.stdout)
    print(f"Diagram: {out}")
    return 0
