"""Builds the closed loop (core/loop/*.c, core/controllers/*.c) into one shared library, and
its cffi module (core/loop/_loop_ffi.py) from the headers: both are letitroll.core.loop's.

The library is loaded through cffi (core/loop/native.py), so it is a plain shared object, not a
CPython module: it is compiled against the C headers and the libmujoco that the installed
mujoco-core wheel ships, and the version it was built against is checked at import.
Everything else about the package is in pyproject.toml.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import mujoco
from setuptools import Extension, find_packages, setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
MUJOCO_DIR = Path(mujoco.__file__).resolve().parent
LIBMUJOCO = next(MUJOCO_DIR.glob("libmujoco.so*"), None) or next(
    MUJOCO_DIR.glob("libmujoco*.dylib")
)
# Not packages of letitroll: the tests, the LpzRobots tools and build output.
NOT_PACKAGES = ["tests", "tests.*", "tools", "tools.*", "build", "build.*"]


def packages() -> list[str]:
    """Every folder under the root with an __init__.py, as letitroll.<folder>: found, not
    listed, so a new subpackage cannot be left out of the wheel."""
    found = find_packages(where=str(HERE), exclude=NOT_PACKAGES)
    return ["letitroll", *(f"letitroll.{name}" for name in sorted(found))]


SOURCES = sorted(
    str(path.relative_to(HERE))
    for folder in ("core/loop", "core/controllers")
    for path in (HERE / folder).glob("*.c")
)


def ffi_builder():
    """core/loop/ffi_builder.py, loaded by path: the package cannot be imported yet."""
    spec = importlib.util.spec_from_file_location("ffi_builder", HERE / "core/loop/ffi_builder.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class BuildSharedLibrary(build_ext):
    """build_ext for a library with no Python entry point, plus its cffi module."""

    def get_export_symbols(self, ext: Extension) -> list[str]:
        return []

    def run(self) -> None:
        super().run()
        folder = (
            HERE / "core/loop" if self.inplace else Path(self.build_lib) / "letitroll/core/loop"
        )
        folder.mkdir(parents=True, exist_ok=True)
        ffi_builder().write_module(folder)

    def get_output_mapping(self) -> dict[str, str]:
        """The cffi module as an output too, when built in place: a strict editable install
        (``make``) links every output into its tree, and would leave this one out."""
        mapping = super().get_output_mapping()
        if self.inplace:
            built = Path(self.build_lib) / "letitroll/core/loop/_loop_ffi.py"
            mapping[str(built)] = str(HERE / "core/loop/_loop_ffi.py")
        return mapping


class BuildPackage(build_py):
    """build_py for a package whose folder is the repository's root: of the root's own
    modules only ``__init__`` and ``__main__`` are letitroll's (setup.py is not)."""

    def find_package_modules(self, package: str, package_dir: str) -> list[tuple[str, str, str]]:
        modules = super().find_package_modules(package, package_dir)
        if package != "letitroll":
            return modules
        return [entry for entry in modules if entry[1] in ("__init__", "__main__")]


closed_loop = Extension(
    "letitroll.core.loop._closed_loop",
    sources=SOURCES,
    depends=sorted(str(p.relative_to(HERE)) for p in HERE.glob("core/*/*.h")),
    include_dirs=[str(MUJOCO_DIR / "include"), "core/loop", "core/controllers"],
    # libmujoco is found at run time because `import mujoco` has loaded it by its soname.
    extra_link_args=[str(LIBMUJOCO)],
    # -O3 unrolls and vectorises the rules' small loops (a third of the instructions of -O2
    # for the IR sphere's step); no fast-math and no fused multiply-adds, so each operation
    # rounds as the numpy references' do, on every processor.
    extra_compile_args=[
        "-O3",
        "-ffp-contract=off",
        "-fno-math-errno",  # sqrt as one instruction; no result changes
        "-std=c11",
        "-Wall",
        "-Wextra",
        "-Wno-unused-parameter",
    ],
)

setup(
    packages=packages(),
    ext_modules=[closed_loop],
    cmdclass={"build_ext": BuildSharedLibrary, "build_py": BuildPackage},
)
