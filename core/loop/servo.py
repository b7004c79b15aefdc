"""The slider servo of LpzRobots' sphere: a PID on each mass's position, run every physics step.

The PID itself is C (``drive_servos`` in loop.c), written from the behaviour of their
``OneAxisServo`` and ``PID::step``: with e = target - x, ``F = clip(KP (e + I + D), +-limit)``,
``I += dt KI e`` bounded to +-INTEGRAL_BOUND and ``D = KD de/dt`` to +-DERIVATIVE_BOUND (set
here, handed to C in ``ltrPhysics``), where de/dt is the
error's finite difference, so a target that moves kicks the mass along at once. The first step
after a reset pushes nothing (the PID has no previous error yet). KP 100 N/m on a 1 kg mass
with KD 0.1 s is under-damped (damping ratio about 0.6): a mass chasing a fast target swings
past it, towards the stops at 1.3 travel. That swing is why their sphere rolls fast and keeps
rolling; a critically damped position actuator (what this project used before) rolls at half
their speed and stalls at walls.

This module names the servo state's layout for Python (snapshots, tests): the values are
loop.h's. The bounds are this module's: the loop reads them from ``ltrPhysics``.
"""

from __future__ import annotations

from .native import lib

INTEGRAL_BOUND = 0.5  # |I| of the 2007 PID, in length units (LpzRobots' OneAxisServo)
DERIVATIVE_BOUND = 0.9  # |D| of the 2007 PID, likewise

# One servo's state, the last axis of the (R, 3, SERVO_STATE) array a Session keeps.
TARGET = int(lib.LTR_SERVO_TARGET)
INTEGRAL = int(lib.LTR_SERVO_INTEGRAL)
LAST_ERROR = int(lib.LTR_SERVO_LAST_ERROR)
STARTED = int(lib.LTR_SERVO_STARTED)
SERVO_STATE = int(lib.LTR_SERVO_STATE)  # the snapshot format's, checked where both meet
