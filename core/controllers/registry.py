"""The learning rules a session can run, by name: what the loop needs to know of each.

Adding a rule: a module with its config (a pydantic model whose ``rule`` field names it),
a numpy reference, a compiled step and the functions below; an entry here; a branch in
``core.loop.kernel.run_control_steps``; and its config in ``core.config.ControllerConfig``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from core.controllers import homeokinetic, invertmotornstep
from core.controllers.arrays import ControllerArrays


class Controller(Protocol):
    """One robot's controller as a session drives it outside the compiled loop."""

    rng: np.random.Generator

    def know_nothing(self) -> None: ...

    def configure(self, config: Any) -> None: ...

    def recover(self) -> NDArray[np.float64]: ...


@dataclass(frozen=True)
class Rule:
    """A learning rule as the loop sees it."""

    index: int  # the kernel's RULE_* value
    config: type  # its pydantic config model
    kernel_params: Callable[[Any], NDArray[np.float64]]  # config -> the compiled step's row
    state_size: Callable[[int, int, Any], int]  # (n, m, config) -> floats in its state row
    draws: Callable[[int, int], int]  # (n, m) -> random numbers per step beyond sensor noise
    controller: Callable[[ControllerArrays, int, Any, np.random.Generator], Controller]
    presets: Mapping[str, Callable[[], Any]] = field(default_factory=dict)  # named parameter sets


RULES: dict[str, Rule] = {
    "homeokinetic": Rule(
        index=0,
        config=homeokinetic.HomeokineticConfig,
        kernel_params=homeokinetic.kernel_params,
        state_size=lambda n, m, config: 0,
        draws=lambda n, m: 0,
        controller=homeokinetic.HomeokineticController,
    ),
    "invertmotornstep": Rule(
        index=1,
        config=invertmotornstep.InvertMotorNStepConfig,
        kernel_params=invertmotornstep.kernel_params,
        state_size=invertmotornstep.state_size,
        draws=lambda n, m: n,  # the model bias's noise (noise_b), uniform from normal draws
        controller=invertmotornstep.InvertMotorNStepController,
        presets=invertmotornstep.PRESETS,
    ),
}
RULE_NAMES: tuple[str, ...] = tuple(RULES)
DEFAULT_RULE = "homeokinetic"


def presets(rule: str) -> dict[str, Callable[[], Any]]:
    """Named parameter sets of a rule (its defaults are always 'default')."""
    return {"default": RULES[rule].config, **RULES[rule].presets}


def controller_config(rule: str, preset: str = "default") -> Any:
    """A fresh config of ``rule`` with one of its named parameter sets; ValueError names the
    known rules or presets when one is unknown."""
    if rule not in RULES:
        raise ValueError(f"unknown controller {rule!r} (known: {', '.join(RULES)})")
    named = presets(rule)
    if preset not in named:
        raise ValueError(f"unknown preset {preset!r} of {rule} (known: {', '.join(named)})")
    return named[preset]()
