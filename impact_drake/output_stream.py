"""The process's standard streams while a command runs (cli.main): a failed
write to standard output becomes StandardOutputError, and both streams write
a character their encoding cannot hold, or a control character, as its
escape (ESCAPE, CONTROL_ESCAPES), so that a path printed cannot drive the
terminal. `-` as an output (OutputSet.File) needs standard_output_writable."""

import codecs
import contextlib
import fcntl
import io
import os
import sys
from typing import Iterator


def standard_output_writable() -> bool:
    """False when sys.stdout is missing, or is a descriptor closed or open for
    reading only (as GuardedStandardOutput leaves a closed one)."""
    if sys.stdout is None:
        return False
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # fileno()'s own: an in-memory or closed stream
        return True
    try:
        mode = fcntl.fcntl(fd, fcntl.F_GETFL) & os.O_ACCMODE
    except OSError:
        return False
    return mode != os.O_RDONLY


def _escape(error: UnicodeError) -> tuple[str, int]:
    """The codec error handler ESCAPE: a character the encoding cannot hold
    as its backslash escape, and a lone surrogate that stands for a file
    name's undecodable byte (os.fsdecode) as that byte, `\\xff` (as `ls -b`)."""
    if not isinstance(error, UnicodeEncodeError):
        raise error
    return "".join(
        f"\\x{ord(char) - 0xDC00:02x}" if 0xDC80 <= ord(char) <= 0xDCFF
        else char.encode("ascii", "backslashreplace").decode("ascii")
        for char in error.object[error.start:error.end]), error.end


#: The error handler of every text the outputs and the standard streams encode.
ESCAPE = "impact-drake-escape"
codecs.register_error(ESCAPE, _escape)

#: The control characters a standard stream writes as their escapes (`\x1b`):
#: C0 but tab, newline and carriage return (the progress bars' own), DEL and
#: C1, so that a path's ESC cannot drive the terminal that prints it.
CONTROL_ESCAPES = {code: f"\\x{code:02x}" for code in (*range(0x20), *range(0x7F, 0xA0))
                   if chr(code) not in "\t\n\r"}


class _EscapingText(io.TextIOWrapper):
    """A standard stream that writes control characters as CONTROL_ESCAPES."""

    def write(self, text: str) -> int:
        return super().write(text.translate(CONTROL_ESCAPES))


class StandardOutputError(Exception):
    """A write to standard output failed: `errno` EPIPE (a closed pipe),
    ENOSPC (a full device), EBADF (a closed descriptor). Not an OSError, so
    that no handler of a file's OSError takes it for its own."""

    def __init__(self, error: OSError):
        super().__init__(error.strerror)
        self.errno, self.strerror = error.errno, error.strerror


class _StandardOutputFile(io.RawIOBase):
    """Descriptor 1, raising StandardOutputError; after a failure every write
    is dropped, so that the interpreter's last flush stays quiet."""

    def __init__(self):
        super().__init__()
        self.failed = False

    def writable(self) -> bool:
        return True

    def fileno(self) -> int:
        return 1

    def isatty(self) -> bool:
        return os.isatty(1)

    def write(self, data) -> int:
        if self.failed:
            return len(data)
        try:
            return os.write(1, data)
        except OSError as error:
            self.failed = True
            raise StandardOutputError(error) from None


@contextlib.contextmanager
def GuardedStandardOutput() -> Iterator:
    """Replaces the process's standard output (sys.__stdout__, or None when
    descriptor 1 was closed) inside the block by a stream whose failed writes
    raise StandardOutputError, and which writes a character its encoding
    cannot hold (PYTHONIOENCODING=ascii, a file name's undecodable byte) as
    its backslash escape (ESCAPE), and a control character as its escape
    (CONTROL_ESCAPES); yields it. Standard error escapes the same way. A
    descriptor 0, 1 or 2 found closed is opened on /dev/null first (1
    for reading only, so that a write still fails), so that no file the run
    opens takes its number, and a missing sys.stderr writes there (print's
    file=None would write to standard output). A stream someone else
    installed (a test's capture) is left as it is and yielded."""
    original, stderr = sys.stdout, sys.stderr
    if original is not None and original is not sys.__stdout__:
        yield original
        return
    for fd, mode in ((0, os.O_RDONLY), (1, os.O_RDONLY), (2, os.O_WRONLY)):
        try:
            os.fstat(fd)
        except OSError:
            opened = os.open(os.devnull, mode)
            if opened != fd:
                os.dup2(opened, fd)
                os.close(opened)
    if stderr is None or stderr is sys.__stderr__:
        sys.stderr = _EscapingText(open(2, "wb", buffering=0, closefd=False),
                                   encoding=getattr(stderr, "encoding", None) or "utf-8",
                                   errors=ESCAPE, line_buffering=True, write_through=True)
    sys.stdout = _EscapingText(
        io.BufferedWriter(_StandardOutputFile()),
        encoding=getattr(original, "encoding", None) or "utf-8", errors=ESCAPE,
        line_buffering=os.isatty(1))
    try:
        yield sys.stdout
    finally:
        if sys.stderr is not stderr:
            with contextlib.suppress(OSError):  # standard error gone: nothing to flush to
                sys.stderr.flush()
        sys.stdout, sys.stderr = original, stderr
