"""What one tab costs to serve: at 1x, with the plots full (more than their three minutes
run), a browser-like viewer receives at most 250 KB/s and still at least 10 updates a second,
with one sphere and with four IR spheres."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from letitroll.app.server import Lab
from letitroll.core.config import SessionConfig
from letitroll.lab_tools.traffic import measure_tab_traffic

MAX_KILOBYTES_PER_SECOND = 250.0


@pytest.mark.parametrize(("robots", "sensors"), [(1, "axis"), (4, "ir")])
def test_one_tab_receives_at_most_250_kb_a_second_at_1x(
    start_lab: Callable[[SessionConfig], Lab], robots: int, sensors: str
) -> None:
    config = SessionConfig(robots=robots)
    config.sensors.kind = sensors  # type: ignore[assignment]
    traffic = measure_tab_traffic(start_lab(config))
    assert traffic["tab_kilobytes_per_second_at_1x"] <= MAX_KILOBYTES_PER_SECOND, traffic
    assert traffic["tab_updates_per_second_at_1x"] >= 10.0, traffic
