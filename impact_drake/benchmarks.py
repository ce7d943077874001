"""Timing figures for `impact-drake bench`: medians of wall-clock times.

Functions here return figures; they assert nothing about speed.
"""

import time
import typing
from typing import Callable

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource, Demultiplexer, MatrixGain, Multiplexer)

from impact_drake.dual_arm.scene import MakeDualArmScene
from impact_drake.impact.impulses import (
    check_restitution, normal_impulse, normal_impulse_unchecked)
from impact_drake.impact.inverse_inertia import as_vector, inverse_inertia_crb
from impact_drake.impact.linalg import unit_vector
from impact_drake.impact.predictions import (
    JumpPredictions, predict_jumps, predict_task_space, predict_task_space_unchecked)
from impact_drake.impact_point import CalcInverseInertia
from impact_drake.robot import ImpactPointKinematics, RobotImpactModel
from impact_drake.scene import MakeScene


def median_us(function: Callable[[], object], repeats: int) -> float:
    """Median wall-clock microseconds of `function()` over `repeats` calls."""
    function()  # warm-up: caches, lazy imports
    samples = np.empty(repeats)
    for i in range(repeats):
        start = time.perf_counter_ns()
        function()
        samples[i] = time.perf_counter_ns() - start
    return float(np.median(samples)) / 1e3


def TimePrediction(impact_model: RobotImpactModel, q: np.ndarray, velocity_W: np.ndarray,
                    normal_W: np.ndarray, restitution: float = 0.0, repeats: int = 2000) -> dict:
    """Median time, in microseconds, of one joint-velocity-jump prediction at q.

    `impact_model` is a RobotImpactModel, `q` the whole plant's positions
    (v = 0), `velocity_W` the contact point's pre-impact velocity. Returns
    a dict:
      crb_with_plant_us: q -> M, J, CRB (RobotImpactModel.Calc) -> W_crb
        (eq. 20) -> iota_crb (eq. 12) -> dq_crb (eq. 21), the plant's values
        used unchecked (as the QP tick does) and v^- validated;
      crb_math_us: the same from the evaluated kinematics (no plant call);
      crb_checked_math_us: the same through the validated public functions
        (inverse_inertia_crb, normal_impulse, predict_task_space);
      all_with_plant_us / all_math_us: likewise for all three predictions
        (predict_jumps: eqs. 5-6, 12, 20-23).
    """
    q = np.asarray(q, float)
    v = np.zeros(impact_model.plant.num_velocities())
    normal_W = unit_vector(normal_W, "normal_W")  # fixed, validated once (as the QP does)
    restitution = check_restitution(restitution)

    def crb(k: ImpactPointKinematics) -> np.ndarray:
        # k comes from the plant (unchecked, as in the QP tick); v^- is validated.
        W = CalcInverseInertia(k, "crb")
        iota = normal_impulse_unchecked(W, normal_W, as_vector(velocity_W, 3, "velocity_W"),
                                        restitution)
        return predict_task_space_unchecked(k.J, W, iota)

    def crb_checked(k: ImpactPointKinematics) -> np.ndarray:
        W = inverse_inertia_crb(k.mass, k.com_W, k.inertia_com_W, k.contact_point_W)
        return predict_task_space(k.J, W, normal_impulse(W, normal_W, velocity_W, restitution))

    def all_three(k: ImpactPointKinematics) -> JumpPredictions:
        W = inverse_inertia_crb(k.mass, k.com_W, k.inertia_com_W, k.contact_point_W)
        return predict_jumps(k.M, k.J, W, normal_W, velocity_W, restitution)

    kinematics = impact_model.Calc(q, v)
    return {
        "crb_with_plant_us": median_us(lambda: crb(impact_model.Calc(q, v)), repeats),
        "crb_math_us": median_us(lambda: crb(kinematics), repeats),
        "crb_checked_math_us": median_us(lambda: crb_checked(kinematics), repeats),
        "all_with_plant_us": median_us(lambda: all_three(impact_model.Calc(q, v)), repeats),
        "all_math_us": median_us(lambda: all_three(kinematics), repeats),
        "plant_evaluation_us": median_us(lambda: impact_model.Calc(q, v), repeats),
    }


class RunTimes(typing.NamedTuple):
    """Wall-clock and CPU (this process, time.process_time) seconds of a run."""
    wall_s: float
    cpu_s: float


def _advance_timed(simulator: Simulator, duration: float) -> RunTimes:
    """Initializes `simulator` and advances it to `duration`, timed."""
    simulator.Initialize()
    wall, cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(duration)
    return RunTimes(time.perf_counter() - wall, time.process_time() - cpu)


def _hold_and_compensate(builder, plant, robots, q0, controller_plant, state):
    """Each of `robots`' joint PD holding q0 at rest, and the gravity
    feed-forward on `controller_plant` (C++ InverseDynamics) from `state`
    (its estimated state port's source) split over the robots' actuation."""
    hold = builder.AddSystem(ConstantVectorSource(np.concatenate([q0, np.zeros(len(q0))])))
    gravity = builder.AddSystem(InverseDynamics(
        controller_plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    builder.Connect(state, gravity.get_input_port_estimated_state())
    torques = [gravity.get_output_port_generalized_force()]
    if len(robots) > 1:
        split = builder.AddSystem(Demultiplexer([len(q0)] * len(robots)))
        builder.Connect(torques[0], split.get_input_port())
        torques = [split.get_output_port(i) for i in range(len(robots))]
    for robot, torque in zip(robots, torques):
        builder.Connect(hold.get_output_port(), plant.get_desired_state_input_port(robot))
        builder.Connect(torque, plant.get_actuation_input_port(robot))


def PlantOnlyTimes(scenario, duration: float) -> RunTimes:
    """Wall-clock and CPU seconds of `duration` simulated seconds of
    `scenario`'s scene alone: the same plant (MakeScene), its joint PD holding
    initial_q and the gravity feed-forward on the controller model (both C++,
    as in the closed loop), no Python system; the build is not timed."""
    builder = DiagramBuilder()
    scene = MakeScene(scenario, builder)
    plant, robot = scene.plant, scene.robot
    q0 = np.asarray(scenario.initial_q, float)
    # The PD and the feed-forward drive the scene's drives: the robot, or with
    # elastic joints its rotors, as in the closed loop.
    _hold_and_compensate(builder, plant, [scene.drives], q0, scene.controller_model.plant,
                         plant.get_state_output_port(robot))
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), robot, q0)
    return _advance_timed(simulator, duration)


def PlantOnlyRealTimeFactor(scenario, duration: float) -> float:
    """Simulated over wall-clock seconds of `scenario`'s scene alone
    (PlantOnlyTimes). The closed loop's real-time factor over this one is
    what its Python systems cost."""
    return duration / PlantOnlyTimes(scenario, duration).wall_s


def DualArmPlantOnlyRealTimeFactor(scenario, duration: float) -> float:
    """PlantOnlyRealTimeFactor of a dual-arm scenario: its simulated
    plant (MakeDualArmScene: both arms and the free box), each arm's joint PD
    holding initial_q and the gravity feed-forward on the two-arm controller
    model, wired as the closed loop wires it (dual_arm/diagram.py)."""
    builder = DiagramBuilder()
    scene = MakeDualArmScene(scenario, builder)
    plant, robots = scene.plant, [arm.robot for arm in scene.arms]
    q0 = np.asarray(scenario.initial_q, float)
    mux = builder.AddSystem(Multiplexer([2 * len(q0)] * len(robots)))
    for i, robot in enumerate(robots):
        builder.Connect(plant.get_state_output_port(robot), mux.get_input_port(i))
    # [q_l; q_r; v_l; v_r] from [q_l; v_l; q_r; v_r], as dual_arm/diagram.py orders it.
    n = len(q0)
    order = np.r_[0:n, 2 * n:3 * n, n:2 * n, 3 * n:4 * n]
    permute = builder.AddSystem(MatrixGain(np.eye(4 * n)[order]))
    builder.Connect(mux.get_output_port(), permute.get_input_port())
    _hold_and_compensate(builder, plant, robots, q0, scene.controller_model.plant,
                         permute.get_output_port())
    simulator = Simulator(builder.Build())
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    for robot in robots:
        plant.SetPositions(plant_context, robot, q0)
    return duration / _advance_timed(simulator, duration).wall_s


#: The impacts `bench` samples from the benchmark for its `sweep` figures.
SWEEP_SAMPLE_IMPACTS = 10


def SweepFigures(benchmark_path, impacts: int = SWEEP_SAMPLE_IMPACTS) -> dict:
    """CPU seconds (time.process_time, this process) per impact of the
    sweep's own job code (sweep.measure: SimulateImpact on this process's one
    Diagram, then MeasureImpact) over `impacts` impacts spread evenly over the
    benchmark's impact indices, and of the plant alone (PlantOnlyTimes,
    from the impact's initial_q) for the same simulated time. Medians over the
    sample; `cpu_to_plant_only_ratio` is the median of the impacts' own
    ratios. The Diagram's one build (and numba's cache load) happens in an
    untimed warm-up impact, and is reported as `diagram_build_cpu_s`."""
    # deferred: the sweep and batch, 0.4 s of every CLI start (commands/bench imports this)
    from impact_drake.batch import MakeJobDiagram
    from impact_drake.sweep import LoadBenchmark, MakeImpactJobs
    from impact_drake.sweep.measure import JobScenario, MeasureImpact, SimulateImpact
    jobs = MakeImpactJobs(LoadBenchmark(benchmark_path))
    sample = [jobs[int(i)] for i in np.unique(np.linspace(0, len(jobs) - 1, impacts).round())]
    first = sample[0]
    start = time.process_time()
    MakeJobDiagram(first.scenario, first.scenario_overrides, first.initial_q)
    build = time.process_time() - start
    MeasureImpact(first, SimulateImpact(first))  # warm-up
    cpu, simulated, plant_cpu = [], [], []
    for job in sample:
        start = time.process_time()
        result = SimulateImpact(job)
        MeasureImpact(job, result)
        cpu.append(time.process_time() - start)
        simulated.append(result.sim_duration)
        plant_cpu.append(PlantOnlyTimes(JobScenario(job), result.sim_duration).cpu_s)
    cpu, plant_cpu = np.array(cpu), np.array(plant_cpu)
    return {"impacts": len(sample), "of_impacts": len(jobs),
            "cpu_s_per_impact_median": float(np.median(cpu)),
            "simulated_s_per_impact_median": float(np.median(simulated)),
            "plant_only_cpu_s_per_impact_median": float(np.median(plant_cpu)),
            "cpu_to_plant_only_ratio": float(np.median(cpu / plant_cpu)),
            "diagram_build_cpu_s": build}
