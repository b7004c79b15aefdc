"""InvertMotorNStep's config and its named parameter sets (the rule: invertmotornstep.py)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from .invertmotornstep_maths import EPS_A_MAX, EPS_C_MAX
from .rule import Frozen


class InvertMotorNStepConfig(BaseModel):
    """What a user may change in InvertMotorNStep; defaults are the source's own (set B)."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    rule: Literal["invertmotornstep"] = "invertmotornstep"
    frozen: Frozen = False
    steps: int = Field(
        default=1, ge=1, le=10, description="Past steps whose controller updates are summed."
    )
    eps_c: float = Field(
        default=0.1, ge=0.0, le=EPS_C_MAX, description="Controller learning rate (epsC)."
    )
    eps_a: float = Field(
        default=0.1, ge=0.0, le=EPS_A_MAX, description="Model learning rate (epsA)."
    )
    factor_b: float = Field(
        default=0.2, ge=0.0, le=100.0, description="Extra factor on the model bias's rate."
    )
    adapt_rate: float = Field(
        default=0.0,
        ge=0.0,
        lt=0.1,
        description="Rate of the learning-rate adaptation (0 = off); eps_c falls 10x as fast.",
    )
    nom_update: float = Field(
        default=0.005,
        ge=0.0,
        le=1.0,
        description="Nominal controller update relative to mean|C|, the target of eps_c.",
    )
    root_e: int = Field(
        default=0,
        ge=0,
        le=3,
        description="Root error: bit 1 controller, bit 2 model; overrides loga_e.",
    )
    loga_e: int = Field(
        default=0, ge=0, le=3, description="Log error: bit 1 controller, bit 2 model."
    )
    relative_e: bool = Field(
        default=False, description="Divide the motor error eta by |y| + 0.1 (relative error)."
    )
    noise_b: float = Field(
        default=0.001,
        ge=0.0,
        le=1.0,
        description="Uniform noise amplitude added to each model-bias update.",
    )
    buffersize: int = Field(
        default=50,
        ge=3,
        le=1000,
        description="Ring-buffer length; learning starts after buffersize + 1 steps.",
    )
    c_init: float = Field(
        default=1.0, ge=0.0, le=100.0, description="C starts as c_init times the identity."
    )
    clip_c: float = Field(
        default=0.01, gt=0.0, le=10.0, description="Per-element bound on each C update."
    )
    clip_h: float = Field(
        default=0.1, gt=0.0, le=10.0, description="Per-element bound on each H update."
    )
    clip_a: float = Field(
        default=0.01, gt=0.0, le=10.0, description="Per-element bound on each A update."
    )
    clip_b: float = Field(
        default=0.01,
        gt=0.0,
        le=10.0,
        description="Per-element bound on each B update: 0.01 as in the source, not 0.1.",
    )
    eta_clip: float = Field(
        default=0.5, gt=0.0, le=10.0, description="Bound on the motor-space error eta."
    )

    # A field validator, not a model validator: on assignment pydantic runs an "after" model
    # validator once the value is already set, so a rejected value would stay in the model.
    @field_validator("steps", "buffersize")
    @classmethod
    def _steps_fit_buffer(cls, value: int, info: ValidationInfo) -> int:
        """The buffer must hold every past step a summand reads (the source asserts it)."""
        both = {**info.data, info.field_name: value}
        if "steps" in both and "buffersize" in both and both["steps"] >= both["buffersize"]:
            raise ValueError("steps must be smaller than buffersize")
        return value

    @classmethod
    def set_a(cls) -> InvertMotorNStepConfig:
        """Set A: the 2006 sphere simulation (sphericalrobot/main.cpp, March to July 2006)."""
        return cls(steps=2, eps_c=0.01, eps_a=0.005, adapt_rate=0.001, root_e=3, loga_e=2)

    @classmethod
    def set_b(cls) -> InvertMotorNStepConfig:
        """Set B: the controller's stock defaults."""
        return cls()


PRESETS: dict[str, Callable[[], InvertMotorNStepConfig]] = {
    "set_a": InvertMotorNStepConfig.set_a,
    "set_b": InvertMotorNStepConfig.set_b,
}
