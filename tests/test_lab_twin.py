"""The lab's frozen twin (app/twin.py): the learner's session again with learning frozen,
stepped beside it, exactly as each would run alone; kept by snapshots; switched off and on."""

from __future__ import annotations

import numpy as np

from letitroll.app.sim_thread import SimulationThread
from letitroll.app.twin import frozen_config
from letitroll.core.config import SessionConfig
from letitroll.core.session.session import Session

STEPS = 1500  # 15 s: long enough to tell emergence (11 s), the learner rolling on seed 3


def stepped(sim: SimulationThread, steps: int) -> None:
    """Advance the thread's sessions as its loop does, without starting it (one thread)."""
    sim._advance(steps)
    sim._publish()


def test_the_twin_is_the_frozen_session_run_alone_and_the_learner_is_unchanged() -> None:
    config = SessionConfig(seed=3)
    sim = SimulationThread(config.model_copy(deep=True), twin=True)
    stepped(sim, STEPS)
    alone, frozen = Session(config.model_copy(deep=True)), Session(frozen_config(config))
    alone.advance(STEPS)
    frozen.advance(STEPS)
    frame = sim.frame
    assert frame.layout.robot_count == 1 and frame.layout.twins == 1
    assert frame.poses.centre.shape == (2, 3)
    np.testing.assert_array_equal(frame.poses.centre[0], alone.positions()[0])
    np.testing.assert_array_equal(frame.poses.centre[1], frozen.positions()[0])
    assert not sim.session.config.controller.frozen
    assert sim.twin is not None and sim.twin.config.controller.frozen
    # frozen: C stays where know-nothing put it; the learner's moved
    np.testing.assert_array_equal(frame.status.C[1], frozen.arrays.C[0])
    assert not np.allclose(frame.status.C[0], frame.status.C[1])
    assert "frozen twin" in frame.status.emergence_messages[0]
    assert frame.status.emergence_messages[1].startswith("learning frozen")
    assert sim.history.plot_data().speed.shape[1] == 2


def test_the_twin_follows_settings_know_nothing_and_push_but_never_learns() -> None:
    sim = SimulationThread(SessionConfig(seed=3), twin=True)
    stepped(sim, 100)

    def change(session: Session) -> None:
        session.config.sensors.noise = 0.2
        session.config.controller.eps_c = 0.2

    sim.submit(change, "change")
    sim.submit(Session.push, "push", Session.push)
    sim._apply_commands(0.0)
    twin = sim.twin
    assert twin is not None
    assert twin.config.sensors.noise == 0.2 and twin.config.controller.frozen
    before = twin.data.qvel.copy()
    stepped(sim, 1)
    assert not np.array_equal(before, twin.data.qvel)
    sim.submit(lambda session: session.set_sensors("ir"), "sensors")
    sim._apply_commands(0.0)
    stepped(sim, 10)
    assert sim.frame.status.C.shape == (2, 3, 6)
    sim.submit(lambda session: session.set_controller("sox"), "rule")
    sim._apply_commands(0.0)
    sim._publish()  # read before any step: the twin's arrays are the new rule's already
    assert sim.frame.status.rules == ("sox", "sox") and sim.twin.config.controller.frozen


def test_a_snapshot_keeps_the_twin_and_the_switch_takes_it_away() -> None:
    sim = SimulationThread(SessionConfig(seed=3), twin=True)
    stepped(sim, 300)
    saved: list = []
    sim.save_snapshot(saved.append)
    sim._apply_commands(0.0)
    snapshot = saved[0]
    assert snapshot.twin is not None and snapshot.twin.step_count == snapshot.step_count
    sim.set_twin(False)
    sim._apply_commands(0.0)
    sim._publish()
    assert sim.twin is None
    assert sim.frame.layout.twins == 0 and sim.frame.poses.centre.shape == (1, 3)
    assert sim.session.time == 0.0  # a new world, as the Robots slider builds one
    stepped(sim, 1200)
    assert "no frozen twin ran" in sim.frame.status.emergence_messages[0]
    sim.load_snapshot(snapshot, "the test")
    sim._apply_commands(0.0)
    sim._publish()
    assert sim.frame.layout.twins == 1 and sim.session.step_count == 300
    assert sim.twin is not None and sim.twin.step_count == 300
    np.testing.assert_array_equal(
        sim.twin.data.qpos, Session.from_snapshot(snapshot.twin).data.qpos
    )
    assert sim.history.plot_data().speed.shape[1] == 2  # the plots resume with the twin
