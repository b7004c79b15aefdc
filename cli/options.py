"""An argparse adapter for pydantic: each flag's help, default and range come from one field,
and a value the field refuses is one line naming the flag."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, TypeVar, get_args

from pydantic import BaseModel, ValidationError
from pydantic.fields import FieldInfo

from ..core.errors import first_error_line
from ..core.fields import choices, range_words
from .parsing import GIVEN, Given, HelpFormatter, OneLineParser, UserError, given_flags

__all__ = ["GIVEN", "Given", "HelpFormatter", "OneLineParser", "UserError", "given_flags"]

M = TypeVar("M", bound=BaseModel)


@dataclass(frozen=True)
class Option:
    """A flag whose help, default and range come from one pydantic field."""

    flag: str
    model: type[BaseModel]
    path: tuple[str, ...]
    each: tuple[str, ...] | None = None  # a comma list: its items feed the field at this path
    each_model: type[BaseModel] | None = None  # ... of this model

    @property
    def dest(self) -> str:
        """The attribute argparse stores the value in."""
        return self.flag.removeprefix("--").replace("-", "_")

    @property
    def field(self) -> FieldInfo:
        """The pydantic field behind the flag (in a union of models, the first member's)."""
        return fields_at(self.model, self.path)[0][1]


def member_models(annotation: object) -> list[type[BaseModel]]:
    """The pydantic models an annotation allows: itself, or the members of a (tagged) union."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [model for arg in get_args(annotation) for model in member_models(arg)]


def fields_at(
    model: type[BaseModel], path: tuple[str, ...]
) -> list[tuple[type[BaseModel], FieldInfo]]:
    """Every (model, field) at ``path``, walking into sub-models: one, or in a union of models
    (the learning rules) one for each member that has the field, in the union's order."""
    found = [(model, model.model_fields[path[0]])]
    for name in path[1:]:
        found = [
            (member, member.model_fields[name])
            for _, field in found
            for member in member_models(field.annotation)
            if name in member.model_fields
        ]
        if not found:
            raise TypeError(f"{'.'.join(path)}: no model of {model.__name__} has {name}")
    return found


def rule_name(model: type[BaseModel]) -> str:
    """The name a rule's config model gives itself in its ``rule`` field."""
    return str(model.model_fields["rule"].default)


def allowed(model: type[BaseModel], path: tuple[str, ...]) -> str:
    """The values the field at ``path`` allows, as help text; where the members of a union
    differ (the rules' eps_C), each range with the rules it belongs to."""
    found = fields_at(model, path)
    if named := choices(found[0][1]):
        return f"Choices: {', '.join(named)}."
    words = {member: range_words(field) for member, field in found}
    if len(set(words.values())) == 1:
        text = next(iter(words.values()))
        return f"Range: {text}." if text else ""
    groups: dict[str, list[str]] = {}
    for member, text in words.items():
        groups.setdefault(text, []).append(rule_name(member))
    return (
        "Range: "
        + "; ".join(f"{text} ({', '.join(rules)})" for text, rules in groups.items())
        + "."
    )


def field_type(field: FieldInfo) -> type:
    """The argparse type of a plain field (int, float or str)."""
    kinds = (field.annotation, *get_args(field.annotation))
    return next((kind for kind in (int, float) if kind in kinds), str)


def escape(text: str) -> str:
    """Help text safe from argparse's %-formatting."""
    return text.replace("%", "%%")


def add_options(
    parser: argparse.ArgumentParser, options: Sequence[Option], default_rule: str
) -> None:
    """One argument per option, its help, default and range taken from its field."""
    for option in options:
        field = option.field
        default = field.get_default(call_default_factory=True)
        if option.each:  # a comma list, its items checked by the field they feed
            assert option.each_model is not None
            text = f"{field.description} Comma-separated. {allowed(option.each_model, option.each)}"
            parser.add_argument(
                option.flag, default=",".join(map(str, default)), help=escape(text), action=Given
            )
            continue
        text = f"{field.description} {allowed(option.model, option.path)}"
        if option.path[0] == "controller":  # each rule has its own defaults: set only if given
            text += f" Default: the rule's ({default} for {default_rule})."
            default = None
        if field.annotation is bool:  # a switch: given is True, not given leaves the field
            parser.add_argument(
                option.flag, action=Given, nargs=0, const=True, default=None, help=escape(text)
            )
            continue
        parser.add_argument(
            option.flag, type=field_type(field), default=default, help=escape(text), action=Given
        )


def flag_names(options: Sequence[Option]) -> dict[tuple[str, ...], str]:
    """Field path to flag, to name the flag in a validation error."""
    return {option.path: option.flag for option in options}


def validated(model: type[M], options: Sequence[Option], args: argparse.Namespace) -> M:
    """The model built from the options of ``model``; a bad value is a UserError naming its flag."""
    data: dict[str, Any] = {}
    for option in options:
        if option.model is model:
            *parents, leaf = option.path
            node = data
            for name in parents:
                node = node.setdefault(name, {})
            node[leaf] = getattr(args, option.dest)
    try:
        return model.model_validate(data)
    except ValidationError as error:
        raise UserError(first_error_line(error, flag_names(options))) from None


def comma_list(text: str, kind: type, flag: str) -> list[Any]:
    """'0.1,0.3' to [0.1, 0.3], with one clear line when an item does not parse."""
    try:
        return [kind(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise UserError(f"{flag} {text!r}: give comma-separated {kind.__name__} values") from None
