"""Emergence against the frozen twin (core/metrics.py): known crossing times in synthetic
series, the stream and the live watch agree with the function, a real short run, and what
the messages say."""

from __future__ import annotations

import numpy as np
import pytest

from letitroll.core import metrics
from letitroll.core.config import SessionConfig
from letitroll.core.controllers.registry import controller_config
from letitroll.core.metrics_stream import RiseStream, RollingStream
from letitroll.core.session.session import Session
from letitroll.experiments.summary import summarise
from tests.test_metrics_stream import CHUNKINGS, chunks

DT = 0.05


def straight(t: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """Centres of a sphere rolling along x at ``speed`` (d/s) per row."""
    return np.column_stack([np.concatenate([[0.0], np.cumsum(speed[1:] * DT)]), 0 * t])


def radius_response(t: np.ndarray, radius: np.ndarray) -> np.ndarray:
    response = np.zeros((len(t), 3, 3))
    response[:, 0, 0] = radius
    return response


def test_known_crossings_give_both_times_and_their_lag() -> None:
    """At rest until 30 s, then 1 d/s; C A's radius above 1 from 22 s on."""
    t = np.arange(0, 90, DT)
    xy = straight(t, np.where(t >= 30.0, 1.0, 0.0))
    result = metrics.emergence(t, xy, radius_response(t, np.where(t >= 22.0, 1.2, 0.4)))
    assert result.rolling_s == pytest.approx(30.0, abs=metrics.EMERGENCE_STEP)
    assert result.feedback_s == pytest.approx(22.0, abs=DT)
    assert result.lag_s == pytest.approx(8.0, abs=metrics.EMERGENCE_STEP + DT)
    assert result.state == "emerged" and "emerged at t = 3" in result.message()
    assert "no frozen twin ran" in result.message()


def test_the_time_does_not_depend_on_the_runs_length() -> None:
    t = np.arange(0, 400, DT)
    xy = straight(t, np.where(t >= 30.0, 1.0 + 0.5 * np.sin(t / 7), 0.0))
    response = radius_response(t, np.full(len(t), 0.5))
    times = {end: metrics.emergence(t[t <= end], xy[t <= end], response[t <= end]).rolling_s
             for end in (45.0, 120.0, 399.0)}  # fmt: skip
    assert len(set(times.values())) == 1 and times[45.0] == pytest.approx(30.0, abs=0.5)


def test_a_break_in_the_rise_or_a_short_burst_is_not_sustained() -> None:
    """Fast 10-16 s (6 s, too short), again 20-28 s (8 s), then from 40 s on: 40 s."""
    t = np.arange(0, 70, DT)
    fast = ((t >= 10) & (t < 16)) | ((t >= 20) & (t < 28)) | (t >= 40)
    xy = straight(t, np.where(fast, 2.0, 0.0))
    radius = np.where((t > 5) & (t < 12), 1.5, 0.5) + np.where(t > 30, 1.0, 0.0)  # 7 s, then 30
    result = metrics.emergence(t, xy, radius_response(t, radius))
    assert result.rolling_s == pytest.approx(40.0, abs=0.5)
    assert result.feedback_s == pytest.approx(30.05, abs=DT)


def test_rolling_from_the_first_reading_is_not_emergence() -> None:
    t = np.arange(0, 60, DT)
    result = metrics.emergence(t, straight(t, np.full(len(t), 3.0)), np.zeros((len(t), 3, 3)))
    assert result.rolling_s is None and result.state == "rolling from the start"
    assert "no emergence to time" in result.message()


def test_the_frozen_twin_sets_the_threshold_and_may_roll_too() -> None:
    """A learner at 1 d/s from 30 s beside a twin that rolls at 1.1 d/s: no emergence, the
    twin rolls too; beside a twin at rest it emerged; beside a twin at 0.6 d/s it emerged
    above the twin (with the twin rolling, learning adds speed)."""
    t = np.arange(0, 90, DT)
    learner = straight(t, np.where(t >= 30.0, 1.0, 0.0))
    response = np.zeros((len(t), 3, 3))

    def twin(speed: float) -> list[np.ndarray]:
        return [metrics.window_speeds(t, straight(t, np.where(t >= 10.0, speed, 0.0)))[1]]

    fast = metrics.emergence(t, learner, response, twin_speeds=twin(1.1))
    assert fast.rolling_s is None and fast.state == "twin rolls"
    assert fast.threshold == pytest.approx(1.1) and "frozen twin rolls too" in fast.message()
    still = metrics.emergence(t, learner, response, twin_speeds=twin(0.0))
    assert still.state == "emerged" and still.threshold == metrics.EMERGENCE_SPEED
    assert "the frozen twin's 0.30 d/s" in still.message()
    slower = metrics.emergence(t, learner, response, twin_speeds=twin(0.6))
    assert slower.state == "emerged" and slower.threshold == pytest.approx(0.6)


def test_short_runs_say_too_short_to_tell_then_not_yet() -> None:
    t = np.arange(0, 10, DT)
    short = metrics.emergence(t, np.zeros((len(t), 2)), np.zeros((len(t), 3, 3)))
    assert short.state == "too short"
    assert short.message().startswith(
        f"too short to tell (needs at least {metrics.EMERGENCE_MIN_RUN:g} s"
    )
    t = np.arange(0, 30, DT)
    rising = metrics.emergence(t, straight(t, np.where(t >= 25, 1.0, 0.0)), radius_response(
        t, np.full(len(t), 0.5)))  # fmt: skip
    assert rising.state == "not yet" and "of the 10 s needed" in rising.message()


@pytest.mark.parametrize("chunking", CHUNKINGS)
def test_the_streams_agree_with_the_function(chunking) -> None:
    t = np.arange(0, 120, DT) + 0.05
    rng = np.random.default_rng(4)
    speed = np.clip(np.where(t > 35, 1.5, 0.1) + 0.3 * rng.standard_normal(len(t)), 0, None)
    xy = straight(t, speed)
    radius = 0.9 + 0.25 * np.sin(t / 9) + 0.05 * rng.standard_normal(len(t))
    response = radius_response(t, radius)
    whole = metrics.emergence(t, xy, response)
    stream, rise = RollingStream(), RiseStream(1.0)
    travelled = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    for part in chunks(len(t), chunking):
        stream.add(t[part], travelled[part], response[part])
        rise.add(t[part], radius[part])
    got = stream.result()
    assert got.rolling_s == whole.rolling_s and got.feedback_s == whole.feedback_s
    assert rise.found == whole.feedback_s
    assert whole.feedback_s is not None  # found: the stream stopped finding radii after it
    times, speeds = metrics.window_speeds(t, xy)
    np.testing.assert_allclose(stream.speeds, speeds, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(stream.times(), times)


def test_a_real_run_status_summary_and_function_agree() -> None:
    """Today's sphere, 40 s from rest: the live watch, the summary and the function say the
    same; and a session with a frozen twin beside it judges against the twin."""
    session = Session(SessionConfig(seed=2))
    trajectory = session.run(40.0)
    xy = trajectory.position[:, 0, :2]
    expected = metrics.emergence(trajectory.t, xy, trajectory.response[:, 0])
    assert session.status().emergence_s == (expected.rolling_s,)
    assert session.emergence.result(0) == expected
    summary = summarise(session, trajectory, 40.0)
    assert summary["emergence_time_s"] == expected.rolling_s
    assert summary["feedback_time_s"] == expected.feedback_s
    assert summary["emergence"] == expected.message()
    pair = SessionConfig(seed=2, robots=2)
    pair.own_controller(1).frozen = True
    twins = Session(pair)
    rows = twins.run(20.0)
    learner = twins.emergence.result(0)
    assert learner.twin and not twins.emergence.result(1).twin
    twin = metrics.window_speeds(rows.t, rows.position[:, 1, :2])[1]
    assert learner.threshold == pytest.approx(metrics.twin_threshold([twin]), rel=1e-9)  # sums
    assert twins.emergence.messages()[1].startswith("learning frozen: ")


def test_a_fresh_session_has_not_emerged_and_a_reset_forgets() -> None:
    session = Session(SessionConfig(seed=2))
    assert session.status().emergence_s == (None,)
    assert session.status().emergence_messages[0].startswith("too short to tell")
    session.run(40.0)
    state = session.emergence.state()
    session.reset()
    assert session.emergence.state() != state and session.status().emergence_s == (None,)


def test_a_snapshot_keeps_all_of_emergence() -> None:
    """Saved at any moment, a resumed session says what the saved one said, and going on
    both say the same again (issue 29: the file held a null time beside the lab's 5.05)."""
    controller = controller_config("homeokinetic")
    session = Session(SessionConfig(seed=2, controller=controller))
    session.run(25.0)
    resumed = Session.from_snapshot(session.snapshot())
    assert resumed.emergence.state() == session.emergence.state()
    assert resumed.emergence.messages() == session.emergence.messages()
    session.run(20.0)
    resumed.run(20.0)
    assert resumed.emergence.result(0) == session.emergence.result(0)
    assert resumed.status().emergence_messages == session.status().emergence_messages


def test_messages_for_a_start_at_rest() -> None:
    """Issue 29: the lab said 'emerged at t = 0.1 s' for a sphere that started at rest. With
    learning frozen the 2006 sphere hardly moves: too short to tell, then not yet. (Today's
    sphere frozen rolls at 1.1 d/s, with noise 0 as well: that is what the twin is for.)"""
    config = SessionConfig(seed=1, robot_preset="paper2006")
    config.controller.frozen = True
    session = Session(config)
    session.run(5.0)
    said = session.status().emergence_messages[0]
    assert said.startswith("learning frozen: too short to tell (needs at least 11 s, has 5.0 s)")
    assert session.emergence_time_s is None
    session.run(15.0)
    said = session.status().emergence_messages[0]
    assert said.startswith("learning frozen: rolling not emerged yet above 0.30 d/s (no frozen")
    assert session.emergence_time_s is None


def test_a_fast_20_s_run_says_when_it_emerged_and_against_what() -> None:
    session = Session(SessionConfig(seed=2))
    session.run(20.0)
    result = session.emergence.result(0)
    assert result.state == "emerged" and result.rolling_s is not None
    assert result.rolling_s > 0.5  # a reading below came first: it left rest
    assert session.status().emergence_messages[0] == result.message()
