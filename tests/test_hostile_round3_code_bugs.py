"""Issue 28 item 5 (and issue 31's ImpactSetError): only an expected failure, an
ImpactDrakeError, becomes an `error:` line; a code bug raises with its
traceback. A ValueError from a bug used to be caught as bad input by the sites
that caught ValueError (the diagrams' constructors turned it into a
ScenarioError, the polyhedron builder into a snapshot "reason")."""

import importlib
import subprocess
import sys

import numpy as np
import pytest

from impact_drake.cli import main
from impact_drake.errors import ImpactDrakeError
from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.impulses import ImpactSetError, SeparatingVelocityError
from impact_drake.impact.polyhedron_parameters import PolyhedronParameterError, PolyhedronParameters
from impact_drake.impact.predictions import SingularConfigurationError
from impact_drake.paths import DIAGRAMS_DIR, REPO_ROOT
from impact_drake.scene import MakeScene
from impact_drake.systems.impulse_polyhedron_builder import ImpulsePolyhedronBuilder

Q = "0,0.1,0,-1.8,0,3.471,0.785"


def _raise(error):
    def raising(*args, **kwargs):
        raise error
    return raising


@pytest.mark.parametrize("error", [ImpactDrakeError, ImpactValueError, ImpactSetError,
                                   SeparatingVelocityError, SingularConfigurationError,
                                   PolyhedronParameterError])
def test_code_bugs_no_project_error_is_a_value_error(error):
    assert issubclass(error, ImpactDrakeError)
    assert not issubclass(error, ValueError)


@pytest.mark.parametrize("scenario, module, name", [
    ("experiment1.yaml", "impact_drake.control.single_arm", "joint_position_limits"),
    ("experiment2_box.yaml", "impact_drake.control.dual_arm", "friction_cone_generators"),
])
@pytest.mark.parametrize("bug", [ValueError, TypeError])
def test_code_bugs_in_a_diagrams_controller_constructor_raise(monkeypatch, tmp_path, capsys,
                                                              scenario, module, name, bug):
    monkeypatch.setattr(f"{module}.{name}", _raise(bug("a bug in the constructor")))
    out = tmp_path / "d.dot"
    with pytest.raises(bug, match="a bug in the constructor"):
        main(["diagram", str(DIAGRAMS_DIR / scenario), "--out", str(out)])
    assert "error:" not in capsys.readouterr().err
    assert not out.exists()


def test_code_bugs_an_expected_failure_in_the_constructor_is_one_error_line(
        monkeypatch, tmp_path, capsys):
    monkeypatch.setattr("impact_drake.control.single_arm.joint_position_limits",
                        _raise(ImpactValueError("q_max is not finite")))
    code = main(["diagram", str(DIAGRAMS_DIR / "experiment1.yaml"),
                 "--out", str(tmp_path / "d.dot")])
    err = capsys.readouterr().err
    assert code == 2 and err == "error: 'controller': q_max is not finite\n"


def test_code_bugs_the_command_line_prints_the_traceback():
    """In a process of its own, as a user runs it: exit 1, the traceback, no error line."""
    program = ("import sys, impact_drake.control.single_arm as m\n"
               "def bug(*a): raise ValueError('a bug in the constructor')\n"
               "m.joint_position_limits = bug\n"
               "from impact_drake.cli import main\n"
               "sys.exit(main(['diagram', 'diagrams/experiment1.yaml', '--out', '-']))\n")
    result = subprocess.run([sys.executable, "-c", program], cwd=REPO_ROOT,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 1
    assert "Traceback" in result.stderr
    assert "ValueError: a bug in the constructor" in result.stderr
    assert "error:" not in result.stderr and result.stdout == ""


@pytest.fixture(scope="module")
def builder(reference_scenario):
    scene = MakeScene(reference_scenario)
    return scene, ImpulsePolyhedronBuilder(scene.controller_model, scene.wall_normal_W,
                                           PolyhedronParameters(friction=0.279))


def _snapshot(builder, q):
    scene, system = builder
    context = system.CreateDefaultContext()
    system.GetInputPort("robot_state").FixValue(
        context, np.concatenate([q, np.zeros(scene.plant.num_velocities())]))
    return system.GetOutputPort("impulse_polyhedron").Eval(context)


@pytest.mark.parametrize("bug", [ValueError, IndexError])
def test_code_bugs_in_the_polyhedron_builders_calculation_raise(monkeypatch, builder,
                                                                reference_scenario, bug):
    monkeypatch.setattr("impact_drake.systems.impulse_polyhedron_builder."
                        "CalcPolyhedronSnapshot", _raise(bug("a bug in the math")))
    with pytest.raises(bug, match="a bug in the math"):
        _snapshot(builder, np.asarray(reference_scenario.initial_q))


def test_code_bugs_the_builder_keeps_an_expected_failure_as_its_reason(builder,
                                                                       reference_scenario):
    snapshot = _snapshot(builder, np.asarray(reference_scenario.initial_q))  # at rest
    assert snapshot.polyhedron is None and "not approaching" in snapshot.reason


@pytest.mark.parametrize("command, name", [("predict", "predict_jumps"),
                                           ("polyhedron", "CalcPolyhedronSnapshot")])
def test_code_bugs_in_predict_and_polyhedron_raise(monkeypatch, capsys, command, name):
    module = importlib.import_module(f"impact_drake.commands.{command}")
    monkeypatch.setattr(module, name, _raise(ValueError("a bug in the math")))
    with pytest.raises(ValueError, match="a bug in the math"):
        main([command, "--q", Q, "--velocity", "0.05,0,0"])
    monkeypatch.setattr(module, name, _raise(ImpactSetError("no bounded impulse set")))
    assert main([command, "--q", Q, "--velocity", "0.05,0,0"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[-1].startswith("error: ") and "no bounded impulse set" in err[-1]
