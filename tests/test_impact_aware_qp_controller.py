"""Tests of ImpactAwareQpController (QP paper eqs. 5, 29-36, Remark 5.1): the QP
at fixed port values against an independent computation of the feasible
contact speed from the impulse polyhedron, the switch on detection, the
fallbacks, and a short closed-loop Experiment 1 (Sec. 6.1)."""

import dataclasses
import types

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from impact_drake.analysis import first_impact_interval
from impact_drake.single_arm.diagram import MakeSimulationDiagram
from impact_drake.impact.inverse_inertia import inverse_inertia_crb
from impact_drake.impact.polyhedron import ImpulsePolyhedron
from impact_drake.impact.projections import impulse_to_torque
from impact_drake.robot import CalcFrameKinematics, joint_velocity_limits
from impact_drake.scenario import ResolvePolyhedronParameters, ScenarioError
from impact_drake.scene import MakeScene
from impact_drake.systems.impact_aware_qp_controller import ImpactAwareQpController

from conftest import advance_one_tick, short_experiment

DT = 0.001


@pytest.fixture(scope="module")
def scene(experiment):
    """The controller model's plant and names, and the wall of experiment 1."""
    built = MakeScene(experiment)
    model = built.controller_model
    return types.SimpleNamespace(
        model=model, plant=model.plant, robot=model.robot, tool_frame=model.tool_frame,
        impact_model=model.impact_model, wall_normal_W=built.wall_normal_W,
        wall_point_W=built.wall_point_W)


def make_controller(scene, experiment, **changes):
    """Experiment 1's controller with `changes`; aware_distance 1 m unless
    given, so that the aware constraints are on at initial_q (19 cm from the
    wall)."""
    config = dataclasses.replace(experiment.controller, **{"aware_distance": 1.0, **changes})
    parameters = ResolvePolyhedronParameters(dataclasses.replace(experiment, controller=config))
    return ImpactAwareQpController(
        scene.model, scene.wall_normal_W,
        scene.wall_point_W + config.expected_wall_offset * scene.wall_normal_W,
        experiment.initial_q, config, parameters)


def fixed_context(controller, q, v, detected=0.0, measured=None):
    context = controller.CreateDefaultContext()
    controller.SetReferenceState(context, q, v)
    if measured is None:
        measured = np.concatenate([q, v])
    controller.GetInputPort("robot_state").FixValue(context, measured)
    controller.GetInputPort("impact_detected").FixValue(context, [detected])
    return context


def step(controller, context, ticks=1):
    for _ in range(ticks):
        advance_one_tick(controller, context)
        context.SetTime(context.get_time() + DT)


def output(controller, context, name):
    return controller.GetOutputPort(name).Eval(context)


def approach_velocity(scene, q, speed):
    """Joint velocities moving the tool tip at `speed` along -n, no rotation."""
    context = scene.plant.CreateDefaultContext()
    scene.plant.SetPositions(context, scene.robot, q)
    J = CalcFrameKinematics(scene.plant, context, scene.tool_frame).J
    return np.linalg.pinv(J) @ np.concatenate([np.zeros(3), -speed * scene.wall_normal_W])


def feasible_speed(scene, experiment, q, scale=1.0):
    """The largest approach speed at which every impulse of the polyhedron
    (eq. 12, W_crb) keeps |J^T a iota / dt| (eq. 30) within the bounds:
    computed from ImpulsePolyhedron.torque_vertices, not from the QP."""
    c = experiment.controller
    kinematics = scene.impact_model.Calc(np.asarray(q, float), np.zeros(7))
    W = inverse_inertia_crb(kinematics.mass, kinematics.com_W, kinematics.inertia_com_W,
                            kinematics.contact_point_W)
    unit = ImpulsePolyhedron.build(W, scene.wall_normal_W, -scene.wall_normal_W,
                                   experiment.wall.friction, c.restitution,
                                   c.num_generators, c.approximation)
    per_speed = np.abs(unit.torque_vertices(kinematics.J, c.peak_factor,
                                            c.impact_duration)).max(axis=0)
    bounds = scale * np.asarray(c.impulsive_torque_bounds)
    with np.errstate(divide="ignore"):
        return float(np.min(bounds / per_speed)), kinematics


def reference_q(controller, context):
    return output(controller, context, "desired_state")[:7]


def test_far_from_the_wall_the_qp_tracks_the_reference_velocity(scene, experiment):
    controller = make_controller(scene, experiment, aware_distance=0.01)
    q = np.asarray(experiment.initial_q)
    context = fixed_context(controller, q, approach_velocity(scene, q, 0.5))
    step(controller, context)
    solved, failures, aware, step_ms = output(controller, context, "qp_status")
    assert (solved, failures, aware) == (1.0, 0.0, 0.0) and step_ms > 0
    assert output(controller, context, "commanded_normal_velocity")[0] == \
        pytest.approx(-0.5, abs=2e-3)


def test_near_the_wall_the_impulsive_torque_constraint_caps_the_speed(scene, experiment):
    """Robust form: starting just below the feasible speed, one tick brings
    the commanded approach speed to it, with the eq. 30 bound active."""
    q = np.asarray(experiment.initial_q)
    speed, kinematics = feasible_speed(scene, experiment, q)
    assert 0.01 < speed < 0.5
    controller = make_controller(scene, experiment, form="robust")
    context = fixed_context(controller, q, approach_velocity(scene, q, 0.95 * speed))
    step(controller, context)
    solved, failures, aware, _ = output(controller, context, "qp_status")
    assert (solved, failures, aware) == (1.0, 0.0, 1.0)
    assert -output(controller, context, "commanded_normal_velocity")[0] == \
        pytest.approx(speed, rel=1e-3)
    ratio = output(controller, context, "predicted_impulsive_torque") / np.asarray(
        experiment.controller.impulsive_torque_bounds)
    assert ratio.max() == pytest.approx(1.0, abs=2e-3)
    post = output(controller, context, "predicted_post_impact_velocity")
    assert np.all(post < joint_velocity_limits(scene.plant, scene.robot)[1])


def test_the_lambda_form_chooses_one_impulse_and_goes_faster(scene, experiment):
    """Lambda form (eq. 33): the chosen impulse K lambda is in the polyhedron
    of the commanded v_n^- and meets eq. 30 with an active joint; the speed is
    above the robust one because the other impulses of the set need not."""
    q = np.asarray(experiment.initial_q)
    robust_speed, kinematics = feasible_speed(scene, experiment, q)
    controller = make_controller(scene, experiment, form="lambda", solver="clarabel")
    context = fixed_context(controller, q, approach_velocity(scene, q, 1.8 * robust_speed))
    step(controller, context, 10)
    assert output(controller, context, "qp_status")[:3].tolist() == [1.0, 0.0, 1.0]
    v_n = output(controller, context, "commanded_normal_velocity")[0]
    assert -v_n > 1.8 * robust_speed
    iota = output(controller, context, "chosen_impulse")
    c = experiment.controller
    state = scene.impact_model.Calc(reference_q(controller, context), np.zeros(7))
    W = inverse_inertia_crb(state.mass, state.com_W, state.inertia_com_W,
                            state.contact_point_W)
    poly = ImpulsePolyhedron.build(W, scene.wall_normal_W, v_n * scene.wall_normal_W,
                                   experiment.wall.friction, c.restitution)
    assert poly.contains(iota, tol=1e-4)
    torque = np.abs(impulse_to_torque(state.J, c.peak_factor, c.impact_duration) @ iota)
    ratio = torque / np.asarray(c.impulsive_torque_bounds)
    # The chosen impulse keeps every bound and presses one of them (0.96 measured
    # with the normal-velocity slack in the program).
    assert 0.9 < ratio.max() <= 1.0 + 0.02


def test_the_commanded_speed_falls_with_the_impulsive_torque_bounds(scene, experiment):
    q = np.asarray(experiment.initial_q)
    speeds = []
    for scale in (1.0, 0.5, 0.25):
        bounds = [scale * b for b in experiment.controller.impulsive_torque_bounds]
        controller = make_controller(scene, experiment, impulsive_torque_bounds=bounds)
        context = fixed_context(controller, q, np.zeros(7))
        step(controller, context, 60)
        speed = -output(controller, context, "commanded_normal_velocity")[0]
        expected, _ = feasible_speed(scene, experiment, reference_q(controller, context), scale)
        assert speed == pytest.approx(expected, rel=0.01)
        speeds.append(speed)
    assert speeds[0] > speeds[1] > speeds[2] > 0
    assert speeds[1] / speeds[0] == pytest.approx(0.5, rel=0.02)  # s_max is linear in the bounds


def test_on_detection_it_drops_the_aware_constraints_and_pulls_back(scene, experiment):
    q = np.asarray(experiment.initial_q)
    speed, _ = feasible_speed(scene, experiment, q)
    v = approach_velocity(scene, q, speed)
    q_measured, v_measured = q + 0.002, 0.5 * v  # the post-impact state
    controller = make_controller(scene, experiment)
    context = fixed_context(controller, q, v, detected=1.0,
                            measured=np.concatenate([q_measured, v_measured]))
    step(controller, context)
    assert output(controller, context, "qp_status")[:3].tolist() == [1.0, 0.0, 0.0]
    # Remark 5.1: the unaware QP starts from the measured state.
    a_max = experiment.controller.acceleration_limit
    desired = output(controller, context, "desired_state")
    assert np.all(np.abs(desired[7:] - v_measured) <= a_max * DT * (1 + 1e-5))
    np.testing.assert_allclose(desired[:7], q_measured + desired[7:] * DT, atol=1e-12)
    step(controller, context, 150)
    retract = experiment.controller.retract_speed
    assert output(controller, context, "commanded_normal_velocity")[0] == \
        pytest.approx(retract, rel=0.05)
    assert output(controller, context, "qp_status")[2] == 0.0
    step(controller, context, 250)  # past retract_duration: hold
    assert abs(output(controller, context, "commanded_normal_velocity")[0]) < 0.01 * retract


def test_a_nan_measurement_gives_a_finite_decelerating_command(scene, experiment):
    q = np.asarray(experiment.initial_q)
    v = approach_velocity(scene, q, 0.04)
    controller = make_controller(scene, experiment)
    context = fixed_context(controller, q, v, measured=np.full(14, np.nan))
    step(controller, context)
    desired = output(controller, context, "desired_state")
    assert np.all(np.isfinite(desired))
    assert output(controller, context, "qp_status")[:2].tolist() == [0.0, 1.0]
    assert np.all(np.abs(desired[7:]) <= np.abs(v) + 1e-15)
    a_max = experiment.controller.acceleration_limit
    assert np.all(np.abs(desired[7:] - v) <= a_max * DT + 1e-12)
    for name in ("expected_torque", "commanded_normal_velocity", "predicted_impulsive_torque"):
        assert np.all(np.isfinite(output(controller, context, name)))


@pytest.mark.parametrize("robust", [True, False])
def test_aware_rows_that_cannot_hold_slow_the_tool_through_the_slack(scene, experiment,
                                                                     robust):
    """Bounds no impact can meet, while approaching at 0.1 m/s: the speed
    cannot drop to ~0 in one tick, so the hard aware rows are infeasible. The
    normal-velocity slack (aware_constraints.normal_velocity_slack_column)
    keeps the QP solvable: it reports the excess speed and the QP brakes."""
    q = np.asarray(experiment.initial_q)
    v = approach_velocity(scene, q, 0.1)
    controller = make_controller(scene, experiment, form="robust" if robust else "lambda",
                                 impulsive_torque_bounds=[1e-3] * 7,
                                 solver="osqp" if robust else "clarabel")
    context = fixed_context(controller, q, v)
    step(controller, context, 3)
    solved, failures, aware, _ = output(controller, context, "qp_status")
    assert (solved, failures, aware) == (1.0, 0.0, 1.0)
    # Nearly all the approach speed is excess: bounds of 1e-3 N m allow ~0 m/s.
    last = controller.GetStatistics(context).last_aware
    assert last.normal_velocity_slack > 0.9 * last.approach_speed > 0
    desired = output(controller, context, "desired_state")
    assert np.all(np.isfinite(desired))
    v_n = output(controller, context, "commanded_normal_velocity")[0]
    assert -v_n < 0.1 - 1e-3  # slowing down


def test_bad_configurations_name_the_key(scene, experiment):
    """The program checks a config that did not come from a file with the
    scenario's own checks (scenario.ValidateQpConfig)."""
    with pytest.raises(ScenarioError, match="solver"):
        make_controller(scene, experiment, solver="gurobi")
    weights = {**experiment.controller.weights, "speed": 1.0}
    with pytest.raises(ScenarioError, match="weights.*speed"):
        make_controller(scene, experiment, weights=weights)
    with pytest.raises(ScenarioError, match="impulsive_torque_bounds"):
        make_controller(scene, experiment, impulsive_torque_bounds=[0.0] * 7)
    with pytest.raises(ScenarioError, match="task_gains.posture_kp"):
        make_controller(scene, experiment,
                        task_gains={**experiment.controller.task_gains, "posture_kp": -1.0})


def run_experiment(scenario):
    built = MakeSimulationDiagram(scenario)
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.plant.SetPositions(built.plant.GetMyMutableContextFromRoot(context), built.robot,
                             scenario.initial_q)
    simulator.AdvanceTo(scenario.duration)
    logs = {name: logger.FindLog(context) for name, logger in built.loggers.items()}
    times = logs["state"].sample_times()
    state = logs["state"].data()
    interval = first_impact_interval(times, logs["contact_force_W"].data())
    assert interval is not None, "no impact"
    before = np.searchsorted(times, interval.start) - 1
    kinematics = built.controller_model.impact_model.Calc(state[:7, before], state[7:, before])
    c = scenario.controller
    torque = impulse_to_torque(kinematics.J, c.peak_factor, c.impact_duration) @ \
        interval.impulse_W
    window = (times >= interval.start) & (times <= interval.end + 0.02)
    statistics = built.controller.GetStatistics(built.controller.GetMyContextFromRoot(context))
    return dict(torque=torque, post_velocity=np.abs(state[7:, window]).max(axis=1),
                contact_speed=-built.scene.wall_normal_W @ kinematics.contact_velocity_W,
                statistics=statistics, limits=joint_velocity_limits(built.plant, built.robot)[1])


def test_closed_loop_experiment1_stays_within_every_bound(experiment):
    result = run_experiment(short_experiment(experiment))
    bounds = np.asarray(experiment.controller.impulsive_torque_bounds)
    assert result["statistics"].failures == 0
    assert np.all(np.abs(result["torque"]) <= bounds)
    assert np.all(result["post_velocity"] <= result["limits"])
    planned = result["statistics"].last_aware.approach_speed
    assert result["contact_speed"] == pytest.approx(planned, rel=0.02)


def test_closed_loop_unaware_exceeds_the_impulsive_torque_bound(experiment):
    scenario = short_experiment(experiment, impact_aware=False)
    result = run_experiment(dataclasses.replace(scenario, duration=0.2))
    bounds = np.asarray(experiment.controller.impulsive_torque_bounds)
    assert result["contact_speed"] > 0.2
    assert np.any(np.abs(result["torque"]) > bounds)


def test_centroidal_constraints_bound_the_post_impact_angular_momentum(scene, experiment):
    """Eq. 31 on (robust form, at every vertex): the post-impact centroidal
    angular momentum L + (p - c)^ iota stays within the bound, which here is
    tighter than eq. 30 and so lowers the speed; loose bounds change nothing."""
    q = np.asarray(experiment.initial_q)
    speeds = {}
    for name, bounds in (("off", None), ("loose", [10.0] * 3), ("tight", [0.05] * 3)):
        changes = {} if bounds is None else dict(centroidal_constraints=True,
                                                 angular_momentum_bounds=bounds)
        controller = make_controller(scene, experiment, **changes)
        context = fixed_context(controller, q, np.zeros(7))
        step(controller, context, 40)
        assert output(controller, context, "qp_status")[:2].tolist() == [1.0, 0.0]
        speeds[name] = -output(controller, context, "commanded_normal_velocity")[0]
    assert speeds["loose"] == pytest.approx(speeds["off"], rel=1e-4)
    assert 0 < speeds["tight"] < 0.9 * speeds["off"]


@pytest.mark.parametrize("solver, largest_cut", [("daqp", 0.0), ("osqp", 1e-8)])
def test_the_rate_limiter_passes_every_command_the_qp_plans(experiment, solver, largest_cut):
    """With Franka's command limits the QP plans within the rate limiter's
    acceleration and jerk limits: up to the detection the limiter cuts no
    command (what it cuts after is the Remark 5.1 switch). DAQP solves exactly;
    OSQP's tolerance leaves cuts of a few nanoradians per second."""
    from impact_drake.single_arm.simulation import RunSimulation
    from impact_drake.diagram_parts import CommandLimiterActivity
    result = RunSimulation(short_experiment(experiment, solver=solver), progress=False,
                           stop_after_detection=0.0)
    assert result.impact_detected
    activity = CommandLimiterActivity(result.built.rate_limiter, result.root_context)
    assert max(activity["largest_velocity_cut"]) <= largest_cut


def test_tick_count_lives_in_each_context(scene, experiment):
    """A reused controller keeps no per-run state of its own: each context
    counts its own ticks (GetStatistics), so a second run starts at zero."""
    controller = make_controller(scene, experiment, aware_distance=0.01)
    q = np.asarray(experiment.initial_q)
    first = fixed_context(controller, q, approach_velocity(scene, q, 0.1))
    step(controller, first, ticks=3)
    second = fixed_context(controller, q, approach_velocity(scene, q, 0.1))
    assert controller.GetStatistics(first).steps == 3
    assert controller.GetStatistics(second).steps == 0
    step(controller, second)
    assert controller.GetStatistics(second).steps == 1
    assert controller.GetStatistics(first).steps == 3
