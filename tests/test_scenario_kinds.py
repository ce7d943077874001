"""Both kinds of scenario in every command: the ones that serve both run a
dual-arm file (simulate, diagram, bench, --set included); the ones that serve
one arm refuse it with one error line naming what the dual-arm kind lacks."""

import pytest

from impact_drake.cli import main
from impact_drake.paths import DIAGRAMS_DIR
from impact_drake.registry import ScenarioKindOf

DUAL = str(DIAGRAMS_DIR / "experiment2_box.yaml")
SINGLE = str(DIAGRAMS_DIR / "experiment1.yaml")


def test_each_file_has_its_kind():
    assert ScenarioKindOf(DUAL).name == "dual-arm"
    assert ScenarioKindOf(SINGLE).name == "single-arm"
    assert ScenarioKindOf(DIAGRAMS_DIR / "experiment2_predicted.yaml").name == "dual-arm"


@pytest.mark.parametrize("path", [SINGLE, DUAL])
def test_diagram_serves_both_kinds_with_set(tmp_path, capsys, path):
    out = tmp_path / "d.dot"
    key = "dual_arm.aware_distance=0.04" if path == DUAL else "controller.aware_distance=0.04"
    assert main(["diagram", path, "--set", key, "--out", str(out)]) == 0, \
        capsys.readouterr().err
    assert out.read_text().startswith("digraph")


@pytest.mark.parametrize("path", [SINGLE, DUAL])
def test_bench_serves_both_kinds_with_set(capsys, path):
    key = "dual_arm.solver=daqp" if path == DUAL else "controller.solver=daqp"
    assert main(["bench", "--scenario", path, "--steps", "5", "--no-sweep", "--set",
                 key]) == 0, capsys.readouterr().err
    assert "closed loop / plant only" in capsys.readouterr().out


@pytest.mark.parametrize("argv, lacks", [
    (["predict", "--scenario", DUAL, "--q", "0,0,0,-2,0,2,0.7", "--velocity", "0.1,0,0"],
     "impact state"),
    (["polyhedron", "--scenario", DUAL, "--q", "0,0,0,-2,0,2,0.7", "--velocity", "0.1,0,0"],
     "impact state"),
    (["feasible-speed", DUAL, "--no-simulation"], "feasible_speed block"),
    (["faults", DUAL], "fault injection"),   # the scenario itself in place of a campaign
])
def test_single_arm_commands_refuse_a_dual_arm_file_naming_what_it_lacks(
        tmp_path, capsys, argv, lacks):
    with_out = argv[0] in ("feasible-speed", "faults")   # the commands here that write files
    assert main([*argv, "--out", str(tmp_path / "o")] if with_out else argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1
    assert "dual-arm" in err and lacks in err
    assert not (tmp_path / "o").exists()


def test_faults_refuses_a_dual_arm_form(tmp_path, capsys):
    campaign = tmp_path / "c.yaml"
    campaign.write_text(f"forms:\n- {{name: robust, scenario: {DUAL}, duration: 1.0}}\n"
                        "faults:\n- {name: w, key: faults.wall_shift, values: [0.01], unit: m}\n")
    assert main(["faults", str(campaign), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "dual-arm" in err and "fault injection" in err and err.count("\n") == 1
