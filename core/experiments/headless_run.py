"""A headless run: advance a session, then write its trajectory and summary to a folder."""

from __future__ import annotations

import contextlib
import json
import signal
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import IO, Any

import numpy as np

from core import metrics
from core.experiments.video import FollowCamera, VideoSettings, VideoWriter, filming
from core.files import atomic_writer, write_atomically
from core.loop.recorder import Trajectory
from core.loop.session import Session
from core.snapshot import RECENT_SECONDS
from core.world.scene import SceneInfo


def trajectory_header(n_sensors: int, n_motors: int) -> list[str]:
    """CSV columns: t,x,y,z first (the sphere centre), then sensors, motors and |xi|."""
    return (
        ["t", "x", "y", "z"]
        + [f"x{i}" for i in range(n_sensors)]
        + [f"y{k}" for k in range(n_motors)]
        + ["xi_norm"]
    )


def trajectory_table(trajectory: Trajectory, robot: int = 0) -> np.ndarray:
    """The CSV's columns for ``robot`` as one float array (T, columns)."""
    return np.column_stack(
        [
            trajectory.t,
            trajectory.position[:, robot],
            trajectory.sensors[:, robot],
            trajectory.motors[:, robot],
            trajectory.xi_norm[:, robot],
        ]
    )


CSV_DIGITS = 12  # significant digits: relative error 5e-12, twice as fast to write as repr


def write_rows(handle: IO[str], table: np.ndarray) -> None:
    """Rows as CSV text with CSV_DIGITS significant digits, one format per row, one write
    (snapshots, not the CSV, carry the exact state)."""
    row_format = ",".join([f"%.{CSV_DIGITS}g"] * table.shape[1]) + "\n"
    handle.write("".join(map(row_format.__mod__, map(tuple, table.tolist()))))


def write_trajectory_csv(path: Path, trajectory: Trajectory, robot: int = 0) -> None:
    """One row per recorded step for ``robot``, with a header; whole or not at all."""
    n, m = trajectory.sensors.shape[2], trajectory.motors.shape[2]
    with atomic_writer(path, "w", newline="") as handle:
        handle.write(",".join(trajectory_header(n, m)) + "\n")
        write_rows(handle, trajectory_table(trajectory, robot))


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


STREAM_SECONDS = 100.0  # simulated seconds per chunk streamed to disk
FILMED_CHUNK_SECONDS = 5.0  # filming is slower than real time: report progress more often


class SummaryTrack:
    """What ``summarise`` needs of a long run, kept as the rows stream past: time and every
    centre at the recorded rate (32 bytes a row per sphere, room made once for the expected
    rows) and the response matrices of the rows its eigenvalue series will show, chosen in
    advance from the expected length."""

    def __init__(self, expected_rows: int, robots: int, n_sensors: int, n_motors: int) -> None:
        self.series_rows = metrics.thin(np.arange(expected_rows), SERIES_POINTS)  # ascending
        self.shape = (robots, n_sensors, n_motors)
        self._t = np.empty(expected_rows + 1)
        self._position = np.empty((expected_rows + 1, robots, 3))
        self._response_t: list[float] = []
        self._response: list[np.ndarray] = []
        self.rows = 0

    def add(self, rows: Trajectory) -> None:
        count = len(rows.t)
        if self.rows + count > len(self._t):  # more rows than expected: make room
            grow = max(count, len(self._t) // 2)
            self._t = np.concatenate([self._t, np.empty(grow)])
            self._position = np.concatenate(
                [self._position, np.empty((grow, *self._position.shape[1:]))]
            )
        self._t[self.rows : self.rows + count] = rows.t
        self._position[self.rows : self.rows + count] = rows.position
        lo, hi = np.searchsorted(self.series_rows, [self.rows, self.rows + count])
        for i in self.series_rows[lo:hi] - self.rows:  # the series' rows in this chunk
            self._response_t.append(float(rows.t[i]))
            self._response.append(rows.response[i].copy())
        self.rows += count

    def last_time(self) -> float:
        """The time of the last row held (-inf before the first)."""
        return float(self._t[self.rows - 1]) if self.rows else -np.inf

    def trajectory(self) -> Trajectory:
        """A Trajectory for ``summarise``: t and position (views, no copy); the fields not
        kept (the CSV has them) are zero views that take no memory."""
        R, n, m = self.shape
        T = self.rows
        return Trajectory(
            t=self._t[:T],
            position=self._position[:T],
            sensors=np.broadcast_to(0.0, (T, R, n)),
            motors=np.broadcast_to(0.0, (T, R, m)),
            xi_norm=np.broadcast_to(0.0, (T, R)),
            error=np.broadcast_to(0.0, (T, R)),
            response=np.broadcast_to(0.0, (T, R, m, m)),
        )

    def eigenvalue_rows(self) -> Trajectory:
        """The rows the eigenvalue series shows (t and response only)."""
        R, n, m = self.shape
        count = len(self._response_t)
        return Trajectory(
            t=np.array(self._response_t),
            position=np.zeros((count, R, 3)),
            sensors=np.zeros((count, R, n)),
            motors=np.zeros((count, R, m)),
            xi_norm=np.zeros((count, R)),
            error=np.zeros((count, R)),
            response=np.array(self._response).reshape(count, R, m, m),
        )


def run_experiment(
    session: Session,
    seconds: float,
    out: Path,
    progress: Callable[[float, float], None] | None = None,
    video: tuple[Path, VideoSettings] | None = None,
) -> dict[str, Any]:
    """Run ``seconds`` more of ``session`` headless, streaming trajectory.csv to disk as it
    goes (memory does not hold the rows; a writer thread formats one chunk while the next
    one runs, on another core), then write summary.json (of the rows this run
    recorded: a resumed session's earlier rows are not repeated).

    Both files appear whole or not at all. Ctrl-C is held back to the end of the chunk in
    hand: the rows so far are written, the summary says ``"interrupted": true`` with the
    seconds done, and KeyboardInterrupt is raised once the files are in place (the caller
    saves a snapshot to continue from).
    """
    started = session.time
    out.mkdir(parents=True, exist_ok=True)
    dt = session.config.control_dt
    total_steps = round(seconds / dt)
    chunk = STREAM_SECONDS if video is None else FILMED_CHUNK_SECONDS  # progress while filming
    frame = 1 if video is None else video[1].steps_per_frame(dt)  # whole frames per chunk
    chunk_steps = frame * max(1, round(chunk / dt / frame))
    expected_rows = total_steps // session.record_every
    n, m = session.n_sensors, session.arrays.n_motors
    track = SummaryTrack(expected_rows, session.robot_count, n, m)
    done = 0
    with (
        atomic_writer(out / "trajectory.csv", "w", newline="") as handle,
        deferred_interrupt() as interrupt,
        ThreadPoolExecutor(max_workers=1, thread_name_prefix="letitroll-csv") as writer,
        film(session, video) as camera,
    ):
        handle.write(",".join(trajectory_header(n, m)) + "\n")
        pending: Future[None] | None = None  # the last chunk's rows, formatted and written
        while done < total_steps and not interrupt.requested:  # while the next one runs
            steps = min(chunk_steps, total_steps - done)
            if camera is None:
                session.advance(steps)  # the compiled loop releases the GIL
            else:
                camera.advance(steps)  # in frame-sized pieces, a frame after each
            done += steps
            rows = session.recorder.trajectory()  # in time order: the fresh ones are a tail
            first = np.searchsorted(rows.t, max(started, track.last_time()) + 1e-9, side="right")
            fresh = rows.select(slice(int(first), None))
            if pending is not None:
                pending.result()  # one chunk in flight at most: memory stays bounded
            pending = writer.submit(write_rows, handle, trajectory_table(fresh))
            track.add(fresh)
            session.recorder.forget_before(session.time - RECENT_SECONDS)
            if progress is not None:
                progress(done * dt, total_steps * dt)
        if pending is not None:
            pending.result()
    interrupted = interrupt.requested
    ran = done * dt
    summary = summarise(session, track.trajectory(), ran)
    eigen_rows = track.eigenvalue_rows()
    summary["eigenvalues_R"] = eigenvalue_series(eigen_rows, 0)
    for robot, robot_summary in enumerate(summary.get("robots", [])):
        robot_summary["eigenvalues_R"] = eigenvalue_series(eigen_rows, robot)
    if session.emergence_time_s is not None:  # a resumed session had rolled already
        summary["emergence_time_s"] = session.emergence_time_s
    elif summary["emergence_time_s"] is not None:
        session.emergence_time_s = summary["emergence_time_s"]
    summary["start_time_s"] = started
    summary["interrupted"] = interrupted
    write_atomically(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    if interrupted:
        raise KeyboardInterrupt
    return summary


class Filming:
    """A run being filmed: advances in pieces of one frame and films after each."""

    def __init__(self, session: Session, camera: FollowCamera, writer: VideoWriter, k: int):
        self.session, self.camera, self.writer, self.steps_per_frame = session, camera, writer, k

    def advance(self, steps: int) -> None:
        while steps > 0:
            piece = min(self.steps_per_frame, steps)
            self.session.advance(piece)
            steps -= piece
            self.writer.add(self.camera.frame(self.session.data))


@contextlib.contextmanager
def film(session: Session, video: tuple[Path, VideoSettings] | None) -> Iterator[Filming | None]:
    """Film ``session`` into ``video``'s file (None: no video); the MP4 is whole at the end."""
    if video is None:
        yield None
        return
    path, settings = video
    k = settings.steps_per_frame(session.config.control_dt)
    fps = 1.0 / (k * session.config.control_dt)
    body, radius = int(session.world.body_ids[0]), session.config.robot.radius
    with filming(path, session.model, settings, fps, body, radius) as (camera, writer):
        yield Filming(session, camera, writer, k)


class Interrupt:
    """Whether Ctrl-C came while ``deferred_interrupt`` held it back."""

    requested = False


@contextlib.contextmanager
def deferred_interrupt() -> Iterator[Interrupt]:
    """Hold Ctrl-C (SIGINT) back until the block checks ``requested``, so a chunk of steps
    and its rows are never torn apart; outside the main thread it changes nothing."""
    interrupt = Interrupt()
    if threading.current_thread() is not threading.main_thread():
        yield interrupt
        return

    def note(signum: int, frame: object) -> None:
        interrupt.requested = True

    previous = signal.signal(signal.SIGINT, note)
    try:
        yield interrupt
    finally:
        signal.signal(signal.SIGINT, previous)
