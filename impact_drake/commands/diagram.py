"""`impact-drake diagram`: the scenario's built Diagram as Graphviz (.dot, .svg, .png)."""

import argparse
import shutil
import subprocess
from pathlib import Path

from impact_drake.commands.common import (
    UsageError, add_set_argument, check_output_file, load_scenario)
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


def _check_out(args: argparse.Namespace) -> Path:
    """The output Path; UsageError naming --out (extension, the scenario itself,
    a directory) or --max-depth, and when `dot` is needed but not on PATH."""
    out = Path(args.out) if args.out else Path("out") / f"{scenario_name(args.scenario)}.dot"
    if out.suffix.lower() not in FORMATS:
        raise UsageError(f"--out '{out}': the extension must be one of "
                         f"{', '.join(FORMATS)}, got '{out.suffix}'")
    if out.resolve() == Path(args.scenario).resolve():
        raise UsageError(f"--out '{out}' is the scenario file itself; give another path")
    if out.suffix.lower() != ".dot" and shutil.which("dot") is None:
        raise UsageError(f"--out '{out}' needs Graphviz's `dot` on PATH (Debian package "
                         "graphviz); write a .dot file instead")
    if args.max_depth is not None and args.max_depth < 0:
        raise UsageError(f"--max-depth must be >= 0, got {args.max_depth}")
    return check_output_file(out, "--out")


def run(args: argparse.Namespace) -> int:
    from impact_drake.diagram import MakeSimulationDiagram

    scenario = load_scenario(args)
    out = _check_out(args)
    diagram = MakeSimulationDiagram(scenario).diagram
    depth = {} if args.max_depth is None else {"max_depth": args.max_depth}
    dot_text = diagram.GetGraphvizString(**depth)
    if out.suffix.lower() == ".dot":
        out.write_text(dot_text)
    else:
        rendered = subprocess.run(["dot", f"-T{out.suffix.lower()[1:]}"], check=True,
                                  input=dot_text.encode(), capture_output=True)
        out.write_bytes(rendered.stdout)
    print(f"Diagram: {out}")
    return 0
