"""The dual-arm run's summary (issue 13's JSON contract) from its logs."""

import dataclasses
import typing

import numpy as np

from impact_drake.analysis import first_impact_interval, impact_transient, impact_window_impulse
from impact_drake.calibration_mismatch import (
    CalibrationBlock, block_warnings, drive_and_posture_differences)
from impact_drake.dual_arm.scenario import ArmCalibratedSets
from impact_drake.scenario import ResolveCalibratedSet
from impact_drake.verdict import (
    JudgeBounds, JudgePolyhedron, SafetyVerdict, broken_bound_warnings)
from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.inverse_inertia import rigid_body_inverse_inertia
from impact_drake.impact.polyhedron import ImpulsePolyhedron
from impact_drake.form_limits import CalcFeasibleSpeedLimits
from impact_drake.impact_point import CalcInverseInertia, CalcPolyhedronSnapshot
from impact_drake.output import to_json
from impact_drake.robot import CalcFramePoseAndJacobian, joint_velocity_limits

#: The window after the contact interval in which post-impact joint velocities
#: are checked against their limits (the jump paper's 20 ms jump window).
POST_IMPACT_WINDOW = 0.02
#: The window before contact in which "no slow-down" is checked.
PRE_IMPACT_WINDOW = 0.05
#: A box counts as held when it is at least this high above its start...
LIFT_REQUIRED = 0.10
#: ...and both palms still push on it with more than this (N).
HOLD_FORCE = 1.0


#: Where each quantity's bound comes from, for the warnings.
BOUND_SOURCES = {"impulsive_torque": "dual_arm.impulsive_torque_bounds",
                 "post_impact_velocity": "the joint's velocity limit"}


def controller_state(result, k):
    """The controller plant's (q, v) (14 each) at plant sample k."""
    (q_l, v_l), (q_r, v_r) = result.arm_state(0), result.arm_state(1)
    return np.concatenate([q_l[:, k], q_r[:, k]]), np.concatenate([v_l[:, k], v_r[:, k]])


def _normal_range(polyhedron, normal):
    """[min, max] of n.iota over the polyhedron's vertices (N s), or None."""
    if polyhedron is None:
        return None
    values = polyhedron.vertices @ normal
    return [float(values.min()), float(values.max())]


def _box_at(result, point_W, k):
    """The box at plant sample k: the velocity of its material point at
    `point_W`, its COM, rotational inertia about the COM (world) and mass."""
    plant, body = result.built.plant, result.built.scene.box_body
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, result.plant_state[:, k])
    X_WB = plant.EvalBodyPoseInWorld(context, body)
    V_WB = plant.EvalBodySpatialVelocityInWorld(context, body)
    R = X_WB.rotation().matrix()
    inertia = R @ body.default_rotational_inertia().CopyToFullMatrix3() @ R.T
    v_point = V_WB.translational() + np.cross(V_WB.rotational(), point_W - X_WB.translation())
    return v_point, X_WB @ body.default_com(), inertia, body.default_mass()


def compression_end(result, i, k_start, normal):
    """The first plant sample from `k_start` at which palm i stops approaching
    the box: n.(v_palm - v_box at the palm point) >= 0 (the end of
    compression); the last sample if it never does."""
    model = result.built.scene.controller_model.arms[i]
    for k in range(k_start, len(result.times)):
        point = model.impact_model.Calc(*controller_state(result, k))
        v_box = _box_at(result, point.contact_point_W, k)[0]
        if normal @ (point.contact_velocity_W - v_box) >= 0.0:
            return k
    return len(result.times) - 1


def TwoBodyPolyhedron(result, kinematics, normal, k):
    """Beyond the paper: the polyhedron of eq. 12 for the impact between the
    palm and the free box, with the two-body inverse inertia W_robot + W_box
    (W_box = 1/m 1 - r^ I^-1 r^ of the box at the contact point, r from the
    box's COM, jump paper eq. 20 for one body) and the relative pre-impact
    velocity v_palm - v_box(contact point), at plant sample k. An analysis
    with the simulated box's inertia: the controller never sees it.
    Returns (polyhedron, relative velocity)."""
    v_box, p_com, inertia, mass = _box_at(result, kinematics.contact_point_W, k)
    r = kinematics.contact_point_W - p_com
    W_box = rigid_body_inverse_inertia(mass, inertia, r)
    parameters = result.built.polyhedron_parameters
    W = CalcInverseInertia(kinematics, parameters.inverse_inertia) + W_box
    v_rel = kinematics.contact_velocity_W - v_box
    return ImpulsePolyhedron.build(W, normal, v_rel, parameters.friction,
                                   parameters.restitution, parameters.num_generators,
                                   parameters.approximation), v_rel


Vector = typing.Optional[typing.List[float]]


@dataclasses.dataclass(frozen=True, kw_only=True)
class ContactSummary:
    """One hand's entry of the dual-arm summary's `contacts` (SI units, world
    frame); every impact field None when the hand made no contact. The JSON
    keys are these fields, in this order (docs/experiment2.md)."""
    name: str
    contact_velocity_at_impact: typing.Optional[float] = None
    contact_velocity_W: Vector = None
    impact_time: typing.Optional[float] = None
    impulse_W: Vector = None
    impulse_inside_polyhedron: typing.Optional[bool] = None
    polyhedron_vertices_W: typing.Optional[typing.List[typing.List[float]]] = None
    measured_impulsive_torque: Vector = None
    impulsive_torque_bounds: typing.List[float]
    max_abs_post_impact_joint_velocity: Vector = None
    joint_velocity_limits: typing.List[float]
    feasible_speed: typing.Optional[dict] = None
    compression_end_time: typing.Optional[float] = None
    compression_impulse_W: Vector = None
    compression_impulse_inside_polyhedron: typing.Optional[bool] = None
    compression_impulse_inside_two_body_polyhedron: typing.Optional[bool] = None
    relative_contact_velocity_at_impact: Vector = None
    relative_approach_speed_at_impact: typing.Optional[float] = None
    impulse_inside_two_body_polyhedron: typing.Optional[bool] = None
    normal_impulse: typing.Optional[float] = None
    normal_impulse_range_one_body: Vector = None
    normal_impulse_range_two_body: Vector = None
    approach_speed_at_impact: typing.Optional[float] = None
    min_approach_speed_before_impact: typing.Optional[float] = None
    detection_time: typing.Optional[float] = None
    impact_duration: typing.Optional[float] = None
    impact_window_impulse_W: Vector = None
    impact_window_duration: typing.Optional[float] = None
    verdict: typing.Optional[dict] = None
    polyhedron_verdict: typing.Optional[dict] = None
    peak_contact_force: typing.Optional[float] = None
    # The calibrated form's check of this palm's impulse against its arm's
    # set (calibration_mismatch.CalibrationBlock); None for another form.
    calibration: typing.Optional[dict] = None


@dataclasses.dataclass(frozen=True)
class DualArmSummary:
    """The dual-arm run's figures (`<scenario>.summary.json` is its to_json(),
    the keys these fields in this order)."""
    scenario: str
    sim_duration: float
    wall_time: float
    real_time_factor: float
    impact_aware: bool
    reference_velocity: float
    arrival_offset: float
    contacts: typing.List[ContactSummary]
    impact_time_difference: typing.Optional[float]
    box_mass: float
    box_lift_height: float
    box_held: bool
    box_max_speed_before_lift: float
    final_squeeze_force: typing.List[float]
    grasp_times: typing.List[float]
    qp_failures: int
    controller_step_ms_median: typing.Optional[float]
    normal_velocity_slack_max: typing.List[float]
    plant_drive_model: str
    form: str
    hypothesis_h2_1: dict
    command_limiters: typing.Optional[typing.List[dict]]
    warnings: typing.List[str]

    def to_json(self) -> dict:
        return to_json(self)


def _contact_polyhedra(result, kinematics, normal, v_minus, parameters, impulse, k0):
    """(the one-body polyhedron at the pre-impact state, the impulse's verdict
    against it, the two-body polyhedron, the relative contact velocity, whether
    the impulse lies inside the two-body one); None where one cannot be built."""
    try:
        one_body = CalcPolyhedronSnapshot(kinematics, normal, v_minus, parameters).polyhedron
        polyhedron_verdict = JudgePolyhedron(one_body, impulse, tol=1e-6)
    except ImpactValueError:  # no impact ahead, a singular J, an unbounded set
        one_body, polyhedron_verdict = None, None
    try:
        two_body, v_rel = TwoBodyPolyhedron(result, kinematics, normal, k0)
        inside_two_body = two_body.contains(impulse, tol=1e-6)
    except ImpactValueError:  # the same, for the two bodies' relative velocity
        two_body, v_rel, inside_two_body = None, None, None
    return one_body, polyhedron_verdict, two_body, v_rel, inside_two_body


def ContactRecord(result, i) -> ContactSummary:
    """One hand's entry of `contacts`; impact keys None without a contact."""
    built, times = result.built, result.times
    model = built.scene.controller_model.arms[i]
    parameters = built.polyhedron_parameters
    normal = built.controller.program.normals_W[i]
    force = result.contact_force_W[i]
    _, v_arm = result.arm_state(i)
    limits = joint_velocity_limits(model.plant)[1][model.velocity_indices]
    record = {"name": model.name, "joint_velocity_limits": limits.tolist(),
              "impulsive_torque_bounds": list(result.scenario.dual_arm.impulsive_torque_bounds)}
    interval = first_impact_interval(times, force)
    if interval is None:
        return ContactSummary(**record)
    k0 = max(int(np.searchsorted(times, interval.start)) - 1, 0)
    kinematics = model.impact_model.Calc(*controller_state(result, k0))
    v_minus = kinematics.contact_velocity_W
    # The impulse of the impact: the whole contact to the end of its force
    # transient (analysis.impact_transient, as impact_report.py for Experiment
    # 1); the grasp's squeeze after it is no part of the impact. The QP
    # paper's dt = impact_duration window stays beside it.
    transient = impact_transient(times, force, interval)
    impulse = transient.impulse_W
    window = impact_window_impulse(times, force, interval, parameters.impact_duration)
    J = kinematics.J[:, model.velocity_indices]
    pre = np.flatnonzero((times >= interval.start - PRE_IMPACT_WINDOW) & (times <= times[k0]))
    speeds = [-normal @ model.impact_model.Calc(*controller_state(result, k)).contact_velocity_W
              for k in pre]
    post = (times >= interval.start) & (times <= interval.start + parameters.impact_duration
                                        + POST_IMPACT_WINDOW)
    detection = result.impact_state[i][1, -1]
    one_body, polyhedron_verdict, two_body, v_rel, inside_two_body = _contact_polyhedra(
        result, kinematics, normal, v_minus, parameters, impulse, k0)
    # The impulse up to the end of compression: for a rigid-body impact it
    # lies on the c_r = 0 plane of the polyhedron whose W is right.
    k_end = compression_end(result, i, k0 + 1, normal)
    compression = np.trapezoid(force[:, k0:k_end + 1], times[k0:k_end + 1], axis=1)
    torque = J.T @ impulse * parameters.peak_force_per_impulse
    post_velocity = np.abs(v_arm[:, post]).max(axis=1)
    verdict = JudgeBounds(torque, record["impulsive_torque_bounds"], post_velocity, limits)
    calibrated_set = ArmCalibratedSets(result.scenario.dual_arm).get(model.name)
    if calibrated_set is not None:
        q_arm = result.arm_state(i)[0][:, k0]
        record["calibration"] = CalibrationBlock(
            calibrated_set, impulse, float(-normal @ v_minus),
            drive_and_posture_differences(calibrated_set, result.built.scene.drive_model,
                                          q_arm))[0]
    record.update({
        "verdict": verdict.to_json(),
        "polyhedron_verdict": None if polyhedron_verdict is None
        else polyhedron_verdict.to_json(),
        "compression_end_time": float(times[k_end]),
        "compression_impulse_W": compression.tolist(),
        "compression_impulse_inside_polyhedron":
            None if one_body is None else one_body.contains(compression, tol=1e-6),
        "compression_impulse_inside_two_body_polyhedron":
            None if two_body is None else two_body.contains(compression, tol=1e-6),
        "relative_contact_velocity_at_impact": None if v_rel is None else v_rel.tolist(),
        "relative_approach_speed_at_impact":
            None if v_rel is None else float(-normal @ v_rel),
        "impulse_inside_two_body_polyhedron": inside_two_body,
        "normal_impulse": float(normal @ impulse),
        "normal_impulse_range_one_body": _normal_range(one_body, normal),
        "normal_impulse_range_two_body": _normal_range(two_body, normal),
        # One meaning in both kinds' summaries: the normal approach speed (m/s,
        # positive); the palm's velocity vector has its own name.
        "contact_velocity_at_impact": float(-normal @ v_minus),
        "contact_velocity_W": v_minus.tolist(),
        "approach_speed_at_impact": float(-normal @ v_minus),
        "min_approach_speed_before_impact": float(min(speeds)) if speeds else None,
        "impact_time": interval.start,
        "detection_time": float(detection) if detection >= 0 else None,
        "impact_duration": transient.duration,
        "impact_window_impulse_W": window.tolist(),
        "impact_window_duration": min(parameters.impact_duration, interval.duration),
        "peak_contact_force": interval.peak_force,
        "impulse_W": impulse.tolist(),
        "impulse_inside_polyhedron": None if polyhedron_verdict is None
        else polyhedron_verdict.inside,
        "polyhedron_vertices_W": None if one_body is None else one_body.vertices.tolist(),
        "measured_impulsive_torque": torque.tolist(),
        "max_abs_post_impact_joint_velocity": post_velocity.tolist(),
        "feasible_speed": ArmFeasibleSpeedLimits(
            model, controller_state(result, k0)[0], kinematics, normal, parameters,
            result.scenario.dual_arm.impulsive_torque_bounds,
            None if calibrated_set is None else ResolveCalibratedSet(calibrated_set)).to_json(),
    })
    return ContactSummary(**record)


def ArmFeasibleSpeedLimits(model, q, kinematics, normal, parameters, torque_bounds,
                           calibrated=None):
    """One arm's model limits (form_limits.py) at its pre-impact posture,
    the palm frame's Jacobian giving the approach's joint velocity; the
    calibrated form's too on its CalibratedSet `calibrated`."""
    context = model.plant.CreateDefaultContext()
    model.plant.SetPositions(context, q)
    _, J6 = CalcFramePoseAndJacobian(model.plant, context, model.palm_frame)
    lo, hi = joint_velocity_limits(model.plant)
    return CalcFeasibleSpeedLimits(kinematics, J6, normal, parameters,
                                   np.asarray(torque_bounds, float),
                                   (lo[model.velocity_indices], hi[model.velocity_indices]),
                                   calibrated=calibrated)


def SummarizeDualArm(result) -> DualArmSummary:
    """The DualArmSummary of `result` (`<scenario>.summary.json` is its to_json())."""
    contacts = [ContactRecord(result, i) for i in range(2)]
    p_box, v_box, _ = result.box_pose_and_velocity()
    lift = float(p_box[2, -1] - p_box[2, 0])
    normals = result.built.controller.program.normals_W
    squeeze = [float(normals[i] @ result.contact_force_W[i][:, -1]) for i in range(2)]
    held = bool(lift >= LIFT_REQUIRED and min(squeeze) > HOLD_FORCE)
    times = [c.impact_time for c in contacts]
    status = result.controller_logs["qp_status"]
    steps = result.controller_step_ms
    return DualArmSummary(**{
        "scenario": "dual_arm",
        "sim_duration": result.sim_duration,
        "wall_time": result.wall_time,
        "real_time_factor": result.sim_duration / result.wall_time,
        "impact_aware": result.scenario.dual_arm.impact_aware,
        "reference_velocity": result.scenario.dual_arm.reference_velocity,
        "arrival_offset": result.scenario.dual_arm.arrival_offset,
        "contacts": contacts,
        "impact_time_difference": (abs(times[0] - times[1])
                                   if None not in times else None),
        "box_mass": result.built.scene.box_mass,
        "box_lift_height": lift,
        "box_held": held,
        "box_max_speed_before_lift": float(np.linalg.norm(v_box, axis=0)[
            result.times < (result.controller_logs["grasp_times"][2, -1]
                            if result.controller_logs["grasp_times"][2, -1] > 0
                            else np.inf)].max()),
        "final_squeeze_force": squeeze,
        "grasp_times": result.controller_logs["grasp_times"][:, -1].tolist(),
        "qp_failures": int(status[1, -1]),
        "controller_step_ms_median": float(np.median(steps)) if steps.size else None,
        "normal_velocity_slack_max": result.controller_logs["normal_velocity_slack"].max(
            axis=1).tolist(),
        "plant_drive_model": result.built.scene.drive_model,
        "form": result.scenario.dual_arm.form,
        "hypothesis_h2_1": hypothesis_h2_1(contacts, result.scenario.dual_arm.reference_velocity),
        "command_limiters": result.command_limiters or None,
        "warnings": [warning for c in contacts if c.verdict is not None
                     for warning in broken_bound_warnings(
                         SafetyVerdict.FromJson(c.verdict), BOUND_SOURCES, f"{c.name} palm: ")]
        + [warning for c in contacts if c.calibration is not None
           for warning in block_warnings(c.calibration, f"{c.name} palm: ")],
    })


#: H-2.1 (QP paper Sec. 6.2) "without marking any stop or slow at contacts":
#: each palm meets the box at no less than this fraction of the reference speed.
H21_SPEED_FRACTION = 0.9


def hypothesis_h2_1(contacts: list, reference_velocity: float) -> dict:
    """H-2.1's status (`contacts` the ContactSummary records): holds when both
    palms made contact at H21_SPEED_FRACTION
    or more of the reference velocity; with each palm's ratio."""
    ratios = [None if c.approach_speed_at_impact is None else
              c.approach_speed_at_impact / reference_velocity for c in contacts]
    return {"holds": all(r is not None and r >= H21_SPEED_FRACTION for r in ratios),
            "approach_speed_ratio": ratios, "required_ratio": H21_SPEED_FRACTION}
