"""After the impacts (Remark 5.1): the two-palm grasp's plan. Each palm
squeezes the box with `squeeze_force` (N), as a known palm contact force in
the whole-body QP's eq. 1 (its torques push the palm into the box) corrected
by an admittance on the palm's target along its normal,

    d/dt offset = admittance_gain (squeeze_force - f_n),

f_n the measured wrist force along the palm normal n (out of the box); the
target moves into the box by `offset`. `hold_time` after detection both
palms rise by `lift_height` at `lift_speed` (the speed ramps over RAMP_TIME).
"""

import dataclasses

import numpy as np

from impact_drake.humanoid.grab import RAMP_TIME, ramp_profile

UP = np.array([0.0, 0.0, 1.0])


@dataclasses.dataclass
class GraspConfig:
    """The grasp after detection (see the module docstring); squeeze_force 0
    leaves the palms holding where they were at detection, pushing nothing."""
    squeeze_force: float = 25.0     # N per palm
    admittance_gain: float = 0.001  # (m/s) / N, the dual-arm kind's
    hold_time: float = 0.2          # s from detection to the lift
    lift_speed: float = 0.1         # m/s
    lift_height: float = 0.10       # m


def GraspTargets(plan: GraspConfig, since_detection: float, hold_position: np.ndarray,
                 normal: np.ndarray, offset: float):
    """One palm's (position, velocity, acceleration, expected box force on the
    palm) at `since_detection` s after detection: held at `hold_position`
    moved `offset` into the box along -`normal`, lifted per the plan; the
    force ramps to squeeze_force n over RAMP_TIME."""
    s, s_dot, s_ddot = ramp_profile(since_detection - plan.hold_time, plan.lift_speed,
                                    plan.lift_height)
    force = plan.squeeze_force * min(since_detection / RAMP_TIME, 1.0) * normal
    return (hold_position - offset * normal + s * UP, s_dot * UP, s_ddot * UP, force)


def admittance_rate(plan: GraspConfig, measured_force: np.ndarray, normal: np.ndarray) -> float:
    """d/dt offset of the module docstring's admittance (m/s)."""
    if plan.squeeze_force == 0.0:
        return 0.0
    return plan.admittance_gain * (plan.squeeze_force - float(normal @ measured_force))
