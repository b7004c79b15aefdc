"""The lab's control panel: the Status block above the Simulation, Controller and View tabs.

Each tab is built by its own module; this one puts them together, shows messages, and keeps
every control showing the session's values (``sync``), read from the config copy the
simulation thread publishes, so every tab shows the same session and a rejected value snaps
back. A control a person touched within SYNC_QUIET_S is left alone.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import viser

from .controller_tab import ControllerTab
from .controls_common import Handler, Kind, PanelParts, refusing
from .experiments_tab import add_experiments_tab
from .gui_values import speed_label
from .page_style import add_page_style
from .sim_thread import Frame, SimulationThread
from .simulation_tab import SimulationTab
from .status_text import status_text
from .view_tab import ViewTab

WELCOME = (
    "**letitroll** · a sphere with three masses sliding inside it (red, green, blue) and a "
    "controller that starts knowing nothing. It learns only to make its own sensors "
    "predictable yet sensitive (homeokinesis, Der, Martius & Hesse, *Let it roll*), and within "
    "seconds it rolls, with no goal given. The grey sphere is its **frozen "
    "twin**: the same start and noise with learning off; what it does, the untrained start "
    "does, and the difference is what learning adds.  \n"
    "*Try first:* watch the plots on the left grow as it learns; **Push** (Controller tab) "
    "kicks it, **Know nothing** starts learning again; choose another **Scene** (corridor, "
    "basin, hills) or **Speed** 10x (Simulation tab)."
)
SYNC_QUIET_S = 0.5  # a control a user touched this recently is not overwritten
MESSAGE_SHOWN_S = 20.0  # a refusal stays in the Status block this long (wall time)
TWIN_SETTLE_S = 5.0  # a ticked "Frozen twin" builds two worlds before the session shows it


class Controls:
    """Builds the panel and turns its events into queued commands."""

    def __init__(
        self,
        server: viser.ViserServer,
        sim: SimulationThread,
        scene_names: list[str],
        studio_lighting: bool = False,
        status: viser.GuiMarkdownHandle | None = None,
    ) -> None:
        self.server, self.sim, self.gui = server, sim, server.gui
        self.message = ""
        self._message_at = 0.0
        self._resync = False
        self._progress: dict[int, viser.NotificationHandle] = {}  # a job's one notice
        self.status = status if status is not None else self.gui.add_markdown("Starting…")
        self.welcome = self.gui.add_markdown(WELCOME)  # what this is, without any hovering
        self.parts = parts = PanelParts(self.gui, sim, self.guarded)
        self.bindings, self.inputs = parts.bindings, parts.inputs
        self.tabs = tabs = self.gui.add_tab_group()
        with tabs.add_tab("Simulation", viser.Icon.PLAYER_PLAY):
            self.simulation = SimulationTab(parts, scene_names)
        with tabs.add_tab("Controller", viser.Icon.BRAIN):
            self.controller = ControllerTab(parts, self.note)
        with tabs.add_tab("View", viser.Icon.EYE):
            self.view_tab = ViewTab(parts, studio_lighting)
        self.experiments = add_experiments_tab(tabs, parts, server, self.note)
        v = self.view_tab
        self.view, self.camera, self.follow_distance = v.view, v.camera, v.follow_distance
        self.record, self.save_replay, self.show_trails = v.record, v.save_replay, v.show_trails
        self.studio_lighting, self.robot_shown = v.studio_lighting, v.robot_shown
        self.play, self.speed = self.simulation.play, self.simulation.speed
        self.rule_target = self.controller.rule_target
        self.page_style = add_page_style(self.gui)

    def guarded(self, what: str, act: Callable[[viser.GuiEvent], object]) -> Handler:
        """``refusing`` with this panel's message, after which every control snaps back to
        the session's value. Values that reach the session are checked there, by the
        config's own validation."""
        return refusing(what, act, self.note)

    # -------------------------------------------------------------- updates
    def note(self, message: str, kind: Kind = "error") -> None:
        """Show a message to every client: a refusal or failure (red, and kept in the Status
        block a while) or news (blue, a notification only)."""
        self.message = message
        if kind == "error":
            self._message_at = time.monotonic()
            self._resync = True  # a rejected value must snap back to what the session has
        error = kind == "error"
        title = "letitroll: refused or failed" if error else "letitroll"
        for client in self.server.get_clients().values():
            client.add_notification(
                title, message, auto_close_seconds=8.0, color="red" if error else "blue"
            )

    def progress(self, line: str | None) -> None:
        """How far a long job is (rendering the MP4), in one notice per client that each
        call updates, instead of a new notice every time; None removes it."""
        clients = self.server.get_clients()
        for cid in list(self._progress):
            handle = self._progress[cid]
            if line is None or cid not in clients:
                handle.remove()
                del self._progress[cid]
        if line is None:
            return
        for cid, client in clients.items():
            if cid in self._progress:
                self._progress[cid].body = line
            else:
                self._progress[cid] = client.add_notification(
                    "letitroll", line, loading=True, with_close_button=False, color="blue"
                )

    def sync(self) -> None:
        """Show config values that changed in the session (reset, new seed, the other control
        of a pair) and, after a rejection, every value; a control a user is typing into or
        has just touched is left alone. (Clients' own changes reach other clients via viser.)"""
        now = time.time()
        for box in self.parts.boxes:  # what was typed, once the typing paused
            refusals: list[str] = []
            if box.read_if_done(now, refusals.append):
                self._resync = True
            if refusals:  # the box shows the session's value before anyone reads why, so a
                self._show_session_value(box.handle)  # value sent on reading it stays
                self.note(refusals[0])
        if self.sim.pending:
            return
        config = self.sim.frame.config
        typing = {id(box.handle) for box in self.parts.boxes if box.typed is not None}
        # a box that keeps what it took (the seed, until Reset) changes with the session only
        keeps = {id(box.handle) for box in self.parts.boxes if box.keep_taken}
        self.controller.follow(config)  # another rule shown: its own parameters
        resync = self._resync or self.controller.retargeted
        self._resync = self.controller.retargeted = False
        for binding in self.bindings:
            value = binding.read(config)
            if value == binding.shown and (not resync or id(binding.handle) in keeps):
                continue
            if now - binding.handle.update_timestamp < SYNC_QUIET_S or id(binding.handle) in typing:
                self._resync = resync  # try again next time
                continue
            binding.shown = value
            if binding.handle.value != value:
                binding.handle.value = value

    def _show_session_value(self, handle: viser.GuiInputHandle) -> None:
        """Put ``handle`` back to the session's value now (its binding's reading)."""
        for binding in self.bindings:
            if binding.handle is handle:
                binding.shown = binding.read(self.sim.frame.config)
                handle.value = binding.shown

    def show(self, frame: Frame, emergence: list[float | None]) -> None:
        """Status text, play/pause label and the sphere pickers for ``frame``."""
        self.play.label = "Pause" if frame.playing else "Play"
        self.play.icon = viser.Icon.PLAYER_PAUSE if frame.playing else viser.Icon.PLAYER_PLAY
        robots = frame.layout.robot_count
        self.controller.show_robots(robots)
        robot = self.shown_robot(robots)
        quiet = time.time() - SYNC_QUIET_S
        self.view_tab.show_robots(robots, robot, quiet)
        speed = speed_label(frame.speed)
        if self.speed.value != speed and self.speed.update_timestamp < quiet:
            self.speed.value = speed
        twin = self.simulation.twin  # on or off as the session is (a snapshot may change it)
        settled = twin.update_timestamp < time.time() - TWIN_SETTLE_S
        if twin.value != bool(frame.layout.twins) and settled and not self.sim.pending:
            twin.value = bool(frame.layout.twins)
        emerged = emergence[robot] if robot < len(emergence) else None
        recent = time.monotonic() - self._message_at < MESSAGE_SHOWN_S
        self.status.content = status_text(frame, robot, emerged, self.message if recent else "")

    def shown_robot(self, robots: int) -> int:
        """The sphere the View tab shows; a value that is no sphere counts as sphere 0."""
        return self.view_tab.shown_robot(robots)
