"""The wheel as a user gets it: built from a copy of the checkout, installed in a fresh venv
beside another distribution that has top-level ``core`` and ``app`` packages.

One test pays the whole cost (about a minute, most of it pip installing the dependencies from
the local mirror). Nothing is cached between runs, so a missing package file or dependency
cannot hide behind an earlier install; the checkout under test is kept off the import path of
the installed command, so it runs only what the wheel holds.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# What a build must not see or write to: local state and earlier build output.
# The compiled loop and its cffi module too: the wheel must make its own.
NOT_SOURCE = shutil.ignore_patterns(
    ".git",
    ".venv",
    "build",
    "dist",
    "*.egg-info",
    "__pycache__",
    ".*_cache",
    "runs",
    "snapshots",
    "_closed_loop*.so",
    "_loop_ffi.py",
)


SQUATTER_PYPROJECT = """
[build-system]
requires = ["setuptools>=77"]
build-backend = "setuptools.build_meta"

[project]
name = "squatter"
version = "1.0"

[tool.setuptools]
packages = ["core", "app"]
"""
# Both distributions in one process: the squatter's core and app, and letitroll's session.
WHO_IS_WHO = """
import core, app
from letitroll import Session, SessionConfig
session = Session(SessionConfig())
session.advance(10)
import letitroll.core
print(core.WHO, app.WHO, letitroll.core.__file__)
"""


def package_inits() -> list[str]:
    """Every folder of the checkout with an __init__.py (tests and tools are not packages)."""
    inits = []
    for path in sorted(ROOT.rglob("__init__.py")):
        relative = path.relative_to(ROOT)
        if relative.parts[0] not in ("tests", "tools", "build", ".venv") and all(
            (ROOT.joinpath(*relative.parts[:i]) / "__init__.py").exists()
            for i in range(1, len(relative.parts) - 1)
        ):
            inits.append(relative.as_posix())
    return inits


def clean_environment(tmp_path: Path) -> dict[str, str]:
    """This environment without our import path or venv, pip writing no cache."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PIP_NO_CACHE_DIR"] = "1"
    env["XDG_CACHE_HOME"] = str(tmp_path / "cache")
    return env


def run(command: list[str | Path], cwd: Path, env: dict[str, str], timeout: float = 600):
    """Run ``command`` to the end, failing the test with its output if it exits non-zero."""
    result = subprocess.run(
        [str(part) for part in command],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert result.returncode == 0, f"{command} failed:\n{result.stdout}\n{result.stderr}"
    return result


def test_the_wheel_installs_without_extras_and_its_command_runs(tmp_path: Path) -> None:
    env = clean_environment(tmp_path)
    source = tmp_path / "source"  # a copy, so that the build writes nothing into the checkout
    shutil.copytree(ROOT, source, ignore=NOT_SOURCE)
    dist = tmp_path / "dist"
    built = run([sys.executable, "-m", "build", "--wheel", "--outdir", dist, source], source, env)
    (wheel,) = dist.glob("letitroll-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
    tops = {name.split("/")[0] for name in names if not name.split("/")[0].endswith(".dist-info")}
    assert tops == {"letitroll"}, f"one namespace, nothing else at the top: {tops}"
    loop = "letitroll/core/loop/"
    assert any(n.startswith(f"{loop}_closed_loop") and n.endswith(".so") for n in names)
    assert f"{loop}_loop_ffi.py" in names, "the wheel carries the loop's cffi module"
    assert "letitroll/scenes/corridor.xml" in names and "letitroll/cli/main.py" in names
    for init in package_inits():
        assert f"letitroll/{init}" in names, f"the wheel leaves out the package {init}"
    for stray in ("setup.py", "README.md", "Makefile", "tests/conftest.py"):
        assert f"letitroll/{stray}" not in names, f"the repository's {stray} is not a module"
    # setuptools warns about deprecated metadata (a license table, say) while building.
    assert "Deprecat" not in built.stdout + built.stderr, built.stdout + built.stderr

    venv = tmp_path / "venv"
    run([sys.executable, "-m", "venv", venv], tmp_path, env)
    python, letitroll = venv / "bin" / "python", venv / "bin" / "letitroll"
    installed = run([python, "-m", "pip", "install", wheel], tmp_path, env)
    assert "Deprecat" not in installed.stdout + installed.stderr, installed.stderr

    # Another distribution with the commonest top-level names, installed after ours.
    squatter = tmp_path / "squatter"
    for package in ("core", "app"):
        (squatter / package).mkdir(parents=True)
        (squatter / package / "__init__.py").write_text(f"WHO = 'squatter {package}'\n")
    (squatter / "pyproject.toml").write_text(SQUATTER_PYPROJECT)
    run([python, "-m", "pip", "install", squatter], tmp_path, env)

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = run([python, "-c", WHO_IS_WHO], elsewhere, env).stdout.split()
    assert where[:2] == ["squatter", "core"] and where[2:4] == ["squatter", "app"], where
    assert Path(where[4]).is_relative_to(venv), "the venv imports its own copy of letitroll"

    run([letitroll, "run", "--seconds", "2", "--out", "OUT"], elsewhere, env)
    with (elsewhere / "OUT" / "trajectory.csv").open() as handle:
        header, *rows = list(csv.reader(handle))
    assert header[:4] == ["t", "x", "y", "z"] and len(rows) == 2 * 20
    summary = json.loads((elsewhere / "OUT" / "summary.json").read_text())
    assert summary["seconds"] == 2 and summary["config"]["scene"] == "plane"

    # A shipped scene other than the default, found inside the installed package.
    run([letitroll, "run", "--scene", "corridor", "--seconds", "1"], elsewhere, env)
    corridor = json.loads((elsewhere / "runs" / "latest" / "summary.json").read_text())
    assert corridor["config"]["scene"] == "corridor" and "laps" in corridor

    usage = run([letitroll, "--help"], elsewhere, env).stdout
    for command in ("run", "bench", "reproduce", "sweep", "serve"):
        assert command in usage
