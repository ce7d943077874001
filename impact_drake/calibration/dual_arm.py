"""`impact-drake calibrate` on a dual-arm scenario (Experiment 2): N grabs in
the scenario's own dual-arm closed loop (its start, reference velocity, QP
with both arms' robust rows and each approach held to the calibration speed
by dual_arm.max_approach_speed, synchronisation, rate limiters, detectors and
grasp), each palm's impulse measured from its wrist force sensor over the
whole force transient (the summary's contacts[].impulse_W, which its verdict
judges) and its contact speed from the joint encoders
(contacts[].contact_velocity_at_impact), one set fitted per arm by the
single arm's fit (study.CalibratedSetOf), and the overlay with
`dual_arm.form: calibrated` and `dual_arm.calibrated_sets`.

The speeds follow impacts.py's rule per arm: the calibration ceiling of an
arm is the lower of the robust and predicted model limits at its impact
posture (dual_arm/impact_posture.py, before any run); one grab holds both
palms to one speed, so the speeds are spaced over the lower of the two arms'
ceilings. A grab in which either palm breaks a bound stops the calibration,
and nothing is written."""

import dataclasses
import sys
import tempfile
from pathlib import Path

from impact_drake.calibration.impacts import (
    APPROACH_TIME, CALIBRATION_LOOP_FORM, CEILING_FORMS, SETTLE_TIME, SPEED_FRACTION_LOW,
    CalibrationImpact, CalibrationRunError, RequireSafe, calibration_speeds, speed_warnings)
from impact_drake.calibration.study import (
    RULES, Calibration, CalibratedSetOf, SetReport, overlay_text)
from impact_drake.dual_arm.impact_posture import ArmImpactPostures
from impact_drake.dual_arm.scenario import (
    ARMS, LoadDualArmScenario, ResolveDualArmPolyhedronParameters)
from impact_drake.dual_arm.scene import MakeDualArmControllerModel
from impact_drake.dual_arm.simulation import RunDualArmSimulation
from impact_drake.dual_arm.summary import SummarizeDualArm
from impact_drake.scenario import MAX_DURATION, ResolveCalibratedSet

#: The rules as a dual-arm calibration.json states them.
DUAL_ARM_RULES = {
    **RULES,
    "speeds": f"evenly spaced over [{SPEED_FRACTION_LOW:g}, 1] x the lower of the "
              f"{' and '.join(CEILING_FORMS)} forms' model limits at each arm's impact "
              "posture (its palm at the expected box face), the lower of the two arms: "
              "one speed per grab for both palms",
    "loop": "the scenario's own grab: its start, reference velocity, dual-arm QP (both "
            f"arms' aware rows of the {CALIBRATION_LOOP_FORM} form, "
            "dual_arm.max_approach_speed = the speed), synchronisation, rate limiters, "
            "detectors and grasp",
}


def CalibrationGrabScenario(base, speed: float):
    """`base` (a DualArmScenario) with the robust form's rows on both arms,
    each approach held to `speed`, long enough to cross the aware zone at it."""
    config = base.dual_arm
    if not config.impact_aware:
        raise CalibrationRunError("the calibrated form needs the impact-aware QP: the "
                                  "scenario has dual_arm.impact_aware: false")
    crossing = config.aware_distance / speed
    duration = min(max(base.duration, APPROACH_TIME + crossing + SETTLE_TIME), MAX_DURATION)
    return dataclasses.replace(base, duration=duration, dual_arm=dataclasses.replace(
        config, form=CALIBRATION_LOOP_FORM, calibrated_sets=None,
        max_approach_speed=float(speed)))


def RunCalibrationGrab(base, speed: float) -> list:
    """Each palm's CalibrationImpact (in ARMS order) of one grab of `base` at
    approach `speed`; CalibrationRunError for a palm without a contact or
    with a broken bound (impacts.RequireSafe)."""
    scenario = CalibrationGrabScenario(base, speed)
    summary = SummarizeDualArm(RunDualArmSimulation(scenario, progress=False))
    impacts = []
    for contact in summary.contacts:
        if contact.impulse_W is None:
            raise CalibrationRunError(f"the grab at {speed:.4g} m/s: the {contact.name} palm "
                                      f"met no contact in {scenario.duration:.3g} s")
        impacts.append(RequireSafe(CalibrationImpact(
            commanded_speed=float(speed), contact_speed=contact.contact_velocity_at_impact,
            impulse_W=contact.impulse_W, impulse_duration=contact.impact_duration,
            compression_impulse_W=contact.compression_impulse_W, verdict=contact.verdict),
            f" of the {contact.name} palm"))
    return impacts


def DualArmCalibrationOverlay(scenario_path: str, overrides, configs: dict) -> str:
    """calibration.yaml of a dual-arm scenario: `scenario_path` with the --set
    overrides, `dual_arm.form: calibrated` and each arm's set (`configs`, arm
    -> CalibratedSetConfig; no wall: the box has none); loaded once here."""
    sets = {arm: {key: value for key, value in dataclasses.asdict(config).items()
                  if key != "wall"} for arm, config in configs.items()}
    text = overlay_text(scenario_path, overrides,
                        {"dual_arm": {"form": "calibrated", "calibrated_sets": sets}})
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / "calibration.yaml"
        path.write_text(text)
        LoadDualArmScenario(path)
    return text


def RunDualArmCalibration(scenario_path: str, overrides: tuple, scenario, impacts: int,
                          progress: bool = True) -> Calibration:
    """The calibration of dual-arm `scenario` (loaded from the absolute
    `scenario_path` with `overrides`) from `impacts` grabs."""
    model = MakeDualArmControllerModel(scenario)
    parameters = ResolveDualArmPolyhedronParameters(scenario)
    postures = ArmImpactPostures(scenario, model, parameters)
    ceilings = {p.name: min(p.limits.limits[f].speed for f in CEILING_FORMS) for p in postures}
    ceiling = min(ceilings.values())
    runs = {arm: [] for arm in ARMS}
    for i, speed in enumerate(calibration_speeds(ceiling, impacts)):
        if progress:
            print(f"calibration grab {i + 1}/{impacts} at {speed:.4f} m/s", file=sys.stderr)
        for arm, impact in zip(ARMS, RunCalibrationGrab(scenario, speed)):
            runs[arm].append(impact)
    fitted = {p.name: CalibratedSetOf(runs[p.name], p.normal_W, scenario, p.q_arm,
                                      CALIBRATION_LOOP_FORM) for p in postures}
    configs = {arm: config for arm, (config, _) in fitted.items()}
    overlay = DualArmCalibrationOverlay(scenario_path, overrides, configs)
    calibrated = ArmImpactPostures(scenario, model, parameters, {
        arm: ResolveCalibratedSet(config) for arm, config in configs.items()})
    arms = {}
    for p, at in zip(postures, calibrated):
        limits = at.limits.to_json()["limits"]
        arms[p.name] = {
            "posture": {"q": p.q_arm.tolist(), "contact_point_W": p.contact_point_W.tolist(),
                        "normal_W": p.normal_W.tolist()},
            "ceiling": {"speed": ceilings[p.name],
                        "limits": {f: limits[f] for f in CEILING_FORMS}},
            **SetReport(runs[p.name], p.normal_W, *fitted[p.name]),
            "model_limits": {f: limits[f] for f in (*CEILING_FORMS, "calibrated")}}
    report = {
        "scenario": scenario_path, "overrides": list(overrides), "rules": DUAL_ARM_RULES,
        "plant_drive_model": scenario.plant_drive_model,
        "ceiling": {"speed": ceiling, "arms": ceilings},
        "arms": arms,
        "bounds_broken": sum(arm["bounds_broken"] for arm in arms.values()),
        "warnings": [warning for arm in ARMS for warning in speed_warnings(
            runs[arm], "the box", f"{arm} palm: ")],
    }
    return Calibration(report=report, overlay=overlay)
