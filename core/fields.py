"""What a pydantic field allows, read once for every front end (the CLI's help, the GUI's
sliders): its numeric bounds and the words that state them."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, get_args, get_origin

import annotated_types
from pydantic import BaseModel
from pydantic.fields import FieldInfo


@dataclass(frozen=True)
class Bounds:
    """A field's numeric range; an open end is infinite."""

    low: float = -math.inf
    high: float = math.inf
    low_inclusive: bool = True
    high_inclusive: bool = True


def field_bounds(field: FieldInfo) -> Bounds:
    """The bounds of a field from its ge/gt/le/lt constraints."""
    low, high, low_inclusive, high_inclusive = -math.inf, math.inf, True, True
    for constraint in field.metadata:
        if isinstance(constraint, annotated_types.Ge):
            low, low_inclusive = float(constraint.ge), True  # type: ignore[arg-type]
        elif isinstance(constraint, annotated_types.Gt):
            low, low_inclusive = float(constraint.gt), False  # type: ignore[arg-type]
        if isinstance(constraint, annotated_types.Le):
            high, high_inclusive = float(constraint.le), True  # type: ignore[arg-type]
        elif isinstance(constraint, annotated_types.Lt):
            high, high_inclusive = float(constraint.lt), False  # type: ignore[arg-type]
    return Bounds(low, high, low_inclusive, high_inclusive)


def field_range(model: type[BaseModel], name: str) -> tuple[float, float]:
    """The (lowest, highest) value of field ``name`` of ``model``: a slider's two ends."""
    bounds = field_bounds(model.model_fields[name])
    return bounds.low, bounds.high


def number(value: float) -> str:
    """A bound as written in the config: 1.0 as 1, 0.02 as 0.02."""
    return str(int(value)) if float(value).is_integer() else str(value)


def choices(field: FieldInfo) -> tuple[str, ...]:
    """The values a Literal field allows, or () for any other field."""
    if get_origin(field.annotation) is Literal:
        return tuple(map(str, get_args(field.annotation)))
    return ()


def range_words(field: FieldInfo) -> str:
    """A field's numeric range in words: "0 <= value <= 1", "value > 0", or "" unbounded."""
    bounds = field_bounds(field)
    low = "" if bounds.low == -math.inf else (
        f"{number(bounds.low)} {'<=' if bounds.low_inclusive else '<'} ")  # fmt: skip
    high = "" if bounds.high == math.inf else (
        f" {'<=' if bounds.high_inclusive else '<'} {number(bounds.high)}")  # fmt: skip
    return f"{low}value{high}" if low or high else ""
