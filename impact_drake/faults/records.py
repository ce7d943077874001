"""The campaign's typed records, frozen; results.json is their `output.to_json`
form (field names are its keys, vectors batch.Vector, per joint in joint order)."""

import dataclasses
from typing import Optional

from impact_drake.batch import RunInfo, Vector
from impact_drake.faults.config import Campaign
from impact_drake.faults.jobs import FaultRun

#: The violation kinds, in table order: an impulsive joint torque over its
#: bound (eq. 30), a post-impact |q_dot| over its limit (eq. 29, bounds eq. 37),
#: the impact's impulse outside the impulse polyhedron (eq. 12), a non-finite
#: value in the state, the command or the figures, a QP failure (a tick on
#: the safe fallback), and no impact detected within the run.
VIOLATIONS = ("impulsive_torque", "joint_velocity", "impulse_outside_polyhedron", "nan",
              "qp_failure", "no_impact")


@dataclasses.dataclass(frozen=True)
class FaultImpactRecord(FaultRun):
    """One impact of the campaign. Figures are None when there was no impact.

    `wall_error` is how much nearer the simulated wall is than the controller
    believes (m, faults.wall_shift - controller.expected_wall_offset).
    `precondition_holds`: the robust form's documented precondition, the aware
    margin covers the wall error and the braking: the aware zone starts before
    the simulated wall (wall_error < aware_distance) and the controller met its
    aware constraints without the normal-velocity slack at its last aware tick
    before the detection. False when the aware constraints were never on.
    Ratios are |figure| / bound per joint; margins max ratio - 1 (> 0: over).
    `calibration_inside`: for the calibrated form, whether the measured
    impulse lay inside its set at its contact speed (the summary's
    `calibration` block; False: a mismatch, the next approach falls back to
    the predicted set), `calibration_mismatch` why not; None for other forms
    and without an impact."""
    precondition_holds: bool
    violations: tuple[str, ...]
    wall_error: float
    aware_distance: float
    normal_velocity_slack: Optional[float]
    impact_detected: bool
    contact_start_time: Optional[float]
    detection_time: Optional[float]
    contact_velocity: Optional[float]            # -n.v^- at the pre-impact sample, m/s
    impulse_W: Optional[Vector]                  # over the impact window, N s
    compression_normal_impulse: Optional[float]  # n.impulse to the end of compression
    predicted_normal_impulse_crb: Optional[float]
    impulse_inside_polyhedron: Optional[bool]
    peak_contact_force: float
    impulsive_torque: Optional[Vector]           # J^T a iota / dt, N m
    impulsive_torque_bounds: Vector
    torque_ratio: Optional[Vector]
    torque_margin: Optional[float]
    post_impact_velocity_ratio: Optional[Vector]
    velocity_margin: Optional[float]
    qp_failures: int
    calibration_inside: Optional[bool] = None
    calibration_mismatch: Optional[str] = None


@dataclasses.dataclass(frozen=True)
class FormCount:
    """violations of one fault and form: runs, runs with any violation, runs
    per kind (VIOLATIONS), and the same among the runs whose precondition
    holds; the largest torque and velocity margins; for the calibrated form
    the runs whose impulse was outside its set (`fallbacks`: each sends the
    next approach back to the predicted set), None for the other forms."""
    fault: str
    form: str
    runs: int
    violating_runs: int
    by_kind: dict[str, int]
    precondition_runs: int
    violating_precondition_runs: int
    max_torque_margin: Optional[float]
    max_velocity_margin: Optional[float]
    fallbacks: Optional[int] = None


@dataclasses.dataclass(frozen=True)
class CampaignResults:
    """Everything results.json holds."""
    campaign: Campaign
    violation_kinds: tuple[str, ...]
    counts: tuple[FormCount, ...]
    impacts: tuple[FaultImpactRecord, ...]
    run: RunInfo
