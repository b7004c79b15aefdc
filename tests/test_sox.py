"""Sox: its updates against finite-difference gradients, the C step (sox.c, through
``RuleStepper``) against the numpy reference, and its configuration."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from pydantic import ValidationError

import letitroll.core.controllers.sox as sox
from letitroll.core.controllers.arrays import ControllerArrays
from letitroll.core.loop.closed_loop import rule_parameters
from letitroll.core.loop.native import lib, struct_fields
from tests.rule_step import RuleStepper
from tests.signals import central_gradient, smooth_walk


def fd_grad(f: Callable[[np.ndarray], float], P: np.ndarray) -> np.ndarray:
    """The numerical gradient at this module's step (1e-6)."""
    return central_gradient(f, P, 1e-6)


M = 3
SENSOR_COUNTS = [3, 6]


def random_state(n: int, seed: int) -> tuple[np.ndarray, ...]:
    """C, H, A, S, B near their start, a sensor vector and a model error."""
    rng = np.random.default_rng(seed)
    C = 1.1 * np.eye(M, n) + 0.2 * rng.uniform(-1, 1, (M, n))
    H = 0.1 * rng.uniform(-1, 1, M)
    A = np.eye(n, M) + 0.2 * rng.uniform(-1, 1, (n, M))
    S = 0.05 * np.eye(n) + 0.05 * rng.uniform(-1, 1, (n, n))
    B = 0.1 * rng.uniform(-1, 1, n)
    x = 0.5 * rng.uniform(-1, 1, n)
    xi = 0.2 * rng.uniform(-1, 1, n)
    return C, H, A, S, B, x, xi


@pytest.mark.parametrize("n", SENSOR_COUNTS)
def test_controller_step_is_half_the_negative_gradient_of_the_error(n: int) -> None:
    """With sense 1, (dC, dH) = -1/2 dE/d(C, H) of E = |L^+ xi|^2, xi and x held fixed."""
    C, H, A, S, _, x, xi = random_state(n, n)
    dC, dH, v = sox.controller_directions(C, H, A, S, x, xi, sense=1.0)
    gC = fd_grad(lambda P: sox.sox_error(P, H, A, S, x, xi), C)
    gH = fd_grad(lambda P: sox.sox_error(C, P, A, S, x, xi), H)
    np.testing.assert_allclose(dC, -0.5 * gC, rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(dH, -0.5 * gH, rtol=1e-5, atol=1e-8)
    assert sox.sox_error(C, H, A, S, x, xi) == pytest.approx(float(v @ v))


@pytest.mark.parametrize("n", SENSOR_COUNTS)
def test_model_step_is_half_the_negative_gradient_of_the_squared_error(n: int) -> None:
    """A, S, B move by eps_a * -1/2 d|xi|^2 / d(A, S, B) (no damping, no clip binding)."""
    C, H, A, S, B, x_prev, _ = random_state(n, 10 + n)
    rng = np.random.default_rng(3)
    y_prev, x = 0.5 * rng.uniform(-1, 1, M), 0.5 * rng.uniform(-1, 1, n)
    config = sox.SoxConfig(eps_c=0.0, eps_a=0.01, damping=0.0)

    def half_squared(A_: np.ndarray, S_: np.ndarray, B_: np.ndarray) -> float:
        xi = sox.model_error(A_, S_, B_, x_prev, y_prev, x)
        return 0.5 * float(xi @ xi)

    y_used = np.tanh(C @ x_prev + H)  # Sox learns A with the y of the current C
    gA = fd_grad(lambda P: half_squared(P, S, B), A)
    gS = fd_grad(lambda P: half_squared(A, P, B), S)
    gB = fd_grad(lambda P: half_squared(A, S, P), B)
    before = [M_.copy() for M_ in (A, S, B)]
    sox.step(C, H, A, B, S, C.copy(), x_prev, y_prev, x, config)
    xi = sox.model_error(*before, x_prev, y_prev, x)
    np.testing.assert_allclose(A - before[0], 0.01 * np.outer(xi, y_used), atol=1e-14)
    np.testing.assert_allclose(np.outer(xi, y_prev), -gA, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(S - before[1], -0.01 * gS, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(B - before[2], -0.01 * gB, rtol=1e-5, atol=1e-9)


def test_pseudo_inverse_handles_a_singular_loop() -> None:
    """With S = 0 and more sensors than motors L is singular; the step stays finite."""
    n = 6
    C, H, A, _, B, x, _ = random_state(n, 7)
    S = np.zeros((n, n))
    config = sox.SoxConfig()
    y, _, error = sox.step(C, H, A, B, S, C.copy(), x, np.zeros(M), x * 0.9, config)
    assert np.isfinite(error) and np.isfinite(C).all() and np.isfinite(y).all()


COMPARED = {
    "default": sox.SoxConfig,
    "sphere": sox.SoxConfig.sphere,
    "log_damped": lambda: sox.SoxConfig(logarithmic=True, damping=0.005, sense=2.0),
    "no_sensor_branch": lambda: sox.SoxConfig(extended_model=False, eps_a=0.3),
}


C_SENSOR_COUNTS = [3, 6, 9]  # axis, ir and axis+ir sensors
TOLERANCE = 1e-12  # C against numpy, absolute and relative, where L is well conditioned
# The C step solves with L's LU factors, the reference with np.linalg.pinv (an SVD, whose
# kernels numpy's BLAS picks per CPU): their rounding differs by about eps x cond(L). The
# logarithmic, damped, sense-2 rule drives L towards singular (cond(L) ~ 1e5 at n = 6, ~ 1e8
# at n = 9; under 30 in the other cases), where E differed by up to 7e-12 (n = 6) and 4e-9
# (n = 9) relative: 0.3 eps x cond(L). So the tolerance is ROUNDING eps x the worst cond(L)
# met so far, and 1e-12 where that is smaller; a fixed one holds on one CPU only.
ROUNDING = 64.0
EPS = np.finfo(np.float64).eps


def started_arrays(n: int, config: sox.SoxConfig) -> ControllerArrays:
    """One robot's arrays at Sox's start, as a session lays them out."""
    arrays = ControllerArrays.zeros(1, n, M, sox.state_size(n, M, config))
    a = arrays
    sox.know_nothing(a.C[0], a.H[0], a.A[0], a.B[0], a.rule_state[0], config)
    return arrays


@pytest.mark.parametrize("n", C_SENSOR_COUNTS)
@pytest.mark.parametrize("preset", sorted(COMPARED))
def test_c_step_matches_numpy_reference(n: int, preset: str) -> None:
    """500 steps: outputs, model errors, E and the whole state agree to 1e-12 (looser only
    where L is ill-conditioned, which the test checks)."""
    config = COMPARED[preset]()
    tolerance = TOLERANCE

    def assert_close(mine: np.ndarray | float, theirs: np.ndarray | float) -> None:
        np.testing.assert_allclose(mine, theirs, rtol=tolerance, atol=tolerance)

    xs = smooth_walk(np.random.default_rng(50 + n), n, 500)
    arrays = started_arrays(n, config)
    stepper = RuleStepper(config, arrays)
    a = arrays
    ref = [array[0].copy() for array in (a.C, a.H, a.A, a.B)]
    ref_S = sox.sensor_branch(a.rule_state[0], n).copy()
    start_C = a.C[0].copy()
    x_prev: np.ndarray | None = None
    y_prev: np.ndarray | None = None
    worst_condition = 1.0
    for x in xs:
        if x_prev is not None:
            L = sox.loop_jacobian(ref[0], ref[1], ref[2], ref_S, x_prev)[0]
            worst_condition = max(worst_condition, float(np.linalg.cond(L)))
            tolerance = max(TOLERANCE, ROUNDING * EPS * worst_condition)
        y_ref, xi_ref, e_ref = sox.step(*ref, ref_S, start_C, x_prev, y_prev, x, config)
        assert stepper.step(x) == lib.LTR_STEP_OK
        assert_close(stepper.y, y_ref)
        assert_close(a.xi[0], xi_ref)
        assert_close(a.error[0], e_ref)
        for mine, theirs in zip((a.C, a.H, a.A, a.B), ref, strict=True):
            assert_close(mine[0], theirs)
        assert_close(sox.sensor_branch(a.rule_state[0], n), ref_S)
        x_prev, y_prev = x, stepper.y.copy()
    assert not np.allclose(a.C[0], start_C)  # it learnt
    if config.extended_model:
        assert not np.allclose(ref_S, config.s_init * np.eye(n))
    ill_conditioned = preset == "log_damped" and n > 3
    assert (worst_condition > 1e4) == ill_conditioned  # where the comment above says


def test_c_step_reports_a_non_finite_loop() -> None:
    n, config = 3, sox.SoxConfig()
    arrays = started_arrays(n, config)
    arrays.has_prev[0] = 1  # a last step at x = 0, y = 0
    stepper = RuleStepper(config, arrays)
    assert stepper.step(np.array([np.nan, 0.0, 0.0])) == lib.LTR_STEP_DIVERGED


def test_know_nothing_is_the_documented_start() -> None:
    n, config = 6, sox.SoxConfig.sphere()
    C, H, A, B = np.ones((M, n)), np.ones(M), np.ones((n, M)), np.ones(n)
    row = np.ones(sox.state_size(n, M, config))
    sox.know_nothing(C, H, A, B, row, config)
    np.testing.assert_array_equal(C, 1.2 * np.eye(M, n))
    np.testing.assert_array_equal(A, np.eye(n, M))
    np.testing.assert_array_equal(sox.sensor_branch(row, n), 0.05 * np.eye(n))
    assert not H.any() and not B.any()


def test_c_params_take_every_field_from_the_config() -> None:
    config = sox.SoxConfig(eps_c=0.2, eps_a=0.3, sense=1.5, damping=0.001, c_init=0.7,
                           s_init=0.1, extended_model=False, logarithmic=True)  # fmt: skip
    fields = struct_fields("ltrSoxParams")
    assert set(fields) <= set(sox.SoxConfig.model_fields)  # named like the config's fields
    params = rule_parameters(config)
    for name in fields:
        assert getattr(params, name) == float(getattr(config, name)), name
    assert params.extended_model == 0.0 and params.logarithmic == 1.0


@pytest.mark.parametrize(
    "bad",
    [{"eps_c": -0.1}, {"eps_a": 6}, {"sense": 0.1}, {"damping": 0.5}, {"c_init": float("nan")}],
)
def test_out_of_range_rejected(bad: dict) -> None:
    with pytest.raises(ValidationError):
        sox.SoxConfig(**bad)


def test_c_step_takes_the_pseudo_inverse_of_a_singular_loop() -> None:
    """Six sensors, three motors and no sensor branch: L has rank 3, so the C step falls
    back to the pseudo-inverse's limit, which matches np.linalg.pinv to about 1e-6."""
    n, config = 6, sox.SoxConfig(s_init=0.0, extended_model=False)
    C, H, A, S, B, x_prev, _ = random_state(n, 21)
    S[...] = 0.0
    rng = np.random.default_rng(4)
    y_prev, x = 0.5 * rng.uniform(-1, 1, M), 0.5 * rng.uniform(-1, 1, n)
    assert np.linalg.matrix_rank(sox.loop_jacobian(C, H, A, S, x_prev)[0]) == M
    arrays = ControllerArrays.zeros(1, n, M, sox.state_size(n, M, config))
    a = arrays
    a.C[0], a.H[0], a.A[0], a.B[0] = C, H, A, B  # S = 0 in the zero rule state
    a.x_prev[0], a.y_prev[0], a.has_prev[0] = x_prev, y_prev, 1
    _, _, e_ref = sox.step(C, H, A, B, S, C.copy(), x_prev, y_prev, x, config)
    assert RuleStepper(config, arrays).step(x) == lib.LTR_STEP_OK
    assert a.error[0] == pytest.approx(e_ref, rel=1e-6)
    for mine, theirs in zip((a.C, a.H, a.A, a.B), (C, H, A, B), strict=True):
        np.testing.assert_allclose(mine[0], theirs, rtol=0, atol=1e-6)
