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

LOOP_DIR = Path(__file__).resolve().parent
REBUILD = "install letitroll again (pip install --force-reinstall letitroll, or make) to compile it"


class NativeLoopError(ImportError):
    """The compiled loop is missing or was built for another MuJoCo."""


def library_path() -> Path:
    """The built library next to this module, whatever suffix this Python gives extensions."""
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        candidate = LOOP_DIR / f"_closed_loop{suffix}"
        if candidate.exists():
            return candidate
    raise NativeLoopError(f"letitroll's compiled loop is missing: {REBUILD}")


def _load() -> tuple[Any, Any]:
    try:
        from core.loop._loop_ffi import ffi
    except ImportError:
        raise NativeLoopError(f"letitroll's compiled loop is missing: {REBUILD}") from None
    library: Any = ffi.dlopen(str(library_path()))
    built, running = int(library.ltr_mujoco_version()), int(mujoco.mj_version())
    if built != running:
        raise NativeLoopError(
            f"letitroll's compiled loop was built for MuJoCo {built} but MuJoCo {running} is "
            f"installed: {REBUILD} against this MuJoCo"
        )
    return ffi, library


ffi, lib = _load()


def pointer(array: Any, ctype: str = "double *") -> Any:
    """A cffi pointer to a C-contiguous numpy array's first element (the array must outlive
    every use of the pointer)."""
    if not array.flags.c_contiguous:
        raise ValueError("the compiled loop takes C-contiguous arrays only")
    return ffi.cast(ctype, array.ctypes.data)


def struct_fields(ctype: str) -> tuple[str, ...]:
    """The field names of a struct declared in the headers, in their order."""
    return tuple(name for name, _ in ffi.typeof(ctype).fields)
