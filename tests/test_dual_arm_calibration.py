"""Tests of Experiment 2's calibrated form (issue 29 section 4): the dual-arm
QP's rows hold at every vertex of each arm's own set at random states, each
refusal of a bad `dual_arm` calibrated block names its key (one error line,
nothing written), the summary's per-palm check, and `calibrate` on a dual-arm
scenario (slow)."""

import dataclasses
import types

import numpy as np
import pytest
import yaml

from impact_drake.calibration.dual_arm import DualArmCalibrationOverlay
from impact_drake.calibration.study import CalibratedSetOf
from impact_drake.control.dual_arm import DualArmImpactAwareQp
from impact_drake.control.ticks import GraspInputs
from impact_drake.dual_arm.scenario import (
    DualArmCalibratedSets, DualArmScenario, LoadDualArmScenario,
    ResolveDualArmPolyhedronParameters)
from impact_drake.dual_arm.scene import MakeDualArmControllerModel
from impact_drake.dual_arm.simulation import RunDualArmSimulation
from impact_drake.dual_arm.summary import SummarizeDualArm
from impact_drake.impact.predictions import task_space_jump_map
from impact_drake.impact_point import CalcInverseInertia
from impact_drake.robot import CalcFramePoseAndJacobian, joint_velocity_limits
from impact_drake.scenario import ResolveCalibratedSet

from conftest import DIAGRAMS_DIR, assert_bad_input, run

IMPACT_POSTURE = [0.0, 0.10, 0.0, -1.80, 0.0, 3.47, 0.785]
#: Each arm's box normal (out of the box toward its palm) and the measured
#: tangential direction (down: the palms' friction holds the box up).
NORMALS = {"left": np.array([-1.0, 0.0, 0.0]), "right": np.array([1.0, 0.0, 0.0])}
DOWN = np.array([0.0, 0.0, -1.0])


def arm_set(arm: str, slope: float, seed: int):
    """A set fitted to synthetic impacts offset + slope x speed along the
    arm's normal, a smaller share down, with noise."""
    rng = np.random.default_rng(seed)
    speeds = np.linspace(0.015, 0.03, 6)
    impulses = (np.outer(0.3 + slope * speeds, NORMALS[arm])
                + np.outer(0.1 + 3.0 * speeds, DOWN) + rng.normal(0.0, 0.01, (6, 3)))
    runs = [types.SimpleNamespace(impulse_W=impulse, contact_speed=speed)
            for impulse, speed in zip(impulses, speeds)]
    # A dual-arm scenario: a drive model and no wall.
    scenario = types.SimpleNamespace(plant_drive_model="fr3_reflected_inertia")
    return CalibratedSetOf(runs, NORMALS[arm], scenario, IMPACT_POSTURE, "robust")[0]


#: Two different sets, so that an arm held to the other's set fails the test.
SETS = DualArmCalibratedSets(left=arm_set("left", 20.0, 1), right=arm_set("right", 30.0, 2))


@pytest.fixture(scope="module")
def calibrated():
    scenario = DualArmScenario()
    scenario = dataclasses.replace(scenario, dual_arm=dataclasses.replace(
        scenario.dual_arm, form="calibrated", calibrated_sets=SETS))
    model = MakeDualArmControllerModel(scenario)
    parameters = ResolveDualArmPolyhedronParameters(scenario)
    qp = DualArmImpactAwareQp(model, scenario.expected_box_center, scenario.expected_box_width,
                              scenario.initial_q, scenario.dual_arm, scenario.grasp, parameters)
    return scenario, model, parameters, qp


def approach_state(model, rng):
    """Both palms near their faces, each approaching along its normal at
    0.01-0.1 m/s (the palm frame's orientation held)."""
    q = np.array(IMPACT_POSTURE * 2) + 0.02 * rng.standard_normal(14)
    context = model.plant.CreateDefaultContext()
    model.plant.SetPositions(context, q)
    v = np.zeros(14)
    for arm in model.arms:
        _, J = CalcFramePoseAndJacobian(model.plant, context, arm.palm_frame)
        idx = arm.velocity_indices
        twist = np.concatenate([np.zeros(3), -NORMALS[arm.name]])
        v[idx] = rng.uniform(0.01, 0.1) * np.linalg.lstsq(J[:, idx], twist, rcond=None)[0]
    return q, v


def test_each_arms_calibrated_rows_hold_at_every_vertex_of_its_set(calibrated):
    """At every aware tick without slack: each arm's commanded approach speed
    s is within its set's max_speed, and every vertex of its B_P + s B_m keeps
    its impulsive torques (eq. 30) and post-impact joint velocities (eq. 29)
    within bounds, on the controller model written out here; some state binds
    each arm (the check is not vacuous)."""
    scenario, model, parameters, qp = calibrated
    bounds = np.asarray(scenario.dual_arm.impulsive_torque_bounds)
    v_lo, v_hi = joint_velocity_limits(model.plant)
    rng = np.random.default_rng(5)
    grasp = GraspInputs((False, False), (np.zeros(3), np.zeros(3)), -1.0)
    checked, largest = {"left": 0, "right": 0}, {"left": 0.0, "right": 0.0}
    for _ in range(120):
        q, v = approach_state(model, rng)
        tick = qp.Step(q, v, 0.5, grasp, np.zeros(qp.num_x))
        if not tick.solved:
            continue
        for arm, state in zip(model.arms, tick.arms):
            if not state.aware or state.slack > 1e-9:
                continue
            idx = arm.velocity_indices
            s = max(-state.normal_velocity, 0.0)
            calibrated_set = ResolveCalibratedSet(getattr(SETS, arm.name))
            assert s <= calibrated_set.max_speed + 1e-9
            point = arm.impact_model.Calc(q, v)
            J = point.J[:, idx]
            iotas = calibrated_set.vertices_at(s).T
            torque = J.T @ iotas * parameters.peak_force_per_impulse
            velocity = (tick.v_next[idx][:, None]
                        + task_space_jump_map(J, CalcInverseInertia(point, "crb")) @ iotas)
            ratios = np.concatenate([np.abs(torque).max(axis=1) / bounds,
                                     velocity.max(axis=1) / v_hi[idx],
                                     velocity.min(axis=1) / v_lo[idx]])
            assert ratios.max() <= 1.0 + 1e-6, (arm.name, ratios)
            checked[arm.name] += 1
            largest[arm.name] = max(largest[arm.name], ratios.max())
    for arm in checked:
        assert checked[arm] >= 5, checked
        assert largest[arm] == pytest.approx(1.0, abs=1e-4), largest


def write_scenario(tmp_path, dual_arm: dict) -> str:
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump({"base": str(DIAGRAMS_DIR / "experiment2_box.yaml"),
                                    "dual_arm": dual_arm}, sort_keys=False))
    return str(path)


def sets_mapping(**changes) -> dict:
    sets = {arm: dataclasses.asdict(getattr(SETS, arm)) for arm in ("left", "right")}
    for arm in sets:
        del sets[arm]["wall"]
    for key, value in changes.items():
        arm, _, field = key.partition("__")
        if value is None:
            del sets[arm]
        else:
            sets[arm][field] = value
    return sets


@pytest.mark.parametrize("dual_arm, fragments", [
    ({"form": "calibrated"},
     ["'dual_arm.form' calibrated needs 'dual_arm.calibrated_sets'"]),
    ({"form": "calibrated", "calibrated_sets": sets_mapping(right=None)},
     ["'dual_arm.form' calibrated needs 'dual_arm.calibrated_sets.right'"]),
    ({"form": "calibrated",
      "calibrated_sets": sets_mapping(left__offset_impulse=[[0.0, 0.1], [0.0, 0.2]])},
     ["'dual_arm.calibrated_sets.left.offset_impulse' must list 3 intervals"]),
    ({"form": "calibrated", "calibrated_sets": sets_mapping(right__normal_W=[2.0, 0.0, 0.0])},
     ["'dual_arm.calibrated_sets.right.normal_W' must be a unit vector"]),
    ({"form": "calibrated", "calibrated_sets": sets_mapping(left__speeds=[0.02])},
     ["'dual_arm.calibrated_sets.left.speeds'"]),
    ({"form": "predicted", "calibrated_sets": sets_mapping()},
     ["'dual_arm.calibrated_sets' needs 'dual_arm.form' calibrated, got predicted"]),
    ({"max_approach_speed": 0.0}, ["'dual_arm.max_approach_speed' must be > 0"]),
])
def test_a_bad_calibrated_block_is_refused_naming_its_key(capsys, tmp_path, dual_arm, fragments):
    out = tmp_path / "out"
    code, _, err = run(capsys, "simulate", write_scenario(tmp_path, dual_arm), "--no-record",
                       "--out", out)
    assert_bad_input(code, err, *fragments)
    assert not out.exists()


def test_an_unknown_arm_is_refused(capsys, tmp_path):
    sets = sets_mapping()
    sets["middle"] = sets.pop("right")
    code, _, err = run(capsys, "simulate", write_scenario(
        tmp_path, {"form": "calibrated", "calibrated_sets": sets}), "--out", tmp_path / "out")
    assert_bad_input(code, err, "middle")
    assert not (tmp_path / "out").exists()


def test_calibrate_refuses_a_dual_arm_scenario_without_the_aware_qp(capsys, tmp_path):
    out = tmp_path / "cal"
    code, _, err = run(capsys, "calibrate", DIAGRAMS_DIR / "experiment2_unaware.yaml",
                       "--out", out)
    assert_bad_input(code, err, "dual_arm.impact_aware: true")
    code, _, err = run(capsys, "calibrate", DIAGRAMS_DIR / "experiment2_box.yaml",
                       "--impacts", "2", "--out", out)
    assert_bad_input(code, err, "--impacts")
    assert not out.exists()


def test_the_overlay_records_each_arms_set_and_loads_back(tmp_path):
    path = write_scenario(tmp_path, {})
    overlay = DualArmCalibrationOverlay(path, ("duration=2.0",),
                                        {"left": SETS.left, "right": SETS.right})
    (tmp_path / "calibration.yaml").write_text(overlay)
    loaded = LoadDualArmScenario(tmp_path / "calibration.yaml")
    assert loaded.dual_arm.form == "calibrated" and loaded.duration == 2.0
    assert "wall" not in overlay
    for arm in ("left", "right"):
        assert getattr(loaded.dual_arm.calibrated_sets, arm) == getattr(SETS, arm)


@pytest.mark.slow
def test_the_calibrated_grab_holds_each_arms_bounds_in_closed_loop():
    """Experiment 2's grab with each arm on its own set, cut 0.1 s after the
    impacts: every aware tick's predicted impulsive torque without slack (the
    set's vertices at the commanded speed) within tau_bar, on most aware ticks,
    both palms meet the box no faster than their sets' max_speed (5 % for the
    PD's lag), and each palm's summary entry checks its impulse against its
    own set."""
    scenario = LoadDualArmScenario(DIAGRAMS_DIR / "experiment2_box.yaml")
    scenario = dataclasses.replace(scenario, duration=2.6, dual_arm=dataclasses.replace(
        scenario.dual_arm, form="calibrated", calibrated_sets=SETS))
    result = RunDualArmSimulation(scenario, progress=False)
    summary = SummarizeDualArm(result)
    bounds = np.asarray(scenario.dual_arm.impulsive_torque_bounds)
    logs = result.controller_logs
    phase, torque = logs["arm_phase"], logs["predicted_impulsive_torque"]
    assert summary.qp_failures == 0
    for i, contact in enumerate(summary.contacts):
        aware = (phase[i] > 0.5) & (logs["normal_velocity_slack"][i] <= 1e-9)
        assert aware.sum() > 0.5 * (phase[i] > 0.5).sum()
        predicted = np.abs(torque[7 * i:7 * i + 7, aware]).max(axis=1)
        assert np.all(predicted <= bounds + 1e-6), predicted
        max_speed = getattr(SETS, contact.name).max_speed
        assert contact.contact_velocity_at_impact <= 1.05 * max_speed
        assert contact.feasible_speed["limits"]["calibrated"]["speed"] <= max_speed + 1e-12
        block = contact.calibration
        assert block["max_speed"] == max_speed
        assert block["inside"] == (block["mismatch"] is None)
        assert any(w.startswith(f"{contact.name} palm: calibration") for w in summary.warnings) \
            == (not block["inside"] or bool(block["provenance_differences"]))


@pytest.mark.slow
def test_calibrate_stops_at_a_grab_that_breaks_a_bound_and_writes_nothing(capsys, tmp_path):
    """Experiment 2's first calibration grab (0.5 x the ceiling) breaks joint
    6 by the summary's verdict (the whole force transient, the squeeze
    included: docs/calibration.md), so `calibrate --impacts 3` stops there."""
    out = tmp_path / "cal"
    code, _, err = run(capsys, "calibrate", DIAGRAMS_DIR / "experiment2_box.yaml",
                       "--impacts", "3", "--out", out)
    assert_bad_input(code, err, "calibration impact of the left palm", "joint 6",
                     "nothing written")
    assert not out.exists()
