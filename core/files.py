"""Writing files so that a crash at any moment leaves either the old file or the whole new one.

A file is written under a temporary name in its own folder and renamed over the target at the
end (``os.replace`` is atomic on POSIX); appended tables get one complete line per write, and
a torn last line (a full disk, a crash mid-write on an odd file system) is cut off before
the table is read or appended to again.
"""

from __future__ import annotations

import contextlib
import errno
import os
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Protocol

# Every function here takes a path as a str or an os.PathLike (a pathlib.Path) alike.
PathLike = str | os.PathLike[str]
PART_SUFFIX = ".part"  # temporary files end in this; nothing reads them as results


def part_path(path: PathLike) -> Path:
    """The temporary name ``path`` is written under (unique per process)."""
    path = Path(path)
    return path.with_name(f"{path.name}.{os.getpid()}{PART_SUFFIX}")


@contextlib.contextmanager
def atomic_writer(path: PathLike, mode: str = "w", newline: str | None = None) -> Iterator[IO]:
    """A file handle whose contents appear at ``path`` only when the block ends without an
    exception; otherwise the temporary file is removed and ``path`` is left as it was."""
    temporary = part_path(path)
    try:
        with open(temporary, mode, newline=newline) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException as error:
        with contextlib.suppress(OSError):
            temporary.unlink()
        if isinstance(error, OSError) and error.filename == str(temporary):
            # the user named ``path``, not the temporary file: say which file failed
            raise OSError(error.errno, error.strerror, os.fspath(path)) from None
        raise


def check_writable(path: PathLike) -> None:
    """Raise OSError (naming ``path``) unless a file can be written at ``path``: its folder
    exists and takes a new file. Checked before a long run, not found out after it."""
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), os.fspath(path))
    temporary = part_path(path)  # tried the way the file will be written, then removed
    try:
        with open(temporary, "xb"):
            pass
    except FileExistsError:  # another writer's part file of this process: the place takes files
        return
    except OSError as error:
        raise OSError(error.errno, error.strerror, os.fspath(path)) from None
    temporary.unlink()


def write_atomically(path: PathLike, data: str | bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all."""
    with atomic_writer(path, "wb" if isinstance(data, bytes) else "w") as handle:
        handle.write(data)


class Figure(Protocol):
    """Anything with matplotlib's ``savefig``."""

    def savefig(self, fname: IO[bytes], *, dpi: int, format: str) -> None: ...


def save_figure(figure: Figure, path: PathLike, dpi: int) -> None:
    """Save a matplotlib figure as a PNG at ``path`` whole or not at all."""
    with atomic_writer(path, "wb") as handle:
        figure.savefig(handle, dpi=dpi, format="png")


def append_line(path: PathLike, line: str) -> None:
    """Append one line (it must end in a newline) with a single write to an O_APPEND file."""
    if not line.endswith("\n"):
        raise ValueError("a line must end in a newline")
    descriptor = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        data = line.encode()
        written = os.write(descriptor, data)
        if written != len(data):  # a full disk: take the torn line back out
            os.ftruncate(descriptor, os.fstat(descriptor).st_size - written)
            raise OSError(f"{path}: only {written} of {len(data)} bytes written (disk full?)")
    finally:
        os.close(descriptor)


def cut_torn_line(path: PathLike) -> bool:
    """Remove a last line without its newline from ``path``; True if there was one."""
    path = Path(path)
    if not path.is_file():
        return False
    with open(path, "rb+") as handle:
        data = handle.read()
        if not data or data.endswith(b"\n"):
            return False
        handle.truncate(data.rfind(b"\n") + 1)
    return True
