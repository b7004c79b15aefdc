"""One rule's C step on one robot's row of ``ControllerArrays``, outside the closed loop.

Tests hold each rule's C step against its numpy reference with this; the loop itself builds
the same ``ltrRuleIO`` in C for every robot and step.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from letitroll.core.controllers.arrays import ControllerArrays
from letitroll.core.controllers.registry import RULES
from letitroll.core.loop.closed_loop import rule_parameters
from letitroll.core.loop.native import ffi, lib, pointer


class RuleStepper:
    """Calls ``config``'s C step on robot ``robot`` of ``arrays``, as the loop would: it
    learns, writes y, xi and E; afterwards x, y become the last step (as the loop keeps them)."""

    def __init__(self, config: Any, arrays: ControllerArrays, robot: int = 0) -> None:
        self.config, self.arrays, self.robot = config, arrays, robot
        rule = RULES[config.rule]
        n, m = arrays.n_sensors, arrays.n_motors
        self.params = rule_parameters(config)
        self.step_function = getattr(lib, rule.c_step)
        self.draws_per_step = rule.draws(n, m)
        self.y = np.zeros(m)
        self._x = np.zeros(n)
        self._draws = np.zeros(max(1, self.draws_per_step))
        self._state = np.zeros(max(1, arrays.rule_state.shape[1]))

    def step(self, x: NDArray[np.float64], draws: NDArray[np.float64] | None = None) -> int:
        """One step with sensor values ``x`` and the rule's extra standard normal draws;
        returns the step's status (``lib.LTR_STEP_OK`` when it learnt and is finite)."""
        a, r = self.arrays, self.robot
        n, m = a.n_sensors, a.n_motors
        self._x[:] = x
        if draws is not None:
            self._draws[: len(draws)] = draws
        width = a.rule_state.shape[1]
        self._state[:width] = a.rule_state[r]
        rows = {name: np.ascontiguousarray(getattr(a, name)[r]) for name in ("C", "H", "A", "B")}
        x_prev, y_prev = a.x_prev[r].copy(), a.y_prev[r].copy()
        xi, error = a.xi[r].copy(), np.array([a.error[r]])
        io = ffi.new("ltrRuleIO *")
        io.n, io.m = n, m
        for name, value in rows.items():
            setattr(io, name, pointer(value))
        io.x_prev, io.y_prev, io.has_prev = pointer(x_prev), pointer(y_prev), int(a.has_prev[r])
        io.x, io.draws, io.state = pointer(self._x), pointer(self._draws), pointer(self._state)
        io.params = self.params
        io.y, io.xi, io.error = pointer(self.y), pointer(xi), pointer(error)
        status = int(self.step_function(io))
        for name, value in rows.items():
            getattr(a, name)[r] = value
        a.rule_state[r] = self._state[:width]
        a.xi[r], a.error[r] = xi, error[0]
        a.x_prev[r], a.y_prev[r], a.has_prev[r] = self._x, self.y, 1
        return status
