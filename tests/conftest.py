"""Shared fixtures: the default scene, built once per test session."""

import pytest

from impact_drake.paths import DIAGRAMS_DIR
from impact_drake.scenario import LoadScenario

REFERENCE_SCENARIO = DIAGRAMS_DIR / "reference_impact.yaml"


@pytest.fixture(scope="session")
def reference_scenario():
    return LoadScenario(REFERENCE_SCENARIO)
