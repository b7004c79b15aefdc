"""The lab's number boxes: a text box per numeric field, read when the person stops typing.

viser's own number box parses in the browser: "1e9" reaches the server as 19, and "abc" or
"nan" never reaches it (the box just goes blank). So each box is a text box; what a person
types is taken once they have not typed for TYPING_PAUSE_S, checked against the field's
pydantic bounds here, and either queued for the session or refused with one message that
quotes what was typed; either way the box then shows the session's value again.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import viser
from pydantic import BaseModel

from ..core.fields import Bounds, field_bounds, number, range_words

TYPING_PAUSE_S = 0.8  # a box left alone this long (wall time) is read


def shown_number(value: float | int) -> str:
    """A field's value as its box shows it: whole numbers plainly, floats as Python writes
    them (0.03, 1e-05), so what the box shows reads back as the same value."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    return str(value) if isinstance(value, int) else repr(float(value))


def allowed_words(bounds: Bounds, whole: bool) -> str:
    """The range a box takes, in words: "a whole number from 0 to 15", "a number > 0 and <= 1"."""
    if whole and math.isfinite(bounds.low) and math.isfinite(bounds.high):
        low = int(bounds.low) + (0 if bounds.low_inclusive else 1)
        high = int(bounds.high) - (0 if bounds.high_inclusive else 1)  # exact past 2**53
        return f"a whole number from {low} to {high}"
    kind = "a whole number" if whole else "a number"
    if (
        bounds.low_inclusive
        and bounds.high_inclusive
        and math.isfinite(bounds.low)
        and (math.isfinite(bounds.high))
    ):
        return f"{kind} from {number(bounds.low)} to {number(bounds.high)}"
    words = range_words_of(bounds)
    return f"{kind} ({words})" if words else kind


def range_words_of(bounds: Bounds) -> str:
    """``core.fields.range_words`` for bounds already read."""
    low = "" if bounds.low == -math.inf else (
        f"{number(bounds.low)} {'<=' if bounds.low_inclusive else '<'} ")  # fmt: skip
    high = "" if bounds.high == math.inf else (
        f" {'<=' if bounds.high_inclusive else '<'} {number(bounds.high)}")  # fmt: skip
    return f"{low}value{high}" if low or high else ""


def parse_number(text: object, bounds: Bounds, whole: bool) -> float | int:
    """What a person typed as the field's value, or a ValueError quoting it and saying what
    the box takes. Whole numbers may be written 1e3 when exact; NaN and infinities never."""
    typed = str(text).strip()
    wanted = allowed_words(bounds, whole)
    value: float | int
    try:
        value = int(typed) if whole else float(typed)
    except ValueError:
        try:
            value = float(typed)
        except ValueError:
            raise ValueError(f"{typed!r} is not a number; type {wanted}") from None
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{typed!r} is not a finite number; type {wanted}")
        if whole:
            if value != int(value) or abs(value) > 2**53:
                raise ValueError(f"{typed!r} is not a whole number; type {wanted}")
            value = int(value)
    low_ok = value >= bounds.low if bounds.low_inclusive else value > bounds.low
    high_ok = value <= bounds.high if bounds.high_inclusive else value < bounds.high
    if not (low_ok and high_ok):
        raise ValueError(f"{typed} is out of range; type {wanted}")
    return value


@dataclass
class NumberBox:
    """A text box for one numeric field: ``handle`` is viser's text box; ``take(value)``
    queues a checked value for the session; ``typed`` is text waiting to be read."""

    handle: viser.GuiInputHandle
    field: str  # the pydantic field it sets
    bounds: Bounds
    whole: bool
    take: Callable[[float | int], None]
    keep_taken: bool = False  # True: an accepted value stays shown (the seed, until Reset)
    typed: str | None = None

    @property
    def value(self) -> str:
        return self.handle.value

    def read_if_done(self, now: float, refuse: Callable[[str], None]) -> bool:
        """Read what was typed if the person paused long enough (``now`` is ``time.time()``,
        viser's clock); True when the box is to show the session's value again."""
        if self.typed is None or now - self.handle.update_timestamp < TYPING_PAUSE_S:
            return False
        typed, self.typed = self.typed, None
        try:
            self.take(self.parse(typed))
        except ValueError as error:
            refuse(f"{self.handle.label}: refused ({error})")
            return True
        return not self.keep_taken

    def parse(self, text: object) -> float | int:
        """``text`` as this box's field value, or a ValueError quoting it."""
        return parse_number(text, self.bounds, self.whole)


def add_number_box(
    gui: viser.GuiApi,
    label: str,
    model: type[BaseModel],
    name: str,
    value: float | int,
    take: Callable[[float | int], None],
    hint: str | None = None,
    keep_taken: bool = False,
) -> NumberBox:
    """A number box for field ``name`` of ``model`` showing ``value``; a person's input goes
    to ``take`` once checked (see the module docstring). The hint states the range."""
    info = model.model_fields[name]
    bounds = field_bounds(info)
    whole = isinstance(value, int) and not isinstance(value, bool)
    words = range_words(info)
    text = (hint if hint is not None else info.description or name) + (
        f" ({words})" if words else ""
    )
    handle = gui.add_text(label, shown_number(value), hint=text)
    box = NumberBox(handle, name, bounds, whole, take, keep_taken)

    # Asynchronous, so viser runs it on its event loop as the message lands, while the box
    # still holds what was typed. A plain function runs later, on viser's thread pool: when
    # it started more than SYNC_QUIET_S late while the session's value had just changed, the
    # lab's sync saw nobody typing and put the session's value back first, and the callback
    # read that instead (shown with the pool held back 0.7 s: a 2 typed into buffersize was
    # lost, never refused; the likely cause of one CI failure of the hostile-input test).
    async def typed(event: viser.GuiEvent) -> None:
        if event.client is not None:  # a person typed (the server's own updates pass)
            box.typed = str(event.target.value)

    handle.on_update(typed)
    return box
