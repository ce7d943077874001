"""The calibration impacts: each one approach of the scenario's own closed loop
(its impact-aware QP, Franka's rate limiter, its detector and post-impact
switch, Remark 5.1) from a posture backed off from the impact posture, at a
commanded contact speed, judged by the run's one verdict (single_arm.summary).

What a calibration impact reads is what a real Panda has: the contact force
sensor integrated over the whole force transient (the summary's
`impact_impulse_W`, the impulse the verdict judges), the contact speed from
the joint encoders on the controller's own model (`contact_velocity_at_impact`)
and the compression impulse up to the end of the approach
(`compression_impulse_W`). Never the simulated plant's model.

The calibration speeds (`calibration_speeds`), a rule stated before any
measurement: count speeds evenly spaced over [SPEED_FRACTION_LOW, 1] x the
calibration ceiling, the lower of the robust and predicted forms' model
limits at the impact posture (form_limits). The robust form's limit holds
eqs. 29-30 at every vertex of the polyhedron; the predicted one is not trusted
alone (Experiment 1's predicted form broke joint 6 at 1.49x its bound,
docs/testbed.md section 11). During a calibration impact the QP holds the
robust form's rows, so that its own promise covers the approach too.
"""

import dataclasses

import numpy as np

from impact_drake.errors import ImpactDrakeError
from impact_drake.feasible_speed.safe_speed import APPROACH_TIME_FACTOR, SETTLE_TIME, approach_gap
from impact_drake.postures import ImpactPostureSolver
from impact_drake.scenario import ImpactAwareQpConfig, Scenario

#: The slowest calibration speed, as a fraction of the calibration ceiling.
SPEED_FRACTION_LOW = 0.5
#: The form of the QP's aware rows during a calibration impact.
CALIBRATION_LOOP_FORM = "robust"
#: The model-limit forms whose lower limit is the calibration ceiling.
CEILING_FORMS = ("robust", "predicted")


class CalibrationRunError(ImpactDrakeError):
    """A calibration impact that could not be run or measured (no backed-off
    start posture, no detected impact); the message says which."""


@dataclasses.dataclass(frozen=True)
class CalibrationImpact:
    """One calibration impact's measured figures (SI units): the commanded
    and the measured contact speed, the whole-contact impulse and its
    duration, the compression impulse, and the run's verdict (to_json)."""
    commanded_speed: float
    contact_speed: float
    impulse_W: list
    impulse_duration: float
    compression_impulse_W: list
    verdict: dict


def calibration_speeds(ceiling: float, count: int) -> np.ndarray:
    """The count commanded speeds of the module docstring's rule, slowest
    first (the ceiling alone for one impact)."""
    if count == 1:
        return np.array([float(ceiling)])
    return np.linspace(SPEED_FRACTION_LOW * ceiling, ceiling, count)


def CalibrationLoopScenario(base: Scenario, q_start: np.ndarray, speed: float,
                            duration: float) -> Scenario:
    """`base` from q_start with its QP commanding the contact `speed`
    (reference_velocity) under the robust form's rows."""
    config = base.controller
    if not (isinstance(config, ImpactAwareQpConfig) and config.impact_aware):
        raise CalibrationRunError("the calibrated form needs the impact-aware QP: the "
                                  "scenario's controller is not one")
    controller = dataclasses.replace(config, form=CALIBRATION_LOOP_FORM, robust=None,
                                     calibrated_set=None, reference_velocity=float(speed))
    return dataclasses.replace(base, initial_q=list(map(float, q_start)),
                               controller=controller, duration=float(duration))


def RunCalibrationImpact(base: Scenario, scene, q_contact: np.ndarray,
                         speed: float) -> CalibrationImpact:
    """One calibration impact at commanded `speed` toward the impact posture
    q_contact of `base` (its Scene `scene`), started far enough back for the
    QP's velocity task to reach the speed (safe_speed.approach_gap)."""
    from impact_drake.single_arm.simulation import RunSimulation
    from impact_drake.single_arm.summary import Summarize

    solver = ImpactPostureSolver(scene.controller_model)
    n = scene.wall_normal_W
    X_WT, _ = solver.ToolPose(q_contact)
    gap, approach_time = approach_gap(speed, base, "closed_loop")
    q_start = solver.Solve(q_contact, X_WT.translation() + gap * n,
                           X_WT.rotation().inverse() @ (-n), -n, X_WT.rotation())
    if q_start is None:
        raise CalibrationRunError(f"no start posture {gap:.4f} m back from the impact posture "
                                  f"for the calibration speed {speed:.4g} m/s")
    scenario = CalibrationLoopScenario(base, q_start, speed,
                                       APPROACH_TIME_FACTOR * approach_time + SETTLE_TIME)
    summary = Summarize(RunSimulation(scenario, progress=False))
    if summary.impact_impulse_W is None or summary.contact_velocity_at_impact is None:
        raise CalibrationRunError(f"the calibration impact at {speed:.4g} m/s met no "
                                  "detected contact")
    return CalibrationImpact(
        commanded_speed=float(speed), contact_speed=summary.contact_velocity_at_impact,
        impulse_W=summary.impact_impulse_W, impulse_duration=summary.impact_impulse_duration,
        compression_impulse_W=summary.compression_impulse_W, verdict=summary.verdict)
