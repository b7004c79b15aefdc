"""A headless run: advance a session, then write its trajectory and summary to a folder."""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from core import metrics
from core.config import SessionConfig
from core.recorder import Trajectory
from core.session import Session


def trajectory_header(n_sensors: int, n_motors: int) -> list[str]:
    """CSV columns: t,x,y,z first (the sphere centre), then sensors, motors and |xi|."""
    return (
        ["t", "x", "y", "z"]
        + [f"x{i}" for i in range(n_sensors)]
        + [f"y{k}" for k in range(n_motors)]
        + ["xi_norm"]
    )


def write_trajectory_csv(path: Path, trajectory: Trajectory, robot: int = 0) -> None:
    """One row per recorded step for ``robot``, with a header."""
    n, m = trajectory.sensors.shape[2], trajectory.motors.shape[2]
    table = np.column_stack(
        [
            trajectory.t,
            trajectory.position[:, robot],
            trajectory.sensors[:, robot],
            trajectory.motors[:, robot],
            trajectory.xi_norm[:, robot],
        ]
    )
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(trajectory_header(n, m))
        writer.writerows(table.tolist())


def summarise(session: Session, trajectory: Trajectory, seconds: float) -> dict[str, Any]:
    """The run's metrics for the first robot (and per robot when there are several)."""
    diameter = 2.0 * session.config.robot.radius

    def robot_metrics(robot: int) -> dict[str, Any]:
        xy = trajectory.position[:, robot, :2]
        start = session.world.start_positions[robot, :2]
        path = metrics.path_length(trajectory.t, xy) / diameter
        return {
            "emergence_time_s": metrics.emergence_time(trajectory.t, xy, diameter=diameter),
            "mean_speed": path / seconds if seconds > 0 else 0.0,
            "path_length": path,
            "net_displacement": metrics.net_displacement(xy, start) / diameter,
            "reinitialisations": session.controllers[robot].reinitialisations,
        }

    summary: dict[str, Any] = robot_metrics(0)
    summary |= {"seconds": seconds, "seed": session.config.seed}
    if session.robots > 1:
        summary["robots"] = [robot_metrics(r) for r in range(session.robots)]
    summary["config"] = session.config.model_dump(mode="json")
    return summary


def run_experiment(
    config: SessionConfig,
    seconds: float,
    out: Path,
    progress: Callable[[float, float], None] | None = None,
) -> dict[str, Any]:
    """Run ``seconds`` of a fresh session headless and write trajectory.csv, summary.json."""
    session = Session(config)
    trajectory = session.run(seconds, progress)
    out.mkdir(parents=True, exist_ok=True)
    write_trajectory_csv(out / "trajectory.csv", trajectory)
    summary = summarise(session, trajectory, seconds)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary
