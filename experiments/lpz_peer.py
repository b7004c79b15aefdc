"""``reproduce --peer BUILD``: every entry of lpz_measured's table measured anew with the
committed driver in an LpzRobots build, its pose logs read by the entry's analysis.

BUILD is the folder ``tools/lpzrobots/build`` printed. The runs go in parallel, as many as
there are cores, each niced; each seed's pose log stays in the output folder as the data.
"""

from __future__ import annotations

import json
import os
import subprocess
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from . import lpz_measured
from .lpz_measured import TABLE, PeerEntry, PeerNumbers

NICENESS = 10
# The committed driver, beside the package in a source checkout (absent from an install).
COMMITTED_DRIVER = Path(__file__).resolve().parents[1] / "tools/lpzrobots/sphere_corridor/main.cpp"


class NotABuildError(ValueError):
    """BUILD is not an LpzRobots build with the committed driver: one line says why."""


def driver_folder(build: Path) -> Path:
    return build / "src" / "ode_robots" / "simulations" / lpz_measured.DRIVER


def check_build(build: Path) -> Path:
    """The driver's folder in ``build``, or NotABuild naming what is missing."""
    folder = driver_folder(build)
    hint = "run tools/lpzrobots/build CLONE and pass the folder it prints"
    if not (folder / "start_opt").is_file() or not os.access(folder / "start_opt", os.X_OK):
        raise NotABuildError(f"{build}: not an LpzRobots build (no {folder / 'start_opt'}); {hint}")
    built = folder / "main.cpp"
    if COMMITTED_DRIVER.is_file() and (
        not built.is_file() or built.read_bytes() != COMMITTED_DRIVER.read_bytes()
    ):
        raise NotABuildError(f"{build}: its {built} is not the committed driver; {hint}")
    return folder


def build_commit(build: Path) -> str:
    """The LpzRobots commit the build was made from (its stamp, else its tree's git)."""
    stamp = build / ".lpzrobots-commit"
    if stamp.is_file() and stamp.read_text().strip():
        return stamp.read_text().strip()[:8]
    done = subprocess.run(
        ["git", "-C", str(build / "src"), "rev-parse", "HEAD"], capture_output=True, text=True
    )
    return done.stdout.strip()[:8] if done.returncode == 0 else "unknown"


def read_pose_log(path: Path) -> np.ndarray:
    """Rows t x y z of the driver's pose log (its '#' header skipped)."""
    rows = np.loadtxt(path, comments="#", ndmin=2)
    if rows.shape[1] != 4 or len(rows) < 2:
        raise RuntimeError(f"{path}: not a pose log of rows t x y z")
    return rows


def log_path(out: Path, entry: PeerEntry, seed: int) -> Path:
    return out / entry.name.replace("/", "-") / f"seed-{seed}.log"


def run_driver(build: Path, entry: PeerEntry, seed: int, log: Path) -> None:
    """One seed of one entry, niced, in the driver's folder (it reads its files there)."""
    log.parent.mkdir(parents=True, exist_ok=True)
    library = str(build / "install" / "lib")
    old = os.environ.get("LD_LIBRARY_PATH")
    env = {**os.environ, "LD_LIBRARY_PATH": library if not old else f"{library}:{old}"}
    command = ["nice", "-n", str(NICENESS), "./start_opt", *entry.arguments(seed, str(log))]
    done = subprocess.run(
        command, cwd=driver_folder(build), env=env, capture_output=True, text=True
    )
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed: {done.stderr.strip()[-300:]}")


def measure(
    build: Path,
    out: Path,
    entries: tuple[PeerEntry, ...] = TABLE,
    progress: Callable[[int, int], None] | None = None,
) -> PeerNumbers:
    """Every entry's numbers measured now in ``build``, pose logs kept under ``out``. Entries
    whose command is the same for a seed (the family's InvertMotorNStep cells and the Fig. 5
    study's set B) share that seed's run and log."""
    build, out = build.resolve(), out.resolve()  # the driver runs in its own folder
    check_build(build)
    logs: dict[tuple[object, ...], Path] = {}
    jobs = []
    for entry in entries:
        for seed in entry.seeds:
            if entry.run_key(seed) not in logs:
                logs[entry.run_key(seed)] = log_path(out, entry, seed)
                jobs.append((entry, seed))
    done = 0

    def one(job: tuple[PeerEntry, int]) -> None:
        nonlocal done
        entry, seed = job
        run_driver(build, entry, seed, logs[entry.run_key(seed)])
        done += 1
        if progress is not None:
            progress(done, len(jobs))

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        list(pool.map(one, jobs))
    values = {
        entry.name: lpz_measured.analyse(
            entry, {seed: read_pose_log(logs[entry.run_key(seed)]) for seed in entry.seeds}
        )
        for entry in entries
    }
    where = f"measured now with --peer {build} at commit {build_commit(build)}"
    return PeerNumbers(values, where)


def write_stored_form(fresh: PeerNumbers, path: Path) -> None:
    """``fresh`` in the stored file's form (lpz_measured.STORED_FILE), dated today (UTC):
    copied over the stored file, it makes these the numbers ``reproduce`` prints."""
    today = datetime.now(UTC).date().isoformat()
    path.write_text(json.dumps(lpz_measured.to_json(fresh, today), indent=1) + "\n")


SAME = 1e-4 + 1e-9  # one unit of the last stored decimal of the window speeds (rounding)


def compare(stored: object, fresh: object) -> tuple[float, str]:
    """The largest difference of two numbers or sequences, and where they first part."""
    a = np.atleast_1d(np.asarray(stored, dtype=float))
    b = np.atleast_1d(np.asarray(fresh, dtype=float)) if fresh is not None else np.zeros(0)
    if len(a) != len(b):
        return float("nan"), f"{len(a)} values stored, {len(b)} fresh"
    gaps = np.abs(a - b)
    apart = np.flatnonzero(gaps > SAME)
    return float(gaps.max()), (f"from value {apart[0] + 1}" if len(apart) else "equal")


def differences(fresh: PeerNumbers) -> list[str]:
    """A markdown table: each entry's stored numbers against the fresh ones."""
    lines = [
        f"# LpzRobots' numbers: stored ({lpz_measured.STORED.provenance}) against fresh "
        f"({fresh.provenance})",
        "",
        "| entry | command | number | stored | on | fresh | largest difference | |",
        "|---|---|---|---|---|---|---|---|",
    ]
    stored = lpz_measured.STORED
    for entry in TABLE:
        if entry.name not in fresh.values:
            continue
        now: Mapping[Any, Any] = fresh.values[entry.name]
        date = (stored.dates or {}).get(entry.name, "")
        for key, value in stored.values.get(entry.name, {}).items():
            fresh_value = now.get(key)
            worst, where = compare(value, fresh_value)
            lines.append(
                f"| {entry.name} | {entry.command()} | {key} | {value} | {date} | "
                f"{fresh_value} | "
                f"{worst:.4g} | {where} |"
            )
    return [*lines, ""]
