"""The closed loop compiled as one kernel: physics, sensors, noise, learning rule, recording.

A numpy controller step costs about ten physics steps, so the whole control loop runs in
numba and calls MuJoCo's C API (``mj_step1``, ``mj_step2``, ``mj_multiRay``) directly, by
symbol name, so the compiled kernel is cached on disk. The learning arithmetic is the same as
``core.controllers.homeokinesis`` (tests compare the two); this module only makes it fast.
"""

from __future__ import annotations

import glob
import math
import os
from typing import NamedTuple

import llvmlite.binding as llvm
import mujoco
import numba
import numpy as np
from numba import types

from core.controllers import dep, homeokinetic, invertmotornstep, sox
from core.controllers.linalg import STEP_DIVERGED, STEP_OK, all_finite
from core.loop import servo


def _load_mujoco_library() -> None:
    """Make libmujoco's symbols visible to numba-compiled code (same library mujoco uses)."""
    folder = os.path.dirname(mujoco.__file__)
    candidates = sorted(glob.glob(os.path.join(folder, "libmujoco*.so*"))) + sorted(
        glob.glob(os.path.join(folder, "libmujoco*.dylib"))
    )
    if not candidates:
        raise ImportError(f"libmujoco not found in {folder}")
    llvm.load_library_permanently(candidates[0])


_load_mujoco_library()

mj_step1 = types.ExternalFunction("mj_step1", types.void(types.voidptr, types.voidptr))
mj_step2 = types.ExternalFunction("mj_step2", types.void(types.voidptr, types.voidptr))
mj_multiRay = types.ExternalFunction(  # noqa: N816 - MuJoCo's own name
    "mj_multiRay",
    types.void(
        types.voidptr,  # model
        types.voidptr,  # data
        types.voidptr,  # pnt[3]
        types.voidptr,  # vec[3 * nray]
        types.voidptr,  # geomgroup[6] (nullable)
        types.uint8,  # flg_static
        types.int32,  # bodyexclude
        types.voidptr,  # geomid[nray] (nullable)
        types.voidptr,  # dist[nray]
        types.voidptr,  # normal[3 * nray] (nullable)
        types.int32,  # nray
        types.float64,  # cutoff
    ),
)

SENSOR_MODES = {"axis": 0, "ir": 1, "axis+ir": 2}

# Indices into the loop's float parameter vector (``Timing.params``); each rule has its own.
P_RADIUS, P_IR_RANGE, P_IR_EXPONENT, P_TRAVEL = 0, 1, 2, 3
P_NOISE_STD, P_NOISE_CORRELATION, P_CONTROL_DT = 4, 5, 6
P_YAW_DAMPING, P_YAW_THRESHOLD, P_IR_INSET = 7, 8, 9
P_PHYSICS_DT, P_SERVO_KP, P_SERVO_KD, P_SERVO_KI, P_SERVO_LIMIT = 10, 11, 12, 13, 14
N_PARAMS = 15

# The rules the loop can run, by their index in ``core.controllers.RULES``.
RULE_HOMEOKINETIC = 0
RULE_INVERTMOTORNSTEP = 1
RULE_SOX = 2
RULE_DEP = 3


@numba.njit(cache=True, nogil=True)
def read_sensors(
    model_ptr: int,
    data_ptr: int,
    body: int,
    xpos: np.ndarray,
    xmat: np.ndarray,
    mode: int,
    params: np.ndarray,
    geomgroup: np.ndarray,
    ray_directions: np.ndarray,
    ray_distances: np.ndarray,
    out: np.ndarray,
) -> None:
    """Noise-free sensor values of one sphere into ``out`` (3, 6 or 9 values).

    axis: row 2 of the body's rotation matrix (z-components of its axes in world frame).
    ir: one ray per axis end (x+, x-, y+, y-, z+, z-), cast from the centre (inside the shell,
    whose own geoms rays ignore) outward along the axis; the distance beyond the shell gives
    s = 1 - distance/range and the value s**exponent, 0 when nothing is in range. A floor the
    sphere touches reads 1. Geoms beyond the range are skipped, which keeps rays cheap on a
    tiled heightfield.
    """
    offset = 0
    if mode != 1:
        out[0] = xmat[body, 6]
        out[1] = xmat[body, 7]
        out[2] = xmat[body, 8]
        offset = 3
    if mode == 0:
        return
    radius, ir_range = params[P_RADIUS], params[P_IR_RANGE]
    exponent = params[P_IR_EXPONENT]
    start = radius - params[P_IR_INSET]  # where a ray starts, from the centre
    for axis in range(3):
        for side in range(2):
            sign = 1.0 if side == 0 else -1.0
            for row in range(3):  # column ``axis`` of the rotation matrix: body axis in world
                ray_directions[2 * axis + side, row] = sign * xmat[body, 3 * row + axis]
    mj_multiRay(
        model_ptr,
        data_ptr,
        xpos[body].ctypes.data,
        ray_directions.ctypes.data,
        geomgroup.ctypes.data,
        1,
        body,
        0,
        ray_distances.ctypes.data,
        0,
        6,
        start + ir_range,
    )
    for ray in range(6):
        distance = ray_distances[ray]
        value = 0.0
        if distance >= 0.0:
            s = 1.0 - max(distance - start, 0.0) / ir_range
            if s > 0.0:
                value = s**exponent
        out[offset + ray] = value


class Physics(NamedTuple):
    """MuJoCo's model and data as the kernel sees them: raw pointers and live data arrays."""

    model_ptr: int
    data_ptr: int
    xpos: np.ndarray  # (nbody, 3)
    xmat: np.ndarray  # (nbody, 9)
    qpos: np.ndarray
    qvel: np.ndarray
    xfrc_applied: np.ndarray  # (nbody, 6): the yaw damping's torque goes here
    ctrl: np.ndarray


class Robots(NamedTuple):
    """Where each robot lives in the model, what its sensors see and its servos' state."""

    body_ids: np.ndarray  # (R,) the shell bodies
    qpos_adr: np.ndarray  # (R,) first qpos index of each free joint
    qvel_adr: np.ndarray  # (R,) first qvel index of each free joint
    ctrl_adr: np.ndarray  # (R, 3) actuator index of each servo
    sensor_mode: int  # a value of SENSOR_MODES
    geomgroup: np.ndarray  # (6,) uint8: the geom groups the IR rays see
    slider_qpos: np.ndarray  # (R, 3) qpos index of each mass's slider joint
    servo_state: np.ndarray  # (R, 3, servo.SERVO_STATE): target, integral, last error, started


class Timing(NamedTuple):
    """How the loop steps and records, and the float parameters (indexed by ``P_*``)."""

    physics_per_control: int
    first_step: int  # global count of control steps done before this call
    record_every: int  # record a row every this many control steps (global count)
    params: np.ndarray  # (N_PARAMS,)


class Noise(NamedTuple):
    """Standard normal draws for this call and each robot's AR(1) sensor noise state.

    The first n draws of a step and robot drive the sensor noise; a rule that needs random
    numbers of its own reads the draws after them.
    """

    white: np.ndarray  # (steps, R, n + draws of the rule)
    state: np.ndarray  # (R, n)


class Learning(NamedTuple):
    """Every robot's controller state, updated in place (see ``ControllerArrays``)."""

    C: np.ndarray  # (R, m, n)
    H: np.ndarray  # (R, m)
    A: np.ndarray  # (R, n, m)
    B: np.ndarray  # (R, n)
    x_prev: np.ndarray  # (R, n)
    y_prev: np.ndarray  # (R, m)
    has_prev: np.ndarray  # (R,) uint8
    xi: np.ndarray  # (R, n)
    error: np.ndarray  # (R,)
    diverged: np.ndarray  # (R,) uint8, set by the kernel for a robot whose state went non-finite
    rule: np.ndarray  # (R,) int64: which rule each robot runs (``RULE_*``)
    rule_params: np.ndarray  # (R, P) each robot's rule parameters, laid out by its module
    rule_state: np.ndarray  # (R, K) what each rule keeps beyond the arrays above


class Rows(NamedTuple):
    """Room for the recorded rows of this call (see ``Trajectory``)."""

    t: np.ndarray  # (rows,)
    position: np.ndarray  # (rows, R, 3)
    sensors: np.ndarray  # (rows, R, n)
    motors: np.ndarray  # (rows, R, m)
    xi_norm: np.ndarray  # (rows, R)
    error: np.ndarray  # (rows, R)
    response: np.ndarray  # (rows, R, m, m)


@numba.njit(cache=True, nogil=True)
def _damp_yaw(physics: Physics, robots: Robots, r: int, gain: float, threshold: float) -> None:
    """LpzRobots' damping of spin about the vertical: a torque -gain w_z while |w_z| exceeds
    ``threshold``, held for the control step (it acts through ``xfrc_applied``)."""
    body, adr = robots.body_ids[r], robots.qvel_adr[r]
    w_z = 0.0  # the free joint's angular velocity is in the body frame: turn it to world z
    for k in range(3):
        w_z += physics.xmat[body, 6 + k] * physics.qvel[adr + 3 + k]
    physics.xfrc_applied[body, 5] = -gain * w_z if abs(w_z) > threshold else 0.0


@numba.njit(cache=True, nogil=True)
def _drive_servos(physics: Physics, robots: Robots, params: np.ndarray) -> None:
    """Every servo's force for the coming physics step, from the slider positions now."""
    servo.servo_forces(
        physics.qpos, physics.ctrl, robots.ctrl_adr, robots.slider_qpos, robots.servo_state,
        params[P_SERVO_KP : P_SERVO_LIMIT + 1], params[P_PHYSICS_DT],
    )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def _record_row(
    row: int, global_step: int, physics: Physics, robots: Robots, timing: Timing,
    learning: Learning, rows: Rows,
) -> None:  # fmt: skip
    """Row ``row``: time, centres, sensors, motors, |xi|, E and R = C A of every robot."""
    C, A = learning.C, learning.A
    _, m, n = C.shape
    rows.t[row] = global_step * timing.params[P_CONTROL_DT]
    for r in range(C.shape[0]):
        for c in range(3):
            rows.position[row, r, c] = physics.qpos[robots.qpos_adr[r] + c]
        for i in range(n):
            rows.sensors[row, r, i] = learning.x_prev[r, i]
        for k in range(m):
            rows.motors[row, r, k] = learning.y_prev[r, k]
        norm = 0.0
        for i in range(n):
            norm += learning.xi[r, i] * learning.xi[r, i]
        rows.xi_norm[row, r] = math.sqrt(norm)
        rows.error[row, r] = learning.error[r]
        for a in range(m):  # the response matrix R = C A, whose eigenvalues tell
            for b in range(m):  # the feedback strength of the loop
                total = 0.0
                for j in range(n):
                    total += C[r, a, j] * A[r, j, b]
                rows.response[row, r, a, b] = total


@numba.njit(cache=True, nogil=True)
def run_control_steps(
    n_steps: int, physics: Physics, robots: Robots, timing: Timing, noise: Noise,
    learning: Learning, rows: Rows,
) -> tuple[int, int]:  # fmt: skip
    """Advance ``n_steps`` control steps for every robot; returns (steps done, rows recorded).

    Per control step: ``mj_step1`` (kinematics, collisions), then per robot read sensors, add
    noise (AR(1) with the configured std and correlation, driven by ``noise.white[step]``),
    learn and write motor targets, then ``mj_step2`` and ``physics_per_control - 1`` more
    physics steps. Every ``record_every``-th step (global count) a row is recorded. A robot
    whose state turns non-finite gets its motors set to rest and its flag in
    ``learning.diverged`` set; the kernel finishes that step for all robots and returns, so
    the caller can re-initialise it.
    """
    model_ptr, data_ptr = physics.model_ptr, physics.data_ptr
    params = timing.params
    C, H, A, B = learning.C, learning.H, learning.A, learning.B
    x_prev, y_prev, has_prev = learning.x_prev, learning.y_prev, learning.has_prev
    n_robots, m, n = C.shape
    travel = params[P_TRAVEL]
    noise_std, correlation = params[P_NOISE_STD], params[P_NOISE_CORRELATION]
    innovation = noise_std * math.sqrt(1.0 - correlation * correlation)
    work_nn = np.empty((3, n, n))
    work_vectors = np.empty((5, max(n, m)))
    ray_directions = np.empty((6, 3))
    ray_distances = np.empty(6)
    rows_w, cols_w = invertmotornstep.work_shape(n, m)
    work = np.empty((rows_w, cols_w))
    rows_s, cols_s = sox.work_shape(n, m)
    work_sox = np.empty((rows_s, cols_s))
    uniform = np.empty(n)
    x = np.empty(n)
    y = np.empty(m)
    recorded = 0
    any_diverged = False
    for step in range(n_steps):
        # Kinematics and collisions of the current state first, so sensors see the present
        # (not the state one physics step ago) and a saved state resumes bit for bit.
        mj_step1(model_ptr, data_ptr)
        for r in range(n_robots):
            if params[P_YAW_DAMPING] > 0.0:
                _damp_yaw(physics, robots, r, params[P_YAW_DAMPING], params[P_YAW_THRESHOLD])
            read_sensors(
                model_ptr, data_ptr, robots.body_ids[r], physics.xpos, physics.xmat,
                robots.sensor_mode, params, robots.geomgroup, ray_directions, ray_distances, x,
            )  # fmt: skip
            for i in range(n):
                noise.state[r, i] = (
                    correlation * noise.state[r, i] + innovation * noise.white[step, r, i]
                )
                x[i] += noise.state[r, i]
            status = STEP_OK
            rule_params = learning.rule_params[r]
            if learning.rule[r] == RULE_HOMEOKINETIC:
                if has_prev[r]:
                    status, learning.error[r] = homeokinetic.controller_update(
                        C[r], H[r], A[r], B[r], x_prev[r], y_prev[r], x, rule_params,
                        learning.xi[r], work_nn, work_vectors,
                    )  # fmt: skip
                if status == STEP_OK and not homeokinetic.controller_output(C[r], H[r], x, y):
                    status = STEP_DIVERGED
            elif learning.rule[r] == RULE_INVERTMOTORNSTEP:
                for i in range(n):  # uniform on [-1, 1) from the draws after the sensor noise
                    uniform[i] = math.erf(noise.white[step, r, n + i] / math.sqrt(2.0))
                status, learning.error[r] = invertmotornstep.compiled_step(
                    C[r], H[r], A[r], B[r], learning.rule_state[r], rule_params, x, uniform, y,
                    learning.xi[r], work,
                )  # fmt: skip
            elif learning.rule[r] == RULE_SOX:
                status, learning.error[r] = sox.compiled_step(
                    C[r], H[r], A[r], B[r], learning.rule_state[r], rule_params, x, x_prev[r],
                    y_prev[r], has_prev[r] != 0, y, learning.xi[r], work_sox,
                )  # fmt: skip
            elif learning.rule[r] == RULE_DEP:
                status, learning.error[r] = dep.compiled_step(
                    C[r], H[r], A[r], learning.rule_state[r], rule_params, x, has_prev[r] != 0,
                    y_prev[r], y, learning.xi[r],
                )  # fmt: skip
            else:
                status = STEP_DIVERGED  # an unknown rule: rest rather than guess
            finite = status == STEP_OK and all_finite(x) and all_finite(A[r])
            finite = finite and all_finite(B[r]) and all_finite(learning.rule_state[r])
            if not finite:  # nothing non-finite reaches the actuators
                learning.diverged[r] = 1
                any_diverged = True
                for k in range(m):  # the servos bring the masses back to the centre
                    robots.servo_state[r, k, servo.TARGET] = 0.0
                continue
            for i in range(n):
                x_prev[r, i] = x[i]
            for k in range(m):
                y_prev[r, k] = y[k]
                robots.servo_state[r, k, servo.TARGET] = travel * y[k]
            has_prev[r] = 1
        _drive_servos(physics, robots, params)
        mj_step2(model_ptr, data_ptr)
        for _ in range(timing.physics_per_control - 1):
            mj_step1(model_ptr, data_ptr)
            _drive_servos(physics, robots, params)
            mj_step2(model_ptr, data_ptr)
        global_step = timing.first_step + step + 1
        if global_step % timing.record_every == 0:
            _record_row(recorded, global_step, physics, robots, timing, learning, rows)
            recorded += 1
        if any_diverged:
            return step + 1, recorded
    return n_steps, recorded


@numba.njit(cache=True, nogil=True)
def replay_controls(
    n_steps: int, physics: Physics, robots: Robots, params: np.ndarray, targets: np.ndarray
) -> None:
    """Physics alone for ``n_steps`` control steps, the servos driven by motor targets
    (T, R, 3) in metres (the last row holds once they run out): what the loop costs minus
    sensing and learning (bench), or masses held at set places (tests)."""
    per_control = round(params[P_CONTROL_DT] / params[P_PHYSICS_DT])
    for step in range(n_steps):
        row = min(step, targets.shape[0] - 1)
        for r in range(targets.shape[1]):
            for k in range(targets.shape[2]):
                robots.servo_state[r, k, servo.TARGET] = targets[row, r, k]
        for _ in range(per_control):
            mj_step1(physics.model_ptr, physics.data_ptr)
            _drive_servos(physics, robots, params)
            mj_step2(physics.model_ptr, physics.data_ptr)
