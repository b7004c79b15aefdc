"""summary.json of a run, made as its rows stream past: memory does not grow with the run.

Every sphere's metrics come from the streams of ``core.metrics_stream``; the eigenvalue
series of R = C A keeps the response matrices of SERIES_POINTS rows chosen in advance from
the number of rows the run is expected to record.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core import metrics
from ..core.loop.recorder import Trajectory
from ..core.metrics_stream import BasinStream, CorridorStream, MotionStream, WellStream
from ..core.session.session import Session

SERIES_POINTS = 300  # rows kept of each time series in summary.json
WorldStream = BasinStream | CorridorStream | WellStream


def eigenvalue_series(t: np.ndarray, response: np.ndarray) -> dict[str, list]:
    """Eigenvalues of R = C A at the rows given (T,), (T, m, m): real parts and moduli,
    largest modulus first."""
    if not len(t):
        return {"t": [], "real": [], "modulus": [], "max_modulus": []}
    eigenvalues = np.linalg.eigvals(response)
    order = np.argsort(-np.abs(eigenvalues), axis=1)
    eigenvalues = np.take_along_axis(eigenvalues, order, axis=1)
    return {
        "t": t.round(3).tolist(),
        "real": np.real(eigenvalues).round(4).tolist(),
        "modulus": np.abs(eigenvalues).round(4).tolist(),
        "max_modulus": np.abs(eigenvalues).max(axis=1).round(4).tolist(),
    }


class RunSummary:
    """What summary.json says of the rows added so far, for every sphere of ``session``."""

    def __init__(self, session: Session, expected_rows: int) -> None:
        self.session = session
        self.series_rows = metrics.thin(np.arange(expected_rows), SERIES_POINTS)  # ascending
        radius = session.config.robot.radius
        self.diameter = 2.0 * radius
        self.motion = [MotionStream(self.diameter) for _ in range(session.robot_count)]
        self.worlds = [self._world_stream() for _ in range(session.robot_count)]
        self._response_t: list[float] = []
        self._response: list[np.ndarray] = []
        self.rows = 0

    def _world_stream(self) -> WorldStream | None:
        """The stream of the scene layout's own metrics, if it has any."""
        info, radius = self.session.world.info, self.session.config.robot.radius
        if info.layout == "basin":
            return BasinStream(info.centre, self.series_rows)
        if info.layout == "corridor" and info.corridor_radius and info.corridor_width:
            return CorridorStream(info.centre, info.corridor_radius, info.corridor_width, radius)
        if info.layout == "hills" and info.wells and info.well_radius:
            return WellStream(info.wells, info.well_radius)
        return None

    def add(self, rows: Trajectory) -> None:
        """Take the next recorded rows (every sphere's)."""
        if not len(rows.t):
            return
        radius = self.session.config.robot.radius
        for robot, (motion, world) in enumerate(zip(self.motion, self.worlds, strict=True)):
            xy, z = rows.position[:, robot, :2], rows.position[:, robot, 2]
            motion.add(rows.t, xy, z, rows.response[:, robot])
            if isinstance(world, BasinStream):
                world.add(rows.t, xy, z - radius)
            elif world is not None:
                world.add(rows.t, xy)
        lo, hi = np.searchsorted(self.series_rows, [self.rows, self.rows + len(rows.t)])
        for row in (self.series_rows[lo:hi] - self.rows).tolist():  # the series' rows here
            self._response_t.append(float(rows.t[row]))
            self._response.append(rows.response[row].copy())
        self.rows += len(rows.t)

    def robot_summary(self, robot: int, seconds: float) -> dict[str, Any]:
        """One sphere's metrics: its motion, re-initialisations, world metrics, eigenvalues."""
        start = self.session.world.start_positions[robot, :2]
        world = self.worlds[robot]
        m = self.session.arrays.n_motors
        shape = (len(self._response_t), self.session.robot_count, m, m)
        response = np.array(self._response).reshape(shape)  # none in a run shorter than a row
        return {
            **self.motion[robot].result(seconds, start),
            "reinitialisations": int(self.session.arrays.reinitialisations[robot]),
            **(world.result() if world is not None else {}),
            "eigenvalues_R": eigenvalue_series(np.array(self._response_t), response[:, robot]),
        }

    def result(self, seconds: float) -> dict[str, Any]:
        """summary.json: the first sphere's metrics at the top, each sphere's under "robots"
        when there are several, then the run's seconds, seed, scene and config."""
        session = self.session
        summary: dict[str, Any] = self.robot_summary(0, seconds)
        summary |= {"seconds": seconds, "seed": session.config.seed}
        if session.robot_count > 1:
            summary["robots"] = [self.robot_summary(r, seconds) for r in range(session.robot_count)]
        summary["scene"] = session.world.info.model_dump(mode="json")
        summary["config"] = session.config.model_dump(mode="json")
        return summary


def summarise(session: Session, trajectory: Trajectory, seconds: float) -> dict[str, Any]:
    """The summary of a whole trajectory held in memory (sweeps, reproduce, bench)."""
    summary = RunSummary(session, len(trajectory.t))
    summary.add(trajectory)
    return summary.result(seconds)
