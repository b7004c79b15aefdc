"""Bounded, thinned histories of a running session, for plots, trails and the emergence time.

The simulation may run a thousand times faster than real time, so every buffer keeps at most
one sample per time bucket over a fixed window of simulated time: memory and plotting cost stay
constant however long the lab runs.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..core.loop.recorder import Trajectory
from ..core.session.readout import Status
from ..core.snapshot import SeriesSnapshot, ViewerBuffers

Array = NDArray[np.float64]

PLOT_WINDOW_S = 180.0  # the plots show the last three minutes of simulated time
PLOT_POINTS = 300  # 0.6 s apart: enough for the eye, half the bytes of 600
TRAIL_WINDOW_S = 60.0
TRAIL_POINTS = 300


class ThinnedSeries:
    """The last ``window`` s of rows (t, values), thinned to one row per window/capacity s."""

    def __init__(self, width: int, window: float, capacity: int) -> None:
        self.width, self.window, self.capacity = width, window, capacity
        self.spacing = window / capacity
        self.clear()

    def clear(self) -> None:
        """Forget every row (after a reset or a change of shape)."""
        self._t = np.zeros(self.capacity)
        self._values = np.zeros((self.capacity, self.width))
        self._count, self._head = 0, 0
        self._last_bucket = -np.inf

    def extend(self, t: Array, values: Array) -> None:
        """Add rows (T,), (T, width) in time order; keeps the first row of each new bucket."""
        if len(t) == 0:
            return
        buckets = np.floor(t / self.spacing)
        fresh = np.flatnonzero(buckets > self._last_bucket)
        if len(fresh) == 0:
            return
        _, first = np.unique(buckets[fresh], return_index=True)
        keep = fresh[first][-self.capacity :]
        self._last_bucket = float(buckets[keep[-1]])
        slots = (self._head + np.arange(len(keep))) % self.capacity
        self._t[slots] = t[keep]
        self._values[slots] = values[keep].reshape(len(keep), self.width)
        self._head = int((self._head + len(keep)) % self.capacity)
        self._count = min(self.capacity, self._count + len(keep))

    def arrays(self) -> tuple[Array, Array]:
        """Copies of the kept rows in time order: t (K,), values (K, width)."""
        order = (self._head - self._count + np.arange(self._count)) % self.capacity
        return self._t[order].copy(), self._values[order].copy()


class EmergenceWatch:
    """When rolling emerged per robot, as the session's Status says (core/loop/emergence.py)."""

    def __init__(self, robots: int, diameter: float) -> None:
        self.diameter = diameter
        self.times: list[float | None] = [None] * robots

    def take(self, status: Status) -> None:
        """Keep the Status's emergence times (a Status without them changes nothing)."""
        if len(status.emergence_s) == len(self.times):
            self.times = list(status.emergence_s)


@dataclass(frozen=True)
class PlotData:
    """What the plots show, in time order: rows (|xi|, E, speed) and learning (C, A, eig)."""

    row_t: Array
    xi_norm: Array  # (K, R)
    error: Array  # (K, R)
    speed: Array  # (K, R), mean speed over each thinned interval, diameters per second
    x: Array  # (K, R) sphere centres, world frame
    y: Array  # (K, R)
    learn_t: Array
    C: Array  # (K, R, m, n)
    A: Array  # (K, R, n, m)
    eigenvalues: NDArray[np.complex128]  # (K, R, m)
    extra: Array  # (K, R, n, n) each rule's extra matrix (S, C_u), top-left; zeros if none


class History:
    """Everything the lab plots, fed by the simulation thread and read by the publisher."""

    def __init__(self, robots: int, n_sensors: int, n_motors: int, diameter: float) -> None:
        self.robots, self.n, self.m, self.diameter = robots, n_sensors, n_motors, diameter
        self._lock = threading.Lock()
        R, n, m = robots, n_sensors, n_motors
        # |xi|, E, path length, then x and y of every robot
        self._rows = ThinnedSeries(5 * R, PLOT_WINDOW_S, PLOT_POINTS)
        width = R * (2 * m * n + 2 * m + n * n)  # C, A, eigenvalues, the rule's extra matrix
        self._learning = ThinnedSeries(width, PLOT_WINDOW_S, PLOT_POINTS)
        self._trail = ThinnedSeries(3 * R, TRAIL_WINDOW_S, TRAIL_POINTS)
        self.emergence = EmergenceWatch(robots, diameter)
        self._path = np.zeros(R)
        self._last_xy: Array | None = None
        self.version = 0  # counts the changes: the publisher re-sends the plots when it moves

    def feed(self, rows: Trajectory, status: Status) -> None:
        """Add the rows recorded since the last call and a snapshot of the learning state."""
        with self._lock:
            if len(rows.t):
                xy = rows.position[:, :, :2]
                previous = xy[:1] if self._last_xy is None else self._last_xy[None]
                steps = np.linalg.norm(np.diff(np.concatenate([previous, xy]), axis=0), axis=2)
                path = self._path + np.cumsum(steps, axis=0) / self.diameter
                self._path, self._last_xy = path[-1], xy[-1]
                columns = [rows.xi_norm, rows.error, path, xy[:, :, 0], xy[:, :, 1]]
                self._rows.extend(rows.t, np.concatenate(columns, axis=1))
                self._trail.extend(rows.t, rows.position.reshape(len(rows.t), -1))
            self.emergence.take(status)
            if status.C.shape == (self.robots, self.m, self.n):
                eig = status.eigenvalues
                extra = np.zeros((self.robots, self.n, self.n))
                if status.extra is not None:
                    extra = status.extra
                learning = np.concatenate(
                    [status.C.ravel(), status.A.ravel(), eig.real.ravel(), eig.imag.ravel(),
                     extra.ravel()]
                )  # fmt: skip
                self._learning.extend(np.array([status.time]), learning[None])
            self.version += 1

    def plot_data(self) -> PlotData:
        """Copies of the plotted series (speed from path length over each kept interval)."""
        with self._lock:
            row_t, rows = self._rows.arrays()
            learn_t, learning = self._learning.arrays()
        R, n, m = self.robots, self.n, self.m
        xi_norm, error, path = rows[:, :R], rows[:, R : 2 * R], rows[:, 2 * R : 3 * R]
        x, y = rows[:, 3 * R : 4 * R], rows[:, 4 * R :]
        speed = np.zeros_like(path)
        if len(row_t) > 1:
            speed[1:] = np.diff(path, axis=0) / np.maximum(np.diff(row_t), 1e-9)[:, None]
            speed[0] = speed[1]
        K, cn = len(learn_t), R * m * n
        C = learning[:, :cn].reshape(K, R, m, n)
        A = learning[:, cn : 2 * cn].reshape(K, R, n, m)
        eig_end = 2 * cn + 2 * R * m
        eig = learning[:, 2 * cn : 2 * cn + R * m] + 1j * learning[:, 2 * cn + R * m : eig_end]
        extra = learning[:, eig_end:].reshape(K, R, n, n)
        return PlotData(
            row_t, xi_norm, error, speed, x, y, learn_t, C, A, eig.reshape(K, R, m), extra
        )

    def buffers(self) -> ViewerBuffers:
        """Everything plotted, as plain data for a snapshot."""
        with self._lock:
            series = {}
            for name, kept in self._series().items():
                t, values = kept.arrays()
                series[name] = SeriesSnapshot(t=t.tolist(), values=values.tolist())
            return ViewerBuffers(
                series=series,
                path=self._path.tolist(),
                last_xy=None if self._last_xy is None else self._last_xy.tolist(),
                emergence=list(self.emergence.times),
            )

    def restore(self, buffers: ViewerBuffers) -> None:
        """Take back what ``buffers`` saved. A series saved by another version of the lab
        (other columns) starts empty instead; ValueError if they are for another number of
        spheres."""
        with self._lock:
            if len(buffers.path) != self.robots or len(buffers.emergence) != self.robots:
                raise ValueError("viewer buffers are for another number of spheres")
            kept = self._series()
            for name, series in kept.items():
                series.clear()
                saved = buffers.series.get(name)
                if saved is None or not saved.t:
                    continue
                values = np.asarray(saved.values, dtype=float).reshape(len(saved.t), -1)
                if values.shape[1] == series.width:
                    series.extend(np.asarray(saved.t, dtype=float), values)
            self._path = np.asarray(buffers.path, dtype=float)
            self._last_xy = None if buffers.last_xy is None else np.asarray(buffers.last_xy)
            self.emergence.times = list(buffers.emergence)
            self.version += 1

    def _series(self) -> dict[str, ThinnedSeries]:
        return {"rows": self._rows, "learning": self._learning, "trail": self._trail}

    def trail(self) -> Array:
        """The recent path of every robot's centre, (K, R, 3) in time order."""
        with self._lock:
            _, positions = self._trail.arrays()
        return positions.reshape(len(positions), self.robots, 3)
