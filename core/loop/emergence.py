"""When rolling emerged in a running session, per sphere, as the run's summary defines it
(``core.metrics.emergence_time``), kept up to date from the rows the session records in
memory that does not grow with the run. The Status carries it to viewers."""

from __future__ import annotations

from letitroll.core.loop.recorder import Trajectory
from letitroll.core.metrics import EMERGENCE_BIN, STEADY_FROM
from letitroll.core.metrics_stream import EmergenceStream, Travel


class EmergenceWatch:
    """Per sphere: the window speeds so far and the emergence time they give. Until the run
    has a steady speed to measure against (two minutes; see STEADY_FROM) the time is
    provisional; a value pinned (a resumed session's, from its snapshot) is kept."""

    def __init__(self, robots: int, diameter: float) -> None:
        self.diameter = diameter
        self.travel = [Travel() for _ in range(robots)]
        self.streams = [EmergenceStream() for _ in range(robots)]
        self.pinned: list[float | None] = [None] * robots

    def add(self, rows: Trajectory) -> None:
        """Take the rows a call recorded (in time order, after those taken before)."""
        if not len(rows.t):
            return
        for robot, (travel, stream) in enumerate(zip(self.travel, self.streams, strict=True)):
            travelled = travel.add(rows.t, rows.position[:, robot, :2] / self.diameter)
            stream.add(rows.t, travelled)

    def time(self, robot: int) -> float | None:
        """Sphere ``robot``'s emergence time (s), or None: not (yet) rolling steadily."""
        pinned = self.pinned[robot]
        return pinned if pinned is not None else self.streams[robot].time()

    def settled(self, robot: int) -> float | None:
        """The time once the run has its steady speed (2 x STEADY_FROM of windows), so that
        a snapshot keeps only a value that will not change; before that None."""
        stream = self.streams[robot]
        if self.pinned[robot] is not None:
            return self.pinned[robot]
        return stream.time() if stream.count * EMERGENCE_BIN >= 2 * STEADY_FROM else None

    def times(self) -> tuple[float | None, ...]:
        return tuple(self.time(r) for r in range(len(self.streams)))

    def steady_speeds(self) -> tuple[float | None, ...]:
        """Each sphere's steady speed so far (diameters/s), which emergence is measured by."""
        return tuple(stream.steady() for stream in self.streams)
