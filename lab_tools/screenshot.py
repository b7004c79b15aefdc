"""``python -m letitroll.lab_tools.screenshot [PATH]``: a picture of the running lab for the README.

Starts the lab, lets the learner start rolling at 20x, then photographs it at 1x in headless
chromium beside its frozen twin.
"""

from __future__ import annotations

import contextlib
import shutil
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

from ..app.server import Lab
from ..core.config import SessionConfig
from .ports import free_port

if TYPE_CHECKING:  # playwright is a test dependency, imported where a browser starts
    from playwright.sync_api import Page

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"  # Debian's chromium
ROLLING = 0.5  # diameters per second: wait for this speed before taking the picture
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@contextlib.contextmanager
def lab_page(lab: Lab, width: int, height: int, timeout_s: float = 60.0) -> Iterator[Page]:
    """A page of headless chromium on ``lab``, ``width`` x ``height``, once the lab's controls
    are there (within ``timeout_s``); the browser is closed after the block. What every tool
    here that looks at the lab through a browser starts with."""
    from playwright.sync_api import sync_playwright  # a test dependency, needed only here

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            page.goto(f"http://127.0.0.1:{lab.port}")
            page.get_by_text("Reset (this seed)").wait_for(timeout=timeout_s * 1000)
            yield page
        finally:
            browser.close()


def close_notices(page: Page) -> None:
    """Close every notice on ``page``, so that a picture shows the lab, not its news."""
    for close in page.locator(".mantine-Notification-closeButton").all():
        close.click()


def take_screenshot(path: Path, config: SessionConfig, warmup_s: float = 3.0) -> None:
    """Run ``config`` for ``warmup_s`` simulated seconds, then save a 1600x1000 screenshot.

    Early and in the overview, so that the learner and its frozen twin are both in view
    (after a minute on the plane they are dozens of diameters apart); the session waits,
    paused, while the browser loads, which on a busy machine takes tens of seconds."""
    lab = Lab(config, port=free_port()).start()
    try:
        lab.sim.set_speed(20.0)
        while lab.session.time < warmup_s:
            time.sleep(0.05)
        lab.sim.set_playing(False)
        lab.sim.set_speed(1.0)
        lab.controls.view["camera"] = lab.controls.camera.value = "overview"  # both spheres
        with lab_page(lab, 1600, 1000) as page:
            time.sleep(6.0)  # let the software renderer settle and the plots fill
            close_notices(page)
            lab.sim.set_playing(True)
            deadline = time.monotonic() + 30.0  # a moment when the sphere is rolling
            shown = lab.session.time + 1.5
            while time.monotonic() < deadline and (
                lab.sim.frame.status.speed[0] < ROLLING or lab.session.time < shown
            ):
                time.sleep(0.1)
            page.screenshot(path=str(path))
    finally:
        lab.stop()


if __name__ == "__main__":
    target = Path(sys.argv[1] if len(sys.argv) > 1 else "static/lab.png")
    target.parent.mkdir(parents=True, exist_ok=True)
    take_screenshot(target, SessionConfig(seed=3))
    print(f"wrote {target}")
