"""A command imports only what it uses: the help loads neither numpy, mujoco nor pydantic, and
`run` none of the other commands' modules, the lab or the lab tools."""

from __future__ import annotations

import json
import subprocess
import sys

PROBE = """
import importlib, json, sys
main = importlib.import_module("letitroll.cli.main")
parser = main.build_parser({named})
{action}
print(json.dumps(sorted(sys.modules)))
"""


def modules_after(named: list[str], action: str) -> set[str]:
    """The modules a fresh interpreter holds after building the parser for ``named``."""
    code = PROBE.format(named=named, action=action)
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return set(json.loads(result.stdout))


def test_the_help_loads_no_numpy_mujoco_or_pydantic() -> None:
    loaded = modules_after([], "parser.format_help()")
    assert not {"numpy", "mujoco", "pydantic"} & loaded


def test_run_loads_no_other_command_nor_the_lab() -> None:
    loaded = modules_after(["run"], "parser.parse_args(['run'])")
    assert "letitroll.cli.run" in loaded and "mujoco" in loaded
    others = {"letitroll.cli.sweep", "letitroll.cli.serve", "letitroll.cli.bench"}
    assert not others & loaded
    assert not {m for m in loaded if m.startswith(("letitroll.app", "letitroll.lab_tools"))}
    assert "viser" not in loaded and "letitroll.experiments.sweep" not in loaded
