"""The session's own emergence time (what the lab's Status shows) is the summary's."""

from __future__ import annotations

import pytest

from letitroll.core import metrics
from letitroll.core.config import SessionConfig
from letitroll.core.experiments.summary import summarise
from letitroll.core.loop.session import Session


def test_status_emergence_is_the_summarys_and_takes_seconds():
    session = Session(SessionConfig(seed=2))
    trajectory = session.run(120.0)
    xy = trajectory.position[:, 0, :2]
    status = session.status()
    expected = metrics.emergence_time(trajectory.t, xy)
    assert expected is not None and expected >= 5.0  # not the first row, as it once was
    assert status.emergence_s == (pytest.approx(expected),)
    assert status.steady_speed[0] == pytest.approx(metrics.run_steady_speed(trajectory.t, xy))
    assert summarise(session, trajectory, 120.0)["emergence_time_s"] == pytest.approx(expected)


def test_a_fresh_session_has_not_emerged_and_a_reset_forgets():
    session = Session(SessionConfig(seed=2))
    assert session.status().emergence_s == (None,)
    session.run(60.0)
    assert session.emergence_time_s is not None
    session.reset()
    assert session.emergence_time_s is None and session.status().emergence_s == (None,)


def test_a_resumed_session_keeps_its_snapshots_emergence_once_settled():
    """After two minutes the steady speed is known and the time final: a snapshot keeps it.
    Before, the time is provisional, so a snapshot leaves it out and the resumed session
    measures afresh."""
    session = Session(SessionConfig(seed=2))
    session.run(60.0)
    assert session.emergence_time_s is not None and session.snapshot().emergence_time_s is None
    session.run(70.0)
    before = session.emergence_time_s
    resumed = Session.from_snapshot(session.snapshot())
    assert before is not None and resumed.emergence_time_s == pytest.approx(before)
