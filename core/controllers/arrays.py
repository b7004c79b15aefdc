"""The learning state of every robot of a session, stacked so the compiled loop updates it.

Every rule keeps a controller ``y = tanh(C x + H)`` and a world model ``x' = A y + B``, so
those arrays are shared; what a rule keeps beyond them (buffers, adapted rates) lives in
its row of ``rule_state``, laid out by the rule's own module.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass
class ControllerArrays:
    """Learning state of R controllers with n sensors and m motors, stacked on axis 0."""

    C: Array  # (R, m, n) controller weights
    H: Array  # (R, m) controller biases
    A: Array  # (R, n, m) world model
    B: Array  # (R, n) world model bias
    x_prev: Array  # (R, n) sensor values of the last control step
    y_prev: Array  # (R, m) motor values of the last control step
    has_prev: NDArray[np.uint8]  # (R,) 1 once a step has been taken since (re)initialising
    xi: Array  # (R, n) last model error
    error: Array  # (R,) last value of the rule's error (E)
    reinitialisations: NDArray[np.int64]  # (R,) times the divergence guard re-initialised
    rule_state: Array  # (R, K) what each rule keeps beyond the arrays above (K may be 0)

    @classmethod
    def zeros(
        cls, robots: int, n_sensors: int, n_motors: int, rule_state_size: int = 0
    ) -> ControllerArrays:
        """All-zero state of the right shapes (a rule's ``know_nothing`` comes before use)."""
        R, n, m = robots, n_sensors, n_motors
        return cls(
            C=np.zeros((R, m, n)),
            H=np.zeros((R, m)),
            A=np.zeros((R, n, m)),
            B=np.zeros((R, n)),
            x_prev=np.zeros((R, n)),
            y_prev=np.zeros((R, m)),
            has_prev=np.zeros(R, dtype=np.uint8),
            xi=np.zeros((R, n)),
            error=np.zeros(R),
            reinitialisations=np.zeros(R, dtype=np.int64),
            rule_state=np.zeros((R, rule_state_size)),
        )

    @property
    def robots(self) -> int:
        return self.C.shape[0]

    @property
    def n_sensors(self) -> int:
        return self.C.shape[2]

    @property
    def n_motors(self) -> int:
        return self.C.shape[1]

    def clear_history(self, robot: int) -> None:
        """Forget the last step of ``robot``: zero H, B, last x, y, xi, E and its rule state."""
        for name in ("H", "B", "x_prev", "y_prev", "xi", "rule_state"):
            getattr(self, name)[robot] = 0.0
        self.error[robot] = 0.0
        self.has_prev[robot] = 0

    def is_finite(self, robot: int) -> bool:
        """True when no learning state of ``robot`` holds NaN or Inf."""
        names = ("C", "H", "A", "B", "x_prev", "y_prev", "rule_state")
        return all(np.isfinite(getattr(self, name)[robot]).all() for name in names)


class CompiledRuleController:
    """One robot's controller whose stepping is all compiled: it starts (``start``, the
    rule's ``know_nothing(C, H, A, B, row, config)``), takes live configs and recovers."""

    start: Callable[..., None]  # set by each rule's subclass

    def __init__(
        self, arrays: ControllerArrays, robot: int, config: Any, rng: np.random.Generator
    ) -> None:
        self.arrays, self.robot, self.config, self.rng = arrays, robot, config, rng

    def know_nothing(self) -> None:
        """The rule's own start and no history; it draws no numbers."""
        a, r = self.arrays, self.robot
        a.clear_history(r)
        type(self).start(a.C[r], a.H[r], a.A[r], a.B[r], a.rule_state[r], self.config)

    def configure(self, config: Any) -> None:
        """Take a changed config (the compiled loop reads it at every call)."""
        self.config = config

    def recover(self) -> Array:
        """The divergence guard: count it, start again, keep the motors at rest."""
        self.arrays.reinitialisations[self.robot] += 1
        self.know_nothing()
        return np.zeros(self.arrays.n_motors)
