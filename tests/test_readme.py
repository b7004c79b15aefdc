"""What README.md shows a user runs as it stands."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def python_blocks(markdown: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", markdown, flags=re.DOTALL)


def test_the_python_example_runs_and_prints_what_it_says(tmp_path: Path) -> None:
    block = python_blocks((ROOT / "README.md").read_text())[0]
    done = subprocess.run(
        [sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    first, second = done.stdout.splitlines()
    assert re.fullmatch(r"t = 30 s, speed \d+\.\d\d diameters/s", first), first
    assert second.startswith("the sphere went [") and second.endswith("(x, y) in m"), second


def test_the_batch_and_lab_example_runs_and_prints_what_it_says(tmp_path: Path) -> None:
    block = python_blocks((ROOT / "README.md").read_text())[1]
    done = subprocess.run(
        [sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()  # viser adds a line of its own when the lab stops
    runs = [line for line in lines if line.startswith("seed ")]
    (lab,) = [line for line in lines if line.startswith("the lab is at")]
    assert sorted(int(line.split()[1].rstrip(":")) for line in runs) == [0, 1, 2, 3], runs
    for line in runs:
        assert re.fullmatch(r"seed \d: \d+\.\d\d s, speed \d+\.\d\d diameters/s", line), line
    assert re.fullmatch(r"the lab is at http://127\.0\.0\.1:\d+", lab), lab
