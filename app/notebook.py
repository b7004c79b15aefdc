"""The lab opened from Python on a session a notebook or a script made: ``letitroll.serve``.

The lab's simulation thread owns a session of its own, as always: it is made from a snapshot
of the one given, so the lab goes on from exactly that state and the caller's session is left
as it was (run it on, snapshot it, serve it again).
"""

from __future__ import annotations

from pathlib import Path

from ..core.config import SessionConfig
from ..core.session.session import Session
from ..core.snapshot import DEFAULT_MAX_BYTES
from .server import Lab


def serve(
    session: Session | SessionConfig | None = None,
    *,
    host: str = "127.0.0.1",
    port: int = 8080,
    snapshots: Path = Path("snapshots"),
    max_snapshot_bytes: int = DEFAULT_MAX_BYTES,
    twin: bool = True,
) -> Lab:
    """Start the lab on ``session`` (a Session, a SessionConfig, or the defaults) and return
    it running: open ``lab.url`` in a browser, call ``lab.stop()`` when done. A port in use
    gives the next free one (``lab.port``). ``twin``: a frozen twin beside the learner
    (a Session given runs without one: it has no twin to go on from)."""
    if session is None or isinstance(session, SessionConfig):
        config, snapshot = session or SessionConfig(), None
    else:
        config, snapshot = session.config.model_copy(deep=True), session.snapshot()
    lab = Lab(
        config, host, port, snapshots=snapshots, max_snapshot_bytes=max_snapshot_bytes,
        twin=twin and snapshot is None,
    )  # fmt: skip
    if snapshot is not None:  # queued first: the thread loads it before any step
        lab.sim.load_snapshot(snapshot, "the session given to letitroll.serve")
    return lab.start()
