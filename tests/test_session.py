"""Reproducibility, chunking, several robots, and the robot's physical make-up."""

import numpy as np
import pytest

from letitroll.core.config import SessionConfig
from letitroll.core.session.session import Session


def trajectory_of(config: SessionConfig, seconds: float = 20.0) -> np.ndarray:
    session = Session(config)
    t = session.run(seconds)
    return np.concatenate([t.position.ravel(), t.sensors.ravel(), t.motors.ravel()])


def test_same_seed_gives_identical_trajectories():
    first = trajectory_of(SessionConfig(seed=11))
    second = trajectory_of(SessionConfig(seed=11))
    assert np.array_equal(first, second)


def test_another_seed_gives_another_trajectory():
    assert not np.array_equal(
        trajectory_of(SessionConfig(seed=1)), trajectory_of(SessionConfig(seed=2))
    )


def test_chunking_does_not_change_the_run():
    whole = Session(SessionConfig(seed=4))
    whole.advance(1500)
    pieces = Session(SessionConfig(seed=4))
    for chunk in (1, 7, 492, 1000):
        pieces.advance(chunk)
    assert np.array_equal(whole.data.qpos, pieces.data.qpos)
    assert np.array_equal(whole.arrays.C, pieces.arrays.C)
    a, b = whole.recorder.trajectory(), pieces.recorder.trajectory()
    assert np.array_equal(a.t, b.t) and np.array_equal(a.position, b.position)


def test_config_changes_take_effect_between_steps():
    session = Session(SessionConfig(seed=0))
    session.advance(100)
    frozen = session.arrays.C.copy()
    session.config.controller.eps_c = 0.0
    session.config.controller.eps_a = 0.0
    session.advance(100)
    assert np.array_equal(session.arrays.C, frozen)


def test_switching_sensors_reshapes_and_resets_the_controller():
    session = Session(SessionConfig(seed=0))
    session.advance(50)
    session.set_sensors("axis+ir")
    assert session.arrays.C.shape == (1, 3, 9)
    session.advance(50)
    assert np.isfinite(session.arrays.C).all()


def test_several_robots_each_with_a_controller():
    session = Session(SessionConfig(robots=3, seed=0))
    trajectory = session.run(10.0)
    assert trajectory.position.shape[1:] == (3, 3)
    assert session.arrays.C.shape == (3, 3, 3)
    assert not np.array_equal(session.arrays.C[0], session.arrays.C[1])


def test_recording_rate_is_at_least_ten_rows_per_second():
    trajectory = Session(SessionConfig()).run(5.0)
    assert len(trajectory.t) >= 50
    assert np.all(np.diff(trajectory.t) > 0)


def test_robot_masses_collide_with_nothing_and_servos_are_force_limited():
    session = Session(SessionConfig())
    model = session.model
    names = session.world.robot_names[0]
    for axis in "xyz":
        body = model.body(names.mass_body(axis))
        geoms = np.flatnonzero(model.geom_bodyid == body.id)
        assert geoms.size == 1
        assert model.geom_contype[geoms[0]] == 0 and model.geom_conaffinity[geoms[0]] == 0
        actuator = model.actuator(names.servo(axis))
        assert actuator.forcelimited[0]
    sphere = session.world.body_ids[0]
    assert np.array_equal(model.body_ipos[sphere], np.zeros(3)), "shell mass at the centre"
    total = model.body_subtreemass[sphere]
    config = session.config.robot
    assert total == pytest.approx(config.shell_mass + 3 * config.slider_mass)


def test_motor_value_one_moves_a_mass_to_the_end_of_its_travel():
    """y = +1 moves a mass to +travel within a second. On the vertical axis the servo's
    integral then takes out its sag under gravity (g / KP at first); on a horizontal one the
    shifted weight rocks the sphere, and the mass swings about +travel."""
    session = Session(SessionConfig())
    robot = session.config.robot
    sag = 9.81 / (robot.servo_kp * robot.slider_mass)
    for axis_index in range(3):
        session.reset()
        slider = session.world.slider_qpos[0, axis_index]
        targets = np.zeros((100, 1, 3))
        targets[:, 0, axis_index] = robot.travel  # what y = +1 on this axis asks for
        session.replay_targets(targets)
        assert session.data.qpos[slider] > robot.travel - sag - 0.01
        if axis_index == 2:  # z points up at the start
            session.replay_targets(np.repeat(targets, 10, axis=0))
            assert session.data.qpos[slider] == pytest.approx(robot.travel, abs=0.05 * sag)


def test_the_servo_swings_a_mass_past_a_fast_target_as_lpzrobots_does():
    """The PID is under-damped: a mass chasing a 1 Hz full-travel sine overshoots it (their
    masses reach about 1.5 travel), where a critically damped servo would fall short."""
    session = Session(SessionConfig())
    robot = session.config.robot
    t = np.arange(300) * session.config.control_dt
    targets = np.zeros((len(t), 1, 3))
    targets[:, 0, 0] = robot.travel * np.sin(2 * np.pi * t)
    slider = session.world.slider_qpos[0, 0]
    reached = 0.0
    for row in range(len(t)):
        session.replay_targets(targets[row : row + 1])
        reached = max(reached, abs(session.data.qpos[slider]))
    assert 1.1 * robot.travel < reached <= robot.slider_stop * robot.travel + 0.02


def sensor_noise(correlation: float, seconds: float = 60.0) -> np.ndarray:
    """The noise the controller sees on a sphere held still (motors off, nothing learned)."""
    config = SessionConfig(seed=0, record_hz=100.0)
    config.sensors.noise = 0.05
    config.sensors.noise_correlation = correlation
    config.controller.eps_c = 0.0
    config.controller.eps_a = 0.0
    config.controller.init_scale = 0.0
    trajectory = Session(config).run(seconds)
    return trajectory.sensors[:, 0, :] - np.array([0.0, 0.0, 1.0])


@pytest.mark.parametrize("correlation", [0.0, 0.9])
def test_noise_has_the_set_strength_and_colour(correlation):
    noise = sensor_noise(correlation)
    assert noise.std() == pytest.approx(0.05, rel=0.1)
    lag_one = np.mean([np.corrcoef(noise[1:, i], noise[:-1, i])[0, 1] for i in range(3)])
    assert lag_one == pytest.approx(correlation, abs=0.05)


def test_a_changed_rule_buffer_restarts_the_rule_instead_of_reading_a_wrong_layout():
    from letitroll.core.controllers.registry import controller_config

    config = SessionConfig(seed=1)
    config.controller = controller_config("invertmotornstep")
    session = Session(config)
    session.advance(100)
    old_size = session.arrays.rule_state.shape[1]
    session.config.controller.buffersize = 20  # as the lab's number box would
    session.config.controller.eps_c = 0.05
    session.advance(100)
    assert session.arrays.rule_state.shape[1] < old_size
    assert np.isfinite(session.arrays.C).all()


def test_each_sphere_runs_its_own_rule_and_a_switch_leaves_the_others_learning():
    from letitroll.core.controllers.registry import controller_config

    config = SessionConfig(seed=2, robots=3)
    config.own_controllers = {1: controller_config("sox"), 2: controller_config("dep")}
    session = Session(config)
    session.advance(500)
    assert session.status().rules == ("homeokinetic", "sox", "dep")
    assert session.arrays.rule_state.shape[1] == 3 * 3 + 12 * 3  # DEP's, the widest
    learnt = session.arrays.C[0].copy()
    session.set_controller("invertmotornstep", "set_a", robot=2)
    assert np.array_equal(session.arrays.C[0], learnt)  # sphere 0 keeps what it learnt
    np.testing.assert_array_equal(session.arrays.C[2], np.eye(3))  # sphere 2 starts anew
    session.advance(300)
    assert session.status().rules == ("homeokinetic", "sox", "invertmotornstep")
    assert np.isfinite(session.arrays.C).all() and not session.arrays.reinitialisations.any()
    with pytest.raises(ValueError, match="no sphere 5"):
        session.set_controller("sox", robot=5)


def test_mixed_rules_give_the_same_run_as_each_rule_alone():
    """A sphere's rule row and its draws do not depend on what its neighbours run: sphere 0
    with DEP next to a Sox sphere equals DEP next to a DEP sphere (same noise draws)."""
    from letitroll.core.controllers.registry import controller_config

    runs = []
    for neighbour in ("sox", "dep"):
        config = SessionConfig(seed=7, robots=2)
        config.controller = controller_config("dep")
        config.own_controllers = {1: controller_config(neighbour)}
        session = Session(config)
        session.advance(5)
        runs.append(session.arrays.y_prev[0].copy())
    np.testing.assert_array_equal(runs[0], runs[1])
