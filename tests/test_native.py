"""The compiled loop loads only with the MuJoCo it was built for, and says so in one line."""

import subprocess
import sys

import mujoco

from letitroll.core.loop import native
from letitroll.core.loop.native import lib

OTHER_MUJOCO = """
import mujoco
mujoco.mj_version = lambda: 4999000
import sys
sys.argv = ["letitroll", "run", "--seconds", "1"]
import letitroll.cli
sys.exit(letitroll.cli.main())  # as the letitroll command does
"""


def test_the_loop_was_built_for_the_installed_mujoco():
    assert int(lib.ltr_mujoco_version()) == mujoco.mj_version()
    assert native.library_path().exists()


def test_another_mujoco_is_refused_at_start_in_one_line_that_says_what_to_do():
    done = subprocess.run(
        [sys.executable, "-c", OTHER_MUJOCO], capture_output=True, text=True, timeout=120
    )
    assert done.returncode != 0
    assert "Traceback" not in done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert (
        f"built for MuJoCo {mujoco.__version__}" in lines[0] and "4.999.0 is installed" in lines[0]
    )
    assert lines[0].startswith("letitroll: ") and "install letitroll again" in lines[0]
