"""World metrics on synthetic trajectories whose answers are known."""

import numpy as np
import pytest

from letitroll.core import metrics

T = np.linspace(0.0, 120.0, 2401)  # 20 rows per second


def circle(radius: float, turns: float, centre=(0.0, 0.0)) -> np.ndarray:
    angle = np.linspace(0.0, 2 * np.pi * turns, len(T))
    return np.column_stack([centre[0] + radius * np.cos(angle), centre[1] + radius * np.sin(angle)])


def line(speed: float) -> np.ndarray:
    return np.column_stack([speed * T, np.zeros_like(T)])


def test_straight_line_path_speed_and_straightness():
    xy = line(0.5)
    assert metrics.path_length(T, xy) == pytest.approx(60.0)
    assert metrics.net_displacement(xy, xy[0]) == pytest.approx(60.0)
    assert metrics.rolling_share(T, xy) == pytest.approx(1.0)
    np.testing.assert_allclose(metrics.straightness(T, xy), 1.0)
    assert metrics.emergence_time(T, xy) == pytest.approx(0.0)


def test_emergence_after_a_still_phase():
    """Still for 30 s, then 1 d/s: the first 5 s window at half the steady speed or more
    that the next one also reaches starts at 30 s (the 25-30 s window holds no rolling)."""
    xy = np.column_stack([np.where(T < 30.0, 0.0, (T - 30.0) * 1.0), np.zeros_like(T)])
    assert metrics.run_steady_speed(T, xy) == pytest.approx(1.0)
    assert metrics.emergence_time(T, xy) == pytest.approx(30.0)
    assert metrics.emergence_time(T, np.zeros((len(T), 2))) is None


def test_emergence_is_measured_against_the_runs_own_steady_speed():
    """Creeping at 0.5 d/s for 40 s, then 3 d/s: the creep is not yet rolling (under half
    of 3), though an absolute threshold of 0.3 d/s would call it rolling from the start."""
    speed = np.where(T < 40.0, 0.5, 3.0)
    xy = np.column_stack([np.concatenate([[0.0], np.cumsum(speed[1:] * np.diff(T))]), 0 * T])
    assert metrics.emergence_time(T, xy) == pytest.approx(40.0, abs=0.06)


def test_an_early_overshoot_does_not_count_against_a_slower_steady_roll():
    """6 d/s for 20 s, then 2 d/s: the steady speed (from 60 s) is 2, so it emerged at 0."""
    speed = np.where(T < 20.0, 6.0, 2.0)
    xy = np.column_stack([np.concatenate([[0.0], np.cumsum(speed[1:] * np.diff(T))]), 0 * T])
    assert metrics.run_steady_speed(T, xy) == pytest.approx(2.0, rel=1e-3)
    assert metrics.emergence_time(T, xy) == pytest.approx(0.0)


def test_a_burst_shorter_than_ten_seconds_is_not_sustained_rolling():
    """1 d/s from 10 to 15 s, still until 50 s, then 1 d/s: emergence at 50 s, not 10."""
    moving = ((T >= 10.0) & (T < 15.0)) | (T >= 50.0)
    speed = np.where(moving, 1.0, 0.0)
    xy = np.column_stack([np.concatenate([[0.0], np.cumsum(speed[1:] * np.diff(T))]), 0 * T])
    assert metrics.emergence_time(T, xy) == pytest.approx(50.0)


def test_short_runs_have_no_emergence_yet():
    t = np.linspace(0.0, 15.0, 301)
    assert metrics.emergence_time(t, np.column_stack([t, 0 * t])) is None  # 3 windows


def test_laps_on_a_circle():
    assert metrics.laps(circle(10.0, 3.0), (0.0, 0.0)) == pytest.approx(3.0)
    assert metrics.laps(circle(10.0, -2.5), (0.0, 0.0)) == pytest.approx(-2.5)
    assert metrics.longest_lap_run(circle(10.0, 3.0), (0.0, 0.0)) == pytest.approx(3.0)


def test_longest_lap_run_restarts_when_turning_back():
    there = np.linspace(0.0, 2 * np.pi * 2.0, 1000)
    back = np.linspace(2 * np.pi * 2.0, 2 * np.pi * 0.5, 1000)
    angle = np.concatenate([there, back])
    xy = np.column_stack([10 * np.cos(angle), 10 * np.sin(angle)])
    assert metrics.longest_lap_run(xy, (0.0, 0.0)) == pytest.approx(2.0, abs=1e-3)
    assert metrics.laps(xy, (0.0, 0.0)) == pytest.approx(0.5, abs=1e-3)


def test_a_small_turn_back_ends_a_run_of_laps():
    """Backtracking more than 0.25 rad ends a run; less does not."""
    quarter = 2 * np.pi * 1.5
    for back, expected in ((0.2, 3.0), (0.3, 1.5)):
        angle = np.concatenate([
            np.linspace(0.0, quarter, 500),
            np.linspace(quarter, quarter - back, 50),
            np.linspace(quarter - back, quarter - back + quarter, 500),
        ])  # fmt: skip
        xy = np.column_stack([10 * np.cos(angle), 10 * np.sin(angle)])
        assert metrics.longest_lap_run(xy, (0.0, 0.0)) == pytest.approx(
            expected - (back / (2 * np.pi) if expected == 3.0 else 0.0), abs=2e-3
        )


def test_moving_share_counts_one_second_intervals():
    xy = np.column_stack([np.where(T < 60.0, 0.0, (T - 60.0) * 0.5), np.zeros_like(T)])
    assert metrics.moving_share(T, xy) == pytest.approx(0.5, abs=0.02)
    np.testing.assert_allclose(metrics.interval_speeds(T, line(0.5)), 0.5)
    assert metrics.hop_height(np.r_[np.full(100, 0.48), 0.6]) == pytest.approx(0.12)


def test_circling_share_on_a_circle_and_a_line():
    assert metrics.circling_share(T, circle(5.0, 4.0), (0.0, 0.0)) == pytest.approx(1.0)
    assert metrics.circling_share(T, line(0.5) - [30.0, 0.0], (0.0, 0.0)) < 0.2
    assert metrics.circling_share(T, circle(5.0, 4.0, centre=(20, 0)), (0.0, 0.0)) == 0.0


def test_wall_contacts_on_a_wobbling_circle():
    angle = np.linspace(0.0, 2 * np.pi, len(T))
    radius = 10.0 + 0.5 * np.sin(3 * angle)  # touches the outer and the inner wall 3 times each
    xy = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
    per_minute = metrics.wall_contacts_per_minute(T, xy, (0.0, 0.0), 10.0, 2.0, 0.5)
    assert per_minute == pytest.approx(6 / 2.0)
    assert metrics.wall_contacts_per_minute(T, circle(10.0, 1.0), (0, 0), 10.0, 2.0, 0.5) == 0.0


def test_wells_escaped_counts_moves_between_wells():
    wells = [(0.0, 0.0), (10.0, 0.0), (20.0, 0.0)]
    x = np.concatenate([np.linspace(0, 20, 800), np.linspace(20, 10, 800), np.full(801, 10.0)])
    xy = np.column_stack([x, np.zeros_like(x)])
    assert metrics.wells_escaped(xy, wells, 2.5) == 3  # 0 -> 10 -> 20 -> 10
    assert metrics.wells_escaped(np.zeros((10, 2)), wells, 2.5) == 0


def test_thin_keeps_ends_and_bounds_length():
    values = np.arange(1000)
    thinned = metrics.thin(values, 50)
    assert len(thinned) == 50 and thinned[0] == 0 and thinned[-1] == 999
