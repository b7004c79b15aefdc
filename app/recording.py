"""The lab's Record button: what the viewers saw, from the press until stopped, as an MP4.

While recording, the publisher keeps the whole generalised position of every published frame
(30 a second of wall time, a few hundred bytes each), so recording costs the running lab next
to nothing. Stopping renders those poses offscreen (core.experiments.video's camera, in a
thread of its own) and hands the MP4 to the person who stopped it as a download.
"""

from __future__ import annotations

import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from ..core.video import Companion, VideoError, VideoSettings, filming
from ..core.world.build import World
from .sim_thread import MessageKind
from .twin import TWIN_LABEL

FPS = 30.0  # the publisher's pose rate: one frame per published frame
MAX_FRAMES = int(FPS * 600)  # ten minutes; a longer recording stops by itself


class RenderClock:
    """How far a render is and how long the rest will take at the pace so far, as a status
    line every ``interval`` wall seconds (None in between)."""

    def __init__(self, total: int, interval: float = 2.0) -> None:
        self.total, self.interval = total, interval
        self.started = self.last = time.perf_counter()

    def tick(self, done: int) -> str | None:
        now = time.perf_counter()
        if now - self.last < self.interval or done >= self.total:
            return None
        self.last = now
        left = (self.total - done) * (now - self.started) / done
        return f"rendering the video: {100 * done // self.total}%, about {left:.0f} s left"


def pose(model: mujoco.MjModel, data: mujoco.MjData, qpos: np.ndarray) -> None:
    """Put ``data`` in the pose ``qpos`` with everything the renderer reads computed, as it is
    for ``run --video`` after a step (mj_forward; with mj_kinematics and mj_camlight alone,
    frames far from the origin lost the lit floor and its grid)."""
    data.qpos[:] = qpos
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)


class FilmRecorder:
    """Keeps poses while recording; ``stop`` renders them into an MP4 in the background."""

    def __init__(
        self,
        note: Callable[[str, MessageKind], None],
        radius: float = 0.5,
        progress: Callable[[str | None], None] | None = None,
    ) -> None:
        """``note`` says news and failures; ``progress`` shows how far a render is, in one
        notice that it updates (None: the render is over, the notice goes)."""
        self.note = note
        self.progress = progress or (lambda line: None if line is None else note(line, "info"))
        self.radius = radius
        self.world: World | None = None
        self.twin: tuple[World, np.ndarray] | None = None  # a frozen twin's world and offset
        self.frames: list[np.ndarray] = []
        self.recording = False
        self.rendering = False

    def start(
        self, world: World, radius: float, twin: tuple[World, np.ndarray] | None = None
    ) -> None:
        """Record ``world``'s poses (and ``twin``: a frozen twin's world, drawn at its offset
        from where it is, whose qpos follows the learner's in every recorded pose)."""
        self.world, self.radius, self.frames, self.recording = world, radius, [], True
        self.twin = twin

    def add(self, world: World, qpos: np.ndarray | None) -> None:
        """One published frame; a new world or too long a recording stops it."""
        if not self.recording or qpos is None:
            return
        if world is not self.world:
            self.recording = False
            self.note(
                "recording stopped: the world was rebuilt (press the button for the MP4)", "info"
            )
            return
        self.frames.append(qpos.copy())
        if len(self.frames) >= MAX_FRAMES:
            self.recording = False
            self.note(f"recording stopped after {MAX_FRAMES / FPS / 60:g} minutes", "info")

    @property
    def seconds(self) -> float:
        return len(self.frames) / FPS

    def stop(self, deliver: Callable[[str, bytes], None]) -> None:
        """Stop recording and render in a background thread; ``deliver(name, mp4)``."""
        self.recording = False
        frames, world, twin = self.frames, self.world, self.twin
        self.frames = []
        if not frames or world is None:
            self.note("nothing recorded yet", "error")
            return
        self.rendering = True
        thread = threading.Thread(
            target=self._render, args=(frames, world, twin, deliver), name="letitroll-video",
            daemon=True,
        )  # fmt: skip
        thread.start()

    def _render(
        self,
        frames: list[np.ndarray],
        world: World,
        twin: tuple[World, np.ndarray] | None,
        deliver: Callable[[str, bytes], None],
    ) -> None:
        try:
            data = mujoco.MjData(world.model)
            nq = world.model.nq
            companion = None
            if twin is not None:
                model = twin[0].model
                spheres = tuple(int(b) for b in twin[0].body_ids)
                companion = Companion(model, mujoco.MjData(model), twin[1], TWIN_LABEL, spheres)
            body = int(world.body_ids[0])
            with tempfile.TemporaryDirectory() as folder:
                path = Path(folder) / "recording.mp4"
                settings = VideoSettings()
                with filming(path, world.model, settings, FPS, body, self.radius) as (
                    camera,
                    writer,
                ):
                    clock = RenderClock(len(frames))
                    self.progress(f"rendering the video of {len(frames) / FPS:.1f} s")
                    for index, qpos in enumerate(frames):
                        pose(world.model, data, qpos[:nq])
                        beside = ()
                        if companion is not None and len(qpos) == nq + companion.model.nq:
                            pose(companion.model, companion.data, qpos[nq:])
                            beside = (companion,)
                        writer.add(camera.frame(data, beside))
                        line = clock.tick(index + 1)
                        if line is not None:
                            self.progress(line)
                deliver(f"letitroll-{len(frames) / FPS:.0f}s.mp4", path.read_bytes())
            self.note(f"the video of {len(frames) / FPS:.1f} s is ready (downloaded)", "info")
        except VideoError as error:
            self.note(str(error), "error")
        except Exception as error:  # a failed render must not take the lab down
            self.note(f"the video failed: {type(error).__name__}: {error}", "error")
        finally:
            self.progress(None)
            self.rendering = False
