"""Each arm's impact posture in the dual-arm scene, before any run: its palm
moved along its approach to the expected box face, its orientation held at
the start's (the approach's orientation task), reached by minimal-norm
Gauss-Newton steps from the start (the posture task pulls toward it), and
the model limits there (form_limits.py, as the summary's feasible_speed
block at the pre-impact posture). `impact-drake calibrate` takes its
calibration speeds from them."""

import dataclasses

import numpy as np

from impact_drake.dual_arm.summary import ArmFeasibleSpeedLimits
from impact_drake.errors import ImpactDrakeError
from impact_drake.impact.linalg import unit_vector
from impact_drake.robot import CalcFramePoseAndJacobian, orientation_error_W

#: The IK's tolerance on the palm's pose error (m, rad) and its most steps.
POSE_TOLERANCE, MAX_STEPS = 1e-10, 50


class ImpactPostureError(ImpactDrakeError):
    """An arm whose palm the IK could not bring to its box face."""


@dataclasses.dataclass(frozen=True)
class ArmImpactPosture:
    """One arm's impact posture: q (the controller plant's 14 joints, the
    other arm at the start), the arm's own 7, its contact point and box
    normal (out of the box toward the palm), and the model limits there."""
    name: str
    q: np.ndarray
    q_arm: np.ndarray
    contact_point_W: np.ndarray
    normal_W: np.ndarray
    limits: object  # form_limits.FeasibleSpeedLimits


def ArmImpactPostures(scenario, model, parameters, calibrated: dict | None = None) -> list:
    """The ArmImpactPosture of each arm of `model` (the
    DualArmControllerModel of `scenario`), with polyhedron `parameters`; the
    limits include the calibrated form's on `calibrated` (arm name ->
    CalibratedSet) when given."""
    plant = model.plant
    context = plant.CreateDefaultContext()
    q0 = np.concatenate([np.asarray(scenario.initial_q, float) for _ in model.arms])
    center = np.asarray(scenario.expected_box_center, float)
    postures = []
    for arm in model.arms:
        idx = arm.velocity_indices
        plant.SetPositions(context, q0)
        X0 = arm.palm_frame.CalcPoseInWorld(context)
        normal = -unit_vector(X0.rotation().matrix()[:, 2], "palm normal")
        face = center + 0.5 * scenario.expected_box_width * normal
        target = X0.translation() - (normal @ (X0.translation() - face)) * normal
        q = q0.copy()
        for _ in range(MAX_STEPS):
            plant.SetPositions(context, q)
            X, J = CalcFramePoseAndJacobian(plant, context, arm.palm_frame)
            error = np.concatenate([orientation_error_W(X0.rotation(), X.rotation()),
                                    target - X.translation()])
            if np.abs(error).max() < POSE_TOLERANCE:
                break
            q[idx] += np.linalg.lstsq(J[:, idx], error, rcond=None)[0]
        else:
            raise ImpactPostureError(f"the {arm.name} palm's IK did not reach its box face "
                                     f"in {MAX_STEPS} steps (error {np.abs(error).max():.2g})")
        kinematics = arm.impact_model.Calc(q, np.zeros(len(q)))
        limits = ArmFeasibleSpeedLimits(arm, q, kinematics, normal, parameters,
                                        scenario.dual_arm.impulsive_torque_bounds,
                                        (calibrated or {}).get(arm.name))
        postures.append(ArmImpactPosture(arm.name, q, q[idx].copy(),
                                         kinematics.contact_point_W, normal, limits))
    return postures
