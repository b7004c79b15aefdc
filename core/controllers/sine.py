"""A scripted open-loop rule: each motor follows a sine, whatever the sensors say.

Not a learning rule but a drive of known shape, for judging the measures (which body axis
the sphere turns about, how it rolls under a known forcing) and for comparing the physics
with LpzRobots', whose ``SineController`` drives the masses the same way. The facts taken
from it: one phase advanced by 2 pi / period per control step, motor i at phase
``phase + i * phase_shift * pi / 2``, the phase wrapped into [0, 2 pi); written anew here.

One step, with the phase p kept in the rule-state row (0 after 'know nothing'):

1. ``y_i = amplitude * sin(p + i * phase_shift * pi / 2)`` for each driven motor i, else 0;
2. ``p += 2 pi / period_steps``, less 2 pi once it passes 2 pi.

So motor i reads ``a sin(2 pi f t + phi_i)`` with ``f = 1 / (period_steps * control_dt)``
and ``phi_i = i * phase_shift * pi / 2``, t the control steps since the start times
control_dt. Two driven motors a quarter period apart (phase_shift 1) turn the sphere about the
third body axis; the sensors, C, H, A and B are not read or changed (C and A stay 0).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field

from .arrays import CompiledRuleController
from .rule import Rule, RuleIO

Array = NDArray[np.float64]

TWO_PI = 2.0 * math.pi


class SineConfig(BaseModel):
    """A sine per motor; defaults are LpzRobots' SineController's (period 50, shift 1)."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    rule: Literal["sine"] = Field(
        default="sine",
        description="Sine: a scripted open-loop drive, y_i = a sin(2 pi f t + phi_i).",
    )
    frozen: bool = Field(
        default=False,
        description="Learning off: sine learns nothing, so it drives the same either way.",
    )
    amplitude: float = Field(
        default=1.0, ge=0.0, le=1.0, description="Amplitude a of every driven motor's sine."
    )
    period_steps: float = Field(
        default=50.0, ge=2.0, le=100000.0, description="Control steps per period of the sine."
    )
    phase_shift: float = Field(
        default=1.0,
        ge=-4.0,
        le=4.0,
        description="Motor i lags by i * phase_shift * pi / 2 (1: a quarter period each).",
    )
    drive_x: bool = Field(default=True, description="Drive the x mass (else it rests at 0).")
    drive_y: bool = Field(default=True, description="Drive the y mass (else it rests at 0).")
    drive_z: bool = Field(default=True, description="Drive the z mass (else it rests at 0).")


PRESETS: dict[str, Callable[[], SineConfig]] = {
    # the x and y masses a quarter period apart, z at rest: rolling about the body's z axis
    "quadrature_xy": lambda: SineConfig(drive_z=False),
}

STATE_SIZE = 1  # the phase


def state_size(n: int, m: int, config: SineConfig) -> int:
    """Floats the rule keeps: its phase."""
    return STATE_SIZE


def phases(config: SineConfig, m: int) -> Array:
    """Each motor's phase offset phi_i = i * phase_shift * pi / 2."""
    return np.arange(m, dtype=np.float64) * config.phase_shift * (math.pi / 2.0)


def driven(config: SineConfig, m: int) -> Array:
    """1.0 for each motor the rule drives, 0.0 for each it leaves at rest."""
    mask = np.array([config.drive_x, config.drive_y, config.drive_z], dtype=np.float64)
    return np.resize(mask, m)


def step(row: Array, m: int, config: SineConfig) -> Array:
    """One step of the numpy reference: this step's motor values; advances the phase in
    ``row`` (the rule-state row) in place."""
    phase = row[0]
    offsets = phases(config, m)
    mask = driven(config, m)
    y = np.array(
        [config.amplitude * math.sin(phase + offsets[i]) if mask[i] else 0.0 for i in range(m)]
    )
    phase += TWO_PI / config.period_steps
    if phase > TWO_PI:
        phase -= TWO_PI
    row[0] = phase
    return y


def know_nothing(C: Array, H: Array, A: Array, B: Array, row: Array, config: SineConfig) -> None:
    """The start: phase 0; C, H, A, B are zero and stay so (nothing is learnt)."""
    for array in (C, H, A, B, row):
        array[...] = 0.0


class SineController(CompiledRuleController):
    """One robot's sine drive as a session runs it outside the compiled loop."""

    start = staticmethod(know_nothing)


def reference_step(io: RuleIO, config: SineConfig) -> None:
    """``step`` as the C step takes it (``RuleIO``): xi and E are left as they were."""
    io.y[...] = step(io.state, len(io.y), config)


RULE = Rule(
    name="sine",
    summary="a scripted open-loop drive (no learning)",
    config=SineConfig,
    reference=reference_step,
    c_step="ltr_sine_step",
    c_params="ltrSineParams",
    controller=SineController,
    state_size=state_size,
    presets=PRESETS,
    learns=False,
)
