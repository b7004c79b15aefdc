"""The scripted sine drive: the C step against the numpy reference, its waveform, and its
configuration reaching the C struct, the command line and a session."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

import letitroll.core.controllers.sine as sine
from letitroll.core.config import SessionConfig
from letitroll.core.controllers.arrays import ControllerArrays
from letitroll.core.controllers.registry import LEARNING_RULE_NAMES, RULE_NAMES, RULES
from letitroll.core.loop.closed_loop import rule_parameters
from letitroll.core.loop.native import lib, struct_fields
from tests.rule_step import RuleStepper

M = 3

COMPARED = {
    "default": sine.SineConfig,
    "quadrature": lambda: sine.SineConfig(drive_z=False, period_steps=37.5, amplitude=0.6),
    "backwards": lambda: sine.SineConfig(phase_shift=-2.0, period_steps=2.0, drive_x=False),
}


@pytest.mark.parametrize("n", [3, 6])
@pytest.mark.parametrize("preset", sorted(COMPARED))
def test_c_step_matches_numpy_reference(n: int, preset: str) -> None:
    """500 steps with a 'know nothing' half-way: outputs and phase to 1e-12; nothing else of
    the learning state moves."""
    config = COMPARED[preset]()
    arrays = ControllerArrays.zeros(1, n, M, sine.state_size(n, M, config))
    controller = sine.SineController(arrays, 0, config, np.random.default_rng(0))
    controller.know_nothing()
    stepper = RuleStepper(config, arrays)
    row = arrays.rule_state[0].copy()
    x = np.random.default_rng(n).standard_normal((500, n))
    for t in range(500):
        if t == 250:
            controller.know_nothing()
            row[...] = 0.0
        y_ref = sine.step(row, M, config)
        assert stepper.step(x[t]) == lib.LTR_STEP_OK
        np.testing.assert_allclose(stepper.y, y_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(arrays.rule_state[0], row, rtol=1e-12, atol=1e-12)
    for name in ("C", "H", "A", "B"):
        assert not getattr(arrays, name).any()


def test_waveform_is_a_sin_of_2_pi_f_t_plus_phi() -> None:
    """Motor i at step k is a sin(2 pi k / N + i shift pi / 2); undriven motors stay at 0."""
    config = sine.SineConfig(amplitude=0.7, period_steps=40.0, phase_shift=1.0, drive_y=False)
    row = np.zeros(1)
    ys = np.array([sine.step(row, M, config) for _ in range(120)])
    k = np.arange(120)[:, None]
    expected = 0.7 * np.sin(2 * math.pi * k / 40.0 + np.arange(M) * math.pi / 2)
    expected[:, 1] = 0.0
    np.testing.assert_allclose(ys, expected, atol=1e-9)  # the wrapped phase rounds apart
    assert 0.0 <= row[0] <= 2 * math.pi


@pytest.mark.parametrize("preset", sorted(COMPARED))
def test_every_struct_field_comes_from_the_config(preset: str) -> None:
    config = COMPARED[preset]()
    params, values = rule_parameters(config), config.model_dump()
    for name in struct_fields("ltrSineParams"):
        assert name in values, f"ltrSineParams.{name} is not a SineConfig field"
        assert getattr(params, name) == float(values[name])


def test_is_a_rule_that_does_not_learn() -> None:
    assert "sine" in RULE_NAMES and "sine" not in LEARNING_RULE_NAMES
    assert not RULES["sine"].learns
    config = SessionConfig.model_validate({"controller": {"rule": "sine", "amplitude": 0.5}})
    assert isinstance(config.controller, sine.SineConfig) and config.controller.amplitude == 0.5


@pytest.mark.parametrize(
    "bad", [{"amplitude": 1.5}, {"period_steps": 1.0}, {"phase_shift": 9}, {"amplitude": "x"}]
)
def test_out_of_range_rejected(bad: dict) -> None:
    with pytest.raises(ValidationError):
        sine.SineConfig(**bad)


def test_a_session_drives_a_switched_sphere_with_the_sine() -> None:
    """The lab's and the CLI's way in: a sphere switched to the rule follows its waveform
    (recorded motor values are this step's y) while the other keeps learning."""
    from letitroll.app.gui_values import rule_choices
    from letitroll.core.session.session import Session

    assert rule_choices()["sine (quadrature xy)"] == ("sine", "quadrature_xy")
    session = Session(SessionConfig(robots=2, record_hz=100.0))
    session.run(1.0)
    session.set_controller("sine", "quadrature_xy", 1)
    motors = session.run(2.0).motors[100:, 1]  # the run's rows from the switch on
    k = np.arange(len(motors))[:, None]
    expected = np.sin(2 * math.pi * k / 50.0 + np.arange(M) * math.pi / 2)
    expected[:, 2] = 0.0
    np.testing.assert_allclose(motors, expected, atol=1e-9)
    assert session.config.controller_of(0).rule == "homeokinetic"
