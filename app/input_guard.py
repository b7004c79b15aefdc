"""Refuse GUI input that viser itself cannot take, with one message instead of a traceback.

viser casts an incoming value to the type of the control's current value (``float("abc")``)
and sets any property the message names that the handle's state has, its callbacks and uuid
included; a failure raises inside its event loop, so our handlers never hear of it and the
sender's control keeps showing the bad value, and an overwritten callback list breaks the
control for good. A client may only ever set a control's value. This guard sees every
GUI update first: it drops what cannot be taken, says so once, and sends the control's real
value back so every tab shows the session's value.

viser 1.1 has no public hook for raw input, so the guard uses private names (the websocket
server's handler table, the GUI's uuid table, a handle's ``_impl`` and ``_queue_update``). It
checks them before use: where they differ, one warning says the lab runs without the guard
(``app/viser_private.py``); ``tests/test_lab_hostile_input.py`` fails if any of them changes.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import viser

from .viser_private import private_module, shape_differs

_messages = private_module("viser._messages")  # None: warned, and the guard is left out

JS_SAFE_INTEGER = 2**53  # beyond this a browser cannot hold an integer (msgpack: 2**64)


def castable(current: Any, value: Any) -> bool:
    """Whether viser's cast of ``value`` to the type of ``current`` succeeds and gives a value
    it can send back to every browser (an int from 1e308 would break every tab's stream)."""
    try:
        if isinstance(current, tuple):
            if current:
                kind = type(current[0])
                cast: Any = tuple(kind(item) for item in value)
            else:
                cast = tuple(value)
        else:
            cast = type(current)(value)
    except Exception:  # whatever the cast raises, the value cannot be taken
        return False
    items = cast if isinstance(cast, tuple) else (cast,)
    return all(
        not isinstance(item, int) or isinstance(item, bool) or abs(item) <= JS_SAFE_INTEGER
        for item in items
    )


def is_a_choice(state: Any, value: Any) -> bool:
    """Whether ``value`` is among a dropdown's options (anything else is no dropdown)."""
    options = getattr(state.props, "options", None)
    return options is None or value in options


def guard_gui_input(server: viser.ViserServer, note: Callable[[str], None]) -> None:
    """Check every GUI update before viser handles it (see the module docstring)."""
    if _messages is None:  # said once, at import
        return
    uuids = getattr(server.gui, "_gui_input_handle_from_uuid", None)  # private: see above
    handlers = getattr(getattr(server, "_websock_server", None), "_incoming_handlers", None)
    message_type = getattr(_messages, "GuiUpdateMessage", None)
    if not isinstance(uuids, dict) or not isinstance(handlers, dict) or message_type is None:
        shape_differs("its GUI input tables", "the guard against malformed GUI input")
        return

    def check(client_id: int, message: object) -> None:
        if not isinstance(message, message_type):
            return
        handle = uuids.get(getattr(message, "uuid", None))
        updates = getattr(message, "updates", None)
        if handle is None or not isinstance(updates, dict):
            return
        state = getattr(handle, "_impl", None)
        if state is None or not hasattr(handle, "_queue_update"):
            shape_differs("its GUI handles", "the guard against malformed GUI input")
            return
        for name, value in list(updates.items()):
            if name != "value":  # the rest of a handle's state is viser's own (callbacks, ids)
                reason = f"a client may set its value only, not {name!r}"
            elif not castable(state.value, value):
                reason = f"{value!r} is not a {type(state.value).__name__}"
            elif not is_a_choice(state, value):
                # Refused here, before viser sets it: a handler reading the control later
                # may find it already put back by the publisher, and refuse nothing.
                reason = f"{value!r} is not a choice"
            else:
                continue
            del updates[name]
            note(f"{getattr(handle, 'label', 'a control')}: refused ({reason})")
            if name == "value":
                handle._queue_update("value", state.value)

    handlers.setdefault(message_type, []).insert(0, check)
