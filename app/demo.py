"""Until the browser lab lands, ``letitroll serve`` runs the session headless in real time.

It prints a status line every second so a user sees rolling emerge; Ctrl-C stops it.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from core.config import SessionConfig
from core.session import Session


def serve_headless_demo(config: SessionConfig) -> int:
    """Run ``config`` at real time, one status line per simulated second, until Ctrl-C."""
    print(
        "letitroll serve: the browser lab is not built yet; running the session headless "
        "in real time instead (Ctrl-C stops).",
        file=sys.stderr,
    )
    session = Session(config)
    steps_per_second = round(1.0 / config.control_dt)
    started = time.perf_counter()
    last = session.positions()[0, :2].copy()
    try:
        while True:
            session.advance(steps_per_second)
            now = session.positions()[0, :2].copy()
            speed = float(np.linalg.norm(now - last)) / (2 * config.robot.radius)
            last = now
            eigen = np.abs(session.controllers[0].response_eigenvalues()).max()
            print(
                f"t={session.time:6.0f} s  x={now[0]:7.2f} y={now[1]:7.2f}  "
                f"speed={speed:4.2f} d/s  max|eig(CA)|={eigen:5.2f}",
                flush=True,
            )
            lag = session.time - (time.perf_counter() - started)
            if lag > 0:
                time.sleep(lag)
    except KeyboardInterrupt:
        print("letitroll serve: stopped", file=sys.stderr)
    return 0
