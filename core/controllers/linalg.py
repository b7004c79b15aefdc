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


@numba.njit(cache=True, nogil=True)
def lu_factor(M: np.ndarray, lu: np.ndarray, pivots: np.ndarray, tolerance: float) -> bool:
    """LU with partial pivoting of square M into ``lu`` and ``pivots`` (row indices, stored
    as floats so they fit a float scratch row); False when a pivot is below ``tolerance``
    times M's largest entry (singular for our purposes)."""
    size = M.shape[0]
    scale = 0.0
    for i in range(size):
        for j in range(size):
            lu[i, j] = M[i, j]
            scale = max(scale, abs(M[i, j]))
    if not scale > 0.0:  # also catches NaN
        return False
    for k in range(size):
        best, best_row = abs(lu[k, k]), k
        for i in range(k + 1, size):
            if abs(lu[i, k]) > best:
                best, best_row = abs(lu[i, k]), i
        if not best > tolerance * scale:
            return False
        pivots[k] = best_row
        if best_row != k:
            for j in range(size):
                lu[k, j], lu[best_row, j] = lu[best_row, j], lu[k, j]
        for i in range(k + 1, size):
            lu[i, k] /= lu[k, k]
            for j in range(k + 1, size):
                lu[i, j] -= lu[i, k] * lu[k, j]
    return True


@numba.njit(cache=True, nogil=True)
def lu_solve(lu: np.ndarray, pivots: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """Solve M out = b from ``lu_factor``'s factors."""
    size = lu.shape[0]
    for i in range(size):
        out[i] = b[i]
    for k in range(size):  # the row swaps, in order
        p = int(pivots[k])
        if p != k:
            out[k], out[p] = out[p], out[k]
    for i in range(size):  # L w = P b (unit diagonal)
        for k in range(i):
            out[i] -= lu[i, k] * out[k]
    for i in range(size - 1, -1, -1):  # U out = w
        for k in range(i + 1, size):
            out[i] -= lu[i, k] * out[k]
        out[i] /= lu[i, i]


@numba.njit(cache=True, nogil=True)
def lu_solve_transposed(lu: np.ndarray, pivots: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """Solve M^T out = b from ``lu_factor``'s factors (M = P^T L U, so M^T = U^T L^T P)."""
    size = lu.shape[0]
    for i in range(size):
        out[i] = b[i]
    for i in range(size):  # U^T w = b
        for k in range(i):
            out[i] -= lu[k, i] * out[k]
        out[i] /= lu[i, i]
    for i in range(size - 1, -1, -1):  # L^T u = w (unit diagonal)
        for k in range(i + 1, size):
            out[i] -= lu[k, i] * out[k]
    for k in range(size - 1, -1, -1):  # out = P^T u: undo the swaps in reverse
        p = int(pivots[k])
        if p != k:
            out[k], out[p] = out[p], out[k]
