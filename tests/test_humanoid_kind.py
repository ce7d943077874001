"""The humanoid as a scenario kind of the CLI: `simulate` runs a short
diagrams/experiment2_humanoid.yaml through the registry (exit 0, the summary's
contract: contacts[] with a verdict each, warnings, H-2.1 and H-2.2, and a
console `verdict:` line per palm), `diagram` and `--set` serve it, and the
commands that need one arm's impact state refuse it in one `error:` line
naming what the humanoid kind lacks."""

import json

import pytest

from impact_drake.cli import main
from impact_drake.paths import DIAGRAMS_DIR
from impact_drake.registry import ScenarioKindOf

HUMANOID = str(DIAGRAMS_DIR / "experiment2_humanoid.yaml")
#: Both palms touch the box near 0.49 s; 0.56 s covers the 18 ms window and
#: the 20 ms post-impact window after it.
DURATION = "0.56"


def test_the_file_and_a_file_over_it_are_humanoid(tmp_path):
    over = tmp_path / "over.yaml"
    over.write_text(f"base: {HUMANOID}\nbox_mass: 0.38\n")
    assert ScenarioKindOf(HUMANOID).name == "humanoid"
    assert ScenarioKindOf(over).name == "humanoid"


@pytest.mark.slow
def test_simulate_runs_the_grab_through_the_kind_with_the_summary_contract(tmp_path, capsys):
    summary_path = tmp_path / "s.json"
    assert main(["simulate", HUMANOID, "--duration", DURATION, "--no-record",
                 "--set", "humanoid.form=lambda", "--summary", str(summary_path),
                 "--out", str(tmp_path)]) == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    summary = json.loads(summary_path.read_text())
    assert summary["sim_duration"] == pytest.approx(float(DURATION))
    assert [c["name"] for c in summary["contacts"]] == ["left palm", "right palm"]
    for contact in summary["contacts"]:
        assert contact["contact"]
        assert set(contact["verdict"]) == {"safe", "tightest", "broken", "ratios"}
        # The verdict judges the contact's own figures against its bounds.
        ratios = contact["verdict"]["ratios"]["impulsive_torque"]
        assert ratios == pytest.approx([abs(t) / b for t, b in zip(
            contact["measured_impulsive_torque"], contact["impulsive_torque_bounds"])])
        assert contact["verdict"]["safe"] == (max(ratios) <= 1.0 and max(
            contact["verdict"]["ratios"]["post_impact_velocity"]) <= 1.0)
        assert isinstance(contact["polyhedron_verdict"]["inside"], bool)
    assert isinstance(summary["warnings"], list)
    assert summary["hypothesis_h2_2"]["holds"]  # both palms within 2 ms
    assert out.count("verdict: ") == 2 and "left palm" in out and "right palm" in out
    assert (tmp_path / "fig12_impulse_polyhedra.png").is_file()


def test_diagram_serves_the_kind_with_set(tmp_path, capsys):
    out = tmp_path / "d.dot"
    assert main(["diagram", HUMANOID, "--set", "box_mass=0.38", "--out", str(out)]) == 0, \
        capsys.readouterr().err
    assert "WholeBodyQpController" in out.read_text()


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    return err


def test_a_bad_set_is_one_error_line_naming_the_key(tmp_path, capsys):
    assert main(["simulate", HUMANOID, "--set", "humanoid.form=unaware",
                 "--out", str(tmp_path / "o")]) == 2
    assert "'humanoid.form'" in _one_error_line(capsys)
    assert not (tmp_path / "o").exists()


def _campaign_with_a_humanoid_form(directory) -> str:
    campaign = directory / "c.yaml"
    campaign.write_text(f"forms:\n- {{name: lambda, scenario: {HUMANOID}, duration: 1.0}}\n"
                        "faults:\n- {name: w, key: faults.wall_shift, values: [0.01], unit: m}\n")
    return str(campaign)


@pytest.mark.parametrize("argv", [
    ["feasible-speed", HUMANOID, "--no-simulation"],
    ["faults", HUMANOID],
    ["faults", "CAMPAIGN"],  # a campaign whose form runs the humanoid scenario
])
def test_the_one_arm_studies_refuse_the_humanoid_naming_what_it_lacks(tmp_path, capsys, argv):
    argv = [_campaign_with_a_humanoid_form(tmp_path) if a == "CAMPAIGN" else a for a in argv]
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    err = _one_error_line(capsys)
    assert "humanoid scenario" in err and "humanoid kind has no single arm's impact state" in err
    assert not (tmp_path / "o").exists()
