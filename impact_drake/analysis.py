"""Post-processing of logged signals: impact interval, impulse, jump windows.

Plain numpy on sampled arrays (times in seconds, signals as columns), so the
same functions serve the simulation summary, the sweep and the tests.
"""

import dataclasses

import numpy as np

CONTACT_FORCE_THRESHOLD = 1.0
"""Newtons: a sample with ||f|| above this is in contact (filters the
numerical noise of a compliant contact that is just closing or opening)."""


@dataclasses.dataclass(frozen=True)
class ImpactInterval:
    """The first contact interval [start, end] of a force signal, its impulse
    (the force integrated over it with the trapezoidal rule, N s, world) and
    its peak force magnitude (N)."""
    start: float
    end: float
    impulse_W: np.ndarray
    peak_force: float

    @property
    def duration(self) -> float:
        return self.end - self.start


def first_impact_interval(times: np.ndarray, forces: np.ndarray,
                          threshold: float = CONTACT_FORCE_THRESHOLD
                          ) -> ImpactInterval | None:
    """The first interval where ||f|| > threshold; None if there is none.

    `forces` is (3, N) as Drake's loggers give it. The interval ends at the
    first later sample at or below the threshold (or the last sample).
    """
    times = np.asarray(times, float)
    forces = np.asarray(forces, float)
    magnitude = np.linalg.norm(forces, axis=0)
    above = np.flatnonzero(magnitude > threshold)
    if above.size == 0:
        return None
    first = above[0]
    below_after = np.flatnonzero(magnitude[first:] <= threshold)
    last = first + below_after[0] if below_after.size else len(times) - 1
    # Integrate from the sample before contact to the first sample after it,
    # so the ramps at both ends are counted.
    lo = max(first - 1, 0)
    impulse = np.trapezoid(forces[:, lo:last + 1], times[lo:last + 1], axis=1)
    return ImpactInterval(start=float(times[first]), end=float(times[last]),
                          impulse_W=impulse, peak_force=float(magnitude[lo:last + 1].max()))


def measured_velocity_jump(times: np.ndarray, velocities: np.ndarray, detection_time: float,
                           before: float = 0.005, after: float = 0.020
                           ) -> tuple[np.ndarray, np.ndarray]:
    """The measured joint-velocity jump dq° of the jump paper Sec. V-A.

    Searches the window [t_d - before, t_d + after] around the detection time
    t_d. Rule: dq°_i = v_i(t*) - v_i(t_0), where t_0 is the window's first
    sample (the pre-impact velocity) and t* the sample of the largest
    |v_i(t) - v_i(t_0)| in the window, per joint: the extremum of the jump,
    signed. `velocities` is (n, N). Returns (dq°, v_pre).
    """
    times = np.asarray(times, float)
    velocities = np.asarray(velocities, float)
    window = np.flatnonzero((times >= detection_time - before - 1e-12) &
                            (times <= detection_time + after + 1e-12))
    if window.size < 2:
        raise ValueError(f"the window around t = {detection_time:.4f} s has "
                         f"{window.size} samples; need at least 2")
    v_pre = velocities[:, window[0]]
    change = velocities[:, window] - v_pre[:, None]
    extremum = np.argmax(np.abs(change), axis=1)
    return change[np.arange(change.shape[0]), extremum], v_pre
