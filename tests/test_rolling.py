"""Rolling emerges on the plane with axis sensors, and stays physical."""

import numpy as np

from core.config import SessionConfig
from core.experiments.headless_run import summarise
from core.loop.session import Session

SEEDS = 5
SECONDS = 120.0


def test_rolling_emerges_within_a_minute_in_most_seeds_and_stays_physical():
    emergence, top_speeds, hops = [], [], []
    for seed in range(SEEDS):
        session = Session(SessionConfig(seed=seed))
        trajectory = session.run(SECONDS)
        summary = summarise(session, trajectory, SECONDS)
        emergence.append(summary["emergence_time_s"])
        xy = trajectory.position[:, 0, :2]
        speed = np.linalg.norm(np.diff(xy, axis=0), axis=1) / np.diff(trajectory.t)
        per_second = np.convolve(speed, np.ones(20) / 20, mode="valid")
        top_speeds.append(per_second.max())
        hops.append(trajectory.position[:, 0, 2].max() - session.config.robot.radius)
        assert summary["reinitialisations"] == 0
    emerged = [t for t in emergence if t is not None and t < 60.0]
    assert len(emerged) >= 4, f"emergence times {emergence}"
    assert all(t > 1.0 for t in emerged), f"a 'know nothing' phase comes first: {emergence}"
    assert max(top_speeds) < 6.0, f"run-away speeds {top_speeds}"
    assert max(hops) < 0.15, f"hops {hops}"
