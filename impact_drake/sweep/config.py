"""The benchmark protocol of the jump paper (Sec. V): its YAML schema, loaded
with `yaml_load_typed` (scenario.LoadTypedYamlFile), and the checks the
schema cannot make."""

import dataclasses
import math
import typing
from pathlib import Path

import numpy as np

from impact_drake.batch import CalcJobKinematics, LoadJobScenario, MakeJobScene
from impact_drake.errors import ImpactDrakeError
from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.impulses import check_restitution
from impact_drake.impact.polyhedron import APPROXIMATIONS
from impact_drake.scenario import NUM_JOINTS, LoadTypedYamlFile, ScenarioError
from impact_drake.sweep.paper import PAPER_VELOCITIES
from impact_drake.robot import joint_velocity_limits


class BenchmarkError(ImpactDrakeError):
    """A benchmark file or value that cannot be used; the message names it."""


@dataclasses.dataclass
class ImpactConfiguration:
    """One impact posture (Fig. 2 (a), (c), (e)): a name and initial q (rad)."""
    name: str = ""
    initial_q: typing.List[float] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class TangentialSetConfig:
    """The second experiment set (Sec. V-2): v_n fixed, v_t along
    `tangential_direction_W` (unit, normal to the wall) stepping through
    `tangential_velocities`, all from `configuration`."""
    configuration: str = "a"
    normal_velocity: float = 0.12
    tangential_velocities: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10, 0.11, 0.12])
    tangential_direction_W: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.0, 1.0, 0.0])


@dataclasses.dataclass
class PerturbationConfig:
    """Standard deviations of the Gaussian initial-state perturbations
    (the spread the paper measured, Sec. V)."""
    q_std: float = 0.000954
    v_std: float = 0.0042


@dataclasses.dataclass
class MeasurementConfig:
    """The dq° window around detection (Sec. V-A), the contact-force
    threshold of the impact interval (N), the simulated time after the
    expected impact (s) and how long after the detection each run still
    records (s): the window and the contact must end before that."""
    window_before: float = 0.005
    window_after: float = 0.020
    contact_force_threshold: float = 1.0
    settle_time: float = 0.1
    # With Franka's rate limiter a contact lasts 45-70 ms after the detection
    # (the commanded velocity takes 68 ms or more to reverse).
    record_after_detection: float = 0.15


@dataclasses.dataclass
class PredictionConfig:
    """The coefficient of restitution of eq. 12 and the impulse polyhedron
    (QP paper eqs. 7-12) the measured impulse is checked against; the
    friction coefficient is the scenario wall's."""
    restitution: float = 0.0
    polyhedron_restitution: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.3])
    num_generators: int = 8
    approximation: str = "outer"


@dataclasses.dataclass
class Benchmark:
    """The benchmark protocol. `scenario` is relative to the benchmark file;
    `scenario_overrides` ("dotted.key=VALUE", scenario.ApplyOverrides) are
    applied to it in order, e.g. by `impact-drake sweep --set`."""
    scenario: str = "reference_impact.yaml"
    scenario_overrides: typing.List[str] = dataclasses.field(default_factory=list)
    configurations: typing.List[ImpactConfiguration] = dataclasses.field(default_factory=list)
    normal_velocities: typing.List[float] = dataclasses.field(
        default_factory=lambda: list(PAPER_VELOCITIES))
    repetitions: int = 10
    seed: int = 0
    tangential: TangentialSetConfig = dataclasses.field(default_factory=TangentialSetConfig)
    perturbation: PerturbationConfig = dataclasses.field(default_factory=PerturbationConfig)
    measurement: MeasurementConfig = dataclasses.field(default_factory=MeasurementConfig)
    prediction: PredictionConfig = dataclasses.field(default_factory=PredictionConfig)

    def scenario_source(self) -> tuple[str, tuple[str, ...]]:
        """(scenario path, overrides): the arguments of batch.LoadJobScenario."""
        return self.scenario, tuple(self.scenario_overrides)


def _finite(name: str, value: float, positive: bool = False,
            nonnegative: bool = False) -> float:
    value = float(value)
    if not math.isfinite(value) or (positive and value <= 0) or (nonnegative and value < 0):
        need = "> 0" if positive else ">= 0" if nonnegative else "finite"
        raise BenchmarkError(f"'{name}' must be {need}, got {value}")
    return value


#: The longest measurement window or settle/record time (s) of one impact:
#: the paper's window is 25 ms, an impact's settle time 0.1 s; each second
#: costs about a second of CPU per impact, for all 250.
MAX_MEASUREMENT_TIME = 10.0


def ValidateBenchmark(benchmark: Benchmark) -> Benchmark:
    """Checks values the YAML schema cannot; raises BenchmarkError naming the key."""
    if not benchmark.configurations:
        raise BenchmarkError("'configurations' must list at least one configuration")
    names = [c.name for c in benchmark.configurations]
    for i, c in enumerate(benchmark.configurations):
        if not c.name:
            raise BenchmarkError(f"'configurations[{i}].name' is empty")
        if len(c.initial_q) != NUM_JOINTS:
            raise BenchmarkError(f"'configurations[{i}].initial_q' must have {NUM_JOINTS} "
                                 f"entries, got {len(c.initial_q)}")
        for x in c.initial_q:
            _finite(f"configurations[{i}].initial_q", x)
    if len(set(names)) != len(names):
        raise BenchmarkError(f"'configurations' names must be unique, got {names}")
    for v in benchmark.normal_velocities:
        _finite("normal_velocities", v, positive=True)
    if benchmark.repetitions < 1:
        raise BenchmarkError(f"'repetitions' must be >= 1, got {benchmark.repetitions}")
    if benchmark.seed < 0:
        raise BenchmarkError(f"'seed' must be >= 0, got {benchmark.seed}")
    t = benchmark.tangential
    if t.tangential_velocities and t.configuration not in names:
        raise BenchmarkError(f"'tangential.configuration' is '{t.configuration}', "
                             f"not one of {names}")
    _finite("tangential.normal_velocity", t.normal_velocity, positive=True)
    for v in t.tangential_velocities:
        _finite("tangential.tangential_velocities", v, nonnegative=True)
    direction = np.asarray(t.tangential_direction_W, float)
    if direction.shape != (3,) or not np.all(np.isfinite(direction)) or \
            abs(np.linalg.norm(direction) - 1.0) > 1e-9:
        raise BenchmarkError("'tangential.tangential_direction_W' must be a unit 3-vector, "
                             f"got {t.tangential_direction_W}")
    _finite("perturbation.q_std", benchmark.perturbation.q_std, nonnegative=True)
    _finite("perturbation.v_std", benchmark.perturbation.v_std, nonnegative=True)
    m = benchmark.measurement
    for name in ("window_before", "window_after", "settle_time", "record_after_detection"):
        if _finite(f"measurement.{name}", getattr(m, name), positive=True) > \
                MAX_MEASUREMENT_TIME:
            raise BenchmarkError(f"'measurement.{name}' must be at most "
                                 f"{MAX_MEASUREMENT_TIME:g} s, got {getattr(m, name):.6g}")
    _finite("measurement.contact_force_threshold", m.contact_force_threshold, positive=True)
    if not _finite("measurement.settle_time", m.settle_time) > m.window_after:
        raise BenchmarkError(f"'measurement.settle_time' ({m.settle_time}) must exceed "
                             f"'measurement.window_after' ({m.window_after})")
    if not _finite("measurement.record_after_detection", m.record_after_detection) \
            > m.window_after:
        raise BenchmarkError(f"'measurement.record_after_detection' "
                             f"({m.record_after_detection}) must exceed "
                             f"'measurement.window_after' ({m.window_after})")
    p = benchmark.prediction
    try:
        check_restitution(p.restitution)
    except ImpactValueError as error:
        raise BenchmarkError(f"'prediction.restitution': {error}") from None
    if len(p.polyhedron_restitution) != 2 or not \
            0 <= p.polyhedron_restitution[0] <= p.polyhedron_restitution[1] <= 1:
        raise BenchmarkError("'prediction.polyhedron_restitution' must be [lo, hi] with "
                             f"0 <= lo <= hi <= 1, got {p.polyhedron_restitution}")
    if p.num_generators < 3:
        raise BenchmarkError(f"'prediction.num_generators' must be >= 3, got {p.num_generators}")
    if p.approximation not in APPROXIMATIONS:
        raise BenchmarkError(f"'prediction.approximation' must be one of {APPROXIMATIONS}, "
                             f"got '{p.approximation}'")
    return benchmark


#: The longest simulated approach of one impact, gap / v_n (s). At the paper's
#: 0.08-0.18 m/s the 3 cm gaps take 0.2-0.4 s; 10 s already costs minutes of
#: wall time per impact, and v_n = 1e-6 m/s would take 8 hours of simulated time.
MAX_APPROACH_TIME = 10.0


def CheckBenchmarkVelocities(benchmark: Benchmark) -> Benchmark:
    """Checks each impact's reference velocity v = -v_n n + v_t t against the
    base scene at its configuration's initial_q; BenchmarkError naming the
    entry when
      - the approach gap / v_n is longer than MAX_APPROACH_TIME, or
      - |v| exceeds sum_i |u . J_i| v_max_i (u = v / |v|, J the tool tip's
        translational Jacobian, v_max the joint velocity limits): no joint
        velocity within the limits moves the tip that fast along u.
    The second bound is necessary, not sufficient (it ignores the tool's
    orientation task), so a velocity that passes may still saturate a joint.
    """

    scene = MakeJobScene(*benchmark.scenario_source())
    n = scene.wall_normal_W
    tangent = np.asarray(benchmark.tangential.tangential_direction_W, float)
    _, v_max = joint_velocity_limits(scene.controller_model.plant,
                                     scene.controller_model.robot)
    q_of = {c.name: np.asarray(c.initial_q, float) for c in benchmark.configurations}
    t = benchmark.tangential
    entries = [(f"normal_velocities[{i}]", c.name, v_n, 0.0)
               for c in benchmark.configurations
               for i, v_n in enumerate(benchmark.normal_velocities)]
    entries += [(f"tangential.tangential_velocities[{i}]", t.configuration,
                 t.normal_velocity, v_t) for i, v_t in enumerate(t.tangential_velocities)]
    for entry, name, v_n, v_t in entries:
        q = q_of[name]
        kinematics = CalcJobKinematics(*benchmark.scenario_source(), q, np.zeros(len(q)))
        gap = float(n @ (kinematics.contact_point_W - scene.wall_point_W))
        if gap > 0 and gap / v_n > MAX_APPROACH_TIME:
            raise BenchmarkError(
                f"'{entry if entry.startswith('normal') else 'tangential.normal_velocity'}' "
                f"= {v_n:g} m/s: the {gap:.3f} m approach of configuration "
                f"'{name}' would take {gap / v_n:.3g} s of simulated time, more than "
                f"{MAX_APPROACH_TIME:g} s; use at least {gap / MAX_APPROACH_TIME:.3g} m/s")
        velocity = -v_n * n + v_t * tangent
        speed = float(np.linalg.norm(velocity))
        J = kinematics.J[:, kinematics.actuated_velocity_indices]
        reach = float(np.abs((velocity / speed) @ J) @ v_max)
        if speed > reach:
            raise BenchmarkError(
                f"'{entry}': {speed:g} m/s is beyond the joints' reach at configuration "
                f"'{name}': no joint velocity within the limits moves the tool tip faster "
                f"than {reach:.3f} m/s in that direction")
    return benchmark


def LoadBenchmark(filename: str | Path) -> Benchmark:
    """Loads and validates a benchmark YAML file; BenchmarkError names the problem."""
    path = Path(filename)
    if path.is_dir():
        raise BenchmarkError(f"benchmark '{filename}' is a directory, not a YAML file")
    if not path.is_file():
        raise BenchmarkError(f"benchmark file '{filename}' not found")
    try:
        benchmark = LoadTypedYamlFile(path, Benchmark, f"'{filename}'", hints={
            "'directives'": "; it looks like a scenario (impact-drake simulate), not a "
                            "benchmark such as diagrams/benchmark.yaml"})
    except ScenarioError as error:
        raise BenchmarkError(str(error)) from None
    scenario_path = Path(benchmark.scenario)
    if not scenario_path.is_absolute():
        scenario_path = path.resolve().parent / scenario_path
    if not scenario_path.is_file():
        raise BenchmarkError(f"'scenario': file '{benchmark.scenario}' not found "
                             f"(looked at {scenario_path})")
    benchmark.scenario = str(scenario_path)
    benchmark = ValidateBenchmark(benchmark)
    LoadJobScenario(benchmark.scenario)  # a bad scenario file raises its own ScenarioError
    try:
        return ApplyScenarioOverrides(benchmark, ())
    except ScenarioError as error:
        raise BenchmarkError(f"'{filename}': 'scenario_overrides': {error}") from None


def ApplyScenarioOverrides(benchmark: Benchmark, overrides: typing.Iterable[str]) -> Benchmark:
    """`benchmark` with `overrides` appended to its scenario_overrides, all
    checked by applying them to the base scenario (scenario.ApplyOverrides),
    and its velocities checked on the scene they give (CheckBenchmarkVelocities);
    ScenarioError "KEY=VALUE: why" for a bad override."""
    benchmark = dataclasses.replace(
        benchmark, scenario_overrides=list(benchmark.scenario_overrides) + list(overrides))
    LoadJobScenario(*benchmark.scenario_source())
    return CheckBenchmarkVelocities(benchmark)
