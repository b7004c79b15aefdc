"""The private parts of viser the lab reaches into, checked before use.

viser is pinned to the minor version these reaches were written against (pyproject.toml).
Should a user's viser differ anyway, each reach checks the shape of what it touches first;
where it differs, the lab says so in one warning and goes on without that one feature
(the input guard, the loop-safe buffers) rather than failing at start.
"""

from __future__ import annotations

import importlib
import warnings
from types import ModuleType

import viser

TESTED_VISER = "1.1"  # the minor version the private reaches were checked on
# The private modules the lab imports, and what it goes without when one is missing.
PRIVATE_MODULES = {
    "viser._messages": "the guard against malformed GUI input and the replay's following camera",
    "viser.infra._async_message_buffer": "events safe to set from the publishing thread",
}
_warned: set[str] = set()


def shape_differs(part: str, feature: str) -> None:
    """Warn once that ``part`` of viser is not as expected, so ``feature`` is left out."""
    if part in _warned:
        return
    _warned.add(part)
    warnings.warn(
        f"letitroll: viser {viser.__version__} differs from {TESTED_VISER} in {part}; the lab "
        f"goes on without {feature}",
        RuntimeWarning,
        stacklevel=3,
    )


def private_module(name: str) -> ModuleType | None:
    """viser's private module ``name`` (one of PRIVATE_MODULES), or None when this viser has
    none: then one warning names what the lab goes on without, and the lab starts anyway."""
    try:
        return importlib.import_module(name)
    except ImportError:
        shape_differs(f"module {name}", PRIVATE_MODULES[name])
        return None
