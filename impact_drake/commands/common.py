"""Helpers shared by the command modules."""

import argparse
import dataclasses
import math
import os
import sys
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams

from impact_drake.dual_arm.scenario import ValidateDualArmScenario
from impact_drake.errors import ImpactDrakeError
from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.linalg import unit_vector
from impact_drake.output import OutputSet
from impact_drake.scenario import (
    ApplyOverrides, LoadScenario, Scenario, ScenarioError, ScenarioFiles, ValidateScenario,
    resolve_model_path)
from impact_drake.robot import joint_limit_violations
from impact_drake.scene import CONTROLLER_MODELS, MakeControllerModel, MakeScene



class UsageError(ImpactDrakeError):
    """Bad command-line input; the message says which."""


#: Where Meshcat listens unless --meshcat-host says otherwise: this machine only.
MESHCAT_HOST = "localhost"


def add_meshcat_host_argument(parser: argparse.ArgumentParser) -> None:
    """The `--meshcat-host HOST` flag (args.meshcat_host)."""
    parser.add_argument("--meshcat-host", default=MESHCAT_HOST, metavar="HOST",
                        help="interface Meshcat listens on (default: %(default)s, this "
                             "machine only; '*' opens the unauthenticated server to the "
                             "network)")


def add_batch_arguments(parser, repetitions_help):
    """The flags of a batch of impacts on Dask (`sweep`, `faults`): --jobs,
    --repetitions, --scheduler."""
    parser.add_argument("--jobs", type=int, default=None,
                        help="local worker processes (default: all cores)")
    parser.add_argument("--repetitions", type=int, default=None, help=repetitions_help)
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="a running Dask scheduler (tcp://host:8786) to send the impacts "
                             "to (default: a local cluster of --jobs processes)")


#: The most impacts one batch (tasks x repetitions) may run: the 250-impact
#: benchmark x 400. Each job and record stays in memory (about 10 kB each).
MAX_BATCH_TASKS = 100_000
#: Worker processes per core at most (each takes about 300 MB; beyond the cores
#: they only share them).
MAX_WORKERS_PER_CORE = 4


def check_batch_arguments(args):
    """UsageError for a --jobs or --repetitions below 1, or --repetitions over
    MAX_BATCH_TASKS; returns the worker processes to use (--jobs, default: all
    cores; at most MAX_WORKERS_PER_CORE per core, and batch.worker_count
    caps them at the tasks), with a warning above the core count."""
    for flag, value in (("--jobs", args.jobs), ("--repetitions", args.repetitions)):
        if value is not None and value < 1:
            raise UsageError(f"{flag} must be >= 1, got {value}")
    if args.repetitions is not None and args.repetitions > MAX_BATCH_TASKS:
        raise UsageError(f"--repetitions must be <= {MAX_BATCH_TASKS}, got {args.repetitions}")
    cores = os.cpu_count() or 1
    if args.jobs is not None and args.jobs > cores and args.scheduler is None:
        capped = min(args.jobs, MAX_WORKERS_PER_CORE * cores)
        print(f"warning: --jobs {args.jobs} is more than this machine's {cores} cores: the "
              f"workers share them (at most {capped} processes, and no more than the "
              "tasks)", file=sys.stderr)
        return capped
    return args.jobs or cores


def check_batch_size(tasks_per_repetition: int, repetitions: int, what: str) -> None:
    """UsageError when `tasks_per_repetition` x `repetitions` is over
    MAX_BATCH_TASKS (checked before any job is made)."""
    total = tasks_per_repetition * repetitions
    if total > MAX_BATCH_TASKS:
        raise UsageError(f"{what}: {tasks_per_repetition} impacts x {repetitions} "
                         f"repetitions = {total}, more than {MAX_BATCH_TASKS}; lower the "
                         "repetitions")


def MakeMeshcat(host: str = MESHCAT_HOST, port: int = 0):
    """A Meshcat server on `port` of `host` (0: a free port; offline: no CDN,
    no network). Warns on stderr when `host` is not localhost: Meshcat has no
    authentication. UsageError naming the host and port when it cannot listen."""
    if not host.strip():
        raise UsageError("--meshcat-host is empty; give a host name, e.g. localhost")
    if host not in ("localhost", "127.0.0.1", "::1"):
        print(f"warning: --meshcat-host {host}: Meshcat listens beyond this machine, "
              "without authentication", file=sys.stderr)
    try:
        return Meshcat(MeshcatParams(host=host, port=port))
    except RuntimeError as error:
        if port:
            raise UsageError(f"--meshcat-port {port}: {error} (is the port in use? "
                             "--meshcat-port picks another)") from None
        raise UsageError(f"--meshcat-host {host}: {error}") from None


def scenario_outputs(path: str | Path, scenario: Scenario) -> OutputSet:
    """An OutputSet whose inputs are scenario file `path`, its `base:` files
    and its directives: no output may overwrite them."""
    return OutputSet(inputs=[*ScenarioFiles(path), resolve_model_path(scenario.directives)])


def parse_vector(text, length, flag):
    """`text` ("x1,x2,...") as a finite float array of `length` entries.

    Raises UsageError naming `flag` and the value: wrong count, an entry that
    is not a number, or NaN / inf.
    """
    entries = [entry.strip() for entry in str(text).split(",")]
    if len(entries) != length:
        raise UsageError(f"{flag} needs {length} comma-separated numbers, "
                         f"got {len(entries)} in '{text}'")
    values = []
    for entry in entries:
        try:
            values.append(float(entry))
        except ValueError:  # float()'s own: not a number
            raise UsageError(f"{flag} '{text}': '{entry}' is not a number") from None
    array = np.array(values)
    if not np.all(np.isfinite(array)):
        raise UsageError(f"{flag} '{text}' has a non-finite entry (NaN or inf)")
    return array


def add_set_argument(parser: argparse.ArgumentParser) -> None:
    """The repeatable `--set dotted.key=VALUE` flag (args.overrides) that
    LoadCommandScenario applies after the scenario file and its bases."""
    parser.add_argument("--set", action="append", default=[], dest="overrides",
                        metavar="KEY=VALUE",
                        help="override a scenario field, VALUE in YAML, e.g. "
                             "--set controller.form=predicted (repeatable)")


def LoadCommandScenario(args: argparse.Namespace, kind=None,
                        lacks: str = "no single arm's impact state to evaluate") -> Scenario:
    """The scenario args.scenario of `kind` (kinds.ScenarioKind) with each
    --set of args.overrides applied and validated; UsageError "--set
    KEY=VALUE: why" for a bad override. Without `kind` the command serves
    single-arm scenarios only, and a dual-arm one is refused with what the
    dual-arm kind `lacks`."""
    from impact_drake.registry import RequireSingleArm  # deferred: its kinds, 0.12 s
    if kind is None:
        RequireSingleArm(args.scenario, f"impact-drake {args.command}", lacks)
    load, override = ((LoadScenario, ApplyOverrides) if kind is None
                      else (kind.Load, kind.Override))
    scenario = load(args.scenario)
    try:
        scenario = override(scenario, args.overrides)
    except ScenarioError as error:
        raise UsageError(f"--set {error}") from None
    check_duration_flag(args, scenario)
    return scenario


def check_duration_flag(args: argparse.Namespace, scenario) -> None:
    """A --duration flag (when the command has one) checked as the scenario's
    duration is (the cap, and every period's step count over it); UsageError
    naming --duration."""
    duration = getattr(args, "duration", None)
    if duration is None:
        return
    if not (isinstance(duration, float) and math.isfinite(duration) and duration > 0):
        raise UsageError(f"--duration must be finite and > 0, got {duration}")
    try:
        if hasattr(scenario, "humanoid"):
            # deferred: the humanoid's scenario module, 0.1 s, for a humanoid only
            from impact_drake.humanoid.scenario import ValidateHumanoidScenario
            ValidateHumanoidScenario(dataclasses.replace(scenario, duration=duration), "")
        elif hasattr(scenario, "dual_arm"):
            ValidateDualArmScenario(dataclasses.replace(scenario, duration=duration), "")
        else:
            ValidateScenario(dataclasses.replace(scenario, duration=duration))
    except ScenarioError as error:
        raise UsageError(f"--duration {duration:g}: "
                         f"{str(error).removeprefix(': ')}") from None


def add_impact_state_arguments(parser, default_scenario):
    """--scenario, --set, --q, --velocity, --normal: the pre-impact state that
    the `predict` and `polyhedron` commands evaluate (world coordinates)."""
    parser.add_argument("--scenario", default=str(default_scenario),
                        help=f"scenario YAML (default: the package's "
                             f"diagrams/{default_scenario.name})")
    add_set_argument(parser)
    parser.add_argument("--q", required=True, help="joint positions q1,...,q7 (rad)")
    parser.add_argument("--velocity", required=True,
                        help="tool-tip velocity just before impact vx,vy,vz (m/s)")
    parser.add_argument("--normal", help="contact normal nx,ny,nz, out of the wall toward "
                                         "the robot (default: the scenario wall's)")
    parser.add_argument("--model", choices=list(CONTROLLER_MODELS),
                        help="the controller model to evaluate (default: the scenario's "
                             "controller_model)")


@dataclasses.dataclass
class ImpactState:
    """The pre-impact state the --scenario, --q, --velocity, --normal, --model
    flags name: the scenario, its Scene, the controller model evaluated
    (scene.ControllerModel), q, the tool-tip velocity v^-, the unit normal
    (the wall's unless --normal) and the ImpactPointKinematics at q on that
    model, all in world coordinates."""
    scenario: object
    scene: object
    model: object
    q: np.ndarray
    velocity: np.ndarray
    normal: np.ndarray
    kinematics: object


def ParseImpactState(args):
    """An ImpactState from the flags of add_impact_state_arguments; UsageError
    or ScenarioError naming a bad flag or file. Warns on stderr when q is
    outside the joint limits (the command still evaluates it)."""
    velocity = parse_vector(args.velocity, 3, "--velocity")
    normal = None
    if args.normal is not None:
        try:
            normal = unit_vector(parse_vector(args.normal, 3, "--normal"), "--normal")
        except ImpactValueError as error:  # a zero normal: the message names --normal
            raise UsageError(str(error)) from None
    scenario = LoadCommandScenario(args)
    scene = MakeScene(scenario)
    model = (scene.controller_model if args.model is None
             else MakeControllerModel(scenario, args.model))
    plant, robot = model.plant, model.robot
    q = parse_vector(args.q, plant.num_positions(robot), "--q")
    for name, value, lo, hi in joint_limit_violations(plant, robot, q):
        print(f"warning: --q: {name} = {value:g} is outside its limits "
              f"[{lo:g}, {hi:g}]; evaluating anyway", file=sys.stderr)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, robot, q)
    return ImpactState(scenario=scenario, scene=scene, model=model, q=q, velocity=velocity,
                       normal=scene.wall_normal_W if normal is None else normal,
                       kinematics=model.impact_model.CalcFromContext(context))
