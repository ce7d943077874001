"""SaveScenario (issue 28 item 3, after hardware_sim's SaveScenario): the
resolved scenario that `simulate` writes beside its outputs loads back as the
same scenario, for every kind, with --set and --duration applied."""

import pytest

from impact_drake.registry import ScenarioKindOf
from impact_drake.scenario import SaveScenario

from conftest import DIAGRAMS_DIR, run


@pytest.mark.parametrize("name", ["experiment1.yaml", "experiment2_box.yaml",
                                  "experiment2_humanoid.yaml", "experiment1_predicted.yaml"])
def test_a_saved_scenario_loads_back_as_the_same_scenario(tmp_path, name):
    kind = ScenarioKindOf(DIAGRAMS_DIR / name)
    scenario = kind.Load(DIAGRAMS_DIR / name)
    text = SaveScenario(scenario, name)
    saved = tmp_path / "saved.yaml"
    saved.write_text(text)
    assert ScenarioKindOf(saved) is kind
    again = SaveScenario(kind.Load(saved), name)
    assert again == text
    # Every field is written out, not only those the file sets.
    assert "duration:" in text and text.count("\n") > 15


def test_the_source_name_cannot_end_the_comment():
    scenario = ScenarioKindOf(DIAGRAMS_DIR / "experiment1.yaml").Load(
        DIAGRAMS_DIR / "experiment1.yaml")
    text = SaveScenario(scenario, "a\nplant_drive_model: rigid\n.yaml")
    assert "\nplant_drive_model: rigid\n" not in text.split("plant_config")[0]
    assert "a\\nplant_drive_model: rigid\\n.yaml" in text.splitlines()[0]


def test_simulate_saves_the_scenario_it_ran(capsys, tmp_path, no_meshcat):
    out = tmp_path / "o"
    code, stdout, err = run(capsys, "simulate", DIAGRAMS_DIR / "experiment1.yaml", "--out", out,
                            "--no-record", "--duration", "0.03",
                            "--set", "controller.reference_velocity=0.2")
    assert code == 0, err
    saved = out / "experiment1.scenario.yaml"
    assert f"Scenario:       {saved}" in stdout
    scenario = ScenarioKindOf(saved).Load(saved)
    assert scenario.duration == 0.03
    assert scenario.controller.reference_velocity == 0.2
    assert scenario.initial_q == ScenarioKindOf(DIAGRAMS_DIR / "experiment1.yaml").Load(
        DIAGRAMS_DIR / "experiment1.yaml").initial_q
