"""The lab's controls as a browser test finds and uses them: one place for what the browser
tests share (viser names each control's DOM element by its handle's uuid)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import viser

if TYPE_CHECKING:  # playwright is needed only where a browser runs
    from playwright.sync_api import Browser, Locator, Page

    from letitroll.app.server import Lab


def control(page: Page, lab: Lab, name: str) -> Locator:
    """The DOM element viser made for the lab control ``name`` (its id is the handle uuid)."""
    handle = lab.controls.inputs[name]
    uuid = handle._impl.uuid
    if isinstance(handle, viser.GuiTextHandle):  # a number box: its label names the input
        return page.locator(f"xpath=//label[@for='{uuid}']/ancestor::div"
                            "[contains(@class, 'mantine-Flex-root')][1]//input")  # fmt: skip
    return page.locator(f"[id='{uuid}']")


def choose(page: Page, lab: Lab, name: str, option: str) -> None:
    """Pick ``option`` in the dropdown ``name``, as a person does."""
    control(page, lab, name).click()
    page.get_by_role("option", name=option, exact=True).click()


def commands_applied(lab: Lab, wait_for: Callable[..., None]) -> None:
    """Wait until the simulation thread has applied every command queued so far: its queue
    is empty and it has published a frame since (it publishes after applying commands, and
    once a turn while paused)."""
    wait_for(lambda: not lab.sim.pending, what="the queued commands to be taken")
    frame = lab.sim.frame
    wait_for(lambda: lab.sim.frame is not frame, what="a frame after them")


def record_film_and_replay(
    page: Page, lab: Lab, folder: Path, wait_for: Callable[..., None]
) -> tuple[Path, Path]:
    """Record three seconds from the View tab and stop, as a person does: the MP4 that then
    downloads and the replay page that "Save replay" gives, saved in ``folder`` (the lab's
    renderer done)."""
    page.get_by_role("tab", name="View").first.click()
    page.get_by_role("button", name="Record").click()
    wait_for(lambda: lab.recorder.recording, what="recording")
    wait_for(lambda: lab.recorder.seconds >= 3.0, what="three seconds recorded")
    film_path, replay_path = folder / "recording.mp4", folder / "replay.html"
    with page.expect_download(timeout=600_000) as film:
        page.get_by_role("button", name="Stop recording", exact=False).click()
    film.value.save_as(film_path)
    with page.expect_download(timeout=150_000) as replay:
        page.get_by_role("button", name="Save replay").click()
    replay.value.save_as(replay_path)
    wait_for(lambda: not lab.recorder.rendering, what="the renderer done")
    return film_path, replay_path


def open_replay(browser: Browser, path: Path) -> Page:
    """The replay page ``path`` opened from the file alone (no server), once its canvas and
    its time slider are there."""
    player = browser.new_page(viewport={"width": 1000, "height": 700})
    player.set_default_timeout(150_000)  # a busy machine: see conftest's PATIENCE
    player.goto(path.as_uri())
    player.locator("canvas").first.wait_for()
    player.locator(".mantine-Slider-root").first.wait_for()
    return player
