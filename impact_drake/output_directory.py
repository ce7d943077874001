"""What a run keeps in each target directory of its outputs (OutputSet,
output.py): the directory itself, created with its missing parents
(make_directory); the lock file LOCK_NAME, held for the whole run (RunLock);
and the staging directory STAGING_NAME with the journal that makes the
commit survive a kill -9 (Journal). Every committed output is tagged with
its run (RUN_TAG, read_tag)."""

import contextlib
import errno
import fcntl
import os
import shutil
import stat
from pathlib import Path

from impact_drake.output_paths import OutputError

LOCK_NAME = ".impact-drake.lock"
STAGING_NAME = ".impact-drake.staging"


def make_directory(directory: Path, flag: str) -> list[Path]:
    """Creates `directory` and its missing parents; returns those created."""
    missing = [p for p in (directory, *directory.parents) if not p.exists()]
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        for made in missing:  # the innermost first; only those this call made
            with contextlib.suppress(OSError):
                made.rmdir()
        raise OutputError(f"{flag} '{directory}': cannot create the directory "
                          f"({error.strerror})") from None
    return list(reversed(missing))


def _identity(path) -> str:
    """"st_dev:st_ino" of `path` (itself, not a link's target), "" when it is
    missing; a file keeps it through a rename."""
    try:
        info = os.lstat(path)
    except OSError:
        return ""
    return f"{info.st_dev}:{info.st_ino}"


def read_tag(path, name: str) -> str | None:
    """The extended attribute `name` of `path` (not followed through a link),
    None when it has none or the file system keeps none."""
    try:
        return os.getxattr(path, name, follow_symlinks=False).decode("ascii", "replace")
    except OSError:
        return None


#: The extended attribute that marks a lock file as held by flock (a lock
#: without it is from an impact-drake that wrote its pid only).
LOCK_TAG = "user.impact-drake.lock"
#: The extended attribute of every committed output: the run that wrote it.
RUN_TAG = "user.impact-drake.run"
#: The largest pid Linux gives (PID_MAX_LIMIT); a lock naming more is corrupt.
MAX_PID = 1 << 22


class RunLock:
    """directory/LOCK_NAME, held with flock(2) for the whole run: the kernel
    releases it when the process ends, however it ends, and a second process
    cannot take it whatever pid namespace or host (NFS) it runs in. The file
    holds this pid, for the message of a refused run only. A lock whose flock
    is free is stale (its run was killed) and is taken over, whatever it
    holds; except a lock without LOCK_TAG (written by an impact-drake that
    kept its pid only) naming a live process other than this one. A lock that
    is a directory, a link or not a regular file is refused, never removed."""

    def __init__(self, directory: Path, flag: str):
        self.path = directory / LOCK_NAME
        for _ in range(3):
            self.fd = _open_lock(self.path, directory, flag)
            try:
                fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                pid = _lock_pid(self.fd)
                os.close(self.fd)
                raise _in_use(flag, directory, self.path, pid) from None
            except OSError as error:
                os.close(self.fd)
                raise OutputError(f"{flag} '{directory}': cannot lock {self.path} "
                                  f"({error.strerror})") from None
            if self._is_the_file():
                break
            os.close(self.fd)  # its run released and removed it meanwhile: open it anew
        else:
            raise OutputError(f"{flag} '{directory}': cannot take the lock file {self.path}")
        pid = _lock_pid(self.fd)
        if read_tag(self.path, LOCK_TAG) is None and pid is not None and pid != os.getpid() \
                and _alive(pid):
            os.close(self.fd)
            raise _in_use(flag, directory, self.path, pid)
        try:
            os.ftruncate(self.fd, 0)
            with os.fdopen(os.dup(self.fd), "w") as file:  # closing the copy keeps the lock
                file.write(f"{os.getpid()}\n")
        except OSError as error:  # a full disk (ENOSPC) or quota: no lock left behind
            self.Release()
            raise OutputError(f"{flag} '{directory}': cannot write the lock file "
                              f"{self.path} ({error.strerror})") from None
        with contextlib.suppress(OSError):  # a file system without extended attributes
            os.setxattr(self.fd, LOCK_TAG, b"flock")

    def _is_the_file(self) -> bool:
        """Whether the lock's descriptor is (still) the file at its path."""
        try:
            return os.path.samestat(os.fstat(self.fd), os.lstat(self.path))
        except OSError:
            return False

    def Release(self) -> None:
        """Removes the lock file (when it is still this lock's) and releases it."""
        if self._is_the_file():
            self.path.unlink(missing_ok=True)
        os.close(self.fd)


def _open_lock(lock: Path, directory: Path, flag: str) -> int:
    """A descriptor of the lock file, created when missing; OutputError when
    it is a directory, a symlink or not a regular file."""
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK, 0o644)
    except OSError as error:
        if error.errno not in (errno.EISDIR, errno.ELOOP):
            raise OutputError(f"{flag} '{directory}': cannot create the lock file "
                              f"({error.strerror})") from None
        fd = None
    if fd is None or not stat.S_ISREG(os.fstat(fd).st_mode):
        if fd is not None:
            os.close(fd)
        raise OutputError(f"{flag} '{directory}': its lock file {lock} is not a regular "
                          "file (a directory or a link?), so not impact-drake's; remove it "
                          "or choose another directory")
    return fd


def _lock_pid(fd: int) -> int | None:
    """The pid a lock file holds, None when it holds none (empty, corrupt: not
    a number, 0, negative, beyond MAX_PID)."""
    try:
        text = os.pread(fd, 32, 0).decode("ascii").strip()
    except (OSError, UnicodeDecodeError):
        return None
    if not (text.isascii() and text.isdigit()) or not 0 < int(text) <= MAX_PID:
        return None
    return int(text)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _in_use(flag: str, directory: Path, lock: Path, pid: int | None) -> OutputError:
    held = "" if pid is None else f"pid {pid}, "
    return OutputError(f"{flag} '{directory}' is in use by another impact-drake run "
                       f"({held}lock file {lock}); wait for it or choose another directory")


class Journal:
    """The staging directory of one target directory, and the journal a commit
    keeps there so that no kill inside it loses a file.

    Staged files wait in files/ and directory/. A commit first creates the
    marker `journal`, then, file by file: keeps the previous version as a hard
    link (or a copy) in previous/ or records in created/ that there was none,
    and renames the new file over the old one (atomic: the name always holds
    one complete version); a superseded output of the run before is kept in
    previous/ and removed. Removing the marker is the commit point; the rest
    is then left-overs. Restore undoes a commit whose marker is still there:
    every previous version renamed back first, then the files it created
    removed. A killed run's next run into the directory restores before it
    deletes anything (Recover). A set spread over several directories ends
    their journals one after another, one unlink each: only a kill between
    two of those unlinks leaves one directory with the new set and another
    with the previous one, each directory still one run's whole set."""

    def __init__(self, directory: Path):
        self.directory = directory
        self.staging = directory / STAGING_NAME
        self.marker = self.staging / "journal"

    def Recover(self, flag: str) -> None:
        """Restores an interrupted commit, then removes the staging directory;
        OutputError naming it when a previous version cannot be put back
        (the staging directory is then kept: it holds the only copy), or
        when the staging directory is a symlink or not a directory (not one
        this run may fill or delete)."""
        if self.staging.is_symlink() or (os.path.lexists(self.staging)
                                         and not self.staging.is_dir()):
            raise OutputError(f"{flag} '{self.directory}': {self.staging} is not a "
                              "directory impact-drake made (a symlink or a file); remove it "
                              "or choose another directory")
        try:
            self.Restore()
        except OSError as error:
            raise OutputError(f"{flag} '{self.directory}': cannot restore the files an "
                              f"interrupted run left in {self.staging} ({error.strerror}); "
                              "move them back by hand (previous/ holds the earlier "
                              "versions), then remove it") from None
        shutil.rmtree(self.staging, ignore_errors=True)

    def Begin(self) -> None:
        for part in ("previous", "created", "copying"):
            (self.staging / part).mkdir(parents=True, exist_ok=True)
        self.marker.write_bytes(b"")

    def Replace(self, staged: Path, final: Path) -> None:
        if os.path.lexists(final):
            self._keep(final)
        else:
            (self.staging / "created" / final.name).write_text(_identity(staged))
        os.replace(staged, final)

    def Remove(self, final: Path) -> None:
        self._keep(final)
        final.unlink()

    def _keep(self, final: Path) -> None:
        backup = self.staging / "previous" / final.name
        try:
            os.link(final, backup, follow_symlinks=False)
        except OSError:  # a file system without hard links: a copy, renamed when whole
            copy = self.staging / "copying" / final.name
            shutil.copy2(final, copy)
            os.replace(copy, backup)

    def Restore(self) -> None:
        if not self.marker.exists():
            return
        for backup in sorted((self.staging / "previous").iterdir()):
            os.replace(backup, self.directory / backup.name)
        for record in sorted((self.staging / "created").iterdir()):
            final = self.directory / record.name
            if _identity(final) and _identity(final) == record.read_text():
                final.unlink()
        self.marker.unlink()

    def End(self) -> None:
        """The commit point of the directory: the new versions stay (the
        staging directory is left-overs from here on: StagedOutputs._discard)."""
        with contextlib.suppress(OSError):
            self.marker.unlink()

