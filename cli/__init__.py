"""The ``letitroll`` command line: run, bench, reproduce, sweep and serve.

A package above ``letitroll.core`` and ``letitroll.app``: the core never imports the lab, and
the lab's viser is loaded only by the commands that serve it (``serve``, ``bench --lab``).
"""

import os

# mujoco would load GLFW at import for an on-screen renderer we never use (videos make their
# own EGL or OSMesa context): skipping it saves about 0.08 s of every start. A value the user
# set wins. Set before anything below imports mujoco.
os.environ.setdefault("MUJOCO_GL", "disable")

from .main import main

__all__ = ["main"]
