"""Finding and loading scene files: MJCF terrain that robots are attached to in code."""

from __future__ import annotations

from pathlib import Path

import mujoco

SCENES_DIR = Path(__file__).resolve().parent.parent / "scenes"


class SceneError(ValueError):
    """A scene that cannot be found or loaded; the message says which and why."""


def available_scenes() -> list[str]:
    """Names of the scenes shipped in scenes/, sorted."""
    return sorted(path.stem for path in SCENES_DIR.glob("*.xml"))


def resolve_scene(scene: str) -> Path:
    """Turn a scene name (``plane``) or a path to an MJCF file into an existing file path."""
    candidate = Path(scene).expanduser()
    if candidate.suffix.lower() == ".xml" or candidate.parent != Path("."):
        if not candidate.is_file():
            raise SceneError(f"scene file not found: {candidate}")
        return candidate.resolve()
    named = SCENES_DIR / f"{scene}.xml"
    if not named.is_file():
        names = ", ".join(available_scenes()) or "none"
        raise SceneError(f"unknown scene {scene!r} (available: {names}, or a path to an .xml file)")
    return named


def load_scene_spec(scene: str) -> mujoco.MjSpec:
    """Parse a scene file into an MjSpec; a file MuJoCo rejects raises SceneError."""
    path = resolve_scene(scene)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as error:  # MuJoCo raises plain ValueError with its parser message.
        raise SceneError(f"scene file {path} is not valid MJCF: {error}") from None
    return spec
