"""Issue 23, classes 1, 2, 5 and 9: outputs through devices and links, every
file a run reads protected from its outputs, a full disk, and a symlink loop
refused before anything is built. Each class tried with several variants,
mostly on OutputSet itself (fast), a few through the command line."""

import errno
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from impact_drake.output import OutputError, OutputSet
from impact_drake.output_directory import LOCK_NAME, STAGING_NAME
from impact_drake.paths import DIAGRAMS_DIR, MODELS_DIR, REPO_ROOT
from conftest import assert_bad_input, run, scenario_file

REFERENCE = DIAGRAMS_DIR / "reference_impact.yaml"


@pytest.fixture
def nothing_built(monkeypatch):
    """Fails the test if a diagram is built or a Meshcat server started (on
    Drake's classes: a command may hold its own reference to our builders)."""
    import pydrake.geometry
    from pydrake.systems.framework import DiagramBuilder

    def refuse(*args, **kwargs):
        raise AssertionError("built before the refusal")

    monkeypatch.setattr(pydrake.geometry, "Meshcat", refuse)
    monkeypatch.setattr(DiagramBuilder, "Build", refuse)


# --- 1. Outputs through devices and links ------------------------------------------------

def _device_variants(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    (tmp_path / "to_null").symlink_to("/dev/null")
    (tmp_path / "to_fd1").symlink_to("/proc/self/fd/1")  # a magic link to a regular file
    (tmp_path / "to_fifo").symlink_to(fifo)
    (tmp_path / "procdir").symlink_to("/proc/self")
    (tmp_path / "hop").symlink_to(tmp_path / "to_fd1")  # two links, then /proc
    return ["/dev/stdout", "/dev/stderr", "/dev/null", "/dev/full", "/proc/self/fd/1",
            "/sys/kernel/x.json", str(fifo), str(tmp_path / "to_null"),
            str(tmp_path / "to_fd1"), str(tmp_path / "to_fifo"),
            str(tmp_path / "procdir" / "environ"), str(tmp_path / "hop")]


def test_outputs_through_devices_and_links_are_refused_as_files(tmp_path):
    for path in _device_variants(tmp_path):
        with pytest.raises(OutputError, match="--summary") as raised:
            OutputSet().File("--summary", path)
        assert "device" in str(raised.value) or "not a regular file" in str(raised.value)
    assert os.path.islink("/dev/stdout")


def test_outputs_through_devices_and_links_are_refused_as_directories(tmp_path):
    (tmp_path / "procdir").symlink_to("/proc/self")
    for path in ["/dev", "/proc/self", "/sys", str(tmp_path / "procdir")]:
        with pytest.raises(OutputError, match="--out"):
            OutputSet().Directory("--out", path)
    with pytest.raises(OutputError, match="not a stream"):
        OutputSet().Directory("--out", "-")


def test_outputs_through_devices_and_links_dash_is_standard_output(tmp_path, capsys):
    outputs = OutputSet()
    summary = outputs.File("--summary", "-")
    other = outputs.File("--record", tmp_path / "r.html")
    with pytest.raises(OutputError, match="also the --summary output"):
        outputs.File("--record", "-")
    with outputs.Writing() as staged:
        staged.WriteJson(summary, {"a": 1})
        staged.WriteText(other, "replay")
    out, _ = capsys.readouterr()
    assert json.loads(out) == {"a": 1}
    assert (tmp_path / "r.html").read_text() == "replay"
    assert not any(p.name == "-" for p in tmp_path.iterdir())
    assert os.path.islink("/dev/stdout")


def test_outputs_through_devices_and_links_write_through_a_symlink(tmp_path):
    target = tmp_path / "runs" / "today.json"
    target.parent.mkdir()
    target.write_text("previous")
    link = tmp_path / "latest.json"
    link.symlink_to(target)
    relative = tmp_path / "rel.json"
    relative.symlink_to("runs/today2.json")  # dangling: the target is created
    outputs = OutputSet()
    outputs.File("--summary", link)
    outputs.File("--record", relative)
    with outputs.Writing() as staged:
        staged.WriteText(link, "new")
        staged.WriteText(relative, "created")
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text() == "new"
    assert relative.is_symlink() and (tmp_path / "runs" / "today2.json").read_text() == \
        "created"
    assert sorted(p.name for p in target.parent.iterdir()) == ["today.json", "today2.json"]


def test_outputs_through_devices_and_links_symlink_to_an_input_or_output(tmp_path):
    scenario = scenario_file(tmp_path)
    (tmp_path / "link.json").symlink_to(scenario)
    with pytest.raises(OutputError, match="is an input"):
        OutputSet(inputs=[scenario]).File("--summary", tmp_path / "link.json")
    (tmp_path / "a.json").write_text("")
    (tmp_path / "b.json").symlink_to(tmp_path / "a.json")
    outputs = OutputSet()
    outputs.File("--summary", tmp_path / "a.json")
    with pytest.raises(OutputError, match="also the --summary output"):
        outputs.File("--record", tmp_path / "b.json")


def test_outputs_through_devices_and_links_symlink_in_a_directory_is_refused(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    (out / "plot.png").symlink_to(victim)
    (out / "s.json").write_text("previous")
    outputs = OutputSet()
    summary = outputs.File("--out", out / "s.json")
    plots = outputs.Directory("--out", out)
    with pytest.raises(OutputError, match="symbolic link; remove it"):
        with outputs.Writing() as staged:
            staged.WriteText(summary, "new")
            with staged.Directory(plots) as staging:
                (staging / "plot.png").write_text("png")
    assert victim.read_text() == "keep" and (out / "plot.png").is_symlink()
    assert (out / "s.json").read_text() == "previous"
    assert sorted(p.name for p in out.iterdir()) == ["plot.png", "s.json"]


def test_outputs_through_devices_and_links_dev_stdout_redirected(tmp_path):
    """The issue's example: `--summary /dev/stdout > f.txt` as root."""
    scenario = scenario_file(tmp_path)
    with open(tmp_path / "f.txt", "w") as redirected:
        done = subprocess.run(
            [sys.executable, "-m", "impact_drake.cli", "simulate", str(scenario),
             "--summary", "/dev/stdout", "--out", str(tmp_path / "o")],
            cwd=REPO_ROOT, stdout=redirected, stderr=subprocess.PIPE, text=True,
            timeout=300)
    assert done.returncode == 2, done.stderr
    assert "error: --summary '/dev/stdout'" in done.stderr
    assert "Traceback" not in done.stderr
    assert os.path.islink("/dev/stdout")
    assert not (tmp_path / "o").exists()


def test_outputs_through_devices_and_links_summary_to_dash(tmp_path):
    """`--summary -`: standard output holds the summary JSON alone; the report
    lines go to stderr; the other outputs are written as usual."""
    done = subprocess.run(
        [sys.executable, "-m", "impact_drake.cli", "simulate", str(scenario_file(tmp_path)),
         "--summary", "-", "--no-record", "--out", str(tmp_path / "o")],
        cwd=REPO_ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["sim_duration"] == pytest.approx(0.02)
    assert "Summary:        -" in done.stderr
    assert not (tmp_path / "o" / "s.summary.json").exists()
    assert (tmp_path / "o" / "s.contact_force.png").is_file()


def test_outputs_through_devices_and_links_diagram_to_dash(capsys, tmp_path):
    code, out, err = run(capsys, "diagram", scenario_file(tmp_path), "--out", "-",
                         "--max-depth", "1")
    assert code == 0, err
    assert out.startswith("digraph") and "Diagram:" not in out
    assert os.path.islink("/dev/stdout")


# --- 2. Every file a run reads protected from its outputs --------------------------------

def _file_url_scene(tmp_path):
    """A directives file in tmp_path loading a copy of wall.sdf by file:// and
    a URDF whose mesh is relative; returns (directives, sdf, mesh, urdf)."""
    sdf = tmp_path / "my_wall.sdf"
    sdf.write_text((MODELS_DIR / "wall.sdf").read_text())
    mesh = tmp_path / "meshes" / "m.obj"
    mesh.parent.mkdir()
    mesh.write_text("v 0 0 0\n")
    urdf = tmp_path / "thing.urdf"
    urdf.write_text('<robot name="t"><link name="l"><visual><geometry>'
                    '<mesh filename="meshes/m.obj"/></geometry></visual></link></robot>')
    directives = tmp_path / "scene.dmd.yaml"
    text = (MODELS_DIR / "panda_wall.dmd.yaml").read_text().replace(
        "package://impact_drake_models/wall.sdf", f"file://{sdf}")
    directives.write_text(text + f"- add_model:\n    name: thing\n    file: file://{urdf}\n")
    return directives, sdf, mesh, urdf


def test_every_read_file_protected_model_files_of_the_directives(tmp_path):
    directives, sdf, mesh, urdf = _file_url_scene(tmp_path)
    hardlink = tmp_path / "hard.sdf"
    os.link(sdf, hardlink)
    for path in [sdf, mesh, urdf, hardlink, MODELS_DIR / "panda_arm.urdf",
                 MODELS_DIR / "impact_tool.sdf", MODELS_DIR / "package.xml",
                 next(MODELS_DIR.glob("meshes/**/*.*"))]:
        with pytest.raises(OutputError, match="is an input of this run"):
            OutputSet(inputs=[directives]).File("--summary", path)


def test_every_read_file_protected_scenario_with_file_url_directives(capsys, tmp_path,
                                                                     nothing_built):
    directives, sdf, _, _ = _file_url_scene(tmp_path)
    scenario = scenario_file(tmp_path, f"directives: file://{directives}\n")
    text = sdf.read_text()
    for flag in ("--summary", "--record"):
        code, _, err = run(capsys, "simulate", scenario, flag, sdf, "--out", tmp_path / "o")
        assert_bad_input(code, err, flag, str(sdf), "is an input")
    assert sdf.read_text() == text and not (tmp_path / "o").exists()


def test_every_read_file_protected_benchmarks_and_campaigns(capsys, tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    benchmark = out / "results.json"  # a benchmark may have any name
    benchmark.write_text((DIAGRAMS_DIR / "benchmark.yaml").read_text().replace(
        "scenario: reference_impact.yaml", f"scenario: {REFERENCE}"))
    code, _, err = run(capsys, "sweep", benchmark, "--out", out)
    assert_bad_input(code, err, "--out", "is an input")
    campaign = out / "table.md"
    campaign.write_text((DIAGRAMS_DIR / "faults.yaml").read_text().replace(
        "scenario: experiment1", f"scenario: {DIAGRAMS_DIR}/experiment1"))
    code, _, err = run(capsys, "faults", campaign, "--out", out)
    assert_bad_input(code, err, "--out", "is an input")
    assert sorted(p.name for p in out.iterdir()) == ["results.json", "table.md"]


# --- 5. Disk full ------------------------------------------------------------------------

def _no_space(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_disk_full_while_the_lock_is_written(tmp_path, monkeypatch):
    import impact_drake.output_directory as output_directory
    out = tmp_path / "o"
    outputs = OutputSet()
    outputs.File("--out", out / "s.json")

    class FullFile:
        def __init__(self, fd, mode):
            os.close(fd)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        write = staticmethod(_no_space)

    monkeypatch.setattr(output_directory.os, "fdopen", FullFile)
    with pytest.raises(OutputError, match="lock file.*No space left on device"):
        with outputs.Writing():
            pass
    assert not out.exists()  # the lock and the directory this run made are gone


@pytest.mark.parametrize("where", ["staging", "file", "plots"])
def test_disk_full_while_staging_keeps_earlier_outputs(tmp_path, monkeypatch, where):
    out = tmp_path / "o"
    out.mkdir()
    (out / "s.json").write_text("previous")
    outputs = OutputSet()
    summary = outputs.File("--out", out / "s.json")
    plots = outputs.Directory("--out", out)
    if where == "staging":
        monkeypatch.setattr(Path, "mkdir", _no_space)
    with pytest.raises(OutputError, match=f"'{out}.*No space left on device"):
        with outputs.Writing() as staged:
            if where == "file":
                monkeypatch.setattr(Path, "write_bytes", _no_space)
            staged.WriteText(summary, "new")
            with staged.Directory(plots) as staging:
                (staging / "a.png").write_text("png")
                _no_space()
    assert (out / "s.json").read_text() == "previous"
    assert sorted(p.name for p in out.iterdir()) == ["s.json"]  # no lock, no staging


def test_disk_full_on_a_real_tiny_file_system(tmp_path, capsys):
    """A 64 KiB tmpfs (mounted when this process may; root in CI)."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
                          capture_output=True)
    if made.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {made.stderr.decode().strip()}")
    try:
        (mount / "previous.txt").write_text("keep")
        outputs = OutputSet()
        big = outputs.File("--record", mount / "big.html")
        with pytest.raises(OutputError, match="--record.*No space left on device"):
            with outputs.Writing() as staged:
                staged.WriteBytes(big, b"x" * (1 << 20))
        assert sorted(p.name for p in mount.iterdir()) == ["previous.txt"]
        assert (mount / "previous.txt").read_text() == "keep"
        (mount / "filler").write_bytes(b"x" * (60 << 10))
        with pytest.raises(OutputError, match="No space left on device"):
            with outputs.Writing() as staged:
                staged.WriteBytes(big, b"x" * (16 << 10))
        assert sorted(p.name for p in mount.iterdir()) == ["filler", "previous.txt"]
    finally:
        subprocess.run(["umount", str(mount)], check=True)


# --- 9. Late refusal: a symlink loop refused before the diagram is built ----------------

def test_late_refusal_symlink_loop_before_the_diagram(capsys, tmp_path, nothing_built):
    (tmp_path / "loop").symlink_to(tmp_path / "loop")
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    scenario = scenario_file(tmp_path)
    for argv in (["simulate", scenario, "--out", tmp_path / "loop"],
                 ["simulate", scenario, "--summary", tmp_path / "a" / "s.json"],
                 ["simulate", scenario, "--plots", tmp_path / "b"],
                 ["diagram", scenario, "--out", tmp_path / "loop" / "d.dot"]):
        code, _, err = run(capsys, *argv)
        assert_bad_input(code, err, "symlink loop")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b", "loop", "s.yaml"]


def test_late_refusal_name_too_long(capsys, tmp_path, nothing_built):
    scenario = scenario_file(tmp_path)
    for argv in (["simulate", scenario, "--out", tmp_path / ("x" * 300)],
                 ["simulate", scenario, "--summary", tmp_path / ("y" * 300 + ".json")],
                 ["diagram", scenario, "--out", tmp_path / ("z" * 300 + ".dot")]):
        code, _, err = run(capsys, *argv)
        assert_bad_input(code, err, "bytes, more than the file system's 255")
