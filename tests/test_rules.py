"""Every registered rule, one test each: its C step against its reference, its learning steps
against the gradients of the errors they descend, its config against its C struct both ways,
its snapshot round trip; and a rule registered from here (a sixth, test-only one) is picked up
by what the registry derives."""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import fields, replace

import numpy as np
import pytest
from pydantic import BaseModel, ConfigDict, Field, TypeAdapter

from letitroll.core.config import SessionConfig, rule_config_union
from letitroll.core.controllers.arrays import CompiledRuleController, ControllerArrays
from letitroll.core.controllers.registry import (
    ALL_RULES,
    RULE_NAMES,
    RULES,
    rule_help,
    rules_by_name,
)
from letitroll.core.controllers.rule import Descent, Rule, RuleIO
from letitroll.core.loop.closed_loop import (
    check_rules_against_c,
    rule_parameters,
    unread_config_fields,
)
from letitroll.core.loop.native import ffi, lib, struct_fields
from letitroll.core.session.session import Session
from letitroll.core.snapshot import read_snapshot, write_snapshot
from tests.rule_step import RuleStepper
from tests.signals import smooth_walk

M = 3
STEPS = 300
# One step from the same state: the two differ only in rounding, about eps x cond of what the
# step solves (Q for the paper's rule, L for Sox, A^T A for InvertMotorNStep); at the
# registered presets and n <= 6 those stay below 1e4 (the rules' own tests measure them), so
# 1e-10 is ample and still 1e6 below what a wrong field, sign or order moves (>= 1e-4).
CLOSE = {"rtol": 1e-10, "atol": 1e-10}
PRESETS = [(rule.name, preset) for rule in ALL_RULES for preset in ("default", *rule.presets)]


def started(rule: Rule, config: BaseModel, n: int) -> ControllerArrays:
    """One robot's arrays after the rule's own start, as a session lays them out."""
    arrays = ControllerArrays.zeros(1, n, M, rule.state_size(n, M, config))
    rule.controller(arrays, 0, config, np.random.default_rng(7)).know_nothing()
    return arrays


def copy_into(target: ControllerArrays, source: ControllerArrays) -> None:
    for field in fields(ControllerArrays):
        getattr(target, field.name)[...] = getattr(source, field.name)


@pytest.mark.parametrize("n", [3, 6])
@pytest.mark.parametrize(("name", "preset"), PRESETS)
def test_the_c_step_is_the_reference_step(name: str, preset: str, n: int) -> None:
    """Each of 300 steps, taken by both from the reference's state: y, xi, E, C, H, A, B and
    the state row agree."""
    rule = RULES[name]
    config = (rule.config if preset == "default" else rule.presets[preset])()
    reference = started(rule, config, n)
    compiled = started(rule, config, n)
    stepper = RuleStepper(config, compiled)
    rng = np.random.default_rng(n)
    xs = smooth_walk(rng, n, STEPS)
    draws = rng.standard_normal((STEPS, max(1, rule.draws(n, M))))
    start = reference.C.copy(), reference.rule_state.copy()
    for t in range(STEPS):
        copy_into(compiled, reference)
        assert stepper.step(xs[t], draws[t]) == lib.LTR_STEP_OK
        io = RuleIO.of_robot(reference, 0, xs[t], draws[t])
        rule.reference(io, config)
        reference.x_prev[0], reference.y_prev[0], reference.has_prev[0] = xs[t], io.y, 1
        np.testing.assert_allclose(stepper.y, io.y, **CLOSE, err_msg=f"y at step {t}")
        for field in fields(ControllerArrays):
            mine, theirs = getattr(compiled, field.name), getattr(reference, field.name)
            np.testing.assert_allclose(mine, theirs, **CLOSE, err_msg=f"{field.name} at {t}")
    moved = not np.array_equal(reference.C, start[0]) or not np.array_equal(
        reference.rule_state, start[1]
    )
    assert moved, f"{name} neither learnt nor moved its state in {STEPS} steps"


# The gradient checks. A five-point central difference with step h is off by about
# h^4 |f^(5)| (truncation) plus eps |E| / h (rounding); both grow with the conditioning of
# what the error solves (Q, L L^T, R R^T), so no one fixed tolerance suits every rule and
# point. The difference is taken at h and h/2 instead: their gap bounds the error of the
# finer one, and the step must agree with it to within ten times that gap, plus 1e-9
# relative for the rounding of the step's own solve (eps x cond, cond below 1e4 here). A
# wrong term, sign or factor moves the step by 1e-3 or more, relative; the check asserts that
# its difference is fine enough to see that (gap below 1e-4 relative).
STEP_H = 1e-3
DESCENTS = [
    pytest.param(rule, descent, id=f"{rule.name}-{descent.what.replace(' ', '_')}")
    for rule in ALL_RULES
    for descent in rule.descents
]


def five_point_gradient(f: Callable[[np.ndarray], float], P: np.ndarray, h: float) -> np.ndarray:
    """dF/dP by central five-point differences, element by element (fourth order in h)."""
    gradient = np.zeros_like(P)
    for index in np.ndindex(P.shape):
        values = []
        for offset in (2, 1, -1, -2):
            moved = P.copy()
            moved[index] += offset * h
            values.append(f(moved))
        far_up, up, down, far_down = values
        gradient[index] = (-far_up + 8 * up - 8 * down + far_down) / (12 * h)
    return gradient


@pytest.mark.parametrize("rule", [rule for rule in ALL_RULES if rule.learns], ids=lambda r: r.name)
def test_every_learning_rule_names_what_it_descends_or_why_nothing(rule: Rule) -> None:
    assert bool(rule.descents) != bool(rule.no_descent_because), rule.name


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("n", [3, 6])
@pytest.mark.parametrize(("rule", "descent"), DESCENTS)
def test_each_learning_step_goes_down_the_gradient_of_its_error(
    rule: Rule, descent: Descent, n: int, seed: int
) -> None:
    """One reference step moves each learnt array by -rate/2 times the gradient of the error
    the rule says it descends (and the C step is the reference step: the first test)."""
    config = descent.config()
    start = descent.sample(np.random.default_rng(seed), n, M, config)
    stepped = copy.deepcopy(start)
    rule.reference(stepped, config)
    for name in descent.learnt:
        move = (getattr(stepped, name) - getattr(start, name)) / descent.rate

        def error_at(value: np.ndarray, name: str = name) -> float:
            inputs = copy.deepcopy(start)
            getattr(inputs, name)[...] = value
            return descent.error(inputs, config)

        coarse, fine = (five_point_gradient(error_at, getattr(start, name), h)
                        for h in (STEP_H, STEP_H / 2))  # fmt: skip
        expected = -0.5 * fine
        scale = float(np.linalg.norm(expected))
        trust = float(np.linalg.norm(coarse - fine))
        what = f"{rule.name} {descent.what}, d{name}"
        assert scale > 0 and trust <= 1e-4 * scale, f"{what}: the difference cannot judge"
        gap = float(np.linalg.norm(move - expected))
        assert gap <= 10 * trust + 1e-9 * scale, f"{what}: off by {gap / scale:.2e} relative"


@pytest.mark.parametrize(("name", "preset"), PRESETS)
def test_every_config_field_reaches_the_c_struct_and_every_struct_field_has_a_value(
    name: str, preset: str
) -> None:
    """Both ways: ``fill`` refuses a struct field without a value (so the parameters build);
    each config field the rule does not declare start-only changes the struct when changed."""
    rule = RULES[name]
    config = (rule.config if preset == "default" else rule.presets[preset])()
    params = rule_parameters(config)
    assert unread_config_fields(rule) == set()
    before = {field: getattr(params, field) for field in struct_fields(rule.c_params)}
    for field in type(config).model_fields:
        if field in {"rule", "frozen"} | rule.start_only:
            continue
        value = getattr(config, field)
        changed = config.model_copy(update={field: other_value(value)})
        after = rule_parameters(changed)
        moved = [f for f, v in before.items() if getattr(after, f) != v]
        assert moved, f"{name}.{field} changed and the C struct {rule.c_params} did not"


def other_value(value: object) -> object:
    """A value other than ``value`` (not validated: only the struct's filling reads it)."""
    if isinstance(value, bool):
        return not value
    if value is None:
        return 0.5
    if isinstance(value, int):
        return value + 1
    assert isinstance(value, float)
    return value * 0.5 if value else 0.25


@pytest.mark.parametrize("name", RULE_NAMES)
def test_a_snapshot_of_every_rule_resumes_to_the_bit(tmp_path, name: str) -> None:
    config = SessionConfig(seed=4, controller=RULES[name].config())
    session = Session(config)
    session.run(3.0)
    path = tmp_path / "s.json"
    write_snapshot(session.snapshot(), path)
    resumed = Session.from_snapshot(read_snapshot(path))
    assert resumed.config.controller == config.controller
    session.advance(150)
    resumed.advance(150)
    assert np.array_equal(session.data.qpos, resumed.data.qpos)
    for field in fields(ControllerArrays):
        assert np.array_equal(
            getattr(session.arrays, field.name), getattr(resumed.arrays, field.name)
        )


# A sixth rule, registered from the test alone: what a new rule would add besides its C files.
class HoldConfig(BaseModel):
    """Holds every motor at one value."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)
    rule: str = Field(default="hold", description="Hold: every motor at one value.")
    frozen: bool = Field(default=False, description="Nothing to learn.")
    value: float = Field(default=0.5, ge=-1.0, le=1.0, description="The motors' value.")


def hold_step(io: RuleIO, config: HoldConfig) -> None:
    io.y[...] = config.value


class HoldController(CompiledRuleController):
    start = staticmethod(lambda C, H, A, B, row, config: None)


HOLD = Rule(
    name="hold",
    summary="a test's rule that holds its motors",
    config=HoldConfig,
    reference=hold_step,
    c_step="ltr_hold_step",
    c_params="ltrHoldParams",
    controller=HoldController,
    learns=False,
)


def test_a_rule_registered_from_a_test_is_in_everything_the_registry_derives() -> None:
    rules = (*ALL_RULES, HOLD)
    assert list(rules_by_name(rules)) == [*RULE_NAMES, "hold"]
    union = TypeAdapter(rule_config_union(rules))
    held = union.validate_python({"rule": "hold", "value": -0.25})
    assert isinstance(held, HoldConfig) and held.value == -0.25
    assert isinstance(union.validate_python({}), RULES["homeokinetic"].config)  # old snapshots
    assert "hold a test's rule that holds its motors" in rule_help(rules=rules)
    with pytest.raises(ImportError, match="two rules"):
        rules_by_name((*rules, HOLD))


@pytest.mark.parametrize("rule", [rule for rule in ALL_RULES if rule.c_constants])
def test_a_constant_that_python_and_c_state_differently_is_refused(rule: Rule) -> None:
    """Each constant a rule's C step shares with its reference is checked against it."""
    assert rule.c_constants is not None
    ctype = ffi.typeof(getattr(lib, rule.c_constants)).args[0].item.cname
    for name in (field.upper() for field in struct_fields(ctype)):
        changed = dict(rule.constants) | {name: rule.constants[name] * 1.5}
        with pytest.raises(ImportError, match=name):
            check_rules_against_c([replace(rule, constants=changed)])
    check_rules_against_c([rule])
