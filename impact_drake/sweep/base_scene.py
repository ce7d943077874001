"""The benchmark's base scenario and its plant, loaded once per process.

The only places in the sweep that build a scenario plant (`base_scene`) and
ask its impact model for kinematics (`scene_kinematics`). A base scenario is
its file (absolute path) with the sweep's `--set` overrides applied in order
(`Benchmark.scenario_overrides`, a tuple here so that it can key the cache)."""

from __future__ import annotations

import functools
import typing

import numpy as np

from impact_drake.scenario import ApplyOverrides, LoadScenario, Scenario

if typing.TYPE_CHECKING:  # scene imports are deferred: workers import this module first
    from impact_drake.robot import ImpactPointKinematics
    from impact_drake.scene import Scene


@functools.lru_cache(maxsize=4)
def base_scenario(path: str, overrides: tuple[str, ...] = ()) -> Scenario:
    """The scenario file at `path` (absolute) with `overrides` applied, loaded once."""
    return ApplyOverrides(LoadScenario(path), overrides)


@functools.lru_cache(maxsize=4)
def base_scene(path: str, overrides: tuple[str, ...] = ()) -> Scene:
    """The finalized Scene of base_scenario(path, overrides), built once."""
    from impact_drake.scene import MakeScene
    return MakeScene(base_scenario(path, overrides))


def scene_kinematics(path: str, overrides: tuple[str, ...], q: np.ndarray,
                     v: np.ndarray) -> ImpactPointKinematics:
    """ImpactPointKinematics of the base scene's controller model at (q, v)."""
    return base_scene(path, overrides).controller_model.impact_model.Calc(q, v)
