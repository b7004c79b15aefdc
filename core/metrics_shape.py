"""Pure functions of a trajectory's shape: which body axis the sphere turns about, how
straight its path is at each length scale, how it turns, how smoothly it goes, and its jumps.

They read what the recorder keeps (``core.loop.recorder.Trajectory``): the centre, the
shell's angular velocity in its own frame (``body_rate``), each mass's height above the
centre (``mass_height``) and the shell's contacts (``shell_contacts``). Lengths are in sphere
diameters (the callers divide by the diameter), times in seconds.

**Rolling modes** (the paper's free space: rolling about one body axis with that axis's mass
steering, or all three masses shifting on an equal footing) are read from the rotation
itself, not from the motor signals: over a MODE_WINDOW the body-frame angular velocities w
give the matrix ``M = mean(w w^T)``; its leading eigenvector is the axis (in the body) the
sphere turns about, and its share of the trace says whether that axis was kept (a sphere
that tumbles has no one axis). A kept axis is a *one-axis* roll when it lies within
ONE_AXIS_DEGREES of a body axis, and involves two or three body axes otherwise (each body
axis whose component exceeds INVOLVED_COMPONENT); *three axes* (the diagonal of the body's
frame, every mass swinging alike) is the paper's equal footing.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import NDArray

from .metrics import EMERGENCE_SPEED, MODE_WINDOW, interval_speeds

Array = NDArray[np.float64]
Ints = NDArray[np.int64]

# --------------------------------------------------------------------------------------------
# Rolling modes from the body-frame angular velocity
# --------------------------------------------------------------------------------------------

ONE_AXIS_DEGREES = 25.0  # a rotation axis this close to a body axis is rolling about it
INVOLVED_COMPONENT = math.sin(math.radians(ONE_AXIS_DEGREES))  # a body axis takes part
KEPT_AXIS_SHARE = 0.8  # the leading eigenvalue's share of trace(M): the axis was kept
ONE_AXIS, TWO_AXES, THREE_AXES, WANDERING, STILL = 0, 1, 2, 3, 4  # the modes, as numbers
MODE_NAMES = {
    ONE_AXIS: "one axis",
    TWO_AXES: "two axes",
    THREE_AXES: "three axes (equal footing)",
    WANDERING: "axis not kept",
    STILL: "still",
}


def window_edges(t: Array, window: float) -> Ints:
    """Row indices of the edges of consecutive ``window``-second stretches from t[0]."""
    return np.searchsorted(t, np.arange(t[0], t[-1] + 1e-9, window)).astype(np.int64)


def rotation_axis(rates: Array) -> tuple[Array, float]:
    """The body axis a sphere turned about over rows of body-frame angular velocity (K, 3):
    (the unit leading eigenvector of mean(w w^T), sign made positive on its largest
    component; the share of the trace it carries, 0 for no rotation)."""
    finite = rates[np.isfinite(rates).all(axis=1)]
    if not len(finite):
        return np.zeros(3), 0.0
    moment = finite.T @ finite / len(finite)
    trace = float(np.trace(moment))
    if trace <= 0.0:
        return np.zeros(3), 0.0
    values, vectors = np.linalg.eigh(moment)
    axis = vectors[:, -1]
    axis = axis * np.sign(axis[np.argmax(np.abs(axis))])
    return axis, float(values[-1] / trace)


def classify_axis(axis: Array, kept: float) -> tuple[int, int]:
    """(mode, body axis index or -1) of one window's rotation axis and kept share."""
    if kept < KEPT_AXIS_SHARE:
        return WANDERING, -1
    components = np.abs(axis)
    largest = int(np.argmax(components))
    if components[largest] >= math.cos(math.radians(ONE_AXIS_DEGREES)):
        return ONE_AXIS, largest
    involved = int(np.count_nonzero(components > INVOLVED_COMPONENT))
    return (THREE_AXES if involved >= 3 else TWO_AXES), -1


def rolling_modes(
    t: Array, xy: Array, body_rate: Array, window: float = MODE_WINDOW
) -> tuple[Ints, Ints, Array]:
    """Per consecutive ``window``: (mode (W,), the body axis of a one-axis roll or -1 (W,),
    the rotation axis in the body (W, 3)); a window slower than EMERGENCE_SPEED is STILL."""
    if len(t) < 2 or body_rate.shape[:1] != t.shape:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 3))
    speeds = interval_speeds(t, xy, window)
    modes, axes, directions = [], [], []
    for k, (start, stop) in enumerate(itertools.pairwise(window_edges(t, window))):
        axis, kept = rotation_axis(body_rate[start : stop + 1])
        mode, index = classify_axis(axis, kept)
        if speeds[k] <= EMERGENCE_SPEED:
            mode, index = STILL, -1
        modes.append(mode)
        axes.append(index)
        directions.append(axis)
    return (
        np.array(modes, dtype=np.int64),
        np.array(axes, dtype=np.int64),
        np.array(directions).reshape(-1, 3),
    )


def mode_shares(t: Array, xy: Array, body_rate: Array) -> dict[str, float]:
    """Shares of the rolling windows in each mode, and how often the body axis of one-axis
    rolling changes between consecutive one-axis windows (per one-axis window)."""
    modes, axes, _ = rolling_modes(t, xy, body_rate)
    rolling = modes != STILL
    count = int(rolling.sum())

    def share(mode: int) -> float:
        return float(np.mean(modes[rolling] == mode)) if count else 0.0

    one = axes[modes == ONE_AXIS]
    switches = int(np.count_nonzero(np.diff(one) != 0)) if len(one) > 1 else 0
    return {
        "one_axis_share": share(ONE_AXIS),
        "two_axis_share": share(TWO_AXES),
        "three_axis_share": share(THREE_AXES),
        "wandering_share": share(WANDERING),
        "axis_switch_rate": switches / len(one) if len(one) else 0.0,
    }


def kept_axis_stretches(modes: Ints, axes: Ints, at_wall: NDArray[np.bool_]) -> list[int]:
    """Lengths (in windows) of the runs of consecutive windows at a wall, rolling about one
    body axis, the same axis as the window before."""
    runs, run, axis = [], 0, -2
    for k in range(len(modes)):
        kept = bool(at_wall[k]) and modes[k] == ONE_AXIS
        if kept and (run == 0 or axes[k] == axis):
            run, axis = run + 1, int(axes[k])
            continue
        if run:
            runs.append(run)
        run, axis = (1, int(axes[k])) if kept else (0, -2)
    if run:
        runs.append(run)
    return runs


def wall_balancing(t: Array, xy: Array, body_rate: Array, touching: NDArray[np.bool_]) -> Array:
    """Durations (s) of the stretches in which the sphere rolls along a wall about one kept
    body axis (Fig. 6): consecutive MODE_WINDOWs, each touching a wall (``touching``, per
    row) most of the time, rolling about one body axis, the same as the window before."""
    if len(t) < 2:
        return np.zeros(0)
    modes, axes, _ = rolling_modes(t, xy, body_rate)
    edges = window_edges(t, MODE_WINDOW)
    at_wall = np.array(
        [touching[a : b + 1].mean() > 0.5 for a, b in itertools.pairwise(edges)], dtype=bool
    )
    return np.array(kept_axis_stretches(modes, axes, at_wall), dtype=float) * MODE_WINDOW


# --------------------------------------------------------------------------------------------
# Straightness against scale, and turning (Fig. 2 and 4)
# --------------------------------------------------------------------------------------------

SCALES = (20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0)  # path lengths, diameters
STRAIGHT = 0.9  # net/path above this over a window: a straight passage
CURVY = 0.5  # below this: a curve (or a loop)
HEADING_STEP = 10.0  # diameters of path per heading change


def arc_resampled(xy: Array, spacing: float = 1.0) -> Array:
    """Points every ``spacing`` of path length along the x-y path (linear between rows)."""
    if len(xy) < 2:
        return xy.copy()
    travelled = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    if travelled[-1] < spacing:
        return xy[[0, -1]].copy()
    at = np.arange(0.0, travelled[-1] + 1e-12, spacing)
    return np.column_stack([np.interp(at, travelled, xy[:, c]) for c in range(2)])


def tortuosity(xy: Array, length: float, spacing: float = 1.0) -> Array:
    """Net displacement over path length in consecutive, non-overlapping windows of
    ``length`` of path (diameters): 1 along a line, sin(x)/x on a circle of radius
    length / 2x. Empty when the path is shorter than one window."""
    points = arc_resampled(xy, spacing)
    step = round(length / spacing)
    if step < 1 or len(points) <= step:
        return np.zeros(0)
    starts = np.arange(0, len(points) - step, step)
    return np.linalg.norm(points[starts + step] - points[starts], axis=1) / (step * spacing)


def tortuosity_by_scale(xy: Array, scales: tuple[float, ...] = SCALES) -> dict[float, Array]:
    """Every scale's window ratios (``tortuosity``); a scale longer than the path is empty."""
    return {scale: tortuosity(xy, scale) for scale in scales}


def heading_changes(xy: Array, step: float = HEADING_STEP) -> Array:
    """Signed heading changes (radians) between consecutive ``step``-diameter chords of the
    path, in (-pi, pi]."""
    points = arc_resampled(xy, step)
    if len(points) < 3:
        return np.zeros(0)
    chords = np.diff(points, axis=0)
    heading = np.arctan2(chords[:, 1], chords[:, 0])
    return np.angle(np.exp(1j * np.diff(heading)))


def heading_statistics(xy: Array, step: float = HEADING_STEP) -> dict[str, float]:
    """How the path turns, per ``step`` diameters: the median and 90th percentile of the
    absolute heading change (degrees), the net turning's share of the total (1: always the
    same way round, 0: turns cancel) and the total turning per 1,000 diameters (degrees)."""
    changes = heading_changes(xy, step)
    if not len(changes):
        return {}
    absolute = np.degrees(np.abs(changes))
    total = float(absolute.sum())
    return {
        "median_deg": float(np.median(absolute)),
        "p90_deg": float(np.percentile(absolute, 90)),
        "one_way_share": abs(float(np.degrees(changes.sum()))) / total if total else 0.0,
        "deg_per_1000": total / (len(changes) * step) * 1000.0,
    }


def path_shape(t: Array, xy: Array) -> dict[str, object]:
    """A run's path at every scale, for the report (``xy`` in diameters): each SCALES
    window's net/path ratios (rounded, keyed by the scale as text), the heading statistics
    and the speed variation."""
    return {
        "tortuosity": {
            f"{scale:g}": ratios.round(3).tolist()
            for scale, ratios in tortuosity_by_scale(xy).items()
        },
        "heading": heading_statistics(xy),
        "speed_variation": speed_variation(t, xy),
    }


# --------------------------------------------------------------------------------------------
# Smoothness in the corridor (Fig. 5)
# --------------------------------------------------------------------------------------------


def turns_travelled(xy: Array, centre: tuple[float, float]) -> float:
    """How far the sphere went round ``centre``, either way, in turns (the sum of |d angle|)."""
    if len(xy) < 2:
        return 0.0
    offset = xy - np.asarray(centre)
    angle = np.unwrap(np.arctan2(offset[:, 1], offset[:, 0]))
    return float(np.abs(np.diff(angle)).sum() / (2 * np.pi))


def contacts_per_lap(touching: NDArray[np.bool_], turns: float) -> float:
    """Times the sphere came to touch a wall per turn travelled (NaN when it never went
    round a quarter)."""
    entries = int(np.count_nonzero(touching[1:] & ~touching[:-1]) + bool(touching[:1].any()))
    return entries / turns if turns >= 0.25 else math.nan


def speed_variation(t: Array, xy: Array, interval: float = 1.0) -> float:
    """The coefficient of variation (std over mean) of the 1 s speeds while rolling (those
    above EMERGENCE_SPEED): 0 for an even pace; NaN with fewer than two rolling seconds."""
    speeds = interval_speeds(t, xy, interval)
    rolling = speeds[speeds > EMERGENCE_SPEED]
    return float(rolling.std() / rolling.mean()) if len(rolling) > 1 else math.nan


# --------------------------------------------------------------------------------------------
# Jumps: the masses' synchronous vertical motion, then the shell off the floor
# --------------------------------------------------------------------------------------------

JUMP_LEAD = 0.5  # s before take-off in which the masses' vertical motion is read
SYNCHRONY = 0.8  # |sum of the masses' height changes| over the sum of |changes|: together
JUMP_SHIFT = 0.25  # the masses' mean height change, in travels, that counts as a shift
# the centre's rise above its resting height while off the floor (diameters): at 5 d/s the
# shell skims off the floor for a few rows 40 times a minute, about 0.03 d high
JUMP_LIFT = 0.05


def airborne_stretches(contacts: Array) -> list[tuple[int, int]]:
    """(first, last) rows of each stretch in which the shell touched nothing."""
    off = np.asarray(contacts) == 0
    starts = np.flatnonzero(off & ~np.concatenate([[False], off[:-1]]))
    ends = np.flatnonzero(off & ~np.concatenate([off[1:], [False]]))
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def jumps(
    t: Array, z: Array, mass_height: Array, contacts: Array, travel: float, diameter: float = 1.0
) -> dict[str, object]:
    """The jumps of a run: stretches with the shell off the floor (``contacts`` 0) that follow,
    within JUMP_LEAD, a synchronous vertical shift of the masses (all moving the same way,
    SYNCHRONY, by at least JUMP_SHIFT travels on average) and lift the centre JUMP_LIFT or
    more above its median height while touching. Returns the count of airborne stretches,
    the count of jumps, and each jump's peak height above that median (diameters)."""
    finite = np.isfinite(contacts)
    if len(t) < 2 or not finite.all():
        return {"airborne_count": 0, "jump_count": 0, "jump_heights": []}
    resting = float(np.median(z[contacts > 0])) if np.any(contacts > 0) else float(np.min(z))
    heights = []
    stretches = airborne_stretches(contacts)
    for first, last in stretches:
        lead = int(np.searchsorted(t, t[first] - JUMP_LEAD))
        if lead >= first:
            continue
        change = mass_height[first] - mass_height[lead]
        total = float(np.abs(change).sum())
        together = abs(float(change.sum())) / total if total > 0 else 0.0
        lift = float(z[first : last + 1].max() - resting) / diameter
        shifted = abs(float(change.mean())) >= JUMP_SHIFT * travel
        if together >= SYNCHRONY and shifted and lift >= JUMP_LIFT:
            heights.append(lift)
    return {
        "airborne_count": len(stretches),
        "jump_count": len(heights),
        "jump_heights": [round(h, 3) for h in heights],
    }
