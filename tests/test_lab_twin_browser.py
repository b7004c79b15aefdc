"""The default lab in a real browser shows the learner and its frozen twin, told apart in the
3D view (labels), the status (the twin's speed) and the speed plot (a second series)."""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import TYPE_CHECKING

import pytest

from letitroll.app.server import Lab
from letitroll.core.config import SessionConfig

if TYPE_CHECKING:
    from playwright.sync_api import Page

SPEED_SERIES = """() => Object.values(window.__viserTestpoints?.uplots || {})
    .map(u => u.chart.series.map(s => s.label))
    .filter(labels => labels.includes("frozen twin"))"""


@pytest.fixture
def lab(start_lab: Callable[[SessionConfig], Lab]) -> Lab:
    """The lab as `letitroll serve` starts it (a frozen twin by default), seed 3."""
    return start_lab(SessionConfig(seed=3))


def test_the_default_lab_shows_the_learner_and_its_labelled_frozen_twin(
    page: Page, lab: Lab, show_tab: Callable[[Page, str], None], wait_for: Callable[..., None]
) -> None:
    wait_for(lambda: lab.sim.frame.layout.twins == 1, what="the twin")
    # two spheres in the 3D scene, the second the twin's (drawn by the publish thread)
    wait_for(lambda: len(lab.scene.robots) == 2, what="two spheres drawn")
    status = page.get_by_text(re.compile(r"frozen twin \(grey.*rolling \d+\.\d\d diameters/s"))
    status.wait_for()
    labels = page.get_by_text("frozen twin", exact=True)  # the label over the grey sphere,
    wait_for(lambda: labels.count() >= 2, what="the twin's label")  # and the welcome's bold
    page.get_by_text("learner", exact=True).first.wait_for()
    wait_for(lambda: page.evaluate(SPEED_SERIES), what="the twin in the speed plot")

    show_tab(page, "Simulation")
    page.get_by_text("Frozen twin", exact=True).click()
    wait_for(lambda: lab.sim.frame.layout.twins == 0, what="the twin switched off")
    wait_for(lambda: len(lab.scene.robots) == 1, what="one sphere drawn")
    wait_for(lambda: status.count() == 0, what="a status without the twin")
    page.get_by_text("Frozen twin", exact=True).click()
    wait_for(lambda: lab.sim.frame.layout.twins == 1, what="the twin back")
    status.wait_for()
