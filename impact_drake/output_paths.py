"""Where an output may go and what a run reads: the checks OutputSet
(output.py) makes when an output is registered. An output path is resolved
hop by hop through its symlinks and refused when it reaches a device, a
procfs or sysfs entry, a FIFO or a socket, or loops (ResolveOutput); the
inputs a run reads are closed over the model files and meshes they load
(InputClosure)."""

import errno
import os
import re
import stat
from pathlib import Path
from typing import Iterable

from impact_drake.errors import ImpactDrakeError
from impact_drake.paths import MODELS_DIR, PACKAGE_NAME

#: Directories whose entries are devices or kernel interfaces, never output files.
SPECIAL_ROOTS = ("/dev", "/proc", "/sys")
#: Under SPECIAL_ROOTS but ordinary file systems.
PLAIN_UNDER_SPECIAL = ("/dev/shm",)
#: Symlinks followed while resolving an output, as the kernel's MAXSYMLINKS.
MAX_SYMLINKS = 40
#: What a run adds to an output's directory while it stages the output:
#: `.impact-drake.staging/files/` (output.py), within a path's PATH_MAX too.
STAGING_PREFIX_BYTES = 64
#: The longest path a message shows whole; a longer one shows its two ends.
SHOWN_PATH_CHARACTERS = 160


class OutputError(ImpactDrakeError):
    """An output path that cannot be written; the message names the flag and path."""


def _under(path: str, root: str) -> bool:
    return path == root or path.startswith(root.rstrip("/") + "/")


def _special_root(path: str) -> str | None:
    """The entry of SPECIAL_ROOTS that absolute `path` lies under, else None."""
    if any(_under(path, plain) for plain in PLAIN_UNDER_SPECIAL):
        return None
    return next((root for root in SPECIAL_ROOTS if _under(path, root)), None)


def _resolve_hops(path) -> tuple[Path, list[str]]:
    """(the real path, every path met on the way) of `path`, resolving each
    symlink component by component as the kernel does; OSError(ELOOP) on a
    symlink loop (more than MAX_SYMLINKS links)."""
    pending = list(Path(os.path.abspath(path)).parts[1:])
    current, hops, links = Path("/"), [], 0
    while pending:
        part = pending.pop(0)
        if part in ("", "."):
            continue
        if part == "..":
            current = current.parent
            continue
        candidate = current / part
        hops.append(str(candidate))
        if candidate.is_symlink():
            links += 1
            if links > MAX_SYMLINKS:
                raise OSError(errno.ELOOP, "Too many levels of symbolic links", str(path))
            target = os.readlink(candidate)
            hops.append(target if os.path.isabs(target) else str(current / target))
            if os.path.isabs(target):
                current = Path("/")
            pending = [*Path(target).parts[1 if os.path.isabs(target) else 0:], *pending]
        else:
            current = candidate
    return current, hops


def shown_long_path(path) -> str:
    """`path` for a message: whole up to SHOWN_PATH_CHARACTERS, else its first
    and last characters around "..." and its length."""
    text, half = os.fspath(path), SHOWN_PATH_CHARACTERS // 2
    if len(text) <= SHOWN_PATH_CHARACTERS:
        return text
    return f"{text[:half]}...{text[-half:]} ({len(text)} characters)"


def _limit(path: str, name: str, default: int) -> int:
    """os.pathconf(name) of the nearest existing directory of `path`."""
    directory = os.path.dirname(path)
    while directory != "/" and not os.path.isdir(directory):
        directory = os.path.dirname(directory)
    try:
        return os.pathconf(directory, name)
    except (OSError, ValueError):  # pathconf's own: no such limit here
        return default


def check_name_lengths(flag: str, path) -> None:
    """OutputError naming `flag` when a name in `path` is longer than its file
    system takes (NAME_MAX, 255 bytes on Linux) or the whole path, with the
    staging directory a run writes it through, longer than PATH_MAX (4096
    bytes): the write would fail only after the run."""
    absolute = os.path.abspath(path)
    longest = max(absolute.split(os.sep), key=lambda part: len(os.fsencode(part)))
    name_max = _limit(absolute, "PC_NAME_MAX", 255)
    if len(os.fsencode(longest)) > name_max:
        raise OutputError(f"{flag} '{shown_long_path(path)}': a name of "
                          f"{len(os.fsencode(longest))} bytes, more than the file system's "
                          f"{name_max}; give a shorter name")
    path_max = _limit(absolute, "PC_PATH_MAX", 4096)
    if len(os.fsencode(absolute)) + STAGING_PREFIX_BYTES > path_max:
        raise OutputError(f"{flag} '{shown_long_path(path)}': the path has "
                          f"{len(os.fsencode(absolute))} bytes; with the run's staging "
                          f"directory it must stay within the system's {path_max}")


def ResolveOutput(flag: str, path) -> Path:
    """The real path that output `path` writes (itself, or what its symlinks
    lead to); OutputError naming `flag` when it is or passes through a device,
    procfs or sysfs entry, a FIFO or socket, or a symlink loop, or when a
    name or the path is too long (check_name_lengths)."""
    check_name_lengths(flag, path)
    try:
        real, hops = _resolve_hops(path)
    except OSError as error:
        raise OutputError(f"{flag} '{path}': cannot resolve it ({error.strerror}: a "
                          "symlink loop?); give another path") from None
    for hop in [os.path.abspath(path), *hops]:
        root = _special_root(os.path.abspath(hop))
        if root is not None:
            via = "" if hop == os.path.abspath(path) else f" (through '{hop}')"
            raise OutputError(f"{flag} '{path}' is a device or kernel entry under {root}"
                              f"{via}, not a regular file; give a file path, or '-' for "
                              "standard output")
    try:
        mode = os.stat(real).st_mode
    except (FileNotFoundError, NotADirectoryError):  # check_directory names a file parent
        return real
    except OSError as error:
        raise OutputError(f"{flag} '{path}': {error.strerror}") from None
    if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        raise OutputError(f"{flag} '{path}' is not a regular file (a device, pipe or "
                          "socket); give a file path, or '-' for standard output")
    return real


#: The references of a model or directives file to other files: URDF
#: filename attributes, SDF <uri>, directives' `file:` (and any other URL).
_REFERENCE = re.compile(
    r'filename\s*=\s*"([^"]*)"|<uri>\s*([^<]*?)\s*</uri>|((?:package|file)://[^\s"\'<>]+)')


def _referenced(path: Path) -> list[Path]:
    """The files `path` (a directives, URDF, SDF or scenario file) refers to,
    resolved: package://impact_drake_models/, file:// and relative paths."""
    try:
        with open(path, "rb") as file:
            text = file.read(4 * 1024 * 1024).decode("utf-8", "replace")
    except OSError:
        return []
    found = []
    for match in _REFERENCE.finditer(text):
        reference = next(group for group in match.groups() if group is not None).strip()
        if reference.startswith(f"package://{PACKAGE_NAME}/"):
            found.append(MODELS_DIR / reference[len(f"package://{PACKAGE_NAME}/"):])
        elif reference.startswith("file://"):
            found.append(Path(reference[len("file://"):]))
        elif "://" not in reference and reference and match.group(3) is None \
                and path.suffix.lower() in (".urdf", ".sdf"):
            found.append(path.parent / reference)
    return [p.resolve() for p in found if p.is_file()]


def InputClosure(inputs: Iterable[str | Path]) -> list[Path]:
    """`inputs` and every file they refer to, recursively (see _referenced)."""
    closure, pending = [], [Path(p) for p in inputs]
    seen = set()
    while pending:
        path = pending.pop()
        key = str(path.resolve()) if path.exists() else str(path)
        if key in seen:
            continue
        seen.add(key)
        closure.append(path)
        if path.is_file() and path.suffix.lower() in (".yaml", ".yml", ".urdf", ".sdf",
                                                      ".xml"):
            pending += _referenced(path)
    return closure


def same_file(a: Path, b: Path) -> bool:
    if a.resolve() == b.resolve():
        return True
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


#: The output name that means standard output.
STDOUT = "-"


def OutputPath(flag: str, path) -> Path:
    """`path` as a Path: Path("-") (standard output) for exactly `-` only; a
    path that pathlib would shorten to `-` (`./-`, `./-/`) as an absolute
    path, the file or directory named `-`. OutputError naming `flag` when
    `path` is empty or lies under `-` (`-/x.json`: `--out -` joined to a file
    name; `-/`)."""
    if path is None or str(path).strip() == "":
        raise OutputError(f"{flag} is empty; give a path")
    text = os.fspath(path)
    if text == STDOUT:
        return Path(STDOUT)
    if text.split(os.sep, 1)[0] == STDOUT:
        raise StdoutIsNoDirectory(flag)
    if Path(text).parts[:1] == (STDOUT,):
        return Path(os.path.abspath(text))
    return Path(text)


def StdoutIsNoDirectory(flag: str) -> OutputError:
    """The refusal of `-` for a directory output (or a path under `-`), the
    same in every command."""
    return OutputError(f"{flag} '{STDOUT}': this output is a directory of files, not a "
                       f"stream; give a directory ('./{STDOUT}' for one named '{STDOUT}')")


def check_directory(flag: str, directory: Path) -> None:
    """`directory` is a directory or can be created (no file on its way)."""
    for parent in (directory, *directory.parents):
        if parent.exists():
            if not parent.is_dir():
                where = "" if parent == directory else f": '{parent}'"
                raise OutputError(f"{flag} '{directory}'{where} is a file, not a directory")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise OutputError(f"{flag} '{directory}': '{parent}' is not writable")
            return
