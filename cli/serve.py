"""``letitroll serve``: the lab in the browser, on one session."""

from __future__ import annotations

import argparse
from pathlib import Path

from .options import UserError
from .session_flags import SESSION_OPTIONS, add_session_options, scene_session


def command_serve(args: argparse.Namespace) -> int:
    from ..core.snapshot import SnapshotError, read_snapshot
    from ..core.world.scene import SceneError, load_scene_info, load_scene_spec

    chosen = scene_session(args)
    config = chosen.config
    if not args.snapshot:  # a bad scene is one line, before any server starts
        try:
            load_scene_spec(config.scene)
            load_scene_info(config.scene)
        except SceneError as error:
            raise UserError(f"--scene {config.scene}: {error}") from None
        print(f"letitroll serve: {chosen.scene_line}", flush=True)
    if not 0 < args.port < 65536:
        raise UserError(f"--port {args.port}: must be between 1 and 65535")
    if not 0 < args.max_snapshot_mb <= 1024:
        raise UserError(f"--max-snapshot-mb {args.max_snapshot_mb}: must be in (0, 1024]")
    max_bytes = int(args.max_snapshot_mb * 1024 * 1024)
    snapshot = None
    if args.snapshot:
        try:
            snapshot = read_snapshot(Path(args.snapshot), max_bytes)
        except SnapshotError as error:
            raise UserError(f"--snapshot {args.snapshot}: {error}") from None
    folder = Path(args.snapshots)
    if folder.exists() and not folder.is_dir():
        raise UserError(f"--snapshots {folder}: exists and is not a folder")
    from ..app.server import serve  # viser is loaded only to serve

    return serve(
        config, host=args.host, port=args.port, snapshot=snapshot, snapshots=folder,
        max_snapshot_bytes=max_bytes, twin=not args.no_twin,
    )  # fmt: skip


def add_serve(parser: argparse.ArgumentParser) -> None:
    """The options of ``serve``."""
    add_session_options(parser, SESSION_OPTIONS)
    parser.add_argument(
        "--host", default="127.0.0.1", help="Address to bind; 0.0.0.0 shares it on the network."
    )
    parser.add_argument(
        "--port", type=int, default=8080, help="Port, 1 to 65535; moves up when taken."
    )
    parser.add_argument("--snapshot", metavar="FILE", help="Start from a saved session.")
    parser.add_argument(
        "--no-twin",
        action="store_true",
        help="No frozen twin beside the learner (the lab runs one by default: the same "
        "session with learning frozen, in a world of its own).",
    )
    parser.add_argument(
        "--snapshots", default="snapshots", metavar="DIR", help="Server-side snapshot folder."
    )
    parser.add_argument(
        "--max-snapshot-mb",
        type=float,
        default=8.0,
        help="Largest snapshot file accepted, in MB (at most 1024).",
    )
