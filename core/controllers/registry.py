"""The learning rules a session can run, by name: what the loop needs to know of each.

Adding a rule: a module with its config (a pydantic model whose ``rule`` field names it),
a numpy reference, a compiled step and the functions below; an entry here; a branch in
``core.loop.kernel.run_control_steps``; and its config in ``core.config.ControllerConfig``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from core.controllers import dep, homeokinetic, invertmotornstep, sox
from core.controllers.arrays import ControllerArrays

Array = NDArray[np.float64]


class Controller(Protocol):
    """One robot's controller as a session drives it outside the compiled loop."""

    rng: np.random.Generator

    def know_nothing(self) -> None: ...

    def configure(self, config: Any) -> None: ...

    def recover(self) -> NDArray[np.float64]: ...


def response_eigenvalues(C: Array, A: Array, row: Array) -> NDArray[np.complex128]:
    """Eigenvalues of R = C A (m x m), largest modulus first: the paper's loop matrix."""
    values = np.linalg.eigvals(C @ A).astype(np.complex128)
    return values[np.argsort(-np.abs(values), kind="stable")]


@dataclass(frozen=True)
class RuleMatrix:
    """A matrix a rule keeps beyond C and A, for plots and tables: its name, what it is and
    how to read it from the rule-state row ``(row, n, m) -> matrix``."""

    name: str
    what: str
    read: Callable[[Array, int, int], Array]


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
    # (C, A, rule-state row) -> the m eigenvalues of the rule's loop matrix, largest first
    loop_eigenvalues: Callable[[Array, Array, Array], NDArray[np.complex128]] = response_eigenvalues
    loop_matrix: str = "R = C A"  # what ``loop_eigenvalues`` decomposes, for plot titles
    extra_matrix: RuleMatrix | None = None  # one more matrix the lab shows, if any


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
    "sox": Rule(
        index=2,
        config=sox.SoxConfig,
        kernel_params=sox.kernel_params,
        state_size=sox.state_size,
        draws=lambda n, m: 0,
        controller=sox.SoxController,
        presets=sox.PRESETS,
        loop_eigenvalues=sox.loop_eigenvalues,
        loop_matrix="A C + S",
        extra_matrix=RuleMatrix(
            "S", "the world model's sensor branch", lambda row, n, m: sox.sensor_branch(row, n)
        ),
    ),
    "dep": Rule(
        index=3,
        config=dep.DepConfig,
        kernel_params=dep.kernel_params,
        state_size=dep.state_size,
        draws=lambda n, m: 0,
        controller=dep.DepController,
        presets=dep.PRESETS,
        loop_matrix="C A",
        extra_matrix=RuleMatrix(
            "C_u",
            "the low-passed product before normalisation",
            lambda row, n, m: dep.unpack(row, n, m)[0],
        ),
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


def state_width(controllers: Sequence[Any], n: int, m: int) -> int:
    """Floats per robot the stacked rule state needs when robot r runs ``controllers[r]``."""
    return max((RULES[c.rule].state_size(n, m, c) for c in controllers), default=0)


def draws_per_step(controllers: Sequence[Any], n: int, m: int) -> int:
    """Random numbers per robot and step beyond the sensor noise, for the hungriest rule."""
    return max((RULES[c.rule].draws(n, m) for c in controllers), default=0)
