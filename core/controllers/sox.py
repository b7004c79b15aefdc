"""Sox, the homeokinetic rule of "The Playful Machine" (Der and Martius 2012), in numpy.

The closed loop runs the C step ``ltr_sox_step`` in ``sox.c`` (struct ``ltrSoxParams`` in
``sox.h``, filled from ``SoxConfig`` by field name); ``step`` here is its specification, and
the tests hold the two together.

Written from the book's chapter on homeokinesis and the equations of LpzRobots'
``selforg/controller/sox.cpp``; nothing is copied, the notation is ours. Beside the paper's
rule it has a sensor branch in the world model and the Moore-Penrose inverse of the loop's
Jacobian instead of a regularised one.

Controller ``y = tanh(C x + H)``, world model ``x' = A y + S x + B``. One step with sensor
values x_t (``step`` here, ``ltr_sox_step`` in sox.c):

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
- The C step solves with L's LU factors (for an invertible L, L^+ = L^-1) and, when
  a pivot says L is singular, uses ``L^T (L L^T + 1e-9 I)^-1``, the pseudo-inverse's limit;
  both on the stack. The reference uses ``np.linalg.pinv``; they agree to rounding for
  an invertible L and to about 1e-6 for a singular one (the ridge trades its bias against
  the rounding that the null space of L^T amplifies).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field

from .arrays import CompiledRuleController
from .rule import Descent, Frozen, Rule, RuleIO, RuleMatrix, typical_inputs

Array = NDArray[np.float64]

CLIP_CONTROLLER = 0.05  # per-element bound on each C, H update (the source's)
CLIP_MODEL = 0.1  # per-element bound on each A, S, B update
LOG_ERROR_SCALE = 0.1  # the logarithmic error's factor LOG_ERROR_SCALE / (E + LOG_ERROR_OFFSET)
LOG_ERROR_OFFSET = 0.001
S_DAMPING_FACTOR = 10.0  # S forgets ten times as fast as B
# sox.c repeats these five (beside its solve's ridge and pivot tolerance, both 1e-9):
# change them in both places.


class SoxConfig(BaseModel):
    """What a user may change in Sox; defaults are the source's own."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    rule: Literal["sox"] = Field(
        default="sox", description="Sox: homeokinesis with a sensor branch and L's pseudo-inverse."
    )
    frozen: Frozen = False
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
# State and start (the compiled step is sox.c's ltr_sox_step)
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


def loop_eigenvalues(C: Array, A: Array, row: Array) -> NDArray[np.complex128]:
    """The m largest eigenvalues (by modulus) of Sox's response matrix A C + S (n x n)."""
    n, m = A.shape
    values = np.linalg.eigvals(A @ C + sensor_branch(row, n)).astype(np.complex128)
    return values[np.argsort(-np.abs(values), kind="stable")[:m]]


class SoxController(CompiledRuleController):
    """One robot's Sox as a session drives it outside the compiled loop."""

    start = staticmethod(know_nothing)


def reference_step(io: RuleIO, config: SoxConfig) -> None:
    """``step`` on the loop's arrays and row, as the C step takes them (``RuleIO``); the
    damping pulls C back to its start, c_init I."""
    m, n = io.C.shape
    S = sensor_branch(io.state, n)
    start_C = config.c_init * np.eye(m, n)
    x_prev, y_prev = (io.x_prev, io.y_prev) if io.has_prev else (None, None)
    y, xi, error = step(io.C, io.H, io.A, io.B, S, start_C, x_prev, y_prev, io.x, config)
    io.y[...] = y
    if io.has_prev:
        io.xi[...] = xi
        io.error[...] = error


def _descent_inputs(rng: np.random.Generator, n: int, m: int, config: SoxConfig) -> RuleIO:
    """A learning step's inputs, S within 10 % of its start s_init I (so S, which alone
    spans the sensor directions the motors cannot reach when n > m, stays invertible)."""
    S = config.s_init * (np.eye(n) + 0.1 * rng.uniform(-1, 1, (n, n)))
    return typical_inputs(rng, n, m, S.ravel())


def _model_error(io: RuleIO) -> Array:
    """xi of ``model_error`` from a step's inputs (S is the whole state row)."""
    S = sensor_branch(io.state, len(io.x))
    return model_error(io.A, S, io.B, io.x_prev, io.y_prev, io.x)


# Rates small enough that no step reaches the fixed clips (CLIP_CONTROLLER, CLIP_MODEL); no
# damping, sense 1 and the plain error: the step is then exactly a gradient descent.
DESCENTS = (
    Descent(
        what="controller",
        learnt=("C", "H"),
        config=lambda: SoxConfig(eps_c=1e-4, eps_a=0.0, damping=0.0),  # |dE/dC| reaches
        rate=1e-4,  # 200 at n = 6, where L's pseudo-inverse is large
        error=lambda io, config: sox_error(
            io.C, io.H, io.A, sensor_branch(io.state, len(io.x)), io.x_prev, _model_error(io)
        ),
        sample=_descent_inputs,
    ),
    Descent(  # not A: Sox learns it with the y of the current C, not the y that was sent
        what="world model",
        learnt=("state", "B"),
        config=lambda: SoxConfig(eps_c=0.0, eps_a=0.1, damping=0.0),
        rate=0.1,
        error=lambda io, config: float(_model_error(io) @ _model_error(io)),
        sample=_descent_inputs,
    ),
)

RULE = Rule(
    name="sox",
    summary="its successor (The Playful Machine)",
    config=SoxConfig,
    reference=reference_step,
    c_step="ltr_sox_step",
    c_params="ltrSoxParams",
    controller=SoxController,
    state_size=state_size,
    start_only=frozenset({"s_init"}),
    frozen_parameters={"eps_c": 0.0, "eps_a": 0.0, "damping": 0.0},
    c_constants="ltr_sox_constants",
    constants=globals(),
    presets=PRESETS,
    rates=("eps_c", "eps_a"),
    log_fields={"eps_c": "eps_C", "eps_a": "eps_A"},
    loop_eigenvalues=loop_eigenvalues,
    loop_matrix="A C + S",
    extra_matrix=RuleMatrix(
        "S", "the world model's sensor branch", lambda row, n, m: sensor_branch(row, n)
    ),
    descents=DESCENTS,
)
