"""The scenarios of a batch's jobs: a scenario file (absolute path) with its
--set overrides applied in order (a tuple, so that it can key the cache), and
its Scene, each loaded once per process. The only place where sweep, faults
and the feasible-speed bisection load a job's scenario or build its plant."""

from __future__ import annotations

import copy
import functools
import typing

import numpy as np

from impact_drake.scenario import ApplyOverrides, LoadScenario, Scenario

if typing.TYPE_CHECKING:  # scene imports are deferred: workers import this module first
    from impact_drake.robot import ImpactPointKinematics
    from impact_drake.scene import Scene


@functools.lru_cache(maxsize=16)
def _load_job_scenario(path: str, overrides: tuple[str, ...]) -> Scenario:
    if overrides:
        return ApplyOverrides(_load_job_scenario(path, ()), tuple(overrides))
    return LoadScenario(path)


def LoadJobScenario(path: str, overrides: tuple[str, ...] = ()) -> Scenario:
    """The scenario file at `path` (absolute) with `overrides` applied, loaded
    once (the file itself once for all its overrides) and handed out as a
    copy of its own, so that no caller can change another's; ScenarioError
    "KEY=VALUE: why" for a bad override."""
    return copy.deepcopy(_load_job_scenario(path, tuple(overrides)))


@functools.lru_cache(maxsize=4)
def MakeJobScene(path: str, overrides: tuple[str, ...] = ()) -> Scene:
    """The finalized Scene of LoadJobScenario(path, overrides), built once."""
    from impact_drake.scene import MakeScene  # deferred: 0.1 s a scenario loader skips
    return MakeScene(LoadJobScenario(path, overrides))


def CalcJobKinematics(path: str, overrides: tuple[str, ...], q: np.ndarray,
                      v: np.ndarray) -> ImpactPointKinematics:
    """ImpactPointKinematics of MakeJobScene(path, overrides)'s controller
    model at (q, v)."""
    return MakeJobScene(path, overrides).controller_model.impact_model.Calc(q, v)
