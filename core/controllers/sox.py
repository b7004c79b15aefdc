"""Sox, the homeokinetic rule of "The Playful Machine" (Der and Martius 2012), as numpy and numba.

Written from the book's chapter on homeokinesis and the equations of LpzRobots'
``selforg/controller/sox.cpp``; nothing is copied, the notation is ours. Beside the paper's
rule it has a sensor branch in the world model and the Moore-Penrose inverse of the loop's
Jacobian instead of a regularised one.

Controller ``y = tanh(C x + H)``, world model ``x' = A y + S x + B``. One step with sensor
values x_t (``step`` and ``compiled_step``):

1. ``y_t = tanh(C x_t + H)`` with the C, H of the last step (output before learning).
2. When there is a last step (x_{t-1}, y_{t-1}):

   - ``xi = x_t - (A y_{t-1} + S x_{t-1} + B)``;
   - ``z = C x_{t-1} + H``, ``y = tanh z``, ``g' = 1 - y^2``, ``L = A diag(g') C + S``;
   - ``v = L^+ xi``, ``chi = (L^+)^T v``, ``mu = g' * (A^T chi)``,
     ``epsrel = 2 sense mu * (C v)``; the error is ``E = v^T v``;
   - ``C += clip(f eps_c (mu v^T - (epsrel * y) x_{t-1}^T), +-0.05)``,
     ``H += clip(-f eps_c epsrel * y, +-0.05)``, with f = 1, or ``0.1 / (E + 0.001)`` for the
     logarithmic error;
   - ``A += clip(eps_a xi y^T, +-0.1)``, ``S += clip(eps_a xi x_{t-1}^T - 10 damping S, +-0.1)``,
     ``B += clip(eps_a xi - damping B, +-0.1)``; and, with damping, A and C are pulled back
     to their start by ``damping (start - value)^3`` elementwise (clipped likewise).

With sense 1 and no clip binding, the controller step is ``-eps_c / 2`` times the gradient of
E with xi held fixed, and the model step ``-eps_a / 2`` times that of ``|xi|^2``; the tests
check both against finite differences. A is learnt with the y the current C gives for
x_{t-1} (as the source does), not with the y that went to the motors.

Where we depart from the source, and why:

- The source waits for its 10-step buffer before it learns; we learn from the second step,
  as our other rules do.
- Its "cause awareness" term (0.01 by default with the extended model) adds a small pull-back
  of xi to y in the model update; it is left out, as are teaching, creativity and harmony
  (all 0 by default).
- The source pulls C towards 1.2 I whatever C started at; we pull it towards its own start.
- The compiled step solves with L's LU factors (for an invertible L, L^+ = L^-1) and, when
  a pivot says L is singular, uses ``L^T (L L^T + 1e-9 I)^-1``, the pseudo-inverse's limit;
  both allocate nothing. The reference uses ``np.linalg.pinv``; they agree to rounding for
  an invertible L and to about 1e-6 for a singular one (the ridge trades its bias against
  the rounding that the null space of L^T amplifies).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import numba
import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field

from core.controllers.arrays import CompiledRuleController
from core.controllers.linalg import (
    STEP_DIVERGED,
    STEP_OK,
    all_finite,
    cholesky_solve,
    clip,
    gram_plus_ridge,
    lu_factor,
    lu_solve,
    lu_solve_transposed,
)

Array = NDArray[np.float64]

CLIP_CONTROLLER = 0.05  # per-element bound on each C, H update (the source's)
CLIP_MODEL = 0.1  # per-element bound on each A, S, B update
LOG_ERROR_SCALE = 0.1  # the logarithmic error's factor LOG_ERROR_SCALE / (E + LOG_ERROR_OFFSET)
LOG_ERROR_OFFSET = 0.001
S_DAMPING_FACTOR = 10.0  # S forgets ten times as fast as B
PINV_RIDGE = 1e-9  # the compiled pseudo-inverse's ridge when L is singular (rounding vs bias)
SINGULAR_PIVOT = 1e-9  # an LU pivot below this times L's largest entry: L counts as singular


class SoxConfig(BaseModel):
    """What a user may change in Sox; defaults are the source's own."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    rule: Literal["sox"] = Field(
        default="sox", description="Sox: homeokinesis with a sensor branch and L's pseudo-inverse."
    )
    eps_c: float = Field(default=0.1, ge=0.0, le=5.0, description="Controller learning rate.")
    eps_a: float = Field(default=0.1, ge=0.0, le=5.0, description="Model learning rate.")
    sense: float = Field(
        default=1.0, ge=0.2, le=5.0, description="Sensibility: weight of the anti-Hebbian term."
    )
    damping: float = Field(
        default=1e-5, ge=0.0, le=0.01, description="Forgetting of the model (and pull to start)."
    )
    c_init: float = Field(
        default=1.0, ge=0.0, le=10.0, description="C starts as c_init times the identity."
    )
    s_init: float = Field(
        default=0.05, ge=0.0, le=1.0, description="S starts as s_init times the identity."
    )
    extended_model: bool = Field(
        default=True, description="Learn the sensor branch S (off: S stays at its start)."
    )
    logarithmic: bool = Field(
        default=False, description="Descend log E instead of E (scales the controller step)."
    )

    @classmethod
    def sphere(cls) -> SoxConfig:
        """The authors' sphere simulations with Sox: a stronger start, C = 1.2 I."""
        return cls(c_init=1.2)


PRESETS: dict[str, Callable[[], SoxConfig]] = {"sphere": SoxConfig.sphere}

# --------------------------------------------------------------------------------------------
# The rule as pure numpy functions
# --------------------------------------------------------------------------------------------


def model_error(A: Array, S: Array, B: Array, x_prev: Array, y_prev: Array, x: Array) -> Array:
    """xi = x_t - (A y_{t-1} + S x_{t-1} + B)."""
    return x - (A @ y_prev + S @ x_prev + B)


def loop_jacobian(C: Array, H: Array, A: Array, S: Array, x: Array) -> tuple[Array, Array, Array]:
    """(L, g', y) at x: L = A diag(g') C + S, g' = 1 - y^2, y = tanh(C x + H)."""
    y = np.tanh(C @ x + H)
    slope = 1.0 - y * y
    return A @ (slope[:, None] * C) + S, slope, y


def sox_error(C: Array, H: Array, A: Array, S: Array, x: Array, xi: Array) -> float:
    """E = |L^+ xi|^2, the error Sox descends."""
    L, _, _ = loop_jacobian(C, H, A, S, x)
    v = np.linalg.pinv(L) @ xi
    return float(v @ v)


def controller_directions(
    C: Array, H: Array, A: Array, S: Array, x: Array, xi: Array, sense: float
) -> tuple[Array, Array, Array]:
    """(dC, dH, v): the controller step before eps_c and clipping; with sense 1 it is
    -1/2 dE/d(C, H) of ``sox_error``."""
    L, slope, y = loop_jacobian(C, H, A, S, x)
    L_plus = np.linalg.pinv(L)
    v = L_plus @ xi
    chi = L_plus.T @ v
    mu = slope * (A.T @ chi)
    epsrel = 2.0 * sense * mu * (C @ v)
    return np.outer(mu, v) - np.outer(epsrel * y, x), -epsrel * y, v


def error_factor(e: float, logarithmic: bool) -> float:
    """dU/dE of the error actually descended: 1 for E, about 1/E for log E."""
    return LOG_ERROR_SCALE / (e + LOG_ERROR_OFFSET) if logarithmic else 1.0


def step(
    C: Array,
    H: Array,
    A: Array,
    B: Array,
    S: Array,
    start_C: Array,
    x_prev: Array | None,
    y_prev: Array | None,
    x: Array,
    config: SoxConfig,
) -> tuple[Array, Array, float]:
    """One step of the numpy reference, updating C, H, A, B, S in place: (y_t, xi, E).

    ``x_prev``/``y_prev`` None is the first step after 'know nothing': no learning, xi = 0.
    """
    n, m = A.shape
    y_out = np.tanh(C @ x + H)
    if x_prev is None or y_prev is None:
        return y_out, np.zeros(n), 0.0
    xi = model_error(A, S, B, x_prev, y_prev, x)
    dC, dH, v = controller_directions(C, H, A, S, x_prev, xi, config.sense)
    error = float(v @ v)
    y = np.tanh(C @ x_prev + H)
    factor = config.eps_c * error_factor(error, config.logarithmic)
    dA = config.eps_a * np.outer(xi, y)
    dS = config.eps_a * np.outer(xi, x_prev) - S_DAMPING_FACTOR * config.damping * S
    dB = config.eps_a * xi - config.damping * B
    if config.eps_a > 0:
        A += np.clip(dA, -CLIP_MODEL, CLIP_MODEL)
        if config.damping:
            A += np.clip(config.damping * (np.eye(n, m) - A) ** 3, -CLIP_MODEL, CLIP_MODEL)
        if config.extended_model:
            S += np.clip(dS, -CLIP_MODEL, CLIP_MODEL)
        B += np.clip(dB, -CLIP_MODEL, CLIP_MODEL)
    if config.eps_c > 0:
        C += np.clip(factor * dC, -CLIP_CONTROLLER, CLIP_CONTROLLER)
        if config.damping:
            pull = config.damping * (start_C - C) ** 3
            C += np.clip(pull, -CLIP_CONTROLLER, CLIP_CONTROLLER)
        H += np.clip(factor * dH, -CLIP_CONTROLLER, CLIP_CONTROLLER)
    return y_out, xi, error


# --------------------------------------------------------------------------------------------
# State, parameters and the compiled step
# --------------------------------------------------------------------------------------------


def state_size(n: int, m: int, config: SoxConfig) -> int:
    """Floats Sox keeps beyond C, H, A, B: S (n, n)."""
    return n * n


def sensor_branch(row: Array, n: int) -> Array:
    """S as an (n, n) view into a robot's rule-state row."""
    return row[: n * n].reshape(n, n)


def know_nothing(C: Array, H: Array, A: Array, B: Array, row: Array, config: SoxConfig) -> None:
    """The rule's start: C = c_init I, A = I, S = s_init I, H = B = 0."""
    m, n = C.shape
    C[...] = config.c_init * np.eye(m, n)
    A[...] = np.eye(n, m)
    H[...] = 0.0
    B[...] = 0.0
    row[...] = 0.0
    sensor_branch(row, n)[...] = config.s_init * np.eye(n)


P_EPS_C, P_EPS_A, P_SENSE, P_DAMPING, P_C_INIT, P_EXTENDED, P_LOGARITHMIC = range(7)
N_PARAMS = 7


def kernel_params(config: SoxConfig) -> Array:
    """The config as the compiled step reads it (P_* indices; switches as 0/1)."""
    p = np.zeros(N_PARAMS)
    p[P_EPS_C], p[P_EPS_A], p[P_SENSE] = config.eps_c, config.eps_a, config.sense
    p[P_DAMPING], p[P_C_INIT] = config.damping, config.c_init
    p[P_EXTENDED] = 1.0 if config.extended_model else 0.0
    p[P_LOGARITHMIC] = 1.0 if config.logarithmic else 0.0
    return p


_W_Y, _W_SLOPE, _W_XI_ETA, _W_V, _W_RHS, _W_CHI, _W_MU, _W_EPSREL, _W_PIVOTS = range(9)


@numba.njit(cache=True, nogil=True)
def work_shape(n: int, m: int) -> tuple[int, int]:
    """Scratch space ``compiled_step`` needs: L, a factor and Q (n rows each), 9 vectors."""
    return 3 * n + 9, max(n, m)


@numba.njit(cache=True, nogil=True)
def compiled_step(
    C: np.ndarray, H: np.ndarray, A: np.ndarray, B: np.ndarray, row: np.ndarray,
    params: np.ndarray, x: np.ndarray, x_prev: np.ndarray, y_prev: np.ndarray,
    has_prev: bool, y_out: np.ndarray, xi: np.ndarray, work: np.ndarray,
) -> tuple[int, float]:  # fmt: skip
    """``step`` on the loop's arrays, allocating nothing: writes y_t and xi; (status, E)."""
    m, n = C.shape
    for k in range(m):  # output first, with the C, H of the last step
        z = H[k]
        for j in range(n):
            z += C[k, j] * x[j]
        y_out[k] = math.tanh(z)
    if not has_prev:
        for i in range(n):
            xi[i] = 0.0
        return STEP_OK, 0.0
    S = row[: n * n].reshape((n, n))
    L, Q, factor = work[0:n], work[n : 2 * n], work[2 * n : 3 * n]
    y, slope = work[3 * n + _W_Y, :m], work[3 * n + _W_SLOPE, :m]
    eta, v, rhs = work[3 * n + _W_XI_ETA, :n], work[3 * n + _W_V, :n], work[3 * n + _W_RHS, :n]
    chi, mu = work[3 * n + _W_CHI, :n], work[3 * n + _W_MU, :m]
    epsrel = work[3 * n + _W_EPSREL, :m]
    pivots = work[3 * n + _W_PIVOTS, :n]
    eps_c, eps_a, sense = params[P_EPS_C], params[P_EPS_A], params[P_SENSE]
    damping = params[P_DAMPING]
    for i in range(n):  # xi = x_t - (A y_{t-1} + S x_{t-1} + B)
        prediction = B[i]
        for k in range(m):
            prediction += A[i, k] * y_prev[k]
        for j in range(n):
            prediction += S[i, j] * x_prev[j]
        xi[i] = x[i] - prediction
    for k in range(m):
        z = H[k]
        for j in range(n):
            z += C[k, j] * x_prev[j]
        y[k] = math.tanh(z)
        slope[k] = 1.0 - y[k] * y[k]
    for i in range(n):  # L = A diag(g') C + S
        for j in range(n):
            total = S[i, j]
            for k in range(m):
                total += A[i, k] * slope[k] * C[k, j]
            L[i, j] = total
    if lu_factor(L, Q, pivots, SINGULAR_PIVOT):  # L invertible: L^+ = L^-1
        lu_solve(Q, pivots, xi, v)  # v = L^-1 xi
        lu_solve_transposed(Q, pivots, v, chi)  # chi = L^-T v
    else:  # L^+ = L^T (L L^T + ridge I)^-1, the limit for a singular L
        gram_plus_ridge(L, PINV_RIDGE, Q)
        if not cholesky_solve(Q, xi, factor, eta):
            return STEP_DIVERGED, math.nan
        for j in range(n):  # v = L^T eta = L^+ xi
            total = 0.0
            for i in range(n):
                total += L[i, j] * eta[i]
            v[j] = total
        for i in range(n):  # chi = (L^+)^T v = Q^-1 L v
            total = 0.0
            for j in range(n):
                total += L[i, j] * v[j]
            rhs[i] = total
        if not cholesky_solve(Q, rhs, factor, chi):
            return STEP_DIVERGED, math.nan
    error = 0.0
    for j in range(n):
        error += v[j] * v[j]
    for k in range(m):  # mu = g' (A^T chi); epsrel = 2 sense mu (C v)
        total = 0.0
        for i in range(n):
            total += A[i, k] * chi[i]
        mu[k] = slope[k] * total
        total = 0.0
        for j in range(n):
            total += C[k, j] * v[j]
        epsrel[k] = 2.0 * sense * mu[k] * total
    factor_c = eps_c
    if params[P_LOGARITHMIC] != 0.0:
        factor_c *= LOG_ERROR_SCALE / (error + LOG_ERROR_OFFSET)
    if eps_a > 0.0:
        for i in range(n):
            for k in range(m):
                A[i, k] += clip(eps_a * xi[i] * y[k], CLIP_MODEL)
                if damping != 0.0:
                    gap = (1.0 if i == k else 0.0) - A[i, k]
                    A[i, k] += clip(damping * gap * gap * gap, CLIP_MODEL)
            if params[P_EXTENDED] != 0.0:
                for j in range(n):
                    update = eps_a * xi[i] * x_prev[j] - S_DAMPING_FACTOR * damping * S[i, j]
                    S[i, j] += clip(update, CLIP_MODEL)
            B[i] += clip(eps_a * xi[i] - damping * B[i], CLIP_MODEL)
    if eps_c > 0.0:
        c_init = params[P_C_INIT]
        for k in range(m):
            anti_hebbian = epsrel[k] * y[k]
            for j in range(n):
                C[k, j] += clip(factor_c * (mu[k] * v[j] - anti_hebbian * x_prev[j]),
                                CLIP_CONTROLLER)  # fmt: skip
                if damping != 0.0:
                    gap = (c_init if k == j else 0.0) - C[k, j]
                    C[k, j] += clip(damping * gap * gap * gap, CLIP_CONTROLLER)
            H[k] += clip(-factor_c * anti_hebbian, CLIP_CONTROLLER)
    finite = math.isfinite(error) and all_finite(C) and all_finite(H) and all_finite(A)
    finite = finite and all_finite(B) and all_finite(S) and all_finite(y_out)
    return (STEP_OK if finite else STEP_DIVERGED), error


def loop_eigenvalues(C: Array, A: Array, row: Array) -> NDArray[np.complex128]:
    """The m largest eigenvalues (by modulus) of Sox's response matrix A C + S (n x n)."""
    n, m = A.shape
    values = np.linalg.eigvals(A @ C + sensor_branch(row, n)).astype(np.complex128)
    return values[np.argsort(-np.abs(values), kind="stable")[:m]]


class SoxController(CompiledRuleController):
    """One robot's Sox as a session drives it outside the compiled loop."""

    start = staticmethod(know_nothing)
