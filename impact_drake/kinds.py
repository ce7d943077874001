"""What a kind of scenario provides to the commands (ScenarioKind): how to
load one (with `--set`), the files it reads, its Diagram, and a run's
summary, plots and console lines. Each kind defines one (single_arm/kind.py,
dual_arm/kind.py, humanoid/kind.py); registry.py finds a file's."""

import dataclasses
import typing


@dataclasses.dataclass(frozen=True)
class SimulationRun:
    """What `ScenarioKind.Simulate` returns: the summary (JSON-ready), a
    function that draws the run's plots into a directory and returns their
    paths, the console lines, and the warnings to print after the run."""
    summary: dict
    write_plots: typing.Callable
    lines: list
    warnings: list


@dataclasses.dataclass(frozen=True)
class ScenarioKind:
    """One kind of scenario.

      name: "single-arm", "dual-arm" or "humanoid";
      Load(path): the scenario file over its bases, validated (ScenarioError
        naming the file and key);
      Override(scenario, overrides): with each --set applied and validated;
      Inputs(path, scenario): the files a run reads (protected from outputs);
      MakeDiagram(scenario): the built simulation Diagram (pydrake);
      Check(scenario): builds it headless and returns the scenario's warnings;
      Simulate(scenario, meshcat, duration, record, warnings): a SimulationRun;
      lacks: what the kind lacks for the commands that serve one arm's impact
        state (feasible-speed, faults, predict, ...), a sentence fragment
        their refusal names; None: each command says what it needs.
    """
    name: str
    Load: typing.Callable
    Override: typing.Callable
    Inputs: typing.Callable
    MakeDiagram: typing.Callable
    Check: typing.Callable
    Simulate: typing.Callable
    lacks: str | None = None
