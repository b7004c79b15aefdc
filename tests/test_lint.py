"""The checks of `make test` judge the code, not the folder a clone happens to sit in."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RUFF = Path(sys.executable).with_name("ruff")


def tracked_files() -> list[str]:
    done = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True, check=True
    )
    return [name for name in done.stdout.split("\0") if name and (ROOT / name).is_file()]


@pytest.mark.skipif(shutil.which("git") is None or not RUFF.exists(), reason="needs git, ruff")
@pytest.mark.parametrize("folder", ["lt-test", "letitroll-main"])
def test_ruff_passes_in_a_clone_whose_folder_is_no_python_name(tmp_path: Path, folder: str) -> None:
    """A clone in lt-test (or an archive unpacked as letitroll-main) stopped `make test` at
    lint with N999 'Invalid module name' on every __init__.py: the folder's name, not code."""
    clone = tmp_path / folder
    for name in tracked_files():  # the files as they are now, committed or not
        (clone / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, clone / name)
    for check in (["check", "--no-cache", "."], ["format", "--check", "--no-cache", "."]):
        done = subprocess.run([str(RUFF), *check], cwd=clone, capture_output=True, text=True)
        assert done.returncode == 0, done.stdout + done.stderr


def test_every_package_folder_is_a_python_name_and_found() -> None:
    """What N999 no longer checks on __init__.py: each package folder is an identifier and
    is one of the packages setup.py finds (every folder with an __init__.py, but tests/ and
    tools/), so it installs as letitroll.<folder>."""
    from setuptools import find_packages

    found = set(find_packages(where=str(ROOT), exclude=["tests", "tests.*", "tools", "tools.*",
                                                       "build", "build.*"]))  # fmt: skip
    for init in tracked_files():
        if Path(init).name != "__init__.py" or Path(init).parts[0] in ("tests", "tools"):
            continue
        parts = Path(init).parent.parts
        assert all(part.isidentifier() for part in parts), init
        if parts:
            assert ".".join(parts) in found, init
