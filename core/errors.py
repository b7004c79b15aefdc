"""The project's errors for a user: one line out of a pydantic validation error, the same
wherever it is shown, and the compiled loop's failure to load (importable without loading it)."""

from __future__ import annotations

import reprlib
from collections.abc import Mapping
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # imported by the command line before it knows it needs pydantic or numpy
    from pydantic import ValidationError


class NativeLoopError(ImportError):
    """The compiled loop is missing or was built for another MuJoCo."""


class VideoError(RuntimeError):
    """A video cannot be made here; the message says what to install or change (core/video.py
    raises it; here so that a run that films nothing need not import the film)."""


_SHORT = reprlib.Repr()
_SHORT.maxstring = _SHORT.maxother = 60


def location_name(
    location: tuple[str, ...], names: Mapping[tuple[str, ...], str] | None = None
) -> str:
    """The name of a field path: its longest named prefix (a CLI flag), else dotted."""
    for end in range(len(location), 0, -1):
        if names and location[:end] in names:
            return names[location[:end]]
    return ".".join(location)


def first_error_line(
    error: ValidationError, names: Mapping[tuple[str, ...], str] | None = None
) -> str:
    """The first problem of ``error`` as "where: what (got value)", or "what" for the whole."""
    first = error.errors()[0]
    message = first["msg"].removeprefix("Value error, ")
    location = tuple(str(part) for part in first["loc"])
    # A tagged union (the controller rules) puts the tag in the path: controller.<rule>.eps_c.
    from .controllers.registry import RULE_NAMES

    location = tuple(part for part in location if part not in RULE_NAMES)
    if not location:  # a rule across several fields, or a document that does not parse
        return message
    got = "" if first["type"] == "missing" else f" (got {_SHORT.repr(first.get('input'))})"
    return f"{location_name(location, names)}: {message}{got}"
