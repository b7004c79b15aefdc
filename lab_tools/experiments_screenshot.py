"""``python -m letitroll.lab_tools.experiments_screenshot [PATH]``: a picture of the
Experiments tab after a finished experiment (static/experiments.png).

Starts the lab, runs the claim "rolling comes from learning" at the tab's defaults from the
page, as a person would, and photographs the tab with its chart and verdict in view.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..app.server import Lab
from ..core.config import SessionConfig
from .ports import free_port
from .screenshot import close_notices, lab_page

WAIT_S = 600.0


def take_experiments_screenshot(path: Path, claim_label: str | None = None) -> None:
    """Run one experiment from the Experiments tab and save a 1600x1000 screenshot."""
    lab = Lab(SessionConfig(), port=free_port()).start()
    try:
        tab = lab.controls.experiments
        with lab_page(lab, 1600, 1000) as page:
            page.get_by_role("tab", name="Experiments").first.click()
            if claim_label is not None:
                page.locator(f"[id='{tab.claim._impl.uuid}']").click()
                page.get_by_role("option", name=claim_label, exact=True).click()
            page.locator(f"[id='{tab.run_button._impl.uuid}']").click()
            page.get_by_text("done:").wait_for(timeout=WAIT_S * 1000)
            run = tab.slot.run
            seeds = 0 if run is None else run.settings.seeds
            # every seed's point drawn: the chart holds them all once the tab has copied them
            page.wait_for_function(
                "n => Object.values(window.__viserTestpoints?.uplots || {})"
                ".some(u => u.chart.data[0]?.length === n)",
                arg=seeds,
                timeout=WAIT_S * 1000,
            )
            close_notices(page)
            page.get_by_text("Verdict:").first.scroll_into_view_if_needed()
            page.screenshot(path=str(path))
    finally:
        lab.stop()


if __name__ == "__main__":
    target = Path(sys.argv[1] if len(sys.argv) > 1 else "static/experiments.png")
    target.parent.mkdir(parents=True, exist_ok=True)
    take_experiments_screenshot(target, sys.argv[2] if len(sys.argv) > 2 else None)
    print(f"wrote {target}")
