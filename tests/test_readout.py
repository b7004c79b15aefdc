"""What the lab reads from a session: poses, status copies, the push, rows handed out once."""

import numpy as np
import pytest

from letitroll.core.config import SessionConfig
from letitroll.core.session.readout import PUSH_SPEED
from letitroll.core.session.session import Session


def test_poses_status_and_push():
    session = Session(SessionConfig(robots=2, seed=5))
    session.advance(200)
    poses = session.poses()
    assert poses.centre.shape == (2, 3) and poses.masses.shape == (2, 3, 3)
    assert np.allclose(np.linalg.norm(poses.wxyz, axis=1), 1.0)
    offsets = np.linalg.norm(poses.masses - poses.centre[:, None], axis=2)
    assert np.all(offsets <= session.config.robot.travel + 1e-3)
    status = session.status()
    for r, controller in enumerate(session.controllers):
        expected = sorted(controller.response_eigenvalues(), key=lambda v: -abs(v))
        assert np.allclose(np.abs(status.eigenvalues[r]), np.abs(expected))
        assert np.array_equal(status.C[r], controller.C)
    status.C[0, 0, 0] = 99.0  # a copy: the session is unchanged
    assert session.arrays.C[0, 0, 0] != 99.0

    # The push kicks each centre's velocity by PUSH_SPEED (diameters/s) in the plane; the
    # speed alone may rise or fall by it, so compare the velocities.
    def planar_velocity() -> np.ndarray:
        return np.array([session.data.qvel[v : v + 2] for v in session.world.qvel_adr])

    before = planar_velocity()
    session.push()
    session.advance(1)
    kick = np.linalg.norm(planar_velocity() - before, axis=1) / (2 * session.config.robot.radius)
    assert np.all(np.abs(kick - PUSH_SPEED) < 0.25 * PUSH_SPEED), kick


def test_push_is_reproducible_from_the_seed_and_time():
    runs = []
    for _ in range(2):
        session = Session(SessionConfig(seed=8))
        session.advance(50)
        session.push()
        session.advance(50)
        runs.append(session.positions())
    assert np.array_equal(runs[0], runs[1])


def test_recorder_take_hands_out_rows_once():
    session = Session(SessionConfig())
    session.advance(100)
    first = session.recorder.take()
    assert len(first.t) > 0
    assert len(session.recorder.take().t) == 0
    session.advance(100)
    assert session.recorder.take().t[0] > first.t[-1]


def test_status_tells_the_state_now_after_a_reset_a_snapshot_and_a_push():
    """The status reads the state it is asked in, not what the loop saw last."""
    session = Session(SessionConfig(seed=2))
    session.run(20.0)
    diameter = 2.0 * session.config.robot.radius

    def speed_now() -> float:
        velocity = session.data.qvel[session.world.qvel_adr[0] :][:2]
        return float(np.linalg.norm(velocity) / diameter)

    assert session.status().speed[0] == speed_now() > 0.1
    assert session.status().xi_norm[0] == pytest.approx(
        np.linalg.norm(session.arrays.xi[0]), rel=1e-12
    )
    resumed = Session.from_snapshot(session.snapshot())
    assert resumed.status().speed[0] == session.status().speed[0]
    session.push()
    assert session.status().speed[0] == speed_now()
    session.reset()
    assert session.status().speed[0] == 0.0 and session.status().xi_norm[0] == 0.0
