"""The streamed metrics (core/metrics_stream.py) agree with core/metrics.py on the whole
trajectory, however the rows are cut into chunks."""

from __future__ import annotations

import itertools
from functools import cache

import numpy as np
import pytest

from letitroll.core import metrics
from letitroll.core.config import SessionConfig
from letitroll.core.metrics_stream import (
    HEIGHT_BIN,
    BasinStream,
    CorridorStream,
    MotionStream,
    WellStream,
)
from letitroll.core.session.session import Session
from letitroll.core.world.scene import load_scene_info

CHUNKINGS = ["whole", 1, 7, "random"]


@cache
def rows_of(scene: str, sensors: str = "axis", seconds: float = 150.0) -> tuple:
    """(t, centres, info) of a real run; the sphere's diameter is 1."""
    config = SessionConfig(scene=scene, seed=2)
    config.sensors.kind = sensors
    session = Session(config)
    trajectory = session.run(seconds)
    return trajectory.t, trajectory.position[:, 0], session.world.info


def chunks(count: int, chunking: str | int) -> list[slice]:
    if chunking == "whole":
        return [slice(0, count)]
    if chunking == "random":
        cuts = np.sort(np.random.default_rng(5).choice(np.arange(1, count), 40, replace=False))
        edges = [0, *cuts.tolist(), count]
    else:
        edges = [*range(0, count, int(chunking)), count]
    return [slice(a, b) for a, b in itertools.pairwise(edges)]


@pytest.mark.parametrize("chunking", CHUNKINGS)
@pytest.mark.parametrize(
    ("scene", "sensors"), [("plane", "axis"), ("plane", "ir"), ("basin", "axis")]
)
def test_motion_metrics_match_the_whole_trajectory(chunking, scene, sensors):
    t, position, _ = rows_of(scene, sensors)
    xy, z = position[:, :2], position[:, 2]
    stream = MotionStream(diameter=1.0)
    for rows in chunks(len(t), chunking):
        stream.add(t[rows], xy[rows], z[rows])
    got = stream.result(seconds=float(t[-1]), start_xy=xy[0])
    ratios = metrics.straightness(t, xy)
    speeds = metrics.interval_speeds(t, xy)
    expected = {
        "emergence_time_s": metrics.emergence(t, xy, np.zeros((len(t), 3, 3))).rolling_s,
        "steady_speed": metrics.run_steady_speed(t, xy),
        "path_length": metrics.path_length(t, xy),
        "net_displacement": metrics.net_displacement(xy, xy[0]),
        "rolling_share": metrics.rolling_share(t, xy),
        "moving_share": metrics.moving_share(t, xy),
        "straightness": float(ratios.mean()),
        "straight_share": float(np.mean(ratios > 0.9)),
        "curvy_share": float(np.mean(ratios < 0.5)),
        "max_speed_1s": float(speeds.max()),
    }
    for key, value in expected.items():
        if value is None:
            assert got[key] is None, key
        else:
            assert got[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
    assert got["hop_height"] == pytest.approx(metrics.hop_height(z), abs=2 * HEIGHT_BIN)
    assert got["mean_speed"] == pytest.approx(expected["path_length"] / t[-1])


def test_a_run_that_never_rolls_has_no_emergence_and_no_straightness():
    t = np.arange(1, 401) * 0.05
    xy = np.zeros((400, 2))
    stream = MotionStream(diameter=1.0)
    for rows in chunks(len(t), 7):
        stream.add(t[rows], xy[rows], np.full(400, 0.5))
    got = stream.result(seconds=20.0, start_xy=np.zeros(2))
    assert got["emergence_time_s"] is None and got["straightness"] is None
    assert got["moving_share"] == 0.0 and got["path_length"] == 0.0
    assert got["hop_height"] == pytest.approx(0.0, abs=2 * HEIGHT_BIN)


@pytest.mark.parametrize("chunking", CHUNKINGS)
def test_emergence_after_the_horizon_is_not_looked_for_but_the_steady_speed_counts(chunking):
    """Still for the first EMERGENCE_HORIZON, then rolling: memory stays at the first hour's
    window speeds, and stream and function agree that rolling never emerged within it."""
    t = np.arange(1, 80_001) * 0.05  # 4000 s
    xy = np.column_stack([10.0 * np.clip(t - metrics.EMERGENCE_HORIZON, 0.0, None), 0 * t])
    stream = MotionStream(diameter=1.0)
    for part in chunks(len(t), chunking):
        stream.add(t[part], xy[part], np.full(part.stop - part.start, 0.5))
    got = stream.result(seconds=float(t[-1]), start_xy=xy[0])
    whole = metrics.emergence(t, xy, np.zeros((len(t), 3, 3)))
    assert got["emergence_time_s"] is None and whole.rolling_s is None
    assert got["steady_speed"] == pytest.approx(metrics.run_steady_speed(t, xy))
    assert len(stream.emergence.speeds) == stream.emergence.KEPT < stream.emergence.count
    assert len(stream.rolling.speeds) == stream.rolling.KEPT < stream.rolling.edge_count


@pytest.mark.parametrize("chunking", CHUNKINGS)
def test_corridor_metrics_match(chunking):
    t, position, info = rows_of("corridor", "ir", 240.0)
    xy = position[:, :2]
    stream = CorridorStream(info.centre, info.corridor_radius, info.corridor_width, 0.5)
    for rows in chunks(len(t), chunking):
        stream.add(t[rows], xy[rows])
    got = stream.result()
    assert got["laps"] == pytest.approx(metrics.laps(xy, info.centre), abs=1e-9)
    assert got["longest_lap_run"] == pytest.approx(metrics.longest_lap_run(xy, info.centre))
    assert got["longest_lap_run"] > 0.5, "the run should go some way round"
    contacts = metrics.wall_contacts_per_minute(
        t, xy, info.centre, info.corridor_radius, info.corridor_width, 0.5
    )
    assert got["wall_contacts_per_minute"] == pytest.approx(contacts)


@pytest.mark.parametrize("chunking", CHUNKINGS)
def test_basin_metrics_match(chunking):
    t, position, info = rows_of("basin")
    xy, height = position[:, :2], position[:, 2] - 0.5
    series = metrics.thin(np.arange(len(t)), 300)
    stream = BasinStream(info.centre, series)
    for rows in chunks(len(t), chunking):
        stream.add(t[rows], xy[rows], height[rows])
    got = stream.result()
    assert got["circling_share"] == pytest.approx(metrics.circling_share(t, xy, info.centre))
    distance, _ = metrics.polar(xy, info.centre)
    assert got["mean_radius"] == pytest.approx(distance.mean())
    assert got["mean_height"] == pytest.approx(height.mean())
    assert got["radius_over_time"]["radius"] == distance[series].round(3).tolist()


@pytest.mark.parametrize("chunking", CHUNKINGS)
def test_well_escapes_match(chunking):
    t, position, info = rows_of("hills", seconds=300.0)
    xy = position[:, :2]
    stream = WellStream(info.wells, info.well_radius)
    for rows in chunks(len(t), chunking):
        stream.add(t[rows], xy[rows])
    escapes = metrics.well_escape_rows(xy, info.wells, info.well_radius)
    assert stream.result()["well_escape_times_s"] == t[escapes].round(2).tolist()


def test_scene_infos_used_above_have_their_geometry():
    assert load_scene_info("corridor").corridor_radius
    assert load_scene_info("hills").wells


@pytest.mark.parametrize("rows", [1801, 1800, 2000])
@pytest.mark.parametrize("chunking", CHUNKINGS)
def test_rolling_that_starts_late_and_window_edges_at_the_very_end(chunking, rows):
    """Still for 40 s, then rolling on a wavy line: emergence lands chunks after the start;
    1801 rows end exactly on a 30 s boundary (which np.arange leaves out)."""
    t = np.arange(1, rows + 1) * 0.05
    moving = np.clip(t - 40.0, 0.0, None)
    xy = np.column_stack([moving, 0.3 * np.sin(moving)])
    z = 0.5 + 0.01 * np.sin(t)
    stream = MotionStream(diameter=1.0)
    for part in chunks(len(t), chunking):
        stream.add(t[part], xy[part], z[part])
    got = stream.result(seconds=float(t[-1]), start_xy=xy[0])
    ratios = metrics.straightness(t, xy)
    whole = metrics.emergence(t, xy, np.zeros((len(t), 3, 3)))
    if rows >= 1800:  # 50 s minus 40 s still: a rise 10 s long needs the last row
        assert got["emergence_time_s"] == pytest.approx(whole.rolling_s)
    # the 2 s window's middle: 1 d/s from 40 s is 0.3 d/s in the window [39.x, 41.x]
    assert whole.rolling_s is None or whole.rolling_s == pytest.approx(40.0, abs=0.5)
    assert got["rolling_share"] == pytest.approx(metrics.rolling_share(t, xy))
    assert got["moving_share"] == pytest.approx(metrics.moving_share(t, xy))
    assert got["straightness"] == pytest.approx(float(ratios.mean()))
    assert got["curvy_share"] == pytest.approx(float(np.mean(ratios < 0.5)))
    assert got["hop_height"] == pytest.approx(metrics.hop_height(z), abs=2 * HEIGHT_BIN)
