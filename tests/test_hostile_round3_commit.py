"""Issue 31, class 1: an output lost by a kill inside the commit. Each variant
on OutputSet itself (fast): a kill -9 at every step of the commit (a forked
child that dies at the N-th file-system call), the run lock across pid
namespaces and with corrupt contents, and a run that supersedes the earlier
run's outputs instead of leaving them beside its own."""

import fcntl
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from impact_drake import output_directory
from impact_drake.output import OutputError, OutputSet
from impact_drake.output_directory import LOCK_NAME, STAGING_NAME
from impact_drake.paths import DIAGRAMS_DIR
from conftest import NEAR_WALL_Q, assert_bad_input, run, scenario_file

#: The earlier run's outputs, and the new run's (b.png is not written again, c.png is new).
OLD = {"s.json": "old summary", "a.png": "old a", "b.png": "old b"}
NEW = {"s.json": "new summary", "a.png": "new a", "c.png": "new c"}


#: One run of OutputSet into `out`: s.json as a file output, the rest of
#: `files` as the plots of a directory output; `fail` raises inside the block.
#: Source text, so that the killed child runs the very same function.
WRITE_SET = """
from impact_drake.output import OutputSet

def write_set(out, files, fail=False):
    outputs = OutputSet()
    summary = outputs.File("--out", out / "s.json")
    plots = outputs.Directory("--out", out)
    with outputs.Writing() as staged:
        staged.WriteText(summary, files["s.json"])
        with staged.Directory(plots) as staging:
            for name, text in files.items():
                if name != "s.json":
                    (staging / name).write_text(text)
        if fail:
            raise RuntimeError("a run that fails before its commit")
"""
_namespace: dict = {}
exec(WRITE_SET, _namespace)
_write_set = _namespace["write_set"]

#: A child that writes NEW and dies as by kill -9 (no cleanup, no restore) at
#: its N-th rename, link, unlink or rmdir from the commit's start to its exit.
KILLED_CHILD = WRITE_SET + """
import json, os, sys
from pathlib import Path
from impact_drake import output

step, count, counting = int(sys.argv[2]), [0], [False]

def counted(call):
    def step_or_die(*args, **kwargs):
        if counting[0]:
            count[0] += 1
            if count[0] == step:
                os._exit(137)
        return call(*args, **kwargs)
    return step_or_die

for name in ("replace", "rename", "link", "unlink", "rmdir"):
    setattr(os, name, counted(getattr(os, name)))
commit = output.StagedOutputs._commit

def counting_commit(self):  # from the commit on: its steps and the clean-up after it
    counting[0] = True
    commit(self)

output.StagedOutputs._commit = counting_commit
write_set(Path(sys.argv[1]), json.loads(sys.argv[3]))
"""


def _contents(out: Path) -> dict:
    return {p.name: p.read_text() for p in out.iterdir()}


def _killed_at(out: Path, step: int) -> bool:
    """Runs KILLED_CHILD into `out`; True when it died at `step`, False when
    the commit had fewer steps."""
    done = subprocess.run([sys.executable, "-c", KILLED_CHILD, str(out), str(step),
                           json.dumps(NEW)], capture_output=True, text=True, timeout=60)
    assert done.returncode in (0, 137), done.stderr
    return done.returncode == 137


@pytest.mark.parametrize("earlier", [OLD, {}], ids=["over_an_earlier_set", "into_an_empty_directory"])
def test_kill_inside_the_commit_loses_nothing_and_the_next_run_restores(tmp_path, earlier):
    steps = 0
    for step in range(1, 100):
        out = tmp_path / f"kill{step}"
        out.mkdir()
        if earlier:
            _write_set(out, earlier)
        if not _killed_at(out, step):
            break
        steps += 1
        seen = {p.name: p.read_text() for p in out.iterdir() if p.is_file()
                and p.name != LOCK_NAME}
        for name, text in seen.items():  # every file whole: the earlier or the new version
            assert text in (earlier.get(name), NEW.get(name)), (step, name, text)
        for name in set(earlier) & set(NEW):  # a file both runs write is never missing
            assert name in seen, (step, name)
        with pytest.raises(RuntimeError):  # the next run restores before it deletes
            _write_set(out, NEW, fail=True)
        after = _contents(out)
        assert after in (earlier, NEW), (step, after)  # one run's set, never a mix
        assert not (out / STAGING_NAME).exists() and not (out / LOCK_NAME).exists()
        _write_set(out, NEW)
        assert _contents(out) == NEW
    assert steps >= (9 if earlier else 4) + 5  # each rename, link, removal, and the clean-up


def test_kill_inside_the_commit_restores_a_killed_old_style_move_aside(tmp_path):
    """What a kill between 'keep the previous version' and 'rename the new one
    over it' leaves, made by hand: the journal, the previous version kept and
    the name empty. The next run puts the previous version back first."""
    out = tmp_path / "o"
    _write_set(out, OLD)
    journal = out / STAGING_NAME
    (journal / "previous").mkdir(parents=True)
    (journal / "created").mkdir()
    (journal / "journal").write_bytes(b"")
    os.replace(out / "s.json", journal / "previous" / "s.json")
    (journal / "files").mkdir()
    (journal / "files" / "s.json").write_text("new, never committed")
    assert not (out / "s.json").exists()
    with pytest.raises(RuntimeError):
        _write_set(out, NEW, fail=True)
    assert _contents(out) == OLD


def test_kill_inside_the_commit_a_restore_that_fails_keeps_the_only_copy(tmp_path):
    """The previous version cannot be put back (its name is now a directory):
    the run is refused naming the staging directory, which is kept; once the
    name is free, the next run restores."""
    out = tmp_path / "o"
    _write_set(out, OLD)
    journal = out / STAGING_NAME
    for part in ("previous", "created", "files"):
        (journal / part).mkdir(parents=True)
    (journal / "journal").write_bytes(b"")
    os.replace(out / "a.png", journal / "previous" / "a.png")
    (out / "a.png").mkdir()
    (out / "a.png" / "in the way").write_text("")
    with pytest.raises(OutputError, match=f"cannot restore .* {journal} .*by hand"):
        _write_set(out, NEW)
    assert (journal / "previous" / "a.png").read_text() == OLD["a.png"]
    assert not (out / LOCK_NAME).exists()
    (out / "a.png" / "in the way").unlink()
    (out / "a.png").rmdir()
    with pytest.raises(RuntimeError):
        _write_set(out, NEW, fail=True)
    assert _contents(out) == OLD


def _rename_of_c_fails(monkeypatch) -> None:
    """The commit's rename onto c.png fails (EIO), after the others' succeeded."""
    real_replace = os.replace

    def fail_on_c(source, target):
        if Path(target).name == "c.png":
            raise OSError(5, "Input/output error")
        return real_replace(source, target)

    monkeypatch.setattr(output_directory.os, "replace", fail_on_c)


def test_kill_inside_the_commit_a_failed_rename_puts_everything_back(tmp_path, monkeypatch):
    out = tmp_path / "o"
    _write_set(out, OLD)
    _rename_of_c_fails(monkeypatch)
    with pytest.raises(OutputError, match="c.png.*Input/output error.*nothing was written"):
        _write_set(out, NEW)
    assert _contents(out) == OLD


def test_kill_inside_the_commit_without_hard_links_keeps_copies(tmp_path, monkeypatch):
    """A file system without hard links: the previous versions are copied
    (renamed into the journal once whole), and a failure still restores."""
    out = tmp_path / "o"
    _write_set(out, OLD)

    def no_links(*args, **kwargs):
        raise OSError(1, "Operation not permitted")

    monkeypatch.setattr(output_directory.os, "link", no_links)
    with monkeypatch.context() as failing:
        _rename_of_c_fails(failing)
        with pytest.raises(OutputError, match="Input/output error"):
            _write_set(out, NEW)
    assert _contents(out) == OLD
    _write_set(out, NEW)
    assert _contents(out) == NEW


@pytest.mark.parametrize("kind", ["symlink", "file"])
def test_kill_inside_the_commit_a_staging_that_is_not_ours_is_refused(tmp_path, kind):
    out, elsewhere = tmp_path / "o", tmp_path / "elsewhere"
    _write_set(out, OLD)
    (elsewhere / "previous").mkdir(parents=True)
    (elsewhere / "journal").write_bytes(b"")
    (elsewhere / "previous" / "s.json").write_text("not ours")
    staging = out / STAGING_NAME
    if kind == "symlink":
        staging.symlink_to(elsewhere)
    else:
        staging.write_text("a file")
    with pytest.raises(OutputError, match=f"{staging} is not a directory impact-drake made"):
        _write_set(out, NEW)
    assert (elsewhere / "previous" / "s.json").read_text() == "not ours"
    assert sorted(p.name for p in elsewhere.iterdir()) == ["journal", "previous"]
    assert {p.name: p.read_text() for p in out.iterdir() if p != staging} == OLD


# --- The run lock ------------------------------------------------------------------------

HOLD = """
import fcntl, os, sys, time
fd = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT)
fcntl.flock(fd, fcntl.LOCK_EX)
os.write(fd, sys.argv[2].encode())
os.setxattr(fd, sys.argv[3], b"flock")
print("held", flush=True)
time.sleep(60)
"""


def _holder(lock: Path, content: str) -> subprocess.Popen:
    """Another run: a process holding `lock` with flock, which holds `content`."""
    process = subprocess.Popen([sys.executable, "-c", HOLD, str(lock), content,
                                output_directory.LOCK_TAG],
                               stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline() == "held\n"
    return process


@pytest.mark.parametrize("content", ["own pid", "1", "garbage"])
def test_lock_held_by_a_run_in_another_pid_namespace_is_refused(tmp_path, content):
    """Two containers on one volume, each run pid 1: the lock's pid may be this
    run's own, or mean nothing here. The flock decides."""
    lock = tmp_path / LOCK_NAME
    holder = _holder(lock, str(os.getpid()) if content == "own pid" else content)
    try:
        outputs = OutputSet()
        summary = outputs.File("--out", tmp_path / "s.json")
        with pytest.raises(OutputError, match=f"'{tmp_path}' is in use by another "
                                              "impact-drake run"):
            with outputs.Writing() as staged:
                staged.WriteText(summary, "x")
        assert not summary.exists() and lock.exists()  # the other run's lock is kept
    finally:
        holder.kill()
        holder.wait()
    _write_set(tmp_path, NEW)  # its process killed, its lock is taken over
    assert _contents(tmp_path) == NEW


def test_lock_without_its_flock_naming_a_live_pid(tmp_path):
    """A lock written by an impact-drake that kept its pid only (no LOCK_TAG),
    whose process lives, is still refused; with the tag, the free flock says
    its run is gone, whatever process has that pid now."""
    lock = tmp_path / LOCK_NAME
    lock.write_text(f"{os.getppid()}\n")
    with pytest.raises(OutputError, match=f"in use by another impact-drake run \\(pid "
                                          f"{os.getppid()}"):
        _write_set(tmp_path, NEW)
    os.setxattr(lock, output_directory.LOCK_TAG, b"flock")
    _write_set(tmp_path, NEW)
    assert _contents(tmp_path) == NEW


def _in_pid_namespace(*argv) -> list[str]:
    """`impact-drake argv` as pid 1 of a pid namespace of its own."""
    return ["unshare", "--pid", "--fork", sys.executable, "-m", "impact_drake.cli",
            *map(str, argv)]


@pytest.mark.slow
def test_lock_held_by_a_run_in_another_pid_namespace_real_namespaces(tmp_path):
    """The issue's case itself: two runs, each pid 1 of its own pid namespace
    (`unshare --pid`, as two containers), into one --out. The second is
    refused while the first runs; after a kill -9 of the first, taken over."""
    if subprocess.run(["unshare", "--pid", "--fork", "true"], capture_output=True).returncode:
        pytest.skip("no pid namespaces here (unshare --pid needs privileges)")
    out = tmp_path / "o"
    # Killed below; 30 s so that a loaded machine's slow start of the second
    # run cannot outlast it (3 s did, once).
    scenario = scenario_file(tmp_path, duration=30.0)
    first = subprocess.Popen(_in_pid_namespace("simulate", scenario, "--no-record", "--out", out),
                             start_new_session=True, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    try:
        for _ in range(600):
            if (out / LOCK_NAME).exists() and (out / LOCK_NAME).read_text() == "1\n":
                break
            time.sleep(0.1)
        second = subprocess.run(_in_pid_namespace("diagram", scenario, "--out", out / "d.dot"),
                                capture_output=True, text=True, timeout=120)
        assert second.returncode == 2, second.stderr
        assert "is in use by another impact-drake run (pid 1," in second.stderr
        assert first.poll() is None and (out / LOCK_NAME).exists()
    finally:
        os.killpg(first.pid, 9)
        first.wait()
    again = subprocess.run(_in_pid_namespace("diagram", scenario, "--out", out / "d.dot"),
                           capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stderr
    assert (out / "d.dot").read_text().startswith("digraph")
    assert not (out / LOCK_NAME).exists()


def test_lock_of_a_later_run_is_not_removed_by_the_earlier_one(tmp_path):
    """Run A's lock file is replaced while A runs (by hand, or a run that took a
    stale-looking lock over); B holds the new one. A's clean-up keeps B's."""
    lock = tmp_path / LOCK_NAME
    outputs = OutputSet()
    summary = outputs.File("--out", tmp_path / "s.json")
    with outputs.Writing() as staged:
        lock.unlink()
        holder = _holder(lock, "12345")
        staged.WriteText(summary, "x")
    try:
        assert lock.read_text() == "12345"
        with pytest.raises(OutputError, match="in use by another impact-drake run \\(pid 12345"):
            _write_set(tmp_path, NEW)
    finally:
        holder.kill()
        holder.wait()


@pytest.mark.parametrize("content", [b"9" * 400, b"-1\n", b"0\n", b"", b"\xff\xfe\n",
                                     b"1e9\n", b"99999999\n"],
                         ids=["huge", "minus_one", "zero", "empty", "not_text", "float",
                              "beyond_pid_max"])
def test_lock_with_corrupt_contents_is_taken_over(tmp_path, content):
    (tmp_path / LOCK_NAME).write_bytes(content)
    _write_set(tmp_path, NEW)
    assert _contents(tmp_path) == NEW  # the stale lock gone with this run's


@pytest.mark.parametrize("kind", ["directory", "symlink", "fifo"])
def test_lock_that_is_not_a_file_is_refused_and_kept(tmp_path, kind):
    lock = tmp_path / LOCK_NAME
    victim = tmp_path / "victim"
    victim.write_text("keep")
    {"directory": lock.mkdir, "symlink": lambda: lock.symlink_to(victim),
     "fifo": lambda: os.mkfifo(lock)}[kind]()
    with pytest.raises(OutputError, match=f"lock file {lock} is not a regular file"):
        _write_set(tmp_path, NEW)
    assert victim.read_text() == "keep" and os.path.lexists(lock)
    assert not (tmp_path / "s.json").exists()


def test_lock_that_is_a_directory_through_the_command_line(capsys, tmp_path):
    out = tmp_path / "o"
    (out / LOCK_NAME).mkdir(parents=True)
    code, _, err = run(capsys, "simulate", scenario_file(tmp_path), "--out", out)
    assert_bad_input(code, err, "--out", str(out), "not a regular file")
    assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]


def test_lock_is_held_with_flock_for_the_whole_run(tmp_path):
    outputs = OutputSet()
    summary = outputs.File("--out", tmp_path / "s.json")
    with outputs.Writing() as staged:
        fd = os.open(tmp_path / LOCK_NAME, os.O_RDWR)
        try:
            with pytest.raises(BlockingIOError):
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        finally:
            os.close(fd)
        staged.WriteText(summary, "x")


# --- A run replaces the whole set it overwrites part of ----------------------------------

def test_a_run_removes_the_earlier_runs_outputs_it_does_not_write_again(tmp_path):
    _write_set(tmp_path, OLD)
    _write_set(tmp_path, NEW)
    assert _contents(tmp_path) == NEW  # b.png, the earlier run's alone, is gone


def test_a_run_keeps_other_sets_and_foreign_files(tmp_path):
    _write_set(tmp_path, OLD)
    (tmp_path / "notes.txt").write_text("mine")  # not impact-drake's
    other = OutputSet()  # another scenario's set in the same directory
    table = other.File("--out", tmp_path / "t.md")
    with other.Writing() as staged:
        staged.WriteText(table, "other set")
    _write_set(tmp_path, {"s.json": "third", "a.png": "third a"})
    assert _contents(tmp_path) == {"s.json": "third", "a.png": "third a",
                                   "t.md": "other set", "notes.txt": "mine"}


def test_a_run_keeps_an_earlier_output_that_is_now_its_input(tmp_path):
    _write_set(tmp_path, OLD)
    outputs = OutputSet(inputs=[tmp_path / "b.png"])  # e.g. a file this run reads
    summary = outputs.File("--out", tmp_path / "s.json")
    with outputs.Writing() as staged:
        staged.WriteText(summary, "new summary")
    assert _contents(tmp_path) == {"s.json": "new summary", "b.png": "old b"}  # a.png went


def test_a_run_that_fails_removes_nothing_of_the_earlier_set(tmp_path):
    _write_set(tmp_path, OLD)
    with pytest.raises(RuntimeError):
        _write_set(tmp_path, NEW, fail=True)
    assert _contents(tmp_path) == OLD


@pytest.mark.slow
def test_a_run_without_an_impact_over_one_with_an_impact(capsys, tmp_path, no_meshcat):
    """The issue's example through `simulate`: Experiment 1 from 1.5 cm before
    the wall hits it; the same scenario cut to 20 ms does not, and its outputs
    replace the earlier run's, impact plots included."""
    scenario = scenario_file(tmp_path, f"initial_q: {NEAR_WALL_Q}\n",
                             base=DIAGRAMS_DIR / "experiment1.yaml", duration=0.9)
    out = tmp_path / "o"
    code, _, err = run(capsys, "simulate", scenario, "--out", out, "--no-record")
    assert code == 0, err
    assert (out / "s.impulse_polyhedron.png").exists()
    code, _, err = run(capsys, "simulate", scenario, "--out", out, "--no-record",
                       "--duration", "0.02")
    assert code == 0 and "no impact" in err, err
    assert sorted(p.name for p in out.iterdir()) == [
        "s.contact_force.png", "s.contact_velocity.png", "s.joint_velocities.png",
        "s.scenario.yaml", "s.summary.json", "s.tool_normal_velocity.png"]
