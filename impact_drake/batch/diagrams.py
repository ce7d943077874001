"""One built simulation Diagram per worker process and scenario (with its
--set overrides), run once per job from a fresh default context.

pydrake objects do not pickle, so each worker builds its own Diagram, and
building one costs more than a short impact's simulation: `MakeJobDiagram`
builds it once per process, and `RunOnJobDiagram` gives each job a new
default context of it (every state, parameter, log and cache at its
default), sets that job's initial posture and velocity, and runs it. A
scenario whose built plant depends on initial_q (the elastic drive model:
the rotors rest on their springs at initial_q) gets one Diagram per
initial_q instead.

RunOnJobDiagram runs simulation.RunSimulationDiagram on the built Diagram.
"""

from __future__ import annotations

import dataclasses
import functools
import typing

import numpy as np

from impact_drake.batch.scenarios import LoadJobScenario
from impact_drake.robot import describe_limit_violations, joint_limit_violations
from impact_drake.scenario import ElasticDrive, ResolvePlantDrive, ScenarioError

if typing.TYPE_CHECKING:  # Drake imports are deferred: workers import this module first
    from impact_drake.single_arm.diagram import SimulationDiagram
    from impact_drake.scenario import Scenario
    from impact_drake.single_arm.simulation_result import SimulationResult


@functools.lru_cache(maxsize=4)
def _built(path: str, overrides: tuple[str, ...], initial_q: tuple | None):
    # deferred: the Diagram's systems (0.2 s) for processes that only load job scenarios
    from impact_drake.single_arm.diagram import MakeSimulationDiagram
    scenario = LoadJobScenario(path, overrides)
    if initial_q is not None:
        scenario = dataclasses.replace(scenario, initial_q=list(initial_q))
    elif isinstance(ResolvePlantDrive(scenario), ElasticDrive):
        raise ValueError("an elastic-drive Diagram depends on initial_q")
    return MakeSimulationDiagram(scenario)


def MakeJobDiagram(path: str, overrides: tuple[str, ...],
                   initial_q: typing.Sequence[float]) -> SimulationDiagram:
    """The SimulationDiagram of LoadJobScenario(path, overrides), built once
    per process; for a run from `initial_q` (ScenarioError when it is outside
    the joint limits, as MakeSimulationDiagram raises)."""
    elastic = isinstance(ResolvePlantDrive(LoadJobScenario(path, overrides)), ElasticDrive)
    built = _built(path, tuple(overrides), tuple(initial_q) if elastic else None)
    outside = joint_limit_violations(built.plant, built.robot, initial_q)
    if outside:
        raise ScenarioError(f"'initial_q' is outside the joint limits: "
                            f"{describe_limit_violations(outside)}")
    return built


def RunOnJobDiagram(built: SimulationDiagram, scenario: Scenario, duration: float,
                    initial_v: np.ndarray | None = None,
                    stop_after_detection: float | None = None,
                    configure: typing.Callable | None = None) -> SimulationResult:
    """RunSimulation(scenario, duration=..., progress=False, ...) on `built`
    (built for scenario's file and overrides) from a new default context:
    `configure(built, context)`, when given, sets what this run changes in
    the Diagram's parameters or state (the controller's approach) before the
    plant gets scenario.initial_q and `initial_v`."""
    from impact_drake.single_arm.simulation import RunSimulationDiagram  # deferred: as _built
    context = built.diagram.CreateDefaultContext()
    if configure is not None:
        configure(built, context)
    return RunSimulationDiagram(built, scenario, duration, context=context, progress=False,
                                initial_v=initial_v, stop_after_detection=stop_after_detection)
