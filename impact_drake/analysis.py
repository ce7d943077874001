"""Post-processing of logged signals: impact interval, impulse, jump windows.

Plain numpy on sampled arrays (times in seconds, signals as columns), so the
same functions serve the simulation summary, the sweep and the tests.
"""

import dataclasses

import numpy as np
from pydrake.multibody.tree import RotationalInertia, SpatialInertia

from impact_drake.impact.metrics import condition_number
from impact_drake.impact_point import CalcInverseInertia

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


def impact_window_impulse(times, forces, interval, duration):
    """The force integrated over the first `duration` of `interval` (or all of it)."""
    end = min(interval.end, interval.start + duration)
    lo = max(np.searchsorted(times, interval.start) - 1, 0)
    hi = np.searchsorted(times, end + 1e-9, side="right")  # a sample on the end counts
    return np.trapezoid(forces[:, lo:hi], times[lo:hi], axis=1)


#: The jump paper's longest Panda impact (Sec. V: "about 15 ms on average, and
#: 25 ms at maximum"): a force transient is over this long after its peak.
TRANSIENT_SETTLE_TIME = 0.025


#: A local minimum of the force after its peak ends the impact only at or
#: below this fraction of the peak: the unloading of the impact, not a ripple
#: of the contact's discrete dynamics (ending early would under-count it).
TROUGH_FRACTION = 0.5


@dataclasses.dataclass(frozen=True)
class ImpactTransient:
    """The impact of a contact as the paper's force sensor measures it: the
    force integrated (trapezoidal rule, N s, world) from the sample before
    the contact to the end of its force transient (`end`), and that duration
    (s). `holding_force` (N) is the quasi-static force after the transient (0
    when the contact opened)."""
    start: float
    end: float
    impulse_W: np.ndarray
    holding_force: float

    @property
    def duration(self) -> float:
        return self.end - self.start


def impact_transient(times, forces, interval: ImpactInterval,
                     settle_time: float = TRANSIENT_SETTLE_TIME) -> ImpactTransient:
    """The ImpactTransient of the contact `interval` of `forces` ((3, N)).

    The impact ends where its force transient ends, not at separation: a
    contact that persists (a grasp, a controller that keeps pressing) carries
    a quasi-static push after the transient that is no impulse. Rule: the
    holding force is the median ||f|| over [t_peak + settle_time, t_peak + 2
    settle_time] within the contact (0 when the contact opens before
    t_peak + settle_time); the impact ends at the first sample after the
    peak with ||f|| at or below the holding force or at its first local
    minimum at or below TROUGH_FRACTION of the peak (where a squeeze that
    keeps rising takes over; a ripple higher up is part of the impact), or at
    the contact's end when it comes first. A contact that opens gives the
    whole contact."""
    times = np.asarray(times, float)
    forces = np.asarray(forces, float)
    magnitude = np.linalg.norm(forces, axis=0)
    first = int(np.searchsorted(times, interval.start))
    last = int(np.searchsorted(times, interval.end))
    peak = first + int(np.argmax(magnitude[first:last + 1]))
    t_peak = times[peak]
    hold = (times >= t_peak + settle_time) & (times <= min(t_peak + 2 * settle_time,
                                                           interval.end))
    holding = float(np.median(magnitude[hold])) if hold.any() and \
        interval.end >= t_peak + settle_time else 0.0
    after = magnitude[peak:last + 2] if last + 1 < magnitude.size else \
        np.append(magnitude[peak:last + 1], np.inf)
    trough = ((after[1:-1] <= after[:-2]) & (after[1:-1] < after[2:])
              & (after[1:-1] <= TROUGH_FRACTION * magnitude[peak]))
    ends = np.flatnonzero((after[:-1] <= holding) | np.append(False, trough))
    end = min(peak + int(ends[0]), last) if ends.size else last
    lo = max(first - 1, 0)
    impulse = np.trapezoid(forces[:, lo:end + 1], times[lo:end + 1], axis=1)
    return ImpactTransient(start=float(times[first]), end=float(times[end]), impulse_W=impulse,
                           holding_force=holding)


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


# --- The robot models at given postures (docs/testbed.md) ------------------

def CalcMassMatrixConditionNumbers(impact_model, postures: dict) -> dict:
    """cond_2(M(q)) (the jump paper's eq. 9 figure) of `impact_model`'s plant
    (a robot.RobotImpactModel) at each posture {name: q}."""
    return {name: condition_number(impact_model.Calc(np.asarray(q, float),
                                                     np.zeros(len(q))).M)
            for name, q in postures.items()}


@dataclasses.dataclass(frozen=True)
class CrbInertiaSensitivity:
    """n^T W_crb n (m/s per N s) and m_eff = 1 / n^T W_crb n (kg) at one
    posture when a body's central moments I_xx, I_yy are scaled by each of
    `scales` (its other inertia terms, mass and COM kept)."""
    scales: tuple
    n_W_n: tuple
    effective_mass: tuple

    def change_percent(self) -> tuple:
        """m_eff at each scale relative to the published one (scale 1), %."""
        nominal = self.effective_mass[self.scales.index(1.0)]
        return tuple(100.0 * (m / nominal - 1.0) for m in self.effective_mass)


def scaled_central_moments(body, scale: float):
    """`body`'s default SpatialInertia (about Bo, in B) with its central
    moments I_xx, I_yy (about its COM, in B) both scaled by `scale`; products,
    I_zz, mass and COM kept. ValueError when the result is not physically
    valid (the triangle inequality of the principal moments: for Panda link 1,
    0.70337 s + 0.009117 >= 0.70661 s needs s <= 2.8)."""
    M_BBo_B = body.default_spatial_inertia()
    p_BoBcm_B = M_BBo_B.get_com()
    I_BBcm_B = M_BBo_B.Shift(p_BoBcm_B).CalcRotationalInertia()
    (ixx, iyy, izz), (ixy, ixz, iyz) = I_BBcm_B.get_moments(), I_BBcm_B.get_products()
    scaled = RotationalInertia(scale * ixx, scale * iyy, izz, ixy, ixz, iyz)
    if not scaled.CouldBePhysicallyValid():
        raise ValueError(f"{body.name()}: I_xx, I_yy x {scale:g} is not a physically "
                         "valid inertia")
    return SpatialInertia.MakeFromCentralInertia(M_BBo_B.get_mass(), p_BoBcm_B, scaled)


def CalcCrbInertiaSensitivity(impact_model, body_name: str, q, normal_W,
                              scales=(0.5, 0.75, 1.0, 1.5, 2.0)) -> CrbInertiaSensitivity:
    """How W_crb (jump paper eq. 20) along the unit `normal_W` moves at
    posture q when body `body_name`'s central I_xx and I_yy are both scaled
    by each of `scales` (1.0 is added if missing): for link 1 of a fixed-base
    arm they cannot be identified (joint 1 turns it about z only), yet the
    composite rigid body includes them. Evaluated in a fresh context of the
    model's plant, so the model itself keeps its published values."""
    plant = impact_model.plant
    body = plant.GetBodyByName(body_name)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.asarray(q, float))
    n = np.asarray(normal_W, float)
    scales = tuple(sorted(set(float(s) for s in scales) | {1.0}))
    n_W_n = []
    for scale in scales:
        body.SetSpatialInertiaInBodyFrame(context, scaled_central_moments(body, scale))
        W = CalcInverseInertia(impact_model.CalcFromContext(context), "crb")
        n_W_n.append(float(n @ W @ n))
    return CrbInertiaSensitivity(scales=scales, n_W_n=tuple(n_W_n),
                                 effective_mass=tuple(1.0 / x for x in n_W_n))
