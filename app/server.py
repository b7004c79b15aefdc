"""``letitroll serve``: the browser lab, a viser server over a simulation thread.

The publisher thread reads the simulation's latest Frame and pushes poses at about 30 Hz (one
atomic update), the status at about 10 Hz, plots and trails as often as a byte budget per tab
allows (at most 10 Hz) and the matrix tables at about 2 Hz, whatever the simulation speed.
"""

from __future__ import annotations

import contextlib
import io
import socket
import sys
import threading
import time
import traceback
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import viser

from ..core.config import SessionConfig
from ..core.controllers.registry import DEFAULT_RULE
from ..core.session.session import Session
from ..core.snapshot import DEFAULT_MAX_BYTES, Snapshot, materialise_scene
from ..core.world.scene import available_scenes
from . import loop_safe_events
from .controls_common import refusing
from .gui import Controls
from .input_guard import guard_gui_input
from .plots import Plots
from .recording import FilmRecorder
from .scene_view import CAMERA_DIRECTION, SceneView, trail_bytes
from .sim_thread import Frame, Layout, MessageKind, SimulationThread
from .snapshot_panel import SnapshotPanel
from .status_text import starting_text
from .viser_private import private_module, shape_differs

if TYPE_CHECKING:
    from viser.infra import StateSerializer

_messages = private_module("viser._messages")  # None: warned, the replay's camera left out

CLOSED_CONNECTION_WARNING = r"Queued a \w+ on a closed connection"


def ignore_closed_connection_warnings() -> None:
    """Ignore viser's warning of a message queued on a closed connection: a page closed
    between get_clients() and an update to it (its camera, a plot) loses nothing (the
    suite's summary listed two, from browser tests closing pages; a serve console would
    print them too). Installed by every Lab; installing it again changes nothing."""
    warnings.filterwarnings("ignore", message=CLOSED_CONNECTION_WARNING, category=UserWarning)


POSE_HZ = 30.0
PLOT_EVERY = 3  # pose ticks per status update: 10 Hz
MIN_PLOT_INTERVAL = 0.1  # plots and trails at most at 10 Hz...
PLOT_BYTES_PER_SECOND = 130_000  # ...and at most this many bytes a second to each tab
TRAIL_BYTES_PER_SECOND = 50_000  # the trails likewise, apart: they should keep up
MATRIX_EVERY = 15  # pose ticks per matrix update: 2 Hz
OVERVIEW_TRAIL_POINTS = 50  # a bounded world's overview frames the last 10 s of paths too


class Lab:
    """A running lab: viser server, simulation thread and the publisher between them."""

    def __init__(
        self,
        config: SessionConfig,
        host: str = "127.0.0.1",
        port: int = 8080,
        studio_lighting: bool = False,
        snapshots: Path = Path("snapshots"),
        max_snapshot_bytes: int = DEFAULT_MAX_BYTES,
        announce: Callable[[Lab], None] | None = None,
        twin: bool = True,
    ) -> None:
        """Serve at once, saying what it does in the Status block while it builds the world;
        ``announce(lab)`` is called as soon as the lab has its address. ``twin``: run the
        learner's frozen twin beside it (app/twin.py)."""
        loop_safe_events.install()  # before viser makes its message buffers
        ignore_closed_connection_warnings()
        with contextlib.redirect_stdout(io.StringIO()):  # viser's banner: serve says where
            self.server = viser.ViserServer(host=host, port=port, label="letitroll", verbose=False)
        self.host, self.port = host, self.server.get_port()
        try:
            self._build(config, studio_lighting, snapshots, max_snapshot_bytes, announce, twin)
        except BaseException:  # Ctrl-C or a failure while building: no server left behind
            self.server.stop()
            raise

    def _build(
        self,
        config: SessionConfig,
        studio_lighting: bool,
        snapshots: Path,
        max_snapshot_bytes: int,
        announce: Callable[[Lab], None] | None,
        twin: bool,
    ) -> None:
        """Everything but the server: the Status block first, then the world and the panels."""
        world = f"scene {config.scene}, {config.robots} robot(s), {config.sensors.kind} sensors"
        status = self.server.gui.add_markdown(starting_text(f"building the world: {world}"))
        if announce is not None:
            announce(self)
        self.sim = SimulationThread(config, on_message=self._message, twin=twin)
        status.content = starting_text(f"{world}: setting up the controls and plots")
        self.server.scene.set_up_direction("+z")
        self.scene = SceneView(self.server)
        self.controls = Controls(
            self.server, self.sim, available_scenes(), studio_lighting, status=status
        )
        guard_gui_input(self.server, self.controls.note)
        self.scene.set_lighting(studio_lighting)
        self.controls.studio_lighting.on_update(
            lambda event: self.scene.set_lighting(event.target.value)
        )
        self.controls.show_trails.on_update(
            lambda event: self.scene.show_trails(event.target.value)
        )
        self.recorder = FilmRecorder(self.controls.note, progress=self.controls.progress)
        self.controls.record.on_click(refusing("record", self._record, self.controls.note))
        self.controls.save_replay.on_click(
            refusing("save replay", self._save_replay, self.controls.note)
        )
        with self.controls.tabs.add_tab("Snapshots", viser.Icon.DEVICE_FLOPPY):
            self.snapshots = SnapshotPanel(
                self.server.gui, self.sim, snapshots, max_snapshot_bytes, self.controls.note
            )
        self.server.gui.main_panel.dock_right()
        panel = self.server.gui.add_panel()
        plots_tab = panel.add_tab("Plots", viser.Icon.CHART_LINE)
        matrices_tab = panel.add_tab("C and A", viser.Icon.TABLE)
        panel.dock_left()
        panel.set_width(430)
        self.plots = Plots(self.server.gui, plots_tab, matrices_tab)
        self.published_frames = 0
        self.publish_errors = 0  # exceptions the publisher survived (bench --soak counts them)
        self._world_version = -1
        self._layout: Layout | None = None
        self._plotted: tuple[int, int, int] | None = None
        self._camera: tuple[str, float] | None = None  # (mode, follow distance) last applied
        self._next_plot = 0.0  # monotonic time the plots may be sent again
        self._next_trail = 0.0  # and the trails
        self._replay: StateSerializer | None = None  # the scene being recorded for a replay
        self._replay_html: str | None = None  # the last recording's replay page
        self._replay_seconds = 0.0
        self._replay_lock = threading.Lock()  # the GUI thread and the publisher share it
        self._stop = threading.Event()
        self._publisher = threading.Thread(target=self._publish_loop, name="letitroll-publish")
        self._publisher.daemon = True

    @property
    def session(self) -> Session:
        """The session now running (it changes when the world is rebuilt)."""
        return self.sim.session

    @property
    def url(self) -> str:
        host = socket.gethostname() if self.host in ("0.0.0.0", "::") else self.host
        return f"http://{host}:{self.port}"

    def start(self) -> Lab:
        self._publish(self.sim.frame, 0)
        self.sim.start()
        self._publisher.start()
        return self

    def stop(self) -> None:
        """Stop publishing, the simulation and the server; waits for both threads."""
        self._stop.set()
        self.sim.stop()
        if self._publisher.is_alive():
            self._publisher.join(timeout=5)
        if self.sim.is_alive():
            self.sim.join(timeout=5)
        self.server.stop()

    def _record(self, event: viser.GuiEvent) -> None:
        """Record starts recording what the view shows; pressed again it renders the MP4 and
        sends it to whoever pressed it."""
        if self.recorder.rendering:
            raise ValueError("a video is still being rendered")
        if not self.recorder.recording and not self.recorder.frames:
            frame = self.sim.frame
            twin = (
                None
                if frame.twin_world is None
                else (frame.twin_world, self.scene.twin_offset.copy())
            )
            self.recorder.start(frame.world, frame.radius, twin)
            with self._replay_lock:
                self._replay = self.server.get_scene_serializer()  # the 3D scene from now on
            self.controls.record.label = "Stop recording"
            return
        client = event.client
        self.controls.record.label = "Record"
        with self._replay_lock:  # a page that plays the stretch back without any server
            self._close_replay()
        if client is None:
            return
        self.recorder.stop(
            lambda name, data: client.send_file_download(name, data, save_immediately=True)
        )

    def _save_replay(self, event: viser.GuiEvent) -> None:
        """Download the last recording as a page that plays it back without any server."""
        if self._replay_html is None or event.client is None:
            raise ValueError("record something first")
        name = f"letitroll-replay-{self._replay_seconds:.0f}s.html"
        event.client.send_file_download(name, self._replay_html.encode(), save_immediately=True)

    def _message(self, message: str, kind: MessageKind) -> None:
        self.controls.note(message, kind)

    def _publish_loop(self) -> None:
        period, tick = 1.0 / POSE_HZ, 0
        next_tick = time.perf_counter()
        while not self._stop.is_set():
            tick += 1
            try:
                self._publish(self.sim.frame, tick)
            except Exception:  # a drawing bug must not take the lab down; say it once a tick
                self.publish_errors += 1
                traceback.print_exc()
            next_tick += period
            delay = next_tick - time.perf_counter()
            if delay < -period:  # fell behind: skip ticks instead of bursting
                next_tick = time.perf_counter()
            self._stop.wait(max(delay, 0.0))

    def _publish(self, frame: Frame, tick: int) -> None:
        """Push whatever is due at ``tick`` for ``frame``."""
        view = self.controls.view  # the camera settings, as checked when they were set
        camera = (str(view["camera"]), float(view["follow_distance"]))
        if frame.layout.world_version != self._world_version:
            self._world_version = frame.layout.world_version
            self.scene.build(frame.world, frame.radius, frame.layout.twins)
            self._camera = None  # aim every client anew
        if camera[0] != (self._camera or ("", 0.0))[0]:  # a new world or another mode
            spheres = self.scene.drawn(frame.poses.centre)  # where they are drawn; a bounded
            trail = self.sim.history.trail()[-OVERVIEW_TRAIL_POINTS:]  # world's overview stays
            # put, so it frames their recent paths too; an open floor's travels with them
            if not self.scene.open and len(trail) and trail.shape[1] == len(spheres):
                spheres = np.concatenate([spheres, self.scene.drawn(trail).reshape(-1, 3)])
            self.scene.aim(self.server.get_clients(), camera[0] == "follow", camera[1], spheres)
        robot = self.controls.shown_robot(frame.layout.robot_count)
        rule = frame.status.rules[robot] if robot < len(frame.status.rules) else DEFAULT_RULE
        if frame.layout != self._layout or rule != self.plots.rule:
            self._layout = frame.layout
            with self.server.atomic():  # new series and their first point arrive together
                layout = frame.layout
                self.plots.build(
                    layout.robot_count, layout.n_sensors, frame.status.C.shape[1], rule,
                    diameter=2.0 * frame.radius, twins=layout.twins,
                )  # fmt: skip
            self._plotted = None
            if self.plots.series_changed:  # a new uPlot in the browser: its first point
                self._next_plot = time.monotonic() + 3 * MIN_PLOT_INTERVAL  # shown alone
        self.scene.show(frame.poses)
        self._record_frame(frame, robot, camera, tick)
        self.scene.keep_ground_under(frame.poses.centre[robot])
        if camera[0] == "follow":  # the distance is set when its slider moved, else the
            moved = self._camera is not None and camera[1] != self._camera[1]  # zoom holds
            self.scene.follow(
                self.server.get_clients(), frame.poses.centre[robot], camera[1] if moved else None
            )
        elif self.scene.open:  # an open floor has no whole to show: the overview travels with
            self.scene.overview(self.server.get_clients(), self.scene.drawn(frame.poses.centre))
        self._camera = camera
        self.published_frames += 1
        if tick % PLOT_EVERY == 0:
            self.controls.sync()
            self.controls.show(frame, self.sim.history.emergence.times)
            self.controls.record.label = record_label(self.recorder)
            self._publish_plots(frame, robot)
        if tick % MATRIX_EVERY == 0:
            extra = None if frame.status.extra is None else frame.status.extra[robot]
            self.plots.show_matrices(frame.status.C[robot], frame.status.A[robot], robot, extra)

    def _record_frame(self, frame: Frame, robot: int, camera: tuple[str, float], tick: int) -> None:
        """While recording: keep the poses for the MP4, and time (and the following camera)
        for the replay; a recording that stopped by itself closes its replay."""
        self.recorder.add(frame.world, frame.poses.qpos)
        with self._replay_lock:
            if self._replay is None:
                return
            if not self.recorder.recording:
                self._close_replay()
                return
            self._replay.insert_sleep(1.0 / POSE_HZ)  # the replay plays at wall speed
            if camera[0] == "follow" and tick % PLOT_EVERY == 0:
                film_camera(self._replay, frame.poses.centre[robot], self.scene, camera[1])

    def _close_replay(self) -> None:
        """Turn the recorded scene into the replay page "Save replay" offers (lock held)."""
        if self._replay is not None:
            self._replay_html, self._replay = self._replay.as_html(), None
            self._replay_seconds = self.recorder.seconds
            self.controls.save_replay.visible = True

    def _publish_plots(self, frame: Frame, robot: int) -> None:
        """Plots and trails, each paced by what it costs to send: a tab gets at most
        PLOT_BYTES_PER_SECOND and TRAIL_BYTES_PER_SECOND of them; poses go on at 30 Hz."""
        history, now = self.sim.history, time.monotonic()
        shape = (history.robots, history.n, history.m)
        # what the plots show: a snapshot loaded while paused keeps the step count of the
        # frame that announced it, so the history's own changes count too
        shown = (frame.status.step_count, id(history), history.version)
        if shown != self._plotted and shape == self.plots.shape and now >= self._next_plot:
            self._plotted = shown
            data = history.plot_data()
            with self.server.atomic():
                self.plots.show(data, robot)
            sent = self.plots.payload_bytes(data)
            self._next_plot = now + max(MIN_PLOT_INTERVAL, sent / PLOT_BYTES_PER_SECOND)
        if self.controls.show_trails.value and now >= self._next_trail:
            trail = history.trail()
            if len(trail):  # end it at the spheres now: the kept points lag a little
                trail = np.concatenate([trail, frame.poses.centre[None]])
            self.scene.show_trail(trail)
            sent = trail_bytes(trail)
            self._next_trail = now + max(MIN_PLOT_INTERVAL, sent / TRAIL_BYTES_PER_SECOND)


def film_camera(
    replay: StateSerializer, target: np.ndarray, scene: SceneView, distance: float
) -> None:
    """Put a following camera into the replay: viser sends the lab's camera to each client
    alone, so the scene serializer never sees it (``_insert_message`` is viser's own door
    for this; there is no public one in 1.1). A viser without it gets one warning and a
    replay that opens at the default camera."""
    insert = getattr(replay, "_insert_message", None)
    position_message = getattr(_messages, "SetCameraPositionMessage", None)
    look_at_message = getattr(_messages, "SetCameraLookAtMessage", None)
    if _messages is None:  # said once, at import
        return
    if not callable(insert) or position_message is None or look_at_message is None:
        shape_differs("its scene serializer", "a following camera in the replay")
        return
    direction = CAMERA_DIRECTION / np.linalg.norm(CAMERA_DIRECTION)
    position = target + distance * 2.0 * scene.radius * direction
    x, y, z = (float(v) for v in position)
    insert(position_message((x, y, z)))
    x, y, z = (float(v) for v in target)
    insert(look_at_message((x, y, z)))


def record_label(recorder: FilmRecorder) -> str:
    """The Record button's label for what the recorder is doing."""
    if recorder.recording:
        return f"Stop recording ({recorder.seconds:.0f} s)"
    if recorder.frames:  # stopped by itself: the next press renders what it has
        return f"Make the MP4 ({recorder.seconds:.0f} s recorded)"
    return "Rendering the MP4..." if recorder.rendering else "Record"


LOOPBACK = ("127.0.0.1", "localhost", "::1")


def exposure_warning(host: str, max_snapshot_bytes: int) -> str | None:
    """What a user must know before serving beyond this machine, or None on loopback."""
    if host in LOOPBACK or host.startswith("127."):
        return None
    return (
        f"--host {host} lets anyone who can reach this port watch and control the session, "
        f"load snapshots into it (up to {max_snapshot_bytes >> 20} MB each) and save into "
        "the snapshot folder; there is no login"
    )


def serve(
    config: SessionConfig,
    host: str = "127.0.0.1",
    port: int = 8080,
    snapshot: Snapshot | None = None,
    snapshots: Path = Path("snapshots"),
    max_snapshot_bytes: int = DEFAULT_MAX_BYTES,
    twin: bool = True,
) -> int:
    """Run the lab until Ctrl-C (from ``snapshot`` when given, with its twin if it has one;
    else with a frozen twin when ``twin``); prints where to open it."""
    if snapshot is not None:
        config = snapshot.config.model_copy(deep=True)
        config.scene = materialise_scene(snapshot.scene)

    def announce(lab: Lab) -> None:  # as soon as there is an address, before the world
        if lab.port != port:
            print(f"letitroll serve: port {port} is in use; using port {lab.port} instead")
        where = " (on every network interface)" if host in ("0.0.0.0", "::") else ""
        print(f"letitroll serve: the lab is at {lab.url}{where}; Ctrl-C stops it", flush=True)
        warning = exposure_warning(host, max_snapshot_bytes)
        if warning:
            print(f"letitroll serve: warning: {warning}", file=sys.stderr, flush=True)

    lab: Lab | None = None
    try:  # Ctrl-C may come while the world is being built: the address is out by then
        lab = Lab(
            config, host, port, snapshots=snapshots, max_snapshot_bytes=max_snapshot_bytes,
            announce=announce, twin=twin and snapshot is None,
        )  # fmt: skip
        if snapshot is not None:  # queued first: the thread loads it before any step
            lab.sim.load_snapshot(snapshot, "the snapshot given on the command line")
        lab.start()
        while lab.sim.is_alive():
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        if lab is not None:
            with contextlib.redirect_stdout(io.StringIO()):  # viser's "(viser) Server stopped"
                lab.stop()
    print("letitroll serve: stopped", file=sys.stderr)
    return 0
