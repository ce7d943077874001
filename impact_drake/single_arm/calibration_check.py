"""The single arm's calibrated-form check (the summary's `calibration`
block, calibration_mismatch.py): the measured impulse against the
calibrated set at its approach speed, and whether the run is where the set
was taken (its wall too)."""

import dataclasses

import numpy as np

from impact_drake.calibration_mismatch import CalibrationBlock, drive_and_posture_differences
from impact_drake.scenario import ResolvePlantDrive


def provenance_differences(config, scenario, q_impact: np.ndarray) -> list:
    """How this run differs from where the set `config` (CalibratedSetConfig)
    was taken: the wall, the simulated plant's drives, the impact posture."""
    differences = []
    if dataclasses.asdict(config.wall) != dataclasses.asdict(scenario.wall):
        differences.append(f"the wall {dataclasses.asdict(scenario.wall)} is not the "
                           f"calibration's {dataclasses.asdict(config.wall)}")
    return differences + drive_and_posture_differences(
        config, ResolvePlantDrive(scenario).name, q_impact)


def CalibrationCheck(scenario, report) -> tuple[dict | None, list]:
    """(the summary's `calibration` block, its warnings) for a run of the
    calibrated form with an impact report."""
    config = scenario.controller.calibrated_set
    return CalibrationBlock(config, report.impact_impulse_W, report.contact_velocity,
                            provenance_differences(config, scenario, report.kinematics.q))
