"""The benchmark's base scenario and its plant, loaded once per process.

The only places in the sweep that build a scenario plant (`base_scene`) and
ask its impact model for kinematics (`scene_kinematics`)."""

import functools

import numpy as np

from impact_drake.scenario import LoadScenario, Scenario


@functools.lru_cache(maxsize=4)
def base_scenario(path: str) -> Scenario:
    """The scenario file at `path` (absolute), loaded once."""
    return LoadScenario(path)


@functools.lru_cache(maxsize=4)
def base_scene(path: str):
    """The finalized ScenarioPlant of the scenario at `path`, built once."""
    from impact_drake.scene import MakeScene
    return MakeScene(base_scenario(path))


def scene_kinematics(path: str, q: np.ndarray, v: np.ndarray):
    """ImpactPointKinematics of the base scene's impact model at (q, v)."""
    return base_scene(path).controller_model.impact_model.Calc(q, v)
