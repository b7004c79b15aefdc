"""The learning rule against a central finite-difference gradient of E."""

import numpy as np
import pytest

from letitroll.core.controllers.homeokinetic import homeokinetic_error, learning_gradients

N_MOTORS = 3
CASES = [(3, 0.0), (3, 1e-3), (3, 1e-2), (6, 1e-3), (6, 1e-2), (9, 1e-3), (9, 1e-2)]


def random_state(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    m = N_MOTORS
    C = rng.normal(0.0, 0.7, (m, n))
    H = rng.normal(0.0, 0.3, m)
    A = rng.normal(0.0, 0.7, (n, m))
    x = rng.normal(0.0, 0.8, n)
    xi = rng.normal(0.0, 0.2, n)
    return C, H, A, x, xi


def finite_difference(f, array: np.ndarray, step: float = 1e-4) -> np.ndarray:
    """Central five-point differences of scalar f with respect to every element of ``array``.

    Fourth order, so a step large enough to keep round-off small (E can be large when
    lambda is small and n > m) still leaves a truncation error far below 1e-5.
    """
    gradient = np.zeros_like(array)
    for index in np.ndindex(array.shape):
        saved = array[index]
        values = []
        for offset in (2, 1, -1, -2):
            array[index] = saved + offset * step
            values.append(f())
        array[index] = saved
        far_up, up, down, far_down = values
        gradient[index] = (-far_up + 8 * up - 8 * down + far_down) / (12 * step)
    return gradient


@pytest.mark.parametrize(("n", "regularization"), CASES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gradients_are_minus_half_the_gradient_of_the_error(n, regularization, seed):
    rng = np.random.default_rng(seed)
    C, H, A, x, xi = random_state(rng, n)

    def error() -> float:
        return homeokinetic_error(C, H, A, x, xi, regularization)

    dC, dH = learning_gradients(C, H, A, x, xi, regularization)
    fd_C = -0.5 * finite_difference(error, C)
    fd_H = -0.5 * finite_difference(error, H)
    assert np.linalg.norm(dC - fd_C) <= 1e-5 * np.linalg.norm(fd_C)
    assert np.linalg.norm(dH - fd_H) <= 1e-5 * np.linalg.norm(fd_H)
    assert dC.shape == (N_MOTORS, n) and dH.shape == (N_MOTORS,)


def test_square_case_reduces_to_the_papers_inverse():
    """lambda = 0 and square L: v = L^-1 xi (Eq. 11), so dC's driving term is zeta v^T."""
    rng = np.random.default_rng(5)
    C, H, A, x, xi = random_state(rng, 3)
    y = np.tanh(C @ x + H)
    slope = 1 - y**2
    L = A @ np.diag(slope) @ C
    v = np.linalg.solve(L, xi)
    mu = A.T @ np.linalg.solve(L @ L.T, xi)
    zeta = slope * mu
    rho = C @ v
    expected_dC = np.outer(zeta, v) - 2 * np.outer(zeta * rho * y, x)
    dC, _ = learning_gradients(C, H, A, x, xi, 0.0)
    np.testing.assert_allclose(dC, expected_dC, rtol=1e-8, atol=1e-10)


def test_error_is_positive_and_grows_with_model_error():
    rng = np.random.default_rng(7)
    C, H, A, x, xi = random_state(rng, 6)
    small = homeokinetic_error(C, H, A, x, xi, 1e-3)
    large = homeokinetic_error(C, H, A, x, 2 * xi, 1e-3)
    assert small > 0
    assert large == pytest.approx(4 * small)
