"""Writing files so that a crash at any moment leaves either the old file or the whole new one.

A file is written under a temporary name in its own folder and renamed over the target at the
end (``os.replace`` is atomic on POSIX); appended tables get one complete line per write, and
a torn last line (a full disk, a crash mid-write on an odd file system) is cut off before
the table is read or appended to again.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Protocol

PART_SUFFIX = ".part"  # temporary files end in this; nothing reads them as results


def part_path(path: Path) -> Path:
    """The temporary name ``path`` is written under (unique per process)."""
    return path.with_name(f"{path.name}.{os.getpid()}{PART_SUFFIX}")


@contextlib.contextmanager
def atomic_writer(path: Path, mode: str = "w", newline: str | None = None) -> Iterator[IO]:
    """A file handle whose contents appear at ``path`` only when the block ends without an
    exception; otherwise the temporary file is removed and ``path`` is left as it was."""
    temporary = part_path(path)
    try:
        with open(temporary, mode, newline=newline) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            temporary.unlink()
        raise


def write_atomically(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all."""
    with atomic_writer(path, "wb" if isinstance(data, bytes) else "w") as handle:
        handle.write(data)


class Figure(Protocol):
    """Anything with matplotlib's ``savefig``."""

    def savefig(self, fname: IO[bytes], *, dpi: int, format: str) -> None: ...


def save_figure(figure: Figure, path: Path, dpi: int) -> None:
    """Save a matplotlib figure as a PNG at ``path`` whole or not at all."""
    with atomic_writer(path, "wb") as handle:
        figure.savefig(handle, dpi=dpi, format="png")


def append_line(path: Path, line: str) -> None:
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


def cut_torn_line(path: Path) -> bool:
    """Remove a last line without its newline from ``path``; True if there was one."""
    if not path.is_file():
        return False
    with open(path, "rb+") as handle:
        data = handle.read()
        if not data or data.endswith(b"\n"):
            return False
        handle.truncate(data.rfind(b"\n") + 1)
    return True
