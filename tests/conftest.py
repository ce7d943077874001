"""Shared fixtures: the default scenes, loaded once per test session."""

import dataclasses

import pytest

from impact_drake.paths import DIAGRAMS_DIR
from impact_drake.scenario import LoadScenario

REFERENCE_SCENARIO = DIAGRAMS_DIR / "reference_impact.yaml"


@pytest.fixture(scope="session")
def reference_scenario():
    return LoadScenario(REFERENCE_SCENARIO)


@pytest.fixture(scope="session")
def experiment():
    return LoadScenario(DIAGRAMS_DIR / "experiment1.yaml")


def short_experiment(experiment, **controller_changes):
    """Experiment 1 with the plate 6 cm higher (the tip starts 2 cm above it)
    so that the run is short."""
    wall = dataclasses.replace(experiment.wall, translation=[0.6, 0.0, 0.21])
    controller = dataclasses.replace(experiment.controller, **controller_changes)
    return dataclasses.replace(experiment, wall=wall, controller=controller, duration=0.45)
