"""The lab starts when this viser lacks one of the private modules the lab reaches into, with
one warning that names what it goes without (app/viser_private.py's PRIVATE_MODULES)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from letitroll.app.viser_private import PRIVATE_MODULES

# Runs in a fresh process: the lab's import of the named modules fails (as if viser had moved
# them; viser itself, which holds them already, keeps working), then the lab starts.
WITHOUT = """
import importlib, json, pathlib, sys, urllib.request, warnings

HIDDEN = set(sys.argv[1].split(","))
real_import_module = importlib.import_module


def import_module(name, package=None):
    if name in HIDDEN:  # viser keeps its own copy; only the lab's import of it fails
        raise ModuleNotFoundError(f"No module named {name!r}")
    return real_import_module(name, package)


importlib.import_module = import_module
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    from letitroll.app.server import Lab
    from letitroll.core.config import SessionConfig

    lab = Lab(SessionConfig(), port=int(sys.argv[2]), snapshots=pathlib.Path(sys.argv[3])).start()
    page = urllib.request.urlopen(lab.url, timeout=60).status
    alive = lab.sim.is_alive()
    lab.stop()
ours = [str(w.message) for w in caught if str(w.message).startswith("letitroll:")]
print(json.dumps({"page": page, "alive": alive, "warnings": ours}))
"""


@pytest.mark.parametrize("hidden", [*PRIVATE_MODULES, ",".join(PRIVATE_MODULES)])
def test_the_lab_starts_without_a_private_module_and_says_what_it_left_out(
    hidden: str, free_port, tmp_path: Path
) -> None:
    done = subprocess.run(
        [sys.executable, "-c", WITHOUT, hidden, str(free_port()), str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.splitlines()[-1])
    assert result["page"] == 200 and result["alive"], result
    names = hidden.split(",")
    assert len(result["warnings"]) == len(names), result["warnings"]
    for name in names:
        (warning,) = [w for w in result["warnings"] if name in w]
        assert PRIVATE_MODULES[name] in warning, warning
