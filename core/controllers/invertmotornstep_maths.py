"""InvertMotorNStep's maths: the constants its source hard-codes and the rule as pure numpy
functions of arrays (no state). The order of one step is in ``invertmotornstep``'s docstring;
``invertmotornstep_reference.step`` strings these together.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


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
XI_AVG_RATE = 0.001  # rate of the running mean of |xi|^2
XI_AVG_INIT = 0.2  # that running mean at 'know nothing'
XI_GUARD_FACTOR = 5.0  # no model learning while |xi|^2 > this * running mean
ROOT_E_SCALE = 0.1  # root error factor ROOT_E_SCALE / sqrt(E + ERROR_OFFSET)
LOGA_E_SCALE = 0.01  # log error factor LOGA_E_SCALE / (E + ERROR_OFFSET)
ERROR_OFFSET = 1e-6  # keeps the log and root factors finite at E = 0
RELATIVE_E_OFFSET = 0.1  # relative_e divides eta by |y| + this
INITIAL_REINFORCE_FACTOR = 0.0  # the constructor's value: the first controller update is void


def controller_output(C: Array, H: Array, x: Array) -> Array:
    """Motor values y = tanh(C x + H)."""
    return np.tanh(C @ x + H)


def model_error(A: Array, B: Array, x_now: Array, y_prev: Array) -> Array:
    """Prediction error xi = x_t - (A y_{t-1} + B) of the forward model."""
    return x_now - (A @ y_prev + B)


def backprop_model_error(A: Array, xi: Array, eta_clip: float) -> Array:
    """Motor-space error eta = clip((A^T A)^-1 A^T xi): least squares, no regulariser."""
    eta: Array = np.asarray(np.linalg.solve(A.T @ A, A.T @ xi), dtype=np.float64)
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


def summand_error(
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
    xi: Array,
    y_prev: Array,
    eps_a: float,
    factor_b: float,
    b_noise: Array,
    loga: bool,
    root: bool,
) -> tuple[Array, Array]:
    """Unclipped delta rule dA = eps_a f xi y^T, dB = eps_a factor_b f xi + b_noise."""
    factor = error_factor(float(xi @ xi), loga, root)
    dA = (eps_a * factor) * np.outer(xi, y_prev)
    dB = (eps_a * factor_b * factor) * xi + b_noise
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
