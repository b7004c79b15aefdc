"""Small dense linear algebra for the compiled rules: solves that allocate nothing."""

from __future__ import annotations

import math

import numba
import numpy as np

# Status codes every compiled rule's step returns: learning went fine, or a solve failed.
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
