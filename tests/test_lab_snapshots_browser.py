"""Snapshots through the lab in a real browser: download, upload, exact continuation."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from letitroll.app.server import Lab
from letitroll.core.config import SessionConfig
from letitroll.core.session.session import Session
from letitroll.core.snapshot import list_snapshots, parse_snapshot
from tests.lab_page import commands_applied

if TYPE_CHECKING:
    from playwright.sync_api import Page

Wait = Callable[..., None]
ShowTab = Callable[["Page", str], None]


@pytest.fixture
def lab(start_lab: Callable[[SessionConfig], Lab]) -> Lab:
    """The lab on seed 7, its snapshot folder a temporary one."""
    return start_lab(SessionConfig(seed=7))


@pytest.fixture
def pause(page: Page, lab: Lab, show_tab: ShowTab, wait_for: Wait) -> Callable[[], None]:
    """A function pausing the lab from the page and waiting until nothing is pending."""

    def pause() -> None:
        show_tab(page, "Simulation")
        if lab.sim.frame.playing:
            page.get_by_role("button", name="Pause").click()
        wait_for(lambda: not lab.sim.frame.playing and not lab.sim.pending, what="paused")

    return pause


@pytest.fixture
def advance_on_server(lab: Lab, wait_for: Wait) -> Callable[[int], None]:
    """A function stepping the lab's session ``steps`` control steps, behind the page's back
    (its frozen twin too: the two keep one time)."""

    def advance_on_server(steps: int) -> None:
        advance = lambda session: session.advance(steps)  # noqa: E731
        lab.sim.submit(advance, "test advance", advance)
        commands_applied(lab, wait_for)

    return advance_on_server


@pytest.fixture
def upload(page: Page, show_tab: ShowTab) -> Callable[[Path], None]:
    """A function uploading ``path`` through the Snapshots tab's file input."""

    def upload(path: Path) -> None:
        show_tab(page, "Snapshots")
        page.locator("input[type=file]").set_input_files(str(path))

    return upload


def test_save_download_upload_and_continue_to_the_bit(
    page: Page,
    lab: Lab,
    tmp_path: Path,
    show_tab: ShowTab,
    wait_for: Wait,
    pause: Callable[[], None],
    advance_on_server: Callable[[int], None],
    upload: Callable[[Path], None],
) -> None:
    wait_for(lambda: lab.session.time > 4.0, timeout=30, what="some simulated time")
    pause()
    show_tab(page, "Snapshots")
    with page.expect_download(timeout=100_000) as download:
        page.get_by_role("button", name="Save snapshot").click()
    saved = tmp_path / download.value.suggested_filename
    download.value.save_as(saved)
    assert saved.name.endswith(".json.gz") and "plane" in saved.name
    snapshot = parse_snapshot(saved.read_bytes())
    saved_time = snapshot.step_count * snapshot.config.control_dt
    assert saved_time == pytest.approx(lab.session.time)
    assert snapshot.viewer is not None and snapshot.viewer.series["rows"].t

    reference = Session.from_snapshot(snapshot)
    reference.advance(400)

    advance_on_server(250)  # the lab moves on, away from the saved moment
    assert lab.session.time > saved_time
    upload(saved)
    wait_for(lambda: abs(lab.session.time - saved_time) < 1e-9, what="the upload to load")
    page.get_by_text("loaded", exact=False).first.wait_for(timeout=50_000)
    resumed = len(lab.sim.history.plot_data().row_t)  # plots resume where they were
    assert resumed >= len(snapshot.viewer.series["rows"].t) > 5

    advance_on_server(400)
    assert np.array_equal(lab.session.data.qpos, reference.data.qpos)
    assert np.array_equal(lab.session.arrays.C, reference.arrays.C)


def test_a_bad_upload_gives_a_message_and_changes_nothing(
    page: Page, lab: Lab, tmp_path: Path, pause: Callable[[], None], upload: Callable[[Path], None]
) -> None:
    pause()
    before = lab.session.time
    session = lab.session
    junk = tmp_path / "junk.json"
    junk.write_text('{"format_version": 1, "config": {"seed": -3}}')
    upload(junk)
    page.get_by_text("junk.json:", exact=False).first.wait_for(timeout=50_000)
    assert lab.session is session and lab.session.time == before


def test_save_to_the_folder_and_load_from_the_list(
    page: Page,
    lab: Lab,
    show_tab: ShowTab,
    wait_for: Wait,
    pause: Callable[[], None],
    advance_on_server: Callable[[int], None],
) -> None:
    pause()
    show_tab(page, "Snapshots")
    page.get_by_role("button", name="Save to folder").click()
    wait_for(lambda: list_snapshots(lab.snapshots.folder), what="a file in the folder")
    name = list_snapshots(lab.snapshots.folder)[0]
    saved_time = lab.session.time
    advance_on_server(100)
    wait_for(lambda: lab.snapshots.saved.value == name, what="the list to show the file")
    page.get_by_role("button", name="Load selected").click()
    wait_for(lambda: abs(lab.session.time - saved_time) < 1e-9, what="loading from the folder")


PLOT_ENDS = """() => Object.values(window.__viserTestpoints?.uplots || {})
    .map(u => [u.chart.scales.x.min, u.chart.scales.x.max])"""


def plots_end_at(page: Page, t: float, within: float = 1.5) -> bool:
    """Whether every chart on ``page`` shows a time range that ends at ``t`` (the plots keep
    a point every 0.6 s, and one update may be on its way)."""
    ranges = page.evaluate(PLOT_ENDS)
    return len(ranges) >= 6 and all(
        low is not None and high is not None and abs(high - t) <= within and low < high
        for low, high in ranges
    )


def test_the_plots_end_at_the_session_s_time_after_a_reset_an_upload_and_in_a_new_tab(
    page: Page,
    lab: Lab,
    tmp_path: Path,
    show_tab: ShowTab,
    open_lab: Callable[[Lab], Page],
    wait_for: Wait,
    pause: Callable[[], None],
    upload: Callable[[Path], None],
) -> None:
    """After a Reset with a new seed, a snapshot uploaded after it, and in a tab opened while
    recording, the plots' time axis ends at the session's time (they once covered 0 to 18 s
    with the status at 69.9 s, then 80 % of the loaded history, and 18.2 to 19 s in a tab
    opened during Record at 297.9 s)."""
    from letitroll.core.snapshot import write_snapshot

    show_tab(page, "Simulation")
    if not lab.sim.frame.playing:
        page.get_by_role("button", name="Play").click()
    lab.sim.set_speed(10.0)
    wait_for(lambda: lab.session.time > 30.0, 30, "30 s of simulated time")
    saved: list = []
    lab.sim.save_snapshot(saved.append)
    wait_for(lambda: bool(saved), what="a snapshot")
    path = tmp_path / "later.json.gz"
    write_snapshot(saved[0], path)
    seed = lab.sim.frame.config.seed
    page.get_by_role("button", name="Reset (new seed)").click()
    wait_for(lambda: lab.sim.frame.config.seed != seed, what="the reset with a new seed")
    wait_for(lambda: 8.0 < lab.session.time < 29.0, what="a few seconds after the reset")
    lab.sim.set_speed(1.0)
    wait_for(lambda: plots_end_at(page, lab.sim.frame.status.time), 20, "plots after the reset")
    upload(path)
    wait_for(lambda: lab.session.time > 29.0, what="the upload to load")
    pause()
    wait_for(lambda: plots_end_at(page, lab.sim.frame.status.time), 20, "plots after the upload")

    show_tab(page, "Simulation")
    page.get_by_role("button", name="Play").click()

    lab.sim.set_speed(10.0)
    show_tab(page, "View")
    page.get_by_role("button", name="Record").click()
    wait_for(lambda: lab.recorder.recording, what="recording")
    later = lab.session.time + 20.0
    wait_for(lambda: lab.session.time > later, 30, "20 s recorded")
    lab.sim.set_speed(1.0)
    second = open_lab(lab)
    try:
        wait_for(lambda: plots_end_at(second, lab.sim.frame.status.time), 20, "the new tab")
        wait_for(lambda: plots_end_at(page, lab.sim.frame.status.time), 20, "the first tab")
    finally:
        second.close()
        lab.recorder.recording = False  # stop without rendering: the film is tested elsewhere
        lab.recorder.frames = []
        lab.controls.record.label = "Record"
