"""Tests of the calibrated form (issue 29 sections 1-2): the fit
(impact/calibrated_impulses.py) contains its impacts and flags an outlier, the
calibrated QP's rows hold at every vertex of the set at random states, its
model limit is the set's, the run-time check, the command's input checks, and
short closed loops of `calibrate` then the calibrated form (at Experiment 1's
posture, and calibrated at each of three self-motion postures)."""

import dataclasses
import json
import re
import types

import numpy as np
import pytest

from impact_drake.batch import LoadJobScenario
from impact_drake.calibration.impacts import ApproachScenario, RunApproach
from impact_drake.calibration.study import RunCalibration
from impact_drake.commands.calibrate import DEFAULT_IMPACTS
from impact_drake.control.single_arm import ImpactAwareQp
from impact_drake.form_limits import CalcFeasibleSpeedLimits, CalcPostureMaps
from impact_drake.impact.calibrated_impulses import (
    CalibrationError, FitCalibratedSet, restitution_estimates)
from impact_drake.impact.predictions import task_space_jump_map
from impact_drake.impact_point import CalcInverseInertia
from impact_drake.postures import (
    ImpactPosture, ImpactPostureSolver, ImpactTarget, SampleImpactPostures)
from impact_drake.robot import joint_velocity_limits
from impact_drake.scenario import (
    CalibratedSetConfig, LoadScenario, ResolveCalibratedSet, ResolvePolyhedronParameters,
    ScenarioError)
from impact_drake.scene import MakeScene
from impact_drake.single_arm.calibration_check import CalibrationCheck

from conftest import DIAGRAMS_DIR, assert_bad_input, run

NORMAL = np.array([-1.0, 0.0, 0.0])      # Experiment 1's wall normal
TANGENT = np.array([0.0, 0.0, -1.0])


def synthetic_impacts(rng, count=6, noise=0.01):
    """Impulses offset + slope x speed along n and t (the shape measured in
    the QP loop), with Gaussian noise (N s) on every component."""
    speeds = np.linspace(0.015, 0.03, count)
    impulses = (np.outer(0.25 + 17.0 * speeds, NORMAL) + np.outer(0.03 + 2.0 * speeds, TANGENT)
                + rng.normal(0.0, noise, (count, 3)))
    return impulses, speeds


def test_the_fit_contains_every_calibration_impulse_and_flags_an_outlier():
    rng = np.random.default_rng(7)
    for trial in range(20):
        impulses, speeds = synthetic_impacts(rng, count=int(rng.integers(3, 12)))
        calibrated, fits = FitCalibratedSet(impulses, speeds, NORMAL)
        for impulse, speed in zip(impulses, speeds):
            assert calibrated.Mismatch(impulse, speed) is None, trial
        assert calibrated.max_speed == pytest.approx(1.5 * speeds.max())
        if len(speeds) > 5:  # the normal fit finds the synthetic line within the noise
            assert fits[0].slope == pytest.approx(17.0, abs=6.0)
        # An impact 40 % above the normal fit at the fastest speed is outside.
        normal_hi = calibrated.intervals_at(speeds[-1])[0, 1]
        outlier = impulses[-1] + 0.4 * normal_hi * NORMAL
        assert "normal impulse" in calibrated.Mismatch(outlier, speeds[-1])
        # So is an approach beyond the extrapolation rule's limit.
        assert "extrapolation" in calibrated.Mismatch(impulses[-1], 1.01 * calibrated.max_speed)


def test_the_fit_refuses_what_it_cannot_fit():
    impulses, speeds = synthetic_impacts(np.random.default_rng(1), count=3)
    with pytest.raises(CalibrationError, match="span at least 20%"):
        FitCalibratedSet(impulses, [0.02, 0.021, 0.022], NORMAL)
    with pytest.raises(CalibrationError, match="at least 3 impacts"):
        FitCalibratedSet(impulses[:2], speeds[:2], NORMAL)
    with pytest.raises(CalibrationError, match="push the tool back"):
        FitCalibratedSet(-impulses, speeds, NORMAL)
    with pytest.raises(CalibrationError, match="approach speed > 0"):
        FitCalibratedSet(impulses, -speeds, NORMAL)


def test_restitution_is_the_impulse_after_compression_over_that_before():
    whole = np.array([[-0.65, 0.0, -0.1]])
    compression = np.array([[-0.5, 0.0, -0.05]])
    assert restitution_estimates(whole, compression, NORMAL) == pytest.approx([0.3])


def calibrated_config(seed=3, q_contact=(0.0,) * 7):
    impulses, speeds = synthetic_impacts(np.random.default_rng(seed))
    calibrated, _ = FitCalibratedSet(impulses, speeds, NORMAL)
    return CalibratedSetConfig(
        normal_W=calibrated.normal.tolist(), tangent_W=calibrated.tangent.tolist(),
        offset_impulse=calibrated.offset.tolist(),
        impulse_per_speed=calibrated.per_speed.tolist(), max_speed=calibrated.max_speed,
        q_contact=list(q_contact), plant_drive_model="fr3_reflected_inertia",
        loop_form="robust", speeds=speeds.tolist(), impulses_W=impulses.tolist())


@pytest.fixture(scope="module")
def calibrated_experiment(experiment):
    controller = dataclasses.replace(experiment.controller, form="calibrated",
                                     calibrated_set=calibrated_config(), solver="daqp")
    return dataclasses.replace(experiment, controller=controller)


@pytest.fixture(scope="module")
def scene(experiment):
    return MakeScene(experiment)


def impact_posture(scene, scenario):
    solver = ImpactPostureSolver(scene.controller_model)
    q0 = np.asarray(scenario.initial_q, float)
    target, R_WT = ImpactTarget(solver, q0, scene.wall_normal_W, scene.wall_point_W)
    return solver, ImpactPosture(solver, q0, target, R_WT)


def test_the_calibrated_rows_hold_at_every_vertex_of_the_set(scene, calibrated_experiment):
    """At random states near the wall, approaching at 0.01-0.1 m/s: every
    vertex of B_P + s B_m at the commanded speed s keeps the impulsive torques
    (eq. 30) and post-impact joint velocities (eq. 29) within bounds, on the
    controller model written out here, and s <= max_speed; some state binds."""
    config = calibrated_experiment.controller
    calibrated = ResolveCalibratedSet(config.calibrated_set)
    params = ResolvePolyhedronParameters(calibrated_experiment)
    qp = ImpactAwareQp(scene.controller_model, scene.wall_normal_W, scene.wall_point_W,
                       calibrated_experiment.initial_q, config, params)
    solver, q_contact = impact_posture(scene, calibrated_experiment)
    model = scene.controller_model
    v_lo, v_hi = joint_velocity_limits(model.plant, model.robot)
    bounds = np.asarray(config.impulsive_torque_bounds)
    rng = np.random.default_rng(11)
    checked, largest = 0, 0.0
    for _ in range(30):
        q = q_contact + rng.normal(0.0, 0.02, 7)
        _, J6 = solver.ToolPose(q)
        v1 = np.linalg.lstsq(J6, np.concatenate([np.zeros(3), -scene.wall_normal_W]),
                             rcond=None)[0]
        v = rng.uniform(0.01, 0.1) * v1
        tick = qp.Step(q, v, 1.0, -1.0, np.zeros(qp.num_x))
        if not (tick.solved and tick.aware) or tick.predictions.normal_velocity_slack > 1e-9:
            continue
        s = tick.predictions.approach_speed
        assert s <= calibrated.max_speed + 1e-9
        point = model.impact_model.Calc(q, v)
        W = CalcInverseInertia(point, "crb")
        iotas = calibrated.vertices_at(s).T                            # 3 x 64
        torque = (point.J.T @ iotas) * params.peak_force_per_impulse
        velocity = tick.v_next[:, None] + task_space_jump_map(point.J, W) @ iotas
        ratios = np.concatenate([np.abs(torque).max(axis=1) / bounds,
                                 velocity.max(axis=1) / v_hi, velocity.min(axis=1) / v_lo])
        assert ratios.max() <= 1.0 + 1e-6, ratios
        checked, largest = checked + 1, max(largest, ratios.max())
    assert checked >= 10
    assert largest == pytest.approx(1.0, abs=1e-4)  # the rows bind, not a vacuous check


def test_the_calibrated_limit_is_where_a_vertex_meets_its_bound(scene, calibrated_experiment):
    calibrated = ResolveCalibratedSet(calibrated_experiment.controller.calibrated_set)
    _, q = impact_posture(scene, calibrated_experiment)
    solver = ImpactPostureSolver(scene.controller_model)
    _, J6 = solver.ToolPose(q)
    kinematics = scene.controller_model.impact_model.Calc(q, np.zeros(7))
    params = ResolvePolyhedronParameters(calibrated_experiment)
    bounds = np.asarray(calibrated_experiment.controller.impulsive_torque_bounds)
    model = scene.controller_model
    limits = CalcFeasibleSpeedLimits(kinematics, J6, scene.wall_normal_W, params, bounds,
                                     joint_velocity_limits(model.plant, model.robot),
                                     calibrated=calibrated).limits
    maps = CalcPostureMaps(kinematics, J6, scene.wall_normal_W, params)
    speed = limits["calibrated"].speed

    def worst_torque_ratio(s):
        return (np.abs(maps.torque_map @ calibrated.vertices_at(s).T).max(axis=1)
                / bounds).max()

    if limits["calibrated"].quantity == "calibration_max_speed":
        assert speed == calibrated.max_speed and worst_torque_ratio(speed) <= 1.0
    else:
        assert worst_torque_ratio(speed) == pytest.approx(1.0, abs=1e-9)
    assert "calibrated" not in CalcFeasibleSpeedLimits(
        kinematics, J6, scene.wall_normal_W, params, bounds,
        joint_velocity_limits(model.plant, model.robot)).limits


def test_the_run_time_check_flags_a_mismatch_and_a_move(calibrated_experiment):
    config = calibrated_experiment.controller.calibrated_set
    impulse, speed = np.asarray(config.impulses_W[2]), config.speeds[2]

    def check(impulse, q):
        report = types.SimpleNamespace(impact_impulse_W=impulse, contact_velocity=speed,
                                       kinematics=types.SimpleNamespace(q=np.asarray(q)))
        return CalibrationCheck(calibrated_experiment, report)

    block, warnings = check(impulse, config.q_contact)
    assert block["inside"] and block["next_approach_form"] == "calibrated" and warnings == []
    block, warnings = check(2.0 * impulse, config.q_contact)
    assert not block["inside"] and block["next_approach_form"] == "predicted"
    assert any("calibration mismatch" in w and "calibrate" in w for w in warnings)
    block, warnings = check(impulse, np.asarray(config.q_contact) + 0.1)
    assert block["inside"] and "0.100 rad" in block["provenance_differences"][0]


def test_a_bad_calibrated_set_is_refused_naming_its_key(experiment):
    with pytest.raises(ScenarioError, match="needs 'controller.calibrated_set'"):
        ResolveCalibratedSet(None)
    good = calibrated_config()
    for change, key in ((dict(normal_W=[2.0, 0.0, 0.0]), "normal_W"),
                        (dict(tangent_W=[-1.0, 0.0, 0.0]), "tangent_W"),
                        (dict(offset_impulse=[[1.0, 0.0]] * 3), "offset_impulse[0]"),
                        (dict(impulse_per_speed=[[0.0, 1.0]] * 2), "impulse_per_speed"),
                        (dict(max_speed=float("nan")), "max_speed"),
                        (dict(speeds=[0.02]), "speeds")):
        with pytest.raises(ScenarioError, match=re.escape(f"calibrated_set.{key}")):
            ResolveCalibratedSet(dataclasses.replace(good, **change))


def test_calibrate_refuses_bad_input(capsys, tmp_path):
    scenario = DIAGRAMS_DIR / "experiment1_predicted.yaml"
    for impacts in ("2", "51"):
        code, _, err = run(capsys, "calibrate", scenario, "--impacts", impacts,
                           "--out", tmp_path / "out")
        assert_bad_input(code, err, "--impacts", impacts)
    code, _, err = run(capsys, "calibrate", DIAGRAMS_DIR / "reference_impact.yaml",
                       "--out", tmp_path / "out")
    assert_bad_input(code, err, "impact-aware QP")
    code, _, err = run(capsys, "simulate", scenario, "--set", "controller.form=calibrated",
                       "--out", tmp_path / "out")
    assert_bad_input(code, err, "controller.calibrated_set")
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_calibrate_then_the_calibrated_form_stays_within_its_bounds(capsys, tmp_path):
    """Three calibration impacts in Experiment 1's predicted loop, then the
    calibrated form in the same loop (the scenario's start): every bound held,
    the impulse inside the set, the contact speed within the model limit."""
    out = tmp_path / "cal"
    code, stdout, err = run(capsys, "calibrate", DIAGRAMS_DIR / "experiment1_predicted.yaml",
                            "--impacts", "3", "--out", out, "--json")
    assert code == 0, err
    report = json.loads(stdout)
    assert report["bounds_broken"] == 0 and len(report["impacts"]) == 3
    scenario = LoadScenario(out / "calibration.yaml")
    assert scenario.controller.form == "calibrated"
    code, _, err = run(capsys, "simulate", out / "calibration.yaml", "--no-record",
                       "--out", tmp_path / "sim")
    assert code == 0, err
    summary = json.loads((tmp_path / "sim" / "calibration.summary.json").read_text())
    assert summary["verdict"]["safe"], summary["verdict"]
    assert summary["calibration"]["inside"], summary["calibration"]
    limit = report["model_limits"]["calibrated"]["speed"]
    assert summary["contact_velocity_at_impact"] <= limit * 1.02


def test_learning_falls_back_to_the_predicted_set_after_a_mismatch(monkeypatch, experiment):
    """RunOnlineLearning's hits on synthetic impacts (the simulations replaced):
    3 calibration impacts, calibrated hits on the refitted set, an outlier at
    hit 5 sends hit 6 to the predicted set held to the fastest inside speed,
    and hit 7 is calibrated again."""
    from impact_drake.calibration import learning
    from impact_drake.calibration.impacts import CalibrationImpact

    scenario = dataclasses.replace(experiment, controller=dataclasses.replace(
        experiment.controller, form="predicted", calibration="online"))
    scene = MakeScene(scenario)
    ran = []

    def impact(speed, scale=1.0):
        iota = scale * ((0.25 + 17.0 * speed) * NORMAL + (0.03 + 2.0 * speed) * TANGENT)
        safe = {"safe": True, "broken": [], "tightest": {"ratio": 0.5, "joint": 6}}
        return CalibrationImpact(speed, speed, iota.tolist(), 0.03, (0.8 * iota).tolist(), safe)

    def run_approach(run_scenario, speed):
        config = run_scenario.controller
        ran.append((config.form, config.max_approach_speed, speed))
        hit = impact(speed, scale=1.15 if len(ran) == 2 else 1.0)  # hit 5: an outlier
        calibration = None
        if config.form == "calibrated":
            mismatch = ResolveCalibratedSet(config.calibrated_set).Mismatch(
                np.asarray(hit.impulse_W), speed)
            calibration = {"inside": mismatch is None, "mismatch": mismatch}
        return hit, types.SimpleNamespace(calibration=calibration)

    monkeypatch.setattr(learning, "RunCalibrationImpact", lambda s, speed: impact(speed))
    monkeypatch.setattr(learning, "RunApproach", run_approach)
    monkeypatch.setattr(learning, "FindSimulatedSafeSpeeds", lambda *a, **k: [
        types.SimpleNamespace(contact_speed=0.05)])
    result, config = learning.RunOnlineLearning("unused.yaml", (), scenario, scene, 7,
                                                progress=False)
    assert len(config.speeds) == 7  # the last set is fitted to every hit
    forms = [hit["form"] for hit in result["hits"]]
    assert forms == ["robust"] * 3 + ["calibrated", "calibrated", "predicted", "calibrated"]
    assert [hit["inside_set"] for hit in result["hits"][3:]] == [True, False, None, True]
    inside_speeds = [h["contact_speed"] for h in result["hits"][:4]]
    assert ran[2][1] == pytest.approx(max(inside_speeds))   # the fallback's cap
    assert ran[2][2] <= max(inside_speeds) + 1e-12
    assert result["mismatches"] == 1 and result["oracle_safe_contact_speed"] == 0.05
    assert result["stopped"] is None


def test_a_set_value_the_overlay_cannot_record_is_refused_before_any_impact(capsys, tmp_path):
    code, _, err = run(capsys, "calibrate", DIAGRAMS_DIR / "experiment1_predicted.yaml",
                       "--set", "controller=!ImpactAwareQpConfig {form: robust}",
                       "--out", tmp_path / "out")
    assert_bad_input(code, err, "YAML tag")
    assert "calibration impact" not in err and not (tmp_path / "out").exists()


def test_the_learning_plot_draws_every_form_and_the_oracle(tmp_path):
    from impact_drake.calibration.plots import PlotLearning
    hits = [{"form": form, "contact_speed": 0.01 * (i + 1), "largest_bound_ratio": 0.5,
             "model_limit": None if form == "robust" else 0.01 * (i + 1),
             "inside_set": None if form != "calibrated" else i != 4}
            for i, form in enumerate(["robust"] * 3 + ["calibrated"] * 2 + ["predicted"])]
    path = PlotLearning({"hits": hits, "oracle_safe_contact_speed": 0.05},
                        tmp_path / "learning.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000


@pytest.mark.slow
@pytest.mark.parametrize("posture", range(3))
def test_the_calibrated_form_stays_within_its_bounds_at_three_postures(experiment, posture):
    """Issue 29's closed-loop test, calibrated at each posture: Experiment 1's
    contact point from three self-motion postures (SampleImpactPostures, seed
    11, as test_feasible_speed's predicted-form test), each started 1.5 cm back
    along the normal; `calibrate`'s default 6 calibration impacts in that same
    short loop (bounds held), then one run of the calibrated form on its own
    set: a limit above 0, every measured bound held, no QP failure, the
    contact speed within the set's model limit. (With 3 impacts the fit has
    one degree of freedom: at posture 1 its 3-sigma offset box alone broke
    joint 6's bound, a limit of 0, and the form never reached the wall.)"""
    scene = MakeScene(experiment)
    solver = ImpactPostureSolver(scene.controller_model)
    q0 = np.asarray(experiment.initial_q, float)
    n = scene.wall_normal_W
    target, R_WT = ImpactTarget(solver, q0, n, scene.wall_point_W)
    q_contact = SampleImpactPostures(solver, ImpactPosture(solver, q0, target, R_WT), target, 3,
                                     seed=11)[posture]
    X_WT, _ = solver.ToolPose(q_contact)
    q_start = solver.Solve(q_contact, X_WT.translation() + 0.015 * n, target.tool_axis_T, -n,
                           X_WT.rotation())
    path = str(DIAGRAMS_DIR / "experiment1_predicted.yaml")
    overrides = (f"initial_q={q_start.tolist()}", "controller.solver=daqp")
    scenario = LoadJobScenario(path, overrides)
    calibration = RunCalibration(path, overrides, scenario, MakeScene(scenario),
                                 DEFAULT_IMPACTS, progress=False)
    assert calibration.report["bounds_broken"] == 0
    calibrated = LoadScenario(data=calibration.overlay)
    limit = calibration.report["model_limits"]["calibrated"]["speed"]
    assert limit > 0.0
    impact, summary = RunApproach(ApproachScenario(calibrated, calibrated.controller, limit),
                                  limit)
    assert summary.form == "calibrated" and summary.qp_failures == 0
    assert impact.verdict["safe"], impact.verdict["tightest"]
    assert impact.contact_speed <= 1.05 * limit
