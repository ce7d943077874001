"""After the impacts (Remark 5.1): the two-palm grasp's plan, in stages
from the detection:

1. squeeze: each palm presses the box with `squeeze_force` (N), as a known
   palm contact force in the whole-body QP's eq. 1 (its torques push the palm
   into the box), corrected by an admittance on the palm's target along its
   normal n (out of the box),

       d/dt offset = admittance_gain (squeeze_force - f_n),

   f_n the measured wrist force along n; the target moves into the box by
   `offset`;
2. lift: `hold_time` after detection both palms rise by `lift_height` at
   `lift_speed` (the speed ramps over RAMP_TIME);
3. swing: both palms turn by `swing_yaw` (rad, + to the robot's left) about
   the vertical through `swing_axis_xy` (the waist yaw's axis) over
   `swing_time`, on a cosine profile, their orientations with them;
4. release: the squeeze ramps off and the palms open along their normals
   by `release_opening` at `release_speed`, dropping the box;
5. return: the palms go back to where they started (the initial posture's)
   over `return_time` on a cosine profile, turning back as they go.

A swing_yaw of 0 skips stages 3-5 (the palms keep holding the box).
"""

import dataclasses

import numpy as np
from pydrake.math import RotationMatrix

from impact_drake.humanoid.grab import RAMP_TIME, cosine_profile, ramp_profile

UP = np.array([0.0, 0.0, 1.0])
#: After the lift and after the swing, the palms hold still this long (s).
SETTLE_TIME = 0.1


@dataclasses.dataclass
class GraspConfig:
    """The grasp after detection (see the module docstring); squeeze_force 0
    leaves the palms following the plan, pushing nothing."""
    squeeze_force: float = 25.0     # N per palm
    admittance_gain: float = 0.001  # (m/s) / N, the dual-arm kind's
    hold_time: float = 0.2          # s from detection to the lift
    lift_speed: float = 0.1         # m/s
    lift_height: float = 0.10       # m
    swing_yaw: float = 0.0          # rad, + left
    swing_time: float = 1.0         # s
    release_opening: float = 0.06   # m per palm
    release_speed: float = 0.2      # m/s
    return_time: float = 1.0        # s


def stage_times(plan: GraspConfig) -> dict:
    """When each stage starts, s after detection."""
    lift_end = plan.hold_time + (plan.lift_height / plan.lift_speed + 0.5 * RAMP_TIME
                                 if plan.lift_height > 0 else 0.0)
    swing = lift_end + SETTLE_TIME
    release = swing + plan.swing_time + SETTLE_TIME
    back = release + plan.release_opening / plan.release_speed + 0.5 * RAMP_TIME + SETTLE_TIME
    return {"lift": plan.hold_time, "swing": swing, "release": release, "return": back}


def cycle_time(plan: GraspConfig) -> float:
    """From one detection to the palms' return to their start, settled (s):
    the grasp's stages, the return and SETTLE_TIME (with a swing)."""
    return stage_times(plan)["return"] + plan.return_time + SETTLE_TIME


@dataclasses.dataclass(frozen=True)
class PalmTarget:
    """One palm's targets at one tick (world): position, velocity,
    acceleration, the rotation R_z(psi) of its orientation target from the
    detection's, its normal n (out of the box) and the box's expected force
    on it."""
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    rotation: RotationMatrix
    normal: np.ndarray
    force: np.ndarray


#: The return's velocity and acceleration targets are central differences
#: of its position over this step (s).
DIFFERENCE_STEP = 1e-4


def GraspTarget(plan: GraspConfig, since_detection: float, hold_position: np.ndarray,
                normal: np.ndarray, offset: float, swing_axis_xy: np.ndarray,
                start_position: np.ndarray) -> PalmTarget:
    """One palm's PalmTarget at `since_detection` s after detection: held at
    `hold_position` moved `offset` into the box along -`normal` (its normal
    at detection), then lifted, swung, opened and returned to
    `start_position` per the plan; the force ramps to squeeze_force n over
    RAMP_TIME and off at the release."""
    times = stage_times(plan)
    if plan.swing_yaw != 0.0 and since_detection > times["return"]:
        def at(t):
            return _return_position(plan, t - times["return"], GraspTarget(
                plan, times["return"], hold_position, normal, offset, swing_axis_xy,
                start_position).position, start_position, swing_axis_xy)
        h = DIFFERENCE_STEP
        (p_minus, _), (p, psi), (p_plus, _) = at(since_detection - h), at(since_detection), \
            at(since_detection + h)
        rotation = RotationMatrix.MakeZRotation(psi)
        return PalmTarget(position=p, velocity=(p_plus - p_minus) / (2 * h),
                          acceleration=(p_plus - 2 * p + p_minus) / h ** 2, rotation=rotation,
                          normal=rotation.matrix() @ normal, force=np.zeros(3))
    s, s_dot, s_ddot = ramp_profile(since_detection - times["lift"], plan.lift_speed,
                                    plan.lift_height)
    psi, psi_dot, psi_ddot = ((0.0, 0.0, 0.0) if plan.swing_yaw == 0.0 else
                              cosine_profile(since_detection - times["swing"], plan.swing_time,
                                             plan.swing_yaw))
    released = plan.swing_yaw != 0.0 and since_detection >= times["release"]
    o, o_dot, o_ddot = ((0.0, 0.0, 0.0) if not released else ramp_profile(
        since_detection - times["release"], plan.release_speed, plan.release_opening))
    ramp_on = min(since_detection / RAMP_TIME, 1.0)
    ramp_off = (1.0 if not released else
                max(1.0 - (since_detection - times["release"]) / RAMP_TIME, 0.0))
    rotation = RotationMatrix.MakeZRotation(psi)
    R = rotation.matrix()
    n = R @ normal
    axis = np.array([*swing_axis_xy, 0.0])
    r = R @ (hold_position + s * UP - axis - offset * normal)  # from the axis, swung
    w, w_dot = psi_dot * UP, psi_ddot * UP
    return PalmTarget(
        position=axis + r + o * n,
        velocity=s_dot * UP + np.cross(w, r) + o_dot * n,
        acceleration=(s_ddot * UP + np.cross(w_dot, r) + np.cross(w, np.cross(w, r))
                      + o_ddot * n),
        rotation=rotation, normal=n,
        force=plan.squeeze_force * ramp_on * ramp_off * n)


def _return_position(plan: GraspConfig, tau: float, released: np.ndarray,
                     start: np.ndarray, axis_xy: np.ndarray) -> tuple:
    """(position, psi) of the return `tau` s after it began, from the palm's
    target `released` at the swing's yaw to `start` at yaw 0: turning back
    about the axis while blending the unturned points."""
    x = 0.5 * (1.0 - np.cos(np.pi * np.clip(tau / plan.return_time, 0.0, 1.0)))
    axis = np.array([*axis_xy, 0.0])
    unturned = RotationMatrix.MakeZRotation(-plan.swing_yaw).matrix() @ (released - axis)
    psi = plan.swing_yaw * (1.0 - x)
    return (axis + RotationMatrix.MakeZRotation(psi).matrix()
            @ ((1.0 - x) * unturned + x * (start - axis)), psi)


def SwingAxisXy(nominal, context) -> np.ndarray:
    """The swing's vertical axis (world xy): the waist yaw joint's, with the
    nominal plant at the state in `context`."""
    return nominal.GetJointByName("waist_yaw_joint").frame_on_parent().CalcPoseInWorld(
        context).translation()[:2]


def swung_point(plan: GraspConfig, point: np.ndarray, axis_xy: np.ndarray) -> np.ndarray:
    """Where the plan carries a point held at `point` by the release: lifted
    by lift_height and turned by swing_yaw about the axis."""
    axis = np.array([*axis_xy, 0.0])
    return axis + RotationMatrix.MakeZRotation(plan.swing_yaw).matrix() @ (
        point + plan.lift_height * UP - axis)


def admittance_rate(plan: GraspConfig, measured_force: np.ndarray, target: PalmTarget) -> float:
    """d/dt offset of the module docstring's admittance (m/s); 0 without a
    squeeze and once the release has begun."""
    if plan.squeeze_force == 0.0 or not target.force.any():
        return 0.0
    return plan.admittance_gain * (float(np.linalg.norm(target.force))
                                   - float(target.normal @ measured_force))
