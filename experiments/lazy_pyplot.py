"""matplotlib's pyplot on the Agg backend, imported when the first figure is drawn.

The lab imports the experiments at start for their claims and tables, and ``run`` never
draws: importing matplotlib costs about a second, so the modules that draw take ``plt`` from
here (``from .lazy_pyplot import plt``) and pay for it only when a figure is made.
"""

from __future__ import annotations

import functools
import importlib
from types import ModuleType
from typing import TYPE_CHECKING, Any


@functools.cache
def headless_pyplot() -> ModuleType:
    """matplotlib.pyplot, with the file-only Agg backend chosen once, before its first use."""
    import matplotlib

    matplotlib.use("Agg")
    return importlib.import_module("matplotlib.pyplot")


class PyplotOnFirstUse:
    """Stands for matplotlib.pyplot: the first attribute read imports it (headless)."""

    def __getattr__(self, name: str) -> Any:
        return getattr(headless_pyplot(), name)


if TYPE_CHECKING:  # type checkers read the real module
    import matplotlib.pyplot as plt
else:
    plt = PyplotOnFirstUse()

__all__ = ["headless_pyplot", "plt"]
