"""The open-loop drive against LpzRobots' stored speeds (experiments/lpz_open_loop.py).

Both spheres driven by SineController's script, y_i = A sin(2 pi k / N + i pi / 2), on the
plane from rest; speed from 10 to 40 s. At A = 0.5, N = 25 (4 Hz) the default contact rolls
at about half LpzRobots' speed; ODE's linear contact spring (2000 N/m, 25 N s/m) on ours
brings it within 20 %. The resting sink is LpzRobots' too. At A = 1, N = 50 the masses run
fast along the axes of a spinning shell, and MuJoCo's 0.01 s step (the sliders' Coriolis
forces explicit) loses a fifth of the speed; four substeps with the servo's force held bring
it within 20 % of theirs. ODE's contact spring is integrated implicitly, which at 0.01 s adds
0.01 s x 2000 N/m = 20 N s/m to its 25: with 45 N s/m and the substeps, A = 1, N = 25 is
within 20 % too. At A = 1, N = 100 LpzRobots' sphere leaves a third of the drive's rate for
one circumference per period; what lets it is ODE's force-dependent slip (0.02 m/s per N):
MuJoCo's elliptic friction at impratio 1 on the spring is as compliant (0.025 m/s per N), at
impratio 100 it is rigid and the sphere stays slow (docs/lpzrobots.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from letitroll.core.config import SessionConfig
from letitroll.core.session.session import Session
from letitroll.experiments.lpz_open_loop import OPEN_LOOP_SPEEDS, RESTING_CENTRE_HEIGHT

SPRING = {"contact_stiffness": 2000.0, "contact_damping": 25.0}
HARD_FRICTION = {"cone": "elliptic", "impratio": 100.0}
SUBSTEPS = {"physics_substeps": 4}
ODE_STEP_SPRING = {"contact_stiffness": 2000.0, "contact_damping": 45.0}  # 25 + 0.01 x 2000
ODE_FRICTION = {"cone": "elliptic", "impratio": 1.0}  # as compliant as ODE's slip
SECONDS, SKIP, DT = 40.0, 10.0, 0.01
ODE_PRESET = "lpzrobots-ode"  # all of the above: the robot preset the grid was measured with


def test_the_ode_preset_is_the_setting_measured_against_lpzrobots() -> None:
    """The preset lays the spring with ODE's step damping, ODE's friction and the substeps
    under a config (docs/lpzrobots.md's grid); what a config sets itself wins."""
    config = SessionConfig(robot_preset=ODE_PRESET)
    robot = config.robot.model_dump()
    assert {k: robot[k] for k in ODE_STEP_SPRING} == ODE_STEP_SPRING
    assert (config.cone, config.impratio, config.physics_substeps) == ("elliptic", 1.0, 4)
    own = SessionConfig.model_validate({"robot_preset": ODE_PRESET, "physics_substeps": 2})
    assert own.physics_substeps == 2 and own.cone == "elliptic"
    assert SessionConfig.model_validate(config.model_dump()) == config  # a snapshot's trip
    today = SessionConfig()
    assert (today.cone, today.physics_substeps, today.robot.contact_stiffness) == (
        "pyramidal",
        1,
        0.0,
    )  # the default sphere is unchanged


def open_loop_run(
    amplitude: float,
    period: int,
    robot: dict[str, Any],
    world: dict[str, Any],
    seconds: float = SECONDS,
    preset: str = "lpzrobots",
):
    """Centre positions (rows every 0.1 s) of ours under the sine drive, with yaw damping."""
    config = SessionConfig(
        scene="plane", physics_dt=DT, control_every=1, robot_preset=preset, **world
    )
    config.robot = config.robot.model_copy(update=robot)
    session, r = Session(config), config.robot
    body, qvel = int(session.world.body_ids[0]), int(session.world.qvel_adr[0])
    qpos = int(session.world.qpos_adr[0])
    steps = round(seconds / DT)
    k, i = np.arange(steps)[:, None], np.arange(3)[None, :]
    targets = amplitude * np.sin(2 * np.pi * k / period + i * np.pi / 2) * r.travel * r.motor_sign
    rows = []
    for step in range(steps):
        if step % 10 == 0:
            rows.append([step * DT, *session.data.qpos[qpos : qpos + 3]])
        rotation = session.data.xmat[body].reshape(3, 3)
        w_z = float(rotation[2] @ session.data.qvel[qvel + 3 : qvel + 6])
        damped = abs(w_z) > r.yaw_damping_threshold
        session.data.xfrc_applied[body, 5] = -r.yaw_damping * w_z if damped else 0.0
        session.replay_targets(targets[step : step + 1, None, :])
    return np.array(rows)


def speed(rows: np.ndarray, skip: float = SKIP) -> float:
    """Mean speed of the centre after ``skip`` seconds, diameters (1 m) per second."""
    keep = rows[rows[:, 0] >= skip - 1e-9]
    return float(np.sum(np.linalg.norm(np.diff(keep[:, 1:3], axis=0), axis=1))) / (
        keep[-1, 0] - keep[0, 0]
    )


def test_the_contact_spring_matches_lpzrobots_at_a_fast_drive() -> None:
    theirs = OPEN_LOOP_SPEEDS[(0.5, 25)]
    with_spring = speed(open_loop_run(0.5, 25, SPRING, HARD_FRICTION))
    default = speed(open_loop_run(0.5, 25, {}, {}))
    assert with_spring == pytest.approx(theirs, rel=0.2)
    assert default < 0.7 * theirs  # the difference the spring removes, so the test can fail


def test_the_contact_spring_sinks_the_resting_sphere_as_ode_does() -> None:
    rows = open_loop_run(0.0, 25, SPRING, HARD_FRICTION)
    assert rows[-1, 3] == pytest.approx(RESTING_CENTRE_HEIGHT, abs=0.002)


def test_substeps_bring_the_strong_drive_to_lpzrobots_speed() -> None:
    theirs = OPEN_LOOP_SPEEDS[(1.0, 50)]
    substepped = speed(open_loop_run(1.0, 50, SPRING, {**HARD_FRICTION, **SUBSTEPS}))
    one_step = speed(open_loop_run(1.0, 50, SPRING, HARD_FRICTION))
    assert substepped == pytest.approx(theirs, rel=0.2)
    assert one_step < 0.85 * theirs  # the step error the substeps remove, so the test can fail


def test_odes_step_damping_brings_the_fastest_strong_drive_to_lpzrobots_speed() -> None:
    theirs = OPEN_LOOP_SPEEDS[(1.0, 25)]
    ode_step = speed(open_loop_run(1.0, 25, ODE_STEP_SPRING, {**HARD_FRICTION, **SUBSTEPS}))
    spring_alone = speed(open_loop_run(1.0, 25, SPRING, {**HARD_FRICTION, **SUBSTEPS}))
    assert ode_step == pytest.approx(theirs, rel=0.2)
    assert spring_alone < 0.75 * theirs  # the damping ODE's step adds, so the test can fail


def test_odes_slip_lets_the_strong_slow_drive_lock_as_lpzrobots_does() -> None:
    """LpzRobots' sphere locks at one circumference per period after 32 s (3.09 d/s); read
    from 45 s, so the test does not hang on when the spin-up leaves the slow state."""
    locked = np.pi  # one circumference (pi diameters) per period of 1 s (N = 100)
    slipping = speed(open_loop_run(1.0, 100, {}, {}, 60.0, ODE_PRESET), skip=45.0)
    rigid = speed(open_loop_run(1.0, 100, {}, {"impratio": 100.0}, 60.0, ODE_PRESET))
    assert slipping == pytest.approx(locked, rel=0.1)
    assert rigid < 0.5 * locked  # a third of the drive's rate: the slip is what lets it go
