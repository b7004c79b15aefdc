"""Whole processes timed from outside, as a user runs them: start-up, the loop and the output.

``letitroll bench`` measures the same three pieces of work with ``letitroll`` and, when given
the build folder of the authors' simulator (LpzRobots, built headless), with theirs, in the
same run, so the ratios hold on a shared machine whose absolute speed drifts.
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field

from ..core.config import SensorConfig
from ..core.controllers.homeokinetic import HomeokineticConfig

REPEATS = 2  # best of: a whole process is noisier than a kernel loop
PEER_SIMULATIONS = {"plane": "sphericalrobot", "corridor": "sphere_corridor"}


class Work(BaseModel):
    """One piece of work: ``runs`` runs of ``minutes`` each in a scene, with a sensor kind."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    key: str
    scene: str
    sensors: str
    minutes: int = Field(ge=1, description="Simulated minutes per run (LpzRobots: whole).")
    runs: int = Field(default=1, ge=1, description="Runs on all cores (a sweep).")

    @property
    def simulated_seconds(self) -> float:
        return 60.0 * self.minutes * self.runs


def works(minutes: int) -> tuple[Work, ...]:
    """The issue's table scaled to ``minutes``: the plane for ``minutes``, the corridor with IR
    for a third of it, and four plane runs on all cores."""
    return (
        Work(key="plane_axis", scene="plane", sensors="axis", minutes=minutes),
        Work(key="corridor_ir", scene="corridor", sensors="ir", minutes=max(1, minutes // 3)),
        Work(key="plane_axis_4_runs", scene="plane", sensors="axis", minutes=minutes, runs=4),
    )


def ours(work: Work, out: Path) -> list[list[str]]:
    """The letitroll commands of ``work``: one ``run``, or one ``sweep`` of several seeds."""
    script = Path(sys.executable).with_name("letitroll")  # what a user types
    command = [str(script)] if script.exists() else [sys.executable, "-m", "letitroll.cli"]
    common = ["--scene", work.scene, "--sensors", work.sensors, "--seconds", f"{work.minutes * 60}"]
    if work.runs == 1:
        return [[*command, "run", *common, "--out", str(out)]]
    # A sweep's grid has defaults of its own: give it the run's (the paper's rule's).
    eps_c, noise = HomeokineticConfig().eps_c, SensorConfig().noise
    grid = ["--eps-c", f"{eps_c}", "--noise", f"{noise}"]
    return [[*command, "sweep", *common, *grid, "--seeds", str(work.runs), "--out", str(out)]]


def theirs(work: Work, build: Path, out: Path) -> list[list[str]]:
    """The LpzRobots commands of ``work``: one process per run (seeds 1, 2, ...)."""
    folder = build / "src" / "ode_robots" / "simulations" / PEER_SIMULATIONS[work.scene]
    command = [str(folder / "start_opt"), "-nographics", "-threads", "1", "-simtime",
               str(work.minutes), "-set", "{realtimefactor=0}"]  # fmt: skip
    if work.scene == "corridor":
        command += ["-sensors", work.sensors, "-poslog", str(out / "positions.log")]
    return [[*command, "-r", str(seed + 1)] for seed in range(work.runs)]


def time_commands(commands: list[list[str]], cwd: Path, env: dict[str, str]) -> float:
    """Wall seconds to run ``commands`` to the end, as many at a time as there are cores."""

    def one(command: list[str]) -> None:
        done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(command)} failed: {done.stderr.strip()[-500:]}")

    began = time.perf_counter()
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        list(pool.map(one, commands))
    return time.perf_counter() - began


def peer_environment(build: Path) -> dict[str, str]:
    """LpzRobots' shared libraries live in its install folder."""
    library = str(build / "install" / "lib")
    old = os.environ.get("LD_LIBRARY_PATH")
    return {**os.environ, "LD_LIBRARY_PATH": library if not old else f"{library}:{old}"}


START_UP_REPEATS = 5  # turns; the median of their ratios: start-up is short, the machine noisy


def user_environment() -> dict[str, str]:
    """The environment a user's command runs in: this project importable as installed, bytecode
    caches kept (this sandbox sets PYTHONDONTWRITEBYTECODE; a user's Python does not), and no
    MUJOCO_GL (letitroll's command sets its own; a user's shell has none)."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    if env.get("MUJOCO_GL") == "disable":  # as the command set it for itself
        env.pop("MUJOCO_GL")
    return env


def fresh_copy(folder: Path) -> Path:
    """The package as a fresh install has it, in ``folder``: its files and its compiled
    loop, none of its bytecode yet (its dependencies keep theirs, as pip compiled them)."""
    project = Path(sys.modules[__name__.partition(".")[0]].__file__ or "").resolve().parent
    copy = folder / "fresh"
    package = copy / "letitroll"
    for init in sorted(project.glob("*/__init__.py")):  # every package folder, found
        name = init.parent.name
        if name not in ("tests", "tools"):
            shutil.copytree(project / name, package / name, ignore=shutil.ignore_patterns(
                "__pycache__"))  # fmt: skip
    for name in ("__init__.py", "__main__.py"):
        shutil.copy2(project / name, package / name)
    return copy


def glfw_importable(env: dict[str, str]) -> bool:
    """Whether a user's ``import mujoco`` loads GLFW here: where it cannot, the two import
    ratios of ``measure_start_up`` measure the same thing."""
    probe = [sys.executable, "-c", "import glfw"]
    return subprocess.run(probe, env=env, capture_output=True, check=False).returncode == 0


def process_times(command: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float]:
    """Wall and cpu (user + system) seconds of one whole process, as the system counts them."""
    began = time.perf_counter()
    child = subprocess.Popen(
        command, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    assert child.stderr is not None
    with child.stderr:
        errors = child.stderr.read()
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - began
    child.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen must not wait
    if child.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed: {errors.strip()[-500:]}")
    return wall, usage.ru_utime + usage.ru_stime


def median(values: list[float]) -> float:
    """The median, to the millisecond (or the thousandth of a ratio) the bench prints."""
    return round(statistics.median(values), 3)


def measure_start_up() -> dict[str, float | bool]:
    """What ``run --seconds 1`` costs over ``python -c "import numpy, mujoco"`` as a user types
    it (mujoco then loads GLFW, where it is installed) and over the same import without GLFW
    (as letitroll imports mujoco): the three run in turn START_UP_REPEATS times, and each ratio
    is the median of the turns' ratios, of wall and of cpu time (the turns share the machine's
    drift); every run after the first has its bytecode, as an installed package does. Also the
    first run of a freshly installed copy (its bytecode not yet written) over the later ones."""
    env = user_environment()
    headless = {**env, "MUJOCO_GL": "disable"}
    imports = [sys.executable, "-c", "import numpy, mujoco"]
    with tempfile.TemporaryDirectory(prefix="letitroll-start-") as folder:
        here = Path(folder)
        fresh_env = {**env, "PYTHONPATH": str(fresh_copy(here))}
        run = [sys.executable, "-m", "letitroll.cli", "run", "--seconds", "1", "--out",
               str(here / "run")]  # fmt: skip
        first, _ = process_times(run, here, fresh_env)
        turns = [
            (
                process_times(run, here, fresh_env),
                process_times(imports, here, env),
                process_times(imports, here, headless),
            )
            for _ in range(START_UP_REPEATS)
        ]
    result: dict[str, float | bool] = {}
    for index, name in ((0, "run_1s"), (1, "import_numpy_mujoco"),
                        (2, "import_numpy_mujoco_without_glfw")):  # fmt: skip
        result[f"start_up_{name}_wall_s"] = median([turn[index][0] for turn in turns])
        result[f"start_up_{name}_cpu_s"] = median([turn[index][1] for turn in turns])
    for index, name in ((1, ""), (2, "_without_glfw")):
        for measure, label in ((0, ""), (1, "_cpu")):
            result[f"start_up_run_1s_over_import{name}{label}_ratio"] = median(
                [turn[0][measure] / turn[index][measure] for turn in turns]
            )
    result["start_up_glfw_importable"] = glfw_importable(env)
    result["start_up_first_run_after_install_wall_s"] = round(first, 3)
    result["start_up_first_over_later_run_ratio"] = round(
        first / float(result["start_up_run_1s_wall_s"]), 3
    )
    return result


def measure_end_to_end(minutes: int, peer: Path | None = None) -> dict[str, float]:
    """Simulated seconds per wall second of each piece of work, whole processes, best of
    REPEATS; with ``peer`` (LpzRobots' build folder) theirs too and our ratio over theirs."""
    result: dict[str, float] = {}
    env = user_environment()
    with tempfile.TemporaryDirectory(prefix="letitroll-bench-") as folder:
        for work in works(minutes):
            ours_s, theirs_s = [], []
            for repeat in range(REPEATS):  # alternately, so drift hits both alike
                out = Path(folder) / f"{work.key}-{repeat}"
                ours_s.append(time_commands(ours(work, out), Path(folder), env))
                if peer is not None:
                    out.mkdir(parents=True, exist_ok=True)
                    peer_env = peer_environment(peer)
                    theirs_s.append(time_commands(theirs(work, peer, out), out, peer_env))
            name = f"end_to_end_{work.key}_{work.minutes}min"
            if work.runs > 1:
                name += f"_x{work.runs}"
            result[f"{name}_wall_s"] = round(min(ours_s), 3)
            result[f"{name}_sim_seconds_per_wall_second"] = round(
                work.simulated_seconds / min(ours_s), 1
            )
            if theirs_s:
                result[f"{name}_lpzrobots_wall_s"] = round(min(theirs_s), 3)
                result[f"{name}_over_lpzrobots_ratio"] = round(min(theirs_s) / min(ours_s), 3)
    return result
