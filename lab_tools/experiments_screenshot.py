"""``python -m letitroll.lab_tools.experiments_screenshot [PATH]``: a picture of the
Experiments tab after a finished experiment (static/experiments.png).

Starts the lab, runs the claim "rolling comes from learning" at the tab's defaults from the
page, as a person would, and photographs the tab with its chart and verdict in view.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..app.server import Lab
from ..core.config import SessionConfig
from .lab_benchmark import free_port
from .screenshot import CHROMIUM, CHROMIUM_ARGS

WAIT_S = 600.0


def take_experiments_screenshot(path: Path, claim_label: str | None = None) -> None:
    """Run one experiment from the Experiments tab and save a 1600x1000 screenshot."""
    from playwright.sync_api import sync_playwright  # a test dependency, needed only here

    lab = Lab(SessionConfig(), port=free_port()).start()
    try:
        tab = lab.controls.experiments
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1600, "height": 1000})
            page.goto(f"http://127.0.0.1:{lab.port}")
            page.get_by_text("Reset (this seed)").wait_for(timeout=60_000)
            page.get_by_role("tab", name="Experiments").first.click()
            if claim_label is not None:
                page.locator(f"[id='{tab.claim._impl.uuid}']").click()
                page.get_by_role("option", name=claim_label, exact=True).click()
            page.locator(f"[id='{tab.run_button._impl.uuid}']").click()
            page.get_by_text("done:").wait_for(timeout=WAIT_S * 1000)
            for close in page.locator(".mantine-Notification-closeButton").all():
                close.click()
            page.get_by_text("Verdict:").first.scroll_into_view_if_needed()
            time.sleep(1.0)  # the chart's last points
            page.screenshot(path=str(path))
            browser.close()
    finally:
        lab.stop()


if __name__ == "__main__":
    target = Path(sys.argv[1] if len(sys.argv) > 1 else "static/experiments.png")
    target.parent.mkdir(parents=True, exist_ok=True)
    take_experiments_screenshot(target, sys.argv[2] if len(sys.argv) > 2 else None)
    print(f"wrote {target}")
