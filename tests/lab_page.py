"""The lab's controls as a browser test finds and uses them: one place for what the browser
tests share (viser names each control's DOM element by its handle's uuid)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import viser

if TYPE_CHECKING:  # playwright is needed only where a browser runs
    from playwright.sync_api import Locator, Page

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
