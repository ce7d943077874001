"""The calibrated form's run-time check, kind-neutral: one palm's or tool's
measured whole-contact impulse against its calibrated set at its approach
speed (impact/calibrated_impulses.py), and whether the run is where the set
was taken. A mismatch sends the next approach back to the predicted set and
asks for a new calibration. The single arm's summary
(single_arm/calibration_check.py) and the dual arm's (dual_arm/summary.py)
build their `calibration` blocks here."""

import numpy as np

from impact_drake.scenario import ResolveCalibratedSet

#: How far (rad, any joint) the pre-impact posture may be from the
#: calibration's before the run is not where the set was taken.
POSTURE_TOLERANCE = 0.05

#: The form the next approach falls back to after a mismatch.
FALLBACK_FORM = "predicted"


def drive_and_posture_differences(config, drive_name: str, q_impact: np.ndarray) -> list:
    """How this run differs from where the set `config` (CalibratedSetConfig)
    was taken in the simulated plant's drives (`drive_name`) and the impact
    posture `q_impact` (the arm's 7 joints)."""
    differences = []
    if config.plant_drive_model != drive_name:
        differences.append(f"the plant's drives {drive_name} are not the "
                           f"calibration's {config.plant_drive_model}")
    offset = float(np.abs(np.asarray(q_impact) - np.asarray(config.q_contact)).max())
    if offset > POSTURE_TOLERANCE:
        differences.append(f"the impact posture is {offset:.3f} rad from the calibration's "
                           f"(more than {POSTURE_TOLERANCE:g})")
    return differences


def CalibrationBlock(config, impulse_W, contact_speed: float,
                     differences: list) -> tuple[dict, list]:
    """(the `calibration` block, its warnings by block_warnings) of a measured
    impulse `impulse_W` (N s, world) at approach speed `contact_speed`
    against the set `config` (CalibratedSetConfig), with the run's
    provenance `differences`."""
    calibrated = ResolveCalibratedSet(config)
    mismatch = calibrated.Mismatch(impulse_W, contact_speed)
    block = {"inside": mismatch is None, "mismatch": mismatch,
             "next_approach_form": "calibrated" if mismatch is None else FALLBACK_FORM,
             "max_speed": calibrated.max_speed,
             "set_at_contact_speed": calibrated.intervals_at(contact_speed).tolist(),
             "measured_along_axes": (calibrated.axes @ np.asarray(impulse_W)).tolist(),
             "provenance_differences": differences}
    return block, block_warnings(block)


def block_warnings(block: dict, label: str = "") -> list:
    """The warnings of a `calibration` block, each prefixed by `label`: one
    per provenance difference, one for a mismatch."""
    warnings = [f"{label}calibration: this run is not where the set was taken: {d}"
                for d in block["provenance_differences"]]
    if block["mismatch"] is not None:
        warnings.append(f"{label}calibration mismatch: the measured impulse is outside the "
                        f"calibrated set ({block['mismatch']}); the next approach falls back "
                        f"to the {FALLBACK_FORM} set: run `impact-drake calibrate` again")
    return warnings
