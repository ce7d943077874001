"""Typed dual-arm scenarios (diagrams/experiment2_*.yaml).

A dual-arm scenario file has a top-level `dual_arm:` block (the QP); that key
is what `impact-drake simulate` dispatches on (`IsDualArmScenarioFile`). A
file may start with `base: other.yaml` (relative to it) and override fields.
"""

import dataclasses
import math
import typing

import yaml
from pydrake.multibody.plant import MultibodyPlantConfig

from impact_drake.impact.polyhedron_parameters import (
    PolyhedronParameterError, PolyhedronParameters)
from impact_drake.paths import PACKAGE_NAME
from impact_drake.scenario import SOLVERS
from impact_drake.scenario import (
    CalibratedSetConfig, ResolveCalibratedSet, MIN_CONTROL_PERIOD, MAX_CONTROL_PERIOD,
    MIN_PUBLISH_PERIOD, ImpactBoundsConfig,
    LoadOverlaidFile, MeshcatConfig, ScenarioError, ScenarioFiles, ValidateDuration,
    ValidatePlantConfig, check_impact_duration, check_period, compose_yaml,
    describe_value, read_yaml_text, require_exact_keys)

#: The arms, in the controller model's joint order.
ARMS = ("left", "right")
#: The dual-arm QP's forms of eqs. 29-30 (control/aware_forms.py).
DUAL_ARM_FORMS = ("robust", "predicted", "calibrated")


@dataclasses.dataclass
class DualArmCalibratedSets:
    """The calibrated form's set of each arm (`impact-drake calibrate` on a
    dual-arm scenario writes them): each arm's palm impulse, as the single
    arm's controller.calibrated_set."""
    left: typing.Optional[CalibratedSetConfig] = None
    right: typing.Optional[CalibratedSetConfig] = None


@dataclasses.dataclass
class DualArmQpConfig(ImpactBoundsConfig):
    """The dual-arm impact-aware QP (QP paper eq. 39, fixed bases).

    reference_velocity: the contact task's speed along each palm normal (m/s);
    arrival_offset: the synchronisation task's target, s_right - s_left =
      reference_velocity * arrival_offset (s; > 0: the right palm arrives
      later; 0: synchronised impacts);
    impact_aware: false drops the aware constraints (eqs. 29-30): the
      impact-unaware QP, for comparison;
    aware_distance: the aware constraints of an arm switch on when its palm is
      this close to the expected box face (m);
    form: robust (every vertex of each arm's polyhedron), predicted (every
      impulse of each arm's predicted set, impact/predicted_impulses.py) or
      calibrated (every impulse of each arm's set in `calibrated_sets`,
      impact/calibrated_impulses.py, its approach held to the set's max_speed);
    max_approach_speed: each arm's approach speed at the impact held to at most
      this (m/s; None: no cap), as the single arm's controller.max_approach_speed
      (the calibration grabs run so, calibration/dual_arm.py).
    """
    impact_aware: bool = True
    reference_velocity: float = 0.25
    arrival_offset: float = 0.0
    weights: typing.Dict[str, float] = dataclasses.field(default_factory=lambda: {
        "contact_velocity": 100.0, "synchronization": 100.0, "orientation": 10.0,
        "posture": 1.0, "regularization": 1e-4})
    task_gains: typing.Dict[str, float] = dataclasses.field(default_factory=lambda: {
        "contact_velocity": 50.0, "synchronization_kp": 100.0, "synchronization_kd": 20.0,
        "orientation": 50.0, "posture_kp": 10.0, "posture_kd": 6.0})
    friction: float = 0.79
    acceleration_limit: float = 15.0
    aware_distance: float = 0.05
    form: str = "robust"
    calibrated_sets: typing.Optional[DualArmCalibratedSets] = None
    max_approach_speed: typing.Optional[float] = None
    solver: str = "daqp"
    control_period: float = 0.001


#: The dual-arm QP's task weights and gains (DualArmQpConfig's keys).
DUAL_ARM_TASKS = tuple(DualArmQpConfig().weights)
DUAL_ARM_GAINS = tuple(DualArmQpConfig().task_gains)


@dataclasses.dataclass
class GraspConfig:
    """After each palm's detection (Remark 5.1): an admittance task along the
    palm normal, v = admittance_gain (squeeze_force - f_n) into the box, holds
    the box; `hold_time` after the second detection both palms rise at
    `lift_speed` until they have risen `lift_height`."""
    squeeze_force: float = 25.0       # N per palm
    admittance_gain: float = 0.001    # (m/s) / N
    hold_time: float = 0.1            # s
    lift_speed: float = 0.1           # m/s
    lift_height: float = 0.15         # m


@dataclasses.dataclass
class DualArmScenario:
    """One dual-arm run. Both arms start at `initial_q` (the scene is
    mirror-symmetric). The controller knows the box only as
    `expected_box_center` and `expected_box_width` (along the palms' normals)."""
    dual_arm: DualArmQpConfig = dataclasses.field(default_factory=DualArmQpConfig)
    grasp: GraspConfig = dataclasses.field(default_factory=GraspConfig)
    plant_config: MultibodyPlantConfig = dataclasses.field(
        default_factory=lambda: MultibodyPlantConfig(
            time_step=0.0005, discrete_contact_approximation="similar",
            contact_model="point"))
    directives: str = f"package://{PACKAGE_NAME}/two_panda_box.dmd.yaml"
    controller_directives: str = f"package://{PACKAGE_NAME}/two_panda_controller.dmd.yaml"
    plant_drive_model: str = "fr3_reflected_inertia"
    initial_q: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.0, -0.488, 0.0, -2.421, 0.0, 3.503, 0.785])
    expected_box_center: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.0, 0.68])
    expected_box_width: float = 0.30
    force_threshold: float = 20.0
    duration: float = 2.5
    # Each arm's command through libfranka's rate limiter, as the single-arm
    # Scenario's franka_rate_limiter (false: for comparison only).
    franka_rate_limiter: bool = True
    visualization: MeshcatConfig = dataclasses.field(default_factory=lambda: MeshcatConfig(
        camera_position=[0.0, -1.8, 1.3], camera_target=[0.0, 0.0, 0.6],
        polyhedron_scale=0.05))


def IsDualArmScenarioFile(path) -> bool:
    """Whether `path` or one of its `base:` files has a top-level `dual_arm`
    key; False for anything unreadable (the caller's loader then reports it)."""
    try:
        for file in ScenarioFiles(path):
            root = compose_yaml(read_yaml_text(file, f"'{file}'"), f"'{file}'")
            if isinstance(root, yaml.MappingNode) and any(
                    key.value == "dual_arm" for key, _ in root.value):
                return True
    except (OSError, ScenarioError):
        return False
    return False


def LoadDualArmScenario(filename) -> DualArmScenario:
    """Loads `filename` over its `base` (if any) over the defaults, as
    scenario.LoadScenario does; ScenarioError naming the file on any error."""
    scenario = LoadOverlaidFile(filename, DualArmScenario)
    ValidateDualArmScenario(scenario, str(filename))
    return scenario


def _non_finite_field(config, prefix: str):
    """(key, value) of the first number of dataclass `config` (nested
    dataclasses, lists and dicts of numbers included) that is NaN or infinite,
    or not a number where a float is declared; None when all are finite."""
    for field in dataclasses.fields(config):
        value, key = getattr(config, field.name), f"{prefix}{field.name}"
        if dataclasses.is_dataclass(value):
            found = _non_finite_field(value, f"{key}.")
            if found:
                return found
            continue
        items = (value.items() if isinstance(value, dict) else
                 enumerate(value) if isinstance(value, (list, tuple)) else [(None, value)])
        for index, item in items:
            where = key if index is None else (f"{key}.{index}" if isinstance(value, dict)
                                               else f"{key}[{index}]")
            if isinstance(item, bool) or isinstance(item, str):
                continue
            if item is None and field.type in (float, int):
                return where, item
            if isinstance(item, (int, float)) and not math.isfinite(item):
                return where, item
    return None


def ValidateDualArmScenario(scenario: DualArmScenario, where: str = "scenario") -> None:
    """ScenarioError naming the first bad field, its value and what it must be:
    the same checks as the single-arm ValidateScenario where the fields are
    alike (finite numbers everywhere, the plant config, the periods' floors,
    the duration's cap, the impact duration against the control period)."""
    c, g = scenario.dual_arm, scenario.grasp

    def finite(values):
        return all(math.isfinite(float(x)) for x in values)

    found = _non_finite_field(scenario, "")
    if found is not None:
        raise ScenarioError(f"{where}: '{found[0]}' must be a finite number, got "
                            f"{describe_value(found[1])}")
    try:
        ValidateDuration("duration", scenario.duration)
        ValidatePlantConfig(scenario.plant_config, scenario.duration)
        check_period("dual_arm.control_period", c.control_period, MIN_CONTROL_PERIOD,
                     scenario.duration, MAX_CONTROL_PERIOD)
        check_period("visualization.publish_period", scenario.visualization.publish_period,
                     MIN_PUBLISH_PERIOD, scenario.duration)
        # The dual-arm program's tasks and gains, exactly (as the single arm's).
        require_exact_keys("dual_arm.weights", c.weights, DUAL_ARM_TASKS)
        require_exact_keys("dual_arm.task_gains", c.task_gains, DUAL_ARM_GAINS)
    except ScenarioError as error:
        raise ScenarioError(f"{where}: {error}") from None

    checks = [
        ("dual_arm.reference_velocity", c.reference_velocity, c.reference_velocity > 0, "> 0"),
        ("dual_arm.arrival_offset", c.arrival_offset, abs(c.arrival_offset) <= 0.5,
         "within [-0.5, 0.5] s"),
        ("dual_arm.control_period", c.control_period, c.control_period > 0, "> 0"),
        ("dual_arm.acceleration_limit", c.acceleration_limit, c.acceleration_limit > 0, "> 0"),
        ("dual_arm.solver", c.solver, c.solver in SOLVERS, f"one of {list(SOLVERS)}"),
        ("dual_arm.form", c.form, c.form in DUAL_ARM_FORMS,
         "robust, predicted or calibrated (the lambda form has no dual-arm program)"),
        ("dual_arm.max_approach_speed", c.max_approach_speed,
         c.max_approach_speed is None or c.max_approach_speed > 0, "> 0 or null"),
        ("grasp.squeeze_force", g.squeeze_force, g.squeeze_force > 0, "> 0"),
        ("grasp.admittance_gain", g.admittance_gain, g.admittance_gain > 0, "> 0"),
        ("grasp.lift_speed", g.lift_speed, g.lift_speed > 0, "> 0"),
        ("grasp.lift_height", g.lift_height, g.lift_height >= 0, ">= 0"),
        ("grasp.hold_time", g.hold_time, g.hold_time >= 0, ">= 0"),
        ("force_threshold", scenario.force_threshold, scenario.force_threshold > 0, "> 0"),
        ("duration", scenario.duration, scenario.duration > 0, "> 0"),
        ("initial_q", scenario.initial_q,
         len(scenario.initial_q) == 7 and finite(scenario.initial_q), "7 finite numbers"),
        ("expected_box_center", scenario.expected_box_center,
         len(scenario.expected_box_center) == 3 and finite(scenario.expected_box_center),
         "3 finite numbers"),
        ("expected_box_width", scenario.expected_box_width, scenario.expected_box_width > 0,
         "> 0"),
        ("dual_arm.impulsive_torque_bounds", c.impulsive_torque_bounds,
         len(c.impulsive_torque_bounds) == 7 and min(c.impulsive_torque_bounds) > 0,
         "7 numbers > 0"),
        ("dual_arm.aware_distance", c.aware_distance, c.aware_distance > 0, "> 0"),
        ("dual_arm.friction", c.friction, 0 < c.friction <= 10, "within (0, 10]"),
        ("visualization.polyhedron_scale", scenario.visualization.polyhedron_scale,
         scenario.visualization.polyhedron_scale > 0, "> 0"),
        ("visualization.camera_position", scenario.visualization.camera_position,
         len(scenario.visualization.camera_position) == 3, "3 finite numbers"),
        ("visualization.camera_target", scenario.visualization.camera_target,
         len(scenario.visualization.camera_target) == 3, "3 finite numbers")]
    for name, value, ok, requirement in checks:
        if not ok:
            raise ScenarioError(f"{where}: '{name}' must be {requirement}, "
                                f"got {describe_value(value)}")
    ResolveDualArmPolyhedronParameters(scenario)
    try:
        ArmCalibratedSets(c)
        check_impact_duration("'dual_arm.impact_duration'", c.impact_duration,
                              c.control_period)
    except ScenarioError as error:
        raise ScenarioError(f"{where}: {error}") from None


def ArmCalibratedSets(config: DualArmQpConfig) -> dict:
    """{arm: its CalibratedSetConfig} of the calibrated form, {} for another
    form; ScenarioError naming the key of a missing or bad set, or of sets
    given to another form."""
    sets = config.calibrated_sets
    if config.form != "calibrated":
        if sets is not None:
            raise ScenarioError(f"'dual_arm.calibrated_sets' needs 'dual_arm.form' calibrated, "
                                f"got {config.form}")
        return {}
    if sets is None:
        ResolveCalibratedSet(None, "dual_arm.calibrated_sets", "dual_arm.form")
    for arm in ARMS:
        ResolveCalibratedSet(getattr(sets, arm), f"dual_arm.calibrated_sets.{arm}",
                             "dual_arm.form")
    return {arm: getattr(sets, arm) for arm in ARMS}


def ResolveDualArmPolyhedronParameters(scenario: DualArmScenario) -> PolyhedronParameters:
    """The impulse polyhedron's parameters of both contacts."""
    c = scenario.dual_arm
    try:
        return PolyhedronParameters(
            friction=c.friction, restitution=tuple(c.restitution),
            num_generators=c.num_generators, approximation=c.approximation,
            inverse_inertia=c.inverse_inertia, peak_factor=c.peak_factor,
            impact_duration=c.impact_duration)
    except PolyhedronParameterError as error:
        raise ScenarioError(f"dual_arm.{error.field}: {error}") from None
