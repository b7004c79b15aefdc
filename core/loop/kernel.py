"""The closed loop compiled as one kernel: physics, sensors, noise, learning rule, recording.

A numpy controller step costs about ten physics steps, so the whole control loop runs in
numba and calls MuJoCo's C API (``mj_step``, ``mj_ray``) directly, by symbol name, so the
compiled kernel is cached on disk. The learning arithmetic is the same as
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

from core.controllers.linalg import cholesky_solve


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

mj_step = types.ExternalFunction("mj_step", types.void(types.voidptr, types.voidptr))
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
SENSOR_COUNTS = {"axis": 3, "ir": 6, "axis+ir": 9}

# Indices into the float parameter vector of ``run_control_steps``.
P_EPS_C, P_EPS_A, P_REGULARIZATION, P_CLIP = 0, 1, 2, 3
P_RADIUS, P_IR_RANGE, P_IR_EXPONENT, P_TRAVEL = 4, 5, 6, 7
P_NOISE_STD, P_NOISE_CORRELATION, P_CONTROL_DT, P_MODEL_CLIP = 8, 9, 10, 11
N_PARAMS = 12

# Return codes of ``controller_update``.
UPDATE_OK, UPDATE_DIVERGED = 0, 1


@numba.njit(cache=True, nogil=True, inline="always")
def _clip(value: float, bound: float) -> float:
    return min(max(value, -bound), bound)


@numba.njit(cache=True, nogil=True)
def controller_update(
    C: np.ndarray,
    H: np.ndarray,
    A: np.ndarray,
    B: np.ndarray,
    x_prev: np.ndarray,
    y_prev: np.ndarray,
    x: np.ndarray,
    eps_c: float,
    eps_a: float,
    regularization: float,
    clip: float,
    model_clip: float,
    xi: np.ndarray,
    work_nn: np.ndarray,
    work_vectors: np.ndarray,
) -> tuple[int, float]:
    """One learning step in place (DESIGN.md's rule); returns (status, E).

    ``work_nn`` is (3, n, n) and ``work_vectors`` (5, max(n, m)) scratch space, so a step
    allocates nothing.
    """
    m, n = C.shape
    L, Q, factor = work_nn[0], work_nn[1], work_nn[2]
    eta, v, zeta, rho, y = (
        work_vectors[0, :n],
        work_vectors[1, :n],
        work_vectors[2, :m],
        work_vectors[3, :m],
        work_vectors[4, :m],
    )
    for i in range(n):  # model error of the last step's prediction
        prediction = B[i]
        for k in range(m):
            prediction += A[i, k] * y_prev[k]
        xi[i] = x[i] - prediction
    for k in range(m):  # y = tanh(C x_prev + H), kept as y; slope g' goes to zeta for now
        z = H[k]
        for j in range(n):
            z += C[k, j] * x_prev[j]
        y[k] = math.tanh(z)
        zeta[k] = 1.0 - y[k] * y[k]
    for i in range(n):  # L = A diag(g') C
        for j in range(n):
            total = 0.0
            for k in range(m):
                total += A[i, k] * zeta[k] * C[k, j]
            L[i, j] = total
    for i in range(n):  # Q = L L^T + lambda I
        for j in range(i + 1):
            total = 0.0
            for k in range(n):
                total += L[i, k] * L[j, k]
            Q[i, j] = total
            Q[j, i] = total
        Q[i, i] += regularization
    if not cholesky_solve(Q, xi, factor, eta):
        return UPDATE_DIVERGED, math.nan
    error = 0.0
    for i in range(n):
        error += xi[i] * eta[i]
    for j in range(n):  # v = L^T eta
        total = 0.0
        for i in range(n):
            total += L[i, j] * eta[i]
        v[j] = total
    for k in range(m):  # zeta = g' * (A^T eta); rho = C v
        total = 0.0
        for i in range(n):
            total += A[i, k] * eta[i]
        zeta[k] *= total
        total = 0.0
        for j in range(n):
            total += C[k, j] * v[j]
        rho[k] = total
    for k in range(m):
        anti_hebbian = 2.0 * zeta[k] * rho[k] * y[k]
        for j in range(n):
            C[k, j] += _clip(eps_c * (zeta[k] * v[j] - anti_hebbian * x_prev[j]), clip)
        H[k] += _clip(-eps_c * anti_hebbian, clip)
    for i in range(n):
        for k in range(m):
            A[i, k] += _clip(eps_a * xi[i] * y_prev[k], model_clip)
        B[i] += _clip(eps_a * xi[i], model_clip)
    return UPDATE_OK, error


@numba.njit(cache=True, nogil=True)
def controller_output(C: np.ndarray, H: np.ndarray, x: np.ndarray, y: np.ndarray) -> bool:
    """y = tanh(C x + H) in place; False if any value is not finite."""
    m, n = C.shape
    finite = True
    for k in range(m):
        z = H[k]
        for j in range(n):
            z += C[k, j] * x[j]
        y[k] = math.tanh(z)
        finite = finite and math.isfinite(y[k])
    return finite


@numba.njit(cache=True, nogil=True)
def _all_finite(array: np.ndarray) -> bool:
    for value in array.flat:  # noqa: SIM110 - a generator inside numba costs more
        if not math.isfinite(value):
            return False
    return True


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
        radius + ir_range,
    )
    for ray in range(6):
        distance = ray_distances[ray]
        value = 0.0
        if distance >= 0.0:
            s = 1.0 - max(distance - radius, 0.0) / ir_range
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
    ctrl: np.ndarray


class Robots(NamedTuple):
    """Where each robot lives in the model and what its sensors see."""

    body_ids: np.ndarray  # (R,) the shell bodies
    qpos_adr: np.ndarray  # (R,) first qpos index of each free joint
    ctrl_adr: np.ndarray  # (R, 3) actuator index of each servo
    sensor_mode: int  # a value of SENSOR_MODES
    geomgroup: np.ndarray  # (6,) uint8: the geom groups the IR rays see


class Timing(NamedTuple):
    """How the loop steps and records, and the float parameters (indexed by ``P_*``)."""

    physics_per_control: int
    first_step: int  # global count of control steps done before this call
    record_every: int  # record a row every this many control steps (global count)
    params: np.ndarray  # (N_PARAMS,)


class Noise(NamedTuple):
    """Sensor noise: standard normal draws for this call and each robot's AR(1) state."""

    white: np.ndarray  # (steps, R, n)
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
    model_ptr, data_ptr, ctrl = physics.model_ptr, physics.data_ptr, physics.ctrl
    params = timing.params
    C, H, A, B = learning.C, learning.H, learning.A, learning.B
    x_prev, y_prev, has_prev = learning.x_prev, learning.y_prev, learning.has_prev
    n_robots, m, n = C.shape
    eps_c, eps_a = params[P_EPS_C], params[P_EPS_A]
    regularization, clip = params[P_REGULARIZATION], params[P_CLIP]
    model_clip, travel = params[P_MODEL_CLIP], params[P_TRAVEL]
    noise_std, correlation = params[P_NOISE_STD], params[P_NOISE_CORRELATION]
    innovation = noise_std * math.sqrt(1.0 - correlation * correlation)
    work_nn = np.empty((3, n, n))
    work_vectors = np.empty((5, max(n, m)))
    ray_directions = np.empty((6, 3))
    ray_distances = np.empty(6)
    x = np.empty(n)
    y = np.empty(m)
    recorded = 0
    any_diverged = False
    for step in range(n_steps):
        # Kinematics and collisions of the current state first, so sensors see the present
        # (not the state one physics step ago) and a saved state resumes bit for bit.
        mj_step1(model_ptr, data_ptr)
        for r in range(n_robots):
            read_sensors(
                model_ptr, data_ptr, robots.body_ids[r], physics.xpos, physics.xmat,
                robots.sensor_mode, params, robots.geomgroup, ray_directions, ray_distances, x,
            )  # fmt: skip
            for i in range(n):
                noise.state[r, i] = (
                    correlation * noise.state[r, i] + innovation * noise.white[step, r, i]
                )
                x[i] += noise.state[r, i]
            status = UPDATE_OK
            if has_prev[r]:
                status, learning.error[r] = controller_update(
                    C[r], H[r], A[r], B[r], x_prev[r], y_prev[r], x,
                    eps_c, eps_a, regularization, clip, model_clip, learning.xi[r],
                    work_nn, work_vectors,
                )  # fmt: skip
            finite = status == UPDATE_OK and controller_output(C[r], H[r], x, y)
            finite = finite and _all_finite(x) and _all_finite(A[r]) and _all_finite(B[r])
            if not finite:  # nothing non-finite reaches the actuators
                learning.diverged[r] = 1
                any_diverged = True
                for k in range(m):
                    ctrl[robots.ctrl_adr[r, k]] = 0.0
                continue
            for i in range(n):
                x_prev[r, i] = x[i]
            for k in range(m):
                y_prev[r, k] = y[k]
                ctrl[robots.ctrl_adr[r, k]] = travel * y[k]
            has_prev[r] = 1
        mj_step2(model_ptr, data_ptr)
        for _ in range(timing.physics_per_control - 1):
            mj_step(model_ptr, data_ptr)
        global_step = timing.first_step + step + 1
        if global_step % timing.record_every == 0:
            _record_row(recorded, global_step, physics, robots, timing, learning, rows)
            recorded += 1
        if any_diverged:
            return step + 1, recorded
    return n_steps, recorded


@numba.njit(cache=True, nogil=True)
def replay_controls(
    model_ptr: int,
    data_ptr: int,
    physics_per_control: int,
    ctrl: np.ndarray,
    ctrl_adr: np.ndarray,
    targets: np.ndarray,
) -> None:
    """Physics alone, driven by recorded motor targets (T, R, 3): what the loop costs minus
    sensing and learning (bench only)."""
    for step in range(targets.shape[0]):
        for r in range(targets.shape[1]):
            for k in range(targets.shape[2]):
                ctrl[ctrl_adr[r, k]] = targets[step, r, k]
        for _ in range(physics_per_control):
            mj_step(model_ptr, data_ptr)
