"""InvertMotorNStep, the authors' homeokinetic controller (LpzRobots): the numpy reference.

Re-derived from the equations of LpzRobots' ``selforg/controller/invertmotornstep`` (the 2011
to 2013 import: the 2006 controller the sphere paper ran is not in the repository's history,
so the code of late 2007 onward is what is modelled; its eta clip and v clip date from then).
Nothing is copied; the notation is ours.

n sensors x, m motors y, n >= m (the source insists). Controller ``y = tanh(C x + H)`` with
C (m, n), H (m); forward model ``x' ~ A y + B`` with A (n, m), B (n). Every sensor is "x": C
starts as the rectangular identity (extra sensors drive no motor at first) and A predicts all
sensors from the motors.

One step, t the counter on entry and bs the buffer size (``step``; invertmotornstep.c):

1. ``x_buf[t] = x``; ``y = tanh(C x + H)`` with the previous C, H (output before learning);
   ``y_buf[t] = y``.
2. Only when t > bs (the first bs + 1 calls do not learn):

   a. model error ``xi = x_t - (A y_{t-1} + B)`` and ``|xi|^2``, with the current A, B;
   b. ``eta = clip((A^T A)^-1 A^T xi, +-eta_clip)``, the least-squares pull-back of xi into
      motor space (no regulariser); with relative_e ``eta /= |y_t| + 0.1`` using the *new*
      y_t; ``eta_buf[t-1] = eta``;
   c. controller, summed (not averaged) over s = 1..steps with v = 0 at the start:
      ``z = C x_{t-s} + H`` (current C, H), ``shift = clip(tanh(eta_{t-s}) + v, +-1)``,
      ``zeta = shift / g'``, ``R = C A``, ``chi = (R R^T + 0.001 I)^-1 zeta``,
      ``v = clip(R^T chi, +-1)``, ``rho = -(g''/g') chi zeta``;
      ``dC += eps_c (chi (A v)^T - rho x_{t-s}^T)``, ``dH += -eps_c rho``; then both times
      the error factor of the *last* v and times the reinforce factor (0 in the very first
      learning step, 1 afterwards: that step leaves C, H alone);
   d. with adapt_rate > 0, eps_c moves towards a nominal update size (acts next step);
   e. ``C += clip(dC, +-clip_c)``, ``H += clip(dH, +-clip_h)``;
   f. running mean ``avg = 0.999 avg + 0.001 |xi|^2`` (updated before the test); if
      ``|xi|^2 > 5 avg`` the model does not learn this step ("pain"); otherwise
      ``dA = eps_a f xi y_{t-1}^T``, ``dB = eps_a factor_b f xi + noise_b u_b``, eps_a
      adapts (adapt_rate != 0), ``A += clip(dA, +-clip_a)``, ``B += clip(dB, +-clip_b)``.
      A changes after C, so the controller always learns with the old A.
3. ``t += 1``.

Where the source surprises:

- g' is taken at the clipped, shifted argument (mean-value form):
  ``g' = 1 - tanh^2(clip(z, +-3) + clip(shift, +-1))``, and ``g''/g' = -2 tanh`` of the same;
  1/g' is not floored (the clips keep g' above 1.3e-3).
- "steps" is not a horizon: summand s uses the stale ``eta_{t-s}`` (computed with an older A),
  the old input ``x_{t-s}`` re-fed through today's C, H, and the v of summand s - 1. With
  steps = 2 the first learning step reads an eta slot still at 0.
- The buffered eta, already clipped to +-0.5, goes through tanh before use.
- The error factor (dU/dE for U = E, the log or the root error) is 1 by default,
  ``0.01 / (E + 1e-6)`` for log and ``0.1 / sqrt(E + 1e-6)`` for root; bit 1 of
  loga_e / root_e is the controller, bit 2 the model, and root overrides log. So set A's
  loga_e = 2 does nothing (root_e = 3 also claims the model).
- With these factors every update is a gradient step: the controller summand is
  ``-1/2 dE_s/d(C, H)`` of ``E_s = zeta^T (R R^T + lambda I)^-1 zeta`` with the shift held
  fixed (exact while no clip binds; the chained v is a truncated gradient), and the model is
  ``-1/2 d|xi|^2 / d(A, B)`` (the tests check both against finite differences).
- The guard blocks only the model (and its rate adaptation and bias noise); the controller
  has already learned from the same xi.
- Adaptation uses mean absolute values. eps_c: down by 10 adapt_rate when
  ``mean|dC| + 0.05 mean|dH| > nom_update mean|C|``, up by adapt_rate otherwise, cap 5 (its
  guard is adapt_rate > 0). eps_a: a dead band, up by adapt_rate below ``mean|A| / 2500``,
  down by 5 adapt_rate above ``mean|A| / 250``, cap 2 (guard adapt_rate != 0; nom_update is
  not used).
- The update clip on B is squashsize (0.01), like C and A; only H gets ten times that (0.1).
- noise_b defaults to 0.001, not 0: the model bias performs a small random walk.

Left out, because every sphere simulation leaves it at its default: sensor averaging and
delay (s4avg = s4delay = 1), motor noise (noiseY = 0), a random part of the initial C
(cNonDiag = 0), and management, teaching, active exploration, S matrices, sensor weights.

The numpy ``step`` is the specification. The closed loop runs ``ltr_invertmotornstep_step`` in
``invertmotornstep.c``, the same arithmetic in the same order on one flat float64 row per robot
(laid out by ``state_offsets``, the one definition of the row; the C step mirrors it) plus the
C, H, A, B arrays every rule shares; it turns its n standard normal draws into the uniform u_b
as ``erf(draw / sqrt(2))``. The only other difference is the linear solves (Cholesky there,
``np.linalg.solve`` here): one step agrees to rounding, though over a long run with A^T A badly
conditioned the rounding grows (the tests compare step by step). This module steps nothing for
the loop: it sets the row up (``know_nothing``), reads it back (``unpack_state``) and takes
live rate changes (``write_rates``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from letitroll.core.controllers.arrays import ControllerArrays

Array = NDArray[np.float64]

__all__ = [
    "PRESETS",
    "STATE_FIELDS",
    "ControllerTerm",
    "InvertMotorNStepConfig",
    "InvertMotorNStepState",
    "adapt_eps_a",
    "adapt_eps_c",
    "backprop_model_error",
    "controller_output",
    "controller_term",
    "controller_update",
    "error_factor",
    "g2_over_g1_clipped",
    "g_prime_clipped",
    "homeokinetic_error",
    "init_state",
    "know_nothing",
    "model_error",
    "model_update",
    "pack_state",
    "relative_error_scaling",
    "scaled_error",
    "state_offsets",
    "state_size",
    "step",
    "unpack_state",
    "write_rates",
]

# --------------------------------------------------------------------------------------------
# Constants the source hard-codes
# --------------------------------------------------------------------------------------------

Z_CLIP = 3.0  # |z| bound inside g' and g''/g'
SHIFT_CLIP = 1.0  # |shift| bound inside g' and g''/g'
SHIFT_LIMIT = 1.0  # bound on shift = tanh(eta) + v and on v = R^T chi
R_REGULARIZATION = 0.001  # lambda in chi = (R R^T + lambda I)^-1 zeta
EPS_C_MAX = 5.0  # cap of the adapted eps_c
EPS_A_MAX = 2.0  # cap of the adapted eps_a
ADAPT_C_DOWN = 10.0  # eps_c shrinks by this times adapt_rate, grows by adapt_rate
ADAPT_A_DOWN = 5.0  # eps_a shrinks by this times adapt_rate, grows by adapt_rate
ADAPT_A_LOW = 1.0 / 2500.0  # eps_a grows while mean|dA| < this * mean|A|
ADAPT_A_HIGH = 1.0 / 250.0  # eps_a shrinks while mean|dA| > this * mean|A|
ADAPT_H_WEIGHT = 0.05  # weight of mean|dH| in the size of a controller update
XSI_AVG_RATE = 0.001  # rate of the running mean of |xi|^2
XSI_AVG_INIT = 0.2  # that running mean at 'know nothing'
XSI_GUARD_FACTOR = 5.0  # no model learning while |xi|^2 > this * running mean
ROOT_E_SCALE = 0.1  # root error factor ROOT_E_SCALE / sqrt(E + ERROR_OFFSET)
LOGA_E_SCALE = 0.01  # log error factor LOGA_E_SCALE / (E + ERROR_OFFSET)
ERROR_OFFSET = 1e-6  # keeps the log and root factors finite at E = 0
RELATIVE_E_OFFSET = 0.1  # relative_e divides eta by |y| + this
INITIAL_REINFORCE_FACTOR = 0.0  # the constructor's value: the first controller update is void

# --------------------------------------------------------------------------------------------
# Configuration
# --------------------------------------------------------------------------------------------


class InvertMotorNStepConfig(BaseModel):
    """What a user may change in InvertMotorNStep; defaults are the source's own (set B)."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    rule: Literal["invertmotornstep"] = "invertmotornstep"
    steps: int = Field(
        default=1, ge=1, le=10, description="Past steps whose controller updates are summed."
    )
    eps_c: float = Field(
        default=0.1, ge=0.0, le=EPS_C_MAX, description="Controller learning rate (epsC)."
    )
    eps_a: float = Field(
        default=0.1, ge=0.0, le=EPS_A_MAX, description="Model learning rate (epsA)."
    )
    factor_b: float = Field(
        default=0.2, ge=0.0, le=100.0, description="Extra factor on the model bias's rate."
    )
    adapt_rate: float = Field(
        default=0.0,
        ge=0.0,
        lt=0.1,
        description="Rate of the learning-rate adaptation (0 = off); eps_c falls 10x as fast.",
    )
    nom_update: float = Field(
        default=0.005,
        ge=0.0,
        le=1.0,
        description="Nominal controller update relative to mean|C|, the target of eps_c.",
    )
    root_e: int = Field(
        default=0,
        ge=0,
        le=3,
        description="Root error: bit 1 controller, bit 2 model; overrides loga_e.",
    )
    loga_e: int = Field(
        default=0, ge=0, le=3, description="Log error: bit 1 controller, bit 2 model."
    )
    relative_e: bool = Field(
        default=False, description="Divide the motor error eta by |y| + 0.1 (relative error)."
    )
    noise_b: float = Field(
        default=0.001,
        ge=0.0,
        le=1.0,
        description="Uniform noise amplitude added to each model-bias update.",
    )
    buffersize: int = Field(
        default=50,
        ge=3,
        le=1000,
        description="Ring-buffer length; learning starts after buffersize + 1 steps.",
    )
    c_init: float = Field(
        default=1.0, ge=0.0, le=100.0, description="C starts as c_init times the identity."
    )
    clip_c: float = Field(
        default=0.01, gt=0.0, le=10.0, description="Per-element bound on each C update."
    )
    clip_h: float = Field(
        default=0.1, gt=0.0, le=10.0, description="Per-element bound on each H update."
    )
    clip_a: float = Field(
        default=0.01, gt=0.0, le=10.0, description="Per-element bound on each A update."
    )
    clip_b: float = Field(
        default=0.01,
        gt=0.0,
        le=10.0,
        description="Per-element bound on each B update: 0.01 as in the source, not 0.1.",
    )
    eta_clip: float = Field(
        default=0.5, gt=0.0, le=10.0, description="Bound on the motor-space error eta."
    )

    # A field validator, not a model validator: on assignment pydantic runs an "after" model
    # validator once the value is already set, so a rejected value would stay in the model.
    @field_validator("steps", "buffersize")
    @classmethod
    def _steps_fit_buffer(cls, value: int, info: ValidationInfo) -> int:
        """The buffer must hold every past step a summand reads (the source asserts it)."""
        both = {**info.data, info.field_name: value}
        if "steps" in both and "buffersize" in both and both["steps"] >= both["buffersize"]:
            raise ValueError("steps must be smaller than buffersize")
        return value

    @classmethod
    def set_a(cls) -> InvertMotorNStepConfig:
        """Set A: the 2006 sphere simulation (sphericalrobot/main.cpp, March to July 2006)."""
        return cls(steps=2, eps_c=0.01, eps_a=0.005, adapt_rate=0.001, root_e=3, loga_e=2)

    @classmethod
    def set_b(cls) -> InvertMotorNStepConfig:
        """Set B: the controller's stock defaults."""
        return cls()


PRESETS: dict[str, Callable[[], InvertMotorNStepConfig]] = {
    "set_a": InvertMotorNStepConfig.set_a,
    "set_b": InvertMotorNStepConfig.set_b,
}

# --------------------------------------------------------------------------------------------
# The rule as pure numpy functions
# --------------------------------------------------------------------------------------------


def controller_output(C: Array, H: Array, x: Array) -> Array:
    """Motor values y = tanh(C x + H)."""
    return np.tanh(C @ x + H)


def model_error(A: Array, B: Array, x_now: Array, y_prev: Array) -> Array:
    """Prediction error xi = x_t - (A y_{t-1} + B) of the forward model."""
    return x_now - (A @ y_prev + B)


def backprop_model_error(A: Array, xsi: Array, eta_clip: float) -> Array:
    """Motor-space error eta = clip((A^T A)^-1 A^T xi): least squares, no regulariser."""
    eta: Array = np.asarray(np.linalg.solve(A.T @ A, A.T @ xsi), dtype=np.float64)
    return np.clip(eta, -eta_clip, eta_clip)


def relative_error_scaling(eta: Array, y: Array) -> Array:
    """relative_e: eta / (|y| + 0.1), an error relative to the motor value."""
    return eta / (np.abs(y) + RELATIVE_E_OFFSET)


def _clipped_argument(z: Array, shift: Array) -> Array:
    """tanh of the mean-value argument clip(z, 3) + clip(shift, 1) that g' and g''/g' share."""
    return np.tanh(np.clip(z, -Z_CLIP, Z_CLIP) + np.clip(shift, -SHIFT_CLIP, SHIFT_CLIP))


def g_prime_clipped(z: Array, shift: Array) -> Array:
    """g' = 1 - tanh^2 at the clipped, shifted argument (mean-value theorem form)."""
    k = _clipped_argument(z, shift)
    return 1.0 - k * k


def g2_over_g1_clipped(z: Array, shift: Array) -> Array:
    """g''/g' = -2 tanh at the same argument as ``g_prime_clipped``."""
    return -2.0 * _clipped_argument(z, shift)


def error_factor(e2: float, loga: bool, root: bool) -> float:
    """dU/dE turning a squared-error gradient into the log or root one; root wins over log."""
    if root:
        return ROOT_E_SCALE / math.sqrt(e2 + ERROR_OFFSET)
    if loga:
        return LOGA_E_SCALE / (e2 + ERROR_OFFSET)
    return 1.0


def scaled_error(e2: float, loga: bool, root: bool) -> float:
    """The error U(E) whose derivative is ``error_factor``: E, 0.01 ln(E + e0), 0.2 sqrt(E + e0)."""
    if root:
        return 2.0 * ROOT_E_SCALE * math.sqrt(e2 + ERROR_OFFSET)
    if loga:
        return LOGA_E_SCALE * math.log(e2 + ERROR_OFFSET)
    return e2


def homeokinetic_error(
    C: Array, H: Array, A: Array, x: Array, shift: Array, regularization: float = R_REGULARIZATION
) -> float:
    """E = zeta^T (R R^T + lambda I)^-1 zeta with R = C A, zeta = shift / g', shift fixed.

    The error one controller summand descends; with lambda = 0 it is |R^-1 zeta|^2 = |v|^2.
    """
    zeta = shift / g_prime_clipped(C @ x + H, shift)
    R = C @ A
    M = R @ R.T + regularization * np.eye(R.shape[0])
    return float(zeta @ np.linalg.solve(M, zeta))


class ControllerTerm(NamedTuple):
    """One summand of the controller rule: its gradient pieces and intermediates."""

    grad_c: Array  # chi (A v)^T - rho x^T, which is -1/2 dE/dC
    grad_h: Array  # -rho, which is -1/2 dE/dH
    v: Array  # clip(R^T chi), carried into the next (older) summand
    shift: Array  # clip(tanh(eta) + v_prev)
    chi: Array
    zeta: Array
    rho: Array


def controller_term(
    C: Array,
    H: Array,
    A: Array,
    x: Array,
    eta: Array,
    v_prev: Array,
    regularization: float = R_REGULARIZATION,
) -> ControllerTerm:
    """One summand for a buffered input x and buffered eta (which goes through tanh first)."""
    z = C @ x + H
    shift = np.clip(np.tanh(eta) + v_prev, -SHIFT_LIMIT, SHIFT_LIMIT)
    zeta = shift / g_prime_clipped(z, shift)
    R = C @ A
    M = R @ R.T + regularization * np.eye(R.shape[0])
    chi: Array = np.asarray(np.linalg.solve(M, zeta), dtype=np.float64)
    v = np.clip(R.T @ chi, -SHIFT_LIMIT, SHIFT_LIMIT)
    rho = -(g2_over_g1_clipped(z, shift) * chi * zeta)
    grad_c = np.outer(chi, A @ v) - np.outer(rho, x)
    return ControllerTerm(grad_c, -rho, v, shift, chi, zeta, rho)


def controller_update(
    C: Array,
    H: Array,
    A: Array,
    x_hist: Array,
    eta_hist: Array,
    eps_c: float,
    reinforce_factor: float,
    loga: bool,
    root: bool,
    regularization: float = R_REGULARIZATION,
) -> tuple[Array, Array, Array]:
    """Unclipped (dC, dH) summed over the rows of x_hist, eta_hist (newest first) and the last v.

    Both are scaled by the error factor of the last |v|^2 and by the reinforce factor.
    """
    dC = np.zeros_like(C)
    dH = np.zeros(C.shape[0])
    v = np.zeros(C.shape[0])
    for x, eta in zip(x_hist, eta_hist, strict=True):
        term = controller_term(C, H, A, x, eta, v, regularization)
        v = term.v
        dC += eps_c * term.grad_c
        dH += eps_c * term.grad_h
    factor = error_factor(float(v @ v), loga, root) * reinforce_factor
    return dC * factor, dH * factor, v


def model_update(
    xsi: Array,
    y_prev: Array,
    eps_a: float,
    factor_b: float,
    b_noise: Array,
    loga: bool,
    root: bool,
) -> tuple[Array, Array]:
    """Unclipped delta rule dA = eps_a f xi y^T, dB = eps_a factor_b f xi + b_noise."""
    factor = error_factor(float(xsi @ xsi), loga, root)
    dA = (eps_a * factor) * np.outer(xsi, y_prev)
    dB = (eps_a * factor_b * factor) * xsi + b_noise
    return dA, dB


def adapt_eps_c(
    eps_c: float, C: Array, dC: Array, dH: Array, adapt_rate: float, nom_update: float
) -> float:
    """Steer eps_c towards updates of nom_update * mean|C| (down 10x faster than up), cap 5."""
    size = float(np.mean(np.abs(dC))) + float(np.mean(np.abs(dH))) * ADAPT_H_WEIGHT
    if size - float(np.mean(np.abs(C))) * nom_update > 0:
        eps_c = eps_c * (1.0 - ADAPT_C_DOWN * adapt_rate)
    else:
        eps_c = eps_c * (1.0 + adapt_rate)
    return min(EPS_C_MAX, eps_c)


def adapt_eps_a(eps_a: float, A: Array, dA: Array, adapt_rate: float) -> float:
    """Keep mean|dA| within [1/2500, 1/250] * mean|A| by moving eps_a, cap 2."""
    norm = float(np.mean(np.abs(A)))
    size = float(np.mean(np.abs(dA)))
    if size < norm * ADAPT_A_LOW:
        eps_a = eps_a * (1.0 + adapt_rate)
    elif size > norm * ADAPT_A_HIGH:
        eps_a = eps_a * (1.0 - ADAPT_A_DOWN * adapt_rate)
    return min(EPS_A_MAX, eps_a)


# --------------------------------------------------------------------------------------------
# State and the reference step
# --------------------------------------------------------------------------------------------


@dataclass
class InvertMotorNStepState:
    """One controller's state; ring buffers are indexed by t % buffersize."""

    C: Array  # (m, n) controller
    H: Array  # (m,) controller bias
    A: Array  # (n, m) forward model
    B: Array  # (n,) forward model bias
    x_buf: Array  # (bs, n) sensor values
    y_buf: Array  # (bs, m) motor values
    eta_buf: Array  # (bs, m) motor-space errors; slot t - 1 holds the one computed at t
    t: int  # steps done
    xsi_norm_avg: float  # running mean of |xi|^2 (the model's guard)
    eps_c: float  # controller learning rate, as adapted
    eps_a: float  # model learning rate, as adapted
    reinforce_factor: float  # 0 until the first learning step, then 1
    xsi: Array  # (n,) model error of the last learning step
    v: Array  # (m,) v of the last summand of the last learning step
    xsi_norm: float  # |xi|^2 of the last learning step
    pain: bool  # the guard blocked the model in the last learning step

    @property
    def n(self) -> int:
        """Number of sensors."""
        return self.C.shape[1]

    @property
    def m(self) -> int:
        """Number of motors."""
        return self.C.shape[0]

    @property
    def E(self) -> float:
        """|v|^2 of the last learning step, the source's diagnostic E."""
        return float(self.v @ self.v)

    def copy(self) -> InvertMotorNStepState:
        """A deep copy, arrays included."""
        return copy.deepcopy(self)


def init_state(config: InvertMotorNStepConfig, n: int, m: int) -> InvertMotorNStepState:
    """'Know nothing': C = c_init * I (rectangular), A = I, H = B = 0, empty buffers."""
    if n < m:
        raise ValueError("InvertMotorNStep needs at least as many sensors as motors")
    bs = config.buffersize
    return InvertMotorNStepState(
        C=config.c_init * np.eye(m, n),
        H=np.zeros(m),
        A=np.eye(n, m),
        B=np.zeros(n),
        x_buf=np.zeros((bs, n)),
        y_buf=np.zeros((bs, m)),
        eta_buf=np.zeros((bs, m)),
        t=0,
        xsi_norm_avg=XSI_AVG_INIT,
        eps_c=config.eps_c,
        eps_a=config.eps_a,
        reinforce_factor=INITIAL_REINFORCE_FACTOR,
        xsi=np.zeros(n),
        v=np.zeros(m),
        xsi_norm=0.0,
        pain=False,
    )


def step(
    state: InvertMotorNStepState, config: InvertMotorNStepConfig, x: Array, u_b: Array
) -> Array:
    """One control step in place, in the order of the module docstring; returns y_t.

    u_b (n,) are uniform draws in [-1, 1) for the model-bias noise (used only when the model
    learns and noise_b > 0).
    """
    bs, t = config.buffersize, state.t
    x = np.asarray(x, dtype=float)
    state.x_buf[t % bs] = x
    y = controller_output(state.C, state.H, x)
    state.y_buf[t % bs] = y

    if t > bs:
        y_prev = state.y_buf[(t - 1) % bs]
        xsi = model_error(state.A, state.B, x, y_prev)
        xsi_norm = float(xsi @ xsi)
        state.xsi[:] = xsi
        state.xsi_norm = xsi_norm

        eta = backprop_model_error(state.A, xsi, config.eta_clip)
        if config.relative_e:
            eta = relative_error_scaling(eta, y)
        state.eta_buf[(t - 1) % bs] = eta

        past = [(t - s) % bs for s in range(1, config.steps + 1)]
        dC, dH, v = controller_update(
            state.C,
            state.H,
            state.A,
            state.x_buf[past],
            state.eta_buf[past],
            state.eps_c,
            state.reinforce_factor,
            loga=(config.loga_e & 1) != 0,
            root=(config.root_e & 1) != 0,
        )
        state.reinforce_factor = 1.0
        if config.adapt_rate > 0:
            state.eps_c = adapt_eps_c(
                state.eps_c, state.C, dC, dH, config.adapt_rate, config.nom_update
            )
        state.C += np.clip(dC, -config.clip_c, config.clip_c)
        state.H += np.clip(dH, -config.clip_h, config.clip_h)
        state.v[:] = v

        state.xsi_norm_avg = (1.0 - XSI_AVG_RATE) * state.xsi_norm_avg + XSI_AVG_RATE * xsi_norm
        state.pain = xsi_norm > XSI_GUARD_FACTOR * state.xsi_norm_avg
        if not state.pain:
            if config.noise_b > 0:
                b_noise = config.noise_b * np.asarray(u_b, dtype=float)
            else:
                b_noise = np.zeros(state.n)
            dA, dB = model_update(
                xsi,
                y_prev,
                state.eps_a,
                config.factor_b,
                b_noise,
                loga=(config.loga_e & 2) != 0,
                root=(config.root_e & 2) != 0,
            )
            if config.adapt_rate != 0:
                state.eps_a = adapt_eps_a(state.eps_a, state.A, dA, config.adapt_rate)
            state.A += np.clip(dA, -config.clip_a, config.clip_a)
            state.B += np.clip(dB, -config.clip_b, config.clip_b)

    state.t = t + 1
    return y.copy()


# --------------------------------------------------------------------------------------------
# The closed loop's view: one flat row per robot, which the C step reads and writes
# --------------------------------------------------------------------------------------------

# Names of the offsets ``state_offsets`` returns, in its order (the total length follows).
STATE_FIELDS = (
    "x_buf",  # (bs, n) row-major
    "y_buf",  # (bs, m)
    "eta_buf",  # (bs, m)
    "v",  # (m,)
    "t",
    "xsi_norm_avg",
    "eps_c",
    "eps_a",
    "reinforce_factor",
    "xsi_norm",
    "pain",  # 1.0 or 0.0
)


def state_offsets(
    n: int, m: int, buffersize: int
) -> tuple[int, int, int, int, int, int, int, int, int, int, int, int]:
    """Where each of STATE_FIELDS starts in a robot's row, then the row's length.

    Scalars come first, so they sit at the same place whatever n, m and the buffer size.
    invertmotornstep.c mirrors this layout (its ROW_* and ``layout``); the tests compare rows.
    """
    t, xsi_norm_avg, eps_c, eps_a, reinforce_factor, xsi_norm, pain = 0, 1, 2, 3, 4, 5, 6
    v = 7
    x_buf = v + m
    y_buf = x_buf + buffersize * n
    eta_buf = y_buf + buffersize * m
    size = eta_buf + buffersize * m
    return (
        x_buf, y_buf, eta_buf, v, t, xsi_norm_avg, eps_c, eps_a, reinforce_factor, xsi_norm,
        pain, size,
    )  # fmt: skip


def state_size(n: int, m: int, config: InvertMotorNStepConfig) -> int:
    """Length of one robot's state row."""
    return int(state_offsets(n, m, config.buffersize)[-1])


def pack_state(state: InvertMotorNStepState, out_row: Array) -> None:
    """Write everything but C, H, A, B (the loop's shared arrays) and xsi into ``out_row``."""
    n, m, bs = state.n, state.m, state.x_buf.shape[0]
    o = state_offsets(n, m, bs)
    out_row[: o[-1]] = 0.0
    out_row[o[0] : o[0] + bs * n] = state.x_buf.ravel()
    out_row[o[1] : o[1] + bs * m] = state.y_buf.ravel()
    out_row[o[2] : o[2] + bs * m] = state.eta_buf.ravel()
    out_row[o[3] : o[3] + m] = state.v
    scalars = (
        state.t, state.xsi_norm_avg, state.eps_c, state.eps_a, state.reinforce_factor,
        state.xsi_norm, float(state.pain),
    )  # fmt: skip
    for offset, value in zip(o[4:11], scalars, strict=True):
        out_row[offset] = value


def unpack_state(
    C: Array,
    H: Array,
    A: Array,
    B: Array,
    row: Array,
    n: int,
    m: int,
    config: InvertMotorNStepConfig,
    xi: Array | None = None,
) -> InvertMotorNStepState:
    """A state (copies) from the loop's arrays; xi, not kept in the row, defaults to zeros."""
    bs = config.buffersize
    o = state_offsets(n, m, bs)
    return InvertMotorNStepState(
        C=np.array(C, dtype=float),
        H=np.array(H, dtype=float),
        A=np.array(A, dtype=float),
        B=np.array(B, dtype=float),
        x_buf=row[o[0] : o[0] + bs * n].reshape(bs, n).copy(),
        y_buf=row[o[1] : o[1] + bs * m].reshape(bs, m).copy(),
        eta_buf=row[o[2] : o[2] + bs * m].reshape(bs, m).copy(),
        t=int(row[o[4]]),
        xsi_norm_avg=float(row[o[5]]),
        eps_c=float(row[o[6]]),
        eps_a=float(row[o[7]]),
        reinforce_factor=float(row[o[8]]),
        xsi=np.zeros(n) if xi is None else np.array(xi, dtype=float),
        v=row[o[3] : o[3] + m].copy(),
        xsi_norm=float(row[o[9]]),
        pain=bool(row[o[10]] != 0.0),
    )


def know_nothing(
    C: Array,
    H: Array,
    A: Array,
    B: Array,
    row: Array,
    n: int,
    m: int,
    config: InvertMotorNStepConfig,
) -> None:
    """Reset in place to ``init_state``: C = c_init I, A = I, H = B = 0, empty history."""
    pack_state(init_state(config, n, m), row)
    C[...] = config.c_init * np.eye(m, n)
    A[...] = np.eye(n, m)
    H[...] = 0.0
    B[...] = 0.0


def write_rates(row: Array, n: int, m: int, config: InvertMotorNStepConfig) -> None:
    """Put the config's eps_c, eps_a into the row: a live change, overriding any adaptation."""
    o = state_offsets(n, m, config.buffersize)
    row[o[6]] = config.eps_c
    row[o[7]] = config.eps_a


class InvertMotorNStepController:
    """One robot's InvertMotorNStep as a session drives it outside the compiled loop: start,
    recover from divergence and take live rate changes; the stepping is the C step's."""

    def __init__(
        self,
        arrays: ControllerArrays,
        robot: int,
        config: InvertMotorNStepConfig,
        rng: np.random.Generator,
    ) -> None:
        self.arrays, self.robot, self.config, self.rng = arrays, robot, config, rng

    def know_nothing(self) -> None:
        """The rule's own start (C = c_init I, A = I, empty buffers); it draws no numbers."""
        a, r = self.arrays, self.robot
        a.clear_history(r)
        know_nothing(a.C[r], a.H[r], a.A[r], a.B[r], a.rule_state[r], a.n_sensors,
                     a.n_motors, self.config)  # fmt: skip

    def configure(self, config: InvertMotorNStepConfig) -> None:
        """Take a changed config: new eps_c, eps_a replace the adapted ones (as the source's
        parameter setter does); everything else is read from the config at every step."""
        self.config = config
        write_rates(self.arrays.rule_state[self.robot], self.arrays.n_sensors,
                    self.arrays.n_motors, config)  # fmt: skip

    def recover(self) -> Array:
        """The divergence guard: count it, start again, keep the motors at rest."""
        self.arrays.reinitialisations[self.robot] += 1
        self.know_nothing()
        return np.zeros(self.arrays.n_motors)
