"""``letitroll bench``: the closed loop's speed and start-up, the lab's cost, or a soak."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

from .options import UserError


def command_bench(args: argparse.Namespace) -> int:
    if args.soak is not None:
        if not args.soak > 0 or args.clients < 1:
            raise UserError("--soak MINUTES must be > 0 and --clients at least 1")
        from ..lab_tools.soak import run_soak

        with contextlib.redirect_stdout(sys.stderr):  # viser's banner: stdout is the JSON line
            result = run_soak(args.soak, args.clients)
        print(json.dumps(result))
        return 0
    if args.lab:
        from ..lab_tools.lab_benchmark import run_lab_benchmark

        with contextlib.redirect_stdout(sys.stderr):  # viser's banner: stdout is the JSON line
            result = run_lab_benchmark()
        print(json.dumps(result))
        return 0
    from ..experiments.benchmark import run_benchmarks

    if args.end_to_end_minutes < 0:
        raise UserError(f"--end-to-end-minutes {args.end_to_end_minutes}: must be 0 or more")
    peer = None if args.peer is None else Path(args.peer)
    if peer is not None and not (peer / "install" / "lib").is_dir():
        raise UserError(
            f"--peer {peer}: not an LpzRobots build folder (no install/lib); "
            "tools/lpzrobots/build makes one"
        )
    result = run_benchmarks(
        seconds=args.seconds,
        emergence_seeds=args.emergence_seeds,
        batch_seconds=args.batch_seconds,
        end_to_end_minutes=args.end_to_end_minutes,
        peer=peer,
    )
    print(json.dumps(result))
    return 0


def add_bench(parser: argparse.ArgumentParser) -> None:
    """The options of ``bench``."""
    parser.add_argument(
        "--seconds", type=float, default=300.0, help="Simulated seconds per measurement."
    )
    parser.add_argument(
        "--emergence-seeds", type=int, default=5, help="Seeds of the 120 s emergence check."
    )
    parser.add_argument(
        "--batch-seconds",
        type=float,
        default=50.0,
        help="Simulated seconds per batched run (50: one stride of a batch, as sweeps take).",
    )
    parser.add_argument(
        "--end-to-end-minutes",
        type=int,
        default=60,
        metavar="MINUTES",
        help="Time whole `letitroll run` processes: the plane for MINUTES, the corridor with "
        "IR for a third of it, four plane runs on all cores (0: skip).",
    )
    parser.add_argument(
        "--peer",
        metavar="DIR",
        help="The build folder of LpzRobots that tools/lpzrobots/build makes and prints "
        "(its install/ and src/; see the README's LpzRobots side by side): time the same work "
        "in the authors' simulator too and print our ratio over theirs.",
    )
    parser.add_argument(
        "--lab", action="store_true", help="Measure serving the lab to a headless chromium."
    )
    parser.add_argument(
        "--soak",
        type=float,
        metavar="MINUTES",
        help="Run the lab at full speed (four IR spheres in the basin) for MINUTES with "
        "--clients websocket viewers plus one that never reads, all on 127.0.0.1; print "
        "memory, the slowest viewer's updates per second and the errors.",
    )
    parser.add_argument(
        "--clients", type=int, default=8, help="Reading viewers of --soak (default 8)."
    )
