"""InvertMotorNStep's numpy reference: the state of one controller, the reference step (the
specification the C step is tested against), the flat row the compiled loop keeps per robot,
and the controller a session drives.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .arrays import CompiledRuleController
from .invertmotornstep_config import InvertMotorNStepConfig
from .invertmotornstep_maths import (
    INITIAL_REINFORCE_FACTOR,
    XI_AVG_INIT,
    XI_AVG_RATE,
    XI_GUARD_FACTOR,
    adapt_eps_a,
    adapt_eps_c,
    backprop_model_error,
    controller_output,
    controller_update,
    model_error,
    model_update,
    relative_error_scaling,
)
from .rule import RuleIO

Array = NDArray[np.float64]


@dataclass
class InvertMotorNStepState:
    """One controller's state; ring buffers are indexed by t % buffersize."""

    C: Array  # (m, n) controller
    H: Array  # (m,) controller bias
    A: Array  # (n, m) forward model
    B: Array  # (n,) forward model bias
    x_buf: Array  # (bs, n) sensor values
    y_buf: Array  # (bs, m) motor values
    eta_buf: Array  # (bs, m) motor-space errors; slot t - 1 holds the one computed at t
    t: int  # steps done
    xi_norm_avg: float  # running mean of |xi|^2 (the model's guard)
    eps_c: float  # controller learning rate, as adapted
    eps_a: float  # model learning rate, as adapted
    reinforce_factor: float  # 0 until the first learning step, then 1
    xi: Array  # (n,) model error of the last learning step
    v: Array  # (m,) v of the last summand of the last learning step
    xi_norm: float  # |xi|^2 of the last learning step
    pain: bool  # the guard blocked the model in the last learning step

    @property
    def n(self) -> int:
        """Number of sensors."""
        return self.C.shape[1]

    @property
    def m(self) -> int:
        """Number of motors."""
        return self.C.shape[0]

    @property
    def E(self) -> float:
        """|v|^2 of the last learning step, the source's diagnostic E."""
        return float(self.v @ self.v)

    def copy(self) -> InvertMotorNStepState:
        """A deep copy, arrays included."""
        return copy.deepcopy(self)


def init_state(config: InvertMotorNStepConfig, n: int, m: int) -> InvertMotorNStepState:
    """'Know nothing': C = c_init * I (rectangular), A = I, H = B = 0, empty buffers."""
    if n < m:
        raise ValueError("InvertMotorNStep needs at least as many sensors as motors")
    bs = config.buffersize
    return InvertMotorNStepState(
        C=config.c_init * np.eye(m, n),
        H=np.zeros(m),
        A=np.eye(n, m),
        B=np.zeros(n),
        x_buf=np.zeros((bs, n)),
        y_buf=np.zeros((bs, m)),
        eta_buf=np.zeros((bs, m)),
        t=0,
        xi_norm_avg=XI_AVG_INIT,
        eps_c=0.0 if config.frozen else config.eps_c,  # frozen: no rate to adapt from
        eps_a=0.0 if config.frozen else config.eps_a,
        reinforce_factor=INITIAL_REINFORCE_FACTOR,
        xi=np.zeros(n),
        v=np.zeros(m),
        xi_norm=0.0,
        pain=False,
    )


def step(
    state: InvertMotorNStepState, config: InvertMotorNStepConfig, x: Array, u_b: Array
) -> Array:
    """One control step in place, in the order of the module docstring; returns y_t.

    u_b (n,) are uniform draws in [-1, 1) for the model-bias noise (used only when the model
    learns and noise_b > 0).
    """
    bs, t = config.buffersize, state.t
    x = np.asarray(x, dtype=float)
    state.x_buf[t % bs] = x
    y = controller_output(state.C, state.H, x)
    state.y_buf[t % bs] = y

    if t > bs:
        y_prev = state.y_buf[(t - 1) % bs]
        xi = model_error(state.A, state.B, x, y_prev)
        xi_norm = float(xi @ xi)
        state.xi[:] = xi
        state.xi_norm = xi_norm

        eta = backprop_model_error(state.A, xi, config.eta_clip)
        if config.relative_e:
            eta = relative_error_scaling(eta, y)
        state.eta_buf[(t - 1) % bs] = eta

        past = [(t - s) % bs for s in range(1, config.steps + 1)]
        dC, dH, v = controller_update(
            state.C,
            state.H,
            state.A,
            state.x_buf[past],
            state.eta_buf[past],
            state.eps_c,
            state.reinforce_factor,
            loga=(config.loga_e & 1) != 0,
            root=(config.root_e & 1) != 0,
        )
        state.reinforce_factor = 1.0
        if config.adapt_rate > 0:
            state.eps_c = adapt_eps_c(
                state.eps_c, state.C, dC, dH, config.adapt_rate, config.nom_update
            )
        state.C += np.clip(dC, -config.clip_c, config.clip_c)
        state.H += np.clip(dH, -config.clip_h, config.clip_h)
        state.v[:] = v

        state.xi_norm_avg = (1.0 - XI_AVG_RATE) * state.xi_norm_avg + XI_AVG_RATE * xi_norm
        state.pain = xi_norm > XI_GUARD_FACTOR * state.xi_norm_avg
        if not state.pain:
            if config.noise_b > 0:
                b_noise = config.noise_b * np.asarray(u_b, dtype=float)
            else:
                b_noise = np.zeros(state.n)
            dA, dB = model_update(
                xi,
                y_prev,
                state.eps_a,
                config.factor_b,
                b_noise,
                loga=(config.loga_e & 2) != 0,
                root=(config.root_e & 2) != 0,
            )
            if config.adapt_rate != 0:
                state.eps_a = adapt_eps_a(state.eps_a, state.A, dA, config.adapt_rate)
            state.A += np.clip(dA, -config.clip_a, config.clip_a)
            state.B += np.clip(dB, -config.clip_b, config.clip_b)

    state.t = t + 1
    return y.copy()


# The row's scalars, in their order: they come first, so they sit at the same place whatever
# n, m and the buffer size (invertmotornstep.c names them ROW_*).
SCALARS = ("t", "xi_norm_avg", "eps_c", "eps_a", "reinforce_factor", "xi_norm", "pain")


def row_layout(n: int, m: int, buffersize: int) -> dict[str, tuple[slice, tuple[int, ...]]]:
    """The one definition of a robot's row: each state field's slice and shape, in order
    (the scalars, then v, then the ring buffers row-major). The C step mirrors it (its
    ``layout``); the tests compare rows written by both."""
    shapes: dict[str, tuple[int, ...]] = dict.fromkeys(SCALARS, ())
    shapes |= {"v": (m,), "x_buf": (buffersize, n), "y_buf": (buffersize, m),
               "eta_buf": (buffersize, m)}  # fmt: skip
    layout, start = {}, 0
    for name, shape in shapes.items():
        size = int(np.prod(shape)) if shape else 1
        layout[name] = (slice(start, start + size), shape)
        start += size
    return layout


def state_size(n: int, m: int, config: InvertMotorNStepConfig) -> int:
    """Length of one robot's state row."""
    return max(part.stop for part, _ in row_layout(n, m, config.buffersize).values())


def pack_state(state: InvertMotorNStepState, out_row: Array) -> None:
    """Write everything but C, H, A, B (the loop's shared arrays) and xi into ``out_row``."""
    out_row[...] = 0.0
    for name, (part, _) in row_layout(state.n, state.m, state.x_buf.shape[0]).items():
        out_row[part] = np.ravel(np.asarray(getattr(state, name), dtype=float))


def unpack_state(
    C: Array,
    H: Array,
    A: Array,
    B: Array,
    row: Array,
    n: int,
    m: int,
    config: InvertMotorNStepConfig,
    xi: Array | None = None,
) -> InvertMotorNStepState:
    """A state (copies) from the loop's arrays; xi, not kept in the row, defaults to zeros."""
    fields: dict[str, object] = {}
    for name, (part, shape) in row_layout(n, m, config.buffersize).items():
        fields[name] = row[part].reshape(shape).copy() if shape else float(row[part][0])
    fields["t"] = int(fields["t"])  # type: ignore[arg-type]
    fields["pain"] = fields["pain"] != 0.0
    return InvertMotorNStepState(
        C=np.array(C, dtype=float),
        H=np.array(H, dtype=float),
        A=np.array(A, dtype=float),
        B=np.array(B, dtype=float),
        xi=np.zeros(n) if xi is None else np.array(xi, dtype=float),
        **fields,  # type: ignore[arg-type]
    )


def know_nothing(
    C: Array, H: Array, A: Array, B: Array, row: Array, config: InvertMotorNStepConfig
) -> None:
    """Reset in place to ``init_state``: C = c_init I, A = I, H = B = 0, empty history."""
    m, n = C.shape
    pack_state(init_state(config, n, m), row)
    C[...] = config.c_init * np.eye(m, n)
    A[...] = np.eye(n, m)
    H[...] = 0.0
    B[...] = 0.0


def uniform_from_normal(draws: Array) -> Array:
    """The uniform values in [-1, 1) the step makes of standard normal draws: erf(d / sqrt 2),
    as the C step does."""
    return np.array([math.erf(d / math.sqrt(2.0)) for d in draws])


def reference_step(io: RuleIO, config: InvertMotorNStepConfig) -> None:
    """``step`` on the loop's arrays and row, as the C step takes them (``RuleIO``)."""
    m, n = io.C.shape
    state = unpack_state(io.C, io.H, io.A, io.B, io.state, n, m, config, io.xi)
    io.y[...] = step(state, config, io.x, uniform_from_normal(io.draws[:n]))
    for name in ("C", "H", "A", "B", "xi"):
        getattr(io, name)[...] = getattr(state, name)
    io.error[...] = state.E
    pack_state(state, io.state)


def write_rates(row: Array, n: int, m: int, config: InvertMotorNStepConfig) -> None:
    """Put the config's eps_c, eps_a into the row: a live change, overriding any adaptation."""
    layout = row_layout(n, m, config.buffersize)
    row[layout["eps_c"][0]] = 0.0 if config.frozen else config.eps_c
    row[layout["eps_a"][0]] = 0.0 if config.frozen else config.eps_a


class InvertMotorNStepController(CompiledRuleController):
    """One robot's InvertMotorNStep as a session drives it outside the compiled loop."""

    start = staticmethod(know_nothing)

    def configure(self, config: InvertMotorNStepConfig) -> None:
        """Take a changed config: new eps_c, eps_a replace the adapted ones (as the source's
        parameter setter does); everything else is read from the config at every step."""
        super().configure(config)
        a = self.arrays
        write_rates(a.rule_state[self.robot], a.n_sensors, a.n_motors, config)
