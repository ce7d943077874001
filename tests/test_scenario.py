"""Scenario loading: every shipped scenario loads; bad ones name the problem."""

import pytest

from impact_drake.cli import main
from impact_drake.paths import DIAGRAMS_DIR, REPO_ROOT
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
    ("controller: !ImpactAwareQpConfig {restitution: [0, 0.1, 0.2]}",
     ["controller.restitution", "2 entries"]),
    ("controller: !ImpactAwareQpConfig {expected_wall_offset: .nan}",
     ["controller.expected_wall_offset", "finite"]),
    # YAML syntax errors name the line and column.
    ("duration: [1, 2", ["YAML syntax error", "line 1, column 11"]),
    ("wall: {friction: 0.2\nduration: 1", ["YAML syntax error", "line 2"]),
    # Non-finite or out-of-range numbers that Drake or the controllers would
    # otherwise turn into a traceback or NaN.
    ("duration: .inf", ["duration", "finite"]),
    ("wall: {stiffness: .nan}", ["wall.stiffness"]),
    ("wall: {dissipation: .nan}", ["wall.dissipation"]),
    ("plant_config: {time_step: .nan}", ["plant_config.time_step"]),
    ("controller: !ReferenceControllerConfig {approach_speed: .nan}",
     ["controller.approach_speed"]),
    ("controller: !ReferenceControllerConfig {control_period: 0}",
     ["controller.control_period"]),
    ("controller: !ReferenceControllerConfig {approach_direction_W: [0, 1]}",
     ["controller.approach_direction_W", "3 entries"]),
    ("controller: !ReferenceControllerConfig {approach_direction_W: [0, 0, 0]}",
     ["controller.approach_direction_W", "zero"]),
    ("impact_detector: {force_threshold: .nan}", ["impact_detector.force_threshold"]),
    ("impact_detector: {torque_joints: [9]}", ["impact_detector.torque_joints"]),
    ("visualization: {publish_period: 0}", ["visualization.publish_period"]),
    ("visualization: {polyhedron_scale: -0.1}", ["visualization.polyhedron_scale"]),
    ("visualization: {camera_position: [1, 2]}", ["visualization.camera_position"]),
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


def test_scenario_path_that_is_a_directory_is_named(tmp_path):
    with pytest.raises(ScenarioError, match="is a directory"):
        LoadScenario(tmp_path)


@pytest.mark.parametrize("text, words", [
    ("duration: 1.0\nwal: {}\n", ["wal"]),
    ("duration: [1, 2\n", ["bad.yaml", "YAML syntax error", "line 2"]),
    # Outside the joint limits: found when the plant is built, before simulating.
    ("initial_q: [0.0, 0.2, 0.0, 0.5, 0.0, 2.2, 0.785]\n",
     ["initial_q", "joint limits", "panda_joint4 = 0.5"]),
    # A directives file that is not model directives, or names a missing model.
    ("directives: diagrams/reference_impact.yaml\n",
     ["directives", "reference_impact.yaml", "model directives"]),
    ("directives: DMD\n", ["directives", "no_such_tool.sdf", "does not exist"]),
])
def test_cli_bad_scenario_exits_2_without_traceback(tmp_path, capsys, text, words):
    dmd = tmp_path / "missing_model.dmd.yaml"
    dmd.write_text((REPO_ROOT / "models" / "panda_wall.dmd.yaml").read_text().replace(
        "impact_tool.sdf", "no_such_tool.sdf"))
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("DMD", str(dmd)))
    assert main(["simulate", str(bad), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.splitlines()[-1].startswith("error:") and "Traceback" not in err
    for word in words:
        assert word in err


def test_a_benchmark_given_as_scenario_says_so():
    with pytest.raises(ScenarioError, match="looks like a sweep benchmark"):
        LoadScenario(DIAGRAMS_DIR / "benchmark.yaml")


def test_cli_scenario_directory_exits_2(tmp_path, capsys):
    assert main(["simulate", str(tmp_path), "--out", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err
