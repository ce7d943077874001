"""Tests of `impact-drake bench` (impact_drake/commands/bench.py): it prints
the figures issue 5 asks for; their values are measurements and are not
asserted against any speed."""

import json

import numpy as np
import pytest

from impact_drake.impact import COMPILED_KERNELS_AVAILABLE
from impact_drake.cli import main
from impact_drake.paths import DIAGRAMS_DIR

TIMES_US = ["controller_step_us_median", "controller_step_us_p99",
            "polyhedron_build_us_median", "polyhedron_math_us_median",
            "prediction_crb_with_plant_us_median", "prediction_crb_math_us_median",
            "prediction_all_with_plant_us_median", "prediction_all_math_us_median",
            "prediction_plant_evaluation_us_median"]


def test_json_has_every_figure(capsys):
    assert main(["bench", "--steps", "20", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["steps"] == 20 and figures["control_period_ms"] == 1.0
    assert figures["qp_failures"] == 0
    for key in TIMES_US + ["real_time_factor", "plant_only_real_time_factor",
                           "closed_loop_to_plant_only_ratio"]:
        assert np.isfinite(figures[key]) and figures[key] > 0, key
    assert figures["closed_loop_to_plant_only_ratio"] == pytest.approx(
        figures["real_time_factor"] / figures["plant_only_real_time_factor"])
    # The same closed loop with each solver; the scenario's (OSQP) is the main run.
    assert set(figures["solvers"]) == {"osqp", "daqp"}
    for solver, values in figures["solvers"].items():
        assert values["qp_failures"] == 0, solver
        for stat in ("median", "p99"):
            value = values[f"controller_step_us_{stat}"]
            assert np.isfinite(value) and value > 0, (solver, stat)
        assert np.isfinite(values["real_time_factor"]) and values["real_time_factor"] > 0
    assert figures["solvers"]["osqp"]["controller_step_us_median"] == \
        figures["controller_step_us_median"]
    assert figures["solvers"]["osqp"]["real_time_factor"] == figures["real_time_factor"]
    # With numba, the scenario's solver again on numpy alone.
    assert figures["compiled_kernels"] == COMPILED_KERNELS_AVAILABLE
    if figures["compiled_kernels"]:
        assert figures["numpy_path"]["qp_failures"] == 0
        assert figures["numpy_path"]["controller_step_us_median"] > 0
    # The fractions of the control period are the step times over 1 ms.
    for stat in ("median", "p99"):
        assert figures[f"controller_step_fraction_of_period_{stat}"] == pytest.approx(
            figures[f"controller_step_us_{stat}"] / 1e3)


def test_table_for_the_reference_controller_has_no_qp_rows(capsys):
    assert main(["bench", "--scenario", str(DIAGRAMS_DIR / "reference_impact.yaml"),
                 "--steps", "10"]) == 0
    out = capsys.readouterr().out
    assert "closed-loop real-time factor" in out and "prediction dq_crb" in out
    assert "plant-only real-time factor" in out
    assert "controller step" not in out and "QP failures" not in out


@pytest.mark.parametrize("steps", ["0", "-3"])
def test_bad_steps_exit_2(capsys, steps):
    assert main(["bench", "--steps", steps]) == 2
    assert f"--steps must be >= 1, got {steps}" in capsys.readouterr().err


SWEEP_KEYS = ["cpu_s_per_impact_median", "simulated_s_per_impact_median",
              "plant_only_cpu_s_per_impact_median", "cpu_to_plant_only_ratio",
              "diagram_build_cpu_s"]


def test_sweep_figures_sample_the_benchmark(capsys):
    """The `sweep` block: CPU per impact of the sweep's job code over a
    sample of the 250-impact benchmark, beside the plant alone for the same
    simulated time (figures only: no speed is asserted)."""
    assert main(["bench", "--scenario", str(DIAGRAMS_DIR / "reference_impact.yaml"),
                 "--steps", "5", "--sweep-impacts", "2", "--json"]) == 0
    sweep = json.loads(capsys.readouterr().out)["sweep"]
    assert sweep["impacts"] == 2 and sweep["of_impacts"] == 250
    for key in SWEEP_KEYS:
        assert np.isfinite(sweep[key]) and sweep[key] > 0, key
    # An impact lasts its approach and a few tens of ms after the detection.
    assert 0.05 < sweep["simulated_s_per_impact_median"] < 1.0


def test_the_sweep_figures_are_in_the_table_and_can_be_skipped(capsys):
    reference = str(DIAGRAMS_DIR / "reference_impact.yaml")
    assert main(["bench", "--scenario", reference, "--steps", "5", "--sweep-impacts",
                 "1"]) == 0
    out = capsys.readouterr().out
    assert "sweep, 1 of the benchmark's 250 impacts" in out
    assert "CPU / plant-only CPU" in out
    assert main(["bench", "--scenario", reference, "--steps", "5", "--no-sweep",
                 "--json"]) == 0
    assert "sweep" not in json.loads(capsys.readouterr().out)


def test_bad_sweep_impacts_exit_2(capsys):
    assert main(["bench", "--sweep-impacts", "0"]) == 2
    assert "--sweep-impacts must be in [1, 250]" in capsys.readouterr().err


def test_a_dual_arm_scenario_has_the_closed_loop_and_plant_only_figures(capsys):
    assert main(["bench", "--scenario", str(DIAGRAMS_DIR / "experiment2_box.yaml"),
                 "--steps", "20", "--no-sweep", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["steps"] == 20 and figures["control_period_ms"] == 1.0
    for key in ["real_time_factor", "plant_only_real_time_factor",
                "closed_loop_to_plant_only_ratio", "controller_step_us_median",
                "controller_step_us_p99"]:
        assert np.isfinite(figures[key]) and figures[key] > 0, key
    assert figures["closed_loop_to_plant_only_ratio"] == pytest.approx(
        figures["real_time_factor"] / figures["plant_only_real_time_factor"])
    assert figures["scenario_solver"] in ("osqp", "daqp")
    assert "polyhedron_build_us_median" not in figures  # a single arm's figures


def test_a_dual_arm_table_names_its_figures(capsys):
    assert main(["bench", "--scenario", str(DIAGRAMS_DIR / "experiment2_box.yaml"),
                 "--steps", "10", "--no-sweep", "--set", "dual_arm.solver=daqp"]) == 0
    out = capsys.readouterr().out
    assert "experiment2_box.yaml" in out and "closed loop / plant only" in out
    assert "controller step, median" in out


def test_a_humanoid_scenario_has_one_step_time_per_tick_from_its_log(capsys):
    """The whole-body QP's tick times come from its logged qp_log (the
    Context's state, not a list on the system): one per 5 ms tick."""
    from impact_drake.humanoid.scenario import LoadHumanoidScenario
    from impact_drake.humanoid.simulation import RunHumanoidSimulation
    result = RunHumanoidSimulation(LoadHumanoidScenario(
        DIAGRAMS_DIR / "experiment2_humanoid.yaml"), duration=0.05, progress=False)
    step_ms = result.controller_step_ms
    assert len(step_ms) == 10 and np.all(step_ms > 0.0) and np.all(np.isfinite(step_ms))
    assert not hasattr(result.built.controller, "_step_ms")
    assert main(["bench", "--scenario", str(DIAGRAMS_DIR / "experiment2_humanoid.yaml"),
                 "--steps", "10", "--no-sweep", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["steps"] == 10 and figures["control_period_ms"] == 5.0
    assert figures["controller_step_us_median"] > 0
