"""The simulation thread: real time, pause and step, rejected changes, errors, rebuilds."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

import pytest

from letitroll.app.sim_thread import SimulationThread
from letitroll.core.config import SessionConfig
from letitroll.core.controllers.homeokinetic import HomeokineticConfig
from letitroll.core.session.session import Session


class RecordingSimulation(SimulationThread):
    """A simulation thread keeping the messages it shows."""

    def __init__(self, config: SessionConfig) -> None:
        self.messages: list[str] = []
        super().__init__(config, on_message=lambda message, kind: self.messages.append(message))


@pytest.fixture
def sim() -> Iterator[RecordingSimulation]:
    """A running simulation thread on seed 2, stopped after the test."""
    sim = RecordingSimulation(SessionConfig(seed=2))
    sim.start()
    yield sim
    sim.stop()
    sim.join(timeout=5)


def went_round(sim: RecordingSimulation, wait_for: Callable[..., None], times: int = 3) -> None:
    """Wait until the thread has gone round its loop ``times`` times: each round applies one
    queued command, so whatever it does between rounds (advance, rebuild) had its chance."""
    for _ in range(times):
        done = threading.Event()
        sim.submit(lambda session: done.set(), "barrier")  # noqa: B023 (waited on at once)
        wait_for(done.is_set, what="a round of the simulation thread")


# The pacing may catch up a backlog of up to a quarter second (``_backlog_cap``) at once.
CATCH_UP = 0.25


def test_sim_thread_keeps_real_time_and_pauses(
    sim: RecordingSimulation, wait_for: Callable[..., None]
) -> None:
    """At 1x simulated time never runs ahead of the wall clock (however slow the machine, it
    may fall behind); paused, it stands still; a single step is one control step."""
    wall, start = time.monotonic(), sim.session.time
    wait_for(lambda: sim.session.time >= start + 1.0, what="a simulated second")
    simulated, elapsed = sim.session.time - start, time.monotonic() - wall
    assert simulated <= elapsed + CATCH_UP + sim.session.config.control_dt
    sim.set_playing(False)
    wait_for(lambda: not sim.frame.playing, what="the pause")
    paused_at = sim.session.time
    went_round(sim, wait_for)
    assert sim.session.time == paused_at
    sim.step_once()
    wait_for(lambda: sim.session.time > paused_at, what="the single step")
    assert sim.session.step_count == round(paused_at / sim.session.config.control_dt) + 1


def test_sim_thread_rejects_bad_values_and_keeps_running(
    sim: RecordingSimulation, wait_for: Callable[..., None]
) -> None:
    def bad(session: Session) -> None:
        session.config.controller.eps_c = 5.0

    sim.submit(bad, "eps_C")
    wait_for(lambda: sim.messages, what="a message")
    assert "eps_C failed" in sim.messages[0] and "less than or equal to 1" in sim.messages[0]
    assert sim.session.config.controller.eps_c == HomeokineticConfig().eps_c
    sim.rebuild(scene="no-such-scene")
    wait_for(lambda: len(sim.messages) == 2, what="a second message")
    assert "unknown scene" in sim.messages[1]
    running_at = sim.session.time
    wait_for(lambda: sim.session.time > running_at + 0.1, what="time going on")


def test_an_exception_in_a_step_pauses_and_is_shown(
    sim: RecordingSimulation, wait_for: Callable[..., None]
) -> None:
    def break_the_model(session: Session) -> None:
        session.config.controller.regularization = 0.0
        session.set_sensors("axis+ir")  # more sensors than motors: advance refuses lambda = 0

    sim.submit(break_the_model, "break")
    wait_for(lambda: sim.frame.error is not None, what="the error")
    assert "regularization" in sim.frame.error and not sim.frame.playing
    assert any("stopped" in m for m in sim.messages)

    def repair(session: Session) -> None:
        session.config.controller.regularization = 1e-3

    sim.submit(repair, "repair")
    sim.reset()
    sim.set_playing(True)
    wait_for(lambda: sim.frame.error is None and sim.frame.playing, what="running again")
    wait_for(lambda: sim.session.time > 0.2, what="time going on")


def test_rebuild_makes_a_new_world(sim: RecordingSimulation, wait_for: Callable[..., None]) -> None:
    world = sim.frame.layout.world_version
    sim.rebuild(robots=3)
    wait_for(lambda: sim.frame.layout.robot_count == 3, what="three robots")
    assert sim.frame.layout.world_version == world + 1
    assert sim.frame.poses.centre.shape == (3, 3)


def test_rebuild_requests_queued_together_build_one_world(
    sim: RecordingSimulation, wait_for: Callable[..., None]
) -> None:
    release = threading.Event()
    sim.submit(lambda session: release.wait(5), "hold")  # the requests below queue up behind
    world = sim.frame.layout.world_version
    for robots in range(2, 9):  # a slider dragged from 2 to 8
        sim.rebuild(robots=robots)
    release.set()
    wait_for(lambda: sim.frame.layout.robot_count == 8, what="eight robots")
    went_round(sim, wait_for)  # a second world, if any, would be built by now
    assert sim.frame.layout.world_version == world + 1


def test_choosing_a_scene_applies_its_recommended_settings_and_says_so(
    sim: RecordingSimulation, wait_for: Callable[..., None]
) -> None:
    from letitroll.core.world.scene import load_scene_info

    recommended = load_scene_info("corridor").recommended
    assert recommended, "the corridor's sidecar recommends settings"
    assert sim.session.config.sensors.kind == "axis"
    sim.rebuild(scene="corridor")
    wait_for(lambda: sim.session.config.scene == "corridor", what="the corridor")
    assert sim.session.config.sensors.kind == recommended["sensors"]["kind"]
    assert sim.session.config.controller.rule == recommended["controller"]["rule"]
    wait_for(lambda: any("experiment's settings" in m for m in sim.messages), what="the message")
    message = next(m for m in sim.messages if "experiment's settings" in m)
    assert "sensors.kind = " + recommended["sensors"]["kind"] in message
    sim.rebuild(robots=2)  # the same scene again: nothing re-applied over the user's choice
    wait_for(lambda: sim.session.config.robots == 2, what="two spheres")
    assert sum("experiment's settings" in m for m in sim.messages) == 1


def test_each_scene_runs_what_its_experiment_uses_and_nothing_from_the_last_one(
    sim: RecordingSimulation, wait_for: Callable[..., None]
) -> None:
    """Corridor, basin, hills, plane: the sensors, the rule and the rates of each world's own
    experiment, none carried over from the world before (IR from the corridor, eps_A from
    the hills); the frame's config copy and scene sidecar say the same."""
    from letitroll.app.sim_thread import differences
    from letitroll.core.world.scene import load_scene_info

    expected = {
        "corridor": ("ir", "invertmotornstep", 0.1, 0.1),
        "basin": ("axis", "homeokinetic", 0.1, HomeokineticConfig().eps_a),
        "hills": ("axis", "homeokinetic", 0.1, 0.02),
        "plane": ("axis", "homeokinetic", HomeokineticConfig().eps_c, HomeokineticConfig().eps_a),
    }
    for scene, (kind, rule, eps_c, eps_a) in expected.items():
        sim.rebuild(scene=scene)
        wait_for(lambda: sim.frame.config.scene == scene, what=scene)  # noqa: B023
        config = sim.frame.config
        got = (config.sensors.kind, config.controller.rule)
        got += (config.controller.eps_c, config.controller.eps_a)
        assert got == (kind, rule, eps_c, eps_a)
        assert sim.frame.scene_info == load_scene_info(scene)
        assert differences(config, sim.frame.scene_info) == []
    sim.submit(lambda s: s.set_controller("sox"), "rule switch")
    wait_for(lambda: sim.frame.config.controller.rule == "sox", what="sox")
    assert differences(sim.frame.config, sim.frame.scene_info) == [
        "controller.rule = sox (scene: homeokinetic)"
    ]


def test_a_robot_preset_builds_that_era_s_robot_and_back(
    sim: RecordingSimulation, wait_for: Callable[..., None]
) -> None:
    """paper2006 builds the 2006 sphere (its servo, stops, friction, IR from the shell), the
    sensors' kind and noise kept; lpzrobots again gives today's sphere, nothing of 2006 left."""
    today = SessionConfig()
    kind, noise = sim.session.config.sensors.kind, sim.session.config.sensors.noise
    sim.rebuild(robot_preset="paper2006")
    wait_for(lambda: sim.session.config.robot_preset == "paper2006", what="the 2006 sphere")
    robot, sensors = sim.session.config.robot, sim.session.config.sensors
    assert (robot.servo_kind, robot.slider_stop, robot.friction) == ("pid2005", 1.1, 2.0)
    assert (sensors.ir_inset, sensors.ir_order) == (0.0, "lpzrobots")
    assert (sensors.kind, sensors.noise) == (kind, noise)
    sim.rebuild(robot_preset="lpzrobots")
    wait_for(lambda: sim.session.config.robot_preset == "lpzrobots", what="today's sphere")
    assert sim.session.config.robot == today.robot
    assert sim.session.config.sensors.ir_inset == today.sensors.ir_inset
