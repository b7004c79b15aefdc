"""A few CSS rules for viser's client, sent as one HTML element of the control panel.

- A control's hint (a Mantine tooltip over the control) is hidden while the pointer rests on
  the field it clicked (typing, a slider held) or a dropdown is open: otherwise it stays over
  the field after the click, hiding what is typed and the choices. Hovering another control
  shows that one's hint as before.
- viser's own "File uploaded successfully." notice (the one with a check mark) is hidden: it
  says the bytes arrived, before the lab has looked at them, and showed in green beside the
  lab's refusal of a corrupt snapshot. The lab says what it made of every upload itself.
"""

from __future__ import annotations

import viser

PAGE_CSS = """
body:has(input:focus:hover, textarea:focus:hover, .mantine-Slider-root:focus-within:hover,
  .mantine-Combobox-dropdown) .mantine-Tooltip-tooltip { display: none !important; }
.mantine-Notification-root:has(.tabler-icon-check) { display: none !important; }
"""


def add_page_style(gui: viser.GuiApi) -> viser.GuiHtmlHandle:
    """Add the rules above to every client's page (an element that shows nothing)."""
    return gui.add_html(f"<style>{PAGE_CSS}</style>")
