"""A command imports only what it uses: the help loads neither numpy, mujoco nor pydantic,
`run` none of the other commands' modules, the lab, the lab tools nor matplotlib, and the lab
no matplotlib until a figure is drawn."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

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


def modules_after_code(code: str) -> set[str]:
    """The modules a fresh interpreter holds after running ``code``, which imports the command
    line as the ``letitroll`` script does (``letitroll.cli``, which sets MUJOCO_GL)."""
    listing = "print(json.dumps(sorted(sys.modules)))"
    probe = f"import json, sys\nimport letitroll.cli\n{code}\n{listing}"
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return set(json.loads(result.stdout.splitlines()[-1]))


def test_a_run_loads_neither_matplotlib_nor_scipy(tmp_path: Path) -> None:
    out = tmp_path / "run"
    loaded = modules_after_code(
        f"assert letitroll.cli.main(['run', '--seconds', '0.2', '--out', {str(out)!r}]) == 0"
    )
    assert (out / "summary.json").is_file()  # it ran
    assert not {m for m in loaded if m.split(".")[0] in ("matplotlib", "scipy")}


def test_the_lab_loads_matplotlib_only_to_draw() -> None:
    loaded = modules_after_code("import letitroll.app.server")
    assert "letitroll.app.experiments_tab" in loaded and "letitroll.experiments.figures" in loaded
    assert not {m for m in loaded if m.split(".")[0] == "matplotlib"}
    drawn = modules_after_code(
        "from letitroll.experiments.lazy_pyplot import plt\nplt.close(plt.figure())"
    )
    assert "matplotlib.pyplot" in drawn and "matplotlib.backends.backend_agg" in drawn
