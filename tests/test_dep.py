"""DEP: the C step against the numpy reference, its normalisation, its history and its
configuration. DEP is not a gradient rule, so there is no gradient to check."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

import letitroll.core.controllers.dep as dep
from letitroll.core.controllers.arrays import ControllerArrays
from letitroll.core.loop.closed_loop import rule_parameters
from letitroll.core.loop.native import lib, struct_fields
from tests.rule_step import RuleStepper
from tests.signals import smooth_walk

M = 3


def test_fixed_model_pairs_sensors_with_motors() -> None:
    np.testing.assert_array_equal(dep.fixed_model(3, 3), np.eye(3))
    np.testing.assert_array_equal(dep.fixed_model(6, 3), np.vstack([np.eye(3), np.eye(3)]))
    np.testing.assert_array_equal(dep.fixed_model(9, 3), np.vstack([np.eye(3)] * 3))


def test_each_motor_row_is_normalised_to_kappa() -> None:
    rng = np.random.default_rng(1)
    A = dep.fixed_model(6, M)
    C = dep.normalised(rng.standard_normal((M, 6)), A, kappa=5.0)
    np.testing.assert_allclose(np.linalg.norm(C @ A, axis=1), 0.3 * 5.0)


def test_update_is_a_low_passed_product_of_velocities() -> None:
    """C_u moves a fraction urate towards mu v^T; chi and v are one and two steps back."""
    n, config = 3, dep.DepConfig(c_init=0.5)
    C, H, A = np.zeros((M, n)), np.zeros(M), dep.fixed_model(n, M)
    C_update, history = 0.5 * np.eye(M, n), np.zeros((dep.HISTORY, n))
    xs = [np.array([0.1, 0.2, 0.3]), np.array([0.2, 0.1, 0.5]), np.array([0.4, 0.0, 0.4])]
    y_prev = np.zeros(M)
    for t, x in enumerate(xs):
        before = C_update.copy()
        y_prev, chi, error = dep.step(C, H, A, C_update, history, t > 0, y_prev, x, config)
    chi_expected, v_expected = xs[2] - xs[1], xs[1] - xs[0]
    np.testing.assert_allclose(chi, chi_expected)
    np.testing.assert_allclose(
        C_update, before + 0.1 * (np.outer(chi_expected, v_expected) - before)
    )
    assert error == pytest.approx(float(chi_expected @ chi_expected))


def test_first_step_after_know_nothing_sees_no_velocity() -> None:
    n, config = 3, dep.DepConfig()
    C, H, A, B = np.zeros((M, n)), np.zeros(M), np.zeros((n, M)), np.zeros(n)
    row = np.zeros(dep.state_size(n, M, config))
    dep.know_nothing(C, H, A, B, row, config)
    C_update, history = dep.unpack(row, n, M)
    y, chi, error = dep.step(C, H, A, C_update, history, False, np.zeros(M), np.ones(n), config)
    assert error == 0.0 and not chi.any() and not y.any()


COMPARED = {
    "default": dep.DepConfig,
    "far": lambda: dep.DepConfig(time_distance=4, kappa=3.0, urate=0.3, eps_h=0.5, c_init=1.0),
    "hebbian": lambda: dep.DepConfig(time_distance=0),
}


TOLERANCE = {"rtol": 1e-12, "atol": 1e-12}


@pytest.mark.parametrize("n", [3, 6, 9])
@pytest.mark.parametrize("preset", sorted(COMPARED))
def test_c_step_matches_numpy_reference(n: int, preset: str) -> None:
    """500 steps, with a restart half-way: outputs, chi, E and the whole state to 1e-12."""
    config = COMPARED[preset]()
    xs = smooth_walk(np.random.default_rng(n), n, 500)
    arrays = ControllerArrays.zeros(1, n, M, dep.state_size(n, M, config))
    dep.DepController(arrays, 0, config, np.random.default_rng(0)).know_nothing()
    ref_C, ref_H, A = arrays.C[0].copy(), arrays.H[0].copy(), arrays.A[0].copy()
    ref_row = arrays.rule_state[0].copy()
    ref_C_update, ref_history = dep.unpack(ref_row, n, M)
    stepper = RuleStepper(config, arrays)
    y_prev = np.zeros(M)
    for t, x in enumerate(xs):
        has_prev = t not in (0, 250)
        if not has_prev:  # a restart without 'know nothing': y_prev is still the last y
            arrays.has_prev[0] = 0
        y_ref, chi_ref, e_ref = dep.step(
            ref_C, ref_H, A, ref_C_update, ref_history, has_prev, y_prev, x, config
        )
        assert stepper.step(x) == lib.LTR_STEP_OK
        np.testing.assert_allclose(stepper.y, y_ref, **TOLERANCE)
        np.testing.assert_allclose(arrays.xi[0], chi_ref, **TOLERANCE)
        np.testing.assert_allclose(arrays.error[0], e_ref, **TOLERANCE)
        np.testing.assert_allclose(arrays.C[0], ref_C, **TOLERANCE)
        np.testing.assert_allclose(arrays.H[0], ref_H, **TOLERANCE)
        np.testing.assert_allclose(arrays.rule_state[0], ref_row, **TOLERANCE)
        np.testing.assert_array_equal(arrays.A[0], A)  # the model stays fixed
        y_prev = y_ref.copy()
    assert np.abs(arrays.H).max() > 0 and np.abs(arrays.C).max() > 0


@pytest.mark.parametrize("preset", sorted(COMPARED))
def test_every_struct_field_comes_from_the_config(preset: str) -> None:
    config = COMPARED[preset]()
    fields = struct_fields("ltrDepParams")
    params, values = rule_parameters(config), config.model_dump()
    for name in fields:
        assert name in values, f"ltrDepParams.{name} is not a DepConfig field"
        assert getattr(params, name) == values[name]


def test_c_history_layout_matches_the_module() -> None:
    assert lib.LTR_DEP_HISTORY == dep.HISTORY
    assert lib.LTR_DEP_MAX_TIME_DISTANCE == dep.MAX_TIME_DISTANCE


@pytest.mark.parametrize(
    "bad", [{"kappa": -1}, {"urate": 0.0}, {"time_distance": 11}, {"eps_h": -0.1}, {"kappa": "x"}]
)
def test_out_of_range_rejected(bad: dict) -> None:
    with pytest.raises(ValidationError):
        dep.DepConfig(**bad)
