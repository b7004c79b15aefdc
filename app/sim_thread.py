"""The lab's simulation thread: once started, it alone touches the Session; everyone else
queues commands and reads the copies it publishes.

GUI callbacks call ``submit``; the thread applies queued commands between ``advance`` calls,
paces the run to the chosen speed, and publishes an immutable ``Frame`` (poses, status, a copy
of the session's config, the scene's sidecar) and a bounded ``History`` that the publisher reads
at its own rate. A failing command gives one message and leaves the run as it was; a failing
step pauses the run and keeps the message. (The first Session is built in the constructor,
before the thread starts.)
"""

from __future__ import annotations

import math
import queue
import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import ValidationError

from ..core.config import N_MOTORS, PRESET_SESSION_KEYS, ROBOT_PRESETS, SessionConfig
from ..core.errors import first_error_line
from ..core.scene_settings import describe_scene_settings, with_scene_settings
from ..core.session.readout import Poses, Status
from ..core.session.session import Session
from ..core.snapshot import Snapshot
from ..core.world.build import World
from ..core.world.scene import SceneInfo, load_scene_info
from .history import History
from .twin import follow, frozen_config, joined_poses, joined_rows, joined_status

MAX_SPEED = math.inf
MAX_WALL_PER_ADVANCE = 0.02  # s: at full speed one advance call lasts about this long
RATE_WINDOW = 1.0  # s of wall time the achieved real-time factor is measured over

Command = Callable[[Session], None]
MessageKind = Literal["error", "info"]  # a refusal or failure, or news


@dataclass(frozen=True)
class Layout:
    """What the drawing depends on: a new world (scene, spheres) or a new controller shape."""

    world_version: int  # increases every time a new Session (world) is built
    robot_count: int  # the learner's robots; a frozen twin's follow them in poses and status
    n_sensors: int
    twins: int = 0  # robots of the frozen twin's world (app/twin.py), 0 without one


@dataclass(frozen=True)
class Frame:
    """One published moment of the run."""

    layout: Layout
    world: World  # the compiled world the poses belong to
    radius: float
    poses: Poses
    status: Status
    playing: bool
    speed: float  # target real-time factor (inf: as fast as it goes)
    achieved: float | None  # real-time factor over the last second of wall time (None: not
    # measured yet)
    error: str | None  # why the run stopped, if it did
    config: SessionConfig  # a copy of the session's config, for the controls to show
    scene_info: SceneInfo  # the scene's sidecar (its experiment's settings)
    twin_world: World | None = None  # the frozen twin's own world, for the film


def robot_preset_settings(settings: dict[str, object], preset: str) -> dict[str, object]:
    """A SessionConfig dump with another robot preset: the robot built anew from it, and the
    sensor and session values any preset sets (the IR rays' inset, order, range, shape; the
    friction cone and substeps) left to it, so that no value of the old era's robot carries
    over as if the user had set it."""
    preset_sensor_keys = {key for p in ROBOT_PRESETS.values() for key in p.get("sensors", {})}
    sensors = settings.get("sensors", {})
    assert isinstance(sensors, dict)
    kept = {key: value for key, value in sensors.items() if key not in preset_sensor_keys}
    own = {key: value for key, value in settings.items() if key not in PRESET_SESSION_KEYS}
    return own | {"robot_preset": preset, "robot": {}, "sensors": kept}


SCENE_FREE = ("scene", "seed", "robots", "robot_preset")  # chosen apart from the scene


def scene_reference(config: SessionConfig, info: SceneInfo) -> SessionConfig:
    """The session a newly chosen scene starts: every default, the scene's experiment
    settings over them, and this session's scene, seed, number of robots and robot era."""
    base = SessionConfig.model_validate({name: getattr(config, name) for name in SCENE_FREE})
    return SessionConfig.model_validate(with_scene_settings(base.model_dump(), info))


def leaves(value: object, path: tuple[str, ...] = ()) -> dict[tuple[str, ...], object]:
    """A nested dump's values by their path of keys."""
    if not isinstance(value, dict):
        return {path: value}
    found: dict[tuple[str, ...], object] = {}
    for key, item in value.items():
        found |= leaves(item, (*path, str(key)))
    return found


def differences(config: SessionConfig, info: SceneInfo) -> list[str]:
    """Every setting in which the session differs from the scene's own (its experiment's
    settings over the defaults), as 'field = now (scene: its value)'. Another rule is said
    once (its rates are its own); a robot with a rule of its own is said once per robot."""
    reference = scene_reference(config, info)
    now, then = leaves(config.model_dump()), leaves(reference.model_dump())
    other_rule = config.controller.rule != reference.controller.rule
    changed = []
    for path in sorted(set(now) | set(then)):
        if path[0] in SCENE_FREE or path[0] == "own_controllers":
            continue
        if path[0] == "controller" and other_rule and path[1] != "rule":
            continue
        if now.get(path) != then.get(path):
            changed.append(f"{'.'.join(path)} = {now.get(path)} (scene: {then.get(path)})")
    changed += [
        f"robot {robot} runs its own {own.rule}" for robot, own in config.own_controllers.items()
    ]
    return changed


def describe(error: Exception) -> str:
    """One line for a user: pydantic's first complaint, or the exception's message."""
    if isinstance(error, ValidationError):
        return first_error_line(error)
    return f"{type(error).__name__}: {error}" if str(error) else type(error).__name__


class SimulationThread(threading.Thread):
    """Runs one Session at a target speed and applies queued commands between steps."""

    def __init__(
        self,
        config: SessionConfig,
        on_message: Callable[[str, MessageKind], None] | None = None,
        twin: bool = False,
    ) -> None:
        """``twin``: run a frozen twin beside the session (app/twin.py; the lab asks for it)."""
        super().__init__(name="letitroll-sim", daemon=True)
        self.session = Session(config)
        # the learner's frozen twin (app/twin.py), or None
        self.twin: Session | None = Session(frozen_config(config)) if twin else None
        self.scene_info = load_scene_info(config.scene)
        self._config = self.session.config.model_copy(deep=True)
        self.on_message = on_message or (lambda message, kind: None)
        self.playing = True
        self.speed = 1.0
        self.error: str | None = None
        self.wall_per_step = 1e-4
        self._world_version = 0
        self._commands: queue.SimpleQueue[tuple[Command, str, Command | None]] = queue.SimpleQueue()
        self._rebuild_lock = threading.Lock()
        self._rebuild_changes: dict[str, object] = {}
        self._stop_event = threading.Event()
        self._rate: deque[tuple[float, float]] = deque()
        self._new_history()
        self._publish()

    # ------------------------------------------------------------- requests
    def submit(self, command: Command, what: str, on_twin: Command | None = None) -> None:
        """Queue ``command(session)`` (and ``on_twin(twin)`` when there is a frozen twin, for
        what acts on the session itself: know nothing, a push); ``what`` names it in the
        message if it fails. Settings reach the twin without it (``twin.follow``)."""
        self._commands.put((command, what, on_twin))

    def set_playing(self, playing: bool) -> None:
        self.submit(lambda session: setattr(self, "playing", playing), "play/pause")

    def set_speed(self, speed: float) -> None:
        self.submit(lambda session: setattr(self, "speed", speed), "speed")

    def step_once(self) -> None:
        """Pause and advance by one control step."""

        def step(session: Session) -> None:
            self.playing = False
            self._advance(1)

        self.submit(step, "single step")

    def reset(self, seed: int | None = None) -> None:
        """Back to the start (same seed when None); clears a stopped run's error."""

        def do_reset(session: Session) -> None:
            session.reset(seed)
            if self.twin is not None:
                self.twin.reset(seed)
            if self.error is not None:  # stopped by an error: a reset starts it again
                self.error, self.playing = None, True
            self._new_history()

        self.submit(do_reset, "reset")

    def rebuild(self, **changes: object) -> None:
        """A new world with some session settings changed (scene, robots); keeps the old one
        running if the new one cannot be built. Requests queued together (a slider dragged
        over many values) build one world, with the latest values."""
        with self._rebuild_lock:
            self._rebuild_changes |= changes

        def do_rebuild(session: Session) -> None:
            with self._rebuild_lock:
                pending, self._rebuild_changes = self._rebuild_changes, {}
            if not pending:  # an earlier queued request built it already
                return
            with_twin = bool(pending.pop("twin", self.twin is not None))
            settings = session.config.model_dump() | pending
            preset = pending.get("robot_preset")
            if isinstance(preset, str) and preset != session.config.robot_preset:
                settings = robot_preset_settings(settings, preset)
            scene = pending.get("scene")
            switched = isinstance(scene, str) and scene != session.config.scene
            info = load_scene_info(str(scene)) if switched else self.scene_info
            if switched and info.recommended:
                settings = with_scene_settings(settings, info)  # as the command line does
            new = Session(SessionConfig.model_validate(settings))
            twin = Session(frozen_config(new.config)) if with_twin else None
            self.session, self._world_version, self.error = new, self._world_version + 1, None
            self.twin, self.scene_info = twin, info
            self._new_history()
            if switched and info.recommended:
                self.on_message(describe_scene_settings(new.config.scene, info), "info")

        self.submit(do_rebuild, "new world")

    def set_twin(self, on: bool) -> None:
        """Run a frozen twin beside the learner, or not: a new world, both from the start."""
        self.rebuild(twin=on)

    def save_snapshot(self, deliver: Callable[[Snapshot], None]) -> None:
        """Take a snapshot between steps (plots and the frozen twin included) and hand it to
        ``deliver``."""

        def take(session: Session) -> None:
            snapshot = session.snapshot(self.history.buffers())
            if self.twin is not None:
                snapshot = snapshot.model_copy(update={"twin": self.twin.snapshot()})
            deliver(snapshot)

        self.submit(take, "save")

    def load_snapshot(self, snapshot: Snapshot, source: str) -> None:
        """Replace the running session by ``snapshot``'s; the old one runs on if it fails."""

        def do_load(session: Session) -> None:
            new = Session.from_snapshot(snapshot)
            twin = None if snapshot.twin is None else Session.from_snapshot(snapshot.twin)
            twin_apart = twin is not None and twin.step_count != new.step_count
            if twin_apart:  # made by hand: the lab keeps the two at one time
                twin = None
            info = load_scene_info(new.config.scene)
            rows = new.recorder.take()
            previous = self.session, self.twin, self._world_version, self.history
            self.session, self._world_version, self.error = new, self._world_version + 1, None
            self.twin = twin
            self._new_history()
            try:
                if snapshot.viewer is not None:
                    self.history.restore(snapshot.viewer)
                elif twin is not None:
                    self.history.feed(joined_rows(rows, twin.recorder.take()), self._status())
                else:
                    self.history.feed(rows, new.status())
            except ValueError:
                self.session, self.twin, self._world_version, self.history = previous
                raise
            self.scene_info = info
            c = new.config
            self.on_message(
                f"loaded {source}: scene {c.scene}, {c.sensors.kind} sensors, "
                f"{c.robots} robot(s), t = {new.time:.1f} s, "
                + (
                    "with its frozen twin"
                    if twin
                    else "its frozen twin left out (at another time)"
                    if twin_apart
                    else "no frozen twin in it"
                ),
                "info",
            )

        self.submit(do_load, f"loading {source}")

    def stop(self) -> None:
        self._stop_event.set()
        self._commands.put((lambda session: None, "stop", None))

    @property
    def pending(self) -> bool:
        """True while queued commands wait to be applied."""
        return not self._commands.empty()

    # ---------------------------------------------------------------- state
    @property
    def layout(self) -> Layout:
        twins = 0 if self.twin is None else self.twin.robot_count
        return Layout(self._world_version, self.session.robot_count, self.session.n_sensors, twins)

    def _new_history(self) -> None:
        s, twins = self.session, self.layout.twins
        spheres = s.robot_count + twins
        self.history = History(spheres, s.n_sensors, N_MOTORS, 2.0 * s.config.robot.radius)
        self.session.recorder.clear()
        if self.twin is not None:
            self.twin.recorder.clear()
        self._rate.clear()

    def _poses(self) -> Poses:
        """The learner's spheres, then the frozen twin's."""
        poses = self.session.poses()
        return poses if self.twin is None else joined_poses(poses, self.twin.poses())

    def _status(self) -> Status:
        """The learner's status, then the frozen twin's, emergence judged against the twin."""
        if self.twin is None:
            return self.session.status()
        return joined_status(self.session, self.twin)

    def _publish(self) -> None:
        """Snapshot the session into a new Frame (read by other threads without locks)."""
        self.frame = Frame(
            layout=self.layout,
            world=self.session.world,
            twin_world=None if self.twin is None else self.twin.world,
            radius=self.session.config.robot.radius,
            poses=self._poses(),
            status=self._status(),
            playing=self.playing and self.error is None,
            speed=self.speed,
            achieved=self._achieved(),
            error=self.error,
            config=self._config,
            scene_info=self.scene_info,
        )

    def _achieved(self) -> float | None:
        if len(self._rate) < 2:
            return None
        (w0, s0), (w1, s1) = self._rate[0], self._rate[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else 0.0

    # -------------------------------------------------------------- running
    def _apply_commands(self, wait: float) -> bool:
        """Apply every queued command, waiting up to ``wait`` s for the first; True if any."""
        applied = False
        while True:
            try:
                if applied or wait <= 0:
                    command, what, on_twin = self._commands.get_nowait()
                else:
                    command, what, on_twin = self._commands.get(timeout=wait)
            except queue.Empty:
                return applied
            applied = True
            layout, history = self.layout, self.history
            try:
                command(self.session)
                if self.twin is not None:
                    follow(self.twin, self.session)  # its settings, frozen
                    if on_twin is not None:
                        on_twin(self.twin)
            except Exception as error:
                self.on_message(f"{what} failed: {describe(error)}", "error")
            if self.layout != layout and self.history is history:
                self._new_history()  # new controller shape: plots start over

    def _advance(self, steps: int) -> None:
        """Advance and feed the history; an exception pauses the run and keeps its message."""
        began = time.perf_counter()
        try:
            self.session.advance(steps)
            if self.twin is not None:
                self.twin.advance(steps)
        except Exception as error:
            self.error = describe(error)
            self.playing = False
            self.on_message(f"the simulation stopped: {self.error}", "error")
            print(f"letitroll serve: the simulation stopped: {self.error}", file=sys.stderr)
            return
        now = time.perf_counter()
        self.wall_per_step = 0.8 * self.wall_per_step + 0.2 * (now - began) / max(steps, 1)
        rows = self.session.recorder.take()
        if self.twin is not None:
            rows = joined_rows(rows, self.twin.recorder.take())
        self.history.feed(rows, self._status())
        self._rate.append((now, self.session.time))
        while len(self._rate) > 2 and now - self._rate[0][0] > RATE_WINDOW:
            self._rate.popleft()

    def _steps_due(self, anchor: tuple[float, float]) -> int:
        """Control steps to run now to keep to the target speed (0: wait)."""
        dt = self.session.config.control_dt
        if self.speed == MAX_SPEED:
            return int(np.clip(MAX_WALL_PER_ADVANCE / self.wall_per_step, 1, 10_000))
        wall0, sim0 = anchor
        behind = sim0 + self.speed * (time.perf_counter() - wall0) - self.session.time
        return int(behind / dt)

    def _backlog_cap(self) -> int:
        """Most steps one call may run: a quarter second of wall time at the target speed."""
        if self.speed == MAX_SPEED:
            return 10_000
        return max(1, round(0.25 * self.speed / self.session.config.control_dt))

    def run(self) -> None:
        anchor = (time.perf_counter(), self.session.time)
        while not self._stop_event.is_set():
            running = self.playing and self.error is None
            applied = self._apply_commands(wait=0.0 if running else 0.05)
            if applied:  # the controls show this copy: commands are all that change it
                self._config = self.session.config.model_copy(deep=True)
            if applied or not running:
                anchor = (time.perf_counter(), self.session.time)
                self._rate.clear()
                self._publish()
                continue
            steps = self._steps_due(anchor)
            if steps <= 0:
                time.sleep(min(0.005, self.session.config.control_dt / self.speed))
                continue
            cap = self._backlog_cap()
            if steps > cap:  # cannot keep up: drop the backlog instead of racing after it
                anchor = (time.perf_counter(), self.session.time)
                steps = cap
            self._advance(steps)
            self._publish()
