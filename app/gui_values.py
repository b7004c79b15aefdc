"""What a control's value means: parsers and labels for the lab's controls (no GUI state).

Each parser takes what a browser sent and returns the value the session takes, or raises a
ValueError that names what is wrong; the bounds are the pydantic field constraints.
"""

from __future__ import annotations

import math

import viser
from pydantic import BaseModel

from ..core.config import RuleConfig
from ..core.controllers.registry import RULE_NAMES, controller_config, presets
from .sim_thread import MAX_SPEED

SPEEDS = {"0.25x": 0.25, "0.5x": 0.5, "1x": 1.0, "2x": 2.0, "5x": 5.0, "10x": 10.0}
SPEEDS |= {"100x": 100.0, "as fast as it goes": MAX_SPEED}
ALL_ROBOTS = "all robots"


def describe_field(model: type[BaseModel], name: str) -> str:
    """A field's one-line description, for a control's tooltip."""
    return model.model_fields[name].description or ""


def target_labels(robots: int) -> tuple[str, ...]:
    """The choices of the Controller tab's 'Applies to': all robots, or one of them."""
    return (ALL_ROBOTS, *(f"robot {r}" for r in range(robots))) if robots > 1 else (ALL_ROBOTS,)


def speed_of(event: viser.GuiEvent) -> float:
    """The target speed a Speed choice names; a label that is no choice is a ValueError."""
    label = event.target.value
    if label not in SPEEDS:
        raise ValueError(f"unknown speed {label!r}")
    return SPEEDS[label]


def speed_label(speed: float) -> str:
    """The Speed choice for a target speed (the nearest, for a speed set another way)."""
    return min(SPEEDS, key=lambda label: abs(math.log(SPEEDS[label]) - math.log(speed))
               if math.isfinite(SPEEDS[label]) and math.isfinite(speed)
               else (0.0 if SPEEDS[label] == speed else math.inf))  # fmt: skip


def within(value: object, low: float, high: float) -> float:
    """A slider's number if it is one inside [low, high]; anything else is a ValueError."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not low <= value <= high:
        raise ValueError(f"{value!r} is not a number from {low:g} to {high:g}")
    return float(value)


def whole_number(value: object) -> int:
    """An integer from a number box or slider; NaN, infinities and fractions are ValueErrors."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{value!r} is not a number")
    if not math.isfinite(value) or value != int(value):
        raise ValueError(f"{value!r} is not a whole number")
    return int(value)


def rule_choices() -> dict[str, tuple[str, str]]:
    """Dropdown labels for every rule and its named parameter sets: label -> (rule, preset)."""
    choices: dict[str, tuple[str, str]] = {}
    for rule in RULE_NAMES:
        named = presets(rule)
        default = named["default"]()
        choices[rule] = (rule, "default")
        for preset, make in named.items():
            if preset != "default" and make() != default:
                choices[f"{rule} ({preset.replace('_', ' ')})"] = (rule, preset)
    return choices


def shown_choice(controller: RuleConfig, choices: dict[str, tuple[str, str]]) -> str:
    """The label of the preset ``controller`` equals, else of its rule."""
    rule = controller.rule
    for label, (name, preset) in choices.items():
        if name == rule and controller_config(name, preset) == controller:
            return label
    return rule
