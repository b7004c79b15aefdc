"""The flags that set a session (SessionConfig) and its learning rule, shared by run and serve."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

from ..core.config import SessionConfig
from ..core.controllers.registry import (
    DEFAULT_RULE,
    RULE_NAMES,
    controller_config,
    presets,
    rule_help,
)
from ..core.errors import first_error_line
from ..core.scene_settings import describe_scene_settings, scene_rule, with_scene_settings
from ..core.world.scene import SceneError, load_scene_info
from .options import Given, Option, UserError, add_options, flag_names, given_flags, validated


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


def controller_settings(
    args: argparse.Namespace, options: tuple[Option, ...], rule: str | None = None
) -> dict[str, Any]:
    """The parameters of ``rule`` (the --rule flag's by default): its preset, then the
    controller flags that were given (a flag the rule does not have is a UserError)."""
    rule = rule or str(args.rule)
    try:
        base = controller_config(rule, args.preset)
    except ValueError as error:
        raise UserError(f"--preset {args.preset}: {error}") from None
    settings = base.model_dump()
    for option in options:
        value = getattr(args, option.dest, None)
        if option.path[0] != "controller" or value is None:
            continue
        if option.path[1] not in settings:
            raise UserError(f"{option.flag}: the {rule} rule has no such parameter")
        settings[option.path[1]] = value
    return settings


@dataclass(frozen=True)
class SceneSession:
    """A session's config as the command line ran it, and the line saying which of the
    scene's own settings it applied."""

    config: SessionConfig
    scene_line: str


def given_settings(
    args: argparse.Namespace, rule: str, controller: dict[str, Any]
) -> tuple[dict[str, Any], dict[tuple[str, ...], str]]:
    """What the user set explicitly, nested as in a SessionConfig, and how (the flag and its
    value, by field path): these win over the scene's own settings."""
    given = given_flags(args)
    settings: dict[str, Any] = {}
    names: dict[tuple[str, ...], str] = {}
    for option in SESSION_OPTIONS:
        if option.dest not in given:
            continue
        *parents, leaf = option.path
        node = settings
        for name in parents:
            node = node.setdefault(name, {})
        node[leaf] = getattr(args, option.dest)
        names[option.path] = f"{given[option.dest]} {getattr(args, option.dest)}"
    own: dict[str, Any] = {}
    if "preset" in given:  # a named set: all its values, as the user asked for them
        own = dict(controller)
        for key in controller:
            names[("controller", key)] = f"--preset {args.preset}"
    if "rule" in given:
        own["rule"] = rule
        names[("controller", "rule")] = f"{given['rule']} {rule}"
    if own:
        settings["controller"] = own | settings.get("controller", {})
    return settings, names


def scene_session(args: argparse.Namespace) -> SceneSession:
    """The session config from the parsed flags: the defaults, the scene's own settings over
    them (core.scene_settings, as the lab applies them), and the flags given over those."""
    general = [option for option in SESSION_OPTIONS if option.path[0] != "controller"]
    config = validated(SessionConfig, general, args)
    try:
        info = load_scene_info(config.scene)
    except SceneError as error:
        raise UserError(f"--scene {config.scene}: {error}") from None
    given = given_flags(args)
    rule = args.rule if "rule" in given else scene_rule(info) or args.rule
    controller = controller_settings(args, SESSION_OPTIONS, rule)
    explicit, names = given_settings(args, rule, controller)
    data = with_scene_settings(config.model_dump() | {"controller": controller}, info, explicit)
    try:
        session = SessionConfig.model_validate(data)
    except ValidationError as error:
        raise UserError(first_error_line(error, flag_names(SESSION_OPTIONS))) from None
    return SceneSession(session, describe_scene_settings(config.scene, info, explicit, names))


def session_config(args: argparse.Namespace) -> SessionConfig:
    """Build and validate the session config from the parsed flags (``scene_session``)."""
    return scene_session(args).config


def add_rule_arguments(parser: argparse.ArgumentParser, many: bool = False) -> None:
    """--rule (the learning rule; a comma list when ``many``; --controller is its older
    name) and --preset."""
    rules = ", ".join(RULE_NAMES)
    parser.add_argument(
        "--rule",
        "--controller",
        dest="rule",
        metavar="RULE" + ("S" if many else ""),
        default=DEFAULT_RULE,
        choices=None if many else RULE_NAMES,
        action=Given,
        help=f"{rule_help(many)} Choices: {rules}.",
    )
    named = "; ".join(f"{rule}: {', '.join(presets(rule))}" for rule in RULE_NAMES)
    parser.add_argument(
        "--preset",
        default="default",
        action=Given,
        help=f"A named parameter set of the rule ({named}).",
    )
