"""The scenario schema: the dataclasses a `diagrams/*.yaml` file is loaded
into (Drake's `yaml_load_typed`, yaml_io.py), the model and choice names they
take, and ScenarioError. No validation here (validate.py) and no YAML engine
(yaml_io.py)."""

import dataclasses
import typing

from pydrake.multibody.plant import MultibodyPlantConfig

from impact_drake.errors import ImpactDrakeError
from impact_drake.paths import PACKAGE_NAME

NUM_JOINTS = 7

#: The largest scenario or benchmark file (and --set value) read, in bytes. The
#: biggest shipped one is 3.8 kB; PyYAML composes about 50 kB/s, so this bounds
#: the parse at about a second instead of minutes for a runaway file.
MAX_YAML_BYTES = 64 * 1024


class ScenarioError(ImpactDrakeError):
    """A scenario file or value that cannot be used; the message says which."""


@dataclasses.dataclass
class WallConfig:
    """The compliant wall's contact parameters. Its pose is the weld of the
    scene directives (`directives`): the wall frame sits on the contact face,
    its +z axis the outward normal, toward the robot. Stiffness (N/m) and
    Hunt-Crossley dissipation (s/m) are those of compliant point contact; the
    tool tip is rigid."""
    friction: float = 0.279          # Coulomb friction of the contact (tool gets the same)
    stiffness: float = 8.0e4         # point-contact stiffness, N/m
    dissipation: float = 20.0        # Hunt-Crossley dissipation, s/m


@dataclasses.dataclass
class ReferenceControllerConfig:
    """The simple reference controller: drive the tool at `approach_speed`
    against the wall normal, pull back on detection (see
    systems/reference_controller.py)."""
    approach_speed: float = 0.15
    approach_direction_W: typing.Optional[typing.List[float]] = None
    ramp_time: float = 0.1
    retract_speed: float = 0.1
    retract_duration: float = 0.2
    orientation_gain: float = 5.0
    posture_gain: float = 1.0
    control_period: float = 0.001
    # The tick's math by a numba kernel (compiled_commands.reference_joint_velocity) when
    # numba is installed (the `fast` extra); false, or without numba: numpy.
    compiled: bool = True


@dataclasses.dataclass
class ImpactBoundsConfig:
    """What both impact-aware QPs (single and dual arm) take alike: the
    impulse polyhedron's restitution range, generators, approximation and
    inverse inertia (QP paper eqs. 7-12, 20-24), and the impulsive-torque bound
    J^T a iota / dt within +-impulsive_torque_bounds (eq. 30, a = peak_factor,
    dt = impact_duration)."""
    restitution: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.3])
    num_generators: int = 8
    approximation: str = "outer"
    inverse_inertia: str = "crb"
    peak_factor: float = 3.0
    impact_duration: float = 0.018
    impulsive_torque_bounds: typing.List[float] = dataclasses.field(
        default_factory=lambda: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])


@dataclasses.dataclass
class CalibratedSetConfig:
    """The calibrated form's impulse set as `impact-drake calibrate` fits it
    (impact/calibrated_impulses.py): along the wall normal, a tangent and
    their cross product, the impulse at approach speed s lies in
    [lo, hi] of offset_impulse (N s) plus s times [lo, hi] of
    impulse_per_speed (N s per m/s), for s up to max_speed; then where it was
    taken."""
    normal_W: typing.List[float] = dataclasses.field(default_factory=list)
    tangent_W: typing.List[float] = dataclasses.field(default_factory=list)
    offset_impulse: typing.List[typing.List[float]] = dataclasses.field(default_factory=list)
    impulse_per_speed: typing.List[typing.List[float]] = dataclasses.field(
        default_factory=list)
    max_speed: float = 0.0
    # Where it was taken: the impact posture, the wall, the simulated plant's
    # drives, the form of the loop, and each impact's speed and impulse.
    q_contact: typing.List[float] = dataclasses.field(default_factory=list)
    wall: WallConfig = dataclasses.field(default_factory=WallConfig)
    plant_drive_model: str = ""
    loop_form: str = ""
    speeds: typing.List[float] = dataclasses.field(default_factory=list)
    impulses_W: typing.List[typing.List[float]] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class ImpactAwareQpConfig(ImpactBoundsConfig):
    """The impact-aware task-space QP (the QP paper eqs. 34-36); the
    polyhedron and bound fields are ImpactBoundsConfig's."""
    impact_aware: bool = True
    reference_velocity: float = 0.5
    weights: typing.Dict[str, float] = dataclasses.field(default_factory=lambda: {
        "contact_velocity": 100.0, "orientation": 10.0, "posture": 1.0,
        "regularization": 1e-4})
    task_gains: typing.Dict[str, float] = dataclasses.field(default_factory=lambda: {
        "contact_velocity": 50.0, "orientation": 50.0, "posture_kp": 10.0,
        "posture_kd": 6.0})
    friction: typing.Optional[float] = None
    acceleration_limit: float = 15.0
    aware_distance: float = 0.08
    expected_wall_offset: float = 0.0
    # Which impulses the aware constraints (eqs. 29-32) hold for: robust (every
    # vertex of the polyhedron), lambda (the paper's: one impulse K lambda the
    # QP chooses, eq. 33) or predicted (every impulse of the model's predicted
    # set, impact/predicted_impulses.py) or calibrated (every impulse of
    # `calibrated_set`, impact/calibrated_impulses.py). None: from `robust`,
    # else lambda.
    form: typing.Optional[str] = None
    # The calibrated form's set (`impact-drake calibrate` writes it).
    calibrated_set: typing.Optional[CalibratedSetConfig] = None
    # Where the calibrated set comes from: offline (calibrated_set, from
    # `impact-drake calibrate`) or online (`impact-drake calibrate` learns it
    # hit by hit, calibration/learning.py). See CALIBRATION_MODES.
    calibration: str = "offline"
    # A vertex form (robust, predicted, calibrated) also holds the approach
    # speed at the impact to at most this (m/s; None: no such cap). The
    # calibration impacts run so (calibration/impacts.py).
    max_approach_speed: typing.Optional[float] = None
    # Deprecated spelling of form: true is robust, false lambda.
    robust: typing.Optional[bool] = None
    # The MathematicalProgram's solver: osqp (ADMM), daqp (dual active set) or
    # clarabel (interior point).
    solver: str = "osqp"
    # The tick's math (task cost, acceleration box; the robust form's aware
    # block and its predictions) by numba kernels (impact/compiled.py) when
    # numba is installed (the `fast` extra); false, or without numba: numpy.
    compiled: bool = True
    centroidal_constraints: bool = False
    # Bounds of eqs. 31-32 when centroidal_constraints is on (the paper gives
    # none for a fixed base): |c_dot_xy| (m/s) and |L_c| (N m s), post-impact.
    com_velocity_bounds: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.5, 0.5])
    angular_momentum_bounds: typing.List[float] = dataclasses.field(
        default_factory=lambda: [2.0, 2.0, 2.0])
    retract_speed: float = 0.1
    retract_duration: float = 0.2
    control_period: float = 0.001


#: The QP solvers a controller may name (`controller.solver`, `dual_arm.solver`).
SOLVERS = ("osqp", "daqp", "clarabel")

#: Where the calibrated form's set comes from (`controller.calibration`).
CALIBRATION_MODES = ("offline", "online")

#: The forms of the impact-aware constraints (`controller.form`).
CONTROLLER_FORMS = ("robust", "lambda", "predicted", "calibrated")


@dataclasses.dataclass
class ImpactDetectorConfig:
    """Impact detection rules: the QP paper's joint-torque rule
    sum_{i=5,6} |tau_i - tau_i^ref| > torque_threshold, and a contact-force
    threshold (newtons). `rules` lists the active ones."""
    rules: typing.List[str] = dataclasses.field(default_factory=lambda: ["force"])
    force_threshold: float = 20.0
    torque_threshold: float = 2.5
    torque_joints: typing.List[int] = dataclasses.field(default_factory=lambda: [5, 6])


@dataclasses.dataclass
class MeshcatConfig:
    """Meshcat settings; `camera_*` are world positions in metres."""
    publish_period: float = 1.0 / 64.0
    show_contact_forces: bool = True
    camera_position: typing.List[float] = dataclasses.field(
        default_factory=lambda: [1.1, -1.1, 0.8])
    camera_target: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.35, 0.0, 0.35])
    show_polyhedron: bool = True
    polyhedron_scale: float = 0.4   # metres per N s, for the polyhedron at the tool tip


@dataclasses.dataclass
class FaultInjectionConfig:
    """Faults injected into the simulation (the `impact-drake faults`
    campaign); every default is off and leaves the diagram as without it."""
    wall_shift: float = 0.0                # m, simulated wall moved along its normal (+ nearer)
    detection_delay: float = 0.0           # s, pure delay of the detection signal to the controller
    joint_velocity_noise_std: float = 0.0  # rad/s, noise on the controller's joint velocities
    force_noise_std: float = 0.0           # N, Gaussian noise per component of the detector's force
    controller_mass_scale: float = 1.0     # factor on the controller model's link masses, inertias
    noise_seed: int = 0                    # seed of the noise sources (reproducible runs)


@dataclasses.dataclass
class Scenario:
    """One runnable simulation."""
    plant_config: MultibodyPlantConfig = dataclasses.field(
        default_factory=lambda: MultibodyPlantConfig(
            time_step=0.0005, discrete_contact_approximation="similar",
            contact_model="point"))
    directives: str = f"package://{PACKAGE_NAME}/panda_wall.dmd.yaml"
    # The simulated plant's drives: fr3_reflected_inertia (FR3 reflected inertia,
    # models/panda_arm.urdf), rigid (links only) or elastic (each rotor behind a
    # torsional spring-damper). See DRIVE_MODELS and ELASTIC below.
    plant_drive_model: str = "fr3_reflected_inertia"
    # The elastic drive model's joint stiffness K (N m/rad, > 0) and damping D
    # (N m s/rad, >= 0; default: the gears' catalogue hysteresis as a viscous
    # damper, elastic_drives.default_joint_damping) between each rotor and its
    # link: one entry for every joint, or one per joint. Only with
    # plant_drive_model: elastic.
    plant_joint_stiffness: typing.List[float] = dataclasses.field(default_factory=list)
    plant_joint_damping: typing.List[float] = dataclasses.field(default_factory=list)
    # The controller's own nominal model, never simulated: gaz, gaz_reflected or
    # cad. See scene.CONTROLLER_MODELS.
    controller_model: str = "gaz"
    robot_model: str = "panda"
    contact_body: str = "impact_tool"
    tool_tip_frame: str = "tool_tip"
    wall_model: str = "wall"
    initial_q: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.2, 0.0, -2.0, 0.0, 2.2, 0.785])
    wall: WallConfig = dataclasses.field(default_factory=WallConfig)
    controller: typing.Union[ReferenceControllerConfig, ImpactAwareQpConfig] = \
        dataclasses.field(default_factory=ReferenceControllerConfig)
    impact_detector: ImpactDetectorConfig = dataclasses.field(
        default_factory=ImpactDetectorConfig)
    duration: float = 1.0
    visualization: MeshcatConfig = dataclasses.field(default_factory=MeshcatConfig)
    faults: FaultInjectionConfig = dataclasses.field(default_factory=FaultInjectionConfig)
    # Franka's command path: the controller's desired state reaches the joint PD
    # through libfranka's rate limiter (systems/franka_rate_limiter.py, the
    # Panda's velocity, acceleration and jerk limits). false: directly, for
    # comparison only (a real Panda cannot follow such a command).
    franka_rate_limiter: bool = True


#: The simulated plant's drive models (`plant_drive_model`), single- and dual-arm:
#: fr3_reflected_inertia: each joint's reflected inertia gear_ratio^2 *
#: rotor_inertia on the diagonal of M (the values and their source are in
#: models/panda_arm.urdf); rigid: no drive inertia (links only). The single-arm
#: plant also has `elastic`: each rotor behind a torsional spring-damper
#: (scene.py).
DRIVE_MODELS = ("fr3_reflected_inertia", "rigid")
ELASTIC = "elastic"
SINGLE_ARM_DRIVE_MODELS = DRIVE_MODELS + (ELASTIC,)

#: The controller's nominal models (`controller_model`; scene.CONTROLLER_MODELS
#: says what each is built from).
CONTROLLER_MODEL_NAMES = ("gaz", "gaz_reflected", "cad")
