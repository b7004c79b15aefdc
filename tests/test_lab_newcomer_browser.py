"""The lab as a newcomer meets it, in a real browser: each stumble of a first session.

A first start that says what it does, scenes that run their own experiment, a rule switch that
keeps the user's rates, an honest emergence line, no console errors around switches, notices
coloured by what they are, hints that leave a field once it is clicked, an upload verdict
without a success notice beside it, lengths in diameters and a readable matrix scale.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from letitroll.app.server import Lab
from letitroll.core.config import SessionConfig
from tests.lab_page import choose, control

if TYPE_CHECKING:
    from playwright.sync_api import Browser, Page

Wait = Callable[..., None]
ShowTab = Callable[["Page", str], None]


@pytest.fixture
def lab(start_lab: Callable[[SessionConfig], Lab]) -> Lab:
    """A fresh lab for each test, on seed 5 on the plane."""
    return start_lab(SessionConfig(seed=5))


@pytest.fixture
def console(page: Page) -> list[str]:
    """Every error the page's console logs, from the page's opening on."""
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    return errors


def status(page: Page) -> str:
    """The Status block's text as the page shows it."""
    return page.locator("p", has=page.locator("strong")).first.inner_text()


def test_a_first_start_says_what_it_does_until_the_first_step(
    browser: Browser, free_port: Callable[[], int], wait_for: Wait, tmp_path: Path
) -> None:
    """Until the first control step the Status block says the lab is starting (no 'achieved
    0.00x', no time), the charts have room for their titles, and then it runs."""
    gate = threading.Event()
    lab = Lab(SessionConfig(seed=2), port=free_port(), snapshots=tmp_path)
    lab.sim.submit(lambda session: gate.wait(120), "held start")  # the first step waits
    lab.start()
    page = browser.new_page(viewport={"width": 1200, "height": 800})
    try:
        page.goto(f"http://127.0.0.1:{lab.port}")
        starting = page.get_by_text("Starting", exact=True)
        starting.wait_for(timeout=150_000)
        text = starting.locator("xpath=..").inner_text()
        assert "the first control step is on its way" in text and "scene plane" in text
        assert "achieved" not in text and "t = " not in text
        titles = page.locator(".u-title")
        wait_for(lambda: titles.count() >= 6, timeout=30, what="the charts' titles")
        for title in titles.all():
            box = title.bounding_box()
            assert box is not None and box["width"] > 300, title.inner_text()
        gate.set()
        page.get_by_text("speed target").wait_for(timeout=150_000)
        running = page.get_by_text("speed target").inner_text()
        assert "Starting" not in running and "achieved 0.00x" not in running
    finally:
        gate.set()
        page.close()
        lab.stop()


def test_emergence_is_not_yet_until_it_happens_then_its_time(
    page: Page, lab: Lab, wait_for: Wait
) -> None:
    page.get_by_text("speed target").wait_for(timeout=150_000)
    if lab.sim.history.emergence.times[0] is None:  # what is known: too short, or not yet
        known = re.compile("too short to tell|not emerged yet|rolling emerged at")
        page.get_by_text(known).first.wait_for(timeout=50_000)
    lab.sim.set_speed(100.0)
    wait_for(lambda: lab.sim.history.emergence.times[0] is not None, 120, "rolling to emerge")
    lab.sim.set_speed(1.0)
    when = lab.sim.history.emergence.times[0]
    assert when is not None
    page.get_by_text(f"rolling emerged at t = {when:.1f} s").wait_for(timeout=50_000)
    assert "not emerged" not in status(page)


def test_scenes_run_their_experiment_and_switches_log_no_console_error(
    page: Page, lab: Lab, console: list[str], show_tab: ShowTab, wait_for: Wait
) -> None:
    """Corridor, basin, hills: each world's sensors and rule, none kept from the world
    before; the Status block says the scene's settings hold, and that they do not once the
    rule is changed; rule and sensor switches too; not one console error meanwhile."""
    expected = {"corridor": ("ir", "invertmotornstep"), "basin": ("axis", "homeokinetic"),
                "hills": ("axis", "homeokinetic")}  # fmt: skip
    for scene, (kind, rule) in expected.items():
        show_tab(page, "Simulation")
        choose(page, lab, "scene", scene)
        wait_for(lambda: lab.sim.frame.config.scene == scene, 30, scene)  # noqa: B023
        assert (lab.session.config.sensors.kind, lab.session.config.controller.rule) == (kind, rule)
        page.get_by_text(f"scene {scene} runs its experiment's settings").wait_for(timeout=50_000)
    assert lab.session.config.controller.eps_a == pytest.approx(0.02)  # the hills' own
    show_tab(page, "Controller")
    choose(page, lab, "rule", "sox")
    wait_for(lambda: lab.sim.frame.config.controller.rule == "sox", 30, "sox")
    changed = page.get_by_text("scene hills: changed from its experiment's settings")
    changed.wait_for(timeout=50_000)
    assert "controller.rule = sox" in changed.inner_text()
    assert "runs its experiment's settings" not in status(page)
    choose(page, lab, "sensors", "axis+ir")
    wait_for(lambda: lab.session.arrays.C.shape == (1, 3, 9), 30, "nine sensors")
    choose(page, lab, "rule", "dep")
    wait_for(lambda: lab.sim.frame.config.controller.rule == "dep", 30, "dep")
    choose(page, lab, "sensors", "axis")
    wait_for(lambda: lab.session.arrays.C.shape == (1, 3, 3), 30, "three sensors")
    choose(page, lab, "rule", "homeokinetic")
    wait_for(lambda: lab.plots.rule == "homeokinetic", 30, "the plots of the paper's rule")
    show_tab(page, "Simulation")
    choose(page, lab, "scene", "plane")
    wait_for(lambda: lab.sim.frame.config.scene == "plane", 30, "the plane")
    # Every change has been drawn: the charts carry points of the new world.
    wait_for(lambda: len(lab.plots.c_plot.data[0]) > 3, 30, "points in the new C chart")
    show_tab(page, "Plots")
    page.locator(".uplot").first.wait_for()
    assert console == [], console[:5]


def test_a_rule_switch_keeps_the_rate_the_user_set(
    page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait
) -> None:
    show_tab(page, "Controller")
    choose(page, lab, "rule", "homeokinetic")
    wait_for(lambda: lab.sim.frame.config.controller.rule == "homeokinetic", 30, "homeokinetic")
    box = control(page, lab, "eps_c")
    box.fill("0.05")
    box.press("Enter")
    wait_for(lambda: lab.session.config.controller.eps_c == pytest.approx(0.05), 10, "eps_C")
    choose(page, lab, "rule", "invertmotornstep")
    wait_for(lambda: lab.sim.frame.config.controller.rule == "invertmotornstep", 30, "switch")
    assert lab.session.config.controller.eps_c == pytest.approx(0.05)
    assert lab.session.config.controller.eps_a == pytest.approx(0.1)  # the user left it
    page.get_by_text("rule invertmotornstep: kept your eps_C = 0.05").first.wait_for()
    wait_for(lambda: float(control(page, lab, "eps_c").input_value()) == pytest.approx(0.05))


def test_push_shows_a_sign_and_news_is_not_red_like_a_refusal(
    page: Page, lab: Lab, show_tab: ShowTab
) -> None:
    show_tab(page, "Controller")
    control(page, lab, "push").click()
    pushed = page.locator(".mantine-Notification-root", has_text="pushed at t =").first
    pushed.wait_for(timeout=50_000)
    assert "blue" in (pushed.get_attribute("style") or "")
    box = control(page, lab, "eps_c")
    box.fill("7")  # beyond the rule's bound: refused
    box.press("Enter")
    refused = page.locator(".mantine-Notification-root", has_text="refused").first
    refused.wait_for(timeout=50_000)
    assert "red" in (refused.get_attribute("style") or "")


def test_a_hint_leaves_a_field_once_it_is_clicked(page: Page, lab: Lab, show_tab: ShowTab) -> None:
    show_tab(page, "Controller")
    field = control(page, lab, "noise")
    field.hover()
    hint = page.locator(".mantine-Tooltip-tooltip", has_text="noise")
    hint.first.wait_for(state="visible", timeout=50_000)
    field.get_by_role("slider").click()
    hint.first.wait_for(state="hidden", timeout=50_000)
    page.mouse.move(0, 0)


def test_a_corrupt_upload_gets_its_refusal_and_no_success_notice(
    page: Page, lab: Lab, show_tab: ShowTab, tmp_path: Path
) -> None:
    bad = tmp_path / "session.json.gz"
    bad.write_bytes(b"this is no gzip at all")
    show_tab(page, "Snapshots")
    page.locator("input[type=file]").set_input_files(str(bad))
    refusal = page.get_by_text("session.json.gz: named .gz but not gzip").first
    refusal.wait_for(timeout=75_000)
    assert not page.get_by_text("File uploaded successfully").first.is_visible()
    assert lab.session.config.scene == "plane"  # the session runs on


def test_lengths_are_in_diameters_and_a_small_matrix_states_its_scale(
    page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait
) -> None:
    show_tab(page, "Plots")
    scale_bar = page.locator("svg text")
    wait_for(lambda: scale_bar.count() > 0, 30, "the x-y path's scale bar")
    assert "diameter" in (scale_bar.first.text_content() or "")
    show_tab(page, "Controller")
    choose(page, lab, "rule", "dep")  # C_u starts near zero
    wait_for(lambda: lab.plots.rule == "dep", 30, "DEP's plots")
    show_tab(page, "C and A")
    tables = page.get_by_text("C_u of robot 0").first
    tables.wait_for(timeout=75_000)
    text = page.locator("table").last.locator("xpath=..").inner_text()
    assert "±0.00)" not in text


def test_the_robot_of_the_paper_s_era_is_one_choice_away(
    page: Page, lab: Lab, console: list[str], show_tab: ShowTab, wait_for: Wait
) -> None:
    """The Simulation tab's Robot picks the 2006 sphere (its servo runs the new world) and
    today's again, with no console error."""
    show_tab(page, "Simulation")
    choose(page, lab, "robot", "paper2006")
    wait_for(lambda: lab.sim.frame.config.robot_preset == "paper2006", 30, "the 2006 sphere")
    assert lab.session.config.robot.servo_kind == "pid2005"
    choose(page, lab, "robot", "lpzrobots")
    wait_for(lambda: lab.sim.frame.config.robot_preset == "lpzrobots", 30, "today's sphere")
    assert lab.session.config.robot == SessionConfig().robot
    assert not console, console
