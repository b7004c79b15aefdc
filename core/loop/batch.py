"""Many independent runs in one process, advanced together on all cores.

The compiled closed loop releases the GIL, so K sessions advanced by a thread pool run in
parallel with no per-step synchronisation: each thread carries its share of runs a chunk of
control steps at a time. Every run executes exactly the code a lone session does, so a
batched run is bit-identical to the same run done by itself.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from core.config import SessionConfig
from core.loop.recorder import Trajectory
from core.loop.session import CHUNK_STEPS, Session


class SessionBatch:
    """K sessions (any configs) stepped together; ``sessions[k]`` is run k."""

    def __init__(self, configs: Sequence[SessionConfig], threads: int | None = None) -> None:
        self.sessions = [Session(config) for config in configs]
        self.threads = max(1, min(threads or os.cpu_count() or 1, len(self.sessions)))
        self._pool = ThreadPoolExecutor(max_workers=self.threads)

    def __len__(self) -> int:
        return len(self.sessions)

    def _on_threads(self, act: Callable[[int, Session], object]) -> None:
        """``act(k, sessions[k])`` for every run, the runs split across the threads (run k
        on thread k mod threads), returning when all are done."""

        def share(first: int) -> None:
            for k in range(first, len(self.sessions), self.threads):
                act(k, self.sessions[k])

        for future in [self._pool.submit(share, first) for first in range(self.threads)]:
            future.result()

    def advance(self, steps: int) -> None:
        """Advance every run by ``steps`` control steps, the runs split across the threads."""
        self._on_threads(lambda k, session: session.advance(steps))

    def replay(self, targets: Sequence[np.ndarray]) -> None:
        """Physics alone for every run, ``targets[k]`` (T, R, 3) driving run k's servos
        (``Session.replay_targets``), the runs split across the threads as in ``advance``."""
        self._on_threads(lambda k, session: session.replay_targets(targets[k]))

    def run(self, seconds: float) -> list[Trajectory]:
        """Advance every run by ``seconds`` (in chunks, like ``Session.run``)."""
        total = round(seconds / self.sessions[0].config.control_dt)
        done = 0
        while done < total:
            chunk = min(CHUNK_STEPS, total - done)
            self.advance(chunk)
            done += chunk
        return [session.recorder.trajectory() for session in self.sessions]

    def close(self) -> None:
        self._pool.shutdown()

    def __enter__(self) -> SessionBatch:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
