"""One impact of the benchmark: simulated (`RunSimulation`), measured and
compared with the jump paper's predictions (the worker of the sweep).

Sign conventions are those of impact/: the wall normal n points toward the
robot, an approaching tool tip has n . v^- < 0.
"""

import dataclasses

import numpy as np

from impact_drake.analysis import measured_velocity_jump
from impact_drake.batch import LoadJobScenario, MakeJobDiagram, RunOnJobDiagram, vector
from impact_drake.impact.impulses import normal_component
from impact_drake.impact.metrics import (
    absolute_prediction_error, average_prediction_error, condition_number)
from impact_drake.impact.polyhedron import ImpulsePolyhedron
from impact_drake.impact.predictions import predict_classical, predict_jumps
from impact_drake.single_arm.impact_report import FindPreImpactState
from impact_drake.sweep.config import BenchmarkError, PredictionConfig
from impact_drake.sweep.jobs import ImpactJob
from impact_drake.sweep.records import (
    CommandedChange, Contact, ImpactRecord, ImpactWindow, ImpulsePrediction, MeasuredJump,
    PostImpact, PreImpact, Prediction, Predictions, Reference)
from impact_drake.impact.polyhedron_parameters import INVERSE_INERTIAS
from impact_drake.impact_point import CalcInverseInertia
from impact_drake.scenario import Scenario
from impact_drake.single_arm.simulation_result import SimulationResult
from impact_drake.single_arm.simulation import RunSimulation

EXTREMUM_RULE = (
    "per joint i, dq°_i = v_i(t*) - v_i(t0): t0 is the first sample of the window "
    "[t_d - before, t_d + after] around the detection time t_d, and t* the window sample "
    "with the largest |v_i(t) - v_i(t0)| (analysis.measured_velocity_jump)")

POLYHEDRON_TOLERANCE = 1e-6
"""`ImpulsePolyhedron.contains` tolerance (relative) of the sweep's checks."""


def InsideBenchmarkPolyhedron(W: np.ndarray, normal: np.ndarray, v_minus: np.ndarray,
                              impulse: np.ndarray, friction: float,
                              prediction: PredictionConfig) -> bool:
    """Whether `impulse` lies in the impulse polyhedron (QP paper eq. 12) of
    inverse inertia W at v^-, with the benchmark's polyhedron parameters and
    the wall's friction."""
    return ImpulsePolyhedron.build(
        W, normal, v_minus, friction, restitution=tuple(prediction.polyhedron_restitution),
        num_generators=prediction.num_generators, approximation=prediction.approximation,
    ).contains(impulse, tol=POLYHEDRON_TOLERANCE)


def EvaluatePredictions(kinematics, normal: np.ndarray, dq_measured: np.ndarray,
                        measured_impulse: np.ndarray, friction: float,
                        prediction: PredictionConfig) -> Predictions:
    """The three predictions at one pre-impact state against a measured dq°.

    Calculated impulses (eq. 12 with W_crb / W_gm; eq. 5 for classical, whose
    Table I variant keeps only its normal component, Sec. VI) and the
    measured impulse (Sec. VI-A) each give dq (eqs. 6, 21, 23), the absolute
    error (eq. 25) and the average error (eq. 26). Also: whether the measured
    impulse lies in the impulse polyhedron built with W_crb (and, for
    comparison, with W_gm) at this state.
    """
    k = kinematics
    W_crb = CalcInverseInertia(k, "crb")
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

    def errors(dq: np.ndarray) -> dict:
        return dict(dq=vector(dq),
                    absolute_error=vector(absolute_prediction_error(dq, dq_measured)),
                    average_error=average_prediction_error(dq, dq_measured))

    def inside(W: np.ndarray) -> bool:
        return InsideBenchmarkPolyhedron(W, normal, v_minus, measured_impulse, friction,
                                         prediction)

    return Predictions(
        calculated_impulse={m: ImpulsePrediction(**errors(dq), impulse_W=vector(impulse))
                            for m, (dq, impulse) in calculated.items()},
        measured_impulse={m: Prediction(**errors(dq)) for m, dq in with_measured.items()},
        measured_impulse_in_polyhedron=inside(W_crb),
        measured_impulse_in_polyhedron_gm=inside(calc.W_gm),
        n_W_n={"crb": float(normal @ W_crb @ normal), "gm": float(normal @ calc.W_gm @ normal)},
        condition_number_M=condition_number(k.M),
        condition_number_JJt=float(np.linalg.cond(k.J @ k.J.T)))


def JobScenario(job: ImpactJob) -> Scenario:
    """The base scenario with the job's initial_q, approach speed and
    approach direction: what a Diagram built for this impact alone would have."""
    base = LoadJobScenario(job.scenario, job.scenario_overrides)
    return dataclasses.replace(
        base, initial_q=list(job.initial_q),
        controller=dataclasses.replace(base.controller, approach_speed=job.approach_speed,
                                       approach_direction_W=list(job.approach_direction_W)))


def SimulateImpact(job: ImpactJob, reuse_diagram: bool = True) -> SimulationResult:
    """The simulated run of one impact: on this process's one Diagram of the
    job's scenario (batch.MakeJobDiagram), reset to a new default context and
    given the job's approach (the reference controller's parameter) and
    initial state; with `reuse_diagram` False, on a Diagram built for it alone
    (RunSimulation), which gives the same run."""
    scenario = JobScenario(job)
    stop = job.measurement.record_after_detection
    if not reuse_diagram:
        return RunSimulation(scenario, duration=job.duration, progress=False,
                             initial_v=np.asarray(job.initial_v), stop_after_detection=stop)

    def approach(built, context):
        controller = built.controller
        controller.SetApproach(controller.GetMyMutableContextFromRoot(context),
                               job.initial_q, job.approach_direction_W, job.approach_speed)

    built = MakeJobDiagram(job.scenario, job.scenario_overrides, job.initial_q)
    return RunOnJobDiagram(built, scenario, job.duration, initial_v=np.asarray(job.initial_v),
                           stop_after_detection=stop, configure=approach)


def RunImpact(job: ImpactJob) -> ImpactRecord:
    """Simulates one impact and measures it (the worker of RunSweep)."""
    return MeasureImpact(job, SimulateImpact(job))


def MeasureImpact(job: ImpactJob, result: SimulationResult) -> ImpactRecord:
    """The ImpactRecord of job's simulated run `result` (SimulateImpact)."""
    scenario, m = result.scenario, job.measurement
    where = (f"impact {job.index} (configuration '{job.configuration}', v_n "
             f"{job.normal_velocity} m/s, v_t {job.tangential_velocity} m/s)")
    state = FindPreImpactState(result, threshold=m.contact_force_threshold)
    if state is None:
        raise BenchmarkError(f"{where}: no impact within {job.duration:.3f} s; is the tool "
                             "tip above the plate?")
    if state.in_contact_at_first_sample:
        raise BenchmarkError(f"{where}: in contact from the first sample")
    times, interval, pre = result.times, state.interval, state.sample
    if interval.end >= times[-1] and \
            np.linalg.norm(result.contact_force_W[:, -1]) > m.contact_force_threshold:
        raise BenchmarkError(f"{where}: the contact lasts beyond the recording, "
                             f"{m.record_after_detection} s after the detection; raise "
                             "'measurement.record_after_detection'")
    end = int(np.searchsorted(times, interval.end))
    dq_measured, v_window = measured_velocity_jump(
        times, result.v, result.impact_time, before=m.window_before, after=m.window_after)
    # Diagnostic, not a model of the paper: the change of the controller's
    # desired joint velocity over the window (approach -> retract command).
    last = int(np.searchsorted(times, result.impact_time + m.window_after + 1e-12)) - 1
    commanded_change = result.v_desired[:, last] - v_window
    n, kinematics, v_minus = state.normal_W, state.kinematics, state.v_minus_W
    v_n_minus = float(n @ v_minus)
    v_n_plus = float(n @ result.tool_kinematics_at(end)[1])
    plant = result.built.plant
    v_limits = plant.GetVelocitiesFromArray(result.built.robot, plant.GetVelocityUpperLimits())
    friction = scenario.wall.friction
    return ImpactRecord(
        index=job.index, set=job.set, configuration=job.configuration,
        repetition=job.repetition,
        reference=Reference(job.normal_velocity, job.tangential_velocity),
        initial_q=tuple(job.initial_q), initial_v=tuple(job.initial_v), duration=job.duration,
        contact=Contact(start=interval.start, end=interval.end, duration=interval.duration,
                        impulse_W=vector(interval.impulse_W), peak_force=interval.peak_force,
                        detection_time=result.impact_time,
                        detection_delay=result.impact_time - interval.start),
        pre_impact=PreImpact(time=state.time, q=vector(result.q[:, pre]),
                             v=vector(result.v[:, pre]), contact_velocity_W=vector(v_minus),
                             normal_velocity=v_n_minus,
                             tangential_speed=float(np.linalg.norm(v_minus - v_n_minus * n))),
        post_impact=PostImpact(normal_velocity=v_n_plus, restitution=v_n_plus / -v_n_minus),
        measured=MeasuredJump(dq=vector(dq_measured), window_start_v=vector(v_window)),
        commanded_change=CommandedChange(
            dq=vector(commanded_change),
            average_error=average_prediction_error(commanded_change, dq_measured)),
        max_velocity_ratio=float(np.max(np.abs(result.v) / v_limits[:, None])),
        predictions=EvaluatePredictions(kinematics, n, dq_measured, interval.impulse_W,
                                        friction, job.prediction),
        impact_window=ImpactWindow(
            impulse_W=vector(state.impact_impulse_W),
            inside_polyhedron={w: InsideBenchmarkPolyhedron(
                CalcInverseInertia(kinematics, w), n, v_minus, state.impact_impulse_W,
                friction, job.prediction) for w in INVERSE_INERTIAS}))
