"""Videos of a run: MuJoCo's own offscreen renderer, headless, with the camera following the
sphere, encoded as H.264 MP4 by the ffmpeg that ships with imageio-ffmpeg.

Rendering needs an OpenGL context without a screen: EGL (Debian's libegl1 and
libgl1-mesa-dri, which render on the CPU when there is no GPU) or else OSMesa (libosmesa6).
The context is made directly, so it does not matter which MUJOCO_GL mujoco was imported with.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from letitroll.core.files import PART_SUFFIX, part_path

FOLLOW_DISTANCE = 6.0  # diameters from the followed sphere, as the lab's camera
GRID_HALF = 10  # grid lines (one per diameter) drawn this many each side of the sphere
GRID_RGBA = np.array([0.35, 0.37, 0.4, 1.0], dtype=np.float32)
TRAIL_RGBA = np.array([0.92, 0.37, 0.0, 1.0], dtype=np.float32)
TRAIL_FRAMES = 300  # frames of the sphere's recent path drawn on the ground
AZIMUTH, ELEVATION = 233.0, -38.0  # degrees: from the south-west and above, as the lab's
MISSING_RENDERER = (
    "--video needs an OpenGL renderer without a screen: install Debian's libegl1 and "
    "libgl1-mesa-dri (or libosmesa6)"
)


class VideoError(RuntimeError):
    """A video cannot be made here; the message says what to install or change."""


class VideoSettings(BaseModel):
    """How a run is filmed: frames per second and size."""

    model_config = ConfigDict(extra="forbid")

    fps: float = Field(default=30.0, gt=0.0, le=100.0, description="Video frames per second.")
    width: int = Field(default=640, ge=16, le=3840, multiple_of=2, description="Pixels wide.")
    height: int = Field(default=480, ge=16, le=2160, multiple_of=2, description="Pixels high.")

    def steps_per_frame(self, control_dt: float) -> int:
        """Control steps between two frames (at least one)."""
        return max(1, round(1.0 / (self.fps * control_dt)))


def gl_context(width: int, height: int) -> Any:
    """A current offscreen OpenGL context: EGL first, then OSMesa; VideoError if neither."""
    problems = []
    for backend in ("egl", "osmesa"):
        try:
            if backend == "egl":
                from mujoco.egl import GLContext
            else:
                from mujoco.osmesa import GLContext
            context = GLContext(width, height)
            context.make_current()
            return context
        except Exception as error:  # a missing library shows up as any of several errors
            problems.append(f"{backend}: {type(error).__name__}")
    raise VideoError(f"{MISSING_RENDERER} ({', '.join(problems)})")


class FollowCamera:
    """Renders frames of a model with a free camera looking at one body from a fixed angle."""

    def __init__(self, model: mujoco.MjModel, settings: VideoSettings, body: int, radius: float):
        self.model, self.settings, self.body = model, settings, body
        self.context = gl_context(settings.width, settings.height)
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, settings.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, settings.height)
        self.scene = mujoco.MjvScene(model, maxgeom=10_000)
        self.render_context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.render_context)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.distance = FOLLOW_DISTANCE * 2.0 * radius
        self.camera.azimuth, self.camera.elevation = AZIMUTH, ELEVATION
        self.option = mujoco.MjvOption()
        self.option.geomgroup[:] = 1  # the internal masses too (their group rays ignore)
        self.radius = radius
        self.trail: list[np.ndarray] = []
        self.viewport = mujoco.MjrRect(0, 0, settings.width, settings.height)
        self.pixels = np.empty((settings.height, settings.width, 3), dtype=np.uint8)

    def frame(self, data: mujoco.MjData) -> np.ndarray:
        """The picture of ``data`` now (height, width, 3) uint8, top row first."""
        centre = data.xpos[self.body].copy()
        self.camera.lookat[:] = centre
        mujoco.mjv_updateScene(
            self.model, data, self.option, None, self.camera, mujoco.mjtCatBit.mjCAT_ALL,
            self.scene,
        )  # fmt: skip
        self._decorate(centre)
        mujoco.mjr_render(self.viewport, self.scene, self.render_context)
        mujoco.mjr_readPixels(self.pixels, None, self.viewport, self.render_context)
        return self.pixels[::-1]

    def _decorate(self, centre: np.ndarray) -> None:
        """A ground grid around the sphere (rolling shows against it) and its recent path."""
        ground = centre[2] - self.radius + 0.025  # the soft contact lets it sink 2 cm
        diameter = 2.0 * self.radius
        base = np.floor(centre[:2] / diameter) * diameter
        ends = (base[:, None] + diameter * np.array([-GRID_HALF, GRID_HALF])).T  # (2, 2)
        for k in range(-GRID_HALF, GRID_HALF + 1):
            x, y = base + k * diameter
            self._line((x, ends[0, 1], ground), (x, ends[1, 1], ground), GRID_RGBA, 1.0)
            self._line((ends[0, 0], y, ground), (ends[1, 0], y, ground), GRID_RGBA, 1.0)
        self.trail = [*self.trail[-(TRAIL_FRAMES - 1) :], centre]
        for a, b in zip(self.trail[:-1], self.trail[1:], strict=True):
            self._line((a[0], a[1], ground), (b[0], b[1], ground), TRAIL_RGBA, 3.0)

    def _line(self, a: tuple, b: tuple, rgba: np.ndarray, width: float) -> None:
        scene = self.scene
        if scene.ngeom >= scene.maxgeom:
            return
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3),
                            np.eye(3).ravel(), rgba)  # fmt: skip
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_LINE, width, np.array(a), np.array(b))
        scene.ngeom += 1

    def close(self) -> None:
        self.render_context.free()
        self.context.free()


class VideoWriter:
    """Frames in, an MP4 (H.264, yuv420p) out; the file appears whole when ``close`` is
    called, and a writer abandoned by an exception leaves only its ``*.part`` file removed."""

    def __init__(self, path: Path, settings: VideoSettings, fps: float) -> None:
        try:
            import imageio_ffmpeg
        except ImportError:
            raise VideoError("--video needs imageio-ffmpeg (pip install imageio-ffmpeg)") from None
        self.path, self.temporary = path, part_path(path).with_suffix(PART_SUFFIX + ".mp4")
        self.frames = 0
        self._writer = imageio_ffmpeg.write_frames(
            str(self.temporary), (settings.width, settings.height),
            fps=fps,  # pyright: ignore[reportArgumentType] - typed int, ffmpeg takes 33.33
            codec="libx264",
            pix_fmt_in="rgb24", pix_fmt_out="yuv420p", macro_block_size=2, quality=7,
            ffmpeg_log_level="error",
        )  # fmt: skip
        self._writer.send(None)  # start ffmpeg

    def add(self, frame: np.ndarray) -> None:
        self._writer.send(np.ascontiguousarray(frame))
        self.frames += 1

    def close(self) -> None:
        """Finish the file and put it in place."""
        self._writer.close()
        os.replace(self.temporary, self.path)

    def abandon(self) -> None:
        with contextlib.suppress(Exception):
            self._writer.close()
        with contextlib.suppress(OSError):
            self.temporary.unlink()


@contextlib.contextmanager
def filming(
    path: Path, model: mujoco.MjModel, settings: VideoSettings, fps: float, body: int,
    radius: float,
) -> Iterator[tuple[FollowCamera, VideoWriter]]:  # fmt: skip
    """A camera and a writer for one video; the MP4 is in place when the block ends."""
    camera = FollowCamera(model, settings, body, radius)
    writer = None
    try:
        writer = VideoWriter(path, settings, fps)
        yield camera, writer
        writer.close()
    except BaseException:
        if writer is not None:
            writer.abandon()
        raise
    finally:
        camera.close()
