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
    (block,) = python_blocks((ROOT / "README.md").read_text())
    done = subprocess.run(
        [sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    first, second = done.stdout.splitlines()
    assert re.fullmatch(r"t = 30 s, speed \d+\.\d\d diameters/s", first), first
    assert second.startswith("the sphere went [") and second.endswith("(x, y) in m"), second
