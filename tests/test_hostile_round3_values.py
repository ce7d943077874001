"""Issue 31 class 4 and 5, values that passed validation and broke Drake, and a
misleading message: an elastic joint's edge stiffness (5e-324 gave a NaN
pose; 1e300 printed 150-digit numbers) and a huge damping (blamed on the
stiffness, with advice to lower a time step already below the figure given).
Each is refused naming the key and its limit, derived from the physics: the
gravity sag K >= |tau_g| / 0.1 rad, and the explicit spring step's stability
(omega h)^2 < 4 - 2 c h (elastic_drives._check_explicit_spring_step, whose limit
tests/test_elastic_joints.py holds to Drake's own stepping)."""

import re

import pytest

from impact_drake.cli import main
from impact_drake.paths import DIAGRAMS_DIR

SCENARIO = str(DIAGRAMS_DIR / "reference_impact.yaml")
#: A number as an error line prints it: short form, never 150 digits.
SHORT_NUMBER = re.compile(r"\d{12,}")


def _diagram(capsys, tmp_path, *sets):
    argv = ["diagram", SCENARIO, "--out", str(tmp_path / "d.dot"),
            "--set", "plant_drive_model=elastic"]
    for assignment in sets:
        argv += ["--set", assignment]
    code = main(argv)
    return code, capsys.readouterr().err


def _refused(capsys, tmp_path, *sets):
    code, err = _diagram(capsys, tmp_path, *sets)
    assert code == 2 and len(err.splitlines()) == 1 and err.startswith("error: "), err
    assert not SHORT_NUMBER.search(err), err
    assert not (tmp_path / "d.dot").exists()
    return err


@pytest.mark.parametrize("stiffness", ["5e-324", "1e-300", "1e-3"])
def test_values_an_elastic_stiffness_too_soft_to_hold_the_arm(capsys, tmp_path, stiffness):
    err = _refused(capsys, tmp_path, f"plant_joint_stiffness=[{stiffness}]")
    assert "'plant_joint_stiffness'" in err and "more than 0.1 rad" in err


@pytest.mark.parametrize("stiffness", ["1e300", "1e7"])
def test_values_an_elastic_stiffness_the_step_cannot_resolve(capsys, tmp_path, stiffness):
    err = _refused(capsys, tmp_path, f"plant_joint_stiffness=[{stiffness}]")
    assert "the fastest rotor-link mode" in err and "lower the stiffness" in err
    assert "the damping is too large" not in err


@pytest.mark.parametrize("damping", ["1e300", "1e3", "16"])
def test_values_a_huge_damping_is_blamed_on_the_damping(capsys, tmp_path, damping):
    """The message names the damping and a limit below the given value; the
    time step it names (when any) is below the scenario's 0.5 ms, not above."""
    err = _refused(capsys, tmp_path, "plant_joint_stiffness=[1e4]",
                   f"plant_joint_damping=[{damping}]")
    assert "the damping is too large, not the stiffness" in err
    limit = float(re.search(r"lower the damping below \[([0-9.e+-]+),", err).group(1))
    assert limit < float(damping)
    step = re.search(r"the time step these take is below ([0-9.e+-]+) s", err)
    assert step is None or float(step.group(1)) < 5e-4
    assert step is not None or "no time step from the smallest" in err


def _damping_limit(capsys, tmp_path):
    err = _refused(capsys, tmp_path, "plant_joint_stiffness=[1e4]", "plant_joint_damping=[1e3]")
    return float(re.search(r"lower the damping below \[([0-9.e+-]+),", err).group(1))


@pytest.mark.parametrize("factor, refused", [(0.99, False), (1.01, True)])
def test_values_the_damping_limit_named_is_the_edge(capsys, tmp_path, factor, refused):
    """The limit the message names is the check's edge: 1 % below builds, 1 %
    above is refused (the limit itself is Drake's: test_elastic_joints)."""
    damping = factor * _damping_limit(capsys, tmp_path)
    code, err = _diagram(capsys, tmp_path, "plant_joint_stiffness=[1e4]",
                         f"plant_joint_damping=[{damping!r}]")
    assert (code == 2) == refused, err
    assert (tmp_path / "d.dot").exists() != refused
