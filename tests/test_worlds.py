"""The paper's worlds: each loads, a sphere rolls in it; custom and broken scene files."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
import pytest

from letitroll.core.config import SessionConfig
from letitroll.core.session.session import Session
from letitroll.core.world.scene import SceneError, available_scenes, load_scene_info

WORLDS = ["plane", "basin", "corridor", "hills"]


def test_every_paper_world_is_shipped():
    assert set(WORLDS) <= set(available_scenes())


@pytest.mark.parametrize("scene", WORLDS)
def test_sphere_starts_on_the_ground_at_rest_and_rolls(scene):
    session = Session(SessionConfig(scene=scene, seed=1))
    info = load_scene_info(scene)
    start = session.positions()[0]
    np.testing.assert_allclose(start[:2], info.starts[0])
    # At rest with its motors off, the sphere stays where it was put (no creep, no launch).
    session.config.controller.eps_c = 0.0
    session.config.controller.init_scale = 0.0
    session.know_nothing()
    session.advance(300)
    assert np.linalg.norm(session.positions()[0] - start) < 0.02
    # With learning on, rolling emerges and carries the sphere away within two minutes.
    session = Session(SessionConfig(scene=scene, seed=1))
    trajectory = session.run(120.0)
    xy = trajectory.position[:, 0, :2]
    assert np.linalg.norm(np.diff(xy, axis=0), axis=1).sum() > 5.0
    assert np.all(np.isfinite(trajectory.position))
    assert session.controllers[0].reinitialisations == 0


def test_corridor_walls_keep_the_sphere_inside():
    session = Session(SessionConfig(scene="corridor", seed=1))
    trajectory = session.run(120.0)
    radius = np.hypot(trajectory.position[:, 0, 0], trajectory.position[:, 0, 1])
    # Contacts are soft (the shell sinks about 2 cm at rest, a few more in an impact).
    give = 0.08
    assert radius.min() > 9.0 + 0.5 - give and radius.max() < 11.0 - 0.5 + give


def test_several_spheres_collide_and_sense_each_other():
    config = SessionConfig(scene="plane", robots=2)
    config.sensors.kind = "ir"
    session = Session(config)
    adr = session.world.qpos_adr
    first = session.data.qpos[adr[0] : adr[0] + 3].copy()
    session.data.qpos[adr[1] : adr[1] + 3] = first + np.array([1.5, 0, 0])
    mujoco.mj_forward(session.model, session.data)
    values = session.sensor_values()
    # Robot 0's x+ ray meets robot 1's shell half a diameter away; robot 1's x- meets robot 0.
    expected = (1 - 0.5 / 2.0) ** 1.5
    assert values[0, 0] == pytest.approx(expected, abs=0.02)
    assert values[1, 1] == pytest.approx(expected, abs=0.02)
    session.data.qpos[adr[1] : adr[1] + 3] = first + np.array([1.0, 0, 0])
    session.data.qvel[session.world.qvel_adr[1]] = -1.0  # roll them into each other
    mujoco.mj_forward(session.model, session.data)
    session.advance(50)
    gap = np.linalg.norm(session.positions()[1] - session.positions()[0])
    assert gap >= 0.98, "shells do not pass through each other"


def test_a_custom_scene_file_with_its_sidecar_loads(ramp_scene: Path) -> None:
    session = Session(SessionConfig(scene=str(ramp_scene)))
    np.testing.assert_allclose(session.positions()[0, :2], [3.0, -2.0])
    session.run(5.0)


@pytest.mark.parametrize(
    ("text", "sidecar", "message"),
    [
        ("<mujoco><worldbody><geom type='plane'", None, "not valid MJCF"),
        ("<mujoco><worldbody><geom type='nonsense'/></worldbody></mujoco>", None, "not valid"),
        ("<mujoco/>", '{"starts": "everywhere"}', "sidecar"),
        ("<mujoco/>", "{not json", "sidecar"),
    ],
)
def test_broken_scene_files_give_one_clear_error(
    write_scene: Callable[..., Path], text: str, sidecar: str | None, message: str
) -> None:
    scene = write_scene(text, "broken", sidecar=sidecar)
    with pytest.raises(SceneError, match=message) as raised:
        Session(SessionConfig(scene=str(scene)))
    assert "\n" not in str(raised.value)


def test_missing_scene_names_the_available_ones():
    with pytest.raises(SceneError, match=r"available: .*basin"):
        Session(SessionConfig(scene="moon"))
