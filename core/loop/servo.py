"""The slider servo of LpzRobots' sphere: a PID on each mass's position, run every physics step.

Written from the behaviour of their ``OneAxisServo`` and ``PID::step``: with e = target - x,
``F = clip(KP (e + I + D), +-limit)``, ``I += dt KI e`` bounded to +-0.5 and
``D = KD de/dt`` bounded to +-0.9, where de/dt is the error's finite difference, so a target
that moves kicks the mass along at once. The first step after a reset pushes nothing (the
PID has no previous error yet). KP 100 N/m on a 1 kg mass with KD 0.1 s is under-damped
(damping ratio about 0.6): a mass chasing a fast target swings past it, towards the stops at
1.3 travel. That swing is why their sphere rolls fast and keeps rolling; a critically damped
position actuator (what this project used before) rolls at half their speed and stalls at
walls.
"""

from __future__ import annotations

import numba
import numpy as np

# One servo's state, the last axis of the (R, 3, SERVO_STATE) array a Session keeps.
TARGET, INTEGRAL, LAST_ERROR, STARTED = 0, 1, 2, 3
SERVO_STATE = 4
INTEGRAL_BOUND = 0.5  # in the error's units (m), as LpzRobots bounds I
DERIVATIVE_BOUND = 0.9  # bound on D, in the error's units (m)


def servo_gains(
    kp_per_kg: float, slider_mass: float, kd: float, ki: float, limit: float
) -> np.ndarray:
    """(KP, KD, KI, force limit) of one servo: KP scales with the mass it drives."""
    return np.array([kp_per_kg * slider_mass, kd, ki, limit])


@numba.njit(cache=True, nogil=True)
def servo_forces(
    qpos: np.ndarray,
    ctrl: np.ndarray,
    ctrl_adr: np.ndarray,
    slider_qpos: np.ndarray,
    state: np.ndarray,
    gains: np.ndarray,
    dt: float,
) -> None:
    """Write every servo's force for the coming physics step into ``ctrl``.

    ``ctrl_adr`` and ``slider_qpos`` (R, 3) locate each servo's actuator and slider joint;
    ``state`` (R, 3, SERVO_STATE) holds its target, integral, last error and whether it has
    stepped; ``gains`` is ``servo_gains(...)``.
    """
    kp, kd, ki, limit = gains[0], gains[1], gains[2], gains[3]
    for r in range(state.shape[0]):
        for k in range(state.shape[1]):
            servo = state[r, k]
            force = 0.0
            error = servo[TARGET] - qpos[slider_qpos[r, k]]
            if servo[STARTED] != 0.0:
                rate = (error - servo[LAST_ERROR]) / dt
                integral = servo[INTEGRAL] + dt * ki * error
                servo[INTEGRAL] = min(INTEGRAL_BOUND, max(-INTEGRAL_BOUND, integral))
                derivative = min(DERIVATIVE_BOUND, max(-DERIVATIVE_BOUND, kd * rate))
                force = kp * (error + servo[INTEGRAL] + derivative)
                force = min(limit, max(-limit, force))
            servo[LAST_ERROR] = error
            servo[STARTED] = 1.0
            ctrl[ctrl_adr[r, k]] = force
