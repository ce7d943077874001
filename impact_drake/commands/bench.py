"""`impact-drake bench`: timing figures, printed (never asserted).

  impact-drake bench [--scenario X.yaml] [--steps N] [--no-sweep] [--json]

Runs the scenario's closed loop headless for N control ticks and reports the
controller step time (median, p99, as a fraction of the control period), the
polyhedron build time, the prediction time and the real-time factor. Medians:
these machines are shared and noisy. Under the QP controller it also runs the
same closed loop with each solver of BENCH_SOLVERS (`solvers`: step median,
p99, QP failures, real-time factor), with the scenario's solver on numpy alone when the compiled
kernels are on (`numpy_path`, `compiled_kernels`), and the plant alone
(`plant_only_real_time_factor`: the median of PLANT_ONLY_RUNS or more runs, one
before each closed loop; the closed loop's real-time factor over it,
`closed_loop_to_plant_only_ratio`, also per solver).
A dual-arm scenario (diagrams/experiment2_box.yaml) gets the same closed-loop,
plant-only and ratio figures, and its controller's step times; so does a
humanoid one (diagrams/experiment2_humanoid.yaml: its plant alone is the
same scene with the G1 held standing).

`sweep`: CPU seconds per impact of the sweep's own job code over a sample of
SWEEP_SAMPLE_IMPACTS impacts of diagrams/benchmark.yaml, in this process,
beside the plant alone for the same simulated time (benchmarks.SweepFigures).
"""

import dataclasses
import json
import sys

import numpy as np

from impact_drake.benchmarks import (
    SWEEP_SAMPLE_IMPACTS, DualArmPlantOnlyRealTimeFactor, median_us,
    PlantOnlyRealTimeFactor, SweepFigures, TimePrediction)
from impact_drake.commands.common import UsageError, add_set_argument, LoadCommandScenario
from impact_drake.paths import DIAGRAMS_DIR
from impact_drake.scenario import MAX_DURATION
from impact_drake.impact_point import CalcPolyhedronSnapshot

DEFAULT_BENCH_SCENARIO = DIAGRAMS_DIR / "experiment1.yaml"
#: The benchmark whose impacts the `sweep` figures sample.
SWEEP_BENCHMARK = DIAGRAMS_DIR / "benchmark.yaml"

#: The most control ticks a bench run takes (a minute of 1 ms ticks: the
#: medians settle within 1000).
MAX_BENCH_STEPS = 60_000

#: The solvers `bench` compares on the same closed loop.
BENCH_SOLVERS = ("osqp", "daqp")


#: The most impacts the sweep figures sample: the benchmark's 250 (a sample
#: spreads over its impact indices, so more would only repeat them).
MAX_SWEEP_IMPACTS = 250


def add_parser(sub):
    bench = sub.add_parser(
        "bench", help="timing figures of the controller, polyhedron, prediction and "
                      "closed loop",
        description="Runs the scenario's closed loop headless for --steps control ticks "
                    "and prints medians: controller step (and its p99, as a fraction of "
                    "the control period), polyhedron build, prediction, real-time factor.")
    bench.add_argument("--scenario", default=str(DEFAULT_BENCH_SCENARIO),
                       help="scenario YAML (default: diagrams/experiment1.yaml)")
    bench.add_argument("--steps", type=int, default=1000,
                       help="control ticks of the closed-loop run (default: 1000)")
    bench.add_argument("--no-sweep", dest="sweep", action="store_false",
                       help=f"skip the `sweep` figures ({SWEEP_SAMPLE_IMPACTS} impacts of "
                            "diagrams/benchmark.yaml and the plant alone for each: about "
                            "5-10 s)")
    bench.add_argument("--sweep-impacts", type=int, default=SWEEP_SAMPLE_IMPACTS,
                       help=f"impacts the `sweep` figures sample, 1 to {MAX_SWEEP_IMPACTS} "
                            f"(the benchmark's; default: {SWEEP_SAMPLE_IMPACTS})")
    bench.add_argument("--json", action="store_true", help="print JSON")
    add_set_argument(bench)
    bench.set_defaults(func=run)


def run(args):
    if args.steps < 1:
        raise UsageError(f"--steps must be >= 1, got {args.steps}")
    if args.steps > MAX_BENCH_STEPS:
        raise UsageError(f"--steps must be <= {MAX_BENCH_STEPS}, got {args.steps}")
    if args.sweep and not 1 <= args.sweep_impacts <= MAX_SWEEP_IMPACTS:
        raise UsageError(f"--sweep-impacts must be in [1, {MAX_SWEEP_IMPACTS}] (the "
                         f"benchmark's impacts), got {args.sweep_impacts}")
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.dual_arm.kind import DUAL_ARM
    from impact_drake.registry import ScenarioKindOf
    kind = ScenarioKindOf(args.scenario)
    scenario = LoadCommandScenario(args, kind)
    dual_arm, humanoid = kind is DUAL_ARM, kind.name == "humanoid"
    if humanoid:
        # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
        from impact_drake.humanoid.whole_body_qp_controller import CONTROL_PERIOD as period
    else:
        period = (scenario.dual_arm if dual_arm else scenario.controller).control_period
    duration = args.steps * period
    if duration > MAX_DURATION:
        raise UsageError(f"--steps {args.steps} x the control period {period:g} s is "
                         f"{duration:g} s, more than the {MAX_DURATION:g} s a run may last")
    print(f"Closed loop: {args.steps} ticks ({duration:.3f} s) of {args.scenario} ...",
          file=sys.stderr)
    figures = ({"scenario": args.scenario, "steps": args.steps,
                "control_period_ms": period * 1e3} |
               (_humanoid_figures(scenario, duration, period) if humanoid else
                _dual_arm_figures(scenario, duration) if dual_arm else
                _single_arm_figures(scenario, duration)))
    figures["closed_loop_to_plant_only_ratio"] = \
        figures["real_time_factor"] / figures["plant_only_real_time_factor"]
    if args.sweep:
        print(f"Sweep sample: {args.sweep_impacts} impacts of {SWEEP_BENCHMARK.name} ...",
              file=sys.stderr)
        figures["sweep"] = SweepFigures(SWEEP_BENCHMARK, args.sweep_impacts)
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        _print_table(figures)
    return 0


#: The plant-alone runs a bench takes: one before each closed loop and the
#: rest after, their median the `PlantOnlyRealTimeFactor`. These machines'
#: speed drifts within a minute; the median of runs spread over the closed
#: loops' time is the yardstick they share.
PLANT_ONLY_RUNS = 3


def _plant_alone(runs: list, measure) -> None:
    """Appends one plant-alone real-time factor (`measure()`) to `runs`."""
    print("Plant alone ...", file=sys.stderr)
    runs.append(measure())


def _dual_arm_figures(scenario, duration):
    """The dual-arm closed loop's real-time factor and its controller's step
    times, with the plant alone (PLANT_ONLY_RUNS runs, the first before it)."""
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.dual_arm.simulation import RunDualArmSimulation
    plant_runs = []

    def plant():
        return DualArmPlantOnlyRealTimeFactor(scenario, duration)
    _plant_alone(plant_runs, plant)
    result = RunDualArmSimulation(scenario, duration=duration, progress=True)
    figures = {"scenario_solver": scenario.dual_arm.solver, **_step_figures(result)}
    while len(plant_runs) < PLANT_ONLY_RUNS:
        _plant_alone(plant_runs, plant)
    figures["plant_only_real_time_factor"] = float(np.median(plant_runs))
    return figures


def _humanoid_figures(scenario, duration, period):
    """The humanoid's closed loop (the whole-body QP at 200 Hz) and its plant
    alone (the same scene held standing; PLANT_ONLY_RUNS runs, the first
    before it), with the QP tick's times against the control `period`."""
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.humanoid.simulation import (
        HumanoidPlantOnlyRealTimeFactor, RunHumanoidSimulation)
    plant_runs = []

    def plant():
        return HumanoidPlantOnlyRealTimeFactor(scenario, duration)
    _plant_alone(plant_runs, plant)
    result = RunHumanoidSimulation(scenario, duration=duration)
    figures = _step_figures(result)
    figures["controller_step_fraction_of_period_median"] = \
        figures["controller_step_us_median"] * 1e-6 / period
    while len(plant_runs) < PLANT_ONLY_RUNS:
        _plant_alone(plant_runs, plant)
    figures["plant_only_real_time_factor"] = float(np.median(plant_runs))
    return figures


def _single_arm_figures(scenario, duration):
    """The closed loop (each solver, numpy alone), the plant alone (a run
    before each closed loop, at least PLANT_ONLY_RUNS), the polyhedron and
    the prediction."""
    # deferred: the command's modules (0.1-0.7 s) wait for run(); the parser imports all
    from impact_drake.single_arm.simulation import RunSimulation
    period, plant_runs = scenario.controller.control_period, []

    def plant():
        return PlantOnlyRealTimeFactor(scenario, duration)

    def closed_loop(closed_scenario):
        _plant_alone(plant_runs, plant)
        return RunSimulation(closed_scenario, duration=duration, progress=True)
    result = closed_loop(scenario)
    figures = {"real_time_factor": result.sim_duration / result.wall_time}
    built = result.built
    if hasattr(built.controller, "GetStatistics"):
        figures["scenario_solver"] = scenario.controller.solver
        solver_figures = {scenario.controller.solver: _controller_figures(result)}
        for solver in BENCH_SOLVERS:
            if solver not in solver_figures:
                print(f"Closed loop with {solver} ...", file=sys.stderr)
                other = dataclasses.replace(scenario, controller=dataclasses.replace(
                    scenario.controller, solver=solver))
                solver_figures[solver] = _controller_figures(closed_loop(other))
        figures.update(solver_figures[scenario.controller.solver])
        figures["controller_step_fraction_of_period_median"] = \
            figures["controller_step_us_median"] * 1e-6 / period
        figures["controller_step_fraction_of_period_p99"] = \
            figures["controller_step_us_p99"] * 1e-6 / period
        figures["solvers"] = solver_figures
        figures["compiled_kernels"] = built.controller.uses_compiled_kernels
        if figures["compiled_kernels"]:
            print("Closed loop on numpy alone (controller.compiled: false) ...", file=sys.stderr)
            figures["numpy_path"] = _controller_figures(closed_loop(
                dataclasses.replace(scenario, controller=dataclasses.replace(
                    scenario.controller, compiled=False))))
    while len(plant_runs) < PLANT_ONLY_RUNS:
        _plant_alone(plant_runs, plant)
    figures["plant_only_real_time_factor"] = float(np.median(plant_runs))
    for values in figures.get("solvers", {}).values():
        values["closed_loop_to_plant_only_ratio"] = \
            values["real_time_factor"] / figures["plant_only_real_time_factor"]
    q = np.asarray(scenario.initial_q)
    v_minus = -0.15 * built.scene.wall_normal_W
    print("Timing the polyhedron and the prediction ...", file=sys.stderr)
    # The polyhedron exactly as the diagram builds it (its parameters).
    parameters = built.polyhedron_parameters
    impact_model, normal = built.controller_model.impact_model, built.scene.wall_normal_W
    v = np.zeros(len(q))
    kinematics = impact_model.Calc(q, v)
    figures["polyhedron_build_us_median"] = median_us(lambda: CalcPolyhedronSnapshot(
        impact_model.Calc(q, v), normal, v_minus, parameters), 500)
    figures["polyhedron_math_us_median"] = median_us(lambda: CalcPolyhedronSnapshot(
        kinematics, normal, v_minus, parameters), 500)
    prediction = TimePrediction(built.controller_model.impact_model, q, v_minus,
                                built.scene.wall_normal_W, repeats=500)
    figures.update({f"prediction_{k.removesuffix('_us')}_us_median": v
                    for k, v in prediction.items()})
    return figures


def _controller_figures(result):
    """Step median, p99 (us), QP failures and the closed loop's real-time
    factor of a RunSimulation result."""
    controller = result.built.controller
    stats = controller.GetStatistics(controller.GetMyContextFromRoot(result.root_context))
    return {**_step_figures(result), "qp_failures": stats.failures}


def _step_figures(result):
    """Step median, p99 (us) from the QP's logged step times (either kind's
    result) and the closed loop's real-time factor."""
    steps_us = 1e3 * result.controller_step_ms
    return {"controller_step_us_median": float(np.median(steps_us)),
            "controller_step_us_p99": float(np.percentile(steps_us, 99)),
            "real_time_factor": result.sim_duration / result.wall_time}


def _print_table(figures):
    rows = [
        ("controller step, median", "controller_step_us_median", "us"),
        ("controller step, p99", "controller_step_us_p99", "us"),
        ("  median / control period", "controller_step_fraction_of_period_median", ""),
        ("  p99 / control period", "controller_step_fraction_of_period_p99", ""),
        ("QP failures", "qp_failures", ""),
        ("polyhedron build (plant + math), median", "polyhedron_build_us_median", "us"),
        ("polyhedron build (math only), median", "polyhedron_math_us_median", "us"),
        ("prediction dq_crb (plant + math), median", "prediction_crb_with_plant_us_median", "us"),
        ("prediction dq_crb (math only), median", "prediction_crb_math_us_median", "us"),
        ("  validated at every call", "prediction_crb_checked_math_us_median", "us"),
        ("all three predictions (plant + math)", "prediction_all_with_plant_us_median", "us"),
        ("closed-loop real-time factor", "real_time_factor", ""),
        ("plant-only real-time factor", "plant_only_real_time_factor", ""),
        ("  closed loop / plant only", "closed_loop_to_plant_only_ratio", ""),
    ]
    print(f"impact-drake bench: {figures['scenario']}, {figures['steps']} ticks of "
          f"{figures['control_period_ms']:.1f} ms")
    for label, key, unit in rows:
        if key in figures:
            value = figures[key]
            text = f"{value:.0f}" if unit == "us" else (
                f"{value}" if isinstance(value, int) else f"{value:.3f}")
            print(f"  {label:44s} {text:>10s} {unit}")
    paths = dict(figures.get("solvers", {}))
    if "numpy_path" in figures:
        paths[f"{figures['scenario_solver']}, numpy"] = figures["numpy_path"]
    plant_only = figures["plant_only_real_time_factor"]
    for name, values in paths.items():
        print(f"  {name:13s} step median {values['controller_step_us_median']:6.0f} us, "
              f"p99 {values['controller_step_us_p99']:6.0f} us, "
              f"QP failures {values['qp_failures']}, real-time factor "
              f"{values['real_time_factor']:.2f} ({values['real_time_factor'] / plant_only:.2f}"
              " of the plant's)")
    if "compiled_kernels" in figures:
        print(f"  compiled kernels (numba): {'on' if figures['compiled_kernels'] else 'off'}")
    if "sweep" in figures:
        sweep = figures["sweep"]
        print(f"  sweep, {sweep['impacts']} of the benchmark's {sweep['of_impacts']} impacts "
              "(medians per impact):")
        for label, key in (("CPU", "cpu_s_per_impact_median"),
                           ("simulated", "simulated_s_per_impact_median"),
                           ("plant-only CPU, same simulated time",
                            "plant_only_cpu_s_per_impact_median"),
                           ("diagram build CPU (once per worker)", "diagram_build_cpu_s")):
            print(f"    {label:42s} {sweep[key]:10.3f} s")
        print(f"    {'CPU / plant-only CPU':42s} {sweep['cpu_to_plant_only_ratio']:10.3f}")
