"""What the readout and a session's snapshot read and write of a Session, as a Protocol.

``readout.py`` and ``session_snapshot.py`` are used by ``session.py``; typing their argument
with this Protocol (Session has all of it) rather than with Session keeps the imports one way,
for the type checker too: session -> readout, session_snapshot -> session_parts, never back.
"""

from __future__ import annotations

from typing import Any, Protocol

import mujoco
import numpy as np

from ..config import SessionConfig
from ..controllers.arrays import ControllerArrays
from ..controllers.registry import Controller
from ..loop.emergence import EmergenceWatch
from ..loop.recorder import TrajectoryRecorder
from ..world.build import World


class SessionParts(Protocol):
    config: SessionConfig
    world: World
    model: mujoco.MjModel
    data: mujoco.MjData
    recorder: TrajectoryRecorder
    arrays: ControllerArrays
    controllers: list[Controller]
    emergence: EmergenceWatch
    noise_rng: np.random.Generator
    controller_rngs: list[np.random.Generator]
    noise_state: np.ndarray
    servo_state: np.ndarray
    step_count: int
    _bodies: Any  # the cffi ltrBody array

    @property
    def n_sensors(self) -> int: ...

    @property
    def robot_count(self) -> int: ...

    @property
    def time(self) -> float: ...

    @property
    def emergence_time_s(self) -> float | None: ...

    @emergence_time_s.setter
    def emergence_time_s(self, value: float | None) -> None: ...
