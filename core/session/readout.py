"""Read-only copies of a session for viewers: where everything is and how learning goes.

They are copies, so a viewer in another thread can hold them while the session runs on.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..config import N_MOTORS
from ..controllers.registry import RULES
from ..loop import closed_loop
from ..loop.native import ffi, lib, pointer
from ..world.robot import AXES

if TYPE_CHECKING:
    from .session_parts import SessionParts as Session

Array = NDArray[np.float64]

PUSH_SPEED = 2.0  # diameters per second added by one push


@dataclass(frozen=True)
class Poses:
    """Every robot's pose: sphere centres (R, 3), orientations wxyz (R, 4), masses (R, 3, 3)."""

    centre: Array
    wxyz: Array
    masses: Array  # world positions of the x, y and z mass of each robot
    qpos: Array | None = None  # the whole generalised position, for recording a video


@dataclass(frozen=True)
class Status:
    """The session at one moment: time, and per robot speed, |xi|, E, C, A and eigenvalues."""

    time: float
    step_count: int
    speed: Array  # (R,) rolling speed in the x-y plane, diameters per second
    xi_norm: Array  # (R,)
    error: Array  # (R,)
    C: Array  # (R, m, n)
    A: Array  # (R, n, m)
    eigenvalues: NDArray[np.complex128]  # (R, m) of each rule's loop matrix, largest first
    reinitialisations: NDArray[np.int64]  # (R,)
    rules: tuple[str, ...] = ()  # the learning rule each robot runs
    extra: Array | None = None  # (R, n, n) each rule's extra matrix, top-left (Session.status)
    # (R,) when rolling emerged (s; None: not yet, core/loop/emergence.py), the mean speed
    # of the last minute (diameters/s) and the line saying what is known of emergence
    emergence_s: tuple[float | None, ...] = ()
    steady_speed: tuple[float | None, ...] = ()
    emergence_messages: tuple[str, ...] = ()


def push_velocity(rng: np.random.Generator, diameter: float) -> Array:
    """A random horizontal kick: PUSH_SPEED diameters per second in a random direction."""
    angle = rng.uniform(0.0, 2.0 * np.pi)
    return PUSH_SPEED * diameter * np.array([np.cos(angle), np.sin(angle), 0.0])


def poses_of(session: Session) -> Poses:
    """Copies of every robot's centre, orientation and mass positions, for drawing
    (the masses' places computed for the state now)."""
    mujoco.mj_kinematics(session.model, session.data)
    qpos, w = session.data.qpos, session.world
    mass_ids = np.array(
        [[session.model.body(names.mass_body(axis)).id for axis in AXES] for names in w.robot_names]
    )
    return Poses(
        centre=np.stack([qpos[a : a + 3] for a in w.qpos_adr]).copy(),
        wxyz=np.stack([qpos[a + 3 : a + 7] for a in w.qpos_adr]).copy(),
        masses=session.data.xpos[mass_ids].copy(),
        qpos=session.data.qpos.copy(),
    )


def status_of(session: Session) -> Status:
    """Copies of time, speeds and the learning state of every robot now, for plots and
    panels (speed and |xi| by the loop's own ``ltr_status``)."""
    a = session.arrays
    speed, xi_norm = np.zeros(session.robot_count), np.zeros(session.robot_count)
    values = ffi.new("ltrStatus *", {"speed": pointer(speed), "xi_norm": pointer(xi_norm)})
    lib.ltr_status(
        closed_loop.data_pointer(session.data), session._bodies, session.robot_count,
        session.config.robot.radius, pointer(a.xi), session.n_sensors, values,
    )  # fmt: skip
    return Status(
        time=session.time,
        step_count=session.step_count,
        speed=speed,
        xi_norm=xi_norm,
        error=a.error.copy(),
        C=a.C.copy(),
        A=a.A.copy(),
        eigenvalues=loop_eigenvalues(session),
        reinitialisations=a.reinitialisations.copy(),
        rules=tuple(c.rule for c in session.config.robot_controllers()),
        extra=extra_matrices(session),
        emergence_s=session.emergence.times(),
        steady_speed=session.emergence.steady_speeds(),
        emergence_messages=session.emergence.messages(),
    )


def extra_matrices(session: Session) -> Array:
    """Each robot's extra matrix (its rule's ``extra_matrix``: S for Sox, C_u for DEP) in
    the top-left of an (R, n, n) array; zeros for a rule that has none."""
    a, n = session.arrays, session.n_sensors
    out = np.zeros((session.robot_count, n, n))
    for r, c in enumerate(session.config.robot_controllers()):
        extra = RULES[c.rule].extra_matrix
        if extra is not None:
            matrix = extra.read(a.rule_state[r], n, N_MOTORS)
            out[r, : matrix.shape[0], : matrix.shape[1]] = matrix
    return out


def loop_eigenvalues(session: Session) -> NDArray[np.complex128]:
    """Eigenvalues of each robot's loop matrix (R, m), by its rule, largest first."""
    a = session.arrays
    return np.stack(
        [
            RULES[c.rule].loop_eigenvalues(a.C[r], a.A[r], a.rule_state[r])
            for r, c in enumerate(session.config.robot_controllers())
        ]
    )
