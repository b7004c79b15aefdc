"""Videos of a run: MuJoCo's own offscreen renderer, headless, with the camera following the
sphere, encoded as H.264 MP4 by the ffmpeg that ships with imageio-ffmpeg.

Rendering needs an OpenGL context without a screen: EGL (Debian's libegl1 and
libgl1-mesa-dri, which render on the CPU when there is no GPU) or else OSMesa (libosmesa6).
The context is made directly, so it does not matter which MUJOCO_GL mujoco was imported with.

The camera draws its own copy of the model (``film_model``): walls see-through, terrain
coloured by height, the cheap renderer settings measured below; the copy is never stepped,
so the physics is the scene's. Before each frame it climbs if a wall or a hill would come
between it and the sphere (``FollowCamera.aim``).
"""

from __future__ import annotations

import contextlib
import copy
import itertools
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from .errors import VideoError
from .files import PART_SUFFIX, part_path
from .world.appearance import plain_colour
from .world.terrain import HeightMap, relief_colour

FOLLOW_DISTANCE = 6.0  # diameters from the followed sphere, as the lab's camera
GRID_HALF = 10  # grid lines (one per diameter) drawn this many each side of the sphere
GRID_RGBA = np.array([0.35, 0.37, 0.4, 1.0], dtype=np.float32)
TRAIL_RGBA = np.array([0.92, 0.37, 0.0, 1.0], dtype=np.float32)
TRAIL_FRAMES = 300  # frames of the sphere's recent path drawn on the ground
TRAIL_STRIDE = 2  # one trail segment every this many frames
AZIMUTH, ELEVATION = 233.0, -38.0  # degrees: from the south-west and above, as the lab's
# When a wall or a hill is in the way the camera climbs through these elevations (degrees;
# straight down last) and comes back down EASE_DEGREES a frame once the view is clear.
ELEVATIONS = (ELEVATION, -48.0, -58.0, -68.0, -78.0, -89.0)
EASE_DEGREES = 0.5
RIM, RIM_ANGLES = 1.1, np.radians(np.arange(0, 360, 45))  # rays past the sphere's outline
RAY_GROUPS = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)  # what hides the sphere: not its masses
WALL_ALPHA = 0.35  # walls and obstacles see-through, as the lab draws them
WALL_GLOW = 0.2  # emission of a wall's material
RELIEF_GRID_HALF = 6  # on a relief, grid lines this many diameters each side of the sphere
RELIEF_GRID_RGBA = np.array([0.15, 0.2, 0.15, 1.0], dtype=np.float32)
COMPANION_RGB = np.array([0.35, 0.35, 0.4], dtype=np.float32)  # another world's spheres: grey
COMPANION_ALPHA = 0.25  # and fainter, as the lab draws a frozen twin
FLOOR_SHADE = 0.85  # a floor in plain colour, a little darker: lit from above it looks white
FLOOR_SPECULAR = 0.1
LINE, ZERO, EYE = mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.eye(3).ravel()
UP = np.array([0.0, 0.0, 1.0])
LIFT = 0.03  # lines drawn this far above the relief so the surface does not swallow them
# Rendering on the CPU (Mesa's llvmpipe), at 640x480 in the corridor (ms a frame, shared
# 2-core machine): as MuJoCo's defaults (4 samples, shadows of 4096 pixels, reflections,
# skybox) 100-150; without shadows 45-50; also without multisampling 25; with none of them
# 10-15. Shadows are also what speckled the wall tops, so films go without them. EGL and
# OSMesa are both Mesa's llvmpipe here: 12.2 and 11.1 ms of CPU a frame with these settings,
# 167 and 157 with the defaults. Two threads rendering at once were no faster than one
# (llvmpipe already rasterises on both cores), so frames are rendered one after another.
RENDER_FLAGS_OFF = (
    mujoco.mjtRndFlag.mjRND_SHADOW,
    mujoco.mjtRndFlag.mjRND_REFLECTION,
    mujoco.mjtRndFlag.mjRND_SKYBOX,
)
# libx264, ffmpeg's CPU in ms a frame and kB a frame, 640x480: on 200 frames of the corridor
# as rendered before: CRF 15 preset medium (before) 14.6, 6.0; CRF 23 medium 13.4, 3.8;
# CRF 23 veryfast 6.4, 4.5; CRF 23 ultrafast 3.0, 15.3. On the see-through corridor at 25
# frames/s: CRF 23 veryfast 8.4, 6.5 (7.6 on one thread); superfast 5.5, 14.5. Veryfast
# halves the cost at the same size; CRF 23 (x264's default) keeps a minute of the corridor
# under 10 MB; one thread leaves the other core to the renderer and wastes no CPU on sync.
ENCODER_OPTIONS = ["-preset", "veryfast", "-crf", "23", "-threads", "1"]
MISSING_RENDERER = (
    "--video needs an OpenGL renderer without a screen: install Debian's libegl1 and "
    "libgl1-mesa-dri (or libosmesa6)"
)


class VideoSettings(BaseModel):
    """How a run is filmed: frames per second and size."""

    model_config = ConfigDict(extra="forbid")

    fps: float = Field(default=25.0, gt=0.0, le=100.0, description="Video frames per second.")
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


def film_model(model: mujoco.MjModel, relief: HeightMap | None) -> mujoco.MjModel:
    """A copy of ``model`` for filming only (its physics is never stepped): walls and other
    obstacles see-through as in the lab, heightfield tiles coloured by their height, floors in
    one colour as the lab draws them (a textured floor costs 4-5 ms a frame) and no
    multisampling (see ``RENDER_FLAGS_OFF``)."""
    film = copy.deepcopy(model)
    film.vis.quality.offsamples = 0
    G = mujoco.mjtGeom
    for geom in range(film.ngeom):
        kind = int(film.geom_type[geom])
        if int(film.geom_bodyid[geom]) != 0:
            continue
        rgba = plain_colour(film, geom)
        material = int(film.geom_matid[geom])
        if kind == G.mjGEOM_PLANE and material >= 0:  # FollowCamera's grid shows the motion
            film.mat_texid[material] = -1
            film.mat_rgba[material] = rgba * [FLOOR_SHADE, FLOOR_SHADE, FLOOR_SHADE, 1.0]
            film.mat_specular[material] = FLOOR_SPECULAR  # no glare of the headlight
            continue
        if kind == G.mjGEOM_PLANE:
            continue
        elif kind == G.mjGEOM_HFIELD:
            if relief is None:
                continue
            field = int(film.geom_dataid[geom])
            adr, count = (
                int(film.hfield_adr[field]),
                int(film.hfield_nrow[field] * film.hfield_ncol[field]),
            )
            top = float(film.hfield_size[field][2])
            mean = float(film.hfield_data[adr : adr + count].mean()) * top + film.geom_pos[geom][2]
            rgba[:3] = relief_colour(relief.level(mean))
        elif material >= 0:  # a wall: its sides face away from the sun, so it glows a little
            film.mat_rgba[material, 3] = min(float(film.mat_rgba[material, 3]), WALL_ALPHA)
            film.mat_emission[material] = max(float(film.mat_emission[material]), WALL_GLOW)
            continue
        else:
            rgba[3] = min(float(rgba[3]), WALL_ALPHA)
        film.geom_matid[geom] = -1
        film.geom_rgba[geom] = rgba
    return film


@dataclass(frozen=True)
class Companion:
    """Another world filmed beside the followed one (the lab's frozen twin): its model, its
    data posed for the frame, and where it is drawn from where it is (3,)."""

    model: mujoco.MjModel
    data: mujoco.MjData
    offset: np.ndarray
    label: str = ""  # written beside each of its spheres
    spheres: tuple[int, ...] = ()  # the body ids of its spheres, whose shells carry the label


class FollowCamera:
    """Renders frames of a model with a free camera looking at one body from a fixed
    direction, raised whenever a wall or hill would come between it and the body."""

    def __init__(self, model: mujoco.MjModel, settings: VideoSettings, body: int, radius: float):
        self.settings, self.body = settings, body
        self.relief = HeightMap.of(model)
        self.model = film_model(model, self.relief)
        planes = (self.model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE) & (
            self.model.geom_bodyid == 0
        )
        infinite = (self.model.geom_size[:, 0] <= 0) | (self.model.geom_size[:, 1] <= 0)
        self.floors = set(np.flatnonzero(planes & infinite).tolist())
        self.context = gl_context(settings.width, settings.height)
        self.model.vis.global_.offwidth = max(self.model.vis.global_.offwidth, settings.width)
        self.model.vis.global_.offheight = max(self.model.vis.global_.offheight, settings.height)
        self.scene = mujoco.MjvScene(self.model, maxgeom=10_000)
        for flag in RENDER_FLAGS_OFF:
            self.scene.flags[flag] = 0
        self.render_context = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.render_context)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.distance = FOLLOW_DISTANCE * 2.0 * radius
        self.camera.azimuth, self.camera.elevation = AZIMUTH, ELEVATION
        self.option = mujoco.MjvOption()
        self.option.geomgroup[:] = 1  # the internal masses too (their group rays ignore)
        self.perturb = mujoco.MjvPerturb()  # nothing is perturbed: mjv_addGeoms wants one
        self.radius = radius
        self.trail: list[np.ndarray] = []
        self.viewport = mujoco.MjrRect(0, 0, settings.width, settings.height)
        self.pixels = np.empty((settings.height, settings.width, 3), dtype=np.uint8)
        self._hit = np.zeros(1, dtype=np.int32)

    def position(self, centre: np.ndarray, elevation: float | None = None) -> np.ndarray:
        """Where the camera is when it looks at ``centre`` (from the current elevation)."""
        azimuth = np.radians(self.camera.azimuth)
        tilt = np.radians(self.camera.elevation if elevation is None else elevation)
        forward = np.array([np.cos(tilt) * np.cos(azimuth), np.cos(tilt) * np.sin(azimuth),
                            np.sin(tilt)])  # fmt: skip
        return centre - self.camera.distance * forward

    def clear(self, data: mujoco.MjData, centre: np.ndarray, elevation: float) -> bool:
        """Whether nothing but the body itself lies between the camera at ``elevation`` and
        the body's centre or a ring just outside its silhouette (rays of mj_ray, groups 0-2)."""
        eye = self.position(centre, elevation)
        view = centre - eye
        view /= np.linalg.norm(view)
        side = np.cross(view, [0.0, 0.0, 1.0])
        side /= max(float(np.linalg.norm(side)), 1e-9)
        up = np.cross(side, view)
        rim = RIM * self.radius
        for offset in (
            np.zeros(3),
            *(rim * (np.cos(a) * side + np.sin(a) * up) for a in RIM_ANGLES),
        ):
            start = centre + offset
            ray = eye - start
            length = float(np.linalg.norm(ray))
            distance = mujoco.mj_ray(self.model, data, start, ray / length, RAY_GROUPS, True,
                                     self.body, self._hit)  # fmt: skip
            if 0.0 <= distance < length:
                return False
        return True

    def aim(self, data: mujoco.MjData, centre: np.ndarray) -> None:
        """Look at ``centre`` from the shallowest elevation with a clear view; climb at once
        when the view is blocked, come down a few degrees a frame once it is clear again."""
        wanted = next((e for e in ELEVATIONS if self.clear(data, centre, e)), ELEVATIONS[-1])
        if wanted <= self.camera.elevation:
            self.camera.elevation = wanted
        else:
            eased = min(wanted, self.camera.elevation + EASE_DEGREES)
            if self.clear(data, centre, eased):
                self.camera.elevation = eased
        self.camera.lookat[:] = centre

    def frame(self, data: mujoco.MjData, companions: Sequence[Companion] = ()) -> np.ndarray:
        """The picture of ``data`` now (height, width, 3) uint8, top row first, with the
        moving bodies of each companion world drawn in grey beside it."""
        centre = data.xpos[self.body].copy()
        self.aim(data, centre)
        mujoco.mjv_updateScene(
            self.model, data, self.option, None, self.camera, mujoco.mjtCatBit.mjCAT_ALL,
            self.scene,
        )  # fmt: skip
        for companion in companions:
            self._add_companion(companion)
        self._floor_under(centre)
        self._decorate(centre)
        mujoco.mjr_render(self.viewport, self.scene, self.render_context)
        mujoco.mjr_readPixels(self.pixels, None, self.viewport, self.render_context)
        return self.pixels[::-1]

    def _add_companion(self, companion: Companion) -> None:
        """Add the moving bodies (spheres and masses) of another world, shifted by its
        offset and greyed: its floor and walls are this world's own, drawn once."""
        first = self.scene.ngeom
        mujoco.mjv_addGeoms(
            companion.model, companion.data, self.option, self.perturb,
            int(mujoco.mjtCatBit.mjCAT_DYNAMIC), self.scene,
        )  # fmt: skip
        for k in range(first, self.scene.ngeom):
            geom = self.scene.geoms[k]
            geom.pos[:] = geom.pos + companion.offset
            geom.rgba[:3] = COMPANION_RGB
            geom.rgba[3] = min(float(geom.rgba[3]), COMPANION_ALPHA)
            if companion.label and self._is_shell(companion, geom):
                geom.label = companion.label

    @staticmethod
    def _is_shell(companion: Companion, geom: Any) -> bool:
        """Whether a scene geom is the shell of one of the companion's spheres."""
        if geom.objtype != mujoco.mjtObj.mjOBJ_GEOM or geom.type != mujoco.mjtGeom.mjGEOM_SPHERE:
            return False
        return int(companion.model.geom_bodyid[geom.objid]) in companion.spheres

    def _floor_under(self, centre: np.ndarray) -> None:
        """Draw an infinite floor under the sphere: MuJoCo draws it as a square of finite
        size around its own origin, so tens of metres out the sphere rolled over plain
        background. The floor is one colour (``film_model``), so moving it shows nothing."""
        for k in range(self.scene.ngeom):
            geom = self.scene.geoms[k]
            if geom.objtype == mujoco.mjtObj.mjOBJ_GEOM and geom.objid in self.floors:
                geom.pos[:2] = centre[:2]

    def _decorate(self, centre: np.ndarray) -> None:
        """A ground grid around the sphere (rolling shows against it; on a relief it follows
        the surface) and the sphere's recent path on the ground."""
        self.trail = [*self.trail[-(TRAIL_FRAMES - 1) :], centre]
        path = np.array(self.trail[::-TRAIL_STRIDE][::-1])  # every few frames, newest last
        if self.relief is not None:
            for a, b in self.relief.grid_lines(centre, RELIEF_GRID_HALF) + UP * LIFT:
                self._line(a, b, RELIEF_GRID_RGBA, 1.0)
            path[:, 2] = self.relief.at(path[:, 0], path[:, 1]) + 2 * LIFT
        else:
            ground = centre[2] - self.radius + 0.025  # the soft contact lets it sink 2 cm
            diameter = 2.0 * self.radius
            base = np.floor(centre[:2] / diameter) * diameter
            ends = (base[:, None] + diameter * np.array([-GRID_HALF, GRID_HALF])).T  # (2, 2)
            for k in range(-GRID_HALF, GRID_HALF + 1):
                x, y = base + k * diameter
                self._line((x, ends[0, 1], ground), (x, ends[1, 1], ground), GRID_RGBA, 1.0)
                self._line((ends[0, 0], y, ground), (ends[1, 0], y, ground), GRID_RGBA, 1.0)
            path[:, 2] = ground
        for a, b in itertools.pairwise(path):
            self._line(a, b, TRAIL_RGBA, 3.0)

    def _line(self, a: Any, b: Any, rgba: np.ndarray, width: float) -> None:
        scene = self.scene
        if scene.ngeom >= scene.maxgeom:
            return
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, LINE, ZERO, ZERO, EYE, rgba)
        mujoco.mjv_connector(geom, LINE, width, np.asarray(a, dtype=float),
                             np.asarray(b, dtype=float))  # fmt: skip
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
            pix_fmt_in="rgb24", pix_fmt_out="yuv420p", macro_block_size=2,
            quality=None,  # pyright: ignore[reportArgumentType] - the CRF is in ENCODER_OPTIONS
            output_params=ENCODER_OPTIONS, ffmpeg_log_level="error",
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
