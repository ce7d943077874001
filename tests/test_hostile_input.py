"""The bad inputs of issue 12, each tried through the command line: exit 2 with
one `error:` line naming the flag or field and the value, nothing written or
overwritten; a warning (stderr and the summary's `warnings`) for a legal but
suspicious value; Ctrl-C and SIGTERM without a traceback or partial outputs."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from impact_drake.cli import main
from impact_drake.commands import common
from impact_drake.output_directory import LOCK_NAME
from impact_drake.paths import DIAGRAMS_DIR, REPO_ROOT
from conftest import assert_bad_input, run, scenario_file

REFERENCE = DIAGRAMS_DIR / "reference_impact.yaml"
EXPERIMENT = DIAGRAMS_DIR / "experiment1.yaml"
Q = "0,0.2,0,-2,0,2.2,0.785"


# --- 1. An output path can never destroy an input -------------------------------------

def _assert_output_on_scenario_is_refused(capsys, tmp_path, flag):
    scenario = scenario_file(tmp_path, "")
    text = scenario.read_text()
    code, _, err = run(capsys, "simulate", scenario, flag, scenario, "--out", tmp_path / "o")
    assert_bad_input(code, err, flag, str(scenario), "is an input")
    assert scenario.read_text() == text and not (tmp_path / "o").exists()


def test_summary_path_equal_to_scenario_is_refused(capsys, tmp_path, no_meshcat):
    _assert_output_on_scenario_is_refused(capsys, tmp_path, "--summary")


def test_record_path_equal_to_scenario_is_refused(capsys, tmp_path, no_meshcat):
    _assert_output_on_scenario_is_refused(capsys, tmp_path, "--record")


def test_summary_path_equal_to_base_scenario_is_refused(capsys, tmp_path, no_meshcat):
    base = scenario_file(tmp_path, "", name="base.yaml")
    overlay = tmp_path / "overlay.yaml"
    overlay.write_text("base: base.yaml\n")
    text = base.read_text()
    code, _, err = run(capsys, "simulate", overlay, "--summary", base, "--out", tmp_path / "o")
    assert_bad_input(code, err, "--summary", "base.yaml", "is an input")
    assert base.read_text() == text


def test_record_path_equal_to_summary_path_is_refused(capsys, tmp_path, no_meshcat):
    same = tmp_path / "x.json"
    code, _, err = run(capsys, "simulate", scenario_file(tmp_path, ""), "--record", same,
                       "--summary", same, "--out", tmp_path / "o")
    assert_bad_input(code, err, "--summary", "x.json", "also the --record output")
    assert not same.exists()


def test_diagram_out_equal_to_base_scenario_is_refused(capsys, tmp_path):
    base = scenario_file(tmp_path, "", name="base.dot")  # a base may have any name
    overlay = tmp_path / "overlay.yaml"
    overlay.write_text("base: base.dot\n")
    text = base.read_text()
    code, _, err = run(capsys, "diagram", overlay, "--out", base)
    assert_bad_input(code, err, "--out", "base.dot", "is an input")
    assert base.read_text() == text


@pytest.mark.parametrize("command", ["simulate", "diagram", "sweep"])
def test_empty_out_is_refused(capsys, tmp_path, command, monkeypatch):
    monkeypatch.chdir(tmp_path)
    target = DIAGRAMS_DIR / "benchmark.yaml" if command == "sweep" else scenario_file(
        tmp_path, "")
    before = sorted(tmp_path.iterdir())
    assert_bad_input(*run(capsys, command, target, "--out", "")[::2], "--out is empty")
    assert sorted(tmp_path.iterdir()) == before


# --- 4. Outputs written atomically ----------------------------------------------------------

def test_summary_on_dev_full_is_refused(capsys, tmp_path, no_meshcat):
    code, _, err = run(capsys, "simulate", scenario_file(tmp_path, ""), "--summary",
                       "/dev/full", "--out", tmp_path / "o")
    assert_bad_input(code, err, "--summary", "/dev/full", "not a regular file")
    assert not (tmp_path / "o").exists()


def test_write_failure_after_simulation_leaves_the_previous_set(capsys, tmp_path,
                                                                monkeypatch):
    import errno

    import impact_drake.single_arm.plots

    out = tmp_path / "o"
    out.mkdir()
    old_summary = out / "s.summary.json"
    old_summary.write_text("previous run")

    def full_disk(result, out_dir, name, report=None, summary=None):
        (Path(out_dir) / f"{name}.contact_force.png").write_bytes(b"half")
        raise OSError(errno.ENOSPC, "No space left on device", str(out_dir / "x.png"))

    monkeypatch.setattr(impact_drake.single_arm.plots, "WriteSimulationPlots", full_disk)
    code, _, err = run(capsys, "simulate", scenario_file(tmp_path, ""), "--out", out)
    assert_bad_input(code, err, "--out", str(out), "No space left on device")
    assert sorted(p.name for p in out.iterdir()) == ["s.summary.json"]
    assert old_summary.read_text() == "previous run"


def test_second_run_into_the_same_out_is_refused(capsys, tmp_path, no_meshcat):
    out = tmp_path / "o"
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (out / LOCK_NAME).write_text(f"{holder.pid}\n")  # the first run, still going
        code, _, err = run(capsys, "diagram", scenario_file(tmp_path, ""), "--out",
                           out / "d.dot")
        assert_bad_input(code, err, "--out", str(out), "in use by another impact-drake run")
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]
    finally:
        holder.kill()
        holder.wait()


def _start_simulation(tmp_path, *extra, default_sigint=False):
    """`impact-drake simulate` of a 3 s reference scenario in a subprocess,
    returned once it is simulating."""
    scenario = scenario_file(tmp_path, "", duration=3.0)
    restore = (lambda: signal.signal(signal.SIGINT, signal.SIG_DFL)) if default_sigint \
        else None
    process = subprocess.Popen(
        [sys.executable, "-m", "impact_drake.cli", "simulate", str(scenario), "--out",
         str(tmp_path / "o"), *extra], cwd=REPO_ROOT, stderr=subprocess.PIPE,
        stdout=subprocess.PIPE, text=True, preexec_fn=restore)
    seen = ""
    while "simulating" not in seen:
        chunk = process.stderr.read(1)
        assert chunk, f"the run ended before simulating: {seen}"
        seen += chunk
    return process, seen


@pytest.mark.parametrize("signum, code, message", [
    (signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")])
def test_ctrl_c_and_sigterm_mid_run_leave_no_outputs(tmp_path, signum, code, message):
    # A background job of a non-interactive shell ignores SIGINT; the child gets
    # the default handler back, as an interactive Ctrl-C would find it.
    process, seen = _start_simulation(tmp_path, default_sigint=True)
    time.sleep(0.5)
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    err = seen + err
    assert process.returncode == code, err
    assert err.rstrip().splitlines()[-1] == message
    assert "Traceback" not in err
    assert not (tmp_path / "o").exists()  # created for the run, removed with it


# --- 2. aware_distance ---------------------------------------------------------------------

@pytest.mark.parametrize("value", ["-0.15", "0.0"])
def test_aware_distance_not_positive_is_refused(capsys, tmp_path, no_meshcat, value):
    scenario = scenario_file(tmp_path, f"controller: !ImpactAwareQpConfig\n"
                                       f"  aware_distance: {value}\n", base=EXPERIMENT)
    assert_bad_input(*run(capsys, "simulate", scenario, "--out", tmp_path / "o")[::2],
                     "controller.aware_distance", "> 0", value.rstrip("0").rstrip("."))


def test_aware_distance_short_of_the_wall_error_warns_in_the_summary(capsys, tmp_path):
    scenario = scenario_file(tmp_path, "controller: !ImpactAwareQpConfig\n"
                                       "  aware_distance: 0.03\n"
                                       "  expected_wall_offset: -0.05\n", base=EXPERIMENT)
    code, _, err = run(capsys, "simulate", scenario, "--no-record", "--out", tmp_path)
    assert code == 0, err
    assert "warning: controller.aware_distance 0.03 m" in err
    summary = json.loads((tmp_path / "s.summary.json").read_text())
    assert len(summary["warnings"]) == 2  # the scenario's, then the short run's
    assert "still off at contact (0.02 m short)" in summary["warnings"][0]
    assert summary["warnings"][1].startswith("no impact: ")


# --- 3. Unbounded sizes ---------------------------------------------------------------------

def test_polyhedron_generators_10000000_is_refused(capsys):
    # Refused before any allocation (it used to take 24 GB and be killed).
    code, _, err = run(capsys, "polyhedron", "--q", Q, "--velocity", "0,0,-0.15",
                       "--generators", "10000000")
    assert_bad_input(code, err, "--generators", "10000000", "<= 64")


@pytest.mark.parametrize("value, fragment", [
    (1000, "controller.num_generators=1000 must be <= 64"),
    (1, "controller.num_generators=1 must be >= 3")])
def test_num_generators_out_of_range_names_the_full_path(capsys, tmp_path, value, fragment):
    scenario = scenario_file(tmp_path, f"controller: !ImpactAwareQpConfig\n"
                                       f"  num_generators: {value}\n", base=EXPERIMENT)
    assert_bad_input(*run(capsys, "simulate", scenario, "--out", tmp_path / "o")[::2],
                     fragment)


def test_initial_q_of_2000000_entries_is_refused_by_size(capsys, tmp_path):
    scenario = tmp_path / "q.yaml"
    scenario.write_text("initial_q: [" + ", ".join(["0.1"] * 2_000_000) + "]\n")
    line = assert_bad_input(*run(capsys, "simulate", scenario, "--out", tmp_path / "o")[::2],
                            "q.yaml", "bytes, more than the 65536")
    assert len(line) < 300


def test_initial_q_of_1000_entries_is_cut_short(capsys, tmp_path):
    scenario = scenario_file(tmp_path, "initial_q: [" + ", ".join(["0.1"] * 1000) + "]\n")
    line = assert_bad_input(*run(capsys, "simulate", scenario, "--out", tmp_path / "o")[::2],
                            "'initial_q' must have 7 entries, got 1000",
                            "0.1, ... (1000 entries)")
    assert len(line) < 300


def test_polyhedron_restitution_message_prints_plain_numbers(capsys):
    assert_bad_input(*run(capsys, "polyhedron", "--q", Q, "--velocity", "0,0,-0.15",
                          "--restitution", "0.5,0.2")[::2], "--restitution", "0.5", "0.2")


# --- 5. Nonsense accepted silently -----------------------------------------------------------

def test_impact_duration_1e_300_is_refused(capsys, tmp_path):
    scenario = scenario_file(tmp_path, "controller: !ImpactAwareQpConfig\n"
                                       "  impact_duration: 1.0e-300\n", base=EXPERIMENT)
    for argv in (["simulate", scenario, "--out", tmp_path / "o"],
                 ["bench", "--scenario", scenario, "--steps", "5"]):
        assert_bad_input(*run(capsys, *argv)[::2], "controller.impact_duration",
                         "one control period (0.001 s)", "1e-300")


def test_polyhedron_impact_duration_1e_300_is_refused(capsys):
    assert_bad_input(*run(capsys, "polyhedron", "--q", Q, "--velocity", "0,0,-0.15",
                          "--impact-duration", "1e-300")[::2],
                     "--impact-duration", "1e-300", "one control period")


def benchmark_file(tmp_path, text):
    path = tmp_path / "b.yaml"
    path.write_text(f"scenario: {REFERENCE}\nconfigurations:\n- name: a\n"
                    "  initial_q: [0.0, -0.101, 0.0, -2.537, 0.0, 2.436, 0.785]\n"
                    "repetitions: 1\ntangential:\n  tangential_velocities: []\n" + text)
    return path


@pytest.mark.parametrize("velocities, fragments", [
    ("[0.1, 1.0e-6]", ["'normal_velocities[1]' = 1e-06 m/s", "more than 10 s"]),
    ("[50.0]", ["'normal_velocities[0]': 50 m/s is beyond the joints' reach"])])
def test_sweep_normal_velocity_out_of_range_is_refused(capsys, tmp_path, velocities,
                                                       fragments):
    benchmark = benchmark_file(tmp_path, f"normal_velocities: {velocities}\n")
    assert_bad_input(*run(capsys, "sweep", benchmark, "--out", tmp_path / "o")[::2],
                     *fragments)
    assert not (tmp_path / "o").exists()


def test_sweep_benchmark_duplicate_key_is_refused(capsys, tmp_path):
    benchmark = benchmark_file(tmp_path, "normal_velocities: [0.1]\nrepetitions: 2\n")
    assert_bad_input(*run(capsys, "sweep", benchmark, "--out", tmp_path / "o")[::2],
                     "b.yaml", "duplicate key 'repetitions' at line 9 (first at line 5)")


def test_scenario_duplicate_key_is_refused(capsys, tmp_path):
    scenario = scenario_file(tmp_path, "duration: 0.07\n")
    assert_bad_input(*run(capsys, "simulate", scenario, "--out", tmp_path / "o")[::2],
                     "duplicate key 'duration' at line 3 (first at line 2)")


def test_torque_rule_without_torque_joints_is_refused(capsys, tmp_path):
    scenario = scenario_file(tmp_path, "impact_detector:\n  rules: [torque]\n"
                                       "  torque_joints: []\n")
    assert_bad_input(*run(capsys, "simulate", scenario, "--out", tmp_path / "o")[::2],
                     "'impact_detector.torque_joints' is empty", "torque")


def _wall_file(tmp_path, translation="[0.6, 0.0, 0.15]", rpy="[0.0, 0.0, 0.0]"):
    text = (REPO_ROOT / "models" / "panda_wall.dmd.yaml").read_text()
    text = text.replace("translation: [0.6, 0.0, 0.15]", f"translation: {translation}")
    path = tmp_path / "wall.dmd.yaml"
    path.write_text(text.replace("deg: [0.0, 0.0, 0.0]", f"deg: {rpy}"))
    return path


@pytest.mark.parametrize("wall, extra, fragment", [
    ({"rpy": "[180.0, 0.0, 0.0]"}, "", "behind the wall's contact face"),
    ({"translation": "[3.0, 0.0, 0.15]"}, "", "beyond the robot's reach"),
    ({}, "controller:\n  approach_direction_W: [0.0, 0.0, 1.0]\n",
     "does not point into the wall")], ids=["normal_flipped", "out_of_reach", "away"])
def test_wall_the_tool_cannot_reach_warns(capsys, tmp_path, wall, extra, fragment):
    scenario = scenario_file(tmp_path, f"directives: {_wall_file(tmp_path, **wall)}\n{extra}")
    code, _, err = run(capsys, "simulate", scenario, "--no-record", "--out", tmp_path / "o")
    assert code == 0, err
    assert "warning: " in err and fragment in err
    summary = json.loads((tmp_path / "o" / "s.summary.json").read_text())
    assert len(summary["warnings"]) == 2 and fragment in summary["warnings"][0]
    assert summary["warnings"][1].startswith("no impact: ")  # the run's


def test_reference_scenario_has_no_warnings_but_the_short_runs(capsys, tmp_path):
    """No scenario warning; the 20 ms run's own: it has no impact."""
    code, _, err = run(capsys, "simulate", scenario_file(tmp_path, ""), "--no-record",
                       "--out", tmp_path)
    assert code == 0 and err.count("warning: ") == 1 and "warning: no impact: " in err, err
    warnings = json.loads((tmp_path / "s.summary.json").read_text())["warnings"]
    assert len(warnings) == 1 and warnings[0].startswith("no impact: the tool never touched")


# --- 7. Errors of the diagram come before Meshcat and folders ------------------------------

def test_initial_q_outside_joint_limits_starts_no_meshcat_nor_folder(capsys, tmp_path,
                                                                    no_meshcat):
    scenario = scenario_file(tmp_path, "initial_q: [0.0, 0.2, 0.0, -3.5, 0.0, 2.2, 0.785]\n")
    assert_bad_input(*run(capsys, "simulate", scenario, "--out", tmp_path / "new")[::2],
                     "'initial_q' is outside the joint limits")
    assert not (tmp_path / "new").exists()


# --- 8. Meshcat binds to localhost ----------------------------------------------------------

def _listening_addresses(port):
    """The local addresses that listen on TCP `port` (from /proc/net/tcp*)."""
    addresses = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not os.path.exists(table):
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:
                addresses.append(address)
    return addresses


def test_meshcat_listens_on_localhost_only():
    meshcat = common.MakeMeshcat()
    addresses = _listening_addresses(meshcat.port())
    assert addresses, "Meshcat listens nowhere?"
    # 127.0.0.1 in /proc/net/tcp is 0100007F; ::1 in tcp6 ends with 01000000.
    assert all(a in ("0100007F", "00000000000000000000000001000000") for a in addresses), \
        addresses


def test_meshcat_host_other_than_localhost_warns(capsys):
    common.MakeMeshcat("127.0.0.2")
    assert "warning: --meshcat-host 127.0.0.2" in capsys.readouterr().err


def test_empty_meshcat_host_is_refused(capsys, tmp_path, no_meshcat):
    assert_bad_input(*run(capsys, "simulate", scenario_file(tmp_path, ""), "--meshcat-host",
                          "", "--out", tmp_path / "o")[::2], "--meshcat-host is empty")


def test_headless_runs_start_no_meshcat(capsys, tmp_path, no_meshcat):
    scenario = scenario_file(tmp_path, "")
    code, out, err = run(capsys, "simulate", scenario, "--no-record", "--out", tmp_path)
    assert code == 0, err
    assert not (tmp_path / "s.html").exists() and "Meshcat replay" not in out
    code, _, err = run(capsys, "bench", "--scenario", scenario, "--steps", "5", "--json")
    assert code == 0, err


def test_record_and_no_record_contradict(capsys, tmp_path, no_meshcat):
    assert_bad_input(*run(capsys, "simulate", scenario_file(tmp_path, ""), "--record",
                          tmp_path / "r.html", "--no-record")[::2], "--record", "--no-record")


def test_qp_failing_every_tick_is_an_error(capsys, tmp_path, monkeypatch, no_meshcat):
    """The all-ticks-failed check on a real run, the failures counted as the
    controller would if every solve failed."""
    import dataclasses

    from impact_drake.systems.impact_aware_qp_controller import ImpactAwareQpController

    real = ImpactAwareQpController.GetStatistics

    def every_tick_failed(self, context):
        stats = real(self, context)
        return dataclasses.replace(stats, failures=stats.steps)

    monkeypatch.setattr(ImpactAwareQpController, "GetStatistics", every_tick_failed)
    scenario = scenario_file(tmp_path, "", base=EXPERIMENT)
    assert_bad_input(*run(capsys, "simulate", scenario, "--no-record", "--out", tmp_path / "o")
                     [::2], "the QP failed on every one of its 20 ticks")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command, make, text, fragments", [
    ("simulate", "scenario", "initial_q: [0.0, -0.5, 0.0, zero, 0.0, 3.5, 0.785]\n",
     ["'zero'", "key 'initial_q[3]', line 3"]),
    ("sweep", "benchmark", "measurement:\n  record_after_detection: soon\n",
     ["'soon'", "key 'measurement.record_after_detection', line 9"]),
])
def test_a_value_that_is_not_a_number_is_named_with_its_key(capsys, tmp_path, command,
                                                           make, text, fragments):
    path = (scenario_file if make == "scenario" else benchmark_file)(tmp_path, text)
    assert_bad_input(*run(capsys, command, path, "--out", tmp_path / "o")[::2], *fragments)
    assert not (tmp_path / "o").exists()


def test_a_bad_number_in_set_is_named_with_its_key(capsys, tmp_path):
    assert_bad_input(*run(capsys, "simulate", REFERENCE, "--no-record", "--set",
                          "controller.approach_speed=fast")[::2],
                     "'fast'", "key 'controller.approach_speed'")
