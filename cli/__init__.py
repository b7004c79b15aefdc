"""The ``letitroll`` command line: run, bench, reproduce, sweep and serve.

A package above every other layer (``core``, ``experiments``, ``app``, ``lab_tools``): the core
never imports the lab, and the lab and its viser are loaded only by the commands that need
them: ``serve`` imports ``letitroll.app``, ``bench --lab`` and ``bench --soak`` import
``letitroll.lab_tools``, which imports the lab.
"""

import os

# mujoco would load GLFW at import for an on-screen renderer we never use (videos make their
# own EGL or OSMesa context): skipping it saves about 0.08 s of every start. A value the user
# set wins. Set before anything below imports mujoco.
os.environ.setdefault("MUJOCO_GL", "disable")
# pydantic would look through every installed package's entry points for plugins of its own
# when the first model is built (reading each one's metadata): the command line uses none,
# and skipping the search saves about 2 % of a run's start. A value the user set wins.
os.environ.setdefault("PYDANTIC_DISABLE_PLUGINS", "__all__")

from .main import main

__all__ = ["main"]
