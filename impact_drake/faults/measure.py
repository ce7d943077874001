"""One impact of the campaign: simulated with its fault, its figures read from
`summary.Summarize` (impact_report.AnalyzeImpact), checked for violations
(the worker of RunCampaign)."""

import dataclasses

import numpy as np

from impact_drake.batch import Vector, vector
from impact_drake.faults.jobs import FaultJob, FaultRun, JobScenario
from impact_drake.faults.records import FaultImpactRecord
from impact_drake.single_arm.simulation import RunSimulation
from impact_drake.single_arm.summary import Summarize
from impact_drake.verdict import SafetyVerdict

#: The normal-velocity slack (m/s) above which the aware constraints were not met.
SLACK_TOLERANCE = 1e-6


def _vector(values) -> Vector | None:
    return None if values is None else vector(values)


def _all_finite(*values) -> bool:
    return all(np.all(np.isfinite(np.asarray(v, float))) for v in values if v is not None)


def violations(summary, verdict, finite: bool) -> tuple[str, ...]:
    """The violation kinds (records.VIOLATIONS) of one run's RunSummary and
    its verdict.SafetyVerdict (None without an impact)."""
    if not finite:
        return ("nan",)
    found = []
    if summary.contact_velocity_at_impact is None or verdict is None:
        found.append("no_impact")
    else:
        broken = {b.quantity for b in verdict.broken}
        if "impulsive_torque" in broken:
            found.append("impulsive_torque")
        if "post_impact_velocity" in broken:
            found.append("joint_velocity")
        if not summary.impulse_inside_polyhedron:
            found.append("impulse_outside_polyhedron")
    if summary.qp_failures:
        found.append("qp_failure")
    return tuple(found)


def RunFaultJob(job: FaultJob) -> FaultImpactRecord:
    """Simulates one job and measures its impact."""

    scenario = JobScenario(job)
    result = RunSimulation(scenario, duration=job.duration, progress=False)
    summary = Summarize(result)
    config = scenario.controller
    bounds = tuple(float(b) for b in config.impulsive_torque_bounds)
    torque = summary.measured_impulsive_torque
    verdict = None if summary.verdict is None else SafetyVerdict.FromJson(summary.verdict)
    torque_ratio, velocity_ratio = (
        (None, None) if verdict is None else
        (tuple(map(float, verdict.ratios[q])) for q in ("impulsive_torque",
                                                         "post_impact_velocity")))
    figures = [summary.contact_velocity_at_impact, summary.impact_impulse_W,
               summary.measured_impulsive_torque, summary.max_abs_post_impact_joint_velocity]
    finite = _all_finite(result.q, result.v, result.q_desired, result.v_desired, *figures)
    wall_error = scenario.faults.wall_shift - config.expected_wall_offset
    slack = summary.normal_velocity_slack
    precondition = bool(config.impact_aware and wall_error < config.aware_distance
                        and slack is not None and slack <= SLACK_TOLERANCE)
    compression = summary.compression_impulse_W
    predicted = summary.predicted_normal_impulse
    calibration = summary.calibration
    run = {f.name: getattr(job, f.name) for f in dataclasses.fields(FaultRun)}
    return FaultImpactRecord(
        **run, precondition_holds=precondition,
        violations=violations(summary, verdict, finite),
        wall_error=float(wall_error), aware_distance=float(config.aware_distance),
        normal_velocity_slack=slack, impact_detected=bool(summary.impact_detected),
        contact_start_time=summary.contact_start_time,
        detection_time=summary.impact_time,
        contact_velocity=summary.contact_velocity_at_impact,
        impulse_W=_vector(summary.impact_impulse_W),
        compression_normal_impulse=(None if compression is None else
                                    float(np.asarray(summary.wall_normal_W) @ compression)),
        predicted_normal_impulse_crb=None if predicted is None else predicted["crb"],
        impulse_inside_polyhedron=summary.impulse_inside_polyhedron,
        peak_contact_force=summary.peak_contact_force,
        impulsive_torque=_vector(torque), impulsive_torque_bounds=bounds,
        torque_ratio=torque_ratio,
        torque_margin=max(torque_ratio) - 1.0 if torque_ratio else None,
        post_impact_velocity_ratio=velocity_ratio,
        velocity_margin=max(velocity_ratio) - 1.0 if velocity_ratio else None,
        qp_failures=int(summary.qp_failures or 0),
        calibration_inside=None if calibration is None else bool(calibration["inside"]),
        calibration_mismatch=None if calibration is None else calibration["mismatch"])
