"""The metrics of ``core.metrics`` over rows that arrive in chunks, in memory that does not
grow with the run: what a 100-hour run's summary is made of.

Each stream keeps only what its metric still needs (the last seconds of rows, running
totals, a histogram of heights) and gives the numbers the function of ``core.metrics`` gives
on the whole trajectory, up to the order of floating-point sums; the hop height's 5th
percentile is read off a histogram of HEIGHT_BIN bins (within two bins of numpy's).
``tests/test_metrics_stream.py`` checks every stream against its function, fed in chunks.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .metrics import (
    EMERGENCE_BIN,
    EMERGENCE_HORIZON,
    EMERGENCE_MIN_WINDOWS,
    EMERGENCE_SPEED,
    EMERGENCE_STEP,
    EMERGENCE_SUSTAIN,
    EMERGENCE_SUSTAIN_S,
    FEEDBACK_CRITICAL,
    LAP_RUN_BACKTRACK,
    STEADY_FROM,
    WALL_TOLERANCE,
    WINDOW_STEPS,
    Emergence,
    emergence_from_speeds,
    judge_emergence,
    spectral_radius,
    window_times,
)

Array = NDArray[np.float64]
Rows = NDArray[np.int64]
HEIGHT_BIN = 1e-4  # bins of the height histogram (in the height's unit, metres)
FEEDBACK_BLOCK = 1000  # rows whose spectral radii are found at once until the rise is known


class Travel:
    """Time, position and distance travelled (the cumulative path) of the rows so far."""

    def __init__(self) -> None:
        self.rows = 0
        self.first_t = self.last_t = math.nan
        self.last_xy = np.zeros(2)
        self.travelled = 0.0

    def add(self, t: Array, xy: Array) -> Array:
        """Take a chunk; returns the distance travelled up to each of its rows."""
        previous = xy[:1] if self.rows == 0 else self.last_xy[None, :]
        if self.rows == 0:
            self.first_t = float(t[0])
        steps = np.linalg.norm(np.diff(np.concatenate([previous, xy]), axis=0), axis=1)
        travelled = self.travelled + np.cumsum(steps)
        self.travelled = float(travelled[-1])
        self.last_t, self.last_xy = float(t[-1]), xy[-1].copy()
        self.rows += len(t)
        return travelled


class Boundaries:
    """The rows where time first reaches each of t0, t0 + interval, t0 + 2 interval, ...,
    as ``np.searchsorted(t, np.arange(t0, stop, interval))`` finds them in the whole run
    (numpy's arange steps by ``(t0 + interval) - t0``, so this does too)."""

    def __init__(self, interval: float) -> None:
        self.interval = interval
        self.next_index = 0

    def crossings(self, t0: float, t: Array) -> tuple[Rows, Rows]:
        """(boundary indices, their rows in ``t``) for the boundaries this chunk reaches."""
        delta = (t0 + self.interval) - t0
        last = int((t[-1] - t0) // delta) + 1
        index = np.arange(self.next_index, max(self.next_index, last + 1))
        index = index[t0 + index * delta <= t[-1]]
        self.next_index += len(index)
        return index, np.searchsorted(t, t0 + index * delta)

    def count_below(self, t0: float, stop: float) -> int:
        """How many boundaries ``np.arange(t0, stop, interval)`` holds."""
        return max(0, math.ceil((stop - t0) / self.interval))


class Window:
    """Rows kept while a trailing window still needs them: a buffer of (t, values)."""

    def __init__(self, width: int) -> None:
        self.t = np.zeros(0)
        self.values = np.zeros((0, width))

    def joined(self, t: Array, values: Array) -> tuple[Array, Array]:
        return np.concatenate([self.t, t]), np.concatenate([self.values, values])

    def keep_from(self, t: Array, values: Array, row: int) -> None:
        self.t, self.values = t[row:], values[row:]


class EmergenceStream:
    """``metrics.emergence_time`` over chunks: the window speeds of the first
    EMERGENCE_HORIZON seconds (720 numbers) and a running sum of those from STEADY_FROM."""

    KEPT = round(EMERGENCE_HORIZON / EMERGENCE_BIN) + EMERGENCE_SUSTAIN - 1
    STEADY_FIRST = round(STEADY_FROM / EMERGENCE_BIN)

    def __init__(self) -> None:
        self.edges = Boundaries(EMERGENCE_BIN)
        self.first_t = math.nan
        self._last_edge: float | None = None  # travelled at the last window edge
        self.speeds: list[float] = []  # the first KEPT windows
        self.count = 0  # complete windows
        self.late_sum = 0.0  # sum of the speeds of windows STEADY_FIRST, STEADY_FIRST + 1, ...

    def add(self, t: Array, travelled: Array) -> None:
        """Take rows: times (T,) and the distance travelled up to each (diameters)."""
        if not len(t):
            return
        if math.isnan(self.first_t):
            self.first_t = float(t[0])
        _, rows = self.edges.crossings(self.first_t, t)
        for value in travelled[rows].tolist():
            if self._last_edge is not None:
                speed = (value - self._last_edge) / EMERGENCE_BIN
                if self.count < self.KEPT:
                    self.speeds.append(speed)
                if self.count >= self.STEADY_FIRST:
                    self.late_sum += speed
                self.count += 1
            self._last_edge = value

    def steady(self) -> float | None:
        """``metrics.steady_speed`` of the windows so far."""
        if self.count < EMERGENCE_MIN_WINDOWS:
            return None
        first = min(self.STEADY_FIRST, self.count // 2)
        if first == self.STEADY_FIRST:
            return self.late_sum / (self.count - first)
        return float(np.mean(self.speeds[first : self.count]))

    def time(self) -> float | None:
        """When rolling emerged, judged on the windows so far (it may change as the steady
        speed settles), or None."""
        if self.count < EMERGENCE_MIN_WINDOWS:
            return None
        return emergence_from_speeds(np.array(self.speeds), self.first_t, self.steady())


class RiseStream:
    """``metrics.sustained_rise`` over chunks, in constant memory: the first time a series
    rises above ``threshold`` (from at or below) and stays above for EMERGENCE_SUSTAIN_S."""

    def __init__(self, threshold: float) -> None:
        self.threshold = threshold
        self.found: float | None = None
        self.start: float | None = None  # a stretch above that began after a reading below
        self.was_above: bool | None = None
        self.last_t = math.nan

    def add(self, t: Array, values: Array) -> None:
        if self.found is not None or not len(t):
            return
        above = np.asarray(values) > self.threshold
        before = np.concatenate([[above[0] if self.was_above is None else self.was_above],
                                 above[:-1]])  # fmt: skip
        for i in np.flatnonzero(above != before).tolist():
            if above[i]:
                self.start = float(t[i])
                continue
            last = float(t[i - 1]) if i else self.last_t  # the stretch's last reading above
            if self.start is not None and last - self.start >= EMERGENCE_SUSTAIN_S - 1e-9:
                self.found = self.start
                return
            self.start = None
        long_enough = self.start is not None and t[-1] - self.start >= EMERGENCE_SUSTAIN_S - 1e-9
        if above[-1] and long_enough:
            self.found = self.start
        self.was_above, self.last_t = bool(above[-1]), float(t[-1])

    def running(self) -> float:
        """How long the open stretch above has lasted (0 if none or found)."""
        if self.found is not None or self.start is None or not self.was_above:
            return 0.0
        return self.last_t - self.start


class RollingStream:
    """``metrics.emergence`` over chunks: the window speeds of the first EMERGENCE_HORIZON
    seconds (7,200 numbers) and the feedback's rise, to judge against any frozen twin."""

    KEPT = round(EMERGENCE_HORIZON / EMERGENCE_STEP)

    def __init__(self) -> None:
        self.edges = Boundaries(EMERGENCE_STEP)
        self.first_t = self.last_t = math.nan
        self.at_edges: list[float] = []  # travelled at the last WINDOW_STEPS + 1 edges
        self.edge_count = 0
        self.speeds: list[float] = []
        self.feedback = RiseStream(FEEDBACK_CRITICAL)

    def add(self, t: Array, travelled: Array, response: Array | None) -> None:
        """Take rows: times (T,), the distance travelled up to each (diameters) and C A at
        each (T, m, m; None: not known, no feedback time)."""
        if not len(t):
            return
        if math.isnan(self.first_t):
            self.first_t = float(t[0])
        self.last_t = float(t[-1])
        _, rows = self.edges.crossings(self.first_t, t)
        for value in travelled[rows].tolist():
            self.at_edges = [*self.at_edges[-WINDOW_STEPS:], value]
            self.edge_count += 1
            width = len(self.at_edges) - 1  # steps in the window (fewer in the first 2 s)
            if width and len(self.speeds) < self.KEPT:
                self.speeds.append((value - self.at_edges[0]) / (width * EMERGENCE_STEP))
        self._add_feedback(t, response)

    def _add_feedback(self, t: Array, response: Array | None) -> None:
        """The spectral radius of C A, FEEDBACK_BLOCK rows at a time, until its rise is
        found; later rows change nothing, and one eigenvalue problem a row was most of a
        sweep's Python time. RiseStream gives the same in any chunks (tested)."""
        if response is None:
            return
        for first in range(0, len(t), FEEDBACK_BLOCK):
            if self.feedback.found is not None:
                return
            rows = slice(first, first + FEEDBACK_BLOCK)
            self.feedback.add(t[rows], spectral_radius(response[rows]))

    def times(self) -> Array:
        return window_times(self.first_t, len(self.speeds))

    def result(self, twin_speeds: list[Array] | None = None) -> Emergence:
        """What is known of emergence so far, against the frozen twins' window speeds."""
        duration = 0.0 if math.isnan(self.first_t) else self.last_t - self.first_t
        return judge_emergence(
            self.times(), np.array(self.speeds), self.feedback.found, duration, twin_speeds
        )


class MotionStream:
    """Path, emergence, moving share, straightness, fastest second and hop height of one
    sphere, as ``headless_run.summarise`` reports them (lengths in diameters)."""

    def __init__(self, diameter: float) -> None:
        self.diameter = diameter
        self.travel = Travel()
        self.emergence = EmergenceStream()  # the steady speed
        self.rolling = RollingStream()  # emergence against the frozen twin
        self.seconds = Boundaries(1.0)
        self._last_second: float | None = None  # travelled at the last 1 s boundary
        self.intervals = self.moving_intervals = 0
        self.fastest = 0.0
        self._smooth = Window(1)  # rows a +-0.5 s window may still need
        self._smooth_first = 0  # the first row in it whose speed is not counted yet
        self.rolling_rows = 0
        self.windows = Boundaries(30.0)
        self._window_start: tuple[float, Array] | None = None  # travelled, xy at a boundary
        self._pending: tuple[int, float] | None = None  # (index of its end boundary, ratio)
        self.ratios: list[float] = []  # one per 30 s: 100 hours hold 12,000
        self.z_max = -math.inf
        self.heights: dict[int, int] = {}

    def add(self, t: Array, xy_metres: Array, z: Array, response: Array | None = None) -> None:
        """Take the next rows: times (T,), centres (T, 2) in metres, heights (T,) and C A
        (T, m, m; None: not known, no feedback time)."""
        if not len(t):
            return
        xy = xy_metres / self.diameter
        travelled = self.travel.add(t, xy)
        self.emergence.add(t, travelled)
        self.rolling.add(t, travelled, response)
        self._add_seconds(t, travelled)
        self._count_smoothed(*self._smooth.joined(t, travelled[:, None]), final=False)
        self._add_windows(t, xy, travelled)
        self.z_max = max(self.z_max, float(z.max()))
        bins, counts = np.unique(np.floor(z / HEIGHT_BIN).astype(np.int64), return_counts=True)
        for b, c in zip(bins.tolist(), counts.tolist(), strict=True):
            self.heights[b] = self.heights.get(b, 0) + c

    def _add_seconds(self, t: Array, travelled: Array) -> None:
        _, rows = self.seconds.crossings(self.travel.first_t, t)
        for value in travelled[rows].tolist():
            if self._last_second is not None:
                speed = value - self._last_second  # the path of a 1 s interval
                self.intervals += 1
                self.moving_intervals += speed > EMERGENCE_SPEED
                self.fastest = max(self.fastest, speed)
            self._last_second = value

    def _count_smoothed(self, times: Array, path: Array, final: bool) -> int:
        """Count the rows whose speed over +-0.5 s (``metrics.smoothed_speed``) is known
        (at the end: all, their windows cut at the last row); keep what later rows need."""
        rows = np.arange(self._smooth_first, len(times))
        high = np.searchsorted(times, times[rows] + 0.5)
        if not final:
            rows, high = rows[high < len(times)], high[high < len(times)]
        high = np.minimum(high, len(times) - 1)
        low = np.searchsorted(times, times[rows] - 0.5)
        span = np.maximum(times[high] - times[low], 1e-12)
        counted = int(np.count_nonzero((path[high, 0] - path[low, 0]) / span > EMERGENCE_SPEED))
        if final:
            return counted
        self.rolling_rows += counted
        first_open = int(rows[-1]) + 1 if len(rows) else self._smooth_first
        keep = len(times)
        if first_open < len(times):
            keep = int(np.searchsorted(times, times[first_open] - 0.5))
        self._smooth.keep_from(times, path, keep)
        self._smooth_first = first_open - keep
        return counted

    def _add_windows(self, t: Array, xy: Array, travelled: Array) -> None:
        indices, rows = self.windows.crossings(self.travel.first_t, t)
        for index, row in zip(indices.tolist(), rows.tolist(), strict=True):
            if self._pending is not None:  # a later boundary exists: it counts for good
                self.ratios.append(self._pending[1])
                self._pending = None
            if self._window_start is not None:
                start_travelled, start_xy = self._window_start
                path = float(travelled[row]) - start_travelled
                if path >= 1e-6:
                    self._pending = (index, float(np.linalg.norm(xy[row] - start_xy) / path))
            self._window_start = (float(travelled[row]), xy[row].copy())

    def _straightness_ratios(self) -> list[float]:
        """Every 30 s window's ratio; the last counts if its end boundary is one that
        ``np.arange(t0, t_last, 30)`` holds (not a boundary at the very last row)."""
        ratios = list(self.ratios)
        if self._pending is not None:
            bounds = self.windows.count_below(self.travel.first_t, self.travel.last_t)
            if self._pending[0] < bounds:
                ratios.append(self._pending[1])
        return ratios

    def hop_height(self) -> float:
        """Highest height over its 5th percentile (the percentile to two HEIGHT_BINs)."""
        total = sum(self.heights.values())
        if not total:
            return 0.0
        rank = 0.05 * (total - 1)  # np.percentile's linear rank
        seen = 0
        for b in sorted(self.heights):
            seen += self.heights[b]
            if seen > rank:
                return self.z_max - (b + 0.5) * HEIGHT_BIN
        return 0.0

    def result(
        self, seconds: float, start_xy: Array, twin_speeds: list[Array] | None = None
    ) -> dict[str, Any]:
        """The metrics of every row so far (more rows may follow); emergence against the
        frozen twins' window speeds (None: no twin ran)."""
        rows = self.travel.rows
        rolling = self.rolling_rows
        if rows > 1:
            times, path = self._smooth.t, self._smooth.values
            rolling += self._count_smoothed(times, path, final=True)
        ratios = np.array(self._straightness_ratios())
        path = self.travel.travelled
        start = start_xy / self.diameter
        return {
            **self.rolling.result(twin_speeds).fields(),
            # the 2 s window speeds every 0.5 s, for judging against a frozen twin later
            "window_speeds_dps": np.round(self.rolling.speeds, 4).tolist(),
            "window_first_row_s": None if rows == 0 else self.rolling.first_t,
            "steady_speed": self.emergence.steady(),
            "mean_speed": path / seconds if seconds > 0 else 0.0,
            "path_length": path,
            "net_displacement": float(np.linalg.norm(self.travel.last_xy - start)) if rows else 0.0,
            "rolling_share": rolling / rows if rows > 1 else 0.0,
            "moving_share": self.moving_intervals / self.intervals if self.intervals else 0.0,
            "straightness": float(ratios.mean()) if len(ratios) else None,
            "straight_share": float(np.mean(ratios > 0.9)) if len(ratios) else 0.0,
            "curvy_share": float(np.mean(ratios < 0.5)) if len(ratios) else 0.0,
            "max_speed_1s": self.fastest,
            "hop_height": self.hop_height(),
        }


class Angle:
    """The unwrapped polar angle round a centre, carried from chunk to chunk."""

    def __init__(self, centre: tuple[float, float]) -> None:
        self.centre = np.asarray(centre)
        self.first = self.last = math.nan
        self.last_raw = math.nan

    def add(self, xy: Array) -> tuple[Array, Array]:
        """(radius, unwrapped angle) of each row."""
        offset = xy - self.centre
        raw = np.arctan2(offset[:, 1], offset[:, 0])
        if math.isnan(self.last):
            angle = np.unwrap(raw)
            self.first = float(angle[0])
        else:
            angle = np.unwrap(np.concatenate([[self.last_raw], raw]))[1:]
            angle += self.last - self.last_raw  # a whole number of turns
        self.last, self.last_raw = float(angle[-1]), float(raw[-1])
        return np.hypot(offset[:, 0], offset[:, 1]), angle


class LapRuns:
    """``metrics.longest_lap_run``'s two state machines (each way round), row by row."""

    def __init__(self) -> None:
        self.state: list[list[float]] | None = None  # per direction: start, peak
        self.best = 0.0

    def add(self, angle: Array) -> None:
        if self.state is None:
            self.state = [[angle[0], angle[0]], [-angle[0], -angle[0]]]
        for direction, sign in enumerate((1.0, -1.0)):
            start, peak = self.state[direction]
            best = self.best
            for value in (sign * angle).tolist():
                if value > peak:
                    peak = value
                elif peak - value > LAP_RUN_BACKTRACK:
                    best = max(best, peak - start)
                    start = peak = value
            self.best = best
            self.state[direction] = [start, peak]

    def turns(self) -> float:
        if self.state is None:
            return 0.0
        best = max([self.best] + [peak - start for start, peak in self.state])
        return float(best / (2 * np.pi))


class CorridorStream:
    """Net laps, the longest run of laps and wall contacts per minute in a corridor."""

    def __init__(self, centre: tuple[float, float], radius: float, width: float, sphere: float):
        self.angle = Angle(centre)
        self.runs = LapRuns()
        self.clearance = width / 2 - sphere - WALL_TOLERANCE  # as metrics.touching_a_wall
        self.corridor_radius = radius
        self.touching: bool | None = None
        self.entries = 0
        self.first_t = self.last_t = math.nan

    def add(self, t: Array, xy: Array) -> None:
        radius, angle = self.angle.add(xy)
        self.runs.add(angle)
        touching = np.abs(radius - self.corridor_radius) >= self.clearance
        before = np.concatenate([[False if self.touching is None else self.touching], touching])
        self.entries += int(np.count_nonzero(before[1:] & ~before[:-1]))
        self.touching = bool(touching[-1])
        if math.isnan(self.first_t):
            self.first_t = float(t[0])
        self.last_t = float(t[-1])

    def result(self) -> dict[str, float]:
        rows = not math.isnan(self.first_t)
        minutes = (self.last_t - self.first_t) / 60.0 if rows else 0.0
        return {
            "laps": (self.angle.last - self.angle.first) / (2 * np.pi) if rows else 0.0,
            "longest_lap_run": self.runs.turns(),
            "wall_contacts_per_minute": self.entries / minutes if minutes > 0 else 0.0,
        }


class BasinStream:
    """Circling share (``metrics.circling_share``), mean radius and height in the basin, and
    radius and height at the rows of a thinned series chosen in advance."""

    WINDOW = 10.0

    def __init__(self, centre: tuple[float, float], series_rows: Rows) -> None:
        self.angle = Angle(centre)
        self.open = Window(2)  # radius, angle of rows whose 10 s window has not ended
        self.starts = self.circling = 0
        self.rows = 0
        self.radius_sum = self.height_sum = 0.0
        self.series_rows = series_rows
        self.series: dict[str, list[float]] = {"t": [], "radius": [], "height": []}

    def add(self, t: Array, xy: Array, height: Array) -> None:
        radius, angle = self.angle.add(xy)
        self.radius_sum += float(radius.sum())
        self.height_sum += float(height.sum())
        lo, hi = np.searchsorted(self.series_rows, [self.rows, self.rows + len(t)])
        for row in (self.series_rows[lo:hi] - self.rows).tolist():
            self.series["t"].append(round(float(t[row]), 3))
            self.series["radius"].append(round(float(radius[row]), 3))
            self.series["height"].append(round(float(height[row]), 3))
        self.rows += len(t)
        times, polar = self.open.joined(t, np.column_stack([radius, angle]))
        ends = np.searchsorted(times, times + self.WINDOW)
        decided = int(np.count_nonzero(ends < len(times)))
        for start in range(decided):
            stop = ends[start] + 1
            r = polar[start:stop, 0]
            turned = abs(polar[stop - 1, 1] - polar[start, 1])
            steady = r.std() <= 0.2 * r.mean()
            self.circling += bool(turned >= np.pi / 2 and steady and r.mean() >= 1.0)
        self.starts += decided
        self.open.keep_from(times, polar, decided)

    def result(self) -> dict:
        return {
            "circling_share": self.circling / self.starts if self.starts else 0.0,
            "mean_radius": self.radius_sum / self.rows if self.rows else 0.0,
            "mean_height": self.height_sum / self.rows if self.rows else 0.0,
            "radius_over_time": self.series,
        }


class WellStream:
    """When the sphere reached a well other than the last one it was in (the hills)."""

    def __init__(self, wells: list[tuple[float, float]], well_radius: float) -> None:
        self.centres = np.asarray(wells)
        self.well_radius = well_radius
        self.current: int | None = None
        self.escape_times: list[float] = []

    def add(self, t: Array, xy: Array) -> None:
        distances = np.linalg.norm(xy[:, None, :] - self.centres[None, :, :], axis=2)
        nearest = np.argmin(distances, axis=1)
        inside = distances[np.arange(len(xy)), nearest] <= self.well_radius
        if self.current is None:
            self.current = int(nearest[0])
        for row in np.flatnonzero(inside).tolist():
            if nearest[row] != self.current:
                self.current = int(nearest[row])
                self.escape_times.append(round(float(t[row]), 2))

    def result(self) -> dict:
        return {"wells_escaped": len(self.escape_times), "well_escape_times_s": self.escape_times}
