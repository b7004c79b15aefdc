"""InvertMotorNStep, the authors' homeokinetic controller (LpzRobots): the rule as one unit.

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
(laid out by ``row_layout``, the one definition of the row; the C step mirrors it) plus the
C, H, A, B arrays every rule shares; it turns its n standard normal draws into the uniform u_b
as ``erf(draw / sqrt(2))``. The only other difference is the linear solves (Cholesky there,
``np.linalg.solve`` here): one step agrees to rounding, though over a long run with A^T A badly
conditioned the rounding grows (the tests compare step by step). This module steps nothing for
the loop: it sets the row up (``know_nothing``), reads it back (``unpack_state``) and takes
live rate changes (``write_rates``).

Four modules: this one (the rule as one ``RULE``), ``invertmotornstep_config`` (the config
and its presets, what CLI, GUI and snapshots read), ``invertmotornstep_maths`` (the constants
the source hard-codes and the rule as pure numpy functions) and
``invertmotornstep_reference`` (a controller's state, the numpy reference step, the loop's
row layout and the session's controller).
"""

from __future__ import annotations

import numpy as np

from . import invertmotornstep_maths
from .invertmotornstep_config import PRESETS, InvertMotorNStepConfig
from .invertmotornstep_maths import SHIFT_LIMIT, backprop_model_error, model_error, summand_error
from .invertmotornstep_reference import (
    SCALARS,
    InvertMotorNStepController,
    init_state,
    pack_state,
    reference_step,
    state_size,
)
from .rule import Descent, Rule, RuleIO, typical_inputs

__all__ = ["PRESETS", "RULE", "InvertMotorNStepConfig"]


def _pure_descent(eps_c: float, eps_a: float) -> InvertMotorNStepConfig:
    """One summand (steps 1) and nothing clipped, adapted or noisy, B at A's rate: the step
    is then exactly a gradient descent."""
    return InvertMotorNStepConfig(
        steps=1, buffersize=3, eps_c=eps_c, eps_a=eps_a, factor_b=1.0, adapt_rate=0.0,
        noise_b=0.0, clip_c=10.0, clip_h=10.0, clip_a=10.0, clip_b=10.0, eta_clip=10.0,
    )  # fmt: skip


def _descent_inputs(
    rng: np.random.Generator, n: int, m: int, config: InvertMotorNStepConfig
) -> RuleIO:
    """A learning step's inputs: the buffer full, the last step's x and y in it, the model's
    guard far off."""
    io = typical_inputs(rng, n, m, np.zeros(state_size(n, m, config)))
    state, buffersize = init_state(config, n, m), config.buffersize
    state.t, state.reinforce_factor, state.xi_norm_avg = buffersize + 1, 1.0, 1e6
    state.x_buf[:] = 0.5 * rng.uniform(-1, 1, state.x_buf.shape)
    last = (state.t - 1) % buffersize  # the slot of the step before
    state.x_buf[last], state.y_buf[last] = io.x_prev, io.y_prev
    pack_state(state, io.state)
    return io


def _controller_error(io: RuleIO, config: InvertMotorNStepConfig) -> float:
    """The one summand's error, its shift (from this step's model error) held fixed."""
    eta = backprop_model_error(io.A, model_error(io.A, io.B, io.x, io.y_prev), config.eta_clip)
    shift = np.clip(np.tanh(eta), -SHIFT_LIMIT, SHIFT_LIMIT)
    return summand_error(io.C, io.H, io.A, io.x_prev, shift)


def _model_error(io: RuleIO, config: InvertMotorNStepConfig) -> float:
    """|xi|^2, what the world model failed to predict."""
    xi = model_error(io.A, io.B, io.x, io.y_prev)
    return float(xi @ xi)


DESCENTS = (
    Descent("controller", ("C", "H"), lambda: _pure_descent(1.0, 0.0), 1.0, _controller_error,
            _descent_inputs),
    Descent("world model", ("A", "B"), lambda: _pure_descent(0.0, 1.0), 1.0, _model_error,
            _descent_inputs),
)  # fmt: skip

RULE = Rule(
    name="invertmotornstep",
    summary="the authors' LpzRobots controller",
    config=InvertMotorNStepConfig,
    reference=reference_step,
    c_step="ltr_invertmotornstep_step",
    c_params="ltrInvertMotorNStepParams",
    controller=InvertMotorNStepController,
    state_size=state_size,
    draws=lambda n, m: n,  # the model bias's noise (noise_b), uniform from normal draws
    # the running rates live in the state row (``write_rates``); c_init only starts C
    start_only=frozenset({"eps_c", "eps_a", "c_init"}),
    frozen_parameters={"adapt_rate": 0.0, "noise_b": 0.0},
    c_constants="ltr_invertmotornstep_constants",
    constants=vars(invertmotornstep_maths),
    c_enums={f"LTR_IMN_ROW_{name.upper()}": i for i, name in enumerate((*SCALARS, "v"))},
    presets=PRESETS,
    rates=("eps_c", "eps_a"),
    log_fields={"eps_c": "eps_C", "eps_a": "eps_A"},
    descents=DESCENTS,
)
