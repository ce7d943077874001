"""The single-arm run's summary (`<scenario>.summary.json`): Summarize."""

from __future__ import annotations

import dataclasses
import typing

import numpy as np

from impact_drake.analysis import first_impact_interval
from impact_drake.single_arm.calibration_check import CalibrationCheck
from impact_drake.diagram_parts import CommandLimiterActivity
from impact_drake.single_arm.feasible_speed_block import (
    FeasibleSpeedBlock, lambda_cancellation_warnings)
from impact_drake.impact.metrics import condition_number
from impact_drake.single_arm.impact_report import AnalyzeImpact, ImpactReport
from impact_drake.output import to_json
from impact_drake.single_arm.run_warnings import RunWarnings
from impact_drake.scenario import controller_form, ReferenceControllerConfig
from impact_drake.single_arm.simulation_result import SimulationResult
from impact_drake.systems.impact_detector import ImpactDetector
from impact_drake.verdict import JudgeBounds, JudgePolyhedron, impact_bounds


Vector = typing.Optional[typing.List[float]]


@dataclasses.dataclass(frozen=True)
class RunSummary:
    """One single-arm run's figures, SI units; `<scenario>.summary.json` is
    its to_json() (output.to_json: the keys are these fields, in this order;
    docs/output.md says what each is). Impact fields are None without an
    impact, controller fields None where they do not apply."""
    sim_duration: float
    wall_time: float
    real_time_factor: float
    impact_detected: bool
    impact_time: typing.Optional[float]
    peak_contact_force: float
    impulse_W: typing.List[float]
    impact_duration: float
    contact_start_time: typing.Optional[float]
    joint_velocity_limits: typing.List[float]
    max_abs_joint_velocity: typing.List[float]
    plant_drive_model: str
    reflected_inertia: typing.List[float]
    controller_model: str
    wall_normal_W: typing.List[float]
    force_rule_time: typing.Optional[float]
    torque_rule_time: typing.Optional[float]
    detection_rule: typing.Optional[str]
    detector_contact_time: typing.Optional[float]
    torque_rule_time_in_contact: typing.Optional[float]
    controller: str
    reference_velocity: typing.Optional[float]
    robust: typing.Optional[bool]
    form: typing.Optional[str]
    predicted_impulsive_torque_bound: Vector
    impulsive_torque_bounds: Vector
    qp_failures: typing.Optional[int]
    controller_step_ms_median: typing.Optional[float]
    controller_step_ms_p99: typing.Optional[float]
    normal_velocity_slack: typing.Optional[float]
    warnings: typing.List[str]
    contact_velocity_at_impact: typing.Optional[float]
    impact_window_impulse_W: Vector
    impact_window_duration: typing.Optional[float]
    impact_impulse_W: Vector
    impact_impulse_duration: typing.Optional[float]
    impulse_inside_polyhedron: typing.Optional[bool]
    predicted_dq_crb: Vector
    measured_dq: Vector
    max_abs_post_impact_joint_velocity: Vector
    measured_impulsive_torque: Vector
    cond_M_controller: typing.Optional[float]
    predicted_dq_gm: Vector
    predicted_normal_impulse: typing.Optional[typing.Dict[str, float]]
    compression_end_time: typing.Optional[float]
    compression_impulse_W: Vector
    measured_dq_compression: Vector
    feasible_speed: typing.Optional[dict]
    command_limiter: typing.Optional[dict]
    verdict: typing.Optional[dict]
    polyhedron_verdict: typing.Optional[dict]
    calibration: typing.Optional[dict]

    def to_json(self) -> dict:
        return to_json(self)


def _controller_fields(result):
    """Summary keys that depend on the controller (None where not applicable)."""
    config = result.scenario.controller
    fields = {"controller": "reference", "reference_velocity": None, "robust": None,
              "form": None,
              "predicted_impulsive_torque_bound": None, "impulsive_torque_bounds": None,
              "qp_failures": None, "controller_step_ms_median": None,
              "controller_step_ms_p99": None, "normal_velocity_slack": None}
    if isinstance(config, ReferenceControllerConfig):
        fields["reference_velocity"] = config.approach_speed
        return fields
    controller = result.built.controller
    stats = controller.GetStatistics(controller.GetMyContextFromRoot(result.root_context))
    fields.update({
        "controller": "impact_aware_qp" if config.impact_aware else "impact_unaware_qp",
        "reference_velocity": config.reference_velocity,
        # The unaware QP has no aware rows, so no form.
        "robust": controller_form(config) == "robust" if config.impact_aware else None,
        "form": controller_form(config) if config.impact_aware else None,
        "predicted_impulsive_torque_bound":
            _list(stats.last_aware.impulsive_torque_bound) if stats.last_aware else None,
        "impulsive_torque_bounds": list(config.impulsive_torque_bounds),
        "qp_failures": stats.failures,
        "controller_step_ms_median": float(np.median(result.controller_step_ms)),
        "controller_step_ms_p99": float(np.percentile(result.controller_step_ms, 99)),
        "normal_velocity_slack":
            stats.last_aware.normal_velocity_slack if stats.last_aware else None})
    return fields


def _list(array):
    return None if array is None else np.asarray(array, float).tolist()


def _impact_fields(result, report, interval) -> dict:
    """The summary's keys of the run's impact (ImpactReport `report`, None
    without an impact; `interval` the first contact's), its feasible-speed
    block and the command limiter's activity."""
    return {
        "contact_velocity_at_impact": report.contact_velocity if report else None,
        "impact_window_impulse_W": _list(report.window_impulse_W) if report else None,
        "impact_window_duration": min(report.impact_duration, interval.duration)
        if report else None,
        "impact_impulse_W": _list(report.impact_impulse_W) if report else None,
        "impact_impulse_duration": report.impact_impulse_duration if report else None,
        "impulse_inside_polyhedron": report.inside_polyhedron if report else None,
        "predicted_dq_crb": _list(report.predictions.dq_crb[report.actuated])
        if report and report.predictions else None,
        "measured_dq": _list(report.measured_dq) if report else None,
        "max_abs_post_impact_joint_velocity":
            _list(report.max_abs_post_impact_joint_velocity) if report else None,
        "measured_impulsive_torque": _list(report.measured_impulsive_torque) if report else None,
        "cond_M_controller": condition_number(report.kinematics.M) if report else None,
        "predicted_dq_gm": _list(report.predictions.dq_gm[report.actuated])
        if report and report.predictions else None,
        "predicted_normal_impulse": {
            name: float(report.normal_W @ getattr(report.predictions, f"impulse_{name}"))
            for name in ("crb", "gm", "classical")} if report and report.predictions else None,
        "compression_end_time": report.compression_end if report else None,
        "compression_impulse_W": _list(report.compression_impulse_W) if report else None,
        "measured_dq_compression": _list(report.measured_dq_compression) if report else None,
        "feasible_speed": FeasibleSpeedBlock(result, report),
        "command_limiter": CommandLimiterActivity(result.built.rate_limiter,
                                                  result.root_context),
    }


def Summarize(result: SimulationResult, report: ImpactReport | None = None,
              warnings: typing.Iterable[str] = ()) -> RunSummary:
    """The RunSummary of `result` (`<scenario>.summary.json` is its to_json()).

    `report` is the run's ImpactReport (computed when None). Impact keys are
    None when there was no impact. `warnings` lists the scenario's warnings
    (scenario.ScenarioWarnings), to which a run with some failed QP ticks adds
    one; the key is always present, empty when there are none.
    """
    report = AnalyzeImpact(result) if report is None else report
    interval = first_impact_interval(result.times, result.contact_force_W)
    scene = result.built.scene
    plant, robot = scene.plant, scene.robot
    v_limits = plant.GetVelocitiesFromArray(robot, plant.GetVelocityUpperLimits())
    summary = {
        "sim_duration": result.sim_duration,
        "wall_time": result.wall_time,
        "real_time_factor": result.sim_duration / result.wall_time,
        "impact_detected": result.impact_detected,
        "impact_time": result.impact_time,
        "peak_contact_force": float(np.linalg.norm(result.contact_force_W, axis=0).max()),
        "impulse_W": interval.impulse_W.tolist() if interval else [0.0, 0.0, 0.0],
        "impact_duration": interval.duration if interval else 0.0,
        "contact_start_time": interval.start if interval else None,
        "joint_velocity_limits": v_limits.tolist(),
        "max_abs_joint_velocity": np.abs(result.v).max(axis=1).tolist(),
        "plant_drive_model": scene.drive_model,
        "reflected_inertia": scene.reflected_inertia.tolist(),
        "controller_model": scene.controller_model.name,
        "wall_normal_W": scene.wall_normal_W.tolist(),
    }
    rule_times = ImpactDetector.RuleTimes(result.impact_state[:, -1])
    summary.update({"force_rule_time": rule_times["force"],
                    "torque_rule_time": rule_times["torque"],
                    "detection_rule": rule_times["detection_rule"],
                    # the detector's first tick with ||f|| > 1 N, and the torque
                    # rule's first firing at or after it (a firing at the QP's
                    # start-up, from rest, is not a detection of this contact)
                    "detector_contact_time": rule_times["contact"],
                    "torque_rule_time_in_contact": rule_times["torque_in_contact"]})
    summary.update(_controller_fields(result))
    summary["warnings"] = list(warnings)
    if summary["qp_failures"]:
        summary["warnings"].append(
            f"{summary['qp_failures']} QP ticks failed and got the safe fallback")
    summary.update(_impact_fields(result, report, interval))
    # A reference-controller run is held to the QP paper's bounds (impact_bounds).
    verdict = JudgeBounds(
        report.measured_impulsive_torque,
        impact_bounds(result.scenario).impulsive_torque_bounds,
        report.max_abs_post_impact_joint_velocity, v_limits) if report else None
    polyhedron = (JudgePolyhedron(report.snapshot.polyhedron, report.impact_impulse_W)
                  if report and report.snapshot and report.snapshot.polyhedron else None)
    summary["verdict"] = verdict.to_json() if verdict else None
    summary["polyhedron_verdict"] = polyhedron.to_json() if polyhedron else None
    calibration, calibration_warnings = (
        CalibrationCheck(result.scenario, report)
        if report and summary["form"] == "calibrated" else (None, []))
    summary["calibration"] = calibration
    summary = RunSummary(**summary)
    summary.warnings.extend(RunWarnings(result, summary))
    summary.warnings.extend(calibration_warnings)
    if summary.form == "lambda":
        stats = result.built.controller.GetStatistics(
            result.built.controller.GetMyContextFromRoot(result.root_context))
        summary.warnings.extend(lambda_cancellation_warnings(
            stats.last_aware.chosen_impulse if stats.last_aware else None, report,
            scene.wall_normal_W, result.built.polyhedron_parameters.peak_force_per_impulse,
            result.scenario.controller.impulsive_torque_bounds))
    return summary
