"""Every physical field of the robot and of the physics acts: changing it changes the motion.

Each case starts the sphere rolling (1 diameter/s along x) and spinning about the vertical,
runs the closed loop for 2 s (servos, yaw damping, contacts, the rule's small motor values)
and compares the sphere's and the masses' places with the same run at the defaults. A field
without effect leaves them bit for bit the same; every case here must move them by at least
a millimetre (0.002 diameters), far above any rounding of the CPU. A value that cannot act
under the chosen settings is refused instead (rolling and torsional friction off condim 6).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from letitroll.core.config import RobotConfig, SessionConfig
from letitroll.core.session.session import Session

SECONDS = 2.0
MOVED = 0.002  # diameters (radius 0.5: 1 mm)

# field -> (changed value, other fields it needs to act); every RobotConfig field is listed
ROBOT_CASES: dict[str, tuple[Any, dict[str, Any]]] = {
    "radius": (0.6, {}),
    "shell_mass": (0.5, {}),
    "shell_inertia_factor": (2 / 3, {}),
    "slider_mass": (0.5, {}),
    "travel": (0.35, {}),
    "motor_sign": (1, {}),
    "servo_kp": (300.0, {}),
    "servo_kd": (0.5, {}),
    "servo_ki": (5.0, {}),
    "servo_force_limit": (2.0, {}),
    "servo_kind": ("pid2005", {}),
    "servo_lowpass": (0.5, {"servo_kind": "pid2005"}),
    "slider_stop": (1.0, {"servo_kp": 5.0}),  # weak servos: gravity pulls the masses to the stops
    "friction": (0.05, {}),
    "rolling_friction": (0.05, {"contact_condim": 6}),
    "air_drag": (0.5, {}),
    "torsional_friction": (0.05, {"contact_condim": 6}),
    "contact_condim": (6, {}),
    "contact_timeconst": (0.02, {}),
    "contact_dampratio": (0.3, {}),
    "contact_dmin": (0.9, {}),
    "contact_dmax": (0.6, {}),
    "contact_width": (0.001, {}),
    "contact_stiffness": (2000.0, {}),
    "contact_damping": (25.0, {"contact_stiffness": 2000.0}),
    "yaw_damping": (1.0, {}),
    "yaw_damping_threshold": (5.0, {}),
}
SESSION_CASES: dict[str, Any] = {
    "physics_dt": 0.005,
    "impratio": 10.0,
    "cone": "elliptic",
    "physics_substeps": 4,
}


def places(robot: dict[str, Any], session: dict[str, Any]) -> np.ndarray:
    """Sphere centre and the masses' slider places after SECONDS from a rolling, spinning start."""
    config = SessionConfig(scene="plane", seed=3, **session)
    config.robot = RobotConfig(**robot)
    run = Session(config)
    qvel = int(run.world.qvel_adr[0])
    radius = config.robot.radius
    speed = 2 * radius  # 1 diameter/s
    run.data.qvel[qvel : qvel + 6] = [speed, 0.0, 0.0, 0.0, speed / radius, 1.5]
    run.advance(round(SECONDS / config.control_dt))
    qpos = int(run.world.qpos_adr[0])
    slider = run.data.qpos[run.world.slider_qpos[0]] / (2 * radius)
    return np.concatenate([run.data.qpos[qpos : qpos + 3] / (2 * radius), slider])


def test_every_robot_field_has_a_case() -> None:
    assert set(ROBOT_CASES) == set(RobotConfig.model_fields)


@pytest.mark.parametrize("field", sorted(ROBOT_CASES))
def test_each_robot_field_changes_the_motion(field: str) -> None:
    value, needs = ROBOT_CASES[field]
    before = places(needs, {})
    after = places({**needs, field: value}, {})
    assert np.abs(after - before).max() > MOVED, f"{field} {value!r} left the motion unchanged"


@pytest.mark.parametrize("field", sorted(SESSION_CASES))
def test_each_physics_field_changes_the_motion(field: str) -> None:
    before = places({}, {})
    after = places({}, {field: SESSION_CASES[field]})
    assert np.abs(after - before).max() > MOVED, f"{field} left the motion unchanged"


def test_the_same_run_twice_is_the_same() -> None:
    """The comparison's floor: without a change nothing moves, bit for bit."""
    assert np.array_equal(places({}, {}), places({}, {}))


@pytest.mark.parametrize("field", ["rolling_friction", "torsional_friction"])
def test_a_friction_that_cannot_act_is_refused(field: str) -> None:
    with pytest.raises(ValueError, match=f"{field} 0.005 acts only with contact_condim 6"):
        RobotConfig(**{field: 0.005})
    RobotConfig(**{field: 0.005, "contact_condim": 6})  # where it acts it is taken


def test_a_contact_damping_without_its_spring_is_refused() -> None:
    with pytest.raises(ValueError, match="contact_damping 25 acts only with contact_stiffness"):
        RobotConfig(contact_damping=25.0)
    RobotConfig(contact_stiffness=2000.0, contact_damping=25.0)  # with its spring it is taken
