"""The two-palm grab's plan (QP paper Sec. 6.2): both palms move toward the
box's side faces along their contact normals, synchronised and symmetric,
at the 0.25 m/s reference contact velocity, and the 20 N wrist-force rule
that detects the impacts."""

import dataclasses

import numpy as np

#: The reference contact velocity of Experiment 2 (Sec. 6.2) and the HRP-4's
#: detection threshold on its wrist force sensors (Sec. 6.2.1).
APPROACH_SPEED = 0.25
DETECTION_FORCE = 20.0
#: The reference's speed ramps up over this time (s) after `start_time`.
RAMP_TIME = 0.1


@dataclasses.dataclass(frozen=True)
class ApproachReference:
    """Per side a start point and a unit direction (world); the palm
    reference leaves the start at `start_time`, accelerates uniformly to
    `speed` over RAMP_TIME and keeps that speed (through the box face: the
    reference does not slow down for the contact, H-2.1)."""
    start: dict
    direction: dict
    start_time: float
    speed: float = APPROACH_SPEED

    def At(self, t: float, side: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position, velocity, acceleration) of `side`'s palm reference at t."""
        s, s_dot, s_ddot = ramp_profile(t - self.start_time, self.speed)
        u = self.direction[side]
        return self.start[side] + s * u, s_dot * u, s_ddot * u


def ramp_profile(tau: float, speed: float, distance: float = np.inf) -> tuple:
    """(s, s_dot, s_ddot) of a move at `speed` started `tau` ago: uniform
    acceleration over RAMP_TIME, then the speed, stopping at `distance` (a
    velocity step there)."""
    accel = speed / RAMP_TIME
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau <= RAMP_TIME:
        s, s_dot, s_ddot = 0.5 * accel * tau ** 2, accel * tau, accel
    else:
        s, s_dot, s_ddot = 0.5 * speed * RAMP_TIME + speed * (tau - RAMP_TIME), speed, 0.0
    return (distance, 0.0, 0.0) if s >= distance else (s, s_dot, s_ddot)


def cosine_profile(tau: float, duration: float, distance: float) -> tuple:
    """(s, s_dot, s_ddot) of a move of `distance` over `duration` started
    `tau` ago on a cosine profile (at rest at both ends)."""
    x = np.clip(tau / duration, 0.0, 1.0)
    if not 0.0 < tau < duration:
        return distance * x, 0.0, 0.0
    w = np.pi / duration
    return (0.5 * distance * (1 - np.cos(np.pi * x)), 0.5 * distance * w * np.sin(np.pi * x),
            0.5 * distance * w * w * np.cos(np.pi * x))


def Detected(forces: list, threshold: float = DETECTION_FORCE) -> bool:
    """The 20 N rule: some wrist force's magnitude reaches `threshold`."""
    return any(np.linalg.norm(f) >= threshold for f in forces)
