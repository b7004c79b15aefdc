"""Finding and loading scene files: MJCF terrain that robots are attached to in code.

A scene may have a sidecar beside it (``NAME.json``, validated by ``SceneInfo``) with its
start poses and the geometry its metrics need; without one, spheres start around the origin.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any, Literal

import mujoco
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..errors import first_error_line

# The shipped scenes are package data of the ``scenes`` package, so they are found the same way
# from a source checkout, an editable install and a wheel (which pip always unpacks to files).
SCENES_DIR = Path(str(resources.files("letitroll.scenes")))

Point = tuple[float, float]


class SceneError(ValueError):
    """A scene that cannot be found or loaded; the message says which and why."""


class SceneInfo(BaseModel):
    """What a scene file cannot say itself: where spheres start, what its metrics measure."""

    model_config = ConfigDict(extra="forbid")

    description: str = ""
    layout: Literal["open", "basin", "corridor", "hills"] = Field(
        default="open", description="Which world-specific metrics apply."
    )
    starts: list[Point] = Field(
        default_factory=lambda: [(0.0, 0.0)], min_length=1, description="x, y of the first spheres."
    )
    spread: Literal["row", "ring"] = Field(
        default="row", description="Where further spheres go: a row along x, or round the centre."
    )
    centre: Point = (0.0, 0.0)
    corridor_radius: float | None = Field(default=None, gt=0)
    corridor_width: float | None = Field(default=None, gt=0)
    wells: list[Point] = Field(default_factory=list)
    well_radius: float | None = Field(default=None, gt=0)
    recommended: dict[str, Any] = Field(
        default_factory=dict,
        description="Session settings (as in a SessionConfig, nested dicts merge) that the lab "
        "applies when this scene is chosen.",
    )
    recommended_why: str = Field(default="", description="Why these settings, in a line.")

    def write(self, path: Path) -> None:
        path.write_text(self.model_dump_json(indent=2, exclude_defaults=True) + "\n")


def available_scenes() -> list[str]:
    """Names of the scenes shipped in scenes/, sorted."""
    return sorted(path.stem for path in SCENES_DIR.glob("*.xml"))


def resolve_scene(scene: str) -> Path:
    """Turn a scene name (``plane``) or a path to an MJCF file into an existing file path."""
    candidate = Path(scene).expanduser()
    if candidate.suffix.lower() == ".xml" or candidate.parent != Path("."):
        if not candidate.is_file():
            raise SceneError(f"scene file not found: {candidate}")
        if candidate.suffix.lower() != ".xml":  # MuJoCo would warn on stdout, then refuse it
            raise SceneError(f"scene file {candidate} is not an MJCF file (.xml)")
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
        spec.compile()  # parse errors and compile errors alike surface here, with the file named
    except Exception as error:  # MuJoCo raises plain ValueError with its parser message.
        message = " ".join(str(error).split())
        raise SceneError(f"scene file {path} is not valid MJCF: {message}") from None
    return spec


def load_scene_info(scene: str) -> SceneInfo:
    """The sidecar ``NAME.json`` beside the scene file, or the defaults when there is none."""
    sidecar = resolve_scene(scene).with_suffix(".json")
    if not sidecar.is_file():
        return SceneInfo()
    try:
        return SceneInfo.model_validate_json(sidecar.read_text())
    except ValidationError as error:
        raise SceneError(f"scene sidecar {sidecar}: {first_error_line(error)}") from None
