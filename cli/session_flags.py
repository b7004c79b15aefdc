"""The flags that set a session (SessionConfig) and its learning rule, shared by run and serve."""

from __future__ import annotations

import argparse
from typing import Any

from pydantic import ValidationError

from letitroll.cli.options import Option, UserError, add_options, flag_names, validated
from letitroll.core.config import SessionConfig
from letitroll.core.controllers.registry import DEFAULT_RULE, RULE_NAMES, controller_config, presets
from letitroll.core.errors import first_error_line


def session_option(flag: str, *path: str) -> Option:
    """A flag of a SessionConfig field."""
    return Option(flag, SessionConfig, path)


# The one table of flags and the fields they set: it builds the arguments and names errors.
SESSION_OPTIONS = (
    session_option("--scene", "scene"),
    session_option("--sensors", "sensors", "kind"),
    session_option("--seed", "seed"),
    session_option("--robots", "robots"),
    session_option("--robot", "robot_preset"),
    session_option("--eps-c", "controller", "eps_c"),
    session_option("--eps-a", "controller", "eps_a"),
    session_option("--noise", "sensors", "noise"),
    session_option("--regularization", "controller", "regularization"),
    session_option("--frozen", "controller", "frozen"),
    session_option("--physics-dt", "physics_dt"),
    session_option("--control-every", "control_every"),
)


def add_session_options(parser: argparse.ArgumentParser, options: tuple[Option, ...]) -> None:
    """The session's flags (``options``), then --rule and --preset."""
    add_options(parser, options, DEFAULT_RULE)
    add_rule_arguments(parser)


def controller_settings(args: argparse.Namespace, options: tuple[Option, ...]) -> dict[str, Any]:
    """The chosen rule's parameters: its preset, then the controller flags that were given
    (a flag the rule does not have is a UserError)."""
    try:
        base = controller_config(args.controller, args.preset)
    except ValueError as error:
        raise UserError(f"--preset {args.preset}: {error}") from None
    settings = base.model_dump()
    for option in options:
        value = getattr(args, option.dest, None)
        if option.path[0] != "controller" or value is None:
            continue
        if option.path[1] not in settings:
            raise UserError(f"{option.flag}: the {args.controller} rule has no such parameter")
        settings[option.path[1]] = value
    return settings


def session_config(args: argparse.Namespace) -> SessionConfig:
    """Build and validate the session config from the parsed flags."""
    general = [option for option in SESSION_OPTIONS if option.path[0] != "controller"]
    config = validated(SessionConfig, general, args)
    data = config.model_dump() | {"controller": controller_settings(args, SESSION_OPTIONS)}
    try:
        return SessionConfig.model_validate(data)
    except ValidationError as error:
        raise UserError(first_error_line(error, flag_names(SESSION_OPTIONS))) from None


def add_rule_arguments(parser: argparse.ArgumentParser, many: bool = False) -> None:
    """--rule (the learning rule; a comma list when ``many``; --controller is its older
    name) and --preset."""
    rules = ", ".join(RULE_NAMES)
    parser.add_argument(
        "--rule",
        "--controller",
        dest="controller",
        metavar="RULE" + ("S" if many else ""),
        default=DEFAULT_RULE,
        choices=None if many else RULE_NAMES,
        help=f"The learning rule{'s, comma-separated' if many else ''}: homeokinetic is the "
        f"paper's, invertmotornstep the authors' LpzRobots controller, sox its successor "
        f"(The Playful Machine), dep differential extrinsic plasticity. Choices: {rules}.",
    )
    named = "; ".join(f"{rule}: {', '.join(presets(rule))}" for rule in RULE_NAMES)
    parser.add_argument(
        "--preset", default="default", help=f"A named parameter set of the rule ({named})."
    )
