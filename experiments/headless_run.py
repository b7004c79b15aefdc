"""A headless run: advance a session, then write its trajectory and summary to a folder."""

from __future__ import annotations

import contextlib
import json
import signal
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from types import TracebackType
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from ..core.files import atomic_writer, write_atomically
from ..core.loop.native import format_rows
from ..core.loop.recorder import Trajectory
from ..core.session.session import Session
from .summary import RunSummary

if TYPE_CHECKING:  # the film is imported only to film
    from ..core.video import FollowCamera, VideoSettings, VideoWriter


def trajectory_header(n_sensors: int, n_motors: int) -> list[str]:
    """CSV columns: t,x,y,z first (the sphere centre), then sensors, motors and |xi|."""
    return (
        ["t", "x", "y", "z"]
        + [f"x{i}" for i in range(n_sensors)]
        + [f"y{k}" for k in range(n_motors)]
        + ["xi_norm"]
    )


def trajectory_table(trajectory: Trajectory, robot: int = 0) -> np.ndarray:
    """The CSV's columns for ``robot`` as one float array (T, columns)."""
    return np.column_stack(
        [
            trajectory.t,
            trajectory.position[:, robot],
            trajectory.sensors[:, robot],
            trajectory.motors[:, robot],
            trajectory.xi_norm[:, robot],
        ]
    )


CSV_DIGITS = 12  # significant digits: relative error 5e-12, far cheaper to write than repr


def write_rows(handle: IO[str], table: np.ndarray) -> None:
    """Rows as CSV text with CSV_DIGITS significant digits, in one write (snapshots, not the
    CSV, carry the exact state). Formatted in C, which lets the loop's thread run meanwhile."""
    if len(table):
        handle.write(format_rows(table, CSV_DIGITS))


class RowWriter:
    """Writes one chunk of rows at a time on a thread of its own, so that the C formatting
    (without Python's lock) overlaps the next chunk's steps; a failed write is raised at the
    next hand-over or at the end of the block. (A thread, not concurrent.futures, whose
    logging a run would import for this alone.)"""

    def __init__(self, handle: IO[str]) -> None:
        self.handle = handle
        self.thread: threading.Thread | None = None
        self.failure: BaseException | None = None

    def write(self, table: np.ndarray) -> None:
        """Hand ``table`` over once the last chunk is written: one in flight at most, so
        memory stays bounded."""
        self.wait()
        self.thread = threading.Thread(target=self._write, args=(table,), name="letitroll-csv")
        self.thread.start()

    def _write(self, table: np.ndarray) -> None:
        try:
            write_rows(self.handle, table)
        except BaseException as error:  # raised in the caller's thread by wait()
            self.failure = error

    def wait(self) -> None:
        """Wait for the chunk in hand; raise its failure, if it failed."""
        if self.thread is not None:
            self.thread.join()
            self.thread = None
        if self.failure is not None:
            failure, self.failure = self.failure, None
            raise failure

    def __enter__(self) -> RowWriter:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        if kind is None:
            self.wait()
        elif self.thread is not None:  # the block failed: finish the write, raise nothing more
            self.thread.join()


def write_trajectory_csv(path: Path, trajectory: Trajectory, robot: int = 0) -> None:
    """One row per recorded step for ``robot``, with a header; whole or not at all."""
    n, m = trajectory.sensors.shape[2], trajectory.motors.shape[2]
    with atomic_writer(path, "w", newline="") as handle:
        handle.write(",".join(trajectory_header(n, m)) + "\n")
        write_rows(handle, trajectory_table(trajectory, robot))


STREAM_SECONDS = 100.0  # simulated seconds per chunk streamed to disk
FILMED_CHUNK_SECONDS = 5.0  # filming is slower than real time: report progress more often


def run_experiment(
    session: Session,
    seconds: float,
    out: Path,
    progress: Callable[[float, float], None] | None = None,
    video: tuple[Path, VideoSettings] | None = None,
) -> dict[str, Any]:
    """Run ``seconds`` more of ``session`` headless, streaming trajectory.csv to disk as it
    goes (memory does not hold the rows; a writer thread formats one chunk while the next
    one runs, on another core), then write summary.json (of the rows this run
    recorded: a resumed session's earlier rows are not repeated).

    Both files appear whole or not at all. Ctrl-C is held back to the end of the chunk in
    hand: the rows so far are written, the summary says ``"interrupted": true`` with the
    seconds done, and KeyboardInterrupt is raised once the files are in place (the caller
    saves a snapshot to continue from).
    """
    from ..core.snapshot import RECENT_SECONDS

    started = session.time
    out.mkdir(parents=True, exist_ok=True)
    dt = session.config.control_dt
    total_steps = round(seconds / dt)
    chunk = STREAM_SECONDS if video is None else FILMED_CHUNK_SECONDS  # progress while filming
    frame = 1 if video is None else video[1].steps_per_frame(dt)  # whole frames per chunk
    chunk_steps = frame * max(1, round(chunk / dt / frame))
    n, m = session.n_sensors, session.arrays.n_motors
    summary = RunSummary(session, expected_rows=total_steps // session.record_every)
    last_row_t = started
    done = 0
    with (
        atomic_writer(out / "trajectory.csv", "w", newline="") as handle,
        deferred_interrupt() as interrupt,
        RowWriter(handle) as writer,
        film(session, video) as camera,
    ):
        handle.write(",".join(trajectory_header(n, m)) + "\n")
        while done < total_steps and not interrupt.requested:  # while the next one runs
            steps = min(chunk_steps, total_steps - done)
            if camera is None:
                session.advance(steps)  # the compiled loop releases the GIL
            else:
                camera.advance(steps)  # in frame-sized pieces, a frame after each
            done += steps
            rows = session.recorder.trajectory()  # in time order: the fresh ones are a tail
            first = np.searchsorted(rows.t, last_row_t + 1e-9, side="right")
            fresh = rows.select(slice(int(first), None))  # none in a stretch under a row
            summary.add(fresh)
            session.recorder.forget_before(session.time - RECENT_SECONDS)
            if progress is not None:
                progress(done * dt, total_steps * dt)
            if len(fresh.t):  # handed to the writer last, so it formats while the next
                last_row_t = float(fresh.t[-1])  # chunk runs (and not against our Python)
                writer.write(trajectory_table(fresh))
        writer.wait()  # the last chunk, written before the film and the file are closed
    interrupted = interrupt.requested
    ran = done * dt
    result = summary.result(ran)
    # emergence as the session's own watch has it: the whole run, a resumed one's from its start
    result |= session.emergence.result(0).fields()
    result["emergence"] = session.emergence.messages()[0]
    if session.emergence_time_s is not None:  # an older snapshot's time, kept
        result["emergence_time_s"] = session.emergence_time_s
    result["start_time_s"] = started
    result["interrupted"] = interrupted
    write_atomically(out / "summary.json", json.dumps(result, indent=2) + "\n")
    if interrupted:
        raise KeyboardInterrupt
    return result


class Filming:
    """A run being filmed: advances in pieces of one frame and films after each."""

    def __init__(self, session: Session, camera: FollowCamera, writer: VideoWriter, k: int):
        self.session, self.camera, self.writer, self.steps_per_frame = session, camera, writer, k

    def advance(self, steps: int) -> None:
        while steps > 0:
            piece = min(self.steps_per_frame, steps)
            self.session.advance(piece)
            steps -= piece
            self.writer.add(self.camera.frame(self.session.data))


@contextlib.contextmanager
def film(session: Session, video: tuple[Path, VideoSettings] | None) -> Iterator[Filming | None]:
    """Film ``session`` into ``video``'s file (None: no video); the MP4 is whole at the end."""
    if video is None:
        yield None
        return
    from ..core.video import filming

    path, settings = video
    k = settings.steps_per_frame(session.config.control_dt)
    fps = 1.0 / (k * session.config.control_dt)
    body, radius = int(session.world.body_ids[0]), session.config.robot.radius
    with filming(path, session.model, settings, fps, body, radius) as (camera, writer):
        yield Filming(session, camera, writer, k)


class Interrupt:
    """Whether Ctrl-C came while ``deferred_interrupt`` held it back."""

    requested = False


@contextlib.contextmanager
def deferred_interrupt() -> Iterator[Interrupt]:
    """Hold Ctrl-C (SIGINT) back until the block checks ``requested``, so a chunk of steps
    and its rows are never torn apart; outside the main thread it changes nothing."""
    interrupt = Interrupt()
    if threading.current_thread() is not threading.main_thread():
        yield interrupt
        return

    def note(signum: int, frame: object) -> None:
        interrupt.requested = True

    previous = signal.signal(signal.SIGINT, note)
    try:
        yield interrupt
    finally:
        signal.signal(signal.SIGINT, previous)
