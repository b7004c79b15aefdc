"""Many independent runs in one process, advanced together on all cores.

The compiled closed loop releases the GIL, so K sessions advanced by a thread pool run in
parallel with no per-step synchronisation: each thread carries its share of runs a chunk of
control steps at a time. Every run executes exactly the code a lone session does, so a
batched run is bit-identical to the same run done by itself.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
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

    def _advance_share(self, share: Sequence[Session], steps: int) -> None:
        for session in share:
            session.advance(steps)

    def advance(self, steps: int) -> None:
        """Advance every run by ``steps`` control steps, the runs split across the threads."""
        shares = [self.sessions[k :: self.threads] for k in range(self.threads)]
        for future in [self._pool.submit(self._advance_share, s, steps) for s in shares]:
            future.result()

    def replay(self, targets: Sequence[np.ndarray]) -> None:
        """Physics alone for every run, ``targets[k]`` (T, R, 3) driving run k's servos
        (``Session.replay_targets``), the runs split across the threads as in ``advance``."""

        def replay_share(k: int) -> None:
            for index in range(k, len(self.sessions), self.threads):
                self.sessions[index].replay_targets(targets[index])

        for future in [self._pool.submit(replay_share, k) for k in range(self.threads)]:
            future.result()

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
