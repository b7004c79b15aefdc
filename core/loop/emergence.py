"""When rolling emerged in a running session, per sphere, as the run's summary defines it
(``core.metrics.emergence``: sustained rolling above the frozen twin's speed, the feedback
C A above 1), kept up to date from the rows the session records, in memory that does not
grow with the run. The Status carries it to viewers; a snapshot keeps all of it.

The frozen twin of a live session is any sphere of the same world whose rule is frozen
(``frozen`` in its config): every learning sphere is judged against the window speeds of the
frozen ones. A world without a frozen sphere is judged against EMERGENCE_SPEED, and its
message says that no frozen twin ran. A frozen sphere itself is judged like that too.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..metrics import Emergence
from ..metrics_stream import RiseStream, RollingStream, Travel
from .recorder import Trajectory


class EmergenceWatch:
    """Per sphere: its travel, window speeds and feedback, and what they say of emergence."""

    def __init__(self, robots: int, diameter: float) -> None:
        self.diameter = diameter
        self.travel = [Travel() for _ in range(robots)]
        self.streams = [RollingStream() for _ in range(robots)]
        self.frozen: tuple[bool, ...] = (False,) * robots  # which spheres are frozen twins
        self.pinned: list[float | None] = [None] * robots  # an old snapshot's time, kept

    def add(self, rows: Trajectory) -> None:
        """Take the rows a call recorded (in time order, after those taken before)."""
        if not len(rows.t):
            return
        for robot, (travel, stream) in enumerate(zip(self.travel, self.streams, strict=True)):
            travelled = travel.add(rows.t, rows.position[:, robot, :2] / self.diameter)
            stream.add(rows.t, travelled, rows.response[:, robot])

    def twin_speeds(self, robot: int) -> list[np.ndarray] | None:
        """The window speeds of the frozen spheres ``robot`` is judged against, or None."""
        if robot < len(self.frozen) and self.frozen[robot]:
            return None
        twins = [
            np.array(s.speeds) for r, s in enumerate(self.streams) if r < len(self.frozen) and
            self.frozen[r]
        ]  # fmt: skip
        return twins or None

    def result(self, robot: int) -> Emergence:
        """What is known of sphere ``robot``'s emergence now."""
        return self.streams[robot].result(self.twin_speeds(robot))

    def time(self, robot: int) -> float | None:
        """Sphere ``robot``'s emergence time (s), or None: not (yet) emerged."""
        pinned = self.pinned[robot]
        return pinned if pinned is not None else self.result(robot).rolling_s

    def times(self) -> tuple[float | None, ...]:
        return tuple(self.time(r) for r in range(len(self.streams)))

    def messages(self) -> tuple[str, ...]:
        """Each sphere's emergence line (a frozen sphere's says its learning is frozen)."""
        lines = []
        for robot in range(len(self.streams)):
            if self.pinned[robot] is not None:
                lines.append(f"rolling emerged at t = {self.pinned[robot]:.1f} s (as saved)")
                continue
            line = self.result(robot).message()
            lines.append(f"learning frozen: {line}" if self.frozen[robot] else line)
        return tuple(lines)

    def steady_speeds(self) -> tuple[float | None, ...]:
        """Each sphere's mean window speed over the last minute it has (diameters/s)."""
        speeds = []
        for stream in self.streams:
            last = stream.speeds[-120:]
            speeds.append(float(np.mean(last)) if last else None)
        return tuple(speeds)

    # ------------------------------------------------------------- snapshots
    def state(self) -> list[dict[str, Any]]:
        """Everything the watch holds, as plain data for a snapshot (NaN as None)."""
        return [
            {
                "travel": [
                    travel.rows,
                    _num(travel.first_t),
                    _num(travel.last_t),
                    *travel.last_xy.tolist(),
                    travel.travelled,
                ],
                "first_t": _num(stream.first_t),
                "last_t": _num(stream.last_t),
                "at_edges": list(stream.at_edges),
                "edge_count": stream.edge_count,
                "next_edge": stream.edges.next_index,
                "speeds": list(stream.speeds),
                "feedback": [
                    _num(stream.feedback.found),
                    _num(stream.feedback.start),
                    stream.feedback.was_above,
                    _num(stream.feedback.last_t),
                ],
            }
            for travel, stream in zip(self.travel, self.streams, strict=True)
        ]

    def restore(self, states: list[dict[str, Any]]) -> None:
        """Take back what ``state`` gave (a ValueError when it does not fit)."""
        if len(states) != len(self.streams):
            have = len(self.streams)
            raise ValueError(f"emergence of {len(states)} spheres, the world has {have}")
        try:
            for travel, stream, state in zip(self.travel, self.streams, states, strict=True):
                rows, first, last, x, y, travelled = state["travel"]
                travel.rows, travel.travelled = int(rows), float(travelled)
                travel.first_t, travel.last_t = _nan(first), _nan(last)
                travel.last_xy = np.array([float(x), float(y)])
                stream.first_t, stream.last_t = _nan(state["first_t"]), _nan(state["last_t"])
                stream.at_edges = [float(v) for v in state["at_edges"]]
                stream.edge_count = int(state["edge_count"])
                stream.edges.next_index = int(state["next_edge"])
                stream.speeds = [float(v) for v in state["speeds"]]
                found, start, was_above, feedback_last = state["feedback"]
                feedback = RiseStream(stream.feedback.threshold)
                feedback.found = None if found is None else float(found)
                feedback.start = None if start is None else float(start)
                feedback.was_above = None if was_above is None else bool(was_above)
                feedback.last_t = _nan(feedback_last)
                stream.feedback = feedback
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f"emergence state does not read: {error}") from None


def _num(value: float | None) -> float | None:
    return None if value is None or math.isnan(value) else float(value)


def _nan(value: float | None) -> float:
    return math.nan if value is None else float(value)
