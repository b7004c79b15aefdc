"""Pure functions of a trajectory: speeds, path length and the emergence of rolling."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Rows = NDArray[np.int64]  # row indices
Scalar = TypeVar("Scalar", bound=np.generic)

EMERGENCE_SPEED = 0.3  # diameters per second: slower than this is not rolling
# The earlier emergence time, kept for LpzRobots' stored 5 s window speeds (lpz_measured.py,
# which cannot be re-judged at 0.5 s) and the steady speed: the speed is
# measured over consecutive EMERGENCE_BIN-second windows from the run's start; the run's
# steady speed is their mean from STEADY_FROM on (from the second half in a shorter run);
# rolling has emerged at the start of the first EMERGENCE_SUSTAIN windows in a row that all
# reach EMERGENCE_FRACTION of it. The steady part starts late because the speed overshoots
# early (LpzRobots' sphere: 5-6 d/s at 10-20 s, then ~2). Looked for in the first
# EMERGENCE_HORIZON seconds only, so that a stream keeps a bounded list of speeds.
EMERGENCE_BIN = 5.0  # s
EMERGENCE_SUSTAIN = 2  # windows: 10 s
EMERGENCE_FRACTION = 0.5
STEADY_FROM = 60.0  # s
EMERGENCE_HORIZON = 3600.0  # s
EMERGENCE_MIN_WINDOWS = 2 * EMERGENCE_SUSTAIN  # fewer complete windows: no verdict yet


# Emergence against the frozen twin (the same run with learning frozen, ``frozen`` on the
# rule): rolling has emerged at the first time the sphere's speed over ROLL_WINDOW seconds
# (over the time since the start in the first ROLL_WINDOW: today's sphere leaves rest within
# half a second), read every EMERGENCE_STEP seconds and stamped at the window's middle,
# rises above the rolling threshold and stays
# above it for EMERGENCE_SUSTAIN_S, after at least one reading at or below it (a subcritical
# phase first). The threshold is the TWIN_PERCENTILE-th percentile of the frozen twins' own
# readings, and never below EMERGENCE_SPEED; with no twin it is EMERGENCE_SPEED and the
# verdict says so. The feedback has emerged at the first time the spectral radius of
# R = C A rises above FEEDBACK_CRITICAL and stays above it for EMERGENCE_SUSTAIN_S (every
# recorded row). The lag is rolling minus feedback. Nothing depends on the run's length.
EMERGENCE_STEP = 0.5  # s: the rolling time's resolution
ROLL_WINDOW = 2.0  # s: the moving window of the speed
EMERGENCE_SUSTAIN_S = 10.0  # s above the threshold, without a break
TWIN_PERCENTILE = 99.0
FEEDBACK_CRITICAL = 1.0  # spectral radius of C A: above 1 the loop amplifies
# the shortest run that can show emergence: a reading below, one above, then the sustain
EMERGENCE_MIN_RUN = 2 * EMERGENCE_STEP + EMERGENCE_SUSTAIN_S
WINDOW_STEPS = round(ROLL_WINDOW / EMERGENCE_STEP)


def grid_rows(t: Array, step: float = EMERGENCE_STEP) -> Rows:
    """The rows where time first reaches t0, t0 + step, ... (up to the last row), as
    ``metrics_stream.Boundaries`` finds them chunk by chunk."""
    if not len(t):
        return np.zeros(0, dtype=np.int64)
    delta = (t[0] + step) - t[0]
    index = np.arange(int((t[-1] - t[0]) // delta) + 2)
    index = index[t[0] + index * delta <= t[-1]]
    return np.searchsorted(t, t[0] + index * delta)


def window_times(first_t: float, count: int) -> Array:
    """The times of ``count`` window speeds of a run whose first row is at ``first_t``: the
    middles of the windows ending at each EMERGENCE_STEP after it."""
    delta = (first_t + EMERGENCE_STEP) - first_t
    ends = np.arange(1, count + 1)
    return first_t + (ends - np.minimum(ends, WINDOW_STEPS) / 2) * delta


def window_speeds(t: Array, xy: Array, diameter: float = 1.0) -> tuple[Array, Array]:
    """(times, speeds): the speed over ROLL_WINDOW seconds (diameters/s; over the time since
    t0 before that), read every EMERGENCE_STEP seconds from t0 + EMERGENCE_STEP on; each time
    is its window's middle."""
    if len(t) < 2:
        return np.zeros(0), np.zeros(0)
    travelled = np.concatenate([[0.0], np.cumsum(step_lengths(t, xy))]) / diameter
    rows = grid_rows(t)
    at = travelled[rows]
    ends = np.arange(1, len(rows))
    starts = np.maximum(ends - WINDOW_STEPS, 0)
    speeds = (at[ends] - at[starts]) / ((ends - starts) * EMERGENCE_STEP)
    return window_times(float(t[0]), len(speeds)), speeds


def sustained_rise(
    times: Array, values: Array, threshold: float, sustain: float = EMERGENCE_SUSTAIN_S
) -> tuple[float | None, float]:
    """(start, open): the first time ``values`` rise above ``threshold`` from at or below it
    and stay above for ``sustain`` seconds, or None; and how long the last stretch above,
    still running at the end without reaching ``sustain``, has lasted (0 if none)."""
    above = np.asarray(values) > threshold
    if not len(above):
        return None, 0.0
    rises = np.flatnonzero(above[1:] & ~above[:-1]) + 1  # a reading at or below comes first
    falls = np.flatnonzero(~above[1:] & above[:-1]) + 1
    for start in rises.tolist():
        later = falls[falls > start]
        last = int(later[0]) - 1 if len(later) else len(above) - 1  # its last reading above
        if times[last] - times[start] >= sustain - 1e-9:
            return float(times[start]), 0.0
        if not len(later):  # still above at the end, not for long enough yet
            return None, float(times[last] - times[start])
    return None, 0.0


def spectral_radius(response: Array) -> Array:
    """Largest eigenvalue modulus of each R = C A (T, m, m) -> (T,)."""
    if not len(response):
        return np.zeros(0)
    return np.abs(np.linalg.eigvals(response)).max(axis=-1)


def twin_threshold(twin_speeds: list[Array]) -> float:
    """The rolling threshold the frozen twins set: the TWIN_PERCENTILE-th percentile of their
    window speeds pooled (all seeds), never below EMERGENCE_SPEED."""
    pooled = np.concatenate([np.asarray(s, dtype=float) for s in twin_speeds] or [np.zeros(0)])
    if not len(pooled):
        return EMERGENCE_SPEED
    return max(EMERGENCE_SPEED, float(np.percentile(pooled, TWIN_PERCENTILE)))


@dataclass(frozen=True)
class Emergence:
    """What is known of emergence in one run (times in s from the run's start)."""

    rolling_s: float | None  # sustained rolling above the threshold began
    feedback_s: float | None  # the spectral radius of C A rose above 1 to stay
    threshold: float  # diameters/s the rolling is measured against
    twin: bool  # the threshold comes from frozen twins (else it is EMERGENCE_SPEED)
    twin_rolls: bool  # the frozen twins reach EMERGENCE_SPEED themselves
    duration_s: float  # the time the run covers
    rolling_for_s: float = 0.0  # the stretch above the threshold still running at the end
    started_rolling: bool = False  # above the threshold from the first reading on

    @property
    def lag_s(self) -> float | None:
        """Rolling minus feedback, when both emerged."""
        if self.rolling_s is None or self.feedback_s is None:
            return None
        return self.rolling_s - self.feedback_s

    @property
    def state(self) -> str:
        """emerged, twin rolls, rolling from the start, too short, or not yet."""
        if self.rolling_s is not None:
            return "emerged"
        if self.twin and self.twin_rolls:
            return "twin rolls"
        if self.started_rolling and self.duration_s >= EMERGENCE_MIN_RUN:
            return "rolling from the start"
        if self.duration_s < EMERGENCE_MIN_RUN:
            return "too short"
        return "not yet"

    def message(self) -> str:
        """One line a user reads: what is known, and what it is measured against."""
        against = (
            f"the frozen twin's {self.threshold:.2f} d/s"
            if self.twin
            else f"{self.threshold:.2f} d/s (no frozen twin ran)"
        )
        feedback = (
            f"feedback C A > 1 from t = {self.feedback_s:.1f} s"
            if self.feedback_s is not None
            else "feedback C A not above 1 to stay"
        )
        state = self.state
        if state == "emerged":
            assert self.rolling_s is not None
            lag = f", lag {self.lag_s:.1f} s" if self.lag_s is not None else ""
            return f"rolling emerged at t = {self.rolling_s:.1f} s above {against}; {feedback}{lag}"
        if state == "twin rolls":
            return (
                f"the frozen twin rolls too ({self.threshold:.2f} d/s): not emergence from "
                f"learning; {feedback}"
            )
        if state == "rolling from the start":
            return f"rolling from the start above {against}: no emergence to time; {feedback}"
        if state == "too short":
            return (
                f"too short to tell (needs at least {EMERGENCE_MIN_RUN:g} s, has "
                f"{self.duration_s:.1f} s)"
            )
        running = (
            f" (above it for {self.rolling_for_s:.1f} s of the {EMERGENCE_SUSTAIN_S:g} s needed)"
            if self.rolling_for_s > 0
            else ""
        )
        return f"rolling not emerged yet above {against}{running}; {feedback}"

    def fields(self) -> dict[str, Any]:
        """The summary's keys."""
        return {
            "emergence_time_s": self.rolling_s,
            "feedback_time_s": self.feedback_s,
            "emergence_lag_s": self.lag_s,
            "emergence_threshold_dps": self.threshold,
            "emergence_against": "frozen twin" if self.twin else "fixed",
            "emergence": self.message(),
        }


def judge_emergence(
    times: Array,
    speeds: Array,
    feedback_s: float | None,
    duration_s: float,
    twin_speeds: list[Array] | None = None,
) -> Emergence:
    """Emergence from a run's window speeds (``window_speeds``), its feedback time and the
    frozen twins' window speeds (None: no twin ran)."""
    threshold = twin_threshold(twin_speeds) if twin_speeds else EMERGENCE_SPEED
    twin_rolls = bool(twin_speeds) and threshold > EMERGENCE_SPEED
    rolling, running = sustained_rise(times, speeds, threshold)
    started = bool(len(speeds)) and bool(speeds[0] > threshold)
    return Emergence(
        rolling_s=rolling,
        feedback_s=feedback_s,
        threshold=threshold,
        twin=bool(twin_speeds),
        twin_rolls=twin_rolls,
        duration_s=duration_s,
        rolling_for_s=running,
        started_rolling=started,
    )


def emergence(
    t: Array,
    xy: Array,
    response: Array,
    diameter: float = 1.0,
    twin_speeds: list[Array] | None = None,
) -> Emergence:
    """Emergence in one run (rows t (T,), centres (T, 2), R = C A (T, m, m)) against the
    frozen twins' window speeds (``window_speeds`` of each twin; None: no twin ran)."""
    times, speeds = window_speeds(t, xy, diameter)
    kept = round(EMERGENCE_HORIZON / EMERGENCE_STEP)  # looked for in the first hour, as streams
    times, speeds = times[:kept], speeds[:kept]
    feedback, _ = sustained_rise(t, spectral_radius(response), FEEDBACK_CRITICAL)
    duration = float(t[-1] - t[0]) if len(t) else 0.0
    return judge_emergence(times, speeds, feedback, duration, twin_speeds)


def step_lengths(t: Array, xy: Array) -> Array:
    """Distance travelled in the x-y plane between consecutive rows (T-1,)."""
    return np.linalg.norm(np.diff(xy, axis=0), axis=1) if len(t) > 1 else np.zeros(0)


def path_length(t: Array, xy: Array) -> float:
    """Total distance rolled in the x-y plane."""
    return float(step_lengths(t, xy).sum())


def net_displacement(xy: Array, start: Array) -> float:
    """Straight-line distance from the start to where the sphere ended."""
    return float(np.linalg.norm(xy[-1] - start)) if len(xy) else 0.0


def steady_speed(speeds: Array) -> float | None:
    """The run's steady speed from its window speeds: their mean from STEADY_FROM on, or
    over the second half of a run shorter than twice that; None with too few windows."""
    count = len(speeds)
    if count < EMERGENCE_MIN_WINDOWS:
        return None
    first = min(round(STEADY_FROM / EMERGENCE_BIN), count // 2)
    return float(np.mean(speeds[first:]))


def emergence_from_speeds(
    speeds: Array, t0: float = 0.0, steady: float | None = None
) -> float | None:
    """When rolling emerged, given consecutive EMERGENCE_BIN-second window speeds from
    ``t0`` (diameters/s): the start of the first EMERGENCE_SUSTAIN windows in a row at
    EMERGENCE_FRACTION of the steady speed or faster; None if the run never rolls steadily
    (steady speed below EMERGENCE_SPEED) or never sustains it within EMERGENCE_HORIZON.
    ``steady`` given: the steady speed of a longer run whose first windows these are."""
    steady = steady_speed(speeds) if steady is None else steady
    if steady is None or steady < EMERGENCE_SPEED or len(speeds) < EMERGENCE_MIN_WINDOWS:
        return None
    fast = np.asarray(speeds) >= EMERGENCE_FRACTION * steady
    last_start = min(len(fast) - EMERGENCE_SUSTAIN, round(EMERGENCE_HORIZON / EMERGENCE_BIN) - 1)
    delta = (t0 + EMERGENCE_BIN) - t0  # numpy's arange step, as the window edges use
    for k in range(last_start + 1):
        if fast[k : k + EMERGENCE_SUSTAIN].all():
            return float(t0 + k * delta)
    return None


def emergence_time(t: Array, xy: Array, diameter: float = 1.0) -> float | None:
    """When rolling emerged in a run (see EMERGENCE_BIN above), or None."""
    if len(t) < 2:
        return None
    return emergence_from_speeds(interval_speeds(t, xy, EMERGENCE_BIN) / diameter, float(t[0]))


def run_steady_speed(t: Array, xy: Array, diameter: float = 1.0) -> float | None:
    """The steady speed the emergence time is measured against (diameters/s), or None."""
    if len(t) < 2:
        return None
    return steady_speed(interval_speeds(t, xy, EMERGENCE_BIN) / diameter)


def smoothed_speed(t: Array, xy: Array, window: float = 1.0) -> Array:
    """x-y speed per row (T,), averaged over ``window`` seconds centred on the row."""
    if len(t) < 2:
        return np.zeros(len(t))
    travelled = np.concatenate([[0.0], np.cumsum(step_lengths(t, xy))])
    low = np.searchsorted(t, t - window / 2)
    high = np.minimum(np.searchsorted(t, t + window / 2), len(t) - 1)
    span = np.maximum(t[high] - t[low], 1e-12)
    return (travelled[high] - travelled[low]) / span


def interval_speeds(t: Array, xy: Array, interval: float = 1.0) -> Array:
    """Path per consecutive ``interval`` seconds divided by it (diameters/s when d = 1)."""
    if len(t) < 2:
        return np.zeros(0)
    edges = np.searchsorted(t, np.arange(t[0], t[-1] + 1e-9, interval))
    travelled = np.concatenate([[0.0], np.cumsum(step_lengths(t, xy))])
    return np.diff(travelled[edges]) / interval


def moving_share(t: Array, xy: Array, speed: float = EMERGENCE_SPEED) -> float:
    """Share of consecutive 1 s intervals faster than ``speed`` (diameters/s, d = 1)."""
    speeds = interval_speeds(t, xy)
    return float(np.mean(speeds > speed)) if len(speeds) else 0.0


def hop_height(z: Array) -> float:
    """How far the centre rose above its usual height (5th percentile): a hop or a climb."""
    return float(z.max() - np.percentile(z, 5)) if len(z) else 0.0


def rolling_share(t: Array, xy: Array, speed: float = EMERGENCE_SPEED) -> float:
    """Share of the run spent rolling: 1 s mean speed above ``speed`` (diameters/s, d = 1)."""
    return float(np.mean(smoothed_speed(t, xy) > speed)) if len(t) > 1 else 0.0


def polar(xy: Array, centre: tuple[float, float]) -> tuple[Array, Array]:
    """Radius and unwrapped angle of each x-y point around ``centre``."""
    offset = xy - np.asarray(centre)
    return np.hypot(offset[:, 0], offset[:, 1]), np.unwrap(np.arctan2(offset[:, 1], offset[:, 0]))


def laps(xy: Array, centre: tuple[float, float]) -> float:
    """Net turns around ``centre`` (signed: counter-clockwise positive)."""
    if len(xy) < 2:
        return 0.0
    _, angle = polar(xy, centre)
    return float((angle[-1] - angle[0]) / (2 * np.pi))


LAP_RUN_BACKTRACK = 0.25  # rad: turning back this far ends a run (LpzRobots' analysis too)


def longest_lap_run(xy: Array, centre: tuple[float, float]) -> float:
    """The longest progress round ``centre`` in one direction, in turns: a run ends when the
    angle falls back more than LAP_RUN_BACKTRACK from its running extreme, and the next one
    starts there (about 2.5 diameters on the corridor's centre line)."""
    if len(xy) < 2:
        return 0.0
    _, angle = polar(xy, centre)
    best = 0.0
    for signed in (angle, -angle):
        start = peak = signed[0]
        for value in signed:
            if value > peak:
                peak = value
            elif peak - value > LAP_RUN_BACKTRACK:  # turned back: a new run starts here
                best = max(best, peak - start)
                start = peak = value
        best = max(best, peak - start)
    return float(best / (2 * np.pi))


def circling_share(
    t: Array,
    xy: Array,
    centre: tuple[float, float],
    window: float = 10.0,
    min_turn: float = np.pi / 2,
    max_spread: float = 0.2,
    min_radius: float = 1.0,
) -> float:
    """Share of ``window``-second stretches spent going round ``centre`` at a steady radius:
    the angle advances by at least ``min_turn`` one way, the radius stays within
    ``max_spread`` of its mean, and the mean radius is at least ``min_radius``."""
    if len(t) < 2:
        return 0.0
    radius, angle = polar(xy, centre)
    ends = np.searchsorted(t, t + window)
    starts = np.flatnonzero(ends < len(t))
    if not len(starts):
        return 0.0
    circling = 0
    for start in starts:
        stop = ends[start] + 1
        r = radius[start:stop]
        turned = abs(angle[stop - 1] - angle[start])
        steady = r.std() <= max_spread * r.mean()
        circling += turned >= min_turn and steady and r.mean() >= min_radius
    return circling / len(starts)


WALL_TOLERANCE = 0.05  # a gap to the wall under this (length) counts as touching it


def touching_a_wall(
    xy: Array,
    centre: tuple[float, float],
    corridor_radius: float,
    corridor_width: float,
    sphere_radius: float,
    tolerance: float = WALL_TOLERANCE,
) -> NDArray[np.bool_]:
    """Per row, whether the sphere touches a corridor wall (within ``tolerance``)."""
    radius, _ = polar(xy, centre)
    clearance = corridor_width / 2 - sphere_radius - tolerance
    return np.abs(radius - corridor_radius) >= clearance


def wall_contacts_per_minute(
    t: Array,
    xy: Array,
    centre: tuple[float, float],
    corridor_radius: float,
    corridor_width: float,
    sphere_radius: float,
    tolerance: float = WALL_TOLERANCE,
) -> float:
    """How often per minute the sphere comes to touch a corridor wall (entries into contact)."""
    if len(t) < 2 or t[-1] <= t[0]:
        return 0.0
    touching = touching_a_wall(
        xy, centre, corridor_radius, corridor_width, sphere_radius, tolerance
    )
    entries = int(np.count_nonzero(touching[1:] & ~touching[:-1]) + touching[0])
    return entries / ((t[-1] - t[0]) / 60.0)


def well_escape_rows(xy: Array, wells: list[tuple[float, float]], well_radius: float) -> Rows:
    """Rows at which the sphere reached a well other than the last one it was in (within
    ``well_radius`` of its centre); at the start it is in the nearest well."""
    if not len(xy) or not wells:
        return np.zeros(0, dtype=np.int64)
    centres = np.asarray(wells)
    distances = np.linalg.norm(xy[:, None, :] - centres[None, :, :], axis=2)
    nearest = np.argmin(distances, axis=1)
    inside = distances[np.arange(len(xy)), nearest] <= well_radius
    current = int(nearest[0])
    rows = []
    for row in np.flatnonzero(inside):
        if nearest[row] != current:
            current = int(nearest[row])
            rows.append(row)
    return np.array(rows, dtype=np.int64)


def wells_escaped(xy: Array, wells: list[tuple[float, float]], well_radius: float) -> int:
    """How many times the sphere left a well for another one."""
    return len(well_escape_rows(xy, wells, well_radius))


def thin(values: NDArray[Scalar], points: int) -> NDArray[Scalar]:
    """At most ``points`` evenly spaced rows of ``values`` (first and last kept)."""
    if len(values) <= points:
        return values
    return values[np.linspace(0, len(values) - 1, points).round().astype(int)]


def straightness(t: Array, xy: Array, window: float = 30.0, min_path: float = 1e-6) -> Array:
    """Net displacement over path length in consecutive ``window``-second stretches that
    moved at all (``min_path``): 1 is a straight line, near 0 a circle or a dither."""
    if len(t) < 2:
        return np.zeros(0)
    edges = np.searchsorted(t, np.arange(t[0], t[-1], window))
    ratios = []
    for start, stop in itertools.pairwise(edges):
        path = step_lengths(t[start : stop + 1], xy[start : stop + 1]).sum()
        if path >= min_path:
            ratios.append(np.linalg.norm(xy[stop] - xy[start]) / path)
    return np.array(ratios)


MODE_WINDOW = 5.0  # s: rolling modes are judged per window (metrics_shape): a few turns at 1-3 d/s

HOP_THRESHOLD = 0.05  # diameters above the resting height: off the floor, not a bump


def hops(z: Array, diameter: float = 1.0, threshold: float = HOP_THRESHOLD) -> Array:
    """Peak heights (diameters above the median height) of every excursion higher than
    ``threshold``: the jumps on a flat floor."""
    if not len(z):
        return np.zeros(0)
    lift = (z - np.median(z)) / diameter
    above = lift > threshold
    starts = np.flatnonzero(above & ~np.concatenate([[False], above[:-1]]))
    ends = np.flatnonzero(above & ~np.concatenate([above[1:], [False]]))
    return np.array([lift[a : b + 1].max() for a, b in zip(starts, ends, strict=True)])


def centrifugal_ratio(
    t: Array, xy: Array, z: Array, centre: tuple[float, float], window: float = 10.0
) -> float | None:
    """In the basin: over the 10 s stretches spent circling (``circling_share``'s test), the
    mean of v^2 / r over g times the floor's slope at r, the slope read off the run's own
    heights (z = a + b r^2 fitted). About 1 for a ball that circles passively on its speed
    (centrifugal force against the slope); well below 1 when something else holds it up
    there. None when the sphere never circled."""
    if len(t) < 2:
        return None
    radius, angle = polar(xy, centre)
    fit = np.polyfit(radius**2, z, 1)  # z = b r^2 + a
    ends = np.searchsorted(t, t + window)
    ratios = []
    step = max(1, int(np.searchsorted(t, t[0] + window)))  # non-overlapping stretches
    for start in range(0, len(t), step):
        stop = ends[start] + 1
        if stop > len(t):
            break
        r = radius[start:stop]
        turned = abs(angle[stop - 1] - angle[start])
        if not (turned >= np.pi / 2 and r.std() <= 0.2 * r.mean() and r.mean() >= 1.0):
            continue
        tangential = turned * r.mean() / (t[stop - 1] - t[start])
        slope = 2 * fit[0] * r.mean()
        if slope > 0:
            ratios.append(tangential**2 / r.mean() / (9.81 * slope))
    return float(np.mean(ratios)) if ratios else None
