"""What one open tab receives from the lab at 1x once the plots are full: bytes and updates
(websocket messages) per second and the longest wait between two updates, measured with a
browser-like viewer on 127.0.0.1."""

from __future__ import annotations

import time

from ..app.server import Lab
from .viewer_client import ReadingClient

FILL_SPEED = 100.0  # fast-forward until every plot window is full
PLOT_WINDOW_FILL_S = 200.0  # simulated seconds: more than the plots' three minutes


def measure_tab_traffic(lab: Lab, seconds: float = 5.0) -> dict[str, float]:
    """Fill the plots, then read what one viewer receives at 1x for ``seconds``."""
    lab.sim.set_playing(True)
    lab.sim.set_speed(FILL_SPEED)
    deadline = time.monotonic() + 120.0
    while lab.session.time < PLOT_WINDOW_FILL_S and time.monotonic() < deadline:
        time.sleep(0.1)
    lab.sim.set_speed(1.0)
    viewer = ReadingClient(lab.port)
    try:
        time.sleep(3.0)  # the initial scene and the first plots
        viewer.start_gaps()
        bytes0, messages0, began = viewer.bytes, viewer.messages, time.monotonic()
        time.sleep(seconds)
        elapsed = time.monotonic() - began
        received, messages = viewer.bytes - bytes0, viewer.messages - messages0
    finally:
        viewer.close()
    return {
        "tab_kilobytes_per_second_at_1x": round(received / elapsed / 1000.0, 1),
        "tab_updates_per_second_at_1x": round(messages / elapsed, 1),
        "tab_longest_gap_s": round(viewer.longest_gap, 2),
    }
