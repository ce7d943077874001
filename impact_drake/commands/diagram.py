"""`impact-drake diagram`: the scenario's built Diagram as Graphviz (.dot, .svg, .png)."""

import argparse
import contextlib
import os
import shutil
import signal
import subprocess
from pathlib import Path

from impact_drake.commands.common import (
    UsageError, add_set_argument, LoadCommandScenario)
from impact_drake.output import OutputPath, OutputSet
from impact_drake.scenario import scenario_name

# Output extensions; .svg and .png are rendered by Graphviz's `dot`.
FORMATS = (".dot", ".svg", ".png")
#: Seconds `dot` may take before it is killed (the full diagram takes about 1 s).
DOT_TIMEOUT = 60.0
#: --max-depth values above this expand every level (the diagrams nest 3 deep;
#: Drake's max_depth is a C++ int).
MAX_DEPTH = 1000


def add_parser(sub: argparse._SubParsersAction) -> None:
    diagram = sub.add_parser(
        "diagram", help="write the scenario's Diagram as Graphviz (.dot, .svg, .png)",
        description="Builds the scenario's simulation Diagram and writes its Graphviz "
                    "picture: .dot as is, .svg or .png through Graphviz's `dot` "
                    "(Debian package graphviz).")
    diagram.add_argument("scenario", help="scenario YAML, e.g. diagrams/experiment1.yaml")
    diagram.add_argument("--out", help="output file, .dot, .svg or .png, or '-' for the "
                                       ".dot text on standard output "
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
    if args.max_depth is not None and args.max_depth < 0:
        raise UsageError(f"--max-depth must be >= 0, got {args.max_depth}")
    if str(out) == "-":
        return outputs.File("--out", out)
    if out.suffix.lower() not in FORMATS:
        raise UsageError(f"--out '{out}': the extension must be one of "
                         f"{', '.join(FORMATS)}, got '{out.suffix}'")
    if out.suffix.lower() != ".dot" and shutil.which("dot") is None:
        raise UsageError(f"--out '{out}' needs Graphviz's `dot` on PATH (Debian package "
                         "graphviz); write a .dot file instead")
    return outputs.File("--out", out)


def render_with_dot(dot_text: str, suffix: str, out: Path) -> bytes:
    """`dot -T<suffix>` of `dot_text`, killed (with anything it started) after
    DOT_TIMEOUT s; UsageError naming --out and `dot` when it fails or hangs."""
    try:
        process = subprocess.Popen(["dot", f"-T{suffix}"], stdin=subprocess.PIPE,
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                   start_new_session=True)
    except OSError as error:
        raise UsageError(f"--out '{out}': cannot run Graphviz's `dot` "
                         f"({error.strerror})") from None
    try:
        stdout, stderr = process.communicate(dot_text.encode(), timeout=DOT_TIMEOUT)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(process.pid, signal.SIGKILL)  # dot and anything it started
        process.stdout.close()
        process.stderr.close()
        process.wait()
        raise UsageError(f"--out '{out}': Graphviz's `dot` gave no result within "
                         f"{DOT_TIMEOUT:g} s and was stopped; write a .dot file "
                         "instead") from None
    except OSError as error:  # e.g. a broken pipe: dot exited without reading
        process.kill()
        process.wait()
        raise UsageError(f"--out '{out}': cannot run Graphviz's `dot` "
                         f"({error.strerror})") from None
    if process.returncode != 0 or not stdout:
        why = stderr.decode(errors="replace").strip().splitlines()
        raise UsageError(f"--out '{out}': Graphviz's `dot` failed (exit "
                         f"{process.returncode}{': ' + why[0][:200] if why else ''}); "
                         "write a .dot file instead")
    return stdout


def run(args: argparse.Namespace) -> int:
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.registry import ScenarioKindOf

    kind = ScenarioKindOf(args.scenario)
    scenario = LoadCommandScenario(args, kind)
    outputs = OutputSet(inputs=kind.Inputs(args.scenario, scenario))
    out = _check_out(args, outputs)
    diagram = kind.MakeDiagram(scenario)
    depth = {} if args.max_depth is None else {"max_depth": min(args.max_depth, MAX_DEPTH)}
    dot_text = diagram.GetGraphvizString(**depth)
    rendered = None
    if str(out) != "-" and out.suffix.lower() != ".dot":  # before any lock or folder
        rendered = render_with_dot(dot_text, out.suffix.lower()[1:], out)
    with outputs.Writing() as staged:
        if rendered is None:
            staged.WriteText(out, dot_text)
        else:
            staged.WriteBytes(out, rendered)
    if str(out) != "-":  # standard output holds the .dot text alone
        print(f"Diagram: {out}")
    return 0
