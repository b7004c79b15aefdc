"""The Experiments tab in headless chromium: a quick experiment end to end (points one by one,
the verdict the report's judge gives on the same runs), Stop in the middle, a reload during a
run, a second viewer, a seed opened in the 3D view, the download loaded back.

Each experiment is tiny (2 seeds of a few simulated seconds); the second seed is held back
at its start by a gate, so the page can be looked at between the two points without any
dependence on the machine's speed.
"""

from __future__ import annotations

import io
import threading
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from letitroll.app.server import Lab
from letitroll.core.config import SessionConfig
from letitroll.experiments.eras import judgement
from letitroll.experiments.live_claim import CLAIMS, LiveRun, LiveSettings, run_seed

if TYPE_CHECKING:
    from playwright.sync_api import Locator, Page

    from letitroll.app.experiments_tab import ExperimentsTab

Wait = Callable[..., None]
ShowTab = Callable[["Page", str], None]
LONG_S = 300.0  # generous limits: the machine is shared
BASIN = "Fig. 3: Basin, axis sensors"


@pytest.fixture
def lab(start_lab: Callable[[SessionConfig], Lab]) -> Lab:
    return start_lab(SessionConfig(seed=4))


@pytest.fixture
def tab(lab: Lab) -> ExperimentsTab:
    return lab.controls.experiments


@pytest.fixture(scope="module")
def finished_run() -> LiveRun:
    """The quick experiment run to its end once (no lab), for the tests that start from a
    finished one: each puts it in its own lab's slot, as loading a kept one does."""
    run = LiveRun(CLAIMS["basin_axis"], LiveSettings(seeds=2, seconds=6.0)).start()
    run.join(LONG_S)
    assert not run.running and run.verdict is not None, run.lines
    return run


def show_finished(tab: ExperimentsTab, run: LiveRun, wait_for: Wait) -> None:
    """Put the finished ``run`` in ``tab``'s slot and wait until its controls show it."""
    tab.slot.run = run
    wait_for(lambda: not tab.download.disabled and len(tab.watch.options) > 1,
             what="the finished experiment in the tab")  # fmt: skip


class Gate:
    """Holds every seed after the first at its start until ``release``."""

    def __init__(self) -> None:
        self.open = threading.Event()
        self.waiting = threading.Event()

    def __call__(self, run: LiveRun, seed: int):
        if seed > 0:
            self.waiting.set()
            self.open.wait(LONG_S)
        return run_seed(run, seed)

    def release(self) -> None:
        self.open.set()


@pytest.fixture
def gate(tab: ExperimentsTab) -> Iterator[Gate]:
    gate = Gate()
    tab.seed_runner = gate
    yield gate
    gate.release()
    if tab.slot.run is not None:
        tab.slot.run.stop()
        tab.slot.run.join(LONG_S)
    tab.seed_runner = run_seed


def element(page: Page, handle) -> Locator:
    return page.locator(f"[id='{handle._impl.uuid}']")


def choose(page: Page, handle, option: str) -> None:
    element(page, handle).click()
    page.get_by_role("option", name=option, exact=True).click()


def set_up(page: Page, tab: ExperimentsTab, show_tab: ShowTab, seconds: str = "6") -> None:
    """The basin's claim, 2 seeds of ``seconds`` simulated seconds, typed as a person does."""
    show_tab(page, "Experiments")
    choose(page, tab.claim, BASIN)
    for handle, value in ((tab.seeds, "2"), (tab.seconds, seconds)):
        box = element(page, handle)
        box.fill(value)
        box.press("Enter")  # the caller waits until the values reach the server


def page_text(page: Page) -> str:
    return page.locator("body").inner_text()


def test_a_quick_experiment_end_to_end(
    page: Page, lab: Lab, tab: ExperimentsTab, gate: Gate, show_tab: ShowTab, wait_for: Wait
) -> None:
    set_up(page, tab, show_tab)
    wait_for(lambda: tab.seeds.value == 2 and tab.seconds.value == 6, what="the typed settings")
    element(page, tab.run_button).click()
    wait_for(gate.waiting.is_set, timeout=LONG_S, what="the first seed to end")
    page.get_by_text("1 of 2 seeds done").wait_for(timeout=LONG_S * 1000)
    page.get_by_text("seed 0: share of time circling").wait_for()
    assert "seed 1:" not in page_text(page)
    assert len(tab.chart.data[0]) == 1 and tab.chart.data[0][0] == 0  # seed 0's point alone
    run = tab.slot.run
    assert run is not None and run.running
    learner, twin = run.points[0].measures["basin_axis"]
    assert tuple(tab.chart.data[1:3]) == ([learner], [twin])
    gate.release()
    page.get_by_text("done: 2 of 2 seeds").wait_for(timeout=LONG_S * 1000)
    assert list(tab.chart.data[0]) == [0, 1]
    verdict, _, numbers = judgement(run.results, run.claim.experiment, "lpzrobots", "live")
    shown = page.get_by_text("Verdict:").first.locator("xpath=..").inner_text()
    assert f"Verdict: {verdict}" in shown
    assert numbers.split(";")[0] in page_text(page)
    assert "letitroll reproduce --only basin_axis --seeds 2 --seconds 6" in page_text(page)


def test_a_seed_opens_in_the_3d_view(
    page: Page,
    lab: Lab,
    tab: ExperimentsTab,
    finished_run: LiveRun,
    show_tab: ShowTab,
    wait_for: Wait,
) -> None:
    show_finished(tab, finished_run, wait_for)
    show_tab(page, "Experiments")
    choose(page, tab.watch, "seed 1, basin_axis, frozen twin")
    element(page, tab.open_seed).click()
    wait_for(lambda: lab.session.config.scene == "basin", timeout=LONG_S, what="the seed's world")
    config = lab.session.config
    assert config.seed == 1 and config.controller.frozen


def test_the_download_loads_back(
    page: Page,
    tab: ExperimentsTab,
    finished_run: LiveRun,
    show_tab: ShowTab,
    tmp_path: Path,
    wait_for: Wait,
) -> None:
    show_finished(tab, finished_run, wait_for)
    show_tab(page, "Experiments")
    before = tab.slot.run
    assert before is not None and before.verdict is not None
    with page.expect_download(timeout=LONG_S * 1000) as download:
        element(page, tab.download).click()
    kept = tmp_path / "kept.zip"
    download.value.save_as(kept)
    names = {Path(n).name for n in zipfile.ZipFile(io.BytesIO(kept.read_bytes())).namelist()}
    assert {"seeds.csv", "summary.json", "figure.png", "section.md", "settings.json"} <= names
    page.locator("input[type=file]").last.set_input_files(str(kept))
    wait_for(lambda: tab.slot.run is not before, timeout=LONG_S, what="the upload")
    page.get_by_text("loaded a kept experiment: 2 seeds").wait_for(timeout=LONG_S * 1000)
    assert tab.slot.run.verdict.line() == before.verdict.line()


def test_stop_in_the_middle(
    page: Page, tab: ExperimentsTab, gate: Gate, show_tab: ShowTab, wait_for: Wait
) -> None:
    set_up(page, tab, show_tab, seconds="3600")
    wait_for(lambda: tab.seconds.value == 3600, what="the typed settings")
    element(page, tab.run_button).click()
    wait_for(lambda: (run := tab.slot.run) is not None and run.running and run.fraction > 0,
             timeout=LONG_S, what="the first seed under way")  # fmt: skip
    element(page, tab.stop_button).click()
    page.get_by_text("stopped after 0 of 2 seeds").wait_for(timeout=LONG_S * 1000)
    run = tab.slot.run
    assert run.state == "stopped" and run.verdict is None and not gate.waiting.is_set()
    assert not tab.run_button.disabled and tab.stop_button.disabled


def test_a_reload_and_a_second_viewer_see_the_same_run(
    page: Page,
    lab: Lab,
    tab: ExperimentsTab,
    gate: Gate,
    show_tab: ShowTab,
    open_lab: Callable[[Lab], Page],
    wait_for: Wait,
) -> None:
    set_up(page, tab, show_tab)
    wait_for(lambda: tab.seconds.value == 6, what="the typed settings")
    element(page, tab.run_button).click()
    wait_for(gate.waiting.is_set, timeout=LONG_S, what="the first seed to end")
    page.reload()
    page.get_by_text("Reset (this seed)").wait_for()
    second = open_lab(lab)
    try:
        for viewer in (page, second):
            show_tab(viewer, "Experiments")
            viewer.get_by_text("1 of 2 seeds done").wait_for(timeout=LONG_S * 1000)
            viewer.get_by_text("seed 0: share of time circling").wait_for()
        gate.release()
        for viewer in (page, second):
            viewer.get_by_text("done: 2 of 2 seeds").wait_for(timeout=LONG_S * 1000)
        verdicts = [
            v.get_by_text("Verdict:").first.locator("xpath=..").inner_text() for v in (page, second)
        ]
        assert verdicts[0] == verdicts[1] and "Verdict: " in verdicts[0]
    finally:
        second.close()


def test_a_second_run_while_one_runs_is_refused(
    page: Page, tab: ExperimentsTab, gate: Gate, show_tab: ShowTab, wait_for: Wait
) -> None:
    set_up(page, tab, show_tab)
    wait_for(lambda: tab.seconds.value == 6, what="the typed settings")
    element(page, tab.run_button).click()
    wait_for(gate.waiting.is_set, timeout=LONG_S, what="the first seed to end")
    running = tab.slot.run
    with pytest.raises(ValueError, match="running already"):
        tab.slot.start(LiveRun(running.claim, running.settings))
    assert tab.run_button.disabled
