"""InvertMotorNStep: its updates against finite-difference gradients, the C step against the
numpy step, the state row, the presets and the bounds of the configuration."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError

import letitroll.core.controllers.invertmotornstep as imn
import letitroll.core.controllers.invertmotornstep_maths as imn_maths
import letitroll.core.controllers.invertmotornstep_reference as imn_state
from letitroll.core.controllers.arrays import ControllerArrays
from letitroll.core.loop.closed_loop import rule_parameters
from letitroll.core.loop.native import lib, struct_fields
from tests.rule_step import RuleStepper
from tests.signals import central_gradient, smooth_walk


def fd_grad(f: Callable[[np.ndarray], float], P: np.ndarray) -> np.ndarray:
    """The numerical gradient at this module's step (1e-5)."""
    return central_gradient(f, P, 1e-5)


M = 3
SENSOR_COUNTS = [3, 6]


def assert_close(a: np.ndarray, b: np.ndarray, rtol: float = 1e-6) -> None:
    """Largest difference relative to the larger of the two arrays' largest entries."""
    scale = max(np.max(np.abs(a)), np.max(np.abs(b)), 1e-12)
    assert np.max(np.abs(a - b)) / scale < rtol, (np.max(np.abs(a - b)) / scale, a, b)


def random_params(n: int, seed: int) -> tuple:
    """C, A, H, B near their starting values, a small sensor vector and a small eta."""
    rng = np.random.default_rng(seed)
    C = np.eye(M, n) + 0.2 * rng.uniform(-1, 1, (M, n))
    A = np.eye(n, M) + 0.2 * rng.uniform(-1, 1, (n, M))
    H = 0.1 * rng.uniform(-1, 1, M)
    B = 0.1 * rng.uniform(-1, 1, n)
    x = 0.5 * rng.uniform(-1, 1, n)
    eta = 0.3 * rng.uniform(-1, 1, M)
    return rng, C, A, H, B, x, eta


# --- controller gradients ---------------------------------------------------------------------


@pytest.mark.parametrize("n", SENSOR_COUNTS)
@pytest.mark.parametrize("lam", [imn_maths.R_REGULARIZATION, 0.0])
def test_controller_term_is_gradient_of_the_summand_error(n: int, lam: float) -> None:
    """One summand's pieces are -1/2 dE/dC and -1/2 dE/dH with the shift held fixed."""
    _, C, A, H, _, x, eta = random_params(n, 1 + n)
    term = imn_maths.controller_term(C, H, A, x, eta, np.zeros(M), lam)
    assert np.all(np.abs(term.v) < imn_maths.SHIFT_LIMIT)  # no clip binds: the gradient is exact
    assert np.all(np.abs(C @ x + H) < imn_maths.Z_CLIP)
    gC = fd_grad(lambda P: imn_maths.summand_error(P, H, A, x, term.shift, lam), C)
    gH = fd_grad(lambda P: imn_maths.summand_error(C, P, A, x, term.shift, lam), H)
    assert_close(term.grad_c, -0.5 * gC)
    assert_close(term.grad_h, -0.5 * gH)


@pytest.mark.parametrize("n", SENSOR_COUNTS)
def test_controller_update_sums_the_summands_gradients(n: int) -> None:
    """With two steps the update is the sum of both summands' gradients, each shift fixed."""
    rng, C, A, H, _, _, _ = random_params(n, 10 + n)
    x_hist = 0.5 * rng.uniform(-1, 1, (2, n))
    eta_hist = 0.3 * rng.uniform(-1, 1, (2, M))
    eps = 0.1
    dC, dH, v = imn_maths.controller_update(C, H, A, x_hist, eta_hist, eps, 1.0, False, False)
    first = imn_maths.controller_term(C, H, A, x_hist[0], eta_hist[0], np.zeros(M))
    second = imn_maths.controller_term(C, H, A, x_hist[1], eta_hist[1], first.v)
    np.testing.assert_allclose(second.shift, np.clip(np.tanh(eta_hist[1]) + first.v, -1, 1))
    np.testing.assert_allclose(v, second.v)

    def total(Cp: np.ndarray, Hp: np.ndarray) -> float:
        return imn_maths.summand_error(Cp, Hp, A, x_hist[0], first.shift) + imn_maths.summand_error(
            Cp, Hp, A, x_hist[1], second.shift
        )

    assert_close(dC, -0.5 * eps * fd_grad(lambda P: total(P, H), C))
    assert_close(dH, -0.5 * eps * fd_grad(lambda P: total(C, P), H))


@pytest.mark.parametrize("n", SENSOR_COUNTS)
@pytest.mark.parametrize("root_e,loga_e", [(0, 0), (1, 0), (0, 1), (1, 1), (3, 2)])
def test_controller_update_error_variants(n: int, root_e: int, loga_e: int) -> None:
    """dC = -(eps/2) dU(E)/dC for the plain, log and root error (lambda 0, so E = |v|^2)."""
    _, C, A, H, _, x, eta = random_params(n, 20 + n)
    eps = 0.1
    loga, root = (loga_e & 1) != 0, (root_e & 1) != 0
    dC, dH, v = imn_maths.controller_update(C, H, A, x[None], eta[None], eps, 1.0, loga, root, 0.0)
    shift = np.clip(np.tanh(eta), -1, 1)
    E0 = imn_maths.summand_error(C, H, A, x, shift, 0.0)
    assert abs(E0 - float(v @ v)) < 1e-10 * max(E0, 1.0)

    def U(Cp: np.ndarray, Hp: np.ndarray) -> float:
        return imn_maths.scaled_error(imn_maths.summand_error(Cp, Hp, A, x, shift, 0.0), loga, root)

    assert_close(dC, -0.5 * eps * fd_grad(lambda P: U(P, H), C))
    assert_close(dH, -0.5 * eps * fd_grad(lambda P: U(C, P), H))


def test_reinforce_factor_zero_voids_the_update() -> None:
    """The constructor's reinforce factor 0 makes the first controller update zero."""
    _, C, A, H, _, x, eta = random_params(3, 5)
    dC, dH, _ = imn_maths.controller_update(C, H, A, x[None], eta[None], 0.1, 0.0, False, False)
    assert not dC.any() and not dH.any()


# --- g', eta ------------------------------------------------------------------------------------


def test_g2_over_g1_is_log_derivative_of_g_prime() -> None:
    """g''/g' is d/dz ln g'(z + shift) inside the clip range."""
    z = np.linspace(-2.5, 2.5, 11)
    shift = np.full_like(z, 0.3)
    h = 1e-6
    numeric = (
        np.log(imn_maths.g_prime_clipped(z + h, shift))
        - np.log(imn_maths.g_prime_clipped(z - h, shift))
    ) / (2 * h)
    np.testing.assert_allclose(
        imn_maths.g2_over_g1_clipped(z, shift), numeric, rtol=1e-6, atol=1e-9
    )


@pytest.mark.parametrize("n", SENSOR_COUNTS)
def test_eta_minimises_model_reconstruction_error(n: int) -> None:
    """Unclipped eta is the least-squares solution: d/d eta |A eta - xi|^2 = 0."""
    rng, _, A, _, _, _, _ = random_params(n, 30 + n)
    xi = 0.05 * rng.uniform(-1, 1, n)
    eta = imn_maths.backprop_model_error(A, xi, eta_clip=10.0)
    gradient = fd_grad(lambda e: float(np.sum((A @ e - xi) ** 2)), eta)
    assert np.max(np.abs(gradient)) < 1e-8
    if n == M:
        np.testing.assert_allclose(A @ eta, xi, atol=1e-12)
    assert np.max(np.abs(imn_maths.backprop_model_error(A, 100 * xi, eta_clip=0.5))) <= 0.5


# --- model gradients ----------------------------------------------------------------------------


@pytest.mark.parametrize("n", SENSOR_COUNTS)
@pytest.mark.parametrize("root_e,loga_e", [(0, 0), (2, 0), (0, 2), (3, 2), (1, 1)])
def test_model_update_is_gradient(n: int, root_e: int, loga_e: int) -> None:
    """dA = -(eps_a/2) dU(|xi|^2)/dA, dB = -(eps_a factor_b/2) dU/dB; the noise just adds."""
    rng, _, A, _, B, _, _ = random_params(n, 40 + n)
    y = 0.7 * rng.uniform(-1, 1, M)
    x_now = A @ y + B + 0.05 * rng.uniform(-1, 1, n)
    xi = imn_maths.model_error(A, B, x_now, y)
    eps_a, factor_b = 0.05, 0.2
    loga, root = (loga_e & 2) != 0, (root_e & 2) != 0
    dA, dB = imn_maths.model_update(xi, y, eps_a, factor_b, np.zeros(n), loga, root)

    def U(Ap: np.ndarray, Bp: np.ndarray) -> float:
        e = imn_maths.model_error(Ap, Bp, x_now, y)
        return imn_maths.scaled_error(float(e @ e), loga, root)

    assert_close(dA, -0.5 * eps_a * fd_grad(lambda P: U(P, B), A))
    assert_close(dB, -0.5 * eps_a * factor_b * fd_grad(lambda P: U(A, P), B))
    _, dB_noisy = imn_maths.model_update(xi, y, eps_a, factor_b, np.full(n, 1e-3), loga, root)
    np.testing.assert_allclose(dB_noisy - dB, 1e-3)


# --- rate adaptation ----------------------------------------------------------------------------


def test_rate_adaptation_rules() -> None:
    """eps_c: x(1 + r) below the nominal size, x(1 - 10 r) above, cap 5; eps_a: a dead band."""
    r, nominal = 0.001, 0.005
    C, none, big = np.eye(3), np.zeros((3, 3)), np.ones((3, 3))
    assert imn_maths.adapt_eps_c(0.1, C, none, np.zeros(3), r, nominal) == pytest.approx(0.1001)
    assert imn_maths.adapt_eps_c(0.1, C, big, np.zeros(3), r, nominal) == pytest.approx(0.099)
    assert imn_maths.adapt_eps_c(4.999, C, none, np.zeros(3), r, nominal) == 5.0
    A, norm = np.eye(3), 1.0 / 3.0
    assert imn_maths.adapt_eps_a(0.1, A, np.full((3, 3), norm / 5000), r) == pytest.approx(0.1001)
    assert imn_maths.adapt_eps_a(0.1, A, np.full((3, 3), norm / 500), r) == 0.1
    assert imn_maths.adapt_eps_a(0.1, A, np.full((3, 3), norm / 100), r) == pytest.approx(0.0995)


# --- the numpy step -----------------------------------------------------------------------------


def run(
    config: imn.InvertMotorNStepConfig, n: int, T: int, seed: int
) -> tuple[np.ndarray, imn_state.InvertMotorNStepState]:
    """Drive the step with a toy linear world x_{t+1} = W y_t + noise; outputs and state."""
    state = imn_state.init_state(config, n, M)
    rng = np.random.default_rng(seed)
    W = 0.8 * np.eye(n, M) + 0.1 * rng.uniform(-1, 1, (n, M))
    y = np.zeros(M)
    ys = []
    for _ in range(T):
        x = W @ y + 0.05 * rng.uniform(-1, 1, n)
        y = imn_state.step(state, config, x, rng.uniform(-1, 1, n))
        ys.append(y)
    return np.array(ys), state


@pytest.mark.parametrize("n", SENSOR_COUNTS)
@pytest.mark.parametrize("preset", sorted(imn.PRESETS))
def test_step_deterministic_and_finite(n: int, preset: str) -> None:
    """The same inputs give bit-identical outputs and state; everything stays finite."""
    config = imn.PRESETS[preset]()
    ys1, s1 = run(config, n, 300, seed=7)
    ys2, s2 = run(config, n, 300, seed=7)
    np.testing.assert_array_equal(ys1, ys2)
    for name in ("C", "H", "A", "B", "x_buf", "y_buf", "eta_buf"):
        np.testing.assert_array_equal(getattr(s1, name), getattr(s2, name))
    assert s1.eps_c == s2.eps_c and s1.eps_a == s2.eps_a and s1.t == s2.t == 300
    assert np.all(np.isfinite(ys1)) and np.all(np.isfinite(s1.C)) and np.all(np.isfinite(s1.A))


def test_no_learning_before_buffer_full_and_first_update_zero() -> None:
    """The first buffersize + 1 calls change nothing; the next leaves C, H alone but not A."""
    config = imn.InvertMotorNStepConfig(buffersize=10, noise_b=0.0)
    state = imn_state.init_state(config, 3, M)
    C0, A0 = state.C.copy(), state.A.copy()
    rng = np.random.default_rng(0)
    for _ in range(11):  # t = 0 .. 10
        imn_state.step(state, config, rng.uniform(-1, 1, 3), np.zeros(3))
    np.testing.assert_array_equal(state.C, C0)
    np.testing.assert_array_equal(state.A, A0)
    imn_state.step(state, config, rng.uniform(-1, 1, 3), np.zeros(3))  # t = 11 learns
    np.testing.assert_array_equal(state.C, C0)  # reinforce factor 0
    assert not np.array_equal(state.A, A0)
    assert state.reinforce_factor == 1.0
    imn_state.step(state, config, rng.uniform(-1, 1, 3), np.zeros(3))
    assert not np.array_equal(state.C, C0)


def test_step_matches_manual_update() -> None:
    """One learning step: output with the old C, then C and H, then A and B, as documented."""
    config = imn.InvertMotorNStepConfig(buffersize=5, noise_b=0.001)
    n, bs = 6, 5
    state = imn_state.init_state(config, n, M)
    rng = np.random.default_rng(3)
    for _ in range(8):
        imn_state.step(state, config, 0.2 * rng.uniform(-1, 1, n), rng.uniform(-1, 1, n))
    before = state.copy()
    x, u_b = 0.2 * rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    y = imn_state.step(state, config, x, u_b)
    t = before.t
    np.testing.assert_allclose(y, np.tanh(before.C @ x + before.H))
    y_prev = before.y_buf[(t - 1) % bs]
    xi = x - before.A @ y_prev - before.B
    eta = np.clip(np.linalg.solve(before.A.T @ before.A, before.A.T @ xi), -0.5, 0.5)
    np.testing.assert_allclose(state.eta_buf[(t - 1) % bs], eta)
    dC, dH, _ = imn_maths.controller_update(
        before.C, before.H, before.A, before.x_buf[[(t - 1) % bs]], eta[None], before.eps_c,
        1.0, False, False,
    )  # fmt: skip
    np.testing.assert_allclose(state.C, before.C + np.clip(dC, -0.01, 0.01))
    np.testing.assert_allclose(state.H, before.H + np.clip(dH, -0.1, 0.1))
    avg = 0.999 * before.xi_norm_avg + 0.001 * float(xi @ xi)
    assert state.xi_norm_avg == pytest.approx(avg)
    assert float(xi @ xi) <= 5 * avg  # the model learns in this step
    dA, dB = imn_maths.model_update(xi, y_prev, before.eps_a, 0.2, 0.001 * u_b, False, False)
    np.testing.assert_allclose(state.A, before.A + np.clip(dA, -0.01, 0.01))
    np.testing.assert_allclose(state.B, before.B + np.clip(dB, -0.01, 0.01))


def test_model_guard_skips_learning() -> None:
    """A step whose |xi|^2 exceeds 5x its running mean leaves A and B alone."""
    config = imn.InvertMotorNStepConfig(buffersize=5)
    state = imn_state.init_state(config, 3, M)
    for _ in range(7):
        imn_state.step(state, config, np.zeros(3), np.zeros(3))
    A0, B0 = state.A.copy(), state.B.copy()
    imn_state.step(state, config, np.full(3, 5.0), np.zeros(3))  # |xi|^2 = 75 >> 5 * ~0.2
    assert state.pain
    np.testing.assert_array_equal(state.A, A0)
    np.testing.assert_array_equal(state.B, B0)


# --- the loop's view: row, parameters, C step ---------------------------------------------------


def kernel_arrays(
    n: int, config: imn.InvertMotorNStepConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """C, H, A, B and one state row, reset by ``know_nothing``."""
    C, H, A, B = np.full((M, n), 9.0), np.full(M, 9.0), np.full((n, M), 9.0), np.full(n, 9.0)
    row = np.full(imn_state.state_size(n, M, config), 9.0)
    imn_state.know_nothing(C, H, A, B, row, config)
    return C, H, A, B, row


@pytest.mark.parametrize("n", SENSOR_COUNTS)
def test_the_row_layout_tiles_the_row(n: int) -> None:
    """The fields lie side by side without gaps or overlaps, the scalars first, each as long
    as its shape, and fill state_size exactly."""
    bs = 7
    layout = imn_state.row_layout(n, M, bs)
    spans = [(part.start, part.stop) for part, _ in layout.values()]
    assert spans[0][0] == 0
    assert all(a[1] == b[0] for a, b in itertools.pairwise(spans))
    assert [name for name, (_, shape) in layout.items() if not shape] == list(imn_state.SCALARS)
    for part, shape in layout.values():
        assert part.stop - part.start == math.prod(shape)
    assert layout["x_buf"][1] == (bs, n) and layout["eta_buf"][1] == (bs, M)
    config = imn.InvertMotorNStepConfig(buffersize=bs)
    assert spans[-1][1] == imn_state.state_size(n, M, config)


@pytest.mark.parametrize("n", SENSOR_COUNTS)
def test_know_nothing_gives_the_documented_state(n: int) -> None:
    """C = c_init I, A = I, H = B = 0, empty buffers, t = 0, avg 0.2, rates from the config."""
    config = imn.InvertMotorNStepConfig(c_init=0.7, eps_c=0.03, eps_a=0.02)
    C, H, A, B, row = kernel_arrays(n, config)
    np.testing.assert_array_equal(C, 0.7 * np.eye(M, n))
    np.testing.assert_array_equal(A, np.eye(n, M))
    assert not H.any() and not B.any()
    state = imn_state.unpack_state(C, H, A, B, row, n, M, config)
    assert not state.x_buf.any() and not state.y_buf.any() and not state.eta_buf.any()
    assert not state.v.any()
    assert state.t == 0 and state.xi_norm_avg == 0.2 and state.reinforce_factor == 0.0
    assert state.eps_c == 0.03 and state.eps_a == 0.02
    assert state.xi_norm == 0.0 and not state.pain


def test_pack_unpack_round_trip() -> None:
    """A state after some learning survives pack_state then unpack_state unchanged."""
    config = imn.InvertMotorNStepConfig.set_a()
    n = 6
    _, state = run(config, n, 120, seed=4)
    state.pain = True  # make every scalar differ from its initial value
    row = np.zeros(imn_state.state_size(n, M, config))
    imn_state.pack_state(state, row)
    back = imn_state.unpack_state(state.C, state.H, state.A, state.B, row, n, M, config, state.xi)
    for name, value in vars(state).items():
        np.testing.assert_array_equal(getattr(back, name), value, err_msg=name)
        assert type(getattr(back, name)) is type(value), name


def test_c_params_carry_every_field() -> None:
    """Each field of the C struct holds its config field's value; the config fields it leaves
    out are the ones the step does not read (the running rates live in the row; frozen acts
    through the values, tests/test_frozen.py)."""
    config = imn.InvertMotorNStepConfig(
        steps=3, eps_c=0.2, eps_a=0.3, factor_b=0.4, adapt_rate=0.002, nom_update=0.006,
        root_e=1, loga_e=2, relative_e=True, noise_b=0.01, buffersize=20, c_init=0.5,
        clip_c=0.02, clip_h=0.2, clip_a=0.03, clip_b=0.04, eta_clip=0.6,
    )  # fmt: skip
    params = rule_parameters(config)
    fields = struct_fields("ltrInvertMotorNStepParams")
    config_fields = set(type(config).model_fields) - {"rule"}
    assert set(fields) <= config_fields and len(set(fields)) == len(fields)
    assert config_fields - set(fields) == {"eps_c", "eps_a", "c_init", "frozen"}
    for name in fields:
        assert getattr(params, name) == float(getattr(config, name)), name


COMPARED = {
    "set_a": imn.InvertMotorNStepConfig.set_a,
    "set_b": imn.InvertMotorNStepConfig.set_b,
    "log_relative": lambda: imn.InvertMotorNStepConfig(
        steps=3, loga_e=3, relative_e=True, adapt_rate=0.002, buffersize=20
    ),
}


C_SENSOR_COUNTS = [3, 6, 9]  # every sensor kind: axis, ir, axis+ir


def c_stepper(n: int, config: imn.InvertMotorNStepConfig) -> tuple[RuleStepper, ControllerArrays]:
    """The C step on one robot's arrays, started by the controller's own ``know_nothing``."""
    arrays = ControllerArrays.zeros(1, n, M, imn_state.state_size(n, M, config))
    arrays.C[0], arrays.A[0], arrays.rule_state[0] = 9.0, 9.0, 9.0  # know_nothing must reset
    imn_state.InvertMotorNStepController(arrays, 0, config, np.random.default_rng(0)).know_nothing()
    return RuleStepper(config, arrays), arrays


def assert_c_matches_reference(
    stepper: RuleStepper,
    arrays: ControllerArrays,
    y_ref: np.ndarray,
    state: imn_state.InvertMotorNStepState,
) -> None:
    """y, xi, E, the row and C, H, A, B of the C step agree with the reference's to 1e-12."""
    close = {"rtol": 1e-12, "atol": 1e-12}
    row = np.empty_like(arrays.rule_state[0])
    imn_state.pack_state(state, row)
    np.testing.assert_allclose(stepper.y, y_ref, **close)
    np.testing.assert_allclose(arrays.xi[0], state.xi, **close)
    np.testing.assert_allclose(arrays.error[0], state.E, **close)
    np.testing.assert_allclose(arrays.rule_state[0], row, **close)
    for name in ("C", "H", "A", "B"):
        np.testing.assert_allclose(
            getattr(arrays, name)[0], getattr(state, name), **close, err_msg=name
        )


def compared_run(n: int, preset: str) -> tuple[Any, np.ndarray, np.ndarray, Any, Any, Any]:
    """What both comparisons start from: the preset's config, 500 steps of a smooth sensor
    signal with their normal draws, the reference's fresh state, a C stepper and its arrays."""
    config = COMPARED[preset]()
    rng = np.random.default_rng(100 + n)
    xs, draws = smooth_walk(rng, n, 500), rng.standard_normal((500, n))
    stepper, arrays = c_stepper(n, config)
    return config, xs, draws, imn_state.init_state(config, n, M), stepper, arrays


@pytest.mark.parametrize("n", C_SENSOR_COUNTS)
@pytest.mark.parametrize("preset", sorted(COMPARED))
def test_c_step_matches_numpy_step(n: int, preset: str) -> None:
    """500 steps along the reference's path, most of them learning, each step taken by both
    from the reference's state: y, xi, E and the whole state agree to 1e-12.

    Each step starts from the reference's state because the two solve differently (Cholesky
    in C, LU in numpy): left to themselves, rounding grows with the conditioning of A^T A
    (to 4e-6 by step 500 at n = 9, set_b), which says nothing about the arithmetic.
    """
    config, xs, draws, state, stepper, arrays = compared_run(n, preset)
    T = len(xs)
    eps_c = []
    for t in range(T):
        for name in ("C", "H", "A", "B"):
            getattr(arrays, name)[0] = getattr(state, name)
        imn_state.pack_state(state, arrays.rule_state[0])
        y_ref = imn_state.step(state, config, xs[t], imn_state.uniform_from_normal(draws[t]))
        assert stepper.step(xs[t], draws[t]) == lib.LTR_STEP_OK
        assert_c_matches_reference(stepper, arrays, y_ref, state)
        eps_c.append(state.eps_c)
    assert state.t == T and not np.array_equal(state.C, 1.0 * np.eye(M, n))
    if config.adapt_rate > 0:  # the adaptation ran
        assert len(set(eps_c)) > T - config.buffersize - 10


@pytest.mark.parametrize("n", SENSOR_COUNTS)
@pytest.mark.parametrize("preset", sorted(COMPARED))
def test_c_step_keeps_pace_with_numpy_step(n: int, preset: str) -> None:
    """The C step left to its own state for 500 steps stays within 1e-10 of the reference:
    everything it carries from step to step is in its arrays and row."""
    config, xs, draws, state, stepper, arrays = compared_run(n, preset)
    T = len(xs)
    row = np.empty_like(arrays.rule_state[0])
    close = {"rtol": 0, "atol": 1e-10}
    for t in range(T):
        y_ref = imn_state.step(state, config, xs[t], imn_state.uniform_from_normal(draws[t]))
        assert stepper.step(xs[t], draws[t]) == lib.LTR_STEP_OK
        np.testing.assert_allclose(stepper.y, y_ref, **close)
        np.testing.assert_allclose(arrays.xi[0], state.xi, **close)
        assert abs(arrays.error[0] - state.E) <= 1e-10
    imn_state.pack_state(state, row)
    np.testing.assert_allclose(arrays.rule_state[0], row, **close)
    for name in ("C", "H", "A", "B"):
        np.testing.assert_allclose(getattr(arrays, name)[0], getattr(state, name), **close)


def test_c_step_reports_divergence() -> None:
    """A singular model (A^T A not positive definite) or a non-finite input is diverged."""
    config = imn.InvertMotorNStepConfig(buffersize=5)
    n = 3
    stepper, arrays = c_stepper(n, config)
    x, draws = np.full(n, 0.1), np.zeros(n)
    for _ in range(6):
        assert stepper.step(x, draws) == lib.LTR_STEP_OK
    assert not arrays.xi.any()  # no learning yet
    arrays.A[0] = 0.0
    assert stepper.step(x, draws) == lib.LTR_STEP_DIVERGED
    assert math.isnan(arrays.error[0])
    stepper, arrays = c_stepper(n, config)
    assert stepper.step(np.array([np.nan, 0.0, 0.0]), draws) == lib.LTR_STEP_DIVERGED


# --- configuration ------------------------------------------------------------------------------


def test_presets_validate() -> None:
    """Set A and set B build, carry the documented values and survive a dump and reload."""
    a, b = imn.PRESETS["set_a"](), imn.PRESETS["set_b"]()
    assert (a.steps, a.eps_c, a.adapt_rate, a.nom_update, a.eps_a, a.root_e, a.loga_e) == (
        2, 0.01, 0.001, 0.005, 0.005, 3, 2,
    )  # fmt: skip
    assert b == imn.InvertMotorNStepConfig()
    assert (b.steps, b.eps_c, b.eps_a, b.root_e, b.loga_e, b.adapt_rate) == (1, 0.1, 0.1, 0, 0, 0)
    assert (b.buffersize, b.factor_b, b.noise_b, b.c_init, b.nom_update) == (
        50, 0.2, 0.001, 1.0, 0.005,
    )  # fmt: skip
    assert (b.clip_c, b.clip_h, b.clip_a, b.clip_b, b.eta_clip) == (0.01, 0.1, 0.01, 0.01, 0.5)
    for config in (a, b):
        assert config.rule == "invertmotornstep"
        assert imn.InvertMotorNStepConfig.model_validate(config.model_dump()) == config


def test_live_assignment_is_validated() -> None:
    """The lab assigns eps_c live: good values stick and reach the row, bad ones raise."""
    config = imn.InvertMotorNStepConfig()
    C, H, A, B, row = kernel_arrays(3, config)
    config.eps_c = 0.5
    assert config.eps_c == 0.5
    imn_state.write_rates(row, 3, M, config)
    assert imn_state.unpack_state(C, H, A, B, row, 3, M, config).eps_c == 0.5
    with pytest.raises(ValidationError):
        config.eps_c = -1.0
    config.steps = 4
    with pytest.raises(ValidationError):
        config.buffersize = 4  # steps must stay below buffersize
    assert config.buffersize == 50


@pytest.mark.parametrize(
    "bad",
    [
        {"eps_c": -0.1},
        {"eps_c": 6.0},
        {"eps_a": 3.0},
        {"steps": 0},
        {"steps": 11},
        {"root_e": 4},
        {"loga_e": -1},
        {"adapt_rate": 0.2},
        {"buffersize": 2},
        {"steps": 5, "buffersize": 5},
        {"clip_c": 0.0},
        {"noise_b": -1e-3},
        {"rule": "homeokinesis"},
        {"s4avg": 2},
        {"not_a_field": 1},
    ],
)
def test_out_of_range_rejected(bad: dict) -> None:
    """Out-of-range values, a wrong rule and unknown fields raise ValidationError."""
    with pytest.raises(ValidationError):
        imn.InvertMotorNStepConfig(**bad)
