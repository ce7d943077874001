"""The calibrated form's run-time check (the summary's `calibration` block):
the measured impulse against the calibrated set at its approach speed
(impact/calibrated_impulses.py), and whether the run is where the set was
taken. A mismatch sends the next approach back to the predicted set and asks
for a new calibration."""

import dataclasses

import numpy as np

from impact_drake.scenario import ResolveCalibratedSet, ResolvePlantDrive

#: How far (rad, any joint) the pre-impact posture may be from the
#: calibration's before the run is not where the set was taken.
POSTURE_TOLERANCE = 0.05

#: The form the next approach falls back to after a mismatch.
FALLBACK_FORM = "predicted"


def provenance_differences(config, scenario, q_impact: np.ndarray) -> list:
    """How this run differs from where the set `config` (CalibratedSetConfig)
    was taken: the wall, the simulated plant's drives, the impact posture."""
    differences = []
    if dataclasses.asdict(config.wall) != dataclasses.asdict(scenario.wall):
        differences.append(f"the wall {dataclasses.asdict(scenario.wall)} is not the "
                           f"calibration's {dataclasses.asdict(config.wall)}")
    drive = ResolvePlantDrive(scenario)
    if config.plant_drive_model != drive.name:
        differences.append(f"the plant's drives {drive.name} are not the "
                           f"calibration's {config.plant_drive_model}")
    offset = float(np.abs(np.asarray(q_impact) - np.asarray(config.q_contact)).max())
    if offset > POSTURE_TOLERANCE:
        differences.append(f"the impact posture is {offset:.3f} rad from the calibration's "
                           f"(more than {POSTURE_TOLERANCE:g})")
    return differences


def CalibrationCheck(scenario, report) -> tuple[dict | None, list]:
    """(the summary's `calibration` block, its warnings) for a run of the
    calibrated form with an impact report; (None, []) otherwise."""
    config = scenario.controller.calibrated_set
    calibrated = ResolveCalibratedSet(config)
    mismatch = calibrated.Mismatch(report.impact_impulse_W, report.contact_velocity)
    differences = provenance_differences(config, scenario, report.kinematics.q)
    warnings = [f"calibration: this run is not where the set was taken: {d}"
                for d in differences]
    if mismatch is not None:
        warnings.append(f"calibration mismatch: the measured impulse is outside the calibrated "
                        f"set ({mismatch}); the next approach falls back to the "
                        f"{FALLBACK_FORM} set: run `impact-drake calibrate` again")
    block = {"inside": mismatch is None, "mismatch": mismatch,
             "next_approach_form": "calibrated" if mismatch is None else FALLBACK_FORM,
             "max_speed": calibrated.max_speed,
             "set_at_contact_speed": calibrated.intervals_at(report.contact_velocity).tolist(),
             "measured_along_axes": (calibrated.axes @ report.impact_impulse_W).tolist(),
             "provenance_differences": differences}
    return block, warnings
