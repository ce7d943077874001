"""The feasible-speed study: the predicted impulse set, the static limits of
each form against independent computations, the bisection, the impact
postures, the predicted form in closed loop, the CLI. (The predicted form's
rows in the QP, against an independent construction of its set:
test_surviving_mutations.py.)"""

import dataclasses
import json
import subprocess
import sys
import types

import numpy as np
import pytest
from scipy.optimize import linprog

from conftest import short_experiment
from impact_drake.feasible_speed.bisection import bisect_safe_speeds
from impact_drake.form_limits import (
    CalcFeasibleSpeedLimits, CalcPostureMaps, LambdaSpeedLimit)
from impact_drake.postures import (
    ImpactPosture, ImpactPostureSolver, ImpactTarget, SampleImpactPostures)
from impact_drake.single_arm.feasible_speed_block import lambda_cancellation_warnings
from impact_drake.impact.polyhedron import friction_cone_generators, vertex_coefficients
from impact_drake.impact.predicted_impulses import (
    coulomb_impulse_direction, predicted_impulse_coefficients)
from impact_drake.impact.speed_limits import vertex_speed_limit
from impact_drake.robot import joint_velocity_limits
from impact_drake.scenario import (
    controller_form, ImpactAwareQpConfig, ResolvePolyhedronParameters, ScenarioError)
from impact_drake.scene import MakeScene

rng = np.random.default_rng(7)


def random_W():
    A = rng.normal(size=(3, 3))
    return A @ A.T + 0.05 * np.eye(3)


def integrate_impulse(W, n, v_minus, mu, restitution, steps=20000):
    """Brute-force impulse-space integration (Stronge ch. 5) with explicit
    steps in the normal impulse: slide against the slip when it is not
    (nearly) zero, else the stick impulse if inside the cone, else slide along
    the slip that the step itself starts. Independent of the closed form."""
    T = np.vstack([np.cross([1.0, 0.3, 0.1], n), np.zeros(3)])
    T[0] /= np.linalg.norm(T[0])
    T[1] = np.cross(n, T[0])
    A, w = T @ W @ T.T, T @ W @ n
    v, P = np.array(v_minus, float), np.zeros(3)
    frictionless_compression = -(n @ v) / (n @ W @ n)
    dp = 3 * frictionless_compression / steps
    compression = None
    while True:
        vt = T @ v
        if np.linalg.norm(vt) > 1e-9 * abs(n @ v_minus):
            direction = n - mu * T.T @ (vt / np.linalg.norm(vt))
        else:
            stick = -np.linalg.solve(A, w)
            if np.linalg.norm(stick) <= mu:
                direction = n + T.T @ stick
            else:  # try every slip direction, keep the self-consistent one
                angles = np.linspace(0, 2 * np.pi, 3601)
                us = np.stack([np.cos(angles), np.sin(angles)], axis=1)
                growth = np.array([T @ W @ (n - mu * T.T @ u) for u in us])
                along = np.einsum("ij,ij->i", growth, us)
                across = np.abs(growth[:, 0] * us[:, 1] - growth[:, 1] * us[:, 0])
                best = np.argmin(np.where(along > 0, across, np.inf))
                direction = n - mu * T.T @ us[best]
        v = v + W @ direction * dp
        P = P + direction * dp
        if compression is None and n @ v >= 0:
            compression = n @ P
        if compression is not None and n @ P >= (1 + restitution) * compression:
            return P


@pytest.mark.parametrize("trial", range(8))
def test_coulomb_impulse_matches_a_brute_force_integration(trial):
    W = random_W()
    n = np.array([0.0, 0.0, 1.0])
    mu = [0.05, 0.2, 0.5, 1.0][trial % 4]
    d, sticks = coulomb_impulse_direction(W, n, mu)
    if not n @ W @ d > 0:
        pytest.skip("this random W jams (n^T W d <= 0): no finite impulse to compare")
    s, c = 0.3, 0.2
    closed = (1 + c) * s * d / (n @ W @ d)
    brute = integrate_impulse(W, n, -s * n, mu, c)
    np.testing.assert_allclose(closed, brute, rtol=2e-3, atol=2e-3 * np.linalg.norm(closed))
    tangential = d - n
    assert np.linalg.norm(tangential) <= mu + 1e-12
    assert sticks == (np.linalg.norm(np.linalg.solve(
        np.array([[W[0, 0], W[0, 1]], [W[1, 0], W[1, 1]]]), W[:2, 2])) <= mu)


def test_predicted_set_spans_its_samples():
    W_crb, W_gm, n = random_W(), random_W(), np.array([1.0, 0.0, 0.0])
    C = predicted_impulse_coefficients(W_crb, W_gm, n, 0.3, (0.0, 0.3))
    assert C.shape == (4 * 3 * 2, 3)
    # Frictionless W_crb, c_lo and c_hi: eq. 12's normal impulse per unit speed.
    m_crb = 1 / (n @ W_crb @ n)
    np.testing.assert_allclose(C[0], m_crb * n, rtol=1e-12)
    np.testing.assert_allclose(C[1], 1.3 * m_crb * n, rtol=1e-12)
    np.testing.assert_allclose(C[-6], 1 / (n @ W_gm @ n) * n, rtol=1e-12)
    assert np.all(C @ n > 0)


@pytest.fixture(scope="module")
def experiment_posture(experiment):
    scene = MakeScene(experiment)
    solver = ImpactPostureSolver(scene.controller_model)
    target, R = ImpactTarget(solver, np.asarray(experiment.initial_q), scene.wall_normal_W,
                             scene.wall_point_W)
    q = ImpactPosture(solver, np.asarray(experiment.initial_q), target, R)
    return scene, solver, target, q


def test_impact_postures_reach_the_contact_point_and_normal(experiment_posture):
    scene, solver, target, q = experiment_posture
    postures = SampleImpactPostures(solver, q, target, 6, seed=3)
    assert len(postures) == 6
    for posture in postures:
        X_WT, _ = solver.ToolPose(posture)
        assert np.linalg.norm(X_WT.translation() - target.point_W) < 1e-6
        axis = X_WT.rotation() @ target.tool_axis_T
        assert np.linalg.norm(axis + scene.wall_normal_W) < 1e-6
    spread = np.std(np.array(postures), axis=0)
    assert spread.max() > 0.05   # spread over the self-motion, not six copies


def _maps(experiment, scene, solver, q):
    params = ResolvePolyhedronParameters(experiment)
    kinematics = scene.controller_model.impact_model.Calc(q, np.zeros(7))
    _, J6 = solver.ToolPose(q)
    return params, kinematics, J6, CalcPostureMaps(kinematics, J6, scene.wall_normal_W, params)


def test_robust_limit_is_the_worst_vertex_written_out(experiment, experiment_posture):
    scene, solver, _, q = experiment_posture
    params, kinematics, _, maps = _maps(experiment, scene, solver, q)
    n = scene.wall_normal_W
    K = friction_cone_generators(n, None, params.friction, params.num_generators, "outer")
    vertices = vertex_coefficients(maps.W_crb, n, K, params.restitution)
    bounds = np.array(experiment.controller.impulsive_torque_bounds)
    lo, hi = joint_velocity_limits(scene.controller_model.plant, scene.controller_model.robot)
    best, best_joint = np.inf, None
    for vertex in vertices:              # by hand: every vertex, every joint
        for j in range(7):
            tau = abs(sum(kinematics.J[k, j] * vertex[k] for k in range(3))
                      * params.peak_factor / params.impact_duration)
            if tau > 0 and bounds[j] / tau < best:
                best, best_joint = bounds[j] / tau, j + 1
            qd = maps.unit_approach_velocity[j] + maps.velocity_map[j] @ vertex
            limit = hi[j] / qd if qd > 0 else lo[j] / qd if qd < 0 else np.inf
            if limit < best:
                best, best_joint = limit, j + 1
    limit = vertex_speed_limit(vertices, maps.torque_map, maps.velocity_map,
                               maps.unit_approach_velocity, bounds, (lo, hi))
    assert limit.speed == pytest.approx(best, rel=1e-12)
    assert limit.joint == best_joint == 6 and limit.quantity == "impulsive_torque"


def test_lambda_limit_matches_scipy_linprog(experiment, experiment_posture):
    scene, solver, _, q = experiment_posture
    params, _, _, maps = _maps(experiment, scene, solver, q)
    n = scene.wall_normal_W
    K = friction_cone_generators(n, None, params.friction, params.num_generators, "outer")
    bounds = np.array(experiment.controller.impulsive_torque_bounds)
    lo, hi = joint_velocity_limits(scene.controller_model.plant, scene.controller_model.robot)
    limit = LambdaSpeedLimit(maps, maps.W_crb, n, K, params, bounds, (lo, hi))
    reach = n @ maps.W_crb @ K
    tau, dq, v1 = maps.torque_map @ K, maps.velocity_map @ K, maps.unit_approach_velocity
    N = K.shape[1]
    A = np.vstack([np.concatenate([[1.0], -reach]), np.concatenate([[-1.3], reach]),
                   np.hstack([np.zeros((7, 1)), tau]), np.hstack([np.zeros((7, 1)), -tau]),
                   np.hstack([v1[:, None], dq]), np.hstack([-v1[:, None], -dq])])
    b = np.concatenate([[0.0, 0.0], bounds, bounds, hi, -lo])
    reference = linprog(np.concatenate([[-1.0], np.zeros(N)]), A_ub=A, b_ub=b,
                        bounds=[(0, None)] * (N + 1))
    assert reference.success
    assert limit.speed == pytest.approx(reference.x[0], rel=1e-6)
    assert limit.speed > 5 * CalcFeasibleSpeedLimits(
        scene.controller_model.impact_model.Calc(q, np.zeros(7)), solver.ToolPose(q)[1], n,
        params, bounds, (lo, hi)).limits["robust"].speed


def test_lambda_limit_names_the_first_of_tied_binding_rows(experiment, experiment_posture):
    """The binding joint's torque row (joint 4 at experiment1's posture)
    copied, up to round-off, onto the joint before it with the same bound:
    both are at their bound at the LP's optimum, and the limit names the
    first, whichever round-off puts nearer. The speed is the untied LP's."""
    scene, solver, _, q = experiment_posture
    params, _, _, maps = _maps(experiment, scene, solver, q)
    n = scene.wall_normal_W
    K = friction_cone_generators(n, None, params.friction, params.num_generators, "outer")
    bounds = np.array(experiment.controller.impulsive_torque_bounds, float)
    lo, hi = joint_velocity_limits(scene.controller_model.plant, scene.controller_model.robot)
    untied = LambdaSpeedLimit(maps, maps.W_crb, n, K, params, bounds, (lo, hi))
    assert untied.joint == 4 and untied.quantity == "impulsive_torque"
    binding, copy = untied.joint - 1, untied.joint - 2
    for scale in (1.0 + 1e-12, 1.0 - 1e-12):    # the copy nearer its bound, then farther
        torque_map, tied_bounds = maps.torque_map.copy(), bounds.copy()
        torque_map[copy], tied_bounds[copy] = torque_map[binding] * scale, bounds[binding]
        tied = LambdaSpeedLimit(dataclasses.replace(maps, torque_map=torque_map), maps.W_crb,
                                n, K, params, tied_bounds, (lo, hi))
        assert tied.speed == pytest.approx(untied.speed, rel=1e-6)
        assert tied.joint == copy + 1 and tied.quantity == "impulsive_torque"


@pytest.mark.parametrize("truth", [0.004, 0.0123, 0.085, 0.37, 0.7])
@pytest.mark.parametrize("parallel", [1, 3])
def test_bisection_on_a_monotone_oracle(truth, parallel):
    calls = []

    def evaluate(requests):
        calls.append(len(requests))
        return [speed <= truth for _, speed in requests]

    search, = bisect_safe_speeds(evaluate, 1, 0.005, 0.5, tolerance=0.02, parallel=parallel)
    if truth < 0.005:
        assert search.safe_speed is None
    elif truth >= 0.5:
        assert search.safe_speed == 0.5 and search.lo >= search.ceiling
    else:
        assert search.safe_speed <= truth < search.hi <= 1.02 * search.safe_speed
    assert all(ok == (speed <= truth) for speed, ok in search.evaluations)
    assert sum(calls) <= 12 * parallel


def test_bisection_runs_searches_side_by_side():
    truths = [0.01, 0.2, 0.03]

    def evaluate(requests):
        return [speed <= truths[i] for i, speed in requests]

    searches = bisect_safe_speeds(evaluate, 3, 0.005, 0.5, parallel=4)
    for search, truth in zip(searches, truths):
        assert search.safe_speed <= truth < 1.02 * search.safe_speed


def test_bisection_refuses_an_empty_bracket():
    with pytest.raises(ValueError, match="0 < floor < ceiling"):
        bisect_safe_speeds(lambda r: [True] * len(r), 1, 0.5, 0.5)


def test_controller_form_and_its_deprecated_spelling():
    assert controller_form(ImpactAwareQpConfig()) == "lambda"
    assert controller_form(ImpactAwareQpConfig(robust=True)) == "robust"
    assert controller_form(ImpactAwareQpConfig(robust=False)) == "lambda"
    assert controller_form(ImpactAwareQpConfig(form="predicted")) == "predicted"
    assert controller_form(ImpactAwareQpConfig(form="robust", robust=True)) == "robust"
    with pytest.raises(ScenarioError, match="controller.form"):
        controller_form(ImpactAwareQpConfig(form="predicted", robust=True))
    with pytest.raises(ScenarioError, match="'controller.form' must be one of"):
        controller_form(ImpactAwareQpConfig(form="bogus"))


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "issue 27: judged by the whole contact's impulse with Franka's rate limiter, the "
    "predicted form breaks joint 6 (experiment1_predicted: 17.9 N m, 1.49x its 12 N m "
    "bound); the QP keeps pressing through a 42 ms contact. Open until a form is safe "
    "on this testbed (issue 29)"))
@pytest.mark.parametrize("posture", range(3))
def test_predicted_form_is_safe_in_closed_loop(experiment, experiment_posture, posture):
    """Short Experiment 1 runs with the predicted form from three postures
    (seeded, 1.5 cm back from the wall): no measured bound broken."""
    from impact_drake.single_arm.simulation import RunSimulation
    from impact_drake.single_arm.summary import Summarize
    scene, solver, target, q = experiment_posture
    q_contact = SampleImpactPostures(solver, q, target, 3, seed=11)[posture]
    X_WT, _ = solver.ToolPose(q_contact)
    n = scene.wall_normal_W
    q_start = solver.Solve(q_contact, X_WT.translation() + 0.015 * n, target.tool_axis_T,
                           -n, X_WT.rotation())
    scenario = short_experiment(experiment, form="predicted", robust=None, solver="daqp")
    scenario = dataclasses.replace(scenario, initial_q=q_start.tolist())
    summary = Summarize(RunSimulation(scenario, progress=False))
    assert summary.impact_detected
    torque = np.abs(summary.measured_impulsive_torque)
    assert np.all(torque <= np.array(scenario.controller.impulsive_torque_bounds))
    assert np.all(np.array(summary.max_abs_post_impact_joint_velocity)
                  <= np.array(summary.joint_velocity_limits))
    assert summary.form == "predicted" and summary.qp_failures == 0
    block = summary.feasible_speed
    assert summary.contact_velocity_at_impact <= 1.05 * block["limits"]["predicted"]["speed"]


def test_lambda_cancellation_warning():
    class Kinematics:
        J = np.array([[0.0, 1.0], [1.0, 0.0], [0.0, 0.0]])   # joint 1 sees y, joint 2 sees x
        actuated_velocity_indices = np.array([0, 1])

    class Report:
        kinematics = Kinematics()

    n = np.array([1.0, 0.0, 0.0])
    bounds = np.array([10.0, 10.0])
    # Joint 1's torque: y; joint 2's: x. An impulse with x = 2 (normal) is over
    # joint 2's bound at a / dt = 10; the tangential y cannot cancel x here.
    assert lambda_cancellation_warnings(np.array([2.0, 0.5, 0]), Report(), n, 10.0, bounds) == []
    Kinematics.J = np.array([[1.0, 1.0], [-1.0, 0.0], [0.0, 0.0]])  # joint 1: x - y
    warnings = lambda_cancellation_warnings(np.array([2.0, 1.5, 0]), Report(), n, 10.0, bounds)
    assert len(warnings) == 1 and "joint 1" in warnings[0] and "tangential" in warnings[0]
    assert lambda_cancellation_warnings(None, Report(), n, 10.0, bounds) == []


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "impact_drake.cli", *args],
                          capture_output=True, text=True)


def test_cli_model_limits_only(tmp_path):
    out = tmp_path / "fs"
    result = _cli("feasible-speed", "diagrams/experiment1.yaml", "--no-simulation",
                  "--out", str(out), "--json")
    assert result.returncode == 0, result.stderr
    study = json.loads(result.stdout)
    assert json.loads((out / "feasible_speed.json").read_text()) == study
    assert set(study["limits"]) == {"frictionless_normal", "robust", "lambda", "predicted"}
    assert set(study["effective_mass"]) == {"crb", "gm", "plant"}
    assert study["effective_mass"]["crb"] == pytest.approx(13.4, abs=0.1)
    assert study["limits"]["robust"]["binding"] == {"joint": 6, "quantity": "impulsive_torque"}
    assert study["factors"]["restitution"] == pytest.approx(1.3)
    assert study["simulated_safe_speed"] is None


#: A synthetic calibrated set at Experiment 1 (not a fit: boxes of the shape
#: `calibrate` measures there, docs/calibration.md), along n, t, l; N s and kg.
SYNTHETIC_SET = """
base: {base}
controller:
  form: calibrated
  calibrated_set:
    normal_W: [-1.0, 0.0, 0.0]
    tangent_W: [0.0, 0.0, -1.0]
    offset_impulse: [[0.12, 0.47], [-0.03, 0.07], [-0.006, 0.006]]
    impulse_per_speed: [[12.6, 15.4], [1.6, 2.0], [0.0, 0.004]]
    max_speed: {max_speed}
    q_contact: [0.0, 0.098, 0.0, -1.806, 0.0, 3.474, 0.785]
    plant_drive_model: fr3_reflected_inertia
    speeds: [0.015, 0.022, 0.03]
    impulses_W: [[-0.54, 0.0, -0.06], [-0.63, 0.0, -0.07], [-0.74, 0.0, -0.08]]
"""


@pytest.mark.parametrize("max_speed", [0.046, 0.01])
def test_cli_model_limits_show_the_calibrated_form_of_a_scenario_with_a_set(tmp_path,
                                                                           max_speed):
    """A scenario holding a (synthetic) calibrated set: feasible_speed.json's
    limits and the table have a calibrated row, binding a joint's torque or,
    below it, the set's max_speed; the efficiency rows against an oracle
    include it, and a calibrated limit above the oracle's safe speed warns."""
    from impact_drake.feasible_speed.study import (
        FormatFeasibleSpeedTable, StudyWarnings, form_efficiencies)
    from impact_drake.paths import DIAGRAMS_DIR
    scenario = tmp_path / "calibrated.yaml"
    scenario.write_text(SYNTHETIC_SET.format(base=DIAGRAMS_DIR / "experiment1.yaml",
                                             max_speed=max_speed))
    result = _cli("feasible-speed", str(scenario), "--no-simulation", "--out",
                  str(tmp_path / "fs"))
    assert result.returncode == 0, result.stderr
    study = json.loads((tmp_path / "fs" / "feasible_speed.json").read_text())
    limit = study["limits"]["calibrated"]
    row = next(line for line in result.stdout.splitlines() if line.startswith("| calibrated |"))
    if max_speed == 0.01:
        assert limit == {"speed": 0.01, "binding": {"joint": None,
                                                   "quantity": "calibration_max_speed"}}
        assert row.startswith("| calibrated | 0.0100 | calibration_max_speed | - | - |")
    else:
        assert 0.0 < limit["speed"] < max_speed
        assert limit["binding"]["quantity"] == "impulsive_torque"
        assert row.startswith(f"| calibrated | {limit['speed']:.4f} | joint "
                              f"{limit['binding']['joint']} impulsive_torque | - | - |")
    safe = 0.9 * limit["speed"]
    study["simulated_safe_speed"] = {"speed": safe, "contact_velocity": safe, "binding": None,
                                     "tolerance": 0.02, "impacts_simulated": 9}
    study["efficiency"] = form_efficiencies(study, safe)
    assert study["efficiency"]["calibrated"] == {"efficiency": pytest.approx(1 / 0.9),
                                                 "safe": False}
    assert "| calibrated | " + f"{limit['speed']:.4f} | " in FormatFeasibleSpeedTable(study)
    assert f"| {1 / 0.9:.2f} | False | - | - |" in next(
        line for line in FormatFeasibleSpeedTable(study).splitlines()
        if line.startswith("| calibrated |"))
    assert any(w.startswith("calibrated: its model limit") for w in StudyWarnings(study))


def test_a_scenario_without_a_set_has_no_calibrated_row(tmp_path):
    result = _cli("feasible-speed", "diagrams/experiment1_predicted.yaml", "--no-simulation",
                  "--out", str(tmp_path / "fs"))
    assert result.returncode == 0, result.stderr
    assert "| predicted |" in result.stdout and "calibrated" not in result.stdout
    study = json.loads((tmp_path / "fs" / "feasible_speed.json").read_text())
    assert "calibrated" not in study["limits"]


@pytest.mark.parametrize("flags", [["--postures", "0"], ["--postures", "100000"],
                                   ["--jobs", "0"], ["--set", "controller.form=fast"]])
def test_cli_refuses_bad_input(tmp_path, flags):
    result = _cli("feasible-speed", "diagrams/experiment1.yaml", "--no-simulation",
                  "--out", str(tmp_path / "x"), *flags)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "x").exists()


def test_hypothesis_h2_1_needs_both_palms_at_speed():
    from impact_drake.dual_arm.summary import hypothesis_h2_1
    fast = types.SimpleNamespace(approach_speed_at_impact=0.24)
    slow = types.SimpleNamespace(approach_speed_at_impact=0.05)
    assert hypothesis_h2_1([fast, fast], 0.25)["holds"]
    status = hypothesis_h2_1([fast, slow], 0.25)
    assert not status["holds"] and status["approach_speed_ratio"] == pytest.approx([0.96, 0.2])
    none = types.SimpleNamespace(approach_speed_at_impact=None)
    assert not hypothesis_h2_1([fast, none], 0.25)["holds"]   # no contact


def test_dual_arm_form_is_validated():
    from impact_drake.dual_arm.scenario import (
        DualArmScenario, ValidateDualArmScenario)
    scenario = DualArmScenario()
    scenario.dual_arm.form = "lambda"
    with pytest.raises(ScenarioError, match="dual_arm.form"):
        ValidateDualArmScenario(scenario)
    scenario.dual_arm.form = "predicted"
    ValidateDualArmScenario(scenario)


def test_the_scan_finds_an_unsafe_pocket_below_the_safe_speeds():
    """A non-monotone verdict: unsafe in [0.012, 0.02) m/s (a late detection)
    and above 0.2 m/s, safe elsewhere. Scan first: the safe speed is the
    highest below which every scanned speed is safe (below the pocket), and
    the pocket is reported."""
    def safe(speed):
        return not (0.012 <= speed < 0.02) and speed <= 0.2

    def evaluate(requests):
        return [safe(speed) for _, speed in requests]

    search, = bisect_safe_speeds(evaluate, 1, 0.005, 0.5, tolerance=0.02, parallel=2,
                                 scan_points=12)
    assert search.safe_speed is not None and search.safe_speed < 0.012 <= search.hi
    assert search.hi <= 1.02 * search.safe_speed
    assert search.unsafe_pockets and all(0.012 <= s < 0.02 for s in search.unsafe_pockets)
    # Without the scan, the bisection's first midpoints miss the pocket.
    plain, = bisect_safe_speeds(evaluate, 1, 0.005, 0.5, tolerance=0.02, parallel=2)
    assert plain.safe_speed > 0.1


def test_the_scan_on_a_monotone_oracle_gives_the_plain_bisection():
    def evaluate(requests):
        return [speed <= 0.085 for _, speed in requests]

    search, = bisect_safe_speeds(evaluate, 1, 0.005, 0.5, scan_points=12)
    assert search.safe_speed <= 0.085 < search.hi <= 1.02 * search.safe_speed
    assert search.unsafe_pockets == []


def test_the_closed_loop_oracle_runs_the_form_under_test_without_its_aware_rows(experiment):
    """The closed loop's impact: the scenario's own QP (gains, solver, bounds,
    limiter, detector) with the aware rows off and the commanded contact
    speed as its reference; the reference baseline: the reference controller
    at that speed, retracting as the QP would."""
    from impact_drake.feasible_speed.safe_speed import ConstantSpeedScenario, approach_gap
    scenario = dataclasses.replace(experiment, controller=dataclasses.replace(
        experiment.controller, form="predicted", solver="daqp"))
    n = np.array([-1.0, 0.0, 0.0])
    q = np.asarray(experiment.initial_q)
    closed = ConstantSpeedScenario(scenario, q, n, 0.07, 1.0, "closed_loop")
    assert isinstance(closed.controller, ImpactAwareQpConfig)
    assert not closed.controller.impact_aware and closed.controller.reference_velocity == 0.07
    assert dataclasses.replace(closed.controller, impact_aware=True,
                               reference_velocity=0.5) == scenario.controller
    assert closed.franka_rate_limiter and closed.impact_detector == scenario.impact_detector
    reference = ConstantSpeedScenario(scenario, q, n, 0.07, 1.0, "reference")
    assert reference.controller.approach_speed == 0.07
    assert reference.controller.approach_direction_W == (-n).tolist()
    assert reference.controller.retract_speed == scenario.controller.retract_speed
    # The QP's first-order velocity task (gain 50 1/s) settles for 4 time
    # constants before its full-speed run: the start is that far back.
    gap, time_to_wall = approach_gap(0.07, scenario, "closed_loop")
    assert gap == pytest.approx(0.07 * 4 / 50 + 0.07 * 0.05)
    assert time_to_wall == pytest.approx(4 / 50 + gap / 0.07)


def test_the_study_warns_of_each_form_unsafe_in_a_loop_and_of_pockets():
    """feasible_speed.json's warnings (as every summary has): a controller form
    whose limit an oracle's simulated impact breaks, and the unsafe pockets."""
    from impact_drake.feasible_speed.study import StudyWarnings
    limits = {form: {"speed": speed} for form, speed in (
        ("frictionless_normal", 0.061), ("robust", 0.031), ("lambda", 0.228),
        ("predicted", 0.047))}
    def efficiency(safe_speed):
        return {form: {"efficiency": v["speed"] / safe_speed, "safe": v["speed"] <= safe_speed}
                for form, v in limits.items()}
    study = {"limits": limits,
             "simulated_safe_speed": {"contact_velocity": 0.04, "unsafe_pockets": [0.012]},
             "efficiency": efficiency(0.04),
             "reference_safe_speed": {"contact_velocity": 0.055, "unsafe_pockets": []},
             "reference_efficiency": efficiency(0.055)}
    warnings = StudyWarnings(study)
    assert len(warnings) == 4
    assert warnings[0].startswith("lambda: its model limit 0.2280 m/s is 5.70x the closed loop")
    assert warnings[1].startswith("predicted: its model limit 0.0470 m/s is 1.18x")
    assert warnings[2].startswith("closed loop: unsafe at 0.0120 m/s, below a safe speed")
    assert warnings[3].startswith("lambda:") and "reference baseline" in warnings[3]
    assert not any(w.startswith("frictionless_normal") for w in warnings)
    assert StudyWarnings({"limits": limits, "simulated_safe_speed": None}) == []
    braking = StudyWarnings({**study, "braking_safe_speed": {"contact_velocity": 0.042},
                             "braking_efficiency": efficiency(0.042)})
    assert braking[:4] == warnings and len(braking) == 6
    assert braking[5].startswith("predicted: its model limit 0.0470 m/s is 1.12x the braking "
                                 "approach's simulated safe contact speed 0.0420 m/s")


def test_the_braking_oracle_runs_the_scenarios_own_approach_capped_at_the_speed(experiment):
    """The braking oracle's impact: the scenario's own start, reference
    velocity, gains, limiter and detector, its QP braking in the aware zone
    to the commanded contact speed: the robust rows with no bound but the
    approach-speed cap; its duration covers the crawl through the aware zone."""
    from impact_drake.feasible_speed.safe_speed import (
        BRACKETS, UNBOUNDED_TORQUE, BrakingScenario, braking_time)
    scenario = dataclasses.replace(experiment, controller=dataclasses.replace(
        experiment.controller, form="predicted", max_approach_speed=0.2))
    braking = BrakingScenario(scenario, 0.04, 3.0)
    c = braking.controller
    assert c.impact_aware and c.form == "robust" and c.max_approach_speed == 0.04
    assert c.impulsive_torque_bounds == [UNBOUNDED_TORQUE] * 7
    assert c.reference_velocity == scenario.controller.reference_velocity
    assert braking.initial_q == scenario.initial_q and braking.duration == 3.0
    assert dataclasses.replace(c, form="predicted", max_approach_speed=0.2,
                               impulsive_torque_bounds=scenario.controller
                               .impulsive_torque_bounds) == scenario.controller
    # 4 time constants of the velocity task, to the aware zone at the reference
    # velocity, through it at 0.04 m/s.
    v, aware, gain = (c.reference_velocity, c.aware_distance,
                      c.task_gains["contact_velocity"])
    assert braking_time(0.04, scenario, 0.20) == pytest.approx(
        4 / gain + (0.20 - aware) / v + aware / 0.04)
    assert BRACKETS["braking"][0] > BRACKETS["closed_loop"][0]


@pytest.mark.slow
def test_the_braking_oracle_judges_the_braking_approach():
    """Two braking impacts at Experiment 1's posture: safe at 0.03 m/s, joint 6
    over its bound at 0.06 m/s (docs/testbed.md: the braking approach breaks
    it from about 0.042 m/s at contact, the constant-speed closed loop from
    0.050), each meeting the wall near its commanded speed."""
    from impact_drake.feasible_speed.safe_speed import RunSafeSpeedJob, SafeSpeedJob
    from impact_drake.paths import DIAGRAMS_DIR
    runs = [RunSafeSpeedJob(SafeSpeedJob(str(DIAGRAMS_DIR / "experiment1.yaml"), (), 0, (),
                                         speed, "braking")) for speed in (0.03, 0.06)]
    assert [run.impact for run in runs] == [True, True]
    assert runs[0].safe and not runs[1].safe
    assert runs[1].binding["joint"] == 6 and runs[1].binding["quantity"] == "impulsive_torque"
    for run in runs:
        assert 0.8 * run.speed < run.contact_velocity < 1.25 * run.speed


@pytest.mark.parametrize("scenario, flags", [("diagrams/experiment1.yaml", ["--no-simulation"]),
                                            ("diagrams/reference_impact.yaml", [])])
def test_braking_needs_the_simulation_and_a_qp_scenario(tmp_path, scenario, flags):
    result = _cli("feasible-speed", scenario, "--braking", "--out", str(tmp_path / "x"),
                  *flags)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "--braking" in lines[0]
    assert not (tmp_path / "x").exists()
