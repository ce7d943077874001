"""Scenario loading: every shipped scenario loads; bad ones name the problem."""

import dataclasses

import pytest

from impact_drake.cli import main
from impact_drake.paths import DIAGRAMS_DIR
from impact_drake.scenario import (
    ImpactAwareQpConfig, LoadScenario, ReferenceControllerConfig, ScenarioError)


# benchmark.yaml is the sweep's protocol, not a scenario: tests/test_sweep.py loads it.
SCENARIO_FILES = sorted(p for p in DIAGRAMS_DIR.glob("*.yaml") if p.name != "benchmark.yaml")


@pytest.mark.parametrize("path", SCENARIO_FILES, ids=lambda p: p.name)
def test_shipped_scenarios_load(path):
    scenario = LoadScenario(path)
    assert len(scenario.initial_q) == 7
    assert scenario.duration > 0


def test_inline_yaml_sets_fields_and_controller_tag():
    scenario = LoadScenario(data="""
duration: 0.5
wall: {friction: 0.114}
controller: !ImpactAwareQpConfig {reference_velocity: 0.4, robust: true}
""")
    assert scenario.duration == 0.5
    assert scenario.wall.friction == 0.114
    assert isinstance(scenario.controller, ImpactAwareQpConfig)
    assert scenario.controller.reference_velocity == 0.4 and scenario.controller.robust


def test_defaults_are_the_reference_controller():
    assert isinstance(LoadScenario(data="{}").controller, ReferenceControllerConfig)


@pytest.mark.parametrize("text, words", [
    ("durationn: 1.0", ["durationn"]),
    ("wall: {frictionn: 0.3}", ["frictionn"]),
    ("duration: fast", ["fast"]),
    ("controller: !NoSuchController {}", ["NoSuchController"]),
    ("initial_q: [0, 0, 0]", ["initial_q", "7"]),
    ("wall: {translation: [0, 0]}", ["wall.translation"]),
    ("wall: {friction: -0.1}", ["wall.friction"]),
    ("duration: 0", ["duration"]),
    ("directives: models/missing.dmd.yaml", ["models/missing.dmd.yaml"]),
    ("plant_config: {time_step: 0.001, discrete_contact_approximation: tamsi}",
     ["discrete_contact_approximation", "tamsi"]),
    ("impact_detector: {rules: [vibes]}", ["impact_detector.rules"]),
    ("controller: !ImpactAwareQpConfig {restitution: [0.5, 0.2]}", ["restitution"]),
])
def test_bad_scenarios_name_the_problem(text, words):
    with pytest.raises(ScenarioError) as error:
        LoadScenario(data=text)
    for word in words:
        assert word in str(error.value)


def test_missing_scenario_file_is_named(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ScenarioError, match="nope.yaml"):
        LoadScenario(missing)


def test_cli_bad_scenario_exits_2_without_traceback(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("duration: 1.0\nwal: {}\n")
    assert main(["simulate", str(bad), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "error:" in err and "wal" in err and "Traceback" not in err


def test_scenarios_are_plain_dataclasses(reference_scenario):
    changed = dataclasses.replace(reference_scenario, duration=0.2)
    assert changed.duration == 0.2 and reference_scenario.duration != 0.2
