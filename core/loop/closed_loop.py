"""One run's closed loop as the C library sees it: an ``ltrLoop`` filled from a session.

The C structs are declared once, in ``loop.h``; this module fills them by field name from the
session's configs and arrays (``ControllerArrays`` for ``ltrLearning``, ``Trajectory`` for
``ltrRows``), and checks at import that the two lists of names agree. The arrays stay owned
by the session: the struct holds pointers into them, valid while ``LoopStruct`` keeps them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from ..config import MAX_SENSORS, N_MOTORS, SENSOR_KINDS, SessionConfig
from ..controllers.arrays import ControllerArrays
from ..controllers.registry import ALL_RULES, RULES
from ..controllers.rule import Rule
from ..world.build import World
from . import servo
from .native import REBUILD, ffi, lib, pointer, struct_fields
from .recorder import Trajectory

# What the bench's log of a run's physics inputs holds per physics step (ltrLoop.input_log).
INPUTS = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_XFRC_APPLIED


def c_sensor_codes() -> dict[str, int]:
    """Each sensor kind's code in loop.h (LTR_SENSORS_<KIND>, '+' as '_'); an import error
    when loop.h and config.py's SENSOR_KINDS name other kinds, or the loop's stack buffers
    (LTR_MAX_SENSORS, LTR_MAX_MOTORS) differ from the config's bounds."""
    names = {kind: "LTR_SENSORS_" + kind.upper().replace("+", "_") for kind in SENSOR_KINDS}
    in_c = {name for name in dir(lib) if name.startswith("LTR_SENSORS_")}
    if in_c != set(names.values()):
        raise ImportError(f"loop.h names the sensor kinds {sorted(in_c)}, config.py {SENSOR_KINDS}")
    if (int(lib.LTR_MAX_SENSORS), int(lib.LTR_MAX_MOTORS)) != (MAX_SENSORS, N_MOTORS):
        raise ImportError(
            f"loop.h sizes its buffers for {lib.LTR_MAX_SENSORS} sensors and {lib.LTR_MAX_MOTORS}"
            f" motors, config.py for {MAX_SENSORS} and {N_MOTORS}: {REBUILD}"
        )
    return {kind: int(getattr(lib, name)) for kind, name in names.items()}


SENSOR_CODES = c_sensor_codes()
AXIS_READINGS = {"z_projection": lib.LTR_AXIS_Z_PROJECTION, "z_axis": lib.LTR_AXIS_Z_AXIS}
SERVO_KINDS = {"pid2007": lib.LTR_SERVO_PID_2007, "pid2005": lib.LTR_SERVO_PID_2005}
# The IR values' order (SensorConfig.ir_order) as rays of x+, x-, y+, y-, z+, z- (robot.py).
IR_ORDERS = {"ours": (0, 1, 2, 3, 4, 5), "lpzrobots": (2, 3, 1, 0, 5, 4)}  # y+ y- x- x+ z- z+


def _check_same_fields(ctype: str, python_fields: Sequence[str]) -> None:
    """Fail at import when a C struct and the Python dataclass it mirrors name other fields."""
    c_fields = struct_fields(ctype)
    if tuple(c_fields) != tuple(python_fields):
        raise ImportError(f"{ctype} has fields {c_fields}, Python has {tuple(python_fields)}")


_check_same_fields("ltrLearning", [f.name for f in fields(ControllerArrays)])
_check_same_fields("ltrRows", ["record_every", "capacity", *(f.name for f in fields(Trajectory))])


INTEGER_TYPES = frozenset({"int", "unsigned int", "long", "long long", "unsigned char"})


def fill(struct: Any, ctype: str, values: Mapping[str, Any], source: str) -> Any:
    """Set every field of a ``ctype`` struct from ``values`` by name; a field ``values`` does
    not give is an error naming ``source``, never a silent zero."""
    for name, field in ffi.typeof(ctype).fields:
        if name not in values:
            raise ValueError(f"{ctype}.{name} has no value from {source}")
        value = values[name]
        is_integer = field.type.kind == "primitive" and field.type.cname in INTEGER_TYPES
        setattr(struct, name, int(value) if is_integer else value)
    return struct


def native_values(config: Any) -> dict[str, float]:
    """A rule config's fields as its C parameter struct takes them: None is an infinite
    bound, booleans and integers are numbers."""
    values: dict[str, float] = {}
    for name, value in config.model_dump().items():
        if value is None:
            values[name] = math.inf
        elif isinstance(value, bool | int | float):
            values[name] = float(value)
    return values


# A frozen rule (``frozen`` in its config) runs with its ``Rule.frozen_parameters``: every rate
# that moves C, H, A, B (or, for InvertMotorNStep, S of Sox and DEP's C_u, what they are made
# from) at 0, and what moves them without a rate (Sox's damping, InvertMotorNStep's bias noise
# and rate adaptation) off. InvertMotorNStep keeps its rates in the state row: ``write_rates``
# puts 0 there.


def rule_parameters(config: Any) -> Any:
    """The C parameter struct of ``config``'s rule, filled by field name; a field the config
    (or the rule's ``native_params``) does not give is an error, not a silent zero. A frozen
    config learns nothing (``Rule.frozen_parameters``)."""
    rule = RULES[config.rule]
    values = dict(rule.native_params(config) if rule.native_params else native_values(config))
    if getattr(config, "frozen", False):
        values |= rule.frozen_parameters
    return fill(ffi.new(f"{rule.c_params} *"), rule.c_params, values, f"the {config.rule} config")


def unread_config_fields(rule: Rule) -> set[str]:
    """The config fields of ``rule`` that reach no field of its C struct and are not declared
    start-only: each would be a setting without effect in the loop."""
    if rule.native_params is not None:  # the rule maps its fields itself; its tests check it
        return set()
    declared = set(rule.config.model_fields) - {"rule", "frozen"} - rule.start_only
    return declared - set(struct_fields(rule.c_params))


def check_rules_against_c(rules: Sequence[Rule] = ALL_RULES) -> None:
    """Fail at import when a rule's config and its C struct disagree: a struct field without
    a config field (``fill`` would refuse it at run time) or a config field the struct drops."""
    for rule in rules:
        unread = unread_config_fields(rule)
        if unread:
            raise ImportError(
                f"{rule.c_params} has no field for {sorted(unread)} of the {rule.name} config "
                "(add them to its header, or to the rule's start_only)"
            )
        missing = set(struct_fields(rule.c_params)) - set(rule.config.model_fields)
        if rule.native_params is None and missing:
            raise ImportError(f"{rule.c_params} has {sorted(missing)}, no {rule.name} field")
        for name, value in rule.c_enums.items():
            if int(getattr(lib, name)) != value:
                raise ImportError(f"{name} is {getattr(lib, name)} in C, {value} in Python")
        if rule.c_constants:
            _check_constants(rule)


def _check_constants(rule: Rule) -> None:
    """Fail at import when a constant of a rule's C step differs from its Python twin (the
    upper-case name of the C struct's field in ``rule.constants``)."""
    assert rule.c_constants is not None
    function = getattr(lib, rule.c_constants)
    ctype = ffi.typeof(function).args[0].item.cname
    values = ffi.new(f"{ctype} *")
    function(values)
    for name in struct_fields(ctype):
        python = rule.constants.get(name.upper())
        if python != getattr(values, name):
            raise ImportError(
                f"{rule.name}'s {name.upper()} is {getattr(values, name)!r} in C and "
                f"{python!r} in Python: {REBUILD}, or make them agree"
            )


check_rules_against_c()


def physics_struct(config: SessionConfig, ray_groups: NDArray[np.uint8]) -> Any:
    """``ltrPhysics`` from the session's robot, sensor and timing configs."""
    s, r = config.sensors, config.robot
    values = {
        "radius": r.radius,
        "travel": r.travel,
        "motor_sign": float(r.motor_sign),
        "control_dt": config.control_dt,
        "physics_dt": config.physics_dt,
        "physics_per_control": config.control_every,
        "yaw_damping": r.yaw_damping,
        "yaw_threshold": r.yaw_damping_threshold,
        "servo_kp": r.servo_kp * r.slider_mass,  # KP scales with the mass it drives
        "servo_kd": r.servo_kd,
        "servo_ki": r.servo_ki,
        "servo_force_limit": r.servo_force_limit,
        "servo_integral_bound": servo.INTEGRAL_BOUND,
        "servo_derivative_bound": servo.DERIVATIVE_BOUND,
        "servo_kind": SERVO_KINDS[r.servo_kind],
        "servo_lowpass": r.servo_lowpass,
        "sensor_kind": SENSOR_CODES[s.kind],
        "axis_reading": AXIS_READINGS[s.axis_reading],
        "ir_range": s.ir_range * 2.0 * r.radius,  # in diameters in the config
        "ir_exponent": s.ir_exponent,
        "ir_inset": s.ir_inset,
        "ray_groups": [int(g) for g in ray_groups],
        "ir_order": list(IR_ORDERS[s.ir_order]),
        "noise_std": s.noise,
        "noise_correlation": s.noise_correlation,
    }
    return fill(ffi.new("ltrPhysics *"), "ltrPhysics", values, "the session config")[0]


def bodies_array(world: World) -> Any:
    """``ltrBody`` per robot: where its shell, joints and servos are in the model."""
    bodies = ffi.new("ltrBody[]", len(world.body_ids))
    for r, body in enumerate(bodies):
        body.body = int(world.body_ids[r])
        body.qpos_adr, body.qvel_adr = int(world.qpos_adr[r]), int(world.qvel_adr[r])
        body.ctrl_adr = [int(a) for a in world.ctrl_adr[r]]
        body.slider_qpos = [int(a) for a in world.slider_qpos[r]]
        body.slider_dof = [int(a) for a in world.slider_dof[r]]
    return bodies


@dataclass
class LoopInputs:
    """What one call of the loop reads and writes besides MuJoCo's data."""

    step_count: int
    servo: NDArray[np.float64]  # (R, 3, servo state)
    white: NDArray[np.float64]  # (steps, R, per_robot) for this call
    noise_state: NDArray[np.float64]  # (R, n)
    arrays: ControllerArrays
    rows: Trajectory
    record_every: int
    diverged: NDArray[np.uint8]  # (R,) out


@dataclass
class LoopStruct:
    """An ``ltrLoop`` and everything its pointers point into, kept alive together."""

    loop: Any  # cdata ltrLoop *
    inputs: LoopInputs  # the arrays it reads and writes
    keep: list[Any]  # the cffi objects its fields point into

    @property
    def steps_done(self) -> int:
        return int(self.loop.steps_done)

    @property
    def rows_recorded(self) -> int:
        return int(self.loop.rows_recorded)


def build_loop(
    physics: Any, bodies: Any, rules: Sequence[tuple[Any, Any]], inputs: LoopInputs
) -> LoopStruct:
    """Fill an ``ltrLoop`` for one run of the loop over ``inputs``; ``rules`` holds each
    robot's (rule config, C parameter struct)."""
    arrays = inputs.arrays
    loop = ffi.new("ltrLoop *")
    loop.robots, loop.n, loop.m = arrays.robots, arrays.n_sensors, arrays.n_motors
    loop.rule_state_width = arrays.rule_state.shape[1]
    loop.step_count = inputs.step_count
    loop.physics = physics
    loop.bodies = bodies
    keep: list[Any] = [bodies]
    loop.servo = pointer(inputs.servo)
    loop.noise.white = pointer(inputs.white)
    loop.noise.per_robot = inputs.white.shape[2]
    loop.noise.state = pointer(inputs.noise_state)
    for field in fields(ControllerArrays):
        value = getattr(arrays, field.name)
        if value.size == 0:  # a zero-width rule state: a valid pointer nobody reads
            value = np.zeros(1)
            keep.append(value)
        setattr(loop.learning, field.name, pointer(value))
    rule_array = ffi.new("ltrRule[]", len(rules))
    for entry, (rule_config, params) in zip(rule_array, rules, strict=True):
        rule = RULES[rule_config.rule]
        entry.step = getattr(lib, rule.c_step)
        entry.params = params
        keep.append(params)
    loop.rules = rule_array
    keep.append(rule_array)
    rows = inputs.rows
    loop.rows.record_every = inputs.record_every
    loop.rows.capacity = len(rows.t)
    for field in fields(Trajectory):
        setattr(loop.rows, field.name, pointer(getattr(rows, field.name)))
    loop.diverged = pointer(inputs.diverged)
    return LoopStruct(loop, inputs, keep)


def model_pointer(model: mujoco.MjModel) -> Any:
    """MuJoCo's own mjModel* behind a Python MjModel."""
    return ffi.cast("mjModel *", model._address)


def data_pointer(data: mujoco.MjData) -> Any:
    """MuJoCo's own mjData* behind a Python MjData."""
    return ffi.cast("mjData *", data._address)
