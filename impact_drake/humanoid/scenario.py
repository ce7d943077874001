"""Typed humanoid scenarios (diagrams/experiment2_humanoid*.yaml): the QP
paper's Experiment 2 on the floating-base G1.

A humanoid scenario file has a top-level `humanoid:` block; that key is what
the registry dispatches on (`IsHumanoidScenarioFile`). A file may start with
`base: other.yaml` (relative to it) and override fields, and `--set` applies
as for every kind."""

import dataclasses
import math
import typing

import yaml

from impact_drake.humanoid.grab import APPROACH_SPEED, DETECTION_FORCE
from impact_drake.humanoid.grasp import GraspConfig
from impact_drake.humanoid.whole_body_qp import AWARE_FORMS
from impact_drake.scenario import (
    MAX_DURATION, MIN_PUBLISH_PERIOD, SOLVERS, LoadOverlaidFile, MeshcatConfig, ScenarioError,
    ScenarioFiles, ValidateDuration, check_period, compose_yaml, describe_value, read_yaml_text)

#: The box's mass bounds (kg): the G1's arms carry a few kg (Unitree gives
#: no payload figure for the 29-DoF arm; 5 kg is beyond both of the QP
#: paper's boxes, 1.08 and 0.38 kg, by a factor of 4.6).
MAX_BOX_MASS = 5.0
#: The squeeze's cap (N per palm): the wrist yaw's 5 N m (URDF) over the
#: pad's 0.11 m lever from the yaw axis is 45 N; twice that is refused.
WRIST_YAW_SQUEEZE = 45.0
MAX_SQUEEZE_FORCE = 2 * WRIST_YAW_SQUEEZE
#: Reference speeds above this (m/s) are beyond the paper's Experiment 2
#: (0.25 m/s) by a factor of 4: legal, but warned about.
SUSPICIOUS_REFERENCE_VELOCITY = 1.0


@dataclasses.dataclass
class HumanoidConfig:
    """The whole-body impact-aware QP's task (whole_body_qp.py).

    form: the aware rows' form, "lambda" (the paper's) or "robust";
    reference_velocity: the palms' reference contact speed along their
      normals (m/s), Sec. 6.2's 0.25;
    approach_start_time: when the palms leave the standing posture (s);
    detection_force: the wrist-force rule's threshold (N), Sec. 6.2.1's 20;
    solver: the QP's, one of SOLVERS (DAQP: the same grab as OSQP to 1e-4 N s
      in half the tick time, docs/humanoid.md).
    """
    form: str = "lambda"
    reference_velocity: float = APPROACH_SPEED
    approach_start_time: float = 0.2
    detection_force: float = DETECTION_FORCE
    solver: str = "daqp"


@dataclasses.dataclass
class HumanoidScenario:
    """One humanoid run: the G1 standing before `box_mass` kg on its table."""
    humanoid: HumanoidConfig = dataclasses.field(default_factory=HumanoidConfig)
    grasp: GraspConfig = dataclasses.field(default_factory=GraspConfig)
    box_mass: float = 1.08  # the QP paper's first box (Sec. 6.2)
    # The second box (kg; the paper's is 0.38), on its own table
    # diagram.SECOND_BOX_OFFSET ahead of the first: after the first box's toss
    # the palms return beside it, grab and toss it, then return to the
    # initial posture (four impacts). None: one box. Needs a swing.
    second_box_mass: typing.Optional[float] = None
    duration: float = 1.0
    visualization: MeshcatConfig = dataclasses.field(default_factory=lambda: MeshcatConfig(
        camera_position=[1.6, -1.2, 1.3], camera_target=[0.2, 0.0, 0.8]))


def IsHumanoidScenarioFile(path) -> bool:
    """Whether `path` or one of its `base:` files has a top-level `humanoid`
    key; False for anything unreadable (the caller's loader then reports it)."""
    try:
        roots = [compose_yaml(read_yaml_text(file, f"'{file}'"), f"'{file}'")
                 for file in ScenarioFiles(path)]
    except (OSError, ScenarioError):
        return False
    return any(isinstance(root, yaml.MappingNode) and
               any(key.value == "humanoid" for key, _ in root.value) for root in roots)


def LoadHumanoidScenario(filename) -> HumanoidScenario:
    """`filename` over its `base` (if any) over the defaults, validated;
    ScenarioError naming the file and the key."""
    scenario = LoadOverlaidFile(filename, HumanoidScenario)
    ValidateHumanoidScenario(scenario, str(filename))
    return scenario


def _finite(value) -> bool:
    return (not isinstance(value, bool) and isinstance(value, (int, float))
            and math.isfinite(value))


def ValidateHumanoidScenario(scenario: HumanoidScenario, where: str = "scenario") -> None:
    """ScenarioError naming the first bad field, its value and what it must be."""
    c, g, view = scenario.humanoid, scenario.grasp, scenario.visualization
    try:
        ValidateDuration("duration", scenario.duration)
        check_period("visualization.publish_period", view.publish_period,
                     MIN_PUBLISH_PERIOD, scenario.duration)
    except ScenarioError as error:
        raise ScenarioError(f"{where}: {error}") from None
    checks = [
        ("humanoid.form", c.form, c.form in AWARE_FORMS, f"one of {list(AWARE_FORMS)}"),
        ("humanoid.solver", c.solver, c.solver in SOLVERS, f"one of {list(SOLVERS)}"),
        ("humanoid.reference_velocity", c.reference_velocity,
         _finite(c.reference_velocity) and c.reference_velocity > 0, "finite and > 0"),
        ("humanoid.approach_start_time", c.approach_start_time,
         _finite(c.approach_start_time) and 0 <= c.approach_start_time <= MAX_DURATION,
         f"within [0, {MAX_DURATION:g}] s"),
        ("humanoid.detection_force", c.detection_force,
         _finite(c.detection_force) and c.detection_force > 0, "finite and > 0"),
        ("grasp.squeeze_force", g.squeeze_force,
         _finite(g.squeeze_force) and 0 <= g.squeeze_force <= MAX_SQUEEZE_FORCE,
         f"within [0, {MAX_SQUEEZE_FORCE:g}] N"),
        ("grasp.admittance_gain", g.admittance_gain,
         _finite(g.admittance_gain) and g.admittance_gain >= 0, "finite and >= 0"),
        ("grasp.hold_time", g.hold_time, _finite(g.hold_time) and g.hold_time >= 0,
         "finite and >= 0"),
        ("grasp.lift_speed", g.lift_speed, _finite(g.lift_speed) and g.lift_speed > 0,
         "finite and > 0"),
        ("grasp.lift_height", g.lift_height,
         _finite(g.lift_height) and 0 <= g.lift_height <= 0.5, "within [0, 0.5] m"),
        ("grasp.swing_yaw", g.swing_yaw, _finite(g.swing_yaw) and abs(g.swing_yaw) <= 1.5,
         "within [-1.5, 1.5] rad"),
        ("grasp.swing_time", g.swing_time, _finite(g.swing_time) and g.swing_time > 0,
         "finite and > 0"),
        ("grasp.release_opening", g.release_opening,
         _finite(g.release_opening) and 0 <= g.release_opening <= 0.2, "within [0, 0.2] m"),
        ("grasp.release_speed", g.release_speed,
         _finite(g.release_speed) and g.release_speed > 0, "finite and > 0"),
        ("grasp.return_time", g.return_time, _finite(g.return_time) and g.return_time > 0,
         "finite and > 0"),
        ("box_mass", scenario.box_mass,
         _finite(scenario.box_mass) and 0 < scenario.box_mass <= MAX_BOX_MASS,
         f"within (0, {MAX_BOX_MASS:g}] kg"),
        ("second_box_mass", scenario.second_box_mass, scenario.second_box_mass is None
         or (_finite(scenario.second_box_mass) and 0 < scenario.second_box_mass <= MAX_BOX_MASS),
         f"null or within (0, {MAX_BOX_MASS:g}] kg"),
        ("grasp.swing_yaw", g.swing_yaw, scenario.second_box_mass is None or g.swing_yaw != 0.0,
         "non-zero with a second_box_mass (the palms toss the first box before the second)"),
        ("visualization.camera_position", view.camera_position,
         len(view.camera_position) == 3 and all(map(_finite, view.camera_position)),
         "3 finite numbers"),
        ("visualization.camera_target", view.camera_target,
         len(view.camera_target) == 3 and all(map(_finite, view.camera_target)),
         "3 finite numbers")]
    for name, value, ok, requirement in checks:
        if not ok:
            raise ScenarioError(f"{where}: '{name}' must be {requirement}, "
                                f"got {describe_value(value)}")


def HumanoidScenarioWarnings(scenario: HumanoidScenario) -> typing.List[str]:
    """Suspicious-but-legal values of `scenario`."""
    speed, squeeze = scenario.humanoid.reference_velocity, scenario.grasp.squeeze_force
    warnings = []
    if speed > SUSPICIOUS_REFERENCE_VELOCITY:
        warnings.append(f"humanoid.reference_velocity {speed:g} m/s is more than "
                        f"{SUSPICIOUS_REFERENCE_VELOCITY:g} m/s, 4x the paper's 0.25 m/s")
    if squeeze > WRIST_YAW_SQUEEZE:
        warnings.append(f"grasp.squeeze_force {squeeze:g} N is more than the "
                        f"{WRIST_YAW_SQUEEZE:g} N the wrist yaw's 5 N m holds at the pad")
    return warnings
