"""What several rule tests need alike: a smooth sensor signal and a numerical gradient."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def smooth_walk(rng: np.random.Generator, n: int, T: int) -> np.ndarray:
    """Sensor values (T, n) from a smooth random walk (integrated AR(1) velocity), bounded by
    tanh: what a rolling sphere's sensors look like to a rule."""
    position, velocity = np.zeros(n), np.zeros(n)
    xs = np.empty((T, n))
    for t in range(T):
        velocity = 0.9 * velocity + 0.3 * rng.standard_normal(n)
        position = position + 0.1 * velocity
        xs[t] = np.tanh(position)
    return xs


def central_gradient(f: Callable[[np.ndarray], float], P: np.ndarray, h: float) -> np.ndarray:
    """Central finite-difference gradient of scalar f with respect to every element of P."""
    G = np.zeros_like(P)
    for index in np.ndindex(P.shape):
        up, down = P.copy(), P.copy()
        up[index] += h
        down[index] -= h
        G[index] = (f(up) - f(down)) / (2 * h)
    return G
