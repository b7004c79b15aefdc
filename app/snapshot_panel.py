"""The lab's Snapshots tab: download or upload a whole session, or use a server-side folder.

Everything goes through the simulation thread: a snapshot is taken between steps, and a
loaded one replaces the session there, so every open tab follows. A bad file gives one
message and the running session stays as it was.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import viser

from ..core.snapshot import (
    Snapshot,
    SnapshotError,
    list_snapshots,
    parse_snapshot,
    path_in_folder,
    read_snapshot,
    snapshot_bytes,
    snapshot_name,
    write_snapshot,
)
from .controls_common import refusing
from .sim_thread import SimulationThread

NONE_SAVED: str = "(none yet)"  # a str, so the dropdown takes any snapshot name


class SnapshotPanel:
    """Buttons and the folder list of the Snapshots tab."""

    def __init__(
        self,
        gui: viser.GuiApi,
        sim: SimulationThread,
        folder: Path,
        max_bytes: int,
        note: Callable[..., None],
    ) -> None:
        self.gui, self.sim, self.folder, self.max_bytes, self.note = (
            gui,
            sim,
            folder,
            max_bytes,
            note,
        )
        self.save = gui.add_button(
            "Save snapshot", icon=viser.Icon.DOWNLOAD, hint="Download the whole session as a file"
        )
        self.upload = gui.add_upload_button(
            "Load snapshot", icon=viser.Icon.UPLOAD, mime_type="*/*",
            hint=f"Replace the running session by a saved one (at most {max_bytes >> 20} MB)",
        )  # fmt: skip
        gui.add_markdown(f"Saved on the server in `{folder}`:")
        self.saved = gui.add_dropdown("Saved", (NONE_SAVED,), hint="Snapshots in the folder")
        self.load_saved = gui.add_button("Load selected", icon=viser.Icon.FOLDER_OPEN)
        self.save_here = gui.add_button("Save to folder", icon=viser.Icon.DEVICE_FLOPPY)
        self.save.on_click(refusing("save", self._download, note))
        self.upload.on_upload(refusing("load", self._uploaded, note))
        self.load_saved.on_click(
            refusing("load", lambda event: self._load_from_folder(str(self.saved.value)), note)
        )
        self.save_here.on_click(
            refusing("save", lambda event: self.sim.save_snapshot(self._store), note)
        )
        self.refresh()

    def refresh(self) -> None:
        """Show the folder's snapshots, newest first."""
        names = list_snapshots(self.folder) or [NONE_SAVED]
        self.saved.options = tuple(names)
        self.saved.value = names[0]

    def _download(self, event: viser.GuiEvent) -> None:
        client = event.client
        if client is None:
            return

        def deliver(snapshot: Snapshot) -> None:
            data = snapshot_bytes(snapshot, gzipped=True)
            client.send_file_download(snapshot_name(snapshot), data, save_immediately=True)

        self.sim.save_snapshot(deliver)

    def _uploaded(self, event: viser.GuiEvent) -> None:
        upload = event.target.value
        try:
            snapshot = parse_snapshot(upload.content, self.max_bytes, upload.name)
        except SnapshotError as error:
            self.note(f"{upload.name}: {error}")
            return
        self.sim.load_snapshot(snapshot, upload.name)

    def _store(self, snapshot: Snapshot) -> None:
        """Write a snapshot into the folder (runs in the simulation thread)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        name = snapshot_name(snapshot)
        write_snapshot(snapshot, self.folder / name)
        self.note(f"saved {name} in {self.folder}", "info")
        self.refresh()

    def _load_from_folder(self, name: str) -> None:
        if name == NONE_SAVED:
            return
        try:
            snapshot = read_snapshot(path_in_folder(self.folder, name), self.max_bytes)
        except SnapshotError as error:
            self.note(str(error))
            return
        self.sim.load_snapshot(snapshot, name)
