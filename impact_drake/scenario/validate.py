"""The checks a scenario's values get beyond the schema (lengths, finiteness,
ranges, choices, the periods against the duration): one set of helpers that
every config uses (single- and dual-arm scenarios, benchmarks, campaigns, the
QP's), each raising ScenarioError naming the key. They are made of checks.py's
primitives; the drive and the form are variants.py's resolvers."""

import math
from pathlib import Path

import yaml

from impact_drake.impact.polyhedron_parameters import (
    PolyhedronParameterError, PolyhedronParameters)
from impact_drake.paths import MODELS_DIR, PACKAGE_NAME, REPO_ROOT
from impact_drake.scenario.calibrated_set import ResolveCalibratedSet
from impact_drake.scenario.checks import (
    describe_value, require_choice, require_number, require_numbers, require_range,
    require_vector)
from impact_drake.scenario.schema import (
    CALIBRATION_MODES, CONTROLLER_MODEL_NAMES, MAX_YAML_BYTES, NUM_JOINTS, SOLVERS,
    ImpactAwareQpConfig, ReferenceControllerConfig, Scenario, ScenarioError)
from impact_drake.scenario.variants import check_drive_keys, controller_form


def resolve_model_path(path):
    """A `package://impact_drake_models/...` or `file://` URL or a repo-relative path, as an
    absolute Path; raises ScenarioError naming the file if it does not exist."""
    prefix = f"package://{PACKAGE_NAME}/"
    if path.startswith(prefix):
        resolved = MODELS_DIR / path[len(prefix):]
    elif path.startswith("file://"):
        resolved = Path(path[len("file://"):])
    else:
        resolved = Path(path)
        if not resolved.is_absolute():
            resolved = REPO_ROOT / resolved
    if not resolved.is_file():
        raise ScenarioError(f"directives file '{path}' not found (looked at {resolved})")
    return resolved


def check_impact_duration(name: str, impact_duration: float, control_period: float,
                          whose: str = "") -> None:
    """ScenarioError naming `name` when the impact duration dt of eq. 14 (the
    peak force a iota / dt) is shorter than one control period: no controller
    tick sees such a contact (the papers' dt is 18 ms, the measured contacts
    here 4-12 ms), and the force bound grows as 1 / dt until the QP overflows
    (dt = 1e-300 fails every tick). `whose` names the control period's owner."""
    if not impact_duration >= control_period:  # also NaN
        raise ScenarioError(f"{name} must be >= one control period{whose} "
                            f"({control_period:g} s), got {describe_value(impact_duration)}")


#: Physical floors and ceilings of the periods (s). The plant step: SAP needs no
#: less than 10 us to resolve a 4-12 ms contact, and a step over 10 ms steps
#: over the whole contact (0.5 s runs with no impact at all). The controller
#: ticks in 0.1-2 ms of Python, so a period under 0.1 ms only queues ticks;
#: Meshcat's replay keeps a frame per publish: under 1 ms it grows by GBs.
MIN_TIME_STEP, MAX_TIME_STEP = 1e-5, 0.01
MIN_CONTROL_PERIOD, MAX_CONTROL_PERIOD = 1e-4, 0.1
MIN_PUBLISH_PERIOD = 1e-3
#: Steps of any period over one run's duration: 2e6 plant steps take about
#: 20 minutes here, and a run's logs grow about 1 MB per 1000 steps.
MAX_STEPS = 2_000_000
#: The longest simulated run (s): the studies need 0.5-3 s, and the logs of a
#: run are kept in memory (about 1 MB per simulated second), not streamed.
MAX_DURATION = 60.0
#: MultibodyPlantConfig's string choices (Drake aborts or throws on others).
CONTACT_MODELS = ("point", "hydroelastic", "hydroelastic_with_fallback")
CONTACT_SURFACE_REPRESENTATIONS = ("triangle", "polygon")
#: Fault knobs' physical bounds: a detection delay beyond 1 s (a run is 1-3 s)
#: queues a million samples; a mass scale outside [1e-3, 1e3] makes the
#: controller model's inertia singular or overflow.
MAX_DETECTION_DELAY = 1.0
MASS_SCALE_RANGE = (1e-3, 1e3)
#: Coulomb friction above this is not a material (rubber on rubber is about 2).
MAX_FRICTION = 10.0
#: Hunt-Crossley dissipation d (s/m) above this is no wall: the contact force
#: k x (1 + d v) is then damper-dominated (d v > 5) at every approach speed this
#: project runs (>= 5 mm/s); 1e300 overflows SAP's Hessian into NaN. The
#: shipped wall's is 20 s/m; at 1e3 Experiment 1 and the plate still run.
MAX_DISSIPATION = 1e3



def check_period(name: str, period: float, floor: float, duration: float,
                 ceiling: float = math.inf) -> None:
    """ScenarioError naming `name` when `period` is below its physical `floor`,
    above `ceiling`, or gives more than MAX_STEPS steps over `duration`."""
    require_number(name, period, 0.0)
    if not floor <= period <= ceiling:
        bound = f">= {floor:g} s" if ceiling == math.inf else \
            f"within [{floor:g}, {ceiling:g}] s"
        raise ScenarioError(f"'{name}' must be {bound}, got {describe_value(period)}")
    if duration / period > MAX_STEPS:
        raise ScenarioError(f"'{name}' {period:g} s over the duration {duration:g} s is "
                            f"{duration / period:.3g} steps, more than {MAX_STEPS:g}; "
                            "shorten the duration or lengthen the period")


def ValidatePlantConfig(config, duration: float, prefix: str = "plant_config") -> None:
    """Every field of a MultibodyPlantConfig that Drake would reject by an abort
    or a bare RuntimeError, and the step's bounds; ScenarioError naming it."""
    check_period(f"{prefix}.time_step", config.time_step, MIN_TIME_STEP, duration,
                 MAX_TIME_STEP)
    require_number(f"{prefix}.stiction_tolerance", config.stiction_tolerance, 0.0)
    require_number(f"{prefix}.penetration_allowance", config.penetration_allowance, 0.0)
    require_number(f"{prefix}.sap_near_rigid_threshold", config.sap_near_rigid_threshold,
                    0.0, inclusive=True)
    require_choice(f"{prefix}.contact_model", config.contact_model, CONTACT_MODELS)
    require_choice(f"{prefix}.contact_surface_representation",
                    config.contact_surface_representation, CONTACT_SURFACE_REPRESENTATIONS)
    require_choice(f"{prefix}.discrete_contact_approximation",
                    config.discrete_contact_approximation, ("sap", "similar", "lagged"))


def ValidateDuration(name: str, duration: float) -> None:
    """`duration` finite, > 0 and <= MAX_DURATION; ScenarioError naming `name`."""
    require_number(name, duration, 0.0)
    if duration > MAX_DURATION:
        raise ScenarioError(f"'{name}' must be <= {MAX_DURATION:g} s (a run keeps its "
                            f"logs in memory), got {describe_value(duration)}")


def directive_model_names(path: Path) -> list[str]:
    """The add_model names of directives file `path` (top level), [] when unreadable."""
    try:
        with open(path, "rb") as file:
            root = yaml.compose(file.read(MAX_YAML_BYTES), Loader=yaml.SafeLoader)
    except (OSError, yaml.YAMLError, RecursionError):
        return []

    def entries(node):  # a mapping node's {key: value node}, tags (!Rpy) left alone
        return ({k.value: v for k, v in node.value} if isinstance(node, yaml.MappingNode)
                else {})

    directives = entries(root).get("directives")
    names = []
    for directive in directives.value if isinstance(directives, yaml.SequenceNode) else ():
        name = entries(entries(directive).get("add_model")).get("name")
        if isinstance(name, yaml.ScalarNode):
            names.append(name.value)
    return names


def _validate_bounds(scenario) -> None:
    """The bounds of issue 23: the choices Drake would fail on, each period's
    floor against the duration, the fault and wall magnitudes."""
    if not isinstance(scenario.controller, (ReferenceControllerConfig,
                                            ImpactAwareQpConfig)):
        raise ScenarioError("'controller' must be a mapping tagged !ReferenceControllerConfig "
                            f"or !ImpactAwareQpConfig, got {describe_value(scenario.controller)}")
    ValidateDuration("duration", scenario.duration)
    ValidatePlantConfig(scenario.plant_config, scenario.duration)
    check_period("controller.control_period", scenario.controller.control_period,
                 MIN_CONTROL_PERIOD, scenario.duration, MAX_CONTROL_PERIOD)
    check_period("visualization.publish_period", scenario.visualization.publish_period,
                 MIN_PUBLISH_PERIOD, scenario.duration)
    names = directive_model_names(resolve_model_path(scenario.directives))
    walls = [name for name in names if name != scenario.robot_model]
    if names and scenario.wall_model not in walls:
        raise ScenarioError(f"'wall_model' must be one of the directives' models other than "
                            f"the robot, {walls}, got '{describe_value(scenario.wall_model)}'")
    require_range("wall.friction", scenario.wall.friction, 0.0, MAX_FRICTION, "")
    require_range("wall.dissipation", scenario.wall.dissipation, 0.0, MAX_DISSIPATION, "s/m")
    require_range("faults.detection_delay", scenario.faults.detection_delay, 0.0,
                   min(MAX_DETECTION_DELAY, scenario.duration))
    require_range("faults.controller_mass_scale", scenario.faults.controller_mass_scale,
                   *MASS_SCALE_RANGE, "")


def ValidateScenario(scenario):
    """Checks values that the YAML schema cannot (lengths, finiteness, ranges,
    choices); raises ScenarioError naming the key."""
    resolve_model_path(scenario.directives)
    check_drive_keys(scenario)
    if scenario.controller_model not in CONTROLLER_MODEL_NAMES:
        raise ScenarioError(f"'controller_model' must be one of {list(CONTROLLER_MODEL_NAMES)}, "
                            f"got '{scenario.controller_model}'")
    require_vector("initial_q", scenario.initial_q, NUM_JOINTS)
    require_numbers("wall", scenario.wall, positive=("friction", "stiffness"),
                     nonnegative=("dissipation",))
    require_number("duration", scenario.duration, 0.0)
    if not (math.isfinite(scenario.plant_config.time_step)
            and scenario.plant_config.time_step > 0):
        raise ScenarioError("'plant_config.time_step' must be finite and > 0: PD-controlled "
                            f"actuators need a discrete plant, got "
                            f"{scenario.plant_config.time_step}")
    approximation = scenario.plant_config.discrete_contact_approximation
    if approximation not in ("sap", "similar", "lagged"):
        raise ScenarioError(
            f"'plant_config.discrete_contact_approximation' is '{approximation}'; "
            "the PD-controlled actuators need a SAP-based one: sap, similar or lagged")
    detector = scenario.impact_detector
    unknown_rules = set(detector.rules) - {"force", "torque"}
    if unknown_rules or not detector.rules:
        raise ScenarioError(f"'impact_detector.rules' must be a non-empty subset of "
                            f"[force, torque], got {detector.rules}")
    require_numbers("impact_detector", detector,
                     positive=("force_threshold", "torque_threshold"))
    if not all(1 <= joint <= NUM_JOINTS for joint in detector.torque_joints):
        raise ScenarioError(f"'impact_detector.torque_joints' must be joint numbers "
                            f"1..{NUM_JOINTS}, got {describe_value(detector.torque_joints)}")
    if "torque" in detector.rules and not detector.torque_joints:
        raise ScenarioError("'impact_detector.torque_joints' is empty while "
                            "'impact_detector.rules' has torque: the torque rule would "
                            "sum no joint and never fire")
    visualization = scenario.visualization
    require_numbers("visualization", visualization,
                     positive=("publish_period", "polyhedron_scale"))
    require_vector("visualization.camera_position", visualization.camera_position, 3)
    require_vector("visualization.camera_target", visualization.camera_target, 3)
    controller = scenario.controller
    if isinstance(controller, ReferenceControllerConfig):
        require_numbers("controller", controller,
                         positive=("approach_speed", "control_period"),
                         nonnegative=("ramp_time", "retract_speed", "retract_duration",
                                      "orientation_gain", "posture_gain"))
        if controller.approach_direction_W is not None:
            require_vector("controller.approach_direction_W",
                            controller.approach_direction_W, 3)
            if not any(controller.approach_direction_W):
                raise ScenarioError("'controller.approach_direction_W' is zero; "
                                    "it has no direction")
    if isinstance(controller, ImpactAwareQpConfig):
        ValidateQpConfig(controller)
    _validate_bounds(scenario)
    _validate_faults(scenario)
    ResolvePolyhedronParameters(scenario)
    if isinstance(controller, ImpactAwareQpConfig):
        check_impact_duration("'controller.impact_duration'", controller.impact_duration,
                              controller.control_period)
    return scenario


#: The tasks of the QP's cost (eq. 5) and their gains: `weights` and
#: `task_gains` must name exactly these.
QP_TASKS = ("contact_velocity", "orientation", "posture", "regularization")
QP_GAINS = ("contact_velocity", "orientation", "posture_kp", "posture_kd")


def require_exact_keys(name, mapping, keys):
    """`mapping` with exactly `keys`, each value a number >= 0."""
    missing = [key for key in keys if key not in mapping]
    unknown = [key for key in mapping if key not in keys]
    if missing or unknown:
        raise ScenarioError(f"'{name}' must have exactly the keys {list(keys)}; "
                            f"missing {missing}, unknown {unknown}")
    for key, value in mapping.items():
        require_number(f"{name}.{key}", value, 0.0, inclusive=True)


def ValidateQpConfig(config: ImpactAwareQpConfig, prefix: str = "controller") -> None:
    """The impact-aware QP's config (what ImpactAwareQp needs of it);
    ScenarioError naming the key. ValidateScenario calls it, and so does the
    program itself for a config that did not come from a file."""
    require_choice(f"{prefix}.solver", config.solver, SOLVERS)
    require_choice(f"{prefix}.calibration", config.calibration, CALIBRATION_MODES)
    form = controller_form(config)
    if form == "calibrated":
        ResolveCalibratedSet(config.calibrated_set, f"{prefix}.calibrated_set")
    if config.max_approach_speed is not None:
        require_number(f"{prefix}.max_approach_speed", config.max_approach_speed, 0.0)
        if form == "lambda":
            raise ScenarioError(f"'{prefix}.max_approach_speed' needs a vertex form (robust, "
                                "predicted or calibrated); the lambda form has no speed row")
    require_exact_keys(f"{prefix}.weights", config.weights, QP_TASKS)
    require_exact_keys(f"{prefix}.task_gains", config.task_gains, QP_GAINS)
    require_numbers(prefix, config, positive=(
        "reference_velocity", "acceleration_limit", "control_period", "retract_duration",
        "aware_distance"), nonnegative=("retract_speed",), finite=("expected_wall_offset",))
    require_vector(f"{prefix}.impulsive_torque_bounds", config.impulsive_torque_bounds,
                    NUM_JOINTS)
    if min(config.impulsive_torque_bounds) <= 0:
        raise ScenarioError(f"'{prefix}.impulsive_torque_bounds' must be > 0, got "
                            f"{describe_value(config.impulsive_torque_bounds)}")
    if config.centroidal_constraints:
        for name, size in (("com_velocity_bounds", 2), ("angular_momentum_bounds", 3)):
            value = getattr(config, name)
            require_vector(f"{prefix}.{name}", value, size)
            if min(value) <= 0:
                raise ScenarioError(f"'{prefix}.{name}' must be {size} values > 0, "
                                    f"got {describe_value(value)}")


def _validate_faults(scenario: Scenario) -> None:
    """Checks the fault knobs; ScenarioError naming the field."""
    faults = scenario.faults
    require_numbers("faults", faults, positive=("controller_mass_scale",),
                     nonnegative=("detection_delay", "joint_velocity_noise_std",
                                  "force_noise_std"), finite=("wall_shift",))
    if faults.noise_seed < 0:
        raise ScenarioError(f"'faults.noise_seed' must be >= 0, got {faults.noise_seed}")
    if faults.joint_velocity_noise_std > 0 and not isinstance(scenario.controller,
                                                              ImpactAwareQpConfig):
        raise ScenarioError("'faults.joint_velocity_noise_std' needs the impact-aware QP "
                            "controller: the reference controller reads no joint state")


def ResolvePolyhedronParameters(scenario: Scenario) -> PolyhedronParameters:
    """The impulse polyhedron's parameters of `scenario`: the QP controller's
    (its `friction` when set, else the wall's), or, under the reference
    controller, the QP paper's with the wall's friction. ScenarioError naming
    the field when one is bad."""
    config = scenario.controller
    if not isinstance(config, ImpactAwareQpConfig):
        return PolyhedronParameters(friction=scenario.wall.friction)
    friction = scenario.wall.friction if config.friction is None else config.friction
    if config.friction is not None:
        require_range("controller.friction", config.friction, 0.0, MAX_FRICTION, "")
    try:
        return PolyhedronParameters(
            friction=friction, restitution=tuple(config.restitution),
            num_generators=config.num_generators, approximation=config.approximation,
            inverse_inertia=config.inverse_inertia, peak_factor=config.peak_factor,
            impact_duration=config.impact_duration)
    except PolyhedronParameterError as error:
        message = str(error)  # "field=value must ..." or a sentence about the field
        raise ScenarioError(f"controller.{message}" if message.startswith(error.field)
                            else f"controller.{error.field}: {message}") from None
