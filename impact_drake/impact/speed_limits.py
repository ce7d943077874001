"""One-tick static limits of the impact-aware constraints: the highest approach
speed s at which every impulse of a vertex set keeps eq. 29 (post-impact joint
velocity) and eq. 30 (impulsive joint torque) within bounds.

Pure numpy. The impulses are given per unit approach speed (k x 3, e.g. the
polyhedron's `vertex_coefficients` or `predicted_impulse_coefficients`), so at
speed s vertex j is s c_j. The pre-impact joint velocity is s v1 (v1 the joint
velocity of a unit approach), so eq. 29's post-impact velocity s (v1 + J_dq c_j)
and eq. 30's torque s J_tau c_j are both linear in s: each joint and vertex
gives one bound on s, the limit is the smallest. A linear map takes its
extremes over a polytope at its vertices, so the limit holds for the whole
hull of the set.
"""

from dataclasses import dataclass

import numpy as np

QUANTITIES = ("impulsive_torque", "joint_velocity")
#: The binding quantity of a calibrated limit held by its set's max_speed.
CALIBRATION_MAX_SPEED = "calibration_max_speed"


@dataclass(frozen=True)
class SpeedLimit:
    """The highest safe approach speed (m/s; inf when nothing binds) and what
    binds there: joint (1-based) and quantity (one of QUANTITIES), or no
    joint and the quantity CALIBRATION_MAX_SPEED where the calibrated set's
    extrapolation limit binds."""
    speed: float
    joint: int | None
    quantity: str | None

    def to_json(self) -> dict:
        return {"speed": self.speed if np.isfinite(self.speed) else None,
                "binding": None if self.quantity is None else
                {"joint": self.joint, "quantity": self.quantity}}


def _ratio_bound(values: np.ndarray, upper: np.ndarray, lower: np.ndarray) -> np.ndarray:
    """Per row, the largest s >= 0 with lower <= s values <= upper for every
    column (values n x k per unit s; lower < 0 < upper)."""
    with np.errstate(divide="ignore"):
        up = np.where(values > 0, upper[:, None] / values, np.inf)
        down = np.where(values < 0, lower[:, None] / values, np.inf)
    return np.minimum(up, down).min(axis=1)


def _offset_ratio_bound(values: np.ndarray, offsets: np.ndarray, upper: np.ndarray,
                        lower: np.ndarray) -> np.ndarray:
    """_ratio_bound of the rows offsets_j + s values_k (every j, k): the bounds
    moved by the offsets' extremes; 0 where the offsets alone break them."""
    moved_upper, moved_lower = upper - offsets.max(axis=1), lower - offsets.min(axis=1)
    broken = (moved_upper < 0) | (moved_lower > 0)
    return np.where(broken, 0.0, _ratio_bound(values, np.maximum(moved_upper, 0.0),
                                              np.minimum(moved_lower, 0.0)))


def vertex_speed_limit(per_speed_impulses: np.ndarray, torque_map: np.ndarray,
                       velocity_map: np.ndarray, unit_approach_velocity: np.ndarray,
                       torque_bounds: np.ndarray, velocity_limits: tuple,
                       offset_impulses: np.ndarray | None = None) -> SpeedLimit:
    """The limit of eqs. 29-30 over the set: `torque_map` J^T a / dt (n x 3,
    eqs. 14, 16), `velocity_map` J_dq (n x 3, eq. 15), `unit_approach_velocity`
    v1 (n,), `torque_bounds` (n,), `velocity_limits` (lo, hi) with lo < 0 < hi.
    With `offset_impulses` (k0 x 3) the set is their box plus s times the
    per-speed one (the calibrated form's, impact/calibrated_impulses.py): each
    bound is moved by the offsets' extremes, and a bound the offsets alone
    break gives the limit 0 there."""
    C = np.asarray(per_speed_impulses, float).T                   # 3 x k
    O = np.zeros((3, 1)) if offset_impulses is None else np.asarray(offset_impulses, float).T
    bounds = np.asarray(torque_bounds, float)
    lo, hi = (np.asarray(x, float) for x in velocity_limits)
    T, V = np.asarray(torque_map, float), np.asarray(velocity_map, float)
    torque = _offset_ratio_bound(T @ C, T @ O, bounds, -bounds)
    velocity = _offset_ratio_bound(np.asarray(unit_approach_velocity, float)[:, None] + V @ C,
                                   V @ O, hi, lo)
    candidates = np.concatenate([torque, velocity])
    i = int(np.argmin(candidates))
    if not np.isfinite(candidates[i]):
        return SpeedLimit(float("inf"), None, None)
    n = len(torque)
    return SpeedLimit(float(candidates[i]), i % n + 1, QUANTITIES[i // n])


def frictionless_normal_coefficients(W: np.ndarray, normal: np.ndarray,
                                     restitution: float) -> np.ndarray:
    """Eq. 12's normal impulse per unit approach speed (1 x 3):
    (1 + c) n / (n^T W n)."""
    n = np.asarray(normal, float)
    return ((1.0 + restitution) / (n @ np.asarray(W, float) @ n) * n).reshape(1, 3)


def effective_mass(W: np.ndarray, normal: np.ndarray) -> float:
    """1 / (n^T W n), kg: the mass the normal impulse sees."""
    n = np.asarray(normal, float)
    return float(1.0 / (n @ np.asarray(W, float) @ n))
