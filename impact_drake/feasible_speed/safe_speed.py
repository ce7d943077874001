"""The simulated safe speed: the highest constant approach speed at which the
simulated impact keeps every measured impulsive torque (eq. 16 with the
measured impulse, the summary's `measured_impulsive_torque`) and every
post-impact joint velocity within bounds.

One job is one impact from a start posture backed off from the contact
posture, so that the tool reaches the wall at full speed, in one of two
loops (`ORACLES`):

  closed_loop: the controller under test: the scenario's own QP, rate
    limiter, detector and post-impact switch (Remark 5.1), with its
    impact-aware rows replaced by a commanded contact speed (the unaware QP
    at reference_velocity = the speed). A reference-controller scenario's
    closed loop is the reference controller itself;
  reference: the baseline, the jump paper's kinematic robot (Sec. V): the
    reference controller at a fixed tool speed along -n, orientation held,
    retract on detection, through the same rate limiter and detector;
  braking: the scenario's own approach, at its impact posture only: from
    its own start at its reference velocity, braking in its aware zone to
    the commanded contact speed, as its form brakes to its limit (the
    robust rows with no bound, controller.max_approach_speed = the speed).

Jobs are plain values for Dask workers; `FindSimulatedSafeSpeeds` scans and
bisects each posture's speed (bisection.py) with every round's impacts run
as a batch (impact_drake.batch.RunBatch).
"""

import dataclasses

import numpy as np

from impact_drake.batch import LoadJobScenario, MakeJobScene, RunBatch, Vector
from impact_drake.feasible_speed.bisection import bisect_safe_speeds, SpeedSearch
from impact_drake.postures import ImpactPostureSolver
from impact_drake.output import to_json
from impact_drake.verdict import JudgeBounds, impact_bounds
from impact_drake.scenario import ImpactAwareQpConfig, ReferenceControllerConfig, Scenario
from impact_drake.single_arm.impact_report import JUMP_WINDOW_AFTER, AnalyzeImpact
from impact_drake.single_arm.simulation import RunSimulation

#: The bisection's bracket (m/s) and its relative tolerance (the issue's 2 %).
SPEED_FLOOR, SPEED_CEILING, SPEED_TOLERANCE = 0.005, 0.5, 0.02
#: The braking oracle's bracket: its tool crosses the aware zone (8 cm in
#: Experiment 1) at the commanded speed, 4 s at 0.02 m/s, 16 s at the others'
#: floor; 0.2 m/s is 4 times the closed loop's safe speed in Experiment 1.
BRAKING_FLOOR, BRAKING_CEILING = 0.02, 0.2
#: The braking oracle's rows bound nothing but the approach speed: every
#: impulsive torque bound this high (N m; its runs measure at most 20).
UNBOUNDED_TORQUE = 1.0e4

#: The reference controller's ramp to the approach speed (s), and how long the
#: tool runs at full speed before it reaches the wall (at least, s and m).
RAMP_TIME = 0.1
FULL_SPEED_TIME, FULL_SPEED_DISTANCE = 0.1, 0.002

#: Simulated time after the contact (s): the impact, the detection and the
#: report's post-impact window (impact_report.JUMP_WINDOW_AFTER) with margin.
SETTLE_TIME = 0.15

#: The closed loop's QP reaches its commanded speed through its velocity task
#: (first order, gain task_gains.contact_velocity): the tool runs this many
#: time constants (98 %), then QP_FULL_SPEED_TIME, before it reaches the wall.
QP_SETTLING_TIME_CONSTANTS = 4.0
QP_FULL_SPEED_TIME = 0.05

#: The simulated approach lasts this many times its nominal time (approach_gap).
APPROACH_TIME_FACTOR = 2.0

#: The loops a safe speed is found in (see the module docstring), and each
#: one's bracket.
ORACLES = ("closed_loop", "reference", "braking")
BRACKETS = {"closed_loop": (SPEED_FLOOR, SPEED_CEILING), "reference": (SPEED_FLOOR, SPEED_CEILING),
            "braking": (BRAKING_FLOOR, BRAKING_CEILING)}

#: Speeds the first round scans per posture (bisection.py), so that a verdict
#: that is not monotone in speed shows its unsafe pockets.
SCAN_POINTS = 12


@dataclasses.dataclass(frozen=True)
class SafeSpeedJob:
    """One impact: the base scenario (absolute path, --set overrides), the
    contact posture, the approach speed."""
    scenario: str
    overrides: tuple
    posture: int
    q_contact: tuple
    speed: float
    oracle: str = "closed_loop"


@dataclasses.dataclass(frozen=True)
class SafeSpeedRun:
    """One impact's measured figures against the bounds."""
    speed: float
    safe: bool
    impact: bool
    contact_velocity: float | None
    torque_ratio: Vector | None         # |measured impulsive torque| / bound, per joint
    velocity_ratio: Vector | None       # max |post-impact q_dot| / limit, per joint
    link_torque_jump: Vector | None     # peak |delta tau_J| per joint, N m
    # the verdict's tightest bound: {joint (1-based), quantity, ratio}
    binding: dict | None = None
    # False when the posture cannot back off far enough from the wall to reach
    # the speed (then not simulated, and counted unsafe: the speed is out of reach)
    start_reachable: bool = True


def ConstantSpeedScenario(base: Scenario, q_start: np.ndarray, normal_W: np.ndarray,
                          speed: float, duration: float, oracle: str) -> Scenario:
    """`base` from q_start at a commanded contact `speed` along -n in the
    `oracle`'s loop: the closed loop's QP without its aware rows at
    reference_velocity = speed, or the reference controller (retracting as
    the base's controller does)."""
    config = base.controller
    if oracle == "closed_loop" and isinstance(config, ImpactAwareQpConfig):
        controller = dataclasses.replace(config, impact_aware=False,
                                         reference_velocity=float(speed))
    else:
        controller = ReferenceControllerConfig(
            approach_speed=float(speed), approach_direction_W=(-np.asarray(normal_W)).tolist(),
            ramp_time=RAMP_TIME, retract_speed=config.retract_speed,
            retract_duration=config.retract_duration)
    return dataclasses.replace(base, initial_q=list(map(float, q_start)),
                               controller=controller, duration=float(duration))


def BrakingScenario(base: Scenario, speed: float, duration: float) -> Scenario:
    """`base` from its own start, its QP braking in its aware zone to the
    contact `speed`: the robust rows with every impulsive torque bound at
    UNBOUNDED_TORQUE and max_approach_speed = speed."""
    config = base.controller
    controller = dataclasses.replace(
        config, impact_aware=True, form="robust", robust=None, calibrated_set=None,
        calibration="offline", max_approach_speed=float(speed),
        impulsive_torque_bounds=[UNBOUNDED_TORQUE] * len(config.impulsive_torque_bounds))
    return dataclasses.replace(base, controller=controller, duration=float(duration))


def braking_time(speed: float, base: Scenario, start_gap: float) -> float:
    """The braking approach's nominal time (s): at the reference velocity
    (after the velocity task's QP_SETTLING_TIME_CONSTANTS) to the aware zone,
    then through it at `speed`."""
    config = base.controller
    aware = min(config.aware_distance, start_gap)
    return (qp_settling_time(config) + (start_gap - aware) / config.reference_velocity
            + aware / speed)


def qp_settling_time(config: ImpactAwareQpConfig) -> float:
    """How long the QP's first-order velocity task (gain
    task_gains.contact_velocity) takes to reach its commanded speed (s):
    QP_SETTLING_TIME_CONSTANTS time constants."""
    return QP_SETTLING_TIME_CONSTANTS / config.task_gains["contact_velocity"]


def approach_gap(speed: float, base: Scenario, oracle: str) -> tuple[float, float]:
    """(the tip's distance from the wall at the start (m), the time to reach
    it (s)): the ramp (the reference controller's, or the QP velocity task's
    QP_SETTLING_TIME_CONSTANTS) plus the full-speed run."""
    config = base.controller
    if oracle == "closed_loop" and isinstance(config, ImpactAwareQpConfig):
        settle = qp_settling_time(config)
        gap = speed * settle + max(FULL_SPEED_DISTANCE, speed * QP_FULL_SPEED_TIME)
        return gap, settle + gap / speed
    gap = speed * RAMP_TIME / 2.0 + max(FULL_SPEED_DISTANCE, speed * FULL_SPEED_TIME)
    return gap, RAMP_TIME + (gap - speed * RAMP_TIME / 2.0) / speed


def link_torque_jump(result, report) -> np.ndarray:
    """Peak |tau_J(t) - tau_J(t^-)| per joint from the first contact to the
    report's post-impact window, tau_J = u - B q_ddot (the link-side sensor,
    systems/joint_torque_sensor.py) from the logged actuation and velocities."""
    B = result.built.scene.reflected_inertia
    q_ddot = np.gradient(result.v, result.times, axis=1)
    tau_J = result.net_actuation - B[:, None] * q_ddot
    before = np.flatnonzero(result.times < report.contact_start)
    window = (result.times >= report.contact_start) & (
        result.times <= result.impact_time + JUMP_WINDOW_AFTER)
    pre = tau_J[:, before[-1]] if before.size else tau_J[:, 0]
    return np.abs(tau_J[:, window] - pre[:, None]).max(axis=1)


def RunSafeSpeedJob(job: SafeSpeedJob) -> SafeSpeedRun:
    """Simulates one impact and checks it against the bounds."""

    base = LoadJobScenario(job.scenario, job.overrides)
    scene = MakeJobScene(job.scenario, job.overrides)
    scenario = _JobScenario(job, base, scene)
    if scenario is None:  # this posture cannot start far enough back for this speed
        return SafeSpeedRun(job.speed, False, False, None, None, None, None,
                            start_reachable=False)
    result = RunSimulation(scenario, progress=False)
    report = AnalyzeImpact(result)
    if report is None:
        return SafeSpeedRun(job.speed, False, False, None, None, None, None)
    bounds = np.asarray(impact_bounds(base).impulsive_torque_bounds, float)
    plant, robot = scene.plant, scene.robot
    v_limits = plant.GetVelocitiesFromArray(robot, plant.GetVelocityUpperLimits())
    verdict = JudgeBounds(report.measured_impulsive_torque, bounds,
                          report.max_abs_post_impact_joint_velocity, v_limits)
    tightest = verdict.tightest
    return SafeSpeedRun(job.speed, verdict.safe, True, float(report.contact_velocity),
                        tuple(verdict.ratios["impulsive_torque"].tolist()),
                        tuple(verdict.ratios["post_impact_velocity"].tolist()),
                        tuple(link_torque_jump(result, report).tolist()),
                        binding={"joint": tightest.joint, "quantity": tightest.quantity,
                                 "ratio": tightest.ratio})


def _JobScenario(job: SafeSpeedJob, base: Scenario, scene) -> Scenario | None:
    """The scenario of one job's impact (see the module docstring), None when
    the posture cannot start far enough back for the speed. Its duration is
    twice the nominal approach (a QP's posture task slows a slow approach: at
    0.01 m/s commanded the tool meets the wall at 0.008) and SETTLE_TIME."""
    solver = ImpactPostureSolver(scene.controller_model)
    n = scene.wall_normal_W
    if job.oracle == "braking":
        X_WT, _ = solver.ToolPose(np.asarray(base.initial_q, float))
        approach_time = braking_time(job.speed, base,
                                     float(n @ (X_WT.translation() - scene.wall_point_W)))
        return BrakingScenario(base, job.speed,
                               APPROACH_TIME_FACTOR * approach_time + SETTLE_TIME)
    q_contact = np.asarray(job.q_contact, float)
    X_WT, _ = solver.ToolPose(q_contact)
    gap, approach_time = approach_gap(job.speed, base, job.oracle)
    axis_T = X_WT.rotation().inverse() @ (-n)
    q_start = solver.Solve(q_contact, X_WT.translation() + gap * n, axis_T, -n,
                           X_WT.rotation())
    if q_start is None:
        return None
    return ConstantSpeedScenario(base, q_start, n, job.speed,
                                 APPROACH_TIME_FACTOR * approach_time + SETTLE_TIME, job.oracle)


@dataclasses.dataclass(frozen=True)
class SafeSpeedResult:
    """One posture's search in one loop (`oracle`): the safe speed (None
    below the floor), whether it is the ceiling (safe at every speed tried),
    the run at that speed, the lowest unsafe run, and the unsafe speeds met
    below a safe one (the verdict is not monotone there)."""
    speed: float | None
    at_ceiling: bool
    safe_run: SafeSpeedRun | None
    unsafe_run: SafeSpeedRun | None
    evaluations: int
    oracle: str = "closed_loop"
    unsafe_pockets: tuple = ()

    @property
    def contact_speed(self) -> float | None:
        """The safe run's measured contact speed (m/s): what a form's limit
        compares with (the closed loop's QP meets the wall a little below its
        commanded speed); None without a safe run."""
        return None if self.safe_run is None else self.safe_run.contact_velocity

    def to_json(self) -> dict:
        """feasible_speed.json's `simulated_safe_speed`, `reference_safe_speed`
        and `braking_safe_speed` (docs/output.md)."""
        # The bound the lowest unsafe run broke most, else the safe run's nearest.
        judged = self.unsafe_run or self.safe_run
        return {"speed": self.speed, "oracle": self.oracle, "at_ceiling": self.at_ceiling,
                "tolerance": SPEED_TOLERANCE, "bracket": list(BRACKETS[self.oracle]),
                "impacts_simulated": self.evaluations,
                "binding": judged.binding if judged else None,
                "unsafe_pockets": list(self.unsafe_pockets),
                "contact_velocity": self.safe_run.contact_velocity if self.safe_run else None,
                "link_torque_jump": list(self.safe_run.link_torque_jump)
                if self.safe_run and self.safe_run.link_torque_jump else None,
                "safe_run": to_json(self.safe_run),
                "lowest_unsafe_run": to_json(self.unsafe_run)}


def _result(search: SpeedSearch, runs: dict, oracle: str) -> SafeSpeedResult:
    unsafe = None if not search.hi_verified else runs[search.hi]
    return SafeSpeedResult(speed=search.safe_speed,
                           at_ceiling=bool(search.lo_verified and search.lo >= search.ceiling),
                           safe_run=runs.get(search.lo) if search.lo_verified else None,
                           unsafe_run=unsafe, evaluations=len(search.evaluations),
                           oracle=oracle, unsafe_pockets=tuple(search.unsafe_pockets))


def FindSimulatedSafeSpeeds(scenario_path: str, overrides: tuple, postures: list,
                            num_workers: int = 1, scheduler: str | None = None,
                            progress: bool = True, oracle: str = "closed_loop"
                            ) -> list[SafeSpeedResult]:
    """The simulated safe speed at each contact posture in the `oracle`'s loop
    (ORACLES): a scan of SCAN_POINTS speeds, then bisection to SPEED_TOLERANCE
    in its BRACKETS; each round's impacts are a batch of Dask
    tasks (impact_drake.batch.RunBatch)."""
    if oracle not in ORACLES:
        raise ValueError(f"oracle must be one of {ORACLES}, got {oracle!r}")
    runs = [dict() for _ in postures]
    rounds = [0]

    def evaluate(requests):
        rounds[0] += 1
        jobs = [SafeSpeedJob(scenario_path, tuple(overrides), i,
                             tuple(map(float, postures[i])), float(speed), oracle)
                for i, speed in requests]
        results, _ = RunBatch(RunSafeSpeedJob, jobs, num_jobs=num_workers, scheduler=scheduler,
                              progress=(f"safe speed ({oracle.replace('_', ' ')}), round "
                                        f"{rounds[0]}") if progress else None)
        for job, run in zip(jobs, results):
            runs[job.posture][job.speed] = run
        return [run.safe for run in results]

    searches = bisect_safe_speeds(evaluate, len(postures), *BRACKETS[oracle],
                                  SPEED_TOLERANCE, parallel=max(num_workers, len(postures)),
                                  scan_points=SCAN_POINTS)
    return [_result(search, runs[i], oracle) for i, search in enumerate(searches)]
