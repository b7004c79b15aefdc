"""The homeokinetic controller: state (C, H, A, B and the last x, y) around the pure rule.

State for all robots of a session lives in one ``ControllerArrays`` (stacked along a leading
robot axis) so the compiled closed loop can update every robot in place; a
``HomeokineticController`` is one robot's view of it with the reference (numpy) step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.config import ControllerConfig
from core.controllers.homeokinesis import homeokinetic_error, learning_gradients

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
    error: Array  # (R,) last homeokinetic error E
    reinitialisations: NDArray[np.int64]  # (R,) times the divergence guard re-initialised

    @classmethod
    def zeros(cls, robots: int, n_sensors: int, n_motors: int) -> ControllerArrays:
        """All-zero state of the right shapes (call ``know_nothing`` before use)."""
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

    def know_nothing(self, robot: int, init_scale: float, rng: np.random.Generator) -> None:
        """'Do nothing, know nothing': tiny random C and A from ``rng``, zero H, B and history."""
        m, n = self.n_motors, self.n_sensors
        self.C[robot] = init_scale * rng.standard_normal((m, n))
        self.A[robot] = init_scale * rng.standard_normal((n, m))
        for name in ("H", "B", "x_prev", "y_prev", "xi"):
            getattr(self, name)[robot] = 0.0
        self.error[robot] = 0.0
        self.has_prev[robot] = 0

    def is_finite(self, robot: int) -> bool:
        """True when no learning state of ``robot`` holds NaN or Inf."""
        names = ("C", "H", "A", "B", "x_prev", "y_prev")
        return all(np.isfinite(getattr(self, name)[robot]).all() for name in names)


def clip_update(update: Array, bound: float | None) -> Array:
    """Bound every element of an update to +-bound (None leaves it as it is)."""
    return update if bound is None else np.clip(update, -bound, bound)


class HomeokineticController:
    """One robot's controller: a view into ``ControllerArrays`` plus the reference step.

    ``step(x)`` is the rule of DESIGN.md in plain numpy built on ``learning_gradients``; the
    session's compiled loop does the same arithmetic on the same arrays (tests compare them).
    """

    def __init__(
        self,
        arrays: ControllerArrays,
        robot: int,
        config: ControllerConfig,
        rng: np.random.Generator,
    ) -> None:
        self.arrays = arrays
        self.robot = robot
        self.config = config
        self.rng = rng

    # Views of this robot's state: writing through them changes the shared arrays.
    @property
    def C(self) -> Array:
        return self.arrays.C[self.robot]

    @property
    def H(self) -> Array:
        return self.arrays.H[self.robot]

    @property
    def A(self) -> Array:
        return self.arrays.A[self.robot]

    @property
    def B(self) -> Array:
        return self.arrays.B[self.robot]

    @property
    def xi(self) -> Array:
        return self.arrays.xi[self.robot]

    @property
    def error(self) -> float:
        return float(self.arrays.error[self.robot])

    @property
    def reinitialisations(self) -> int:
        return int(self.arrays.reinitialisations[self.robot])

    def response_eigenvalues(self) -> NDArray[np.complex128]:
        """Eigenvalues of R = C A (m x m), the feedback strength the paper reads."""
        return np.linalg.eigvals(self.C @ self.A).astype(np.complex128)

    def know_nothing(self) -> None:
        """Re-initialise to 'do nothing, know nothing' from this controller's generator."""
        self.arrays.know_nothing(self.robot, self.config.init_scale, self.rng)

    def step(self, x: Array) -> Array:
        """Take sensor values x_t (noise included), learn from the last step, return y_t.

        A NaN or Inf anywhere re-initialises the controller and returns zero motor values.
        """
        s, cfg = self.arrays, self.config
        r = self.robot
        if s.has_prev[r]:
            x_prev, y_prev = s.x_prev[r], s.y_prev[r]
            xi = x - (self.A @ y_prev + self.B)
            try:
                error = homeokinetic_error(self.C, self.H, self.A, x_prev, xi, cfg.regularization)
                dC, dH = learning_gradients(self.C, self.H, self.A, x_prev, xi, cfg.regularization)
            except np.linalg.LinAlgError:  # singular Q: treat like any other divergence
                return self.recover()
            self.C[...] += clip_update(cfg.eps_c * dC, cfg.update_clip)
            self.H[...] += clip_update(cfg.eps_c * dH, cfg.update_clip)
            self.A[...] += clip_update(cfg.eps_a * np.outer(xi, y_prev), cfg.model_update_clip)
            self.B[...] += clip_update(cfg.eps_a * xi, cfg.model_update_clip)
            s.xi[r] = xi
            s.error[r] = error
        y = np.tanh(self.C @ x + self.H)
        s.x_prev[r] = x
        s.y_prev[r] = y
        s.has_prev[r] = 1
        if not (s.is_finite(r) and np.isfinite(s.error[r])):
            return self.recover()
        return y.copy()

    def recover(self) -> Array:
        """The divergence guard: count it, start knowing nothing, keep the motors at rest
        (the zero motor values returned)."""
        self.arrays.reinitialisations[self.robot] += 1
        self.know_nothing()
        return np.zeros(self.arrays.n_motors)
