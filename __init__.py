"""letitroll: a spherical robot that learns to roll by itself (homeokinesis in MuJoCo).

The names a program or notebook needs, imported on first use so that ``import letitroll``
stays cheap::

    from letitroll import Session, SessionConfig

    session = Session(SessionConfig(scene="corridor"))
    rows = session.run(10.0)  # simulated seconds; the rows of these 10 s

The packages: ``letitroll.core`` (robot, worlds, rules, the compiled loop, experiments; no
viser), ``letitroll.app`` (the lab in the browser), ``letitroll.scenes`` (the worlds as MJCF)
and ``letitroll.cli`` (the ``letitroll`` command).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .app.notebook import serve
    from .core.config import SensorConfig, SessionConfig
    from .core.session.batch import SessionBatch, run_many
    from .core.session.session import Session
    from .core.snapshot import read_snapshot, write_snapshot

# Each public name and the module that holds it.
_HOMES = {
    "Session": "letitroll.core.session.session",
    "SessionConfig": "letitroll.core.config",
    "SensorConfig": "letitroll.core.config",
    "read_snapshot": "letitroll.core.snapshot",
    "write_snapshot": "letitroll.core.snapshot",
    "SessionBatch": "letitroll.core.session.batch",
    "run_many": "letitroll.core.session.batch",
    "serve": "letitroll.app.notebook",  # the lab: imports viser when first asked for
}
__all__ = [
    "SensorConfig",
    "Session",
    "SessionBatch",
    "SessionConfig",
    "read_snapshot",
    "run_many",
    "serve",
    "write_snapshot",
]


def __getattr__(name: str) -> Any:
    """A public name, imported from its module the first time it is asked for."""
    if name not in _HOMES:
        raise AttributeError(f"module 'letitroll' has no attribute {name!r}")
    value = getattr(importlib.import_module(_HOMES[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The public names (what tab completion offers), loaded or not, and the module's own."""
    return sorted({*__all__, "__doc__", "__file__", "__name__", "__path__"})
