"""The compiled closed loop, loaded through cffi.

The library and its cffi module ``_loop_ffi`` are both made when the package is built or
installed (setup.py, from the C sources and headers; ``ffi_builder.py``), against the MuJoCo
it will run with; nothing compiles or parses C at run time. A MuJoCo other than the one the
library was built for is refused here, in one line that says what to do.
"""

from __future__ import annotations

import importlib.machinery
from pathlib import Path
from typing import Any

import mujoco  # loads libmujoco, which the loop library links to by its soname

from ..errors import NativeLoopError

LOOP_DIR = Path(__file__).resolve().parent
REBUILD = (
    "install letitroll again to compile it (in its checkout: make clean, then make serve or "
    "make test; else pip install --force-reinstall --no-deps with what you installed from)"
)


def library_path() -> Path:
    """The built library next to this module, whatever suffix this Python gives extensions."""
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        candidate = LOOP_DIR / f"_closed_loop{suffix}"
        if candidate.exists():
            return candidate
    raise NativeLoopError(f"the compiled loop is missing: {REBUILD}")


STRUCTS = ("ltrPhysics", "ltrBody", "ltrLearning", "ltrRuleIO", "ltrRule", "ltrNoise",
           "ltrRows", "ltrStatus", "ltrLoop")  # fmt: skip


def check_struct_sizes(ffi: Any, library: Any) -> None:
    """Refuse a library whose structs the compiler laid out otherwise than cffi reads them
    (a header and a library from different builds)."""
    sizes = ffi.new("long long[]", int(library.LTR_STRUCTS))
    library.ltr_struct_sizes(sizes)
    for name, size in zip(STRUCTS, sizes, strict=True):
        if ffi.sizeof(name) != size:
            raise NativeLoopError(
                f"the compiled loop does not match its headers ({name}): {REBUILD}"
            )


def _load() -> tuple[Any, Any]:
    try:
        from ._loop_ffi import ffi
    except ImportError:
        raise NativeLoopError(f"the compiled loop is missing: {REBUILD}") from None
    library: Any = ffi.dlopen(str(library_path()))
    check_struct_sizes(ffi, library)
    built, running = int(library.ltr_mujoco_version()), int(mujoco.mj_version())
    built_name = f"{built // 1000000}.{built // 1000 % 1000}.{built % 1000}"
    running_name = f"{running // 1000000}.{running // 1000 % 1000}.{running % 1000}"
    if built != running:
        raise NativeLoopError(
            f"the compiled loop was built for MuJoCo {built_name} but MuJoCo "
            f"{running_name} is installed: {REBUILD} against this MuJoCo"
        )
    return ffi, library


ffi, lib = _load()


# The C element type of each numpy dtype the loop's buffers have.
C_TYPES = {"float64": "double[]", "uint8": "unsigned char[]", "int64": "long long[]"}


def pointer(array: Any) -> Any:
    """A cffi pointer to a C-contiguous numpy array's first element, typed by the array's
    dtype (one the loop's buffers have, else an error). The pointer keeps the array alive
    while it lives itself; a struct field set from it does not, so whoever fills a struct
    keeps the pointers."""
    if not array.flags.c_contiguous:
        raise ValueError("the compiled loop takes C-contiguous arrays only")
    if array.dtype.name not in C_TYPES:
        raise TypeError(f"the compiled loop takes no {array.dtype} arrays")
    return ffi.from_buffer(C_TYPES[array.dtype.name], array)


def format_rows(table: Any, digits: int) -> str:
    """A (rows, columns) float table as CSV lines with ``digits`` significant digits, the
    text of ``"%.{digits}g"`` per value, formatted in C with Python's lock released."""
    import numpy as np

    table = np.ascontiguousarray(table, dtype=np.float64)
    rows, columns = table.shape
    capacity = rows * columns * int(lib.LTR_CSV_CELL) + 1
    out = ffi.new("char[]", capacity)
    used = lib.ltr_format_rows(pointer(table), rows, columns, digits, out, capacity)
    if used < 0:
        raise ValueError("CSV rows did not fit their buffer")
    return ffi.unpack(out, used).decode("ascii")


def struct_fields(ctype: str) -> tuple[str, ...]:
    """The field names of a struct declared in the headers, in their order."""
    return tuple(name for name, _ in ffi.typeof(ctype).fields)
