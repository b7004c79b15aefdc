"""Trajectory rows recorded by the closed loop, kept as blocks and joined on demand."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass
class Trajectory:
    """Recorded rows, R the number of robots: time (T,), centre (T, R, 3), sensors (T, R, n),
    motors (T, R, m), |xi|, E (T, R), the response matrix C A (T, R, m, m), the shell's
    angular velocity in its own frame (T, R, 3, rad/s), each mass's height above the centre
    (T, R, 3) and the shell's contacts (T, R). The last three may be empty (shape (0,)) in
    rows made elsewhere (older snapshots, viewers' test rows)."""

    t: Array
    position: Array
    sensors: Array
    motors: Array
    xi_norm: Array
    error: Array
    response: Array
    body_rate: Array = field(default_factory=lambda: np.empty(0))
    mass_height: Array = field(default_factory=lambda: np.empty(0))
    shell_contacts: Array = field(default_factory=lambda: np.empty(0))

    @classmethod
    def empty(cls, rows: int, robots: int, n_sensors: int, n_motors: int) -> Trajectory:
        """Uninitialised room for ``rows`` rows, for the compiled loop to write into."""
        return cls(
            t=np.empty(rows),
            position=np.empty((rows, robots, 3)),
            sensors=np.empty((rows, robots, n_sensors)),
            motors=np.empty((rows, robots, n_motors)),
            xi_norm=np.empty((rows, robots)),
            error=np.empty((rows, robots)),
            response=np.empty((rows, robots, n_motors, n_motors)),
            body_rate=np.empty((rows, robots, 3)),
            mass_height=np.empty((rows, robots, 3)),
            shell_contacts=np.empty((rows, robots)),
        )

    def rows_from(self, first: int) -> Trajectory:
        """Views of the rows from ``first`` on (still C-contiguous, for the loop to fill)."""
        return Trajectory(*(getattr(self, f.name)[first:] for f in fields(self)))

    def select(self, rows: slice | NDArray[np.bool_] | NDArray[np.integer]) -> Trajectory:
        """Copies of the rows picked by a slice, a boolean mask or indices."""
        return Trajectory(*(getattr(self, f.name)[rows].copy() for f in fields(self)))


@dataclass
class TrajectoryRecorder:
    """Collects trajectory blocks; ``trajectory()`` joins them (sensor width may not change)."""

    blocks: list[Trajectory] = field(default_factory=list)

    def add(self, block: Trajectory) -> None:
        if len(block.t):
            self.blocks.append(block)

    def clear(self) -> None:
        self.blocks.clear()

    def trajectory(self) -> Trajectory:
        """All rows so far, joined (empty arrays when nothing was recorded)."""
        if not self.blocks:
            return Trajectory(*(np.empty((0,)) for _ in fields(Trajectory)))
        if len(self.blocks) > 1:
            self.blocks = [
                Trajectory(
                    *(
                        np.concatenate([getattr(b, name) for b in self.blocks])
                        for name in (f.name for f in fields(Trajectory))
                    )
                )
            ]
        return self.blocks[0]

    def row_count(self) -> int:
        """How many rows are kept now (without joining the blocks)."""
        return sum(len(block.t) for block in self.blocks)

    def rows_since(self, count: int) -> Trajectory:
        """The rows recorded after the first ``count`` kept ones (``row_count()`` taken
        earlier): what one call of a run recorded. Views, not copies, as ``trajectory()``."""
        return self.trajectory().rows_from(count)

    def forget_before(self, t: float) -> None:
        """Drop rows older than ``t`` (a long run keeps only what a snapshot needs)."""
        rows = self.trajectory()
        if len(rows.t) and rows.t[0] < t:  # rows are in time order: cut, do not mask
            self.blocks = [rows.select(slice(int(np.searchsorted(rows.t, t)), None))]

    def take(self) -> Trajectory:
        """The rows recorded since the last ``take`` (or clear), forgetting them: for live
        viewers that keep their own bounded history, so memory does not grow with run time."""
        rows = self.trajectory()
        self.blocks = []
        return rows
