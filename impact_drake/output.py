"""OutputSet: the files one command run writes, checked first, committed together.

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
  - no output is an input (the scenario, its `base:` files, its directives),
    another output of the same run, a directory, a device or an empty path:
    OutputError naming the flag and the path, before anything is created;
  - each target directory holds the lock file `.impact-drake.lock` (the pid) for
    the whole run: a second run into the same directory exits 2 naming it (a
    lock whose process is gone is taken over);
  - files are written to a staging directory inside their target directory
    and renamed into place (same file system: each rename is atomic) only when
    the `Writing()` block ends without an exception; SIGINT and SIGTERM are
    blocked during the renames, so an interrupted run leaves the previous set
    or the whole new set, never a mix;
  - an OSError while writing becomes an OutputError naming the path; on any
    exception (an error, Ctrl-C, SIGTERM) the staged files, the lock and the
    directories this run created are removed.
"""

import contextlib
import json
import os
import shutil
import signal
import stat
from pathlib import Path
from typing import Iterable, Iterator

from impact_drake.errors import ImpactDrakeError

LOCK_NAME = ".impact-drake.lock"
STAGING_NAME = ".impact-drake.staging"


class OutputError(ImpactDrakeError):
    """An output path that cannot be written; the message names the flag and path."""


def _same_file(a: Path, b: Path) -> bool:
    if a.resolve() == b.resolve():
        return True
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def OutputPath(flag: str, path) -> Path:
    """`path` as a Path; OutputError naming `flag` when it is empty."""
    if path is None or str(path).strip() == "":
        raise OutputError(f"{flag} is empty; give a path")
    return Path(path)


def _check_directory(flag: str, directory: Path) -> None:
    """`directory` is a directory or can be created (no file on its way)."""
    for parent in (directory, *directory.parents):
        if parent.exists():
            if not parent.is_dir():
                where = "" if parent == directory else f": '{parent}'"
                raise OutputError(f"{flag} '{directory}'{where} is a file, not a directory")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise OutputError(f"{flag} '{directory}': '{parent}' is not writable")
            return


class OutputSet:
    """The outputs of one run; see the module docstring."""

    def __init__(self, inputs: Iterable[str | Path] = ()):
        self._inputs = [Path(p) for p in inputs]
        self._files: list[tuple[str, Path]] = []        # (flag, path)
        self._directories: list[tuple[str, Path]] = []  # (flag, path) filled by a writer

    def AddInput(self, path: str | Path) -> None:
        """Adds `path` to the files no output may overwrite."""
        self._inputs.append(Path(path))

    def File(self, flag: str, path) -> Path:
        """Registers the output file `path` set by `flag`; OutputError when it
        is empty, a directory, not a regular file, an input or another output."""
        path = OutputPath(flag, path)
        if path.is_dir():
            raise OutputError(f"{flag} '{path}' is a directory; give a file name")
        if path.exists() and not stat.S_ISREG(path.stat().st_mode):
            raise OutputError(f"{flag} '{path}' is not a regular file (a device, pipe or "
                              "socket); give a file path")
        for source in self._inputs:
            if _same_file(path, source):
                raise OutputError(f"{flag} '{path}' is an input of this run ({source}); "
                                  "give another path")
        for other_flag, other in self._files:
            if _same_file(path, other):
                raise OutputError(f"{flag} '{path}' is also the {other_flag} output; "
                                  "give another path")
        _check_directory(flag, path.parent)
        self._files.append((flag, path))
        return path

    def Directory(self, flag: str, path) -> Path:
        """Registers the output directory `path` set by `flag`, which a writer
        fills (staged.Directory); OutputError when it is empty or a file."""
        path = OutputPath(flag, path)
        if path.exists() and not path.is_dir():
            raise OutputError(f"{flag} '{path}' is a file, not a directory")
        _check_directory(flag, path)
        self._directories.append((flag, path))
        return path

    def _target_directories(self) -> dict[Path, str]:
        """Each directory that receives a file -> the flag that named it first."""
        targets = {}
        for flag, path in [*self._directories, *((f, p.parent) for f, p in self._files)]:
            targets.setdefault(Path(os.path.abspath(path)), flag)
        return targets

    @contextlib.contextmanager
    def Writing(self) -> Iterator["StagedOutputs"]:
        """Locks every target directory and yields a StagedOutputs; commits on
        a clean exit, removes everything this run created otherwise."""
        created, locks, staged = [], [], None
        try:
            for directory, flag in sorted(self._target_directories().items()):
                created += _make_directory(directory, flag)
                locks.append(_lock(directory, flag))
            staged = StagedOutputs(self)
            yield staged
            staged._commit()
        finally:
            if staged is not None:
                staged._discard()
            for lock in locks:
                lock.unlink(missing_ok=True)
            for directory in reversed(created):
                with contextlib.suppress(OSError):
                    directory.rmdir()  # only when empty: the commit may have filled it


def _make_directory(directory: Path, flag: str) -> list[Path]:
    """Creates `directory` and its missing parents; returns those created."""
    missing = [p for p in (directory, *directory.parents) if not p.exists()]
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"{flag} '{directory}': cannot create the directory "
                          f"({error.strerror})") from None
    return list(reversed(missing))


def _lock(directory: Path, flag: str) -> Path:
    """Creates directory/LOCK_NAME holding this pid; OutputError naming `flag`
    and the directory when a live process holds it."""
    lock = directory / LOCK_NAME
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            owner = _lock_owner(lock)
            if owner is not None and owner != os.getpid():
                raise OutputError(
                    f"{flag} '{directory}' is in use by another impact-drake run (pid "
                    f"{owner}, lock file {lock}); wait for it or choose another "
                    "directory") from None
            lock.unlink(missing_ok=True)  # its process is gone: take it over
            continue
        except OSError as error:
            raise OutputError(f"{flag} '{directory}': cannot create the lock file "
                              f"({error.strerror})") from None
        with os.fdopen(fd, "w") as file:
            file.write(f"{os.getpid()}\n")
        shutil.rmtree(directory / STAGING_NAME, ignore_errors=True)  # a killed run's
        return lock
    raise OutputError(f"{flag} '{directory}': cannot take the lock file {lock}")


def _lock_owner(lock: Path) -> int | None:
    """The pid in `lock` when that process is alive, else None."""
    try:
        pid = int(lock.read_text().strip())
        os.kill(pid, 0)
    except (OSError, ValueError):
        return None
    return pid


class StagedOutputs:
    """The writers of OutputSet.Writing(): each writes a registered output to
    its staging directory; OutputError naming the path on an OSError."""

    def __init__(self, outputs: OutputSet):
        self._outputs = outputs
        self._registered = {Path(os.path.abspath(p)): flag for flag, p in outputs._files}
        self._directories = {Path(os.path.abspath(p)): flag
                             for flag, p in outputs._directories}
        self._staged: list[tuple[Path, Path, str]] = []  # (staged, final, flag)
        self._staging_dirs: list[Path] = []

    def _staging_dir(self, directory: Path) -> Path:
        staging = directory / STAGING_NAME
        if staging not in self._staging_dirs:
            staging.mkdir(exist_ok=True)
            self._staging_dirs.append(staging)
        return staging

    def WriteBytes(self, path: Path, data: bytes) -> Path:
        """Stages `data` for the registered output file `path`."""
        final = Path(os.path.abspath(path))
        flag = self._registered.get(final)
        if flag is None:
            raise KeyError(f"{path} is not an output of this OutputSet")
        try:
            staged = self._staging_dir(final.parent) / final.name
            staged.write_bytes(data)
        except OSError as error:
            raise OutputError(f"{flag} '{path}': cannot write ({error.strerror})") from None
        self._staged.append((staged, Path(path), flag))
        return Path(path)

    def WriteText(self, path: Path, text: str) -> Path:
        """Stages `text` (UTF-8) for the registered output file `path`."""
        return self.WriteBytes(path, text.encode())

    def WriteJson(self, path: Path, data) -> Path:
        """Stages `data` as indented JSON for the registered output file `path`."""
        return self.WriteText(path, json.dumps(data, indent=2) + "\n")

    @contextlib.contextmanager
    def Directory(self, directory: Path) -> Iterator[Path]:
        """Yields a staging directory for the registered output directory
        `directory`; every file written into it is committed into `directory`.
        OutputError naming the flag on an OSError inside the block."""
        final = Path(os.path.abspath(directory))
        flag = self._directories.get(final)
        if flag is None:
            raise KeyError(f"{directory} is not an output directory of this OutputSet")
        staging = self._staging_dir(final) / ".directory"
        try:
            staging.mkdir(exist_ok=True)
            yield staging
        except OSError as error:
            raise OutputError(f"{flag} '{directory}': cannot write "
                              f"{error.filename or ''} ({error.strerror})") from None
        for staged in sorted(staging.iterdir()):
            self._staged.append((staged, Path(directory) / staged.name, flag))

    def _commit(self) -> None:
        """Renames every staged file into place with SIGINT and SIGTERM blocked;
        on a failed rename, puts back the files already replaced."""
        finals = {}
        for staged, final, flag in self._staged:
            for source in self._outputs._inputs:
                if _same_file(final, source):
                    raise OutputError(f"{flag}: the output '{final}' would overwrite the "
                                      f"input {source}; nothing was written")
            if final.resolve() in finals:
                raise OutputError(f"{flag}: '{final}' would be written twice (also by "
                                  f"{finals[final.resolve()]}); nothing was written")
            finals[final.resolve()] = flag
        blocked = {signal.SIGINT, signal.SIGTERM}
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
        done = []  # (final, its previous version moved aside, or None)
        try:
            for index, (staged, final, flag) in enumerate(self._staged):
                try:
                    backup = None
                    if final.exists():
                        backup = staged.with_name(f".previous-{index}")
                        os.replace(final, backup)
                    done.append((final, backup))
                    os.replace(staged, final)
                except OSError as error:
                    for written, backup in reversed(done):
                        with contextlib.suppress(OSError):
                            if backup is None:
                                written.unlink(missing_ok=True)
                            else:
                                os.replace(backup, written)
                    raise OutputError(f"{flag} '{final}': cannot write "
                                      f"({error.strerror}); nothing was written") from None
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)

    def _discard(self) -> None:
        for staging in self._staging_dirs:
            shutil.rmtree(staging, ignore_errors=True)
