"""The calibrated form's set from its scenario block: `controller.calibrated_set`
(schema.CalibratedSetConfig) checked and resolved into the math layer's
CalibratedSet (impact/calibrated_impulses.py), each refusal naming its key."""

import math

import numpy as np

from impact_drake.impact.calibrated_impulses import CalibratedSet
from impact_drake.scenario.schema import NUM_JOINTS, CalibratedSetConfig, ScenarioError

#: How far from unit length and from orthogonal the stored normal and tangent
#: may be (they are written to 17 digits; a hand edit is refused).
AXIS_TOLERANCE = 1e-6
#: The most calibration impacts a set may record (`calibrate --impacts` caps it).
MAX_RECORDED_IMPACTS = 50


def _finite_list(name: str, value, length: int) -> np.ndarray:
    if len(value) != length:
        raise ScenarioError(f"'{name}' must have {length} entries, got {len(value)}")
    array = np.asarray(value, float)
    if not np.all(np.isfinite(array)):
        raise ScenarioError(f"'{name}' must be finite, got {array.tolist()}")
    return array


def _unit(name: str, value) -> np.ndarray:
    array = _finite_list(name, value, 3)
    if abs(np.linalg.norm(array) - 1.0) > AXIS_TOLERANCE:
        raise ScenarioError(f"'{name}' must be a unit vector, got {array.tolist()} "
                            f"(norm {np.linalg.norm(array):.6g})")
    return array


def _interval(name: str, value) -> tuple:
    lo, hi = _finite_list(name, value, 2)
    if not lo <= hi:
        raise ScenarioError(f"'{name}' must be [lo, hi] with lo <= hi, got [{lo:g}, {hi:g}]")
    return float(lo), float(hi)


def ResolveCalibratedSet(config: CalibratedSetConfig | None,
                         prefix: str = "controller.calibrated_set",
                         form_key: str = "controller.form") -> CalibratedSet:
    """The CalibratedSet of `config`; ScenarioError naming the key when it
    is missing (`form_key` the key that asked for it) or a value is bad (the
    provenance too: it says where the set holds)."""
    if config is None:
        raise ScenarioError(f"'{form_key}' calibrated needs '{prefix}': run "
                            "`impact-drake calibrate SCENARIO` and simulate its "
                            "calibration.yaml")
    normal = _unit(f"{prefix}.normal_W", config.normal_W)
    tangent = _unit(f"{prefix}.tangent_W", config.tangent_W)
    if abs(normal @ tangent) > AXIS_TOLERANCE:
        raise ScenarioError(f"'{prefix}.tangent_W' must be orthogonal to normal_W, got "
                            f"n . t = {normal @ tangent:.3g}")
    boxes = []
    for key in ("offset_impulse", "impulse_per_speed"):
        value = getattr(config, key)
        if len(value) != 3:
            raise ScenarioError(f"'{prefix}.{key}' must list 3 intervals (normal, tangential, "
                                f"lateral), got {len(value)}")
        boxes.append(np.array([_interval(f"{prefix}.{key}[{i}]", interval)
                               for i, interval in enumerate(value)]))
    speed = config.max_speed
    if isinstance(speed, bool) or not (isinstance(speed, (int, float)) and math.isfinite(speed)
                                       and speed > 0):
        raise ScenarioError(f"'{prefix}.max_speed' must be finite and > 0, got {speed!r}")
    _finite_list(f"{prefix}.q_contact", config.q_contact, NUM_JOINTS)
    count = len(config.speeds)
    if not 3 <= count <= MAX_RECORDED_IMPACTS or len(config.impulses_W) != count:
        raise ScenarioError(f"'{prefix}.speeds' and '{prefix}.impulses_W' must list the same "
                            f"3 to {MAX_RECORDED_IMPACTS} impacts, got {count} and "
                            f"{len(config.impulses_W)}")
    for i, impulse in enumerate(config.impulses_W):
        _finite_list(f"{prefix}.impulses_W[{i}]", impulse, 3)
    _finite_list(f"{prefix}.speeds", config.speeds, count)
    return CalibratedSet(normal=normal, tangent=tangent, offset=boxes[0], per_speed=boxes[1],
                         max_speed=float(speed))
