"""What one tab costs to serve: at 1x, with the plots full (more than their three minutes
run), a browser-like viewer receives at most 250 KB/s and its updates keep arriving, with one
sphere and with four IR spheres. How many a second a machine manages is the bench's number
(`letitroll bench --lab`), not a bar here: a loaded machine cannot give it."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from letitroll.app.server import Lab
from letitroll.core.config import SessionConfig
from letitroll.lab_tools.traffic import measure_tab_traffic

MAX_KILOBYTES_PER_SECOND = 250.0
# The publisher sends poses at about 30 Hz: a wait of two seconds between two updates is a
# stall, not a slow machine (it is 60 rounds).
LONGEST_GAP_S = 2.0


@pytest.mark.parametrize(("robots", "sensors"), [(1, "axis"), (4, "ir")])
def test_one_tab_receives_at_most_250_kb_a_second_at_1x(
    start_lab: Callable[[SessionConfig], Lab], robots: int, sensors: str
) -> None:
    config = SessionConfig(robots=robots)
    config.sensors.kind = sensors  # type: ignore[assignment]
    traffic = measure_tab_traffic(start_lab(config))
    assert traffic["tab_kilobytes_per_second_at_1x"] <= MAX_KILOBYTES_PER_SECOND, traffic
    assert traffic["tab_updates_per_second_at_1x"] > 0, traffic
    assert traffic["tab_longest_gap_s"] <= LONGEST_GAP_S, traffic
