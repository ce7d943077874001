"""The calibration impacts: each one run of the scenario's own closed loop,
the loop that will use the calibration: its start posture, its reference
velocity, its impact-aware QP, Franka's rate limiter, its detector and
post-impact switch (Remark 5.1), with the robust form's rows and the approach
speed held to the calibration speed (controller.max_approach_speed, the row
that also holds the calibrated form to its set's max_speed), judged by the
run's one verdict (single_arm.summary).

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
docs/testbed.md section 11).
"""

import dataclasses

import numpy as np

from impact_drake.errors import ImpactDrakeError
from impact_drake.scenario import MAX_DURATION, ImpactAwareQpConfig, Scenario
from impact_drake.single_arm.simulation import RunSimulation
from impact_drake.single_arm.summary import Summarize

#: The slowest calibration speed, as a fraction of the calibration ceiling.
SPEED_FRACTION_LOW = 0.5
#: How far above its calibration speed an impact may meet the wall (the QP
#: holds the commanded speed at the next tick; the joint PD follows it with a
#: lag) before a warning says that the loop did not hold it.
SPEED_TOLERANCE = 0.1
#: The form of the QP's aware rows during a calibration impact.
CALIBRATION_LOOP_FORM = "robust"
#: The model-limit forms whose lower limit is the calibration ceiling.
CEILING_FORMS = ("robust", "predicted")
#: Time (s) to reach the aware zone at the scenario's reference velocity, at
#: most, and the time run after the detection (the summary's post-impact
#: window, 20 ms, with margin).
APPROACH_TIME, SETTLE_TIME = 1.0, 0.15


class CalibrationRunError(ImpactDrakeError):
    """A calibration impact that could not be run, was not measured (not the
    impact-aware QP, no detected impact) or broke a bound; the message says
    which."""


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


def ApproachScenario(base: Scenario, controller: ImpactAwareQpConfig,
                     speed: float) -> Scenario:
    """`base` under `controller`, long enough to cross the aware zone at
    approach `speed`."""
    crossing = (controller.aware_distance + abs(controller.expected_wall_offset)) / speed
    duration = min(max(base.duration, APPROACH_TIME + crossing), MAX_DURATION)
    return dataclasses.replace(base, controller=controller, duration=duration)


def CalibrationLoopScenario(base: Scenario, speed: float) -> Scenario:
    """`base` with the robust form's rows and the approach speed held to
    `speed` (ApproachScenario)."""
    config = base.controller
    if not (isinstance(config, ImpactAwareQpConfig) and config.impact_aware):
        raise CalibrationRunError("the calibrated form needs the impact-aware QP: the "
                                  "scenario's controller is not one")
    return ApproachScenario(base, dataclasses.replace(
        config, form=CALIBRATION_LOOP_FORM, robust=None, calibrated_set=None,
        max_approach_speed=float(speed)), speed)


def RunApproach(scenario: Scenario, speed: float) -> tuple[CalibrationImpact, object]:
    """(the CalibrationImpact, the RunSummary) of one run of `scenario`,
    whose approach is meant to meet the wall at `speed`, until SETTLE_TIME
    after the detection."""

    summary = Summarize(RunSimulation(scenario, progress=False,
                                      stop_after_detection=SETTLE_TIME))
    if summary.impact_impulse_W is None or summary.contact_velocity_at_impact is None:
        raise CalibrationRunError(f"the approach at {speed:.4g} m/s met no detected contact "
                                  f"in {scenario.duration:.3g} s")
    return CalibrationImpact(
        commanded_speed=float(speed), contact_speed=summary.contact_velocity_at_impact,
        impulse_W=summary.impact_impulse_W, impulse_duration=summary.impact_impulse_duration,
        compression_impulse_W=summary.compression_impulse_W, verdict=summary.verdict), summary


def RunCalibrationImpact(base: Scenario, speed: float) -> CalibrationImpact:
    """One calibration impact of `base` at the approach speed `speed`;
    CalibrationRunError when it broke a bound (RequireSafe)."""
    impact, _ = RunApproach(CalibrationLoopScenario(base, speed), speed)
    return RequireSafe(impact)


def RequireSafe(impact: CalibrationImpact, who: str = "") -> CalibrationImpact:
    """`impact`, or CalibrationRunError when it broke a bound (calibrating is
    then no longer safe: the calibration stops there); `who` names the
    palm."""
    if not impact.verdict["safe"]:
        worst = impact.verdict["tightest"]
        raise CalibrationRunError(
            f"the calibration impact{who} at {impact.commanded_speed:.4g} m/s (met at "
            f"{impact.contact_speed:.4g} m/s) broke {len(impact.verdict['broken'])} bound(s), "
            f"worst joint {worst['joint']} {worst['quantity']} at {worst['ratio']:.2f}x: "
            "calibration stopped, nothing written")
    return impact


def speed_warnings(impacts: list, met: str = "the wall", label: str = "") -> list:
    """A warning per calibration impact that met `met` more than
    SPEED_TOLERANCE above its calibration speed (the loop did not hold it),
    each prefixed by `label`."""
    return [f"{label}calibration impact {i + 1} met {met} at {impact.contact_speed:.4g} m/s, "
            f"{impact.contact_speed / impact.commanded_speed - 1:.0%} above its calibration "
            f"speed {impact.commanded_speed:.4g} m/s: the loop did not hold it"
            for i, impact in enumerate(impacts)
            if impact.contact_speed > (1.0 + SPEED_TOLERANCE) * impact.commanded_speed]
