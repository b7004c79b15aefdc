"""The paper's homeokinetic controller: its config, a numpy reference step and its compiled twin.

``HomeokineticController.step`` is the rule of DESIGN.md in plain numpy, built on the pure
functions of ``core.controllers.homeokinesis``; ``controller_update`` and
``controller_output`` do the same arithmetic compiled, on the same arrays, for the closed
loop (tests compare the two). State for all robots lives in one ``ControllerArrays``.
"""

from __future__ import annotations

import math
from typing import Literal

import numba
import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field

from core.controllers.arrays import ControllerArrays
from core.controllers.homeokinesis import homeokinetic_error, learning_gradients
from core.controllers.linalg import STEP_DIVERGED, STEP_OK, cholesky_solve, clip, gram_plus_ridge

Array = NDArray[np.float64]


class HomeokineticConfig(BaseModel):
    """The homeokinetic controller y = tanh(C x + H) and its world model x' = A y + B."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    rule: Literal["homeokinetic"] = Field(
        default="homeokinetic", description="The paper's rule: gradient descent on E."
    )
    # 0.03: with the authors' physics, 0.1 keeps re-steering an IR sphere (straightness 0.53
    # in free space, 3 laps in the corridor); 0.03 lets it commit (0.80, 7 laps). DESIGN.md.
    eps_c: float = Field(
        default=0.03, ge=0.0, le=1.0, description="Learning rate of the controller C, H."
    )
    eps_a: float = Field(
        default=0.1, ge=0.0, le=1.0, description="Learning rate of the world model A, B."
    )
    regularization: float = Field(
        default=1e-3,
        ge=0.0,
        le=1.0,
        description="lambda in Q = L L^T + lambda I; needed when n > m.",
    )
    update_clip: float | None = Field(
        default=0.01,
        gt=0.0,
        le=10.0,
        description="Per-element bound on each C, H update (None: unbounded).",
    )
    model_update_clip: float | None = Field(
        default=None,
        gt=0.0,
        le=10.0,
        description="Per-element bound on each A, B update (None: unbounded).",
    )
    init_scale: float = Field(
        default=0.01,
        ge=0.0,
        le=1.0,
        description="Std of the small random C and A at 'know nothing'.",
    )


# Indices into the parameter row that ``kernel_params`` makes for the compiled step.
P_EPS_C, P_EPS_A, P_REGULARIZATION, P_CLIP, P_MODEL_CLIP = 0, 1, 2, 3, 4
N_PARAMS = 5


def kernel_params(config: HomeokineticConfig) -> Array:
    """The config as the compiled step reads it (no clip is an infinite bound)."""
    p = np.zeros(N_PARAMS)
    p[P_EPS_C], p[P_EPS_A] = config.eps_c, config.eps_a
    p[P_REGULARIZATION] = config.regularization
    p[P_CLIP] = np.inf if config.update_clip is None else config.update_clip
    p[P_MODEL_CLIP] = np.inf if config.model_update_clip is None else config.model_update_clip
    return p


def know_nothing(
    arrays: ControllerArrays, robot: int, init_scale: float, rng: np.random.Generator
) -> None:
    """'Do nothing, know nothing': tiny random C and A from ``rng``, zero H, B and history."""
    m, n = arrays.n_motors, arrays.n_sensors
    arrays.C[robot] = init_scale * rng.standard_normal((m, n))
    arrays.A[robot] = init_scale * rng.standard_normal((n, m))
    arrays.clear_history(robot)


def clip_update(update: Array, bound: float | None) -> Array:
    """Bound every element of an update to +-bound (None leaves it as it is)."""
    return update if bound is None else np.clip(update, -bound, bound)


class HomeokineticController:
    """One robot's controller: a view into ``ControllerArrays`` plus the reference step.

    ``step(x)`` is the rule of DESIGN.md in plain numpy built on ``learning_gradients``; the
    session's compiled loop does the same arithmetic on the same arrays (tests compare them).
    """

    def __init__(
        self,
        arrays: ControllerArrays,
        robot: int,
        config: HomeokineticConfig,
        rng: np.random.Generator,
    ) -> None:
        self.arrays = arrays
        self.robot = robot
        self.config = config
        self.rng = rng

    # Views of this robot's state: writing through them changes the shared arrays.
    @property
    def C(self) -> Array:
        return self.arrays.C[self.robot]

    @property
    def H(self) -> Array:
        return self.arrays.H[self.robot]

    @property
    def A(self) -> Array:
        return self.arrays.A[self.robot]

    @property
    def B(self) -> Array:
        return self.arrays.B[self.robot]

    @property
    def xi(self) -> Array:
        return self.arrays.xi[self.robot]

    @property
    def error(self) -> float:
        return float(self.arrays.error[self.robot])

    @property
    def reinitialisations(self) -> int:
        return int(self.arrays.reinitialisations[self.robot])

    def response_eigenvalues(self) -> NDArray[np.complex128]:
        """Eigenvalues of R = C A (m x m), the feedback strength the paper reads."""
        return np.linalg.eigvals(self.C @ self.A).astype(np.complex128)

    def configure(self, config: HomeokineticConfig) -> None:
        """Take a changed config (the compiled loop reads the rates from it at every call)."""
        self.config = config

    def know_nothing(self) -> None:
        """Re-initialise to 'do nothing, know nothing' from this controller's generator."""
        know_nothing(self.arrays, self.robot, self.config.init_scale, self.rng)

    def step(self, x: Array) -> Array:
        """Take sensor values x_t (noise included), learn from the last step, return y_t.

        A NaN or Inf anywhere re-initialises the controller and returns zero motor values.
        """
        s, cfg = self.arrays, self.config
        r = self.robot
        if s.has_prev[r]:
            x_prev, y_prev = s.x_prev[r], s.y_prev[r]
            xi = x - (self.A @ y_prev + self.B)
            try:
                error = homeokinetic_error(self.C, self.H, self.A, x_prev, xi, cfg.regularization)
                dC, dH = learning_gradients(self.C, self.H, self.A, x_prev, xi, cfg.regularization)
            except np.linalg.LinAlgError:  # singular Q: treat like any other divergence
                return self.recover()
            self.C[...] += clip_update(cfg.eps_c * dC, cfg.update_clip)
            self.H[...] += clip_update(cfg.eps_c * dH, cfg.update_clip)
            self.A[...] += clip_update(cfg.eps_a * np.outer(xi, y_prev), cfg.model_update_clip)
            self.B[...] += clip_update(cfg.eps_a * xi, cfg.model_update_clip)
            s.xi[r] = xi
            s.error[r] = error
        y = np.tanh(self.C @ x + self.H)
        s.x_prev[r] = x
        s.y_prev[r] = y
        s.has_prev[r] = 1
        if not (s.is_finite(r) and np.isfinite(s.error[r])):
            return self.recover()
        return y.copy()

    def recover(self) -> Array:
        """The divergence guard: count it, start knowing nothing, keep the motors at rest
        (the zero motor values returned)."""
        self.arrays.reinitialisations[self.robot] += 1
        self.know_nothing()
        return np.zeros(self.arrays.n_motors)


@numba.njit(cache=True, nogil=True)
def controller_update(
    C: np.ndarray,
    H: np.ndarray,
    A: np.ndarray,
    B: np.ndarray,
    x_prev: np.ndarray,
    y_prev: np.ndarray,
    x: np.ndarray,
    params: np.ndarray,
    xi: np.ndarray,
    work_nn: np.ndarray,
    work_vectors: np.ndarray,
) -> tuple[int, float]:
    """One learning step in place (DESIGN.md's rule); returns (status, E).

    ``params`` is the row ``kernel_params`` makes (rates, regularization, clips).
    ``work_nn`` is (3, n, n) and ``work_vectors`` (5, max(n, m)) scratch space, so a step
    allocates nothing.
    """
    m, n = C.shape
    eps_c, eps_a = params[P_EPS_C], params[P_EPS_A]
    regularization, update_clip = params[P_REGULARIZATION], params[P_CLIP]
    model_clip = params[P_MODEL_CLIP]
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
    gram_plus_ridge(L, regularization, Q)  # Q = L L^T + lambda I
    if not cholesky_solve(Q, xi, factor, eta):
        return STEP_DIVERGED, math.nan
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
            C[k, j] += clip(eps_c * (zeta[k] * v[j] - anti_hebbian * x_prev[j]), update_clip)
        H[k] += clip(-eps_c * anti_hebbian, update_clip)
    for i in range(n):
        for k in range(m):
            A[i, k] += clip(eps_a * xi[i] * y_prev[k], model_clip)
        B[i] += clip(eps_a * xi[i], model_clip)
    return STEP_OK, error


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
