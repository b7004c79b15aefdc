"""The controller class, its compiled twin, and the divergence guard."""

import numpy as np
import pytest

from core.config import SessionConfig
from core.controllers import homeokinetic
from core.controllers.arrays import ControllerArrays
from core.controllers.homeokinetic import HomeokineticConfig as ControllerConfig
from core.controllers.homeokinetic import HomeokineticController
from core.controllers.linalg import STEP_OK
from core.loop import servo
from core.loop.session import Session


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


@pytest.mark.parametrize("n", [3, 6, 9])
def test_compiled_update_matches_reference_step(n):
    """Same arithmetic in numba as in the numpy class, over many steps of a noisy signal."""
    config = ControllerConfig(eps_c=0.1, eps_a=0.1, regularization=1e-3, update_clip=0.001)
    reference = make_controller(n, config)
    twin = ControllerArrays.zeros(1, n, 3)
    for name in ("C", "H", "A", "B"):
        getattr(twin, name)[...] = getattr(reference.arrays, name)
    rng = np.random.default_rng(1)
    work_nn, work_vectors = np.empty((3, n, n)), np.empty((5, max(n, 3)))
    y = np.empty(3)
    for step in range(400):
        x = np.sin(0.05 * step + np.arange(n)) + 0.05 * rng.standard_normal(n)
        expected = reference.step(x)
        if step > 0:
            status, error = homeokinetic.controller_update(
                twin.C[0], twin.H[0], twin.A[0], twin.B[0], twin.x_prev[0], twin.y_prev[0], x,
                homeokinetic.kernel_params(config), twin.xi[0], work_nn, work_vectors,
            )  # fmt: skip
            assert status == STEP_OK
            assert error == pytest.approx(reference.error, rel=1e-9)
        assert homeokinetic.controller_output(twin.C[0], twin.H[0], x, y)
        twin.x_prev[0], twin.y_prev[0] = x, y
        np.testing.assert_allclose(y, expected, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(twin.C, reference.arrays.C, rtol=1e-10, atol=1e-12)
    assert reference.reinitialisations == 0
    assert np.abs(reference.C).max() > 0.05, "the driving term should have grown C"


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
