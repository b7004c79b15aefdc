"""The paper's era of LpzRobots' sphere (robot_preset paper2006): its 2005 servo, stops,
contacts and IR order, against today's."""

from __future__ import annotations

import numpy as np
import pytest

from letitroll.core.config import ROBOT_PRESETS, SessionConfig
from letitroll.core.session.session import Session

ERA = "paper2006"


def hold_z(config: SessionConfig, seconds: float = 3.0) -> tuple[Session, float]:
    """Ask the vertical (z) mass for +travel on an upright sphere; its place after that."""
    session = Session(config)
    targets = np.zeros((round(seconds / config.control_dt), 1, 3))
    targets[:, 0, 2] = config.robot.travel
    session.replay_targets(targets)
    return session, float(session.data.qpos[session.world.slider_qpos[0, 2]])


def test_the_2005_servo_sags_by_g_over_three_kp_where_todays_integral_takes_the_sag_out():
    """The 2005 'integral' settles at KI e = 2 e, so the static stiffness is 3 KP = 600 N/m
    and the held mass hangs g/600 below its target; today's true integral cancels the sag."""
    era = SessionConfig(robot_preset=ERA)
    _, place = hold_z(era)
    expected_sag = (
        9.81
        * era.robot.slider_mass
        / ((1 + era.robot.servo_ki) * era.robot.servo_kp * era.robot.slider_mass)
    )
    assert era.robot.travel - place == pytest.approx(expected_sag, rel=0.05)
    today = SessionConfig()
    _, place_today = hold_z(today, seconds=30.0)
    assert abs(today.robot.travel - place_today) < 0.2 * expected_sag


def test_a_jumping_target_kicks_todays_servo_but_not_the_2005_one():
    """A horizontal mass at rest, its target jumping to +travel: the 2005 servo's first force
    is KP (e + 0.05 KI e), its D being on the (still zero) velocity; today's D on the error's
    rate kicks to its bound (0.9) and the force to its limit."""
    forces = {}
    for preset in (ERA, "lpzrobots"):
        config = SessionConfig(robot_preset=preset)
        session = Session(config)
        session.replay_targets(np.zeros((50, 1, 3)))  # at rest, the servo started
        jump = np.zeros((1, 1, 3))
        jump[0, 0, 0] = config.robot.travel
        session.replay_targets(jump)
        forces[preset] = float(session.data.ctrl[session.world.ctrl_adr[0, 0]])
    era = SessionConfig(robot_preset=ERA).robot
    e = era.travel
    expected = era.servo_kp * era.slider_mass * (e + era.servo_lowpass * era.servo_ki * e)
    assert forces[ERA] == pytest.approx(expected, rel=0.02)
    assert forces["lpzrobots"] == pytest.approx(SessionConfig().robot.servo_force_limit)


def test_the_eras_ir_values_come_in_lpzrobots_order():
    """The same pose gives the same six distances, ours as x+ x- y+ y- z+ z-, the era's as
    y+ y- x- x+ z- z+: near a wall in +x only x+ sees it (our 0th, the era's 3rd)."""
    values = {}
    for order in ("ours", "lpzrobots"):
        config = SessionConfig(scene="corridor", seed=0)
        config.sensors.kind = "ir"
        config.sensors.noise = 0.0
        config.sensors.ir_order = order
        session = Session(config)
        values[order] = session.sensor_values()[0]
    assert np.any(values["ours"] > 0)
    np.testing.assert_array_equal(values["lpzrobots"], values["ours"][[2, 3, 1, 0, 5, 4]])


def test_the_preset_fills_what_a_config_leaves_unset_and_old_configs_are_todays():
    era = SessionConfig.model_validate({"robot_preset": ERA, "robot": {"friction": 1.0}})
    assert era.robot.friction == 1.0  # set explicitly: wins
    assert era.robot.servo_kind == "pid2005" and era.robot.slider_stop == 1.1
    assert era.robot.yaw_damping == 0.0 and era.sensors.ir_inset == 0.0
    assert SessionConfig.model_validate(era.model_dump()) == era  # a snapshot's round trip
    old = SessionConfig.model_validate({"scene": "plane"})  # a config from before presets
    assert old.robot_preset == "lpzrobots" and old.robot.servo_kind == "pid2007"
    assert all(getattr(old.robot, k) != v for k, v in ROBOT_PRESETS[ERA]["robot"].items()
               if k not in ("shell_mass", "slider_mass", "travel", "servo_lowpass"))  # fmt: skip


def test_assigning_a_field_of_an_era_config_keeps_its_robot():
    config = SessionConfig(robot_preset=ERA)
    config.controller = SessionConfig().controller.model_copy()
    config.seed = 3
    assert config.robot.servo_kind == "pid2005" and config.robot.friction == 2.0
    Session(config)  # builds


def test_motor_plus_one_puts_the_mass_at_minus_travel_as_in_lpzrobots():
    """LpzRobots' slider joint measures the shell against the mass (ODE: body 1 relative to
    body 2), so its motor +1 sends the mass to -travel; ours does the same (motor_sign -1)."""
    places = {}
    for sign in (-1, 1):
        config = SessionConfig()
        config.sensors.noise = 0.0
        config.robot.motor_sign = sign
        session = Session(config)
        session.arrays.H[0] = [0.0, 0.0, np.arctanh(0.8)]  # y_z = 0.8 held (C = 0): no roll
        session.arrays.C[0] = 0.0
        config.controller.eps_c = config.controller.eps_a = 0.0
        session.run(2.0)
        places[sign] = session.data.qpos[session.world.slider_qpos[0, 2]] / config.robot.travel
    assert places[-1] < -0.5 and places[1] > 0.5, places  # (z is vertical: it sags)
    assert SessionConfig().robot.motor_sign == -1


def test_a_snapshot_from_before_the_motor_sign_resumes_with_the_old_one():
    from letitroll.core.snapshot import Snapshot

    session = Session(SessionConfig())
    data = session.snapshot().model_dump(mode="json")
    del data["config"]["robot"]["motor_sign"]
    assert Snapshot.model_validate(data).config.robot.motor_sign == 1
    assert SessionConfig().robot.motor_sign == -1  # a new config: LpzRobots' way


def test_the_papers_rule_learns_alike_under_either_motor_sign():
    """Mirrored start (C, H, A negated) under the other sign: the very same run, so the
    motors' sign cannot change the paper's rule's statistics (DESIGN.md), unlike the rules
    that start from C = I or A = I."""
    paths = []
    for sign in (1, -1):
        session = Session(SessionConfig.model_validate({"seed": 3, "robot": {"motor_sign": sign}}))
        if sign == -1:
            for name in ("C", "A", "H"):
                getattr(session.arrays, name)[...] *= -1
        paths.append(session.run(20.0).position[:, 0, :2])
    assert np.abs(paths[0][-1] - paths[0][0]).max() > 5.0  # it rolled
    np.testing.assert_array_equal(paths[0], paths[1])


def test_a_2006_snapshot_from_before_the_axis_reading_resumes_as_saved():
    """A paper2006 snapshot saved while the preset read row 2 of R resumes reading row 2, and
    goes on exactly as the session it was saved from; a new paper2006 config reads column 2."""
    from letitroll.core.snapshot import Snapshot

    config = SessionConfig.model_validate(
        {"seed": 2, "robot_preset": ERA, "sensors": {"axis_reading": "z_projection"}}
    )
    session = Session(config)
    session.run(5.0)
    data = session.snapshot().model_dump(mode="json")
    del data["config"]["sensors"]["axis_reading"]
    resumed = Session.from_snapshot(Snapshot.model_validate(data))
    assert resumed.config.sensors.axis_reading == "z_projection"
    assert resumed.config.robot_preset == ERA
    np.testing.assert_array_equal(resumed.run(5.0).position, session.run(5.0).position)
    assert SessionConfig(robot_preset=ERA).sensors.axis_reading == "z_axis"


def test_choosing_another_robot_in_the_lab_carries_no_value_of_the_old_one_over():
    """The lab's Robot choice rebuilds from the session's settings: to and from the ODE
    preset (whose cone, impratio and substeps sit at the config's top level) and the 2006
    sphere, the result is the chosen preset's sphere as a fresh config has it."""
    from letitroll.app.sim_thread import robot_preset_settings

    for old, new in [("lpzrobots-ode", "lpzrobots"), ("lpzrobots", "lpzrobots-ode"),
                     ("lpzrobots-ode", ERA), (ERA, "lpzrobots-ode")]:  # fmt: skip
        settings = SessionConfig(robot_preset=old, seed=5).model_dump(mode="json")
        chosen = SessionConfig.model_validate(robot_preset_settings(settings, new))
        assert chosen == SessionConfig(robot_preset=new, seed=5), (old, new)
