"""OutputSet: the files one command run writes, checked first, committed
together; `to_json`: the JSON form of the typed records they hold.

A command names every output before it computes anything, then writes them
inside `Writing()`:

    outputs = OutputSet(inputs=ScenarioFiles(args.scenario))
    summary = outputs.File("--summary", args.summary)    # checked now, nothing created
    plots = outputs.Directory("--plots", args.plots)     # a writer fills it with files
    ...validate, build...
    with outputs.Writing() as staged:                    # locks, then stages
        ...simulate...
        staged.WriteJson(summary, data)
        WritePlots(staged.Directory(plots))              # returns staged paths
    # here every staged file has been renamed into place, or none has

The guarantees:
  - no output is an input (the scenario, its `base:` files, its directives,
    the model files those load with their meshes, every file of the
    impact_drake_models package, benchmarks and campaigns), another output of
    the same run, a directory or an empty path: OutputError naming the flag
    and the path, before anything is created;
  - `-` is standard output wherever a file output is taken (exactly `-`:
    `./-` is the file named `-`): written directly (never by rename), after
    every other output has been committed; the command's own report lines
    then go to stderr. A directory output given `-`, or a file under `-`
    (`--out -` joined to a file name), is refused; so is `-` when standard
    output is closed. GuardedStandardOutput (output_stream.py, cli.main)
    turns a failed write to standard output into StandardOutputError;
  - an output that is or resolves (through any symlink on its way) to a
    device, a procfs or sysfs entry (/dev, /proc, /sys; /dev/shm is a plain
    file system), a FIFO or a socket is refused, and so is a symlink loop,
    when the output is registered (before anything is built);
  - an output file given as a symlink is written through: the regular file the
    link leads to is replaced (staged and renamed in that file's directory),
    the link itself is kept; the target is checked like any output (not an
    input, not a device). A symlink found at commit among the files of an
    output directory (the plots) is refused and nothing is written;
  - each target directory holds the lock file `.impact-drake.lock`, locked
    with flock(2) for the whole run (output_directory.RunLock): a second run
    into the same directory exits 2 naming it, whatever pid namespace or host
    it runs in; a lock left by a killed run is taken over, whatever it holds;
  - files are written to a staging directory inside their target directory
    and renamed over the old ones (same file system: each rename is atomic)
    only when the `Writing()` block ends without an exception, through a
    journal (output_directory.Journal) that keeps each previous version until
    the whole directory is committed: a failure, or a kill -9 followed by the
    next run into the directory, restores the previous set, so that a
    directory holds the previous set or the whole new set, never a mix and
    never a loss; SIGINT and SIGTERM are blocked during the renames;
  - a run replaces the whole earlier set it overwrites part of: every output
    is tagged with its run (the extended attribute RUN_TAG), and an output of
    an earlier run one of whose files this run replaces is removed when this
    run does not write it again (the old impact plots under a run without an
    impact);
  - an OSError while writing (a full disk: ENOSPC, also while the lock is
    written) becomes an OutputError naming the path; on any exception (an
    error, Ctrl-C, SIGTERM) the staged files, the lock and the directories
    this run created are removed.
"""

import contextlib
import dataclasses
import json
import os
import shutil
import signal
import stat
import sys
import uuid
from pathlib import Path
from typing import Any, Iterable, Iterator

from impact_drake.output_directory import RUN_TAG, Journal, RunLock, make_directory, read_tag
from impact_drake.output_paths import (
    STDOUT, InputClosure, OutputError, OutputPath, ResolveOutput, StdoutIsNoDirectory,
    check_directory, same_file)
from impact_drake.output_stream import ESCAPE, standard_output_writable
from impact_drake.paths import MODELS_DIR


class OutputSet:
    """The outputs of one run; see the module docstring."""

    def __init__(self, inputs: Iterable[str | Path] = ()):
        self._inputs: list[Path] = []
        self._input_ids: dict = {}  # resolved path or (st_dev, st_ino) -> the input
        self._files: list[tuple[str, Path]] = []        # (flag, path as given)
        self._real: dict[Path, Path] = {}               # abspath(given) -> real target
        self._stdout: list[tuple[str, Path]] = []       # (flag, "-")
        self._directories: list[tuple[str, Path]] = []  # (flag, path) filled by a writer
        self._real_directories: dict[Path, Path] = {}
        # Every run reads the models package (the scene, the controller's model).
        for path in [*inputs, *(p for p in MODELS_DIR.rglob("*") if p.is_file())]:
            self.AddInput(path)

    def AddInput(self, path: str | Path) -> None:
        """Adds `path`, and every model, mesh or directives file it refers to,
        to the files no output may overwrite."""
        for source in InputClosure([path]):
            self._inputs.append(source)
            with contextlib.suppress(OSError, RuntimeError):
                self._input_ids.setdefault(str(source.resolve()), source)
                info = source.stat()
                self._input_ids.setdefault((info.st_dev, info.st_ino), source)

    def _input_of(self, path: Path) -> Path | None:
        """The input that `path` is (by its real path or its inode), else None."""
        with contextlib.suppress(OSError, RuntimeError):
            found = self._input_ids.get(str(path.resolve()))
            if found is not None:
                return found
            info = path.stat()
            return self._input_ids.get((info.st_dev, info.st_ino))
        return None

    def File(self, flag: str, path) -> Path:
        """Registers the output file `path` set by `flag` (`-`: standard
        output); OutputError when it is empty, a directory, not a regular file
        (or leads to none), an input or another output."""
        path = OutputPath(flag, path)
        if str(path) == STDOUT:
            if self._stdout:
                raise OutputError(f"{flag} '-' is also the {self._stdout[0][0]} output "
                                  "(standard output); give a file path")
            if not standard_output_writable():
                raise OutputError(f"{flag} '-': standard output is closed (or open for "
                                  "reading only); give a file path")
            self._stdout.append((flag, path))
            return path
        real = ResolveOutput(flag, path)
        if real.is_dir():
            raise OutputError(f"{flag} '{path}' is a directory; give a file name")
        source = self._input_of(real)
        if source is not None:
            raise OutputError(f"{flag} '{path}' is an input of this run ({source}); "
                              "give another path")
        for other_flag, other in self._files:
            if same_file(real, self._real[Path(os.path.abspath(other))]):
                raise OutputError(f"{flag} '{path}' is also the {other_flag} output; "
                                  "give another path")
        check_directory(flag, real.parent)
        self._files.append((flag, path))
        self._real[Path(os.path.abspath(path))] = real
        return path

    def Directory(self, flag: str, path) -> Path:
        """Registers the output directory `path` set by `flag`, which a writer
        fills (staged.Directory); OutputError when it is empty, a file, `-` or
        leads to a device or kernel entry."""
        path = OutputPath(flag, path)
        if str(path) == STDOUT:
            raise StdoutIsNoDirectory(flag)
        real = ResolveOutput(flag, path)
        if real.exists() and not real.is_dir():
            raise OutputError(f"{flag} '{path}' is a file, not a directory")
        check_directory(flag, real)
        self._directories.append((flag, path))
        self._real_directories[Path(os.path.abspath(path))] = real
        return path

    def _target_directories(self) -> dict[Path, str]:
        """Each directory that receives a file -> the flag that named it first."""
        targets = {}
        for flag, path in self._directories:
            targets.setdefault(self._real_directories[Path(os.path.abspath(path))], flag)
        for flag, path in self._files:
            targets.setdefault(self._real[Path(os.path.abspath(path))].parent, flag)
        return targets

    @contextlib.contextmanager
    def Writing(self) -> Iterator["StagedOutputs"]:
        """Locks every target directory (restoring what an interrupted commit
        left there) and yields a StagedOutputs; commits on a clean exit,
        removes everything this run created otherwise."""
        created, locks, staged = [], [], None
        try:
            for directory, flag in sorted(self._target_directories().items()):
                created += make_directory(directory, flag)
                locks.append(RunLock(directory, flag))
                Journal(directory).Recover(flag)
            staged = StagedOutputs(self)
            yield staged
            staged._commit()
        finally:
            if staged is not None:
                staged._discard()
            for lock in locks:
                lock.Release()
            for directory in reversed(created):
                with contextlib.suppress(OSError):
                    directory.rmdir()  # only when empty: the commit may have filled it


class StagedOutputs:
    """The writers of OutputSet.Writing(): each writes a registered output to
    its staging directory; OutputError naming the path on an OSError."""

    def __init__(self, outputs: OutputSet):
        self._outputs = outputs
        self._registered = {Path(os.path.abspath(p)): flag for flag, p in outputs._files}
        self._directories = {Path(os.path.abspath(p)): flag
                             for flag, p in outputs._directories}
        self._staged: list[tuple[Path, Path, str]] = []  # (staged, final, flag)
        self._journals: dict[Path, Journal] = {}         # target directory -> its journal
        self._stdout: list[tuple[str, bytes]] = []       # (flag, data) for "-"

    def _staging_dir(self, directory: Path, part: str, flag: str, path) -> Path:
        """directory's staging directory / `part`, created when missing."""
        journal = self._journals.get(directory) or Journal(directory)
        staging = journal.staging / part
        try:
            staging.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise OutputError(f"{flag} '{path}': cannot create the staging directory "
                              f"{journal.staging} ({error.strerror})") from None
        self._journals[directory] = journal
        return staging

    def WriteBytes(self, path: Path, data: bytes) -> Path:
        """Stages `data` for the registered output file `path`."""
        if str(path) == STDOUT and self._outputs._stdout:
            self._stdout.append((self._outputs._stdout[0][0], bytes(data)))
            return Path(path)
        flag = self._registered.get(Path(os.path.abspath(path)))
        if flag is None:
            raise KeyError(f"{path} is not an output of this OutputSet")
        final = self._outputs._real[Path(os.path.abspath(path))]
        staged = self._staging_dir(final.parent, "files", flag, path) / final.name
        try:
            staged.write_bytes(data)
        except OSError as error:
            with contextlib.suppress(OSError):  # the error that stopped the write, again
                staged.unlink(missing_ok=True)  # a half-written file frees its space now
            raise OutputError(f"{flag} '{path}': cannot write ({error.strerror})") from None
        self._staged.append((staged, final, flag))
        return Path(path)

    def WriteText(self, path: Path, text: str) -> Path:
        """Stages `text` as UTF-8 for the registered output file `path`; a
        character UTF-8 cannot hold (a file name's undecodable byte, read as a
        lone surrogate) is written as its backslash escape (ESCAPE)."""
        return self.WriteBytes(path, text.encode("utf-8", ESCAPE))

    def WriteJson(self, path: Path, data) -> Path:
        """Stages `data` as indented JSON for the registered output file `path`."""
        return self.WriteText(path, json.dumps(data, indent=2) + "\n")

    @contextlib.contextmanager
    def Directory(self, directory: Path) -> Iterator[Path]:
        """Yields a staging directory for the registered output directory
        `directory`; every file written into it is committed into `directory`.
        OutputError naming the flag on an OSError inside the block."""
        flag = self._directories.get(Path(os.path.abspath(directory)))
        if flag is None:
            raise KeyError(f"{directory} is not an output directory of this OutputSet")
        final = self._outputs._real_directories[Path(os.path.abspath(directory))]
        try:
            staging = self._staging_dir(final, "directory", flag, directory)
            yield staging
        except OSError as error:
            raise OutputError(f"{flag} '{directory}': cannot write "
                              f"{error.filename or ''} ({error.strerror})") from None
        for staged in sorted(staging.iterdir()):
            self._staged.append((staged, final / staged.name, flag))

    def _check(self) -> None:
        """OutputError, before anything is renamed, for a final path that is a
        symlink, not a regular file, an input, or written twice."""
        finals = {}
        for staged, final, flag in self._staged:
            if final.is_symlink():  # appeared since File(), or a plot's name
                raise OutputError(f"{flag}: the output '{final}' is a symbolic link; "
                                  "remove it or choose another directory; nothing was "
                                  "written")
            if final.exists() and not stat.S_ISREG(final.stat().st_mode):
                raise OutputError(f"{flag}: the output '{final}' is not a regular file; "
                                  "nothing was written")
            source = self._outputs._input_of(final)
            if source is not None:
                raise OutputError(f"{flag}: the output '{final}' would overwrite the "
                                  f"input {source}; nothing was written")
            if final.resolve() in finals:
                raise OutputError(f"{flag}: '{final}' would be written twice (also by "
                                  f"{finals[final.resolve()]}); nothing was written")
            finals[final.resolve()] = flag

    def _superseded(self) -> list[tuple[Path, str]]:
        """(path, flag) of each output of an earlier run that this run replaces
        part of (by its RUN_TAG) and does not write again (never an input of
        this run): e.g. the impact plots of a run with an impact, under a run
        without one."""
        finals = {final for _, final, _ in self._staged}
        earlier: dict[Path, tuple[set, str]] = {}
        for _, final, flag in self._staged:
            run = read_tag(final, RUN_TAG)
            if run is not None:
                earlier.setdefault(final.parent, (set(), flag))[0].add(run)
        found = []
        for directory, (runs, flag) in earlier.items():
            for entry in sorted(os.scandir(directory), key=lambda e: e.name):
                path = directory / entry.name
                if entry.is_file(follow_symlinks=False) and path not in finals \
                        and read_tag(path, RUN_TAG) in runs \
                        and self._outputs._input_of(path) is None:
                    found.append((path, flag))
        return found

    def _commit(self) -> None:
        """Renames every staged file over its final path and removes the
        outputs it supersedes, with SIGINT and SIGTERM blocked, through each
        directory's Journal; on a failure, restores what was replaced."""
        self._check()
        run = uuid.uuid4().hex.encode()
        for staged, _, _ in self._staged:
            with contextlib.suppress(OSError):  # a file system without extended attributes
                os.setxattr(staged, RUN_TAG, run)
        superseded = self._superseded()
        blocked = {signal.SIGINT, signal.SIGTERM}
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
        try:
            flag, final = "", ""  # named by the error of a failed step
            try:
                flags = self._outputs._target_directories()
                for directory, journal in self._journals.items():
                    flag, final = flags[directory], directory
                    journal.Begin()
                for staged, final, flag in self._staged:
                    self._journals[final.parent].Replace(staged, final)
                for final, flag in superseded:
                    self._journals[final.parent].Remove(final)
            except BaseException as error:
                for journal in self._journals.values():
                    with contextlib.suppress(OSError):  # else the next run restores
                        journal.Restore()
                if isinstance(error, OSError):
                    raise OutputError(f"{flag} '{final}': cannot write ({error.strerror}); "
                                      "nothing was written") from None
                raise
            for journal in self._journals.values():  # one unlink each: the directories
                journal.End()                         # commit within microseconds
            for flag, data in self._stdout:  # written directly, never renamed
                sys.stdout.flush()
                stream = getattr(sys.stdout, "buffer", None)
                if stream is None:
                    sys.stdout.write(data.decode())
                else:
                    stream.write(data)
                sys.stdout.flush()
                # The command's report lines go to stderr from here on, so that
                # standard output holds this output alone (cli.main restores it).
                sys.stdout = sys.stderr
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)

    def _discard(self) -> None:
        """Removes the staging directories, except one whose commit could not be
        restored: the next run into it restores it."""
        for journal in self._journals.values():
            if not journal.marker.exists():
                shutil.rmtree(journal.staging, ignore_errors=True)


NOT_IN_JSON = {"json": "skip"}
"""Dataclass field metadata: kept in memory, left out of the JSON."""
OMITTED_WHEN_NONE = {"json": "omit_none"}
"""Dataclass field metadata: the key is absent from the JSON when the value is None."""


def to_json(value: Any) -> Any:
    """`value` with every dataclass turned into a dict of its fields (see
    NOT_IN_JSON, OMITTED_WHEN_NONE) and tuples into lists: the JSON form of
    the typed records (field names are the keys)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        out = {}
        for f in dataclasses.fields(value):
            rule = f.metadata.get("json")
            item = getattr(value, f.name)
            if rule == "skip" or (rule == "omit_none" and item is None):
                continue
            out[f.name] = to_json(item)
        return out
    if isinstance(value, dict):
        return {key: to_json(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(item) for item in value]
    return value
