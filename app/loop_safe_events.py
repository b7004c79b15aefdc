"""Make viser's message buffers safe to push into from the simulation's publishing thread.

viser 1.1's ``AsyncMessageBuffer.push`` calls ``message_event.set()`` directly from whatever
thread pushes, as well as through ``call_soon_threadsafe``. ``asyncio.Event.set`` walks the
event's waiters, so when the event loop adds or drops a waiter at the same moment the pushing
thread raises ``RuntimeError: deque mutated during iteration`` (a 30-minute soak with 8
viewers saw two). Here each buffer's event is one whose ``set`` from another thread is
handed to the event loop instead, which is where asyncio wants it; on the loop itself it is
the plain ``set``. Nothing is lost: the waiters wake one loop turn later.

This patches a private class of viser (``viser.infra._async_message_buffer``). It checks the
class's shape first, and each buffer's after viser made it: where either differs, one warning
says the lab goes on with viser's own events (``app/viser_private.py``);
``tests/test_loop_safe_events.py`` fails if its shape changes.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
from typing import Any

from .viser_private import private_module, shape_differs

# None when this viser has no such module: warned at import, and install() does nothing.
_async_message_buffer = private_module("viser.infra._async_message_buffer")

Buffer: Any = getattr(_async_message_buffer, "AsyncMessageBuffer", None)
FEATURE = "events safe to set from the publishing thread"


class LoopSafeEvent(asyncio.Event):
    """An asyncio.Event that only ever changes on its own event loop."""

    def __init__(self, loop: asyncio.AbstractEventLoop) -> None:
        super().__init__()
        self.home_loop = loop

    def set(self) -> None:
        try:
            on_home_loop = asyncio.get_running_loop() is self.home_loop
        except RuntimeError:  # no loop runs in this thread
            on_home_loop = False
        if on_home_loop:
            super().set()
            return
        with contextlib.suppress(RuntimeError):  # a closed loop: nobody waits any more
            self.home_loop.call_soon_threadsafe(super().set)


def install() -> None:
    """Give every message buffer viser makes from now on a LoopSafeEvent (idempotent)."""
    if _async_message_buffer is None:  # said once, at import
        return
    if Buffer is None or not callable(getattr(Buffer, "push", None)):
        shape_differs("its message buffer class", FEATURE)
        return
    if getattr(Buffer.__init__, "loop_safe", False):
        return
    original = Buffer.__init__

    @functools.wraps(original)
    def init(self: Any, *args: Any, **kwargs: Any) -> None:
        original(self, *args, **kwargs)
        loop = getattr(self, "event_loop", None)
        if not isinstance(getattr(self, "message_event", None), asyncio.Event) or not isinstance(
            loop, asyncio.AbstractEventLoop
        ):
            shape_differs("its message buffers", FEATURE)
            return
        self.message_event = LoopSafeEvent(loop)

    init.loop_safe = True  # type: ignore[attr-defined]
    Buffer.__init__ = init  # type: ignore[method-assign]
