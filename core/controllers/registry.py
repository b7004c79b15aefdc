"""The learning rules a session can run, by name: what the loop needs to know of each.

Adding a rule: a module with its config (a pydantic model whose ``rule`` field names it),
a numpy reference, a compiled step and the functions below; an entry here; a branch in
``core.loop.kernel.run_control_steps``; and its config in ``core.config.ControllerConfig``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from core.controllers import homeokinetic
from core.controllers.arrays import ControllerArrays


class Controller(Protocol):
    """One robot's controller as a session drives it outside the compiled loop."""

    rng: np.random.Generator

    def know_nothing(self) -> None: ...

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


RULES: dict[str, Rule] = {
    "homeokinetic": Rule(
        index=0,
        config=homeokinetic.HomeokineticConfig,
        kernel_params=homeokinetic.kernel_params,
        state_size=lambda n, m, config: 0,
        draws=lambda n, m: 0,
        controller=homeokinetic.HomeokineticController,
    ),
}
RULE_NAMES: tuple[str, ...] = tuple(RULES)
