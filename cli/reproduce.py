"""``letitroll reproduce``: the paper's experiments over seeds, to report.md."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..core.controllers.registry import controller_config
from .options import UserError
from .reproduce_only import add_only_arguments, command_only
from .session_flags import add_rule_arguments


def command_reproduce(args: argparse.Namespace) -> int:
    from ..experiments.reproduce import reproduce

    if args.seeds < 1:
        raise UserError(f"--seeds {args.seeds}: must be at least 1")
    if args.only:
        return command_only(args)

    def progress(done: int, total: int) -> None:
        print(f"letitroll reproduce: {done}/{total} runs done", file=sys.stderr, flush=True)

    try:
        controller = controller_config(args.rule, args.preset)
    except ValueError as error:
        raise UserError(f"--preset {args.preset}: {error}") from None
    if args.only_peer and not args.peer:
        raise UserError("--only-peer needs --peer BUILD (an LpzRobots build)")
    if args.peer:
        measure_peer(Path(args.peer), Path(args.out))
        if args.only_peer:
            return 0
    report = reproduce(
        Path(args.out), seeds=args.seeds, quick=args.quick, progress=progress,
        controller=controller,
    )  # fmt: skip
    print(f"wrote {report}")
    return 0


def measure_peer(build: Path, out: Path) -> None:
    """Every LpzRobots number anew in ``build``; the report then reads them, and
    ``out/lpzrobots/comparison.md`` sets them beside the stored ones."""
    from ..experiments import lpz_measured, lpz_peer

    def progress(done: int, total: int) -> None:
        print(f"letitroll reproduce: LpzRobots {done}/{total} runs", file=sys.stderr, flush=True)

    folder = out / "lpzrobots"
    try:
        fresh = lpz_peer.measure(build, folder, progress=progress)
    except lpz_peer.NotABuildError as error:
        raise UserError(f"--peer {error}") from None
    except RuntimeError as error:
        raise UserError(f"--peer {build}: {error}") from None
    lpz_measured.use(fresh)
    comparison = folder / "comparison.md"
    comparison.write_text("\n".join(lpz_peer.differences(fresh)))
    print(f"wrote {comparison} ({fresh.provenance})")


def add_reproduce(parser: argparse.ArgumentParser) -> None:
    """The options of ``reproduce``."""
    parser.add_argument("--out", default="runs/reproduce", metavar="DIR", help="Output folder.")
    add_rule_arguments(parser)
    parser.add_argument("--seeds", type=int, default=5, help="Seeds per experiment, at least 1.")
    parser.add_argument("--quick", action="store_true", help="Short runs: a smoke test.")
    parser.add_argument(
        "--peer",
        metavar="BUILD",
        help="An LpzRobots build (tools/lpzrobots/build prints it): measure every LpzRobots "
        "number anew with the committed driver; the report uses them and says so.",
    )
    parser.add_argument(
        "--only-peer",
        action="store_true",
        help="With --peer: measure LpzRobots' numbers and compare them with the stored ones "
        "(OUT/lpzrobots/comparison.md), without running our experiments.",
    )
    add_only_arguments(parser)
