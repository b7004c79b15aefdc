"""The controller class, its C twin, and the divergence guard."""

import numpy as np
import pytest

from letitroll.core.config import SessionConfig
from letitroll.core.controllers.arrays import ControllerArrays
from letitroll.core.controllers.homeokinetic import HomeokineticConfig as ControllerConfig
from letitroll.core.controllers.homeokinetic import HomeokineticController
from letitroll.core.loop import servo
from letitroll.core.loop.closed_loop import rule_parameters
from letitroll.core.loop.native import lib, struct_fields
from letitroll.core.session.session import Session
from tests.rule_step import RuleStepper


def make_controller(n: int, config: ControllerConfig, seed: int = 0) -> HomeokineticController:
    arrays = ControllerArrays.zeros(1, n, 3)
    controller = HomeokineticController(arrays, 0, config, np.random.default_rng(seed))
    controller.know_nothing()
    return controller


def test_know_nothing_start_is_small_and_random():
    controller = make_controller(3, ControllerConfig(init_scale=0.01))
    assert 0 < np.abs(controller.C).max() < 0.05
    assert 0 < np.abs(controller.A).max() < 0.05
    assert not controller.H.any() and not controller.B.any()
    assert np.abs(controller.response_eigenvalues()).max() < 0.01


EPS = np.finfo(np.float64).eps
# How far the C step and the numpy reference may part, in units of eps x cond(Q). Both solve
# Q eta = xi (Cholesky in C, LU in numpy's LAPACK, whose kernels its BLAS picks per CPU), so
# each step's results differ by about eps x cond(Q), Q = L L^T + lambda I; with n > m sensors
# Q has n - m eigenvalues lambda = 1e-3 and cond(Q) reaches 2e4 here (n = 9). E = xi^T Q^-1 xi
# and the C, H updates carry that difference, and 500 steps do not amplify it: measured, E
# within 0.4 and C, H, A, B within 0.5 eps x the worst cond(Q) met so far (relative to their
# largest element or 1, the scale of x and y), whichever way the reference solves. A fixed
# 1e-12 held on one CPU and failed on another (E 19.138464838761806 against ...788394).
ROUNDING = 64.0


def permuted_solve(Q: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.linalg.solve of the same system in reversed order: the same maths, rounded another
    way, as another CPU's LAPACK kernels would."""
    order = np.arange(len(b))[::-1]
    return SOLVE(Q[np.ix_(order, order)], b[order])[np.argsort(order)]


SOLVE = np.linalg.solve


def sensitivity_condition(controller: HomeokineticController) -> float:
    """cond(Q) of the step the controller takes next (1 before its first learning step)."""
    from letitroll.core.controllers.homeokinetic import _loop_jacobian, _sensitivity

    arrays = controller.arrays
    if not arrays.has_prev[0]:
        return 1.0
    L, _, _ = _loop_jacobian(controller.C, controller.H, controller.A, arrays.x_prev[0])
    return float(np.linalg.cond(_sensitivity(L, controller.config.regularization)))


@pytest.mark.parametrize("solve", ["lapack", "permuted"])
@pytest.mark.parametrize("n", [3, 6, 9])
def test_c_step_matches_reference_step(n: int, solve: str, monkeypatch) -> None:
    """The same arithmetic in C as in the numpy class over 500 steps of a noisy signal, to the
    rounding the conditioning of Q allows (ROUNDING above), also when the reference rounds
    another way (``permuted``)."""
    if solve == "permuted":
        monkeypatch.setattr(np.linalg, "solve", permuted_solve)
    config = ControllerConfig(eps_c=0.1, eps_a=0.1, regularization=1e-3, update_clip=0.001)
    reference = make_controller(n, config)
    twin = ControllerArrays.zeros(1, n, 3)
    for name in ("C", "H", "A", "B"):
        getattr(twin, name)[...] = getattr(reference.arrays, name)
    stepper = RuleStepper(config, twin)
    rng = np.random.default_rng(1)
    worst_condition = 1.0
    for step in range(500):
        x = np.sin(0.05 * step + np.arange(n)) + 0.05 * rng.standard_normal(n)
        worst_condition = max(worst_condition, sensitivity_condition(reference))
        tolerance = ROUNDING * EPS * worst_condition
        expected = reference.step(x)
        assert stepper.step(x) == lib.LTR_STEP_OK
        np.testing.assert_allclose(stepper.y, expected, rtol=0, atol=tolerance)
        if step > 0:
            assert abs(twin.error[0] - reference.error) <= tolerance * abs(reference.error)
        for name in ("C", "H", "A", "B"):
            theirs = getattr(reference.arrays, name)
            atol = tolerance * max(1.0, np.abs(theirs).max())  # x and y are of order 1
            np.testing.assert_allclose(getattr(twin, name), theirs, rtol=0, atol=atol)
    np.testing.assert_allclose(twin.xi, reference.arrays.xi, rtol=0, atol=tolerance)
    assert reference.reinitialisations == 0
    assert np.abs(reference.C).max() > 0.05, "the driving term should have grown C"
    assert (worst_condition > 1e4) == (n == 9), "Q is as ill-conditioned as the comment says"


def test_c_step_reports_a_loop_it_cannot_invert():
    config = ControllerConfig(regularization=0.0)
    arrays = ControllerArrays.zeros(1, 3, 3)  # C = A = 0: L = 0 and Q = 0 is not definite
    stepper = RuleStepper(config, arrays)
    assert stepper.step(np.array([0.0, 0.0, 1.0])) == lib.LTR_STEP_OK  # no last step yet
    assert stepper.step(np.array([0.0, 0.1, 1.0])) == lib.LTR_STEP_DIVERGED


def test_every_c_parameter_comes_from_the_config():
    config = ControllerConfig(eps_c=0.2, eps_a=0.3, regularization=0.004, update_clip=None)
    params = rule_parameters(config)
    assert struct_fields("ltrHomeokineticParams") == (
        "eps_c", "eps_a", "regularization", "update_clip", "model_update_clip"
    )  # fmt: skip
    assert (params.eps_c, params.eps_a, params.regularization) == (0.2, 0.3, 0.004)
    assert params.update_clip == np.inf and params.model_update_clip == np.inf


def test_reference_step_recovers_from_nan():
    controller = make_controller(3, ControllerConfig())
    controller.step(np.array([0.0, 0.0, 1.0]))
    controller.C[0, 0] = np.nan
    y = controller.step(np.array([0.0, 0.1, 1.0]))
    assert np.array_equal(y, np.zeros(3))
    assert controller.reinitialisations == 1
    assert np.isfinite(controller.C).all() and np.abs(controller.C).max() < 0.05


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_session_recovers_from_non_finite_state_without_touching_the_actuators(bad):
    session = Session(SessionConfig(seed=3))
    session.advance(200)
    session.arrays.C[0, 1, 2] = bad
    session.advance(1)
    assert np.isfinite(session.data.ctrl).all()
    targets = session.servo_state[0, :, servo.TARGET]
    assert np.array_equal(targets, np.zeros(3)), "the servos bring the masses to rest"
    assert session.controllers[0].reinitialisations == 1
    assert np.isfinite(session.arrays.C).all()
    session.advance(500)
    assert np.isfinite(session.data.ctrl).all() and np.isfinite(session.data.qpos).all()
    assert session.controllers[0].reinitialisations == 1
