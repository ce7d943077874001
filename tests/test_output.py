"""Tests of impact_drake/output.py: outputs checked before anything is created,
committed together or not at all, one run per directory."""

import errno
import os
import subprocess
import sys

import pytest

from impact_drake.output import OutputError, OutputSet
from impact_drake.output_directory import LOCK_NAME, STAGING_NAME


def test_commit_writes_every_file_and_leaves_no_lock_or_staging(tmp_path):
    outputs = OutputSet()
    out = tmp_path / "new" / "dir"
    summary = outputs.File("--summary", out / "s.json")
    plots = outputs.Directory("--plots", out)
    assert not out.exists()  # registering creates nothing
    with outputs.Writing() as staged:
        assert (out / LOCK_NAME).read_text().strip() == str(os.getpid())
        staged.WriteJson(summary, {"a": 1})
        with staged.Directory(plots) as staging:
            (staging / "p.png").write_bytes(b"png")
        assert not summary.exists() and not (out / "p.png").exists()  # staged only
    assert sorted(p.name for p in out.iterdir()) == ["p.png", "s.json"]
    assert summary.read_text() == '{\n  "a": 1\n}\n'


def test_an_error_inside_writing_keeps_the_previous_set_and_removes_new_folders(tmp_path):
    old = tmp_path / "s.json"
    old.write_text("old")
    outputs = OutputSet()
    summary = outputs.File("--summary", old)
    plots = outputs.Directory("--plots", tmp_path / "made" / "here")
    with pytest.raises(RuntimeError):
        with outputs.Writing() as staged:
            staged.WriteText(summary, "new")
            with staged.Directory(plots) as staging:
                (staging / "p.png").write_bytes(b"png")
            raise RuntimeError("the run failed after writing")
    assert old.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]  # no lock, no staging


def test_a_failed_rename_puts_back_the_files_already_replaced(tmp_path, monkeypatch):
    first, second = tmp_path / "a.json", tmp_path / "b.json"
    first.write_text("old a")
    outputs = OutputSet()
    outputs.File("--a", first), outputs.File("--b", second)
    real_replace = os.replace

    def replace(source, target):
        if os.fspath(target) == os.fspath(second):
            raise OSError(errno.ENOSPC, "No space left on device")
        real_replace(source, target)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OutputError, match="--b .*b.json.*No space left"):
        with outputs.Writing() as staged:
            staged.WriteText(first, "new a")
            staged.WriteText(second, "new b")
    assert first.read_text() == "old a" and not second.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]


def test_an_oserror_while_staging_names_the_flag_and_path(tmp_path, monkeypatch):
    outputs = OutputSet()
    target = outputs.File("--summary", tmp_path / "s.json")

    def full(self, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(type(target), "write_bytes", full)
    with pytest.raises(OutputError, match=r"--summary '.*s.json': cannot write \(No space"):
        with outputs.Writing() as staged:
            staged.WriteText(target, "x")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("path", ["", "  "])
def test_empty_path_is_refused(path):
    with pytest.raises(OutputError, match="--out is empty"):
        OutputSet().Directory("--out", path)
    with pytest.raises(OutputError, match="--summary is empty"):
        OutputSet().File("--summary", path)


def test_output_equal_to_an_input_or_another_output_is_refused(tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text("duration: 1\n")
    outputs = OutputSet(inputs=[scenario])
    with pytest.raises(OutputError, match="--summary '.*s.yaml' is an input"):
        outputs.File("--summary", scenario)
    with pytest.raises(OutputError, match="is an input"):  # through a symlink
        link = tmp_path / "link.yaml"
        link.symlink_to(scenario)
        outputs.File("--record", link)
    outputs.File("--record", tmp_path / "x")
    with pytest.raises(OutputError, match="--summary '.*x' is also the --record output"):
        outputs.File("--summary", tmp_path / "sub" / ".." / "x")


def test_device_and_directory_outputs_are_refused(tmp_path):
    with pytest.raises(OutputError, match="not a regular file"):
        OutputSet().File("--summary", "/dev/full")
    with pytest.raises(OutputError, match="is a directory"):
        OutputSet().File("--summary", tmp_path)
    (tmp_path / "f").write_text("")
    with pytest.raises(OutputError, match="is a file, not a directory"):
        OutputSet().Directory("--out", tmp_path / "f")
    with pytest.raises(OutputError, match="is a file, not a directory"):
        OutputSet().File("--out", tmp_path / "f" / "s.json")


def test_a_directory_held_by_a_live_run_is_refused(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (tmp_path / LOCK_NAME).write_text(f"{holder.pid}\n")
        outputs = OutputSet()
        summary = outputs.File("--out", tmp_path / "s.json")
        with pytest.raises(OutputError, match=f"--out '{tmp_path}' is in use by another "
                                              f"impact-drake run \\(pid {holder.pid}"):
            with outputs.Writing() as staged:
                staged.WriteText(summary, "x")
        assert not summary.exists()
        assert (tmp_path / LOCK_NAME).read_text() == f"{holder.pid}\n"  # not ours to remove
    finally:
        holder.kill()
        holder.wait()


def test_a_lock_whose_run_is_gone_is_taken_over(tmp_path):
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    (tmp_path / LOCK_NAME).write_text(f"{gone}\n")
    (tmp_path / STAGING_NAME).mkdir()  # what a killed run leaves
    (tmp_path / STAGING_NAME / "half.html").write_text("")
    outputs = OutputSet()
    summary = outputs.File("--out", tmp_path / "s.json")
    with outputs.Writing() as staged:
        staged.WriteText(summary, "x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json"]
