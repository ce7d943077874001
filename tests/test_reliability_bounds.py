"""Issue 23, classes 3, 4, 6, 7 and 8: nothing hangs (a silent scheduler, YAML
aliases and deep nesting, periods below their floor, a `dot` that never
returns), nothing grows without bound (--jobs, tasks x repetitions, fault
delays, durations, bench steps, offsets, files read by size), the dual-arm
scenarios validate as the single-arm ones do, no traceback (every enum and
Drake's own failures named by key), and a silently wrong time step refused.
Each refused before anything is simulated: exit 2 and one `error:` line."""

import dataclasses
import math
import os
import re
import socket
import stat
import subprocess
import sys
import threading
import time

import pytest

from impact_drake.batch import executor
from impact_drake.dual_arm.scenario import DualArmScenario, ValidateDualArmScenario
from impact_drake.paths import DIAGRAMS_DIR
from impact_drake.scenario import LoadScenario, ScenarioError
from conftest import assert_bad_input, run, scenario_file

BENCHMARK = DIAGRAMS_DIR / "benchmark.yaml"
CAMPAIGN = DIAGRAMS_DIR / "faults.yaml"
DUAL = DIAGRAMS_DIR / "experiment2_box.yaml"


def refused_set(capsys, tmp_path, override, *fragments):
    code, _, err = run(capsys, "simulate", scenario_file(tmp_path), "--no-record",
                       "--set", override, "--out", tmp_path / "o")
    line = assert_bad_input(code, err, *fragments)
    assert not (tmp_path / "o").exists()
    return line


# --- 3. Hangs ------------------------------------------------------------------------------

@pytest.fixture
def silent_server():
    """A TCP server that accepts every connection and never answers."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    accepted = []
    stop = threading.Event()

    def serve():
        server.settimeout(0.2)
        while not stop.is_set():
            try:
                accepted.append(server.accept()[0])
            except OSError:
                pass

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    stop.set()
    thread.join()
    for connection in accepted:
        connection.close()
    server.close()


def test_hangs_silent_scheduler_gives_exit_2_naming_it(capsys, tmp_path, silent_server,
                                                        monkeypatch):
    monkeypatch.setattr(executor, "CONNECT_TIMEOUT", 2.0)
    for argv in (["sweep", BENCHMARK], ["faults", CAMPAIGN]):
        start = time.monotonic()
        code, _, err = run(capsys, *argv, "--scheduler", silent_server, "--out",
                           tmp_path / "o")
        assert_bad_input(code, err, silent_server, "no answer within 2 s")
        assert time.monotonic() - start < 20
    assert not (tmp_path / "o").exists()


def test_hangs_scheduler_that_is_not_dask_or_absent(silent_server):
    with socket.socket() as free:
        free.bind(("127.0.0.1", 0))
        port = free.getsockname()[1]
    for address, fragment in ((f"tcp://127.0.0.1:{port}", "no answer within 2 s (not running"),
                              ("bogus://x", "--scheduler 'bogus://x'")):
        with pytest.raises(executor.SchedulerError, match=re.escape(fragment)):
            executor._probe_scheduler(address, 2.0)


def test_hangs_progress_deadline_on_a_cluster(monkeypatch):
    """A cluster that finishes no task within the deadline stops the run."""
    from distributed import LocalCluster
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                           protocol="tcp", host="127.0.0.1", dashboard_address="127.0.0.1:0")
    try:
        address = cluster.scheduler_address
        assert executor._probe_scheduler(address, 5.0)["type"] == "Scheduler"
        assert executor.RunJobs(abs, [-1, 2, -3], 2, scheduler=address) == [1, 2, 3]
        results, run = executor.RunBatch(abs, [-1, 2, -3], 2, scheduler=address)
        assert results == [1, 2, 3]
        assert (run.workers, run.scheduler, run.num_impacts) == (None, address, 3)
        monkeypatch.setattr(executor, "PROGRESS_DEADLINE", 1.0)
        with pytest.raises(executor.SchedulerError, match="no task finished in 1 s"):
            executor.RunJobs(time.sleep, [30.0, 30.0], 2, scheduler=address)
    finally:
        cluster.close()


@pytest.mark.parametrize("text, fragment", [
    ("a: &x [1, 1]\nb: &y [*x, *x]\nc: [*y, *y]\n", "YAML alias '*x'"),
    ("duration: &d 0.02\nwall: {friction: *d}\n", "YAML alias '*d'"),
    ("x: " + "[" * 600 + "]" * 600 + "\n", "more than 50 nested levels"),
    ("x: " + "{a: " * 600 + "1" + "}" * 600 + "\n", "more than 50 nested levels"),
])
def test_hangs_yaml_aliases_and_nesting(capsys, tmp_path, text, fragment):
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(f"base: {DIAGRAMS_DIR / 'reference_impact.yaml'}\n{text}")
    start = time.monotonic()
    for argv in (["simulate", bomb, "--out", tmp_path / "o"],
                 ["simulate", scenario_file(tmp_path), "--set", f"wall={text.split(': ', 1)[1]}",
                  "--out", tmp_path / "o"]):
        if "alias" in fragment and "--set" in argv:
            continue  # an alias in a --set value is refused alike; its anchor is elsewhere
        code, _, err = run(capsys, *argv)
        assert_bad_input(code, err, fragment)
    assert time.monotonic() - start < 10
    benchmark = tmp_path / "b.yaml"
    benchmark.write_text(text)
    assert_bad_input(*run(capsys, "sweep", benchmark, "--out", tmp_path / "o")[::2], fragment)


@pytest.mark.parametrize("override, fragment", [
    ("plant_config.time_step=1e-300", "'plant_config.time_step' must be within [1e-05, 0.01]"),
    ("plant_config.time_step=5e-6", "'plant_config.time_step' must be within"),
    ("controller.control_period=1e-9", "'controller.control_period' must be within [0.0001"),
    ("visualization.publish_period=1e-300", "'visualization.publish_period' must be >= 0.001"),
    ("visualization.publish_period=.inf", "'visualization.publish_period' must be finite"),
])
def test_hangs_periods_below_their_floor(capsys, tmp_path, no_meshcat, override, fragment):
    refused_set(capsys, tmp_path, override, f"--set {override}", fragment)


def test_hangs_periods_against_the_duration(capsys, tmp_path, no_meshcat):
    code, _, err = run(capsys, "simulate", scenario_file(tmp_path), "--duration", "50",
                       "--set", "plant_config.time_step=1e-5", "--out", tmp_path / "o")
    assert_bad_input(code, err, "--duration 50", "'plant_config.time_step'", "steps")
    code, _, err = run(capsys, "simulate", scenario_file(tmp_path, duration=50),
                       "--set", "plant_config.time_step=2e-5", "--out", tmp_path / "o")
    assert_bad_input(code, err, "'plant_config.time_step' 2e-05 s over the duration 50 s",
                     "2.5e+06 steps")


def _fake_dot(tmp_path, monkeypatch, body):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    dot = bin_dir / "dot"
    dot.write_text(f"#!/bin/sh\n{body}\n")
    dot.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")


def test_hangs_dot_that_never_returns(capsys, tmp_path, monkeypatch):
    from impact_drake.commands import diagram
    monkeypatch.setattr(diagram, "DOT_TIMEOUT", 1.0)
    # A child holds the pipes; its odd duration tells it from any other sleep on the machine.
    _fake_dot(tmp_path, monkeypatch, "sleep 300.0731 & sleep 300.0731")
    start = time.monotonic()
    code, _, err = run(capsys, "diagram", scenario_file(tmp_path), "--out",
                       tmp_path / "o" / "d.svg")
    assert_bad_input(code, err, "--out", "no result within 1 s")
    assert time.monotonic() - start < 30
    assert not (tmp_path / "o").exists()
    left = subprocess.run(["pgrep", "-f", "sleep 300.0731"], capture_output=True, text=True)
    assert left.stdout.strip() == "", "dot's children were left running"


# --- 4. Unbounded resources ---------------------------------------------------------------

def test_unbounded_jobs_capped_at_tasks_and_warned_above_cores(capsys):
    from impact_drake.commands.common import MAX_WORKERS_PER_CORE, check_batch_arguments
    cores = os.cpu_count()
    args = type("Args", (), {"jobs": 10000, "repetitions": None, "scheduler": None})
    assert check_batch_arguments(args) == MAX_WORKERS_PER_CORE * cores
    assert "warning: --jobs 10000 is more than" in capsys.readouterr().err
    assert executor.worker_count(10000, 3) == 3
    assert executor.worker_count(None, 1) == 1
    args.jobs = 1
    assert check_batch_arguments(args) == 1 and capsys.readouterr().err == ""


@pytest.mark.parametrize("argv, fragment", [
    (["sweep", BENCHMARK, "--repetitions", "1000000000"], "--repetitions must be <= 100000"),
    (["sweep", BENCHMARK, "--repetitions", "50000"], "repetitions = 1250000, more than"),
    (["faults", CAMPAIGN, "--repetitions", "1000"], "175 impacts x 1000 repetitions = 175000, more than"),
    (["bench", "--steps", "1000000000"], "--steps must be <= 60000"),
    (["desync", DIAGRAMS_DIR / "experiment2_desync.yaml", "--offsets",
      ",".join(["0.01"] * 20000)], "--offsets has 20000 entries, more than 50"),
])
def test_unbounded_batch_and_bench_sizes(capsys, tmp_path, argv, fragment):
    start = time.monotonic()
    code, _, err = run(capsys, *argv, *([] if argv[0] == "bench" else
                                         ["--out", tmp_path / "o"]))
    assert_bad_input(code, err, fragment)
    assert time.monotonic() - start < 30 and not (tmp_path / "o").exists()


@pytest.mark.parametrize("argv, fragment", [
    (["--duration", "1e6"], "--duration 1e+06: 'duration' must be <= 60 s"),
    (["--duration", "nan"], "--duration must be finite"),
    (["--set", "duration=1e6"], "'duration' must be <= 60 s"),
    (["--set", "faults.detection_delay=100000"], "'faults.detection_delay' must be within"),
    (["--set", "faults.detection_delay=.nan"], "'faults.detection_delay' must be finite"),
])
def test_unbounded_duration_and_delay(capsys, tmp_path, no_meshcat, argv, fragment):
    code, _, err = run(capsys, "simulate", scenario_file(tmp_path), *argv, "--out",
                       tmp_path / "o")
    assert_bad_input(code, err, fragment)


def test_unbounded_dual_arm_duration(capsys, tmp_path, no_meshcat):
    code, _, err = run(capsys, "simulate", DUAL, "--duration", "1e6", "--no-record",
                       "--out", tmp_path / "o")
    assert_bad_input(code, err, "--duration", "must be <= 60 s")
    assert not (tmp_path / "o").exists()


def test_unbounded_size_cap_applied_while_reading(capsys, tmp_path):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    cases = [("/proc/kallsyms", "more than the 65536"), ("/proc/self/environ", None),
             (str(fifo), "not a regular file"), ("/dev/zero", "not a regular file")]
    for base, fragment in cases:
        overlay = tmp_path / "o.yaml"
        overlay.write_text(f"base: {base}\n")
        start = time.monotonic()
        code, _, err = run(capsys, "simulate", overlay, "--out", tmp_path / "o")
        assert code == 2 and "Traceback" not in err, err
        if fragment:
            assert_bad_input(code, err, fragment)
        assert time.monotonic() - start < 5


# --- 6. Dual-arm parity -------------------------------------------------------------------

@pytest.mark.parametrize("field, value, fragment", [
    ("dual_arm.aware_distance", math.nan, "'dual_arm.aware_distance' must be a finite"),
    ("dual_arm.aware_distance", math.inf, "'dual_arm.aware_distance' must be a finite"),
    ("dual_arm.aware_distance", -0.1, "'dual_arm.aware_distance' must be > 0"),
    ("grasp.squeeze_force", math.nan, "'grasp.squeeze_force' must be a finite"),
    ("grasp.squeeze_force", math.inf, "'grasp.squeeze_force' must be a finite"),
    ("grasp.squeeze_force", -1.0, "'grasp.squeeze_force' must be > 0"),
    ("dual_arm.reference_velocity", math.inf, "'dual_arm.reference_velocity' must be a fin"),
    ("expected_box_width", math.inf, "'expected_box_width' must be a finite"),
    ("dual_arm.friction", 1e300, "'dual_arm.friction' must be within (0, 10]"),
    ("dual_arm.impact_duration", 1e-300, "'dual_arm.impact_duration' must be >= one control"),
    ("dual_arm.control_period", 1e-9, "'dual_arm.control_period' must be within"),
    ("plant_config.time_step", -1.0, "'plant_config.time_step' must be finite and > 0"),
    ("plant_config.time_step", 0.5, "'plant_config.time_step' must be within"),
    ("plant_config.stiction_tolerance", math.nan, "'plant_config.stiction_tolerance' must"),
    ("plant_config.contact_model", "bogus", "'plant_config.contact_model' must be one of"),
    ("visualization.publish_period", 1e-300, "'visualization.publish_period' must be >="),
    ("duration", 1e6, "'duration' must be <= 60 s"),
])
def test_dual_arm_parity_field_by_field(field, value, fragment):
    scenario = DualArmScenario()
    *path, name = field.split(".")
    owner = scenario
    for part in path:
        owner = getattr(owner, part)
    setattr(owner, name, value)
    with pytest.raises(ScenarioError) as raised:
        ValidateDualArmScenario(scenario, "s.yaml")
    assert fragment in str(raised.value), str(raised.value)
    ValidateDualArmScenario(DualArmScenario())  # the defaults pass


@pytest.mark.parametrize("override", ["dual_arm.time_step: -1", "dual_arm: {aware_distance: .nan}",
                                      "plant_config: {time_step: -1}"])
def test_dual_arm_parity_through_the_command_line(capsys, tmp_path, no_meshcat, override):
    scenario = tmp_path / "d.yaml"
    scenario.write_text(f"base: {DUAL}\n" + override.replace("dual_arm.time_step: -1",
                                                              "dual_arm: {time_step: -1}") + "\n")
    code, _, err = run(capsys, "simulate", scenario, "--no-record", "--out", tmp_path / "o")
    assert_bad_input(code, err, "d.yaml")
    assert not (tmp_path / "o").exists()


def test_dual_arm_parity_all_ticks_failed_exits_2(monkeypatch):
    """The dual-arm run's check: failures on every tick raise, some do not."""
    from impact_drake.dual_arm import simulation
    from impact_drake.running import ControllerFailedError

    class Controller:
        """Its `qp_status` output reads [solved, failures, step ms, ticks]."""
        def __init__(self, ticks, failures):
            self.status = [0.0, failures, 0.0, ticks]

        def GetMyContextFromRoot(self, context):
            return context

        def GetOutputPort(self, name):
            assert name == "qp_status"
            return type("P", (), {"Eval": lambda port, context: self.status})()

    scenario = DualArmScenario()
    for ticks, failures, fails in ((100, 100, True), (100, 99, False), (0, 0, False)):
        built = type("B", (), {"controller": Controller(ticks, failures)})()
        if fails:
            with pytest.raises(ControllerFailedError, match="every one of its 100 ticks"):
                simulation._check_controller_ran(scenario, built, None)
        else:
            simulation._check_controller_ran(scenario, built, None)


# --- 7. No traceback ----------------------------------------------------------------------

@pytest.mark.parametrize("override, fragment", [
    ("plant_config.contact_model=bogus", "'plant_config.contact_model' must be one of ['point'"),
    ("plant_config.contact_surface_representation=bogus", "must be one of ['triangle'"),
    ("plant_config.discrete_contact_approximation=tamsi", "sap, similar or lagged"),
    ("wall_model=panda", "'wall_model' must be one of the directives' models"),
    ("wall_model=nothing", "'wall_model' must be one of"),
    ("controller=null", "'controller"),
    ("impact_detector.rules=[bogus]", "'impact_detector.rules' must be"),
    ("plant_drive_model=bogus", "'plant_drive_model' must be one of"),
    ("controller_model=bogus", "'controller_model' must be one of"),
    ("faults.controller_mass_scale=1e-300", "'faults.controller_mass_scale' must be within"),
    ("wall.friction=1e300", "'wall.friction' must be within [0, 10]"),
    ("plant_config.stiction_tolerance=-1", "'plant_config.stiction_tolerance' must be finite"),
    ("plant_config.stiction_tolerance=.nan", "'plant_config.stiction_tolerance'"),
    ("plant_config.penetration_allowance=.nan", "'plant_config.penetration_allowance'"),
    ("plant_config.sap_near_rigid_threshold=-1", "'plant_config.sap_near_rigid_threshold'"),
])
def test_no_traceback_enums_and_drake_failures(capsys, tmp_path, no_meshcat, override,
                                               fragment):
    refused_set(capsys, tmp_path, override, fragment)


def test_no_traceback_diagram_flags_and_failing_dot(capsys, tmp_path, monkeypatch):
    scenario = scenario_file(tmp_path)
    code, out, err = run(capsys, "diagram", scenario, "--max-depth", str(10 ** 30),
                         "--out", tmp_path / "d.dot")
    assert code == 0 and "Traceback" not in err, err
    assert (tmp_path / "d.dot").read_text().startswith("digraph")
    _fake_dot(tmp_path, monkeypatch, "echo 'Error: syntax error in line 1' >&2; exit 3")
    code, _, err = run(capsys, "diagram", scenario, "--out", tmp_path / "o" / "d.png")
    assert_bad_input(code, err, "--out", "`dot` failed (exit 3: Error: syntax error")
    assert not (tmp_path / "o").exists()


# --- 8. Silently wrong --------------------------------------------------------------------

@pytest.mark.parametrize("value", ["0.5", "0.011", "1"])
def test_silently_wrong_time_step_is_refused(capsys, tmp_path, no_meshcat, value):
    refused_set(capsys, tmp_path, f"plant_config.time_step={value}",
                "'plant_config.time_step' must be within [1e-05, 0.01] s")


def test_silently_wrong_time_step_bounds_keep_the_shipped_scenarios():
    for path in DIAGRAMS_DIR.glob("experiment1*.yaml"):
        assert 1e-5 <= LoadScenario(path).plant_config.time_step <= 0.01
