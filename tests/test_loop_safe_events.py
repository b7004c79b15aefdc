"""viser's message buffers are woken on their own event loop only (app/loop_safe_events.py)."""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Iterator
from typing import Any

import pytest
import viser
from viser.infra import _async_message_buffer

from letitroll.app import loop_safe_events


@pytest.fixture
def loop() -> Iterator[asyncio.AbstractEventLoop]:
    """An event loop running in a thread of its own, as viser's does."""
    loop = asyncio.new_event_loop()
    thread = threading.Thread(target=loop.run_forever, daemon=True)
    thread.start()
    yield loop
    loop.call_soon_threadsafe(loop.stop)
    thread.join(timeout=5)
    loop.close()


def test_set_from_another_thread_leaves_the_waiters_to_the_loop(loop):
    event = loop_safe_events.LoopSafeEvent(loop)
    waiter = asyncio.run_coroutine_threadsafe(event.wait(), loop)
    release = threading.Event()
    loop.call_soon_threadsafe(release.wait, 5)  # the loop is busy until released
    event.set()  # from this thread: nothing of the event may change here
    assert not event.is_set() and not waiter.done()
    release.set()
    assert waiter.result(timeout=5) is True  # the loop set it and woke the waiter
    assert event.is_set()


def test_set_on_the_loop_is_the_plain_set(loop):
    event = loop_safe_events.LoopSafeEvent(loop)

    async def set_here() -> bool:
        event.set()
        return event.is_set()  # at once, no loop turn needed

    assert asyncio.run_coroutine_threadsafe(set_here(), loop).result(timeout=5)


def test_set_after_the_loop_closed_is_harmless():
    """A viewer gone with its loop: set() neither raises (a plain call_soon_threadsafe on a
    closed loop would) nor changes the event, which no one can wait on any more."""
    loop = asyncio.new_event_loop()
    loop.close()
    with pytest.raises(RuntimeError):  # what the event shields its caller from
        loop.call_soon_threadsafe(lambda: None)
    event = loop_safe_events.LoopSafeEvent(loop)
    event.set()
    assert not event.is_set()


def test_every_buffer_of_a_lab_server_gets_a_loop_safe_event():
    loop_safe_events.install()
    loop_safe_events.install()  # idempotent
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        buffer = server._websock_server._broadcast_buffer  # private: see the module
        assert isinstance(buffer, _async_message_buffer.AsyncMessageBuffer)
        assert isinstance(buffer.message_event, loop_safe_events.LoopSafeEvent)
        assert buffer.message_event.home_loop is buffer.event_loop
    finally:
        server.stop()


@pytest.fixture
def fresh_warnings(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each test sees viser_private's one-warning-per-part afresh."""
    from letitroll.app import viser_private

    monkeypatch.setattr(viser_private, "_warned", set())


def test_a_buffer_class_of_another_shape_is_left_alone_with_one_warning(
    monkeypatch: pytest.MonkeyPatch, fresh_warnings: None
) -> None:
    class Elsewhere:  # a viser whose buffer has no push: nothing to patch
        def __init__(self) -> None:
            self.ready = True

    monkeypatch.setattr(loop_safe_events, "Buffer", Elsewhere)
    with pytest.warns(RuntimeWarning, match="goes on without events safe to set"):
        loop_safe_events.install()
        loop_safe_events.install()  # still one warning
    assert Elsewhere().ready and not getattr(Elsewhere.__init__, "loop_safe", False)


def test_a_buffer_without_an_event_keeps_viser_s_own_with_one_warning(
    monkeypatch: pytest.MonkeyPatch, fresh_warnings: None
) -> None:
    class NoEvent:  # has push, but keeps its event under another name
        def __init__(self) -> None:
            self.wakeup = asyncio.Event()

        def push(self, message: object) -> None: ...

    monkeypatch.setattr(loop_safe_events, "Buffer", NoEvent)
    loop_safe_events.install()
    with pytest.warns(RuntimeWarning, match="in its message buffers"):
        buffer = NoEvent()
    assert isinstance(buffer.wakeup, asyncio.Event) and not hasattr(buffer, "message_event")


def test_the_input_guard_stands_aside_with_one_warning_when_viser_differs(
    fresh_warnings: None,
) -> None:
    from types import SimpleNamespace

    from letitroll.app.input_guard import guard_gui_input

    server: Any = SimpleNamespace(gui=SimpleNamespace(), _websock_server=SimpleNamespace())
    with pytest.warns(RuntimeWarning, match="without the guard against malformed GUI input"):
        guard_gui_input(server, note=lambda text: None)
