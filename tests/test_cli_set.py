"""`--set dotted.key=VALUE` on simulate, bench, predict, polyhedron and diagram."""

import json

import numpy as np
import pytest

from impact_drake.cli import main

Q = "0,0.2,0,-2,0,2.2,0.785"
SCENARIO = "diagrams/experiment1_plate.yaml"


def argv_for(command, tmp_path):
    """A command line of `command` that would run if it were not for --set."""
    return {
        "simulate": ["simulate", SCENARIO, "--out", str(tmp_path)],
        "bench": ["bench", "--scenario", SCENARIO, "--steps", "1"],
        "predict": ["predict", "--scenario", SCENARIO, "--q", Q, "--velocity", "0,0,-0.1"],
        "polyhedron": ["polyhedron", "--scenario", SCENARIO, "--q", Q,
                       "--velocity", "0,0,-0.1"],
        "diagram": ["diagram", SCENARIO, "--out", str(tmp_path / "d.dot")],
    }[command]


COMMANDS = ["simulate", "bench", "predict", "polyhedron", "diagram"]


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("override, words", [
    ("controller.robustt=1", ["robustt", "unknown"]),
    ("controller.robust=maybe", ["maybe"]),
    ("duration=0", ["'duration' must be finite and > 0"]),
    ("wall.friction", ["expected dotted.key=VALUE"]),
])
def test_set_unknown_key_or_bad_value_exits_2(capsys, tmp_path, command, override, words):
    code = main([*argv_for(command, tmp_path), "--set", "duration=0.5", "--set", override])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.splitlines()) == 1 and err.startswith(f"error: --set {override}: ")
    for word in words:
        assert word in err
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_set_unknown_key_exits_2(capsys, tmp_path):
    assert main([*argv_for("predict", tmp_path), "--set", "controller.robustt=false"]) == 2
    assert capsys.readouterr().err == (
        "error: --set controller.robustt=false: "
        "The fields ['robustt'] were unknown to the schema\n")


def test_set_long_value_is_cut_short(capsys, tmp_path):
    override = "wall.friction=" + "9" * 300 + "x"
    assert main([*argv_for("predict", tmp_path), "--set", override]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --set wall.friction=999")
    assert len(err[:err.index("...: ")]) < 80


def test_set_applies_in_predict(capsys):
    """--set controller_model=cad evaluates the CAD-inertial model: a lighter
    arm (the mc_panda masses sum to 15.1 kg, Gaz's to 17.6 kg, plus the tool)."""
    def mass(*extra):
        code = main(["predict", "--q", Q, "--velocity", "0,0,-0.1", "--json", *extra])
        out, err = capsys.readouterr()
        assert code == 0, err
        return json.loads(out)["mass"]
    cad, gaz = mass("--set", "controller_model=cad"), mass()
    np.testing.assert_allclose(gaz - cad, (4.970684 + 0.646926 + 3.228604 + 3.587895
                                           + 1.225946 + 1.666555 + 0.735522)
                               - (2.74 + 2.74 + 2.38 + 2.38 + 2.74 + 1.55 + 0.54), atol=1e-9)


def test_set_applies_in_polyhedron(capsys):
    code = main(["polyhedron", "--q", Q, "--velocity", "0,0,-0.1", "--json",
                 "--set", "wall.friction=0.114"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert json.loads(out)["friction"] == 0.114


def test_set_applies_in_order(capsys):
    code = main(["polyhedron", "--q", Q, "--velocity", "0,0,-0.1", "--json",
                 "--set", "wall.friction=0.5", "--set", "wall.friction=0.2"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert json.loads(out)["friction"] == 0.2
