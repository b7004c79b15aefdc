"""DEP, differential extrinsic plasticity (Der and Martius, PNAS 2015): the numpy reference.

Written from the paper and the equations of LpzRobots' ``selforg/controller/dep.cpp``;
nothing is copied, the notation is ours. We build LpzRobots' variant (one step of history
per product, a low-pass C and each motor's row normalised on its own) rather than depRL's
(a sum over a window of tau steps, the whole q = C x normalised to unit length), because
LpzRobots' is the one written for robots like ours, at a 10 ms control step, by the same
authors as the sphere; depRL's is tuned for musculoskeletal models at other rates.

Controller ``y = tanh(C x + H)``; the "model" A is fixed: the identity (for n >= 2m,
the identity stacked, as the source does for paired sensors). One step with sensor values
x_t, the history held as a shift register x_t, x_{t-1}, ... (``step`` here; the closed loop
runs the same arithmetic in C, ``ltr_dep_step`` in ``dep.c``, declared in ``dep.h``):

1. ``chi = x_t - x_{t-1}`` (the sensor velocity), ``v = x_{t-d} - x_{t-d-1}`` with d the
   time distance, ``mu = A^T chi``;
2. ``C_u += urate (mu v^T - C_u)``: a fast, low-passed Hebbian product of velocities;
3. each motor's row normalised: ``C_k = 0.3 kappa C_u,k / (|(C_u A)_k| + 1e-12)``;
4. ``H -= clip(eps_h y_{t-1}, +-0.05) + 0.001 H``;
5. ``y_t = tanh(C x_t + H)``.

DEP is not a gradient rule, so it has no gradient to check. It learns no model (the source's
model learning is off by default, eps_A = 0, and is left out), so the slot that holds the
other rules' model error holds chi, and the error E is ``chi^T chi``.

Where we depart from the source: after 'know nothing' the history is filled with the first
reading, so the first velocities are 0 (the source's buffers start at 0, which makes the
first chi the whole reading).

The rule-state row holds C_u (m, n) then the history (HISTORY, n), newest reading first
(``unpack``); ``dep.h`` names the same layout for C.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field

from .arrays import CompiledRuleController
from .rule import Frozen, Rule, RuleIO, RuleMatrix

Array = NDArray[np.float64]

NORM_PREFACTOR = 0.3  # the source multiplies kappa by this in the per-motor normalisation
NORM_REGULARIZATION = 1e-12  # keeps a zero row's normalisation finite
BIAS_CLIP = 0.05  # per-element bound on each bias step
BIAS_DECAY = 0.001  # the bias's slow decay per step
MAX_TIME_DISTANCE = 10
HISTORY = MAX_TIME_DISTANCE + 2  # readings the shift register keeps


class DepConfig(BaseModel):
    """What a user may change in DEP; defaults are LpzRobots' own."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    rule: Literal["dep"] = Field(
        default="dep", description="DEP: differential extrinsic plasticity (PNAS 2015)."
    )
    frozen: Frozen = False
    kappa: float = Field(
        default=5.0,
        ge=0.0,
        le=20.0,
        description="Synaptic boost: each motor's row of C A is normalised to 0.3 kappa.",
    )
    urate: float = Field(
        default=0.1, gt=0.0, le=1.0, description="Update rate of the low-passed C_u."
    )
    time_distance: int = Field(
        default=1,
        ge=0,
        le=MAX_TIME_DISTANCE,
        description="Steps between the velocities in the product (timedist).",
    )
    eps_h: float = Field(
        default=0.1, ge=0.0, le=5.0, description="Rate of the bias's push against y."
    )
    c_init: float = Field(
        default=0.0, ge=0.0, le=10.0, description="C_u starts as c_init times the identity."
    )


PRESETS: dict[str, Callable[[], DepConfig]] = {}

# --------------------------------------------------------------------------------------------
# The rule as pure numpy functions
# --------------------------------------------------------------------------------------------


def fixed_model(n: int, m: int) -> Array:
    """A: sensor i answers motor i mod m (the identity, stacked when n >= 2m as the source's
    paired sensors)."""
    A = np.zeros((n, m))
    rows = n if n >= 2 * m else m
    for i in range(min(rows, n)):
        A[i, i % m] = 1.0
    return A


def normalised(C_update: Array, A: Array, kappa: float) -> Array:
    """Each motor's row of C_u scaled so that its row of C_u A has length 0.3 kappa."""
    norms = np.linalg.norm(C_update @ A, axis=1)
    return C_update * (NORM_PREFACTOR * kappa / (norms + NORM_REGULARIZATION))[:, None]


def step(
    C: Array,
    H: Array,
    A: Array,
    C_update: Array,
    history: Array,
    has_prev: bool,
    y_prev: Array,
    x: Array,
    config: DepConfig,
) -> tuple[Array, Array, float]:
    """One step of the numpy reference, updating C, H, C_update and history (HISTORY, n) in
    place: (y_t, chi, E)."""
    if has_prev:
        history[1:] = history[:-1].copy()
        history[0] = x
    else:
        history[...] = x
    d = config.time_distance
    chi = history[0] - history[1]
    v = history[d] - history[d + 1]
    mu = A.T @ chi
    C_update += config.urate * (np.outer(mu, v) - C_update)
    C[...] = normalised(C_update, A, config.kappa)
    H -= np.clip(config.eps_h * y_prev, -BIAS_CLIP, BIAS_CLIP) + BIAS_DECAY * H
    y = np.tanh(C @ x + H)
    return y, chi, float(chi @ chi)


# --------------------------------------------------------------------------------------------
# State and parameters (the step itself runs in C: dep.c)
# --------------------------------------------------------------------------------------------


def state_size(n: int, m: int, config: DepConfig) -> int:
    """Floats DEP keeps beyond C, H, A: C_u (m, n) and the history (HISTORY, n)."""
    return m * n + HISTORY * n


def unpack(row: Array, n: int, m: int) -> tuple[Array, Array]:
    """Views (C_u (m, n), history (HISTORY, n)) into a robot's rule-state row."""
    return row[: m * n].reshape(m, n), row[m * n : m * n + HISTORY * n].reshape(HISTORY, n)


def know_nothing(C: Array, H: Array, A: Array, B: Array, row: Array, config: DepConfig) -> None:
    """The rule's start: C_u = c_init I, C its normalised form, A the fixed model, H = 0."""
    m, n = C.shape
    A[...] = fixed_model(n, m)
    H[...] = 0.0
    B[...] = 0.0
    row[...] = 0.0
    C_update, _ = unpack(row, n, m)
    C_update[...] = config.c_init * np.eye(m, n)
    C[...] = normalised(C_update, A, config.kappa) if config.c_init > 0 else 0.0


class DepController(CompiledRuleController):
    """One robot's DEP as a session drives it outside the compiled loop."""

    start = staticmethod(know_nothing)


def reference_step(io: RuleIO, config: DepConfig) -> None:
    """``step`` on the loop's arrays and row, as the C step takes them (``RuleIO``): chi goes
    where the other rules keep their model error (the glossary's xi)."""
    m, n = io.C.shape
    C_update, history = unpack(io.state, n, m)
    y, chi, error = step(io.C, io.H, io.A, C_update, history, io.has_prev, io.y_prev, io.x, config)
    io.y[...] = y
    io.xi[...] = chi
    io.error[...] = error


RULE = Rule(
    name="dep",
    summary="differential extrinsic plasticity",
    config=DepConfig,
    reference=reference_step,
    c_step="ltr_dep_step",
    c_params="ltrDepParams",
    controller=DepController,
    state_size=state_size,
    start_only=frozenset({"c_init"}),
    frozen_parameters={"urate": 0.0, "eps_h": 0.0},
    c_constants="ltr_dep_constants",
    constants=globals(),
    c_enums={"LTR_DEP_HISTORY": HISTORY, "LTR_DEP_MAX_TIME_DISTANCE": MAX_TIME_DISTANCE},
    presets=PRESETS,
    loop_matrix="C A",
    c_title="C (controller, normalised)",
    a_title="A (fixed model)",
    extra_matrix=RuleMatrix(
        "C_u",
        "the low-passed product before normalisation",
        lambda row, n, m: unpack(row, n, m)[0],
    ),
    no_descent_because="a Hebbian product of sensor velocities, low-passed and normalised: "
    "it descends no error",
)
