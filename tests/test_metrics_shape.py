"""The shape measures: rolling modes named from the body's rotation (validated by driving the
masses open loop in known modes), straightness against scale, turning, smoothness, jumps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from letitroll.core import metrics_shape as shape
from letitroll.core.config import SessionConfig
from letitroll.core.metrics import interval_speeds
from letitroll.core.session.session import Session

SETTLE = 10.0  # s: the first windows, while the drive starts the sphere rolling, are not read
SECONDS = 30.0

# Open-loop drives whose rotation axis the geometry fixes: the masses' common centre moves on
# a circle (or an ellipse) in the plane the driven motors span, so the body turns about that
# plane's normal. (drive, period in steps) -> (mode, body axis or -1).
KNOWN_MODES = {
    "x, y in quadrature: about z": (dict(drive_z=False), shape.ONE_AXIS, 2),
    "y, z in quadrature: about x": (dict(drive_x=False), shape.ONE_AXIS, 0),
    "x, z in quadrature: about y": (dict(drive_y=False, phase_shift=0.5), shape.ONE_AXIS, 1),
    # x at 0, y a quarter, z half a period: the centre stays in the plane normal to (1, 0, 1)
    "all three, quarter steps: two axes": (dict(), shape.TWO_AXES, -1),
    # a third of a period apart: the plane normal to (1, 1, 1), every mass alike
    "all three, thirds: equal footing": (dict(phase_shift=4 / 3), shape.THREE_AXES, -1),
}


@pytest.mark.parametrize("period", [100.0, 200.0])
@pytest.mark.parametrize("case", sorted(KNOWN_MODES))
def test_detector_names_each_open_loop_mode(case: str, period: float) -> None:
    drive, mode, axis = KNOWN_MODES[case]
    config = SessionConfig.model_validate(
        {"seed": 3, "controller": {"rule": "sine", "period_steps": period, **drive}}
    )
    trajectory = Session(config).run(SECONDS)
    t, xy = trajectory.t, trajectory.position[:, 0, :2]
    modes, axes, _ = shape.rolling_modes(t, xy, trajectory.body_rate[:, 0])
    later = slice(round(SETTLE / shape.MODE_WINDOW), None)
    named = [shape.MODE_NAMES[m] for m in modes[later]]
    assert len(named) >= 3
    assert all(m == mode for m in modes[later]), f"{case}: {named}"
    assert all(a == axis for a in axes[later]), f"{case}: axes {axes[later]}"


def test_body_rate_is_the_shells_angular_velocity_in_its_own_frame() -> None:
    """Rolling about body z at speed v (d/s, d = 1): |w| is about v / radius, along body z."""
    config = SessionConfig.model_validate(
        {"seed": 3, "controller": {"rule": "sine", "period_steps": 200.0, "drive_z": False}}
    )
    trajectory = Session(config).run(SECONDS)
    later = trajectory.t >= SETTLE
    rate = trajectory.body_rate[later, 0]
    speed = np.mean(interval_speeds(trajectory.t[later], trajectory.position[later, 0, :2]))
    radius = config.robot.radius
    assert np.mean(np.abs(rate[:, 2])) == pytest.approx(speed / radius, rel=0.15)
    assert np.mean(np.abs(rate[:, :2])) < 0.2 * np.mean(np.abs(rate[:, 2]))
    assert np.all(trajectory.shell_contacts[later, 0] >= 1)  # rolls on the floor throughout


def test_rotation_axis_of_a_tumble_is_not_kept() -> None:
    rng = np.random.default_rng(0)
    axis, kept = shape.rotation_axis(rng.standard_normal((400, 3)))
    assert shape.classify_axis(axis, kept) == (shape.WANDERING, -1)
    axis, kept = shape.rotation_axis(np.outer(np.sin(np.arange(50.0)), [0, 0.1, 1.0]))
    assert kept == pytest.approx(1.0) and shape.classify_axis(axis, kept) == (shape.ONE_AXIS, 2)


def test_tortuosity_of_a_line_and_a_circle() -> None:
    s = np.linspace(0.0, 3000.0, 30001)
    line = np.column_stack([s, 0.5 * s])
    np.testing.assert_allclose(shape.tortuosity(line, 100.0), 1.0, atol=1e-9)
    radius = 100.0
    circle = radius * np.column_stack([np.cos(s / radius), np.sin(s / radius)])
    for length in (20.0, 100.0, 300.0):
        x = length / (2 * radius)
        # resampled at 1 diameter along a 0.1 polygon: the chord falls short by ~1e-6
        np.testing.assert_allclose(shape.tortuosity(circle, length), math.sin(x) / x, rtol=1e-4)
    assert not len(shape.tortuosity(circle[:100], 100.0))  # shorter than one window
    by_scale = shape.tortuosity_by_scale(line, (20.0, 5000.0))
    assert len(by_scale[20.0]) == 3354 // 20 and not len(by_scale[5000.0])


def test_heading_statistics_of_a_circle() -> None:
    """A circle of radius 100: 10 diameters of path turn 0.1 rad, always the same way."""
    s = np.linspace(0.0, 2000.0, 20001)
    circle = 100.0 * np.column_stack([np.cos(s / 100.0), np.sin(s / 100.0)])
    stats = shape.heading_statistics(circle)
    assert stats["median_deg"] == pytest.approx(math.degrees(0.1), rel=1e-3)
    assert stats["one_way_share"] == pytest.approx(1.0)
    assert stats["deg_per_1000"] == pytest.approx(math.degrees(10.0), rel=1e-3)
    zigzag = np.column_stack([s, 20.0 * np.sin(s / 30.0)])
    assert shape.heading_statistics(zigzag)["one_way_share"] < 0.05


def test_smoothness_in_a_corridor() -> None:
    angle = np.linspace(0.0, 4 * np.pi, 801)  # two turns round the origin
    xy = 10.0 * np.column_stack([np.cos(angle), np.sin(angle)])
    assert shape.turns_travelled(xy, (0.0, 0.0)) == pytest.approx(2.0)
    touching = np.zeros(801, dtype=bool)
    touching[100:120] = touching[300:310] = touching[600:650] = True
    assert shape.contacts_per_lap(touching, 2.0) == pytest.approx(1.5)
    assert math.isnan(shape.contacts_per_lap(touching, 0.1))
    t = np.arange(801) * 0.05
    assert shape.speed_variation(t, xy) == pytest.approx(0.0, abs=0.02)
    uneven = t + 0.1 * np.sin(t)  # the same path at a pace that varies by about 10 %
    assert shape.speed_variation(uneven, xy) > 0.03


def test_jumps_need_the_masses_together_and_the_shell_off_the_floor() -> None:
    t = np.arange(200) * 0.05
    z = np.full(200, 0.5)
    contacts = np.ones(200)
    heights = np.zeros((200, 3))
    # at 2 s the masses shift up together by one travel (0.3), then the shell leaves the floor
    heights[35:40] = np.linspace(0.0, 0.3, 5)[:, None]
    heights[40:] = 0.3
    contacts[40:44] = 0
    z[40:44] = [0.55, 0.62, 0.6, 0.52]
    # at 6 s the shell is off the floor without the masses moving together (a bump)
    heights[110:] += np.array([0.3, -0.3, 0.0])
    contacts[120:122] = 0
    z[120:122] = 0.58
    found = shape.jumps(t, z, heights, contacts, travel=0.3)
    assert found["airborne_count"] == 2 and found["jump_count"] == 1
    assert found["jump_heights"] == [pytest.approx(0.12)]
    skim = shape.jumps(t, np.minimum(z, 0.52), heights, contacts, travel=0.3)
    assert skim["airborne_count"] == 2 and skim["jump_count"] == 0  # off the floor, not up
    still = shape.jumps(t, np.full(200, 0.5), heights, np.ones(200), travel=0.3)
    assert still["jump_count"] == 0 and still["airborne_count"] == 0


def test_wall_balancing_is_rolling_along_a_wall_about_one_kept_axis() -> None:
    t = np.arange(0, 60.0, 0.05)
    angle = 2.0 * t / 10.5  # round a corridor's wall at 2 d/s
    xy = 10.5 * np.column_stack([np.cos(angle), np.sin(angle)])
    about_y = np.column_stack([0.1 * np.sin(t), 4.0 + 0.2 * np.sin(3 * t), 0.1 * np.cos(t)])
    wall = np.ones(len(t), dtype=bool)
    kept = shape.wall_balancing(t, xy, about_y, wall)
    assert kept.sum() == pytest.approx(55.0)  # the whole minute but its last part window
    assert not len(shape.wall_balancing(t, xy, about_y, ~wall))
    switching = about_y.copy()
    switching[t >= 30.0] = about_y[t >= 30.0][:, [1, 0, 2]]  # about x from 30 s on
    assert sorted(shape.wall_balancing(t, xy, switching, wall)) == [25.0, 30.0]
    tumbling = np.random.default_rng(0).standard_normal((len(t), 3))
    assert not len(shape.wall_balancing(t, xy, tumbling, wall))
