"""The learning state of every robot of a session, stacked so the compiled loop updates it.

Every rule keeps a controller ``y = tanh(C x + H)`` and a world model ``x' = A y + B``, so
those arrays are shared; what a rule keeps beyond them (buffers, adapted rates) lives in
its row of ``rule_state``, laid out by the rule's own module.
"""

from __future__ import annotations

from dataclasses import dataclass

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
