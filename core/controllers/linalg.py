"""Small dense arithmetic for the compiled rules and loop: solves, clips and checks that
allocate nothing."""

from __future__ import annotations

import math

import numba
import numpy as np

# What a compiled rule's step returns: it learnt, or its state went non-finite or singular.
STEP_OK = 0
STEP_DIVERGED = 1


@numba.njit(cache=True, nogil=True)
def cholesky_solve(Q: np.ndarray, b: np.ndarray, factor: np.ndarray, out: np.ndarray) -> bool:
    """Solve Q out = b for symmetric positive definite Q; False if Q is not (numerically) SPD."""
    n = Q.shape[0]
    for j in range(n):
        total = Q[j, j]
        for k in range(j):
            total -= factor[j, k] * factor[j, k]
        if not total > 0.0:  # also catches NaN
            return False
        diagonal = math.sqrt(total)
        factor[j, j] = diagonal
        for i in range(j + 1, n):
            total = Q[i, j]
            for k in range(j):
                total -= factor[i, k] * factor[j, k]
            factor[i, j] = total / diagonal
    for i in range(n):  # forward: F w = b
        total = b[i]
        for k in range(i):
            total -= factor[i, k] * out[k]
        out[i] = total / factor[i, i]
    for i in range(n - 1, -1, -1):  # backward: F^T out = w
        total = out[i]
        for k in range(i + 1, n):
            total -= factor[k, i] * out[k]
        out[i] = total / factor[i, i]
    return True


@numba.njit(cache=True, nogil=True, inline="always")
def clip(value: float, bound: float) -> float:
    """``value`` bounded to +-``bound`` (an infinite bound leaves it as it is)."""
    return min(max(value, -bound), bound)


@numba.njit(cache=True, nogil=True)
def all_finite(array: np.ndarray) -> bool:
    """True when no element is NaN or infinite."""
    for value in array.flat:  # noqa: SIM110 - a generator inside numba costs more
        if not math.isfinite(value):
            return False
    return True


@numba.njit(cache=True, nogil=True)
def gram_plus_ridge(M: np.ndarray, ridge: float, out: np.ndarray) -> None:
    """out = M M^T + ridge I for a square M (the regularised sensitivity of either rule)."""
    size = M.shape[0]
    for i in range(size):
        for j in range(i + 1):
            total = 0.0
            for k in range(M.shape[1]):
                total += M[i, k] * M[j, k]
            out[i, j] = total
            out[j, i] = total
        out[i, i] += ridge
