"""The closed loop's cffi description, made from its C headers when the package is built.

cffi reads the declarations of ``loop.h`` and of each rule's header (preprocessor lines
dropped), so a struct's fields are named in one place, the C header, and Python fills them by
name. ``setup.py`` writes the result as the module ``_loop_ffi.py`` (cffi's out-of-line ABI
mode), so that importing letitroll parses no C at run time. This file imports only cffi: the
build runs it before the package exists.
"""

from __future__ import annotations

from pathlib import Path

import cffi

LOOP_DIR = Path(__file__).resolve().parent
CONTROLLERS_DIR = LOOP_DIR.parent / "controllers"
MODULE = "letitroll.core.loop._loop_ffi"

# The parts of MuJoCo's own API the Python side calls, as cffi sees them: the types stay
# opaque (only pointers cross; no MuJoCo struct is laid out here), the functions are
# mjbatch.h's of the pinned MuJoCo (check them against it when the pin moves).
MUJOCO_DECLARATIONS = """
typedef double mjtNum;
typedef struct mjModel_ mjModel;
typedef struct mjData_ mjData;
typedef struct mjBatch_ mjBatch;
void mjb_deleteBatch(mjBatch* b);
int mjb_nstate(const mjBatch* b);
mjtNum* mjb_state(mjBatch* b);
const int* mjb_status(const mjBatch* b);
const char* mjb_error(const mjBatch* b, int sim);
void* mjb_expand(mjBatch* b, const char* name, int* size, int* elemsize);
int mjb_nthread(const mjBatch* b);
"""


def declarations(header: Path) -> str:
    """A header's declarations as cffi reads them: every preprocessor line dropped."""
    lines = header.read_text().splitlines()
    return "\n".join(line for line in lines if not line.lstrip().startswith("#"))


def rule_headers() -> list[Path]:
    """Each rule's header beside its Python module (``core/controllers/<rule>.h``)."""
    return sorted(path for path in CONTROLLERS_DIR.glob("*.h") if path.name != "linalg.h")


def make_ffi() -> cffi.FFI:
    """The FFI of the loop library: MuJoCo's few functions, loop.h and every rule header."""
    ffi = cffi.FFI()
    ffi.cdef(MUJOCO_DECLARATIONS)
    ffi.cdef(declarations(LOOP_DIR / "loop.h"))
    for header in rule_headers():
        ffi.cdef(declarations(header))
    ffi.set_source(MODULE, None)  # ABI mode: the library is built by setup.py's Extension
    return ffi


def write_module(folder: Path) -> Path:
    """Write ``_loop_ffi.py`` into ``folder`` (the package's loop folder); returns its path."""
    path = folder / "_loop_ffi.py"
    make_ffi().emit_python_code(str(path))
    return path
