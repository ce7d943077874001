"""impact-drake: the command-line front end.

  impact-drake simulate SCENARIO ...   run a scenario's diagram (replay, summary, plots)
  impact-drake diagram SCENARIO ...    the scenario's Diagram as Graphviz (.dot, .svg, .png)
  impact-drake predict ...             joint-velocity-jump predictions (the jump paper)
  impact-drake polyhedron ...          the impulse polyhedron and its projections
  impact-drake bench ...               timing figures
  impact-drake sweep ...               the 250-impact benchmark
  impact-drake faults ...              the fault-injection campaign
  impact-drake desync ...              the dual-arm grab swept over an arrival offset

Bad input (an ImpactDrakeError) prints `error: ...` and exits with code 2,
without a traceback; any other exception is a bug and keeps its traceback.
Ctrl-C (SIGINT) prints `interrupted` and exits with 130, SIGTERM prints
`terminated` and exits with 143 (128 + the signal number, as a shell reports
it); the commands' OutputSet leaves no partial output either way. Standard
output closed by its reader (`| head`, `| true`) ends quietly with 141, as
SIGPIPE ends a Unix tool; a full or closed standard output gives one `error:`
line and 2 (output_stream.GuardedStandardOutput).
"""

import argparse
import contextlib
import errno
import importlib
import os
import signal
import sys
from importlib.metadata import PackageNotFoundError, version

from impact_drake.errors import ImpactDrakeError
from impact_drake.output_stream import CONTROL_ESCAPES, GuardedStandardOutput, StandardOutputError

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 128 + signal.SIGINT
EXIT_TERMINATED = 128 + signal.SIGTERM
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE
COMMANDS = ("simulate", "diagram", "predict", "polyhedron", "bench", "sweep", "faults", "desync",
            "feasible_speed", "calibrate")
#: An error message's control characters as escapes, newline and tab too: one line.
ONE_LINE_ESCAPES = {**CONTROL_ESCAPES, ord("\n"): "\\n", ord("\r"): "\\r", ord("\t"): "\\t"}
# Flags whose value is a comma-separated number list, which may start with "-".
VECTOR_FLAGS = ("--q", "--velocity", "--normal", "--restitution")


def _package_version() -> str:
    """The installed distribution's version (pyproject.toml's)."""
    try:
        return version("impact_drake")
    except PackageNotFoundError:
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    """The `impact-drake` parser with one subparser per command module."""
    parser = argparse.ArgumentParser(
        prog="impact-drake",
        description="Impact-aware control of a Franka Panda in Drake.")
    parser.add_argument("--version", action="version",
                        version=f"impact-drake {_package_version()}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        importlib.import_module(f"impact_drake.commands.{name}").add_parser(sub)
    return parser


def _is_number_list(text: str) -> bool:
    try:
        [float(entry) for entry in text.split(",")]
    except ValueError:  # float()'s own: not a number
        return False
    return True


def join_vector_values(argv: list[str]) -> list[str]:
    """`argv` with `--normal -1,0,0` written as `--normal=-1,0,0`: argparse
    would take a value that starts with "-" (and is not one number) for a flag."""
    joined = []
    for token in argv:
        if (joined and joined[-1] in VECTOR_FLAGS and token.startswith("-")
                and _is_number_list(token)):
            joined[-1] = f"{joined[-1]}={token}"
        else:
            joined.append(token)
    return joined


class Terminated(BaseException):
    """Raised in the main thread on SIGTERM, so that cleanup code runs."""


def _raise_terminated(signum, frame):
    raise Terminated()


@contextlib.contextmanager
def _sigterm_raises():
    """SIGTERM raises Terminated inside the block (unless it is ignored, or this
    is not the main thread, where no handler can be set)."""
    try:
        previous = signal.getsignal(signal.SIGTERM)
        if previous == signal.SIG_IGN:
            previous = None
        else:
            signal.signal(signal.SIGTERM, _raise_terminated)
    except ValueError:  # signal.signal's own: not the main thread
        previous = None
    try:
        yield
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _plots_with_agg() -> None:
    """MPLBACKEND taken out of the environment, with a warning unless it is
    Agg: the plots are files, written with Agg (each plot module selects it),
    and matplotlib's import fails on a name it does not know (MPLBACKEND=bogus)
    before any module can select it. A Dask worker inherits the change."""
    backend = os.environ.pop("MPLBACKEND", None)
    if backend is not None and backend.lower() != "agg":
        print(f"warning: MPLBACKEND={backend!r} is ignored: the plots are files, "
              "written with matplotlib's Agg", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Runs one command; returns its exit code (2 for bad input, 130 on Ctrl-C,
    143 on SIGTERM; on standard output closed by its reader, 141 quietly, as a
    process killed by SIGPIPE; on another failed write to standard output (a
    full device, a closed descriptor), one `error:` line and 2, as an output
    file that cannot be written)."""
    _plots_with_agg()
    with GuardedStandardOutput() as stdout:
        try:
            try:
                return _run(argv)
            finally:
                stdout.flush()  # what is still buffered fails here, not at exit
        except StandardOutputError as error:
            if error.errno == errno.EPIPE:
                return EXIT_BROKEN_PIPE
            with contextlib.suppress(OSError):  # standard error may be gone too
                print(f"error: cannot write to standard output ({error.strerror})",
                      file=sys.stderr)
            return EXIT_BAD_INPUT


def _run(argv: list[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(join_vector_values(sys.argv[1:] if argv is None else argv))
    stdout = sys.stdout  # an output written to `-` sends the report lines to stderr
    try:
        with _sigterm_raises():
            return args.func(args)
    except ImpactDrakeError as error:
        print(f"error: {str(error).translate(ONE_LINE_ESCAPES)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("\ninterrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated:
        print("\nterminated", file=sys.stderr)
        return EXIT_TERMINATED
    finally:
        sys.stdout = stdout


if __name__ == "__main__":
    sys.exit(main())
