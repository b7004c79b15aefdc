"""The homeokinetic learning rule as pure functions of numpy arrays (no state, no I/O).

Controller ``y = tanh(C x + H)`` with C (m x n), H (m); world model ``x' = A y + B`` with
A (n x m). The error ``E = xi^T Q^-1 xi`` with ``Q = L L^T + lambda I`` and the Jacobian
``L = A diag(g') C`` of the sensorimotor loop. See DESIGN.md, "The learning rule, exactly".
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["homeokinetic_error", "learning_gradients"]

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
