"""What every tab of the control panel shares: refusing handlers, bindings, the panel's parts.

Callbacks never touch the session: they queue commands on the simulation thread. Server-side
assignments also fire ``on_update`` (with ``event.client`` None); handlers ignore those.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import viser

from ..core.config import SessionConfig
from .number_box import NumberBox
from .sim_thread import MessageKind, SimulationThread, describe

Kind = MessageKind
Handler = Callable[[viser.GuiEvent], None]
Guard = Callable[[str, Callable[[viser.GuiEvent], object]], Handler]


def from_user(event: viser.GuiEvent) -> bool:
    """True for a change a person made in a browser (not an assignment from the server)."""
    return event.client is not None


def refusing(
    what: str, act: Callable[[viser.GuiEvent], object], note: Callable[[str], None]
) -> Handler:
    """An on_update/on_click handler running ``act(event)`` for a person's change; a value it
    cannot take (it raises) is refused with one ``note`` and never reaches the session."""

    def handler(event: viser.GuiEvent) -> None:
        if not from_user(event):
            return
        try:
            act(event)
        except Exception as error:  # any bad input: refuse it, never the lab
            note(f"{what}: refused ({describe(error)})")

    return handler


@dataclass
class Binding:
    """A control that shows ``read(config)``; ``shown`` is the config value it last showed."""

    handle: Any
    read: Callable[[SessionConfig], Any]
    shown: Any = None


@dataclass
class PanelParts:
    """What a tab builds with: the GUI, the simulation thread, the bindings ``sync`` keeps
    showing the session's values, every control by a short name, the number boxes, and
    ``guarded``, which wraps
    a handler so that bad input becomes one message."""

    gui: viser.GuiApi
    sim: SimulationThread
    guarded: Guard
    bindings: list[Binding] = field(default_factory=list)
    inputs: dict[str, Any] = field(default_factory=dict)
    boxes: list[NumberBox] = field(default_factory=list)  # the number boxes, read in ``sync``

    @property
    def config(self) -> SessionConfig:
        """The session's config as the simulation thread last published it (a copy)."""
        return self.sim.frame.config
