"""Shared fixtures and helpers: the default scenes, loaded once per test
session; the command-line helpers (run, assert_bad_input, scenario_file,
no_meshcat) and the recorded-tick replay's (QP_TICKS, flat, ticks). Test
modules import from here, never from each other."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from impact_drake.impact import COMPILED_KERNELS_AVAILABLE
from impact_drake.paths import DIAGRAMS_DIR
from impact_drake.scenario import LoadScenario


def pytest_sessionstart(session):
    """Fills numba's cache before any test runs, so that no test's own output
    (in process or in a CLI subprocess) holds the first compile's note."""
    if COMPILED_KERNELS_AVAILABLE:
        import impact_drake.impact.compiled_commands  # noqa: F401  (imports compiled)
        import impact_drake.impact.compiled_dual_arm  # noqa: F401
        import impact_drake.impact.compiled_multibody  # noqa: F401

REFERENCE_SCENARIO = DIAGRAMS_DIR / "reference_impact.yaml"

#: Experiment 1's recorded QP ticks (tests/data/record_qp_ticks.py writes them).
QP_TICKS = Path(__file__).parent / "data" / "qp_ticks.npz"


@pytest.fixture(scope="session")
def reference_scenario():
    return LoadScenario(REFERENCE_SCENARIO)


@pytest.fixture(scope="session")
def experiment():
    return LoadScenario(DIAGRAMS_DIR / "experiment1.yaml")


#: Experiment 1's approach line, 1.5 cm before the wall (x = 0.725 m, z = 0.68 m,
#: tool along +x), found by the same kinematics as the scenario's initial_q.
NEAR_WALL_Q = [0.0, 0.052, 0.0, -1.864, 0.0, 3.487, 0.785]


def short_experiment(experiment, **controller_changes):
    """Experiment 1 starting 1.5 cm from the wall, inside the aware zone, so
    that the run is short."""
    controller = dataclasses.replace(experiment.controller, **controller_changes)
    return dataclasses.replace(experiment, initial_q=NEAR_WALL_Q, controller=controller,
                               duration=0.9)


def advance_one_tick(system, context, time=None):
    """One tick of `system`'s periodic discrete update, as the Simulator does
    it: at `time` (if given), x_d <- the update evaluated at the context."""
    if time is not None:
        context.SetTime(time)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "slow: closed-loop runs, local Dask clusters, Chromium "
        "(`make test` runs them, `make test-fast` skips them)")


# --- Shared by the command-line tests (hostile input, reliability) -----------------

def scenario_file(tmp_path, text="", name="s.yaml", base=REFERENCE_SCENARIO, duration=0.02):
    """A scenario file over `base`, `duration` seconds long, with `text` appended."""
    path = tmp_path / name
    path.write_text(f"base: {base}\nduration: {duration}\n{text}")
    return path


def run(capsys, *argv):
    """impact-drake `argv` in this process: (exit code, stdout, stderr)."""
    from impact_drake.cli import main
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_bad_input(code, err, *fragments):
    """Exit 2, one `error:` line containing every fragment, no traceback."""
    assert code == 2, err
    errors = [line for line in err.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1, err
    assert "Traceback" not in err and "np.float64" not in err
    for fragment in fragments:
        assert fragment in errors[0], (fragment, errors[0])
    return errors[0]


@pytest.fixture
def no_meshcat(monkeypatch):
    """Fails the test if anything starts a Meshcat server."""
    import pydrake.geometry

    def refuse(*args, **kwargs):
        raise AssertionError("a Meshcat server was started")

    monkeypatch.setattr(pydrake.geometry, "Meshcat", refuse)


# --- Shared by the recorded-tick replays -----------------------------------------------

def flat(p):
    """AwarePredictions in the fixture's layout; NaN when None."""
    if p is None:
        return np.full(26, np.nan)
    return np.concatenate([[p.approach_speed], p.impulsive_torque_bound,
                           p.post_impact_velocity_bound, p.joint_velocity_jump,
                           p.chosen_impulse, [p.normal_velocity_slack]])


def ticks(recorded, case):
    """The recorded ticks of `case` as a list of {field: value}."""
    fields = {key.split("__")[1] for key in recorded if key.startswith(case + "__")}
    count = len(recorded[f"{case}__now"])
    return [{field: recorded[f"{case}__{field}"][i] for field in fields} for i in range(count)]
