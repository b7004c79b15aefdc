"""The learning rules a session can run, by name: the one table the closed loop reads.

Each entry names the rule's C step and parameter struct (declared in its header
``core/controllers/<rule>.h``), the size of its state row and its random draws; the loop
dispatches through the step's function pointer, so no C code lists the rules. DESIGN.md says
step by step how to add one.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from . import dep, homeokinetic, invertmotornstep, invertmotornstep_state, sine, sox
from .arrays import ControllerArrays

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

    config: type  # its pydantic config model
    c_step: str  # the C function of one step (an ltrRuleStep, in its header)
    c_params: str  # the C struct of its parameters, filled from the config by field name
    state_size: Callable[[int, int, Any], int]  # (n, m, config) -> floats in its state row
    draws: Callable[[int, int], int]  # (n, m) -> random numbers per step beyond sensor noise
    controller: Callable[[ControllerArrays, int, Any, np.random.Generator], Controller]
    # config -> the C struct's values by field name; None: the config's own fields
    native_params: Callable[[Any], Mapping[str, float]] | None = None
    presets: Mapping[str, Callable[[], Any]] = field(default_factory=dict)  # named parameter sets
    # (C, A, rule-state row) -> the m eigenvalues of the rule's loop matrix, largest first
    loop_eigenvalues: Callable[[Array, Array, Array], NDArray[np.complex128]] = response_eigenvalues
    loop_matrix: str = "R = C A"  # what ``loop_eigenvalues`` decomposes, for plot titles
    extra_matrix: RuleMatrix | None = None  # one more matrix the lab shows, if any
    learns: bool = True  # False: a scripted drive (sine), left out of the rule family's runs


RULES: dict[str, Rule] = {
    "homeokinetic": Rule(
        config=homeokinetic.HomeokineticConfig,
        c_step="ltr_homeokinetic_step",
        c_params="ltrHomeokineticParams",
        state_size=lambda n, m, config: 0,
        draws=lambda n, m: 0,
        controller=homeokinetic.HomeokineticController,
    ),
    "invertmotornstep": Rule(
        config=invertmotornstep.InvertMotorNStepConfig,
        c_step="ltr_invertmotornstep_step",
        c_params="ltrInvertMotorNStepParams",
        state_size=invertmotornstep_state.state_size,
        draws=lambda n, m: n,  # the model bias's noise (noise_b), uniform from normal draws
        controller=invertmotornstep_state.InvertMotorNStepController,
        presets=invertmotornstep.PRESETS,
    ),
    "sox": Rule(
        config=sox.SoxConfig,
        c_step="ltr_sox_step",
        c_params="ltrSoxParams",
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
        config=dep.DepConfig,
        c_step="ltr_dep_step",
        c_params="ltrDepParams",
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
    "sine": Rule(
        config=sine.SineConfig,
        c_step="ltr_sine_step",
        c_params="ltrSineParams",
        state_size=sine.state_size,
        draws=lambda n, m: 0,
        controller=sine.SineController,
        presets=sine.PRESETS,
        learns=False,
    ),
}
RULE_NAMES: tuple[str, ...] = tuple(RULES)
LEARNING_RULE_NAMES: tuple[str, ...] = tuple(name for name, rule in RULES.items() if rule.learns)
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
