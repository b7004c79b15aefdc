"""Read-only snapshots of a session for viewers: where everything is and how learning goes.

They are copies, so a viewer in another thread can hold them while the session runs on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

PUSH_SPEED = 2.0  # diameters per second added by one push


@dataclass(frozen=True)
class Poses:
    """Every robot's pose: sphere centres (R, 3), orientations wxyz (R, 4), masses (R, 3, 3)."""

    centre: Array
    wxyz: Array
    masses: Array  # world positions of the x, y and z mass of each robot
    qpos: Array | None = None  # the whole generalised position, for recording a video


@dataclass(frozen=True)
class Status:
    """The session at one moment: time, and per robot speed, |xi|, E, C, A and eigenvalues."""

    time: float
    step_count: int
    speed: Array  # (R,) rolling speed in the x-y plane, diameters per second
    xi_norm: Array  # (R,)
    error: Array  # (R,)
    C: Array  # (R, m, n)
    A: Array  # (R, n, m)
    eigenvalues: NDArray[np.complex128]  # (R, m) of each rule's loop matrix, largest first
    reinitialisations: NDArray[np.int64]  # (R,)
    rules: tuple[str, ...] = ()  # the learning rule each robot runs
    extra: Array | None = None  # (R, n, n) each rule's extra matrix, top-left (Session.status)
    # (R,) when rolling emerged (s; None: not yet), and the steady speed (diameters/s) it is
    # measured against; provisional in a run's first two minutes (core/loop/emergence.py)
    emergence_s: tuple[float | None, ...] = ()
    steady_speed: tuple[float | None, ...] = ()


def push_velocity(rng: np.random.Generator, diameter: float) -> Array:
    """A random horizontal kick: PUSH_SPEED diameters per second in a random direction."""
    angle = rng.uniform(0.0, 2.0 * np.pi)
    return PUSH_SPEED * diameter * np.array([np.cos(angle), np.sin(angle), 0.0])
