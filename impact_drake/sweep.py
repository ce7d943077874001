"""The 250-impact benchmark of the jump paper (Sec. V-VI), run in simulation.

A `Benchmark` (loaded from YAML with `yaml_load_typed`) names a base
scenario, the impact configurations, the reference velocities, the number of
repetitions, the perturbations and the seed. `MakeImpactJobs` expands it into
one `ImpactJob` per impact; `RunImpact` simulates one (`RunSimulation`) and
measures it; `RunSweep` runs them all over processes and `Aggregate` forms
the paper's per-cell comparison (predictions at the mean pre-impact state of
the repetitions against the mean measured dq°, Sec. V).

Sign conventions are those of impact/: the wall normal n points toward the
robot, an approaching tool tip has n . v^- < 0.
"""

import concurrent.futures
import dataclasses
import functools
import math
import multiprocessing
import os
import sys
import time
import typing
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed

from impact_drake.analysis import first_impact_interval, measured_velocity_jump
from impact_drake.errors import ImpactDrakeError
from impact_drake.impact.impulses import check_restitution, normal_component
from impact_drake.impact.inverse_inertia import inverse_inertia_crb
from impact_drake.impact.metrics import (
    absolute_prediction_error, average_prediction_error, condition_number)
from impact_drake.impact.polyhedron import APPROXIMATIONS, ImpulsePolyhedron
from impact_drake.impact.predictions import predict_classical, predict_jumps
from impact_drake.robot import describe_limit_violations, joint_limit_violations
from impact_drake.scenario import (
    NUM_JOINTS, LoadScenario, ReferenceControllerConfig, yaml_error_message)

PAPER_TABLE_I = {
    "crb": {"a": [0.0165, 0.0323, 0.0409, 0.0455, 0.0464],
            "c": [0.0313, 0.0293, 0.0334, 0.0509, 0.0642],
            "e": [0.0321, 0.0327, 0.0547, 0.0428, 0.0752]},
    "classical": {"a": [0.0653, 0.0863, 0.1109, 0.1417, 0.1799],
                  "c": [0.1020, 0.1509, 0.1871, 0.2887, 0.3672],
                  "e": [0.2231, 0.3149, 0.3726, 0.4382, 0.5748]},
    "gm": {"a": [0.0549, 0.0379, 0.0409, 0.0572, 0.0741],
           "c": [0.0689, 0.0840, 0.0817, 0.1378, 0.1459],
           "e": [0.0924, 0.1255, 0.1569, 0.1820, 0.2584]},
}
"""The jump paper's Table I (rad/s): model -> configuration -> the five
reference normal velocities 0.08, 0.10, 0.12, 0.15, 0.18 m/s."""
PAPER_VELOCITIES = [0.08, 0.10, 0.12, 0.15, 0.18]
PAPER_REDUCTION_PERCENT = 81.98
PAPER_STATE_STD = {"q": 0.000954, "v": 0.0042}

MODELS = ("crb", "classical", "gm")
"""Table I's models. 'classical' is eq. 6 with the normal component of
iota_c (the paper's Sec. VI); 'classical_full' keeps iota_c whole."""

EXTREMUM_RULE = (
    "per joint i, dq°_i = v_i(t*) - v_i(t0): t0 is the first sample of the window "
    "[t_d - before, t_d + after] around the detection time t_d, and t* the window sample "
    "with the largest |v_i(t) - v_i(t0)| (analysis.measured_velocity_jump)")


class BenchmarkError(ImpactDrakeError):
    """A benchmark file or value that cannot be used; the message names it."""


@dataclasses.dataclass
class ImpactConfiguration:
    """One impact posture (Fig. 2 (a), (c), (e)): a name and initial q (rad)."""
    name: str = ""
    initial_q: typing.List[float] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class TangentialSetConfig:
    """The second experiment set (Sec. V-2): v_n fixed, v_t along
    `tangential_direction_W` (unit, normal to the wall) stepping through
    `tangential_velocities`, all from `configuration`."""
    configuration: str = "a"
    normal_velocity: float = 0.12
    tangential_velocities: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10, 0.11, 0.12])
    tangential_direction_W: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.0, 1.0, 0.0])


@dataclasses.dataclass
class PerturbationConfig:
    """Standard deviations of the Gaussian initial-state perturbations
    (the spread the paper measured, Sec. V)."""
    q_std: float = 0.000954
    v_std: float = 0.0042


@dataclasses.dataclass
class MeasurementConfig:
    """The dq° window around detection (Sec. V-A), the contact-force
    threshold of the impact interval (N) and the simulated time after the
    expected impact (s)."""
    window_before: float = 0.005
    window_after: float = 0.020
    contact_force_threshold: float = 1.0
    settle_time: float = 0.1


@dataclasses.dataclass
class PredictionConfig:
    """The coefficient of restitution of eq. 12 and the impulse polyhedron
    (QP paper eqs. 7-12) the measured impulse is checked against; the
    friction coefficient is the scenario wall's."""
    restitution: float = 0.0
    polyhedron_restitution: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.3])
    num_generators: int = 8
    approximation: str = "outer"


@dataclasses.dataclass
class Benchmark:
    """The benchmark protocol. `scenario` is relative to the benchmark file."""
    scenario: str = "reference_impact.yaml"
    configurations: typing.List[ImpactConfiguration] = dataclasses.field(default_factory=list)
    normal_velocities: typing.List[float] = dataclasses.field(
        default_factory=lambda: list(PAPER_VELOCITIES))
    repetitions: int = 10
    seed: int = 0
    tangential: TangentialSetConfig = dataclasses.field(default_factory=TangentialSetConfig)
    perturbation: PerturbationConfig = dataclasses.field(default_factory=PerturbationConfig)
    measurement: MeasurementConfig = dataclasses.field(default_factory=MeasurementConfig)
    prediction: PredictionConfig = dataclasses.field(default_factory=PredictionConfig)


def _finite(name, value, positive=False, nonnegative=False):
    value = float(value)
    if not math.isfinite(value) or (positive and value <= 0) or (nonnegative and value < 0):
        need = "> 0" if positive else ">= 0" if nonnegative else "finite"
        raise BenchmarkError(f"'{name}' must be {need}, got {value}")
    return value


def ValidateBenchmark(benchmark):
    """Checks values the YAML schema cannot; raises BenchmarkError naming the key."""
    if not benchmark.configurations:
        raise BenchmarkError("'configurations' must list at least one configuration")
    names = [c.name for c in benchmark.configurations]
    for i, c in enumerate(benchmark.configurations):
        if not c.name:
            raise BenchmarkError(f"'configurations[{i}].name' is empty")
        if len(c.initial_q) != NUM_JOINTS:
            raise BenchmarkError(f"'configurations[{i}].initial_q' must have {NUM_JOINTS} "
                                 f"entries, got {len(c.initial_q)}")
        for x in c.initial_q:
            _finite(f"configurations[{i}].initial_q", x)
    if len(set(names)) != len(names):
        raise BenchmarkError(f"'configurations' names must be unique, got {names}")
    for v in benchmark.normal_velocities:
        _finite("normal_velocities", v, positive=True)
    if benchmark.repetitions < 1:
        raise BenchmarkError(f"'repetitions' must be >= 1, got {benchmark.repetitions}")
    if benchmark.seed < 0:
        raise BenchmarkError(f"'seed' must be >= 0, got {benchmark.seed}")
    t = benchmark.tangential
    if t.tangential_velocities and t.configuration not in names:
        raise BenchmarkError(f"'tangential.configuration' is '{t.configuration}', "
                             f"not one of {names}")
    _finite("tangential.normal_velocity", t.normal_velocity, positive=True)
    for v in t.tangential_velocities:
        _finite("tangential.tangential_velocities", v, nonnegative=True)
    direction = np.asarray(t.tangential_direction_W, float)
    if direction.shape != (3,) or not np.all(np.isfinite(direction)) or \
            abs(np.linalg.norm(direction) - 1.0) > 1e-9:
        raise BenchmarkError("'tangential.tangential_direction_W' must be a unit 3-vector, "
                             f"got {t.tangential_direction_W}")
    _finite("perturbation.q_std", benchmark.perturbation.q_std, nonnegative=True)
    _finite("perturbation.v_std", benchmark.perturbation.v_std, nonnegative=True)
    m = benchmark.measurement
    _finite("measurement.window_before", m.window_before, positive=True)
    _finite("measurement.window_after", m.window_after, positive=True)
    _finite("measurement.contact_force_threshold", m.contact_force_threshold, positive=True)
    if not _finite("measurement.settle_time", m.settle_time) > m.window_after:
        raise BenchmarkError(f"'measurement.settle_time' ({m.settle_time}) must exceed "
                             f"'measurement.window_after' ({m.window_after})")
    p = benchmark.prediction
    try:
        check_restitution(p.restitution)
    except ValueError as error:
        raise BenchmarkError(f"'prediction.restitution': {error}") from None
    if len(p.polyhedron_restitution) != 2 or not \
            0 <= p.polyhedron_restitution[0] <= p.polyhedron_restitution[1] <= 1:
        raise BenchmarkError("'prediction.polyhedron_restitution' must be [lo, hi] with "
                             f"0 <= lo <= hi <= 1, got {p.polyhedron_restitution}")
    if p.num_generators < 3:
        raise BenchmarkError(f"'prediction.num_generators' must be >= 3, got {p.num_generators}")
    if p.approximation not in APPROXIMATIONS:
        raise BenchmarkError(f"'prediction.approximation' must be one of {APPROXIMATIONS}, "
                             f"got '{p.approximation}'")
    return benchmark


def LoadBenchmark(filename):
    """Loads and validates a benchmark YAML file; BenchmarkError names the problem."""
    path = Path(filename)
    if path.is_dir():
        raise BenchmarkError(f"benchmark '{filename}' is a directory, not a YAML file")
    if not path.is_file():
        raise BenchmarkError(f"benchmark file '{filename}' not found")
    try:
        benchmark = yaml_load_typed(schema=Benchmark, filename=str(path), defaults=Benchmark())
    except (RuntimeError, TypeError, ValueError, yaml.YAMLError) as error:
        hint = ("; it looks like a scenario (impact-drake simulate), not a benchmark such "
                "as diagrams/benchmark.yaml" if "'directives'" in str(error) else "")
        raise BenchmarkError(f"'{filename}': {yaml_error_message(error)}{hint}") from None
    scenario_path = Path(benchmark.scenario)
    if not scenario_path.is_absolute():
        scenario_path = path.resolve().parent / scenario_path
    if not scenario_path.is_file():
        raise BenchmarkError(f"'scenario': file '{benchmark.scenario}' not found "
                             f"(looked at {scenario_path})")
    benchmark.scenario = str(scenario_path)
    return ValidateBenchmark(benchmark)


@dataclasses.dataclass(frozen=True)
class ImpactJob:
    """One impact to simulate: plain values, so it pickles to a worker."""
    index: int
    set: str                  # "normal" or "tangential"
    configuration: str
    repetition: int
    normal_velocity: float    # reference, m/s
    tangential_velocity: float
    scenario: str             # absolute path of the base scenario
    initial_q: tuple
    initial_v: tuple
    approach_speed: float
    approach_direction_W: tuple
    duration: float
    measurement: MeasurementConfig
    prediction: PredictionConfig


@functools.lru_cache(maxsize=4)
def _scenario(path):
    return LoadScenario(path)


@functools.lru_cache(maxsize=4)
def _scenario_plant(path):
    from impact_drake.diagram import MakeScenarioPlant
    return MakeScenarioPlant(_scenario(path))


def _cells(benchmark):
    """(set, configuration, v_n, v_t) of every cell, in impact-index order."""
    cells = [("normal", c.name, v, 0.0)
             for c in benchmark.configurations for v in benchmark.normal_velocities]
    t = benchmark.tangential
    cells += [("tangential", t.configuration, t.normal_velocity, v)
              for v in t.tangential_velocities]
    return cells


def MakeImpactJobs(benchmark):
    """One ImpactJob per impact. Impact k draws its initial-state perturbation
    from numpy.random.default_rng(seed + k): q noise first, then v noise."""
    scene = _scenario_plant(benchmark.scenario)
    scenario = _scenario(benchmark.scenario)
    if not isinstance(scenario.controller, ReferenceControllerConfig):
        raise BenchmarkError(f"'scenario' {benchmark.scenario} must use the reference "
                             "controller (!ReferenceControllerConfig)")
    n = scene.wall_normal_W
    t_dir = np.asarray(benchmark.tangential.tangential_direction_W, float)
    if abs(t_dir @ n) > 1e-9:
        raise BenchmarkError(f"'tangential.tangential_direction_W' {t_dir.tolist()} is not "
                             f"normal to the wall normal {n.tolist()}")
    q_of = {c.name: np.asarray(c.initial_q, float) for c in benchmark.configurations}
    gap = {}
    for name, q in q_of.items():
        outside = joint_limit_violations(scene.plant, scene.robot, q)
        if outside:
            raise BenchmarkError(f"configuration '{name}': initial_q is outside the joint "
                                 f"limits: {describe_limit_violations(outside)}")
        tip = scene.impact_model.Calc(q, np.zeros(len(q))).contact_point_W
        gap[name] = float(n @ (tip - scene.wall_point_W))
        if gap[name] <= 0:
            raise BenchmarkError(f"configuration '{name}': the tool tip is "
                                 f"{-gap[name]:.4f} m behind the wall face, not above it")
    jobs = []
    ramp = scenario.controller.ramp_time
    for cell in _cells(benchmark):
        kind, name, v_n, v_t = cell
        velocity = -v_n * n + v_t * t_dir
        speed = float(np.linalg.norm(velocity))
        duration = ramp + gap[name] / v_n + benchmark.measurement.settle_time
        for rep in range(benchmark.repetitions):
            index = len(jobs)
            rng = np.random.default_rng(benchmark.seed + index)
            dq0 = rng.normal(0.0, benchmark.perturbation.q_std, NUM_JOINTS)
            dv0 = rng.normal(0.0, benchmark.perturbation.v_std, NUM_JOINTS)
            jobs.append(ImpactJob(
                index=index, set=kind, configuration=name, repetition=rep,
                normal_velocity=v_n, tangential_velocity=v_t, scenario=benchmark.scenario,
                initial_q=tuple((q_of[name] + dq0).tolist()), initial_v=tuple(dv0.tolist()),
                approach_speed=speed, approach_direction_W=tuple((velocity / speed).tolist()),
                duration=duration, measurement=benchmark.measurement,
                prediction=benchmark.prediction))
    return jobs


def _vec(x):
    return [float(v) for v in np.asarray(x, float).reshape(-1)]


def EvaluatePredictions(kinematics, normal, dq_measured, measured_impulse, friction,
                        prediction):
    """The three predictions at one pre-impact state against a measured dq°.

    Calculated impulses (eq. 12 with W_crb / W_gm; eq. 5 for classical, whose
    Table I variant keeps only its normal component, Sec. VI) and the
    measured impulse (Sec. VI-A) each give dq (eqs. 6, 21, 23), the absolute
    error (eq. 25) and the average error (eq. 26). Also: whether the measured
    impulse lies in the impulse polyhedron built with W_crb (and, for
    comparison, with W_gm) at this state.
    """
    k = kinematics
    W_crb = inverse_inertia_crb(k.mass, k.com_W, k.inertia_com_W, k.contact_point_W)
    v_minus = k.contact_velocity_W
    c_r = prediction.restitution
    calc = predict_jumps(k.M, k.J, W_crb, normal, v_minus, c_r)
    meas = predict_jumps(k.M, k.J, W_crb, normal, v_minus, c_r,
                         measured_impulse=measured_impulse)
    iota_c_normal = normal_component(calc.impulse_classical, normal)
    calculated = {
        "crb": (calc.dq_crb, calc.impulse_crb),
        "classical": (predict_classical(k.M, k.J, iota_c_normal), iota_c_normal),
        "gm": (calc.dq_gm, calc.impulse_gm),
        "classical_full": (calc.dq_classical, calc.impulse_classical),
    }
    with_measured = {"crb": meas.dq_crb, "classical": meas.dq_classical, "gm": meas.dq_gm}

    def entry(dq, impulse=None):
        out = {"dq": _vec(dq),
               "absolute_error": _vec(absolute_prediction_error(dq, dq_measured)),
               "average_error": average_prediction_error(dq, dq_measured)}
        if impulse is not None:
            out["impulse_W"] = _vec(impulse)
        return out

    def in_polyhedron(W):
        return ImpulsePolyhedron.build(
            W, normal, v_minus, friction, restitution=tuple(prediction.polyhedron_restitution),
            num_generators=prediction.num_generators, approximation=prediction.approximation,
        ).contains(measured_impulse, tol=1e-6)

    n_W_n = {"crb": float(normal @ W_crb @ normal), "gm": float(normal @ calc.W_gm @ normal)}
    return {
        "calculated_impulse": {m: entry(*calculated[m]) for m in calculated},
        "measured_impulse": {m: entry(with_measured[m]) for m in with_measured},
        "measured_impulse_in_polyhedron": in_polyhedron(W_crb),
        "measured_impulse_in_polyhedron_gm": in_polyhedron(calc.W_gm),
        "n_W_n": n_W_n,
        "condition_number_M": condition_number(k.M),
        "condition_number_JJt": float(np.linalg.cond(k.J @ k.J.T)),
    }


def RunImpact(job):
    """Simulates one impact and measures it (the worker of RunSweep)."""
    from impact_drake.simulation import RunSimulation

    base = _scenario(job.scenario)
    scenario = dataclasses.replace(
        base, initial_q=list(job.initial_q),
        controller=dataclasses.replace(base.controller, approach_speed=job.approach_speed,
                                       approach_direction_W=list(job.approach_direction_W)))
    result = RunSimulation(scenario, duration=job.duration, progress=False,
                           initial_v=np.asarray(job.initial_v))
    where = (f"impact {job.index} (configuration '{job.configuration}', v_n "
             f"{job.normal_velocity} m/s, v_t {job.tangential_velocity} m/s)")
    m = job.measurement
    interval = first_impact_interval(result.times, result.contact_force_W,
                                     threshold=m.contact_force_threshold)
    if interval is None or not result.impact_detected:
        raise BenchmarkError(f"{where}: no impact within {job.duration:.3f} s; is the tool "
                             "tip above the plate?")
    times = result.times
    pre = int(np.searchsorted(times, interval.start)) - 1
    if pre < 0:
        raise BenchmarkError(f"{where}: in contact from the first sample")
    end = int(np.searchsorted(times, interval.end))
    dq_measured, v_window = measured_velocity_jump(
        times, result.v, result.impact_time, before=m.window_before, after=m.window_after)
    # Diagnostic, not a model of the paper: the change of the controller's
    # desired joint velocity over the window (approach -> retract command).
    last = int(np.searchsorted(times, result.impact_time + m.window_after + 1e-12)) - 1
    commanded_change = result.v_desired[:, last] - v_window
    n = result.built.scene.wall_normal_W
    kinematics = result.built.controller_model.impact_model.Calc(result.q[:, pre], result.v[:, pre])
    v_minus = kinematics.contact_velocity_W
    v_n_minus = float(n @ v_minus)
    v_n_plus = float(n @ result.tool_velocity_W[:, end])
    plant = result.built.plant
    v_limits = plant.GetVelocitiesFromArray(result.built.robot, plant.GetVelocityUpperLimits())
    predictions = EvaluatePredictions(kinematics, n, dq_measured, interval.impulse_W,
                                      scenario.wall.friction, job.prediction)
    return {
        "index": job.index, "set": job.set, "configuration": job.configuration,
        "repetition": job.repetition,
        "reference": {"normal_velocity": job.normal_velocity,
                      "tangential_velocity": job.tangential_velocity},
        "initial_q": list(job.initial_q), "initial_v": list(job.initial_v),
        "duration": job.duration,
        "contact": {"start": interval.start, "end": interval.end,
                    "duration": interval.duration, "impulse_W": _vec(interval.impulse_W),
                    "peak_force": interval.peak_force, "detection_time": result.impact_time,
                    "detection_delay": result.impact_time - interval.start},
        "pre_impact": {"time": float(times[pre]), "q": _vec(result.q[:, pre]),
                       "v": _vec(result.v[:, pre]), "contact_velocity_W": _vec(v_minus),
                       "normal_velocity": v_n_minus,
                       "tangential_speed": float(np.linalg.norm(v_minus - v_n_minus * n))},
        "post_impact": {"normal_velocity": v_n_plus, "restitution": v_n_plus / -v_n_minus},
        "measured": {"dq": _vec(dq_measured), "window_start_v": _vec(v_window)},
        "commanded_change": {
            "dq": _vec(commanded_change),
            "average_error": average_prediction_error(commanded_change, dq_measured)},
        "max_velocity_ratio": float(np.max(np.abs(result.v) / v_limits[:, None])),
        "predictions": predictions,
    }


def _progress(done, total, start):
    width = 30
    filled = int(width * done / total)
    print(f"\r  sweep [{'#' * filled}{'.' * (width - filled)}] {done}/{total} impacts, "
          f"{time.perf_counter() - start:6.1f} s", end="", file=sys.stderr, flush=True)


def process_count(num_jobs, num_impacts):
    """The worker processes for `num_impacts` impacts: `num_jobs` (None: all
    cores), never more than the impacts."""
    requested = (os.cpu_count() or 1) if num_jobs is None else int(num_jobs)
    return max(1, min(requested, num_impacts))


def RunImpacts(jobs, num_jobs=None, progress=True):
    """Runs every job, in this process (num_jobs 1) or over a 'spawn' process
    pool of at most one process per job; returns the records sorted by impact
    index."""
    num_jobs = process_count(num_jobs, len(jobs))
    start = time.perf_counter()
    records = []
    if progress:
        _progress(0, len(jobs), start)
    if num_jobs == 1:
        for job in jobs:
            records.append(RunImpact(job))
            if progress:
                _progress(len(records), len(jobs), start)
    else:
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=num_jobs,
                                                    mp_context=context) as pool:
            futures = [pool.submit(RunImpact, job) for job in jobs]
            try:
                for future in concurrent.futures.as_completed(futures):
                    records.append(future.result())
                    if progress:
                        _progress(len(records), len(jobs), start)
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
    if progress:
        print(file=sys.stderr)
    return sorted(records, key=lambda r: r["index"])


def _mean_std(values):
    values = np.asarray(values, float)
    return {"mean": float(values.mean()), "std": float(values.std())}


def Aggregate(benchmark, records):
    """Per cell (configuration, v_n, v_t): the predictions at the mean
    pre-impact state q°, q̇° of its repetitions against the mean measured dq°,
    with the mean measured impulse (Sec. V), and statistics of the per-impact
    results."""
    scene = _scenario_plant(benchmark.scenario)
    friction = _scenario(benchmark.scenario).wall.friction
    n = scene.wall_normal_W
    cells = []
    for kind, name, v_n, v_t in _cells(benchmark):
        group = [r for r in records if r["set"] == kind and r["configuration"] == name and
                 r["reference"]["normal_velocity"] == v_n and
                 r["reference"]["tangential_velocity"] == v_t]
        q = np.array([r["pre_impact"]["q"] for r in group])
        v = np.array([r["pre_impact"]["v"] for r in group])
        dq = np.array([r["measured"]["dq"] for r in group])
        commanded = np.array([r["commanded_change"]["dq"] for r in group]).mean(axis=0)
        impulse = np.array([r["contact"]["impulse_W"] for r in group]).mean(axis=0)
        kinematics = scene.impact_model.Calc(q.mean(axis=0), v.mean(axis=0))
        v_minus = kinematics.contact_velocity_W
        predictions = EvaluatePredictions(kinematics, n, dq.mean(axis=0), impulse, friction,
                                          benchmark.prediction)
        per_impact = {
            source: {m: _mean_std([r["predictions"][source][m]["average_error"]
                                   for r in group])
                     for m in group[0]["predictions"][source]}
            for source in ("calculated_impulse", "measured_impulse")}
        cells.append({
            "set": kind, "configuration": name, "normal_velocity": v_n,
            "tangential_velocity": v_t, "count": len(group),
            "mean_q": _vec(q.mean(axis=0)), "std_q": _vec(q.std(axis=0)),
            "mean_v": _vec(v.mean(axis=0)), "std_v": _vec(v.std(axis=0)),
            "mean_contact_velocity_W": _vec(v_minus),
            "mean_tangential_speed": float(np.linalg.norm(v_minus - (n @ v_minus) * n)),
            "dq_measured_mean": _vec(dq.mean(axis=0)), "dq_measured_std": _vec(dq.std(axis=0)),
            "measured_impulse_mean_W": _vec(impulse),
            "commanded_change_mean": {
                "dq": _vec(commanded),
                "average_error": average_prediction_error(commanded, dq.mean(axis=0)),
                # eq. 26 of each prediction against the command instead of dq°
                "model_errors": {
                    m: average_prediction_error(p["dq"], commanded)
                    for m, p in predictions["calculated_impulse"].items()}},
            "predictions": predictions,
            "per_impact_average_error": per_impact,
            "measured_impulse_in_polyhedron_fraction": float(np.mean(
                [r["predictions"]["measured_impulse_in_polyhedron"] for r in group])),
            "restitution": _mean_std([r["post_impact"]["restitution"] for r in group]),
            "contact_duration": _mean_std([r["contact"]["duration"] for r in group]),
            "detection_delay": _mean_std([r["contact"]["detection_delay"] for r in group]),
            "max_velocity_ratio": float(max(r["max_velocity_ratio"] for r in group)),
        })
    return cells


def _reduction(classical, crb):
    return 100.0 * (1.0 - crb / classical)


def SummarizeSweep(benchmark, cells, records):
    """Overall figures: mean Table I errors per model and set, the CRB
    reduction over classical, the best model, impulse and state statistics."""
    models = MODELS + ("classical_full",)

    def mean_error(kind, source, model, key="predictions"):
        values = [c[key][source][model]["average_error"] if key == "predictions"
                  else c[key][source][model]["mean"]
                  for c in cells if c["set"] == kind]
        return float(np.mean(values)) if values else None

    summary = {}
    for kind in ("normal", "tangential"):
        if not any(c["set"] == kind for c in cells):
            continue
        table = {m: mean_error(kind, "calculated_impulse", m) for m in models}
        summary[kind] = {
            "mean_average_error": table,
            "mean_average_error_measured_impulse": {
                m: mean_error(kind, "measured_impulse", m) for m in MODELS},
            "mean_per_impact_average_error": {
                m: mean_error(kind, "calculated_impulse", m, "per_impact_average_error")
                for m in models},
            "best_model": min(MODELS, key=lambda m: table[m]),
            "crb_reduction_over_classical_percent": _reduction(table["classical"],
                                                               table["crb"]),
            "commanded_change_mean_average_error": float(np.mean(
                [c["commanded_change_mean"]["average_error"] for c in cells
                 if c["set"] == kind])),
            "model_errors_against_command": {m: float(np.mean(
                [c["commanded_change_mean"]["model_errors"][m] for c in cells
                 if c["set"] == kind])) for m in models},
        }
    all_cells = {m: float(np.mean([c["predictions"]["calculated_impulse"][m]["average_error"]
                                   for c in cells])) for m in models}
    summary["all"] = {"mean_average_error": all_cells,
                      "best_model": min(MODELS, key=lambda m: all_cells[m]),
                      "crb_reduction_over_classical_percent": _reduction(
                          all_cells["classical"], all_cells["crb"])}
    n_meas = np.array([c["measured_impulse_mean_W"] for c in cells])
    normal = _scenario_plant(benchmark.scenario).wall_normal_W
    iota_n = {m: np.array([normal @ c["predictions"]["calculated_impulse"][m]["impulse_W"]
                           for c in cells]) for m in ("crb", "gm", "classical")}
    measured_n = n_meas @ normal
    # Where the measured normal impulse lies between the GM (0) and CRB (1) ones.
    position = (measured_n - iota_n["gm"]) / (iota_n["crb"] - iota_n["gm"])
    summary["impulse"] = {
        "measured_over_calculated": {m: _mean_std(measured_n / iota_n[m]) for m in iota_n},
        "gm_to_crb_position": _mean_std(position),
        "in_polyhedron_fraction": float(np.mean(
            [r["predictions"]["measured_impulse_in_polyhedron"] for r in records])),
        "in_polyhedron_gm_fraction": float(np.mean(
            [r["predictions"]["measured_impulse_in_polyhedron_gm"] for r in records])),
    }
    summary["state_spread"] = {
        "q_std": float(np.mean([np.mean(c["std_q"]) for c in cells])),
        "v_std": float(np.mean([np.mean(c["std_v"]) for c in cells])),
        "paper": PAPER_STATE_STD} if benchmark.repetitions > 1 else None
    summary["contact"] = {
        "duration": _mean_std([r["contact"]["duration"] for r in records]),
        "detection_delay": _mean_std([r["contact"]["detection_delay"] for r in records]),
        "restitution": _mean_std([r["post_impact"]["restitution"] for r in records]),
        "max_velocity_ratio": float(max(r["max_velocity_ratio"] for r in records)),
        "condition_number_M": {c.name: next(
            cell["predictions"]["condition_number_M"] for cell in cells
            if cell["configuration"] == c.name) for c in benchmark.configurations},
    }
    table = PAPER_TABLE_I
    summary["paper"] = {
        "table_i": table,
        "stated_reduction_percent": PAPER_REDUCTION_PERCENT,
        "table_i_reduction_percent": _reduction(
            float(np.mean([table["classical"][c] for c in table["classical"]])),
            float(np.mean([table["crb"][c] for c in table["crb"]]))),
    }
    return summary


def RunSweep(benchmark, num_jobs=None, progress=True):
    """Runs the benchmark; returns the results dictionary (results.json)."""
    jobs = MakeImpactJobs(benchmark)
    start = time.perf_counter()
    records = RunImpacts(jobs, num_jobs=num_jobs, progress=progress)
    wall_time = time.perf_counter() - start
    cells = Aggregate(benchmark, records)
    return {
        "benchmark": dataclasses.asdict(benchmark),
        "extremum_rule": EXTREMUM_RULE,
        "summary": SummarizeSweep(benchmark, cells, records),
        "cells": cells,
        "impacts": records,
        "run": {"jobs": process_count(num_jobs, len(jobs)), "num_impacts": len(records),
                "wall_time": wall_time},
    }


TABLE_MODELS = (("crb", "CRB (21)"), ("classical", "classical (6), normal part of ι_c"),
                ("gm", "GM (23)"))


def _cell_error(cell, model, source="calculated_impulse"):
    return cell["predictions"][source][model]["average_error"]


def _paper_value(model, configuration, velocity):
    row = PAPER_TABLE_I[model].get(configuration)
    for v, value in zip(PAPER_VELOCITIES, row or []):
        if math.isclose(v, velocity):
            return value
    return None


def _table_i(cells):
    configurations = list(dict.fromkeys(c["configuration"] for c in cells))
    velocities = list(dict.fromkeys(c["normal_velocity"] for c in cells))
    lines = ["| model | config | " + " | ".join(f"{v:.2f} m/s" for v in velocities) + " |",
             "|---|---|" + "---|" * len(velocities)]
    for model, label in TABLE_MODELS:
        for name in configurations:
            row = []
            for v in velocities:
                cell = next(c for c in cells
                            if c["configuration"] == name and c["normal_velocity"] == v)
                paper = _paper_value(model, name, v)
                row.append(f"{_cell_error(cell, model):.4f}" +
                           (f" ({paper:.4f})" if paper is not None else ""))
            lines.append(f"| {label} | ({name}) | " + " | ".join(row) + " |")
    return lines


def _honesty(summary):
    normal = summary.get("normal") or summary["all"]
    table = normal["mean_average_error"]
    best = normal["best_model"]
    names = {"crb": "CRB", "classical": "classical", "gm": "GM"}
    impulse = summary["impulse"]
    position = impulse["gm_to_crb_position"]["mean"]
    impulse_model = "gm" if abs(position) < abs(position - 1.0) else "crb"
    commanded = normal["commanded_change_mean_average_error"]
    text = [
        f"By Table I's metric the simulation supports **{names[best]}**: its mean average "
        f"error over the normal set is {table[best]:.4f} rad/s (CRB {table['crb']:.4f}, "
        f"classical {table['classical']:.4f}, GM {table['gm']:.4f}); CRB changes the "
        f"classical error by {-normal['crb_reduction_over_classical_percent']:+.1f} % "
        f"(paper: -{PAPER_REDUCTION_PERCENT} %). Keeping the tangential part of ι_c (the "
        f"whole eq. 5, which the paper drops) gives the classical prediction "
        f"{table['classical_full']:.4f} rad/s, "
        f"{'lower' if table['classical_full'] < table[best] else 'higher'} than "
        f"{names[best]}'s.",
        f"The impulse tells {'the same' if impulse_model == best else 'another'} story: "
        f"the measured normal impulse is "
        f"{impulse['measured_over_calculated']['gm']['mean']:.2f} x the GM impulse and "
        f"{impulse['measured_over_calculated']['crb']['mean']:.2f} x the CRB one "
        f"(position {position:.2f} on a scale GM = 0, CRB = 1), so during the contact the "
        f"simulated arm behaves "
        + ("like a composite rigid body. " if impulse_model == "crb" else
           "like the GM model, not like a composite rigid body, consistent with Drake's "
           "joints being rigid but driven by finite PD gains (their torques clamped at "
           "the effort limits): the links move relative to each other during the "
           "contact. ")
        + f"{100 * impulse['in_polyhedron_fraction']:.0f} % of the measured impulses lie "
        f"in the W_crb impulse polyhedron, {100 * impulse['in_polyhedron_gm_fraction']:.0f} "
        "% in the W_gm one.",
        "The measured dq° window also contains the controller's switch from approach to "
        f"retract: the change of the desired joint velocity over the window matches dq° "
        f"with a mean average error of {commanded:.4f} rad/s, "
        + ("lower than any of the three models: the simulated PD tracks the retract "
           "command within the 20 ms window, so dq° here measures the kinematic "
           "controller more than the impact."
           if commanded < table[best] else
           f"higher than {names[best]}'s, so the impact, not the command, dominates dq°.")
        + " Measured against that command instead of dq°, the errors are " + ", ".join(
            f"{names[m]} {normal['model_errors_against_command'][m]:.4f}" for m in MODELS)
        + " rad/s.",
        "Other differences from the paper: the simulated Panda has no joint elasticity, "
        "friction or sensor noise; its contact is a compliant point (Hunt-Crossley) "
        "rather than the real plate; detection is at "
        f"{1e3 * summary['contact']['detection_delay']['mean']:+.1f} ms from the first "
        "contact sample (paper: 3-5 ms after the impact); cond(M) is "
        + ", ".join(f"{v:.0f}" for v in summary["contact"]["condition_number_M"].values())
        + " (paper, eq. 9: 2944, 3159, 3991). The simulator was not tuned toward any model.",
    ]
    return " ".join(text)


def FormatTable(results):
    """table.md: Table I's layout with the paper's figures beside ours."""
    summary, cells, b = results["summary"], results["cells"], results["benchmark"]
    run = results["run"]
    normal = [c for c in cells if c["set"] == "normal"]
    tangential = [c for c in cells if c["set"] == "tangential"]
    lines = [
        "# The jump paper's benchmark in simulation (Table I)", "",
        f"{run['num_impacts']} impacts: {len(b['configurations'])} configurations x "
        f"{len(b['normal_velocities'])} normal velocities + "
        f"{len(b['tangential']['tangential_velocities'])} tangential velocities, "
        f"{b['repetitions']} repetitions each, seed {b['seed']}; wall time "
        f"{run['wall_time']:.1f} s on {run['jobs']} processes. Base scenario "
        f"`{Path(b['scenario']).name}`.", "",
        f"Measured dq°: {results['extremum_rule']}, with before = "
        f"{1e3 * b['measurement']['window_before']:g} ms, after = "
        f"{1e3 * b['measurement']['window_after']:g} ms. Each cell compares the predictions "
        "at the mean pre-impact state (q°, q̇° at the last sample before contact, mean of the "
        "repetitions) with the mean measured dq° (Sec. V). Impulses: eq. 12 with "
        f"c_r = {b['prediction']['restitution']:g}; the classical prediction (6) uses only "
        "the normal component of ι_c (5), as the paper's Sec. VI does.", "",
    ]
    if normal:
        lines += ["## Table I: average prediction error (26), rad/s: simulation (paper)", ""]
        lines += _table_i(normal)
        s = summary["normal"]
        lines += [
            "",
            "Mean over the cells: " + ", ".join(
                f"{label} {s['mean_average_error'][m]:.4f}" for m, label in TABLE_MODELS)
            + f"; classical with the full ι_c {s['mean_average_error']['classical_full']:.4f}.",
            "",
            f"**Error reduction of CRB over classical: "
            f"{s['crb_reduction_over_classical_percent']:.2f} %** (normal set; all cells "
            f"incl. tangential: {summary['all']['crb_reduction_over_classical_percent']:.2f} %)."
            f" Paper: {PAPER_REDUCTION_PERCENT} % stated; "
            f"{summary['paper']['table_i_reduction_percent']:.2f} % from its Table I cells.",
            ""]
    if tangential:
        t = b["tangential"]
        lines += [
            f"## Tangential set: configuration ({t['configuration']}), v_n = "
            f"{t['normal_velocity']:g} m/s, average error (26), rad/s", "",
            "| v_y ref [m/s] | v_t⁻ sim [m/s] | CRB | classical | GM | classical, full ι_c |",
            "|---|---|---|---|---|---|"]
        for c in tangential:
            lines.append(
                f"| {c['tangential_velocity']:.2f} | {c['mean_tangential_speed']:.3f} | "
                + " | ".join(f"{_cell_error(c, m):.4f}"
                             for m in ("crb", "classical", "gm", "classical_full")) + " |")
        s = summary["tangential"]
        lines += ["", "Mean: " + ", ".join(
            f"{label} {s['mean_average_error'][m]:.4f}" for m, label in TABLE_MODELS)
            + f"; CRB reduction over classical {s['crb_reduction_over_classical_percent']:.2f}"
            " % (the paper plots this set in Fig. 4, right, without a table).", ""]
    lines += ["## Variants (mean over cells, rad/s)", "",
              "| set | error of | CRB | classical | GM | classical, full ι_c |",
              "|---|---|---|---|---|---|"]
    for kind in ("normal", "tangential"):
        if kind not in summary:
            continue
        s = summary[kind]
        lines.append(f"| {kind} | mean state, calculated ι | " + " | ".join(
            f"{s['mean_average_error'][m]:.4f}" for m in MODELS + ("classical_full",)) + " |")
        lines.append(f"| {kind} | mean state, measured ι° (Fig. 5) | " + " | ".join(
            f"{s['mean_average_error_measured_impulse'][m]:.4f}" for m in MODELS)
            + " | (= classical) |")
        lines.append(f"| {kind} | per impact, calculated ι | " + " | ".join(
            f"{s['mean_per_impact_average_error'][m]:.4f}"
            for m in MODELS + ("classical_full",)) + " |")
        lines.append(f"| {kind} | commanded change (diagnostic) | "
                     f"{s['commanded_change_mean_average_error']:.4f} | | | |")
    imp, contact, spread = summary["impulse"], summary["contact"], summary["state_spread"]
    lines += [
        "", "With the measured impulse ι° the classical prediction uses the whole ι°.", "",
        "## Impulse, contact and state", "",
        "- measured / calculated normal impulse: " + ", ".join(
            f"{m} {imp['measured_over_calculated'][m]['mean']:.2f} ± "
            f"{imp['measured_over_calculated'][m]['std']:.2f}" for m in ("crb", "gm", "classical"))
        + f"; position between GM (0) and CRB (1): {imp['gm_to_crb_position']['mean']:.2f}",
        f"- measured impulse inside the impulse polyhedron (W_crb, wall friction, c_r "
        f"{b['prediction']['polyhedron_restitution']}, {b['prediction']['num_generators']} "
        f"generators, {b['prediction']['approximation']}): "
        f"{100 * imp['in_polyhedron_fraction']:.1f} % of the impacts (with W_gm: "
        f"{100 * imp['in_polyhedron_gm_fraction']:.1f} %)",
        f"- contact duration {1e3 * contact['duration']['mean']:.1f} ± "
        f"{1e3 * contact['duration']['std']:.1f} ms (paper: about 15 ms); detection at "
        f"{1e3 * contact['detection_delay']['mean']:+.1f} ms from the first contact sample",
        f"- simulated c_r = post / pre normal velocity at the contact's end: "
        f"{contact['restitution']['mean']:.2f} ± {contact['restitution']['std']:.2f} "
        "(includes the retract command)",
        f"- max |q̇_i| / limit_i over all runs: {contact['max_velocity_ratio']:.2f}",
        "- cond(M) at the mean pre-impact state: " + ", ".join(
            f"({k}) {v:.0f}" for k, v in contact["condition_number_M"].items())
        + " (paper: 2944, 3159, 3991)",
    ]
    if spread:
        lines.append(f"- spread of the pre-impact state across repetitions (mean over joints "
                     f"of the std): q {spread['q_std']:.6f} rad, q̇ {spread['v_std']:.4f} "
                     f"rad/s (paper: {spread['paper']['q']} rad, {spread['paper']['v']} rad/s)")
    lines += ["", "## Honesty", "", _honesty(summary), ""]
    return "\n".join(lines)
