"""The lab in a real browser: Debian's chromium driven by Playwright against the real server.

Each test has a fresh lab and page of its own, so each passes alone and in any order. Without
chromium the tests skip, except in CI, where a missing browser fails them (see conftest.py).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import pytest

from letitroll.app.server import Lab
from letitroll.core.config import SessionConfig
from letitroll.core.controllers.homeokinetic import HomeokineticConfig
from tests.lab_page import choose, control

if TYPE_CHECKING:
    from playwright.sync_api import Page

    from letitroll.app.sim_thread import Frame

Wait = Callable[..., None]
ShowTab = Callable[["Page", str], None]


@pytest.fixture
def lab(start_lab: Callable[[SessionConfig], Lab]) -> Lab:
    """A fresh lab on seed 3 for each test of this module."""
    return start_lab(SessionConfig(seed=3))


def test_page_loads_with_panels_and_status(page: Page, lab: Lab) -> None:
    assert page.title() == "Viser"
    status = page.get_by_text("speed target")
    status.wait_for()
    assert "t =" in status.inner_text()
    assert page.get_by_role("tab", name="Plots").count() == 1


def test_canvas_draws_and_the_sphere_moves(
    page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait
) -> None:
    canvas = page.locator("canvas").first
    canvas.wait_for()
    show_tab(page, "Controller")
    control(page, lab, "push").click()  # a kick, so the sphere surely rolls visibly
    wait_for(lambda: len(canvas.screenshot()) > 10_000, what="a drawn scene, not a blank one")
    before = canvas.screenshot()
    wait_for(lambda: canvas.screenshot() != before, what="the view to change as it rolls")


def test_eps_c_slider_changes_the_controller(
    page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait
) -> None:
    show_tab(page, "Controller")
    track = control(page, lab, "eps_c_log10")
    box = track.bounding_box()
    assert box is not None
    # The slider spans log10 eps_C from -4 to 0: a quarter of the way is 1e-3.
    assert lab.session.config.controller.eps_c == HomeokineticConfig().eps_c
    track.click(position={"x": box["width"] * 0.25, "y": box["height"] / 2})
    thumb = track.get_by_role("slider")
    wait_for(lambda: float(thumb.get_attribute("aria-valuenow")) < -2.5, what="slider moved")
    shown = float(thumb.get_attribute("aria-valuenow"))
    assert shown == pytest.approx(-3.0, abs=0.2)
    wait_for(
        lambda: lab.session.config.controller.eps_c == pytest.approx(10**shown, rel=1e-6),
        what="eps_C on the server to follow the slider",
    )
    # The exact number box beside it follows (pulled back from the session's config).
    number = control(page, lab, "eps_c")
    wait_for(lambda: float(number.input_value()) == pytest.approx(10**shown, abs=1e-4), what="box")


def test_sensor_dropdown_switches_sensors(
    page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait
) -> None:
    show_tab(page, "Controller")
    choose(page, lab, "sensors", "axis+ir")
    wait_for(lambda: lab.session.config.sensors.kind == "axis+ir", what="sensor switch")
    wait_for(lambda: lab.session.arrays.C.shape == (1, 3, 9), what="controller reshaped")
    choose(page, lab, "sensors", "axis")
    wait_for(lambda: lab.session.arrays.C.shape == (1, 3, 3), what="back to axis sensors")


def test_rule_dropdown_switches_rule_and_shows_its_parameters(
    page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait
) -> None:
    show_tab(page, "Controller")
    choose(page, lab, "rule", "invertmotornstep (set a)")
    wait_for(lambda: lab.session.config.controller.rule == "invertmotornstep", what="rule switch")
    assert lab.session.config.controller.steps == 2  # set A
    wait_for(lambda: "steps" in lab.controls.inputs, what="the rule's own parameters")
    page.get_by_text("adapt_rate", exact=True).wait_for(timeout=50_000)
    assert "regularization" not in lab.controls.inputs
    wait_for(lambda: "(invertmotornstep)" in page.get_by_text("speed target").inner_text())
    started = lab.session.time
    wait_for(lambda: lab.session.time > started + 1.0, what="the new rule runs")
    assert lab.session.arrays.rule_state.shape[1] > 0
    control(page, lab, "eps_c").fill("0.02")
    control(page, lab, "eps_c").press("Enter")
    wait_for(lambda: lab.session.config.controller.eps_c == pytest.approx(0.02), what="eps_c")
    choose(page, lab, "rule", "homeokinetic")
    wait_for(lambda: lab.session.config.controller.rule == "homeokinetic", what="back")
    wait_for(lambda: "regularization" in lab.controls.inputs, what="lambda control back")


def test_plots_receive_data(page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait) -> None:
    show_tab(page, "Plots")
    charts = page.locator(".uplot")
    wait_for(lambda: charts.count() == 6, what="six uPlot charts")
    wait_for(lambda: len(lab.plots.c_plot.data[0]) > 3, what="points in the C plot")
    first = charts.first.screenshot()
    # The C plot is redrawn with new points (a loaded machine may take a few seconds).
    wait_for(lambda: charts.first.screenshot() != first, timeout=15.0, what="C plot redrawn")


def next_frames(lab: Lab, count: int, wait_for: Wait) -> list[Frame]:
    """The next ``count`` frames the simulation thread publishes: one a turn of its loop,
    paused or playing (playing, it publishes only after advancing). Some may be missed
    between two looks; the count is of frames seen."""
    frames = [lab.sim.frame]

    def seen_enough() -> bool:
        if lab.sim.frame is not frames[-1]:
            frames.append(lab.sim.frame)
        return len(frames) > count

    wait_for(seen_enough, what=f"{count} turns of the simulation thread")
    return frames[1:]


def test_pause_stops_simulated_time(
    page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait
) -> None:
    show_tab(page, "Simulation")
    page.get_by_role("button", name="Pause").click()
    wait_for(lambda: not lab.sim.frame.playing, what="paused")
    paused_at = lab.session.time
    # Ten turns of the simulation thread while paused (each would step if it were playing).
    assert {frame.status.time for frame in next_frames(lab, 10, wait_for)} == {paused_at}
    assert lab.session.time == paused_at
    page.get_by_text("(paused)").wait_for(timeout=25_000)
    page.get_by_role("button", name="Play").click()
    wait_for(lambda: lab.session.time > paused_at, what="running again")


def test_a_second_page_sees_the_same_session(
    page: Page, lab: Lab, open_lab: Callable[[Lab], Page], show_tab: ShowTab, wait_for: Wait
) -> None:
    other = open_lab(lab)
    try:
        show_tab(other, "Controller")
        show_tab(page, "Controller")
        box = control(other, lab, "eps_a")
        box.fill("0.02")
        box.press("Enter")
        wait_for(lambda: lab.session.config.controller.eps_a == pytest.approx(0.02), what="eps_A")
        # The first page shows the value set in the second one.
        mirror = control(page, lab, "eps_a")
        wait_for(lambda: float(mirror.input_value()) == pytest.approx(0.02), what="mirrored")
        # Both show the session's simulated time. Paused, so that each page's status, however
        # late it is refreshed, settles on the same time: running at 1x, two pages read one
        # after the other were 1.2 and 1.7 s apart on a loaded machine.
        lab.sim.set_playing(False)
        wait_for(lambda: not lab.sim.frame.playing, what="paused")
        paused_at = lab.session.time
        rounding = 0.5 * lab.session.config.control_dt + 1e-9  # paused, it shows one step

        def shown_time(p: Page) -> float:
            text = p.get_by_text("speed target").inner_text()
            return float(text.split("t =")[1].split("s")[0])

        wait_for(
            lambda: all(abs(shown_time(p) - paused_at) <= rounding for p in (page, other)),
            what=lambda: (
                f"both pages at t = {paused_at} s: {[shown_time(p) for p in (page, other)]}"
            ),
        )
    finally:
        other.close()


def test_a_failing_step_shows_its_message_and_reset_recovers(
    page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait
) -> None:
    show_tab(page, "Controller")
    regularization = control(page, lab, "regularization")
    regularization.fill("0")
    regularization.press("Enter")
    wait_for(lambda: lab.session.config.controller.regularization == 0.0, what="lambda = 0")
    choose(page, lab, "sensors", "axis+ir")
    # Nine sensors, three motors and lambda = 0: the session refuses to step.
    stopped = page.get_by_text("Stopped:", exact=True)
    stopped.wait_for(timeout=50_000)
    assert "regularization must be > 0" in stopped.locator("xpath=..").inner_text()
    assert not lab.sim.frame.playing
    regularization.fill("0.001")
    regularization.press("Enter")
    wait_for(lambda: lab.session.config.controller.regularization == 0.001, what="lambda back")
    show_tab(page, "Simulation")
    page.get_by_role("button", name="Reset (this seed)").click()
    wait_for(lambda: lab.sim.frame.playing and lab.sim.frame.error is None, what="running")
    wait_for(lambda: lab.session.time > 0.3, what="time going on")
    assert lab.session.arrays.C.shape == (1, 3, 9)  # the sensors chosen are kept
