"""The paper's homeokinetic rule: its config, its maths as pure functions, the numpy reference.

Controller ``y = tanh(C x + H)`` with C (m x n), H (m); world model ``x' = A y + B`` with
A (n x m). The error ``E = xi^T Q^-1 xi`` with ``Q = L L^T + lambda I`` and the Jacobian
``L = A diag(g') C`` of the sensorimotor loop (DESIGN.md, "The learning rule, exactly").
``homeokinetic_error`` and ``learning_gradients`` are that maths; ``HomeokineticController``
steps it in plain numpy, the specification. ``homeokinetic.c`` does the same arithmetic for the
closed loop on the same arrays (tests compare the two to 1e-12). State for all robots lives in
one ``ControllerArrays``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field

from .arrays import ControllerArrays
from .rule import Descent, Frozen, Rule, RuleIO, typical_inputs

Array = NDArray[np.float64]


def _loop_jacobian(C: Array, H: Array, A: Array, x: Array) -> tuple[Array, Array, Array]:
    """Return (L, g', y) at sensor value x: L = A diag(g') C, g' = 1 - y^2, y = tanh(C x + H)."""
    y = np.tanh(C @ x + H)
    slope = 1.0 - y * y
    L = A @ (slope[:, None] * C)
    return L, slope, y


def _sensitivity(L: Array, regularization: float) -> Array:
    """Q = L L^T + lambda I, the (regularised) sensitivity matrix of the loop."""
    return L @ L.T + regularization * np.eye(L.shape[0])


def homeokinetic_error(
    C: Array, H: Array, A: Array, x: Array, xi: Array, regularization: float
) -> float:
    """E = xi^T Q^-1 xi: small when the loop is sensitive (large L) and predictable (small xi)."""
    L, _, _ = _loop_jacobian(C, H, A, x)
    Q = _sensitivity(L, regularization)
    return float(xi @ np.linalg.solve(Q, xi))


def learning_gradients(
    C: Array, H: Array, A: Array, x: Array, xi: Array, regularization: float
) -> tuple[Array, Array]:
    """Update directions (dC, dH) = -1/2 dE/d(C, H): the paper's Eq. 11 without eps.

    For square invertible L and lambda = 0, v = L^T Q^-1 xi reduces to the paper's L^-1 xi.
    """
    L, slope, y = _loop_jacobian(C, H, A, x)
    eta = np.linalg.solve(_sensitivity(L, regularization), xi)
    v = L.T @ eta
    zeta = slope * (A.T @ eta)
    rho = C @ v
    anti_hebbian = 2.0 * zeta * rho * y
    dC = np.outer(zeta, v) - np.outer(anti_hebbian, x)
    dH = -anti_hebbian
    return dC, dH


class HomeokineticConfig(BaseModel):
    """The homeokinetic controller y = tanh(C x + H) and its world model x' = A y + B."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    rule: Literal["homeokinetic"] = Field(
        default="homeokinetic", description="The paper's rule: gradient descent on E."
    )
    frozen: Frozen = False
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


def reference_step(io: RuleIO, config: HomeokineticConfig) -> None:
    """One step of the rule in plain numpy, the specification ``homeokinetic.c`` follows:
    learn from the last step (when there is one), then y = tanh(C x + H)."""
    if io.has_prev:
        xi = io.x - (io.A @ io.y_prev + io.B)
        error = homeokinetic_error(io.C, io.H, io.A, io.x_prev, xi, config.regularization)
        dC, dH = learning_gradients(io.C, io.H, io.A, io.x_prev, xi, config.regularization)
        io.C[...] += clip_update(config.eps_c * dC, config.update_clip)
        io.H[...] += clip_update(config.eps_c * dH, config.update_clip)
        io.A[...] += clip_update(config.eps_a * np.outer(xi, io.y_prev), config.model_update_clip)
        io.B[...] += clip_update(config.eps_a * xi, config.model_update_clip)
        io.xi[...] = xi
        io.error[...] = error
    io.y[...] = np.tanh(io.C @ io.x + io.H)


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
        s, r = self.arrays, self.robot
        io = RuleIO.of_robot(s, r, x)
        try:
            reference_step(io, self.config)
        except np.linalg.LinAlgError:  # singular Q: treat like any other divergence
            return self.recover()
        s.x_prev[r] = x
        s.y_prev[r] = io.y
        s.has_prev[r] = 1
        if not (s.is_finite(r) and np.isfinite(s.error[r])):
            return self.recover()
        return io.y.copy()

    def recover(self) -> Array:
        """The divergence guard: count it, start knowing nothing, keep the motors at rest
        (the zero motor values returned)."""
        self.arrays.reinitialisations[self.robot] += 1
        self.know_nothing()
        return np.zeros(self.arrays.n_motors)


def _pure_descent(eps_c: float, eps_a: float) -> HomeokineticConfig:
    """The rule's step with nothing clipped: exactly its gradient descent, at these rates."""
    return HomeokineticConfig(eps_c=eps_c, eps_a=eps_a, update_clip=None, model_update_clip=None)


def _model_error(io: RuleIO) -> Array:
    """xi = x - (A y_prev + B), what the world model failed to predict."""
    return io.x - (io.A @ io.y_prev + io.B)


DESCENTS = (
    Descent(
        what="controller",
        learnt=("C", "H"),
        config=lambda: _pure_descent(eps_c=1.0, eps_a=0.0),
        rate=1.0,
        error=lambda io, config: homeokinetic_error(
            io.C, io.H, io.A, io.x_prev, _model_error(io), config.regularization
        ),
        sample=lambda rng, n, m, config: typical_inputs(rng, n, m, np.zeros(0)),
    ),
    Descent(
        what="world model",
        learnt=("A", "B"),
        config=lambda: _pure_descent(eps_c=0.0, eps_a=1.0),
        rate=1.0,
        error=lambda io, config: float(_model_error(io) @ _model_error(io)),
        sample=lambda rng, n, m, config: typical_inputs(rng, n, m, np.zeros(0)),
    ),
)

RULE = Rule(
    name="homeokinetic",
    summary="the paper's",
    config=HomeokineticConfig,
    reference=reference_step,
    c_step="ltr_homeokinetic_step",
    c_params="ltrHomeokineticParams",
    controller=HomeokineticController,
    start_only=frozenset({"init_scale"}),
    frozen_parameters={"eps_c": 0.0, "eps_a": 0.0},
    rates=("eps_c", "eps_a"),
    log_fields={"eps_c": "eps_C", "eps_a": "eps_A", "regularization": "Regularization"},
    descents=DESCENTS,
)
