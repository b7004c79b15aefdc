"""What a rule is, as one object: each rule module exports one ``RULE`` of this kind.

A ``Rule`` carries everything the rest of the project needs to know about a rule: its config
model, its numpy reference step and its C step and parameter struct, the command line's
phrase for it, its chart titles, which of its fields are rates, whether it learns and its
named parameter sets. ``registry.py`` lists the rules; everything else is read from there.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Annotated, Any, Protocol

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, Field

from .arrays import ControllerArrays

Array = NDArray[np.float64]
# Every learning rule's config field ``frozen`` (its frozen twin's switch), declared once.
Frozen = Annotated[
    bool,
    Field(description="Learning off: C, H, A, B stay as they are (eps 0), the null control."),
]


class Controller(Protocol):
    """One robot's controller as a session drives it outside the compiled loop."""

    rng: np.random.Generator

    def know_nothing(self) -> None: ...

    def configure(self, config: Any) -> None: ...

    def recover(self) -> NDArray[np.float64]: ...


class RuleSettings(BaseModel):
    """What every rule's config has, as type checkers see ``config.RuleConfig`` (a union built
    at run time from the registry, which they cannot read); no config derives from it."""

    rule: str
    frozen: bool


@dataclass
class RuleIO:
    """What one step of a rule reads and writes for one robot, as numpy arrays: the mirror of
    ``ltrRuleIO`` in loop.h, so that a rule's reference step and its C step take the same."""

    C: Array  # (m, n), learnt in place
    H: Array  # (m)
    A: Array  # (n, m)
    B: Array  # (n)
    x_prev: Array  # (n) the last step's sensor values (valid when has_prev)
    y_prev: Array  # (m) the last step's motor values (valid when has_prev)
    has_prev: bool
    x: Array  # (n) this step's sensor values, noise included
    draws: Array  # this step's standard normal draws beyond the sensor noise
    state: Array  # the rule's own state row, changed in place
    y: Array  # out (m)
    xi: Array  # out (n): the model error (left as it was when the rule has none)
    error: Array  # out (1): the rule's error (left as it was when it has none)

    @classmethod
    def of_robot(
        cls, arrays: ControllerArrays, robot: int, x: Array, draws: Array | None = None
    ) -> RuleIO:
        """Views into robot ``robot``'s rows of ``arrays``: a step through them changes the
        arrays, as the compiled loop's step does."""
        a, r = arrays, robot
        return cls(
            C=a.C[r], H=a.H[r], A=a.A[r], B=a.B[r], x_prev=a.x_prev[r], y_prev=a.y_prev[r],
            has_prev=bool(a.has_prev[r]), x=np.asarray(x, dtype=np.float64),
            draws=np.zeros(0) if draws is None else np.asarray(draws, dtype=np.float64),
            state=a.rule_state[r], y=np.zeros(a.n_motors), xi=a.xi[r], error=a.error[r : r + 1],
        )  # fmt: skip


def response_eigenvalues(C: Array, A: Array, row: Array) -> NDArray[np.complex128]:
    """Eigenvalues of C A (m x m), largest modulus first: the paper's loop matrix."""
    values = np.linalg.eigvals(C @ A).astype(np.complex128)
    return values[np.argsort(-np.abs(values), kind="stable")]


@dataclass(frozen=True)
class RuleMatrix:
    """A matrix a rule keeps beyond C and A, for plots and tables: its name, what it is and
    how to read it from the rule-state row ``(row, n, m) -> matrix``."""

    name: str
    what: str
    read: Callable[[Array, int, int], Array]


def typical_inputs(rng: np.random.Generator, n: int, m: int, state: Array) -> RuleIO:
    """A learning step's inputs near a rule's start (C and A near the identity, small biases),
    after a step whose motor values C made and with sensors near what A predicts; ``state``
    is the rule's own row. Where the tests check a rule's gradients."""
    C = np.eye(m, n) + 0.2 * rng.uniform(-1, 1, (m, n))
    H = 0.1 * rng.uniform(-1, 1, m)
    A = np.eye(n, m) + 0.2 * rng.uniform(-1, 1, (n, m))
    B = 0.1 * rng.uniform(-1, 1, n)
    x_prev = 0.5 * rng.uniform(-1, 1, n)
    y_prev = np.tanh(C @ x_prev + H)
    x = A @ y_prev + B + 0.1 * rng.uniform(-1, 1, n)
    return RuleIO(
        C=C, H=H, A=A, B=B, x_prev=x_prev, y_prev=y_prev, has_prev=True, x=x,
        draws=np.zeros(n), state=np.array(state, dtype=np.float64), y=np.zeros(m),
        xi=np.zeros(n), error=np.zeros(1),
    )  # fmt: skip


@dataclass(frozen=True)
class Descent:
    """A part of a rule's learning that is gradient descent, as tests/test_rules.py checks it
    for every rule: from a step's inputs ``sample(rng, n, m, config)``, one reference step
    under ``config()`` moves each RuleIO array named in ``learnt`` by ``-rate / 2`` times the
    gradient of ``error(inputs, config)`` in that array, the rest of the inputs held fixed."""

    what: str  # "controller", "world model": named when the check fails
    learnt: tuple[str, ...]  # RuleIO fields ("state": the rule's own row, as a whole)
    config: Callable[[], Any]  # the rule's config with nothing clipped, damped or adapted
    rate: float  # the learning rate ``config`` sets for this part
    error: Callable[[RuleIO, Any], float]  # what the step descends, read from its inputs
    sample: Callable[[np.random.Generator, int, int, Any], RuleIO]


def no_state(n: int, m: int, config: Any) -> int:
    """A rule that keeps nothing beyond C, H, A, B."""
    return 0


def no_draws(n: int, m: int) -> int:
    """A rule that draws no random numbers of its own."""
    return 0


@dataclass(frozen=True)
class Rule:
    """A rule, whole: what the loop, the session, the command line and the lab read of it."""

    name: str  # its name on the command line, in configs and snapshots (the config's tag)
    summary: str  # one phrase for the command line's help: "the paper's", ...
    config: type  # its pydantic config model, whose ``rule`` field is ``name``
    reference: Callable[[RuleIO, Any], None]  # the numpy step the C step is tested against
    c_step: str  # the C function of one step (an ltrRuleStep, in its header)
    c_params: str  # the C struct of its parameters, filled from the config by field name
    controller: Callable[[ControllerArrays, int, Any, np.random.Generator], Controller]
    state_size: Callable[[int, int, Any], int] = no_state  # (n, m, config) -> row floats
    draws: Callable[[int, int], int] = no_draws  # (n, m) -> normal draws per step
    # config -> the C struct's values by field name; None: the config's own fields
    native_params: Callable[[Any], Mapping[str, float]] | None = None
    # config fields the C step never reads (the start reads them, in Python), beside rule
    # and frozen; every other field must reach the C struct (checked at import)
    start_only: frozenset[str] = frozenset()
    # what ``frozen`` sets in the C struct so that nothing is learnt
    frozen_parameters: Mapping[str, float] = field(default_factory=dict)
    # the C function that fills the struct of the constants its step uses, and where Python
    # keeps the same constants, by upper-case name (the reference's module namespace)
    c_constants: str | None = None
    constants: Mapping[str, Any] = field(default_factory=dict)
    c_enums: Mapping[str, int] = field(default_factory=dict)  # header enums -> Python values
    presets: Mapping[str, Callable[[], Any]] = field(default_factory=dict)  # named sets
    rates: tuple[str, ...] = ()  # learning rates a switch of rule keeps where both have them
    log_fields: Mapping[str, str] = field(default_factory=dict)  # log sliders, by label
    # (C, A, rule-state row) -> the m eigenvalues of the rule's loop matrix, largest first
    loop_eigenvalues: Callable[[Array, Array, Array], NDArray[np.complex128]] = response_eigenvalues
    loop_matrix: str = "R = C A"  # what ``loop_eigenvalues`` decomposes, for plot titles
    c_title: str = "C (controller)"  # the lab's chart titles of C and A
    a_title: str = "A (world model)"
    extra_matrix: RuleMatrix | None = None  # one more matrix the lab shows, if any
    learns: bool = True  # False: a scripted drive (sine), left out of the rule family's runs
    descents: tuple[Descent, ...] = ()  # what its learning descends (tested for every rule)
    # why a rule that learns descends no error (empty: it lists its descents)
    no_descent_because: str = ""
