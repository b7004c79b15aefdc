"""What the film shows: the sphere in every frame of a corridor run (no wall between it and
the camera, checked by segmentation rendering and by a ray from the camera), walls
see-through, and the relief coloured by height; the physics model is never touched."""

from __future__ import annotations

import threading
from pathlib import Path

import mujoco
import numpy as np
import pytest

from letitroll.app.recording import FilmRecorder
from letitroll.app.twin import frozen_config
from letitroll.core import video
from letitroll.core.config import SessionConfig
from letitroll.core.session.session import Session
from letitroll.core.world.build import World
from letitroll.core.world.terrain import HeightMap

G = mujoco.mjtGeom
SEGMENT = (mujoco.mjtRndFlag.mjRND_SEGMENT, mujoco.mjtRndFlag.mjRND_IDCOLOR)


def corridor_session() -> Session:
    """The corridor with its experiment's settings: IR sensors and InvertMotorNStep, the
    sphere goes round along the walls."""
    return Session(
        SessionConfig.model_validate(
            {"scene": "corridor", "seed": 3, "sensors": {"kind": "ir"},
             "controller": {"rule": "invertmotornstep"}}
        )
    )  # fmt: skip


def obstacles(model: mujoco.MjModel) -> np.ndarray:
    """The world's geoms that are neither floor nor terrain: the walls."""
    static = model.geom_bodyid == 0
    kinds = (model.geom_type != G.mjGEOM_PLANE) & (model.geom_type != G.mjGEOM_HFIELD)
    return np.flatnonzero(static & kinds)


def shell_geom(model: mujoco.MjModel, body: int) -> int:
    (shell,) = np.flatnonzero((model.geom_bodyid == body) & (model.geom_type == G.mjGEOM_SPHERE))
    return int(shell)


def shell_pixels(camera: video.FollowCamera, data: mujoco.MjData, walls: bool) -> int:
    """Pixels of the shell in a segmentation rendering from the camera as it stands, with the
    walls drawn (as opaque as any geom in segmentation) or left out."""
    model, scene = camera.model, camera.scene
    option = mujoco.MjvOption()
    option.geomgroup[:] = 1
    hidden = obstacles(model)
    groups = model.geom_group[hidden].copy()
    if not walls:
        model.geom_group[hidden] = 5
        option.geomgroup[5] = 0
    for flag in SEGMENT:
        scene.flags[flag] = 1
    try:
        mujoco.mjv_updateScene(model, data, option, None, camera.camera,
                               mujoco.mjtCatBit.mjCAT_ALL, scene)  # fmt: skip
        mujoco.mjr_render(camera.viewport, scene, camera.render_context)
        pixels = np.empty_like(camera.pixels)
        mujoco.mjr_readPixels(pixels, None, camera.viewport, camera.render_context)
    finally:
        for flag in SEGMENT:
            scene.flags[flag] = 0
        model.geom_group[hidden] = groups
    rgb = pixels.astype(np.int64)
    ids = rgb[..., 0] + rgb[..., 1] * 256 + rgb[..., 2] * 65536 - 1
    shell = shell_geom(model, camera.body)
    owners = np.array([
        scene.geoms[i].objid if scene.geoms[i].objtype == mujoco.mjtObj.mjOBJ_GEOM else -1
        for i in range(scene.ngeom)
    ] + [-1])  # fmt: skip
    return int((owners[np.where(ids >= 0, ids, scene.ngeom)] == shell).sum())


def first_hit_from_camera(camera: video.FollowCamera, data: mujoco.MjData) -> int:
    """The geom a ray from the rendered camera's eye towards the sphere's centre hits first."""
    eye = (np.array(camera.scene.camera[0].pos) + np.array(camera.scene.camera[1].pos)) / 2
    centre = data.xpos[camera.body]
    hit = np.zeros(1, dtype=np.int32)
    direction = (centre - eye) / np.linalg.norm(centre - eye)
    mujoco.mj_ray(camera.model, data, eye, direction, None, True, -1, hit)
    return int(hit[0])


@pytest.mark.slow  # its processes start in helpers, or it films: not derived
def test_the_sphere_is_in_view_in_every_frame_of_a_corridor_run() -> None:
    session = corridor_session()
    settings = video.VideoSettings(width=320, height=240)
    camera = video.FollowCamera(session.model, settings, int(session.world.body_ids[0]), 0.5)
    shell = shell_geom(camera.model, camera.body)
    raised = 0
    try:
        for second in range(90):
            session.advance(round(1.0 / session.config.control_dt))
            picture = camera.frame(session.data)
            raised += camera.camera.elevation < video.ELEVATION
            assert picture.std() > 5, "a picture, not a blank frame"
            assert first_hit_from_camera(camera, session.data) == shell, f"at {second + 1} s"
            seen = shell_pixels(camera, session.data, walls=True)
            alone = shell_pixels(camera, session.data, walls=False)
            assert alone > 500, f"the sphere fills part of the frame at {second + 1} s"
            assert seen >= 0.97 * alone, f"a wall hides {1 - seen / alone:.0%} at {second + 1} s"
    finally:
        camera.close()
    assert raised > 0, "the run passes places where the default view is blocked"


def test_the_film_model_has_see_through_walls_and_leaves_the_physics_alone() -> None:
    session = corridor_session()
    before = session.model.geom_rgba.copy(), session.model.mat_rgba.copy()
    film = video.film_model(session.model, HeightMap.of(session.model))
    walls = obstacles(film)
    materials = film.geom_matid[walls]
    alpha = np.where(materials >= 0, film.mat_rgba[materials, 3], film.geom_rgba[walls, 3])
    assert len(walls) == 192 and (alpha <= video.WALL_ALPHA).all()
    np.testing.assert_array_equal(session.model.geom_rgba, before[0])
    np.testing.assert_array_equal(session.model.mat_rgba, before[1])
    np.testing.assert_array_equal(film.geom_size, session.model.geom_size)


def test_the_basin_is_coloured_dark_at_the_bottom_and_light_at_the_rim() -> None:
    session = Session(SessionConfig(scene="basin"))
    relief = HeightMap.of(session.model)
    assert relief is not None and relief.high - relief.low == pytest.approx(
        2.0 * 1.2**2, abs=0.01
    )  # flat past 12
    assert relief.at(np.array([0.0, 7.0]), np.array([0.0, 0.0])) == pytest.approx(
        [0.0, 2.0 * 0.7**2], abs=0.01
    )  # the bowl: depth * (r / radius)^2
    film = video.film_model(session.model, relief)
    tiles = np.flatnonzero(film.geom_type == G.mjGEOM_HFIELD)
    brightness = film.geom_rgba[tiles, :3].sum(axis=1)
    distance = np.linalg.norm(film.geom_pos[tiles, :2], axis=1)
    centre, rim = brightness[distance < 2].mean(), brightness[(distance > 8) & (distance < 11)]
    assert (rim > centre + 0.3).all()
    assert len(np.unique(np.round(brightness, 3))) > 10  # many shades, not one green field


def test_grid_lines_follow_the_surface() -> None:
    session = Session(SessionConfig(scene="hills"))
    relief = HeightMap.of(session.model)
    assert relief is not None
    segments = relief.grid_lines(np.array([5.0, 5.0]), 4.0)
    ends = segments.reshape(-1, 3)
    np.testing.assert_allclose(ends[:, 2], relief.at(ends[:, 0], ends[:, 1]))
    assert np.ptp(ends[:, 2]) > 0.5  # across a well: the lines go down and up again
    assert HeightMap.of(corridor_session().model) is None  # a flat world has no relief


def test_a_frozen_twin_is_filmed_grey_and_labelled_beside_the_learner() -> None:
    """The lab's Record films the frozen twin's world too: each of its moving geoms once, at
    the lab's offset, grey and faint, its shell labelled; the learner's picture is unchanged
    where the twin is not."""
    config = SessionConfig(seed=1)
    learner, twin = Session(config), Session(frozen_config(config))
    offset = np.array([0.0, 2.5, 0.0])  # the lab's lane on an open floor (2.5 diameters)
    spheres = tuple(int(b) for b in twin.world.body_ids)
    companion = video.Companion(twin.model, twin.data, offset, "frozen twin", spheres)
    settings = video.VideoSettings(width=320, height=240)
    camera = video.FollowCamera(learner.model, settings, int(learner.world.body_ids[0]), 0.5)
    try:
        mujoco.mj_forward(learner.model, learner.data)
        mujoco.mj_forward(twin.model, twin.data)
        alone = camera.frame(learner.data).copy()
        learner_geoms = camera.scene.ngeom
        beside = camera.frame(learner.data, (companion,)).copy()
        added = [camera.scene.geoms[k] for k in range(camera.scene.ngeom)]
    finally:
        camera.close()
    moving = np.flatnonzero(twin.model.body_rootid[twin.model.geom_bodyid] != 0)
    theirs = [g for g in added if g.objtype == mujoco.mjtObj.mjOBJ_GEOM and g.label]
    greyed = [g for g in added if np.allclose(g.rgba[:3], video.COMPANION_RGB)]
    assert len(greyed) == len(moving), "every moving geom of the twin, once"
    for geom in greyed:
        np.testing.assert_allclose(geom.pos, twin.data.geom_xpos[geom.objid] + offset, atol=1e-6)
        assert geom.rgba[3] <= video.COMPANION_ALPHA
    assert [g.objid for g in theirs] == [shell_geom(twin.model, spheres[0])]
    assert camera.scene.ngeom > learner_geoms
    changed = np.abs(alone.astype(int) - beside.astype(int)).sum(axis=-1) > 30
    assert changed.sum() > 500, "the twin fills part of the frame"
    columns = np.nonzero(changed)[1]
    assert columns.mean() > settings.width / 2, "drawn aside, towards +y, not over the learner"


def first_picture(mp4: bytes, folder: Path) -> np.ndarray:
    """The first frame of an MP4, decoded by the ffmpeg that encoded it (height, width, 3)."""
    import imageio_ffmpeg

    path = folder / f"film-{len(list(folder.iterdir()))}.mp4"
    path.write_bytes(mp4)
    frames = imageio_ffmpeg.read_frames(str(path))
    meta = next(frames)
    width, height = meta["size"]
    picture = np.frombuffer(next(frames), dtype=np.uint8).reshape(height, width, 3)
    frames.close()
    return picture


def recorded(
    world: World, poses: np.ndarray, twin: tuple[World, np.ndarray] | None, frames: int = 3
) -> bytes:
    """The MP4 the lab's recorder makes of ``frames`` copies of ``poses`` (waits for its last
    word: ready, or why it failed)."""
    finished, notes, films = threading.Event(), list[str](), list[bytes]()
    recorder = FilmRecorder(
        lambda line, kind: (notes.append(line), finished.set()), progress=lambda line: None
    )
    recorder.start(world, 0.5, twin)
    for _ in range(frames):
        recorder.add(world, poses)
    recorder.stop(lambda name, data: films.append(data))
    assert finished.wait(timeout=600) and len(films) == 1, notes
    return films[0]


def test_the_lab_recorder_films_the_twin_from_the_joined_poses(tmp_path: Path) -> None:
    """Record with a twin: each kept pose is the learner's qpos then the twin's (as the lab's
    joined poses carry them); the MP4's frames show the twin aside, and without the twin's
    world the same poses film the learner alone."""
    config = SessionConfig(seed=1)
    learner, twin = Session(config), Session(frozen_config(config))
    joined = np.concatenate([learner.poses().qpos, twin.poses().qpos])
    alone = first_picture(recorded(learner.world, joined, None), tmp_path)
    aside = (twin.world, np.array([0.0, 2.5, 0.0]))
    beside = first_picture(recorded(learner.world, joined, aside), tmp_path)
    changed = np.abs(alone.astype(int) - beside.astype(int)).sum(axis=-1) > 60
    assert changed.sum() > 1000, "the twin fills part of the frame"
    assert np.nonzero(changed)[1].mean() > alone.shape[1] / 2, "aside, where the lab draws it"
