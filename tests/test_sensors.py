"""Axis and IR sensors read the world as DESIGN.md says."""

import mujoco
import numpy as np
import pytest

from letitroll.core.config import SessionConfig
from letitroll.core.loop.closed_loop import data_pointer, model_pointer
from letitroll.core.loop.native import lib, pointer
from letitroll.core.session.session import Session, ray_geomgroup


def session_with(kind: str, height: float | None = None, quat=None) -> Session:
    config = SessionConfig()
    config.sensors.kind = kind
    session = Session(config)
    adr = session.world.qpos_adr[0]
    if height is not None:
        session.data.qpos[adr + 2] = height
    if quat is not None:
        session.data.qpos[adr + 3 : adr + 7] = quat
    mujoco.mj_forward(session.model, session.data)
    return session


def test_axis_sensors_at_rest_are_the_z_row_of_the_rotation_matrix():
    session = session_with("axis")
    values = session.sensor_values()[0]
    rotation = session.data.xmat[session.world.body_ids[0]].reshape(3, 3)
    np.testing.assert_allclose(values, rotation[2])
    assert np.linalg.norm(values) == pytest.approx(1.0)
    np.testing.assert_allclose(values, [0, 0, 1], atol=1e-9)


def test_axis_sensors_follow_a_tilt():
    angle = 0.4  # about body x
    quat = [np.cos(angle / 2), np.sin(angle / 2), 0, 0]
    values = session_with("axis", quat=quat).sensor_values()[0]
    assert np.linalg.norm(values) == pytest.approx(1.0)
    np.testing.assert_allclose(values, [0, np.sin(angle), np.cos(angle)], atol=1e-9)


def ir_value(gap: float) -> float:
    """What a ray reads with the surface ``gap`` beyond the shell (default sensor config):
    the ray starts ``ir_inset`` inside the shell."""
    sensors, diameter = SessionConfig().sensors, 2 * SessionConfig().robot.radius
    return (1 - (gap + sensors.ir_inset) / (sensors.ir_range * diameter)) ** sensors.ir_exponent


def test_ir_ray_pointing_down_reads_near_one_on_the_floor():
    values = session_with("ir").sensor_values()[0]  # order: x+ x- y+ y- z+ z-
    assert values[5] == pytest.approx(ir_value(0.0), abs=0.005), "z- touches the floor"
    assert values[4] == 0.0, "z+ looks at the sky"
    assert np.all(values[:4] == 0.0), "horizontal rays on an empty plane see nothing"


def test_ir_reads_zero_in_free_air_and_follows_the_distance():
    assert np.all(session_with("ir", height=10.0).sensor_values()[0] == 0.0)
    lifted = session_with("ir", height=0.5 + 1.0).sensor_values()[0]  # 1 diameter above ground
    assert lifted[5] == pytest.approx(ir_value(1.0), abs=0.01)


def test_ir_follows_the_axis_that_points_down():
    quat = [np.sqrt(0.5), 0, np.sqrt(0.5), 0]  # +90 degrees about y: body x points down... or up
    session = session_with("ir", quat=quat)
    rotation = session.data.xmat[session.world.body_ids[0]].reshape(3, 3)
    down_is_plus_x = rotation[2, 0] < 0
    values = session.sensor_values()[0]
    assert values[0 if down_is_plus_x else 1] == pytest.approx(ir_value(0.0), abs=0.005)
    assert values[5] == 0.0


def test_combined_sensors_are_axis_then_ir():
    combined = session_with("axis+ir").sensor_values()[0]
    np.testing.assert_allclose(combined[:3], session_with("axis").sensor_values()[0])
    np.testing.assert_allclose(combined[3:], session_with("ir").sensor_values()[0])


@pytest.mark.parametrize("scene", ["plane", "basin", "corridor", "hills"])
def test_the_loops_rays_hit_what_mujocos_multiray_hits_to_the_bit(scene):
    """The loop culls geoms its own way, then asks MuJoCo's per-geom functions: every hit
    within the cutoff is mj_multiRay's, distance for distance."""
    config = SessionConfig(scene=scene, robots=2)
    session = Session(config)
    model, data = session.model, session.data
    body, adr = int(session.world.body_ids[0]), session.world.qpos_adr[0]
    groups, cutoff = ray_geomgroup(), 2.48
    rng = np.random.default_rng(7)
    hits = 0
    for _ in range(200):  # the sphere anywhere over the world, rays in any direction
        data.qpos[adr : adr + 2] = rng.uniform(-12, 12, 2)
        data.qpos[adr + 2] = rng.uniform(0.3, 3.0)
        mujoco.mj_kinematics(model, data)
        point = data.xpos[body].copy()
        rays = rng.standard_normal((6, 3))
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        expected, ours, geoms = np.zeros(6), np.zeros(6), np.zeros(6, dtype=np.int32)
        mujoco.mj_multiRay(model, data, point, rays.ravel(), groups, 1, body, geoms, expected,
                           None, 6, cutoff)  # fmt: skip
        lib.ltr_cast_rays(model_pointer(model), data_pointer(data), pointer(point),
                          pointer(rays), 6, pointer(groups), body, cutoff,
                          pointer(ours))  # fmt: skip
        within = (expected >= 0) & (expected <= cutoff)
        assert np.array_equal(ours[within], expected[within])
        assert not np.any((ours >= 0) & (ours <= cutoff) & ~within)
        hits += int(within.sum())
    assert hits > 100, "the test should see walls, floors and bowls"


def test_z_axis_reading_is_column_2_and_z_projection_row_2_after_a_tilt():
    """The two axis readings differ in sign after a tilt about x: column 2 of R (the body's z
    axis in world coordinates, db9f607f's A.column(2)) against row 2 (LpzRobots' ZProjection)."""
    angle = 0.4
    quat = [np.cos(angle / 2), np.sin(angle / 2), 0, 0]
    session = session_with("axis", quat=quat)
    rotation = session.data.xmat[session.world.body_ids[0]].reshape(3, 3)
    np.testing.assert_array_equal(session.sensor_values()[0], rotation[2])
    session.config.sensors.axis_reading = "z_axis"
    column = session.sensor_values()[0]
    np.testing.assert_array_equal(column, rotation[:, 2])
    np.testing.assert_allclose(column, [0, -np.sin(angle), np.cos(angle)], atol=1e-9)


def test_the_presets_axis_readings():
    """Today's sphere reads row 2 (the default); the 2006 sphere column 2, as db9f607f did."""
    assert SessionConfig().sensors.axis_reading == "z_projection"
    assert SessionConfig(robot_preset="paper2006").sensors.axis_reading == "z_axis"


def test_todays_axis_values_are_row_2_to_the_bit_while_it_rolls():
    """Today's sphere reads exactly the matrix elements it always read (xmat 6, 7, 8), at every
    pose of a rolling run, also in front of the IR values."""
    for kind in ("axis", "axis+ir"):
        session = session_with(kind)
        body = session.world.body_ids[0]
        for _ in range(20):
            session.advance(100)
            values = session.sensor_values()[0]
            np.testing.assert_array_equal(values[:3], session.data.xmat[body][6:9])
        assert np.linalg.norm(session.positions()[0, :2]) > 0.5  # it rolled: the test saw tilts
