"""A scene's own settings (its sidecar's ``recommended``: what its experiment uses) laid over
a session's, by one rule that the command line (``run``, ``serve``) and the lab both follow:

1. the scene's settings apply: a recommended controller starts from its rule's defaults
   (rates set for another scene do not carry over) and replaces every sphere's own rule;
2. what the user gave explicitly wins over them, field by field; a controller given with
   another rule than the scene's (``--rule``, ``--preset``) replaces the scene's controller
   settings whole, since the scene's rates are meant for its own rule.

Both then say which settings ran (``describe_scene_settings``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .config import merged_settings
from .controllers.registry import controller_config
from .world.scene import SceneInfo

Path = tuple[str, ...]


def flattened(settings: Mapping[str, Any]) -> list[tuple[Path, Any]]:
    """Nested settings as ((key, field), value) pairs, in their order."""
    items: list[tuple[Path, Any]] = []
    for key, value in settings.items():
        if isinstance(value, Mapping):
            items += [((key, *path), item) for path, item in flattened(value)]
        else:
            items.append(((key,), value))
    return items


def recommended_items(info: SceneInfo) -> list[tuple[Path, Any]]:
    """The settings a scene's experiment uses, flattened: ((key, field), value) pairs."""
    return flattened(info.recommended)


def scene_rule(info: SceneInfo) -> str | None:
    """The rule the scene's settings name, if they name one."""
    controller = info.recommended.get("controller")
    return controller.get("rule") if isinstance(controller, Mapping) else None


def replaces_scene_controller(info: SceneInfo, given: Mapping[str, Any]) -> bool:
    """Whether the controller ``given`` names another rule than the scene's own settings."""
    rule = given.get("controller", {}).get("rule")
    return rule is not None and scene_rule(info) is not None and rule != scene_rule(info)


def with_scene_settings(
    settings: dict[str, Any], info: SceneInfo, given: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """A SessionConfig dump ``settings`` with the scene's own settings laid over it, then the
    settings the user gave explicitly (``given``, nested as in a SessionConfig) over those,
    field by field; a given controller naming another rule than the scene's replaces the
    scene's controller settings whole."""
    given = dict(given or {})
    recommended = dict(info.recommended)
    if replaces_scene_controller(info, given):  # the scene's rates are for its own rule
        recommended.pop("controller", None)
    if "controller" in recommended:
        rule = recommended["controller"].get("rule", settings["controller"]["rule"])
        settings = settings | {
            "controller": controller_config(rule).model_dump(),
            "own_controllers": {},
        }
    return merged_settings(merged_settings(settings, recommended), given)


def overridden(info: SceneInfo, given: Mapping[str, Any]) -> list[Path]:
    """The scene's settings that ``given`` won over (all of the controller's when it names
    another rule); a given value equal to the scene's is no override."""
    values = dict(flattened(given))
    replaced = replaces_scene_controller(info, given)
    return [
        path
        for path, value in recommended_items(info)
        if (path in values and values[path] != value) or (replaced and path[0] == "controller")
    ]


def describe_scene_settings(
    scene: str,
    info: SceneInfo,
    given: Mapping[str, Any] | None = None,
    given_names: Mapping[Path, str] | None = None,
) -> str:
    """One line naming the settings the scene brought with it, and why, then what the user
    gave that won over some of them (``given_names``: how the user set a field, such as
    ``--sensors axis``; by default the field and its given value)."""
    if not info.recommended:
        return f"scene {scene}: no settings of its own"
    given = given or {}
    lost = overridden(info, given)
    applied = [
        f"{'.'.join(path)} = {value}" for path, value in recommended_items(info) if path not in lost
    ]
    why = f" ({info.recommended_why})" if info.recommended_why else ""
    text = f"scene {scene}: its experiment's settings {', '.join(applied) or 'none'}{why}"
    if not lost:
        return text
    values = dict(flattened(given))
    names = dict(given_names or {})
    won: list[str] = []
    for path in lost:
        if path not in values:  # a controller field the given rule replaced
            path = ("controller", "rule")
        name = names.get(path, f"{'.'.join(path)} = {values.get(path)}")
        if name not in won:
            won.append(name)
    return f"{text}; given instead: {', '.join(won)}"
