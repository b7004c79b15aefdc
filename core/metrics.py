"""Pure functions of a trajectory: speeds, path length and the emergence of rolling."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

EMERGENCE_SPEED = 0.3  # diameters per second, averaged over the window below
EMERGENCE_WINDOW = 10.0  # seconds


def step_lengths(t: Array, xy: Array) -> Array:
    """Distance travelled in the x-y plane between consecutive rows (T-1,)."""
    return np.linalg.norm(np.diff(xy, axis=0), axis=1) if len(t) > 1 else np.zeros(0)


def path_length(t: Array, xy: Array) -> float:
    """Total distance rolled in the x-y plane."""
    return float(step_lengths(t, xy).sum())


def net_displacement(xy: Array, start: Array) -> float:
    """Straight-line distance from the start to where the sphere ended."""
    return float(np.linalg.norm(xy[-1] - start)) if len(xy) else 0.0


def emergence_time(
    t: Array,
    xy: Array,
    speed: float = EMERGENCE_SPEED,
    window: float = EMERGENCE_WINDOW,
    diameter: float = 1.0,
) -> float | None:
    """First time after which the x-y speed, averaged over the next ``window`` s, exceeds
    ``speed`` diameters per second; None if it never does (windows must fit in the run)."""
    if len(t) < 2:
        return None
    travelled = np.concatenate([[0.0], np.cumsum(step_lengths(t, xy))]) / diameter
    window_end = np.searchsorted(t, t + window - 1e-9)  # first row at or after t + window
    valid = window_end < len(t)
    if not valid.any():
        return None
    starts = np.flatnonzero(valid)
    ends = window_end[valid]
    mean_speed = (travelled[ends] - travelled[starts]) / (t[ends] - t[starts])
    above = np.flatnonzero(mean_speed > speed)
    return float(t[starts[above[0]]]) if len(above) else None
