"""Rolling emerges on the plane with axis sensors, from learning, and stays physical."""

from collections.abc import Iterator

import numpy as np

from letitroll.core import metrics
from letitroll.core.config import SessionConfig
from letitroll.core.controllers.registry import controller_config
from letitroll.core.loop.recorder import Trajectory
from letitroll.core.session.session import Session
from letitroll.experiments.summary import summarise

Run = tuple[SessionConfig, Session, Trajectory]

SEEDS = 5
SECONDS = 120.0
RUN_AWAY = 8.0  # d/s held over 10 s; LpzRobots' own sphere holds up to 6.6 in its first 2 min
HOP = 0.3  # diameters up; LpzRobots' own sphere hops 0.22 to 0.31 in its first 2 min


def test_rolling_emerges_within_a_minute_in_most_seeds_and_stays_physical():
    emergence, sustained, hops = [], [], []
    for seed in range(SEEDS):
        session = Session(SessionConfig(seed=seed))
        assert np.abs(session.arrays.C).max() < 0.05, "it starts knowing nothing"
        trajectory = session.run(SECONDS)
        summary = summarise(session, trajectory, SECONDS)
        emergence.append(summary["emergence_time_s"])
        xy = trajectory.position[:, 0, :2]
        speeds = metrics.interval_speeds(trajectory.t, xy)
        sustained.append(np.convolve(speeds, np.ones(10) / 10, mode="valid").max())
        hops.append(summary["hop_height"])
        assert summary["reinitialisations"] == 0
        assert metrics.path_length(trajectory.t[:21], xy[:21]) < 0.2, "the first second is quiet"
    emerged = [t for t in emergence if t is not None and t < 60.0]
    assert len(emerged) >= 4, f"emergence times {emergence}"
    assert max(sustained) < RUN_AWAY, f"run-away: 10 s mean speeds {sustained}"
    assert max(hops) < HOP, f"hops {hops}"


def test_learning_makes_it_roll_much_faster_than_its_random_start_alone():
    """With eps_C = eps_A = 0 the tiny random start creeps along at about 1 d/s: the sphere
    has no rolling resistance and its PID servos feed the slightest motion, as in LpzRobots
    (their sphere under a 0.3 % sine drive rolls at 1 d/s too). Learning makes it roll fast:
    over four seeds at least twice as fast on average in the first minute (the seeds spread
    from 1 to 5 d/s)."""
    speeds: dict[float, list[float]] = {}
    for eps in (0.0, SessionConfig().controller.eps_c):
        for seed in range(4):
            config = SessionConfig(seed=seed)
            config.controller.eps_c = config.controller.eps_a = eps
            trajectory = Session(config).run(60.0)
            xy = trajectory.position[:, 0, :2]
            speeds.setdefault(eps, []).append(metrics.path_length(trajectory.t, xy) / 60.0)
    creeping, learning = (float(np.mean(v)) for v in speeds.values())
    assert creeping < 1.5 and learning > 2 * creeping, f"mean speeds without, with {speeds}"


def plane_runs(rule: str, seeds: int, seconds: float) -> Iterator[Run]:
    """``rule`` at its defaults on the plane with axis sensors, seeds 0 to ``seeds - 1``:
    each run's config, its session and the trajectory of its ``seconds``."""
    for seed in range(seeds):
        config = SessionConfig(seed=seed)
        config.controller = controller_config(rule)
        session = Session(config)
        yield config, session, session.run(seconds)


def test_sox_rolls_within_a_minute_in_most_seeds():
    """Sox on the plane with axis sensors: rolling emerges within 60 s in at least 4 of 5."""
    emergence = []
    for _, session, trajectory in plane_runs("sox", SEEDS, SECONDS):
        summary = summarise(session, trajectory, SECONDS)
        assert summary["reinitialisations"] == 0
        emergence.append(summary["emergence_time_s"])
    assert sum(t is not None and t < 60.0 for t in emergence) >= 4, emergence


def test_dep_moves_the_sphere_ten_diameters_in_most_seeds():
    """DEP on the plane with axis sensors: at least 10 diameters travelled in 4 of 5 seeds."""
    travelled = []
    for config, _, trajectory in plane_runs("dep", SEEDS, SECONDS):
        xy = trajectory.position[:, 0, :2]
        travelled.append(metrics.path_length(trajectory.t, xy) / (2 * config.robot.radius))
    assert sum(d >= 10.0 for d in travelled) >= 4, travelled


def test_dep_with_axis_sensors_rolls_straight_and_fast_as_in_lpzrobots():
    """LpzRobots' DEP sphere (axis sensors, stock settings) rolls straight at 3.9 d/s on the
    plane (measured there, experiments/lpz_measured.py). With the motors' sign as theirs
    ours does too; with it the other way round it crept at 0.85 d/s."""
    for seed in range(2):
        config = SessionConfig(seed=seed)
        config.controller = controller_config("dep")
        trajectory = Session(config).run(90.0)
        t, xy = trajectory.t, trajectory.position[:, 0, :2]
        late = t >= 30.0
        assert metrics.path_length(t[late], xy[late]) / 60.0 > 3.0
        assert np.mean(metrics.straightness(t, xy)) > 0.9
