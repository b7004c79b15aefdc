"""A headless run: advance a session, then write its trajectory and summary to a folder."""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from core import metrics
from core.loop.recorder import Trajectory
from core.loop.session import Session
from core.world.scene import SceneInfo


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


SERIES_POINTS = 300  # rows kept of each time series in summary.json


def eigenvalue_series(trajectory: Trajectory, robot: int) -> dict[str, list]:
    """Eigenvalues of R = C A over time (thinned): real parts, moduli, largest modulus."""
    rows = metrics.thin(np.arange(len(trajectory.t)), SERIES_POINTS)
    eigenvalues = np.linalg.eigvals(trajectory.response[rows, robot])
    order = np.argsort(-np.abs(eigenvalues), axis=1)
    eigenvalues = np.take_along_axis(eigenvalues, order, axis=1)
    return {
        "t": trajectory.t[rows].round(3).tolist(),
        "real": np.real(eigenvalues).round(4).tolist(),
        "modulus": np.abs(eigenvalues).round(4).tolist(),
        "max_modulus": np.abs(eigenvalues).max(axis=1).round(4).tolist(),
    }


def world_metrics(info: SceneInfo, trajectory: Trajectory, robot: int, radius: float) -> dict:
    """The metrics of the scene's layout: basin circling, corridor laps, wells escaped."""
    t, xy = trajectory.t, trajectory.position[:, robot, :2]
    if info.layout == "basin":
        distance, _ = metrics.polar(xy, info.centre)
        height = trajectory.position[:, robot, 2] - radius
        rows = metrics.thin(np.arange(len(t)), SERIES_POINTS)
        return {
            "circling_share": metrics.circling_share(t, xy, info.centre),
            "mean_radius": float(distance.mean()) if len(t) else 0.0,
            "mean_height": float(height.mean()) if len(t) else 0.0,
            "radius_over_time": {
                "t": t[rows].round(3).tolist(),
                "radius": distance[rows].round(3).tolist(),
                "height": height[rows].round(3).tolist(),
            },
        }
    if info.layout == "corridor" and info.corridor_radius and info.corridor_width:
        return {
            "laps": metrics.laps(xy, info.centre),
            "longest_lap_run": metrics.longest_lap_run(xy, info.centre),
            "wall_contacts_per_minute": metrics.wall_contacts_per_minute(
                t, xy, info.centre, info.corridor_radius, info.corridor_width, radius
            ),
        }
    if info.layout == "hills" and info.wells and info.well_radius:
        escapes = metrics.well_escape_rows(xy, info.wells, info.well_radius)
        return {"wells_escaped": len(escapes), "well_escape_times_s": t[escapes].round(2).tolist()}
    return {}


def motion_metrics(t: np.ndarray, xy: np.ndarray, z: np.ndarray) -> dict[str, Any]:
    """How the sphere moves (lengths in diameters): moving share, straightness over 30 s
    stretches and the share of straight ones (> 0.9), the fastest second and the hop height."""
    ratios = metrics.straightness(t, xy)
    speeds = metrics.interval_speeds(t, xy)
    return {
        "moving_share": metrics.moving_share(t, xy),
        "straightness": float(ratios.mean()) if len(ratios) else None,
        "straight_share": float(np.mean(ratios > 0.9)) if len(ratios) else 0.0,
        "curvy_share": float(np.mean(ratios < 0.5)) if len(ratios) else 0.0,
        "max_speed_1s": float(speeds.max()) if len(speeds) else 0.0,
        "hop_height": metrics.hop_height(z),
    }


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
            "rolling_share": metrics.rolling_share(trajectory.t, xy / diameter),
            **motion_metrics(trajectory.t, xy / diameter, trajectory.position[:, robot, 2]),
            "reinitialisations": int(session.arrays.reinitialisations[robot]),
            **world_metrics(session.world.info, trajectory, robot, session.config.robot.radius),
            "eigenvalues_R": eigenvalue_series(trajectory, robot),
        }

    summary: dict[str, Any] = robot_metrics(0)
    summary |= {"seconds": seconds, "seed": session.config.seed}
    if session.robot_count > 1:
        summary["robots"] = [robot_metrics(r) for r in range(session.robot_count)]
    summary["scene"] = session.world.info.model_dump(mode="json")
    summary["config"] = session.config.model_dump(mode="json")
    return summary


def run_experiment(
    session: Session,
    seconds: float,
    out: Path,
    progress: Callable[[float, float], None] | None = None,
) -> dict[str, Any]:
    """Run ``seconds`` more of ``session`` headless and write trajectory.csv, summary.json
    (of the rows this run recorded: a resumed session's earlier rows are not repeated)."""
    started = session.time
    whole = session.run(seconds, progress)
    new = whole.t > started + 1e-9
    trajectory = whole.select(new)
    out.mkdir(parents=True, exist_ok=True)
    write_trajectory_csv(out / "trajectory.csv", trajectory)
    summary = summarise(session, trajectory, seconds)
    if session.emergence_time_s is not None:  # a resumed session had rolled already
        summary["emergence_time_s"] = session.emergence_time_s
    elif summary["emergence_time_s"] is not None:
        session.emergence_time_s = summary["emergence_time_s"]
    summary["start_time_s"] = started
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary
